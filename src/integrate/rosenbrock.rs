//! One Rosenbrock engine for every Rosenbrock(-W) method of the crate, generic
//! over the coefficients ([`RosenbrockMethod`]), and RODAS4, the L-stable,
//! stiffly accurate method of order 4(3) of Hairer & Wanner.
//!
//! Reference: E. Hairer & G. Wanner, *Solving Ordinary Differential Equations
//! II* (2nd ed., Springer 1996), sec. IV.7 (Rosenbrock methods, implementation
//! in the transformed variables, eq. (7.3)) and sec. VI.4 (RODAS).
//!
//! Every method is run in the transformed form: with `E = I/(hγ) − W`, `W` the
//! Jacobian `J = ∂F/∂y(t₀, y₀)` (or, for a W-method, any approximation of it),
//! stage `i = 1..s` solves
//!
//! ```text
//! E k_i = F(t₀ + α_i h, y₀ + Σ_{j<i} a_ij k_j) + Σ_{j<i} (c_ij / h) k_j + h γ_i ∂F/∂t(t₀, y₀),
//! ```
//!
//! and the new state is either the last stage's argument plus `k_s` (a stiffly
//! accurate method whose last two stages are the embedded and the final
//! solution: error estimate `k_s`) or `y₀ + Σ m_i k_i` with the error estimate
//! `Σ e_i k_i`. The engine owns what the methods share: the set-up, the
//! choice of the block-tridiagonal or dense LU ([`LinearSolver`]), the step
//! control `h ← h · clamp(0.9 · err^(−1/(q̂+1)), 0.2, 6)` (`q̂` the order of
//! the embedded solution; no increase right after a rejection, `rodas.f`), the
//! kinks and the stop time, `retake`, `jump`, the Jacobian and factorisation
//! reuse of W-methods ([`JacobianReuse`]) and the dense output (the method's
//! own weights, or cubic Hermite for a W-method).
//!
//! RODAS4's coefficients and dense-output weights `d_ij` are those of
//! subroutine `ROCOE` (`METH = 1`) of Hairer's code `rodas.f`
//! (<http://www.unige.ch/~hairer/software.html>), the same digits as Numerical
//! Recipes (3rd ed.), `StepperRoss`. RODAS4 is stiffly accurate (`α_5 = α_6 = 1`),
//! so `y₁ − k_6` is the embedded 3rd-order solution.

use std::fmt::Debug;
use std::marker::PhantomData;

use nalgebra::DMatrix;

use super::block_lu::{BlockTridiagonalLu, InterleavedSolve};
use super::linalg::DenseLu;
use super::rosenbrock_w::JacobianReuse;
use super::{
    at_stop, check_dense, check_retake, check_start, check_system, clamp_step, error_norm,
    initial_step, new_stop_time, Integrator, KinkCache, Stats, Stepper, Tolerances,
};
use crate::error::{positive, Error, Result};
use crate::system::{BlockTridiagonal, ChainJacobian, OdeJacobian};

/// Largest number of stages of a tableau.
pub(crate) const MAX_STAGES: usize = 8;
/// Largest number of dense-output weight rows.
const MAX_DENSE: usize = 3;

/// How the new state and the error estimate follow from the stages.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Solution {
    /// `y₁ = y₀ + Σ_{j<s} a_sj k_j + k_s` (the last stage's argument plus
    /// `k_s`), error estimate `k_s`.
    StifflyAccurate,
    /// `y₁ = y₀ + Σ m_j k_j`, error estimate `Σ e_j k_j`.
    Weights {
        m: [f64; MAX_STAGES],
        e: [f64; MAX_STAGES],
    },
}

/// The dense output of a method.
#[derive(Debug, Clone, Copy)]
#[allow(clippy::large_enum_variant)] // lives in the `const` tableaus only
pub(crate) enum DenseOutput {
    /// `cont_r = Σ_{j<stages} d_rj k_j` (`r < rows`) and
    /// `y(t₀ + θh) = (1−θ) y₀ + θ (y₁ + (1−θ)(cont_0 + θ (cont_1 + θ (…))))`.
    Weights {
        rows: usize,
        stages: usize,
        d: [[f64; MAX_STAGES]; MAX_DENSE],
    },
    /// Cubic Hermite interpolation of `(y₀, F(t₀, y₀))`, `(y₁, F(t₁, y₁))`;
    /// `F(t₁, y₁)` is evaluated at every accepted step (and is the first
    /// stage of the next one).
    Hermite,
}

/// The coefficients of a Rosenbrock(-W) method in the transformed form
/// (Hairer & Wanner, *Solving ODEs II*, sec. IV.7, eq. (7.3)), and what the
/// engine needs to know about it. Built only inside the crate.
#[derive(Debug, Clone, Copy)]
pub struct Tableau {
    stages: usize,
    /// Diagonal `γ`.
    gamma: f64,
    /// Nodes `α_i`.
    nodes: [f64; MAX_STAGES],
    /// `γ_i = Σ_j γ_ij`, multiplying `h ∂F/∂t` (all zero for a W-method).
    gamma_i: [f64; MAX_STAGES],
    /// `a_ij`, `c_ij` of the transformed form (strictly lower triangular).
    a: [[f64; MAX_STAGES]; MAX_STAGES],
    c: [[f64; MAX_STAGES]; MAX_STAGES],
    solution: Solution,
    dense: DenseOutput,
    /// `−1/(q̂ + 1)`, `q̂` the order of the embedded solution.
    error_exponent: f64,
    /// Order passed to the automatic initial step.
    start_order: f64,
    /// Whether the method needs the exact Jacobian at the step start (and the
    /// `∂F/∂t` term); `false` for a W-method, which reuses its Jacobian.
    exact_jacobian: bool,
}

/// `v` padded with zeros to [`MAX_STAGES`] entries.
pub(crate) const fn pad<const L: usize>(v: &[f64; L]) -> [f64; MAX_STAGES] {
    let mut out = [0.0; MAX_STAGES];
    let mut i = 0;
    while i < L {
        out[i] = v[i];
        i += 1;
    }
    out
}

/// `m` padded with zero rows and columns to `R2 × MAX_STAGES`.
pub(crate) const fn pad_rows<const R: usize, const L: usize, const R2: usize>(
    m: &[[f64; L]; R],
) -> [[f64; MAX_STAGES]; R2] {
    let mut out = [[0.0; MAX_STAGES]; R2];
    let mut r = 0;
    while r < R {
        out[r] = pad(&m[r]);
        r += 1;
    }
    out
}

impl Tableau {
    /// A stiffly accurate Rosenbrock method (exact Jacobian, `∂F/∂t` term,
    /// the method's own dense-output weights).
    #[allow(clippy::too_many_arguments)]
    pub(crate) const fn stiffly_accurate(
        stages: usize,
        gamma: f64,
        nodes: [f64; MAX_STAGES],
        gamma_i: [f64; MAX_STAGES],
        a: [[f64; MAX_STAGES]; MAX_STAGES],
        c: [[f64; MAX_STAGES]; MAX_STAGES],
        dense: (usize, usize, [[f64; MAX_STAGES]; MAX_DENSE]),
        embedded_order: f64,
    ) -> Self {
        Self {
            stages,
            gamma,
            nodes,
            gamma_i,
            a,
            c,
            solution: Solution::StifflyAccurate,
            dense: DenseOutput::Weights {
                rows: dense.0,
                stages: dense.1,
                d: dense.2,
            },
            error_exponent: -1.0 / (embedded_order + 1.0),
            start_order: 4.0,
            exact_jacobian: true,
        }
    }

    /// A Rosenbrock-W method: no `∂F/∂t` term, the solution and error weights
    /// `m`, `e`, cubic Hermite dense output.
    #[allow(clippy::too_many_arguments)]
    pub(crate) const fn w_method(
        stages: usize,
        gamma: f64,
        nodes: [f64; MAX_STAGES],
        a: [[f64; MAX_STAGES]; MAX_STAGES],
        c: [[f64; MAX_STAGES]; MAX_STAGES],
        m: [f64; MAX_STAGES],
        e: [f64; MAX_STAGES],
        error_exponent: f64,
        start_order: f64,
    ) -> Self {
        Self {
            stages,
            gamma,
            nodes,
            gamma_i: [0.0; MAX_STAGES],
            a,
            c,
            solution: Solution::Weights { m, e },
            dense: DenseOutput::Hermite,
            error_exponent,
            start_order,
            exact_jacobian: false,
        }
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Rodas4Tableau {}
    impl Sealed for super::super::rodas5p::Rodas5pTableau {}
    impl Sealed for super::super::rosenbrock_w::Ros34pw2Tableau {}
}

/// A Rosenbrock(-W) method the [`Rosenbrock`] engine runs: its [`Tableau`]
/// and the storage of its stage vectors. Implemented by
/// [`Rodas4Tableau`], [`Rodas5pTableau`](super::Rodas5pTableau) and
/// [`Ros34pw2Tableau`](super::Ros34pw2Tableau) (sealed).
pub trait RosenbrockMethod: sealed::Sealed + Debug + Clone + Copy + Send + Sync + 'static {
    /// The stage vectors `k_1..k_s`.
    type Stages: AsRef<[Vec<f64>]> + AsMut<[Vec<f64>]> + Default + Clone + Debug + Send + Sync;
    /// The coefficients.
    const TABLEAU: Tableau;
}

/// `(t + δ, δ)` of the forward difference of `∂F/∂t` at `t` for a step `h`:
/// `rodas.f`'s `δ = √(u · max(1e−5, |t|))`, at most `h/2`, rounded to the
/// representable increment.
#[inline]
fn ft_width(t: f64, h: f64) -> (f64, f64) {
    let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt().min(0.5 * h);
    let t1 = t + dt;
    (t1, t1 - t)
}

/// At most `MAX_STAGES + 1` weighted vectors `Σ w_j v_j` of a stage
/// combination (the stages so far and `∂F/∂t`).
#[derive(Default)]
struct Terms<'a> {
    len: usize,
    w: [f64; MAX_STAGES + 1],
    v: [&'a [f64]; MAX_STAGES + 1],
}

impl<'a> Terms<'a> {
    #[inline]
    fn push(&mut self, w: f64, v: &'a [f64]) {
        if self.len <= MAX_STAGES {
            self.w[self.len] = w;
            self.v[self.len] = v;
            self.len += 1;
        }
    }

    /// `out_i = start_i + w_0 v_0,i + w_1 v_1,i + …` (`start = out` if
    /// `None`), added in that order, element by element: the same operations
    /// as one `out += w_j v_j` pass per term, in one pass over `out`.
    #[inline]
    fn accumulate(&self, out: &mut [f64], start: Option<&[f64]>) {
        macro_rules! by_count {
            ($($t:literal)*) => {
                match self.len {
                    0 => {
                        if let Some(y) = start {
                            out.copy_from_slice(y);
                        }
                    }
                    $($t => accumulate::<$t>(
                        out,
                        start,
                        std::array::from_fn(|j| self.w[j]),
                        std::array::from_fn(|j| self.v[j]),
                    ),)*
                    _ => {}
                }
            };
        }
        by_count!(1 2 3 4 5 6 7 8 9);
    }
}

/// [`Terms::accumulate`] for `T` terms (the inner loop unrolled).
#[allow(clippy::needless_range_loop)] // several arrays at the same index
#[inline(always)]
fn accumulate<const T: usize>(out: &mut [f64], start: Option<&[f64]>, w: [f64; T], v: [&[f64]; T]) {
    let n = out.len();
    if v.iter().any(|v| v.len() < n) || start.is_some_and(|y| y.len() < n) {
        return;
    }
    let v: [&[f64]; T] = v.map(|v| &v[..n]);
    match start {
        Some(y) => {
            let y = &y[..n];
            for i in 0..n {
                let mut acc = y[i];
                for j in 0..T {
                    acc += w[j] * v[j][i];
                }
                out[i] = acc;
            }
        }
        None => {
            for i in 0..n {
                let mut acc = out[i];
                for j in 0..T {
                    acc += w[j] * v[j][i];
                }
                out[i] = acc;
            }
        }
    }
}

/// Smallest admissible step at time `t`.
#[inline]
fn h_min(t: f64) -> f64 {
    (1e-14 * t.abs().max(1.0)).max(16.0 * f64::EPSILON * t.abs())
}

/// Adaptive (or fixed-step) Rosenbrock(-W) integrator for the method `M`:
/// [`Rodas4`], [`Rodas5p`](super::Rodas5p) and [`Ros34pw2`](super::Ros34pw2)
/// are this engine with their coefficients (see the module documentation for
/// the stage equations and the step control shared by all of them).
///
/// ```
/// use stickslip::integrate::{Rodas4, Rosenbrock, Rodas4Tableau, Tolerances};
/// let rodas: Rosenbrock<Rodas4Tableau> = Rodas4::new(Tolerances::new(1e-6, 1e-9)?);
/// # let _ = rodas;
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Rosenbrock<M: RosenbrockMethod> {
    tol: Tolerances,
    h_max: f64,
    h_init: Option<f64>,
    fixed: Option<f64>,
    /// When a Jacobian and a factorisation are reused (`max_age = 1`,
    /// `h_ratio = 1`: never, as for the exact-Jacobian methods).
    reuse: JacobianReuse,
    t: f64,
    t_prev: f64,
    t_stop: f64,
    /// Proposed size of the next step.
    h: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y_new: Vec<f64>,
    /// Stage increments `k_1..k_s`.
    k: M::Stages,
    /// Stage argument `y₀ + Σ a_ij k_j`.
    ytmp: Vec<f64>,
    /// `F(t₀, y₀)` at the step start; valid if `f0_valid`.
    f0: Vec<f64>,
    f0_valid: bool,
    /// `F(t_prev, y_prev)` (Hermite dense output only; empty otherwise).
    f_prev: Vec<f64>,
    /// `∂F/∂t(t₀, y₀)` by a forward difference of width `ft_dt` (NaN: none
    /// yet; exact-Jacobian methods only).
    ft: Vec<f64>,
    ft_dt: f64,
    /// Whether `ft` was evaluated with `F` and `J` at the step start (the
    /// widest width) and has not been taken by an attempt yet.
    ft_early: bool,
    /// `J = ∂F/∂y`, and the time it (with `f0`, `ft`) belongs to.
    jac: DMatrix<f64>,
    jac_t: f64,
    lu: DenseLu,
    /// The Jacobian in block-tridiagonal storage, if the system reports that
    /// structure (and the solver is [`LinearSolver::Auto`]); `jac` and `lu`
    /// are then empty until a block factorisation fails.
    blocks: Option<BlockTridiagonal>,
    block_lu: Option<BlockTridiagonalLu>,
    /// The Jacobian in the chain form, if the system writes it
    /// ([`OdeJacobian::chain_jacobian`]); `blocks` is then filled from it
    /// only when its condensation fails.
    chain: Option<ChainJacobian>,
    /// Whether `blocks` holds the current Jacobian.
    blocks_current: bool,
    /// Whether `jac` holds the current Jacobian (block mode copies it lazily).
    dense_current: bool,
    /// Which factors the stage solves use.
    factored_blocks: bool,
    /// Accepted steps since the Jacobian was evaluated (`usize::MAX`: none).
    jac_age: usize,
    /// Step size of the current factorisation (NaN: none).
    lu_h: f64,
    /// Dense output `cont_r` (weights form only).
    cont: Vec<Vec<f64>>,
    kinks: KinkCache,
    stats: Stats,
    /// Whether `init` has succeeded (the buffers match the system).
    ready: bool,
    /// End of the last accepted step: how far a retake may reach.
    t_reach: f64,
    solver: LinearSolver,
    /// Size of the last accepted step (the `h` its stages and factors used).
    h_step: f64,
    /// Step-size controller.
    controller: StepController,
    /// Size and error norm (floored at 1e-2) of the previous accepted step,
    /// for the predictive and PI controllers (NaN: no history, e.g. after
    /// `init`, `retake` or `jump`).
    h_acc: f64,
    err_acc: f64,
    method: PhantomData<M>,
}

/// A fresh Jacobian and factorisation at every step.
const EVERY_STEP: JacobianReuse = JacobianReuse {
    max_age: 1,
    h_ratio: 1.0,
};

impl<M: RosenbrockMethod> Rosenbrock<M> {
    /// Adaptive integrator with tolerances `tol` (W-methods: the default
    /// [`JacobianReuse`]; the other methods evaluate a Jacobian every step).
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// let rodas = Rodas4::new(Tolerances::new(1e-6, 1e-9)?);
    /// # let _ = rodas;
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            h_max: f64::INFINITY,
            h_init: None,
            fixed: None,
            reuse: if M::TABLEAU.exact_jacobian {
                EVERY_STEP
            } else {
                JacobianReuse::default()
            },
            t: 0.0,
            t_prev: 0.0,
            t_stop: 0.0,
            h: 0.0,
            y: Vec::new(),
            y_prev: Vec::new(),
            y_new: Vec::new(),
            k: Default::default(),
            ytmp: Vec::new(),
            f0: Vec::new(),
            f0_valid: false,
            f_prev: Vec::new(),
            ft: Vec::new(),
            ft_dt: f64::NAN,
            ft_early: false,
            jac: DMatrix::zeros(0, 0),
            jac_t: f64::NAN,
            lu: DenseLu::new(0),
            blocks: None,
            block_lu: None,
            chain: None,
            blocks_current: false,
            dense_current: false,
            factored_blocks: false,
            jac_age: usize::MAX,
            lu_h: f64::NAN,
            cont: Vec::new(),
            kinks: KinkCache::default(),
            stats: Stats::default(),
            ready: false,
            t_reach: 0.0,
            solver: LinearSolver::Auto,
            h_step: 0.0,
            controller: StepController::default(),
            h_acc: f64::NAN,
            err_acc: f64::NAN,
            method: PhantomData,
        }
    }

    /// The same scheme with a fixed step `h > 0` and no error control (for
    /// convergence studies); steps are still clamped to kinks and the stop
    /// time (a W-method still reuses its Jacobian for `max_age` steps).
    ///
    /// ```
    /// use stickslip::integrate::Rodas4;
    /// assert!(Rodas4::fixed_step(0.01).is_ok());
    /// assert!(Rodas4::fixed_step(-0.01).is_err());
    /// ```
    pub fn fixed_step(h: f64) -> Result<Self> {
        positive("h", h)?;
        let mut r = Self::new(Tolerances {
            rtol: 1e-3,
            atol: 1e-6,
        });
        r.fixed = Some(h);
        Ok(r)
    }

    /// Limits the step size to `h_max > 0`.
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// let tol = Tolerances::new(1e-6, 1e-9)?;
    /// assert!(Rodas4::new(tol).with_max_step(0.1).is_ok());
    /// assert!(Rodas4::new(tol).with_max_step(f64::NAN).is_err());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_max_step(self, h_max: f64) -> Result<Self> {
        positive("h_max", h_max)?;
        Ok(Self { h_max, ..self })
    }

    /// Starts with step `h0 > 0` instead of the automatic choice.
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// let tol = Tolerances::new(1e-6, 1e-9)?;
    /// assert!(Rodas4::new(tol).with_initial_step(1e-4).is_ok());
    /// assert!(Rodas4::new(tol).with_initial_step(0.0).is_err());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_initial_step(self, h0: f64) -> Result<Self> {
        positive("h0", h0)?;
        Ok(Self {
            h_init: Some(h0),
            ..self
        })
    }

    /// Solves the linear systems with `solver` (default [`LinearSolver::Auto`]).
    ///
    /// ```
    /// use stickslip::integrate::{LinearSolver, Rodas4, Tolerances};
    /// let rodas = Rodas4::new(Tolerances::new(1e-6, 1e-9)?);
    /// assert_eq!(rodas.linear_solver(), LinearSolver::Auto);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_linear_solver(self, solver: LinearSolver) -> Self {
        Self { solver, ..self }
    }

    /// The linear solver setting.
    pub fn linear_solver(&self) -> LinearSolver {
        self.solver
    }

    /// Chooses the step-size controller (default [`StepController::default`]).
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, StepController, Tolerances};
    /// let rodas = Rodas4::new(Tolerances::new(1e-6, 1e-9)?)
    ///     .with_step_controller(StepController::Standard);
    /// assert_eq!(rodas.step_controller(), StepController::Standard);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_step_controller(self, controller: StepController) -> Self {
        Self { controller, ..self }
    }

    /// The step-size controller setting.
    pub fn step_controller(&self) -> StepController {
        self.controller
    }

    /// Whether the current run solves its linear systems by block-tridiagonal
    /// elimination (after [`Integrator::init`] on a system with that structure
    /// and [`LinearSolver::Auto`]).
    pub fn uses_block_solver(&self) -> bool {
        self.blocks.is_some()
    }

    /// Sets the reuse policy (checked by the W-method's `with_reuse`).
    pub(crate) fn set_reuse(self, reuse: JacobianReuse) -> Self {
        Self { reuse, ..self }
    }

    /// Caps the proposed size of the next step at `h` (the columns' error
    /// test of `periodic::Rodas4Variational`); no effect with fixed steps.
    pub(crate) fn limit_next_step(&mut self, h: f64) {
        if self.fixed.is_none() && h > 0.0 {
            self.h = self.h.min(h);
        }
    }

    /// How [`Self::solve_interleaved_with_step_factors`] solves when the
    /// step's block factors are the velocity-condensed ones (until the next
    /// `init`, which resets it to the default).
    pub(crate) fn set_interleaved_solve(&mut self, how: InterleavedSolve) {
        if let Some(b) = &mut self.block_lu {
            b.set_interleaved_solve(how);
        }
    }

    /// The error tolerances, and whether the steps are fixed (no error control).
    pub(crate) fn error_control(&self) -> Option<Tolerances> {
        self.fixed.is_none().then_some(self.tol)
    }

    /// Solves `E x = rhs` in place with the factors of the last accepted
    /// step, `E = I/(hγ) − J(t₀, y₀)` (block or dense, as the step used), for
    /// `W` right-hand sides stored interleaved (entry `r` of right-hand side
    /// `c` at `rhs[r W + c]`);
    /// `scratch` (length `dim`) carries one right-hand side through the dense
    /// factors when the step did not use the block factors.
    pub(crate) fn solve_interleaved_with_step_factors<const W: usize>(
        &self,
        rhs: &mut [f64],
        scratch: &mut [f64],
    ) {
        match (&self.block_lu, self.factored_blocks) {
            (Some(blu), true) => blu.solve_interleaved::<W>(rhs, scratch),
            _ => {
                for c in 0..W {
                    for (r, s) in scratch.iter_mut().enumerate() {
                        *s = rhs[r * W + c];
                    }
                    self.lu.solve(scratch);
                    for (r, s) in scratch.iter().enumerate() {
                        rhs[r * W + c] = *s;
                    }
                }
            }
        }
    }

    /// Dense Jacobian and LU buffers of size `n` (allocated once, on the
    /// first need: at `init` in dense mode, at the first fallback in block mode).
    fn ensure_dense(&mut self, n: usize) {
        if self.jac.nrows() != n {
            self.jac = DMatrix::zeros(n, n);
            self.lu = DenseLu::new(n);
        }
    }

    /// `F(t, y)` at the step start if not known, and a Jacobian there if the
    /// reuse policy asks for one (every step for the exact-Jacobian methods).
    /// A system that writes the chain form gets one call for `F`, `J` and,
    /// for the exact-Jacobian methods, `F(t + δ, y)` of `∂F/∂t`
    /// ([`OdeJacobian::rhs_and_chain_jacobian`]); [`Self::time_derivative`]
    /// takes that or evaluates its own.
    fn prepare<S: OdeJacobian + ?Sized>(&mut self, sys: &S) {
        if !self.f0_valid && self.jac_age >= self.reuse.max_age {
            if let Some(c) = &mut self.chain {
                // F, F(t + δ) for ∂F/∂t (the widest δ of `time_derivative`)
                // and the chain form in one pass: each contact's law once
                let (t1, dt) = ft_width(self.t, f64::INFINITY);
                let later = M::TABLEAU.exact_jacobian.then_some((t1, &mut self.ft[..]));
                let written = sys.rhs_and_chain_jacobian(self.t, &self.y, &mut self.f0, c, later);
                self.stats.rhs_evals += 1;
                self.f0_valid = true;
                if written {
                    self.jacobian_written(true);
                    if M::TABLEAU.exact_jacobian {
                        for (d, f) in self.ft.iter_mut().zip(&self.f0) {
                            *d = (*d - f) / dt;
                        }
                        self.ft_dt = dt;
                        self.ft_early = true;
                    }
                    return;
                }
                self.chain = None;
            }
        }
        if !self.f0_valid {
            sys.rhs(self.t, &self.y, &mut self.f0);
            self.stats.rhs_evals += 1;
            self.f0_valid = true;
        }
        if self.jac_age >= self.reuse.max_age {
            self.evaluate_jacobian(sys);
        }
    }

    /// A fresh Jacobian `J(t, y)`; the factorisation and `∂F/∂t` are then stale.
    fn evaluate_jacobian<S: OdeJacobian + ?Sized>(&mut self, sys: &S) {
        if let Some(c) = &mut self.chain {
            if sys.chain_jacobian(self.t, &self.y, c) {
                self.jacobian_written(true);
                return;
            }
            // the system does not write the chain form: blocks from now on
            self.chain = None;
        }
        let written = match &mut self.blocks {
            Some(b) => sys.block_jacobian(self.t, &self.y, b),
            None => false,
        };
        if !written {
            if self.blocks.is_some() {
                // the system reports a structure but does not fill it: dense from now on
                self.blocks = None;
                self.block_lu = None;
            }
            self.ensure_dense(self.y.len());
            sys.jacobian(self.t, &self.y, &mut self.jac);
        }
        self.jacobian_written(false);
        self.dense_current = !written;
    }

    /// The bookkeeping of a fresh Jacobian at `(t, y)`, written in the chain
    /// form (`chain`), in the block store or densely: the factorisation and
    /// `∂F/∂t` are then stale.
    fn jacobian_written(&mut self, chain: bool) {
        self.blocks_current = !chain && self.blocks.is_some();
        if chain {
            self.dense_current = false;
        }
        self.stats.jacobian_evals += 1;
        self.jac_age = 0;
        self.jac_t = self.t;
        self.lu_h = f64::NAN;
        self.ft_dt = f64::NAN;
        self.ft_early = false;
    }

    /// `∂F/∂t(t, y) ≈ (F(t + δ, y) − F(t, y)) / δ` with `rodas.f`'s
    /// `δ = √(u · max(1e−5, |t|))`, shortened to stay inside the step of size
    /// `h` (which ends on the next kink at the latest, so `F` is smooth on
    /// `[t, t + δ]`). Recomputed only if a shorter step needs a shorter `δ`.
    /// Nothing for a W-method (autonomous in `(y, t)` with `W = [[J, 0], [0, 0]]`).
    ///
    /// At the step start [`Self::prepare`] may have evaluated `F(t + δ, y)`
    /// with `F(t, y)` and `J` (`ft_early`) for the widest `δ`; the first
    /// attempt then takes it if that `δ` is the one it would choose, and it
    /// counts as one right-hand side from then on (the same statistics,
    /// steps and bits as without it).
    fn time_derivative<S: OdeJacobian + ?Sized>(&mut self, sys: &S, h: f64) {
        if !M::TABLEAU.exact_jacobian {
            return;
        }
        if std::mem::take(&mut self.ft_early) {
            let (_, dt) = ft_width(self.t, f64::INFINITY);
            if ft_width(self.t, h) == (self.t + dt, dt) {
                self.stats.rhs_evals += 1;
                return;
            }
            self.ft_dt = f64::NAN;
        }
        if self.ft_dt <= 0.5 * h {
            return; // still valid (NaN compares false: not computed yet)
        }
        let (t1, dt) = ft_width(self.t, h);
        sys.rhs(t1, &self.y, &mut self.ft);
        self.stats.rhs_evals += 1;
        for (d, f) in self.ft.iter_mut().zip(&self.f0) {
            *d = (*d - f) / dt;
        }
        self.ft_dt = dt;
    }

    /// Factors `E = I/(hγ) − J` (unless it is factored for this `h` and this
    /// Jacobian already); `false` if it is singular.
    fn factor(&mut self, h: f64) -> bool {
        if self.lu_h == h {
            return true;
        }
        self.lu_h = f64::NAN;
        let fac = 1.0 / (h * M::TABLEAU.gamma);
        self.stats.lu_factorisations += 1;
        if let (Some(c), Some(blu), Some(b)) = (&self.chain, &mut self.block_lu, &mut self.blocks) {
            if !self.blocks_current {
                // the condensation straight from the chain form; if it fails,
                // the block store from the same entries decides below
                if blu.factor_chain_shifted(fac, c).is_ok() {
                    self.factored_blocks = true;
                    self.lu_h = h;
                    return true;
                }
                if c.write_blocks(b).is_err() {
                    return false;
                }
                self.blocks_current = true;
            }
        }
        if let (Some(b), Some(blu)) = (&self.blocks, &mut self.block_lu) {
            if blu.factor_shifted(fac, b).is_ok() {
                self.factored_blocks = true;
                self.lu_h = h;
                return true;
            }
            // singular or unstable without pivoting across blocks: dense LU
            // with partial pivoting decides (buffers allocated on first use)
            let n = b.dim();
            if self.jac.nrows() != n {
                self.jac = DMatrix::zeros(n, n);
                self.lu = DenseLu::new(n);
            }
            if !self.dense_current {
                b.write_dense(&mut self.jac);
                self.dense_current = true;
            }
        }
        self.factored_blocks = false;
        let jac = &self.jac;
        let ok = self
            .lu
            .factor_with(|i, j| {
                if i == j {
                    fac - jac[(i, j)]
                } else {
                    -jac[(i, j)]
                }
            })
            .is_ok();
        if ok {
            self.lu_h = h;
        }
        ok
    }

    /// The stages for step `h` with `E` factored: new state into `y_new`;
    /// returns the error norm (non-finite on overflow).
    #[allow(clippy::needless_range_loop)] // several arrays at the same index
    fn attempt<S: OdeJacobian + ?Sized>(&mut self, sys: &S, h: f64) -> f64 {
        let tab = &M::TABLEAU;
        let n = self.y.len();
        let k = self.k.as_mut();
        for s in 0..tab.stages {
            let (done, rest) = k.split_at_mut(s);
            let ks = &mut rest[0];
            // stage argument y₀ + Σ a_sj k_j and right-hand side F there
            if s == 0 {
                ks.copy_from_slice(&self.f0);
            } else {
                let mut terms = Terms::default();
                for (kj, &a) in done.iter().zip(&tab.a[s]) {
                    if a != 0.0 {
                        terms.push(a, kj);
                    }
                }
                terms.accumulate(&mut self.ytmp, Some(&self.y));
                sys.rhs(self.t + tab.nodes[s] * h, &self.ytmp, ks);
            }
            // + Σ (c_sj / h) k_j + h γ_s ∂F/∂t, then solve E k_s = …
            let mut terms = Terms::default();
            for (kj, &c) in done.iter().zip(&tab.c[s]) {
                terms.push(c / h, kj);
            }
            if tab.gamma_i[s] != 0.0 {
                terms.push(h * tab.gamma_i[s], &self.ft);
            }
            terms.accumulate(ks, None);
            match (&self.block_lu, self.factored_blocks) {
                (Some(blu), true) => blu.solve_in_place(ks),
                _ => self.lu.solve(ks),
            }
        }
        self.stats.rhs_evals += tab.stages - 1;
        let k = self.k.as_ref();
        match &tab.solution {
            Solution::StifflyAccurate => {
                // y₁ = Y_s + k_s (ytmp holds the argument of the last stage)
                let last = &k[tab.stages - 1];
                for i in 0..n {
                    self.y_new[i] = self.ytmp[i] + last[i];
                }
                if self.y_new.iter().any(|v| !v.is_finite()) {
                    return f64::NAN;
                }
                error_norm(last, &self.y, &self.y_new, &self.tol)
            }
            Solution::Weights { m, e } => {
                let mut sum = 0.0;
                for i in 0..n {
                    let mut y1 = self.y[i];
                    let mut err = e[0] * k[0][i];
                    y1 += m[0] * k[0][i];
                    for j in 1..tab.stages {
                        y1 += m[j] * k[j][i];
                        err += e[j] * k[j][i];
                    }
                    self.y_new[i] = y1;
                    let w = self.tol.atol + self.tol.rtol * self.y[i].abs().max(y1.abs());
                    sum += (err / w) * (err / w);
                }
                if !sum.is_finite() || self.y_new.iter().any(|v| !v.is_finite()) {
                    return f64::NAN;
                }
                (sum / n.max(1) as f64).sqrt()
            }
        }
    }

    /// The factor of the next step after an accepted step of size `h` with
    /// error norm `err ≤ 1`, from the standard factor `fac` (both clamped to
    /// `[0.2, 6]`); records `h` and `err` as the history of the next one.
    ///
    /// * [`StepController::Predictive`]: Gustafsson's predictive controller
    ///   as in `radau5.f` (`PRED`), Hairer & Wanner II sec. IV.8:
    ///   `fac_G = 0.9 (h_n / h_{n−1}) (err_{n−1} / err_n²)^{1/(q̂+1)}`, and the
    ///   smaller of `fac_G` and `fac` is taken (`err_{n−1}` floored at 1e-2).
    /// * [`StepController::Pi`]: the PI controller of Gustafsson, Lundh &
    ///   Söderlind (BIT 28, 1988), `fac = 0.9 err_n^{−0.7/k} err_{n−1}^{0.4/k}`,
    ///   `k = q̂ + 1`.
    fn accepted_factor(&mut self, fac: f64, h: f64, err: f64) -> f64 {
        // −1/(q̂+1)
        let e = M::TABLEAU.error_exponent;
        let have = self.h_acc.is_finite() && self.err_acc.is_finite();
        let out = match self.controller {
            StepController::Standard => fac,
            StepController::Predictive if have => {
                let g = 0.9 * (h / self.h_acc) * (err * err / self.err_acc).powf(e);
                if g.is_finite() {
                    fac.min(g.clamp(0.2, 6.0))
                } else {
                    fac
                }
            }
            StepController::Pi if have && err > 0.0 => {
                let g = 0.9 * err.powf(0.7 * e) * self.err_acc.powf(-0.4 * e);
                if g.is_finite() {
                    g.clamp(0.2, 6.0)
                } else {
                    fac
                }
            }
            StepController::Predictive | StepController::Pi => fac,
        };
        self.h_acc = h;
        self.err_acc = err.max(1e-2);
        out
    }

    /// Forgets the controller history (after `init`, `retake`, `jump`).
    fn reset_controller(&mut self) {
        self.h_acc = f64::NAN;
        self.err_acc = f64::NAN;
    }

    /// Accepts the attempted step of size `h`: dense output, state, time
    /// (and `F` at the new point for the Hermite dense output).
    fn accept<S: OdeJacobian + ?Sized>(&mut self, sys: &S, h: f64, next_kink: Option<f64>) {
        let tab = &M::TABLEAU;
        if let DenseOutput::Weights { rows, stages, d } = &tab.dense {
            for (c, w) in self.cont.iter_mut().zip(&d[..*rows]) {
                c.fill(0.0);
                for (kj, &dj) in self.k.as_ref().iter().zip(&w[..*stages]) {
                    for (a, kv) in c.iter_mut().zip(kj) {
                        *a += dj * kv;
                    }
                }
            }
        }
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_new);
        self.t_prev = self.t;
        // land exactly on the stop time or the kink the step was clamped to
        let end = self.t + h;
        let close = |a: f64| (end - a).abs() <= 4.0 * f64::EPSILON * a.abs().max(1.0);
        self.t = if close(self.t_stop) {
            self.t_stop
        } else {
            next_kink.filter(|&k| close(k)).unwrap_or(end)
        };
        self.t_reach = self.t_reach.max(self.t);
        if let DenseOutput::Hermite = tab.dense {
            std::mem::swap(&mut self.f_prev, &mut self.f0);
            sys.rhs(self.t, &self.y, &mut self.f0);
            self.stats.rhs_evals += 1;
            self.f0_valid = true;
        } else {
            self.f0_valid = false;
        }
        self.jac_age = self.jac_age.saturating_add(1);
        self.stats.accepted += 1;
        self.h_step = h;
    }
}

/// How the adaptive Rosenbrock methods choose the next step size.
///
/// All three reject a step with error norm `err > 1` and retry with
/// `h · clamp(0.9 err^(−1/(q̂+1)), 0.2, 6)`, never grow the step right after a
/// rejection, and clamp every factor to `[0.2, 6]`; they differ after an
/// accepted step.
///
/// ```
/// use stickslip::integrate::{Rodas4, StepController, Tolerances};
/// let rodas = Rodas4::new(Tolerances::new(1e-6, 1e-9)?)
///     .with_step_controller(StepController::Predictive);
/// assert_eq!(rodas.step_controller(), StepController::Predictive);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum StepController {
    /// The elementary controller `h · clamp(0.9 err^(−1/(q̂+1)), 0.2, 6)`
    /// (`rodas.f`).
    #[default]
    Standard,
    /// Gustafsson's predictive controller (Hairer & Wanner II sec. IV.8,
    /// `radau5.f` option `PRED`): the smaller of the standard factor and
    /// `0.9 (h_n / h_{n−1}) (err_{n−1} / err_n²)^{1/(q̂+1)}`.
    Predictive,
    /// The PI controller of Gustafsson, Lundh & Söderlind (BIT 28, 1988):
    /// `0.9 err_n^{−0.7/(q̂+1)} err_{n−1}^{0.4/(q̂+1)}`.
    Pi,
}

/// How [`Rodas4`] solves its linear systems `(I/(hγ) − J) k = r`.
///
/// ```
/// use stickslip::integrate::{LinearSolver, Rodas4, Tolerances};
/// let dense = Rodas4::new(Tolerances::new(1e-6, 1e-9)?).with_linear_solver(LinearSolver::Dense);
/// assert_eq!(dense.linear_solver(), LinearSolver::Dense);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum LinearSolver {
    /// Use the structure the system reports
    /// ([`OdeJacobian::jacobian_structure`]): `O(N)` block-tridiagonal
    /// elimination for chains (falling back to dense LU for a step whose block
    /// elimination is singular or unstable), dense LU otherwise.
    #[default]
    Auto,
    /// Always dense LU with partial pivoting, `O(dim³)` per factorisation.
    Dense,
}

// Coefficients of `rodas.f`, subroutine ROCOE, METH = 1 (Hairer & Wanner),
// digit for digit (trailing zeros included, hence `excessive_precision`).
/// Diagonal `γ` of the method.
pub(crate) const GAMMA: f64 = 0.25;
/// Nodes `α_i` (`C2, C3, C4` of `rodas.f`; the last two stages sit at `t₀ + h`).
pub(crate) const ALPHA: [f64; 6] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// `γ_i = Σ_j γ_ij` multiplying `h ∂F/∂t` (`D1..D4`; zero for stages 5, 6).
pub(crate) const GAMMA_I: [f64; 6] = [0.25, -0.1043, 0.1035, -0.3620000000000023e-1, 0.0, 0.0];
/// `a_ij` of the transformed form (`A21..A54`; row 6 is row 5 plus `k_5`).
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
pub(crate) const A: [[f64; 5]; 6] = [
    [0.0; 5],
    [0.1544000000000000e+1, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [0.3314825187068521e+1, 0.2896124015972201e+1, 0.9986419139977817, 0.0, 0.0],
    [0.1221224509226641e+1, 0.6019134481288629e+1, 0.1253708332932087e+2, -0.6878860361058950, 0.0],
    [0.1221224509226641e+1, 0.6019134481288629e+1, 0.1253708332932087e+2, -0.6878860361058950, 1.0],
];
/// `c_ij` of the transformed form (`C21..C65`), multiplying `k_j / h`.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
pub(crate) const C: [[f64; 5]; 6] = [
    [0.0; 5],
    [-0.5668800000000000e+1, 0.0, 0.0, 0.0, 0.0],
    [-0.2430093356833875e+1, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -0.9594562251023355e+1, -0.2047028614809616e+2, 0.0, 0.0],
    [0.7496443313967647e+1, -0.1024680431464352e+2, -0.3399990352819905e+2, 0.1170890893206160e+2, 0.0],
    [0.8083246795921522e+1, -0.7981132988064893e+1, -0.3152159432874371e+2, 0.1631930543123136e+2,
        -0.6058818238834054e+1],
];
/// Dense output weights `d_ij` (`D21..D25`, `D31..D35`): `cont_{2,3} = Σ_{j≤5} d_ij k_j`.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
pub(crate) const DENSE: [[f64; 5]; 2] = [
    [0.1012623508344586e+2, -0.7487995877610167e+1, -0.3480091861555747e+2, -0.7992771707568823e+1,
        0.1025137723295662e+1],
    [-0.6762803392801253, 0.6087714651680015e+1, 0.1643084320892478e+2, 0.2476722511418386e+2,
        -0.6594389125716872e+1],
];

/// The coefficients of RODAS4 for the [`Rosenbrock`] engine ([`Rodas4`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Rodas4Tableau;

impl RosenbrockMethod for Rodas4Tableau {
    type Stages = [Vec<f64>; 6];
    const TABLEAU: Tableau = Tableau::stiffly_accurate(
        6,
        GAMMA,
        pad(&ALPHA),
        pad(&GAMMA_I),
        pad_rows(&A),
        pad_rows(&C),
        (2, 5, pad_rows(&DENSE)),
        3.0,
    );
}

/// Adaptive RODAS4 (Hairer & Wanner): a 6-stage, L-stable, stiffly accurate
/// Rosenbrock method of order 4 with an embedded order-3 error estimate and
/// 3rd-order dense output, for stiff systems (e.g. LuGre contacts with large
/// bristle stiffness).
///
/// Each step evaluates the analytic Jacobian of [`OdeJacobian`](crate::system::OdeJacobian) once and
/// `∂F/∂t` by one forward difference, factors `I/(hγ) − J` once (again after a
/// rejection), and costs 5 more right-hand-side evaluations; no Newton
/// iteration is involved. For systems that report a block-tridiagonal
/// Jacobian ([`OdeJacobian::jacobian_structure`], e.g. the chains) the
/// factorisation and solves are `O(N)` block eliminations
/// ([`BlockTridiagonalLu`](super::BlockTridiagonalLu)); see [`LinearSolver`]. Steps end exactly on the system's kinks and the stop
/// time. Step-size control: `h ← h · clamp(0.9 · err^(−1/4), 0.2, 6)`, a step
/// is rejected if `err > 1`; a singular iteration matrix halves `h`.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Integrator, Rodas4, Tolerances};
/// use stickslip::system::{OdeJacobian, OdeSystem};
/// /// y' = −1000 (y − cos t): stiff, y follows cos t after a fast transient.
/// struct Stiff;
/// impl OdeSystem for Stiff {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = -1000.0 * (y[0] - t.cos()); }
/// }
/// impl OdeJacobian for Stiff {
///     fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) { jac[(0, 0)] = -1000.0; }
/// }
/// let mut rodas = Rodas4::new(Tolerances::new(1e-6, 1e-6)?);
/// // `Integrator<S>` is generic in the system: name it once for the accessors
/// let rodas: &mut dyn Integrator<Stiff> = &mut rodas;
/// rodas.init(&Stiff, 0.0, &[0.0], 10.0)?;
/// while rodas.t() < 10.0 {
///     rodas.step(&Stiff)?;
/// }
/// // y ≈ cos t + sin t / 1000 once the transient has died out
/// let exact = 10f64.cos() + 1e3 * 10f64.sin() / (1e6 + 1.0);
/// assert!((rodas.state()[0] - exact).abs() < 1e-5);
/// // explicit methods are stable only for h < 3.3/1000: more than 3000 steps
/// assert!(rodas.stats().accepted < 500);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub type Rodas4 = Rosenbrock<Rodas4Tableau>;

impl Rosenbrock<Rodas4Tableau> {
    /// The last accepted step, for linear equations integrated alongside it
    /// with the same factors (the variational columns of
    /// `periodic::Rodas4Variational`): `(t₀, h, y₀, k₁..k₆, δ)` with `δ` the
    /// width of the forward difference of `∂F/∂t` the step used. Valid until
    /// the next `step`, `retake` or `init`.
    pub(crate) fn last_step(&self) -> (f64, f64, &[f64], &[Vec<f64>; 6], f64) {
        (self.t_prev, self.h_step, &self.y_prev, &self.k, self.ft_dt)
    }
}

impl<M: RosenbrockMethod, S: OdeJacobian + ?Sized> Integrator<S> for Rosenbrock<M> {
    fn init(&mut self, sys: &S, t0: f64, y0: &[f64], t_stop: f64) -> Result<()> {
        let tab = &M::TABLEAU;
        let n = sys.dim();
        check_start(n, t0, y0, t_stop)?;
        if self.fixed.is_none() {
            self.tol.check()?;
        }
        self.ready = false;
        self.y = y0.to_vec();
        self.y_prev = y0.to_vec();
        self.y_new = vec![0.0; n];
        for k in self.k.as_mut() {
            *k = vec![0.0; n];
        }
        self.ytmp = vec![0.0; n];
        self.f0 = vec![0.0; n];
        let hermite = matches!(tab.dense, DenseOutput::Hermite);
        self.f_prev = vec![0.0; if hermite { n } else { 0 }];
        self.ft = vec![0.0; if tab.exact_jacobian { n } else { 0 }];
        self.ft_dt = f64::NAN;
        self.ft_early = false;
        self.jac_t = f64::NAN;
        self.blocks = match self.solver {
            LinearSolver::Auto => {
                BlockTridiagonal::with_structure(sys.jacobian_structure()).filter(|b| b.dim() == n)
            }
            LinearSolver::Dense => None,
        };
        self.block_lu = self
            .blocks
            .as_ref()
            .and_then(|b| BlockTridiagonalLu::new(b.structure()).ok());
        self.chain = self
            .block_lu
            .as_ref()
            .and_then(|lu| ChainJacobian::with_structure(lu.structure()));
        self.blocks_current = false;
        if self.block_lu.is_none() {
            self.blocks = None;
            self.ensure_dense(n);
        } else {
            // no dense buffers unless a block factorisation ever fails
            self.jac = DMatrix::zeros(0, 0);
            self.lu = DenseLu::new(0);
        }
        self.dense_current = false;
        self.factored_blocks = false;
        self.jac_age = usize::MAX;
        self.lu_h = f64::NAN;
        let rows = match tab.dense {
            DenseOutput::Weights { rows, .. } => rows,
            DenseOutput::Hermite => 0,
        };
        self.cont = (0..rows).map(|_| vec![0.0; n]).collect();
        self.t = t0;
        self.t_prev = t0;
        self.t_stop = t_stop;
        self.t_reach = t0;
        self.stats = Stats::default();
        self.kinks.reset();
        self.reset_controller();
        sys.rhs(t0, &self.y, &mut self.f0);
        self.stats.rhs_evals += 1;
        self.f0_valid = true;
        if hermite {
            self.f_prev.copy_from_slice(&self.f0);
        }
        if let Some(i) = self.f0.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "initial state",
                value: self.f0[i],
                reason: "the right-hand side is not finite there",
            });
        }
        self.h = match (self.fixed, self.h_init) {
            (Some(h), _) | (None, Some(h)) => h,
            (None, None) => {
                let [k1, k2, ..] = self.k.as_mut() else {
                    return Err(Error::NotInitialised {
                        what: "Rosenbrock stages",
                    });
                };
                let h = initial_step(
                    sys,
                    t0,
                    &self.y,
                    &self.f0,
                    t_stop - t0,
                    tab.start_order,
                    &self.tol,
                    k1,
                    k2,
                );
                self.stats.rhs_evals += 1;
                h
            }
        }
        .min(self.h_max);
        self.ready = true;
        Ok(())
    }

    fn step(&mut self, sys: &S) -> Result<()> {
        check_system("step", self.ready, self.y.len(), sys.dim())?;
        // a retake may reach the end of this step, not of an earlier one
        self.t_reach = self.t;
        if self.t >= self.t_stop {
            return Ok(());
        }
        if at_stop(self.t, self.t_stop) {
            // the stop time lies a few ulps ahead (behind a kink): stretch the
            // last step onto it (its dense output covers that far)
            self.t = self.t_stop;
            return Ok(());
        }
        let next_kink = self.kinks.get(sys, self.t);
        // F, J (and ∂F/∂t below) at the step start serve every attempt
        self.prepare(sys);
        let mut rejected = false;
        let mut singular = 0;
        loop {
            let h = clamp_step(self.t, self.h.min(self.h_max), self.t_stop, next_kink);
            if h < h_min(self.t) {
                return Err(Error::StepSizeTooSmall { t: self.t, h });
            }
            if !self.factor(h) {
                // singular iteration matrix: halve the step (rodas.f gives up after 5)
                singular += 1;
                self.stats.rejected += 1;
                if self.fixed.is_some() || singular >= 5 {
                    return Err(Error::SingularMatrix { t: self.t, h });
                }
                // a reused Jacobian may be the cause: a fresh one for the retry
                if self.jac_age > 0 {
                    self.evaluate_jacobian(sys);
                }
                self.h = 0.5 * h;
                rejected = true;
                continue;
            }
            self.time_derivative(sys, h);
            let err = self.attempt(sys, h);
            if !err.is_finite() {
                if self.fixed.is_some() {
                    return Err(Error::NonFinite { t: self.t });
                }
                // a non-finite trial: shrink hard, and give up if that does not help
                self.stats.rejected += 1;
                if self.jac_age > 0 {
                    self.evaluate_jacobian(sys);
                }
                self.h = 0.1 * h;
                if self.h < h_min(self.t) {
                    return Err(Error::NonFinite { t: self.t });
                }
                rejected = true;
                continue;
            }
            if let Some(hf) = self.fixed {
                self.accept(sys, h, next_kink);
                // a step shortened onto a kink or the stop time does not shrink the next one
                self.h = hf;
                return Ok(());
            }
            // h_new = h · clamp(0.9 err^(−1/(q̂+1)), 0.2, 6)
            let fac = if err == 0.0 {
                6.0
            } else {
                (0.9 * err.powf(M::TABLEAU.error_exponent)).clamp(0.2, 6.0)
            };
            if err <= 1.0 {
                let fac = self.accepted_factor(fac, h, err);
                self.accept(sys, h, next_kink);
                // no increase right after a rejection (rodas.f)
                let fac = if rejected { fac.min(1.0) } else { fac };
                // a small proposed increase keeps h (and the factorisation)
                self.h = if (1.0..self.reuse.h_ratio).contains(&fac) {
                    h
                } else {
                    h * fac
                }
                .min(self.h_max);
                return Ok(());
            }
            self.stats.rejected += 1;
            rejected = true;
            // a reused Jacobian may be the cause: a fresh one for the retry
            if self.jac_age > 0 {
                self.evaluate_jacobian(sys);
            }
            self.h = h * fac;
        }
    }

    fn retake(&mut self, sys: &S, t_end: f64) -> Result<()> {
        check_system("retake", self.ready, self.y.len(), sys.dim())?;
        check_retake(t_end, self.t_prev, self.t.max(self.t_reach))?;
        std::mem::swap(&mut self.y, &mut self.y_prev);
        if let DenseOutput::Hermite = M::TABLEAU.dense {
            std::mem::swap(&mut self.f0, &mut self.f_prev);
        }
        self.t = self.t_prev;
        if M::TABLEAU.exact_jacobian {
            // F, J and ∂F/∂t normally still hold their values at (t_prev,
            // y_prev), unless a failed step has replaced them since
            if self.jac_t != self.t {
                self.f0_valid = false;
                self.jac_age = usize::MAX;
                self.prepare(sys);
            }
        } else if self.jac_age == usize::MAX {
            // W is any approximation of J: the current one serves
            self.evaluate_jacobian(sys);
        }
        let h = t_end - self.t;
        if !self.factor(h) {
            return Err(Error::SingularMatrix { t: self.t, h });
        }
        self.time_derivative(sys, h);
        if !self.attempt(sys, h).is_finite() {
            return Err(Error::NonFinite { t: self.t });
        }
        self.stats.accepted -= 1; // the replaced step no longer counts
        self.jac_age = self.jac_age.saturating_sub(1);
        self.accept(sys, h, None);
        self.t = t_end;
        self.kinks.reset();
        self.reset_controller();
        Ok(())
    }

    fn jump(&mut self, sys: &S, y: &[f64]) -> Result<()> {
        check_system("jump", self.ready, self.y.len(), sys.dim())?;
        check_start(sys.dim(), self.t, y, self.t_stop.max(self.t + 1.0))?;
        self.y.copy_from_slice(y);
        // F, J and ∂F/∂t belong to the old state: recompute at the next step
        self.f0_valid = false;
        self.jac_t = f64::NAN;
        self.jac_age = usize::MAX;
        self.lu_h = f64::NAN;
        self.reset_controller();
        Ok(())
    }
}

impl<M: RosenbrockMethod> Stepper for Rosenbrock<M> {
    fn t(&self) -> f64 {
        self.t
    }
    fn t_prev(&self) -> f64 {
        self.t_prev
    }
    fn t_stop(&self) -> f64 {
        self.t_stop
    }
    fn state(&self) -> &[f64] {
        &self.y
    }
    /// The method's dense output: its own weights (`rodas.f` `CONTRO`:
    /// `y(t₀ + θh) = (1−θ) y₀ + θ (y₁ + (1−θ)(cont₀ + θ (cont₁ + …)))`), or
    /// for a W-method the cubic Hermite interpolation of `(y_prev, F_prev)`
    /// and `(y, F)` (order 3; after a [`Integrator::jump`] the end slope is
    /// that of the state before the jump).
    #[allow(clippy::needless_range_loop)] // several arrays at the same index
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<()> {
        if !self.ready {
            return Err(Error::NotInitialised {
                what: "dense output",
            });
        }
        check_dense(t, self.t_prev, self.t, out.len(), self.y.len())?;
        let h = self.t - self.t_prev;
        if h == 0.0 {
            out.copy_from_slice(&self.y);
            return Ok(());
        }
        let s = (t - self.t_prev) / h;
        match M::TABLEAU.dense {
            DenseOutput::Weights { .. } => {
                let s1 = 1.0 - s;
                let Some((last, inner)) = self.cont.split_last() else {
                    return Err(Error::NotInitialised {
                        what: "dense output",
                    });
                };
                for i in 0..out.len() {
                    let mut c = last[i];
                    for cr in inner.iter().rev() {
                        c = cr[i] + s * c;
                    }
                    out[i] = s1 * self.y_prev[i] + s * (self.y[i] + s1 * c);
                }
            }
            DenseOutput::Hermite => {
                let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
                let h10 = s * (1.0 - s) * (1.0 - s);
                let h01 = s * s * (3.0 - 2.0 * s);
                let h11 = s * s * (s - 1.0);
                for i in 0..out.len() {
                    out[i] = h00 * self.y_prev[i]
                        + h10 * h * self.f_prev[i]
                        + h01 * self.y[i]
                        + h11 * h * self.f0[i];
                }
            }
        }
        Ok(())
    }
    fn stats(&self) -> Stats {
        self.stats
    }
    fn set_stop_time(&mut self, t_stop: f64) -> Result<()> {
        self.t_stop = new_stop_time(self.ready, self.t, t_stop)?;
        Ok(())
    }
}

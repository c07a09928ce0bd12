//! RODAS5P: the L-stable, stiffly accurate Rosenbrock method of order 5(4)
//! of Steinebach, with a 4th-order dense output, for tight tolerances.
//!
//! Reference: G. Steinebach, *Construction of Rosenbrock–Wanner method Rodas5P
//! and numerical benchmarks within the Julia Differential Equations package*,
//! BIT Numer. Math. 63 (2023), 27. The coefficients are those of the
//! transformed form as tabulated in OrdinaryDiffEq.jl (`Rodas5PTableau`,
//! <https://github.com/SciML/OrdinaryDiffEq.jl>), the same form as
//! [`Rodas4`](super::Rodas4) (Hairer & Wanner, *Solving ODEs II*, sec. IV.7):
//!
//! ```text
//! E k_i = F(t₀ + α_i h, y₀ + Σ_{j<i} a_ij k_j) + Σ_{j<i} (c_ij / h) k_j + h γ_i ∂F/∂t(t₀, y₀),
//! E = I/(hγ) − J,   γ = 0.21193756319429014,   i = 1..8,
//! ```
//!
//! where the stages 6, 7, 8 sit at `t₀ + h` and stage `i + 1` starts from
//! stage `i`'s argument plus `k_i` (`i = 6, 7`); `y₁` is the argument of stage
//! 8 plus `k_8`, and `k_8` is the error estimate (the embedded solution is the
//! stage-8 argument, of order 4).

use nalgebra::DMatrix;

use super::block_lu::BlockTridiagonalLu;
use super::linalg::DenseLu;
use super::rosenbrock::LinearSolver;
use super::{
    at_stop, check_dense, check_retake, check_start, check_system, clamp_step, error_norm,
    initial_step, new_stop_time, Integrator, KinkCache, Stats, Stepper, Tolerances,
};
use crate::error::{positive, Error, Result};
use crate::system::{BlockTridiagonal, OdeJacobian};

/// Stages.
const S: usize = 8;
/// Diagonal `γ` of the method.
const GAMMA: f64 = 0.21193756319429014;
/// Nodes `α_i` (`c2..c5`; stages 6–8 at `t₀ + h`).
const ALPHA: [f64; S] = [
    0.0,
    0.6358126895828704,
    0.4095798393397535,
    0.9769306725060716,
    0.4288403609558664,
    1.0,
    1.0,
    1.0,
];
/// `γ_i` multiplying `h ∂F/∂t` (`d1..d5`; zero for stages 6–8).
const GAMMA_I: [f64; S] = [
    0.21193756319429014,
    -0.42387512638858027,
    -0.3384627126235924,
    1.8046452872882734,
    2.325825639765069,
    0.0,
    0.0,
    0.0,
];
/// `a_ij` of the transformed form (`a21..a65`; rows 7 and 8 add `k_6`, `k_7`).
#[rustfmt::skip]
const A: [[f64; S - 1]; S] = [
    [0.0; 7],
    [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [2.849394379747939, 0.45842242204463923, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-6.954028509809101, 2.489845061869568, -10.358996098473584, 0.0, 0.0, 0.0, 0.0],
    [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641, 0.0, 0.0, 0.0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
        0.030198172008377946, 0.0, 0.0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
        0.030198172008377946, 1.0, 0.0],
    [-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256,
        0.030198172008377946, 1.0, 1.0],
];
/// `c_ij` of the transformed form (`C21..C87`), multiplying `k_j / h`.
#[rustfmt::skip]
const C: [[f64; S - 1]; S] = [
    [0.0; 7],
    [-14.155112264123755, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [-17.97296035885952, -2.859693295451294, 0.0, 0.0, 0.0, 0.0, 0.0],
    [147.12150275711716, -1.41221402718213, 71.68940251302358, 0.0, 0.0, 0.0, 0.0],
    [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306, 0.0, 0.0, 0.0],
    [24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125,
        -0.6610691825249471, 0.0, 0.0],
    [30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783,
        -19.097331116725623, -28.087943162872662, 0.0],
    [37.80277123390563, -3.2571969029072276, 112.26918849496327, 66.9347231244047,
        -40.06618937091002, -54.66780262877968, -9.48861652309627],
];
/// Dense output weights (`h21..h48` of OrdinaryDiffEq.jl): `cont_r = Σ_j H[r][j] k_j`,
/// `y(t₀ + θh) = (1−θ) y₀ + θ (y₁ + (1−θ)(cont₁ + θ (cont₂ + θ cont₃)))`.
#[rustfmt::skip]
const DENSE: [[f64; S]; 3] = [
    [25.948786856663858, -2.5579724845846235, 10.433815404888879, -2.3679251022685204,
        0.524948541321073, 1.1241088310450404, 0.4272876194431874, -0.17202221070155493],
    [-9.91568850695171, -0.9689944594115154, 3.0438037242978453, -24.495224566215796,
        20.176138334709044, 15.98066361424651, -6.789040303419874, -6.710236069923372],
    [11.419903575922262, 2.8879645146136994, 72.92137995996029, 80.12511834622643,
        -52.072871366152654, -59.78993625266729, -0.15582684282751913, 4.883087185713722],
];

/// Smallest admissible step at time `t`.
#[inline]
fn h_min(t: f64) -> f64 {
    (1e-14 * t.abs().max(1.0)).max(16.0 * f64::EPSILON * t.abs())
}

/// Adaptive RODAS5P (Steinebach 2023): an 8-stage, L-stable, stiffly
/// accurate Rosenbrock method of order 5 with an embedded order-4 error
/// estimate and 4th-order dense output, for tight tolerances.
///
/// Each step evaluates the analytic Jacobian of [`OdeJacobian`] once and
/// `∂F/∂t` by one forward difference, factors `I/(hγ) − J` once (again after a
/// rejection), and costs 7 more right-hand-side evaluations and 8 solves. The
/// linear solver is chosen as for [`Rodas4`](super::Rodas4) ([`LinearSolver`]:
/// `O(N)` block elimination for the chains). Steps end exactly on the
/// system's kinks and the stop time. Step-size control:
/// `h ← h · clamp(0.9 · err^(−1/5), 0.2, 6)`, a step is rejected if
/// `err > 1`; a singular iteration matrix halves `h`.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Integrator, Rodas5p, Tolerances};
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
/// let mut rodas = Rodas5p::new(Tolerances::new(1e-6, 1e-6)?);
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
#[derive(Debug, Clone)]
pub struct Rodas5p {
    tol: Tolerances,
    h_max: f64,
    h_init: Option<f64>,
    fixed: Option<f64>,
    t: f64,
    t_prev: f64,
    t_stop: f64,
    /// Proposed size of the next step.
    h: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y_new: Vec<f64>,
    /// Stage increments `k_1..k_8`.
    k: [Vec<f64>; S],
    /// Stage argument `y₀ + Σ a_ij k_j`.
    ytmp: Vec<f64>,
    /// `F(t₀, y₀)` at the step start; valid if `f0_valid`.
    f0: Vec<f64>,
    f0_valid: bool,
    /// `∂F/∂t(t₀, y₀)` by a forward difference of width `ft_dt` (NaN: none yet).
    ft: Vec<f64>,
    ft_dt: f64,
    /// `J = ∂F/∂y(t₀, y₀)`, and the time `t₀` it (with `f0`, `ft`) belongs to.
    jac: DMatrix<f64>,
    jac_t: f64,
    lu: DenseLu,
    /// The Jacobian in block-tridiagonal storage, if the system reports that
    /// structure (and the solver is [`LinearSolver::Auto`]); `jac` and `lu`
    /// are then empty until a block factorisation fails.
    blocks: Option<BlockTridiagonal>,
    block_lu: Option<BlockTridiagonalLu>,
    /// Whether `jac` holds the current Jacobian (block mode copies it lazily).
    dense_current: bool,
    /// Which factors the stage solves use.
    factored_blocks: bool,
    /// Dense output: `cont_2`, `cont_3` of `rodas.f`.
    cont: [Vec<f64>; 3],
    kinks: KinkCache,
    stats: Stats,
    /// Whether `init` has succeeded (the buffers match the system).
    ready: bool,
    /// End of the last accepted step: how far a retake may reach.
    t_reach: f64,
    solver: LinearSolver,
}

impl Rodas5p {
    /// Adaptive integrator with tolerances `tol`.
    ///
    /// ```
    /// use stickslip::integrate::{Rodas5p, Tolerances};
    /// let rodas = Rodas5p::new(Tolerances::new(1e-6, 1e-9)?);
    /// # let _ = rodas;
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            h_max: f64::INFINITY,
            h_init: None,
            fixed: None,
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
            ft: Vec::new(),
            ft_dt: f64::NAN,
            jac: DMatrix::zeros(0, 0),
            jac_t: f64::NAN,
            lu: DenseLu::new(0),
            blocks: None,
            block_lu: None,
            dense_current: false,
            factored_blocks: false,
            cont: Default::default(),
            kinks: KinkCache::default(),
            stats: Stats::default(),
            ready: false,
            t_reach: 0.0,
            solver: LinearSolver::Auto,
        }
    }

    /// The same scheme with a fixed step `h > 0` and no error control (for
    /// convergence studies); steps are still clamped to kinks and the stop time.
    ///
    /// ```
    /// use stickslip::integrate::Rodas5p;
    /// assert!(Rodas5p::fixed_step(0.01).is_ok());
    /// assert!(Rodas5p::fixed_step(-0.01).is_err());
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
    /// use stickslip::integrate::{Rodas5p, Tolerances};
    /// let tol = Tolerances::new(1e-6, 1e-9)?;
    /// assert!(Rodas5p::new(tol).with_max_step(0.1).is_ok());
    /// assert!(Rodas5p::new(tol).with_max_step(f64::NAN).is_err());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_max_step(self, h_max: f64) -> Result<Self> {
        positive("h_max", h_max)?;
        Ok(Self { h_max, ..self })
    }

    /// Starts with step `h0 > 0` instead of the automatic choice.
    ///
    /// ```
    /// use stickslip::integrate::{Rodas5p, Tolerances};
    /// let tol = Tolerances::new(1e-6, 1e-9)?;
    /// assert!(Rodas5p::new(tol).with_initial_step(1e-4).is_ok());
    /// assert!(Rodas5p::new(tol).with_initial_step(0.0).is_err());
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
    /// use stickslip::integrate::{LinearSolver, Rodas5p, Tolerances};
    /// let rodas = Rodas5p::new(Tolerances::new(1e-6, 1e-9)?);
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

    /// Whether the current run solves its linear systems by block-tridiagonal
    /// elimination (after [`Integrator::init`] on a system with that structure
    /// and [`LinearSolver::Auto`]).
    pub fn uses_block_solver(&self) -> bool {
        self.blocks.is_some()
    }

    /// Dense Jacobian and LU buffers of size `n` (allocated once, on the
    /// first need: at `init` in dense mode, at the first fallback in block mode).
    fn ensure_dense(&mut self, n: usize) {
        if self.jac.nrows() != n {
            self.jac = DMatrix::zeros(n, n);
            self.lu = DenseLu::new(n);
        }
    }

    /// `F`, `J` at the step start `(t, y)`; `∂F/∂t` is left for [`Self::time_derivative`].
    fn prepare<S: OdeJacobian + ?Sized>(&mut self, sys: &S) {
        if !self.f0_valid {
            sys.rhs(self.t, &self.y, &mut self.f0);
            self.stats.rhs_evals += 1;
            self.f0_valid = true;
        }
        let written = match &mut self.blocks {
            Some(b) => sys.block_jacobian(self.t, &self.y, b),
            None => false,
        };
        if written {
            self.dense_current = false;
        } else {
            if self.blocks.is_some() {
                // the system reports a structure but does not fill it: dense from now on
                self.blocks = None;
                self.block_lu = None;
            }
            self.ensure_dense(self.y.len());
            sys.jacobian(self.t, &self.y, &mut self.jac);
            self.dense_current = true;
        }
        self.stats.jacobian_evals += 1;
        self.jac_t = self.t;
        self.ft_dt = f64::NAN;
    }

    /// `∂F/∂t(t, y) ≈ (F(t + δ, y) − F(t, y)) / δ` with `rodas.f`'s
    /// `δ = √(u · max(1e−5, |t|))`, shortened to stay inside the step of size
    /// `h` (which ends on the next kink at the latest, so `F` is smooth on
    /// `[t, t + δ]`). Recomputed only if a shorter step needs a shorter `δ`.
    fn time_derivative<S: OdeJacobian + ?Sized>(&mut self, sys: &S, h: f64) {
        if self.ft_dt <= 0.5 * h {
            return; // still valid (NaN compares false: not computed yet)
        }
        let dt = (f64::EPSILON * self.t.abs().max(1e-5)).sqrt().min(0.5 * h);
        let t1 = self.t + dt;
        let dt = t1 - self.t; // the representable increment
        sys.rhs(t1, &self.y, &mut self.ft);
        self.stats.rhs_evals += 1;
        for (d, f) in self.ft.iter_mut().zip(&self.f0) {
            *d = (*d - f) / dt;
        }
        self.ft_dt = dt;
    }

    /// Factors `E = I/(hγ) − J`; `false` if it is singular.
    fn factor(&mut self, h: f64) -> bool {
        let fac = 1.0 / (h * GAMMA);
        self.stats.lu_factorisations += 1;
        if let (Some(b), Some(blu)) = (&self.blocks, &mut self.block_lu) {
            if blu.factor_shifted(fac, b).is_ok() {
                self.factored_blocks = true;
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
        self.lu
            .factor_with(|i, j| {
                if i == j {
                    fac - jac[(i, j)]
                } else {
                    -jac[(i, j)]
                }
            })
            .is_ok()
    }

    /// The six stages for step `h` with `E` factored: new state into `y_new`,
    /// error estimate `k_6`; returns the error norm (non-finite on overflow).
    fn attempt<S: OdeJacobian + ?Sized>(&mut self, sys: &S, h: f64) -> f64 {
        let n = self.y.len();
        for s in 0..S {
            let (done, rest) = self.k.split_at_mut(s);
            let ks = &mut rest[0];
            // stage argument y₀ + Σ a_sj k_j and right-hand side F there
            if s == 0 {
                ks.copy_from_slice(&self.f0);
            } else {
                self.ytmp.copy_from_slice(&self.y);
                for (kj, &a) in done.iter().zip(&A[s]) {
                    for (yt, kv) in self.ytmp.iter_mut().zip(kj) {
                        *yt += a * kv;
                    }
                }
                sys.rhs(self.t + ALPHA[s] * h, &self.ytmp, ks);
            }
            // + Σ (c_sj / h) k_j + h γ_s ∂F/∂t, then solve E k_s = …
            for (kj, &c) in done.iter().zip(&C[s]) {
                let c = c / h;
                for (kv, kjv) in ks.iter_mut().zip(kj) {
                    *kv += c * kjv;
                }
            }
            if GAMMA_I[s] != 0.0 {
                let g = h * GAMMA_I[s];
                for (kv, d) in ks.iter_mut().zip(&self.ft) {
                    *kv += g * d;
                }
            }
            match (&self.block_lu, self.factored_blocks) {
                (Some(blu), true) => blu.solve_in_place(ks),
                _ => self.lu.solve(ks),
            }
        }
        self.stats.rhs_evals += S - 1;
        // y₁ = Y₈ + k₈ (ytmp holds the argument of stage 8)
        for i in 0..n {
            self.y_new[i] = self.ytmp[i] + self.k[S - 1][i];
        }
        if self.y_new.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        error_norm(&self.k[S - 1], &self.y, &self.y_new, &self.tol)
    }

    /// Accepts the attempted step of size `h`: dense output, state, time.
    fn accept(&mut self, h: f64, next_kink: Option<f64>) {
        for (c, w) in self.cont.iter_mut().zip(&DENSE) {
            c.fill(0.0);
            for (kj, &d) in self.k.iter().zip(w) {
                for (a, kv) in c.iter_mut().zip(kj) {
                    *a += d * kv;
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
        self.f0_valid = false;
        self.stats.accepted += 1;
    }
}

impl<S: OdeJacobian + ?Sized> Integrator<S> for Rodas5p {
    fn init(&mut self, sys: &S, t0: f64, y0: &[f64], t_stop: f64) -> Result<()> {
        let n = sys.dim();
        check_start(n, t0, y0, t_stop)?;
        if self.fixed.is_none() {
            self.tol.check()?;
        }
        self.ready = false;
        self.y = y0.to_vec();
        self.y_prev = y0.to_vec();
        self.y_new = vec![0.0; n];
        for k in &mut self.k {
            *k = vec![0.0; n];
        }
        self.ytmp = vec![0.0; n];
        self.f0 = vec![0.0; n];
        self.ft = vec![0.0; n];
        self.ft_dt = f64::NAN;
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
        for c in &mut self.cont {
            *c = vec![0.0; n];
        }
        self.t = t0;
        self.t_prev = t0;
        self.t_stop = t_stop;
        self.stats = Stats::default();
        self.kinks.reset();
        sys.rhs(t0, &self.y, &mut self.f0);
        self.stats.rhs_evals += 1;
        self.f0_valid = true;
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
                let [k1, k2, ..] = &mut self.k;
                let h = initial_step(
                    sys,
                    t0,
                    &self.y,
                    &self.f0,
                    t_stop - t0,
                    4.0,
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
                self.h = 0.1 * h;
                if self.h < h_min(self.t) {
                    return Err(Error::NonFinite { t: self.t });
                }
                rejected = true;
                continue;
            }
            if let Some(hf) = self.fixed {
                self.accept(h, next_kink);
                // a step shortened onto a kink or the stop time does not shrink the next one
                self.h = hf;
                return Ok(());
            }
            // h_new = h · clamp(0.9 err^(−1/5), 0.2, 6) (local error ~ h⁵ of the order-4 estimate)
            let fac = if err == 0.0 {
                6.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 6.0)
            };
            if err <= 1.0 {
                self.accept(h, next_kink);
                // no increase right after a rejection (rodas.f)
                let fac = if rejected { fac.min(1.0) } else { fac };
                self.h = (h * fac).min(self.h_max);
                return Ok(());
            }
            self.stats.rejected += 1;
            rejected = true;
            self.h = h * fac;
        }
    }

    fn retake(&mut self, sys: &S, t_end: f64) -> Result<()> {
        check_system("retake", self.ready, self.y.len(), sys.dim())?;
        check_retake(t_end, self.t_prev, self.t.max(self.t_reach))?;
        std::mem::swap(&mut self.y, &mut self.y_prev);
        self.t = self.t_prev;
        // F, J and ∂F/∂t normally still hold their values at (t_prev, y_prev),
        // unless a failed step has replaced them since
        if self.jac_t != self.t {
            self.f0_valid = false;
            self.prepare(sys);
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
        self.accept(h, None);
        self.t = t_end;
        self.kinks.reset();
        Ok(())
    }

    fn jump(&mut self, sys: &S, y: &[f64]) -> Result<()> {
        check_system("jump", self.ready, self.y.len(), sys.dim())?;
        check_start(sys.dim(), self.t, y, self.t_stop.max(self.t + 1.0))?;
        self.y.copy_from_slice(y);
        // F, J and ∂F/∂t belong to the old state: recompute at the next step
        self.f0_valid = false;
        self.jac_t = f64::NAN;
        Ok(())
    }
}

impl Stepper for Rodas5p {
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
        // y(t₀ + θh) = (1−θ) y₀ + θ (y₁ + (1−θ)(cont₁ + θ (cont₂ + θ cont₃)))
        let s = (t - self.t_prev) / h;
        let s1 = 1.0 - s;
        let [c1, c2, c3] = &self.cont;
        for i in 0..out.len() {
            out[i] = s1 * self.y_prev[i] + s * (self.y[i] + s1 * (c1[i] + s * (c2[i] + s * c3[i])));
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

//! ROS34PW2: the L-stable, stiffly accurate Rosenbrock-W method of order 3(2)
//! of Rang & Angermann, which keeps its order for any approximation `W` of the
//! Jacobian, so one Jacobian and one factorisation serve many steps.
//!
//! Reference: J. Rang & L. Angermann, *New Rosenbrock W-methods of order 3 for
//! partial differential algebraic equations of index 1*, BIT Numer. Math. 45
//! (2005) 761–787, method ROS34PW2 (table of coefficients `α_ij`, `γ_ij`,
//! `b_i`, `b̂_i`; the same digits as PETSc's `TSROSWRA34PW2` and MATLODE's
//! `Coefficients_ROS34PW2`).
//!
//! A W-method step with `W ≈ J` (Hairer & Wanner, *Solving ODEs II*, sec.
//! IV.7, eq. (7.1) with `J` replaced by `W`) is
//!
//! ```text
//! (I − hγ W) k_i = h F(t₀ + α_i h, y₀ + Σ_{j<i} α_ij k_j) + h W Σ_{j<i} γ_ij k_j,
//! y₁ = y₀ + Σ b_i k_i,   ŷ₁ = y₀ + Σ b̂_i k_i,
//! ```
//!
//! solved in the transformed variables `u_i = Σ_{j≤i} γ_ij k_j` of
//! sec. IV.7, eq. (7.3) (`(a_ij) = (α_ij)Γ⁻¹`, `(c_ij) = diag(γ⁻¹) − Γ⁻¹`, `m = bΓ⁻¹`):
//!
//! ```text
//! (I/(hγ) − W) u_i = F(t₀ + α_i h, y₀ + Σ_{j<i} a_ij u_j) + Σ_{j<i} (c_ij/h) u_j,
//! y₁ = y₀ + Σ m_i u_i.
//! ```
//!
//! Non-autonomous systems are treated as autonomous in `(y, t)` with the
//! approximate Jacobian `[[W, 0], [0, 0]]`: no `∂F/∂t` term is needed (the
//! W-order conditions hold for any `W`, and the time stages are the explicit
//! nodes `α_i = Σ_j α_ij`).

use nalgebra::DMatrix;

use super::block_lu::BlockTridiagonalLu;
use super::linalg::DenseLu;
use super::rosenbrock::LinearSolver;
use super::{
    at_stop, check_dense, check_retake, check_start, check_system, clamp_step, initial_step,
    new_stop_time, Integrator, KinkCache, Stats, Stepper, Tolerances,
};
use crate::error::{positive, Error, Result};
use crate::system::{BlockTridiagonal, OdeJacobian};

/// Stages of ROS34PW2.
const S: usize = 4;
/// Diagonal `γ` of ROS34PW2.
#[allow(clippy::excessive_precision)]
const GAMMA: f64 = 4.3586652150845900e-01;
/// `α_ij` (strictly lower triangular), Rang & Angermann (2005), ROS34PW2.
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const ALPHA_IJ: [[f64; S]; S] = [
    [0.0; S],
    [8.7173304301691801e-01, 0.0, 0.0, 0.0],
    [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];
/// `γ_ij` (lower triangular, `γ_ii = γ`).
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const GAMMA_IJ: [[f64; S]; S] = [
    [GAMMA, 0.0, 0.0, 0.0],
    [-8.7173304301691801e-01, GAMMA, 0.0, 0.0],
    [-9.0338057013044082e-01, 5.4180672388095326e-02, GAMMA, 0.0],
    [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01, GAMMA],
];
/// Weights `b_i` of the order-3 solution.
#[allow(clippy::excessive_precision)]
const B: [f64; S] = [
    2.4212380706095346e-01,
    -1.2232505839045147e+00,
    1.5452602553351020e+00,
    4.3586652150845900e-01,
];
/// Weights `b̂_i` of the embedded order-2 solution.
#[allow(clippy::excessive_precision)]
const B_HAT: [f64; S] = [
    3.7810903145819369e-01,
    -9.6042292212423178e-02,
    5.0000000000000000e-01,
    2.1793326075422950e-01,
];

/// The transformed coefficients `a = αΓ⁻¹`, `c = diag(γ⁻¹) − Γ⁻¹`, `m = bΓ⁻¹`,
/// `e = (b − b̂)Γ⁻¹` and the nodes `α_i`.
#[derive(Debug, Clone, Copy)]
struct Tableau {
    a: [[f64; S]; S],
    c: [[f64; S]; S],
    m: [f64; S],
    e: [f64; S],
    nodes: [f64; S],
}

impl Tableau {
    #[allow(clippy::needless_range_loop)] // index notation of the tableau algebra
    fn ros34pw2() -> Self {
        // Γ⁻¹ by forward substitution (Γ lower triangular)
        let mut inv = [[0.0; S]; S];
        for col in 0..S {
            for i in 0..S {
                let rhs = if i == col { 1.0 } else { 0.0 };
                let mut s = rhs;
                for (j, row) in inv.iter().enumerate().take(i) {
                    s -= GAMMA_IJ[i][j] * row[col];
                }
                inv[i][col] = s / GAMMA_IJ[i][i];
            }
        }
        let mut t = Tableau {
            a: [[0.0; S]; S],
            c: [[0.0; S]; S],
            m: [0.0; S],
            e: [0.0; S],
            nodes: [0.0; S],
        };
        for i in 0..S {
            for j in 0..S {
                t.a[i][j] = (0..S).map(|l| ALPHA_IJ[i][l] * inv[l][j]).sum();
                let diag = if i == j { 1.0 / GAMMA } else { 0.0 };
                t.c[i][j] = if j < i { diag - inv[i][j] } else { 0.0 };
            }
            t.m[i] = (0..S).map(|l| B[l] * inv[l][i]).sum();
            t.e[i] = (0..S).map(|l| (B[l] - B_HAT[l]) * inv[l][i]).sum();
            t.nodes[i] = ALPHA_IJ[i].iter().sum();
        }
        t
    }
}

/// Smallest admissible step at time `t`.
#[inline]
fn h_min(t: f64) -> f64 {
    (1e-14 * t.abs().max(1.0)).max(16.0 * f64::EPSILON * t.abs())
}

/// When [`Ros34pw2`] keeps its Jacobian and factorisation (named parameters).
///
/// A Jacobian is reused for at most `max_age` accepted steps, and after a
/// rejected step with a reused Jacobian a fresh one is evaluated. The
/// factorisation of `I/(hγ) − W` is kept while the step size stays the same:
/// a step-size increase proposed by the controller by a factor below
/// `h_ratio` is not taken (as CVODE keeps `h` for small proposed increases),
/// so the next step reuses the factorisation. `max_age = 1, h_ratio = 1`
/// gives a plain Rosenbrock method (fresh `J` and factorisation every step).
///
/// ```
/// use stickslip::integrate::JacobianReuse;
/// let r = JacobianReuse::default();
/// assert!(r.max_age >= 1 && r.h_ratio >= 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianReuse {
    /// Largest number of accepted steps one Jacobian serves (≥ 1).
    pub max_age: usize,
    /// Proposed step increases below this factor keep `h` (≥ 1).
    pub h_ratio: f64,
}

impl Default for JacobianReuse {
    fn default() -> Self {
        Self {
            max_age: 20,
            h_ratio: 1.5,
        }
    }
}

/// Adaptive ROS34PW2 (Rang & Angermann 2005): a 4-stage, L-stable, stiffly
/// accurate Rosenbrock-W method of order 3 with an embedded order-2 error
/// estimate, which reuses its Jacobian and the factorisation of
/// `I/(hγ) − W` over several steps ([`JacobianReuse`]).
///
/// Per step: 3 right-hand sides for the stages 2–4 and one at the new point
/// (it is the first stage of the next step and the end slope of the cubic
/// Hermite dense output), 4 solves; a Jacobian and a factorisation only when
/// the policy asks for them. The linear solver is chosen as in
/// [`Rodas4`](super::Rodas4) ([`LinearSolver`]). Step-size control:
/// `h ← h · clamp(0.9 · err^(−1/3), 0.2, 6)`.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Integrator, Ros34pw2, Tolerances};
/// use stickslip::system::{OdeJacobian, OdeSystem};
/// struct Stiff;
/// impl OdeSystem for Stiff {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = -1000.0 * (y[0] - t.cos()); }
/// }
/// impl OdeJacobian for Stiff {
///     fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) { jac[(0, 0)] = -1000.0; }
/// }
/// let mut w = Ros34pw2::new(Tolerances::new(1e-6, 1e-6)?);
/// let w: &mut dyn Integrator<Stiff> = &mut w;
/// w.init(&Stiff, 0.0, &[0.0], 10.0)?;
/// while w.t() < 10.0 {
///     w.step(&Stiff)?;
/// }
/// let exact = 10f64.cos() + 1e3 * 10f64.sin() / (1e6 + 1.0);
/// assert!((w.state()[0] - exact).abs() < 1e-5);
/// // far fewer factorisations than steps
/// assert!(w.stats().lu_factorisations < w.stats().accepted);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Ros34pw2 {
    tol: Tolerances,
    h_max: f64,
    h_init: Option<f64>,
    fixed: Option<f64>,
    reuse: JacobianReuse,
    tab: Tableau,
    t: f64,
    t_prev: f64,
    t_stop: f64,
    h: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    y_new: Vec<f64>,
    /// Transformed stage increments `u_1..u_4`.
    u: [Vec<f64>; S],
    ytmp: Vec<f64>,
    /// `F(t, y)` at the step start, valid if `f0_valid`.
    f0: Vec<f64>,
    f0_valid: bool,
    /// `F(t_prev, y_prev)`: the start slope of the dense output and of a retake.
    f_prev: Vec<f64>,
    jac: DMatrix<f64>,
    lu: DenseLu,
    blocks: Option<BlockTridiagonal>,
    block_lu: Option<BlockTridiagonalLu>,
    dense_current: bool,
    factored_blocks: bool,
    /// Accepted steps since the Jacobian was evaluated (`usize::MAX`: none).
    jac_age: usize,
    /// Step size of the current factorisation (NaN: none).
    lu_h: f64,
    kinks: KinkCache,
    stats: Stats,
    ready: bool,
    t_reach: f64,
    solver: LinearSolver,
}

impl Ros34pw2 {
    /// Adaptive integrator with tolerances `tol` and the default [`JacobianReuse`].
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            h_max: f64::INFINITY,
            h_init: None,
            fixed: None,
            reuse: JacobianReuse::default(),
            tab: Tableau::ros34pw2(),
            t: 0.0,
            t_prev: 0.0,
            t_stop: 0.0,
            h: 0.0,
            y: Vec::new(),
            y_prev: Vec::new(),
            y_new: Vec::new(),
            u: Default::default(),
            ytmp: Vec::new(),
            f0: Vec::new(),
            f0_valid: false,
            f_prev: Vec::new(),
            jac: DMatrix::zeros(0, 0),
            lu: DenseLu::new(0),
            blocks: None,
            block_lu: None,
            dense_current: false,
            factored_blocks: false,
            jac_age: usize::MAX,
            lu_h: f64::NAN,
            kinks: KinkCache::default(),
            stats: Stats::default(),
            ready: false,
            t_reach: 0.0,
            solver: LinearSolver::Auto,
        }
    }

    /// Fixed step `h > 0`, no error control (convergence studies); the
    /// Jacobian is still reused for `max_age` steps of [`Self::with_reuse`].
    ///
    /// ```
    /// use stickslip::integrate::Ros34pw2;
    /// assert!(Ros34pw2::fixed_step(0.01).is_ok());
    /// assert!(Ros34pw2::fixed_step(0.0).is_err());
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

    /// Sets the reuse policy; errors for `max_age = 0` or `h_ratio < 1` (or NaN).
    ///
    /// ```
    /// use stickslip::integrate::{JacobianReuse, Ros34pw2, Tolerances};
    /// let tol = Tolerances::new(1e-6, 1e-9)?;
    /// let every_step = JacobianReuse { max_age: 1, h_ratio: 1.0 };
    /// assert!(Ros34pw2::new(tol).with_reuse(every_step).is_ok());
    /// assert!(Ros34pw2::new(tol).with_reuse(JacobianReuse { max_age: 0, h_ratio: 1.0 }).is_err());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_reuse(self, reuse: JacobianReuse) -> Result<Self> {
        if reuse.max_age == 0 {
            return Err(Error::InvalidParameter {
                name: "max_age",
                value: 0.0,
                reason: "a Jacobian serves at least one step",
            });
        }
        if reuse.h_ratio.is_nan() || reuse.h_ratio < 1.0 || reuse.h_ratio.is_infinite() {
            return Err(Error::InvalidParameter {
                name: "h_ratio",
                value: reuse.h_ratio,
                reason: "must be finite and at least 1",
            });
        }
        Ok(Self { reuse, ..self })
    }

    /// Limits the step size to `h_max > 0`.
    pub fn with_max_step(self, h_max: f64) -> Result<Self> {
        positive("h_max", h_max)?;
        Ok(Self { h_max, ..self })
    }

    /// Starts with step `h0 > 0` instead of the automatic choice.
    pub fn with_initial_step(self, h0: f64) -> Result<Self> {
        positive("h0", h0)?;
        Ok(Self {
            h_init: Some(h0),
            ..self
        })
    }

    /// Solves the linear systems with `solver` (default [`LinearSolver::Auto`]).
    pub fn with_linear_solver(self, solver: LinearSolver) -> Self {
        Self { solver, ..self }
    }

    /// Whether the current run uses the block-tridiagonal elimination.
    pub fn uses_block_solver(&self) -> bool {
        self.blocks.is_some()
    }

    fn ensure_dense(&mut self, n: usize) {
        if self.jac.nrows() != n {
            self.jac = DMatrix::zeros(n, n);
            self.lu = DenseLu::new(n);
        }
    }

    /// A fresh Jacobian `W = J(t, y)`; the factorisation is then stale.
    fn evaluate_jacobian<S2: OdeJacobian + ?Sized>(&mut self, sys: &S2) {
        let written = match &mut self.blocks {
            Some(b) => sys.block_jacobian(self.t, &self.y, b),
            None => false,
        };
        if written {
            self.dense_current = false;
        } else {
            if self.blocks.is_some() {
                self.blocks = None;
                self.block_lu = None;
            }
            self.ensure_dense(self.y.len());
            sys.jacobian(self.t, &self.y, &mut self.jac);
            self.dense_current = true;
        }
        self.stats.jacobian_evals += 1;
        self.jac_age = 0;
        self.lu_h = f64::NAN;
    }

    /// Factors `I/(hγ) − W` (unless it is factored for this `h` already);
    /// `false` if singular.
    fn factor(&mut self, h: f64) -> bool {
        if self.lu_h == h {
            return true;
        }
        self.lu_h = f64::NAN;
        let fac = 1.0 / (h * GAMMA);
        self.stats.lu_factorisations += 1;
        if let (Some(b), Some(blu)) = (&self.blocks, &mut self.block_lu) {
            if blu.factor_shifted(fac, b).is_ok() {
                self.factored_blocks = true;
                self.lu_h = h;
                return true;
            }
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

    /// The four stages from `(t, y)` with slope `f0`; new state into `y_new`;
    /// returns the error norm (NaN if not finite).
    fn attempt<S2: OdeJacobian + ?Sized>(&mut self, sys: &S2, h: f64) -> f64 {
        let tab = self.tab;
        for s in 0..S {
            let (done, rest) = self.u.split_at_mut(s);
            let us = &mut rest[0];
            if s == 0 {
                us.copy_from_slice(&self.f0);
            } else {
                self.ytmp.copy_from_slice(&self.y);
                for (uj, &a) in done.iter().zip(&tab.a[s]) {
                    if a != 0.0 {
                        for (yt, v) in self.ytmp.iter_mut().zip(uj) {
                            *yt += a * v;
                        }
                    }
                }
                sys.rhs(self.t + tab.nodes[s] * h, &self.ytmp, us);
            }
            for (uj, &c) in done.iter().zip(&tab.c[s]) {
                let c = c / h;
                for (v, w) in us.iter_mut().zip(uj) {
                    *v += c * w;
                }
            }
            match (&self.block_lu, self.factored_blocks) {
                (Some(blu), true) => blu.solve_in_place(us),
                _ => self.lu.solve(us),
            }
        }
        self.stats.rhs_evals += S - 1;
        let mut sum = 0.0;
        let [u1, u2, u3, u4] = &self.u;
        for i in 0..self.y.len() {
            let y1 = self.y[i]
                + tab.m[0] * u1[i]
                + tab.m[1] * u2[i]
                + tab.m[2] * u3[i]
                + tab.m[3] * u4[i];
            let e = tab.e[0] * u1[i] + tab.e[1] * u2[i] + tab.e[2] * u3[i] + tab.e[3] * u4[i];
            self.y_new[i] = y1;
            let w = self.tol.atol + self.tol.rtol * self.y[i].abs().max(y1.abs());
            sum += (e / w) * (e / w);
        }
        if !sum.is_finite() || self.y_new.iter().any(|v| !v.is_finite()) {
            return f64::NAN;
        }
        (sum / self.y.len().max(1) as f64).sqrt()
    }

    /// Accepts the step of size `h`: state, time, and `F` at the new point.
    fn accept<S2: OdeJacobian + ?Sized>(&mut self, sys: &S2, h: f64, next_kink: Option<f64>) {
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.y_new);
        std::mem::swap(&mut self.f_prev, &mut self.f0);
        self.t_prev = self.t;
        let end = self.t + h;
        let close = |a: f64| (end - a).abs() <= 4.0 * f64::EPSILON * a.abs().max(1.0);
        self.t = if close(self.t_stop) {
            self.t_stop
        } else {
            next_kink.filter(|&k| close(k)).unwrap_or(end)
        };
        self.t_reach = self.t_reach.max(self.t);
        sys.rhs(self.t, &self.y, &mut self.f0);
        self.stats.rhs_evals += 1;
        self.f0_valid = true;
        self.jac_age = self.jac_age.saturating_add(1);
        self.stats.accepted += 1;
    }
}

impl<Sy: OdeJacobian + ?Sized> Integrator<Sy> for Ros34pw2 {
    fn init(&mut self, sys: &Sy, t0: f64, y0: &[f64], t_stop: f64) -> Result<()> {
        let n = sys.dim();
        check_start(n, t0, y0, t_stop)?;
        if self.fixed.is_none() {
            self.tol.check()?;
        }
        self.ready = false;
        self.y = y0.to_vec();
        self.y_prev = y0.to_vec();
        self.y_new = vec![0.0; n];
        for u in &mut self.u {
            *u = vec![0.0; n];
        }
        self.ytmp = vec![0.0; n];
        self.f0 = vec![0.0; n];
        self.f_prev = vec![0.0; n];
        self.blocks = match self.solver {
            LinearSolver::Auto => {
                BlockTridiagonal::with_structure(sys.jacobian_structure()).filter(|b| b.dim() == n)
            }
            _ => None,
        };
        self.block_lu = self
            .blocks
            .as_ref()
            .and_then(|b| BlockTridiagonalLu::new(b.structure()).ok());
        if self.block_lu.is_none() {
            self.blocks = None;
            self.ensure_dense(n);
        } else {
            self.jac = DMatrix::zeros(0, 0);
            self.lu = DenseLu::new(0);
        }
        self.dense_current = false;
        self.factored_blocks = false;
        self.jac_age = usize::MAX;
        self.lu_h = f64::NAN;
        self.t = t0;
        self.t_prev = t0;
        self.t_stop = t_stop;
        self.stats = Stats::default();
        self.kinks.reset();
        sys.rhs(t0, &self.y, &mut self.f0);
        self.stats.rhs_evals += 1;
        self.f0_valid = true;
        self.f_prev.copy_from_slice(&self.f0);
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
                let [u1, u2, ..] = &mut self.u;
                let h = initial_step(
                    sys,
                    t0,
                    &self.y,
                    &self.f0,
                    t_stop - t0,
                    3.0,
                    &self.tol,
                    u1,
                    u2,
                );
                self.stats.rhs_evals += 1;
                h
            }
        }
        .min(self.h_max);
        self.t_reach = t0;
        self.ready = true;
        Ok(())
    }

    fn step(&mut self, sys: &Sy) -> Result<()> {
        check_system("step", self.ready, self.y.len(), sys.dim())?;
        self.t_reach = self.t;
        if self.t >= self.t_stop {
            return Ok(());
        }
        if at_stop(self.t, self.t_stop) {
            self.t = self.t_stop;
            return Ok(());
        }
        let next_kink = self.kinks.get(sys, self.t);
        if !self.f0_valid {
            sys.rhs(self.t, &self.y, &mut self.f0);
            self.stats.rhs_evals += 1;
            self.f0_valid = true;
        }
        if self.jac_age >= self.reuse.max_age {
            self.evaluate_jacobian(sys);
        }
        let mut rejected = false;
        let mut singular = 0;
        loop {
            let h = clamp_step(self.t, self.h.min(self.h_max), self.t_stop, next_kink);
            if h < h_min(self.t) {
                return Err(Error::StepSizeTooSmall { t: self.t, h });
            }
            if !self.factor(h) {
                singular += 1;
                self.stats.rejected += 1;
                if self.fixed.is_some() || singular >= 5 {
                    return Err(Error::SingularMatrix { t: self.t, h });
                }
                if self.jac_age > 0 {
                    self.evaluate_jacobian(sys);
                }
                self.h = 0.5 * h;
                rejected = true;
                continue;
            }
            let err = self.attempt(sys, h);
            if !err.is_finite() {
                if self.fixed.is_some() {
                    return Err(Error::NonFinite { t: self.t });
                }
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
                self.h = hf;
                return Ok(());
            }
            // local error of the order-2 estimate ~ h³
            let fac = if err == 0.0 {
                6.0
            } else {
                (0.9 * err.powf(-1.0 / 3.0)).clamp(0.2, 6.0)
            };
            if err <= 1.0 {
                self.accept(sys, h, next_kink);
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

    fn retake(&mut self, sys: &Sy, t_end: f64) -> Result<()> {
        check_system("retake", self.ready, self.y.len(), sys.dim())?;
        check_retake(t_end, self.t_prev, self.t.max(self.t_reach))?;
        std::mem::swap(&mut self.y, &mut self.y_prev);
        std::mem::swap(&mut self.f0, &mut self.f_prev);
        self.t = self.t_prev;
        // W is any approximation of J: the current one serves
        if self.jac_age == usize::MAX {
            self.evaluate_jacobian(sys);
        }
        let h = t_end - self.t;
        if !self.factor(h) {
            return Err(Error::SingularMatrix { t: self.t, h });
        }
        if !self.attempt(sys, h).is_finite() {
            return Err(Error::NonFinite { t: self.t });
        }
        self.stats.accepted -= 1;
        self.jac_age = self.jac_age.saturating_sub(1);
        self.accept(sys, h, None);
        self.t = t_end;
        self.kinks.reset();
        Ok(())
    }

    fn jump(&mut self, sys: &Sy, y: &[f64]) -> Result<()> {
        check_system("jump", self.ready, self.y.len(), sys.dim())?;
        check_start(sys.dim(), self.t, y, self.t_stop.max(self.t + 1.0))?;
        self.y.copy_from_slice(y);
        self.f0_valid = false;
        // a new state: a fresh Jacobian at the next step
        self.jac_age = usize::MAX;
        self.lu_h = f64::NAN;
        Ok(())
    }
}

impl Stepper for Ros34pw2 {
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
    /// Cubic Hermite interpolation of `(y_prev, F_prev)` and `(y, F)`
    /// (order 3). After a [`Integrator::jump`] the end slope is that of the
    /// state before the jump.
    #[allow(clippy::needless_range_loop)] // four arrays at the same index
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

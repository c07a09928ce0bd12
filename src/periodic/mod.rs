//! Periodic orbits of forced systems in the time domain: shooting, the
//! monodromy matrix, Floquet multipliers and continuation of orbits.
//!
//! For a `T`-periodic forced system `y' = F(t, y)` (any [`OdeJacobian`] with
//! [`OdeSystem::period`]), a period-`k` orbit through `y₀` at `t₀` is a zero of
//! the **shooting residual**
//!
//! `R(y₀) = φ(t₀ + kT, t₀; y₀) − y₀`,
//!
//! where `φ` is the flow. Its Jacobian is `M − I`, with the **monodromy matrix**
//! `M = ∂φ/∂y₀` obtained from the variational equations integrated alongside
//! the state with the analytic Jacobian `J = ∂F/∂y` (Seydel, *Practical Bifurcation
//! and Stability Analysis*, 2010; Nayfeh & Balachandran, *Applied Nonlinear
//! Dynamics*, 1995):
//!
//! `y' = F(t, y)`, `Φ' = J(t, y) Φ`, `Φ(t₀) = I`, and for a parameter `p`
//! `ψ' = J ψ + ∂F/∂p`, `ψ(t₀) = 0`.
//!
//! [`Variational`] is this augmented system, of dimension `n + n² (+ n)`; any
//! explicit integrator of the crate integrates it (its error control covers
//! the variational columns too). **Cost:** every right-hand side evaluation
//! forms the Jacobian and the product `J Φ`: `O(n³)` dense, `O(b n²)` with the
//! block-cyclic-tridiagonal Jacobian of a chain (blocks of size `b`, used
//! automatically through [`OdeJacobian::block_jacobian`]). An explicit
//! integrator then pays about `n` plain integrations per monodromy (the
//! example `periodic_cost` measures it). For stiff chains (LuGre)
//! [`Rodas4Variational`] solves the columns with each implicit step's own
//! factorisation (block LU on chains).
//!
//! **Newton with damping** ([`shoot`]): `(M − I) Δ = −R`, `y₀ ← y₀ + λΔ`
//! with `λ = 1, ½, ¼, …` (at most 30 halvings) until `‖R‖_∞` decreases
//! (Armijo factor ¼).
//!
//! **Floquet multipliers** ([`Floquet`]) are the eigenvalues `μ` of `M`; the
//! orbit is asymptotically stable when all `|μ| < 1`. A multiplier leaving the
//! unit circle at `+1` is a fold (cyclic fold, or a symmetry-breaking
//! pitchfork), at `−1` a period doubling, as a complex pair a Neimark–Sacker
//! bifurcation ([`Crossing`]). For a cyclic chain the **spatial wavenumber** of
//! a Floquet eigenvector is the dominant index of its discrete Fourier
//! transform over the blades ([`wavenumber`]).
//!
//! **Continuation** ([`OrbitFamily`], a [`ContinuationProblem`]): `x = y₀`,
//! `F(x, p) = R(y₀; p)`, `F_x = M − I`, `F_p = ψ(t_end) + k T'(p) F(t_end, y(t_end))`
//! (the end time `t₀ + kT(p)` moves with the period when `p = Ω`). Its test
//! functions are `det(M − I)`, `det(M + I)` and `Π_{i<j} (μ_i μ_j − 1)`, whose
//! sign changes mark the three crossings; their zeros are located by the
//! continuation's bisection.
//!
//! **Non-smooth orbits.** For a hybrid system (mode guards: the event-driven
//! switch model and set-valued law) the columns jump at every mode switch by
//! the saltation matrix `S = I + (F⁺ − F⁻) ∇hᵀ / (∇hᵀ F⁻ + ∂h/∂t)` (Leine &
//! Nijmeijer, *Dynamics and Bifurcations of Non-Smooth Mechanical Systems*,
//! 2004), and the monodromy refers to the continuous entries only
//! (the mode entries, [`OdeSystem::is_mode_entry`], are left out). A stick
//! phase is integrated as the reduced vector field of the stick mode; the
//! saltation matrix at its start collapses the velocity direction, so an orbit
//! with a stick phase has an exact zero multiplier. Hybrid orbits are
//! continued by [`OrbitFamily`] on the continuous entries (parameter column
//! from the variational equation in `p` with its jumps at the switches, or by
//! central differences: [`ParameterColumn`]) and [`continue_hybrid`], which records the number
//! of stick phases per orbit along the branch and locates where it changes
//! (sliding bifurcations; [`hybrid`]).
//!
//! ```
//! use nalgebra::DMatrix;
//! use stickslip::integrate::{Dopri5, Tolerances};
//! use stickslip::periodic::{shoot, Floquet, ShootingOptions};
//! use stickslip::system::{OdeJacobian, OdeSystem};
//!
//! /// x'' + 0.2 x' + x = cos t
//! struct Linear;
//! impl OdeSystem for Linear {
//!     fn dim(&self) -> usize { 2 }
//!     fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[1]; dy[1] = t.cos() - 0.2 * y[1] - y[0]; }
//!     fn period(&self) -> Option<f64> { Some(2.0 * std::f64::consts::PI) }
//! }
//! impl OdeJacobian for Linear {
//!     fn jacobian(&self, _t: f64, _y: &[f64], j: &mut DMatrix<f64>) {
//!         j.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
//!     }
//! }
//! let mut dopri = Dopri5::new(Tolerances::new(1e-11, 1e-13)?);
//! let orbit = shoot(&Linear, &mut dopri, &[0.0, 0.0], &ShootingOptions::new())?;
//! // the steady response to cos t at resonance: x = 5 sin t
//! assert!(orbit.y0[0].abs() < 1e-8 && (orbit.y0[1] - 5.0).abs() < 1e-8);
//! assert!(orbit.floquet.is_stable());
//! # Ok::<(), stickslip::Error>(())
//! ```

use std::cell::{Cell, RefCell};
use std::f64::consts::PI;
use std::fmt;

use nalgebra::{Complex, DMatrix, DVector, Schur};

use crate::continuation::{ContinuationProblem, SpecialKind};
use crate::error::{positive, Error, Result};
use crate::integrate::{solve, Integrator, Output, SolveOptions};
use crate::system::{BlockTridiagonal, OdeJacobian, OdeSystem};

mod implicit;
pub use implicit::{
    ColumnSolve, ColumnWeighting, KinkLandingCounts, Rodas4Variational, MAX_DENSE_VARIATIONAL_DIM,
    MAX_KINKS_PER_STATE,
};

/// A system whose right-hand side depends on one scalar parameter `p` (the
/// excitation frequency Ω, a normal load, a forcing amplitude), for the
/// continuation of periodic orbits.
pub trait ParametricOde: OdeJacobian {
    /// The current value of `p`.
    fn parameter(&self) -> f64;
    /// Sets `p` (validated: an inadmissible value is an error).
    fn set_parameter(&mut self, p: f64) -> Result<()>;
    /// Writes `∂F/∂p` at `(t, y)` into `dfdp` (length `n`).
    fn parameter_derivative(&self, t: f64, y: &[f64], dfdp: &mut [f64]);
    /// `dT/dp` of the forcing period [`OdeSystem::period`]: `−T/Ω` when `p = Ω`,
    /// zero (the default) for a parameter that leaves the period alone.
    fn period_derivative(&self) -> f64 {
        0.0
    }
    /// `∂h_k/∂p` of mode guard `k` ([`OdeSystem::guard`]) at `(t, y)`, for a
    /// hybrid system: what the analytic parameter column of a hybrid
    /// [`OrbitFamily`] needs at every switch (the switching time moves with
    /// `p`; see [`hybrid`]). Zero for a guard that depends on the state only
    /// (a slip guard `m·v_rel`, the stick guard of a Jenkins slider); for the
    /// stick guard `f_s − |f_hold|` of a holding-force law
    /// `−sign(f_hold) ∂f_hold/∂p` (the forcing, the normal load enter
    /// `f_hold`). Round-off terms of a guard (its velocity-noise margin) may
    /// be left out.
    ///
    /// `None` (the default): not provided; a hybrid family then takes its
    /// parameter column by central differences. A system that provides it
    /// must give, in [`Self::parameter_derivative`], `∂F/∂p` of the vector
    /// field of the mode stored in `y` (zero in the velocity rows of a sticking
    /// contact, whose holding force absorbs the forcing).
    fn guard_parameter_derivative(&self, k: usize, t: f64, y: &[f64]) -> Option<f64> {
        let _ = (k, t, y);
        None
    }
}

/// How the parameter column `R_p` of a hybrid [`OrbitFamily`] is formed
/// (smooth systems always use the variational equation).
///
/// * `Variational` (default): `ψ' = J ψ + ∂F/∂p` integrated with the
///   monodromy, with the jump `(F⁺ − F⁻)(∇hᵀψ + ∂h/∂p)/(∇hᵀF⁻ + ∂h/∂t)` at
///   every switch (see [`hybrid`]); one augmented column, no extra
///   integration. Falls back to `CentralDifference` for an evaluation in
///   which a switch meets a guard whose
///   [`ParametricOde::guard_parameter_derivative`] is `None`.
/// * `CentralDifference`: `[φ(p + h) − φ(p − h)]/2h` at fixed unknowns,
///   `h = 10⁻⁵ max(1, |p|)`: two more integrations per Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParameterColumn {
    /// The variational equation in `p` with the jumps at the switches.
    #[default]
    Variational,
    /// Central differences of the end state in `p`.
    CentralDifference,
}

type ParamFn<S> = fn(&S, f64, &[f64], &mut [f64]);
type GuardParamFn<S> = fn(&S, usize, f64, &[f64]) -> Option<f64>;

/// The state augmented with its variational equations:
/// `z = (y, Φ e₁, …, Φ e_n [, ψ])`, `y' = F`, `Φ' = J Φ`, `ψ' = J ψ + ∂F/∂p`.
///
/// Built by [`monodromy`], [`shoot`] and [`OrbitFamily`]; an integrator
/// passed to them must implement `Integrator<Variational<'_, S>>` (every
/// explicit integrator of the crate does).
pub struct Variational<'a, S: ?Sized> {
    sys: &'a S,
    n: usize,
    /// Indices of the continuous entries (all but the mode entries).
    cont: Vec<usize>,
    param: Option<ParamFn<S>>,
    /// `∂h_k/∂p` of the guards, with the parameter column.
    guard_param: Option<GuardParamFn<S>>,
    /// Set when a switch met a guard without `∂h/∂p` (the parameter column
    /// is then incomplete).
    missing_guard_derivative: Cell<bool>,
    jac: RefCell<DMatrix<f64>>,
    /// The structured Jacobian, for systems that provide one (chains).
    blocks: RefCell<Option<BlockTridiagonal>>,
    dfdp: RefCell<Vec<f64>>,
}

impl<S: ?Sized> fmt::Debug for Variational<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Variational")
            .field("n", &self.n)
            .field("parameter", &self.param.is_some())
            .finish_non_exhaustive()
    }
}

/// Largest state dimension whose dense monodromy is formed (`n² ≈ 1.7·10⁷`
/// entries, 134 MB); larger systems need a matrix-free method.
pub const MAX_DIM: usize = 4096;

impl<'a, S: OdeJacobian + ?Sized> Variational<'a, S> {
    /// The state with its `n × n` variational matrix (no parameter column).
    /// Errors: `n = 0` or `n >` [`MAX_DIM`].
    pub fn new(sys: &'a S) -> Result<Self> {
        let n = sys.dim();
        if n == 0 || n > MAX_DIM {
            return Err(Error::Unsupported {
                what: "a dense monodromy matrix of this dimension",
                reason: "the state dimension must be between 1 and periodic::MAX_DIM (4096)",
            });
        }
        Ok(Self {
            sys,
            n,
            cont: (0..n).filter(|&i| !sys.is_mode_entry(i)).collect(),
            param: None,
            guard_param: None,
            missing_guard_derivative: Cell::new(false),
            jac: RefCell::new(DMatrix::zeros(n, n)),
            blocks: RefCell::new(BlockTridiagonal::with_structure(sys.jacobian_structure())),
            dfdp: RefCell::new(vec![0.0; n]),
        })
    }
    fn columns(&self) -> usize {
        self.n + usize::from(self.param.is_some())
    }
    /// Initial augmented state `(y₀, I, 0)`.
    fn start(&self, y0: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut z = vec![0.0; n * (1 + self.columns())];
        z[..n].copy_from_slice(y0);
        for j in 0..n {
            z[n + j * n + j] = 1.0;
        }
        z
    }
}

impl<'a, S: ParametricOde + ?Sized> Variational<'a, S> {
    /// The state, its variational matrix and the parameter sensitivity `ψ`.
    /// Errors as [`Self::new`].
    pub fn with_parameter(sys: &'a S) -> Result<Self> {
        let mut v = Self::new(sys)?;
        v.param = Some(<S as ParametricOde>::parameter_derivative);
        v.guard_param = Some(<S as ParametricOde>::guard_parameter_derivative);
        Ok(v)
    }
}

impl<S: OdeJacobian + ?Sized> OdeSystem for Variational<'_, S> {
    fn dim(&self) -> usize {
        self.n * (1 + self.columns())
    }
    fn rhs(&self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.n;
        let (y, cols) = z.split_at(n);
        let (dy, dcols) = dz.split_at_mut(n);
        self.sys.rhs(t, y, dy);
        // structured Jacobian (block-cyclic-tridiagonal chains): J Φ in O(b n²)
        let mut structured = false;
        if let Some(blocks) = self.blocks.borrow_mut().as_mut() {
            if self.sys.block_jacobian(t, y, blocks) {
                structured = cols
                    .chunks_exact(n)
                    .zip(dcols.chunks_exact_mut(n))
                    .all(|(c, dc)| blocks.mul_vec(c, dc).is_ok());
            }
        }
        if !structured {
            let mut jac = self.jac.borrow_mut();
            self.sys.jacobian(t, y, &mut jac);
            let js = jac.as_slice();
            for (c, dc) in cols.chunks_exact(n).zip(dcols.chunks_exact_mut(n)) {
                dc.fill(0.0);
                for (j, &cj) in c.iter().enumerate() {
                    if cj != 0.0 {
                        for (d, a) in dc.iter_mut().zip(&js[j * n..(j + 1) * n]) {
                            *d += a * cj;
                        }
                    }
                }
            }
        }
        if let Some(f) = self.param {
            let mut dfdp = self.dfdp.borrow_mut();
            f(self.sys, t, y, &mut dfdp);
            let last = &mut dcols[n * n..];
            for (d, v) in last.iter_mut().zip(dfdp.iter()) {
                *d += v;
            }
        }
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.sys.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.sys.period()
    }
    fn guards(&self) -> usize {
        self.sys.guards()
    }
    fn guard(&self, k: usize, t: f64, z: &[f64]) -> f64 {
        self.sys.guard(k, t, &z[..self.n])
    }
    fn guard_dips_are_physical(&self, k: usize) -> bool {
        self.sys.guard_dips_are_physical(k)
    }
    fn consistent_modes(&self, t: f64, z: &mut [f64]) {
        self.sys.consistent_modes(t, &mut z[..self.n])
    }
    fn is_mode_entry(&self, i: usize) -> bool {
        i < self.n && self.sys.is_mode_entry(i)
    }
    /// The mode switch of guard `k`, and the saltation matrix on the columns:
    /// `Φ⁺ = S Φ⁻`, `S = I + (F⁺ − F⁻) ∇hᵀ / (∇hᵀ F⁻ + ∂h/∂t)`
    /// (Leine & Nijmeijer 2004), with `F∓` the vector fields of the
    /// old and new mode at the switch and `h` the guard being left. The guard's
    /// gradient is a central difference (at switches only; the guards are
    /// smooth within a mode). The parameter column jumps by
    /// `ψ⁺ = ψ⁻ + (F⁺ − F⁻)(∇hᵀψ⁻ + ∂h/∂p)/(∇hᵀF⁻ + ∂h/∂t)`, the switching
    /// time moving by `dt_s/dp = −(∇hᵀψ⁻ + ∂h/∂p)/(∇hᵀF⁻ + ∂h/∂t)`
    /// ([`ParametricOde::guard_parameter_derivative`]).
    fn switch_mode(&self, k: usize, t: f64, z: &mut [f64]) {
        let n = self.n;
        let y_old = z[..n].to_vec();
        self.sys.switch_mode(k, t, &mut z[..n]);
        let y_new = z[..n].to_vec();
        let mut f_old = vec![0.0; n];
        let mut f_new = vec![0.0; n];
        self.sys.rhs(t, &y_old, &mut f_old);
        self.sys.rhs(t, &y_new, &mut f_new);
        let mut grad = vec![0.0; n];
        let mut yp = y_old.clone();
        for &i in &self.cont {
            let h = 1e-6 * y_old[i].abs().max(1.0);
            yp[i] = y_old[i] + h;
            let gp = self.sys.guard(k, t, &yp);
            yp[i] = y_old[i] - h;
            let gm = self.sys.guard(k, t, &yp);
            yp[i] = y_old[i];
            grad[i] = (gp - gm) / (2.0 * h);
        }
        let ht = 1e-6 * t.abs().max(1.0);
        let h_t =
            (self.sys.guard(k, t + ht, &y_old) - self.sys.guard(k, t - ht, &y_old)) / (2.0 * ht);
        let denom: f64 = grad.iter().zip(&f_old).map(|(a, b)| a * b).sum::<f64>() + h_t;
        let jump: Vec<f64> = f_new.iter().zip(&f_old).map(|(a, b)| a - b).collect();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        // A switch where the guard is (almost) not crossed, |∇hᵀF⁻ + h_t| ≤
        // 10⁻⁸ |F⁺ − F⁻| |∇h|: the retries of a mode that fails at once (slip
        // directions tried at zero relative velocity and zero acceleration,
        // right after a breakaway), which last a few ulps and leave the flow
        // unchanged. Their saltation is skipped (S = I). A true grazing orbit
        // has unbounded saltation and is outside this method.
        if denom.abs() <= 1e-8 * norm(&jump) * norm(&grad) {
            return;
        }
        // ∂h/∂p for the parameter column (chunk n, after the n columns of Φ)
        let h_p = match self.param.and(self.guard_param) {
            Some(g) => g(self.sys, k, t, &y_old).unwrap_or_else(|| {
                self.missing_guard_derivative.set(true);
                0.0
            }),
            None => 0.0,
        };
        for (c, col) in z[n..].chunks_exact_mut(n).enumerate() {
            let extra = if c == n { h_p } else { 0.0 };
            let s = (grad.iter().zip(col.iter()).map(|(a, b)| a * b).sum::<f64>() + extra) / denom;
            if s != 0.0 || !s.is_finite() {
                for (c, j) in col.iter_mut().zip(&jump) {
                    *c += j * s;
                }
            }
        }
    }
}

/// The flow over `[t₀, t₀ + span]` and its derivatives.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowDerivatives {
    /// `y(t₀ + span)`.
    pub y_end: Vec<f64>,
    /// `Φ(t₀ + span) = ∂y(t₀ + span)/∂y₀` (the monodromy matrix over a
    /// period), restricted to the continuous entries [`Self::continuous`].
    pub monodromy: DMatrix<f64>,
    /// Indices of the continuous state entries the monodromy refers to (all
    /// of them for a smooth system; the mode entries of a hybrid one left out).
    pub continuous: Vec<usize>,
    /// `ψ(t₀ + span) = ∂y(t₀ + span)/∂p` at fixed end time, if asked for.
    pub sensitivity: Option<Vec<f64>>,
}

fn flow<'v, S, I>(
    var: &Variational<'v, S>,
    integ: &mut I,
    t0: f64,
    y0: &[f64],
    span: f64,
) -> Result<FlowDerivatives>
where
    S: OdeJacobian + ?Sized,
    I: Integrator<Variational<'v, S>> + ?Sized,
{
    let n = var.n;
    if y0.len() != n {
        return Err(Error::DimensionMismatch {
            what: "initial state",
            expected: n,
            found: y0.len(),
        });
    }
    positive("span", span)?;
    let z0 = var.start(y0);
    let traj = solve(
        var,
        integ,
        &z0,
        (t0, t0 + span),
        &SolveOptions::new(Output::Final),
    )?;
    let z = traj.last_state().ok_or(Error::NonFinite { t: t0 })?;
    if z.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite { t: t0 + span });
    }
    let c = &var.cont;
    let monodromy = DMatrix::from_fn(c.len(), c.len(), |i, j| z[n + c[j] * n + c[i]]);
    let sensitivity = var.param.map(|_| z[n + n * n..].to_vec());
    Ok(FlowDerivatives {
        y_end: z[..n].to_vec(),
        monodromy,
        continuous: c.clone(),
        sensitivity,
    })
}

/// The state at `t₀ + span` and the matrix `∂y(t₀ + span)/∂y₀` from the
/// variational equations (see the [module docs](self)).
///
/// For a hybrid system (mode guards) the saltation matrix of every switch is
/// applied to the columns, and the mode entries are left out of the matrix.
///
/// Errors: wrong length of `y0`,
/// `span ≤ 0`, a failed integration, a non-finite monodromy ([`Error::NonFinite`]).
pub fn monodromy<S, I>(
    sys: &S,
    integrator: &mut I,
    t0: f64,
    y0: &[f64],
    span: f64,
) -> Result<FlowDerivatives>
where
    S: OdeJacobian + ?Sized,
    I: for<'a> Integrator<Variational<'a, S>> + ?Sized,
{
    flow(&Variational::new(sys)?, integrator, t0, y0, span)
}

/// How a Floquet multiplier leaves (or sits on) the unit circle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// A real multiplier at `+1`: fold (saddle-node) of the orbit, or a
    /// symmetry-breaking pitchfork.
    Fold,
    /// A real multiplier at `−1`: period doubling.
    PeriodDoubling,
    /// A complex pair `e^{±iθ}`: Neimark–Sacker (torus) bifurcation.
    NeimarkSacker,
}

impl Crossing {
    /// The crossing named by a test function of [`OrbitFamily`]
    /// (`Test(0)`: fold, `Test(1)`: period doubling, `Test(2)`: Neimark–Sacker).
    pub fn of(kind: SpecialKind) -> Option<Self> {
        match kind {
            SpecialKind::Test(0) => Some(Self::Fold),
            SpecialKind::Test(1) => Some(Self::PeriodDoubling),
            SpecialKind::Test(2) => Some(Self::NeimarkSacker),
            _ => None,
        }
    }
}

/// Floquet multipliers of a periodic orbit (eigenvalues of the monodromy matrix).
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::periodic::{Crossing, Floquet};
/// let m = DMatrix::from_row_slice(2, 2, &[0.0, -1.2, 1.2, 0.0]); // μ = ±1.2i
/// let f = Floquet::from_monodromy(&m)?;
/// assert!((f.max_modulus() - 1.2).abs() < 1e-12);
/// assert_eq!(f.critical(), Some(Crossing::NeimarkSacker));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Floquet {
    /// The multipliers, largest modulus first.
    pub multipliers: Vec<Complex<f64>>,
}

/// Relative imaginary part below which a multiplier counts as real.
const REAL_TOL: f64 = 1e-9;

impl Floquet {
    /// Eigenvalues of `m` (real Schur form). Errors: not square, non-finite
    /// entries ([`Error::NonFinite`]), no convergence of the Schur iteration.
    pub fn from_monodromy(m: &DMatrix<f64>) -> Result<Self> {
        if m.nrows() != m.ncols() {
            return Err(Error::DimensionMismatch {
                what: "monodromy matrix columns",
                expected: m.nrows(),
                found: m.ncols(),
            });
        }
        if m.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { t: f64::NAN });
        }
        if m.nrows() == 0 {
            return Ok(Self {
                multipliers: Vec::new(),
            });
        }
        let schur = Schur::try_new(m.clone(), 1e-15, 10_000 + 100 * m.nrows()).ok_or(
            Error::NoConvergence {
                what: "Schur decomposition of the monodromy",
                iterations: 10_000 + 100 * m.nrows(),
                residual: f64::NAN,
            },
        )?;
        let mut multipliers: Vec<Complex<f64>> =
            schur.complex_eigenvalues().iter().copied().collect();
        multipliers.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
        Ok(Self { multipliers })
    }
    /// Largest `|μ|` (0 for an empty system).
    pub fn max_modulus(&self) -> f64 {
        self.multipliers.first().map_or(0.0, |m| m.norm())
    }
    /// Floquet exponents `λ = ln(μ)/T` (principal logarithm; real part
    /// `−∞` for a zero multiplier) of an orbit of length `period`, in the order
    /// of [`Self::multipliers`]; their real parts are the Lyapunov exponents of
    /// the orbit, and they are what Hill's method of harmonic balance computes
    /// (up to multiples of `2πi/T` in the imaginary part).
    ///
    /// ```
    /// use nalgebra::DMatrix;
    /// use stickslip::periodic::Floquet;
    /// let f = Floquet::from_monodromy(&DMatrix::from_row_slice(1, 1, &[(-0.5f64).exp()]))?;
    /// assert!((f.exponents(1.0)?[0].re + 0.5).abs() < 1e-15);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn exponents(&self, period: f64) -> Result<Vec<Complex<f64>>> {
        positive("period", period)?;
        Ok(self
            .multipliers
            .iter()
            .map(|m| {
                if m.norm() == 0.0 {
                    Complex::new(f64::NEG_INFINITY, 0.0)
                } else {
                    m.ln() / period
                }
            })
            .collect())
    }
    /// All `|μ| < 1`: asymptotically stable.
    pub fn is_stable(&self) -> bool {
        self.max_modulus() < 1.0
    }
    /// How the largest multiplier leaves the unit circle: by its sign if
    /// real, [`Crossing::NeimarkSacker`] if complex; `None` for no multipliers.
    pub fn critical(&self) -> Option<Crossing> {
        let m = self.multipliers.first()?;
        Some(classify(*m))
    }
    /// Test functions, zero where a multiplier crosses `+1`, `−1` or where a
    /// product of two multipliers crosses `1` (a complex pair on the unit
    /// circle, or a neutral saddle):
    /// `Π(μ − 1) = det(M − I)`, `Π(μ + 1) = det(M + I)`, `Π_{i<j}(μ_i μ_j − 1)`
    /// (the determinant of the bialternate product `M ⊙ M − I`; Kuznetsov,
    /// *Elements of Applied Bifurcation Theory*, 2004). Each is
    /// returned as `sign · exp(mean ln|factor|)`, which has the sign of the
    /// product, no overflow for large systems, and the same zeros.
    pub fn test_functions(&self) -> [f64; 3] {
        let mu = &self.multipliers;
        let minus = signed_mean(mu.iter().map(|m| m - 1.0));
        let plus = signed_mean(mu.iter().map(|m| m + 1.0));
        let pairs = signed_mean(
            mu.iter()
                .enumerate()
                .flat_map(|(i, a)| mu[i + 1..].iter().map(move |b| a * b - 1.0)),
        );
        [minus, plus, pairs]
    }
}

/// `sign(Π f) · exp(mean ln|f|)` of factors whose product is real.
fn signed_mean(factors: impl Iterator<Item = Complex<f64>>) -> f64 {
    let mut phase = Complex::new(1.0, 0.0);
    let (mut log, mut count) = (0.0, 0usize);
    for f in factors {
        let r = f.norm();
        if r == 0.0 {
            return 0.0;
        }
        phase *= f / r;
        log += r.ln();
        count += 1;
    }
    if count == 0 {
        return 1.0;
    }
    phase.re.signum() * (log / count as f64).exp()
}

fn is_real(m: Complex<f64>) -> bool {
    m.im.abs() <= REAL_TOL * m.norm().max(1e-300)
}

/// [`Crossing`] of multiplier `μ`: complex → Neimark–Sacker, real ≥ 0 → fold,
/// real < 0 → period doubling.
pub fn classify(mu: Complex<f64>) -> Crossing {
    if !is_real(mu) {
        Crossing::NeimarkSacker
    } else if mu.re >= 0.0 {
        Crossing::Fold
    } else {
        Crossing::PeriodDoubling
    }
}

/// The eigenvector of `m` for its eigenvalue `mu`, by inverse iteration with
/// the shift `μ(1 + 10⁻¹⁰)` (normalised to unit 2-norm).
pub fn eigenvector(m: &DMatrix<f64>, mu: Complex<f64>) -> Result<Vec<Complex<f64>>> {
    let n = m.nrows();
    if m.ncols() != n {
        return Err(Error::DimensionMismatch {
            what: "matrix columns",
            expected: n,
            found: m.ncols(),
        });
    }
    let shift = mu * (1.0 + 1e-10) + Complex::new(1e-14, 0.0);
    let a = DMatrix::from_fn(n, n, |i, j| {
        let v = Complex::new(m[(i, j)], 0.0);
        if i == j {
            v - shift
        } else {
            v
        }
    });
    let lu = a.lu();
    let mut v = DVector::from_fn(n, |i, _| Complex::new(1.0 + 0.1 * i as f64, 0.3));
    for _ in 0..3 {
        if !lu.solve_mut(&mut v) {
            return Err(Error::SingularJacobian {
                what: "shifted monodromy of the inverse iteration",
                parameter: mu.re,
            });
        }
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(Error::NonFinite { t: f64::NAN });
        }
        v.unscale_mut(norm);
    }
    Ok(v.iter().copied().collect())
}

/// Spatial wavenumber (nodal diameter `0 ≤ q ≤ N/2`) of a vector on a cyclic
/// chain of `bodies` blades whose state is interleaved per blade with
/// `stride` entries (`(x_i, v_i[, z_i])`): the `q` maximising
/// `Σ_c (|V_c(q)|² + |V_c(N − q)|²)`, with `V_c(q) = Σ_j v_{j·stride + c} e^{−2πi qj/N}`
/// the discrete Fourier transform over the blades of component `c`.
///
/// ```
/// use nalgebra::Complex;
/// use stickslip::periodic::wavenumber;
/// // blade displacements cos(2π·3j/10), velocities zero: 3 nodal diameters
/// let v: Vec<Complex<f64>> = (0..20).map(|i| if i % 2 == 0 {
///     Complex::new((2.0 * std::f64::consts::PI * 3.0 * (i / 2) as f64 / 10.0).cos(), 0.0)
/// } else { Complex::new(0.0, 0.0) }).collect();
/// assert_eq!(wavenumber(&v, 10, 2)?, 3);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub fn wavenumber(v: &[Complex<f64>], bodies: usize, stride: usize) -> Result<usize> {
    let expected = bodies.saturating_mul(stride);
    if bodies == 0 || stride == 0 || v.len() != expected {
        return Err(Error::DimensionMismatch {
            what: "vector on the cyclic chain (bodies × stride)",
            expected,
            found: v.len(),
        });
    }
    let mut energy = vec![0.0; bodies];
    for (q, e) in energy.iter_mut().enumerate() {
        for c in 0..stride {
            let mut s = Complex::new(0.0, 0.0);
            for j in 0..bodies {
                let phase = -2.0 * PI * (q * j % bodies) as f64 / bodies as f64;
                s += v[j * stride + c] * Complex::new(phase.cos(), phase.sin());
            }
            *e += s.norm_sqr();
        }
    }
    let mut best = (0, -1.0);
    for q in 0..=bodies / 2 {
        let e = energy[q]
            + if q != 0 && 2 * q != bodies {
                energy[bodies - q]
            } else {
                0.0
            };
        if e > best.1 {
            best = (q, e);
        }
    }
    Ok(best.0)
}

/// Options of [`shoot`].
///
/// ```
/// use stickslip::periodic::ShootingOptions;
/// let o = ShootingOptions::new().periods(2)?.tolerance(1e-9)?.max_iterations(20);
/// assert_eq!(o.period_count(), 2);
/// assert!(ShootingOptions::new().periods(0).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingOptions {
    k: usize,
    tol: f64,
    max_iterations: usize,
    period: Option<f64>,
    t0: f64,
}

impl Default for ShootingOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl ShootingOptions {
    /// Period-1 orbits starting at `t₀ = 0`, the forcing period of the
    /// system, `‖R‖_∞ ≤ 10⁻¹⁰ max(1, ‖y₀‖_∞)`, at most 30 Newton iterations.
    pub fn new() -> Self {
        Self {
            k: 1,
            tol: 1e-10,
            max_iterations: 30,
            period: None,
            t0: 0.0,
        }
    }
    /// Period-`k` orbits (`y(t₀ + kT) = y₀`), `k ≥ 1`.
    pub fn periods(self, k: usize) -> Result<Self> {
        if k == 0 {
            return Err(Error::InvalidParameter {
                name: "k",
                value: 0.0,
                reason: "a period-k orbit needs k >= 1",
            });
        }
        Ok(Self { k, ..self })
    }
    /// Residual tolerance, relative to `max(1, ‖y₀‖_∞)`.
    pub fn tolerance(self, tol: f64) -> Result<Self> {
        positive("tol", tol)?;
        Ok(Self { tol, ..self })
    }
    /// Newton iterations allowed (≥ 1).
    pub fn max_iterations(self, max_iterations: usize) -> Self {
        Self {
            max_iterations: max_iterations.max(1),
            ..self
        }
    }
    /// The forcing period `T`, for a system that does not report one.
    pub fn period(self, period: f64) -> Result<Self> {
        positive("period", period)?;
        Ok(Self {
            period: Some(period),
            ..self
        })
    }
    /// The phase `t₀` of the start on the orbit.
    pub fn start_time(self, t0: f64) -> Result<Self> {
        crate::error::finite("t0", t0)?;
        Ok(Self { t0, ..self })
    }
    /// `k`.
    pub fn period_count(&self) -> usize {
        self.k
    }
    fn forcing_period<S: OdeSystem + ?Sized>(&self, sys: &S) -> Result<f64> {
        let t = self.period.or_else(|| sys.period()).ok_or(Error::Unsupported {
            what: "shooting without a forcing period",
            reason: "the system reports no period (non-periodic forcing): give one with ShootingOptions::period",
        })?;
        positive("period", t)
    }

    /// The shooting span `k T` for `sys`, after checking that `guess` has the
    /// system's dimension (the preamble of every shooting method).
    pub(crate) fn shooting_span<S: OdeSystem + ?Sized>(
        &self,
        sys: &S,
        guess: &[f64],
    ) -> Result<f64> {
        let span = self.forcing_period(sys)? * self.k as f64;
        if guess.len() != sys.dim() {
            return Err(Error::DimensionMismatch {
                what: "initial state",
                expected: sys.dim(),
                found: guess.len(),
            });
        }
        Ok(span)
    }
}

/// A converged periodic orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOrbit {
    /// The state at `t0` on the orbit.
    pub y0: Vec<f64>,
    /// Phase of `y0`.
    pub t0: f64,
    /// Length `kT` of the orbit.
    pub period: f64,
    /// Number of forcing periods `k`.
    pub k: usize,
    /// The monodromy matrix over `kT` (on the continuous entries).
    pub monodromy: DMatrix<f64>,
    /// The state entries the monodromy refers to (all but the mode entries of
    /// a hybrid system).
    pub continuous: Vec<usize>,
    /// Its eigenvalues.
    pub floquet: Floquet,
    /// Newton iterations taken.
    pub iterations: usize,
    /// `‖R‖_∞` at every iterate, the last one converged.
    pub history: Vec<f64>,
}

/// The multiplier of largest modulus of an orbit, how it would cross the unit
/// circle, and the spatial wavenumber of its Floquet eigenvector on a cyclic
/// chain (see [`PeriodicOrbit::critical_mode`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalMode {
    /// The multiplier `μ` of largest modulus.
    pub multiplier: Complex<f64>,
    /// Its [`Crossing`] type (by its position: real positive, real negative, complex).
    pub crossing: Crossing,
    /// Nodal diameter of its eigenvector ([`wavenumber`]). Under a running
    /// wave of `k` nodal diameters, a multiplier leaving the unit circle with
    /// a wavenumber other than `k` (or 0, the uniform motion) breaks the
    /// cyclic symmetry of the orbit.
    pub wavenumber: usize,
}

impl PeriodicOrbit {
    /// The [`CriticalMode`] of this orbit of a cyclic chain of `bodies` blades
    /// whose continuous state is interleaved per blade with `stride` entries.
    ///
    /// Errors: no multipliers, the lengths do not match, a failed inverse iteration.
    pub fn critical_mode(&self, bodies: usize, stride: usize) -> Result<CriticalMode> {
        let mu = *self
            .floquet
            .multipliers
            .first()
            .ok_or(Error::DimensionMismatch {
                what: "Floquet multipliers",
                expected: 1,
                found: 0,
            })?;
        let v = eigenvector(&self.monodromy, mu)?;
        Ok(CriticalMode {
            multiplier: mu,
            crossing: classify(mu),
            wavenumber: wavenumber(&v, bodies, stride)?,
        })
    }
}

/// A shooting that did not converge: the error, the residual history and the last iterate.
#[derive(Debug, Clone, PartialEq)]
pub struct ShootingFailure {
    /// What went wrong ([`Error::NoConvergence`], a singular `M − I`, an integration error).
    pub error: Error,
    /// `‖R‖_∞` at every iterate.
    pub history: Vec<f64>,
    /// The last iterate `y₀`.
    pub last: Vec<f64>,
}

impl fmt::Display for ShootingFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (residual history {:?})", self.error, self.history)
    }
}

impl std::error::Error for ShootingFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl From<ShootingFailure> for Error {
    fn from(f: ShootingFailure) -> Self {
        f.error
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// An accepted damped Newton trial: the iterate, its residual, the
/// evaluation's other output and the residual norm.
type Accepted<T> = (Vec<f64>, Vec<f64>, T, f64);

/// The damped Newton step shared by the shooting methods: the trials
/// `trial(λ)` for λ = 1, 1/2, … (at most 30 halvings); the first whose
/// residual norm falls below `(1 − λ/4)·rn` is accepted (sufficient decrease).
/// `Ok`: the trial, its residual, the evaluation's other output and the norm;
/// `Err`: the last evaluation error, `None` if every trial evaluated without
/// a decrease.
fn damped_newton_step<T>(
    rn: f64,
    mut trial: impl FnMut(f64) -> Vec<f64>,
    mut eval: impl FnMut(&[f64]) -> Result<(Vec<f64>, T)>,
) -> std::result::Result<Accepted<T>, Option<Error>> {
    let mut lambda = 1.0;
    let mut last_err = None;
    for _ in 0..30 {
        let y_try = trial(lambda);
        match eval(&y_try) {
            Ok((r_try, extra)) => {
                let rn_try = inf_norm(&r_try);
                if rn_try.is_finite() && rn_try < (1.0 - 0.25 * lambda) * rn {
                    return Ok((y_try, r_try, extra, rn_try));
                }
            }
            Err(e) => last_err = Some(e),
        }
        lambda *= 0.5;
    }
    Err(last_err)
}

/// Finds a period-`k` orbit of `sys` near `guess` by damped Newton shooting
/// (see the [module docs](self)).
///
/// For a hybrid system (mode guards: switch model, set-valued law) the Newton
/// iteration runs on the continuous entries, the modes follow from them
/// ([`OdeSystem::consistent_modes`]) and the monodromy includes the saltation
/// matrix of every switch.
///
/// Errors ([`ShootingFailure`] with the residual history): no period, wrong length, singular `M − I` ([`Error::SingularJacobian`]), no
/// convergence within the iterations ([`Error::NoConvergence`]), failed integration.
pub fn shoot<S, I>(
    sys: &S,
    integrator: &mut I,
    guess: &[f64],
    opts: &ShootingOptions,
) -> Result<PeriodicOrbit, ShootingFailure>
where
    S: OdeJacobian + ?Sized,
    I: for<'a> Integrator<Variational<'a, S>> + ?Sized,
{
    let mut history = Vec::new();
    let mut y = guess.to_vec();
    let fail = |error, history: Vec<f64>, last: Vec<f64>| ShootingFailure {
        error,
        history,
        last,
    };
    let span = match opts.shooting_span(sys, &y) {
        Ok(t) => t,
        Err(e) => return Err(fail(e, history, y)),
    };
    // the modes of a hybrid system follow from the continuous entries
    sys.consistent_modes(opts.t0, &mut y);
    let var = match Variational::new(sys) {
        Ok(v) => v,
        Err(e) => return Err(fail(e, history, y)),
    };
    let cont = var.cont.clone();
    let n = cont.len();
    let mut fd = match flow(&var, integrator, opts.t0, &y, span) {
        Ok(f) => f,
        Err(e) => return Err(fail(e, history, y)),
    };
    let residual = |fd: &FlowDerivatives, y: &[f64]| -> Vec<f64> {
        cont.iter().map(|&i| fd.y_end[i] - y[i]).collect()
    };
    let mut r = residual(&fd, &y);
    let mut rn = inf_norm(&r);
    history.push(rn);
    for it in 0..=opts.max_iterations {
        if rn <= opts.tol * inf_norm(&y).max(1.0) {
            let floquet = match Floquet::from_monodromy(&fd.monodromy) {
                Ok(f) => f,
                Err(e) => return Err(fail(e, history, y)),
            };
            return Ok(PeriodicOrbit {
                y0: y,
                t0: opts.t0,
                period: span,
                k: opts.k,
                monodromy: fd.monodromy,
                continuous: fd.continuous,
                floquet,
                iterations: it,
                history,
            });
        }
        if it == opts.max_iterations {
            break;
        }
        let mut a = fd.monodromy.clone();
        for i in 0..n {
            a[(i, i)] -= 1.0;
        }
        let mut delta = DVector::from_iterator(n, r.iter().map(|v| -v));
        if !a.lu().solve_mut(&mut delta) || delta.iter().any(|v| !v.is_finite()) {
            return Err(fail(
                Error::SingularJacobian {
                    what: "shooting matrix M − I",
                    parameter: opts.t0,
                },
                history,
                y,
            ));
        }
        // damping: halve λ until the residual decreases
        let step = damped_newton_step(
            rn,
            |lambda| {
                let mut y_try = y.clone();
                for (&i, d) in cont.iter().zip(delta.iter()) {
                    y_try[i] += lambda * d;
                }
                sys.consistent_modes(opts.t0, &mut y_try);
                y_try
            },
            |y_try| {
                let f = flow(&var, integrator, opts.t0, y_try, span)?;
                Ok((residual(&f, y_try), f))
            },
        );
        match step {
            Ok((y1, r1, f1, rn1)) => {
                y = y1;
                fd = f1;
                r = r1;
                rn = rn1;
                history.push(rn);
            }
            Err(last_err) => {
                let error = last_err.unwrap_or(Error::NoConvergence {
                    what: "shooting (damped Newton step found no decrease)",
                    iterations: it + 1,
                    residual: rn,
                });
                return Err(fail(error, history, y));
            }
        }
    }
    Err(fail(
        Error::NoConvergence {
            what: "shooting",
            iterations: opts.max_iterations,
            residual: rn,
        },
        history,
        y,
    ))
}

/// The complex amplitude `Q_h` of harmonic `h ≥ 0` of component `i` along the
/// orbit through `y0` at `t0` of length `period`: `y_i(t) ≈ Σ_h Re(Q_h e^{ihωt})`,
/// `ω = 2π/period`, `Q_h = (2/T)∫ y_i e^{−ihωt} dt` (`h ≥ 1`; the mean for
/// `h = 0`), by the trapezoidal rule on `samples` points (spectrally accurate
/// for a smooth periodic orbit).
#[allow(clippy::too_many_arguments)]
pub fn harmonic<S, I>(
    sys: &S,
    integrator: &mut I,
    y0: &[f64],
    t0: f64,
    period: f64,
    component: usize,
    h: usize,
    samples: usize,
) -> Result<Complex<f64>>
where
    S: OdeSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    positive("period", period)?;
    if component >= sys.dim() {
        return Err(Error::DimensionMismatch {
            what: "component index (must be below the dimension)",
            expected: sys.dim(),
            found: component,
        });
    }
    if !(4..=1 << 20).contains(&samples) {
        return Err(Error::InvalidParameter {
            name: "samples",
            value: samples as f64,
            reason: "between 4 and 2^20 samples per period",
        });
    }
    let grid: Vec<f64> = (0..=samples)
        .map(|m| t0 + period * m as f64 / samples as f64)
        .collect();
    let traj = solve(
        sys,
        integrator,
        y0,
        (t0, t0 + period),
        &SolveOptions::new(Output::Grid(grid)),
    )?;
    let w = 2.0 * PI / period;
    let mut s = Complex::new(0.0, 0.0);
    for m in 0..samples {
        let t = traj.time(m);
        let ph = -(h as f64) * w * (t - t0);
        s += traj.state(m)[component] * Complex::new(ph.cos(), ph.sin());
    }
    let scale = if h == 0 { 1.0 } else { 2.0 };
    let shift = Complex::new(0.0, h as f64 * w * t0).exp();
    Ok(s * shift * (scale / samples as f64))
}

/// The shooting residual and its derivatives at one `(x, p)`.
#[derive(Debug, Clone)]
struct Evaluation {
    x: Vec<f64>,
    p: f64,
    r: Vec<f64>,
    m: DMatrix<f64>,
    fp: Vec<f64>,
}

/// The periodic orbits of a [`ParametricOde`] as a [`ContinuationProblem`]:
/// `x = y₀`, `p` the system's parameter (see the [module docs](self)).
///
/// Test functions (`SpecialKind::Test(k)`, named by [`Crossing::of`]):
/// `k = 0` `det(M − I)`, `1` `det(M + I)`, `2` `Π_{i<j}(μ_i μ_j − 1)` (see
/// [`Floquet::test_functions`]; a zero of the last is a Neimark–Sacker point when
/// the pair there is complex);
/// stability: all `|μ| < 1`. The last evaluation is cached, so the residual
/// and the Jacobian of one point cost one integration.
pub struct OrbitFamily<S, I> {
    sys: S,
    integrator: I,
    k: usize,
    t0: f64,
    /// The continuous state entries: the unknowns (all entries of a smooth system).
    cont: Vec<usize>,
    /// How a hybrid family forms `R_p`.
    column: ParameterColumn,
    /// How the cached evaluation formed it.
    column_used: Option<ParameterColumn>,
    cache: Option<Evaluation>,
    floquet: Option<(Vec<f64>, f64, Floquet)>,
}

impl<S: fmt::Debug, I> fmt::Debug for OrbitFamily<S, I> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("OrbitFamily")
            .field("sys", &self.sys)
            .field("k", &self.k)
            .field("t0", &self.t0)
            .finish_non_exhaustive()
    }
}

impl<S, I> OrbitFamily<S, I>
where
    S: ParametricOde,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    /// Period-`k` orbits of `sys` (`k ≥ 1`) starting at phase `t0`,
    /// integrated with `integrator`. For a hybrid system (mode guards) the
    /// unknowns are the continuous entries [`Self::continuous`] and the
    /// parameter column is formed as [`Self::parameter_column`] sets ([`hybrid`]).
    /// Errors: `k = 0`, no period, a state too large ([`MAX_DIM`]).
    pub fn new(sys: S, integrator: I, k: usize, t0: f64) -> Result<Self> {
        ShootingOptions::new().periods(k)?;
        crate::error::finite("t0", t0)?;
        ShootingOptions::new().forcing_period(&sys)?;
        let cont = Variational::new(&sys)?.cont;
        Ok(Self {
            sys,
            integrator,
            k,
            t0,
            cont,
            column: ParameterColumn::default(),
            column_used: None,
            cache: None,
            floquet: None,
        })
    }
    /// Sets how a hybrid family forms its parameter column `R_p` (default
    /// [`ParameterColumn::Variational`]; a smooth family always uses the
    /// variational equation).
    pub fn parameter_column(self, column: ParameterColumn) -> Self {
        Self {
            column,
            cache: None,
            floquet: None,
            ..self
        }
    }
    /// How the last evaluation formed `R_p` (`None` before the first one):
    /// [`ParameterColumn::CentralDifference`] when asked for, or when the
    /// variational column met a guard without
    /// [`ParametricOde::guard_parameter_derivative`].
    pub fn parameter_column_used(&self) -> Option<ParameterColumn> {
        self.column_used
    }
    /// The system (at the parameter of the last evaluation).
    pub fn system(&self) -> &S {
        &self.sys
    }
    /// The system, mutably (e.g. to set the parameter and shoot a start).
    pub fn system_mut(&mut self) -> &mut S {
        self.cache = None;
        self.floquet = None;
        &mut self.sys
    }
    /// The integrator, to reuse it for other computations on the orbits.
    pub fn integrator_mut(&mut self) -> &mut I {
        &mut self.integrator
    }
    /// The state entries the unknowns `x` stand for: all of them for a
    /// smooth system, the continuous entries of a hybrid one (whose modes
    /// follow from `x` by [`OdeSystem::consistent_modes`] at `t0`).
    pub fn continuous(&self) -> &[usize] {
        &self.cont
    }
    /// The full state at `t0` (modes included) from the unknowns `x`.
    /// Errors: wrong length.
    pub fn state(&self, x: &[f64]) -> Result<Vec<f64>> {
        hybrid::full_state(&self.sys, &self.cont, self.t0, x)
    }
    /// Orbit length `kT` at the current parameter.
    pub fn orbit_period(&self) -> Result<f64> {
        Ok(self.k as f64 * ShootingOptions::new().forcing_period(&self.sys)?)
    }

    /// Integrates the augmented system at `(x, p)` unless cached.
    fn evaluate(&mut self, x: &[f64], p: f64) -> Result<()> {
        if let Some(c) = &self.cache {
            if c.x == x && c.p == p {
                return Ok(());
            }
        }
        self.sys.set_parameter(p)?;
        let t = ShootingOptions::new().forcing_period(&self.sys)?;
        let span = self.k as f64 * t;
        if self.sys.guards() > 0 {
            // hybrid: unknowns the continuous entries; R_p from the
            // variational equation with its jumps at the switches, or by
            // central differences (see `hybrid`)
            let y = hybrid::full_state(&self.sys, &self.cont, self.t0, x)?;
            if self.column == ParameterColumn::Variational {
                let var = Variational::with_parameter(&self.sys)?;
                let fd = flow(&var, &mut self.integrator, self.t0, &y, span)?;
                if !var.missing_guard_derivative.get() {
                    let fp = self.end_time_correction(&fd, span);
                    self.cache = Some(Evaluation {
                        x: x.to_vec(),
                        p,
                        r: self.cont.iter().map(|&i| fd.y_end[i] - y[i]).collect(),
                        m: fd.monodromy,
                        fp: self.cont.iter().map(|&i| fp[i]).collect(),
                    });
                    self.column_used = Some(ParameterColumn::Variational);
                    return Ok(());
                }
            }
            let var = Variational::new(&self.sys)?;
            let fd = flow(&var, &mut self.integrator, self.t0, &y, span)?;
            let r: Vec<f64> = self.cont.iter().map(|&i| fd.y_end[i] - y[i]).collect();
            let fp = hybrid::parameter_column(
                &mut self.sys,
                &mut self.integrator,
                self.t0,
                x,
                &self.cont,
                self.k,
                p,
            )?;
            self.cache = Some(Evaluation {
                x: x.to_vec(),
                p,
                r,
                m: fd.monodromy,
                fp,
            });
            self.column_used = Some(ParameterColumn::CentralDifference);
            return Ok(());
        }
        let var = Variational::with_parameter(&self.sys)?;
        let fd = flow(&var, &mut self.integrator, self.t0, x, span)?;
        let r: Vec<f64> = fd.y_end.iter().zip(x).map(|(a, b)| a - b).collect();
        let fp = self.end_time_correction(&fd, span);
        self.cache = Some(Evaluation {
            x: x.to_vec(),
            p,
            r,
            m: fd.monodromy,
            fp,
        });
        self.column_used = Some(ParameterColumn::Variational);
        Ok(())
    }

    /// `ψ(t_end) + k T'(p) F(t_end, y(t_end))`: the sensitivity at fixed end
    /// time plus the move of the end time `t₀ + kT(p)` with the period
    /// (all `n` entries).
    fn end_time_correction(&self, fd: &FlowDerivatives, span: f64) -> Vec<f64> {
        let n = fd.y_end.len();
        let mut fp = fd.sensitivity.clone().unwrap_or_else(|| vec![0.0; n]);
        let dt = self.k as f64 * self.sys.period_derivative();
        if dt != 0.0 {
            let mut f = vec![0.0; n];
            self.sys.rhs(self.t0 + span, &fd.y_end, &mut f);
            for (a, b) in fp.iter_mut().zip(&f) {
                *a += dt * b;
            }
        }
        fp
    }

    /// Floquet multipliers at `(x, p)` (computed once per point).
    pub fn floquet(&mut self, x: &[f64], p: f64) -> Result<Floquet> {
        if let Some((fx, fp, f)) = &self.floquet {
            if fx == x && *fp == p {
                return Ok(f.clone());
            }
        }
        self.evaluate(x, p)?;
        let m = self
            .cache
            .as_ref()
            .map(|c| &c.m)
            .ok_or(Error::NonFinite { t: p })?;
        let f = Floquet::from_monodromy(m)?;
        self.floquet = Some((x.to_vec(), p, f.clone()));
        Ok(f)
    }

    /// The monodromy matrix at `(x, p)`.
    pub fn monodromy(&mut self, x: &[f64], p: f64) -> Result<DMatrix<f64>> {
        self.evaluate(x, p)?;
        self.cache
            .as_ref()
            .map(|c| c.m.clone())
            .ok_or(Error::NonFinite { t: p })
    }
}

impl<S, I> ContinuationProblem for OrbitFamily<S, I>
where
    S: ParametricOde,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    fn dim(&self) -> usize {
        self.cont.len()
    }
    fn residual(&mut self, x: &[f64], p: f64, r: &mut [f64]) -> Result<()> {
        self.evaluate(x, p)?;
        if let Some(c) = &self.cache {
            r.copy_from_slice(&c.r);
        }
        Ok(())
    }
    fn jacobian(&mut self, x: &[f64], p: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) -> Result<()> {
        self.evaluate(x, p)?;
        if let Some(c) = &self.cache {
            fx.copy_from(&c.m);
            for i in 0..fx.nrows() {
                fx[(i, i)] -= 1.0;
            }
            fp.copy_from_slice(&c.fp);
        }
        Ok(())
    }
    fn test_function_count(&self) -> usize {
        3
    }
    fn test_functions(
        &mut self,
        x: &[f64],
        p: f64,
        _t: (&[f64], f64),
        out: &mut [f64],
    ) -> Result<()> {
        let f = self.floquet(x, p)?;
        out.copy_from_slice(&f.test_functions());
        Ok(())
    }
    fn stable(&mut self, x: &[f64], p: f64) -> Result<Option<bool>> {
        Ok(Some(self.floquet(x, p)?.is_stable()))
    }
}

// ---------------------------------------------------------------------------
// Discrete rotating waves (reduced shooting of the cyclically symmetric orbit
// of a tuned chain under a running wave): src/periodic/symmetry.rs.
pub mod symmetry;
pub use symmetry::{shoot_rotating_wave, RotatingWave, SymmetricOrbit};

// ---------------------------------------------------------------------------
// Continuation of hybrid (stick–slip) orbits through changes of the number of
// stick phases: src/periodic/hybrid.rs.
pub mod hybrid;
pub use hybrid::{continue_hybrid, stick_phases, HybridBranch, StickPhaseChange};
pub mod krylov;
pub use krylov::{
    arnoldi, leading_multipliers, shoot_krylov, ArnoldiOptions, ForcingTerm, KrylovOptions,
    KrylovOrbit, LeadingMultipliers, Tangent, TangentProduct, MAX_KRYLOV_DIM,
};

// ---------------------------------------------------------------------------
// Newton–Picard shooting (Newton on the dominant subspace, Picard on the
// complement, subspace iteration recycling the products):
// src/periodic/newton_picard.rs.
pub mod newton_picard;
pub use newton_picard::{shoot_newton_picard, NewtonPicardOptions, NewtonPicardOrbit};

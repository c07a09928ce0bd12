//! Harmonic balance (HB) of a [`MechanicalSystem`] under periodic forcing:
//! residual, analytic Jacobians, alternating frequency–time (AFT) nonlinear
//! forces, a damped Newton solver, continuation in the excitation frequency
//! `Ω`, a forcing factor or a normal-load factor ([`Parameter`]), Hill
//! stability, the one-sector reduction of a tuned cyclic structure under a
//! running wave ([`HarmonicBalance::with_cyclic_symmetry`]) and the exact
//! harmonics of the paper's eq. 13 pulse train
//! ([`HarmonicForcing::half_sine_pulses`]). `docs/frequency-domain.md` has
//! the equations, the oracles and the measured cost.
//!
//! # Equations
//!
//! The system `M q̈ + C q̇ + K q + f_nl(q, q̇) = f_ex(t)` with
//! `f_nl = Σ_j w_j λ_j(u_j, u̇_j)`, `u_j = w_jᵀq` (the contact forces of the
//! [`MechanicalSystem`], the sign of its eq. `M q̈ + … + Σ w_j λ_j = f`, and
//! the user's [`LocalNonlinearity`] elements), is sought as a Fourier series of
//! the fundamental angular frequency `Ω` (the excitation's):
//!
//! `q(t) = Q_0 + Σ_h [Q_{c,h} cos(hΩt) + Q_{s,h} sin(hΩt)]`,
//! `h ∈` the chosen [`Harmonics`] (`0…H`, or odd `1, 3, …, H`).
//!
//! # Layout of the unknowns (NLvib's)
//!
//! `X = [Q_0; Q_{c,1}; Q_{s,1}; …; Q_{c,H}; Q_{s,H}]`, each block the `n`
//! degrees of freedom: the entry of dof `i` in coefficient block `A` is
//! `X[A·n + i]` ([`HarmonicBalance::index`]). This is the real layout of
//! NLvib's `HB_residual.m` (M. Krack, J. Gross, *Harmonic Balance for
//! Nonlinear Vibration Problems*, Springer 2019, sec. 2.4 and app. C), whose
//! complex coefficient is `Q_h = Q_{c,h} − i Q_{s,h}` and `q(t) = Re Σ Q_h e^{ihΩt}`,
//! so results can be exchanged with NLvib as they are. Odd-only sets skip
//! `Q_0` and the even blocks.
//!
//! # Residual
//!
//! Galerkin projection on every harmonic `h` (complex form
//! `(−(hΩ)² M + i hΩ C + K) Q_h + F_{nl,h} − F_{ex,h} = 0`), in real form
//!
//! ```text
//! R_0   = K Q_0 + F_nl,0 − F_ex,0
//! R_c,h = (K − (hΩ)² M) Q_c,h + hΩ C Q_s,h + F_nl,c,h − F_ex,c,h
//! R_s,h = (K − (hΩ)² M) Q_s,h − hΩ C Q_c,h + F_nl,s,h − F_ex,s,h
//! ```
//!
//! with `F_c,h = (2/T)∫ f cos hΩt dt`, `F_s,h = (2/T)∫ f sin hΩt dt`,
//! `F_0 = (1/T)∫ f dt` (the same layout as `X`). [`HarmonicBalance::jacobian`]
//! gives `∂R/∂X` and `∂R/∂Ω` analytically.
//!
//! # AFT
//!
//! For each element, the coefficients of `u = wᵀq` are transformed to `N_t`
//! samples `τ_j = 2πj/N_t` of one period (`τ = Ωt`) by one inverse FFT
//! (`rustfft`), the force and its derivatives `∂λ/∂u`, `∂λ/∂u̇` are evaluated
//! per sample and transformed back. The Jacobian is the exact derivative of
//! this discrete scheme. `N_t ≥ 2(2H + 1)` is required (fewer samples alias the
//! harmonics of the force onto the retained ones and the products of the
//! Jacobian onto each other); a polynomial force of degree `p` is exact for
//! `N_t > (p + 1) H`.
//!
//! Elements: smooth memoryless friction contacts (a law without internal state
//! that does not need the holding force: [`crate::friction::Arctangent`] on a
//! Coulomb or a Stribeck curve), `λ = N f(u̇ + v)`; Jenkins contacts
//! (tangential stiffness `k_t` in series with a Coulomb slider of limit force
//! `N f_s`), marched over the period until the slider state repeats; and
//! dynamic one-state laws whose state rate is affine in `z` ([`crate::friction::LuGre`]),
//! with the periodic internal state integrated exactly on each sample interval
//! (velocity frozen at the midpoint: second order in `N_t`); and the
//! user [`LocalNonlinearity`] forces `f(u, u̇)` such as [`CubicSpring`].
//! An exact set-valued Coulomb contact without `k_t` is solved by DLFT
//! (dynamic Lagrangian frequency–time, Nacivet et al., *J. Sound Vib.* 265,
//! 2003): with `R_o` the residual of everything else, the force is predicted
//! per harmonic as `Λ̂ = −wᵀR_o/(wᵀw) + ε wᵀX` and corrected sample by sample
//! (`λ_pre,j = Λ̂_j − λ_cor,j−1`; stick if `|λ_pre,j| < N f`, else slip at
//! `±N f` and `λ_cor` absorbs the excess), the march of a Jenkins element of
//! stiffness `ε` on `Λ̂/ε`, with its exact Jacobian; penalty `ε` by
//! [`HarmonicBalance::with_dlft_penalty`]. At finite `H` the solution moves
//! with `ε` by less than the truncation error (`docs/frequency-domain.md`).
//! A set-valued law with a Stribeck drop (static coefficient `f_s` above the
//! kinetic `g(v)`, e.g. [`crate::friction::CoulombStribeck`] on a Stribeck
//! curve, [`crate::friction::StaticKinetic`]) is marched with two limits:
//! stick while `|λ_pre,j| ≤ N f_s`, slip at the kinetic force `N g(u̇_j)` in
//! the direction of `λ_pre` (at convergence the sign of the slip velocity),
//! slip going on while `σ λ_pre,j ≥ N g(u̇_j)`; `u̇` is the velocity of the
//! contact's own motion `wᵀX`, and the Jacobian carries `∂g/∂u̇`. The
//! force drops at a new slip, so the residual jumps there and
//! [`HarmonicBalance::solve`] freezes the stick/slip set and accepts a set
//! that is self-consistent with a slip hysteresis (documented there).
//! Continuation in the forcing or the load factor ([`Parameter`]) includes
//! the sensitivity of the DLFT prediction to that factor; with a Stribeck
//! drop every continuation (Ω included) freezes the predictor's set and
//! re-checks it at the corrector's root
//! ([`ContinuationProblem::check_piece`]).
//! DLFT contacts work under the cyclic reduction (evaluated on all sectors).
//! Hill stability is not available with a dynamic law (its state adds
//! exponents) or a DLFT contact (rigid stick gives an exact zero Floquet
//! multiplier, which no finite Hill exponent represents:
//! `docs/frequency-domain.md`, sec. 6).
//!
//! # Example: the Duffing oscillator
//!
//! ```
//! use stickslip::hb::{CubicSpring, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
//! use stickslip::prelude::*;
//!
//! // q̈ + 0.05 q̇ + q + 0.1 q³ = 0.18 cos Ωt
//! let m = Matrices::diagonal(&[1.0], &[0.05], &[1.0])?;
//! let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
//! let forcing = HarmonicForcing::new().cosine(1, vec![0.18])?;
//! let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(7)?, 32)?
//!     .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(0.1)?))?;
//! let x0 = hb.linear_guess(0.5)?;
//! let sol = hb.solve(&x0, 0.5, &NewtonSettings::default())?;
//! assert!(sol.residual < 1e-10);
//! assert!((hb.amplitude(&sol.x, 0, 1) - 0.2378).abs() < 1e-3);
//! # Ok::<(), stickslip::Error>(())
//! ```

mod aft;
mod hill;

use std::fmt::Debug;

use nalgebra::DMatrix;

use crate::continuation::{
    continue_branch, Branch, ContinuationProblem, ContinuationSettings, PieceCheck,
};
use crate::error::{finite, positive, Error, Result};
use crate::excitation::Excitation;
use crate::friction::{ContactState, FrictionLaw};
use crate::system::MechanicalSystem;

use aft::Aft;
pub use hill::HbTest;

/// Largest harmonic accepted (bounds the allocation of the unknowns).
pub const MAX_HARMONIC: usize = 512;
/// Largest dense matrix (entries) the module allocates: Newton and Hill
/// matrices, the full Jacobian behind the cyclic reduction.
pub const MAX_DENSE_ENTRIES: usize = 1 << 25;

/// Checks that a dense `rows × rows` matrix stays within [`MAX_DENSE_ENTRIES`].
fn dense_check(rows: usize, what: &'static str) -> Result<()> {
    if rows.saturating_mul(rows) > MAX_DENSE_ENTRIES {
        return Err(Error::Unsupported {
            what,
            reason: "the dense matrix would exceed MAX_DENSE_ENTRIES: fewer harmonics or dofs",
        });
    }
    Ok(())
}
/// Whether the slip coefficient of `law` is its static one at every speed
/// (a Coulomb slider, `f_s = f_d`), probed over eighteen decades.
fn is_coulomb<L: FrictionLaw + ?Sized>(law: &L) -> bool {
    let f_s = law.static_coefficient();
    [1e-9, 1e-3, 1.0, 1e3, 1e9]
        .iter()
        .all(|&v| (law.slip_coefficient(v, 1.0).0 - f_s).abs() <= 1e-12 * f_s)
}

/// Active sets of the DLFT contacts with a Stribeck drop that one
/// [`HarmonicBalance::solve`] freezes in turn before it gives up.
const MAX_SET_FREEZES: usize = 64;

/// Stages (solves at one drop fraction `θ`) of the drop homotopy of
/// [`HarmonicBalance::solve`] before it gives up.
const MAX_DROP_STAGES: usize = 32;

/// Outcome of [`HarmonicBalance::dlft_check_set`] at a root of a frozen
/// active set.
enum SetCheck {
    /// The frozen set passes the free march's tests (or the free residual is
    /// within the tolerance); `free` is the free residual norm. The set stays
    /// frozen.
    Consistent { free: f64 },
    /// A new set is frozen (the broken decisions changed, or the breakaway
    /// resolution of a cycle).
    Next,
    /// The sets cycle even with the breakaway resolution, or the budget of
    /// [`MAX_SET_FREEZES`] sets is used up; `free` is the free residual norm.
    Cycle { free: f64 },
}

/// The breakaway resolution of two active sets `a`, `b` that alternate: every
/// sample on which they differ slips at the static limit (`±2`) in the
/// direction of the set that slips there (`b`'s if both slip).
fn breakaway_set(a: &[Vec<i8>], b: &[Vec<i8>]) -> Vec<Vec<i8>> {
    a.iter()
        .zip(b)
        .map(|(sa, sb)| {
            sa.iter()
                .zip(sb)
                .map(|(&x, &y)| {
                    if x == y {
                        y
                    } else if y != 0 {
                        2 * y.signum()
                    } else {
                        2 * x.signum()
                    }
                })
                .collect()
        })
        .collect()
}

/// Which second parameter [`HarmonicBalance::dlft_element`] differentiates
/// the DLFT force in (into `dlft_q`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sensitivity {
    /// The forcing factor: `∂R_o/∂s = −F_ex` moves the prediction.
    Forcing,
    /// The normal-load factor: the limit forces `∝ s` and the other
    /// contacts' forces in the prediction.
    Load,
}

/// Largest number of time samples of the AFT accepted.
pub const MAX_TIME_SAMPLES: usize = 1 << 22;
/// Largest `N_t · (m + 1)` (sensitivity table) accepted with a dynamic friction law.
pub const MAX_DYNAMIC_WORK: usize = 1 << 24;

/// One real Fourier coefficient of the layout: the mean `Q_0`, or the cosine
/// `Q_{c,h}` or sine `Q_{s,h}` coefficient of harmonic `h ≥ 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coefficient {
    /// `Q_0`, the constant term.
    Mean,
    /// `Q_{c,h}`, of `cos(hΩt)`.
    Cos(usize),
    /// `Q_{s,h}`, of `sin(hΩt)`.
    Sin(usize),
}

/// The set of retained harmonics: `0, 1, …, H` or the odd `1, 3, …, H`.
///
/// ```
/// use stickslip::hb::{Coefficient, Harmonics};
/// let h = Harmonics::up_to(2)?;
/// assert_eq!(h.layout(), vec![Coefficient::Mean, Coefficient::Cos(1), Coefficient::Sin(1),
///                              Coefficient::Cos(2), Coefficient::Sin(2)]);
/// assert_eq!(Harmonics::odd(5)?.list(), &[1, 3, 5]);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Harmonics {
    list: Vec<usize>,
}

impl Harmonics {
    /// `0, 1, …, H` (`H ≤` [`MAX_HARMONIC`]; `H = 0` is a static problem).
    pub fn up_to(h_max: usize) -> Result<Self> {
        if h_max > MAX_HARMONIC {
            return Err(Error::InvalidParameter {
                name: "harmonics",
                value: h_max as f64,
                reason: "at most MAX_HARMONIC harmonics",
            });
        }
        Ok(Self {
            list: (0..=h_max).collect(),
        })
    }
    /// The odd harmonics `1, 3, …, H` (`H` odd): for systems whose response is
    /// odd under a half-period shift (symmetric nonlinearity, odd forcing).
    pub fn odd(h_max: usize) -> Result<Self> {
        if h_max.is_multiple_of(2) || h_max > MAX_HARMONIC {
            return Err(Error::InvalidParameter {
                name: "harmonics",
                value: h_max as f64,
                reason: "the highest odd harmonic must be odd and at most MAX_HARMONIC",
            });
        }
        Ok(Self {
            list: (1..=h_max).step_by(2).collect(),
        })
    }
    /// The harmonics, increasing.
    pub fn list(&self) -> &[usize] {
        &self.list
    }
    /// The highest harmonic `H`.
    pub fn max(&self) -> usize {
        self.list.last().copied().unwrap_or(0)
    }
    /// The coefficients per degree of freedom in layout order.
    pub fn layout(&self) -> Vec<Coefficient> {
        let mut out = Vec::with_capacity(2 * self.list.len());
        for &h in &self.list {
            if h == 0 {
                out.push(Coefficient::Mean);
            } else {
                out.push(Coefficient::Cos(h));
                out.push(Coefficient::Sin(h));
            }
        }
        out
    }
}

/// External forcing in harmonics of `Ω`:
/// `f_ex(t) = F_0 + Σ_h [F_{c,h} cos(hΩt) + F_{s,h} sin(hΩt)]`, vectors over the dofs.
///
/// It replaces the system's time-domain [`Excitation`] (which HB ignores), so
/// that the forcing follows `Ω` along a frequency response.
///
/// ```
/// use stickslip::hb::HarmonicForcing;
/// let f = HarmonicForcing::new().cosine(1, vec![0.18])?;   // 0.18 cos Ωt on dof 0
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HarmonicForcing {
    terms: Vec<(Coefficient, Vec<f64>)>,
}

impl HarmonicForcing {
    /// No forcing.
    pub fn new() -> Self {
        Self::default()
    }
    fn add(mut self, c: Coefficient, amplitudes: Vec<f64>) -> Result<Self> {
        for &v in &amplitudes {
            finite("forcing amplitude", v)?;
        }
        self.terms.push((c, amplitudes));
        Ok(self)
    }
    /// Adds `F_{c,h} cos(hΩt)` (`h ≥ 1`), one amplitude per dof.
    pub fn cosine(self, h: usize, amplitudes: Vec<f64>) -> Result<Self> {
        positive("forcing harmonic", h as f64)?;
        self.add(Coefficient::Cos(h), amplitudes)
    }
    /// Adds `F_{s,h} sin(hΩt)` (`h ≥ 1`), one amplitude per dof.
    pub fn sine(self, h: usize, amplitudes: Vec<f64>) -> Result<Self> {
        positive("forcing harmonic", h as f64)?;
        self.add(Coefficient::Sin(h), amplitudes)
    }
    /// Adds a constant force `F_0`, one entry per dof.
    pub fn constant(self, amplitudes: Vec<f64>) -> Result<Self> {
        self.add(Coefficient::Mean, amplitudes)
    }

    /// The steady part of the paper's eq. 13 pulse train (the ramp
    /// `1 − e^{−βt}` has died out), `F_i(t) = A_i max(0, sin(Ωt + iΔφ))` on dof
    /// `i`, in its harmonics up to `h_max`: the exact series of the half-wave
    /// rectified sine,
    ///
    /// `max(0, sin θ) = 1/π + ½ sin θ − (2/π) Σ_{k≥1} cos(2kθ)/(4k² − 1)`,
    ///
    /// so with `θ = Ωt + φ_i`: `F_0 = A/π`, `F_{c,1} = (A/2) sin φ`,
    /// `F_{s,1} = (A/2) cos φ`, and for `h = 2k`:
    /// `F_{c,h} = −(2A/π) cos(hφ)/(h² − 1)`, `F_{s,h} = (2A/π) sin(hφ)/(h² − 1)`;
    /// odd `h ≥ 3` vanish. `amplitudes` (one per dof, zeros for unloaded dofs)
    /// and `phase_step` are those of
    /// [`crate::excitation::RampedHalfSine::new`] (a running wave of `k` nodal
    /// diameters on `N` blades: `Δφ = 2πk/N`). The series needs the mean and
    /// the even harmonics: use [`Harmonics::up_to`].
    ///
    /// ```
    /// use stickslip::hb::HarmonicForcing;
    /// let f = HarmonicForcing::half_sine_pulses(vec![1.0; 30], 2.0 * std::f64::consts::PI / 30.0, 8)?;
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn half_sine_pulses(amplitudes: Vec<f64>, phase_step: f64, h_max: usize) -> Result<Self> {
        use std::f64::consts::PI;
        finite("phase_step", phase_step)?;
        if h_max > MAX_HARMONIC {
            return Err(Error::InvalidParameter {
                name: "harmonics",
                value: h_max as f64,
                reason: "at most MAX_HARMONIC harmonics",
            });
        }
        let phase = |i: usize| i as f64 * phase_step;
        let mut out = Self::new().constant(amplitudes.iter().map(|a| a / PI).collect())?;
        if h_max >= 1 {
            let c = amplitudes
                .iter()
                .enumerate()
                .map(|(i, a)| 0.5 * a * phase(i).sin())
                .collect();
            let s = amplitudes
                .iter()
                .enumerate()
                .map(|(i, a)| 0.5 * a * phase(i).cos())
                .collect();
            out = out.cosine(1, c)?.sine(1, s)?;
        }
        for h in (2..=h_max).step_by(2) {
            let hf = h as f64;
            let d = 2.0 / (PI * (hf * hf - 1.0));
            let c = amplitudes
                .iter()
                .enumerate()
                .map(|(i, a)| -d * a * (hf * phase(i)).cos())
                .collect();
            let s = amplitudes
                .iter()
                .enumerate()
                .map(|(i, a)| d * a * (hf * phase(i)).sin())
                .collect();
            out = out.cosine(h, c)?.sine(h, s)?;
        }
        Ok(out)
    }
}

/// A local nonlinear force `f(u, u̇)` acting along a direction `w`
/// (`u = wᵀq`, the force enters the equations as `+w f` on the left-hand side,
/// like the contact forces): polynomial springs, nonlinear dampers, any smooth
/// element the [`MechanicalSystem`] does not model. Added with
/// [`HarmonicBalance::with_nonlinearity`].
///
/// ```
/// use stickslip::hb::LocalNonlinearity;
/// /// Quadratic damper f = c u² u̇.
/// #[derive(Debug)]
/// struct Quadratic(f64);
/// impl LocalNonlinearity for Quadratic {
///     fn force(&self, u: f64, v: f64) -> (f64, f64, f64) {
///         (self.0 * u * u * v, 2.0 * self.0 * u * v, self.0 * u * u)
///     }
/// }
/// assert_eq!(Quadratic(2.0).force(1.0, 3.0), (6.0, 12.0, 2.0));
/// ```
pub trait LocalNonlinearity: Debug + Send + Sync {
    /// `(f, ∂f/∂u, ∂f/∂u̇)` at displacement `u` and velocity `u̇`.
    fn force(&self, u: f64, u_dot: f64) -> (f64, f64, f64);
}

/// Cubic spring `f = k₃ u³` (the Duffing nonlinearity).
///
/// ```
/// use stickslip::hb::{CubicSpring, LocalNonlinearity};
/// assert_eq!(CubicSpring::new(0.1)?.force(2.0, 0.0), (0.8, 1.2000000000000002, 0.0));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicSpring {
    k3: f64,
}

impl CubicSpring {
    /// Spring of cubic stiffness `k3` (finite; negative softens).
    pub fn new(k3: f64) -> Result<Self> {
        finite("k3", k3)?;
        Ok(Self { k3 })
    }
}

impl LocalNonlinearity for CubicSpring {
    fn force(&self, u: f64, _u_dot: f64) -> (f64, f64, f64) {
        (self.k3 * u * u * u, 3.0 * self.k3 * u * u, 0.0)
    }
}

/// What one nonlinear element is.
#[derive(Debug)]
enum Source {
    /// Memoryless friction contact `j` of the system: `λ = N f(u̇ + v)`.
    Friction {
        contact: usize,
        normal: f64,
        velocity: f64,
    },
    /// Dynamic (one-state) friction contact `j`: `λ = N f(u̇ + v, z)`, periodic `z`.
    Dynamic {
        contact: usize,
        normal: f64,
        velocity: f64,
    },
    /// Jenkins contact: spring `k_t`, Coulomb slider of limit force `f_s`.
    Jenkins { k_t: f64, f_s: f64 },
    /// Set-valued contact `j` by DLFT, static limit force `f_s = N f_s`;
    /// with `kinetic` (a Stribeck drop) the slip force is `N g(u̇)` of the
    /// law's [`FrictionLaw::slip_coefficient`], else `f_s` (Coulomb).
    Dlft {
        f_s: f64,
        contact: usize,
        normal: f64,
        kinetic: bool,
    },
    /// A user force.
    User(Box<dyn LocalNonlinearity>),
}

#[derive(Debug)]
struct Element {
    direction: Vec<(usize, f64)>,
    source: Source,
}

/// Settings of [`HarmonicBalance::solve`].
///
/// ```
/// use stickslip::hb::NewtonSettings;
/// let s = NewtonSettings::default().max_iterations(30).tolerance(1e-12)?;
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    max_iterations: usize,
    tolerance: f64,
    /// Modified (chord) Newton: refresh the Jacobian when the residual
    /// contraction `‖R_{k+1}‖₂/‖R_k‖₂` exceeds this (`None`: full Newton).
    chord: Option<f64>,
}

impl Default for NewtonSettings {
    /// 50 iterations, `‖R‖_∞ ≤ 10⁻¹⁰`, full Newton.
    fn default() -> Self {
        Self {
            max_iterations: 50,
            tolerance: 1e-10,
            chord: None,
        }
    }
}

impl NewtonSettings {
    /// Iteration budget.
    pub fn max_iterations(self, max_iterations: usize) -> Self {
        Self {
            max_iterations,
            ..self
        }
    }
    /// Convergence on `‖R(X)‖_∞ ≤ tolerance` (absolute, in force units).
    pub fn tolerance(self, tolerance: f64) -> Result<Self> {
        positive("tolerance", tolerance)?;
        Ok(Self { tolerance, ..self })
    }
    /// Modified (chord) Newton (Kelley, *Iterative Methods for Linear and
    /// Nonlinear Equations*, SIAM 1995, sec. 5.4; Deuflhard, *Newton Methods
    /// for Nonlinear Problems*, Springer 2004, sec. 2.1.4): the LU
    /// factorisation of one Jacobian is reused for the steps `Δ_k = −J⁻¹R(X_k)`
    /// while the residual contracts, `‖R(X_k + Δ_k)‖₂ ≤ refresh_above ·
    /// ‖R(X_k)‖₂`; above that rate the Jacobian is refreshed at the next
    /// iterate, and a chord step that does not decrease the residual is
    /// discarded and redone as a full (line-searched) Newton step. The first
    /// matrix of a solve is the last one of the previous chord solve of the
    /// same problem (a march over frequencies pays for few Jacobians). The
    /// convergence test and the iteration budget are those of full Newton, so
    /// the solution satisfies the same `‖R‖_∞ ≤ tolerance`.
    ///
    /// Errors: `refresh_above` outside `(0, 1)`.
    pub fn chord(self, refresh_above: f64) -> Result<Self> {
        if !(refresh_above > 0.0 && refresh_above < 1.0) {
            return Err(Error::InvalidParameter {
                name: "refresh_above",
                value: refresh_above,
                reason: "the contraction rate that refreshes the Jacobian must lie in (0, 1)",
            });
        }
        Ok(Self {
            chord: Some(refresh_above),
            ..self
        })
    }
}

/// A converged harmonic-balance solution.
#[derive(Debug, Clone, PartialEq)]
pub struct HbSolution {
    /// The coefficients `X` (see the [module docs](self) for the layout).
    pub x: Vec<f64>,
    /// The excitation frequency `Ω`.
    pub omega: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Jacobians evaluated (and factorised); equal to [`Self::iterations`]
    /// in full Newton, fewer with [`NewtonSettings::chord`].
    pub jacobians: usize,
    /// `‖R(X)‖_∞` at the solution.
    pub residual: f64,
}

/// A [`HarmonicBalance::solve`] that did not converge: the error and the
/// last iterate, to restart from, inspect or pass to another method.
///
/// ```
/// use stickslip::hb::{CubicSpring, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
/// use stickslip::prelude::*;
///
/// let m = Matrices::diagonal(&[1.0], &[0.05], &[1.0])?;
/// let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
/// let forcing = HarmonicForcing::new().cosine(1, vec![0.18])?;
/// let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(3)?, 16)?
///     .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(0.1)?))?;
/// let x0 = hb.linear_guess(1.0)?;
/// let fail = hb.solve(&x0, 1.0, &NewtonSettings::default().max_iterations(2)).unwrap_err();
/// assert!(matches!(fail.error, Error::NoConvergence { iterations: 2, .. }));
/// assert_eq!((fail.iterations, fail.history.len()), (2, 3));
/// // restart from the last iterate
/// let sol = hb.solve(&fail.x, fail.omega, &NewtonSettings::default())?;
/// assert!(sol.residual < 1e-10);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HbFailure {
    /// What went wrong ([`Error::NoConvergence`], [`Error::SingularJacobian`],
    /// the residual's own error).
    pub error: Error,
    /// The last iterate `X` (the initial guess if the first residual failed).
    pub x: Vec<f64>,
    /// The frequency `Ω` of the solve.
    pub omega: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// `‖R(X)‖_∞` at [`Self::x`] (`∞` if it could not be evaluated).
    pub residual: f64,
    /// `‖R‖_∞` at every iterate.
    pub history: Vec<f64>,
}

impl std::fmt::Display for HbFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (Ω = {}, last residual {:e} after {} iterations)",
            self.error, self.omega, self.residual, self.iterations
        )
    }
}

impl std::error::Error for HbFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl From<HbFailure> for Error {
    fn from(f: HbFailure) -> Self {
        f.error
    }
}

/// The harmonic-balance problem of a [`MechanicalSystem`] with harmonic
/// forcing (see the [module docs](self) for the equations and the layout).
///
/// It is a [`ContinuationProblem`] in `p = Ω`; [`Self::frequency_response`]
/// traces a branch, with Hill stability ([`Self::with_stability`]) and the
/// location of the amplitude peak ([`Self::with_peak`]) if asked.
#[derive(Debug)]
pub struct HarmonicBalance<L, E> {
    system: MechanicalSystem<L, E>,
    harmonics: Harmonics,
    layout: Vec<Coefficient>,
    n: usize,
    forcing: Vec<f64>,
    elements: Vec<Element>,
    aft: Aft,
    stability: bool,
    peak: Option<(usize, usize)>,
    coef: Vec<f64>,
    local_f: Vec<f64>,
    local_g: Vec<f64>,
    local_j: DMatrix<f64>,
    local_jv: DMatrix<f64>,
    scratch_r: Vec<f64>,
    /// Elements evaluated by the AFT (all, or those touching sector 0).
    active: Vec<usize>,
    /// One-sector reduction: per active element, `Some((i, j))` if it is the
    /// active element at position `i` shifted by `j` sectors (same source,
    /// `N_t j Δφ/2π` an integer): its force is that one's rotated, no AFT.
    twins: Vec<Option<(usize, usize)>>,
    /// `F_A`, `∂F_A/∂Ω`, `∂F_A/∂U_B` of every active element of the last
    /// evaluation (the source of a twin), and the sector rotations `(sin, cos)`
    /// at `b·N + j` (copied from the reduction).
    twin_store: Vec<(Vec<f64>, Vec<f64>, DMatrix<f64>)>,
    twin_rot: Vec<(f64, f64)>,
    twin_sectors: usize,
    cyclic: Option<Cyclic>,
    /// Factors on the forcing and on every contact's normal load (continuation
    /// parameters of [`Parameter`]).
    forcing_scale: f64,
    load_scale: f64,
    /// Evaluate `∂λ/∂(load scale)` instead of `λ` in [`Self::nonlinear`].
    load_derivative: bool,
    /// DLFT penalty `ε` and the work matrices `∂Ũ/∂X`, `(∂F/∂Ũ)(∂Ũ/∂X)` (`m × n m`).
    dlft_penalty: f64,
    dlft_g: DMatrix<f64>,
    dlft_jg: DMatrix<f64>,
    /// Per element, the active set of its last DLFT march with a Stribeck
    /// drop (`0` stick, `±1` slip direction per sample; empty for the other
    /// elements), and whether [`Self::solve`] has frozen those sets.
    dlft_sets: Vec<Vec<i8>>,
    dlft_frozen: bool,
    /// Per element, the set violation of its last frozen march
    /// (`Aft::set_violation`).
    dlft_violation: Vec<f64>,
    /// Per element, `Aft::set_next` of its last frozen march.
    dlft_next: Vec<Vec<i8>>,
    /// The sets a continuation step has frozen (`ContinuationProblem::check_piece`).
    dlft_tried: Vec<Vec<Vec<i8>>>,
    /// Fraction `θ` of the Stribeck drop in the kinetic force of DLFT
    /// contacts, `λ_θ = θ σ N g(u̇) + (1 − θ) σ N f_s`: 1 (the law) except
    /// during the drop homotopy of [`Self::solve`].
    dlft_drop: f64,
    /// Sensitivity of the residual to a second parameter (forcing or load
    /// factor) while a [`ParameterProblem`] evaluates its Jacobian with
    /// DLFT contacts (full-ring rows; empty without DLFT).
    dlft_q: Vec<f64>,
    dlft_q_mode: Option<Sensitivity>,
    /// Bifurcation tests and the last Hill multipliers.
    hill: hill::HillState,
    /// The last factorised Jacobian of a chord solve ([`NewtonSettings::chord`]).
    chord_lu: Option<LuFactors>,
}

/// LU factors of a harmonic-balance Jacobian.
type LuFactors = nalgebra::linalg::LU<f64, nalgebra::Dyn, nalgebra::Dyn>;

/// One-sector reduction of a tuned cyclic structure under a running wave.
#[derive(Debug, Clone)]
struct Cyclic {
    /// Dofs per sector `s` (sector `j` holds dofs `j s … j s + s − 1`).
    sector: usize,
    /// Number of sectors `N`.
    sectors: usize,
    full_x: Vec<f64>,
    full_r: Vec<f64>,
    full_fx: DMatrix<f64>,
    full_fp: Vec<f64>,
    /// `(sin θ, cos θ)` of the rotation of sector `j`, `θ = h j Δφ`, at
    /// `rot[b·N + j]` for the block `b` of harmonic `h` (tabulated once).
    rot: Vec<(f64, f64)>,
    /// The linear operator reduced to sector 0 (see [`Cyclic::reduced_linear`]):
    /// per block `b`, `[K̄]` for the mean, `[K_c, K_s, M_c, M_s, C_c, C_s]` for
    /// the cosine block of `h` (`X_c = Σ_j X_{0j} cos θ_j`, `X_s = Σ_j X_{0j} sin θ_j`,
    /// `X_{0j}` the sector-0 rows, sector-`j` columns), empty for a sine block.
    lin: Vec<Vec<DMatrix<f64>>>,
}

impl Cyclic {
    /// Adds the linear part of the reduced residual to `r` (sector 0, at the
    /// sector-0 coefficients `x`): the balance of [`Self::reduced_linear`],
    /// `R̄ = K̄ Q̄` for the mean and, per harmonic, `R_c = D_c Q_c + D_s Q_s +
    /// w (C_c Q_s − C_s Q_c)`, `R_s = D_c Q_s − D_s Q_c − w (C_c Q_c + C_s Q_s)`,
    /// minus the sector-0 forcing `f0` (already scaled).
    fn reduced_linear_residual(
        &self,
        layout: &[Coefficient],
        x: &[f64],
        omega: f64,
        f0: impl Fn(usize) -> f64,
        r: &mut [f64],
    ) {
        let s = self.sector;
        let mut b = 0;
        while b < layout.len() {
            match layout[b] {
                Coefficient::Mean => {
                    let k0 = &self.lin[b][0];
                    for l in 0..s {
                        let mut v = -f0(b * s + l);
                        for l2 in 0..s {
                            v += k0[(l, l2)] * x[b * s + l2];
                        }
                        r[b * s + l] += v;
                    }
                    b += 1;
                }
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    let [kc, ks, mc, ms, cc, cs] = &self.lin[b][..] else {
                        b += 2;
                        continue;
                    };
                    let w = h as f64 * omega;
                    let (bc, bs) = (b * s, (b + 1) * s);
                    for l in 0..s {
                        let (mut rc, mut rs) = (-f0(bc + l), -f0(bs + l));
                        for l2 in 0..s {
                            let dc = kc[(l, l2)] - w * w * mc[(l, l2)];
                            let ds = ks[(l, l2)] - w * w * ms[(l, l2)];
                            let (qc, qs) = (x[bc + l2], x[bs + l2]);
                            rc += dc * qc + ds * qs + w * (cc[(l, l2)] * qs - cs[(l, l2)] * qc);
                            rs += dc * qs - ds * qc - w * (cc[(l, l2)] * qc + cs[(l, l2)] * qs);
                        }
                        r[bc + l] += rc;
                        r[bs + l] += rs;
                    }
                    b += 2;
                }
            }
        }
    }

    /// Adds the linear part of the reduced `∂R/∂X` to `fx` and of `∂R/∂Ω`
    /// (at the sector-0 coefficients `x`) to `fp`. For the cosine/sine pair of
    /// `h`, `w = hΩ`, `D_{c,s} = K_{c,s} − w² M_{c,s}`: the sector-0 balance
    /// `R_c = D_c Q_c + D_s Q_s + w (C_c Q_s − C_s Q_c)`,
    /// `R_s = D_c Q_s − D_s Q_c − w (C_c Q_c + C_s Q_s)` (the full residual with
    /// `Q(j)` the rotated copies), so `∂R_c/∂Q_c = ∂R_s/∂Q_s = D_c − w C_s`,
    /// `∂R_c/∂Q_s = −∂R_s/∂Q_c = D_s + w C_c`.
    fn reduced_linear(
        &self,
        layout: &[Coefficient],
        x: &[f64],
        omega: f64,
        fx: &mut DMatrix<f64>,
        fp: &mut [f64],
    ) {
        let s = self.sector;
        let mut b = 0;
        while b < layout.len() {
            match layout[b] {
                Coefficient::Mean => {
                    let k0 = &self.lin[b][0];
                    for l in 0..s {
                        for l2 in 0..s {
                            fx[(b * s + l, b * s + l2)] += k0[(l, l2)];
                        }
                    }
                    b += 1;
                }
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    let [kc, ks, mc, ms, cc, cs] = &self.lin[b][..] else {
                        b += 2;
                        continue;
                    };
                    let hf = h as f64;
                    let w = hf * omega;
                    let (bc, bs) = (b * s, (b + 1) * s);
                    for l in 0..s {
                        let (mut pc, mut ps) = (0.0, 0.0);
                        for l2 in 0..s {
                            let dc = kc[(l, l2)] - w * w * mc[(l, l2)];
                            let ds = ks[(l, l2)] - w * w * ms[(l, l2)];
                            let diag = dc - w * cs[(l, l2)];
                            let off = ds + w * cc[(l, l2)];
                            fx[(bc + l, bc + l2)] += diag;
                            fx[(bs + l, bs + l2)] += diag;
                            fx[(bc + l, bs + l2)] += off;
                            fx[(bs + l, bc + l2)] -= off;
                            let (qc, qs) = (x[bc + l2], x[bs + l2]);
                            let dm = -2.0 * hf * hf * omega;
                            pc += dm * (mc[(l, l2)] * qc + ms[(l, l2)] * qs)
                                + hf * (cc[(l, l2)] * qs - cs[(l, l2)] * qc);
                            ps += dm * (mc[(l, l2)] * qs - ms[(l, l2)] * qc)
                                - hf * (cc[(l, l2)] * qc + cs[(l, l2)] * qs);
                        }
                        fp[bc + l] += pc;
                        fp[bs + l] += ps;
                    }
                    b += 2;
                }
            }
        }
    }
}

/// Adds one element's Jacobian `J_e = ∂F_A/∂U_B` (`m × m`) and `∂F_A/∂Ω`
/// (`g`) on the direction `dir` to the one-sector `fx`, `fp`: the sector-0
/// rows `(A, d)`, `d < s`, and the columns of dof `d₂` (sector `j = d₂ / s`,
/// local dof `l₂`) contracted with `∂X_full/∂X` (the rotation of sector `j`:
/// `X_c(j) = X_c cos θ_j + X_s sin θ_j`, `X_s(j) = X_s cos θ_j − X_c sin θ_j`),
/// as [`HarmonicBalance::reduce_jacobian`] does on the full matrix.
fn scatter_reduced(
    cy: &Cyclic,
    layout: &[Coefficient],
    dir: &[(usize, f64)],
    jac: &DMatrix<f64>,
    g: &[f64],
    fx: &mut DMatrix<f64>,
    fp: &mut [f64],
) {
    let (s, sectors) = (cy.sector, cy.sectors);
    let m = layout.len();
    for &(d, w) in dir.iter().filter(|(d, _)| *d < s) {
        for a in 0..m {
            let row = a * s + d;
            fp[row] += w * g[a];
            for (b, coef) in layout.iter().enumerate() {
                let v = w * jac[(a, b)];
                for &(d2, w2) in dir {
                    let (j, l2) = (d2 / s, d2 % s);
                    let vv = v * w2;
                    match *coef {
                        Coefficient::Mean => fx[(row, b * s + l2)] += vv,
                        Coefficient::Cos(_) => {
                            let (sn, cs) = cy.rot[b * sectors + j];
                            fx[(row, b * s + l2)] += vv * cs;
                            fx[(row, (b + 1) * s + l2)] += vv * sn;
                        }
                        Coefficient::Sin(_) => {
                            // the rotation of the pair, tabulated at both blocks
                            let (sn, cs) = cy.rot[b * sectors + j];
                            fx[(row, (b - 1) * s + l2)] -= vv * sn;
                            fx[(row, b * s + l2)] += vv * cs;
                        }
                    }
                }
            }
        }
    }
}

impl<L: FrictionLaw, E: Excitation> HarmonicBalance<L, E> {
    /// HB of `system` under `forcing` with the `harmonics` and `time_samples`
    /// samples per period in the AFT.
    ///
    /// Errors: `time_samples < 2(2H + 1)` (aliasing) or above
    /// [`MAX_TIME_SAMPLES`]; a forcing vector of the wrong length or on a
    /// harmonic not in the set; a contact HB cannot represent yet (set-valued
    /// law on a moving belt, set-valued contacts of
    /// non-orthogonal directions, a dynamic law not affine in its state, a
    /// Jenkins slider with a Stribeck drop): [`Error::Unsupported`]; `H = 0`
    /// with contacts.
    pub fn new(
        system: MechanicalSystem<L, E>,
        forcing: HarmonicForcing,
        harmonics: Harmonics,
        time_samples: usize,
    ) -> Result<Self> {
        let n = system.dofs();
        let h_max = harmonics.max();
        let min = 2 * (2 * h_max + 1);
        if time_samples < min || time_samples > MAX_TIME_SAMPLES {
            return Err(Error::InvalidParameter {
                name: "time_samples",
                value: time_samples as f64,
                reason: "the AFT needs 2(2H + 1) <= N_t <= MAX_TIME_SAMPLES samples per period \
                         (fewer alias the force harmonics onto the retained ones)",
            });
        }
        let layout = harmonics.layout();
        let m = layout.len();
        dense_check(
            n.saturating_mul(m),
            "a harmonic-balance Jacobian this large",
        )?;
        let mut forced = vec![0.0; n * m];
        for (c, amps) in &forcing.terms {
            if amps.len() != n {
                return Err(Error::DimensionMismatch {
                    what: "forcing amplitudes (one per dof)",
                    expected: n,
                    found: amps.len(),
                });
            }
            let Some(block) = layout.iter().position(|l| l == c) else {
                return Err(Error::InvalidParameter {
                    name: "forcing harmonic",
                    value: match c {
                        Coefficient::Mean => 0.0,
                        Coefficient::Cos(h) | Coefficient::Sin(h) => *h as f64,
                    },
                    reason: "the forcing acts on a harmonic outside the harmonic set",
                });
            };
            for (i, a) in amps.iter().enumerate() {
                forced[block * n + i] += a;
            }
        }
        let mut elements = Vec::new();
        for (j, c) in system.contact_elements().iter().enumerate() {
            let law = c.law();
            let source = if let Some(k_t) = c.tangential_stiffness() {
                let f_s = law.static_coefficient();
                let coulomb = is_coulomb(law);
                if !coulomb {
                    return Err(Error::Unsupported {
                        what: "harmonic balance of a Jenkins contact with a Stribeck slider",
                        reason: "the AFT Jenkins element has a Coulomb slider (f_s = f_d)",
                    });
                }
                Source::Jenkins {
                    k_t,
                    f_s: c.normal_load() * f_s,
                }
            } else if law.internal_states() == 1 {
                // the AFT integrates ż = r(v, z) exactly for r affine in z (LuGre)
                let zs = law.steady_state(1.0).abs().max(1e-300);
                let affine = [-1.0, 1e-3, 1.0].iter().all(|&v| {
                    let r = |z: f64| law.state_rate(&ContactState::sliding(v).with_z(z));
                    let (r0, r1, r2) = (r(0.0), r(zs), r(2.0 * zs));
                    (r2 - 2.0 * r1 + r0).abs() <= 1e-9 * (r0.abs() + r1.abs() + r2.abs() + 1e-300)
                });
                if !affine {
                    return Err(Error::Unsupported {
                        what: "harmonic balance of a dynamic friction law whose state rate is not affine in z",
                        reason: "the AFT integrates the internal state exactly for dz/dt = r0(v) + r1(v) z (LuGre)",
                    });
                }
                Source::Dynamic {
                    contact: j,
                    normal: c.normal_load(),
                    velocity: c.surface_velocity(),
                }
            } else if law.internal_states() > 1 {
                return Err(Error::Unsupported {
                    what: "harmonic balance of a friction law with several internal states",
                    reason: "the AFT solves one periodic internal state per contact",
                });
            } else if law.needs_holding() {
                let f_s = law.static_coefficient();
                let kinetic = !is_coulomb(law);
                if c.surface_velocity() != 0.0 {
                    return Err(Error::Unsupported {
                        what: "harmonic balance (DLFT) of a contact on a moving belt",
                        reason: "the DLFT displacement u + v t is not periodic: use Arctangent",
                    });
                }
                Source::Dlft {
                    f_s: c.normal_load() * f_s,
                    contact: j,
                    normal: c.normal_load(),
                    kinetic,
                }
            } else {
                Source::Friction {
                    contact: j,
                    normal: c.normal_load(),
                    velocity: c.surface_velocity(),
                }
            };
            elements.push(Element {
                direction: c.direction().to_vec(),
                source,
            });
        }
        if h_max == 0 && !elements.is_empty() {
            return Err(Error::InvalidParameter {
                name: "harmonics",
                value: 0.0,
                reason: "H = 0 (statics) cannot represent a friction contact: use H >= 1",
            });
        }
        let dlft: Vec<&Element> = elements
            .iter()
            .filter(|e| matches!(e.source, Source::Dlft { .. }))
            .collect();
        for (i, a) in dlft.iter().enumerate() {
            for b in &dlft[..i] {
                let dot: f64 = a
                    .direction
                    .iter()
                    .map(|&(d, w)| {
                        w * b
                            .direction
                            .iter()
                            .filter(|(d2, _)| *d2 == d)
                            .map(|(_, w2)| w2)
                            .sum::<f64>()
                    })
                    .sum();
                if dot != 0.0 {
                    return Err(Error::Unsupported {
                        what: "harmonic balance (DLFT) of set-valued contacts with coupled directions",
                        reason: "the DLFT contacts' directions must be orthogonal (each predicts its force from the linear residual alone)",
                    });
                }
            }
        }
        let has_dlft = !dlft.is_empty();
        let dlft_penalty = (0..n)
            .map(|i| system.stiffness()[(i, i)])
            .fold(0.0_f64, f64::max);
        let dlft_penalty = if dlft_penalty > 0.0 && dlft_penalty.is_finite() {
            dlft_penalty
        } else {
            1.0
        };
        let n_elements = elements.len();
        let dlft_sets: Vec<Vec<i8>> = elements
            .iter()
            .map(|e| match e.source {
                Source::Dlft { kinetic: true, .. } => vec![0; time_samples],
                _ => Vec::new(),
            })
            .collect();
        let mut aft = Aft::new(layout.clone(), h_max, time_samples);
        if elements
            .iter()
            .any(|e| matches!(e.source, Source::Dlft { kinetic: true, .. }))
        {
            aft.enable_dlft_kinetic();
        }
        if elements
            .iter()
            .any(|e| matches!(e.source, Source::Dynamic { .. }))
        {
            if time_samples.saturating_mul(m + 1) > MAX_DYNAMIC_WORK {
                return Err(Error::InvalidParameter {
                    name: "time_samples",
                    value: time_samples as f64,
                    reason: "N_t (2H + 2) exceeds MAX_DYNAMIC_WORK for a dynamic friction law",
                });
            }
            aft.enable_dynamic();
        }
        Ok(Self {
            system,
            harmonics,
            n,
            forcing: forced,
            elements,
            aft,
            stability: false,
            peak: None,
            coef: vec![0.0; m],
            local_f: vec![0.0; m],
            local_g: vec![0.0; m],
            local_j: DMatrix::zeros(m, m),
            local_jv: DMatrix::zeros(m, m),
            scratch_r: vec![0.0; n * m],
            active: (0..n_elements).collect(),
            twins: Vec::new(),
            twin_store: Vec::new(),
            twin_rot: Vec::new(),
            twin_sectors: 0,
            cyclic: None,
            forcing_scale: 1.0,
            load_scale: 1.0,
            load_derivative: false,
            dlft_penalty,
            dlft_g: if has_dlft {
                DMatrix::zeros(m, n * m)
            } else {
                DMatrix::zeros(0, 0)
            },
            dlft_jg: if has_dlft {
                DMatrix::zeros(m, n * m)
            } else {
                DMatrix::zeros(0, 0)
            },
            dlft_violation: vec![0.0; dlft_sets.len()],
            dlft_next: dlft_sets.clone(),
            dlft_sets,
            dlft_tried: Vec::new(),
            dlft_drop: 1.0,
            dlft_frozen: false,
            dlft_q: if has_dlft {
                vec![0.0; n * m]
            } else {
                Vec::new()
            },
            dlft_q_mode: None,
            layout,
            hill: hill::HillState::default(),
            chord_lu: None,
        })
    }

    /// Adds a local nonlinear force `element` acting along `direction`
    /// (`(dof, coefficient)` pairs).
    pub fn with_nonlinearity(
        mut self,
        direction: Vec<(usize, f64)>,
        element: Box<dyn LocalNonlinearity>,
    ) -> Result<Self> {
        if direction.is_empty() {
            return Err(Error::DimensionMismatch {
                what: "entries of a nonlinearity direction",
                expected: 1,
                found: 0,
            });
        }
        for &(dof, c) in &direction {
            finite("direction coefficient", c)?;
            if dof >= self.n {
                return Err(Error::InvalidParameter {
                    name: "direction dof",
                    value: dof as f64,
                    reason: "outside the system's degrees of freedom",
                });
            }
        }
        if self.harmonics.max() == 0 {
            return Err(Error::InvalidParameter {
                name: "harmonics",
                value: 0.0,
                reason: "H = 0 (statics) with a nonlinear element: use H >= 1",
            });
        }
        if self.cyclic.is_some() {
            return Err(Error::Unsupported {
                what: "a nonlinearity added after the cyclic-symmetry reduction",
                reason: "add every element before with_cyclic_symmetry",
            });
        }
        self.active.push(self.elements.len());
        self.elements.push(Element {
            direction,
            source: Source::User(element),
        });
        Ok(self)
    }

    /// Report Hill stability at every point of a continuation
    /// ([`ContinuationProblem::stable`]); not with the cyclic reduction or a
    /// dynamic friction law (points then carry `None`).
    pub fn with_stability(self, on: bool) -> Self {
        Self {
            stability: on,
            ..self
        }
    }

    /// The DLFT penalty `ε` of the set-valued contacts (force per displacement;
    /// default: the largest diagonal entry of `K`). It changes the Newton
    /// path, not the converged solution (see the [module docs](self)).
    pub fn with_dlft_penalty(self, epsilon: f64) -> Result<Self> {
        positive("dlft penalty", epsilon)?;
        Ok(Self {
            dlft_penalty: epsilon,
            ..self
        })
    }

    /// Whether a contact is solved by DLFT (a set-valued law without `k_t`).
    fn has_dlft(&self) -> bool {
        self.elements
            .iter()
            .any(|e| matches!(e.source, Source::Dlft { .. }))
    }

    /// Locate the peak of the amplitude of harmonic `h ≥ 1` of dof `dof` along a
    /// branch: test function `d(Q_c² + Q_s²)/ds`, reported as
    /// [`crate::continuation::SpecialKind::Test`]`(0)`.
    pub fn with_peak(self, dof: usize, h: usize) -> Result<Self> {
        if dof >= self.x_dofs() || h == 0 || !self.harmonics.list.contains(&h) {
            return Err(Error::InvalidParameter {
                name: "peak harmonic",
                value: h as f64,
                reason: "needs a dof of the system and a harmonic h >= 1 of the set",
            });
        }
        Ok(Self {
            peak: Some((dof, h)),
            ..self
        })
    }

    /// The system.
    pub fn system(&self) -> &MechanicalSystem<L, E> {
        &self.system
    }
    /// The harmonic set.
    pub fn harmonics(&self) -> &Harmonics {
        &self.harmonics
    }
    /// The coefficient layout per dof.
    pub fn layout(&self) -> &[Coefficient] {
        &self.layout
    }
    /// Samples per period of the AFT.
    pub fn time_samples(&self) -> usize {
        self.aft.n_t
    }
    /// Number of unknowns `n · m` (`m` coefficients per dof).
    pub fn unknowns(&self) -> usize {
        self.x_dofs() * self.layout.len()
    }

    /// Dofs carried by `X`: all of them, or one sector's under the cyclic reduction.
    pub fn x_dofs(&self) -> usize {
        self.cyclic.as_ref().map_or(self.n, |c| c.sector)
    }

    /// Index in `X` of coefficient `c` of dof `dof`, `None` if `c` is not in
    /// the layout or `dof` not in the system.
    pub fn index(&self, dof: usize, c: Coefficient) -> Option<usize> {
        let nx = self.x_dofs();
        if dof >= nx {
            return None;
        }
        self.layout
            .iter()
            .position(|l| *l == c)
            .map(|b| b * nx + dof)
    }

    /// `(Q_c, Q_s)` of harmonic `h ≥ 1` of dof `dof` (zeros if not retained).
    pub fn harmonic(&self, x: &[f64], dof: usize, h: usize) -> (f64, f64) {
        let get = |c| {
            self.index(dof, c)
                .and_then(|i| x.get(i))
                .copied()
                .unwrap_or(0.0)
        };
        (get(Coefficient::Cos(h)), get(Coefficient::Sin(h)))
    }

    /// Amplitude `|Q_h| = √(Q_c² + Q_s²)` of harmonic `h` of dof `dof`
    /// (`|Q_0|` for `h = 0`).
    pub fn amplitude(&self, x: &[f64], dof: usize, h: usize) -> f64 {
        if h == 0 {
            return self
                .index(dof, Coefficient::Mean)
                .and_then(|i| x.get(i))
                .map_or(0.0, |v| v.abs());
        }
        let (c, s) = self.harmonic(x, dof, h);
        c.hypot(s)
    }

    fn check(&self, x: &[f64], omega: f64, len: usize, what: &'static str) -> Result<()> {
        let nu = self.unknowns();
        if x.len() != nu {
            return Err(Error::DimensionMismatch {
                what: "harmonic-balance unknowns X",
                expected: nu,
                found: x.len(),
            });
        }
        if len != nu {
            return Err(Error::DimensionMismatch {
                what,
                expected: nu,
                found: len,
            });
        }
        positive("omega", omega)?;
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "X",
                value: *v,
                reason: "harmonic coefficients must be finite",
            });
        }
        Ok(())
    }

    /// Linear part `(K − (hΩ)² M) Q ± hΩ C Q` and `−F_ex` into `r`.
    fn linear_residual(&self, x: &[f64], omega: f64, r: &mut [f64]) {
        let n = self.n;
        let (m, c, k) = (
            self.system.mass(),
            self.system.damping(),
            self.system.stiffness(),
        );
        let mut b = 0;
        while b < self.layout.len() {
            match self.layout[b] {
                Coefficient::Mean => {
                    for i in 0..n {
                        let mut s = -self.forcing_scale * self.forcing[b * n + i];
                        for j in 0..n {
                            s += k[(i, j)] * x[b * n + j];
                        }
                        r[b * n + i] = s;
                    }
                    b += 1;
                }
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    let w = h as f64 * omega;
                    let (bc, bs) = (b * n, (b + 1) * n);
                    for i in 0..n {
                        let mut rc = -self.forcing_scale * self.forcing[bc + i];
                        let mut rs = -self.forcing_scale * self.forcing[bs + i];
                        for j in 0..n {
                            let d = k[(i, j)] - w * w * m[(i, j)];
                            let cw = w * c[(i, j)];
                            rc += d * x[bc + j] + cw * x[bs + j];
                            rs += d * x[bs + j] - cw * x[bc + j];
                        }
                        r[bc + i] = rc;
                        r[bs + i] = rs;
                    }
                    b += 2;
                }
            }
        }
    }

    /// Projects `X` on the direction of element `e` into `self.coef`.
    fn project(&mut self, e: usize, x: &[f64]) {
        let n = self.n;
        let dir = &self.elements[e].direction;
        for (a, out) in self.coef.iter_mut().enumerate() {
            *out = dir.iter().map(|&(d, w)| w * x[a * n + d]).sum();
        }
    }

    /// Force series of element `e` on the synthesized `u`, `u̇`.
    fn element_series(&mut self, e: usize, omega: f64) -> Result<()> {
        self.element_series_for(e, omega, true)
    }

    /// [`Self::element_series`]; without `sensitivities` a dynamic law
    /// skips its state sensitivities (the force series only, for a residual).
    fn element_series_for(&mut self, e: usize, omega: f64, sensitivities: bool) -> Result<()> {
        let aft = &mut self.aft;
        // λ = s N f for smooth and dynamic laws: ∂λ/∂s is λ at s = 1
        let scale = if self.load_derivative {
            1.0
        } else {
            self.load_scale
        };
        match &self.elements[e].source {
            Source::Friction {
                contact,
                normal,
                velocity,
            } => {
                let law = self.system.contact_elements()[*contact].law();
                let normal = normal * scale;
                for j in 0..aft.n_t {
                    let st = ContactState::sliding(aft.ud[j] + velocity);
                    let f = law.coefficient(&st);
                    let df = law.partials(&st).df_dv;
                    aft.f[j] = normal * f;
                    aft.a[j] = 0.0;
                    aft.b[j] = normal * df;
                    aft.g[j] = normal * df * aft.ud[j] / omega;
                }
            }
            Source::Dynamic {
                contact,
                normal,
                velocity,
            } => {
                let law = self.system.contact_elements()[*contact].law();
                aft.dynamic(law, normal * scale, *velocity, omega, sensitivities)?;
            }
            Source::Jenkins { k_t, f_s } => {
                aft.jenkins(*k_t, f_s * self.load_scale)?;
                if self.load_derivative {
                    aft.jenkins_load_sensitivity(*f_s);
                }
            }
            Source::Dlft {
                f_s,
                contact,
                normal,
                kinetic,
            } => {
                // θ = 0 of the drop homotopy of `solve`: Coulomb at the static limit
                if *kinetic && self.dlft_drop > 0.0 {
                    // stick below the static limit, slip at the kinetic force
                    let law = self.system.contact_elements()[*contact].law();
                    let normal = normal * self.load_scale;
                    let limit = f_s * self.load_scale;
                    let theta = self.dlft_drop;
                    let frozen = if self.dlft_frozen {
                        Some(&self.dlft_sets[e][..])
                    } else {
                        None
                    };
                    aft.dlft_kinetic(
                        self.dlft_penalty,
                        f_s * self.load_scale,
                        omega,
                        frozen,
                        |v, d| {
                            let (g, dg) = law.slip_coefficient(v, d);
                            if theta == 1.0 {
                                (normal * g, normal * dg)
                            } else {
                                // the drop homotopy of `solve`: a fraction θ
                                // of the drop below the static limit
                                (
                                    theta * normal * g + (1.0 - theta) * d * limit,
                                    theta * normal * dg,
                                )
                            }
                        },
                    )?;
                    if self.dlft_frozen {
                        self.dlft_violation[e] = aft.set_violation;
                        self.dlft_next[e].copy_from_slice(&aft.set_next);
                    } else {
                        self.dlft_sets[e].copy_from_slice(&aft.set);
                    }
                } else {
                    // the correction march is a Jenkins element of stiffness ε on Ũ
                    aft.jenkins(self.dlft_penalty, f_s * self.load_scale)?;
                }
            }
            Source::User(el) => {
                for j in 0..aft.n_t {
                    let (f, a, b) = el.force(aft.u[j], aft.ud[j]);
                    aft.f[j] = f;
                    aft.a[j] = a;
                    aft.b[j] = b;
                    aft.g[j] = b * aft.ud[j] / omega;
                }
            }
        }
        if let Some(v) = aft
            .f
            .iter()
            .chain(&aft.a)
            .chain(&aft.b)
            .find(|v| !v.is_finite())
        {
            return Err(Error::InvalidParameter {
                name: "nonlinear force",
                value: *v,
                reason: "a nonlinear element returned a non-finite force or derivative",
            });
        }
        Ok(())
    }

    /// Nonlinear forces (and Jacobians) of all elements added into `r`, `fx`, `fp`, `fv`.
    fn nonlinear(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jac: Option<(&mut DMatrix<f64>, &mut [f64])>,
        fv: Option<&mut DMatrix<f64>>,
    ) -> Result<()> {
        self.nonlinear_into(x, omega, r, jac, fv, None)
    }

    /// [`Self::nonlinear`]; with `reduce`, `x` and `r` are full-ring vectors
    /// but `jac` is the one-sector `∂R/∂X` (sector-0 rows, the columns
    /// contracted with `∂X_full/∂X`, as [`Self::reduce_jacobian`]), assembled
    /// directly from the element Jacobians (no DLFT element, no `fv`).
    fn nonlinear_into(
        &mut self,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        mut jac: Option<(&mut DMatrix<f64>, &mut [f64])>,
        mut fv: Option<&mut DMatrix<f64>>,
        reduce: Option<&Cyclic>,
    ) -> Result<()> {
        let n = self.n;
        let m = self.layout.len();
        // DLFT contacts last: they predict their force from the rest of the residual
        for pass in 0..2 {
            for ei in 0..self.active.len() {
                let e = self.active[ei];
                let is_dlft = matches!(self.elements[e].source, Source::Dlft { .. });
                if is_dlft != (pass == 1) {
                    continue;
                }
                if self.load_derivative
                    && matches!(
                        self.elements[e].source,
                        Source::User(_) | Source::Dlft { .. }
                    )
                {
                    // no load in a user force; a DLFT contact's load derivative
                    // comes with its Jacobian (`dlft_q`)
                    continue;
                }
                if is_dlft {
                    self.dlft_element(
                        e,
                        x,
                        omega,
                        r,
                        jac.as_mut().map(|(a, b)| (&mut **a, &mut **b)),
                        fv.is_some(),
                    )?;
                    continue;
                }
                let twin = if fv.is_none() {
                    self.twins.get(ei).copied().flatten()
                } else {
                    None
                };
                if let Some((source, j)) = twin {
                    // the source's forces rotated: no AFT
                    self.twin_forces(source, j, jac.is_some());
                } else {
                    self.project(e, x);
                    self.aft.synthesize(&self.coef, omega);
                    self.element_series_for(e, omega, jac.is_some())?;
                    let want_g = jac.is_some();
                    self.aft.project_force(
                        &mut self.local_f,
                        if want_g {
                            Some(&mut self.local_g)
                        } else {
                            None
                        },
                    );
                    let dynamic = matches!(self.elements[e].source, Source::Dynamic { .. });
                    if dynamic && fv.is_some() {
                        return Err(Error::Unsupported {
                    what: "Hill stability with a dynamic friction law",
                    reason: "the internal state adds exponents the second-order Hill problem does not hold",
                });
                    }
                    if dynamic && jac.is_some() {
                        self.aft.dynamic_jacobian(&mut self.local_j);
                    } else if jac.is_some() || fv.is_some() {
                        self.aft.jacobian(
                            omega,
                            &mut self.local_j,
                            if fv.is_some() {
                                Some(&mut self.local_jv)
                            } else {
                                None
                            },
                        );
                        if let Source::Jenkins { k_t, .. } = self.elements[e].source {
                            self.aft.jenkins_memory(k_t, &mut self.local_j);
                        }
                    }
                    if !self.twins.is_empty() {
                        // kept for the twins of this element
                        let (f, g, j) = &mut self.twin_store[ei];
                        f.copy_from_slice(&self.local_f);
                        g.copy_from_slice(&self.local_g);
                        if jac.is_some() {
                            j.copy_from(&self.local_j);
                        }
                    }
                }
                let dir = &self.elements[e].direction;
                for a in 0..m {
                    for &(d, w) in dir {
                        r[a * n + d] += w * self.local_f[a];
                    }
                }
                if let (Some((fx, fp)), Some(cy)) = (jac.as_mut(), reduce) {
                    scatter_reduced(cy, &self.layout, dir, &self.local_j, &self.local_g, fx, fp);
                } else if let Some((fx, fp)) = jac.as_mut() {
                    for a in 0..m {
                        for &(d, w) in dir {
                            fp[a * n + d] += w * self.local_g[a];
                            for b in 0..m {
                                let v = self.local_j[(a, b)];
                                for &(d2, w2) in dir {
                                    fx[(a * n + d, b * n + d2)] += w * w2 * v;
                                }
                            }
                        }
                    }
                }
                if let Some(fvm) = fv.as_mut() {
                    for a in 0..m {
                        for &(d, w) in dir {
                            for b in 0..m {
                                let v = self.local_jv[(a, b)];
                                for &(d2, w2) in dir {
                                    fvm[(a * n + d, b * n + d2)] += w * w2 * v;
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// One DLFT contact (Nacivet et al. 2003): the prediction
    /// `Λ̂ = −c wᵀR_o + ε U` from the rest of the residual `R_o` (in `r`), the
    /// stick/slip correction march on `Ũ = Λ̂/ε`, the force back into `r` and
    /// its Jacobian `(∂F/∂Ũ)(∂Ũ/∂X)` into `jac`.
    fn dlft_element(
        &mut self,
        e: usize,
        x: &[f64],
        omega: f64,
        r: &mut [f64],
        jac: Option<(&mut DMatrix<f64>, &mut [f64])>,
        hill: bool,
    ) -> Result<()> {
        if hill {
            return Err(hill::dlft_unsupported());
        }
        let n = self.n;
        let m = self.layout.len();
        let eps = self.dlft_penalty;
        let kinetic = matches!(self.elements[e].source, Source::Dlft { kinetic: true, .. })
            && self.dlft_drop > 0.0;
        if kinetic {
            // the slip velocity is that of the contact's own motion U = wᵀX
            self.project(e, x);
            self.aft.synthesize(&self.coef, omega);
            self.aft.keep_velocity();
        }
        let dir = &self.elements[e].direction;
        let ww: f64 = dir.iter().map(|(_, w)| w * w).sum();
        let c = 1.0 / (ww * eps);
        for (a, out) in self.coef.iter_mut().enumerate() {
            *out = dir
                .iter()
                .map(|&(d, w)| w * (x[a * n + d] - c * r[a * n + d]))
                .sum();
        }
        self.aft.synthesize(&self.coef, omega);
        self.element_series(e, omega)?;
        if kinetic && jac.is_some() {
            // `coef` is free after the synthesis: the Ω derivative at fixed Ũ, U
            self.aft
                .project_force(&mut self.local_f, Some(&mut self.coef));
        } else {
            self.aft.project_force(&mut self.local_f, None);
        }
        let dir = &self.elements[e].direction;
        if let Some((fx, fp)) = jac {
            self.aft.jacobian(omega, &mut self.local_j, None);
            self.aft.jenkins_memory(eps, &mut self.local_j);
            // ∂Ũ_b/∂X = Σ_d w_d (δ_{b n + d} − c ∂R_o[b n + d]/∂X), ∂Ũ_b/∂Ω likewise
            let mut gp = std::mem::take(&mut self.local_g);
            for (b, gp_b) in gp.iter_mut().enumerate().take(m) {
                let mut p = 0.0;
                for col in 0..n * m {
                    self.dlft_g[(b, col)] = 0.0;
                }
                for &(d, w) in dir {
                    let row = b * n + d;
                    for col in 0..n * m {
                        self.dlft_g[(b, col)] -= w * c * fx[(row, col)];
                    }
                    self.dlft_g[(b, row)] += w;
                    p -= w * c * fp[row];
                }
                *gp_b = p;
            }
            self.dlft_jg.gemm(1.0, &self.local_j, &self.dlft_g, 0.0);
            for a in 0..m {
                let jp: f64 = (0..m).map(|b| self.local_j[(a, b)] * gp[b]).sum();
                for &(d, w) in dir {
                    let row = a * n + d;
                    fp[row] += w * jp;
                    for col in 0..n * m {
                        fx[(row, col)] += w * self.dlft_jg[(a, col)];
                    }
                }
            }
            self.local_g = gp;
            if kinetic {
                // through the slip velocity of U = wᵀX (not of Ũ)
                self.aft.dlft_velocity_jacobian(omega, &mut self.local_jv);
                for a in 0..m {
                    for &(d, w) in dir {
                        let row = a * n + d;
                        fp[row] += w * self.coef[a];
                        for b in 0..m {
                            let v = self.local_jv[(a, b)];
                            for &(d2, w2) in dir {
                                fx[(row, b * n + d2)] += w * w2 * v;
                            }
                        }
                    }
                }
            }
            if let Some(mode) = self.dlft_q_mode {
                // a second parameter q: ∂Ũ_b/∂q = −c Σ_d w_d ∂R_o[b n + d]/∂q
                // (in `dlft_q`, this contact's rows not yet holding its own
                // force), ∂F/∂q = (∂F/∂Ũ) ∂Ũ/∂q plus, for the load factor,
                // the limit forces' own derivative at fixed Ũ
                for (b, gq) in self.coef.iter_mut().enumerate() {
                    *gq = -dir
                        .iter()
                        .map(|&(d, w)| w * c * self.dlft_q[b * n + d])
                        .sum::<f64>();
                }
                if mode == Sensitivity::Load {
                    self.aft.dlft_load_sensitivity(self.load_scale);
                    self.aft.project_force(&mut self.local_g, None);
                } else {
                    self.local_g.fill(0.0);
                }
                for a in 0..m {
                    let dq = self.local_g[a]
                        + (0..m)
                            .map(|b| self.local_j[(a, b)] * self.coef[b])
                            .sum::<f64>();
                    for &(d, w) in dir {
                        self.dlft_q[a * n + d] += w * dq;
                    }
                }
            }
        }
        for a in 0..m {
            for &(d, w) in dir {
                r[a * n + d] += w * self.local_f[a];
            }
        }
        Ok(())
    }

    /// `∂R/∂X` (into `fx`) and the derivative `∂R/∂q` in the forcing or the
    /// load factor `q` (into `fq`) with DLFT contacts, whose prediction
    /// `Λ̂ = −wᵀR_o/(wᵀw) + ε U` moves with `q` through the rest of the
    /// residual `R_o`: `∂R_o/∂q = −F_ex` (forcing) or the other contacts'
    /// load derivatives (load), and the DLFT force follows as
    /// `(∂F/∂Ũ) ∂Ũ/∂q` plus, for the load, `∂F/∂q` at fixed `Ũ` (slip forces
    /// `∝ q`, a stick sample carrying its anchor's).
    fn dlft_parameter_jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        mode: Sensitivity,
        fx: &mut DMatrix<f64>,
        fq: &mut [f64],
    ) -> Result<()> {
        self.check(x, omega, fq.len(), "parameter derivative")?;
        let mut q = std::mem::take(&mut self.dlft_q);
        match mode {
            Sensitivity::Forcing => {
                for (v, f) in q.iter_mut().zip(&self.forcing) {
                    *v = -f;
                }
            }
            Sensitivity::Load => {
                q.fill(0.0);
                let full_x = match self.cyclic.take() {
                    Some(mut cy) => {
                        self.expand(&mut cy, x);
                        let v = cy.full_x.clone();
                        self.cyclic = Some(cy);
                        v
                    }
                    None => x.to_vec(),
                };
                // the other contacts' ∂F/∂q (DLFT contacts are skipped here)
                self.load_derivative = true;
                let out = self.nonlinear(&full_x, omega, &mut q, None, None);
                self.load_derivative = false;
                if let Err(e) = out {
                    self.dlft_q = q;
                    return Err(e);
                }
            }
        }
        self.dlft_q = q;
        self.dlft_q_mode = Some(mode);
        let mut fo = vec![0.0; fq.len()];
        let out = self.jacobian(x, omega, fx, &mut fo);
        self.dlft_q_mode = None;
        out?;
        match self.cyclic.take() {
            Some(cy) => {
                self.restrict(&cy, &self.dlft_q, fq);
                self.cyclic = Some(cy);
            }
            None => fq.copy_from_slice(&self.dlft_q),
        }
        Ok(())
    }

    /// The residual `R(X, Ω)` into `r` (length [`Self::unknowns`]).
    ///
    /// Errors: wrong lengths, `Ω ≤ 0`, non-finite `X`, a non-finite force, a
    /// Jenkins element whose slider state does not repeat.
    pub fn residual(&mut self, x: &[f64], omega: f64, r: &mut [f64]) -> Result<()> {
        self.check(x, omega, r.len(), "residual")?;
        let Some(mut cy) = self.cyclic.take() else {
            self.linear_residual(x, omega, r);
            return self.nonlinear(x, omega, r, None, None);
        };
        self.expand(&mut cy, x);
        let out = if self.has_dlft() {
            // DLFT predicts from the full linear residual on its rows
            self.linear_residual(&cy.full_x, omega, &mut cy.full_r);
            let out = self.nonlinear(&cy.full_x, omega, &mut cy.full_r, None, None);
            self.restrict(&cy, &cy.full_r, r);
            out
        } else {
            // the elements on the full ring, the linear part reduced
            cy.full_r.fill(0.0);
            let out = self.nonlinear(&cy.full_x, omega, &mut cy.full_r, None, None);
            self.restrict(&cy, &cy.full_r, r);
            let (n, s) = (self.n, cy.sector);
            let scale = self.forcing_scale;
            let forcing = &self.forcing;
            cy.reduced_linear_residual(
                &self.layout,
                x,
                omega,
                |i| scale * forcing[(i / s) * n + i % s],
                r,
            );
            out
        };
        self.cyclic = Some(cy);
        out
    }

    /// The Fourier coefficients of the nonlinear forces `F_nl(X, Ω)` alone (the
    /// layout of `X`): what the AFT gives for prescribed motion.
    pub fn nonlinear_forces(&mut self, x: &[f64], omega: f64) -> Result<Vec<f64>> {
        let mut r = vec![0.0; self.unknowns()];
        self.check(x, omega, r.len(), "nonlinear forces")?;
        let Some(mut cy) = self.cyclic.take() else {
            if self.has_dlft() {
                // DLFT predicts from the linear residual: add it, then take it off
                let mut lin = vec![0.0; r.len()];
                self.linear_residual(x, omega, &mut lin);
                r.copy_from_slice(&lin);
                self.nonlinear(x, omega, &mut r, None, None)?;
                for (v, l) in r.iter_mut().zip(&lin) {
                    *v -= l;
                }
                return Ok(r);
            }
            self.nonlinear(x, omega, &mut r, None, None)?;
            return Ok(r);
        };
        self.expand(&mut cy, x);
        let dlft = self.has_dlft();
        let mut lin = Vec::new();
        if dlft {
            // DLFT predicts from the linear residual: add it, then take it off
            lin.resize(cy.full_r.len(), 0.0);
            self.linear_residual(&cy.full_x, omega, &mut lin);
            cy.full_r.copy_from_slice(&lin);
        } else {
            cy.full_r.fill(0.0);
        }
        let out = self.nonlinear(&cy.full_x, omega, &mut cy.full_r, None, None);
        if dlft {
            for (v, l) in cy.full_r.iter_mut().zip(&lin) {
                *v -= l;
            }
        }
        self.restrict(&cy, &cy.full_r, &mut r);
        self.cyclic = Some(cy);
        out.map(|()| r)
    }

    /// The one-sector reduction of a tuned cyclic structure under a running
    /// wave: `X` holds sector 0 (its first `sector_dofs` dofs) and sector `j`
    /// is its phase-shifted copy, `Q_h(j) = Q_h(0) e^{i h j Δφ}`
    /// (`Q_c' = Q_c cos θ + Q_s sin θ`, `Q_s' = Q_s cos θ − Q_c sin θ`,
    /// `θ = h j Δφ`); the residual is the balance of sector 0, with the
    /// contacts that touch it (across the cyclic boundary included). Only those
    /// elements go through the AFT and the Newton matrix is one sector's; the
    /// linear part of the residual and of the Jacobian comes from the
    /// sector-0 rotation sums of `K`, `M`, `C` (tabulated once) and the element
    /// Jacobians go straight into the sector's rows and columns, so the cost of
    /// a Newton iteration does not grow with `N` beyond the expansion of `X`.
    ///
    /// The system must be tuned and cyclic (sector `j` dofs `j s … j s + s − 1`,
    /// every sector alike); the forcing must be the running wave (checked).
    /// The reduced solution equals the full-`N` one to round-off when the AFT
    /// grid is invariant under the sector shift (`N_t k / N` an integer for
    /// `k` nodal diameters, e.g. `N_t` a multiple of `N`); otherwise they differ
    /// by the aliasing error.
    /// With a DLFT (set-valued) contact every element and the full linear
    /// residual and Jacobian are evaluated (the DLFT prediction of a contact
    /// on the cyclic boundary needs the whole residual of the neighbouring
    /// sector's rows): the Newton matrix is still one sector's, but the cost
    /// then grows with `N` like the full-`N` evaluation.
    ///
    /// Errors: `sector_dofs` not dividing the dofs, forcing that is not a
    /// running wave of `phase_step`. Hill stability is not available reduced.
    pub fn with_cyclic_symmetry(mut self, sector_dofs: usize, phase_step: f64) -> Result<Self> {
        finite("phase_step", phase_step)?;
        if sector_dofs == 0 || !self.n.is_multiple_of(sector_dofs) {
            return Err(Error::InvalidParameter {
                name: "sector_dofs",
                value: sector_dofs as f64,
                reason: "the dofs per sector must divide the system's dofs",
            });
        }
        let sectors = self.n / sector_dofs;
        let nm = self.n * self.layout.len();
        dense_check(nm, "the full Jacobian behind a cyclic reduction this large")?;
        let mut cy = Cyclic {
            sector: sector_dofs,
            sectors,
            full_x: vec![0.0; nm],
            full_r: vec![0.0; nm],
            full_fx: DMatrix::zeros(nm, nm),
            full_fp: vec![0.0; nm],
            rot: Vec::new(),
            lin: Vec::new(),
        };
        let m = self.layout.len();
        cy.rot = (0..m * sectors)
            .map(|k| match self.layout[k / sectors] {
                Coefficient::Mean => (0.0, 1.0),
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    (h as f64 * (k % sectors) as f64 * phase_step).sin_cos()
                }
            })
            .collect();
        let block = |a: &DMatrix<f64>, b: usize, pick: fn((f64, f64)) -> f64| {
            let mut out = DMatrix::zeros(sector_dofs, sector_dofs);
            for j in 0..sectors {
                let f = pick(cy.rot[b * sectors + j]);
                for l in 0..sector_dofs {
                    for l2 in 0..sector_dofs {
                        out[(l, l2)] += f * a[(l, j * sector_dofs + l2)];
                    }
                }
            }
            out
        };
        let (mm, cc, kk) = (
            self.system.mass(),
            self.system.damping(),
            self.system.stiffness(),
        );
        let cos: fn((f64, f64)) -> f64 = |r| r.1;
        let sin: fn((f64, f64)) -> f64 = |r| r.0;
        cy.lin = (0..m)
            .map(|b| match self.layout[b] {
                Coefficient::Mean => vec![block(kk, b, |_| 1.0)],
                Coefficient::Cos(_) => vec![
                    block(kk, b, cos),
                    block(kk, b, sin),
                    block(mm, b, cos),
                    block(mm, b, sin),
                    block(cc, b, cos),
                    block(cc, b, sin),
                ],
                Coefficient::Sin(_) => Vec::new(),
            })
            .collect();
        // the forcing must be the running wave of its sector-0 part
        let f0: Vec<f64> = {
            let mut r = vec![0.0; sector_dofs * self.layout.len()];
            self.restrict(&cy, &self.forcing, &mut r);
            r
        };
        self.expand(&mut cy, &f0);
        let scale = self.forcing.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if let Some((i, _)) = cy
            .full_x
            .iter()
            .zip(&self.forcing)
            .enumerate()
            .find(|(_, (a, b))| (*a - *b).abs() > 1e-12 * scale.max(f64::MIN_POSITIVE))
        {
            return Err(Error::InvalidParameter {
                name: "forcing",
                value: self.forcing[i],
                reason: "the forcing is not a running wave of the phase step over the sectors",
            });
        }
        let dlft = self.has_dlft();
        self.active = (0..self.elements.len())
            .filter(|&e| {
                dlft || self.elements[e]
                    .direction
                    .iter()
                    .any(|&(d, _)| d < sector_dofs)
            })
            .collect();
        self.local_j = DMatrix::zeros(self.layout.len(), self.layout.len());
        self.find_twins(&cy, phase_step, dlft);
        self.cyclic = Some(cy);
        self.chord_lu = None;
        Ok(self)
    }

    /// The active elements that are another active element shifted by `j`
    /// sectors (direction dofs `d + j s mod n`, the same weights and the same
    /// friction source): on the running wave their coefficients are that
    /// one's rotated by `h j Δφ`, `U' = R_j U`, and if the AFT grid is shifted
    /// onto itself (`N_t j Δφ / 2π` an integer) the discrete AFT is
    /// shift-equivariant, `F(R_j U) = R_j F(U)`: so `F' = R_j F`,
    /// `∂F'/∂Ω = R_j ∂F/∂Ω`, `∂F'/∂U' = R_j (∂F/∂U) R_jᵀ` exactly. None with
    /// DLFT contacts or user forces.
    fn find_twins(&mut self, cy: &Cyclic, phase_step: f64, dlft: bool) {
        let m = self.layout.len();
        let (n, s, sectors) = (self.n, cy.sector, cy.sectors);
        self.twins = vec![None; self.active.len()];
        self.twin_store =
            vec![(vec![0.0; m], vec![0.0; m], DMatrix::zeros(m, m)); self.active.len()];
        self.twin_rot = cy.rot.clone();
        self.twin_sectors = sectors;
        if dlft {
            return;
        }
        let same_source = |a: &Source, b: &Source| match (a, b) {
            (
                Source::Friction {
                    normal: n1,
                    velocity: v1,
                    ..
                },
                Source::Friction {
                    normal: n2,
                    velocity: v2,
                    ..
                },
            )
            | (
                Source::Dynamic {
                    normal: n1,
                    velocity: v1,
                    ..
                },
                Source::Dynamic {
                    normal: n2,
                    velocity: v2,
                    ..
                },
            ) => n1 == n2 && v1 == v2,
            (Source::Jenkins { k_t: k1, f_s: f1 }, Source::Jenkins { k_t: k2, f_s: f2 }) => {
                k1 == k2 && f1 == f2
            }
            _ => false,
        };
        let samples = self.aft.n_t as f64;
        for ib in 0..self.active.len() {
            let eb = &self.elements[self.active[ib]];
            'source: for ia in 0..ib {
                if self.twins[ia].is_some() {
                    continue;
                }
                let ea = &self.elements[self.active[ia]];
                if ea.direction.len() != eb.direction.len() || !same_source(&ea.source, &eb.source)
                {
                    continue;
                }
                for j in 1..sectors {
                    let shift = samples * j as f64 * phase_step / std::f64::consts::TAU;
                    if (shift - shift.round()).abs() > 1e-9 {
                        continue;
                    }
                    let shifted = ea
                        .direction
                        .iter()
                        .zip(&eb.direction)
                        .all(|(&(da, wa), &(db, wb))| (da + j * s) % n == db && wa == wb);
                    if shifted {
                        self.twins[ib] = Some((ia, j));
                        break 'source;
                    }
                }
            }
        }
    }

    /// The twin's `local_f`, `local_g` (and `local_j` if `jac`) from its
    /// source's stored ones rotated by the `j`-sector rotation (see
    /// [`Self::find_twins`]).
    fn twin_forces(&mut self, source: usize, j: usize, jac: bool) {
        let m = self.layout.len();
        let sectors = self.twin_sectors;
        let (f, g, ja) = &self.twin_store[source];
        let mut b = 0;
        while b < m {
            match self.layout[b] {
                Coefficient::Mean => {
                    self.local_f[b] = f[b];
                    self.local_g[b] = g[b];
                    b += 1;
                }
                Coefficient::Cos(_) | Coefficient::Sin(_) => {
                    let (sn, cs) = self.twin_rot[b * sectors + j];
                    self.local_f[b] = f[b] * cs + f[b + 1] * sn;
                    self.local_f[b + 1] = f[b + 1] * cs - f[b] * sn;
                    self.local_g[b] = g[b] * cs + g[b + 1] * sn;
                    self.local_g[b + 1] = g[b + 1] * cs - g[b] * sn;
                    b += 2;
                }
            }
        }
        if !jac {
            return;
        }
        // R J Rᵀ: rows rotated into local_j, then its columns in place
        let mut b = 0;
        while b < m {
            match self.layout[b] {
                Coefficient::Mean => {
                    for k in 0..m {
                        self.local_j[(b, k)] = ja[(b, k)];
                    }
                    b += 1;
                }
                Coefficient::Cos(_) | Coefficient::Sin(_) => {
                    let (sn, cs) = self.twin_rot[b * sectors + j];
                    for k in 0..m {
                        let (jc, js) = (ja[(b, k)], ja[(b + 1, k)]);
                        self.local_j[(b, k)] = jc * cs + js * sn;
                        self.local_j[(b + 1, k)] = js * cs - jc * sn;
                    }
                    b += 2;
                }
            }
        }
        let mut k = 0;
        while k < m {
            match self.layout[k] {
                Coefficient::Mean => k += 1,
                Coefficient::Cos(_) | Coefficient::Sin(_) => {
                    let (sn, cs) = self.twin_rot[k * sectors + j];
                    for i in 0..m {
                        let (tc, ts) = (self.local_j[(i, k)], self.local_j[(i, k + 1)]);
                        self.local_j[(i, k)] = tc * cs + ts * sn;
                        self.local_j[(i, k + 1)] = ts * cs - tc * sn;
                    }
                    k += 2;
                }
            }
        }
    }

    /// Sector-0 coefficients `x` to all sectors in `cy.full_x`.
    fn expand(&self, cy: &mut Cyclic, x: &[f64]) {
        let (s, n) = (cy.sector, self.n);
        let mut b = 0;
        while b < self.layout.len() {
            match self.layout[b] {
                Coefficient::Mean => {
                    for j in 0..cy.sectors {
                        for l in 0..s {
                            cy.full_x[b * n + j * s + l] = x[b * s + l];
                        }
                    }
                    b += 1;
                }
                Coefficient::Cos(_) | Coefficient::Sin(_) => {
                    for j in 0..cy.sectors {
                        let (sn, cs) = cy.rot[b * cy.sectors + j];
                        for l in 0..s {
                            let (qc, qs) = (x[b * s + l], x[(b + 1) * s + l]);
                            cy.full_x[b * n + j * s + l] = qc * cs + qs * sn;
                            cy.full_x[(b + 1) * n + j * s + l] = qs * cs - qc * sn;
                        }
                    }
                    b += 2;
                }
            }
        }
    }

    /// Rows of sector 0 of a full-layout vector.
    fn restrict(&self, cy: &Cyclic, full: &[f64], out: &mut [f64]) {
        let (s, n) = (cy.sector, self.n);
        for b in 0..self.layout.len() {
            out[b * s..(b + 1) * s].copy_from_slice(&full[b * n..b * n + s]);
        }
    }

    /// Sector-0 rows of the full Jacobian contracted with `∂X_full/∂X`.
    fn reduce_jacobian(&self, cy: &Cyclic, fx: &mut DMatrix<f64>, fp: &mut [f64]) {
        let (s, n) = (cy.sector, self.n);
        self.restrict(cy, &cy.full_fp, fp);
        fx.fill(0.0);
        let m = self.layout.len();
        for a in 0..m {
            for l in 0..s {
                let row_full = a * n + l;
                let row = a * s + l;
                let mut b = 0;
                while b < m {
                    match self.layout[b] {
                        Coefficient::Mean => {
                            for j in 0..cy.sectors {
                                for l2 in 0..s {
                                    fx[(row, b * s + l2)] +=
                                        cy.full_fx[(row_full, b * n + j * s + l2)];
                                }
                            }
                            b += 1;
                        }
                        Coefficient::Cos(_) | Coefficient::Sin(_) => {
                            for j in 0..cy.sectors {
                                let (sn, cs) = cy.rot[b * cy.sectors + j];
                                for l2 in 0..s {
                                    let jc = cy.full_fx[(row_full, b * n + j * s + l2)];
                                    let js = cy.full_fx[(row_full, (b + 1) * n + j * s + l2)];
                                    // X_c' = c cos + s sin, X_s' = s cos − c sin
                                    fx[(row, b * s + l2)] += jc * cs - js * sn;
                                    fx[(row, (b + 1) * s + l2)] += jc * sn + js * cs;
                                }
                            }
                            b += 2;
                        }
                    }
                }
            }
        }
    }

    /// Linear part of `∂R/∂X` into `fx`, of `∂R/∂Ω` into `fp`.
    fn linear_jacobian(&self, x: &[f64], omega: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) {
        let n = self.n;
        let (m, c, k) = (
            self.system.mass(),
            self.system.damping(),
            self.system.stiffness(),
        );
        fx.fill(0.0);
        let mut b = 0;
        while b < self.layout.len() {
            match self.layout[b] {
                Coefficient::Mean => {
                    for i in 0..n {
                        fp[b * n + i] = 0.0;
                        for j in 0..n {
                            fx[(b * n + i, b * n + j)] = k[(i, j)];
                        }
                    }
                    b += 1;
                }
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    let hf = h as f64;
                    let w = hf * omega;
                    let (bc, bs) = (b * n, (b + 1) * n);
                    for i in 0..n {
                        let (mut pc, mut ps) = (0.0, 0.0);
                        for j in 0..n {
                            let d = k[(i, j)] - w * w * m[(i, j)];
                            let cw = w * c[(i, j)];
                            fx[(bc + i, bc + j)] = d;
                            fx[(bs + i, bs + j)] = d;
                            fx[(bc + i, bs + j)] = cw;
                            fx[(bs + i, bc + j)] = -cw;
                            let dm = -2.0 * hf * hf * omega * m[(i, j)];
                            let dc = hf * c[(i, j)];
                            pc += dm * x[bc + j] + dc * x[bs + j];
                            ps += dm * x[bs + j] - dc * x[bc + j];
                        }
                        fp[bc + i] = pc;
                        fp[bs + i] = ps;
                    }
                    b += 2;
                }
            }
        }
    }

    /// The Jacobian `∂R/∂X` into `fx` (`n·m × n·m`, every entry) and `∂R/∂Ω`
    /// into `fp`, analytic (exact for the discrete AFT).
    pub fn jacobian(
        &mut self,
        x: &[f64],
        omega: f64,
        fx: &mut DMatrix<f64>,
        fp: &mut [f64],
    ) -> Result<()> {
        self.check(x, omega, fp.len(), "dR/dOmega")?;
        let nu = self.unknowns();
        if fx.nrows() != nu || fx.ncols() != nu {
            return Err(Error::DimensionMismatch {
                what: "Jacobian rows and columns",
                expected: nu,
                found: fx.nrows().min(fx.ncols()),
            });
        }
        // the force coefficients are not needed here: a work buffer takes them
        let mut r = std::mem::take(&mut self.scratch_r);
        r.resize(self.n * self.layout.len(), 0.0);
        let dlft = self.has_dlft();
        let dlft_cyclic = if dlft { self.cyclic.take() } else { None };
        let out = if let Some(mut cy) = dlft_cyclic {
            // DLFT: the full linear residual and Jacobian (the prediction needs
            // them on every contact row), all elements, then the reduction
            self.expand(&mut cy, x);
            self.linear_jacobian(&cy.full_x, omega, &mut cy.full_fx, &mut cy.full_fp);
            self.linear_residual(&cy.full_x, omega, &mut r);
            let out = self.nonlinear(
                &cy.full_x,
                omega,
                &mut r,
                Some((&mut cy.full_fx, &mut cy.full_fp)),
                None,
            );
            self.reduce_jacobian(&cy, fx, fp);
            self.cyclic = Some(cy);
            out
        } else if let Some(mut cy) = self.cyclic.take() {
            self.expand(&mut cy, x);
            // the element Jacobians go straight into the sector's rows and
            // columns (no full-ring matrix); the linear part is added reduced
            fx.fill(0.0);
            fp.fill(0.0);
            let out =
                self.nonlinear_into(&cy.full_x, omega, &mut r, Some((fx, fp)), None, Some(&cy));
            cy.reduced_linear(&self.layout, x, omega, fx, fp);
            self.cyclic = Some(cy);
            out
        } else {
            self.linear_jacobian(x, omega, fx, fp);
            // DLFT contacts predict their force from the residual of the rest
            self.linear_residual(x, omega, &mut r);
            self.nonlinear(x, omega, &mut r, Some((fx, fp)), None)
        };
        self.scratch_r = r;
        out
    }

    /// Initial guess from the underlying linear system (nonlinear forces
    /// left out): `(−(hΩ)² M + i hΩ C + K) Q_h = F_ex,h`.
    pub fn linear_guess(&mut self, omega: f64) -> Result<Vec<f64>> {
        positive("omega", omega)?;
        let nu = self.unknowns();
        let x = vec![0.0; nu];
        let mut fx = DMatrix::zeros(nu, nu);
        let mut fp = vec![0.0; nu];
        let mut r = vec![0.0; nu];
        if let Some(mut cy) = self.cyclic.take() {
            self.expand(&mut cy, &x);
            self.linear_jacobian(&cy.full_x, omega, &mut cy.full_fx, &mut cy.full_fp);
            self.linear_residual(&cy.full_x, omega, &mut cy.full_r);
            self.reduce_jacobian(&cy, &mut fx, &mut fp);
            self.restrict(&cy, &cy.full_r, &mut r);
            self.cyclic = Some(cy);
        } else {
            self.linear_jacobian(&x, omega, &mut fx, &mut fp);
            self.linear_residual(&x, omega, &mut r);
        }
        let rhs = nalgebra::DVector::from_iterator(nu, r.iter().map(|v| -v));
        let sol = fx.lu().solve(&rhs).ok_or(Error::SingularJacobian {
            what: "linear harmonic-balance matrix (undamped resonance?)",
            parameter: omega,
        })?;
        Ok(sol.iter().copied().collect())
    }

    /// Solves `R(X, Ω) = 0` at fixed `Ω` from `x0` by Newton's method with a
    /// backtracking line search on `‖R‖₂` (steps halved up to 20 times until
    /// the residual decreases), or by modified (chord) Newton if
    /// [`NewtonSettings::chord`] is set.
    ///
    /// With a DLFT contact with a Stribeck drop the residual jumps where a
    /// time sample switches from stick to a new slip (the force drops from
    /// the static limit `N f_s` to the kinetic `N g(u̇_j)`, and `u̇_j ≠ 0` at
    /// finite `H`): the discrete problem need not have a root (measured: the
    /// root with a sample stuck has it above `N f_s`, the root with it
    /// slipping has it below). So the active set (stick, or the slip
    /// direction, per sample and contact) is frozen as soon as it repeats
    /// between two iterates or a step finds no decrease, and Newton goes on on
    /// the smooth fixed-set residual. At its convergence the set is checked
    /// against the free march's tests (`Aft::dlft_kinetic`) with one
    /// hysteresis: a slip that starts at a sample may hold there down to the
    /// kinetic force, `σ λ_pre,j ≥ min(N g(u̇_j), N f_s)` (the free march needs
    /// `N f_s` to start it), which is the test a slip going on meets anyway.
    /// The solution is reported if the free residual is within the tolerance
    /// or no sample breaks those tests by more than the tolerance (force
    /// units); its [`HbSolution::residual`] is that of the frozen set, and
    /// [`Self::residual`] at `X` (the free march) then differs by the force
    /// jump at the samples held in slip. Otherwise the broken decisions are
    /// changed to the free march's and that set is frozen in turn (at most
    /// 64 sets). A next set met before (two sets trading samples) is replaced
    /// by the breakaway resolution: the samples on which the two differ slip
    /// at the static limit `±N f_s` (the end value of the convexified force
    /// jump at breakaway, tested by `σ λ_pre,j ≥ N f_s`); a set met again
    /// after that ends the solve with [`Error::NoConvergence`]. If Newton finds
    /// no decrease on a frozen set, the set the free march takes at the
    /// iterate is frozen instead when it is new (`docs/frequency-domain.md`).
    ///
    /// If that Newton iteration ends in [`Error::NoConvergence`], a **drop
    /// homotopy** follows: the kinetic force is replaced by
    /// `θ σ N g(u̇) + (1 − θ) σ N f_s`, solved at `θ = 0` (Coulomb at the
    /// static limit, whose DLFT residual has no jump; from `x0`, else from
    /// the failed attempt's last iterate), then with `θ` raised by steps
    /// (1/4 first, halved on a failed stage down to 1/64, at most 32
    /// stages) to `θ = 1`, each stage from the last one's solution with the
    /// budget of `settings`. Only the `θ = 1` solution is returned, a root
    /// of the law's own residual with the set checks above; its
    /// [`HbSolution::iterations`] count both attempts, its
    /// [`HbSolution::jacobians`] those of the homotopy. If the homotopy
    /// fails too, the direct attempt's failure is returned.
    ///
    /// Errors ([`HbFailure`], with the last iterate `X`, its residual norm, the
    /// iterations and the residual history; `?` turns it into its
    /// [`HbFailure::error`]): [`Error::NoConvergence`] when the budget is used
    /// up or no step decreases the residual; [`Error::SingularJacobian`]; the
    /// residual's own errors (bad lengths, `Ω ≤ 0`, a non-finite force).
    // the failure carries the last iterate by design (issue 11, item 4); it is
    // built once per failed solve, never in a loop
    #[allow(clippy::result_large_err)]
    pub fn solve(
        &mut self,
        x0: &[f64],
        omega: f64,
        settings: &NewtonSettings,
    ) -> std::result::Result<HbSolution, HbFailure> {
        let out = self.solve_newton(x0, omega, settings);
        self.dlft_frozen = false;
        let kinetic = self.dlft_sets.iter().any(|s| !s.is_empty());
        match out {
            Err(failure) if kinetic && matches!(failure.error, Error::NoConvergence { .. }) => {
                let out = self.solve_drop_homotopy(x0, &failure.x, omega, settings);
                self.dlft_drop = 1.0;
                self.dlft_frozen = false;
                // the direct attempt's failure if the homotopy fails too; the
                // iterations of both counted
                match out {
                    Some(mut sol) => {
                        sol.iterations += failure.iterations;
                        Ok(sol)
                    }
                    None => Err(failure),
                }
            }
            out => out,
        }
    }

    /// The drop homotopy of [`Self::solve`] for DLFT contacts with a
    /// Stribeck drop: the kinetic force is `λ_θ = θ σ N g(u̇) + (1 − θ) σ N
    /// f_s`, solved first at `θ = 0` (a Coulomb contact at the static limit:
    /// no force jump at breakaway) from `x0` or, if that fails, from `last`
    /// (the direct attempt's last iterate), then at `θ` raised by steps
    /// `Δθ` (first 1/4, halved on a failed stage down to 1/64, doubled after
    /// two stages that converged, at most [`MAX_DROP_STAGES`] stages), each
    /// from the previous stage's solution, to `θ = 1`, the law. Each stage
    /// has the iteration budget of `settings`; the solution's iterations and
    /// Jacobians are the sums over the stages. `None` if a stage fails at the
    /// smallest step or the stages are used up.
    fn solve_drop_homotopy(
        &mut self,
        x0: &[f64],
        last: &[f64],
        omega: f64,
        settings: &NewtonSettings,
    ) -> Option<HbSolution> {
        let (mut theta, mut step, mut good) = (0.0_f64, 0.25_f64, 0);
        let mut restarted = false;
        let (mut iterations, mut jacobians) = (0, 0);
        let mut x = x0.to_vec();
        let mut first = true;
        for _ in 0..MAX_DROP_STAGES {
            let target = if first { 0.0 } else { (theta + step).min(1.0) };
            self.dlft_drop = target;
            let out = self.solve_newton(&x, omega, settings);
            self.dlft_frozen = false;
            match out {
                Ok(sol) => {
                    iterations += sol.iterations;
                    jacobians += sol.jacobians;
                    if target == 1.0 {
                        return Some(HbSolution {
                            iterations,
                            jacobians,
                            ..sol
                        });
                    }
                    x = sol.x;
                    theta = target;
                    first = false;
                    good += 1;
                    if good >= 2 {
                        step = (2.0 * step).min(0.5);
                        good = 0;
                    }
                }
                Err(f) => {
                    iterations += f.iterations;
                    if first && !restarted {
                        // the Coulomb stage again, from the direct attempt's last iterate
                        restarted = true;
                        x = last.to_vec();
                        continue;
                    }
                    if first || step <= 1.0 / 64.0 {
                        return None;
                    }
                    step *= 0.5;
                    good = 0;
                }
            }
        }
        None
    }

    /// The Newton iteration of [`Self::solve`], with the active-set freeze
    /// of DLFT contacts with a Stribeck drop (see there).
    #[allow(clippy::result_large_err)]
    fn solve_newton(
        &mut self,
        x0: &[f64],
        omega: f64,
        settings: &NewtonSettings,
    ) -> std::result::Result<HbSolution, HbFailure> {
        let nu = self.unknowns();
        // DLFT with a Stribeck drop: the active set of the last iterate, the
        // frozen one and those already tried (none at θ = 0 of the drop
        // homotopy: a Coulomb contact)
        let kinetic = self.dlft_sets.iter().any(|s| !s.is_empty()) && self.dlft_drop > 0.0;
        let mut previous: Vec<Vec<i8>> = Vec::new();
        let mut tried: Vec<Vec<Vec<i8>>> = Vec::new();
        self.dlft_frozen = false;
        let mut x = x0.to_vec();
        let mut r = vec![0.0; nu];
        let mut trial = vec![0.0; nu];
        let mut r_trial = vec![0.0; nu];
        let mut fx = DMatrix::zeros(nu, nu);
        let mut fp = vec![0.0; nu];
        let mut history = Vec::new();
        let fail = |error: Error, x: Vec<f64>, iterations: usize, history: Vec<f64>| {
            let residual = history.last().copied().unwrap_or(f64::INFINITY);
            HbFailure {
                error,
                x,
                omega,
                iterations,
                residual,
                history,
            }
        };
        // chord Newton starts from the factors of the previous chord solve
        let mut lu = match settings.chord {
            Some(_) => self.chord_lu.take().filter(|f| f.l().nrows() == nu),
            None => None,
        };
        let mut jacobians = 0;
        if let Err(e) = self.residual(&x, omega, &mut r) {
            return Err(fail(e, x, 0, history));
        }
        let norm2 = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let norm_inf = |v: &[f64]| v.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        if kinetic {
            previous.clone_from(&self.dlft_sets);
        }
        for it in 0..=settings.max_iterations {
            let mut res = norm_inf(&r);
            history.push(res);
            if res <= settings.tolerance && self.dlft_frozen {
                // converged on a frozen active set: consistent if the free
                // march takes it, or if it passes the free march's tests with
                // the slip hysteresis (`Aft::dlft_kinetic`); otherwise the
                // next set is frozen
                let check =
                    self.dlft_check_set(&x, omega, settings.tolerance, &mut tried, &mut r_trial);
                match check {
                    Err(e) => return Err(fail(e, x, it, history)),
                    Ok(SetCheck::Consistent { free }) => {
                        if free <= settings.tolerance {
                            // report the free residual
                            if let Err(e) = self.residual_free(&x, omega, &mut r) {
                                return Err(fail(e, x, it, history));
                            }
                            res = free;
                            if let Some(last) = history.last_mut() {
                                *last = res;
                            }
                        }
                    }
                    Ok(SetCheck::Cycle { free }) => {
                        let e = Error::NoConvergence {
                            what: "harmonic-balance Newton (the stick/slip set of a DLFT contact \
                                   with a Stribeck drop does not settle)",
                            iterations: it,
                            residual: free,
                        };
                        if let Some(last) = history.last_mut() {
                            *last = free;
                        }
                        return Err(fail(e, x, it, history));
                    }
                    Ok(SetCheck::Next) => {
                        if let Err(e) = self.residual(&x, omega, &mut r) {
                            return Err(fail(e, x, it, history));
                        }
                        res = norm_inf(&r);
                        if let Some(last) = history.last_mut() {
                            *last = res;
                        }
                    }
                }
            }
            if res <= settings.tolerance {
                if settings.chord.is_some() {
                    self.chord_lu = lu;
                }
                return Ok(HbSolution {
                    x,
                    omega,
                    iterations: it,
                    jacobians,
                    residual: res,
                });
            }
            if it == settings.max_iterations {
                break;
            }
            let rhs = nalgebra::DVector::from_iterator(nu, r.iter().map(|v| -v));
            let r0 = norm2(&r);
            // a chord step with the factors of an earlier iterate, kept if the
            // residual decreases
            if let (Some(rate), Some(f)) = (settings.chord, lu.as_ref()) {
                let mut kept = false;
                if let Some(dx) = f.solve(&rhs) {
                    for ((t, xi), d) in trial.iter_mut().zip(&x).zip(dx.iter()) {
                        *t = xi + d;
                    }
                    if self.residual(&trial, omega, &mut r_trial).is_ok() {
                        let r1 = norm2(&r_trial);
                        if r1 < (1.0 - 1e-4) * r0 {
                            kept = true;
                            if r1 > rate * r0 {
                                // slow contraction: a new Jacobian at the next iterate
                                lu = None;
                            }
                        }
                    }
                }
                if kept {
                    std::mem::swap(&mut x, &mut trial);
                    std::mem::swap(&mut r, &mut r_trial);
                    continue;
                }
                lu = None;
            }
            if lu.is_none() {
                if let Err(e) = self.jacobian(&x, omega, &mut fx, &mut fp) {
                    return Err(fail(e, x, it, history));
                }
                jacobians += 1;
                lu = Some(fx.clone().lu());
            }
            let Some(dx) = lu.as_ref().and_then(|f| f.solve(&rhs)) else {
                let e = Error::SingularJacobian {
                    what: "harmonic-balance Jacobian",
                    parameter: omega,
                };
                return Err(fail(e, x, it, history));
            };
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..20 {
                for ((t, xi), d) in trial.iter_mut().zip(&x).zip(dx.iter()) {
                    *t = xi + alpha * d;
                }
                if self.residual(&trial, omega, &mut r_trial).is_ok()
                    && norm2(&r_trial) < (1.0 - 1e-4 * alpha) * r0
                {
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            if !accepted {
                if kinetic && !self.dlft_frozen {
                    // a stick/slip switch blocks the step: freeze the set of
                    // X (the last free residual was at a trial point)
                    if let Err(e) = self.residual(&x, omega, &mut r) {
                        return Err(fail(e, x, it + 1, history));
                    }
                    self.dlft_frozen = true;
                    lu = None;
                    continue;
                }
                if kinetic && self.dlft_frozen && tried.len() < MAX_SET_FREEZES {
                    // no descent on the frozen set from X: freeze the set the
                    // free march takes at X instead, if it is a new one
                    let current = self.dlft_sets.clone();
                    self.dlft_frozen = false;
                    if let Err(e) = self.residual(&x, omega, &mut r) {
                        return Err(fail(e, x, it + 1, history));
                    }
                    if self.dlft_sets != current && !tried.contains(&self.dlft_sets) {
                        tried.push(current);
                        self.dlft_frozen = true;
                        if let Err(e) = self.residual(&x, omega, &mut r) {
                            return Err(fail(e, x, it + 1, history));
                        }
                        lu = None;
                        continue;
                    }
                }
                let e = Error::NoConvergence {
                    what: "harmonic-balance Newton (line search found no decrease)",
                    iterations: it + 1,
                    residual: res,
                };
                return Err(fail(e, x, it + 1, history));
            }
            std::mem::swap(&mut x, &mut trial);
            std::mem::swap(&mut r, &mut r_trial);
            if kinetic && !self.dlft_frozen {
                // the active set repeats between iterates: freeze it, Newton
                // then solves the smooth fixed-set residual
                if self.dlft_sets == previous {
                    self.dlft_frozen = true;
                } else {
                    previous.clone_from(&self.dlft_sets);
                }
            }
            // full Newton refreshes at every iterate; chord keeps the factors
            if settings.chord.is_none() {
                lu = None;
            }
        }
        let e = Error::NoConvergence {
            what: "harmonic-balance Newton",
            iterations: settings.max_iterations,
            residual: norm_inf(&r),
        };
        Err(fail(e, x, settings.max_iterations, history))
    }

    /// The free residual (the march takes its own decisions) at `x`, with the
    /// frozen state of the DLFT sets restored afterwards.
    fn residual_free(&mut self, x: &[f64], omega: f64, r: &mut [f64]) -> Result<()> {
        let frozen = self.dlft_frozen;
        let sets = frozen.then(|| self.dlft_sets.clone());
        self.dlft_frozen = false;
        let out = self.residual(x, omega, r);
        if let Some(sets) = sets {
            self.dlft_sets = sets;
        }
        self.dlft_frozen = frozen;
        out
    }

    /// At a root `x` of the frozen DLFT active sets: whether they are
    /// consistent with the free march (its tests with the slip hysteresis
    /// within `tol`, force units, or the free residual within `tol`); if not,
    /// freezes the next set: the broken decisions changed to the free
    /// march's (`Aft::dlft_kinetic`), or, when that set was tried before (two
    /// sets trading samples), the breakaway resolution ([`breakaway_set`]:
    /// the disputed samples slip at the static limit). `tried` collects the
    /// frozen sets; `work` is scratch of the residual's length.
    fn dlft_check_set(
        &mut self,
        x: &[f64],
        omega: f64,
        tol: f64,
        tried: &mut Vec<Vec<Vec<i8>>>,
        work: &mut [f64],
    ) -> Result<SetCheck> {
        let norm_inf = |v: &[f64]| v.iter().fold(0.0_f64, |m, a| m.max(a.abs()));
        // the frozen march at x: its violation and next set
        self.dlft_frozen = true;
        self.residual(x, omega, work)?;
        let violation = self
            .dlft_violation
            .iter()
            .fold(f64::NEG_INFINITY, |m, v| m.max(*v));
        self.residual_free(x, omega, work)?;
        let free = norm_inf(work);
        if free <= tol || violation <= tol {
            return Ok(SetCheck::Consistent { free });
        }
        let current = self.dlft_sets.clone();
        let mut next = self.dlft_next.clone();
        if tried.contains(&next) {
            next = breakaway_set(&current, &next);
        }
        tried.push(current);
        if tried.contains(&next) || tried.len() > MAX_SET_FREEZES {
            return Ok(SetCheck::Cycle { free });
        }
        self.dlft_sets = next;
        self.dlft_frozen = true;
        Ok(SetCheck::Next)
    }

    /// [`ContinuationProblem::freeze_piece`] for both problem views: with a
    /// DLFT contact with a Stribeck drop, freezes the active set the free
    /// march takes at `(x, Ω)`.
    fn dlft_freeze_piece(&mut self, x: &[f64], omega: f64) -> Result<()> {
        self.dlft_tried.clear();
        if !self.dlft_sets.iter().any(|s| !s.is_empty()) {
            return Ok(());
        }
        let mut r = vec![0.0; self.unknowns()];
        self.dlft_frozen = false;
        self.residual(x, omega, &mut r)?;
        self.dlft_frozen = true;
        Ok(())
    }

    /// [`ContinuationProblem::check_piece`] for both problem views
    /// ([`Self::dlft_check_set`] at the corrector's root).
    fn dlft_check_piece(&mut self, x: &[f64], omega: f64, tol: f64) -> Result<PieceCheck> {
        if !self.dlft_frozen {
            return Ok(PieceCheck::Consistent);
        }
        let mut tried = std::mem::take(&mut self.dlft_tried);
        let mut work = vec![0.0; self.unknowns()];
        let out = self.dlft_check_set(x, omega, tol, &mut tried, &mut work);
        self.dlft_tried = tried;
        Ok(match out? {
            SetCheck::Consistent { .. } => PieceCheck::Consistent,
            SetCheck::Next => PieceCheck::Changed,
            SetCheck::Cycle { .. } => PieceCheck::Failed,
        })
    }

    /// Traces the frequency response from `x0` at `omega0` with
    /// [`continue_branch`] (parameter `p = Ω`; `settings.p_range()` the
    /// frequency range). Stability and the peak are reported if enabled.
    pub fn frequency_response(
        &mut self,
        x0: &[f64],
        omega0: f64,
        settings: &ContinuationSettings,
    ) -> Result<Branch> {
        let (lo, _) = settings.p_range();
        if lo <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "omega range",
                value: lo,
                reason: "the excitation frequency must stay positive",
            });
        }
        continue_branch(self, x0, omega0, settings)
    }
}

/// The continuation parameter of [`HarmonicBalance::continue_in`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parameter {
    /// `p = Ω`, the excitation frequency (as [`HarmonicBalance::frequency_response`]).
    Frequency,
    /// `p = s`: the forcing `s F_ex` at the fixed frequency `omega`
    /// (`∂R/∂s = −F_ex`): amplitude–response curves.
    ForcingScale {
        /// The fixed excitation frequency.
        omega: f64,
    },
    /// `p = s`: every contact's normal load `s N_j` at the fixed frequency
    /// `omega` (friction forces `∝ s`, Jenkins limit forces `s N f_s`): the
    /// damper-design curve of amplitude against normal load.
    NormalLoadScale {
        /// The fixed excitation frequency.
        omega: f64,
    },
}

/// A [`HarmonicBalance`] seen as a [`ContinuationProblem`] in a chosen
/// [`Parameter`] (built by [`HarmonicBalance::continue_in`]).
#[derive(Debug)]
pub struct ParameterProblem<'a, L, E> {
    hb: &'a mut HarmonicBalance<L, E>,
    parameter: Parameter,
    fp_omega: Vec<f64>,
}

impl<L: FrictionLaw, E: Excitation> ParameterProblem<'_, L, E> {
    /// Sets the parameter `p` and returns the frequency to evaluate at.
    fn set(&mut self, p: f64) -> Result<f64> {
        match self.parameter {
            Parameter::Frequency => Ok(p),
            Parameter::ForcingScale { omega } => {
                finite("forcing scale", p)?;
                self.hb.forcing_scale = p;
                Ok(omega)
            }
            Parameter::NormalLoadScale { omega } => {
                positive("normal load scale", p)?;
                self.hb.load_scale = p;
                Ok(omega)
            }
        }
    }
}

impl<L: FrictionLaw, E: Excitation> ContinuationProblem for ParameterProblem<'_, L, E> {
    fn dim(&self) -> usize {
        self.hb.unknowns()
    }
    fn residual(&mut self, x: &[f64], p: f64, r: &mut [f64]) -> Result<()> {
        let omega = self.set(p)?;
        self.hb.residual(x, omega, r)
    }
    fn jacobian(&mut self, x: &[f64], p: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) -> Result<()> {
        let omega = self.set(p)?;
        match self.parameter {
            Parameter::Frequency => self.hb.jacobian(x, omega, fx, fp),
            Parameter::ForcingScale { .. } if self.hb.has_dlft() => self
                .hb
                .dlft_parameter_jacobian(x, omega, Sensitivity::Forcing, fx, fp),
            Parameter::NormalLoadScale { .. } if self.hb.has_dlft() => self
                .hb
                .dlft_parameter_jacobian(x, omega, Sensitivity::Load, fx, fp),
            Parameter::ForcingScale { .. } => {
                let mut fo = std::mem::take(&mut self.fp_omega);
                fo.resize(fp.len(), 0.0);
                let out = self.hb.jacobian(x, omega, fx, &mut fo);
                self.fp_omega = fo;
                out?;
                // ∂R/∂s = −F_ex (sector 0 under the cyclic reduction)
                let nx = self.hb.x_dofs();
                let n = self.hb.n;
                for (b, chunk) in fp.chunks_mut(nx).enumerate() {
                    for (i, v) in chunk.iter_mut().enumerate() {
                        *v = -self.hb.forcing[b * n + i];
                    }
                }
                Ok(())
            }
            Parameter::NormalLoadScale { .. } => {
                let mut fo = std::mem::take(&mut self.fp_omega);
                fo.resize(fp.len(), 0.0);
                let out = self.hb.jacobian(x, omega, fx, &mut fo);
                self.fp_omega = fo;
                out?;
                self.hb.load_derivative = true;
                let d = self.hb.nonlinear_forces(x, omega);
                self.hb.load_derivative = false;
                fp.copy_from_slice(&d?);
                Ok(())
            }
        }
    }
    fn test_function_count(&self) -> usize {
        self.hb.test_function_count()
    }
    fn test_functions(
        &mut self,
        x: &[f64],
        p: f64,
        tangent: (&[f64], f64),
        out: &mut [f64],
    ) -> Result<()> {
        let omega = self.set(p)?;
        ContinuationProblem::test_functions(self.hb, x, omega, tangent, out)
    }
    fn stable(&mut self, x: &[f64], p: f64) -> Result<Option<bool>> {
        let omega = self.set(p)?;
        ContinuationProblem::stable(self.hb, x, omega)
    }
    fn freeze_piece(&mut self, x: &[f64], p: f64) -> Result<()> {
        let omega = self.set(p)?;
        self.hb.dlft_freeze_piece(x, omega)
    }
    fn check_piece(&mut self, x: &[f64], p: f64, tol: f64) -> Result<PieceCheck> {
        let omega = self.set(p)?;
        self.hb.dlft_check_piece(x, omega, tol)
    }
    fn release_piece(&mut self) {
        self.hb.dlft_frozen = false;
    }
}

impl<L: FrictionLaw, E: Excitation> HarmonicBalance<L, E> {
    /// This problem as a [`ContinuationProblem`] in `parameter` (for
    /// [`continue_branch`] with custom handling; the factors it sets stay set
    /// until [`Self::continue_in`] or another parameter problem resets them).
    pub fn in_parameter(&mut self, parameter: Parameter) -> ParameterProblem<'_, L, E> {
        ParameterProblem {
            hb: self,
            parameter,
            fp_omega: Vec::new(),
        }
    }

    /// Traces a branch in `parameter` from `x0` at `p0` with
    /// [`continue_branch`] (`settings.p_range()` is the parameter's range).
    /// The forcing and load factors are reset to 1 afterwards.
    ///
    /// Errors: those of [`continue_branch`]; a non-positive frequency or load
    /// range.
    pub fn continue_in(
        &mut self,
        parameter: Parameter,
        x0: &[f64],
        p0: f64,
        settings: &ContinuationSettings,
    ) -> Result<Branch> {
        let (lo, _) = settings.p_range();
        match parameter {
            Parameter::Frequency | Parameter::NormalLoadScale { .. } if lo <= 0.0 => {
                return Err(Error::InvalidParameter {
                    name: "parameter range",
                    value: lo,
                    reason: "the frequency and the normal-load factor must stay positive",
                });
            }
            Parameter::ForcingScale { omega } | Parameter::NormalLoadScale { omega } => {
                positive("omega", omega)?;
            }
            Parameter::Frequency => {}
        }
        let mut problem = self.in_parameter(parameter);
        let out = continue_branch(&mut problem, x0, p0, settings);
        self.forcing_scale = 1.0;
        self.load_scale = 1.0;
        out
    }
}

impl<L: FrictionLaw, E: Excitation> ContinuationProblem for HarmonicBalance<L, E> {
    fn dim(&self) -> usize {
        self.unknowns()
    }
    fn residual(&mut self, x: &[f64], p: f64, r: &mut [f64]) -> Result<()> {
        HarmonicBalance::residual(self, x, p, r)
    }
    fn jacobian(&mut self, x: &[f64], p: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) -> Result<()> {
        HarmonicBalance::jacobian(self, x, p, fx, fp)
    }
    fn test_function_count(&self) -> usize {
        usize::from(self.peak.is_some()) + self.bifurcation_test_count()
    }
    fn test_functions(
        &mut self,
        x: &[f64],
        p: f64,
        tangent: (&[f64], f64),
        out: &mut [f64],
    ) -> Result<()> {
        if let (Some((dof, h)), Some(o)) = (self.peak, out.first_mut()) {
            let ic = self.index(dof, Coefficient::Cos(h));
            let is = self.index(dof, Coefficient::Sin(h));
            if let (Some(ic), Some(is)) = (ic, is) {
                *o = 2.0 * (x[ic] * tangent.0[ic] + x[is] * tangent.0[is]);
            }
        }
        if self.bifurcation_test_count() > 0 {
            let first = usize::from(self.peak.is_some());
            if let Some(rest) = out.get_mut(first..) {
                self.bifurcation_tests(x, p, rest)?;
            }
        }
        Ok(())
    }
    fn stable(&mut self, x: &[f64], p: f64) -> Result<Option<bool>> {
        let dynamic = self
            .elements
            .iter()
            .any(|e| matches!(e.source, Source::Dynamic { .. }));
        if self.stability && self.cyclic.is_none() && !dynamic && !self.has_dlft() {
            // Re λ < 10⁻⁹ (1 + Ω) of `is_stable`, on the cached multipliers
            let bound = 1e-9 * (1.0 + p) * 2.0 * std::f64::consts::PI / p;
            let mu = self.floquet_multipliers(x, p)?;
            Ok(Some(mu.iter().all(|m| m.norm().ln() < bound)))
        } else {
            Ok(None)
        }
    }
    fn freeze_piece(&mut self, x: &[f64], p: f64) -> Result<()> {
        self.dlft_freeze_piece(x, p)
    }
    fn check_piece(&mut self, x: &[f64], p: f64, tol: f64) -> Result<PieceCheck> {
        self.dlft_check_piece(x, p, tol)
    }
    fn release_piece(&mut self) {
        self.dlft_frozen = false;
    }
}

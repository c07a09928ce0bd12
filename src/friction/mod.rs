//! Friction laws: the friction *coefficient* at one contact as a function of the
//! relative sliding velocity and, for dynamic laws, of an internal state.
//!
//! # Sign convention (used everywhere in this crate)
//!
//! A contact joins a body to a counter-surface (the frame, a belt, the
//! neighbouring blade). `v_rel` is the velocity of the counter-surface relative
//! to the body, and the friction force on the body is `+N0 · f`, where `f` is
//! the coefficient returned by [`FrictionLaw::coefficient`]. In sliding,
//! `f = sign(v_rel) · g(v_rel)`: friction drags the body towards the motion
//! of the surface it rubs on, i.e. it opposes the relative slip. This is the
//! convention of the paper's eq. 3–8 and 12 (e.g. `v_rel = -ẋ` in eq. 6); the
//! printed eq. 1 has the opposite sign, see `docs/model.md`.
//!
//! # Three families, one interface
//!
//! * **Memoryless laws** `f(v_rel)`: [`CoulombStribeck`] (set-valued, eq. 1),
//!   [`Arctangent`] (eq. 3). They ignore [`ContactState::z`] and
//!   [`ContactState::holding`].
//! * **The switch model** ([`Switch`], Karnopp / Leine et al. 1998) decides
//!   stick from [`ContactState::holding`]: the coefficient that would keep the
//!   relative velocity stationary, i.e. the friction the contact must transmit
//!   to stick. The *system* computes it, because only the system knows all the
//!   other forces on the body. That is possible only where a single friction
//!   contact acts on a body: where two contacts act on one body (the triplet of
//!   Fig. 3c, the cyclic chain of eq. 12), the holding force of contact `i`
//!   depends on the unknown forces of contacts `i-1` and `i+1`, a recursively
//!   defined (implicit) problem (paper, sec. 2.2). Systems with such contacts
//!   use a smooth or a dynamic law instead.
//! * **Dynamic laws** with one internal state `z` ([`LuGre`], eq. 4–5): the
//!   system integrates `ż` = [`FrictionLaw::state_rate`] alongside the
//!   mechanical state.
//!
//! Every shipped law supplies analytic partial derivatives ([`Partials`]) for
//! implicit integrators.
//!
//! ```
//! use stickslip::friction::{Arctangent, ContactState, FrictionLaw, LuGre, Stribeck};
//!
//! let g = Stribeck::new(0.4, 0.3, 0.01, 2.0)?;
//! let laws: Vec<Box<dyn FrictionLaw>> = vec![
//!     Box::new(Arctangent::new(g, 1e3)?),
//!     Box::new(LuGre::new(g, 1e4, 100.0, 0.0)?),
//! ];
//! for law in &laws {
//!     // in steady sliding at v_rel = 1 both laws give f ≈ g(1) ≈ f_d
//!     let z = law.steady_state(1.0);
//!     let f = law.coefficient(&ContactState::sliding(1.0).with_z(z));
//!     assert!((f - 0.3).abs() < 1e-3);
//! }
//! # Ok::<(), stickslip::Error>(())
//! ```

mod coulomb;
mod lugre;
mod smooth;
mod static_kinetic;
mod stribeck;
mod switch;

pub use coulomb::CoulombStribeck;
pub use lugre::{LuGre, LuGreParams, MicroDamping};
pub use smooth::Arctangent;
pub use static_kinetic::StaticKinetic;
pub use stribeck::{Stribeck, StribeckParams};
pub use switch::Switch;

use std::fmt::Debug;

/// What a friction law needs to know about its contact at one instant.
///
/// ```
/// use stickslip::friction::ContactState;
/// let c = ContactState::sliding(-0.2).with_z(1e-5).with_holding(0.1);
/// assert_eq!(c.v_rel, -0.2);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactState {
    /// Relative sliding velocity: counter-surface minus body.
    pub v_rel: f64,
    /// Internal state of a dynamic law (LuGre's mean bristle deflection);
    /// ignored by memoryless laws.
    pub z: f64,
    /// Holding coefficient: the friction coefficient that would make the
    /// relative acceleration zero, computed by the system from all other forces
    /// on the body. Used by the switch model and by the set-valued law at
    /// `v_rel = 0`; ignored by the others.
    pub holding: f64,
}

impl ContactState {
    /// A contact sliding at `v_rel`, with zero internal state and holding coefficient.
    pub fn sliding(v_rel: f64) -> Self {
        Self {
            v_rel,
            ..Self::default()
        }
    }
    /// The same contact with internal state `z`.
    pub fn with_z(self, z: f64) -> Self {
        Self { z, ..self }
    }
    /// The same contact with holding coefficient `holding`.
    pub fn with_holding(self, holding: f64) -> Self {
        Self { holding, ..self }
    }
}

/// Partial derivatives of a friction law at one contact state, for Jacobians.
///
/// `f` is the coefficient, `ż` the internal-state rate. Memoryless laws have
/// `df_dz = dzdot_dv = dzdot_dz = 0`. At points where a law is not
/// differentiable (`v_rel = 0` for `|v_rel|`-terms, the edges of a stick band)
/// the value of one side is returned.
///
/// ```
/// use stickslip::friction::{Arctangent, ContactState, FrictionLaw, Stribeck};
/// let law = Arctangent::new(Stribeck::coulomb(0.3)?, 100.0)?;
/// let p = law.partials(&ContactState::sliding(0.0));
/// assert!((p.df_dv - 0.3 * 2.0 / std::f64::consts::PI * 100.0).abs() < 1e-9);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Partials {
    /// ∂f/∂v_rel.
    pub df_dv: f64,
    /// ∂f/∂z.
    pub df_dz: f64,
    /// ∂ż/∂v_rel.
    pub dzdot_dv: f64,
    /// ∂ż/∂z.
    pub dzdot_dz: f64,
}

/// A friction law: coefficient, internal dynamics and their derivatives.
///
/// Object safe: systems may hold `Box<dyn FrictionLaw>`, or be generic over a
/// concrete law for speed. See the [module docs](self) for the sign convention
/// and the three families of laws.
///
/// ```
/// use stickslip::friction::{ContactState, FrictionLaw, Partials};
///
/// /// Viscous "friction" f = c·v_rel, a user-defined law.
/// #[derive(Debug)]
/// struct Viscous(f64);
/// impl FrictionLaw for Viscous {
///     fn coefficient(&self, c: &ContactState) -> f64 { self.0 * c.v_rel }
///     fn partials(&self, _: &ContactState) -> Partials {
///         Partials { df_dv: self.0, ..Partials::default() }
///     }
///     fn static_coefficient(&self) -> f64 { 0.0 }
/// }
/// let law: Box<dyn FrictionLaw> = Box::new(Viscous(2.0));
/// assert_eq!(law.coefficient(&ContactState::sliding(0.5)), 1.0);
/// assert_eq!(law.internal_states(), 0);
/// ```
///
/// # Writing a dynamic law
///
/// A law with one internal state `z` implements [`Self::coefficient`],
/// [`Self::partials`], [`Self::static_coefficient`], and
/// `internal_states() = 1` with [`Self::state_rate`] `ż(v_rel, z)`; systems
/// then allocate the `z` entry per contact and integrate it. A dynamic law is
/// smooth through `v_rel = 0`: there it returns its ordinary value (the
/// elastic force of the deflected state), not a holding coefficient.
/// [`Self::steady_state`] is used for initial states in steady sliding, and
/// [`Self::stored_energy`] `V(z)` makes the energy audit right: the provided
/// [`Self::dissipation_rate`] is `f v_rel − V'(z) ż`, with `V'` from
/// [`Self::stored_energy_slope`] (a central difference of `V` unless
/// overridden). Leaving `stored_energy` at zero would count the elastic
/// energy as dissipated, and its release as a non-passive contact.
///
/// The Dahl model (Dahl 1968) in the same normalisation as LuGre:
/// `ż = v_rel − σ0 |v_rel| z / f_c`, `f = σ0 z`, `V = σ0 z²/2`. Its energy
/// balance gives the closed form `D = σ0 z (v_rel − ż) = σ0² |v_rel| z² / f_c ≥ 0`:
///
/// ```
/// use stickslip::friction::{ContactState, FrictionLaw, Partials};
///
/// /// Dahl's law: bristle stiffness σ0 (per unit normal load), Coulomb level f_c.
/// #[derive(Debug)]
/// struct Dahl { sigma0: f64, f_c: f64 }
///
/// impl FrictionLaw for Dahl {
///     fn coefficient(&self, c: &ContactState) -> f64 { self.sigma0 * c.z }
///     fn partials(&self, c: &ContactState) -> Partials {
///         let s = if c.v_rel >= 0.0 { 1.0 } else { -1.0 };
///         Partials {
///             df_dz: self.sigma0,
///             dzdot_dv: 1.0 - self.sigma0 * s * c.z / self.f_c,
///             dzdot_dz: -self.sigma0 * c.v_rel.abs() / self.f_c,
///             ..Partials::default()
///         }
///     }
///     fn static_coefficient(&self) -> f64 { self.f_c }
///     fn internal_states(&self) -> usize { 1 }
///     fn state_rate(&self, c: &ContactState) -> f64 {
///         c.v_rel - self.sigma0 * c.v_rel.abs() * c.z / self.f_c
///     }
///     fn steady_state(&self, v_rel: f64) -> f64 { v_rel.signum() * self.f_c / self.sigma0 }
///     // the only energy method needed: dissipation_rate derives from it
///     fn stored_energy(&self, z: f64) -> f64 { 0.5 * self.sigma0 * z * z }
/// }
///
/// let dahl = Dahl { sigma0: 1e4, f_c: 0.3 };
/// // unloading: z > 0 while the surface moves back, the bristle returns energy
/// let c = ContactState::sliding(-0.5).with_z(2e-5);
/// let closed_form = 1e4 * 1e4 * 0.5 * 2e-5 * 2e-5 / 0.3;
/// assert!((dahl.dissipation_rate(&c) - closed_form).abs() < 1e-9 * closed_form);
/// assert!(dahl.coefficient(&c) * c.v_rel < 0.0); // yet the contact power is negative
/// ```
///
/// # Writing a set-valued (holding-force) law
///
/// A law whose stick is a set, like Coulomb's `f(0) ∈ [−f_s, f_s]`, cannot be
/// written as a function of `v_rel`. It returns `needs_holding() = true`, and
/// that switches a single-mass system ([`Oscillator`](crate::system::Oscillator),
/// [`Belt`](crate::system::Belt)) to the event-driven treatment: the state
/// carries one discrete mode per contact (slip +, stick, slip −) instead of
/// `z`, the slip direction comes from the mode, and the stick/slip switches
/// are guards located by [`solve`](crate::integrate::solve). Chains reject
/// such laws (two contacts on one body, paper sec. 2.2). The methods:
///
/// * [`Self::static_coefficient`]: `f_s`, the bound of the stick interval; the
///   system sticks while the holding coefficient stays inside `[−f_s, f_s]`;
/// * [`Self::slip_coefficient`] `(v_rel, direction)`: the coefficient and its
///   slope in the slip mode `direction = ±1`, i.e. `direction · g(v_rel)`
///   whatever the sign of `v_rel` (at a switch `v_rel` is 0 or slightly
///   past it);
/// * [`Self::coefficient`] at `v_rel == 0` must return the selection
///   `clamp(holding, −f_s, f_s)` ([`ContactState::holding`]), and
///   `sign(v_rel) · g(v_rel)` elsewhere; [`Self::partials`] the slope of
///   the side you are on;
/// * [`Self::stick_band`]: `None` for an exact set-valued law, `Some(η)` for a
///   switch model with a band `|v_rel| < η`.
///
/// A user Coulomb law with constant coefficient `μ`; the free decay of an
/// undamped oscillator with it (`ẍ + x = −μ n sign(ẋ)`) loses `2μn` of
/// amplitude per half period and sticks for good once the amplitude is below
/// `μn`: from `x0 = 1`, `μn = 0.1`, after five half periods at `t = 5π`, at
/// `x = 1 − 10 · 0.1 = 0`:
///
/// ```
/// use std::f64::consts::PI;
/// use stickslip::prelude::*;
/// use stickslip::friction::{ContactState, FrictionLaw, Partials};
///
/// #[derive(Debug)]
/// struct Coulomb { mu: f64 }
///
/// impl FrictionLaw for Coulomb {
///     fn coefficient(&self, c: &ContactState) -> f64 {
///         if c.v_rel == 0.0 {
///             c.holding.clamp(-self.mu, self.mu) // stick: what holds, up to μ
///         } else {
///             self.mu * c.v_rel.signum()
///         }
///     }
///     fn partials(&self, _: &ContactState) -> Partials { Partials::default() }
///     fn static_coefficient(&self) -> f64 { self.mu }
///     fn needs_holding(&self) -> bool { true } // event-driven stick and slip
///     fn slip_coefficient(&self, _v_rel: f64, direction: f64) -> (f64, f64) {
///         (direction * self.mu, 0.0)
///     }
/// }
///
/// let osc = Oscillator::new(1.0, 0.0, 1.0, Coulomb { mu: 0.1 }, Zero)?;
/// assert_eq!(osc.dim(), 3); // x, ẋ and the contact's mode
/// let mut y0 = osc.rest_state();
/// y0[0] = 1.0;
/// let mut dopri = Dopri5::new(Tolerances::new(1e-10, 1e-12)?);
/// let run = solve(&osc, &mut dopri, &y0, (0.0, 20.0),
///                 &SolveOptions::new(Output::Final).record_mode_switches())?;
/// let last_switch = run.events.last().map(|e| e.t).unwrap_or(0.0);
/// assert!((last_switch - 5.0 * PI).abs() < 1e-6);
/// let y = run.last_state().unwrap();
/// assert!(y[0].abs() < 1e-6 && y[1].abs() < 1e-9);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait FrictionLaw: Debug + Send + Sync {
    /// Friction coefficient `f` (force per unit normal load) at contact state `c`.
    fn coefficient(&self, c: &ContactState) -> f64;

    /// Analytic partial derivatives at contact state `c`.
    fn partials(&self, c: &ContactState) -> Partials;

    /// Largest coefficient the contact can transmit while sticking (`f_s`):
    /// the bound of the stick interval `[-f_s, f_s]`.
    fn static_coefficient(&self) -> f64;

    /// Number of internal states: 0 for memoryless laws and the switch model,
    /// 1 for LuGre. Systems allocate that many state entries per contact.
    fn internal_states(&self) -> usize {
        0
    }

    /// Rate of the internal state, `ż`; zero for laws without one.
    fn state_rate(&self, c: &ContactState) -> f64 {
        let _ = c;
        0.0
    }

    /// `(coefficient, state_rate)` together: what a right-hand side needs per
    /// contact. Laws whose two share work (LuGre evaluates `g(v)` once) override it.
    #[inline]
    fn coefficient_and_rate(&self, c: &ContactState) -> (f64, f64) {
        (self.coefficient(c), self.state_rate(c))
    }

    /// `(coefficient, state_rate, partials)` together: what a right-hand side
    /// and its Jacobian at the same state need per contact (the Rosenbrock
    /// step start). The values are those of [`Self::coefficient_and_rate`] and
    /// [`Self::partials`], bit for bit; laws whose three share work (LuGre
    /// evaluates `g(v)` and `g'(v)` with one `exp`) override it.
    ///
    /// ```
    /// use stickslip::friction::{ContactState, FrictionLaw, LuGre, Stribeck};
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let c = ContactState::sliding(0.004).with_z(2e-5);
    /// let (f, zdot, p) = law.coefficient_rate_and_partials(&c);
    /// assert_eq!((f, zdot), law.coefficient_and_rate(&c));
    /// assert_eq!(p, law.partials(&c));
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    #[inline]
    fn coefficient_rate_and_partials(&self, c: &ContactState) -> (f64, f64, Partials) {
        let (f, zdot) = self.coefficient_and_rate(c);
        (f, zdot, self.partials(c))
    }

    /// Internal state in steady sliding at constant `v_rel` (zero for laws without one).
    fn steady_state(&self, v_rel: f64) -> f64 {
        let _ = v_rel;
        0.0
    }

    /// Half-width of the stick band in relative velocity inside which the law
    /// uses [`ContactState::holding`] (the switch model's η); `None` for laws
    /// that never read it away from `v_rel = 0`.
    fn stick_band(&self) -> Option<f64> {
        None
    }

    /// Whether the law needs [`ContactState::holding`], i.e. whether it can
    /// only be used where one contact acts on a body (paper, sec. 2.2).
    fn needs_holding(&self) -> bool {
        false
    }

    /// Whether the law's [`Self::partials`] jump at `v_rel = 0` while
    /// [`Self::coefficient`] and [`Self::state_rate`] stay continuous there
    /// (LuGre: `|v_rel|` in `g(v_rel)` and in `ż = v − σ0 |v| z / g(v)`,
    /// eq. 5); `false` by default (smooth laws, and the set-valued and
    /// switch laws, whose discontinuity is a mode switch instead). Systems
    /// report such contacts as kink indicators
    /// ([`OdeJacobian::jacobian_kinks`](crate::system::OdeJacobian::jacobian_kinks)).
    fn has_velocity_kink(&self) -> bool {
        false
    }

    /// Energy `V(z)` stored in the contact per unit normal load (LuGre's bristle
    /// energy `σ0 z² / 2`); zero for laws without elastic storage.
    ///
    /// Overriding it is enough for a correct energy audit: the provided
    /// [`Self::stored_energy_slope`] and [`Self::dissipation_rate`] derive
    /// from it.
    fn stored_energy(&self, z: f64) -> f64 {
        let _ = z;
        0.0
    }

    /// Slope `dV/dz` of [`Self::stored_energy`], so that the stored power is
    /// `dV/dt = V'(z) · ż`.
    ///
    /// The default is the central difference
    /// `V'(z) ≈ (V(z + h) − V(z − h)) / (2h)`, `h = ε^{1/3} · max(|z|, 10⁻¹²)`
    /// (`0` for laws without internal state): exact up to rounding (relative
    /// error ~`ε^{2/3}`) for the quadratic energies `k z²/2` of the bristle
    /// models (Dahl, LuGre, elasto-plastic), whose central difference has no
    /// truncation error. Override it with the analytic slope where `V` is
    /// cheap to differentiate; the two must agree.
    fn stored_energy_slope(&self, z: f64) -> f64 {
        if self.internal_states() == 0 {
            return 0.0;
        }
        let h = f64::EPSILON.cbrt() * z.abs().max(1e-12);
        (self.stored_energy(z + h) - self.stored_energy(z - h)) / (2.0 * h)
    }

    /// Coefficient and its slope `df/dv_rel` in sliding with the direction
    /// fixed (`direction = ±1`), for event-driven integration where the slip
    /// direction is a discrete mode: `direction · g(v_rel)` for the set-valued
    /// and switch laws, whatever the sign of `v_rel`. Other laws evaluate
    /// themselves at `v_rel`.
    fn slip_coefficient(&self, v_rel: f64, direction: f64) -> (f64, f64) {
        let _ = direction;
        let c = ContactState::sliding(v_rel);
        (self.coefficient(&c), self.partials(&c).df_dv)
    }

    /// Power dissipated per unit normal load: the power the contact receives
    /// minus the rate of its stored energy,
    ///
    /// `D = f · v_rel − V'(z) · ż`
    ///
    /// (LuGre: `f v_rel − σ0 z ż`, `docs/model.md` sec. 2). Non-negative for
    /// a passive law. The default evaluates exactly this from
    /// [`Self::coefficient_and_rate`] and [`Self::stored_energy_slope`], so a
    /// law that overrides [`Self::stored_energy`] is audited consistently
    /// without overriding this method; override it only for speed, with
    /// the same value.
    fn dissipation_rate(&self, c: &ContactState) -> f64 {
        let (f, zdot) = self.coefficient_and_rate(c);
        if zdot == 0.0 {
            return f * c.v_rel;
        }
        f * c.v_rel - self.stored_energy_slope(c.z) * zdot
    }
}

impl<L: FrictionLaw + ?Sized> FrictionLaw for Box<L> {
    fn coefficient(&self, c: &ContactState) -> f64 {
        (**self).coefficient(c)
    }
    fn partials(&self, c: &ContactState) -> Partials {
        (**self).partials(c)
    }
    fn static_coefficient(&self) -> f64 {
        (**self).static_coefficient()
    }
    fn internal_states(&self) -> usize {
        (**self).internal_states()
    }
    fn state_rate(&self, c: &ContactState) -> f64 {
        (**self).state_rate(c)
    }
    fn coefficient_and_rate(&self, c: &ContactState) -> (f64, f64) {
        (**self).coefficient_and_rate(c)
    }
    fn coefficient_rate_and_partials(&self, c: &ContactState) -> (f64, f64, Partials) {
        (**self).coefficient_rate_and_partials(c)
    }
    fn steady_state(&self, v_rel: f64) -> f64 {
        (**self).steady_state(v_rel)
    }
    fn stick_band(&self) -> Option<f64> {
        (**self).stick_band()
    }
    fn needs_holding(&self) -> bool {
        (**self).needs_holding()
    }
    fn has_velocity_kink(&self) -> bool {
        (**self).has_velocity_kink()
    }
    fn stored_energy(&self, z: f64) -> f64 {
        (**self).stored_energy(z)
    }
    fn stored_energy_slope(&self, z: f64) -> f64 {
        (**self).stored_energy_slope(z)
    }
    fn dissipation_rate(&self, c: &ContactState) -> f64 {
        (**self).dissipation_rate(c)
    }
    fn slip_coefficient(&self, v_rel: f64, direction: f64) -> (f64, f64) {
        (**self).slip_coefficient(v_rel, direction)
    }
}

/// `sign(v)` with `sign(0) = 0`.
#[inline]
pub(crate) fn sign0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

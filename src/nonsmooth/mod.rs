//! Event-capturing time stepping with exact set-valued friction: the
//! Moreau–Jean θ-method for a [`MechanicalSystem`](crate::system::MechanicalSystem)
//! whose contacts follow a set-valued law (Coulomb–Stribeck, or Coulomb with
//! a kinetic drop).
//!
//! The paper's switch model needs the holding force of a sticking contact,
//! which is unknown where two friction contacts act on one body (sec. 2.2);
//! the paper falls back on LuGre. A time-stepping scheme finds the impulses of
//! *all* contacts of a step together from one small problem, so a ring of
//! blades sticks exactly, without a regularisation parameter or stiffness
//! (Moreau 1988; Jean 1999; Acary & Brogliato, *Numerical Methods for
//! Nonsmooth Dynamical Systems*, Springer 2008, ch. 10–12; the same scheme as
//! Siconos' `MoreauJeanOSI` for linear time-invariant Lagrangian systems).
//!
//! # Equations (crate sign convention; `docs/model.md`, "Moreau–Jean time stepping")
//!
//! The structure `M q̈ + C q̇ + K q + Σ_j w_j λ_j = f(t)`, relative velocities
//! `u_j = w_jᵀ q̇ + v_j` (`v_j` a surface speed), friction force
//! `λ_j ∈ N_j F_j(u_j)`, `F_j(u) = sign(u) g_j(|u|)` for `u ≠ 0`,
//! `F_j(0) = [−f_s,j, f_s,j]`. With `H` the `m × n` matrix of rows `w_jᵀ`,
//! step `h`, `t_{k+1} = t_k + h`, `x_{k+θ} = (1 − θ) x_k + θ x_{k+1}`:
//!
//! ```text
//! (MJ-1)  M (v_{k+1} − v_k) + h C v_{k+θ} + h K q_{k+θ} = h f_{k+θ} − Hᵀ P_{k+1}
//! (MJ-2)  q_{k+1} = q_k + h v_{k+θ}
//! (MJ-3)  W = M + hθ C + h²θ² K                                   (iteration matrix)
//! (MJ-4)  v_free = v_k + W⁻¹ [h f_{k+θ} − h C v_k − h K q_k − h²θ K v_k]
//!         v_{k+1} = v_free − W⁻¹ Hᵀ P_{k+1}
//! (MJ-5)  u_{k+1} = u_free − G P_{k+1},   u_free = H v_free + v_s,   G = H W⁻¹ Hᵀ  (Delassus)
//! (MJ-6)  P_{k+1,j} ∈ h N_j F_j(u_{k+1,j})
//! ```
//!
//! (MJ-3) and (MJ-4) are Siconos' `MoreauJeanOSI::computeW` and
//! `computeFreeState` for `LagrangianLinearTIDS`. `P_{k+1,j}` is the
//! friction impulse of contact `j` over the step; `P/h` the mean friction
//! force. (MJ-6) is a relay problem: a sticking contact has `u = 0` and an
//! impulse anywhere in the static box `|P| ≤ h N f_s`; a slipping contact has
//! `P = sign(u) h N g(|u|)` at the *end-of-step* slip speed (the kinetic value
//! is implicit, which keeps the scheme dissipative: `P_j u_{k+1,j} ≥ 0`).
//! `θ ∈ [½, 1]`; `θ = ½` conserves the discrete energy of the smooth part
//! exactly (see [`EnergyAudit`]), `θ = 1` damps it. The scheme is of order 1
//! (events are captured inside a step, not located), whatever `θ`.
//!
//! # Uniqueness of the one-step problem (non-monotone Stribeck curve)
//!
//! A falling Stribeck curve makes `F_j` non-monotone. With `L_j = sup |g_j′|`
//! ([`SetValuedLaw::kinetic_slope_bound`]) `F_j + L_j·id` is monotone, so
//! (MJ-5)–(MJ-6), written `0 ∈ G⁻¹(u − u_free) + h N F(u)`, is strongly
//! monotone and has exactly one solution when
//!
//! ```text
//! (MJ-8)   γ = h · λ_max(D^{½} G D^{½}) < 1,     D = diag(N_j L_j).
//! ```
//!
//! For one contact this is `h N G_jj L_j < 1` (`G_jj ≈ 1/m_eff`, the inverse
//! effective mass along the contact, so `h < m_eff / (N L)`), necessary and
//! sufficient: `u + h N G g(u) = u_free` must be monotone in `u`. [`MoreauJean::new`] computes `γ` (exactly up to
//! 256 contacts, by a Gershgorin bound above) and refuses a step that violates
//! (MJ-8) unless [`MoreauJeanSettings::allow_non_unique`] is set.
//!
//! A *kinetic drop* (`g(0+) = f_k < f_s`, [`StaticKinetic`])
//! makes stick and slip both admissible whenever
//! `h N G f_k < |u_free| ≤ h N G f_s`, for every `h`. The solver then keeps
//! the previous step's mode while it is admissible — a sticking contact stays
//! stuck while its impulse fits in the static box, a slipping one slips until
//! its velocity would reverse — the discrete form of the switch model's
//! hysteresis. (MJ-8) is about the continuous part of the curve only.
//!
//! # One-step solver
//!
//! Primal–dual active set with Newton inner iterations, warm-started from the
//! previous step, a front walk that moves a stick front through a slipping
//! stretch in one iteration ([`MoreauJeanSettings::front_walk`]),
//! projected Gauss–Seidel as fallback, every loop capped
//! ([`relay`](self::solve_relay) docs; per-step [`OneStepReport`]). The
//! residual (MJ-7) is the largest violation of (MJ-6) in impulse units
//! divided by `max_j h N_j f_s,j`. On chains and rings `G` is applied in
//! `O(N)` without being formed, each Newton iteration solving the
//! block-tridiagonal saddle-point system (MJ-9) ([`DelassusForm`]).
//!
//! # Adaptive step
//!
//! [`run_adaptive`]: step doubling (one step `h` against two of `h/2`,
//! estimate MJ-10, order 1), stick/slip switches located by halving down to
//! `h_min`, the controller reset after each switch.
//!
//! ```
//! use stickslip::prelude::*;
//! use stickslip::nonsmooth::{MoreauJean, MoreauJeanSettings};
//! use stickslip::system::{Contact, Matrices, MechanicalSystem};
//! // Coulomb free decay: m = k = 1, N f = 0.1, x0 = 1.05 comes to rest at −0.05
//! let law = CoulombStribeck::new(Stribeck::coulomb(0.1)?);
//! let sys = MechanicalSystem::new(
//!     Matrices::diagonal(&[1.0], &[0.0], &[1.0])?,
//!     vec![Contact::grounded(0, 1.0, law)?],
//!     Zero,
//! )?;
//! let mut mj = MoreauJean::new(&sys, MoreauJeanSettings::new(1e-3)?)?;
//! let run = mj.run(&[1.05], &[0.0], (0.0, 20.0))?;
//! let last = run.len() - 1;
//! assert!((run.q(last)[0] + 0.05).abs() < 5e-3);
//! assert!(run.stuck(last, 0));
//! # Ok::<(), stickslip::Error>(())
//! ```

mod adaptive;
mod moreau;
mod relay;
mod ring;

pub use adaptive::{run_adaptive, AdaptiveRun, AdaptiveSettings};
pub use moreau::{
    DelassusForm, EnergyAudit, MoreauJean, MoreauJeanFailure, MoreauJeanRun, MoreauJeanSettings,
    RunStats, Uniqueness, BANDED_FROM,
};
pub use relay::{solve_relay, OneStepReport};

use crate::friction::{CoulombStribeck, FrictionLaw, StaticKinetic};

/// A set-valued friction law as the Moreau–Jean scheme needs it: the static
/// coefficient `f_s` ([`FrictionLaw::static_coefficient`]), the kinetic
/// curve `g(s)` of the slip speed `s = |u| ≥ 0` and a bound on its slope.
///
/// ```
/// use stickslip::friction::{CoulombStribeck, Stribeck};
/// use stickslip::nonsmooth::SetValuedLaw;
/// let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?);
/// assert_eq!(law.kinetic(0.0).0, 0.4);
/// // α = 2: max |g′| = (f_s − f_d) √2 e^{−½} / v_S at s = v_S/√2
/// let s = 0.01 / 2f64.sqrt();
/// assert!((law.kinetic(s).1.abs() - law.kinetic_slope_bound()).abs() < 1e-9);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait SetValuedLaw: FrictionLaw {
    /// `(g(s), dg/ds)` at slip speed `s ≥ 0` (`g(0)` is the limit `g(0+)`).
    fn kinetic(&self, speed: f64) -> (f64, f64);
    /// `L = sup_s |dg/ds|` (0 for constant kinetic friction).
    fn kinetic_slope_bound(&self) -> f64;
}

impl SetValuedLaw for CoulombStribeck {
    #[inline]
    fn kinetic(&self, speed: f64) -> (f64, f64) {
        self.stribeck().value_and_slope(speed.abs())
    }
    /// `(f_s − f_d) α/v_S · x^{α−1} e^{−x^α}` at `x^α = (α − 1)/α` (the
    /// steepest point of eq. 2; `(f_s − f_d)/v_S` at `s = 0` for `α = 1`).
    fn kinetic_slope_bound(&self) -> f64 {
        let g = self.stribeck();
        let drop = g.f_s() - g.f_d();
        if drop == 0.0 {
            return 0.0;
        }
        let a = g.alpha();
        let xa = (a - 1.0) / a;
        let x_am1 = if a == 1.0 {
            1.0
        } else {
            xa.powf((a - 1.0) / a)
        };
        drop * a / g.v_s() * x_am1 * (-xa).exp()
    }
}

impl SetValuedLaw for StaticKinetic {
    #[inline]
    fn kinetic(&self, _speed: f64) -> (f64, f64) {
        (self.f_k(), 0.0)
    }
    fn kinetic_slope_bound(&self) -> f64 {
        0.0
    }
}

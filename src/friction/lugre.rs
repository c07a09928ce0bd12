//! The LuGre dynamic friction model, eq. 4–5.

use super::{sign0, ContactState, FrictionLaw, Partials, Stribeck};
use crate::error::{non_negative, positive, Error, Result};

/// How LuGre's micro-damping coefficient depends on the relative velocity.
///
/// ```
/// use stickslip::friction::MicroDamping;
/// let d = MicroDamping::VelocityDependent { v_d: 1e-3 };
/// assert!(matches!(d, MicroDamping::VelocityDependent { .. }));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MicroDamping {
    /// `σ1` constant, as in eq. 4. Simple, and the common choice, but the
    /// friction element can then return more energy than it received
    /// (non-passive; Olsson et al. 1998, Barabanov & Ortega 2000) when `σ1` is
    /// large compared with `σ0` and the sliding speed is high; see `docs/model.md`.
    Constant,
    /// `σ1(v) = σ1 · exp(−(v / v_d)²)`: micro-damping acts in pre-sliding only,
    /// where it damps the bristles, and vanishes in gross sliding. This variant
    /// (Canudas de Wit et al. 1995) removes the non-passivity at high speed.
    VelocityDependent {
        /// Velocity scale `v_d` of the decay (often `v_d = v_S`).
        v_d: f64,
    },
}

/// LuGre friction model (Canudas de Wit, Olsson, Åström & Lischinsky 1995),
/// paper eq. 4–5, with the mean bristle deflection `z` as internal state:
///
/// * `ż = v_rel − σ0 · |v_rel| · z / g(v_rel)`  (eq. 5);
/// * `f = σ0 · z + σ1 · ż + σ2 · v_rel`  (eq. 4),
///
/// all per unit normal load (`σ0` is a stiffness per unit normal load, in
/// 1/length). In steady sliding `z_ss = sign(v)·g(v)/σ0` and
/// `f_ss = sign(v)·g(v) + σ2·v`. The set `|z| ≤ f_s/σ0` is invariant.
/// Large `σ0` makes the equations stiff (stick eigenvalue ≈ `−σ1·N0/m`, bristle
/// frequency `√(σ0·N0/m)`).
///
/// ```
/// use stickslip::friction::{ContactState, FrictionLaw, LuGre, Stribeck};
/// let law = LuGre::new(Stribeck::new(1.5, 1.0, 1e-3, 2.0)?, 1e5, 1e5f64.sqrt(), 0.4)?;
/// let v = 0.1;
/// let z = law.steady_state(v);
/// let c = ContactState::sliding(v).with_z(z);
/// assert!(law.state_rate(&c).abs() < 1e-12);
/// assert!((law.coefficient(&c) - (1.0 + 0.4 * v)).abs() < 1e-9);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre {
    g: Stribeck,
    sigma0: f64,
    sigma1: f64,
    sigma2: f64,
    damping: MicroDamping,
}

/// The parameters of a [`LuGre`] law by name, for [`LuGre::from_params`]:
/// the same law as [`LuGre::new`]`(g, σ0, σ1, σ2)` (constant micro-damping;
/// [`LuGre::with_micro_damping`] changes it).
///
/// ```
/// use stickslip::friction::{LuGre, LuGreParams, Stribeck};
/// let g = Stribeck::new(0.4, 0.3, 0.01, 2.0)?;
/// let law = LuGre::from_params(LuGreParams { stribeck: g, sigma0: 1e4, sigma1: 100.0, sigma2: 0.0 })?;
/// assert_eq!(law, LuGre::new(g, 1e4, 100.0, 0.0)?);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGreParams {
    /// The Stribeck curve `g(v)` of eq. 5 (`f_d > 0`).
    pub stribeck: Stribeck,
    /// Bristle stiffness `σ0 > 0` per unit normal load.
    pub sigma0: f64,
    /// Micro-damping `σ1 ≥ 0` (at zero velocity).
    pub sigma1: f64,
    /// Viscous coefficient `σ2 ≥ 0`.
    pub sigma2: f64,
}

impl LuGre {
    /// The law of the named parameters `p`; validated as [`Self::new`].
    pub fn from_params(p: LuGreParams) -> Result<Self> {
        Self::new(p.stribeck, p.sigma0, p.sigma1, p.sigma2)
    }

    /// LuGre law with constant micro-damping: bristle stiffness `sigma0 > 0`,
    /// micro-damping `sigma1 ≥ 0`, viscous coefficient `sigma2 ≥ 0`.
    ///
    /// The Stribeck curve needs `f_d > 0`: eq. 5 divides by `g(v_rel)`.
    pub fn new(g: Stribeck, sigma0: f64, sigma1: f64, sigma2: f64) -> Result<Self> {
        if g.f_d() <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "f_d",
                value: g.f_d(),
                reason: "LuGre divides by g(v) (eq. 5): the dynamic coefficient must be positive",
            });
        }
        positive("sigma0", sigma0)?;
        non_negative("sigma1", sigma1)?;
        non_negative("sigma2", sigma2)?;
        Ok(Self {
            g,
            sigma0,
            sigma1,
            sigma2,
            damping: MicroDamping::Constant,
        })
    }

    /// The same law with micro-damping `damping` (validates `v_d > 0`).
    pub fn with_micro_damping(self, damping: MicroDamping) -> Result<Self> {
        if let MicroDamping::VelocityDependent { v_d } = damping {
            positive("v_d", v_d)?;
        }
        Ok(Self { damping, ..self })
    }

    /// The Stribeck curve.
    pub fn stribeck(&self) -> &Stribeck {
        &self.g
    }
    /// Bristle stiffness σ0 (per unit normal load).
    pub fn sigma0(&self) -> f64 {
        self.sigma0
    }
    /// Micro-damping σ1 at zero velocity.
    pub fn sigma1(&self) -> f64 {
        self.sigma1
    }
    /// Viscous coefficient σ2.
    pub fn sigma2(&self) -> f64 {
        self.sigma2
    }
    /// The micro-damping variant.
    pub fn micro_damping(&self) -> MicroDamping {
        self.damping
    }

    /// `(σ1(v), dσ1/dv)`.
    #[inline]
    fn sigma1_at(&self, v: f64) -> (f64, f64) {
        match self.damping {
            MicroDamping::Constant => (self.sigma1, 0.0),
            MicroDamping::VelocityDependent { v_d } => {
                let u = v / v_d;
                let s = self.sigma1 * (-u * u).exp();
                (s, -2.0 * u / v_d * s)
            }
        }
    }

    /// `ż` from eq. 5 given `g(v)`.
    #[inline]
    fn rate(&self, v: f64, z: f64, g: f64) -> f64 {
        v - self.sigma0 * v.abs() * z / g
    }

    /// The partials at `c` given `g(v)`, `g'(v)`, `ż` and `(σ1(v), dσ1/dv)` there.
    #[inline]
    fn partials_given(
        &self,
        c: &ContactState,
        (g, dg): (f64, f64),
        zdot: f64,
        (s1, ds1): (f64, f64),
    ) -> Partials {
        let v = c.v_rel;
        // ż = v − σ0 |v| z / g  ⇒  ∂ż/∂v = 1 − σ0 z (sign(v)·g − |v|·g') / g²
        let dzdot_dv = 1.0 - self.sigma0 * c.z * (sign0(v) * g - v.abs() * dg) / (g * g);
        let dzdot_dz = -self.sigma0 * v.abs() / g;
        Partials {
            df_dv: ds1 * zdot + s1 * dzdot_dv + self.sigma2,
            df_dz: self.sigma0 + s1 * dzdot_dz,
            dzdot_dv,
            dzdot_dz,
        }
    }
}

impl FrictionLaw for LuGre {
    #[inline]
    fn coefficient(&self, c: &ContactState) -> f64 {
        let g = self.g.value(c.v_rel);
        let zdot = self.rate(c.v_rel, c.z, g);
        let (s1, _) = self.sigma1_at(c.v_rel);
        self.sigma0 * c.z + s1 * zdot + self.sigma2 * c.v_rel
    }

    #[inline]
    fn partials(&self, c: &ContactState) -> Partials {
        let (g, dg) = self.g.value_and_slope(c.v_rel);
        let zdot = self.rate(c.v_rel, c.z, g);
        self.partials_given(c, (g, dg), zdot, self.sigma1_at(c.v_rel))
    }

    fn static_coefficient(&self) -> f64 {
        self.g.f_s()
    }

    fn internal_states(&self) -> usize {
        1
    }

    /// `|v|` in `g(v)` and in `σ0 |v| z / g(v)` (eq. 5): the partials jump at
    /// `v = 0`, the coefficient and `ż` are continuous.
    fn has_velocity_kink(&self) -> bool {
        true
    }

    #[inline]
    fn coefficient_and_rate(&self, c: &ContactState) -> (f64, f64) {
        let g = self.g.value(c.v_rel);
        let zdot = self.rate(c.v_rel, c.z, g);
        let (s1, _) = self.sigma1_at(c.v_rel);
        (self.sigma0 * c.z + s1 * zdot + self.sigma2 * c.v_rel, zdot)
    }

    /// One `exp` for `g(v)` and `g'(v)`: the same values as
    /// `coefficient_and_rate` and `partials` (which evaluate `g` the same way).
    #[inline]
    fn coefficient_rate_and_partials(&self, c: &ContactState) -> (f64, f64, Partials) {
        let (g, dg) = self.g.value_and_slope(c.v_rel);
        let zdot = self.rate(c.v_rel, c.z, g);
        let s1 = self.sigma1_at(c.v_rel);
        let f = self.sigma0 * c.z + s1.0 * zdot + self.sigma2 * c.v_rel;
        (f, zdot, self.partials_given(c, (g, dg), zdot, s1))
    }

    #[inline]
    fn state_rate(&self, c: &ContactState) -> f64 {
        self.rate(c.v_rel, c.z, self.g.value(c.v_rel))
    }

    fn steady_state(&self, v_rel: f64) -> f64 {
        sign0(v_rel) * self.g.value(v_rel) / self.sigma0
    }

    fn stored_energy(&self, z: f64) -> f64 {
        0.5 * self.sigma0 * z * z
    }

    // the provided dissipation_rate then gives f v_rel − σ0 z ż
    fn stored_energy_slope(&self, z: f64) -> f64 {
        self.sigma0 * z
    }
}

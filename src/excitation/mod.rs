//! External forces on the bodies of a system.
//!
//! An [`Excitation`] gives the force on body `i` (0-based) at time `t`, in the
//! units of the system it drives (dimensionless `F/A` in the paper's scaling,
//! see `docs/model.md`). Excitations with kinks (the half-sine pulses of eq. 13
//! switch on and off) report them through [`Excitation::next_kink`], so that
//! integrators can stop exactly on them instead of letting error control find
//! them.
//!
//! ```
//! use stickslip::excitation::{Excitation, Harmonic, RampedHalfSine};
//! // 1-nodal-diameter running wave of ramped half-sine pulses on 30 blades, eq. 13
//! let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
//! let load = wave.clone().plus(Harmonic::uniform(0.1, 2.0)?);
//! assert!(load.force(10.0, 3).is_finite());
//! assert!(wave.next_kink(0.0).unwrap() > 0.0);
//! # Ok::<(), stickslip::Error>(())
//! ```

use std::f64::consts::{PI, TAU};
use std::fmt;

use crate::error::{finite, non_negative, positive, Error, Result};

/// A time-dependent force on each body.
///
/// Object safe. Implemented by the shipped excitations and by [`FnExcitation`]
/// (any closure `Fn(t, i) -> f64`).
///
/// ```
/// use stickslip::excitation::{Excitation, Harmonic};
/// let h = Harmonic::uniform(2.0, 0.5)?;
/// let e: &dyn Excitation = &h;
/// assert!((e.force(std::f64::consts::PI, 0) - 2.0).abs() < 1e-12);
/// assert_eq!(e.next_kink(0.0), None);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait Excitation: fmt::Debug + Send + Sync {
    /// Force on body `body` (0-based) at time `t`.
    fn force(&self, t: f64, body: usize) -> f64;

    /// Forces on bodies `first, first + 1, …` at time `t` into `out`: what a
    /// right-hand side needs per step. Excitations with work shared between
    /// bodies (the ramp of eq. 13) override it.
    fn forces(&self, t: f64, first: usize, out: &mut [f64]) {
        for (k, f) in out.iter_mut().enumerate() {
            *f = self.force(t, first + k);
        }
    }

    /// The first time strictly after `t` at which the force of any body is not
    /// smooth (a pulse starts or ends), or `None` if there is none.
    fn next_kink(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }

    /// The first time strictly after `t` at which the force on body `body`
    /// is not smooth, or `None`: what a multirate step
    /// ([`MultirateRodas4`](crate::integrate::MultirateRodas4)) refines per
    /// body. The default is [`Self::next_kink`], a kink of *any* body
    /// (correct, but every body then counts as kinked there); excitations
    /// with per-body kinks (the running wave) override it.
    ///
    /// ```
    /// use stickslip::excitation::{Excitation, RampedHalfSine};
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 4, 1)?;
    /// // blade i's pulse edges: ωt + iπ/2 = mπ
    /// let k1 = wave.next_kink_of(1, 0.0).unwrap();
    /// assert!((k1 - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    /// let first = (0..4).filter_map(|i| wave.next_kink_of(i, 0.0)).fold(f64::INFINITY, f64::min);
    /// assert_eq!(Some(first), wave.next_kink(0.0));
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn next_kink_of(&self, body: usize, t: f64) -> Option<f64> {
        let _ = body;
        self.next_kink(t)
    }

    /// The excitation period, if the excitation is periodic (ignoring a ramp).
    fn period(&self) -> Option<f64> {
        None
    }

    /// The number of bodies the excitation is written for, if it knows one
    /// (a running wave of `k` nodal diameters on `N` blades has its phase step
    /// `2πk/N` from `N`); `None` (the default) for excitations that load any
    /// number of bodies. The systems' constructors reject an excitation whose
    /// count differs from their number of bodies.
    ///
    /// ```
    /// use stickslip::excitation::{Excitation, Harmonic, RampedHalfSine};
    /// assert_eq!(RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?.bodies(), Some(30));
    /// assert_eq!(Harmonic::uniform(1.0, 1.0)?.bodies(), None);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn bodies(&self) -> Option<usize> {
        None
    }

    /// The sum `self + other` of two excitations.
    fn plus<B: Excitation>(self, other: B) -> Sum<Self, B>
    where
        Self: Sized,
    {
        Sum(self, other)
    }
}

impl<E: Excitation + ?Sized> Excitation for Box<E> {
    fn force(&self, t: f64, body: usize) -> f64 {
        (**self).force(t, body)
    }
    fn forces(&self, t: f64, first: usize, out: &mut [f64]) {
        (**self).forces(t, first, out)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        (**self).next_kink(t)
    }
    fn next_kink_of(&self, body: usize, t: f64) -> Option<f64> {
        (**self).next_kink_of(body, t)
    }
    fn period(&self) -> Option<f64> {
        (**self).period()
    }
    fn bodies(&self) -> Option<usize> {
        (**self).bodies()
    }
}

/// No external force (autonomous systems, free decay).
///
/// ```
/// use stickslip::excitation::{Excitation, Zero};
/// assert_eq!(Zero.force(1.0, 0), 0.0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Zero;

impl Excitation for Zero {
    fn force(&self, _t: f64, _body: usize) -> f64 {
        0.0
    }
}

/// Harmonic forces `F_i(t) = A_i · sin(ω t + φ_i)`; bodies beyond the given
/// lists are not loaded.
///
/// ```
/// use stickslip::excitation::{Excitation, Harmonic};
/// // the triplet of Fig. 3c: outer masses loaded, phase shift π/2, middle free
/// let h = Harmonic::per_body(0.2, vec![1.0, 0.0, 1.0], vec![0.0, 0.0, std::f64::consts::FRAC_PI_2])?;
/// assert_eq!(h.force(0.0, 1), 0.0);
/// assert!((h.force(0.0, 2) - 1.0).abs() < 1e-12);
/// assert_eq!(h.force(0.0, 7), 0.0);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonic {
    omega: f64,
    amplitude: Vec<f64>,
    phase: Vec<f64>,
    uniform: Option<f64>,
}

impl Harmonic {
    /// The same force `A · sin(ω t)` on every body.
    pub fn uniform(amplitude: f64, omega: f64) -> Result<Self> {
        finite("amplitude", amplitude)?;
        positive("omega", omega)?;
        Ok(Self {
            omega,
            amplitude: Vec::new(),
            phase: Vec::new(),
            uniform: Some(amplitude),
        })
    }

    /// Body `i` gets `amplitudes[i] · sin(ω t + phases[i])`.
    pub fn per_body(omega: f64, amplitudes: Vec<f64>, phases: Vec<f64>) -> Result<Self> {
        positive("omega", omega)?;
        if amplitudes.len() != phases.len() {
            return Err(Error::DimensionMismatch {
                what: "phases",
                expected: amplitudes.len(),
                found: phases.len(),
            });
        }
        for &a in &amplitudes {
            finite("amplitude", a)?;
        }
        for &p in &phases {
            finite("phase", p)?;
        }
        Ok(Self {
            omega,
            amplitude: amplitudes,
            phase: phases,
            uniform: None,
        })
    }

    /// Excitation frequency ω.
    pub fn omega(&self) -> f64 {
        self.omega
    }
}

impl Excitation for Harmonic {
    #[inline]
    fn force(&self, t: f64, body: usize) -> f64 {
        match self.uniform {
            Some(a) => a * (self.omega * t).sin(),
            None => match (self.amplitude.get(body), self.phase.get(body)) {
                (Some(a), Some(p)) => a * (self.omega * t + p).sin(),
                _ => 0.0,
            },
        }
    }
    fn period(&self) -> Option<f64> {
        Some(TAU / self.omega)
    }
}

/// Ramped half-sine pulse train with inter-blade phase shift, paper eq. 13:
///
/// `F_i(t) = A_i · (1 − e^{−β t}) · s_i(t) · H(s_i(t))`,
/// `s_i(t) = sin(ω t + i Δφ)` for blade `i = 0 … N−1`
///
/// (the paper counts blades from 1 and writes `(i − 1) Δφ`). Positive pulses
/// only, as from the nozzles of a stator. A running wave of `k` nodal
/// diameters has `Δφ = 2πk/N` ([`Self::running_wave`]).
///
/// ```
/// use stickslip::excitation::{Excitation, RampedHalfSine};
/// let f = RampedHalfSine::running_wave(1.0, 0.1, 0.5, 30, 2)?;
/// assert_eq!(f.force(0.0, 0), 0.0); // the ramp starts from zero
/// assert!(f.force(1e3, 0) >= 0.0); // pulses are positive
/// assert!((f.phase_step() - 2.0 * 2.0 * std::f64::consts::PI / 30.0).abs() < 1e-15);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct RampedHalfSine {
    amplitude: Vec<f64>,
    beta: f64,
    omega: f64,
    phase_step: f64,
    /// `(sin iΔφ, cos iΔφ)` per blade: `s_i(t)` by angle addition from one
    /// `sin`/`cos` pair of `ωt` (a function of `phase_step` and the blade
    /// count, so the derived `PartialEq` still compares the parameters).
    phase: Vec<(f64, f64)>,
}

/// A running wave of ramped half-sine pulses (eq. 13) by name, for
/// [`RampedHalfSine::from_running_wave`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunningWave {
    /// Pulse amplitude, the same on every blade.
    pub amplitude: f64,
    /// Ramp rate `β ≥ 0` of the envelope `1 − exp(−β t)` (0: no ramp).
    pub ramp_rate: f64,
    /// Excitation frequency `ω > 0`.
    pub omega: f64,
    /// Number of blades `N ≥ 1`.
    pub blades: usize,
    /// Nodal diameter `k ≤ N/2`: phase step `Δφ = 2π k / N`.
    pub nodal_diameter: usize,
}

impl RampedHalfSine {
    /// Pulses of amplitude `amplitudes[i]` on blade `i`, ramp rate `beta ≥ 0`
    /// (`0` = no ramp, full amplitude from `t = 0`), frequency `omega > 0`
    /// and phase step `phase_step` between neighbouring blades.
    pub fn new(amplitudes: Vec<f64>, beta: f64, omega: f64, phase_step: f64) -> Result<Self> {
        if amplitudes.is_empty() {
            return Err(Error::DimensionMismatch {
                what: "amplitudes",
                expected: 1,
                found: 0,
            });
        }
        for &a in &amplitudes {
            finite("amplitude", a)?;
        }
        non_negative("beta", beta)?;
        positive("omega", omega)?;
        finite("phase_step", phase_step)?;
        let phase = (0..amplitudes.len())
            .map(|i| (i as f64 * phase_step).sin_cos())
            .collect();
        Ok(Self {
            amplitude: amplitudes,
            beta,
            omega,
            phase_step,
            phase,
        })
    }

    /// Running wave of `nodal_diameter` nodal diameters on `blades` blades, all
    /// with amplitude `amplitude`: `Δφ = 2π · nodal_diameter / blades`.
    pub fn running_wave(
        amplitude: f64,
        beta: f64,
        omega: f64,
        blades: usize,
        nodal_diameter: usize,
    ) -> Result<Self> {
        if blades == 0 {
            return Err(Error::InvalidParameter {
                name: "blades",
                value: 0.0,
                reason: "a disk needs at least one blade",
            });
        }
        if nodal_diameter > blades / 2 {
            return Err(Error::InvalidParameter {
                name: "nodal_diameter",
                value: nodal_diameter as f64,
                reason: "a cyclic structure of N blades has nodal diameters 0 ..= N/2",
            });
        }
        let step = TAU * nodal_diameter as f64 / blades as f64;
        Self::new(vec![amplitude; blades], beta, omega, step)
    }

    /// The running wave of the named parameters `p`; the same as
    /// [`Self::running_wave`]`(amplitude, ramp_rate, omega, blades, nodal_diameter)`.
    ///
    /// ```
    /// use stickslip::excitation::{RampedHalfSine, RunningWave};
    /// let wave = RampedHalfSine::from_running_wave(RunningWave {
    ///     amplitude: 1.0,
    ///     ramp_rate: 0.1,
    ///     omega: 0.8,
    ///     blades: 30,
    ///     nodal_diameter: 1,
    /// })?;
    /// assert_eq!(wave, RampedHalfSine::running_wave(1.0, 0.1, 0.8, 30, 1)?);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn from_running_wave(p: RunningWave) -> Result<Self> {
        Self::running_wave(
            p.amplitude,
            p.ramp_rate,
            p.omega,
            p.blades,
            p.nodal_diameter,
        )
    }

    /// Phase shift Δφ between neighbouring blades.
    pub fn phase_step(&self) -> f64 {
        self.phase_step
    }
    /// Excitation frequency ω.
    pub fn omega(&self) -> f64 {
        self.omega
    }
    /// Number of loaded blades.
    pub fn blades(&self) -> usize {
        self.amplitude.len()
    }
}

impl RampedHalfSine {
    /// `s_i = sin(ωt + iΔφ) = sin ωt · cos iΔφ + cos ωt · sin iΔφ` (angle
    /// addition with the precomputed phases: exact to rounding, unlike a
    /// rotation recurrence); `body` must be a loaded blade.
    #[inline]
    fn pulse(&self, wt: f64, body: usize) -> f64 {
        let (sw, cw) = wt.sin_cos();
        let (sp, cp) = self.phase[body];
        sw * cp + cw * sp
    }

    /// The first pulse edge of blade `i` strictly after `t`: `s_i = 0` at
    /// `ωt + iΔφ = mπ`.
    #[inline]
    fn blade_kink(&self, i: usize, t: f64) -> f64 {
        let offset = i as f64 * self.phase_step;
        let m = ((self.omega * t + offset) / PI).floor() + 1.0;
        let tk = (m * PI - offset) / self.omega;
        if tk <= t {
            // rounding put the kink on or before t: take the one after
            ((m + 1.0) * PI - offset) / self.omega
        } else {
            tk
        }
    }

    /// The ramp `1 − e^{−βt}` of eq. 13.
    #[inline]
    fn ramp(&self, t: f64) -> f64 {
        if self.beta == 0.0 {
            1.0
        } else {
            -(-self.beta * t).exp_m1()
        }
    }
}

impl Excitation for RampedHalfSine {
    #[inline]
    fn force(&self, t: f64, body: usize) -> f64 {
        let Some(&a) = self.amplitude.get(body) else {
            return 0.0;
        };
        let s = self.pulse(self.omega * t, body);
        if s <= 0.0 {
            return 0.0;
        }
        a * self.ramp(t) * s
    }

    fn forces(&self, t: f64, first: usize, out: &mut [f64]) {
        // the ramp and one sin/cos pair of ωt per call; blade i by angle addition
        let ramp = self.ramp(t);
        let (sw, cw) = (self.omega * t).sin_cos();
        let amplitude = self.amplitude.get(first..).unwrap_or(&[]);
        let phase = self.phase.get(first..).unwrap_or(&[]);
        let (head, tail) = out.split_at_mut(amplitude.len().min(out.len()));
        let blades = amplitude.iter().zip(phase);
        for (f, (&a, &(sp, cp))) in head.iter_mut().zip(blades) {
            let s = sw * cp + cw * sp;
            *f = if s > 0.0 { a * ramp * s } else { 0.0 };
        }
        tail.fill(0.0);
    }

    fn next_kink(&self, t: f64) -> Option<f64> {
        // s_i = 0 at ω t + i Δφ = m π: the next such time for every blade.
        let mut next = f64::INFINITY;
        for i in 0..self.amplitude.len() {
            next = next.min(self.blade_kink(i, t));
        }
        next.is_finite().then_some(next)
    }

    fn next_kink_of(&self, body: usize, t: f64) -> Option<f64> {
        // unloaded bodies (beyond the blades) have no force, so no kink
        (body < self.amplitude.len()).then(|| self.blade_kink(body, t))
    }

    fn period(&self) -> Option<f64> {
        Some(TAU / self.omega)
    }

    fn bodies(&self) -> Option<usize> {
        Some(self.amplitude.len())
    }
}

/// Sum of two excitations (see [`Excitation::plus`]).
///
/// ```
/// use stickslip::excitation::{Excitation, Harmonic};
/// let sum = Harmonic::uniform(1.0, 1.0)?.plus(Harmonic::uniform(1.0, 1.0)?);
/// assert!((sum.force(1.0, 0) - 2.0 * 1f64.sin()).abs() < 1e-15);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Sum<A, B>(pub A, pub B);

impl<A: Excitation, B: Excitation> Excitation for Sum<A, B> {
    fn force(&self, t: f64, body: usize) -> f64 {
        self.0.force(t, body) + self.1.force(t, body)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        match (self.0.next_kink(t), self.1.next_kink(t)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
    fn next_kink_of(&self, body: usize, t: f64) -> Option<f64> {
        match (self.0.next_kink_of(body, t), self.1.next_kink_of(body, t)) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
    fn period(&self) -> Option<f64> {
        // periodic only where both periods are the same
        match (self.0.period(), self.1.period()) {
            (Some(a), Some(b)) if (a - b).abs() <= 1e-12 * a.max(b) => Some(a),
            _ => None,
        }
    }
    /// The parts' count if at most one knows it or they agree; the larger of
    /// two different counts otherwise (which no system can match for both).
    fn bodies(&self) -> Option<usize> {
        match (self.0.bodies(), self.1.bodies()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }
}

/// Checks that `excitation` is written for `bodies` bodies (if it knows).
pub(crate) fn check_bodies<E: Excitation + ?Sized>(excitation: &E, bodies: usize) -> Result<()> {
    match excitation.bodies() {
        Some(n) if n != bodies => Err(Error::DimensionMismatch {
            what: "excitation bodies (e.g. the blades of a running wave)",
            expected: bodies,
            found: n,
        }),
        _ => Ok(()),
    }
}

/// Any closure `Fn(t, body) -> force` as an excitation, optionally with a
/// period.
///
/// ```
/// use stickslip::excitation::{Excitation, FnExcitation};
/// let step = FnExcitation::new(|t, _body| if t > 1.0 { 1.0 } else { 0.0 });
/// assert_eq!(step.force(2.0, 0), 1.0);
/// ```
pub struct FnExcitation<F> {
    f: F,
    period: Option<f64>,
}

impl<F: Fn(f64, usize) -> f64 + Send + Sync> FnExcitation<F> {
    /// Wraps `f(t, body)`.
    pub fn new(f: F) -> Self {
        Self { f, period: None }
    }
    /// Declares the closure periodic with period `period > 0`.
    pub fn with_period(self, period: f64) -> Result<Self> {
        positive("period", period)?;
        Ok(Self {
            period: Some(period),
            ..self
        })
    }
}

impl<F> fmt::Debug for FnExcitation<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FnExcitation")
            .field("period", &self.period)
            .finish_non_exhaustive()
    }
}

impl<F: Fn(f64, usize) -> f64 + Send + Sync> Excitation for FnExcitation<F> {
    fn force(&self, t: f64, body: usize) -> f64 {
        (self.f)(t, body)
    }
    fn period(&self) -> Option<f64> {
        self.period
    }
}

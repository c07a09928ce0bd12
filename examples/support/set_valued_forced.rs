//! The friction-damped oscillator of the paper (eq. 6) with the set-valued
//! Coulomb–Stribeck law (eq. 1), `ẍ + 2Dẋ + x = N0 f(v_rel) + A sin ωt`,
//! `v_rel = −ẋ`, `D = 0.05`, `N0 = 1.5`, `A = 1`, Stribeck `f_s = 0.4`,
//! `f_d = 0.3`, `v_S = 0.1`, with the excitation frequency ω as the
//! parameter of a [`ParametricOde`]: the one definition shared by the example
//! `hybrid_column_cost` (`support::set_valued_forced`) and
//! `tests/periodic_hybrid.rs` (which includes this file).

#![allow(dead_code)]

use std::f64::consts::PI;

use nalgebra::DMatrix;
use stickslip::periodic::ParametricOde;
use stickslip::prelude::*;
use stickslip::system::{FrictionSystem, OdeJacobian, OdeSystem};
use stickslip::Result;

/// The oscillator at excitation frequency `w`.
pub fn oscillator(w: f64) -> Result<Oscillator<CoulombStribeck, Harmonic>> {
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?);
    Oscillator::new(1.0, 0.05, 1.5, law, Harmonic::uniform(1.0, w)?)
}

/// The oscillator with the excitation frequency ω as the parameter, with the
/// Coulomb–Stribeck law above or another holding-force law `L` (the same
/// `D`, `N0`, `A`).
#[derive(Debug, Clone)]
pub struct Forced<L = CoulombStribeck> {
    pub osc: Oscillator<L, Harmonic>,
    pub law: L,
    pub w: f64,
    /// Leaves out `∂h/∂ω` of the stick guard (a wrong column, for the test
    /// that the term matters).
    pub frozen_guards: bool,
}

impl Forced {
    /// At excitation frequency `w`, with the Coulomb–Stribeck law.
    pub fn new(w: f64) -> Result<Self> {
        let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?);
        Self::with_law(law, w)
    }
}

impl<L: FrictionLaw + Clone> Forced<L> {
    /// At excitation frequency `w`, with the holding-force law `law`.
    pub fn with_law(law: L, w: f64) -> Result<Self> {
        Ok(Self {
            osc: Oscillator::new(1.0, 0.05, N0, law.clone(), Harmonic::uniform(1.0, w)?)?,
            law,
            w,
            frozen_guards: false,
        })
    }
}

/// Normal load per unit mass.
const N0: f64 = 1.5;

impl<L: FrictionLaw + Clone> OdeSystem for Forced<L> {
    fn dim(&self) -> usize {
        self.osc.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.osc.rhs(t, y, dy)
    }
    fn period(&self) -> Option<f64> {
        self.osc.period()
    }
    fn guards(&self) -> usize {
        self.osc.guards()
    }
    fn guard(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        self.osc.guard(k, t, y)
    }
    fn switch_mode(&self, k: usize, t: f64, y: &mut [f64]) {
        self.osc.switch_mode(k, t, y)
    }
    fn consistent_modes(&self, t: f64, y: &mut [f64]) {
        self.osc.consistent_modes(t, y)
    }
    fn is_mode_entry(&self, i: usize) -> bool {
        self.osc.is_mode_entry(i)
    }
}

impl<L: FrictionLaw + Clone> OdeJacobian for Forced<L> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.osc.jacobian(t, y, jac)
    }
}

impl<L: FrictionLaw + Clone> ParametricOde for Forced<L> {
    fn parameter(&self) -> f64 {
        self.w
    }
    fn set_parameter(&mut self, p: f64) -> Result<()> {
        self.osc = Oscillator::new(1.0, 0.05, N0, self.law.clone(), Harmonic::uniform(1.0, p)?)?;
        self.w = p;
        Ok(())
    }
    /// `∂F/∂ω` of the field of the mode in `y`: `∂(A sin ωt)/∂ω = A t cos ωt`
    /// in the velocity row while slipping (`A = 1`); zero while sticking,
    /// where the holding force cancels the forcing (`ẍ = κ v_rel`).
    fn parameter_derivative(&self, t: f64, y: &[f64], dfdp: &mut [f64]) {
        dfdp.fill(0.0);
        if self.osc.sticking(0, t, y) != Some(true) {
            dfdp[1] = t * (self.w * t).cos();
        }
    }
    fn period_derivative(&self) -> f64 {
        -2.0 * PI / (self.w * self.w)
    }
    /// Slip guard `m v_rel ± ν`: no `ω` (the round-off margin ν left out).
    /// Stick guard `f_s − |f_hold|`, `f_hold = (κ v_rel − a_free)/N0` with
    /// `a_free = −2Dẋ − x + A sin ωt` (eq. 6): `∂f_hold/∂ω = −A t cos ωt / N0`,
    /// so `∂h/∂ω = sign(f_hold) A t cos ωt / N0` (`f_hold` has the sign of
    /// the clamped friction coefficient of the stick mode).
    fn guard_parameter_derivative(&self, _k: usize, t: f64, y: &[f64]) -> Option<f64> {
        if y[2] != 0.0 || self.frozen_guards {
            return Some(0.0);
        }
        let f = self.osc.friction_coefficient(0, t, y);
        Some(f.signum() * t * (self.w * t).cos() / N0)
    }
}

impl<L: FrictionLaw + Clone> FrictionSystem for Forced<L> {
    fn contacts(&self) -> usize {
        self.osc.contacts()
    }
    fn relative_velocity(&self, j: usize, y: &[f64]) -> f64 {
        self.osc.relative_velocity(j, y)
    }
    fn relative_displacement(&self, j: usize, y: &[f64]) -> f64 {
        self.osc.relative_displacement(j, y)
    }
    fn friction_coefficient(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        self.osc.friction_coefficient(j, t, y)
    }
    fn normal_load(&self, j: usize) -> f64 {
        self.osc.normal_load(j)
    }
    fn contact_energy(&self, j: usize, y: &[f64]) -> f64 {
        self.osc.contact_energy(j, y)
    }
    fn contact_dissipation(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        self.osc.contact_dissipation(j, t, y)
    }
    fn mechanical_energy(&self, y: &[f64]) -> f64 {
        self.osc.mechanical_energy(y)
    }
    fn input_power(&self, t: f64, y: &[f64]) -> f64 {
        self.osc.input_power(t, y)
    }
    fn viscous_power(&self, y: &[f64]) -> f64 {
        self.osc.viscous_power(y)
    }
    fn sticking(&self, j: usize, t: f64, y: &[f64]) -> Option<bool> {
        self.osc.sticking(j, t, y)
    }
}

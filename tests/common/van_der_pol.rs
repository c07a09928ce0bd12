//! Van der Pol's oscillator at `μ = 1000` with Hairer's reference solution,
//! shared by the stiff-integrator tests that declare
//! `#[path = "common/van_der_pol.rs"] mod van_der_pol;`.

#![allow(dead_code)]

use nalgebra::DMatrix;
use stickslip::prelude::*;

/// Stiffness parameter `μ`.
pub const MU: f64 = 1000.0;

/// `x'' − μ (1 − x²) x' + x = 0` as `y = (x, x')`, `y(0) = (2, 0)` in the
/// references below (Hairer's test-set scaling of the time only).
pub struct VanDerPol;

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = MU * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
}

impl OdeJacobian for VanDerPol {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -2.0 * MU * y[0] * y[1] - 1.0;
        jac[(1, 1)] = MU * (1.0 - y[0] * y[0]);
    }
}

/// Hairer's VDPOL reference solution (test set "vdpol", ε = 1e−6,
/// y(0) = (2, 0), values at τ = 1, 2, 3 of `res_exact_pic`,
/// <http://www.unige.ch/~hairer/testset/stiff/vdpol/>). With t = μτ and
/// ε = 1/μ² it is this problem at t = 1000, 2000, 3000, with Hairer's second
/// component `dy1/dτ = μ y2`.
pub const HAIRER_REFERENCE: [(f64, [f64; 2]); 3] = [
    (1000.0, [-0.186364625480813e1, 0.753543086543546e0 / MU]),
    (2000.0, [0.1706167732170456e1, -0.8928097010248257e0 / MU]),
    (3000.0, [-0.1510606936744095e1, 0.1178380000730945e1 / MU]),
];

/// Integrates from `y(0) = (2, 0)`, stopping exactly on the times of
/// `reference`; returns the states there.
pub fn states_at(
    r: &mut dyn Integrator<VanDerPol>,
    reference: &[(f64, [f64; 2])],
) -> Vec<[f64; 2]> {
    r.init(&VanDerPol, 0.0, &[2.0, 0.0], reference[0].0)
        .unwrap();
    let mut states = Vec::new();
    for &(t_stop, _) in reference {
        if r.t() > 0.0 {
            r.set_stop_time(t_stop).unwrap();
        }
        while r.t() < t_stop {
            r.step(&VanDerPol).unwrap();
        }
        assert_eq!(r.t(), t_stop);
        states.push([r.state()[0], r.state()[1]]);
    }
    states
}

/// Error of `y` relative to each component of `lit` (`y2 ~ 1e-3` on the slow
/// branches).
pub fn relative_errors(y: &[f64; 2], lit: &[f64; 2]) -> [f64; 2] {
    [
        ((y[0] - lit[0]) / lit[0]).abs(),
        ((y[1] - lit[1]) / lit[1]).abs(),
    ]
}

//! Test helpers shared by the test files that declare `mod common;`: the
//! periodic-orbit systems and the harmonic-balance Jacobian check.
//!
//! The Duffing oscillator is defined once, in `examples/support/duffing.rs`
//! (shared with the example `shooting_duffing`).

#![allow(dead_code)]

#[path = "../../examples/support/duffing.rs"]
mod duffing_system;
// Each test file uses a part of it.
#[allow(unused_imports)]
pub use duffing_system::{duffing, Duffing};

use nalgebra::DMatrix;
use stickslip::hb::HarmonicBalance;
use stickslip::prelude::*;

/// Central differences (step `step`) of the harmonic-balance residual in X and
/// Ω against the analytic Jacobian `[∂R/∂X, ∂R/∂Ω]`: every entry within
/// `tol · max(max|J|, 1)` (shared by `tests/hb.rs` and `tests/hb_dlft.rs`).
pub fn check_hb_jacobian<L: FrictionLaw, E: Excitation>(
    hb: &mut HarmonicBalance<L, E>,
    x: &[f64],
    omega: f64,
    step: f64,
    tol: f64,
) {
    let nu = hb.unknowns();
    let mut fx = DMatrix::zeros(nu, nu);
    let mut fp = vec![0.0; nu];
    hb.jacobian(x, omega, &mut fx, &mut fp).unwrap();
    let (mut rp, mut rm) = (vec![0.0; nu], vec![0.0; nu]);
    let scale = fx.amax().max(1.0);
    for k in 0..=nu {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        let (mut op, mut om) = (omega, omega);
        if k < nu {
            xp[k] += step;
            xm[k] -= step;
        } else {
            op += step;
            om -= step;
        }
        hb.residual(&xp, op, &mut rp).unwrap();
        hb.residual(&xm, om, &mut rm).unwrap();
        for i in 0..nu {
            let fd = (rp[i] - rm[i]) / (2.0 * step);
            let an = if k < nu { fx[(i, k)] } else { fp[i] };
            assert!(
                (fd - an).abs() <= tol * scale,
                "entry ({i}, {k}): finite difference {fd}, analytic {an}"
            );
        }
    }
}

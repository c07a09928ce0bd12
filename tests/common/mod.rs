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

/// The LuGre chain of the periodic-orbit tests: `n` blades in a ring, the
/// Stribeck curve (0.4, 0.3, 0.05, 2.0) with σ0 = 1e4, σ1 = 100, a running
/// half-sine wave of amplitude 0.5 at ω = 0.8 (1 ND), damping 0.02, normal
/// load 0.3, coupling 0.1; with its forcing period `2π/ω`.
pub fn lugre_chain(n: usize) -> stickslip::Result<(Chain<LuGre, RampedHalfSine>, f64)> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 1e4, 100.0, 0.0)?;
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, n, 1)?;
    let params = ChainParams {
        damping: 0.02,
        normal_load: 0.3,
        coupling: 0.1,
    };
    Ok((
        Chain::cyclic(n, law, wave, params)?,
        2.0 * std::f64::consts::PI / omega,
    ))
}

//! The variational columns solved with each RODAS4 step's factorisation
//! ([`Rodas4Variational`]) against independent oracles:
//!
//! * the damped linear oscillator: multipliers `exp((−ζ ± i√(1−ζ²)) T)` to 1e-10;
//! * the Duffing oscillator: the monodromy and the parameter sensitivity of
//!   an accurate explicit (Dopri5, rtol 1e-12) variational integration, and
//!   the two folds of the issue located by continuation;
//! * internal numerical differentiation: with a fixed (coarse) step the
//!   columns are the derivative of the discrete RODAS4 map, checked by central
//!   differences of that map;
//! * a 6-blade cyclic chain (block-tridiagonal Jacobian): the Dopri5
//!   monodromy, and the same result through the dense linear solver.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use stickslip::continuation::{continue_branch, ContinuationSettings, StopReason};
use stickslip::integrate::{
    solve, Dopri5, LinearSolver, Output, Rodas4, SolveOptions, Stepper, Tolerances,
};
use stickslip::periodic::{monodromy, shoot, OrbitFamily, Rodas4Variational, ShootingOptions};
use stickslip::prelude::*;
use stickslip::system::ChainParams;
use stickslip::Result;

mod common;
use common::{duffing, Duffing};

fn rodas(rtol: f64) -> Result<Rodas4Variational> {
    Ok(Rodas4Variational::new(Rodas4::new(Tolerances::new(
        rtol,
        rtol * 1e-2,
    )?)))
}

fn dopri(rtol: f64) -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(rtol, rtol * 1e-2)?))
}

#[test]
fn linear_oscillator_multipliers_closed_form() -> Result<()> {
    let (zeta, omega) = (0.1, 1.3);
    let sys = Duffing {
        c: 2.0 * zeta,
        kappa: 0.0,
        force: 1.0,
        omega,
    };
    let orbit = shoot(
        &sys,
        &mut rodas(1e-12)?,
        &[0.0, 0.0],
        &ShootingOptions::new().tolerance(1e-11)?,
    )?;
    let x = Complex::new(1.0, 0.0) / Complex::new(1.0 - omega * omega, 2.0 * zeta * omega);
    assert!((orbit.y0[0] - x.re).abs() < 1e-9, "{}", orbit.y0[0] - x.re);
    let t = 2.0 * PI / omega;
    let wd = (1.0 - zeta * zeta).sqrt();
    for ex in [
        Complex::new(-zeta * t, wd * t).exp(),
        Complex::new(-zeta * t, -wd * t).exp(),
    ] {
        let d = orbit
            .floquet
            .multipliers
            .iter()
            .map(|m| (m - ex).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-10, "exact {ex}: distance {d:e}");
    }
    Ok(())
}

#[test]
fn duffing_monodromy_and_sensitivity_match_dopri5() -> Result<()> {
    let w = 1.2;
    let sys = duffing(w);
    let t = 2.0 * PI / w;
    let y0 = [1.5, -0.7];
    let reference = monodromy(&sys, &mut dopri(1e-12)?, 0.0, &y0, t)?;
    let mut r = rodas(1e-9)?;
    let fd = monodromy(&sys, &mut r, 0.0, &y0, t)?;
    let err = (&fd.monodromy - &reference.monodromy).norm() / reference.monodromy.norm();
    assert!(err < 1e-6, "relative monodromy error {err:e}");
    assert!(err > 0.0);
    // the columns following the state's steps alone: the same to 1e-5
    let mut free = rodas(1e-9)?.without_column_error_test();
    let fs = monodromy(&sys, &mut free, 0.0, &y0, t)?;
    let es = (&fs.monodromy - &reference.monodromy).norm() / reference.monodromy.norm();
    eprintln!(
        "errors {err:e} ({} steps), state steps only {es:e} ({} steps)",
        Stepper::stats(&r).accepted,
        Stepper::stats(&free).accepted
    );
    assert!(es < 1e-5, "state steps only: {es:e}");
    // the parameter column through OrbitFamily: F_p against Dopri5's
    use stickslip::continuation::ContinuationProblem;
    let (mut fx_a, mut fx_b) = (DMatrix::zeros(2, 2), DMatrix::zeros(2, 2));
    let (mut fp_a, mut fp_b) = ([0.0; 2], [0.0; 2]);
    OrbitFamily::new(duffing(w), rodas(1e-10)?, 1, 0.0)?.jacobian(&y0, w, &mut fx_a, &mut fp_a)?;
    OrbitFamily::new(duffing(w), dopri(1e-12)?, 1, 0.0)?.jacobian(&y0, w, &mut fx_b, &mut fp_b)?;
    for i in 0..2 {
        assert!(
            (fp_a[i] - fp_b[i]).abs() < 1e-6 * (1.0 + fp_b[i].abs()),
            "F_p[{i}] = {} vs {}",
            fp_a[i],
            fp_b[i]
        );
    }
    assert!((&fx_a - &fx_b).norm() < 1e-6 * (1.0 + fx_b.norm()));
    Ok(())
}

/// With a fixed coarse step the columns are the exact derivative of the
/// discrete RODAS4 map (Bock's internal numerical differentiation), not of
/// the flow: central differences of that map agree to ~1e-7 while the
/// monodromy of the flow differs by far more.
#[test]
fn fixed_step_columns_are_the_derivative_of_the_discrete_map() -> Result<()> {
    let w = 1.2;
    let sys = duffing(w);
    let t = 2.0 * PI / w;
    let y0 = [1.5, -0.7];
    let h = t / 24.0;
    let mut r = Rodas4Variational::new(Rodas4::fixed_step(h)?);
    let fd = monodromy(&sys, &mut r, 0.0, &y0, t)?;
    let map = |y: [f64; 2]| -> Result<Vec<f64>> {
        let tr = solve(
            &sys,
            &mut Rodas4::fixed_step(h)?,
            &y,
            (0.0, t),
            &SolveOptions::new(Output::Final),
        )?;
        Ok(tr.last_state().map(<[f64]>::to_vec).unwrap_or_default())
    };
    // central differences of width 2e-4: truncation ~1e-7, and above the
    // map's round-off noise (its forward difference for ∂F/∂t of width
    // √u·√t amplifies the rounding of F to ~1e-10 per period)
    let d = 2e-4;
    let mut discrete = DMatrix::zeros(2, 2);
    for j in 0..2 {
        let (mut p, mut m) = (y0, y0);
        p[j] += d;
        m[j] -= d;
        let (yp, ym) = (map(p)?, map(m)?);
        for i in 0..2 {
            discrete[(i, j)] = (yp[i] - ym[i]) / (2.0 * d);
        }
    }
    let e_discrete = (&fd.monodromy - &discrete).norm() / discrete.norm();
    let flow = monodromy(&sys, &mut dopri(1e-12)?, 0.0, &y0, t)?;
    let e_flow = (&fd.monodromy - &flow.monodromy).norm() / discrete.norm();
    eprintln!("vs the discrete map {e_discrete:e}, vs the flow {e_flow:e}");
    assert!(e_discrete < 5e-7, "vs the discrete map: {e_discrete:e}");
    assert!(e_flow > 1e2 * e_discrete, "vs the flow: {e_flow:e}");
    Ok(())
}

#[test]
fn duffing_folds_by_continuation_with_rodas4() -> Result<()> {
    let w0 = 0.9;
    let mut family = OrbitFamily::new(duffing(w0), rodas(1e-10)?, 1, 0.0)?;
    let lin = Complex::new(0.18, 0.0) / Complex::new(1.0 - w0 * w0, 0.05 * w0);
    let settings = ContinuationSettings::new((0.9, 1.4), 0.05)?
        .step_bounds(1e-6, 0.2)?
        .tolerance(1e-9)?
        .step_tolerance(1e-7)?
        .max_points(300);
    let branch = continue_branch(&mut family, &[lin.re, -w0 * lin.im], w0, &settings)?;
    assert_eq!(branch.stop, StopReason::ParameterBound);
    let folds: Vec<_> = branch.folds().collect();
    assert_eq!(folds.len(), 2, "{:?}", branch.special);
    for (f, w) in folds.iter().zip([1.269602, 1.115700]) {
        assert!((f.p - w).abs() < 1e-5, "fold at Ω = {}, expected {w}", f.p);
    }
    Ok(())
}

#[test]
fn chain_monodromy_block_and_dense_match_dopri5() -> Result<()> {
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, 6, 1)?;
    let params = ChainParams {
        damping: 0.05,
        normal_load: 0.3,
        coupling: 0.1,
    };
    let chain = Chain::cyclic(6, law, wave, params)?;
    let t = 2.0 * PI / omega;
    let t0 = 0.3;
    let warm = solve(
        &chain,
        &mut dopri(1e-8)?,
        &chain.rest_state(),
        (t0, t0 + 20.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = warm.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    let reference = monodromy(&chain, &mut dopri(1e-11)?, t0, &y0, t)?;
    let mut block = rodas(1e-9)?;
    let a = monodromy(&chain, &mut block, t0, &y0, t)?;
    assert!(block.rodas().uses_block_solver());
    let mut dense = Rodas4Variational::new(
        Rodas4::new(Tolerances::new(1e-9, 1e-11)?).with_linear_solver(LinearSolver::Dense),
    );
    let b = monodromy(&chain, &mut dense, t0, &y0, t)?;
    let scale = reference.monodromy.norm();
    let ea = (&a.monodromy - &reference.monodromy).norm() / scale;
    assert!(ea < 1e-6, "block: {ea:e}");
    let eab = (&a.monodromy - &b.monodromy).norm() / scale;
    assert!(eab < 1e-10, "block vs dense solver: {eab:e}");
    Ok(())
}

/// LuGre chain (σ₀ = 10⁴, stiff; the Jacobian jumps with `|v|` at zero
/// relative velocity): the monodromy with the columns' error test, both
/// weightings, against Dopri5 on the full variational system at rtol 1e-11.
#[test]
fn lugre_chain_monodromy_column_weightings_match_dopri5() -> Result<()> {
    use stickslip::periodic::ColumnWeighting;
    let (chain, t) = common::lugre_chain(3)?;
    let t0 = 0.3;
    let warm = solve(
        &chain,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
        &chain.rest_state(),
        (t0, t0 + 20.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = warm.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    let reference = monodromy(&chain, &mut dopri(1e-11)?, t0, &y0, t)?.monodromy;
    let scale = reference.norm();
    let mut errors = vec![];
    for w in [ColumnWeighting::ColumnNorm, ColumnWeighting::Entrywise] {
        let mut r = rodas(1e-8)?.with_column_weighting(w);
        let m = monodromy(&chain, &mut r, t0, &y0, t)?.monodromy;
        errors.push((
            (&m - &reference).norm() / scale,
            Stepper::stats(&r).accepted,
        ));
    }
    // kink stepping (steps landed just past every v_rel = 0 crossing): at
    // least as accurate as the straddling steps at the same tolerance
    let mut kinks = vec![];
    for w in [ColumnWeighting::ColumnNorm, ColumnWeighting::Entrywise] {
        let mut r = rodas(1e-8)?.with_column_weighting(w).with_kink_stepping();
        let m = monodromy(&chain, &mut r, t0, &y0, t)?.monodromy;
        kinks.push((
            (&m - &reference).norm() / scale,
            Stepper::stats(&r).accepted,
            r.kink_landing_counts().fallbacks,
        ));
    }
    let mut s = rodas(1e-8)?.without_column_error_test();
    let ms = monodromy(&chain, &mut s, t0, &y0, t)?.monodromy;
    let es = (&ms - &reference).norm() / scale;
    eprintln!(
        "LuGre N = 3: (deviation, steps) column norm / entrywise {errors:?}, state steps {es:e}; \
         kink stepping (deviation, steps, fallbacks) {kinks:?}"
    );
    for (e, _) in &errors {
        assert!(*e < 1e-6, "{errors:?}");
    }
    for ((e, _, fallbacks), (e_straddling, _)) in kinks.iter().zip(&errors) {
        assert!(*e < 1e-6 && e <= e_straddling, "{kinks:?} {errors:?}");
        assert_eq!(*fallbacks, 0, "{kinks:?}");
    }
    Ok(())
}

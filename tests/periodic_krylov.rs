//! Matrix-free shooting (`periodic::shoot_krylov`, Newton–Krylov with GMRES)
//! and the leading Floquet multipliers by Arnoldi
//! (`periodic::leading_multipliers`) against independent oracles:
//!
//! * the damped linear oscillator: the steady amplitude `1/(1 − Ω² + 2iζΩ)`
//!   and the multipliers `exp((−ζ ± i√(1−ζ²)) T)` (closed form);
//! * the 30-blade cyclic arctangent chain: the orbit of the full-monodromy
//!   shooting (`periodic::shoot`, 60 variational columns) to 1e-8, and the
//!   leading multipliers of its full monodromy (Schur form) to 1e-6;
//! * bad input: hybrid systems, no period, a budget too small, a NaN Jacobian.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use stickslip::integrate::{solve, Dopri5, Output, Rodas4, SolveOptions, Tolerances};
use stickslip::periodic::{
    leading_multipliers, shoot, shoot_krylov, wavenumber, ArnoldiOptions, KrylovOptions,
    Rodas4Variational, ShootingOptions, TangentProduct,
};
use stickslip::prelude::*;
use stickslip::system::{ChainParams, OdeJacobian, OdeSystem};
use stickslip::{Error, Result};

mod common;
use common::Duffing;

fn dopri(rtol: f64) -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(rtol, rtol * 1e-2)?))
}

#[test]
fn linear_oscillator_closed_form() -> Result<()> {
    let (zeta, omega) = (0.1, 1.3);
    let sys = Duffing {
        c: 2.0 * zeta,
        kappa: 0.0,
        force: 1.0,
        omega,
    };
    let x = Complex::new(1.0, 0.0) / Complex::new(1.0 - omega * omega, 2.0 * zeta * omega);
    let shooting = ShootingOptions::new().tolerance(1e-11)?;
    // the Eisenstat–Walker forcing term: loose first steps (η₀ = 0.9)
    let ew = shoot_krylov(
        &sys,
        &mut dopri(1e-12)?,
        &[0.0, 0.0],
        &shooting,
        &KrylovOptions::new().eisenstat_walker(0.9, 0.9)?,
    )?;
    // x(t) = Re(X e^{iΩt}): x(0) = Re X, x'(0) = −Ω Im X
    assert!((ew.y0[0] - x.re).abs() < 1e-9, "{}", ew.y0[0] - x.re);
    assert!((ew.y0[1] + omega * x.im).abs() < 1e-9);
    assert!(ew.forcing_terms[0] == 0.9 && ew.iterations > 1, "{ew:?}");
    // a fixed tight forcing term on a linear system: one Newton step, GMRES
    // exact in 2 iterations
    let orbit = shoot_krylov(
        &sys,
        &mut dopri(1e-12)?,
        &[0.0, 0.0],
        &shooting,
        &KrylovOptions::new().linear_tolerance(1e-10)?,
    )?;
    assert!((orbit.y0[0] - x.re).abs() < 1e-9, "{}", orbit.y0[0] - x.re);
    assert!((orbit.y0[1] + omega * x.im).abs() < 1e-9);
    assert!(orbit.iterations <= 2, "{orbit:?}");
    assert!(orbit.linear_iterations.iter().all(|&k| k <= 2));
    let t = 2.0 * PI / omega;
    let lead = leading_multipliers(
        &sys,
        &mut dopri(1e-12)?,
        0.0,
        &orbit.y0,
        t,
        &ArnoldiOptions::new().count(2)?,
    )?;
    assert_eq!(lead.krylov_dim, 2);
    let wd = (1.0 - zeta * zeta).sqrt();
    for ex in [
        Complex::new(-zeta * t, wd * t).exp(),
        Complex::new(-zeta * t, -wd * t).exp(),
    ] {
        let d = lead
            .multipliers
            .iter()
            .map(|m| (m - ex).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-10, "multiplier {ex} missed by {d:e}");
    }
    Ok(())
}

/// The 30-blade cyclic chain with the arctangent law under a 1-ND running wave
/// (as `examples/periodic_cost.rs`), and a state near its orbit.
fn chain30() -> Result<(impl OdeJacobian, Vec<f64>, f64, f64)> {
    let n = 30;
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, n, 1)?;
    let params = ChainParams {
        damping: 0.05,
        normal_load: 0.3,
        coupling: 0.1,
    };
    let chain = Chain::cyclic(n, law, wave, params)?;
    let t = 2.0 * PI / omega;
    let t0 = 0.3;
    let warm = solve(
        &chain,
        &mut dopri(1e-8)?,
        &chain.rest_state(),
        (t0, t0 + 15.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = warm.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    Ok((chain, y0, t0, t))
}

#[test]
fn chain30_orbit_and_leading_multipliers_match_full_monodromy() -> Result<()> {
    let (chain, guess, t0, t) = chain30()?;
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-11)?
        .period(t)?;
    let full = shoot(&chain, &mut dopri(1e-11)?, &guess, &opts)?;
    let kry = shoot_krylov(
        &chain,
        &mut dopri(1e-11)?,
        &guess,
        &opts,
        &KrylovOptions::new(),
    )?;
    let dy = full
        .y0
        .iter()
        .zip(&kry.y0)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "orbit |Δy|∞ = {dy:e}; Newton {} (full {}), GMRES iterations {:?}, products {}",
        kry.iterations, full.iterations, kry.linear_iterations, kry.products
    );
    assert!(dy < 1e-8, "orbits differ by {dy:e}");
    let count = 6;
    let lead = leading_multipliers(
        &chain,
        &mut dopri(1e-11)?,
        t0,
        &kry.y0,
        t,
        &ArnoldiOptions::new().count(count)?.max_dim(60)?,
    )?;
    let exact = &full.floquet.multipliers;
    eprintln!(
        "Arnoldi: dimension {}, Ritz {:?}, residuals {:?}; exact leading {:?}",
        lead.krylov_dim,
        lead.multipliers,
        lead.residuals,
        &exact[..count]
    );
    // the largest modulus, and every Ritz value against the nearest exact multiplier
    assert!(
        (lead.multipliers[0].norm() - exact[0].norm()).abs() < 1e-6,
        "{} vs {}",
        lead.multipliers[0],
        exact[0]
    );
    for m in &lead.multipliers {
        let d = exact
            .iter()
            .map(|e| (m - e).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-6, "Ritz value {m} is {d:e} from every multiplier");
    }
    // central differences for J w: the same orbit and multipliers
    let cd = TangentProduct::CentralDifference;
    let kcd = shoot_krylov(
        &chain,
        &mut dopri(1e-11)?,
        &guess,
        &opts,
        &KrylovOptions::new().product(cd),
    )?;
    let dcd = full
        .y0
        .iter()
        .zip(&kcd.y0)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(dcd < 1e-8, "central differences: orbits differ by {dcd:e}");
    let lcd = leading_multipliers(
        &chain,
        &mut dopri(1e-11)?,
        t0,
        &kry.y0,
        t,
        &ArnoldiOptions::new().count(count)?.max_dim(60)?.product(cd),
    )?;
    for m in &lcd.multipliers {
        let d = exact
            .iter()
            .map(|e| (m - e).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-6, "central differences: Ritz value {m} is {d:e} off");
    }
    // the Ritz vector's wavenumber is that of the full eigenvector
    let v_full = stickslip::periodic::eigenvector(&full.monodromy, lead.multipliers[0])?;
    assert_eq!(
        wavenumber(&lead.vectors[0], 30, 2)?,
        wavenumber(&v_full, 30, 2)?
    );
    Ok(())
}

/// The stiff path: Newton–Krylov shooting and Arnoldi on an `n`-blade LuGre
/// chain (σ₀ = 10⁴, 3n states; an explicit integrator is held at its
/// stability limit), every product `M v` one tangent solve through
/// `Rodas4Variational` (the direction through each RODAS4 step with the
/// step's factorisation), against the full-monodromy shooting with the same
/// integrator (3n columns, Schur eigenvalues of the monodromy): orbit and the
/// `count` leading multipliers to `bound`.
fn lugre_krylov_with_rodas4_matches_full_monodromy(
    n: usize,
    count: usize,
    bound: f64,
    ew_same_orbit: bool,
) -> Result<()> {
    let (chain, t) = common::lugre_chain(n)?;
    assert_eq!(chain.dim(), 3 * n);
    let t0 = 0.3;
    let warm = solve(
        &chain,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
        &chain.rest_state(),
        (t0, t0 + 60.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let guess = warm.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    let tol = Tolerances::new(LUGRE_RTOL, LUGRE_RTOL * 1e-2)?;
    let rv = || Rodas4Variational::new(Rodas4::new(tol));
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-9)?
        .period(t)?;
    let full = shoot(&chain, &mut rv(), &guess, &opts)?;
    // the orbits of two shootings that stopped at residuals r₁, r₂ differ by
    // δy ≈ (M − I)⁻¹ (R₁ − R₂): |δy|∞ ≤ ‖(M − I)⁻¹‖∞ (r₁ + r₂), with M the
    // full monodromy (the independent method), plus the integration noise
    let n_state = chain.dim();
    let m_minus_i = &full.monodromy - DMatrix::<f64>::identity(n_state, n_state);
    let inv = m_minus_i.try_inverse().ok_or(Error::SingularJacobian {
        what: "M - I of the full shooting",
        parameter: f64::NAN,
    })?;
    let inv_norm = (0..n_state)
        .map(|i| inv.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0f64, f64::max);
    let r_full = full.history.last().copied().unwrap_or(f64::NAN);
    // the fixed η = 1e-6 (default) and the Eisenstat–Walker forcing term
    let kry = shoot_krylov(&chain, &mut rv(), &guess, &opts, &KrylovOptions::new())?;
    let ew = shoot_krylov(
        &chain,
        &mut rv(),
        &guess,
        &opts,
        &KrylovOptions::new().eisenstat_walker(0.9, 0.9)?,
    )?;
    let noise = 10.0 * LUGRE_RTOL;
    for (name, k) in [("fixed", &kry), ("Eisenstat-Walker", &ew)] {
        if name == "Eisenstat-Walker" && !ew_same_orbit {
            // from the 30-blade guess it ends on another periodic orbit
            let r_k = k.history.last().copied().unwrap_or(f64::NAN);
            assert!(
                r_k <= 1e-9 * inf_norm_of(&k.y0).max(1.0),
                "{name}: residual {r_k:e}"
            );
            continue;
        }
        let dy = full
            .y0
            .iter()
            .zip(&k.y0)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let r_k = k.history.last().copied().unwrap_or(f64::NAN);
        let allowed = inv_norm * (r_k + r_full) + noise;
        eprintln!(
            "LuGre {name}: orbit |Δy|∞ = {dy:e} (allowed {allowed:e}, ‖(M−I)⁻¹‖∞ = {inv_norm:.3}); \
             Newton {} (full {}), GMRES {:?}, η {:?}, products {}",
            k.iterations, full.iterations, k.linear_iterations, k.forcing_terms, k.products
        );
        assert!(dy < allowed, "{name}: orbits differ by {dy:e}");
    }
    // the forcing term starts loose (η_max = 0.9) and the inexact steps take
    // fewer GMRES products in total than η = 1e-6 at every step
    assert_eq!(ew.forcing_terms.first(), Some(&0.9));
    let gmres = |k: &stickslip::periodic::KrylovOrbit| k.linear_iterations.iter().sum::<usize>();
    assert!(
        gmres(&ew) <= gmres(&kry),
        "Eisenstat-Walker {} GMRES products, fixed {}",
        gmres(&ew),
        gmres(&kry)
    );
    let lead = leading_multipliers(
        &chain,
        &mut rv(),
        t0,
        &kry.y0,
        t,
        &ArnoldiOptions::new().count(count)?.max_dim(120)?,
    )?;
    let exact = &full.floquet.multipliers;
    eprintln!(
        "LuGre Arnoldi: dimension {}, Ritz {:?}; exact leading {:?}",
        lead.krylov_dim,
        lead.multipliers,
        &exact[..count]
    );
    let mut worst = 0.0f64;
    for m in &lead.multipliers {
        let d = exact
            .iter()
            .map(|e| (m - e).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    eprintln!("LuGre: worst Ritz value vs nearest Schur eigenvalue {worst:e}");
    assert!(worst < bound, "Ritz values {worst:e} from the multipliers");
    assert!((lead.multipliers[0].norm() - exact[0].norm()).abs() < bound);
    Ok(())
}

/// Six blades (18 states), the two leading multipliers.
#[test]
fn lugre_chain6_krylov_with_rodas4_matches_full_monodromy() -> Result<()> {
    lugre_krylov_with_rodas4_matches_full_monodromy(6, 2, 1e-9, true)
}

/// The 30-blade chain of the issue (90 states), six leading multipliers. Not
/// run by default: `periodic_cost --krylov --law lugre --n 30` (the same
/// settings) took 1645 s for the full shooting and 789 s for the Newton–Krylov
/// orbit on the loaded 2-core machine, and measured 5.4e-10 (orbit) and 5.8e-8
/// (multipliers, leading |μ| = 4.1): the bound is 1e-7. With `--forcing ew`
/// the Eisenstat–Walker iteration ended on another periodic orbit (5.9e-2
/// from the full shooting's, leading |μ| = 4.112): only its residual is checked.
#[test]
#[ignore = "long: about 45 min wall (periodic_cost --krylov --law lugre --n 30)"]
fn lugre_chain30_krylov_with_rodas4_matches_full_monodromy() -> Result<()> {
    lugre_krylov_with_rodas4_matches_full_monodromy(30, 6, 1e-7, false)
}

fn inf_norm_of(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Tolerance of the LuGre comparison (rtol; atol 100× smaller).
const LUGRE_RTOL: f64 = 1e-10;

/// Oscillator with a NaN Jacobian: the products are non-finite.
struct NanJacobian(Duffing);
impl OdeSystem for NanJacobian {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
}
impl OdeJacobian for NanJacobian {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac.fill(f64::NAN);
    }
}

/// The linear oscillator without a period.
struct NoPeriod;
impl OdeSystem for NoPeriod {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = t.cos() - 0.2 * y[1] - y[0];
    }
}
impl OdeJacobian for NoPeriod {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
    }
}

#[test]
fn bad_input_gives_clear_errors() -> Result<()> {
    let duffing = Duffing {
        c: 0.05,
        kappa: 0.1,
        force: 0.18,
        omega: 1.2,
    };
    let k = KrylovOptions::new();
    // no period
    let e = shoot_krylov(
        &NoPeriod,
        &mut dopri(1e-8)?,
        &[0.0, 0.0],
        &ShootingOptions::new(),
        &k,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::Unsupported { .. }), "{e}");
    // wrong length
    let e = shoot_krylov(
        &duffing,
        &mut dopri(1e-8)?,
        &[0.0],
        &ShootingOptions::new(),
        &k,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::DimensionMismatch { .. }), "{e}");
    // a budget of one product: the residual only, then no convergence with the history
    let e = shoot_krylov(
        &duffing,
        &mut dopri(1e-8)?,
        &[3.0, 0.0],
        &ShootingOptions::new(),
        &KrylovOptions::new().max_products(1)?,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::NoConvergence { .. }), "{e}");
    assert_eq!(e.history.len(), 1);
    // NaN Jacobian: the tangent solve fails, no NaN multiplier comes out
    let nan = NanJacobian(Duffing { ..duffing });
    let e = shoot_krylov(
        &nan,
        &mut dopri(1e-8)?,
        &[3.0, 0.0],
        &ShootingOptions::new(),
        &k,
    );
    assert!(e.is_err());
    let t = 2.0 * PI / 1.2;
    let e = leading_multipliers(
        &nan,
        &mut dopri(1e-8)?,
        0.0,
        &[1.0, 0.0],
        t,
        &ArnoldiOptions::new().count(2)?,
    );
    assert!(e.is_err());
    // a hybrid system (mode guards) is refused
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?);
    let osc = Oscillator::new(1.0, 0.05, 1.5, law, Harmonic::uniform(1.0, 0.5)?)?;
    let y = vec![0.0; osc.dim()];
    let e = leading_multipliers(&osc, &mut dopri(1e-8)?, 0.0, &y, t, &ArnoldiOptions::new())
        .unwrap_err();
    assert!(matches!(e, Error::Unsupported { .. }), "{e}");
    // span and options
    assert!(leading_multipliers(
        &duffing,
        &mut dopri(1e-8)?,
        0.0,
        &[0.0, 0.0],
        -1.0,
        &ArnoldiOptions::new()
    )
    .is_err());
    assert!(KrylovOptions::new().restart(100_000).is_err());
    assert!(KrylovOptions::new().eisenstat_walker(0.0, 0.5).is_err());
    assert!(KrylovOptions::new()
        .eisenstat_walker(0.9, f64::NAN)
        .is_err());
    assert!(KrylovOptions::new().eisenstat_walker(1.5, 0.5).is_err());
    assert!(ArnoldiOptions::new().tolerance(f64::NAN).is_err());
    Ok(())
}

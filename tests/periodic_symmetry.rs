//! Reduced (symmetric) shooting of discrete rotating waves against full
//! shooting over the whole period.
//!
//! Oracle: on a tuned 6-blade cyclic chain with smooth (arctangent) friction
//! under a `k`-ND running wave of half-sine pulses, the rotating wave found by
//! shooting over `τ = gT/N` only must be the period-1 orbit that full shooting
//! (`periodic::shoot`, residual `y(T) − y(0)`, an independent computation over
//! the whole period) finds, and the reduced multipliers raised to `N/g` must
//! be the eigenvalues of the full monodromy matrix (`1e-8`). The symmetry
//! itself is checked on the full orbit: `y(t₀ + τ) = P^s y(t₀)`.

use std::f64::consts::PI;

use nalgebra::Complex;
use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
use stickslip::periodic::{shoot, shoot_rotating_wave, RotatingWave, ShootingOptions};
use stickslip::prelude::*;
use stickslip::system::{ChainParams, OdeSystem};
use stickslip::{Error, Result};

const N: usize = 6;

fn ring(k: usize) -> Result<Chain<Arctangent, RampedHalfSine>> {
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, 0.8, N, k)?;
    let params = ChainParams {
        damping: 0.02,
        normal_load: 0.3,
        coupling: 0.1,
    };
    Chain::cyclic(N, law, wave, params)
}

fn dopri() -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(1e-12, 1e-14)?))
}

/// A rough guess: 15 periods from rest, started at `t0`.
fn warm_guess(chain: &Chain<Arctangent, RampedHalfSine>, t0: f64, t: f64) -> Result<Vec<f64>> {
    let warm = solve(
        chain,
        &mut Dopri5::new(Tolerances::new(1e-8, 1e-10)?),
        &chain.rest_state(),
        (t0, t0 + 15.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    Ok(warm
        .last_state()
        .ok_or(Error::NonFinite { t: t0 })?
        .to_vec())
}

fn check(k: usize) -> Result<()> {
    let chain = ring(k)?;
    let t = chain.period().ok_or(Error::NonFinite { t: 0.0 })?;
    let t0 = 0.3;
    let guess = warm_guess(&chain, t0, t)?;
    let wave = RotatingWave::new(N, 2, k)?;
    let opts = ShootingOptions::new().tolerance(1e-12)?.start_time(t0)?;
    let red = shoot_rotating_wave(&chain, &mut dopri()?, &guess, &wave, &opts)?;
    assert!(red.periodic_defect < 1e-10, "{}", red.periodic_defect);
    let full = shoot(&chain, &mut dopri()?, &guess, &opts)?;
    let scale = full.y0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.05, "a nontrivial orbit ({scale})");
    for (a, b) in red.y0.iter().zip(&full.y0) {
        assert!((a - b).abs() < 1e-8 * scale, "orbit: {a} vs {b}");
    }
    // the symmetry on the full orbit: y(t0 + τ) = P^s y(t0)
    let tau = wave.time_shift(t);
    let seg = solve(
        &chain,
        &mut dopri()?,
        &full.y0,
        (t0, t0 + tau),
        &SolveOptions::new(Output::Final),
    )?;
    let shifted = wave.shift_state(&full.y0, wave.blade_shift() as isize)?;
    for (a, b) in seg
        .last_state()
        .ok_or(Error::NonFinite { t: t0 })?
        .iter()
        .zip(&shifted)
    {
        assert!((a - b).abs() < 1e-8 * scale, "symmetry: {a} vs {b}");
    }
    // multipliers: ν^{N/g} against the eigenvalues of the full monodromy
    let mu_red = &red.floquet.multipliers;
    let mu_full = &full.floquet.multipliers;
    assert_eq!(mu_red.len(), mu_full.len());
    let nearest = |m: &Complex<f64>, set: &[Complex<f64>]| {
        set.iter()
            .map(|x| (x - m).norm())
            .fold(f64::INFINITY, f64::min)
    };
    for m in mu_full {
        let d = nearest(m, mu_red);
        assert!(
            d < 1e-8,
            "full μ = {m} has no reduced partner (distance {d:e})"
        );
    }
    for m in mu_red {
        let d = nearest(m, mu_full);
        assert!(
            d < 1e-8,
            "reduced μ = {m} has no full partner (distance {d:e})"
        );
    }
    assert_eq!(red.is_stable(), full.floquet.is_stable());
    assert!(
        (red.floquet.max_modulus() - full.floquet.max_modulus()).abs() < 1e-8,
        "{} vs {}",
        red.floquet.max_modulus(),
        full.floquet.max_modulus()
    );
    // the uniform (0-ND) mode: S'' + 2DS' + S = ΣF has the multipliers e^{(−D ± i√(1−D²))T}
    let floor = (-0.02 * t).exp();
    assert!(
        mu_red.iter().any(|m| (m.norm() - floor).abs() < 1e-8),
        "the 0-ND pair |μ| = e^(−DT) = {floor}"
    );
    assert_eq!(red.wavenumbers.len(), 2 * N);
    Ok(())
}

#[test]
fn reduced_shooting_matches_full_shooting_1nd() -> Result<()> {
    check(1)
}

#[test]
fn reduced_shooting_matches_full_shooting_2nd() -> Result<()> {
    // g = 2, τ = T/3, blade shift s = 4 (4·2 ≡ 2 mod 6, 2 | 4): μ = ν³
    let w = RotatingWave::new(N, 2, 2)?;
    assert_eq!((w.segments(), w.blade_shift()), (3, 4));
    assert!(w.phase_free());
    check(2)
}

#[test]
fn rotating_wave_bad_input() -> Result<()> {
    assert!(RotatingWave::new(1, 2, 1).is_err());
    assert!(RotatingWave::new(6, 0, 1).is_err());
    assert!(RotatingWave::new(6, 2, 0).is_err());
    assert!(RotatingWave::new(6, 2, 4).is_err());
    // N = 4, k = 2: g = 2 and no s with 2s ≡ 2 (mod 4) is even: a phase
    let w = RotatingWave::new(4, 2, 2)?;
    assert!(!w.phase_free());
    assert_eq!(w.blade_shift(), 1);
    let chain = ring(1)?;
    let wave = RotatingWave::new(N, 2, 1)?;
    let y = chain.rest_state();
    assert!(wave.shift_state(&y[1..], 1).is_err());
    let opts = ShootingOptions::new();
    // wrong length, a period-2 request, a wave of another blade count
    assert!(shoot_rotating_wave(&chain, &mut dopri()?, &y[1..], &wave, &opts).is_err());
    let two = ShootingOptions::new().periods(2)?;
    assert!(shoot_rotating_wave(&chain, &mut dopri()?, &y, &wave, &two).is_err());
    let other = RotatingWave::new(5, 2, 1)?;
    assert!(shoot_rotating_wave(&chain, &mut dopri()?, &y, &other, &opts).is_err());
    // the shift is a permutation: P^N = I, P^{-1} P = I
    let v: Vec<f64> = (0..2 * N).map(|i| i as f64).collect();
    assert_eq!(wave.shift_state(&v, N as isize)?, v);
    assert_eq!(wave.shift_state(&wave.shift_state(&v, 1)?, -1)?, v);
    assert_eq!(wave.shift_state(&v, 1)?[0..2], [2.0, 3.0]);
    let _ = PI;
    Ok(())
}

/// The initial-guess lever of matrix-free shooting (`docs/performance.md`,
/// "Matrix-free shooting"): the rotating wave found by the reduced shooting
/// over `τ = T/N` is a zero of the full residual `y(T) − y(0)`, so
/// Newton–Krylov (`periodic::shoot_krylov`, an independent computation over
/// the whole period with tangent products) started there stops at once (the
/// one residual evaluation), and from the 15-period guess it reaches the same
/// orbit. The leading multipliers by Arnoldi at that orbit are the reduced
/// ones raised to `N` (`μ = ν^N`, `g = 1`).
#[test]
fn rotating_wave_is_the_newton_krylov_orbit_and_its_start() -> Result<()> {
    use stickslip::periodic::{leading_multipliers, shoot_krylov, ArnoldiOptions, KrylovOptions};
    let chain = ring(1)?;
    let t = chain.period().ok_or(Error::NonFinite { t: 0.0 })?;
    let t0 = 0.3;
    let guess = warm_guess(&chain, t0, t)?;
    let wave = RotatingWave::new(N, 2, 1)?;
    let red = shoot_rotating_wave(
        &chain,
        &mut dopri()?,
        &guess,
        &wave,
        &ShootingOptions::new().tolerance(1e-12)?.start_time(t0)?,
    )?;
    let opts = ShootingOptions::new().tolerance(1e-10)?.start_time(t0)?;
    let from_guess = shoot_krylov(&chain, &mut dopri()?, &guess, &opts, &KrylovOptions::new())?;
    let from_wave = shoot_krylov(&chain, &mut dopri()?, &red.y0, &opts, &KrylovOptions::new())?;
    let scale = red.y0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = red
        .y0
        .iter()
        .zip(&from_guess.y0)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "from the guess: {} products (GMRES {:?}), |Δy| to the rotating wave {d:e}; \
         from the rotating wave: {} products, {} Newton steps",
        from_guess.products, from_guess.linear_iterations, from_wave.products, from_wave.iterations
    );
    assert!(
        d < 1e-8 * scale,
        "Newton–Krylov orbit {d:e} from the rotating wave"
    );
    assert_eq!((from_wave.iterations, from_wave.products), (0, 1));
    assert!(from_guess.products > 1);
    let lead = leading_multipliers(
        &chain,
        &mut dopri()?,
        t0,
        &from_wave.y0,
        t,
        &ArnoldiOptions::new().count(2)?.max_dim(2 * N)?,
    )?;
    for m in &lead.multipliers {
        let near = red
            .floquet
            .multipliers
            .iter()
            .map(|x| (x - m).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-7, "Ritz value {m} is {near:e} from every ν^N");
    }
    Ok(())
}

//! Harmonic balance of the paper's 30-blade disk (`presets::disk`, LuGre
//! contacts, the eq. 13 pulse wave in its Fourier series) with the one-sector
//! reduction of `examples/hb_disk_frf.rs`, against independent results:
//!
//! * the full 30-blade HB (no reduction), started from its own linear guess:
//!   the same blade-0 coefficients;
//! * the reduced analytic Jacobian against central differences of the
//!   reduced residual (LuGre's periodic bristle state in the AFT);
//! * the energy balance of one sector, `⟨q̇₀ f_ex,0⟩ = ⟨q̇₀ (C q̇)₀⟩ + P`: input
//!   power = viscous + contact power, with `P` the contact power from the AFT
//!   forces (the stiffness and inertia terms average out over a period, and on
//!   the running wave every sector carries the mean share);
//! * time integration (Dopri5) of the tuned disk from rest to steady state and
//!   its dissipated power (`analysis::dissipation`): the normalised contact
//!   power of Fig. 13 at one frequency, within the HB truncation error.

use std::f64::consts::TAU;

use nalgebra::DMatrix;
use stickslip::analysis::dissipation::dissipation;
use stickslip::friction::LuGre;
use stickslip::hb::{Coefficient, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
use stickslip::prelude::*;
use stickslip::presets::{self, BLADES};
use stickslip::system::OdeSystem;
use stickslip::Result;

type DiskHb = HarmonicBalance<LuGre, RampedHalfSine>;

fn disk_hb(nd: usize, h: usize, nt: usize, reduced: bool) -> Result<DiskHb> {
    let sys = presets::disk(nd, 1.0)?.to_mechanical()?;
    let step = TAU * nd as f64 / BLADES as f64;
    let forcing = HarmonicForcing::half_sine_pulses(vec![1.0; BLADES], step, h)?;
    let hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(h)?, nt)?;
    if reduced {
        hb.with_cyclic_symmetry(1, step)
    } else {
        Ok(hb)
    }
}

/// `⟨ẋ y⟩` over a period of two series in the HB layout (blade 0).
fn mean_rate_product(hb: &DiskHb, x: &[f64], y: &[f64], omega: f64) -> f64 {
    let mut p = 0.0;
    for &h in hb.harmonics().list() {
        let (Some(ic), Some(is)) = (
            hb.index(0, Coefficient::Cos(h)),
            hb.index(0, Coefficient::Sin(h)),
        ) else {
            continue;
        };
        p += 0.5 * h as f64 * omega * (y[ic] * x[is] - y[is] * x[ic]);
    }
    p
}

#[test]
fn disk_one_sector_equals_the_full_ring_and_its_jacobian_is_exact() -> Result<()> {
    let (h, nt) = (5, 60);
    let omega = 0.575 * presets::omega_nd_open(1);
    let newton = NewtonSettings::default().tolerance(1e-11)?;
    let mut red = disk_hb(1, h, nt, true)?;
    let x0 = red.linear_guess(omega)?;
    let xr = red.solve(&x0, omega, &newton)?.x;
    let mut full = disk_hb(1, h, nt, false)?;
    let x0 = full.linear_guess(omega)?;
    let xf = full.solve(&x0, omega, &newton.max_iterations(60))?.x;
    let scale = xr.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    for &c in red.layout() {
        let (i, j) = (red.index(0, c).unwrap(), full.index(0, c).unwrap());
        assert!(
            (xr[i] - xf[j]).abs() < 1e-9 * scale,
            "{c:?}: reduced {} full {}",
            xr[i],
            xf[j]
        );
    }
    // the reduced Jacobian against central differences of the reduced residual
    let nu = red.unknowns();
    let mut fx = DMatrix::zeros(nu, nu);
    let mut fp = vec![0.0; nu];
    red.jacobian(&xr, omega, &mut fx, &mut fp)?;
    let (mut rp, mut rm) = (vec![0.0; nu], vec![0.0; nu]);
    let mut worst: f64 = 0.0;
    for k in 0..=nu {
        let d = 1e-6;
        let mut xp = xr.clone();
        let mut xm = xr.clone();
        let (wp, wm) = if k < nu {
            xp[k] += d;
            xm[k] -= d;
            (omega, omega)
        } else {
            (omega + d, omega - d)
        };
        red.residual(&xp, wp, &mut rp)?;
        red.residual(&xm, wm, &mut rm)?;
        for i in 0..nu {
            let fd = (rp[i] - rm[i]) / (2.0 * d);
            let an = if k < nu { fx[(i, k)] } else { fp[i] };
            worst = worst.max((fd - an).abs() / (1.0 + an.abs()));
        }
    }
    assert!(
        worst < 1e-6,
        "reduced Jacobian vs central differences: {worst:e}"
    );
    Ok(())
}

#[test]
fn disk_contact_power_closes_the_energy_balance_and_matches_time_integration() -> Result<()> {
    let ratio = 0.8;
    let omega = ratio * presets::omega_nd_open(1);
    let (h, nt) = (7, 120);
    let mut hb = disk_hb(1, h, nt, true)?;
    let x0 = hb.linear_guess(omega)?;
    let x = hb.solve(&x0, omega, &NewtonSettings::default())?.x;
    // contact power from the AFT forces of sector 0
    let fnl = hb.nonlinear_forces(&x, omega)?;
    let p_contact = mean_rate_product(&hb, &x, &fnl, omega);
    // input power of the pulse train on blade 0 and its viscous loss
    let f_ex = {
        // the forcing coefficients of blade 0 from their closed form (eq. 13's
        // series, A = 1, phase 0): F_s,1 = 1/2, F_c,2k = −(2/π)/(4k² − 1)
        let mut f = vec![0.0; hb.unknowns()];
        for &c in hb.layout() {
            let i = hb.index(0, c).unwrap();
            f[i] = match c {
                Coefficient::Mean => 1.0 / std::f64::consts::PI,
                Coefficient::Sin(1) => 0.5,
                Coefficient::Cos(k) if k % 2 == 0 => {
                    -2.0 / (std::f64::consts::PI * ((k * k) as f64 - 1.0))
                }
                _ => 0.0,
            };
        }
        f
    };
    let c0 = hb.system().damping()[(0, 0)];
    let p_in = mean_rate_product(&hb, &x, &f_ex, omega);
    // ⟨c q̇²⟩ = c Σ_h ½ (hω)² (Q_c,h² + Q_s,h²) (C is diagonal)
    let p_visc: f64 = hb
        .harmonics()
        .list()
        .iter()
        .filter(|&&h| h > 0)
        .map(|&h| {
            let w = h as f64 * omega;
            0.5 * c0 * w * w * hb.amplitude(&x, 0, h).powi(2)
        })
        .sum();
    println!("input {p_in:.8}, viscous {p_visc:.8}, contact {p_contact:.8}");
    assert!(p_contact > 0.0);
    assert!(
        (p_in - p_visc - p_contact).abs() < 1e-9 * p_in,
        "energy balance: {p_in} − {p_visc} − {p_contact}"
    );
    // time integration: the tuned disk from rest, 500 time units of
    // transient, the mean contact power over 4 periods
    let disk = presets::disk(1, ratio)?;
    let period = disk.period().expect("a periodic wave");
    let t1 = ((500.0 / period).ceil() + 1.0 / 120.0) * period;
    let mut dopri = Dopri5::new(Tolerances::new(1e-7, 1e-9)?);
    let tr = solve(
        &disk,
        &mut dopri,
        &disk.rest_state(),
        (0.0, t1),
        &SolveOptions::new(Output::Final),
    )?;
    let y1 = tr.last_state().expect("a final state").to_vec();
    let d = dissipation(&disk, &mut dopri, &y1, t1, 4.0 * period, 400)?;
    let p_td = d.mean_power().iter().sum::<f64>() / BLADES as f64;
    println!("HB (H = {h}) {p_contact:.6}, time domain {p_td:.6}");
    assert!(
        ((p_contact - p_td) / p_td).abs() < 0.01,
        "HB {p_contact} vs time domain {p_td}"
    );
    Ok(())
}

/// Chord (modified) Newton with the factorisation carried from point to point
/// and a secant predictor, marched over the 33 ratios of Fig. 13's sweep,
/// against full Newton at every ratio started from the same guess. Both stop
/// on `‖R‖_∞ ≤ tol`, so they may differ by `δX ≈ J⁻¹ (R_chord − R_full)`,
/// `‖δX‖_∞ ≤ ‖J⁻¹‖_∞ · 2 tol` to first order: the bound asserted, with
/// `‖J⁻¹‖_∞` from the exact Jacobian at the full-Newton solution. The contact
/// power (the quantity of Fig. 13) is compared through the same bound. The
/// chord march must also evaluate fewer Jacobians than it takes iterations
/// (else the chord path was not exercised).
#[test]
fn disk_chord_newton_march_equals_full_newton_at_the_sweep_ratios() -> Result<()> {
    let (h, nt) = (7, 120);
    let tol = 1e-10;
    let w = presets::omega_nd_open(1);
    let ratios: Vec<f64> = (0..=32).map(|k| f64::from(400 + 25 * k) / 1000.0).collect();
    let full = NewtonSettings::default()
        .max_iterations(100)
        .tolerance(tol)?;
    let chord = full.chord(0.25)?;
    let mut hb = disk_hb(1, h, nt, true)?;
    let nu = hb.unknowns();
    let mut fx = DMatrix::zeros(nu, nu);
    let mut fp = vec![0.0; nu];
    let mut x = hb.linear_guess(ratios[0] * w)?;
    let mut last_w = ratios[0] * w;
    let mut prev: Option<(Vec<f64>, f64)> = None;
    let (mut iterations, mut jacobians, mut full_jacobians) = (0, 0, 0);
    let mut worst_ratio: f64 = 0.0;
    for &r in &ratios {
        let omega = r * w;
        let guess: Vec<f64> = match &prev {
            Some((xp, wp)) => {
                let t = (omega - last_w) / (last_w - wp);
                x.iter().zip(xp).map(|(a, b)| a + t * (a - b)).collect()
            }
            None => x.clone(),
        };
        let sc = hb.solve(&guess, omega, &chord)?;
        assert!(sc.residual <= tol);
        iterations += sc.iterations;
        jacobians += sc.jacobians;
        // full Newton from the same guess, on a fresh problem (no carried factors)
        let mut hb_full = disk_hb(1, h, nt, true)?;
        let sf = hb_full.solve(&guess, omega, &full)?;
        assert_eq!(sf.jacobians, sf.iterations);
        full_jacobians += sf.jacobians;
        // ‖J⁻¹‖_∞ at the full-Newton solution
        hb_full.jacobian(&sf.x, omega, &mut fx, &mut fp)?;
        let inv = fx.clone().try_inverse().expect("a regular Jacobian");
        let inv_norm = (0..nu)
            .map(|i| (0..nu).map(|j| inv[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let bound = inv_norm * 2.0 * tol;
        let dx =
            sc.x.iter()
                .zip(&sf.x)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        worst_ratio = worst_ratio.max(dx / bound);
        assert!(
            dx <= 1.05 * bound + 1e-13,
            "ratio {r}: ‖X_chord − X_full‖ = {dx:e} > ‖J⁻¹‖·2tol = {bound:e}"
        );
        // the contact power: P(X) is smooth, |δP| ≤ ‖∂P/∂X‖₁ ‖δX‖_∞
        let f_c = hb.nonlinear_forces(&sc.x, omega)?;
        let p_c = mean_rate_product(&hb, &sc.x, &f_c, omega);
        let f_f = hb.nonlinear_forces(&sf.x, omega)?;
        let p_f = mean_rate_product(&hb, &sf.x, &f_f, omega);
        let mut grad = 0.0;
        for k in 0..nu {
            let d = 1e-6;
            let mut xp = sf.x.clone();
            xp[k] += d;
            let fp_k = hb.nonlinear_forces(&xp, omega)?;
            let pp = mean_rate_product(&hb, &xp, &fp_k, omega);
            grad += ((pp - p_f) / d).abs();
        }
        assert!(
            (p_c - p_f).abs() <= 1.1 * grad * bound + 1e-14,
            "ratio {r}: power {p_c} (chord) vs {p_f} (full)"
        );
        let before = std::mem::replace(&mut x, sc.x);
        if omega != last_w {
            prev = Some((before, last_w));
        }
        last_w = omega;
    }
    println!(
        "chord march: {iterations} iterations, {jacobians} Jacobians; full Newton {full_jacobians} Jacobians; worst ‖δX‖/(‖J⁻¹‖·2tol) = {worst_ratio:.3}"
    );
    assert!(
        jacobians < iterations,
        "{jacobians} Jacobians, {iterations} iterations"
    );
    assert!(jacobians < full_jacobians);
    Ok(())
}

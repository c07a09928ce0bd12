//! Energy dissipated by Jenkins contacts (`analysis::dissipation`), the
//! breakaway jumps included (issue #15).
//!
//! Physics (docs/model.md sec. 9): a Jenkins contact is a spring `k_t` in
//! series with a slider (static coefficient `f_s`, slip coefficient `g(u̇)`).
//! While the slider sticks, `λ = k_t (u − s)` and nothing is dissipated; while
//! it slips it dissipates `λ ṡ ≥ 0`; at a breakaway the spring force drops
//! from `N f_s` to `N g(u̇)` in no time with `u` fixed, and the spring energy
//! `(λ₋² − λ₊²)/(2 k_t)` is dissipated at that instant. Over a window the
//! energy of contact `j` is `E_j = ∫ λ ṡ dt + Σ jumps = ∫ λ u̇ dt − ΔV_j`
//! (`V_j = λ²/(2 k_t)`); over a steady period, the loop area `∮ λ du`.
//!
//! Oracles:
//!
//! * prescribed `u = A cos t` on one contact with a static–kinetic slider
//!   (`F_s = N f_s`, `F_c = N f_k`, constant slip force), closed form of the
//!   loop area: stick from `(A, F_c)` down to `λ = −F_s` at
//!   `u_b = A − D`, `D = (F_s + F_c)/k_t`, drop to `−F_c` (energy
//!   `(F_s² − F_c²)/(2 k_t)`), slip at `−F_c` to `−A` (energy `F_c (2A − D)`),
//!   and the mirror half:
//!   `E = 4 F_c A + (F_s + F_c)(F_s − 3 F_c)/k_t`, of which
//!   `(F_s² − F_c²)/k_t` at the two breakaways; for `F_s = F_c = F` Masing's
//!   `4 F (A − F/k_t)`. The prescribed motion is that of a mass `M = 10⁸`
//!   on a spring `M` (ω = 1), which the contact forces move by `O(F/M)`;
//! * a 12-blade Stribeck–Jenkins ring under eq. 13: `∫ λ u̇ dt − ΔV_j` per
//!   contact (contact force times relative velocity on a fine grid, the
//!   trapezoid split at the located switches) against `dissipation`'s slider
//!   power plus switch jumps: two independent evaluations;
//! * the same ring's energy balance: `W_in − W_visc − ΔE_mech − Σ ΔV_j = Σ E_j`.

use std::f64::consts::PI;

use stickslip::analysis::dissipation::dissipation;
use stickslip::integrate::{solve, Dopri5, EventSource, Output, SolveOptions, Tolerances};
use stickslip::prelude::*;
use stickslip::presets;
use stickslip::system::OdeSystem;
use stickslip::system::{ChainParams, Contact, FrictionSystem, Matrices, MechanicalSystem};

/// `E` per cycle of the prescribed `u = A cos t` (module docs).
fn loop_energy(f_s: f64, f_c: f64, k_t: f64, a: f64) -> (f64, f64) {
    let total = 4.0 * f_c * a + (f_s + f_c) * (f_s - 3.0 * f_c) / k_t;
    let jumps = (f_s * f_s - f_c * f_c) / k_t;
    (total, jumps)
}

/// Energy and switch energy per cycle of `dissipation` on the massive
/// oscillator `M q̈ + M q = −λ`, `u = q`, from `q = A`, `q̇ = 0`, over
/// `cycles` cycles after the first.
fn massive_oscillator(
    f_s: f64,
    f_c: f64,
    k_t: f64,
    a: f64,
    cycles: usize,
) -> Result<(f64, f64, f64)> {
    let mass = 1e8;
    let m = Matrices::diagonal(&[mass], &[0.0], &[mass])?;
    let c = Contact::new(vec![(0, 1.0)], 1.0, StaticKinetic::new(f_s, f_c)?)?
        .with_tangential_stiffness(k_t)?;
    let sys = MechanicalSystem::new(m, vec![c], Zero)?;
    let tol = Tolerances::new(1e-12, 1e-12)?;
    let y0 = sys.state(0.0, &[a], &[0.0])?;
    // the first cycle starts from the virgin state; the loop is steady after it
    let first = solve(
        &sys,
        &mut Dopri5::new(tol),
        &y0,
        (0.0, 2.0 * PI),
        &SolveOptions::new(Output::Final),
    )?;
    let y1 = first.last_state().expect("final state").to_vec();
    let d = dissipation(
        &sys,
        &mut Dopri5::new(tol),
        &y1,
        2.0 * PI,
        2.0 * PI * cycles as f64,
        200 * cycles,
    )?;
    let n = cycles as f64;
    Ok((d.energy[0] / n, d.switch_energy[0] / n, d.min_rate[0]))
}

#[test]
fn prescribed_sinusoid_on_a_static_kinetic_jenkins_contact_dissipates_the_loop_area() -> Result<()>
{
    // F_s = 3 > F_c = 2, k_t = 2, A = 5: D = 2.5 < 2A,
    // E = 40 − 7.5 = 32.5 per cycle, 2.5 of it at the two breakaways; the
    // slider power alone (the bookkeeping before #15) gives 30, 7.7 % low
    let (f_s, f_c, k_t, a) = (3.0, 2.0, 2.0, 5.0);
    let (exact, jumps) = loop_energy(f_s, f_c, k_t, a);
    assert!((exact - 32.5).abs() < 1e-12 && (jumps - 2.5).abs() < 1e-12);
    let (e, s, min_rate) = massive_oscillator(f_s, f_c, k_t, a, 3)?;
    eprintln!("static–kinetic Jenkins, u = 5 cos t: E = {e:.10} (exact {exact}), jumps {s:.10} (exact {jumps}), min rate {min_rate:e}");
    assert!(
        (e - exact).abs() < 1e-6 * exact,
        "E per cycle {e} vs {exact}"
    );
    assert!(
        (s - jumps).abs() < 1e-6 * exact,
        "switch energy per cycle {s} vs {jumps}"
    );
    assert!(min_rate >= -1e-9, "slider power {min_rate:e}");
    Ok(())
}

#[test]
fn prescribed_sinusoid_without_a_kinetic_drop_gives_masings_loop_and_no_jumps() -> Result<()> {
    // F_s = F_c = 3: Masing's 4 F (A − F/k_t) = 42, the breakaway drops nothing
    let (f, k_t, a) = (3.0, 2.0, 5.0);
    let (exact, jumps) = loop_energy(f, f, k_t, a);
    assert!((exact - 4.0 * f * (a - f / k_t)).abs() < 1e-12 && jumps == 0.0);
    let (e, s, _) = massive_oscillator(f, f, k_t, a, 2)?;
    eprintln!("Coulomb Jenkins, u = 5 cos t: E = {e:.10} (Masing {exact}), jumps {s:e}");
    assert!(
        (e - exact).abs() < 1e-6 * exact,
        "E per cycle {e} vs {exact}"
    );
    assert!(s.abs() < 1e-8 * exact, "switch energy {s:e} without a drop");
    Ok(())
}

type Ring = MechanicalSystem<CoulombStribeck, RampedHalfSine>;

/// The 12-blade Stribeck–Jenkins ring of `tests/jenkins.rs` (the disk's
/// `k_t = κ_bonded − κ_open`, coupling `κ_open`, `n0 = 2`, the presets'
/// Stribeck curve) under the 1-ND pulses (amplitude 1.5, ratio 0.78).
fn stribeck_ring() -> Result<Ring> {
    let n = 12;
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    let params = ChainParams {
        damping: presets::DISK_DAMPING,
        normal_load: presets::DISK_LOAD,
        coupling: ko,
    };
    let omega = 0.78 * presets::omega_nd_open(1);
    let wave = RampedHalfSine::running_wave(1.5, presets::PULSE_RAMP, omega, n, 1)?;
    let slider = CoulombStribeck::new(presets::stribeck()?);
    MechanicalSystem::jenkins_ring(n, slider, kb - ko, wave, params)
}

#[test]
fn stribeck_jenkins_ring_dissipation_equals_the_contact_work_and_closes_the_energy_balance(
) -> Result<()> {
    let ring = stribeck_ring()?;
    let n = ring.contacts();
    let tol = Tolerances::new(1e-10, 1e-12)?;
    let (t0, t1) = (30.0, 60.0);
    let run_in = solve(
        &ring,
        &mut Dopri5::new(tol),
        &ring.rest_state(),
        (0.0, t0),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = run_in.last_state().expect("final state").to_vec();
    let d = dissipation(&ring, &mut Dopri5::new(tol), &y0, t0, t1 - t0, 600)?;
    // independent: ∫ λ u̇ dt per contact on a fine grid, trapezoid split at the
    // switches (left limit from the record, right limit from the switched
    // state), minus the change of the stored spring energy λ²/(2 k_t)
    let samples = 60_000usize;
    let grid: Vec<f64> = (0..=samples)
        .map(|k| {
            if k == samples {
                t1
            } else {
                t0 + (t1 - t0) * k as f64 / samples as f64
            }
        })
        .collect();
    let opts = SolveOptions::new(Output::Grid(grid)).record_mode_switches();
    let traj = solve(&ring, &mut Dopri5::new(tol), &y0, (t0, t1), &opts)?;
    let work = |t: f64, y: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| ring.contact_force(j, t, y) * ring.relative_velocity(j, y))
            .collect()
    };
    let mut w_lambda = vec![0.0; n];
    let mut add = |h: f64, a: &[f64], b: &[f64]| {
        for j in 0..n {
            w_lambda[j] += 0.5 * h * (a[j] + b[j]);
        }
    };
    let mut ev = traj.events.iter().peekable();
    let mut breakaways = 0;
    for k in 0..samples {
        let (ta, tb) = (traj.time(k), traj.time(k + 1));
        let (mut tl, mut pl) = (ta, work(ta, traj.state(k)));
        while let Some(e) = ev.peek() {
            if e.t > tb {
                break;
            }
            let EventSource::Guard(g) = e.source else {
                panic!("only mode switches are recorded")
            };
            let before = work(e.t, &e.y);
            add(e.t - tl, &pl, &before);
            let mut after = e.y.clone();
            ring.switch_mode(g, e.t, &mut after);
            let s = ring.contact_state_index(g).expect("slider");
            if e.y[s + 1].abs() != 1.0 {
                breakaways += 1;
            }
            (tl, pl) = (e.t, work(e.t, &after));
            ev.next();
        }
        let pb = work(tb, traj.state(k + 1));
        add(tb - tl, &pl, &pb);
    }
    let (ya, yb) = (traj.state(0), traj.state(samples));
    let total: f64 = d.energy.iter().sum();
    let jumps: f64 = d.switch_energy.iter().sum();
    let mut worst: f64 = 0.0;
    for (j, (w, e)) in w_lambda.iter().zip(&d.energy).enumerate() {
        let e_lambda = w - (ring.contact_energy(j, yb) - ring.contact_energy(j, ya));
        worst = worst.max((e_lambda - e).abs());
    }
    // the whole ring: W_in − W_visc − ΔE_mech − Σ ΔV_j = Σ E_j
    let stored = |y: &[f64]| {
        ring.mechanical_energy(y) + (0..n).map(|j| ring.contact_energy(j, y)).sum::<f64>()
    };
    let balance = d.input_work - d.viscous - (stored(yb) - stored(ya));
    eprintln!(
        "12-blade Stribeck Jenkins ring, t ∈ [30, 60]: Σ E_j = {total:.8} (switch jumps {jumps:.8}, \
         {breakaways} breakaways), largest |∫λu̇ − ΔV − E_j| = {worst:.3e}, balance {balance:.8} \
         (residual {:.3e}; slider power alone off by {:.3e}), min rate {:.3e}",
        balance - total,
        balance - (total - jumps),
        d.min_rate.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    );
    // the old bookkeeping (slider power alone) misses the balance by the jumps
    let min_rate = d.min_rate.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(
        min_rate >= -1e-9,
        "slider power {min_rate:e} at a quadrature node"
    );
    assert!(breakaways > 20, "only {breakaways} breakaways");
    assert!(
        jumps > 0.02 * total,
        "the breakaway jumps must matter: {jumps} of {total}"
    );
    assert!(
        worst < 1e-5 * total,
        "∫λu̇ − ΔV against slider power + jumps: {worst:e}"
    );
    // 2.7e-5 (5e-7 relative) before the quadrature split at the pulse edges
    // and the steps (issue #15, tests/energy_audit.rs); 3.0e-9 after
    assert!(
        (balance - total).abs() < 1e-9 * total,
        "energy balance residual {:e}",
        balance - total
    );
    assert!(
        (d.balance_residual() - (balance - total)).abs() < 1e-12 * total,
        "Dissipation::balance_residual {:e} against {:e}",
        d.balance_residual(),
        balance - total
    );
    Ok(())
}

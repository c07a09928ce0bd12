//! Harmonic balance with exact set-valued Coulomb contacts by the dynamic
//! Lagrangian frequency–time method (DLFT, Nacivet et al., J. Sound Vib. 265,
//! 2003): Jacobian against finite differences, independence of the penalty ε,
//! the rigid-stick limit of the AFT Jenkins element, the stuck and the
//! fully-slipping closed forms (Den Hartog 1931) and the event-driven time
//! integration of the same set-valued law; the same with a Stribeck drop
//! (static coefficient above the kinetic one).

use nalgebra::DMatrix;
use stickslip::hb::{HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
use stickslip::prelude::*;

mod common;

type Hb<E = Zero> = HarmonicBalance<CoulombStribeck, E>;

/// `ẍ + c ẋ + x + λ = f cos Ωt` with a grounded Coulomb contact of limit force
/// `limit` (set-valued: DLFT), or a Jenkins contact of stiffness `k_t`.
fn oscillator(limit: f64, c: f64, f: f64, k_t: Option<f64>, h: usize, n_t: usize) -> Hb {
    let slider = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
    let mut contact = Contact::grounded(0, limit, slider).unwrap();
    if let Some(k) = k_t {
        contact = contact.with_tangential_stiffness(k).unwrap();
    }
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[c], &[1.0]).unwrap(),
        vec![contact],
        Zero,
    )
    .unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![f]).unwrap();
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), n_t).unwrap()
}

fn solve<E: Excitation>(hb: &mut Hb<E>, w: f64) -> Vec<f64> {
    let x0 = hb.linear_guess(w).unwrap();
    let settings = NewtonSettings::default()
        .tolerance(1e-13)
        .unwrap()
        .max_iterations(100);
    match hb.solve(&x0, w, &settings) {
        Ok(s) => s.x,
        Err(f) => panic!("{f}: history {:?}", f.history),
    }
}

#[allow(dead_code)]
fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn dlft_jacobian_matches_finite_differences() {
    let mut hb = oscillator(0.05, 0.02, 0.1, None, 5, 128);
    let w = 1.1;
    let x = solve(&mut hb, w);
    // a point off the solution (the correction is piecewise smooth in X)
    let x: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (i as f64).sin())
        .collect();
    common::check_hb_jacobian(&mut hb, &x, w, 1e-7, 1e-6);
}

/// `u(τ) = Σ_h Q_c,h cos hτ + Q_s,h sin hτ` of dof 0 on a fine grid: its peak.
fn peak_displacement(hb: &Hb, x: &[f64]) -> f64 {
    let hs = hb.harmonics().list().to_vec();
    (0..20_000)
        .map(|j| {
            let tau = std::f64::consts::TAU * j as f64 / 20_000.0;
            hs.iter()
                .filter(|&&h| h > 0)
                .map(|&h| {
                    let (c, s) = hb.harmonic(x, 0, h);
                    c * (h as f64 * tau).cos() + s * (h as f64 * tau).sin()
                })
                .sum::<f64>()
        })
        .fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// 2 dofs, M = I, C = 0.02 I, K = [[2, −1], [−1, 1]], a set-valued contact
/// with the slip curve `curve` on dof 0 that never slips (load 10³), forcing
/// 0.1 cos Ωt on dof 1: for every penalty ε and every Ω of `frequencies` dof 0
/// is held and dof 1 is the oscillator ẍ + 0.02 ẋ + x = 0.1 cos Ωt (K₂₂ = 1),
/// whose first-harmonic amplitude is the closed form.
fn assert_held_contact_gives_the_constrained_oscillator(curve: Stribeck, frequencies: &[f64]) {
    for eps in [0.3, 3.0, 30.0] {
        let contact = Contact::grounded(0, 1e3, CoulombStribeck::new(curve)).unwrap();
        let mats = Matrices::new(
            DMatrix::identity(2, 2),
            DMatrix::identity(2, 2) * 0.02,
            DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.0]),
        )
        .unwrap();
        let sys = MechanicalSystem::new(mats, vec![contact], Zero).unwrap();
        let forcing = HarmonicForcing::new().cosine(1, vec![0.0, 0.1]).unwrap();
        let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(3).unwrap(), 32)
            .unwrap()
            .with_dlft_penalty(eps)
            .unwrap();
        for &w in frequencies {
            let x = solve(&mut hb, w);
            let lin = 0.1 / ((1.0 - w * w).powi(2) + (0.02 * w).powi(2)).sqrt();
            let a1 = hb.amplitude(&x, 1, 1);
            let held = (0..=3).map(|h| hb.amplitude(&x, 0, h)).fold(0.0, f64::max);
            assert!(
                (a1 - lin).abs() < 1e-10 * lin && held < 1e-12,
                "ε = {eps}, Ω = {w}: |Q1| {a1} against {lin}, dof 0 {held}"
            );
        }
    }
}

#[test]
fn stuck_contact_gives_the_constrained_linear_resonance_for_any_penalty() {
    // a Coulomb slider (f_s = f_d = 1, load 10³) that never slips
    assert_held_contact_gives_the_constrained_oscillator(
        Stribeck::coulomb(1.0).unwrap(),
        &[0.5, 0.9, 1.0, 1.2],
    );
}

#[test]
fn fully_slipping_contact_matches_den_hartog() {
    // Den Hartog (1931, Trans. ASME APM-53-9), undamped ẍ + x + F sgn ẋ = F0 cos Ωt
    // in continuous (non-stop) motion: exact peak displacement
    // X = (F0/k) √[(1 − r²)⁻² − (F U/F0)²], U = sin(π/r)/(r (1 + cos(π/r))),
    // r = Ω/ω_n. Here r = 1.5, F/F0 = 0.2: X = 0.765942…; the DLFT peak
    // converges to it as H grows. Measured: relative errors 4.3e-2 (H = 7),
    // 2.3e-2 (H = 15), 1.2e-2 (H = 31): first order in 1/H (the converged
    // discrete correction leaves a stick interval of width ~1/H at each
    // reversal), not the 1/H² of the truncated displacement series alone.
    use std::f64::consts::PI;
    let (r, ratio) = (1.5_f64, 0.2_f64);
    let u = (PI / r).sin() / (r * (1.0 + (PI / r).cos()));
    let exact = ((1.0 - r * r).powi(-2) - (ratio * u).powi(2)).sqrt();
    let mut errors = Vec::new();
    for (h, n_t) in [(7usize, 256usize), (15, 1024), (31, 4096)] {
        let mut hb = oscillator(ratio, 0.0, 1.0, None, h, n_t);
        let x = solve(&mut hb, r);
        let peak = peak_displacement(&hb, &x);
        println!(
            "H = {h}: peak {peak:.8}, Den Hartog {exact:.8}, error {:.2e}",
            (peak - exact).abs()
        );
        errors.push((peak - exact).abs() / exact);
    }
    assert!(errors[2] < 1.5e-2, "{errors:?}");
    assert!(
        errors[0] > 1.7 * errors[1] && errors[1] > 1.7 * errors[2],
        "{errors:?}"
    );
}

#[test]
fn dlft_converges_to_event_driven_integration_and_the_penalty_spread_vanishes() {
    // ẍ + 0.02 ẋ + x + λ = 0.1 sin Ωt, Ω = 1.1, exact set-valued Coulomb contact
    // F = 0.05 (sticks and slips every half period): the steady state of the
    // event-driven MechanicalSystem (Dopri5, 400 periods) against DLFT as H
    // grows, for two penalties a decade apart. λ jumps at every stick onset, so
    // the truncation error falls slowly: measured relative errors of Q1
    // 1.3e-1 / 9.6e-2 (ε = 1 / 10, H = 7), 6.9e-2 / 6.0e-2 (H = 15),
    // 3.5e-2 / 3.3e-2 (H = 31), first order in 1/H. ε is not invisible at
    // finite H: the converged solution moves with ε by 3.7e-2, 8.7e-3, 1.9e-3
    // (H = 7, 15, 31), second order in 1/H and below the truncation error; a
    // contact that never slips is independent of ε to round-off (test above).
    use stickslip::integrate::{solve as integrate, Dopri5, Output, SolveOptions, Tolerances};
    let w = 1.1;
    let make = || {
        let slider = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
        let c = Contact::grounded(0, 0.05, slider).unwrap();
        let m = Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap();
        MechanicalSystem::new(m, vec![c], Harmonic::uniform(0.1, w).unwrap()).unwrap()
    };
    let sys = make();
    let period = std::f64::consts::TAU / w;
    let n = 4096;
    let t_end = 400.0 * period;
    let grid: Vec<f64> = (0..=n)
        .map(|j| t_end - period + period * j as f64 / n as f64)
        .collect();
    let y0 = sys.state(0.0, &[0.0], &[0.0]).unwrap();
    let mut dopri = Dopri5::new(Tolerances::new(1e-11, 1e-13).unwrap());
    let opts = SolveOptions::new(Output::Grid(grid.clone())).max_steps(10_000_000);
    let traj = integrate(&sys, &mut dopri, &y0, (0.0, t_end), &opts).unwrap();
    let xi = sys.position_index(0);
    let (mut c1, mut s1) = (0.0, 0.0);
    for (j, &t) in grid.iter().enumerate().take(n) {
        let x = traj.state(j)[xi];
        c1 += 2.0 / n as f64 * x * (w * t).cos();
        s1 += 2.0 / n as f64 * x * (w * t).sin();
    }
    println!("time domain: ({c1:.8}, {s1:.8})");
    let forcing = HarmonicForcing::new().sine(1, vec![0.1]).unwrap();
    let mut errors = Vec::new();
    for (h, n_t) in [(7usize, 256usize), (15, 1024), (31, 4096)] {
        let mut q = Vec::new();
        for eps in [1.0, 10.0] {
            let mut hb =
                HarmonicBalance::new(make(), forcing.clone(), Harmonics::up_to(h).unwrap(), n_t)
                    .unwrap()
                    .with_dlft_penalty(eps)
                    .unwrap();
            let x = solve(&mut hb, w);
            q.push(hb.harmonic(&x, 0, 1));
        }
        let e: Vec<f64> = q
            .iter()
            .map(|&(a, b)| (c1 - a).hypot(s1 - b) / c1.hypot(s1))
            .collect();
        let spread = (q[0].0 - q[1].0).hypot(q[0].1 - q[1].1) / c1.hypot(s1);
        println!(
            "H = {h}: Q1 (ε = 1) {:?}, (ε = 10) {:?}; errors {e:?}, ε spread {spread:.2e}",
            q[0], q[1]
        );
        errors.push((e[0].max(e[1]), spread));
    }
    assert!(errors[2].0 < 0.04, "{errors:?}");
    for k in 0..2 {
        // error first order, ε spread second order in 1/H
        assert!(errors[k].0 > 1.7 * errors[k + 1].0, "{errors:?}");
        assert!(errors[k].1 > 3.5 * errors[k + 1].1, "{errors:?}");
    }
    for (e, spread) in &errors {
        assert!(spread < e, "{errors:?}");
    }
}

#[test]
fn dlft_frequency_response_and_bad_input() {
    use stickslip::continuation::{ContinuationSettings, StopReason};
    // a curve through stick–slip over Ω ∈ [0.6, 1.6]: continuation passes the
    // piecewise-smooth DLFT residual; the peak lies between the sliding (K = 1)
    // and the stuck (held mass) limits, and no Hill stability is claimed
    let mut hb = oscillator(0.05, 0.02, 0.1, None, 5, 128);
    // the start point by the line-searched Newton (the continuation's start
    // corrector is a plain Newton)
    let x0 = solve(&mut hb, 0.6);
    let settings = ContinuationSettings::new((0.6, 1.6), 0.02)
        .unwrap()
        .max_points(2000);
    let branch = hb.frequency_response(&x0, 0.6, &settings).unwrap();
    assert_eq!(branch.stop, StopReason::ParameterBound);
    let (pw, pa) = branch
        .points
        .iter()
        .map(|p| (p.p, hb.amplitude(&p.x, 0, 1)))
        .fold((0.0, 0.0), |m, v| if v.1 > m.1 { v } else { m });
    // sliding limit: a linear oscillator with the equivalent damping 4F/(πΩX)
    // at resonance, X = (F0 − 4F/π)/(cΩ) = (0.1 − 0.0637)/0.02 = 1.817
    let bound = (0.1 - 4.0 * 0.05 / std::f64::consts::PI) / 0.02;
    println!("peak |Q1| {pa} at Ω = {pw}; first-harmonic slip estimate {bound}");
    assert!((pw - 1.0).abs() < 0.02 && (pa - bound).abs() < 0.05 * bound);
    assert!(branch.points.iter().all(|p| p.stable.is_none()));

    // bad input: non-positive penalty, Hill, cyclic reduction, coupled
    // directions, a moving belt (a Stribeck drop is accepted: tests below)
    let mut hb = oscillator(0.05, 0.02, 0.1, None, 3, 32);
    assert!(oscillator(0.05, 0.02, 0.1, None, 3, 32)
        .with_dlft_penalty(0.0)
        .is_err());
    let x = solve(&mut hb, 1.1);
    assert!(matches!(
        hb.floquet_exponents(&x, 1.1),
        Err(Error::Unsupported { .. })
    ));
    let law = || CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
    let m2 = || {
        Matrices::new(
            DMatrix::identity(2, 2),
            DMatrix::identity(2, 2) * 0.02,
            DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 1.0]),
        )
        .unwrap()
    };
    let f2 = || HarmonicForcing::new().cosine(1, vec![0.0, 0.1]).unwrap();
    let coupled = vec![
        Contact::grounded(0, 0.1, law()).unwrap(),
        Contact::new(vec![(0, 1.0), (1, -1.0)], 0.1, law()).unwrap(),
    ];
    let sys = MechanicalSystem::new(m2(), coupled, Zero).unwrap();
    let err = HarmonicBalance::new(sys, f2(), Harmonics::up_to(3).unwrap(), 32).unwrap_err();
    assert!(matches!(err, Error::Unsupported { .. }), "{err}");
    let orthogonal = vec![
        Contact::grounded(0, 0.1, law()).unwrap(),
        Contact::grounded(1, 0.1, law()).unwrap(),
    ];
    let sys = MechanicalSystem::new(m2(), orthogonal, Zero).unwrap();
    assert!(HarmonicBalance::new(sys, f2(), Harmonics::up_to(3).unwrap(), 32).is_ok());
    let f1 = HarmonicForcing::new().cosine(1, vec![0.1]).unwrap();
    let belt = Contact::grounded(0, 0.1, law())
        .unwrap()
        .with_surface_velocity(0.3)
        .unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap(),
        vec![belt],
        Zero,
    )
    .unwrap();
    let err = HarmonicBalance::new(sys, f1, Harmonics::up_to(3).unwrap(), 32).unwrap_err();
    assert!(matches!(err, Error::Unsupported { .. }), "{err}");
}

#[test]
fn penalty_dependence_is_the_same_as_pyharms_dlft() {
    // The ε-dependence at finite H is inherent to truncated DLFT, not a
    // defect of this implementation: pyHarm 1.2.2 (`DLFTFriction`, Nacivet's
    // prediction −R_lin/n_sub + ε X and the same stick/slip correction march)
    // gives the same numbers. Its grounded contact counts the ground as a
    // second substructure (n_sub = 2, prediction −R_lin/2), so the peer
    // model is two identical oscillators ẍ_i + 0.02 ẋ_i + x_i ± λ = ±0.1 sin Ωt
    // with the Coulomb contact (limit 0.05) on u = x₀ − x₁ between them, where
    // n_sub = 2 is right (here wᵀw = 2 plays its part). Numbers: Q1 of x₀ from
    // `benches/peers/pyharm/dlft_penalty.py` (model "antiphase_pair",
    // residual ≤ 7e-14), Ω = 1.1; the ε spreads 4.1e-2 (H = 7) and 1.2e-2
    // (H = 15) fall like 1/H², as ours do.
    let pyharm = [
        (
            7usize,
            256usize,
            1.0,
            (-0.2594253770118164, -0.25678000445595867),
        ),
        (7, 256, 10.0, (-0.24940110751006542, -0.2457453669847977)),
        (15, 1024, 1.0, (-0.2460137632446033, -0.24348805727733605)),
        (15, 1024, 10.0, (-0.24324545238852774, -0.24039723303269642)),
    ];
    for (h, n_t, eps, (a, b)) in pyharm {
        let law = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
        let contact = Contact::new(vec![(0, 1.0), (1, -1.0)], 0.05, law).unwrap();
        let mats = Matrices::diagonal(&[1.0, 1.0], &[0.02, 0.02], &[1.0, 1.0]).unwrap();
        let sys = MechanicalSystem::new(mats, vec![contact], Zero).unwrap();
        let forcing = HarmonicForcing::new().sine(1, vec![0.1, -0.1]).unwrap();
        let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), n_t)
            .unwrap()
            .with_dlft_penalty(eps)
            .unwrap();
        let x = solve(&mut hb, 1.1);
        let (c, s) = hb.harmonic(&x, 0, 1);
        let err = (c - a).hypot(s - b) / a.hypot(b);
        println!("H = {h}, ε = {eps}: Q1 ({c:.12}, {s:.12}), pyHarm ({a:.12}, {b:.12}), {err:.1e}");
        assert!(err < 1e-9, "H = {h}, ε = {eps}: {err:e}");
    }
}

/// Six sectors of (blade 2j, damper 2j + 1): M = diag(1, 0.2), C = 0.02 I,
/// blades grounded (1) and coupled to their neighbours (0.3), damper j tied to
/// blade j (0.5) and in exact Coulomb contact (limit 0.02, DLFT) with blade
/// j + 1, across the sector boundary; a 1-ND running wave 0.3 cos(Ωt − jΔφ)
/// on the blades.
fn dlft_ring(h: usize, n_t: usize) -> (Hb, f64) {
    let nb = 6;
    let n = 2 * nb;
    let mut k = DMatrix::zeros(n, n);
    let mut spring = |a: usize, b: Option<usize>, v: f64| {
        k[(a, a)] += v;
        if let Some(b) = b {
            k[(b, b)] += v;
            k[(a, b)] -= v;
            k[(b, a)] -= v;
        }
    };
    for j in 0..nb {
        spring(2 * j, None, 1.0);
        spring(2 * j, Some(2 * ((j + 1) % nb)), 0.3);
        spring(2 * j, Some(2 * j + 1), 0.5);
    }
    let mass: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1.0 } else { 0.2 }).collect();
    let mats = Matrices::new(
        DMatrix::from_diagonal(&nalgebra::DVector::from_vec(mass)),
        DMatrix::identity(n, n) * 0.02,
        k,
    )
    .unwrap();
    let law = || CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
    let contacts = (0..nb)
        .map(|j| Contact::between(2 * j + 1, 2 * ((j + 1) % nb), 0.02, law()).unwrap())
        .collect();
    let sys = MechanicalSystem::new(mats, contacts, Zero).unwrap();
    let step = std::f64::consts::TAU / nb as f64;
    let (mut fc, mut fs) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..nb {
        let (sn, cs) = (j as f64 * step).sin_cos();
        fc[2 * j] = 0.3 * cs;
        fs[2 * j] = -0.3 * sn;
    }
    let forcing = HarmonicForcing::new()
        .cosine(1, fc)
        .unwrap()
        .sine(1, fs)
        .unwrap();
    (
        // ε = 1: the default (largest K_ii, 1.8) stalls the line search at Ω = 0.8
        HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), n_t)
            .unwrap()
            .with_dlft_penalty(1.0)
            .unwrap(),
        step,
    )
}

#[test]
fn dlft_cyclic_reduction_equals_the_full_ring() {
    // N_t a multiple of the sector count (the grid is invariant under the
    // sector shift): the one-sector DLFT solution is the full-N one
    for w in [0.8, 1.1, 1.4] {
        let (mut full, step) = dlft_ring(5, 96);
        let xf = solve(&mut full, w);
        let (red, _) = dlft_ring(5, 96);
        let mut red = red.with_cyclic_symmetry(2, step).unwrap();
        assert_eq!(red.unknowns(), 22);
        let xr = solve(&mut red, w);
        let layout = full.layout().to_vec();
        let mut diff = 0.0_f64;
        for b in 0..layout.len() {
            for l in 0..2 {
                diff = diff.max((xf[b * 12 + l] - xr[b * 2 + l]).abs());
            }
        }
        // the contact slips (not a linear problem in disguise): the damper's
        // motion relative to the next blade has a first harmonic
        let rel = {
            let (c0, s0) = full.harmonic(&xf, 1, 1);
            let (c1, s1) = full.harmonic(&xf, 2, 1);
            (c0 - c1).hypot(s0 - s1)
        };
        println!("Ω = {w}: full against one sector {diff:.1e}, relative slip |U1| {rel:.3e}");
        assert!(diff < 1e-10, "Ω = {w}: {diff:e}");
        assert!(rel > 1e-3, "Ω = {w}: the contact does not slip ({rel:e})");
    }
    // the reduced Jacobian is the derivative of the reduced residual (off the
    // solution; the DLFT force is piecewise smooth)
    let (red, step) = dlft_ring(3, 48);
    let mut red = red.with_cyclic_symmetry(2, step).unwrap();
    let w = 1.1;
    let x0 = solve(&mut red, w);
    let x: Vec<f64> = x0
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (i as f64 * 1.3).sin())
        .collect();
    let nu = red.unknowns();
    let mut fx = DMatrix::zeros(nu, nu);
    let mut fp = vec![0.0; nu];
    red.jacobian(&x, w, &mut fx, &mut fp).unwrap();
    let scale = fx.amax();
    let (mut rp, mut rm) = (vec![0.0; nu], vec![0.0; nu]);
    for k in 0..=nu {
        let h = 1e-7;
        let (mut xp, mut xm) = (x.clone(), x.clone());
        let (mut op, mut om) = (w, w);
        if k < nu {
            xp[k] += h;
            xm[k] -= h;
        } else {
            op += h;
            om -= h;
        }
        red.residual(&xp, op, &mut rp).unwrap();
        red.residual(&xm, om, &mut rm).unwrap();
        for i in 0..nu {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let an = if k < nu { fx[(i, k)] } else { fp[i] };
            assert!(
                (fd - an).abs() <= 1e-6 * scale,
                "entry ({i}, {k}): finite difference {fd}, analytic {an}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// DLFT with a Stribeck drop
// ---------------------------------------------------------------------------

/// `ẍ + 0.02 ẋ + x + λ = f sin Ωt` with a grounded set-valued contact of
/// normal load `N = 0.05` on the Stribeck curve
/// `g(v) = f_d + (f_s − f_d) e^{−(|v|/v_s)²}`, `f_s = 1`, `f_d = 0.6`,
/// `v_s = 0.1`: static limit 0.05, kinetic force 0.03 in fast slip.
fn stribeck_system<E: Excitation>(excitation: E) -> MechanicalSystem<CoulombStribeck, E> {
    let law = CoulombStribeck::new(Stribeck::new(1.0, 0.6, 0.1, 2.0).unwrap());
    let c = Contact::grounded(0, 0.05, law).unwrap();
    let m = Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap();
    MechanicalSystem::new(m, vec![c], excitation).unwrap()
}

fn stribeck_hb(h: usize, n_t: usize, eps: f64) -> Hb {
    let forcing = HarmonicForcing::new().sine(1, vec![0.1]).unwrap();
    HarmonicBalance::new(
        stribeck_system(Zero),
        forcing,
        Harmonics::up_to(h).unwrap(),
        n_t,
    )
    .unwrap()
    .with_dlft_penalty(eps)
    .unwrap()
}

/// Newton on the Stribeck DLFT residual from `x0`, required to converge to
/// `‖R‖_∞ ≤ 10⁻¹⁰`: `solve` freezes the stick/slip set once it repeats and
/// reports a solution only if the free march at `X` takes that set. The
/// solution, its residual recomputed here by the public (free) `residual`,
/// and the iterations.
fn solve_stribeck(hb: &mut Hb, x0: &[f64], w: f64) -> (Vec<f64>, f64, usize) {
    let settings = NewtonSettings::default()
        .tolerance(1e-10)
        .unwrap()
        .max_iterations(100);
    let sol = match hb.solve(x0, w, &settings) {
        Ok(s) => s,
        Err(f) => panic!("{f}: history {:?}", f.history),
    };
    assert!(sol.residual <= 1e-10, "{}", sol.residual);
    let mut r = vec![0.0; hb.unknowns()];
    hb.residual(&sol.x, w, &mut r).unwrap();
    let free = r.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    println!("  free residual {free:.1e} (solution {:.1e})", sol.residual);
    (sol.x, sol.residual, sol.iterations)
}

/// `x` of a lower harmonic set padded with zeros for `hb`'s layout.
fn pad(hb: &Hb, lower: &Hb, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; hb.unknowns()];
    for &c in lower.layout() {
        if let (Some(i), Some(j)) = (hb.index(0, c), lower.index(0, c)) {
            out[i] = x[j];
        }
    }
    out
}

#[test]
fn dlft_stribeck_jacobian_matches_finite_differences() {
    // the kinetic force depends on the slip velocity of U = wᵀX: its
    // derivative (and the anchor's, carried through the following stick)
    // must be in the Jacobian, in X and in Ω
    let mut hb = stribeck_hb(5, 128, 1.0);
    let w = 1.1;
    let x0 = hb.linear_guess(w).unwrap();
    let (x, res, its) = solve_stribeck(&mut hb, &x0, w);
    println!("H = 5, N_t = 128: residual {res:.1e} after {its} iterations");
    let x: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * (i as f64).sin())
        .collect();
    common::check_hb_jacobian(&mut hb, &x, w, 1e-7, 1e-6);
}

#[test]
fn dlft_stribeck_never_slipping_is_the_stuck_oscillator_for_any_penalty() {
    // a held contact sees only the static limit: with N f_s above the
    // largest holding force the DLFT solution is the constrained linear one
    // (dof 0 held, dof 1: ẍ + 0.02 ẋ + x = 0.1 cos Ωt), independent of ε and
    // of the kinetic curve
    assert_held_contact_gives_the_constrained_oscillator(
        Stribeck::new(1.0, 0.2, 0.1, 2.0).unwrap(),
        &[0.5, 0.9, 1.2],
    );
}

#[test]
fn dlft_stribeck_converges_to_event_driven_integration() {
    // ẍ + 0.02 ẋ + x + λ = 0.1 sin Ωt, Ω = 1.1, the set-valued Stribeck
    // contact of `stribeck_system` (sticks and slips every half period): the
    // steady state of the event-driven MechanicalSystem (Dopri5, 400 periods;
    // stick while |holding force| ≤ N f_s, slip at N g(v) sgn v) against DLFT
    // with the Stribeck march as H grows, for two penalties a decade apart:
    // each HB solve must converge (no last iterate of a failed Newton).
    let w = 1.1;
    let ((c1, s1), (c3, s3), drift) = stribeck_time_domain(w);
    println!(
        "time domain: Q1 ({c1:.8}, {s1:.8}), Q3 ({c3:.8}, {s3:.8}); period-to-period change {drift:.1e}"
    );
    let a1 = c1.hypot(s1);
    // a periodic steady state (the oracle is meaningful)
    assert!(drift < 1e-8);
    let mut rows = Vec::new();
    let mut previous: Vec<Option<(Hb, Vec<f64>)>> = vec![None, None];
    for (h, n_t) in [(7usize, 256usize), (15, 1024), (31, 4096)] {
        let mut q = Vec::new();
        for (k, eps) in [1.0, 10.0].into_iter().enumerate() {
            let mut hb = stribeck_hb(h, n_t, eps);
            // from the solution at the lower H (the linear guess at H = 7)
            let x0 = match &previous[k] {
                Some((lower, x)) => pad(&hb, lower, x),
                None => hb.linear_guess(w).unwrap(),
            };
            let (x, res, its) = solve_stribeck(&mut hb, &x0, w);
            println!("H = {h}, ε = {eps}: residual {res:.1e} after {its} iterations");
            q.push((hb.harmonic(&x, 0, 1), hb.harmonic(&x, 0, 3)));
            previous[k] = Some((hb, x));
        }
        let e1: Vec<f64> = q
            .iter()
            .map(|&((a, b), _)| (c1 - a).hypot(s1 - b) / a1)
            .collect();
        let e3: Vec<f64> = q
            .iter()
            .map(|&(_, (a, b))| (c3 - a).hypot(s3 - b) / a1)
            .collect();
        let spread = (q[0].0 .0 - q[1].0 .0).hypot(q[0].0 .1 - q[1].0 .1) / a1;
        println!(
            "H = {h}: Q1 (ε = 1) {:?}, (ε = 10) {:?}; Q1 errors {e1:?}, Q3 errors {e3:?}, \
             ε spread {spread:.2e}",
            q[0].0, q[1].0
        );
        rows.push((e1[0].max(e1[1]), e3[0].max(e3[1]), spread));
    }
    // measured (every solve converged, ‖R‖_∞ ≤ 1e-10 on its active set):
    // Q1 errors 9.4e-2, 5.0e-2, 2.8e-2 (H = 7, 15, 31; first order in 1/H,
    // as with Coulomb), Q3 errors 2.0e-3, 1.1e-3, 6.0e-4; ε spreads 1.7e-2,
    // 1.5e-3, 1.6e-3 (not falling from H = 15 to 31, unlike Coulomb: the slip
    // hysteresis at onset samples leaves that much freedom; 17x below the
    // truncation error). The free residual at the solution (the march
    // without the hysteresis) is the solution's at H = 7 and for ε = 10 at
    // H = 15; 5.3e-5 (H = 15, ε = 1), 8.9e-4 and 2.9e-6 (H = 31, ε = 1, 10).
    for k in 0..2 {
        // the truncation error falls as H grows
        assert!(rows[k].0 > 1.5 * rows[k + 1].0, "{rows:?}");
        assert!(rows[k].1 > 1.5 * rows[k + 1].1, "{rows:?}");
    }
    for (e1, e3, spread) in &rows {
        // ε moves the solution by less than the truncation error
        assert!(spread < e1, "{rows:?}");
        assert!(e3 < e1, "{rows:?}");
    }
    assert!(
        rows[1].2 < 0.2 * rows[1].0 && rows[2].2 < 0.2 * rows[2].0,
        "{rows:?}"
    );
    assert!(rows[2].0 < 0.05, "{rows:?}");
    // the static limit alone does not give this response: a Coulomb contact
    // at N f_s = 0.05 is 3.2e-1 away in Q1. A Coulomb contact at the fast
    // kinetic force 0.03 is 2.7e-2 (Q1) and 7.2e-4 (Q3) away, the size of
    // the H = 31 truncation error: this case does not separate the drop from
    // kinetic Coulomb friction beyond that (printed, not asserted)
    for limit in [0.05, 0.03] {
        let slider = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
        let c = Contact::grounded(0, limit, slider).unwrap();
        let m = Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap();
        let sys = MechanicalSystem::new(m, vec![c], Zero).unwrap();
        let forcing = HarmonicForcing::new().sine(1, vec![0.1]).unwrap();
        let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(31).unwrap(), 4096)
            .unwrap()
            .with_dlft_penalty(1.0)
            .unwrap();
        let x = solve(&mut hb, w);
        let (a, b) = hb.harmonic(&x, 0, 1);
        let (a3, b3) = hb.harmonic(&x, 0, 3);
        let d1 = (c1 - a).hypot(s1 - b) / a1;
        let d3 = (c3 - a3).hypot(s3 - b3) / a1;
        println!(
            "Coulomb limit {limit}: Q1 ({a:.8}, {b:.8}), Q3 ({a3:.8}, {b3:.8}); \
             {d1:.2e}, {d3:.2e} from the Stribeck steady state"
        );
        if limit == 0.05 {
            assert!(d1 > 5.0 * rows[2].0, "{d1:e}, {d3:e} against {rows:?}");
        }
    }
}

// ---------------------------------------------------------------------------
// DLFT in the forcing and the normal-load factor
// ---------------------------------------------------------------------------

/// `∂R/∂p` of `hb` as a continuation problem in `parameter` at `(x, p)`
/// against central differences of its residual in `p` (step 1e-6); `∂R/∂X`
/// against `hb.jacobian` at the same point.
fn check_parameter_derivative<L: FrictionLaw>(
    hb: &mut HarmonicBalance<L, Zero>,
    parameter: stickslip::hb::Parameter,
    x: &[f64],
    p: f64,
    tol: f64,
) {
    use stickslip::continuation::ContinuationProblem;
    let nu = hb.unknowns();
    let (mut fx, mut fp) = (DMatrix::zeros(nu, nu), vec![0.0; nu]);
    let (mut rp, mut rm) = (vec![0.0; nu], vec![0.0; nu]);
    let step = 1e-6;
    {
        let mut prob = hb.in_parameter(parameter);
        prob.jacobian(x, p, &mut fx, &mut fp).unwrap();
        prob.residual(x, p + step, &mut rp).unwrap();
        prob.residual(x, p - step, &mut rm).unwrap();
    }
    let scale = fp.iter().fold(1e-3_f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0_f64;
    for i in 0..nu {
        let fd = (rp[i] - rm[i]) / (2.0 * step);
        worst = worst.max((fd - fp[i]).abs());
        assert!(
            (fd - fp[i]).abs() <= tol * scale,
            "{parameter:?}, p = {p}: row {i}: central difference {fd}, analytic {}",
            fp[i]
        );
    }
    println!("{parameter:?}, p = {p}: |∂R/∂p| {scale:.3e}, worst difference {worst:.1e}");
    assert!(
        scale > 1e-2,
        "{parameter:?}: the derivative is trivially small"
    );
}

/// Two contacts on dof 0 of `ẍ + 0.02 ẋ + x + λ_J + λ_D = 0.1 sin Ωt`: a
/// Jenkins contact (stiffness 0.5, limit 0.02) and a set-valued contact
/// (limit `limit`, DLFT; Stribeck drop if `stribeck`): the Jenkins force is
/// in the rest of the residual the DLFT prediction is taken from, so its
/// load derivative moves the prediction.
fn two_contacts(stribeck: bool, h: usize, n_t: usize) -> Hb {
    let curve = if stribeck {
        Stribeck::new(1.0, 0.6, 0.1, 2.0).unwrap()
    } else {
        Stribeck::coulomb(1.0).unwrap()
    };
    let jenkins = Contact::grounded(
        0,
        0.02,
        CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap()),
    )
    .unwrap()
    .with_tangential_stiffness(0.5)
    .unwrap();
    let dlft = Contact::grounded(0, 0.03, CoulombStribeck::new(curve)).unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap(),
        vec![jenkins, dlft],
        Zero,
    )
    .unwrap();
    let forcing = HarmonicForcing::new().sine(1, vec![0.1]).unwrap();
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), n_t)
        .unwrap()
        .with_dlft_penalty(1.0)
        .unwrap()
}

#[test]
fn dlft_forcing_and_load_derivatives_match_central_differences() {
    // R(X, q) with q the forcing factor (R_o ∋ −q F_ex moves the prediction)
    // or the normal-load factor (slip forces ∝ q, stick samples carry their
    // anchor's, the Jenkins force in R_o ∝ q in slip): the analytic ∂R/∂q
    // against central differences, off the solution (piecewise smooth), for
    // the Coulomb and the Stribeck DLFT and a point where the contact sticks
    // and slips
    use stickslip::hb::Parameter;
    let w = 1.1;
    let mut cases: Vec<(&str, Hb)> = vec![
        ("Coulomb", oscillator(0.05, 0.02, 0.1, None, 5, 128)),
        ("Stribeck", stribeck_hb(5, 128, 1.0)),
        ("Jenkins + Coulomb", two_contacts(false, 5, 128)),
        ("Jenkins + Stribeck", two_contacts(true, 5, 128)),
    ];
    for (name, hb) in cases.iter_mut() {
        let x0 = hb.linear_guess(w).unwrap();
        let x = match hb.solve(&x0, w, &NewtonSettings::default().max_iterations(100)) {
            Ok(s) => s.x,
            Err(f) => panic!("{name}: {f}"),
        };
        let x: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| v + 1e-4 * (i as f64).sin())
            .collect();
        println!("{name}:");
        for p in [1.0, 1.3] {
            check_parameter_derivative(hb, Parameter::ForcingScale { omega: w }, &x, p, 1e-6);
            check_parameter_derivative(hb, Parameter::NormalLoadScale { omega: w }, &x, p, 1e-6);
        }
    }
}

#[test]
fn dlft_load_and_forcing_continuation_matches_standalone_solves() {
    // the branch in the forcing factor s (forcing 0.1 s) and in the load
    // factor s (limit 0.05 s) of the Coulomb DLFT oscillator at Ω = 1.1,
    // from s = 1 up to 2.5 and down to 0.7 (the load: 0.5 to 1.4): every point against a standalone
    // solve of the system with that forcing or limit, from the s = 1 solution.
    // (Below s = 0.5 in the forcing the held mass sees a holding force
    // 0.1 s < 0.05 and sticks for good, X = 0: the corrector measured stops
    // at that corner, s = 0.49994; and the standalone line-searched Newton
    // measured fails at s = 0.565, so the range ends at 0.7.)
    use stickslip::continuation::{ContinuationSettings, Direction, StopReason};
    use stickslip::hb::Parameter;
    let w = 1.1;
    let settings = NewtonSettings::default()
        .tolerance(1e-12)
        .unwrap()
        .max_iterations(100);
    for load in [false, true] {
        let mut hb = oscillator(0.05, 0.02, 0.1, None, 5, 128);
        let x0 = solve(&mut hb, w);
        let parameter = if load {
            Parameter::NormalLoadScale { omega: w }
        } else {
            Parameter::ForcingScale { omega: w }
        };
        for direction in [Direction::Increasing, Direction::Decreasing] {
            // the load factor: the contact sticks for good from s = 2 (limit
            // 0.1), the standalone Newton measured fails at s = 1.735
            let range = if load { (0.5, 1.4) } else { (0.7, 2.5) };
            let cs = ContinuationSettings::new(range, 0.02)
                .unwrap()
                .max_points(2000)
                .direction(direction);
            let branch = hb.continue_in(parameter, &x0, 1.0, &cs).unwrap();
            let last = branch.points.last().map_or(f64::NAN, |p| p.p);
            assert_eq!(
                branch.stop,
                StopReason::ParameterBound,
                "{parameter:?} {direction:?}: stopped at s = {last}"
            );
            let mut worst = 0.0_f64;
            for pt in branch.points.iter().step_by(2) {
                let (limit, f) = if load {
                    (0.05 * pt.p, 0.1)
                } else {
                    (0.05, 0.1 * pt.p)
                };
                let mut alone = oscillator(limit, 0.02, f, None, 5, 128);
                let sol = alone
                    .solve(&x0, w, &settings)
                    .unwrap_or_else(|e| panic!("{parameter:?}, s = {}: {e}", pt.p));
                let d = max_diff(&pt.x, &sol.x);
                worst = worst.max(d / sol.x.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
            }
            let (lo, hi) = branch
                .points
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.p), b.max(p.p)));
            println!(
                "{parameter:?} {direction:?}: {} points over s ∈ [{lo:.3}, {hi:.3}], \
                 worst relative difference to standalone solves {worst:.1e}",
                branch.points.len()
            );
            assert!(worst < 1e-8, "{parameter:?}: {worst:e}");
        }
    }
}

#[test]
#[ignore = "a survey (33 solves up to H = 15), printed for docs/frequency-domain.md"]
fn dlft_stribeck_solve_survey_over_frequency() {
    // the Stribeck oscillator of `stribeck_system`, ε = 1, each Ω solved from
    // its linear guess (100 iterations): which solves converge; a failure
    // must be a NoConvergence with its last iterate, never another error
    let mut failures = 0;
    for (h, n_t) in [(5usize, 128usize), (7, 256), (15, 1024)] {
        let mut line = String::new();
        for k in 0..11 {
            let w = 0.6 + 0.1 * k as f64;
            let mut hb = stribeck_hb(h, n_t, 1.0);
            let x0 = hb.linear_guess(w).unwrap();
            let settings = NewtonSettings::default().max_iterations(100);
            match hb.solve(&x0, w, &settings) {
                Ok(s) => line += &format!(" {w:.1}: ok ({} it)", s.iterations),
                Err(f) => {
                    assert!(matches!(f.error, Error::NoConvergence { .. }), "{f}");
                    assert_eq!(f.x.len(), hb.unknowns());
                    failures += 1;
                    line += &format!(
                        " {w:.1}: FAIL ({:.0e}, {} it: {})",
                        f.residual, f.iterations, f.error
                    );
                }
            }
        }
        println!("H = {h}:{line}");
    }
    println!("{failures} of 33 solves did not converge");
    // measured: 0 of 33 with the drop homotopy of `solve` (before it, 5:
    // H = 7 at Ω = 1.2; H = 15 at Ω = 1.2, 1.3, 1.4, 1.6)
    assert_eq!(failures, 0);
}

/// Steady-state harmonics 1 and 3, `(Qc, Qs)` each, of the event-driven
/// integration of the Stribeck oscillator of `stribeck_system` at `Ω = w`
/// (Dopri5, 400 periods, the last two periods sampled 4096 times each; stick
/// while |holding force| ≤ N f_s, slip at N g(v) sgn v), and the first
/// harmonic's period-to-period change relative to `|Q1|`.
fn stribeck_time_domain(w: f64) -> ((f64, f64), (f64, f64), f64) {
    use stickslip::integrate::{solve as integrate, Dopri5, Output, SolveOptions, Tolerances};
    let sys = stribeck_system(Harmonic::uniform(0.1, w).unwrap());
    let period = std::f64::consts::TAU / w;
    let n = 4096;
    let t_end = 400.0 * period;
    let grid: Vec<f64> = (0..=2 * n)
        .map(|j| t_end - 2.0 * period + period * j as f64 / n as f64)
        .collect();
    let y0 = sys.state(0.0, &[0.0], &[0.0]).unwrap();
    let mut dopri = Dopri5::new(Tolerances::new(1e-11, 1e-13).unwrap());
    let opts = SolveOptions::new(Output::Grid(grid.clone())).max_steps(10_000_000);
    let traj = integrate(&sys, &mut dopri, &y0, (0.0, t_end), &opts).unwrap();
    let xi = sys.position_index(0);
    // harmonic h over the period starting at sample `first`
    let coeffs = |first: usize, h: f64| {
        let (mut c, mut s) = (0.0, 0.0);
        for (j, &t) in grid.iter().enumerate().skip(first).take(n) {
            let x = traj.state(j)[xi];
            c += 2.0 / n as f64 * x * (h * w * t).cos();
            s += 2.0 / n as f64 * x * (h * w * t).sin();
        }
        (c, s)
    };
    let (c1, s1) = coeffs(n, 1.0);
    let (p1, q1) = coeffs(0, 1.0);
    (
        (c1, s1),
        coeffs(n, 3.0),
        (c1 - p1).hypot(s1 - q1) / c1.hypot(s1),
    )
}

/// What [`stribeck_continuation`] measured on one branch.
struct ContinuationCheck {
    /// Points on the branch.
    points: usize,
    /// Points equal to the standalone solve at the same Ω to 1e-8 (relative, max norm).
    same: usize,
    /// Standalone solves (from the linear guess) that failed.
    failed: usize,
    /// Largest relative difference branch against standalone solve.
    worst: f64,
    /// Relative error of Q1 against the event-driven integration at Ω = 0.9 and 1.3.
    errors: [f64; 2],
}

/// The forced response of the Stribeck oscillator (ẍ + 0.02 ẋ + x + λ =
/// 0.1 sin Ωt, set-valued contact with static limit 0.05 and kinetic 0.03
/// in fast slip) traced in Ω from 0.6 across the resonance to 1.6 at `h`
/// harmonics: the corrector freezes the stick/slip set of the predictor and
/// re-checks it at its root (`ContinuationProblem::check_piece`). Every
/// point against a standalone `solve` at the same Ω from the linear guess,
/// and the branch at Ω = 0.9 and 1.3 against the event-driven integration.
/// Asserts that the branch reaches Ω = 1.6 and peaks in (0.8, 1.2).
fn stribeck_continuation(h: usize, n_t: usize) -> ContinuationCheck {
    use stickslip::continuation::{ContinuationSettings, StopReason};
    let mut hb = stribeck_hb(h, n_t, 1.0);
    let w0 = 0.6;
    let x0 = hb.linear_guess(w0).unwrap();
    let (x0, _, _) = solve_stribeck(&mut hb, &x0, w0);
    let cs = ContinuationSettings::new((0.6, 1.6), 0.02)
        .unwrap()
        .max_points(2000);
    let branch = hb.frequency_response(&x0, w0, &cs).unwrap();
    let last = branch.points.last().map_or(f64::NAN, |p| p.p);
    println!(
        "H = {h}: {} points, stop {:?} at Ω = {last}",
        branch.points.len(),
        branch.stop
    );
    assert_eq!(branch.stop, StopReason::ParameterBound, "stopped at {last}");
    let settings = NewtonSettings::default()
        .tolerance(1e-10)
        .unwrap()
        .max_iterations(100);
    let (mut worst, mut failed, mut peak, mut same) = (0.0_f64, 0, (0.0, 0.0), 0);
    for pt in &branch.points {
        let a = hb.amplitude(&pt.x, 0, 1);
        if a > peak.1 {
            peak = (pt.p, a);
        }
        let guess = hb.linear_guess(pt.p).unwrap();
        match hb.solve(&guess, pt.p, &settings) {
            Ok(sol) => {
                let scale = sol.x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                let d = max_diff(&pt.x, &sol.x) / scale;
                if d <= 1e-8 {
                    same += 1;
                } else {
                    println!(
                        "  Ω {:.5}: branch |Q1| {:.6}, standalone {:.6}, relative {d:.1e}",
                        pt.p,
                        a,
                        hb.amplitude(&sol.x, 0, 1)
                    );
                }
                worst = worst.max(d);
            }
            Err(f) => {
                println!("  Ω {:.5}: standalone failed: {f}", pt.p);
                failed += 1
            }
        }
    }
    println!(
        "peak |Q1| {:.5} at Ω = {:.4}; standalone solves: {failed} failed, worst relative \
         difference {worst:.1e}; {same} of {} points equal to 1e-8",
        peak.1,
        peak.0,
        branch.points.len()
    );
    // the branch crosses the resonance of the oscillator (between the
    // stuck-free linear resonance 1 and the frequencies around it)
    assert!(branch.points.first().unwrap().p <= 0.6 + 1e-12 && last >= 1.6 - 1e-12);
    assert!(peak.0 > 0.8 && peak.0 < 1.2, "{peak:?}");
    let mut errors = [0.0; 2];
    for (k, w) in [0.9, 1.3].into_iter().enumerate() {
        // the branch at Ω = w: Newton at fixed Ω from the nearest point
        let near = branch
            .points
            .iter()
            .min_by(|a, b| (a.p - w).abs().total_cmp(&(b.p - w).abs()))
            .unwrap();
        let (x, _, _) = solve_stribeck(&mut hb, &near.x, w);
        let (a, b) = hb.harmonic(&x, 0, 1);
        let ((c1, s1), _, drift) = stribeck_time_domain(w);
        let err = (c1 - a).hypot(s1 - b) / c1.hypot(s1);
        println!("Ω = {w}: HB Q1 ({a:.6}, {b:.6}), time domain ({c1:.6}, {s1:.6}), relative {err:.2e}, drift {drift:.1e}");
        assert!(drift < 1e-8);
        errors[k] = err;
    }
    ContinuationCheck {
        points: branch.points.len(),
        same,
        failed,
        worst,
        errors,
    }
}

#[test]
fn dlft_stribeck_frequency_continuation_matches_standalone_solves_and_integration() {
    let c = stribeck_continuation(5, 128);
    // measured (H = 5, N_t = 128): 63 points; 57 equal the standalone solve
    // to 1e-8; 6 differ by up to 1.1e-2 (relative, max norm): there the two
    // Newton paths end on different stick/slip sets that both pass the
    // march's tests with the slip hysteresis at onset (the same freedom as
    // the ε spread of `dlft_stribeck_converges_to_event_driven_integration`),
    // 10x below the truncation error against integration measured below;
    // every standalone solve converges (2 failed, Ω = 1.357, 1.441, before
    // the drop homotopy of `solve`)
    assert!(c.same * 10 >= 8 * c.points, "{}", c.same);
    assert!(c.failed <= 2, "{}", c.failed);
    assert!(c.worst < 2e-2, "{:e}", c.worst);
    // measured: 1.16e-1 (Ω = 0.9), 2.02e-1 (Ω = 1.3), the H = 5 truncation
    // error (9.4e-2 at H = 7, Ω = 1.1)
    assert!(c.errors.iter().all(|&e| e < 0.25), "{:?}", c.errors);
    // the branch and the standalone solves differ by less than a fifth of
    // the truncation error
    let truncation = c.errors[0].min(c.errors[1]);
    assert!(
        c.worst < 0.2 * truncation,
        "{:e} against {truncation:e}",
        c.worst
    );
}

#[test]
fn dlft_stribeck_frequency_continuation_at_seven_harmonics() {
    // the branch of the H = 5 test at H = 7 (N_t = 256), through the
    // resonance; its error against the event-driven integration must be
    // below the H = 5 errors (1.16e-1, 2.02e-1): the truncation error falls
    let c = stribeck_continuation(7, 256);
    // measured: 57 points to Ω = 1.6, 49 equal the standalone solve to 1e-8,
    // worst 9.7e-3 (both sets pass the tests), no standalone solve fails;
    // against integration 9.19e-2 (Ω = 0.9), 1.53e-1 (Ω = 1.3)
    assert!(c.same * 10 >= 8 * c.points, "{}", c.same);
    assert!(c.failed == 0, "{}", c.failed);
    assert!(
        c.errors[0] < 1.16e-1 && c.errors[1] < 2.02e-1,
        "{:?}",
        c.errors
    );
    let truncation = c.errors[0].min(c.errors[1]);
    assert!(
        c.worst < 0.2 * truncation,
        "{:e} against {truncation:e}",
        c.worst
    );
}

#[test]
fn dlft_stribeck_drop_homotopy_solutions_match_integration_for_two_penalties() {
    // H = 15 (N_t = 1024) at Ω = 1.2 and 1.4, where Newton from the linear
    // guess walks the stick/slip set without converging in 100 iterations
    // and `solve` falls back to the drop homotopy (Coulomb at N f_s first,
    // then the drop raised to the law's): the result is a solution of the
    // exact problem (no parameter of the homotopy left in it), so it must
    // (a) pass the set checks of `solve_stribeck` (residual 1e-10),
    // (b) be independent of ε = 1, 10 within the truncation error and
    // (c) match the event-driven steady state within the H = 15 truncation
    // error (4.9e-2 at Ω = 1.1, `dlft_stribeck_converges_to_event_driven_integration`)
    for w in [1.2, 1.4] {
        let mut q = Vec::new();
        for eps in [1.0, 10.0] {
            let mut hb = stribeck_hb(15, 1024, eps);
            let x0 = hb.linear_guess(w).unwrap();
            let (x, _, it) = solve_stribeck(&mut hb, &x0, w);
            q.push((hb.harmonic(&x, 0, 1), it));
        }
        let ((c1, s1), _, drift) = stribeck_time_domain(w);
        assert!(drift < 1e-8);
        let scale = c1.hypot(s1);
        let err = |(a, b): (f64, f64)| (a - c1).hypot(b - s1) / scale;
        let (e1, e10) = (err(q[0].0), err(q[1].0));
        let spread = (q[0].0 .0 - q[1].0 .0).hypot(q[0].0 .1 - q[1].0 .1) / scale;
        println!(
            "Ω = {w}: iterations {} / {} (ε = 1 / 10); Q1 error {e1:.2e} / {e10:.2e}, ε spread {spread:.2e}",
            q[0].1, q[1].1
        );
        assert!(e1 < 0.1 && e10 < 0.1, "{e1:e} {e10:e}");
        assert!(spread < e1.max(e10), "{spread:e}");
    }
}

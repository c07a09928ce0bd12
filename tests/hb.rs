//! Harmonic balance (`stickslip::hb`): Jacobians against finite differences,
//! the Duffing oracle of NLvib's example 01, Hill stability, the Jenkins
//! element in the AFT, and bad input.

use nalgebra::DMatrix;
use stickslip::continuation::{ContinuationSettings, SpecialKind, StopReason};
use stickslip::hb::{
    Coefficient, CubicSpring, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings,
};
use stickslip::prelude::*;

mod common;

type Hb<L> = HarmonicBalance<L, Zero>;

/// `q̈ + 0.05 q̇ + q + 0.1 q³ = 0.18 cos Ωt` (NLvib, EXAMPLES/01_Duffing/Duffing.m:
/// mu = 1, zeta = 0.05, kappa = 1, gamma = 0.1, P = 0.18).
fn duffing(h: usize, n_t: usize) -> Hb<Arctangent> {
    let m = Matrices::diagonal(&[1.0], &[0.05], &[1.0]).unwrap();
    let sys = MechanicalSystem::new(m, vec![], Zero).unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![0.18]).unwrap();
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), n_t)
        .unwrap()
        .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(0.1).unwrap()))
        .unwrap()
}

/// Central differences of the residual in X and Ω against the analytic Jacobian.
fn check_jacobian<L: FrictionLaw>(hb: &mut Hb<L>, x: &[f64], omega: f64, tol: f64) {
    common::check_hb_jacobian(hb, x, omega, 1e-6, tol);
}

#[test]
fn residual_is_the_galerkin_projection_of_the_equation_of_motion() {
    // X = a single cosine: q = A cos Ωt. Oracle by hand: q³ = A³(3/4 cos + 1/4 cos 3),
    // R_c1 = (1 − Ω²) A + 0.1·¾A³ − 0.18, R_s1 = −0.05 Ω A, R_c3 = 0.1·¼A³, rest 0.
    let mut hb = duffing(3, 16);
    let (a, w) = (1.3, 0.9);
    let mut x = vec![0.0; hb.unknowns()];
    x[hb.index(0, Coefficient::Cos(1)).unwrap()] = a;
    let mut r = vec![0.0; x.len()];
    hb.residual(&x, w, &mut r).unwrap();
    let at = |c| r[hb.index(0, c).unwrap()];
    assert!(
        (at(Coefficient::Cos(1)) - ((1.0 - w * w) * a + 0.075 * a * a * a - 0.18)).abs() < 1e-14
    );
    assert!((at(Coefficient::Sin(1)) - (-0.05 * w * a)).abs() < 1e-14);
    assert!((at(Coefficient::Cos(3)) - 0.025 * a * a * a).abs() < 1e-14);
    for c in [
        Coefficient::Mean,
        Coefficient::Cos(2),
        Coefficient::Sin(2),
        Coefficient::Sin(3),
    ] {
        assert!(at(c).abs() < 1e-14, "{c:?}: {}", at(c));
    }
}

#[test]
fn analytic_jacobians_match_finite_differences() {
    // Duffing, all harmonics, a generic point
    let mut hb = duffing(4, 32);
    let x: Vec<f64> = (0..hb.unknowns())
        .map(|i| 0.3 * ((i as f64) * 1.7).sin() + 0.1)
        .collect();
    check_jacobian(&mut hb, &x, 1.1, 1e-7);

    // two dofs, smooth Stribeck friction between them and to ground, a belt, odd harmonics
    let mats = Matrices::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.1, 2.0]),
        DMatrix::from_row_slice(2, 2, &[0.02, 0.0, 0.0, 0.03]),
        DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 3.0]),
    )
    .unwrap();
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.5, 2.0).unwrap(), 5.0).unwrap();
    let contacts = vec![
        Contact::between(0, 1, 0.7, law).unwrap(),
        Contact::grounded(1, 0.4, law)
            .unwrap()
            .with_surface_velocity(0.2)
            .unwrap(),
    ];
    let sys = MechanicalSystem::new(mats, contacts, Zero).unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![0.5, 0.0]).unwrap();
    let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(3).unwrap(), 64).unwrap();
    let x: Vec<f64> = (0..hb.unknowns())
        .map(|i| 0.4 * ((i as f64) * 0.9).cos())
        .collect();
    check_jacobian(&mut hb, &x, 0.8, 1e-7);

    // LuGre contacts (periodic bristle state), against ground and on a belt
    let g = Stribeck::new(0.4, 0.3, 0.2, 2.0).unwrap();
    let lugre = LuGre::new(g, 50.0, 2.0, 0.1).unwrap();
    let contacts = vec![
        Contact::grounded(0, 0.5, lugre).unwrap(),
        Contact::grounded(0, 0.3, lugre)
            .unwrap()
            .with_surface_velocity(0.3)
            .unwrap(),
    ];
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap(),
        contacts,
        Zero,
    )
    .unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![0.5]).unwrap();
    let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(3).unwrap(), 64).unwrap();
    let x = vec![0.01, 0.8, -0.3, 0.05, 0.04, 0.02, -0.01];
    check_jacobian(&mut hb, &x, 1.2, 1e-6);

    // Jenkins contact (prescribed-motion derivative through stick and slip)
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.3).unwrap());
    let c = Contact::grounded(0, 2.0, slider)
        .unwrap()
        .with_tangential_stiffness(1.5)
        .unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap(),
        vec![c],
        Zero,
    )
    .unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![0.5]).unwrap();
    let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(3).unwrap(), 128).unwrap();
    let x = vec![0.05, 1.2, -0.4, 0.1, 0.05, 0.02, -0.03];
    check_jacobian(&mut hb, &x, 1.3, 1e-6);
}

/// Continues the Duffing curve over Ω ∈ [0.5, 1.6] and returns
/// (peak Ω, peak |Q1|, folds [(Ω, |Q1|)], branch).
fn duffing_curve(
    h: usize,
    n_t: usize,
) -> (
    f64,
    f64,
    Vec<(f64, f64)>,
    stickslip::continuation::Branch,
    Hb<Arctangent>,
) {
    duffing_curve_with_step(h, n_t, 0.05)
}

/// [`duffing_curve`] with the initial continuation step `step`.
fn duffing_curve_with_step(
    h: usize,
    n_t: usize,
    step: f64,
) -> (
    f64,
    f64,
    Vec<(f64, f64)>,
    stickslip::continuation::Branch,
    Hb<Arctangent>,
) {
    let mut hb = duffing(h, n_t)
        .with_peak(0, 1)
        .unwrap()
        .with_stability(true);
    let x0 = hb.linear_guess(0.5).unwrap();
    let settings = ContinuationSettings::new((0.5, 1.6), step)
        .unwrap()
        .tolerance(1e-12)
        .unwrap()
        .max_points(2000);
    let branch = hb.frequency_response(&x0, 0.5, &settings).unwrap();
    assert_eq!(branch.stop, StopReason::ParameterBound);
    let peak = branch
        .special
        .iter()
        .find(|s| s.kind == SpecialKind::Test(0) && s.located)
        .expect("peak located");
    let folds: Vec<(f64, f64)> = branch
        .folds()
        .map(|f| (f.p, hb.amplitude(&f.x, 0, 1)))
        .collect();
    (
        peak.p,
        hb.amplitude(&peak.x, 0, 1),
        folds,
        branch.clone(),
        hb,
    )
}

#[test]
fn duffing_h7_matches_nlvib_example_01() {
    // Oracle (issue 11, NLvib example 01 at H = 7): peak |Q1| = 2.830198 at
    // Ω = 1.268717; folds (1.269602, 2.825017) and (1.115700, 1.081870), to 1e-5.
    let (pw, pa, folds, _, _) = duffing_curve(7, 32);
    println!("peak {pw:.7} {pa:.7}, folds {folds:?}");
    assert!((pw - 1.268717).abs() < 1e-5, "peak Ω {pw}");
    assert!((pa - 2.830198).abs() < 1e-5, "peak amplitude {pa}");
    assert_eq!(folds.len(), 2);
    assert!(
        (folds[0].0 - 1.269602).abs() < 1e-5 && (folds[0].1 - 2.825017).abs() < 1e-5,
        "{folds:?}"
    );
    assert!(
        (folds[1].0 - 1.115700).abs() < 1e-5 && (folds[1].1 - 1.081870).abs() < 1e-5,
        "{folds:?}"
    );
}

#[test]
fn duffing_h15_agrees_with_h7_to_the_oracle_digits() {
    // The NLvib values are printed with 7 significant digits (6 decimals), so
    // "7 digits" is agreement to the printed precision: every value rounds to
    // the printed one, |ours − printed| ≤ 5e-7 (half a unit in the last digit).
    // Measured (H = 15, N_t = 64): peak 1.268716736 / 2.830198059, folds
    // 1.269601956 / 2.825016713 and 1.115700252 / 1.081870323.
    // The truncation error itself is far below that: H = 7 and H = 15 agree to
    // ~1e-12 (the harmonics above 7 carry < 1e-10 of the response), and the
    // located points do not depend on the continuation step (fold bisection
    // and peak location to the corrector tolerance).
    let (pw, pa, folds, _, _) = duffing_curve(15, 64);
    println!("H = 15: peak {pw:.9} {pa:.9}, folds {folds:?}");
    let printed = 5e-7;
    assert!(
        (pw - 1.268717).abs() <= printed && (pa - 2.830198).abs() <= printed,
        "{pw} {pa}"
    );
    assert_eq!(folds.len(), 2);
    assert!(
        (folds[0].0 - 1.269602).abs() <= printed && (folds[0].1 - 2.825017).abs() <= printed,
        "{folds:?}"
    );
    assert!(
        (folds[1].0 - 1.115700).abs() <= printed && (folds[1].1 - 1.081870).abs() <= printed,
        "{folds:?}"
    );
    let (pw7, pa7, folds7, _, _) = duffing_curve(7, 32);
    let (pws, pas, folds_s, _, _) = duffing_curve_with_step(15, 64, 0.013);
    for (label, (w, a, f)) in [
        ("H = 7", (pw7, pa7, &folds7)),
        ("step 0.013", (pws, pas, &folds_s)),
    ] {
        assert!(
            (w - pw).abs() < 1e-9 && (a - pa).abs() < 1e-9,
            "{label}: peak {w} {a} against {pw} {pa}"
        );
        assert_eq!(f.len(), 2, "{label}");
        for (p, q) in f.iter().zip(&folds) {
            assert!(
                (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9,
                "{label}: fold {p:?} against {q:?}"
            );
        }
    }
}

#[test]
fn duffing_h1_matches_the_one_term_closed_form() {
    // One-term HB: A² [(1 − Ω² + ¾κA²)² + (cΩ)²] = F²; its peak (d A/dΩ = 0 on
    // the curve where ∂G/∂Ω = 0) is 2.8416245994 at Ω = 1.2666342318.
    let (pw, pa, folds, _, _) = duffing_curve(1, 8);
    assert!((pw - 1.2666342318).abs() < 1e-9, "peak Ω {pw}");
    assert!((pa - 2.8416245994).abs() < 1e-9, "peak amplitude {pa}");
    // the folds satisfy the closed form too: G(A, Ω) = 0 with ∂G/∂Ω ... checked via G = 0
    for (w, a) in folds {
        let g = a * a * ((1.0 - w * w + 0.075 * a * a).powi(2) + (0.05 * w).powi(2)) - 0.18 * 0.18;
        assert!(
            g.abs() < 1e-10,
            "fold ({w}, {a}) off the closed-form curve: {g}"
        );
    }
}

#[test]
fn hill_stability_of_the_duffing_branch_changes_exactly_at_the_folds() {
    let (_, _, folds, branch, _) = duffing_curve(7, 32);
    let (hi, lo) = (folds[0].0, folds[1].0);
    // arc order: stable up to the first fold, unstable between, stable after the second
    let f1 = branch.folds().next().unwrap().after;
    let f2 = branch.folds().nth(1).unwrap().after;
    for (i, pt) in branch.points.iter().enumerate() {
        let expected = !(i > f1 && i <= f2);
        assert_eq!(
            pt.stable,
            Some(expected),
            "point {i} at Ω = {} (folds at {hi}, {lo})",
            pt.p
        );
    }
    assert!(f2 > f1 + 2, "unstable branch resolved by several points");
}

#[test]
fn newton_solves_at_fixed_frequency_and_reports_failures() {
    let mut hb = duffing(7, 32);
    let x0 = hb.linear_guess(1.0).unwrap();
    let sol = hb.solve(&x0, 1.0, &NewtonSettings::default()).unwrap();
    assert!(sol.residual <= 1e-10 && sol.iterations > 0);
    // one iteration from far away cannot converge: the error says so
    let far = vec![10.0; hb.unknowns()];
    let fail = hb
        .solve(&far, 1.0, &NewtonSettings::default().max_iterations(1))
        .unwrap_err();
    assert!(
        matches!(fail.error, Error::NoConvergence { iterations: 1, .. }),
        "{fail}"
    );
    // the last iterate comes back: one full Newton step from `far` (the line
    // search accepts α = 1 here or a halving), with its residual norm and the
    // history of ‖R‖∞; the residual reported is the one at `fail.x`
    assert_eq!(
        (fail.iterations, fail.history.len(), fail.omega),
        (1, 2, 1.0)
    );
    assert!(fail.x != far && fail.x.iter().all(|v| v.is_finite()));
    let mut r = vec![0.0; hb.unknowns()];
    hb.residual(&fail.x, 1.0, &mut r).unwrap();
    let norm = r.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert_eq!(norm, fail.residual);
    assert!(fail.residual < fail.history[0], "{:?}", fail.history);
    // restarting from the last iterate of a short budget converges to the
    // solution found from the linear guess
    let short = hb
        .solve(&x0, 1.0, &NewtonSettings::default().max_iterations(2))
        .unwrap_err();
    assert_eq!(short.history.len(), 3);
    let again = hb.solve(&short.x, 1.0, &NewtonSettings::default()).unwrap();
    let diff = again
        .x
        .iter()
        .zip(&sol.x)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff < 1e-9 && again.iterations < sol.iterations, "{diff}");
    // a residual that cannot be evaluated: the guess itself comes back
    let bad = hb
        .solve(&far, -1.0, &NewtonSettings::default())
        .unwrap_err();
    assert!(matches!(bad.error, Error::InvalidParameter { .. }), "{bad}");
    assert_eq!(
        (bad.iterations, bad.residual, &bad.x),
        (0, f64::INFINITY, &far)
    );
}

#[test]
fn jenkins_first_harmonic_under_prescribed_displacement() {
    // u = X sin t, spring k_t = 2 in series with a Coulomb slider of limit
    // F_s = N f_s = 3, X = 5. Steady loop (u decreasing from X): λ = F_s − k_t (X − u)
    // until λ = −F_s at τ = π/2 + φ, cos φ = 1 − 2F_s/(k_t X); then −F_s until u = −X;
    // λ(τ + π) = −λ(τ). Then b1 = (1/π)∫λ sin τ = (k_t X/π)(φ − ½ sin 2φ) = k_eq X
    // and a1 = (1/π)∫λ cos τ = (4F_s/π)(1 − F_s/(k_t X)): the dissipated energy
    // ∮λ du = 4F_s(X − F_s/k_t) = π X a1. The force on the structure is −λ:
    // its quadrature (cos) coefficient is −a1 = −2.67380304.
    let (k_t, f_s, xa) = (2.0_f64, 3.0_f64, 5.0_f64);
    let phi = (1.0 - 2.0 * f_s / (k_t * xa)).acos();
    let b1 = k_t / std::f64::consts::PI * (phi - 0.5 * (2.0 * phi).sin()) * xa;
    let a1 = 4.0 * f_s / std::f64::consts::PI * (1.0 - f_s / (k_t * xa));
    assert!((-a1 + 2.67380304).abs() < 1e-8);
    let mut errors = Vec::new();
    for n_t in [1 << 12, 1 << 14, 1 << 16, 1 << 18] {
        let slider = CoulombStribeck::new(Stribeck::coulomb(0.3).unwrap());
        // direction w = +e_0: u = q
        let c = Contact::new(vec![(0, 1.0)], 10.0, slider)
            .unwrap()
            .with_tangential_stiffness(k_t)
            .unwrap();
        let sys = MechanicalSystem::new(
            Matrices::diagonal(&[1.0], &[0.0], &[1.0]).unwrap(),
            vec![c],
            Zero,
        )
        .unwrap();
        let mut hb = HarmonicBalance::new(
            sys,
            HarmonicForcing::new(),
            Harmonics::up_to(1).unwrap(),
            n_t,
        )
        .unwrap();
        let mut x = vec![0.0; 3];
        x[hb.index(0, Coefficient::Sin(1)).unwrap()] = xa;
        let f = hb.nonlinear_forces(&x, 1.0).unwrap();
        let (fc, fs) = (
            f[hb.index(0, Coefficient::Cos(1)).unwrap()],
            f[hb.index(0, Coefficient::Sin(1)).unwrap()],
        );
        errors.push(((fc - a1).abs(), (fs - b1).abs(), f[0].abs()));
    }
    println!("{errors:?}");
    // the same loop against u = X cos t (the phase reference of the
    // MechanicalSystem's Jenkins tests): F_c1 = k_eq X, F_s1 = −a1 = −2.67380304
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.3).unwrap());
    let c = Contact::new(vec![(0, 1.0)], 10.0, slider)
        .unwrap()
        .with_tangential_stiffness(k_t)
        .unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.0], &[1.0]).unwrap(),
        vec![c],
        Zero,
    )
    .unwrap();
    let mut hb = HarmonicBalance::new(
        sys,
        HarmonicForcing::new(),
        Harmonics::up_to(1).unwrap(),
        1 << 18,
    )
    .unwrap();
    let x = vec![0.0, xa, 0.0];
    let f = hb.nonlinear_forces(&x, 1.0).unwrap();
    assert!(
        (f[1] - b1).abs() < 1e-8 && (f[2] + 2.67380304).abs() < 1e-8,
        "{f:?}"
    );
    let last = errors[errors.len() - 1];
    assert!(last.0 < 1e-8 && last.1 < 1e-8 && last.2 < 1e-12, "{last:?}");
    // the sampled loop converges as O(N_t⁻²) (kinks between samples)
    assert!(errors[0].0 / errors[2].0 > 100.0, "{errors:?}");
}

/// One-dof Jenkins oscillator ẍ + 0.02 ẋ + x + λ = 0.1 cos Ωt, k_t = 1.5.
fn jenkins_oscillator(limit_force: f64) -> Hb<CoulombStribeck> {
    let slider = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
    let c = Contact::grounded(0, limit_force, slider)
        .unwrap()
        .with_tangential_stiffness(1.5)
        .unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.02], &[1.0]).unwrap(),
        vec![c],
        Zero,
    )
    .unwrap();
    let forcing = HarmonicForcing::new().cosine(1, vec![0.1]).unwrap();
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(5).unwrap(), 256).unwrap()
}

/// Linear response `(K − Ω² M + iΩC) Q = F` of ẍ + 0.02ẋ + k x = 0.1 cos Ωt.
fn linear_amplitude(k: f64, w: f64) -> f64 {
    0.1 / ((k - w * w).powi(2) + (0.02 * w).powi(2)).sqrt()
}

#[test]
fn jenkins_oscillator_stuck_and_sliding_limits_are_linear_resonances() {
    // stuck (slider never slips): K + k_t = 2.5; sliding (vanishing limit force): K = 1
    for (limit, k, label) in [(1e3, 2.5, "stuck"), (1e-9, 1.0, "sliding")] {
        let mut hb = jenkins_oscillator(limit);
        for w in [0.6, 0.95, 1.0, 1.3, 1.58, 1.7] {
            let x0 = hb.linear_guess(w).unwrap();
            let sol = hb
                .solve(&x0, w, &NewtonSettings::default().tolerance(1e-13).unwrap())
                .unwrap();
            let a = hb.amplitude(&sol.x, 0, 1);
            let lin = linear_amplitude(k, w);
            assert!(
                (a - lin).abs() < 1e-7 * lin.max(1.0),
                "{label} Ω = {w}: HB {a}, linear {lin}"
            );
        }
    }
}

#[test]
fn bad_input_returns_errors() {
    let mut hb = duffing(7, 32);
    let x = vec![0.0; hb.unknowns()];
    let mut r = vec![0.0; hb.unknowns()];
    // non-positive frequency
    assert!(matches!(
        hb.residual(&x, 0.0, &mut r),
        Err(Error::InvalidParameter { name: "omega", .. })
    ));
    assert!(hb.residual(&x, -1.0, &mut r).is_err());
    // wrong lengths
    assert!(matches!(
        hb.residual(&x[1..], 1.0, &mut r),
        Err(Error::DimensionMismatch { .. })
    ));
    // aliasing: 2(2H + 1) = 30 samples needed at H = 7
    let m = Matrices::diagonal(&[1.0], &[0.05], &[1.0]).unwrap();
    let sys: MechanicalSystem<Arctangent, Zero> =
        MechanicalSystem::new(m.clone(), vec![], Zero).unwrap();
    let err = HarmonicBalance::new(
        sys,
        HarmonicForcing::new(),
        Harmonics::up_to(7).unwrap(),
        29,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "time_samples",
                ..
            }
        ),
        "{err}"
    );
    // H = 0 with a friction contact
    let law = Arctangent::new(Stribeck::coulomb(0.3).unwrap(), 10.0).unwrap();
    let sys = MechanicalSystem::new(
        m.clone(),
        vec![Contact::grounded(0, 1.0, law).unwrap()],
        Zero,
    )
    .unwrap();
    let err = HarmonicBalance::new(sys, HarmonicForcing::new(), Harmonics::up_to(0).unwrap(), 4)
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "harmonics",
                ..
            }
        ),
        "{err}"
    );
    // forcing on a harmonic outside the set (odd set, cos 2Ωt)
    let sys: MechanicalSystem<Arctangent, Zero> =
        MechanicalSystem::new(m.clone(), vec![], Zero).unwrap();
    let f = HarmonicForcing::new().cosine(2, vec![1.0]).unwrap();
    assert!(HarmonicBalance::new(sys, f, Harmonics::odd(3).unwrap(), 16).is_err());
    // set-valued law without k_t and with a Stribeck drop: DLFT accepts it
    // (stick below N f_s, kinetic slip; tests/hb_dlft.rs checks the physics);
    // a Jenkins contact with a Stribeck slider is refused
    let sv = CoulombStribeck::new(Stribeck::new(0.5, 0.3, 0.1, 2.0).unwrap());
    let sys = MechanicalSystem::new(
        m.clone(),
        vec![Contact::grounded(0, 1.0, sv).unwrap()],
        Zero,
    )
    .unwrap();
    assert!(HarmonicBalance::new(
        sys,
        HarmonicForcing::new(),
        Harmonics::up_to(3).unwrap(),
        16
    )
    .is_ok());
    let sys = MechanicalSystem::new(
        m.clone(),
        vec![Contact::grounded(0, 1.0, sv)
            .unwrap()
            .with_tangential_stiffness(2.0)
            .unwrap()],
        Zero,
    )
    .unwrap();
    assert!(matches!(
        HarmonicBalance::new(
            sys,
            HarmonicForcing::new(),
            Harmonics::up_to(3).unwrap(),
            16
        ),
        Err(Error::Unsupported { .. })
    ));
    // undamped linear system at resonance: singular
    let m0 = Matrices::diagonal(&[1.0], &[0.0], &[1.0]).unwrap();
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m0, vec![], Zero).unwrap();
    let f = HarmonicForcing::new().cosine(1, vec![1.0]).unwrap();
    let mut lin = HarmonicBalance::new(sys, f, Harmonics::up_to(1).unwrap(), 8).unwrap();
    assert!(matches!(
        lin.linear_guess(1.0),
        Err(Error::SingularJacobian { .. })
    ));
    // too many harmonics; Hill's method where it does not apply
    assert!(Harmonics::up_to(100_000).is_err() && Harmonics::odd(4).is_err());
    let lugre = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap(), 1e4, 100.0, 0.0).unwrap();
    let sys = MechanicalSystem::new(
        m.clone(),
        vec![Contact::grounded(0, 1.0, lugre).unwrap()],
        Zero,
    )
    .unwrap();
    let mut dynamic = HarmonicBalance::new(
        sys,
        HarmonicForcing::new().cosine(1, vec![1.0]).unwrap(),
        Harmonics::up_to(3).unwrap(),
        64,
    )
    .unwrap();
    let xd = dynamic.linear_guess(1.0).unwrap();
    assert!(matches!(
        dynamic.floquet_exponents(&xd, 1.0),
        Err(Error::Unsupported { .. })
    ));
    let (r6, step) = ring(0.1);
    let mut r6 = r6.with_cyclic_symmetry(1, step).unwrap();
    let x6 = r6.linear_guess(1.0).unwrap();
    assert!(matches!(
        r6.floquet_exponents(&x6, 1.0),
        Err(Error::Unsupported { .. })
    ));
    // a continuation range reaching Ω ≤ 0
    let s = ContinuationSettings::new((-1.0, 1.0), 0.1).unwrap();
    assert!(hb.frequency_response(&x, 0.5, &s).is_err());
}

/// One dof with a LuGre contact along `w = +e_0` (`u = q`, `v_rel = q̇ + belt`).
fn lugre_probe(lugre: LuGre, normal: f64, belt: f64, n_t: usize) -> Hb<LuGre> {
    let c = Contact::new(vec![(0, 1.0)], normal, lugre)
        .unwrap()
        .with_surface_velocity(belt)
        .unwrap();
    let sys = MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.0], &[1.0]).unwrap(),
        vec![c],
        Zero,
    )
    .unwrap();
    HarmonicBalance::new(
        sys,
        HarmonicForcing::new(),
        Harmonics::up_to(3).unwrap(),
        n_t,
    )
    .unwrap()
}

#[test]
fn lugre_aft_limits_steady_sliding_presliding_and_coulomb() {
    let g = Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap();
    let (s0, s1, s2, normal) = (1e4, 100.0, 0.5, 2.0);
    let lugre = LuGre::new(g, s0, s1, s2).unwrap();
    // (1) no motion on a belt at V: z = g(V)/σ0 (steady state), λ = N (g(V) + σ2 V)
    let v = 0.02;
    let mut hb = lugre_probe(lugre, normal, v, 64);
    let f = hb.nonlinear_forces(&vec![0.0; hb.unknowns()], 1.0).unwrap();
    let exact = normal * (g.value(v) + s2 * v);
    assert!((f[0] - exact).abs() < 1e-12, "{} vs {exact}", f[0]);
    assert!(f[1..].iter().all(|c| c.abs() < 1e-12));
    // (2) pre-sliding, u = X sin Ωt with σ0 X / g ≈ 2.5e-5: z ≈ u, so
    // λ ≈ N (σ0 u + (σ1 + σ2) u̇): F_s1 = N σ0 X, F_c1 = N (σ1 + σ2) Ω X
    let (xa, w) = (1e-9, 1.3);
    let mut hb = lugre_probe(lugre, normal, 0.0, 4096);
    let mut x = vec![0.0; hb.unknowns()];
    x[hb.index(0, Coefficient::Sin(1)).unwrap()] = xa;
    let f = hb.nonlinear_forces(&x, w).unwrap();
    let fs1 = f[hb.index(0, Coefficient::Sin(1)).unwrap()];
    let fc1 = f[hb.index(0, Coefficient::Cos(1)).unwrap()];
    println!(
        "pre-sliding: stiffness ratio − 1 = {:e}, damping ratio − 1 = {:e}",
        fs1 / (normal * s0 * xa) - 1.0,
        fc1 / (normal * (s1 + s2) * w * xa) - 1.0
    );
    assert!(
        (fs1 / (normal * s0 * xa) - 1.0).abs() < 1e-3,
        "stiffness {fs1}"
    );
    assert!(
        (fc1 / (normal * (s1 + s2) * w * xa) - 1.0).abs() < 1e-2,
        "damping {fc1}"
    );
    // (3) gross sliding with a Coulomb curve g ≡ f and σ1 = σ2 = 0: on the
    // half cycle u: −X → X, dz/du = 1 − z/z_s (z_s = f/σ0), z = z_s − (z_s + z_0) e^{−(u+X)/z_s},
    // so the energy N σ0 ∮ z du = 4 N f (X − z_s) up to e^{−2X/z_s}: the Jenkins value
    // with k_t = N σ0, F_s = N f, and F_c1 = W/(π X) = (4F_s/π)(1 − F_s/(k_t X))
    let coulomb = LuGre::new(Stribeck::coulomb(0.3).unwrap(), s0, 0.0, 0.0).unwrap();
    let mut hb = lugre_probe(coulomb, normal, 0.0, 1 << 14);
    let xa = 1.0;
    let mut x = vec![0.0; hb.unknowns()];
    x[hb.index(0, Coefficient::Sin(1)).unwrap()] = xa;
    let f = hb.nonlinear_forces(&x, 1.0).unwrap();
    let fc1 = f[hb.index(0, Coefficient::Cos(1)).unwrap()];
    let fs = normal * 0.3;
    let jenkins = 4.0 * fs / std::f64::consts::PI * (1.0 - fs / (normal * s0 * xa));
    println!(
        "gross sliding: F_c1 = {fc1}, Jenkins {jenkins}, relative {:e}",
        fc1 / jenkins - 1.0
    );
    assert!((fc1 - jenkins).abs() < 1e-9 * jenkins, "{fc1} vs {jenkins}");
}

#[test]
fn half_sine_pulse_harmonics_match_the_time_domain_excitation() {
    // eq. 13 without ramp (β = 0) is exactly A max(0, sin(ωt + iΔφ)): its Fourier
    // coefficients by trapezoidal quadrature of the crate's RampedHalfSine
    // (kinks between samples: error O(N⁻²)) against the closed-form series,
    // read back as −R at X = 0 (R = A X − F_ex).
    let (blades, k, h) = (6, 1, 6);
    let step = std::f64::consts::TAU * k as f64 / blades as f64;
    let amps: Vec<f64> = (0..blades).map(|i| 1.0 + 0.1 * i as f64).collect();
    let exc = RampedHalfSine::new(amps.clone(), 0.0, 1.0, step).unwrap();
    let forcing = HarmonicForcing::half_sine_pulses(amps, step, h).unwrap();
    let ones = vec![1.0; blades];
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(
        Matrices::diagonal(&ones, &ones, &ones).unwrap(),
        vec![],
        Zero,
    )
    .unwrap();
    let mut hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(h).unwrap(), 32).unwrap();
    let mut r = vec![0.0; hb.unknowns()];
    hb.residual(&vec![0.0; hb.unknowns()], 1.0, &mut r).unwrap();
    let n = 1 << 16;
    for body in 0..blades {
        for (idx, c) in hb.layout().to_vec().into_iter().enumerate() {
            let (weight, basis): (f64, Box<dyn Fn(f64) -> f64>) = match c {
                Coefficient::Mean => (1.0, Box::new(|_| 1.0)),
                Coefficient::Cos(q) => (2.0, Box::new(move |t: f64| (q as f64 * t).cos())),
                Coefficient::Sin(q) => (2.0, Box::new(move |t: f64| (q as f64 * t).sin())),
            };
            let quad: f64 = (0..n)
                .map(|j| {
                    let t = std::f64::consts::TAU * j as f64 / n as f64;
                    exc.force(t, body) * basis(t)
                })
                .sum::<f64>()
                * weight
                / n as f64;
            let series = -r[idx * blades + body];
            assert!(
                (series - quad).abs() < 1e-8,
                "blade {body} {c:?}: series {series}, quadrature {quad}"
            );
        }
    }
    // the odd-only set cannot carry the pulses' mean and even harmonics
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(
        Matrices::diagonal(&ones, &ones, &ones).unwrap(),
        vec![],
        Zero,
    )
    .unwrap();
    let f = HarmonicForcing::half_sine_pulses(vec![1.0; blades], step, 3).unwrap();
    assert!(HarmonicBalance::new(sys, f, Harmonics::odd(3).unwrap(), 16).is_err());
}

#[test]
fn hb_matches_time_integration_of_a_smooth_friction_oscillator() {
    // ẍ + 0.1 ẋ + x + λ = 0.3 sin Ωt, λ = N (2/π) arctan(γ v_rel) μ, v_rel = −ẋ:
    // steady state by Dopri5 (300 periods, decay e^{−0.05 t} at least), Fourier
    // coefficients of the last period by the trapezoidal rule (spectrally
    // accurate for a smooth periodic signal; 600 periods give the same digits),
    // against HB at H = 15, 31, 63.
    use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
    let w = 0.8;
    let law = Arctangent::new(Stribeck::coulomb(0.05).unwrap(), 20.0).unwrap();
    let make = || {
        let c = Contact::grounded(0, 1.0, law).unwrap();
        let m = Matrices::diagonal(&[1.0], &[0.1], &[1.0]).unwrap();
        MechanicalSystem::new(m, vec![c], Harmonic::uniform(0.3, w).unwrap()).unwrap()
    };
    let sys = make();
    let period = std::f64::consts::TAU / w;
    let n = 256;
    let t_end = 300.0 * period;
    let grid: Vec<f64> = (0..=n)
        .map(|j| t_end - period + period * j as f64 / n as f64)
        .collect();
    let y0 = sys.state(0.0, &[0.0], &[0.0]).unwrap();
    let mut dopri = Dopri5::new(Tolerances::new(1e-11, 1e-13).unwrap());
    let opts = SolveOptions::new(Output::Grid(grid.clone())).max_steps(10_000_000);
    let traj = solve(&sys, &mut dopri, &y0, (0.0, t_end), &opts).unwrap();
    let xi = sys.position_index(0);
    let (mut c1, mut s1, mut c3, mut s3) = (0.0, 0.0, 0.0, 0.0);
    for (j, &t) in grid.iter().enumerate().take(n) {
        let x = traj.state(j)[xi];
        c1 += 2.0 / n as f64 * x * (w * t).cos();
        s1 += 2.0 / n as f64 * x * (w * t).sin();
        c3 += 2.0 / n as f64 * x * (3.0 * w * t).cos();
        s3 += 2.0 / n as f64 * x * (3.0 * w * t).sin();
    }
    // HB truncation error against the time-domain result as H grows
    let forcing = HarmonicForcing::new().sine(1, vec![0.3]).unwrap();
    let mut errors = Vec::new();
    for (h, n_t) in [(15usize, 128usize), (31, 256), (63, 512)] {
        let mut hb =
            HarmonicBalance::new(make(), forcing.clone(), Harmonics::up_to(h).unwrap(), n_t)
                .unwrap();
        let x0 = hb.linear_guess(w).unwrap();
        let sol = hb
            .solve(&x0, w, &NewtonSettings::default().tolerance(1e-12).unwrap())
            .unwrap();
        let (hc1, hs1) = hb.harmonic(&sol.x, 0, 1);
        let (hc3, hs3) = hb.harmonic(&sol.x, 0, 3);
        let e = (c1 - hc1)
            .abs()
            .max((s1 - hs1).abs())
            .max((c3 - hc3).abs())
            .max((s3 - hs3).abs());
        println!("H = {h}: first ({hc1:.10}, {hs1:.10}), third ({hc3:.4e}, {hs3:.4e}); max error {e:.2e}");
        errors.push(e);
    }
    println!("time domain: first ({c1:.10}, {s1:.10}), third ({c3:.4e}, {s3:.4e})");
    // measured: 9.2e-6, 2.1e-7, 3.1e-10
    assert!(
        errors[0] < 2e-5 && errors[1] < 5e-7 && errors[2] < 1e-8,
        "{errors:?}"
    );
    assert!(
        errors[0] > 10.0 * errors[1] && errors[1] > 10.0 * errors[2],
        "{errors:?}"
    );
    assert!(
        c3.hypot(s3) > 1e-3,
        "the third harmonic is resolved, not zero"
    );
}

/// Six blades (M = I, C = 0.02 I, K = I + coupling springs 0.3 between
/// neighbours, cyclic), smooth friction contacts between neighbours, the
/// eq. 13 pulse train as a 1-ND running wave.
fn ring(limit: f64) -> (Hb<Arctangent>, f64) {
    let nb = 6;
    let kc = 0.3;
    let mut k = DMatrix::identity(nb, nb);
    for j in 0..nb {
        let i = (j + 1) % nb;
        k[(j, j)] += kc;
        k[(i, i)] += kc;
        k[(j, i)] -= kc;
        k[(i, j)] -= kc;
    }
    let mats = Matrices::new(
        DMatrix::identity(nb, nb),
        DMatrix::identity(nb, nb) * 0.02,
        k,
    )
    .unwrap();
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.5, 2.0).unwrap(), 30.0).unwrap();
    let contacts = (0..nb)
        .map(|j| Contact::between(j, (j + 1) % nb, limit, law).unwrap())
        .collect();
    let sys = MechanicalSystem::new(mats, contacts, Zero).unwrap();
    let step = std::f64::consts::TAU / nb as f64;
    let forcing = HarmonicForcing::half_sine_pulses(vec![0.2; nb], step, 4).unwrap();
    // N_t a multiple of the blade count: the sample grid is invariant under the
    // sector shift of 1/6 period, so the discrete AFT is exactly equivariant
    // (with 64 samples the full and reduced solutions differ at 1e-7, aliasing)
    (
        HarmonicBalance::new(sys, forcing, Harmonics::up_to(5).unwrap(), 96).unwrap(),
        step,
    )
}

#[test]
fn cyclic_reduction_equals_the_full_ring_harmonic_balance() {
    let settings = NewtonSettings::default().tolerance(1e-13).unwrap();
    for w in [0.9, 1.05, 1.3] {
        let (mut full, step) = ring(0.1);
        let x0 = full.linear_guess(w).unwrap();
        let xf = full.solve(&x0, w, &settings).unwrap().x;
        let (red, _) = ring(0.1);
        let mut red = red.with_cyclic_symmetry(1, step).unwrap();
        assert_eq!(red.unknowns(), 11);
        let x0 = red.linear_guess(w).unwrap();
        let xr = red.solve(&x0, w, &settings).unwrap().x;
        for (b, c) in full.layout().to_vec().into_iter().enumerate() {
            let (a, bb) = (xf[b * 6], xr[b]);
            assert!(
                (a - bb).abs() < 1e-10,
                "Ω = {w}, {c:?}: full {a}, one sector {bb}"
            );
        }
        // the full solution is the running wave: blade 2's first harmonic is blade 0's
        // rotated by 2Δφ
        let (c0, s0) = full.harmonic(&xf, 0, 1);
        let (c2, s2) = full.harmonic(&xf, 2, 1);
        let (sn, cs) = (2.0 * step).sin_cos();
        assert!(
            (c2 - (c0 * cs + s0 * sn)).abs() < 1e-10 && (s2 - (s0 * cs - c0 * sn)).abs() < 1e-10
        );
    }
    // the reduced Jacobian is the derivative of the reduced residual
    let (red, step) = ring(0.1);
    let mut red = red.with_cyclic_symmetry(1, step).unwrap();
    let x: Vec<f64> = (0..red.unknowns())
        .map(|i| 0.3 * ((i as f64) * 1.3).sin())
        .collect();
    check_jacobian(&mut red, &x, 1.1, 1e-7);
    // a standing wave is not a running wave of this phase step: rejected
    let (full, _) = ring(0.1);
    assert!(full.with_cyclic_symmetry(1, 2.0 * step).is_err());
    let (full, _) = ring(0.1);
    assert!(full.with_cyclic_symmetry(4, step).is_err());
}

#[test]
fn hb_jenkins_oscillator_matches_event_driven_time_integration() {
    // ẍ + 0.02 ẋ + x + λ = 0.1 sin Ωt, Jenkins contact k_t = 1, F_s = 0.05 (the
    // slider sticks and slips every half period): steady state of the
    // event-driven MechanicalSystem (Dopri5, 400 periods) against HB as H and
    // N_t grow. λ has corners, so the harmonics decay like h⁻² and the
    // truncation error is measured, not assumed.
    use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
    let w = 1.1;
    let make = || {
        let slider = CoulombStribeck::new(Stribeck::coulomb(1.0).unwrap());
        let c = Contact::grounded(0, 0.05, slider)
            .unwrap()
            .with_tangential_stiffness(1.0)
            .unwrap();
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
    let traj = solve(&sys, &mut dopri, &y0, (0.0, t_end), &opts).unwrap();
    let xi = sys.position_index(0);
    let (mut c1, mut s1) = (0.0, 0.0);
    for (j, &t) in grid.iter().enumerate().take(n) {
        let x = traj.state(j)[xi];
        c1 += 2.0 / n as f64 * x * (w * t).cos();
        s1 += 2.0 / n as f64 * x * (w * t).sin();
    }
    let forcing = HarmonicForcing::new().sine(1, vec![0.1]).unwrap();
    let mut errors = Vec::new();
    for (h, n_t) in [(7usize, 256usize), (15, 1024), (31, 4096)] {
        let mut hb =
            HarmonicBalance::new(make(), forcing.clone(), Harmonics::up_to(h).unwrap(), n_t)
                .unwrap();
        let x0 = hb.linear_guess(w).unwrap();
        let sol = hb
            .solve(&x0, w, &NewtonSettings::default().tolerance(1e-12).unwrap())
            .unwrap();
        let (hc1, hs1) = hb.harmonic(&sol.x, 0, 1);
        let e = (c1 - hc1).hypot(s1 - hs1) / c1.hypot(s1);
        println!("H = {h}, N_t = {n_t}: ({hc1:.8}, {hs1:.8}), relative error {e:.2e}");
        errors.push(e);
    }
    println!("time domain: ({c1:.8}, {s1:.8}), |X1| = {}", c1.hypot(s1));
    // measured: 8.8e-5, 1.3e-6, 4.4e-7 (the last at the time-domain quadrature's level)
    assert!(
        errors[0] < 2e-4 && errors[1] < 3e-6 && errors[2] < 1e-6,
        "{errors:?}"
    );
    assert!(errors[0] > 10.0 * errors[1], "{errors:?}");
}

#[test]
fn parameter_derivatives_and_continuation_in_load_and_forcing() {
    use stickslip::continuation::{ContinuationProblem, Direction};
    use stickslip::hb::Parameter;
    // ∂R/∂p against central differences, for the forcing and the normal-load factor
    fn check<P: ContinuationProblem>(prob: &mut P, x: &[f64], p: f64) {
        let nu = x.len();
        let mut fx = DMatrix::zeros(nu, nu);
        let mut fp = vec![0.0; nu];
        prob.jacobian(x, p, &mut fx, &mut fp).unwrap();
        let (mut rp, mut rm) = (vec![0.0; nu], vec![0.0; nu]);
        let h = 1e-6;
        prob.residual(x, p + h, &mut rp).unwrap();
        prob.residual(x, p - h, &mut rm).unwrap();
        for i in 0..nu {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            assert!(
                (fd - fp[i]).abs() < 1e-6 * (1.0 + fp[i].abs()),
                "row {i}: {fd} vs {}",
                fp[i]
            );
        }
    }
    for parameter in [
        Parameter::ForcingScale { omega: 1.2 },
        Parameter::NormalLoadScale { omega: 1.2 },
    ] {
        // Jenkins oscillator (slipping) and the smooth-friction ring
        let mut jen = jenkins_oscillator(0.05);
        let xj = vec![
            0.01, 0.3, -0.1, 0.02, 0.01, 0.0, 0.003, 0.0, 0.0, 0.001, 0.0,
        ];
        check(&mut jen.in_parameter(parameter), &xj, 0.8);
        let (mut ring6, _) = ring(0.1);
        let xr: Vec<f64> = (0..ring6.unknowns())
            .map(|i| 0.3 * ((i as f64) * 0.7).cos())
            .collect();
        check(&mut ring6.in_parameter(parameter), &xr, 1.3);
    }

    // amplitude against the normal load at Ω = 1.2 (Jenkins, base F_s = 0.05):
    // from sliding (s = 0.001, the linear resonance of K) to stuck (s = 100,
    // the linear system K + k_t exactly)
    let mut jen = jenkins_oscillator(0.05);
    let w = 1.2;
    let x0 = jen.linear_guess(w).unwrap();
    let settings = ContinuationSettings::new((1e-3, 100.0), 0.05)
        .unwrap()
        .p_scale(10.0)
        .unwrap()
        .max_turn(0.2)
        .unwrap()
        .max_points(3000);
    let branch = jen
        .continue_in(
            Parameter::NormalLoadScale { omega: w },
            &x0,
            1e-3,
            &settings,
        )
        .unwrap();
    assert_eq!(branch.stop, StopReason::ParameterBound, "{:?}", branch.stop);
    let first = jen.amplitude(&branch.points[0].x, 0, 1);
    let last = branch.points.last().unwrap();
    assert!((last.p - 100.0).abs() < 1e-12);
    let stuck = linear_amplitude(2.5, w);
    let free = linear_amplitude(1.0, w);
    assert!(
        (jen.amplitude(&last.x, 0, 1) - stuck).abs() < 1e-9 * stuck,
        "stuck {}",
        jen.amplitude(&last.x, 0, 1)
    );
    assert!(
        (first - free).abs() < 2e-3 * free,
        "sliding {first} vs {free}"
    );

    // amplitude against the forcing at Ω = 1.2 on the Duffing oscillator: the
    // S-curve turns past s = 1 (jump up, here s ≈ 4) and back before it (jump
    // down, s ≈ 0.80): Ω = 1.2 lies between the folds of the frequency
    // response at s = 1, where three solutions coexist
    let mut duf = duffing(7, 32);
    let x0 = duf.linear_guess(1.2).unwrap();
    let x0: Vec<f64> = x0.iter().map(|v| 0.01 * v).collect();
    let settings = ContinuationSettings::new((0.01, 5.0), 0.02)
        .unwrap()
        .step_bounds(1e-7, 0.05)
        .unwrap()
        .direction(Direction::Increasing)
        .max_points(2000);
    let branch = duf
        .continue_in(Parameter::ForcingScale { omega: 1.2 }, &x0, 0.01, &settings)
        .unwrap();
    let folds: Vec<f64> = branch.folds().map(|f| f.p).collect();
    assert_eq!(folds.len(), 2, "{folds:?}");
    assert!(folds[0] > 1.0 && folds[1] < 1.0, "{folds:?}");
    // and the nominal forcing s = 1 is met three times (the three coexisting
    // solutions of the frequency response at Ω = 1.2)
    let crossings = branch
        .points
        .windows(2)
        .filter(|w| (w[0].p - 1.0) * (w[1].p - 1.0) < 0.0)
        .count();
    assert_eq!(crossings, 3);
}

/// Modified (chord) Newton on the Duffing oracle, marched up the resonant
/// branch (Ω = 0.5 … 1.26, below the upper fold at 1.2696) with the
/// factorisation carried from point to point: every solution equals full
/// Newton's from the same guess within `‖J⁻¹‖_∞ · 2 tol` (both stop on
/// `‖R‖_∞ ≤ tol`, so `δX ≈ J⁻¹ δR`), with fewer Jacobians than iterations;
/// the settings reject rates outside (0, 1); a chord solve that runs out of
/// iterations fails like full Newton, with its last iterate.
#[test]
fn chord_newton_equals_full_newton_on_the_duffing_branch() {
    let tol = 1e-10;
    let full = NewtonSettings::default().tolerance(tol).unwrap();
    let chord = full.chord(0.5).unwrap();
    let mut hb = duffing(7, 32);
    let mut hb_full = duffing(7, 32);
    let nu = hb.unknowns();
    let mut fx = DMatrix::zeros(nu, nu);
    let mut fp = vec![0.0; nu];
    let mut x = hb.linear_guess(0.5).unwrap();
    let (mut iterations, mut jacobians) = (0, 0);
    for k in 0..=76 {
        let omega = 0.5 + 0.01 * f64::from(k);
        let sc = hb.solve(&x, omega, &chord).unwrap();
        let sf = hb_full.solve(&x, omega, &full).unwrap();
        assert!(sc.residual <= tol && sf.residual <= tol);
        assert_eq!(sf.iterations, sf.jacobians);
        hb_full.jacobian(&sf.x, omega, &mut fx, &mut fp).unwrap();
        let inv = fx.clone().try_inverse().unwrap();
        let inv_norm = (0..nu)
            .map(|i| (0..nu).map(|j| inv[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let dx =
            sc.x.iter()
                .zip(&sf.x)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            dx <= 1.05 * inv_norm * 2.0 * tol + 1e-14,
            "Ω = {omega}: {dx:e} vs {:e}",
            inv_norm * 2.0 * tol
        );
        iterations += sc.iterations;
        jacobians += sc.jacobians;
        x = sc.x;
    }
    // on the upper branch near the peak: |Q1| > 2.5 at Ω = 1.26 (NLvib's peak 2.83 at 1.2687)
    assert!(hb.amplitude(&x, 0, 1) > 2.5);
    assert!(jacobians < iterations, "{jacobians} vs {iterations}");
    for bad in [0.0, 1.0, -0.5, f64::NAN] {
        assert!(matches!(
            NewtonSettings::default().chord(bad),
            Err(Error::InvalidParameter {
                name: "refresh_above",
                ..
            })
        ));
    }
    let far = vec![10.0; nu];
    let fail = hb.solve(&far, 1.0, &chord.max_iterations(1)).unwrap_err();
    assert!(matches!(
        fail.error,
        Error::NoConvergence { iterations: 1, .. }
    ));
    assert!(fail.x != far && fail.residual < fail.history[0]);
}

//! Adaptive Moreau–Jean (step doubling, event-aware restarts) on the belt
//! oracle: the closed-form stick-slip period `2Δ/v_b + (2π − 2 atan(ωΔ/v_b))/ω`
//! (13.5363837733) and stick time `2Δ/v_b = 10`.

use std::f64::consts::PI;

use stickslip::nonsmooth::{run_adaptive, AdaptiveSettings, MoreauJean, MoreauJeanSettings};
use stickslip::prelude::*;
use stickslip::system::{Contact, Matrices, MechanicalSystem};

const V_B: f64 = 0.1;

fn belt() -> MechanicalSystem<StaticKinetic, Zero> {
    let law = StaticKinetic::new(1.0, 0.5).unwrap();
    let c = Contact::grounded(0, 1.0, law)
        .unwrap()
        .with_surface_velocity(V_B)
        .unwrap();
    MechanicalSystem::new(
        Matrices::diagonal(&[1.0], &[0.0], &[1.0]).unwrap(),
        vec![c],
        Zero,
    )
    .unwrap()
}

/// `(period, stick time)` of the closed form (`m = k = 1`, `F_s = 1`, `F_k = 0.5`).
fn exact() -> (f64, f64) {
    let delta = 0.5;
    let stick = 2.0 * delta / V_B;
    (stick + 2.0 * PI - 2.0 * (delta / V_B).atan(), stick)
}

/// Largest error of the periods (onset to onset) and stick times.
fn errors(sw: &[(f64, bool)]) -> f64 {
    let (period, stick) = exact();
    let onsets: Vec<f64> = sw.iter().filter(|s| s.1).map(|s| s.0).collect();
    assert!(onsets.len() >= 4, "{sw:?}");
    let e_p = onsets
        .windows(2)
        .map(|w| (w[1] - w[0] - period).abs())
        .fold(0.0, f64::max);
    let e_s = sw
        .windows(2)
        .filter(|w| w[0].1 && !w[1].1)
        .map(|w| (w[1].0 - w[0].0 - stick).abs())
        .fold(0.0, f64::max);
    e_p.max(e_s)
}

#[test]
fn adaptive_run_meets_the_belt_period_with_fewer_steps_than_fixed_h() {
    let sys = belt();
    let (period, _) = exact();
    let span = (0.0, 5.0 * period);
    let run = run_adaptive(
        &sys,
        MoreauJeanSettings::new(0.2).unwrap(),
        AdaptiveSettings::new(1e-6)
            .unwrap()
            .max_halvings(14)
            .unwrap(),
        &[0.0],
        &[V_B],
        span,
    )
    .unwrap();
    let e_ad = errors(run.switches(0));
    let solves = run.one_step_solves();
    let hs: Vec<f64> = (1..run.len()).map(|k| run.step(k)).collect();
    let (hmin, hmax) = hs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |a, &h| (a.0.min(h), a.1.max(h)));
    println!(
        "adaptive: error {e_ad:.2e}, {} accepted, {} rejected, {} forced, {solves} one-step solves, h in [{hmin:.2e}, {hmax:.2e}]",
        run.accepted(),
        run.rejected(),
        run.forced()
    );
    // the controller both refines (at the switches) and coarsens (stick)
    assert!(hmax >= 0.1 && hmin < 1e-2 * hmax);
    assert!((run.times()[run.len() - 1] - span.1).abs() <= 0.5 * hmin);
    // θ = ½: the discrete energy balance closes over the accepted half steps
    let a = run.audit();
    assert!(
        a.numerical().abs() < 1e-9 * a.surface_work.abs().max(1.0),
        "{a:?}"
    );
    // fixed h: the largest step of a halving sequence that is as accurate
    // (off the grid of the switch times: 1.07 × powers of two)
    let mut h = 1.6e-2 * 1.07;
    let fixed = loop {
        let mut mj = MoreauJean::new(&sys, MoreauJeanSettings::new(h).unwrap()).unwrap();
        let r = mj.run(&[0.0], &[V_B], span).unwrap();
        let e = errors(r.switches(0));
        println!(
            "fixed h = {h:.2e}: error {e:.2e}, {} steps",
            r.stats().steps
        );
        if e <= e_ad || h < 1e-4 {
            break (h, r.stats().steps, e);
        }
        h *= 0.5;
    };
    assert!(
        fixed.2 <= e_ad,
        "no fixed step down to 1e-4 as accurate: {fixed:?}"
    );
    // work: every adaptive attempt costs three one-step solves
    assert!(
        3 * solves < fixed.1,
        "adaptive {solves} solves vs fixed {} steps",
        fixed.1
    );
}

#[test]
fn adaptive_settings_reject_bad_input() {
    assert!(AdaptiveSettings::new(0.0).is_err());
    assert!(AdaptiveSettings::new(f64::NAN).is_err());
    assert!(AdaptiveSettings::new(1e-6)
        .unwrap()
        .max_halvings(0)
        .is_err());
    assert!(AdaptiveSettings::new(1e-6)
        .unwrap()
        .max_halvings(41)
        .is_err());
    let sys = belt();
    let s = MoreauJeanSettings::new(0.1).unwrap();
    let a = AdaptiveSettings::new(1e-6).unwrap();
    assert!(run_adaptive(&sys, s, a, &[0.0, 1.0], &[0.0], (0.0, 1.0)).is_err());
    assert!(run_adaptive(&sys, s, a, &[f64::NAN], &[0.0], (0.0, 1.0)).is_err());
    assert!(run_adaptive(&sys, s, a, &[0.0], &[0.0], (0.0, f64::INFINITY)).is_err());
    // the attempt cap holds
    let capped = a.max_attempts(10);
    assert!(matches!(
        run_adaptive(&sys, s, capped, &[0.0], &[V_B], (0.0, 100.0)),
        Err(Error::TooManySteps { .. })
    ));
}

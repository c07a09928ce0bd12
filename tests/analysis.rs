//! The analysis toolkit against independent oracles: stick intervals of a
//! constructed motion, dissipation 4·f·N0·X per cycle, the exact crossing-sliding
//! load of a friction-damped oscillator, steady-state detection, deterministic
//! Monte-Carlo sweeps, and bad input.

use std::f64::consts::PI;

use stickslip::analysis::bifurcation::{
    monte_carlo, sliding_bifurcations, MonteCarlo, SlidingKind, SlidingSweep, SweepPoint,
};
use stickslip::analysis::dissipation::dissipation;
use stickslip::analysis::phase::contact_phase_trajectory;
use stickslip::analysis::sliding::{per_period, stick_slip_phases, Phase, StickCriterion};
use stickslip::analysis::steady::{steady_state, SteadyOptions};
use stickslip::prelude::*;

/// A clock `y' = 1` whose one contact slides with `v_rel = sin⁷(y)`: a motion
/// that dwells near `v_rel = 0` (as sticking does), with known stick intervals
/// `|sin t| < ε^{1/7}`, seven times longer than a transversal crossing at the
/// entry acceleration would take.
struct SineContact(i32);
impl OdeSystem for SineContact {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = 1.0;
    }
}
impl FrictionSystem for SineContact {
    fn contacts(&self) -> usize {
        1
    }
    fn relative_velocity(&self, _j: usize, y: &[f64]) -> f64 {
        y[0].sin().powi(self.0)
    }
    fn relative_displacement(&self, _j: usize, y: &[f64]) -> f64 {
        -y[0].cos()
    }
    fn friction_coefficient(&self, _j: usize, _t: f64, _y: &[f64]) -> f64 {
        0.0
    }
    fn normal_load(&self, _j: usize) -> f64 {
        1.0
    }
    fn contact_energy(&self, _j: usize, _y: &[f64]) -> f64 {
        0.0
    }
    fn contact_dissipation(&self, _j: usize, _t: f64, _y: &[f64]) -> f64 {
        0.0
    }
    fn mechanical_energy(&self, _y: &[f64]) -> f64 {
        0.0
    }
    fn input_power(&self, _t: f64, _y: &[f64]) -> f64 {
        0.0
    }
    fn viscous_power(&self, _y: &[f64]) -> f64 {
        0.0
    }
}

#[test]
fn segmentation_recovers_known_stick_intervals() {
    let crit = StickCriterion::new(0.01, 1.0).unwrap();
    let r = stick_slip_phases(
        &SineContact(7),
        // the clock's steps must resolve v_rel(t) (the ODE itself is trivial)
        &mut Dopri5::new(Tolerances::new(1e-12, 1e-14).unwrap())
            .with_max_step(0.1)
            .unwrap(),
        &[0.0],
        (0.0, 10.0),
        crit,
        Output::Final,
    )
    .unwrap();
    let a = 0.01f64.powf(1.0 / 7.0).asin();
    // stuck [0, a], slip [a, π − a], stuck [π − a, π + a], …
    let mut expected = vec![(0.0, a, true)];
    for k in 1..=3 {
        let c = k as f64 * PI;
        expected.push((expected.last().unwrap().1, c - a, false));
        expected.push((c - a, c + a, true));
    }
    expected.push((3.0 * PI + a, 10.0, false));
    let got = &r.phases[0];
    assert_eq!(got.len(), expected.len(), "{got:?}");
    for (p, e) in got.iter().zip(&expected) {
        assert!(
            (p.start - e.0).abs() < 1e-10 && (p.end - e.1).abs() < 1e-10,
            "{p:?} vs {e:?}"
        );
        assert_eq!(p.stuck, e.2);
    }
    let stats = per_period(got, 0.0, PI, 3).unwrap();
    // v_rel = sin t crosses zero transversally: no stick phase after the start
    let crossing = stick_slip_phases(
        &SineContact(1),
        &mut Dopri5::new(Tolerances::new(1e-12, 1e-14).unwrap())
            .with_max_step(0.1)
            .unwrap(),
        &[0.5],
        (0.5, 10.0),
        crit,
        Output::Final,
    )
    .unwrap();
    assert_eq!(crossing.phases[0].len(), 1, "{:?}", crossing.phases[0]);
    assert!(!crossing.phases[0][0].stuck);
    assert_eq!(stats[1].stick_phases, 2); // the end of one, the start of the next
    assert!((stats[1].stuck_fraction - 2.0 * a / PI).abs() < 1e-9);
}

#[test]
fn exact_stick_of_the_set_valued_law_in_free_decay() {
    // turning points X − 2kΔ; sticks for good at the 7th (X = 1, Δ = 0.07), t = 7π
    let osc = Oscillator::new(
        1.0,
        0.0,
        1.0,
        CoulombStribeck::new(Stribeck::coulomb(0.07).unwrap()),
        Zero,
    )
    .unwrap();
    let mut y0 = osc.rest_state();
    y0[0] = 1.0;
    let crit = StickCriterion::new(1e-3, 1.0).unwrap();
    let r = stick_slip_phases(
        &osc,
        &mut Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &y0,
        (0.0, 40.0),
        crit,
        Output::Final,
    )
    .unwrap();
    let p = &r.phases[0];
    // momentary stops at every turning point are not sticks (the mass reverses)
    assert!(!p[0].stuck);
    let last = p.last().unwrap();
    assert!(last.stuck && (last.start - 7.0 * PI).abs() < 1e-6, "{p:?}");
}

#[test]
fn coulomb_dissipation_per_cycle_is_four_f_n_x() {
    // steady continuous sliding of a Coulomb-damped oscillator far above its
    // stick threshold: the energy dissipated per cycle is 4·f·N0·X for the
    // measured amplitude X; and the work balance input = viscous + friction
    let (f, n0, w) = (0.1, 0.2, 0.8);
    let osc = Oscillator::new(
        1.0,
        0.02,
        n0,
        CoulombStribeck::new(Stribeck::coulomb(f).unwrap()),
        Harmonic::uniform(1.0, w).unwrap(),
    )
    .unwrap();
    let period = 2.0 * PI / w;
    let tol = Tolerances::new(1e-11, 1e-13).unwrap();
    let s = steady_state(
        &osc,
        &mut Dopri5::new(tol),
        &osc.rest_state(),
        0.0,
        &SteadyOptions::new(period)
            .unwrap()
            .tolerance(1e-9)
            .unwrap()
            .max_periods(2000),
    )
    .unwrap();
    assert_eq!(s.k, Some(1));
    let d = dissipation(&osc, &mut Dopri5::new(tol), &s.y, s.t, period, 20_000).unwrap();
    let traj = solve(
        &osc,
        &mut Dopri5::new(tol),
        &s.y,
        (s.t, s.t + period),
        &SolveOptions::new(Output::Grid(
            (0..=20_000)
                .map(|k| s.t + period * k as f64 / 20_000.0)
                .collect(),
        )),
    )
    .unwrap();
    let x_max = traj.component(0).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let expected = 4.0 * f * n0 * x_max;
    assert!(
        (d.energy[0] - expected).abs() < 1e-6 * expected,
        "E = {} vs 4fN0X = {expected}",
        d.energy[0]
    );
    assert!((d.input_work - d.viscous - d.energy[0]).abs() < 1e-6 * d.input_work);
    assert!(d.passive());
    // phase trajectory: relative displacement −x, relative velocity −ẋ
    let curve = contact_phase_trajectory(&osc, &traj, 0);
    assert!(
        (curve[0].0 + traj.state(0)[0]).abs() < 1e-15
            && (curve[0].1 + traj.state(0)[1]).abs() < 1e-15
    );
}

#[test]
fn crossing_sliding_load_of_a_frictionless_sliding_oscillator() {
    // With kinetic friction f_d = 0 the sliding motion is the linear response
    // x = X sin(ωt − φ), X = F/√((1 − ω²)² + (2Dω)²). At a turning point the
    // contact must hold |ẍ| = ω² X: it sticks once N0·f_s ≥ ω² X, so the
    // crossing-sliding bifurcation in the load ratio is n0* = ω² X / f_s.
    let (w, damping, f_s): (f64, f64, f64) = (0.5, 0.05, 1.0);
    let x_amp = 1.0 / ((1.0 - w * w).powi(2) + (2.0 * damping * w).powi(2)).sqrt();
    let n_star = w * w * x_amp / f_s;
    let sweep = SlidingSweep {
        values: vec![0.25, 0.45],
        contact: 0,
        tolerance: 2e-4,
        criterion: StickCriterion::new(1e-3, 1.0).unwrap(),
        steady: SteadyOptions::new(1.0)
            .unwrap()
            .tolerance(1e-4) // the steep Stribeck drop at breakaway amplifies round-off: the orbit repeats to ~1e-5
            .unwrap()
            .max_periods(400),
    };
    let g = Stribeck::new(f_s, 0.0, 1e-9, 2.0).unwrap();
    let found = sliding_bifurcations(
        &sweep,
        |n0| {
            Oscillator::new(
                1.0,
                damping,
                n0,
                CoulombStribeck::new(g),
                Harmonic::uniform(1.0, w)?,
            )
        },
        || Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        |sys| sys.rest_state(),
    )
    .unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    let b = &found[0];
    assert_eq!(b.kind, SlidingKind::CrossingSliding);
    assert_eq!(b.stick_phases.0, 0);
    assert!(
        b.lower - 1e-3 <= n_star && n_star <= b.upper + 1e-3,
        "bracket [{}, {}] vs n0* = {n_star}",
        b.lower,
        b.upper
    );
}

#[test]
fn steady_state_tells_periodic_from_quasi_periodic() {
    // undamped linear oscillator forced at an irrational frequency ratio: the
    // stroboscopic map rotates on a circle and never repeats
    let smooth = Arctangent::new(Stribeck::coulomb(0.1).unwrap(), 10.0).unwrap();
    let free = Oscillator::new(
        1.0,
        0.0,
        1e-9,
        smooth,
        Harmonic::uniform(0.1, 2f64.sqrt() - 1.0).unwrap(),
    )
    .unwrap();
    let period = 2.0 * PI / (2f64.sqrt() - 1.0);
    let s = steady_state(
        &free,
        &mut Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &free.rest_state(),
        0.0,
        &SteadyOptions::new(period).unwrap().max_periods(60),
    )
    .unwrap();
    assert_eq!(s.k, None);
    assert_eq!(s.periods, 60);
}

fn sweep_points(threads: Option<usize>, mc: &MonteCarlo) -> Vec<SweepPoint> {
    let mut points = Vec::new();
    let run = |points: &mut Vec<SweepPoint>| {
        monte_carlo(
            mc,
            |w| {
                Oscillator::new(
                    1.0,
                    0.05,
                    0.4,
                    Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 200.0)?,
                    Harmonic::uniform(1.0, w)?,
                )
            },
            || Dopri5::new(Tolerances::new(1e-8, 1e-10).unwrap()),
            |_sys, rng| vec![rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)],
            |p| {
                points.push(p);
                Ok(())
            },
            |_, _| {},
        )
        .unwrap()
    };
    match threads {
        None => run(&mut points),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| run(&mut points)),
    }
    points
}

#[test]
fn monte_carlo_sweeps_are_deterministic_and_resumable() {
    let mc = MonteCarlo::new(vec![0.3, 0.5, 0.7], 3, 42)
        .unwrap()
        .transient(20.0)
        .unwrap()
        .record(40.0)
        .unwrap();
    let a = sweep_points(None, &mc);
    let b = sweep_points(None, &mc);
    assert_eq!(a, b, "same seed, same result");
    assert_eq!(a.len(), 9);
    assert!(
        a.windows(2).all(|w| w[0].index + 1 == w[1].index),
        "streamed in order"
    );
    // the initial conditions differ between runs
    assert_ne!(a[0].initial_state, a[1].initial_state);
    // zero-velocity points are sliding points: v_rel = −ẋ ≈ 0 there
    assert!(a
        .iter()
        .flat_map(|p| &p.sliding)
        .all(|(_, _, y)| y[1].abs() < 1e-8));
    // resume: the tail of the sweep, identical
    let tail = sweep_points(None, &mc.clone().resume_from(5));
    assert_eq!(&a[5..], &tail[..]);
    // the same with one and two threads (feature `parallel`; serial otherwise)
    let one = sweep_points(Some(1), &mc);
    let two = sweep_points(Some(2), &mc);
    assert_eq!(one, two);
    assert_eq!(one, a);
}

// ---- bad input ----

#[test]
fn rejects_empty_and_non_monotone_ranges() {
    assert!(matches!(
        MonteCarlo::new(vec![], 1, 0),
        Err(Error::TooFew {
            min: 1,
            found: 0,
            ..
        })
    ));
    assert!(matches!(
        MonteCarlo::new(vec![0.1, 0.3, 0.2], 1, 0),
        Err(Error::InvalidParameter {
            name: "parameters",
            ..
        })
    ));
    assert!(matches!(
        MonteCarlo::new(vec![0.1, f64::NAN], 1, 0),
        Err(Error::InvalidParameter {
            name: "parameters",
            ..
        })
    ));
}

#[test]
fn rejects_zero_samples() {
    assert!(matches!(
        MonteCarlo::new(vec![0.1], 0, 0),
        Err(Error::InvalidParameter { name: "runs", .. })
    ));
    let osc = Oscillator::new(
        1.0,
        0.1,
        0.1,
        Arctangent::new(Stribeck::coulomb(0.1).unwrap(), 10.0).unwrap(),
        Zero,
    )
    .unwrap();
    let r = dissipation(
        &osc,
        &mut Rk4::new(0.1).unwrap(),
        &osc.rest_state(),
        0.0,
        1.0,
        0,
    );
    assert!(matches!(
        r,
        Err(Error::InvalidParameter {
            name: "samples",
            ..
        })
    ));
    // an odd number of intervals is fine: Gauss–Legendre on every piece
    // (Simpson's pairs of intervals are gone, issue #15)
    let r = dissipation(
        &osc,
        &mut Rk4::new(0.1).unwrap(),
        &osc.rest_state(),
        0.0,
        1.0,
        7,
    );
    assert!(r.is_ok(), "{r:?}");
}

#[test]
fn rejects_a_transient_longer_than_the_run() {
    let osc = Oscillator::new(
        1.0,
        0.1,
        0.1,
        Arctangent::new(Stribeck::coulomb(0.1).unwrap(), 10.0).unwrap(),
        Zero,
    )
    .unwrap();
    let opts = SteadyOptions::new(1.0)
        .unwrap()
        .min_periods(50)
        .max_periods(10);
    let r = steady_state(
        &osc,
        &mut Rk4::new(0.1).unwrap(),
        &osc.rest_state(),
        0.0,
        &opts,
    );
    assert!(matches!(
        r,
        Err(Error::InvalidParameter {
            name: "min_periods",
            ..
        })
    ));
    assert!(matches!(
        MonteCarlo::new(vec![0.1], 1, 0).unwrap().transient(-1.0),
        Err(Error::InvalidParameter {
            name: "transient",
            ..
        })
    ));
}

#[test]
fn rejects_a_trajectory_too_short_for_one_period() {
    let phases = [Phase {
        start: 0.0,
        end: 1.0,
        stuck: false,
    }];
    assert!(matches!(
        per_period(&phases, 0.0, 2.0, 1),
        Err(Error::InvalidParameter {
            name: "periods",
            ..
        })
    ));
    assert!(matches!(
        per_period(&phases, 0.0, 0.5, 0),
        Err(Error::InvalidParameter {
            name: "periods",
            ..
        })
    ));
    assert!(matches!(
        per_period(&phases, 0.0, -1.0, 1),
        Err(Error::InvalidParameter { name: "period", .. })
    ));
    assert!(StickCriterion::new(1.5, 1.0).is_err());
}

//! Issue 9 (part a): input that used to panic, abort, hang or be silently
//! wrong now ends in a clear error (or a correct answer). Every test here
//! failed before the fix: the panics and aborts panicked or aborted, the
//! hangs ran to the step limit, the silent cases returned a wrong result.

use std::f64::consts::PI;
use std::time::Instant;

use stickslip::analysis::chaos::{largest_lyapunov, LyapunovOptions};
use stickslip::analysis::dissipation::dissipation;
use stickslip::analysis::sliding::{per_period, Phase};
use stickslip::integrate::{solve, solve_more, EventSource, Failure, DEFAULT_STIFF_LIMIT};
use stickslip::prelude::*;
use stickslip::presets::coupling_for;
use stickslip::system::FrictionSystem;

type Osc = Oscillator<LuGre, Harmonic>;

/// The oscillator: LuGre under a harmonic load.
fn osc() -> Osc {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.1, 2.0).unwrap(), 1e4, 100.0, 0.0).unwrap();
    Oscillator::new(1.0, 0.02, 0.4, law, Harmonic::uniform(1.0, 0.8).unwrap()).unwrap()
}

fn tol() -> Tolerances {
    Tolerances::new(1e-6, 1e-9).unwrap()
}

#[track_caller]
fn invalid<T: std::fmt::Debug>(r: Result<T, Error>, name: &str) {
    match r {
        Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("expected InvalidParameter for `{name}`, got {other:?}"),
    }
}

// ---------------------------------------------------------------- panics, aborts

#[test]
fn event_on_a_contact_the_system_does_not_have_is_an_error() {
    let o = osc();
    let opts = SolveOptions::new(Output::Final).event(Event::zero_relative_velocity(5));
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 10.0),
        &opts,
    )
    .unwrap_err();
    invalid(Err::<(), _>(f.error), "contact");
    // contact 0 exists
    let opts = SolveOptions::new(Output::Final).event(Event::zero_relative_velocity(0));
    assert!(solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 1.0),
        &opts
    )
    .is_ok());
}

#[test]
fn solve_more_on_a_fresh_integrator_is_an_error() {
    let o = osc();
    let opts = SolveOptions::new(Output::Final);
    let f = solve_more(&o, &mut Rodas4::new(tol()), 10.0, &opts).unwrap_err();
    assert!(
        matches!(f.error, Error::NotInitialised { .. }),
        "{:?}",
        f.error
    );
}

#[test]
fn stepping_before_init_or_on_another_system_is_an_error() {
    let o = osc();
    let mut r = Rodas4::new(tol());
    assert!(matches!(r.step(&o), Err(Error::NotInitialised { .. })));
    let mut buf = [0.0; 3];
    assert!(matches!(
        r.interpolate(0.0, &mut buf),
        Err(Error::NotInitialised { .. })
    ));
    let mut d = Dopri5::new(tol());
    assert!(matches!(d.step(&o), Err(Error::NotInitialised { .. })));
    let mut k = Rk4::new(0.1).unwrap();
    assert!(matches!(k.step(&o), Err(Error::NotInitialised { .. })));

    let law = Arctangent::new(Stribeck::coulomb(0.3).unwrap(), 100.0).unwrap();
    let chain = Chain::cyclic(4, law, Zero, ChainParams::default()).unwrap();
    r.init(&o, 0.0, &o.rest_state(), 10.0).unwrap();
    let e = r.step(&chain).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                expected: 3,
                found: 8,
                ..
            }
        ),
        "{e:?}"
    );
    d.init(&o, 0.0, &o.rest_state(), 10.0).unwrap();
    assert!(matches!(
        d.step(&chain),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        d.retake(&chain, 0.0),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn a_stroboscopic_period_far_below_the_span_is_rejected_before_allocating() {
    let o = osc();
    let opts = SolveOptions::new(Output::Stroboscopic {
        period: 1e-12,
        first: 0.0,
    });
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 100.0),
        &opts,
    )
    .unwrap_err();
    match f.error {
        Error::TooLarge {
            requested, limit, ..
        } => {
            // 10¹⁴ samples of 3 values
            assert!((requested / 3e14 - 1.0).abs() < 1e-6, "{requested}");
            assert_eq!(limit, stickslip::integrate::DEFAULT_MAX_OUTPUT);
        }
        e => panic!("{e:?}"),
    }
    // the limit is settable: 10 samples of 3 values need 30
    let opts = SolveOptions::new(Output::Stroboscopic {
        period: 1.0,
        first: 0.0,
    });
    let y0 = o.rest_state();
    assert!(solve(
        &o,
        &mut Rodas4::new(tol()),
        &y0,
        (0.0, 9.0),
        &opts.max_output(30)
    )
    .is_ok());
    let opts = SolveOptions::new(Output::Stroboscopic {
        period: 1.0,
        first: 0.0,
    });
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &y0,
        (0.0, 9.0),
        &opts.max_output(29),
    )
    .unwrap_err();
    assert!(matches!(f.error, Error::TooLarge { .. }));
    // output grown step by step is held to the same limit
    let opts = SolveOptions::new(Output::Steps).max_output(300);
    let f = solve(&o, &mut Rodas4::new(tol()), &y0, (0.0, 100.0), &opts).unwrap_err();
    assert!(matches!(f.error, Error::TooLarge { .. }));
    assert_eq!(f.partial.len(), 100);
}

#[test]
fn a_huge_dissipation_grid_is_rejected_before_allocating() {
    let o = osc();
    let e = dissipation(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        0.0,
        1.0,
        1 << 40,
    );
    assert!(matches!(e, Err(Error::TooLarge { .. })), "{e:?}");
}

#[test]
fn a_tiny_lyapunov_interval_is_rejected_before_allocating() {
    let o = osc();
    let opts = LyapunovOptions::new(50.0).interval(1e-12);
    let e = largest_lyapunov(&o, &mut Rodas4::new(tol()), &o.rest_state(), &opts);
    assert!(matches!(e, Err(Error::TooLarge { .. })), "{e:?}");
    // settable: 50 intervals need 51 (one past the end of the run)
    let opts = LyapunovOptions::new(50.0).interval(1.0).max_intervals(10);
    let e = largest_lyapunov(&o, &mut Rodas4::new(tol()), &o.rest_state(), &opts);
    assert!(matches!(e, Err(Error::TooLarge { limit: 10, .. })), "{e:?}");
}

#[test]
fn out_of_range_samples_have_an_option_accessor() {
    let o = osc();
    let traj = solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 1.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap();
    assert_eq!(traj.len(), 1);
    assert!(traj.get(0).is_some_and(|(t, y)| t == 1.0 && y.len() == 3));
    assert!(traj.get(1).is_none());
    assert!(traj.get(usize::MAX).is_none());
}

// ---------------------------------------------------------------- effective hangs

#[test]
fn tolerances_below_a_hundred_ulps_are_rejected() {
    invalid(Tolerances::new(1e-30, 1e-30), "rtol");
    invalid(Tolerances::new(1e-15, 1e-9), "rtol");
    assert!(Tolerances::new(Tolerances::MIN_RTOL, 1e-30).is_ok());
    // built from the public fields: rejected when the run starts
    let raw = Tolerances {
        rtol: 1e-30,
        atol: 1e-30,
    };
    let o = osc();
    let opts = SolveOptions::new(Output::Final);
    let f = solve(
        &o,
        &mut Dopri5::new(raw),
        &o.rest_state(),
        (0.0, 1.0),
        &opts,
    )
    .unwrap_err();
    invalid(Err::<(), _>(f.error), "rtol");
    let f = solve(
        &o,
        &mut Rodas4::new(raw),
        &o.rest_state(),
        (0.0, 1.0),
        &opts,
    )
    .unwrap_err();
    invalid(Err::<(), _>(f.error), "rtol");
}

/// LuGre with σ0 = 10¹²: bristle eigenvalue ~ −σ0 |v| / g(v) on the slip
/// phases, far beyond the stability interval of an explicit method.
#[test]
fn dopri5_detects_stiffness_and_suggests_rodas4() {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.1, 2.0).unwrap(), 1e12, 1e6, 0.0).unwrap();
    let o = Oscillator::new(1.0, 0.02, 0.4, law, Harmonic::uniform(1.0, 0.8).unwrap()).unwrap();
    let start = Instant::now();
    let f = solve(
        &o,
        &mut Dopri5::new(tol()),
        &o.rest_state(),
        (0.0, 100.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap_err();
    assert!(
        matches!(f.error, Error::Stiff { steps, .. } if steps == DEFAULT_STIFF_LIMIT),
        "{:?}",
        f.error
    );
    assert!(f.error.to_string().contains("Rodas4"), "{}", f.error);
    // Hairer's test declares stiffness after ~1000 steps; the run then stops
    // after DEFAULT_STIFF_LIMIT stability-limited steps, not the step limit
    assert!(
        f.partial.stats.accepted < 4 * DEFAULT_STIFF_LIMIT,
        "{:?}",
        f.partial.stats
    );
    eprintln!("stiff LuGre stopped after {:?}", start.elapsed()); // no timing assertion
                                                                  // a lower limit stops it sooner
    let mut dopri = Dopri5::new(tol()).stiffness_test(Some(100));
    let f = solve(
        &o,
        &mut dopri,
        &o.rest_state(),
        (0.0, 100.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap_err();
    assert!(f.partial.stats.accepted < 5000, "{:?}", f.partial.stats);
    // a non-stiff problem with many steps is not flagged
    let law = Arctangent::new(Stribeck::coulomb(0.05).unwrap(), 50.0).unwrap();
    let smooth =
        Oscillator::new(1.0, 0.01, 0.2, law, Harmonic::uniform(1.0, 1.0).unwrap()).unwrap();
    let traj = solve(
        &smooth,
        &mut Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &smooth.rest_state(),
        (0.0, 300.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap();
    assert!(traj.stats.accepted > 2000, "{:?}", traj.stats);
}

/// A switch-model stick band of 10⁻³⁰⁰ cannot be resolved: every step ends
/// in a stick/slip switch (Zeno). Before the fix it ran to the step limit
/// (10⁸ steps then, 31 s for 10⁷ in release).
#[test]
fn chattering_mode_switches_stop_early() {
    let law = Switch::new(Stribeck::new(0.4, 0.3, 0.1, 2.0).unwrap(), 1e-300).unwrap();
    let o = Oscillator::new(1.0, 0.02, 0.4, law, Harmonic::uniform(1.0, 0.8).unwrap()).unwrap();
    let f = solve(
        &o,
        &mut Dopri5::new(tol()),
        &o.rest_state(),
        (0.0, 100.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap_err();
    assert!(
        matches!(
            f.error,
            Error::Chattering {
                switches: 10_000,
                ..
            }
        ),
        "{:?}",
        f.error
    );
    assert!(f.partial.stats.accepted < 20_000, "{:?}", f.partial.stats);
    // a resolvable band runs through
    let law = Switch::new(Stribeck::new(0.4, 0.3, 0.1, 2.0).unwrap(), 1e-6).unwrap();
    let o = Oscillator::new(1.0, 0.02, 0.4, law, Harmonic::uniform(1.0, 0.8).unwrap()).unwrap();
    let opts = SolveOptions::new(Output::Final);
    assert!(solve(
        &o,
        &mut Dopri5::new(tol()),
        &o.rest_state(),
        (0.0, 100.0),
        &opts
    )
    .is_ok());
}

#[test]
fn the_step_limit_error_says_how_to_raise_it() {
    let o = osc();
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 100.0),
        &SolveOptions::new(Output::Final).max_steps(10),
    )
    .unwrap_err();
    assert!(matches!(f.error, Error::TooManySteps { max: 10, .. }));
    assert!(f.error.to_string().contains("max_steps"), "{}", f.error);
    assert_eq!(
        SolveOptions::<Osc>::new(Output::Final).step_limit(),
        10_000_000
    );
}

// ---------------------------------------------------------------- silent misuse

#[test]
fn a_running_wave_for_another_blade_count_is_rejected() {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap(), 1e4, 100.0, 0.0).unwrap();
    let wave30 = RampedHalfSine::running_wave(1.0, 0.1, 0.8, 30, 1).unwrap();
    let e = CyclicChain::<12, _, _>::uniform(law, wave30.clone(), ChainParams::default());
    assert!(
        matches!(
            e,
            Err(Error::DimensionMismatch {
                expected: 12,
                found: 30,
                ..
            })
        ),
        "{e:?}"
    );
    let e = Chain::cyclic(12, law, wave30.clone(), ChainParams::default());
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    let e = Oscillator::new(1.0, 0.0, 0.5, law, wave30.clone());
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    // a sum knows the count of its part that knows one
    let sum = wave30.plus(Harmonic::uniform(0.1, 1.0).unwrap());
    assert!(CyclicChain::<30, _, _>::uniform(law, sum, ChainParams::default()).is_ok());
    let wave12 = RampedHalfSine::running_wave(1.0, 0.1, 0.8, 12, 1).unwrap();
    assert!(CyclicChain::<12, _, _>::uniform(law, wave12, ChainParams::default()).is_ok());
}

#[test]
fn an_event_function_returning_nan_is_an_error() {
    let o = osc();
    let opts =
        SolveOptions::new(Output::Final).event(Event::new(
            |_: &Osc, t, _y: &[f64]| if t > 2.0 { f64::NAN } else { 1.0 },
        ));
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &o.rest_state(),
        (0.0, 10.0),
        &opts,
    )
    .unwrap_err();
    match f.error {
        Error::NonFiniteEvent { event: 0, t, value } => {
            assert!(t > 2.0 && t < 10.0 && value.is_nan(), "{t} {value}");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn coupling_for_the_zero_nodal_diameter_is_an_error() {
    invalid(coupling_for(43.0, 45.0, 0, 30), "nd");
    invalid(coupling_for(43.0, 45.0, 16, 30), "nd");
    // the relation itself: (f_nd/f_b)² = 1 + 4κ sin²(π nd/N)
    let kappa = coupling_for(43.0, 45.0, 3, 30).unwrap();
    let s = (PI * 3.0 / 30.0).sin();
    assert!(((1.0 + 4.0 * kappa * s * s).sqrt() * 43.0 - 45.0).abs() < 1e-12);
}

#[test]
fn a_stroboscopic_start_outside_the_span_is_an_error_like_a_grid_time() {
    let o = osc();
    let y0 = o.rest_state();
    for first in [200.0, -1.0, f64::NAN] {
        let opts = SolveOptions::new(Output::Stroboscopic { period: 1.0, first });
        let f = solve(&o, &mut Rodas4::new(tol()), &y0, (0.0, 100.0), &opts).unwrap_err();
        invalid(Err::<(), _>(f.error), "first");
    }
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &y0,
        (0.0, 100.0),
        &SolveOptions::new(Output::Grid(vec![200.0])),
    )
    .unwrap_err();
    invalid(Err::<(), _>(f.error), "grid");
}

#[test]
fn retake_far_beyond_the_step_is_an_error() {
    let o = osc();
    let mut d = Dopri5::new(tol());
    d.init(&o, 0.0, &o.rest_state(), 10.0).unwrap();
    d.step(&o).unwrap();
    let t = d.t();
    assert!(matches!(d.retake(&o, 1e6), Err(Error::OutsideStep { .. })));
    // a few ulps beyond is fine, and the state stays sane
    d.retake(&o, t + 4.0 * f64::EPSILON * t.max(1.0)).unwrap();
    assert!(d.state().iter().all(|v| v.abs() < 1.0));
}

/// `g = sin(6π t) − ½` has 6 roots in [0, 1] and `g(0) = g(1) = −½`: Rk4
/// with h = 1 sees none of them at its step ends, `Event::sampled` finds all.
#[test]
fn fast_events_are_found_with_sampling() {
    struct Clock;
    impl OdeSystem for Clock {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) {
            dy[0] = 1.0;
        }
    }
    let g = |_: &Clock, _t: f64, y: &[f64]| (6.0 * PI * y[0]).sin() - 0.5;
    let run = |ev: Event<Clock>| {
        solve(
            &Clock,
            &mut Rk4::new(1.0).unwrap(),
            &[0.0],
            (0.0, 1.0),
            &SolveOptions::new(Output::Final).event(ev),
        )
        .unwrap()
        .events
    };
    assert_eq!(run(Event::new(g)).len(), 0);
    let found = run(Event::new(g).sampled(64));
    // roots: 6π t = π/6 + 2πm or 5π/6 + 2πm
    let mut exact: Vec<f64> = (0..3)
        .flat_map(|m| [PI / 6.0, 5.0 * PI / 6.0].map(|r| (r + 2.0 * PI * m as f64) / (6.0 * PI)))
        .collect();
    exact.sort_by(f64::total_cmp);
    assert_eq!(found.len(), exact.len());
    for (e, t) in found.iter().zip(&exact) {
        assert!((e.t - t).abs() < 1e-9, "{} vs {t}", e.t);
    }
}

/// Exact stick-slip cycle of `ẍ + x = n f(v0 − ẋ)` (static `f_s`, kinetic
/// `f_d`, no damping): stick from `x_r = 2 x_d − x_b` to the breakaway
/// `x_b = n f_s` with the belt (time `(x_b − x_r)/v0`), then slip for a phase
/// `π + 2ψ`, `tan ψ = v0 / (x_b − x_d)`. Two mode switches per cycle.
#[test]
fn set_valued_belt_mode_switches_equal_the_physical_boundaries() {
    let (n, f_s, f_d, v0) = (1.0, 0.4, 0.3, 0.2);
    let (x_b, x_d) = (n * f_s, n * f_d);
    let x_r = 2.0 * x_d - x_b;
    let t_stick = (x_b - x_r) / v0;
    let period = t_stick + PI + 2.0 * v0.atan2(x_b - x_d);
    let law = CoulombStribeck::new(Stribeck::new(f_s, f_d, 1e-14, 2.0).unwrap());
    let belt = Belt::new(1.0, 0.0, vec![(n, v0, law)], Zero).unwrap();
    let mut y0 = belt.rest_state();
    y0[0] = x_r;
    y0[1] = v0; // sticking at the start of a stick phase
    let cycles = 40.0;
    let t_end = (cycles + 0.5) * period;
    // boundaries in (0, t_end]: breakaways at t_stick + kP, re-sticks at (k+1)P
    let mut exact = Vec::new();
    for k in 0..=cycles as usize {
        exact.push(t_stick + k as f64 * period);
        exact.push((k + 1) as f64 * period);
    }
    exact.retain(|&t| t <= t_end);
    // (Rodas4 at 1e-8 used to fail with NonFinite at the first breakaway,
    // after switching back and forth four times within 2e-8)
    // the same belt as a MechanicalSystem (issue #10): the same guard offset and
    // velocity projection, so the same switch count
    let mech = belt.to_mechanical().unwrap();
    for (rtol, rodas, general) in [
        (1e-10, false, false),
        (1e-6, false, false),
        (1e-6, true, false),
        (1e-8, true, false),
        (1e-10, false, true),
        (1e-6, false, true),
        (1e-6, true, true),
        (1e-8, true, true),
    ] {
        let tol = Tolerances::new(rtol, 1e-2 * rtol).unwrap();
        let opts = SolveOptions::new(Output::Final).record_mode_switches();
        let traj = match (rodas, general) {
            (true, false) => solve(&belt, &mut Rodas4::new(tol), &y0, (0.0, t_end), &opts),
            (false, false) => solve(&belt, &mut Dopri5::new(tol), &y0, (0.0, t_end), &opts),
            (true, true) => {
                let opts = SolveOptions::new(Output::Final).record_mode_switches();
                solve(&mech, &mut Rodas4::new(tol), &y0, (0.0, t_end), &opts)
            }
            (false, true) => {
                let opts = SolveOptions::new(Output::Final).record_mode_switches();
                solve(&mech, &mut Dopri5::new(tol), &y0, (0.0, t_end), &opts)
            }
        }
        .unwrap();
        let switches: Vec<f64> = traj
            .events
            .iter()
            .filter(|e| matches!(e.source, EventSource::Guard(_)))
            .map(|e| e.t)
            .collect();
        assert_eq!(
            switches.len(),
            exact.len(),
            "{rtol} {rodas} {general}: {switches:?}"
        );
        for (s, e) in switches.iter().zip(&exact) {
            assert!(
                (s - e).abs() < 1e3 * rtol.sqrt(),
                "{rtol} {rodas} {general}: switch at {s}, boundary at {e}"
            );
        }
    }
}

/// Forced oscillator with the set-valued law: stick phases at the velocity
/// reversals. Physical invariants of the mode sequence (no closed form for the
/// switch times): no mode lasts a vanishing time, and every slip mode `m`
/// has `m·v_rel > 0` in its middle. Before the fix, 136 of 217 switches
/// (Rodas4) came within 10⁻⁶ of the previous one, flipping into the wrong
/// slip direction right after a breakaway.
#[test]
fn set_valued_oscillator_modes_are_physical() {
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.1, 2.0).unwrap());
    let o = Oscillator::new(1.0, 0.02, 0.5, law, Harmonic::uniform(1.0, 1.0).unwrap()).unwrap();
    let t_end = 40.0 * 2.0 * PI;
    let mut counts = Vec::new();
    for dopri in [true, false] {
        let opts = SolveOptions::new(Output::Final)
            .record_mode_switches()
            .keep_dense();
        let y0 = o.rest_state();
        let traj = if dopri {
            solve(&o, &mut Dopri5::new(tol()), &y0, (0.0, t_end), &opts)
        } else {
            solve(&o, &mut Rodas4::new(tol()), &y0, (0.0, t_end), &opts)
        }
        .unwrap();
        let switches: Vec<_> = traj
            .events
            .iter()
            .filter(|e| matches!(e.source, EventSource::Guard(0)))
            .collect();
        let mut y = [0.0; 3];
        for w in switches.windows(2) {
            let (a, b) = (w[0].t, w[1].t);
            assert!(
                b - a > 1e-3,
                "dopri {dopri}: mode of length {} at {a}",
                b - a
            );
            // the mode between them (the record holds the state before its switch)
            let m = w[1].y[2];
            if m != 0.0 {
                traj.interpolate(0.5 * (a + b), &mut y).unwrap();
                assert!(m * o.relative_velocity(0, &y) > 0.0, "slip {m} at {a}");
            }
        }
        counts.push(switches.len());
    }
    assert_eq!(counts[0], counts[1], "{counts:?}");
    assert!(counts[0] >= 80, "{counts:?}");
}

// ---------------------------------------------------------------- papercuts

#[test]
fn set_stop_time_needs_no_system_type() {
    let o = osc();
    let mut r = Rodas4::new(tol());
    assert!(matches!(
        r.set_stop_time(5.0),
        Err(Error::NotInitialised { .. })
    ));
    r.init(&o, 0.0, &o.rest_state(), 1.0).unwrap();
    r.set_stop_time(5.0).unwrap(); // Stepper::set_stop_time, no `Integrator::<Osc>::`
    assert_eq!(r.t_stop(), 5.0);
}

#[test]
fn a_trajectory_can_keep_its_dense_output() {
    // ẍ + x = 0 from (1, 0): x = cos t
    struct Spring;
    impl OdeSystem for Spring {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = -y[0];
        }
    }
    impl OdeJacobian for Spring {
        fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut nalgebra::DMatrix<f64>) {
            jac.fill(0.0);
            jac[(0, 1)] = 1.0;
            jac[(1, 0)] = -1.0;
        }
    }
    let opts = || SolveOptions::new(Output::Final).keep_dense();
    let d = solve(
        &Spring,
        &mut Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &[1.0, 0.0],
        (0.0, 10.0),
        &opts(),
    )
    .unwrap();
    let r = solve(
        &Spring,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10).unwrap()),
        &[1.0, 0.0],
        (0.0, 10.0),
        &opts(),
    )
    .unwrap();
    let mut y = [0.0; 2];
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        d.interpolate(t, &mut y).unwrap();
        assert!((y[0] - t.cos()).abs() < 1e-8, "Dopri5 at {t}: {}", y[0]);
        r.interpolate(t, &mut y).unwrap();
        assert!((y[0] - t.cos()).abs() < 1e-5, "Rodas4 at {t}: {}", y[0]);
    }
    assert!(matches!(
        d.interpolate(10.5, &mut y),
        Err(Error::OutsideStep { .. })
    ));
    let plain = solve(
        &Spring,
        &mut Rk4::new(0.1).unwrap(),
        &[1.0, 0.0],
        (0.0, 1.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap();
    assert!(!plain.has_dense_output());
    assert!(matches!(
        plain.interpolate(0.5, &mut y),
        Err(Error::Unsupported { .. })
    ));
}

#[test]
fn with_natural_frequencies_of_the_wrong_length_blames_them() {
    let law = Arctangent::new(Stribeck::coulomb(0.3).unwrap(), 100.0).unwrap();
    let chain = Chain::cyclic(4, law, Zero, ChainParams::default()).unwrap();
    let e = chain.with_natural_frequencies(vec![1.0; 3]).unwrap_err();
    match e {
        Error::DimensionMismatch {
            what,
            expected: 4,
            found: 3,
        } => assert!(what.starts_with("natural_frequencies"), "{what}"),
        e => panic!("{e:?}"),
    }
}

#[test]
fn a_one_blade_chain_asks_for_at_least_two() {
    let law = Arctangent::new(Stribeck::coulomb(0.3).unwrap(), 100.0).unwrap();
    let e = CyclicChain::<1, _, _>::uniform(law, Zero, ChainParams::default()).unwrap_err();
    assert_eq!(
        e,
        Error::TooFew {
            what: "bodies",
            min: 2,
            found: 1
        }
    );
    assert!(e.to_string().contains("at least 2"), "{e}");
}

#[test]
fn grid_and_span_errors_report_the_value_given() {
    let o = osc();
    let y0 = o.rest_state();
    let f = solve(
        &o,
        &mut Rodas4::new(tol()),
        &y0,
        (0.0, 10.0),
        &SolveOptions::new(Output::Grid(vec![1.0, 3.0, 2.0])),
    )
    .unwrap_err();
    assert!(
        matches!(f.error, Error::InvalidParameter { name: "grid", value, .. } if value == 2.0),
        "{:?}",
        f.error
    );
    // a rejected input computed nothing: no "(after 0 samples)"
    assert!(!f.to_string().contains("after"), "{f}");
    let e = dissipation(&o, &mut Rodas4::new(tol()), &y0, f64::NAN, 1.0, 10);
    invalid(e, "t0");
    let f: Failure = solve(
        &o,
        &mut Rodas4::new(tol()),
        &y0,
        (f64::NAN, 1.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap_err();
    invalid(Err::<(), _>(f.error), "t0");
    // an empty or unsorted sweep range: no NaN nobody gave
    use stickslip::analysis::bifurcation::MonteCarlo;
    let e = MonteCarlo::new(vec![], 1, 7);
    assert!(matches!(e, Err(Error::TooFew { .. })), "{e:?}");
    let e = MonteCarlo::new(vec![0.1, 0.3, 0.2], 1, 7);
    assert!(
        matches!(e, Err(Error::InvalidParameter { value, .. }) if value == 0.2),
        "{e:?}"
    );
}

#[test]
fn per_period_reports_no_negative_zero() {
    let phases = vec![
        Phase {
            start: 0.0,
            end: 1.0,
            stuck: false,
        },
        Phase {
            start: 1.0,
            end: 2.0,
            stuck: true,
        },
    ];
    let stats = per_period(&phases, 0.0, 1.0, 2).unwrap();
    assert_eq!(stats[0].stuck_fraction, 0.0);
    assert!(stats[0].stuck_fraction.is_sign_positive());
    assert_eq!(format!("{:.3}", stats[0].stuck_fraction), "0.000");
    assert_eq!(stats[1].stuck_fraction, 1.0);
}

#[test]
fn contact_indices_beyond_the_system_panic_as_documented() {
    // `FrictionSystem` methods index like slices (documented `# Panics`)
    let o = osc();
    let y = o.rest_state();
    assert_eq!(o.relative_velocity(0, &y), 0.0);
    let r = std::panic::catch_unwind(|| o.relative_velocity(5, &y));
    assert!(r.is_err());
}

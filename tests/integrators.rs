//! Explicit integrators, the solve driver, events and error paths.
//!
//! Oracle: the damped linear oscillator x'' + 2ζx' + x = 0 with its exact
//! solution; convergence orders from the error ratio of halved steps.

use std::f64::consts::PI;

use stickslip::excitation::RampedHalfSine;
use stickslip::integrate::{
    solve, solve_more, Direction, Dopri5, Event, EventSource, Integrator, Output, Rk4,
    SolveOptions, Stepper, Tolerances,
};
use stickslip::system::OdeSystem;
use stickslip::Error;

const ZETA: f64 = 0.1;

/// x'' + 2ζx' + x = 0.
struct Damped;
impl OdeSystem for Damped {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -2.0 * ZETA * y[1] - y[0];
    }
}

/// Exact solution from x(0) = 1, x'(0) = 0.
fn exact(t: f64) -> [f64; 2] {
    let wd = (1.0 - ZETA * ZETA).sqrt();
    let e = (-ZETA * t).exp();
    let (s, c) = (wd * t).sin_cos();
    let x = e * (c + ZETA / wd * s);
    let v = -e * s / wd;
    [x, v]
}

fn final_error<I: Integrator<Damped>>(mut integ: I, t_end: f64) -> f64 {
    integ.init(&Damped, 0.0, &[1.0, 0.0], t_end).unwrap();
    while integ.t() < t_end {
        integ.step(&Damped).unwrap();
    }
    assert_eq!(integ.t(), t_end, "the last step lands on the stop time");
    let e = exact(t_end);
    let y = integ.state();
    ((y[0] - e[0]).powi(2) + (y[1] - e[1]).powi(2)).sqrt()
}

fn observed_order(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn rk4_converges_with_order_four() {
    let errs: Vec<f64> = [0.2, 0.1, 0.05, 0.025]
        .iter()
        .map(|&h| final_error(Rk4::new(h).unwrap(), 10.0))
        .collect();
    for p in observed_order(&errs) {
        assert!((p - 4.0).abs() < 0.25, "RK4 order {p}, errors {errs:?}");
    }
}

#[test]
fn dopri5_converges_with_order_five() {
    let errs: Vec<f64> = [0.4, 0.2, 0.1, 0.05]
        .iter()
        .map(|&h| final_error(Dopri5::fixed_step(h).unwrap(), 10.0))
        .collect();
    for p in observed_order(&errs) {
        assert!((p - 5.0).abs() < 0.35, "DOPRI5 order {p}, errors {errs:?}");
    }
}

#[test]
fn dopri5_error_follows_the_tolerance() {
    // global error shrinks roughly in proportion to the tolerance
    let mut last = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let tol = Tolerances::new(rtol, rtol * 1e-2).unwrap();
        let err = final_error(Dopri5::new(tol), 20.0);
        assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
        assert!(err < last);
        last = err;
    }
}

#[test]
fn dense_output_orders() {
    // Hermite (RK4) is 3rd order in h, DOPRI5's continuous extension 4th order
    fn dense_error<I: Integrator<Damped>>(mut integ: I) -> f64 {
        integ.init(&Damped, 0.0, &[1.0, 0.0], 5.0).unwrap();
        let mut worst = 0.0f64;
        let mut out = [0.0; 2];
        while integ.t() < 5.0 {
            integ.step(&Damped).unwrap();
            for s in [0.25, 0.5, 0.75] {
                let t = integ.t_prev() + s * (integ.t() - integ.t_prev());
                integ.interpolate(t, &mut out).unwrap();
                worst = worst.max((out[0] - exact(t)[0]).abs());
            }
        }
        worst
    }
    let rk = [0.2, 0.1].map(|h| dense_error(Rk4::new(h).unwrap()));
    let dp = [0.4, 0.2].map(|h| dense_error(Dopri5::fixed_step(h).unwrap()));
    let (p_rk, p_dp) = ((rk[0] / rk[1]).log2(), (dp[0] / dp[1]).log2());
    assert!(p_rk > 3.6, "Hermite dense output order {p_rk}");
    assert!(p_dp > 3.7, "DOPRI5 dense output order {p_dp}");
}

#[test]
fn grid_and_stroboscopic_output_use_dense_output() {
    let tol = Tolerances::new(1e-10, 1e-12).unwrap();
    let grid: Vec<f64> = (0..=40).map(|k| k as f64 * 0.25).collect();
    let traj = solve(
        &Damped,
        &mut Dopri5::new(tol),
        &[1.0, 0.0],
        (0.0, 10.0),
        &SolveOptions::new(Output::Grid(grid.clone())),
    )
    .unwrap();
    assert_eq!(traj.times(), &grid[..]);
    for (t, y) in traj.iter() {
        assert!((y[0] - exact(t)[0]).abs() < 1e-8);
    }
    let free = solve(
        &Damped,
        &mut Dopri5::new(tol),
        &[1.0, 0.0],
        (0.0, 10.0),
        &SolveOptions::new(Output::Final),
    )
    .unwrap();
    assert_eq!(
        traj.stats, free.stats,
        "grid samples must not change the steps"
    );
    let strobe = solve(
        &Damped,
        &mut Dopri5::new(tol),
        &[1.0, 0.0],
        (0.0, 10.0),
        &SolveOptions::new(Output::Stroboscopic {
            period: PI,
            first: 0.0,
        }),
    )
    .unwrap();
    assert_eq!(strobe.len(), 4); // 0, π, 2π, 3π
    for (k, (t, y)) in strobe.iter().enumerate() {
        assert!((t - k as f64 * PI).abs() < 1e-12);
        assert!((y[0] - exact(t)[0]).abs() < 1e-8);
    }
}

/// Free fall from height 1: y'' = −1.
struct Fall;
impl OdeSystem for Fall {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -1.0;
    }
}

#[test]
fn terminal_event_stops_exactly_at_the_root() {
    // y = 1 − t²/2 reaches the ground at t = √2
    for integ in [
        Box::new(Dopri5::new(Tolerances::new(1e-8, 1e-10).unwrap())) as Box<dyn Integrator<Fall>>,
        Box::new(Rk4::new(0.3).unwrap()),
    ] {
        let mut integ = integ;
        let opts = SolveOptions::new(Output::Steps).event(
            Event::new(|_: &Fall, _t, y: &[f64]| y[0])
                .direction(Direction::Falling)
                .terminal(),
        );
        let traj = solve(&Fall, integ.as_mut(), &[1.0, 0.0], (0.0, 10.0), &opts).unwrap();
        let root = 2f64.sqrt();
        assert_eq!(traj.stopped_by, Some(0));
        assert_eq!(traj.events.len(), 1);
        assert!(
            (traj.events[0].t - root).abs() < 1e-12,
            "{}",
            traj.events[0].t
        );
        assert!(
            (integ.t() - root).abs() < 1e-12,
            "integrator sits at the event"
        );
        assert!(integ.state()[0].abs() < 1e-12);
        assert_eq!(traj.last_state().unwrap(), integ.state());
        // continue after the terminal event: the event is not found again at its own root
        let more = solve_more(
            &Fall,
            integ.as_mut(),
            3.0,
            &SolveOptions::new(Output::Final),
        )
        .unwrap();
        assert!((more.state(0)[0] - (1.0 - 4.5)).abs() < 1e-9);
    }
}

#[test]
fn non_terminal_events_in_both_directions() {
    // x(t) of the damped oscillator crosses zero at ω_d t = atan2(−1, ζ/ω_d) + kπ
    let wd = (1.0 - ZETA * ZETA).sqrt();
    let opts = SolveOptions::new(Output::Final)
        .event(Event::new(|_: &Damped, _t, y: &[f64]| y[0]))
        .event(Event::new(|_: &Damped, _t, y: &[f64]| y[1]).direction(Direction::Rising));
    let traj = solve(
        &Damped,
        &mut Dopri5::new(Tolerances::new(1e-9, 1e-12).unwrap()),
        &[1.0, 0.0],
        (0.0, 20.0),
        &opts,
    )
    .unwrap();
    let zeros: Vec<f64> = traj
        .events
        .iter()
        .filter(|e| e.source == EventSource::User(0))
        .map(|e| e.t)
        .collect();
    let first = (-wd / ZETA).atan().rem_euclid(PI) / wd;
    for (k, t) in zeros.iter().enumerate() {
        let expected = first + k as f64 * PI / wd;
        assert!((t - expected).abs() < 1e-8, "zero {k}: {t} vs {expected}");
    }
    assert_eq!(zeros.len(), 6);
    // v = −e^{−ζt} sin(ω_d t)/ω_d rises through 0 at ω_d t = (2k + 1)π
    let rising: Vec<f64> = traj
        .events
        .iter()
        .filter(|e| e.source == EventSource::User(1))
        .map(|e| e.t)
        .collect();
    assert!(rising.iter().all(|e| e > &0.0));
    for (k, t) in rising.iter().enumerate() {
        let expected = (2 * k + 1) as f64 * PI / wd;
        assert!((t - expected).abs() < 1e-7, "rising {k}: {t} vs {expected}");
    }
}

/// x' = v, v' = pulse force of eq. 13 on one body.
struct Pulsed(RampedHalfSine);
impl OdeSystem for Pulsed {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        use stickslip::excitation::Excitation;
        dy[0] = y[1];
        dy[1] = self.0.force(t, 0) - y[0];
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        use stickslip::excitation::Excitation;
        self.0.next_kink(t)
    }
}

impl stickslip::system::OdeJacobian for Pulsed {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut nalgebra::DMatrix<f64>) {
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -1.0;
    }
}

#[test]
fn integrators_step_onto_every_pulse_edge() {
    let sys = Pulsed(RampedHalfSine::new(vec![1.0], 0.0, 1.7, 0.3).unwrap());
    // body 0 has no phase offset: its pulse edges are at t = mπ/ω
    let kinks: Vec<f64> = (1..=12)
        .map(|m| m as f64 * PI / 1.7)
        .filter(|&t| t < 20.0)
        .collect();
    for integ in [
        Box::new(Dopri5::new(Tolerances::new(1e-6, 1e-9).unwrap())) as Box<dyn Integrator<Pulsed>>,
        Box::new(Rk4::new(0.37).unwrap()),
    ] {
        let mut integ = integ;
        let traj = solve(
            &sys,
            integ.as_mut(),
            &[0.0, 0.0],
            (0.0, 20.0),
            &SolveOptions::new(Output::Steps),
        )
        .unwrap();
        for k in &kinks {
            assert!(
                traj.times().iter().any(|t| t == k),
                "no step ends on the kink {k}"
            );
        }
    }
}

// ---- bad input and failures ----

#[test]
fn rejects_non_positive_tolerances() {
    assert!(matches!(
        Tolerances::new(0.0, 1e-9),
        Err(Error::InvalidParameter { name: "rtol", .. })
    ));
    assert!(matches!(
        Tolerances::new(1e-6, -1.0),
        Err(Error::InvalidParameter { name: "atol", .. })
    ));
    assert!(matches!(
        Tolerances::new(f64::NAN, 1e-9),
        Err(Error::InvalidParameter { name: "rtol", .. })
    ));
    assert!(matches!(
        Rk4::new(0.0),
        Err(Error::InvalidParameter { name: "h", .. })
    ));
}

#[test]
fn rejects_a_backwards_time_span() {
    let r = solve(
        &Damped,
        &mut Rk4::new(0.1).unwrap(),
        &[1.0, 0.0],
        (1.0, 0.0),
        &SolveOptions::new(Output::Final),
    );
    assert!(matches!(
        r.unwrap_err().error,
        Error::InvalidParameter { name: "t_end", .. }
    ));
}

#[test]
fn rejects_a_state_of_the_wrong_length() {
    let r = solve(
        &Damped,
        &mut Rk4::new(0.1).unwrap(),
        &[1.0],
        (0.0, 1.0),
        &SolveOptions::new(Output::Final),
    );
    assert!(matches!(
        r.unwrap_err().error,
        Error::DimensionMismatch {
            expected: 2,
            found: 1,
            ..
        }
    ));
}

#[test]
fn rejects_unsorted_grid() {
    let r = solve(
        &Damped,
        &mut Rk4::new(0.1).unwrap(),
        &[1.0, 0.0],
        (0.0, 1.0),
        &SolveOptions::new(Output::Grid(vec![0.5, 0.2])),
    );
    assert!(matches!(
        r.unwrap_err().error,
        Error::InvalidParameter { name: "grid", .. }
    ));
}

/// y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
struct BlowUp;
impl OdeSystem for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[0] * y[0];
    }
}

#[test]
fn blow_up_is_reported_with_its_time_and_keeps_the_partial_trajectory() {
    let f = solve(
        &BlowUp,
        &mut Rk4::new(1e-3).unwrap(),
        &[1.0],
        (0.0, 2.0),
        &SolveOptions::new(Output::Steps),
    )
    .unwrap_err();
    match f.error {
        Error::NonFinite { t } => assert!(t > 0.99 && t < 1.01, "blew up at {t}"),
        e => panic!("expected NonFinite, got {e:?}"),
    }
    assert!(f.partial.len() > 900, "samples before the blow-up are kept");
    let f = solve(
        &BlowUp,
        &mut Dopri5::new(Tolerances::new(1e-6, 1e-9).unwrap()),
        &[1.0],
        (0.0, 2.0),
        &SolveOptions::new(Output::Steps),
    )
    .unwrap_err();
    match f.error {
        Error::NonFinite { t } | Error::StepSizeTooSmall { t, .. } => {
            assert!((t - 1.0).abs() < 1e-2, "{t}")
        }
        e => panic!("expected a blow-up error, got {e:?}"),
    }
    assert!(!f.partial.is_empty());
}

/// A right-hand side with a jump of 1e30: no step can pass it within tolerance.
struct Cliff;
impl OdeSystem for Cliff {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = if y[0] < 1.0 { 1.0 } else { -1e30 };
    }
}

#[test]
fn step_size_underflow_is_reported_with_t_and_h() {
    let f = solve(
        &Cliff,
        &mut Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &[0.0],
        (0.0, 2.0),
        &SolveOptions::new(Output::Steps),
    )
    .unwrap_err();
    match f.error {
        Error::StepSizeTooSmall { t, h } => {
            assert!((t - 1.0).abs() < 1e-6, "{t}");
            assert!(h < 1e-14);
        }
        e => panic!("expected StepSizeTooSmall, got {e:?}"),
    }
    assert!(f.partial.len() > 1);
}

#[test]
fn step_limit_is_enforced() {
    let f = solve(
        &Damped,
        &mut Rk4::new(0.01).unwrap(),
        &[1.0, 0.0],
        (0.0, 10.0),
        &SolveOptions::new(Output::Steps).max_steps(50),
    )
    .unwrap_err();
    assert!(matches!(f.error, Error::TooManySteps { max: 50, .. }));
    assert_eq!(f.partial.len(), 51);
    let e: Error = f.into();
    assert!(e.to_string().contains("50"));
}

#[test]
fn dense_output_outside_the_step_is_an_error() {
    let mut rk = Rk4::new(0.1).unwrap();
    rk.init(&Damped, 0.0, &[1.0, 0.0], 1.0).unwrap();
    rk.step(&Damped).unwrap();
    let mut out = [0.0; 2];
    assert!(matches!(
        rk.interpolate(0.5, &mut out),
        Err(Error::OutsideStep { .. })
    ));
    assert!(matches!(
        rk.interpolate(0.05, &mut [0.0; 3]),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn a_stop_time_a_few_ulps_after_a_kink_is_reached() {
    // stroboscopic windows of eq. 13 start on pulse edges: the stop time may
    // fall a rounding error behind a kink (regression: StepSizeTooSmall)
    let sys = Pulsed(RampedHalfSine::new(vec![1.0], 0.0, 1.7, 0.3).unwrap());
    // a gap of 8 ulps-of-t: wider than the snap of a landing step (4ε|t|),
    // narrower than the smallest step (16ε|t|)
    let kink = 352.0 * PI / 1.7;
    let stop = kink * (1.0 + 8.0 * f64::EPSILON);
    assert!(stop > kink);
    for integ in [
        Box::new(Dopri5::new(Tolerances::new(1e-6, 1e-9).unwrap())) as Box<dyn Integrator<Pulsed>>,
        Box::new(Rk4::new(0.37).unwrap()),
    ] {
        let mut integ = integ;
        let traj = solve(
            &sys,
            integ.as_mut(),
            &[0.0, 0.0],
            (0.0, stop),
            &SolveOptions::new(Output::Final),
        )
        .unwrap();
        assert_eq!(traj.time(0), stop);
    }
}

/// The damped oscillator with a kink of the "excitation" one ulp after each
/// multiple of `T`: a stroboscopic stop time `kT` that misses its pulse edge
/// by rounding.
struct UlpEdge(f64);
impl OdeSystem for UlpEdge {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        Damped.rhs(t, y, dy)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        let k = (t / self.0).floor().max(0.0);
        (0..3)
            .map(|m| {
                let e = (k + m as f64) * self.0;
                f64::from_bits(e.to_bits() + 1)
            })
            .find(|&e| e > t)
    }
}
impl stickslip::system::OdeJacobian for UlpEdge {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut nalgebra::DMatrix<f64>) {
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -1.0;
        jac[(1, 1)] = -2.0 * ZETA;
    }
}

#[test]
fn a_stop_time_one_ulp_before_a_kink_does_not_underflow_the_step() {
    // solve to T, then on to 2T, 3T: the cached kink T + ulp lies one ulp
    // ahead of the integrator's time (was StepSizeTooSmall, h = 1 ulp)
    let period = 2.0 * PI / 1.1826511627906977;
    let sys = UlpEdge(period);
    let tol = Tolerances::new(1e-10, 1e-12).unwrap();
    for integ in [
        Box::new(Dopri5::new(tol)) as Box<dyn Integrator<UlpEdge>>,
        Box::new(Rk4::new(0.01).unwrap()),
        Box::new(stickslip::integrate::Rodas4::new(tol)),
    ] {
        let mut integ = integ;
        let opts = SolveOptions::new(Output::Final);
        solve(&sys, integ.as_mut(), &[1.0, 0.0], (0.0, period), &opts).unwrap();
        for k in 2..=40 {
            let t_end = k as f64 * period;
            let traj = solve_more(&sys, integ.as_mut(), t_end, &opts)
                .unwrap_or_else(|f| panic!("solve_more to {t_end}: {}", f.error));
            let y = traj.state(0);
            let ex = exact(t_end);
            assert!(
                (y[0] - ex[0]).abs() < 1e-6 && (y[1] - ex[1]).abs() < 1e-6,
                "{y:?} vs {ex:?} at {t_end}"
            );
        }
    }
}

#[test]
fn steady_state_of_a_six_blade_chain_under_eq13_reaches_its_stroboscopic_stop_times() {
    // the reported case: 6 blades, arctangent contacts, the 1-ND running wave
    // of eq. 13; every stop time kT falls on a pulse edge of blade 0 and the
    // rounded edge lay an ulp ahead (StepSizeTooSmall at t ≈ 15.94, h = 1.8e-15)
    use stickslip::analysis::steady::{steady_state, SteadyOptions};
    use stickslip::prelude::*;
    use stickslip::system::ChainParams;
    let omega = 1.1826511627906977;
    let law = Arctangent::new(Stribeck::coulomb(0.3).unwrap(), 100.0).unwrap();
    let wave =
        RampedHalfSine::running_wave(1.0, stickslip::presets::PULSE_RAMP, omega, 6, 1).unwrap();
    let params = ChainParams {
        damping: 0.01,
        normal_load: 0.4,
        coupling: stickslip::presets::kappa_open(),
    };
    let sys: CyclicChain<6, _, _> = CyclicChain::uniform(law, wave, params).unwrap();
    let opts = SteadyOptions::new(2.0 * PI / omega)
        .unwrap()
        .min_periods(6)
        .max_periods(6);
    let mut integ = Dopri5::new(Tolerances::new(1e-10, 1e-12).unwrap());
    let s = steady_state(&sys, &mut integ, &sys.rest_state(), 0.0, &opts).unwrap();
    assert_eq!(s.periods, 6);
    assert!((s.t - 12.0 * PI / omega).abs() < 1e-12);
}

/// A hybrid system whose guard 0 the cubic Hermite interpolant of [`Rk4`]
/// gets wrong while the steps themselves are exact: `p′ = 64(t − ½)³`, so
/// `p = 16(t − ½)⁴ + ε` (RK4 is Simpson's rule for a time-only right-hand
/// side, exact for a cubic), whose Hermite interpolant on the step `[0, 1]` is
/// `2(2t − 1)² − 1 + ε`, one below `p` at `t = ½`. Guard 0 is `m₀ p` (mode
/// `m₀ = ±1`, flipped by a switch); guard 1 is `m₁ (T₁ − c)` on the clock
/// `c′ = 1`, a plain crossing at `c = T₁`.
struct Dip {
    eps: f64,
    t1: f64,
}

impl OdeSystem for Dip {
    fn dim(&self) -> usize {
        4 // p, c, m₀, m₁
    }
    fn rhs(&self, t: f64, _y: &[f64], dy: &mut [f64]) {
        dy[0] = 64.0 * (t - 0.5).powi(3);
        dy[1] = 1.0;
        dy[2] = 0.0;
        dy[3] = 0.0;
    }
    fn rest_state(&self) -> Vec<f64> {
        vec![1.0 + self.eps, 0.0, 1.0, 1.0]
    }
    fn guards(&self) -> usize {
        2
    }
    fn guard(&self, k: usize, _t: f64, y: &[f64]) -> f64 {
        if k == 0 {
            y[2] * y[0]
        } else {
            y[3] * (self.t1 - y[1])
        }
    }
    fn switch_mode(&self, k: usize, _t: f64, y: &mut [f64]) {
        y[2 + k] = -y[2 + k];
    }
    fn is_mode_entry(&self, i: usize) -> bool {
        i >= 2
    }
    // p dips physically (ε < 0: p = 16(t − ½)⁴ + ε < 0 near t = ½)
    fn guard_dips_are_physical(&self, k: usize) -> bool {
        k == 0
    }
}

fn dip_switches(eps: f64, t1: f64) -> Vec<(usize, f64)> {
    let sys = Dip { eps, t1 };
    let opts = SolveOptions::new(Output::Final).record_mode_switches();
    let traj = solve(
        &sys,
        &mut Rk4::new(1.0).expect("step"),
        &sys.rest_state(),
        (0.0, 3.0),
        &opts,
    )
    .expect("run");
    traj.events
        .iter()
        .map(|e| match e.source {
            EventSource::Guard(k) => (k, e.t),
            EventSource::User(_) => unreachable!("no user events"),
        })
        .collect()
}

#[test]
fn a_guard_crossing_after_a_spurious_dip_of_the_interpolant_switches_on_time() {
    // ε = 0.1: p ≥ 0.1 everywhere (no switch of guard 0), but the interpolant
    // of the first step dips to −0.9 and crosses zero at t ≈ 0.165; guard 1
    // crosses at T₁ = 0.9 in the same step. The driver must judge the dip
    // spurious on the accurate (retaken) solution and still switch guard 1 at
    // T₁, not a step late.
    let s = dip_switches(0.1, 0.9);
    eprintln!("switches {s:?}");
    assert!(
        s.iter().all(|&(k, _)| k == 1),
        "guard 0 never reaches zero: {s:?}"
    );
    assert_eq!(s.len(), 1, "{s:?}");
    assert!(
        (s[0].1 - 0.9).abs() < 1e-12,
        "guard 1 switched at {}",
        s[0].1
    );
}

#[test]
fn a_real_dip_behind_an_early_interpolant_root_is_located() {
    // ε = −0.01: p < 0 on |t − ½| < (0.01/16)^{1/4} = 0.158…, so guard 0
    // falls through zero at t = ½ − (0.01/16)^{1/4}; the interpolant puts its
    // root at ≈ 0.145, where the accurate p is still +0.24, and is back above
    // zero at the step's end (p(1) = 0.99). The switch must be found on the
    // accurate solution inside the dip.
    let root = 0.5 - (0.01f64 / 16.0).powf(0.25);
    let s = dip_switches(-0.01, 2.5);
    eprintln!("switches {s:?}, root {root}");
    let first = s.iter().find(|e| e.0 == 0).expect("guard 0 must switch");
    assert!(
        (first.1 - root).abs() < 1e-12,
        "guard 0 switched at {}",
        first.1
    );
}

//! Rodas4 on stiff and non-stiff test problems: convergence order of the
//! method and of its dense output, the classic stiff benchmarks (Van der Pol
//! with μ = 1000, Robertson's kinetics) against literature values, and the
//! error paths (blow-up, dense output outside the step).

use nalgebra::DMatrix;
use stickslip::integrate::{Integrator, Rodas4, Stepper, Tolerances};
use stickslip::system::{OdeJacobian, OdeSystem};
use stickslip::Error;

#[path = "common/van_der_pol.rs"]
mod van_der_pol;
use van_der_pol::HAIRER_REFERENCE;

/// Runs `solver` from `(t0, y0)` to `t_end`; returns the final state.
fn run<S: OdeJacobian>(
    solver: &mut dyn Integrator<S>,
    sys: &S,
    t0: f64,
    y0: &[f64],
    t_end: f64,
) -> Vec<f64> {
    solver.init(sys, t0, y0, t_end).expect("valid start");
    while solver.t() < t_end {
        solver.step(sys).expect("step");
    }
    assert_eq!(solver.t(), t_end, "lands exactly on the stop time");
    solver.state().to_vec()
}

/// `[1.23e-4, …]` for the reports.
fn sci(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", items.join(", "))
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------
// damped linear oscillator x'' + 2ζx' + x = 0, x(0) = 1, x'(0) = 0

const ZETA: f64 = 0.1;

struct Damped;
impl OdeSystem for Damped {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0] - 2.0 * ZETA * y[1];
    }
}
impl OdeJacobian for Damped {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac.copy_from_slice(&[0.0, -1.0, 1.0, -2.0 * ZETA]); // column-major
    }
}

/// x = e^{−ζt}(cos ωt + ζ/ω sin ωt), x' = −e^{−ζt} sin(ωt)/ω, ω = √(1 − ζ²).
fn damped_exact(t: f64) -> [f64; 2] {
    let w = (1.0 - ZETA * ZETA).sqrt();
    let e = (-ZETA * t).exp();
    [
        e * ((w * t).cos() + ZETA / w * (w * t).sin()),
        -e * (w * t).sin() / w,
    ]
}

/// log2 of successive error ratios for step sizes halving.
fn observed_orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn fixed_step_convergence_is_of_order_four() {
    let t_end = 10.0;
    let mut errs = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let mut r = Rodas4::fixed_step(h).unwrap();
        let r: &mut dyn Integrator<Damped> = &mut r;
        let y = run(r, &Damped, 0.0, &[1.0, 0.0], t_end);
        assert_eq!(r.stats().rejected, 0);
        assert_eq!(r.stats().accepted, (t_end / h).round() as usize);
        errs.push(max_abs_diff(&y, &damped_exact(t_end)));
    }
    let orders = observed_orders(&errs);
    println!(
        "Rodas4 global errors {}, observed orders {orders:.3?}",
        sci(&errs)
    );
    for p in orders {
        assert!((3.6..=4.6).contains(&p), "order {p}");
    }
}

/// y' = −2y + cos t, y(0) = 0 (non-autonomous: exercises the ∂F/∂t terms).
struct Forced;
impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -2.0 * y[0] + t.cos();
    }
}
impl OdeJacobian for Forced {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = -2.0;
    }
}

#[test]
fn non_autonomous_fixed_step_convergence_is_of_order_four() {
    let exact = |t: f64| (2.0 * t.cos() + t.sin()) / 5.0 - 0.4 * (-2.0 * t).exp();
    let mut errs = Vec::new();
    for h in [0.2, 0.1, 0.05] {
        let mut r = Rodas4::fixed_step(h).unwrap();
        let r: &mut dyn Integrator<Forced> = &mut r;
        let y = run(r, &Forced, 0.0, &[0.0], 10.0);
        errs.push((y[0] - exact(10.0)).abs());
    }
    let orders = observed_orders(&errs);
    println!(
        "forced: global errors {}, observed orders {orders:.3?}",
        sci(&errs)
    );
    for p in orders {
        assert!((3.6..=4.6).contains(&p), "order {p}");
    }
}

#[test]
fn initial_and_max_step_give_the_same_fixed_steps() {
    // the adaptive integrator pinned to h by with_initial_step + with_max_step,
    // tolerances loose enough never to reject: identical to fixed_step(h)
    let h = 0.05;
    let tol = Tolerances::new(1e-2, 1e-2).unwrap();
    let mut pinned = Rodas4::new(tol)
        .with_initial_step(h)
        .unwrap()
        .with_max_step(h)
        .unwrap();
    let pinned: &mut dyn Integrator<Damped> = &mut pinned;
    let y = run(pinned, &Damped, 0.0, &[1.0, 0.0], 10.0);
    assert_eq!(pinned.stats().rejected, 0);
    let mut fixed = Rodas4::fixed_step(h).unwrap();
    let fixed: &mut dyn Integrator<Damped> = &mut fixed;
    let y_fixed = run(fixed, &Damped, 0.0, &[1.0, 0.0], 10.0);
    assert!(max_abs_diff(&y, &y_fixed) < 1e-14);
    assert_eq!(pinned.stats().accepted, fixed.stats().accepted);
}

#[test]
fn dense_output_is_of_order_three() {
    // (a) one step from the exact initial value: the interpolation error at
    //     interior points is local, O(h^4) for a 3rd-order continuous extension
    let mut local = Vec::new();
    for h in [0.2, 0.1, 0.05, 0.025] {
        let mut r = Rodas4::fixed_step(h).unwrap();
        let r: &mut dyn Integrator<Damped> = &mut r;
        r.init(&Damped, 0.0, &[1.0, 0.0], 1.0).unwrap();
        r.step(&Damped).unwrap();
        let mut e: f64 = 0.0;
        let mut out = [0.0; 2];
        for theta in [0.25, 0.5, 0.75] {
            r.interpolate(theta * h, &mut out).unwrap();
            e = e.max(max_abs_diff(&out, &damped_exact(theta * h)));
        }
        local.push(e);
    }
    let p_local = observed_orders(&local);
    println!(
        "dense output, one step: errors {}, log2 ratios {p_local:.3?}",
        sci(&local)
    );
    for p in p_local {
        assert!(p >= 3.7, "local dense error exponent {p} (expected ≈ 4)");
    }
    // (b) mid-step points over a whole integration: max error of the dense
    //     output decreases at least like h^3
    let mut global = Vec::new();
    for h in [0.1, 0.05, 0.025] {
        let mut r = Rodas4::fixed_step(h).unwrap();
        let r: &mut dyn Integrator<Damped> = &mut r;
        r.init(&Damped, 0.0, &[1.0, 0.0], 10.0).unwrap();
        let mut e: f64 = 0.0;
        let mut out = [0.0; 2];
        while r.t() < 10.0 {
            r.step(&Damped).unwrap();
            let tm = 0.5 * (r.t_prev() + r.t());
            r.interpolate(tm, &mut out).unwrap();
            e = e.max(max_abs_diff(&out, &damped_exact(tm)));
            // the dense output reproduces both ends of the step
            r.interpolate(r.t(), &mut out).unwrap();
            assert!(max_abs_diff(&out, r.state()) < 1e-15);
        }
        global.push(e);
    }
    let p_global = observed_orders(&global);
    println!(
        "dense output, mid-step over [0, 10]: errors {}, orders {p_global:.3?}",
        sci(&global)
    );
    for p in p_global {
        assert!(p >= 3.0, "dense output order {p}");
    }
}

#[test]
fn adaptive_error_scales_with_tolerance() {
    // tolerance proportionality on a non-stiff problem, with the counters
    let mut prev = f64::INFINITY;
    for rtol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let mut r = Rodas4::new(Tolerances::new(rtol, rtol).unwrap());
        let r: &mut dyn Integrator<Damped> = &mut r;
        let y = run(r, &Damped, 0.0, &[1.0, 0.0], 10.0);
        let err = max_abs_diff(&y, &damped_exact(10.0));
        let s = r.stats();
        println!("rtol {rtol:e}: error {err:.2e}, {s:?}");
        assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
        assert!(err < prev);
        prev = err;
        // one Jacobian per step, one LU per attempt, 7 RHS per step (+ init)
        assert_eq!(s.jacobian_evals, s.accepted);
        assert_eq!(s.lu_factorisations, s.accepted + s.rejected);
        assert!(s.rhs_evals >= 7 * s.accepted);
    }
}

// ---------------------------------------------------------------------------
// Van der Pol, y1' = y2, y2' = μ((1 − y1²) y2 − y1)/… in the unscaled form
// y1'' − μ(1 − y1²) y1' + y1 = 0, μ = 1000, y(0) = (2, 0)

/// Integrates Van der Pol over [0, 3000], stopping on the reference times;
/// returns the states there and the accepted and rejected steps.
fn van_der_pol(rtol: f64, atol: f64) -> (Vec<[f64; 2]>, usize, usize) {
    let mut r = Rodas4::new(Tolerances::new(rtol, atol).unwrap());
    let states = van_der_pol::states_at(&mut r, &HAIRER_REFERENCE);
    let s = Stepper::stats(&r);
    (states, s.accepted, s.rejected)
}

#[test]
fn van_der_pol_mu_1000_matches_hairer_reference() {
    let (states, steps, rejected) = van_der_pol(1e-6, 1e-8);
    let (tight, tight_steps, _) = van_der_pol(1e-10, 1e-12);
    println!(
        "Van der Pol μ = 1000 on [0, 3000]: rtol 1e-6: {steps} steps ({rejected} rejected); \
         rtol 1e-10: {tight_steps} steps"
    );
    assert!(steps < 5000, "{steps} steps");
    let rel = van_der_pol::relative_errors;
    for (((t, lit), y), yt) in HAIRER_REFERENCE.iter().zip(&states).zip(&tight) {
        let (e, et) = (rel(y, lit), rel(yt, lit));
        println!(
            "t = {t}: rel. errors vs Hairer: rtol 1e-6 {}, rtol 1e-10 {}",
            sci(&e),
            sci(&et)
        );
        assert!(
            et.iter().all(|&e| e < 1e-8),
            "rtol 1e-10 vs literature at t = {t}"
        );
        assert!(
            e.iter().all(|&e| e < 1e-4),
            "rtol 1e-6 vs literature at t = {t}"
        );
        // and the brief's check: rtol 1e-6 against the tight run
        assert!((y[0] - yt[0]).abs() < 1e-4 && rel(y, yt)[1] < 1e-4);
    }
}

// ---------------------------------------------------------------------------
// Robertson's chemical kinetics (Robertson 1966; Hairer & Wanner, Solving ODEs
// II, sec. IV.1, eq. 1.3)

struct Robertson;
impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        let r1 = 0.04 * y[0];
        let r2 = 1e4 * y[1] * y[2];
        let r3 = 3e7 * y[1] * y[1];
        dy[0] = -r1 + r2;
        dy[1] = r1 - r2 - r3;
        dy[2] = r3;
    }
}
impl OdeJacobian for Robertson {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac.copy_from_slice(&[
            -0.04,
            0.04,
            0.0,
            1e4 * y[2],
            -1e4 * y[2] - 6e7 * y[1],
            6e7 * y[1],
            1e4 * y[1],
            -1e4 * y[1],
            0.0,
        ]);
    }
}

#[test]
fn robertson_matches_literature_and_conserves_mass() {
    // y(40), Hairer & Wanner, Solving ODEs II, sec. IV.10 (10 digits)
    let reference = [0.7158270687e0, 0.9185534764e-5, 0.2841637457e0];
    let mut r = Rodas4::new(Tolerances::new(1e-8, 1e-12).unwrap());
    let r: &mut dyn Integrator<Robertson> = &mut r;
    let y40 = run(r, &Robertson, 0.0, &[1.0, 0.0, 0.0], 40.0);
    let steps40 = r.stats().accepted;
    let rel: Vec<f64> = y40
        .iter()
        .zip(&reference)
        .map(|(y, r)| ((y - r) / r).abs())
        .collect();
    println!(
        "Robertson y(40) = {y40:?}: rel. errors {}, {:?}",
        sci(&rel),
        r.stats()
    );
    assert!(rel[0] < 1e-8 && rel[2] < 1e-8, "{rel:?}");
    assert!(rel[1] < 1e-6, "{rel:?}");
    // continue to 1e5: mass y1 + y2 + y3 = 1 is a linear invariant, which a
    // Rosenbrock method preserves up to round-off
    r.set_stop_time(1e5).unwrap();
    let mut worst: f64 = 0.0;
    while r.t() < 1e5 {
        r.step(&Robertson).unwrap();
        let y = r.state();
        worst = worst.max((y[0] + y[1] + y[2] - 1.0).abs());
        assert!(
            y.iter().all(|&v| v > -1e-12),
            "positivity at t = {}: {y:?}",
            r.t()
        );
    }
    println!(
        "Robertson to 1e5: {} steps ({} to t = 40), {} rejected, y = {:?}, max |mass − 1| = {worst:.1e}",
        r.stats().accepted,
        steps40,
        r.stats().rejected,
        r.state()
    );
    assert!(worst < 1e-8, "mass defect {worst}");
    assert!(r.stats().accepted < 2000);
}

// ---------------------------------------------------------------------------
// steps onto kinks, retake, and the error paths

/// y' = −50 (y − u(t)) with the ramp u = max(0, t − 0.3): a kink of F in t.
struct Ramp;
impl OdeSystem for Ramp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -50.0 * (y[0] - (t - 0.3).max(0.0));
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        (t < 0.3).then_some(0.3)
    }
}
impl OdeJacobian for Ramp {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = -50.0;
    }
}

#[test]
fn steps_land_on_kinks_and_stay_accurate() {
    let mut r = Rodas4::new(Tolerances::new(1e-8, 1e-10).unwrap());
    let r: &mut dyn Integrator<Ramp> = &mut r;
    r.init(&Ramp, 0.0, &[0.0], 1.0).unwrap();
    let mut hit = false;
    while r.t() < 1.0 {
        r.step(&Ramp).unwrap();
        hit |= r.t() == 0.3;
        assert!(!(r.t_prev() < 0.3 && r.t() > 0.3), "step across the kink");
    }
    assert!(hit);
    // y = s − (1 − e^{−50 s})/50, s = t − 0.3
    let s = 0.7;
    let exact = s - (1.0 - (-50.0f64 * s).exp()) / 50.0;
    println!("ramp: error {:.1e}, {:?}", r.state()[0] - exact, r.stats());
    assert!(
        (r.state()[0] - exact).abs() < 1e-8,
        "{} vs {exact}",
        r.state()[0]
    );
}

#[test]
fn retake_redoes_the_last_step_exactly_to_the_new_end() {
    let mut r = Rodas4::new(Tolerances::new(1e-9, 1e-12).unwrap());
    let r: &mut dyn Integrator<Damped> = &mut r;
    r.init(&Damped, 0.0, &[1.0, 0.0], 10.0).unwrap();
    for _ in 0..5 {
        r.step(&Damped).unwrap();
    }
    let (t0, t1) = (r.t_prev(), r.t());
    let steps = r.stats().accepted;
    let t_end = t0 + 0.37 * (t1 - t0);
    let mut dense = [0.0; 2];
    r.interpolate(t_end, &mut dense).unwrap();
    r.retake(&Damped, t_end).unwrap();
    assert_eq!((r.t_prev(), r.t()), (t0, t_end));
    assert_eq!(r.stats().accepted, steps);
    let exact = damped_exact(t_end);
    assert!(max_abs_diff(r.state(), &exact) < 1e-9);
    assert!(max_abs_diff(r.state(), &dense) < 1e-8);
    // outside (t_prev, t]: refused
    assert!(matches!(
        r.retake(&Damped, t0),
        Err(Error::OutsideStep { .. })
    ));
    // and integration goes on from there
    while r.t() < 10.0 {
        r.step(&Damped).unwrap();
    }
    assert!(max_abs_diff(r.state(), &damped_exact(10.0)) < 1e-8);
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
impl OdeJacobian for BlowUp {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = 2.0 * y[0];
    }
}

/// Steps until the first error; the error and the accepted steps.
fn step_until_error<S: OdeJacobian>(r: &mut dyn Integrator<S>, sys: &S) -> (Error, usize) {
    loop {
        if let Err(e) = r.step(sys) {
            return (e, r.stats().accepted);
        }
        assert!(
            r.t() < r.t_stop(),
            "integrated through the blow-up to t = {}",
            r.t()
        );
    }
}

#[test]
fn blow_up_of_y_squared_stops_the_integration_at_the_singularity() {
    // y = 1/(1 − t) only reaches ~1e13 before t can no longer be resolved
    // next to 1, so the step size underflows long before the state overflows:
    // the integrator stops at t ≈ 1 with StepSizeTooSmall (as Dopri5 does);
    // NonFinite would need |y| > 1.8e308, i.e. 1 − t < 1e-308
    for rtol in [1e-3, 1e-6, 1e-9] {
        let mut r = Rodas4::new(Tolerances::new(rtol, 1e-3 * rtol).unwrap());
        let r: &mut dyn Integrator<BlowUp> = &mut r;
        r.init(&BlowUp, 0.0, &[1.0], 2.0).unwrap();
        let (err, steps) = step_until_error(r, &BlowUp);
        println!(
            "y' = y², rtol {rtol:e}: {err} after {steps} steps, y = {:.2e}",
            r.state()[0]
        );
        match err {
            Error::StepSizeTooSmall { t, h } => {
                assert!((t - 1.0).abs() < 1e-4, "t = {t}");
                assert_eq!(t, r.t());
                assert!(h < 1e-13);
                assert!(r.state()[0] > 1e4 && r.state()[0].is_finite());
            }
            other => panic!("expected a stop at the singularity, got {other:?}"),
        }
    }
}

/// `y' = y (ln y)²`, `y(0) = e`: `y = exp(1/(1 − t))` overflows f64 at
/// `t = 1 − 1/ln(f64::MAX) ≈ 0.99859`, before its blow-up at `t = 1`.
struct Overflow;
impl OdeSystem for Overflow {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[0] * y[0].ln().powi(2);
    }
}
impl OdeJacobian for Overflow {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        let l = y[0].ln();
        jac[(0, 0)] = l * l + 2.0 * l;
    }
}

#[test]
fn overflowing_blow_up_is_reported_as_non_finite() {
    let t_overflow = 1.0 - 1.0 / f64::MAX.ln();
    let mut r = Rodas4::new(Tolerances::new(1e-6, 1e-9).unwrap());
    let r: &mut dyn Integrator<Overflow> = &mut r;
    r.init(&Overflow, 0.0, &[std::f64::consts::E], 2.0).unwrap();
    let (err, steps) = step_until_error(r, &Overflow);
    println!(
        "y' = y ln²y: {err} after {steps} steps, y = {:.3e} (overflow at t = {t_overflow:.6})",
        r.state()[0]
    );
    match err {
        Error::NonFinite { t } => {
            // the time of the last finite state, which is the current one
            assert_eq!(t, r.t());
            assert!(r.state()[0].is_finite() && r.state()[0] > 1e300);
            // F = y ln²y and the stage values overflow a little before y does
            assert!(t > 0.998 && t <= t_overflow, "t = {t}");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn interpolation_outside_the_last_step_is_refused() {
    let mut r = Rodas4::new(Tolerances::new(1e-6, 1e-9).unwrap());
    let r: &mut dyn Integrator<Damped> = &mut r;
    r.init(&Damped, 0.0, &[1.0, 0.0], 1.0).unwrap();
    r.step(&Damped).unwrap();
    r.step(&Damped).unwrap();
    let (t0, t1) = (r.t_prev(), r.t());
    let mut out = [0.0; 2];
    assert!(r.interpolate(0.5 * (t0 + t1), &mut out).is_ok());
    for t in [t0 - 0.1 * (t1 - t0), t1 + 0.1 * (t1 - t0), 0.0] {
        match r.interpolate(t, &mut out) {
            Err(Error::OutsideStep {
                t: tt,
                t_prev,
                t_now,
            }) => {
                assert_eq!((tt, t_prev, t_now), (t, t0, t1));
            }
            other => panic!("expected OutsideStep at t = {t}, got {other:?}"),
        }
    }
    assert!(matches!(
        r.interpolate(t1, &mut [0.0; 3]),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn invalid_settings_are_rejected() {
    let tol = Tolerances::new(1e-6, 1e-9).unwrap();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(Rodas4::new(tol).with_max_step(h).is_err());
        assert!(Rodas4::new(tol).with_initial_step(h).is_err());
        assert!(Rodas4::fixed_step(h).is_err());
    }
    let mut r = Rodas4::new(tol);
    assert!(r.init(&Damped, 0.0, &[1.0], 1.0).is_err());
    assert!(r.init(&Damped, 1.0, &[1.0, 0.0], 0.5).is_err());
}

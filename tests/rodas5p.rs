//! Rodas5P (Steinebach 2023): order 5 at fixed steps on problems with closed
//! forms (autonomous and non-autonomous), the 4th-order dense output, and Van
//! der Pol (μ = 1000) against Hairer's reference at a tight tolerance.

use nalgebra::DMatrix;
use stickslip::integrate::{Integrator, Rodas5p, Stepper, Tolerances};
use stickslip::system::{OdeJacobian, OdeSystem};

#[path = "common/van_der_pol.rs"]
mod van_der_pol;
use van_der_pol::HAIRER_REFERENCE;

fn sci(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", items.join(", "))
}

fn orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn run<S: OdeJacobian>(
    solver: &mut dyn Integrator<S>,
    sys: &S,
    y0: &[f64],
    t_end: f64,
) -> Vec<f64> {
    solver.init(sys, 0.0, y0, t_end).expect("valid start");
    while solver.t() < t_end {
        solver.step(sys).expect("step");
    }
    solver.state().to_vec()
}

/// `y' = −y²`, `y = 1/(1 + t)`.
struct Riccati;
impl OdeSystem for Riccati {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -y[0] * y[0];
    }
}
impl OdeJacobian for Riccati {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = -2.0 * y[0];
    }
}

/// Damped oscillator `x'' + 0.2x' + x = 0` written as `y' = (v, −x − 0.2v)`.
struct Damped;
impl OdeSystem for Damped {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0] - 0.2 * y[1];
    }
}
impl OdeJacobian for Damped {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
    }
}

/// `y' = −2y + cos t`: `y = (2 cos t + sin t)/5 − 0.4 e^{−2t}`.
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
fn fixed_step_convergence_is_of_order_five() {
    // Riccati on [0, 4]; damped oscillator on [0, 10] against
    // x = e^{−ζt}(cos ωt + ζ/ω sin ωt), ζ = 0.1, ω = √(1 − ζ²)
    let mut e1 = Vec::new();
    let mut e2 = Vec::new();
    let (z, w) = (0.1f64, (1.0f64 - 0.01).sqrt());
    let x10 = (-z * 10.0).exp() * ((w * 10.0).cos() + z / w * (w * 10.0).sin());
    for h in [0.2, 0.1, 0.05, 0.025] {
        let mut r = Rodas5p::fixed_step(h).unwrap();
        let y = run(&mut r, &Riccati, &[1.0], 4.0);
        e1.push((y[0] - 0.2).abs());
        let mut r = Rodas5p::fixed_step(h).unwrap();
        let y = run(&mut r, &Damped, &[1.0, 0.0], 10.0);
        e2.push((y[0] - x10).abs());
    }
    // the nonlinear problem shows the method's order 5; on the linear one
    // the error is that of the stability function R(z) ≈ e^z, which may be
    // of higher order (observed ≈ 6): at least 5 is asserted
    for (name, e, hi) in [("Riccati", &e1, 5.8), ("damped", &e2, 6.5)] {
        let p = orders(e);
        println!("Rodas5P {name}: errors {}, orders {p:.3?}", sci(e));
        for q in &p[1..] {
            assert!((4.5..=hi).contains(q), "{name}: order {q}");
        }
    }
}

#[test]
fn non_autonomous_convergence_is_of_order_five() {
    let t_end: f64 = 5.0;
    let exact = (2.0 * t_end.cos() + t_end.sin()) / 5.0 - 0.4 * (-2.0 * t_end).exp();
    let mut errs = Vec::new();
    for h in [0.5, 0.25, 0.125] {
        let mut r = Rodas5p::fixed_step(h).unwrap();
        let y = run(&mut r, &Forced, &[0.0], t_end);
        errs.push((y[0] - exact).abs());
    }
    let p = orders(&errs);
    println!("Rodas5P forced: errors {}, orders {p:.3?}", sci(&errs));
    for q in &p {
        assert!((4.3..=6.0).contains(q), "order {q}");
    }
}

#[test]
fn dense_output_is_of_order_four() {
    // one step from the exact start: local interpolation error O(h⁵)
    let mut errs = Vec::new();
    for h in [0.4, 0.2, 0.1, 0.05] {
        let mut r = Rodas5p::fixed_step(h).unwrap();
        let r: &mut dyn Integrator<Riccati> = &mut r;
        r.init(&Riccati, 0.0, &[1.0], 1.0).unwrap();
        r.step(&Riccati).unwrap();
        let mut worst: f64 = 0.0;
        for th in [0.25, 0.5, 0.75] {
            let mut out = [0.0];
            r.interpolate(th * h, &mut out).unwrap();
            worst = worst.max((out[0] - 1.0 / (1.0 + th * h)).abs());
        }
        errs.push(worst);
    }
    let p = orders(&errs);
    println!(
        "Rodas5P dense output: local errors {}, exponents {p:.3?}",
        sci(&errs)
    );
    for q in &p[1..] {
        assert!(*q >= 4.5, "local dense error exponent {q} (expected ≈ 5)");
    }
}

#[test]
fn van_der_pol_mu_1000_matches_hairer_reference() {
    // Hairer's test set "vdpol", res_exact_pic at τ = 1, 2 (t = 1000, 2000)
    let reference = &HAIRER_REFERENCE[..2];
    let mut r = Rodas5p::new(Tolerances::new(1e-9, 1e-11).unwrap());
    let states = van_der_pol::states_at(&mut r, reference);
    for ((t_stop, lit), y) in reference.iter().zip(&states) {
        let rel = van_der_pol::relative_errors(y, lit);
        println!(
            "Rodas5P Van der Pol t = {t_stop}: rel. errors {}",
            sci(&rel)
        );
        assert!(rel[0] < 1e-6 && rel[1] < 1e-5, "t = {t_stop}: {rel:?}");
    }
    println!("{:?}", Stepper::stats(&r));
}

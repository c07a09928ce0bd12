//! ROS34PW2 (Rosenbrock-W, Rang & Angermann 2005): order 3 with the exact
//! Jacobian, with a wrong one and with one Jacobian for the whole run (the
//! W property), on problems with closed-form solutions; Van der Pol (μ = 1000)
//! and Robertson against literature values with the default Jacobian reuse;
//! the cubic Hermite dense output.

use nalgebra::DMatrix;
use stickslip::integrate::{Integrator, JacobianReuse, Ros34pw2, Stepper, Tolerances};
use stickslip::system::{OdeJacobian, OdeSystem};

#[path = "common/van_der_pol.rs"]
mod van_der_pol;
use van_der_pol::HAIRER_REFERENCE;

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
    assert_eq!(solver.t(), t_end);
    solver.state().to_vec()
}

fn sci(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", items.join(", "))
}

fn orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// `y' = −y²`, `y(0) = 1`: `y = 1/(1 + t)`. The Jacobian it reports is
/// `scale · (−2y)`: `scale = 1` is exact, anything else a wrong `W`.
struct Riccati {
    scale: f64,
}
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
        jac[(0, 0)] = self.scale * (-2.0 * y[0]);
    }
}

/// `y' = −2y + cos t`, `y(0) = 0`: `y = (2 cos t + sin t)/5 − 0.4 e^{−2t}`;
/// reported Jacobian `scale · (−2)`.
struct Forced {
    scale: f64,
}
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
        jac[(0, 0)] = self.scale * -2.0;
    }
}

fn fixed(h: f64, max_age: usize) -> Ros34pw2 {
    Ros34pw2::fixed_step(h)
        .unwrap()
        .with_reuse(JacobianReuse {
            max_age,
            h_ratio: 1.0,
        })
        .unwrap()
}

#[test]
fn order_three_with_exact_wrong_and_frozen_jacobians() {
    let t_end = 4.0;
    let exact = 1.0 / (1.0 + t_end);
    // (Jacobian scale, max_age): exact every step, wrong by a factor 0.5 or 3
    // every step, exact once (frozen at t = 0 for the whole run)
    for (scale, age) in [(1.0, 1), (0.5, 1), (3.0, 1), (1.0, usize::MAX)] {
        let sys = Riccati { scale };
        let mut errs = Vec::new();
        for h in [0.2, 0.1, 0.05, 0.025] {
            let mut w = fixed(h, age);
            let w: &mut dyn Integrator<Riccati> = &mut w;
            let y = run(w, &sys, &[1.0], t_end);
            if age == usize::MAX {
                assert_eq!(w.stats().jacobian_evals, 1);
                // one h, one factorisation (plus the last steps, which the
                // stop time shortens by rounding)
                assert!(w.stats().lu_factorisations <= 3, "{:?}", w.stats());
            }
            errs.push((y[0] - exact).abs());
        }
        let p = orders(&errs);
        println!(
            "Riccati, W = {scale}·J, age {age}: errors {}, orders {p:.3?}",
            sci(&errs)
        );
        for q in &p[1..] {
            assert!(
                (2.7..=3.5).contains(q),
                "scale {scale}, age {age}: order {q}"
            );
        }
    }
}

#[test]
fn non_autonomous_order_three_without_time_derivative() {
    let t_end: f64 = 5.0;
    let exact = (2.0 * t_end.cos() + t_end.sin()) / 5.0 - 0.4 * (-2.0 * t_end).exp();
    for scale in [1.0, 0.25] {
        let sys = Forced { scale };
        let mut errs = Vec::new();
        for h in [0.2, 0.1, 0.05, 0.025] {
            let mut w = fixed(h, 1);
            let w: &mut dyn Integrator<Forced> = &mut w;
            let y = run(w, &sys, &[0.0], t_end);
            errs.push((y[0] - exact).abs());
        }
        let p = orders(&errs);
        println!(
            "forced, W = {scale}·J: errors {}, orders {p:.3?}",
            sci(&errs)
        );
        for q in &p[1..] {
            assert!((2.7..=3.6).contains(q), "scale {scale}: order {q}");
        }
    }
}

#[test]
fn hermite_dense_output_is_of_order_three() {
    // error of the interpolant at the midpoint of one step from the exact
    // start: O(h⁴) locally (the step error and the Hermite error are both h⁴)
    let sys = Riccati { scale: 1.0 };
    let mut errs = Vec::new();
    for h in [0.2, 0.1, 0.05, 0.025] {
        let mut w = fixed(h, 1);
        let w: &mut dyn Integrator<Riccati> = &mut w;
        w.init(&sys, 0.0, &[1.0], 1.0).unwrap();
        w.step(&sys).unwrap();
        let mut out = [0.0];
        w.interpolate(0.5 * h, &mut out).unwrap();
        errs.push((out[0] - 1.0 / (1.0 + 0.5 * h)).abs());
        // the ends are the step's own values
        w.interpolate(h, &mut out).unwrap();
        assert_eq!(out[0], w.state()[0]);
    }
    let p = orders(&errs);
    println!(
        "dense output midpoint errors {}, local orders {p:.3?}",
        sci(&errs)
    );
    for q in &p {
        assert!(*q >= 3.6, "local dense error exponent {q} (expected ≈ 4)");
    }
}

#[test]
fn van_der_pol_mu_1000_matches_hairer_reference_with_reused_jacobians() {
    // Hairer's test set "vdpol" (ε = 1e−6) at t = 1000, 2000, 3000, as in tests/stiff.rs
    let mut w = Ros34pw2::new(Tolerances::new(1e-7, 1e-9).unwrap());
    let states = van_der_pol::states_at(&mut w, &HAIRER_REFERENCE);
    for ((t_stop, lit), y) in HAIRER_REFERENCE.iter().zip(&states) {
        let rel = van_der_pol::relative_errors(y, lit);
        println!("Van der Pol t = {t_stop}: rel. errors {}", sci(&rel));
        assert!(rel[0] < 1e-4 && rel[1] < 1e-3, "t = {t_stop}: {rel:?}");
    }
    let s = w.stats();
    println!("Van der Pol with reuse: {s:?}");
    assert!(s.jacobian_evals < s.accepted, "{s:?}");
}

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
fn robertson_matches_literature_and_conserves_mass_with_reused_jacobians() {
    // y(40), Hairer & Wanner, Solving ODEs II, sec. IV.10
    let reference = [0.7158270687e0, 0.9185534764e-5, 0.2841637457e0];
    let mut w = Ros34pw2::new(Tolerances::new(1e-8, 1e-12).unwrap());
    let w: &mut dyn Integrator<Robertson> = &mut w;
    let y = run(w, &Robertson, &[1.0, 0.0, 0.0], 40.0);
    let rel: Vec<f64> = y
        .iter()
        .zip(&reference)
        .map(|(a, b)| ((a - b) / b).abs())
        .collect();
    let s = w.stats();
    println!("Robertson y(40) rel. errors {}, {s:?}", sci(&rel));
    assert!(rel[0] < 1e-6 && rel[2] < 1e-6 && rel[1] < 1e-5, "{rel:?}");
    // W has zero column sums like J: the mass y1 + y2 + y3 stays 1
    assert!((y.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(s.jacobian_evals < s.accepted, "{s:?}");
}

#[test]
fn invalid_reuse_policies_are_rejected() {
    let tol = Tolerances::new(1e-6, 1e-9).unwrap();
    for bad in [
        JacobianReuse {
            max_age: 0,
            h_ratio: 1.5,
        },
        JacobianReuse {
            max_age: 5,
            h_ratio: 0.5,
        },
        JacobianReuse {
            max_age: 5,
            h_ratio: f64::NAN,
        },
    ] {
        assert!(Ros34pw2::new(tol).with_reuse(bad).is_err(), "{bad:?}");
    }
}

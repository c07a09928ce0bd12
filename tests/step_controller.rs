//! The step-size controllers of the Rosenbrock engine (`StepController`):
//! every controller reaches the closed-form solution of a stiff
//! Prothero–Robinson problem and Hairer's Van der Pol reference, the
//! predictive (Gustafsson; Hairer & Wanner II sec. IV.8, `radau5.f` `PRED`) and
//! the PI controller (Gustafsson, Lundh & Söderlind, BIT 28, 1988) reject
//! fewer steps than the elementary one on Van der Pol (their purpose), and
//! `init` forgets the controller history.

use nalgebra::DMatrix;
use stickslip::integrate::{
    Integrator, Rodas4, Rodas5p, Rosenbrock, RosenbrockMethod, Stats, StepController, Stepper,
    Tolerances,
};
use stickslip::system::{OdeJacobian, OdeSystem};

#[path = "common/van_der_pol.rs"]
mod van_der_pol;
use van_der_pol::{VanDerPol, HAIRER_REFERENCE};

const CONTROLLERS: [StepController; 3] = [
    StepController::Standard,
    StepController::Predictive,
    StepController::Pi,
];

/// Prothero–Robinson: `y' = λ (y − sin t) + cos t`, `y(0) = 0`, exact `y = sin t`
/// for every `λ`; `λ = −10⁵` makes it stiff.
struct ProtheroRobinson;
const LAMBDA: f64 = -1e5;
impl OdeSystem for ProtheroRobinson {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = LAMBDA * (y[0] - t.sin()) + t.cos();
    }
}
impl OdeJacobian for ProtheroRobinson {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = LAMBDA;
    }
}

fn run<S: OdeJacobian, M: RosenbrockMethod>(
    r: &mut Rosenbrock<M>,
    sys: &S,
    y0: &[f64],
    t_end: f64,
) -> (Vec<f64>, Stats) {
    r.init(sys, 0.0, y0, t_end).expect("valid start");
    while r.t() < t_end {
        r.step(sys).expect("step");
    }
    (r.state().to_vec(), r.stats())
}

#[test]
fn every_controller_reaches_the_prothero_robinson_closed_form() {
    let tol = Tolerances::new(1e-6, 1e-9).unwrap();
    let t_end = 10.0;
    for c in CONTROLLERS {
        let (y4, s4) = run(
            &mut Rodas4::new(tol).with_step_controller(c),
            &ProtheroRobinson,
            &[0.0],
            t_end,
        );
        let (y5, s5) = run(
            &mut Rodas5p::new(tol).with_step_controller(c),
            &ProtheroRobinson,
            &[0.0],
            t_end,
        );
        let (e4, e5) = ((y4[0] - t_end.sin()).abs(), (y5[0] - t_end.sin()).abs());
        println!("{c:?}: Rodas4 error {e4:.2e} ({s4:?}); Rodas5P error {e5:.2e} ({s5:?})");
        assert!(e4 < 1e-5 && e5 < 1e-5, "{c:?}: errors {e4:e}, {e5:e}");
    }
}

#[test]
fn predictive_and_pi_controllers_reject_fewer_van_der_pol_steps_at_equal_accuracy() {
    // Hairer's test set "vdpol", res_exact_pic at τ = 2 (t = 2000)
    let (t_lit, lit) = HAIRER_REFERENCE[1];
    let tol = Tolerances::new(1e-6, 1e-6).unwrap();
    let mut rejected = Vec::new();
    for c in CONTROLLERS {
        let (y, s) = run(
            &mut Rodas4::new(tol).with_step_controller(c),
            &VanDerPol,
            &[2.0, 0.0],
            t_lit,
        );
        let rel = van_der_pol::relative_errors(&[y[0], y[1]], &lit);
        println!("{c:?}: rel. errors {:.2e}, {:.2e}, {s:?}", rel[0], rel[1]);
        // equal accuracy: within 1e-5 (the elementary controller: 2.7e-6, 4.4e-6)
        assert!(rel[0] < 1e-5 && rel[1] < 1e-5, "{c:?}: {rel:?}");
        rejected.push(s.rejected);
    }
    assert!(
        rejected[1] < rejected[0] && rejected[2] < rejected[0],
        "rejected steps standard / predictive / PI: {rejected:?}"
    );
}

#[test]
fn init_forgets_the_controller_history() {
    // two runs of one integrator equal a run of a fresh one, bit for bit
    let tol = Tolerances::new(1e-6, 1e-6).unwrap();
    for c in [StepController::Predictive, StepController::Pi] {
        let mut r = Rodas4::new(tol).with_step_controller(c);
        let first = run(&mut r, &VanDerPol, &[2.0, 0.0], 100.0);
        let again = run(&mut r, &VanDerPol, &[2.0, 0.0], 100.0);
        let fresh = run(
            &mut Rodas4::new(tol).with_step_controller(c),
            &VanDerPol,
            &[2.0, 0.0],
            100.0,
        );
        assert_eq!(first.0, again.0, "{c:?}");
        assert_eq!(first.0, fresh.0, "{c:?}");
        assert_eq!(first.1.accepted, again.1.accepted, "{c:?}");
        assert_eq!(first.1.rejected, again.1.rejected, "{c:?}");
    }
}

//! The Jenkins element (a spring `k_t` in series with a Coulomb slider)
//! against closed forms and limits:
//!
//! * prescribed `u = X sin t` (`k_t = 2`, `F_s = N f_s = 3`, `X = 5`): the
//!   steady loop through `(0,0), (5,3), (3.5,0), (2,−3), (−5,−3), (−3.5,0),
//!   (−2,3)`, energy `4 F_s (X − F_s/k_t) = 42` per cycle, first-harmonic
//!   coefficients of the force in closed form, the square-wave limit `X → ∞`;
//! * `k_t → ∞`: the Coulomb free decay (turning points `X − 2kΔ`), error ∝ `1/k_t`;
//! * linear limits on the 30-blade disk: all stuck = the bonded modes of
//!   `K + Σ k_t w wᵀ`, all slipping = the open modes of `K` (`analysis::modal`,
//!   Table 1's calibration);
//! * the energy balance of a ring of 12 Jenkins-coupled blades under eq. 13.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use stickslip::analysis::modal::{bonded_contact_modes, modes, open_contact_modes};
use stickslip::integrate::{solve, Dopri5, Event, EventSource, Output, SolveOptions, Tolerances};
use stickslip::prelude::*;
use stickslip::presets;
use stickslip::system::{
    ChainParams, Contact, FrictionSystem, Matrices, MechanicalSystem, OdeJacobian, OdeSystem,
    Topology,
};

type Slider = CoulombStribeck;

fn slider(f: f64) -> Result<Slider> {
    Ok(CoulombStribeck::new(Stribeck::coulomb(f)?))
}

/// One dof carrying one Jenkins contact along `u = q`.
fn element(k_t: f64, normal_load: f64, f: f64) -> Result<MechanicalSystem<Slider, Zero>> {
    let m = Matrices::diagonal(&[1.0], &[0.0], &[1.0])?;
    let c =
        Contact::new(vec![(0, 1.0)], normal_load, slider(f)?)?.with_tangential_stiffness(k_t)?;
    MechanicalSystem::new(m, vec![c], Zero)
}

/// Drives the contact of `sys` along a prescribed `u(t)` (through `q = u`)
/// on the sorted times `ts`, switching its mode at the guard's zeros (located
/// by bisection to 1e-14): the element's own event logic, no dynamics.
/// Returns `λ(t)` at every time.
fn prescribed(
    sys: &MechanicalSystem<Slider, Zero>,
    u: impl Fn(f64) -> (f64, f64),
    ts: &[f64],
) -> Result<Vec<f64>> {
    let (u0, v0) = u(ts[0]);
    let mut y = sys.state(ts[0], &[u0], &[v0])?;
    let at = |y: &mut Vec<f64>, t: f64| {
        let (q, v) = u(t);
        y[sys.position_index(0)] = q;
        y[sys.velocity_index(0)] = v;
    };
    let mut out = Vec::with_capacity(ts.len());
    let mut t_prev = ts[0];
    for &t in ts {
        at(&mut y, t);
        let mut switches = 0;
        while sys.guard(0, t, &y) < 0.0 && switches < 3 {
            let (mut a, mut b) = (t_prev, t);
            while b - a > 1e-14 {
                let m = 0.5 * (a + b);
                at(&mut y, m);
                if sys.guard(0, m, &y) < 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            at(&mut y, b);
            sys.switch_mode(0, b, &mut y);
            t_prev = b;
            at(&mut y, t);
            switches += 1;
        }
        out.push(sys.contact_force(0, t, &y));
        t_prev = t;
    }
    Ok(out)
}

/// Fourier coefficients `(a_h, b_h)` of samples `f` on a uniform grid over
/// one period `[τ0, τ0 + 2π]` (trapezoidal rule, exact for trigonometric
/// polynomials of degree below the sample count).
fn harmonic(f: &[f64], h: usize) -> (f64, f64) {
    let n = f.len() - 1;
    let (mut a, mut b) = (0.0, 0.0);
    for (k, v) in f[..n].iter().enumerate() {
        let tau = 2.0 * PI * k as f64 / n as f64;
        a += v * (h as f64 * tau).cos();
        b += v * (h as f64 * tau).sin();
    }
    (2.0 * a / n as f64, 2.0 * b / n as f64)
}

#[test]
fn prescribed_harmonic_displacement_traces_the_closed_form_loop() -> Result<()> {
    let (k_t, f_s, x) = (2.0, 3.0, 5.0);
    let sys = element(k_t, 3.0, 1.0)?; // N f_s = 3
    let u = move |t: f64| (x * t.sin(), x * t.cos());
    // the loop's corners on the second cycle (the first quarter is the virgin branch)
    let c = 2.0 * PI;
    let corners = [
        (0.0, 0.0, 0.0),
        (c + PI / 2.0, 5.0, 3.0),
        (c + PI - 0.7f64.asin(), 3.5, 0.0),
        (c + PI - 0.4f64.asin(), 2.0, -3.0),
        (c + 1.5 * PI, -5.0, -3.0),
        (c + 2.0 * PI - 0.7f64.asin(), -3.5, 0.0),
        (c + 2.0 * PI - 0.4f64.asin(), -2.0, 3.0),
    ];
    let mut ts: Vec<f64> = corners.iter().map(|c| c.0).collect();
    let lam = prescribed(&sys, u, &ts)?;
    for (k, &(t, uu, l)) in corners.iter().enumerate() {
        assert!((x * t.sin() - uu).abs() < 1e-12);
        assert!(
            (lam[k] - l).abs() < 1e-9,
            "at u = {uu}: λ = {} vs {l}",
            lam[k]
        );
    }
    // one steady cycle u = X cos τ, τ = t − (2π + π/2), on a fine grid
    let n = 1 << 15;
    let t0 = c + PI / 2.0;
    ts = (0..=n)
        .map(|k| t0 + 2.0 * PI * k as f64 / n as f64)
        .collect();
    // start on the virgin branch at t = 0 so that the slider's history is right
    let mut all: Vec<f64> = (0..2000).map(|k| t0 * k as f64 / 2000.0).collect();
    all.extend_from_slice(&ts);
    let lam = prescribed(&sys, u, &all)?;
    let cycle = &lam[2000..];
    // energy per cycle ∮λ du = 4 F_s (X − F_s/k_t) = 42 (trapezoid on λ u̇)
    let h = 2.0 * PI / n as f64;
    let energy: f64 = (0..n)
        .map(|k| {
            let (a, b) = (ts[k], ts[k + 1]);
            0.5 * h * (cycle[k] * u(a).1 + cycle[k + 1] * u(b).1)
        })
        .sum();
    assert!((energy - 42.0).abs() < 1e-5, "energy per cycle {energy}");
    // first harmonic of λ against u = X cos τ: λ ≈ a1 cos τ + b1 sin τ,
    // a1 = k_eq X, k_eq = (k_t/π)(φ − ½ sin 2φ), φ = arccos(1 − 2F_s/(k_t X)),
    // b1 = −(4 F_s/π)(1 − F_s/(k_t X)) (energy 42 = −π X b1)
    let phi = (1.0 - 2.0 * f_s / (k_t * x)).acos();
    let k_eq = k_t / PI * (phi - 0.5 * (2.0 * phi).sin());
    assert!((k_eq - 0.504_631_58).abs() < 1e-8, "k_eq = {k_eq}");
    let (a1, b1) = harmonic(cycle, 1);
    assert!((a1 - k_eq * x).abs() < 1e-6, "a1 = {a1} vs {}", k_eq * x);
    let b1_exact = -4.0 * f_s / PI * (1.0 - f_s / (k_t * x));
    assert!((b1_exact + 2.673_803_04).abs() < 1e-8);
    assert!((b1 - b1_exact).abs() < 1e-6, "b1 = {b1} vs {b1_exact}");
    Ok(())
}

#[test]
fn large_strokes_tend_to_the_square_wave_of_coulomb_friction() -> Result<()> {
    // X → ∞: λ → −F_s sign(sin τ) against u = X cos τ, sine coefficients
    // −4F_s/π (h = 1) and −4F_s/(3π) (h = 3); the stick phases shrink like F_s/(k_t X)
    let (k_t, f_s) = (2.0, 3.0);
    let sys = element(k_t, 3.0, 1.0)?;
    let mut errors = Vec::new();
    for x in [1e2, 1e3, 1e4] {
        let u = move |t: f64| (x * t.sin(), x * t.cos());
        let n = 1 << 16;
        let t0 = 2.0 * PI + PI / 2.0;
        let mut ts: Vec<f64> = (0..2000).map(|k| t0 * k as f64 / 2000.0).collect();
        ts.extend((0..=n).map(|k| t0 + 2.0 * PI * k as f64 / n as f64));
        let lam = prescribed(&sys, u, &ts)?;
        let cycle = &lam[2000..];
        let (_, b1) = harmonic(cycle, 1);
        let (_, b3) = harmonic(cycle, 3);
        let e1 = (b1 + 4.0 * f_s / PI).abs();
        let e3 = (b3 + 4.0 * f_s / (3.0 * PI)).abs();
        // the closed form of b1 holds at every amplitude
        assert!((b1 + 4.0 * f_s / PI * (1.0 - f_s / (k_t * x))).abs() < 1e-6);
        assert!(
            e1 < 3.0 * f_s / (k_t * x) * 4.0 * f_s / PI,
            "X = {x}: b1 = {b1}"
        );
        eprintln!("X = {x}: b1 = {b1}, b3 = {b3}, |b3 + 4F_s/(3π)| = {e3:e}");
        assert!(e3 < 20.0 * f_s / (k_t * x), "X = {x}: b3 = {b3}");
        errors.push(e3);
    }
    // the h = 3 coefficient converges like 1/X
    for w in errors.windows(2) {
        let rate = (w[0] / w[1]).log10();
        assert!(rate > 0.9 && rate < 1.1, "h = 3 convergence rate {rate}");
    }
    Ok(())
}

/// Turning points |x| of the free decay of `ẍ + x = −λ` from `x = 1`, with a
/// grounded Jenkins contact (`N = 1`, `f = Δ`, stiffness `k_t`), sliding from
/// the start like the Coulomb oscillator.
fn jenkins_free_decay(k_t: f64, delta: f64, turns: usize) -> Result<Vec<f64>> {
    type Sys = MechanicalSystem<Slider, Zero>;
    let m = Matrices::diagonal(&[1.0], &[0.0], &[1.0])?;
    let c = Contact::grounded(0, 1.0, slider(delta)?)?.with_tangential_stiffness(k_t)?;
    let sys: Sys = MechanicalSystem::new(m, vec![c], Zero)?;
    let mut y = sys.state(0.0, &[1.0], &[0.0])?;
    // slipping with u̇ = −ẋ > 0: the spring already carries +N f
    let s = sys.contact_state_index(0).expect("slider");
    y[s] = -1.0 - delta / k_t;
    y[s + 1] = 1.0;
    let vi = sys.velocity_index(0);
    let xi = sys.position_index(0);
    let opts =
        SolveOptions::new(Output::Final).event(Event::new(move |_: &Sys, _t, y: &[f64]| y[vi]));
    let tol = Tolerances::new(1e-11, 1e-13)?;
    let traj = solve(&sys, &mut Dopri5::new(tol), &y, (0.0, 7.0 * PI), &opts)?;
    // turning points: |x| at ẋ = 0 outside the fast elastic oscillations
    let mut peaks: Vec<f64> = Vec::new();
    for e in &traj.events {
        let x = e.y[xi].abs();
        if peaks
            .last()
            .is_none_or(|p| (p - x).abs() > 10.0 * delta / k_t + 1e-3)
        {
            peaks.push(x);
        }
    }
    peaks.truncate(turns);
    Ok(peaks)
}

#[test]
fn stiff_jenkins_contacts_tend_to_the_coulomb_free_decay_like_one_over_k_t() -> Result<()> {
    // Oracle (tests/models.rs): turning points X − 2kΔ, X = 1, Δ = f N/k = 0.07
    let delta = 0.07;
    let mut errs = Vec::new();
    for k_t in [1e2, 1e3, 1e4] {
        let peaks = jenkins_free_decay(k_t, delta, 6)?;
        assert_eq!(peaks.len(), 6, "k_t = {k_t}: {peaks:?}");
        let err = peaks
            .iter()
            .enumerate()
            .map(|(k, p)| (p - (1.0 - 2.0 * (k + 1) as f64 * delta)).abs())
            .fold(0.0, f64::max);
        errs.push(err);
    }
    let rates: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log10()).collect();
    eprintln!("free decay: max turning-point error {errs:?}, rates per decade {rates:?}");
    for r in &rates {
        assert!(*r > 0.8, "convergence rate {r} per decade of k_t");
    }
    assert!(errs[2] < 1e-3);
    Ok(())
}

#[test]
fn every_slip_to_stick_switch_of_the_free_decay_reports_its_velocity_reversal() -> Result<()> {
    // Physics: a Jenkins slider in slip sticks exactly where ẋ = 0 (guard
    // m·u̇ of the slip mode), so each slip → stick switch is also a zero of the
    // user event g = ẋ. The guard root is refined on retaken steps and may move
    // a few ulps past the interpolant's root of ẋ: the driver must still report
    // that user event (it was lost for k_t = 10³, one turning point missing).
    type Sys = MechanicalSystem<Slider, Zero>;
    let delta = 0.07;
    for k_t in [1e2, 1e3, 1e4] {
        let m = Matrices::diagonal(&[1.0], &[0.0], &[1.0])?;
        let c = Contact::grounded(0, 1.0, slider(delta)?)?.with_tangential_stiffness(k_t)?;
        let sys: Sys = MechanicalSystem::new(m, vec![c], Zero)?;
        let mut y = sys.state(0.0, &[1.0], &[0.0])?;
        let s = sys.contact_state_index(0).expect("slider");
        y[s] = -1.0 - delta / k_t;
        y[s + 1] = 1.0;
        let vi = sys.velocity_index(0);
        let opts = SolveOptions::new(Output::Final)
            .event(Event::new(move |_: &Sys, _t, y: &[f64]| y[vi]))
            .record_mode_switches();
        let tol = Tolerances::new(1e-11, 1e-13)?;
        let traj = solve(&sys, &mut Dopri5::new(tol), &y, (0.0, 7.0 * PI), &opts)?;
        // guard records carry the state before the switch: |m| = 1 is slip
        let sticks: Vec<f64> = traj
            .events
            .iter()
            .filter(|e| matches!(e.source, EventSource::Guard(_)) && e.y[s + 1].abs() == 1.0)
            .map(|e| e.t)
            .collect();
        // Coulomb limit: a reversal near every t = kπ, k = 1..7 (X − 2kΔ > 0)
        assert_eq!(sticks.len(), 7, "k_t = {k_t}: slip → stick at {sticks:?}");
        for ts in &sticks {
            assert!(
                traj.events
                    .iter()
                    .any(|e| e.source == EventSource::User(0) && (e.t - ts).abs() < 1e-9),
                "k_t = {k_t}: no ẋ = 0 event at the slip → stick switch t = {ts}"
            );
        }
        // events in time order
        assert!(traj.events.windows(2).all(|w| w[0].t <= w[1].t));
    }
    Ok(())
}

/// Eigenfrequencies `ω` of the linearised first-order system at `y` (from the
/// analytic Jacobian, `C = 0`): the positive imaginary parts, sorted.
fn jacobian_frequencies<L: FrictionLaw, E: Excitation>(
    sys: &MechanicalSystem<L, E>,
    y: &[f64],
) -> Vec<f64> {
    let n = sys.dim();
    let mut j = DMatrix::zeros(n, n);
    sys.jacobian(0.0, y, &mut j);
    // the positions and velocities: the sliders' rows are zero (block
    // triangular), their eigenvalues 0 carry no frequency
    let idx: Vec<usize> = (0..sys.dofs())
        .flat_map(|i| [sys.position_index(i), sys.velocity_index(i)])
        .collect();
    let sub = DMatrix::from_fn(idx.len(), idx.len(), |r, c| j[(idx[r], idx[c])]);
    let schur = nalgebra::Schur::try_new(sub, 1e-14, 10_000).expect("Schur converges");
    let mut w: Vec<f64> = schur
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1e-9)
        .map(|l| l.im)
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

#[test]
fn all_stuck_and_all_slipping_rings_have_the_bonded_and_open_modes_of_table1() -> Result<()> {
    let n = presets::BLADES;
    let (k_open, k_bonded) = (presets::kappa_open(), presets::kappa_bonded());
    let k_t = k_bonded - k_open;
    let params = ChainParams {
        damping: 0.0,
        normal_load: 1.0,
        coupling: k_open,
    };
    let ring = MechanicalSystem::jenkins_ring(n, slider(0.4)?, k_t, Zero, params)?;
    // analysis::modal on the chain structure (open: κ_open, bonded: + k_t)
    let omega = vec![1.0; n];
    let open = open_contact_modes(stickslip::analysis::modal::ChainStructure {
        natural_frequencies: &omega,
        couplings: &vec![k_open; n],
        topology: Topology::Cyclic,
    })?;
    let bonded = bonded_contact_modes(
        stickslip::analysis::modal::ChainStructure {
            natural_frequencies: &omega,
            couplings: &vec![k_open; n],
            topology: Topology::Cyclic,
        },
        &vec![k_t; n],
    )?;
    // Table 1 calibration: 1 ND at 43.28 Hz open, 47.47 Hz bonded (blade 43 Hz)
    let hz = |w: f64| w * presets::BLADE_FREQUENCY_HZ;
    assert!((hz(open[1].frequency) - presets::OPEN_1ND_HZ).abs() < 1e-6);
    assert!((hz(bonded[1].frequency) - presets::BONDED_1ND_HZ).abs() < 1e-6);
    // all stuck: the rest state (springs unstretched, every contact stuck)
    let y = ring.rest_state();
    assert!((0..n).all(|j| ring.sticking(j, 0.0, &y) == Some(true)));
    let stuck = jacobian_frequencies(&ring, &y);
    assert_eq!(stuck.len(), n);
    for (a, m) in stuck.iter().zip(&bonded) {
        assert!(
            (a - m.frequency).abs() < 1e-9,
            "stuck {a} vs bonded {}",
            m.frequency
        );
    }
    // the same from the stuck stiffness matrix K + Σ k_t w wᵀ
    let kk = ring.stuck_stiffness();
    let mut eig: Vec<f64> = kk
        .symmetric_eigenvalues()
        .iter()
        .map(|v| v.sqrt())
        .collect();
    eig.sort_by(f64::total_cmp);
    for (a, m) in eig.iter().zip(&bonded) {
        assert!((a - m.frequency).abs() < 1e-9);
    }
    // all slipping (Coulomb: ∂λ/∂u = ∂λ/∂u̇ = 0): the open modes of K
    let mut y = ring.rest_state();
    for j in 0..n {
        let s = ring.contact_state_index(j).expect("slider");
        y[s + 1] = if j % 2 == 0 { 1.0 } else { -1.0 };
    }
    let slipping = jacobian_frequencies(&ring, &y);
    assert_eq!(slipping.len(), n);
    for (a, m) in slipping.iter().zip(&open) {
        assert!(
            (a - m.frequency).abs() < 1e-9,
            "slipping {a} vs open {}",
            m.frequency
        );
    }
    // and in the time domain: a small 1-ND standing wave stays stuck and swings
    // at the bonded 1-ND frequency
    let amp = 1e-3;
    let q: Vec<f64> = (0..n)
        .map(|i| amp * (2.0 * PI * i as f64 / n as f64).cos())
        .collect();
    let y0 = ring.state(0.0, &q, &vec![0.0; n])?;
    type Ring = MechanicalSystem<Slider, Zero>;
    let opts = SolveOptions::new(Output::Final).event(Event::new(|_: &Ring, _t, y: &[f64]| y[0]));
    let tol = Tolerances::new(1e-10, 1e-13)?;
    let traj = solve(&ring, &mut Dopri5::new(tol), &y0, (0.0, 40.0), &opts)?;
    let crossings: Vec<f64> = traj.events.iter().map(|e| e.t).collect();
    assert!(crossings.len() >= 10);
    let half = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    let w1 = PI / half;
    assert!(
        (w1 - bonded[1].frequency).abs() < 1e-7,
        "1 ND swings at {w1}"
    );
    let yl = traj.last_state().expect("final state");
    assert!((0..n).all(|j| ring.sticking(j, 40.0, yl) == Some(true)));
    // the open-contact frequencies of the tuned ring in closed form
    let closed = modes(&omega, &vec![k_open; n], Topology::Cyclic)?;
    assert!((closed[1].frequency - open[1].frequency).abs() < 1e-12);
    Ok(())
}

#[test]
fn energy_balance_of_a_ring_of_twelve_jenkins_blades_under_eq13() -> Result<()> {
    // W_in = Δ(kinetic + potential + spring) + W_viscous + W_friction, with the
    // slider work from the located slip phases (λ = ±N f constant while slipping:
    // W_friction = Σ N f |Δu| over slip phases) and W_in, W_viscous by Simpson's
    // rule on a fine grid (their integrands are continuous)
    type Ring = MechanicalSystem<Slider, RampedHalfSine>;
    let n = 12;
    let (nl, f) = (0.4, 0.3);
    let params = ChainParams {
        damping: 0.01,
        normal_load: nl,
        coupling: 0.1,
    };
    let wave = RampedHalfSine::running_wave(1.0, 0.2, 1.1, n, 1)?;
    let ring: Ring = MechanicalSystem::jenkins_ring(n, slider(f)?, 3.0, wave, params)?;
    let (t_end, samples) = (60.0, 60_000usize);
    let grid: Vec<f64> = (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect();
    let tol = Tolerances::new(1e-10, 1e-12)?;
    let opts = SolveOptions::new(Output::Grid(grid)).record_mode_switches();
    let y0 = ring.rest_state();
    let traj = solve(&ring, &mut Dopri5::new(tol), &y0, (0.0, t_end), &opts)?;
    // slider work: over each slip phase of contact j, N f |u(end) − u(start)|
    let mut w_fric = 0.0;
    let mut slip_phases = 0;
    for j in 0..n {
        let mut start: Option<f64> = None;
        for e in &traj.events {
            if e.source != stickslip::integrate::EventSource::Guard(j) {
                continue;
            }
            let s = ring.contact_state_index(j).expect("slider");
            let u = ring.relative_displacement(j, &e.y);
            // the record holds the state before the switch: stuck → starts slipping
            if e.y[s + 1].abs() != 1.0 {
                start = Some(u);
            } else if let Some(u0) = start.take() {
                w_fric += nl * f * (u - u0).abs();
                slip_phases += 1;
            }
        }
        if let Some(u0) = start {
            let y = traj.state(samples);
            w_fric += nl * f * (ring.relative_displacement(j, y) - u0).abs();
        }
    }
    assert!(
        slip_phases > 3 * n,
        "the contacts must slip: {slip_phases} phases"
    );
    let h = t_end / samples as f64;
    let (mut w_in, mut w_visc) = (0.0, 0.0);
    for k in (0..samples).step_by(2) {
        let p = |i: usize| {
            let (t, y) = (traj.time(i), traj.state(i));
            (ring.input_power(t, y), ring.viscous_power(y))
        };
        let (a, b, c) = (p(k), p(k + 1), p(k + 2));
        w_in += h / 3.0 * (a.0 + 4.0 * b.0 + c.0);
        w_visc += h / 3.0 * (a.1 + 4.0 * b.1 + c.1);
    }
    let energy = |y: &[f64]| {
        ring.mechanical_energy(y) + (0..n).map(|j| ring.contact_energy(j, y)).sum::<f64>()
    };
    let delta_e = energy(traj.state(samples)) - energy(traj.state(0));
    let balance = w_in - delta_e - w_visc - w_fric;
    eprintln!(
        "Jenkins ring: W_in {w_in:.6}, ΔE {delta_e:.6}, W_visc {w_visc:.6}, W_fric {w_fric:.6}, \
         residual {balance:e}, {slip_phases} slip phases"
    );
    assert!(
        w_fric > 0.1 * w_in,
        "friction must matter: {w_fric} of {w_in}"
    );
    assert!(
        balance.abs() < 1e-6 * w_in,
        "energy balance residual {balance:e}"
    );
    Ok(())
}

/// One dof `q̈ + 0.02 q̇ + q + λ = 0.6 cos 0.8t` on a grounded Jenkins contact
/// (`u = −q`, `k_t = 5`, `N = 1`) whose slider has the falling Stribeck curve
/// `g(v) = 0.25 + 0.15 e^{−|v|/0.1}` (`α = 1`: `g'(0) ≠ 0`, the worst case).
fn stribeck_jenkins_oscillator() -> Result<MechanicalSystem<Slider, Harmonic>> {
    let m = Matrices::diagonal(&[1.0], &[0.02], &[1.0])?;
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.25, 0.1, 1.0)?);
    let c = Contact::grounded(0, 1.0, law)?.with_tangential_stiffness(5.0)?;
    MechanicalSystem::new(m, vec![c], Harmonic::per_body(0.8, vec![0.6], vec![0.0])?)
}

#[test]
fn stribeck_jenkins_slider_power_is_non_negative_and_the_energy_audit_closes() -> Result<()> {
    // Physics: the slider's power λ ṡ (ṡ = u̇ − λ̇/k_t, the spring λ = k_t (u − s))
    // must be ≥ 0 at every instant; slip ends where the slider stops (ṡ = 0),
    // which with a falling g comes before u̇ reverses. Audit:
    // W_in = ΔE_mech + ΔE_spring + W_visc + ∫ λ ṡ dt + Σ (spring energy dropped
    // at a breakaway, where λ falls from N f_s to N g(u̇)).
    type Sys = MechanicalSystem<Slider, Harmonic>;
    let sys: Sys = stribeck_jenkins_oscillator()?;
    let kt = 5.0;
    let (t_end, samples) = (60.0, 60_000usize);
    let grid: Vec<f64> = (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect();
    let tol = Tolerances::new(1e-10, 1e-12)?;
    let opts = SolveOptions::new(Output::Grid(grid)).record_mode_switches();
    let y0 = sys.rest_state();
    let traj = solve(&sys, &mut Dopri5::new(tol), &y0, (0.0, t_end), &opts)?;
    let si = sys.contact_state_index(0).expect("slider");
    let spring = |y: &[f64]| kt * (sys.relative_displacement(0, y) - y[si]);
    // 1. pointwise: λ ṡ ≥ 0, and the spring carries the contact force (λ = k_t (u − s)
    //    also in slip, where s is integrated)
    let mut p_min = f64::INFINITY;
    let mut p_max: f64 = 0.0;
    let mut spring_err: f64 = 0.0;
    for k in 0..=samples {
        let (t, y) = (traj.time(k), traj.state(k));
        let p = sys.contact_dissipation(0, t, y);
        p_min = p_min.min(p);
        p_max = p_max.max(p);
        spring_err = spring_err.max((sys.contact_force(0, t, y) - spring(y)).abs());
    }
    assert!(p_max > 0.05, "the slider must slip: peak power {p_max}");
    assert!(p_min >= -1e-12 * p_max, "negative slider power {p_min:e}");
    assert!(spring_err < 2e-7, "λ − k_t (u − s) up to {spring_err:e}");
    // 2. some slip phase ended with the contact still moving (|u̇| well above the
    //    tolerance): the old criterion (slip until u̇ reverses) would have kept
    //    the slider moving backwards under its force there
    let ends: Vec<f64> = traj
        .events
        .iter()
        .filter(|e| e.y[si + 1].abs() == 1.0)
        .map(|e| sys.relative_velocity(0, &e.y).abs())
        .collect();
    assert!(ends.len() >= 12, "{} slip phases", ends.len());
    let early = ends.iter().copied().fold(0.0, f64::max);
    assert!(early > 1e-3, "slips all end at u̇ = 0 (max |u̇| {early:e})");
    // 3. the audit: trapezoid per grid interval, split at the switches (left
    //    limit from the record, right limit from the switched state)
    let energy = |y: &[f64]| sys.mechanical_energy(y) + sys.contact_energy(0, y);
    let powers = |t: f64, y: &[f64]| {
        (
            sys.input_power(t, y),
            sys.viscous_power(y),
            sys.contact_dissipation(0, t, y),
        )
    };
    let (mut w_in, mut w_visc, mut w_slider, mut w_jump) = (0.0, 0.0, 0.0, 0.0);
    let mut ev = traj.events.iter().peekable();
    for k in 0..samples {
        let (ta, tb) = (traj.time(k), traj.time(k + 1));
        let (mut t0, mut p0) = (ta, powers(ta, traj.state(k)));
        while let Some(e) = ev.peek() {
            if e.t > tb {
                break;
            }
            let pl = powers(e.t, &e.y);
            let mut after = e.y.clone();
            let EventSource::Guard(g) = e.source else {
                panic!("only mode switches are recorded")
            };
            sys.switch_mode(g, e.t, &mut after);
            w_jump += energy(&e.y) - energy(&after);
            let h = e.t - t0;
            w_in += 0.5 * h * (p0.0 + pl.0);
            w_visc += 0.5 * h * (p0.1 + pl.1);
            w_slider += 0.5 * h * (p0.2 + pl.2);
            (t0, p0) = (e.t, powers(e.t, &after));
            ev.next();
        }
        let pb = powers(tb, traj.state(k + 1));
        let h = tb - t0;
        w_in += 0.5 * h * (p0.0 + pb.0);
        w_visc += 0.5 * h * (p0.1 + pb.1);
        w_slider += 0.5 * h * (p0.2 + pb.2);
    }
    let delta_e = energy(traj.state(samples)) - energy(traj.state(0));
    let balance = w_in - delta_e - w_visc - w_slider - w_jump;
    eprintln!(
        "Stribeck Jenkins: W_in {w_in:.6}, ΔE {delta_e:.6}, W_visc {w_visc:.6}, \
         W_slider {w_slider:.6}, W_jump {w_jump:.6}, residual {balance:e}, min power {p_min:e}"
    );
    assert!(w_jump >= 0.0, "breakaway jumps dissipate: {w_jump}");
    assert!(w_slider > 0.2 * w_in, "friction must matter");
    assert!(
        balance.abs() < 1e-6 * w_in,
        "energy balance residual {balance:e}"
    );
    Ok(())
}

#[test]
fn stiff_jenkins_belt_breaks_away_early_by_a_stick_time_independent_of_k_t() -> Result<()> {
    // Set-valued belt ẍ + x = N f(v0 − ẋ) (f_s = 0.4, f_d = 0.3, v0 = 0.2): the
    // rigid contact re-sticks at x_r = 2x_d − x_b = 0.2 (ẋ = v0, holding force
    // x_r) and breaks away after t_stick = (x_b − x_r)/v0 = 1. A Jenkins contact
    // enters stick with its spring at the slip force N f_d = x_d, not x_r: the
    // mass rings at ω = √(1 + k_t) with force λ = x + (x_d − x_r) cos ωt
    // (amplitude m·a, independent of k_t), so λ first reaches N f_s at the first
    // ringing peak after (x_b − x_d)/v0 = 0.5: the stick time converges to 0.5,
    // not to 1, as k_t → ∞ (docs/model.md sec. 9).
    let (n, f_s, f_d, v0) = (1.0, 0.4, 0.3, 0.2);
    let (x_b, x_d) = (n * f_s, n * f_d);
    let x_r = 2.0 * x_d - x_b;
    for kt in [1e2, 1e3, 1e4, 1e5, 1e6] {
        let m = Matrices::diagonal(&[1.0], &[0.0], &[1.0])?;
        let c = Contact::grounded(0, n, stickslip::friction::StaticKinetic::new(f_s, f_d)?)?
            .with_surface_velocity(v0)?
            .with_tangential_stiffness(kt)?;
        let sys = MechanicalSystem::new(m, vec![c], Zero)?;
        let mut y0 = sys.state(0.0, &[x_r], &[v0])?;
        let si = sys.contact_state_index(0).expect("slider");
        y0[si] = sys.relative_displacement(0, &y0) - x_d / kt;
        y0[si + 1] = 0.5; // stuck, last slip positive
        let opts = SolveOptions::new(Output::Final).record_mode_switches();
        let tol = Tolerances::new(1e-10, 1e-12)?;
        let traj = solve(&sys, &mut Dopri5::new(tol), &y0, (0.0, 1.2), &opts)?;
        let tb = traj
            .events
            .iter()
            .find(|e| matches!(e.source, EventSource::Guard(0)))
            .map(|e| e.t)
            .expect("a breakaway");
        let ring = 2.0 * PI / (1.0 + kt).sqrt();
        let limit = (x_b - x_d) / v0;
        eprintln!(
            "k_t {kt:e}: breakaway at {tb:.6} (limit {limit}, ringing period {ring:.6}; rigid 1)"
        );
        assert!(
            tb >= limit - 1e-9 && tb <= limit + 2.0 * ring,
            "k_t {kt:e}: breakaway at {tb}"
        );
        // the rigid contact would still stick for half its stick time
        assert!((x_b - x_r) / v0 - tb > 0.4);
    }
    Ok(())
}

#[test]
fn stribeck_jenkins_ring_slider_power_stays_non_negative_at_every_sample() -> Result<()> {
    // Physics: a Coulomb–Stribeck slider transmits λ = N g(u̇) sign, opposed to
    // its own motion while it slips (slip ends where the slider stops, ṡ = 0),
    // so its power λ ṡ ≥ 0 at every instant and the energy it has dissipated,
    // ∫ λ ṡ dt, never decreases (docs/model.md sec. 9). Case: a 12-blade
    // Jenkins ring (the disk's k_t = κ_bonded − κ_open, residual coupling
    // κ_open, n0 = 2, the presets' Stribeck curve) under the 1-ND pulses of
    // eq. 13 (amplitude 1.5, ratio 0.78), from rest, Dopri5 at the model-form
    // study's tolerances: dozens of slip ends per period, several contacts
    // switching within one step. Before the fix of the driver's retake branch
    // (a guard crossing judged a dip of the interpolant restored the accepted
    // step and dropped the other guards' crossings in it, which then switched
    // a step late) a slider kept slipping backwards for 0.05 time units near
    // t = 55.4 here: λ ṡ = −2.8·10⁻³ against a peak of 0.62.
    type Ring = MechanicalSystem<Slider, RampedHalfSine>;
    let n = 12;
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    let params = ChainParams {
        damping: presets::DISK_DAMPING,
        normal_load: presets::DISK_LOAD,
        coupling: ko,
    };
    let omega = 0.78 * presets::omega_nd_open(1);
    let wave = RampedHalfSine::running_wave(1.5, presets::PULSE_RAMP, omega, n, 1)?;
    let slider = CoulombStribeck::new(presets::stribeck()?);
    let ring: Ring = MechanicalSystem::jenkins_ring(n, slider, kb - ko, wave, params)?;
    let (t_end, samples) = (60.0, 12_000usize);
    let grid: Vec<f64> = (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect();
    let tol = Tolerances::new(1e-7, 1e-9)?;
    let opts = SolveOptions::new(Output::Grid(grid)).record_mode_switches();
    let traj = solve(
        &ring,
        &mut Dopri5::new(tol),
        &ring.rest_state(),
        (0.0, t_end),
        &opts,
    )?;
    let slip_ends = traj
        .events
        .iter()
        .filter(|e| match e.source {
            // the record holds the state before the switch: slipping → sticks
            EventSource::Guard(j) => {
                let s = ring.contact_state_index(j).expect("slider");
                e.y[s + 1].abs() == 1.0
            }
            EventSource::User(_) => false,
        })
        .count();
    assert!(slip_ends > 100, "only {slip_ends} slip ends");
    let mut p_max: f64 = 0.0;
    let mut worst = (f64::INFINITY, 0.0, 0usize);
    // per contact: dissipated energy (trapezoid), and its largest decrease
    let mut energy = vec![0.0; n];
    let mut peak = vec![0.0f64; n];
    let mut drop: f64 = 0.0;
    let mut prev: Vec<f64> = (0..n)
        .map(|j| ring.contact_dissipation(j, 0.0, traj.state(0)))
        .collect();
    let h = t_end / samples as f64;
    for k in 0..=samples {
        let (t, y) = (traj.time(k), traj.state(k));
        for j in 0..n {
            let p = ring.contact_dissipation(j, t, y);
            p_max = p_max.max(p);
            if p < worst.0 {
                worst = (p, t, j);
            }
            if k > 0 {
                energy[j] += 0.5 * h * (prev[j] + p);
                peak[j] = peak[j].max(energy[j]);
                drop = drop.max(peak[j] - energy[j]);
            }
            prev[j] = p;
        }
    }
    let total: f64 = energy.iter().sum();
    eprintln!(
        "12-blade Stribeck Jenkins ring: {slip_ends} slip ends, peak slider power {p_max:.4}, \
         smallest {:.3e} (t = {:.4}, contact {}), dissipated {total:.4}, largest decrease {drop:.3e}",
        worst.0, worst.1, worst.2
    );
    assert!(p_max > 0.3, "the sliders must slip: peak power {p_max}");
    // the integration tolerance (rtol 1e-7) puts a located slip end up to
    // ~1e-5 time units late: a sample there sees |λ ṡ| of order 1e-5
    assert!(
        worst.0 >= -1e-4 * p_max,
        "slider power {:.3e} at t = {:.4}, contact {}",
        worst.0,
        worst.1,
        worst.2
    );
    assert!(
        drop <= 1e-6 * total,
        "dissipated energy decreased by {drop:e}"
    );
    Ok(())
}

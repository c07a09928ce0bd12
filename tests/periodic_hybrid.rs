//! Continuation of hybrid (stick–slip) periodic orbits through a change of
//! the number of stick phases per period.
//!
//! System: the friction-damped oscillator of the paper (eq. 6) with the
//! set-valued Coulomb–Stribeck law (eq. 1), integrated event-driven:
//! `ẍ + 2Dẋ + x = N0 f(v_rel) + A sin ωt`, `v_rel = −ẋ`, `D = 0.05`,
//! `N0 = 1.5`, `A = 1`, Stribeck `f_s = 0.4`, `f_d = 0.3`, `v_S = 0.1`,
//! continued in the excitation frequency ω.
//!
//! Oracles (independent of the continuation):
//! * Leine & Nijmeijer (2004): while a stick phase exists, the stick phase
//!   collapses the velocity direction, so one Floquet multiplier is exactly
//!   zero; on pure-slip orbits no multiplier is zero (the saltation of a
//!   velocity reversal without stick has determinant `a⁺/a⁻ ≠ 0`).
//! * The location of the change of the number of stick phases against a
//!   brute-force time-domain sweep: long-run steady states (`analysis::steady`)
//!   on a grid in ω, stick phases counted from the recorded mode switches;
//!   the located change must lie in the sweep's bracket; and the crate's own
//!   time-domain detector (`analysis::bifurcation::sliding_bifurcations`)
//!   must find one crossing-sliding bifurcation (2 → 0 stick phases) whose
//!   bracket contains it.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use stickslip::analysis::bifurcation::{sliding_bifurcations, SlidingKind, SlidingSweep};
use stickslip::analysis::sliding::StickCriterion;
use stickslip::analysis::steady::{steady_state, SteadyOptions};
use stickslip::continuation::{ContinuationProblem, ContinuationSettings, StopReason};
use stickslip::integrate::{solve, Dopri5, EventSource, Output, SolveOptions, Tolerances};
use stickslip::periodic::{
    continue_hybrid, stick_phases, OrbitFamily, ParameterColumn, ParametricOde,
};
use stickslip::prelude::*;
use stickslip::system::{OdeJacobian, OdeSystem};
use stickslip::{Error, Result};

fn dopri() -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(1e-12, 1e-14)?))
}

fn dopri_unwrapped() -> Dopri5 {
    Dopri5::new(Tolerances {
        rtol: 1e-12,
        atol: 1e-14,
    })
}

#[path = "../examples/support/set_valued_forced.rs"]
mod set_valued_forced;
use set_valued_forced::{oscillator, Forced};

/// Brute force at ω: the long-run steady state and its stick phases per
/// period, counted independently of `periodic` (mode switches out of the
/// stick mode, whose mode entry is 0, in the recorded events).
fn brute_force(w: f64) -> Result<(Vec<f64>, usize)> {
    let osc = oscillator(w)?;
    let t = 2.0 * PI / w;
    let st = steady_state(
        &osc,
        &mut dopri()?,
        &osc.rest_state(),
        0.0,
        &SteadyOptions::new(t)?.tolerance(1e-9)?.max_periods(2000),
    )?;
    if st.k != Some(1) {
        return Err(Error::NoConvergence {
            what: "brute-force steady state (period 1)",
            iterations: 2000,
            residual: w,
        });
    }
    let traj = solve(
        &osc,
        &mut dopri()?,
        &st.y,
        (0.0, t),
        &SolveOptions::new(Output::Final).record_mode_switches(),
    )?;
    let exits = traj
        .events
        .iter()
        .filter(|e| e.source == EventSource::Guard(0) && e.y[2] == 0.0)
        .count();
    Ok((st.y, exits))
}

fn min_modulus(f: &stickslip::periodic::Floquet) -> f64 {
    f.multipliers
        .iter()
        .map(|m| m.norm())
        .fold(f64::INFINITY, f64::min)
}

/// From two stick phases per period (ω = 0.55) to pure slip (ω = 0.75): the
/// branch passes the sliding bifurcation, the multiplier zero holds exactly
/// on the stick side, and the change is where the brute-force sweep puts it.
#[test]
fn stick_phases_vanish_along_the_branch() -> Result<()> {
    let (w0, w1) = (0.55, 0.75);
    let (y0, c0) = brute_force(w0)?;
    assert_eq!(c0, 2, "two stick phases at ω = {w0}");
    let mut family = OrbitFamily::new(Forced::new(w0)?, dopri()?, 1, 0.0)?;
    // unknowns: the continuous entries (x, ẋ); the mode follows from them
    assert_eq!(family.continuous(), &[0, 1]);
    let x0 = y0[..2].to_vec();
    assert_eq!(family.state(&x0)?, y0);
    let settings = ContinuationSettings::new((w0, w1), 0.02)?
        .step_bounds(1e-5, 0.05)?
        .tolerance(1e-9)?
        .max_points(200)
        .max_turn(0.5)?;
    let hb = continue_hybrid(&mut family, &x0, w0, &settings, 1e-6)?;
    // the corrector's parameter column came from the variational equation
    assert_eq!(
        family.parameter_column_used(),
        Some(ParameterColumn::Variational)
    );
    let pts = &hb.branch.points;
    assert_eq!(
        hb.branch.stop,
        StopReason::ParameterBound,
        "{:?}",
        hb.branch.stop
    );
    assert!((pts[pts.len() - 1].p - w1).abs() < 1e-12);
    assert_eq!(hb.stick_phases.len(), pts.len());
    assert_eq!(hb.stick_phases[0], 2);
    assert_eq!(hb.stick_phases[pts.len() - 1], 0);
    // exactly one change, 2 → 0 (the two stick phases of the symmetric orbit
    // vanish together), located by bisection
    assert_eq!(hb.changes.len(), 1, "{:?}", hb.changes);
    let ch = &hb.changes[0];
    assert_eq!((ch.from, ch.to), (2, 0));
    assert!(ch.located, "{ch:?}");
    assert!((ch.bracket.1 - ch.bracket.0).abs() <= 1e-6);
    // Floquet multipliers at every point: an exact zero while sticking
    for (pt, &c) in pts.iter().zip(&hb.stick_phases) {
        let f = family.floquet(&pt.x, pt.p)?;
        let m = min_modulus(&f);
        if c > 0 {
            assert!(m < 1e-10, "ω = {}: {c} stick phases, min |μ| = {m:e}", pt.p);
        } else {
            // nonzero, but → 0 towards the crossing-sliding point, where the
            // acceleration after the velocity reversal vanishes (|f_hold| → f_s)
            assert!(m > 1e-8, "ω = {}: pure slip, min |μ| = {m:e}", pt.p);
        }
        eprintln!("ω = {:.6}: {c} stick phases, min |μ| = {m:.3e}", pt.p);
    }
    let last = &pts[pts.len() - 1];
    let m_end = min_modulus(&family.floquet(&last.x, last.p)?);
    assert!(
        m_end > 1e-2,
        "pure slip far from the change: min |μ| = {m_end:e}"
    );
    // the end point against the brute-force steady state
    let (y1, c1) = brute_force(w1)?;
    assert_eq!(c1, 0);
    let end = &pts[pts.len() - 1].x;
    for (a, b) in end.iter().zip(&y1) {
        assert!((a - b).abs() < 1e-6, "orbit at ω = {w1}: {a} vs {b}");
    }
    // brute-force sweep around the change (resolution 0.005): the bracket
    // where the count drops must contain the located change
    let grid: Vec<f64> = (0..=10).map(|i| 0.615 + 0.005 * i as f64).collect();
    let counts = grid
        .iter()
        .map(|&w| brute_force(w).map(|r| r.1))
        .collect::<Result<Vec<_>>>()?;
    let k = counts
        .windows(2)
        .position(|c| c[0] == 2 && c[1] == 0)
        .ok_or(Error::NonFinite { t: 0.0 })?;
    assert!(counts[..=k].iter().all(|&c| c == 2) && counts[k + 1..].iter().all(|&c| c == 0));
    assert!(
        grid[k] <= ch.p && ch.p <= grid[k + 1],
        "located ω = {} outside the sweep bracket [{}, {}]",
        ch.p,
        grid[k],
        grid[k + 1]
    );
    // the crate's time-domain detector of sliding bifurcations (analysis, not
    // periodic): one crossing-sliding bifurcation 2 → 0 bracketing the change
    let sweep = SlidingSweep {
        values: vec![w0, w1],
        contact: 0,
        tolerance: 1e-3,
        criterion: StickCriterion::new(1e-3, 1.0)?,
        steady: SteadyOptions::new(1.0)?.tolerance(1e-9)?.max_periods(2000),
    };
    let found = sliding_bifurcations(&sweep, oscillator, dopri_unwrapped, |sys| sys.rest_state())?;
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].kind, SlidingKind::CrossingSliding);
    assert_eq!(found[0].stick_phases, (2, 0));
    assert!(
        found[0].lower <= ch.p && ch.p <= found[0].upper,
        "located ω = {} outside [{}, {}]",
        ch.p,
        found[0].lower,
        found[0].upper
    );
    eprintln!(
        "change at ω = {:.7} (sweep bracket [{:.3}, {:.3}], detector [{:.5}, {:.5}]), {} points",
        ch.p,
        grid[k],
        grid[k + 1],
        found[0].lower,
        found[0].upper,
        pts.len()
    );
    Ok(())
}

#[test]
fn hybrid_family_bad_input() -> Result<()> {
    let mut family = OrbitFamily::new(Forced::new(0.55)?, dopri()?, 1, 0.0)?;
    // unknowns of the wrong length (the mode entry is not an unknown)
    assert!(family.state(&[0.0, 0.0, -1.0]).is_err());
    assert!(family.stick_phases(&[0.0], 0.55).is_err());
    // an inadmissible parameter
    assert!(family.stick_phases(&[0.0, 0.5], -1.0).is_err());
    let settings = ContinuationSettings::new((0.5, 0.6), 0.01)?;
    assert!(continue_hybrid(&mut family, &[0.0, 0.5], 0.55, &settings, 0.0).is_err());
    let osc = oscillator(0.55)?;
    assert!(stick_phases(&osc, &mut dopri()?, &osc.rest_state(), 0.0, 0.0).is_err());
    Ok(())
}

/// Reduced (rotating-wave) shooting with saltation matrices on the
/// event-driven ring of six Jenkins blades (massless Coulomb sliders, exact
/// stick) under a k-ND running wave, against full shooting with saltation
/// matrices over the whole period: orbit and multipliers to 1e-8.
fn jenkins_reduced_vs_full(k: usize) -> Result<()> {
    use stickslip::periodic::{shoot, shoot_rotating_wave, RotatingWave, ShootingOptions};
    use stickslip::system::ChainParams;
    let n = 6;
    let params = ChainParams {
        damping: 0.05,
        normal_load: 0.4,
        coupling: 0.1,
    };
    let wave = RampedHalfSine::running_wave(1.0, 0.0, 0.9, n, k)?;
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
    let ring = MechanicalSystem::jenkins_ring(n, slider, 3.0, wave, params)?;
    assert_eq!(ring.dim(), 4 * n);
    // (q, q̇, s) continuous, the slider's mode a mode entry, in every blade
    assert!((0..4 * n).all(|i| ring.is_mode_entry(i) == (i % 4 == 3)));
    let t = ring.period().ok_or(Error::NonFinite { t: 0.0 })?;
    let t0 = 0.3;
    let warm = solve(
        &ring,
        &mut Dopri5::new(Tolerances::new(1e-9, 1e-11)?),
        &ring.rest_state(),
        (t0, t0 + 40.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let guess = warm
        .last_state()
        .ok_or(Error::NonFinite { t: t0 })?
        .to_vec();
    let rw = RotatingWave::new(n, 4, k)?;
    let opts = ShootingOptions::new().tolerance(1e-11)?.start_time(t0)?;
    let red = shoot_rotating_wave(&ring, &mut dopri()?, &guess, &rw, &opts)?;
    let full = shoot(&ring, &mut dopri()?, &guess, &opts)?;
    // the orbit slips: mode switches of every slider
    let traj = solve(
        &ring,
        &mut dopri()?,
        &full.y0,
        (t0, t0 + t),
        &SolveOptions::new(Output::Final).record_mode_switches(),
    )?;
    for j in 0..n {
        let switches = traj
            .events
            .iter()
            .filter(|e| e.source == EventSource::Guard(j))
            .count();
        assert!(switches >= 2, "slider {j}: {switches} switches");
    }
    let scale = full.y0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // the continuous entries (a slider slipping at t0 sits on |λ| = N f_s,
    // where the mode is stick or slip to round-off: either is consistent)
    for &i in &full.continuous {
        let (a, b) = (red.y0[i], full.y0[i]);
        assert!(
            (a - b).abs() < 1e-8 * scale.max(1.0),
            "orbit [{i}]: {a} vs {b}"
        );
    }
    assert!(red.periodic_defect < 1e-9, "{}", red.periodic_defect);
    // the defect covers the continuous entries; the modes of two blades that
    // R = P^{N/g} maps onto each other may differ only where both sliders sit
    // on the slip limit |λ| = k_t (u − s) = N f_s at t0 (stick and slip are
    // both consistent there, round-off of the iterate picks one; the stick
    // mode is left at once)
    let limit = params.normal_load * 0.3;
    let spring = |y: &[f64], b: usize| 3.0 * (y[4 * ((b + 1) % n)] - y[4 * b] - y[4 * b + 2]);
    for b in 0..n {
        let r = (b + rw.segments()) % n;
        if red.y0[4 * b + 3] != red.y0[4 * r + 3] {
            for c in [b, r] {
                let lam = spring(&red.y0, c);
                assert!(
                    (lam.abs() - limit).abs() < 1e-12,
                    "blades {b}, {r}: modes {} vs {} with slider {c} off the slip limit (λ = {lam})",
                    red.y0[4 * b + 3],
                    red.y0[4 * r + 3]
                );
            }
        }
    }
    let (mr, mf) = (&red.floquet.multipliers, &full.floquet.multipliers);
    assert_eq!(mr.len(), 3 * n);
    assert_eq!(mf.len(), 3 * n);
    let nearest = |m: &nalgebra::Complex<f64>, set: &[nalgebra::Complex<f64>]| {
        set.iter()
            .map(|x| (x - m).norm())
            .fold(f64::INFINITY, f64::min)
    };
    for m in mf {
        let d = nearest(m, mr);
        assert!(d < 1e-8, "full μ = {m} has no reduced partner ({d:e})");
    }
    for m in mr {
        let d = nearest(m, mf);
        assert!(d < 1e-8, "reduced μ = {m} has no full partner ({d:e})");
    }
    assert_eq!(red.is_stable(), full.floquet.is_stable());
    // every slider slips during the period and its slip phase slaves s to u
    // (λ = ±N f_s): one direction per slider is forgotten, one exact zero
    // multiplier each, in both computations
    let zeros = |set: &[nalgebra::Complex<f64>]| set.iter().filter(|m| m.norm() < 1e-12).count();
    assert_eq!((zeros(mr), zeros(mf)), (n, n));
    // the stable orbit is the long-run steady state (an independent computation)
    let st = steady_state(
        &ring,
        &mut dopri()?,
        &guess,
        t0,
        &SteadyOptions::new(t)?.tolerance(1e-10)?.max_periods(400),
    )?;
    assert_eq!(st.k, Some(1));
    for &i in &full.continuous {
        assert!((st.y[i] - full.y0[i]).abs() < 1e-7, "steady state [{i}]");
    }
    Ok(())
}

#[test]
fn jenkins_ring_reduced_shooting_with_saltation_1nd() -> Result<()> {
    jenkins_reduced_vs_full(1)
}

#[test]
fn jenkins_ring_reduced_shooting_with_saltation_2nd() -> Result<()> {
    jenkins_reduced_vs_full(2)
}

// ---------------------------------------------------------------------------
// The analytic parameter column of a hybrid family against central
// differences of its own residual (an independent computation: plain end
// states at p ± h, no sensitivity): with the step halved, the difference's
// error must fall by ≈ 4 (O(h²)) towards the analytic column, and the
// Richardson extrapolation (4 D(h/2) − D(h))/3 must land on it.

/// The analytic `R_p` at `(x, p)` and the central differences
/// `[R(x, p + h) − R(x, p − h)] / 2h` for each step of `hs`.
fn column_and_differences<S: ParametricOde>(
    family: &mut OrbitFamily<S, Dopri5>,
    x: &[f64],
    p: f64,
    hs: &[f64],
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let n = x.len();
    let mut fx = DMatrix::zeros(n, n);
    let mut col = vec![0.0; n];
    family.jacobian(x, p, &mut fx, &mut col)?;
    assert_eq!(
        family.parameter_column_used(),
        Some(ParameterColumn::Variational)
    );
    let mut diffs = Vec::new();
    for &h in hs {
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        family.residual(x, p + h, &mut rp)?;
        family.residual(x, p - h, &mut rm)?;
        diffs.push(
            rp.iter()
                .zip(&rm)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect(),
        );
    }
    family.system_mut().set_parameter(p)?;
    Ok((col, diffs))
}

fn inf_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn sci(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    s.join(", ")
}

/// Steps of the sweep (halved each time).
const SWEEP: [f64; 5] = [1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3];

/// Asserts the O(h²) convergence of the differences to `col`; returns the
/// relative error of the last difference.
fn assert_limit(what: &str, col: &[f64], diffs: &[Vec<f64>]) -> f64 {
    let scale = col.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let errs: Vec<f64> = diffs.iter().map(|d| inf_dist(d, col) / scale).collect();
    let rich: Vec<f64> = diffs
        .windows(2)
        .map(|w| {
            let r: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| (4.0 * b - a) / 3.0)
                .collect();
            inf_dist(&r, col) / scale
        })
        .collect();
    eprintln!(
        "{what}: R_p = {col:?}\n  errors {}\n  Richardson {}",
        sci(&errs),
        sci(&rich)
    );
    for (k, w) in errs.windows(2).enumerate() {
        let ratio = w[0] / w[1];
        assert!(
            (3.0..5.0).contains(&ratio),
            "{what}: error ratio {ratio} at h = {} (errors {})",
            SWEEP[k],
            sci(&errs)
        );
    }
    let last = errs[errs.len() - 1];
    let best = rich[rich.len() - 1];
    assert!(
        best < 0.1 * last,
        "{what}: Richardson {best:e} vs last difference {last:e}"
    );
    last
}

/// The set-valued oscillator at ω = 0.55 (two stick phases per period) and
/// ω = 0.75 (pure slip). With the Stribeck curve `f(0⁺) = f_s`, so the
/// acceleration is continuous at a breakaway and `∂h/∂ω` drops out of the
/// jump; the static–kinetic law (`f_s = 0.4`, `f_k = 0.3`: the acceleration
/// jumps by `N0 (f_s − f_k)` at a breakaway) needs it: without it the column
/// is off by far more than the differences' error.
#[test]
fn set_valued_parameter_column_is_the_limit_of_central_differences() -> Result<()> {
    for (w, stick) in [(0.55, 2), (0.75, 0)] {
        let (y, c) = brute_force(w)?;
        assert_eq!(c, stick);
        let mut family = OrbitFamily::new(Forced::new(w)?, dopri()?, 1, 0.0)?;
        let x = y[..2].to_vec();
        let (col, diffs) = column_and_differences(&mut family, &x, w, &SWEEP)?;
        assert_limit(&format!("Stribeck ω = {w}"), &col, &diffs);
    }
    let w = 0.55;
    let law = StaticKinetic::new(0.4, 0.3)?;
    let sys = Forced::with_law(law, w)?;
    let st = steady_state(
        &sys.osc,
        &mut dopri()?,
        &sys.osc.rest_state(),
        0.0,
        &SteadyOptions::new(2.0 * PI / w)?
            .tolerance(1e-9)?
            .max_periods(2000),
    )?;
    assert_eq!(st.k, Some(1));
    assert!(
        stick_phases(&sys.osc, &mut dopri()?, &st.y, 0.0, 2.0 * PI / w)? > 0,
        "the static-kinetic orbit sticks"
    );
    let x = st.y[..2].to_vec();
    let mut family = OrbitFamily::new(sys.clone(), dopri()?, 1, 0.0)?;
    let (col, diffs) = column_and_differences(&mut family, &x, w, &SWEEP)?;
    let last = assert_limit("static-kinetic ω = 0.55", &col, &diffs);
    let mut frozen = sys;
    frozen.frozen_guards = true;
    let mut wrong = OrbitFamily::new(frozen, dopri()?, 1, 0.0)?;
    let (bad, _) = column_and_differences(&mut wrong, &x, w, &[])?;
    let scale = col.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let off = inf_dist(&bad, &col) / scale;
    eprintln!("  without ∂h/∂ω: off by {off:.3e}");
    assert!(off > 100.0 * last, "{off:e} vs {last:e}");
    Ok(())
}

/// A single-dof Jenkins oscillator (`q̈ + 0.1 q̇ + q + λ = sin ωt`, the
/// slider's spring `k_t = 3` and Coulomb `N f = 0.3`) with ω as the parameter.
#[derive(Debug, Clone)]
struct JenkinsForced {
    sys: MechanicalSystem<CoulombStribeck, Harmonic>,
    w: f64,
}

impl JenkinsForced {
    fn build(w: f64) -> Result<MechanicalSystem<CoulombStribeck, Harmonic>> {
        use stickslip::system::{Contact, Matrices};
        let m = Matrices::diagonal(&[1.0], &[0.1], &[1.0])?;
        let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
        let c = Contact::grounded(0, 1.0, slider)?.with_tangential_stiffness(3.0)?;
        MechanicalSystem::new(m, vec![c], Harmonic::uniform(1.0, w)?)
    }
    fn new(w: f64) -> Result<Self> {
        Ok(Self {
            sys: Self::build(w)?,
            w,
        })
    }
}

impl OdeSystem for JenkinsForced {
    fn dim(&self) -> usize {
        self.sys.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.sys.rhs(t, y, dy)
    }
    fn period(&self) -> Option<f64> {
        self.sys.period()
    }
    fn guards(&self) -> usize {
        self.sys.guards()
    }
    fn guard(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        self.sys.guard(k, t, y)
    }
    fn switch_mode(&self, k: usize, t: f64, y: &mut [f64]) {
        self.sys.switch_mode(k, t, y)
    }
    fn consistent_modes(&self, t: f64, y: &mut [f64]) {
        self.sys.consistent_modes(t, y)
    }
    fn is_mode_entry(&self, i: usize) -> bool {
        self.sys.is_mode_entry(i)
    }
}

impl OdeJacobian for JenkinsForced {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.sys.jacobian(t, y, jac)
    }
}

impl ParametricOde for JenkinsForced {
    fn parameter(&self) -> f64 {
        self.w
    }
    fn set_parameter(&mut self, p: f64) -> Result<()> {
        self.sys = Self::build(p)?;
        self.w = p;
        Ok(())
    }
    /// `∂(sin ωt)/∂ω = t cos ωt` on the blade in every mode (the massless
    /// slider's equations, `ṡ = 0` stuck and `ṡ = u̇` slipping, carry no force).
    fn parameter_derivative(&self, t: f64, _y: &[f64], dfdp: &mut [f64]) {
        dfdp.fill(0.0);
        dfdp[self.sys.velocity_index(0)] = t * (self.w * t).cos();
    }
    fn period_derivative(&self) -> f64 {
        -2.0 * PI / (self.w * self.w)
    }
    /// The slider's guards (`m ṡ` slipping, the spring force against `N f_s`
    /// stuck) depend on the state only.
    fn guard_parameter_derivative(&self, _k: usize, _t: f64, _y: &[f64]) -> Option<f64> {
        Some(0.0)
    }
}

#[test]
fn jenkins_parameter_column_is_the_limit_of_central_differences() -> Result<()> {
    let w = 0.9;
    let jf = JenkinsForced::new(w)?;
    let t = 2.0 * PI / w;
    let st = steady_state(
        &jf.sys,
        &mut dopri()?,
        &jf.sys.rest_state(),
        0.0,
        &SteadyOptions::new(t)?.tolerance(1e-9)?.max_periods(2000),
    )?;
    assert_eq!(st.k, Some(1));
    // the orbit sticks and slips: slider mode switches within the period
    let traj = solve(
        &jf.sys,
        &mut dopri()?,
        &st.y,
        (0.0, t),
        &SolveOptions::new(Output::Final).record_mode_switches(),
    )?;
    assert!(traj.events.len() >= 2, "{} switches", traj.events.len());
    let mut family = OrbitFamily::new(jf, dopri()?, 1, 0.0)?;
    let x: Vec<f64> = family.continuous().iter().map(|&i| st.y[i]).collect();
    let (col, diffs) = column_and_differences(&mut family, &x, w, &SWEEP)?;
    assert_limit("Jenkins ω = 0.9", &col, &diffs);
    Ok(())
}

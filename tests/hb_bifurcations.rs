//! Bifurcations along a harmonic-balance branch (Hill's multipliers) against
//! the shooting method.
//!
//! System: the Helmholtz–Duffing oscillator
//! `q̈ + 0.05 q̇ + q + 0.5 q² + 0.5 q³ = cos Ωt` (a single-well quadratic and
//! cubic spring). Its hardening primary resonance branch loses stability by
//! a period doubling near `Ω ≈ 0.94` and regains it near `Ω ≈ 0.99` (a real
//! multiplier through `−1`: the perturbation is driven parametrically by the
//! `2αq` stiffness modulation).
//!
//! Oracles, both independent of Hill's method:
//! * the period-doubling frequencies located by the shooting continuation of
//!   the same orbits (`periodic::OrbitFamily`, the monodromy of the
//!   variational equations integrated by Dopri5 at `rtol = 10⁻¹¹`, test
//!   function `det(Φ + I)`): HB + Hill must converge to them as `H` grows;
//! * Liouville's formula: `Π μ_k = det Φ = exp(∫₀ᵀ tr A dt) = e^{−cT}` for
//!   `A = [[0, 1], [−k(t), −c]]` — exact for any orbit, so a selection that
//!   takes one multiplier twice and loses another fails it (the `|Im λ|`
//!   sorting does so in the period-doubling window, where the exponents are
//!   `σ₁,₂ ± iΩ/2`).
//!
//! Neimark–Sacker: the forced van der Pol oscillator
//! `x'' − 0.1 (1 − x²) x' + x = 0.2 cos Ωt`, whose entrained periodic
//! response is stable only in a window around `Ω = 1` bounded by two torus
//! bifurcations (a complex pair of multipliers through the unit circle);
//! oracles: the shooting continuation of the same orbits, Liouville's formula
//! (`⟨x²⟩ = 1` exactly at a Neimark–Sacker point) and first-order averaging
//! (Guckenheimer & Holmes 1983, sec. 2.1) — see the comment before the tests.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use stickslip::continuation::{continue_branch, ContinuationSettings, StopReason};
use stickslip::hb::{
    Coefficient, CubicSpring, HarmonicBalance, HarmonicForcing, Harmonics, HbTest,
    LocalNonlinearity, NewtonSettings,
};
use stickslip::integrate::{Dopri5, Tolerances};
use stickslip::periodic::{shoot, Crossing, OrbitFamily, ParametricOde, ShootingOptions};
use stickslip::prelude::*;
use stickslip::system::{OdeJacobian, OdeSystem};
use stickslip::{Error, Result};

const C: f64 = 0.05;
const ALPHA: f64 = 0.5;
const BETA: f64 = 0.5;
const FORCE: f64 = 1.0;

/// `f = a u²`.
#[derive(Debug)]
struct Quadratic(f64);
impl LocalNonlinearity for Quadratic {
    fn force(&self, u: f64, _v: f64) -> (f64, f64, f64) {
        (self.0 * u * u, 2.0 * self.0 * u, 0.0)
    }
}

/// The same oscillator in the time domain, `p = Ω`, state `(q, q̇)`.
#[derive(Debug, Clone)]
struct HelmholtzDuffing {
    omega: f64,
}

impl OdeSystem for HelmholtzDuffing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let q = y[0];
        dy[0] = y[1];
        dy[1] = FORCE * (self.omega * t).cos() - C * y[1] - q - ALPHA * q * q - BETA * q * q * q;
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
}

impl OdeJacobian for HelmholtzDuffing {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        let q = y[0];
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -1.0 - 2.0 * ALPHA * q - 3.0 * BETA * q * q;
        jac[(1, 1)] = -C;
    }
}

impl ParametricOde for HelmholtzDuffing {
    fn parameter(&self) -> f64 {
        self.omega
    }
    fn set_parameter(&mut self, p: f64) -> Result<()> {
        if !(p.is_finite() && p > 0.0) {
            return Err(Error::InvalidParameter {
                name: "omega",
                value: p,
                reason: "must be positive",
            });
        }
        self.omega = p;
        Ok(())
    }
    fn parameter_derivative(&self, t: f64, _y: &[f64], dfdp: &mut [f64]) {
        dfdp[0] = 0.0;
        dfdp[1] = -FORCE * t * (self.omega * t).sin();
    }
    fn period_derivative(&self) -> f64 {
        -2.0 * PI / (self.omega * self.omega)
    }
}

fn hb(h: usize) -> Result<HarmonicBalance<Arctangent, Zero>> {
    let m = Matrices::diagonal(&[1.0], &[C], &[1.0])?;
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
    let forcing = HarmonicForcing::new().cosine(1, vec![FORCE])?;
    Ok(
        HarmonicBalance::new(sys, forcing, Harmonics::up_to(h)?, 4 * (2 * h + 1))?
            .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(BETA)?))?
            .with_nonlinearity(vec![(0, 1.0)], Box::new(Quadratic(ALPHA)))?
            .with_stability(true)
            .with_bifurcations(true),
    )
}

/// `(q(0), q̇(0))` of the HB solution `x` at `Ω`.
fn initial_state(hb: &HarmonicBalance<Arctangent, Zero>, x: &[f64], omega: f64) -> [f64; 2] {
    let (mut q, mut v) = (0.0, 0.0);
    for &c in hb.layout() {
        let Some(i) = hb.index(0, c) else { continue };
        match c {
            Coefficient::Mean | Coefficient::Cos(_) => q += x[i],
            Coefficient::Sin(h) => v += h as f64 * omega * x[i],
        }
    }
    [q, v]
}

/// The frequency response from Ω = 0.3 to 1.1 (through the resonance folds)
/// and its located period doublings.
fn hb_branch(
    h: usize,
) -> Result<(
    HarmonicBalance<Arctangent, Zero>,
    stickslip::continuation::Branch,
)> {
    let mut hb = hb(h)?;
    let w0 = 0.3;
    let x0 = hb.linear_guess(w0)?;
    let sol = hb.solve(&x0, w0, &NewtonSettings::default())?;
    let settings = ContinuationSettings::new((w0, 1.1), 0.05)?.max_points(400);
    let branch = hb.frequency_response(&sol.x, w0, &settings)?;
    assert_eq!(branch.stop, StopReason::ParameterBound);
    Ok((hb, branch))
}

fn period_doublings(
    hb: &HarmonicBalance<Arctangent, Zero>,
    branch: &stickslip::continuation::Branch,
) -> Vec<f64> {
    branch
        .special
        .iter()
        .filter(|s| hb.bifurcation_kind(s.kind) == Some(HbTest::PeriodDoubling))
        .map(|s| {
            assert!(s.located);
            s.p
        })
        .collect()
}

#[test]
fn period_doubling_by_hill_matches_shooting() -> Result<()> {
    // reference: shooting continuation from the HB orbit at Ω = 0.85 (upper branch)
    let (mut hb7, branch7) = hb_branch(7)?;
    let start = branch7
        .points
        .iter()
        .rev()
        .find(|pt| pt.p < 0.86 && pt.p > 0.7)
        .ok_or(Error::InvalidParameter {
            name: "start",
            value: 0.0,
            reason: "no point",
        })?;
    let sol = hb7.solve(&start.x, 0.85, &NewtonSettings::default())?;
    let y0 = initial_state(&hb7, &sol.x, 0.85);
    let mut fam = OrbitFamily::new(
        HelmholtzDuffing { omega: 0.85 },
        Dopri5::new(Tolerances::new(1e-11, 1e-13)?),
        1,
        0.0,
    )?;
    let settings = ContinuationSettings::new((0.85, 1.05), 0.02)?
        .step_bounds(1e-7, 0.05)?
        .tolerance(1e-9)?
        .step_tolerance(1e-7)?
        .max_points(200);
    let shooting = continue_branch(&mut fam, &y0, 0.85, &settings)?;
    let reference: Vec<f64> = shooting
        .special
        .iter()
        .filter(|s| Crossing::of(s.kind) == Some(Crossing::PeriodDoubling))
        .map(|s| s.p)
        .collect();
    assert_eq!(reference.len(), 2, "{:?}", shooting.special);
    assert_eq!(shooting.stop, StopReason::ParameterBound);
    // HB + Hill converges to the shooting locations as H grows
    let mut errors = Vec::new();
    for h in [3, 5, 7, 10, 14] {
        let (mut hb, branch) = hb_branch(h)?;
        let pd = period_doublings(&hb, &branch);
        assert_eq!(pd.len(), 2, "H = {h}: {:?}", branch.special);
        let err = pd
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("H = {h:2}: period doubling at Ω = {pd:?}, |Ω_HB − Ω_shooting| = {err:.2e}");
        errors.push(err);
        // no Neimark–Sacker (n = 1: μ₁μ₂ = e^{−cT} < 1 always)
        assert!(branch
            .special
            .iter()
            .all(|s| hb.bifurcation_kind(s.kind) != Some(HbTest::NeimarkSacker)));
        if h == 14 {
            // a multiplier at −1 there, classified from the multipliers alone
            let located: Vec<_> = branch
                .special
                .iter()
                .filter(|s| hb.bifurcation_kind(s.kind) == Some(HbTest::PeriodDoubling))
                .collect();
            for s in located {
                let mu = hb.floquet_multipliers(&s.x, s.p)?;
                let near = mu
                    .iter()
                    .map(|m| (m + 1.0).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(near < 1e-8, "nearest multiplier to −1: {near:e}");
                assert_eq!(
                    hb.bifurcation_at(&s.x, s.p, 1e-6)?,
                    Some(HbTest::PeriodDoubling)
                );
            }
            // unstable exactly between the two period doublings (upper branch)
            let pds: Vec<_> = branch
                .special
                .iter()
                .filter(|s| hb.bifurcation_kind(s.kind) == Some(HbTest::PeriodDoubling))
                .collect();
            let (a, b) = (pds[0].after, pds[1].after);
            assert!(b > a, "points inside the window");
            for pt in &branch.points[a + 1..=b] {
                assert_eq!(pt.stable, Some(false), "Ω = {}", pt.p);
            }
            assert_eq!(branch.points[a].stable, Some(true));
            assert_eq!(branch.points[b + 1].stable, Some(true));
        }
    }
    // measured: 2.0e-2, 2.4e-4, 2.0e-6, 9.4e-10, 1.3e-12
    assert!(errors[2] < 1e-5 && errors[4] < 1e-9, "{errors:?}");
    assert!(
        errors.windows(2).take(3).all(|w| w[1] < 0.1 * w[0]),
        "{errors:?}"
    );
    Ok(())
}

#[test]
fn hill_multipliers_satisfy_liouville_through_the_period_doubling() -> Result<()> {
    let (mut hb, branch) = hb_branch(10)?;
    let (mut worst, mut window): (f64, f64) = (0.0, 0.0);
    let mut negative = 0;
    for pt in &branch.points {
        let mu = hb.floquet_multipliers(&pt.x, pt.p)?;
        assert_eq!(mu.len(), 2);
        let det = mu[0] * mu[1];
        let exact = (-C * 2.0 * PI / pt.p).exp();
        let e = (det.re - exact).abs().max(det.im.abs()) / exact;
        worst = worst.max(e);
        if (0.9..1.0).contains(&pt.p) {
            window = window.max(e);
        }
        if mu.iter().all(|m| m.re < 0.0 && m.im.abs() < 1e-4) {
            negative += 1;
        }
    }
    println!(
        "relative error of det Φ = e^(−cT): {worst:.2e} on the branch, {window:.2e} for \
         0.9 < Ω < 1; {negative} points with two negative real multipliers"
    );
    assert!(
        negative >= 2,
        "the branch passes the period-doubling window"
    );
    // measured 3.1e-4 (at Ω = 0.35, truncation) and 8.9e-9 in the window; the
    // |Im λ| sorting gives μ₁² there instead of μ₁μ₂ (errors of several %)
    assert!(worst < 1e-3 && window < 1e-7, "{worst:e} {window:e}");
    Ok(())
}

#[test]
fn bifurcation_tests_absent_where_hill_does_not_apply() -> Result<()> {
    use stickslip::continuation::ContinuationProblem;
    // odd harmonics only: no bifurcation tests, the peak test stays Test(0)
    let m = Matrices::diagonal(&[1.0], &[C], &[1.0])?;
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
    let forcing = HarmonicForcing::new().cosine(1, vec![0.18])?;
    let hb = HarmonicBalance::new(sys, forcing, Harmonics::odd(5)?, 24)?
        .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(0.1)?))?
        .with_peak(0, 1)?
        .with_bifurcations(true);
    assert_eq!(hb.test_function_count(), 1);
    assert_eq!(
        hb.bifurcation_kind(stickslip::continuation::SpecialKind::Test(0)),
        Some(HbTest::Peak)
    );
    assert_eq!(
        hb.bifurcation_kind(stickslip::continuation::SpecialKind::Test(1)),
        None
    );
    // full set: peak, then period doubling, then Neimark–Sacker
    let mut full = hb_branch_problem()?;
    assert_eq!(full.test_function_count(), 3);
    assert_eq!(
        full.bifurcation_kind(stickslip::continuation::SpecialKind::Test(2)),
        Some(HbTest::NeimarkSacker)
    );
    // a non-finite point is an error, not a NaN test value
    let x = vec![f64::NAN; full.unknowns()];
    let mut out = [0.0; 3];
    assert!(full.test_functions(&x, 1.0, (&x, 0.0), &mut out).is_err());
    Ok(())
}

fn hb_branch_problem() -> Result<HarmonicBalance<Arctangent, Zero>> {
    hb(3)?.with_peak(0, 1)
}

// ---------------------------------------------------------------------------
// Neimark–Sacker: the forced van der Pol oscillator
// ---------------------------------------------------------------------------
//
// `x'' − μ(1 − x²) x' + x = F cos Ωt`, μ = 0.1, F = 0.2. Outside a window
// around Ω = 1 the forced (entrained) periodic response is unstable: the
// self-excited limit cycle survives and the attractor is a torus
// (quasi-periodic motion); inside the window the periodic response is
// stable. The window is bounded by two Neimark–Sacker (torus) bifurcations,
// where a complex pair of Floquet multipliers crosses the unit circle.
//
// Oracles, all independent of Hill's method:
// * the same orbits by shooting (`periodic::OrbitFamily`, monodromy of the
//   variational equations, Dopri5 at rtol = 1e-11, NS test function
//   `Π_{i<j}(μ_i μ_j − 1)`): the located NS frequencies and the multipliers
//   along the branch;
// * Liouville's formula, exact for any orbit of this 2-dimensional system:
//   `μ₁ μ₂ = det Φ = exp(∫₀ᵀ tr A dt) = exp(μ ∫₀ᵀ (1 − x²) dt)`, so at a
//   Neimark–Sacker point (`|μ₁| = |μ₂| = 1`, `μ₁ μ₂ = 1`) the orbit has
//   mean square `⟨x²⟩ = 1` exactly (Parseval on the HB coefficients, no
//   eigenvalue problem involved);
// * first-order averaging (Guckenheimer & Holmes, *Nonlinear Oscillations,
//   Dynamical Systems, and Bifurcations of Vector Fields*, 1983, sec. 2.1):
//   with `x = u cos Ωt + v sin Ωt`, `σ = (Ω² − 1)/(2Ω)`, `r² = u² + v²`,
//   `α = (μ/2)(1 − r²/4)`, the slow flow is `u' = α u − σ v`,
//   `v' = σ u + α v + F/(2Ω)`. Its equilibria (the periodic responses)
//   satisfy `(α² + σ²) r² = F²/(4Ω²)`; the trace of its Jacobian is
//   `μ (1 − r²/2)` and its determinant `α² + σ² − α μ r²/4`. A Hopf point
//   of the slow flow (trace 0, determinant > 0) is a Neimark–Sacker point
//   of the orbit: `r² = 2` and `(Ω² − 1)² = F²/2 − μ² Ω²/4`, i.e.
//   Ω ≈ 0.93084 and 1.06351 here. Averaging is exact only as μ, F → 0: its
//   error is O(μ²) in Ω (measured 1.8e-4 and 1.4e-4; checked to 1e-3).

const VDP_MU: f64 = 0.1;
const VDP_F: f64 = 0.2;

/// `f(u, u̇) = −μ (1 − u²) u̇` (left-hand side, with `K = 1`, `C = 0`).
#[derive(Debug)]
struct VanDerPolDamping(f64);
impl LocalNonlinearity for VanDerPolDamping {
    fn force(&self, u: f64, v: f64) -> (f64, f64, f64) {
        let mu = self.0;
        (
            -mu * (1.0 - u * u) * v,
            2.0 * mu * u * v,
            -mu * (1.0 - u * u),
        )
    }
}

/// The forced van der Pol oscillator in the time domain, `p = Ω`.
#[derive(Debug, Clone)]
struct ForcedVanDerPol {
    omega: f64,
}

impl OdeSystem for ForcedVanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let x = y[0];
        dy[0] = y[1];
        dy[1] = VDP_F * (self.omega * t).cos() + VDP_MU * (1.0 - x * x) * y[1] - x;
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
}

impl OdeJacobian for ForcedVanDerPol {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        let x = y[0];
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -2.0 * VDP_MU * x * y[1] - 1.0;
        jac[(1, 1)] = VDP_MU * (1.0 - x * x);
    }
}

impl ParametricOde for ForcedVanDerPol {
    fn parameter(&self) -> f64 {
        self.omega
    }
    fn set_parameter(&mut self, p: f64) -> Result<()> {
        if !(p.is_finite() && p > 0.0) {
            return Err(Error::InvalidParameter {
                name: "omega",
                value: p,
                reason: "must be positive",
            });
        }
        self.omega = p;
        Ok(())
    }
    fn parameter_derivative(&self, t: f64, _y: &[f64], dfdp: &mut [f64]) {
        dfdp[0] = 0.0;
        dfdp[1] = -VDP_F * t * (self.omega * t).sin();
    }
    fn period_derivative(&self) -> f64 {
        -2.0 * PI / (self.omega * self.omega)
    }
}

fn vdp_hb(h: usize) -> Result<HarmonicBalance<Arctangent, Zero>> {
    let m = Matrices::diagonal(&[1.0], &[0.0], &[1.0])?;
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
    let forcing = HarmonicForcing::new().cosine(1, vec![VDP_F])?;
    Ok(
        HarmonicBalance::new(sys, forcing, Harmonics::up_to(h)?, 4 * (2 * h + 1))?
            .with_nonlinearity(vec![(0, 1.0)], Box::new(VanDerPolDamping(VDP_MU)))?
            .with_stability(true)
            .with_bifurcations(true),
    )
}

/// The van der Pol frequency response over Ω ∈ [0.8, 1.2] at `H = h`.
fn vdp_branch(
    h: usize,
) -> Result<(
    HarmonicBalance<Arctangent, Zero>,
    stickslip::continuation::Branch,
)> {
    let mut hb = vdp_hb(h)?;
    let w0 = 0.8;
    let x0 = hb.linear_guess(w0)?;
    let sol = hb.solve(&x0, w0, &NewtonSettings::default())?;
    let settings = ContinuationSettings::new((w0, 1.2), 0.02)?.max_points(400);
    let branch = hb.frequency_response(&sol.x, w0, &settings)?;
    assert_eq!(branch.stop, StopReason::ParameterBound);
    Ok((hb, branch))
}

/// `⟨x²⟩ = Q0² + ½ Σ_h |Q_h|²` of the HB solution (Parseval).
fn mean_square(hb: &HarmonicBalance<Arctangent, Zero>, x: &[f64]) -> f64 {
    hb.harmonics()
        .list()
        .iter()
        .map(|&h| {
            let a = hb.amplitude(x, 0, h);
            if h == 0 {
                a * a
            } else {
                0.5 * a * a
            }
        })
        .sum()
}

/// The two NS frequencies of first-order averaging (see the comment above).
fn vdp_averaging() -> [f64; 2] {
    // (Ω² − 1)² = F²/2 − μ² Ω²/4: fixed point in Ω² on each side of 1
    let solve = |sign: f64| {
        let mut w2: f64 = 1.0;
        for _ in 0..100 {
            let rhs = VDP_F * VDP_F / 2.0 - VDP_MU * VDP_MU * w2 / 4.0;
            w2 = 1.0 + sign * rhs.sqrt();
        }
        w2.sqrt()
    };
    [solve(-1.0), solve(1.0)]
}

fn neimark_sackers(
    hb: &HarmonicBalance<Arctangent, Zero>,
    branch: &stickslip::continuation::Branch,
) -> Vec<(f64, Vec<f64>)> {
    branch
        .special
        .iter()
        .filter(|s| hb.bifurcation_kind(s.kind) == Some(HbTest::NeimarkSacker))
        .map(|s| {
            assert!(s.located);
            (s.p, s.x.clone())
        })
        .collect()
}

#[test]
fn neimark_sacker_by_hill_matches_shooting_on_the_forced_van_der_pol() -> Result<()> {
    // reference: shooting continuation from the HB orbit at Ω = 0.8
    let (mut hb15, branch15) = vdp_branch(15)?;
    let sol = hb15.solve(&branch15.points[0].x, 0.8, &NewtonSettings::default())?;
    let y0 = initial_state(&hb15, &sol.x, 0.8);
    let mut fam = OrbitFamily::new(
        ForcedVanDerPol { omega: 0.8 },
        Dopri5::new(Tolerances::new(1e-11, 1e-13)?),
        1,
        0.0,
    )?;
    let settings = ContinuationSettings::new((0.8, 1.2), 0.02)?
        .step_bounds(1e-7, 0.05)?
        .tolerance(1e-9)?
        .step_tolerance(1e-7)?
        .max_points(2000);
    let shooting = continue_branch(&mut fam, &y0, 0.8, &settings)?;
    println!(
        "shooting: {} points, stop {:?}, last Ω {}",
        shooting.points.len(),
        shooting.stop,
        shooting.points.last().map_or(f64::NAN, |p| p.p)
    );
    assert_eq!(shooting.stop, StopReason::ParameterBound);
    let mut reference = Vec::new();
    for s in &shooting.special {
        if Crossing::of(s.kind) != Some(Crossing::NeimarkSacker) {
            continue;
        }
        // a complex pair on the unit circle (not a neutral saddle)
        let fl = fam.floquet(&s.x, s.p)?;
        let m = fl.multipliers[0];
        assert!(
            (m.norm() - 1.0).abs() < 1e-6 && m.im.abs() > 1e-3,
            "shooting NS at Ω = {}: {:?}",
            s.p,
            fl.multipliers
        );
        reference.push(s.p);
    }
    assert_eq!(reference.len(), 2, "{:?}", shooting.special);
    let avg = vdp_averaging();
    println!("shooting NS at Ω = {reference:?}; first-order averaging {avg:?}");
    // averaging is first order: an O(μ²) error in Ω (measured 1.8e-4, 1.4e-4)
    for (a, b) in reference.iter().zip(&avg) {
        assert!((a - b).abs() < 1e-3, "shooting {a} vs averaging {b}");
    }
    // stable exactly inside the window (shooting)
    for pt in &shooting.points {
        if pt.p < reference[0] - 1e-3 || pt.p > reference[1] + 1e-3 {
            assert_eq!(pt.stable, Some(false), "shooting, Ω = {}", pt.p);
        } else if pt.p > reference[0] + 1e-3 && pt.p < reference[1] - 1e-3 {
            assert_eq!(pt.stable, Some(true), "shooting, Ω = {}", pt.p);
        }
    }
    // HB + Hill: two NS points, converging to shooting's as H grows
    let mut errors = Vec::new();
    for h in [3, 5, 7, 10, 15] {
        let (mut hb, branch) = vdp_branch(h)?;
        let ns = neimark_sackers(&hb, &branch);
        assert_eq!(ns.len(), 2, "H = {h}: {:?}", branch.special);
        let err = ns
            .iter()
            .zip(&reference)
            .map(|((a, _), b)| (a - b).abs())
            .fold(0.0, f64::max);
        // Liouville: ⟨x²⟩ = 1 at the located points (up to truncation)
        let ms: Vec<f64> = ns.iter().map(|(_, x)| mean_square(&hb, x) - 1.0).collect();
        println!(
            "H = {h:2}: NS at Ω = {:?}, |Ω_HB − Ω_shooting| = {err:.2e}, ⟨x²⟩ − 1 = {ms:?}",
            ns.iter().map(|(w, _)| *w).collect::<Vec<_>>()
        );
        errors.push(err);
        // no period doubling on this branch; no fold (single-valued curve)
        assert!(branch.special.iter().all(|s| !matches!(
            hb.bifurcation_kind(s.kind),
            Some(HbTest::PeriodDoubling) | Some(HbTest::Fold)
        )));
        for (w, x) in &ns {
            // classified from Hill's multipliers alone: a complex pair
            assert_eq!(
                hb.bifurcation_at(x, *w, 1e-6)?,
                Some(HbTest::NeimarkSacker),
                "H = {h}, Ω = {w}"
            );
            if h >= 10 {
                let mu = hb.floquet_multipliers(x, *w)?;
                assert!(
                    mu.iter()
                        .all(|m| (m.norm() - 1.0).abs() < 1e-8 && m.im.abs() > 1e-2),
                    "H = {h}, Ω = {w}: {mu:?}"
                );
            }
        }
        if h == 15 {
            for m in &ms {
                assert!(m.abs() < 1e-8, "⟨x²⟩ − 1 = {m:e}");
            }
            // Hill stability: unstable outside, stable inside the window
            let (a, b) = (ns[0].0, ns[1].0);
            for pt in &branch.points {
                if pt.p < a - 1e-6 || pt.p > b + 1e-6 {
                    assert_eq!(pt.stable, Some(false), "Hill, Ω = {}", pt.p);
                } else if pt.p > a + 1e-6 && pt.p < b - 1e-6 {
                    assert_eq!(pt.stable, Some(true), "Hill, Ω = {}", pt.p);
                }
            }
        }
    }
    // measured: 1.7e-8 (H = 3), then 6.4e-13 … 6.9e-13 (H = 5 … 15), the
    // precision of the shooting reference (μ = 0.1: a nearly harmonic orbit)
    assert!(
        errors[0] < 1e-6 && errors[0] > 10.0 * errors[1],
        "{errors:?}"
    );
    assert!(errors[1..].iter().all(|e| *e < 1e-11), "{errors:?}");
    Ok(())
}

#[test]
fn hill_multipliers_equal_shooting_along_the_van_der_pol_branch() -> Result<()> {
    // Hill (H = 15) and the monodromy of the shot orbit at points on both
    // sides of both NS points: the same multipliers, and Liouville's
    // μ₁μ₂ = exp(μ ∫(1 − x²) dt) for both
    let (mut hb, branch) = vdp_branch(15)?;
    let mut worst: f64 = 0.0;
    for target in [0.85, 0.92, 0.95, 1.0, 1.05, 1.08, 1.15] {
        let pt = branch
            .points
            .iter()
            .min_by(|a, b| (a.p - target).abs().total_cmp(&(b.p - target).abs()))
            .ok_or(Error::InvalidParameter {
                name: "target",
                value: target,
                reason: "empty branch",
            })?;
        // the orbit at the target, from the nearest branch point
        let w = target;
        let x = hb
            .solve(&pt.x, w, &NewtonSettings::default().tolerance(1e-12)?)?
            .x;
        let y0 = initial_state(&hb, &x, w);
        let orbit = shoot(
            &ForcedVanDerPol { omega: w },
            &mut Dopri5::new(Tolerances::new(1e-12, 1e-14)?),
            &y0,
            &ShootingOptions::new().tolerance(1e-11)?,
        )
        .map_err(|f| f.error)?;
        assert!(
            (orbit.y0[0] - y0[0]).abs() < 1e-7 && (orbit.y0[1] - y0[1]).abs() < 1e-7,
            "Ω = {w}: shooting {:?} vs HB {y0:?}",
            orbit.y0
        );
        let hill = hb.floquet_multipliers(&x, w)?;
        let shot = &orbit.floquet.multipliers;
        let near = |a: &[Complex<f64>], b: &[Complex<f64>]| {
            a.iter()
                .map(|p| {
                    b.iter()
                        .map(|q| (p - q).norm())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        };
        let d = near(&hill, shot).max(near(shot, &hill));
        let liouville = (VDP_MU * (1.0 - mean_square(&hb, &x)) * 2.0 * PI / w).exp();
        let det = hill[0] * hill[1];
        println!(
            "Ω = {w:.4}: Hill {hill:?}, shooting {shot:?}, distance {d:.1e}, \
             det {:.8} vs Liouville {liouville:.8}",
            det.re
        );
        assert_eq!(
            orbit.floquet.is_stable(),
            hb.is_stable(&x, w)?,
            "Ω = {w}: stability"
        );
        assert!((det.re - liouville).abs() < 1e-8 && det.im.abs() < 1e-8);
        worst = worst.max(d);
    }
    assert!(worst < 1e-7, "{worst:e}");
    Ok(())
}

//! Hill's method (harmonic balance) against shooting (time domain): the
//! Floquet exponents `σ` of a periodic orbit found by HB map to multipliers
//! `μ = exp(σT)`, `T = 2π/Ω`, which must be the eigenvalues of the monodromy
//! matrix of the same orbit found by shooting with the variational equations
//! (`periodic::shoot`), up to the HB truncation error, measured as `H` grows.
//!
//! Two independent computations of the same quantity: Hill's quadratic
//! eigenvalue problem of the HB Jacobian (frequency domain, Krack & Gross,
//! *Harmonic Balance for Nonlinear Vibration Problems*, 2019, sec. 3.6) and the
//! monodromy `∂y(T)/∂y(0)` integrated along the orbit (Floquet theory). The
//! mapping `exp(σT)` removes the `ikΩ` ambiguity of the exponents.
//!
//! * Duffing `q̈ + 0.05 q̇ + q + 0.1 q³ = 0.18 cos Ωt` (NLvib's example 01):
//!   below resonance (Ω = 0.8, stable), on the upper and lower stable branches
//!   and on the unstable middle branch between the folds (Ω ≈ 1.2).
//! * A 6-blade cyclic ring with smooth (arctangent-regularised Stribeck)
//!   friction contacts between neighbours, driven by the 1-ND pulse wave of
//!   eq. 13 (`Chain::cyclic`, the full 6-blade HB with
//!   `HarmonicForcing::half_sine_pulses`).

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use stickslip::continuation::ContinuationSettings;
use stickslip::hb::{
    Coefficient, CubicSpring, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings,
};
use stickslip::integrate::{Dopri5, Tolerances};
use stickslip::periodic::{shoot, ShootingOptions};
use stickslip::prelude::*;
use stickslip::system::{ChainParams, OdeJacobian, OdeSystem};
use stickslip::Result;

/// `q̈ + c q̇ + q + κ q³ = F cos Ωt`, state `(q, q̇)`.
#[derive(Debug, Clone)]
struct Duffing {
    omega: f64,
}

const C: f64 = 0.05;
const KAPPA: f64 = 0.1;
const FORCE: f64 = 0.18;

impl OdeSystem for Duffing {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = FORCE * (self.omega * t).cos() - C * y[1] - y[0] - KAPPA * y[0].powi(3);
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
}

impl OdeJacobian for Duffing {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -1.0 - 3.0 * KAPPA * y[0] * y[0];
        jac[(1, 1)] = -C;
    }
}

fn dopri(rtol: f64) -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(rtol, rtol * 1e-2)?))
}

fn duffing_hb(h: usize) -> Result<HarmonicBalance<Arctangent, Zero>> {
    let m = Matrices::diagonal(&[1.0], &[C], &[1.0])?;
    let sys: MechanicalSystem<Arctangent, Zero> = MechanicalSystem::new(m, vec![], Zero)?;
    let forcing = HarmonicForcing::new().cosine(1, vec![FORCE])?;
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(h)?, 4 * (2 * h + 1))?
        .with_nonlinearity(vec![(0, 1.0)], Box::new(CubicSpring::new(KAPPA)?))
}

/// `q(t)`, `q̇(t)` of dof `dof` from the HB coefficients.
fn state_at<L: FrictionLaw, E: Excitation>(
    hb: &HarmonicBalance<L, E>,
    x: &[f64],
    dof: usize,
    omega: f64,
    t: f64,
) -> (f64, f64) {
    let (mut q, mut v) = (0.0, 0.0);
    for &c in hb.layout() {
        let Some(i) = hb.index(dof, c) else { continue };
        match c {
            Coefficient::Mean => q += x[i],
            Coefficient::Cos(h) => {
                let w = h as f64 * omega;
                q += x[i] * (w * t).cos();
                v -= w * x[i] * (w * t).sin();
            }
            Coefficient::Sin(h) => {
                let w = h as f64 * omega;
                q += x[i] * (w * t).sin();
                v += w * x[i] * (w * t).cos();
            }
        }
    }
    (q, v)
}

/// Largest distance from each Hill multiplier `exp(σT)` to the nearest
/// monodromy eigenvalue (and the other way round).
fn multiplier_distance(sigma: &[Complex<f64>], t: f64, mu: &[Complex<f64>]) -> f64 {
    let hill: Vec<Complex<f64>> = sigma.iter().map(|s| (s * t).exp()).collect();
    let near = |a: &[Complex<f64>], b: &[Complex<f64>]| {
        a.iter()
            .map(|p| {
                b.iter()
                    .map(|q| (p - q).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    near(&hill, mu).max(near(mu, &hill))
}

/// The Duffing orbits: `(Ω, stable, X at H = 31)` on the branch, from a
/// continuation at H = 31 (converged to round-off for these amplitudes):
/// one point near each target `Ω` on the wanted side of the folds.
fn duffing_orbits() -> Result<Vec<(f64, bool, Vec<f64>)>> {
    let mut hb = duffing_hb(31)?.with_stability(true);
    let settings = ContinuationSettings::new((0.5, 1.6), 0.05)?.tolerance(1e-12)?;
    let x0 = hb.linear_guess(0.5)?;
    let branch = hb.frequency_response(&x0, 0.5, &settings)?;
    // (target Ω, wanted stability, which occurrence along the branch: the
    // branch passes Ω ≈ 1.2 three times — lower stable after the second fold)
    let targets = [
        (0.8, true, 0),
        (1.2, true, 0),
        (1.2, false, 1),
        (1.2, true, 2),
    ];
    let mut out = Vec::new();
    for (w, stable, k) in targets {
        // crossings of Ω = w along the branch, in order
        let mut seen = 0;
        let mut found = None;
        for pair in branch.points.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if (a.p - w) * (b.p - w) <= 0.0 {
                if seen == k {
                    found = Some(a);
                    break;
                }
                seen += 1;
            }
        }
        let p = found.expect("the branch crosses the target frequency");
        assert_eq!(p.stable, Some(stable), "stability at Ω = {}", p.p);
        out.push((p.p, stable, p.x.clone()));
    }
    Ok(out)
}

#[test]
fn hill_multipliers_equal_shooting_monodromy_on_the_duffing_branch() -> Result<()> {
    let orbits = duffing_orbits()?;
    for (omega, stable, x) in orbits {
        let t = 2.0 * PI / omega;
        // the branch point, polished at its Ω (H = 31)
        let mut reference = duffing_hb(31)?;
        let x = reference
            .solve(&x, omega, &NewtonSettings::default().tolerance(1e-12)?)?
            .x;
        // the same orbit by shooting, from the HB state at t = 0
        let (q0, v0) = state_at(&reference, &x, 0, omega, 0.0);
        let sys = Duffing { omega };
        let orbit = shoot(
            &sys,
            &mut dopri(1e-12)?,
            &[q0, v0],
            &ShootingOptions::new().tolerance(1e-11)?,
        )
        .map_err(|f| f.error)?;
        // HB at H = 31 and shooting: the same orbit (independent methods)
        assert!(
            (orbit.y0[0] - q0).abs() < 1e-8 && (orbit.y0[1] - v0).abs() < 1e-8,
            "Ω = {omega}: shooting {:?} vs HB ({q0}, {v0})",
            orbit.y0
        );
        let mu = &orbit.floquet.multipliers;
        assert_eq!(orbit.floquet.is_stable(), stable, "Ω = {omega}: {mu:?}");
        // Hill at growing H, each at its own converged HB orbit
        let mut errors = Vec::new();
        for h in [3, 5, 7, 15] {
            let mut hb = duffing_hb(h)?;
            let mut xh = vec![0.0; hb.unknowns()];
            for &c in hb.layout().to_vec().iter() {
                if let (Some(i), Some(j)) = (hb.index(0, c), reference.index(0, c)) {
                    xh[i] = x[j];
                }
            }
            let xh = hb
                .solve(&xh, omega, &NewtonSettings::default().tolerance(1e-12)?)?
                .x;
            let sigma = hb.floquet_exponents(&xh, omega)?;
            assert_eq!(sigma.len(), 2);
            let d = multiplier_distance(&sigma, t, mu);
            println!("Duffing Ω = {omega:.6} (stable {stable}), H = {h:2}: |exp(σT) − μ| = {d:.2e}, μ = {mu:?}");
            errors.push(d);
        }
        // the truncation error falls with H (spectrally: 5e-6, 3e-9, 1e-12 at
        // H = 3, 5, 7 on the upper branches); at H = 15 the two methods agree
        // to the integration error (measured ≤ 7.5e-13)
        assert!(errors[3] < 1e-10, "Ω = {omega}: {errors:?}");
        assert!(errors[3] < errors[0], "Ω = {omega}: {errors:?}");
        // and the Hill verdict is the shooting verdict at every H ≥ 5
        for h in [5, 7] {
            let mut hb = duffing_hb(h)?;
            let mut xh = vec![0.0; hb.unknowns()];
            for &c in hb.layout().to_vec().iter() {
                if let (Some(i), Some(j)) = (hb.index(0, c), reference.index(0, c)) {
                    xh[i] = x[j];
                }
            }
            let xh = hb.solve(&xh, omega, &NewtonSettings::default())?.x;
            assert_eq!(hb.is_stable(&xh, omega)?, stable, "H = {h}, Ω = {omega}");
        }
    }
    Ok(())
}

#[test]
fn hill_multipliers_equal_shooting_monodromy_on_a_friction_ring() -> Result<()> {
    let blades = 6;
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let omega = 0.8;
    let amplitude = 0.5;
    let wave = RampedHalfSine::running_wave(amplitude, 0.0, omega, blades, 1)?;
    let params = ChainParams {
        damping: 0.05,
        normal_load: 0.3,
        coupling: 0.1,
    };
    let chain = Chain::cyclic(blades, law, wave, params)?;
    let t = 2.0 * PI / omega;
    let step = 2.0 * PI / blades as f64;
    // time of the Poincaré section: off the pulse edges
    let t0 = 0.3;
    let mut results = Vec::new();
    let mut reference_mu: Option<Vec<Complex<f64>>> = None;
    for h in [4, 8, 16, 32] {
        let forcing = HarmonicForcing::half_sine_pulses(vec![amplitude; blades], step, h)?;
        let nt = 16 * (2 * h + 1).next_power_of_two();
        let mut hb =
            HarmonicBalance::new(chain.to_mechanical()?, forcing, Harmonics::up_to(h)?, nt)?;
        let x0 = hb.linear_guess(omega)?;
        let x = hb
            .solve(&x0, omega, &NewtonSettings::default().max_iterations(200))?
            .x;
        let sigma = hb.floquet_exponents(&x, omega)?;
        assert_eq!(sigma.len(), 2 * blades);
        if reference_mu.is_none() {
            // the shooting orbit from the HB state at t0 (interleaved x_i, ẋ_i)
            let mut y = vec![0.0; 2 * blades];
            for i in 0..blades {
                let (q, v) = state_at(&hb, &x, i, omega, t0);
                y[2 * i] = q;
                y[2 * i + 1] = v;
            }
            let opts = ShootingOptions::new().tolerance(1e-10)?.start_time(t0)?;
            let orbit = shoot(&chain, &mut dopri(1e-11)?, &y, &opts).map_err(|f| f.error)?;
            assert!(orbit.floquet.is_stable());
            reference_mu = Some(orbit.floquet.multipliers.clone());
        }
        let mu = reference_mu.as_ref().expect("set above");
        let d = multiplier_distance(&sigma, t, mu);
        println!("6-blade ring, H = {h:2}, N_t = {nt}: |exp(σT) − μ| = {d:.2e}");
        results.push(d);
    }
    println!("monodromy eigenvalues {:?}", reference_mu);
    // the error falls as H grows (the forcing's and the response's tails
    // decay algebraically: the pulses have kinks): measured 1.6e-2, 2.9e-3,
    // 2.6e-4, 1.0e-4 at H = 4, 8, 16, 32
    for w in results.windows(2) {
        assert!(w[1] < w[0], "{results:?}");
    }
    assert!(results[3] < 1e-3, "{results:?}");
    Ok(())
}

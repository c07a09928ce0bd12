//! Newton–Picard shooting (`periodic::shoot_newton_picard`: Newton on the
//! dominant subspace of the monodromy, Picard on its complement, subspace
//! iteration on the products; Lust, Roose, Spence & Champneys, SIAM J. Sci.
//! Comput. 19 (1998) 1188–1209) against independent oracles:
//!
//! * the damped linear oscillator: the steady amplitude `1/(1 − Ω² + 2iζΩ)`
//!   and the multipliers `exp((−ζ ± i√(1−ζ²)) T)` (closed form);
//! * the unstable middle branch of the Duffing oscillator of the issue, with
//!   two strongly damped linear oscillators beside it (6 states), started as a
//!   pure Picard iteration (empty basis): the orbit and the unstable
//!   multiplier of the full-monodromy shooting (`periodic::shoot`), and
//!   Liouville's `μ₁ μ₂ = exp(−cT)` for the Duffing pair;
//! * a multiplier that crosses `ρ` during the iteration (a cubic-damped scalar
//!   equation started at a large amplitude): the basis is enlarged, and the
//!   Ritz value is the exact scalar multiplier `exp(∫ ∂f/∂y dt)` (the scalar
//!   variational equation, integrated as a quadrature);
//! * the 6-blade LuGre chain (RODAS4 tangents): orbit and dominant multipliers
//!   of the full-monodromy shooting;
//! * bad input and no convergence: errors with the residual history.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix};
use stickslip::integrate::{solve, Dopri5, Output, Rodas4, SolveOptions, Tolerances};
use stickslip::periodic::{
    shoot, shoot_newton_picard, NewtonPicardOptions, Rodas4Variational, ShootingOptions,
};
use stickslip::prelude::*;
use stickslip::system::{OdeJacobian, OdeSystem};
use stickslip::{Error, Result};

mod common;
use common::{duffing, Duffing};

fn dopri(rtol: f64) -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(rtol, rtol * 1e-2)?))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn linear_oscillator_closed_form() -> Result<()> {
    let (zeta, omega) = (0.1, 1.3);
    let sys = Duffing {
        c: 2.0 * zeta,
        kappa: 0.0,
        force: 1.0,
        omega,
    };
    let t = 2.0 * PI / omega;
    let wd = (1.0 - zeta * zeta).sqrt();
    let exact = [
        Complex::new(-zeta * t, wd * t).exp(),
        Complex::new(-zeta * t, -wd * t).exp(),
    ];
    // |μ| = exp(−ζT) = 0.617 > ρ = 0.5: both in the basis, Newton on the whole space
    assert!(exact[0].norm() > 0.5);
    let x = Complex::new(1.0, 0.0) / Complex::new(1.0 - omega * omega, 2.0 * zeta * omega);
    let shooting = ShootingOptions::new().tolerance(1e-11)?;
    let orbit = shoot_newton_picard(
        &sys,
        &mut dopri(1e-12)?,
        &[0.0, 0.0],
        &shooting,
        &NewtonPicardOptions::new().ritz_tolerance(1e-10)?,
    )?;
    // x(t) = Re(X e^{iΩt}): x(0) = Re X, x'(0) = −Ω Im X
    assert!((orbit.y0[0] - x.re).abs() < 1e-9, "{}", orbit.y0[0] - x.re);
    assert!((orbit.y0[1] + omega * x.im).abs() < 1e-9);
    assert_eq!(orbit.dominant, 2);
    for ex in exact {
        let d = orbit
            .multipliers
            .iter()
            .map(|m| (m - ex).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-10, "multiplier {ex} missed by {d:e}");
    }
    // a linear system, p = n: one Newton step (and the check of its residual)
    assert!(orbit.iterations <= 2, "{orbit:?}");
    // ρ above |μ|: a pure Picard iteration (p = 0), converging at the rate |μ|
    let picard = shoot_newton_picard(
        &sys,
        &mut dopri(1e-12)?,
        &[0.0, 0.0],
        &shooting.clone().max_iterations(100),
        &NewtonPicardOptions::new()
            .threshold(0.7)?
            .initial_basis(0)?,
    )?;
    assert!((picard.y0[0] - x.re).abs() < 1e-9);
    assert!((picard.y0[1] + omega * x.im).abs() < 1e-9);
    assert!(picard.basis_sizes.iter().all(|&p| p == 0), "{picard:?}");
    assert_eq!(picard.dominant, 0);
    // linear convergence at |μ| = 0.617 per period: 1 → 1e-11 in ≥ 40 steps,
    // and every step costs two products (M δ_q and the trial)
    assert!(picard.iterations >= 40, "{}", picard.iterations);
    assert_eq!(picard.newton_products, 1 + 2 * picard.iterations);
    Ok(())
}

/// The Duffing oscillator (states 0, 1) beside `extra` damped linear
/// oscillators `x″ + 2ζx′ + x = a cos Ωt`, uncoupled: the monodromy is block
/// diagonal, the linear blocks' multipliers `exp((−ζ ± i√(1−ζ²)) T)`.
struct DuffingPlus {
    duffing: Duffing,
    zeta: f64,
    amplitude: f64,
    extra: usize,
}

impl OdeSystem for DuffingPlus {
    fn dim(&self) -> usize {
        2 + 2 * self.extra
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.duffing.rhs(t, &y[..2], &mut dy[..2]);
        let f = self.amplitude * (self.duffing.omega * t).cos();
        for i in 0..self.extra {
            let (x, v) = (y[2 + 2 * i], y[3 + 2 * i]);
            dy[2 + 2 * i] = v;
            dy[3 + 2 * i] = f - 2.0 * self.zeta * v - x;
        }
    }
    fn period(&self) -> Option<f64> {
        self.duffing.period()
    }
}

impl OdeJacobian for DuffingPlus {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac.fill(0.0);
        let mut d = DMatrix::zeros(2, 2);
        self.duffing.jacobian(t, &y[..2], &mut d);
        jac.view_mut((0, 0), (2, 2)).copy_from(&d);
        for i in 0..self.extra {
            let k = 2 + 2 * i;
            jac[(k, k + 1)] = 1.0;
            jac[(k + 1, k)] = -1.0;
            jac[(k + 1, k + 1)] = -2.0 * self.zeta;
        }
    }
}

/// First-harmonic balance of `q̈ + c q̇ + q + κ q³ = F cos Ωt` (one term,
/// `q ≈ a cos Ωt + b sin Ωt`, amplitude `A`): `A²[(1 − Ω² + ¾κA²)² + (cΩ)²] = F²`.
/// The middle root in `A²` between the low branch and `1 − Ω² + ¾κA² = 0`,
/// and the state `(a, Ω b)` at `t = 0`.
fn duffing_middle_guess(d: &Duffing) -> [f64; 2] {
    let w = d.omega;
    let g = |u: f64| {
        let k = 1.0 - w * w + 0.75 * d.kappa * u;
        u * (k * k + (d.c * w).powi(2)) - d.force * d.force
    };
    // g > 0 between the low and middle roots, < 0 at the backbone k = 0
    let (mut lo, mut hi) = (4.0, (w * w - 1.0) / (0.75 * d.kappa));
    assert!(g(lo) > 0.0 && g(hi) < 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let k = 1.0 - w * w + 0.75 * d.kappa * lo;
    let den = k * k + (d.c * w).powi(2);
    [d.force * k / den, w * d.force * d.c * w / den]
}

#[test]
fn unstable_duffing_orbit_from_a_pure_picard_start() -> Result<()> {
    let omega = 1.2;
    let sys = DuffingPlus {
        duffing: duffing(omega),
        zeta: 0.5,
        amplitude: 0.3,
        extra: 2,
    };
    let t = 2.0 * PI / omega;
    let hb = duffing_middle_guess(&sys.duffing);
    let mut guess = vec![0.0; sys.dim()];
    guess[..2].copy_from_slice(&hb);
    let opts = ShootingOptions::new().tolerance(1e-11)?;
    let full = shoot(&sys, &mut dopri(1e-12)?, &guess, &opts)?;
    let mu_full = full.floquet.multipliers[0];
    // the middle branch: a real multiplier above 1 (the independent premise)
    assert!(mu_full.re > 1.0 && mu_full.im == 0.0, "{mu_full}");
    // Liouville on the Duffing block: μ₁ μ₂ = exp(−cT); the linear blocks
    // have |μ| = exp(−ζT) = 0.073 < ρ
    let lin = (-sys.zeta * t).exp();
    assert!(lin < 0.5);
    let np = shoot_newton_picard(
        &sys,
        &mut dopri(1e-12)?,
        &guess,
        &opts,
        &NewtonPicardOptions::new()
            .initial_basis(0)?
            .ritz_tolerance(1e-10)?,
    )?;
    eprintln!(
        "Duffing middle: Newton-Picard {} steps, bases {:?}, Picard rates {:?}, products {} (+{} for the Ritz values), multipliers {:?}, full {:?}",
        np.iterations,
        np.basis_sizes,
        np.picard_rates,
        np.newton_products,
        np.products - np.newton_products,
        np.multipliers,
        full.floquet.multipliers
    );
    assert_eq!(np.basis_sizes[0], 0);
    assert!(np.basis_sizes.iter().any(|&p| p >= 1));
    let dy = max_diff(&np.y0, &full.y0);
    assert!(dy < 1e-9, "orbits differ by {dy:e}");
    assert!(np.dominant >= 1);
    assert!(
        (np.multipliers[0] - mu_full).norm() < 1e-8 * mu_full.norm(),
        "{} vs {mu_full}",
        np.multipliers[0]
    );
    // every dominant Ritz value is a multiplier of the full monodromy, and the
    // Duffing pair (if both are in) obeys Liouville
    for m in &np.multipliers[..np.dominant] {
        let d = full
            .floquet
            .multipliers
            .iter()
            .map(|e| (m - e).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-8, "Ritz value {m} is {d:e} from the multipliers");
    }
    let mu2 = (-sys.duffing.c * t).exp() / mu_full.re;
    if np.dominant >= 2 {
        assert!((np.multipliers[1].re - mu2).abs() < 1e-8);
    } else {
        assert!(
            mu2 <= 0.5,
            "Liouville's second multiplier {mu2} lies outside ρ"
        );
    }
    Ok(())
}

/// `y′ = −a y − b y³ + f cos Ωt` (the multiplier `exp(∫(−a − 3b y²) dt)`
/// falls with the amplitude) beside one damped linear oscillator.
struct CubicDamped {
    a: f64,
    b: f64,
    f: f64,
    omega: f64,
    zeta: f64,
}

impl OdeSystem for CubicDamped {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let c = (self.omega * t).cos();
        dy[0] = -self.a * y[0] - self.b * y[0].powi(3) + self.f * c;
        dy[1] = y[2];
        dy[2] = c - 2.0 * self.zeta * y[2] - y[1];
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * PI / self.omega)
    }
}

impl OdeJacobian for CubicDamped {
    fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        jac.fill(0.0);
        jac[(0, 0)] = -self.a - 3.0 * self.b * y[0] * y[0];
        jac[(1, 2)] = 1.0;
        jac[(2, 1)] = -1.0;
        jac[(2, 2)] = -2.0 * self.zeta;
    }
}

/// The scalar multiplier `exp(∫₀ᵀ (−a − 3b y²) dt)` along the trajectory
/// from `y(0) = y0`: the scalar variational equation solved exactly, its
/// exponent integrated as a quadrature state beside `y` (Dopri5, no tangent
/// solve of the code under test).
fn scalar_multiplier(sys: &CubicDamped, y0: f64) -> Result<f64> {
    struct Quad<'a>(&'a CubicDamped);
    impl OdeSystem for Quad<'_> {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            let s = self.0;
            dy[0] = -s.a * y[0] - s.b * y[0].powi(3) + s.f * (s.omega * t).cos();
            dy[1] = -s.a - 3.0 * s.b * y[0] * y[0];
        }
    }
    let traj = solve(
        &Quad(sys),
        &mut dopri(1e-12)?,
        &[y0, 0.0],
        (0.0, 2.0 * PI / sys.omega),
        &SolveOptions::new(Output::Final),
    )?;
    let z = traj.last_state().ok_or(Error::NonFinite { t: 0.0 })?;
    Ok(z[1].exp())
}

#[test]
fn multiplier_crossing_rho_enlarges_the_basis() -> Result<()> {
    let sys = CubicDamped {
        a: 0.02,
        b: 1.0,
        f: 0.2,
        omega: 1.0,
        zeta: 0.4,
    };
    let rho = 0.3;
    let guess = [4.0, 0.0, 0.0];
    // at the guess the scalar multiplier is far inside ρ; the linear block's
    // |μ| = exp(−2πζ) = 0.081 stays inside throughout
    let mu_guess = scalar_multiplier(&sys, guess[0])?;
    assert!(mu_guess < 0.1 * rho, "{mu_guess}");
    assert!((-2.0 * PI * sys.zeta).exp() < rho);
    let np = shoot_newton_picard(
        &sys,
        &mut dopri(1e-12)?,
        &guess,
        &ShootingOptions::new().tolerance(1e-11)?,
        &NewtonPicardOptions::new()
            .threshold(rho)?
            .initial_basis(0)?
            .ritz_tolerance(1e-10)?,
    )?;
    let mu_orbit = scalar_multiplier(&sys, np.y0[0])?;
    eprintln!(
        "crossing: μ at the guess {mu_guess:e}, on the orbit {mu_orbit}; bases {:?}, Picard rates {:?}, steps {}, products {}",
        np.basis_sizes, np.picard_rates, np.iterations, np.products
    );
    // the multiplier has crossed ρ between guess and orbit ...
    assert!(mu_orbit > rho);
    // ... so the basis grew from 0 during the iteration
    assert_eq!(np.basis_sizes[0], 0);
    let grew_at = np.basis_sizes.iter().position(|&p| p >= 1);
    assert!(
        grew_at.is_some_and(|k| k < np.iterations),
        "{:?}",
        np.basis_sizes
    );
    assert_eq!(np.dominant, 1);
    assert!(
        (np.multipliers[0].re - mu_orbit).abs() < 1e-8 && np.multipliers[0].im == 0.0,
        "{} vs {mu_orbit}",
        np.multipliers[0]
    );
    // the orbit: R(y₀) = 0 checked by an independent integration
    let back = solve(
        &sys,
        &mut dopri(1e-12)?,
        &np.y0,
        (0.0, 2.0 * PI),
        &SolveOptions::new(Output::Final),
    )?;
    let end = back.last_state().ok_or(Error::NonFinite { t: 0.0 })?;
    assert!(max_diff(end, &np.y0) < 1e-9);
    Ok(())
}

/// The 6-blade LuGre chain (18 states, σ₀ = 10⁴), every product through
/// `Rodas4Variational`: orbit to 1e-9 and the dominant multipliers to 1e-8
/// against the full-monodromy shooting (Schur eigenvalues of its monodromy).
#[test]
fn lugre_chain6_matches_full_shooting() -> Result<()> {
    let n = 6;
    let (chain, t) = common::lugre_chain(n)?;
    let t0 = 0.3;
    let warm = solve(
        &chain,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
        &chain.rest_state(),
        (t0, t0 + 60.0 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let guess = warm.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    let tol = Tolerances::new(1e-10, 1e-12)?;
    let rv = || Rodas4Variational::new(Rodas4::new(tol));
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-9)?
        .period(t)?;
    let full = shoot(&chain, &mut rv(), &guess, &opts)?;
    let np = shoot_newton_picard(
        &chain,
        &mut rv(),
        &guess,
        &opts,
        &NewtonPicardOptions::new(),
    )?;
    let dy = max_diff(&np.y0, &full.y0);
    let exact = &full.floquet.multipliers;
    let mut worst = 0.0f64;
    for m in &np.multipliers[..np.dominant] {
        let d = exact
            .iter()
            .map(|e| (m - e).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    let outside = exact.iter().filter(|m| m.norm() > 0.5).count();
    eprintln!(
        "LuGre 6: orbit {dy:e}, multipliers {worst:e}; p {:?}, steps {} (full {}), products {} + {} sweeps ({} in all), dominant {} (full: {outside} outside 0.5), Ritz {:?}",
        np.basis_sizes,
        np.iterations,
        full.iterations,
        np.newton_products,
        np.sweeps,
        np.products,
        np.dominant,
        &np.multipliers[..np.dominant]
    );
    assert!(dy < 1e-9, "orbits differ by {dy:e}");
    assert!(worst < 1e-8, "Ritz values {worst:e} from the multipliers");
    // every multiplier of the full monodromy outside ρ was found
    assert_eq!(np.dominant, outside);
    Ok(())
}

#[test]
fn bad_input_and_no_convergence() -> Result<()> {
    let d = duffing(1.2);
    let np = NewtonPicardOptions::new();
    // no period
    struct NoPeriod;
    impl OdeSystem for NoPeriod {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = t.cos() - 0.2 * y[1] - y[0];
        }
    }
    impl OdeJacobian for NoPeriod {
        fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
            jac.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
        }
    }
    let e = shoot_newton_picard(
        &NoPeriod,
        &mut dopri(1e-8)?,
        &[0.0, 0.0],
        &ShootingOptions::new(),
        &np,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::Unsupported { .. }), "{e}");
    // wrong length, NaN guess
    let e = shoot_newton_picard(&d, &mut dopri(1e-8)?, &[0.0], &ShootingOptions::new(), &np)
        .unwrap_err();
    assert!(matches!(e.error, Error::DimensionMismatch { .. }), "{e}");
    let e = shoot_newton_picard(
        &d,
        &mut dopri(1e-8)?,
        &[f64::NAN, 0.0],
        &ShootingOptions::new(),
        &np,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::NonFinite { .. }), "{e}");
    // a budget of 3 products: no convergence, with the history
    let e = shoot_newton_picard(
        &d,
        &mut dopri(1e-8)?,
        &[3.0, 0.0],
        &ShootingOptions::new(),
        &NewtonPicardOptions::new().max_products(3)?,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::NoConvergence { .. }), "{e}");
    assert!(!e.history.is_empty());
    // too few iterations for a pure Picard iteration at rate 0.62: no
    // convergence after 5 steps, 6 residuals in the history
    let lin = Duffing {
        c: 0.2,
        kappa: 0.0,
        force: 1.0,
        omega: 1.3,
    };
    let e = shoot_newton_picard(
        &lin,
        &mut dopri(1e-10)?,
        &[0.0, 0.0],
        &ShootingOptions::new().max_iterations(5),
        &NewtonPicardOptions::new()
            .threshold(0.9)?
            .initial_basis(0)?,
    )
    .unwrap_err();
    assert!(matches!(e.error, Error::NoConvergence { .. }), "{e}");
    assert_eq!(e.history.len(), 6);
    assert!(e.history.windows(2).all(|w| w[1] < w[0]), "{:?}", e.history);
    // a hybrid system (mode guards) is refused
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?);
    let osc = Oscillator::new(1.0, 0.05, 1.5, law, Harmonic::uniform(1.0, 0.5)?)?;
    let y = vec![0.0; osc.dim()];
    let e =
        shoot_newton_picard(&osc, &mut dopri(1e-8)?, &y, &ShootingOptions::new(), &np).unwrap_err();
    assert!(matches!(e.error, Error::Unsupported { .. }), "{e}");
    // options
    assert!(NewtonPicardOptions::new().threshold(0.0).is_err());
    assert!(NewtonPicardOptions::new().threshold(f64::NAN).is_err());
    assert!(NewtonPicardOptions::new().max_basis(100_000).is_err());
    assert!(NewtonPicardOptions::new().extra_vectors(11).is_err());
    assert!(NewtonPicardOptions::new().ritz_tolerance(-1.0).is_err());
    assert!(NewtonPicardOptions::new().max_products(0).is_err());
    Ok(())
}

//! Energy audit of `analysis::dissipation` under the half-sine pulses of
//! eq. 13 (issue #15): the work of the excitation, the viscous loss, the
//! contact dissipation and the change of the stored energy must balance,
//!
//! ```text
//! W_in = W_visc + Σ_j E_j + ΔE_stored,
//! ```
//!
//! to the accuracy of the integration, whatever the quadrature panel width.
//! The pulses `F = A sin(ωt) H(sin ωt)` have a kink (a jump of `Ḟ` by `±Aω`)
//! at every pulse edge; a quadrature panel straddling one has an error
//! `O(h²)` in the panel width `h`. The quadrature before this test (Simpson
//! on the sample grid, Gauss on unsplit panels for hybrid systems) missed the
//! balance by `~10⁻⁴` relative on the oscillator below at 200 panels per
//! period and by `10⁻⁵` on the 30-blade disk, not shrinking with the
//! tolerance (docs/reproduction.md, the energy audit).
//!
//! Oracles:
//!
//! * **closed form**: the linear oscillator `ẍ + 2ζẋ + x = F(t)` under the
//!   pulses, on its steady periodic orbit. With the Fourier series of the
//!   half-wave rectified sine, `F = Σ_k c_k e^{ikωt}`, `c_0 = A/π`,
//!   `c_{±1} = ∓iA/4`, `c_{±2m} = −A/(π(4m² − 1))` (the others zero), the
//!   orbit is `x = Σ_k X_k e^{ikωt}`, `X_k = c_k/(1 − (kω)² + 2iζkω)`, and
//!   over one period `T = 2π/ω` the input work equals the viscous loss,
//!   `W = 2ζ T Σ_k |ikωX_k|²` (Parseval), `ΔE = 0`;
//! * **conservation law**: a LuGre oscillator (no modes) and a Jenkins
//!   oscillator (mode switches, breakaway jumps) under the pulses: the
//!   balance above, with `ΔE_stored` from the end states of a separate run
//!   (no quadrature), must close to the integration's accuracy at every
//!   panel width, coarse panels included.

use std::f64::consts::PI;

use stickslip::analysis::dissipation::dissipation;
use stickslip::prelude::*;
use stickslip::system::{Contact, FrictionSystem, Matrices, MechanicalSystem, OdeSystem};

/// `(x(t), ẋ(t))` on the steady orbit of `ẍ + 2ζẋ + x = F` under unit
/// half-sine pulses of frequency `ω`, and the work per period `W` (module
/// docs), from the Fourier series truncated at `k = 2·terms`.
fn pulsed_linear_orbit(zeta: f64, omega: f64, t: f64, terms: usize) -> (f64, f64, f64) {
    let c = 2.0 * zeta;
    // X_k = c_k / H_k with H_k = 1 − (kω)² + i c kω; k > 0 terms doubled (real parts)
    let response = |k: f64, cr: f64, ci: f64| -> (f64, f64) {
        let (hr, hi) = (1.0 - (k * omega).powi(2), c * k * omega);
        let d = hr * hr + hi * hi;
        ((cr * hr + ci * hi) / d, (ci * hr - cr * hi) / d)
    };
    let mut x = 1.0 / PI; // X_0 = c_0
    let mut v = 0.0;
    let mut v2 = 0.0; // Σ_{k>0} |V_k|²
    let mut add = |k: f64, cr: f64, ci: f64| {
        let (xr, xi) = response(k, cr, ci);
        let (s, co) = (k * omega * t).sin_cos();
        // 2 Re(X e^{ikωt}), 2 Re(ikω X e^{ikωt})
        x += 2.0 * (xr * co - xi * s);
        v += 2.0 * k * omega * (-xi * co - xr * s);
        v2 += (k * omega).powi(2) * (xr * xr + xi * xi);
    };
    // summed from the smallest terms up
    for m in (1..=terms).rev() {
        let m = m as f64;
        add(2.0 * m, -1.0 / (PI * (4.0 * m * m - 1.0)), 0.0);
    }
    add(1.0, 0.0, -0.25);
    let period = 2.0 * PI / omega;
    (x, v, c * period * 2.0 * v2)
}

#[test]
fn half_sine_pulses_on_a_linear_oscillator_input_work_equals_the_fourier_series_value() -> Result<()>
{
    let (zeta, omega) = (0.05, 0.8);
    let period = 2.0 * PI / omega;
    // the window starts off the pulse edges (t = mπ/ω), so that none falls
    // on a grid point
    let t0 = 0.3;
    let (x0, v0, exact) = pulsed_linear_orbit(zeta, omega, t0, 200_000);
    // the orbit is periodic: the series at t0 + T is the series at t0
    let m = Matrices::diagonal(&[1.0], &[2.0 * zeta], &[1.0])?;
    let pulses = RampedHalfSine::new(vec![1.0], 0.0, omega, 0.0)?;
    let sys = MechanicalSystem::new(m, Vec::<Contact<CoulombStribeck>>::new(), pulses)?;
    assert_eq!(sys.contacts(), 0);
    let y0 = sys.state(t0, &[x0], &[v0])?;
    let tol = Tolerances::new(1e-12, 1e-14)?;
    for panels in [20, 200, 2000] {
        let d = dissipation(&sys, &mut Dopri5::new(tol), &y0, t0, period, panels)?;
        eprintln!(
            "linear oscillator, pulses, {panels} panels per period: W_in = {:.13}, W_visc = {:.13}, \
             exact {exact:.13} (errors {:.2e}, {:.2e}), ΔE = {:.2e}, residual {:.2e}",
            d.input_work,
            d.viscous,
            d.input_work - exact,
            d.viscous - exact,
            d.stored_change,
            d.balance_residual()
        );
        assert!(
            (d.input_work - exact).abs() < 1e-9 * exact,
            "{panels} panels: W_in = {} against {exact}",
            d.input_work
        );
        assert!(
            (d.viscous - exact).abs() < 1e-9 * exact,
            "{panels} panels: W_visc = {} against {exact}",
            d.viscous
        );
        assert!(
            d.stored_change.abs() < 1e-9 * exact,
            "ΔE = {:e}",
            d.stored_change
        );
        assert!(d.balance_residual().abs() < 1e-9 * exact);
    }
    Ok(())
}

/// `W_in − W_visc − ΔE − Σ E_j` with `ΔE` from the end states of a separate
/// plain run (no quadrature), and the same from `Dissipation::stored_change`.
fn audit<S: FrictionSystem>(
    sys: &S,
    tol: Tolerances,
    y0: &[f64],
    t0: f64,
    window: f64,
    panels: usize,
) -> Result<(f64, f64, f64)> {
    let d = dissipation(sys, &mut Dopri5::new(tol), y0, t0, window, panels)?;
    let run = solve(
        sys,
        &mut Dopri5::new(tol),
        y0,
        (t0, t0 + window),
        &SolveOptions::new(Output::Steps),
    )?;
    let stored = |y: &[f64]| {
        sys.mechanical_energy(y)
            + (0..sys.contacts())
                .map(|j| sys.contact_energy(j, y))
                .sum::<f64>()
    };
    let de = stored(run.last_state().expect("final state")) - stored(run.state(0));
    let contact: f64 = d.energy.iter().sum();
    let residual = d.input_work - d.viscous - de - contact;
    assert!(
        (de - d.stored_change).abs() < 1e-12 * d.input_work.abs().max(1.0),
        "stored change {} against the plain run's {de}",
        d.stored_change
    );
    Ok((residual, d.input_work, contact))
}

#[test]
fn lugre_oscillator_under_pulses_closes_the_energy_balance_at_every_panel_width() -> Result<()> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e3, 30.0, 0.0)?;
    let pulses = RampedHalfSine::new(vec![1.0], 0.0, 0.8, 0.0)?;
    let osc = Oscillator::new(1.0, 0.02, 0.3, law, pulses)?;
    let tol = Tolerances::new(1e-12, 1e-14)?;
    let run_in = solve(
        &osc,
        &mut Dopri5::new(tol),
        &osc.rest_state(),
        (0.0, 20.3),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = run_in.last_state().expect("final state").to_vec();
    let window = 4.0 * 2.0 * PI / 0.8;
    for panels in [40, 400, 4000] {
        let (res, w_in, contact) = audit(&osc, tol, &y0, 20.3, window, panels)?;
        eprintln!(
            "LuGre oscillator, pulses, {panels} panels over 4 periods: W_in = {w_in:.10}, \
             Σ E = {contact:.10}, residual {res:.2e} ({:.2e} relative)",
            res / w_in
        );
        assert!(
            contact > 0.1 * w_in,
            "the contact must dissipate: {contact} of {w_in}"
        );
        assert!(
            res.abs() < 5e-9 * w_in,
            "{panels} panels: energy balance residual {res:e} of W_in = {w_in}"
        );
    }
    // the residual is the integration's: it falls with the tolerance
    let mut last = f64::INFINITY;
    for rtol in [1e-6, 1e-8, 1e-10] {
        let tol = Tolerances::new(rtol, 1e-2 * rtol)?;
        let (res, w_in, _) = audit(&osc, tol, &y0, 20.3, window, 400)?;
        eprintln!(
            "LuGre oscillator, pulses, rtol {rtol:e}, 400 panels: residual {res:.2e} ({:.2e} relative)",
            res / w_in
        );
        assert!(
            res.abs() < 0.1 * last,
            "rtol {rtol:e}: residual {res:e} does not fall below a tenth of {last:e}"
        );
        last = res.abs();
    }
    Ok(())
}

#[test]
fn jenkins_oscillator_under_pulses_closes_the_energy_balance_at_every_panel_width() -> Result<()> {
    // x″ + 0.04 x′ + x = F − λ, spring k_t = 4 in series with a
    // static–kinetic slider (N f_s = 0.3, N f_k = 0.2): stick, breakaways
    // (jumps of the spring energy) and slip in every period
    let m = Matrices::diagonal(&[1.0], &[0.04], &[1.0])?;
    let c = Contact::new(vec![(0, 1.0)], 1.0, StaticKinetic::new(0.3, 0.2)?)?
        .with_tangential_stiffness(4.0)?;
    let pulses = RampedHalfSine::new(vec![1.0], 0.0, 0.8, 0.0)?;
    let sys = MechanicalSystem::new(m, vec![c], pulses)?;
    let tol = Tolerances::new(1e-12, 1e-14)?;
    let run_in = solve(
        &sys,
        &mut Dopri5::new(tol),
        &sys.rest_state(),
        (0.0, 20.3),
        &SolveOptions::new(Output::Final),
    )?;
    let y0 = run_in.last_state().expect("final state").to_vec();
    let window = 4.0 * 2.0 * PI / 0.8;
    let d = dissipation(&sys, &mut Dopri5::new(tol), &y0, 20.3, window, 160)?;
    let jumps: f64 = d.switch_energy.iter().sum();
    assert!(jumps > 0.0, "no breakaway jump in the window");
    for panels in [40, 400, 4000] {
        let (res, w_in, contact) = audit(&sys, tol, &y0, 20.3, window, panels)?;
        eprintln!(
            "Jenkins oscillator, pulses, {panels} panels over 4 periods: W_in = {w_in:.10}, \
             Σ E = {contact:.10} (jumps {jumps:.6}), residual {res:.2e} ({:.2e} relative)",
            res / w_in
        );
        assert!(
            contact > 0.1 * w_in,
            "the contact must dissipate: {contact} of {w_in}"
        );
        assert!(
            res.abs() < 1e-9 * w_in,
            "{panels} panels: energy balance residual {res:e} of W_in = {w_in}"
        );
    }
    Ok(())
}

//! Kink stepping of [`Rodas4Variational`]: the steps end on the zero
//! crossings of the system's kink indicators
//! ([`OdeJacobian::jacobian_kinks`]), where the Jacobian jumps while the
//! vector field stays continuous (LuGre's `|v_rel|`). Oracles:
//!
//! * the half-damped oscillator `ẍ + 2ζ|ẋ| + x = 0` (a centre: negative
//!   damping for `ẋ < 0`, positive for `ẋ > 0`, velocity zeros `π/ω` apart,
//!   `ω = √(1 − ζ²)`): its monodromy is the product of the two linear flows
//!   in closed form, `e^{At} = e^{σt} (cos ωt I + sin ωt (A − σI)/ω)`, with
//!   the identity as saltation matrix (`f⁺ − f⁻ = 0` on `ẋ = 0`; Leine &
//!   Nijmeijer 2004, ch. 7). Cases: crossings inside the period, two
//!   crossings (of two oscillators) 10⁻³ apart in one step, a crossing at
//!   the stop time, fixed steps with a crossing on a step end, and an
//!   indicator that touches zero without crossing (no effect, bit for bit);
//! * the 6-blade LuGre chain: central differences of the flow map (plain
//!   RODAS4 at rtol 1e-12, an independent method) and the code without kink
//!   stepping at tight tolerance; the saltation identity (continuity of `F`,
//!   jump of `J`) on a contact at `v_rel = 0`;
//! * the arctangent chain (no kinks): bit-identical to the code without kink
//!   stepping.

use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix2};
use stickslip::integrate::{solve, Dopri5, Output, Rodas4, SolveOptions, Stepper, Tolerances};
use stickslip::periodic::{monodromy, Rodas4Variational};
use stickslip::prelude::*;
use stickslip::system::{ChainParams, OdeJacobian, OdeSystem};
use stickslip::Result;

mod common;
use common::lugre_chain;

/// `m` uncoupled oscillators `ẍ_i + 2ζ|ẋ_i| + x_i = 0`, state `(x_i, ẋ_i)`;
/// kink indicators `ẋ_i`, and with `touch` one more, `x_0²`, which touches
/// zero without changing sign (no kink of the Jacobian there).
struct HalfDamped {
    m: usize,
    zeta: f64,
    touch: bool,
}

impl OdeSystem for HalfDamped {
    fn dim(&self) -> usize {
        2 * self.m
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        for i in 0..self.m {
            let (x, v) = (y[2 * i], y[2 * i + 1]);
            dy[2 * i] = v;
            dy[2 * i + 1] = -x - 2.0 * self.zeta * v.abs();
        }
    }
}

impl OdeJacobian for HalfDamped {
    fn jacobian(&self, _t: f64, y: &[f64], j: &mut DMatrix<f64>) {
        j.fill(0.0);
        for i in 0..self.m {
            let v = y[2 * i + 1];
            j[(2 * i, 2 * i + 1)] = 1.0;
            j[(2 * i + 1, 2 * i)] = -1.0;
            j[(2 * i + 1, 2 * i + 1)] = -2.0 * self.zeta * if v >= 0.0 { 1.0 } else { -1.0 };
        }
    }
    fn jacobian_kinks(&self) -> usize {
        self.m + usize::from(self.touch)
    }
    fn jacobian_kink(&self, k: usize, _t: f64, y: &[f64]) -> f64 {
        if k < self.m {
            y[2 * k + 1]
        } else {
            y[0] * y[0]
        }
    }
}

/// `e^{A t}` of `A = [[0, 1], [−1, −2c]]` in closed form (`c = ±ζ`).
fn flow(c: f64, t: f64) -> Matrix2<f64> {
    let a = Matrix2::new(0.0, 1.0, -1.0, -2.0 * c);
    let w = (1.0 - c * c).sqrt();
    let s = -c;
    ((w * t).cos() * Matrix2::identity() + (w * t).sin() / w * (a - s * Matrix2::identity()))
        * (s * t).exp()
}

const ZETA: f64 = 0.1;

fn tau() -> f64 {
    PI / (1.0 - ZETA * ZETA).sqrt()
}

/// The start `δ` after the velocity zero at `(1, 0)` (then `ẋ < 0`: the
/// negatively damped side) and the monodromy over `2τ` from there:
/// `e^{A₋ δ} e^{A₊ τ} e^{A₋ (τ − δ)}`.
fn start_and_monodromy(delta: f64) -> ([f64; 2], Matrix2<f64>) {
    let y = flow(-ZETA, delta) * nalgebra::Vector2::new(1.0, 0.0);
    let m = flow(-ZETA, delta) * flow(ZETA, tau()) * flow(-ZETA, tau() - delta);
    ([y[0], y[1]], m)
}

/// RODAS4 with kink stepping.
fn rodas(rtol: f64) -> Result<Rodas4Variational> {
    Ok(straddling(rtol)?.with_kink_stepping())
}

/// RODAS4 without kink stepping (the default).
fn straddling(rtol: f64) -> Result<Rodas4Variational> {
    Ok(Rodas4Variational::new(Rodas4::new(Tolerances::new(
        rtol,
        rtol * 1e-2,
    )?)))
}

/// Relative error of the `2 × 2` block `i` of `m` against `exact`.
fn block_error(m: &DMatrix<f64>, i: usize, exact: &Matrix2<f64>) -> f64 {
    let b = m.view((2 * i, 2 * i), (2, 2));
    (b - exact).norm() / exact.norm()
}

#[test]
fn half_damped_oscillator_monodromy_is_the_closed_form_product() -> Result<()> {
    let sys = HalfDamped {
        m: 1,
        zeta: ZETA,
        touch: false,
    };
    let (y0, exact) = start_and_monodromy(0.3);
    let mut r = rodas(1e-10)?;
    let m = monodromy(&sys, &mut r, 0.0, &y0, 2.0 * tau())?.monodromy;
    let e = block_error(&m, 0, &exact);
    let mut old = straddling(1e-10)?;
    let mo = monodromy(&sys, &mut old, 0.0, &y0, 2.0 * tau())?.monodromy;
    let eo = block_error(&mo, 0, &exact);
    eprintln!(
        "half-damped: kink stepping error {e:.2e}, {} steps, {} retakes, {} landings; \
         straddling {eo:.2e}, {} steps, {} retakes",
        Stepper::stats(&r).accepted,
        r.column_retakes(),
        r.kink_landings(),
        Stepper::stats(&old).accepted,
        old.column_retakes()
    );
    // the two interior crossings (τ − δ and 2τ − δ) are landed on, once
    // more after each landed step the columns' error test shortened
    assert!(
        (2..=2 + r.column_retakes()).contains(&r.kink_landings()),
        "{} landings, {} retakes",
        r.kink_landings(),
        r.column_retakes()
    );
    assert!(e < 1e-8, "{e:e}");
    Ok(())
}

#[test]
fn two_crossings_in_one_step_are_landed_on_one_after_the_other() -> Result<()> {
    let sys = HalfDamped {
        m: 2,
        zeta: ZETA,
        touch: false,
    };
    let (a, ea) = start_and_monodromy(0.3);
    let (b, eb) = start_and_monodromy(0.3 + 1e-3);
    let y0 = [a[0], a[1], b[0], b[1]];
    let mut r = rodas(1e-10)?;
    let m = monodromy(&sys, &mut r, 0.0, &y0, 2.0 * tau())?.monodromy;
    let (e0, e1) = (block_error(&m, 0, &ea), block_error(&m, 1, &eb));
    // the coupling blocks are zero (uncoupled oscillators)
    let off = m.view((0, 2), (2, 2)).norm() + m.view((2, 0), (2, 2)).norm();
    eprintln!(
        "two oscillators: errors {e0:.2e} {e1:.2e}, off-diagonal {off:.1e}, {} steps, \
         {} retakes, {} landings",
        Stepper::stats(&r).accepted,
        r.column_retakes(),
        r.kink_landings()
    );
    assert!(
        (4..=4 + r.column_retakes()).contains(&r.kink_landings()),
        "{} landings, {} retakes",
        r.kink_landings(),
        r.column_retakes()
    );
    assert!(e0 < 1e-8 && e1 < 1e-8, "{e0:e} {e1:e}");
    assert!(off < 1e-12, "{off:e}");
    Ok(())
}

/// Two oscillators whose velocity zeros are `gap` apart. At `0` and `4e-15`
/// (below the sliver floor: `1e-9` of the state's step or 16 ulps of the
/// time, `1e-14` there, where the state's own steps across the kink are
/// about `4e-6`) the two crossings of each pair are landed on
/// **together**, once per pair (a group); at `1e-10` (above it) one after
/// the other, with a `1e-10` step between them. Against the closed-form blocks and against
/// Dopri5 on the variational system at rtol 1e-12 (an independent method:
/// explicit, error-controlled over every column, no kink stepping).
#[test]
fn crossings_within_the_sliver_floor_are_landed_on_as_one_group() -> Result<()> {
    let sys = HalfDamped {
        m: 2,
        zeta: ZETA,
        touch: false,
    };
    for (gap, grouped) in [(0.0, true), (4e-15, true), (1e-10, false)] {
        let (a, ea) = start_and_monodromy(0.3);
        let (b, eb) = start_and_monodromy(0.3 + gap);
        let y0 = [a[0], a[1], b[0], b[1]];
        let mut r = rodas(1e-10)?;
        let m = monodromy(&sys, &mut r, 0.0, &y0, 2.0 * tau())?.monodromy;
        let mut d = Dopri5::new(Tolerances::new(1e-12, 1e-14)?).stiffness_test(None);
        let md = monodromy(&sys, &mut d, 0.0, &y0, 2.0 * tau())?.monodromy;
        let (e0, e1) = (block_error(&m, 0, &ea), block_error(&m, 1, &eb));
        let e_dopri = (&m - &md).norm() / md.norm();
        let dopri_exact = block_error(&md, 0, &ea).max(block_error(&md, 1, &eb));
        let c = r.kink_landing_counts();
        let retakes = r.column_retakes();
        eprintln!(
            "gap {gap:e}: errors {e0:.2e} {e1:.2e}, vs Dopri5 {e_dopri:.2e} (Dopri5 vs closed \
             form {dopri_exact:.2e}); {} steps, {retakes} retakes, {c:?}",
            Stepper::stats(&r).accepted,
        );
        // two pairs of crossings inside the period: grouped, one landing per
        // pair, the earlier crossing of the pair counted as grouped; apart,
        // one landing per crossing (once more after a landed step the
        // columns' test shortened)
        if grouped {
            assert!((2..=2 + retakes).contains(&c.landings), "{c:?}");
            assert_eq!(c.grouped, 2, "{c:?}");
        } else {
            assert!((4..=4 + retakes).contains(&c.landings), "{c:?}");
            assert_eq!(c.grouped, 0, "{c:?}");
        }
        assert_eq!(c.fallbacks, 0, "{c:?}");
        assert!(e0 < 1e-9 && e1 < 1e-9, "{e0:e} {e1:e}");
        assert!(dopri_exact < 1e-9, "{dopri_exact:e}");
        assert!(e_dopri < 1e-9, "{e_dopri:e}");
    }
    Ok(())
}

#[test]
fn crossing_at_the_stop_time_and_on_fixed_step_ends_terminate() -> Result<()> {
    let sys = HalfDamped {
        m: 1,
        zeta: ZETA,
        touch: false,
    };
    // the span ends exactly on the first crossing, τ − δ after the start
    let delta = 0.3;
    let (y0, _) = start_and_monodromy(delta);
    let span = tau() - delta;
    let exact = flow(-ZETA, span);
    let mut r = rodas(1e-10)?;
    let m = monodromy(&sys, &mut r, 0.0, &y0, span)?.monodromy;
    let e = block_error(&m, 0, &exact);
    assert!(e < 1e-8, "stop on the crossing: {e:e}");
    assert!(r.kink_landings() <= 1, "{}", r.kink_landings());
    // fixed steps h = 2τ/64 from δ = 4h: the crossings τ − δ = 28h and
    // 2τ − δ = 60h fall on step ends (up to rounding)
    let h = 2.0 * tau() / 64.0;
    let (y0, exact) = start_and_monodromy(4.0 * h);
    let mut f = Rodas4Variational::new(Rodas4::fixed_step(h)?).with_kink_stepping();
    let m = monodromy(&sys, &mut f, 0.0, &y0, 2.0 * tau())?.monodromy;
    let e = block_error(&m, 0, &exact);
    let steps = Stepper::stats(&f).accepted;
    eprintln!(
        "fixed h = 2τ/64: error {e:.2e}, {steps} steps, {} landings",
        f.kink_landings()
    );
    // 64 steps, plus at most one sliver per crossing
    assert!((64..=66).contains(&steps), "{steps}");
    // order 4 at h ≈ 0.1: well below the size of the matrix
    assert!(e < 1e-4, "{e:e}");
    Ok(())
}

#[test]
fn an_indicator_that_touches_zero_changes_nothing_bit_for_bit() -> Result<()> {
    let (y0, _) = start_and_monodromy(0.3);
    let run = |touch: bool| -> Result<(DMatrix<f64>, usize, usize)> {
        let sys = HalfDamped {
            m: 1,
            zeta: ZETA,
            touch,
        };
        let mut r = rodas(1e-10)?;
        let m = monodromy(&sys, &mut r, 0.0, &y0, 2.0 * tau())?.monodromy;
        Ok((m, Stepper::stats(&r).accepted, r.kink_landings()))
    };
    let (plain, touched) = (run(false)?, run(true)?);
    // x₀² touches zero twice per period (x crosses zero) without a sign change
    assert_eq!(plain, touched);
    Ok(())
}

fn warm<S: OdeJacobian>(sys: &S, t0: f64, span: f64) -> Result<Vec<f64>> {
    let run = solve(
        sys,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
        &sys.rest_state(),
        (t0, t0 + span),
        &SolveOptions::new(Output::Final),
    )?;
    Ok(run.last_state().map(<[f64]>::to_vec).unwrap_or_default())
}

/// The flow map `y(t0 + t)` by plain RODAS4.
fn flow_map<S: OdeJacobian>(sys: &S, t0: f64, y0: &[f64], t: f64, rtol: f64) -> Result<Vec<f64>> {
    let run = solve(
        sys,
        &mut Rodas4::new(Tolerances::new(rtol, rtol * 1e-2)?),
        y0,
        (t0, t0 + t),
        &SolveOptions::new(Output::Final),
    )?;
    Ok(run.last_state().map(<[f64]>::to_vec).unwrap_or_default())
}

fn multipliers(m: &DMatrix<f64>) -> Vec<nalgebra::Complex<f64>> {
    let mut e: Vec<_> = m.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    e
}

#[test]
fn lugre_chain_monodromy_matches_central_differences_and_the_straddling_code() -> Result<()> {
    let (chain, t) = lugre_chain(6)?;
    let t0 = 0.3;
    let y0 = warm(&chain, t0, 20.0 * t)?;
    let n = chain.dim();
    let mut r = rodas(1e-10)?;
    let m = monodromy(&chain, &mut r, t0, &y0, t)?.monodromy;
    let mut old = straddling(1e-10)?;
    let mo = monodromy(&chain, &mut old, t0, &y0, t)?.monodromy;
    // central differences of the flow map, column by column
    let mut fd = DMatrix::zeros(n, n);
    for c in 0..n {
        let h = 1e-5 * y0[c].abs().max(1e-2);
        let (mut yp, mut ym) = (y0.clone(), y0.clone());
        yp[c] += h;
        ym[c] -= h;
        let (fp, fm) = (
            flow_map(&chain, t0, &yp, t, 1e-12)?,
            flow_map(&chain, t0, &ym, t, 1e-12)?,
        );
        for i in 0..n {
            fd[(i, c)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let scale = fd.norm();
    let (e_fd, e_old) = ((&m - &fd).norm() / scale, (&m - &mo).norm() / scale);
    let (mu, mu_fd, mu_old) = (multipliers(&m), multipliers(&fd), multipliers(&mo));
    let lead = |a: &[nalgebra::Complex<f64>], b: &[nalgebra::Complex<f64>]| {
        a.iter()
            .zip(b)
            .take(6)
            .map(|(x, y)| (x - y).norm())
            .fold(0.0f64, f64::max)
    };
    let (d_fd, d_old) = (lead(&mu, &mu_fd), lead(&mu, &mu_old));
    eprintln!(
        "LuGre N = 6: vs central differences {e_fd:.2e} (6 leading multipliers {d_fd:.1e}), \
         vs straddling {e_old:.2e} ({d_old:.1e}); steps {} / {}, retakes {} / {}, landings {}; \
         leading |μ| {:.6}",
        Stepper::stats(&r).accepted,
        Stepper::stats(&old).accepted,
        r.column_retakes(),
        old.column_retakes(),
        r.kink_landings(),
        mu[0].norm()
    );
    assert!(r.kink_landings() > 0);
    assert!(e_fd < 1e-5 && d_fd < 1e-5, "{e_fd:e} {d_fd:e}");
    assert!(e_old < 1e-6 && d_old < 1e-6, "{e_old:e} {d_old:e}");
    Ok(())
}

/// On `v_rel = 0` the LuGre chain's vector field is continuous, so the
/// saltation matrix `S = I + (f⁺ − f⁻) nᵀ / (nᵀ f⁻)` is the identity, while
/// the Jacobian jumps (which is why the steps end there).
#[test]
fn lugre_kink_has_identity_saltation_and_a_jacobian_jump() -> Result<()> {
    let (chain, _) = lugre_chain(3)?;
    let n = chain.dim();
    assert_eq!(chain.jacobian_kinks(), 3);
    // blade 1 and 2 at the same velocity (contact 1 at v_rel = 0), bristles
    // loaded near the sliding level g/σ0
    let mut y = vec![0.01, 0.2, 3e-5, -0.02, 0.1, 2e-5, 0.03, 0.1, -1e-5];
    assert_eq!(chain.jacobian_kink(1, 0.5, &y), 0.0);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let (mut jp, mut jm) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let eps = 1e-10;
    let base = y[7];
    y[7] = base + eps; // v_rel,1 = +ε
    chain.rhs(0.5, &y, &mut fp);
    chain.jacobian(0.5, &y, &mut jp);
    assert!(chain.jacobian_kink(1, 0.5, &y) > 0.0);
    y[7] = base - eps;
    chain.rhs(0.5, &y, &mut fm);
    chain.jacobian(0.5, &y, &mut jm);
    assert!(chain.jacobian_kink(1, 0.5, &y) < 0.0);
    let jump_f = fp
        .iter()
        .zip(&fm)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let jump_j = (&jp - &jm).norm();
    // nᵀ = ∂v_rel,1/∂y: +1 at blade 2's velocity, −1 at blade 1's
    let n_f = fm[7] - fm[4];
    let s_minus_i = jump_f * 2.0 / n_f.abs();
    eprintln!("|f⁺ − f⁻| = {jump_f:.1e}, |J⁺ − J⁻| = {jump_j:.1}, |S − I| ≤ {s_minus_i:.1e}");
    assert!(jump_f < 1e3 * eps, "{jump_f:e}");
    assert!(s_minus_i < 1e4 * eps, "{s_minus_i:e}");
    assert!(jump_j > 1.0, "{jump_j}");
    Ok(())
}

#[test]
fn arctangent_chain_is_bit_identical_with_and_without_kink_stepping() -> Result<()> {
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, 6, 1)?;
    let params = ChainParams {
        damping: 0.05,
        normal_load: 0.3,
        coupling: 0.1,
    };
    let chain = Chain::cyclic(6, law, wave, params)?;
    assert_eq!(chain.jacobian_kinks(), 0);
    let t = 2.0 * PI / omega;
    let y0 = warm(&chain, 0.3, 10.0 * t)?;
    let mut a = rodas(1e-8)?;
    let ma = monodromy(&chain, &mut a, 0.3, &y0, t)?;
    let mut b = straddling(1e-8)?;
    let mb = monodromy(&chain, &mut b, 0.3, &y0, t)?;
    assert_eq!(ma.monodromy, mb.monodromy);
    assert_eq!(ma.y_end, mb.y_end);
    assert_eq!(Stepper::stats(&a), Stepper::stats(&b));
    assert_eq!(a.column_retakes(), b.column_retakes());
    assert_eq!(a.kink_landings(), 0);
    Ok(())
}

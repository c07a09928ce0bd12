//! Cost of a full monodromy matrix against one period of plain integration,
//! on a cyclic chain of `N` blades under a 1-ND running wave of pulses.
//!
//! * `--law arctangent` (default): the smooth arctangent law, 2 states per
//!   blade, non-stiff. Old path: Dopri5 on [`stickslip::periodic::Variational`]
//!   (error control over all columns); new path: [`Rodas4Variational`] (the
//!   columns through each RODAS4 step with the step's own block LU). Both
//!   against their own plain period, and the new one against Dopri5's.
//! * `--law lugre`: the LuGre law (σ₀ = 10⁴, stiff), 3 states per blade
//!   (the issue's 90 columns at N = 30): Rodas4 only (an explicit integrator
//!   is held at the stability limit), new path against plain RODAS4.
//!
//! * `--krylov`: matrix-free (arctangent, Dopri5): Newton–Krylov shooting
//!   ([`stickslip::periodic::shoot_krylov`]) and the leading multipliers by
//!   Arnoldi ([`stickslip::periodic::leading_multipliers`]), with the analytic
//!   and the central-difference `J w`, against one full monodromy (and the
//!   full shooting for N ≤ 60).
//! * `--krylov --law lugre`: the same on the stiff LuGre chain, every
//!   product a one-column tangent solve through [`Rodas4Variational`] (each
//!   RODAS4 step's factorisation), against the full monodromy and the full
//!   shooting with the same integrator (rtol 1e-10). With `--newton-picard`
//!   also Newton–Picard shooting
//!   ([`stickslip::periodic::shoot_newton_picard`], `ρ = 0.5`) and its
//!   dominant multipliers (Ritz values of the final basis), `np_*` fields.
//!   With `--orbit-only` only the plain period, the Newton–Krylov orbit and
//!   its Arnoldi multipliers (mode `krylov-orbit`).
//!
//! The default mode also runs the monodromy with kink stepping
//! ([`Rodas4Variational::with_kink_stepping`]: the steps end on the `v_rel = 0`
//! kinks of the LuGre Jacobian; bit-identical on the smooth arctangent law;
//! `kink_*` fields, and for LuGre the deviations from a kink-stepping run
//! 100× tighter), the columns' error test with the old
//! entrywise weighting ([`ColumnWeighting::Entrywise`]) beside the default,
//! and the default monodromy with the columns solved one at a time through
//! the velocity-condensed step factors ([`ColumnSolve::OneAtATime`], the code
//! before the interleaved condensed solve) and through block factors kept as
//! well ([`ColumnSolve::BlockFactors`]), with their ratios and the speed-up of
//! the default over them.
//!
//! The issue's target is at most 25× one plain period for the 30-blade chain.
//! Prints one JSON line per `N`: wall times (**minimum** of `--repeat`
//! interleaved runs: the shared machine's load only ever adds time), accepted
//! steps, the ratios, and the relative deviation of the new monodromy from the
//! old one (arctangent) or from a RODAS4 run 10× tighter (LuGre).
//!
//! ```text
//! cargo run --release --example periodic_cost -- --n 6,12,30 --repeat 3
//! cargo run --release --example periodic_cost -- --law lugre --n 6,12,30 --repeat 3
//! cargo run --release --example periodic_cost -- --krylov --n 30 --repeat 3
//! cargo run --release --example periodic_cost -- --krylov --n 300 --repeat 1
//! cargo run --release --example periodic_cost -- --krylov --law lugre --n 30 --repeat 1
//! cargo run --release --example periodic_cost -- --krylov --law lugre --n 30 --repeat 1 --forcing ew --diagnose
//! cargo run --release --example periodic_cost -- --krylov --law lugre --n 30 --repeat 1 --newton-picard
//! cargo run --release --example periodic_cost -- --krylov --law lugre --n 30 --repeat 1 --forcing ew --orbit-only
//! ```

use std::f64::consts::PI;
use std::process::ExitCode;
use std::time::Instant;

use nalgebra::Complex;
use stickslip::friction::FrictionLaw;
use stickslip::integrate::{
    solve, Dopri5, Integrator, Output, Rodas4, SolveOptions, Stepper, Tolerances,
};
use stickslip::periodic::{
    leading_multipliers, monodromy, shoot, shoot_krylov, shoot_newton_picard, ArnoldiOptions,
    ColumnSolve, ColumnWeighting, KrylovOptions, NewtonPicardOptions, NewtonPicardOrbit,
    Rodas4Variational, ShootingOptions, TangentProduct, Variational,
};
use stickslip::prelude::*;
use stickslip::system::ChainParams;

const USAGE: &str = "periodic_cost: monodromy vs plain period on a cyclic chain

  --n N1,N2,...          chain sizes (default 6,12,30)
  --law arctangent|lugre friction law (default arctangent)
  --repeat R             timing repetitions, minimum reported (default 3)
  --profile MODE         one plain RODAS4 period and one monodromy with the
                         columns solved MODE = interleaved | one-at-a-time |
                         block-factors (for callgrind: functions
                         profile_plain_period, profile_monodromy);
                         with --kink-stepping the monodromy lands on the
                         v_rel = 0 kinks
  --kinks [--kink-stepping]
                         LuGre: attribute the columns' retakes to the zero
                         crossings of the relative velocities (window 1e-3)
  --krylov               matrix-free mode (arctangent, Dopri5): Newton-Krylov
                         shooting and Arnoldi multipliers against the full
                         monodromy (sizes up to 400; full shooting only N <= 60);
                         with --law lugre: the same on the LuGre chain with
                         Rodas4Variational (full shooting at every size)
  --forcing ew|ETA       --krylov: the GMRES forcing term, a fixed
                         tolerance (default 1e-6) or Eisenstat-Walker
                         (gamma 0.9, eta_max 0.9)
  --orbit-only           --krylov --law lugre: the Newton-Krylov orbit and its
                         Arnoldi multipliers only (no full monodromy or full
                         shooting)
  --diagnose             --krylov --law lugre: two more Arnoldi runs (Ritz
                         tolerance 1e-11; tangent rtol 1e-11) for the
                         multiplier deviation
  --accuracy             LuGre: the monodromy paths (straddling, kink stepping,
                         each with and without the columns' error test) at
                         the tolerances of --rtols (default 1e-7,1e-8,1e-9)
                         against Dopri5 at --ref-rtol (default 1e-11)
  --local-errors PATH    LuGre: per-step local column errors of PATH =
                         straddling | kinks | kinks-internal |
                         straddling-internal at rtol 1e-8 (or the first of
                         --rtols) against Dopri5 at 1e-12, carried to the
                         period's end, by class of step
  --newton-picard        --krylov --law lugre: also Newton-Picard shooting
                         (rho 0.5, default NewtonPicardOptions) with its
                         dominant multipliers, in the same run
  --help";

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn timed<T>(f: impl FnOnce() -> stickslip::Result<T>) -> stickslip::Result<(f64, T)> {
    let s = Instant::now();
    let v = f()?;
    Ok((s.elapsed().as_secs_f64(), v))
}

/// Largest entrywise difference of two states.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Largest distance of a leading multiplier to the nearest multiplier of the
/// full monodromy.
fn multiplier_deviation(lead: &[Complex<f64>], full: &[Complex<f64>]) -> f64 {
    lead.iter()
        .map(|m| {
            full.iter()
                .map(|e| (m - e).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0f64, f64::max)
}

/// The benchmark's cyclic chain: running wave of 1 ND at ω = 0.8 (amplitude
/// 0.5), normal load 0.3, coupling 0.1, the given damping; with its period.
fn bench_chain<L: FrictionLaw + Clone>(
    law: L,
    n: usize,
    damping: f64,
) -> stickslip::Result<(Chain<L, RampedHalfSine>, f64)> {
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, n, 1)?;
    let params = ChainParams {
        damping,
        normal_load: 0.3,
        coupling: 0.1,
    };
    Ok((Chain::cyclic(n, law, wave, params)?, 2.0 * PI / omega))
}

/// A state on the attractor: `periods` periods from rest, from `t0`.
fn warm_state<L: FrictionLaw + Clone, I: Integrator<Chain<L, RampedHalfSine>>>(
    chain: &Chain<L, RampedHalfSine>,
    integrator: &mut I,
    (t0, t, periods): (f64, f64, f64),
) -> stickslip::Result<Vec<f64>> {
    let warm = solve(
        chain,
        integrator,
        &chain.rest_state(),
        (t0, t0 + periods * t),
        &SolveOptions::new(Output::Final),
    )?;
    Ok(warm.last_state().map(<[f64]>::to_vec).unwrap_or_default())
}

fn run<L: FrictionLaw + Clone>(
    law: L,
    n: usize,
    repeat: usize,
    explicit: bool,
) -> stickslip::Result<String> {
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-8, 1e-10)?;
    // a state on the attractor: 60.0 periods from rest
    let y0 = warm_state(&chain, &mut Rodas4::new(tol), (t0, t, 60.0))?;
    let final_only = SolveOptions::new(Output::Final);
    let (mut plain_d, mut full_d, mut plain_r, mut full_r) = (vec![], vec![], vec![], vec![]);
    let (mut steps_d, mut steps_dm, mut steps_r) = (0, 0, 0);
    let mut old = None;
    let mut new = None;
    let (mut full_s, mut state_steps, mut steps_rm) = (vec![], None, 0);
    let (mut full_o, mut one_at_a_time, mut steps_ro) = (vec![], None, 0);
    let (mut full_b, mut block_factors, mut steps_rb) = (vec![], None, 0);
    let (mut full_e, mut entrywise, mut steps_re, mut retakes_e, mut retakes_n) =
        (vec![], None, 0, 0, 0);
    let (mut full_k, mut straddling, mut steps_rk, mut retakes_k, mut landings) =
        (vec![], None, 0, 0, 0);
    let mut kink_counts = stickslip::periodic::KinkLandingCounts::default();
    for _ in 0..repeat.max(1) {
        if explicit {
            let (s, tr) = timed(|| {
                solve(
                    &chain,
                    &mut Dopri5::new(tol),
                    &y0,
                    (t0, t0 + t),
                    &final_only,
                )
                .map_err(stickslip::Error::from)
            })?;
            plain_d.push(s);
            steps_d = tr.stats.accepted;
            let mut d = Dopri5::new(tol);
            let (s, fd) = timed(|| monodromy(&chain, &mut d, t0, &y0, t))?;
            full_d.push(s);
            steps_dm = Stepper::stats(&d).accepted;
            old = Some(fd.monodromy);
        }
        let (s, tr) = timed(|| {
            solve(
                &chain,
                &mut Rodas4::new(tol),
                &y0,
                (t0, t0 + t),
                &final_only,
            )
            .map_err(stickslip::Error::from)
        })?;
        plain_r.push(s);
        steps_r = tr.stats.accepted;
        let mut rv = Rodas4Variational::new(Rodas4::new(tol));
        let (s, fr) = timed(|| monodromy(&chain, &mut rv, t0, &y0, t))?;
        full_r.push(s);
        steps_rm = Stepper::stats(&rv).accepted;
        new = Some(fr.monodromy);
        // the steps ended on the kinks of the Jacobian (identical to the
        // default on a smooth law)
        let mut rk = Rodas4Variational::new(Rodas4::new(tol)).with_kink_stepping();
        let (s, fk) = timed(|| monodromy(&chain, &mut rk, t0, &y0, t))?;
        full_k.push(s);
        steps_rk = Stepper::stats(&rk).accepted;
        retakes_k = rk.column_retakes();
        landings = rk.kink_landings();
        kink_counts = rk.kink_landing_counts();
        straddling = Some(fk.monodromy);
        let mut re = Rodas4Variational::new(Rodas4::new(tol))
            .with_column_weighting(ColumnWeighting::Entrywise);
        let (s, fe) = timed(|| monodromy(&chain, &mut re, t0, &y0, t))?;
        full_e.push(s);
        steps_re = Stepper::stats(&re).accepted;
        retakes_e = re.column_retakes();
        retakes_n = rv.column_retakes();
        entrywise = Some(fe.monodromy);
        // the same monodromy with the columns solved one at a time through
        // the condensed factors (the code before `ColumnSolve::Interleaved`),
        // and through block factors kept as well
        let mut ro =
            Rodas4Variational::new(Rodas4::new(tol)).with_column_solve(ColumnSolve::OneAtATime);
        let (s, fo) = timed(|| monodromy(&chain, &mut ro, t0, &y0, t))?;
        full_o.push(s);
        steps_ro = Stepper::stats(&ro).accepted;
        one_at_a_time = Some(fo.monodromy);
        let mut rb =
            Rodas4Variational::new(Rodas4::new(tol)).with_column_solve(ColumnSolve::BlockFactors);
        let (s, fb) = timed(|| monodromy(&chain, &mut rb, t0, &y0, t))?;
        full_b.push(s);
        steps_rb = Stepper::stats(&rb).accepted;
        block_factors = Some(fb.monodromy);
        let mut rs = Rodas4Variational::new(Rodas4::new(tol)).without_column_error_test();
        let (s, fs) = timed(|| monodromy(&chain, &mut rs, t0, &y0, t))?;
        full_s.push(s);
        state_steps = Some(fs.monodromy);
    }
    let new = new.unwrap_or_default();
    // accuracy: against the old path, or a RODAS4 run 10× tighter
    let reference = match old {
        Some(m) => m,
        None => {
            let tight = Rodas4::new(Tolerances::new(1e-9, 1e-11)?);
            let tight =
                Rodas4Variational::new(tight).with_column_weighting(ColumnWeighting::Entrywise);
            monodromy(&chain, &mut { tight }, t0, &y0, t)?.monodromy
        }
    };
    let deviation = (&new - &reference).norm() / reference.norm();
    // LuGre: the default (kink stepping) 100× tighter, against the reference
    // and against the default
    let kink_tight = if explicit {
        None
    } else {
        let tight = Rodas4::new(Tolerances::new(1e-10, 1e-12)?);
        let mut kt = Rodas4Variational::new(tight).with_kink_stepping();
        let m = monodromy(&chain, &mut kt, t0, &y0, t)?.monodromy;
        Some((
            (&m - &reference).norm() / reference.norm(),
            (&new - &m).norm() / m.norm(),
            (&straddling.clone().unwrap_or_default() - &m).norm() / m.norm(),
        ))
    };
    let deviation_e = (&entrywise.unwrap_or_default() - &reference).norm() / reference.norm();
    let fe = min(&full_e);
    let deviation_s = (&state_steps.unwrap_or_default() - &reference).norm() / reference.norm();
    let straddling = straddling.unwrap_or_default();
    let deviation_k = (&straddling - &reference).norm() / reference.norm();
    let straddling_identical = straddling == new;
    let fk = min(&full_k);
    let fs = min(&full_s);
    // bits: the interleaved condensed solve against one at a time
    let one_at_a_time = one_at_a_time.unwrap_or_default();
    let identical = one_at_a_time == new;
    let deviation_b = (&block_factors.unwrap_or_default() - &new).norm() / new.norm();
    let (fo, fbk) = (min(&full_o), min(&full_b));
    let (pr, fr) = (min(&plain_r), min(&full_r));
    let mut line = format!(
        "{{\"example\": \"periodic_cost\", \"law\": \"{}\", \"blades\": {n}, \"state_dim\": {}, \
         \"rodas_plain_s\": {pr:.6}, \"rodas_monodromy_s\": {fr:.6}, \"rodas_ratio\": {:.1}, \
         \"rodas_steps\": {steps_r}, \"rodas_monodromy_steps\": {steps_rm}, \
         \"relative_deviation\": {deviation:.1e}, \"state_steps_monodromy_s\": {fs:.6}, \
         \"state_steps_ratio\": {:.1}, \"state_steps_deviation\": {deviation_s:.1e}, \
         \"column_norm_retakes\": {retakes_n}, \"entrywise_monodromy_s\": {fe:.6}, \
         \"entrywise_ratio\": {:.1}, \"entrywise_steps\": {steps_re}, \
         \"entrywise_retakes\": {retakes_e}, \"entrywise_deviation\": {deviation_e:.1e}, \
         \"one_at_a_time_monodromy_s\": {fo:.6}, \"one_at_a_time_ratio\": {:.1}, \
         \"one_at_a_time_steps\": {steps_ro}, \"one_at_a_time_bit_identical\": {identical}, \
         \"block_factors_monodromy_s\": {fbk:.6}, \"block_factors_ratio\": {:.1}, \
         \"block_factors_steps\": {steps_rb}, \"block_factors_vs_interleaved\": {deviation_b:.1e}, \
         \"interleaved_speedup_over_one_at_a_time\": {:.2}, \
         \"interleaved_speedup_over_block_factors\": {:.2}, \"kink_landings\": {landings}, \
         \"kink_monodromy_s\": {fk:.6}, \"kink_ratio\": {:.1}, \
         \"kink_steps\": {steps_rk}, \"kink_retakes\": {retakes_k}, \
         \"kink_deviation\": {deviation_k:.1e}, \
         \"kink_bit_identical\": {straddling_identical}, \
         \"kink_stepping_speedup\": {:.2}, \"kink_grouped\": {}, \"kink_floored\": {}, \
         \"kink_fallbacks\": {}",
        if explicit { "arctangent" } else { "lugre" },
        chain.dim(),
        fr / pr,
        fs / pr,
        fe / pr,
        fo / pr,
        fbk / pr,
        fo / fr,
        fbk / fr,
        fk / pr,
        fr / fk,
        kink_counts.grouped,
        kink_counts.floored,
        kink_counts.fallbacks,
    );
    if let Some((a, b, c)) = kink_tight {
        line += &format!(
            ", \"kink_tight_vs_reference\": {a:.1e}, \"deviation_from_kink_tight\": {b:.1e}, \
             \"kink_deviation_from_kink_tight\": {c:.1e}"
        );
    }
    if explicit {
        let (pd, fd) = (min(&plain_d), min(&full_d));
        line += &format!(
            ", \"dopri_plain_s\": {pd:.6}, \"dopri_monodromy_s\": {fd:.6}, \"dopri_ratio\": {:.1}, \
             \"rodas_monodromy_over_dopri_plain\": {:.1}, \"old_over_new\": {:.2}, \
             \"dopri_plain_steps\": {steps_d}, \"dopri_monodromy_steps\": {steps_dm}",
            fd / pd,
            fr / pd,
            fd / fr
        );
    }
    Ok(line + "}")
}

#[inline(never)]
fn profile_plain_period<S: stickslip::system::OdeJacobian>(
    sys: &S,
    tol: Tolerances,
    y0: &[f64],
    t0: f64,
    t: f64,
) -> stickslip::Result<usize> {
    let opts = SolveOptions::new(Output::Final);
    let tr = solve(sys, &mut Rodas4::new(tol), y0, (t0, t0 + t), &opts)?;
    Ok(tr.stats.accepted)
}

#[inline(never)]
fn profile_monodromy<S: stickslip::system::OdeJacobian>(
    sys: &S,
    rv: &mut Rodas4Variational,
    y0: &[f64],
    t0: f64,
    t: f64,
) -> stickslip::Result<usize> {
    monodromy(sys, rv, t0, y0, t)?;
    Ok(Stepper::stats(rv).accepted)
}

/// `--profile`: one plain period and one monodromy of the chain of `run`.
fn run_profile<L: FrictionLaw + Clone>(
    law: L,
    n: usize,
    how: ColumnSolve,
) -> stickslip::Result<String> {
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-8, 1e-10)?;
    // a state on the attractor: 60.0 periods from rest
    let y0 = warm_state(&chain, &mut Rodas4::new(tol), (t0, t, 60.0))?;
    let (sp, plain) = timed(|| profile_plain_period(&chain, tol, &y0, t0, t))?;
    let mut rv = Rodas4Variational::new(Rodas4::new(tol)).with_column_solve(how);
    let kink_stepping = std::env::args().any(|a| a == "--kink-stepping");
    if kink_stepping {
        rv = rv.with_kink_stepping();
    }
    let (sm, steps) = timed(|| profile_monodromy(&chain, &mut rv, &y0, t0, t))?;
    Ok(format!(
        "{{\"example\": \"periodic_cost\", \"mode\": \"profile\", \"column_solve\": \"{how:?}\", \
         \"blades\": {n}, \"plain_s\": {sp:.6}, \"plain_steps\": {plain}, \"monodromy_s\": {sm:.6}, \
         \"monodromy_steps\": {steps}, \"column_retakes\": {}, \"kink_stepping\": {kink_stepping}}}",
        rv.column_retakes()
    ))
}

/// `--kinks` (LuGre): the default monodromy stepped by hand. Every zero
/// crossing of a relative velocity `v_{i+1} − v_i` (where the LuGre Jacobian
/// has its `|v|` kink) is located between two accepted steps (linear
/// interpolation), and each step's column retakes are attributed to the
/// next crossing after the step's start: counted as "before a crossing" if
/// that crossing is less than `window` ahead.
fn run_kinks<L: FrictionLaw + Clone>(law: L, n: usize, window: f64) -> stickslip::Result<String> {
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-8, 1e-10)?;
    // a state on the attractor: 60.0 periods from rest
    let y0 = warm_state(&chain, &mut Rodas4::new(tol), (t0, t, 60.0))?;
    let dim = chain.dim();
    let b = dim / n;
    let var = Variational::new(&chain)?;
    let mut z0 = vec![0.0; dim + dim * dim];
    z0[..dim].copy_from_slice(&y0);
    for c in 0..dim {
        z0[dim + c * dim + c] = 1.0;
    }
    let mut rv = Rodas4Variational::new(Rodas4::new(tol));
    if std::env::args().any(|a| a == "--kink-stepping") {
        rv = rv.with_kink_stepping();
    }
    rv.init(&var, t0, &z0, t0 + t)?;
    let vrel = |y: &[f64], i: usize| y[b * ((i + 1) % n) + 1] - y[b * i + 1];
    // (start time, retakes) of every step, and the crossing times
    let (mut steps, mut crossings) = (Vec::new(), Vec::new());
    let mut guard = 0usize;
    while rv.t() < t0 + t && guard < 10_000_000 {
        guard += 1;
        let (ts, before) = (rv.t(), rv.column_retakes());
        let ys = rv.state()[..dim].to_vec();
        rv.step(&var)?;
        let (te, ye) = (rv.t(), &rv.state()[..dim]);
        steps.push((ts, rv.column_retakes() - before));
        for i in 0..n {
            let (a, e) = (vrel(&ys, i), vrel(ye, i));
            if a * e < 0.0 {
                crossings.push(ts + (te - ts) * a / (a - e));
            }
        }
    }
    crossings.sort_by(f64::total_cmp);
    let ahead = |ts: f64| {
        crossings
            .iter()
            .find(|&&c| c >= ts)
            .map_or(f64::INFINITY, |c| c - ts)
    };
    let retakes: usize = steps.iter().map(|s| s.1).sum();
    let near: usize = steps
        .iter()
        .filter(|s| ahead(s.0) < window)
        .map(|s| s.1)
        .sum();
    let steps_near = steps.iter().filter(|s| ahead(s.0) < window).count();
    // the share of the period that lies less than `window` before a crossing
    let mut covered = 0.0;
    let mut prev = t0;
    for &c in &crossings {
        covered += (c - prev).min(window);
        prev = c;
    }
    Ok(format!(
        "{{\"example\": \"periodic_cost\", \"mode\": \"kinks\", \"blades\": {n}, \
         \"accepted_steps\": {}, \"column_retakes\": {retakes}, \"crossings\": {}, \
         \"window\": {window:e}, \"retakes_before_crossing\": {near}, \
         \"steps_before_crossing\": {steps_near}, \"period_share_before_crossing\": {:.4}, \
         \"kink_landings\": {}}}",
        steps.len(),
        crossings.len(),
        covered / t,
        rv.kink_landings()
    ))
}

/// Matrix-free against full monodromy on the arctangent chain, all with
/// Dopri5 (rtol 1e-10): one plain period, one full monodromy, the full
/// shooting (N ≤ 60), the Newton–Krylov shooting and the Arnoldi multipliers.
fn run_krylov(n: usize, repeat: usize, kopts: &KrylovOptions) -> stickslip::Result<String> {
    let law = Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 30.0)?;
    let (chain, t) = bench_chain(law, n, 0.05)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-10, 1e-12)?;
    // a state on the attractor: 15.0 periods from rest
    let guess = warm_state(
        &chain,
        &mut Dopri5::new(Tolerances::new(1e-8, 1e-10)?),
        (t0, t, 15.0),
    )?;
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-10)?
        .period(t)?;
    let final_only = SolveOptions::new(Output::Final);
    let (mut plain, mut full, mut shoot_full, mut shoot_kry, mut arn) =
        (vec![], vec![], vec![], vec![], vec![]);
    let (mut shoot_cd, mut arn_cd, mut products_cd, mut dim_cd, mut dy_cd) =
        (vec![], vec![], 0, 0, 0.0f64);
    let (mut products, mut newton, mut krylov_dim, mut lead_mod, mut dy, mut dmu) =
        (0, 0, 0, 0.0, f64::NAN, f64::NAN);
    let mut gmres_iterations = String::new();
    for r in 0..repeat.max(1) {
        eprintln!("periodic_cost --krylov: N = {n}, repeat {r}");
        let (s, _) = timed(|| {
            solve(
                &chain,
                &mut Dopri5::new(tol),
                &guess,
                (t0, t0 + t),
                &final_only,
            )
            .map_err(stickslip::Error::from)
        })?;
        plain.push(s);
        let (s, fd) = timed(|| monodromy(&chain, &mut Dopri5::new(tol), t0, &guess, t))?;
        full.push(s);
        let (s, kry) = timed(|| {
            shoot_krylov(&chain, &mut Dopri5::new(tol), &guess, &opts, kopts)
                .map_err(stickslip::Error::from)
        })?;
        shoot_kry.push(s);
        products = kry.products;
        newton = kry.iterations;
        gmres_iterations = format!("{:?}", kry.linear_iterations);
        let (s, lead) = timed(|| {
            leading_multipliers(
                &chain,
                &mut Dopri5::new(tol),
                t0,
                &kry.y0,
                t,
                &ArnoldiOptions::new().count(6)?.max_dim(120)?,
            )
        })?;
        arn.push(s);
        krylov_dim = lead.krylov_dim;
        lead_mod = lead.multipliers[0].norm();
        // the same with central differences for J w
        let cd = TangentProduct::CentralDifference;
        let (s, kcd) = timed(|| {
            shoot_krylov(
                &chain,
                &mut Dopri5::new(tol),
                &guess,
                &opts,
                &kopts.clone().product(cd),
            )
            .map_err(stickslip::Error::from)
        })?;
        shoot_cd.push(s);
        products_cd = kcd.products;
        dy_cd = max_abs_diff(&kcd.y0, &kry.y0);
        let (s, lcd) = timed(|| {
            leading_multipliers(
                &chain,
                &mut Dopri5::new(tol),
                t0,
                &kry.y0,
                t,
                &ArnoldiOptions::new().count(6)?.max_dim(120)?.product(cd),
            )
        })?;
        arn_cd.push(s);
        dim_cd = lcd.krylov_dim;
        if n <= 60 {
            let (s, orbit) = timed(|| {
                shoot(&chain, &mut Dopri5::new(tol), &guess, &opts).map_err(stickslip::Error::from)
            })?;
            shoot_full.push(s);
            dy = max_abs_diff(&orbit.y0, &kry.y0);
            dmu = multiplier_deviation(&lead.multipliers, &orbit.floquet.multipliers);
        }
        drop(fd);
    }
    let (p, f, k, a) = (min(&plain), min(&full), min(&shoot_kry), min(&arn));
    let (kc, ac) = (min(&shoot_cd), min(&arn_cd));
    let mut line = format!(
        "{{\"example\": \"periodic_cost\", \"mode\": \"krylov\", \"blades\": {n}, \
         \"state_dim\": {}, \"plain_s\": {p:.6}, \"full_monodromy_s\": {f:.6}, \
         \"full_monodromy_ratio\": {:.1}, \"krylov_shooting_s\": {k:.6}, \
         \"krylov_shooting_ratio\": {:.1}, \"newton_iterations\": {newton}, \
         \"products\": {products}, \"arnoldi_s\": {a:.6}, \"arnoldi_ratio\": {:.1}, \
         \"arnoldi_dim\": {krylov_dim}, \"leading_modulus\": {lead_mod:.9}, \
         \"krylov_orbit_and_arnoldi_over_full_monodromy\": {:.3}, \
         \"cd_krylov_shooting_s\": {kc:.6}, \"cd_krylov_shooting_ratio\": {:.1}, \
         \"cd_products\": {products_cd}, \"cd_orbit_vs_jacobian\": {dy_cd:.1e}, \
         \"cd_arnoldi_s\": {ac:.6}, \"cd_arnoldi_ratio\": {:.1}, \"cd_arnoldi_dim\": {dim_cd}, \
         \"cd_orbit_and_arnoldi_over_full_monodromy\": {:.3}, \"forcing\": \"{:?}\", \"gmres_iterations\": {gmres_iterations}",
        chain.dim(),
        f / p,
        k / p,
        a / p,
        (k + a) / f,
        kc / p,
        ac / p,
        (kc + ac) / f,
        kopts.forcing_term(),
    );
    if !shoot_full.is_empty() {
        let sf = min(&shoot_full);
        line += &format!(
            ", \"full_shooting_s\": {sf:.6}, \"full_shooting_ratio\": {:.1}, \
             \"orbit_difference\": {dy:.1e}, \"multiplier_difference\": {dmu:.1e}",
            sf / p
        );
    }
    Ok(line + "}")
}

/// Matrix-free against full monodromy on the stiff LuGre chain, all with
/// RODAS4 ([`Rodas4Variational`]: the full monodromy's `3N` columns, or the
/// one tangent direction of each product, through each step's own
/// factorisation), rtol 1e-10, shooting tolerance 1e-9 (above the residual's
/// integration noise, about 2 rtol): one plain period, one full monodromy, the full
/// shooting, the Newton–Krylov shooting and the Arnoldi multipliers.
fn run_krylov_lugre(
    n: usize,
    repeat: usize,
    kopts: &KrylovOptions,
    diagnose: bool,
    newton_picard: bool,
) -> stickslip::Result<String> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 1e4, 100.0, 0.0)?;
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-10, 1e-12)?;
    let rv = || Rodas4Variational::new(Rodas4::new(tol));
    // a state on the attractor: 60.0 periods from rest
    let guess = warm_state(
        &chain,
        &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
        (t0, t, 60.0),
    )?;
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-9)?
        .period(t)?;
    let final_only = SolveOptions::new(Output::Final);
    let (mut plain, mut full, mut shoot_full, mut shoot_kry, mut arn) =
        (vec![], vec![], vec![], vec![], vec![]);
    let (mut products, mut newton, mut newton_full, mut krylov_dim) = (0, 0, 0, 0);
    let (mut dy, mut dmu, mut lead_mod) = (f64::NAN, f64::NAN, f64::NAN);
    let mut gmres_iterations = String::new();
    let mut diagnosis = String::new();
    let mut np_times = vec![];
    let mut np_last: Option<Result<NewtonPicardOrbit, String>> = None;
    let mut np_fields = String::new();
    for r in 0..repeat.max(1) {
        eprintln!("periodic_cost --krylov --law lugre: N = {n}, repeat {r}");
        let (s, _) = timed(|| {
            solve(
                &chain,
                &mut Rodas4::new(tol),
                &guess,
                (t0, t0 + t),
                &final_only,
            )
            .map_err(stickslip::Error::from)
        })?;
        plain.push(s);
        let orbit_only = std::env::args().any(|a| a == "--orbit-only");
        if !orbit_only {
            let (s, _) = timed(|| monodromy(&chain, &mut rv(), t0, &guess, t))?;
            full.push(s);
            eprintln!(
                "  plain {:.3} s; full monodromy {s:.3} s",
                plain[plain.len() - 1]
            );
        }
        if newton_picard {
            let start = Instant::now();
            // Picard converges linearly (rate <= rho per step): more steps
            // than Newton's 30 are allowed; the product budget bounds it
            let res = NewtonPicardOptions::new().max_products(1200).and_then(|o| {
                shoot_newton_picard(
                    &chain,
                    &mut rv(),
                    &guess,
                    &opts.clone().max_iterations(120),
                    &o,
                )
                .map_err(|f| {
                    eprintln!("  Newton-Picard failed, residual history {:?}", f.history);
                    f.error
                })
            });
            let s = start.elapsed().as_secs_f64();
            np_times.push(s);
            match &res {
                Ok(np) => eprintln!(
                    "  Newton-Picard {s:.3} s, {} steps, {} products to the orbit, {} in all ({} sweeps), \
                     bases {:?}, Picard rates {:?}, residuals {:?}, dominant {:?}, residuals of the dominant {:?}",
                    np.iterations,
                    np.newton_products,
                    np.products,
                    np.sweeps,
                    np.basis_sizes,
                    np.picard_rates,
                    np.history,
                    &np.multipliers[..np.dominant],
                    &np.residuals[..np.dominant]
                ),
                Err(e) => eprintln!("  Newton-Picard {s:.3} s: failed: {e}"),
            }
            np_last = Some(res.map_err(|e| e.to_string()));
        }
        if let Some(Ok(np)) = &np_last {
            // an independent check at the Newton-Picard orbit: its full
            // monodromy (90 columns, Schur eigenvalues), the residual by a
            // plain RODAS4 period at rtol 1e-11, and the distance bound
            // ‖(M − I)⁻¹‖∞ ‖R‖∞ to the true zero
            let (s, m) = timed(|| monodromy(&chain, &mut rv(), t0, &np.y0, t))?;
            let fl = stickslip::periodic::Floquet::from_monodromy(&m.monodromy)?;
            let dim = chain.dim();
            let inv = (&m.monodromy - nalgebra::DMatrix::<f64>::identity(dim, dim))
                .try_inverse()
                .map(|a| {
                    (0..dim)
                        .map(|i| a.row(i).iter().map(|v| v.abs()).sum::<f64>())
                        .fold(0.0f64, f64::max)
                })
                .unwrap_or(f64::NAN);
            let tight = solve(
                &chain,
                &mut Rodas4::new(Tolerances::new(1e-11, 1e-13)?),
                &np.y0,
                (t0, t0 + t),
                &final_only,
            )?;
            let r_tight = tight
                .last_state()
                .map_or(f64::NAN, |z| max_abs_diff(z, &np.y0));
            let dom = &np.multipliers[..np.dominant];
            let outside = fl.multipliers.iter().filter(|m| m.norm() > 0.5).count();
            eprintln!(
                "  full monodromy at the Newton-Picard orbit {s:.3} s: leading |mu| {:.9}, {outside} outside 0.5, \
                 Ritz vs Schur {:.1e}, ||(M-I)^-1||inf {inv:.3}, residual at rtol 1e-11 {r_tight:.1e}, \
                 multipliers outside 0.5 {:?}",
                fl.max_modulus(),
                multiplier_deviation(dom, &fl.multipliers),
                &fl.multipliers[..outside.min(fl.multipliers.len())]
            );
        }
        let (s, kry) = timed(|| {
            shoot_krylov(&chain, &mut rv(), &guess, &opts, kopts).map_err(stickslip::Error::from)
        })?;
        shoot_kry.push(s);
        eprintln!(
            "  Newton-Krylov {s:.3} s, {} products, GMRES {:?}, forcing {:?}, residuals {:?}",
            kry.products, kry.linear_iterations, kry.forcing_terms, kry.history
        );
        gmres_iterations = format!("{:?}", kry.linear_iterations);
        products = kry.products;
        newton = kry.iterations;
        let (s, lead) = timed(|| {
            leading_multipliers(
                &chain,
                &mut rv(),
                t0,
                &kry.y0,
                t,
                &ArnoldiOptions::new().count(6)?.max_dim(120)?,
            )
        })?;
        arn.push(s);
        krylov_dim = lead.krylov_dim;
        lead_mod = lead.multipliers[0].norm();
        eprintln!("  Arnoldi {s:.3} s, dimension {krylov_dim}, leading |mu| {lead_mod:.9}");
        if orbit_only {
            eprintln!(
                "  orbit only: plain {:.3} s, Newton-Krylov {:.3} s ({:.1} plain periods), {} products, \
                 y0[..3] {:?}",
                plain[plain.len() - 1],
                shoot_kry[shoot_kry.len() - 1],
                shoot_kry[shoot_kry.len() - 1] / plain[plain.len() - 1],
                kry.products,
                &kry.y0[..3]
            );
            continue;
        }
        let (s, orbit) =
            timed(|| shoot(&chain, &mut rv(), &guess, &opts).map_err(stickslip::Error::from))?;
        shoot_full.push(s);
        newton_full = orbit.iterations;
        dy = max_abs_diff(&orbit.y0, &kry.y0);
        dmu = multiplier_deviation(&lead.multipliers, &orbit.floquet.multipliers);
        eprintln!("  full shooting {s:.3} s; orbit {dy:.1e}, multipliers {dmu:.1e}");
        match &np_last {
            Some(Ok(np)) => {
                let dom = &np.multipliers[..np.dominant];
                let full_outside = orbit
                    .floquet
                    .multipliers
                    .iter()
                    .filter(|m| m.norm() > 0.5)
                    .count();
                np_fields = format!(
                    ", \"np_newton_steps\": {}, \"np_newton_products\": {}, \"np_products\": {}, \
                     \"np_sweeps\": {}, \"np_basis\": {}, \"np_dominant\": {}, \
                     \"np_full_multipliers_outside_rho\": {full_outside}, \
                     \"np_leading_modulus\": {:.9}, \"np_orbit_difference\": {:.1e}, \
                     \"np_multiplier_difference\": {:.1e}, \"np_vs_arnoldi\": {:.1e}",
                    np.iterations,
                    np.newton_products,
                    np.products,
                    np.sweeps,
                    np.basis_sizes.last().copied().unwrap_or(0),
                    np.dominant,
                    dom.first().map_or(f64::NAN, |m| m.norm()),
                    max_abs_diff(&orbit.y0, &np.y0),
                    multiplier_deviation(dom, &orbit.floquet.multipliers),
                    multiplier_deviation(&lead.multipliers, dom),
                );
                eprintln!("  Newton-Picard vs full{np_fields}");
            }
            Some(Err(e)) => np_fields = format!(", \"np_error\": {:?}", e),
            None => {}
        }
        if diagnose && r == 0 {
            // the multiplier deviation: Ritz tolerance 100x tighter, or the
            // tangent solves 10x tighter (same orbit, same Krylov start)
            let tight_ritz = leading_multipliers(
                &chain,
                &mut rv(),
                t0,
                &kry.y0,
                t,
                &ArnoldiOptions::new()
                    .count(6)?
                    .max_dim(160)?
                    .tolerance(1e-11)?,
            )?;
            let tol11 = Tolerances::new(1e-11, 1e-13)?;
            let tight_tangent = leading_multipliers(
                &chain,
                &mut Rodas4Variational::new(Rodas4::new(tol11)),
                t0,
                &kry.y0,
                t,
                &ArnoldiOptions::new().count(6)?.max_dim(120)?,
            )?;
            let full = &orbit.floquet.multipliers;
            diagnosis = format!(
                ", \"ritz_tol_1e-11_dim\": {}, \"ritz_tol_1e-11_vs_full\": {:.1e},                  \"ritz_tol_1e-11_vs_default\": {:.1e}, \"tangent_rtol_1e-11_dim\": {},                  \"tangent_rtol_1e-11_vs_full\": {:.1e}, \"tangent_rtol_1e-11_vs_default\": {:.1e}",
                tight_ritz.krylov_dim,
                multiplier_deviation(&tight_ritz.multipliers, full),
                multiplier_deviation(&tight_ritz.multipliers, &lead.multipliers),
                tight_tangent.krylov_dim,
                multiplier_deviation(&tight_tangent.multipliers, full),
                multiplier_deviation(&tight_tangent.multipliers, &lead.multipliers),
            );
            eprintln!("  diagnosis{diagnosis}");
        }
    }
    if full.is_empty() {
        // --orbit-only
        let (p, k, a) = (min(&plain), min(&shoot_kry), min(&arn));
        return Ok(format!(
            "{{\"example\": \"periodic_cost\", \"mode\": \"krylov-orbit\", \"law\": \"lugre\", \
             \"blades\": {n}, \"plain_s\": {p:.6}, \"krylov_shooting_s\": {k:.6}, \
             \"krylov_shooting_ratio\": {:.1}, \"newton_iterations\": {newton}, \
             \"products\": {products}, \"arnoldi_s\": {a:.6}, \
             \"leading_modulus\": {lead_mod:.9}, \"forcing\": \"{:?}\", \"gmres_iterations\": {gmres_iterations}}}",
            k / p,
            kopts.forcing_term(),
        ));
    }
    let (p, f, k, a, sf) = (
        min(&plain),
        min(&full),
        min(&shoot_kry),
        min(&arn),
        min(&shoot_full),
    );
    if newton_picard {
        let t_np = min(&np_times);
        np_fields = format!(
            ", \"np_s\": {t_np:.6}, \"np_ratio\": {:.1}, \"np_over_full_shooting\": {:.3}, \
             \"np_over_krylov_and_arnoldi\": {:.3}{np_fields}",
            t_np / p,
            t_np / sf,
            t_np / (k + a)
        );
    }
    Ok(format!(
        "{{\"example\": \"periodic_cost\", \"mode\": \"krylov\", \"law\": \"lugre\", \
         \"integrator\": \"Rodas4Variational\", \"blades\": {n}, \"state_dim\": {}, \
         \"plain_s\": {p:.6}, \"full_monodromy_s\": {f:.6}, \"full_monodromy_ratio\": {:.1}, \
         \"full_shooting_s\": {sf:.6}, \"full_shooting_ratio\": {:.1}, \
         \"full_newton_iterations\": {newton_full}, \"krylov_shooting_s\": {k:.6}, \
         \"krylov_shooting_ratio\": {:.1}, \"newton_iterations\": {newton}, \
         \"products\": {products}, \"arnoldi_s\": {a:.6}, \"arnoldi_ratio\": {:.1}, \
         \"arnoldi_dim\": {krylov_dim}, \"leading_modulus\": {lead_mod:.9}, \
         \"krylov_shooting_over_full_shooting\": {:.3}, \
         \"krylov_orbit_and_arnoldi_over_full_monodromy\": {:.3}, \
         \"orbit_difference\": {dy:.1e}, \"multiplier_difference\": {dmu:.1e}, \"forcing\": \"{:?}\", \"gmres_iterations\": {gmres_iterations}{diagnosis}{np_fields}}}",
        chain.dim(),
        f / p,
        sf / p,
        k / p,
        a / p,
        k / sf,
        (k + a) / f,
        kopts.forcing_term(),
    ))
}

/// The monodromy paths of the accuracy study.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Path {
    /// The straddling default (main's path).
    Straddling,
    /// Kink stepping, the columns' own error test.
    Kinks,
    /// Kink stepping, the columns without error test (internal
    /// differentiation of the state's steps).
    KinksInternal,
    /// Straddling steps, the columns without error test.
    StraddlingInternal,
}

impl Path {
    fn name(self) -> &'static str {
        match self {
            Path::Straddling => "straddling",
            Path::Kinks => "kinks",
            Path::KinksInternal => "kinks_internal",
            Path::StraddlingInternal => "straddling_internal",
        }
    }
    fn integrator(self, tol: Tolerances) -> Rodas4Variational {
        let r = Rodas4Variational::new(Rodas4::new(tol));
        match self {
            Path::Straddling => r,
            Path::Kinks => r.with_kink_stepping(),
            Path::KinksInternal => r.with_kink_stepping().without_column_error_test(),
            Path::StraddlingInternal => r.without_column_error_test(),
        }
    }
}

/// Dopri5 on the full variational system (error control over every column),
/// without the stiffness stop: the accuracy study's independent reference.
fn dopri_reference(rtol: f64) -> stickslip::Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(rtol, rtol * 1e-2)?).stiffness_test(None))
}

/// `--accuracy` (LuGre): the monodromy of every path at several tolerances
/// against Dopri5 at `ref_rtol` (and at 10× `ref_rtol`, for the reference's own
/// error), with the wall time against one plain RODAS4 period at rtol 1e-8.
fn run_accuracy<L: FrictionLaw + Clone>(
    law: L,
    n: usize,
    rtols: &[f64],
    ref_rtol: f64,
) -> stickslip::Result<String> {
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-8, 1e-10)?;
    let y0 = warm_state(&chain, &mut Rodas4::new(tol), (t0, t, 60.0))?;
    let final_only = SolveOptions::new(Output::Final);
    let (plain_s, tr) = timed(|| {
        solve(
            &chain,
            &mut Rodas4::new(tol),
            &y0,
            (t0, t0 + t),
            &final_only,
        )
        .map_err(stickslip::Error::from)
    })?;
    let (ref_s, reference) =
        timed(|| monodromy(&chain, &mut dopri_reference(ref_rtol)?, t0, &y0, t))?;
    let reference = reference.monodromy;
    let loose = monodromy(&chain, &mut dopri_reference(10.0 * ref_rtol)?, t0, &y0, t)?.monodromy;
    let scale = reference.norm();
    let mut lines = vec![format!(
        "{{\"example\": \"periodic_cost\", \"mode\": \"accuracy\", \"blades\": {n}, \
         \"plain_s\": {plain_s:.6}, \"plain_steps\": {}, \"reference\": \"dopri5\", \
         \"reference_rtol\": {ref_rtol:e}, \"reference_s\": {ref_s:.3}, \
         \"reference_vs_10x_looser\": {:.1e}}}",
        tr.stats.accepted,
        (&loose - &reference).norm() / scale
    )];
    for &rtol in rtols {
        let tol = Tolerances::new(rtol, rtol * 1e-2)?;
        for path in [
            Path::Straddling,
            Path::Kinks,
            Path::KinksInternal,
            Path::StraddlingInternal,
        ] {
            let mut r = path.integrator(tol);
            let (s, m) = timed(|| monodromy(&chain, &mut r, t0, &y0, t))?;
            let e = (&m.monodromy - &reference).norm() / scale;
            lines.push(format!(
                "{{\"mode\": \"accuracy\", \"blades\": {n}, \"path\": \"{}\", \"rtol\": {rtol:e}, \
                 \"error\": {e:.2e}, \"steps\": {}, \"retakes\": {}, \"landings\": {}, \
                 \"grouped\": {}, \"floored\": {}, \"fallbacks\": {}, \
                 \"wall_s\": {s:.4}, \"ratio\": {:.1}}}",
                path.name(),
                Stepper::stats(&r).accepted,
                r.column_retakes(),
                r.kink_landings(),
                r.kink_landing_counts().grouped,
                r.kink_landing_counts().floored,
                r.kink_landing_counts().fallbacks,
                s / plain_s
            ));
        }
    }
    Ok(lines.join("\n"))
}

/// `--local-errors` (LuGre): one monodromy of `path` at rtol 1e-8 stepped by
/// hand; each step's columns are integrated again from the step's start by
/// Dopri5 at rtol 1e-12 (local reference), and each step's local column error
/// `E_k` is carried to the period's end by `M Φ_k⁻¹` (`M` a Dopri5 monodromy
/// at 1e-11, `Φ_k` the columns at the step's end). Steps are classed as
/// landed on a kink, first after a landing, straddling a crossing (sign
/// change of an indicator over the step, not landed), with a double crossing
/// seen on the dense output (16 samples) and plain. Prints per class the
/// number of steps, the norm of the summed carried errors and the sum of
/// their norms (relative to `‖M‖`), and the same for the state's local error.
fn run_local_errors<L: FrictionLaw + Clone>(
    law: L,
    n: usize,
    path: Path,
    rtol: f64,
) -> stickslip::Result<String> {
    use nalgebra::DMatrix;
    use stickslip::system::OdeJacobian;
    let (chain, t) = bench_chain(law, n, 0.02)?;
    let t0 = 0.3;
    let tol = Tolerances::new(1e-8, 1e-10)?;
    let y0 = warm_state(&chain, &mut Rodas4::new(tol), (t0, t, 60.0))?;
    let dim = chain.dim();
    let reference = monodromy(&chain, &mut dopri_reference(1e-11)?, t0, &y0, t)?.monodromy;
    let scale = reference.norm();
    let var = Variational::new(&chain)?;
    let mut z0 = vec![0.0; dim + dim * dim];
    z0[..dim].copy_from_slice(&y0);
    for c in 0..dim {
        z0[dim + c * dim + c] = 1.0;
    }
    let mut rv = path.integrator(Tolerances::new(rtol, rtol * 1e-2)?);
    rv.init(&var, t0, &z0, t0 + t)?;
    let kinks = chain.jacobian_kinks();
    const CLASSES: [&str; 5] = ["landed", "after_landing", "straddling", "double", "plain"];
    let mut sums = vec![DMatrix::<f64>::zeros(dim, dim); CLASSES.len()];
    let mut norm_sums = [0.0f64; 5];
    let mut counts = [0usize; 5];
    let mut state_err = [0.0f64; 5];
    let mut worst = vec![(0.0f64, 0.0f64, 0usize); 0];
    let mut prev_landed = false;
    let mut steps_log = Vec::new();
    let mut zbuf = vec![0.0; dim + dim * dim];
    let local_opts = SolveOptions::new(Output::Final);
    let mut guard = 0usize;
    while rv.t() < t0 + t && guard < 1_000_000 {
        guard += 1;
        let z_prev = rv.state().to_vec();
        let landings = rv.kink_landings();
        rv.step(&var)?;
        let (tp, tn) = (rv.t_prev(), rv.t());
        if tn <= tp {
            continue;
        }
        let landed = rv.kink_landings() > landings;
        // crossings over the step: sign changes between the ends, and on
        // 16 samples of the dense output
        let (mut straddles, mut double) = (false, false);
        for k in 0..kinks {
            let mut changes = 0;
            let mut g_prev = chain.jacobian_kink(k, tp, &z_prev[..dim]);
            for i in 1..=16 {
                let ti = tp + (tn - tp) * f64::from(i) / 16.0;
                rv.interpolate(ti, &mut zbuf)?;
                let g = chain.jacobian_kink(k, ti, &zbuf[..dim]);
                if g * g_prev < 0.0 {
                    changes += 1;
                }
                if g != 0.0 {
                    g_prev = g;
                }
            }
            let g_end = chain.jacobian_kink(k, tn, &rv.state()[..dim]);
            let g_start = chain.jacobian_kink(k, tp, &z_prev[..dim]);
            if g_start * g_end < 0.0 && !landed {
                straddles = true;
            }
            if changes >= 2 {
                double = true;
            }
        }
        let class = if double {
            3
        } else if straddles {
            2
        } else if landed {
            0
        } else if prev_landed {
            1
        } else {
            4
        };
        prev_landed = landed;
        // the reference step map S_k from identity columns at the step's
        // start; E_k = Φ_k − S_k Φ_{k−1}
        let mut zi = vec![0.0; dim + dim * dim];
        zi[..dim].copy_from_slice(&z_prev[..dim]);
        for c in 0..dim {
            zi[dim + c * dim + c] = 1.0;
        }
        let local = solve(
            &var,
            &mut dopri_reference(1e-12)?,
            &zi,
            (tp, tn),
            &local_opts,
        )?;
        let z_loc = local.last_state().unwrap_or_default();
        let s_ref = DMatrix::from_column_slice(dim, dim, &z_loc[dim..]);
        let z_new = rv.state();
        let phi_prev = DMatrix::from_column_slice(dim, dim, &z_prev[dim..]);
        let e = DMatrix::from_column_slice(dim, dim, &z_new[dim..]) - &s_ref * phi_prev;
        state_err[class] += z_new[..dim]
            .iter()
            .zip(&z_loc[..dim])
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        counts[class] += 1;
        steps_log.push((tp, class, e, s_ref));
    }
    // carried to the period's end by the reference step maps of the later
    // steps (backwards): Φ_K − P_0 Φ_0 = Σ_k P_k E_k exactly
    let mut p = DMatrix::<f64>::identity(dim, dim);
    let mut p0 = DMatrix::<f64>::identity(dim, dim);
    for (tp, class, e, s_ref) in steps_log.iter().rev() {
        let carried = &p * e;
        let c = carried.norm() / scale;
        sums[*class] += &carried;
        norm_sums[*class] += c;
        worst.push((c, *tp, *class));
        p = &p * s_ref;
        p0 = p.clone();
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    let total: DMatrix<f64> = sums.iter().fold(DMatrix::zeros(dim, dim), |a, s| a + s);
    let m_end = DMatrix::from_column_slice(dim, dim, &rv.state()[dim..]);
    let mut line = format!(
        "{{\"mode\": \"local_errors\", \"blades\": {n}, \"path\": \"{}\", \"rtol\": {rtol:e}, \
         \"steps\": {}, \"landings\": {}, \"retakes\": {}, \"global_error\": {:.2e}, \
         \"sum_of_carried_local_errors\": {:.2e}, \"state_error_part\": {:.2e}",
        path.name(),
        guard,
        rv.kink_landings(),
        rv.column_retakes(),
        (&m_end - &reference).norm() / scale,
        total.norm() / scale,
        (&p0 - &reference).norm() / scale
    );
    for (i, name) in CLASSES.iter().enumerate() {
        line += &format!(
            ", \"{name}\": {{\"steps\": {}, \"carried\": {:.2e}, \"sum_of_norms\": {:.2e}, \
             \"state_local_max_sum\": {:.2e}}}",
            counts[i],
            sums[i].norm() / scale,
            norm_sums[i],
            state_err[i]
        );
    }
    let top: Vec<String> = worst
        .iter()
        .take(12)
        .map(|(c, tp, k)| format!("[{tp:.6}, {c:.2e}, \"{}\"]", CLASSES[*k]))
        .collect();
    line += &format!(", \"largest\": [{}]}}", top.join(", "));
    Ok(line)
}

fn main() -> ExitCode {
    let mut sizes = vec![6usize, 12, 30];
    let mut repeat = 3usize;
    let mut lugre = false;
    let mut krylov = false;
    let mut profile = None;
    let mut kinks = false;
    let mut diagnose = false;
    let mut accuracy = false;
    let mut local_errors = None;
    let mut rtols = vec![1e-7, 1e-8, 1e-9];
    let mut ref_rtol = 1e-11;
    let mut rtols_given = false;
    let mut newton_picard = false;
    let mut kopts = KrylovOptions::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--help" | "-h" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            "--n" => match args.next().map(|v| {
                v.split(',')
                    .map(str::parse)
                    .collect::<Result<Vec<usize>, _>>()
            }) {
                Some(Ok(v)) if !v.is_empty() && v.iter().all(|&n| (3..=400).contains(&n)) => {
                    sizes = v
                }
                _ => {
                    eprintln!("error: --n takes sizes between 3 and 400, e.g. 6,12,30");
                    return ExitCode::FAILURE;
                }
            },
            "--krylov" => krylov = true,
            "--kinks" => kinks = true,
            "--accuracy" => accuracy = true,
            "--local-errors" => match args.next().as_deref() {
                Some("straddling") => local_errors = Some(Path::Straddling),
                Some("kinks") => local_errors = Some(Path::Kinks),
                Some("kinks-internal") => local_errors = Some(Path::KinksInternal),
                Some("straddling-internal") => local_errors = Some(Path::StraddlingInternal),
                _ => {
                    eprintln!("error: --local-errors takes straddling, kinks, kinks-internal or straddling-internal");
                    return ExitCode::FAILURE;
                }
            },
            "--rtols" => match args.next().map(|v| {
                v.split(',')
                    .map(str::parse)
                    .collect::<Result<Vec<f64>, _>>()
            }) {
                Some(Ok(v)) if !v.is_empty() && v.iter().all(|&r| (1e-13..1e-2).contains(&r)) => {
                    rtols = v;
                    rtols_given = true;
                }
                _ => {
                    eprintln!("error: --rtols takes tolerances in [1e-13, 1e-2), e.g. 1e-7,1e-8");
                    return ExitCode::FAILURE;
                }
            },
            "--ref-rtol" => match args.next().map(|v| v.parse::<f64>()) {
                Some(Ok(r)) if (1e-13..1e-6).contains(&r) => ref_rtol = r,
                _ => {
                    eprintln!("error: --ref-rtol takes a tolerance in [1e-13, 1e-6)");
                    return ExitCode::FAILURE;
                }
            },
            "--diagnose" => diagnose = true,
            "--orbit-only" => {} // read by run_krylov_lugre
            "--newton-picard" => newton_picard = true,
            "--forcing" => match args.next().as_deref().map(|f| match f {
                "ew" => KrylovOptions::new().eisenstat_walker(0.9, 0.9),
                _ => f
                    .parse::<f64>()
                    .map_err(|_| stickslip::Error::InvalidParameter {
                        name: "forcing",
                        value: f64::NAN,
                        reason: "ew or a number",
                    })
                    .and_then(|eta| KrylovOptions::new().linear_tolerance(eta)),
            }) {
                Some(Ok(k)) => kopts = k,
                _ => {
                    eprintln!("error: --forcing takes ew or a fixed GMRES tolerance in (0, 1)");
                    return ExitCode::FAILURE;
                }
            },
            "--kink-stepping" => {} // read by run_kinks and run_profile
            "--profile" => match args.next().as_deref() {
                Some("interleaved") => profile = Some(ColumnSolve::Interleaved),
                Some("one-at-a-time") => profile = Some(ColumnSolve::OneAtATime),
                Some("block-factors") => profile = Some(ColumnSolve::BlockFactors),
                _ => {
                    eprintln!("error: --profile takes interleaved, one-at-a-time or block-factors");
                    return ExitCode::FAILURE;
                }
            },
            "--law" => match args.next().as_deref() {
                Some("arctangent") => lugre = false,
                Some("lugre") => lugre = true,
                _ => {
                    eprintln!("error: --law takes arctangent or lugre");
                    return ExitCode::FAILURE;
                }
            },
            "--repeat" => match args.next().map(|v| v.parse::<usize>()) {
                Some(Ok(r)) if (1..=100).contains(&r) => repeat = r,
                _ => {
                    eprintln!("error: --repeat takes 1..=100");
                    return ExitCode::FAILURE;
                }
            },
            other => {
                eprintln!("error: unknown argument {other}\n{USAGE}");
                return ExitCode::FAILURE;
            }
        }
    }
    for n in sizes {
        let lugre_law = || {
            LuGre::new(
                Stribeck::new(0.4, 0.3, 0.05, 2.0).expect("valid"),
                1e4,
                100.0,
                0.0,
            )
        };
        let arctangent_law =
            || Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0).expect("valid"), 30.0);
        let result = if accuracy {
            lugre_law().and_then(|law| run_accuracy(law, n, &rtols, ref_rtol))
        } else if let Some(path) = local_errors {
            let rtol = if rtols_given { rtols[0] } else { 1e-8 };
            lugre_law().and_then(|law| run_local_errors(law, n, path, rtol))
        } else if kinks {
            lugre_law().and_then(|law| run_kinks(law, n, 1e-3))
        } else if let Some(how) = profile {
            if lugre {
                lugre_law().and_then(|law| run_profile(law, n, how))
            } else {
                arctangent_law().and_then(|law| run_profile(law, n, how))
            }
        } else if krylov && lugre {
            run_krylov_lugre(n, repeat, &kopts, diagnose, newton_picard)
        } else if krylov {
            run_krylov(n, repeat, &kopts)
        } else if lugre {
            lugre_law().and_then(|law| run(law, n, repeat, false))
        } else {
            arctangent_law().and_then(|law| run(law, n, repeat, true))
        };
        match result {
            Ok(line) => println!("{line}"),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

//! Cost per branch point of the continuation of hybrid (stick–slip) orbits
//! with the two parameter columns of `periodic::OrbitFamily`: the
//! variational equation in ω with its jumps at the switches
//! (`ParameterColumn::Variational`, one more column of the monodromy
//! integration) against central differences of the end state
//! (`ParameterColumn::CentralDifference`, two more integrations per
//! Jacobian), in one run.
//!
//! System: the set-valued friction oscillator of `tests/periodic_hybrid.rs`
//! (the paper's eq. 6 with the Coulomb–Stribeck law), continued in ω from
//! 0.55 (two stick phases per period) to 0.75 (pure slip) with the test's
//! settings (Dopri5 rtol 1e-12). Each column runs `continue_branch` (the
//! corrector, where the column is used) and `continue_hybrid` (the branch plus
//! the stick-phase counts and the bisection of the change, which shoot at
//! fixed ω and do not use the column), alternately, `rounds` times (2, or 1
//! with `--quick`); the minimum wall time of each is reported. The last line
//! of stdout is one JSON line.
//!
//! ```text
//! cargo run --release --example hybrid_column_cost
//! ```

mod support;

use std::f64::consts::PI;
use std::time::Instant;

use stickslip::analysis::steady::{steady_state, SteadyOptions};
use stickslip::continuation::{continue_branch, ContinuationSettings};
use stickslip::integrate::{Dopri5, Tolerances};
use stickslip::periodic::{continue_hybrid, OrbitFamily, ParameterColumn};
use stickslip::system::OdeSystem;
use support::set_valued_forced::{oscillator, Forced};
use support::Cli;

/// One column's measurements.
#[derive(Debug, Default, Clone)]
struct Run {
    branch_s: f64,
    hybrid_s: f64,
    points: usize,
    corrector_iterations: usize,
    change: f64,
}

fn run() -> support::Result<()> {
    let Some(cli) = Cli::from_env(
        "hybrid_column_cost",
        "cost per branch point: analytic vs central-difference parameter column (hybrid orbits)",
    )?
    else {
        return Ok(());
    };
    let (w0, w1) = (0.55, 0.75);
    let tol = Tolerances::new(1e-12, 1e-14)?;
    let osc = oscillator(w0)?;
    let st = steady_state(
        &osc,
        &mut Dopri5::new(tol),
        &osc.rest_state(),
        0.0,
        &SteadyOptions::new(2.0 * PI / w0)?
            .tolerance(1e-9)?
            .max_periods(2000),
    )?;
    let x0 = st.y[..2].to_vec();
    let settings = ContinuationSettings::new((w0, w1), 0.02)?
        .step_bounds(1e-5, 0.05)?
        .tolerance(1e-9)?
        .max_points(200)
        .max_turn(0.5)?;
    let rounds = if cli.quick { 1 } else { 2 };
    let columns = [
        ParameterColumn::CentralDifference,
        ParameterColumn::Variational,
    ];
    let mut best: [Option<Run>; 2] = [None, None];
    for round in 0..rounds {
        for (c, &column) in columns.iter().enumerate() {
            let family = || -> stickslip::Result<_> {
                Ok(
                    OrbitFamily::new(Forced::new(w0)?, Dopri5::new(tol), 1, 0.0)?
                        .parameter_column(column),
                )
            };
            let mut f = family()?;
            let s = Instant::now();
            let branch = continue_branch(&mut f, &x0, w0, &settings)?;
            let branch_s = s.elapsed().as_secs_f64();
            if f.parameter_column_used() != Some(column) {
                return Err(
                    format!("{column:?} asked, {:?} used", f.parameter_column_used()).into(),
                );
            }
            let mut f = family()?;
            let s = Instant::now();
            let hb = continue_hybrid(&mut f, &x0, w0, &settings, 1e-6)?;
            let hybrid_s = s.elapsed().as_secs_f64();
            let r = Run {
                branch_s,
                hybrid_s,
                points: branch.points.len(),
                corrector_iterations: branch.points.iter().map(|p| p.iterations).sum(),
                change: hb.changes.first().map_or(f64::NAN, |ch| ch.p),
            };
            eprintln!(
                "round {round} {column:?}: branch {branch_s:.3} s ({} points, {} corrector \
                 iterations), continue_hybrid {hybrid_s:.3} s, change at ω = {:.7}",
                r.points, r.corrector_iterations, r.change
            );
            let b = &mut best[c];
            match b {
                Some(old) => {
                    old.branch_s = old.branch_s.min(r.branch_s);
                    old.hybrid_s = old.hybrid_s.min(r.hybrid_s);
                }
                None => *b = Some(r),
            }
        }
    }
    let [Some(cd), Some(var)] = best else {
        return Err("no run".into());
    };
    let per = |r: &Run| r.branch_s / r.points as f64;
    println!(
        "{{\"example\": \"hybrid_column_cost\", \"rounds\": {rounds}, \
         \"cd_points\": {}, \"cd_corrector_iterations\": {}, \"cd_branch_s\": {:.4}, \
         \"cd_per_point_s\": {:.5}, \"cd_hybrid_s\": {:.4}, \"cd_change\": {:.7}, \
         \"var_points\": {}, \"var_corrector_iterations\": {}, \"var_branch_s\": {:.4}, \
         \"var_per_point_s\": {:.5}, \"var_hybrid_s\": {:.4}, \"var_change\": {:.7}, \
         \"per_point_ratio_cd_over_var\": {:.2}, \"hybrid_ratio_cd_over_var\": {:.2}}}",
        cd.points,
        cd.corrector_iterations,
        cd.branch_s,
        per(&cd),
        cd.hybrid_s,
        cd.change,
        var.points,
        var.corrector_iterations,
        var.branch_s,
        per(&var),
        var.hybrid_s,
        var.change,
        per(&cd) / per(&var),
        cd.hybrid_s / var.hybrid_s,
    );
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

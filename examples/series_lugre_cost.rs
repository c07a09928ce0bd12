//! Per-step cost of Rodas5p on the series-LuGre ring of model form (iv)
//! (`presets::disk_series_lugre`, 60 dofs, 150 states): the block-cyclic-
//! tridiagonal LU of the cell layout (blocks of 5: blade, node, bristle)
//! against the dense 150 × 150 LU on the same system, same tolerances, same
//! span from rest. The two runs are interleaved `--repeat` times (the
//! machine is shared; the ratio of medians from one run is what counts).
//!
//! ```text
//! cargo run --release --example series_lugre_cost -- [--t-end 20] [--repeat 3]
//! cargo run --release --example series_lugre_cost -- --solver block|dense   # one solver only
//! ```
//!
//! Prints one line per run and a JSON line: median wall time per accepted
//! step of each solver, their ratio dense/block, the step counts and the
//! relative difference of the final states. On a loaded machine wall time
//! is mostly waiting: `--solver block` and `--solver dense` run one solver
//! only, to be timed as processes (`/usr/bin/time -f %U`, CPU seconds).

use std::process::ExitCode;
use std::time::Instant;

use stickslip::integrate::{LinearSolver, Rodas5p};
use stickslip::prelude::*;
use stickslip::presets::{self, SERIES_NODE_MASS};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn run() -> Result<(), String> {
    let mut t_end: f64 = 20.0;
    let mut repeat = 3usize;
    let mut only: Option<LinearSolver> = None;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--t-end" => t_end = value()?.parse().map_err(|e| format!("--t-end: {e}"))?,
            "--repeat" => repeat = value()?.parse().map_err(|e| format!("--repeat: {e}"))?,
            "--solver" => {
                only = Some(match value()?.as_str() {
                    "block" => LinearSolver::Auto,
                    "dense" => LinearSolver::Dense,
                    other => return Err(format!("--solver block|dense, not `{other}`")),
                })
            }
            "-h" | "--help" => {
                println!(
                    "series_lugre_cost [--t-end T (20)] [--repeat K (3)] [--solver block|dense]"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    if !(t_end > 0.0 && t_end.is_finite()) || repeat == 0 {
        return Err("--t-end must be positive and --repeat at least 1".into());
    }
    // 1-ND case (c) of the study, its tolerances (examples/support/model_forms.rs)
    let sys = presets::disk_series_lugre(1, 0.56, SERIES_NODE_MASS).map_err(|e| e.to_string())?;
    let tol = Tolerances::new(1e-7, 1e-9).map_err(|e| e.to_string())?;
    let y0 = sys.rest_state();
    let opts = SolveOptions::new(Output::Final);
    let (mut block_t, mut dense_t) = (Vec::new(), Vec::new());
    let (mut steps, mut diff) = ((0, 0), 0.0);
    for k in 0..repeat {
        let per_step = |solver: LinearSolver| -> Result<(f64, usize, Vec<f64>), String> {
            let mut rodas = Rodas5p::new(tol).with_linear_solver(solver);
            let start = Instant::now();
            let traj =
                solve(&sys, &mut rodas, &y0, (0.0, t_end), &opts).map_err(|e| e.to_string())?;
            let secs = start.elapsed().as_secs_f64();
            let n = traj.stats.accepted;
            eprintln!(
                "run {k}: {solver:?}: {n} accepted steps, {:.3} s, {:.1} µs/step",
                secs,
                1e6 * secs / n as f64
            );
            Ok((
                secs / n as f64,
                n,
                traj.last_state().unwrap_or(&[]).to_vec(),
            ))
        };
        if let Some(solver) = only {
            let (t, n, _) = per_step(solver)?;
            println!(
                "{{\"solver\": \"{solver:?}\", \"steps\": {n}, \"us_per_step_wall\": {:.2}}}",
                1e6 * t
            );
            continue;
        }
        let (tb, nb, yb) = per_step(LinearSolver::Auto)?;
        let (td, nd, yd) = per_step(LinearSolver::Dense)?;
        block_t.push(tb);
        dense_t.push(td);
        steps = (nb, nd);
        let scale = yd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        diff = yb
            .iter()
            .zip(&yd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / scale;
    }
    if only.is_some() {
        return Ok(());
    }
    let (b, d) = (median(&mut block_t), median(&mut dense_t));
    println!(
        "{{\"t_end\": {t_end}, \"repeat\": {repeat}, \"block_us_per_step\": {:.2}, \
         \"dense_us_per_step\": {:.2}, \"ratio_dense_over_block\": {:.2}, \
         \"steps_block\": {}, \"steps_dense\": {}, \"final_state_rel_diff\": {diff:.3e}}}",
        1e6 * b,
        1e6 * d,
        d / b,
        steps.0,
        steps.1
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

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
//!
//! `--per-period` is the cost probe of one case of the study: the block
//! solver only, from rest to `--t-end`, printing per excitation period
//! `T = 2π/ω` the accepted and rejected steps, the smallest and median
//! accepted step, the wall time and, at the step ends, the largest bristle
//! velocity (node → next blade), blade-pair velocity and bristle load
//! `σ0|z|/f_s` (1 at breakaway) over the contacts, and a JSON summary. `--nd`, `--ratio`
//! (default 1-ND case (c), 0.56), `--rtol`, `--atol` (the study's 10⁻⁷,
//! 10⁻⁹) and `--node-mass` select the case and the tolerances, so that the
//! steps per period of the tolerances and of the node mass can be compared:
//!
//! ```text
//! cargo run --release --example series_lugre_cost -- --per-period --nd 1 --ratio 1.0 --t-end 60
//! ```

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
    let mut probe = Probe {
        nd: 1,
        ratio: 0.56,
        rtol: 1e-7,
        atol: 1e-9,
        node_mass: SERIES_NODE_MASS,
    };
    let mut per_period = false;
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        let num = |v: String| v.parse::<f64>().map_err(|e| format!("{flag}: {e}"));
        match flag.as_str() {
            "--t-end" => t_end = value()?.parse().map_err(|e| format!("--t-end: {e}"))?,
            "--repeat" => repeat = value()?.parse().map_err(|e| format!("--repeat: {e}"))?,
            "--per-period" => per_period = true,
            "--nd" => probe.nd = value()?.parse().map_err(|e| format!("--nd: {e}"))?,
            "--ratio" => probe.ratio = num(value()?)?,
            "--rtol" => probe.rtol = num(value()?)?,
            "--atol" => probe.atol = num(value()?)?,
            "--node-mass" => probe.node_mass = num(value()?)?,
            "--solver" => {
                only = Some(match value()?.as_str() {
                    "block" => LinearSolver::Auto,
                    "dense" => LinearSolver::Dense,
                    other => return Err(format!("--solver block|dense, not `{other}`")),
                })
            }
            "-h" | "--help" => {
                println!(
                    "series_lugre_cost [--t-end T (20)] [--repeat K (3)] [--solver block|dense]\n\
                     series_lugre_cost --per-period [--t-end T] [--nd N (1)] [--ratio R (0.56)] \
                     [--rtol (1e-7)] [--atol (1e-9)] [--node-mass M (1e-3)]"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    if !(t_end > 0.0 && t_end.is_finite()) || repeat == 0 {
        return Err("--t-end must be positive and --repeat at least 1".into());
    }
    if per_period {
        return per_period_cost(&probe, t_end);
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

/// The case and tolerances of `--per-period`.
struct Probe {
    nd: usize,
    ratio: f64,
    rtol: f64,
    atol: f64,
    node_mass: f64,
}

/// Steps per excitation period of one case from rest (block solver).
fn per_period_cost(p: &Probe, t_end: f64) -> Result<(), String> {
    let err = |e: stickslip::Error| e.to_string();
    let sys = presets::disk_series_lugre(p.nd, p.ratio, p.node_mass).map_err(err)?;
    let omega = p.ratio * presets::omega_nd_open(p.nd);
    let period = std::f64::consts::TAU / omega;
    let mut rodas = Rodas5p::new(Tolerances::new(p.rtol, p.atol).map_err(err)?);
    let start = Instant::now();
    rodas
        .init(&sys, 0.0, &sys.rest_state(), t_end)
        .map_err(err)?;
    let (mut k, mut last) = (1usize, (rodas.stats(), 0.0f64));
    let mut h: Vec<f64> = Vec::new();
    let mut per: Vec<usize> = Vec::new();
    eprintln!(
        "{} ND ratio {} (ω = {omega:.6}, T = {period:.4}), rtol {:e}, atol {:e}, m_n {:e}",
        p.nd, p.ratio, p.rtol, p.atol, p.node_mass
    );
    // per period: the largest bristle velocity u̇_j (node j → blade j+1), the
    // largest blade-pair velocity ẋ_{j+1} − ẋ_j and the largest bristle load
    // σ0|z_j|/f_s (1: breakaway), at the step ends
    let n = sys.contacts();
    let f_s = presets::stribeck().map_err(err)?.f_s();
    let mut peaks = [0.0f64; 3];
    while rodas.t() < t_end {
        rodas.step(&sys).map_err(err)?;
        h.push(rodas.t() - rodas.t_prev());
        let y = rodas.state();
        for j in 0..n {
            let (b, c) = (2 * j, 2 * ((j + 1) % n));
            let pair = y[sys.velocity_index(c)] - y[sys.velocity_index(b)];
            let z = sys.contact_state_index(j).map_or(0.0, |k| y[k]);
            peaks[0] = peaks[0].max(sys.relative_velocity(j, y).abs());
            peaks[1] = peaks[1].max(pair.abs());
            peaks[2] = peaks[2].max(presets::OSCILLATOR_SIGMA0 * z.abs() / f_s);
        }
        if rodas.t() >= (k as f64 * period).min(t_end) {
            let (s, w) = (rodas.stats(), start.elapsed().as_secs_f64());
            let hmin = h.iter().copied().fold(f64::INFINITY, f64::min);
            let hmed = median(&mut h);
            eprintln!(
                "  period {k:4} (t = {:8.2}): {:6} accepted, {:4} rejected, h min {hmin:.2e} \
                 median {hmed:.2e}, {:.2} s; max |u̇ bristle| {:.2e}, |ẋ pair| {:.2e}, \
                 σ0|z|/f_s {:.3}",
                rodas.t(),
                s.accepted - last.0.accepted,
                s.rejected - last.0.rejected,
                w - last.1,
                peaks[0],
                peaks[1],
                peaks[2]
            );
            peaks = [0.0; 3];
            per.push(s.accepted - last.0.accepted);
            h.clear();
            last = (s, w);
            k += 1;
        }
    }
    let s = rodas.stats();
    let secs = start.elapsed().as_secs_f64();
    let mut tail: Vec<f64> = per.iter().rev().take(10).map(|&n| n as f64).collect();
    println!(
        "{{\"nd\": {}, \"ratio\": {}, \"rtol\": {:e}, \"atol\": {:e}, \"node_mass\": {:e}, \
         \"t_end\": {t_end}, \"period\": {period:.6}, \"accepted\": {}, \"rejected\": {}, \
         \"steps_per_period_last10_median\": {}, \"wall_s\": {secs:.2}, \"us_per_step\": {:.1}}}",
        p.nd,
        p.ratio,
        p.rtol,
        p.atol,
        p.node_mass,
        s.accepted,
        s.rejected,
        if tail.is_empty() {
            0.0
        } else {
            median(&mut tail)
        },
        1e6 * secs / s.accepted.max(1) as f64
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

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
//! `σ0|z|/f_s` (1 at breakaway) over the contacts, the zero crossings of
//! the bristle velocities between step ends (the kinks of `|u̇|` in the
//! LuGre law), the largest bristle rate `σ0|u̇|/g(u̇)`, and the contact
//! samples at the step ends with a negative dissipation rate `D < −10⁻¹²`
//! (the smallest, its `|u̇|` and bristle load `σ0 z sign(u̇)/f_s`; the
//! non-passive band of the law is derived in docs/model.md), and a JSON summary. `--nd`, `--ratio`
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
use stickslip::presets::{self, DISK_LOAD as DISK_LOAD_N, SERIES_NODE_MASS};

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
    let stribeck = presets::stribeck().map_err(err)?;
    let f_s = stribeck.f_s();
    let mut peaks = [0.0f64; 3];
    // per period: zero crossings of the bristle velocities u̇_j between
    // consecutive step ends (the kinks of |u̇| in the LuGre law), the largest
    // bristle rate σ0|u̇|/g(u̇) (the stiff eigenvalue of ż), and the step ends
    // with a negative dissipation sample D_j < −10⁻¹², with the smallest D and
    // its |u̇| and bristle load σ0 z sign(u̇)/f_s
    let mut prev_v: Vec<f64> = vec![0.0; n];
    let mut h_kink: Vec<f64> = Vec::new();
    // h·N|g'|/m_n of the steps ending with a slipping contact; h of the others
    let (mut h_growth, mut h_quiet): (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let (mut kinks, mut total_kinks, mut rate) = (0usize, 0usize, 0.0f64);
    let (mut negatives, mut total_negatives) = (0usize, 0usize);
    // negative samples below the law's closed-form bound N D_min(u̇) (none if
    // they are the law's own non-passivity, docs/model.md)
    let mut below_bound = 0usize;
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut overall_worst = (0.0f64, 0.0f64, 0.0f64);
    while rodas.t() < t_end {
        rodas.step(&sys).map_err(err)?;
        h.push(rodas.t() - rodas.t_prev());
        let y = rodas.state();
        let t = rodas.t();
        let mut crossed = false;
        let mut growth = 0.0f64;
        for (j, prev) in prev_v.iter_mut().enumerate() {
            let (b, c) = (2 * j, 2 * ((j + 1) % n));
            let pair = y[sys.velocity_index(c)] - y[sys.velocity_index(b)];
            let z = sys.contact_state_index(j).map_or(0.0, |k| y[k]);
            let v = sys.relative_velocity(j, y);
            peaks[0] = peaks[0].max(v.abs());
            peaks[1] = peaks[1].max(pair.abs());
            peaks[2] = peaks[2].max(presets::OSCILLATOR_SIGMA0 * z.abs() / f_s);
            if v * *prev < 0.0 {
                kinks += 1;
                crossed = true;
            }
            *prev = v;
            rate = rate.max(presets::OSCILLATOR_SIGMA0 * v.abs() / stribeck.value(v));
            // growth rate N|g'(u̇)|/m_n of the sliding node on the falling
            // Stribeck branch (negative damping), only where the contact slips
            let slip = sys.slip_velocity(j, t, y).abs();
            if slip > 1e-3 {
                let (_, dg) = stribeck.value_and_slope(v);
                growth = growth.max(DISK_LOAD_N * dg.abs() / p.node_mass);
            }
            let d = sys.contact_dissipation(j, t, y);
            if d < -1e-12 {
                negatives += 1;
                if d < DISK_LOAD_N * worst_dissipation(v) - 1e-12 {
                    below_bound += 1;
                }
                let load = presets::OSCILLATOR_SIGMA0 * z * v.signum() / f_s;
                if d < worst.0 {
                    worst = (d, v.abs(), load);
                }
                if d < overall_worst.0 {
                    overall_worst = (d, v.abs(), load);
                }
            }
        }
        // accepted steps across which some bristle velocity changed sign
        if crossed {
            h_kink.push(rodas.t() - rodas.t_prev());
        }
        if growth > 0.0 {
            h_growth.push((rodas.t() - rodas.t_prev()) * growth);
        } else {
            h_quiet.push(rodas.t() - rodas.t_prev());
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
            let kink_steps = h_kink.len();
            let hk = if kink_steps > 0 {
                median(&mut h_kink)
            } else {
                f64::NAN
            };
            let (ng, nq) = (h_growth.len(), h_quiet.len());
            let med = |v: &mut Vec<f64>| if v.is_empty() { f64::NAN } else { median(v) };
            eprintln!(
                "               steps ending with a slipping contact {ng} (median h·N|g'|/m_n \
                 {:.3}), with none {nq} (median h {:.2e})",
                med(&mut h_growth),
                med(&mut h_quiet)
            );
            h_growth.clear();
            h_quiet.clear();
            eprintln!(
                "               steps across a crossing {kink_steps} (median h {hk:.2e}); \
                 kinks (u̇ = 0 crossings) {kinks}, max σ0|u̇|/g {rate:.2e}, \
                 D < 0 at {negatives} contact samples (min D {:.3e} at |u̇| {:.3e}, \
                 σ0 z sign(u̇)/f_s {:.4})",
                worst.0, worst.1, worst.2
            );
            total_kinks += kinks;
            total_negatives += negatives;
            (kinks, negatives, rate, worst) = (0, 0, 0.0, (0.0, 0.0, 0.0));
            h_kink.clear();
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
         \"steps_per_period_last10_median\": {}, \"wall_s\": {secs:.2}, \"us_per_step\": {:.1}, \
         \"kinks\": {total_kinks}, \"negative_samples\": {total_negatives}, \
         \"min_dissipation\": {:.3e}, \"at_speed\": {:.3e}, \"at_load\": {:.4}, \
         \"negatives_below_bound\": {below_bound}}}",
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
        1e6 * secs / s.accepted.max(1) as f64,
        overall_worst.0,
        overall_worst.1,
        overall_worst.2
    );
    Ok(())
}

/// The smallest dissipation rate per unit load of `presets::oscillator_law`
/// at contact velocity `v` over the reachable bristle states `|σ0 z| ≤ f_s`
/// (docs/model.md, "LuGre passivity"): `D = a²|v|/g + σ1(v) v (v − a|v|/g)`
/// with `a = σ0 z`, smallest at `a = σ1(v) v/2` clamped to `[−f_s, f_s]`.
fn worst_dissipation(v: f64) -> f64 {
    let g = presets::F_D
        + (presets::F_S - presets::F_D) * (-(v.abs() / presets::V_S).powf(presets::ALPHA)).exp();
    let s1 = presets::OSCILLATOR_SIGMA0.sqrt() * (-(v / presets::V_S).powi(2)).exp();
    let a = (0.5 * s1 * v).clamp(-presets::F_S, presets::F_S);
    a * a * v.abs() / g + s1 * v * (v - a * v.abs() / g)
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

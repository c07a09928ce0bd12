//! Cost per Moreau–Jean step on rings of `N` blades (`N = 30, 300, 3000`):
//! the paper's disk pattern (unit blades, `Ω = 1`, 1 % damping, residual
//! coupling `κ_open`, set-valued Coulomb–Stribeck contacts between
//! neighbours, load 2, a running wave of pulses at `0.78 Ω_1ND`). Two
//! series: the 1-ND wave at every `N` (neighbouring blades move ever more
//! alike as `N` grows: long stuck clusters that break inside one step), and
//! the `N/30`-ND wave (the 30-blade disk's 1-ND pattern repeated `N/30`
//! times: the same inter-blade phase, contacts switching independently of
//! `N`).
//! The banded path ([`DelassusForm::Banded`], the default for rings) never
//! forms `G` and costs `O(N)` per step; the dense path (`W⁻¹Hᵀ` and `G`
//! formed, `O(N²)` per step plus `O(N³)` per Newton iteration) runs beside it
//! at `N = 30, 300` for reference, all in one run. Every 1-ND banded case
//! also runs with the front walk of the one-step solver off
//! ([`MoreauJeanSettings::front_walk`]`(false)`: the plain primal–dual
//! active set), the baseline of the same run, and every banded front-walk
//! case at `N = 30, 300, 3000` with local Newton steps off
//! ([`MoreauJeanSettings::local_newton`]`(false)`: every Newton step solves
//! all contacts), the baseline of that lever. Cost is the CPU time of the
//! thread (`/proc/self/schedstat`), wall time beside it; each banded case is
//! repeated until it has done `REPEAT_WORK` blade-steps and the fastest
//! repetition is kept (a 30-blade run lasts ~20 ms, below the scheduling
//! noise of a shared machine), the median beside it. The last lines give
//! the per-blade ratios against `N = 30` with and without local Newton
//! steps, and the lever's ratio at each `N`, all from the same run.
//!
//! ```text
//! cargo run --release --example nonsmooth_cost [-- --quick]
//! ```

mod support;

use std::time::Instant;

use stickslip::nonsmooth::{DelassusForm, MoreauJean, MoreauJeanSettings};
use stickslip::prelude::*;
use stickslip::presets;
use stickslip::system::{Contact, Matrices, MechanicalSystem};

fn ring(
    n: usize,
    nd: usize,
) -> stickslip::Result<MechanicalSystem<CoulombStribeck, RampedHalfSine>> {
    let kappa = presets::kappa_open();
    let mut k = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        k.push((i, i, 1.0 + 2.0 * kappa));
        k.push((i, j, -kappa));
        k.push((j, i, -kappa));
    }
    let m: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
    let c: Vec<(usize, usize, f64)> = (0..n)
        .map(|i| (i, i, 2.0 * presets::DISK_DAMPING))
        .collect();
    let law = CoulombStribeck::new(presets::stribeck()?);
    let contacts = (0..n)
        .map(|i| Contact::between(i, (i + 1) % n, presets::DISK_LOAD, law))
        .collect::<stickslip::Result<Vec<_>>>()?;
    let omega = 0.78 * presets::omega_nd_open(1);
    let wave = RampedHalfSine::running_wave(1.0, 1.0, omega, n, nd)?;
    MechanicalSystem::new(Matrices::from_triplets(n, &m, &c, &k)?, contacts, wave)
}

/// Blade-steps of work per case: a case of `N` blades and `S` steps is
/// repeated `REPEAT_WORK / (N S)` times (at least once), the fastest kept.
const REPEAT_WORK: usize = 12_000_000;

fn run() -> support::Result<()> {
    let Some(cli) = support::Cli::from_env(
        "nonsmooth_cost",
        "cost per Moreau–Jean step on rings of N blades",
    )?
    else {
        return Ok(());
    };
    // (N, ND, path, steps, front walk, local Newton steps)
    use DelassusForm::{Banded, Dense};
    let cases: &[(usize, usize, DelassusForm, usize, bool, bool)] = if cli.quick {
        &[
            (30, 1, Banded, 2000, false, true),
            (30, 1, Banded, 2000, true, false),
            (30, 1, Banded, 2000, true, true),
            (30, 1, Dense, 2000, true, true),
            (300, 1, Banded, 400, false, true),
            (300, 1, Banded, 400, true, false),
            (300, 1, Banded, 400, true, true),
            (300, 10, Banded, 400, true, true),
        ]
    } else {
        &[
            (30, 1, Banded, 2000, false, true),
            (30, 1, Banded, 2000, true, false),
            (30, 1, Banded, 2000, true, true),
            (30, 1, Dense, 2000, true, true),
            (300, 1, Banded, 2000, false, true),
            (300, 1, Banded, 2000, true, false),
            (300, 1, Banded, 2000, true, true),
            (300, 1, Dense, 200, true, true),
            (3000, 1, Banded, 2000, false, true),
            (3000, 1, Banded, 2000, true, false),
            (3000, 1, Banded, 2000, true, true),
            (300, 10, Banded, 2000, true, true),
            (3000, 100, Banded, 2000, true, false),
            (3000, 100, Banded, 2000, true, true),
        ]
    };
    let h = 5e-3;
    let mut rows = Vec::new();
    // CPU µs per step and blade of the banded front-walk cases, for the ratios
    let mut per_blade: Vec<((usize, usize), f64)> = Vec::new();
    // the same without local Newton steps (the lever's baseline)
    let mut per_blade_global: Vec<((usize, usize), f64)> = Vec::new();
    for &(n, nd, form, steps, walk, local) in cases {
        eprintln!(
            "N = {n}, {nd} ND, {form:?}, {steps} steps, front walk {walk}, local Newton {local} ..."
        );
        let sys = ring(n, nd)?;
        let clock = Instant::now();
        // where a long stuck cluster of the 1-ND wave breaks inside a step
        // the iteration moves the break by about one contact per iteration
        // (up to ~300 at N = 3000): the cap is raised; the Gauss–Seidel
        // fallback is O(N²) per sweep on the banded path
        let settings = MoreauJeanSettings::new(h)?
            .record_every(1000)
            .max_iterations(2 * n + 100, 20)
            .delassus(form)
            .front_walk(walk)
            .local_newton(local);
        let mut mj = MoreauJean::new(&sys, settings)?;
        let setup = clock.elapsed().as_secs_f64();
        // the same run repeated (deterministic: identical work each time),
        // the fastest repetition kept: a run of 2000 steps of 30 blades lasts
        // ~20 ms, shorter than the scheduling noise of a shared machine
        let reps = if cli.quick || form == DelassusForm::Dense {
            1
        } else {
            (REPEAT_WORK / (n * steps)).max(1)
        };
        let mut cpus = Vec::with_capacity(reps);
        let mut walls = Vec::with_capacity(reps);
        let mut last = None;
        for _ in 0..reps {
            let clock = Instant::now();
            let cpu0 = cpu_s();
            let run = mj.run(&vec![0.0; n], &vec![0.0; n], (0.0, steps as f64 * h))?;
            walls.push(clock.elapsed().as_secs_f64());
            cpus.push(cpu_s() - cpu0);
            last = Some(run);
        }
        let run = last.ok_or("no repetition ran")?;
        cpus.sort_by(f64::total_cmp);
        walls.sort_by(f64::total_cmp);
        let (cpu, wall) = (cpus[0], walls[0]);
        let cpu_median = cpus[reps / 2];
        let st = run.stats();
        let per_step = wall / st.steps as f64;
        let stuck = (0..n).map(|j| run.stick_time(j)).sum::<f64>() / (n as f64 * steps as f64 * h);
        let cpu_blade = 1e6 * cpu / st.steps as f64 / n as f64;
        println!(
            "N = {n:>4} {nd:>3} ND {form:<6?} walk {walk:<5} local {local:<5}: {cpu_blade:.3} µs CPU per step and blade (fastest of {reps}, median {:.3}), set-up {setup:.3} s, {:.1} µs per step ({:.2} iterations, {:.2} Newton steps per step ({:.2} local), at most {} iterations, {} fallback steps, {} sweeps, stick fraction {stuck:.2}), {:.3} µs per step and blade, {:.3} µs per Newton step and blade",
            1e6 * cpu_median / st.steps as f64 / n as f64,
            1e6 * per_step,
            st.iterations as f64 / st.steps as f64,
            st.newton as f64 / st.steps as f64,
            st.local_newton as f64 / st.steps as f64,
            st.max_iterations,
            st.fallbacks,
            st.sweeps,
            1e6 * per_step / n as f64,
            1e6 * wall / st.newton as f64 / n as f64
        );
        if form == Banded && walk {
            if local {
                per_blade.push(((n, nd), cpu_blade));
            } else {
                per_blade_global.push(((n, nd), cpu_blade));
            }
        }
        rows.push(serde_json::json!({
            "n": n,
            "nd": nd,
            "iterations_per_step": st.iterations as f64 / st.steps as f64,
            "max_iterations": st.max_iterations,
            "form": format!("{form:?}"),
            "front_walk": walk,
            "local_newton": local,
            "local_newton_per_step": st.local_newton as f64 / st.steps as f64,
            "cpu_us_per_step_and_blade": cpu_blade,
            "cpu_us_per_step_and_blade_median": 1e6 * cpu_median / st.steps as f64 / n as f64,
            "repetitions": reps,
            "us_per_step": 1e6 * per_step,
            "us_per_step_and_blade": 1e6 * per_step / n as f64,
            "us_per_newton_and_blade": 1e6 * wall / st.newton as f64 / n as f64,
            "newton_per_step": st.newton as f64 / st.steps as f64,
            "setup_s": setup,
        }));
    }
    let find = |rows: &[((usize, usize), f64)], key: (usize, usize)| {
        rows.iter().find(|r| r.0 == key).map(|r| r.1)
    };
    let mut ratios = serde_json::Map::new();
    for (rows, what, tag) in [
        (
            &per_blade_global,
            "front walk, global Newton steps",
            "global_",
        ),
        (&per_blade, "front walk, local Newton steps", ""),
    ] {
        let base = find(rows, (30, 1));
        for key in [(300, 1), (3000, 1), (300, 10), (3000, 100)] {
            if let (Some(b), Some(x)) = (base, find(rows, key)) {
                println!(
                    "per blade, N = {} {} ND against N = 30 1 ND (banded, {what}, fastest repetitions): {:.2}×",
                    key.0,
                    key.1,
                    x / b
                );
                ratios.insert(format!("{tag}{}_{}nd_vs_30", key.0, key.1), (x / b).into());
            }
        }
    }
    for key in [(30, 1), (300, 1), (3000, 1), (3000, 100)] {
        if let (Some(g), Some(l)) = (find(&per_blade_global, key), find(&per_blade, key)) {
            println!(
                "local Newton steps, N = {} {} ND: cost per step {:.3}× of global Newton steps",
                key.0,
                key.1,
                l / g
            );
            ratios.insert(
                format!("local_vs_global_{}_{}nd", key.0, key.1),
                (l / g).into(),
            );
        }
    }
    println!(
        "{}",
        serde_json::json!({ "h": h, "sizes": rows, "ratios_per_blade": ratios })
    );
    Ok(())
}

/// CPU time of this thread (the process is single-threaded), from
/// `/proc/self/schedstat`; NaN where unavailable.
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() {
    support::exit_on_error(run());
}

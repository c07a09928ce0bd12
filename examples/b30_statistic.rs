//! A steady-state statistic of B30 that converges where `y(T)` does not
//! (issue 16, docs/performance.md "A converged accuracy measure over
//! [0, 200]").
//!
//! B30 is the case of `examples/b30.rs` (a cyclic chain of `N` blades
//! coupled by LuGre contacts, driven by a ramped 1-ND running wave of
//! half-sine pulses, from rest), here always built as the run-time sized
//! `Chain` (at every `N`, also 30).
//!
//! The statistic is the **mean power dissipated per contact** over the window
//! `[t_w, T]` (default `[100, 200]`),
//!
//! ```text
//! P̄ = 1/(N (T − t_w)) Σ_j ∫ P_j dt,   P_j = N0 (f_j v_rel,j − d/dt(σ0 z_j²/2))
//! ```
//!
//! (`FrictionSystem::contact_dissipation`), by composite Simpson on the grid
//! `t_w + k·dt` (the same grid for every method, so the same functional of
//! the trajectory), together with the RMS blade velocity
//! `v_rms = (1/(N (T − t_w)) Σ_i ∫ v_i² dt)^{1/2}` on the same grid. Its
//! sampling error is estimated by batch means: the window is cut into
//! `--batches` equal batches, and the standard error of the mean is
//! `sd(batch values)/√batches`.
//!
//! Oracle: the energy balance over the window,
//! `W_in = D_visc + Σ_j E_j + ΔE_mech + Σ_j ΔV_j` (input work, viscous
//! dissipation, contact dissipation, change of the bodies' mechanical energy
//! and of the bristles' stored energy), every term by the same quadrature;
//! the residual is reported relative to `W_in`. `--sub K` samples the library
//! run `K` times finer than `dt` and reports the balance and `P̄` on the fine
//! grid as well (the statistic itself stays on the `dt` grid).
//!
//! ```text
//! cargo run --release --example b30_statistic -- [--integrator rodas4|multirate]
//!     [--rtol 1e-6] [--atol 1e-9] [--n 30] [--t-end 200] [--window 100] [--dt 0.25]
//!     [--sub 1] [--batches 10] [--perturb 0] [--perturb-all SEED] [--no-state]
//!     [--mr-buffer 1] [--mr-threshold 1] [--mr-max-refined 0.1]
//! cargo run --release --example b30_statistic -- --divergence 1e-10 --rtol 1e-8 --n 300
//! cargo run --release --example b30_statistic -- --lyapunov --rtol 1e-9 --n 300
//! ```
//!
//! `--integrator rodas4` is the library's Rodas4 (its dense output on the
//! grid, one run from 0 to `T`). `--integrator multirate` is the library's
//! multirate RODAS4 (`stickslip::integrate::MultirateRodas4`) with the
//! default `MultirateOptions`, run from 0 to `t_w` and then from grid point to
//! grid point (it has no dense output); each of these segments starts
//! (`MultirateOptions::h0`) with the mean global step of the previous one.
//! `--mr-buffer`, `--mr-threshold` and `--mr-max-refined` set its `buffer`,
//! `threshold` and `max_refined`.
//! `--perturb E` adds `E` to blade 0's displacement at `t = 0` (an ensemble
//! member). With `--perturb-all SEED` every blade's displacement gets
//! `E·u_i` instead, `u_i ∈ [−1, 1]` a fixed pseudo-random sequence of `SEED`
//! (an ensemble member whose start differs on every blade, as an
//! integrator's local errors do).
//!
//! `--divergence R2` runs the library's Rodas4 at `--rtol` and at `R2` (atol
//! = 1e-3·rtol each) and prints the separation of the two trajectories every
//! `dt` over `[0, T]`: `max_i |x_i − x'_i|, |v_i − v'_i|` relative to the
//! largest `|x'_i|, |v'_i|` of the sample (the bristle states left out).
//!
//! `--lyapunov` estimates the largest Lyapunov exponent with
//! `analysis::chaos::largest_lyapunov` (Benettin's method; library Rodas4 at
//! `--rtol`, separation `--d0` in the displacements and velocities, the
//! bristle states weighted 0, the uniform mode projected out, renormalised
//! every excitation period, averaged over `[t_w, T]`).
//!
//! Each mode prints one JSON line; `wall_s` is the wall time of the
//! integration alone (the quadrature of the samples is not counted).

use std::process::ExitCode;
use std::time::Instant;

use stickslip::analysis::chaos::{largest_lyapunov, uniform_mode_directions, LyapunovOptions};
use stickslip::integrate::{MultirateOptions, MultirateRodas4, MultirateStats};
use stickslip::prelude::*;
use stickslip::system::OdeWindow;

/// Command line of the example.
#[derive(Debug, Clone)]
struct Args {
    integrator: String,
    rtol: f64,
    atol: f64,
    n: usize,
    t_end: f64,
    window: f64,
    dt: f64,
    sub: usize,
    batches: usize,
    perturb: f64,
    perturb_all: Option<u64>,
    mr_buffer: usize,
    mr_threshold: f64,
    mr_max_refined: f64,
    state: bool,
    divergence: Option<f64>,
    lyapunov: bool,
    d0: f64,
}

const USAGE: &str = "b30_statistic: a steady-state statistic of B30 (mean contact dissipation)

usage: b30_statistic [--integrator rodas4|multirate] [--rtol R] [--atol A] [--n N]
           [--t-end T] [--window TW] [--dt DT] [--sub K] [--batches B] [--perturb E]
           [--perturb-all SEED] [--mr-buffer B] [--mr-threshold THETA] [--mr-max-refined F] [--no-state]
       b30_statistic --divergence R2 [--rtol R] [--n N] [--t-end T] [--dt DT]
       b30_statistic --lyapunov [--rtol R] [--n N] [--t-end T] [--window TW] [--d0 D]

defaults: rodas4, rtol 1e-6, atol 1e-9, N 30, T 200, TW 100, DT 0.25, K 1, B 10, E 0, D 1e-6";

fn parse() -> Result<Option<Args>, String> {
    let mut a = Args {
        integrator: "rodas4".into(),
        rtol: 1e-6,
        atol: 1e-9,
        n: 30,
        t_end: 200.0,
        window: 100.0,
        dt: 0.25,
        sub: 1,
        batches: 10,
        perturb: 0.0,
        perturb_all: None,
        mr_buffer: 1,
        mr_threshold: 1.0,
        mr_max_refined: 0.1,
        state: true,
        divergence: None,
        lyapunov: false,
        d0: 1e-6,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        fn num<T: std::str::FromStr>(name: &str, s: String) -> Result<T, String> {
            s.parse().map_err(|_| format!("{name}: cannot parse '{s}'"))
        }
        match flag.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(None);
            }
            "--integrator" => a.integrator = value("--integrator")?,
            "--rtol" => a.rtol = num("--rtol", value("--rtol")?)?,
            "--atol" => a.atol = num("--atol", value("--atol")?)?,
            "--n" => a.n = num("--n", value("--n")?)?,
            "--t-end" => a.t_end = num("--t-end", value("--t-end")?)?,
            "--window" => a.window = num("--window", value("--window")?)?,
            "--dt" => a.dt = num("--dt", value("--dt")?)?,
            "--sub" => a.sub = num::<usize>("--sub", value("--sub")?)?.max(1),
            "--batches" => a.batches = num::<usize>("--batches", value("--batches")?)?.max(1),
            "--perturb" => a.perturb = num("--perturb", value("--perturb")?)?,
            "--mr-buffer" => a.mr_buffer = num("--mr-buffer", value("--mr-buffer")?)?,
            "--mr-threshold" => a.mr_threshold = num("--mr-threshold", value("--mr-threshold")?)?,
            "--mr-max-refined" => {
                a.mr_max_refined = num("--mr-max-refined", value("--mr-max-refined")?)?
            }
            "--perturb-all" => a.perturb_all = Some(num("--perturb-all", value("--perturb-all")?)?),
            "--no-state" => a.state = false,
            "--divergence" => a.divergence = Some(num("--divergence", value("--divergence")?)?),
            "--lyapunov" => a.lyapunov = true,
            "--d0" => a.d0 = num("--d0", value("--d0")?)?,
            other => return Err(format!("unknown argument '{other}'\n\n{USAGE}")),
        }
    }
    if !(a.window >= 0.0 && a.t_end > a.window && a.dt > 0.0) {
        return Err("need 0 <= window < t-end and dt > 0".into());
    }
    Ok(Some(a))
}

/// B30 of `examples/b30.rs` with `n` blades.
fn b30(n: usize) -> stickslip::Result<Chain<LuGre, RampedHalfSine>> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, n, 1)?;
    let params = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    };
    Chain::cyclic(n, law, wave, params)
}

/// Number of grid intervals of length `dt` in `[t0, t1]`, checked to be a
/// whole even number divisible into `batches` even batches.
fn intervals(t0: f64, t1: f64, dt: f64, batches: usize) -> Result<usize, String> {
    let m = ((t1 - t0) / dt).round() as usize;
    if m == 0 || ((t1 - t0) / dt - m as f64).abs() > 1e-9 * m as f64 {
        return Err(format!(
            "(t-end − window)/dt = {} is not a whole number",
            (t1 - t0) / dt
        ));
    }
    if !m.is_multiple_of(batches) || !(m / batches).is_multiple_of(2) {
        return Err(format!(
            "{m} intervals do not split into {batches} batches of an even number of intervals"
        ));
    }
    Ok(m)
}

/// The grid `t0 + k (t1 − t0)/m`, `k = 0..=m`, the last point exactly `t1`.
fn grid(t0: f64, t1: f64, m: usize) -> Vec<f64> {
    (0..=m)
        .map(|k| {
            if k == m {
                t1
            } else {
                t0 + (t1 - t0) * k as f64 / m as f64
            }
        })
        .collect()
}

/// Simpson sums of the rates over a grid, per batch, and the energy balance.
#[derive(Debug, Clone, Default)]
struct Window {
    /// Σ_j ∫ P_j dt per batch.
    contact: Vec<f64>,
    /// Σ_i ∫ v_i² dt per batch.
    v2: Vec<f64>,
    /// ∫ P_j dt per contact.
    per_contact: Vec<f64>,
    /// ∫ v_i² dt per blade.
    per_blade: Vec<f64>,
    input_work: f64,
    viscous: f64,
    delta_mech: f64,
    delta_bristle: f64,
}

impl Window {
    /// Composite Simpson over the samples `(t_k, y_k)` (equal spacing, `m`
    /// even intervals), in `batches` batches.
    fn of(sys: &Chain<LuGre, RampedHalfSine>, samples: &[(f64, &[f64])], batches: usize) -> Self {
        let m = samples.len() - 1;
        let per = m / batches;
        let h = (samples[m].0 - samples[0].0) / m as f64;
        let nc = sys.contacts();
        let stride = sys.dim() / sys.natural_frequencies().len();
        let mut w = Window {
            contact: vec![0.0; batches],
            v2: vec![0.0; batches],
            per_contact: vec![0.0; nc],
            per_blade: vec![0.0; sys.natural_frequencies().len()],
            ..Default::default()
        };
        for b in 0..batches {
            for (local, &(t, y)) in samples[b * per..=(b + 1) * per].iter().enumerate() {
                let weight = if local == 0 || local == per {
                    1.0
                } else if local % 2 == 1 {
                    4.0
                } else {
                    2.0
                } * h
                    / 3.0;
                let mut p = 0.0;
                for (j, e) in w.per_contact.iter_mut().enumerate() {
                    let pj = sys.contact_dissipation(j, t, y);
                    *e += weight * pj;
                    p += pj;
                }
                let mut v2 = 0.0;
                for (e, v) in w.per_blade.iter_mut().zip(y.iter().skip(1).step_by(stride)) {
                    *e += weight * v * v;
                    v2 += v * v;
                }
                w.contact[b] += weight * p;
                w.v2[b] += weight * v2;
                w.input_work += weight * sys.input_power(t, y);
                w.viscous += weight * sys.viscous_power(y);
            }
        }
        let (y0, y1) = (samples[0].1, samples[m].1);
        w.delta_mech = sys.mechanical_energy(y1) - sys.mechanical_energy(y0);
        w.delta_bristle = (0..nc)
            .map(|j| sys.contact_energy(j, y1) - sys.contact_energy(j, y0))
            .sum();
        w
    }

    /// `W_in − D_visc − Σ E_j − ΔE_mech − ΣΔV_j`, relative to `W_in`.
    fn residual(&self) -> f64 {
        let contact: f64 = self.contact.iter().sum();
        (self.input_work - self.viscous - contact - self.delta_mech - self.delta_bristle)
            / self.input_work
    }

    /// Mean, and standard error by batch means, of `per_batch / (n · batch length)`.
    fn mean_sem(per_batch: &[f64], n: usize, length: f64) -> (f64, f64, Vec<f64>) {
        let b = per_batch.len();
        let scale = 1.0 / (n as f64 * length / b as f64);
        let vals: Vec<f64> = per_batch.iter().map(|v| v * scale).collect();
        let mean = vals.iter().sum::<f64>() / b as f64;
        let sem = if b > 1 {
            let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (b - 1) as f64;
            (var / b as f64).sqrt()
        } else {
            f64::NAN
        };
        (mean, sem, vals)
    }

    /// `per` summed over `blocks` contiguous blocks of the ring.
    fn ring_blocks(per: &[f64], blocks: usize) -> Vec<f64> {
        let n = per.len();
        (0..blocks)
            .map(|b| per[b * n / blocks..(b + 1) * n / blocks].iter().sum())
            .collect()
    }

    /// The JSON fields of this window (suffix `suffix`).
    fn json(&self, n: usize, length: f64, suffix: &str) -> String {
        let (p, p_sem, p_b) = Self::mean_sem(&self.contact, n, length);
        let (v2, v2_sem, v2_b) = Self::mean_sem(&self.v2, n, length);
        // batch means over the ring (blocks of contacts, the whole window):
        // the blades are equivalent under the running wave's cyclic symmetry
        let b = self.contact.len();
        let (_, p_ring, p_rb) = Self::mean_sem(&Self::ring_blocks(&self.per_contact, b), n, length);
        let (_, v2_ring, _) = Self::mean_sem(&Self::ring_blocks(&self.per_blade, b), n, length);
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:e}"))
                .collect::<Vec<_>>()
                .join(",")
        };
        format!(
            "\"p_mean{s}\":{p:e},\"p_sem{s}\":{p_sem:e},\"p_batches{s}\":[{}],\
             \"v_rms{s}\":{:e},\"v2_mean{s}\":{v2:e},\"v2_sem{s}\":{v2_sem:e},\
             \"v2_batches{s}\":[{}],\"input_work{s}\":{:e},\"viscous{s}\":{:e},\
             \"contact{s}\":{:e},\"delta_mech{s}\":{:e},\"delta_bristle{s}\":{:e},\
             \"balance_residual{s}\":{:e},\"p_sem_ring{s}\":{p_ring:e},\
             \"p_ring_blocks{s}\":[{}],\"v2_sem_ring{s}\":{v2_ring:e}",
            list(&p_b),
            v2.sqrt(),
            list(&v2_b),
            self.input_work,
            self.viscous,
            self.contact.iter().sum::<f64>(),
            self.delta_mech,
            self.delta_bristle,
            self.residual(),
            list(&p_rb),
            s = suffix
        )
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014): a fixed sequence for `--perturb-all`.
struct Splitmix(u64);

impl Splitmix {
    /// The next value, uniform in `[−1, 1]`.
    fn symmetric(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        2.0 * ((z >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    }
}

fn statistic(a: &Args) -> Result<String, String> {
    let e = |e: stickslip::Error| e.to_string();
    let sys = b30(a.n).map_err(e)?;
    let m = intervals(a.window, a.t_end, a.dt, a.batches)?;
    let mut y0 = sys.rest_state();
    match a.perturb_all {
        None => y0[0] += a.perturb,
        Some(seed) => {
            let stride = sys.dim() / a.n;
            let mut u = Splitmix(seed);
            for x in y0.iter_mut().step_by(stride) {
                *x += a.perturb * u.symmetric();
            }
        }
    }
    let tol = Tolerances::new(a.rtol, a.atol).map_err(e)?;
    let length = a.t_end - a.window;
    let (samples_t, samples_y, counters, wall, fine): (Vec<f64>, Vec<Vec<f64>>, String, f64, _) =
        match a.integrator.as_str() {
            "rodas4" => {
                let fine_grid = grid(a.window, a.t_end, m * a.sub);
                let mut r = Rodas4::new(tol);
                let start = Instant::now();
                let traj = solve(
                    &sys,
                    &mut r,
                    &y0,
                    (0.0, a.t_end),
                    &SolveOptions::new(Output::Grid(fine_grid)),
                )
                .map_err(|f| f.to_string())?;
                let wall = start.elapsed().as_secs_f64();
                let all: Vec<(f64, &[f64])> = traj.iter().collect();
                if all.len() != m * a.sub + 1 {
                    return Err(format!("{} samples, expected {}", all.len(), m * a.sub + 1));
                }
                let fine = (a.sub > 1).then(|| Window::of(&sys, &all, a.batches));
                let coarse: Vec<(f64, &[f64])> = all.iter().copied().step_by(a.sub).collect();
                let s = traj.stats;
                let counters = format!(
                    "\"accepted\":{},\"rejected\":{},\"rhs_evals\":{},\"equivalent_attempts\":{}",
                    s.accepted,
                    s.rejected,
                    s.rhs_evals,
                    s.accepted + s.rejected
                );
                (
                    coarse.iter().map(|p| p.0).collect(),
                    coarse.iter().map(|p| p.1.to_vec()).collect(),
                    counters,
                    wall,
                    fine,
                )
            }
            "multirate" => {
                let mut opts = MultirateOptions {
                    buffer: a.mr_buffer,
                    threshold: a.mr_threshold,
                    max_refined: a.mr_max_refined,
                    ..MultirateOptions::new(tol)
                };
                let times = grid(a.window, a.t_end, m);
                let mut total = MultirateStats::default();
                let add = |total: &mut MultirateStats, s: MultirateStats| {
                    total.accepted += s.accepted;
                    total.rejected += s.rejected;
                    total.rejected_refined += s.rejected_refined;
                    total.refined_steps += s.refined_steps;
                    total.windows += s.windows;
                    total.refined_cells += s.refined_cells;
                    total.local_accepted += s.local_accepted;
                    total.local_rejected += s.local_rejected;
                    total.local_cell_attempts += s.local_cell_attempts;
                    total.rhs_evals += s.rhs_evals;
                };
                let mut ys = Vec::with_capacity(m + 1);
                let start = Instant::now();
                let mut it = MultirateRodas4::new(opts).map_err(e)?;
                let mut y = if a.window > 0.0 {
                    it.solve(&sys, &y0, 0.0, a.window).map_err(e)?.to_vec()
                } else {
                    y0.clone()
                };
                let mut mean_h = a.window / it.stats().accepted.max(1) as f64;
                add(&mut total, it.stats());
                ys.push(y.clone());
                for w in times.windows(2) {
                    // each segment starts with the previous one's mean global step
                    opts.h0 = mean_h.min(w[1] - w[0]);
                    let mut it = MultirateRodas4::new(opts).map_err(e)?;
                    y = it.solve(&sys, &y, w[0], w[1]).map_err(e)?.to_vec();
                    mean_h = (w[1] - w[0]) / it.stats().accepted.max(1) as f64;
                    add(&mut total, it.stats());
                    ys.push(y.clone());
                }
                let wall = start.elapsed().as_secs_f64();
                let counters = format!(
                    "\"accepted\":{},\"rejected\":{},\"local_accepted\":{},\"local_rejected\":{},\
                     \"local_cell_attempts\":{},\"refined_cells\":{},\"rhs_evals\":{},\
                     \"equivalent_attempts\":{:.1}",
                    total.accepted,
                    total.rejected + total.rejected_refined,
                    total.local_accepted,
                    total.local_rejected,
                    total.local_cell_attempts,
                    total.refined_cells,
                    total.rhs_evals,
                    total.equivalent_attempts(sys.cells())
                );
                (times, ys, counters, wall, None)
            }
            other => {
                return Err(format!(
                    "--integrator: 'rodas4' or 'multirate', not '{other}'"
                ))
            }
        };
    let samples: Vec<(f64, &[f64])> = samples_t
        .iter()
        .copied()
        .zip(samples_y.iter().map(Vec::as_slice))
        .collect();
    let coarse = Window::of(&sys, &samples, a.batches);
    let fine_json = fine
        .map(|f| format!(",{}", f.json(a.n, length, "_fine")))
        .unwrap_or_default();
    let state = if a.state {
        let last = &samples_y[samples_y.len() - 1];
        let parts: Vec<String> = last.iter().map(|v| format!("{v:e}")).collect();
        format!(",\"y_final\":[{}]", parts.join(","))
    } else {
        String::new()
    };
    Ok(format!(
        "{{\"case\":\"B30-statistic\",\"integrator\":\"{}\",\"n\":{},\"rtol\":{:e},\"atol\":{:e},\
         \"t_end\":{},\"window\":{},\"dt\":{},\"sub\":{},\"batches\":{},\"perturb\":{:e},\"perturb_all\":{},\"mr_buffer\":{},\"mr_threshold\":{:e},\"mr_max_refined\":{},\
         \"wall_s\":{wall:.6},{counters},{}{fine_json}{state}}}",
        a.integrator,
        a.n,
        a.rtol,
        a.atol,
        a.t_end,
        a.window,
        a.dt,
        a.sub,
        a.batches,
        a.perturb,
        a.perturb_all.map_or("null".to_string(), |s| s.to_string()),
        a.mr_buffer,
        a.mr_threshold,
        a.mr_max_refined,
        coarse.json(a.n, length, "")
    ))
}

/// `--divergence R2`: the separation of two library runs at two tolerances.
fn divergence(a: &Args, rtol2: f64) -> Result<String, String> {
    let e = |e: stickslip::Error| e.to_string();
    let sys = b30(a.n).map_err(e)?;
    let m = ((a.t_end / a.dt).round() as usize).max(1);
    let times = grid(0.0, a.t_end, m);
    let y0 = sys.rest_state();
    let stride = sys.dim() / a.n;
    let run = |rtol: f64| -> Result<Vec<f64>, String> {
        let mut r = Rodas4::new(Tolerances::new(rtol, 1e-3 * rtol).map_err(e)?);
        let traj = solve(
            &sys,
            &mut r,
            &y0,
            (0.0, a.t_end),
            &SolveOptions::new(Output::Grid(times[1..].to_vec())),
        )
        .map_err(|f| f.to_string())?;
        Ok(traj.iter().flat_map(|(_, y)| y.to_vec()).collect())
    };
    let (y1, y2) = (run(a.rtol)?, run(rtol2)?);
    let dim = sys.dim();
    let mut sep = Vec::with_capacity(m);
    for k in 0..y1.len() / dim {
        let (p, q) = (&y1[k * dim..(k + 1) * dim], &y2[k * dim..(k + 1) * dim]);
        let (mut d, mut s) = (0.0f64, 0.0f64);
        for i in (0..dim).filter(|i| i % stride < 2) {
            d = d.max((p[i] - q[i]).abs());
            s = s.max(q[i].abs());
        }
        sep.push(d / s);
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    Ok(format!(
        "{{\"case\":\"B30-divergence\",\"n\":{},\"rtol\":{:e},\"rtol2\":{rtol2:e},\"t\":[{}],\
         \"separation\":[{}]}}",
        a.n,
        a.rtol,
        list(&times[1..1 + sep.len()]),
        list(&sep)
    ))
}

/// `--lyapunov`: Benettin's largest Lyapunov exponent.
fn lyapunov(a: &Args) -> Result<String, String> {
    let e = |e: stickslip::Error| e.to_string();
    let sys = b30(a.n).map_err(e)?;
    let stride = sys.dim() / a.n;
    let weights: Vec<f64> = (0..sys.dim())
        .map(|i| if i % stride < 2 { 1.0 } else { 0.0 })
        .collect();
    let opts = LyapunovOptions::new(a.t_end)
        .transient(a.window)
        .separation(a.d0)
        .weights(weights)
        .project_out(uniform_mode_directions(a.n, stride));
    let mut r = Rodas4::new(Tolerances::new(a.rtol, 1e-3 * a.rtol).map_err(e)?);
    let start = Instant::now();
    let est = largest_lyapunov(&sys, &mut r, &sys.rest_state(), &opts).map_err(e)?;
    let wall = start.elapsed().as_secs_f64();
    let hist: Vec<String> = est
        .history
        .iter()
        .map(|(t, l)| format!("[{t:.4},{l:e}]"))
        .collect();
    Ok(format!(
        "{{\"case\":\"B30-lyapunov\",\"n\":{},\"rtol\":{:e},\"d0\":{:e},\"t_end\":{},\
         \"transient\":{},\"interval\":{},\"exponent\":{:e},\"spread\":{:e},\"wall_s\":{wall:.3},\
         \"history\":[{}]}}",
        a.n,
        a.rtol,
        a.d0,
        a.t_end,
        a.window,
        est.interval,
        est.exponent,
        est.spread,
        hist.join(",")
    ))
}

fn main() -> ExitCode {
    let a = match parse() {
        Ok(Some(a)) => a,
        Ok(None) => return ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let out = if let Some(r2) = a.divergence {
        divergence(&a, r2)
    } else if a.lyapunov {
        lyapunov(&a)
    } else {
        statistic(&a)
    };
    match out {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

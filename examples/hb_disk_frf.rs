//! Forced response of the 30-blade disk (eq. 12, `presets::disk`) under the
//! 1-ND and 2-ND running waves of half-sine pulses (eq. 13) by harmonic
//! balance with the one-sector cyclic reduction, overlaid on the time-domain
//! sweep of Fig. 13.
//!
//! **HB.** `presets::disk(nd, ·).to_mechanical()` (30 dofs, LuGre contacts
//! between neighbours, their bristle state periodic in the AFT), forced by
//! the steady part of eq. 13 in its exact Fourier series
//! (`HarmonicForcing::half_sine_pulses`, amplitude 1, `Δφ = 2π nd/30`),
//! harmonics `0…H` (`--harmonics H`, default 7), `N_t` samples per period
//! (`--samples`, default 120, a multiple of 30: the one-sector AFT is then
//! exactly shift-equivariant), one sector (`with_cyclic_symmetry(1, Δφ)`),
//! continued in `ω` over `ω/Ω_nd,open ∈ [0.4, 1.2]`.
//!
//! **Quantity** (what Fig. 13 plots): the normalised dissipated power per
//! contact, the period mean of the contact force times the contact's
//! relative velocity (`docs/model.md`, sec. 8; the bristle energy is periodic
//! and drops out of the mean). On the running wave every contact dissipates
//! the same, and the sum over the contacts is `mean(q̇ᵀ f_nl)`; sector 0's
//! share of it is one contact's power:
//! `P = Σ_h ½ hω (F_c,h Q_s,h − F_s,h Q_c,h)` with `Q` blade 0's harmonics and
//! `F` the harmonics of the contact forces acting on it.
//!
//! **Time domain.** The tuned disk from rest, integrated with Dopri5 at the
//! settings of Fig. 13's sweep (`examples/support/disk.rs`, transient 500,
//! `rtol = 1e-7`), at the 33 ratios of Fig. 13 for 1 ND and the same ratios
//! for 2 ND, one after the other on one thread, timed. Ratio of the wall
//! times in this one run: the time-domain sweep against the HB curve (the
//! whole continuation) and against HB solved at the same 33 frequencies.
//!
//! `--bench` adds the full-30 HB curve (no reduction) and repeats the
//! one-sector curve (`--repeat R`, default 5) for the ratio one sector / full
//! ring, all in the same process. `--quick`: 9 time-domain ratios, 1 ND only;
//! `--nd K`: only `K` nodal diameters.
//!
//! Writes `hb_disk_frf.png` and `hb_disk_frf.csv` (HB branch points at H and
//! at `2H + 1`, `N_t` doubled: `nd, harmonics, ratio, omega, power,
//! amplitude_h1, amplitude_h2`) and
//! `hb_disk_frf_time_domain.csv` (`nd, ratio, omega, power_mean, power_min,
//! power_max, hb_power, wall_s`) into `--out DIR` (default `target/figures/`);
//! the last line of stdout is a JSON summary.
//!
//! ```text
//! cargo run --release --example hb_disk_frf -- --out docs/figures --bench
//! ```

mod support;

use std::f64::consts::TAU;
use std::time::Instant;

use stickslip::continuation::ContinuationSettings;
use stickslip::friction::LuGre;
use stickslip::hb::{Coefficient, HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
use stickslip::prelude::*;
use stickslip::presets::{self, BLADES};
use support::disk::{run_case, Settings, Variant};
use support::hb_march::{march, Predictor};
use support::{Cli, Figure, Legend, Panel, Series};

type DiskHb = HarmonicBalance<LuGre, RampedHalfSine>;

/// Options beyond `--out` / `--quick`.
struct Options {
    harmonics: usize,
    samples: usize,
    bench: bool,
    repeat: usize,
    /// Only this nodal diameter (1 or 2).
    nd: Option<usize>,
}

fn parse_args() -> support::Result<(Options, Vec<String>)> {
    let mut o = Options {
        harmonics: 7,
        samples: 120,
        bench: false,
        repeat: 5,
        nd: None,
    };
    let mut rest = Vec::new();
    let mut args = std::env::args().skip(1);
    let num = |name: &str, v: Option<String>| -> support::Result<usize> {
        let v = v.ok_or(format!("`{name}` needs a number"))?;
        v.parse()
            .map_err(|_| format!("{name}: cannot parse `{v}`").into())
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--harmonics" => o.harmonics = num("--harmonics", args.next())?,
            "--samples" => o.samples = num("--samples", args.next())?,
            "--repeat" => o.repeat = num("--repeat", args.next())?.max(1),
            "--bench" => o.bench = true,
            "--nd" => o.nd = Some(num("--nd", args.next())?),
            _ => rest.push(a),
        }
    }
    if o.harmonics < 2 {
        return Err("--harmonics must be at least 2 (the pulses' 2ω harmonic)".into());
    }
    Ok((o, rest))
}

/// The disk's HB problem for `nd` nodal diameters, reduced to one sector or not.
fn disk_hb(nd: usize, o: &Options, reduced: bool) -> support::Result<DiskHb> {
    let sys = presets::disk(nd, 1.0)?.to_mechanical()?;
    let step = TAU * nd as f64 / BLADES as f64;
    let forcing = HarmonicForcing::half_sine_pulses(vec![1.0; BLADES], step, o.harmonics)?;
    let hb = HarmonicBalance::new(sys, forcing, Harmonics::up_to(o.harmonics)?, o.samples)?;
    Ok(if reduced {
        hb.with_cyclic_symmetry(1, step)?
    } else {
        hb
    })
}

/// Normalised dissipated power of one contact: sector 0's (blade 0's) share
/// of `mean(q̇ᵀ f_nl)`, `Σ_h ½ hω (F_c,h Q_s,h − F_s,h Q_c,h)`.
fn contact_power(hb: &mut DiskHb, x: &[f64], omega: f64) -> support::Result<f64> {
    let f = hb.nonlinear_forces(x, omega)?;
    let mut p = 0.0;
    for &h in hb.harmonics().list() {
        if h == 0 {
            continue;
        }
        let (Some(ic), Some(is)) = (
            hb.index(0, Coefficient::Cos(h)),
            hb.index(0, Coefficient::Sin(h)),
        ) else {
            continue;
        };
        p += 0.5 * h as f64 * omega * (f[ic] * x[is] - f[is] * x[ic]);
    }
    Ok(p)
}

/// One HB frequency-response curve: `(ratio, ω, P, |Q1|, |Q2|)` per branch point.
struct Curve {
    rows: Vec<[f64; 5]>,
    wall_s: f64,
    /// Continuation restarts past corrector failures.
    restarts: usize,
}

fn settings_for(nd: usize) -> support::Result<ContinuationSettings> {
    let w = presets::omega_nd_open(nd);
    Ok(ContinuationSettings::new((0.4 * w, 1.2 * w), 0.05)?
        .step_bounds(1e-5, 0.3)?
        .max_points(5000)
        .tolerance(1e-9)?)
}

fn hb_curve(nd: usize, o: &Options, reduced: bool) -> support::Result<Curve> {
    use stickslip::continuation::StopReason;
    let t0 = Instant::now();
    let mut hb = disk_hb(nd, o, reduced)?;
    let w = presets::omega_nd_open(nd);
    let settings = settings_for(nd)?;
    let hi = settings.p_range().1;
    let mut start = 0.4 * w;
    let x0 = hb.linear_guess(start)?;
    let mut x = hb.solve(&x0, start, &NewtonSettings::default())?.x;
    let mut points = Vec::new();
    let mut restarts = 0;
    // a corrector failure (a sharp turn of the branch at the smallest step) is
    // stepped over: Newton at a frequency 0.005 Ω_nd beyond the last point,
    // the continuation restarted there (at most 20 times)
    loop {
        let branch = hb.frequency_response(&x, start, &settings)?;
        let last = branch.points.last().map(|p| (p.x.clone(), p.p));
        points.extend(branch.points);
        match (branch.stop, last) {
            (StopReason::CorrectorFailed(e), Some((xl, pl))) if pl < hi && restarts < 20 => {
                restarts += 1;
                eprintln!(
                    "  {nd} ND (H = {}): corrector failed at ratio {:.4} ({e}); restarting 0.005 beyond",
                    o.harmonics,
                    pl / w
                );
                start = (pl + 0.005 * w).min(hi);
                x = hb
                    .solve(&xl, start, &NewtonSettings::default().max_iterations(100))?
                    .x;
            }
            _ => break,
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let mut rows = Vec::with_capacity(points.len());
    for p in &points {
        let power = contact_power(&mut hb, &p.x, p.p)?;
        rows.push([
            p.p / w,
            p.p,
            power,
            hb.amplitude(&p.x, 0, 1),
            hb.amplitude(&p.x, 0, 2),
        ]);
    }
    Ok(Curve {
        rows,
        wall_s,
        restarts,
    })
}

/// HB solved at the given ratios one after the other
/// (`support::hb_march`: secant predictor, chord Newton): the HB counterpart
/// of the time-domain sweep. Returns the powers and the wall time.
fn hb_points(
    nd: usize,
    o: &Options,
    ratios: &[f64],
    reduced: bool,
) -> support::Result<(Vec<f64>, f64)> {
    let t0 = Instant::now();
    let mut hb = disk_hb(nd, o, reduced)?;
    let w = presets::omega_nd_open(nd);
    let omegas: Vec<f64> = ratios.iter().map(|r| r * w).collect();
    let newton = NewtonSettings::default().max_iterations(100).chord(0.25)?;
    let m = march(&mut hb, &omegas, &newton, Predictor::Secant)?;
    let mut out = Vec::with_capacity(ratios.len());
    for (x, &omega) in m.x.iter().zip(&omegas) {
        out.push(contact_power(&mut hb, x, omega)?);
    }
    Ok((out, t0.elapsed().as_secs_f64()))
}

/// Local maxima of `y(x)` over a sampled curve, refined by a parabola
/// through the three points around each if `refine`: `(x, y)`.
fn peaks(pts: &[(f64, f64)], refine: bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for k in 1..pts.len().saturating_sub(1) {
        let ((x0, y0), (x1, y1), (x2, y2)) = (pts[k - 1], pts[k], pts[k + 1]);
        if y1 > y0 && y1 >= y2 {
            let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
            let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
            let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
            let c = y1 - a * x1 * x1 - b * x1;
            if refine && a < 0.0 {
                out.push((-b / (2.0 * a), c - b * b / (4.0 * a)));
            } else {
                out.push((x1, y1));
            }
        }
    }
    out
}

/// The time-domain points: tuned disk from rest at Fig. 13's sweep settings.
struct TdPoint {
    ratio: f64,
    mean: f64,
    min: f64,
    max: f64,
    wall_s: f64,
}

fn time_domain(nd: usize, ratios: &[f64]) -> support::Result<Vec<TdPoint>> {
    let full = Settings::full();
    let s = Settings {
        transient: full.sweep_transient,
        steady_periods: 2,
        samples_per_period: 100,
        lyapunov_periods: 0,
        ..full
    };
    let mut out = Vec::with_capacity(ratios.len());
    for &r in ratios {
        let t0 = Instant::now();
        let run = run_case(nd, r, Variant::Tuned, &s, false)?;
        let wall_s = t0.elapsed().as_secs_f64();
        let p = &run.power;
        let mean = p.iter().sum::<f64>() / p.len() as f64;
        let min = p.iter().copied().fold(f64::INFINITY, f64::min);
        let max = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        eprintln!("  time domain {nd} ND ratio {r:.3}: P = {mean:.5} ({wall_s:.2} s)");
        out.push(TdPoint {
            ratio: r,
            mean,
            min,
            max,
            wall_s,
        });
    }
    Ok(out)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn json_pairs(v: &[(f64, f64)]) -> String {
    let items: Vec<String> = v.iter().map(|(a, b)| format!("[{a:.5},{b:.6}]")).collect();
    format!("[{}]", items.join(","))
}

/// What one nodal diameter measured.
struct NdResult {
    nd: usize,
    curve: Curve,
    /// The same curve at the doubled truncation.
    curve15: Curve,
    hb_at: Vec<f64>,
    hb_at_s: f64,
    hb15_at: Vec<f64>,
    /// Superharmonic peak on a fine grid (1 ND): `(ratio, P)` at H and at the doubled H.
    fine: Option<((f64, f64), (f64, f64))>,
    td: Vec<TdPoint>,
    td_s: f64,
}

fn run() -> support::Result<()> {
    let (o, rest) = parse_args()?;
    let Some(cli) = Cli::parse(
        "hb_disk_frf",
        "30-blade disk, 1 ND and 2 ND running waves of eq. 13: HB with one-sector \
         reduction (--harmonics H, --samples N_t) against the time-domain sweep of Fig. 13; \
         --bench: full-ring HB and repeats (--repeat R).",
        rest,
    )?
    else {
        return Ok(());
    };
    let start = Instant::now();
    let ratios: Vec<f64> = if cli.quick {
        vec![0.4, 0.5, 0.55, 0.575, 0.6, 0.8, 0.95, 1.0, 1.2]
    } else {
        Settings::full().sweep
    };
    let nds: Vec<usize> = match o.nd {
        Some(nd) => vec![nd],
        None if cli.quick => vec![1],
        None => vec![1, 2],
    };
    // the truncation check: H doubled, N_t doubled
    let o15 = Options {
        harmonics: 2 * o.harmonics + 1,
        samples: 2 * o.samples,
        ..o
    };
    let mut results = Vec::new();
    for &nd in &nds {
        eprintln!(
            "{nd} ND: HB curve, H = {}, N_t = {} …",
            o.harmonics, o.samples
        );
        let curve = hb_curve(nd, &o, true)?;
        eprintln!("  {} points in {:.3} s", curve.rows.len(), curve.wall_s);
        let curve15 = hb_curve(nd, &o15, true)?;
        eprintln!(
            "  H = {}, N_t = {}: {} points in {:.3} s",
            o15.harmonics,
            o15.samples,
            curve15.rows.len(),
            curve15.wall_s
        );
        let (hb_at, hb_at_s) = hb_points(nd, &o, &ratios, true)?;
        eprintln!(
            "  HB at the {} sweep ratios in {hb_at_s:.3} s",
            ratios.len()
        );
        let (hb15_at, _) = hb_points(nd, &o15, &ratios, true)?;
        // the superharmonic peak of the 1-ND curve (2ω on the 2-ND wave) on a
        // fine grid, at both truncations
        let fine = if nd == 1 {
            let grid: Vec<f64> = (0..=100).map(|k| 0.55 + 0.0005 * f64::from(k)).collect();
            let top = |p: Vec<f64>| {
                let pts: Vec<(f64, f64)> = grid.iter().copied().zip(p).collect();
                peaks(&pts, true)
                    .into_iter()
                    .next()
                    .unwrap_or((f64::NAN, f64::NAN))
            };
            Some((
                top(hb_points(nd, &o, &grid, true)?.0),
                top(hb_points(nd, &o15, &grid, true)?.0),
            ))
        } else {
            None
        };
        eprintln!("{nd} ND: time-domain sweep, {} ratios …", ratios.len());
        let t0 = Instant::now();
        let td = time_domain(nd, &ratios)?;
        let td_s = t0.elapsed().as_secs_f64();
        results.push(NdResult {
            nd,
            curve,
            curve15,
            hb_at,
            hb_at_s,
            hb15_at,
            fine,
            td,
            td_s,
        });
    }

    // --bench: the one-sector curve repeated, the full 30-blade curve once
    let mut bench = String::new();
    if o.bench {
        let mut one = Vec::new();
        let mut one_at = Vec::new();
        for _ in 0..o.repeat {
            one.push(hb_curve(1, &o, true)?.wall_s);
            one_at.push(hb_points(1, &o, &ratios, true)?.1);
        }
        eprintln!(
            "1 ND: full 30-blade HB (no reduction) at the sweep ratios and along the curve …"
        );
        let (p_full, full_at) = hb_points(1, &o, &ratios, false)?;
        let diff = p_full
            .iter()
            .zip(&results[0].hb_at)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        let full = hb_curve(1, &o, false)?;
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let (one_min, one_at_min) = (min(&one), min(&one_at));
        let n_one = results[0].curve.rows.len() as f64;
        let per_point = (full.wall_s / full.rows.len() as f64) / (one_min / n_one);
        bench = format!(
            ",\"bench\":{{\"repeat\":{},\"one_sector_at_sweep_min_s\":{one_at_min:.4},\"full_at_sweep_s\":{full_at:.3},\"ratio_full_one_sector_at_sweep\":{:.1},\"full_vs_one_sector_max_rel_power_diff\":{diff:.2e},\"one_sector_curve_min_s\":{one_min:.4},\"one_sector_curve_median_s\":{:.4},\"one_sector_points\":{},\"full_curve_s\":{:.3},\"full_points\":{},\"ratio_full_one_sector_per_curve_point\":{per_point:.1},\"ratio_td_to_hb_at_sweep_min\":{:.1},\"ratio_td_to_hb_curve_min\":{:.1}}}",
            o.repeat,
            full_at / one_at_min,
            median(one.clone()),
            n_one,
            full.wall_s,
            full.rows.len(),
            results[0].td_s / one_at_min,
            results[0].td_s / one_min,
        );
        eprintln!(
            "  at the sweep ratios: full {full_at:.3} s, one sector {one_at_min:.4} s ({:.1}×, powers equal to {diff:.1e}); curve per point {per_point:.1}×",
            full_at / one_at_min
        );
    }

    // CSV files
    let mut rows = Vec::new();
    let mut td_rows = Vec::new();
    for r in &results {
        for (hh, cv) in [(o.harmonics, &r.curve), (o15.harmonics, &r.curve15)] {
            for c in &cv.rows {
                rows.push([r.nd as f64, hh as f64, c[0], c[1], c[2], c[3], c[4]]);
            }
        }
        for (k, p) in r.td.iter().enumerate() {
            td_rows.push([
                r.nd as f64,
                p.ratio,
                p.ratio * presets::omega_nd_open(r.nd),
                p.mean,
                p.min,
                p.max,
                r.hb_at[k],
                r.hb15_at[k],
                p.wall_s,
            ]);
        }
    }
    cli.save_csv(
        "hb_disk_frf.csv",
        &[
            "nd",
            "harmonics",
            "ratio",
            "omega",
            "power",
            "amplitude_h1",
            "amplitude_h2",
        ],
        &rows,
    )?;
    cli.save_csv(
        "hb_disk_frf_time_domain.csv",
        &[
            "nd",
            "ratio",
            "omega",
            "td_power_mean",
            "td_power_min",
            "td_power_max",
            "hb_power",
            "hb_power_h2x",
            "td_wall_s",
        ],
        &td_rows,
    )?;

    // the figure: per ND, the whole range and the subharmonic range enlarged
    let mut fig = Figure::new(results.len(), 2)
        .size(1900, 850 * results.len() as u32)
        .title(format!(
            "Disk, running waves of eq. 13: harmonic balance (one sector, H = {}, N_t = {}) \
         against the time-domain sweep (Fig. 13, tuned disk from rest)",
            o.harmonics, o.samples
        ));
    let mut summary = Vec::new();
    for r in &results {
        let hb_line: Vec<(f64, f64)> = r.curve.rows.iter().map(|c| (c[0], c[2])).collect();
        let td_pts: Vec<(f64, f64)> = r.td.iter().map(|p| (p.ratio, p.mean)).collect();
        // HB: dense branch, parabola through the points around each maximum;
        // time domain: the largest sampled points (the grid is too coarse
        // around the resonance for a parabola)
        let hb_peaks = peaks(&hb_line, true);
        let hb15_line: Vec<(f64, f64)> = r.curve15.rows.iter().map(|c| (c[0], c[2])).collect();
        let hb15_peaks = peaks(&hb15_line, true);
        let td_peaks = peaks(&td_pts, false);
        for (k, (lo, hi)) in [(0.4, 1.2), (0.4, 0.85)].into_iter().enumerate() {
            let ymax = hb_line
                .iter()
                .chain(&hb15_line)
                .chain(&td_pts)
                .filter(|p| p.0 <= hi + 1e-9)
                .map(|p| p.1)
                .fold(0.0, f64::max);
            let title = if k == 0 {
                format!(
                    "({}) {} ND, whole sweep",
                    if r.nd == 1 { 'a' } else { 'c' },
                    r.nd
                )
            } else {
                format!(
                    "({}) {} ND, ω/Ω_{}ND ≤ 0.85 (enlarged)",
                    if r.nd == 1 { 'b' } else { 'd' },
                    r.nd,
                    r.nd
                )
            };
            let panel = Panel::new(title)
                .x_label(format!("excitation frequency ω/Ω_{}ND", r.nd))
                .y_label("normalised dissipated power per contact")
                .x_range(lo, hi)
                .y_range(0.0, 1.08 * ymax)
                .legend(Legend::UpperLeft)
                .series(
                    Series::line(hb_line.iter().copied().filter(|p| p.0 <= hi + 1e-9))
                        .label(format!("HB, one sector, H = {}", o.harmonics))
                        .color_index(0)
                        .stroke(2),
                )
                .series(
                    Series::scatter(td_pts.iter().copied().filter(|p| p.0 <= hi + 1e-9), 5)
                        .label("time domain (Fig. 13 sweep, tuned)")
                        .color_index(1),
                )
                .series(
                    Series::line(hb15_line.iter().copied().filter(|p| p.0 <= hi + 1e-9))
                        .label(format!(
                            "HB, one sector, H = {}, N_t = {}",
                            o15.harmonics, o15.samples
                        ))
                        .color_index(2)
                        .dashed(),
                )
                .series(
                    Series::scatter(hb_peaks.iter().copied().filter(|p| p.0 <= hi + 1e-9), 8)
                        .label("HB peaks (parabola through the branch points)")
                        .color_index(3),
                );
            fig.push(panel);
        }
        let rel: Vec<f64> =
            r.td.iter()
                .zip(&r.hb_at)
                .map(|(p, h)| (h - p.mean) / p.mean)
                .collect();
        let trunc = r
            .hb_at
            .iter()
            .zip(&r.hb15_at)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        let (imax, max_rel) = rel
            .iter()
            .enumerate()
            .map(|(i, v)| (i, v.abs()))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        for ((p, (h, e)), h2) in r.td.iter().zip(r.hb_at.iter().zip(&rel)).zip(&r.hb15_at) {
            println!(
                "{} ND ratio {:.3}: time domain {:.5}, HB {:.5} ({:+.2} %), HB H = {} {:.5} ({:+.2} %)",
                r.nd,
                p.ratio,
                p.mean,
                h,
                100.0 * e,
                o15.harmonics,
                h2,
                100.0 * (h2 - p.mean) / p.mean
            );
        }
        let max_rel2 =
            r.td.iter()
                .zip(&r.hb15_at)
                .map(|(p, h)| ((h - p.mean) / p.mean).abs())
                .fold(0.0, f64::max);
        let fine = r.fine.map_or(String::new(), |(a, b)| {
            format!(
                ",\"superharmonic_peak_fine\":{{\"h{}\":[{:.5},{:.6}],\"h{}\":[{:.5},{:.6}]}}",
                o.harmonics, a.0, a.1, o15.harmonics, b.0, b.1
            )
        });
        summary.push(format!(
            "\"nd{}\":{{\"hb_points\":{},\"hb_curve_s\":{:.4},\"hb_at_sweep_s\":{:.4},\"td_sweep_s\":{:.2},\"sweep_ratios\":{},\"ratio_td_to_hb_curve\":{:.1},\"ratio_td_to_hb_at_sweep\":{:.1},\"hb_peaks\":{},\"hb{}_points\":{},\"hb{}_curve_s\":{:.4},\"hb{}_peaks\":{},\"restarts\":[{},{}],\"td_peaks\":{},\"max_rel_diff_hb_td\":{max_rel:.4},\"max_rel_diff_at_ratio\":{:.3},\"max_rel_diff_hb{}_td\":{max_rel2:.4},\"truncation_h{}_vs_h{}\":{trunc:.2e}{fine}}}",
            r.nd,
            r.curve.rows.len(),
            r.curve.wall_s,
            r.hb_at_s,
            r.td_s,
            r.td.len(),
            r.td_s / r.curve.wall_s,
            r.td_s / r.hb_at_s,
            json_pairs(&hb_peaks),
            o15.harmonics,
            r.curve15.rows.len(),
            o15.harmonics,
            r.curve15.wall_s,
            o15.harmonics,
            json_pairs(&hb15_peaks),
            r.curve.restarts,
            r.curve15.restarts,
            json_pairs(&td_peaks),
            r.td[imax].ratio,
            o15.harmonics,
            o.harmonics,
            o15.harmonics,
        ));
    }
    cli.save_figure(&fig, "hb_disk_frf.png")?;
    println!(
        "{{\"example\":\"hb_disk_frf\",\"harmonics\":{},\"time_samples\":{},{}{bench},\"wall_s\":{:.1}}}",
        o.harmonics,
        o.samples,
        summary.join(","),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

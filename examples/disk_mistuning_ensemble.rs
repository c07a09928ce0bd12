//! Mistuning of the 30-blade disk as a seed ensemble (sec. 4 of the paper,
//! Figs. 10–13): the blade-frequency mistuning amplitude is calibrated on the
//! experimental open 1-ND pair split of Table 1, then cases (a)–(d), 1 ND and
//! 2 ND, are run on every draw (preset LuGre contacts, from rest) and reported
//! as bands (median, 10–90 %) over the draws, beside the tuned disk.
//! Calibration, patterns and metrics: `examples/support/mistuning.rs`.
//!
//! Writes (`--out DIR`, default `target/figures/`):
//!
//! * `disk_mistuning_calibration.csv` — the amplitude and the split bands
//!   (open 1 ND, bonded 1 ND, bonded 2 ND) against the experiment's;
//! * `disk_mistuning_runs.csv` — one row per draw, ND and case;
//! * `disk_mistuning_summary.csv` — per ND and case: tuned value and
//!   10 %, 50 %, 90 % quantiles over the draws of the mean, least and most
//!   active contact power, the participation ratio and max/min power;
//! * `disk_mistuning_ensemble.png`.
//!
//! ```text
//! cargo run --release --example disk_mistuning_ensemble -- --out docs/figures
//! cargo run --release --example disk_mistuning_ensemble -- --quick   # 4 draws, short transient
//! ```

mod support;

use rayon::prelude::*;
use support::disk::CASES;
use support::mistuning::{self, participation, quantile, CALIBRATION_DRAWS};
use support::model_forms::{self, Forcing, Form, Job, Lengths, Measured};
use support::{Cli, Figure, Legend, Panel, Series};

/// Draws of the dynamic ensemble.
const DRAWS: usize = 24;
const QUANTILES: [f64; 3] = [0.1, 0.5, 0.9];

/// One run: draw (`None`: tuned), the measurement.
struct Run {
    draw: Option<usize>,
    m: Measured,
}

fn pmax_over_min(m: &Measured) -> f64 {
    m.power_max() / m.power_min().max(1e-300)
}

fn run() -> support::Result<()> {
    let Some(cli) = Cli::from_env(
        "disk_mistuning_ensemble",
        "Seed ensemble of blade mistuning calibrated on Table 1's open 1-ND split; \
         cases (a)–(d), 1 and 2 ND, as bands.",
    )?
    else {
        return Ok(());
    };
    let draws = if cli.quick { 4 } else { DRAWS };
    let len = if cli.quick {
        Lengths {
            transient: 300.0,
            steady_periods: 2,
            record_periods: 2,
            samples_per_period: 200,
            lyapunov_periods: 0,
            lyapunov_transient: 0,
        }
    } else {
        Lengths {
            transient: 600.0,
            steady_periods: 8,
            record_periods: 3,
            samples_per_period: 400,
            lyapunov_periods: 0,
            lyapunov_transient: 0,
        }
    };

    // ---- calibration on the open 1-ND split ----
    let target = mistuning::experimental_split(true, 1).ok_or("Table 1: no open 1-ND pair")?;
    let a = mistuning::calibrate(target, CALIBRATION_DRAWS)?;
    eprintln!(
        "calibrated blade mistuning: Ω_i/Ω = 1 + a·U(−1, 1), a = {a:.5} \
         (median open 1-ND split {target:.5} over {CALIBRATION_DRAWS} draws)"
    );
    let mut split_rows = Vec::new();
    let mut per_draw_splits = Vec::new();
    let mut cal = [Vec::new(), Vec::new(), Vec::new()];
    for id in 0..CALIBRATION_DRAWS {
        let s = mistuning::splits(&mistuning::pattern(a, id))?;
        let v = [s.open1, s.bonded1, s.bonded2].map(|x| x.unwrap_or(f64::NAN));
        for (c, x) in cal.iter_mut().zip(v) {
            c.push(x);
        }
        per_draw_splits.push(v);
    }
    for (k, (name, open, nd)) in [
        ("open 1 ND", true, 1),
        ("bonded 1 ND", false, 1),
        ("bonded 2 ND", false, 2),
    ]
    .into_iter()
    .enumerate()
    {
        let exp = mistuning::experimental_split(open, nd).unwrap_or(f64::NAN);
        let q = QUANTILES.map(|p| quantile(&cal[k], p).unwrap_or(f64::NAN));
        let unidentified = cal[k].iter().filter(|x| !x.is_finite()).count();
        eprintln!(
            "  {name}: experiment {:.3} %, ensemble median {:.3} % (10–90 %: {:.3}–{:.3} %), \
             pair not identified in {unidentified} draws",
            100.0 * exp,
            100.0 * q[1],
            100.0 * q[0],
            100.0 * q[2]
        );
        split_rows.push(vec![
            k as f64,
            a,
            exp,
            q[0],
            q[1],
            q[2],
            unidentified as f64,
        ]);
    }
    cli.save_csv(
        "disk_mistuning_calibration.csv",
        &[
            "split",
            "amplitude",
            "experiment",
            "ensemble_p10",
            "ensemble_median",
            "ensemble_p90",
            "unidentified_draws",
        ],
        &split_rows,
    )?;

    // ---- the dynamic ensemble ----
    let mut jobs: Vec<(Option<usize>, usize, f64)> = Vec::new();
    for nd in [1, 2] {
        for &(_, r) in &CASES {
            jobs.push((None, nd, r));
            for id in 0..draws {
                jobs.push((Some(id), nd, r));
            }
        }
    }
    eprintln!(
        "{} runs ({draws} draws + tuned, 4 cases, 1 and 2 ND) …",
        jobs.len()
    );
    let start = std::time::Instant::now();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs: Vec<Run> = jobs
        .par_iter()
        .map(|&(draw, nd, r)| {
            let job = Job::new(Form::Preset, Forcing::Pulses, nd, r);
            let freqs = draw.map_or([1.0; stickslip::presets::BLADES], |id| {
                mistuning::pattern(a, id)
            });
            let m = model_forms::run_mistuned(job, &len, freqs)
                .map_err(|e| format!("draw {draw:?} {nd} ND ratio {r}: {e}"))?;
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            eprintln!(
                "  [{k}/{}] draw {draw:?} {nd} ND ratio {r}: P = {:.4} [{:.4}, {:.4}], PR {:.3}, \
                 {:.1} s",
                jobs.len(),
                m.power_mean(),
                m.power_min(),
                m.power_max(),
                participation(&m.power),
                m.seconds
            );
            Ok(Run { draw, m })
        })
        .collect::<Result<Vec<_>, String>>()?;
    eprintln!("ensemble done in {:.1} s", start.elapsed().as_secs_f64());

    let mut rows = Vec::new();
    for r in &runs {
        let s = r.draw.map_or([0.0; 3], |id| per_draw_splits[id]);
        rows.push(vec![
            r.draw.map_or(-1.0, |d| d as f64),
            r.m.job.nd as f64,
            r.m.job.ratio,
            if r.draw.is_some() { a } else { 0.0 },
            s[0],
            s[1],
            s[2],
            r.m.power_mean(),
            r.m.power_min(),
            r.m.power_max(),
            participation(&r.m.power),
            r.m.stick_mean(),
            r.m.cycles as f64,
            f64::from(u8::from(r.m.passive)),
        ]);
    }
    cli.save_csv(
        "disk_mistuning_runs.csv",
        &[
            "draw",
            "nd",
            "ratio",
            "amplitude",
            "split_open_1nd",
            "split_bonded_1nd",
            "split_bonded_2nd",
            "power_mean",
            "power_min",
            "power_max",
            "participation",
            "stick_mean",
            "distinct_cycles",
            "passive",
        ],
        &rows,
    )?;

    // ---- bands ----
    type Metric = fn(&Measured) -> f64;
    let metrics: [(&str, Metric); 5] = [
        ("power_mean", Measured::power_mean),
        ("power_min", Measured::power_min),
        ("power_max", Measured::power_max),
        ("participation", |m| participation(&m.power)),
        ("max_over_min", pmax_over_min),
    ];
    let mut header = vec!["nd".to_string(), "ratio".to_string()];
    for (name, _) in &metrics {
        for s in ["tuned", "p10", "median", "p90"] {
            header.push(format!("{name}_{s}"));
        }
    }
    let mut summary = Vec::new();
    println!("\nmistuning ensemble (a = {a:.4}, {draws} draws): tuned | median [10 %, 90 %]");
    for nd in [1, 2] {
        for &(c, r) in &CASES {
            let sel = |d: bool| {
                runs.iter().filter(move |x| {
                    x.m.job.nd == nd && x.m.job.ratio == r && x.draw.is_some() == d
                })
            };
            let tuned = sel(false).next().ok_or("tuned run missing")?;
            let mut row = vec![nd as f64, r];
            let mut text = format!("  {nd} ND ({c}):");
            for (name, f) in &metrics {
                let v: Vec<f64> = sel(true).map(|x| f(&x.m)).collect();
                let q = QUANTILES.map(|p| quantile(&v, p).unwrap_or(f64::NAN));
                row.extend([f(&tuned.m), q[0], q[1], q[2]]);
                text.push_str(&format!(
                    " {name} {:.4} | {:.4} [{:.4}, {:.4}];",
                    f(&tuned.m),
                    q[1],
                    q[0],
                    q[2]
                ));
            }
            println!("{text}");
            summary.push(row);
        }
    }
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    cli.save_csv("disk_mistuning_summary.csv", &h, &summary)?;
    figure(&cli, a, draws, &summary)?;
    Ok(())
}

/// Column of metric `k`, statistic `s` (0 tuned, 1 p10, 2 median, 3 p90).
fn col(k: usize, s: usize) -> usize {
    2 + 4 * k + s
}

/// One panel: title, y label, the metrics drawn (column, name), case (a) only.
type PanelSpec = (String, &'static str, Vec<(usize, &'static str)>, bool);

fn figure(cli: &Cli, a: f64, draws: usize, summary: &[Vec<f64>]) -> support::Result<()> {
    let mut fig = Figure::new(2, 3).size(2100, 1300).title(format!(
        "Mistuned disk, seed ensemble of {draws} draws (blade frequencies 1 ± {:.1} %, calibrated on \
         Table 1's open 1-ND split): median and 10–90 % band; black dots: tuned disk",
        100.0 * a
    ));
    let case_x: Vec<f64> = CASES.iter().map(|c| c.1).collect();
    for nd in [1, 2] {
        let rows: Vec<&Vec<f64>> = summary.iter().filter(|r| r[0] == nd as f64).collect();
        // (title, y label, metrics drawn, case filter)
        let panels: [PanelSpec; 3] = [
            (
                format!("{nd} ND, case (a) ω/Ω = 1: contact power"),
                "normalised dissipated power",
                vec![
                    (1, "least active contact"),
                    (0, "mean over contacts"),
                    (2, "most active contact"),
                ],
                true,
            ),
            (
                format!("{nd} ND, cases (b)–(d): contact power"),
                "normalised dissipated power",
                vec![
                    (1, "least active contact"),
                    (0, "mean over contacts"),
                    (2, "most active contact"),
                ],
                false,
            ),
            (
                format!("{nd} ND: localisation, participation ratio (ΣP)²/(NΣP²)"),
                "participation ratio (1 = even)",
                vec![(3, "participation ratio")],
                false,
            ),
        ];
        for (pi, (title, ylab, ms, only_a)) in panels.into_iter().enumerate() {
            let keep = |r: &&&Vec<f64>| {
                if pi == 2 {
                    true
                } else {
                    (r[1] == 1.0) == only_a
                }
            };
            let sel: Vec<&&Vec<f64>> = rows.iter().filter(keep).collect();
            let mut top: f64 = 0.0;
            for r in &sel {
                for (k, _) in &ms {
                    top = top.max(r[col(*k, 3)]).max(r[col(*k, 0)]);
                }
            }
            let mut p = Panel::new(title)
                .x_label(format!("excitation frequency ω/Ω_{nd}ND,open"))
                .y_label(ylab)
                .legend(if pi == 2 {
                    Legend::LowerLeft
                } else {
                    Legend::UpperLeft
                })
                .y_range(0.0, if pi == 2 { 1.15 } else { 1.5 * top });
            p = if only_a {
                p.x_range(0.9, 1.1)
            } else if pi == 2 {
                p.x_range(0.4, 1.1)
            } else {
                p.x_range(0.4, 0.85)
            };
            if !only_a {
                p.push(
                    Series::vlines(case_x.iter().copied().filter(|&x| pi == 2 || x < 1.0))
                        .dashed()
                        .color(support::RGBColor(170, 170, 170))
                        .label("cases"),
                );
            }
            let nm = ms.len() as f64;
            for (j, (k, name)) in ms.iter().enumerate() {
                let dx = 0.012 * (j as f64 - 0.5 * (nm - 1.0));
                let ci = j + 1;
                let med: Vec<(f64, f64)> = sel.iter().map(|r| (r[1] + dx, r[col(*k, 2)])).collect();
                p.push(
                    Series::scatter(med, 6)
                        .color_index(ci)
                        .label(format!("{name}, median")),
                );
                for (n, r) in sel.iter().enumerate() {
                    let band =
                        Series::line([(r[1] + dx, r[col(*k, 1)]), (r[1] + dx, r[col(*k, 3)])])
                            .color_index(ci)
                            .stroke(3);
                    p.push(if n == 0 && j == 0 {
                        band.label("bar: 10–90 % of the draws")
                    } else {
                        band
                    });
                }
                // the tuned disk: every contact the same, one marker per case
                if *k == 0 || *k == 3 {
                    let tuned: Vec<(f64, f64)> =
                        sel.iter().map(|r| (r[1] + dx, r[col(*k, 0)])).collect();
                    p.push(
                        Series::scatter(tuned, 4)
                            .color(support::RGBColor(0, 0, 0))
                            .label("tuned disk (all contacts equal)"),
                    );
                }
            }
            fig.push(p);
        }
    }
    cli.save_figure(&fig, "disk_mistuning_ensemble.png")?;
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

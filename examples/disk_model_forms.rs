//! Model-form study of the 30-blade disk (sec. 4 of the paper): cases (a)–(d)
//! and the Fig. 13 sweep, 1 ND and 2 ND, for three contact models with the
//! same bonded stiffness (Table 1), the 2-ND cases at the printed
//! Ω_2ND = 43.10 Hz, and the 1-ND sweep under pure-sine forcing of the
//! pulses' fundamental (the superharmonic test). Models, forcing and the
//! stick metric: `examples/support/model_forms.rs`.
//!
//! Writes (`--out DIR`, default `target/figures/`):
//!
//! * `disk_model_forms_cases.csv` — one row per case and model (columns of
//!   `model_forms::HEADER`; `form` 0 = preset, 1 = κ = 0, 2 = Jenkins;
//!   `forcing` 0 = pulses, 1 = sine; `reference_omega` the Ω the ratio refers
//!   to: Ω_nd,open of the presets, or 43.10/43 for the misprint check;
//!   `lyapunov` the largest Lyapunov exponent with the uniform 0-ND motion
//!   projected out, 30 periods after 5 of alignment, NaN where not estimated);
//! * `disk_model_forms_sweep.csv` — the same columns, one row per sweep point;
//! * `disk_model_forms.png` — mean contact power vs ω/Ω_nd,open, per model,
//!   1 ND (with the sine forcing) and 2 ND, whole range and subharmonic range;
//!   form (iv) too, from `disk_model_forms_series_sweep.csv` of the
//!   `disk_model_forms_series` example where that file is in the output
//!   directory (`--figures` redraws it from the CSV files, no runs);
//! * `disk_space_time_dft.png` — amplitudes of the contact motion's space–time
//!   DFT at `(pω, p·ND)`, p = 1…4, along the 1-ND sweep (columns `dft_p1…4`
//!   of the CSV files).
//!
//! ```text
//! cargo run --release --example disk_model_forms -- --out docs/figures
//! cargo run --release --example disk_model_forms -- --quick   # coarse, ~1/10 of the time
//! cargo run --release --example disk_model_forms -- --out docs/figures --only sweep1:0.49,sweep1:0.7 --form jenkins
//! cargo run --release --example disk_model_forms -- --diagnose sweep1:0.49,sweep1:0.7
//! cargo run --release --example disk_model_forms -- --audit sweep1:0.49,sweep1:0.7
//! cargo run --release --example disk_model_forms -- --out docs/figures --figures
//! ```
//!
//! `--only LIST` reruns only the runs picked (`sweepND:RATIO`, `caseND:RATIO`;
//! pulses; `--form preset|kappa0|jenkins` to narrow) and replaces their rows
//! in the existing CSV files (figures not redrawn). `--diagnose LIST` repeats
//! Jenkins runs and prints every dissipation sample below −10⁻¹² with the
//! contact's mode, force, slip guard `m·ṡ` on the sample and on an accurately
//! integrated state, the switches nearby, and an energy audit of the window,
//! at the study's tolerances and at rtol 10⁻¹⁰ (nothing written). `--audit LIST`
//! measures the energy balance `W_in = W_visc + Σ E_j + ΔE_stored` of the
//! runs' measuring windows for every form (`--form` to narrow, `series` for
//! form (iv)), the window integrated again from the run-in's state at each
//! rtol of `--audit-rtol` and panel count per period of `--audit-spp`
//! (`model_forms::energy_audit`; nothing written).

mod support;

use rayon::prelude::*;
use support::disk::CASES;
use support::model_forms::{self, Forcing, Form, Job, Lengths, Measured};
use support::{Cli, Figure, Legend, Panel, Series};

/// Printed 2-ND open frequency of Table 1 (43.10 Hz) over the blade's 43 Hz.
const OMEGA_2ND_PRINTED: f64 = 43.10 / 43.0;

fn sweep_grid(quick: bool, nd: usize) -> Vec<f64> {
    if quick {
        return vec![0.45, 0.5, 0.575, 0.65, 0.8, 1.0];
    }
    let fine: Vec<f64> = (0..=10).map(|k| 0.45 + 0.025 * f64::from(k)).collect();
    let mut g: Vec<f64> = if nd == 1 {
        [0.40].into_iter().chain(fine).collect()
    } else {
        (0..=6).map(|k| 0.40 + 0.05 * f64::from(k)).collect()
    };
    g.extend([0.75, 0.80, 0.85, 0.90, 0.95, 1.00, 1.05, 1.10, 1.20]);
    if nd == 1 {
        // refined to 0.005 around the superharmonic peak and the resonance
        g.extend((0..=40).map(|k| 0.45 + 0.005 * f64::from(k)));
        g.extend((0..=20).map(|k| 0.95 + 0.005 * f64::from(k)));
    }
    // one point per 10⁻⁶ of ratio
    let mut g: Vec<f64> = g.into_iter().map(|r| (r * 1e6).round() / 1e6).collect();
    g.sort_by(f64::total_cmp);
    g.dedup();
    g
}

fn run_all(jobs: Vec<Job>, len: &Lengths, what: &str) -> support::Result<Vec<Measured>> {
    println!("{what}: {} runs …", jobs.len());
    jobs.par_iter()
        .map(|&j| {
            let m = model_forms::run(j, len).map_err(|e| {
                format!(
                    "{:?} {:?} {} ND ω/Ω = {}: {e}",
                    j.form, j.forcing, j.nd, j.ratio
                )
            })?;
            println!(
                "  {:<10} {:?} {} ND ratio {:.3} (Ω_ref {:.4}): P = {:.4} [{:.4}, {:.4}], stick {:.3}, \
                 cycles {}, k = {:?}, min rate {:.1e}, {:.1} s",
                format!("{:?}", j.form),
                j.forcing,
                j.nd,
                j.ratio,
                j.reference,
                m.power_mean(),
                m.power_min(),
                m.power_max(),
                m.stick_mean(),
                m.cycles,
                m.strobe_period,
                m.min_rate,
                m.seconds
            );
            Ok(m)
        })
        .collect::<Result<Vec<_>, String>>()
        .map_err(Into::into)
}

fn save(cli: &Cli, file: &str, runs: &[Measured]) -> support::Result<()> {
    let rows: Vec<Vec<f64>> = runs.iter().map(Measured::row).collect();
    cli.save_csv(file, &model_forms::HEADER, &rows)?;
    Ok(())
}

/// `--only` / `--diagnose` entries: `sweep1:0.49` (sweep, ND, ratio) or
/// `case2:0.56` (case table, ND, ratio); pulses, every form unless `--form`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pick {
    sweep: bool,
    nd: usize,
    ratio: f64,
}

impl Pick {
    fn parse(s: &str) -> support::Result<Self> {
        let bad = || format!("`{s}`: expected sweepND:RATIO or caseND:RATIO, e.g. sweep1:0.49");
        let (head, ratio) = s.trim().split_once(':').ok_or_else(bad)?;
        let (sweep, nd) = if let Some(nd) = head.strip_prefix("sweep") {
            (true, nd)
        } else if let Some(nd) = head.strip_prefix("case") {
            (false, nd)
        } else {
            return Err(bad().into());
        };
        let nd = match nd {
            "1" => 1,
            "2" => 2,
            _ => return Err(bad().into()),
        };
        let ratio: f64 = ratio.parse().map_err(|_| bad())?;
        if !(ratio.is_finite() && ratio > 0.0) {
            return Err(bad().into());
        }
        Ok(Self {
            sweep,
            nd,
            ratio: (ratio * 1e6).round() / 1e6,
        })
    }
    /// Whether the job is this pick (pulses, the study's Ω_ref and transient).
    fn matches(&self, j: &Job, sweep: bool) -> bool {
        self.sweep == sweep
            && j.forcing == Forcing::Pulses
            && j.nd == self.nd
            && (j.ratio - self.ratio).abs() < 1e-9
            && (j.reference - stickslip::presets::omega_nd_open(j.nd)).abs() < 1e-12
            && j.transient_scale == 1.0
    }
}

/// The example's own options (the rest goes to [`Cli`]).
#[derive(Debug, Default)]
struct Selection {
    only: Option<Vec<Pick>>,
    /// `--figures`: redraw `disk_model_forms.png` from the CSV files, no runs.
    figures: bool,
    diagnose: Option<Vec<Pick>>,
    audit: Option<Vec<Pick>>,
    audit_rtol: Option<Vec<f64>>,
    audit_spp: Option<Vec<usize>>,
    form: Option<Form>,
}

const USAGE: &str = "selection:\n  \
    --figures        no runs: redraw disk_model_forms.png from disk_model_forms_sweep.csv and\n                   \
                     (form iv, if present) disk_model_forms_series_sweep.csv in the output dir\n  \
    --only LIST      only these runs, e.g. sweep1:0.49,sweep1:0.7,case2:0.56 (pulses, the\n                   \
                     study's Ω_ref and transient); their rows in the existing CSV files\n                   \
                     are replaced, the other rows kept; figures not redrawn\n  \
    --form F         with --only or --audit: this form only (preset, kappa0, jenkins;\n                   \
                     series with --audit)\n  \
    --diagnose LIST  Jenkins runs: every dissipation sample below −1e-12 examined (mode,\n                   \
                     guard on the sample and on an accurately integrated state, switches\n                   \
                     nearby), at the study's tolerances and at rtol 1e-10; nothing written\n  \
    --audit LIST     energy audit W_in = W_visc + ΣE + ΔE_stored of the runs' windows, every\n                   \
                     form (or --form): run-in at the study's tolerances, then the window\n                   \
                     at each rtol of --audit-rtol (default 1e-7,1e-10) and panels per period\n                   \
                     of --audit-spp (default 50,100,200,400,800,1600); nothing written";

fn split_args(args: Vec<String>) -> support::Result<(Selection, Vec<String>)> {
    let mut sel = Selection::default();
    let mut rest = Vec::new();
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .ok_or_else(|| format!("{a} needs a value\n\n{USAGE}"))
        };
        match a.as_str() {
            "--only" => {
                sel.only = Some(
                    value()?
                        .split(',')
                        .map(Pick::parse)
                        .collect::<support::Result<_>>()?,
                );
            }
            "--diagnose" => {
                sel.diagnose = Some(
                    value()?
                        .split(',')
                        .map(Pick::parse)
                        .collect::<support::Result<_>>()?,
                );
            }
            "--audit" => {
                sel.audit = Some(
                    value()?
                        .split(',')
                        .map(Pick::parse)
                        .collect::<support::Result<_>>()?,
                );
            }
            "--audit-rtol" => {
                sel.audit_rtol = Some(
                    value()?
                        .split(',')
                        .map(|v| {
                            v.trim()
                                .parse::<f64>()
                                .map_err(|e| format!("--audit-rtol: {e}"))
                        })
                        .collect::<Result<_, _>>()?,
                );
            }
            "--audit-spp" => {
                sel.audit_spp = Some(
                    value()?
                        .split(',')
                        .map(|v| {
                            v.trim()
                                .parse::<usize>()
                                .map_err(|e| format!("--audit-spp: {e}"))
                        })
                        .collect::<Result<_, _>>()?,
                );
            }
            "--figures" => sel.figures = true,
            "--form" => {
                sel.form = Some(match value()?.as_str() {
                    "preset" => Form::Preset,
                    "kappa0" => Form::NoResidual,
                    "jenkins" => Form::Jenkins,
                    "series" => Form::Series,
                    o => {
                        return Err(
                            format!("--form: preset, kappa0, jenkins or series, not `{o}`").into(),
                        )
                    }
                });
            }
            "-h" | "--help" => {
                rest.push(a);
                println!("{USAGE}\n");
            }
            _ => rest.push(a),
        }
    }
    if sel.form.is_some() && sel.only.is_none() && sel.audit.is_none() {
        return Err("--form needs --only or --audit".into());
    }
    if sel.form == Some(Form::Series) && sel.audit.is_none() {
        return Err("--form series: with --audit only (the study runs form (iv) in disk_model_forms_series)".into());
    }
    if [
        sel.only.is_some(),
        sel.diagnose.is_some(),
        sel.audit.is_some(),
        sel.figures,
    ]
    .iter()
    .filter(|&&b| b)
    .count()
        > 1
    {
        return Err("--only, --diagnose, --audit and --figures exclude each other".into());
    }
    Ok((sel, rest))
}

/// `--diagnose`: the Jenkins runs picked, at the study's tolerances and tighter.
fn diagnose(picks: &[Pick], case_len: &Lengths, sweep_len: &Lengths) -> support::Result<()> {
    for p in picks {
        let job = Job::new(Form::Jenkins, Forcing::Pulses, p.nd, p.ratio);
        let len = if p.sweep { sweep_len } else { case_len };
        for (rtol, atol) in [(1e-7, 1e-9), (1e-10, 1e-12)] {
            let start = std::time::Instant::now();
            let tol = stickslip::integrate::Tolerances::new(rtol, atol)?;
            let dg = model_forms::diagnose_jenkins(job, len, tol)?;
            println!(
                "{} {} ND ratio {} at rtol {rtol:e}, atol {atol:e}: min sample {:.3e} (rerun {:.3e}), \
                 {} samples below −1e-12, {} mode switches in the window, slipping at the window \
                 start {} → {} after consistent_modes, energy audit W_in − W_visc − ΔE = {:.6e} \
                 against Σ contact dissipation {:.6e} (difference {:.3e}; of which switch jumps \
                 {:.6e}, the rerun's breakaway jumps {:.6e}), {:.1} s",
                if p.sweep { "sweep" } else { "case" },
                p.nd,
                p.ratio,
                dg.min_rate,
                dg.rerun_min_rate,
                dg.negatives.len(),
                dg.switches,
                dg.slipping_at_start.0,
                dg.slipping_at_start.1,
                dg.audit.0,
                dg.audit.1,
                dg.audit.0 - dg.audit.1,
                dg.audit.2,
                dg.audit.3,
                start.elapsed().as_secs_f64()
            );
            for s in &dg.negatives {
                println!(
                    "  t = {:.9} contact {:2} mode {:+} λ = {:+.6} u̇ = {:+.6e} λṡ = {:+.3e} \
                     guard m·ṡ = {:+.3e}; step [{:.9}, {:.9}], accurate m·ṡ at t = {:+.3e} \
                     (rtol 1e-12: {:+.3e}); own switches before/after {:?}/{:?}; others within \
                     a sample: {:?}",
                    s.t,
                    s.contact,
                    s.mode,
                    s.force,
                    s.u_dot,
                    s.rate,
                    s.guard,
                    s.step.0,
                    s.step.1,
                    s.accurate_guard[0],
                    s.accurate_guard[1],
                    s.switches.0,
                    s.switches.1,
                    s.others
                );
            }
        }
    }
    Ok(())
}

/// `--audit`: the energy balance of the picked runs' windows, per form, at
/// each rtol and panel count (`model_forms::energy_audit`).
fn audit(
    picks: &[Pick],
    sel: &Selection,
    case_len: &Lengths,
    sweep_len: &Lengths,
) -> support::Result<()> {
    let rtols = sel.audit_rtol.clone().unwrap_or(vec![1e-7, 1e-10]);
    let spps = sel
        .audit_spp
        .clone()
        .unwrap_or(vec![50, 100, 200, 400, 800, 1600]);
    let grid: Vec<(f64, usize)> = rtols
        .iter()
        .flat_map(|&r| spps.iter().map(move |&s| (r, s)))
        .collect();
    let forms: Vec<Form> = match sel.form {
        Some(f) => vec![f],
        None => Form::ALL.to_vec(),
    };
    for p in picks {
        let len = if p.sweep { sweep_len } else { case_len };
        for &form in &forms {
            let start = std::time::Instant::now();
            let job = Job::new(form, Forcing::Pulses, p.nd, p.ratio);
            let rows = model_forms::energy_audit(job, len, &grid)?;
            println!(
                "{} {} ND ratio {} form {}: {} periods window, run-in {:.1} s",
                if p.sweep { "sweep" } else { "case" },
                p.nd,
                p.ratio,
                form.name(),
                len.record_periods,
                start.elapsed().as_secs_f64() - rows.iter().map(|r| r.seconds).sum::<f64>()
            );
            println!(
                "  {:>7} {:>5} {:>14} {:>12} {:>13} {:>14} {:>11} {:>10} {:>7} {:>6}",
                "rtol",
                "spp",
                "W_in",
                "W_visc",
                "ΔE_stored",
                "ΣE_contact",
                "residual",
                "rel",
                "steps",
                "s"
            );
            let mut simpson = Vec::new();
            for r in &rows {
                println!(
                    "  {:>7.0e} {:>5} {:>14.9} {:>12.9} {:>13.6e} {:>14.9} {:>11.3e} {:>10.2e} {:>7} {:>6.1}",
                    r.rtol,
                    r.samples_per_period,
                    r.input,
                    r.viscous,
                    r.stored_change,
                    r.contact,
                    r.residual,
                    r.residual / r.input,
                    r.steps,
                    r.seconds
                );
                if let Some((e, res)) = r.simpson {
                    simpson.push((r.rtol, r.samples_per_period, e, res, r.contact, r.input));
                }
            }
            if !simpson.is_empty() {
                println!("  Simpson on the samples (the quadrature before the #15 audit):");
                println!(
                    "  {:>7} {:>5} {:>14} {:>11} {:>10} {:>16}",
                    "rtol", "spp", "ΣE_contact", "residual", "rel", "ΣE/ΣE_now − 1"
                );
                for (rtol, spp, e, res, now, input) in simpson {
                    println!(
                        "  {rtol:>7.0e} {spp:>5} {e:>14.9} {res:>11.3e} {:>10.2e} {:>16.2e}",
                        res / input,
                        e / now - 1.0
                    );
                }
            }
        }
    }
    Ok(())
}

/// The case-table runs: (a)–(d), every form, 1 and 2 ND; the 2-ND cases of
/// the preset at the printed Ω_2ND; the Jenkins convergence check.
fn case_jobs() -> Vec<Job> {
    let mut jobs = Vec::new();
    for form in Form::ALL {
        for nd in [1, 2] {
            for &(_, r) in &CASES {
                jobs.push(Job {
                    lyapunov: true,
                    ..Job::new(form, Forcing::Pulses, nd, r)
                });
            }
        }
    }
    for &(_, r) in &CASES {
        jobs.push(Job {
            reference: OMEGA_2ND_PRINTED,
            ..Job::new(Form::Preset, Forcing::Pulses, 2, r)
        });
    }
    // convergence check of the symmetry-broken Jenkins disk: 3× the transient
    for r in [0.78, 0.56] {
        jobs.push(Job {
            transient_scale: 3.0,
            ..Job::new(Form::Jenkins, Forcing::Pulses, 1, r)
        });
    }
    jobs
}

/// The sweep runs: every form, 1 and 2 ND, pulses; the preset and κ = 0
/// forms under the pure sine, 1 ND.
fn sweep_jobs(quick: bool) -> Vec<Job> {
    let mut jobs = Vec::new();
    for form in Form::ALL {
        for nd in [1, 2] {
            for r in sweep_grid(quick, nd) {
                jobs.push(Job::new(form, Forcing::Pulses, nd, r));
            }
        }
    }
    for form in [Form::Preset, Form::NoResidual] {
        for r in sweep_grid(quick, 1) {
            jobs.push(Job::new(form, Forcing::Sine, 1, r));
        }
    }
    jobs
}

/// `--only`: the picked runs of the study (of `form` only, if given); their
/// rows in the existing CSV files are replaced (same form, forcing, ND,
/// ratio, Ω_ref and transient scale), the other rows kept.
fn run_only(
    cli: &Cli,
    picks: &[Pick],
    form: Option<Form>,
    case_len: &Lengths,
    sweep_len: &Lengths,
) -> support::Result<()> {
    let keep = |j: &Job, sweep: bool| {
        form.is_none_or(|f| f == j.form) && picks.iter().any(|p| p.matches(j, sweep))
    };
    for (sweep, file) in [
        (false, "disk_model_forms_cases.csv"),
        (true, "disk_model_forms_sweep.csv"),
    ] {
        let jobs: Vec<Job> = if sweep {
            sweep_jobs(cli.quick)
        } else {
            case_jobs()
        }
        .into_iter()
        .filter(|j| keep(j, sweep))
        .collect();
        if jobs.is_empty() {
            continue;
        }
        let len = if sweep { sweep_len } else { case_len };
        let runs = run_all(jobs, len, if sweep { "sweep runs" } else { "case runs" })?;
        let path = cli.path(file);
        let mut rows = read_rows(&path, &model_forms::HEADER)?;
        // key: form, forcing, nd, ratio, reference_omega, transient_scale
        let key = |r: &[f64]| [r[0], r[1], r[2], r[3], r[4], r[15]];
        for m in &runs {
            let new = m.row();
            match rows.iter_mut().find(|r| key(r) == key(&new)) {
                Some(r) => *r = new,
                None => rows.push(new),
            }
        }
        cli.save_csv(file, &model_forms::HEADER, &rows)?;
    }
    Ok(())
}

/// Rows of an existing output CSV with this header (none if there is no file).
fn read_rows(path: &std::path::Path, header: &[&str]) -> support::Result<Vec<Vec<f64>>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let found: Vec<String> = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(str::to_owned)
        .collect();
    if found != header {
        return Err(format!("{}: another header ({})", path.display(), found.join(",")).into());
    }
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let row = rec
            .iter()
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| format!("{}: row {i}: {e}", path.display()))?;
        rows.push(row);
    }
    Ok(rows)
}

fn run() -> support::Result<()> {
    let (sel, rest) = split_args(std::env::args().skip(1).collect())?;
    let Some(cli) = Cli::parse(
        "disk_model_forms",
        "Model-form study of the 30-blade disk: preset LuGre, κ = 0, Jenkins; cases (a)–(d), \
         sweep, printed Ω_2ND, pure-sine forcing.",
        rest,
    )?
    else {
        return Ok(());
    };
    let (case_len, sweep_len) = if cli.quick {
        (
            Lengths {
                transient: 300.0,
                steady_periods: 2,
                record_periods: 2,
                samples_per_period: 200,
                lyapunov_periods: 10,
                lyapunov_transient: 2,
            },
            Lengths {
                transient: 250.0,
                steady_periods: 2,
                record_periods: 1,
                samples_per_period: 200,
                lyapunov_periods: 0,
                lyapunov_transient: 0,
            },
        )
    } else {
        (
            Lengths {
                transient: 600.0,
                steady_periods: 8,
                record_periods: 3,
                samples_per_period: 400,
                lyapunov_periods: 30,
                lyapunov_transient: 5,
            },
            Lengths {
                transient: 400.0,
                steady_periods: 2,
                record_periods: 2,
                samples_per_period: 200,
                lyapunov_periods: 0,
                lyapunov_transient: 0,
            },
        )
    };
    if let Some(picks) = &sel.audit {
        return audit(picks, &sel, &case_len, &sweep_len);
    }
    if let Some(picks) = &sel.diagnose {
        return diagnose(picks, &case_len, &sweep_len);
    }
    if sel.figures {
        let mut points = read_points(&cli.path("disk_model_forms_sweep.csv"))?;
        if points.is_empty() {
            return Err(format!(
                "--figures: no rows in {}",
                cli.path("disk_model_forms_sweep.csv").display()
            )
            .into());
        }
        points.extend(read_points(&cli.path(SERIES_SWEEP_CSV))?);
        return figure(&cli, &points);
    }
    if let Some(picks) = &sel.only {
        return run_only(&cli, picks, sel.form, &case_len, &sweep_len);
    }
    let mut jobs = case_jobs();
    // Jenkins first: the slowest
    jobs.sort_by_key(|j| {
        (
            j.transient_scale == 1.0,
            j.form != Form::Jenkins,
            (1e3 * (1.0 - j.ratio)) as i64,
        )
    });
    let mut cases = run_all(jobs, &case_len, "cases (a)–(d)")?;
    cases.sort_by(|a, b| {
        (
            a.job.form.code(),
            a.job.nd,
            a.job.reference,
            a.job.transient_scale,
            -a.job.ratio,
        )
            .partial_cmp(&(
                b.job.form.code(),
                b.job.nd,
                b.job.reference,
                b.job.transient_scale,
                -b.job.ratio,
            ))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    save(&cli, "disk_model_forms_cases.csv", &cases)?;
    print_cases(&cases);

    let mut jobs = sweep_jobs(cli.quick);
    jobs.sort_by_key(|j| (j.form != Form::Jenkins, (1e3 * (1.0 - j.ratio)) as i64));
    let mut sweep = run_all(jobs, &sweep_len, "sweeps")?;
    sweep.sort_by(|a, b| {
        (
            a.job.form.code(),
            a.job.forcing.code(),
            a.job.nd,
            a.job.ratio,
        )
            .partial_cmp(&(
                b.job.form.code(),
                b.job.forcing.code(),
                b.job.nd,
                b.job.ratio,
            ))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    save(&cli, "disk_model_forms_sweep.csv", &sweep)?;
    let mut points: Vec<SweepPoint> = sweep.iter().map(SweepPoint::of).collect();
    // form (iv) from its own example's CSV, where it has been run
    points.extend(read_points(&cli.path(SERIES_SWEEP_CSV))?);
    figure(&cli, &points)?;
    dft_figure(&cli, &sweep)?;
    for form in Form::ALL {
        for (forcing, nd) in [
            (Forcing::Pulses, 1),
            (Forcing::Pulses, 2),
            (Forcing::Sine, 1),
        ] {
            let pts: Vec<&Measured> = sweep
                .iter()
                .filter(|m| m.job.form == form && m.job.forcing == forcing && m.job.nd == nd)
                .collect();
            let sub = pts
                .iter()
                .filter(|m| m.job.ratio < 0.8)
                .max_by(|a, b| a.power_mean().total_cmp(&b.power_mean()));
            if let Some(m) = sub {
                println!(
                    "{form:?} {forcing:?} {nd} ND: largest power below ratio 0.8 at {:.3} (P = {:.4})",
                    m.job.ratio,
                    m.power_mean()
                );
            }
        }
    }
    Ok(())
}

fn print_cases(cases: &[Measured]) {
    println!(
        "\ncase table (pulses): form, ND, Ω_ref, case: cycles, P mean [min, max], stick [min, max]"
    );
    for form in Form::ALL {
        for (nd, reference) in [
            (1, stickslip::presets::omega_nd_open(1)),
            (2, stickslip::presets::omega_nd_open(2)),
            (2, OMEGA_2ND_PRINTED),
        ] {
            let rows: Vec<&Measured> = cases
                .iter()
                .filter(|m| {
                    m.job.form == form
                        && m.job.nd == nd
                        && m.job.transient_scale == 1.0
                        && (m.job.reference - reference).abs() < 1e-12
                })
                .collect();
            if rows.is_empty() {
                continue;
            }
            let mut sub = Vec::new();
            for m in &rows {
                let c = CASES
                    .iter()
                    .find(|c| c.1 == m.job.ratio)
                    .map_or('?', |c| c.0);
                let (slo, shi) = m.stick_range();
                println!(
                    "  {form:?} {nd} ND Ω_ref {reference:.4} ({c}): cycles {}, P = {:.4} [{:.4}, {:.4}], \
                     stick [{slo:.3}, {shi:.3}], k = {:?}, λ₁ = {}",
                    m.cycles,
                    m.power_mean(),
                    m.power_min(),
                    m.power_max(),
                    m.strobe_period,
                    m.lyapunov.map_or("–".to_string(), |l| format!("{l:+.4}"))
                );
                if c != 'a' {
                    sub.push((c, m.power_mean()));
                }
            }
            println!("    ordering: {}", model_forms::ordering(&sub));
        }
    }
}

/// The sweep CSV of form (iv), written by `disk_model_forms_series --sweep`.
const SERIES_SWEEP_CSV: &str = "disk_model_forms_series_sweep.csv";

/// One point of the power–frequency figure: from a run, or from a CSV row.
#[derive(Debug, Clone, Copy)]
struct SweepPoint {
    form: Form,
    forcing: Forcing,
    nd: usize,
    ratio: f64,
    mean: f64,
    min: f64,
    max: f64,
}

impl SweepPoint {
    fn of(m: &Measured) -> Self {
        Self {
            form: m.job.form,
            forcing: m.job.forcing,
            nd: m.job.nd,
            ratio: m.job.ratio,
            mean: m.power_mean(),
            min: m.power_min(),
            max: m.power_max(),
        }
    }
    /// From a row whose first columns are those of `model_forms::HEADER`.
    fn from_row(r: &[f64]) -> support::Result<Self> {
        let col = |name: &str| {
            let i = model_forms::HEADER
                .iter()
                .position(|h| *h == name)
                .unwrap_or(usize::MAX);
            r.get(i)
                .copied()
                .ok_or_else(|| format!("row of {} columns has no `{name}`", r.len()))
        };
        let form = Form::ALL
            .into_iter()
            .chain([Form::Series])
            .find(|f| f.code() == col("form").unwrap_or(f64::NAN))
            .ok_or("unknown form code")?;
        let forcing = [Forcing::Pulses, Forcing::Sine]
            .into_iter()
            .find(|f| f.code() == col("forcing").unwrap_or(f64::NAN))
            .ok_or("unknown forcing code")?;
        let nd = col("nd")?;
        let nd = if nd == 1.0 {
            1
        } else if nd == 2.0 {
            2
        } else {
            return Err(format!("nd {nd}: 1 or 2").into());
        };
        Ok(Self {
            form,
            forcing,
            nd,
            ratio: col("ratio")?,
            mean: col("power_mean")?,
            min: col("power_min")?,
            max: col("power_max")?,
        })
    }
}

/// Points of a sweep CSV whose header begins with `model_forms::HEADER`
/// (the study's own, or form (iv)'s with its extra columns); none if there
/// is no file.
fn read_points(path: &std::path::Path) -> support::Result<Vec<SweepPoint>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let found = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    if found.len() < model_forms::HEADER.len()
        || found.iter().zip(model_forms::HEADER).any(|(a, b)| a != b)
    {
        return Err(format!("{}: not a model-form sweep CSV", path.display()).into());
    }
    let mut points = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let row = rec
            .iter()
            .map(str::parse::<f64>)
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| format!("{}: row {i}: {e}", path.display()))?;
        points.push(
            SweepPoint::from_row(&row).map_err(|e| format!("{}: row {i}: {e}", path.display()))?,
        );
    }
    Ok(points)
}

fn figure(cli: &Cli, sweep: &[SweepPoint]) -> support::Result<()> {
    let zoom_hi = 0.85;
    let mut fig = Figure::new(2, 2).size(1900, 1500).title(
        "Disk model forms: mean normalised dissipated power per contact vs excitation frequency \
         (tuned disk from rest)",
    );
    for nd in [1, 2] {
        for zoom in [false, true] {
            let keep = |m: &&SweepPoint| m.nd == nd && (!zoom || m.ratio <= zoom_hi + 1e-9);
            // the Jenkins contacts' spread is drawn too
            let top = sweep
                .iter()
                .filter(keep)
                .map(|m| {
                    if m.form == Form::Jenkins {
                        m.max
                    } else {
                        m.mean
                    }
                })
                .fold(0.0f64, f64::max);
            let mut panel = Panel::new(if zoom {
                format!("{nd} ND, subharmonic range (enlarged)")
            } else {
                format!("{nd} ND running wave, whole sweep")
            })
            .x_label(format!("excitation frequency ω/Ω_{nd}ND,open"))
            .y_label("mean normalised dissipated power")
            // headroom above the curves for the legend
            .y_range(0.0, 1.7 * top)
            .legend(Legend::UpperLeft);
            if zoom {
                panel = panel.x_range(0.39, zoom_hi + 0.01);
            }
            panel.push(
                Series::vlines(CASES.iter().map(|c| c.1))
                    .dashed()
                    .color(support::RGBColor(150, 150, 150))
                    .label("cases (a)–(d)"),
            );
            for (k, form) in Form::ALL.into_iter().chain([Form::Series]).enumerate() {
                for forcing in [Forcing::Pulses, Forcing::Sine] {
                    let mut pts: Vec<(f64, f64)> = sweep
                        .iter()
                        .filter(keep)
                        .filter(|m| m.form == form && m.forcing == forcing)
                        .map(|m| (m.ratio, m.mean))
                        .collect();
                    if pts.is_empty() {
                        continue;
                    }
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let label = match forcing {
                        Forcing::Pulses => format!("{}, pulses (eq. 13)", form.name()),
                        Forcing::Sine => format!("{}, pure sine ½ sin", form.name()),
                    };
                    let line = Series::line(pts.clone())
                        .color_index(k)
                        .stroke(2)
                        .label(label);
                    panel.push(if forcing == Forcing::Sine {
                        line.dashed()
                    } else {
                        line
                    });
                    // form (iv) is sampled coarsely: larger markers
                    let marker = if form == Form::Series { 5 } else { 3 };
                    panel.push(Series::scatter(pts, marker).color_index(k));
                    if form == Form::Jenkins && forcing == Forcing::Pulses {
                        // the symmetry-broken Jenkins disk: least and most active contact
                        for (what, f) in [
                            ("least", (|m: &SweepPoint| m.min) as fn(&SweepPoint) -> f64),
                            ("most", |m: &SweepPoint| m.max),
                        ] {
                            panel.push(
                                Series::line(
                                    sweep
                                        .iter()
                                        .filter(keep)
                                        .filter(|m| m.form == form && m.forcing == forcing)
                                        .map(|m| (m.ratio, f(m))),
                                )
                                .color_index(k)
                                .stroke(1)
                                .dashed()
                                .label(format!("(iii) Jenkins, {what} active contact")),
                            );
                        }
                    }
                }
            }
            fig.push(panel);
        }
    }
    cli.save_figure(&fig, "disk_model_forms.png")?;
    Ok(())
}

/// `Ω_n` of the tuned chain with coupling `k`: `√(1 + 4k sin²(πn/N))`.
fn omega_nd(n: usize, k: f64) -> f64 {
    let s = (std::f64::consts::PI * n as f64 / stickslip::presets::BLADES as f64).sin();
    (1.0 + 4.0 * k * s * s).sqrt()
}

/// Space–time DFT of the contact motion along the 1-ND sweep: amplitude of
/// `(pω, p·ND)`, p = 1…4, one panel per p, pulses and pure sine; shaded: the
/// ratios where `pω` lies between the open and bonded `p`-ND frequencies
/// (the friction-stiffened `p·ND` resonance of the `p`-th harmonic).
fn dft_figure(cli: &Cli, sweep: &[Measured]) -> support::Result<()> {
    use stickslip::presets;
    let mut fig = Figure::new(2, 2).size(1900, 1400).title(
        "1-ND sweep: space–time DFT of the contact relative displacements at (pω, p·ND), tuned disk \
         from rest",
    );
    let w1 = presets::omega_nd_open(1);
    for p in 1..=model_forms::HARMONICS {
        let lo = omega_nd(p, presets::kappa_open()) / (p as f64 * w1);
        let hi = omega_nd(p, presets::kappa_bonded()) / (p as f64 * w1);
        let mut panel = Panel::new(format!("p = {p}: harmonic {p}ω at {p} nodal diameter(s)"))
            .x_label("excitation frequency ω/Ω_1ND,open")
            .y_label(format!("amplitude of u at ({p}ω, {p} ND)"))
            .x_range(0.39, 1.21)
            .legend(Legend::UpperLeft);
        panel.push(Series::spans([(lo.max(0.39), hi.min(1.21))]).label(format!(
            "{p}ω between Ω_{p}ND open and bonded: ratio {lo:.3}–{hi:.3}"
        )));
        panel.push(
            Series::vlines(CASES.iter().map(|c| c.1))
                .dashed()
                .color(support::RGBColor(150, 150, 150))
                .label("cases (a)–(d)"),
        );
        let mut top: f64 = 0.0;
        for (k, form) in [Form::Preset, Form::NoResidual].into_iter().enumerate() {
            for forcing in [Forcing::Pulses, Forcing::Sine] {
                let pts: Vec<(f64, f64)> = sweep
                    .iter()
                    .filter(|m| m.job.nd == 1 && m.job.form == form && m.job.forcing == forcing)
                    .map(|m| (m.job.ratio, m.harmonics[p - 1]))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                top = pts.iter().fold(top, |t, q| t.max(q.1));
                let label = match forcing {
                    Forcing::Pulses => format!("{}, pulses", form.name()),
                    Forcing::Sine => format!("{}, pure sine", form.name()),
                };
                let line = Series::line(pts.clone())
                    .color_index(k)
                    .stroke(2)
                    .label(label);
                panel.push(if forcing == Forcing::Sine {
                    line.dashed()
                } else {
                    line
                });
                panel.push(Series::scatter(pts, 2).color_index(k));
            }
        }
        fig.push(panel.y_range(0.0, 1.6 * top.max(1e-12)));
    }
    cli.save_figure(&fig, "disk_space_time_dft.png")?;
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

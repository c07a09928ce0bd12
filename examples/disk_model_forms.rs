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
//! * `disk_space_time_dft.png` — amplitudes of the contact motion's space–time
//!   DFT at `(pω, p·ND)`, p = 1…4, along the 1-ND sweep (columns `dft_p1…4`
//!   of the CSV files).
//!
//! ```text
//! cargo run --release --example disk_model_forms -- --out docs/figures
//! cargo run --release --example disk_model_forms -- --quick   # coarse, ~1/10 of the time
//! ```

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

fn run() -> support::Result<()> {
    let Some(cli) = Cli::from_env(
        "disk_model_forms",
        "Model-form study of the 30-blade disk: preset LuGre, κ = 0, Jenkins; cases (a)–(d), \
         sweep, printed Ω_2ND, pure-sine forcing.",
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
    // cases (a)–(d), every form, 1 and 2 ND; the 2-ND cases of the preset at
    // the printed Ω_2ND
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

    let mut jobs = Vec::new();
    for form in Form::ALL {
        for nd in [1, 2] {
            for r in sweep_grid(cli.quick, nd) {
                jobs.push(Job::new(form, Forcing::Pulses, nd, r));
            }
        }
    }
    for form in [Form::Preset, Form::NoResidual] {
        for r in sweep_grid(cli.quick, 1) {
            jobs.push(Job::new(form, Forcing::Sine, 1, r));
        }
    }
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
    figure(&cli, &sweep)?;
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

fn figure(cli: &Cli, sweep: &[Measured]) -> support::Result<()> {
    let zoom_hi = 0.85;
    let mut fig = Figure::new(2, 2).size(1900, 1500).title(
        "Disk model forms: mean normalised dissipated power per contact vs excitation frequency \
         (tuned disk from rest)",
    );
    for nd in [1, 2] {
        for zoom in [false, true] {
            let keep = |m: &&Measured| m.job.nd == nd && (!zoom || m.job.ratio <= zoom_hi + 1e-9);
            // the Jenkins contacts' spread is drawn too
            let top = sweep
                .iter()
                .filter(keep)
                .map(|m| {
                    if m.job.form == Form::Jenkins {
                        m.power_max()
                    } else {
                        m.power_mean()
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
            for (k, form) in Form::ALL.into_iter().enumerate() {
                for forcing in [Forcing::Pulses, Forcing::Sine] {
                    let pts: Vec<(f64, f64)> = sweep
                        .iter()
                        .filter(keep)
                        .filter(|m| m.job.form == form && m.job.forcing == forcing)
                        .map(|m| (m.job.ratio, m.power_mean()))
                        .collect();
                    if pts.is_empty() {
                        continue;
                    }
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
                    panel.push(Series::scatter(pts, 3).color_index(k));
                    if form == Form::Jenkins && forcing == Forcing::Pulses {
                        // the symmetry-broken Jenkins disk: least and most active contact
                        for (what, f) in [
                            ("least", Measured::power_min as fn(&Measured) -> f64),
                            ("most", Measured::power_max),
                        ] {
                            panel.push(
                                Series::line(
                                    sweep
                                        .iter()
                                        .filter(keep)
                                        .filter(|m| m.job.form == form && m.job.forcing == forcing)
                                        .map(|m| (m.job.ratio, f(m))),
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

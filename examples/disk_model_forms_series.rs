//! Model form (iv) of the disk contact (docs/reproduction.md, model forms): a
//! spring `k_s` in series with the stiff LuGre law of the oscillators
//! (σ0 = 10⁴) through a small node mass, in parallel with `κ_open`
//! (`presets::series_lugre_ring`), cases (a)–(d) under the pulses of eq. 13,
//! measured as the other forms of `disk_model_forms`
//! (`examples/support/model_forms.rs`), integrated with the implicit Rodas5p.
//! The node-mass check repeats the 1-ND subharmonic cases with a tenth of the
//! node mass.
//!
//! Writes (`--out DIR`, default `target/figures/`)
//! `disk_model_forms_series_cases.csv`: the columns of `model_forms::HEADER`
//! (`form` = 3; `lyapunov` NaN: not estimated) followed by `node_mass`,
//! `transient`, `record_periods`.
//!
//! ```text
//! cargo run --release --example disk_model_forms_series -- --out docs/figures
//! cargo run --release --example disk_model_forms_series -- --quick   # 1-ND (b)–(d), shorter runs
//! ```
//!
//! Runs on two threads, the cases first and the node-mass check last; the CSV
//! is rewritten after every finished run (an interrupted run keeps what
//! finished). Progress on stderr. The Jacobian is block-cyclic-tridiagonal
//! (cells of a blade and its node, blocks of 5), so each Rodas step is `O(N)`.

mod support;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use stickslip::presets::SERIES_NODE_MASS;
use support::disk::CASES;
use support::model_forms::{self, Forcing, Form, Job, Lengths, Measured};
use support::Cli;

fn run() -> support::Result<()> {
    let Some(cli) = Cli::from_env(
        "disk_model_forms_series",
        "Model form (iv) of the disk contact: spring in series with stiff LuGre, cases (a)–(d).",
    )?
    else {
        return Ok(());
    };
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
    let mut jobs = Vec::new();
    let cases: Vec<(char, f64)> = if cli.quick {
        CASES[1..].to_vec()
    } else {
        CASES.to_vec()
    };
    for nd in if cli.quick { vec![1] } else { vec![1, 2] } {
        for &(_, r) in &cases {
            jobs.push(Job::new(Form::Series, Forcing::Pulses, nd, r));
        }
    }
    // the node-mass check: a tenth of the mass, 1-ND subharmonic cases
    for &(_, r) in &CASES[1..] {
        if cli.quick && r != 0.56 {
            continue;
        }
        jobs.push(Job {
            node_mass: 0.1 * SERIES_NODE_MASS,
            ..Job::new(Form::Series, Forcing::Pulses, 1, r)
        });
    }
    eprintln!(
        "form (iv): {} runs on 2 threads, in this order …",
        jobs.len()
    );
    let mut header: Vec<&str> = model_forms::HEADER.to_vec();
    header.extend(["node_mass", "transient", "record_periods"]);
    // a queue taken in order by two threads (the cases first, the node-mass
    // check last); the CSV is rewritten after every finished run, so that an
    // interrupted run leaves the runs that finished
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<Measured>>> = Mutex::new(vec![None; jobs.len()]);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let write = |runs: &[Option<Measured>]| -> support::Result<()> {
        let rows: Vec<Vec<f64>> = runs
            .iter()
            .flatten()
            .map(|m| {
                let mut r = m.row();
                r.extend([m.job.node_mass, len.transient, len.record_periods as f64]);
                r
            })
            .collect();
        cli.save_csv("disk_model_forms_series_cases.csv", &header, &rows)?;
        Ok(())
    };
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(&j) = jobs.get(k) else { break };
                if failed.lock().map(|f| f.is_some()).unwrap_or(true) {
                    break;
                }
                eprintln!(
                    "  start {k}: m_n = {:.0e} {} ND ratio {:.3}",
                    j.node_mass, j.nd, j.ratio
                );
                match model_forms::run(j, &len) {
                    Ok(m) => {
                        eprintln!(
                            "  (iv) m_n = {:.0e} {} ND ratio {:.3}: P = {:.4} [{:.4}, {:.4}], \
                             stick {:.3} [{:.3}, {:.3}], cycles {}, k = {:?}, passive {}, {:.1} s",
                            j.node_mass,
                            j.nd,
                            j.ratio,
                            m.power_mean(),
                            m.power_min(),
                            m.power_max(),
                            m.stick_mean(),
                            m.stick_range().0,
                            m.stick_range().1,
                            m.cycles,
                            m.strobe_period,
                            m.passive,
                            m.seconds
                        );
                        if let Ok(mut d) = done.lock() {
                            d[k] = Some(m);
                            if let Err(e) = write(&d) {
                                eprintln!("  cannot write the CSV: {e}");
                            }
                        }
                    }
                    Err(e) => {
                        if let Ok(mut f) = failed.lock() {
                            *f = Some(format!("{} ND ω/Ω = {}: {e}", j.nd, j.ratio));
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failed.into_inner().map_err(|_| "a worker panicked")? {
        return Err(e.into());
    }
    let runs: Vec<Measured> = done
        .into_inner()
        .map_err(|_| "a worker panicked")?
        .into_iter()
        .flatten()
        .collect();
    for nd in [1, 2] {
        let sub: Vec<(char, f64)> = runs
            .iter()
            .filter(|m| m.job.nd == nd && m.job.node_mass == SERIES_NODE_MASS && m.job.ratio < 1.0)
            .filter_map(|m| {
                CASES
                    .iter()
                    .find(|c| c.1 == m.job.ratio)
                    .map(|c| (c.0, m.power_mean()))
            })
            .collect();
        if !sub.is_empty() {
            println!("(iv) {nd} ND ordering: {}", model_forms::ordering(&sub));
        }
    }
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

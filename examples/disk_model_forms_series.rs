//! Model form (iv) of the disk contact (docs/reproduction.md, model forms): a
//! spring `k_s` in series with the stiff LuGre law of the oscillators
//! (σ0 = 10⁴) through a small node mass, in parallel with `κ_open`
//! (`presets::series_lugre_ring`), cases (a)–(d) under the pulses of eq. 13,
//! measured as the other forms of `disk_model_forms`
//! (`examples/support/model_forms.rs`), integrated with the implicit Rodas5p.
//! The node-mass check repeats the 1-ND subharmonic cases with a tenth of the
//! node mass; `--sweep` runs points of the Fig. 13 sweep with the sweep
//! lengths of `disk_model_forms` (transient 400, 2 recorded periods).
//!
//! Writes (`--out DIR`, default `target/figures/`)
//! `disk_model_forms_series_cases.csv` (cases) or
//! `disk_model_forms_series_sweep.csv` (`--sweep`): the columns of
//! `model_forms::HEADER` (`form` = 3; `lyapunov` NaN unless `--lyapunov`)
//! followed by `node_mass`, `transient`, `record_periods`.
//!
//! ```text
//! cargo run --release --example disk_model_forms_series -- --out docs/figures
//! cargo run --release --example disk_model_forms_series -- --out docs/figures --nd 1 --cases a,d
//! cargo run --release --example disk_model_forms_series -- --out docs/figures --runs 1d,1a,2d,2c,2b,2a
//! cargo run --release --example disk_model_forms_series -- --out docs/figures --nd 1 --cases b,c,d --node-mass 1e-4
//! cargo run --release --example disk_model_forms_series -- --out docs/figures --nd 1 --sweep 0.45:0.65:0.05
//! cargo run --release --example disk_model_forms_series -- --out docs/figures --runs 1c,1b,1d --lyapunov
//! cargo run --release --example disk_model_forms_series -- --quick   # 1-ND (b)–(d), shorter runs
//! ```
//!
//! Without `--nd`, `--cases`, `--node-mass` or `--sweep` every run of the
//! study: cases (a)–(d) of 1 and 2 ND, then the node-mass check. With any of
//! them, the runs `nd × cases` (or `nd × sweep ratios`) at the node mass given
//! (default `presets::SERIES_NODE_MASS`). **Resumable**: rows already in the
//! output CSV (same ND, ratio, node mass, transient and recorded periods) are
//! kept and their runs skipped; the CSV (old rows and new, sorted by node
//! mass, ND, ratio) is rewritten after every finished run, so an interrupted
//! run keeps what finished. With `--lyapunov` (cases only) λ₁ is estimated
//! as in `disk_model_forms` (30 periods after 5 of alignment, the shift of
//! blades and nodes projected out), and a row of the same key without λ₁ is
//! run again and replaced. Runs on `--threads` (1 or 2, default 2) threads
//! taking the queue in order. Progress on stderr. The Jacobian is
//! block-cyclic-tridiagonal (cells of a blade and its node, blocks of 5), so
//! each Rodas step is `O(N)`.

mod support;

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use stickslip::presets::SERIES_NODE_MASS;
use support::disk::CASES;
use support::model_forms::{self, Forcing, Form, Job, Lengths, Measured};
use support::Cli;

/// Columns of the key of a row: nd, ratio, node_mass, transient, record_periods.
const KEY_COLUMNS: [&str; 5] = ["nd", "ratio", "node_mass", "transient", "record_periods"];

/// The example's own options (the rest goes to [`Cli`]).
#[derive(Debug, Default)]
struct Selection {
    nd: Option<Vec<usize>>,
    cases: Option<Vec<f64>>,
    node_mass: Option<f64>,
    sweep: Option<Vec<f64>>,
    runs: Option<Vec<(usize, f64)>>,
    threads: Option<usize>,
    lyapunov: bool,
}

impl Selection {
    fn any(&self) -> bool {
        self.nd.is_some()
            || self.cases.is_some()
            || self.node_mass.is_some()
            || self.sweep.is_some()
            || self.runs.is_some()
            || self.lyapunov
    }
}

const USAGE: &str = "selection (any of them: only these runs):\n  \
    --nd LIST          nodal diameters, e.g. 1,2 (default 1,2; with --sweep: 1)\n  \
    --cases LIST       cases among a,b,c,d (default all)\n  \
    --node-mass M      node mass in blade masses (default 1e-3)\n  \
    --sweep R0:R1:STEP or LIST   Fig. 13 sweep ratios (sweep lengths, own CSV)\n  \
    --runs LIST        cases in this order, ND and letter, e.g. 1d,1a,2d,2c\n  \
    --threads N        1 or 2 worker threads (default 2)\n  \
    --lyapunov         estimate λ₁ too (cases only; 30 periods after 5, a second trajectory)";

/// `0.45:0.65:0.05` (both ends included) or `0.5,0.55`; rounded to 10⁻⁶.
fn parse_ratios(s: &str) -> support::Result<Vec<f64>> {
    let num = |v: &str| -> support::Result<f64> {
        let x: f64 = v.trim().parse().map_err(|e| format!("`{v}`: {e}"))?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("ratio `{v}` must be positive").into())
        }
    };
    let mut r: Vec<f64> = if let [a, b, h] = s.split(':').collect::<Vec<_>>()[..] {
        let (a, b, h) = (num(a)?, num(b)?, num(h)?);
        let n = ((b - a) / h + 1e-9).floor();
        if !(0.0..=1000.0).contains(&n) {
            return Err(format!("--sweep {s}: between 1 and 1001 points").into());
        }
        (0..=n as usize).map(|k| a + h * k as f64).collect()
    } else {
        s.split(',').map(num).collect::<support::Result<_>>()?
    };
    r = r.into_iter().map(|x| (x * 1e6).round() / 1e6).collect();
    r.sort_by(f64::total_cmp);
    r.dedup();
    Ok(r)
}

/// Splits the example's options off `args`; returns them and the rest.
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
            "--nd" => {
                let v = value()?;
                let nd = v
                    .split(',')
                    .map(|s| match s.trim() {
                        "1" => Ok(1),
                        "2" => Ok(2),
                        o => Err(format!("--nd: 1 or 2, not `{o}`")),
                    })
                    .collect::<Result<Vec<usize>, _>>()?;
                sel.nd = Some(nd);
            }
            "--cases" => {
                let v = value()?;
                let c = v
                    .split(',')
                    .map(|s| {
                        CASES
                            .iter()
                            .find(|c| s.trim().len() == 1 && s.trim().starts_with(c.0))
                            .map(|c| c.1)
                            .ok_or_else(|| format!("--cases: a, b, c or d, not `{s}`"))
                    })
                    .collect::<Result<Vec<f64>, _>>()?;
                sel.cases = Some(c);
            }
            "--node-mass" => {
                let v = value()?;
                let m: f64 = v.parse().map_err(|e| format!("--node-mass `{v}`: {e}"))?;
                if !(m.is_finite() && m > 0.0 && m <= 1.0) {
                    return Err(format!("--node-mass {v}: must lie in (0, 1]").into());
                }
                sel.node_mass = Some(m);
            }
            "--sweep" => sel.sweep = Some(parse_ratios(&value()?)?),
            "--runs" => {
                let v = value()?;
                let r = v
                    .split(',')
                    .map(|s| {
                        let s = s.trim();
                        let nd = match s.get(..1) {
                            Some("1") => 1,
                            Some("2") => 2,
                            _ => return Err(format!("--runs: `{s}` is not ND 1 or 2 and a case")),
                        };
                        CASES
                            .iter()
                            .find(|c| s.len() == 2 && s.ends_with(c.0))
                            .map(|c| (nd, c.1))
                            .ok_or_else(|| format!("--runs: `{s}` is not ND 1 or 2 and a case a–d"))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                sel.runs = Some(r);
            }
            "--threads" => {
                let v = value()?;
                sel.threads = Some(match v.as_str() {
                    "1" => 1,
                    "2" => 2,
                    o => return Err(format!("--threads: 1 or 2, not `{o}`").into()),
                });
            }
            "--lyapunov" => sel.lyapunov = true,
            "-h" | "--help" => {
                rest.push(a);
                println!("{USAGE}\n");
            }
            _ => rest.push(a),
        }
    }
    if sel.sweep.is_some() && sel.cases.is_some() {
        return Err("--sweep and --cases exclude each other".into());
    }
    if sel.sweep.is_some() && sel.lyapunov {
        return Err("--lyapunov: cases only, not with --sweep".into());
    }
    if sel.runs.is_some() && (sel.sweep.is_some() || sel.cases.is_some() || sel.nd.is_some()) {
        return Err("--runs excludes --nd, --cases and --sweep".into());
    }
    Ok((sel, rest))
}

/// Rows of an existing output CSV with this header (none if there is no file).
fn read_rows(path: &Path, header: &[&str]) -> support::Result<Vec<Vec<f64>>> {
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
        return Err(format!(
            "{}: another header ({}); move it away or use another --out",
            path.display(),
            found.join(",")
        )
        .into());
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
        "disk_model_forms_series",
        "Model form (iv) of the disk contact: spring in series with stiff LuGre, cases (a)–(d).",
        rest,
    )?
    else {
        return Ok(());
    };
    let len = if sel.sweep.is_some() {
        // the sweep lengths of examples/disk_model_forms.rs
        Lengths {
            transient: if cli.quick { 250.0 } else { 400.0 },
            steady_periods: 2,
            record_periods: if cli.quick { 1 } else { 2 },
            samples_per_period: 200,
            lyapunov_periods: 0,
            lyapunov_transient: 0,
        }
    } else if cli.quick {
        Lengths {
            transient: 300.0,
            steady_periods: 2,
            record_periods: 2,
            samples_per_period: 200,
            lyapunov_periods: if sel.lyapunov { 10 } else { 0 },
            lyapunov_transient: if sel.lyapunov { 2 } else { 0 },
        }
    } else {
        // λ₁ over the lengths of examples/disk_model_forms.rs
        Lengths {
            transient: 600.0,
            steady_periods: 8,
            record_periods: 3,
            samples_per_period: 400,
            lyapunov_periods: if sel.lyapunov { 30 } else { 0 },
            lyapunov_transient: if sel.lyapunov { 5 } else { 0 },
        }
    };
    let mut jobs = Vec::new();
    if sel.any() {
        let mass = sel.node_mass.unwrap_or(SERIES_NODE_MASS);
        let default_nd = if sel.sweep.is_some() {
            vec![1]
        } else {
            vec![1, 2]
        };
        let ratios = sel
            .sweep
            .clone()
            .or_else(|| sel.cases.clone())
            .unwrap_or_else(|| CASES.iter().map(|c| c.1).collect());
        let pairs: Vec<(usize, f64)> = sel.runs.clone().unwrap_or_else(|| {
            sel.nd
                .as_ref()
                .unwrap_or(&default_nd)
                .iter()
                .flat_map(|&nd| ratios.iter().map(move |&r| (nd, r)))
                .collect()
        });
        for (nd, r) in pairs {
            jobs.push(Job {
                node_mass: mass,
                lyapunov: sel.lyapunov,
                ..Job::new(Form::Series, Forcing::Pulses, nd, r)
            });
        }
    } else {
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
    }
    let file = if sel.sweep.is_some() {
        "disk_model_forms_series_sweep.csv"
    } else {
        "disk_model_forms_series_cases.csv"
    };
    let mut header: Vec<&str> = model_forms::HEADER.to_vec();
    header.extend(["node_mass", "transient", "record_periods"]);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or(0);
    let key_cols: Vec<usize> = KEY_COLUMNS.iter().map(|c| col(c)).collect();
    let key = |row: &[f64]| -> Vec<i64> {
        // ratio and node mass to 10⁻⁹, lengths exact
        key_cols
            .iter()
            .map(|&c| (row.get(c).copied().unwrap_or(f64::NAN) * 1e9).round() as i64)
            .collect()
    };
    let old = read_rows(&cli.path(file), &header)?;
    let job_row = |j: &Job| {
        let mut r = vec![0.0; header.len()];
        r[col("nd")] = j.nd as f64;
        r[col("ratio")] = j.ratio;
        r[col("node_mass")] = j.node_mass;
        r[col("transient")] = len.transient;
        r[col("record_periods")] = len.record_periods as f64;
        r
    };
    let total = jobs.len();
    // a row without λ₁ is redone (and replaced) when λ₁ is asked for
    let lyap = col("lyapunov");
    let has = |r: &[f64], j: &Job| key(r) == key(&job_row(j)) && !(j.lyapunov && r[lyap].is_nan());
    jobs.retain(|j| !old.iter().any(|r| has(r, j)));
    let threads = sel.threads.unwrap_or(2).min(jobs.len()).max(1);
    eprintln!(
        "form (iv): {} of {total} runs to do ({} already in {file}) on {threads} thread(s), in this order:",
        jobs.len(),
        total - jobs.len()
    );
    for (k, j) in jobs.iter().enumerate() {
        eprintln!(
            "  {k}: m_n = {:.0e} {} ND ratio {:.3}",
            j.node_mass, j.nd, j.ratio
        );
    }
    // a queue taken in order by the threads; the CSV (old rows and the new)
    // is rewritten after every finished run, so that an interrupted run
    // leaves the runs that finished
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<Measured>>> = Mutex::new(vec![None; jobs.len()]);
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let write = |runs: &[Option<Measured>]| -> support::Result<()> {
        let new: Vec<Vec<f64>> = runs
            .iter()
            .flatten()
            .map(|m| {
                let mut r = m.row();
                r.extend([m.job.node_mass, len.transient, len.record_periods as f64]);
                r
            })
            .collect();
        // an old row is replaced by a finished run of the same key
        let mut rows: Vec<Vec<f64>> = old
            .iter()
            .filter(|o| !new.iter().any(|r| key(r) == key(o)))
            .cloned()
            .collect();
        rows.extend(new);
        // node mass descending, then ND, then ratio
        let (m, n, r) = (col("node_mass"), col("nd"), col("ratio"));
        rows.sort_by(|a, b| {
            b[m].total_cmp(&a[m])
                .then(a[n].total_cmp(&b[n]))
                .then(a[r].total_cmp(&b[r]))
        });
        cli.save_csv(file, &header, &rows)?;
        Ok(())
    };
    std::thread::scope(|scope| {
        for _ in 0..threads {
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
    if jobs.is_empty() {
        // nothing new: the file is left as it was
        eprintln!("nothing to run");
    }
    // the ordering of the cases from every row of the file at the default node mass
    let rows = read_rows(&cli.path(file), &header)?;
    if sel.sweep.is_none() {
        for nd in [1.0, 2.0] {
            let sub: Vec<(char, f64)> = rows
                .iter()
                .filter(|r| r[col("nd")] == nd && r[col("node_mass")] == SERIES_NODE_MASS)
                .filter_map(|r| {
                    CASES
                        .iter()
                        .find(|c| c.1 == r[col("ratio")] && c.1 < 1.0)
                        .map(|c| (c.0, r[col("power_mean")]))
                })
                .collect();
            if !sub.is_empty() {
                println!("(iv) {nd} ND ordering: {}", model_forms::ordering(&sub));
            }
        }
    }
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_ranges_include_both_ends() {
        assert_eq!(
            parse_ratios("0.45:0.65:0.05").unwrap(),
            vec![0.45, 0.5, 0.55, 0.6, 0.65]
        );
        assert_eq!(parse_ratios("0.6,0.5,0.5").unwrap(), vec![0.5, 0.6]);
        assert!(parse_ratios("0.5:0.4:0.1").is_err());
        assert!(parse_ratios("-1").is_err());
    }

    #[test]
    fn selection_is_split_off_the_common_options() {
        let args = [
            "--out",
            "x",
            "--nd",
            "1",
            "--cases",
            "a,d",
            "--node-mass",
            "1e-4",
        ];
        let (sel, rest) = split_args(args.iter().map(|s| s.to_string()).collect()).unwrap();
        assert_eq!(rest, vec!["--out", "x"]);
        assert_eq!(sel.nd, Some(vec![1]));
        assert_eq!(sel.cases, Some(vec![1.0, 0.49]));
        assert_eq!(sel.node_mass, Some(1e-4));
        assert!(split_args(vec!["--cases".into(), "e".into()]).is_err());
        assert!(split_args(vec!["--nd".into(), "3".into()]).is_err());
        let (sel, _) = split_args(vec!["--runs".into(), "1d,2a".into()]).unwrap();
        assert_eq!(sel.runs, Some(vec![(1, 0.49), (2, 1.0)]));
        assert!(split_args(vec!["--runs".into(), "3a".into()]).is_err());
        assert!(split_args(vec!["--runs".into(), "1e".into()]).is_err());
        let (sel, _) = split_args(vec!["--runs".into(), "1c".into(), "--lyapunov".into()]).unwrap();
        assert!(sel.lyapunov && sel.any());
        let sweep = vec!["--sweep".into(), "0.5".into(), "--lyapunov".into()];
        assert!(split_args(sweep).is_err());
    }
}

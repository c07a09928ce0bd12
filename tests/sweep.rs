//! The sweep module (`src/sweep`): split invariance, crash safety, bad input,
//! and the crate's own sweeps giving the numbers they gave before they ran
//! through it.
//!
//! Process tests re-run this test binary as a child (`child` below, active
//! only when `STICKSLIP_SWEEP_CHILD` is set) running the `sweep_disk` example's
//! command line (`examples/support/sweep_disk.rs`) on tiny cases.

#[path = "../examples/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use stickslip::analysis::bifurcation::{monte_carlo, MonteCarlo, SweepPoint};
use stickslip::prelude::*;
use stickslip::sweep::{self, Durable, ProgressMode, Serial, Shard, Sweep};
use support::sweep_disk;

/// Separator of the child's arguments in `STICKSLIP_SWEEP_CHILD`.
const SEP: char = '\u{1f}';

/// Child process entry: runs the example's command line from the environment.
#[test]
fn child() {
    let Ok(args) = std::env::var("STICKSLIP_SWEEP_CHILD") else {
        return;
    };
    let args: Vec<String> = args.split(SEP).map(String::from).collect();
    let code = match sweep_disk::main_with(&args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    };
    std::process::exit(code);
}

fn child_command(args: &[&str]) -> Command {
    let mut c = Command::new(std::env::current_exe().expect("test binary"));
    c.args(["child", "--exact", "--nocapture", "--test-threads=1"])
        .env("STICKSLIP_SWEEP_CHILD", args.join(&SEP.to_string()))
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stickslip-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run_cli(args: &[&str]) -> support::Result<()> {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    sweep_disk::main_with(&args)
}

const CASES: &str = "8";
const T_END: &str = "20";

/// The merged file of the tiny disk sweep run serially in this process.
fn serial_reference() -> Vec<u8> {
    static REF: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    REF.get_or_init(|| {
        let dir = scratch("serial");
        let d = dir.to_str().expect("utf-8 path");
        run_cli(&["--cases", CASES, "--t-end", T_END, "--out", d]).expect("serial run");
        run_cli(&["--merge", d]).expect("merge");
        let bytes = std::fs::read(dir.join(sweep::MERGED_FILE)).expect("merged file");
        std::fs::remove_dir_all(&dir).ok();
        bytes
    })
    .clone()
}

fn merged(dir: &Path) -> Vec<u8> {
    sweep::merge(dir).expect("merge");
    std::fs::read(dir.join(sweep::MERGED_FILE)).expect("merged file")
}

// ---- split invariance ----

#[test]
fn two_threads_give_the_serial_merged_file_byte_for_byte() {
    let reference = serial_reference();
    // the examples' rayon executor on a pool of 2
    let dir = scratch("threads");
    let d = dir.to_str().expect("utf-8 path");
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool")
        .install(|| {
            run_cli(&["--cases", CASES, "--t-end", T_END, "--out", d, "--threads"])
                .map_err(|e| e.to_string())
        })
        .expect("threaded run");
    assert_eq!(merged(&dir), reference);
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(feature = "parallel")]
#[test]
fn the_library_thread_executor_gives_the_serial_records() {
    let design = sweep_disk::Design::new(20.0);
    let sw = design.sweep(8, 2018).expect("sweep");
    let task = |id: usize, _: &mut sweep::SplitMix64| sweep_disk::case(&design, 2018, id);
    let collect = |threads: bool| {
        let mut out = Vec::new();
        let sink = |id, c| {
            out.push((id, c));
            Ok::<(), String>(())
        };
        if threads {
            rayon::ThreadPoolBuilder::new()
                .num_threads(2)
                .build()
                .expect("pool")
                .install(|| sw.run(0..8, &sweep::Threads, task, sink))
        } else {
            sw.run(0..8, &Serial, task, sink)
        }
        .expect("run");
        out
    };
    assert_eq!(collect(true), collect(false));
}

#[test]
fn two_shard_processes_at_once_give_the_serial_merged_file_byte_for_byte() {
    let reference = serial_reference();
    let dir = scratch("shards");
    let d = dir.to_str().expect("utf-8 path");
    let children: Vec<_> = ["0/2", "1/2"]
        .iter()
        .map(|s| {
            child_command(&["--cases", CASES, "--t-end", T_END, "--shard", s, "--out", d])
                .spawn()
                .expect("spawn shard")
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().expect("shard process");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(dir.join("shard-00000-of-00002.jsonl").is_file());
    assert!(dir.join("shard-00001-of-00002.jsonl").is_file());
    assert_eq!(merged(&dir), reference);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn slurm_array_variables_select_the_shard() {
    let reference = serial_reference();
    let dir = scratch("slurm");
    let d = dir.to_str().expect("utf-8 path");
    for id in ["1", "2"] {
        // `--array=1-2`: ids 1, 2, minimum 1 → shards 0/2, 1/2
        let out = child_command(&[
            "--cases", CASES, "--t-end", T_END, "--shard", "slurm", "--out", d,
        ])
        .env("SLURM_ARRAY_TASK_ID", id)
        .env("SLURM_ARRAY_TASK_COUNT", "2")
        .env("SLURM_ARRAY_TASK_MIN", "1")
        .output()
        .expect("shard process");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert!(dir.join("shard-00000-of-00002.jsonl").is_file());
    assert!(dir.join("shard-00001-of-00002.jsonl").is_file());
    assert_eq!(merged(&dir), reference);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_progress_line_is_quiet_off_a_terminal_unless_asked() {
    let dir = scratch("progress");
    let d = dir.to_str().expect("utf-8 path");
    let run = |extra: &[&str]| {
        let mut args = vec!["--cases", "2", "--t-end", "0", "--out", d, "--resume"];
        args.extend(extra);
        let out = child_command(&args).output().expect("child");
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    // stderr is a pipe here
    assert!(!run(&[]).contains("tasks/s"));
    std::fs::remove_dir_all(&dir).ok();
    let asked = run(&["--progress"]);
    assert!(
        asked.contains("sweep_disk shard 0/1: 2/2 (100 %)"),
        "{asked}"
    );
    assert!(asked.contains("tasks/s"));
    std::fs::remove_dir_all(&dir).ok();
}

// ---- crash safety ----

fn complete_lines(path: &Path) -> usize {
    std::fs::read(path)
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

#[test]
fn a_killed_shard_restarted_gives_the_uninterrupted_merged_file() {
    let (cases, t_end) = ("30", "20");
    let dir = scratch("killed");
    let d = dir.to_str().expect("utf-8 path");
    let args = [
        "--cases", cases, "--t-end", t_end, "--out", d, "--chunk", "1",
    ];
    let mut child = child_command(&args).spawn().expect("spawn");
    let file = dir.join("shard-00000-of-00001.jsonl");
    // kill it once a few records are on disk (header + 4 records)
    let start = Instant::now();
    while complete_lines(&file) < 5 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "child made no progress"
        );
        if child.try_wait().expect("child status").is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().ok();
    child.wait().expect("killed child");
    let before = complete_lines(&file) - 1;
    assert!(
        (4..30).contains(&before),
        "killed mid-run: {before} records written"
    );
    // the restart refuses without --resume, then continues with it
    assert!(run_cli(&args).is_err());
    let mut resumed = args.to_vec();
    resumed.push("--resume");
    run_cli(&resumed).expect("resumed run");
    let after = merged(&dir);

    let fresh = scratch("uninterrupted");
    let f = fresh.to_str().expect("utf-8 path");
    run_cli(&["--cases", cases, "--t-end", t_end, "--out", f]).expect("uninterrupted run");
    assert_eq!(after, merged(&fresh));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&fresh).ok();
}

/// A toy sweep for the in-process tests: `x = u²`, `u` from the task's generator.
fn squares(
    dir: &Path,
    tasks: usize,
    seed: u64,
    shard: Shard,
    resume: bool,
) -> stickslip::Result<sweep::RunReport> {
    Sweep::new("squares", tasks, seed)?.run_durable(
        dir,
        shard,
        &Serial,
        &Durable::new().resume(resume).progress(ProgressMode::Never),
        |_id, rng| {
            let u = rng.next_f64();
            Ok::<_, stickslip::Error>(vec![u, u * u])
        },
    )
}

#[test]
fn a_torn_last_line_is_dropped_and_recomputed() {
    let dir = scratch("torn");
    squares(&dir, 10, 3, Shard::ALL, false).expect("run");
    let reference = merged(&dir);
    let file = dir.join("shard-00000-of-00001.jsonl");
    let text = std::fs::read_to_string(&file).expect("shard file");
    // keep the header and 6 records, then half of the 7th: a process killed
    // while writing
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let torn: String = lines[..7].concat() + &lines[7][..lines[7].len() / 2];
    std::fs::write(&file, &torn).expect("write torn file");
    // the merge ignores the torn line and lists what is missing
    match sweep::merge(&dir) {
        Err(Error::IncompleteSweep {
            tasks,
            missing,
            first_missing,
        }) => {
            assert_eq!((tasks, missing), (10, 4));
            assert_eq!(first_missing, vec![6, 7, 8, 9]);
        }
        other => panic!("expected an incomplete sweep, got {other:?}"),
    }
    let report = squares(&dir, 10, 3, Shard::ALL, true).expect("resume");
    assert_eq!((report.already_done, report.computed), (6, 4));
    assert_eq!(merged(&dir), reference);
    // no duplicate, no lost id
    assert_eq!(complete_lines(&file), 11);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_re_split_finishes_the_work_of_a_failed_shard() {
    // shard 1/2 never ran; three shards of another split finish the sweep
    let dir = scratch("resplit");
    squares(&dir, 12, 5, Shard::new(0, 2).expect("shard"), false).expect("0/2");
    let mut computed = 0;
    for i in 0..3 {
        let r = squares(&dir, 12, 5, Shard::new(i, 3).expect("shard"), false).expect("i/3");
        computed += r.computed;
    }
    assert_eq!(computed, 6, "only the odd ids are recomputed");
    let reference = scratch("resplit-ref");
    squares(&reference, 12, 5, Shard::ALL, false).expect("whole");
    assert_eq!(merged(&dir), merged(&reference));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&reference).ok();
}

// ---- bad input ----

#[test]
fn shard_index_beyond_the_count_and_count_zero_are_rejected() {
    assert!(matches!(
        Shard::new(2, 2),
        Err(Error::InvalidParameter {
            name: "shard index",
            ..
        })
    ));
    assert!(matches!(
        Shard::parse("0/0"),
        Err(Error::InvalidParameter {
            name: "shard count",
            ..
        })
    ));
    assert!(Shard::parse("1").is_err());
    assert!(Shard::parse("a/2").is_err());
    assert!(Shard::parse("-1/2").is_err());
    assert!(Shard::from_array_vars(Some("3"), Some("3"), None).is_err());
    assert!(Shard::from_array_vars(Some("0"), Some("0"), None).is_err());
    // the command line says so and fails
    let out = child_command(&["--shard", "2/2", "--out", "unused"])
        .output()
        .expect("child");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("shard index"));
}

#[test]
fn a_folder_of_a_different_sweep_is_refused() {
    let dir = scratch("different");
    squares(&dir, 6, 1, Shard::ALL, false).expect("first sweep");
    for (tasks, seed) in [(6, 2), (7, 1)] {
        match squares(&dir, tasks, seed, Shard::new(1, 2).expect("shard"), true) {
            Err(Error::SweepFile { reason, .. }) => {
                assert!(reason.contains("different sweep"), "{reason}")
            }
            other => panic!("expected a different-sweep error, got {other:?}"),
        }
    }
    // other parameters of the same name, tasks and seed
    let other = Sweep::new("squares", 6, 1)
        .and_then(|s| s.with_params(&[1.0, 2.0]))
        .expect("sweep");
    let r = other.run_durable(
        &dir,
        Shard::ALL,
        &Serial,
        &Durable::new().resume(true),
        |_, _| Ok::<_, Error>(0.0),
    );
    assert!(matches!(r, Err(Error::SweepFile { .. })));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unwritable_output_folder_is_a_clear_error() {
    // a folder below a regular file cannot be created (even by root)
    let base = scratch("unwritable");
    std::fs::create_dir_all(&base).expect("base");
    let file = base.join("a-file");
    std::fs::write(&file, b"not a folder").expect("file");
    match squares(&file.join("out"), 4, 1, Shard::ALL, false) {
        Err(e @ Error::Io { .. }) => assert!(e.to_string().contains("create the output folder")),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert!(matches!(sweep::merge(&file), Err(Error::Io { .. })));
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn a_corrupt_record_and_conflicting_duplicates_are_errors() {
    let dir = scratch("corrupt");
    squares(&dir, 4, 1, Shard::ALL, false).expect("run");
    let file = dir.join("shard-00000-of-00001.jsonl");
    let text = std::fs::read_to_string(&file).expect("file");
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // a complete line in the middle that is not a record
    let bad = format!("{}not json\n{}", lines[..2].concat(), lines[2..].concat());
    std::fs::write(&file, bad).expect("write");
    assert!(matches!(sweep::merge(&dir), Err(Error::SweepFile { .. })));
    assert!(matches!(
        squares(&dir, 4, 1, Shard::ALL, true),
        Err(Error::SweepFile { .. })
    ));
    // the same id with another result in a second file
    std::fs::write(&file, &text).expect("restore");
    let header = lines[0].replace("\"count\":1", "\"count\":2");
    let forged = format!("{header}{{\"id\":2,\"result\":[0.5,0.25]}}\n");
    std::fs::write(dir.join("shard-00001-of-00002.jsonl"), forged).expect("forged");
    match sweep::merge(&dir) {
        Err(Error::SweepFile { reason, .. }) => assert!(reason.contains("two different results")),
        other => panic!("expected a conflict, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn merging_an_empty_folder_fails() {
    let dir = scratch("empty");
    std::fs::create_dir_all(&dir).expect("dir");
    assert!(matches!(sweep::merge(&dir), Err(Error::SweepFile { .. })));
    std::fs::remove_dir_all(&dir).ok();
}

// ---- the crate's sweeps: the numbers of the code before the sweep module ----
//
// Recorded with the implementations of `analysis::bifurcation::monte_carlo`
// and `examples/support/disk.rs::frequency_sweep` of commit 34de640 (before
// they ran through `sweep`); the refactoring must not move a bit. An
// integrator change that moves these values must re-record them on the
// commit before it.

/// `(initial state, last stroboscopic state, sliding points, last sliding time)`.
#[allow(clippy::type_complexity)]
const MC_BEFORE: [([f64; 2], [f64; 2], usize, f64); 9] = [
    (
        [-0.6268323116053063, 1.8229869045269744],
        [-0.28118577512598975, 0.4775470449751396],
        4,
        59.22692663357878,
    ),
    (
        [-0.18695809227866622, -0.8715717915774981],
        [-0.2847112014082039, 0.4765250695921467],
        4,
        59.23245645364742,
    ),
    (
        [-0.499358832292907, -1.012436134385445],
        [-0.28474837022027294, 0.4765138253835784],
        4,
        59.23251518211079,
    ),
    (
        [1.2801732361892677, 1.5757636592189006],
        [-0.3026854898527851, 0.6507395916131925],
        6,
        59.82753419367239,
    ),
    (
        [0.04158358417091934, 1.9366218459076423],
        [-0.3210219438332339, 0.6482570217258049],
        6,
        59.8278607306974,
    ),
    (
        [-0.08928961592256224, -1.2807330248897486],
        [-0.32643412945062417, 0.6473450426346875],
        6,
        59.82686765591109,
    ),
    (
        [0.8647764320731435, -0.09933409787576686],
        [-0.5408706162323011, 1.252261877976172],
        9,
        65.4247104649175,
    ),
    (
        [1.052234689505906, -0.34677965133889277],
        [-0.5399499888096407, 1.2504933367323843],
        9,
        65.42562317944375,
    ),
    (
        [-0.8692984413927798, 0.6210882030095695],
        [-0.550924797756648, 1.251672023839481],
        9,
        65.42960847610074,
    ),
];

fn mc_config() -> MonteCarlo {
    MonteCarlo::new(vec![0.3, 0.5, 0.7], 3, 42)
        .and_then(|m| m.transient(20.0))
        .and_then(|m| m.record(40.0))
        .expect("config")
}

type Osc = Oscillator<Arctangent, Harmonic>;

fn mc_build(w: f64) -> stickslip::Result<Osc> {
    Oscillator::new(
        1.0,
        0.05,
        0.4,
        Arctangent::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 200.0)?,
        Harmonic::uniform(1.0, w)?,
    )
}

fn mc_integrator() -> Dopri5 {
    Dopri5::new(Tolerances::new(1e-8, 1e-10).expect("tolerances"))
}

fn mc_initial(_sys: &Osc, rng: &mut sweep::SplitMix64) -> Vec<f64> {
    vec![rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)]
}

fn mc_points(threads: usize) -> Vec<SweepPoint> {
    let mc = mc_config();
    let mut points = Vec::new();
    let run = || {
        monte_carlo(
            &mc,
            mc_build,
            mc_integrator,
            mc_initial,
            |p| {
                points.push(p);
                Ok(())
            },
            |_, _| {},
        )
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(run)
        .expect("sweep");
    points
}

#[test]
fn monte_carlo_gives_the_numbers_of_the_code_before_the_sweep_module() {
    for threads in [1, 2] {
        let points = mc_points(threads);
        assert_eq!(points.len(), MC_BEFORE.len());
        for (p, (y0, last, n_sliding, t_sliding)) in points.iter().zip(MC_BEFORE) {
            // The draws are bit for bit; the integrated numbers to rounding:
            // `Oscillator` now sums `F − Ω²x − 2DΩẋ` in the chain kernel's
            // order (so that it converts bit for bit into a
            // `MechanicalSystem`), which moves the last bits.
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + b.abs());
            assert_eq!(p.initial_state, y0.to_vec(), "point {}", p.index);
            let strobe = p.strobe.last().map(|s| s.1.clone()).expect("strobe");
            assert_eq!(strobe.len(), last.len());
            for (a, b) in strobe.iter().zip(last) {
                assert!(close(*a, b), "point {}: {a} vs {b}", p.index);
            }
            assert_eq!(p.sliding.len(), n_sliding);
            let t = p.sliding.last().map(|s| s.1).expect("sliding");
            assert!(close(t, t_sliding), "point {}: {t} vs {t_sliding}", p.index);
        }
    }
}

#[test]
fn monte_carlo_points_as_durable_shards_read_back_bit_for_bit() {
    let mc = mc_config();
    let dir = scratch("monte-carlo");
    let sw = mc.sweep().expect("sweep");
    for i in 0..2 {
        sw.run_durable(
            &dir,
            Shard::new(i, 2).expect("shard"),
            &Serial,
            &Durable::new().progress(ProgressMode::Never),
            |id, _| {
                stickslip::analysis::bifurcation::monte_carlo_point(
                    &mc,
                    id,
                    &mc_build,
                    &mc_integrator,
                    &mc_initial,
                )
            },
        )
        .expect("shard");
    }
    let m = sweep::merge(&dir).expect("merge");
    let (header, points) = sweep::read_merged::<SweepPoint>(&m.path).expect("read");
    assert_eq!(header, sw);
    let points: Vec<SweepPoint> = points.into_iter().map(|(_, p)| p).collect();
    // serde_json with float_roundtrip: every f64 comes back exactly
    assert_eq!(points, mc_points(1));
    std::fs::remove_dir_all(&dir).ok();
}

/// Per ratio: (Σ tuned power, tuned power of contact 0, Σ mistuned power,
/// mistuned contact 0, mistuned contact 17).
const FIG13_BEFORE: [(f64, [f64; 5]); 2] = [
    (
        0.5,
        [
            0.8626228838859709,
            0.02869654835853851,
            0.8642916615840576,
            0.03156825494633333,
            0.02690840215486154,
        ],
    ),
    (
        1.0,
        [
            17.05333358708559,
            0.56926355385843,
            17.112369773704838,
            0.710268240376218,
            0.3032041257414508,
        ],
    ),
];

#[test]
fn the_fig13_frequency_sweep_gives_the_numbers_of_the_code_before_the_sweep_module() {
    let mut s = support::disk::Settings::smoke();
    s.sweep = vec![0.5, 1.0];
    s.sweep_transient = 60.0;
    let sweep = support::disk::frequency_sweep(1, &s).expect("sweep");
    for (p, (ratio, v)) in sweep.iter().zip(FIG13_BEFORE) {
        assert_eq!(p.ratio, ratio);
        let got = [
            p.tuned.iter().sum::<f64>(),
            p.tuned[0],
            p.mistuned.iter().sum::<f64>(),
            p.mistuned[0],
            p.mistuned[17],
        ];
        // Not bit for bit: the running wave now takes the blades' phases by
        // angle addition (B30 performance work), which changes the forcing in
        // the last bits, and the adaptive steps carry that to the tolerance
        // level of the run (1e-4 relative was enough for that). The constants
        // were also computed with Simpson's rule on the sample grid, before
        // issue 15's second energy audit replaced it by Gauss pieces split at
        // the pulse edges and the steps: at these smoke settings that moves
        // a contact's energy by up to 2.0e-3 of it (contact 17 at ω/Ω = 0.5,
        // 0.026908 → 0.026854), the old rule's error, hence 3e-3.
        for (a, b) in got.iter().zip(v) {
            assert!(
                (a - b).abs() <= 3e-3 * b.abs(),
                "ω/Ω = {ratio}: {got:?} vs {v:?}"
            );
        }
    }
}

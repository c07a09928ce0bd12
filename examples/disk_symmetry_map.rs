//! The symmetry map of the tuned 30-blade disk (issue 12, item 7): where the
//! cyclically symmetric orbit under a `k`-ND running wave (eq. 12–13, the
//! disk of `presets::disk_with_load` without the ramp) is stable, how it
//! loses stability, and which attractors exist where it is unstable.
//!
//! **Phase A — the symmetric orbit.** For every nodal diameter `k ∈ {1, 2}`
//! and normal load `n0`, the discrete rotating wave `y(t + τ) = P^s y(t)`
//! (`periodic::shoot_rotating_wave`, τ = T/30 for 1 ND, T/15 for 2 ND) is
//! followed by natural continuation along `ω/Ω_kND,open` from 0.45 to 1.05
//! (step 0.02): the previous orbit is the guess of the next (the first one
//! from a transient of time integration from rest). Its reduced multipliers
//! `ν`, the full ones `μ = ν^{N/g}` and the spatial wavenumber `q` of the
//! critical eigenvector give the stability and what it is lost to: a fold
//! (`μ` real ≥ 0), period doubling (`μ` < 0), Neimark–Sacker (complex `μ`),
//! all with `q ∈ {0, k}`, or **symmetry breaking** (critical `q ∉ {0, k}`).
//! One sweep task per `(k, n0)` line.
//!
//! **Phase B — the attractors.** At every point where the symmetric orbit is
//! unstable (or was not found): ≥ 10 starts — random blade states at the
//! resonant amplitude level of the line (the largest symmetric amplitude),
//! and the symmetric orbit perturbed with wavenumbers 10 and 15 — each
//! integrated over a transient and then to a steady state
//! (`analysis::steady::steady_state`). Each end state is classified as the
//! symmetric rotating wave (the symmetry defect `|y(t+τ) − P^s y(t)|` below
//! 10⁻³ of the amplitude), a symmetry-broken periodic orbit (period `k`
//! periods; with its localisation `max_i a_i / mean_i a_i` of the blade
//! amplitudes `a_i`), or non-periodic (no period ≤ 8 within the periods
//! allowed). Attractors are told apart by a signature invariant under the
//! symmetry (the sorted blade amplitudes over a period). One sweep task per
//! unstable point.
//!
//! Both phases run through `stickslip::sweep` (durable JSON lines, resumable
//! with `--resume`, progress on stderr), on rayon's pool with `--threads`
//! (`RAYON_NUM_THREADS=2` on a 2-core machine).
//!
//! Writes into `--out DIR` (default `target/figures/`):
//! * `disk_symmetry_map.png` — panels 1 ND and 2 ND: normal load `n0` vs
//!   `ω/Ω_kND,open`, coloured by stability / the crossing of the critical
//!   multiplier, black dots sized by the number of distinct attractors found;
//!   below, the margin: the largest `|μ|` whose eigenvector has `q ≠ 0`
//!   (the uniform mode's pair `e^{−DT}` left out) vs the ratio, per load;
//! * `disk_symmetry_map.csv` — one row per point: `nd, n0, ratio, converged,
//!   stable, max_abs_nu, max_abs_mu_q, critical code (0 stable, 1 fold, 2 PD, 3 NS,
//!   4 symmetry breaking, 5 not converged), q, arg_nu, mu_re, mu_im,
//!   amplitude, attractors, symmetric, broken, nonperiodic, max_localisation`.
//!
//! * `disk_symmetry_map_attractors.csv` (with `--unstable-from`) — one row
//!   per start: class, period, localisation, the periodicity test's bound
//!   (stroboscopic return distance `d`, its `k`, its decay rate per period),
//!   the 0–1 test `K` and (one end per distinct attractor) the largest
//!   Lyapunov exponent with the uniform mode projected out;
//! * `disk_symmetry_map_refined.{csv,png}` (with `--refine`) — phase A on
//!   step-0.002 windows around the isolated 2-ND unstable points, and where
//!   the orbit loses and regains stability (stdout JSON lines).
//!
//! ```text
//! RAYON_NUM_THREADS=2 cargo run --release --example disk_symmetry_map -- --threads --out docs/figures
//! RAYON_NUM_THREADS=2 cargo run --release --example disk_symmetry_map -- --unstable-from docs/figures/disk_symmetry_map.csv --settle 300,300 --threads --out docs/figures
//! RAYON_NUM_THREADS=2 cargo run --release --example disk_symmetry_map -- --refine --threads --out docs/figures
//! cargo run --release --example disk_symmetry_map -- --quick   # coarse grid, smoke test
//! ```

mod support;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use stickslip::analysis::chaos::{
    largest_lyapunov, uniform_mode_directions, zero_one_test, LyapunovOptions,
};
use stickslip::analysis::steady::{steady_state, SteadyOptions};
use stickslip::excitation::RampedHalfSine;
use stickslip::friction::LuGre;
use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
use stickslip::periodic::{classify, shoot_rotating_wave, Crossing, RotatingWave, ShootingOptions};
use stickslip::presets::{self, BLADES};
use stickslip::sweep::{self, Durable, ProgressMode, Serial, Sweep};
use stickslip::system::{ChainParams, CyclicChain, OdeSystem};
use support::{Figure, Legend, Panel, RGBColor, Series};

type Disk = CyclicChain<BLADES, LuGre, RampedHalfSine>;
type TaskError = Box<dyn std::error::Error + Send + Sync>;

const STRIDE: usize = 3;

const USAGE: &str = "\
disk_symmetry_map: stability of the cyclically symmetric orbit of the tuned 30-blade disk
(1 ND, 2 ND; n0 x frequency ratio) and the attractors where it is unstable.

usage: disk_symmetry_map [--quick] [--out DIR] [--work DIR] [--resume] [--threads] [--progress]
                         [--plot-only] [--settle T,M] [--probe ND,N0,RATIO]
                         [--unstable-from CSV] [--refine]

  --quick      coarse grid (2 loads x 4 ratios, 4 starts, short runs): smoke test
  --out DIR    PNG + CSV folder (default target/figures)
  --work DIR   sweep files (default target/disk_symmetry_map[_quick])
  --resume     continue the sweep files in the work folder
  --threads    run the tasks on rayon's pool (RAYON_NUM_THREADS)
  --progress   progress lines on stderr also when it is not a terminal
  --plot-only  no computation: PNG + CSV from the records in the work folder so far
  --settle T,M  attractor runs: T transient periods, then at most M periods to a steady
               state (default 60,60, as in the committed map)
  --probe ND,N0,RATIO  only the attractor search at one point (symmetric orbit by shooting
               from a transient first); prints one JSON line
  --unstable-from CSV  phase B only, at the unstable points of a map CSV (the symmetric
               orbit re-shot per point from a transient); rewrites the CSV's attractor
               columns into --out/disk_symmetry_map.csv (+ PNG) and writes one row per
               start to --out/disk_symmetry_map_attractors.csv (with --settle, --resume)
  --refine     phase A only, step 0.002 on ±0.02 windows around the isolated 2-ND
               unstable points of the committed map: --out/disk_symmetry_map_refined.{csv,png}
  -h, --help   this help";

/// The grid and the numerical settings (recorded in the sweep headers).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Design {
    nds: Vec<usize>,
    loads: Vec<f64>,
    ratios: Vec<f64>,
    /// Dopri5 relative tolerance of the shooting (atol = rtol/100).
    rtol: f64,
    /// Shooting tolerance (relative residual).
    shoot_tol: f64,
    /// Periods from rest before the first shooting of a line.
    warm_periods: usize,
    /// Random starts and perturbed starts per unstable point.
    random_starts: usize,
    perturbed_starts: Vec<usize>,
    /// Attractor runs: Dopri5 rtol, transient periods, steady test.
    attractor_rtol: f64,
    transient_periods: usize,
    max_periods: usize,
    steady_tol: f64,
}

impl Design {
    fn full() -> Self {
        Self {
            nds: vec![1, 2],
            loads: vec![0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0],
            ratios: (0..=30).map(|i| 0.45 + 0.02 * f64::from(i)).collect(),
            rtol: 1e-7,
            shoot_tol: 1e-6,
            warm_periods: 150,
            random_starts: 6,
            perturbed_starts: vec![10, 10, 15, 15],
            attractor_rtol: 1e-6,
            transient_periods: 60,
            max_periods: 60,
            steady_tol: 1e-5,
        }
    }
    fn quick() -> Self {
        Self {
            loads: vec![0.5, 4.0],
            warm_periods: 60,
            random_starts: 2,
            perturbed_starts: vec![10, 15],
            ratios: vec![0.55, 0.77, 0.95, 1.05],
            transient_periods: 40,
            max_periods: 30,
            ..Self::full()
        }
    }
    fn lines(&self) -> Vec<(usize, f64)> {
        self.nds
            .iter()
            .flat_map(|&nd| self.loads.iter().map(move |&l| (nd, l)))
            .collect()
    }
}

/// The tuned disk at `ω = ratio · Ω_nd,open`, load ratio `n0`, without the ramp
/// of eq. 13 (a periodic load: the steady state of the ramped one).
fn disk(nd: usize, ratio: f64, n0: f64) -> stickslip::Result<Disk> {
    let omega = ratio * presets::omega_nd_open(nd);
    let wave = RampedHalfSine::running_wave(1.0, 0.0, omega, BLADES, nd)?;
    CyclicChain::uniform(
        presets::disk_law(n0)?,
        wave,
        ChainParams {
            damping: presets::DISK_DAMPING,
            normal_load: n0,
            coupling: presets::kappa_open(),
        },
    )
}

/// The phase of the shooting section, `ωt₀ = π/30`: halfway between pulse edges
/// (at multiples of π/15 for 1 ND and 2 ND), also at `t₀ + τ`.
fn start_time(period: f64) -> f64 {
    period / 60.0
}

/// One point of a line (phase A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Point {
    ratio: f64,
    converged: bool,
    stable: bool,
    max_abs_nu: f64,
    /// Largest `|μ|` whose eigenvector has a wavenumber `q ≠ 0` (the margin
    /// without the uniform mode, whose pair is `e^{−DT}` on every orbit).
    max_abs_mu_q: f64,
    /// 0 stable, 1 fold, 2 PD, 3 NS, 4 symmetry breaking, 5 not converged.
    code: u8,
    q: usize,
    arg_nu: f64,
    mu: (f64, f64),
    /// Largest blade displacement on the orbit.
    amplitude: f64,
    iterations: usize,
    seconds: f64,
    /// The orbit's state at `t₀` (empty if not converged).
    y0: Vec<f64>,
}

/// A line `(k, n0)` (phase A task).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Line {
    nd: usize,
    load: f64,
    points: Vec<Point>,
}

fn max_disp(y: &[f64]) -> f64 {
    (0..BLADES).fold(0.0f64, |m, i| m.max(y[STRIDE * i].abs()))
}

/// Phase A: the symmetric orbit along the ratios of one line.
fn line(design: &Design, nd: usize, load: f64) -> stickslip::Result<Line> {
    let wave = RotatingWave::new(BLADES, STRIDE, nd)?;
    let tol = Tolerances::new(design.rtol, 1e-2 * design.rtol)?;
    let mut guess: Option<(Vec<f64>, DMatrix<f64>)> = None;
    let mut points = Vec::new();
    for &ratio in &design.ratios {
        let start = Instant::now();
        let d = disk(nd, ratio, load)?;
        let t = d.period().unwrap_or(1.0);
        let t0 = start_time(t);
        let opts = ShootingOptions::new()
            .tolerance(design.shoot_tol)?
            .max_iterations(25)
            .start_time(t0)?;
        let warm = |from: &[f64], periods: usize| -> stickslip::Result<Vec<f64>> {
            let tr = solve(
                &d,
                &mut Dopri5::new(Tolerances::new(1e-7, 1e-9)?),
                from,
                (t0, t0 + periods as f64 * t),
                &SolveOptions::new(Output::Final),
            )?;
            Ok(tr.last_state().map(<[f64]>::to_vec).unwrap_or_default())
        };
        let first = match &guess {
            // chord iterations with the previous point's reduced map: a
            // residual costs one plain integration over τ, against ~n
            // integrations for the reduced map of a Newton step
            Some((g, a)) => chord(&d, &wave, g, a, t0, design, tol)?,
            None => warm(&d.rest_state(), design.warm_periods)?,
        };
        let mut orbit = shoot_rotating_wave(&d, &mut Dopri5::new(tol), &first, &wave, &opts);
        if orbit.is_err() {
            // retry from a short transient of the guess
            let g2 = warm(&first, design.warm_periods / 3)?;
            orbit = shoot_rotating_wave(&d, &mut Dopri5::new(tol), &g2, &wave, &opts);
        }
        let p = match orbit {
            Ok(o) => {
                let nu = o.reduced[0];
                let mu = o.floquet.multipliers[0];
                let q = o.wavenumbers[0];
                let stable = o.is_stable();
                let max_abs_mu_q = o
                    .floquet
                    .multipliers
                    .iter()
                    .zip(&o.wavenumbers)
                    .filter(|(_, &q)| q != 0)
                    .fold(0.0f64, |m, (mu, _)| m.max(mu.norm()));
                let code = if stable {
                    0
                } else if q != 0 && q != nd {
                    4
                } else {
                    match classify(mu) {
                        Crossing::Fold => 1,
                        Crossing::PeriodDoubling => 2,
                        Crossing::NeimarkSacker => 3,
                    }
                };
                // amplitude: max over the τ-segment and all blades = over the period
                let seg = solve(
                    &d,
                    &mut Dopri5::new(tol),
                    &o.y0,
                    (t0, t0 + o.time_shift),
                    &SolveOptions::new(Output::Grid(
                        (0..=20)
                            .map(|m| {
                                (t0 + o.time_shift * f64::from(m) / 20.0).min(t0 + o.time_shift)
                            })
                            .collect(),
                    )),
                );
                let amplitude = seg.map_or(max_disp(&o.y0), |seg| {
                    seg.iter().fold(0.0f64, |m, (_, y)| m.max(max_disp(y)))
                });
                guess = Some((o.y0.clone(), o.reduced_map.clone()));
                Point {
                    ratio,
                    converged: true,
                    stable,
                    max_abs_nu: nu.norm(),
                    max_abs_mu_q,
                    code,
                    q,
                    arg_nu: nu.arg(),
                    mu: (mu.re, mu.im),
                    amplitude,
                    iterations: o.iterations,
                    seconds: start.elapsed().as_secs_f64(),
                    y0: o.y0,
                }
            }
            Err(f) => {
                eprintln!(
                    "  {nd} ND n0 = {load} ratio {ratio:.2}: no symmetric orbit ({})",
                    f.error
                );
                Point {
                    ratio,
                    converged: false,
                    stable: false,
                    max_abs_nu: 0.0,
                    max_abs_mu_q: 0.0,
                    code: 5,
                    q: 0,
                    arg_nu: 0.0,
                    mu: (0.0, 0.0),
                    amplitude: 0.0,
                    iterations: f.history.len(),
                    seconds: start.elapsed().as_secs_f64(),
                    y0: Vec::new(),
                }
            }
        };
        eprintln!(
            "  {nd} ND n0 = {load} ratio {ratio:.2}: {} |ν| = {:.5} q = {} amp = {:.3} ({} it, {:.1} s)",
            if p.stable { "stable  " } else { "UNSTABLE" },
            p.max_abs_nu,
            p.q,
            p.amplitude,
            p.iterations,
            p.seconds
        );
        points.push(p);
    }
    Ok(Line { nd, load, points })
}

/// Chord iterations `y ← y − (A − I)⁻¹ R(y)` on the reduced residual
/// `R(y) = P^{−s} φ(t₀ + τ; y) − y` with the fixed matrix `A` of the previous
/// point; stops at the shooting tolerance, after 20 iterations or when the
/// residual stops decreasing, and returns the best iterate (the Newton
/// shooting then starts from it).
fn chord(
    d: &Disk,
    wave: &RotatingWave,
    y0: &[f64],
    a: &DMatrix<f64>,
    t0: f64,
    design: &Design,
    tol: Tolerances,
) -> stickslip::Result<Vec<f64>> {
    let n = y0.len();
    let tau = wave.time_shift(d.period().unwrap_or(1.0));
    let mut m = a.clone();
    for i in 0..n {
        m[(i, i)] -= 1.0;
    }
    let lu = m.lu();
    let residual = |y: &[f64]| -> stickslip::Result<Vec<f64>> {
        let tr = solve(
            d,
            &mut Dopri5::new(tol),
            y,
            (t0, t0 + tau),
            &SolveOptions::new(Output::Final),
        )?;
        let back = wave.shift_state(
            tr.last_state().unwrap_or(&[]),
            -(wave.blade_shift() as isize),
        )?;
        Ok(back.iter().zip(y).map(|(a, b)| a - b).collect())
    };
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut y = y0.to_vec();
    let mut r = residual(&y)?;
    let mut rn = norm(&r);
    for _ in 0..20 {
        if rn <= design.shoot_tol * norm(&y).max(1.0) {
            break;
        }
        let mut delta = DVector::from_iterator(n, r.iter().map(|v| -v));
        if !lu.solve_mut(&mut delta) {
            break;
        }
        let y_try: Vec<f64> = y.iter().zip(delta.iter()).map(|(a, b)| a + b).collect();
        let r_try = residual(&y_try)?;
        let rn_try = norm(&r_try);
        if rn_try.is_nan() || rn_try >= 0.9 * rn {
            break;
        }
        (y, r, rn) = (y_try, r_try, rn_try);
    }
    let _ = r;
    Ok(y)
}

/// One unstable point of the map (phase B task).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Probe {
    nd: usize,
    load: f64,
    ratio: f64,
    /// Random starts: blade displacements uniform in ±level, velocities ±level·ω.
    level: f64,
    /// The symmetric orbit (perturbed starts), if it was found.
    y_sym: Vec<f64>,
}

/// What one start ended on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct End {
    /// "symmetric", "broken", "nonperiodic", "failed".
    class: String,
    periods: Option<usize>,
    /// Sorted blade amplitudes over the last period(s).
    signature: Vec<f64>,
    #[serde(deserialize_with = "null_as_nan")]
    localisation: f64,
    /// The periodicity test with its bound, at the last stroboscopic sample
    /// `n`: `d = min_{k ≤ 8} max_{m < k} max_i |y_{n−m,i} − y_{n−m−k,i}| / s_i`
    /// (`s_i` = max |y_i| over the run; the test of `steady_state`, periodic
    /// iff `d ≤ steady_tol`), and the `k` of that minimum.
    #[serde(default = "nan", deserialize_with = "null_as_nan")]
    return_distance: f64,
    #[serde(default)]
    return_k: usize,
    /// `ln(d_end / d_mid) / (n_end − n_mid)`: the decay rate per period of
    /// that distance over the second half of the steady-state run (< 0: the
    /// run is converging to a period-`k` orbit, a slow transient).
    #[serde(default = "nan", deserialize_with = "null_as_nan")]
    return_rate: f64,
    /// The 0–1 test `K` (Gottwald & Melbourne) on the stroboscopic samples of
    /// blade 0's displacement over the steady-state run (NaN for periodic
    /// ends): ≈ 0 regular (quasi-periodic), ≈ 1 chaotic.
    #[serde(default = "nan", deserialize_with = "null_as_nan")]
    zero_one: f64,
    /// Largest Lyapunov exponent per unit time with the uniform (0-ND)
    /// directions projected out (`analysis::chaos`), from the end state;
    /// computed for one representative end of each distinct attractor, NaN
    /// for the others.
    #[serde(default = "nan", deserialize_with = "null_as_nan")]
    lyapunov: f64,
    /// `(t, y)` at the end of the run (not recorded).
    #[serde(skip)]
    last: Option<(f64, Vec<f64>)>,
}

fn nan() -> f64 {
    f64::NAN
}

/// serde_json writes a non-finite `f64` as `null`: read it back as NaN.
fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Lyapunov runs: periods averaged, transient periods, Dopri5 rtol.
const LYAPUNOV_PERIODS: usize = 150;
const LYAPUNOV_TRANSIENT: usize = 20;
const LYAPUNOV_RTOL: f64 = 1e-7;
/// Separation `d0` (the disk examples' value: above the integration error at rtol 1e-7).
const LYAPUNOV_SEPARATION: f64 = 1e-4;

/// λ₁ of the disk from `(t0, y0)`, uniform mode projected out.
fn lyapunov(d: &Disk, t0: f64, y0: &[f64]) -> stickslip::Result<f64> {
    let t = d.period().unwrap_or(1.0);
    let opts = LyapunovOptions::new((LYAPUNOV_PERIODS + LYAPUNOV_TRANSIENT) as f64 * t)
        .start_time(t0)
        .transient(LYAPUNOV_TRANSIENT as f64 * t)
        .interval(t)
        .separation(LYAPUNOV_SEPARATION)
        .project_out(uniform_mode_directions(BLADES, STRIDE));
    let mut dopri = Dopri5::new(Tolerances::new(LYAPUNOV_RTOL, 1e-2 * LYAPUNOV_RTOL)?);
    Ok(largest_lyapunov(d, &mut dopri, y0, &opts)?.exponent)
}

/// The attractors found at one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Attractors {
    nd: usize,
    load: f64,
    ratio: f64,
    ends: Vec<End>,
    distinct: usize,
    symmetric: usize,
    broken: usize,
    nonperiodic: usize,
    max_localisation: f64,
    seconds: f64,
}

fn start_state(
    design: &Design,
    probe: &Probe,
    i: usize,
    rng: &mut sweep::SplitMix64,
    omega: f64,
) -> Vec<f64> {
    let mut y = vec![0.0; BLADES * STRIDE];
    let a = probe.level;
    if i < design.random_starts || probe.y_sym.is_empty() {
        for b in 0..BLADES {
            y[STRIDE * b] = rng.uniform(-a, a);
            y[STRIDE * b + 1] = rng.uniform(-a, a) * omega;
        }
    } else {
        let q = design.perturbed_starts[(i - design.random_starts) % design.perturbed_starts.len()];
        let phase = PI / 2.0 * (i - design.random_starts) as f64;
        y.copy_from_slice(&probe.y_sym);
        for b in 0..BLADES {
            let c = (2.0 * PI * (q * b) as f64 / BLADES as f64 + phase).cos();
            y[STRIDE * b] += 0.2 * a * c;
        }
    }
    y
}

fn attractors(design: &Design, probe: &Probe, rng: &mut sweep::SplitMix64) -> Attractors {
    let start = Instant::now();
    let starts = design.random_starts + design.perturbed_starts.len();
    let mut ends = Vec::with_capacity(starts);
    let d = disk(probe.nd, probe.ratio, probe.load);
    let wave = RotatingWave::new(BLADES, STRIDE, probe.nd);
    for i in 0..starts {
        let end = match (&d, &wave) {
            (Ok(d), Ok(w)) => {
                run_start(design, probe, d, w, i, rng).unwrap_or_else(|e| failed(&e.to_string()))
            }
            _ => failed("no disk"),
        };
        ends.push(end);
    }
    // distinct attractors: same class and period, signatures within 2 % (5 % non-periodic)
    let mut reps: Vec<&End> = Vec::new();
    let mut rep_ids: Vec<usize> = Vec::new();
    for (i, e) in ends.iter().enumerate().filter(|(_, e)| e.class != "failed") {
        let same = |r: &&End| {
            let tol = if e.class == "nonperiodic" { 0.05 } else { 0.02 };
            r.class == e.class
                && r.periods == e.periods
                && r.signature.len() == e.signature.len()
                && r.signature
                    .iter()
                    .zip(&e.signature)
                    .all(|(a, b)| (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-3))
        };
        if !reps.iter().any(same) {
            reps.push(e);
            rep_ids.push(i);
        }
    }
    // λ₁ of one end per distinct attractor
    let mut lyap = vec![f64::NAN; ends.len()];
    if let Ok(d) = &d {
        for &i in &rep_ids {
            if let Some((t, y)) = &ends[i].last {
                lyap[i] = lyapunov(d, *t, y).unwrap_or(f64::NAN);
            }
        }
    }
    let count = |c: &str| reps.iter().filter(|e| e.class == c).count();
    Attractors {
        nd: probe.nd,
        load: probe.load,
        ratio: probe.ratio,
        distinct: reps.len(),
        symmetric: count("symmetric"),
        broken: count("broken"),
        nonperiodic: count("nonperiodic"),
        max_localisation: reps
            .iter()
            .filter(|e| e.class == "broken")
            .fold(0.0f64, |m, e| m.max(e.localisation)),
        ends: ends
            .into_iter()
            .zip(lyap)
            .map(|(e, l)| End { lyapunov: l, ..e })
            .collect(),
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn failed(why: &str) -> End {
    eprintln!("    start failed: {why}");
    End {
        class: "failed".into(),
        periods: None,
        signature: Vec::new(),
        localisation: 0.0,
        return_distance: f64::NAN,
        return_k: 0,
        return_rate: f64::NAN,
        zero_one: f64::NAN,
        lyapunov: f64::NAN,
        last: None,
    }
}

/// The stroboscopic return distance at sample `n` (see [`End::return_distance`]):
/// `(d, k)` minimal over `k ≤ 8`; `(NaN, 0)` if fewer than 3 samples.
fn return_distance(samples: &[Vec<f64>], scale: &[f64], n: usize) -> (f64, usize) {
    let mut best = (f64::NAN, 0);
    for k in 1..=8usize {
        if n + 1 < 2 * k {
            break;
        }
        let d = (0..k).fold(0.0f64, |m, j| {
            let (a, b) = (&samples[n - j], &samples[n - j - k]);
            a.iter()
                .zip(b)
                .zip(scale)
                .fold(m, |m, ((x, y), s)| m.max((x - y).abs() / (s + 1e-300)))
        });
        if best.0.is_nan() || d < best.0 {
            best = (d, k);
        }
    }
    best
}

fn run_start(
    design: &Design,
    probe: &Probe,
    d: &Disk,
    wave: &RotatingWave,
    i: usize,
    rng: &mut sweep::SplitMix64,
) -> stickslip::Result<End> {
    let t = d.period().unwrap_or(1.0);
    let omega = 2.0 * PI / t;
    let y0 = start_state(design, probe, i, rng, omega);
    let t0 = start_time(t);
    let tol = Tolerances::new(design.attractor_rtol, 1e-2 * design.attractor_rtol)?;
    let mut dopri = Dopri5::new(tol);
    let tr = solve(
        d,
        &mut dopri,
        &y0,
        (t0, t0 + design.transient_periods as f64 * t),
        &SolveOptions::new(Output::Final),
    )?;
    let y1 = tr.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    let t1 = t0 + design.transient_periods as f64 * t;
    let ss = steady_state(
        d,
        &mut dopri,
        &y1,
        t1,
        &SteadyOptions::new(t)?
            .tolerance(design.steady_tol)?
            .min_periods(2)
            .max_periods(design.max_periods),
    )?;
    // blade amplitudes over the last period(s)
    let periods = ss.k.unwrap_or(4);
    let span = periods as f64 * t;
    let n = 40 * periods;
    let grid: Vec<f64> = (0..=n)
        .map(|m| (ss.t + span * m as f64 / n as f64).min(ss.t + span))
        .collect();
    let traj = solve(
        d,
        &mut dopri,
        &ss.y,
        (ss.t, ss.t + span),
        &SolveOptions::new(Output::Grid(grid)),
    )?;
    let mut amp = vec![0.0f64; BLADES];
    for (_, y) in traj.iter() {
        for (b, a) in amp.iter_mut().enumerate() {
            *a = a.max(y[STRIDE * b].abs());
        }
    }
    let mean = amp.iter().sum::<f64>() / BLADES as f64;
    let localisation = amp.iter().fold(0.0f64, |m, &a| m.max(a)) / mean.max(1e-300);
    let mut signature = amp.clone();
    signature.sort_by(|a, b| b.total_cmp(a));
    let class = match ss.k {
        None => "nonperiodic",
        Some(_) => {
            // symmetry defect |y(t+τ) − P^s y(t)| relative to the amplitude
            let tau = wave.time_shift(t);
            let seg = solve(
                d,
                &mut dopri,
                &ss.y,
                (ss.t, ss.t + tau),
                &SolveOptions::new(Output::Final),
            )?;
            let shifted = wave.shift_state(&ss.y, wave.blade_shift() as isize)?;
            let defect = seg
                .last_state()
                .unwrap_or(&[])
                .iter()
                .zip(&shifted)
                .enumerate()
                .filter(|(k, _)| k.is_multiple_of(STRIDE))
                .fold(0.0f64, |m, (_, (a, b))| m.max((a - b).abs()));
            if ss.k == Some(1) && defect <= 1e-3 * amp.iter().fold(0.0f64, |m, &a| m.max(a)) {
                "symmetric"
            } else {
                "broken"
            }
        }
    };
    let zero_one = if ss.k.is_none() {
        let x0: Vec<f64> = ss.samples.iter().map(|y| y[0]).collect();
        zero_one_test(&x0, None).unwrap_or(f64::NAN)
    } else {
        f64::NAN
    };
    // the periodicity test with its bound, at the end and halfway through
    let mut scale = vec![0.0f64; ss.samples.first().map_or(0, Vec::len)];
    for y in &ss.samples {
        for (s, v) in scale.iter_mut().zip(y) {
            *s = s.max(v.abs());
        }
    }
    let n_end = ss.samples.len().saturating_sub(1);
    let n_mid = n_end / 2;
    let (d_end, k_end) = return_distance(&ss.samples, &scale, n_end);
    let (d_mid, _) = return_distance(&ss.samples, &scale, n_mid);
    let return_rate = if n_end > n_mid && d_end > 0.0 && d_mid > 0.0 {
        (d_end / d_mid).ln() / (n_end - n_mid) as f64
    } else {
        f64::NAN
    };
    Ok(End {
        class: class.into(),
        periods: ss.k,
        signature,
        localisation,
        return_distance: d_end,
        return_k: k_end,
        return_rate,
        zero_one,
        lyapunov: f64::NAN,
        last: Some((ss.t, ss.y.clone())),
    })
}

struct Options {
    quick: bool,
    out: PathBuf,
    work: Option<PathBuf>,
    resume: bool,
    threads: bool,
    progress: bool,
    plot_only: bool,
    /// `--settle TRANSIENT,MAX`: the attractor runs' periods (phase B).
    settle: Option<(usize, usize)>,
    /// `--probe ND,N0,RATIO`: the attractor search of phase B at one point only.
    probe: Option<(usize, f64, f64)>,
    /// `--unstable-from CSV`: phase B only, at the unstable points of a map CSV.
    unstable_from: Option<PathBuf>,
    /// `--refine`: phase A on the fine ratio windows of [`REFINE`].
    refine: bool,
}

fn parse() -> support::Result<Option<Options>> {
    let mut o = Options {
        quick: false,
        out: PathBuf::from("target/figures"),
        work: None,
        resume: false,
        threads: false,
        progress: false,
        plot_only: false,
        probe: None,
        settle: None,
        unstable_from: None,
        refine: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(None);
            }
            "--quick" => o.quick = true,
            "--resume" => o.resume = true,
            "--threads" => o.threads = true,
            "--progress" => o.progress = true,
            "--plot-only" => o.plot_only = true,
            "--refine" => o.refine = true,
            "--unstable-from" => {
                o.unstable_from = Some(PathBuf::from(
                    it.next().ok_or("--unstable-from needs a map CSV")?,
                ));
            }
            "--settle" => {
                let v = it.next().ok_or("--settle needs TRANSIENT,MAX")?;
                let (a, b) = v
                    .split_once(',')
                    .ok_or("--settle needs TRANSIENT,MAX, e.g. 150,100")?;
                o.settle = Some((a.parse()?, b.parse()?));
            }
            "--probe" => {
                let v = it.next().ok_or("--probe needs ND,N0,RATIO")?;
                let f: Vec<&str> = v.split(',').collect();
                if f.len() != 3 {
                    return Err("--probe needs ND,N0,RATIO, e.g. 1,1.0,0.78".into());
                }
                o.probe = Some((f[0].parse()?, f[1].parse()?, f[2].parse()?));
            }
            "--out" => o.out = PathBuf::from(it.next().ok_or("--out needs a folder")?),
            "--work" => o.work = Some(PathBuf::from(it.next().ok_or("--work needs a folder")?)),
            other => return Err(format!("unknown argument `{other}`\n\n{USAGE}").into()),
        }
    }
    Ok(Some(o))
}

/// Every record of a sweep folder (complete or not): the shard files read line
/// by line with serde_json (a torn last line is skipped).
fn records<R: for<'de> Deserialize<'de>>(dir: &Path) -> support::Result<Vec<(usize, R)>> {
    #[derive(Deserialize)]
    struct Rec<R> {
        id: usize,
        result: R,
    }
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(out);
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !(name.starts_with("shard-") && name.ends_with(".jsonl")) {
            continue;
        }
        let text = std::fs::read_to_string(e.path())?;
        for l in text.lines().skip(1) {
            if let Ok(r) = serde_json::from_str::<Rec<R>>(l) {
                out.push((r.id, r.result));
            }
        }
    }
    out.sort_by_key(|r| r.0);
    out.dedup_by_key(|r| r.0);
    Ok(out)
}

fn run_sweep<R, F>(
    o: &Options,
    sweep: &Sweep,
    dir: &Path,
    task: F,
) -> support::Result<stickslip::sweep::RunReport>
where
    R: Serialize + Send,
    F: Fn(usize, &mut sweep::SplitMix64) -> Result<R, TaskError> + Sync,
{
    let options = Durable::new()
        .chunk(1)?
        .resume(o.resume)
        .progress(if o.progress {
            ProgressMode::Always
        } else {
            ProgressMode::Auto
        });
    let report = if o.threads {
        sweep.run_durable(dir, sweep::Shard::ALL, &support::Rayon(1), &options, task)
    } else {
        sweep.run_durable(dir, sweep::Shard::ALL, &Serial, &options, task)
    }
    .map_err(|e| e.to_string())?;
    Ok(report)
}

fn run() -> support::Result<()> {
    let Some(o) = parse()? else {
        return Ok(());
    };
    std::fs::create_dir_all(&o.out)?;
    let design = if o.quick {
        Design::quick()
    } else {
        Design::full()
    };
    let work = o.work.clone().unwrap_or_else(|| {
        PathBuf::from(if o.quick {
            "target/disk_symmetry_map_quick"
        } else {
            "target/disk_symmetry_map"
        })
    });
    let wall = Instant::now();
    // phase B's settings (recorded in phase B's header; phase A's header keeps the design)
    let mut design_b = design.clone();
    if let Some((tr, max)) = o.settle {
        design_b.transient_periods = tr;
        design_b.max_periods = max.max(2);
    }
    if let Some((nd, load, ratio)) = o.probe {
        let one = Design {
            nds: vec![nd],
            loads: vec![load],
            ratios: vec![ratio],
            ..design.clone()
        };
        let l = line(&one, nd, load)?;
        let p = &l.points[0];
        let probe = Probe {
            nd,
            load,
            ratio,
            level: p.amplitude.max(0.1),
            y_sym: p.y0.clone(),
        };
        let a = attractors(&design_b, &probe, &mut sweep::task_rng(2018, 0));
        println!("{}", serde_json::to_string(&a)?);
        return Ok(());
    }
    if o.refine {
        refine(&o, &design, &work)?;
        eprintln!("wall {:.1} s", wall.elapsed().as_secs_f64());
        return Ok(());
    }
    if let Some(path) = &o.unstable_from {
        let n = phase_b_from_csv(&o, &design, &design_b, path, &work)?;
        println!(
            "{{\"example\": \"disk_symmetry_map\", \"phase_b_points\": {n}, \"settle\": [{}, {}], \"wall_s\": {:.1}}}",
            design_b.transient_periods,
            design_b.max_periods,
            wall.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    // phase A
    let lines = design.lines();
    let dir_a = work.join("orbits");
    let sweep_a =
        Sweep::new("disk_symmetry_map/orbits", lines.len(), 2018)?.with_params(&design)?;
    eprintln!(
        "phase A: {} lines × {} ratios of the symmetric orbit → {}",
        lines.len(),
        design.ratios.len(),
        dir_a.display()
    );
    if !o.plot_only {
        let rep = run_sweep(&o, &sweep_a, &dir_a, |id, _| {
            let (nd, load) = lines[id];
            Ok(line(&design, nd, load)?)
        })?;
        eprintln!(
            "phase A: {} computed, {} already done, {:.1} s",
            rep.computed, rep.already_done, rep.seconds
        );
    }
    let done: Vec<(usize, Line)> = records(&dir_a)?;
    // phase B: the unstable points
    let mut probes = Vec::new();
    for (_, l) in &done {
        let level = l.points.iter().fold(0.0f64, |m, p| m.max(p.amplitude));
        for p in l.points.iter().filter(|p| !p.stable) {
            probes.push(Probe {
                nd: l.nd,
                load: l.load,
                ratio: p.ratio,
                level: level.max(0.1),
                y_sym: p.y0.clone(),
            });
        }
    }
    let dir_b = work.join("attractors");
    if !probes.is_empty() && !o.plot_only {
        #[derive(Serialize)]
        struct ParamsB<'a> {
            design: &'a Design,
            points: Vec<(usize, f64, f64)>,
        }
        let params = ParamsB {
            design: &design_b,
            points: probes.iter().map(|p| (p.nd, p.load, p.ratio)).collect(),
        };
        let sweep_b =
            Sweep::new("disk_symmetry_map/attractors", probes.len(), 2018)?.with_params(&params)?;
        eprintln!(
            "phase B: {} unstable points × {} starts → {}",
            probes.len(),
            design.random_starts + design.perturbed_starts.len(),
            dir_b.display()
        );
        let rep = run_sweep(&o, &sweep_b, &dir_b, |id, rng| {
            let a = attractors(&design_b, &probes[id], rng);
            eprintln!(
                "  {} ND n0 = {} ratio {:.2}: {} attractors ({} symmetric, {} broken, {} non-periodic; max localisation {:.2}) {:.1} s",
                a.nd, a.load, a.ratio, a.distinct, a.symmetric, a.broken, a.nonperiodic, a.max_localisation, a.seconds
            );
            Ok(a)
        })?;
        eprintln!(
            "phase B: {} computed, {} already done, {:.1} s",
            rep.computed, rep.already_done, rep.seconds
        );
    }
    let found: Vec<Attractors> = records::<Attractors>(&dir_b)?
        .into_iter()
        .map(|r| r.1)
        .collect();
    outputs(&o, &design, &done, &found)?;
    let points: usize = done.iter().map(|(_, l)| l.points.len()).sum();
    let secs: f64 = done
        .iter()
        .flat_map(|(_, l)| l.points.iter().map(|p| p.seconds))
        .fold(0.0, |s, x| s + x);
    let att_secs: f64 = found.iter().fold(0.0, |s, a| s + a.seconds);
    println!(
        "{{\"example\": \"disk_symmetry_map\", \"quick\": {}, \"points\": {points}, \"unstable\": {}, \
         \"orbit_s_per_point\": {:.3}, \"attractor_s_per_point\": {:.3}, \"wall_s\": {:.1}}}",
        o.quick,
        probes.len(),
        secs / points.max(1) as f64,
        att_secs / found.len().max(1) as f64,
        wall.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The rows of a map CSV written by [`write_map`] (columns checked against
/// [`HEADER`]; `NaN` cells are read as NaN).
fn read_map(path: &Path) -> support::Result<Vec<[f64; 18]>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let head: Vec<String> = r.headers()?.iter().map(str::to_string).collect();
    if head != HEADER {
        return Err(format!(
            "{}: not a disk_symmetry_map CSV (columns {head:?})",
            path.display()
        )
        .into());
    }
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let mut row = [0.0; 18];
        for (x, f) in row.iter_mut().zip(rec.iter()) {
            *x = f.trim().parse()?;
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Phase B alone at the unstable points of the map CSV `path`: per point the
/// symmetric orbit is shot again (from a transient, as `--probe` does) for the
/// perturbed starts; the random starts use the line's resonant amplitude level
/// (the largest `amplitude` of the CSV's `(nd, n0)` rows), as in the full map.
fn phase_b_from_csv(
    o: &Options,
    design: &Design,
    design_b: &Design,
    path: &Path,
    work: &Path,
) -> support::Result<usize> {
    let mut rows = read_map(path)?;
    let probes: Vec<(usize, f64, f64, f64)> = rows
        .iter()
        .filter(|r| r[4] == 0.0)
        .map(|r| {
            let level = rows
                .iter()
                .filter(|q| q[0] == r[0] && q[1] == r[1])
                .fold(0.0f64, |m, q| m.max(q[12]));
            (r[0] as usize, r[1], r[2], level.max(0.1))
        })
        .collect();
    let dir = work.join(format!(
        "attractors_from_csv_v2_{}_{}",
        design_b.transient_periods, design_b.max_periods
    ));
    #[derive(Serialize)]
    struct Params<'a> {
        design: &'a Design,
        points: &'a [(usize, f64, f64, f64)],
    }
    let sweep_b = Sweep::new("disk_symmetry_map/attractors_from_csv", probes.len(), 2018)?
        .with_params(&Params {
            design: design_b,
            points: &probes,
        })?;
    eprintln!(
        "phase B from {}: {} unstable points × {} starts, settle {},{} → {}",
        path.display(),
        probes.len(),
        design_b.random_starts + design_b.perturbed_starts.len(),
        design_b.transient_periods,
        design_b.max_periods,
        dir.display()
    );
    if !o.plot_only {
        let rep = run_sweep(o, &sweep_b, &dir, |id, rng| {
            let (nd, load, ratio, level) = probes[id];
            let one = Design {
                nds: vec![nd],
                loads: vec![load],
                ratios: vec![ratio],
                ..design.clone()
            };
            let shot = Instant::now();
            let l = line(&one, nd, load)?;
            let shoot_s = shot.elapsed().as_secs_f64();
            let probe = Probe {
                nd,
                load,
                ratio,
                level,
                y_sym: l.points[0].y0.clone(),
            };
            let a = attractors(design_b, &probe, rng);
            eprintln!(
                "  {} ND n0 = {} ratio {:.2}: {} attractors ({} symmetric, {} broken, {} non-periodic; max localisation {:.4}) shooting {:.1} s, starts {:.1} s",
                a.nd, a.load, a.ratio, a.distinct, a.symmetric, a.broken, a.nonperiodic, a.max_localisation, shoot_s, a.seconds
            );
            Ok(a)
        })?;
        eprintln!(
            "phase B: {} computed, {} already done, {:.1} s",
            rep.computed, rep.already_done, rep.seconds
        );
    }
    let found: Vec<Attractors> = records::<Attractors>(&dir)?
        .into_iter()
        .map(|r| r.1)
        .collect();
    for row in rows.iter_mut().filter(|r| r[4] == 0.0) {
        set_attractors(
            row,
            find_attractors(&found, row[0] as usize, row[1], row[2]),
        );
    }
    write_map(o, design, &rows)?;
    // one row per start
    let classes = ["symmetric", "broken", "nonperiodic", "failed"];
    let mut starts = Vec::new();
    for a in &found {
        for (i, e) in a.ends.iter().enumerate() {
            starts.push([
                a.nd as f64,
                a.load,
                a.ratio,
                i as f64,
                classes.iter().position(|c| *c == e.class).unwrap_or(3) as f64,
                e.periods.map_or(f64::NAN, |k| k as f64),
                e.signature.first().copied().unwrap_or(f64::NAN),
                e.localisation,
                e.return_distance,
                e.return_k as f64,
                e.return_rate,
                e.zero_one,
                e.lyapunov,
                design_b.transient_periods as f64,
                design_b.max_periods as f64,
            ]);
        }
    }
    let csv = o.out.join("disk_symmetry_map_attractors.csv");
    support::write_csv(
        &csv,
        &[
            "nd",
            "n0",
            "ratio",
            "start",
            "class",
            "periods",
            "max_blade_amplitude",
            "localisation",
            "return_distance",
            "return_k",
            "return_rate",
            "zero_one_k",
            "lyapunov",
            "transient_periods",
            "max_periods",
        ],
        &starts,
    )?;
    println!(
        "wrote {} (class 0 symmetric, 1 broken, 2 non-periodic, 3 failed)",
        csv.display()
    );
    Ok(found.len())
}

/// The windows of `--refine`: `(nd, n0, first ratio, last ratio)`, ±0.02
/// around the isolated 2-ND unstable grid points of the committed map
/// (n0 = 3: 0.87; 4: 0.91–0.93; 6: 1.01; 8: 1.05), step [`REFINE_STEP`].
const REFINE: [(usize, f64, f64, f64); 4] = [
    (2, 3.0, 0.85, 0.89),
    (2, 4.0, 0.89, 0.95),
    (2, 6.0, 0.99, 1.03),
    (2, 8.0, 1.03, 1.07),
];
const REFINE_STEP: f64 = 0.002;

/// Phase A on the [`REFINE`] windows: CSV rows as the map's first 13
/// columns, the stability changes (linear interpolation of the margin
/// `max |μ|, q ≠ 0` through 1) printed as JSON lines, and a margin plot.
fn refine(o: &Options, design: &Design, work: &Path) -> support::Result<()> {
    let windows: Vec<Design> = REFINE
        .iter()
        .map(|&(nd, load, lo, hi)| {
            let n = ((hi - lo) / REFINE_STEP).round() as usize;
            Design {
                nds: vec![nd],
                loads: vec![load],
                // ratios on a clean grid of thousandths
                ratios: (0..=n)
                    .map(|i| ((lo / REFINE_STEP).round() + i as f64) * REFINE_STEP)
                    .map(|r| (r * 1e6).round() / 1e6)
                    .collect(),
                ..design.clone()
            }
        })
        .collect();
    let dir = work.join("refine");
    let sweep_r =
        Sweep::new("disk_symmetry_map/refine", windows.len(), 2018)?.with_params(&windows)?;
    eprintln!(
        "refine: {} windows, step {REFINE_STEP} → {}",
        windows.len(),
        dir.display()
    );
    if !o.plot_only {
        let rep = run_sweep(o, &sweep_r, &dir, |id, _| {
            let w = &windows[id];
            Ok(line(w, w.nds[0], w.loads[0])?)
        })?;
        eprintln!(
            "refine: {} computed, {} already done, {:.1} s",
            rep.computed, rep.already_done, rep.seconds
        );
    }
    let done: Vec<(usize, Line)> = records(&dir)?;
    let mut rows = Vec::new();
    let mut fig = Figure::new(1, 1).size(900, 600).title(
        "Tuned disk, 2 ND: margin of the symmetric orbit on the refined windows (step 0.002)",
    );
    let mut panel = Panel::new("isolated symmetry-breaking windows of the map")
        .x_label("excitation frequency ω/Ω_2ND,open")
        .y_label("largest |μ| with wavenumber q ≠ 0")
        .x_range(0.84, 1.08)
        .legend(Legend::UpperLeft);
    for (i, (_, l)) in done.iter().enumerate() {
        for p in &l.points {
            rows.push(point_row(l.nd, l.load, p));
        }
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .map(|p| {
                (
                    p.ratio,
                    if p.converged {
                        p.max_abs_mu_q
                    } else {
                        f64::NAN
                    },
                )
            })
            .collect();
        panel.push(
            Series::line(pts.clone())
                .color_index(i)
                .label(format!("n0 = {}", l.load)),
        );
        panel.push(Series::scatter(pts, 3).color_index(i));
        // stability changes
        for w in l.points.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if a.converged && b.converged && a.stable != b.stable {
                let (ma, mb) = (a.max_abs_mu_q.ln(), b.max_abs_mu_q.ln());
                let at = if (mb - ma).abs() > 0.0 {
                    a.ratio + (b.ratio - a.ratio) * (-ma) / (mb - ma)
                } else {
                    0.5 * (a.ratio + b.ratio)
                };
                let u = if a.stable { b } else { a };
                println!(
                    "{{\"nd\": {}, \"n0\": {}, \"change\": \"{}\", \"between\": [{}, {}], \"ratio\": {:.5}, \"q\": {}, \"code\": {}, \"mu\": [{:.4}, {:.4}]}}",
                    l.nd,
                    l.load,
                    if a.stable { "loses" } else { "regains" },
                    a.ratio,
                    b.ratio,
                    at,
                    u.q,
                    u.code,
                    u.mu.0,
                    u.mu.1
                );
            }
        }
    }
    panel.push(Series::hline(1.0).dashed());
    fig.push(panel);
    let csv = o.out.join("disk_symmetry_map_refined.csv");
    support::write_csv(&csv, &HEADER[..ATTRACTOR_COLS], &rows)?;
    println!("wrote {}", csv.display());
    let png = o.out.join("disk_symmetry_map_refined.png");
    fig.save(&png)?;
    println!("wrote {}", png.display());
    let points: usize = done.iter().map(|(_, l)| l.points.len()).sum();
    let secs: f64 = done
        .iter()
        .flat_map(|(_, l)| l.points.iter().map(|p| p.seconds))
        .fold(0.0, |s, x| s + x);
    println!(
        "{{\"example\": \"disk_symmetry_map\", \"refine\": true, \"points\": {points}, \"orbit_s_per_point\": {:.3}}}",
        secs / points.max(1) as f64
    );
    Ok(())
}

const CODE_NAMES: [&str; 6] = [
    "stable",
    "fold (μ → +1, q ∈ {0, k})",
    "period doubling (μ → −1)",
    "Neimark–Sacker (complex μ)",
    "symmetry breaking (q ∉ {0, k})",
    "no symmetric orbit found",
];
const CODE_COLORS: [RGBColor; 6] = [
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(31, 119, 180),
    RGBColor(160, 160, 160),
];

/// The columns of `disk_symmetry_map.csv`.
const HEADER: [&str; 18] = [
    "nd",
    "n0",
    "ratio",
    "converged",
    "stable",
    "max_abs_nu",
    "max_abs_mu_q",
    "code",
    "q",
    "arg_nu",
    "mu_re",
    "mu_im",
    "amplitude",
    "attractors",
    "symmetric",
    "broken",
    "nonperiodic",
    "max_localisation",
];
/// The first attractor column of [`HEADER`].
const ATTRACTOR_COLS: usize = 13;

/// A phase-A point as the first [`ATTRACTOR_COLS`] columns of a CSV row.
fn point_row(nd: usize, load: f64, p: &Point) -> [f64; ATTRACTOR_COLS] {
    [
        nd as f64,
        load,
        p.ratio,
        f64::from(u8::from(p.converged)),
        f64::from(u8::from(p.stable)),
        p.max_abs_nu,
        p.max_abs_mu_q,
        f64::from(p.code),
        p.q as f64,
        p.arg_nu,
        p.mu.0,
        p.mu.1,
        p.amplitude,
    ]
}

/// Writes the attractor columns of `a` (NaN without) into `row`.
fn set_attractors(row: &mut [f64; 18], a: Option<&Attractors>) {
    row[ATTRACTOR_COLS..].copy_from_slice(&[
        a.map_or(f64::NAN, |a| a.distinct as f64),
        a.map_or(f64::NAN, |a| a.symmetric as f64),
        a.map_or(f64::NAN, |a| a.broken as f64),
        a.map_or(f64::NAN, |a| a.nonperiodic as f64),
        a.map_or(f64::NAN, |a| a.max_localisation),
    ]);
}

fn find_attractors(found: &[Attractors], nd: usize, load: f64, ratio: f64) -> Option<&Attractors> {
    found
        .iter()
        .find(|a| a.nd == nd && a.load == load && (a.ratio - ratio).abs() < 1e-9)
}

fn outputs(
    o: &Options,
    design: &Design,
    lines: &[(usize, Line)],
    found: &[Attractors],
) -> support::Result<()> {
    let mut rows = Vec::new();
    for (_, l) in lines {
        for p in &l.points {
            let mut row = [0.0; 18];
            row[..ATTRACTOR_COLS].copy_from_slice(&point_row(l.nd, l.load, p));
            set_attractors(&mut row, find_attractors(found, l.nd, l.load, p.ratio));
            rows.push(row);
        }
    }
    write_map(o, design, &rows)
}

/// The map CSV and PNG from its rows.
fn write_map(o: &Options, design: &Design, rows: &[[f64; 18]]) -> support::Result<()> {
    let header = HEADER;
    let csv = o.out.join("disk_symmetry_map.csv");
    support::write_csv(&csv, &header, rows)?;
    println!("wrote {}", csv.display());
    let mut fig = Figure::new(2, design.nds.len())
        .size(700 * design.nds.len() as u32, 1150)
        .title("Tuned 30-blade disk: stability of the cyclically symmetric orbit (shooting) and attractors (≥ 10 starts)");
    for &nd in &design.nds {
        let mut panel = Panel::new(format!("{nd} ND running wave"))
            .x_label(format!("excitation frequency ω/Ω_{nd}ND,open"))
            .y_label("normal load ratio n0 = N0/A")
            .x_range(0.42, 1.08)
            .y_range(0.0, 12.0)
            .legend(Legend::UpperLeft);
        for (c, name) in CODE_NAMES.iter().enumerate() {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r[0] as usize == nd && r[7] as usize == c)
                .map(|r| (r[2], r[1]))
                .collect();
            if !pts.is_empty() {
                panel.push(
                    Series::scatter(pts, 7)
                        .color(CODE_COLORS[c])
                        .label(name.to_string()),
                );
            }
        }
        for (n, (label, r)) in [
            ("1 attractor", 2u32),
            ("2 attractors", 4),
            ("≥ 3 attractors", 6),
        ]
        .iter()
        .enumerate()
        {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|row| {
                    row[0] as usize == nd
                        && row[13].is_finite()
                        && (if n == 2 {
                            row[13] >= 3.0
                        } else {
                            row[13] as usize == n + 1
                        })
                })
                .map(|row| (row[2], row[1]))
                .collect();
            if !pts.is_empty() {
                panel.push(
                    Series::scatter(pts, *r)
                        .color(RGBColor(0, 0, 0))
                        .label(label.to_string()),
                );
            }
        }
        fig.push(panel);
    }
    for &nd in &design.nds {
        let mut panel = Panel::new(format!("{nd} ND: margin of the symmetric orbit"))
            .x_label(format!("excitation frequency ω/Ω_{nd}ND,open"))
            .y_label("largest |μ| with wavenumber q ≠ 0")
            .x_range(0.42, 1.08)
            .legend(Legend::LowerLeft);
        for (i, &load) in design.loads.iter().enumerate() {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r[0] as usize == nd && r[1] == load)
                .map(|r| (r[2], if r[3] > 0.5 { r[6] } else { f64::NAN }))
                .collect();
            panel.push(
                Series::line(pts)
                    .color_index(i)
                    .label(format!("n0 = {load}")),
            );
        }
        panel.push(Series::hline(1.0).dashed());
        fig.push(panel);
    }
    let png = o.out.join("disk_symmetry_map.png");
    fig.save(&png)?;
    println!("wrote {}", png.display());
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

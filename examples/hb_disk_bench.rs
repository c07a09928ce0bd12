//! Where the time of the one-sector HB of the 30-blade disk goes (1 ND,
//! `presets::disk`, LuGre contacts, eq. 13 pulses, H = 7, N_t = 120, the
//! settings of `hb_disk_frf`): construction, one residual, one Jacobian, the
//! march of Newton solves over the 33 ratios of Fig. 13's sweep, and the whole
//! continued curve. Thread CPU time (Linux `/proc/thread-self/schedstat`,
//! robust to the other processes on a shared machine) and wall time, the
//! minimum over `--repeat R` (default 5). Prints one JSON line.
//!
//! A/B comparisons of a change: build this example before and after, run
//! the two binaries alternately in one script (`docs/performance.md`).
//!
//! ```text
//! cargo run --release --example hb_disk_bench -- --repeat 5
//! ```

mod support;

use std::f64::consts::TAU;
use std::time::Instant;

use nalgebra::DMatrix;
use stickslip::continuation::ContinuationSettings;
use stickslip::friction::LuGre;
use stickslip::hb::{HarmonicBalance, HarmonicForcing, Harmonics, NewtonSettings};
use stickslip::prelude::*;
use stickslip::presets::{self, BLADES};
use support::disk::Settings;
use support::hb_march::{self, Predictor};

type DiskHb = HarmonicBalance<LuGre, RampedHalfSine>;

fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// `(cpu, wall)` seconds of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, t0) = (cpu_time(), Instant::now());
    let out = f();
    (out, cpu_time() - c0, t0.elapsed().as_secs_f64())
}

fn disk_hb() -> stickslip::Result<DiskHb> {
    let sys = presets::disk(1, 1.0)?.to_mechanical()?;
    let step = TAU / BLADES as f64;
    let forcing = HarmonicForcing::half_sine_pulses(vec![1.0; BLADES], step, 7)?;
    HarmonicBalance::new(sys, forcing, Harmonics::up_to(7)?, 120)?.with_cyclic_symmetry(1, step)
}

/// The Newton variants of the march, timed in the same run: (name, chord
/// Newton, predictor). `full_last` is the march of the earlier rounds.
const VARIANTS: [(&str, bool, Predictor); 4] = [
    ("full_last", false, Predictor::Last),
    ("chord_last", true, Predictor::Last),
    ("full_secant", false, Predictor::Secant),
    ("chord_secant", true, Predictor::Secant),
];

/// Newton solves marched over `ratios` (`support::hb_march`, substeps
/// where Newton fails, as `hb_disk_frf`): `(iterations, jacobians)`.
fn march(
    ratios: &[f64],
    chord: Option<f64>,
    predictor: Predictor,
) -> stickslip::Result<(usize, usize)> {
    let mut hb = disk_hb()?;
    let w = presets::omega_nd_open(1);
    let omegas: Vec<f64> = ratios.iter().map(|r| r * w).collect();
    let mut newton = NewtonSettings::default().max_iterations(100);
    if let Some(rate) = chord {
        newton = newton.chord(rate)?;
    }
    let m = hb_march::march(&mut hb, &omegas, &newton, predictor)?;
    Ok((m.iterations, m.jacobians))
}

fn curve() -> stickslip::Result<usize> {
    let mut hb = disk_hb()?;
    let w = presets::omega_nd_open(1);
    let settings = ContinuationSettings::new((0.4 * w, 1.2 * w), 0.05)?
        .step_bounds(1e-5, 0.3)?
        .max_points(5000)
        .tolerance(1e-9)?;
    let x0 = hb.linear_guess(0.4 * w)?;
    let x = hb.solve(&x0, 0.4 * w, &NewtonSettings::default())?.x;
    Ok(hb.frequency_response(&x, 0.4 * w, &settings)?.points.len())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut repeat = 5;
    let mut rate = 0.25;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--repeat" => {
                repeat = args
                    .next()
                    .ok_or("--repeat needs a number")?
                    .parse::<usize>()?
                    .max(1);
            }
            "--chord" => rate = args.next().ok_or("--chord needs a rate")?.parse::<f64>()?,
            "--help" | "-h" => {
                println!(
                    "hb_disk_bench [--repeat R] [--chord RATE]: one-sector HB of the 1-ND disk, \
                     residual, Jacobian, the 33-ratio march (full / chord Newton with the Jacobian \
                     refreshed above contraction RATE, default 0.25; last-point / secant predictor) \
                     and the continued curve; minimum CPU and wall times over R repeats, one JSON line"
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let ratios = Settings::full().sweep;
    let w = presets::omega_nd_open(1);
    let mut best = [f64::INFINITY; 8];
    let mut best_march = [[f64::INFINITY; 2]; VARIANTS.len()];
    let mut counts = [(0, 0); VARIANTS.len()];
    let mut points = 0;
    for rep in 0..repeat {
        let (hb, c, t) = timed(disk_hb);
        let mut hb = hb?;
        best[0] = best[0].min(c);
        best[1] = best[1].min(t);
        // a converged point near resonance
        let x0 = hb.linear_guess(0.9 * w)?;
        let x = hb
            .solve(&x0, 0.9 * w, &NewtonSettings::default().max_iterations(100))?
            .x;
        let nu = hb.unknowns();
        let (mut r, mut fx, mut fp) = (vec![0.0; nu], DMatrix::zeros(nu, nu), vec![0.0; nu]);
        let k = 200;
        let (out, c, t) = timed(|| (0..k).try_for_each(|_| hb.residual(&x, 0.9 * w, &mut r)));
        out?;
        best[2] = best[2].min(c / k as f64);
        best[3] = best[3].min(t / k as f64);
        let (out, c, t) =
            timed(|| (0..k).try_for_each(|_| hb.jacobian(&x, 0.9 * w, &mut fx, &mut fp)));
        out?;
        best[4] = best[4].min(c / k as f64);
        best[5] = best[5].min(t / k as f64);
        for (v, &(_, chord, predictor)) in VARIANTS.iter().enumerate() {
            let (n, c, t) = timed(|| march(&ratios, chord.then_some(rate), predictor));
            counts[v] = n?;
            best_march[v][0] = best_march[v][0].min(c);
            best_march[v][1] = best_march[v][1].min(t);
        }
        let (n, c, t) = timed(curve);
        points = n?;
        best[6] = best[6].min(c);
        best[7] = best[7].min(t);
        eprintln!(
            "repeat {}/{repeat}: march full/last {:.4} s, chord/secant {:.4} s, curve {:.4} s (wall)",
            rep + 1,
            best_march[0][1],
            best_march[3][1],
            best[7]
        );
    }
    let mut marches = String::new();
    for (v, &(name, _, _)) in VARIANTS.iter().enumerate() {
        marches.push_str(&format!(
            ",\"march_33_{name}\":{{\"cpu_s\":{:.5},\"wall_s\":{:.5},\"newton_iterations\":{},\"jacobians\":{}}}",
            best_march[v][0], best_march[v][1], counts[v].0, counts[v].1
        ));
    }
    println!(
        "{{\"example\":\"hb_disk_bench\",\"repeat\":{repeat},\"chord_rate\":{rate},\"build_cpu_s\":{:.5},\"build_wall_s\":{:.5},\"residual_cpu_ms\":{:.4},\"residual_wall_ms\":{:.4},\"jacobian_cpu_ms\":{:.4},\"jacobian_wall_ms\":{:.4}{marches},\"curve_cpu_s\":{:.4},\"curve_wall_s\":{:.4},\"curve_points\":{points}}}",
        best[0], best[1], best[2] * 1e3, best[3] * 1e3, best[4] * 1e3, best[5] * 1e3, best[6], best[7]
    );
    Ok(())
}

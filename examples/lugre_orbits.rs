//! Which periodic orbits of the 30-blade LuGre chain of
//! `periodic_cost --krylov --law lugre` the shooting solvers reach from the
//! same guess, and what each of them is.
//!
//! The chain, the guess (60 periods from rest), the integrator
//! ([`Rodas4Variational`], rtol 1e-10) and the shooting tolerance (1e-9) are
//! those of `periodic_cost --krylov --law lugre`. Orbits:
//!
//! * `symmetric`: the discrete rotating wave `y(t + τ) = P^s y(t)` by the
//!   reduced shooting over `τ = T/N` ([`shoot_rotating_wave`], 1 ND);
//! * `krylov`: Newton–Krylov from the guess (fixed forcing `η = 10⁻⁶`), with
//!   its GMRES iterations per Newton step;
//! * `krylov_from_symmetric`: Newton–Krylov started at the symmetric orbit
//!   (the initial-guess lever of the product count);
//! * `newton_picard` (`--newton-picard`, long): Newton–Picard from the guess;
//! * `eisenstat_walker` (`--ew`): Newton–Krylov with the Eisenstat–Walker
//!   forcing term from the guess.
//!
//! For every orbit, checks independent of the shooting that found it:
//! the return `‖y(jT) − y₀‖_∞`, `j = 1, 2, 3`, by Dopri5 at rtol 1e-11 (an
//! explicit integrator, not the one of the shooting); the symmetry defect
//! `‖P^{−s} y(t₀ + τ) − y₀‖_∞` (zero on a rotating wave) from the same run;
//! the space–time Fourier content (temporal harmonic `h` of the blade
//! displacements over one period, spatial DFT over the blades, both by
//! `rustfft`): on a rotating wave only the pairs with `q s ≡ h g (mod N)`
//! carry energy, so the energy fraction off that lattice measures the
//! symmetry breaking; and the full monodromy (90 columns,
//! [`Rodas4Variational`] at rtol 1e-10) with its multipliers, how many lie
//! outside the unit circle, and the wavenumbers of the leading eigenvectors.
//! Distances between the orbits also modulo the symmetry: the images
//! `P^{−ms} y(t₀ + mτ)`, `m = 0 … N−1`, of a symmetry-broken orbit are
//! orbits too.
//!
//! ```text
//! cargo run --release --example lugre_orbits -- [--n 30] [--newton-picard] [--ew] [--skip-krylov] [--save PATH] [--load PATH]
//! ```
//!
//! `--skip-krylov` leaves out Newton–Krylov from the guess (the rotating
//! wave and the other requested solvers only).
//!
//! `--save PATH` writes the orbits found (JSON lines `{"name", "y0"}`);
//! `--load PATH` reads them instead of shooting again (the analysis only).
//! Prints progress on stderr and one JSON line on stdout.

use std::f64::consts::PI;
use std::io::{BufRead, Write};
use std::process::ExitCode;
use std::time::Instant;

use nalgebra::Complex;
use rustfft::FftPlanner;
use stickslip::integrate::{solve, Dopri5, Output, Rodas4, SolveOptions, Tolerances};
use stickslip::periodic::{
    eigenvector, monodromy, shoot_krylov, shoot_newton_picard, shoot_rotating_wave, wavenumber,
    Floquet, KrylovOptions, NewtonPicardOptions, Rodas4Variational, RotatingWave, ShootingOptions,
};
use stickslip::prelude::*;
use stickslip::system::{ChainParams, OdeSystem};

const USAGE: &str =
    "usage: lugre_orbits [--n N] [--newton-picard] [--ew] [--skip-krylov] [--save PATH] [--load PATH]";

/// Temporal harmonics of the Fourier content, samples per period.
const HARMONICS: usize = 8;
const SAMPLES: usize = 128;

type LuGreChain = Chain<LuGre, RampedHalfSine>;

struct Setup {
    chain: LuGreChain,
    n: usize,
    t: f64,
    t0: f64,
    wave: RotatingWave,
}

fn setup(n: usize) -> stickslip::Result<Setup> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.05, 2.0)?, 1e4, 100.0, 0.0)?;
    let omega = 0.8;
    let wave = RampedHalfSine::running_wave(0.5, 0.0, omega, n, 1)?;
    let params = ChainParams {
        damping: 0.02,
        normal_load: 0.3,
        coupling: 0.1,
    };
    let chain = Chain::cyclic(n, law, wave, params)?;
    let stride = chain.layout().stride();
    Ok(Setup {
        chain,
        n,
        t: 2.0 * PI / omega,
        t0: 0.3,
        wave: RotatingWave::new(n, stride, 1)?,
    })
}

fn rv() -> stickslip::Result<Rodas4Variational> {
    Ok(Rodas4Variational::new(Rodas4::new(Tolerances::new(
        1e-10, 1e-12,
    )?)))
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// The independent checks of one orbit.
struct Analysis {
    returns: Vec<f64>,
    symmetry_defect: f64,
    off_lattice: f64,
    dominant: Vec<(usize, usize, f64)>,
    images: Vec<Vec<f64>>,
    leading: Vec<Complex<f64>>,
    leading_wavenumbers: Vec<usize>,
    unstable: usize,
    max_modulus: f64,
    monodromy_s: f64,
}

fn analyse(s: &Setup, y0: &[f64]) -> stickslip::Result<Analysis> {
    let (n, t, t0) = (s.n, s.t, s.t0);
    let tau = s.wave.time_shift(t);
    let stride = s.chain.layout().stride();
    // Dopri5 at 1e-11: return after 1, 2, 3 periods and the N images
    let mut grid: Vec<f64> = (1..=3).map(|j| t0 + j as f64 * t).collect();
    grid.extend((1..n).map(|m| t0 + m as f64 * tau));
    grid.extend((0..SAMPLES).map(|i| t0 + t * i as f64 / SAMPLES as f64));
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let traj = solve(
        &s.chain,
        &mut Dopri5::new(Tolerances::new(1e-11, 1e-13)?),
        y0,
        (t0, t0 + 3.0 * t),
        &SolveOptions::new(Output::Grid(grid)).max_output(1_000_000),
    )?;
    let at = |time: f64| -> Vec<f64> {
        let (mut best, mut k) = (f64::INFINITY, 0);
        for (i, &ti) in traj.times().iter().enumerate() {
            if (ti - time).abs() < best {
                best = (ti - time).abs();
                k = i;
            }
        }
        traj.state(k).to_vec()
    };
    let returns: Vec<f64> = (1..=3).map(|j| dist(&at(t0 + j as f64 * t), y0)).collect();
    let mut images = vec![y0.to_vec()];
    for m in 1..n {
        let y = at(t0 + m as f64 * tau);
        images.push(
            s.wave
                .shift_state(&y, -((m * s.wave.blade_shift()) as isize))?,
        );
    }
    let symmetry_defect = dist(&images[1], y0);
    // space-time content of the displacements over one period
    let mut planner = FftPlanner::<f64>::new();
    let fft_t = planner.plan_fft_forward(SAMPLES);
    let fft_x = planner.plan_fft_forward(n);
    let mut coeff = vec![vec![Complex::new(0.0, 0.0); n]; HARMONICS + 1];
    for j in 0..n {
        let mut x: Vec<Complex<f64>> = (0..SAMPLES)
            .map(|i| Complex::new(at(t0 + t * i as f64 / SAMPLES as f64)[stride * j], 0.0))
            .collect();
        fft_t.process(&mut x);
        for (h, c) in coeff.iter_mut().enumerate() {
            // the coefficient of e^{+i h ω (t − t₀)}: forward bin h / M
            c[j] = x[h] / SAMPLES as f64;
        }
    }
    let (g, sh) = (1usize, s.wave.blade_shift());
    let (mut on, mut off) = (0.0, 0.0);
    let mut dominant = Vec::new();
    for (h, c) in coeff.iter_mut().enumerate().skip(1) {
        fft_x.process(c);
        // forward bin q / N is the coefficient of e^{+2πi q j/N}
        let e: Vec<f64> = c.iter().map(|z| z.norm_sqr()).collect();
        let (mut qbest, mut ebest) = (0, -1.0);
        for (q, &eq) in e.iter().enumerate() {
            // y_{j+s}(t) = y_j(t + τ): e^{2πi q s/N} = e^{i h ω τ} = e^{2πi h g/N}
            let qp = q;
            if (qp * sh + n * h - (h * g) % n) % n == 0 {
                on += eq;
            } else {
                off += eq;
            }
            if eq > ebest {
                (qbest, ebest) = (qp, eq);
            }
        }
        let total: f64 = e.iter().sum();
        dominant.push((h, qbest, if total > 0.0 { ebest / total } else { 0.0 }));
    }
    let off_lattice = off / (on + off);
    // the full monodromy
    let start = Instant::now();
    let fd = monodromy(&s.chain, &mut rv()?, t0, y0, t)?;
    let monodromy_s = start.elapsed().as_secs_f64();
    let fl = Floquet::from_monodromy(&fd.monodromy)?;
    let leading: Vec<Complex<f64>> = fl.multipliers.iter().take(8).copied().collect();
    let leading_wavenumbers = leading
        .iter()
        .map(|&mu| wavenumber(&eigenvector(&fd.monodromy, mu)?, n, stride))
        .collect::<stickslip::Result<Vec<usize>>>()?;
    Ok(Analysis {
        returns,
        symmetry_defect,
        off_lattice,
        dominant,
        images,
        leading,
        leading_wavenumbers,
        unstable: fl.multipliers.iter().filter(|m| m.norm() > 1.0).count(),
        max_modulus: fl.max_modulus(),
        monodromy_s,
    })
}

/// Newton–Krylov shooting from `from`: its orbit into `orbits`, its counts into `fields`.
fn krylov(
    s: &Setup,
    opts: &ShootingOptions,
    name: &str,
    from: &[f64],
    k: &KrylovOptions,
    orbits: &mut Vec<(String, Vec<f64>)>,
    fields: &mut String,
) -> stickslip::Result<()> {
    let start = Instant::now();
    match shoot_krylov(&s.chain, &mut rv()?, from, opts, k) {
        Ok(o) => {
            let w = start.elapsed().as_secs_f64();
            eprintln!(
                "{name}: {w:.1} s, {} steps, {} products, GMRES {:?}, residuals {:?}",
                o.iterations, o.products, o.linear_iterations, o.history
            );
            *fields += &format!(
                ", \"{name}_s\": {w:.3}, \"{name}_newton_steps\": {}, \"{name}_products\": {}, \
                 \"{name}_gmres\": {:?}, \"{name}_history\": {:?}",
                o.iterations, o.products, o.linear_iterations, o.history
            );
            orbits.push((name.to_string(), o.y0));
        }
        Err(f) => {
            eprintln!("{name}: failed: {} {:?}", f.error, f.history);
            *fields += &format!(", \"{name}_error\": {:?}", f.error.to_string());
        }
    }
    Ok(())
}

/// The orbits as JSON lines `{"name", "y0"}`.
fn save_orbits(path: &str, orbits: &[(String, Vec<f64>)]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    for (name, y0) in orbits {
        writeln!(f, "{}", serde_json::json!({ "name": name, "y0": y0 }))?;
    }
    Ok(())
}

fn fmt_c(v: &[Complex<f64>]) -> String {
    let parts: Vec<String> = v
        .iter()
        .map(|c| format!("[{:.6}, {:.6}]", c.re, c.im))
        .collect();
    format!("[{}]", parts.join(", "))
}

fn run(
    n: usize,
    newton_picard: bool,
    ew: bool,
    skip_krylov: bool,
    save: Option<&str>,
    load: Option<&str>,
) -> Result<String, Box<dyn std::error::Error>> {
    let s = setup(n)?;
    let (t, t0) = (s.t, s.t0);
    let opts = ShootingOptions::new()
        .start_time(t0)?
        .tolerance(1e-9)?
        .period(t)?;
    let mut orbits: Vec<(String, Vec<f64>)> = Vec::new();
    let mut fields = String::new();
    if let Some(path) = load {
        let f = std::io::BufReader::new(std::fs::File::open(path)?);
        for line in f.lines() {
            let v: serde_json::Value = serde_json::from_str(&line?)?;
            let name = v["name"].as_str().ok_or("no name")?.to_string();
            let y0: Vec<f64> = serde_json::from_value(v["y0"].clone())?;
            orbits.push((name, y0));
        }
    } else {
        let guess = {
            let warm = solve(
                &s.chain,
                &mut Rodas4::new(Tolerances::new(1e-8, 1e-10)?),
                &s.chain.rest_state(),
                (t0, t0 + 60.0 * t),
                &SolveOptions::new(Output::Final),
            )?;
            warm.last_state().ok_or("no state")?.to_vec()
        };
        orbits.push(("guess".into(), guess.clone()));
        // the rotating wave by the reduced shooting (tolerance 1e-11: its
        // error is amplified by up to Σ|A^j| over the N segments)
        let start = Instant::now();
        let sym = shoot_rotating_wave(
            &s.chain,
            &mut rv()?,
            &guess,
            &s.wave,
            &opts.clone().tolerance(1e-11)?,
        );
        let sym_s = start.elapsed().as_secs_f64();
        match sym {
            Ok(o) => {
                eprintln!(
                    "symmetric: {sym_s:.1} s, {} Newton steps, residuals {:?}, max |nu| {:.6}, max |mu| {:.6}",
                    o.iterations,
                    o.history,
                    o.max_reduced_modulus(),
                    o.floquet.max_modulus()
                );
                fields += &format!(
                    ", \"symmetric_s\": {sym_s:.3}, \"symmetric_newton_steps\": {}, \
                     \"symmetric_history\": {:?}, \"symmetric_reduced_max_modulus\": {:.9}, \
                     \"symmetric_max_modulus_from_reduced\": {:.9}",
                    o.iterations,
                    o.history,
                    o.max_reduced_modulus(),
                    o.floquet.max_modulus()
                );
                orbits.push(("symmetric".into(), o.y0));
            }
            Err(f) => {
                eprintln!(
                    "symmetric: failed after {sym_s:.1} s: {} {:?}",
                    f.error, f.history
                );
                fields += &format!(", \"symmetric_error\": {:?}", f.error.to_string());
            }
        }
        if let Some(sym) = orbits
            .iter()
            .find(|o| o.0 == "symmetric")
            .map(|o| o.1.clone())
        {
            krylov(
                &s,
                &opts,
                "krylov_from_symmetric",
                &sym,
                &KrylovOptions::new(),
                &mut orbits,
                &mut fields,
            )?;
        }
        if !skip_krylov {
            krylov(
                &s,
                &opts,
                "krylov",
                &guess,
                &KrylovOptions::new(),
                &mut orbits,
                &mut fields,
            )?;
        }
        if ew {
            krylov(
                &s,
                &opts,
                "eisenstat_walker",
                &guess,
                &KrylovOptions::new().eisenstat_walker(0.9, 0.9)?,
                &mut orbits,
                &mut fields,
            )?;
        }
        if let Some(path) = save {
            save_orbits(path, &orbits)?;
        }
        if newton_picard {
            let start = Instant::now();
            let o = NewtonPicardOptions::new().max_products(1200)?;
            match shoot_newton_picard(
                &s.chain,
                &mut rv()?,
                &guess,
                &opts.clone().max_iterations(120),
                &o,
            ) {
                Ok(np) => {
                    let w = start.elapsed().as_secs_f64();
                    eprintln!(
                        "newton_picard: {w:.1} s, {} steps, {} products",
                        np.iterations, np.newton_products
                    );
                    fields += &format!(
                        ", \"newton_picard_s\": {w:.3}, \"newton_picard_newton_steps\": {}, \
                         \"newton_picard_products\": {}",
                        np.iterations, np.newton_products
                    );
                    orbits.push(("newton_picard".into(), np.y0));
                }
                Err(f) => {
                    eprintln!("newton_picard: failed: {} {:?}", f.error, f.history);
                    fields += &format!(", \"newton_picard_error\": {:?}", f.error.to_string());
                }
            }
        }
        if let Some(path) = save {
            save_orbits(path, &orbits)?;
        }
    }
    let mut analyses = Vec::new();
    for (name, y0) in &orbits {
        if name == "guess" {
            continue;
        }
        let a = analyse(&s, y0)?;
        eprintln!(
            "{name}: returns {:?}, symmetry defect {:.1e}, off-lattice energy {:.1e}, \
             dominant (h, q, fraction) {:?}, {} multipliers outside 1, max |mu| {:.6}, \
             leading {} wavenumbers {:?} (monodromy {:.1} s)",
            a.returns,
            a.symmetry_defect,
            a.off_lattice,
            a.dominant,
            a.unstable,
            a.max_modulus,
            fmt_c(&a.leading),
            a.leading_wavenumbers,
            a.monodromy_s
        );
        fields += &format!(
            ", \"{name}_returns\": [{:.2e}, {:.2e}, {:.2e}], \"{name}_symmetry_defect\": {:.2e}, \
             \"{name}_off_lattice_energy\": {:.2e}, \"{name}_dominant_wavenumbers\": {:?}, \
             \"{name}_multipliers_outside_unit_circle\": {}, \"{name}_max_modulus\": {:.9}, \
             \"{name}_leading\": {}, \"{name}_leading_wavenumbers\": {:?}",
            a.returns[0],
            a.returns[1],
            a.returns[2],
            a.symmetry_defect,
            a.off_lattice,
            a.dominant
                .iter()
                .map(|&(h, q, f)| (h, q, (f * 1e6).round() / 1e6))
                .collect::<Vec<_>>(),
            a.unstable,
            a.max_modulus,
            fmt_c(&a.leading),
            a.leading_wavenumbers,
        );
        analyses.push((name.clone(), y0.clone(), a));
    }
    // distances, plain and modulo the symmetry (nearest image)
    let mut pairs = Vec::new();
    for i in 0..analyses.len() {
        for j in i + 1..analyses.len() {
            let (na, ya, _) = &analyses[i];
            let (nb, _, b) = &analyses[j];
            let plain = dist(ya, &analyses[j].1);
            let (mut best, mut m_best) = (f64::INFINITY, 0);
            for (m, img) in b.images.iter().enumerate() {
                let d = dist(ya, img);
                if d < best {
                    (best, m_best) = (d, m);
                }
            }
            eprintln!("{na} vs {nb}: {plain:.2e}, nearest image m = {m_best}: {best:.2e}");
            pairs.push(format!(
                "{{\"a\": \"{na}\", \"b\": \"{nb}\", \"distance\": {plain:.2e}, \
                 \"nearest_image\": {m_best}, \"image_distance\": {best:.2e}}}"
            ));
        }
    }
    Ok(format!(
        "{{\"example\": \"lugre_orbits\", \"blades\": {n}, \"state_dim\": {}{fields}, \"distances\": [{}]}}",
        s.chain.dim(),
        pairs.join(", ")
    ))
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let (mut n, mut np, mut ew, mut skip) = (30usize, false, false, false);
    let (mut save, mut load) = (None, None);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--n" => match args.next().and_then(|v| v.parse().ok()) {
                Some(v) if (3..=60).contains(&v) => n = v,
                _ => {
                    eprintln!("error: --n takes 3..=60\n{USAGE}");
                    return ExitCode::FAILURE;
                }
            },
            "--newton-picard" => np = true,
            "--ew" => ew = true,
            "--skip-krylov" => skip = true,
            "--save" => save = args.next(),
            "--load" => load = args.next(),
            "--help" | "-h" => {
                println!("{USAGE}");
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("error: unknown argument {other}\n{USAGE}");
                return ExitCode::FAILURE;
            }
        }
    }
    match run(n, np, ew, skip, save.as_deref(), load.as_deref()) {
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

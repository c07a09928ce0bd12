//! A reduced-order model from files: two cantilever blades (Craig–Bampton
//! reductions shipped in `examples/data/`, Matrix Market) joined at their tips
//! by a Jenkins friction damper (spring `k_t` in series with a Coulomb slider),
//! blade 0 driven harmonically at its tip near the first bending mode.
//!
//! Writes `rom_blade_pair.png` (the damper's hysteresis loop `λ(u)` over the
//! last excitation periods, and the tip motions) and `rom_blade_pair.csv`
//! into `--out DIR` (default `target/figures/`), and prints the energy the
//! damper dissipates per cycle, by three routes: the area of the loop
//! `∮λ du`, the slider's power integrated by `analysis::dissipation`, and the
//! closed form `4 F_s (X − F_s/k_t)` of a Jenkins element under a harmonic
//! stroke of the measured half-amplitude `X`.
//!
//! ```text
//! cargo run --release --features io --example rom_blade_pair
//! cargo run --release --features io --example rom_blade_pair -- --generate   # rewrite examples/data/
//! ```
//!
//! `--generate` rebuilds the data files (see `examples/data/README.md`): each
//! blade is a clamped Euler–Bernoulli beam (`EI = ρA = L = 1`, 6 Hermite
//! elements, 12 dofs), reduced by Craig–Bampton to its tip deflection
//! (boundary dof) and 3 fixed-interface modes; blade 1 is 4 % stiffer
//! (mistuning); time is scaled by blade 0's first frequency, and the damping
//! is stiffness-proportional, 0.5 % of critical in that mode.

mod support;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, SymmetricEigen};
use stickslip::analysis::dissipation::dissipation;
use stickslip::integrate::{solve, Output, SolveOptions};
use stickslip::prelude::*;
use stickslip::system::rom::read_directions;
use support::{Cli, Figure, Legend, Panel, Series};

const DATA: &str = "examples/data";
const STEM: &str = "blade_pair";
/// Beam elements per blade and Craig–Bampton modes kept.
const ELEMENTS: usize = 6;
const MODES: usize = 3;
/// Stiffness factor of blade 1 (4 % stiffer: 2 % higher frequencies).
const MISTUNING: f64 = 1.04;
/// Damping ratio of the first mode (stiffness-proportional damping).
const ZETA: f64 = 0.005;

fn data_path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DATA).join(file)
}

/// Mass and stiffness of a clamped Euler–Bernoulli beam, `EI = ρA = L = 1`,
/// Hermite elements; dofs `(w_1, θ_1, …, w_E, θ_E)` (node 0 clamped).
fn beam(elements: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let h = 1.0 / elements as f64;
    let ke = DMatrix::from_row_slice(
        4,
        4,
        &[
            12.0,
            6.0 * h,
            -12.0,
            6.0 * h, //
            6.0 * h,
            4.0 * h * h,
            -6.0 * h,
            2.0 * h * h, //
            -12.0,
            -6.0 * h,
            12.0,
            -6.0 * h, //
            6.0 * h,
            2.0 * h * h,
            -6.0 * h,
            4.0 * h * h,
        ],
    ) / (h * h * h);
    let me = DMatrix::from_row_slice(
        4,
        4,
        &[
            156.0,
            22.0 * h,
            54.0,
            -13.0 * h, //
            22.0 * h,
            4.0 * h * h,
            13.0 * h,
            -3.0 * h * h, //
            54.0,
            13.0 * h,
            156.0,
            -22.0 * h, //
            -13.0 * h,
            -3.0 * h * h,
            -22.0 * h,
            4.0 * h * h,
        ],
    ) * (h / 420.0);
    let n = 2 * elements;
    let (mut m, mut k) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    for e in 0..elements {
        // element dofs 2e..2e+4 of the unclamped beam; dof d ↦ d − 2 after clamping
        for a in 0..4 {
            for b in 0..4 {
                let (ga, gb) = (2 * e + a, 2 * e + b);
                if ga >= 2 && gb >= 2 {
                    m[(ga - 2, gb - 2)] += me[(a, b)];
                    k[(ga - 2, gb - 2)] += ke[(a, b)];
                }
            }
        }
    }
    (m, k)
}

/// Craig–Bampton reduction to the boundary dof `b` and `modes`
/// fixed-interface modes: `q = T (q_b, η)`, `T = [[I, 0], [Ψ, Φ]]`
/// (boundary row first), `Ψ = −K_ii⁻¹ K_ib`, `Φ` mass-normalised modes of
/// `(K_ii, M_ii)`. Returns `(Tᵀ M T, Tᵀ K T)`, coordinates `(q_b, η_1 … η_m)`.
fn craig_bampton(
    m: &DMatrix<f64>,
    k: &DMatrix<f64>,
    b: usize,
    modes: usize,
) -> support::Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = m.nrows();
    let inner: Vec<usize> = (0..n).filter(|&i| i != b).collect();
    let ni = inner.len();
    let kii = DMatrix::from_fn(ni, ni, |r, c| k[(inner[r], inner[c])]);
    let mii = DMatrix::from_fn(ni, ni, |r, c| m[(inner[r], inner[c])]);
    let kib = DMatrix::from_fn(ni, 1, |r, _| k[(inner[r], b)]);
    let psi = -kii
        .clone()
        .cholesky()
        .ok_or("K_ii is not positive definite")?
        .solve(&kib);
    // M_ii = L Lᵀ: L⁻¹ K_ii L⁻ᵀ x = ω² x, φ = L⁻ᵀ x
    let l = mii.cholesky().ok_or("M_ii is not positive definite")?.l();
    let linv = l.clone().try_inverse().ok_or("singular Cholesky factor")?;
    let a = &linv * &kii * linv.transpose();
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut order: Vec<usize> = (0..ni).collect();
    order.sort_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let mut t = DMatrix::zeros(n, 1 + modes);
    t[(b, 0)] = 1.0;
    for (r, &i) in inner.iter().enumerate() {
        t[(i, 0)] = psi[(r, 0)];
    }
    for (c, &o) in order.iter().take(modes).enumerate() {
        let phi = linv.transpose() * eig.eigenvectors.column(o);
        for (r, &i) in inner.iter().enumerate() {
            t[(i, 1 + c)] = phi[r];
        }
    }
    let sym = |x: DMatrix<f64>| (&x + x.transpose()) * 0.5;
    Ok((sym(t.transpose() * m * &t), sym(t.transpose() * k * &t)))
}

/// Writes a dense matrix in Matrix Market coordinate format (nalgebra-sparse's writer).
fn save_mtx(a: &DMatrix<f64>, file: &str) -> support::Result<()> {
    let mut coo = nalgebra_sparse::CooMatrix::new(a.nrows(), a.ncols());
    for c in 0..a.ncols() {
        for r in 0..a.nrows() {
            if a[(r, c)] != 0.0 {
                coo.push(r, c, a[(r, c)]);
            }
        }
    }
    nalgebra_sparse::io::save_to_matrix_market_file(&coo, data_path(file))
        .map_err(support::err(file))?;
    Ok(())
}

/// Rebuilds `examples/data/blade_pair_*`.
fn generate() -> support::Result<()> {
    let (m, k) = beam(ELEMENTS);
    let tip = 2 * ELEMENTS - 2; // w of the free end
    let (mr, kr) = craig_bampton(&m, &k, tip, MODES)?;
    let nb = 1 + MODES;
    // scale time by blade 0's first frequency: K / ω_1²
    let w1 = {
        let l = mr.clone().cholesky().ok_or("reduced M")?.l();
        let li = l.try_inverse().ok_or("reduced M")?;
        let ev = SymmetricEigen::new(&li * &kr * li.transpose()).eigenvalues;
        ev.iter().copied().fold(f64::INFINITY, f64::min).sqrt()
    };
    let n = 2 * nb;
    let (mut mm, mut kk) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    for (blade, factor) in [(0, 1.0), (1, MISTUNING)] {
        for r in 0..nb {
            for c in 0..nb {
                mm[(blade * nb + r, blade * nb + c)] = mr[(r, c)];
                kk[(blade * nb + r, blade * nb + c)] = factor * kr[(r, c)] / (w1 * w1);
            }
        }
    }
    // C = β K with ζ_1 = β ω_1 / 2 at ω_1 = 1
    let cc = &kk * (2.0 * ZETA);
    std::fs::create_dir_all(data_path("")).map_err(support::err(DATA))?;
    save_mtx(&mm, &format!("{STEM}_m.mtx"))?;
    save_mtx(&cc, &format!("{STEM}_c.mtx"))?;
    save_mtx(&kk, &format!("{STEM}_k.mtx"))?;
    let mut w = csv::Writer::from_path(data_path(&format!("{STEM}_contacts.csv")))
        .map_err(support::err("contacts CSV"))?;
    w.write_record(["contact", "dof", "coefficient"])
        .map_err(support::err("contacts CSV"))?;
    // the damper: u = tip of blade 1 − tip of blade 0
    for (dof, c) in [(0, -1.0), (nb, 1.0)] {
        w.write_record(["0".to_string(), dof.to_string(), format!("{c:?}")])
            .map_err(support::err("contacts CSV"))?;
    }
    w.flush().map_err(support::err("contacts CSV"))?;
    println!("wrote {DATA}/{STEM}_{{m,c,k}}.mtx and {STEM}_contacts.csv ({n} dofs, blade-0 ω_1 = {w1:.6} before scaling)");
    Ok(())
}

fn run() -> support::Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let regenerate = args.iter().any(|a| a == "--generate");
    args.retain(|a| a != "--generate");
    let Some(cli) = Cli::parse(
        "rom_blade_pair",
        "two reduced blades joined by a Jenkins damper: hysteresis loop and energy per cycle\n\
         (--generate rewrites examples/data/blade_pair_*)",
        args,
    )?
    else {
        return Ok(());
    };
    if regenerate {
        generate()?;
    }
    let mats = Matrices::from_matrix_market(
        data_path(&format!("{STEM}_m.mtx")),
        Some(data_path(&format!("{STEM}_c.mtx")).as_path()),
        data_path(&format!("{STEM}_k.mtx")),
    )?;
    let n = mats.dofs();
    let dirs = read_directions(data_path(&format!("{STEM}_contacts.csv")), n)?;
    // damper: N f_s = 0.01, k_t = 0.2 (against a static tip stiffness 3EI/L³ = 0.243)
    let (normal_load, f, k_t) = (0.01, 1.0, 0.2);
    let f_s = normal_load * f;
    let slider = CoulombStribeck::new(Stribeck::coulomb(f)?);
    let contacts = dirs
        .into_iter()
        .map(|w| Contact::new(w, normal_load, slider)?.with_tangential_stiffness(k_t))
        .collect::<Result<Vec<_>>>()?;
    let omega = 1.0;
    let amplitude = 0.012;
    // the force acts on blade 0's tip (dof 0): f = B F(t), B = e_0
    let mut b = DMatrix::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let sys = MechanicalSystem::new(
        mats,
        contacts,
        Harmonic::per_body(omega, vec![amplitude], vec![0.0])?,
    )?
    .with_load_distribution(b)?;
    let period = 2.0 * PI / omega;
    let cycles = if cli.quick { 40 } else { 150 };
    let t_end = cycles as f64 * period;
    let tol = Tolerances::new(1e-9, 1e-12)?;
    // run to the steady state, then sample the last 3 periods densely
    let pre = solve(
        &sys,
        &mut Dopri5::new(tol),
        &sys.rest_state(),
        (0.0, t_end - 3.0 * period),
        &SolveOptions::new(Output::Final),
    )?;
    let y_steady = pre.last_state().ok_or("no final state")?.to_vec();
    let t0 = t_end - 3.0 * period;
    let samples = 6000;
    let grid: Vec<f64> = (0..=samples)
        .map(|k| t0 + 3.0 * period * k as f64 / samples as f64)
        .collect();
    let traj = solve(
        &sys,
        &mut Dopri5::new(tol),
        &y_steady,
        (t0, t_end),
        &SolveOptions::new(Output::Grid(grid)),
    )?;
    let tip0 = sys.position_index(0);
    let tip1 = sys.position_index(n / 2);
    let mut loop_pts = Vec::with_capacity(traj.len());
    let mut rows = Vec::with_capacity(traj.len());
    for (t, y) in traj.iter() {
        let u = sys.relative_displacement(0, y);
        let lam = sys.contact_force(0, t, y);
        loop_pts.push((u, lam));
        rows.push([t, y[tip0], y[tip1], u, lam]);
    }
    // energy per cycle, the last period: area of the loop (trapezoid on λ du)
    let per = samples / 3;
    let last = &loop_pts[2 * per..];
    let area: f64 = last
        .windows(2)
        .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
        .sum();
    let (u_min, u_max) = last
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let x_half = 0.5 * (u_max - u_min);
    let closed = if x_half > f_s / k_t {
        4.0 * f_s * (x_half - f_s / k_t)
    } else {
        0.0
    };
    // the slider's power (analysis::dissipation: Gauss–Legendre between the
    // located switches, on the kept dense output), over the same period
    let y_last = traj.state(2 * per).to_vec();
    let d = dissipation(
        &sys,
        &mut Dopri5::new(tol),
        &y_last,
        traj.time(2 * per),
        period,
        20_000,
    )?;
    println!(
        "ROM: {n} dofs (2 blades × (tip + {MODES} Craig–Bampton modes)), damper k_t = {k_t}, N f_s = {f_s}"
    );
    println!(
        "drive ω = {omega} (blade-0 first mode = 1), amplitude {amplitude}; steady after {cycles} periods"
    );
    println!(
        "damper stroke u ∈ [{u_min:.5}, {u_max:.5}], half-amplitude X = {x_half:.5}, \
         stick length 2 F_s/k_t = {:.5}",
        2.0 * f_s / k_t
    );
    println!("energy dissipated per cycle: loop area ∮λ du = {area:.6e}");
    println!(
        "                              slider power ∫P dt = {:.6e} (analysis::dissipation)",
        d.energy[0]
    );
    println!(
        "                              closed form 4 F_s (X − F_s/k_t) = {closed:.6e} (harmonic stroke)"
    );
    println!(
        "input work per cycle {:.6e}, viscous {:.6e}",
        d.input_work, d.viscous
    );
    let fig = Figure::new(1, 2)
        .size(1400, 600)
        .title(format!(
            "Two-blade ROM with a Jenkins damper (k_t = {k_t}, N f_s = {f_s}), ω = {omega}: {:.3e} dissipated per cycle",
            area
        ))
        .panel(
            Panel::new("(a) hysteresis loop of the damper, last 3 periods")
                .x_label("relative tip displacement u = q_tip,1 − q_tip,0 (blade lengths)")
                .y_label("damper force λ")
                .legend(Legend::UpperLeft)
                .series(Series::line(loop_pts.clone()).label("λ(u), time integration"))
                .series(Series::hlines([f_s, -f_s]).label("±N f_s").dashed()),
        )
        .panel(
            Panel::new("(b) tip deflections")
                .x_label("time (units of 1/ω_1)")
                .y_label("tip deflection (blade lengths)")
                .legend(Legend::UpperRight)
                .series(Series::line(rows.iter().map(|r| (r[0], r[1]))).label("blade 0 (driven)"))
                .series(Series::line(rows.iter().map(|r| (r[0], r[2]))).label("blade 1")),
        );
    let png = cli.save_figure(&fig, "rom_blade_pair.png")?;
    cli.save_csv(
        "rom_blade_pair.csv",
        &["t", "tip0", "tip1", "u", "lambda"],
        &rows,
    )?;
    let _ = png;
    Ok(())
}

fn main() {
    support::exit_on_error(run());
}

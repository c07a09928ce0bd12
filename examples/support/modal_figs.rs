//! Table 1 and Fig. 9: linear modal analysis of the disk with open and bonded
//! contacts (sec. 3.2), with the presets of `stickslip::presets`.

use stickslip::analysis::modal::{
    bonded_contact_modes, lugre_bonded_stiffness, open_contact_modes, Mode,
};
use stickslip::presets;

use super::{Cli, Figure, Legend, Panel, Result, Series};

/// One row of our Table 1: `(ND, open Hz, bonded Hz)`.
pub type Row = (usize, f64, f64);

/// The open- and bonded-contact modes of the preset disk, frequencies in Hz.
pub fn disk_modes() -> Result<(Vec<Mode>, Vec<Mode>)> {
    let disk = presets::disk(1, 1.0)?;
    let to_hz = |mut m: Vec<Mode>| {
        for mode in &mut m {
            mode.frequency *= presets::BLADE_FREQUENCY_HZ;
        }
        m
    };
    let open = to_hz(open_contact_modes(&disk)?);
    let kb = lugre_bonded_stiffness(disk.laws(), disk.normal_loads())?;
    let bonded = to_hz(bonded_contact_modes(&disk, &kb)?);
    Ok((open, bonded))
}

/// The lowest modes of nodal diameter `nd` (one for 0, both of a pair otherwise).
fn of_nd(modes: &[Mode], nd: usize) -> Vec<&Mode> {
    modes
        .iter()
        .filter(|m| m.nodal_diameter == nd)
        .take(if nd == 0 { 1 } else { 2 })
        .collect()
}

/// Table 1: our discrete model beside the paper's columns.
pub fn table1(cli: &Cli) -> Result<Vec<Row>> {
    let (open, bonded) = disk_modes()?;
    let mut rows = Vec::new();
    let mut csv: Vec<[f64; 7]> = Vec::new();
    let mut k = 0;
    for nd in 0..=2 {
        for (o, b) in of_nd(&open, nd).into_iter().zip(of_nd(&bonded, nd)) {
            let p = presets::PAPER_TABLE1[k];
            csv.push([nd as f64, p.1, p.2, o.frequency, p.3, p.4, b.frequency]);
            rows.push((nd, o.frequency, b.frequency));
            k += 1;
        }
    }
    cli.save_csv(
        "table1_modal.csv",
        &[
            "nd",
            "open_experiment_hz",
            "open_paper_model_hz",
            "open_stickslip_hz",
            "bonded_experiment_hz",
            "bonded_paper_model_hz",
            "bonded_stickslip_hz",
        ],
        &csv,
    )?;
    println!("Table 1 (Hz)   open: experiment / paper model / stickslip   bonded: experiment / paper model / stickslip");
    // "—": not reported in the paper (NaN in the CSV)
    let c = |x: f64| super::cell(x, 7, 2);
    for r in &csv {
        println!(
            "  ND {}          {} / {} / {}             {} / {} / {}",
            r[0],
            c(r[1]),
            c(r[2]),
            c(r[3]),
            c(r[4]),
            c(r[5]),
            c(r[6])
        );
    }
    Ok(rows)
}

/// Radial scale of the polar mode-shape plot: blade `i` at angle
/// `θ_i = 2πi/N`, drawn at radius `1 + POLAR_SCALE·φ_i`.
const POLAR_SCALE: f64 = 1.6;

/// Angles (rad) where a cyclic sampled shape crosses zero between neighbouring
/// blades (linear interpolation): the nodal lines' ends on the circumference.
fn zero_crossings(shape: &[f64]) -> Vec<f64> {
    let n = shape.len();
    let step = std::f64::consts::TAU / n as f64;
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (shape[i], shape[(i + 1) % n]);
        if a == 0.0 {
            out.push(i as f64 * step);
        } else if a * b < 0.0 {
            out.push((i as f64 + a / (a - b)) * step);
        }
    }
    out
}

/// The two shapes of a pair round the circumference, with their nodal lines.
fn polar_panel(label: &str, nd: usize, pair: &[&Mode]) -> Panel {
    let n = presets::BLADES;
    let step = std::f64::consts::TAU / n as f64;
    let lim = 1.0 + POLAR_SCALE * 0.42;
    let mut panel = Panel::new(format!(
        "{label} {nd} ND round the circumference: radius 1 + {POLAR_SCALE}·φ_i at blade angle 2πi/30; \
         straight lines: nodal diameters"
    ))
    .x_label("x (disk radius = 1)")
    .y_label("y")
    .x_range(-lim, lim)
    .y_range(-lim, lim)
    .legend(Legend::None);
    let circle: Vec<(f64, f64)> = (0..=360)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 360.0;
            (t.cos(), t.sin())
        })
        .collect();
    panel.push(Series::line(circle).color_index(7).dashed());
    for (k, m) in pair.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let r = 1.0 + POLAR_SCALE * m.shape[i % n];
                let t = i as f64 * step;
                (r * t.cos(), r * t.sin())
            })
            .collect();
        panel.push(
            Series::line(pts.clone())
                .label(["cosine-like shape", "sine-like shape"][k])
                .color_index(k)
                .stroke(2),
        );
        panel.push(Series::scatter(pts, 4).color_index(k));
        // one line per diameter: the crossings at θ and θ + π are one nodal line
        let mut lines: Vec<f64> = zero_crossings(&m.shape)
            .into_iter()
            .map(|t| t.rem_euclid(std::f64::consts::PI))
            .collect();
        lines.sort_by(f64::total_cmp);
        lines.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        if lines.len() > 1 && lines[lines.len() - 1] - lines[0] > std::f64::consts::PI - 1e-6 {
            lines.pop(); // θ ≈ π is the line of θ ≈ 0
        }
        for t in lines {
            panel.push(
                Series::line([
                    (-lim * t.cos(), -lim * t.sin()),
                    (lim * t.cos(), lim * t.sin()),
                ])
                .color_index(k)
                .dashed(),
            );
        }
    }
    panel
}

/// Fig. 9: mode shapes with 1 and 2 nodal diameters (bonded contacts; the open
/// ones have the same shapes in a tuned disk).
pub fn fig09(cli: &Cli) -> Result<()> {
    let (open, bonded) = disk_modes()?;
    let mut fig = Figure::new(2, 2)
        .size(1800, 1750)
        .title("Fig. 9 — mode shapes of the tuned 30-blade disk with 1 and 2 nodal diameters (degenerate pairs)");
    let mut csv: Vec<[f64; 5]> = Vec::new();
    let (one, two) = (of_nd(&bonded, 1), of_nd(&bonded, 2));
    for i in 0..presets::BLADES {
        csv.push([
            i as f64,
            one[0].shape[i],
            one[1].shape[i],
            two[0].shape[i],
            two[1].shape[i],
        ]);
    }
    for (label, nd, pair) in [("(a)", 1, &one), ("(b)", 2, &two)] {
        let f_open = of_nd(&open, nd)[0].frequency;
        let mut panel = Panel::new(format!(
            "{label} {nd} ND: {f_open:.2} Hz open, {:.2} Hz bonded contacts",
            pair[0].frequency
        ))
        .x_label("blade index i")
        .y_label("tip displacement (unit-norm mode shape)")
        .legend(Legend::UpperMiddle)
        .y_range(-0.3, 0.42)
        .series(Series::hline(0.0).color_index(7).dashed());
        for (k, m) in pair.iter().enumerate() {
            let pts: Vec<(f64, f64)> = m
                .shape
                .iter()
                .enumerate()
                .map(|(i, x)| (i as f64, *x))
                .collect();
            panel.push(
                Series::line(pts.clone())
                    .label(["cosine-like shape", "sine-like shape"][k])
                    .color_index(k)
                    .stroke(2),
            );
            panel.push(Series::scatter(pts, 4).color_index(k));
        }
        fig.push(panel);
    }
    for (label, nd, pair) in [("(c)", 1, &one), ("(d)", 2, &two)] {
        fig.push(polar_panel(label, nd, pair));
    }
    cli.save_csv(
        "fig09_mode_shapes.csv",
        &["blade", "nd1_cos", "nd1_sin", "nd2_cos", "nd2_sin"],
        &csv,
    )?;
    cli.save_figure(&fig, "fig09_mode_shapes.png")?;
    Ok(())
}

//! Harmonic balance solved at a list of frequencies, one after the other:
//! the HB counterpart of a time-domain frequency sweep (`hb_disk_frf`,
//! `hb_disk_bench`).
//!
//! Each point starts from a predictor, the last solution (`Predictor::Last`)
//! or the secant through the last two (`Predictor::Secant`,
//! `X₀ = X_k + (X_k − X_{k−1}) (Ω_{k+1} − Ω_k)/(Ω_k − Ω_{k−1})`), and is solved
//! by `HarmonicBalance::solve` with the given Newton settings (full or chord
//! Newton). Where Newton fails, the interval from the last solution is
//! walked in 2, 4, … 16 substeps (from the last solution, full Newton);
//! past a fold of the branch marched on, the point restarts from the linear
//! response at its frequency.

use stickslip::excitation::Excitation;
use stickslip::friction::FrictionLaw;
use stickslip::hb::{HarmonicBalance, NewtonSettings};

/// Starting point of each Newton solve of a march.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Predictor {
    /// The previous solution.
    Last,
    /// Linear extrapolation through the previous two solutions.
    Secant,
}

/// The solutions of a march and what they cost.
#[derive(Debug, Clone, Default)]
pub struct March {
    /// The solution `X` at every frequency.
    pub x: Vec<Vec<f64>>,
    /// Newton iterations (all solves, substeps and restarts included).
    pub iterations: usize,
    /// Jacobians evaluated.
    pub jacobians: usize,
    /// Points that needed substeps, points restarted from the linear guess.
    pub substepped: usize,
    pub restarts: usize,
}

/// Solves `hb` at `omegas` in order, from its linear guess at the first.
pub fn march<L: FrictionLaw, E: Excitation>(
    hb: &mut HarmonicBalance<L, E>,
    omegas: &[f64],
    newton: &NewtonSettings,
    predictor: Predictor,
) -> stickslip::Result<March> {
    let mut out = March::default();
    let Some(&first) = omegas.first() else {
        return Ok(out);
    };
    let full = NewtonSettings::default().max_iterations(100);
    let mut x = hb.linear_guess(first)?;
    let mut prev: Option<(Vec<f64>, f64)> = None;
    let mut last = first;
    for &w in omegas {
        let guess: Vec<f64> = match (&prev, predictor) {
            (Some((xp, wp)), Predictor::Secant) if (last - wp).abs() > 0.0 => {
                let t = (w - last) / (last - wp);
                x.iter().zip(xp).map(|(a, b)| a + t * (a - b)).collect()
            }
            _ => x.clone(),
        };
        let sol = match hb.solve(&guess, w, newton) {
            Ok(sol) => {
                out.iterations += sol.iterations;
                out.jacobians += sol.jacobians;
                sol.x
            }
            Err(fail) => {
                out.iterations += fail.iterations;
                out.substepped += 1;
                substeps(hb, &x, last, w, &full, &mut out)?
            }
        };
        prev = Some((std::mem::replace(&mut x, sol), last));
        last = w;
        out.x.push(x.clone());
    }
    Ok(out)
}

/// From `x` at `w0` to `w1` in 2, 4, … 16 substeps, else from the linear guess at `w1`.
fn substeps<L: FrictionLaw, E: Excitation>(
    hb: &mut HarmonicBalance<L, E>,
    x: &[f64],
    w0: f64,
    w1: f64,
    newton: &NewtonSettings,
    out: &mut March,
) -> stickslip::Result<Vec<f64>> {
    let mut sub = 2;
    while sub <= 16 {
        let mut xs = x.to_vec();
        let mut ok = true;
        for k in 1..=sub {
            let wk = w0 + (w1 - w0) * k as f64 / sub as f64;
            match hb.solve(&xs, wk, newton) {
                Ok(sol) => {
                    out.iterations += sol.iterations;
                    out.jacobians += sol.jacobians;
                    xs = sol.x;
                }
                Err(fail) => {
                    out.iterations += fail.iterations;
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            return Ok(xs);
        }
        sub *= 2;
    }
    // past a fold of the branch marched on: the linear response at `w1`
    eprintln!("  HB march: no solution continued to ω = {w1:.4}, restarting from the linear guess");
    out.restarts += 1;
    let x0 = hb.linear_guess(w1)?;
    let sol = hb.solve(&x0, w1, newton)?;
    out.iterations += sol.iterations;
    out.jacobians += sol.jacobians;
    Ok(sol.x)
}

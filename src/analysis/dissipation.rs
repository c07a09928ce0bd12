//! Energy dissipated in the friction contacts, and the paper's normalised
//! dissipated power (sec. 4, Figs. 11, 13, 15).
//!
//! The power dissipated in contact `j` is
//! `P_j = N0_j (f_j v_rel,j − d/dt(σ0 z_j²/2))` (the bristle energy of LuGre is
//! stored, not dissipated; [`FrictionSystem::contact_dissipation`]). The
//! **normalised dissipated power** of a contact is its mean over one excitation
//! period `T` in the scaled variables of `docs/model.md`:
//! `P̃_j = (1/T) ∫_T P_j dt`, i.e. the dimensional mean power divided by
//! `A² Ω / k` (`A` the excitation amplitude, `k` the blade stiffness, `Ω` the
//! blade eigen-frequency).
//!
//! Constant-σ1 LuGre can be non-passive (`docs/model.md`, sec. 2); the
//! instantaneous minimum of `P_j` is reported so that a negative dissipation
//! shows up instead of being averaged away.

use crate::error::{finite, positive, Error, Result};
use crate::integrate::{solve, Integrator, Output, SolveOptions, DEFAULT_MAX_OUTPUT};
use crate::system::FrictionSystem;

/// Energy dissipated per contact over a time window.
///
/// ```
/// use stickslip::analysis::dissipation::Dissipation;
/// let d = Dissipation { start: 0.0, duration: 2.0, energy: vec![1.0, 3.0], min_rate: vec![0.0, 0.1],
///                       input_work: 4.5, viscous: 0.5 };
/// assert_eq!(d.mean_power(), [0.5, 1.5]);
/// assert!(d.passive());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dissipation {
    /// Window start.
    pub start: f64,
    /// Window length.
    pub duration: f64,
    /// Energy dissipated in each contact over the window.
    pub energy: Vec<f64>,
    /// Smallest instantaneous dissipation rate met in each contact (negative:
    /// the contact returned energy — a non-passive law).
    pub min_rate: Vec<f64>,
    /// Work of the excitation over the window.
    pub input_work: f64,
    /// Energy dissipated by viscous damping over the window.
    pub viscous: f64,
}

impl Dissipation {
    /// Mean dissipated power per contact, `energy / duration`: the normalised
    /// dissipated power when the window is one excitation period of a scaled model.
    pub fn mean_power(&self) -> Vec<f64> {
        self.energy.iter().map(|e| e / self.duration).collect()
    }
    /// Whether every contact dissipated at every sample (passive behaviour).
    pub fn passive(&self) -> bool {
        self.min_rate.iter().all(|&r| r >= -1e-12)
    }
}

/// Integrates `sys` from `(t0, y0)` over `duration` and integrates the
/// dissipation rate of every contact by composite Simpson quadrature on
/// `samples` (even, ≥ 2) dense-output points.
///
/// Energy dissipated in no time at a mode switch is **not** included: only
/// samples of the rate are integrated. A Jenkins breakaway drops the spring
/// force from `N f_s` to `N g(u̇)` and dissipates `(λ₋² − λ₊²)/(2 k_t)` there
/// (docs/model.md sec. 9); add it from the run's mode switches
/// ([`SolveOptions::record_mode_switches`]) where it matters.
///
/// The grid and its states, `(samples + 1)·(dim + 1)` values, must stay
/// within [`DEFAULT_MAX_OUTPUT`]; a longer window is split into several
/// calls (energies add up).
///
/// ```
/// use std::f64::consts::PI;
/// use stickslip::prelude::*;
/// use stickslip::analysis::dissipation::dissipation;
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e3, 30.0, 0.0)?;
/// let osc = Oscillator::new(1.0, 0.02, 0.3, law, Harmonic::uniform(1.0, 1.0)?)?;
/// let d = dissipation(&osc, &mut Dopri5::new(Tolerances::new(1e-9, 1e-12)?), &osc.rest_state(), 0.0, 2.0 * PI, 2000)?;
/// assert!(d.energy[0] > 0.0 && d.passive());
/// # Ok::<(), stickslip::Error>(())
/// ```
pub fn dissipation<S, I>(
    sys: &S,
    integrator: &mut I,
    y0: &[f64],
    t0: f64,
    duration: f64,
    samples: usize,
) -> Result<Dissipation>
where
    S: FrictionSystem,
    I: Integrator<S> + ?Sized,
{
    finite("t0", t0)?;
    positive("duration", duration)?;
    if samples < 2 || samples % 2 == 1 {
        return Err(Error::InvalidParameter {
            name: "samples",
            value: samples as f64,
            reason: "Simpson's rule needs an even number of intervals, at least 2",
        });
    }
    // the grid and the sampled trajectory: (samples + 1)·(dim + 1) values
    let needed = (samples as f64 + 1.0) * (sys.dim() as f64 + 1.0);
    if needed > DEFAULT_MAX_OUTPUT as f64 {
        return Err(Error::TooLarge {
            what: "the dissipation grid (samples + 1 states)",
            requested: needed,
            limit: DEFAULT_MAX_OUTPUT,
            setting: "split the window into several `dissipation` calls and add their energies",
        });
    }
    let h = duration / samples as f64;
    // the last point exactly at the window's end (t0 + k·h can round past it)
    let end = t0 + duration;
    let grid: Vec<f64> = (0..=samples)
        .map(|k| {
            if k == samples {
                end
            } else {
                (t0 + k as f64 * h).min(end)
            }
        })
        .collect();
    let traj = solve(
        sys,
        integrator,
        y0,
        (t0, t0 + duration),
        &SolveOptions::new(Output::Grid(grid)),
    )?;
    let nc = sys.contacts();
    let mut energy = vec![0.0; nc];
    let mut min_rate = vec![f64::INFINITY; nc];
    let (mut input_work, mut viscous) = (0.0, 0.0);
    for (k, (t, y)) in traj.iter().enumerate() {
        // Simpson weights 1, 4, 2, 4, …, 4, 1 (times h/3)
        let w = if k == 0 || k == samples {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        } * h
            / 3.0;
        for j in 0..nc {
            let p = sys.contact_dissipation(j, t, y);
            energy[j] += w * p;
            min_rate[j] = min_rate[j].min(p);
        }
        input_work += w * sys.input_power(t, y);
        viscous += w * sys.viscous_power(y);
    }
    Ok(Dissipation {
        start: t0,
        duration,
        energy,
        min_rate,
        input_work,
        viscous,
    })
}

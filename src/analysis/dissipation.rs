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
//!
//! A hybrid system (one with mode switches, [`OdeSystem::guards`](crate::system::OdeSystem::guards)) can also
//! dissipate energy **in no time**: at a Jenkins breakaway the spring force
//! drops from `N f_s` to the slip force `N g(u̇)` while `u` stays put, and the
//! spring energy `(λ₋² − λ₊²)/(2 k_t)` is gone (docs/model.md sec. 9). Over a
//! window `[t0, t1]` the energy dissipated in contact `j` is then
//!
//! ```text
//! E_j = ∫ P_j dt + Σ_switches (V_j(y₋) − V_j(y₊))
//!     = ∫ λ_j u̇_j dt − (V_j(t1) − V_j(t0))      (q, q̇ continuous at the switches)
//! ```
//!
//! with `V_j` the stored energy ([`FrictionSystem::contact_energy`]); over a
//! steady period `V_j` is periodic and `E_j = ∮ λ_j u̇_j dt`, the area of the
//! force–displacement loop. [`dissipation`] evaluates the first form: the
//! switches are located by the integrator's event logic, the jumps taken at
//! those instants, and the rate integrated between them (no quadrature panel
//! straddles a switch, nor a kink of the excitation).
//!
//! **Energy audit.** The work of the excitation goes into viscous damping,
//! the contacts and the stored energy (mechanical, [`FrictionSystem::mechanical_energy`],
//! plus the contacts' `V_j`):
//!
//! ```text
//! W_in = W_visc + Σ_j E_j + ΔE_stored
//! ```
//!
//! [`Dissipation::balance_residual`] is the defect of this balance: it
//! measures the error of the trajectory and of the quadrature together, and
//! should fall with the integration tolerance.

use crate::error::{finite, positive, Error, Result};
use crate::integrate::{solve, EventSource, Integrator, Output, SolveOptions, DEFAULT_MAX_OUTPUT};
use crate::system::FrictionSystem;

/// Energy dissipated per contact over a time window.
///
/// ```
/// use stickslip::analysis::dissipation::Dissipation;
/// let d = Dissipation { start: 0.0, duration: 2.0, energy: vec![1.0, 3.0], min_rate: vec![0.0, 0.1],
///                       switch_energy: vec![0.0, 0.5], input_work: 4.5, viscous: 0.5,
///                       stored_change: -0.25 };
/// assert_eq!(d.mean_power(), [0.5, 1.5]);
/// assert!(d.passive());
/// assert_eq!(d.balance_residual(), 4.5 - 0.5 + 0.25 - 4.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Dissipation {
    /// Window start.
    pub start: f64,
    /// Window length.
    pub duration: f64,
    /// Energy dissipated in each contact over the window, the energy of its
    /// mode switches ([`Self::switch_energy`]) included.
    pub energy: Vec<f64>,
    /// Smallest instantaneous dissipation rate met in each contact (negative:
    /// the contact returned energy — a non-passive law).
    pub min_rate: Vec<f64>,
    /// The part of [`Self::energy`] dissipated in no time at mode switches:
    /// the drop of the contact's stored energy `V_j(y₋) − V_j(y₊)` across each
    /// switch (Jenkins breakaways, `(λ₋² − λ₊²)/(2 k_t)`); zero for a system
    /// without modes.
    pub switch_energy: Vec<f64>,
    /// Work of the excitation over the window.
    pub input_work: f64,
    /// Energy dissipated by viscous damping over the window.
    pub viscous: f64,
    /// Increase of the stored energy over the window: mechanical energy plus
    /// every contact's stored energy ([`FrictionSystem::contact_energy`]),
    /// last state minus first (no quadrature).
    pub stored_change: f64,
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
    /// Defect of the energy balance over the window,
    /// `W_in − W_visc − ΔE_stored − Σ_j E_j` (the module docs): zero for the
    /// exact trajectory; its size relative to [`Self::input_work`] is the
    /// accuracy of the run and its quadrature.
    pub fn balance_residual(&self) -> f64 {
        self.input_work - self.viscous - self.stored_change - self.energy.iter().sum::<f64>()
    }
}

/// Integrates `sys` from `(t0, y0)` over `duration` and integrates the
/// dissipation rate of every contact, the input power and the viscous power
/// over `samples` (≥ 1) equal intervals, by 3-point Gauss–Legendre
/// quadrature (order 6) on the run's kept dense output.
///
/// The intervals are split where the integrand is not smooth, so that every
/// quadrature piece sees a smooth integrand and the quadrature error stays
/// far below the integration's:
///
/// * at the integrator's step ends: each piece lies on one polynomial of the
///   dense output and is no longer than the step the error control chose
///   there (fast contact dynamics — stiff bristles, a sharp Stribeck drop —
///   get short pieces without a finer grid);
/// * at the kinks of the excitation ([`OdeSystem::next_kink`](crate::system::OdeSystem::next_kink),
///   e.g. the edges of the half-sine pulses of eq. 13, where `Ḟ` jumps and
///   so does the slope of the input power `F·v`; the integrators step onto
///   them, so a piece lies inside the steps of one smooth stretch). A panel
///   straddling such a kink has an error `O(h²)` in the panel width `h`,
///   whatever the rule: on the 30-blade disk under pulses (60 kinks per
///   period) it was the `10⁻⁵` relative residual of the energy balance that
///   did not shrink with the integration tolerance (docs/reproduction.md,
///   the energy audit);
/// * for a hybrid system (one with mode switches,
///   [`OdeSystem::guards`](crate::system::OdeSystem::guards) `> 0`): at the
///   recorded mode switches ([`SolveOptions::record_mode_switches`]); no node
///   sees the wrong side of a jump. At each switch the drop of every
///   contact's stored energy, `V_j(y₋) − V_j(y₊)` with `y₊` the switched
///   state, is added to its energy ([`Dissipation::switch_energy`]): for a
///   Jenkins breakaway `(λ₋² − λ₊²)/(2 k_t)` (the module docs).
///
/// The minimum rate is taken over the quadrature nodes; it leaves out pieces
/// shorter than 10⁻⁶ of an interval (a cascade of two switches a step apart,
/// where the second contact's guard was pushed below zero by the first's
/// switch; their energy counts). The change of the stored energy,
/// [`Dissipation::stored_change`], is taken from the window's first state
/// (after [`OdeSystem::consistent_modes`](crate::system::OdeSystem::consistent_modes),
/// as [`solve`] starts) and its last, so that
/// [`Dissipation::balance_residual`] measures the error of the run and its
/// quadrature.
///
/// The grid, `(samples + 1)·(dim + 1)` values, must stay within
/// [`DEFAULT_MAX_OUTPUT`], and so must the kept dense output (5 states per
/// step) and the switch records, else [`Error::TooLarge`]; a longer window
/// is split into several calls (energies add up).
///
/// ```
/// use std::f64::consts::PI;
/// use stickslip::prelude::*;
/// use stickslip::analysis::dissipation::dissipation;
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e3, 30.0, 0.0)?;
/// let osc = Oscillator::new(1.0, 0.02, 0.3, law, Harmonic::uniform(1.0, 1.0)?)?;
/// let d = dissipation(&osc, &mut Dopri5::new(Tolerances::new(1e-9, 1e-12)?), &osc.rest_state(), 0.0, 2.0 * PI, 2000)?;
/// assert!(d.energy[0] > 0.0 && d.passive());
/// // W_in = W_visc + Σ E_j + ΔE_stored, to the integration's accuracy
/// assert!(d.balance_residual().abs() < 1e-7 * d.input_work);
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
    if samples < 1 {
        return Err(Error::InvalidParameter {
            name: "samples",
            value: samples as f64,
            reason: "the quadrature needs at least one interval",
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
    let mut opts = SolveOptions::new(Output::Final).keep_dense();
    if sys.guards() > 0 {
        opts = opts.record_mode_switches();
    }
    let traj = solve(sys, integrator, y0, (t0, end), &opts)?;
    let nc = sys.contacts();
    let mut energy = vec![0.0; nc];
    let mut switch_energy = vec![0.0; nc];
    let mut min_rate = vec![f64::INFINITY; nc];
    let (mut input_work, mut viscous) = (0.0, 0.0);
    let mut y = vec![0.0; sys.dim()];
    let mut after = vec![0.0; sys.dim()];
    // pieces this short (two switches of a cascade, the second located at the
    // step after the first: another contact's switch made the guard jump
    // below zero; a kink just after a grid point) count in the energies but
    // not in the minimum rate
    let h_min = MIN_RATE_PIECE * (grid[1] - grid[0]);
    let mut piece = |a: f64, b: f64, y: &mut [f64]| -> Result<()> {
        if b <= a {
            return Ok(());
        }
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let seen = b - a >= h_min;
        for &(x, w) in &GAUSS3 {
            let t = mid + half * x;
            traj.interpolate(t, y)?;
            let w = w * half;
            for j in 0..nc {
                let p = sys.contact_dissipation(j, t, y);
                energy[j] += w * p;
                if seen {
                    min_rate[j] = min_rate[j].min(p);
                }
            }
            input_work += w * sys.input_power(t, y);
            viscous += w * sys.viscous_power(y);
        }
        Ok(())
    };
    // the switches inside the window, in time order (the records hold the
    // state before the switch)
    let mut switches = traj
        .events
        .iter()
        .filter(|e| e.t > t0 && e.t <= end)
        .filter_map(|e| match e.source {
            EventSource::Guard(k) => Some((e, k)),
            EventSource::User(_) => None,
        })
        .peekable();
    // the next kink of the excitation after `a` (strictly increasing, else
    // no more splitting: a `next_kink` that does not advance cannot loop)
    let mut kink = sys.next_kink(t0);
    let mut kink_after = |a: f64| -> Option<f64> {
        while let Some(k) = kink {
            if k > a {
                break;
            }
            kink = sys.next_kink(k).filter(|&n| n > k);
        }
        kink
    };
    // the integrator's step ends: each piece lies inside one step, on one
    // polynomial of the dense output, and is no longer than the step the
    // error control chose for the solution there
    let steps = traj.dense_step_ends();
    let mut step = 0usize;
    for ab in grid.windows(2) {
        let (mut a, b) = (ab[0], ab[1]);
        loop {
            let switch = switches.peek().copied().filter(|&(e, _)| e.t <= b);
            while step < steps.len() && steps[step] <= a {
                step += 1;
            }
            let cut = kink_after(a)
                .into_iter()
                .chain(steps.get(step).copied())
                .filter(|&c| c < b)
                .reduce(f64::min);
            match (switch, cut) {
                (Some((e, k)), next) if next.is_none_or(|c| e.t <= c) => {
                    piece(a, e.t, &mut y)?;
                    after.copy_from_slice(&e.y);
                    sys.switch_mode(k, e.t, &mut after);
                    for (j, s) in switch_energy.iter_mut().enumerate() {
                        *s += sys.contact_energy(j, &e.y) - sys.contact_energy(j, &after);
                    }
                    a = a.max(e.t);
                    switches.next();
                }
                (_, Some(c)) => {
                    piece(a, c, &mut y)?;
                    a = c;
                }
                // no switch and no kink before b (a switch with no kink
                // after it is taken by the first arm)
                _ => {
                    piece(a, b, &mut y)?;
                    break;
                }
            }
        }
    }
    for (e, s) in energy.iter_mut().zip(&switch_energy) {
        *e += s;
    }
    // the stored energy at the window's ends: the start as `solve` began it
    // (modes made consistent), the end as it finished
    let stored = |y: &[f64]| {
        sys.mechanical_energy(y) + (0..nc).map(|j| sys.contact_energy(j, y)).sum::<f64>()
    };
    let mut first = y0.to_vec();
    sys.consistent_modes(t0, &mut first);
    let last = match traj.last_state() {
        Some(l) => l.to_vec(),
        None => {
            traj.interpolate(end, &mut y)?;
            y.clone()
        }
    };
    let stored_change = stored(&last) - stored(&first);
    Ok(Dissipation {
        start: t0,
        duration,
        energy,
        min_rate,
        switch_energy,
        input_work,
        viscous,
        stored_change,
    })
}

/// Pieces between switches shorter than this fraction of a sample interval do
/// not enter [`Dissipation::min_rate`] (a sample would land in them with that
/// probability); their energy counts.
const MIN_RATE_PIECE: f64 = 1e-6;

/// Nodes (on `[−1, 1]`) and weights of 3-point Gauss–Legendre quadrature.
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

//! Model-form study of the 30-blade disk (eq. 12, sec. 4): the same running
//! waves, cases (a)–(d) and frequency sweep with the contact modelled in three
//! ways, and with pure-sine forcing of the pulses' fundamental.
//!
//! **Model forms** (all with `n0 = 2`, `D = 0.01`, the Stribeck curve of the
//! presets, and the bonded stiffness `κ_bonded` of Table 1 when stuck):
//!
//! * [`Form::Preset`]: `presets::disk`, LuGre with `σ0 n0 = κ_bonded − κ_open`
//!   in parallel with the residual coupling `κ_open`;
//! * [`Form::NoResidual`]: eq. 12 as printed, no elastic coupling (`κ = 0`),
//!   LuGre with `σ0 n0 = κ_bonded`;
//! * [`Form::Jenkins`]: a spring `k_t = κ_bonded − κ_open` in series with a
//!   Coulomb–Stribeck slider (exact stick), in parallel with `κ_open`
//!   (`MechanicalSystem::jenkins_ring`);
//! * [`Form::Series`]: a spring `k_s` (`presets::series_spring`) in series
//!   with the stiff LuGre law of the oscillators (σ0 = 10⁴, `σ1 = √σ0`),
//!   `1/k_s + 1/(σ0 n0) = 1/(κ_bonded − κ_open)`, in parallel with `κ_open`
//!   (`presets::series_lugre_ring`); the node between spring and bristles has
//!   the small mass [`Job::node_mass`]; integrated with the implicit Rodas5p
//!   (the bristle rate `σ0|v|/g` is ~10⁴, beyond the explicit method's reach).
//!
//! **Forcing**: the pulses of eq. 13 ([`Forcing::Pulses`]) or the pure sine of
//! their fundamental, `F_i = ½ sin(ωt + iΔφ)` ([`Forcing::Sine`]; a half-wave
//! rectified sine `A s H(s)` is `A/π + (A/2) sin θ − (2A/π) Σ_k cos 2kθ/(4k² − 1)`,
//! so the sine keeps the first harmonic and drops the mean, which loads every
//! blade equally and does not deform a contact, and the even harmonics).
//! The excitation frequency is `ω = ratio · Ω_nd,open` of the presets for every
//! form, so that the same ratio is the same forcing.
//!
//! **Stick fraction** ([`robust_stick_fraction`]): stick intervals located on
//! the trajectory, joined across the ends of the (whole-period, steady)
//! window, those shorter than [`MIN_STICK`]·T dropped, their total length over
//! the window. LuGre: `|v_slip| = |v_rel − ż| ≤ 1 %` of the peak `|v_rel|`,
//! crossings by linear interpolation between samples; Jenkins: the exact stick
//! mode of the slider (phases from the integrator's mode switches). Two
//! time-shifted copies of one periodic contact motion get the same fraction.

use std::f64::consts::TAU;

use stickslip::analysis::chaos::{largest_lyapunov, LyapunovOptions};
use stickslip::analysis::dissipation::{dissipation, Dissipation};
use stickslip::analysis::sliding::{stick_slip_phases, Phase, StickCriterion};
use stickslip::analysis::steady::{steady_state, SteadyOptions, SteadyState};
use stickslip::excitation::{Excitation, Harmonic, RampedHalfSine};
use stickslip::friction::{CoulombStribeck, LuGre, MicroDamping};
use stickslip::integrate::{
    solve, Dopri5, EventSource, Integrator, Output, Rodas5p, SolveOptions, Stepper, Tolerances,
};
use stickslip::presets::{self, BLADES};
use stickslip::system::{ChainParams, CyclicChain, FrictionSystem, MechanicalSystem, OdeSystem};

use super::disk::group_cycles;
use super::Result;

/// Stick intervals shorter than this fraction of the excitation period are
/// not counted (a velocity reversal of a sliding sinusoidal motion spends
/// `2·0.01/(2π) ≈ 0.3 %` of the period within a 1 % velocity band).
pub const MIN_STICK: f64 = 0.02;
/// Slip threshold of the LuGre forms: 1 % of the peak `|v_rel|`.
pub const SLIP_FRACTION: f64 = 0.01;

/// How the friction contact is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// `presets::disk`: LuGre `σ0 n0 = κ_bonded − κ_open` ∥ `κ_open`.
    Preset,
    /// Eq. 12 as printed: LuGre `σ0 n0 = κ_bonded`, no residual coupling.
    NoResidual,
    /// Jenkins: spring `κ_bonded − κ_open` in series with a Coulomb–Stribeck slider, ∥ `κ_open`.
    Jenkins,
    /// Spring `k_s` in series with stiff LuGre (σ0 = 10⁴) via a small node mass, ∥ `κ_open`.
    Series,
}

impl Form {
    /// All forms, in table order.
    /// ([`Form::Series`] is run by its own example, `disk_model_forms_series`.)
    pub const ALL: [Form; 3] = [Form::Preset, Form::NoResidual, Form::Jenkins];
    /// Numeric code of the CSV files.
    pub fn code(self) -> f64 {
        match self {
            Form::Preset => 0.0,
            Form::NoResidual => 1.0,
            Form::Jenkins => 2.0,
            Form::Series => 3.0,
        }
    }
    /// Name for tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            Form::Preset => "(i) preset: LuGre σ0n0 = κb − κo ∥ κo",
            Form::NoResidual => "(ii) κ = 0: LuGre σ0n0 = κb (eq. 12 as printed)",
            Form::Jenkins => "(iii) Jenkins: spring κb − κo + Coulomb slider ∥ κo",
            Form::Series => "(iv) spring + stiff LuGre σ0 = 1e4 in series ∥ κo",
        }
    }
}

/// The forcing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Forcing {
    /// Ramped half-sine pulses of eq. 13.
    Pulses,
    /// `½ sin(ωt + iΔφ)`: the pulses' fundamental only.
    Sine,
}

impl Forcing {
    /// Numeric code of the CSV files.
    pub fn code(self) -> f64 {
        match self {
            Forcing::Pulses => 0.0,
            Forcing::Sine => 1.0,
        }
    }
}

/// One run of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Job {
    /// Model form.
    pub form: Form,
    /// Forcing.
    pub forcing: Forcing,
    /// Nodal diameters.
    pub nd: usize,
    /// `ω/Ω_ref`.
    pub ratio: f64,
    /// Reference frequency `Ω_ref` (scaled): `Ω_nd,open` of the presets, or
    /// the printed 2-ND value 43.10/43.
    pub reference: f64,
    /// Transient multiplier (1: the study's transient; more for a convergence check).
    pub transient_scale: f64,
    /// Estimate the largest Lyapunov exponent λ₁ (with the 0-ND projection).
    pub lyapunov: bool,
    /// Node mass of [`Form::Series`] (ignored by the other forms).
    pub node_mass: f64,
}

impl Job {
    /// A job at `ratio · Ω_nd,open` of the presets.
    pub fn new(form: Form, forcing: Forcing, nd: usize, ratio: f64) -> Self {
        Self {
            form,
            forcing,
            nd,
            ratio,
            reference: presets::omega_nd_open(nd),
            transient_scale: 1.0,
            lyapunov: false,
            node_mass: presets::SERIES_NODE_MASS,
        }
    }
    /// Excitation frequency.
    pub fn omega(&self) -> f64 {
        self.ratio * self.reference
    }
}

/// Integration lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct Lengths {
    /// Transient before the steady-state test (time units).
    pub transient: f64,
    /// Stroboscopic test: at most this many periods.
    pub steady_periods: usize,
    /// Measuring window, whole periods.
    pub record_periods: usize,
    /// Samples per period.
    pub samples_per_period: usize,
    /// λ₁: periods averaged after [`Self::lyapunov_transient`] periods of alignment.
    pub lyapunov_periods: usize,
    /// λ₁: alignment periods (not averaged).
    pub lyapunov_transient: usize,
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The job.
    pub job: Job,
    /// Normalised dissipated power per contact.
    pub power: Vec<f64>,
    /// Robust stick fraction per contact.
    pub stick: Vec<f64>,
    /// Number of distinct contact limit cycles.
    pub cycles: usize,
    /// Stroboscopic period (None: not periodic to 1e-4 within the test).
    pub strobe_period: Option<usize>,
    /// Every contact dissipated at every sample.
    pub passive: bool,
    /// Smallest dissipation-rate sample of any contact (negative where not
    /// [`Self::passive`]; printed, not in the CSV row).
    pub min_rate: f64,
    /// Space–time DFT amplitudes of the relative displacements at
    /// `(pω, p·ND)`, `p = 1…`[`HARMONICS`] ([`running_wave_harmonics`]).
    pub harmonics: [f64; HARMONICS],
    /// Largest Lyapunov exponent with the uniform (0-ND) motion projected out
    /// (`None`: not estimated).
    pub lyapunov: Option<f64>,
    /// Wall time of the run, s.
    pub seconds: f64,
}

impl Measured {
    /// Mean contact power.
    pub fn power_mean(&self) -> f64 {
        mean(&self.power)
    }
    /// Smallest contact power.
    pub fn power_min(&self) -> f64 {
        self.power.iter().fold(f64::INFINITY, |a, &b| a.min(b))
    }
    /// Largest contact power.
    pub fn power_max(&self) -> f64 {
        self.power.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
    }
    /// Mean stick fraction.
    pub fn stick_mean(&self) -> f64 {
        mean(&self.stick)
    }
    /// Smallest and largest stick fraction.
    pub fn stick_range(&self) -> (f64, f64) {
        self.stick
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                (a.min(s), b.max(s))
            })
    }
    /// CSV row: form, forcing, nd, ratio, reference, omega, cycles, P mean/min/max,
    /// stick mean/min/max, strobe period (0: none), passive, transient scale, λ₁
    /// (NaN: not estimated), the space–time DFT amplitudes `dft_p1…4`, seconds
    /// (the node mass of [`Form::Series`]: `examples/disk_model_forms_series.rs`).
    pub fn row(&self) -> Vec<f64> {
        let (slo, shi) = self.stick_range();
        vec![
            self.job.form.code(),
            self.job.forcing.code(),
            self.job.nd as f64,
            self.job.ratio,
            self.job.reference,
            self.job.omega(),
            self.cycles as f64,
            self.power_mean(),
            self.power_min(),
            self.power_max(),
            self.stick_mean(),
            slo,
            shi,
            self.strobe_period.map_or(0.0, |k| k as f64),
            f64::from(u8::from(self.passive)),
            self.job.transient_scale,
            self.lyapunov.unwrap_or(f64::NAN),
            self.harmonics[0],
            self.harmonics[1],
            self.harmonics[2],
            self.harmonics[3],
            self.seconds,
        ]
    }
}

/// Header of [`Measured::row`].
pub const HEADER: [&str; 22] = [
    "form",
    "forcing",
    "nd",
    "ratio",
    "reference_omega",
    "omega",
    "distinct_cycles",
    "power_mean",
    "power_min",
    "power_max",
    "stick_mean",
    "stick_min",
    "stick_max",
    "strobe_period",
    "passive",
    "transient_scale",
    "lyapunov",
    "dft_p1",
    "dft_p2",
    "dft_p3",
    "dft_p4",
    "seconds",
];

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The LuGre law of a form: `σ0 n0 = stiffness`, bristle damping as the presets.
fn lugre(stiffness: f64) -> Result<LuGre> {
    let n0 = presets::DISK_LOAD;
    let sigma0 = stiffness / n0;
    let sigma1 = 2.0 * presets::BRISTLE_DAMPING * (sigma0 / n0).sqrt();
    Ok(LuGre::new(presets::stribeck()?, sigma0, sigma1, 0.0)?
        .with_micro_damping(MicroDamping::VelocityDependent { v_d: presets::V_S })?)
}

fn params(coupling: f64) -> ChainParams {
    ChainParams {
        damping: presets::DISK_DAMPING,
        normal_load: presets::DISK_LOAD,
        coupling,
    }
}

/// Runs one job.
pub fn run(job: Job, len: &Lengths) -> Result<Measured> {
    let omega = job.omega();
    match job.forcing {
        Forcing::Pulses => run_with(
            job,
            len,
            RampedHalfSine::running_wave(1.0, presets::PULSE_RAMP, omega, BLADES, job.nd)?,
        ),
        Forcing::Sine => {
            let step = TAU * job.nd as f64 / BLADES as f64;
            let wave = Harmonic::per_body(
                omega,
                vec![0.5; BLADES],
                (0..BLADES).map(|i| i as f64 * step).collect(),
            )?;
            run_with(job, len, wave)
        }
    }
}

/// Runs one job of the preset contact (`Form::Preset`, pulses) on a
/// **mistuned** disk: blade natural frequencies `Ω_i/Ω = frequencies[i]`
/// (`CyclicChain::with_natural_frequencies`). The uniform motion is not
/// decoupled on a mistuned disk, so λ₁ is not estimated (`job.lyapunov` ignored).
pub fn run_mistuned(job: Job, len: &Lengths, frequencies: [f64; BLADES]) -> Result<Measured> {
    if job.form != Form::Preset || job.forcing != Forcing::Pulses {
        return Err("run_mistuned: preset contact under the pulses only".into());
    }
    let wave = RampedHalfSine::running_wave(1.0, presets::PULSE_RAMP, job.omega(), BLADES, job.nd)?;
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    let d = CyclicChain::<BLADES, _, _>::uniform(lugre(kb - ko)?, wave, params(ko))?
        .with_natural_frequencies(frequencies)?;
    let u = Uniform {
        weights: vec![1.0; d.dim()],
        directions: Vec::new(),
    };
    let job = Job {
        lyapunov: false,
        ..job
    };
    measure(&d, &mut dopri()?, job, len, false, &u)
}

/// The integrator of the explicit forms (tolerances of the study).
fn dopri() -> Result<Dopri5> {
    Ok(Dopri5::new(Tolerances::new(1e-7, 1e-9)?))
}

fn run_with<E: Excitation + Clone>(job: Job, len: &Lengths, wave: E) -> Result<Measured> {
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    match job.form {
        Form::Preset | Form::NoResidual => {
            let (law, k) = if job.form == Form::Preset {
                (lugre(kb - ko)?, ko)
            } else {
                (lugre(kb)?, 0.0)
            };
            let d = CyclicChain::<BLADES, _, _>::uniform(law, wave, params(k))?;
            let l = d.layout();
            // every entry weighted (x, ẋ and the bristle deflection z), as in
            // examples/support/disk.rs
            let u = Uniform {
                weights: vec![1.0; l.dim()],
                directions: uniform_directions(
                    l.dim(),
                    BLADES,
                    |i| l.position(i),
                    |i| l.velocity(i),
                ),
            };
            measure(&d, &mut dopri()?, job, len, false, &u)
        }
        Form::Series => {
            let d = presets::series_lugre_ring(wave, job.node_mass)?;
            // the blades and the nodes shifted together (dofs 2i and 2i + 1):
            // invariant up to O(m_n), see `Uniform`
            let u = Uniform {
                weights: vec![1.0; d.dim()],
                directions: uniform_directions(
                    d.dim(),
                    2 * BLADES,
                    |i| d.position_index(i),
                    |i| d.velocity_index(i),
                ),
            };
            let mut rodas = Rodas5p::new(Tolerances::new(1e-7, 1e-9)?);
            measure(&d, &mut rodas, job, len, false, &u)
        }
        Form::Jenkins => {
            let slider = CoulombStribeck::new(presets::stribeck()?);
            let d = MechanicalSystem::jenkins_ring(BLADES, slider, kb - ko, wave, params(ko))?;
            // q, q̇ and the slider positions s; the modes and padding get weight 0
            let mut weights = vec![0.0; d.dim()];
            for i in 0..BLADES {
                weights[d.position_index(i)] = 1.0;
                weights[d.velocity_index(i)] = 1.0;
                if let Some(s) = d.contact_state_index(i) {
                    weights[s] = 1.0;
                }
            }
            let u = Uniform {
                directions: uniform_directions(
                    d.dim(),
                    BLADES,
                    |i| d.position_index(i),
                    |i| d.velocity_index(i),
                ),
                weights,
            };
            measure(&d, &mut dopri()?, job, len, true, &u)
        }
    }
}

/// Separation weights and the uniform (0-ND) directions of one model's state.
///
/// On a tuned ring the sum `S = Σ x_i` obeys `S″ + 2DS′ + S = Σ F_i` (contact
/// and coupling forces cancel), an exponent `−D` of every orbit; it is
/// projected out so that λ₁ measures the contact dynamics
/// (`LyapunovOptions::project_out`). A relative slider position `s` or bristle
/// deflection `z` does not change under a uniform shift, so the directions
/// have only the blades' `x` and `ẋ`. In form (iv) the nodes (mass `m_n`,
/// no grounding spring) move with the blades: with `P = Σ (q_i + m_n s_i)` the
/// sum of the equations gives `P″ + 2DP′ + P = Σ F_i + m_n Σ (2D s_i′ + s_i)`,
/// so the shift of blades and nodes together is the `−D` mode up to `O(m_n)`.
struct Uniform {
    weights: Vec<f64>,
    directions: Vec<Vec<f64>>,
}

/// The shift and the uniform velocity of the first `bodies` degrees of freedom.
fn uniform_directions(
    dim: usize,
    bodies: usize,
    pos: impl Fn(usize) -> usize,
    vel: impl Fn(usize) -> usize,
) -> Vec<Vec<f64>> {
    let mut x = vec![0.0; dim];
    let mut v = vec![0.0; dim];
    for i in 0..bodies {
        x[pos(i)] = 1.0;
        v[vel(i)] = 1.0;
    }
    vec![x, v]
}

/// The window's dissipation as `len.record_periods` calls of one period each
/// (energies add up, `analysis::dissipation`), started from the states of one
/// run over the window at the period starts: for windows whose kept dense
/// output exceeds the output limit.
fn dissipation_by_period<S: FrictionSystem, I: Integrator<S>>(
    sys: &S,
    integ: &mut I,
    y2: &[f64],
    t2: f64,
    period: f64,
    len: &Lengths,
) -> Result<Dissipation> {
    let k = len.record_periods;
    let starts: Vec<f64> = (0..k).map(|p| t2 + p as f64 * period).collect();
    let run = solve(
        sys,
        integ,
        y2,
        (t2, t2 + k as f64 * period),
        &SolveOptions::new(Output::Grid(starts)),
    )?;
    let mut total: Option<Dissipation> = None;
    for (t, y) in run.iter() {
        let d = dissipation(sys, integ, y, t, period, len.samples_per_period)?;
        total = Some(match total {
            None => d,
            Some(mut a) => {
                a.duration += d.duration;
                for (e, x) in a.energy.iter_mut().zip(&d.energy) {
                    *e += x;
                }
                for (e, x) in a.switch_energy.iter_mut().zip(&d.switch_energy) {
                    *e += x;
                }
                for (m, x) in a.min_rate.iter_mut().zip(&d.min_rate) {
                    *m = m.min(*x);
                }
                a.input_work += d.input_work;
                a.viscous += d.viscous;
                a.stored_change += d.stored_change;
                a
            }
        });
    }
    total.ok_or_else(|| "no recorded period".into())
}

/// The study's run-in from rest: the transient to `t1` (between two pulse
/// edges, examples/support/disk.rs), then the stroboscopic steady-state test
/// (tolerance 1e-4, 2 to `len.steady_periods` periods); returns its result,
/// whose end `(t, y)` starts the measured window.
fn settle<S: FrictionSystem, I: Integrator<S>>(
    sys: &S,
    integ: &mut I,
    job: Job,
    len: &Lengths,
) -> Result<SteadyState> {
    let period = TAU / job.omega();
    let t1 = ((job.transient_scale * len.transient / period).ceil() + 1.0 / 120.0) * period;
    let tr = solve(
        sys,
        integ,
        &vec![0.0; sys.dim()],
        (0.0, t1),
        &SolveOptions::new(Output::Final),
    )?;
    let y1 = tr.last_state().ok_or("empty transient")?.to_vec();
    steady_state(
        sys,
        integ,
        &y1,
        t1,
        &SteadyOptions::new(period)?
            .tolerance(1e-4)?
            .min_periods(2)
            .max_periods(len.steady_periods.max(2)),
    )
    .map_err(Into::into)
}

fn measure<S: FrictionSystem, I: Integrator<S>>(
    sys: &S,
    integ: &mut I,
    job: Job,
    len: &Lengths,
    exact: bool,
    uniform: &Uniform,
) -> Result<Measured> {
    let start = std::time::Instant::now();
    let period = TAU / job.omega();
    let ss = settle(sys, integ, job, len)?;
    let (t2, y2) = (ss.t, ss.y.clone());
    let window = len.record_periods as f64 * period;
    let n = len.record_periods * len.samples_per_period;
    let diss = match dissipation(sys, integ, &y2, t2, window, n + n % 2) {
        // the window's kept dense output over the output limit (form (iv) at
        // resonance: 1.3e8 values for 3 periods): one period per call
        Err(stickslip::Error::TooLarge { .. }) => {
            dissipation_by_period(sys, integ, &y2, t2, period, len)?
        }
        r => r?,
    };
    let grid: Vec<f64> = (0..=n)
        .map(|k| (t2 + window * k as f64 / n as f64).min(t2 + window))
        .collect();
    let nc = sys.contacts();
    let (traj, intervals) = if exact {
        let crit = StickCriterion::new(SLIP_FRACTION, 1.0)?;
        let r = stick_slip_phases(sys, integ, &y2, (t2, t2 + window), crit, Output::Grid(grid))?;
        let iv: Vec<Vec<(f64, f64)>> = r.phases.iter().map(|p| stuck_intervals(p)).collect();
        (r.trajectory, iv)
    } else {
        let traj = solve(
            sys,
            integ,
            &y2,
            (t2, t2 + window),
            &SolveOptions::new(Output::Grid(grid)),
        )?;
        let peak = traj.iter().fold(0.0f64, |m, (_, y)| {
            (0..nc).fold(m, |m, j| m.max(sys.relative_velocity(j, y).abs()))
        });
        let eps = SLIP_FRACTION * peak;
        let iv = (0..nc)
            .map(|j| {
                let g: Vec<(f64, f64)> = traj
                    .iter()
                    .map(|(t, y)| (t, sys.slip_velocity(j, t, y).abs() - eps))
                    .collect();
                below_zero(&g)
            })
            .collect();
        (traj, iv)
    };
    let stick: Vec<f64> = intervals
        .iter()
        .map(|iv| robust_stick_fraction(iv, t2, t2 + window, MIN_STICK * period))
        .collect();
    let mut disp = vec![Vec::with_capacity(n + 1); nc];
    let mut vel = vec![Vec::with_capacity(n + 1); nc];
    for (_, y) in traj.iter() {
        for j in 0..nc {
            disp[j].push(sys.relative_displacement(j, y));
            vel[j].push(sys.relative_velocity(j, y));
        }
    }
    let power = diss.mean_power();
    let harmonics = running_wave_harmonics(&disp, len.record_periods, job.nd)?;
    let cycles = group_cycles(&power, &disp, &vel)
        .iter()
        .max()
        .map_or(0, |m| m + 1);
    let lyapunov = if job.lyapunov && len.lyapunov_periods > 0 {
        let opts =
            LyapunovOptions::new((len.lyapunov_periods + len.lyapunov_transient) as f64 * period)
                .start_time(t2)
                .transient(len.lyapunov_transient as f64 * period)
                .interval(period)
                .separation(super::disk::LYAPUNOV_SEPARATION)
                .weights(uniform.weights.clone())
                .project_out(uniform.directions.clone());
        Some(largest_lyapunov(sys, integ, &y2, &opts)?.exponent)
    } else {
        None
    };
    Ok(Measured {
        job,
        power,
        stick,
        cycles,
        strobe_period: ss.k,
        passive: diss.passive(),
        min_rate: diss.min_rate.iter().fold(f64::INFINITY, |a, &b| a.min(b)),
        lyapunov,
        harmonics,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Harmonics of the space–time DFT in [`Measured::harmonics`].
pub const HARMONICS: usize = 4;

/// Space–time DFT of the contact motion: `u[j]` the relative displacement of
/// contact `j` sampled uniformly over `periods` whole excitation periods (the
/// last sample, which repeats the first period's start, is dropped). Returns
/// for `p = 1…HARMONICS` the amplitude `A_p` of the component
/// `A_p cos(p(ωt + j·2π·ND/N) + φ_p)`: the running wave's own harmonic,
/// which the `nd`-ND excitation drives at `p·ND` nodal diameters (eq. 13:
/// `F_j(t) = f(ωt + jΔφ)`). With the forward transform
/// `X = Σ_j Σ_m u_j(t_m) e^{−i(pωt_m)} e^{−2πi k j/N}`, time bin `p·periods`,
/// space bin `k = p·ND mod N`: `A_p = 2|X|/(M N)` (`M` samples in time).
pub fn running_wave_harmonics(
    u: &[Vec<f64>],
    periods: usize,
    nd: usize,
) -> Result<[f64; HARMONICS]> {
    use rustfft::num_complex::Complex;
    use rustfft::FftPlanner;
    let nc = u.len();
    let m = u.first().map_or(0, |s| s.len().saturating_sub(1));
    if nc == 0 || periods == 0 || m < 2 * HARMONICS * periods + 1 {
        return Err("space–time DFT: too few samples".into());
    }
    let mut planner = FftPlanner::<f64>::new();
    let time = planner.plan_fft_forward(m);
    let space = planner.plan_fft_forward(nc);
    // per contact, the time bins p·periods
    let mut bins = vec![vec![Complex::new(0.0, 0.0); nc]; HARMONICS];
    let mut buf = vec![Complex::new(0.0, 0.0); m];
    for (j, uj) in u.iter().enumerate() {
        if uj.len() != m + 1 {
            return Err("space–time DFT: contacts sampled differently".into());
        }
        for (b, &x) in buf.iter_mut().zip(uj) {
            *b = Complex::new(x, 0.0);
        }
        time.process(&mut buf);
        for (p, row) in bins.iter_mut().enumerate() {
            row[j] = buf[(p + 1) * periods];
        }
    }
    let mut out = [0.0; HARMONICS];
    for (p, row) in bins.iter_mut().enumerate() {
        space.process(row);
        out[p] = 2.0 * row[((p + 1) * nd) % nc].norm() / (m * nc) as f64;
    }
    Ok(out)
}

/// The stuck phases as `(start, end)`.
fn stuck_intervals(phases: &[Phase]) -> Vec<(f64, f64)> {
    phases
        .iter()
        .filter(|p| p.stuck)
        .map(|p| (p.start, p.end))
        .collect()
}

/// Intervals where the sampled function `g` is ≤ 0, ends by linear
/// interpolation between samples.
pub fn below_zero(g: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut open = match g.first() {
        Some(&(t, v)) if v <= 0.0 => Some(t),
        _ => None,
    };
    for w in g.windows(2) {
        let ((ta, a), (tb, b)) = (w[0], w[1]);
        let cross = || ta + (tb - ta) * a / (a - b);
        match (a <= 0.0, b <= 0.0) {
            (false, true) => open = Some(cross()),
            (true, false) => {
                if let Some(s) = open.take() {
                    out.push((s, cross()));
                }
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&(t, _))) = (open, g.last()) {
        out.push((s, t));
    }
    out
}

/// Fraction of `[t0, t1]` covered by stick intervals of at least `min_len`,
/// the window taken as periodic (an interval touching `t1` and one touching
/// `t0` are one interval).
pub fn robust_stick_fraction(iv: &[(f64, f64)], t0: f64, t1: f64, min_len: f64) -> f64 {
    let span = t1 - t0;
    if span <= 0.0 || iv.is_empty() {
        return 0.0;
    }
    let touch = 1e-9 * span.max(1.0);
    let mut iv: Vec<(f64, f64)> = iv.to_vec();
    let first_at_start = iv[0].0 <= t0 + touch;
    let last_at_end = iv[iv.len() - 1].1 >= t1 - touch;
    if iv.len() >= 2 && first_at_start && last_at_end {
        let first = iv.remove(0);
        if let Some(last) = iv.last_mut() {
            last.1 += first.1 - first.0;
        }
    }
    iv.iter()
        .map(|(a, b)| b - a)
        .filter(|&d| d >= min_len)
        // from +0: an empty f64 sum is −0
        .fold(0.0, |a, d| a + d)
        .min(span)
        / span
}

/// `"c > b > d"`: the cases ordered by power, largest first.
pub fn ordering(powers: &[(char, f64)]) -> String {
    let mut p = powers.to_vec();
    p.sort_by(|a, b| b.1.total_cmp(&a.1));
    p.iter()
        .map(|(c, _)| c.to_string())
        .collect::<Vec<_>>()
        .join(" > ")
}

/// One negative dissipation sample of a Jenkins contact ([`diagnose_jenkins`]).
#[derive(Debug, Clone, PartialEq)]
pub struct NegativeSample {
    /// Sample time.
    pub t: f64,
    /// Contact.
    pub contact: usize,
    /// `λ ṡ` at the sample (the dense-output state of the grid).
    pub rate: f64,
    /// Mode of the contact there (`±1` slip, `±½` stick).
    pub mode: f64,
    /// Force `λ`.
    pub force: f64,
    /// Contact velocity `u̇`.
    pub u_dot: f64,
    /// Slip guard `m ṡ` on the sample's (interpolated) state.
    pub guard: f64,
    /// The step of the run containing the sample.
    pub step: (f64, f64),
    /// `m ṡ` on the state integrated from the step's start to the sample time
    /// exactly (modes held, no dense output), at the run's tolerances and at
    /// `rtol 10⁻¹²`.
    pub accurate_guard: [f64; 2],
    /// The contact's last mode switch at or before the sample and its first after.
    pub switches: (Option<f64>, Option<f64>),
    /// Mode switches of the other contacts within one sample spacing: `(t, contact)`.
    pub others: Vec<(f64, usize)>,
}

/// [`diagnose_jenkins`]'s findings.
#[derive(Debug, Clone, PartialEq)]
pub struct JenkinsDiagnosis {
    /// Smallest dissipation sample of the study's `dissipation` call.
    pub min_rate: f64,
    /// Smallest sample of the diagnostic rerun of the window (the same
    /// trajectory if equal to [`Self::min_rate`]).
    pub rerun_min_rate: f64,
    /// Every sample below −10⁻¹².
    pub negatives: Vec<NegativeSample>,
    /// Contacts in slip at the window's start, before and after the
    /// `consistent_modes` of `solve`.
    pub slipping_at_start: (usize, usize),
    /// Mode switches in the window.
    pub switches: usize,
    /// Energy audit of the window: input work − viscous loss − increase of
    /// the mechanical and spring energy, against the contact dissipation of
    /// `dissipation` (slider power between the switches plus the switch
    /// jumps), its switch jumps alone, and the energy of the breakaway jumps
    /// of the rerun (stick → slip switches, `(λ₋² − λ₊²)/(2 k_t)` each).
    pub audit: (f64, f64, f64, f64),
}

/// Repeats the sequence of [`run`] for a Jenkins job (transient, steady-state
/// test, `dissipation` on the study's grid) at tolerances `tol` and examines
/// every dissipation sample below −10⁻¹²: the contact's mode, force, velocity,
/// slip guard on the sample's state and on an accurately integrated state
/// (no interpolation), its mode switches around the sample and the other
/// contacts' switches nearby.
pub fn diagnose_jenkins(job: Job, len: &Lengths, tol: Tolerances) -> Result<JenkinsDiagnosis> {
    if job.form != Form::Jenkins || job.forcing != Forcing::Pulses {
        return Err("diagnose_jenkins: a Jenkins job under the pulses".into());
    }
    let wave = RampedHalfSine::running_wave(1.0, presets::PULSE_RAMP, job.omega(), BLADES, job.nd)?;
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    let slider = CoulombStribeck::new(presets::stribeck()?);
    let d = MechanicalSystem::jenkins_ring(BLADES, slider, kb - ko, wave, params(ko))?;
    let mut integ = Dopri5::new(tol);
    let period = TAU / job.omega();
    let ss = settle(&d, &mut integ, job, len)?;
    let (t2, y2) = (ss.t, ss.y);
    let window = len.record_periods as f64 * period;
    let n = len.record_periods * len.samples_per_period;
    let samples = n + n % 2;
    let diss = dissipation(&d, &mut integ, &y2, t2, window, samples)?;
    let min_rate = diss.min_rate.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    // the grid of `dissipation`
    let h = window / samples as f64;
    let end = t2 + window;
    let grid: Vec<f64> = (0..=samples)
        .map(|k| {
            if k == samples {
                end
            } else {
                (t2 + k as f64 * h).min(end)
            }
        })
        .collect();
    let traj = solve(
        &d,
        &mut integ,
        &y2,
        (t2, end),
        &SolveOptions::new(Output::Grid(grid)).record_mode_switches(),
    )?;
    let steps = solve(
        &d,
        &mut integ,
        &y2,
        (t2, end),
        &SolveOptions::new(Output::Steps),
    )?;
    let mode = |j: usize, y: &[f64]| d.contact_state_index(j).map_or(0.0, |s| y[s + 1]);
    let slipping = |y: &[f64]| (0..BLADES).filter(|&j| mode(j, y).abs() == 1.0).count();
    let mut y2c = y2.clone();
    d.consistent_modes(t2, &mut y2c);
    let slipping_at_start = (slipping(&y2), slipping(&y2c));
    // guard k of the ring is contact k (every contact is a Jenkins contact)
    let switch_times = |j: usize| -> Vec<f64> {
        traj.events
            .iter()
            .filter(|e| e.source == EventSource::Guard(j))
            .map(|e| e.t)
            .collect()
    };
    // `m ṡ` at `t` integrated from step start `(ta, ya)` with the modes held
    let accurate = |ta: f64, ya: &[f64], t: f64, j: usize, tol: Tolerances| -> Result<f64> {
        let mut it = Dopri5::new(tol);
        it.init(&d, ta, ya, t)?;
        let mut guard = 0usize;
        while it.t() < t {
            it.step(&d)?;
            guard += 1;
            if guard > 1_000_000 {
                return Err("diagnose_jenkins: accurate re-integration did not reach t".into());
            }
        }
        Ok(d.guard(j, t, it.state()))
    };
    let mut rerun_min_rate = f64::INFINITY;
    let mut negatives = Vec::new();
    for (t, y) in traj.iter() {
        for j in 0..BLADES {
            let p = d.contact_dissipation(j, t, y);
            rerun_min_rate = rerun_min_rate.min(p);
            if p >= -1e-12 {
                continue;
            }
            let times = steps.times();
            let i = times.partition_point(|&s| s < t).clamp(1, times.len() - 1);
            let (ta, ya) = (times[i - 1], steps.state(i - 1));
            let sw = switch_times(j);
            let others = traj
                .events
                .iter()
                .filter_map(|e| match e.source {
                    EventSource::Guard(k) if k != j && (e.t - t).abs() <= h => Some((e.t, k)),
                    _ => None,
                })
                .collect();
            negatives.push(NegativeSample {
                t,
                contact: j,
                rate: p,
                mode: mode(j, y),
                force: d.contact_force(j, t, y),
                u_dot: d.relative_velocity(j, y),
                guard: d.guard(j, t, y),
                step: (ta, times[i]),
                accurate_guard: [
                    accurate(ta, ya, t, j, tol)?,
                    accurate(ta, ya, t, j, Tolerances::new(1e-12, 1e-14)?)?,
                ],
                switches: (
                    sw.iter().rev().find(|&&s| s <= t).copied(),
                    sw.iter().find(|&&s| s > t).copied(),
                ),
                others,
            });
        }
    }
    let (e0, e1) = (traj.state(0), traj.last_state().ok_or("empty window")?);
    let stored = |y: &[f64]| {
        d.mechanical_energy(y)
            + (0..BLADES)
                .map(|j| {
                    let lam = d.contact_force(j, end, y);
                    lam * lam / (2.0 * (kb - ko))
                })
                .sum::<f64>()
    };
    // breakaway jumps (stick → slip): the spring drops from N f_s to N g(u̇)
    // at once, `(λ₋² − λ₊²)/(2 k_t)` dissipated in no time, which no sample
    // of `λ ṡ` sees
    let mut jumps = 0.0;
    for e in &traj.events {
        if let EventSource::Guard(j) = e.source {
            if mode(j, &e.y).abs() != 1.0 {
                let before = d.contact_force(j, e.t, &e.y);
                let mut y = e.y.clone();
                d.switch_mode(j, e.t, &mut y);
                let after = d.contact_force(j, e.t, &y);
                jumps += (before * before - after * after) / (2.0 * (kb - ko));
            }
        }
    }
    let audit = (
        diss.input_work - diss.viscous - (stored(e1) - stored(e0)),
        diss.energy.iter().sum(),
        diss.switch_energy.iter().sum(),
        jumps,
    );
    Ok(JenkinsDiagnosis {
        min_rate,
        rerun_min_rate,
        negatives,
        slipping_at_start,
        switches: traj
            .events
            .iter()
            .filter(|e| matches!(e.source, EventSource::Guard(_)))
            .count(),
        audit,
    })
}

/// One window of [`energy_audit`]: the energy balance
/// `W_in = W_visc + Σ E_j + ΔE_stored` of the window, each term measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AuditRow {
    /// Relative tolerance of the window's integration (atol = rtol/100).
    pub rtol: f64,
    /// Quadrature panels per excitation period of `dissipation`.
    pub samples_per_period: usize,
    /// Work of the excitation `W_in` (quadrature).
    pub input: f64,
    /// Viscous loss `W_visc` (quadrature).
    pub viscous: f64,
    /// Change of the stored energy `ΔE_stored`, mechanical plus every
    /// contact's (`FrictionSystem::contact_energy`), from the window's first
    /// and last states (no quadrature).
    pub stored_change: f64,
    /// `Σ E_j` of `dissipation` (switch jumps included).
    pub contact: f64,
    /// `W_in − W_visc − ΔE_stored − Σ E_j`.
    pub residual: f64,
    /// Steps of the window's integration.
    pub steps: usize,
    /// Systems without modes: `(Σ E_j, residual)` by composite Simpson on
    /// the grid samples, the quadrature of `dissipation` before issue #15's
    /// audit (panels across the pulse edges); `None` for a hybrid system.
    pub simpson: Option<(f64, f64)>,
    /// Wall time of the window (s).
    pub seconds: f64,
}

/// Energy audit of one job: the study's run-in ([`run`]: transient and
/// steady-state test at the study's tolerances), then the measuring window
/// integrated again from that one state at each `(rtol, samples_per_period)`
/// of `grid`, with `dissipation` and a plain `solve` for the end states.
/// A residual that falls with the panel width at fixed `rtol` is the
/// quadrature's; one that falls with `rtol` at fixed panels, the integration's.
pub fn energy_audit(job: Job, len: &Lengths, grid: &[(f64, usize)]) -> Result<Vec<AuditRow>> {
    if job.forcing != Forcing::Pulses {
        return Err("energy_audit: pulses only".into());
    }
    let wave = RampedHalfSine::running_wave(1.0, presets::PULSE_RAMP, job.omega(), BLADES, job.nd)?;
    let (ko, kb) = (presets::kappa_open(), presets::kappa_bonded());
    let dopri = |tol: Tolerances| -> Result<Dopri5> { Ok(Dopri5::new(tol)) };
    match job.form {
        Form::Preset => {
            let d = CyclicChain::<BLADES, _, _>::uniform(lugre(kb - ko)?, wave, params(ko))?;
            audit_windows(&d, dopri, job, len, grid)
        }
        Form::NoResidual => {
            let d = CyclicChain::<BLADES, _, _>::uniform(lugre(kb)?, wave, params(0.0))?;
            audit_windows(&d, dopri, job, len, grid)
        }
        Form::Jenkins => {
            let slider = CoulombStribeck::new(presets::stribeck()?);
            let d = MechanicalSystem::jenkins_ring(BLADES, slider, kb - ko, wave, params(ko))?;
            audit_windows(&d, dopri, job, len, grid)
        }
        Form::Series => {
            let d = presets::series_lugre_ring(wave, job.node_mass)?;
            audit_windows(&d, |tol| Ok(Rodas5p::new(tol)), job, len, grid)
        }
    }
}

fn audit_windows<S: FrictionSystem, I: Integrator<S>>(
    sys: &S,
    make: impl Fn(Tolerances) -> Result<I>,
    job: Job,
    len: &Lengths,
    grid: &[(f64, usize)],
) -> Result<Vec<AuditRow>> {
    let mut integ = make(Tolerances::new(1e-7, 1e-9)?)?;
    let period = TAU / job.omega();
    let ss = settle(sys, &mut integ, job, len)?;
    let (t2, y2) = (ss.t, ss.y);
    let window = len.record_periods as f64 * period;
    let stored = |y: &[f64]| {
        sys.mechanical_energy(y)
            + (0..sys.contacts())
                .map(|j| sys.contact_energy(j, y))
                .sum::<f64>()
    };
    let mut rows = Vec::with_capacity(grid.len());
    for &(rtol, spp) in grid {
        let start = std::time::Instant::now();
        let tol = Tolerances::new(rtol, 1e-2 * rtol)?;
        let n = len.record_periods * spp;
        let diss = dissipation(sys, &mut make(tol)?, &y2, t2, window, n + n % 2)?;
        let traj = solve(
            sys,
            &mut make(tol)?,
            &y2,
            (t2, t2 + window),
            &SolveOptions::new(Output::Steps),
        )?;
        let (e0, e1) = (traj.state(0), traj.last_state().ok_or("empty window")?);
        let stored_change = stored(e1) - stored(e0);
        let contact: f64 = diss.energy.iter().sum();
        let simpson = if sys.guards() == 0 {
            let samples = n + n % 2;
            let h = window / samples as f64;
            let grid: Vec<f64> = (0..=samples)
                .map(|k| {
                    if k == samples {
                        t2 + window
                    } else {
                        t2 + k as f64 * h
                    }
                })
                .collect();
            let tr = solve(
                sys,
                &mut make(tol)?,
                &y2,
                (t2, t2 + window),
                &SolveOptions::new(Output::Grid(grid)),
            )?;
            let (mut e, mut w) = (0.0, 0.0);
            for (k, (t, y)) in tr.iter().enumerate() {
                let wk = if k == 0 || k == samples {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                } * h
                    / 3.0;
                e += wk
                    * (0..sys.contacts())
                        .map(|j| sys.contact_dissipation(j, t, y))
                        .sum::<f64>();
                w += wk * (sys.input_power(t, y) - sys.viscous_power(y));
            }
            Some((e, w - stored_change - e))
        } else {
            None
        };
        rows.push(AuditRow {
            rtol,
            samples_per_period: spp,
            input: diss.input_work,
            viscous: diss.viscous,
            stored_change,
            contact,
            residual: diss.input_work - diss.viscous - stored_change - contact,
            steps: traj.times().len() - 1,
            simpson,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifted_copies_get_the_same_fraction() {
        // one stick interval of 0.3 per period 1, seen from two shifted windows
        let a = [(0.2, 0.5), (1.2, 1.5)];
        let b = [(0.0, 0.05), (0.75, 1.05), (1.75, 2.0)]; // the same, shifted by 0.55
        let fa = robust_stick_fraction(&a, 0.0, 2.0, 0.1);
        let fb = robust_stick_fraction(&b, 0.0, 2.0, 0.1);
        assert!(
            (fa - 0.3).abs() < 1e-12 && (fb - 0.3).abs() < 1e-12,
            "{fa} {fb}"
        );
        // short visits are dropped
        assert_eq!(robust_stick_fraction(&[(0.5, 0.55)], 0.0, 2.0, 0.1), 0.0);
        let g = [(0.0, 1.0), (1.0, -1.0), (2.0, -1.0), (3.0, 1.0)];
        assert_eq!(below_zero(&g), vec![(0.5, 2.5)]);
        assert_eq!(ordering(&[('b', 1.0), ('c', 3.0), ('d', 2.0)]), "c > d > b");
    }

    /// Oracle: a synthetic running wave with known harmonics
    /// `u_j = Σ_p A_p cos(p(ωt + jΔφ) + φ_p)` plus a standing-wave part that
    /// must not leak into the `(pω, p·ND)` bins.
    #[test]
    fn space_time_dft_recovers_a_running_wave() {
        let (nc, nd, periods, spp) = (30, 2, 3, 64);
        let amp = [1.5, 0.3, 0.05, 0.01];
        let phase = [0.3, -1.0, 2.0, 0.7];
        let dphi = TAU * nd as f64 / nc as f64;
        let n = periods * spp;
        let u: Vec<Vec<f64>> = (0..nc)
            .map(|j| {
                (0..=n)
                    .map(|k| {
                        let th = TAU * k as f64 / spp as f64; // ωt
                        let wave: f64 = (0..4)
                            .map(|p| {
                                let q = (p + 1) as f64;
                                amp[p] * (q * (th + j as f64 * dphi) + phase[p]).cos()
                            })
                            .sum();
                        // a 2ω standing wave of 5 ND and a mean: other bins
                        wave + 0.7 * (2.0 * th).cos() * (5.0 * dphi * j as f64).cos() + 0.2
                    })
                    .collect()
            })
            .collect();
        let a = running_wave_harmonics(&u, periods, nd).unwrap();
        for p in 0..4 {
            assert!(
                (a[p] - amp[p]).abs() < 1e-12,
                "p = {}: {} vs {}",
                p + 1,
                a[p],
                amp[p]
            );
        }
    }
}

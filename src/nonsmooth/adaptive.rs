//! Adaptive step size for the Moreau–Jean scheme by step doubling.
//!
//! # Estimate and controller
//!
//! From the accepted state at `t`, one step of `h` gives `x_h`, two steps of
//! `h/2` give `x_{h/2}` (`x = (q, v)`). The scheme is of order 1, so
//! `x_{h/2} − x_h` estimates the local error of `x_{h/2}` up to a factor 1
//! (Richardson: `e_{h/2} ≈ (x_{h/2} − x_h)/(2^p − 1)`, `p = 1`; Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, sec. II.4):
//!
//! ```text
//! (MJ-10)  err = max_i max(|q_{h/2,i} − q_{h,i}|, |v_{h/2,i} − v_{h,i}|) / tol
//! ```
//!
//! The step `h` takes the levels `h_max / 2^k`, `k = 0 … K` (each level's
//! `W` factored once). `err > 1`: the step is rejected and retried at
//! `k + 1` (at the finest level `K` it is accepted and counted as forced).
//! `err ≤ 1`: `x_{h/2}` is accepted (no extrapolation: the error expansion
//! does not hold across a stick/slip switch); the level is coarsened by one if
//! `err ≤ ¼` — where the solution is smooth the local error is `O(h²)`, so
//! doubling `h` multiplies it by about 4.
//!
//! *Events*: the estimate (MJ-10) does not see where inside a step a contact
//! switched (at a breakaway both solutions may switch in the same step and
//! agree), and the switch time is only known to the step. A step in which any
//! contact changes mode is therefore rejected and retried at the next level
//! until it is `h_min` long — the switch is located by halving, like an
//! event by bisection — and the controller does not coarsen while it
//! refines. *Event-aware restart*: after the accepted step of the switch the
//! controller is reset to the level it used before it began refining,
//! instead of coarsening one level per step from `h_min`.
//!
//! The output records every accepted step with the step used; a stick switch
//! is reported at the end of the half-step (of `h_min`) in which the mode
//! changed, so within `h_min/2` of the discrete switch.

use nalgebra::DVector;

use super::moreau::{StepState, StepWork};
use super::relay::STICK;
use super::{EnergyAudit, MoreauJean, MoreauJeanSettings, SetValuedLaw};
use crate::error::{positive, Error, Result};
use crate::excitation::Excitation;
use crate::system::MechanicalSystem;

/// Largest number of stored doubles of an adaptive run.
const MAX_STORED: usize = 1 << 28;

/// Named parameters of the adaptive Moreau–Jean run.
///
/// ```
/// use stickslip::nonsmooth::AdaptiveSettings;
/// let a = AdaptiveSettings::new(1e-6)?.max_halvings(16)?;
/// assert_eq!(a.halvings(), 16);
/// assert!(AdaptiveSettings::new(-1.0).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    tol: f64,
    halvings: usize,
    max_attempts: usize,
}

impl AdaptiveSettings {
    /// Absolute tolerance of (MJ-10) on positions and velocities; at most 12
    /// halvings of `h_max`, at most 10⁷ attempted steps.
    pub fn new(tol: f64) -> Result<Self> {
        positive("tol", tol)?;
        Ok(Self {
            tol,
            halvings: 12,
            max_attempts: 10_000_000,
        })
    }
    /// Finest level `K`: `h_min = h_max / 2^K`, `1 ≤ K ≤ 40`.
    pub fn max_halvings(self, k: usize) -> Result<Self> {
        if !(1..=40).contains(&k) {
            return Err(Error::InvalidParameter {
                name: "max_halvings",
                value: k as f64,
                reason: "between 1 and 40 halvings of h_max",
            });
        }
        Ok(Self {
            halvings: k,
            ..self
        })
    }
    /// Cap on attempted (accepted and rejected) steps.
    pub fn max_attempts(self, n: usize) -> Self {
        Self {
            max_attempts: n.max(1),
            ..self
        }
    }
    /// `K`.
    pub fn halvings(&self) -> usize {
        self.halvings
    }
}

/// The result of [`run_adaptive`]: accepted steps, the step used for each,
/// stick flags and switches, the energy audit and work counters.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRun {
    n: usize,
    m: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    stuck: Vec<bool>,
    step: Vec<f64>,
    stuck0: Vec<bool>,
    switches: Vec<Vec<(f64, bool)>>,
    stick_time: Vec<f64>,
    audit: EnergyAudit,
    accepted: usize,
    rejected: usize,
    forced: usize,
    one_step_solves: usize,
    max_residual: f64,
}

impl AdaptiveRun {
    /// Number of samples (accepted steps + 1).
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Positions at sample `k`.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }
    /// Velocities at sample `k`.
    pub fn v(&self, k: usize) -> &[f64] {
        &self.v[k * self.n..(k + 1) * self.n]
    }
    /// Whether contact `j` sticks at sample `k`.
    pub fn stuck(&self, k: usize, j: usize) -> bool {
        self.stuck[k * self.m + j]
    }
    /// The step `h` that led to sample `k` (0 at sample 0).
    pub fn step(&self, k: usize) -> f64 {
        self.step[k]
    }
    /// Whether contact `j` sticks at the start.
    pub fn stuck_at_start(&self, j: usize) -> bool {
        self.stuck0[j]
    }
    /// Stick switches of contact `j`, `(t, entered stick)`, `t` the end of
    /// the half-step in which the mode changed.
    pub fn switches(&self, j: usize) -> &[(f64, bool)] {
        &self.switches[j]
    }
    /// Total stick time of contact `j`.
    pub fn stick_time(&self, j: usize) -> f64 {
        self.stick_time[j]
    }
    /// The energy audit of the accepted (half-)steps.
    pub fn audit(&self) -> &EnergyAudit {
        &self.audit
    }
    /// Accepted steps.
    pub fn accepted(&self) -> usize {
        self.accepted
    }
    /// Rejected steps.
    pub fn rejected(&self) -> usize {
        self.rejected
    }
    /// Steps accepted at the finest level with `err > 1`.
    pub fn forced(&self) -> usize {
        self.forced
    }
    /// Largest one-step residual (MJ-7) of the accepted half steps.
    pub fn max_residual(&self) -> f64 {
        self.max_residual
    }
    /// One-step problems solved (3 per attempted step: one of `h`, two of `h/2`).
    pub fn one_step_solves(&self) -> usize {
        self.one_step_solves
    }
}

/// Integrates from `(q0, v0)` over `span` with the step chosen by step
/// doubling (module docs, MJ-10): `settings.h()` is `h_max`, its θ, one-step
/// tolerance and caps apply at every level. The last steps are shortened to
/// end within `h_min/2` of `span.1`.
///
/// Errors: those of [`MoreauJean::new`] at any level, a failing step (one-step
/// problem, non-finite state), more than `max_attempts` attempts, too many
/// stored samples.
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::nonsmooth::{run_adaptive, AdaptiveSettings, MoreauJeanSettings};
/// use stickslip::system::{Contact, Matrices, MechanicalSystem};
/// let law = CoulombStribeck::new(Stribeck::coulomb(0.1)?);
/// let sys = MechanicalSystem::new(Matrices::diagonal(&[1.0], &[0.0], &[1.0])?,
///     vec![Contact::grounded(0, 1.0, law)?], Zero)?;
/// let run = run_adaptive(&sys, MoreauJeanSettings::new(0.1)?, AdaptiveSettings::new(1e-6)?,
///                        &[1.05], &[0.0], (0.0, 20.0))?;
/// let last = run.len() - 1;
/// assert!((run.q(last)[0] + 0.05).abs() < 1e-3 && run.stuck(last, 0));
/// # Ok::<(), stickslip::Error>(())
/// ```
pub fn run_adaptive<'s, L: SetValuedLaw, E: Excitation>(
    sys: &'s MechanicalSystem<L, E>,
    settings: MoreauJeanSettings,
    adaptive: AdaptiveSettings,
    q0: &[f64],
    v0: &[f64],
    span: (f64, f64),
) -> Result<AdaptiveRun> {
    let (n, m) = (sys.dofs(), sys.contact_elements().len());
    for (what, x) in [("initial positions", q0), ("initial velocities", v0)] {
        if x.len() != n {
            return Err(Error::DimensionMismatch {
                what,
                expected: n,
                found: x.len(),
            });
        }
        if let Some(v) = x.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: what,
                value: *v,
                reason: "every component must be finite",
            });
        }
    }
    let (t0, t1) = span;
    let h_max = settings.h();
    let kmax = adaptive.halvings;
    let h_min = h_max / f64::powi(2.0, kmax as i32);
    if !t0.is_finite() || !t1.is_finite() || t1 - t0 < h_min {
        return Err(Error::InvalidParameter {
            name: "t_end",
            value: t1,
            reason: "the span must be finite and at least h_min long",
        });
    }
    // levels 0..=K+1 (the half step of the finest level), built on demand
    let mut levels: Vec<Option<MoreauJean<'s, L, E>>> = (0..=kmax + 1).map(|_| None).collect();
    let level = |k: usize, levels: &mut Vec<Option<MoreauJean<'s, L, E>>>| -> Result<()> {
        if levels[k].is_none() {
            let h = h_max / f64::powi(2.0, k as i32);
            let s = settings.with_h(h)?;
            levels[k] = Some(MoreauJean::new(sys, s)?);
        }
        Ok(())
    };
    level(0, &mut levels)?;
    let mut st = levels[0]
        .as_ref()
        .map(|mj| mj.initial_state(q0, v0))
        .ok_or(Error::NonFinite { t: t0 })?;
    let mut work = StepWork::new(n, m);
    let mut big = st.clone();
    let mut fine = st.clone();
    let mut mid_mode = vec![STICK; m];
    let mut scratch = vec![0.0; m];
    let mut contact = vec![0.0; m];
    let mut run = AdaptiveRun {
        n,
        m,
        t: vec![t0],
        q: q0.to_vec(),
        v: v0.to_vec(),
        stuck: st.mode.iter().map(|&x| x == STICK).collect(),
        step: vec![0.0],
        stuck0: st.mode.iter().map(|&x| x == STICK).collect(),
        switches: vec![Vec::new(); m],
        stick_time: vec![0.0; m],
        audit: EnergyAudit {
            contact: vec![0.0; m],
            initial: energy(sys, &st),
            ..EnergyAudit::default()
        },
        accepted: 0,
        rejected: 0,
        forced: 0,
        one_step_solves: 0,
        max_residual: 0.0,
    };
    let mut t = t0;
    let mut k = 0usize;
    // the level before the controller began refining for a switch
    let mut calm = 0usize;
    let mut refining = false;
    let mut attempts = 0usize;
    while t1 - t > 0.5 * h_min {
        attempts += 1;
        if attempts > adaptive.max_attempts {
            return Err(Error::TooManySteps {
                t,
                max: adaptive.max_attempts,
            });
        }
        // fit the last step into the span
        while k < kmax && t + h_max / f64::powi(2.0, k as i32) > t1 + 0.5 * h_min {
            k += 1;
        }
        let h = h_max / f64::powi(2.0, k as i32);
        level(k, &mut levels)?;
        level(k + 1, &mut levels)?;
        big.copy_from(&st);
        fine.copy_from(&st);
        scratch.fill(0.0);
        let coarse = levels[k].as_mut().ok_or(Error::NonFinite { t })?;
        coarse.advance(&mut work, t, &mut big, &mut scratch)?;
        contact.fill(0.0);
        let half = levels[k + 1].as_mut().ok_or(Error::NonFinite { t })?;
        let (r1, e1) = half.advance(&mut work, t, &mut fine, &mut contact)?;
        mid_mode.copy_from_slice(&fine.mode);
        let (r2, e2) = half.advance(&mut work, t + 0.5 * h, &mut fine, &mut contact)?;
        run.max_residual = run.max_residual.max(r1.residual).max(r2.residual);
        run.one_step_solves += 3;
        let err = (0..n)
            .map(|i| {
                (fine.q[i] - big.q[i])
                    .abs()
                    .max((fine.v[i] - big.v[i]).abs())
            })
            .fold(0.0, f64::max)
            / adaptive.tol;
        if !err.is_finite() {
            return Err(Error::NonFinite { t });
        }
        // a switch inside the step: located by halving down to h_min
        let switch_inside = (0..m).any(|j| {
            let s0 = st.mode[j] == STICK;
            s0 != (mid_mode[j] == STICK) || s0 != (fine.mode[j] == STICK)
        });
        if (err > 1.0 || switch_inside) && k < kmax {
            if !refining {
                calm = k;
                refining = true;
            }
            k += 1;
            run.rejected += 1;
            continue;
        }
        if err > 1.0 {
            run.forced += 1;
        }
        // accept the two half steps
        let mut switched = false;
        for j in 0..m {
            let s0 = st.mode[j] == STICK;
            let s1 = mid_mode[j] == STICK;
            let s2 = fine.mode[j] == STICK;
            if s1 != s0 {
                run.switches[j].push((t + 0.5 * h, s1));
                switched = true;
            }
            if s2 != s1 {
                run.switches[j].push((t + h, s2));
                switched = true;
            }
            run.stick_time[j] += 0.5 * h * (f64::from(u8::from(s1)) + f64::from(u8::from(s2)));
            run.audit.contact[j] += contact[j];
        }
        run.audit.input_work += e1.input + e2.input;
        run.audit.viscous += e1.viscous + e2.viscous;
        run.audit.surface_work += e1.surface + e2.surface;
        std::mem::swap(&mut st, &mut fine);
        t += h;
        run.accepted += 1;
        if (run.t.len() + 1).saturating_mul(2 * n + m + 2) > MAX_STORED {
            return Err(Error::Unsupported {
                what: "an adaptive run with this many stored samples",
                reason: "more than 2^28 stored numbers",
            });
        }
        run.t.push(t);
        run.q.extend_from_slice(st.q.as_slice());
        run.v.extend_from_slice(st.v.as_slice());
        run.stuck.extend(st.mode.iter().map(|&x| x == STICK));
        run.step.push(h);
        if switched {
            // event-aware restart
            if refining {
                k = calm.min(k);
                refining = false;
            }
        } else if err <= 0.25 && k > 0 && !refining {
            k -= 1;
        }
    }
    run.audit.final_energy = energy(sys, &st);
    Ok(run)
}

/// `½ vᵀ M v + ½ qᵀ K q`.
fn energy<L: SetValuedLaw, E: Excitation>(sys: &MechanicalSystem<L, E>, st: &StepState) -> f64 {
    let mv: DVector<f64> = sys.mass() * &st.v;
    let kq: DVector<f64> = sys.stiffness() * &st.q;
    0.5 * st.v.dot(&mv) + 0.5 * st.q.dot(&kq)
}

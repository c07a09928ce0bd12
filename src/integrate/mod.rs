//! Time integration: the step-wise [`Integrator`] trait, its integrators, event
//! location and the [`solve`] convenience.
//!
//! * [`Rk4`] — classic fixed-step Runge–Kutta of order 4, cubic Hermite dense output;
//! * [`Dopri5`] — adaptive Dormand–Prince 5(4) with error control and the
//!   4th-order continuous extension of Hairer, Nørsett & Wanner;
//! * [`Rodas4`] — implicit, L-stable Rosenbrock method of order 4(3) for stiff
//!   problems (LuGre with large bristle stiffness), using the analytic Jacobian
//!   of [`OdeJacobian`](crate::system::OdeJacobian);
//! * [`Rodas5p`] — L-stable Rosenbrock method of order 5(4) (Steinebach 2023)
//!   for tight tolerances;
//! * [`Ros34pw2`] — L-stable Rosenbrock-W method of order 3(2) (Rang &
//!   Angermann 2005) that reuses one Jacobian and factorisation over many steps;
//! * [`MultirateRodas4`] — multirate RODAS4 for chains ([`OdeWindow`](crate::system::OdeWindow),
//!   Savcenco, Hundsdorfer & Verwer 2007): a long global step, local substeps
//!   for the windows of cells in a fast phase or at a pulse edge.
//!
//! Every integrator steps exactly onto the kinks of the excitation
//! ([`OdeSystem::next_kink`]) and onto the stop time. Events (zero crossings of
//! contact relative velocities, user functions) and the mode guards of a hybrid
//! system ([`OdeSystem::guards`]: stick and slip of the switch model) are
//! located by a bracketing root finder on the dense output in [`solve`]; after
//! a terminal event or a mode switch the integrator sits exactly at the event
//! time.
//!
//! ```
//! use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
//! use stickslip::system::OdeSystem;
//!
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn dim(&self) -> usize { 1 }
//!     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = -y[0]; }
//! }
//! let mut dopri = Dopri5::new(Tolerances::new(1e-10, 1e-12)?);
//! let opts = SolveOptions::new(Output::Grid(vec![0.5, 1.0]));
//! let traj = solve(&Decay, &mut dopri, &[1.0], (0.0, 1.0), &opts)?;
//! assert!((traj.state(1)[0] - (-1.0f64).exp()).abs() < 1e-9);
//! # Ok::<(), stickslip::Error>(())
//! ```

mod block_lu;
mod condensed;
mod dopri5;
mod driver;
pub(crate) mod linalg;
mod multirate;
mod rk4;
mod rodas5p;
pub(crate) mod rosenbrock;
mod rosenbrock_w;

pub(crate) use block_lu::InterleavedSolve;
pub use block_lu::{BlockTridiagonalLu, GROWTH_LIMIT};
pub use dopri5::{Dopri5, DEFAULT_STIFF_LIMIT};
pub(crate) use driver::locate;
pub use driver::{
    solve, solve_more, Direction, Event, EventRecord, EventSource, Failure, Output, SolveOptions,
    Trajectory, DEFAULT_MAX_OUTPUT, DEFAULT_MAX_STEPS,
};
pub use multirate::{
    MultirateOptions, MultirateRodas4, MultirateStats, DEFAULT_MAX_MULTIRATE_STEPS,
};
pub use rk4::Rk4;
pub use rodas5p::{Rodas5p, Rodas5pTableau};
pub use rosenbrock::{
    LinearSolver, Rodas4, Rodas4Tableau, Rosenbrock, RosenbrockMethod, StepController, Tableau,
};
pub use rosenbrock_w::{JacobianReuse, Ros34pw2, Ros34pw2Tableau};

use crate::error::{positive, Error, Result};
use crate::system::OdeSystem;

/// Relative and absolute error tolerances of adaptive integrators.
///
/// The local error of component `i` is weighted by `atol + rtol · |y_i|`.
/// A relative tolerance below [`Tolerances::MIN_RTOL`] (`100 ε ≈ 2.2·10⁻¹⁴`)
/// asks for more digits than a double carries: the step size would shrink to
/// round-off and the run would never end, so it is rejected (SciPy clamps it
/// with a warning; a library cannot warn, and silently clamping hides the
/// mistake).
///
/// ```
/// use stickslip::integrate::Tolerances;
/// assert!(Tolerances::new(1e-6, 1e-9).is_ok());
/// assert!(Tolerances::new(0.0, 1e-9).is_err());
/// assert!(Tolerances::new(1e-30, 1e-30).is_err()); // below 100 ε
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

impl Tolerances {
    /// Smallest accepted relative tolerance, `100 ε`.
    pub const MIN_RTOL: f64 = 100.0 * f64::EPSILON;

    /// Validated tolerances: both finite and positive,
    /// [`Self::MIN_RTOL`]` ≤ rtol < 1`.
    pub fn new(rtol: f64, atol: f64) -> Result<Self> {
        positive("rtol", rtol)?;
        positive("atol", atol)?;
        if rtol < Self::MIN_RTOL {
            return Err(Error::InvalidParameter {
                name: "rtol",
                value: rtol,
                reason: "below 100 ε ≈ 2.2e-14: more digits than f64 carries, the step size \
                         would shrink to round-off (use rtol ≥ Tolerances::MIN_RTOL)",
            });
        }
        if rtol >= 1.0 {
            return Err(Error::InvalidParameter {
                name: "rtol",
                value: rtol,
                reason: "a relative tolerance of 1 or more controls nothing",
            });
        }
        Ok(Self { rtol, atol })
    }
}

/// Work counters of an integrator.
///
/// ```
/// use stickslip::integrate::Stats;
/// let s = Stats::default();
/// assert_eq!(s.accepted + s.rejected, 0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error test or failed linear solve).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Jacobian evaluations.
    pub jacobian_evals: usize,
    /// LU factorisations.
    pub lu_factorisations: usize,
}

/// The state of a step-wise integrator, independent of the system it integrates:
/// time, state, dense output over the last step, work counters.
///
/// ```
/// use stickslip::integrate::{Integrator, Rk4, Stepper};
/// use stickslip::system::OdeSystem;
/// struct Drift;
/// impl OdeSystem for Drift {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 1.0; }
/// }
/// let mut rk4 = Rk4::new(0.25)?;
/// rk4.init(&Drift, 0.0, &[0.0], 1.0)?;
/// rk4.step(&Drift)?;
/// let mut mid = [0.0];
/// rk4.interpolate(0.1, &mut mid)?;
/// assert!((mid[0] - 0.1).abs() < 1e-14);
/// assert_eq!((rk4.t_prev(), rk4.t()), (0.0, 0.25));
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait Stepper {
    /// Current time.
    fn t(&self) -> f64;
    /// Start of the last step.
    fn t_prev(&self) -> f64;
    /// The stop time.
    fn t_stop(&self) -> f64;
    /// Current state.
    fn state(&self) -> &[f64];
    /// Dense output at `t ∈ [t_prev, t]` into `out`. Errors before
    /// [`Integrator::init`] ([`Error::NotInitialised`]), for a buffer of the
    /// wrong length and for `t` outside the last step.
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<()>;
    /// Work counters.
    fn stats(&self) -> Stats;
    /// Moves the stop time to `t_stop > t` (to continue after reaching it).
    ///
    /// ```
    /// use stickslip::integrate::{Integrator, Rk4, Stepper};
    /// # use stickslip::system::OdeSystem;
    /// # struct Drift;
    /// # impl OdeSystem for Drift {
    /// #     fn dim(&self) -> usize { 1 }
    /// #     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 1.0; }
    /// # }
    /// let mut rk4 = Rk4::new(0.5)?;
    /// rk4.init(&Drift, 0.0, &[0.0], 1.0)?;
    /// rk4.set_stop_time(2.0)?; // no need to name the system
    /// assert_eq!(rk4.t_stop(), 2.0);
    /// assert!(rk4.set_stop_time(-1.0).is_err());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn set_stop_time(&mut self, t_stop: f64) -> Result<()>;
}

/// A step-wise integrator of an [`OdeSystem`] `S`.
///
/// The system is passed into every call rather than stored, so one integrator
/// can be reused across systems of the same size. After [`Self::step`] the
/// integrator sits at [`Stepper::t`] with state [`Stepper::state`], and dense
/// output ([`Stepper::interpolate`]) covers the last step `[t_prev, t]`.
///
/// ```
/// use stickslip::integrate::{Integrator, Rk4, Stepper};
/// use stickslip::system::OdeSystem;
/// struct Drift;
/// impl OdeSystem for Drift {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 1.0; }
/// }
/// let mut rk4 = Rk4::new(0.25)?;
/// rk4.init(&Drift, 0.0, &[0.0], 1.0)?;
/// while rk4.t() < 1.0 {
///     rk4.step(&Drift)?;
/// }
/// assert!((rk4.state()[0] - 1.0).abs() < 1e-14);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait Integrator<S: OdeSystem + ?Sized>: Stepper {
    /// Starts at `(t0, y0)`, to stop at `t_stop > t0`. For a hybrid system
    /// (switch model) the mode entries of `y0` must be consistent: call
    /// [`OdeSystem::consistent_modes`] first, as [`solve`] does.
    fn init(&mut self, sys: &S, t0: f64, y0: &[f64], t_stop: f64) -> Result<()>;

    /// Takes one accepted step (retrying rejected ones internally), never past
    /// the stop time or the next kink of the system.
    ///
    /// Errors: [`Error::NotInitialised`] before [`Self::init`], and
    /// [`Error::DimensionMismatch`] for a system of another dimension than the
    /// one the integrator was started on.
    fn step(&mut self, sys: &S) -> Result<()>;

    /// Replaces the last step by one from `t_prev` to `t_end > t_prev`, without
    /// error control, e.g. to stop exactly on an event or a discontinuity.
    /// `t_end` may lie at most a few ulps beyond the end of the replaced step
    /// (dense output does not extrapolate): a later `t_end` is an
    /// [`Error::OutsideStep`].
    fn retake(&mut self, sys: &S, t_end: f64) -> Result<()>;

    /// Replaces the state at the current time by `y` (a mode switch of a
    /// hybrid system, an impulse); the next step restarts from it. Dense output
    /// of the last step is unchanged.
    fn jump(&mut self, sys: &S, y: &[f64]) -> Result<()>;
}

impl Tolerances {
    /// Checks tolerances built with the public fields (not through [`Self::new`]).
    pub(crate) fn check(&self) -> Result<()> {
        Self::new(self.rtol, self.atol).map(|_| ())
    }
}

/// Checks `y0` length and time span; shared by every integrator's `init`.
pub(crate) fn check_start(dim: usize, t0: f64, y0: &[f64], t_stop: f64) -> Result<()> {
    if y0.len() != dim {
        return Err(Error::DimensionMismatch {
            what: "initial state",
            expected: dim,
            found: y0.len(),
        });
    }
    if !t0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "t0",
            value: t0,
            reason: "must be finite",
        });
    }
    check_stop(t0, t_stop)?;
    if let Some(i) = y0.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "initial state",
            value: y0[i],
            reason: "every component must be finite",
        });
    }
    Ok(())
}

/// Checks that the stop time lies after `t`.
pub(crate) fn check_stop(t: f64, t_stop: f64) -> Result<()> {
    if !t_stop.is_finite() || t_stop <= t {
        return Err(Error::InvalidParameter {
            name: "t_stop",
            value: t_stop,
            reason: "the time span must run forwards (t_stop > t)",
        });
    }
    Ok(())
}

/// The new stop time of a started integrator at time `t`
/// (`Stepper::set_stop_time` of every integrator).
pub(crate) fn new_stop_time(ready: bool, t: f64, t_stop: f64) -> Result<f64> {
    if !ready {
        return Err(Error::NotInitialised {
            what: "set_stop_time",
        });
    }
    check_stop(t, t_stop)?;
    Ok(t_stop)
}

/// Checks `t ∈ [t_prev, t_now]` for dense output.
pub(crate) fn check_dense(
    t: f64,
    t_prev: f64,
    t_now: f64,
    out_len: usize,
    dim: usize,
) -> Result<()> {
    if out_len != dim {
        return Err(Error::DimensionMismatch {
            what: "dense output buffer",
            expected: dim,
            found: out_len,
        });
    }
    let slack = 1e-12 * (1.0 + t_now.abs());
    if !(t >= t_prev - slack && t <= t_now + slack) {
        return Err(Error::OutsideStep { t, t_prev, t_now });
    }
    Ok(())
}

/// Checks that an integrator has been started (`ready`) on a system of the
/// dimension `sys_dim` it is now given (`state_len` entries in its state).
pub(crate) fn check_system(
    what: &'static str,
    ready: bool,
    state_len: usize,
    sys_dim: usize,
) -> Result<()> {
    if !ready {
        return Err(Error::NotInitialised { what });
    }
    if state_len != sys_dim {
        return Err(Error::DimensionMismatch {
            what: "system dimension (the integrator was started on another system)",
            expected: state_len,
            found: sys_dim,
        });
    }
    Ok(())
}

/// Checks the end of a retaken step: after the last step's start, finite, and
/// at most a few ulps beyond the end of the replaced step.
pub(crate) fn check_retake(t_end: f64, t_prev: f64, t_now: f64) -> Result<()> {
    let slack = 64.0 * f64::EPSILON * t_now.abs().max(1.0);
    if t_end > t_prev && t_end.is_finite() && t_end <= t_now + slack {
        Ok(())
    } else {
        Err(Error::OutsideStep {
            t: t_end,
            t_prev,
            t_now,
        })
    }
}

/// Whether `t` is within a few ulps of the stop time (a step there would be
/// below the resolution of `t`: the integrator just moves onto the stop time).
#[inline]
pub(crate) fn at_stop(t: f64, t_stop: f64) -> bool {
    t_stop - t <= 64.0 * f64::EPSILON * t.abs().max(1.0)
}

/// Step end: never past the stop time or the next kink after `t`. Snaps onto
/// them when the step would end just short of them.
#[inline]
pub(crate) fn clamp_step(t: f64, h: f64, t_stop: f64, next_kink: Option<f64>) -> f64 {
    let mut t_end = t_stop;
    if let Some(k) = next_kink {
        if k > t && k < t_end {
            t_end = k;
        }
    }
    let h_max = t_end - t;
    // avoid a sliver step after this one
    if h >= h_max || h > 0.99 * h_max {
        h_max
    } else if h > 0.5 * h_max {
        0.5 * h_max
    } else {
        h
    }
}

/// Cached next kink of the system; recomputed once `t` has reached it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct KinkCache {
    next: Option<f64>,
    valid_from: f64,
    valid: bool,
}

impl KinkCache {
    pub(crate) fn get<S: OdeSystem + ?Sized>(&mut self, sys: &S, t: f64) -> Option<f64> {
        // kinks closer than a few ulps to t (coincident pulse edges of
        // different blades, rounded apart; a stop time that falls on a pulse
        // edge, the step snapped onto the stop time and the rounded edge an ulp
        // after it) count as passed: also a cached one, else the next step is
        // that ulp long (StepSizeTooSmall)
        let tiny = 64.0 * f64::EPSILON * t.abs().max(1.0);
        let stale = !self.valid || t < self.valid_from || self.next.is_some_and(|k| k - t <= tiny);
        if stale {
            let mut from = t;
            self.next = loop {
                match sys.next_kink(from) {
                    Some(k) if k - t <= tiny => from = k,
                    other => break other,
                }
            };
            self.valid_from = t;
            self.valid = true;
        }
        self.next
    }
    pub(crate) fn reset(&mut self) {
        self.valid = false;
    }
}

/// Weighted RMS norm of an error vector.
#[inline]
pub(crate) fn error_norm(err: &[f64], y0: &[f64], y1: &[f64], tol: &Tolerances) -> f64 {
    let mut sum = 0.0;
    for ((e, a), b) in err.iter().zip(y0).zip(y1) {
        let w = tol.atol + tol.rtol * a.abs().max(b.abs());
        let r = e / w;
        sum += r * r;
    }
    (sum / err.len().max(1) as f64).sqrt()
}

/// Hairer's starting step size for a method of order `order`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn initial_step<S: OdeSystem + ?Sized>(
    sys: &S,
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    span: f64,
    order: f64,
    tol: &Tolerances,
    scratch_y: &mut [f64],
    scratch_f: &mut [f64],
) -> f64 {
    let scale = |i: usize, y: &[f64]| tol.atol + tol.rtol * y[i].abs();
    let n = y0.len().max(1) as f64;
    let d0 = (y0
        .iter()
        .enumerate()
        .map(|(i, v)| (v / scale(i, y0)).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let d1 = (f0
        .iter()
        .enumerate()
        .map(|(i, v)| (v / scale(i, y0)).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(span);
    for i in 0..y0.len() {
        scratch_y[i] = y0[i] + h0 * f0[i];
    }
    sys.rhs(t0 + h0, scratch_y, scratch_f);
    let d2 = (f0
        .iter()
        .zip(scratch_f.iter())
        .enumerate()
        .map(|(i, (a, b))| ((b - a) / scale(i, y0)).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
        / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(1.0 / (order + 1.0))
    };
    let h = (100.0 * h0).min(h1).min(span);
    if h.is_finite() && h > 0.0 {
        h
    } else {
        span * 1e-6
    }
}

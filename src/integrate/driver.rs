//! The `solve` driver: output sampling, event location on the dense output,
//! restarts at discontinuities, step limits, partial results on failure.

use std::fmt;

use super::{Integrator, Stats};
use crate::error::{positive, Error, Result};
use crate::system::{FrictionSystem, OdeSystem};

/// Which zero crossings of an event function count.
///
/// ```
/// use stickslip::integrate::{Direction, Event};
/// use stickslip::system::OdeSystem;
/// # struct Sys;
/// # impl OdeSystem for Sys { fn dim(&self) -> usize { 1 } fn rhs(&self, _: f64, _: &[f64], d: &mut [f64]) { d[0] = 1.0; } }
/// let upward = Event::<Sys>::new(|_, _t, y| y[0] - 1.0).direction(Direction::Rising);
/// # let _ = upward;
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From negative to positive.
    Rising,
    /// From positive to negative.
    Falling,
    /// Both.
    Either,
}

type EventFn<S> = dyn Fn(&S, f64, &[f64]) -> f64 + Send + Sync;
type EventCheck<S> = dyn Fn(&S) -> Result<()> + Send + Sync;

/// An event: a zero crossing of a scalar function `g(t, y)` of the state.
///
/// [`solve`] evaluates `g` at the end of every step (and at
/// [`Self::sampled`] interior points of the dense output) and locates a root
/// where the sign changes between two evaluations. A function that leaves
/// zero and comes back *within* one step is not seen: bound the step
/// (`Dopri5::with_max_step`, `Rodas4::with_max_step`) or sample the event
/// inside each step. `g` must be finite: a NaN or an infinity ends the run
/// with [`Error::NonFiniteEvent`].
///
/// ```
/// use stickslip::integrate::{Direction, Event};
/// use stickslip::system::OdeSystem;
/// struct Fall;
/// impl OdeSystem for Fall {
///     fn dim(&self) -> usize { 2 }
///     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[1]; dy[1] = -9.81; }
/// }
/// // the ground: height crosses zero downwards, stop there
/// let ground = Event::<Fall>::new(|_, _t, y| y[0]).direction(Direction::Falling).terminal();
/// assert!(ground.is_terminal());
/// ```
pub struct Event<S: ?Sized> {
    func: Box<EventFn<S>>,
    direction: Direction,
    terminal: bool,
    samples: usize,
    check: Option<Box<EventCheck<S>>>,
}

impl<S: ?Sized> Event<S> {
    /// Event on the zeros of `g(system, t, y)`, in both directions, not terminal.
    pub fn new(g: impl Fn(&S, f64, &[f64]) -> f64 + Send + Sync + 'static) -> Self {
        Self {
            func: Box::new(g),
            direction: Direction::Either,
            terminal: false,
            samples: 0,
            check: None,
        }
    }
    /// Also evaluate `g` at `samples` equally spaced interior points of every
    /// step, on the dense output (default 0: step ends only), so that sign
    /// changes faster than a step are found; costs `samples` dense-output
    /// evaluations per step.
    ///
    /// ```
    /// use stickslip::integrate::{solve, Event, Output, Rk4, SolveOptions};
    /// use stickslip::system::OdeSystem;
    /// struct Clock;
    /// impl OdeSystem for Clock {
    ///     fn dim(&self) -> usize { 1 }
    ///     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 1.0; }
    /// }
    /// // sin(6π t) − ½ changes sign 6 times in [0, 1], and is −½ at both ends
    /// let fast = || Event::new(|_: &Clock, _t, y: &[f64]| (6.0 * std::f64::consts::PI * y[0]).sin() - 0.5);
    /// let mut rk4 = Rk4::new(1.0)?;
    /// let ends = solve(&Clock, &mut rk4, &[0.0], (0.0, 1.0), &SolveOptions::new(Output::Final).event(fast()))?;
    /// let dense = solve(&Clock, &mut rk4, &[0.0], (0.0, 1.0), &SolveOptions::new(Output::Final).event(fast().sampled(100)))?;
    /// assert_eq!(ends.events.len(), 0);
    /// assert_eq!(dense.events.len(), 6); // 6π t = π/6, 5π/6, 13π/6, …
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn sampled(self, samples: usize) -> Self {
        Self { samples, ..self }
    }
    /// Only crossings in `direction` count.
    pub fn direction(self, direction: Direction) -> Self {
        Self { direction, ..self }
    }
    /// Stop the integration at the first crossing.
    pub fn terminal(self) -> Self {
        Self {
            terminal: true,
            ..self
        }
    }
    /// Whether the event stops the integration.
    pub fn is_terminal(&self) -> bool {
        self.terminal
    }
    /// `g(t, y)`, which must be finite (`i`: the event's index, for the error).
    fn eval(&self, i: usize, sys: &S, t: f64, y: &[f64]) -> Result<f64> {
        let value = (self.func)(sys, t, y);
        if value.is_finite() {
            Ok(value)
        } else {
            Err(Error::NonFiniteEvent { event: i, t, value })
        }
    }
    /// Checks that the event applies to `sys` (e.g. its contact exists).
    fn validate(&self, sys: &S) -> Result<()> {
        self.check.as_ref().map_or(Ok(()), |check| check(sys))
    }
}

impl<S: FrictionSystem + ?Sized> Event<S> {
    /// Zero crossings of the relative velocity of contact `j`: the switching
    /// surface `h_j(x) = v_rel,j = 0` of sec. 2.4 (stick starts and ends).
    /// [`solve`] rejects the event if the system has no contact `j`.
    pub fn zero_relative_velocity(j: usize) -> Self {
        let mut event = Self::new(move |sys: &S, _t, y| sys.relative_velocity(j, y));
        event.check = Some(Box::new(move |sys: &S| {
            if j < sys.contacts() {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name: "contact",
                    value: j as f64,
                    reason: "Event::zero_relative_velocity: the system has no such contact \
                             (contacts are numbered from 0)",
                })
            }
        }));
        event
    }
}

impl<S: ?Sized> fmt::Debug for Event<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Event")
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
            .field("samples", &self.samples)
            .finish_non_exhaustive()
    }
}

/// Where a recorded event came from.
///
/// ```
/// use stickslip::integrate::EventSource;
/// assert_ne!(EventSource::User(0), EventSource::Guard(0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventSource {
    /// User event number `i` of [`SolveOptions::events`].
    User(usize),
    /// Guard `k` of the system ([`OdeSystem::guard`]): a mode switch.
    Guard(usize),
}

/// A located event.
///
/// See [`Event`] and [`Trajectory::events`]; the test `tests/integrators.rs`
/// locates the roots of a falling body with it:
///
/// ```
/// use stickslip::integrate::{EventRecord, EventSource};
/// let e = EventRecord { source: EventSource::User(0), t: 1.5, y: vec![0.0, -1.5], rising: false };
/// assert!(!e.rising && e.t == 1.5);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    /// What crossed zero.
    pub source: EventSource,
    /// When.
    pub t: f64,
    /// The state at `t` (dense output).
    pub y: Vec<f64>,
    /// `true` for a negative-to-positive crossing.
    pub rising: bool,
}

/// Which samples a [`Trajectory`] keeps.
///
/// ```
/// use stickslip::integrate::Output;
/// let strobe = Output::Stroboscopic { period: 2.0 * std::f64::consts::PI, first: 100.0 };
/// let grid = Output::Grid((0..=10).map(|k| k as f64).collect());
/// assert_ne!(strobe, grid);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// The start and every accepted step.
    Steps,
    /// The given times (sorted, inside the span), from the dense output.
    Grid(Vec<f64>),
    /// Once per period: `first + k·period` for `k = 0, 1, …` up to the end of
    /// the span; `first` must lie inside the span (as a grid time must).
    Stroboscopic {
        /// Sampling period (the excitation period for a Poincaré section).
        period: f64,
        /// Time of the first sample.
        first: f64,
    },
    /// Only the final state.
    Final,
}

/// Options of [`solve`].
///
/// ```
/// use stickslip::integrate::{Output, SolveOptions};
/// use stickslip::system::Oscillator;
/// # type Sys = Oscillator<stickslip::friction::LuGre, stickslip::excitation::Zero>;
/// let opts = SolveOptions::<Sys>::new(Output::Steps).max_steps(1000);
/// assert_eq!(opts.step_limit(), 1000);
/// assert_eq!(opts.output_limit(), stickslip::integrate::DEFAULT_MAX_OUTPUT);
/// ```
#[derive(Debug)]
pub struct SolveOptions<S: ?Sized> {
    output: Output,
    /// User events.
    pub events: Vec<Event<S>>,
    max_steps: usize,
    max_output: usize,
    record_mode_switches: bool,
    keep_dense: bool,
}

/// Default step limit of one [`solve`] run: 10⁷ steps, a few seconds to a
/// few minutes of work. A run that needs more is usually a mistake (a stiff
/// problem in an explicit method, chattering mode switches); raise it with
/// [`SolveOptions::max_steps`] when it is not.
pub const DEFAULT_MAX_STEPS: usize = 10_000_000;

/// Default limit on the values a [`Trajectory`] stores (samples × dimension,
/// event states, kept dense output): `2²⁷ ≈ 1.3·10⁸` `f64`, 1 GiB. Output whose
/// size follows from the input (a stroboscopic period far below the span, a
/// huge grid) is checked against it before anything is allocated; raise it
/// with [`SolveOptions::max_output`].
pub const DEFAULT_MAX_OUTPUT: usize = 1 << 27;

impl<S: ?Sized> SolveOptions<S> {
    /// Options with output `output`, no events, at most
    /// [`DEFAULT_MAX_STEPS`] steps and [`DEFAULT_MAX_OUTPUT`] stored values.
    pub fn new(output: Output) -> Self {
        Self {
            output,
            events: Vec::new(),
            max_steps: DEFAULT_MAX_STEPS,
            max_output: DEFAULT_MAX_OUTPUT,
            record_mode_switches: false,
            keep_dense: false,
        }
    }
    /// Limits the number of `f64` values the trajectory may store (samples
    /// times the state dimension, plus event states and kept dense output);
    /// [`solve`] fails with [`Error::TooLarge`] beyond it.
    pub fn max_output(self, values: usize) -> Self {
        Self {
            max_output: values,
            ..self
        }
    }
    /// The output limit in stored values.
    pub fn output_limit(&self) -> usize {
        self.max_output
    }
    /// Keep the dense output of every step in the [`Trajectory`], so that
    /// [`Trajectory::interpolate`] can evaluate the solution anywhere in the
    /// span after the run (5 states per step).
    ///
    /// ```
    /// use stickslip::integrate::{solve, Dopri5, Output, SolveOptions, Tolerances};
    /// use stickslip::system::OdeSystem;
    /// struct Decay;
    /// impl OdeSystem for Decay {
    ///     fn dim(&self) -> usize { 1 }
    ///     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = -y[0]; }
    /// }
    /// let opts = SolveOptions::new(Output::Final).keep_dense();
    /// let traj = solve(&Decay, &mut Dopri5::new(Tolerances::new(1e-10, 1e-12)?), &[1.0], (0.0, 2.0), &opts)?;
    /// let mut y = [0.0];
    /// traj.interpolate(0.7, &mut y)?;
    /// assert!((y[0] - (-0.7f64).exp()).abs() < 1e-9);
    /// assert!(traj.interpolate(2.5, &mut y).is_err()); // outside the run
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn keep_dense(self) -> Self {
        Self {
            keep_dense: true,
            ..self
        }
    }
    /// Adds an event.
    pub fn event(mut self, event: Event<S>) -> Self {
        self.events.push(event);
        self
    }
    /// Limits the number of steps (default [`DEFAULT_MAX_STEPS`]);
    /// [`solve`] fails with [`Error::TooManySteps`] beyond it.
    pub fn max_steps(self, max_steps: usize) -> Self {
        Self { max_steps, ..self }
    }
    /// The step limit.
    pub fn step_limit(&self) -> usize {
        self.max_steps
    }
    /// Also record the system's mode switches (stick starts and ends of the
    /// switch model) as events.
    pub fn record_mode_switches(self) -> Self {
        Self {
            record_mode_switches: true,
            ..self
        }
    }
}

/// Samples of a solution, its events and the work it took.
///
/// ```
/// use stickslip::integrate::{solve, Output, Rk4, SolveOptions};
/// use stickslip::system::OdeSystem;
/// struct Drift;
/// impl OdeSystem for Drift {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 2.0; }
/// }
/// let traj = solve(&Drift, &mut Rk4::new(0.1)?, &[0.0], (0.0, 1.0), &SolveOptions::new(Output::Steps))?;
/// assert_eq!(traj.len(), 11);
/// assert!((traj.state(10)[0] - 2.0).abs() < 1e-12);
/// assert_eq!(traj.component(0).len(), 11);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    dim: usize,
    t: Vec<f64>,
    y: Vec<f64>,
    /// Located events, in time order.
    pub events: Vec<EventRecord>,
    /// Work counters of the integrator for this run.
    pub stats: Stats,
    /// The terminal event that stopped the run, if one did.
    pub stopped_by: Option<usize>,
    /// Dense output of every step, if [`SolveOptions::keep_dense`] asked for it.
    dense: Option<DenseRecord>,
}

/// The dense output of a run: for every step `[a, b]`, the integrator's
/// interpolant at `a + (b − a)·m/4`, `m = 0..=4`. Every shipped interpolant is
/// a polynomial of degree ≤ 4 in time on a step (Dopri5: 4, Rodas4 and Rk4:
/// 3), so the quartic through these nodes reproduces it.
#[derive(Debug, Clone, Default, PartialEq)]
struct DenseRecord {
    /// Step ends `b` (step `k` starts at `starts[k]`).
    ends: Vec<f64>,
    starts: Vec<f64>,
    /// 5 nodes × dim per step.
    nodes: Vec<f64>,
}

/// Nodes per step of a kept dense output.
const DENSE_NODES: usize = 5;

impl Trajectory {
    fn new(dim: usize) -> Self {
        Self {
            dim,
            ..Self::default()
        }
    }
    fn push(&mut self, t: f64, y: &[f64]) {
        self.t.push(t);
        self.y.extend_from_slice(y);
    }
    /// Values stored: samples, event states, dense output.
    fn stored(&self) -> usize {
        self.y.len()
            + self.events.len() * self.dim
            + self.dense.as_ref().map_or(0, |d| d.nodes.len())
    }
    /// The ends of the steps of the kept dense output, in time order (empty
    /// if the run did not keep it): where the interpolant changes polynomial.
    pub(crate) fn dense_step_ends(&self) -> &[f64] {
        self.dense.as_ref().map_or(&[], |d| &d.ends)
    }
    /// The solution at `t` from the kept dense output into `out`
    /// (see [`SolveOptions::keep_dense`]).
    ///
    /// Errors: [`Error::Unsupported`] if the run did not keep its dense
    /// output, [`Error::DimensionMismatch`] for a buffer of the wrong length,
    /// [`Error::OutsideStep`] for `t` outside the integrated span. At a mode
    /// switch (a jump of the discrete state entries) the step ending at `t` is used.
    /// An entry constant over the step (a discrete mode) is returned exactly.
    pub fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<()> {
        let Some(d) = &self.dense else {
            return Err(Error::Unsupported {
                what: "Trajectory::interpolate",
                reason: "the run did not keep its dense output (SolveOptions::keep_dense)",
            });
        };
        if out.len() != self.dim {
            return Err(Error::DimensionMismatch {
                what: "dense output buffer",
                expected: self.dim,
                found: out.len(),
            });
        }
        let (first, last) = match (d.starts.first(), d.ends.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => (f64::NAN, f64::NAN),
        };
        if !(t >= first && t <= last) {
            return Err(Error::OutsideStep {
                t,
                t_prev: first,
                t_now: last,
            });
        }
        let k = d.ends.partition_point(|&b| b < t).min(d.ends.len() - 1);
        let (a, b) = (d.starts[k], d.ends[k]);
        let n = self.dim;
        let nodes = &d.nodes[k * DENSE_NODES * n..(k + 1) * DENSE_NODES * n];
        let s = if b > a { 4.0 * (t - a) / (b - a) } else { 4.0 };
        // Lagrange weights on the nodes 0, 1, 2, 3, 4
        let mut w = [0.0; DENSE_NODES];
        for (m, wm) in w.iter_mut().enumerate() {
            let mut p = 1.0;
            for q in 0..DENSE_NODES {
                if q != m {
                    p *= (s - q as f64) / (m as f64 - q as f64);
                }
            }
            *wm = p;
        }
        for (i, o) in out.iter_mut().enumerate() {
            let first = nodes[i];
            // an entry constant over the step (a mode of a hybrid system) is
            // returned exactly: the Lagrange weights sum to 1 only to rounding
            *o = if (1..DENSE_NODES).all(|m| nodes[m * n + i] == first) {
                first
            } else {
                (0..DENSE_NODES).map(|m| w[m] * nodes[m * n + i]).sum()
            };
        }
        Ok(())
    }
    /// Whether the trajectory kept its dense output.
    pub fn has_dense_output(&self) -> bool {
        self.dense.is_some()
    }
    /// `(time, state)` of sample `k`, or `None` if there is no such sample.
    ///
    /// ```
    /// use stickslip::integrate::{solve, Output, Rk4, SolveOptions};
    /// use stickslip::system::OdeSystem;
    /// struct Drift;
    /// impl OdeSystem for Drift {
    ///     fn dim(&self) -> usize { 1 }
    ///     fn rhs(&self, _t: f64, _y: &[f64], dy: &mut [f64]) { dy[0] = 1.0; }
    /// }
    /// let traj = solve(&Drift, &mut Rk4::new(0.5)?, &[0.0], (0.0, 1.0), &SolveOptions::new(Output::Final))?;
    /// assert_eq!(traj.get(0).map(|(t, y)| (t, y[0])), Some((1.0, 1.0)));
    /// assert!(traj.get(1).is_none());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn get(&self, k: usize) -> Option<(f64, &[f64])> {
        let t = *self.t.get(k)?;
        let y = self.y.get(k * self.dim..(k + 1) * self.dim)?;
        Some((t, y))
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Time of sample `k`.
    ///
    /// # Panics
    ///
    /// If `k ≥ self.len()`, as slice indexing does; [`Self::get`] returns an
    /// `Option` instead.
    pub fn time(&self, k: usize) -> f64 {
        self.t[k]
    }
    /// State of sample `k`.
    ///
    /// # Panics
    ///
    /// If `k ≥ self.len()`, as slice indexing does; [`Self::get`] returns an
    /// `Option` instead.
    pub fn state(&self, k: usize) -> &[f64] {
        &self.y[k * self.dim..(k + 1) * self.dim]
    }
    /// The last sample's state, if any.
    pub fn last_state(&self) -> Option<&[f64]> {
        (!self.is_empty()).then(|| self.state(self.len() - 1))
    }
    /// Component `i` of every sample.
    pub fn component(&self, i: usize) -> Vec<f64> {
        self.y
            .iter()
            .skip(i)
            .step_by(self.dim.max(1))
            .copied()
            .collect()
    }
    /// Iterator over `(t, state)`.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        self.t.iter().copied().zip(self.y.chunks(self.dim.max(1)))
    }
}

/// A failed [`solve`]: the error, and everything computed before it.
///
/// ```
/// use stickslip::integrate::{solve, Output, Rk4, SolveOptions};
/// use stickslip::system::OdeSystem;
/// struct BlowUp;
/// impl OdeSystem for BlowUp {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[0] * y[0]; }
/// }
/// let f = solve(&BlowUp, &mut Rk4::new(1e-3)?, &[1.0], (0.0, 2.0), &SolveOptions::new(Output::Steps)).unwrap_err();
/// assert!(matches!(f.error, stickslip::Error::NonFinite { .. }));
/// assert!(f.partial.len() > 900); // everything up to t ≈ 1 is kept
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What went wrong.
    pub error: Error,
    /// The samples and events up to the failure.
    pub partial: Box<Trajectory>,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.partial.is_empty() && self.partial.events.is_empty() {
            // nothing was computed (e.g. the input was rejected)
            write!(f, "{}", self.error)
        } else {
            write!(
                f,
                "{} (after {} samples, {} events)",
                self.error,
                self.partial.len(),
                self.partial.events.len()
            )
        }
    }
}

impl std::error::Error for Failure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl From<Failure> for Error {
    fn from(f: Failure) -> Self {
        f.error
    }
}

/// Integrates `sys` from `y0` over `span = (t0, t1)` with `integrator`, sampling
/// as `opts` asks and locating its events.
///
/// On error the samples computed so far are returned in [`Failure::partial`].
/// After a terminal event the integrator sits exactly at the event time and can
/// be continued with [`solve_more`].
pub fn solve<S, I>(
    sys: &S,
    integrator: &mut I,
    y0: &[f64],
    span: (f64, f64),
    opts: &SolveOptions<S>,
) -> Result<Trajectory, Failure>
where
    S: OdeSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    let mut traj = Trajectory::new(sys.dim());
    let fail = |error, traj: Trajectory| Failure {
        error,
        partial: Box::new(traj),
    };
    if let Err(e) = validate(sys, opts, span) {
        return Err(fail(e, traj));
    }
    if opts.keep_dense {
        traj.dense = Some(DenseRecord::default());
    }
    let mut y0 = y0.to_vec();
    if y0.len() == sys.dim() {
        sys.consistent_modes(span.0, &mut y0);
    }
    let y0 = &y0[..];
    if let Err(e) = integrator.init(sys, span.0, y0, span.1) {
        return Err(fail(e, traj));
    }
    match &opts.output {
        Output::Steps => traj.push(span.0, y0),
        Output::Grid(g) if g.first() == Some(&span.0) => traj.push(span.0, y0),
        Output::Stroboscopic { first, .. } if *first == span.0 => traj.push(span.0, y0),
        _ => {}
    }
    let result = run(sys, integrator, opts, &mut traj, false);
    traj.stats = integrator.stats();
    match result {
        Ok(()) => Ok(traj),
        Err(e) => Err(fail(e, traj)),
    }
}

/// Continues an integrator that sits at `t` (after [`solve`], possibly stopped
/// by a terminal event) up to `t_end`, with the same kind of options. Samples
/// at `t` itself are not repeated.
pub fn solve_more<S, I>(
    sys: &S,
    integrator: &mut I,
    t_end: f64,
    opts: &SolveOptions<S>,
) -> Result<Trajectory, Failure>
where
    S: OdeSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    let mut traj = Trajectory::new(sys.dim());
    if opts.keep_dense {
        traj.dense = Some(DenseRecord::default());
    }
    let start = integrator.stats();
    let t = integrator.t();
    // set_stop_time first: it reports an integrator that was never started
    let result = integrator
        .set_stop_time(t_end)
        .and_then(|()| validate(sys, opts, (t, t_end)))
        .and_then(|()| run(sys, integrator, opts, &mut traj, true));
    let end = integrator.stats();
    traj.stats = Stats {
        accepted: end.accepted - start.accepted,
        rejected: end.rejected - start.rejected,
        rhs_evals: end.rhs_evals - start.rhs_evals,
        jacobian_evals: end.jacobian_evals - start.jacobian_evals,
        lu_factorisations: end.lu_factorisations - start.lu_factorisations,
    };
    match result {
        Ok(()) => Ok(traj),
        Err(error) => Err(Failure {
            error,
            partial: Box::new(traj),
        }),
    }
}

/// Checks the span, the output (and its size against the output limit) and
/// that every event applies to `sys`.
fn validate<S: OdeSystem + ?Sized>(
    sys: &S,
    opts: &SolveOptions<S>,
    span: (f64, f64),
) -> Result<()> {
    if !span.0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "t0",
            value: span.0,
            reason: "the start of the time span must be finite",
        });
    }
    if !span.1.is_finite() || span.1 <= span.0 {
        return Err(Error::InvalidParameter {
            name: "t_end",
            value: span.1,
            reason: "the time span must be finite and run forwards (t_end > t0)",
        });
    }
    let dim = sys.dim().max(1);
    let too_large = |what, samples: f64| Error::TooLarge {
        what,
        requested: samples * dim as f64,
        limit: opts.max_output,
        setting: "raise it with `SolveOptions::max_output`",
    };
    match &opts.output {
        Output::Grid(g) => {
            if let Some(&t) = g.iter().find(|t| t.is_nan()) {
                return Err(Error::InvalidParameter {
                    name: "grid",
                    value: t,
                    reason: "output times must not be NaN",
                });
            }
            if let Some(w) = g.windows(2).find(|w| w[1] < w[0]) {
                return Err(Error::InvalidParameter {
                    name: "grid",
                    value: w[1],
                    reason: "output times must be sorted: this one follows a later time",
                });
            }
            if let Some(&t) = g.iter().find(|&&t| !(t >= span.0 && t <= span.1)) {
                return Err(Error::InvalidParameter {
                    name: "grid",
                    value: t,
                    reason: "output times must lie inside the time span",
                });
            }
            if (g.len() as f64) * dim as f64 > opts.max_output as f64 {
                return Err(too_large("grid output", g.len() as f64));
            }
        }
        Output::Stroboscopic { period, first } => {
            positive("period", *period)?;
            if !(*first >= span.0 && *first <= span.1) {
                return Err(Error::InvalidParameter {
                    name: "first",
                    value: *first,
                    reason: "the first stroboscopic sample must lie inside the time span \
                             (as grid times must)",
                });
            }
            let samples = ((span.1 - first) / period).floor() + 1.0;
            if samples * dim as f64 > opts.max_output as f64 {
                return Err(too_large("stroboscopic output", samples));
            }
        }
        Output::Steps | Output::Final => {}
    }
    for ev in &opts.events {
        ev.validate(sys)?;
    }
    Ok(())
}

/// Fails with [`Error::TooLarge`] if `extra` more values would exceed the limit.
fn check_budget(traj: &Trajectory, extra: usize, limit: usize) -> Result<()> {
    let needed = traj.stored().saturating_add(extra);
    if needed > limit {
        return Err(Error::TooLarge {
            what: "the trajectory (samples, events and dense output)",
            requested: needed as f64,
            limit,
            setting: "raise it with `SolveOptions::max_output`",
        });
    }
    Ok(())
}

/// Sign test for a crossing from `a` to `b` in `direction`.
#[inline]
fn crosses(a: f64, b: f64, direction: Direction) -> bool {
    let rising = a < 0.0 && b >= 0.0;
    let falling = a > 0.0 && b <= 0.0;
    match direction {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// Root of `g` on `[a, b]` with `g(a)·g(b) < 0` (or `g(b) = 0`) by the
/// Illinois variant of regula falsi; returns a time on the `b` side of the
/// root, within a few ulps of it.
pub(crate) fn locate(
    mut g: impl FnMut(f64) -> Result<f64>,
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
) -> Result<f64> {
    if gb == 0.0 {
        return Ok(b);
    }
    let mut side = 0i8;
    for _ in 0..200 {
        if (b - a).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0) {
            break;
        }
        let mut c = (a * gb - b * ga) / (gb - ga);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let gc = g(c)?;
        if gc == 0.0 {
            return Ok(c);
        }
        if (gc > 0.0) == (gb > 0.0) {
            b = c;
            gb = gc;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            ga = gc;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    Ok(b)
}

/// Every guard of `sys` at `(t, y)` into `out`; returns the smallest and its
/// index (`(∞, 0)` without guards).
fn guards_at<S: OdeSystem + ?Sized>(sys: &S, t: f64, y: &[f64], out: &mut [f64]) -> (f64, usize) {
    let mut min = (f64::INFINITY, 0);
    for (k, g) in out.iter_mut().enumerate() {
        *g = sys.guard(k, t, y);
        if *g < min.0 {
            min = (*g, k);
        }
    }
    min
}

/// The first zero of any guard on retaken steps in `(a, b]`, where every guard
/// is positive at `a` (values `left`) and guard `k` is at or below zero at `b`:
/// the root of guard `k`, then, while another guard is also at or below zero
/// there, the root of that one before it (each pass shortens the bracket; at
/// most one pass per guard). Leaves the integrator at the returned guard's
/// root, on its non-positive side, and returns that guard.
fn first_root<S, I>(
    sys: &S,
    integ: &mut I,
    left: &[f64],
    at: &mut [f64],
    a: f64,
    b: f64,
    k: usize,
) -> Result<usize>
where
    S: OdeSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    let (mut b, mut k) = (b, k);
    for _ in 0..left.len() {
        let g = |t: f64| -> Result<f64> {
            integ.retake(sys, t)?;
            Ok(sys.guard(k, t, integ.state()))
        };
        let tr = locate(g, a, left[k], b, at[k])?;
        integ.retake(sys, tr)?;
        guards_at(sys, tr, integ.state(), at);
        let other = (0..at.len()).find(|&l| l != k && at[l] <= 0.0);
        match other {
            Some(l) if tr < b => (b, k) = (tr, l),
            _ => break,
        }
    }
    Ok(k)
}

/// Consecutive steps ending in a mode switch after which [`solve`] reports
/// [`Error::Chattering`].
const MAX_CHATTER: usize = 10_000;

/// Marker for "no reference value" at the step start (an event sits there, or
/// a mode has just switched): the reference is then taken just inside the step.
const FRESH: f64 = 0.0;

/// Fraction of the step after its start where a missing reference is taken.
const FRESH_OFFSET: f64 = 1e-9;

/// A time just inside the step `(t0, t1]`, where a missing reference is taken.
#[inline]
fn just_inside(t0: f64, t1: f64) -> f64 {
    (t0 + FRESH_OFFSET * (t1 - t0)).max(t0.next_up()).min(t1)
}

/// The first crossing of `g` in `(t0, t1]` in `direction`, if any, as
/// `(time, rising, deepest)`; `interior` extra samples catch a function that
/// leaves zero and comes back within one step, and `deepest` is the sample
/// (interior or `t1`) from the crossing on where `g` lies farthest past zero.
#[allow(clippy::too_many_arguments)]
fn crossing(
    mut g: impl FnMut(f64, &mut [f64]) -> Result<f64>,
    buf: &mut [f64],
    t0: f64,
    g0: f64,
    t1: f64,
    g1: f64,
    direction: Direction,
    interior: usize,
) -> Result<Option<(f64, bool, f64)>> {
    let (a, ga) = if g0 == FRESH {
        let a = just_inside(t0, t1);
        (a, g(a, buf)?)
    } else {
        (t0, g0)
    };
    if ga == 0.0 {
        return Ok(None);
    }
    let (mut b, mut gb) = (t1, g1);
    // how far a value lies past zero in the direction of a crossing from `ga`
    let past = |v: f64| if ga > 0.0 { -v } else { v };
    // the sample farthest past zero from the first crossing on: where a dip
    // of the interpolant is deepest, a probe for the accurate solution
    let (mut deep, mut g_deep) = (t1, g1);
    let mut crossed = false;
    for m in 1..=interior {
        let tm = a + (t1 - a) * m as f64 / (interior + 1) as f64;
        let gm = g(tm, buf)?;
        if !crossed && crosses(ga, gm, direction) {
            (b, gb) = (tm, gm);
            crossed = true;
        }
        if crossed && past(gm) > past(g_deep) {
            (deep, g_deep) = (tm, gm);
        }
    }
    if !crosses(ga, gb, direction) {
        return Ok(None);
    }
    let t = locate(|t| g(t, buf), a, ga, b, gb)?;
    Ok(Some((t, ga < 0.0, deep)))
}

/// Where the current step must end early: a guard (mode switch) or a terminal event.
#[derive(Clone, Copy)]
enum Cut {
    Guard(usize),
    Terminal(usize),
}

fn run<S, I>(
    sys: &S,
    integ: &mut I,
    opts: &SolveOptions<S>,
    traj: &mut Trajectory,
    resumed: bool,
) -> Result<()>
where
    S: OdeSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    let n = sys.dim();
    let ng = sys.guards();
    let mut buf = vec![0.0; n];
    let mut ybuf = vec![0.0; n];
    let t_now = integ.t();
    // a resumed run may sit on the root of a terminal event: no reference then
    let mut g_prev: Vec<f64> = opts
        .events
        .iter()
        .enumerate()
        .map(|(i, e)| {
            if resumed {
                Ok(FRESH)
            } else {
                e.eval(i, sys, t_now, integ.state())
            }
        })
        .collect::<Result<_>>()?;
    // guards are positive while their mode holds; at or below zero right after a switch
    let guard_ref = |v: f64| if v > 0.0 { v } else { FRESH };
    let mut d_prev: Vec<f64> = (0..ng)
        .map(|k| guard_ref(sys.guard(k, t_now, integ.state())))
        .collect();
    let mut g_new = g_prev.clone();
    let mut d_new = d_prev.clone();
    let mut grid_next = 0usize;
    if let Output::Grid(g) = &opts.output {
        grid_next = g.partition_point(|&t| t <= t_now);
    }
    let mut strobe_k = match &opts.output {
        Output::Stroboscopic { period, first } => {
            let k = ((t_now - first) / period).floor() + 1.0;
            k.max(0.0) as u64
        }
        _ => 0,
    };
    let mut steps = 0usize;
    // consecutive steps that ended in a mode switch
    let mut chatter = 0usize;
    let mut found: Vec<(f64, EventSource, bool)> = Vec::new();
    // user events of the step after a guard cut, recorded once the switch
    // time is final (guard refinement may move it past them)
    let mut deferred: Vec<(f64, usize, bool)> = Vec::new();
    // interpolant crossings of guards after a guard cut, in time order (checked
    // on retaken steps if the cut turns out early)
    let mut later: Vec<f64> = Vec::new();
    // every guard at the two ends of a bracket on retaken steps
    let mut g_left = vec![0.0; ng];
    let mut g_right = vec![0.0; ng];
    while integ.t() < integ.t_stop() {
        if steps >= opts.max_steps {
            return Err(Error::TooManySteps {
                t: integ.t(),
                max: opts.max_steps,
            });
        }
        steps += 1;
        integ.step(sys)?;
        let (t0, mut t1) = (integ.t_prev(), integ.t());
        if integ.state().iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { t: t0 });
        }
        found.clear();
        let mut cut: Option<(f64, Cut)> = None;
        // where the cut guard's interpolant lies deepest past zero
        let mut probe = t1;
        // 1. guards: the mode of the step stops holding where a guard falls through zero
        for k in 0..ng {
            d_new[k] = sys.guard(k, t1, integ.state());
            let g = |t: f64, buf: &mut [f64]| -> Result<f64> {
                integ.interpolate(t, buf)?;
                Ok(sys.guard(k, t, buf))
            };
            let hit = if d_prev[k] == FRESH && g(just_inside(t0, t1), &mut buf)? <= 0.0 {
                // the new mode fails at once: switch again just after the start
                Some((just_inside(t0, t1), false, just_inside(t0, t1)))
            } else {
                crossing(
                    g,
                    &mut buf,
                    t0,
                    d_prev[k],
                    t1,
                    d_new[k],
                    Direction::Falling,
                    3,
                )?
            };
            if let Some((tk, rising, deepest)) = hit {
                if cut.is_none_or(|(tc, _)| tk < tc) {
                    cut = Some((tk, Cut::Guard(k)));
                    probe = deepest;
                }
                found.push((tk, EventSource::Guard(k), rising));
            }
        }
        // 2. user events; a terminal one may cut the step earlier
        for (i, ev) in opts.events.iter().enumerate() {
            g_new[i] = ev.eval(i, sys, t1, integ.state())?;
            let g = |t: f64, buf: &mut [f64]| -> Result<f64> {
                integ.interpolate(t, buf)?;
                ev.eval(i, sys, t, buf)
            };
            // every crossing of the step: one search per piece between samples
            let pieces = ev.samples + 1;
            let (mut ta, mut ga) = (t0, g_prev[i]);
            for m in 1..=pieces {
                let (tb, gb) = if m == pieces {
                    (t1, g_new[i])
                } else {
                    let tm = t0 + (t1 - t0) * m as f64 / pieces as f64;
                    (tm, g(tm, &mut buf)?)
                };
                if let Some((ti, rising, _)) =
                    crossing(&g, &mut buf, ta, ga, tb, gb, ev.direction, 0)?
                {
                    found.push((ti, EventSource::User(i), rising));
                    if ev.terminal {
                        if cut.is_none_or(|(tc, _)| ti < tc) {
                            cut = Some((ti, Cut::Terminal(i)));
                        }
                        break;
                    }
                }
                (ta, ga) = (tb, gb);
            }
        }
        if cut.is_none() {
            chatter = 0;
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        deferred.clear();
        later.clear();
        if let Some((tc, what)) = cut {
            if matches!(what, Cut::Guard(_)) {
                later.extend(
                    found
                        .iter()
                        .filter(|e| matches!(e.1, EventSource::Guard(_)) && e.0 > tc)
                        .map(|e| e.0)
                        // the deepest interpolant sample of the cut guard, if its
                        // dips are physical (finds a real dip behind an early
                        // interpolant root); not for guards at the round-off level
                        // near a switch (the set-valued belt of tests/robustness.rs
                        // switched on noise: extra switches within 3·10⁻⁸)
                        .chain(
                            (probe > tc
                                && matches!(what, Cut::Guard(k) if sys.guard_dips_are_physical(k)))
                            .then_some(probe),
                        ),
                );
                later.sort_by(f64::total_cmp);
                deferred.extend(
                    found
                        .iter()
                        .filter_map(|&(te, source, rising)| match source {
                            EventSource::User(i) if te > tc => Some((te, i, rising)),
                            _ => None,
                        }),
                );
            }
            found.retain(|e| e.0 <= tc);
        }
        let recorded_from = traj.events.len();
        // record events (dense output of the step as taken, before any retake)
        let mut stop = None;
        for &(te, source, rising) in &found {
            integ.interpolate(te, &mut buf)?;
            let keep = match source {
                EventSource::User(i) => {
                    if opts.events[i].terminal {
                        stop = Some(i);
                    }
                    true
                }
                EventSource::Guard(_) => opts.record_mode_switches,
            };
            if keep {
                check_budget(traj, n, opts.max_output)?;
                traj.events.push(EventRecord {
                    source,
                    t: te,
                    y: buf.clone(),
                    rising,
                });
            }
        }
        if let Some((tc, what)) = cut {
            let t_end = t1;
            if tc < t1 {
                integ.retake(sys, tc)?;
                t1 = integ.t();
            }
            if let Cut::Guard(k) = what {
                let mut switch = Some(k);
                if sys.guard(k, t1, integ.state()) > 0.0 {
                    // the interpolant put the root early (a step across the kink
                    // of a clamped holding force, the tolerance-level error of the
                    // velocity near v_rel = 0, a guard through ü that jumps with
                    // another contact's switch) or saw a dip the accurate guard
                    // does not have: the retaken state still holds its mode. Wanted:
                    // the first zero of *any* guard on retaken steps in (tc, t_end].
                    // Checked on retaken steps, in time order: the later guard
                    // crossings the interpolant saw in this step, the sample where
                    // the cut guard's interpolant lies deepest below zero, and the
                    // step's end; the first point with a guard at or below zero
                    // brackets the root with the point before. Only if there is
                    // none is the accepted step kept (dropping the other guards'
                    // crossings there would switch them late, at the next step).
                    let mut located = None;
                    let (mut a, ma) = (t1, guards_at(sys, t1, integ.state(), &mut g_left));
                    if ma.0 <= 0.0 {
                        located = Some(ma.1);
                    } else {
                        for tb in later.iter().copied().chain(std::iter::once(t_end)) {
                            if tb <= a || tb > t_end {
                                continue;
                            }
                            integ.retake(sys, tb)?;
                            let mb = guards_at(sys, integ.t(), integ.state(), &mut g_right);
                            if mb.0 <= 0.0 {
                                located = Some(first_root(
                                    sys,
                                    integ,
                                    &g_left,
                                    &mut g_right,
                                    a,
                                    tb,
                                    mb.1,
                                )?);
                                break;
                            }
                            a = tb;
                            std::mem::swap(&mut g_left, &mut g_right);
                        }
                    }
                    if let Some(kk) = located {
                        t1 = integ.t();
                        switch = Some(kk);
                        if let Some(rec) = traj
                            .events
                            .iter_mut()
                            .rev()
                            .find(|e| e.source == EventSource::Guard(k) && e.t == tc)
                        {
                            rec.source = EventSource::Guard(kk);
                            rec.t = t1;
                            rec.y.copy_from_slice(integ.state());
                        }
                    } else {
                        // no guard at or below zero on the retaken steps: a dip
                        // of the interpolant only; restore the accepted step (up
                        // to a terminal user event in it)
                        switch = None;
                        let t_keep = deferred
                            .iter()
                            .find(|e| opts.events[e.1].terminal)
                            .map_or(t_end, |e| e.0);
                        if t_keep != integ.t() {
                            integ.retake(sys, t_keep)?;
                        }
                        t1 = integ.t();
                        if let Some(i) = traj
                            .events
                            .iter()
                            .rposition(|e| e.source == EventSource::Guard(k) && e.t == tc)
                        {
                            traj.events.remove(i);
                        }
                    }
                }
                // user events between the interpolant's root and the switch
                // time as finally located: on the step as now taken
                for &(te, i, rising) in &deferred {
                    if te > t1 || stop.is_some() {
                        break;
                    }
                    integ.interpolate(te, &mut buf)?;
                    check_budget(traj, n, opts.max_output)?;
                    traj.events.push(EventRecord {
                        source: EventSource::User(i),
                        t: te,
                        y: buf.clone(),
                        rising,
                    });
                    if opts.events[i].terminal {
                        stop = Some(i);
                    }
                }
                traj.events[recorded_from..].sort_by(|a, b| a.t.total_cmp(&b.t));
                if let Some(k) = switch {
                    // the mode switch: a jump of the discrete part of the state
                    ybuf.copy_from_slice(integ.state());
                    sys.switch_mode(k, t1, &mut ybuf);
                    integ.jump(sys, &ybuf)?;
                    chatter += 1;
                    if chatter >= MAX_CHATTER {
                        return Err(Error::Chattering {
                            t: t1,
                            switches: chatter,
                        });
                    }
                } else {
                    chatter = 0;
                }
            } else {
                chatter = 0;
            }
            for (k, d) in d_new.iter_mut().enumerate() {
                *d = guard_ref(sys.guard(k, t1, integ.state()));
            }
            for (i, ev) in opts.events.iter().enumerate() {
                g_new[i] = ev.eval(i, sys, t1, integ.state())?;
            }
            if let Cut::Terminal(i) = what {
                g_new[i] = FRESH;
            }
            if let Some(i) = stop {
                g_new[i] = FRESH;
            }
        }
        std::mem::swap(&mut d_prev, &mut d_new);
        std::mem::swap(&mut g_prev, &mut g_new);
        // the step as finally taken: its interpolant, if the run keeps it
        if traj.dense.is_some() {
            check_budget(traj, DENSE_NODES * n, opts.max_output)?;
            if let Some(d) = traj.dense.as_mut() {
                d.starts.push(t0);
                d.ends.push(t1);
                for m in 0..DENSE_NODES {
                    let tm = if m + 1 == DENSE_NODES {
                        t1
                    } else {
                        t0 + (t1 - t0) * m as f64 / (DENSE_NODES - 1) as f64
                    };
                    integ.interpolate(tm, &mut buf)?;
                    d.nodes.extend_from_slice(&buf);
                }
            }
        }
        // 3. output samples in (t0, t1]
        match &opts.output {
            Output::Steps => {
                check_budget(traj, n, opts.max_output)?;
                traj.push(t1, integ.state());
            }
            Output::Grid(g) => {
                while grid_next < g.len() && g[grid_next] <= t1 {
                    let tg = g[grid_next];
                    if tg == t1 {
                        traj.push(tg, integ.state());
                    } else {
                        integ.interpolate(tg, &mut buf)?;
                        traj.push(tg, &buf);
                    }
                    grid_next += 1;
                }
            }
            Output::Stroboscopic { period, first } => loop {
                let ts = first + strobe_k as f64 * period;
                if ts > t1 {
                    break;
                }
                if ts > t0 || (ts == t0 && traj.is_empty()) {
                    integ.interpolate(ts.max(t0), &mut buf)?;
                    traj.push(ts, &buf);
                }
                strobe_k += 1;
            },
            Output::Final => {}
        }
        if stop.is_some() {
            traj.stopped_by = stop;
            break;
        }
    }
    if opts.output == Output::Final {
        traj.push(integ.t(), integ.state());
    }
    Ok(())
}

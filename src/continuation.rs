//! Pseudo-arc-length continuation of `F(x, p) = 0`, `F: ℝⁿ × ℝ → ℝⁿ`.
//!
//! This module knows nothing of mechanics: a [`ContinuationProblem`] supplies
//! the residual `F(x, p)`, its Jacobian `F_x = ∂F/∂x` and `F_p = ∂F/∂p`, and
//! optionally test functions and a stability flag at converged points.
//! [`continue_branch`] traces the solution curve `y(s) = (x(s), p(s))` through
//! turning points (Keller's method; Allgower & Georg, *Introduction to
//! Numerical Continuation Methods*, 2003; Seydel, *Practical Bifurcation
//! and Stability Analysis*, 2010):
//!
//! * **variables** are scaled, `ỹ = (x_i / σ_i, p / σ_p)` ([`ContinuationSettings::x_scale`],
//!   [`ContinuationSettings::p_scale`]); arc length, tangents and steps live in `ỹ`;
//! * **tangent** `t` (unit, in `ỹ`) from the bordered system
//!   `[F_ỹ; t_prevᵀ] t = [0; 1]`, normalised, oriented so that `t · t_prev > 0`
//!   (at the start `t_prev = ±e_p`, the sign from [`ContinuationSettings::direction`]);
//! * **predictor** `ỹ⁰ = ỹ_k + Δs t_k`;
//! * **corrector**: Newton on `F(y) = 0`, `t_kᵀ (ỹ − ỹ_k) − Δs = 0`, at most
//!   [`ContinuationSettings::iterations`] iterations, converged when
//!   `‖F‖_∞ ≤ tol` and the scaled Newton step `‖Δỹ‖₂ ≤ step_tol`;
//! * **step control**: `Δs ← Δs · clamp(n_opt / n_iter, ½, 2)` after a success,
//!   `Δs ← Δs / 2` after a failed corrector or a turn sharper than
//!   [`ContinuationSettings::max_turn`], in `[Δs_min, Δs_max]`;
//! * **stops** on a parameter bound (the last point is corrected onto the
//!   bound at fixed `p`), on the point budget, or when the step falls below
//!   `Δs_min` ([`StopReason`]); the branch computed so far is always returned.
//!
//! **Bifurcation location.** The built-in fold test is the `p` component of the
//! tangent, `τ_fold = t_p` (it changes sign at a turning point in `p`); the
//! problem may add its own test functions ([`ContinuationProblem::test_functions`],
//! e.g. `det(M − I)` of a monodromy, or `d|a|²/ds` for a peak). A sign change
//! between consecutive points is located by bisection in the arc length `s`
//! between them (each trial point corrected on the arc-length constraint of the
//! left point), down to `|Δs| ≤ 10⁻¹² Δs_max`, and recorded as a [`SpecialPoint`].
//!
//! ```
//! use nalgebra::DMatrix;
//! use stickslip::continuation::{continue_branch, ContinuationProblem, ContinuationSettings, SpecialKind};
//!
//! /// The unit circle x² + p² = 1: two folds at p = ±1.
//! struct Circle;
//! impl ContinuationProblem for Circle {
//!     fn dim(&self) -> usize { 1 }
//!     fn residual(&mut self, x: &[f64], p: f64, r: &mut [f64]) -> stickslip::Result<()> {
//!         r[0] = x[0] * x[0] + p * p - 1.0;
//!         Ok(())
//!     }
//!     fn jacobian(&mut self, x: &[f64], p: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) -> stickslip::Result<()> {
//!         fx[(0, 0)] = 2.0 * x[0];
//!         fp[0] = 2.0 * p;
//!         Ok(())
//!     }
//! }
//! let settings = ContinuationSettings::new((-2.0, 2.0), 0.1)?.max_points(80);
//! let branch = continue_branch(&mut Circle, &[1.0], 0.0, &settings)?;
//! let folds: Vec<f64> = branch.special.iter().filter(|s| s.kind == SpecialKind::Fold).map(|s| s.p).collect();
//! assert!((folds[0] - 1.0).abs() < 1e-10 && (folds[1] + 1.0).abs() < 1e-10);
//! # Ok::<(), stickslip::Error>(())
//! ```

use nalgebra::{DMatrix, DVector};

use crate::error::{finite, positive, Error, Result};

/// Largest number of unknowns of the dense bordered corrector (an
/// `(n + 1)²` matrix, 3.2 GB at the limit).
pub const MAX_UNKNOWNS: usize = 20_000;

/// A parameter-dependent system of equations `F(x, p) = 0`, `x ∈ ℝⁿ`.
///
/// The corrector calls [`Self::residual`] and then [`Self::jacobian`] at the
/// same `(x, p)`, so an implementation that computes both together (a shooting
/// residual and its monodromy from one integration) may cache the last point.
/// Errors returned by the callbacks make the corrector fail at that step (the
/// step is halved and retried), never abort the branch.
pub trait ContinuationProblem {
    /// Number of unknowns `n` (and of equations).
    fn dim(&self) -> usize;

    /// Writes `F(x, p)` into `r` (length `n`).
    fn residual(&mut self, x: &[f64], p: f64, r: &mut [f64]) -> Result<()>;

    /// Writes `F_x = ∂F/∂x` (`n × n`, every entry) into `fx` and `F_p = ∂F/∂p`
    /// into `fp` (length `n`).
    fn jacobian(&mut self, x: &[f64], p: f64, fx: &mut DMatrix<f64>, fp: &mut [f64]) -> Result<()>;

    /// Number of problem-specific test functions (see [`Self::test_functions`]).
    fn test_function_count(&self) -> usize {
        0
    }

    /// Values of the test functions at a converged point `(x, p)` with unit
    /// tangent `(t_x, t_p)` (unscaled components of the scaled unit tangent).
    /// A sign change between consecutive points is located by bisection and
    /// reported as [`SpecialKind::Test`]`(k)`.
    fn test_functions(
        &mut self,
        x: &[f64],
        p: f64,
        tangent: (&[f64], f64),
        out: &mut [f64],
    ) -> Result<()> {
        let _ = (x, p, tangent, out);
        Ok(())
    }

    /// Whether the solution at the converged point `(x, p)` is stable, if the
    /// problem knows (Floquet multipliers, Hill's method); `None` by default.
    fn stable(&mut self, x: &[f64], p: f64) -> Result<Option<bool>> {
        let _ = (x, p);
        Ok(None)
    }

    /// Piecewise-smooth problems (an active set decides which smooth piece
    /// of `F` applies, and `F` jumps between pieces): fixes the piece of
    /// `(x, p)`, the predictor, so that the corrector works on a smooth
    /// residual. No-op by default.
    fn freeze_piece(&mut self, x: &[f64], p: f64) -> Result<()> {
        let _ = (x, p);
        Ok(())
    }

    /// At a root `(x, p)` of the frozen piece: whether the piece is the one
    /// the problem takes there (within `tol`), or else which piece is frozen
    /// next (see [`PieceCheck`]). [`PieceCheck::Consistent`] by default.
    fn check_piece(&mut self, x: &[f64], p: f64, tol: f64) -> Result<PieceCheck> {
        let _ = (x, p, tol);
        Ok(PieceCheck::Consistent)
    }

    /// Ends the freeze of [`Self::freeze_piece`]. No-op by default.
    fn release_piece(&mut self) {}
}

/// Outcome of [`ContinuationProblem::check_piece`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PieceCheck {
    /// The frozen piece holds at the root: the point is accepted.
    Consistent,
    /// Another piece is now frozen: the corrector runs again from the root.
    Changed,
    /// The pieces do not settle (they cycle or a budget is used up): the
    /// step fails and is cut.
    Failed,
}

/// Corrections on a new frozen piece that one continuation step may make
/// (after [`PieceCheck::Changed`]) before the step counts as failed.
pub const MAX_PIECE_RETRIES: usize = 8;

/// Initial direction of the branch in the parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Start towards larger `p`.
    Increasing,
    /// Start towards smaller `p`.
    Decreasing,
}

/// Settings of [`continue_branch`] (builder).
///
/// ```
/// use stickslip::continuation::ContinuationSettings;
/// let s = ContinuationSettings::new((0.5, 1.6), 0.05)?.max_points(500).tolerance(1e-10)?;
/// assert_eq!(s.p_range(), (0.5, 1.6));
/// assert!(ContinuationSettings::new((1.0, 0.0), 0.1).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuationSettings {
    p_min: f64,
    p_max: f64,
    step: f64,
    step_min: f64,
    step_max: f64,
    max_points: usize,
    max_iterations: usize,
    target_iterations: usize,
    tol: f64,
    step_tol: f64,
    x_scale: Vec<f64>,
    p_scale: f64,
    direction: Direction,
    max_turn: f64,
    locate: bool,
}

impl ContinuationSettings {
    /// Continuation for `p ∈ [p_min, p_max]` with initial arc-length step
    /// `step` (scaled variables). Defaults: `Δs_min = step·10⁻⁶`,
    /// `Δs_max = 10·step`, 1000 points, 12 corrector iterations (target 4),
    /// `tol = 10⁻¹⁰`, `step_tol = 10⁻⁹`, unit scales, increasing `p`,
    /// `max_turn = 0.8` (cosine), bifurcations located.
    pub fn new(p_range: (f64, f64), step: f64) -> Result<Self> {
        finite("p_min", p_range.0)?;
        finite("p_max", p_range.1)?;
        if p_range.1 <= p_range.0 {
            return Err(Error::InvalidParameter {
                name: "p_max",
                value: p_range.1,
                reason: "the parameter range must satisfy p_min < p_max",
            });
        }
        positive("step", step)?;
        Ok(Self {
            p_min: p_range.0,
            p_max: p_range.1,
            step,
            step_min: step * 1e-6,
            step_max: step * 10.0,
            max_points: 1000,
            max_iterations: 12,
            target_iterations: 4,
            tol: 1e-10,
            step_tol: 1e-9,
            x_scale: Vec::new(),
            p_scale: 1.0,
            direction: Direction::Increasing,
            max_turn: 0.8,
            locate: true,
        })
    }
    /// Smallest and largest arc-length step, `0 < step_min ≤ step ≤ step_max`.
    pub fn step_bounds(self, step_min: f64, step_max: f64) -> Result<Self> {
        positive("step_min", step_min)?;
        positive("step_max", step_max)?;
        if !(step_min <= self.step && self.step <= step_max) {
            return Err(Error::InvalidParameter {
                name: "step_max",
                value: step_max,
                reason: "the bounds must satisfy step_min <= step <= step_max",
            });
        }
        Ok(Self {
            step_min,
            step_max,
            ..self
        })
    }
    /// Largest number of points on the branch (the start included), ≥ 2.
    pub fn max_points(self, max_points: usize) -> Self {
        Self {
            max_points: max_points.max(2),
            ..self
        }
    }
    /// Corrector iterations allowed per point (≥ 1) and the number aimed at
    /// by the step control (≥ 1, at most `max`).
    pub fn iterations(self, max: usize, target: usize) -> Self {
        let max = max.max(1);
        Self {
            max_iterations: max,
            target_iterations: target.clamp(1, max),
            ..self
        }
    }
    /// Residual tolerance `‖F‖_∞ ≤ tol` of the corrector (the scaled step
    /// tolerance becomes `10·tol`).
    pub fn tolerance(self, tol: f64) -> Result<Self> {
        positive("tol", tol)?;
        Ok(Self {
            tol,
            step_tol: 10.0 * tol,
            ..self
        })
    }
    /// Tolerance on the scaled Newton step `‖Δỹ‖₂` of the corrector.
    pub fn step_tolerance(self, step_tol: f64) -> Result<Self> {
        positive("step_tol", step_tol)?;
        Ok(Self { step_tol, ..self })
    }
    /// Typical magnitudes `σ_i > 0` of the unknowns (`x̃_i = x_i/σ_i`); length `n`.
    pub fn x_scale(self, x_scale: Vec<f64>) -> Result<Self> {
        for &s in &x_scale {
            positive("x_scale", s)?;
        }
        Ok(Self { x_scale, ..self })
    }
    /// Typical magnitude `σ_p > 0` of the parameter (`p̃ = p/σ_p`).
    pub fn p_scale(self, p_scale: f64) -> Result<Self> {
        positive("p_scale", p_scale)?;
        Ok(Self { p_scale, ..self })
    }
    /// Initial direction in `p`.
    pub fn direction(self, direction: Direction) -> Self {
        Self { direction, ..self }
    }
    /// Smallest accepted cosine between consecutive tangents, in `(−1, 1)`;
    /// a sharper turn halves the step (guards against jumping branches).
    pub fn max_turn(self, cosine: f64) -> Result<Self> {
        if !(cosine > -1.0 && cosine < 1.0) {
            return Err(Error::InvalidParameter {
                name: "max_turn",
                value: cosine,
                reason: "the cosine must lie in (-1, 1)",
            });
        }
        Ok(Self {
            max_turn: cosine,
            ..self
        })
    }
    /// Whether sign changes of test functions are located by bisection.
    pub fn locate(self, locate: bool) -> Self {
        Self { locate, ..self }
    }
    /// The parameter range.
    pub fn p_range(&self) -> (f64, f64) {
        (self.p_min, self.p_max)
    }
}

/// One converged point of a [`Branch`].
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// The unknowns `x`.
    pub x: Vec<f64>,
    /// The parameter `p`.
    pub p: f64,
    /// Unit tangent in scaled variables, `(t̃_x, t̃_p)` (length `n + 1`).
    pub tangent: Vec<f64>,
    /// Corrector iterations it took (0 for a start that was already converged).
    pub iterations: usize,
    /// Arc length from the start (scaled variables, along the chords).
    pub arc_length: f64,
    /// Values of the problem's test functions.
    pub tests: Vec<f64>,
    /// Stability, if the problem reports it.
    pub stable: Option<bool>,
}

/// What a [`SpecialPoint`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpecialKind {
    /// A turning point in `p` (the tangent's `p` component changes sign).
    Fold,
    /// A sign change of the problem's test function `k`.
    Test(usize),
}

/// A located bifurcation (or other zero of a test function) on a [`Branch`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpecialPoint {
    /// Which test function changed sign.
    pub kind: SpecialKind,
    /// It lies between `points[after]` and `points[after + 1]`.
    pub after: usize,
    /// The unknowns there.
    pub x: Vec<f64>,
    /// The parameter there.
    pub p: f64,
    /// `false` if the bisection could not converge a trial point: `x`, `p` are
    /// then the midpoint of the last bracket's chord.
    pub located: bool,
}

/// Why [`continue_branch`] stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The branch reached a bound of the parameter range (the last point lies on it).
    ParameterBound,
    /// The point budget [`ContinuationSettings::max_points`] is used up.
    PointBudget,
    /// The corrector failed at the smallest step: the error of the last try
    /// ([`Error::NoConvergence`], [`Error::SingularJacobian`] or the problem's own).
    CorrectorFailed(Error),
}

/// A solution branch: its points in arc-length order, the located special
/// points, and why it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Converged points, the corrected start first.
    pub points: Vec<BranchPoint>,
    /// Located sign changes of the fold test and the problem's test functions.
    pub special: Vec<SpecialPoint>,
    /// Why the continuation stopped.
    pub stop: StopReason,
}

impl Branch {
    /// The located folds (turning points in `p`).
    pub fn folds(&self) -> impl Iterator<Item = &SpecialPoint> + '_ {
        self.special.iter().filter(|s| s.kind == SpecialKind::Fold)
    }
}

/// Work space and scaling shared by the steps of one continuation.
struct Tracer<'a, P: ?Sized> {
    prob: &'a mut P,
    n: usize,
    sx: Vec<f64>,
    sp: f64,
    set: &'a ContinuationSettings,
    r: Vec<f64>,
    fx: DMatrix<f64>,
    fp: Vec<f64>,
    bordered: DMatrix<f64>,
    rhs: DVector<f64>,
    xbuf: Vec<f64>,
    last_iterations: usize,
}

/// A point in scaled variables `ỹ = (x̃, p̃)` (length `n + 1`).
type Scaled = Vec<f64>;

impl<P: ContinuationProblem + ?Sized> Tracer<'_, P> {
    fn unscale(&mut self, y: &[f64]) -> f64 {
        for ((xb, v), s) in self.xbuf.iter_mut().zip(y).zip(&self.sx) {
            *xb = v * s;
        }
        y[self.n] * self.sp
    }

    /// `F` at scaled `y` into `self.r`; returns `‖F‖_∞`.
    fn residual(&mut self, y: &[f64]) -> Result<f64> {
        let p = self.unscale(y);
        self.prob.residual(&self.xbuf, p, &mut self.r)?;
        let norm = self.r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if norm.is_finite() {
            Ok(norm)
        } else {
            Err(Error::NonFinite { t: p })
        }
    }

    /// The bordered matrix `[F_ỹ; cᵀ]` at scaled `y`.
    fn bordered(&mut self, y: &[f64], c: &[f64]) -> Result<()> {
        let n = self.n;
        let p = self.unscale(y);
        self.prob
            .jacobian(&self.xbuf, p, &mut self.fx, &mut self.fp)?;
        for i in 0..n {
            for j in 0..n {
                self.bordered[(i, j)] = self.fx[(i, j)] * self.sx[j];
            }
            self.bordered[(i, n)] = self.fp[i] * self.sp;
        }
        for (j, &cj) in c.iter().enumerate().take(n + 1) {
            self.bordered[(n, j)] = cj;
        }
        if self.bordered.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::NonFinite { t: p })
        }
    }

    /// Solves `bordered · z = rhs` in place of `rhs`; singular → error.
    fn solve_bordered(&mut self, p: f64) -> Result<()> {
        let lu = self.bordered.clone().lu();
        let u = lu.u();
        let (mut dmax, mut dmin) = (0.0f64, f64::INFINITY);
        for k in 0..=self.n {
            let d = u[(k, k)].abs();
            dmax = dmax.max(d);
            dmin = dmin.min(d);
        }
        let singular = || Error::SingularJacobian {
            what: "bordered continuation matrix",
            parameter: p,
        };
        if dmin.is_nan() || dmin <= 1e-13 * dmax {
            return Err(singular());
        }
        if !lu.solve_mut(&mut self.rhs) || self.rhs.iter().any(|v| !v.is_finite()) {
            return Err(singular());
        }
        Ok(())
    }

    /// Unit tangent at scaled `y`, oriented along `prev` (`[F_ỹ; prevᵀ] t = e_{n+1}`).
    fn tangent(&mut self, y: &[f64], prev: &[f64]) -> Result<Scaled> {
        self.bordered(y, prev)?;
        self.rhs.fill(0.0);
        self.rhs[self.n] = 1.0;
        let p = y[self.n] * self.sp;
        self.solve_bordered(p)?;
        let norm = self.rhs.norm();
        let mut t: Scaled = self.rhs.iter().map(|v| v / norm).collect();
        if dot(&t, prev) < 0.0 {
            t.iter_mut().for_each(|v| *v = -*v);
        }
        Ok(t)
    }

    /// Newton on `F(ỹ) = 0` with the extra equation `cᵀ ỹ = target` from `y`;
    /// returns the iterations used.
    fn correct(&mut self, y: &mut Scaled, c: &[f64], target: f64) -> Result<usize> {
        let n = self.n;
        let mut last = f64::INFINITY;
        for it in 1..=self.set.max_iterations {
            let rn = self.residual(y)?;
            self.bordered(y, c)?;
            for i in 0..n {
                self.rhs[i] = -self.r[i];
            }
            self.rhs[n] = target - dot(c, y);
            self.solve_bordered(y[n] * self.sp)?;
            let step = self.rhs.norm();
            for (v, d) in y.iter_mut().zip(self.rhs.iter()) {
                *v += d;
            }
            if rn <= self.set.tol && step <= self.set.step_tol {
                self.last_iterations = it;
                return Ok(it);
            }
            last = rn;
        }
        Err(Error::NoConvergence {
            what: "continuation corrector",
            iterations: self.set.max_iterations,
            residual: last,
        })
    }

    /// [`Self::correct`] with the piece of the start `y` frozen
    /// ([`ContinuationProblem::freeze_piece`]), re-run on the next piece while
    /// [`ContinuationProblem::check_piece`] reports [`PieceCheck::Changed`]
    /// (at most [`MAX_PIECE_RETRIES`] times); then the unit tangent at the
    /// root, oriented along `prev`, on the accepted piece. The piece is
    /// released before it returns. Returns the corrector iterations on the
    /// accepted piece (the step control's measure of nonlinearity; a change
    /// of piece is not) and the tangent.
    fn correct_on_piece(
        &mut self,
        y: &mut Scaled,
        c: &[f64],
        target: f64,
        prev: &[f64],
    ) -> Result<(usize, Scaled)> {
        let p = self.unscale(y);
        let out = match self.prob.freeze_piece(&self.xbuf, p) {
            Ok(()) => self.correct_pieces(y, c, target, prev),
            Err(e) => Err(e),
        };
        self.prob.release_piece();
        out
    }

    fn correct_pieces(
        &mut self,
        y: &mut Scaled,
        c: &[f64],
        target: f64,
        prev: &[f64],
    ) -> Result<(usize, Scaled)> {
        let mut total = 0;
        for _ in 0..=MAX_PIECE_RETRIES {
            let it = self.correct(y, c, target)?;
            total += it;
            let p = self.unscale(y);
            match self.prob.check_piece(&self.xbuf, p, self.set.tol)? {
                PieceCheck::Consistent => {
                    let t = self.tangent(y, prev)?;
                    return Ok((it, t));
                }
                PieceCheck::Changed => {}
                PieceCheck::Failed => break,
            }
        }
        Err(Error::NoConvergence {
            what: "continuation corrector (the active set of a piecewise-smooth problem \
                   does not settle)",
            iterations: total,
            residual: self.set.tol,
        })
    }

    /// Test functions and stability at a converged scaled point with tangent `t`.
    fn evaluate(&mut self, y: &[f64], t: &[f64]) -> Result<(Vec<f64>, Option<bool>)> {
        let n = self.n;
        let p = self.unscale(y);
        let tx: Vec<f64> = (0..n).map(|i| t[i] * self.sx[i]).collect();
        let mut tests = vec![0.0; self.prob.test_function_count()];
        self.prob
            .test_functions(&self.xbuf, p, (&tx, t[n] * self.sp), &mut tests)?;
        let stable = self.prob.stable(&self.xbuf, p)?;
        Ok((tests, stable))
    }

    fn point(&mut self, y: &[f64], t: Scaled, iterations: usize, arc: f64) -> Result<BranchPoint> {
        let (tests, stable) = self.evaluate(y, &t)?;
        let p = self.unscale(y);
        Ok(BranchPoint {
            x: self.xbuf.clone(),
            p,
            tangent: t,
            iterations,
            arc_length: arc,
            tests,
            stable,
        })
    }

    fn scaled(&self, pt: &BranchPoint) -> Scaled {
        let mut y: Scaled = pt.x.iter().zip(&self.sx).map(|(x, s)| x / s).collect();
        y.push(pt.p / self.sp);
        y
    }

    /// Value of test `kind` at the point on the arc `t_aᵀ(ỹ − ỹ_a) = s`.
    fn test_at(
        &mut self,
        ya: &[f64],
        ta: &[f64],
        s: f64,
        kind: SpecialKind,
    ) -> Result<(f64, Scaled)> {
        let mut y: Scaled = ya.iter().zip(ta).map(|(a, t)| a + s * t).collect();
        let target = dot(ta, ya) + s;
        let (_, t) = self.correct_on_piece(&mut y, ta, target, ta)?;
        let v = match kind {
            SpecialKind::Fold => t[self.n],
            SpecialKind::Test(k) => self.evaluate(&y, &t)?.0.get(k).copied().unwrap_or(0.0),
        };
        Ok((v, y))
    }

    /// Bisection on the arc between points `a` and `b` for a sign change of `kind`.
    fn locate(
        &mut self,
        a: &BranchPoint,
        b: &BranchPoint,
        va: f64,
        kind: SpecialKind,
        after: usize,
    ) -> SpecialPoint {
        let ya = self.scaled(a);
        let yb = self.scaled(b);
        let ta = a.tangent.clone();
        let chord: Scaled = yb.iter().zip(&ya).map(|(b, a)| b - a).collect();
        let (mut lo, mut hi) = (0.0, dot(&ta, &chord));
        let mut best: Option<Scaled> = None;
        let eps = 1e-12 * self.set.step_max;
        for _ in 0..200 {
            if (hi - lo).abs() <= eps {
                break;
            }
            let mid = 0.5 * (lo + hi);
            match self.test_at(&ya, &ta, mid, kind) {
                Ok((v, y)) => {
                    if (v > 0.0) == (va > 0.0) && v != 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                    best = Some(y);
                    if v == 0.0 {
                        break;
                    }
                }
                Err(_) => break,
            }
        }
        let located = best.is_some();
        let y = best.unwrap_or_else(|| ya.iter().zip(&yb).map(|(a, b)| 0.5 * (a + b)).collect());
        let p = self.unscale(&y);
        SpecialPoint {
            kind,
            after,
            x: self.xbuf.clone(),
            p,
            located,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Traces the branch of `F(x, p) = 0` through `(x0, p0)` (see the [module
/// docs](self) for the method).
///
/// The start is first corrected at fixed `p0` (Newton in `x`). Errors: no
/// unknowns or more than [`MAX_UNKNOWNS`], wrong lengths, `p0` outside the range, a start that does not converge
/// ([`Error::NoConvergence`]) or where `F_x` is singular so that no tangent can
/// be formed ([`Error::SingularJacobian`]). Once the branch has started, every
/// failure ends it with a documented [`StopReason`] and the partial branch.
pub fn continue_branch<P: ContinuationProblem + ?Sized>(
    problem: &mut P,
    x0: &[f64],
    p0: f64,
    settings: &ContinuationSettings,
) -> Result<Branch> {
    let n = problem.dim();
    if n == 0 || n > MAX_UNKNOWNS {
        return Err(Error::Unsupported {
            what: "continuation of this many unknowns",
            reason: "the dense bordered corrector takes 1 ..= continuation::MAX_UNKNOWNS (20000) unknowns",
        });
    }
    if x0.len() != n {
        return Err(Error::DimensionMismatch {
            what: "initial unknowns x0",
            expected: n,
            found: x0.len(),
        });
    }
    if !settings.x_scale.is_empty() && settings.x_scale.len() != n {
        return Err(Error::DimensionMismatch {
            what: "x_scale",
            expected: n,
            found: settings.x_scale.len(),
        });
    }
    finite("p0", p0)?;
    if p0 < settings.p_min || p0 > settings.p_max {
        return Err(Error::InvalidParameter {
            name: "p0",
            value: p0,
            reason: "the start must lie inside the parameter range",
        });
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "x0",
            value: x0[i],
            reason: "every component must be finite",
        });
    }
    let sx = if settings.x_scale.is_empty() {
        vec![1.0; n]
    } else {
        settings.x_scale.clone()
    };
    let mut tr = Tracer {
        prob: problem,
        n,
        sp: settings.p_scale,
        sx,
        set: settings,
        r: vec![0.0; n],
        fx: DMatrix::zeros(n, n),
        fp: vec![0.0; n],
        bordered: DMatrix::zeros(n + 1, n + 1),
        rhs: DVector::zeros(n + 1),
        xbuf: vec![0.0; n],
        last_iterations: 0,
    };
    // start: Newton in x at fixed p0 (the extra equation p̃ = p̃0)
    let mut e_p = vec![0.0; n + 1];
    e_p[n] = match settings.direction {
        Direction::Increasing => 1.0,
        Direction::Decreasing => -1.0,
    };
    let mut y: Scaled = x0.iter().zip(&tr.sx).map(|(x, s)| x / s).collect();
    y.push(p0 / tr.sp);
    let (start_iterations, t0) = tr.correct_on_piece(&mut y, &e_p, e_p[n] * p0 / tr.sp, &e_p)?;
    let first = tr.point(&y, t0, start_iterations, 0.0)?;
    let mut points = vec![first];
    let mut special = Vec::new();
    let mut ds = settings.step;
    let stop = loop {
        if points.len() >= settings.max_points {
            break StopReason::PointBudget;
        }
        let Some(last) = points.last() else {
            break StopReason::PointBudget;
        };
        let ya = tr.scaled(last);
        let ta = last.tangent.clone();
        let arc_a = last.arc_length;
        let mut yp: Scaled = ya.iter().zip(&ta).map(|(a, t)| a + ds * t).collect();
        let target = dot(&ta, &ya) + ds;
        let attempt = tr.correct_on_piece(&mut yp, &ta, target, &ta);
        let (iterations, t) = match attempt {
            Ok((it, t)) if dot(&t, &ta) >= settings.max_turn => (it, t),
            Ok(_) | Err(_) => {
                let error = match attempt {
                    Err(e) => e,
                    Ok(_) => Error::NoConvergence {
                        what: "continuation step (tangent turned too sharply)",
                        iterations: tr.last_iterations,
                        residual: 0.0,
                    },
                };
                if ds <= settings.step_min {
                    break StopReason::CorrectorFailed(error);
                }
                ds = (0.5 * ds).max(settings.step_min);
                continue;
            }
        };
        // parameter bound: put the last point onto it (Newton in x at fixed p)
        let p_new = yp[n] * tr.sp;
        let bound = if p_new > settings.p_max {
            Some(settings.p_max)
        } else if p_new < settings.p_min {
            Some(settings.p_min)
        } else {
            None
        };
        let chord = |y: &[f64]| -> f64 {
            y.iter()
                .zip(&ya)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        };
        if let Some(pb) = bound {
            let frac = (pb - ya[n] * tr.sp) / (p_new - ya[n] * tr.sp);
            let mut yb: Scaled = ya
                .iter()
                .zip(&yp)
                .map(|(a, b)| a + frac * (b - a))
                .collect();
            let mut e = vec![0.0; n + 1];
            e[n] = 1.0;
            let res = tr.correct_on_piece(&mut yb, &e, pb / tr.sp, &ta);
            if let Ok((it, tb)) = res {
                let arc = arc_a + chord(&yb);
                if let Ok(pt) = tr.point(&yb, tb, it, arc) {
                    push_point(&mut tr, &mut points, &mut special, pt);
                }
            }
            break StopReason::ParameterBound;
        }
        let arc = arc_a + chord(&yp);
        match tr.point(&yp, t, iterations, arc) {
            Ok(pt) => push_point(&mut tr, &mut points, &mut special, pt),
            Err(error) => {
                if ds <= settings.step_min {
                    break StopReason::CorrectorFailed(error);
                }
                ds = (0.5 * ds).max(settings.step_min);
                continue;
            }
        }
        let factor = (settings.target_iterations as f64 / iterations.max(1) as f64).clamp(0.5, 2.0);
        ds = (ds * factor).clamp(settings.step_min, settings.step_max);
    };
    Ok(Branch {
        points,
        special,
        stop,
    })
}

/// Appends `pt`, then locates sign changes of the tests against the previous point.
fn push_point<P: ContinuationProblem + ?Sized>(
    tr: &mut Tracer<'_, P>,
    points: &mut Vec<BranchPoint>,
    special: &mut Vec<SpecialPoint>,
    pt: BranchPoint,
) {
    let n = tr.n;
    if let Some(prev) = points.last() {
        let after = points.len() - 1;
        let mut changes = Vec::new();
        if (prev.tangent[n] > 0.0) != (pt.tangent[n] > 0.0) {
            changes.push((SpecialKind::Fold, prev.tangent[n]));
        }
        for (k, (a, b)) in prev.tests.iter().zip(&pt.tests).enumerate() {
            if (*a > 0.0) != (*b > 0.0) {
                changes.push((SpecialKind::Test(k), *a));
            }
        }
        for (kind, va) in changes {
            let sp = if tr.set.locate {
                tr.locate(prev, &pt, va, kind, after)
            } else {
                SpecialPoint {
                    kind,
                    after,
                    x: pt.x.clone(),
                    p: pt.p,
                    located: false,
                }
            };
            special.push(sp);
        }
    }
    points.push(pt);
}

//! The one-step contact problem of a Moreau–Jean step: a relay (box) problem
//! with a velocity-dependent kinetic value, solved by a primal–dual active-set
//! method with Newton inner iterations, projected Gauss–Seidel as fallback.
//!
//! # Problem (module docs, eq. MJ-6)
//!
//! Find impulses `P ∈ ℝᵐ` and relative velocities `u = u_free − G P` with,
//! for every contact `i` (`b_i = h N_i`, `f_s` static, `g` kinetic):
//!
//! * stick: `u_i = 0`, `|P_i| ≤ b_i f_s,i`;
//! * slip:  `u_i ≠ 0`, `P_i = sign(u_i) b_i g_i(|u_i|)`.
//!
//! With `z = P`, `w = −u`, `q = −u_free` this is the relay problem
//! `w = G z + q`, `−w ∈ N_[−b f_s, b f_s](z)` of Siconos' `Relay` solvers
//! (Acary & Brogliato 2008, sec. 12.3), with the upper bound lowered to the
//! kinetic value off stick.
//!
//! # Algorithm
//!
//! Modes `σ_i ∈ {stick, slip+, slip−}` and impulses are warm-started from
//! the previous step. For fixed modes the equations
//! `(G P)_i = u_free,i` (stick) and `P_i − σ_i b_i g_i(σ_i u_i) = 0` (slip)
//! are the pieces of the natural-map residual of the relay problem, and the
//! solver is a semi-smooth Newton method on it (Acary & Brogliato 2008,
//! ch. 12–13; the primal–dual active-set method of Hintermüller, Ito &
//! Kunisch, SIAM J. Optim. 13(3), 2003, is the same iteration): every
//! iteration evaluates `u = u_free − G P` once, updates the modes of *all*
//! violated contacts at once from that iterate — a sticking contact whose
//! impulse leaves its static box slips in the direction of the impulse, a
//! slipping contact whose velocity reverses sticks — and takes one Newton
//! step of the current mode set (exact in one step for constant kinetic
//! friction). A Newton step that raises the residual of an unchanged mode
//! set is halved (at most 8 times): backtracking on the residual norm, the
//! globalisation of Siconos' non-smooth Newton solvers (`NonSmoothNewton.h`,
//! Armijo search on the merit function after Kanzow & Kleinmichel 1998).
//! A contact keeps its mode while the mode is admissible — the selection
//! rule where a kinetic drop makes stick and slip both admissible (module
//! docs). Every loop is capped: at most `active_set` mode sets, `newton`
//! Newton steps per mode set, `active_set · newton` evaluations; if the
//! iteration has not settled within its caps, projected Gauss–Seidel with
//! the same scalar rules takes over from the warm start (capped too), and
//! if that fails the step reports non-convergence (Siconos issue 214: never
//! 100 000 sweeps on a contact at rest).
//!
//! # Front walk
//!
//! Where a long stuck stretch breaks inside one step, the first mode update
//! releases every contact whose stuck impulse exceeds its box — more than
//! the solution releases — and the plain active-set rule then re-sticks
//! only the contact at each edge of an over-released stretch per iteration
//! (only there does the velocity reverse: inside, the impulses sit at the
//! bound and the velocities are the small free ones), so the iteration
//! count grows with the stretch length (276 iterations in one step of the
//! 3000-blade ring, `docs/performance.md`). The front walk moves such a
//! front in one iteration: for `G` the second-difference operator of a
//! chain of unit bodies, a stuck stretch whose impulse profile meets the
//! bound with slope `D` at the re-stuck edge contact `e` (its velocity
//! deficit, `D = −σ_e u_e / G_ee`) continues into the slipping stretch, its
//! slope falling by `σ u_j / G_jj` per contact (`(G P)_j = u_free,j` on a
//! stuck contact), until it reaches zero. So every re-stuck contact re-sticks
//! its neighbours along the contact index that slip in the same direction
//! while `D − Σ σ u_j / G_jj > 0`. The walk only proposes modes: the Newton
//! step of the new mode set and the next mode update check them against the
//! full `G`, and after [`FRONT_WALK_ITERATIONS`] iterations the plain rule
//! continues alone (no cycling through the walk). Measured with
//! `examples/nonsmooth_cost.rs`: the most iterations in a step of the
//! 3000-blade 1-ND ring fall from 276 to 9 (`docs/performance.md`).

use nalgebra::DMatrix;

use super::SetValuedLaw;
use crate::error::{Error, Result};
use crate::integrate::linalg::DenseLu;

/// Mode of a contact in the one-step problem.
pub(crate) const STICK: i8 = 0;

/// Caps and tolerance of the one-step solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Caps {
    pub(crate) tol: f64,
    pub(crate) active_set: usize,
    pub(crate) newton: usize,
    pub(crate) sweeps: usize,
    /// Front walks (module docs) in the first [`FRONT_WALK_ITERATIONS`]
    /// iterations.
    pub(crate) front_walk: bool,
    /// Local Newton steps (module docs) after the first iteration.
    pub(crate) local_newton: bool,
}

/// A slipping contact's Newton row couples its impulse change to a
/// neighbour's with weight at most `c = h N |g′| G_jj` (`|G_jk| ≤ G_jj` on
/// equal bodies); the closure of a local Newton step walks through slipping
/// contacts until the product of these weights falls below this.
const LOCAL_COUPLING: f64 = 1e-17;

/// Local Newton steps are taken while the closure holds at most this share
/// of the contacts (`m / LOCAL_SHARE`).
const LOCAL_SHARE: usize = 4;

/// Iterations of a solve in which re-stuck contacts start a front walk;
/// later iterations are the plain primal–dual active set, so a walk that
/// proposes wrong modes cannot make the iteration cycle.
pub(crate) const FRONT_WALK_ITERATIONS: usize = 12;

/// What one solve did.
///
/// ```
/// use stickslip::nonsmooth::OneStepReport;
/// let r = OneStepReport::default();
/// assert!(!r.fallback && r.iterations == 0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OneStepReport {
    /// Semi-smooth Newton iterations: evaluations of `u = u_free − G P`
    /// (each followed by a mode update, and a Newton step unless converged).
    pub iterations: usize,
    /// Newton steps (linear solves of a fixed mode set).
    pub newton: usize,
    /// Of these, local Newton steps (restricted to the contacts not yet
    /// within the tolerance and those coupled to them, module docs).
    pub local_newton: usize,
    /// Projected Gauss–Seidel sweeps (0 unless the fallback ran).
    pub sweeps: usize,
    /// Whether the Gauss–Seidel fallback was needed.
    pub fallback: bool,
    /// Scaled residual of the solution: the largest violation of the contact
    /// law in impulse units, divided by `max_i h N_i f_s,i` (eq. MJ-7).
    pub residual: f64,
    /// Number of sticking contacts.
    pub stuck: usize,
}

/// The Delassus operator `G` as the one-step solver uses it: dense
/// ([`DenseDelassus`]) or applied in `O(N)` on a banded structure
/// ([`Ring`](super::ring::Ring)).
pub(crate) trait Delassus {
    /// `G_ii`.
    fn diag(&self, i: usize) -> f64;
    /// `u = u_free − G p`. The solver's last call (or
    /// [`Self::shift_velocities`]) is at its final `p`.
    fn velocities(&mut self, u_free: &[f64], p: &[f64], u: &mut [f64]);
    /// [`Self::velocities`] at `p`, which differs from the `p` of the last
    /// evaluation by `t δP`, `δP` the last [`Self::solve_rows`] solution: a
    /// banded operator updates `u` from that solve (`G δP = H y`, MJ-9)
    /// without a solve of its own.
    fn shift_velocities(&mut self, _t: f64, u_free: &[f64], p: &[f64], u: &mut [f64]) {
        self.velocities(u_free, p, u);
    }
    /// Solves `(diag(α) G + diag(β)) x = rhs` in place; `false` if singular.
    fn solve_rows(&mut self, alpha: &[f64], beta: &[f64], rhs: &mut [f64]) -> bool;
    /// `Σ_{k≠i} G_ik p_k`.
    fn offdiag_dot(&mut self, i: usize, p: &[f64]) -> f64;
    /// [`Self::solve_rows`] restricted to the contacts with `active[i]`:
    /// the others keep `δP_i = 0` (their entries of `rhs` must be 0 and are
    /// returned 0). `None` where the operator has no local solve or the
    /// active contacts are too many for one to pay; the caller then solves
    /// all rows. `Some(false)` if singular.
    /// Whether [`Self::solve_rows_local`] can return `Some`.
    fn has_local_solve(&self) -> bool {
        false
    }
    fn solve_rows_local(
        &mut self,
        _alpha: &[f64],
        _beta: &[f64],
        _rhs: &mut [f64],
        _active: &[bool],
    ) -> Option<bool> {
        None
    }
}

/// A dense Delassus operator with its Newton workspace.
#[derive(Debug, Clone)]
pub(crate) struct DenseDelassus {
    pub(crate) g: DMatrix<f64>,
    lu: DenseLu,
    jac: Vec<f64>,
}

impl DenseDelassus {
    pub(crate) fn new(g: DMatrix<f64>) -> Self {
        let m = g.nrows();
        Self {
            g,
            lu: DenseLu::new(m),
            jac: vec![0.0; m * m],
        }
    }
}

#[allow(clippy::needless_range_loop)]
impl Delassus for DenseDelassus {
    #[inline]
    fn diag(&self, i: usize) -> f64 {
        self.g[(i, i)]
    }
    fn velocities(&mut self, u_free: &[f64], p: &[f64], u: &mut [f64]) {
        let m = u.len();
        for i in 0..m {
            let mut acc = u_free[i];
            for k in 0..m {
                acc -= self.g[(i, k)] * p[k];
            }
            u[i] = acc;
        }
    }
    fn solve_rows(&mut self, alpha: &[f64], beta: &[f64], rhs: &mut [f64]) -> bool {
        let m = rhs.len();
        // column-major
        for i in 0..m {
            for k in 0..m {
                self.jac[k * m + i] = alpha[i] * self.g[(i, k)];
            }
            self.jac[i * m + i] += beta[i];
        }
        let jac = &self.jac;
        if self.lu.factor_with(|r, c| jac[c * m + r]).is_err() {
            return false;
        }
        self.lu.solve(rhs);
        true
    }
    fn offdiag_dot(&mut self, i: usize, p: &[f64]) -> f64 {
        let mut acc = 0.0;
        for (k, &pk) in p.iter().enumerate() {
            if k != i {
                acc += self.g[(i, k)] * pk;
            }
        }
        acc
    }
}

/// Workspace of the one-step solver: every buffer sized once (no allocation
/// per step).
#[derive(Debug, Clone)]
pub(crate) struct RelaySolver {
    m: usize,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    res: Vec<f64>,
    step: Vec<f64>,
    /// `g′(σ_i u_i)` of the slipping contacts at the last residual (the
    /// Newton matrix reuses it: the same `u` and modes).
    slope: Vec<f64>,
    /// Contacts of a local Newton step.
    active: Vec<bool>,
    /// Contacts whose residual exceeds the tolerance.
    dirty: Vec<bool>,
    u: Vec<f64>,
    p_save: Vec<f64>,
    mode_save: Vec<i8>,
    /// Contacts the active-set rule re-stuck in this iteration (their
    /// velocity reversed) and their slip directions: the seeds of the
    /// front walk.
    seeds: Vec<usize>,
    seed_sign: Vec<i8>,
}

impl RelaySolver {
    pub(crate) fn new(m: usize) -> Self {
        Self {
            m,
            alpha: vec![0.0; m],
            beta: vec![0.0; m],
            res: vec![0.0; m],
            step: vec![0.0; m],
            slope: vec![0.0; m],
            active: vec![false; m],
            dirty: vec![false; m],
            u: vec![0.0; m],
            p_save: vec![0.0; m],
            mode_save: vec![STICK; m],
            seeds: Vec::with_capacity(m),
            seed_sign: Vec::with_capacity(m),
        }
    }

    /// Residual of the equations of the current modes into `self.res`
    /// (stick: `u_i`; slip: `P_i − σ_i b_i g_i(σ_i u_i)`), and its largest
    /// entry in impulse units (stick rows divided by `G_ii`).
    fn fixed_mode_residual<L: SetValuedLaw, D: Delassus>(
        &mut self,
        g: &D,
        b: &[f64],
        laws: &[&L],
        p: &[f64],
        mode: &[i8],
    ) -> f64 {
        let mut worst: f64 = 0.0;
        for i in 0..self.m {
            let (r, w) = if mode[i] == STICK {
                (self.u[i], self.u[i].abs() / g.diag(i))
            } else {
                let s = f64::from(mode[i]);
                let (gv, dg) = laws[i].kinetic(s * self.u[i]);
                self.slope[i] = dg;
                let r = p[i] - s * b[i] * gv;
                (r, r.abs())
            };
            self.res[i] = r;
            worst = worst.max(if w.is_nan() { f64::INFINITY } else { w });
        }
        worst
    }

    /// The front walk (module docs): every slipping contact `e` that the
    /// active-set rule just re-stuck because its velocity reversed carries
    /// a deficit `D = −σ_e u_e / G_ee` (impulse units); walking from `e`
    /// along the contact index in both directions through contacts that
    /// slip in the same direction `σ_e`, each is re-stuck while
    /// `D − σ_e u_j / G_jj > 0`, subtracting its own slip. On a chain of
    /// unit bodies (`G` the second-difference operator) this is where a
    /// stuck cluster whose impulse profile meets the bound with slope `D`
    /// ends when the slip velocities `σ u_j` bend it back (the slope
    /// falls by `σ u_j / G_jj` per contact): the front moves as far as
    /// the deficit carries it instead of one contact per iteration. Only
    /// modes change; every walk stops at the first contact not slipping in
    /// `σ_e`, so all walks together touch each contact at most twice.
    fn front_walk<D: Delassus>(&mut self, g: &D, mode: &mut [i8]) {
        let m = self.m;
        for si in 0..self.seeds.len() {
            let e = self.seeds[si];
            let s = self.seed_sign[si];
            if s == 0 {
                continue;
            }
            let sf = f64::from(s);
            let deficit = -sf * self.u[e] / g.diag(e);
            for dir in [1usize, m - 1] {
                let mut d = deficit;
                let mut j = (e + dir) % m;
                while j != e && mode[j] == s {
                    let slip = sf * self.u[j] / g.diag(j);
                    let rest = d - slip;
                    // NaN (a non-finite velocity) ends the walk too
                    if rest.is_nan() || rest <= 0.0 {
                        break;
                    }
                    d = rest;
                    mode[j] = STICK;
                    j = (j + dir) % m;
                }
            }
        }
    }

    /// The contacts of a local Newton step (module docs) into
    /// `self.active`: every contact whose residual exceeds the tolerance,
    /// and from each along the contact index in both directions the stuck
    /// contacts next to it and the slipping contacts until the product of
    /// their coupling weights `h N |g′| G_jj` falls below
    /// [`LOCAL_COUPLING`]. `false` if they are more than `m /`
    /// [`LOCAL_SHARE`] (a full step then pays), or none.
    #[allow(clippy::needless_range_loop)]
    fn mark_local<D: Delassus>(&mut self, g: &D, b: &[f64], mode: &[i8], tol_abs: f64) -> bool {
        let m = self.m;
        self.active.fill(false);
        let limit = m / LOCAL_SHARE;
        let mut count = 0usize;
        let mut any = false;
        // total walk length capped: the closure is abandoned beyond it
        let mut work = 0usize;
        for i in 0..m {
            let w = if mode[i] == STICK {
                self.res[i].abs() / g.diag(i)
            } else {
                self.res[i].abs()
            };
            // NaN counts as dirty
            self.dirty[i] = w.is_nan() || w > tol_abs;
        }
        for i in 0..m {
            if self.dirty[i] {
                any = true;
                if !self.active[i] {
                    self.active[i] = true;
                    count += 1;
                }
                for dir in [1usize, m - 1] {
                    let mut prod = 1.0;
                    let mut j = (i + dir) % m;
                    while j != i {
                        work += 1;
                        if work > 2 * m {
                            return false;
                        }
                        if !self.active[j] {
                            self.active[j] = true;
                            count += 1;
                        }
                        // the walk of that contact covers the rest
                        if self.dirty[j] {
                            break;
                        }
                        if mode[j] != STICK {
                            prod *= b[j] * self.slope[j].abs() * g.diag(j);
                            if prod.is_nan() || prod < LOCAL_COUPLING {
                                break;
                            }
                        }
                        j = (j + dir) % m;
                    }
                }
                if count > limit {
                    return false;
                }
            }
        }
        any
    }

    /// Solves the one-step problem; `p`, `mode` carry the warm start in and
    /// the solution out, `u` receives the relative velocities.
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    pub(crate) fn solve<L: SetValuedLaw, D: Delassus>(
        &mut self,
        g: &mut D,
        u_free: &[f64],
        b: &[f64],
        laws: &[&L],
        caps: &Caps,
        p: &mut [f64],
        mode: &mut [i8],
        u: &mut [f64],
    ) -> OneStepReport {
        let m = self.m;
        let scale = (0..m)
            .map(|i| b[i] * laws[i].static_coefficient())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut rep = OneStepReport::default();
        if m == 0 {
            return rep;
        }
        // Tikhonov shift of the stick rows: G is singular where contact
        // directions are dependent (a closed ring: Σ w_j = 0), the impulses
        // then non-unique while the motion is not
        let shift = 1e-10 * (0..m).map(|i| g.diag(i)).fold(0.0, f64::max);
        let reference = (0..m)
            .map(|i| u_free[i].abs() / g.diag(i))
            .fold(0.0, f64::max)
            + p.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
        // what the tolerance can ask for above round-off
        let floor = 64.0 * f64::EPSILON * reference;
        let tol_abs = 0.1 * caps.tol * scale + floor;
        self.p_save.copy_from_slice(p);
        self.mode_save.copy_from_slice(mode);
        // semi-smooth Newton on the natural-map residual with the modes
        // updated from every iterate (module docs): one evaluation of
        // u = u_free − G P per iteration, one Newton solve per iteration
        let max_evals = caps.active_set.saturating_mul(caps.newton.max(1)).max(1);
        let mut settled = false;
        let mut sets = 1usize; // distinct mode sets visited
        let mut since_change = 0usize; // Newton solves with the current mode set
        let mut prev_worst = f64::INFINITY; // residual before the last step, same modes
        let mut halvings = 0usize;
        let mut evals = 0usize;
        // p moved by `t δP` since the last evaluation (δP the last Newton step)
        let mut moved: Option<f64> = None;
        let mut frac = 1.0; // the share of δP in `self.step` after halvings
        while evals < max_evals {
            evals += 1;
            rep.iterations += 1;
            match moved.take() {
                Some(t) => g.shift_velocities(t, u_free, p, &mut self.u),
                None => g.velocities(u_free, p, &mut self.u),
            }
            let mut worst = self.fixed_mode_residual(g, b, laws, p, mode);
            if !worst.is_finite() {
                break;
            }
            // globalisation: a Newton step of a fixed mode set that raised
            // the residual is halved (at most 8 times; Armijo-type
            // backtracking on the residual norm, as Siconos' non-smooth
            // Newton solvers do on their merit function)
            if since_change > 0 && worst > prev_worst && worst > tol_abs && halvings < 8 {
                halvings += 1;
                for i in 0..m {
                    self.step[i] *= 0.5;
                    p[i] -= self.step[i];
                }
                frac *= 0.5;
                moved = Some(-frac);
                continue;
            }
            // mode update from this iterate: every violated contact at once
            let mut changed = false;
            self.seeds.clear();
            self.seed_sign.clear();
            for i in 0..m {
                let box_i = b[i] * laws[i].static_coefficient();
                if mode[i] == STICK {
                    if p[i].abs() > box_i * (1.0 + caps.tol) {
                        mode[i] = if p[i] > 0.0 { 1 } else { -1 };
                        changed = true;
                    }
                } else {
                    let mode_before = mode[i];
                    let s = f64::from(mode[i]);
                    if s * self.u[i] < -caps.tol * scale * g.diag(i) {
                        mode[i] = STICK;
                        changed = true;
                        self.seeds.push(i);
                        self.seed_sign.push(mode_before);
                    }
                }
            }
            if changed && caps.front_walk && evals <= FRONT_WALK_ITERATIONS {
                self.front_walk(g, mode);
            }
            if changed {
                sets += 1;
                if sets > caps.active_set {
                    break;
                }
                since_change = 0;
                worst = self.fixed_mode_residual(g, b, laws, p, mode);
            } else if worst <= tol_abs {
                settled = true;
                break;
            }
            if since_change >= caps.newton.max(1) {
                break;
            }
            // Newton step of the current mode set: Jacobian rows α_i G_i· + β_i e_i
            for i in 0..m {
                if mode[i] == STICK {
                    self.alpha[i] = -1.0;
                    self.beta[i] = -shift;
                } else {
                    // g′(σ_i u_i) from the residual just evaluated (same u, modes)
                    let dg = self.slope[i];
                    // a slope below any effect on the step (and clear of
                    // subnormal arithmetic) counts as zero
                    let dg = if (b[i] * dg).abs() < 1e-200 { 0.0 } else { dg };
                    // d/dP_k [P_i − s b g(s u_i)] = δ_ik + b g'(s u_i) G_ik
                    self.alpha[i] = b[i] * dg;
                    self.beta[i] = 1.0;
                }
            }
            for i in 0..m {
                self.step[i] = -self.res[i];
            }
            rep.newton += 1;
            let local = caps.local_newton
                && evals > 1
                && g.has_local_solve()
                && self.mark_local(g, b, mode, tol_abs);
            let solved = match local {
                true => {
                    for i in 0..m {
                        if !self.active[i] {
                            self.step[i] = 0.0;
                        }
                    }
                    let r =
                        g.solve_rows_local(&self.alpha, &self.beta, &mut self.step, &self.active);
                    if r.is_none() {
                        for i in 0..m {
                            self.step[i] = -self.res[i];
                        }
                    }
                    r
                }
                false => None,
            };
            let solved = match solved {
                Some(ok) => {
                    rep.local_newton += 1;
                    ok
                }
                None => g.solve_rows(&self.alpha, &self.beta, &mut self.step),
            };
            if !solved {
                break;
            }
            for i in 0..m {
                p[i] += self.step[i];
            }
            moved = Some(1.0);
            frac = 1.0;
            since_change += 1;
            prev_worst = worst;
            halvings = 0;
        }
        if !settled {
            // restart from the warm start with projected Gauss–Seidel
            rep.fallback = true;
            p.copy_from_slice(&self.p_save);
            mode.copy_from_slice(&self.mode_save);
            for _ in 0..caps.sweeps {
                rep.sweeps += 1;
                let mut change: f64 = 0.0;
                for i in 0..m {
                    let ut = u_free[i] - g.offdiag_dot(i, p);
                    let (pi, mi) = scalar(ut, g.diag(i), b[i], laws[i], mode[i]);
                    change = change.max((pi - p[i]).abs());
                    p[i] = pi;
                    mode[i] = mi;
                }
                if !change.is_finite() {
                    break;
                }
                if change <= tol_abs {
                    break;
                }
            }
        }
        if !settled {
            // settled: `self.u` is already `u_free − G p` of the final `p`
            // (evaluated at the top of the last iteration, `p` unchanged since)
            g.velocities(u_free, p, &mut self.u);
        }
        // a slipping contact that ends the step at rest sticks (its impulse
        // lies in the static box): the end of a slip phase, or a redundant
        // contact of a locked ring carrying the kinetic value
        for i in 0..m {
            if mode[i] != STICK && self.u[i].abs() <= tol_abs * g.diag(i) {
                mode[i] = STICK;
            }
        }
        u.copy_from_slice(&self.u);
        rep.residual = residual(g, &self.u, b, laws, p, mode) / scale;
        rep.stuck = mode.iter().filter(|&&s| s == STICK).count();
        rep
    }
}

/// Largest violation of the contact law in impulse units (eq. MJ-7).
fn residual<L: SetValuedLaw, D: Delassus>(
    g: &D,
    u: &[f64],
    b: &[f64],
    laws: &[&L],
    p: &[f64],
    mode: &[i8],
) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..u.len() {
        let box_i = b[i] * laws[i].static_coefficient();
        // the larger of the contact's two violations (not their sum: the
        // mode update admits a stuck impulse up to `tol` beyond its box and
        // a slip velocity up to `tol` reversed, beside an equation residual
        // within `tol_abs`, and such a solution passes MJ-7's `tol`)
        let r = if mode[i] == STICK {
            (u[i].abs() / g.diag(i)).max((p[i].abs() - box_i).max(0.0))
        } else {
            let s = f64::from(mode[i]);
            let (gv, _) = laws[i].kinetic(s * u[i]);
            (p[i] - s * b[i] * gv)
                .abs()
                .max((-s * u[i]).max(0.0) / g.diag(i))
        };
        worst = worst.max(if r.is_nan() { f64::INFINITY } else { r });
    }
    worst
}

/// The scalar problem of contact `i` with the others frozen:
/// `u = ũ − G_ii P`, `P ∈ b F(u)`. Keeps a slipping mode while its slip
/// solution exists, otherwise sticks if the static box allows, otherwise
/// slips along `ũ`.
fn scalar<L: SetValuedLaw>(ut: f64, gii: f64, b: f64, law: &L, mode: i8) -> (f64, i8) {
    let c = gii * b;
    let slip_exists = |s: f64| s * ut > c * law.kinetic(0.0).0;
    if mode != STICK && slip_exists(f64::from(mode)) {
        let s = f64::from(mode);
        return (s * b * law.kinetic(slip_speed(s * ut, c, law)).0, mode);
    }
    if ut.abs() <= c * law.static_coefficient() {
        return (ut / gii, STICK);
    }
    let s: i8 = if ut > 0.0 { 1 } else { -1 };
    let sf = f64::from(s);
    (sf * b * law.kinetic(slip_speed(sf * ut, c, law)).0, s)
}

/// Root `v > 0` of `v + c g(v) = a` (with `a > c g(0+)`), by safeguarded
/// Newton in `(0, a]` (at most 100 iterations).
fn slip_speed<L: SetValuedLaw>(a: f64, c: f64, law: &L) -> f64 {
    let (mut lo, mut hi) = (0.0, a);
    let mut v = (a - c * law.kinetic(a).0).clamp(0.0, a);
    for _ in 0..100 {
        let (gv, dg) = law.kinetic(v);
        let phi = v + c * gv - a;
        if phi > 0.0 {
            hi = v;
        } else {
            lo = v;
        }
        let d = 1.0 + c * dg;
        let mut next = if d > 0.0 { v - phi / d } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - v).abs() <= 1e-15 * a.abs().max(f64::MIN_POSITIVE) {
            return next;
        }
        v = next;
    }
    v
}

/// A relay (box) problem `w = G z + q`, `z ∈ [−bound, bound]` componentwise,
/// `−w ∈ N_box(z)`: `z_i = bound_i ⇒ w_i ≤ 0`, `z_i = −bound_i ⇒ w_i ≥ 0`,
/// `|z_i| < bound_i ⇒ w_i = 0` (Siconos' `Relay`; Acary & Brogliato 2008,
/// sec. 12.3). Solved by the one-step solver of the Moreau–Jean scheme with
/// `f_s = f_k = 1`, `h N = bound` (so `P = z`, `u = −w`, `u_free = −q`).
///
/// Returns `(z, w, report)`. `G` must be `m × m` with positive diagonal, `q`
/// and `bound` of length `m`, bounds positive, everything finite.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::nonsmooth::solve_relay;
/// // the Siconos relay unit test: both components at the upper bound
/// let g = DMatrix::from_diagonal_element(2, 2, 0.002);
/// let (z, w, _) = solve_relay(&g, &[-0.996, -2.996], &[1.0, 1.0])?;
/// assert_eq!(z, vec![1.0, 1.0]);
/// assert!((w[0] + 0.994).abs() < 1e-12 && (w[1] + 2.994).abs() < 1e-12);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub fn solve_relay(
    g: &DMatrix<f64>,
    q: &[f64],
    bound: &[f64],
) -> Result<(Vec<f64>, Vec<f64>, OneStepReport)> {
    let m = q.len();
    if g.nrows() != m || g.ncols() != m {
        return Err(Error::DimensionMismatch {
            what: "rows and columns of the relay matrix G",
            expected: m,
            found: g.nrows().max(g.ncols()),
        });
    }
    if bound.len() != m {
        return Err(Error::DimensionMismatch {
            what: "relay bounds",
            expected: m,
            found: bound.len(),
        });
    }
    for (i, &b) in bound.iter().enumerate() {
        crate::error::positive("bound", b)?;
        crate::error::finite("q", q[i])?;
        let d = g[(i, i)];
        crate::error::positive("G_ii", d)?;
    }
    if let Some(v) = g.iter().find(|v| !v.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "G",
            value: *v,
            reason: "every entry of the relay matrix must be finite",
        });
    }
    let unit = crate::friction::StaticKinetic::new(1.0, 1.0)?;
    let laws = vec![&unit; m];
    let u_free: Vec<f64> = q.iter().map(|v| -v).collect();
    let mut p = vec![0.0; m];
    let mut mode = vec![STICK; m];
    let mut u = vec![0.0; m];
    let caps = Caps {
        tol: 1e-12,
        active_set: 4 * m + 20,
        newton: 4,
        sweeps: 10_000,
        front_walk: true,
        local_newton: true,
    };
    let mut op = DenseDelassus::new(g.clone());
    let rep = RelaySolver::new(m).solve(
        &mut op, &u_free, bound, &laws, &caps, &mut p, &mut mode, &mut u,
    );
    if rep.residual > 1e-9 {
        return Err(Error::OneStepNotConverged {
            t: 0.0,
            residual: rep.residual,
            iterations: rep.iterations + rep.sweeps,
        });
    }
    let w = u.iter().map(|v| -v).collect();
    Ok((p, w, rep))
}

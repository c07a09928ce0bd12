//! Continuation of hybrid (stick–slip) periodic orbits through changes of the
//! number of stick phases per period (a submodule of [`crate::periodic`]).
//!
//! **Unknowns.** For a hybrid system (mode guards: the event-driven switch
//! model and the set-valued law) the unknowns of an [`OrbitFamily`] are the
//! continuous state entries at `t₀` (`x = y₀[c]`, `c` =
//! [`OrbitFamily::continuous`]); the modes follow from them
//! ([`OdeSystem::consistent_modes`] at `t₀`), so `t₀` should lie in a slip
//! phase of the orbits (a Newton update off `v_rel = 0` leaves a stick phase
//! at once). The residual is `R(x, p) = φ_c(t₀ + kT(p), t₀; y₀(x), p) − x`.
//!
//! **Jacobian.** `R_x = M − I` with the monodromy `M` of the variational
//! equations and the saltation matrix
//! `S = I + (F⁺ − F⁻) ∇hᵀ / (∇hᵀ F⁻ + ∂h/∂t)` at every switch (Leine &
//! Nijmeijer, *Dynamics and Bifurcations of Non-Smooth Mechanical Systems*,
//! 2004), exactly as for [`super::shoot`].
//!
//! **Parameter column** ([`ParameterColumn::Variational`](super::ParameterColumn::Variational), the default). The
//! sensitivity `ψ = ∂y/∂p` at fixed time obeys, between switches,
//! `ψ' = J ψ + ∂F/∂p` (`F`, `J` of the current mode, `ψ(t₀) = 0`), integrated
//! as one more column of [`Variational`]. At a switch at `t_s(p)`, where
//! `h(t_s, y(t_s; p); p) = 0`, differentiating gives
//! `dt_s/dp = −(∇hᵀψ⁻ + ∂h/∂p)/(∇hᵀF⁻ + ∂h/∂t)`, and since the state is
//! continuous there while its rate jumps from `F⁻` to `F⁺`,
//!
//! `ψ⁺ = ψ⁻ − (F⁺ − F⁻) dt_s/dp = S ψ⁻ + (F⁺ − F⁻) ∂h/∂p / (∇hᵀF⁻ + ∂h/∂t)`
//!
//! with the saltation matrix `S` above (Leine & Nijmeijer 2004, the
//! saltation matrix of a switching boundary, with the extra term of a
//! boundary that moves with the parameter). `∂h/∂p` comes from
//! [`ParametricOde::guard_parameter_derivative`]: the stick guard
//! `f_s − |f_hold|` of a holding-force law moves with the forcing (so with Ω)
//! and with the normal load; slip guards and the Jenkins slider's guards
//! depend on the state only. The end time `t₀ + kT(p)` moves with the
//! period when `p = Ω`, so
//!
//! `R_p = ψ(t_end) + k T'(p) F(t_end, y(t_end))` (entries `c`).
//!
//! `tests/periodic_hybrid.rs` checks it against central differences with a
//! step sweep (their error falls as `h²` towards it). A system without
//! `∂h/∂p` (`None`), or [`ParameterColumn::CentralDifference`](super::ParameterColumn::CentralDifference), takes
//! `R_p = [φ_c(p + h) − φ_c(p − h)] / 2h` of the end state at fixed `x`,
//! `h = 10⁻⁵ max(1, |p|)` (two more integrations per Jacobian; the end time
//! moves with the period, so `T'(p)` is included). With integration noise
//! `δ` its error is `O(δ/h + h²)`, `≈ 10⁻⁷` at `rtol = 10⁻¹²`.
//!
//! **Sliding bifurcations.** Where the number of stick phases per period
//! changes (a stick phase shrinks to zero length or appears), the orbit passes
//! a *sliding bifurcation* — grazing-sliding (the orbit touches the switching
//! surface `v_rel = 0` tangentially from a slip phase), switching-sliding
//! (the end of a stick phase reaches the boundary `|f_hold| = f_s` of the
//! sliding region from inside), crossing-sliding (a crossing of `v_rel = 0`
//! at `|f_hold| = f_s` turns into a stick phase of zero length) — Leine &
//! Nijmeijer 2004 (the chapters on bifurcations of non-smooth periodic
//! solutions; di Bernardo, Kowalczyk & Nordmark, *Physica D* 170, 2002). The
//! shooting residual is continuous across it, its Jacobian jumps (the
//! saltation matrices of the new switches appear): the branch has a corner.
//! The continuation's corrector copes as it does with any failure: the step
//! is halved and retried ([`continue_branch`]), and once over the corner it
//! grows again; a corner sharper than [`ContinuationSettings::max_turn`] is
//! also retried with smaller steps (allow a lower cosine for strongly kinked
//! branches).
//!
//! **Stick phases.** A stick phase begins at a mode switch after which more
//! contacts stick than before ([`FrictionSystem::sticking`]); [`stick_phases`]
//! counts them over one orbit. While a stick phase of a single-contact body
//! exists the saltation matrix at its start maps every perturbation of the
//! velocity onto `v_rel = 0` (the stick phase collapses a dimension), so one
//! Floquet multiplier is exactly zero. [`continue_hybrid`] records the count
//! at every branch point and locates each change between neighbouring points
//! by bisection in `p` (shooting at fixed `p` from the chord, counting).

use super::{flow, shoot, OrbitFamily, ParametricOde, ShootingOptions, Variational};
use crate::continuation::{continue_branch, Branch, ContinuationSettings};
use crate::error::{positive, Error, Result};
use crate::integrate::{solve, EventRecord, EventSource, Integrator, Output, SolveOptions};
use crate::system::{FrictionSystem, OdeSystem};

/// Relative step of the central difference of the parameter column.
const FD_STEP: f64 = 1e-5;

/// The full state (modes included) at `t0` from the continuous entries `x`.
pub(super) fn full_state<S: OdeSystem + ?Sized>(
    sys: &S,
    cont: &[usize],
    t0: f64,
    x: &[f64],
) -> Result<Vec<f64>> {
    if x.len() != cont.len() {
        return Err(Error::DimensionMismatch {
            what: "continuous unknowns of the orbit family",
            expected: cont.len(),
            found: x.len(),
        });
    }
    let mut y = vec![0.0; sys.dim()];
    for (&i, &v) in cont.iter().zip(x) {
        y[i] = v;
    }
    sys.consistent_modes(t0, &mut y);
    Ok(y)
}

/// `φ_c(t0 + k T(p))` at the system's current parameter.
fn end_state<S, I>(
    sys: &S,
    integ: &mut I,
    t0: f64,
    x: &[f64],
    cont: &[usize],
    k: usize,
) -> Result<Vec<f64>>
where
    S: ParametricOde,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    let span = k as f64 * ShootingOptions::new().forcing_period(sys)?;
    let y = full_state(sys, cont, t0, x)?;
    let var = Variational::new(sys)?;
    let fd = flow(&var, integ, t0, &y, span)?;
    Ok(cont.iter().map(|&i| fd.y_end[i]).collect())
}

/// `R_p` of a hybrid family by central differences (see the [module docs](self));
/// the system is left at `p`.
pub(super) fn parameter_column<S, I>(
    sys: &mut S,
    integ: &mut I,
    t0: f64,
    x: &[f64],
    cont: &[usize],
    k: usize,
    p: f64,
) -> Result<Vec<f64>>
where
    S: ParametricOde,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    let h = FD_STEP * p.abs().max(1.0);
    let mut ends = Vec::with_capacity(2);
    for q in [p + h, p - h] {
        let e = sys
            .set_parameter(q)
            .and_then(|()| end_state(sys, integ, t0, x, cont, k));
        ends.push(e);
    }
    sys.set_parameter(p)?;
    let minus = ends.pop().ok_or(Error::NonFinite { t: p })??;
    let plus = ends.pop().ok_or(Error::NonFinite { t: p })??;
    Ok(plus
        .iter()
        .zip(&minus)
        .map(|(a, b)| (a - b) / (2.0 * h))
        .collect())
}

/// Number of sticking contacts of `sys` at `(t, y)`.
fn stuck<S: FrictionSystem + ?Sized>(sys: &S, t: f64, y: &[f64]) -> usize {
    (0..sys.contacts())
        .filter(|&j| sys.sticking(j, t, y) == Some(true))
        .count()
}

/// Stick phases begun at the recorded mode switches `events` (states of
/// length ≥ `n`, the first `n` entries the system's state, before the switch).
fn count_entries<S: FrictionSystem + ?Sized>(sys: &S, events: &[EventRecord], n: usize) -> usize {
    let mut post = vec![0.0; n];
    events
        .iter()
        .filter(|e| {
            let EventSource::Guard(k) = e.source else {
                return false;
            };
            let pre = &e.y[..n];
            post.copy_from_slice(pre);
            sys.switch_mode(k, e.t, &mut post);
            stuck(sys, e.t, &post) > stuck(sys, e.t, pre)
        })
        .count()
}

/// The number of stick phases along the trajectory from `y0` at `t0` over
/// `span` (one orbit: `kT`): mode switches after which more contacts stick
/// than before (see the [module docs](self)). A stick phase that lasts the
/// whole span (no switch) is not counted.
///
/// Errors: `span ≤ 0`, a failed integration.
pub fn stick_phases<S, I>(
    sys: &S,
    integrator: &mut I,
    y0: &[f64],
    t0: f64,
    span: f64,
) -> Result<usize>
where
    S: FrictionSystem + ?Sized,
    I: Integrator<S> + ?Sized,
{
    positive("span", span)?;
    let traj = solve(
        sys,
        integrator,
        y0,
        (t0, t0 + span),
        &SolveOptions::new(Output::Final).record_mode_switches(),
    )?;
    Ok(count_entries(sys, &traj.events, sys.dim()))
}

/// A change of the number of stick phases per period between two
/// neighbouring points of a hybrid branch (a sliding bifurcation).
#[derive(Debug, Clone, PartialEq)]
pub struct StickPhaseChange {
    /// It lies between `points[after]` and `points[after + 1]` of the branch.
    pub after: usize,
    /// Stick phases per orbit at `points[after]`.
    pub from: usize,
    /// Stick phases per orbit at `points[after + 1]`.
    pub to: usize,
    /// The final bracket `(p at the side with `from` phases, p at the other
    /// side)` of the bisection (the neighbouring points if not located).
    pub bracket: (f64, f64),
    /// Its midpoint.
    pub p: f64,
    /// `false` if the bisection was not run (a fold between the points) or
    /// a shooting at a trial parameter failed: the bracket is then the last one.
    pub located: bool,
}

/// A branch of hybrid periodic orbits with the number of stick phases per
/// orbit at each point and the located changes ([`continue_hybrid`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HybridBranch {
    /// The branch of the continuation.
    pub branch: Branch,
    /// Stick phases per orbit at each point of [`Branch::points`].
    pub stick_phases: Vec<usize>,
    /// Where the count changes.
    pub changes: Vec<StickPhaseChange>,
}

impl<S, I> OrbitFamily<S, I>
where
    S: ParametricOde + FrictionSystem,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    /// The number of stick phases of the orbit through the unknowns `x` at
    /// parameter `p` (one integration of length `kT` with the family's
    /// integrator; see [`stick_phases`]). Errors: wrong length, an inadmissible
    /// `p`, a failed integration.
    pub fn stick_phases(&mut self, x: &[f64], p: f64) -> Result<usize> {
        self.sys.set_parameter(p)?;
        let span = self.orbit_period()?;
        let y = full_state(&self.sys, &self.cont, self.t0, x)?;
        let var = Variational::new(&self.sys)?;
        let z0 = var.start(&y);
        let traj = solve(
            &var,
            &mut self.integrator,
            &z0,
            (self.t0, self.t0 + span),
            &SolveOptions::new(Output::Final).record_mode_switches(),
        )?;
        Ok(count_entries(&self.sys, &traj.events, self.sys.dim()))
    }

    /// The orbit at parameter `p` by shooting from the unknowns `guess`;
    /// returns its unknowns.
    fn shoot_at(&mut self, guess: &[f64], p: f64) -> Result<Vec<f64>> {
        self.sys.set_parameter(p)?;
        self.cache = None;
        self.floquet = None;
        let y = full_state(&self.sys, &self.cont, self.t0, guess)?;
        let opts = ShootingOptions::new()
            .periods(self.k)?
            .start_time(self.t0)?;
        let orbit = shoot(&self.sys, &mut self.integrator, &y, &opts)?;
        Ok(self.cont.iter().map(|&i| orbit.y0[i]).collect())
    }

    /// Bisection in `p` between two branch points with different counts.
    fn locate_change(
        &mut self,
        (pa, xa, ca): (f64, &[f64], usize),
        (pb, xb): (f64, &[f64]),
        tol: f64,
    ) -> ((f64, f64), bool) {
        let (mut lo, mut hi) = ((pa, xa.to_vec()), (pb, xb.to_vec()));
        for _ in 0..64 {
            if (hi.0 - lo.0).abs() <= tol {
                return ((lo.0, hi.0), true);
            }
            let pm = 0.5 * (lo.0 + hi.0);
            let guess: Vec<f64> = lo.1.iter().zip(&hi.1).map(|(a, b)| 0.5 * (a + b)).collect();
            let Ok(xm) = self.shoot_at(&guess, pm) else {
                return ((lo.0, hi.0), false);
            };
            match self.stick_phases(&xm, pm) {
                Ok(c) if c == ca => lo = (pm, xm),
                Ok(_) => hi = (pm, xm),
                Err(_) => return ((lo.0, hi.0), false),
            }
        }
        ((lo.0, hi.0), (hi.0 - lo.0).abs() <= tol)
    }
}

/// Continues the hybrid periodic orbits of `family` from `(x0, p0)`
/// ([`continue_branch`], unknowns the continuous entries: see the [module
/// docs](self)), counts the stick phases of the orbit at every branch point
/// and locates each change of the count between neighbouring points by
/// bisection in `p` down to a bracket of width `p_tol` (shooting at fixed `p`
/// from the chord; skipped when a fold lies between the points, where the
/// branch is not a graph over `p`).
///
/// Errors: those of [`continue_branch`] at the start, `p_tol ≤ 0`, a failed
/// stick-phase count at a branch point.
pub fn continue_hybrid<S, I>(
    family: &mut OrbitFamily<S, I>,
    x0: &[f64],
    p0: f64,
    settings: &ContinuationSettings,
    p_tol: f64,
) -> Result<HybridBranch>
where
    S: ParametricOde + FrictionSystem,
    I: for<'a> Integrator<Variational<'a, S>>,
{
    positive("p_tol", p_tol)?;
    let branch = continue_branch(family, x0, p0, settings)?;
    let stick = branch
        .points
        .iter()
        .map(|pt| family.stick_phases(&pt.x, pt.p))
        .collect::<Result<Vec<_>>>()?;
    let mut changes = Vec::new();
    for (i, w) in stick.windows(2).enumerate() {
        if w[0] == w[1] {
            continue;
        }
        let (a, b) = (&branch.points[i], &branch.points[i + 1]);
        let fold = branch.folds().any(|f| f.after == i);
        let (bracket, located) = if fold {
            ((a.p, b.p), false)
        } else {
            family.locate_change((a.p, &a.x, w[0]), (b.p, &b.x), p_tol)
        };
        changes.push(StickPhaseChange {
            after: i,
            from: w[0],
            to: w[1],
            bracket,
            p: 0.5 * (bracket.0 + bracket.1),
            located,
        });
    }
    Ok(HybridBranch {
        branch,
        stick_phases: stick,
        changes,
    })
}

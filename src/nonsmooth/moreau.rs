//! The Moreau–Jean integrator (module docs, eq. MJ-1 to MJ-8).

use std::fmt;

use nalgebra::{DMatrix, DVector};

use super::relay::{Caps, Delassus, DenseDelassus, OneStepReport, RelaySolver, STICK};
use super::ring::Ring;
use super::SetValuedLaw;
use crate::error::{finite, positive, Error, Result};
use crate::excitation::Excitation;
use crate::integrate::linalg::DenseLu;
use crate::system::MechanicalSystem;

/// Largest number of stored doubles of a run (2 GiB); beyond it, thin the
/// output with [`MoreauJeanSettings::record_every`].
const MAX_STORED: usize = 1 << 28;

/// Largest number of contacts (the Delassus operator is stored dense:
/// `4096²` doubles are 128 MiB).
pub const MAX_CONTACTS: usize = 4096;

/// Contacts up to which `γ` of (MJ-8) is an exact eigenvalue.
const EXACT_GAMMA_UP_TO: usize = 256;

/// Named parameters of the Moreau–Jean scheme.
///
/// ```
/// use stickslip::nonsmooth::MoreauJeanSettings;
/// let s = MoreauJeanSettings::new(1e-3)?.theta(0.5)?.tolerance(1e-12)?.max_iterations(50, 500);
/// assert_eq!((s.h(), s.theta_value()), (1e-3, 0.5));
/// assert!(MoreauJeanSettings::new(1e-3)?.theta(0.4).is_err());
/// assert!(MoreauJeanSettings::new(0.0).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoreauJeanSettings {
    h: f64,
    theta: f64,
    tol: f64,
    active_set: usize,
    newton: usize,
    sweeps: usize,
    max_steps: usize,
    record_every: usize,
    allow_non_unique: bool,
    delassus: DelassusForm,
    front_walk: bool,
    local_newton: bool,
}

impl MoreauJeanSettings {
    /// Step `h > 0`; `θ = ½`, residual tolerance 10⁻¹⁰ (eq. MJ-7), at most
    /// 100 mode sets (each up to 20 Newton steps) and 1000
    /// Gauss–Seidel sweeps per step, 10⁷ steps, every step recorded.
    pub fn new(h: f64) -> Result<Self> {
        positive("h", h)?;
        Ok(Self {
            h,
            theta: 0.5,
            tol: 1e-10,
            active_set: 100,
            newton: 20,
            sweeps: 1000,
            max_steps: 10_000_000,
            record_every: 1,
            allow_non_unique: false,
            delassus: DelassusForm::Auto,
            front_walk: true,
            local_newton: true,
        })
    }
    /// The θ of (MJ-1), `½ ≤ θ ≤ 1` (`θ < ½` is unstable on the smooth part).
    pub fn theta(self, theta: f64) -> Result<Self> {
        finite("theta", theta)?;
        if !(0.5..=1.0).contains(&theta) {
            return Err(Error::InvalidParameter {
                name: "theta",
                value: theta,
                reason: "the Moreau–Jean θ must lie in [0.5, 1] (θ < 0.5 is unstable)",
            });
        }
        Ok(Self { theta, ..self })
    }
    /// Residual tolerance of the one-step problem (eq. MJ-7), in `(0, 10⁻²]`.
    pub fn tolerance(self, tol: f64) -> Result<Self> {
        positive("tol", tol)?;
        if tol > 1e-2 {
            return Err(Error::InvalidParameter {
                name: "tol",
                value: tol,
                reason: "a one-step tolerance above 1e-2 of the static impulse controls nothing",
            });
        }
        Ok(Self { tol, ..self })
    }
    /// Caps per step: mode sets visited by the semi-smooth Newton iteration
    /// (`active_set`) and Gauss–Seidel sweeps (at least 1 each).
    pub fn max_iterations(self, active_set: usize, sweeps: usize) -> Self {
        Self {
            active_set: active_set.max(1),
            sweeps: sweeps.max(1),
            ..self
        }
    }
    /// Cap of Newton steps per mode set (at least 1).
    pub fn max_newton(self, newton: usize) -> Self {
        Self {
            newton: newton.max(1),
            ..self
        }
    }
    /// Largest number of steps of a run.
    pub fn max_steps(self, max_steps: usize) -> Self {
        Self { max_steps, ..self }
    }
    /// Store every `k`-th step only (stick switches, stick times, dissipation
    /// and the energy audit still see every step).
    pub fn record_every(self, k: usize) -> Self {
        Self {
            record_every: k.max(1),
            ..self
        }
    }
    /// Run even where (MJ-8) fails (the solver then returns *a* solution of
    /// the one-step problem, its warm-started one); [`Uniqueness`] reports it.
    pub fn allow_non_unique(self) -> Self {
        Self {
            allow_non_unique: true,
            ..self
        }
    }
    /// Whether the one-step solver moves a stick front by a front walk
    /// (default `true`; module docs, "One-step solver"): a slipping contact
    /// that the active-set rule re-sticks takes its slipping neighbours
    /// with it as far as its velocity deficit reaches. `false` gives the
    /// plain primal–dual active set, which moves such a front by one
    /// contact per iteration.
    ///
    /// ```
    /// use stickslip::nonsmooth::MoreauJeanSettings;
    /// let plain = MoreauJeanSettings::new(1e-3)?.front_walk(false);
    /// assert!(!plain.front_walk_enabled());
    /// assert!(MoreauJeanSettings::new(1e-3)?.front_walk_enabled());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn front_walk(self, enabled: bool) -> Self {
        Self {
            front_walk: enabled,
            ..self
        }
    }
    /// Whether front walks are on ([`Self::front_walk`]).
    pub fn front_walk_enabled(&self) -> bool {
        self.front_walk
    }
    /// Whether Newton steps after the first of a step are restricted to
    /// the contacts whose residual is not yet within the tolerance and the
    /// contacts coupled to them (default `true`; banded Delassus path only,
    /// module docs, "Local Newton steps"). The stopping test is the same
    /// per-contact test of the whole problem either way (eq. MJ-7); `false`
    /// solves every Newton step on all contacts.
    ///
    /// ```
    /// use stickslip::nonsmooth::MoreauJeanSettings;
    /// let global = MoreauJeanSettings::new(1e-3)?.local_newton(false);
    /// assert!(!global.local_newton_enabled());
    /// assert!(MoreauJeanSettings::new(1e-3)?.local_newton_enabled());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn local_newton(self, enabled: bool) -> Self {
        Self {
            local_newton: enabled,
            ..self
        }
    }
    /// Whether local Newton steps are on ([`Self::local_newton`]).
    pub fn local_newton_enabled(&self) -> bool {
        self.local_newton
    }
    /// How the Delassus operator is held ([`DelassusForm`]; default `Auto`).
    pub fn delassus(self, form: DelassusForm) -> Self {
        Self {
            delassus: form,
            ..self
        }
    }
    /// The same settings at another step.
    pub(crate) fn with_h(self, h: f64) -> Result<Self> {
        positive("h", h)?;
        Ok(Self { h, ..self })
    }
    /// The step `h`.
    pub fn h(&self) -> f64 {
        self.h
    }
    /// The θ of (MJ-1).
    pub fn theta_value(&self) -> f64 {
        self.theta
    }
}

/// Dofs from which [`DelassusForm::Auto`] takes the banded path.
pub const BANDED_FROM: usize = 64;

/// How [`MoreauJean`] holds the Delassus operator `G = H W⁻¹ Hᵀ` (MJ-5).
///
/// *Dense*: `W⁻¹Hᵀ` and `G` formed once, a step costs `O(n² + m²)` plus
/// `O(m³)` per Newton iteration of the one-step problem. *Banded* (a chain or
/// ring: `W` symmetric and (cyclic-)tridiagonal, every contact between
/// neighbouring dofs, at most 3 contacts per dof): `G` is never formed;
/// `u = u_free − G P` is one `O(N)` block-tridiagonal solve, and a Newton
/// iteration solves the saddle-point system (MJ-9) of the fixed mode set,
/// ordered per dof, which is block-(cyclic-)tridiagonal with blocks of one
/// dof and its contacts — `O(N)` per step in all. The set-up (`G_jj` and the
/// uniqueness bound MJ-8) is `O(N²)` once; the Gauss–Seidel fallback costs
/// `O(N²)` per sweep on the banded path.
///
/// ```
/// use stickslip::nonsmooth::{DelassusForm, MoreauJeanSettings};
/// let s = MoreauJeanSettings::new(1e-3)?.delassus(DelassusForm::Dense);
/// # let _ = s;
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DelassusForm {
    /// Banded if the structure is banded and has at least [`BANDED_FROM`] dofs, else dense.
    #[default]
    Auto,
    /// Always dense.
    Dense,
    /// Banded, or an error from [`MoreauJean::new`] if the structure is not.
    Banded,
}

/// The uniqueness condition (MJ-8) of the one-step problem at this `h`.
///
/// ```
/// use stickslip::nonsmooth::Uniqueness;
/// let u = Uniqueness { gamma: 0.2, diagonal: 0.2, exact: true, kinetic_drop: false };
/// assert!(u.unique());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uniqueness {
    /// `γ = h λ_max(D^½ G D^½)` (or its Gershgorin bound): unique if `γ < 1`.
    pub gamma: f64,
    /// `max_j h N_j G_jj L_j`, the single-contact condition (`≤ γ`).
    pub diagonal: f64,
    /// Whether `γ` is the eigenvalue (up to 256 contacts) rather than a bound.
    pub exact: bool,
    /// Some contact has a kinetic drop `g(0+) < f_s`: stick and slip may both
    /// be admissible; the mode-persistence rule selects (module docs).
    pub kinetic_drop: bool,
}

impl Uniqueness {
    /// Whether (MJ-8) guarantees a unique one-step solution.
    pub fn unique(&self) -> bool {
        self.gamma < 1.0
    }
}

/// The Moreau–Jean integrator of one [`MechanicalSystem`] at a fixed step.
/// Dense path: `W`, `W⁻¹Hᵀ` and `G` are formed once in [`MoreauJean::new`]
/// (dense LU, `O(n³ + n² m)`), a step costs `O(n² + m²)` plus the one-step
/// solve (`O(m³)` per Newton iteration). Banded path (chains and rings,
/// [`DelassusForm`]): `W` factored block-tridiagonally, `G` never formed, a
/// step costs `O(N)` per Newton iteration (saddle-point system MJ-9); the
/// number of iterations per step is bounded independently of `N` where
/// contacts switch independently; where a long stuck cluster breaks inside
/// one step the front walk ([`MoreauJeanSettings::front_walk`]) keeps it
/// small (at most 9 in a step of the 3000-blade 1-ND ring, 276 without).
///
/// Contacts must be plain set-valued contacts (no tangential stiffness);
/// surface velocities (belts) are allowed. See the [module docs](super) for
/// the equations and an example.
#[derive(Debug)]
pub struct MoreauJean<'s, L, E> {
    sys: &'s MechanicalSystem<L, E>,
    laws: Vec<&'s L>,
    settings: MoreauJeanSettings,
    n: usize,
    m: usize,
    form: Form,
    /// Nonzeros `(i, k, K_ik)` of `K`.
    k_sp: Vec<(usize, usize, f64)>,
    /// Nonzeros of `C`.
    c_sp: Vec<(usize, usize, f64)>,
    /// `h N_j`.
    b: Vec<f64>,
    v_s: Vec<f64>,
    uniqueness: Uniqueness,
    solver: RelaySolver,
}

impl<'s, L: SetValuedLaw, E: Excitation> MoreauJean<'s, L, E> {
    /// Factors `W = M + hθC + h²θ²K` (MJ-3), forms `G` (MJ-5) and checks the
    /// uniqueness condition (MJ-8).
    ///
    /// Errors: a contact with tangential stiffness or a non-positive normal
    /// load, a singular `W`, a non-positive `G_jj` (a contact direction the
    /// structure cannot move along), and `γ ≥ 1` unless
    /// [`MoreauJeanSettings::allow_non_unique`].
    pub fn new(sys: &'s MechanicalSystem<L, E>, settings: MoreauJeanSettings) -> Result<Self> {
        let n = sys.dofs();
        let contacts = sys.contact_elements();
        let m = contacts.len();
        if m > MAX_CONTACTS {
            return Err(Error::DimensionMismatch {
                what: "contacts of a Moreau–Jean system (at most MAX_CONTACTS)",
                expected: MAX_CONTACTS,
                found: m,
            });
        }
        let (h, th) = (settings.h, settings.theta);
        for c in contacts {
            if c.tangential_stiffness().is_some() {
                return Err(Error::Unsupported {
                    what: "a Jenkins contact (tangential stiffness) in the Moreau–Jean scheme",
                    reason:
                        "only plain set-valued contacts are implemented; model the spring as a dof",
                });
            }
            if !(c.normal_load() > 0.0 && c.normal_load().is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "normal_load",
                    value: c.normal_load(),
                    reason: "a set-valued contact needs a positive normal load",
                });
            }
        }
        let (mm, cm, km) = (sys.mass(), sys.damping(), sys.stiffness());
        let singular = Error::SingularMatrix { t: 0.0, h };
        let wmat = DMatrix::from_fn(n, n, |i, k| {
            mm[(i, k)] + h * th * cm[(i, k)] + h * h * th * th * km[(i, k)]
        });
        let banded = match settings.delassus {
            DelassusForm::Dense => None,
            DelassusForm::Auto if n < BANDED_FROM => None,
            DelassusForm::Auto | DelassusForm::Banded => {
                let directions: Vec<Vec<(usize, f64)>> =
                    contacts.iter().map(|c| c.direction().to_vec()).collect();
                Ring::detect(&wmat, &directions)
            }
        };
        if banded.is_none() && settings.delassus == DelassusForm::Banded {
            return Err(Error::Unsupported {
                what: "a banded Delassus operator for this structure",
                reason: "W must be symmetric and (cyclic-)tridiagonal, every contact between neighbouring dofs, at most 3 contacts per dof, and its block elimination stable",
            });
        }
        let data = || {
            contacts.iter().map(|c| {
                (
                    c.normal_load() * c.law().kinetic_slope_bound(),
                    c.law().kinetic(0.0).0 < c.law().static_coefficient(),
                )
            })
        };
        let (form, uniqueness) = if let Some(mut ring) = banded {
            let u = uniqueness_banded(&mut ring, h, data());
            (Form::Banded(Box::new(ring)), u)
        } else {
            let mut lu = DenseLu::new(n);
            lu.factor_with(|i, k| wmat[(i, k)])
                .map_err(|()| singular.clone())?;
            let mut winv_ht = DMatrix::<f64>::zeros(n, m);
            let mut col = vec![0.0; n];
            for (j, c) in contacts.iter().enumerate() {
                col.fill(0.0);
                for &(d, w) in c.direction() {
                    col[d] += w;
                }
                lu.solve(&mut col);
                for i in 0..n {
                    winv_ht[(i, j)] = col[i];
                }
            }
            let mut g = DMatrix::<f64>::zeros(m, m);
            for (i, c) in contacts.iter().enumerate() {
                for j in 0..m {
                    g[(i, j)] = c
                        .direction()
                        .iter()
                        .map(|&(d, w)| w * winv_ht[(d, j)])
                        .sum();
                }
            }
            // W⁻¹ decays geometrically along a chain or ring: drop what lies below
            // the resolution of the largest entry, before it reaches the subnormal
            // range (a hundredfold slower arithmetic in every step)
            for a in [&mut winv_ht, &mut g] {
                let big = a.iter().fold(0.0f64, |x, v| x.max(v.abs()));
                a.iter_mut().for_each(|v| {
                    if v.abs() < 1e-18 * big {
                        *v = 0.0;
                    }
                });
            }
            let u = uniqueness(&g, h, data());
            (
                Form::Dense {
                    lu,
                    winv_ht,
                    del: DenseDelassus::new(g),
                },
                u,
            )
        };
        for j in 0..m {
            let gjj = form.diag(j);
            if !(gjj > 0.0 && gjj.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: "G_jj",
                    value: gjj,
                    reason: "the Delassus operator needs a positive diagonal (the structure must move along every contact direction)",
                });
            }
        }
        let b: Vec<f64> = contacts.iter().map(|c| h * c.normal_load()).collect();
        let v_s = contacts.iter().map(|c| c.surface_velocity()).collect();
        if !uniqueness.unique() && !settings.allow_non_unique {
            return Err(Error::InvalidParameter {
                name: "h",
                value: h,
                reason: "the step violates the uniqueness condition h·λmax(D½ G D½) < 1 of the one-step problem (falling Stribeck curve, eq. MJ-8): reduce h, or allow_non_unique()",
            });
        }
        Ok(Self {
            sys,
            laws: contacts.iter().map(|c| c.law()).collect(),
            settings,
            n,
            m,
            form,
            k_sp: nonzeros(km),
            c_sp: nonzeros(cm),
            b,
            v_s,
            uniqueness,
            solver: RelaySolver::new(m),
        })
    }

    /// The uniqueness condition (MJ-8) at this step.
    pub fn uniqueness(&self) -> Uniqueness {
        self.uniqueness
    }
    /// The Delassus operator `G = H W⁻¹ Hᵀ` (MJ-5), if it is stored: `None`
    /// on the banded path, which applies `G` in `O(N)` without forming it
    /// ([`Self::is_banded`]).
    pub fn delassus(&self) -> Option<&DMatrix<f64>> {
        match &self.form {
            Form::Dense { del, .. } => Some(&del.g),
            Form::Banded(_) => None,
        }
    }
    /// Whether the `O(N)` banded path is used ([`DelassusForm`]).
    pub fn is_banded(&self) -> bool {
        matches!(self.form, Form::Banded(_))
    }
    /// The settings.
    pub fn settings(&self) -> &MoreauJeanSettings {
        &self.settings
    }

    /// Integrates from `(q0, v0)` at `span.0` in steps of `h` up to the last
    /// step time `t0 + N h ≤ span.1` (`N = ⌊(t1 − t0)/h⌋`, at least 1).
    ///
    /// On failure (a one-step problem not solved within the caps, a
    /// non-finite state) the steps before it are returned in
    /// [`MoreauJeanFailure::partial`], with the failing step's number.
    pub fn run(
        &mut self,
        q0: &[f64],
        v0: &[f64],
        span: (f64, f64),
    ) -> std::result::Result<MoreauJeanRun, MoreauJeanFailure> {
        let (n, m) = (self.n, self.m);
        let s = self.settings;
        let (h, th) = (s.h, s.theta);
        let early = |error: Error| MoreauJeanFailure {
            error,
            partial: Box::new(MoreauJeanRun::empty(n, m, h, th)),
            step: 0,
        };
        for (what, x) in [("initial positions", q0), ("initial velocities", v0)] {
            if x.len() != n {
                return Err(early(Error::DimensionMismatch {
                    what,
                    expected: n,
                    found: x.len(),
                }));
            }
            if let Some(v) = x.iter().find(|v| !v.is_finite()) {
                return Err(early(Error::InvalidParameter {
                    name: what,
                    value: *v,
                    reason: "every component must be finite",
                }));
            }
        }
        let (t0, t1) = span;
        if !t0.is_finite() || !t1.is_finite() || t1 - t0 < h * (1.0 - 1e-9) {
            return Err(early(Error::InvalidParameter {
                name: "t_end",
                value: t1,
                reason: "the span must be finite and at least one step h long",
            }));
        }
        let steps_f = ((t1 - t0) / h + 1e-9).floor();
        if steps_f > s.max_steps as f64 {
            return Err(early(Error::TooManySteps {
                t: t0,
                max: s.max_steps,
            }));
        }
        let steps = steps_f as usize;
        let samples = steps / s.record_every + 2;
        if samples.saturating_mul(2 * n + 2 * m + 2) > MAX_STORED {
            return Err(early(Error::Unsupported {
                what: "a run with this many stored samples",
                reason: "more than 2^28 stored numbers: thin the output with record_every",
            }));
        }
        let mut run = MoreauJeanRun::empty(n, m, h, th);
        run.reserve(samples);
        let sys = self.sys;
        let mut st = self.initial_state(q0, v0);
        let mut work = StepWork::new(n, m);
        let mut tmp = DVector::zeros(n);
        // u_{k−1}, u_k, P_k and P_{k−1} for the switch times inside a step
        let mut u_prev = vec![f64::NAN; m];
        let mut u_old = vec![0.0; m];
        let mut p_k = vec![f64::NAN; m];
        let mut p_prev = vec![f64::NAN; m];
        let fail = |error: Error, run: MoreauJeanRun, step: usize| MoreauJeanFailure {
            error,
            partial: Box::new(run),
            step,
        };
        if let Err(e) = sys.external_force(t0, &mut work.f1) {
            return Err(fail(e, run, 0));
        }
        work.f_time = t0;
        run.audit.initial = energy(sys, &st.q, &st.v, &mut tmp);
        run.stuck0 = st.mode.iter().map(|&md| md == STICK).collect();
        let flags0: Vec<bool> = run.stuck0.clone();
        let zeros = vec![0.0; m];
        run.record(
            t0,
            &st.q,
            &st.v,
            &flags0,
            &zeros,
            &st.u,
            OneStepReport::default(),
        );
        let mut flags = flags0;
        for k in 0..steps {
            let t = t0 + k as f64 * h;
            p_prev.copy_from_slice(&p_k);
            if k > 0 {
                p_k.copy_from_slice(st.p.as_slice());
            }
            u_old.copy_from_slice(&st.u);
            // (MJ-1)–(MJ-6): one step, warm-started from the last
            let (rep, e) = match self.advance(&mut work, t, &mut st, &mut run.audit.contact) {
                Ok(x) => x,
                Err(e) => return Err(fail(e, run, k)),
            };
            run.stats.add(&rep);
            run.audit.input_work += e.input;
            run.audit.viscous += e.viscous;
            run.audit.surface_work += e.surface;
            for j in 0..m {
                let stuck = st.mode[j] == STICK;
                if stuck {
                    run.stick_time[j] += h;
                }
                if stuck != flags[j] {
                    let bound = self.b[j] * self.laws[j].static_coefficient();
                    let ts =
                        switch_time(t, h, stuck, u_prev[j], u_old[j], p_prev[j], p_k[j], bound);
                    run.switches[j].push((ts, stuck));
                    flags[j] = stuck;
                }
            }
            u_prev.copy_from_slice(&u_old);
            if (k + 1) % s.record_every == 0 || k + 1 == steps {
                let t_next = t0 + (k + 1) as f64 * h;
                run.record(t_next, &st.q, &st.v, &flags, st.p.as_slice(), &st.u, rep);
            }
        }
        run.audit.final_energy = energy(sys, &st.q, &st.v, &mut tmp);
        run.end = t0 + steps as f64 * h;
        Ok(run)
    }
}

/// State carried from step to step: positions, velocities, the last
/// impulses (warm start), modes, relative velocities.
#[derive(Debug, Clone)]
pub(crate) struct StepState {
    pub(crate) q: DVector<f64>,
    pub(crate) v: DVector<f64>,
    pub(crate) p: DVector<f64>,
    pub(crate) mode: Vec<i8>,
    pub(crate) u: Vec<f64>,
}

impl StepState {
    /// `self = src` without allocating.
    pub(crate) fn copy_from(&mut self, src: &Self) {
        self.q.copy_from(&src.q);
        self.v.copy_from(&src.v);
        self.p.copy_from(&src.p);
        self.mode.copy_from_slice(&src.mode);
        self.u.copy_from_slice(&src.u);
    }
}

/// Workspace of [`MoreauJean::advance`].
#[derive(Debug, Clone)]
pub(crate) struct StepWork {
    x: DVector<f64>,
    tmp: DVector<f64>,
    v_new: DVector<f64>,
    rhs: Vec<f64>,
    f0: Vec<f64>,
    f1: Vec<f64>,
    u_free: Vec<f64>,
    u_new: Vec<f64>,
    /// Time at which `f1` holds the external force (NaN: none).
    f_time: f64,
}

impl StepWork {
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            x: DVector::zeros(n),
            tmp: DVector::zeros(n),
            v_new: DVector::zeros(n),
            rhs: vec![0.0; n],
            f0: vec![0.0; n],
            f1: vec![0.0; n],
            u_free: vec![0.0; m],
            u_new: vec![0.0; m],
            f_time: f64::NAN,
        }
    }
}

/// Energy pieces of one step (the [`EnergyAudit`] terms).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepEnergy {
    pub(crate) input: f64,
    pub(crate) viscous: f64,
    pub(crate) surface: f64,
}

impl<L: SetValuedLaw, E: Excitation> MoreauJean<'_, L, E> {
    /// The initial state at `(q0, v0)`: a contact at rest starts stuck, a
    /// sliding one in its direction.
    pub(crate) fn initial_state(&self, q0: &[f64], v0: &[f64]) -> StepState {
        let v = DVector::from_column_slice(v0);
        let u: Vec<f64> = (0..self.m).map(|j| self.relative(&v, j)).collect();
        let mode = u
            .iter()
            .map(|&x| {
                if x > 0.0 {
                    1
                } else if x < 0.0 {
                    -1
                } else {
                    STICK
                }
            })
            .collect();
        StepState {
            q: DVector::from_column_slice(q0),
            v,
            p: DVector::zeros(self.m),
            mode,
            u,
        }
    }

    fn relative(&self, vel: &DVector<f64>, j: usize) -> f64 {
        self.sys.contact_elements()[j]
            .direction()
            .iter()
            .map(|&(d, w)| w * vel[d])
            .sum::<f64>()
            + self.v_s[j]
    }

    #[allow(clippy::needless_range_loop)]
    /// One step (MJ-1)–(MJ-6) of `h` from `t`, in place; per-contact
    /// dissipation `P_j u_{k+½,j}` added to `contact`. Errors: a one-step
    /// problem above the tolerance, a non-finite state, a failing excitation.
    pub(crate) fn advance(
        &mut self,
        w: &mut StepWork,
        t: f64,
        st: &mut StepState,
        contact: &mut [f64],
    ) -> Result<(OneStepReport, StepEnergy)> {
        let s = self.settings;
        let (n, m, h, th) = (self.n, self.m, s.h, s.theta);
        let sys = self.sys;
        // f(t): the last step's f(t + h) when this step starts where it ended
        if w.f_time == t {
            std::mem::swap(&mut w.f0, &mut w.f1);
        } else {
            sys.external_force(t, &mut w.f0)?;
        }
        w.f_time = f64::NAN;
        sys.external_force(t + h, &mut w.f1)?;
        w.f_time = t + h;
        w.tmp.copy_from(&st.q);
        w.tmp.axpy(h * th, &st.v, 1.0);
        w.x.fill(0.0);
        sp_mul_add(&self.k_sp, &w.tmp, &mut w.x);
        sp_mul_add(&self.c_sp, &st.v, &mut w.x);
        for i in 0..n {
            w.rhs[i] = h * ((1.0 - th) * w.f0[i] + th * w.f1[i] - w.x[i]);
        }
        self.form.solve_w(&mut w.rhs);
        for i in 0..n {
            w.x[i] = st.v[i] + w.rhs[i];
        }
        for j in 0..m {
            w.u_free[j] = self.relative(&w.x, j);
        }
        let laws = &self.laws;
        let caps = Caps {
            tol: s.tol,
            active_set: s.active_set,
            newton: s.newton,
            sweeps: s.sweeps,
            front_walk: s.front_walk,
            local_newton: s.local_newton,
        };
        let rep = match &mut self.form {
            Form::Dense { del, .. } => self.solver.solve(
                del,
                &w.u_free,
                &self.b,
                laws,
                &caps,
                st.p.as_mut_slice(),
                &mut st.mode,
                &mut w.u_new,
            ),
            Form::Banded(ring) => self.solver.solve(
                ring.as_mut(),
                &w.u_free,
                &self.b,
                laws,
                &caps,
                st.p.as_mut_slice(),
                &mut st.mode,
                &mut w.u_new,
            ),
        };
        if rep.residual.is_nan() || rep.residual > s.tol {
            return Err(Error::OneStepNotConverged {
                t,
                residual: rep.residual,
                iterations: rep.iterations + rep.sweeps,
            });
        }
        w.v_new.copy_from(&w.x);
        match &self.form {
            Form::Dense { winv_ht, .. } => w.v_new.gemv(-1.0, winv_ht, &st.p, 1.0),
            Form::Banded(ring) => {
                // W⁻¹Hᵀp of the solution: the solver's last evaluation
                for (v, y) in w.v_new.iter_mut().zip(ring.last_winv_ht()) {
                    *v -= y;
                }
            }
        }
        for i in 0..n {
            st.q[i] += h * ((1.0 - th) * st.v[i] + th * w.v_new[i]);
        }
        if st.q.iter().chain(w.v_new.iter()).any(|z| !z.is_finite()) {
            return Err(Error::NonFinite { t });
        }
        let mut e = StepEnergy::default();
        for i in 0..n {
            let vm = 0.5 * (st.v[i] + w.v_new[i]);
            e.input += h * ((1.0 - th) * w.f0[i] + th * w.f1[i]) * vm;
            w.tmp[i] = (1.0 - th) * st.v[i] + th * w.v_new[i];
        }
        w.x.fill(0.0);
        sp_mul_add(&self.c_sp, &w.tmp, &mut w.x);
        for i in 0..n {
            e.viscous += h * 0.5 * (st.v[i] + w.v_new[i]) * w.x[i];
        }
        for j in 0..m {
            contact[j] += st.p[j] * 0.5 * (st.u[j] + w.u_new[j]);
            e.surface += st.p[j] * self.v_s[j];
        }
        std::mem::swap(&mut st.v, &mut w.v_new);
        st.u.copy_from_slice(&w.u_new);
        Ok((rep, e))
    }
}

/// How the Delassus operator is held (MJ-5): dense, or applied in `O(N)` on
/// a banded structure without forming it (one per integrator: the size
/// difference of the variants does not matter).
#[allow(clippy::large_enum_variant)]
enum Form {
    Dense {
        lu: DenseLu,
        /// `W⁻¹ Hᵀ`, `n × m`.
        winv_ht: DMatrix<f64>,
        /// `G = H W⁻¹ Hᵀ`, `m × m`.
        del: DenseDelassus,
    },
    Banded(Box<Ring>),
}

impl fmt::Debug for Form {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Form::Dense { .. } => f.write_str("Dense"),
            Form::Banded(r) => write!(f, "Banded({} dofs)", r.dofs()),
        }
    }
}

impl Form {
    fn diag(&self, j: usize) -> f64 {
        match self {
            Form::Dense { del, .. } => del.diag(j),
            Form::Banded(r) => r.diag(j),
        }
    }
    fn solve_w(&self, rhs: &mut [f64]) {
        match self {
            Form::Dense { lu, .. } => lu.solve(rhs),
            Form::Banded(r) => r.solve_w(rhs),
        }
    }
}

/// Nonzeros `(i, k, a_ik)` of `a`.
fn nonzeros(a: &DMatrix<f64>) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for k in 0..a.ncols() {
        for i in 0..a.nrows() {
            if a[(i, k)] != 0.0 {
                out.push((i, k, a[(i, k)]));
            }
        }
    }
    out
}

/// `y += A x` for `A` given by its nonzeros.
#[inline]
fn sp_mul_add(a: &[(usize, usize, f64)], x: &DVector<f64>, y: &mut DVector<f64>) {
    for &(i, k, v) in a {
        y[i] += v * x[k];
    }
}

/// (MJ-8) on the banded path. Up to 256 contacts: `G` column by column
/// (`O(N)` each) and its exact eigenvalue. Above: `G_jj` in `O(N)`
/// ([`Ring::diagonal_fast`]) and the `O(N)` bound [`Ring::gamma_bound`];
/// only where that fails or does not prove uniqueness, every column of `G`
/// (`O(N²)`, this also records `G_jj`) for the Gershgorin bound (`G` is
/// symmetric there: `W` is), the smaller of the two bounds kept.
fn uniqueness_banded(
    ring: &mut Ring,
    h: f64,
    data: impl Iterator<Item = (f64, bool)>,
) -> Uniqueness {
    let (d, drops): (Vec<f64>, Vec<bool>) = data.unzip();
    let m = d.len();
    let mut col = vec![0.0; m];
    if m <= EXACT_GAMMA_UP_TO {
        let mut g = DMatrix::<f64>::zeros(m, m);
        for j in 0..m {
            ring.column(j, &mut col);
            g.column_mut(j).copy_from_slice(&col);
        }
        return uniqueness(&g, h, d.into_iter().zip(drops));
    }
    let kinetic_drop = drops.iter().any(|&x| x);
    let all_zero = d.iter().all(|&x| x == 0.0);
    let fast = ring.diagonal_fast();
    let cheap = if all_zero {
        Some(0.0)
    } else {
        ring.gamma_bound(h, &d)
    };
    let mut bound = cheap.unwrap_or(f64::INFINITY);
    if !fast || bound >= 1.0 {
        // every column once: `column` records G_jj, the bound comes from the columns
        let mut gersh: f64 = 0.0;
        for k in 0..m {
            ring.column(k, &mut col);
            if !all_zero {
                let sum: f64 = (0..m)
                    .map(|i| h * (d[i] * d[k]).sqrt() * col[i].abs())
                    .sum();
                gersh = gersh.max(sum);
            }
        }
        bound = bound.min(gersh);
    }
    let diagonal = (0..m).map(|j| h * d[j] * ring.diag(j)).fold(0.0, f64::max);
    if all_zero {
        return Uniqueness {
            gamma: 0.0,
            diagonal: 0.0,
            exact: true,
            kinetic_drop,
        };
    }
    Uniqueness {
        gamma: bound.max(diagonal),
        diagonal,
        exact: false,
        kinetic_drop,
    }
}

/// Time of a stick switch inside the step `[t, t + h]`, by linear
/// extrapolation of the trend before it: of the relative velocity
/// (`u_{k−1}`, `u_k` at `t − h`, `t`) to its zero for a stick onset, of the
/// sticking impulse (`P_{k−1}`, `P_k`, means over the steps centred at
/// `t − 3h/2`, `t − h/2`) to the static bound for a breakaway. Without a
/// usable trend (first steps, a trend pointing away) the step's end.
#[allow(clippy::too_many_arguments)]
fn switch_time(
    t: f64,
    h: f64,
    enters: bool,
    u_prev: f64,
    u_k: f64,
    p_prev: f64,
    p_k: f64,
    bound: f64,
) -> f64 {
    let end = t + h;
    let est = if enters {
        let slope = u_k - u_prev;
        if slope * u_k < 0.0 {
            t - h * u_k / slope
        } else {
            f64::NAN
        }
    } else {
        let rate = p_k.abs() - p_prev.abs();
        if rate > 0.0 {
            t - 0.5 * h + h * (bound - p_k.abs()) / rate
        } else {
            f64::NAN
        }
    };
    if est.is_finite() {
        est.clamp(t, end)
    } else {
        end
    }
}

/// `½ vᵀ M v + ½ qᵀ K q`.
fn energy<L, E>(
    sys: &MechanicalSystem<L, E>,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tmp: &mut DVector<f64>,
) -> f64
where
    L: SetValuedLaw,
    E: Excitation,
{
    tmp.gemv(1.0, sys.mass(), v, 0.0);
    let kin = 0.5 * v.dot(tmp);
    tmp.gemv(1.0, sys.stiffness(), q, 0.0);
    kin + 0.5 * q.dot(tmp)
}

/// `γ` and the diagonal condition of (MJ-8) from `G`, `h` and per contact
/// `(N_j L_j, kinetic drop)`.
fn uniqueness(g: &DMatrix<f64>, h: f64, data: impl Iterator<Item = (f64, bool)>) -> Uniqueness {
    let (d, drops): (Vec<f64>, Vec<bool>) = data.unzip();
    let m = d.len();
    let kinetic_drop = drops.iter().any(|&x| x);
    let diagonal = (0..m).map(|j| h * d[j] * g[(j, j)]).fold(0.0, f64::max);
    if d.iter().all(|&x| x == 0.0) {
        return Uniqueness {
            gamma: 0.0,
            diagonal: 0.0,
            exact: true,
            kinetic_drop,
        };
    }
    let s = DMatrix::from_fn(m, m, |i, k| {
        h * (d[i] * d[k]).sqrt() * 0.5 * (g[(i, k)] + g[(k, i)])
    });
    let (gamma, exact) = if m <= EXACT_GAMMA_UP_TO {
        let e = s.symmetric_eigenvalues();
        (e.iter().copied().fold(f64::NEG_INFINITY, f64::max), true)
    } else {
        let gersh = (0..m)
            .map(|i| (0..m).map(|k| s[(i, k)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        (gersh, false)
    };
    Uniqueness {
        gamma: gamma.max(diagonal),
        diagonal,
        exact,
        kinetic_drop,
    }
}

/// Work counters of a run.
///
/// ```
/// use stickslip::nonsmooth::RunStats;
/// let s = RunStats::default();
/// assert_eq!(s.steps, 0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunStats {
    /// Steps taken.
    pub steps: usize,
    /// Semi-smooth Newton iterations ([`OneStepReport::iterations`]), summed.
    pub iterations: usize,
    /// Most iterations in one step.
    pub max_iterations: usize,
    /// Newton steps (linear solves), summed.
    pub newton: usize,
    /// Local Newton steps ([`OneStepReport::local_newton`]), summed.
    pub local_newton: usize,
    /// Gauss–Seidel sweeps, summed.
    pub sweeps: usize,
    /// Steps that needed the Gauss–Seidel fallback.
    pub fallbacks: usize,
    /// Largest one-step residual (MJ-7).
    pub max_residual: f64,
}

impl RunStats {
    fn add(&mut self, r: &OneStepReport) {
        self.steps += 1;
        self.iterations += r.iterations;
        self.max_iterations = self.max_iterations.max(r.iterations);
        self.newton += r.newton;
        self.local_newton += r.local_newton;
        self.sweeps += r.sweeps;
        self.fallbacks += usize::from(r.fallback);
        self.max_residual = self.max_residual.max(r.residual);
    }
}

/// The discrete energy balance of a run. Multiplying (MJ-1) by
/// `v_{k+½} = (v_k + v_{k+1})/2` and (MJ-2) by `K q_{k+½}`:
///
/// ```text
/// E_{k+1} − E_k = h f_{k+θ}·v_{k+½} − h v_{k+½}ᵀ C v_{k+θ} − Σ_j P_j u_{k+½,j} + Σ_j P_j v_s,j + R_k,
/// E = ½ vᵀ M v + ½ qᵀ K q,
/// ```
///
/// with `R_k = h (v_{k+θ}ᵀ K q_{k+½} − v_{k+½}ᵀ K q_{k+θ})` the numerical
/// energy of the θ-method, zero for `θ = ½` (Acary 2016, ZAMM 96(5),
/// "Energy conservation and dissipation properties of time-integration
/// methods for nonsmooth elastodynamics with contact"). `P_j u_{k+½,j}` is
/// the energy dissipated in contact `j` over the step.
///
/// ```
/// use stickslip::nonsmooth::EnergyAudit;
/// let a = EnergyAudit { initial: 1.0, final_energy: 0.5, input_work: 0.0, viscous: 0.1,
///                       contact: vec![0.4], surface_work: 0.0 };
/// assert!(a.numerical().abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnergyAudit {
    /// `E` at the start.
    pub initial: f64,
    /// `E` at the end.
    pub final_energy: f64,
    /// `Σ h f_{k+θ}·v_{k+½}`: work of the excitation.
    pub input_work: f64,
    /// `Σ h v_{k+½}ᵀ C v_{k+θ}`: viscous dissipation.
    pub viscous: f64,
    /// `Σ P_j u_{k+½,j}` per contact: friction dissipation.
    pub contact: Vec<f64>,
    /// `Σ_j P_j v_s,j`: work of moving counter-surfaces (belts).
    pub surface_work: f64,
}

impl EnergyAudit {
    /// `Σ R_k`: the energy the scheme itself added (positive) or removed.
    pub fn numerical(&self) -> f64 {
        self.final_energy
            - self.initial
            - (self.input_work - self.viscous - self.contact.iter().sum::<f64>()
                + self.surface_work)
    }
}

/// The result of [`MoreauJean::run`]: samples of `(t, q, v)`, per contact
/// the stick flag, the impulse of the step ending at the sample and the
/// relative velocity, the per-step solver reports, stick switches, stick
/// times, the energy audit.
///
/// The stick phases feed [`phases_from_switches`](crate::analysis::sliding::phases_from_switches)
/// directly (`run.stuck_at_start(j)`, `run.switches(j)`); a full
/// [`MechanicalSystem`] state for its [`FrictionSystem`](crate::system::FrictionSystem)
/// methods comes from [`MoreauJeanRun::state`].
#[derive(Debug, Clone, PartialEq)]
pub struct MoreauJeanRun {
    n: usize,
    m: usize,
    h: f64,
    theta: f64,
    t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    stuck: Vec<bool>,
    impulse: Vec<f64>,
    u: Vec<f64>,
    reports: Vec<OneStepReport>,
    switches: Vec<Vec<(f64, bool)>>,
    stuck0: Vec<bool>,
    stick_time: Vec<f64>,
    end: f64,
    audit: EnergyAudit,
    stats: RunStats,
}

impl MoreauJeanRun {
    fn empty(n: usize, m: usize, h: f64, theta: f64) -> Self {
        Self {
            n,
            m,
            h,
            theta,
            t: Vec::new(),
            q: Vec::new(),
            v: Vec::new(),
            stuck: Vec::new(),
            impulse: Vec::new(),
            u: Vec::new(),
            reports: Vec::new(),
            switches: vec![Vec::new(); m],
            stuck0: vec![false; m],
            stick_time: vec![0.0; m],
            end: f64::NAN,
            audit: EnergyAudit {
                contact: vec![0.0; m],
                ..EnergyAudit::default()
            },
            stats: RunStats::default(),
        }
    }
    fn reserve(&mut self, samples: usize) {
        self.t.reserve(samples);
        self.q.reserve(samples * self.n);
        self.v.reserve(samples * self.n);
        self.stuck.reserve(samples * self.m);
        self.impulse.reserve(samples * self.m);
        self.u.reserve(samples * self.m);
        self.reports.reserve(samples);
    }
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        stuck: &[bool],
        p: &[f64],
        u: &[f64],
        rep: OneStepReport,
    ) {
        self.end = t;
        self.t.push(t);
        self.q.extend_from_slice(q.as_slice());
        self.v.extend_from_slice(v.as_slice());
        self.stuck.extend_from_slice(stuck);
        self.impulse.extend_from_slice(p);
        self.u.extend_from_slice(u);
        self.reports.push(rep);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Degrees of freedom `n`.
    pub fn dofs(&self) -> usize {
        self.n
    }
    /// Contacts `m`.
    pub fn contacts(&self) -> usize {
        self.m
    }
    /// The step `h`.
    pub fn h(&self) -> f64 {
        self.h
    }
    /// The θ of the run.
    pub fn theta(&self) -> f64 {
        self.theta
    }
    /// Sample times.
    pub fn times(&self) -> &[f64] {
        &self.t
    }
    /// Time of sample `k`.
    pub fn time(&self, k: usize) -> f64 {
        self.t[k]
    }
    /// Time reached (the last step's end).
    pub fn end_time(&self) -> f64 {
        self.end
    }
    /// Positions `q` at sample `k`.
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.n..(k + 1) * self.n]
    }
    /// Velocities `v = q̇` at sample `k`.
    pub fn v(&self, k: usize) -> &[f64] {
        &self.v[k * self.n..(k + 1) * self.n]
    }
    /// Position `q_i` of every sample.
    pub fn position(&self, i: usize) -> Vec<f64> {
        self.q
            .iter()
            .skip(i)
            .step_by(self.n.max(1))
            .copied()
            .collect()
    }
    /// Velocity `v_i` of every sample.
    pub fn velocity(&self, i: usize) -> Vec<f64> {
        self.v
            .iter()
            .skip(i)
            .step_by(self.n.max(1))
            .copied()
            .collect()
    }
    /// Whether contact `j` sticks at sample `k` (exactly: its mode in the
    /// one-step problem, `u = 0` up to the solver tolerance).
    pub fn stuck(&self, k: usize, j: usize) -> bool {
        self.stuck[k * self.m + j]
    }
    /// Impulse `P_j` of the step ending at sample `k` (0 at sample 0).
    pub fn impulse(&self, k: usize, j: usize) -> f64 {
        self.impulse[k * self.m + j]
    }
    /// Mean friction force `λ_j = P_j / h` over the step ending at sample `k`.
    pub fn friction_force(&self, k: usize, j: usize) -> f64 {
        self.impulse(k, j) / self.h
    }
    /// Relative velocity `u_j` at sample `k`.
    pub fn relative_velocity(&self, k: usize, j: usize) -> f64 {
        self.u[k * self.m + j]
    }
    /// The one-step report of the step ending at sample `k`.
    pub fn report(&self, k: usize) -> &OneStepReport {
        &self.reports[k]
    }
    /// Whether contact `j` sticks at the start.
    pub fn stuck_at_start(&self, j: usize) -> bool {
        self.stuck0[j]
    }
    /// Stick switches of contact `j`: `(t, entered stick)`, every step seen
    /// whatever `record_every`. `t` lies in the first step of the new mode,
    /// estimated by linear extrapolation of the trend of the two samples
    /// before it: the relative velocity to zero (stick onset), the sticking
    /// impulse to the static bound `h N f_s` (breakaway); the step's end
    /// where no trend is available.
    pub fn switches(&self, j: usize) -> &[(f64, bool)] {
        &self.switches[j]
    }
    /// [`Self::switches`] without the stick phases shorter than `min_stick`:
    /// a velocity reversal inside a step shows as a stick of a step or two
    /// (the impulse that stops the contact fits in the static box), a
    /// crossing rather than a stick phase; `min_stick = 3h` removes those.
    /// The neighbouring slip phases merge.
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::nonsmooth::{MoreauJean, MoreauJeanSettings};
    /// use stickslip::system::{Contact, Matrices, MechanicalSystem};
    /// let law = CoulombStribeck::new(Stribeck::coulomb(0.1)?);
    /// let sys = MechanicalSystem::new(Matrices::diagonal(&[1.0], &[0.0], &[1.0])?,
    ///     vec![Contact::grounded(0, 1.0, law)?], Zero)?;
    /// let h = 1e-2;
    /// let run = MoreauJean::new(&sys, MoreauJeanSettings::new(h)?)?.run(&[1.05], &[0.0], (0.0, 20.0))?;
    /// // the decay reverses four times without sticking, then rests at 5π
    /// let sw = run.stick_switches(0, 3.0 * h);
    /// assert_eq!(sw.len(), 2);
    /// assert!(!sw[0].1 && sw[1].1 && (sw[1].0 - 5.0 * std::f64::consts::PI).abs() < 2.0 * h);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn stick_switches(&self, j: usize, min_stick: f64) -> Vec<(f64, bool)> {
        let sw = &self.switches[j];
        let mut out: Vec<(f64, bool)> = Vec::with_capacity(sw.len());
        let mut i = 0;
        while i < sw.len() {
            let (t, enters) = sw[i];
            if enters && i + 1 < sw.len() && sw[i + 1].0 - t < min_stick {
                i += 2; // a crossing: drop the stick and its end
                continue;
            }
            if out.last().is_some_and(|l| l.1 == enters) {
                i += 1; // merged with the previous phase of the same kind
                continue;
            }
            out.push((t, enters));
            i += 1;
        }
        out
    }
    /// Total time contact `j` spent stuck.
    pub fn stick_time(&self, j: usize) -> f64 {
        self.stick_time[j]
    }
    /// Energy dissipated in contact `j`, `Σ_k P_j u_{k+½,j}`.
    pub fn dissipated_energy(&self, j: usize) -> f64 {
        self.audit.contact[j]
    }
    /// The energy audit.
    pub fn audit(&self) -> &EnergyAudit {
        &self.audit
    }
    /// Work counters.
    pub fn stats(&self) -> &RunStats {
        &self.stats
    }
    /// The full state of `sys` at sample `k` (positions and velocities in
    /// its layout, modes from its own consistency rule), for the
    /// [`FrictionSystem`](crate::system::FrictionSystem) methods.
    pub fn state<L: crate::friction::FrictionLaw, E: Excitation>(
        &self,
        sys: &MechanicalSystem<L, E>,
        k: usize,
    ) -> Result<Vec<f64>> {
        sys.state(self.t[k], self.q(k), self.v(k))
    }
}

/// A failed [`MoreauJean::run`]: the error, the samples before it and the
/// number of the step that failed.
#[derive(Debug, Clone, PartialEq)]
pub struct MoreauJeanFailure {
    /// What went wrong.
    pub error: Error,
    /// Everything computed before the failing step.
    pub partial: Box<MoreauJeanRun>,
    /// The failing step (from 0; it starts at `t0 + step·h`).
    pub step: usize,
}

impl fmt::Display for MoreauJeanFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (at step {}, after {} samples)",
            self.error,
            self.step,
            self.partial.len()
        )
    }
}

impl std::error::Error for MoreauJeanFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

impl From<MoreauJeanFailure> for Error {
    fn from(f: MoreauJeanFailure) -> Self {
        f.error
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::Harmonic;
    use crate::friction::{CoulombStribeck, Stribeck};
    use crate::system::{Contact, Matrices};

    /// `run` and a loop of `advance` give bit-identical states, impulses,
    /// modes, relative velocities and per-contact dissipation: a three-mass
    /// ring (two contacts per body, a falling Stribeck curve) whose first
    /// contact rubs on a moving belt, driven harmonically.
    #[test]
    fn run_equals_a_loop_of_advance() {
        let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 0.05, 2.0).unwrap());
        let kc = 0.3;
        let k = DMatrix::from_row_slice(
            3,
            3,
            &[
                1.0 + 2.0 * kc,
                -kc,
                -kc,
                -kc,
                1.0 + 2.0 * kc,
                -kc,
                -kc,
                -kc,
                1.0 + 2.0 * kc,
            ],
        );
        let m = Matrices::new(
            DMatrix::identity(3, 3),
            DMatrix::from_diagonal_element(3, 3, 0.02),
            k,
        )
        .unwrap();
        let contacts = vec![
            Contact::between(0, 1, 1.0, law)
                .unwrap()
                .with_surface_velocity(0.05)
                .unwrap(),
            Contact::between(1, 2, 1.0, law).unwrap(),
            Contact::between(2, 0, 1.0, law).unwrap(),
        ];
        let sys = MechanicalSystem::new(
            m,
            contacts,
            Harmonic::per_body(0.8, vec![1.2, 0.0, -0.4], vec![0.0, 0.0, 0.5]).unwrap(),
        )
        .unwrap();
        let h = 2e-3;
        let steps = 5000;
        let mut mj = MoreauJean::new(&sys, MoreauJeanSettings::new(h).unwrap()).unwrap();
        let (q0, v0) = ([0.1, 0.0, -0.1], [0.0, 0.2, 0.0]);
        let run = mj.run(&q0, &v0, (0.0, steps as f64 * h)).unwrap();
        assert_eq!(run.len(), steps + 1);
        let mut st = mj.initial_state(&q0, &v0);
        let mut work = StepWork::new(3, 3);
        let mut contact = vec![0.0; 3];
        let mut switches = 0;
        for k in 0..steps {
            let before: Vec<i8> = st.mode.clone();
            mj.advance(&mut work, k as f64 * h, &mut st, &mut contact)
                .unwrap();
            switches += before.iter().zip(&st.mode).filter(|(a, b)| a != b).count();
            let s = k + 1;
            assert_eq!(run.q(s), st.q.as_slice(), "q at step {s}");
            assert_eq!(run.v(s), st.v.as_slice(), "v at step {s}");
            for j in 0..3 {
                assert_eq!(run.impulse(s, j), st.p[j]);
                assert_eq!(run.relative_velocity(s, j), st.u[j]);
                assert_eq!(run.stuck(s, j), st.mode[j] == STICK);
            }
        }
        for (j, &c) in contact.iter().enumerate() {
            assert_eq!(run.dissipated_energy(j), c);
        }
        // the comparison covers stick and slip of every contact
        assert!(switches > 10, "{switches}");
        assert!((0..3).all(|j| run.stick_time(j) > 0.0 && run.stick_time(j) < 0.9 * run.end_time()));
    }
}

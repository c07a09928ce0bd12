//! Mechanical systems of any shape: mass, damping and stiffness matrices with
//! friction contact elements (`M q̈ + C q̇ + K q + Σ_j w_j λ_j = f(t)`).
//!
//! # Equations and sign convention
//!
//! `n` degrees of freedom `q`, symmetric positive definite mass matrix `M`,
//! damping `C`, stiffness `K`, external force `f(t) = B F(t)` (`F_k` the force
//! of body `k` of the [`Excitation`], `B` an optional load-distribution matrix,
//! the identity by default), and contacts `j` acting along sparse directions
//! `w_j`:
//!
//! ```text
//! M q̈ + C q̇ + K q + Σ_j w_j λ_j = B F(t),     u_j = w_jᵀ q,   u̇_j = w_jᵀ q̇ + v_j.
//! ```
//!
//! `u_j` is the relative displacement of contact `j`, `v_j` the speed of a
//! moving counter-surface (a belt; 0 by default), and `u̇_j` is the relative
//! velocity `v_rel` handed to the [`FrictionLaw`]. The contact force `λ_j` acts
//! on the structure as `−w_j λ_j`:
//!
//! * a plain contact transmits `λ_j = N_j f_j(u̇_j, z_j)`, with `N_j` the
//!   normal load and `f_j` the friction coefficient of the law. In sliding
//!   `λ_j u̇_j = N_j g(u̇_j) |u̇_j| ≥ 0`: the contact dissipates.
//! * a **Jenkins** contact (a tangential spring `k_t` in series with a
//!   Coulomb–Stribeck slider at position `s_j`) transmits
//!   `λ_j = k_t (u_j − s_j)` while it sticks (`|λ_j| < N_j f_s`, `ṡ_j = 0`) and
//!   `λ_j = N_j sign(u̇_j) g(u̇_j)` while it slips, the slider moving at
//!   `ṡ_j = u̇_j − λ̇_j/k_t` (so `λ_j = k_t (u_j − s_j)` throughout) until it
//!   stops (`ṡ_j = 0`; where `u̇_j` reverses for a Coulomb slider): the slider
//!   power `λ_j ṡ_j ≥ 0` pointwise, also with a falling Stribeck curve
//!   (`docs/model.md`, sec. 9).
//!
//! This is the crate's convention of `docs/model.md`, sec. 1: for a contact
//! built with [`Contact::between`]`(a, b, …)`, `w = e_b − e_a`, the body is `a`
//! and the counter-surface `b`, `v_rel = q̇_b − q̇_a`, and the force on `a` is
//! `+λ` (on `b` it is `−λ`); [`Contact::grounded`]`(i, …)` has `w = −e_i`, so
//! `v_rel = −q̇_i` as in eq. 6.
//!
//! # State
//!
//! Each degree of freedom `i` has its position and velocity in the state; each
//! contact adds its internal entries: none for a memoryless smooth law, `z`
//! for a dynamic law (LuGre), the mode for a holding-force law (switch model,
//! set-valued law), the slider position `s` and the mode for a Jenkins
//! contact. Modes are discrete entries with zero rate (`docs/model.md`, sec. 6),
//! switched at the zeros of the system's guards ([`OdeSystem::guards`]).
//! Use [`MechanicalSystem::position_index`], [`MechanicalSystem::velocity_index`]
//! and [`MechanicalSystem::contact_state_index`] to read a state.
//!
//! Where the couplings allow a block-(cyclic-)tridiagonal Jacobian (see
//! [`MechanicalSystem::jacobian_structure`](OdeJacobian::jacobian_structure)),
//! the state is interleaved per **cell** of `g` consecutive degrees of
//! freedom, `(q_{gc}, q̇_{gc}, …, q_{gc+g−1}, q̇_{gc+g−1}, entries of the
//! contacts anchored in cell c, padding)`, the contacts' entries stored with
//! the cell of the first degree of freedom of their direction. With `g = 1`
//! (nearest-neighbour couplings) this is exactly the layout of
//! [`CyclicChain`](super::CyclicChain); `g = 2` serves e.g. a ring of blades
//! and contact nodes (`presets::series_lugre_ring`), whose blade–blade
//! coupling skips the node. Otherwise the state is `(q_0, q̇_0, …, q_{n−1},
//! q̇_{n−1})` followed by the contacts' entries in contact order, the layout of
//! [`Oscillator`](super::Oscillator) and [`Belt`](super::Belt).

use nalgebra::DMatrix;

use super::structure::JacobianSink;
use super::{
    BlockTridiagonal, FrictionSystem, JacobianStructure, OdeJacobian, OdeSystem, MAX_BLOCK,
};
use crate::error::{finite, positive, Error, Result};
use crate::excitation::Excitation;
use crate::friction::{ContactState, FrictionLaw};

/// Largest number of degrees of freedom a [`MechanicalSystem`] accepts (its
/// matrices are stored dense: `3 · 4096²` doubles are 400 MB).
pub const MAX_DOFS: usize = 4096;

/// Fewest cells of `g ≥ 2` degrees of freedom for the cell layout: with two or
/// three cells every block of a (cyclic) block-tridiagonal matrix is present.
const MIN_CELLS: usize = 4;

/// Mode entries of the state (stored as `f64`).
const SLIP_POSITIVE: f64 = 1.0;
const SLIP_NEGATIVE: f64 = -1.0;
/// Stick mode of a holding-force law.
const STICK: f64 = 0.0;
/// Stick modes of a Jenkins contact: `±½`, the sign the direction of the last
/// slip (or of the spring force), which the stick guard needs.
const JENKINS_STICK: f64 = 0.5;

/// Relative tolerance of the symmetry check of the mass matrix.
const SYMMETRY_TOL: f64 = 1e-10;

/// The structural matrices `M`, `C`, `K` of a [`MechanicalSystem`], all
/// `n × n`: `M q̈ + C q̇ + K q = f`.
///
/// ```
/// use stickslip::system::Matrices;
/// // two unit masses, grounded springs 1 and a coupling spring 0.5
/// let m = Matrices::from_triplets(
///     2,
///     &[(0, 0, 1.0), (1, 1, 1.0)],
///     &[],
///     &[(0, 0, 1.5), (1, 1, 1.5), (0, 1, -0.5), (1, 0, -0.5)],
/// )?;
/// assert_eq!(m.dofs(), 2);
/// assert_eq!(m.stiffness[(0, 1)], -0.5);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Matrices {
    /// Mass matrix `M`: symmetric positive definite.
    pub mass: DMatrix<f64>,
    /// Viscous damping matrix `C`.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix `K`.
    pub stiffness: DMatrix<f64>,
}

impl Matrices {
    /// Validated matrices: square, of one size `1 ≤ n ≤` [`MAX_DOFS`], finite,
    /// `M` symmetric (to a relative `1e-10`) and positive definite.
    pub fn new(mass: DMatrix<f64>, damping: DMatrix<f64>, stiffness: DMatrix<f64>) -> Result<Self> {
        let m = Self {
            mass,
            damping,
            stiffness,
        };
        m.validate()?;
        Ok(m)
    }

    /// Diagonal matrices from their diagonals (lumped masses, modal damping
    /// and stiffness): `M = diag(mass)`, `C = diag(damping)`, `K = diag(stiffness)`.
    pub fn diagonal(mass: &[f64], damping: &[f64], stiffness: &[f64]) -> Result<Self> {
        let n = mass.len();
        check_dofs(n)?;
        for (what, len) in [("damping", damping.len()), ("stiffness", stiffness.len())] {
            if len != n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: n,
                    found: len,
                });
            }
        }
        Self::new(
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(mass)),
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(damping)),
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(stiffness)),
        )
    }

    /// Matrices of size `n` from sparse `(row, column, value)` triplets
    /// (duplicates are summed, as in the coordinate format of finite-element codes).
    pub fn from_triplets(
        n: usize,
        mass: &[(usize, usize, f64)],
        damping: &[(usize, usize, f64)],
        stiffness: &[(usize, usize, f64)],
    ) -> Result<Self> {
        check_dofs(n)?;
        let dense = |t: &[(usize, usize, f64)]| -> Result<DMatrix<f64>> {
            let mut a = DMatrix::zeros(n, n);
            for &(r, c, v) in t {
                if r >= n || c >= n {
                    return Err(Error::DimensionMismatch {
                        what: "index of a matrix triplet",
                        expected: n,
                        found: r.max(c),
                    });
                }
                a[(r, c)] += v;
            }
            Ok(a)
        };
        Self::new(dense(mass)?, dense(damping)?, dense(stiffness)?)
    }

    /// Number of degrees of freedom `n`.
    pub fn dofs(&self) -> usize {
        self.mass.nrows()
    }

    fn validate(&self) -> Result<()> {
        let n = self.mass.nrows();
        check_dofs(n)?;
        for (what, a) in [
            ("mass", &self.mass),
            ("damping", &self.damping),
            ("stiffness", &self.stiffness),
        ] {
            if a.nrows() != n {
                return Err(Error::DimensionMismatch {
                    what: matrix_rows(what),
                    expected: n,
                    found: a.nrows(),
                });
            }
            if a.ncols() != n {
                return Err(Error::DimensionMismatch {
                    what: matrix_columns(what),
                    expected: n,
                    found: a.ncols(),
                });
            }
            if let Some(v) = a.iter().find(|v| !v.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: what,
                    value: *v,
                    reason: "every entry of the matrix must be finite",
                });
            }
        }
        let scale = self.mass.amax();
        let mut asym: f64 = 0.0;
        for i in 0..n {
            for k in 0..i {
                asym = asym.max((self.mass[(i, k)] - self.mass[(k, i)]).abs());
            }
        }
        if asym > SYMMETRY_TOL * scale {
            return Err(Error::InvalidParameter {
                name: "mass",
                value: asym,
                reason: "the mass matrix must be symmetric (largest |M_ik − M_ki| given)",
            });
        }
        if self.mass.clone().cholesky().is_none() {
            return Err(Error::InvalidParameter {
                name: "mass",
                value: self.mass.diagonal().min(),
                reason: "the mass matrix must be positive definite (Cholesky failed; \
                         smallest diagonal entry given)",
            });
        }
        Ok(())
    }
}

fn matrix_rows(what: &'static str) -> &'static str {
    match what {
        "mass" => "rows of the mass matrix",
        "damping" => "rows of the damping matrix",
        _ => "rows of the stiffness matrix",
    }
}

fn matrix_columns(what: &'static str) -> &'static str {
    match what {
        "mass" => "columns of the mass matrix (it must be square)",
        "damping" => "columns of the damping matrix (it must be square)",
        _ => "columns of the stiffness matrix (it must be square)",
    }
}

fn check_dofs(n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::DimensionMismatch {
            what: "degrees of freedom",
            expected: 1,
            found: 0,
        });
    }
    if n > MAX_DOFS {
        return Err(Error::DimensionMismatch {
            what: "degrees of freedom (at most MAX_DOFS)",
            expected: MAX_DOFS,
            found: n,
        });
    }
    Ok(())
}

/// A friction contact element of a [`MechanicalSystem`]: direction `w`
/// (sparse, `(dof, coefficient)` pairs), normal load `N > 0`, friction law,
/// optionally a tangential stiffness `k_t` (Jenkins element) and the speed
/// `v` of a moving counter-surface.
///
/// Relative displacement and velocity `u = wᵀq`, `u̇ = wᵀq̇ + v` (`u̇` is the
/// law's `v_rel`); force `λ` on the structure `−w λ`:
///
/// * plain: `λ = N f(u̇, z)`;
/// * Jenkins: stick `λ = k_t (u − s)` while `|λ| < N f_s`, slip
///   `λ = N sign(u̇) g(u̇)` with the slider moving at `ṡ = u̇ − λ̇/k_t` until it
///   stops (`ṡ = 0`, where `u̇` reverses for a Coulomb slider); against a
///   moving surface a stuck slider rides along, `ṡ = −v`. The slider uses the law's
///   [`FrictionLaw::static_coefficient`] and [`FrictionLaw::slip_coefficient`],
///   so it needs a holding-force law ([`CoulombStribeck`](crate::friction::CoulombStribeck)
///   or [`Switch`](crate::friction::Switch), whose band is not used).
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::Contact;
/// let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
/// // damper between blades 0 and 1: u = q_1 − q_0, spring k_t = 20 before the slider
/// let c = Contact::between(0, 1, 10.0, slider)?.with_tangential_stiffness(20.0)?;
/// assert_eq!(c.direction(), &[(0, -1.0), (1, 1.0)]);
/// assert_eq!(c.tangential_stiffness(), Some(20.0));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Contact<L> {
    direction: Vec<(usize, f64)>,
    normal_load: f64,
    law: L,
    tangential_stiffness: Option<f64>,
    surface_velocity: f64,
}

impl<L: FrictionLaw> Contact<L> {
    /// Contact along `direction` (`(dof, coefficient)` pairs, no dof twice,
    /// finite coefficients not all zero), normal load `normal_load > 0`, law `law`.
    pub fn new(direction: Vec<(usize, f64)>, normal_load: f64, law: L) -> Result<Self> {
        if direction.is_empty() {
            return Err(Error::DimensionMismatch {
                what: "entries of a contact direction",
                expected: 1,
                found: 0,
            });
        }
        for (k, &(dof, c)) in direction.iter().enumerate() {
            finite("direction coefficient", c)?;
            if direction[..k].iter().any(|&(d, _)| d == dof) {
                return Err(Error::InvalidParameter {
                    name: "direction dof",
                    value: dof as f64,
                    reason: "a contact direction names a degree of freedom twice",
                });
            }
        }
        if direction.iter().all(|&(_, c)| c == 0.0) {
            return Err(Error::InvalidParameter {
                name: "direction coefficient",
                value: 0.0,
                reason: "a contact direction must not be zero",
            });
        }
        positive("normal_load", normal_load)?;
        if law.internal_states() > 1 {
            return Err(Error::Unsupported {
                what: "a friction law with more than one internal state",
                reason: "a contact carries at most one internal state z",
            });
        }
        Ok(Self {
            direction,
            normal_load,
            law,
            tangential_stiffness: None,
            surface_velocity: 0.0,
        })
    }

    /// Contact between degrees of freedom `a` (the body) and `b` (the
    /// counter-surface): `w = e_b − e_a`, `u = q_b − q_a`; the force on `a` is `+λ`.
    pub fn between(a: usize, b: usize, normal_load: f64, law: L) -> Result<Self> {
        Self::new(vec![(a, -1.0), (b, 1.0)], normal_load, law)
    }

    /// Contact of degree of freedom `dof` with the frame: `w = −e_dof`, so
    /// `v_rel = −q̇_dof` (eq. 6) and the force on the body is `+λ`.
    pub fn grounded(dof: usize, normal_load: f64, law: L) -> Result<Self> {
        Self::new(vec![(dof, -1.0)], normal_load, law)
    }

    /// The same contact as a Jenkins element: tangential stiffness
    /// `k_t > 0` in series with the slider. Needs a holding-force law
    /// ([`FrictionLaw::needs_holding`]) for the slider.
    pub fn with_tangential_stiffness(self, k_t: f64) -> Result<Self> {
        positive("tangential_stiffness", k_t)?;
        if !self.law.needs_holding() || self.law.internal_states() != 0 {
            return Err(Error::Unsupported {
                what: "a Jenkins contact with a smooth or dynamic friction law",
                reason: "the slider of a Jenkins element sticks exactly: use a holding-force \
                         law (CoulombStribeck, or Switch whose band is then unused)",
            });
        }
        Ok(Self {
            tangential_stiffness: Some(k_t),
            ..self
        })
    }

    /// The same contact against a counter-surface moving at `velocity` (a
    /// belt): `u̇ = wᵀq̇ + velocity`.
    pub fn with_surface_velocity(self, velocity: f64) -> Result<Self> {
        finite("surface_velocity", velocity)?;
        Ok(Self {
            surface_velocity: velocity,
            ..self
        })
    }

    /// The direction `w` as `(dof, coefficient)` pairs.
    pub fn direction(&self) -> &[(usize, f64)] {
        &self.direction
    }
    /// Normal load `N`.
    pub fn normal_load(&self) -> f64 {
        self.normal_load
    }
    /// The friction law.
    pub fn law(&self) -> &L {
        &self.law
    }
    /// Tangential stiffness `k_t` of a Jenkins contact, `None` for a plain one.
    pub fn tangential_stiffness(&self) -> Option<f64> {
        self.tangential_stiffness
    }
    /// Speed `v` of the counter-surface (0: the frame or another dof).
    pub fn surface_velocity(&self) -> f64 {
        self.surface_velocity
    }
    /// `wᵀ x` for a vector `x` over the degrees of freedom (`x.len() ≥` the
    /// largest dof of the direction, else the missing entries count as 0).
    pub fn project(&self, x: &[f64]) -> f64 {
        self.direction
            .iter()
            .map(|&(d, c)| c * x.get(d).copied().unwrap_or(0.0))
            .sum()
    }
}

/// What a contact keeps in the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Memoryless smooth law: nothing.
    Smooth,
    /// Dynamic law: `z`.
    Dynamic,
    /// Holding-force law (switch, set-valued): the mode.
    Holding,
    /// Jenkins element: slider position `s`, then the mode.
    Jenkins,
}

impl Kind {
    fn entries(self) -> usize {
        match self {
            Self::Smooth => 0,
            Self::Dynamic | Self::Holding => 1,
            Self::Jenkins => 2,
        }
    }
}

/// Compressed sparse rows (or columns) of a dense matrix, exact zeros dropped.
#[derive(Debug, Clone, Default)]
struct Sparse {
    ptr: Vec<usize>,
    idx: Vec<usize>,
    val: Vec<f64>,
}

impl Sparse {
    /// Rows of `a` (`by_rows`) or its columns.
    fn of(a: &DMatrix<f64>, by_rows: bool) -> Self {
        let (outer, inner) = if by_rows {
            (a.nrows(), a.ncols())
        } else {
            (a.ncols(), a.nrows())
        };
        let mut s = Self {
            ptr: Vec::with_capacity(outer + 1),
            ..Self::default()
        };
        s.ptr.push(0);
        for o in 0..outer {
            for i in 0..inner {
                let v = if by_rows { a[(o, i)] } else { a[(i, o)] };
                if v != 0.0 {
                    s.idx.push(i);
                    s.val.push(v);
                }
            }
            s.ptr.push(s.idx.len());
        }
        s
    }
    #[inline]
    fn lane(&self, o: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.ptr[o], self.ptr[o + 1]);
        self.idx[a..b]
            .iter()
            .copied()
            .zip(self.val[a..b].iter().copied())
    }
}

/// A general mechanical system with friction contacts,
/// `M q̈ + C q̇ + K q + Σ_j w_j λ_j = B F(t)` (see the [module docs](self)
/// for the contact forces, the sign convention and the state layout).
///
/// It implements [`OdeSystem`], [`OdeJacobian`] and [`FrictionSystem`], so
/// every integrator and analysis of the crate runs on it; the paper's models
/// convert into it (`Oscillator::to_mechanical` and the like).
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::{Contact, Matrices, MechanicalSystem};
/// // two blades (unit mass, Ω = 1, 1 % damping) joined by a Jenkins damper
/// let m = Matrices::diagonal(&[1.0, 1.0], &[0.02, 0.02], &[1.0, 1.0])?;
/// let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
/// let damper = Contact::between(0, 1, 1.0, slider)?.with_tangential_stiffness(5.0)?;
/// let sys = MechanicalSystem::new(m, vec![damper], Harmonic::per_body(0.9, vec![1.0], vec![0.0])?)?;
/// assert_eq!(sys.dofs(), 2);
/// // block layout per dof (q_i, q̇_i, slider s and mode of the contacts anchored
/// // at i): (q_0, q̇_0, s, mode, q_1, q̇_1, padding, padding)
/// assert_eq!(sys.dim(), 8);
/// assert_eq!(sys.contact_state_index(0), Some(2));
/// // stuck, the damper is a spring k_t between the blades
/// assert_eq!(sys.stuck_stiffness()[(0, 1)], -5.0);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct MechanicalSystem<L, E> {
    matrices: Matrices,
    contacts: Vec<Contact<L>>,
    excitation: E,
    load: Option<DMatrix<f64>>,
    stick_pull: f64,
    // ---- derived by `assemble` ----
    n: usize,
    /// Excitation bodies `m` (columns of `B`).
    bodies: usize,
    /// `M⁻¹K`, `M⁻¹C` by rows.
    a_k: Sparse,
    a_c: Sparse,
    /// `G = M⁻¹B` by columns and by rows.
    g_cols: Sparse,
    g_rows: Sparse,
    /// `B` by columns (input power); identity when `None`.
    b_cols: Sparse,
    /// `M`, `K`, `C` by rows (energies and powers).
    m_rows: Sparse,
    k_rows: Sparse,
    c_rows: Sparse,
    /// Directions `w_j` (lane `j`) and `M⁻¹ w_j`.
    w: Sparse,
    mw: Sparse,
    /// `w_jᵀ M⁻¹ w_j`.
    mu: Vec<f64>,
    kinds: Vec<Kind>,
    /// State index of each contact's first entry (unused for `Smooth`).
    slot: Vec<usize>,
    /// Contacts with a mode (guards), in guard order.
    moded: Vec<usize>,
    /// State entries per cell of the interleaved layout (2 for the dense one).
    stride: usize,
    /// State index of `q_i` per dof.
    qi: Vec<usize>,
    dim: usize,
    structure: JacobianStructure,
    any_holding: bool,
}

impl<L: FrictionLaw, E: Excitation> MechanicalSystem<L, E> {
    /// The system `M q̈ + C q̇ + K q + Σ_j w_j λ_j = F(t)`, body `i` of the
    /// excitation acting on degree of freedom `i`. Every contact direction
    /// must name existing degrees of freedom.
    pub fn new(matrices: Matrices, contacts: Vec<Contact<L>>, excitation: E) -> Result<Self> {
        matrices.validate()?;
        let mut s = Self {
            matrices,
            contacts,
            excitation,
            load: None,
            stick_pull: 1.0,
            n: 0,
            bodies: 0,
            a_k: Sparse::default(),
            a_c: Sparse::default(),
            g_cols: Sparse::default(),
            g_rows: Sparse::default(),
            b_cols: Sparse::default(),
            m_rows: Sparse::default(),
            k_rows: Sparse::default(),
            c_rows: Sparse::default(),
            w: Sparse::default(),
            mw: Sparse::default(),
            mu: Vec::new(),
            kinds: Vec::new(),
            slot: Vec::new(),
            moded: Vec::new(),
            stride: 2,
            qi: Vec::new(),
            dim: 0,
            structure: JacobianStructure::Dense,
            any_holding: false,
        };
        s.assemble()?;
        Ok(s)
    }

    /// The same system with external force `f = B F(t)`: `B` is `n × m`,
    /// column `k` the load pattern of excitation body `k` (finite entries).
    pub fn with_load_distribution(mut self, b: DMatrix<f64>) -> Result<Self> {
        if b.nrows() != self.n {
            return Err(Error::DimensionMismatch {
                what: "rows of the load-distribution matrix",
                expected: self.n,
                found: b.nrows(),
            });
        }
        if b.ncols() == 0 || b.ncols() > MAX_DOFS {
            return Err(Error::DimensionMismatch {
                what: "columns of the load-distribution matrix (1 to MAX_DOFS)",
                expected: 1,
                found: b.ncols(),
            });
        }
        if let Some(v) = b.iter().find(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "load_distribution",
                value: *v,
                reason: "every entry of the matrix must be finite",
            });
        }
        self.load = Some(b);
        self.assemble()?;
        Ok(self)
    }

    /// The same system with the stick pull rate `rate > 0` of holding-force
    /// laws (a sticking contact's relative velocity obeys `ü = −rate · u̇`,
    /// the switch model's pull to the middle of its band, `docs/model.md`
    /// sec. 6); 1 by default, the natural frequency for the converted oscillator.
    pub fn with_stick_pull(mut self, rate: f64) -> Result<Self> {
        positive("stick_pull", rate)?;
        self.stick_pull = rate;
        Ok(self)
    }

    /// The same system with every contact a Jenkins element of tangential
    /// stiffness `k_t` (e.g. a converted [`CyclicChain`](super::CyclicChain)
    /// with a holding-force law: a ring of elastic dry-friction dampers).
    pub fn with_tangential_stiffness(mut self, k_t: f64) -> Result<Self> {
        let contacts = std::mem::take(&mut self.contacts);
        self.contacts = contacts
            .into_iter()
            .map(|c| c.with_tangential_stiffness(k_t))
            .collect::<Result<_>>()?;
        self.assemble()?;
        Ok(self)
    }

    /// The cyclic chain of eq. 12 ([`CyclicChain`](super::CyclicChain), `N =
    /// blades ≥ 3` tuned blades of unit mass and frequency) with a **Jenkins**
    /// contact between blade `i` and `i + 1 (mod N)`: tangential stiffness
    /// `tangential_stiffness`, slider law `slider` (a holding-force law), normal
    /// load, damping ratio and linear coupling from `params`:
    ///
    /// `q̈_i + 2D q̇_i + q_i = λ_i − λ_{i−1} + κ (q_{i+1} − 2q_i + q_{i−1}) + F_i(t)`,
    /// `λ_i` the force of the Jenkins contact on `u_i = q_{i+1} − q_i`.
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::{ChainParams, JacobianStructure, MechanicalSystem};
    /// let slider = CoulombStribeck::new(Stribeck::coulomb(0.4)?);
    /// let ring = MechanicalSystem::jenkins_ring(12, slider, 5.0, Zero, ChainParams::default())?;
    /// assert_eq!(
    ///     ring.jacobian_structure(),
    ///     JacobianStructure::BlockTridiagonal { block: 4, blocks: 12, cyclic: true }
    /// );
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn jenkins_ring(
        blades: usize,
        slider: L,
        tangential_stiffness: f64,
        excitation: E,
        params: super::ChainParams,
    ) -> Result<Self>
    where
        L: Clone,
    {
        if blades < 3 {
            return Err(Error::DimensionMismatch {
                what: "blades of a Jenkins ring",
                expected: 3,
                found: blades,
            });
        }
        check_dofs(blades)?;
        crate::error::non_negative("damping", params.damping)?;
        crate::error::non_negative("coupling", params.coupling)?;
        let n = blades;
        let kappa = params.coupling;
        let mut m =
            Matrices::diagonal(&vec![1.0; n], &vec![2.0 * params.damping; n], &vec![1.0; n])?;
        let mut contacts = Vec::with_capacity(n);
        for i in 0..n {
            let b = (i + 1) % n;
            if kappa != 0.0 {
                m.stiffness[(i, i)] += kappa;
                m.stiffness[(b, b)] += kappa;
                m.stiffness[(i, b)] -= kappa;
                m.stiffness[(b, i)] -= kappa;
            }
            contacts.push(
                Contact::between(i, b, params.normal_load, slider.clone())?
                    .with_tangential_stiffness(tangential_stiffness)?,
            );
        }
        Self::new(m, contacts, excitation)
    }

    /// Derived operators, state layout and Jacobian structure.
    fn assemble(&mut self) -> Result<()> {
        let n = self.matrices.dofs();
        self.n = n;
        for c in &self.contacts {
            for &(d, _) in &c.direction {
                if d >= n {
                    return Err(Error::InvalidParameter {
                        name: "direction dof",
                        value: d as f64,
                        reason: "a contact direction names a degree of freedom that does not exist",
                    });
                }
            }
        }
        let m = &self.matrices.mass;
        let diagonal = (0..n).all(|i| (0..n).all(|k| i == k || m[(i, k)] == 0.0));
        // M⁻¹ X: exact division for a diagonal (lumped) mass matrix
        let chol = if diagonal {
            None
        } else {
            Some(m.clone().cholesky().ok_or(Error::InvalidParameter {
                name: "mass",
                value: m.diagonal().min(),
                reason: "the mass matrix must be positive definite",
            })?)
        };
        let solve = |x: &DMatrix<f64>| -> DMatrix<f64> {
            match &chol {
                Some(c) => c.solve(x),
                None => {
                    let mut y = x.clone();
                    for i in 0..n {
                        let mi = m[(i, i)];
                        for v in y.row_mut(i).iter_mut() {
                            *v /= mi;
                        }
                    }
                    y
                }
            }
        };
        self.a_k = Sparse::of(&solve(&self.matrices.stiffness), true);
        self.a_c = Sparse::of(&solve(&self.matrices.damping), true);
        let b = match &self.load {
            Some(b) => b.clone(),
            None => DMatrix::identity(n, n),
        };
        self.bodies = b.ncols();
        let g = solve(&b);
        self.g_cols = Sparse::of(&g, false);
        self.g_rows = Sparse::of(&g, true);
        self.b_cols = Sparse::of(&b, false);
        self.m_rows = Sparse::of(m, true);
        self.k_rows = Sparse::of(&self.matrices.stiffness, true);
        self.c_rows = Sparse::of(&self.matrices.damping, true);
        let nc = self.contacts.len();
        let mut wd = DMatrix::zeros(n, nc);
        for (j, c) in self.contacts.iter().enumerate() {
            for &(d, v) in &c.direction {
                wd[(d, j)] = v;
            }
        }
        // directions in the order given (the anchor is the first entry)
        self.w = Sparse {
            ptr: std::iter::once(0)
                .chain(self.contacts.iter().scan(0, |acc, c| {
                    *acc += c.direction.len();
                    Some(*acc)
                }))
                .collect(),
            idx: self
                .contacts
                .iter()
                .flat_map(|c| c.direction.iter().map(|&(d, _)| d))
                .collect(),
            val: self
                .contacts
                .iter()
                .flat_map(|c| c.direction.iter().map(|&(_, v)| v))
                .collect(),
        };
        let mwd = solve(&wd);
        self.mw = Sparse::of(&mwd, false);
        self.mu = (0..nc)
            .map(|j| self.contacts[j].project_column(&mwd, j))
            .collect();
        self.kinds = self
            .contacts
            .iter()
            .map(|c| {
                if c.tangential_stiffness.is_some() {
                    Kind::Jenkins
                } else if c.law.needs_holding() {
                    Kind::Holding
                } else if c.law.internal_states() == 1 {
                    Kind::Dynamic
                } else {
                    Kind::Smooth
                }
            })
            .collect();
        self.any_holding = self.kinds.contains(&Kind::Holding);
        self.moded = (0..nc)
            .filter(|&j| matches!(self.kinds[j], Kind::Holding | Kind::Jenkins))
            .collect();
        // cell detection: the smallest cell size g (dividing n) such that
        // every coupling joins dofs of the same or neighbouring cells, or the
        // corner cells (0, n/g − 1) of a ring; g = 1 is the per-dof band
        let layout = self.cell_layout();
        self.slot = vec![0; nc];
        self.qi = vec![0; n];
        if let Some((g, corner)) = layout {
            let cells = n / g;
            let mut per_cell = vec![0usize; cells];
            for (j, c) in self.contacts.iter().enumerate() {
                per_cell[c.direction[0].0 / g] += self.kinds[j].entries();
            }
            self.stride = 2 * g + per_cell.iter().copied().max().unwrap_or(0);
            for (i, q) in self.qi.iter_mut().enumerate() {
                *q = self.stride * (i / g) + 2 * (i % g);
            }
            let mut used = vec![0usize; cells];
            for (j, c) in self.contacts.iter().enumerate() {
                let a = c.direction[0].0 / g;
                self.slot[j] = self.stride * a + 2 * g + used[a];
                used[a] += self.kinds[j].entries();
            }
            self.dim = self.stride * cells;
            self.structure = if self.stride <= MAX_BLOCK && cells >= 2 && (cells >= 3 || !corner) {
                JacobianStructure::BlockTridiagonal {
                    block: self.stride,
                    blocks: cells,
                    cyclic: corner,
                }
            } else {
                JacobianStructure::Dense
            };
        } else {
            self.stride = 2;
            for (i, q) in self.qi.iter_mut().enumerate() {
                *q = 2 * i;
            }
            let mut next = 2 * n;
            for j in 0..nc {
                self.slot[j] = next;
                next += self.kinds[j].entries();
            }
            self.dim = next;
            self.structure = JacobianStructure::Dense;
        }
        Ok(())
    }

    /// Calls `f(i, k)` for every coupling of degrees of freedom `i` (row) and
    /// `k` (column) of the Jacobian: the nonzeros of `M⁻¹K` and `M⁻¹C`, and per
    /// contact `supp(M⁻¹w_j) × supp(w_j)` and the couplings of its internal
    /// entries, stored with its anchor (the first dof of its direction).
    /// Stops at the first `false` of `f` and returns it.
    fn couplings(&self, mut f: impl FnMut(usize, usize) -> bool) -> bool {
        for a in [&self.a_k, &self.a_c] {
            for i in 0..self.n {
                for (k, _) in a.lane(i) {
                    if !f(i, k) {
                        return false;
                    }
                }
            }
        }
        for j in 0..self.contacts.len() {
            let anchor = self.contacts[j].direction[0].0;
            for (r, _) in self.mw.lane(j) {
                for (c, _) in self.w.lane(j) {
                    if !f(r, c) {
                        return false;
                    }
                }
                if !f(r, anchor) {
                    return false;
                }
            }
            for (c, _) in self.w.lane(j) {
                if !f(anchor, c) {
                    return false;
                }
            }
        }
        true
    }

    /// Whether every coupling joins dofs in the same or neighbouring cells of
    /// `g` consecutive dofs (cell `i / g`), or the corner cells `0, n/g − 1`
    /// of a ring (at least three cells): `Some(corner used)`, `None` if not.
    fn cells_fit(&self, g: usize) -> Option<bool> {
        let cells = self.n / g;
        let mut corner = false;
        let ok = self.couplings(|i, k| {
            let d = (i / g).abs_diff(k / g);
            if d <= 1 {
                true
            } else if cells >= 3 && d == cells - 1 {
                corner = true;
                true
            } else {
                false
            }
        });
        ok.then_some(corner)
    }

    /// The cell size `g` of the interleaved state layout and whether the ring
    /// corners are used, `None` for the dense layout (a holding-force law, or
    /// no admissible `g`). `g = 1` whenever the per-dof band fits (its layout
    /// is kept even when its stride exceeds [`MAX_BLOCK`]); otherwise the
    /// smallest `g ≥ 2` dividing `n`, with at least [`MIN_CELLS`] cells (with
    /// fewer, every block of a ring is present: nothing to gain over the
    /// dense layout), whose cell stride
    /// `2g + (entries of the contacts anchored in the cell)` is at most
    /// [`MAX_BLOCK`].
    fn cell_layout(&self) -> Option<(usize, bool)> {
        let n = self.n;
        if self.any_holding || n == 0 {
            return None;
        }
        if let Some(corner) = self.cells_fit(1) {
            return Some((1, corner));
        }
        (2..=MAX_BLOCK / 2)
            .filter(|&g| n.is_multiple_of(g) && n / g >= MIN_CELLS)
            .filter(|&g| {
                let mut per_cell = vec![0usize; n / g];
                for (j, c) in self.contacts.iter().enumerate() {
                    per_cell[c.direction[0].0 / g] += self.kinds[j].entries();
                }
                2 * g + per_cell.iter().copied().max().unwrap_or(0) <= MAX_BLOCK
            })
            .find_map(|g| self.cells_fit(g).map(|corner| (g, corner)))
    }

    // ---------------------------------------------------------------- accessors

    /// Number of degrees of freedom `n`.
    pub fn dofs(&self) -> usize {
        self.n
    }
    /// The matrices `M`, `C`, `K`.
    pub fn matrices(&self) -> &Matrices {
        &self.matrices
    }
    /// Mass matrix `M`.
    pub fn mass(&self) -> &DMatrix<f64> {
        &self.matrices.mass
    }
    /// Damping matrix `C`.
    pub fn damping(&self) -> &DMatrix<f64> {
        &self.matrices.damping
    }
    /// Stiffness matrix `K`.
    pub fn stiffness(&self) -> &DMatrix<f64> {
        &self.matrices.stiffness
    }
    /// The contact elements (their number is [`FrictionSystem::contacts`]).
    pub fn contact_elements(&self) -> &[Contact<L>] {
        &self.contacts
    }
    /// The excitation `F(t)`.
    pub fn excitation(&self) -> &E {
        &self.excitation
    }
    /// The load-distribution matrix `B` (`None`: the identity, body `i` on dof `i`).
    pub fn load_distribution(&self) -> Option<&DMatrix<f64>> {
        self.load.as_ref()
    }
    /// Number of excitation bodies `m` read from the excitation (columns of `B`).
    pub fn excitation_bodies(&self) -> usize {
        self.bodies
    }
    /// Stick pull rate of holding-force laws (see [`Self::with_stick_pull`]).
    pub fn stick_pull(&self) -> f64 {
        self.stick_pull
    }

    /// External force over the degrees of freedom, `f(t) = B F(t)`, into `out`
    /// (length `n`).
    pub fn external_force(&self, t: f64, out: &mut [f64]) -> Result<()> {
        if out.len() != self.n {
            return Err(Error::DimensionMismatch {
                what: "external force buffer",
                expected: self.n,
                found: out.len(),
            });
        }
        out.fill(0.0);
        for k in 0..self.bodies {
            let f = self.excitation.force(t, k);
            for (r, b) in self.b_cols.lane(k) {
                out[r] += b * f;
            }
        }
        Ok(())
    }

    /// Stiffness of the structure with every Jenkins contact stuck,
    /// `K + Σ_j k_t,j w_j w_jᵀ` (plain contacts add nothing).
    pub fn stuck_stiffness(&self) -> DMatrix<f64> {
        let mut k = self.matrices.stiffness.clone();
        for c in &self.contacts {
            if let Some(kt) = c.tangential_stiffness {
                for &(a, va) in &c.direction {
                    for &(b, vb) in &c.direction {
                        k[(a, b)] += kt * va * vb;
                    }
                }
            }
        }
        k
    }

    /// State index of `q_i` (for `i ≥ n` an index past the state,
    /// `dim + 2 (i − n)`, as no degree of freedom has it).
    pub fn position_index(&self, i: usize) -> usize {
        match self.qi.get(i) {
            Some(&p) => p,
            None => self.dim.saturating_add((i - self.n).saturating_mul(2)),
        }
    }
    /// State index of `q̇_i` (past the state for `i ≥ n`).
    pub fn velocity_index(&self, i: usize) -> usize {
        self.position_index(i).saturating_add(1)
    }
    /// State index of the first internal entry of contact `j` (`z` of a
    /// dynamic law, the mode of a holding-force law, the slider position `s`
    /// of a Jenkins contact, whose mode follows at the next index); `None` for
    /// a memoryless smooth law or `j` out of range.
    pub fn contact_state_index(&self, j: usize) -> Option<usize> {
        match self.kinds.get(j) {
            Some(Kind::Smooth) | None => None,
            Some(_) => Some(self.slot[j]),
        }
    }

    /// A full state from positions `q` and velocities `q̇` (length `n` each):
    /// contact internal states at zero (Jenkins sliders at `s = 0`: springs
    /// unstretched at `q = 0`), modes consistent at `t`.
    pub fn state(&self, t: f64, q: &[f64], qdot: &[f64]) -> Result<Vec<f64>> {
        for (what, v) in [("positions", q), ("velocities", qdot)] {
            if v.len() != self.n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: self.n,
                    found: v.len(),
                });
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::InvalidParameter {
                    name: what,
                    value: *x,
                    reason: "every component must be finite",
                });
            }
        }
        let mut y = vec![0.0; self.dim];
        for i in 0..self.n {
            y[self.position_index(i)] = q[i];
            y[self.velocity_index(i)] = qdot[i];
        }
        self.consistent_modes(t, &mut y);
        Ok(y)
    }

    /// Force `λ_j` of contact `j` at `(t, y)`.
    pub fn contact_force(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        match self.kinds[j] {
            Kind::Holding if y[self.slot[j]] == STICK => self.holding(j, t, y).0,
            _ => self.free_force(j, y),
        }
    }

    // ---------------------------------------------------------------- kernel

    /// `u_j = w_jᵀ q`.
    #[inline]
    fn u(&self, j: usize, y: &[f64]) -> f64 {
        let mut it = self.w.lane(j);
        let mut acc = match it.next() {
            Some((d, c)) => c * y[self.qi[d]],
            None => 0.0,
        };
        for (d, c) in it {
            acc += c * y[self.qi[d]];
        }
        acc
    }

    /// `u̇_j = w_jᵀ q̇ + v_j`.
    #[inline]
    fn u_dot(&self, j: usize, y: &[f64]) -> f64 {
        let mut it = self.w.lane(j);
        let mut acc = match it.next() {
            Some((d, c)) => c * y[self.qi[d] + 1],
            None => 0.0,
        };
        for (d, c) in it {
            acc += c * y[self.qi[d] + 1];
        }
        acc + self.contacts[j].surface_velocity
    }

    /// Force of contact `j` except a holding-force law in stick (which needs
    /// the other forces, [`Self::holding`]).
    #[inline]
    fn free_force(&self, j: usize, y: &[f64]) -> f64 {
        let c = &self.contacts[j];
        match self.kinds[j] {
            Kind::Smooth => {
                c.normal_load * c.law.coefficient(&ContactState::sliding(self.u_dot(j, y)))
            }
            Kind::Dynamic => {
                let z = y[self.slot[j]];
                c.normal_load
                    * c.law
                        .coefficient(&ContactState::sliding(self.u_dot(j, y)).with_z(z))
            }
            Kind::Holding => {
                let m = y[self.slot[j]];
                c.normal_load * c.law.slip_coefficient(self.u_dot(j, y), m).0
            }
            Kind::Jenkins => {
                let m = y[self.slot[j] + 1];
                if m.abs() == 1.0 {
                    c.normal_load * c.law.slip_coefficient(self.u_dot(j, y), m).0
                } else {
                    self.jenkins_spring(j, y)
                }
            }
        }
    }

    /// Spring force `k_t (u − s)` of Jenkins contact `j`.
    #[inline]
    fn jenkins_spring(&self, j: usize, y: &[f64]) -> f64 {
        let kt = self.contacts[j].tangential_stiffness.unwrap_or(0.0);
        kt * (self.u(j, y) - y[self.slot[j]])
    }

    /// Row `r` of `q̈` from the structure, the excitation and every contact
    /// but the holding-force laws in stick.
    fn free_acceleration(&self, r: usize, t: f64, y: &[f64]) -> f64 {
        let mut acc = self.structural_acceleration(r, t, y);
        for j in 0..self.contacts.len() {
            if self.kinds[j] == Kind::Holding && y[self.slot[j]] == STICK {
                continue;
            }
            let mut m_r = 0.0;
            for (row, m) in self.mw.lane(j) {
                if row == r {
                    m_r = m;
                }
            }
            if m_r != 0.0 {
                acc -= m_r * self.free_force(j, y);
            }
        }
        acc
    }

    /// `(λ, can hold)` of holding-force contact `j` in stick: the force that
    /// makes `ü_j = −rate · u̇_j` given the other contacts (those in stick
    /// excluded), `λ = (w_jᵀ a + rate · u̇_j) / (w_jᵀ M⁻¹ w_j)`, clamped to `±N f_s`.
    fn holding(&self, j: usize, t: f64, y: &[f64]) -> (f64, bool) {
        let mut wa = 0.0;
        for (d, c) in self.w.lane(j) {
            wa += c * self.free_acceleration(d, t, y);
        }
        self.holding_from(j, y, wa)
    }

    #[inline]
    fn holding_from(&self, j: usize, y: &[f64], wa: f64) -> (f64, bool) {
        let c = &self.contacts[j];
        let lam = (wa + self.stick_pull * self.u_dot(j, y)) / self.mu[j];
        let f = lam / c.normal_load;
        let f_s = c.law.static_coefficient();
        (c.normal_load * f.clamp(-f_s, f_s), f.abs() <= f_s)
    }

    fn rhs_impl(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy.fill(0.0);
        for &p in &self.qi {
            dy[p] = y[p + 1];
        }
        // excitation a chunk at a time through a stack buffer (no allocation)
        const CHUNK: usize = 32;
        let mut forces = [0.0; CHUNK];
        let mut first = 0;
        while first < self.bodies {
            let len = CHUNK.min(self.bodies - first);
            self.excitation.forces(t, first, &mut forces[..len]);
            for (k, &f) in forces[..len].iter().enumerate() {
                for (r, g) in self.g_cols.lane(first + k) {
                    dy[self.qi[r] + 1] += g * f;
                }
            }
            first += len;
        }
        for i in 0..self.n {
            let mut acc = dy[self.qi[i] + 1];
            for (c, a) in self.a_k.lane(i) {
                acc -= a * y[self.qi[c]];
            }
            for (c, a) in self.a_c.lane(i) {
                acc -= a * y[self.qi[c] + 1];
            }
            dy[self.qi[i] + 1] = acc;
        }
        let mut sticking_holding = false;
        let mut jenkins_slipping = false;
        for j in 0..self.contacts.len() {
            let lam = match self.kinds[j] {
                Kind::Dynamic => {
                    let c = &self.contacts[j];
                    let st = ContactState::sliding(self.u_dot(j, y)).with_z(y[self.slot[j]]);
                    let (f, zdot) = c.law.coefficient_and_rate(&st);
                    dy[self.slot[j]] = zdot;
                    c.normal_load * f
                }
                Kind::Holding if y[self.slot[j]] == STICK => {
                    sticking_holding = true;
                    continue;
                }
                Kind::Jenkins => {
                    // a stuck slider rides on the counter-surface: with u = wᵀq
                    // (surface travel not included) s moves at −v; a slipping
                    // one moves at ṡ = u̇ − λ̇/k_t − v (set below, λ̇ needs ü)
                    if y[self.slot[j] + 1].abs() != 1.0 {
                        dy[self.slot[j]] = -self.contacts[j].surface_velocity;
                    } else {
                        jenkins_slipping = true;
                    }
                    self.free_force(j, y)
                }
                _ => self.free_force(j, y),
            };
            for (r, m) in self.mw.lane(j) {
                dy[self.qi[r] + 1] -= m * lam;
            }
        }
        if sticking_holding {
            // each sticking contact against the free acceleration of the others
            for j in 0..self.contacts.len() {
                if self.kinds[j] != Kind::Holding || y[self.slot[j]] != STICK {
                    continue;
                }
                let mut wa = 0.0;
                for (d, c) in self.w.lane(j) {
                    wa += c * dy[self.qi[d] + 1];
                }
                let (lam, _) = self.holding_from(j, y, wa);
                for (r, m) in self.mw.lane(j) {
                    dy[self.qi[r] + 1] -= m * lam;
                }
            }
        }
        if jenkins_slipping {
            // slipping sliders: ṡ = u̇ − λ̇/k_t (relative to the surface) with
            // λ̇ = N g'(u̇) ü from the accelerations just assembled
            for j in 0..self.contacts.len() {
                if self.kinds[j] != Kind::Jenkins || y[self.slot[j] + 1].abs() != 1.0 {
                    continue;
                }
                let mut udd = 0.0;
                for (d, c) in self.w.lane(j) {
                    udd += c * dy[self.qi[d] + 1];
                }
                dy[self.slot[j]] =
                    self.slider_velocity(j, y, udd) - self.contacts[j].surface_velocity;
            }
        }
    }

    /// Slider velocity of slipping Jenkins contact `j` relative to the
    /// counter-surface, `ṡ = u̇ − λ̇/k_t`, `λ = N g(u̇) sign`, `λ̇ = N g'(u̇) ü`
    /// (`udd` is `ü`); exactly `u̇` for a Coulomb slider (`g' = 0`).
    #[inline]
    fn slider_velocity(&self, j: usize, y: &[f64], udd: f64) -> f64 {
        let c = &self.contacts[j];
        let v = self.u_dot(j, y);
        let df = c.law.slip_coefficient(v, y[self.slot[j] + 1]).1;
        if df == 0.0 {
            return v;
        }
        let kt = c.tangential_stiffness.unwrap_or(1.0);
        v - c.normal_load * df * udd / kt
    }

    /// [`Self::slider_velocity`] with `ü` from the full accelerations at `(t, y)`.
    fn slider_velocity_at(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        let c = &self.contacts[j];
        let df = c
            .law
            .slip_coefficient(self.u_dot(j, y), y[self.slot[j] + 1])
            .1;
        if df == 0.0 {
            return self.u_dot(j, y);
        }
        let mut udd = 0.0;
        for (d, w) in self.w.lane(j) {
            udd += w * self.acceleration(d, t, y);
        }
        self.slider_velocity(j, y, udd)
    }

    fn jacobian_impl<J: JacobianSink + ?Sized>(&self, y: &[f64], jac: &mut J) {
        jac.zero();
        for i in 0..self.n {
            jac.add(self.qi[i], self.qi[i] + 1, 1.0);
            for (c, a) in self.a_k.lane(i) {
                jac.add(self.qi[i] + 1, self.qi[c], -a);
            }
            for (c, a) in self.a_c.lane(i) {
                jac.add(self.qi[i] + 1, self.qi[c] + 1, -a);
            }
        }
        for j in 0..self.contacts.len() {
            let c = &self.contacts[j];
            let nl = c.normal_load;
            // ∂λ/∂u̇, ∂λ/∂u, and ∂λ/∂(own entry)
            let (dl_dv, dl_du, own) = match self.kinds[j] {
                Kind::Smooth => {
                    let p = c.law.partials(&ContactState::sliding(self.u_dot(j, y)));
                    (nl * p.df_dv, 0.0, None)
                }
                Kind::Dynamic => {
                    let zi = self.slot[j];
                    let st = ContactState::sliding(self.u_dot(j, y)).with_z(y[zi]);
                    let p = c.law.partials(&st);
                    for (col, wc) in self.w.lane(j) {
                        jac.add(zi, self.qi[col] + 1, wc * p.dzdot_dv);
                    }
                    jac.add(zi, zi, p.dzdot_dz);
                    (nl * p.df_dv, 0.0, Some((zi, nl * p.df_dz)))
                }
                Kind::Holding => {
                    let m = y[self.slot[j]];
                    if m == STICK {
                        continue; // the projection of `jacobian` (dense only)
                    }
                    (
                        nl * c.law.slip_coefficient(self.u_dot(j, y), m).1,
                        0.0,
                        None,
                    )
                }
                Kind::Jenkins => {
                    let m = y[self.slot[j] + 1];
                    if m.abs() == 1.0 {
                        // ṡ = wᵀq̇ − λ̇/k_t: the λ̇ term (through ü) is left out
                        for (col, wc) in self.w.lane(j) {
                            jac.add(self.slot[j], self.qi[col] + 1, wc);
                        }
                        (
                            nl * c.law.slip_coefficient(self.u_dot(j, y), m).1,
                            0.0,
                            None,
                        )
                    } else {
                        let kt = c.tangential_stiffness.unwrap_or(0.0);
                        (0.0, kt, Some((self.slot[j], -kt)))
                    }
                }
            };
            for (r, m) in self.mw.lane(j) {
                for (col, wc) in self.w.lane(j) {
                    if dl_dv != 0.0 {
                        jac.add(self.qi[r] + 1, self.qi[col] + 1, -(m * wc) * dl_dv);
                    }
                    if dl_du != 0.0 {
                        jac.add(self.qi[r] + 1, self.qi[col], -(m * wc) * dl_du);
                    }
                }
                if let Some((e, d)) = own {
                    jac.add(self.qi[r] + 1, e, -m * d);
                }
            }
        }
    }

    /// Dense Jacobian with the sticking holding-force contacts projected out:
    /// `∂λ_j/∂y = (w_jᵀ ∂a/∂y + rate ∂u̇_j/∂y) / μ_j`.
    fn project_holding(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        for j in 0..self.contacts.len() {
            if self.kinds[j] != Kind::Holding || y[self.slot[j]] != STICK {
                continue;
            }
            if !self.holding(j, t, y).1 {
                continue; // saturated: a constant force
            }
            for col in 0..self.dim {
                let mut r = 0.0;
                for (d, c) in self.w.lane(j) {
                    r += c * jac[(self.qi[d] + 1, col)];
                    if col == self.qi[d] + 1 {
                        r += self.stick_pull * c;
                    }
                }
                let dl = r / self.mu[j];
                if dl != 0.0 {
                    for (row, m) in self.mw.lane(j) {
                        jac[(self.qi[row] + 1, col)] -= m * dl;
                    }
                }
            }
        }
    }

    /// The `λ̇` term of a slipping Stribeck slider's rate in the dense
    /// Jacobian: `ṡ = u̇ − N g'(u̇) ü / k_t`, so its row gains
    /// `−(N/k_t) (g''(u̇) ü ∂u̇/∂y + g'(u̇) wᵀ ∂q̈/∂y)` (`g''` by a central
    /// difference of `g'`). The block Jacobian leaves it out (it couples
    /// dofs two apart).
    fn slider_rows(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        for j in 0..self.contacts.len() {
            if self.kinds[j] != Kind::Jenkins || y[self.slot[j] + 1].abs() != 1.0 {
                continue;
            }
            let m = y[self.slot[j] + 1];
            let c = &self.contacts[j];
            let v = self.u_dot(j, y);
            let df = c.law.slip_coefficient(v, m).1;
            if df == 0.0 {
                continue;
            }
            let h = 1e-6 * (1.0 + v.abs());
            let ddf = (c.law.slip_coefficient(v + h, m).1 - c.law.slip_coefficient(v - h, m).1)
                / (2.0 * h);
            let mut udd = 0.0;
            for (d, w) in self.w.lane(j) {
                udd += w * self.acceleration(d, t, y);
            }
            let scale = c.normal_load / c.tangential_stiffness.unwrap_or(1.0);
            let row = self.slot[j];
            for col in 0..self.dim {
                let mut dudd = 0.0;
                for (d, w) in self.w.lane(j) {
                    dudd += w * jac[(self.qi[d] + 1, col)];
                }
                jac[(row, col)] -= scale * df * dudd;
            }
            for (d, w) in self.w.lane(j) {
                jac[(row, self.qi[d] + 1)] -= scale * ddf * udd * w;
            }
        }
    }

    /// Full `q̈_r` (for the Jenkins dissipation in Stribeck slip).
    fn acceleration(&self, r: usize, t: f64, y: &[f64]) -> f64 {
        let mut acc = self.free_acceleration(r, t, y);
        for j in 0..self.contacts.len() {
            if self.kinds[j] == Kind::Holding && y[self.slot[j]] == STICK {
                for (row, m) in self.mw.lane(j) {
                    if row == r {
                        acc -= m * self.holding(j, t, y).0;
                    }
                }
            }
        }
        acc
    }

    // ---------------------------------------------------------------- guards

    fn guard_impl(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        let j = self.moded[k];
        let c = &self.contacts[j];
        let f_s = c.law.static_coefficient();
        let v = self.u_dot(j, y);
        match self.kinds[j] {
            Kind::Jenkins => {
                let m = y[self.slot[j] + 1];
                if m.abs() == 1.0 {
                    // slip lasts while the slider moves along m (λ ṡ ≥ 0)
                    m * self.slider_velocity_at(j, t, y)
                } else {
                    // stick: ends where the spring force reaches ∓N f_s (the
                    // opposite side) or ±N f_s again with u̇ along the last slip;
                    // the velocity term keeps the guard positive right after entry
                    let d = m.signum();
                    let lam = self.jenkins_spring(j, y);
                    let kt = c.tangential_stiffness.unwrap_or(0.0);
                    let limit = c.normal_load * f_s;
                    let opposite = limit + d * lam;
                    let same = (limit - d * lam).max(-kt * d * v);
                    opposite.min(same)
                }
            }
            _ => {
                let eta = c.law.stick_band().unwrap_or(0.0);
                let m = y[self.slot[j]];
                if m != STICK && eta == 0.0 {
                    // set-valued slip: `m u̇ ± ν` (ν the round-off level of u̇),
                    // `+` while the contact accelerates along m (ü = μ (λ_hold −
                    // λ_slip) at u̇ = 0, the unclamped holding force with this
                    // contact's slip force included is that difference), as `Belt`
                    let nu = self.velocity_noise(j, t, y);
                    let accelerating = m * self.holding_raw(j, t, y) >= 0.0;
                    m * v + if accelerating { nu } else { -nu }
                } else if m != STICK {
                    m * v - eta
                } else if eta > 0.0 {
                    eta - v.abs()
                } else {
                    f_s - (self.holding_raw(j, t, y) / c.normal_load).abs()
                }
            }
        }
    }

    /// Round-off level of `u̇_j = wᵀq̇ + v`: the rounding of the sum, and the
    /// velocity change over the time resolution `ε|t|` of a located switch and
    /// over the integration of a stick phase (acceleration scale
    /// `|wᵀ a_struct| + μ_j N f_s`, time scale `1/ρ`) — `Belt`'s rule.
    fn velocity_noise(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        let c = &self.contacts[j];
        let (mut vq, mut a) = (0.0, 0.0);
        for (d, w) in self.w.lane(j) {
            vq += (w * y[self.qi[d] + 1]).abs();
            a += w * self.structural_acceleration(d, t, y);
        }
        let a = a.abs() + self.mu[j] * c.normal_load * c.law.static_coefficient();
        64.0 * f64::EPSILON
            * (c.surface_velocity.abs() + vq + a * (1.0 / self.stick_pull + t.abs()))
    }

    /// Row `r` of `q̈` from the structure and the excitation alone.
    fn structural_acceleration(&self, r: usize, t: f64, y: &[f64]) -> f64 {
        let mut acc = 0.0;
        for (k, g) in self.g_rows.lane(r) {
            acc += g * self.excitation.force(t, k);
        }
        for (c, a) in self.a_k.lane(r) {
            acc -= a * y[self.qi[c]];
        }
        for (c, a) in self.a_c.lane(r) {
            acc -= a * y[self.qi[c] + 1];
        }
        acc
    }

    /// Projects `q̇` onto `u̇_j = 0` in the metric of `M` (`q̇ −= M⁻¹w_j u̇_j/μ_j`;
    /// exactly `q̇_d = −v/w_d` for a one-dof direction with a lumped mass).
    fn project_velocity(&self, j: usize, y: &mut [f64]) {
        let v = self.u_dot(j, y);
        let mut w = self.w.lane(j);
        let mut mw = self.mw.lane(j);
        if let (Some((d, wd)), None, Some((r, _)), None) =
            (w.next(), w.next(), mw.next(), mw.next())
        {
            if r == d {
                y[self.qi[d] + 1] = -self.contacts[j].surface_velocity / wd;
                return;
            }
        }
        let k = v / self.mu[j];
        for (r, m) in self.mw.lane(j) {
            y[self.qi[r] + 1] -= m * k;
        }
    }

    /// Unclamped holding force of contact `j`.
    fn holding_raw(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        let mut wa = 0.0;
        for (d, c) in self.w.lane(j) {
            wa += c * self.free_acceleration(d, t, y);
        }
        (wa + self.stick_pull * self.u_dot(j, y)) / self.mu[j]
    }

    fn switch_impl(&self, k: usize, t: f64, y: &mut [f64]) {
        let j = self.moded[k];
        let c = &self.contacts[j];
        match self.kinds[j] {
            Kind::Jenkins => {
                let mi = self.slot[j] + 1;
                let m = y[mi];
                let kt = c.tangential_stiffness.unwrap_or(1.0);
                if m.abs() == 1.0 {
                    // slip → stick where the slider stops (ṡ = 0; where u̇
                    // reverses for a Coulomb slider): the spring keeps the
                    // slip force N g(u̇) (±N f_s for Coulomb)
                    let lam = c.normal_load * c.law.slip_coefficient(self.u_dot(j, y), m).0;
                    y[self.slot[j]] = self.u(j, y) - lam / kt;
                    y[mi] = m * JENKINS_STICK;
                } else {
                    // stick → slip at |λ| = N f_s: the slider takes the slip
                    // force N g(u̇) ≤ N f_s at once (a forward jump of s, the
                    // spring energy drop dissipated); if it would then move
                    // against its force (a falling g near u̇ = 0), it sticks
                    // again at the dropped force
                    let d = signum(self.jenkins_spring(j, y));
                    y[mi] = d;
                    let lam = c.normal_load * c.law.slip_coefficient(self.u_dot(j, y), d).0;
                    y[self.slot[j]] = self.u(j, y) - lam / kt;
                    if d * self.slider_velocity_at(j, t, y) <= 0.0 {
                        y[mi] = d * JENKINS_STICK;
                    }
                }
            }
            _ => {
                let si = self.slot[j];
                let eta = c.law.stick_band().unwrap_or(0.0);
                let m = y[si];
                if eta == 0.0 {
                    // a set-valued switch happens on u̇_j = 0: what is left of u̇_j
                    // is integration error, whose sign would decide the new mode
                    self.project_velocity(j, y);
                }
                // the holding force is computed with this contact in stick
                y[si] = STICK;
                y[si] = if m != STICK {
                    if eta > 0.0 || self.holding(j, t, y).1 {
                        STICK
                    } else {
                        -m
                    }
                } else if eta > 0.0 {
                    signum(self.u_dot(j, y))
                } else {
                    signum(self.holding_raw(j, t, y))
                };
            }
        }
    }

    fn consistent_impl(&self, t: f64, y: &mut [f64]) {
        for &j in &self.moded {
            if self.kinds[j] == Kind::Holding {
                y[self.slot[j]] = STICK;
            }
        }
        for &j in &self.moded {
            let c = &self.contacts[j];
            let f_s = c.law.static_coefficient();
            let v = self.u_dot(j, y);
            match self.kinds[j] {
                Kind::Jenkins => {
                    let si = self.slot[j];
                    let lam = self.jenkins_spring(j, y);
                    let limit = c.normal_load * f_s;
                    let d = signum(lam);
                    if lam.abs() >= limit {
                        // spring beyond the slider's strength: the slider has slipped
                        let kt = c.tangential_stiffness.unwrap_or(1.0);
                        if d * v > 0.0 {
                            let lam = c.normal_load * c.law.slip_coefficient(v, d).0;
                            y[si] = self.u(j, y) - lam / kt;
                            y[si + 1] = d;
                        } else {
                            y[si] = self.u(j, y) - d * limit / kt;
                            y[si + 1] = d * JENKINS_STICK;
                        }
                    } else {
                        y[si + 1] = d * JENKINS_STICK;
                    }
                }
                _ => {
                    let si = self.slot[j];
                    let eta = c.law.stick_band().unwrap_or(0.0);
                    y[si] = if v.abs() > eta || (eta == 0.0 && v != 0.0) {
                        signum(v)
                    } else if eta > 0.0 || self.holding(j, t, y).1 {
                        STICK
                    } else {
                        signum(self.holding_raw(j, t, y))
                    };
                }
            }
        }
    }
}

impl<L: FrictionLaw> Contact<L> {
    /// `w_jᵀ x_j` for column `j` of a dense matrix over the dofs.
    fn project_column(&self, x: &DMatrix<f64>, j: usize) -> f64 {
        self.direction.iter().map(|&(d, c)| c * x[(d, j)]).sum()
    }
}

/// `±1` by sign (0 counts as +1: a mode must have a direction).
#[inline]
fn signum(v: f64) -> f64 {
    if v < 0.0 {
        SLIP_NEGATIVE
    } else {
        SLIP_POSITIVE
    }
}

impl<L: FrictionLaw, E: Excitation> OdeSystem for MechanicalSystem<L, E> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.rhs_impl(t, y, dy)
    }
    fn rest_state(&self) -> Vec<f64> {
        let mut y = vec![0.0; self.dim];
        self.consistent_impl(0.0, &mut y);
        y
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.excitation.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.excitation.period()
    }
    fn guards(&self) -> usize {
        self.moded.len()
    }
    fn guard(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        self.guard_impl(k, t, y)
    }
    /// Jenkins contacts: the slip guard `m ṡ`, `ṡ = u̇ − N g'(u̇) ü/k_t`, dips
    /// with the jumps of `ü` at other contacts' switches (docs/model.md sec. 9).
    fn guard_dips_are_physical(&self, k: usize) -> bool {
        self.moded
            .get(k)
            .is_some_and(|&j| self.kinds[j] == Kind::Jenkins)
    }
    fn switch_mode(&self, k: usize, t: f64, y: &mut [f64]) {
        self.switch_impl(k, t, y)
    }
    fn consistent_modes(&self, t: f64, y: &mut [f64]) {
        self.consistent_impl(t, y)
    }
    /// The mode of a holding-force contact (its slot) and of a Jenkins
    /// contact (after its slider position).
    fn is_mode_entry(&self, i: usize) -> bool {
        self.moded
            .iter()
            .any(|&j| i == self.slot[j] + usize::from(self.kinds[j] == Kind::Jenkins))
    }
}

impl<L: FrictionLaw, E: Excitation> OdeJacobian for MechanicalSystem<L, E> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.jacobian_impl(y, jac);
        if self.any_holding {
            self.project_holding(t, y, jac);
        }
        self.slider_rows(t, y, jac);
    }
    /// Block-(cyclic-)tridiagonal with one block per cell of `g` consecutive
    /// degrees of freedom when every coupling of `M⁻¹K`, `M⁻¹C` and of the
    /// contacts (`M⁻¹w_j` against `w_j` and the contact's own entries) joins
    /// dofs of the same or neighbouring cells, or the ring's corner cells
    /// `0, n/g − 1`, no holding-force law is present and the block (the cell's
    /// state entries) is at most [`MAX_BLOCK`]; dense otherwise. `g` is the
    /// smallest admissible divisor of `n` (1: nearest-neighbour dofs).
    fn jacobian_structure(&self) -> JacobianStructure {
        self.structure
    }
    fn block_jacobian(&self, _t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        if self.structure == JacobianStructure::Dense
            || jac.structure() != self.structure
            || y.len() != self.dim
        {
            return false;
        }
        self.jacobian_impl(y, jac);
        true
    }
}

impl<L: FrictionLaw, E: Excitation> FrictionSystem for MechanicalSystem<L, E> {
    fn contacts(&self) -> usize {
        self.contacts.len()
    }
    fn relative_velocity(&self, j: usize, y: &[f64]) -> f64 {
        self.u_dot(j, y)
    }
    fn relative_displacement(&self, j: usize, y: &[f64]) -> f64 {
        self.u(j, y)
    }
    fn friction_coefficient(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        self.contact_force(j, t, y) / self.contacts[j].normal_load
    }
    fn normal_load(&self, j: usize) -> f64 {
        self.contacts[j].normal_load
    }
    /// LuGre bristles `N σ0 z²/2`; Jenkins spring `λ²/(2 k_t)`; zero otherwise.
    fn contact_energy(&self, j: usize, y: &[f64]) -> f64 {
        let c = &self.contacts[j];
        match self.kinds[j] {
            Kind::Dynamic => c.normal_load * c.law.stored_energy(y[self.slot[j]]),
            Kind::Jenkins => {
                let lam = self.free_force(j, y);
                let kt = c.tangential_stiffness.unwrap_or(1.0);
                lam * lam / (2.0 * kt)
            }
            _ => 0.0,
        }
    }
    /// `λ u̇ − d/dt(stored energy)`: for a Jenkins contact zero in stick and
    /// `λ (u̇ − λ̇/k_t)` in slip (the slider's power).
    fn contact_dissipation(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        let c = &self.contacts[j];
        let v = self.u_dot(j, y);
        match self.kinds[j] {
            Kind::Smooth | Kind::Dynamic => {
                let z = if self.kinds[j] == Kind::Dynamic {
                    y[self.slot[j]]
                } else {
                    0.0
                };
                c.normal_load * c.law.dissipation_rate(&ContactState::sliding(v).with_z(z))
            }
            Kind::Holding => self.contact_force(j, t, y) * v,
            Kind::Jenkins => {
                let m = y[self.slot[j] + 1];
                if m.abs() != 1.0 {
                    return 0.0;
                }
                let lam = c.normal_load * c.law.slip_coefficient(v, m).0;
                lam * self.slider_velocity_at(j, t, y)
            }
        }
    }
    /// `½ q̇ᵀ M q̇ + ½ qᵀ K q`.
    fn mechanical_energy(&self, y: &[f64]) -> f64 {
        let mut e = 0.0;
        for i in 0..self.n {
            let (q, v) = (y[self.qi[i]], y[self.qi[i] + 1]);
            for (c, m) in self.m_rows.lane(i) {
                e += 0.5 * v * m * y[self.qi[c] + 1];
            }
            for (c, k) in self.k_rows.lane(i) {
                e += 0.5 * q * k * y[self.qi[c]];
            }
        }
        e
    }
    /// `fᵀ q̇ = (B F)ᵀ q̇`.
    fn input_power(&self, t: f64, y: &[f64]) -> f64 {
        let mut p = 0.0;
        for k in 0..self.bodies {
            let mut bq = 0.0;
            for (r, b) in self.b_cols.lane(k) {
                bq += b * y[self.qi[r] + 1];
            }
            if bq != 0.0 {
                p += self.excitation.force(t, k) * bq;
            }
        }
        p
    }
    /// `q̇ᵀ C q̇`.
    fn viscous_power(&self, y: &[f64]) -> f64 {
        let mut p = 0.0;
        for i in 0..self.n {
            let v = y[self.qi[i] + 1];
            for (c, d) in self.c_rows.lane(i) {
                p += v * d * y[self.qi[c] + 1];
            }
        }
        p
    }
    fn sticking(&self, j: usize, t: f64, y: &[f64]) -> Option<bool> {
        match self.kinds[j] {
            Kind::Holding => Some(y[self.slot[j]] == STICK && self.holding(j, t, y).1),
            Kind::Jenkins => Some(y[self.slot[j] + 1].abs() != 1.0),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_lanes_drop_zeros() {
        let a = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 2.0, 0.0, 0.0, 3.0]);
        let r = Sparse::of(&a, true);
        assert_eq!(r.lane(0).collect::<Vec<_>>(), vec![(0, 1.0), (2, 2.0)]);
        let c = Sparse::of(&a, false);
        assert_eq!(c.lane(2).collect::<Vec<_>>(), vec![(0, 2.0), (1, 3.0)]);
        assert_eq!(c.idx.len(), 3);
    }
}

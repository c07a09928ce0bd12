//! Matrix-free shooting: Newton–Krylov ([`shoot_krylov`], GMRES on
//! `(M − I) δ = −R`) and the leading Floquet multipliers by Arnoldi
//! ([`leading_multipliers`], [`arnoldi`]), with products `M v` from one
//! directional variational solve each ([`Tangent`]).
//!
//! **The product.** For the flow `φ(t₀ + T, t₀; y₀)` of `y' = F(t, y)`, the
//! monodromy applied to a direction `v` is `M v = w(t₀ + T)` of the tangent
//! system
//!
//! `y' = F(t, y)`, `w' = J(t, y) w`, `y(t₀) = y₀`, `w(t₀) = v`,
//!
//! (the variational equation of [`super::Variational`] for one column): one
//! integration of dimension `2n` per product instead of `n + n²` for the full
//! matrix, with `J w` through the structured (block-cyclic-tridiagonal)
//! Jacobian on chains, `O(N)`. The integrator's error control covers `w`.
//!
//! **Newton–Krylov** (Kelley, *Solving Nonlinear Equations with Newton's
//! Method*, SIAM 2003, ch. 3): the Newton step of the shooting residual
//! `R(y₀) = φ(y₀) − y₀` solves `(M − I) δ = −R` by restarted GMRES (Saad &
//! Schultz 1986; Saad, *Iterative Methods for Sparse Linear Systems*, 2003,
//! alg. 6.9, modified Gram–Schmidt and Givens rotations) only as far as the
//! relative residual `‖(M − I) δ + R‖₂ ≤ η_k ‖R‖₂` — an inexact Newton step
//! with a fixed `η` ([`KrylovOptions::linear_tolerance`], default `10⁻⁶`) or
//! the forcing term `η_k` of Eisenstat & Walker (choice 2, with Kelley's
//! safeguards, §3.2.3; [`ForcingTerm`], [`KrylovOptions::eisenstat_walker`]):
//! the early steps, far from the orbit, take one or two products instead of
//! solving to `10⁻⁶`. The step is then damped (`λ = 1, ½, …`): with a fixed
//! `η` as [`super::shoot`] does (until `‖R‖_∞` decreases by the Armijo
//! factor `1 − λ/4`), with Eisenstat–Walker until the inexact-Newton
//! sufficient decrease `‖R(y + λδ)‖₂ ≤ (1 − 10⁻⁴ λ (1 − η_k)) ‖R(y)‖₂`
//! (Eisenstat & Walker, *SIAM J. Optim.* 4, 1994). From a guess far from an
//! unstable orbit the two can end on different periodic orbits
//! (the 30-blade LuGre chain of `examples/periodic_cost.rs`: both
//! symmetry-broken, `examples/lugre_orbits.rs`). On a tuned cyclic chain the
//! discrete rotating wave of [`super::shoot_rotating_wave`] (shooting over
//! `T/N`) is a zero of the same residual; started there, Newton–Krylov took
//! one product (the residual) on the 6-blade ring of
//! `tests/periodic_symmetry.rs` and on that 30-blade chain. GMRES converges fast
//! when the multipliers cluster away from `1`: `M − I` then has its spectrum
//! near `−1`.
//!
//! The forcing period `T` is known (forced, non-autonomous systems): the
//! unknowns are the `n` entries of `y₀` and no phase condition is needed, as
//! opposed to the autonomous case of Lust & Roose (*SIAM J. Sci. Comput.* 19,
//! 1998) and Sánchez et al. (*J. Comput. Phys.* 201, 2004), which border `M − I`
//! with the period and a phase condition. Autonomous orbits are not handled.
//!
//! **Arnoldi** (Saad, *Numerical Methods for Large Eigenvalue Problems*, 2011,
//! alg. 6.1, with re-orthogonalisation): `M V_m = V_m H_m + h_{m+1,m} v_{m+1} e_mᵀ`;
//! the Ritz values `θ` (eigenvalues of the `m × m` Hessenberg `H_m`) of largest
//! modulus approximate the leading multipliers, and for a unit Ritz vector
//! `x = V_m s` the residual is `‖M x − θ x‖₂ = h_{m+1,m} |s_m|` (no extra
//! product). The iteration stops when the requested number of leading Ritz
//! pairs all have a residual below the tolerance (or the Krylov space is
//! invariant).
//!
//! **Stiff systems** (LuGre chains): [`super::Rodas4Variational`] is also an
//! integrator of [`Tangent`], so `shoot_krylov(&chain, &mut
//! Rodas4Variational::new(rodas), …)` integrates every direction `w` through
//! each RODAS4 step with the step's own factorisation `I/(hγ) − J` — the
//! directional derivative of the implicit step (its stage Jacobians and
//! coupling terms, order 4, and the columns' error test on `w`), not an
//! explicit integration held at the stability limit. A residual evaluation
//! (`w = 0`) costs one plain RODAS4 period. `tests/periodic_krylov.rs` checks
//! it on the 30-blade LuGre chain against the full-monodromy shooting.
//!
//! Smooth systems only (no mode guards). For products by another method,
//! [`arnoldi`] takes any closure `v ↦ M v`.

use std::cell::RefCell;
use std::fmt;

use nalgebra::{Complex, DMatrix};

use super::{
    damped_newton_step, eigenvector, inf_norm, Floquet, ShootingFailure, ShootingOptions, MAX_DIM,
};
use crate::error::{positive, Error, Result};
use crate::integrate::{solve, Integrator, Output, SolveOptions};
use crate::system::{BlockTridiagonal, OdeJacobian, OdeSystem};

/// Largest Krylov dimension (GMRES restart length, Arnoldi space) accepted.
pub const MAX_KRYLOV_DIM: usize = 500;

/// Largest number of stored Krylov basis entries, `(m + 1) n` (256 MB).
const MAX_BASIS_ENTRIES: usize = 1 << 25;

/// How [`Tangent`] forms `J(t, y) w`.
///
/// * `Jacobian`: the analytic Jacobian (structured on chains) times `w` — the
///   exact variational equation;
/// * `CentralDifference`: `J w ≈ (F(t, y + εw) − F(t, y − εw)) / (2ε)` with
///   `ε = u^{1/3} (1 + ‖y‖_∞) / ‖w‖_∞` (`u` the unit round-off): two
///   right-hand sides instead of a Jacobian, truncation and round-off error
///   `O(u^{2/3}) ≈ 4·10⁻¹¹` relative to `‖F‖` (for a smooth `F`). Cheaper
///   when assembling the Jacobian costs several right-hand sides (the chains:
///   the example `periodic_cost --krylov` measures both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TangentProduct {
    /// The analytic Jacobian (default).
    #[default]
    Jacobian,
    /// Central differences of the right-hand side along `w`.
    CentralDifference,
}

/// The state with one variational direction: `z = (y, w)`, `y' = F(t, y)`,
/// `w' = J(t, y) w` (dimension `2n`), for the products `M v` of the
/// matrix-free methods of this module.
pub struct Tangent<'a, S: ?Sized> {
    sys: &'a S,
    n: usize,
    blocks: RefCell<Option<BlockTridiagonal>>,
    jac: RefCell<DMatrix<f64>>,
    product: TangentProduct,
    /// Shifted states and right-hand sides of the central difference.
    shifted: RefCell<[Vec<f64>; 3]>,
}

impl<S: ?Sized> fmt::Debug for Tangent<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Tangent")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl<'a, S: OdeJacobian + ?Sized> Tangent<'a, S> {
    /// The tangent system of `sys`. Errors: `n = 0`, a hybrid system (mode
    /// guards), a system without block-tridiagonal Jacobian of dimension
    /// above [`MAX_DIM`] (its dense Jacobian would be too large).
    pub fn new(sys: &'a S) -> Result<Self> {
        let n = sys.dim();
        if n == 0 {
            return Err(Error::Unsupported {
                what: "matrix-free shooting of an empty system",
                reason: "the state dimension must be at least 1",
            });
        }
        if sys.guards() > 0 {
            return Err(Error::Unsupported {
                what: "matrix-free shooting of a hybrid system (mode guards)",
                reason: "the saltation matrices are applied by the full monodromy only: use periodic::shoot",
            });
        }
        let blocks =
            BlockTridiagonal::with_structure(sys.jacobian_structure()).filter(|b| b.dim() == n);
        if blocks.is_none() && n > MAX_DIM {
            return Err(Error::Unsupported {
                what: "matrix-free shooting of a system without block-tridiagonal Jacobian of this dimension",
                reason: "its dense Jacobian has n² entries: at most periodic::MAX_DIM (4096) states",
            });
        }
        let dense = if blocks.is_none() { n } else { 0 };
        Ok(Self {
            sys,
            n,
            blocks: RefCell::new(blocks),
            jac: RefCell::new(DMatrix::zeros(dense, dense)),
            product: TangentProduct::Jacobian,
            shifted: RefCell::new([vec![0.0; n], vec![0.0; n], vec![0.0; n]]),
        })
    }
    /// Sets how `J w` is formed (default [`TangentProduct::Jacobian`]).
    pub fn with_product(self, product: TangentProduct) -> Self {
        Self { product, ..self }
    }
}

impl<S: OdeJacobian + ?Sized> super::implicit::Augmented<S> for Tangent<'_, S> {
    fn base(&self) -> &S {
        self.sys
    }
    fn state_dim(&self) -> usize {
        self.n
    }
    fn column_count(&self) -> usize {
        1
    }
    fn parameter_fn(&self) -> Option<super::ParamFn<S>> {
        None
    }
}

impl<S: OdeJacobian + ?Sized> OdeSystem for Tangent<'_, S> {
    fn dim(&self) -> usize {
        2 * self.n
    }
    fn rhs(&self, t: f64, z: &[f64], dz: &mut [f64]) {
        let n = self.n;
        let (y, w) = z.split_at(n);
        let (dy, dw) = dz.split_at_mut(n);
        self.sys.rhs(t, y, dy);
        if w.iter().all(|&v| v == 0.0) {
            // the residual evaluations (w = 0 stays 0): no Jacobian
            dw.fill(0.0);
            return;
        }
        if self.product == TangentProduct::CentralDifference {
            let wn = inf_norm(w);
            let eps = f64::EPSILON.cbrt() * (1.0 + inf_norm(y)) / wn;
            let mut sh = self.shifted.borrow_mut();
            let [yp, fp, fm] = &mut *sh;
            for ((p, a), b) in yp.iter_mut().zip(y).zip(w) {
                *p = a + eps * b;
            }
            self.sys.rhs(t, yp, fp);
            for ((p, a), b) in yp.iter_mut().zip(y).zip(w) {
                *p = a - eps * b;
            }
            self.sys.rhs(t, yp, fm);
            let c = 0.5 / eps;
            for ((d, a), b) in dw.iter_mut().zip(fp.iter()).zip(fm.iter()) {
                *d = c * (a - b);
            }
            return;
        }
        if let Some(b) = self.blocks.borrow_mut().as_mut() {
            if self.sys.block_jacobian(t, y, b) && b.mul_vec(w, dw).is_ok() {
                return;
            }
        }
        let mut jac = self.jac.borrow_mut();
        if jac.nrows() != n {
            if n > MAX_DIM {
                // no dense fallback of this size: the integrator stops on the NaN
                dw.fill(f64::NAN);
                return;
            }
            *jac = DMatrix::zeros(n, n);
        }
        self.sys.jacobian(t, y, &mut jac);
        dw.fill(0.0);
        for (j, &wj) in w.iter().enumerate() {
            if wj != 0.0 {
                for (d, a) in dw.iter_mut().zip(jac.column(j).iter()) {
                    *d += a * wj;
                }
            }
        }
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.sys.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.sys.period()
    }
}

/// `(φ(y₀), M v)` over `[t0, t0 + span]` into `y_end`, `mv`.
#[allow(clippy::too_many_arguments)]
pub(super) fn tangent_flow<'v, S, I>(
    tan: &Tangent<'v, S>,
    integ: &mut I,
    t0: f64,
    span: f64,
    y0: &[f64],
    v: &[f64],
    y_end: &mut [f64],
    mv: &mut [f64],
) -> Result<()>
where
    S: OdeJacobian + ?Sized,
    I: Integrator<Tangent<'v, S>> + ?Sized,
{
    let n = tan.n;
    let mut z0 = Vec::with_capacity(2 * n);
    z0.extend_from_slice(y0);
    z0.extend_from_slice(v);
    let traj = solve(
        tan,
        integ,
        &z0,
        (t0, t0 + span),
        &SolveOptions::new(Output::Final),
    )?;
    let z = traj.last_state().ok_or(Error::NonFinite { t: t0 })?;
    if z.len() != 2 * n || z.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite { t: t0 + span });
    }
    y_end.copy_from_slice(&z[..n]);
    mv.copy_from_slice(&z[n..]);
    Ok(())
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(super) fn norm2(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

pub(super) fn check_basis(what: &'static str, m: usize, n: usize) -> Result<()> {
    let entries = (m as f64 + 1.0) * n as f64;
    if entries > MAX_BASIS_ENTRIES as f64 {
        return Err(Error::TooLarge {
            what,
            requested: entries,
            limit: MAX_BASIS_ENTRIES,
            setting: "a smaller Krylov dimension (restart / max_dim)",
        });
    }
    Ok(())
}

/// The forcing term `η_k` of the inexact Newton steps of [`shoot_krylov`]:
/// GMRES stops at `‖(M − I) δ + R_k‖₂ ≤ η_k ‖R_k‖₂`.
///
/// * `Fixed(η)`: the same `η` at every step;
/// * `EisenstatWalker`: choice 2 of Eisenstat & Walker (*SIAM J. Sci.
///   Comput.* 17, 1996) with the safeguards of Kelley (*Solving Nonlinear
///   Equations with Newton's Method*, SIAM 2003, §3.2.3, as in his `nsoli`):
///   `η₀ = η_max`,
///   `η_k^R = γ ‖R_k‖₂² / ‖R_{k−1}‖₂²`,
///   `η_k^B = min(η_max, η_k^R)` if `γ η_{k−1}² ≤ 0.1`, else
///   `min(η_max, max(η_k^R, γ η_{k−1}²))`, and
///   `η_k = min(η_max, max(η_k^B, ½ τ / ‖R_k‖_∞))` with `τ` the Newton
///   stopping threshold (`tol · max(1, ‖y‖_∞)`, see
///   [`ShootingOptions::tolerance`]): loose far from the orbit, tightening
///   as `‖R‖` falls (superlinear convergence), never tighter than the
///   stopping test needs (no over-solving of the last step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForcingTerm {
    /// The same relative GMRES tolerance `η` at every Newton step.
    Fixed(f64),
    /// Eisenstat–Walker choice 2 with Kelley's safeguards (see the enum docs).
    EisenstatWalker {
        /// `γ ∈ (0, 1]` (Kelley: 0.9).
        gamma: f64,
        /// `η_max ∈ (0, 1)` (Kelley: 0.9).
        eta_max: f64,
    },
}

impl ForcingTerm {
    /// `η_k` from `η_{k−1}`, `‖R_{k−1}‖₂`, `‖R_k‖₂` (`None` at `k = 0`),
    /// `‖R_k‖_∞` and the stopping threshold `τ`.
    fn next(&self, prev: Option<(f64, f64)>, r2: f64, rinf: f64, tau: f64) -> f64 {
        match *self {
            ForcingTerm::Fixed(eta) => eta,
            ForcingTerm::EisenstatWalker { gamma, eta_max } => {
                let Some((eta_prev, r2_prev)) = prev else {
                    return eta_max;
                };
                let ratio = if r2_prev > 0.0 { r2 / r2_prev } else { 1.0 };
                let eta_r = gamma * ratio * ratio;
                let safeguard = gamma * eta_prev * eta_prev;
                let eta_b = if safeguard <= 0.1 {
                    eta_max.min(eta_r)
                } else {
                    eta_max.min(eta_r.max(safeguard))
                };
                let floor = if rinf > 0.0 {
                    0.5 * tau / rinf
                } else {
                    eta_max
                };
                let eta = eta_max.min(eta_b.max(floor));
                // a NaN ratio cannot pass (the residuals are checked finite)
                if eta.is_finite() && eta > 0.0 {
                    eta
                } else {
                    eta_max
                }
            }
        }
    }
}

/// Options of [`shoot_krylov`] (the Newton options are a [`ShootingOptions`]).
///
/// ```
/// use stickslip::periodic::{ForcingTerm, KrylovOptions};
/// let o = KrylovOptions::new().restart(40)?.max_products(2000)?.linear_tolerance(1e-8)?;
/// assert_eq!(o.restart_length(), 40);
/// assert_eq!(o.forcing_term(), ForcingTerm::Fixed(1e-8));
/// let ew = KrylovOptions::new().eisenstat_walker(0.9, 0.5)?;
/// assert_eq!(ew.forcing_term(), ForcingTerm::EisenstatWalker { gamma: 0.9, eta_max: 0.5 });
/// assert!(KrylovOptions::new().restart(0).is_err());
/// assert!(KrylovOptions::new().linear_tolerance(1.5).is_err());
/// assert!(KrylovOptions::new().eisenstat_walker(0.9, 1.0).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct KrylovOptions {
    restart: usize,
    max_products: usize,
    forcing: ForcingTerm,
    product: TangentProduct,
}

impl Default for KrylovOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl KrylovOptions {
    /// GMRES(40), at most 1000 products `M v` per orbit, a fixed forcing
    /// term `η = 10⁻⁶` (Eisenstat–Walker: [`KrylovOptions::eisenstat_walker`]).
    pub fn new() -> Self {
        Self {
            restart: 40,
            max_products: 1000,
            forcing: ForcingTerm::Fixed(1e-6),
            product: TangentProduct::Jacobian,
        }
    }
    /// GMRES restart length `m` (`1 ≤ m ≤` [`MAX_KRYLOV_DIM`]).
    pub fn restart(self, m: usize) -> Result<Self> {
        if m == 0 || m > MAX_KRYLOV_DIM {
            return Err(Error::InvalidParameter {
                name: "restart",
                value: m as f64,
                reason:
                    "the GMRES restart length must be between 1 and periodic::MAX_KRYLOV_DIM (500)",
            });
        }
        Ok(Self { restart: m, ..self })
    }
    /// Most products `M v` (tangent solves) for the whole orbit (≥ 1).
    pub fn max_products(self, p: usize) -> Result<Self> {
        if p == 0 {
            return Err(Error::InvalidParameter {
                name: "max_products",
                value: 0.0,
                reason: "at least one product is needed",
            });
        }
        Ok(Self {
            max_products: p,
            ..self
        })
    }
    /// A fixed GMRES relative residual `η` at every Newton step
    /// ([`ForcingTerm::Fixed`]), `0 < η < 1`.
    pub fn linear_tolerance(self, eta: f64) -> Result<Self> {
        if !(eta > 0.0 && eta < 1.0) {
            return Err(Error::InvalidParameter {
                name: "linear_tolerance",
                value: eta,
                reason: "the GMRES tolerance must lie in (0, 1)",
            });
        }
        Ok(Self {
            forcing: ForcingTerm::Fixed(eta),
            ..self
        })
    }
    /// The Eisenstat–Walker forcing term ([`ForcingTerm::EisenstatWalker`]),
    /// `0 < γ ≤ 1`, `0 < η_max < 1`.
    pub fn eisenstat_walker(self, gamma: f64, eta_max: f64) -> Result<Self> {
        if !(gamma > 0.0 && gamma <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "gamma",
                value: gamma,
                reason: "the Eisenstat-Walker factor must lie in (0, 1]",
            });
        }
        if !(eta_max > 0.0 && eta_max < 1.0) {
            return Err(Error::InvalidParameter {
                name: "eta_max",
                value: eta_max,
                reason: "the largest forcing term must lie in (0, 1)",
            });
        }
        Ok(Self {
            forcing: ForcingTerm::EisenstatWalker { gamma, eta_max },
            ..self
        })
    }
    /// How the tangent solves form `J w` (default [`TangentProduct::Jacobian`]).
    pub fn product(self, product: TangentProduct) -> Self {
        Self { product, ..self }
    }
    /// The restart length.
    pub fn restart_length(&self) -> usize {
        self.restart
    }
    /// The forcing term.
    pub fn forcing_term(&self) -> ForcingTerm {
        self.forcing
    }
}

/// A periodic orbit found by [`shoot_krylov`] (no monodromy matrix: its
/// leading multipliers come from [`leading_multipliers`]).
#[derive(Debug, Clone, PartialEq)]
pub struct KrylovOrbit {
    /// The state at `t0` on the orbit.
    pub y0: Vec<f64>,
    /// Phase of `y0`.
    pub t0: f64,
    /// Length `kT` of the orbit.
    pub period: f64,
    /// Number of forcing periods `k`.
    pub k: usize,
    /// Newton iterations taken.
    pub iterations: usize,
    /// `‖R‖_∞` at every iterate, the last one converged.
    pub history: Vec<f64>,
    /// GMRES iterations (products) of every Newton step.
    pub linear_iterations: Vec<usize>,
    /// The forcing term `η_k` (relative GMRES tolerance) of every Newton step.
    pub forcing_terms: Vec<f64>,
    /// Products `M v` (tangent solves) in total, the residual evaluations included.
    pub products: usize,
}

/// `v ↦ A v` into the second argument.
type Product<'f> = dyn FnMut(&[f64], &mut [f64]) -> Result<()> + 'f;

/// A Ritz value, its residual estimate and its eigenvector of `H_m`.
type RitzPair = (Complex<f64>, f64, Vec<Complex<f64>>);

/// Restarted GMRES on `A x = b` from `x = 0`, `A x` by `apply` (counted in
/// `used`, stopped at `budget`). Returns the GMRES iterations and whether
/// `‖b − A x‖ ≤ tol ‖b‖` was reached.
fn gmres(
    apply: &mut Product<'_>,
    b: &[f64],
    x: &mut [f64],
    restart: usize,
    tol: f64,
    used: &mut usize,
    budget: usize,
) -> Result<(usize, bool)> {
    let n = b.len();
    x.fill(0.0);
    let beta0 = norm2(b);
    if beta0 == 0.0 {
        return Ok((0, true));
    }
    let m = restart.min(n).max(1);
    check_basis("GMRES basis", m, n)?;
    let mut basis = vec![0.0; (m + 1) * n];
    let mut h = DMatrix::<f64>::zeros(m + 1, m);
    let (mut cs, mut sn, mut g) = (vec![0.0; m], vec![0.0; m], vec![0.0; m + 1]);
    let mut r = b.to_vec();
    let mut w = vec![0.0; n];
    let mut iterations = 0;
    let mut beta = beta0;
    loop {
        basis[..n]
            .iter_mut()
            .zip(&r)
            .for_each(|(v, r)| *v = r / beta);
        g.fill(0.0);
        g[0] = beta;
        h.fill(0.0);
        let mut k = 0;
        let mut done = false;
        while k < m {
            if *used >= budget {
                break;
            }
            let (head, tail) = basis.split_at_mut((k + 1) * n);
            apply(&head[k * n..], &mut w)?;
            *used += 1;
            iterations += 1;
            // modified Gram–Schmidt, twice (re-orthogonalisation)
            for _ in 0..2 {
                for i in 0..=k {
                    let vi = &head[i * n..(i + 1) * n];
                    let c = dot(&w, vi);
                    h[(i, k)] += c;
                    w.iter_mut().zip(vi).for_each(|(w, v)| *w -= c * v);
                }
            }
            let hn = norm2(&w);
            h[(k + 1, k)] = hn;
            if hn > 0.0 {
                tail[..n].iter_mut().zip(&w).for_each(|(v, w)| *v = w / hn);
            }
            // previous rotations, then a new one zeroing h[k+1, k]
            for i in 0..k {
                let (a, c) = (h[(i, k)], h[(i + 1, k)]);
                h[(i, k)] = cs[i] * a + sn[i] * c;
                h[(i + 1, k)] = -sn[i] * a + cs[i] * c;
            }
            let (a, c) = (h[(k, k)], h[(k + 1, k)]);
            let d = a.hypot(c);
            if d == 0.0 || !d.is_finite() {
                return Err(Error::SingularJacobian {
                    what: "GMRES on M − I (a zero or non-finite Hessenberg column)",
                    parameter: f64::NAN,
                });
            }
            cs[k] = a / d;
            sn[k] = c / d;
            h[(k, k)] = d;
            h[(k + 1, k)] = 0.0;
            g[k + 1] = -sn[k] * g[k];
            g[k] *= cs[k];
            k += 1;
            if g[k].abs() <= tol * beta0 || hn <= f64::EPSILON * d {
                done = true;
                break;
            }
        }
        // x += V_k y, H_k y = g (upper triangular after the rotations)
        let mut y = vec![0.0; k];
        for i in (0..k).rev() {
            let s: f64 = (i + 1..k).map(|j| h[(i, j)] * y[j]).sum();
            y[i] = (g[i] - s) / h[(i, i)];
        }
        for (i, yi) in y.iter().enumerate() {
            x.iter_mut()
                .zip(&basis[i * n..(i + 1) * n])
                .for_each(|(x, v)| *x += yi * v);
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { t: f64::NAN });
        }
        if done {
            return Ok((iterations, true));
        }
        if *used >= budget || k == 0 {
            return Ok((iterations, false));
        }
        // restart from the true residual
        apply(x, &mut w)?;
        *used += 1;
        r.iter_mut()
            .zip(b.iter().zip(&w))
            .for_each(|(r, (b, w))| *r = b - w);
        beta = norm2(&r);
        if beta <= tol * beta0 {
            return Ok((iterations, true));
        }
    }
}

/// Sufficient-decrease constant `t` of the inexact Newton line search
/// (Eisenstat & Walker, *SIAM J. Optim.* 4, 1994: `t = 10⁻⁴`).
const DECREASE: f64 = 1e-4;

/// The damped inexact Newton step: trials `trial(λ)`, `λ = 1, ½, …` (at most
/// 30 halvings), the first with `‖R(y + λδ)‖₂ ≤ (1 − t λ (1 − η)) ‖R(y)‖₂`
/// (Eisenstat & Walker 1994, alg. INB with backtracking; `‖R + (M − I) δ‖₂ ≤
/// η ‖R‖₂` guarantees that a small enough `λ` passes). The 2-norm is the one
/// GMRES minimises: an `η` near 1 reduces `‖R‖₂` but not necessarily `‖R‖_∞`.
/// Returns the accepted state and residual, or the last error.
fn inexact_newton_step(
    r2: f64,
    eta: f64,
    mut trial: impl FnMut(f64) -> Vec<f64>,
    mut eval: impl FnMut(&[f64]) -> Result<Vec<f64>>,
) -> std::result::Result<(Vec<f64>, Vec<f64>), Option<Error>> {
    let mut lambda = 1.0;
    let mut last_err = None;
    for _ in 0..30 {
        let y_try = trial(lambda);
        match eval(&y_try) {
            Ok(r_try) => {
                let r2_try = norm2(&r_try);
                if r2_try.is_finite() && r2_try <= (1.0 - DECREASE * lambda * (1.0 - eta)) * r2 {
                    return Ok((y_try, r_try));
                }
            }
            Err(e) => last_err = Some(e),
        }
        lambda *= 0.5;
    }
    Err(last_err)
}

/// Finds a period-`k` orbit of `sys` near `guess` by matrix-free
/// Newton–Krylov shooting (see the [module docs](self)): every product
/// `M v` is one tangent solve of dimension `2n` ([`Tangent`]) by `integrator`,
/// the residual `R(y₀)` one more (with `v = 0`).
///
/// For large chains, where the `n` columns of the full monodromy
/// ([`super::shoot`]) cost `n` times the state: the Newton steps need as many
/// products as GMRES iterations, a few tens when the multipliers stay away
/// from 1.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Dopri5, Tolerances};
/// use stickslip::periodic::{shoot_krylov, KrylovOptions, ShootingOptions};
/// use stickslip::system::{OdeJacobian, OdeSystem};
///
/// /// x'' + 0.2 x' + x = cos t: the steady response is x = 5 sin t
/// struct Linear;
/// impl OdeSystem for Linear {
///     fn dim(&self) -> usize { 2 }
///     fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[1]; dy[1] = t.cos() - 0.2 * y[1] - y[0]; }
///     fn period(&self) -> Option<f64> { Some(2.0 * std::f64::consts::PI) }
/// }
/// impl OdeJacobian for Linear {
///     fn jacobian(&self, _t: f64, _y: &[f64], j: &mut DMatrix<f64>) {
///         j.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
///     }
/// }
/// let mut dopri = Dopri5::new(Tolerances::new(1e-11, 1e-13)?);
/// let orbit = shoot_krylov(&Linear, &mut dopri, &[0.0, 0.0], &ShootingOptions::new(), &KrylovOptions::new())?;
/// assert!(orbit.y0[0].abs() < 1e-8 && (orbit.y0[1] - 5.0).abs() < 1e-8);
/// # Ok::<(), stickslip::Error>(())
/// ```
///
/// Errors ([`ShootingFailure`] with the residual history): no period, wrong
/// length, a hybrid system, the product budget
/// ([`KrylovOptions::max_products`]) or the Newton iterations exhausted
/// ([`Error::NoConvergence`]), no decrease along the Newton direction, a
/// failed integration.
pub fn shoot_krylov<S, I>(
    sys: &S,
    integrator: &mut I,
    guess: &[f64],
    opts: &ShootingOptions,
    krylov: &KrylovOptions,
) -> Result<KrylovOrbit, ShootingFailure>
where
    S: OdeJacobian + ?Sized,
    I: for<'a> Integrator<Tangent<'a, S>> + ?Sized,
{
    let mut history = Vec::new();
    let mut y = guess.to_vec();
    let fail = |error, history: Vec<f64>, last: Vec<f64>| ShootingFailure {
        error,
        history,
        last,
    };
    let span = match opts.shooting_span(sys, &y) {
        Ok(t) => t,
        Err(e) => return Err(fail(e, history, y)),
    };
    let n = sys.dim();
    let tan = match Tangent::new(sys) {
        Ok(t) => t.with_product(krylov.product),
        Err(e) => return Err(fail(e, history, y)),
    };
    let t0 = opts.t0;
    let zero = vec![0.0; n];
    let (mut y_end, mut scratch) = (vec![0.0; n], vec![0.0; n]);
    let mut products = 0usize;
    // R(y) = φ(y) − y
    macro_rules! residual {
        ($y:expr) => {{
            products += 1;
            tangent_flow(
                &tan,
                integrator,
                t0,
                span,
                $y,
                &zero,
                &mut y_end,
                &mut scratch,
            )
            .map(|()| {
                y_end
                    .iter()
                    .zip($y)
                    .map(|(a, b)| a - b)
                    .collect::<Vec<f64>>()
            })
        }};
    }
    let mut r = match residual!(&y) {
        Ok(r) => r,
        Err(e) => return Err(fail(e, history, y)),
    };
    let mut rn = inf_norm(&r);
    history.push(rn);
    let mut linear_iterations = Vec::new();
    let mut forcing_terms = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut delta = vec![0.0; n];
    for it in 0..=opts.max_iterations {
        let tau = opts.tol * inf_norm(&y).max(1.0);
        if rn <= tau {
            return Ok(KrylovOrbit {
                y0: y,
                t0,
                period: span,
                k: opts.k,
                iterations: it,
                history,
                linear_iterations,
                forcing_terms,
                products,
            });
        }
        if it == opts.max_iterations || products >= krylov.max_products {
            break;
        }
        let b: Vec<f64> = r.iter().map(|v| -v).collect();
        let r2 = norm2(&r);
        let eta = krylov.forcing.next(prev, r2, rn, tau);
        prev = Some((eta, r2));
        forcing_terms.push(eta);
        let (mut ye, mut mv) = (vec![0.0; n], vec![0.0; n]);
        let yc = y.clone();
        let mut apply = |v: &[f64], out: &mut [f64]| -> Result<()> {
            tangent_flow(&tan, integrator, t0, span, &yc, v, &mut ye, &mut mv)?;
            out.iter_mut()
                .zip(mv.iter().zip(v))
                .for_each(|(o, (m, v))| *o = m - v);
            Ok(())
        };
        let solved = gmres(
            &mut apply,
            &b,
            &mut delta,
            krylov.restart,
            eta,
            &mut products,
            krylov.max_products,
        );
        match solved {
            Ok((iters, _)) => linear_iterations.push(iters),
            Err(e) => return Err(fail(e, history, y)),
        }
        // damping: halve λ until the residual decreases (a fixed η: the
        // Armijo test of `shoot` in ‖·‖_∞; Eisenstat–Walker: the
        // inexact-Newton sufficient decrease in ‖·‖₂)
        let trial = |lambda: f64| -> Vec<f64> {
            y.iter().zip(&delta).map(|(a, d)| a + lambda * d).collect()
        };
        let step = match krylov.forcing {
            ForcingTerm::Fixed(_) => {
                damped_newton_step(rn, trial, |y_try| residual!(y_try).map(|r| (r, ())))
                    .map(|(y1, r1, (), _)| (y1, r1))
            }
            ForcingTerm::EisenstatWalker { .. } => {
                inexact_newton_step(r2, eta, trial, |y_try| residual!(y_try))
            }
        };
        match step {
            Ok((y1, r1)) => {
                y = y1;
                rn = inf_norm(&r1);
                r = r1;
                history.push(rn);
            }
            Err(last_err) => {
                let error = last_err.unwrap_or(Error::NoConvergence {
                    what: "Newton-Krylov shooting (damped Newton step found no decrease)",
                    iterations: it + 1,
                    residual: rn,
                });
                return Err(fail(error, history, y));
            }
        }
    }
    Err(fail(
        Error::NoConvergence {
            what: "Newton-Krylov shooting (iterations or product budget exhausted)",
            iterations: history.len().saturating_sub(1),
            residual: rn,
        },
        history,
        y,
    ))
}

/// Options of [`leading_multipliers`] and [`arnoldi`].
///
/// ```
/// use stickslip::periodic::ArnoldiOptions;
/// let o = ArnoldiOptions::new().count(4)?.max_dim(60)?.tolerance(1e-10)?;
/// assert_eq!(o.wanted(), 4);
/// assert!(ArnoldiOptions::new().count(0).is_err());
/// assert!(ArnoldiOptions::new().count(8)?.max_dim(4).is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ArnoldiOptions {
    count: usize,
    max_dim: usize,
    tol: f64,
    product: TangentProduct,
}

impl Default for ArnoldiOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl ArnoldiOptions {
    /// The 6 leading multipliers, a Krylov space of at most 80, Ritz
    /// residuals `‖M x − θ x‖₂ ≤ 10⁻⁹` (unit `x`).
    pub fn new() -> Self {
        Self {
            count: 6,
            max_dim: 80,
            tol: 1e-9,
            product: TangentProduct::Jacobian,
        }
    }
    /// How many leading multipliers (largest modulus) must converge (≥ 1, ≤ the Krylov dimension).
    pub fn count(self, count: usize) -> Result<Self> {
        if count == 0 || count > self.max_dim {
            return Err(Error::InvalidParameter {
                name: "count",
                value: count as f64,
                reason: "between 1 and the Krylov dimension max_dim",
            });
        }
        Ok(Self { count, ..self })
    }
    /// Largest Krylov dimension (products), `count ≤ m ≤` [`MAX_KRYLOV_DIM`].
    pub fn max_dim(self, m: usize) -> Result<Self> {
        if m < self.count || m > MAX_KRYLOV_DIM {
            return Err(Error::InvalidParameter {
                name: "max_dim",
                value: m as f64,
                reason: "between count and periodic::MAX_KRYLOV_DIM (500)",
            });
        }
        Ok(Self { max_dim: m, ..self })
    }
    /// Residual tolerance of the Ritz pairs (> 0).
    pub fn tolerance(self, tol: f64) -> Result<Self> {
        positive("tol", tol)?;
        Ok(Self { tol, ..self })
    }
    /// How the tangent solves of [`leading_multipliers`] form `J w` (default
    /// [`TangentProduct::Jacobian`]; [`arnoldi`] ignores it).
    pub fn product(self, product: TangentProduct) -> Self {
        Self { product, ..self }
    }
    /// The number of multipliers asked for.
    pub fn wanted(&self) -> usize {
        self.count
    }
}

/// Leading Floquet multipliers from an Arnoldi iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct LeadingMultipliers {
    /// Ritz values of largest modulus, largest first (`count` of them, fewer
    /// when the Krylov space became invariant first).
    pub multipliers: Vec<Complex<f64>>,
    /// Their residuals `‖M x − θ x‖₂` (unit Ritz vectors).
    pub residuals: Vec<f64>,
    /// The Ritz vectors `x` (unit 2-norm, length `n`), e.g. for [`super::wavenumber`].
    pub vectors: Vec<Vec<Complex<f64>>>,
    /// Krylov dimension reached (= products `M v`).
    pub krylov_dim: usize,
}

/// Ritz pairs of `h` (`m × m` leading block of the Arnoldi Hessenberg) with
/// their residual estimates `h_{m+1,m} |s_m|`.
fn ritz(h: &DMatrix<f64>, m: usize, count: usize) -> Result<Vec<RitzPair>> {
    let hm = h.view((0, 0), (m, m)).into_owned();
    let beta = h[(m, m - 1)];
    let f = Floquet::from_monodromy(&hm)?;
    f.multipliers
        .iter()
        .take(count)
        .map(|&theta| {
            let s = eigenvector(&hm, theta)?;
            Ok((theta, beta.abs() * s[m - 1].norm(), s))
        })
        .collect()
}

/// The leading eigenvalues of the `n × n` operator `v ↦ M v` given by
/// `apply` (see the [module docs](self)), from a fixed pseudo-random start.
///
/// Errors: `n = 0`, a product that fails or is non-finite, no convergence
/// within [`ArnoldiOptions::max_dim`] products ([`Error::NoConvergence`],
/// with the largest residual).
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::periodic::{arnoldi, ArnoldiOptions};
/// // diag(0.9, −0.5, 0.1, 0.01): the two leading eigenvalues 0.9 and −0.5
/// let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![0.9, -0.5, 0.1, 0.01]));
/// let r = arnoldi(4, |v, out| { out.copy_from_slice((&a * nalgebra::DVector::from_column_slice(v)).as_slice()); Ok(()) },
///                 &ArnoldiOptions::new().count(2)?)?;
/// assert!((r.multipliers[0].re - 0.9).abs() < 1e-12 && (r.multipliers[1].re + 0.5).abs() < 1e-12);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub fn arnoldi<F>(n: usize, mut apply: F, opts: &ArnoldiOptions) -> Result<LeadingMultipliers>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<()>,
{
    if n == 0 {
        return Err(Error::DimensionMismatch {
            what: "Arnoldi operator dimension",
            expected: 1,
            found: 0,
        });
    }
    let mmax = opts.max_dim.min(n);
    check_basis("Arnoldi basis", mmax, n)?;
    let mut basis = vec![0.0; (mmax + 1) * n];
    // fixed pseudo-random start (xorshift64*), so that runs repeat
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for v in basis[..n].iter_mut() {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        *v = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
    }
    let s = norm2(&basis[..n]);
    basis[..n].iter_mut().for_each(|v| *v /= s);
    let mut h = DMatrix::<f64>::zeros(mmax + 1, mmax);
    let mut w = vec![0.0; n];
    let mut worst = f64::INFINITY;
    for k in 0..mmax {
        let (head, tail) = basis.split_at_mut((k + 1) * n);
        apply(&head[k * n..], &mut w)?;
        if w.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { t: f64::NAN });
        }
        let wn0 = norm2(&w);
        for _ in 0..2 {
            for i in 0..=k {
                let vi = &head[i * n..(i + 1) * n];
                let c = dot(&w, vi);
                h[(i, k)] += c;
                w.iter_mut().zip(vi).for_each(|(w, v)| *w -= c * v);
            }
        }
        let hn = norm2(&w);
        let invariant = hn <= 1e-14 * wn0.max(f64::MIN_POSITIVE) || k + 1 == n;
        h[(k + 1, k)] = if invariant { 0.0 } else { hn };
        if !invariant {
            tail[..n].iter_mut().zip(&w).for_each(|(v, w)| *v = w / hn);
        }
        let m = k + 1;
        if m < opts.count.min(n) && !invariant {
            continue;
        }
        let pairs = ritz(&h, m, opts.count)?;
        worst = pairs.iter().fold(0.0f64, |a, p| a.max(p.1));
        if invariant || worst <= opts.tol {
            let mut out = LeadingMultipliers {
                multipliers: Vec::with_capacity(pairs.len()),
                residuals: Vec::with_capacity(pairs.len()),
                vectors: Vec::with_capacity(pairs.len()),
                krylov_dim: m,
            };
            for (theta, res, s) in pairs {
                let mut x = vec![Complex::new(0.0, 0.0); n];
                for (j, sj) in s.iter().enumerate() {
                    for (xi, vi) in x.iter_mut().zip(&basis[j * n..(j + 1) * n]) {
                        *xi += sj * vi;
                    }
                }
                let xn = x.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
                if xn > 0.0 {
                    x.iter_mut().for_each(|c| *c /= xn);
                }
                out.multipliers.push(theta);
                out.residuals.push(if invariant { 0.0 } else { res });
                out.vectors.push(x);
            }
            return Ok(out);
        }
    }
    Err(Error::NoConvergence {
        what: "Arnoldi iteration for the leading Floquet multipliers",
        iterations: mmax,
        residual: worst,
    })
}

/// The leading Floquet multipliers of the orbit through `y0` at `t0` of
/// length `span`, by [`arnoldi`] on `M v` from tangent solves ([`Tangent`])
/// with `integrator`: `krylov_dim` solves of dimension `2n` instead of the
/// `n` columns of the full monodromy.
///
/// Errors: wrong length of `y0`, `span ≤ 0`, a hybrid system, a failed
/// integration, no convergence (see [`arnoldi`]).
pub fn leading_multipliers<S, I>(
    sys: &S,
    integrator: &mut I,
    t0: f64,
    y0: &[f64],
    span: f64,
    opts: &ArnoldiOptions,
) -> Result<LeadingMultipliers>
where
    S: OdeJacobian + ?Sized,
    I: for<'a> Integrator<Tangent<'a, S>> + ?Sized,
{
    let n = sys.dim();
    if y0.len() != n {
        return Err(Error::DimensionMismatch {
            what: "initial state",
            expected: n,
            found: y0.len(),
        });
    }
    positive("span", span)?;
    crate::error::finite("t0", t0)?;
    let tan = Tangent::new(sys)?.with_product(opts.product);
    let mut y_end = vec![0.0; n];
    arnoldi(
        n,
        |v, out| tangent_flow(&tan, integrator, t0, span, y0, v, &mut y_end, out),
        opts,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// GMRES solves a non-symmetric 3×3 system exactly in 3 iterations.
    #[test]
    fn gmres_small_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, -1.0, 3.0, 2.0, 0.5, 0.0, 2.0]);
        let xs = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let b = &a * &xs;
        let mut x = vec![0.0; 3];
        let mut used = 0;
        let mut apply = |v: &[f64], out: &mut [f64]| -> Result<()> {
            out.copy_from_slice((&a * DVector::from_column_slice(v)).as_slice());
            Ok(())
        };
        let (it, ok) = gmres(&mut apply, b.as_slice(), &mut x, 10, 1e-12, &mut used, 100).unwrap();
        assert!(ok && it <= 3, "{it} {ok}");
        for (x, e) in x.iter().zip(xs.iter()) {
            assert!((x - e).abs() < 1e-12, "{x} vs {e}");
        }
        // with restart 1 it still converges (a positive definite symmetric part)
        let mut used = 0;
        let (_, ok) = gmres(&mut apply, b.as_slice(), &mut x, 1, 1e-10, &mut used, 500).unwrap();
        assert!(ok);
        for (x, e) in x.iter().zip(xs.iter()) {
            assert!((x - e).abs() < 1e-9, "{x} vs {e}");
        }
    }
}

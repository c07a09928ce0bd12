//! Newton–Picard shooting ([`shoot_newton_picard`]): Newton on the small
//! dominant invariant subspace of the monodromy, Picard (fixed-point)
//! iteration on its complement, with the basis of that subspace kept up to
//! date by subspace iteration on the products `M v` that every Newton step
//! needs anyway (Lust, Roose, Spence & Champneys, "An adaptive Newton–Picard
//! algorithm with subspace iteration for computing periodic solutions",
//! *SIAM J. Sci. Comput.* 19 (1998) 1188–1209, §2–§4).
//!
//! **Splitting.** Let `V` (`n × p`, orthonormal columns) span an
//! approximation of the invariant subspace `U` of the monodromy `M` that
//! belongs to the multipliers with `|μ| > ρ` ([`NewtonPicardOptions::threshold`],
//! default `ρ = 0.5`), `P = V Vᵀ` and `Q = I − P`. The Newton correction of
//! the shooting residual `R(y₀) = φ(y₀) − y₀`, `(M − I) δ = −R`, is written
//! `δ = V δ_p + δ_q` (`δ_q = Q δ`). With `Q M V ≈ 0` (invariance) the two
//! projections of the Newton equation decouple into
//!
//! * `δ_q = Q M δ_q + Q R` on the complement, solved by one Picard step from
//!   `δ_q = 0`: `δ_q = Q R` (Lust et al. 1998, eq. (2.9) with one Picard
//!   iteration); the complement then converges linearly at the rate of its
//!   largest multiplier, below `ρ`;
//! * `(Vᵀ M V − I) δ_p = −Vᵀ R − Vᵀ M δ_q` on the subspace (eq. (2.8)): a
//!   `p × p` Newton system with `S = Vᵀ M V` from the products `W = M V`.
//!
//! **Products per Newton step: `p + 1`.** Every tangent solve ([`Tangent`])
//! returns the flow `φ(y₀)` with the product `M v`, so the residual costs
//! nothing extra: the first basis product at a trial point (`M v₁`) gives
//! `R(y₀ + λδ)` for the line search and is kept when the trial is accepted;
//! the other `p − 1` columns of `W`, and `M δ_q`, complete the step.
//!
//! **Subspace iteration with recycling** (§3): the products `W = M V` of a
//! step are re-orthonormalised (modified Gram–Schmidt) into the next step's
//! basis, one step of subspace iteration per Newton step at no extra cost;
//! the Ritz values `θ` (eigenvalues of `S = Vᵀ M V`, the Rayleigh–Ritz
//! projection) approximate the dominant multipliers.
//!
//! **Adapting `p`** (§3.3): the basis is enlarged when (a) more than
//! `p − e` Ritz values lie outside the circle `|θ| = ρ`, with `e`
//! extra vectors ([`NewtonPicardOptions::extra_vectors`], default 2) kept for
//! the convergence of the subspace iteration; or (b) the Picard part
//! does not contract: the ratio `‖Q M δ_q‖₂ / ‖δ_q‖₂` (a power-iteration
//! estimate of the largest multiplier of `Q M Q`, from the product `M δ_q`
//! the step computes anyway) exceeds `ρ`, so a multiplier has crossed `ρ`
//! outside the basis; the new direction is `Q M δ_q`, normalised. A
//! multiplier that grows past `ρ` during the iteration (the orbit's stability
//! changes between guess and solution) therefore enters the basis.
//!
//! **Damping**: `y₀ ← y₀ + λ δ`, `λ = 1, ½, …, 2⁻⁷` until `‖R‖₂`
//! decreases by the factor `1 − 10⁻⁴ λ` (the Picard part may decrease `‖R‖`
//! by no more than the factor `ρ` per step, so the Armijo factor `1 − λ/4`
//! of [`super::shoot`] would reject sound steps). When no `λ` passes, a
//! direction the basis misses is taken to be the cause: the basis is
//! enlarged (by `Q M δ_q`, else a pseudo-random vector) and the step is
//! taken again from the same iterate (its residual is repeated in the
//! history); with the basis at its limit, the iteration stops with an error.
//!
//! **Multipliers.** At the converged orbit the basis `V` is extended to the
//! block Krylov space `span{V, M V, M² V, …}` (one block of products per
//! sweep: the products of the last block, made orthonormal; Saad, *Numerical
//! Methods for Large Eigenvalue Problems*, 2011, §6.7, block Arnoldi), and the
//! Rayleigh–Ritz pairs `θ, x = K s` of `Kᵀ M K` are formed with the exact
//! residuals `‖M K s − θ K s‖₂` (all products `M K` are kept), until every
//! pair with `|θ| > ρ` has a residual `≤`
//! [`NewtonPicardOptions::ritz_tolerance`]: these are the dominant Floquet
//! multipliers. Plain subspace iteration would converge at the rate
//! `|μ_{p+1}/μ_i|` per sweep of `p` products; the block Krylov space, from
//! the same products, converges much faster (6-blade LuGre chain:
//! `tests/periodic_newton_picard.rs`).
//!
//! The forcing period is known (non-autonomous, forced systems): no phase
//! condition, unlike the autonomous case of Lust et al. Smooth systems only
//! (no mode guards), as [`super::shoot_krylov`].

use nalgebra::{Complex, DMatrix, DVector};

use super::krylov::{check_basis, dot, norm2, tangent_flow};
use super::{eigenvector, inf_norm, Floquet, ShootingFailure, ShootingOptions, Tangent};
use super::{TangentProduct, MAX_KRYLOV_DIM};
use crate::error::{Error, Result};
use crate::integrate::Integrator;
use crate::system::OdeJacobian;

/// Options of [`shoot_newton_picard`] (the Newton options are a [`ShootingOptions`]).
///
/// ```
/// use stickslip::periodic::NewtonPicardOptions;
/// let o = NewtonPicardOptions::new().threshold(0.3)?.initial_basis(4)?.max_basis(40)?;
/// assert_eq!(o.basis_limit(), 40);
/// assert!(NewtonPicardOptions::new().threshold(1.0).is_err());
/// assert!(NewtonPicardOptions::new().max_basis(0).is_err());
/// assert!(NewtonPicardOptions::new().initial_basis(100).is_err()); // above max_basis (60)
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonPicardOptions {
    rho: f64,
    initial: usize,
    max_basis: usize,
    extra: usize,
    max_products: usize,
    ritz_tol: f64,
    max_space: usize,
    product: TangentProduct,
}

impl Default for NewtonPicardOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl NewtonPicardOptions {
    /// `ρ = 0.5`, an initial basis of 2 vectors, at most 60, 2 extra
    /// vectors, at most 2000 products, Ritz residuals `≤ 10⁻⁹`, a Ritz
    /// space of at most 120 vectors at the converged orbit.
    pub fn new() -> Self {
        Self {
            rho: 0.5,
            initial: 2,
            max_basis: 60,
            extra: 2,
            max_products: 2000,
            ritz_tol: 1e-9,
            max_space: 120,
            product: TangentProduct::Jacobian,
        }
    }
    /// The radius `ρ ∈ (0, 1)`: multipliers with `|μ| > ρ` are handled by
    /// Newton, the rest by Picard (which then converges at a rate `≤ ρ`).
    pub fn threshold(self, rho: f64) -> Result<Self> {
        if !(rho > 0.0 && rho < 1.0) {
            return Err(Error::InvalidParameter {
                name: "rho",
                value: rho,
                reason: "the Newton-Picard threshold must lie in (0, 1)",
            });
        }
        Ok(Self { rho, ..self })
    }
    /// The basis size at the start (`0 ≤ p₀ ≤` [`Self::max_basis`]); `0`
    /// starts as a pure Picard iteration.
    pub fn initial_basis(self, p0: usize) -> Result<Self> {
        if p0 > self.max_basis {
            return Err(Error::InvalidParameter {
                name: "initial_basis",
                value: p0 as f64,
                reason: "at most max_basis",
            });
        }
        Ok(Self {
            initial: p0,
            ..self
        })
    }
    /// Largest basis size (`1 ≤ p ≤` [`MAX_KRYLOV_DIM`], and `≥` the initial size).
    pub fn max_basis(self, p: usize) -> Result<Self> {
        if p == 0 || p > MAX_KRYLOV_DIM || p < self.initial {
            return Err(Error::InvalidParameter {
                name: "max_basis",
                value: p as f64,
                reason: "between max(1, initial_basis) and periodic::MAX_KRYLOV_DIM (500)",
            });
        }
        Ok(Self {
            max_basis: p,
            ..self
        })
    }
    /// Basis vectors kept beyond the Ritz values outside `ρ` (≤ 10).
    pub fn extra_vectors(self, e: usize) -> Result<Self> {
        if e > 10 {
            return Err(Error::InvalidParameter {
                name: "extra_vectors",
                value: e as f64,
                reason: "at most 10",
            });
        }
        Ok(Self { extra: e, ..self })
    }
    /// Most products `M v` (tangent solves) for the orbit and its multipliers (≥ 1).
    pub fn max_products(self, k: usize) -> Result<Self> {
        if k == 0 {
            return Err(Error::InvalidParameter {
                name: "max_products",
                value: 0.0,
                reason: "at least one product is needed",
            });
        }
        Ok(Self {
            max_products: k,
            ..self
        })
    }
    /// Residual tolerance `‖M x − θ x‖₂` of the Ritz pairs with `|θ| > ρ` (> 0).
    pub fn ritz_tolerance(self, tol: f64) -> Result<Self> {
        crate::error::positive("ritz_tol", tol)?;
        Ok(Self {
            ritz_tol: tol,
            ..self
        })
    }
    /// Largest dimension of the block Krylov space of the Rayleigh–Ritz
    /// refinement at the converged orbit (`1 ≤ m ≤` [`MAX_KRYLOV_DIM`]).
    pub fn ritz_space(self, m: usize) -> Result<Self> {
        if m == 0 || m > MAX_KRYLOV_DIM {
            return Err(Error::InvalidParameter {
                name: "ritz_space",
                value: m as f64,
                reason: "between 1 and periodic::MAX_KRYLOV_DIM (500)",
            });
        }
        Ok(Self {
            max_space: m,
            ..self
        })
    }
    /// How the tangent solves form `J w` (default [`TangentProduct::Jacobian`]).
    pub fn product(self, product: TangentProduct) -> Self {
        Self { product, ..self }
    }
    /// The largest basis size.
    pub fn basis_limit(&self) -> usize {
        self.max_basis
    }
}

/// A periodic orbit found by [`shoot_newton_picard`], with the dominant
/// Floquet multipliers (Ritz values of the final basis).
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonPicardOrbit {
    /// The state at `t0` on the orbit.
    pub y0: Vec<f64>,
    /// Phase of `y0`.
    pub t0: f64,
    /// Length `kT` of the orbit.
    pub period: f64,
    /// Number of forcing periods `k`.
    pub k: usize,
    /// Newton–Picard iterations taken.
    pub iterations: usize,
    /// `‖R‖_∞` at every iterate, the last one converged.
    pub history: Vec<f64>,
    /// The basis size `p` of every Newton–Picard step, and last the
    /// dimension of the final Ritz space.
    pub basis_sizes: Vec<usize>,
    /// `‖Q M δ_q‖₂ / ‖δ_q‖₂` of every step (0 when `δ_q = 0`): the estimated
    /// contraction of the Picard part.
    pub picard_rates: Vec<f64>,
    /// Products `M v` (tangent solves) up to the converged orbit.
    pub newton_products: usize,
    /// Products in total (with the subspace sweeps for the multipliers).
    pub products: usize,
    /// Block Krylov sweeps of the Rayleigh–Ritz refinement at the converged orbit.
    pub sweeps: usize,
    /// Ritz values of the final space, largest modulus first (those
    /// outside `ρ` and [`NewtonPicardOptions::extra_vectors`] more).
    pub multipliers: Vec<Complex<f64>>,
    /// Their residuals `‖M x − θ x‖₂` (unit Ritz vectors); converged for `|θ| > ρ`.
    pub residuals: Vec<f64>,
    /// The Ritz vectors `x` (unit 2-norm, length `n`), e.g. for [`super::wavenumber`].
    pub vectors: Vec<Vec<Complex<f64>>>,
    /// How many Ritz values lie outside `|θ| = ρ` (the dominant multipliers).
    pub dominant: usize,
}

/// Step halvings of the damped correction before the basis is enlarged
/// (`λ ≥ 2⁻⁷`).
const HALVINGS: usize = 8;

/// xorshift64* in `[−½, ½)`: fixed pseudo-random basis vectors.
fn next_random(state: &mut u64) -> f64 {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// `w ← w − V Vᵀ w` twice (modified Gram–Schmidt with re-orthogonalisation).
fn project_out(basis: &[Vec<f64>], w: &mut [f64]) {
    for _ in 0..2 {
        for v in basis {
            let c = dot(w, v);
            w.iter_mut().zip(v).for_each(|(w, v)| *w -= c * v);
        }
    }
}

/// Appends `w` (made orthogonal to `basis`) if it is independent
/// (`‖Q w‖ > 10⁻¹⁰ ‖w‖`); returns whether it was.
fn push_orthonormal(basis: &mut Vec<Vec<f64>>, mut w: Vec<f64>) -> bool {
    let w0 = norm2(&w);
    if !(w0.is_finite() && w0 > 0.0) {
        return false;
    }
    project_out(basis, &mut w);
    let wn = norm2(&w);
    if wn <= 1e-10 * w0 {
        return false;
    }
    w.iter_mut().for_each(|x| *x /= wn);
    basis.push(w);
    true
}

/// Fills `basis` with pseudo-random orthonormal vectors up to `size` (≤ n).
fn fill_random(basis: &mut Vec<Vec<f64>>, size: usize, n: usize, state: &mut u64) {
    let mut tries = 0;
    while basis.len() < size.min(n) && tries < 4 * n + 8 {
        tries += 1;
        let w: Vec<f64> = (0..n).map(|_| next_random(state)).collect();
        push_orthonormal(basis, w);
    }
}

/// `Vᵀ w`.
fn coefficients(basis: &[Vec<f64>], w: &[f64]) -> Vec<f64> {
    basis.iter().map(|v| dot(v, w)).collect()
}

/// The Ritz pairs of the basis `v` with products `w = M v`: `θ` (largest
/// modulus first), residual `‖W s − θ V s‖₂` and the unit vector `V s`.
type Ritz = (Complex<f64>, f64, Vec<Complex<f64>>);

/// Only the pairs with `|θ| > ρ` and `extra` more are formed.
fn ritz_pairs(v: &[Vec<f64>], w: &[Vec<f64>], rho: f64, extra: usize) -> Result<Vec<Ritz>> {
    let p = v.len();
    let n = v.first().map_or(0, Vec::len);
    let s = DMatrix::from_fn(p, p, |i, j| dot(&v[i], &w[j]));
    let f = Floquet::from_monodromy(&s)?;
    let outside = f.multipliers.iter().filter(|m| m.norm() > rho).count();
    f.multipliers
        .iter()
        .take(outside + extra)
        .map(|&theta| {
            let sv = eigenvector(&s, theta)?;
            let (mut x, mut mx) = (
                vec![Complex::new(0.0, 0.0); n],
                vec![Complex::new(0.0, 0.0); n],
            );
            for (j, sj) in sv.iter().enumerate() {
                for ((xi, mi), (vi, wi)) in
                    x.iter_mut().zip(mx.iter_mut()).zip(v[j].iter().zip(&w[j]))
                {
                    *xi += sj * vi;
                    *mi += sj * wi;
                }
            }
            let xn = x.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
            if !(xn.is_finite() && xn > 0.0) {
                return Err(Error::NonFinite { t: f64::NAN });
            }
            let res = x
                .iter()
                .zip(&mx)
                .map(|(a, b)| (b - theta * a).norm_sqr())
                .sum::<f64>()
                .sqrt()
                / xn;
            x.iter_mut().for_each(|c| *c /= xn);
            Ok((theta, res, x))
        })
        .collect()
}

/// Finds a period-`k` orbit of `sys` near `guess` by Newton–Picard shooting
/// (see the [module docs](self)) and its dominant Floquet multipliers: every
/// product `M v` is one tangent solve of dimension `2n` ([`Tangent`]) by
/// `integrator`; a Newton step costs `p + 1` of them.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Dopri5, Tolerances};
/// use stickslip::periodic::{shoot_newton_picard, NewtonPicardOptions, ShootingOptions};
/// use stickslip::system::{OdeJacobian, OdeSystem};
///
/// /// x'' + 0.2 x' + x = cos t: the steady response is x = 5 sin t,
/// /// the multipliers exp((−0.1 ± i√0.99) 2π), |μ| = 0.53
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
/// let orbit = shoot_newton_picard(&Linear, &mut dopri, &[0.0, 0.0], &ShootingOptions::new(),
///                                 &NewtonPicardOptions::new())?;
/// assert!(orbit.y0[0].abs() < 1e-8 && (orbit.y0[1] - 5.0).abs() < 1e-8);
/// let mu = (-0.2 * std::f64::consts::PI).exp();
/// assert_eq!(orbit.dominant, 2);
/// assert!((orbit.multipliers[0].norm() - mu).abs() < 1e-8);
/// # Ok::<(), stickslip::Error>(())
/// ```
///
/// Errors ([`ShootingFailure`] with the residual history): no period, wrong
/// length, a hybrid system, a singular `Vᵀ M V − I` ([`Error::SingularJacobian`]),
/// the product budget or the iterations exhausted, no decrease along the
/// correction, Ritz pairs not converged within the sweeps
/// ([`Error::NoConvergence`]; `last` is then the converged orbit), a failed
/// integration.
pub fn shoot_newton_picard<S, I>(
    sys: &S,
    integrator: &mut I,
    guess: &[f64],
    opts: &ShootingOptions,
    np: &NewtonPicardOptions,
) -> Result<NewtonPicardOrbit, ShootingFailure>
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
    if y.iter().any(|v| !v.is_finite()) {
        return Err(fail(Error::NonFinite { t: opts.t0 }, history, y));
    }
    let tan = match Tangent::new(sys) {
        Ok(t) => t.with_product(np.product),
        Err(e) => return Err(fail(e, history, y)),
    };
    let pmax = np.max_basis.min(n);
    if let Err(e) = check_basis("Newton-Picard basis", pmax, n) {
        return Err(fail(e, history, y));
    }
    let t0 = opts.t0;
    let zero = vec![0.0; n];
    let mut products = 0usize;
    let mut rng = 0x9E37_79B9_7F4A_7C15u64;
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(pmax + 1);
    fill_random(&mut basis, np.initial.min(pmax), n, &mut rng);
    let mut y_end = vec![0.0; n];
    // `(R(y), M v)` of one tangent solve (`v = 0`: the residual only)
    macro_rules! flow {
        ($y:expr, $v:expr) => {{
            if products >= np.max_products {
                Err(Error::NoConvergence {
                    what: "Newton-Picard shooting (product budget exhausted)",
                    iterations: history.len().saturating_sub(1),
                    residual: history.last().copied().unwrap_or(f64::NAN),
                })
            } else {
                products += 1;
                let mut mv = vec![0.0; n];
                tangent_flow(&tan, integrator, t0, span, $y, $v, &mut y_end, &mut mv).map(|()| {
                    let r: Vec<f64> = y_end.iter().zip($y).map(|(a, b)| a - b).collect();
                    (r, mv)
                })
            }
        }};
    }
    let first = basis.first().map_or(&zero, |v| v);
    let (mut r, mut mv0) = match flow!(&y, first) {
        Ok(x) => x,
        Err(e) => return Err(fail(e, history, y)),
    };
    let mut rn = inf_norm(&r);
    history.push(rn);
    let (mut basis_sizes, mut picard_rates) = (Vec::new(), Vec::new());
    let mut iterations = 0;
    loop {
        let tau = opts.tol * inf_norm(&y).max(1.0);
        if rn <= tau {
            break;
        }
        if iterations == opts.max_iterations {
            let e = Error::NoConvergence {
                what: "Newton-Picard shooting (iterations exhausted)",
                iterations,
                residual: rn,
            };
            return Err(fail(e, history, y));
        }
        iterations += 1;
        let p = basis.len();
        basis_sizes.push(p);
        // W = M V at y (the first column from the residual's solve)
        let mut w: Vec<Vec<f64>> = Vec::with_capacity(p + 1);
        if p > 0 {
            w.push(std::mem::take(&mut mv0));
        }
        for v in basis.iter().skip(1) {
            match flow!(&y, v) {
                Ok((_, m)) => w.push(m),
                Err(e) => return Err(fail(e, history, y)),
            }
        }
        // Picard part δ_q = Q R and its product M δ_q
        let vr = coefficients(&basis, &r);
        let mut dq = r.clone();
        project_out(&basis, &mut dq);
        let dqn = norm2(&dq);
        let mut vz = vec![0.0; p];
        let mut qz = Vec::new();
        let mut rate = 0.0;
        if dqn > 0.0 {
            match flow!(&y, &dq) {
                Ok((_, z)) => {
                    vz = coefficients(&basis, &z);
                    qz = z;
                    project_out(&basis, &mut qz);
                    rate = norm2(&qz) / dqn;
                }
                Err(e) => return Err(fail(e, history, y)),
            }
        }
        picard_rates.push(rate);
        // Newton part (S − I) δ_p = −Vᵀ R − Vᵀ M δ_q, S = Vᵀ W
        let mut delta = dq;
        let mut dominant = 0;
        if p > 0 {
            let s = DMatrix::from_fn(p, p, |i, j| dot(&basis[i], &w[j]));
            let a = &s - DMatrix::<f64>::identity(p, p);
            let b = DVector::from_fn(p, |i, _| -(vr[i] + vz[i]));
            let dp = match a.lu().solve(&b) {
                Some(x) if x.iter().all(|v| v.is_finite()) => x,
                _ => {
                    let e = Error::SingularJacobian {
                        what: "V^T M V - I of the Newton-Picard subspace",
                        parameter: f64::NAN,
                    };
                    return Err(fail(e, history, y));
                }
            };
            for (v, c) in basis.iter().zip(dp.iter()) {
                delta.iter_mut().zip(v).for_each(|(d, v)| *d += c * v);
            }
            dominant = match Floquet::from_monodromy(&s) {
                Ok(f) => f.multipliers.iter().filter(|m| m.norm() > np.rho).count(),
                Err(e) => return Err(fail(e, history, y)),
            };
        }
        // next basis: one subspace-iteration step orth(M V), enlarged by
        // Q M δ_q (a multiplier outside ρ missed by the basis) and by
        // pseudo-random vectors up to the target size
        let mut target = if dominant > 0 {
            (dominant + np.extra).max(p)
        } else {
            p
        };
        if rate > np.rho {
            target = target.max(p + 1);
        }
        let target = target.min(pmax);
        let mut next: Vec<Vec<f64>> = Vec::with_capacity(pmax + 1);
        for wj in w {
            if next.len() < target {
                push_orthonormal(&mut next, wj);
            }
        }
        if next.len() < target && rate > np.rho {
            push_orthonormal(&mut next, qz.clone());
        }
        fill_random(&mut next, target, n, &mut rng);
        let grown = next.len() > p;
        basis = next;
        // damped step; the trial's first basis product is kept
        let r2 = norm2(&r);
        let mut lambda = 1.0;
        let mut accepted = None;
        let mut last_err = None;
        for _ in 0..HALVINGS {
            let y_try: Vec<f64> = y.iter().zip(&delta).map(|(a, d)| a + lambda * d).collect();
            let first = basis.first().map_or(&zero, |v| v);
            match flow!(&y_try, first) {
                Ok((r_try, m)) => {
                    let r2_try = norm2(&r_try);
                    if r2_try.is_finite() && r2_try <= (1.0 - 1e-4 * lambda) * r2 {
                        accepted = Some((y_try, r_try, m));
                        break;
                    }
                }
                Err(e) => {
                    let budget = matches!(e, Error::NoConvergence { .. });
                    last_err = Some(e);
                    if budget {
                        break;
                    }
                }
            }
            lambda *= 0.5;
        }
        match accepted {
            Some((y1, r1, m)) => {
                y = y1;
                rn = inf_norm(&r1);
                r = r1;
                mv0 = m;
                history.push(rn);
            }
            None if last_err.is_none() && (grown || basis.len() < pmax) => {
                // no decrease along δ: a direction outside ρ is missing from
                // the basis. Enlarge it (if this step did not) and restart
                // from y with the new basis.
                if !grown {
                    let before = basis.len();
                    if !qz.is_empty() {
                        push_orthonormal(&mut basis, qz);
                    }
                    if basis.len() == before {
                        fill_random(&mut basis, before + 1, n, &mut rng);
                    }
                }
                let first = basis.first().map_or(&zero, |v| v);
                match flow!(&y, first) {
                    Ok((_, m)) => mv0 = m,
                    Err(e) => return Err(fail(e, history, y)),
                }
                history.push(rn);
            }
            None => {
                let e = last_err.unwrap_or(Error::NoConvergence {
                    what: "Newton-Picard shooting (damped step found no decrease)",
                    iterations,
                    residual: rn,
                });
                return Err(fail(e, history, y));
            }
        }
    }
    let newton_products = products;
    // the dominant multipliers: Rayleigh–Ritz on the block Krylov space
    // span{V, M V, M² V, …} at the orbit (the first product is at hand),
    // one block of products per sweep, until the pairs outside ρ converge
    let mut sweeps = 0;
    let p = basis.len();
    if p == 0 {
        basis_sizes.push(0);
        return Ok(NewtonPicardOrbit {
            y0: y,
            t0,
            period: span,
            k: opts.k,
            iterations,
            history,
            basis_sizes,
            picard_rates,
            newton_products,
            products,
            sweeps,
            multipliers: Vec::new(),
            residuals: Vec::new(),
            vectors: Vec::new(),
            dominant: 0,
        });
    }
    let limit = np.max_space.max(p).min(n);
    if let Err(e) = check_basis("Newton-Picard Ritz space", limit, n) {
        return Err(fail(e, history, y));
    }
    let mut space = basis;
    let mut prods: Vec<Vec<f64>> = Vec::with_capacity(limit + 1);
    prods.push(std::mem::take(&mut mv0));
    // the last block's indices, and those whose products are still missing
    let (mut last, mut todo) = (0..p, 1..p);
    loop {
        for j in todo.clone() {
            match flow!(&y, &space[j]) {
                Ok((_, m)) => prods.push(m),
                Err(e) => return Err(fail(e, history, y)),
            }
        }
        let pairs = match ritz_pairs(&space, &prods, np.rho, np.extra) {
            Ok(x) => x,
            Err(e) => return Err(fail(e, history, y)),
        };
        let dominant = pairs.iter().filter(|q| q.0.norm() > np.rho).count();
        let worst = pairs
            .iter()
            .filter(|q| q.0.norm() > np.rho)
            .fold(0.0f64, |a, q| a.max(q.1));
        let m = space.len();
        // the next block: the products of the last one, made orthogonal
        let before = m;
        if worst > np.ritz_tol {
            for j in last.clone() {
                if space.len() >= limit {
                    break;
                }
                push_orthonormal(&mut space, prods[j].clone());
            }
        }
        // no new direction below the limit: an invariant space, whose Ritz
        // pairs are exact up to round-off
        let invariant = space.len() == before && before < limit;
        if worst <= np.ritz_tol || invariant || space.len() == before {
            if worst > np.ritz_tol && !invariant {
                let e = Error::NoConvergence {
                    what: "Newton-Picard: Ritz pairs of the dominant multipliers (block Krylov space at its limit)",
                    iterations: sweeps,
                    residual: worst,
                };
                return Err(fail(e, history, y));
            }
            basis_sizes.push(m);
            let mut out = NewtonPicardOrbit {
                y0: y,
                t0,
                period: span,
                k: opts.k,
                iterations,
                history,
                basis_sizes,
                picard_rates,
                newton_products,
                products,
                sweeps,
                multipliers: Vec::with_capacity(m),
                residuals: Vec::with_capacity(m),
                vectors: Vec::with_capacity(m),
                dominant,
            };
            for (theta, res, x) in pairs {
                out.multipliers.push(theta);
                out.residuals.push(res);
                out.vectors.push(x);
            }
            return Ok(out);
        }
        sweeps += 1;
        last = before..space.len();
        todo = last.clone();
    }
}

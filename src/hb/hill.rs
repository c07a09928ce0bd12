//! Stability by Hill's method.
//!
//! A perturbation `y = e^{λt} p(t)` of the periodic solution, `p` expanded in
//! the same harmonics (coefficients `P`), satisfies the quadratic eigenvalue
//! problem (Krack & Gross 2019, sec. 3.6; von Groll & Ewins, *J. Sound Vib.*
//! 241, 2001)
//!
//! `(λ² Δ₂ + λ Δ₁ + R_X) P = 0`, `Δ₂ = I ⊗ M`,
//! `Δ₁ = 2 (∇ ⊗ M) + I ⊗ C + ∂F_nl/∂(velocity coefficients)`,
//!
//! where `R_X = ∂R/∂X` is the HB Jacobian and `∇` the time-derivative matrix
//! of the coefficients (`cos hΩt → −hΩ sin hΩt`). Its companion linearisation
//! `[[0, I], [−Δ₂⁻¹R_X, −Δ₂⁻¹Δ₁]]` has `2 n m` eigenvalues: the `2n`
//! Floquet exponents (the state dimension) and their copies shifted by
//! `i kΩ`, up to truncation. The solution is asymptotically stable when all
//! exponents have `Re λ < 0`.
//!
//! # Selection of the exponents
//!
//! The usual choice, the `2n` eigenvalues of smallest `|Im λ|` (NLvib,
//! HarmLAB, the "imaginary" sorting of SKHiPPR), is ambiguous at a period
//! doubling: a negative real multiplier `μ = −e^{σT}` has the exponents
//! `σ ± iΩ/2`, complex conjugates of equal `|Im λ|` (and of equal eigenvector
//! weight in the symmetric-eigenvector criterion of Lazarus & Thomas,
//! *C. R. Mécanique* 338, 2010, and Guillot et al., *J. Comput. Phys.* 416,
//! 2020, eq. 26, for the same reason), so two negative multipliers `μ₁, μ₂`
//! give four candidates `σ₁ ± iΩ/2`, `σ₂ ± iΩ/2` for two places and the
//! sorting may return `μ₁` twice and lose `μ₂` (SKHiPPR's `ClassicalHill`
//! documents the same failure for negative real multipliers). Each
//! multiplier has exactly one exponent in any horizontal strip of width `Ω`
//! of the complex plane, so we take the `2n` eigenvalues nearest to the line
//! `Im λ = η`, `η = Ω/64`, i.e. the strip `(η − Ω/2, η + Ω/2]`: of the
//! conjugates `σ ± iΩ/2` the one with `Im λ > 0` is `2η` nearer and wins,
//! while the exponents used stay within `0.52 Ω` of the real axis (the
//! accurate, central copies). The multipliers `μ = e^{λT}`, `T = 2π/Ω`
//! ([`HarmonicBalance::floquet_multipliers`]) do not depend on which copy is
//! taken.
//!
//! # Bifurcations along a branch
//!
//! With [`HarmonicBalance::with_bifurcations`] a continuation gets the test
//! functions of the codimension-one bifurcations of cycles (Kuznetsov,
//! *Elements of Applied Bifurcation Theory*, 3rd ed. 2004, sec. 10.3; the
//! same as the shooting [`crate::periodic::OrbitFamily`]):
//! period doubling `τ_PD = Π_k (μ_k + 1) = det(Φ + I)` (a real multiplier
//! through `−1`) and Neimark–Sacker `τ_NS = Π_{j<k} (μ_j μ_k − 1)` (a pair
//! with `μ_j μ_k = 1`: a complex pair through the unit circle, or a neutral
//! saddle `μ_j = 1/μ_k` real, which is no bifurcation: check the kind with
//! [`HarmonicBalance::bifurcation_at`]), each reported as a geometric mean
//! `sign(τ) · (Π|factor|)^{1/count}` so that it neither overflows nor
//! underflows. A fold (a real multiplier through `+1`) is the built-in
//! tangent test of the continuation ([`crate::continuation::SpecialKind::Fold`]).
//! The continuation locates each sign change by bisection in arc length.

use nalgebra::{DMatrix, Schur};
use rustfft::num_complex::Complex;

use super::{Coefficient, HarmonicBalance, Source};
use crate::continuation::SpecialKind;
use crate::error::{Error, Result};
use crate::excitation::Excitation;
use crate::friction::FrictionLaw;

impl<L: FrictionLaw, E: Excitation> HarmonicBalance<L, E> {
    /// The `2n` Floquet exponents `λ` (physical time, `1/s`) of the periodic
    /// solution `x` at `Ω = omega` by Hill's method: the `2n` eigenvalues of
    /// Hill's matrix nearest to the line `Im λ = Ω/64` (one per multiplier,
    /// also at a period doubling; see the selection rule in
    /// `docs/frequency-domain.md`), in that order.
    ///
    /// Errors: those of the residual; [`Error::SingularJacobian`] if `M` is
    /// not invertible; [`Error::NoConvergence`] if the eigenvalue iteration fails.
    pub fn floquet_exponents(&mut self, x: &[f64], omega: f64) -> Result<Vec<Complex<f64>>> {
        if self.cyclic.is_some() {
            return Err(Error::Unsupported {
                what: "Hill stability of a cyclic-symmetry reduced solution",
                reason: "perturbations of other nodal diameters are not in the sector's unknowns",
            });
        }
        if self.has_dlft() {
            return Err(dlft_unsupported());
        }
        let nu = self.unknowns();
        super::dense_check(2 * nu, "Hill's companion matrix this large")?;
        let n = self.n;
        let mut rx = DMatrix::zeros(nu, nu);
        let mut fp = vec![0.0; nu];
        self.check(x, omega, nu, "Hill")?;
        self.linear_jacobian(x, omega, &mut rx, &mut fp);
        let mut d1 = DMatrix::zeros(nu, nu);
        let mut r = vec![0.0; nu];
        self.nonlinear(x, omega, &mut r, Some((&mut rx, &mut fp)), Some(&mut d1))?;
        let (mass, damping) = (self.system.mass(), self.system.damping());
        let mut b = 0;
        while b < self.layout.len() {
            match self.layout[b] {
                Coefficient::Mean => {
                    for i in 0..n {
                        for j in 0..n {
                            d1[(b * n + i, b * n + j)] += damping[(i, j)];
                        }
                    }
                    b += 1;
                }
                Coefficient::Cos(h) | Coefficient::Sin(h) => {
                    let w = 2.0 * h as f64 * omega;
                    let (bc, bs) = (b * n, (b + 1) * n);
                    for i in 0..n {
                        for j in 0..n {
                            d1[(bc + i, bc + j)] += damping[(i, j)];
                            d1[(bs + i, bs + j)] += damping[(i, j)];
                            // 2 M ṗ: cos row gets 2hΩ M P_s, sin row −2hΩ M P_c
                            d1[(bc + i, bs + j)] += w * mass[(i, j)];
                            d1[(bs + i, bc + j)] -= w * mass[(i, j)];
                        }
                    }
                    b += 2;
                }
            }
        }
        let minv = mass
            .clone()
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(Error::SingularJacobian {
                what: "mass matrix of Hill's eigenvalue problem",
                parameter: omega,
            })?;
        let mut comp = DMatrix::zeros(2 * nu, 2 * nu);
        for i in 0..nu {
            comp[(i, nu + i)] = 1.0;
        }
        for blk in 0..self.layout.len() {
            let a = -&minv * rx.rows(blk * n, n);
            let c = -&minv * d1.rows(blk * n, n);
            comp.view_mut((nu + blk * n, 0), (n, nu)).copy_from(&a);
            comp.view_mut((nu + blk * n, nu), (n, nu)).copy_from(&c);
        }
        let schur =
            Schur::try_new(comp, f64::EPSILON, 10_000 * nu.max(1)).ok_or(Error::NoConvergence {
                what: "eigenvalues of Hill's matrix (Schur iteration)",
                iterations: 10_000 * nu.max(1),
                residual: f64::INFINITY,
            })?;
        let mut ev: Vec<Complex<f64>> = schur
            .complex_eigenvalues()
            .iter()
            .map(|z| Complex::new(z.re, z.im))
            .collect();
        let eta = omega / 64.0;
        ev.sort_by(|p, q| (p.im - eta).abs().total_cmp(&(q.im - eta).abs()));
        ev.truncate(2 * n);
        Ok(ev)
    }

    /// The `2n` Floquet multipliers `μ = e^{λT}`, `T = 2π/Ω`, of the exponents
    /// of [`Self::floquet_exponents`] (largest modulus first). The last
    /// evaluation is cached (a continuation asks for stability and the test
    /// functions at the same point).
    pub fn floquet_multipliers(&mut self, x: &[f64], omega: f64) -> Result<Vec<Complex<f64>>> {
        // the builders that change the problem (another element, the cyclic
        // reduction) change the key too
        let key = (
            omega,
            self.forcing_scale,
            self.load_scale,
            self.elements.len(),
            self.cyclic.is_some(),
        );
        if let Some((cx, ck, mu)) = &self.hill.cache {
            if *ck == key && cx.as_slice() == x {
                return Ok(mu.clone());
            }
        }
        let period = 2.0 * std::f64::consts::PI / omega;
        let mut mu: Vec<Complex<f64>> = self
            .floquet_exponents(x, omega)?
            .iter()
            .map(|l| (l * period).exp())
            .collect();
        mu.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        if mu.iter().any(|m| !m.re.is_finite() || !m.im.is_finite()) {
            return Err(Error::NonFinite { t: omega });
        }
        self.hill.cache = Some((x.to_vec(), key, mu.clone()));
        Ok(mu)
    }

    /// Whether Hill's method applies to this problem: no cyclic reduction,
    /// no dynamic friction law, no DLFT contact, the full harmonic set
    /// `0, 1, …, H` (an odd-only set misses the perturbations of even harmonics).
    pub(super) fn hill_available(&self) -> bool {
        let full = self.harmonics.list.iter().enumerate().all(|(i, &h)| i == h);
        let dynamic = self
            .elements
            .iter()
            .any(|e| matches!(e.source, Source::Dynamic { .. }));
        self.cyclic.is_none() && !dynamic && !self.has_dlft() && full
    }

    /// Add the period-doubling and Neimark–Sacker test functions of Hill's
    /// multipliers to a continuation (see the module docs of `hb::hill` in
    /// `docs/frequency-domain.md`): sign changes are located by bisection and
    /// reported as [`SpecialKind::Test`]`(k)`, named by
    /// [`Self::bifurcation_kind`]. Available when Hill's method is (no cyclic
    /// reduction, no dynamic law, no DLFT contact, harmonics `0…H`); the tests
    /// are absent otherwise. Each test costs one Hill eigenvalue problem per
    /// point (shared with [`Self::with_stability`]) and per bisection step.
    pub fn with_bifurcations(mut self, on: bool) -> Self {
        self.hill.bifurcations = on;
        self
    }

    /// Index of the first bifurcation test function (after the peak test).
    fn first_bifurcation_test(&self) -> usize {
        usize::from(self.peak.is_some())
    }

    /// Number of bifurcation test functions (0 or 2).
    pub(super) fn bifurcation_test_count(&self) -> usize {
        if self.hill.bifurcations && self.hill_available() {
            2
        } else {
            0
        }
    }

    /// Writes `τ_PD`, `τ_NS` (see the module docs) into `out` (length 2).
    pub(super) fn bifurcation_tests(
        &mut self,
        x: &[f64],
        omega: f64,
        out: &mut [f64],
    ) -> Result<()> {
        let mu = self.floquet_multipliers(x, omega)?;
        let one = Complex::new(1.0, 0.0);
        if let Some(o) = out.first_mut() {
            *o = signed_mean(mu.iter().map(|m| m + one));
        }
        if let Some(o) = out.get_mut(1) {
            *o = signed_mean(
                mu.iter()
                    .enumerate()
                    .flat_map(|(i, a)| mu[i + 1..].iter().map(move |b| a * b - one)),
            );
        }
        Ok(())
    }

    /// Which test function a [`SpecialKind`] of a branch traced by this
    /// problem is: [`HbTest::Peak`] (with [`Self::with_peak`]),
    /// [`HbTest::PeriodDoubling`] or [`HbTest::NeimarkSacker`] (with
    /// [`Self::with_bifurcations`]), [`HbTest::Fold`] for the continuation's
    /// own fold test.
    pub fn bifurcation_kind(&self, kind: SpecialKind) -> Option<HbTest> {
        let first = self.first_bifurcation_test();
        match kind {
            SpecialKind::Fold => Some(HbTest::Fold),
            SpecialKind::Test(0) if self.peak.is_some() => Some(HbTest::Peak),
            SpecialKind::Test(k) if k == first && self.bifurcation_test_count() > 0 => {
                Some(HbTest::PeriodDoubling)
            }
            SpecialKind::Test(k) if k == first + 1 && self.bifurcation_test_count() > 0 => {
                Some(HbTest::NeimarkSacker)
            }
            SpecialKind::Test(_) => None,
        }
    }

    /// The bifurcation at a located special point `(x, p = Ω)` of a frequency
    /// response, from Hill's multipliers there: the multiplier nearest to
    /// the unit circle decides — real `≥ 0` fold, real `< 0` period doubling,
    /// complex Neimark–Sacker; `None` if no multiplier lies within `tol` of
    /// the unit circle (a neutral saddle of `τ_NS`, for instance).
    pub fn bifurcation_at(&mut self, x: &[f64], omega: f64, tol: f64) -> Result<Option<HbTest>> {
        let mu = self.floquet_multipliers(x, omega)?;
        let Some(m) = mu
            .iter()
            .min_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()))
        else {
            return Ok(None);
        };
        if (m.norm() - 1.0).abs() > tol {
            return Ok(None);
        }
        let real = m.im.abs() <= 1e-6 * m.norm();
        Ok(Some(if !real {
            HbTest::NeimarkSacker
        } else if m.re >= 0.0 {
            HbTest::Fold
        } else {
            HbTest::PeriodDoubling
        }))
    }

    /// Whether the periodic solution `x` at `Ω = omega` is asymptotically
    /// stable: every Floquet exponent of [`Self::floquet_exponents`] has
    /// `Re λ < 10⁻⁹ (1 + Ω)` (a fold has one exponent at 0).
    pub fn is_stable(&mut self, x: &[f64], omega: f64) -> Result<bool> {
        let ev = self.floquet_exponents(x, omega)?;
        Ok(ev.iter().all(|z| z.re < 1e-9 * (1.0 + omega)))
    }
}

/// What a special point of a harmonic-balance branch is
/// ([`HarmonicBalance::bifurcation_kind`], [`HarmonicBalance::bifurcation_at`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HbTest {
    /// A turning point in the parameter (a real multiplier at `+1`).
    Fold,
    /// A real Floquet multiplier at `−1`: period doubling.
    PeriodDoubling,
    /// A complex pair of multipliers `e^{±iθ}` on the unit circle:
    /// Neimark–Sacker (torus) bifurcation.
    NeimarkSacker,
    /// The amplitude peak of [`HarmonicBalance::with_peak`].
    Peak,
}

/// State of Hill's method kept by a [`HarmonicBalance`]: the bifurcation
/// flag and the multipliers of the last evaluation.
#[derive(Debug, Clone, Default)]
pub(super) struct HillState {
    pub(super) bifurcations: bool,
    /// `(X, (Ω, forcing scale, load scale, elements, reduced), multipliers)`.
    #[allow(clippy::type_complexity)]
    pub(super) cache: Option<(Vec<f64>, (f64, f64, f64, usize, bool), Vec<Complex<f64>>)>,
}

/// Why Hill's method is refused with a DLFT (rigid-stick, set-valued)
/// contact; the argument is in `docs/frequency-domain.md`, sec. 6.
pub(super) fn dlft_unsupported() -> Error {
    Error::Unsupported {
        what: "Hill stability with a DLFT (rigid-stick, set-valued) contact",
        reason: "an orbit with a stick phase has an exact zero Floquet multiplier (the saltation \
                 at stick onset removes the velocity direction) and every slip reversal adds a \
                 force impulse to the perturbation: neither has a finite Hill exponent; use \
                 periodic shooting of the event-driven system (saltation matrices) or a Jenkins \
                 contact with its tangential stiffness",
    }
}

/// `sign(Π f) · exp(mean ln|f|)` of factors whose product is real (`1` for none).
fn signed_mean(factors: impl Iterator<Item = Complex<f64>>) -> f64 {
    let mut phase = Complex::new(1.0, 0.0);
    let (mut log, mut count) = (0.0, 0usize);
    for f in factors {
        let r = f.norm();
        if r == 0.0 {
            return 0.0;
        }
        phase *= f / r;
        log += r.ln();
        count += 1;
    }
    if count == 0 {
        return 1.0;
    }
    phase.re.signum() * (log / count as f64).exp()
}

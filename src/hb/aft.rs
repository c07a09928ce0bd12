//! Alternating frequency–time (AFT) evaluation of one local nonlinear force.
//!
//! A force `f` acting along a direction `w` depends on `u = wᵀq` (and `u̇`).
//! Given the harmonic coefficients `U_A` of `u` (layout of [`super::Coefficient`]),
//! the time series `u_j = u(τ_j)`, `u̇_j`, `τ_j = 2πj/N`, come from one inverse
//! FFT; the force series `f_j` and its sensitivities `a_j = ∂f/∂u`,
//! `b_j = ∂f/∂u̇` go back through forward FFTs. With
//! `C_k = (1/N) Σ_j a_j cos kτ_j`, `S_k = (1/N) Σ_j a_j sin kτ_j` (the same for
//! `b`), the discrete Galerkin projections are exact sums of products of
//! cosines and sines, e.g. `(2/N) Σ_j a_j cos hτ_j cos kτ_j = C_{|h−k|} + C_{h+k}`:
//! the Jacobian `∂F_A/∂U_B` is a Toeplitz-plus-Hankel matrix of the
//! sensitivity spectra, built in `O(m²)` after `O(N log N)` transforms.

use std::f64::consts::TAU;
use std::sync::Arc;

use nalgebra::DMatrix;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

use super::Coefficient;
use crate::error::{Error, Result};
use crate::friction::{ContactState, FrictionLaw};

/// Sweeps of the period allowed before a hysteretic element must repeat its state.
const MAX_SWEEPS: usize = 4;

/// FFT plans, the time series and the spectra of one element evaluation.
pub(crate) struct Aft {
    pub(crate) n_t: usize,
    layout: Vec<Coefficient>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    buf: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    /// `u_j`, `u̇_j`.
    pub(crate) u: Vec<f64>,
    pub(crate) ud: Vec<f64>,
    /// `f_j`, `∂f/∂u`, `∂f/∂u̇`, `∂f/∂Ω` at fixed coefficients.
    pub(crate) f: Vec<f64>,
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) g: Vec<f64>,
    /// Hysteretic elements: sample of the last slip (anchor), `usize::MAX` for none;
    /// `stick[j]` whether sample `j` sticks.
    anchor: Vec<usize>,
    stick: Vec<bool>,
    /// Spectra (cosine, sine sums over `N`) up to `2 H`.
    cf: Vec<f64>,
    sf: Vec<f64>,
    cg: Vec<f64>,
    sg: Vec<f64>,
    ca: Vec<f64>,
    sa: Vec<f64>,
    cb: Vec<f64>,
    sb: Vec<f64>,
    /// Work rows for the hysteretic correction.
    row_a: Vec<f64>,
    row_b: Vec<f64>,
    /// Dynamic laws: `z_j`, the sensitivities `∂z_j/∂(U, Ω)` and `∂λ_j/∂(U, Ω)`
    /// (`N_t × (m + 1)`, row-major), the step factors `1/(1 − Δt ∂ż/∂z)`;
    /// empty unless [`Aft::enable_dynamic`] was called.
    z: Vec<f64>,
    dz: Vec<f64>,
    dlam: Vec<f64>,
    step_gain: Vec<f64>,
    /// Dynamic laws, per sample interval ending at `j`: `r₀, r_z, ∂r₀/∂v,
    /// ∂r_z/∂v, φ₁(x), φ₁'(x)` (pass 1, reused by the sensitivities).
    step: Vec<[f64; 6]>,
    /// Dynamic laws: `dφ_b/dτ` at the samples, `rate[j·m + b]` (the basis
    /// rates of the sensitivity recurrence, tabulated once instead of two
    /// `sin`/`cos` per sample, coefficient and call).
    rate: Vec<f64>,
    /// DLFT contacts with a Stribeck drop: the slip velocity `u̇_j` of the
    /// contact's own motion `U = wᵀX` and the slope `∂λ_j/∂u̇` of the
    /// kinetic force at the slip samples (zero elsewhere); empty unless
    /// [`Aft::enable_dlft_kinetic`] was called.
    vel: Vec<f64>,
    kin_b: Vec<f64>,
    /// DLFT contacts with a Stribeck drop: the active set of the last march,
    /// per sample `0` (stick) or the slip direction `±1`.
    pub(crate) set: Vec<i8>,
    /// After a frozen [`Self::dlft_kinetic`] march: the largest amount (force)
    /// by which a sample's frozen decision breaks the free march's tests,
    /// a slip held down to the kinetic force (`≤ 0`: the set is consistent).
    pub(crate) set_violation: f64,
    /// After a frozen march: the frozen set with every sample whose decision
    /// breaks the free tests (beyond round-off) given the free decision.
    pub(crate) set_next: Vec<i8>,
}

impl std::fmt::Debug for Aft {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Aft").field("n_t", &self.n_t).finish()
    }
}

impl Clone for Aft {
    fn clone(&self) -> Self {
        let h_max = (self.cf.len() - 1) / 2;
        Self::new(self.layout.clone(), h_max, self.n_t)
    }
}

/// Spectra `(C_k, S_k)`, `k = 0..kmax`, of the two real series packed in `buf`
/// (after the forward FFT of `x + i y`).
fn unpack(buf: &[Complex<f64>], cx: &mut [f64], sx: &mut [f64], cy: &mut [f64], sy: &mut [f64]) {
    let n = buf.len();
    let inv_n = 1.0 / n as f64;
    for k in 0..cx.len() {
        let z = buf[k % n];
        let zc = buf[(n - k % n) % n].conj();
        let x = (z + zc) * 0.5;
        let y = (z - zc) * Complex::new(0.0, -0.5);
        cx[k] = x.re * inv_n;
        sx[k] = -x.im * inv_n;
        cy[k] = y.re * inv_n;
        sy[k] = -y.im * inv_n;
    }
}

/// `(c_A/N) Σ_j s_j φ_A(τ_j) φ_B(τ_j)` from the spectra `(c, s)` of the series `s_j`,
/// `c_A = 1` for the mean, 2 otherwise.
#[inline]
fn product(c: &[f64], s: &[f64], row: Coefficient, col: Coefficient) -> f64 {
    use Coefficient::{Cos, Mean, Sin};
    let diff = |h: usize, k: usize| -> (usize, f64) {
        if h >= k {
            (h - k, 1.0)
        } else {
            (k - h, -1.0)
        }
    };
    match (row, col) {
        (Mean, Mean) => c[0],
        (Mean, Cos(k)) => c[k],
        (Mean, Sin(k)) => s[k],
        (Cos(h), Mean) => 2.0 * c[h],
        (Sin(h), Mean) => 2.0 * s[h],
        (Cos(h), Cos(k)) => c[h.abs_diff(k)] + c[h + k],
        (Sin(h), Sin(k)) => c[h.abs_diff(k)] - c[h + k],
        (Cos(h), Sin(k)) => {
            let (d, sg) = diff(h, k);
            s[h + k] - sg * s[d]
        }
        (Sin(h), Cos(k)) => {
            let (d, sg) = diff(h, k);
            s[h + k] + sg * s[d]
        }
    }
}

/// `dφ_A/dτ`.
#[inline]
fn basis_rate(coef: Coefficient, tau: f64) -> f64 {
    match coef {
        Coefficient::Mean => 0.0,
        Coefficient::Cos(h) => -(h as f64) * (h as f64 * tau).sin(),
        Coefficient::Sin(h) => h as f64 * (h as f64 * tau).cos(),
    }
}

/// `φ_A(τ)`.
#[inline]
fn basis(coef: Coefficient, tau: f64) -> f64 {
    match coef {
        Coefficient::Mean => 1.0,
        Coefficient::Cos(h) => (h as f64 * tau).cos(),
        Coefficient::Sin(h) => (h as f64 * tau).sin(),
    }
}

impl Aft {
    /// Plans for `n_t` samples; spectra up to `2 h_max`.
    pub(crate) fn new(layout: Vec<Coefficient>, h_max: usize, n_t: usize) -> Self {
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(n_t);
        let inv = planner.plan_fft_inverse(n_t);
        let len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        let k = 2 * h_max + 1;
        let m = layout.len();
        Self {
            n_t,
            layout,
            fwd,
            inv,
            buf: vec![Complex::new(0.0, 0.0); n_t],
            scratch: vec![Complex::new(0.0, 0.0); len],
            u: vec![0.0; n_t],
            ud: vec![0.0; n_t],
            f: vec![0.0; n_t],
            a: vec![0.0; n_t],
            b: vec![0.0; n_t],
            g: vec![0.0; n_t],
            anchor: vec![usize::MAX; n_t],
            stick: vec![false; n_t],
            cf: vec![0.0; k],
            sf: vec![0.0; k],
            cg: vec![0.0; k],
            sg: vec![0.0; k],
            ca: vec![0.0; k],
            sa: vec![0.0; k],
            cb: vec![0.0; k],
            sb: vec![0.0; k],
            row_a: vec![0.0; m],
            row_b: vec![0.0; m],
            z: Vec::new(),
            dz: Vec::new(),
            dlam: Vec::new(),
            step_gain: Vec::new(),
            step: Vec::new(),
            rate: Vec::new(),
            vel: Vec::new(),
            kin_b: Vec::new(),
            set: Vec::new(),
            set_violation: 0.0,
            set_next: Vec::new(),
        }
    }

    /// Allocates the work space of DLFT contacts with a Stribeck drop.
    pub(crate) fn enable_dlft_kinetic(&mut self) {
        self.vel = vec![0.0; self.n_t];
        self.kin_b = vec![0.0; self.n_t];
        self.set = vec![0; self.n_t];
        self.set_next = vec![0; self.n_t];
    }

    /// Keeps the velocity series `u̇_j` of the last [`Self::synthesize`] as
    /// the slip velocity of [`Self::dlft_kinetic`].
    pub(crate) fn keep_velocity(&mut self) {
        self.vel.copy_from_slice(&self.ud);
    }

    /// Sample `j` of the DLFT march slipping in direction `slip` (±1): the
    /// kinetic force `λ_j = λ_k(v_j)` and its slope `∂λ_k/∂v` stored; returns
    /// the slider `s = Ũ_j − λ_j/ε` after it.
    fn dlft_slip_sample<K: Fn(f64, f64) -> (f64, f64)>(
        &mut self,
        j: usize,
        slip: f64,
        eps: f64,
        kinetic: &K,
    ) -> Result<f64> {
        let (lam, slope) = kinetic(self.vel[j], slip);
        if !(lam.is_finite() && slope.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "kinetic friction force",
                value: if lam.is_finite() { slope } else { lam },
                reason: "the friction law returned a non-finite slip force or slope",
            });
        }
        self.f[j] = lam;
        self.kin_b[j] = slope;
        self.stick[j] = false;
        Ok(self.u[j] - lam / eps)
    }

    /// DLFT correction march of a set-valued contact with a Stribeck drop
    /// (static limit `f_s` above the kinetic force), on the prediction
    /// `Ũ_j = Λ̂_j/ε` in `u` and the slip velocity `v_j` of
    /// [`Self::keep_velocity`]. With the slider `s` (`λ_cor = ε s`), the
    /// predicted force `λ_pre,j = ε (Ũ_j − s)` and `σ` the slip direction of
    /// the previous sample (0 if it stuck):
    ///
    /// * slip goes on in direction `σ` while `σ λ_pre,j ≥ |λ_k(v_j)|`,
    ///   `λ_k(v) = σ N g(v)` the kinetic force of `kinetic(v, σ)`;
    /// * otherwise the contact sticks while `|λ_pre,j| ≤ f_s` (`λ_j = λ_pre,j`,
    ///   `s` kept);
    /// * otherwise it slips in `σ' = sign λ_pre,j`: `λ_j = λ_k(v_j)` in that
    ///   direction, `s = Ũ_j − λ_j/ε`.
    ///
    /// For `g ≡ f_s` (Coulomb) this is the Jenkins march of [`Self::jenkins`].
    /// Marched from `s = 0`, stuck, until the state repeats over a period (at
    /// most [`MAX_SWEEPS`] sweeps). Fills `f`; `a = ε` at stick samples (the
    /// derivative in `Ũ`); `b = 0`; `kin_b = ∂λ_k/∂v` at slip samples and `g`,
    /// the `Ω` derivative at fixed coefficients through `v_j = Ω dU/dτ`
    /// (`kin_b_j v_j/Ω` at a slip sample, the anchor's at a stick sample after it).
    ///
    /// With `frozen` (an active set of [`Self::set`]'s form) the decisions
    /// are not taken but read from it: one sweep from its first slip sample
    /// (all stick: the virgin stick `s = 0`). For the set the free march
    /// takes, the frozen march gives the same numbers; for a fixed set the
    /// force is a smooth function of `Ũ` and `u̇` (no stick/slip switch). A
    /// frozen code `±2` is a breakaway: the sample slips at the static limit
    /// `±f_s` (the resolution of two alternating sets in
    /// `HarmonicBalance::solve`). A second sweep takes the free march's tests
    /// on the frozen decisions with the periodic slider (`Self::set_test`)
    /// into `set_violation` and `set_next`.
    pub(crate) fn dlft_kinetic<K: Fn(f64, f64) -> (f64, f64)>(
        &mut self,
        eps: f64,
        f_s: f64,
        omega: f64,
        frozen: Option<&[i8]>,
        kinetic: K,
    ) -> Result<()> {
        let n = self.n_t;
        if let Some(set) = frozen {
            let first = set.iter().position(|&c| c != 0);
            let start = first.unwrap_or(0);
            // pass 1: the forces of the frozen set, from its first slip
            // sample (the slider is reset there) or the virgin stick
            let (mut s, mut anchor) = (0.0, usize::MAX);
            for k in 0..n {
                let j = (start + k) % n;
                if set[j] != 0 {
                    s = self.frozen_slip_sample(j, set[j], eps, f_s, &kinetic)?;
                    anchor = j;
                } else {
                    self.f[j] = eps * (self.u[j] - s);
                    self.kin_b[j] = 0.0;
                    self.stick[j] = true;
                }
                self.set[j] = set[j];
                self.anchor[j] = anchor;
            }
            // pass 2: the free march's tests on the frozen decisions, with
            // the periodic slider (the value after the last sample of pass 1)
            // before the first slip sample; the next set is the frozen one
            // with every decision that breaks them (beyond round-off) changed
            // to the free march's from the frozen state
            let mut violation = 0.0_f64;
            for k in 0..n {
                let j = (start + k) % n;
                let prev = set[(j + n - 1) % n];
                let trial = eps * (self.u[j] - s);
                let broken = self.set_test(j, set[j], prev, trial, f_s, &kinetic);
                violation = violation.max(broken);
                self.set_next[j] = if broken > 1e-12 * f_s {
                    self.free_decision(j, prev, trial, f_s, &kinetic)
                } else {
                    set[j]
                };
                if set[j] != 0 {
                    s = self.u[j] - self.f[j] / eps;
                }
            }
            self.set_violation = violation;
            self.dlft_kinetic_sensitivities(eps, omega);
            return Ok(());
        }
        let scale = self.u.iter().fold(f_s / eps, |m, v| m.max(v.abs()));
        let (mut s, mut dir, mut anchor) = (0.0, 0.0, usize::MAX);
        for _ in 0..MAX_SWEEPS {
            let (s_start, dir_start, anchor_start) = (s, dir, anchor);
            for j in 0..n {
                let trial = eps * (self.u[j] - s);
                let v = self.vel[j];
                let mut slip = 0.0;
                if dir != 0.0 && dir * trial >= dir * kinetic(v, dir).0 {
                    slip = dir;
                } else if trial.abs() > f_s {
                    slip = trial.signum();
                }
                if slip != 0.0 {
                    s = self.dlft_slip_sample(j, slip, eps, &kinetic)?;
                    anchor = j;
                } else {
                    self.f[j] = trial;
                    self.kin_b[j] = 0.0;
                    self.stick[j] = true;
                }
                dir = slip;
                // slip is 0 or ±1
                self.set[j] = slip as i8;
                self.anchor[j] = anchor;
            }
            if anchor == anchor_start && dir == dir_start && (s - s_start).abs() <= 1e-12 * scale {
                self.dlft_kinetic_sensitivities(eps, omega);
                return Ok(());
            }
        }
        Err(Error::NoConvergence {
            what: "DLFT contact with a Stribeck drop in the AFT (periodic slider state)",
            iterations: MAX_SWEEPS,
            residual: (s / scale).abs(),
        })
    }

    /// Sample `j` of a frozen march slipping with decision `code` (`±1`, `±2`):
    /// its force and slope stored; returns the slider after it.
    fn frozen_slip_sample<K: Fn(f64, f64) -> (f64, f64)>(
        &mut self,
        j: usize,
        code: i8,
        eps: f64,
        f_s: f64,
        kinetic: &K,
    ) -> Result<f64> {
        let dir = f64::from(code.signum());
        if code.abs() == 2 {
            self.f[j] = dir * f_s;
            self.kin_b[j] = 0.0;
            self.stick[j] = false;
            Ok(self.u[j] - dir * f_s / eps)
        } else {
            self.dlft_slip_sample(j, dir, eps, kinetic)
        }
    }

    /// By how much (force) the decision `code` at sample `j` breaks the free
    /// march's tests, given the previous sample's decision `prev` and the
    /// predicted force `trial` (`≤ 0`: it passes). A kinetic slip (`±1`),
    /// new or going on, holds while `σ λ_pre,j ≥ min(N g(u̇_j), N f_s)` (the
    /// slip hysteresis at onset); a breakaway (`±2`) needs `σ λ_pre,j ≥ N f_s`
    /// (the free march's test for a new slip); a stick needs
    /// `|λ_pre,j| ≤ N f_s` and, after a slip, that the slip does not go on.
    fn set_test<K: Fn(f64, f64) -> (f64, f64)>(
        &self,
        j: usize,
        code: i8,
        prev: i8,
        trial: f64,
        f_s: f64,
        kinetic: &K,
    ) -> f64 {
        let level = |d: f64| (d * kinetic(self.vel[j], d).0).min(f_s);
        let slip = f64::from(code.signum());
        let before = f64::from(prev.signum());
        if code.abs() == 2 {
            f_s - slip * trial
        } else if code != 0 {
            level(slip) - slip * trial
        } else if prev != 0 {
            (trial.abs() - f_s).max(before * trial - level(before))
        } else {
            trial.abs() - f_s
        }
    }

    /// The free march's decision at sample `j` after the decision `prev`,
    /// for the predicted force `trial`: slip goes on in the direction of
    /// `prev` while `σ λ_pre,j ≥ σ λ_k(v_j)`, else a new slip above `N f_s`,
    /// else stick.
    fn free_decision<K: Fn(f64, f64) -> (f64, f64)>(
        &self,
        j: usize,
        prev: i8,
        trial: f64,
        f_s: f64,
        kinetic: &K,
    ) -> i8 {
        let before = f64::from(prev.signum());
        if prev != 0 && before * trial >= before * kinetic(self.vel[j], before).0 {
            prev.signum()
        } else if trial.abs() > f_s {
            // ±1
            trial.signum() as i8
        } else {
            0
        }
    }

    /// `a`, `b`, `g` of a finished [`Self::dlft_kinetic`] march.
    fn dlft_kinetic_sensitivities(&mut self, eps: f64, omega: f64) {
        for j in 0..self.n_t {
            let i = if self.stick[j] { self.anchor[j] } else { j };
            self.a[j] = if self.stick[j] { eps } else { 0.0 };
            self.b[j] = 0.0;
            self.g[j] = if i == usize::MAX {
                0.0
            } else {
                self.kin_b[i] * self.vel[i] / omega
            };
        }
    }

    /// Replaces the force series of a finished DLFT march (Coulomb, on
    /// [`Self::jenkins`], or with a Stribeck drop) by its derivative in a
    /// factor `scale` on every limit force at fixed `Ũ`: slip forces
    /// (`±s N f_s` or `s N g(u̇)`) are `∝ scale`, a stick sample after the slip
    /// at sample `i` carries `λ_i` (`λ_j = ε (Ũ_j − Ũ_i) + λ_i`), the virgin
    /// stick none: `∂λ_j/∂scale = λ_i/scale`. `g` is zeroed.
    pub(crate) fn dlft_load_sensitivity(&mut self, scale: f64) {
        // stick samples first: their anchors are slip samples, not yet overwritten
        for j in 0..self.n_t {
            if self.stick[j] {
                let i = self.anchor[j];
                self.f[j] = if i == usize::MAX {
                    0.0
                } else {
                    self.f[i] / scale
                };
            }
            self.g[j] = 0.0;
        }
        for j in 0..self.n_t {
            if !self.stick[j] {
                self.f[j] /= scale;
            }
        }
    }

    /// `∂F_A/∂U_B` of [`Self::dlft_kinetic`] through the slip velocity
    /// `v_j = Ω Σ_B U_B φ_B'(τ_j)` of the contact's own motion, into `jac`
    /// (overwritten): at a slip sample `kin_b_j ∂v_j/∂U_B`; at a stick sample
    /// after the slip at sample `i` the force is `ε (Ũ_j − Ũ_i) + λ_i`, so it
    /// carries the anchor's `kin_b_i ∂v_i/∂U_B`.
    pub(crate) fn dlft_velocity_jacobian(&mut self, omega: f64, jac: &mut DMatrix<f64>) {
        let n = self.n_t;
        let m = self.layout.len();
        let inv_n = 1.0 / n as f64;
        // slip samples: the velocity part of `jacobian` on the series kin_b
        for (z, b) in self.buf.iter_mut().zip(&self.kin_b) {
            *z = Complex::new(*b, 0.0);
        }
        self.spectra(true);
        for (i, &row) in self.layout.iter().enumerate() {
            for (k, &col) in self.layout.iter().enumerate() {
                jac[(i, k)] = match col {
                    Coefficient::Mean => 0.0,
                    Coefficient::Cos(h) => {
                        -(h as f64) * omega * product(&self.ca, &self.sa, row, Coefficient::Sin(h))
                    }
                    Coefficient::Sin(h) => {
                        h as f64 * omega * product(&self.ca, &self.sa, row, Coefficient::Cos(h))
                    }
                };
            }
        }
        // stick runs after a slip: the anchor's velocity sensitivity
        let mut j = 0;
        while j < n {
            let i = self.anchor[j];
            if !self.stick[j] || i == usize::MAX || self.kin_b[i] == 0.0 {
                j += 1;
                continue;
            }
            j = self.sum_stick_run(j, i);
            let tau_i = TAU * i as f64 * inv_n;
            for (r, c) in self.row_b.iter_mut().zip(&self.layout) {
                *r = omega * basis_rate(*c, tau_i);
            }
            for a in 0..m {
                let w = self.kin_b[i] * inv_n * mean_weight(self.layout[a]) * self.row_a[a];
                for b in 0..m {
                    jac[(a, b)] += w * self.row_b[b];
                }
            }
        }
    }

    /// Forward FFT of the two real series packed in `buf` (`x + i y`), their
    /// spectra into `cf, sf` and `cg, sg` (force and `Ω` derivative), or into
    /// `ca, sa` and `cb, sb` (sensitivities) if `sensitivities`.
    fn spectra(&mut self, sensitivities: bool) {
        self.fwd
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        let (cx, sx, cy, sy) = if sensitivities {
            (&mut self.ca, &mut self.sa, &mut self.cb, &mut self.sb)
        } else {
            (&mut self.cf, &mut self.sf, &mut self.cg, &mut self.sg)
        };
        unpack(&self.buf, cx, sx, cy, sy);
    }

    /// Allocates the work space of dynamic (one-state) friction laws.
    pub(crate) fn enable_dynamic(&mut self) {
        let (n, m) = (self.n_t, self.layout.len());
        self.z = vec![0.0; n];
        self.dz = vec![0.0; n * (m + 1)];
        self.dlam = vec![0.0; n * (m + 1)];
        self.step_gain = vec![0.0; n];
        self.step = vec![[0.0; 6]; n];
        let inv_n = 1.0 / n as f64;
        self.rate = (0..n * m)
            .map(|k| basis_rate(self.layout[k % m], TAU * (k / m) as f64 * inv_n))
            .collect();
    }

    /// Dynamic (one-state) friction law, `ż = r(v, z)` affine in `z` (LuGre),
    /// on the velocity series `v_j = u̇_j + v_belt`: each sample interval is
    /// integrated exactly with `v` frozen at the interval's midpoint
    /// (exponential midpoint rule, second order in `Δt = 2π/(Ω N_t)`, exact in
    /// the stiff sliding limit):
    ///
    /// `z_{j+1} = e^{x} z_j + r₀ Δt φ₁(x)`, `x = r_z Δt`, `φ₁(x) = (e^x − 1)/x`,
    ///
    /// `r₀ = r(v_m, 0)`, `r_z = ∂r/∂z`. The periodic state follows from the
    /// affine period map `z_N = P z_0 + Q`: `z_0 = Q / (1 − P)`; the
    /// sensitivities `∂z_j/∂(U, Ω)` from the same recurrence differentiated.
    /// Fills `f`, `g = ∂λ/∂Ω` and `∂λ_j/∂U` for [`Self::dynamic_jacobian`];
    /// without `sensitivities` only `f` (pass 2, the sensitivities of `z` to
    /// the `m + 1` coefficients and `Ω`, is skipped: a residual evaluation).
    pub(crate) fn dynamic<L: FrictionLaw + ?Sized>(
        &mut self,
        law: &L,
        normal: f64,
        belt: f64,
        omega: f64,
        sensitivities: bool,
    ) -> Result<()> {
        let (n, m) = (self.n_t, self.layout.len());
        let w = m + 1;
        let h = TAU / (omega * n as f64);
        // typical size of z: its steady value in unit-speed sliding
        let zs = law.steady_state(1.0).abs().max(1e-300);
        // step coefficients at the midpoint velocity (`∂r/∂v`, `∂r_z/∂v` only
        // for the sensitivities)
        let coeffs = |v: f64| {
            let st0 = ContactState::sliding(v);
            let r0 = law.state_rate(&st0);
            let p0 = law.partials(&st0);
            let drz = if sensitivities {
                // affine in z: ∂r_z/∂v = (∂r/∂v(v, z_s) − ∂r/∂v(v, 0)) / z_s
                (law.partials(&st0.with_z(zs)).dzdot_dv - p0.dzdot_dv) / zs
            } else {
                0.0
            };
            (r0, p0.dzdot_dz, p0.dzdot_dv, drz)
        };
        // φ₁(x) and φ₁'(x), with series near 0
        // (one `expm1`: e^x = 1 + (e^x − 1))
        let phi = |x: f64| -> (f64, f64, f64) {
            let em1 = x.exp_m1();
            let e = 1.0 + em1;
            if x.abs() < 1e-4 {
                (e, 1.0 + x / 2.0 + x * x / 6.0, 0.5 + x / 3.0 + x * x / 8.0)
            } else {
                (e, em1 / x, (e * x - em1) / (x * x))
            }
        };
        // pass 1: z from z_0 = 0, the period gain P and the periodic z_0
        let mut z = 0.0;
        let mut gain = 1.0;
        for k in 1..=n {
            let (i, j) = (k - 1, k % n);
            let vm = 0.5 * (self.ud[i] + self.ud[j]) + belt;
            let (r0, rz, dr0, drz) = coeffs(vm);
            let (e, p1, dp1) = phi(rz * h);
            z = e * z + r0 * h * p1;
            gain *= e;
            self.step_gain[j] = e;
            // pass 2 reuses the step coefficients
            self.step[j] = [r0, rz, dr0, drz, p1, dp1];
            if j != 0 {
                self.z[j] = z;
            }
        }
        let z0 = if 1.0 - gain > 1e-14 {
            z / (1.0 - gain)
        } else {
            0.0
        };
        let mut cum = 1.0;
        self.z[0] = z0;
        for j in 1..n {
            cum *= self.step_gain[j];
            self.z[j] += cum * z0;
        }
        if let Some(v) = self.z.iter().find(|v| !v.is_finite()) {
            return Err(Error::NoConvergence {
                what: "periodic internal state of a dynamic friction law in the AFT",
                iterations: 1,
                residual: *v,
            });
        }
        if !sensitivities {
            for j in 0..n {
                let st = ContactState::sliding(self.ud[j] + belt).with_z(self.z[j]);
                self.f[j] = normal * law.coefficient(&st);
                self.g[j] = 0.0;
                self.a[j] = 0.0;
                self.b[j] = 0.0;
            }
            return Ok(());
        }
        // pass 2: sensitivities with dz_0 = 0, then the periodic correction
        self.dz[..w].fill(0.0);
        for k in 1..=n {
            let (i, j) = (k - 1, k % n);
            let [r0, rz, dr0, drz, p1, dp1] = self.step[j];
            let e = self.step_gain[j];
            let zi = self.z[i];
            let cx = e * zi + r0 * h * dp1; // ∂z⁺/∂x
            for b in 0..w {
                let (dvm, dh) = if b < m {
                    (
                        0.5 * omega * (self.rate[i * m + b] + self.rate[j * m + b]),
                        0.0,
                    )
                } else {
                    (0.5 * (self.ud[i] + self.ud[j]) / omega, -h / omega)
                };
                let dx = h * drz * dvm + rz * dh;
                let val = e * self.dz[i * w + b] + cx * dx + h * p1 * dr0 * dvm + r0 * p1 * dh;
                if j == 0 {
                    // dz_N⁰ waits in the first row of `dlam` until it is used
                    self.dlam[b] = val;
                } else {
                    self.dz[j * w + b] = val;
                }
            }
        }
        let corr = if 1.0 - gain > 1e-14 {
            1.0 / (1.0 - gain)
        } else {
            0.0
        };
        for b in 0..w {
            self.dz[b] = self.dlam[b] * corr;
        }
        let mut cum = 1.0;
        for j in 1..n {
            cum *= self.step_gain[j];
            for b in 0..w {
                self.dz[j * w + b] += cum * self.dz[b];
            }
        }
        // forces and their sensitivities at the samples
        for j in 0..n {
            let v = self.ud[j] + belt;
            let st = ContactState::sliding(v).with_z(self.z[j]);
            let p = law.partials(&st);
            self.f[j] = normal * law.coefficient(&st);
            for b in 0..w {
                let dv = if b < m {
                    omega * self.rate[j * m + b]
                } else {
                    self.ud[j] / omega
                };
                self.dlam[j * w + b] = normal * (p.df_dv * dv + p.df_dz * self.dz[j * w + b]);
            }
            self.g[j] = self.dlam[j * w + m];
            self.a[j] = 0.0;
            self.b[j] = 0.0;
        }
        Ok(())
    }

    /// Jacobian `∂F_A/∂U_B` of a dynamic law from the sensitivities of
    /// [`Self::dynamic`] (one forward FFT per pair of columns).
    pub(crate) fn dynamic_jacobian(&mut self, jac: &mut DMatrix<f64>) {
        let (n, m) = (self.n_t, self.layout.len());
        let w = m + 1;
        let mut b = 0;
        while b < m {
            let b2 = (b + 1).min(m - 1);
            for j in 0..n {
                let y = if b2 != b { self.dlam[j * w + b2] } else { 0.0 };
                self.buf[j] = Complex::new(self.dlam[j * w + b], y);
            }
            self.spectra(false);
            for (i, &row) in self.layout.iter().enumerate() {
                jac[(i, b)] = product(&self.cf, &self.sf, row, Coefficient::Mean);
                if b2 != b {
                    jac[(i, b2)] = product(&self.cg, &self.sg, row, Coefficient::Mean);
                }
            }
            b += 2;
        }
    }

    /// Time series `u_j`, `u̇_j` of the coefficients `coef` (one inverse FFT of
    /// `u + i u̇`). Time derivative in physical time: `d/dt = Ω d/dτ`.
    pub(crate) fn synthesize(&mut self, coef: &[f64], omega: f64) {
        let n = self.n_t;
        self.buf.fill(Complex::new(0.0, 0.0));
        for (c, &v) in self.layout.iter().zip(coef) {
            match *c {
                Coefficient::Mean => self.buf[0] += Complex::new(v, 0.0),
                Coefficient::Cos(h) => {
                    // u: v/2 (e^{ihτ} + e^{−ihτ}); u̇ = −hΩ v sin hτ: i·(ihΩv/2) e^{ihτ} + c.c.
                    let w = h as f64 * omega * 0.5 * v;
                    self.buf[h] +=
                        Complex::new(0.5 * v, 0.0) + Complex::new(0.0, 1.0) * Complex::new(0.0, w);
                    self.buf[n - h] +=
                        Complex::new(0.5 * v, 0.0) + Complex::new(0.0, 1.0) * Complex::new(0.0, -w);
                }
                Coefficient::Sin(h) => {
                    // u: v sin hτ = (−iv/2) e^{ihτ} + c.c.; u̇ = hΩ v cos hτ
                    let w = h as f64 * omega * 0.5 * v;
                    self.buf[h] +=
                        Complex::new(0.0, -0.5 * v) + Complex::new(0.0, 1.0) * Complex::new(w, 0.0);
                    self.buf[n - h] +=
                        Complex::new(0.0, 0.5 * v) + Complex::new(0.0, 1.0) * Complex::new(w, 0.0);
                }
            }
        }
        self.inv
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        for (j, z) in self.buf.iter().enumerate() {
            self.u[j] = z.re;
            self.ud[j] = z.im;
        }
    }

    /// Coefficients of `f` into `out` and, if asked, of `g` (the `Ω` derivative) into `out_g`.
    pub(crate) fn project_force(&mut self, out: &mut [f64], out_g: Option<&mut [f64]>) {
        for (z, (f, g)) in self.buf.iter_mut().zip(self.f.iter().zip(&self.g)) {
            *z = Complex::new(*f, *g);
        }
        self.spectra(false);
        for (o, c) in out.iter_mut().zip(&self.layout) {
            *o = product(&self.cf, &self.sf, *c, Coefficient::Mean);
        }
        if let Some(og) = out_g {
            for (o, c) in og.iter_mut().zip(&self.layout) {
                *o = product(&self.cg, &self.sg, *c, Coefficient::Mean);
            }
        }
    }

    /// Jacobian `∂F_A/∂U_B` of the memoryless force (from `a`, `b`) into `jac`
    /// (`m × m`, overwritten); if `jac_v` is given, also `∂F_A/∂V_B`, the
    /// derivative with respect to the coefficients `V` of a velocity
    /// perturbation (Hill's method).
    pub(crate) fn jacobian(
        &mut self,
        omega: f64,
        jac: &mut DMatrix<f64>,
        jac_v: Option<&mut DMatrix<f64>>,
    ) {
        for (z, (a, b)) in self.buf.iter_mut().zip(self.a.iter().zip(&self.b)) {
            *z = Complex::new(*a, *b);
        }
        self.spectra(true);
        for (i, &row) in self.layout.iter().enumerate() {
            for (k, &col) in self.layout.iter().enumerate() {
                // ∂u̇/∂U_B: cos kτ → −kΩ sin kτ, sin kτ → kΩ cos kτ
                let vel = match col {
                    Coefficient::Mean => 0.0,
                    Coefficient::Cos(h) => {
                        -(h as f64) * omega * product(&self.cb, &self.sb, row, Coefficient::Sin(h))
                    }
                    Coefficient::Sin(h) => {
                        h as f64 * omega * product(&self.cb, &self.sb, row, Coefficient::Cos(h))
                    }
                };
                jac[(i, k)] = product(&self.ca, &self.sa, row, col) + vel;
            }
        }
        if let Some(jv) = jac_v {
            for (i, &row) in self.layout.iter().enumerate() {
                for (k, &col) in self.layout.iter().enumerate() {
                    jv[(i, k)] = product(&self.cb, &self.sb, row, col);
                }
            }
        }
    }

    /// Jenkins element (spring `k_t` in series with a Coulomb slider of limit
    /// force `f_s`) on the series `u`: marches the period from the slider at
    /// `s = 0` until the slider position repeats over a whole period (at most
    /// [`MAX_SWEEPS`] sweeps); fills `f`, `a = k_t·[stick]`, `b = g = 0`.
    pub(crate) fn jenkins(&mut self, k_t: f64, f_s: f64) -> Result<()> {
        let n = self.n_t;
        let scale = self.u.iter().fold(f_s / k_t, |m, v| m.max(v.abs()));
        let mut s = 0.0;
        let mut anchor = usize::MAX;
        for _ in 0..MAX_SWEEPS {
            let s_start = s;
            let anchor_start = anchor;
            for j in 0..n {
                let trial = k_t * (self.u[j] - s);
                if trial.abs() >= f_s {
                    let lam = f_s.copysign(trial);
                    self.f[j] = lam;
                    s = self.u[j] - lam / k_t;
                    anchor = j;
                    self.stick[j] = false;
                } else {
                    self.f[j] = trial;
                    self.stick[j] = true;
                }
                self.anchor[j] = anchor;
            }
            // the state at the end of the sweep is the state it started from:
            // the next sweep would repeat this one, the series is periodic
            if anchor == anchor_start && (s - s_start).abs() <= 1e-12 * scale {
                for j in 0..n {
                    self.a[j] = if self.stick[j] { k_t } else { 0.0 };
                    self.b[j] = 0.0;
                    self.g[j] = 0.0;
                }
                return Ok(());
            }
        }
        Err(Error::NoConvergence {
            what: "Jenkins element in the AFT (periodic slider state)",
            iterations: MAX_SWEEPS,
            residual: (s / scale).abs(),
        })
    }

    /// Replaces the Jenkins force series by its derivative with respect to a
    /// factor `s` on the limit force `s f_s0`: `±f_s0` in slip and, in stick
    /// after the slip at sample `i`, the value at `i` (the slider carries it);
    /// zero in the virgin stick.
    pub(crate) fn jenkins_load_sensitivity(&mut self, f_s0: f64) {
        for j in 0..self.n_t {
            let i = if self.stick[j] { self.anchor[j] } else { j };
            // an anchor is a slip sample: its sign survives the overwrite
            self.f[j] = if i == usize::MAX {
                0.0
            } else {
                f_s0.copysign(self.f[i])
            };
            self.g[j] = 0.0;
        }
    }

    /// Adds the slider-memory term of the Jenkins Jacobian to `jac`: in stick
    /// after the slip at sample `i`, `λ_j = k_t (u_j − u_i) ± f_s`, so
    /// `∂λ_j/∂U_B` carries `−k_t φ_B(τ_i)`.
    pub(crate) fn jenkins_memory(&mut self, k_t: f64, jac: &mut DMatrix<f64>) {
        let n = self.n_t;
        let m = self.layout.len();
        let inv_n = 1.0 / n as f64;
        let mut j = 0;
        while j < n {
            let i = self.anchor[j];
            if !self.stick[j] || i == usize::MAX {
                j += 1;
                continue;
            }
            // run of stick samples with the same anchor
            j = self.sum_stick_run(j, i);
            let tau_i = TAU * i as f64 * inv_n;
            for (r, c) in self.row_b.iter_mut().zip(&self.layout) {
                *r = basis(*c, tau_i);
            }
            for a in 0..m {
                let w = k_t * inv_n * mean_weight(self.layout[a]) * self.row_a[a];
                for b in 0..m {
                    jac[(a, b)] -= w * self.row_b[b];
                }
            }
        }
    }
}

impl Aft {
    /// Sums the basis `φ_A(τ_j)` over the run of stick samples from `j` whose
    /// anchor is `i` into `row_a`; returns the sample after the run.
    fn sum_stick_run(&mut self, mut j: usize, i: usize) -> usize {
        let n = self.n_t;
        let inv_n = 1.0 / n as f64;
        self.row_a.fill(0.0);
        while j < n && self.stick[j] && self.anchor[j] == i {
            let tau = TAU * j as f64 * inv_n;
            for (r, c) in self.row_a.iter_mut().zip(&self.layout) {
                *r += basis(*c, tau);
            }
            j += 1;
        }
        j
    }
}

/// `c_A`: 1 for the mean, 2 for a cosine or sine coefficient.
#[inline]
fn mean_weight(c: Coefficient) -> f64 {
    match c {
        Coefficient::Mean => 1.0,
        _ => 2.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An AFT of `n` samples (harmonics 0..=1) with the DLFT work space and
    /// the prediction `Ũ_j = 3 sin τ_j` (velocity `3 cos τ_j`, `Ω = 1`).
    fn sine_aft(n: usize) -> Aft {
        let layout = vec![Coefficient::Mean, Coefficient::Cos(1), Coefficient::Sin(1)];
        let mut aft = Aft::new(layout, 1, n);
        aft.enable_dlft_kinetic();
        for j in 0..n {
            let tau = TAU * j as f64 / n as f64;
            aft.u[j] = 3.0 * tau.sin();
            aft.ud[j] = 3.0 * tau.cos();
        }
        aft.keep_velocity();
        aft
    }

    /// Kinetic force `0.6` in the slip direction, static limit 1, `ε = 1`.
    fn kinetic(_v: f64, d: f64) -> (f64, f64) {
        (0.6 * d, 0.0)
    }

    #[test]
    fn the_free_marchs_own_set_passes_its_tests_with_the_periodic_slider() {
        // the free march slips at sample 0 (a positive slip that started in
        // the previous period); frozen on its own set, the march must give
        // the same forces and no sample may break the free tests. (Tests that
        // took the slider as 0 at the first slip sample instead of its
        // periodic value would see λ_pre = Ũ_0 = 0 there, below the kinetic
        // 0.6: a violation of 0.6.)
        let n = 64;
        let mut aft = sine_aft(n);
        aft.dlft_kinetic(1.0, 1.0, 1.0, None, kinetic).unwrap();
        let set = aft.set.clone();
        let f = aft.f.clone();
        assert_ne!(set[0], 0, "the case must slip at the first sample");
        assert!(set.contains(&0) && set.iter().any(|&c| c < 0));
        aft.dlft_kinetic(1.0, 1.0, 1.0, Some(&set), kinetic)
            .unwrap();
        for (j, (a, b)) in aft.f.iter().zip(&f).enumerate() {
            assert!((a - b).abs() < 1e-14, "sample {j}");
        }
        assert!(aft.set_violation <= 1e-12, "{}", aft.set_violation);
        assert_eq!(aft.set_next, set);
    }

    #[test]
    fn a_breakaway_sample_slips_at_the_static_limit_and_needs_it() {
        // the onset sample of the free march's positive slip run frozen as a
        // breakaway (+2): its force is the static limit +1 and the slider
        // moves to Ũ_j − 1/ε; it passes (λ_pre ≥ f_s there, the free march
        // broke loose); the same code one sample earlier, where the
        // free march stuck (λ_pre < f_s), breaks the tests by f_s − λ_pre
        let n = 64;
        let mut aft = sine_aft(n);
        aft.dlft_kinetic(1.0, 1.0, 1.0, None, kinetic).unwrap();
        let free = aft.set.clone();
        let onset = (1..n).find(|&j| free[j] == 1 && free[j - 1] == 0).unwrap();
        let mut set = free.clone();
        set[onset] = 2;
        aft.dlft_kinetic(1.0, 1.0, 1.0, Some(&set), kinetic)
            .unwrap();
        assert_eq!(aft.f[onset], 1.0);
        assert!(aft.set_violation <= 1e-12, "{}", aft.set_violation);
        // the next sample slips on at the kinetic force from that slider
        assert!((aft.f[onset + 1] - 0.6).abs() < 1e-14);
        let mut early = free.clone();
        early[onset - 1] = 2;
        aft.dlft_kinetic(1.0, 1.0, 1.0, Some(&early), kinetic)
            .unwrap();
        // the slider before the onset: the last negative slip sample's
        let last_neg = (0..onset).rev().find(|&j| free[j] == -1).unwrap();
        let s = aft.u[last_neg] + 0.6;
        let trial = aft.u[onset - 1] - s;
        assert!(trial < 1.0);
        assert!((aft.set_violation - (1.0 - trial)).abs() < 1e-12);
        assert_eq!(aft.set_next[onset - 1], 0);
    }
}

//! Mistuning of the 30-blade disk as a **seed ensemble**, calibrated on the
//! experimental pair splits of Table 1 (sec. 3.2 of the paper).
//!
//! **Pattern** of draw `id`: blade natural frequencies
//! `Ω_i/Ω = 1 + a·u_i`, `u_i` uniform in `[−1, 1]`, drawn from
//! `sweep::task_rng(SEED, id)` (reproducible per draw, independent of order
//! and thread).
//!
//! **Pair split** of nodal diameter `n`: the two lowest modes whose dominant
//! spatial harmonic is `n` (`analysis::modal`, as an experimentalist would
//! identify them by their shapes), `(f_hi − f_lo)/((f_hi + f_lo)/2)`. The
//! open-contact modes have the residual coupling κ_open, the bonded ones the
//! bonded stiffness κ_bonded (the linear limits of sec. 3.2).
//!
//! **Calibration**: the amplitude `a` is bisected so that the *median* open
//! 1-ND split of [`CALIBRATION_DRAWS`] draws equals the experiment's
//! `(37.71 − 37.34)/37.525 = 0.986 %` (the one split of Table 1 measured with
//! open contacts, i.e. of the blades themselves). First-order perturbation
//! theory is the oracle of the split: for stiffness mistuning
//! `Ω_i² = Ω²(1 + δ_i)` the `n`-ND pair of the tuned ring splits by
//! `Δλ = 2Ω²|δ̂_{2n}|`, `δ̂_k = (1/N) Σ_i δ_i e^{−2πi k i/N}` (the pair's
//! degenerate subspace `e^{±2πi n i/N}` is coupled by the `2n` harmonic of
//! the perturbation), see the unit test.

use std::f64::consts::TAU;

use stickslip::analysis::modal::{modes, Mode};
use stickslip::presets::{self, BLADES};
use stickslip::sweep::task_rng;
use stickslip::system::Topology;

use super::Result;

/// Seed of the ensemble (draw `id` uses `task_rng(SEED, id)`).
pub const SEED: u64 = 0x15_2018;
/// Draws of the calibration (cheap: linear modal analysis only).
pub const CALIBRATION_DRAWS: usize = 200;

/// Experimental relative pair split of Table 1: `(f_hi − f_lo)/mean`.
pub fn experimental_split(open: bool, nd: usize) -> Option<f64> {
    let rows: Vec<f64> = presets::PAPER_TABLE1
        .iter()
        .filter(|r| r.0 == nd)
        .map(|r| if open { r.1 } else { r.3 })
        .filter(|f| f.is_finite())
        .collect();
    match rows[..] {
        [a, b] => Some((a - b).abs() / (0.5 * (a + b))),
        _ => None,
    }
}

/// Blade frequency pattern of draw `id` at amplitude `a`.
pub fn pattern(amplitude: f64, id: usize) -> [f64; BLADES] {
    let mut rng = task_rng(SEED, id);
    std::array::from_fn(|_| 1.0 + amplitude * rng.uniform(-1.0, 1.0))
}

/// Relative split of the lowest two modes of dominant harmonic `nd`.
pub fn pair_split(modes: &[Mode], nd: usize) -> Option<f64> {
    let f: Vec<f64> = modes
        .iter()
        .filter(|m| m.nodal_diameter == nd)
        .take(2)
        .map(|m| m.frequency)
        .collect();
    match f[..] {
        [a, b] => Some((b - a).abs() / (0.5 * (a + b))),
        _ => None,
    }
}

/// The three splits of one pattern: open 1 ND, bonded 1 ND, bonded 2 ND.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Splits {
    /// Open contacts, 1 ND.
    pub open1: Option<f64>,
    /// Bonded contacts, 1 ND.
    pub bonded1: Option<f64>,
    /// Bonded contacts, 2 ND.
    pub bonded2: Option<f64>,
}

/// Splits of one blade-frequency pattern.
pub fn splits(freqs: &[f64; BLADES]) -> Result<Splits> {
    let open = modes(freqs, &[presets::kappa_open(); BLADES], Topology::Cyclic)?;
    let bonded = modes(freqs, &[presets::kappa_bonded(); BLADES], Topology::Cyclic)?;
    Ok(Splits {
        open1: pair_split(&open, 1),
        bonded1: pair_split(&bonded, 1),
        bonded2: pair_split(&bonded, 2),
    })
}

/// Quantile `q ∈ [0, 1]` of `v` (linear interpolation between order
/// statistics; NaN entries dropped; `None` if empty).
pub fn quantile(v: &[f64], q: f64) -> Option<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let x = q.clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    Some(if i + 1 < s.len() {
        s[i] * (1.0 - f) + s[i + 1] * f
    } else {
        s[i]
    })
}

/// Median open 1-ND split of draws `0..draws` at amplitude `a`.
pub fn median_open_split(amplitude: f64, draws: usize) -> Result<f64> {
    let mut v = Vec::with_capacity(draws);
    for id in 0..draws {
        if let Some(s) = splits(&pattern(amplitude, id))?.open1 {
            v.push(s);
        }
    }
    quantile(&v, 0.5).ok_or_else(|| "no 1-ND pair identified".into())
}

/// The amplitude `a` whose median open 1-ND split over `draws` draws equals
/// `target`, by bisection on `[10⁻⁵, 0.3]` (40 halvings).
pub fn calibrate(target: f64, draws: usize) -> Result<f64> {
    let (mut lo, mut hi) = (1e-5, 0.3);
    if median_open_split(lo, draws)? > target || median_open_split(hi, draws)? < target {
        return Err(
            format!("target split {target} not bracketed by amplitudes [{lo}, {hi}]").into(),
        );
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if median_open_split(mid, draws)? < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Participation ratio of the contact powers, `(Σ P_j)² / (N Σ P_j²)`:
/// 1 when every contact dissipates the same, `1/N` when one contact does it all.
pub fn participation(power: &[f64]) -> f64 {
    let s: f64 = power.iter().sum();
    let s2: f64 = power.iter().map(|p| p * p).sum();
    if s2 > 0.0 {
        s * s / (power.len() as f64 * s2)
    } else {
        1.0
    }
}

/// First-order split `2|δ̂_{2n}|/λ_n` of the eigenvalue, as a relative
/// frequency split `Δλ/(2λ_n)`, for stiffness mistuning `δ_i` of the tuned
/// ring with coupling `k` (the test oracle).
pub fn first_order_split(delta: &[f64], n: usize, k: f64) -> f64 {
    let nb = delta.len();
    let (mut re, mut im) = (0.0, 0.0);
    for (i, d) in delta.iter().enumerate() {
        let th = TAU * (2 * n * i) as f64 / nb as f64;
        re += d * th.cos();
        im -= d * th.sin();
    }
    let hat = (re * re + im * im).sqrt() / nb as f64;
    let s = (std::f64::consts::PI * n as f64 / nb as f64).sin();
    let lambda = 1.0 + 4.0 * k * s * s;
    2.0 * hat / (2.0 * lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The split of the modal analysis against first-order perturbation
    /// theory, for a small random stiffness mistuning (bonded ring: pairs well
    /// separated).
    #[test]
    fn split_matches_perturbation_theory() {
        let mut rng = task_rng(7, 0);
        let delta: Vec<f64> = (0..BLADES).map(|_| 1e-4 * rng.uniform(-1.0, 1.0)).collect();
        let freqs: [f64; BLADES] = std::array::from_fn(|i| (1.0 + delta[i]).sqrt());
        let k = presets::kappa_bonded();
        let m = modes(&freqs, &[k; BLADES], Topology::Cyclic).unwrap();
        for n in [1, 2] {
            let got = pair_split(&m, n).unwrap();
            let want = first_order_split(&delta, n, k);
            assert!((got - want).abs() < 1e-2 * want, "{n} ND: {got} vs {want}");
        }
        let open = experimental_split(true, 1).unwrap();
        assert!((open - 0.37 / 37.525).abs() < 1e-12);
        assert_eq!(experimental_split(true, 2), None);
        assert!((participation(&[1.0; 4]) - 1.0).abs() < 1e-15);
        assert!((participation(&[1.0, 0.0, 0.0, 0.0]) - 0.25).abs() < 1e-15);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), Some(2.0));
    }
}

//! The multirate RODAS4 prototype of issue 16 (`examples/support/multirate.rs`,
//! Savcenco, Hundsdorfer & Verwer, BIT 47 (2007) 137–155): a fast and slow
//! decoupled oscillators against their closed form, the window right-hand side
//! and Jacobian against the library chain's, and B30 against a tight
//! global-step reference.

#[path = "../examples/support/multirate.rs"]
mod multirate;

use multirate::{MultirateRodas4, MultirateSettings, Windowed, WindowedChain};
use nalgebra::DMatrix;
use stickslip::prelude::*;
use stickslip::system::{Chain, ChainJacobian, ChainParams, JacobianStructure};

/// Uncoupled damped oscillators `ẍ_i + 2ζω_i ẋ_i + ω_i² x_i = 0`, one per
/// cell, state `(x_i, v_i)`, an open "chain" with no coupling.
struct Oscillators {
    omega: Vec<f64>,
    zeta: f64,
}

impl Oscillators {
    /// `x(0) = 1, v(0) = 0`: `x = e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t)`,
    /// `v = −(ω²/ω_d) e^{−ζωt} sin ω_d t`, `ω_d = ω√(1 − ζ²)`.
    fn exact(&self, t: f64) -> Vec<f64> {
        let mut y = Vec::new();
        for &w in &self.omega {
            let wd = w * (1.0 - self.zeta * self.zeta).sqrt();
            let decay = (-self.zeta * w * t).exp();
            y.push(decay * ((wd * t).cos() + self.zeta * w / wd * (wd * t).sin()));
            y.push(-(w * w / wd) * decay * (wd * t).sin());
        }
        y
    }
    fn cell_rhs(&self, i: usize, x: f64, v: f64) -> (f64, f64) {
        let w = self.omega[i];
        (v, -w * w * x - 2.0 * self.zeta * w * v)
    }
}

impl OdeSystem for Oscillators {
    fn dim(&self) -> usize {
        2 * self.omega.len()
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        for i in 0..self.omega.len() {
            let (a, b) = self.cell_rhs(i, y[2 * i], y[2 * i + 1]);
            dy[2 * i] = a;
            dy[2 * i + 1] = b;
        }
    }
}

impl OdeJacobian for Oscillators {
    fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) {
        jac.fill(0.0);
        for (i, &w) in self.omega.iter().enumerate() {
            jac[(2 * i, 2 * i + 1)] = 1.0;
            jac[(2 * i + 1, 2 * i)] = -w * w;
            jac[(2 * i + 1, 2 * i + 1)] = -2.0 * self.zeta * w;
        }
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::BlockTridiagonal {
            block: 2,
            blocks: self.omega.len(),
            cyclic: false,
        }
    }
    fn chain_jacobian(&self, _t: f64, _y: &[f64], jac: &mut ChainJacobian) -> bool {
        jac.fill_zero();
        for (r, &w) in jac.rows_mut().iter_mut().zip(&self.omega) {
            r.x_v = 1.0;
            r.v_x = -w * w;
            r.v_v = -2.0 * self.zeta * w;
        }
        true
    }
}

impl Windowed for Oscillators {
    fn cells(&self) -> usize {
        self.omega.len()
    }
    fn stride(&self) -> usize {
        2
    }
    fn cyclic(&self) -> bool {
        false
    }
    fn rhs_window(&self, _t: f64, first: usize, y: &[f64], dy: &mut [f64]) {
        for c in 0..dy.len() / 2 {
            let (a, b) = self.cell_rhs(first + c, y[2 * (c + 1)], y[2 * (c + 1) + 1]);
            dy[2 * c] = a;
            dy[2 * c + 1] = b;
        }
    }
    fn jacobian_window(&self, _t: f64, first: usize, _y: &[f64], jac: &mut ChainJacobian) {
        jac.fill_zero();
        for (c, r) in jac.rows_mut().iter_mut().enumerate() {
            let w = self.omega[first + c];
            r.x_v = 1.0;
            r.v_x = -w * w;
            r.v_v = -2.0 * self.zeta * w;
        }
    }
    fn cell_kink(&self, _i: usize, _t0: f64, _t1: f64) -> Option<f64> {
        None
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// One fast oscillator (ω = 20) among eight slow ones (ω = 1): the fast cell
/// (and its buffer) is refined, the slow ones stay on the long global step,
/// and every cell matches the closed form.
#[test]
fn fast_and_slow_oscillators_match_the_closed_form_with_local_substeps() {
    let mut omega = vec![1.0; 9];
    omega[4] = 20.0;
    let sys = Oscillators { omega, zeta: 0.02 };
    let y0 = sys.exact(0.0);
    let t1 = 10.0;
    let tol = Tolerances::new(1e-6, 1e-9).unwrap();
    let mut set = MultirateSettings::new(tol);
    set.max_refined = 0.8;
    let mut mr = MultirateRodas4::new(set);
    let y = mr.solve(&sys, &y0, 0.0, t1).unwrap();
    let exact = sys.exact(t1);
    let err = max_abs_diff(&y, &exact);
    let mr_stats = mr.stats;
    set.refine = false;
    let mut global = MultirateRodas4::new(set);
    let yg = global.solve(&sys, &y0, 0.0, t1).unwrap();
    let err_g = max_abs_diff(&yg, &exact);
    eprintln!(
        "multirate {mr_stats:?} error {err:.2e}; global {:?} error {err_g:.2e}",
        global.stats
    );
    // the slow cells alone (cells 0..=2 and 6..=8, never in the window)
    let slow: Vec<usize> = [0, 1, 2, 6, 7, 8]
        .iter()
        .flat_map(|&i| [2 * i, 2 * i + 1])
        .collect();
    let err_slow = slow
        .iter()
        .map(|&c| (y[c] - exact[c]).abs())
        .fold(0.0, f64::max);
    let err_fast = (8..10).map(|c| (y[c] - exact[c]).abs()).fold(0.0, f64::max);
    assert!(err_fast < 1e-4, "fast cell error {err_fast:e}");
    assert!(err_slow < 1e-4, "slow cells error {err_slow:e}");
    // the global step is the slow cells' one: far fewer global steps than the
    // single-rate RODAS4 of the same code, the fast cell in local substeps
    assert!(mr_stats.refined_steps > 0 && mr_stats.windows >= mr_stats.refined_steps);
    assert!(
        3 * mr_stats.accepted < global.stats.accepted,
        "{} global steps against {} single-rate",
        mr_stats.accepted,
        global.stats.accepted
    );
    assert!(mr_stats.local_accepted > 3 * mr_stats.accepted);
    // a window is cells 3..=5: three cells per local attempt
    assert_eq!(
        mr_stats.local_cell_attempts,
        3 * (mr_stats.local_accepted + mr_stats.local_rejected)
    );
    // and the multirate result is as accurate as the single-rate one (within 10×)
    assert!(err < 10.0 * err_g.max(1e-9), "{err:e} vs {err_g:e}");
}

fn b30(n: usize, coupling: f64) -> WindowedChain<LuGre> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap(), 1e4, 100.0, 0.0).unwrap();
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, n, 1).unwrap();
    let params = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling,
    };
    WindowedChain {
        chain: Chain::cyclic(n, law, wave, params).unwrap(),
    }
}

/// A state with every contact in a different regime (pseudo-random, fixed).
fn scrambled(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let u = ((i as f64 + 1.0) * 0.754_877_666).fract() - 0.5;
            match i % 3 {
                0 => 0.3 * u,
                1 => 0.2 * u,
                _ => 2e-5 * u,
            }
        })
        .collect()
}

/// The window right-hand side and Jacobian against the library chain's full
/// ones: with the true neighbours in the halo, the window's `F` equals the
/// chain's `F` on those cells, and its Jacobian the chain form's rows with
/// the halo columns left out (windows inside, across the wrap and of one cell).
#[test]
fn window_rhs_and_jacobian_equal_the_chain_ones() {
    let n = 12;
    let sys = b30(n, 0.3);
    let s = 3;
    let y = scrambled(s * n);
    let t = 3.7;
    let mut full = vec![0.0; s * n];
    sys.rhs(t, &y, &mut full);
    let mut cj = ChainJacobian::new(s, n, true).unwrap();
    assert!(sys.chain_jacobian(t, &y, &mut cj));
    for (first, m) in [(3, 4), (10, 5), (0, 1), (11, 1), (5, 11)] {
        let mut buf = vec![0.0; s * (m + 2)];
        for c in 0..m + 2 {
            let i = (first + n + c - 1) % n;
            buf[s * c..s * (c + 1)].copy_from_slice(&y[s * i..s * (i + 1)]);
        }
        let mut dy = vec![0.0; s * m];
        sys.rhs_window(t, first, &buf, &mut dy);
        let mut wj = ChainJacobian::new(s, m, false).unwrap();
        sys.jacobian_window(t, first, &buf, &mut wj);
        for c in 0..m {
            let i = (first + c) % n;
            for q in 0..s {
                let (a, b) = (dy[s * c + q], full[s * i + q]);
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "F window ({first},{m}) cell {c}"
                );
            }
            let (mut want, got) = (cj.rows()[i], wj.rows()[c]);
            if c == 0 {
                (want.v_xp, want.v_vp, want.v_zp) = (0.0, 0.0, 0.0);
            }
            if c == m - 1 {
                (want.v_xn, want.v_vn, want.z_vn) = (0.0, 0.0, 0.0);
            }
            for (g, w) in [
                (got.x_v, want.x_v),
                (got.v_x, want.v_x),
                (got.v_v, want.v_v),
                (got.v_z, want.v_z),
                (got.v_xn, want.v_xn),
                (got.v_vn, want.v_vn),
                (got.v_xp, want.v_xp),
                (got.v_vp, want.v_vp),
                (got.v_zp, want.v_zp),
                (got.z_v, want.z_v),
                (got.z_z, want.z_z),
                (got.z_vn, want.z_vn),
            ] {
                assert!(
                    (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                    "J window ({first},{m}) cell {c}: {g} vs {w}"
                );
            }
        }
    }
}

/// The per-cell kinks are the running wave's: their earliest equals the
/// excitation's next kink.
#[test]
fn cell_kinks_are_the_running_wave_kinks() {
    let sys = b30(30, 0.0);
    for &t in &[0.0, 0.1, 1.234, 17.5] {
        let first = (0..30)
            .filter_map(|i| sys.cell_kink(i, t, f64::INFINITY))
            .fold(f64::INFINITY, f64::min);
        let want = sys.chain.excitation().next_kink(t).unwrap();
        assert!(
            (first - want).abs() <= 1e-12 * want.max(1.0),
            "{first} vs {want}"
        );
    }
}

/// B30 (30 blades, LuGre, the running wave with its 60 pulse edges per
/// period) on [0, 20]: the multirate result against the library's RODAS4 at
/// rtol 1e-10 within the error of the library's RODAS4 at the same tolerance
/// (×10), with the pulse edges handled in windows.
#[test]
fn b30_multirate_matches_a_tight_global_step_reference() {
    let n = 30;
    let sys = b30(n, 0.0);
    let y0 = sys.rest_state();
    let t1 = 20.0;
    let opts = SolveOptions::new(Output::Final);
    let mut tight = Rodas4::new(Tolerances::new(1e-10, 1e-13).unwrap());
    let reference = solve(&sys, &mut tight, &y0, (0.0, t1), &opts).unwrap();
    let reference = reference.last_state().unwrap().to_vec();
    let scale = reference.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let tol = Tolerances::new(1e-6, 1e-9).unwrap();
    let mut lib = Rodas4::new(tol);
    let y_lib = solve(&sys, &mut lib, &y0, (0.0, t1), &opts).unwrap();
    let err_lib = max_abs_diff(y_lib.last_state().unwrap(), &reference) / scale;
    let mut mr = MultirateRodas4::new(MultirateSettings::new(tol));
    let y = mr.solve(&sys, &y0, 0.0, t1).unwrap();
    let err = max_abs_diff(&y, &reference) / scale;
    eprintln!(
        "multirate {:?} error {err:.2e}; library Rodas4 {:?} error {err_lib:.2e}",
        mr.stats, y_lib.stats
    );
    assert!(err < 10.0 * err_lib, "{err:e} vs {err_lib:e}");
    assert!(err < 1e-5);
    // every pulse edge inside a global step is refined: about 2N per period
    assert!(mr.stats.windows as f64 > 0.5 * 2.0 * n as f64 * t1 / std::f64::consts::TAU);
}

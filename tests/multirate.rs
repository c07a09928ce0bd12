//! The multirate RODAS4 of the library (`integrate::MultirateRodas4`,
//! Savcenco, Hundsdorfer & Verwer, BIT 47 (2007) 137–155) and the window
//! interface of the chains (`system::OdeWindow`): fast and slow decoupled
//! oscillators against their closed form, the window right-hand side and
//! Jacobian against the full chain's (cyclic and open, run-time and
//! compile-time size), the per-blade kinks against the running wave's, B30
//! against a tight global-step reference, and bad options and inputs as
//! errors.

use nalgebra::DMatrix;
use stickslip::excitation::Excitation;
use stickslip::integrate::{MultirateOptions, MultirateRodas4, MultirateStats};
use stickslip::prelude::*;
use stickslip::system::{
    Chain, ChainJacobian, ChainParams, JacobianStructure, OdeWindow, Topology,
};
use stickslip::Error;

/// Uncoupled damped oscillators `ẍ_i + 2ζω_i ẋ_i + ω_i² x_i = 0`, one per
/// cell, state `(x_i, v_i)`, an open "chain" with no coupling. `dense`
/// reports a dense Jacobian structure (a system the multirate step cannot take).
struct Oscillators {
    omega: Vec<f64>,
    zeta: f64,
    dense: bool,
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
        if self.dense {
            return JacobianStructure::Dense;
        }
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

impl OdeWindow for Oscillators {
    fn cells(&self) -> usize {
        self.omega.len()
    }
    fn cell_states(&self) -> usize {
        2
    }
    fn topology(&self) -> Topology {
        Topology::Open
    }
    fn rhs_window(&self, _t: f64, first: usize, y: &[f64], dy: &mut [f64]) {
        for c in 0..dy.len() / 2 {
            let (a, b) = self.cell_rhs(first + c, y[2 * (c + 1)], y[2 * (c + 1) + 1]);
            dy[2 * c] = a;
            dy[2 * c + 1] = b;
        }
    }
    fn jacobian_window(&self, _t: f64, first: usize, _y: &[f64], jac: &mut ChainJacobian) -> bool {
        jac.fill_zero();
        for (c, r) in jac.rows_mut().iter_mut().enumerate() {
            let w = self.omega[first + c];
            r.x_v = 1.0;
            r.v_x = -w * w;
            r.v_v = -2.0 * self.zeta * w;
        }
        true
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

fn tol() -> Tolerances {
    Tolerances::new(1e-6, 1e-9).unwrap()
}

/// One fast oscillator (ω = 20) among eight slow ones (ω = 1): the fast cell
/// (and its buffer) is refined, the slow ones stay on the long global step,
/// and every cell matches the closed form.
#[test]
fn fast_and_slow_oscillators_match_the_closed_form_with_local_substeps() {
    let mut omega = vec![1.0; 9];
    omega[4] = 20.0;
    let sys = Oscillators {
        omega,
        zeta: 0.02,
        dense: false,
    };
    let y0 = sys.exact(0.0);
    let t1 = 10.0;
    let opts = MultirateOptions {
        max_refined: 0.8,
        ..MultirateOptions::new(tol())
    };
    let mut mr = MultirateRodas4::new(opts).unwrap();
    let y = mr.solve(&sys, &y0, 0.0, t1).unwrap().to_vec();
    let exact = sys.exact(t1);
    let err = max_abs_diff(&y, &exact);
    let mr_stats = mr.stats();
    let mut global = MultirateRodas4::new(MultirateOptions {
        refine: false,
        ..opts
    })
    .unwrap();
    let yg = global.solve(&sys, &y0, 0.0, t1).unwrap().to_vec();
    let err_g = max_abs_diff(&yg, &exact);
    eprintln!(
        "multirate {mr_stats:?} error {err:.2e}; global {:?} error {err_g:.2e}",
        global.stats()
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
        3 * mr_stats.accepted < global.stats().accepted,
        "{} global steps against {} single-rate",
        mr_stats.accepted,
        global.stats().accepted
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

/// `init` + `step` until the end gives `solve`'s result bit for bit.
#[test]
fn stepping_equals_solve() {
    let sys = b30(30, 0.0);
    let y0 = sys.rest_state();
    let mut a = MultirateRodas4::new(MultirateOptions::new(tol())).unwrap();
    let ya = a.solve(&sys, &y0, 0.0, 3.0).unwrap().to_vec();
    let mut b = MultirateRodas4::new(MultirateOptions::new(tol())).unwrap();
    b.init(&sys, 0.0, &y0, 3.0).unwrap();
    let mut steps = 0;
    while b.t() < 3.0 {
        b.step(&sys).unwrap();
        steps += 1;
        assert!(steps < 100_000);
    }
    assert_eq!(b.state(), &ya[..]);
    assert_eq!(b.stats(), a.stats());
    // at the stop time a step does nothing
    b.step(&sys).unwrap();
    assert_eq!(b.stats(), a.stats());
}

fn params(coupling: f64) -> ChainParams {
    ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling,
    }
}

fn law() -> LuGre {
    LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap(), 1e4, 100.0, 0.0).unwrap()
}

fn b30(n: usize, coupling: f64) -> Chain<LuGre, RampedHalfSine> {
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, n, 1).unwrap();
    Chain::cyclic(n, law(), wave, params(coupling)).unwrap()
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

/// Checks the window `F` and Jacobian of `sys` against its full `F` and
/// chain-form rows for the windows `(first, m)`: with the true neighbours in
/// the halo, the window's `F` equals the chain's `F` on those cells, and its
/// Jacobian the chain form's rows with the halo columns left out.
fn check_windows<S: OdeWindow>(sys: &S, windows: &[(usize, usize)]) {
    let n = sys.cells();
    let s = sys.cell_states();
    let cyclic = sys.topology() == Topology::Cyclic;
    let y = scrambled(s * n);
    let t = 3.7;
    let mut full = vec![0.0; s * n];
    sys.rhs(t, &y, &mut full);
    let mut cj = ChainJacobian::with_structure(sys.jacobian_structure()).unwrap();
    assert!(sys.chain_jacobian(t, &y, &mut cj));
    for &(first, m) in windows {
        let mut buf = vec![0.0; s * (m + 2)];
        for c in 0..m + 2 {
            // halo cells beyond an open chain's ends stay zero (ignored)
            let i = first as isize + c as isize - 1;
            let i = if cyclic {
                i.rem_euclid(n as isize) as usize
            } else if (0..n as isize).contains(&i) {
                i as usize
            } else {
                continue;
            };
            buf[s * c..s * (c + 1)].copy_from_slice(&y[s * i..s * (i + 1)]);
        }
        let mut dy = vec![0.0; s * m];
        sys.rhs_window(t, first, &buf, &mut dy);
        let mut wj = ChainJacobian::new(s, m, false).unwrap();
        assert!(sys.jacobian_window(t, first, &buf, &mut wj));
        for c in 0..m {
            let i = (first + c) % n;
            for q in 0..s {
                let (a, b) = (dy[s * c + q], full[s * i + q]);
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1.0),
                    "F window ({first},{m}) cell {c}: {a} vs {b}"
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
        // the halo columns times halo rates: the entries of the full chain
        // form towards the previous body (window cell 0) and the next body
        // (window cell m − 1), which the window Jacobian leaves out
        let rates = scrambled(s * (m + 2));
        let mut got = vec![0.0; s * m];
        assert!(sys.halo_rates_window(t, first, &buf, &rates, &mut got));
        let mut want = vec![0.0; s * m];
        let (r0, rl) = (cj.rows()[first % n], cj.rows()[(first + m - 1) % n]);
        let (left, right) = (&rates[..s], &rates[s * (m + 1)..]);
        want[1] += r0.v_xp * left[0] + r0.v_vp * left[1];
        want[s * (m - 1) + 1] += rl.v_xn * right[0] + rl.v_vn * right[1];
        if s == 3 {
            want[1] += r0.v_zp * left[2];
            want[s * (m - 1) + 2] += rl.z_vn * right[1];
        }
        for (c, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(
                (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                "halo rates window ({first},{m}) entry {c}: {g} vs {w}"
            );
        }
        assert!(!sys.halo_rates_window(t, first, &buf, &rates[1..], &mut got));
    }
}

/// The window right-hand side and Jacobian of the chains against their full
/// ones: the cyclic run-time chain with coupling (windows inside, across the
/// wrap, of one cell and of N − 1 cells), the compile-time `CyclicChain`,
/// and an open chain (windows at both ends, where a halo cell does not exist).
#[test]
fn window_rhs_and_jacobian_equal_the_chain_ones() {
    let windows = [(3, 4), (10, 5), (0, 1), (11, 1), (5, 11)];
    check_windows(&b30(12, 0.3), &windows);
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 12, 1).unwrap();
    let fixed = CyclicChain::<12, _, _>::uniform(law(), wave.clone(), params(0.3)).unwrap();
    check_windows(&fixed, &windows);
    let open = Chain::open(12, law(), wave, params(0.3)).unwrap();
    assert_eq!(open.topology(), Topology::Open);
    check_windows(&open, &[(0, 3), (9, 3), (0, 11), (1, 11), (4, 1), (11, 1)]);
    // a memoryless law: two states per cell
    let atan = Arctangent::new(Stribeck::new(0.4, 0.3, 0.01, 2.0).unwrap(), 30.0).unwrap();
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 8, 1).unwrap();
    let ring = Chain::cyclic(8, atan, wave, params(0.2)).unwrap();
    assert_eq!(ring.cell_states(), 2);
    check_windows(&ring, &[(6, 4), (0, 7), (2, 1)]);
    // a window Jacobian that does not fit is refused, not written
    let sys = b30(12, 0.3);
    let buf = vec![0.0; 3 * 5];
    let mut cyclic = ChainJacobian::new(3, 3, true).unwrap();
    assert!(!sys.jacobian_window(0.0, 2, &buf, &mut cyclic));
    let mut short = ChainJacobian::new(3, 4, false).unwrap();
    assert!(!sys.jacobian_window(0.0, 2, &buf, &mut short));
    let mut whole = ChainJacobian::new(3, 12, false).unwrap();
    assert!(!sys.jacobian_window(0.0, 0, &vec![0.0; 3 * 14], &mut whole));
}

/// The per-cell kinks are the running wave's: blade `i`'s pulse edges at
/// `ωt + iΔφ = mπ` (closed form), and their earliest is the excitation's
/// next kink.
#[test]
fn cell_kinks_are_the_running_wave_kinks() {
    let n = 30;
    let sys = b30(n, 0.0);
    let dphi = std::f64::consts::TAU / n as f64;
    for &t in &[0.0, 0.1, 1.234, 17.5] {
        let first = (0..n)
            .filter_map(|i| sys.cell_kink(i, t, f64::INFINITY))
            .fold(f64::INFINITY, f64::min);
        let want = sys.excitation().next_kink(t).unwrap();
        assert!(
            (first - want).abs() <= 1e-12 * want.max(1.0),
            "{first} vs {want}"
        );
        for i in 0..n {
            let k = sys.cell_kink(i, t, f64::INFINITY).unwrap();
            // ω = 1: the smallest mπ − iΔφ above t
            let m = ((t + i as f64 * dphi) / std::f64::consts::PI).floor() + 1.0;
            let closed = m * std::f64::consts::PI - i as f64 * dphi;
            assert!((k - closed).abs() < 1e-12, "blade {i}: {k} vs {closed}");
            assert!(k > t && k - t <= std::f64::consts::PI + 1e-12);
            // none before the window's end
            assert_eq!(sys.cell_kink(i, t, k), None);
        }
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
    let mut lib = Rodas4::new(tol());
    let y_lib = solve(&sys, &mut lib, &y0, (0.0, t1), &opts).unwrap();
    let err_lib = max_abs_diff(y_lib.last_state().unwrap(), &reference) / scale;
    let mut mr = MultirateRodas4::new(MultirateOptions::new(tol())).unwrap();
    let y = mr.solve(&sys, &y0, 0.0, t1).unwrap().to_vec();
    let err = max_abs_diff(&y, &reference) / scale;
    let st: MultirateStats = mr.stats();
    eprintln!(
        "multirate {st:?} error {err:.2e}; library Rodas4 {:?} error {err_lib:.2e}",
        y_lib.stats
    );
    assert!(err < 10.0 * err_lib, "{err:e} vs {err_lib:e}");
    assert!(err < 1e-5);
    // every pulse edge inside a global step is refined: about 2N per period
    assert!(st.windows as f64 > 0.5 * 2.0 * n as f64 * t1 / std::f64::consts::TAU);
    // fewer global steps than the library's (the edges do not hold it)
    assert!(st.accepted < y_lib.stats.accepted);
}

/// Bad options and inputs are errors, never panics; the loops are bounded.
#[test]
fn bad_options_and_inputs_are_errors() {
    let base = MultirateOptions::new(tol());
    let bad = [
        MultirateOptions {
            threshold: 0.0,
            ..base
        },
        MultirateOptions {
            threshold: -1.0,
            ..base
        },
        MultirateOptions {
            threshold: f64::NAN,
            ..base
        },
        MultirateOptions {
            max_refined: 0.0,
            ..base
        },
        MultirateOptions {
            max_refined: 1.01,
            ..base
        },
        MultirateOptions {
            max_refined: f64::NAN,
            ..base
        },
        MultirateOptions { h0: 0.0, ..base },
        MultirateOptions {
            h0: f64::INFINITY,
            ..base
        },
        MultirateOptions {
            max_steps: 0,
            ..base
        },
        MultirateOptions {
            max_substeps: 0,
            ..base
        },
        MultirateOptions {
            tol: Tolerances {
                rtol: -1.0,
                atol: 1e-9,
            },
            ..base
        },
    ];
    for o in bad {
        assert!(
            matches!(MultirateRodas4::new(o), Err(Error::InvalidParameter { .. })),
            "{o:?}"
        );
    }
    // θ = ∞ (kinks only) and a buffer as large as the chain are admissible
    let wide = MultirateOptions {
        threshold: f64::INFINITY,
        buffer: usize::MAX,
        ..base
    };
    assert!(MultirateRodas4::new(wide).is_ok());

    let sys = b30(12, 0.0);
    let y0 = sys.rest_state();
    let mut mr = MultirateRodas4::new(base).unwrap();
    assert!(matches!(mr.step(&sys), Err(Error::NotInitialised { .. })));
    assert!(matches!(
        mr.solve(&sys, &y0[1..], 0.0, 1.0),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(mr.solve(&sys, &y0, 1.0, 0.0).is_err());
    assert!(mr.solve(&sys, &y0, 0.0, f64::NAN).is_err());
    let mut nan = y0.clone();
    nan[4] = f64::NAN;
    assert!(mr.solve(&sys, &nan, 0.0, 1.0).is_err());
    // a system of another size after init
    mr.init(&sys, 0.0, &y0, 1.0).unwrap();
    assert!(matches!(
        mr.step(&b30(13, 0.0)),
        Err(Error::DimensionMismatch { .. })
    ));
    // a system whose Jacobian is not the chain of its cells
    let dense = Oscillators {
        omega: vec![1.0; 4],
        zeta: 0.1,
        dense: true,
    };
    assert!(matches!(
        mr.solve(&dense, &dense.exact(0.0), 0.0, 1.0),
        Err(Error::Unsupported { .. })
    ));
    // an all-refined chain (buffer ≥ N) rejects its global steps until the
    // step size is below round-off: an error, not a hang
    let mut all = MultirateRodas4::new(wide).unwrap();
    assert!(all.solve(&sys, &y0, 0.0, 20.0).is_err());
    // the attempt limits end the loops
    let one = MultirateOptions {
        max_steps: 5,
        ..base
    };
    let mut mr = MultirateRodas4::new(one).unwrap();
    assert!(matches!(
        mr.solve(&sys, &y0, 0.0, 20.0),
        Err(Error::TooManySteps { max: 5, .. })
    ));
    let few = MultirateOptions {
        max_substeps: 1,
        ..base
    };
    let mut mr = MultirateRodas4::new(few).unwrap();
    assert!(matches!(
        mr.solve(&sys, &y0, 0.0, 20.0),
        Err(Error::TooManySteps { max: 1, .. })
    ));
}

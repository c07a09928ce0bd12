//! The O(N) block-cyclic-tridiagonal solve of Rodas4 against the dense LU on
//! the 30-blade chain of the B30 benchmark: same Jacobian, same steps, same
//! results to rounding.

use nalgebra::DMatrix;
use stickslip::integrate::{LinearSolver, Rodas4, Rodas5p};
use stickslip::prelude::*;
use stickslip::system::{BlockTridiagonal, Chain, ChainJacobian, JacobianStructure, Topology};

fn b30(n: usize) -> Result<Chain<LuGre, RampedHalfSine>> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, n, 1)?;
    let p = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    };
    Chain::cyclic(n, law, wave, p)
}

fn b30_fixed() -> Result<CyclicChain<30, LuGre, RampedHalfSine>> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
    let p = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    };
    CyclicChain::uniform(law, wave, p)
}

/// A state in full stick-slip motion: B30 integrated to `t`.
fn moving_state<S: OdeJacobian>(sys: &S, t: f64) -> Vec<f64> {
    let tol = Tolerances::new(1e-6, 1e-9).expect("tolerances");
    let traj = solve(
        sys,
        &mut Rodas4::new(tol),
        &sys.rest_state(),
        (0.0, t),
        &SolveOptions::new(Output::Final),
    )
    .expect("B30 integrates");
    traj.last_state().expect("final state").to_vec()
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// Runs `check` on open and cyclic chains of 2, 3 and 5 bodies with a LuGre
/// and an arctangent law (cyclic from 3 bodies).
macro_rules! on_small_chains {
    ($check:ident) => {{
        let p = ChainParams {
            damping: 0.02,
            normal_load: 0.7,
            coupling: 0.3,
        };
        let lugre = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.5)?;
        let atan = Arctangent::new(Stribeck::coulomb(0.3)?, 100.0)?;
        for n in [2, 3, 5] {
            $check(&Chain::open(n, lugre, Zero, p)?);
            $check(&Chain::open(n, atan, Zero, p)?);
            if n >= 3 {
                $check(&Chain::cyclic(n, lugre, Zero, p)?);
                $check(&Chain::cyclic(n, atan, Zero, p)?);
            }
        }
    }};
}

#[test]
fn chains_report_their_block_structure() -> Result<()> {
    let sys = b30_fixed()?;
    assert_eq!(
        sys.jacobian_structure(),
        JacobianStructure::BlockTridiagonal {
            block: 3,
            blocks: 30,
            cyclic: true
        }
    );
    let open = Chain::open(
        3,
        LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?,
        Zero,
        ChainParams::default(),
    )?;
    assert_eq!(
        open.jacobian_structure(),
        JacobianStructure::BlockTridiagonal {
            block: 3,
            blocks: 3,
            cyclic: false
        }
    );
    // two blades: the corners coincide with the off-diagonal blocks
    assert_eq!(b30(2)?.jacobian_structure(), JacobianStructure::Dense);
    // the block Jacobian holds exactly the dense one
    let y = moving_state(&sys, 20.0);
    let mut blocks = BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("blocks");
    assert!(sys.block_jacobian(20.0, &y, &mut blocks));
    let mut dense = DMatrix::zeros(90, 90);
    sys.jacobian(20.0, &y, &mut dense);
    assert_eq!(blocks.to_dense(), dense);
    // a wrong structure is refused, not half written
    let mut wrong = BlockTridiagonal::new(3, 29, true)?;
    assert!(!sys.block_jacobian(20.0, &y, &mut wrong));
    Ok(())
}

#[test]
fn block_and_dense_steps_agree_to_rounding_on_b30() -> Result<()> {
    let sys = b30_fixed()?;
    let t0 = 20.0;
    let y0 = moving_state(&sys, t0);
    let tol = Tolerances::new(1e-6, 1e-9)?;
    let mut block = Rodas4::new(tol);
    let mut dense = Rodas4::new(tol).with_linear_solver(LinearSolver::Dense);
    let (block, dense): (&mut dyn Integrator<_>, &mut dyn Integrator<_>) = (&mut block, &mut dense);
    block.init(&sys, t0, &y0, t0 + 1.0)?;
    dense.init(&sys, t0, &y0, t0 + 1.0)?;
    for k in 0..5 {
        block.step(&sys)?;
        dense.step(&sys)?;
        // same accept/reject decisions, same step sizes (to rounding)
        let dt = (block.t() - dense.t()).abs();
        assert!(
            dt < 1e-12 * dense.t(),
            "step {k}: {} vs {}",
            block.t(),
            dense.t()
        );
        let d = max_rel_diff(dense.state(), block.state());
        // the first step: same Jacobian, same h, only the linear solves
        // differ; later steps also inherit step sizes that differ in the last
        // bits (measured: 1e-16 after one step, ≤ 2e-12 after five; the
        // fixed-step test below isolates the solves)
        let bound = if k == 0 { 1e-14 } else { 1e-11 };
        assert!(d < bound, "step {k}: relative difference {d:e}");
    }
    assert_eq!(block.stats().accepted, dense.stats().accepted);
    Ok(())
}

#[test]
fn block_and_dense_fixed_step_runs_agree_on_b30() -> Result<()> {
    // 500 fixed steps through pulse edges and stick-slip transitions
    let sys = b30_fixed()?;
    let t0 = 20.0;
    let y0 = moving_state(&sys, t0);
    let opts = SolveOptions::new(Output::Final);
    let mut block = Rodas4::fixed_step(1e-3)?;
    let mut dense = Rodas4::fixed_step(1e-3)?.with_linear_solver(LinearSolver::Dense);
    let a = solve(&sys, &mut block, &y0, (t0, t0 + 0.5), &opts)?;
    let b = solve(&sys, &mut dense, &y0, (t0, t0 + 0.5), &opts)?;
    let d = max_rel_diff(
        b.last_state().expect("state"),
        a.last_state().expect("state"),
    );
    eprintln!("fixed-step B30, 500 steps: block vs dense relative difference {d:e}");
    assert!(d < 1e-11, "relative difference {d:e}");
    Ok(())
}

#[test]
fn run_time_chains_of_any_size_use_the_block_solver() -> Result<()> {
    for n in [3, 7, 300] {
        let sys = b30(n)?;
        let mut r = Rodas4::new(Tolerances::new(1e-6, 1e-9)?);
        Integrator::init(&mut r, &sys, 0.0, &sys.rest_state(), 1.0)?;
        assert!(r.uses_block_solver(), "n = {n}");
        Integrator::step(&mut r, &sys)?;
        let mut d =
            Rodas4::new(Tolerances::new(1e-6, 1e-9)?).with_linear_solver(LinearSolver::Dense);
        if n <= 30 {
            Integrator::init(&mut d, &sys, 0.0, &sys.rest_state(), 1.0)?;
            assert!(!d.uses_block_solver());
            Integrator::step(&mut d, &sys)?;
            assert!(max_rel_diff(d.state(), r.state()) < 1e-12 || d.state() == r.state());
        }
    }
    Ok(())
}

#[test]
fn rodas4_steps_exactly_onto_every_pulse_edge_of_b30() -> Result<()> {
    let sys = b30_fixed()?;
    let tol = Tolerances::new(1e-6, 1e-9)?;
    let traj = solve(
        &sys,
        &mut Rodas4::new(tol),
        &sys.rest_state(),
        (0.0, 10.0),
        &SolveOptions::new(Output::Steps),
    )?;
    let times = traj.times();
    let mut t = 0.0;
    let mut kinks = 0;
    while let Some(k) = sys.next_kink(t).filter(|&k| k < 10.0) {
        let i = times.partition_point(|&s| s < k);
        let hit = times[i.saturating_sub(1)..(i + 1).min(times.len())]
            .iter()
            .any(|&s| (s - k).abs() <= 4.0 * f64::EPSILON * k);
        assert!(hit, "no step ends on the pulse edge at t = {k}");
        kinks += 1;
        t = k;
    }
    // edges at ωt + iΔφ = mπ, Δφ = 2π/30: blades i and i + 15 share theirs,
    // so one edge every π/15 ≈ 0.21, 47 of them in [0, 10)
    assert_eq!(kinks, 47);
    Ok(())
}

#[test]
fn block_jacobians_equal_the_dense_ones_for_open_and_cyclic_chains() -> Result<()> {
    // the direct block writer against the dense Jacobian (written through the
    // generic entry sink): bit-equal, with linear coupling, 2 and 3 states per body
    fn check<S: OdeJacobian>(sys: &S) {
        let n = sys.dim();
        let y: Vec<f64> = (0..n).map(|k| 0.01 * ((k * 7 % 11) as f64 - 5.0)).collect();
        let mut blocks =
            BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("blocks");
        assert!(sys.block_jacobian(0.3, &y, &mut blocks));
        let mut dense = DMatrix::zeros(n, n);
        sys.jacobian(0.3, &y, &mut dense);
        assert_eq!(blocks.to_dense(), dense);
    }
    on_small_chains!(check);
    Ok(())
}

#[test]
fn chain_form_jacobians_equal_the_block_ones_bit_for_bit() -> Result<()> {
    // the chain-form writer (13 entries per body) against the block writer:
    // every entry of the block store written from it has the same bits
    fn check<S: OdeJacobian>(sys: &S) {
        let n = sys.dim();
        let y: Vec<f64> = (0..n).map(|k| 0.01 * ((k * 7 % 11) as f64 - 5.0)).collect();
        let mut blocks =
            BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("blocks");
        assert!(sys.block_jacobian(0.3, &y, &mut blocks));
        let mut rows = ChainJacobian::with_structure(sys.jacobian_structure()).expect("chain");
        assert!(sys.chain_jacobian(0.3, &y, &mut rows));
        let mut from_rows = blocks.clone();
        rows.write_blocks(&mut from_rows).expect("structure");
        let (a, b) = (blocks.to_dense(), from_rows.to_dense());
        for (x, z) in a.iter().zip(b.iter()) {
            assert_eq!(x.to_bits(), z.to_bits(), "{x} vs {z}");
        }
        // a chain form of another structure is refused, not half written
        let other = match sys.jacobian_structure() {
            JacobianStructure::BlockTridiagonal { block, blocks, .. } => {
                ChainJacobian::new(block, blocks + 1, false).expect("size")
            }
            _ => unreachable!("a chain"),
        };
        let mut other2 = other.clone();
        assert!(!sys.chain_jacobian(0.3, &y, &mut other2));
        assert_eq!(other, other2);
    }
    on_small_chains!(check);
    check(&b30_fixed()?);
    Ok(())
}

/// B30 without the chain form: the integrators take the block store path
/// (pattern check, condensation from the blocks).
struct BlocksOnly<'a, S>(&'a S);

impl<S: OdeJacobian> OdeSystem for BlocksOnly<'_, S> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.0.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
}

impl<S: OdeJacobian> OdeJacobian for BlocksOnly<'_, S> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.0.jacobian(t, y, jac)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.0.jacobian_structure()
    }
    fn block_jacobian(&self, t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        self.0.block_jacobian(t, y, jac)
    }
}

#[test]
fn rodas4_and_rodas5p_on_the_chain_form_take_the_block_path_steps_bit_for_bit() -> Result<()> {
    // the condensation straight from the chain form against the current path
    // (block store, pattern check, condensation): same steps, same bits
    let sys = b30_fixed()?;
    let tol = Tolerances::new(1e-5, 1e-8)?;
    let (opts, opts_blocks) = (
        SolveOptions::new(Output::Final),
        SolveOptions::new(Output::Final),
    );
    let y0 = sys.rest_state();
    let span = (0.0, 6.0);
    let mut direct = Rodas4::new(tol);
    let a = solve(&sys, &mut direct, &y0, span, &opts)?;
    let mut blocks = Rodas4::new(tol);
    let b = solve(&BlocksOnly(&sys), &mut blocks, &y0, span, &opts_blocks)?;
    assert!(direct.uses_block_solver() && blocks.uses_block_solver());
    let (sa, sb) = (direct.stats(), blocks.stats());
    assert!(sa.accepted > 100 && sa.rejected > 0, "{sa:?}");
    assert_eq!((sa.accepted, sa.rejected), (sb.accepted, sb.rejected));
    let (ya, yb) = (
        a.last_state().expect("state"),
        b.last_state().expect("state"),
    );
    for (x, z) in ya.iter().zip(yb) {
        assert_eq!(x.to_bits(), z.to_bits(), "{x} vs {z}");
    }
    let mut direct = Rodas5p::new(tol);
    let a = solve(&sys, &mut direct, &y0, span, &opts)?;
    let mut blocks = Rodas5p::new(tol);
    let b = solve(&BlocksOnly(&sys), &mut blocks, &y0, span, &opts_blocks)?;
    assert_eq!(direct.stats().accepted, blocks.stats().accepted);
    let (ya, yb) = (
        a.last_state().expect("state"),
        b.last_state().expect("state"),
    );
    for (x, z) in ya.iter().zip(yb) {
        assert_eq!(x.to_bits(), z.to_bits(), "{x} vs {z}");
    }
    Ok(())
}

#[test]
fn fused_right_hand_side_and_chain_form_equal_the_separate_ones_bit_for_bit() -> Result<()> {
    // `rhs_and_chain_jacobian` (one law evaluation per contact) against `rhs`
    // (at t and t₁) and `chain_jacobian` called separately, at a state with contacts on
    // both sides of the kink v_rel = 0 and in gross sliding (|v_rel| ≫ v_S)
    fn check<S: OdeJacobian>(sys: &S) {
        let n = sys.dim();
        for t in [0.0, 0.3, 7.9] {
            let y: Vec<f64> = (0..n)
                .map(|k| 0.01 * ((k * 7 % 11) as f64 - 5.0) * (1.0 + t))
                .collect();
            let mut fused = ChainJacobian::with_structure(sys.jacobian_structure()).expect("chain");
            let mut alone = fused.clone();
            let (mut f1, mut f2) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            // F(t₁, y) of the forward difference of ∂F/∂t, t₁ = t + δ
            let t1 = t + 1.5e-8;
            let (mut g1, mut g2) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            assert!(sys.rhs_and_chain_jacobian(t, &y, &mut f1, &mut fused, Some((t1, &mut g1))));
            sys.rhs(t, &y, &mut f2);
            sys.rhs(t1, &y, &mut g2);
            assert!(sys.chain_jacobian(t, &y, &mut alone));
            for (x, z) in f1.iter().zip(&f2).chain(g1.iter().zip(&g2)) {
                assert_eq!(x.to_bits(), z.to_bits(), "F: {x} vs {z}");
            }
            // without the second time: the same F and J
            let mut fused2 = alone.clone();
            let mut f3 = vec![f64::NAN; n];
            assert!(sys.rhs_and_chain_jacobian(t, &y, &mut f3, &mut fused2, None));
            assert_eq!(f3, f2);
            assert_eq!(fused2, fused);
            let mut ba = BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("b");
            let mut bb = ba.clone();
            fused.write_blocks(&mut ba).expect("structure");
            alone.write_blocks(&mut bb).expect("structure");
            for (x, z) in ba.to_dense().iter().zip(bb.to_dense().iter()) {
                assert_eq!(x.to_bits(), z.to_bits(), "J: {x} vs {z}");
            }
        }
        // another structure: F is still written, the chain form is refused
        let mut other = match sys.jacobian_structure() {
            JacobianStructure::BlockTridiagonal { block, blocks, .. } => {
                ChainJacobian::new(block, blocks + 1, false).expect("size")
            }
            _ => unreachable!("a chain"),
        };
        let y = vec![0.01; n];
        let (mut f1, mut f2) = (vec![f64::NAN; n], vec![0.0; n]);
        let (mut g1, mut g2) = (vec![f64::NAN; n], vec![0.0; n]);
        assert!(!sys.rhs_and_chain_jacobian(0.1, &y, &mut f1, &mut other, Some((0.2, &mut g1))));
        sys.rhs(0.1, &y, &mut f2);
        sys.rhs(0.2, &y, &mut g2);
        assert_eq!((f1, g1), (f2, g2));
    }
    on_small_chains!(check);
    check(&b30_fixed()?);
    check(&b30(7)?);
    // velocity-dependent micro-damping (a second exp per contact) and a boxed law
    let vd = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.2)?
        .with_micro_damping(MicroDamping::VelocityDependent { v_d: 0.02 })?;
    let p = ChainParams::default();
    check(&Chain::cyclic(5, vd, Zero, p)?);
    let boxed: Vec<Box<dyn FrictionLaw>> = (0..5).map(|_| Box::new(vd) as _).collect();
    let (ones, zeros) = (vec![1.0; 5], vec![0.0; 5]);
    let loads = vec![p.normal_load; 5];
    check(&Chain::new(
        Topology::Cyclic,
        boxed,
        loads,
        ones,
        zeros,
        p.damping,
        Zero,
    )?);
    Ok(())
}

/// B30 with the chain form but not the fused right-hand side and Jacobian:
/// the step start evaluates `F` and `J` separately.
struct NotFused<'a, S>(&'a S);

impl<S: OdeJacobian> OdeSystem for NotFused<'_, S> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.0.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
}

impl<S: OdeJacobian> OdeJacobian for NotFused<'_, S> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.0.jacobian(t, y, jac)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.0.jacobian_structure()
    }
    fn block_jacobian(&self, t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        self.0.block_jacobian(t, y, jac)
    }
    fn chain_jacobian(&self, t: f64, y: &[f64], jac: &mut ChainJacobian) -> bool {
        self.0.chain_jacobian(t, y, jac)
    }
}

#[test]
fn rodas4_with_the_fused_step_start_takes_the_separate_steps_bit_for_bit() -> Result<()> {
    let sys = b30_fixed()?;
    let tol = Tolerances::new(1e-5, 1e-8)?;
    let y0 = sys.rest_state();
    let span = (0.0, 6.0);
    let mut fused = Rodas4::new(tol);
    let a = solve(
        &sys,
        &mut fused,
        &y0,
        span,
        &SolveOptions::new(Output::Final),
    )?;
    let mut alone = Rodas4::new(tol);
    let b = solve(
        &NotFused(&sys),
        &mut alone,
        &y0,
        span,
        &SolveOptions::new(Output::Final),
    )?;
    let (sa, sb) = (fused.stats(), alone.stats());
    assert!(sa.accepted > 100 && sa.rejected > 0, "{sa:?}");
    assert_eq!(sa, sb);
    let (ya, yb) = (
        a.last_state().expect("state"),
        b.last_state().expect("state"),
    );
    for (x, z) in ya.iter().zip(yb) {
        assert_eq!(x.to_bits(), z.to_bits(), "{x} vs {z}");
    }
    // Rodas5P, and fixed steps shorter than 2δ (δ ≈ 1e-7 at t = 50): there
    // the forward difference of the step start is not the one the step uses
    let mut fused = Rodas5p::new(tol);
    let a = solve(
        &sys,
        &mut fused,
        &y0,
        span,
        &SolveOptions::new(Output::Final),
    )?;
    let mut alone = Rodas5p::new(tol);
    let b = solve(
        &NotFused(&sys),
        &mut alone,
        &y0,
        span,
        &SolveOptions::new(Output::Final),
    )?;
    assert_eq!(fused.stats(), alone.stats());
    assert_eq!(a.last_state(), b.last_state());
    let y50 = moving_state(&sys, 50.0);
    for h in [1e-8, 1e-3] {
        let span = (50.0, 50.0 + 20.0 * h);
        let mut fused = Rodas4::fixed_step(h)?;
        let a = solve(
            &sys,
            &mut fused,
            &y50,
            span,
            &SolveOptions::new(Output::Final),
        )?;
        let mut alone = Rodas4::fixed_step(h)?;
        let b = solve(
            &NotFused(&sys),
            &mut alone,
            &y50,
            span,
            &SolveOptions::new(Output::Final),
        )?;
        assert_eq!(fused.stats(), alone.stats());
        assert!(fused.stats().accepted >= 20);
        let (ya, yb) = (
            a.last_state().expect("state"),
            b.last_state().expect("state"),
        );
        for (x, z) in ya.iter().zip(yb) {
            assert_eq!(x.to_bits(), z.to_bits(), "h = {h}: {x} vs {z}");
        }
    }
    Ok(())
}

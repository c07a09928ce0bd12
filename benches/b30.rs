//! Criterion benches of the B30 case (docs/performance.md): the right-hand
//! side, the Jacobian (dense, block and chain form), the Rosenbrock step
//! start (`F`, `F(t + δ)` and the chain form, separately and fused), the block and chain-form
//! factorisations and the solve,
//! one implicit step (block and dense linear algebra; Rodas5P and the
//! Rosenbrock-W method Ros34pw2 with a fresh and a reused factorisation),
//! B30 over t ∈ [0, 20] (Rodas4, Rodas5P, Ros34pw2),
//! the N-scaling series, and the multirate RODAS4 (eleven global steps with
//! their windows from a state in stick-slip motion; B30 over [0, 20]; the N-scaling
//! series on [0, 2] against Rodas4 in the same group).
//!
//! ```text
//! cargo bench --bench b30                 # everything
//! cargo bench --bench b30 -- kernel       # RHS, Jacobian, LU only
//! cargo bench --bench b30 -- multirate    # the multirate step
//! ```

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::DMatrix;
use stickslip::integrate::{
    BlockTridiagonalLu, LinearSolver, MultirateOptions, MultirateRodas4, Rodas5p, Ros34pw2,
};
use stickslip::prelude::*;
use stickslip::system::{BlockTridiagonal, Chain, ChainJacobian, ChainParams, CyclicChain};

type B30 = CyclicChain<30, LuGre, RampedHalfSine>;

fn law() -> LuGre {
    LuGre::new(
        Stribeck::new(0.4, 0.3, 0.01, 2.0).expect("Stribeck"),
        1e4,
        100.0,
        0.0,
    )
    .expect("LuGre")
}

fn params() -> ChainParams {
    ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    }
}

fn b30() -> B30 {
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1).expect("wave");
    CyclicChain::uniform(law(), wave, params()).expect("B30")
}

fn chain(n: usize) -> Chain<LuGre, RampedHalfSine> {
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, n, 1).expect("wave");
    Chain::cyclic(n, law(), wave, params()).expect("chain")
}

fn tol() -> Tolerances {
    Tolerances::new(1e-6, 1e-9).expect("tolerances")
}

/// B30 integrated to `t`: a state in stick-slip motion.
fn state_at(sys: &B30, t: f64) -> Vec<f64> {
    let traj = solve(
        sys,
        &mut Rodas4::new(tol()),
        &sys.rest_state(),
        (0.0, t),
        &SolveOptions::new(Output::Final),
    )
    .expect("B30 integrates");
    traj.last_state().expect("state").to_vec()
}

fn kernel(c: &mut Criterion) {
    let sys = b30();
    let t = 20.0;
    let y = state_at(&sys, t);
    let mut dy = vec![0.0; 90];
    let mut g = c.benchmark_group("kernel");
    g.bench_function("rhs", |b| {
        b.iter(|| sys.rhs(black_box(t), black_box(&y), &mut dy))
    });
    // the running wave's 30 forces: one sin/cos pair and one ramp per call
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1).expect("wave");
    let mut forces = [0.0; 30];
    g.bench_function("running_wave_forces", |b| {
        b.iter(|| wave.forces(black_box(t), 0, &mut forces))
    });
    let mut dense = DMatrix::zeros(90, 90);
    g.bench_function("jacobian_dense", |b| {
        b.iter(|| sys.jacobian(black_box(t), black_box(&y), &mut dense))
    });
    let mut blocks = BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("blocks");
    g.bench_function("jacobian_blocks", |b| {
        b.iter(|| sys.block_jacobian(black_box(t), black_box(&y), &mut blocks))
    });
    sys.block_jacobian(t, &y, &mut blocks);
    let mut lu = BlockTridiagonalLu::new(blocks.structure()).expect("lu");
    // shift 1/(hγ) for h = 1e-3
    let shift = 4e3;
    g.bench_function("block_factor", |b| {
        b.iter(|| lu.factor_shifted(black_box(shift), &blocks))
    });
    lu.factor_shifted(shift, &blocks).expect("regular");
    let mut x = dy.clone();
    g.bench_function("block_solve", |b| {
        b.iter(|| {
            x.copy_from_slice(&dy);
            lu.solve(&mut x)
        })
    });
    // the chain form (13 entries per body) and its condensation without the
    // block store and the pattern check
    let mut rows = ChainJacobian::with_structure(sys.jacobian_structure()).expect("chain");
    g.bench_function("jacobian_chain", |b| {
        b.iter(|| sys.chain_jacobian(black_box(t), black_box(&y), &mut rows))
    });
    // the step start: F and the chain form separately, and fused (each
    // contact's law once, one exp for g and g')
    // the Rosenbrock step start: F(t, y), F(t + δ, y) for ∂F/∂t and the chain
    // form one after the other, and fused (each contact's law once, one exp
    // for g and g')
    let t1 = t + 1.5e-8;
    let mut dy1 = dy.clone();
    g.bench_function("step_start_separate", |b| {
        b.iter(|| {
            sys.rhs(black_box(t), black_box(&y), &mut dy);
            sys.rhs(black_box(t1), black_box(&y), &mut dy1);
            sys.chain_jacobian(black_box(t), black_box(&y), &mut rows)
        })
    });
    g.bench_function("step_start_fused", |b| {
        b.iter(|| {
            let later = Some((black_box(t1), &mut dy1[..]));
            sys.rhs_and_chain_jacobian(black_box(t), black_box(&y), &mut dy, &mut rows, later)
        })
    });
    sys.chain_jacobian(t, &y, &mut rows);
    let mut chain_lu = BlockTridiagonalLu::new(rows.structure()).expect("lu");
    g.bench_function("chain_factor", |b| {
        b.iter(|| chain_lu.factor_chain_shifted(black_box(shift), &rows))
    });
    // Jacobian + factorisation as a Rodas4 step pays them: the block store
    // and its condensation against the chain form and its condensation
    g.bench_function("jacobian_and_factor_blocks", |b| {
        b.iter(|| {
            sys.block_jacobian(black_box(t), black_box(&y), &mut blocks);
            lu.factor_shifted(black_box(shift), &blocks)
        })
    });
    g.bench_function("jacobian_and_factor_chain", |b| {
        b.iter(|| {
            sys.chain_jacobian(black_box(t), black_box(&y), &mut rows);
            chain_lu.factor_chain_shifted(black_box(shift), &rows)
        })
    });
    // the 3 × 3 block elimination of the same matrix (velocity condensation off)
    let mut block_lu = BlockTridiagonalLu::new(blocks.structure()).expect("lu");
    block_lu.set_condensation(false);
    g.bench_function("block_factor_uncondensed", |b| {
        b.iter(|| block_lu.factor_shifted(black_box(shift), &blocks))
    });
    block_lu.factor_shifted(shift, &blocks).expect("regular");
    g.bench_function("block_solve_uncondensed", |b| {
        b.iter(|| {
            x.copy_from_slice(&dy);
            block_lu.solve(&mut x)
        })
    });
    // nalgebra's dense LU of the same matrix, for scale
    let m = DMatrix::from_fn(90, 90, |i, j| if i == j { shift } else { 0.0 }) - blocks.to_dense();
    g.bench_function("dense_factor_nalgebra", |b| {
        b.iter(|| black_box(m.clone()).lu())
    });
    g.finish();
}

fn one_step(c: &mut Criterion) {
    let sys = b30();
    let t = 20.0;
    let y = state_at(&sys, t);
    let mut g = c.benchmark_group("rodas4_step");
    for (name, solver) in [
        ("block", LinearSolver::Auto),
        ("dense", LinearSolver::Dense),
    ] {
        let mut template = Rodas4::new(tol())
            .with_linear_solver(solver)
            .with_initial_step(1e-3)
            .expect("h0");
        Integrator::init(&mut template, &sys, t, &y, t + 1.0).expect("init");
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || template.clone(),
                |r| Integrator::step(r, &sys),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
    // the new schemes, one step each from the same state (block LU)
    let mut g = c.benchmark_group("scheme_step");
    let mut r5 = Rodas5p::new(tol()).with_initial_step(1e-3).expect("h0");
    Integrator::init(&mut r5, &sys, t, &y, t + 1.0).expect("init");
    g.bench_function("rodas5p", |b| {
        b.iter_batched_ref(
            || r5.clone(),
            |r| Integrator::step(r, &sys),
            BatchSize::SmallInput,
        )
    });
    // Ros34pw2 at a fixed h = 1e-4: the first step evaluates the Jacobian and
    // factors, the second reuses both (the kernel a W-method saves)
    let mut w = Ros34pw2::fixed_step(1e-4).expect("h");
    Integrator::init(&mut w, &sys, t, &y, t + 1.0).expect("init");
    g.bench_function("ros34pw2_fresh", |b| {
        b.iter_batched_ref(
            || w.clone(),
            |r| Integrator::step(r, &sys),
            BatchSize::SmallInput,
        )
    });
    Integrator::step(&mut w, &sys).expect("step");
    g.bench_function("ros34pw2_reused", |b| {
        b.iter_batched_ref(
            || w.clone(),
            |r| Integrator::step(r, &sys),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

fn b30_span(c: &mut Criterion) {
    let sys = b30();
    let y0 = sys.rest_state();
    let opts = SolveOptions::new(Output::Final);
    let mut g = c.benchmark_group("b30_0_20");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    for (name, solver) in [
        ("rodas4", LinearSolver::Auto),
        ("rodas4_dense", LinearSolver::Dense),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut r = Rodas4::new(tol()).with_linear_solver(solver);
                solve(&sys, &mut r, &y0, (0.0, 20.0), &opts).expect("B30")
            })
        });
    }
    g.bench_function("rodas5p", |b| {
        b.iter(|| solve(&sys, &mut Rodas5p::new(tol()), &y0, (0.0, 20.0), &opts).expect("B30"))
    });
    g.bench_function("ros34pw2", |b| {
        b.iter(|| solve(&sys, &mut Ros34pw2::new(tol()), &y0, (0.0, 20.0), &opts).expect("B30"))
    });
    g.finish();
}

fn scaling(c: &mut Criterion) {
    // t ∈ [0, 2]: throughput in blades, so criterion reports time per blade
    let opts = SolveOptions::new(Output::Final);
    let mut g = c.benchmark_group("n_scaling_0_2");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for n in [30usize, 300, 3000] {
        let sys = chain(n);
        let y0 = sys.rest_state();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("n{n}"), |b| {
            b.iter(|| solve(&sys, &mut Rodas4::new(tol()), &y0, (0.0, 2.0), &opts).expect("chain"))
        });
    }
    g.finish();
}

fn multirate(c: &mut Criterion) {
    let opts = || MultirateOptions::new(tol());
    let mut g = c.benchmark_group("multirate");
    g.sample_size(10).measurement_time(Duration::from_secs(10));
    // eleven accepted global steps (their windows included) from B30's state
    // at t = 12, in stick-slip motion; the integrator is restarted there
    // (init, which sizes the buffers, outside the timing)
    let sys = chain(30);
    let y12 = {
        let mut mr = MultirateRodas4::new(opts()).expect("options");
        mr.solve(&sys, &sys.rest_state(), 0.0, 12.0)
            .expect("B30")
            .to_vec()
    };
    g.bench_function("step_n30", |b| {
        b.iter_batched(
            || {
                let mut mr = MultirateRodas4::new(opts()).expect("options");
                mr.init(&sys, 12.0, &y12, 1e3).expect("init");
                mr
            },
            |mut mr| {
                // the first step from h0 = 1e-5, then ten at the controller's size
                for _ in 0..11 {
                    mr.step(&sys).expect("step");
                }
                black_box(mr.state()[0])
            },
            BatchSize::SmallInput,
        )
    });
    let y0 = sys.rest_state();
    g.bench_function("b30_0_20", |b| {
        b.iter(|| {
            let mut mr = MultirateRodas4::new(opts()).expect("options");
            black_box(mr.solve(&sys, &y0, 0.0, 20.0).expect("B30")[0])
        })
    });
    g.finish();
    // N-scaling on [0, 2], time per blade, Rodas4 alongside in the same group
    let so = SolveOptions::new(Output::Final);
    let mut g = c.benchmark_group("multirate_n_scaling_0_2");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for n in [30usize, 300, 3000] {
        let sys = chain(n);
        let y0 = sys.rest_state();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("multirate_n{n}"), |b| {
            b.iter(|| {
                let mut mr = MultirateRodas4::new(opts()).expect("options");
                black_box(mr.solve(&sys, &y0, 0.0, 2.0).expect("chain")[0])
            })
        });
        g.bench_function(format!("rodas4_n{n}"), |b| {
            b.iter(|| solve(&sys, &mut Rodas4::new(tol()), &y0, (0.0, 2.0), &so).expect("chain"))
        });
    }
    g.finish();
}

criterion_group!(benches, kernel, one_step, b30_span, scaling, multirate);
criterion_main!(benches);

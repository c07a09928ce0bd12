//! No allocation in the step loop: after warm-up, Rodas4 (block and dense
//! linear solver), Ros34pw2, Rodas5p and Dopri5 take steps on the 30-blade B30 chain without a
//! single heap allocation, counted by an instrumented global allocator; a
//! 200-dof dense `MechanicalSystem` with 10 Jenkins contacts solves (mode
//! switches included) without allocating per step; Rodas5p on the series-LuGre
//! ring (cell layout, blocks of 5) neither, nor the multirate RODAS4 on the
//! 30- and 300-blade chains (windows of local substeps).
//!
//! The counter is global, so no other thread may run while it counts: this
//! file has no test harness (`harness = false` in Cargo.toml; libtest's main
//! thread allocates, e.g. for its "running for over 60 seconds" notice, which
//! polluted the count on a loaded machine). `main` runs the one check and
//! fails the test by returning an error or panicking on an assertion.

use std::alloc::System;

use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use stickslip::integrate::{LinearSolver, Rodas5p, Ros34pw2};
use stickslip::prelude::*;
use stickslip::system::{Chain, ChainParams, Contact, CyclicChain, Matrices, MechanicalSystem};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn params() -> ChainParams {
    ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    }
}

fn law() -> Result<LuGre> {
    LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)
}

/// Allocations during `steps` steps of `integ` after `warm_up` steps.
fn allocations_while_stepping<S: OdeSystem, I: Integrator<S>>(
    sys: &S,
    integ: &mut I,
    warm_up: usize,
    steps: usize,
) -> Result<(usize, f64)> {
    integ.init(sys, 0.0, &sys.rest_state(), 1e3)?;
    for _ in 0..warm_up {
        integ.step(sys)?;
    }
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        integ.step(sys)?;
    }
    let change = region.change();
    Ok((change.allocations + change.reallocations, integ.t()))
}

fn main() -> Result<()> {
    no_allocation_per_step_after_warm_up()?;
    println!("alloc: no allocation per step after warm-up: ok");
    Ok(())
}

fn no_allocation_per_step_after_warm_up() -> Result<()> {
    // the counter sees allocations (a negative control)
    let region = Region::new(GLOBAL);
    let v = std::hint::black_box(vec![1.0f64; 90]);
    assert!(region.change().allocations >= 1);
    drop(v);

    let tol = Tolerances::new(1e-6, 1e-9)?;
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
    let b30 = CyclicChain::<30, _, _>::uniform(law()?, wave.clone(), params())?;
    let run_time = Chain::cyclic(30, law()?, wave, params())?;

    let mut rodas = Rodas4::new(tol);
    // 3000 steps reach t ≈ 12: pulses, kinks and stick-slip are all in it
    let (n, t) = allocations_while_stepping(&b30, &mut rodas, 100, 3000)?;
    assert!(rodas.uses_block_solver());
    assert_eq!(
        n, 0,
        "Rodas4 (block solver) allocated {n} times up to t = {t}"
    );

    let mut rodas = Rodas4::new(tol);
    let (n, t) = allocations_while_stepping(&run_time, &mut rodas, 100, 3000)?;
    assert_eq!(n, 0, "Rodas4 on Chain allocated {n} times up to t = {t}");

    let mut dense = Rodas4::new(tol).with_linear_solver(LinearSolver::Dense);
    let (n, t) = allocations_while_stepping(&b30, &mut dense, 100, 500)?;
    assert_eq!(n, 0, "Rodas4 (dense LU) allocated {n} times up to t = {t}");

    // the Rosenbrock-W method (reused Jacobians and factorisations) and Rodas5P
    let mut w = Ros34pw2::new(tol);
    let (n, t) = allocations_while_stepping(&b30, &mut w, 100, 3000)?;
    assert!(w.uses_block_solver());
    assert_eq!(
        n, 0,
        "Ros34pw2 (block solver) allocated {n} times up to t = {t}"
    );
    let mut r5 = Rodas5p::new(tol);
    let (n, t) = allocations_while_stepping(&b30, &mut r5, 100, 3000)?;
    assert!(r5.uses_block_solver());
    assert_eq!(
        n, 0,
        "Rodas5p (block solver) allocated {n} times up to t = {t}"
    );

    // B30 is stiff for Dopri5 (σ0 = 10⁴): the stiffness test would stop it
    let mut dopri = Dopri5::new(tol).stiffness_test(None);
    let (n, t) = allocations_while_stepping(&b30, &mut dopri, 100, 20_000)?;
    assert_eq!(n, 0, "Dopri5 allocated {n} times up to t = {t}");

    // the series-LuGre ring of model form (iv): cells of two dofs (blade,
    // node), block LU of 5 × 5 blocks
    {
        let series = stickslip::presets::disk_series_lugre(1, 0.56, 1e-3)?;
        let mut r5 = Rodas5p::new(tol);
        let (n, t) = allocations_while_stepping(&series, &mut r5, 100, 1000)?;
        assert!(r5.uses_block_solver());
        assert_eq!(
            n, 0,
            "Rodas5p on the series ring (cells of 2 dofs) allocated {n} times up to t = {t}"
        );
    }
    // a 200-dof dense reduced model with 10 Jenkins contacts: whole `solve`
    // runs (guards located, modes switched) allocate as often over a long
    // span as over a short one, i.e. nothing per step or per mode switch
    let rom = dense_rom(200, 10)?;
    let y0 = rom.rest_state();
    let mut counts = Vec::new();
    for t_end in [20.0, 80.0] {
        let mut dopri = Dopri5::new(tol);
        let region = Region::new(GLOBAL);
        let traj = solve(
            &rom,
            &mut dopri,
            &y0,
            (0.0, t_end),
            &SolveOptions::new(Output::Final),
        )?;
        let change = region.change();
        counts.push((
            change.allocations + change.reallocations,
            traj.stats.accepted,
        ));
    }
    let switches = mode_switches(&rom, &y0, tol)?;
    assert!(
        switches > 20,
        "the contacts must stick and slip: {switches} switches"
    );
    let ((a0, s0), (a1, s1)) = (counts[0], counts[1]);
    assert!(s1 >= 3 * s0, "steps {s0} and {s1}");
    assert_eq!(
        a0, a1,
        "200-dof ROM: {a0} allocations in {s0} steps, {a1} in {s1} steps"
    );
    // the variational columns through each Rodas4 step (periodic::Rodas4Variational):
    // 90 columns of the 30-blade LuGre chain, block LU, no allocation per step
    {
        use stickslip::periodic::{Rodas4Variational, Variational};
        let var = Variational::new(&run_time)?;
        let d = run_time.dim();
        let mut z0 = vec![0.0; d * (d + 1)];
        for j in 0..d {
            z0[d + j * d + j] = 1.0;
        }
        let mut rv = Rodas4Variational::new(Rodas4::new(tol));
        rv.init(&var, 0.0, &z0, 1e3)?;
        for _ in 0..50 {
            rv.step(&var)?;
        }
        let region = Region::new(GLOBAL);
        for _ in 0..300 {
            rv.step(&var)?;
        }
        let change = region.change();
        let n = change.allocations + change.reallocations;
        assert!(rv.rodas().uses_block_solver());
        assert_eq!(
            n,
            0,
            "Rodas4Variational allocated {n} times up to t = {}",
            rv.t()
        );
        // the same with kink stepping (landings on the v_rel = 0 crossings)
        let mut rv = Rodas4Variational::new(Rodas4::new(tol)).with_kink_stepping();
        rv.init(&var, 0.0, &z0, 1e3)?;
        for _ in 0..50 {
            rv.step(&var)?;
        }
        let (landings, region) = (rv.kink_landings(), Region::new(GLOBAL));
        for _ in 0..300 {
            rv.step(&var)?;
        }
        let change = region.change();
        let n = change.allocations + change.reallocations;
        assert!(rv.kink_landings() > landings, "no landing in the window");
        assert_eq!(
            n,
            0,
            "Rodas4Variational with kink stepping allocated {n} times up to t = {}",
            rv.t()
        );
    }
    // the multirate RODAS4 (windows of local substeps, every buffer sized by
    // the system in `init`): B30 and a 300-blade chain, windows of many sizes
    for blades in [30, 300] {
        use stickslip::integrate::{MultirateOptions, MultirateRodas4};
        let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, blades, 1)?;
        let chain = Chain::cyclic(blades, law()?, wave, params())?;
        let mut mr = MultirateRodas4::new(MultirateOptions::new(tol))?;
        mr.init(&chain, 0.0, &chain.rest_state(), 1e3)?;
        for _ in 0..10 {
            mr.step(&chain)?;
        }
        let before = mr.stats();
        let region = Region::new(GLOBAL);
        for _ in 0..600 {
            mr.step(&chain)?;
        }
        let change = region.change();
        let n = change.allocations + change.reallocations;
        let after = mr.stats();
        // the counted steps refined windows (the check could fail), of more than one size
        assert!(after.windows > before.windows + 100, "{before:?} {after:?}");
        assert!(after.local_accepted > before.local_accepted + 100);
        assert_eq!(
            n,
            0,
            "MultirateRodas4 on {blades} blades allocated {n} times up to t = {} ({} windows)",
            mr.t(),
            after.windows - before.windows
        );
    }
    // Rodas4 with the dense LU (the model has no block structure)
    let mut rodas = Rodas4::new(tol);
    let (n, t) = allocations_while_stepping(&rom, &mut rodas, 5, 40)?;
    assert!(!rodas.uses_block_solver());
    assert_eq!(
        n, 0,
        "Rodas4 on the 200-dof ROM allocated {n} times up to t = {t}"
    );
    Ok(())
}

/// `n` dofs, dense SPD `M` and `K`, `C = 0.002 K + 0.01 M`, `contacts` Jenkins
/// dampers between dofs `i` and `i + 20`, harmonic forces on the first 5 dofs.
fn dense_rom(n: usize, contacts: usize) -> Result<MechanicalSystem<CoulombStribeck, Harmonic>> {
    use nalgebra::DMatrix;
    let mut s = 12345u64;
    let mut r = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let a = DMatrix::from_fn(n, n, |_, _| r() / (n as f64).sqrt());
    let mass = &a * a.transpose() * 0.1 + DMatrix::identity(n, n);
    let b = DMatrix::from_fn(n, n, |_, _| r() / (n as f64).sqrt());
    let stiffness = &b * b.transpose() * 5.0 + DMatrix::identity(n, n);
    let damping = &stiffness * 0.002 + &mass * 0.01;
    let m = Matrices::new(mass, damping, stiffness)?;
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.05)?);
    let cs = (0..contacts)
        .map(|i| Contact::between(i, i + 20, 1.0, slider)?.with_tangential_stiffness(2.0))
        .collect::<Result<Vec<_>>>()?;
    let load = Harmonic::per_body(0.9, vec![0.5; 5], vec![0.0, 0.3, 0.6, 0.9, 1.2])?;
    MechanicalSystem::new(m, cs, load)
}

/// Mode switches of `sys` over [0, 80] (a run with them recorded).
fn mode_switches<S: OdeSystem>(sys: &S, y0: &[f64], tol: Tolerances) -> Result<usize> {
    let traj = solve(
        sys,
        &mut Dopri5::new(tol),
        y0,
        (0.0, 80.0),
        &SolveOptions::new(Output::Final).record_mode_switches(),
    )?;
    Ok(traj.events.len())
}

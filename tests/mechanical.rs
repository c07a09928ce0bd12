//! `MechanicalSystem` against the crate's specialised models and independent
//! oracles: the paper's models converted into `M q̈ + C q̇ + K q + Σ w λ = f`
//! have the same right-hand side, Jacobian and trajectory; analytic Jacobians
//! of general systems (full mass matrix, LuGre and Jenkins contacts) match
//! central differences; the detected Jacobian structure.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use stickslip::integrate::{solve, Dopri5, Output, Rodas4, SolveOptions, Tolerances};
use stickslip::prelude::*;
use stickslip::system::{
    Belt, BlockTridiagonal, Chain, ChainParams, Contact, CyclicChain, FrictionSystem,
    JacobianStructure, Matrices, MechanicalSystem, OdeJacobian, OdeSystem, Oscillator,
};

fn b30() -> Result<CyclicChain<30, LuGre, RampedHalfSine>> {
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
    let p = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.0,
    };
    CyclicChain::uniform(law, wave, p)
}

/// Deterministic pseudo-random numbers in [−1, 1).
fn noise(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Sampled states of one run.
type States = Vec<Vec<f64>>;

/// Trajectories of two systems with the same state layout on a grid.
#[allow(clippy::type_complexity)]
fn trajectories<A: OdeJacobian, B: OdeJacobian>(
    a: &A,
    b: &B,
    y0: &[f64],
    span: (f64, f64),
    samples: usize,
    implicit: bool,
) -> Result<(States, States)> {
    let grid: Vec<f64> = (1..=samples)
        .map(|k| span.0 + (span.1 - span.0) * k as f64 / samples as f64)
        .collect();
    let opts_a = SolveOptions::new(Output::Grid(grid.clone()));
    let opts_b = SolveOptions::new(Output::Grid(grid));
    let tol = Tolerances::new(1e-8, 1e-10)?;
    let (ta, tb) = if implicit {
        (
            solve(a, &mut Rodas4::new(tol), y0, span, &opts_a)?,
            solve(b, &mut Rodas4::new(tol), y0, span, &opts_b)?,
        )
    } else {
        (
            solve(a, &mut Dopri5::new(tol), y0, span, &opts_a)?,
            solve(b, &mut Dopri5::new(tol), y0, span, &opts_b)?,
        )
    };
    let states = |t: &stickslip::integrate::Trajectory| {
        (0..t.len())
            .map(|k| t.state(k).to_vec())
            .collect::<Vec<_>>()
    };
    Ok((states(&ta), states(&tb)))
}

#[test]
fn converted_b30_has_the_same_rhs_jacobian_and_trajectory_bit_for_bit() -> Result<()> {
    let chain = b30()?;
    let mech = chain.to_mechanical()?;
    assert_eq!(mech.dim(), chain.dim());
    assert_eq!(mech.jacobian_structure(), chain.jacobian_structure());
    assert_eq!(
        mech.jacobian_structure(),
        JacobianStructure::BlockTridiagonal {
            block: 3,
            blocks: 30,
            cyclic: true
        }
    );
    let mut r = noise(7);
    for _ in 0..5 {
        let y: Vec<f64> = (0..90)
            .map(|i| if i % 3 == 2 { 3e-5 * r() } else { r() })
            .collect();
        let t = 50.0 * (1.0 + r());
        let (mut a, mut b) = (vec![0.0; 90], vec![0.0; 90]);
        chain.rhs(t, &y, &mut a);
        mech.rhs(t, &y, &mut b);
        assert_eq!(a, b, "right-hand sides differ at t = {t}");
        let mut ja = BlockTridiagonal::with_structure(chain.jacobian_structure()).expect("block");
        let mut jb = ja.clone();
        assert!(chain.block_jacobian(t, &y, &mut ja));
        assert!(mech.block_jacobian(t, &y, &mut jb));
        assert_eq!(ja, jb, "block Jacobians differ");
        let (mut da, mut db) = (DMatrix::zeros(90, 90), DMatrix::zeros(90, 90));
        chain.jacobian(t, &y, &mut da);
        mech.jacobian(t, &y, &mut db);
        assert_eq!(da, db, "dense Jacobians differ");
    }
    // B30 over [0, 200] with the block solver: the same steps, the same states
    let tol = Tolerances::new(1e-6, 1e-9)?;
    let grid: Vec<f64> = (1..=40).map(|k| 5.0 * k as f64).collect();
    let opts = SolveOptions::new(Output::Grid(grid.clone()));
    let mut ra = Rodas4::new(tol);
    let ta = solve(&chain, &mut ra, &chain.rest_state(), (0.0, 200.0), &opts)?;
    let opts = SolveOptions::new(Output::Grid(grid));
    let mut rb = Rodas4::new(tol);
    let tb = solve(&mech, &mut rb, &mech.rest_state(), (0.0, 200.0), &opts)?;
    assert!(rb.uses_block_solver());
    assert_eq!(ra.stats(), rb.stats());
    for k in 0..ta.len() {
        assert_eq!(ta.state(k), tb.state(k), "sample {k}");
    }
    // the energy bookkeeping agrees too
    let y = ta.state(ta.len() - 1);
    assert!((chain.mechanical_energy(y) - mech.mechanical_energy(y)).abs() < 1e-12);
    assert!((chain.viscous_power(y) - mech.viscous_power(y)).abs() < 1e-12);
    assert!((chain.input_power(199.0, y) - mech.input_power(199.0, y)).abs() < 1e-12);
    for j in 0..30 {
        assert_eq!(
            chain.contact_dissipation(j, 200.0, y),
            mech.contact_dissipation(j, 200.0, y)
        );
        assert_eq!(chain.contact_energy(j, y), mech.contact_energy(j, y));
        assert_eq!(
            chain.relative_displacement(j, y),
            mech.relative_displacement(j, y)
        );
    }
    Ok(())
}

#[test]
fn converted_triplet_follows_the_same_trajectory() -> Result<()> {
    // Fig. 3c: outer masses driven with phase shift π/2, coupled by friction only
    let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e3, 30.0, 0.0)?;
    let load = Harmonic::per_body(0.6, vec![1.0, 0.0, 1.0], vec![0.0, 0.0, PI / 2.0])?;
    let mut p = ChainParams {
        damping: 0.02,
        normal_load: 0.5,
        coupling: 0.0,
    };
    let triplet = Chain::open(3, law, load.clone(), p)?;
    let mech = triplet.to_mechanical()?;
    assert_eq!(mech.jacobian_structure(), triplet.jacobian_structure());
    let (a, b) = trajectories(
        &triplet,
        &mech,
        &triplet.rest_state(),
        (0.0, 60.0),
        30,
        true,
    )?;
    assert_eq!(a, b, "triplet trajectories differ");
    // with a coupling spring K is no longer diagonal: the chain adds the spring
    // force to the friction force, K q sums it in another order, so the runs
    // differ by rounding amplified by step-size control, far below the tolerance
    p.coupling = 0.2;
    let triplet = Chain::open(3, law, load, p)?;
    let mech = triplet.to_mechanical()?;
    let (a, b) = trajectories(
        &triplet,
        &mech,
        &triplet.rest_state(),
        (0.0, 60.0),
        30,
        true,
    )?;
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| max_abs_diff(x, y))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-7,
        "coupled triplet trajectories differ by {worst:e}"
    );
    Ok(())
}

#[test]
fn converted_oscillators_follow_the_same_trajectory() -> Result<()> {
    let g = Stribeck::new(0.4, 0.3, 0.05, 2.0)?;
    let drive = || Harmonic::uniform(1.0, 0.6);
    // LuGre (dynamic state)
    let osc = Oscillator::new(1.3, 0.05, 0.4, LuGre::new(g, 1e3, 30.0, 0.0)?, drive()?)?;
    let mech = osc.to_mechanical()?;
    let (a, b) = trajectories(&osc, &mech, &osc.rest_state(), (0.0, 60.0), 30, true)?;
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| max_abs_diff(x, y))
        .fold(0.0, f64::max);
    assert_eq!(worst, 0.0, "LuGre oscillator differs by {worst:e}");
    // the switch model: modes and guards, stick and slip phases
    let osc = Oscillator::new(
        1.3,
        0.05,
        0.4,
        Switch::new(g, 1e-6)?,
        Harmonic::uniform(0.3, 0.4)?,
    )?;
    let mech = osc.to_mechanical()?;
    assert_eq!(mech.guards(), osc.guards());
    let (a, b) = trajectories(&osc, &mech, &osc.rest_state(), (0.0, 60.0), 300, false)?;
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| max_abs_diff(x, y))
        .fold(0.0, f64::max);
    assert_eq!(worst, 0.0, "switch-model oscillator differs by {worst:e}");
    // stick really happened in that run: a mode of 0 among the samples
    assert!(a.iter().any(|y| y[2] == 0.0));
    // the set-valued law on a belt (event-driven stick-slip)
    let belt = Belt::new(1.0, 0.0, vec![(1.0, 0.2, CoulombStribeck::new(g))], Zero)?;
    let mech = belt.to_mechanical()?;
    let mut y0 = belt.rest_state();
    y0[0] = -0.2;
    y0[1] = 0.2;
    let (a, b) = trajectories(&belt, &mech, &y0, (0.0, 40.0), 40, false)?;
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| max_abs_diff(x, y))
        .fold(0.0, f64::max);
    // `MechanicalSystem` projects the velocity onto `u̇ = 0` at a set-valued
    // switch and offsets its slip guard by the round-off level of `u̇`, as
    // `Belt` does (before, the two differed by 1.8e-8)
    eprintln!("converted belt differs by {worst:e}");
    assert_eq!(worst, 0.0, "belt differs by {worst:e}");
    Ok(())
}

/// Max deviation of the analytic Jacobian from central differences, relative
/// to `1 + |J_ik|`.
fn jacobian_mismatch<S: OdeJacobian>(sys: &S, t: f64, y: &[f64], step: &[f64]) -> f64 {
    let n = sys.dim();
    let mut jac = DMatrix::zeros(n, n);
    sys.jacobian(t, y, &mut jac);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut worst = 0.0f64;
    for k in 0..n {
        let h = step[k];
        if h == 0.0 {
            continue; // a mode entry
        }
        let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
        yp[k] += h;
        ym[k] -= h;
        sys.rhs(t, &yp, &mut fp);
        sys.rhs(t, &ym, &mut fm);
        for i in 0..n {
            let num = (fp[i] - fm[i]) / (2.0 * h);
            worst = worst.max((num - jac[(i, k)]).abs() / (1.0 + jac[(i, k)].abs()));
        }
    }
    worst
}

/// A 6-dof structure with a full mass matrix, LuGre and Jenkins contacts.
fn general_system(
    laws: (LuGre, CoulombStribeck),
) -> Result<MechanicalSystem<Box<dyn FrictionLaw>, Harmonic>> {
    let n = 6;
    let mut r = noise(11);
    let a = DMatrix::from_fn(n, n, |_, _| 0.3 * r());
    let mass = &a * a.transpose() + DMatrix::identity(n, n);
    let kb = DMatrix::from_fn(n, n, |_, _| r());
    let stiffness = &kb * kb.transpose() + DMatrix::identity(n, n) * 2.0;
    let damping = &stiffness * 0.01;
    let m = Matrices::new(mass, damping, stiffness)?;
    let (lugre, slider) = laws;
    let contacts: Vec<Contact<Box<dyn FrictionLaw>>> = vec![
        Contact::between(0, 3, 0.5, Box::new(lugre) as Box<dyn FrictionLaw>)?,
        Contact::new(vec![(2, 0.7), (5, -1.2)], 0.8, Box::new(slider) as _)?
            .with_tangential_stiffness(4.0)?,
        Contact::between(1, 4, 0.6, Box::new(slider) as _)?.with_tangential_stiffness(9.0)?,
    ];
    MechanicalSystem::new(
        m,
        contacts,
        Harmonic::per_body(0.8, vec![1.0, 0.0, 0.5], vec![0.0, 0.0, 1.0])?,
    )
}

#[test]
fn general_jacobian_matches_central_differences_in_stick_and_slip() -> Result<()> {
    let lugre = LuGre::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?, 100.0, 10.0, 0.05)?;
    let slider = CoulombStribeck::new(Stribeck::new(0.5, 0.3, 0.2, 2.0)?);
    let sys = general_system((lugre, slider))?;
    assert_eq!(sys.jacobian_structure(), JacobianStructure::Dense);
    assert_eq!(sys.dim(), 12 + 1 + 2 + 2);
    assert_eq!(sys.guards(), 2);
    let mut r = noise(3);
    let mut y: Vec<f64> = (0..sys.dim()).map(|_| 0.5 * r()).collect();
    let z = sys.contact_state_index(0).expect("LuGre z");
    y[z] = 1e-3;
    let mut step = vec![1e-6; sys.dim()];
    for j in 1..3 {
        let s = sys.contact_state_index(j).expect("slider");
        step[s + 1] = 0.0;
        // one contact in stick, the other in slip (mode entries)
        y[s + 1] = if j == 1 { 0.5 } else { -1.0 };
    }
    step[z] = 1e-8;
    let worst = jacobian_mismatch(&sys, 0.7, &y, &step);
    assert!(worst < 1e-6, "Jacobian mismatch {worst:e}");
    // swap stick and slip
    for j in 1..3 {
        let s = sys.contact_state_index(j).expect("slider");
        y[s + 1] = if j == 1 { 1.0 } else { -0.5 };
    }
    let worst = jacobian_mismatch(&sys, 0.7, &y, &step);
    assert!(worst < 1e-6, "Jacobian mismatch {worst:e}");
    Ok(())
}

#[test]
fn a_ring_of_jenkins_contacts_keeps_the_block_structure() -> Result<()> {
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
    let p = ChainParams {
        damping: 0.01,
        normal_load: 0.5,
        coupling: 0.3,
    };
    let ring = MechanicalSystem::jenkins_ring(12, slider, 2.0, Zero, p)?;
    assert_eq!(
        ring.jacobian_structure(),
        JacobianStructure::BlockTridiagonal {
            block: 4,
            blocks: 12,
            cyclic: true
        }
    );
    let mut r = noise(5);
    let mut y: Vec<f64> = (0..ring.dim()).map(|_| r()).collect();
    for j in 0..12 {
        let s = ring.contact_state_index(j).expect("slider");
        y[s + 1] = [0.5, -0.5, 1.0, -1.0][j % 4];
    }
    let mut blocks = BlockTridiagonal::with_structure(ring.jacobian_structure()).expect("block");
    assert!(ring.block_jacobian(0.0, &y, &mut blocks));
    let mut dense = DMatrix::zeros(ring.dim(), ring.dim());
    ring.jacobian(0.0, &y, &mut dense);
    assert_eq!(blocks.to_dense(), dense);
    let step: Vec<f64> = (0..ring.dim())
        .map(|k| if k % 4 == 3 { 0.0 } else { 1e-6 })
        .collect();
    assert!(jacobian_mismatch(&ring, 0.0, &y, &step) < 1e-7);
    Ok(())
}

#[test]
fn bad_models_are_rejected_with_the_offending_parameter() -> Result<()> {
    let law = || Arctangent::new(Stribeck::coulomb(0.3).expect("f"), 100.0).expect("law");
    let eye = |n: usize| DMatrix::<f64>::identity(n, n);
    // non-square, mismatched, NaN, non-symmetric, indefinite
    let e = Matrices::new(DMatrix::zeros(2, 3), eye(2), eye(2)).unwrap_err();
    assert!(matches!(
        e,
        Error::DimensionMismatch {
            expected: 2,
            found: 3,
            ..
        }
    ));
    let e = Matrices::new(eye(2), eye(3), eye(2)).unwrap_err();
    assert!(matches!(e, Error::DimensionMismatch { what, .. } if what.contains("damping")));
    let mut k = eye(2);
    k[(1, 0)] = f64::NAN;
    let e = Matrices::new(eye(2), eye(2), k).unwrap_err();
    assert!(
        matches!(e, Error::InvalidParameter { name: "stiffness", value, .. } if value.is_nan())
    );
    let mut m = eye(2);
    m[(0, 1)] = 0.1;
    assert!(matches!(
        Matrices::new(m, eye(2), eye(2)).unwrap_err(),
        Error::InvalidParameter { name: "mass", .. }
    ));
    let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(matches!(
        Matrices::new(m, eye(2), eye(2)).unwrap_err(),
        Error::InvalidParameter { name: "mass", .. }
    ));
    assert!(Matrices::diagonal(&[], &[], &[]).is_err());
    assert!(Matrices::diagonal(&[1.0], &[0.0, 0.0], &[1.0]).is_err());
    assert!(Matrices::from_triplets(2, &[(0, 2, 1.0)], &[], &[]).is_err());
    // contacts: empty, zero, repeated dof, NaN coefficient, non-positive load
    assert!(Contact::new(vec![], 1.0, law()).is_err());
    assert!(Contact::new(vec![(0, 0.0)], 1.0, law()).is_err());
    assert!(Contact::new(vec![(0, 1.0), (0, -1.0)], 1.0, law()).is_err());
    assert!(Contact::new(vec![(0, f64::NAN)], 1.0, law()).is_err());
    assert!(Contact::between(0, 1, 0.0, law()).is_err());
    assert!(Contact::between(0, 1, f64::NAN, law()).is_err());
    // Jenkins needs a holding-force slider and a positive finite k_t
    let e = Contact::between(0, 1, 1.0, law())?
        .with_tangential_stiffness(1.0)
        .unwrap_err();
    assert!(matches!(e, Error::Unsupported { .. }));
    let slider = CoulombStribeck::new(Stribeck::coulomb(0.3)?);
    assert!(Contact::between(0, 1, 1.0, slider)?
        .with_tangential_stiffness(-1.0)
        .is_err());
    assert!(Contact::between(0, 1, 1.0, slider)?
        .with_tangential_stiffness(f64::INFINITY)
        .is_err());
    assert!(Contact::between(0, 1, 1.0, slider)?
        .with_surface_velocity(f64::NAN)
        .is_err());
    // the system: a direction beyond the dofs, a load matrix of the wrong size or with NaN
    let m = Matrices::diagonal(&[1.0, 1.0], &[0.0, 0.0], &[1.0, 1.0])?;
    let e = MechanicalSystem::new(m.clone(), vec![Contact::between(0, 2, 1.0, law())?], Zero)
        .unwrap_err();
    assert!(matches!(
        e,
        Error::InvalidParameter {
            name: "direction dof",
            ..
        }
    ));
    let sys = MechanicalSystem::new(m, vec![Contact::between(0, 1, 1.0, law())?], Zero)?;
    assert!(sys
        .clone()
        .with_load_distribution(DMatrix::zeros(3, 1))
        .is_err());
    let mut b = DMatrix::zeros(2, 1);
    b[(1, 0)] = f64::NAN;
    assert!(sys.clone().with_load_distribution(b).is_err());
    assert!(sys.clone().with_stick_pull(0.0).is_err());
    assert!(sys.state(0.0, &[0.0], &[0.0, 0.0]).is_err());
    assert!(sys.state(0.0, &[0.0, f64::NAN], &[0.0, 0.0]).is_err());
    assert!(sys.external_force(0.0, &mut [0.0; 3]).is_err());
    assert!(MechanicalSystem::jenkins_ring(2, slider, 1.0, Zero, ChainParams::default()).is_err());
    Ok(())
}

#[test]
fn load_distribution_maps_excitation_bodies_onto_dofs() -> Result<()> {
    // f = B F(t): one harmonic force spread over two dofs, B = (1, −2)ᵀ
    let m = Matrices::diagonal(&[2.0, 1.0], &[0.0, 0.0], &[1.0, 1.0])?;
    let law = Arctangent::new(Stribeck::coulomb(0.3)?, 100.0)?;
    let mut b = DMatrix::zeros(2, 1);
    b[(0, 0)] = 1.0;
    b[(1, 0)] = -2.0;
    let sys = MechanicalSystem::new(
        m,
        vec![Contact::grounded(1, 0.5, law)?],
        Harmonic::per_body(1.0, vec![3.0], vec![PI / 2.0])?,
    )?
    .with_load_distribution(b)?;
    let mut f = [0.0; 2];
    sys.external_force(0.0, &mut f)?;
    assert!((f[0] - 3.0).abs() < 1e-15 && (f[1] + 6.0).abs() < 1e-15);
    // at rest: q̈ = M⁻¹ f, so q̈_0 = 1.5, q̈_1 = −6; input power f·q̇
    let y = sys.state(0.0, &[0.0, 0.0], &[1.0, 1.0])?;
    let mut dy = vec![0.0; sys.dim()];
    let y_rest = sys.rest_state();
    sys.rhs(0.0, &y_rest, &mut dy);
    assert!((dy[sys.velocity_index(0)] - 1.5).abs() < 1e-15);
    assert!((dy[sys.velocity_index(1)] + 6.0).abs() < 1e-15);
    assert!((sys.input_power(0.0, &y) - (3.0 - 6.0)).abs() < 1e-15);
    assert_eq!(sys.excitation_bodies(), 1);
    Ok(())
}

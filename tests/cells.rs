//! The cell layout of `MechanicalSystem` (state interleaved per cell of `g`
//! consecutive degrees of freedom, block-(cyclic-)tridiagonal Jacobian with
//! blocks of up to 8 entries) and the block LU of blocks 5–8.
//!
//! Oracles:
//!
//! * **the same system in the dense layout**: the series-LuGre ring of model
//!   form (iv) (`presets::series_lugre_ring`: blade `i` = dof `2i`, node `i` =
//!   dof `2i + 1`, the residual coupling `κ_open` joins blade `i` to blade
//!   `i + 1`, two dofs apart) is rebuilt with its degrees of freedom permuted
//!   (blades `0…29`, then nodes `30…59`), which no cell of ≤ 4 dofs can
//!   band: the permuted system has the dense layout and the dense LU. Same
//!   equations, other layout, other linear algebra: right-hand sides,
//!   Jacobians and Rodas4 / Rodas5P trajectories must agree to rounding;
//! * **nalgebra's dense LU** (`DMatrix::lu`) for the block LU of block sizes
//!   5–8 on random, block-diagonally dominant block-cyclic matrices.

use nalgebra::DMatrix;
use stickslip::excitation::RampedHalfSine;
use stickslip::integrate::{BlockTridiagonalLu, LinearSolver, Rodas4, Rodas5p};
use stickslip::prelude::*;
use stickslip::presets::{self, SERIES_NODE_MASS};
use stickslip::system::{
    BlockTridiagonal, Contact, JacobianStructure, Matrices, MechanicalSystem, MAX_BLOCK,
};

type Series = MechanicalSystem<LuGre, RampedHalfSine>;

/// Form (iv), 1 ND, case (c) (`ω = 0.56 Ω_1ND,open`), the study's node mass.
fn series() -> Series {
    presets::disk_series_lugre(1, 0.56, SERIES_NODE_MASS).expect("series ring")
}

/// `sys` with dof `i` renamed `perm[i]` (matrices, contact directions, load).
fn permuted(sys: &Series, perm: &[usize]) -> Series {
    let n = sys.dofs();
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut k = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            m[(perm[i], perm[j])] = sys.mass()[(i, j)];
            c[(perm[i], perm[j])] = sys.damping()[(i, j)];
            k[(perm[i], perm[j])] = sys.stiffness()[(i, j)];
        }
    }
    let contacts = sys
        .contact_elements()
        .iter()
        .map(|ct| {
            let dir = ct.direction().iter().map(|&(d, v)| (perm[d], v)).collect();
            Contact::new(dir, ct.normal_load(), *ct.law()).expect("contact")
        })
        .collect();
    let b = sys
        .load_distribution()
        .expect("the ring loads the blades only");
    let mut bp = DMatrix::zeros(n, b.ncols());
    for i in 0..n {
        for j in 0..b.ncols() {
            bp[(perm[i], j)] = b[(i, j)];
        }
    }
    MechanicalSystem::new(
        Matrices::new(m, c, k).expect("matrices"),
        contacts,
        sys.excitation().clone(),
    )
    .expect("permuted ring")
    .with_load_distribution(bp)
    .expect("load")
}

/// Blades first, then nodes.
fn blades_then_nodes(n: usize) -> Vec<usize> {
    (0..n)
        .map(|d| if d % 2 == 0 { d / 2 } else { n / 2 + d / 2 })
        .collect()
}

/// Index map from the state of `a` to that of `b` (`b` = `a` permuted).
fn state_map(a: &Series, b: &Series, perm: &[usize]) -> Vec<usize> {
    let mut map = vec![usize::MAX; a.dim()];
    for i in 0..a.dofs() {
        map[a.position_index(i)] = b.position_index(perm[i]);
        map[a.velocity_index(i)] = b.velocity_index(perm[i]);
    }
    for j in 0..a.contacts() {
        map[a.contact_state_index(j).expect("z")] = b.contact_state_index(j).expect("z");
    }
    map
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// A state of `sys` in motion (transient under the pulses, bristles loaded).
fn moving_state(sys: &Series, t: f64) -> Vec<f64> {
    let traj = solve(
        sys,
        &mut Rodas5p::new(Tolerances::new(1e-6, 1e-9).expect("tol")),
        &sys.rest_state(),
        (0.0, t),
        &SolveOptions::new(Output::Final),
    )
    .expect("series ring integrates");
    traj.last_state().expect("state").to_vec()
}

#[test]
fn series_ring_is_banded_in_cells_of_a_blade_and_its_node() {
    let sys = series();
    // cell i = (blade i, node i): q_b, q̇_b, q_n, q̇_n, z of the node's contact
    assert_eq!(
        sys.jacobian_structure(),
        JacobianStructure::BlockTridiagonal {
            block: 5,
            blocks: 30,
            cyclic: true
        }
    );
    assert_eq!(sys.dim(), 150);
    for i in 0..30 {
        assert_eq!(sys.position_index(2 * i), 5 * i);
        assert_eq!(sys.velocity_index(2 * i), 5 * i + 1);
        assert_eq!(sys.position_index(2 * i + 1), 5 * i + 2);
        assert_eq!(sys.velocity_index(2 * i + 1), 5 * i + 3);
        assert_eq!(sys.contact_state_index(i), Some(5 * i + 4));
    }
    // past the last dof: an index past the state, no panic
    assert!(sys.position_index(60) >= sys.dim());
    // the permuted ring (blade–node pairs 30 dofs apart) has no cell structure
    let p = permuted(&sys, &blades_then_nodes(60));
    assert_eq!(p.jacobian_structure(), JacobianStructure::Dense);
    assert_eq!(p.dim(), 150);
    assert_eq!(p.position_index(1), 2);
}

#[test]
fn cells_are_the_smallest_divisor_that_bands_the_couplings() -> Result<()> {
    // springs to the first and second neighbour of an open chain of n dofs
    let chain =
        |n: usize, reach: usize, contacts: usize| -> Result<MechanicalSystem<LuGre, Zero>> {
            let mut k = Vec::new();
            for i in 0..n {
                k.push((i, i, 1.0));
                for d in 1..=reach {
                    if i + d < n {
                        k.extend([
                            (i, i, 0.1),
                            (i + d, i + d, 0.1),
                            (i, i + d, -0.1),
                            (i + d, i, -0.1),
                        ]);
                    }
                }
            }
            let m: Vec<_> = (0..n).map(|i| (i, i, 1.0)).collect();
            let c: Vec<_> = (0..n).map(|i| (i, i, 0.02)).collect();
            let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.1, 2.0)?, 1e4, 100.0, 0.0)?;
            let cs = (0..contacts)
                .map(|i| Contact::between(i, i + 1, 1.0, law))
                .collect::<Result<Vec<_>>>()?;
            MechanicalSystem::new(Matrices::from_triplets(n, &m, &c, &k)?, cs, Zero)
        };
    let block = |s: &MechanicalSystem<LuGre, Zero>| match s.jacobian_structure() {
        JacobianStructure::BlockTridiagonal {
            block,
            blocks,
            cyclic,
        } => Some((block, blocks, cyclic)),
        _ => None,
    };
    // nearest neighbours: one dof per cell (unchanged layout)
    assert_eq!(block(&chain(12, 1, 0)?), Some((2, 12, false)));
    // second neighbours, 12 dofs: cells of 2
    let s = chain(12, 2, 0)?;
    assert_eq!(block(&s), Some((4, 6, false)));
    assert_eq!((s.position_index(3), s.velocity_index(3)), (6, 7));
    // 15 dofs: 2 does not divide 15, cells of 3
    assert_eq!(block(&chain(15, 2, 0)?), Some((6, 5, false)));
    // 9 dofs: three cells of 3 would hold every block; the dense layout
    assert_eq!(block(&chain(9, 2, 0)?), None);
    // a LuGre z per contact on dofs 0..3: the cell of dofs 0, 1 carries two
    let s = chain(12, 2, 3)?;
    assert_eq!(block(&s), Some((6, 6, false)));
    assert_eq!(s.contact_state_index(0), Some(4));
    assert_eq!(s.contact_state_index(1), Some(5));
    assert_eq!(s.contact_state_index(2), Some(10));
    // third neighbours of 10 dofs: no divisor ≤ 4 with ≥ 2 cells bands them
    // except 5 (stride 10 > MAX_BLOCK): the dense layout
    assert_eq!(block(&chain(10, 3, 0)?), None);
    assert_eq!(chain(10, 3, 0)?.dim(), 20);
    // reach 5 in 12 dofs: cells of 2 or 3 skip a cell, three cells of 4 are
    // too few (every block present); dense
    assert_eq!(block(&chain(12, 5, 0)?), None);
    // reach 9 in 16 dofs: cells of 2 or 4 skip a cell (not a corner); dense
    assert_eq!(block(&chain(16, 9, 0)?), None);
    Ok(())
}

#[test]
fn cell_layout_gives_the_right_hand_side_and_jacobian_of_the_dense_layout() {
    let sys = series();
    let perm = blades_then_nodes(60);
    let p = permuted(&sys, &perm);
    let map = state_map(&sys, &p, &perm);
    let t = 3.0;
    let y = moving_state(&sys, t);
    let mut yp = vec![0.0; 150];
    for (i, &k) in map.iter().enumerate() {
        yp[k] = y[i];
    }
    let (mut f, mut fp) = (vec![0.0; 150], vec![0.0; 150]);
    sys.rhs(t, &y, &mut f);
    p.rhs(t, &yp, &mut fp);
    let fp_back: Vec<f64> = map.iter().map(|&k| fp[k]).collect();
    let d = max_rel_diff(&f, &fp_back);
    assert!(d < 1e-14, "right-hand sides differ by {d:e}");
    assert!(f.iter().any(|v| v.abs() > 1e-3), "a state in motion");
    // the block Jacobian holds exactly the system's dense Jacobian …
    let mut blocks = BlockTridiagonal::with_structure(sys.jacobian_structure()).expect("blocks");
    assert!(sys.block_jacobian(t, &y, &mut blocks));
    let mut dense = DMatrix::zeros(150, 150);
    sys.jacobian(t, &y, &mut dense);
    assert_eq!(blocks.to_dense(), dense);
    // … which is the permuted system's Jacobian, and a finite difference of f
    let mut dp = DMatrix::zeros(150, 150);
    p.jacobian(t, &yp, &mut dp);
    let scale = dense.amax();
    let mut worst = 0.0f64;
    for r in 0..150 {
        for c in 0..150 {
            worst = worst.max((dense[(r, c)] - dp[(map[r], map[c])]).abs());
        }
    }
    assert!(worst <= 1e-14 * scale, "Jacobians differ by {worst:e}");
    let mut fd_worst = 0.0f64;
    for c in 0..150 {
        let h = 1e-7 * (1.0 + y[c].abs());
        let (mut yh, mut yl) = (y.clone(), y.clone());
        yh[c] += h;
        yl[c] -= h;
        let (mut fh, mut fl) = (vec![0.0; 150], vec![0.0; 150]);
        sys.rhs(t, &yh, &mut fh);
        sys.rhs(t, &yl, &mut fl);
        for r in 0..150 {
            let fd = (fh[r] - fl[r]) / (2.0 * h);
            fd_worst = fd_worst.max((fd - dense[(r, c)]).abs());
        }
    }
    // measured 5.9e-5 of the scale (the bristle rows, σ0|v|/g(v) curved at
    // small |v|, and the 1/m_n node rows); a layout error is O(scale)
    assert!(
        fd_worst < 3e-4 * scale,
        "Jacobian against central differences: {fd_worst:e} (scale {scale:e})"
    );
}

/// `sys` and its permutation `p` integrated over `span` by `make()`.
fn compare_runs<I: Integrator<Series>>(make: impl Fn() -> I, what: &str, bound: f64) -> Result<()> {
    let sys = series();
    let perm = blades_then_nodes(60);
    let p = permuted(&sys, &perm);
    let map = state_map(&sys, &p, &perm);
    let span = (0.0, 4.0);
    let opts = SolveOptions::new(Output::Final);
    let a = solve(&sys, &mut make(), &sys.rest_state(), span, &opts)?;
    let b = solve(&p, &mut make(), &p.rest_state(), span, &opts)?;
    let ya = a.last_state().expect("state");
    let yb = b.last_state().expect("state");
    let back: Vec<f64> = map.iter().map(|&k| yb[k]).collect();
    let d = max_rel_diff(ya, &back);
    eprintln!(
        "{what}: cell layout {} steps, dense layout {} steps, relative difference {d:e}",
        a.stats.accepted, b.stats.accepted
    );
    assert!(
        ya.iter().map(|v| v.abs()).fold(0.0, f64::max) > 0.1,
        "the ring moves"
    );
    assert!(d < bound, "{what}: relative difference {d:e}");
    Ok(())
}

#[test]
fn cell_and_dense_layouts_give_the_same_rodas4_trajectory() -> Result<()> {
    let tol = Tolerances::new(1e-8, 1e-10)?;
    compare_runs(
        || {
            let r = Rodas4::new(tol);
            assert_eq!(r.linear_solver(), LinearSolver::Auto);
            r
        },
        "Rodas4",
        1e-10,
    )
}

#[test]
fn cell_and_dense_layouts_give_the_same_rodas5p_trajectory() -> Result<()> {
    let tol = Tolerances::new(1e-8, 1e-10)?;
    compare_runs(|| Rodas5p::new(tol), "Rodas5p", 1e-10)?;
    // fixed steps: no step-size control to amplify rounding
    compare_runs(
        || Rodas5p::fixed_step(1e-3).expect("step"),
        "Rodas5p fixed",
        1e-11,
    )
}

#[test]
fn cell_layout_takes_the_block_solver_and_matches_its_dense_lu() -> Result<()> {
    let sys = series();
    let tol = Tolerances::new(1e-8, 1e-10)?;
    let y0 = moving_state(&sys, 2.0);
    let mut block = Rodas5p::new(tol);
    let mut dense = Rodas5p::new(tol).with_linear_solver(LinearSolver::Dense);
    block.init(&sys, 2.0, &y0, 3.0)?;
    dense.init(&sys, 2.0, &y0, 3.0)?;
    assert!(block.uses_block_solver());
    assert!(!dense.uses_block_solver());
    block.step(&sys)?;
    dense.step(&sys)?;
    assert_eq!(block.t(), dense.t());
    let d = max_rel_diff(dense.state(), block.state());
    assert!(d < 1e-13, "one step: block vs dense LU {d:e}");
    Ok(())
}

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn block_lu_of_blocks_5_to_8_matches_nalgebra_dense_lu() -> Result<()> {
    assert_eq!(MAX_BLOCK, 8);
    for b in 5..=MAX_BLOCK {
        for (n, cyclic) in [
            (1, false),
            (2, false),
            (7, false),
            (3, true),
            (4, true),
            (30, true),
        ] {
            let mut seed = 1000 + (10 * b + n) as u64;
            let mut a = BlockTridiagonal::new(b, n, cyclic)?;
            let dim = a.dim();
            for r in 0..dim {
                for c in 0..dim {
                    if let Some(e) = a.entry_mut(r, c) {
                        *e = lcg(&mut seed);
                    }
                }
            }
            // σ I − A block-diagonally dominant: σ above the row sums of |A|
            let shift = 3.0 * b as f64 + 1.0;
            let mut lu = BlockTridiagonalLu::new(a.structure())?;
            lu.factor_shifted(shift, &a)?;
            let m =
                DMatrix::from_fn(dim, dim, |r, c| if r == c { shift } else { 0.0 }) - a.to_dense();
            let rhs: Vec<f64> = (0..dim).map(|_| lcg(&mut seed)).collect();
            let want = m
                .clone()
                .lu()
                .solve(&nalgebra::DVector::from_column_slice(&rhs))
                .expect("regular");
            let mut x = rhs.clone();
            lu.solve(&mut x)?;
            let err = x
                .iter()
                .zip(want.iter())
                .map(|(p, q)| (p - q).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-13, "b {b} n {n} cyclic {cyclic}: {err:e}");
        }
    }
    // above MAX_BLOCK: refused
    assert!(
        BlockTridiagonalLu::new(JacobianStructure::BlockTridiagonal {
            block: MAX_BLOCK + 1,
            blocks: 4,
            cyclic: true
        })
        .is_err()
    );
    Ok(())
}

//! The `O(N)` banded Delassus path of the Moreau–Jean scheme against the
//! dense path (the oracle: the same one-step problem solved with `G` formed
//! explicitly), on rings of the paper's disk pattern.

use stickslip::nonsmooth::{DelassusForm, MoreauJean, MoreauJeanRun, MoreauJeanSettings};
use stickslip::prelude::*;
use stickslip::presets;
use stickslip::system::{Contact, Matrices, MechanicalSystem};

/// The ring of `examples/nonsmooth_cost.rs`: unit blades, residual coupling
/// `κ_open`, set-valued contacts between neighbours, a 1-ND running wave.
fn ring(n: usize, amplitude: f64) -> MechanicalSystem<CoulombStribeck, RampedHalfSine> {
    let kappa = presets::kappa_open();
    let mut k = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        k.push((i, i, 1.0 + 2.0 * kappa));
        k.push((i, j, -kappa));
        k.push((j, i, -kappa));
    }
    let m: Vec<(usize, usize, f64)> = (0..n).map(|i| (i, i, 1.0)).collect();
    let c: Vec<(usize, usize, f64)> = (0..n)
        .map(|i| (i, i, 2.0 * presets::DISK_DAMPING))
        .collect();
    let law = CoulombStribeck::new(presets::stribeck().unwrap());
    let contacts = (0..n)
        .map(|i| Contact::between(i, (i + 1) % n, presets::DISK_LOAD, law).unwrap())
        .collect();
    let omega = 0.78 * presets::omega_nd_open(1);
    let wave = RampedHalfSine::running_wave(amplitude, 1.0, omega, n, 1).unwrap();
    MechanicalSystem::new(
        Matrices::from_triplets(n, &m, &c, &k).unwrap(),
        contacts,
        wave,
    )
    .unwrap()
}

fn run(
    sys: &MechanicalSystem<CoulombStribeck, RampedHalfSine>,
    form: DelassusForm,
    steps: usize,
) -> (bool, MoreauJeanRun) {
    let n = sys.dofs();
    let h = 5e-3;
    let mut mj = MoreauJean::new(sys, MoreauJeanSettings::new(h).unwrap().delassus(form)).unwrap();
    let banded = mj.is_banded();
    let r = mj
        .run(&vec![0.0; n], &vec![0.0; n], (0.0, steps as f64 * h))
        .unwrap();
    (banded, r)
}

fn compare(n: usize, steps: usize, amplitude: f64) {
    let sys = ring(n, amplitude);
    let (bd, dense) = run(&sys, DelassusForm::Dense, steps);
    let (bb, banded) = run(&sys, DelassusForm::Banded, steps);
    assert!(!bd && bb);
    assert_eq!(dense.len(), banded.len());
    let (mut dq, mut dv, mut dp, mut flips, mut stuck) = (0.0f64, 0.0f64, 0.0f64, 0, 0);
    let (mut qmax, mut vmax) = (0.0f64, 0.0f64);
    for k in 0..dense.len() {
        for i in 0..n {
            dq = dq.max((dense.q(k)[i] - banded.q(k)[i]).abs());
            dv = dv.max((dense.v(k)[i] - banded.v(k)[i]).abs());
            qmax = qmax.max(dense.q(k)[i].abs());
            vmax = vmax.max(dense.v(k)[i].abs());
        }
        for j in 0..n {
            dp = dp.max((dense.impulse(k, j) - banded.impulse(k, j)).abs());
            flips += usize::from(dense.stuck(k, j) != banded.stuck(k, j));
            stuck += usize::from(dense.stuck(k, j));
        }
    }
    eprintln!("N = {n}: |Δq| {dq:.2e} (max |q| {qmax:.2}), |Δv| {dv:.2e} (max |v| {vmax:.2}), |ΔP| {dp:.2e}, {flips} mode differences, {stuck} stuck samples");
    // the run is a real stick-slip run: both modes occur
    assert!(
        stuck > 0 && stuck < dense.len() * n,
        "{stuck} of {}",
        dense.len() * n
    );
    assert_eq!(flips, 0);
    assert!(dq < 1e-12 && dv < 1e-12, "Δq {dq:e}, Δv {dv:e}");
    let da = (dense.audit().contact.iter().sum::<f64>()
        - banded.audit().contact.iter().sum::<f64>())
    .abs();
    assert!(da < 1e-12, "dissipated energy differs by {da:e}");
}

#[test]
fn banded_path_reproduces_the_dense_path_on_six_blades() {
    compare(6, 2000, 4.0);
}

#[test]
fn banded_path_reproduces_the_dense_path_on_thirty_blades() {
    compare(30, 2000, 1.0);
}

#[test]
fn auto_form_is_banded_from_sixty_four_dofs_and_refuses_banded_on_dense_structures() {
    let sys = ring(64, 1.0);
    let s = MoreauJeanSettings::new(5e-3).unwrap();
    assert!(MoreauJean::new(&sys, s).unwrap().is_banded());
    assert!(MoreauJean::new(&sys, s).unwrap().delassus().is_none());
    let small = ring(30, 1.0);
    assert!(!MoreauJean::new(&small, s).unwrap().is_banded());
    // a contact between dofs 0 and 3 of a six-dof ring is not banded
    let law = CoulombStribeck::new(presets::stribeck().unwrap());
    let m = Matrices::diagonal(&[1.0; 6], &[0.0; 6], &[1.0; 6]).unwrap();
    let far =
        MechanicalSystem::new(m, vec![Contact::between(0, 3, 1.0, law).unwrap()], Zero).unwrap();
    let e = MoreauJean::new(&far, s.delassus(DelassusForm::Banded));
    assert!(matches!(e, Err(Error::Unsupported { .. })));
    assert!(!MoreauJean::new(&far, s).unwrap().is_banded());
}

/// A ring of 3000 blades, 400 steps from rest: slow in the dev profile
/// (`cargo test --release --test nonsmooth_banded -- --ignored`).
#[test]
#[ignore]
fn ring_of_three_thousand_blades_runs_without_fallback() {
    let n = 3000;
    let sys = ring(n, 1.0);
    let h = 5e-3;
    // the first steps need O(N) active-set iterations (slip fronts move by
    // one contact per iteration)
    let s = MoreauJeanSettings::new(h)
        .unwrap()
        .max_iterations(2 * n + 100, 2);
    let mut mj = MoreauJean::new(&sys, s).unwrap();
    assert!(mj.is_banded());
    let r = mj
        .run(&vec![0.0; n], &vec![0.0; n], (0.0, 400.0 * h))
        .unwrap();
    let st = r.stats();
    eprintln!("{st:?}");
    assert_eq!(st.fallbacks, 0);
    assert!(st.max_residual <= 1e-10);
}

/// Issue 13, iteration growth: from rest, the 1-ND ring's stuck stretches
/// break, the active-set rule releases every contact whose stuck impulse
/// exceeds its box, and the plain primal–dual active set contracts each
/// over-released stretch by one contact per iteration and front (32
/// iterations in one step at `N = 300` here; 276 at `N = 3000` in
/// `examples/nonsmooth_cost.rs`). With the front walk the most iterations
/// in a step must stay ≤ 10 for `N = 30` and for `N = 300`, whose stretches
/// are ten times longer. Oracle: the one-step problem has a unique solution here
/// (Coulomb–Stribeck without a kinetic drop, MJ-8 holds), so the plain
/// active set — a different iteration — must give the same trajectory and
/// modes; and the plain run must really need many iterations at `N = 300`
/// (the test exercises the front motion).
#[test]
fn front_walk_bounds_the_iterations_of_long_slip_fronts() {
    let h = 5e-3;
    let steps = 100;
    // ten times the bench's amplitude: the long slip stretches form within 100 steps
    let amp = 10.0;
    let mut most = Vec::new();
    for n in [30usize, 300] {
        let sys = ring(n, amp);
        let mut runs = Vec::new();
        for walk in [false, true] {
            let s = MoreauJeanSettings::new(h)
                .unwrap()
                .delassus(DelassusForm::Banded)
                .max_iterations(2 * n + 100, 20)
                .front_walk(walk);
            let mut mj = MoreauJean::new(&sys, s).unwrap();
            assert!(mj.uniqueness().unique() && !mj.uniqueness().kinetic_drop);
            runs.push(
                mj.run(&vec![0.0; n], &vec![0.0; n], (0.0, steps as f64 * h))
                    .unwrap(),
            );
        }
        let (plain, walk) = (&runs[0], &runs[1]);
        eprintln!(
            "N = {n}: most iterations in a step {} plain, {} with the front walk; iterations per step {:.2} plain, {:.2} walk",
            plain.stats().max_iterations,
            walk.stats().max_iterations,
            plain.stats().iterations as f64 / steps as f64,
            walk.stats().iterations as f64 / steps as f64,
        );
        assert_eq!(walk.stats().fallbacks, 0);
        assert!(walk.stats().max_residual <= 1e-10);
        let (mut dq, mut flips) = (0.0f64, 0);
        for k in 0..plain.len() {
            for i in 0..n {
                dq = dq.max((plain.q(k)[i] - walk.q(k)[i]).abs());
                dq = dq.max((plain.v(k)[i] - walk.v(k)[i]).abs());
                flips += usize::from(plain.stuck(k, i) != walk.stuck(k, i));
            }
        }
        assert!(dq < 1e-9, "N = {n}: the two iterations differ by {dq:e}");
        assert_eq!(flips, 0, "N = {n}: stick flags differ");
        most.push((plain.stats().max_iterations, walk.stats().max_iterations));
    }
    assert!(most[1].0 > 20, "plain active set at N = 300: {:?}", most[1]);
    for &(_, w) in &most {
        assert!(w <= 10, "front walk: {most:?}");
    }
}

/// Above 256 contacts the banded path takes `G_jj` from the `O(N)`
/// selected inversion of `W` (`docs/model.md`, "Banded Delassus operator").
/// On a 300-dof ring of three-dof contacts (each the motion of dof `i`
/// against the mean of its neighbours, `w = ½e_{i−1} − e_i + ½e_{i+1}`,
/// dofs two apart in one contact, also across the ring's closure) with
/// unequal loads and a consistent mass matrix, the single-contact condition `max_j h N_j L_j G_jj` of
/// (MJ-8) equals the dense path's, whose `G` is formed column by column
/// from a dense LU of `W` (the oracle). Before the fix the pair
/// `(i − 1, i + 1)` read the corner entry of `W⁻¹`: 2.4 % low here.
#[test]
fn banded_diagonal_of_three_dof_contacts_equals_the_dense_one() {
    let n = 300;
    let kappa = presets::kappa_open();
    let mut k = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        k.push((i, i, 1.0 + 2.0 * kappa));
        k.push((i, j, -kappa));
        k.push((j, i, -kappa));
    }
    // a consistent (tridiagonal) mass matrix couples neighbours in W at any h
    let mut m: Vec<(usize, usize, f64)> = (0..n)
        .map(|i| (i, i, 1.0 + 0.01 * (i % 7) as f64))
        .collect();
    for i in 0..n {
        let j = (i + 1) % n;
        m.push((i, j, 0.3));
        m.push((j, i, 0.3));
    }
    // a gentle Stribeck slope: the O(N) bound proves (MJ-8), so the banded
    // path keeps the fast diagonal (no column-by-column fallback)
    let law = CoulombStribeck::new(Stribeck::new(0.4, 0.3, 1.0, 2.0).unwrap());
    let contacts: Vec<_> = (0..n)
        .map(|i| {
            let dir = vec![((i + n - 1) % n, 0.5), (i, -1.0), ((i + 1) % n, 0.5)];
            Contact::new(dir, 1.0 + 0.001 * ((i * 37) % 101) as f64, law).unwrap()
        })
        .collect();
    let sys = MechanicalSystem::new(
        Matrices::from_triplets(n, &m, &[], &k).unwrap(),
        contacts,
        Zero,
    )
    .unwrap();
    let settings = MoreauJeanSettings::new(1e-2).unwrap();
    let dense = MoreauJean::new(&sys, settings.delassus(DelassusForm::Dense)).unwrap();
    let banded = MoreauJean::new(&sys, settings.delassus(DelassusForm::Banded)).unwrap();
    assert!(banded.is_banded() && !dense.is_banded());
    let (d, b) = (dense.uniqueness().diagonal, banded.uniqueness().diagonal);
    assert!(banded.uniqueness().unique() && !banded.uniqueness().exact);
    assert!(
        d > 0.0 && (b - d).abs() <= 1e-12 * d,
        "banded {b} vs dense {d}"
    );
}

/// Local Newton steps (`MoreauJeanSettings::local_newton`, `docs/model.md`
/// "Local Newton steps") restrict the Newton steps after the first of a time
/// step to the contacts not yet within the stopping test and those coupled
/// to them; the stopping test stays the per-contact test of the whole
/// problem (MJ-7). Oracle: the same run with every Newton step solved on all
/// contacts by the block LU of (MJ-9) (an independent factorisation of the
/// full system, not the local block elimination). The per-contact
/// dissipated energy — the quantity of the 1 % accuracy — must agree
/// to far below that (measured: 6.5·10⁻¹⁰ relative on 300 blades over 2000
/// steps, `examples/nonsmooth_cost.rs` set-up), the stick times to one step,
/// and local steps must actually have been taken.
#[test]
fn local_newton_steps_give_the_global_solution_within_the_tolerance() {
    let n = 300;
    let steps = 800;
    let h = 5e-3;
    let sys = ring(n, 1.0);
    let go = |local: bool| {
        let s = MoreauJeanSettings::new(h)
            .unwrap()
            .delassus(DelassusForm::Banded)
            .record_every(100)
            .max_iterations(2 * n + 100, 20)
            .local_newton(local);
        let mut mj = MoreauJean::new(&sys, s).unwrap();
        mj.run(&vec![0.0; n], &vec![0.0; n], (0.0, steps as f64 * h))
            .unwrap()
    };
    let (local, global) = (go(true), go(false));
    let (sl, sg) = (local.stats(), global.stats());
    println!("local {sl:?}\nglobal {sg:?}");
    assert_eq!(sg.local_newton, 0);
    assert!(
        sl.local_newton * 5 > sl.newton,
        "local steps taken: {} of {}",
        sl.local_newton,
        sl.newton
    );
    assert!(sl.max_residual <= 1e-10 && sg.max_residual <= 1e-10);
    let emax = (0..n)
        .map(|j| global.dissipated_energy(j).abs())
        .fold(0.0, f64::max);
    assert!(emax > 0.0);
    let (mut de, mut dt) = (0.0f64, 0.0f64);
    for j in 0..n {
        de = de.max((local.dissipated_energy(j) - global.dissipated_energy(j)).abs() / emax);
        dt = dt.max((local.stick_time(j) - global.stick_time(j)).abs());
    }
    let k = local.len() - 1;
    let dq = (0..n)
        .map(|i| (local.q(k)[i] - global.q(k)[i]).abs())
        .fold(0.0, f64::max);
    println!(
        "dissipated energy per contact: {de:.2e} of the largest; stick time {dt:.2e}; q {dq:.2e}"
    );
    assert!(de < 1e-7, "dissipated energy per contact differs by {de:e}");
    assert!(dt <= h * 1.000001, "stick time differs by {dt}");
    assert!(dq < 1e-8, "end positions differ by {dq}");
    // the iteration count is the global one's: the local step is the
    // Newton step to round-off
    assert!(sl.iterations.abs_diff(sg.iterations) * 100 <= sg.iterations);
}

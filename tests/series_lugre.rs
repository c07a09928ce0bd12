//! Model form (iv) of the disk contact (`presets::series_lugre_ring`): a spring
//! `k_s` in series with the stiff LuGre law (σ0 = 10⁴) through a small node
//! mass, in parallel with `κ_open`. Its two limits against independent oracles:
//!
//! * **stuck** (bristles as springs `σ0 n0`): the blade frequencies are Table 1's
//!   bonded column of the discrete model (literature values: 1 ND 47.47 Hz,
//!   2 ND 58.72 Hz, 0 ND 43.00 Hz), through the crate's chain modal analysis
//!   with the series stiffness condensed, and through the full 60-degree-of-
//!   freedom eigenproblem with the node masses (two values of the node mass);
//! * **sliding** at a constant speed: the transmitted force is the kinetic
//!   friction force `N g(v)` of the Stribeck curve (closed form, eq. 2), and
//!   the spring carries it.

use nalgebra::DMatrix;
use stickslip::analysis::modal::modes;
use stickslip::excitation::Zero;
use stickslip::integrate::{solve, Output, Rodas5p, SolveOptions, Tolerances};
use stickslip::presets::{self, BLADES, BLADE_FREQUENCY_HZ, DISK_LOAD, OSCILLATOR_SIGMA0};
use stickslip::system::{Contact, FrictionSystem, Matrices, MechanicalSystem, OdeSystem, Topology};

/// Table 1, discrete model, bonded contacts (Hz).
const TABLE1_BONDED_1ND: f64 = 47.47;
const TABLE1_BONDED_2ND: f64 = 58.72;

#[test]
fn stuck_series_element_has_the_bonded_stiffness_of_table_1() {
    let ks = presets::series_spring(DISK_LOAD).unwrap();
    let bristles = OSCILLATOR_SIGMA0 * DISK_LOAD;
    // condensed: the springs in series, in parallel with κ_open
    let k_series = 1.0 / (1.0 / ks + 1.0 / bristles) + presets::kappa_open();
    let m = modes(&[1.0; BLADES], &[k_series; BLADES], Topology::Cyclic).unwrap();
    let hz = |nd: usize| {
        m.iter()
            .find(|m| m.nodal_diameter == nd)
            .map(|m| m.frequency * BLADE_FREQUENCY_HZ)
            .unwrap()
    };
    assert!((hz(0) - 43.0).abs() < 1e-9, "0 ND {}", hz(0));
    assert!((hz(1) - TABLE1_BONDED_1ND).abs() < 5e-3, "1 ND {}", hz(1));
    // 2 ND follows from the 1-ND calibration (Table 1 prints 58.72)
    assert!((hz(2) - TABLE1_BONDED_2ND).abs() < 1e-2, "2 ND {}", hz(2));
    // the spring is stiffer than the bonded coupling it stands for
    assert!(ks > presets::kappa_bonded() - presets::kappa_open());
}

/// Frequencies (Hz) of the linearised ring with the bristles stuck:
/// `K + Σ σ0 N w wᵀ` against `M`, from the system's own matrices.
fn stuck_frequencies(node_mass: f64) -> Vec<f64> {
    let sys = presets::series_lugre_ring(Zero, node_mass).unwrap();
    let n = sys.dofs();
    let mut k = sys.stiffness().clone();
    for c in sys.contact_elements() {
        let s = OSCILLATOR_SIGMA0 * c.normal_load();
        for &(a, va) in c.direction() {
            for &(b, vb) in c.direction() {
                k[(a, b)] += s * va * vb;
            }
        }
    }
    // M diagonal: M^{-1/2} K M^{-1/2}
    let mut a = DMatrix::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            a[(i, j)] = k[(i, j)] / (sys.mass()[(i, i)] * sys.mass()[(j, j)]).sqrt();
        }
    }
    let mut f: Vec<f64> = a
        .symmetric_eigenvalues()
        .iter()
        .map(|l| l.max(0.0).sqrt() * BLADE_FREQUENCY_HZ)
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

#[test]
fn node_mass_leaves_the_blade_band_and_its_frequencies() {
    for node_mass in [presets::SERIES_NODE_MASS, 0.1 * presets::SERIES_NODE_MASS] {
        let f = stuck_frequencies(node_mass);
        assert_eq!(f.len(), 2 * BLADES);
        // the blade band: 0 ND, then the 1-ND pair at Table 1's bonded value;
        // the stuck node rides with the blades and adds its mass: in the
        // rigid-node limit every frequency is divided by √(1 + m_n) (exact
        // for 0 ND, where no spring deforms)
        let rigid = |f_hz: f64| f_hz / (1.0 + node_mass).sqrt();
        assert!(
            (f[0] - rigid(43.0)).abs() < 1e-6 * 43.0,
            "m_n = {node_mass}: {} vs {}",
            f[0],
            rigid(43.0)
        );
        for &v in &f[1..3] {
            let tol = 0.05e-2 * TABLE1_BONDED_1ND + 5e-3; // 0.05 % and Table 1's last digit
            assert!(
                (v - rigid(TABLE1_BONDED_1ND)).abs() < tol,
                "m_n = {node_mass}: 1 ND {v}"
            );
        }
        for &v in &f[3..5] {
            let tol = 0.05e-2 * TABLE1_BONDED_2ND + 1e-2;
            assert!(
                (v - rigid(TABLE1_BONDED_2ND)).abs() < tol,
                "m_n = {node_mass}: 2 ND {v}"
            );
        }
        // the 30 node modes lie far above the band: ≥ √(σ0 n0 / m_n) / 2
        let node = (OSCILLATOR_SIGMA0 * DISK_LOAD / node_mass).sqrt() * BLADE_FREQUENCY_HZ;
        assert!(
            f[BLADES] > 0.5 * node,
            "m_n = {node_mass}: {} vs {node}",
            f[BLADES]
        );
        // top of the blade band: 15 ND, √(1 + 4κ_bonded) blade frequencies
        let top = (1.0 + 4.0 * presets::kappa_bonded()).sqrt() * BLADE_FREQUENCY_HZ;
        assert!(
            (f[BLADES - 1] - top).abs() < 0.01 * top,
            "{} vs {top}",
            f[BLADES - 1]
        );
    }
}

#[test]
fn sliding_series_element_transmits_the_kinetic_force() {
    // node of mass m_n on the spring k_s (blade held at 0), its LuGre contact
    // against a surface moving at v0: in steady sliding λ = N g(v0), carried
    // by the spring, k_s s = λ. The node would ring on k_s at √(k_s/m_n) ≈ 69,
    // undamped while sliding (the Stribeck curve is flat at v0 = 10 v_S); the
    // test rig damps it (ζ = 0.5, no force at rest), so the ringing is gone
    // after the first time units.
    let ks = presets::series_spring(DISK_LOAD).unwrap();
    let v0 = 1.0;
    let c = Contact::grounded(0, DISK_LOAD, presets::oscillator_law().unwrap())
        .unwrap()
        .with_surface_velocity(v0)
        .unwrap();
    let mn = presets::SERIES_NODE_MASS;
    let m = Matrices::diagonal(&[mn], &[(ks * mn).sqrt()], &[ks]).unwrap();
    let sys = MechanicalSystem::new(m, vec![c], Zero).unwrap();
    let y0 = vec![0.0; sys.dim()];
    let grid: Vec<f64> = (0..=4000)
        .map(|k| 20.0 + 10.0 * f64::from(k) / 4000.0)
        .collect();
    let tr = solve(
        &sys,
        &mut Rodas5p::new(Tolerances::new(1e-9, 1e-11).unwrap()),
        &y0,
        (0.0, 30.0),
        &SolveOptions::new(Output::Grid(grid)),
    )
    .unwrap();
    let y = tr.last_state().unwrap();
    // eq. 2: g(v) = f_d + (f_s − f_d) exp(−(v/v_S)^α)
    let g = presets::F_D
        + (presets::F_S - presets::F_D) * (-(v0 / presets::V_S).powf(presets::ALPHA)).exp();
    let kinetic = DISK_LOAD * g;
    let lambda = sys.contact_force(0, 30.0, y);
    assert!(
        (lambda - kinetic).abs() < 1e-6 * kinetic,
        "{lambda} vs {kinetic}"
    );
    for (t, y) in tr.iter() {
        let lam = sys.contact_force(0, t, y);
        assert!(
            (lam - kinetic).abs() < 1e-6 * kinetic,
            "t = {t}: {lam} vs {kinetic}"
        );
        let spring = ks * y[sys.position_index(0)];
        assert!(
            (spring - kinetic).abs() < 1e-6 * kinetic,
            "t = {t}: spring {spring} vs {kinetic}"
        );
        // sliding: the node at rest, the relative velocity the surface speed
        assert!((sys.relative_velocity(0, y) - v0).abs() < 1e-6);
    }
}

/// `g(v)` of eq. 2 and `σ1(v) = σ1 exp(−(v/v_d)²)` of the oscillator law
/// (`presets::oscillator_law`: σ1 = √σ0, `v_d = v_S`), written out here.
fn stribeck_g(v: f64) -> f64 {
    presets::F_D
        + (presets::F_S - presets::F_D) * (-(v.abs() / presets::V_S).powf(presets::ALPHA)).exp()
}
fn micro_damping(v: f64) -> f64 {
    OSCILLATOR_SIGMA0.sqrt() * (-(v / presets::V_S).powi(2)).exp()
}

/// Smallest dissipation rate per unit load of the oscillator law at speed
/// `v` over the invariant set `|σ0 z| ≤ f_s` (docs/model.md, "LuGre
/// passivity"): with `a = σ0 z`, `D = a²|v|/g + σ1(v) v (v − a|v|/g)` is a
/// parabola in `a` with vertex `a* = σ1(v) v/2`, so the minimum is at `a*`
/// clamped to `[−f_s, f_s]`. Where `D` can be negative the vertex lies
/// beyond `f_s` (checked in the test) and the minimum is at `a = f_s sign v`:
/// `D_min = |v| (f_s²/g − σ1(v) |v| (f_s/g − 1))`.
fn worst_dissipation(v: f64) -> f64 {
    let (g, fs, s1) = (stribeck_g(v), presets::F_S, micro_damping(v));
    let a = (0.5 * s1 * v).clamp(-fs, fs);
    a * a * v.abs() / g + s1 * v * (v - a * v.abs() / g)
}

/// The band of speeds `(v1, v2)` where [`worst_dissipation`] is negative, by
/// bisection on the closed form (one sign change each side of 0.1).
fn non_passive_band() -> (f64, f64) {
    let root = |mut lo: f64, mut hi: f64| {
        let s = worst_dissipation(lo).signum();
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if worst_dissipation(mid).signum() == s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    (root(0.01, 0.1), root(0.1, 0.4))
}

#[test]
fn oscillator_lugre_dissipation_is_slip_plus_micro_damping_and_negative_only_in_a_band() {
    // D = f v − σ0 z ż (FrictionLaw::dissipation_rate) against the split
    //   D = σ0 z (v − ż)  +  σ1(v) ż v,   σ0 z (v − ż) = σ0² z² |v|/g ≥ 0,
    // the first the power of the bristle force on the slip velocity (never
    // negative), the second the micro-damping force σ1 ż on the contact
    // velocity v = ż + (v − ż), which has no sign
    use stickslip::friction::{ContactState, FrictionLaw};
    let law = presets::oscillator_law().unwrap();
    let fs = presets::F_S;
    let (v1, v2) = non_passive_band();
    // the band of the closed form (per unit load)
    assert!(
        (v1 - 0.0684).abs() < 5e-4 && (v2 - 0.1434).abs() < 5e-4,
        "band ({v1}, {v2})"
    );
    for iv in -400..=400 {
        let v = 0.5 * f64::from(iv) / 400.0;
        let mut min_d = f64::INFINITY;
        for ia in -200..=200 {
            let a = fs * f64::from(ia) / 200.0;
            let z = a / OSCILLATOR_SIGMA0;
            let d = law.dissipation_rate(&ContactState::sliding(v).with_z(z));
            let g = stribeck_g(v);
            let zdot = v - a * v.abs() / g;
            let slip = a * a * v.abs() / g;
            let split = slip + micro_damping(v) * zdot * v;
            assert!(
                (d - split).abs() <= 1e-12 * (1.0 + slip.abs() + split.abs()),
                "v = {v}, σ0 z = {a}: {d} vs {split}"
            );
            assert!(slip >= 0.0);
            min_d = min_d.min(d);
        }
        // the minimum over the invariant set is the closed form at a = f_s
        let worst = worst_dissipation(v.abs());
        assert!(min_d >= worst - 1e-12, "v = {v}: {min_d} < {worst}");
        let edge = (v.abs() - v1).abs().min((v.abs() - v2).abs());
        if edge > 1e-3 {
            let inside = v.abs() > v1 && v.abs() < v2;
            assert_eq!(
                min_d < -1e-12,
                inside,
                "v = {v}: min D = {min_d}, band ({v1}, {v2})"
            );
            if inside {
                // the vertex beyond the bristle bound: the minimum at σ0 z = f_s sign v
                assert!(0.5 * micro_damping(v) * v.abs() > fs, "v = {v}");
                let g = stribeck_g(v);
                let at_bound =
                    v.abs() * (fs * fs / g - micro_damping(v) * v.abs() * (fs / g - 1.0));
                assert!(
                    (worst - at_bound).abs() < 1e-12,
                    "v = {v}: {worst} vs {at_bound}"
                );
                assert!((min_d - worst).abs() < 1e-12, "v = {v}: {min_d} vs {worst}");
            }
        }
    }
    // the worst case of the law: D ≈ −0.0234 (per unit load) near |v| = 0.11
    let w = (1..1000)
        .map(|k| worst_dissipation(0.5 * f64::from(k) / 1000.0))
        .fold(f64::INFINITY, f64::min);
    assert!((w + 0.0234).abs() < 1e-3, "{w}");
}

#[test]
fn series_node_breakaway_returns_bristle_energy_inside_the_band() {
    // The node of form (iv) (mass m_n on the spring k_s, lightly damped) on
    // a belt at v0 with the oscillator law: stick, load to f_s, breakaway.
    // At breakaway the light node lets v_rel = v0 − ṡ jump through the band
    // of the test above while the bristles still hold σ0 z ≈ f_s, so D < 0
    // there: the LuGre law (σ1 = √σ0 fading at v_d = v_S) returns energy.
    // Oracles: (i) every sample lies in the invariant set |σ0 z| ≤ f_s; (ii)
    // every negative sample has |v_rel| in the closed-form band and D above
    // the closed-form bound N D_min(|v_rel|) — so the negatives are the law's,
    // not overshoot of the integration or interpolation out of the
    // reachable set; (iii) the energy balance of the belt's work against
    // node energy, bristle energy, viscous loss and ∫D, so the negative D is
    // energy really returned, not a sampling artefact (the balance closes to
    // less than a tenth of the returned energy); (iv) the energy returned is
    // a small part of what the contact dissipates.
    let ks = presets::series_spring(DISK_LOAD).unwrap();
    let mn = presets::SERIES_NODE_MASS;
    let v0 = 0.1;
    let n0 = DISK_LOAD;
    let c = Contact::grounded(0, n0, presets::oscillator_law().unwrap())
        .unwrap()
        .with_surface_velocity(v0)
        .unwrap();
    let damping = 2.0 * 0.02 * (ks * mn).sqrt();
    let m = Matrices::diagonal(&[mn], &[damping], &[ks]).unwrap();
    let sys = MechanicalSystem::new(m, vec![c], Zero).unwrap();
    let (t_end, samples) = (8.0, 1_600_000usize);
    let grid: Vec<f64> = (0..=samples)
        .map(|k| t_end * k as f64 / samples as f64)
        .collect();
    let tr = solve(
        &sys,
        &mut Rodas5p::new(Tolerances::new(1e-10, 1e-12).unwrap()),
        &vec![0.0; sys.dim()],
        (0.0, t_end),
        &SolveOptions::new(Output::Grid(grid)),
    )
    .unwrap();
    let (xi, vi) = (sys.position_index(0), sys.velocity_index(0));
    let zi = sys.contact_state_index(0).unwrap();
    let (v1, v2) = non_passive_band();
    let fs = presets::F_S;
    let (mut negatives, mut worst) = (0usize, 0.0f64);
    // per sample: belt power λ v0, contact dissipation D, viscous loss c ṡ²
    let mut series: Vec<[f64; 3]> = Vec::new();
    for (t, y) in tr.iter() {
        let a = OSCILLATOR_SIGMA0 * y[zi];
        assert!(a.abs() <= fs * (1.0 + 1e-9), "t = {t}: σ0 z = {a}");
        let v = sys.relative_velocity(0, y);
        let d = sys.contact_dissipation(0, t, y);
        if d < -1e-12 {
            negatives += 1;
            worst = worst.min(d);
            assert!(
                v.abs() > v1 && v.abs() < v2,
                "t = {t}: D = {d} at |v_rel| = {} outside ({v1}, {v2})",
                v.abs()
            );
            assert!(
                d >= n0 * worst_dissipation(v.abs()) - 1e-12,
                "t = {t}: D = {d} below the bound"
            );
        }
        let lam = sys.contact_force(0, t, y);
        series.push([lam * v0, d, damping * y[vi] * y[vi]]);
    }
    assert!(negatives > 0, "no breakaway with D < 0");
    // Simpson on the uniform grid (h = 5·10⁻⁶, an even number of intervals)
    let integral = |f: &dyn Fn(&[f64; 3]) -> f64| -> f64 {
        let h = t_end / samples as f64;
        (0..samples / 2)
            .map(|k| {
                let (a, b, c) = (&series[2 * k], &series[2 * k + 1], &series[2 * k + 2]);
                h / 3.0 * (f(a) + 4.0 * f(b) + f(c))
            })
            .sum()
    };
    let work = integral(&|s| s[0]);
    let dissipated = integral(&|s| s[1]);
    let viscous = integral(&|s| s[2]);
    let y1 = tr.last_state().unwrap();
    let stored =
        0.5 * mn * y1[vi] * y1[vi] + 0.5 * ks * y1[xi] * y1[xi] + sys.contact_energy(0, y1);
    let balance = work - stored - viscous - dissipated;
    // the energy returned at the breakaways (D < 0), a small part of ∫D
    let returned: f64 = integral(&|s| s[1].min(0.0));
    // the balance closes to 10⁻⁶ of the work and to a tenth of the returned
    // energy (on a 4× coarser grid the Simpson error of the breakaway
    // transients, ~10⁻⁴ long, is 3·10⁻⁶, a third of it)
    assert!(
        balance.abs() < 1e-6 * work && balance.abs() < 0.1 * -returned,
        "work {work}, stored {stored}, viscous {viscous}, ∫D {dissipated}, returned \
         {returned}: {balance}"
    );
    assert!(
        dissipated > 0.0 && -returned < 0.1 * dissipated,
        "∫D = {dissipated}, returned {returned}"
    );
    eprintln!(
        "breakaway: {negatives} samples with D < 0, min D = {worst:.4e} (bound N D_min ≥ {:.4e}), \
         returned {:.3e} of ∫D = {dissipated:.4e}, balance {balance:.3e}, band ({v1:.4}, {v2:.4})",
        n0 * -0.0234,
        -returned
    );
}

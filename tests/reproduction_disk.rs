//! Smoke test of the disk examples (Figs. 10–16, `examples/support/disk.rs`):
//! short transients, no sweep, no Lyapunov estimate. It asserts the claims of
//! sec. 4 that the reproduction report marks as agreeing, as orderings and
//! relations between runs — never as numbers the code produced:
//!
//! * Fig. 13 / conclusion: most energy is dissipated around the resonance
//!   (case (a) far above the subharmonic cases (b)–(d));
//! * sec. 4.1: at resonance all contacts slide (case (a)), in the subharmonic
//!   case (d) they stick for part of the period;
//! * sec. 4.2: the 2-ND wave dissipates more than the 1-ND wave (cases (a), (b));
//! * Fig. 13: the power depends on the contact position — here only once the
//!   cyclic symmetry is broken by mistuning (the tuned disk from rest keeps it);
//! * and for the model forms (`examples/support/model_forms.rs`): the pulses'
//!   superharmonic peak, the Jenkins contacts' localisation, and Fig. 13's
//!   maximum at resonance and localisation in case (b) with form (iv),
//!   stiff LuGre in series.

// the examples' support code (it allows its own dead code)
#[path = "../examples/support/mod.rs"]
mod support;

use std::sync::OnceLock;

use rayon::prelude::*;
use support::disk::{run_case, CaseRun, Settings, Variant, CASES};

/// The runs the tests share: 1 ND (a)–(d) and 2 ND (a), (b) tuned, 1 ND (a) mistuned.
struct Runs {
    nd1: Vec<CaseRun>,
    nd2: Vec<CaseRun>,
    mistuned_1nd_a: CaseRun,
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let s = Settings::smoke();
        let mut jobs: Vec<(usize, f64, Variant)> =
            CASES.iter().map(|c| (1, c.1, Variant::Tuned)).collect();
        jobs.extend(CASES[..2].iter().map(|c| (2, c.1, Variant::Tuned)));
        jobs.push((1, CASES[0].1, Variant::Mistuned));
        let mut done: Vec<CaseRun> = jobs
            .par_iter()
            .map(|&(nd, r, v)| run_case(nd, r, v, &s, false).expect("disk run"))
            .collect();
        let mistuned_1nd_a = done.pop().expect("mistuned run");
        let nd2 = done.split_off(4);
        Runs {
            nd1: done,
            nd2,
            mistuned_1nd_a,
        }
    })
}

fn mean(p: &[f64]) -> f64 {
    p.iter().sum::<f64>() / p.len() as f64
}

#[test]
fn most_energy_is_dissipated_at_resonance() {
    let r = runs();
    let resonance = mean(&r.nd1[0].power);
    for sub in &r.nd1[1..] {
        let p = mean(&sub.power);
        assert!(
            resonance > 5.0 * p,
            "1 ND: power at resonance {resonance} not ≫ power at ω/Ω = {}: {p}",
            sub.ratio
        );
    }
    assert!(r.nd1.iter().chain(&r.nd2).all(|c| c.passive));
}

#[test]
fn full_slip_at_resonance_stick_slip_in_case_d() {
    let r = runs();
    let max_a = r.nd1[0].stick.iter().fold(0.0f64, |a, &b| a.max(b));
    let min_d = r.nd1[3].stick.iter().fold(1.0f64, |a, &b| a.min(b));
    assert!(
        min_d > 3.0 * max_a,
        "stick fraction: case (a) up to {max_a}, case (d) from {min_d}"
    );
}

#[test]
fn two_nd_dissipates_more_than_one_nd() {
    let r = runs();
    for (one, two) in r.nd1.iter().zip(&r.nd2) {
        let (p1, p2) = (mean(&one.power), mean(&two.power));
        assert!(p2 > p1, "ω/Ω = {}: 2 ND {p2} ≤ 1 ND {p1}", one.ratio);
    }
}

#[test]
fn power_depends_on_the_contact_once_symmetry_is_broken() {
    let r = runs();
    let spread = |p: &[f64]| {
        let (lo, hi) = p.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        hi / lo
    };
    let tuned = spread(&r.nd1[0].power);
    let mistuned = spread(&r.mistuned_1nd_a.power);
    // the tuned disk from rest keeps the running wave's cyclic symmetry
    assert!(tuned < 1.01, "tuned disk: max/min contact power {tuned}");
    assert!(
        mistuned > 1.5,
        "mistuned disk: max/min contact power only {mistuned}"
    );
    assert_eq!(r.nd1[0].cycle_of.iter().max(), Some(&0));
}

// ---- model-form study (examples/disk_model_forms.rs) ----

use support::model_forms::{self, Forcing, Form, Job, Lengths};

fn short() -> Lengths {
    Lengths {
        transient: 300.0,
        steady_periods: 2,
        record_periods: 1,
        samples_per_period: 200,
        lyapunov_periods: 0,
        lyapunov_transient: 0,
    }
}

/// The 1-ND power peak at ω/Ω ≈ 0.575 is the 2ω superharmonic of the pulses
/// (a 2-ND wave near its friction-stiffened resonance): under the pulses of
/// eq. 13 it is a local maximum; under the pure sine of the pulses'
/// fundamental (no 2ω harmonic) the power only grows towards the 1-ND
/// resonance. Oracle: the Fourier series of a half-wave rectified sine.
#[test]
fn subharmonic_peak_is_the_pulses_superharmonic() {
    let p: Vec<(Forcing, f64, f64)> = [Forcing::Pulses, Forcing::Sine]
        .into_iter()
        .flat_map(|f| [0.5, 0.575, 0.65].map(move |r| (f, r)))
        .collect::<Vec<_>>()
        .par_iter()
        .map(|&(f, r)| {
            let m = model_forms::run(Job::new(Form::Preset, f, 1, r), &short()).expect("run");
            (f, r, m.power_mean())
        })
        .collect();
    let get = |f: Forcing, r: f64| p.iter().find(|x| x.0 == f && x.1 == r).expect("point").2;
    let (a, b, c) = (
        get(Forcing::Pulses, 0.5),
        get(Forcing::Pulses, 0.575),
        get(Forcing::Pulses, 0.65),
    );
    assert!(
        b > 1.3 * a && b > 1.3 * c,
        "pulses: no peak at 0.575: {a} {b} {c}"
    );
    let (a, b, c) = (
        get(Forcing::Sine, 0.5),
        get(Forcing::Sine, 0.575),
        get(Forcing::Sine, 0.65),
    );
    assert!(a < b && b < c, "sine: power not increasing: {a} {b} {c}");
}

/// Sec. 4.1 (b): with stick-capable (Jenkins) contacts the *tuned* disk from
/// rest leaves the running wave's cyclic symmetry: different contact limit
/// cycles and uneven activity around the circumference (the LuGre presets keep
/// one shared cycle: `power_depends_on_the_contact_once_symmetry_is_broken`).
#[test]
fn jenkins_contacts_localise_in_case_b() {
    let m = model_forms::run(Job::new(Form::Jenkins, Forcing::Pulses, 1, 0.78), &short())
        .expect("Jenkins disk");
    assert_localised(&m, 0.3);
}

/// The contacts of `m` are in more than one cycle, their mean powers spread
/// by more than 3×, and every one sticks for more than `min_stick` of the period.
fn assert_localised(m: &model_forms::Measured, min_stick: f64) {
    assert!(m.cycles > 1, "one shared cycle");
    assert!(
        m.power_max() > 3.0 * m.power_min(),
        "activity even: [{}, {}]",
        m.power_min(),
        m.power_max()
    );
    let (lo, _) = m.stick_range();
    assert!(lo > min_stick, "least stick fraction {lo} ≤ {min_stick}");
}

/// Sec. 4.2, case (b): the 2-ND wave dissipates more than the 1-ND wave also
/// with the printed Ω_2ND = 43.10 Hz (Table 1) as reference.
#[test]
fn two_nd_above_one_nd_in_case_b_with_the_printed_frequency() {
    let two = model_forms::run(
        Job {
            reference: 43.10 / 43.0,
            ..Job::new(Form::Preset, Forcing::Pulses, 2, 0.78)
        },
        &short(),
    )
    .expect("2 ND");
    let one =
        model_forms::run(Job::new(Form::Preset, Forcing::Pulses, 1, 0.78), &short()).expect("1 ND");
    assert!(two.power_mean() > one.power_mean());
}

/// The space–time DFT behind the superharmonic claim (docs/reproduction.md):
/// at ratio 0.575 the contacts of the 1-ND wave under the pulses move more at
/// `(2ω, 2 ND)` than at the fundamental `(ω, 1 ND)`; under the pure sine the
/// even harmonics vanish. Oracles: the 2ω term `−(2A/3π) cos 2θ` of the
/// half-wave rectified sine, and the half-wave symmetry `u(t + T/2) = −u(t)`
/// that a sine load and an odd friction law impose (odd harmonics only).
#[test]
fn second_harmonic_carries_the_superharmonic_peak() {
    let p: Vec<(Forcing, [f64; model_forms::HARMONICS])> = [Forcing::Pulses, Forcing::Sine]
        .par_iter()
        .map(|&f| {
            let m = model_forms::run(Job::new(Form::Preset, f, 1, 0.575), &short()).expect("run");
            (f, m.harmonics)
        })
        .collect();
    let pulses = p[0].1;
    let sine = p[1].1;
    assert!(
        pulses[1] > pulses[0],
        "pulses: A2 = {} not above A1 = {}",
        pulses[1],
        pulses[0]
    );
    assert!(
        sine[1] < 1e-6 * sine[0] && sine[3] < 1e-6 * sine[0],
        "sine: even harmonics {} {} against A1 = {}",
        sine[1],
        sine[3],
        sine[0]
    );
}

/// Fig. 13 with model form (iv), the spring in series with stiff LuGre
/// (`presets::series_lugre_ring`): most energy is dissipated at resonance, for
/// the 1-ND and the 2-ND wave. A short transient (40 time units, 0.4 of the
/// blade's decay time `1/D`): the resonant power is still growing there
/// (after 40 time units 9.4 times the power at ratio 0.8 for 1 ND, 4.0 times
/// for 2 ND), so the bounds, 5 and 2.5, lie far below the ratios of the
/// sweep's steady powers (docs/reproduction.md: 1.3149 against 0.0421 for
/// 1 ND, 31; 1.4235 against 0.0821 for 2 ND, 17).
#[test]
fn series_stiff_lugre_dissipates_most_at_resonance() {
    let len = Lengths {
        transient: 40.0,
        steady_periods: 1,
        record_periods: 1,
        samples_per_period: 100,
        lyapunov_periods: 0,
        lyapunov_transient: 0,
    };
    let p: Vec<(usize, f64, f64)> = [(1, 1.0), (1, 0.8), (2, 1.0), (2, 0.8)]
        .par_iter()
        .map(|&(nd, r)| {
            let m = model_forms::run(Job::new(Form::Series, Forcing::Pulses, nd, r), &len)
                .expect("form (iv) run");
            // (no passivity check: LuGre's dissipation rate dips below zero in a
            // band of bristle states, tests/series_lugre.rs)
            let p = m.power_mean();
            assert!(
                p.is_finite() && p > 0.0,
                "{nd} ND ratio {r}: mean power {p}"
            );
            (nd, r, p)
        })
        .collect();
    for (nd, bound) in [(1, 5.0), (2, 2.5)] {
        let get = |r: f64| p.iter().find(|x| x.0 == nd && x.1 == r).expect("point").2;
        let (res, off) = (get(1.0), get(0.8));
        assert!(
            res > bound * off,
            "{nd} ND: power at resonance {res} not ≫ power at ratio 0.8: {off}"
        );
    }
}

/// Sec. 4.1 (b) with model form (iv): like the Jenkins contacts, the stiff
/// series LuGre contacts of the *tuned* disk from rest leave the running
/// wave's cyclic symmetry (different contact cycles, uneven activity) and
/// stick for most of the period; the soft preset LuGre contacts keep one
/// shared cycle (`power_depends_on_the_contact_once_symmetry_is_broken`).
/// After 150 time units: 30 cycles, contact powers 8.7·10⁻⁶ … 0.082 and stick 84–100 % measured, against the bounds
/// below; the study's run (transient 600): 30 cycles, 0.0070 … 0.0678, stick
/// 93–99 %.
#[test]
fn series_stiff_lugre_contacts_localise_in_case_b() {
    let len = Lengths {
        transient: 150.0,
        steady_periods: 1,
        record_periods: 1,
        samples_per_period: 100,
        lyapunov_periods: 0,
        lyapunov_transient: 0,
    };
    let m = model_forms::run(Job::new(Form::Series, Forcing::Pulses, 1, 0.78), &len)
        .expect("form (iv) disk");
    assert_localised(&m, 0.5);
}

//! The benchmark case B30 of `docs/performance.md`: a dimensionless cyclic
//! chain of `N` blades (default 30) coupled by LuGre contacts, driven by a
//! ramped 1-ND running wave of half-sine pulses, from rest over `t ∈ [0, 200]`.
//!
//! Prints one JSON line: wall time (median over `--repeat` runs), step and
//! work counters, and the final state.
//!
//! ```text
//! cargo run --release --example b30 -- [--integrator rodas4|rodas4-dense|rodas5p|ros34pw2|dopri5]
//!     [--rtol 1e-6] [--atol 1e-9] [--n 30] [--t-end 200] [--omega 1]
//!     [--repeat 1] [--no-state] [--mechanical]
//! cargo run --release --features parallel --example b30 -- --sweep 64 --t-end 20
//! ```
//!
//! `--sweep K` (feature `parallel`) solves K copies of B30 with ω spread over
//! [0.8, 1.2], once on one thread and once on all cores (rayon), and prints
//! both wall times and their ratio.
//!
//! `--mechanical` solves B30 as the `CyclicChain<30>` and as the same chain
//! converted into a general `MechanicalSystem` (`to_mechanical`), the runs
//! interleaved `--repeat` times, and prints both median wall times and their
//! ratio (issue 10's budget: at most 1.3).
//!
//! `rodas4` solves its linear systems with the block-cyclic-tridiagonal O(N)
//! elimination the chain's Jacobian structure allows; `rodas4-dense` forces the
//! dense LU (for comparisons). `rodas5p` is the order-5 Rosenbrock method
//! (Steinebach 2023) for tight tolerances. `ros34pw2` is the Rosenbrock-W method that
//! reuses its Jacobian and block factorisation (`--jac-age A`: at most A steps
//! per Jacobian; `--h-ratio Q`: proposed increases below Q keep `h`).
//!
//! `--jacobian blocks` hides the chain form of the Jacobian
//! (`OdeJacobian::chain_jacobian`) from the integrators, so that they build
//! the block store and condense it after a pattern check (the path before the
//! chain form, for before/after ratios in one build); the default `chain`
//! condenses straight from the chain form and evaluates `F` and `J` of each
//! step start in one pass (`OdeJacobian::rhs_and_chain_jacobian`);
//! `chain-unfused` evaluates them one after the other (the path before that
//! fusion). Same steps, same bits.
//!
//! `--reversals` (with `--integrator rodas4|rodas5p`, any `--n`) steps the
//! chain one accepted step at a time and counts, per step, the contacts
//! whose relative velocity changes sign over it (velocity reversals): the
//! share of steps and of rejections that contain a reversal somewhere in the
//! chain, and the mean step size with and without one (docs/performance.md,
//! N-scaling: why one global step follows the reversals).

use std::process::ExitCode;
use std::time::Instant;

use stickslip::integrate::{
    JacobianReuse, LinearSolver, MultirateOptions, MultirateRodas4, Rodas5p, Ros34pw2, Stats,
    StepController,
};
use stickslip::prelude::*;
use stickslip::system::{
    BlockTridiagonal, Chain, ChainJacobian, ChainParams, CyclicChain, JacobianStructure, OdeWindow,
};

/// Command line of the example.
#[derive(Debug, Clone)]
struct Args {
    integrator: String,
    rtol: f64,
    atol: f64,
    n: usize,
    t_end: f64,
    omega: f64,
    repeat: usize,
    state: bool,
    sweep: usize,
    mechanical: bool,
    /// `ros34pw2`: Jacobian reuse policy (`--jac-age`, `--h-ratio`).
    reuse: JacobianReuse,
    /// `--jacobian`: the Jacobian path offered to the integrators.
    jacobian: JacobianPath,
    /// `--reversals`: count the velocity reversals per step.
    reversals: bool,
    /// `--controller`: step-size controller of rodas4, rodas4-dense and rodas5p.
    controller: StepController,
    /// `multirate`: refinement threshold θ, buffer cells, largest refined fraction.
    mr_threshold: f64,
    mr_buffer: usize,
    mr_max_refined: f64,
}

/// The Jacobian path `--jacobian` offers the integrators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum JacobianPath {
    /// The chain form, `F` and `J` of the step start in one pass (default).
    Chain,
    /// The chain form, `F` and `J` of the step start one after the other.
    ChainUnfused,
    /// The block store (the chain form hidden).
    Blocks,
}

const USAGE: &str = "b30: the B30 benchmark (cyclic LuGre chain) as one JSON line

usage: b30 [--integrator rodas4|rodas4-dense|rodas5p|ros34pw2|dopri5] [--rtol R] [--atol A]
           [--n N] [--t-end T] [--omega W] [--repeat K] [--no-state] [--mechanical]
           [--jac-age A] [--h-ratio Q]   (ros34pw2: Jacobian reuse policy)
           [--jacobian chain|chain-unfused|blocks]   (the paths before the fused step
                                         start and the chain form, for comparisons)
           [--reversals]                 (velocity reversals per step; rodas4|rodas5p)
           [--controller standard|predictive|pi]   (step-size controller; rodas4|rodas5p)
           [--integrator multirate|multirate-global] [--mr-threshold θ] [--mr-buffer B]
           [--mr-max-refined F]          (stickslip::integrate::MultirateRodas4)
       b30 --sweep K [--t-end T]      (feature `parallel`: K runs, 1 thread vs all)

defaults: rodas4, rtol 1e-6, atol 1e-9, N 30, T 200, omega 1, K 1";

fn parse() -> Result<Option<Args>, String> {
    let mut a = Args {
        integrator: "rodas4".into(),
        rtol: 1e-6,
        atol: 1e-9,
        n: 30,
        t_end: 200.0,
        omega: 1.0,
        repeat: 1,
        state: true,
        sweep: 0,
        mechanical: false,
        reuse: JacobianReuse::default(),
        jacobian: JacobianPath::Chain,
        reversals: false,
        controller: StepController::default(),
        mr_threshold: 1.0,
        mr_buffer: 1,
        mr_max_refined: 0.1,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = |name: &str| it.next().ok_or_else(|| format!("{name} needs a value"));
        fn num<T: std::str::FromStr>(name: &str, s: String) -> Result<T, String> {
            s.parse().map_err(|_| format!("{name}: cannot parse '{s}'"))
        }
        match flag.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(None);
            }
            "--integrator" => a.integrator = value("--integrator")?,
            "--rtol" => a.rtol = num("--rtol", value("--rtol")?)?,
            "--atol" => a.atol = num("--atol", value("--atol")?)?,
            "--n" => a.n = num("--n", value("--n")?)?,
            "--t-end" => a.t_end = num("--t-end", value("--t-end")?)?,
            "--omega" => a.omega = num("--omega", value("--omega")?)?,
            "--repeat" => a.repeat = num::<usize>("--repeat", value("--repeat")?)?.max(1),
            "--no-state" => a.state = false,
            "--mechanical" => a.mechanical = true,
            "--reversals" => a.reversals = true,
            "--sweep" => a.sweep = num("--sweep", value("--sweep")?)?,
            "--jac-age" => a.reuse.max_age = num("--jac-age", value("--jac-age")?)?,
            "--h-ratio" => a.reuse.h_ratio = num("--h-ratio", value("--h-ratio")?)?,
            "--controller" => {
                a.controller = match value("--controller")?.as_str() {
                    "standard" => StepController::Standard,
                    "predictive" => StepController::Predictive,
                    "pi" => StepController::Pi,
                    other => {
                        return Err(format!(
                            "--controller: 'standard', 'predictive' or 'pi', not '{other}'"
                        ))
                    }
                }
            }
            "--mr-threshold" => a.mr_threshold = num("--mr-threshold", value("--mr-threshold")?)?,
            "--mr-buffer" => a.mr_buffer = num("--mr-buffer", value("--mr-buffer")?)?,
            "--mr-max-refined" => {
                a.mr_max_refined = num("--mr-max-refined", value("--mr-max-refined")?)?
            }
            "--jacobian" => {
                a.jacobian = match value("--jacobian")?.as_str() {
                    "chain" => JacobianPath::Chain,
                    "chain-unfused" => JacobianPath::ChainUnfused,
                    "blocks" => JacobianPath::Blocks,
                    other => {
                        return Err(format!(
                            "--jacobian: 'chain', 'chain-unfused' or 'blocks', not '{other}'"
                        ))
                    }
                }
            }
            other => return Err(format!("unknown argument '{other}'\n\n{USAGE}")),
        }
    }
    Ok(Some(a))
}

/// One run: final state, counters, wall time in seconds.
fn run_once<S: OdeJacobian>(sys: &S, a: &Args) -> stickslip::Result<(Vec<f64>, Stats, f64)> {
    let tol = Tolerances::new(a.rtol, a.atol)?;
    let y0 = sys.rest_state();
    let opts = SolveOptions::new(Output::Final);
    let start = Instant::now();
    let traj = match a.integrator.as_str() {
        "rodas4" => {
            let mut r = Rodas4::new(tol).with_step_controller(a.controller);
            solve(sys, &mut r, &y0, (0.0, a.t_end), &opts)?
        }
        "rodas4-dense" => {
            let mut r = Rodas4::new(tol)
                .with_linear_solver(LinearSolver::Dense)
                .with_step_controller(a.controller);
            solve(sys, &mut r, &y0, (0.0, a.t_end), &opts)?
        }
        "rodas5p" => {
            let mut r = Rodas5p::new(tol).with_step_controller(a.controller);
            solve(sys, &mut r, &y0, (0.0, a.t_end), &opts)?
        }
        "ros34pw2" => {
            let mut w = Ros34pw2::new(tol).with_reuse(a.reuse)?;
            solve(sys, &mut w, &y0, (0.0, a.t_end), &opts)?
        }
        "dopri5" => {
            // the explicit reference on the stiff B30 on purpose: no stiffness stop
            let mut d = Dopri5::new(tol).stiffness_test(None);
            solve(sys, &mut d, &y0, (0.0, a.t_end), &opts)?
        }
        other => {
            return Err(stickslip::Error::Unsupported {
                what: "integrator",
                reason: if other.is_empty() {
                    "empty name"
                } else {
                    "use rodas4, rodas4-dense, rodas5p, ros34pw2 or dopri5"
                },
            })
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let y = traj.last_state().map(<[f64]>::to_vec).unwrap_or_default();
    Ok((y, traj.stats, wall))
}

fn run_all<S: OdeJacobian>(sys: &S, a: &Args) -> stickslip::Result<String> {
    let mut walls = Vec::with_capacity(a.repeat);
    let mut last = None;
    for _ in 0..a.repeat {
        let (y, stats, wall) = run_once(sys, a)?;
        walls.push(wall);
        last = Some((y, stats));
    }
    walls.sort_by(f64::total_cmp);
    let median = walls[walls.len() / 2];
    let (y, s) = last.unwrap_or_default();
    let state = if a.state {
        let parts: Vec<String> = y.iter().map(|v| format!("{v:e}")).collect();
        format!(",\"y_final\":[{}]", parts.join(","))
    } else {
        String::new()
    };
    Ok(format!(
        "{{\"case\":\"B30\",\"integrator\":\"{}\",\"n\":{},\"rtol\":{:e},\"atol\":{:e},\"t_end\":{},\
         \"omega\":{},\"repeat\":{},\"wall_s\":{:.6},\"wall_min_s\":{:.6},\"accepted\":{},\
         \"rejected\":{},\"rhs_evals\":{},\"jacobian_evals\":{},\"lu_factorisations\":{}{}}}",
        a.integrator,
        a.n,
        a.rtol,
        a.atol,
        a.t_end,
        a.omega,
        a.repeat,
        median,
        walls[0],
        s.accepted,
        s.rejected,
        s.rhs_evals,
        s.jacobian_evals,
        s.lu_factorisations,
        state
    ))
}

fn main() -> ExitCode {
    let a = match parse() {
        Ok(Some(a)) => a,
        Ok(None) => return ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    if a.sweep > 0 {
        return match sweep(&a) {
            Ok(line) => {
                println!("{line}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let result = (|| {
        let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
        let wave = RampedHalfSine::running_wave(1.0, 0.1, a.omega, a.n, 1)?;
        let params = ChainParams {
            damping: 0.01,
            normal_load: 0.5,
            coupling: 0.0,
        };
        if a.mechanical {
            let chain = CyclicChain::<30, _, _>::uniform(law, wave, params)?;
            return compare_mechanical(&chain, &a);
        }
        if a.integrator.starts_with("multirate") {
            return run_multirate(&Chain::cyclic(a.n, law, wave, params)?, &a);
        }
        if a.reversals {
            return reversals(&Chain::cyclic(a.n, law, wave, params)?, &a);
        }
        use JacobianPath::{Blocks, Chain as Fused, ChainUnfused};
        match (a.n == 30, a.jacobian) {
            // the compile-time size of the issue's case
            (true, Fused) => run_all(&CyclicChain::<30, _, _>::uniform(law, wave, params)?, &a),
            (true, ChainUnfused) => run_all(
                &Unfused(CyclicChain::<30, _, _>::uniform(law, wave, params)?),
                &a,
            ),
            (true, Blocks) => run_all(
                &BlocksOnly(CyclicChain::<30, _, _>::uniform(law, wave, params)?),
                &a,
            ),
            (false, Fused) => run_all(&Chain::cyclic(a.n, law, wave, params)?, &a),
            (false, ChainUnfused) => run_all(&Unfused(Chain::cyclic(a.n, law, wave, params)?), &a),
            (false, Blocks) => run_all(&BlocksOnly(Chain::cyclic(a.n, law, wave, params)?), &a),
        }
    })();
    match result {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `--integrator multirate` (`multirate-global`: the same code without
/// refinement): median wall time over `--repeat` runs and the counters of the
/// global step and of the local substeps.
fn run_multirate<S: OdeWindow>(sys: &S, a: &Args) -> stickslip::Result<String> {
    let mut opts = MultirateOptions::new(Tolerances::new(a.rtol, a.atol)?);
    opts.refine = a.integrator == "multirate";
    opts.threshold = a.mr_threshold;
    opts.buffer = a.mr_buffer;
    opts.max_refined = a.mr_max_refined;
    let mut it = MultirateRodas4::new(opts)?;
    let y0 = sys.rest_state();
    let mut walls = Vec::with_capacity(a.repeat);
    let mut y = Vec::new();
    for _ in 0..a.repeat {
        let start = Instant::now();
        y = it.solve(sys, &y0, 0.0, a.t_end)?.to_vec();
        walls.push(start.elapsed().as_secs_f64());
    }
    walls.sort_by(f64::total_cmp);
    let st = it.stats();
    let state = if a.state {
        let parts: Vec<String> = y.iter().map(|v| format!("{v:e}")).collect();
        format!(",\"y_final\":[{}]", parts.join(","))
    } else {
        String::new()
    };
    Ok(format!(
        "{{\"case\":\"B30\",\"integrator\":\"{}\",\"n\":{},\"rtol\":{:e},\"atol\":{:e},\"t_end\":{},\
         \"omega\":{},\"repeat\":{},\"wall_s\":{:.6},\"wall_min_s\":{:.6},\"accepted\":{},\
         \"rejected\":{},\"rejected_error\":{},\"rejected_refined\":{},\"refined_steps\":{},\
         \"windows\":{},\"refined_cells\":{},\"local_accepted\":{},\"local_rejected\":{},\
         \"local_cell_attempts\":{},\"equivalent_attempts\":{:.1},\"rhs_evals\":{},\
         \"threshold\":{},\"buffer\":{},\"max_refined\":{}{}}}",
        a.integrator,
        a.n,
        a.rtol,
        a.atol,
        a.t_end,
        a.omega,
        a.repeat,
        walls[walls.len() / 2],
        walls[0],
        st.accepted,
        st.rejected + st.rejected_refined,
        st.rejected,
        st.rejected_refined,
        st.refined_steps,
        st.windows,
        st.refined_cells,
        st.local_accepted,
        st.local_rejected,
        st.local_cell_attempts,
        st.equivalent_attempts(sys.cells()),
        st.rhs_evals,
        a.mr_threshold,
        a.mr_buffer,
        a.mr_max_refined,
        state
    ))
}

/// `--reversals`: one accepted step at a time; per step the contacts whose
/// relative velocity changes sign between its two ends.
fn reversals<S: OdeJacobian + FrictionSystem>(sys: &S, a: &Args) -> stickslip::Result<String> {
    let tol = Tolerances::new(a.rtol, a.atol)?;
    let y0 = sys.rest_state();
    match a.integrator.as_str() {
        "rodas4" => {
            let mut r = Rodas4::new(tol).with_step_controller(a.controller);
            count_reversals(sys, &mut r, &y0, a)
        }
        "rodas5p" => {
            let mut r = Rodas5p::new(tol).with_step_controller(a.controller);
            count_reversals(sys, &mut r, &y0, a)
        }
        _ => Err(stickslip::Error::Unsupported {
            what: "integrator of --reversals",
            reason: "use rodas4 or rodas5p",
        }),
    }
}

fn count_reversals<S: OdeJacobian + FrictionSystem, I: Integrator<S>>(
    sys: &S,
    it: &mut I,
    y0: &[f64],
    a: &Args,
) -> stickslip::Result<String> {
    let m = sys.contacts();
    it.init(sys, 0.0, y0, a.t_end)?;
    let mut vrel: Vec<f64> = (0..m).map(|j| sys.relative_velocity(j, y0)).collect();
    // steps with / without a reversal: count, rejections before them, Σ h
    let (mut with, mut without) = ([0usize; 2], [0usize; 2]);
    let (mut h_with, mut h_without) = (0.0, 0.0);
    let (mut total, mut most) = (0usize, 0usize);
    let mut rejected = 0;
    while it.t() < a.t_end {
        let t0 = it.t();
        it.step(sys)?;
        let h = it.t() - t0;
        let rej = it.stats().rejected - rejected;
        rejected = it.stats().rejected;
        let y = it.state();
        let mut k = 0;
        for (j, v) in vrel.iter_mut().enumerate() {
            let w = sys.relative_velocity(j, y);
            // a sign change (a contact at rest on one end counts as none)
            if *v * w < 0.0 {
                k += 1;
            }
            *v = w;
        }
        total += k;
        most = most.max(k);
        if k > 0 {
            with[0] += 1;
            with[1] += rej;
            h_with += h;
        } else {
            without[0] += 1;
            without[1] += rej;
            h_without += h;
        }
    }
    let s = it.stats();
    let steps = (with[0] + without[0]).max(1) as f64;
    Ok(format!(
        "{{\"case\":\"B30-reversals\",\"integrator\":\"{}\",\"n\":{},\"rtol\":{:e},\"atol\":{:e},\
         \"t_end\":{},\"accepted\":{},\"rejected\":{},\"steps_with_reversal\":{},\
         \"rejected_before_steps_with_reversal\":{},\"steps_without\":{},\
         \"rejected_before_steps_without\":{},\"share_of_steps_with_reversal\":{:.4},\
         \"share_of_time_in_steps_with_reversal\":{:.4},\"mean_h_with\":{:.4e},\
         \"mean_h_without\":{:.4e},\"reversals\":{},\"reversals_per_unit_time_per_contact\":{:.4},\
         \"most_reversals_in_one_step\":{}}}",
        a.integrator,
        a.n,
        a.rtol,
        a.atol,
        a.t_end,
        s.accepted,
        s.rejected,
        with[0],
        with[1],
        without[0],
        without[1],
        with[0] as f64 / steps,
        h_with / a.t_end,
        h_with / with[0].max(1) as f64,
        h_without / without[0].max(1) as f64,
        total,
        total as f64 / a.t_end / m as f64,
        most
    ))
}

/// A system with its chain form hidden (`--jacobian blocks`): everything
/// else forwarded, `chain_jacobian` left at the default (`false`).
struct BlocksOnly<S>(S);

impl<S: OdeJacobian> OdeSystem for BlocksOnly<S> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn rest_state(&self) -> Vec<f64> {
        self.0.rest_state()
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.0.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
}

impl<S: OdeJacobian> OdeJacobian for BlocksOnly<S> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut nalgebra::DMatrix<f64>) {
        self.0.jacobian(t, y, jac)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.0.jacobian_structure()
    }
    fn block_jacobian(&self, t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        self.0.block_jacobian(t, y, jac)
    }
}

/// A system with the chain form but not the fused right-hand side and
/// Jacobian (`--jacobian chain-unfused`): `rhs_and_chain_jacobian` left at the
/// default, which calls `rhs` and `chain_jacobian` one after the other.
struct Unfused<S>(S);

impl<S: OdeJacobian> OdeSystem for Unfused<S> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.0.rhs(t, y, dy)
    }
    fn rest_state(&self) -> Vec<f64> {
        self.0.rest_state()
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.0.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
}

impl<S: OdeJacobian> OdeJacobian for Unfused<S> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut nalgebra::DMatrix<f64>) {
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

/// `--mechanical`: the chain and its `MechanicalSystem`, interleaved runs.
fn compare_mechanical(
    chain: &CyclicChain<30, LuGre, RampedHalfSine>,
    a: &Args,
) -> stickslip::Result<String> {
    let mech = chain.to_mechanical()?;
    let (mut wc, mut wm) = (Vec::new(), Vec::new());
    let mut same = true;
    for _ in 0..a.repeat {
        let (yc, sc, tc) = run_once(chain, a)?;
        let (ym, sm, tm) = run_once(&mech, a)?;
        same &= yc == ym && sc == sm;
        wc.push(tc);
        wm.push(tm);
    }
    wc.sort_by(f64::total_cmp);
    wm.sort_by(f64::total_cmp);
    let (c, m) = (wc[wc.len() / 2], wm[wm.len() / 2]);
    Ok(format!(
        "{{\"case\":\"B30-mechanical\",\"integrator\":\"{}\",\"repeat\":{},\"t_end\":{},\
         \"wall_chain_s\":{c:.6},\"wall_mechanical_s\":{m:.6},\"ratio\":{:.3},\
         \"identical_trajectory\":{same}}}",
        a.integrator,
        a.repeat,
        a.t_end,
        m / c
    ))
}

/// `--sweep K`: K independent B30 runs (ω ∈ [0.8, 1.2]) on 1 thread and on
/// all cores.
#[cfg(feature = "parallel")]
fn sweep(a: &Args) -> Result<String, String> {
    use rayon::prelude::*;
    let k = a.sweep;
    let omegas: Vec<f64> = (0..k)
        .map(|i| 0.8 + 0.4 * i as f64 / (k.max(2) - 1) as f64)
        .collect();
    let one = |omega: f64| -> stickslip::Result<f64> {
        let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
        let wave = RampedHalfSine::running_wave(1.0, 0.1, omega, 30, 1)?;
        let params = ChainParams {
            damping: 0.01,
            normal_load: 0.5,
            coupling: 0.0,
        };
        let sys = CyclicChain::<30, _, _>::uniform(law, wave, params)?;
        let tol = Tolerances::new(a.rtol, a.atol)?;
        let traj = solve(
            &sys,
            &mut Rodas4::new(tol),
            &sys.rest_state(),
            (0.0, a.t_end),
            &SolveOptions::new(Output::Final),
        )?;
        Ok(traj.last_state().map_or(f64::NAN, |y| y[0]))
    };
    let timed = |threads: usize| -> Result<(f64, f64), String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| e.to_string())?;
        let start = Instant::now();
        let x0: stickslip::Result<Vec<f64>> =
            pool.install(|| omegas.par_iter().map(|&w| one(w)).collect());
        let wall = start.elapsed().as_secs_f64();
        let sum = x0.map_err(|e| e.to_string())?.iter().sum::<f64>();
        Ok((wall, sum))
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (serial, s1) = timed(1)?;
    let (parallel, s2) = timed(cores)?;
    if s1 != s2 {
        return Err(format!("serial and parallel sweeps differ: {s1} vs {s2}"));
    }
    Ok(format!(
        "{{\"case\":\"B30-sweep\",\"runs\":{k},\"t_end\":{},\"rtol\":{:e},\"threads\":{cores},\
         \"wall_1_thread_s\":{serial:.6},\"wall_all_threads_s\":{parallel:.6},\"speed_up\":{:.3}}}",
        a.t_end,
        a.rtol,
        serial / parallel
    ))
}

#[cfg(not(feature = "parallel"))]
fn sweep(_a: &Args) -> Result<String, String> {
    Err(
        "--sweep needs the `parallel` feature: cargo run --release --features parallel \
         --example b30 -- --sweep 64"
            .into(),
    )
}

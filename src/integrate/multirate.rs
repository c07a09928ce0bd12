//! The multirate RODAS4 of [`MultirateRodas4`] (Savcenco, Hundsdorfer &
//! Verwer, BIT 47 (2007) 137–155).

use super::rosenbrock::{A, ALPHA, C, DENSE, GAMMA, GAMMA_I};
use super::{at_stop, check_start, check_system, clamp_step, BlockTridiagonalLu, Tolerances};
use crate::error::{Error, Result};
use crate::system::{BlockTridiagonal, ChainJacobian, JacobianStructure, OdeWindow, Topology};

/// Default limit of global step attempts in one [`MultirateRodas4::solve`]
/// and of local substep attempts of one window in one global step.
pub const DEFAULT_MAX_MULTIRATE_STEPS: usize = 10_000_000;

/// Named options of the multirate step ([`MultirateRodas4`]).
///
/// ```
/// use stickslip::integrate::{MultirateOptions, Tolerances};
/// let opts = MultirateOptions::new(Tolerances::new(1e-6, 1e-9)?);
/// assert_eq!((opts.threshold, opts.buffer, opts.max_refined), (1.0, 1, 0.1));
/// assert!(opts.validate().is_ok());
/// let bad = MultirateOptions { max_refined: 1.5, ..opts };
/// assert!(bad.validate().is_err());
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultirateOptions {
    /// Tolerances of the global step and of the local substeps.
    pub tol: Tolerances,
    /// `false`: plain RODAS4 (no refinement, global steps clamped to every
    /// kink of the system), the single-rate baseline of the same code.
    pub refine: bool,
    /// Refinement threshold `θ > 0` on the per-cell error `e_i`
    /// (`f64::INFINITY`: refine the kinks only).
    pub threshold: f64,
    /// Buffer cells `b` added on each side of a refined cell. With
    /// `2b + 1 ≥` the number of cells every refinement covers the whole
    /// chain, so the global step is rejected and halved instead; on a
    /// system with kinks that ends in [`Error::StepSizeTooSmall`] before
    /// the first kink (use `refine: false` for a single-rate step).
    pub buffer: usize,
    /// Largest fraction of cells over the threshold for which a global step
    /// is kept, in `(0, 1]`.
    pub max_refined: f64,
    /// Initial global step (positive, finite).
    pub h0: f64,
    /// Most global step attempts (accepted and rejected) in one
    /// [`MultirateRodas4::solve`] (≥ 1).
    pub max_steps: usize,
    /// Most local substep attempts of one window over one global step (≥ 1).
    pub max_substeps: usize,
}

impl MultirateOptions {
    /// `θ = 1`, one buffer cell, at most 10 % of the cells refined (on B30
    /// at N = 300 and 3000: 0.4–1.15× the time of the former 25 % at the
    /// same rtol, with ring-block errors up to 53× smaller; at N = 30 about
    /// 1.2× the time, even at equal accuracy; measured with the former
    /// forward-difference window `∂F/∂t`: docs/performance.md, "The refined
    /// fraction"),
    /// `h0 = 1e-5`, refinement on, [`DEFAULT_MAX_MULTIRATE_STEPS`] for both limits.
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            refine: true,
            threshold: 1.0,
            buffer: 1,
            max_refined: 0.1,
            h0: 1e-5,
            max_steps: DEFAULT_MAX_MULTIRATE_STEPS,
            max_substeps: DEFAULT_MAX_MULTIRATE_STEPS,
        }
    }

    /// Checks every option: the tolerances, `θ > 0` (not NaN),
    /// `0 < max_refined ≤ 1`, `h0` positive and finite, both limits ≥ 1.
    pub fn validate(&self) -> Result<()> {
        self.tol.check()?;
        if self.threshold.is_nan() || self.threshold <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "threshold",
                value: self.threshold,
                reason: "the refinement threshold must be positive (infinity: kinks only)",
            });
        }
        if !(self.max_refined > 0.0 && self.max_refined <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "max_refined",
                value: self.max_refined,
                reason: "the largest refined fraction must lie in (0, 1]",
            });
        }
        if !(self.h0.is_finite() && self.h0 > 0.0) {
            return Err(Error::InvalidParameter {
                name: "h0",
                value: self.h0,
                reason: "the initial step must be positive and finite",
            });
        }
        for (name, v) in [
            ("max_steps", self.max_steps),
            ("max_substeps", self.max_substeps),
        ] {
            if v == 0 {
                return Err(Error::InvalidParameter {
                    name,
                    value: 0.0,
                    reason: "a step limit must be at least 1",
                });
            }
        }
        Ok(())
    }
}

/// Work counters of the multirate step.
///
/// ```
/// use stickslip::integrate::MultirateStats;
/// let s = MultirateStats { accepted: 10, local_cell_attempts: 60, ..Default::default() };
/// assert_eq!(s.equivalent_attempts(30), 12.0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MultirateStats {
    /// Accepted global steps.
    pub accepted: usize,
    /// Rejected global steps (error test, failed factorisation, non-finite result).
    pub rejected: usize,
    /// Rejected global steps because too many cells were over the threshold.
    pub rejected_refined: usize,
    /// Accepted global steps with at least one window.
    pub refined_steps: usize,
    /// Windows integrated.
    pub windows: usize,
    /// Refined cells summed over the accepted global steps.
    pub refined_cells: usize,
    /// Local substeps accepted.
    pub local_accepted: usize,
    /// Local substeps rejected.
    pub local_rejected: usize,
    /// Cells × local attempts (each local attempt of `m` cells counts `m`).
    pub local_cell_attempts: usize,
    /// Right-hand sides of the whole system (the windows' are not counted).
    pub rhs_evals: usize,
}

impl MultirateStats {
    /// Global attempts plus the local attempts in units of a global attempt
    /// (`local_cell_attempts / cells`).
    pub fn equivalent_attempts(&self, cells: usize) -> f64 {
        (self.accepted + self.rejected + self.rejected_refined) as f64
            + self.local_cell_attempts as f64 / cells.max(1) as f64
    }
}

/// Elementary step factor of `rodas.f` for an error norm `err`.
fn factor(err: f64) -> f64 {
    if err == 0.0 {
        6.0
    } else {
        (0.9 * err.powf(-0.25)).clamp(0.2, 6.0)
    }
}

fn h_min(t: f64) -> f64 {
    1e-14 * t.abs().max(1.0)
}

/// The six RODAS4 stages of one step of size `h` from `(t, y)` with `f0 =
/// F(t, y)` and `ft ≈ ∂F/∂t`, `E = I/(γh) − J` factored in `lu`; `rhs`
/// evaluates `F`. Leaves the new state in `y1` and the error estimate
/// (`k_6`, stiffly accurate) in `k[5]`.
#[allow(clippy::too_many_arguments)]
fn stages(
    h: f64,
    t: f64,
    y: &[f64],
    f0: &[f64],
    ft: &[f64],
    k: &mut [Vec<f64>; 6],
    tmp: &mut [f64],
    y1: &mut [f64],
    lu: &BlockTridiagonalLu,
    mut rhs: impl FnMut(f64, &[f64], &mut [f64]),
) -> Result<()> {
    let d = y.len();
    for s in 0..6 {
        let (done, rest) = k.split_at_mut(s);
        let ks = &mut rest[0][..d];
        if s == 0 {
            ks.copy_from_slice(f0);
        } else {
            tmp.copy_from_slice(y);
            for (kj, &a) in done.iter().zip(&A[s]) {
                if a != 0.0 {
                    for (yt, kv) in tmp.iter_mut().zip(&kj[..d]) {
                        *yt += a * kv;
                    }
                }
            }
            rhs(t + ALPHA[s] * h, tmp, ks);
        }
        for (kj, &c) in done.iter().zip(&C[s]) {
            let c = c / h;
            for (kv, kjv) in ks.iter_mut().zip(&kj[..d]) {
                *kv += c * kjv;
            }
        }
        if GAMMA_I[s] != 0.0 {
            let g = h * GAMMA_I[s];
            for (kv, dv) in ks.iter_mut().zip(ft) {
                *kv += g * dv;
            }
        }
        lu.solve(ks)?;
    }
    for ((o, a), b) in y1.iter_mut().zip(&*tmp).zip(&k[5][..d]) {
        *o = a + b;
    }
    Ok(())
}

/// Factors `I/(γh) − J` of the chain form `cj` in `lu` (the block store
/// `blocks` decides if the condensation fails).
fn factor_lu(
    h: f64,
    cj: &ChainJacobian,
    lu: &mut BlockTridiagonalLu,
    blocks: &mut BlockTridiagonal,
) -> Result<()> {
    let shift = 1.0 / (GAMMA * h);
    if lu.factor_chain_shifted(shift, cj).is_ok() {
        return Ok(());
    }
    cj.write_blocks(blocks)?;
    lu.factor_shifted(shift, blocks)
}

/// The Jacobian and factorisation buffers of a chain (the global step) or
/// of a window (resized per window within the capacity of `cells − 1`).
#[derive(Debug, Clone)]
struct Factors {
    cj: ChainJacobian,
    lu: BlockTridiagonalLu,
    blocks: BlockTridiagonal,
}

impl Factors {
    fn new(structure: JacobianStructure) -> Result<Self> {
        let unsupported = Error::Unsupported {
            what: "the multirate step on a system without a chain form",
            reason: "it needs a block-tridiagonal chain Jacobian of 2 or 3 states per cell",
        };
        Ok(Self {
            cj: ChainJacobian::with_structure(structure).ok_or(unsupported.clone())?,
            lu: BlockTridiagonalLu::new(structure)?,
            blocks: BlockTridiagonal::with_structure(structure).ok_or(unsupported)?,
        })
    }

    /// Resizes the window buffers to `m` cells (no allocation: `m` is at
    /// most the size they were created with).
    fn set_cells(&mut self, m: usize) -> Result<()> {
        if self.cj.rows().len() != m {
            self.cj.set_bodies(m)?;
            self.lu.set_blocks(m)?;
            self.blocks.set_blocks(m)?;
        }
        Ok(())
    }
}

/// A multirate RODAS4 for chains: the strategy of Savcenco, Hundsdorfer &
/// Verwer, "A multirate time stepping strategy for stiff ordinary
/// differential equations", BIT 47 (2007) 137–155, on RODAS4 (Hairer &
/// Wanner, *Solving ODEs II*, sec. VI.4, `rodas.f`, METH = 1; the
/// coefficients of the library's [`Rodas4`](super::Rodas4)).
///
/// One **global step** `H` for all cells (a cell is a body of the chain: its
/// `(x, v)` or `(x, v, z)`, [`OdeWindow`]). Then, per cell `i`, the weighted
/// RMS of the embedded error estimate over its components, `e_i`. Cells with
/// `e_i > θ`, and cells whose input (the excitation) has a kink inside the
/// step, are **refined**: with a buffer of `b` cells on each side they form
/// windows (contiguous runs of cells), and each window is integrated again
/// over `[t, t + H]` with its own adaptive RODAS4 substeps (clamped to its
/// own cells' kinks), the two cells next to it (the halo) taken from the
/// global step's 3rd-order dense output (`rodas.f` `CONTRO`). A window of
/// the chain is an open chain: its Jacobian is the chain form of its own
/// cells (the halo is a given function of time, so its columns go into the
/// right-hand side, exactly), factored by the crate's condensation. The
/// window's `∂F/∂t` is the excitation's (a forward difference with the halo
/// held) plus `(∂F/∂y_halo) ẏ_halo` with `ẏ_halo` the dense output's
/// derivative, exact if the system provides
/// [`OdeWindow::halo_rates_window`] (the chains do; otherwise a forward
/// difference with the halo moved, which at a velocity reversal straddles
/// the boundary contact's `|v_rel|` kink unseen by the error estimate).
///
/// Step-size control of the global step: it is retried with `H/2` if more
/// than a fraction `max_refined` of the cells have `e_i > θ` (the pulse
/// edges do not count: the coincident edges of blades `i` and `i + N/2` stay
/// inside every shorter step) or if every cell is marked, and with the
/// elementary factor of `rodas.f` if `E`, the RMS of `e_i` over the cells it
/// keeps, exceeds 1 (with `θ ≤ 1` it never does). The next step is
/// `H · clamp(0.9 E^{−1/4}, 0.2, 6)`, not larger than `H` after a retry or
/// when more than `max_refined / 2` of the cells are over `θ`. The local
/// substeps use the same elementary controller on the RMS over the window.
///
/// With `refine = false` it is plain RODAS4 on the whole chain with the
/// library's kink clamping (every step ends on the next kink of any cell):
/// the baseline of the same code.
///
/// It is not an [`Integrator`](super::Integrator): a multirate step has no
/// single dense output over the whole chain (the windows have their own
/// substeps), so it offers no events and no output grid; it steps with
/// [`Self::init`] / [`Self::step`] or runs to a final state with
/// [`Self::solve`]. Every buffer is sized by the system in [`Self::init`]
/// (the windows' for `cells − 1` cells): stepping does not allocate.
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::integrate::{MultirateOptions, MultirateRodas4};
/// use stickslip::system::ChainParams;
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
/// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
/// let params = ChainParams { damping: 0.01, normal_load: 0.5, coupling: 0.0 };
/// let b30 = Chain::cyclic(30, law, wave, params)?;
/// let mut mr = MultirateRodas4::new(MultirateOptions::new(Tolerances::new(1e-6, 1e-9)?))?;
/// let y = mr.solve(&b30, &b30.rest_state(), 0.0, 2.0)?.to_vec();
/// assert_eq!(y.len(), 90);
/// assert!(mr.stats().windows > 0); // the pulse edges were refined
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct MultirateRodas4 {
    opts: MultirateOptions,
    stats: MultirateStats,
    ready: bool,
    t: f64,
    t_stop: f64,
    h: f64,
    cells: usize,
    stride: usize,
    cyclic: bool,
    // global buffers
    global: Option<Factors>,
    y: Vec<f64>,
    y1: Vec<f64>,
    f0: Vec<f64>,
    ft: Vec<f64>,
    tmp: Vec<f64>,
    k: [Vec<f64>; 6],
    e: Vec<f64>,
    mark: Vec<bool>,
    windows: Vec<(usize, usize)>,
    // window buffers (local state with halo, stages), one factorisation resized per window
    yw: Vec<f64>,
    yw1: Vec<f64>,
    f0w: Vec<f64>,
    ftw: Vec<f64>,
    kw: [Vec<f64>; 6],
    halo: Vec<f64>,
    /// The halo's rates `ẏ` (the dense output's derivative), laid out as `yw`.
    halo_rate: Vec<f64>,
    local: Option<Factors>,
}

impl MultirateRodas4 {
    /// An integrator with options `opts` (checked: [`MultirateOptions::validate`]).
    pub fn new(opts: MultirateOptions) -> Result<Self> {
        opts.validate()?;
        Ok(Self {
            opts,
            stats: MultirateStats::default(),
            ready: false,
            t: 0.0,
            t_stop: 0.0,
            h: 0.0,
            cells: 0,
            stride: 0,
            cyclic: false,
            global: None,
            y: Vec::new(),
            y1: Vec::new(),
            f0: Vec::new(),
            ft: Vec::new(),
            tmp: Vec::new(),
            k: Default::default(),
            e: Vec::new(),
            mark: Vec::new(),
            windows: Vec::new(),
            yw: Vec::new(),
            yw1: Vec::new(),
            f0w: Vec::new(),
            ftw: Vec::new(),
            kw: Default::default(),
            halo: Vec::new(),
            halo_rate: Vec::new(),
            local: None,
        })
    }

    /// The options.
    pub fn options(&self) -> &MultirateOptions {
        &self.opts
    }
    /// Work counters since the last [`Self::init`].
    pub fn stats(&self) -> MultirateStats {
        self.stats
    }
    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Starts at `(t0, y0)`, to stop at `t_stop > t0`, and sizes every buffer
    /// for `sys` (the windows' for up to `cells − 1` cells). Errors: a state
    /// of the wrong length or not finite, a backward span, a system whose
    /// cells do not make up its state, or one without a chain form of
    /// [`OdeWindow::cell_states`] states per cell.
    pub fn init<S: OdeWindow + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64],
        t_stop: f64,
    ) -> Result<()> {
        self.ready = false;
        let n = sys.dim();
        let (cells, s) = (sys.cells(), sys.cell_states());
        if cells == 0 || cells.checked_mul(s) != Some(n) {
            return Err(Error::DimensionMismatch {
                what: "cells × states per cell of the multirate system (its dimension)",
                expected: n,
                found: cells.saturating_mul(s),
            });
        }
        check_start(n, t0, y0, t_stop)?;
        let cyclic = sys.topology() == Topology::Cyclic;
        let structure = sys.jacobian_structure();
        let expected = JacobianStructure::BlockTridiagonal {
            block: s,
            blocks: cells,
            cyclic,
        };
        if structure != expected {
            return Err(Error::Unsupported {
                what: "the multirate step on a system whose Jacobian is not its cells' chain",
                reason: "jacobian_structure must be block-tridiagonal, one block per cell",
            });
        }
        self.global = Some(Factors::new(structure)?);
        // the windows: open chains of at most cells − 1 cells
        let most = (cells - 1).max(1);
        self.local = Some(Factors::new(JacobianStructure::BlockTridiagonal {
            block: s,
            blocks: most,
            cyclic: false,
        })?);
        for v in [&mut self.y1, &mut self.f0, &mut self.ft, &mut self.tmp] {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in self.k.iter_mut().chain(self.kw.iter_mut()) {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in [
            &mut self.yw,
            &mut self.yw1,
            &mut self.f0w,
            &mut self.ftw,
            &mut self.halo,
            &mut self.halo_rate,
        ] {
            v.clear();
            v.resize(n + 2 * s, 0.0);
        }
        self.e.clear();
        self.e.resize(cells, 0.0);
        self.mark.clear();
        self.mark.resize(cells, false);
        self.windows.clear();
        self.windows.reserve(cells);
        self.y.clear();
        self.y.extend_from_slice(y0);
        self.stats = MultirateStats::default();
        self.t = t0;
        self.t_stop = t_stop;
        self.h = self.opts.h0.min(t_stop - t0);
        self.cells = cells;
        self.stride = s;
        self.cyclic = cyclic;
        self.ready = true;
        Ok(())
    }

    /// `y(t1)` from `y(t0) = y0`: [`Self::init`], then [`Self::step`] until
    /// `t1`. Fails with [`Error::TooManySteps`] after
    /// [`MultirateOptions::max_steps`] global attempts.
    pub fn solve<S: OdeWindow + ?Sized>(
        &mut self,
        sys: &S,
        y0: &[f64],
        t0: f64,
        t1: f64,
    ) -> Result<&[f64]> {
        self.init(sys, t0, y0, t1)?;
        while self.t < self.t_stop {
            if at_stop(self.t, self.t_stop) {
                break;
            }
            self.step(sys)?;
            let st = &self.stats;
            if st.accepted + st.rejected + st.rejected_refined > self.opts.max_steps {
                return Err(Error::TooManySteps {
                    t: self.t,
                    max: self.opts.max_steps,
                });
            }
        }
        Ok(&self.y)
    }

    /// One accepted global step (retrying rejected attempts), its windows
    /// integrated with local substeps; nothing at the stop time. Errors:
    /// [`Error::NotInitialised`] before [`Self::init`], a system of another
    /// dimension, [`Error::StepSizeTooSmall`], [`Error::TooManySteps`] when a
    /// step or a window exceeds its attempt limit, [`Error::Unsupported`] if
    /// the system's chain form or window Jacobian is not written.
    #[allow(clippy::needless_range_loop)] // cells index several arrays
    pub fn step<S: OdeWindow + ?Sized>(&mut self, sys: &S) -> Result<()> {
        check_system("multirate step", self.ready, self.y.len(), sys.dim())?;
        if sys.cells() != self.cells || sys.cell_states() != self.stride {
            return Err(Error::DimensionMismatch {
                what: "cells of the system (the integrator was started on another system)",
                expected: self.cells,
                found: sys.cells(),
            });
        }
        if self.t >= self.t_stop {
            return Ok(());
        }
        if at_stop(self.t, self.t_stop) {
            self.t = self.t_stop;
            return Ok(());
        }
        let (cells, s) = (self.cells, self.stride);
        let Some(mut g) = self.global.take() else {
            return Err(Error::NotInitialised {
                what: "multirate step",
            });
        };
        let out = self.global_step(sys, &mut g, cells, s);
        self.global = Some(g);
        out
    }

    #[allow(clippy::needless_range_loop)]
    fn global_step<S: OdeWindow + ?Sized>(
        &mut self,
        sys: &S,
        g: &mut Factors,
        cells: usize,
        s: usize,
    ) -> Result<()> {
        let tol = self.opts.tol;
        let (t, t1) = (self.t, self.t_stop);
        let mut h = self.h;
        sys.rhs(t, &self.y, &mut self.f0);
        self.stats.rhs_evals += 1;
        if !sys.chain_jacobian(t, &self.y, &mut g.cj) {
            return Err(Error::Unsupported {
                what: "the multirate step on a system without a chain form",
                reason: "chain_jacobian returned false",
            });
        }
        // the end of this step: the stop time, and without refinement the next kink
        let mut t_end = t1;
        if !self.opts.refine {
            let tiny = 64.0 * f64::EPSILON * t.abs().max(1.0);
            let mut from = t;
            let kink = loop {
                match sys.next_kink(from) {
                    Some(k) if k - t <= tiny => from = k,
                    other => break other,
                }
            };
            if let Some(k) = kink.filter(|&k| k < t_end) {
                t_end = k;
            }
        }
        let mut ft_dt = f64::INFINITY;
        let mut rejected = false;
        let mut attempts = 0usize;
        loop {
            attempts += 1;
            if attempts > self.opts.max_steps {
                return Err(Error::TooManySteps {
                    t,
                    max: self.opts.max_steps,
                });
            }
            let hc = clamp_step(t, h, t_end, None);
            if hc < h_min(t) || !hc.is_finite() {
                return Err(Error::StepSizeTooSmall { t, h: hc });
            }
            if ft_dt > 0.5 * hc {
                let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt().min(0.5 * hc);
                let dt = (t + dt) - t;
                sys.rhs(t + dt, &self.y, &mut self.ft);
                self.stats.rhs_evals += 1;
                for (d, f) in self.ft.iter_mut().zip(&self.f0) {
                    *d = (*d - f) / dt;
                }
                ft_dt = dt;
            }
            if factor_lu(hc, &g.cj, &mut g.lu, &mut g.blocks).is_err() {
                // singular iteration matrix: halve the step
                self.stats.rejected += 1;
                h = 0.5 * hc;
                rejected = true;
                continue;
            }
            stages(
                hc,
                t,
                &self.y,
                &self.f0,
                &self.ft,
                &mut self.k,
                &mut self.tmp,
                &mut self.y1,
                &g.lu,
                |tt, yy, dd| sys.rhs(tt, yy, dd),
            )?;
            self.stats.rhs_evals += 5;
            // per-cell error norms
            let err = &self.k[5];
            let mut finite = true;
            for (i, ei) in self.e.iter_mut().enumerate() {
                let mut sum = 0.0;
                for c in s * i..s * (i + 1) {
                    let w = tol.atol + tol.rtol * self.y[c].abs().max(self.y1[c].abs());
                    let r = err[c] / w;
                    sum += r * r;
                }
                *ei = (sum / s as f64).sqrt();
                finite &=
                    ei.is_finite() && self.y1[s * i..s * (i + 1)].iter().all(|v| v.is_finite());
            }
            if !finite {
                self.stats.rejected += 1;
                h = 0.1 * hc;
                rejected = true;
                continue;
            }
            let (marked, by_error) = if self.opts.refine {
                self.mark_cells(sys, t, t + hc)
            } else {
                (0, 0)
            };
            // too many cells over the threshold (a shorter step helps; the
            // pulse edges inside the step do not count: coincident edges
            // of blades i and i + N/2 stay together however short it is)
            if by_error as f64 > self.opts.max_refined * cells as f64 || marked == cells {
                self.stats.rejected_refined += 1;
                h = 0.5 * hc;
                rejected = true;
                continue;
            }
            // RMS of e_i over the cells the global step keeps
            let (mut sum, mut kept) = (0.0, 0usize);
            for (ei, &m) in self.e.iter().zip(&self.mark) {
                if !m || !self.opts.refine {
                    sum += ei * ei;
                    kept += 1;
                }
            }
            let eg = (sum / kept.max(1) as f64).sqrt();
            let mut fac = factor(eg);
            if eg > 1.0 {
                self.stats.rejected += 1;
                h = hc * fac;
                rejected = true;
                continue;
            }
            if marked > 0 {
                self.refine_windows(sys, t, hc)?;
                self.stats.refined_steps += 1;
                self.stats.refined_cells += marked;
                if by_error as f64 > 0.5 * self.opts.max_refined * cells as f64 {
                    fac = fac.min(1.0);
                }
            }
            if rejected {
                fac = fac.min(1.0);
            }
            self.stats.accepted += 1;
            std::mem::swap(&mut self.y, &mut self.y1);
            let end = t + hc;
            self.t = if (t_end - end).abs() <= 4.0 * f64::EPSILON * t_end.abs().max(1.0) {
                t_end
            } else {
                end
            };
            self.h = hc * fac;
            return Ok(());
        }
    }

    /// Marks the cells to refine over `(t, t_end)` (error above `θ` or a kink
    /// of the cell's input, dilated by the buffer), collects the windows and
    /// returns the number of marked cells and of cells over the threshold.
    fn mark_cells<S: OdeWindow + ?Sized>(&mut self, sys: &S, t: f64, t_end: f64) -> (usize, usize) {
        let cells = self.e.len();
        // a buffer of `cells` or more marks every cell reached either way
        let b = self.opts.buffer.min(cells);
        self.mark.fill(false);
        let cyclic = self.cyclic;
        let mut any = false;
        let mut by_error = 0;
        for i in 0..cells {
            let over = self.e[i] > self.opts.threshold;
            by_error += usize::from(over);
            if over || sys.cell_kink(i, t, t_end).is_some() {
                any = true;
                for d in 0..=2 * b {
                    // cell i − b + d
                    let j = i as isize - b as isize + d as isize;
                    if cyclic {
                        self.mark[j.rem_euclid(cells as isize) as usize] = true;
                    } else if (0..cells as isize).contains(&j) {
                        self.mark[j as usize] = true;
                    }
                }
            }
        }
        self.windows.clear();
        if !any {
            return (0, 0);
        }
        let marked = self.mark.iter().filter(|&&m| m).count();
        if marked == cells {
            return (marked, by_error); // the whole chain: no window, rejected by the caller
        }
        // runs of marked cells; a cyclic chain starts after an unmarked cell
        let start = if cyclic {
            (0..cells).find(|&i| !self.mark[i]).map_or(0, |i| i + 1)
        } else {
            0
        };
        let mut run: Option<(usize, usize)> = None;
        for step in 0..cells {
            let i = (start + step) % cells;
            if self.mark[i] {
                run = Some(match run {
                    Some((a, m)) => (a, m + 1),
                    None => (i, 1),
                });
            } else if let Some(r) = run.take() {
                self.windows.push(r);
            }
        }
        if let Some(r) = run {
            self.windows.push(r);
        }
        (marked, by_error)
    }

    /// Integrates every window over `[t, t + hg]` with local substeps and
    /// writes the results into the global step's new state.
    fn refine_windows<S: OdeWindow + ?Sized>(&mut self, sys: &S, t: f64, hg: f64) -> Result<()> {
        let windows = std::mem::take(&mut self.windows);
        let Some(mut local) = self.local.take() else {
            self.windows = windows;
            return Err(Error::NotInitialised {
                what: "multirate window buffers",
            });
        };
        let mut out = Ok(());
        for &(first, m) in &windows {
            out = local
                .set_cells(m)
                .and_then(|()| self.window(sys, &mut local, t, hg, first, m));
            if out.is_err() {
                break;
            }
        }
        self.windows = windows;
        self.local = Some(local);
        out
    }

    /// One window of `m` cells from `first`, local substeps over `[t, t + hg]`.
    #[allow(clippy::needless_range_loop, clippy::too_many_arguments)]
    fn window<S: OdeWindow + ?Sized>(
        &mut self,
        sys: &S,
        bufs: &mut Factors,
        t: f64,
        hg: f64,
        first: usize,
        m: usize,
    ) -> Result<()> {
        let (cells, s, cyclic) = (self.cells, self.stride, self.cyclic);
        let d = m * s;
        let w = s * (m + 2);
        let tol = self.opts.tol;
        let max_substeps = self.opts.max_substeps;
        let Self {
            k,
            y,
            y1,
            e,
            yw,
            yw1,
            f0w,
            ftw,
            kw,
            halo,
            halo_rate,
            stats,
            ..
        } = self;
        let (k, y, y1g) = (&*k, &*y, &mut *y1);
        let ctx = Halo::new(k, y, y1g, (cells, cyclic), (first, m, s), t, hg);
        stats.windows += 1;
        // local state with halo slots: yw = [halo, cells, halo]
        for c in 0..m {
            let i = (first + c) % cells;
            yw[s * (c + 1)..s * (c + 2)].copy_from_slice(&y[s * i..s * (i + 1)]);
        }
        let t_end = t + hg;
        let mut tau = t;
        // the first substep from the window's largest global error
        let emax = (0..m).map(|c| e[(first + c) % cells]).fold(0.0, f64::max);
        let mut h = hg * factor(emax).min(1.0);
        let mut attempts = 0usize;
        while tau < t_end {
            if t_end - tau <= 64.0 * f64::EPSILON * t_end.abs().max(1.0) {
                break;
            }
            // the window's next kink
            let tiny = 64.0 * f64::EPSILON * tau.abs().max(1.0);
            let mut stop = t_end;
            for c in 0..m {
                if let Some(kt) = sys.cell_kink((first + c) % cells, tau, stop) {
                    if kt - tau > tiny {
                        stop = stop.min(kt);
                    }
                }
            }
            // F and J at the substep start
            ctx.fill(tau, &mut yw[..w]);
            sys.rhs_window(tau, first, &yw[..w], &mut f0w[..d]);
            if !sys.jacobian_window(tau, first, &yw[..w], &mut bufs.cj) {
                return Err(Error::Unsupported {
                    what: "the multirate step on a system without a window Jacobian",
                    reason: "jacobian_window returned false",
                });
            }
            let mut ft_dt = f64::INFINITY;
            let mut rejected = false;
            loop {
                attempts += 1;
                if attempts > max_substeps {
                    return Err(Error::TooManySteps {
                        t: tau,
                        max: max_substeps,
                    });
                }
                let hc = clamp_step(tau, h, stop, None);
                if hc < h_min(tau) || !hc.is_finite() {
                    return Err(Error::StepSizeTooSmall { t: tau, h: hc });
                }
                if ft_dt > 0.5 * hc {
                    // ∂F/∂t along the halo's motion: the explicit part (the
                    // excitation) by a forward difference with the halo held
                    // at τ, plus (∂F/∂y_halo) ẏ_halo exactly if the system
                    // provides the halo columns; else the forward difference
                    // with the halo moved (which straddles the |v_rel| kink
                    // of a boundary contact at a reversal: docs/performance.md)
                    let dt = (f64::EPSILON * tau.abs().max(1e-5)).sqrt().min(0.5 * hc);
                    let dt = (tau + dt) - tau;
                    sys.rhs_window(tau + dt, first, &yw[..w], &mut ftw[..d]);
                    for (dv, f) in ftw[..d].iter_mut().zip(&f0w[..d]) {
                        *dv = (*dv - f) / dt;
                    }
                    ctx.fill_rate(tau, &mut halo_rate[..w]);
                    if !sys.halo_rates_window(tau, first, &yw[..w], &halo_rate[..w], &mut ftw[..d])
                    {
                        halo[..w].copy_from_slice(&yw[..w]);
                        ctx.fill(tau + dt, &mut halo[..w]);
                        sys.rhs_window(tau + dt, first, &halo[..w], &mut ftw[..d]);
                        for (dv, f) in ftw[..d].iter_mut().zip(&f0w[..d]) {
                            *dv = (*dv - f) / dt;
                        }
                    }
                    ft_dt = dt;
                }
                if factor_lu(hc, &bufs.cj, &mut bufs.lu, &mut bufs.blocks).is_err() {
                    stats.local_rejected += 1;
                    h = 0.5 * hc;
                    rejected = true;
                    continue;
                }
                stats.local_cell_attempts += m;
                // the six stages; the stage argument lives in the middle of `halo`
                for st in 0..6 {
                    let (done, rest) = kw.split_at_mut(st);
                    let ks = &mut rest[0][..d];
                    if st == 0 {
                        ks.copy_from_slice(&f0w[..d]);
                    } else {
                        let tt = tau + ALPHA[st] * hc;
                        {
                            let mid = &mut halo[s..s + d];
                            mid.copy_from_slice(&yw[s..s + d]);
                            for (kj, &a) in done.iter().zip(&A[st]) {
                                if a != 0.0 {
                                    for (yt, kv) in mid.iter_mut().zip(&kj[..d]) {
                                        *yt += a * kv;
                                    }
                                }
                            }
                        }
                        ctx.fill(tt, &mut halo[..w]);
                        sys.rhs_window(tt, first, &halo[..w], ks);
                    }
                    for (kj, &c) in done.iter().zip(&C[st]) {
                        let c = c / hc;
                        for (kv, kjv) in ks.iter_mut().zip(&kj[..d]) {
                            *kv += c * kjv;
                        }
                    }
                    if GAMMA_I[st] != 0.0 {
                        let g = hc * GAMMA_I[st];
                        for (kv, dv) in ks.iter_mut().zip(&ftw[..d]) {
                            *kv += g * dv;
                        }
                    }
                    bufs.lu.solve(ks)?;
                }
                let mut sum = 0.0;
                for c in 0..d {
                    yw1[c] = halo[s + c] + kw[5][c];
                    let wt = tol.atol + tol.rtol * yw[s + c].abs().max(yw1[c].abs());
                    let q = kw[5][c] / wt;
                    sum += q * q;
                }
                let err = (sum / d as f64).sqrt();
                if !err.is_finite() || yw1[..d].iter().any(|v| !v.is_finite()) {
                    stats.local_rejected += 1;
                    h = 0.1 * hc;
                    rejected = true;
                    continue;
                }
                let mut fac = factor(err);
                if err > 1.0 {
                    stats.local_rejected += 1;
                    h = hc * fac;
                    rejected = true;
                    continue;
                }
                if rejected {
                    fac = fac.min(1.0);
                }
                stats.local_accepted += 1;
                yw[s..s + d].copy_from_slice(&yw1[..d]);
                let end = tau + hc;
                tau = if (stop - end).abs() <= 4.0 * f64::EPSILON * stop.abs().max(1.0) {
                    stop
                } else {
                    end
                };
                h = hc * fac;
                break;
            }
        }
        for c in 0..m {
            let i = (first + c) % cells;
            y1g[s * i..s * (i + 1)].copy_from_slice(&yw[s * (c + 1)..s * (c + 2)]);
        }
        Ok(())
    }
}

/// Most states per cell (the chain form has 2 or 3).
const MAX_CELL_STATES: usize = 3;

/// Where a window's halo cells come from: the global step `[t, t + hg]`'s
/// dense output (`rodas.f` `CONTRO`:
/// `y(t + θH) = (1 − θ) y₀ + θ (y₁ + (1 − θ)(c₂ + θ c₃))`, `c_r = Σ_j d_rj k_j`),
/// its coefficients `y₀, y₁, c₂, c₃` of the two halo cells taken once per
/// window from the global step's `y₀`, `y₁` (before the windows overwrite it:
/// halo cells are never in a window) and stages `k`.
struct Halo {
    s: usize,
    t: f64,
    hg: f64,
    /// Offset of the right halo cell in a window buffer.
    right_at: usize,
    /// Left and right halo cell (absent at the ends of an open chain):
    /// `[y₀, y₁, c₂, c₃]` per state.
    sides: [Option<[[f64; 4]; MAX_CELL_STATES]>; 2],
}

impl Halo {
    #[allow(clippy::too_many_arguments)]
    fn new(
        k: &[Vec<f64>; 6],
        y0: &[f64],
        y1: &[f64],
        (cells, cyclic): (usize, bool),
        (first, m, s): (usize, usize, usize),
        t: f64,
        hg: f64,
    ) -> Self {
        let left = if first > 0 {
            Some(first - 1)
        } else if cyclic {
            Some(cells - 1)
        } else {
            None
        };
        let r = first + m;
        let right = if r < cells {
            Some(r)
        } else if cyclic {
            Some(r - cells)
        } else {
            None
        };
        let coefficients = |cell: Option<usize>| {
            cell.map(|i| {
                let mut v = [[0.0; 4]; MAX_CELL_STATES];
                for (q, vq) in v.iter_mut().enumerate().take(s) {
                    let c = s * i + q;
                    let (mut c2, mut c3) = (0.0, 0.0);
                    for j in 0..5 {
                        c2 += DENSE[0][j] * k[j][c];
                        c3 += DENSE[1][j] * k[j][c];
                    }
                    *vq = [y0[c], y1[c], c2, c3];
                }
                v
            })
        };
        Self {
            s,
            t,
            hg,
            right_at: s * (m + 1),
            sides: [coefficients(left), coefficients(right)],
        }
    }

    /// The halo cells' rates `dy/dt` of the dense output into `buf` (the
    /// layout of [`Self::fill`]):
    /// `(y₁ − y₀ + (1 − 2θ)(c₂ + θ c₃) + θ (1 − θ) c₃) / H`.
    fn fill_rate(&self, tt: f64, buf: &mut [f64]) {
        let s = self.s;
        let theta = (tt - self.t) / self.hg;
        for (side, at) in self.sides.iter().zip([0, self.right_at]) {
            let out = &mut buf[at..at + s];
            match side {
                Some(v) => {
                    for (o, &[a, b, c2, c3]) in out.iter_mut().zip(v) {
                        *o = (b - a
                            + (1.0 - 2.0 * theta) * (c2 + theta * c3)
                            + theta * (1.0 - theta) * c3)
                            / self.hg;
                    }
                }
                None => out.fill(0.0),
            }
        }
    }

    /// The halo cells of `buf` (layout: halo, `m` cells, halo) at time `tt`.
    fn fill(&self, tt: f64, buf: &mut [f64]) {
        let s = self.s;
        let theta = (tt - self.t) / self.hg;
        let th1 = 1.0 - theta;
        for (side, at) in self.sides.iter().zip([0, self.right_at]) {
            let out = &mut buf[at..at + s];
            match side {
                Some(v) => {
                    for (o, &[a, b, c2, c3]) in out.iter_mut().zip(v) {
                        *o = th1 * a + theta * (b + th1 * (c2 + theta * c3));
                    }
                }
                None => out.fill(0.0),
            }
        }
    }
}

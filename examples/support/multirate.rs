//! A multirate Rodas4 for chains (bench-only prototype, issue 16):
//! the strategy of Savcenco, Hundsdorfer & Verwer, "A multirate time stepping
//! strategy for stiff ordinary differential equations", BIT 47 (2007)
//! 137–155, on RODAS4 (Hairer & Wanner, *Solving ODEs II*, sec. VI.4,
//! `rodas.f`, METH = 1).
//!
//! One **global step** `H` for all cells (a cell is a body of the chain: its
//! `(x, v)` or `(x, v, z)`). Then, per cell `i`, the weighted RMS of the
//! embedded error estimate over its components, `e_i`. Cells with
//! `e_i > θ`, and cells whose input (the excitation) has a kink inside the
//! step, are **refined**: with a buffer of `b` cells on each side they form
//! windows (contiguous runs of cells), and each window is integrated again
//! over `[t, t + H]` with its own adaptive RODAS4 substeps (clamped to its own
//! cells' kinks), the two cells next to it (the halo) taken from the global
//! step's 3rd-order dense output (`rodas.f` `CONTRO`). A window of the chain
//! is an open chain: its Jacobian is the chain form of its own cells (the
//! halo is a given function of time, so its columns go into the right-hand
//! side, exactly), factored by the crate's condensation.
//!
//! Step-size control of the global step: it is retried with `H/2` if more
//! than a fraction `max_refined` of the cells have `e_i > θ` (the pulse edges
//! do not count: the coincident edges of blades `i` and `i + N/2` stay
//! inside every shorter step) or if every cell is marked, and with the
//! elementary factor of `rodas.f` if `E`, the RMS of `e_i` over the cells it
//! keeps, exceeds 1 (with `θ ≤ 1` it never does). The next step is
//! `H · clamp(0.9 E^{−1/4}, 0.2, 6)`, not larger than `H` after a retry or
//! when more than `max_refined / 2` of the cells are over `θ`. The local
//! substeps use the same elementary controller on the RMS over the window.
//!
//! With `refine = false` it is plain RODAS4 on the whole chain with the
//! library's kink clamping (every step ends on the next kink of any cell):
//! the baseline of the same code.
//!
//! Not in the library: it needs the right-hand side of a window of cells
//! ([`Windowed`]), which `OdeSystem` does not have.

#![allow(dead_code)]

use std::f64::consts::PI;

use nalgebra::DMatrix;
use stickslip::excitation::{Excitation, RampedHalfSine};
use stickslip::friction::{ContactState, FrictionLaw};
use stickslip::integrate::{BlockTridiagonalLu, Tolerances};
use stickslip::system::{
    BlockTridiagonal, Chain, ChainJacobian, JacobianStructure, OdeJacobian, OdeSystem, Topology,
};
use stickslip::{Error, Result};

/// A chain of cells whose right-hand side can be evaluated on a window of
/// cells, given the states of the two neighbouring cells (the halo).
pub trait Windowed: OdeJacobian {
    /// Number of cells (bodies).
    fn cells(&self) -> usize;
    /// States per cell (2 or 3).
    fn stride(&self) -> usize;
    /// Whether the last cell is coupled to the first.
    fn cyclic(&self) -> bool;
    /// `F` of the `dy.len() / stride` cells `first, first + 1, …` (mod
    /// `cells`) at `t`; `y` holds `count + 2` cells: the left halo cell
    /// `first − 1`, the window, the right halo cell (halo cells that do not
    /// exist in an open chain are ignored).
    fn rhs_window(&self, t: f64, first: usize, y: &[f64], dy: &mut [f64]);
    /// `∂F/∂y_window` of the same window (the halo's columns left out) into
    /// `jac`, an open chain form of `count` bodies.
    fn jacobian_window(&self, t: f64, first: usize, y: &[f64], jac: &mut ChainJacobian);
    /// The first kink of cell `i`'s input in `(t0, t1)`, if any.
    fn cell_kink(&self, i: usize, t0: f64, t1: f64) -> Option<f64>;
}

/// Settings of the multirate step.
#[derive(Debug, Clone, Copy)]
pub struct MultirateSettings {
    /// Tolerances of the global step and of the local substeps.
    pub tol: Tolerances,
    /// `false`: plain RODAS4 (no refinement, global steps clamped to every kink).
    pub refine: bool,
    /// Refinement threshold `θ` on the per-cell error `e_i`.
    pub threshold: f64,
    /// Buffer cells on each side of a refined cell.
    pub buffer: usize,
    /// Largest fraction of cells over the threshold for which a global step is kept.
    pub max_refined: f64,
    /// Initial global step.
    pub h0: f64,
}

impl MultirateSettings {
    /// `θ = 1`, one buffer cell, at most 25 % refined, `h0 = 1e-5`.
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            refine: true,
            threshold: 1.0,
            buffer: 1,
            max_refined: 0.25,
            h0: 1e-5,
        }
    }
}

/// Work counters.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MultirateStats {
    /// Accepted global steps.
    pub accepted: usize,
    /// Rejected global steps (error).
    pub rejected: usize,
    /// Rejected global steps because too many cells were refined.
    pub rejected_refined: usize,
    /// Accepted global steps with at least one window.
    pub refined_steps: usize,
    /// Windows integrated.
    pub windows: usize,
    /// Refined cells summed over the accepted global steps.
    pub refined_cells: usize,
    /// Local substeps accepted / rejected.
    pub local_accepted: usize,
    /// Local substeps rejected.
    pub local_rejected: usize,
    /// Cells × local attempts (each local attempt of `m` cells counts `m`).
    pub local_cell_attempts: usize,
    /// Full right-hand sides.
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

// RODAS4 coefficients of `rodas.f` (ROCOE, METH = 1), as in the crate's Rodas4.
const GAMMA: f64 = 0.25;
const ALPHA: [f64; 6] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
const GAMMA_I: [f64; 6] = [0.25, -0.1043, 0.1035, -0.3620000000000023e-1, 0.0, 0.0];
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const A: [[f64; 5]; 6] = [
    [0.0; 5],
    [0.1544000000000000e+1, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [0.3314825187068521e+1, 0.2896124015972201e+1, 0.9986419139977817, 0.0, 0.0],
    [0.1221224509226641e+1, 0.6019134481288629e+1, 0.1253708332932087e+2, -0.6878860361058950, 0.0],
    [0.1221224509226641e+1, 0.6019134481288629e+1, 0.1253708332932087e+2, -0.6878860361058950, 1.0],
];
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const C: [[f64; 5]; 6] = [
    [0.0; 5],
    [-0.5668800000000000e+1, 0.0, 0.0, 0.0, 0.0],
    [-0.2430093356833875e+1, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -0.9594562251023355e+1, -0.2047028614809616e+2, 0.0, 0.0],
    [0.7496443313967647e+1, -0.1024680431464352e+2, -0.3399990352819905e+2, 0.1170890893206160e+2, 0.0],
    [0.8083246795921522e+1, -0.7981132988064893e+1, -0.3152159432874371e+2, 0.1631930543123136e+2,
        -0.6058818238834054e+1],
];
#[rustfmt::skip]
#[allow(clippy::excessive_precision)]
const DENSE: [[f64; 5]; 2] = [
    [0.1012623508344586e+2, -0.7487995877610167e+1, -0.3480091861555747e+2, -0.7992771707568823e+1,
        0.1025137723295662e+1],
    [-0.6762803392801253, 0.6087714651680015e+1, 0.1643084320892478e+2, 0.2476722511418386e+2,
        -0.6594389125716872e+1],
];

/// Elementary step factor of `rodas.f` for an error norm `err`.
fn factor(err: f64) -> f64 {
    if err == 0.0 {
        6.0
    } else {
        (0.9 * err.powf(-0.25)).clamp(0.2, 6.0)
    }
}

/// The library's step clamp: never past `t_end`, no sliver step before it.
fn clamp(t: f64, h: f64, t_end: f64) -> f64 {
    let h_max = t_end - t;
    if h >= h_max || h > 0.99 * h_max {
        h_max
    } else if h > 0.5 * h_max {
        0.5 * h_max
    } else {
        h
    }
}

fn h_min(t: f64) -> f64 {
    1e-14 * t.abs().max(1.0)
}

/// The six RODAS4 stages of one step of size `h` from `(t, y)` with `f0 =
/// F(t, y)` and `ft ≈ ∂F/∂t`, `E = I/(γh) − J` factored in `lu`; `rhs`
/// evaluates `F`. Leaves the new state in `y1` and the error estimate
/// (`k_6`, stiffly accurate) in `k[5]`; returns the stage-6 argument in `tmp`.
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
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
    for i in 0..d {
        y1[i] = tmp[i] + k[5][i];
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

/// Buffers of one window size.
struct WindowBuffers {
    cj: ChainJacobian,
    lu: BlockTridiagonalLu,
    blocks: BlockTridiagonal,
}

/// The multirate RODAS4 integrator (see the module documentation).
pub struct MultirateRodas4 {
    set: MultirateSettings,
    /// Work counters of the last [`Self::solve`].
    pub stats: MultirateStats,
    // global buffers
    y: Vec<f64>,
    y1: Vec<f64>,
    f0: Vec<f64>,
    ft: Vec<f64>,
    tmp: Vec<f64>,
    k: [Vec<f64>; 6],
    e: Vec<f64>,
    mark: Vec<bool>,
    windows: Vec<(usize, usize)>,
    // window buffers (local state with halo, stages), per-size factorisations
    yw: Vec<f64>,
    yw1: Vec<f64>,
    f0w: Vec<f64>,
    ftw: Vec<f64>,
    kw: [Vec<f64>; 6],
    halo: Vec<f64>,
    by_size: Vec<Option<WindowBuffers>>,
}

impl MultirateRodas4 {
    /// An integrator with settings `set`.
    pub fn new(set: MultirateSettings) -> Self {
        Self {
            set,
            stats: MultirateStats::default(),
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
            by_size: Vec::new(),
        }
    }

    /// `y(t1)` from `y(t0) = y0`.
    #[allow(clippy::needless_range_loop)] // cells index several arrays
    pub fn solve<S: Windowed>(
        &mut self,
        sys: &S,
        y0: &[f64],
        t0: f64,
        t1: f64,
    ) -> Result<Vec<f64>> {
        let n = sys.dim();
        let (cells, s) = (sys.cells(), sys.stride());
        if y0.len() != n || cells * s != n || cells == 0 {
            return Err(Error::DimensionMismatch {
                what: "initial state of the multirate integrator",
                expected: cells * s,
                found: y0.len(),
            });
        }
        if !t0.is_finite() || !t1.is_finite() || t1 <= t0 {
            return Err(Error::InvalidParameter {
                name: "t1",
                value: t1,
                reason: "the end time must be finite and after the start time",
            });
        }
        let structure = sys.jacobian_structure();
        let mut cj = ChainJacobian::with_structure(structure).ok_or(Error::Unsupported {
            what: "the multirate step on a system without a chain form",
            reason: "it needs a block-tridiagonal chain Jacobian",
        })?;
        let mut lu = BlockTridiagonalLu::new(structure)?;
        let mut blocks = BlockTridiagonal::with_structure(structure).ok_or(Error::Unsupported {
            what: "the multirate step on a system without a chain form",
            reason: "it needs a block-tridiagonal chain Jacobian",
        })?;
        self.stats = MultirateStats::default();
        for v in [&mut self.y1, &mut self.f0, &mut self.ft, &mut self.tmp] {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in self.k.iter_mut().chain(self.kw.iter_mut()) {
            v.clear();
            v.resize(n, 0.0);
        }
        for v in [&mut self.yw, &mut self.yw1, &mut self.f0w, &mut self.ftw] {
            v.clear();
            v.resize(n + 2 * s, 0.0);
        }
        self.halo.clear();
        self.halo.resize(n + 2 * s, 0.0);
        self.e.clear();
        self.e.resize(cells, 0.0);
        self.mark.clear();
        self.mark.resize(cells, false);
        self.windows.clear();
        self.windows.reserve(cells);
        self.by_size.clear();
        self.by_size.resize_with(cells + 1, || None);
        self.y.clear();
        self.y.extend_from_slice(y0);

        let tol = self.set.tol;
        let mut t = t0;
        let mut h = self.set.h0.min(t1 - t0);
        while t < t1 {
            if t1 - t <= 64.0 * f64::EPSILON * t.abs().max(1.0) {
                break;
            }
            sys.rhs(t, &self.y, &mut self.f0);
            self.stats.rhs_evals += 1;
            if !sys.chain_jacobian(t, &self.y, &mut cj) {
                return Err(Error::Unsupported {
                    what: "the multirate step on a system without a chain form",
                    reason: "chain_jacobian returned false",
                });
            }
            // the end of this step: the stop time, and without refinement the next kink
            let mut t_end = t1;
            if !self.set.refine {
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
            loop {
                let hc = clamp(t, h, t_end);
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
                if factor_lu(hc, &cj, &mut lu, &mut blocks).is_err() {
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
                    &lu,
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
                let (marked, by_error) = if self.set.refine {
                    self.mark_cells(sys, t, t + hc)
                } else {
                    (0, 0)
                };
                // too many cells over the threshold (a shorter step helps; the
                // pulse edges inside the step do not count: coincident edges
                // of blades i and i + N/2 stay together however short it is)
                if by_error as f64 > self.set.max_refined * cells as f64 || marked == cells {
                    self.stats.rejected_refined += 1;
                    h = 0.5 * hc;
                    rejected = true;
                    continue;
                }
                // RMS of e_i over the cells the global step keeps
                let (mut sum, mut kept) = (0.0, 0usize);
                for (ei, &m) in self.e.iter().zip(&self.mark) {
                    if !m || !self.set.refine {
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
                    if by_error as f64 > 0.5 * self.set.max_refined * cells as f64 {
                        fac = fac.min(1.0);
                    }
                }
                if rejected {
                    fac = fac.min(1.0);
                }
                self.stats.accepted += 1;
                std::mem::swap(&mut self.y, &mut self.y1);
                let end = t + hc;
                t = if (t_end - end).abs() <= 4.0 * f64::EPSILON * t_end.abs().max(1.0) {
                    t_end
                } else {
                    end
                };
                h = hc * fac;
                break;
            }
        }
        Ok(self.y.clone())
    }

    /// Marks the cells to refine over `(t, t_end)` (error above `θ` or a kink
    /// of the cell's input, dilated by the buffer), collects the windows and
    /// returns the number of marked cells and of cells over the threshold.
    fn mark_cells<S: Windowed>(&mut self, sys: &S, t: f64, t_end: f64) -> (usize, usize) {
        let cells = self.e.len();
        let b = self.set.buffer;
        self.mark.fill(false);
        let cyclic = sys.cyclic();
        let mut any = false;
        let mut by_error = 0;
        for i in 0..cells {
            let over = self.e[i] > self.set.threshold;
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
    fn refine_windows<S: Windowed>(&mut self, sys: &S, t: f64, hg: f64) -> Result<()> {
        let windows = std::mem::take(&mut self.windows);
        let mut out = Ok(());
        for &(first, m) in &windows {
            out = self.window(sys, t, hg, first, m);
            if out.is_err() {
                break;
            }
        }
        self.windows = windows;
        out
    }

    /// One window of `m` cells from `first`, local substeps over `[t, t + hg]`.
    #[allow(clippy::needless_range_loop)]
    fn window<S: Windowed>(
        &mut self,
        sys: &S,
        t: f64,
        hg: f64,
        first: usize,
        m: usize,
    ) -> Result<()> {
        let (cells, s, cyclic) = (sys.cells(), sys.stride(), sys.cyclic());
        let d = m * s;
        let w = s * (m + 2);
        let tol = self.set.tol;
        if self.by_size[m].is_none() {
            let cj = ChainJacobian::new(s, m, false)?;
            let structure = cj.structure();
            self.by_size[m] = Some(WindowBuffers {
                lu: BlockTridiagonalLu::new(structure)?,
                blocks: BlockTridiagonal::new(s, m, false)?,
                cj,
            });
        }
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
            by_size,
            stats,
            ..
        } = self;
        let Some(bufs) = by_size[m].as_mut() else {
            return Err(Error::NotInitialised {
                what: "window buffers",
            });
        };
        let (k, y, y1g) = (&*k, &*y, &mut *y1);
        let ctx = Halo {
            cells,
            cyclic,
            first,
            m,
            s,
            t,
            hg,
        };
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
            ctx.fill(k, y, y1g, tau, &mut yw[..w]);
            sys.rhs_window(tau, first, &yw[..w], &mut f0w[..d]);
            sys.jacobian_window(tau, first, &yw[..w], &mut bufs.cj);
            let mut ft_dt = f64::INFINITY;
            let mut rejected = false;
            loop {
                let hc = clamp(tau, h, stop);
                if hc < h_min(tau) || !hc.is_finite() {
                    return Err(Error::StepSizeTooSmall { t: tau, h: hc });
                }
                if ft_dt > 0.5 * hc {
                    let dt = (f64::EPSILON * tau.abs().max(1e-5)).sqrt().min(0.5 * hc);
                    let dt = (tau + dt) - tau;
                    halo[..w].copy_from_slice(&yw[..w]);
                    ctx.fill(k, y, y1g, tau + dt, &mut halo[..w]);
                    sys.rhs_window(tau + dt, first, &halo[..w], &mut ftw[..d]);
                    for (dv, f) in ftw[..d].iter_mut().zip(&f0w[..d]) {
                        *dv = (*dv - f) / dt;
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
                        ctx.fill(k, y, y1g, tt, &mut halo[..w]);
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

/// Where a window's halo cells come from: the global step `[t, t + hg]`.
struct Halo {
    cells: usize,
    cyclic: bool,
    first: usize,
    m: usize,
    s: usize,
    t: f64,
    hg: f64,
}

impl Halo {
    /// The halo cells of `buf` (layout: halo, `m` cells, halo) at time `tt`
    /// from the global step's dense output (`rodas.f` `CONTRO`:
    /// `y(t + θH) = (1 − θ) y₀ + θ (y₁ + (1 − θ)(c₂ + θ c₃))`,
    /// `c_r = Σ_j d_rj k_j`), from the global step's `y₀`, `y₁` (before the
    /// windows overwrite it: halo cells are never in a window) and stages `k`.
    fn fill(&self, k: &[Vec<f64>; 6], y0: &[f64], y1: &[f64], tt: f64, buf: &mut [f64]) {
        let (cells, s, m) = (self.cells, self.s, self.m);
        let theta = (tt - self.t) / self.hg;
        let th1 = 1.0 - theta;
        let left = if self.first > 0 {
            Some(self.first - 1)
        } else if self.cyclic {
            Some(cells - 1)
        } else {
            None
        };
        let r = self.first + m;
        let right = if r < cells {
            Some(r)
        } else if self.cyclic {
            Some(r - cells)
        } else {
            None
        };
        for (cell, at) in [(left, 0), (right, s * (m + 1))] {
            let out = &mut buf[at..at + s];
            match cell {
                Some(i) => {
                    for (o, c) in out.iter_mut().zip(s * i..s * (i + 1)) {
                        let (mut c2, mut c3) = (0.0, 0.0);
                        for j in 0..5 {
                            c2 += DENSE[0][j] * k[j][c];
                            c3 += DENSE[1][j] * k[j][c];
                        }
                        *o = th1 * y0[c] + theta * (y1[c] + th1 * (c2 + theta * c3));
                    }
                }
                None => out.fill(0.0),
            }
        }
    }
}

/// A [`Chain`] driven by a running wave, with the window right-hand side
/// and Jacobian of [`Windowed`] (the same equations as the chain, eq. 12 of
/// the paper per unit mass: `ẍ_i + 2Dω_i ẋ_i + ω_i² x_i = F_i(t) + Q_i −
/// Q_{i−1}`, `Q_j = n_j f_j + k_j (x_{j+1} − x_j)`, `ż_j` of contact `j`
/// between bodies `j` and `j + 1`).
pub struct WindowedChain<L> {
    /// The chain (its own `rhs` and `chain_jacobian` serve the global step).
    pub chain: Chain<L, RampedHalfSine>,
}

impl<L: FrictionLaw> WindowedChain<L> {
    fn stride_of(&self) -> usize {
        self.chain.dim() / self.chain.natural_frequencies().len()
    }
    /// Contact `j`'s bodies exist (open chains have no contact after the last body).
    fn has_contact(&self, j: usize) -> bool {
        j < self.chain.laws().len()
    }
}

impl<L: FrictionLaw> OdeSystem for WindowedChain<L> {
    fn dim(&self) -> usize {
        self.chain.dim()
    }
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.chain.rhs(t, y, dy)
    }
    fn rest_state(&self) -> Vec<f64> {
        self.chain.rest_state()
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        self.chain.next_kink(t)
    }
    fn period(&self) -> Option<f64> {
        self.chain.period()
    }
}

impl<L: FrictionLaw> OdeJacobian for WindowedChain<L> {
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
        self.chain.jacobian(t, y, jac)
    }
    fn jacobian_structure(&self) -> JacobianStructure {
        self.chain.jacobian_structure()
    }
    fn block_jacobian(&self, t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        self.chain.block_jacobian(t, y, jac)
    }
    fn chain_jacobian(&self, t: f64, y: &[f64], jac: &mut ChainJacobian) -> bool {
        self.chain.chain_jacobian(t, y, jac)
    }
}

impl<L: FrictionLaw> Windowed for WindowedChain<L> {
    fn cells(&self) -> usize {
        self.chain.natural_frequencies().len()
    }
    fn stride(&self) -> usize {
        self.stride_of()
    }
    fn cyclic(&self) -> bool {
        self.chain.topology() == Topology::Cyclic
    }

    fn rhs_window(&self, t: f64, first: usize, y: &[f64], dy: &mut [f64]) {
        let s = self.stride_of();
        let nb = self.cells();
        let m = dy.len() / s;
        let omega = self.chain.natural_frequencies();
        let damping = self.chain.damping();
        let (laws, loads, kc) = (
            self.chain.laws(),
            self.chain.normal_loads(),
            self.chain.couplings(),
        );
        // excitation forces a chunk at a time (no allocation), both sides of the wrap
        const CHUNK: usize = 32;
        let mut forces = [0.0; CHUNK];
        let mut c0 = 0;
        while c0 < m {
            let g0 = (first + c0) % nb;
            let len = (m - c0).min(CHUNK).min(nb - g0);
            self.chain.excitation().forces(t, g0, &mut forces[..len]);
            for (q, &f) in forces[..len].iter().enumerate() {
                let c = c0 + q;
                let w = omega[g0 + q];
                let (x, v) = (y[s * (c + 1)], y[s * (c + 1) + 1]);
                dy[s * c] = v;
                dy[s * c + 1] = f - w * w * x - 2.0 * damping * w * v;
                if s == 3 {
                    dy[s * c + 2] = 0.0;
                }
            }
            c0 += len;
        }
        // contacts: the one from the left halo to cell 0, then one per cell
        // (local buffer index la = c, lb = c + 1 for c = 0 ..= m)
        for la in 0..=m {
            let j = (first + nb + la - 1) % nb; // contact j joins global bodies j, j + 1
            if !self.has_contact(j) || (la == 0 && !self.cyclic() && first == 0) {
                continue;
            }
            let lb = la + 1;
            let z = if s == 3 { y[s * la + 2] } else { 0.0 };
            let st = ContactState::sliding(y[s * lb + 1] - y[s * la + 1]).with_z(z);
            let (f, zdot) = laws[j].coefficient_and_rate(&st);
            let q = loads[j] * f + kc[j] * (y[s * lb] - y[s * la]);
            if la >= 1 {
                dy[s * (la - 1) + 1] += q;
                if s == 3 {
                    dy[s * (la - 1) + 2] = zdot;
                }
            }
            if lb <= m {
                dy[s * (lb - 1) + 1] -= q;
            }
        }
    }

    fn jacobian_window(&self, _t: f64, first: usize, y: &[f64], jac: &mut ChainJacobian) {
        let s = self.stride_of();
        let nb = self.cells();
        let omega = self.chain.natural_frequencies();
        let damping = self.chain.damping();
        let (laws, loads, kc) = (
            self.chain.laws(),
            self.chain.normal_loads(),
            self.chain.couplings(),
        );
        jac.fill_zero();
        let rows = jac.rows_mut();
        let m = rows.len();
        for (c, r) in rows.iter_mut().enumerate() {
            let w = omega[(first + c) % nb];
            r.x_v += 1.0;
            r.v_x += -w * w;
            r.v_v += -2.0 * damping * w;
        }
        for la in 0..=m {
            let j = (first + nb + la - 1) % nb;
            if !self.has_contact(j) || (la == 0 && !self.cyclic() && first == 0) {
                continue;
            }
            let lb = la + 1;
            let z = if s == 3 { y[s * la + 2] } else { 0.0 };
            let st = ContactState::sliding(y[s * lb + 1] - y[s * la + 1]).with_z(z);
            let p = laws[j].partials(&st);
            let (n, k) = (loads[j], kc[j]);
            let (a_in, b_in) = (la >= 1, lb <= m);
            if a_in {
                let ra = &mut rows[la - 1];
                ra.v_v += -(n * p.df_dv);
                ra.v_x += -k;
                if b_in {
                    ra.v_vn += n * p.df_dv;
                    ra.v_xn += k;
                }
                if s == 3 {
                    ra.v_z += n * p.df_dz;
                }
            }
            if b_in {
                let rb = &mut rows[lb - 1];
                rb.v_v += -(n * p.df_dv);
                rb.v_x += -k;
                if a_in {
                    rb.v_vp += n * p.df_dv;
                    rb.v_xp += k;
                    if s == 3 {
                        rb.v_zp += -(n * p.df_dz);
                    }
                }
            }
            if s == 3 && a_in {
                let ra = &mut rows[la - 1];
                if b_in {
                    ra.z_vn += p.dzdot_dv;
                }
                ra.z_v += -p.dzdot_dv;
                ra.z_z += p.dzdot_dz;
            }
        }
    }

    fn cell_kink(&self, i: usize, t0: f64, t1: f64) -> Option<f64> {
        // s_i = sin(ωt + iΔφ) = 0 at ωt + iΔφ = mπ (the library's formula)
        let exc = self.chain.excitation();
        let (omega, offset) = (exc.omega(), i as f64 * exc.phase_step());
        let m = ((omega * t0 + offset) / PI).floor() + 1.0;
        let mut tk = (m * PI - offset) / omega;
        if tk <= t0 {
            tk = ((m + 1.0) * PI - offset) / omega;
        }
        (tk < t1).then_some(tk)
    }
}

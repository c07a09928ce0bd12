//! The variational equations solved with each implicit (RODAS4) step's own
//! factorisation: [`Rodas4Variational`].

use nalgebra::DMatrix;

use super::{ParamFn, Variational};
use crate::error::{Error, Result};
use crate::integrate::rosenbrock::{A, ALPHA, C, DENSE, GAMMA_I};
use crate::integrate::{check_dense, locate, Integrator, InterleavedSolve, Rodas4, Stats, Stepper};
use crate::system::{BlockTridiagonal, OdeJacobian, OdeSystem};

/// What [`Rodas4Variational`] needs of an augmented system `(y, columns)`:
/// the base system, its dimension, the number of columns and the parameter
/// derivative of the last column (if any). Implemented by [`Variational`]
/// (`n` or `n + 1` columns) and [`super::Tangent`] (one column).
pub(super) trait Augmented<S: ?Sized>: OdeSystem {
    /// The base system `y' = F(t, y)`.
    fn base(&self) -> &S;
    /// Its dimension `n`.
    fn state_dim(&self) -> usize;
    /// Columns carried after the state.
    fn column_count(&self) -> usize;
    /// `∂F/∂p` for the last column (`ψ' = J ψ + ∂F/∂p`), if it is one.
    fn parameter_fn(&self) -> Option<ParamFn<S>>;
}

impl<S: OdeJacobian + ?Sized> Augmented<S> for Variational<'_, S> {
    fn base(&self) -> &S {
        self.sys
    }
    fn state_dim(&self) -> usize {
        self.n
    }
    fn column_count(&self) -> usize {
        self.columns()
    }
    fn parameter_fn(&self) -> Option<ParamFn<S>> {
        self.param
    }
}

/// Largest state dimension for which [`Rodas4Variational`] keeps its 14
/// stage Jacobians as dense matrices (a system without block structure):
/// `14 n²` entries, 29 MB at `n = 512`.
pub const MAX_DENSE_VARIATIONAL_DIM: usize = 512;

/// Most retakes of one step for the columns' error test.
const MAX_RETAKES: usize = 8;

/// Most kink indicators per state entry [`Rodas4Variational`] accepts
/// ([`OdeJacobian::jacobian_kinks`]; its buffers are sized by them).
pub const MAX_KINKS_PER_STATE: usize = 16;

/// Columns propagated together, interleaved (the remainder 4, 2, 1 at a time).
const CHUNK: usize = 8;

/// Most Newton iterations (each a retake of the state step) that move the
/// end of a step landed on a kink crossing onto the crossing.
const MAX_LANDING_ITERATIONS: usize = 10;

/// Kink crossings closer than this fraction of the state's step to one
/// another (a chain of them) are landed on together, and no landed step is
/// shorter than it (the landing is then moved to this distance from the
/// step's start): the sliver of the step on the wrong side of a kink is at
/// most this long (times the group's size), an error of at most
/// `SLIVER_FRACTION h ‖ΔJ‖ ‖φ‖` per crossing.
const SLIVER_FRACTION: f64 = 1e-9;

/// Tolerance of the landing: the landed step ends past the crossing by at
/// most this fraction of the state's step (or a few ulps of the time).
const LANDING_TOL: f64 = 1e-12;

/// Largest shift of a stage argument towards the step's start (as a fraction
/// of its distance) that puts it back on the step's side of a kink.
const MAX_SIDE_SHIFT: f64 = 0.25;

/// Moves the stage argument `y` (at time `t`) of a step from `y0` back onto
/// the side `sides[k]` of every kink indicator `k` it lies just across: to the
/// point of the segment towards `y0` where the indicator has that side (root
/// on the segment, bounded search), if that is within [`MAX_SIDE_SHIFT`] of
/// the segment; otherwise `y` is left as it is. A stage Jacobian then has
/// the one-sided value of the step's side even where the stage argument ends
/// a few rounding errors beyond the crossing the step was landed on.
fn onto_sides<S: OdeJacobian + ?Sized>(
    sys: &S,
    t: f64,
    y: &mut [f64],
    y0: &[f64],
    sides: &[f64],
    mix: &mut [f64],
) -> Result<()> {
    for (k, &side) in sides.iter().enumerate() {
        if side == 0.0 {
            continue;
        }
        let g = sys.jacobian_kink(k, t, y);
        if side * g > 0.0 {
            continue;
        }
        let g1 = sys.jacobian_kink(k, t, y0);
        if side * g1 <= 0.0 || !g.is_finite() {
            continue;
        }
        let y_now: &[f64] = y;
        let mu = locate(
            |mu| {
                for ((m, a), b) in mix.iter_mut().zip(y_now).zip(y0) {
                    *m = a + mu * (b - a);
                }
                Ok(sys.jacobian_kink(k, t, mix))
            },
            0.0,
            g,
            1.0,
            g1,
        )?;
        // the root search may end on the surface itself (an indicator
        // exactly zero, where the Jacobian is neither side's): move on until
        // the point is strictly on the side, in at most 64 doublings
        let mut mu = mu;
        for _ in 0..64 {
            if mu.is_nan() || mu > MAX_SIDE_SHIFT {
                break;
            }
            for ((m, a), b) in mix.iter_mut().zip(y.iter()).zip(y0) {
                *m = a + mu * (b - a);
            }
            if side * sys.jacobian_kink(k, t, mix) > 0.0 {
                y.copy_from_slice(mix);
                break;
            }
            mu = (2.0 * mu).max(f64::EPSILON);
        }
    }
    Ok(())
}

/// Whether every kink indicator at `(t, y)` is on its side `sides[k]` (or the
/// side is undecided, `0`).
fn on_sides<S: OdeJacobian + ?Sized>(sys: &S, t: f64, y: &[f64], sides: &[f64]) -> bool {
    sides
        .iter()
        .enumerate()
        .all(|(k, &side)| side == 0.0 || side * sys.jacobian_kink(k, t, y) > 0.0)
}

/// A Jacobian-like matrix in the storage the system provides.
#[derive(Debug, Clone)]
enum Op {
    Block(BlockTridiagonal),
    Dense(DMatrix<f64>),
}

impl Op {
    /// `J(t, y)` into `self`.
    fn eval<S: OdeJacobian + ?Sized>(&mut self, sys: &S, t: f64, y: &[f64]) -> Result<()> {
        match self {
            Op::Block(b) => {
                if !sys.block_jacobian(t, y, b) {
                    return Err(Error::Unsupported {
                        what: "Rodas4Variational on a system whose block Jacobian is not always written",
                        reason: "block_jacobian returned false after it had filled the structure at the start",
                    });
                }
            }
            Op::Dense(m) => sys.jacobian(t, y, m),
        }
        Ok(())
    }
    /// `self = s (a − base)`.
    fn set_scaled_diff(&mut self, a: &Op, base: &Op, s: f64) {
        match (self, a, base) {
            (Op::Block(o), Op::Block(a), Op::Block(b)) => {
                for ((o, a), b) in o.parts_mut().into_iter().zip(a.parts()).zip(b.parts()) {
                    for ((o, a), b) in o.iter_mut().zip(a).zip(b) {
                        *o = s * (a - b);
                    }
                }
            }
            (Op::Dense(o), Op::Dense(a), Op::Dense(b)) => {
                for ((o, a), b) in o.iter_mut().zip(a.iter()).zip(b.iter()) {
                    *o = s * (a - b);
                }
            }
            _ => {}
        }
    }
    /// `self += s a`.
    fn add_scaled(&mut self, a: &Op, s: f64) {
        match (self, a) {
            (Op::Block(o), Op::Block(a)) => {
                for (o, a) in o.parts_mut().into_iter().zip(a.parts()) {
                    for (o, a) in o.iter_mut().zip(a) {
                        *o += s * a;
                    }
                }
            }
            (Op::Dense(o), Op::Dense(a)) => {
                for (o, a) in o.iter_mut().zip(a.iter()) {
                    *o += s * a;
                }
            }
            _ => {}
        }
    }
    /// `out (+)= self · X` (added when `add`) for `W` columns stored
    /// interleaved: entry `r` of column `c` at `x[r W + c]`. The inner loops
    /// run over the `W` columns with one coefficient of the matrix.
    fn mul_interleaved<const W: usize>(&self, x: &[f64], out: &mut [f64], add: bool) {
        match self {
            Op::Block(b) => match b.block_size() {
                1 => block_mul_rows::<1, W>(b, x, out, add),
                2 => block_mul_rows::<2, W>(b, x, out, add),
                3 => block_mul_rows::<3, W>(b, x, out, add),
                4 => block_mul_rows::<4, W>(b, x, out, add),
                _ => block_mul_rows_any::<W>(b, x, out, add),
            },
            Op::Dense(m) => {
                if !add {
                    out.fill(0.0);
                }
                let n = m.nrows();
                for (j, xj) in x.chunks_exact(W).enumerate() {
                    let col = &m.as_slice()[j * n..(j + 1) * n];
                    for (a, o) in col.iter().zip(out.chunks_exact_mut(W)) {
                        if *a != 0.0 {
                            for (o, x) in o.iter_mut().zip(xj) {
                                *o += a * x;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// `out (+)= A X` for a block-(cyclic-)tridiagonal `A` of block size `B` and
/// `W` interleaved columns (`x[r W + c]`). The blocks outside an open chain's
/// structure are zero, so the products wrap around as if it were cyclic.
fn block_mul_rows<const B: usize, const W: usize>(
    a: &BlockTridiagonal,
    x: &[f64],
    out: &mut [f64],
    add: bool,
) {
    let nb = a.blocks();
    let [diag, upper, lower] = a.parts();
    let row = B * W;
    for (i, o) in out.chunks_exact_mut(row).enumerate().take(nb) {
        let jp = if i + 1 == nb { 0 } else { i + 1 };
        let jm = if i == 0 { nb - 1 } else { i - 1 };
        let (d, u, l) = (
            &diag[i * B * B..(i + 1) * B * B],
            &upper[i * B * B..(i + 1) * B * B],
            &lower[i * B * B..(i + 1) * B * B],
        );
        let (xi, xp, xm) = (
            &x[i * row..(i + 1) * row],
            &x[jp * row..(jp + 1) * row],
            &x[jm * row..(jm + 1) * row],
        );
        for (r, o) in o.chunks_exact_mut(W).enumerate() {
            let mut acc = [0.0; W];
            for k in 0..B {
                let (dv, uv, lv) = (d[r * B + k], u[r * B + k], l[r * B + k]);
                let (a, b, c) = (
                    &xi[k * W..(k + 1) * W],
                    &xp[k * W..(k + 1) * W],
                    &xm[k * W..(k + 1) * W],
                );
                for q in 0..W {
                    acc[q] += dv * a[q] + uv * b[q] + lv * c[q];
                }
            }
            if add {
                for (o, a) in o.iter_mut().zip(&acc) {
                    *o += a;
                }
            } else {
                o.copy_from_slice(&acc);
            }
        }
    }
}

fn block_mul_rows_any<const W: usize>(a: &BlockTridiagonal, x: &[f64], out: &mut [f64], add: bool) {
    let (b, nb) = (a.block_size(), a.blocks());
    let [diag, upper, lower] = a.parts();
    for i in 0..nb {
        let jp = if i + 1 == nb { 0 } else { i + 1 };
        let jm = if i == 0 { nb - 1 } else { i - 1 };
        for r in 0..b {
            let mut acc = [0.0; W];
            for k in 0..b {
                let e = i * b * b + r * b + k;
                let (xi, xp, xm) = (
                    &x[(i * b + k) * W..(i * b + k + 1) * W],
                    &x[(jp * b + k) * W..(jp * b + k + 1) * W],
                    &x[(jm * b + k) * W..(jm * b + k + 1) * W],
                );
                for q in 0..W {
                    acc[q] += diag[e] * xi[q] + upper[e] * xp[q] + lower[e] * xm[q];
                }
            }
            let o = &mut out[(i * b + r) * W..(i * b + r + 1) * W];
            if add {
                for (o, a) in o.iter_mut().zip(&acc) {
                    *o += a;
                }
            } else {
                o.copy_from_slice(&acc);
            }
        }
    }
}

/// What every chunk of columns needs of the step.
struct ChunkStep {
    n: usize,
    inv_h: f64,
    tol: Option<crate::integrate::Tolerances>,
    weighting: ColumnWeighting,
    /// Index of the parameter column, if any (the last).
    param_col: Option<usize>,
}

/// Buffers of the column stages (allocated at `init`, reused by every step).
#[derive(Debug, Clone, Default)]
struct Work {
    /// `J(t₀ + α_s h, Y_s)` of the six stages (`[0]` is `J(t₀, y₀)`).
    a: Vec<Op>,
    /// `B_s = ∂J/∂y[k_s] + h γ_s ∂J/∂t` (forward differences at `(t₀, y₀)`).
    b: Vec<Op>,
    /// Whether `B_s` is non-zero.
    b_used: [bool; 6],
    /// `∂J/∂t` and a scratch Jacobian.
    jt: Option<Op>,
    tmp: Option<Op>,
    /// Inhomogeneity of the parameter column at the six stages.
    g: [Vec<f64>; 6],
    /// `∂F/∂p(t₀, y₀)`, `∂F/∂p` at a shifted point (scratch).
    fp0: Vec<f64>,
    fp1: Vec<f64>,
    /// Column stage increments `K_1..K_6`, stage argument and `φ₀` of one
    /// chunk of columns, interleaved (entry `i` of column `c` at `i CHUNK + c`).
    kk: [Vec<f64>; 6],
    arg: Vec<f64>,
    phi: Vec<f64>,
    /// State scratch; one column for the dense solves.
    ytmp: Vec<f64>,
    scratch: Vec<f64>,
    /// Dense output `cont₂`, `cont₃` of the columns (`n` per column).
    cont: [Vec<f64>; 2],
    /// Extra Jacobian evaluations (added to the integrator's count).
    jacobians: usize,
    /// Side (sign) of each kink indicator at the step's start, `0` where it
    /// is zero; empty without kink stepping.
    sides: Vec<f64>,
    /// State scratch of the side search.
    mix: Vec<f64>,
}

/// RODAS4 on a [`Variational`] system: the state by [`Rodas4`] with its own
/// error control, and the variational columns `Φ' = J(t, y(t)) Φ`
/// (`ψ' = J ψ + ∂F/∂p`) through the **same steps with the same
/// factorisation** `E = I/(hγ) − J(t₀, y₀)`: the `n` (`n + 1`) columns cost
/// back-substitutions and structured products `J · v` (`O(N)` each on a
/// chain), never a factorisation of their own.
///
/// **The equations.** For the augmented system `z = (y, Φ)`, `z' = (F, J Φ)`,
/// the Jacobian is block lower triangular, `J_z = [[J, 0], [∂(JΦ)/∂y, J]]`,
/// so RODAS4 on `z` (Hairer & Wanner, *Solving ODEs II*, sec. IV.7, the
/// transformed form of [`Rodas4`]) splits into the state stages and, per
/// column `φ` and stage `s`,
///
/// ```text
/// E K_s = J(t₀ + α_s h, Y_s) (φ₀ + Σ_{j<s} a_sj K_j) + Σ_{j<s} (c_sj/h) K_j + B_s φ₀,
/// B_s = ∂J/∂y(t₀, y₀)[k_s] + h γ_s ∂J/∂t(t₀, y₀),     φ₁ = φ₀ + Σ_{j<5} a_6j K_j + K_5 + K_6,
/// ```
///
/// with `Y_s`, `k_s` the state's stage arguments and increments. `B_s` is the
/// coupling block `∂(JΦ)/∂y` applied to `k_s` plus the time derivative the
/// method needs for the non-autonomous column equation; both are forward
/// differences of the Jacobian at `(t₀, y₀)` (along `k_s`, and in `t` with
/// the width the step used for `∂F/∂t`). With them the columns are RODAS4 on
/// `z` with the exact `J_z` — order 4 — and, because a Rosenbrock step
/// differentiated with respect to `y₀` gives the same formulas, they are the
/// derivative of the discrete step map (internal numerical differentiation,
/// Bock 1981) up to the differencing error `O(√u)` of `B_s`. Without `B_s`
/// (the column equation treated as if `J` were frozen over the step but
/// evaluated at the stages) the columns drop to **order 1**: the unit test
/// measures 4.05, 4.02, 4.01 with `B_s` and 1.11, 1.03, 1.01 without, on the
/// Duffing oscillator with fixed steps `T/16 … T/128`.
///
/// **Error control.** The state's error test chooses the steps; the columns
/// have their own test with the same tolerances on their embedded estimate
/// `K₆` (the method is stiffly accurate; each column weighted by its norm,
/// [`ColumnWeighting`]), and a step too long for them is
/// retaken shorter, `h ← h · clamp(0.9 err^(−1/4), 0.2, 0.9)`, at most 8
/// times ([`Self::column_retakes`] counts them); the next step is capped at
/// `h · clamp(0.9 err^(−1/4), 0.2, 6)` as for the state. Where the Jacobian jumps (the
/// `|v|` of LuGre at zero relative velocity), the state's test alone lets the
/// columns' error grow. Fixed steps have no test: then the columns are the
/// derivative of the discrete map, as with [`Self::without_column_error_test`].
///
/// **Kink stepping.** A system whose Jacobian jumps on surfaces where `F`
/// stays continuous names them by indicator functions
/// ([`OdeJacobian::jacobian_kinks`]; the chains with a LuGre law: every
/// `v_rel,j`). Each indicator's side is kept from step to step; after each
/// accepted state step the sides at its end are compared with those at its
/// start (`O(N)`); where one changed, its zero is located on the step's
/// dense output (Illinois regula falsi, bounded), and the step is retaken to
/// end **just past the earliest crossing**: Newton on the indicator at the
/// retaken step's end (slope from the dense output), aimed past the root by
/// the time the indicator takes to leave its rounding level, to within
/// `1e-12 h` ([`Self::kink_landings`] counts the landings,
/// [`Self::kink_landing_counts`] the groups, floors and fallbacks). So no
/// step's stage Jacobians straddle the jump: they are the one-sided limits
/// of the step's side (a stage argument a rounding error beyond the surface
/// is moved back along the segment to the step's start). Crossings within
/// `1e-9 h` (or 16 ulps of `t`) of one another are landed on once, at the
/// last of them (a group), and no landed step is shorter than that floor:
/// the sliver stepped with the other side's Jacobian is at most that long,
/// an error of at most `1e-9 h ‖ΔJ‖ ‖φ‖` per crossing. If the retaken end
/// does not get past the crossing, the whole step is kept (it straddles
/// the crossing; the columns' error test guards it). The saltation matrix of such a
/// crossing is the identity, since the vector field has no jump,
/// `f⁺ − f⁻ = 0` (Leine & Nijmeijer, *Dynamics and Bifurcations of
/// Non-Smooth Mechanical Systems*, 2004, ch. 7): the columns go on
/// unchanged. A zero that is touched without a sign change, or two zeros of
/// one indicator within one step, are not seen (the columns' error test
/// still guards those steps). Systems without indicators (the default, e.g.
/// the arctangent law) are stepped exactly as without this, bit for bit.
/// Off by default ([`Self::with_kink_stepping`]); on the LuGre chains it is
/// now more accurate than the straddling steps at the same tolerance, with
/// fewer steps (`docs/performance.md`, kink stepping). **Cost per step:** up to 13 extra
/// Jacobian evaluations (the six stages, `∂J/∂t` and the six differences
/// along `k_s`; `O(N)` each on a chain) and, per column, 11 structured
/// products (stage 1 multiplies `φ₀` by `J(t₀, y₀) + B_1` at once) and 6
/// solves. The columns go through the stages 8 at a time stored
/// **interleaved** (entry `i` of column `c` at `8 i + c`), so that every
/// coefficient of a block product or of the block-LU solve multiplies 8
/// columns in one vectorised loop.
///
/// Use it wherever the periodic functions take an integrator ([`super::shoot`],
/// [`super::monodromy`], [`super::OrbitFamily`], and the matrix-free
/// [`super::shoot_krylov`] and [`super::leading_multipliers`] through its
/// `Integrator<Tangent>`: one column) for stiff systems (LuGre chains) that an
/// explicit integrator cannot take. Hybrid systems (mode
/// guards) go through the same driver calls (`retake` onto the switch,
/// `jump` with the [`Variational`] system's saltation), but that path is not
/// tested yet.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::integrate::{Rodas4, Tolerances};
/// use stickslip::periodic::{monodromy, Rodas4Variational};
/// use stickslip::system::{OdeJacobian, OdeSystem};
///
/// /// x'' + 0.2 x' + x = cos t: monodromy exp(A T) with eigenvalues exp((−0.1 ± i√0.99) 2π)
/// struct Linear;
/// impl OdeSystem for Linear {
///     fn dim(&self) -> usize { 2 }
///     fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[1]; dy[1] = t.cos() - 0.2 * y[1] - y[0]; }
///     fn period(&self) -> Option<f64> { Some(2.0 * std::f64::consts::PI) }
/// }
/// impl OdeJacobian for Linear {
///     fn jacobian(&self, _t: f64, _y: &[f64], j: &mut DMatrix<f64>) {
///         j.copy_from_slice(&[0.0, -1.0, 1.0, -0.2]);
///     }
/// }
/// let mut rodas = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-10, 1e-12)?));
/// let fd = monodromy(&Linear, &mut rodas, 0.0, &[0.0, 0.0], 2.0 * std::f64::consts::PI)?;
/// let det = fd.monodromy.determinant(); // = exp(trace(A) T) = exp(−0.4 π)
/// assert!((det - (-0.4 * std::f64::consts::PI).exp()).abs() < 1e-8);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Rodas4Variational {
    rodas: Rodas4,
    /// Whether the coupling and time-derivative terms `B_s` are used (off
    /// only in the order test).
    coupling: bool,
    z: Vec<f64>,
    z_prev: Vec<f64>,
    work: Work,
    ready: bool,
    /// Steps shortened by the columns' error test.
    retakes: usize,
    /// Whether the columns have their own error test (default).
    column_test: bool,
    /// How the columns' error estimate is weighted.
    weighting: ColumnWeighting,
    /// How the columns are solved with condensed step factors.
    solve: ColumnSolve,
    /// Whether steps end on the zero crossings of the system's kink
    /// indicators (default; a no-op for systems without any).
    kink_stepping: bool,
    /// Kink indicators `κ_k(t, y)` at the current time (empty without
    /// kink stepping or indicators).
    kinks: Vec<f64>,
    /// Dense-output state for the root search.
    ybuf: Vec<f64>,
    /// Steps shortened onto a kink crossing.
    landings: usize,
    /// Side (sign) of every kink indicator at the current time (`0`
    /// undecided); the indicators exactly on their surface keep the side
    /// they had.
    side_now: Vec<f64>,
    /// Crossings `(time, indicator)` of the last state step (scratch).
    crossings: Vec<(f64, usize)>,
    /// Crossings landed on together with another one (groups).
    grouped: usize,
    /// Landings held at the sliver floor after the step's start.
    floored: usize,
    /// Landings given up (the step straddles the crossing).
    fallbacks: usize,
}

/// Counts of [`Rodas4Variational`]'s kink stepping since `init`
/// ([`Rodas4Variational::kink_landing_counts`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct KinkLandingCounts {
    /// Steps shortened to end just past a crossing (or a group of them).
    pub landings: usize,
    /// Crossings landed on together with a later one of the same group
    /// (within the sliver floor of each other).
    pub grouped: usize,
    /// Landings held at the sliver floor after the step's start (a crossing
    /// closer to it than that, passed by at most the floor).
    pub floored: usize,
    /// Landings given up because the retaken end did not get past the
    /// crossing: the step straddles it (the columns' error test guards it).
    pub fallbacks: usize,
}

/// How [`Rodas4Variational`] solves the variational columns with a step's
/// factors when the state's iteration matrix `E = I/(hγ) − J` of a chain was
/// factored by velocity condensation
/// ([`BlockTridiagonalLu::set_condensation`](crate::integrate::BlockTridiagonalLu::set_condensation)).
/// All three give the same columns up to rounding; they differ in cost only
/// (for comparisons; `docs/performance.md`, monodromy section).
///
/// ```
/// use stickslip::integrate::{Rodas4, Tolerances};
/// use stickslip::periodic::{ColumnSolve, Rodas4Variational};
/// let r = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-8, 1e-10)?));
/// assert_eq!(r.column_solve(), ColumnSolve::Interleaved);
/// let r = r.with_column_solve(ColumnSolve::BlockFactors);
/// assert_eq!(r.column_solve(), ColumnSolve::BlockFactors);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnSolve {
    /// The 8 (4, 2, 1) columns of a chunk through the condensed factors at
    /// once, interleaved (the default; bit-identical to one at a time).
    #[default]
    Interleaved,
    /// One column at a time through the condensed factors.
    OneAtATime,
    /// The 3 × 3 (2 × 2) block elimination of the same matrix factored as
    /// well at every step, and the columns through it, interleaved.
    BlockFactors,
}

/// How [`Rodas4Variational`] weights the columns' error estimate `K₆` in its
/// error test (tolerances `atol`, `rtol` of the state integrator).
///
/// ```text
/// Entrywise:  err² = mean over columns c, entries i of (K₆[i,c] / (atol + rtol max(|φ₀[i,c]|, |φ₁[i,c]|)))²
/// ColumnNorm: err² = mean over columns c, entries i of (K₆[i,c] / (atol + rtol max(‖φ₀[·,c]‖_∞, ‖φ₁[·,c]‖_∞)))²
/// ```
///
/// `ColumnNorm` measures each column's error relative to the column's size
/// (the error of `M v` for a unit `v`, which is what the multipliers and the
/// Newton step see), so the small entries of a column are not held to
/// `atol`; `Entrywise` is the state's own weighting applied to every entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnWeighting {
    /// Every entry against its own size (the first version).
    Entrywise,
    /// Every entry against the largest entry of its column (the default).
    #[default]
    ColumnNorm,
}

impl Rodas4Variational {
    /// Wraps a configured [`Rodas4`] (tolerances, step limits, linear solver).
    pub fn new(rodas: Rodas4) -> Self {
        Self {
            rodas,
            coupling: true,
            z: Vec::new(),
            z_prev: Vec::new(),
            work: Work::default(),
            ready: false,
            retakes: 0,
            column_test: true,
            weighting: ColumnWeighting::default(),
            solve: ColumnSolve::default(),
            kink_stepping: false,
            kinks: Vec::new(),
            ybuf: Vec::new(),
            landings: 0,
            side_now: Vec::new(),
            crossings: Vec::new(),
            grouped: 0,
            floored: 0,
            fallbacks: 0,
        }
    }
    /// The state integrator.
    pub fn rodas(&self) -> &Rodas4 {
        &self.rodas
    }
    /// Lets the columns follow the state's steps without their own error test
    /// (cheaper: no retakes, and the columns are then the derivative of the
    /// discrete step map; but where the Jacobian jumps, e.g. LuGre, their
    /// error is not controlled).
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// use stickslip::periodic::Rodas4Variational;
    /// let r = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-8, 1e-10)?));
    /// assert!(r.has_column_error_test());
    /// assert!(!r.without_column_error_test().has_column_error_test());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn without_column_error_test(self) -> Self {
        Self {
            column_test: false,
            ..self
        }
    }
    /// Sets how the columns' error estimate is weighted in their error test
    /// (default [`ColumnWeighting::ColumnNorm`]).
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// use stickslip::periodic::{ColumnWeighting, Rodas4Variational};
    /// let r = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-8, 1e-10)?));
    /// assert_eq!(r.column_weighting(), ColumnWeighting::ColumnNorm);
    /// let r = r.with_column_weighting(ColumnWeighting::Entrywise);
    /// assert_eq!(r.column_weighting(), ColumnWeighting::Entrywise);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_column_weighting(self, weighting: ColumnWeighting) -> Self {
        Self { weighting, ..self }
    }
    /// Sets how the columns are solved with velocity-condensed step factors
    /// (default [`ColumnSolve::Interleaved`]; the other two for comparisons).
    pub fn with_column_solve(self, solve: ColumnSolve) -> Self {
        Self { solve, ..self }
    }
    /// How the columns are solved with velocity-condensed step factors.
    pub fn column_solve(&self) -> ColumnSolve {
        self.solve
    }
    /// How the columns' error estimate is weighted.
    pub fn column_weighting(&self) -> ColumnWeighting {
        self.weighting
    }
    /// Whether the columns have their own error test.
    pub fn has_column_error_test(&self) -> bool {
        self.column_test
    }
    /// Steps the columns' error test has shortened since `init`.
    pub fn column_retakes(&self) -> usize {
        self.retakes
    }
    /// Ends the steps on the zero crossings of the system's kink indicators
    /// ([`OdeJacobian::jacobian_kinks`]; off by default). On the LuGre chains
    /// it takes fewer steps and retakes than the straddling default and, at
    /// the same tolerance, is more accurate (`docs/performance.md`, kink
    /// stepping); a no-op for systems without indicators.
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// use stickslip::periodic::Rodas4Variational;
    /// let r = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-8, 1e-10)?));
    /// assert!(!r.has_kink_stepping());
    /// assert!(r.with_kink_stepping().has_kink_stepping());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn with_kink_stepping(self) -> Self {
        Self {
            kink_stepping: true,
            ..self
        }
    }
    /// Whether the steps end on the zero crossings of the kink indicators.
    pub fn has_kink_stepping(&self) -> bool {
        self.kink_stepping
    }
    /// Steps shortened since `init` to end on a zero crossing of a kink
    /// indicator.
    pub fn kink_landings(&self) -> usize {
        self.landings
    }
    /// What kink stepping did since `init`: landings, crossings landed on
    /// together with another one, landings held at the sliver floor, and
    /// landings given up (the crossing straddled).
    ///
    /// ```
    /// use stickslip::integrate::{Rodas4, Tolerances};
    /// use stickslip::periodic::{KinkLandingCounts, Rodas4Variational};
    /// let r = Rodas4Variational::new(Rodas4::new(Tolerances::new(1e-8, 1e-10)?));
    /// assert_eq!(r.kink_landing_counts(), KinkLandingCounts::default());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn kink_landing_counts(&self) -> KinkLandingCounts {
        KinkLandingCounts {
            landings: self.landings,
            grouped: self.grouped,
            floored: self.floored,
            fallbacks: self.fallbacks,
        }
    }
    #[cfg(test)]
    fn without_coupling(self) -> Self {
        Self {
            coupling: false,
            ..self
        }
    }

    fn check<V: OdeSystem + ?Sized>(&self, what: &'static str, var: &V) -> Result<()> {
        if !self.ready {
            return Err(Error::NotInitialised { what });
        }
        if self.z.len() != var.dim() {
            return Err(Error::DimensionMismatch {
                what: "system dimension (the integrator was started on another system)",
                expected: self.z.len(),
                found: var.dim(),
            });
        }
        Ok(())
    }
}

impl Work {
    /// Buffers for `var`; decides block or dense storage from the system at `(t0, y0)`.
    fn new<S: OdeJacobian + ?Sized, V: Augmented<S>>(var: &V, t0: f64, y0: &[f64]) -> Result<Self> {
        let n = var.state_dim();
        let sys = var.base();
        let block = BlockTridiagonal::with_structure(sys.jacobian_structure())
            .filter(|b| b.dim() == n)
            .and_then(|mut b| sys.block_jacobian(t0, y0, &mut b).then_some(b));
        let proto = match block {
            Some(b) => Op::Block(b),
            None => {
                if n > MAX_DENSE_VARIATIONAL_DIM {
                    return Err(Error::Unsupported {
                        what: "Rodas4Variational on a system without block-tridiagonal Jacobian of this dimension",
                        reason: "dense stage Jacobians need 14 n² entries: at most periodic::MAX_DENSE_VARIATIONAL_DIM (512) states",
                    });
                }
                Op::Dense(DMatrix::zeros(n, n))
            }
        };
        let cols = var.column_count();
        Ok(Self {
            a: vec![proto.clone(); 6],
            b: vec![proto.clone(); 6],
            b_used: [false; 6],
            jt: Some(proto.clone()),
            tmp: Some(proto),
            g: std::array::from_fn(|_| vec![0.0; if var.parameter_fn().is_some() { n } else { 0 }]),
            fp0: vec![0.0; n],
            fp1: vec![0.0; n],
            kk: std::array::from_fn(|_| vec![0.0; n * CHUNK]),
            arg: vec![0.0; n * CHUNK],
            phi: vec![0.0; n * CHUNK],
            ytmp: vec![0.0; n],
            scratch: vec![0.0; n],
            cont: std::array::from_fn(|_| vec![0.0; n * cols]),
            jacobians: 0,
            sides: Vec::new(),
            mix: Vec::new(),
        })
    }

    /// Propagates the columns of `z_prev` through the last accepted step of
    /// `rodas` into `z`.
    fn propagate<S: OdeJacobian + ?Sized, V: Augmented<S>>(
        &mut self,
        rodas: &Rodas4,
        var: &V,
        coupling: bool,
        weighting: ColumnWeighting,
        z_prev: &[f64],
        z: &mut [f64],
    ) -> Result<f64> {
        let sys = var.base();
        let n = var.state_dim();
        let param_fn = var.parameter_fn();
        if param_fn.is_none() && z_prev[n..].iter().all(|&v| v == 0.0) {
            // homogeneous columns from zero stay zero (a residual evaluation
            // of the matrix-free methods): no stage Jacobians
            z[n..].fill(0.0);
            self.cont.iter_mut().for_each(|c| c.fill(0.0));
            return Ok(0.0);
        }
        let (t0, h, y0, k, delta) = rodas.last_step();
        let (jt, tmp) = match (&mut self.jt, &mut self.tmp) {
            (Some(a), Some(b)) => (a, b),
            _ => {
                return Err(Error::NotInitialised {
                    what: "Rodas4Variational step",
                })
            }
        };
        // the step's side of every kink indicator (kink stepping only, set
        // at the step's start): the stage Jacobians are one-sided limits
        // from there
        let kinked = !self.sides.is_empty();
        // stage Jacobians J(t₀ + α_s h, Y_s), Y_s = y₀ + Σ a_sj k_j
        for s in 0..6 {
            self.ytmp.copy_from_slice(y0);
            for (kj, &a) in k.iter().zip(&A[s]).take(s) {
                for (y, kv) in self.ytmp.iter_mut().zip(kj) {
                    *y += a * kv;
                }
            }
            if kinked && s > 0 {
                let ts = t0 + ALPHA[s] * h;
                onto_sides(sys, ts, &mut self.ytmp, y0, &self.sides, &mut self.mix)?;
            }
            self.a[s].eval(sys, t0 + ALPHA[s] * h, &self.ytmp)?;
            if let Some(f) = param_fn {
                f(sys, t0 + ALPHA[s] * h, &self.ytmp, &mut self.g[s]);
            }
        }
        self.jacobians += 6;
        self.b_used = [false; 6];
        if coupling {
            let (a0, _) = self.a.split_at(1);
            let j0 = &a0[0];
            let have_dt = delta.is_finite() && delta > 0.0;
            if let Some(f) = param_fn {
                f(sys, t0, y0, &mut self.fp0);
            }
            if have_dt {
                tmp.eval(sys, t0 + delta, y0)?;
                jt.set_scaled_diff(tmp, j0, 1.0 / delta);
                self.jacobians += 1;
                if let Some(f) = param_fn {
                    f(sys, t0 + delta, y0, &mut self.fp1);
                    for (gs, &gamma) in self.g.iter_mut().zip(&GAMMA_I) {
                        let c = h * gamma / delta;
                        if c != 0.0 {
                            for ((g, a), b) in gs.iter_mut().zip(&self.fp1).zip(&self.fp0) {
                                *g += c * (a - b);
                            }
                        }
                    }
                }
            }
            let scale = 1.0 + y0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for s in 0..6 {
                let kn = k[s].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let mut used = false;
                if kn > 0.0 && kn.is_finite() {
                    let mut eps = f64::EPSILON.sqrt() * scale / kn;
                    for ((y, a), kv) in self.ytmp.iter_mut().zip(y0).zip(&k[s]) {
                        *y = a + eps * kv;
                    }
                    if kinked && !on_sides(sys, t0, &self.ytmp, &self.sides) {
                        // a kink just ahead of y₀: the backward difference
                        // keeps the step's side
                        for ((y, a), kv) in self.ytmp.iter_mut().zip(y0).zip(&k[s]) {
                            *y = a - eps * kv;
                        }
                        if on_sides(sys, t0, &self.ytmp, &self.sides) {
                            eps = -eps;
                        } else {
                            for ((y, a), kv) in self.ytmp.iter_mut().zip(y0).zip(&k[s]) {
                                *y = a + eps * kv;
                            }
                        }
                    }
                    tmp.eval(sys, t0, &self.ytmp)?;
                    self.jacobians += 1;
                    self.b[s].set_scaled_diff(tmp, j0, 1.0 / eps);
                    used = true;
                    if let Some(f) = param_fn {
                        f(sys, t0, &self.ytmp, &mut self.fp1);
                        for ((g, a), b) in self.g[s].iter_mut().zip(&self.fp1).zip(&self.fp0) {
                            *g += (a - b) / eps;
                        }
                    }
                }
                if have_dt && GAMMA_I[s] != 0.0 {
                    if !used {
                        self.b[s].set_scaled_diff(jt, jt, 0.0);
                    }
                    self.b[s].add_scaled(jt, h * GAMMA_I[s]);
                    used = true;
                }
                self.b_used[s] = used;
            }
            if self.b_used[0] {
                // stage 1 multiplies φ₀ by both: one product with the sum
                self.b[0].add_scaled(&self.a[0], 1.0);
            }
        }
        // the columns, CHUNK (then 4, 2, 1) at a time, interleaved: six
        // stages each, solved together with the step's factors
        let cols = var.column_count();
        let step = ChunkStep {
            n,
            inv_h: 1.0 / h,
            tol: rodas.error_control(),
            weighting,
            param_col: param_fn.map(|_| cols - 1),
        };
        let mut err_sum = 0.0;
        let mut c0 = 0;
        while c0 < cols {
            let w = match cols - c0 {
                left if left >= CHUNK => CHUNK,
                left if left >= 4 => 4,
                left if left >= 2 => 2,
                _ => 1,
            };
            err_sum += match w {
                CHUNK => self.chunk::<CHUNK>(rodas, &step, c0, z_prev, z),
                4 => self.chunk::<4>(rodas, &step, c0, z_prev, z),
                2 => self.chunk::<2>(rodas, &step, c0, z_prev, z),
                _ => self.chunk::<1>(rodas, &step, c0, z_prev, z),
            };
            c0 += w;
        }
        if z[n..].iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite { t: t0 + h });
        }
        Ok((err_sum / (cols * n).max(1) as f64).sqrt())
    }

    /// Columns `c0..c0 + W` of `z_prev` through the step into `z` (`W`
    /// interleaved columns); returns their sum of squared weighted errors.
    fn chunk<const W: usize>(
        &mut self,
        rodas: &Rodas4,
        step: &ChunkStep,
        c0: usize,
        z_prev: &[f64],
        z: &mut [f64],
    ) -> f64 {
        let n = step.n;
        let len = n * W;
        let col = |c: usize| n + (c0 + c) * n..n + (c0 + c + 1) * n;
        let phi = &mut self.phi[..len];
        for c in 0..W {
            for (i, v) in z_prev[col(c)].iter().enumerate() {
                phi[i * W + c] = *v;
            }
        }
        let phi = &self.phi[..len];
        let param = step
            .param_col
            .filter(|p| (c0..c0 + W).contains(p))
            .map(|p| p - c0);
        for s in 0..6 {
            let (done, rest) = self.kk.split_at_mut(s);
            let ks = &mut rest[0][..len];
            let arg = &mut self.arg[..len];
            // one pass, W entries at a time: arg = φ₀ + Σ a_sj K_j,
            // K_s ← Σ (c_sj/h) K_j; then K_s += J_s arg + B_s φ₀
            let cs: [f64; 5] = std::array::from_fn(|j| C[s][j] * step.inv_h);
            for (r, ((x, kv), p)) in arg
                .chunks_exact_mut(W)
                .zip(ks.chunks_exact_mut(W))
                .zip(phi.chunks_exact(W))
                .enumerate()
            {
                let mut xa = [0.0; W];
                let mut ka = [0.0; W];
                xa.copy_from_slice(p);
                for (j, kj) in done.iter().enumerate() {
                    let kj = &kj[r * W..(r + 1) * W];
                    let (a, c) = (A[s][j], cs[j]);
                    for q in 0..W {
                        xa[q] += a * kj[q];
                        ka[q] += c * kj[q];
                    }
                }
                x.copy_from_slice(&xa);
                kv.copy_from_slice(&ka);
            }
            if s == 0 && self.b_used[0] {
                // stage 1: arg = φ₀, and b[0] holds J(t₀, y₀) + B_1
                self.b[0].mul_interleaved::<W>(phi, ks, true);
            } else {
                self.a[s].mul_interleaved::<W>(arg, ks, true);
                if self.b_used[s] {
                    self.b[s].mul_interleaved::<W>(phi, ks, true);
                }
            }
            if let Some(p) = param {
                for (kv, g) in ks.iter_mut().skip(p).step_by(W).zip(&self.g[s]) {
                    *kv += g;
                }
            }
            rodas.solve_interleaved_with_step_factors::<W>(ks, &mut self.scratch);
        }
        // φ₁ = (argument of stage 6) + K₆; dense output from K₁..K₅; K₆ is
        // the columns' error estimate (stiffly accurate method)
        let mut err_sum = 0.0;
        let (arg, k6) = (&self.arg[..len], &self.kk[5][..len]);
        for c in 0..W {
            let (out, p) = (&mut z[col(c)], &z_prev[col(c)]);
            for (i, o) in out.iter_mut().enumerate() {
                *o = arg[i * W + c] + k6[i * W + c];
            }
            let k6 = k6.iter().skip(c).step_by(W);
            let Some(tol) = step.tol else { continue };
            match step.weighting {
                ColumnWeighting::Entrywise => {
                    for ((o, k6), p) in out.iter().zip(k6).zip(p) {
                        let e = k6 / (tol.atol + tol.rtol * o.abs().max(p.abs()));
                        err_sum += e * e;
                    }
                }
                ColumnWeighting::ColumnNorm => {
                    let m = out.iter().chain(p).fold(0.0f64, |m, v| m.max(v.abs()));
                    let sc = tol.atol + tol.rtol * m;
                    err_sum += k6.map(|k| (k / sc) * (k / sc)).sum::<f64>();
                }
            }
        }
        let [c2, c3] = &mut self.cont;
        for i in 0..n {
            let (mut x2, mut x3) = ([0.0; W], [0.0; W]);
            for ((kj, &d2), &d3) in self.kk.iter().zip(&DENSE[0]).zip(&DENSE[1]) {
                let kj = &kj[i * W..(i + 1) * W];
                for q in 0..W {
                    x2[q] += d2 * kj[q];
                    x3[q] += d3 * kj[q];
                }
            }
            for c in 0..W {
                let at = (c0 + c) * n + i;
                c2[at] = x2[c];
                c3[at] = x3[c];
            }
        }
        err_sum
    }
}

impl Rodas4Variational {
    fn init_augmented<S, V>(&mut self, var: &V, t0: f64, z0: &[f64], t_stop: f64) -> Result<()>
    where
        S: OdeJacobian + ?Sized,
        V: Augmented<S>,
    {
        self.ready = false;
        let n = var.state_dim();
        if z0.len() != var.dim() {
            return Err(Error::DimensionMismatch {
                what: "initial state",
                expected: var.dim(),
                found: z0.len(),
            });
        }
        if let Some(i) = z0.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "initial state",
                value: z0[i],
                reason: "every component must be finite",
            });
        }
        Integrator::<S>::init(&mut self.rodas, var.base(), t0, &z0[..n], t_stop)?;
        self.rodas.set_interleaved_solve(match self.solve {
            ColumnSolve::Interleaved => InterleavedSolve::Condensed,
            ColumnSolve::OneAtATime => InterleavedSolve::CondensedOneByOne,
            ColumnSolve::BlockFactors => InterleavedSolve::BlockFactors,
        });
        self.work = Work::new(var, t0, &z0[..n])?;
        self.z = z0.to_vec();
        self.z_prev = z0.to_vec();
        self.retakes = 0;
        self.landings = 0;
        self.grouped = 0;
        self.floored = 0;
        self.fallbacks = 0;
        let kinks = if self.kink_stepping {
            var.base().jacobian_kinks()
        } else {
            0
        };
        if kinks > n.max(1) * MAX_KINKS_PER_STATE {
            return Err(Error::Unsupported {
                what: "Rodas4Variational kink stepping with more kink indicators than this",
                reason: "at most periodic::MAX_KINKS_PER_STATE indicators per state entry",
            });
        }
        self.kinks = vec![0.0; kinks];
        self.side_now = vec![0.0; kinks];
        self.crossings = Vec::with_capacity(kinks);
        self.work.sides = vec![0.0; kinks];
        self.work.mix = vec![0.0; if kinks > 0 { n } else { 0 }];
        self.ybuf = vec![0.0; if kinks > 0 { n } else { 0 }];
        self.read_kinks(var.base());
        self.ready = true;
        Ok(())
    }

    /// The kink indicators at the current state into `self.kinks`, and
    /// their sides into `self.side_now` (an indicator exactly on its
    /// surface keeps its side).
    fn read_kinks<S: OdeJacobian + ?Sized>(&mut self, sys: &S) {
        let (t, y) = (self.rodas.t(), self.rodas.state());
        for (k, (g, side)) in self.kinks.iter_mut().zip(&mut self.side_now).enumerate() {
            *g = sys.jacobian_kink(k, t, y);
            if *g > 0.0 {
                *side = 1.0;
            } else if *g < 0.0 {
                *side = -1.0;
            }
        }
    }

    /// After an accepted state step: where kink indicators changed side
    /// over it, the step is retaken to end just past the earliest crossing
    /// (or group of crossings), located on the step's dense output and then
    /// by Newton on the retaken step's end. Returns whether the step now
    /// ends on a crossing (shortened onto it, or ending on it already).
    ///
    /// * Crossings are those indicators whose side at the step's start
    ///   (`work.sides`) differs from their sign at its end.
    /// * A chain of crossings each within `SLIVER_FRACTION h` of the previous
    ///   one is a **group**, landed on once at its last crossing: all of them
    ///   change side together, the earlier ones having been stepped over with
    ///   the start side's Jacobian for at most the group's span.
    /// * The landing is never earlier than `SLIVER_FRACTION h` after the
    ///   step's start (no sliver steps; a crossing that close is passed by
    ///   at most that much).
    /// * Newton: `t ← t − κ(t)/κ̇` with `κ(t)` the indicator at the end of
    ///   the step retaken to `t` and `κ̇` its slope on the dense output at
    ///   the located crossing, aimed half of `LANDING_TOL h` past the root,
    ///   until the end is past it by at most `LANDING_TOL h`. An end not
    ///   past the crossing after `MAX_LANDING_ITERATIONS` falls back to the
    ///   whole step (the crossing is straddled; the columns' error test
    ///   still guards it).
    fn land_on_kink<S: OdeJacobian + ?Sized>(&mut self, sys: &S) -> Result<bool> {
        let (tp, tn) = (self.rodas.t_prev(), self.rodas.t());
        let h = tn - tp;
        let ulp = f64::EPSILON * tn.abs().max(1.0);
        let floor = (SLIVER_FRACTION * h).max(16.0 * ulp);
        self.crossings.clear();
        for k in 0..self.kinks.len() {
            let side = self.work.sides[k];
            let g1 = sys.jacobian_kink(k, tn, self.rodas.state());
            let change = side * g1;
            if side == 0.0 || change.is_nan() || change >= 0.0 {
                // no change of side (or undecided, or a non-finite value
                // left to the state)
                continue;
            }
            let g0 = self.kinks[k];
            let g0 = if side * g0 > 0.0 {
                g0
            } else {
                side * f64::MIN_POSITIVE
            };
            let (rodas, ybuf) = (&self.rodas, &mut self.ybuf);
            let tc = locate(
                |t| {
                    rodas.interpolate(t, ybuf)?;
                    Ok(sys.jacobian_kink(k, t, ybuf))
                },
                tp,
                g0,
                tn,
                g1,
            )?;
            self.crossings.push((tc, k));
        }
        if self.crossings.is_empty() {
            return Ok(false);
        }
        self.crossings.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let mut m = 1;
        while m < self.crossings.len() && self.crossings[m].0 - self.crossings[m - 1].0 <= floor {
            m += 1;
        }
        let (tc, k) = self.crossings[m - 1];
        let t_min = tp + floor;
        if tn - tc <= floor || tn - t_min <= floor {
            // the step ends on (past) the group already, or is too short to
            // be cut
            return Ok(true);
        }
        let side = self.work.sides[k];
        // the indicator's slope at the crossing, on the step's dense output
        // (central difference inside the step)
        let d = (1e-6 * h).max(64.0 * ulp);
        let (ta, tb) = ((tc - d).max(tp), (tc + d).min(tn));
        self.rodas.interpolate(ta, &mut self.ybuf)?;
        let ga = sys.jacobian_kink(k, ta, &self.ybuf);
        self.rodas.interpolate(tb, &mut self.ybuf)?;
        let gb = sys.jacobian_kink(k, tb, &self.ybuf);
        let mut slope = (gb - ga) / (tb - ta);
        let towards = slope * side;
        if towards.is_nan() || towards >= 0.0 {
            // not moving towards the far side there: the chord of the step
            slope = (sys.jacobian_kink(k, tn, self.rodas.state()) - self.kinks[k]) / h;
        }
        let tol_t = (LANDING_TOL * h).max(4.0 * ulp);
        // aimed this far past the root: half the tolerance, or the time the
        // indicator takes to move by its rounding level (taken as 4 ulps of
        // the state's largest entry); quadrupled whenever the end is still
        // not past it
        let noise = 4.0
            * f64::EPSILON
            * self
                .rodas
                .state()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut aim = (0.5 * tol_t).max(noise / slope.abs());
        if !aim.is_finite() {
            aim = 0.5 * tol_t;
        }
        let mut t_land = tc.max(t_min);
        Integrator::<S>::retake(&mut self.rodas, sys, t_land)?;
        let mut g = sys.jacobian_kink(k, t_land, self.rodas.state());
        let mut past = side * g < 0.0;
        for _ in 0..MAX_LANDING_ITERATIONS {
            // estimated root − t_land
            let shift = -g / slope;
            if past && (shift >= -(tol_t + 2.0 * aim) || t_land <= t_min) {
                break;
            }
            let mut next = t_land + shift + aim;
            if !next.is_finite() {
                break;
            }
            if !past {
                next = next.max(t_land + aim);
                aim *= 4.0;
            }
            next = next.max(t_min);
            if next >= tn - floor {
                next = tn;
            }
            t_land = next;
            Integrator::<S>::retake(&mut self.rodas, sys, t_land)?;
            g = sys.jacobian_kink(k, t_land, self.rodas.state());
            past = side * g < 0.0;
            if t_land == tn {
                break;
            }
        }
        if !past {
            // give the landing up: the whole step, straddling the crossing
            Integrator::<S>::retake(&mut self.rodas, sys, tn)?;
            self.fallbacks += 1;
            return Ok(false);
        }
        if t_land <= t_min {
            self.floored += 1;
        }
        self.grouped += m - 1;
        self.landings += 1;
        Ok(true)
    }

    fn step_augmented<S, V>(&mut self, var: &V) -> Result<()>
    where
        S: OdeJacobian + ?Sized,
        V: Augmented<S>,
    {
        self.check("step", var)?;
        // the indicators' sides at the step's start (kink stepping)
        self.work.sides.copy_from_slice(&self.side_now);
        let before = Stepper::stats(&self.rodas).accepted;
        Integrator::<S>::step(&mut self.rodas, var.base())?;
        if Stepper::stats(&self.rodas).accepted != before {
            self.z_prev.copy_from_slice(&self.z);
            let h_state = self.rodas.t() - self.rodas.t_prev();
            // end the step on the first kink crossing (kink stepping)
            let landed = !self.kinks.is_empty() && self.land_on_kink(var.base())?;
            // the columns' own error test: a step too long for them is
            // retaken shorter (at most MAX_RETAKES times)
            for tries in 0.. {
                let err = self.work.propagate(
                    &self.rodas,
                    var,
                    self.coupling,
                    self.weighting,
                    &self.z_prev,
                    &mut self.z,
                )?;
                let (tp, tn) = (self.rodas.t_prev(), self.rodas.t());
                if !self.column_test {
                    break;
                }
                if err <= 1.0 || tries == MAX_RETAKES {
                    // the next step as the columns' estimate allows (as rodas.f)
                    let fac = if err == 0.0 {
                        6.0
                    } else {
                        (0.9 * err.powf(-0.25)).clamp(0.2, 6.0)
                    };
                    let fac = if tries > 0 { fac.min(1.0) } else { fac };
                    // a step shortened onto a kink does not shrink the next one
                    let h_ref = if landed && tries == 0 {
                        h_state.max(tn - tp)
                    } else {
                        tn - tp
                    };
                    self.rodas.limit_next_step(fac * h_ref);
                    break;
                }
                let fac = (0.9 * err.powf(-0.25)).clamp(0.2, 0.9);
                Integrator::<S>::retake(&mut self.rodas, var.base(), tp + fac * (tn - tp))?;
                self.retakes += 1;
            }
        }
        let n = var.state_dim();
        self.z[..n].copy_from_slice(self.rodas.state());
        self.read_kinks(var.base());
        Ok(())
    }

    fn retake_augmented<S, V>(&mut self, var: &V, t_end: f64) -> Result<()>
    where
        S: OdeJacobian + ?Sized,
        V: Augmented<S>,
    {
        self.check("retake", var)?;
        Integrator::<S>::retake(&mut self.rodas, var.base(), t_end)?;
        // a retake shortens the step: no error test (as for the state)
        self.work.propagate(
            &self.rodas,
            var,
            self.coupling,
            self.weighting,
            &self.z_prev,
            &mut self.z,
        )?;
        let n = var.state_dim();
        self.z[..n].copy_from_slice(self.rodas.state());
        self.read_kinks(var.base());
        Ok(())
    }

    fn jump_augmented<S, V>(&mut self, var: &V, z: &[f64]) -> Result<()>
    where
        S: OdeJacobian + ?Sized,
        V: Augmented<S>,
    {
        self.check("jump", var)?;
        if z.len() != self.z.len() {
            return Err(Error::DimensionMismatch {
                what: "state after the jump",
                expected: self.z.len(),
                found: z.len(),
            });
        }
        Integrator::<S>::jump(&mut self.rodas, var.base(), &z[..var.state_dim()])?;
        self.z.copy_from_slice(z);
        self.read_kinks(var.base());
        Ok(())
    }
}

impl<'a, S: OdeJacobian + ?Sized> Integrator<Variational<'a, S>> for Rodas4Variational {
    fn init(&mut self, var: &Variational<'a, S>, t0: f64, z0: &[f64], t_stop: f64) -> Result<()> {
        self.init_augmented(var, t0, z0, t_stop)
    }
    fn step(&mut self, var: &Variational<'a, S>) -> Result<()> {
        self.step_augmented(var)
    }
    fn retake(&mut self, var: &Variational<'a, S>, t_end: f64) -> Result<()> {
        self.retake_augmented(var, t_end)
    }
    fn jump(&mut self, var: &Variational<'a, S>, z: &[f64]) -> Result<()> {
        self.jump_augmented(var, z)
    }
}

/// The one-column tangent system of the matrix-free methods
/// ([`super::shoot_krylov`], [`super::leading_multipliers`]): the direction
/// `w` goes through each RODAS4 step with the step's factorisation, exactly
/// as a column of [`Variational`] (the stage Jacobians and coupling terms
/// `B_s`, order 4, the columns' error test). The tangent's
/// [`super::TangentProduct`] is not used: the stages multiply by the
/// analytic Jacobian. A residual evaluation (`w = 0`) costs a plain RODAS4
/// integration (no stage Jacobians).
impl<'a, S: OdeJacobian + ?Sized> Integrator<super::Tangent<'a, S>> for Rodas4Variational {
    fn init(
        &mut self,
        tan: &super::Tangent<'a, S>,
        t0: f64,
        z0: &[f64],
        t_stop: f64,
    ) -> Result<()> {
        self.init_augmented(tan, t0, z0, t_stop)
    }
    fn step(&mut self, tan: &super::Tangent<'a, S>) -> Result<()> {
        self.step_augmented(tan)
    }
    fn retake(&mut self, tan: &super::Tangent<'a, S>, t_end: f64) -> Result<()> {
        self.retake_augmented(tan, t_end)
    }
    fn jump(&mut self, tan: &super::Tangent<'a, S>, z: &[f64]) -> Result<()> {
        self.jump_augmented(tan, z)
    }
}

impl Stepper for Rodas4Variational {
    fn t(&self) -> f64 {
        self.rodas.t()
    }
    fn t_prev(&self) -> f64 {
        self.rodas.t_prev()
    }
    fn t_stop(&self) -> f64 {
        self.rodas.t_stop()
    }
    fn state(&self) -> &[f64] {
        &self.z
    }
    fn interpolate(&self, t: f64, out: &mut [f64]) -> Result<()> {
        if !self.ready {
            return Err(Error::NotInitialised {
                what: "dense output",
            });
        }
        let (tp, tn) = (self.rodas.t_prev(), self.rodas.t());
        check_dense(t, tp, tn, out.len(), self.z.len())?;
        let n = self.rodas.state().len();
        self.rodas.interpolate(t, &mut out[..n])?;
        let h = tn - tp;
        if h == 0.0 {
            out[n..].copy_from_slice(&self.z[n..]);
            return Ok(());
        }
        // rodas.f CONTRO on the columns, as for the state
        let s = (t - tp) / h;
        let s1 = 1.0 - s;
        let [c2, c3] = &self.work.cont;
        for (i, o) in out[n..].iter_mut().enumerate() {
            *o = s1 * self.z_prev[n + i] + s * (self.z[n + i] + s1 * (c2[i] + s * c3[i]));
        }
        Ok(())
    }
    fn stats(&self) -> Stats {
        let mut s = self.rodas.stats();
        s.jacobian_evals += self.work.jacobians;
        s
    }
    fn set_stop_time(&mut self, t_stop: f64) -> Result<()> {
        self.rodas.set_stop_time(t_stop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{Dopri5, Tolerances};
    use crate::periodic::monodromy;
    use std::f64::consts::PI;

    /// Duffing `q̈ + 0.05 q̇ + q + 0.1 q³ = 0.18 cos Ωt` at Ω = 1.2.
    struct Duffing;
    const W: f64 = 1.2;
    impl OdeSystem for Duffing {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
            dy[0] = y[1];
            dy[1] = 0.18 * (W * t).cos() - 0.05 * y[1] - y[0] - 0.1 * y[0].powi(3);
        }
    }
    impl OdeJacobian for Duffing {
        fn jacobian(&self, _t: f64, y: &[f64], j: &mut DMatrix<f64>) {
            j.copy_from_slice(&[0.0, -1.0 - 0.3 * y[0] * y[0], 1.0, -0.05]);
        }
    }

    /// Observed orders `log₂(e(h)/e(h/2))` of the monodromy error with fixed steps.
    fn orders(coupling: bool) -> Vec<f64> {
        let t = 2.0 * PI / W;
        let y0 = [1.5, -0.7];
        let tol = Tolerances::new(1e-13, 1e-15).unwrap();
        let exact = monodromy(&Duffing, &mut Dopri5::new(tol), 0.0, &y0, t).unwrap();
        let errors: Vec<f64> = [16.0, 32.0, 64.0, 128.0]
            .iter()
            .map(|m| {
                let mut r = Rodas4Variational::new(Rodas4::fixed_step(t / m).unwrap());
                if !coupling {
                    r = r.without_coupling();
                }
                let fd = monodromy(&Duffing, &mut r, 0.0, &y0, t).unwrap();
                (&fd.monodromy - &exact.monodromy).norm()
            })
            .collect();
        errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect()
    }

    /// With the coupling and time-derivative terms `B_s` the columns have the
    /// method's order 4; without them the order drops to 1.
    #[test]
    fn coupling_terms_keep_order_four() {
        let with = orders(true);
        let without = orders(false);
        eprintln!("observed orders with B_s {with:?}, without {without:?}");
        assert!(with.iter().all(|&p| p > 3.5), "{with:?}");
        assert!(without.iter().all(|&p| p < 1.5), "{without:?}");
    }
}

//! `O(N)` factorisation of shifted block-(cyclic-)tridiagonal matrices
//! `M = σ I − A`, the iteration matrices of implicit integrators on chains.
//!
//! Block Gaussian elimination (block Thomas algorithm; Golub & Van Loan,
//! *Matrix Computations*, 4th ed., sec. 4.5.1) with partial pivoting inside
//! each diagonal block. A cyclic matrix is treated as a bordered one: the last
//! block row and column are the border, the first `n − 1` block rows are
//! eliminated with the border column carried along (fill-in `R_i`) and the
//! border row updated (fill-in `G_i`); the remaining Schur complement `S` of
//! the corner block is factored last. Cost: about `15 b³` flops per block row
//! for the factorisation and `10 b²` per block row for a solve (cyclic; about
//! half without the border), against `(2/3)(nb)³` and `2 (nb)²` for dense LU.
//!
//! Pivoting is confined to the diagonal blocks, so the elimination is stable
//! for block-diagonally dominant matrices (the iteration matrices of small
//! and moderate steps) but not in general; [`BlockTridiagonalLu::factor_shifted`]
//! therefore watches the growth of the Schur complements and reports a failure
//! when they outgrow the matrix by more than [`GROWTH_LIMIT`], so that the
//! caller can fall back to a dense factorisation.

// The small-block kernels index rows and columns like the textbook formulas;
// iterator chains would obscure them and do not make them faster.
#![allow(clippy::needless_range_loop)]

use super::condensed::Condensed;
use crate::error::{Error, Result};
use crate::system::{check_block_rows, BlockTridiagonal, ChainJacobian, JacobianStructure};

/// Largest admissible growth `max |Schur complement| / max |M|` of the block
/// elimination before it is declared unreliable.
pub const GROWTH_LIMIT: f64 = 1e8;

type Blk<const B: usize> = [[f64; B]; B];

/// LU factors of the shifted block-(cyclic-)tridiagonal matrix `σ I − A`.
///
/// Buffers are allocated in [`Self::new`]; [`Self::factor_shifted`] and
/// [`Self::solve`] do not allocate. Block sizes 1 to [`MAX_BLOCK`](crate::system::MAX_BLOCK) = 8 are
/// supported (a chain has 2 or 3 states per body; a chain of cells, e.g. a
/// blade and a contact node with a LuGre bristle, 5).
///
/// ```
/// use stickslip::integrate::BlockTridiagonalLu;
/// use stickslip::system::BlockTridiagonal;
/// // A = tridiag(1, −4, 1) with cyclic corners, 5 × 5 (block size 1)
/// let mut a = BlockTridiagonal::new(1, 5, true)?;
/// for i in 0..5 {
///     *a.entry_mut(i, i).expect("diagonal") = -4.0;
///     *a.entry_mut(i, (i + 1) % 5).expect("upper") = 1.0;
///     *a.entry_mut(i, (i + 4) % 5).expect("lower") = 1.0;
/// }
/// let mut lu = BlockTridiagonalLu::new(a.structure())?;
/// lu.factor_shifted(0.0, &a)?; // factors −A = tridiag(−1, 4, −1)
/// let mut x = vec![2.0; 5]; // −A · 1 = 2
/// lu.solve(&mut x)?;
/// assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-14));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct BlockTridiagonalLu {
    inner: Inner,
    /// The velocity condensation of chain matrices (block sizes 2 and 3).
    condensed: Option<Condensed>,
    /// Whether [`Self::factor_shifted`] may use `condensed`.
    condense: bool,
    /// Whether the last successful factorisation is the condensed one.
    condensed_active: bool,
    /// How [`Self::solve_interleaved`] solves with condensed factors.
    interleaved: InterleavedSolve,
    /// Whether `inner` holds block factors of the same matrix as well as
    /// the condensed ones (`InterleavedSolve::BlockFactors`).
    block_too: bool,
}

/// How [`BlockTridiagonalLu::solve_interleaved`] treats right-hand sides
/// when the last factorisation is the velocity-condensed one (the variational
/// columns of `periodic::Rodas4Variational`; the single solves of the state
/// always use the condensed factors).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum InterleavedSolve {
    /// All `W` right-hand sides through the condensed factors at once.
    #[default]
    Condensed,
    /// One right-hand side at a time through the condensed factors.
    CondensedOneByOne,
    /// Through block factors of the same matrix, factored as well.
    BlockFactors,
}

#[derive(Debug, Clone)]
enum Inner {
    B1(Core<1>),
    B2(Core<2>),
    B3(Core<3>),
    B4(Core<4>),
    B5(Core<5>),
    B6(Core<6>),
    B7(Core<7>),
    B8(Core<8>),
}

macro_rules! dispatch {
    ($self:expr, $c:ident => $e:expr) => {
        match $self {
            Inner::B1($c) => $e,
            Inner::B2($c) => $e,
            Inner::B3($c) => $e,
            Inner::B4($c) => $e,
            Inner::B5($c) => $e,
            Inner::B6($c) => $e,
            Inner::B7($c) => $e,
            Inner::B8($c) => $e,
        }
    };
}

impl BlockTridiagonalLu {
    /// Buffers for matrices of structure `structure`
    /// ([`JacobianStructure::BlockTridiagonal`], block size 1 to [`MAX_BLOCK`](crate::system::MAX_BLOCK)).
    pub fn new(structure: JacobianStructure) -> Result<Self> {
        let JacobianStructure::BlockTridiagonal {
            block,
            blocks,
            cyclic,
        } = structure
        else {
            return Err(Error::Unsupported {
                what: "a block LU of a dense matrix",
                reason: "use a dense factorisation",
            });
        };
        check_block_rows(blocks, cyclic)?;
        let inner = match block {
            1 => Inner::B1(Core::new(blocks, cyclic)),
            2 => Inner::B2(Core::new(blocks, cyclic)),
            3 => Inner::B3(Core::new(blocks, cyclic)),
            4 => Inner::B4(Core::new(blocks, cyclic)),
            5 => Inner::B5(Core::new(blocks, cyclic)),
            6 => Inner::B6(Core::new(blocks, cyclic)),
            7 => Inner::B7(Core::new(blocks, cyclic)),
            8 => Inner::B8(Core::new(blocks, cyclic)),
            _ => {
                return Err(Error::Unsupported {
                    what: "block size above MAX_BLOCK in the block-tridiagonal LU",
                    reason: "only blocks of 1 to 8 states (cells of a chain) are implemented",
                })
            }
        };
        Ok(Self {
            inner,
            condensed: Condensed::new(block, blocks, cyclic),
            condense: true,
            condensed_active: false,
            interleaved: InterleavedSolve::default(),
            block_too: false,
        })
    }

    /// Resizes the factors to `blocks` block rows of the same block size and
    /// topology, reusing the buffers (no allocation when `blocks` is at most
    /// the largest size they have held: the multirate step's windows).
    pub(crate) fn set_blocks(&mut self, blocks: usize) -> Result<()> {
        let cyclic = dispatch!(&self.inner, c => c.cyclic);
        check_block_rows(blocks, cyclic)?;
        self.condensed_active = false;
        self.block_too = false;
        dispatch!(&mut self.inner, c => c.set_blocks(blocks));
        if let Some(c) = self.condensed.as_mut() {
            c.set_blocks(blocks);
        }
        Ok(())
    }

    /// Allows (`true`, the default) or forbids the velocity condensation of
    /// chain matrices in [`Self::factor_shifted`] (for comparisons: the
    /// block elimination then factors every matrix).
    ///
    /// A matrix of block size 2 or 3 whose entries have the sparsity of a
    /// chain's iteration matrix (kinematic row `ẋ_i = v_i`; internal state
    /// `z_i` of the contact between bodies `i` and `i + 1` driven by `v_i`,
    /// `v_{i+1}` and `z_i`; no coupling of `v_i` to `z_{i+1}`) is factored by
    /// eliminating the displacements and internal states exactly and solving
    /// the remaining scalar (cyclic) tridiagonal system for the velocities:
    /// about a tenth of the block elimination's work. Any other matrix, or a
    /// condensation whose pivots are zero or grow beyond [`GROWTH_LIMIT`],
    /// falls back to the block elimination.
    ///
    /// ```
    /// use stickslip::integrate::BlockTridiagonalLu;
    /// use stickslip::system::BlockTridiagonal;
    /// // two bodies per block row (x, v): ẋ_i = v_i, v̇_i = −x_i − (2 v_i − v_{i−1} − v_{i+1})
    /// let mut a = BlockTridiagonal::new(2, 4, true)?;
    /// for i in 0..4 {
    ///     *a.entry_mut(2 * i, 2 * i + 1).expect("x row") = 1.0;
    ///     *a.entry_mut(2 * i + 1, 2 * i).expect("v row") = -1.0;
    ///     *a.entry_mut(2 * i + 1, 2 * i + 1).expect("v row") = -2.0;
    ///     *a.entry_mut(2 * i + 1, 2 * ((i + 1) % 4) + 1).expect("upper") = 1.0;
    ///     *a.entry_mut(2 * i + 1, 2 * ((i + 3) % 4) + 1).expect("lower") = 1.0;
    /// }
    /// let mut lu = BlockTridiagonalLu::new(a.structure())?;
    /// lu.factor_shifted(1.0, &a)?;
    /// assert!(lu.is_condensed());
    /// // (I − A)·(1, 0, 1, 0, …) = (1, 1, 1, 1, …)
    /// let mut x = vec![1.0; 8];
    /// lu.solve(&mut x)?;
    /// assert!(x.chunks(2).all(|p| (p[0] - 1.0).abs() < 1e-15 && p[1].abs() < 1e-15));
    /// lu.set_condensation(false);
    /// lu.factor_shifted(1.0, &a)?;
    /// assert!(!lu.is_condensed());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn set_condensation(&mut self, allow: bool) {
        self.condense = allow;
    }

    /// Chooses how [`Self::solve_interleaved`] solves with condensed factors
    /// (for comparisons; [`InterleavedSolve::BlockFactors`] makes every
    /// [`Self::factor_shifted`] of a condensed matrix factor the block
    /// elimination too).
    pub(crate) fn set_interleaved_solve(&mut self, how: InterleavedSolve) {
        self.interleaved = how;
    }

    /// Whether the last successful [`Self::factor_shifted`] used the velocity
    /// condensation (see [`Self::set_condensation`]).
    pub fn is_condensed(&self) -> bool {
        self.condensed_active
    }

    /// The structure these factors are for.
    pub fn structure(&self) -> JacobianStructure {
        let (block, blocks, cyclic) = dispatch!(&self.inner, c => (c.block(), c.n, c.cyclic));
        JacobianStructure::BlockTridiagonal {
            block,
            blocks,
            cyclic,
        }
    }

    /// Factors `σ I − A` (`σ = shift`).
    ///
    /// Fails with [`Error::DimensionMismatch`] if `a` has another structure,
    /// and with [`Error::SingularMatrix`] (time and step `NaN`) if an entry is
    /// not finite, a pivot is zero or the Schur complements grow by more than
    /// [`GROWTH_LIMIT`]; the factors are then unusable until the next
    /// successful call.
    pub fn factor_shifted(&mut self, shift: f64, a: &BlockTridiagonal) -> Result<()> {
        if a.structure() != self.structure() {
            return Err(Error::DimensionMismatch {
                what: "block-tridiagonal matrix (block size × blocks)",
                expected: self.structure().dim().unwrap_or(0),
                found: a.dim(),
            });
        }
        self.condensed_active = false;
        self.block_too = false;
        if self.condense {
            if let Some(c) = self.condensed.as_mut() {
                if c.factor(shift, a) {
                    self.condensed_active = true;
                    if self.interleaved == InterleavedSolve::BlockFactors {
                        // a failed block elimination leaves the condensed
                        // factors for every solve
                        self.block_too = dispatch!(&mut self.inner, c => c.factor(shift, a));
                    }
                    return Ok(());
                }
            }
        }
        let ok = dispatch!(&mut self.inner, c => c.factor(shift, a));
        if ok {
            Ok(())
        } else {
            Err(Error::SingularMatrix {
                t: f64::NAN,
                h: f64::NAN,
            })
        }
    }

    /// Factors `σ I − J` (`σ = shift`) by the velocity condensation straight
    /// from the chain form `J` ([`ChainJacobian`]: no block store, no pattern
    /// check). Bit-identical to [`Self::factor_shifted`] of the block store
    /// that [`ChainJacobian::write_blocks`] writes, whenever that one
    /// condenses.
    ///
    /// Fails (factors unusable until the next successful call) with
    /// [`Error::DimensionMismatch`] if `J` has another structure,
    /// [`Error::Unsupported`] if the condensation is forbidden
    /// ([`Self::set_condensation`]), and [`Error::SingularMatrix`] if a pivot
    /// is zero or not finite or the pivots grow beyond [`GROWTH_LIMIT`]; the
    /// block elimination of [`Self::factor_shifted`] on
    /// [`ChainJacobian::write_blocks`] may then still succeed.
    ///
    /// ```
    /// use stickslip::integrate::BlockTridiagonalLu;
    /// use stickslip::system::ChainJacobian;
    /// // ẋ_i = v_i, v̇_i = −x_i − (2 v_i − v_{i−1} − v_{i+1}), 4 bodies, cyclic
    /// let mut j = ChainJacobian::new(2, 4, true)?;
    /// for r in j.rows_mut() {
    ///     (r.x_v, r.v_x, r.v_v, r.v_vn, r.v_vp) = (1.0, -1.0, -2.0, 1.0, 1.0);
    /// }
    /// let mut lu = BlockTridiagonalLu::new(j.structure())?;
    /// lu.factor_chain_shifted(1.0, &j)?;
    /// // (I − J)·(1, 0, 1, 0, …) = (1, 1, 1, 1, …)
    /// let mut x = vec![1.0; 8];
    /// lu.solve(&mut x)?;
    /// assert!(x.chunks(2).all(|p| (p[0] - 1.0).abs() < 1e-15 && p[1].abs() < 1e-15));
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn factor_chain_shifted(&mut self, shift: f64, a: &ChainJacobian) -> Result<()> {
        self.condensed_active = false;
        if a.structure() != self.structure() {
            return Err(Error::DimensionMismatch {
                what: "chain Jacobian (states × bodies)",
                expected: self.structure().dim().unwrap_or(0),
                found: a.structure().dim().unwrap_or(0),
            });
        }
        let allow = self.condense;
        let Some(c) = self.condensed.as_mut().filter(|_| allow) else {
            return Err(Error::Unsupported {
                what: "the chain-form factorisation with the condensation forbidden",
                reason: "factor the block store with factor_shifted",
            });
        };
        if c.factor_chain(shift, a) {
            self.condensed_active = true;
            Ok(())
        } else {
            Err(Error::SingularMatrix {
                t: f64::NAN,
                h: f64::NAN,
            })
        }
    }

    /// Solves `(σ I − A) x = b` in place with the last factors (`rhs` holds `b`
    /// on entry, `x` on return).
    pub fn solve(&self, rhs: &mut [f64]) -> Result<()> {
        let dim = self.structure().dim().unwrap_or(0);
        if rhs.len() != dim {
            return Err(Error::DimensionMismatch {
                what: "right-hand side of the block LU",
                expected: dim,
                found: rhs.len(),
            });
        }
        self.solve_in_place(rhs);
        Ok(())
    }

    /// [`Self::solve`] without the length check (`rhs.len()` is the dimension).
    #[inline]
    pub(crate) fn solve_in_place(&self, rhs: &mut [f64]) {
        match (&self.condensed, self.condensed_active) {
            (Some(c), true) => c.solve(rhs),
            _ => dispatch!(&self.inner, c => c.solve(rhs)),
        }
    }

    /// Solves for `W` right-hand sides stored **interleaved**: entry `r` of
    /// right-hand side `c` at `x[r W + c]` (`x.len()` is `W` times the
    /// dimension). The inner loops run over the `W` right-hand sides with the
    /// same coefficient, so they vectorise; each result is bit-identical to
    /// [`Self::solve_in_place`] of that right-hand side (same operations in
    /// the same order). When the last factorisation is the velocity-condensed
    /// one, the right-hand sides go through the condensed factors, interleaved
    /// as well (default), or one at a time through `scratch` (length the
    /// dimension), or through block factors kept as well
    /// ([`Self::set_interleaved_solve`]; then not bit-identical to
    /// [`Self::solve_in_place`], which uses the condensed factors).
    pub(crate) fn solve_interleaved<const W: usize>(&self, x: &mut [f64], scratch: &mut [f64]) {
        if let (Some(c), true) = (&self.condensed, self.condensed_active) {
            match self.interleaved {
                InterleavedSolve::Condensed => {
                    c.solve_interleaved::<W>(x);
                    return;
                }
                InterleavedSolve::BlockFactors if self.block_too => {
                    dispatch!(&self.inner, c => c.solve_interleaved::<W>(x));
                    return;
                }
                _ => {}
            }
            for k in 0..W {
                for (r, s) in scratch.iter_mut().enumerate() {
                    *s = x[r * W + k];
                }
                c.solve(scratch);
                for (r, s) in scratch.iter().enumerate() {
                    x[r * W + k] = *s;
                }
            }
            return;
        }
        dispatch!(&self.inner, c => c.solve_interleaved::<W>(x))
    }
}

/// The factorisation for block size `B`, stored for fast solves: the pivot
/// blocks are kept as explicit inverses (computed from their pivoted LU), so
/// a solve is a chain of small matrix–vector products whose critical path is
/// one product per block row.
#[derive(Debug, Clone)]
struct Core<const B: usize> {
    n: usize,
    cyclic: bool,
    /// `P_i⁻¹` of the pivot blocks (Schur complements of the diagonal
    /// blocks), `i < m` (`m = n − 1` if cyclic, else `n`).
    pinv: Vec<Blk<B>>,
    /// `Q_i = P_i⁻¹ M_{i,i−1}` (`Q_0` unused).
    q: Vec<Blk<B>>,
    /// `W_i = P_i⁻¹ M_{i,i+1}`, `i < m − 1` (`W_{m−1}` unused).
    w: Vec<Blk<B>>,
    /// Cyclic: `V_i = P_i⁻¹ R_i` (the border column after elimination), `i < m`.
    v: Vec<Blk<B>>,
    /// Cyclic: border-row blocks `G_i` after elimination, `i < m`.
    g: Vec<Blk<B>>,
    /// Cyclic: inverse of the border Schur complement.
    sinv: Blk<B>,
}

#[inline]
fn block_of<const B: usize>(src: &[f64], shift: f64) -> Blk<B> {
    let mut m = [[0.0; B]; B];
    for r in 0..B {
        for c in 0..B {
            m[r][c] = -src[r * B + c];
        }
        m[r][r] += shift;
    }
    m
}

#[inline]
fn amax<const B: usize>(m: &Blk<B>) -> f64 {
    let mut x = 0.0f64;
    for row in m {
        for v in row {
            x = x.max(v.abs());
        }
    }
    x
}

/// Inverse of one block by LU with partial pivoting; `None` if singular or
/// not finite.
#[inline]
fn invert<const B: usize>(mut a: Blk<B>) -> Option<Blk<B>> {
    let mut piv = [0usize; B];
    for k in 0..B {
        let mut p = k;
        for i in k + 1..B {
            if a[i][k].abs() > a[p][k].abs() {
                p = i;
            }
        }
        piv[k] = p;
        let pivot = a[p][k];
        if pivot == 0.0 || !pivot.is_finite() {
            return None;
        }
        if p != k {
            a.swap(p, k);
        }
        let inv = 1.0 / pivot;
        for i in k + 1..B {
            let lik = a[i][k] * inv;
            a[i][k] = lik;
            for j in k + 1..B {
                a[i][j] -= lik * a[k][j];
            }
        }
    }
    // X = A⁻¹: solve A X = I column by column (P A = L U)
    let mut x = [[0.0; B]; B];
    for (r, row) in x.iter_mut().enumerate() {
        row[r] = 1.0;
    }
    for k in 0..B {
        x.swap(k, piv[k]);
    }
    for i in 1..B {
        for j in 0..i {
            let f = a[i][j];
            for c in 0..B {
                x[i][c] -= f * x[j][c];
            }
        }
    }
    for i in (0..B).rev() {
        for j in i + 1..B {
            let f = a[i][j];
            for c in 0..B {
                x[i][c] -= f * x[j][c];
            }
        }
        let inv = 1.0 / a[i][i];
        for c in 0..B {
            x[i][c] *= inv;
        }
    }
    let finite = x.iter().flatten().all(|v| v.is_finite());
    finite.then_some(x)
}

/// `A B`.
#[inline]
fn mul<const B: usize>(a: &Blk<B>, b: &Blk<B>) -> Blk<B> {
    let mut c = [[0.0; B]; B];
    for i in 0..B {
        for k in 0..B {
            let f = a[i][k];
            for j in 0..B {
                c[i][j] += f * b[k][j];
            }
        }
    }
    c
}

/// `C ← C − A B`.
#[inline]
fn mul_sub<const B: usize>(c: &mut Blk<B>, a: &Blk<B>, b: &Blk<B>) {
    for i in 0..B {
        for k in 0..B {
            let f = a[i][k];
            for j in 0..B {
                c[i][j] -= f * b[k][j];
            }
        }
    }
}

/// `A x`.
#[inline]
fn mul_vec<const B: usize>(a: &Blk<B>, x: &[f64; B]) -> [f64; B] {
    let mut y = [0.0; B];
    for i in 0..B {
        let mut s = 0.0;
        for j in 0..B {
            s += a[i][j] * x[j];
        }
        y[i] = s;
    }
    y
}

/// `y ← y − A x`.
#[inline]
fn mul_vec_sub<const B: usize>(y: &mut [f64; B], a: &Blk<B>, x: &[f64; B]) {
    for i in 0..B {
        let mut s = 0.0;
        for j in 0..B {
            s += a[i][j] * x[j];
        }
        y[i] -= s;
    }
}

#[inline]
fn load<const B: usize>(x: &[f64]) -> [f64; B] {
    let mut a = [0.0; B];
    a.copy_from_slice(x);
    a
}

/// Block row `i` of `W` interleaved right-hand sides (`B` rows of `W`).
#[inline]
fn load_rows<const B: usize, const W: usize>(x: &[f64], i: usize) -> [[f64; W]; B] {
    let mut a = [[0.0; W]; B];
    for (r, row) in a.iter_mut().enumerate() {
        let at = (i * B + r) * W;
        row.copy_from_slice(&x[at..at + W]);
    }
    a
}

#[inline]
fn store_rows<const B: usize, const W: usize>(x: &mut [f64], i: usize, a: &[[f64; W]; B]) {
    for (r, row) in a.iter().enumerate() {
        let at = (i * B + r) * W;
        x[at..at + W].copy_from_slice(row);
    }
}

/// `A X` for `W` interleaved columns, summed as [`mul_vec`] sums.
#[inline]
fn mul_rows<const B: usize, const W: usize>(a: &Blk<B>, x: &[[f64; W]; B]) -> [[f64; W]; B] {
    let mut y = [[0.0; W]; B];
    for i in 0..B {
        for j in 0..B {
            let f = a[i][j];
            for c in 0..W {
                y[i][c] += f * x[j][c];
            }
        }
    }
    y
}

/// `Y ← Y − A X` for `W` interleaved columns, as [`mul_vec_sub`] (the
/// product summed first, then subtracted).
#[inline]
fn mul_rows_sub<const B: usize, const W: usize>(
    y: &mut [[f64; W]; B],
    a: &Blk<B>,
    x: &[[f64; W]; B],
) {
    let s = mul_rows(a, x);
    for i in 0..B {
        for c in 0..W {
            y[i][c] -= s[i][c];
        }
    }
}

impl<const B: usize> Core<B> {
    fn new(n: usize, cyclic: bool) -> Self {
        let m = if cyclic { n - 1 } else { n };
        let z = [[0.0; B]; B];
        Self {
            n,
            cyclic,
            pinv: vec![z; m],
            q: vec![z; m],
            w: vec![z; m],
            v: if cyclic { vec![z; m] } else { Vec::new() },
            g: if cyclic { vec![z; m] } else { Vec::new() },
            sinv: z,
        }
    }

    fn block(&self) -> usize {
        B
    }

    /// Resizes the buffers to `n` block rows (within their capacity: no
    /// allocation when `n` is at most the size they were created with).
    fn set_blocks(&mut self, n: usize) {
        let m = if self.cyclic { n - 1 } else { n };
        let z = [[0.0; B]; B];
        self.n = n;
        for v in [&mut self.pinv, &mut self.q, &mut self.w] {
            v.resize(m, z);
        }
        if self.cyclic {
            self.v.resize(m, z);
            self.g.resize(m, z);
        }
    }

    /// Factors `shift·I − A`; `false` on a zero pivot, non-finite entries or
    /// excessive growth.
    fn factor(&mut self, shift: f64, a: &BlockTridiagonal) -> bool {
        let n = self.n;
        let m = self.pinv.len();
        let zero = [[0.0; B]; B];
        // scale of M and size of the Schur complements, for the growth test
        let mut scale = 0.0f64;
        let mut growth = 0.0f64;
        let mut d = block_of::<B>(a.diagonal_block(0), shift);
        scale = scale.max(amax(&d));
        // border: R (column n−1 of the current row), G (row n−1), S (corner)
        let (mut r, mut g, mut s) = (zero, zero, zero);
        if self.cyclic {
            r = block_of::<B>(a.lower_block(0), 0.0);
            g = block_of::<B>(a.upper_block(n - 1), 0.0);
            s = block_of::<B>(a.diagonal_block(n - 1), shift);
            scale = scale.max(amax(&r)).max(amax(&g)).max(amax(&s));
        }
        let mut l = zero; // M_{i,i−1} of the current row
        for i in 0..m {
            growth = growth.max(amax(&d));
            let Some(pinv) = invert(d) else {
                return false;
            };
            self.pinv[i] = pinv;
            if i > 0 {
                self.q[i] = mul(&pinv, &l);
            }
            if self.cyclic {
                let vi = mul(&pinv, &r);
                mul_sub(&mut s, &g, &vi);
                self.v[i] = vi;
                self.g[i] = g;
            }
            if i + 1 < m {
                let ui = block_of::<B>(a.upper_block(i), 0.0);
                scale = scale.max(amax(&ui));
                let wi = mul(&pinv, &ui);
                let ln = block_of::<B>(a.lower_block(i + 1), 0.0);
                scale = scale.max(amax(&ln));
                let mut dn = block_of::<B>(a.diagonal_block(i + 1), shift);
                scale = scale.max(amax(&dn));
                mul_sub(&mut dn, &ln, &wi);
                if self.cyclic {
                    // R_{i+1} = M_{i+1,n−1} − l_{i+1} V_i, G_{i+1} = M_{n−1,i+1} − G_i W_i
                    // (those blocks of M are in the structure only for the
                    // last eliminated row)
                    let last = i + 2 == m;
                    let mut rn = if last {
                        block_of::<B>(a.upper_block(i + 1), 0.0)
                    } else {
                        zero
                    };
                    mul_sub(&mut rn, &ln, &self.v[i]);
                    let mut gn = if last {
                        block_of::<B>(a.lower_block(n - 1), 0.0)
                    } else {
                        zero
                    };
                    mul_sub(&mut gn, &g, &wi);
                    scale = scale.max(amax(&rn)).max(amax(&gn));
                    r = rn;
                    g = gn;
                }
                self.w[i] = wi;
                l = ln;
                d = dn;
            }
        }
        if self.cyclic {
            growth = growth.max(amax(&s));
            let Some(sinv) = invert(s) else {
                return false;
            };
            self.sinv = sinv;
        }
        scale.is_finite() && growth.is_finite() && growth <= GROWTH_LIMIT * scale
    }

    /// [`Self::solve`] of `W` right-hand sides stored interleaved
    /// (`x[r W + c]`), with the same operations in the same order per
    /// right-hand side.
    fn solve_interleaved<const W: usize>(&self, x: &mut [f64]) {
        let m = self.pinv.len();
        let mut xb = [[0.0; W]; B];
        if self.cyclic {
            xb = load_rows::<B, W>(x, m);
        }
        let mut prev = [[0.0; W]; B];
        for i in 0..m {
            let mut y = mul_rows(&self.pinv[i], &load_rows::<B, W>(x, i));
            if i > 0 {
                mul_rows_sub(&mut y, &self.q[i], &prev);
            }
            store_rows(x, i, &y);
            prev = y;
        }
        if self.cyclic {
            for i in 0..m {
                mul_rows_sub(&mut xb, &self.g[i], &load_rows::<B, W>(x, i));
            }
            xb = mul_rows(&self.sinv, &xb);
            store_rows(x, m, &xb);
        }
        let mut next = [[0.0; W]; B];
        for i in (0..m).rev() {
            let mut xi = load_rows::<B, W>(x, i);
            if i + 1 < m {
                mul_rows_sub(&mut xi, &self.w[i], &next);
            }
            if self.cyclic {
                mul_rows_sub(&mut xi, &self.v[i], &xb);
            }
            store_rows(x, i, &xi);
            next = xi;
        }
    }

    fn solve(&self, x: &mut [f64]) {
        let m = self.pinv.len();
        let (body, border) = x.split_at_mut(m * B);
        let mut xb = [0.0; B];
        if self.cyclic {
            xb = load(border);
        }
        // forward: y_i = P_i⁻¹ b_i − Q_i y_{i−1}; border b_n −= G_i y_i
        let mut prev = [0.0; B];
        for (i, (chunk, (pinv, q))) in body
            .chunks_exact_mut(B)
            .zip(self.pinv.iter().zip(&self.q))
            .enumerate()
        {
            let mut y = mul_vec(pinv, &load(chunk));
            if i > 0 {
                mul_vec_sub(&mut y, q, &prev);
            }
            chunk.copy_from_slice(&y);
            prev = y;
        }
        if self.cyclic {
            for (chunk, g) in body.chunks_exact(B).zip(&self.g) {
                mul_vec_sub(&mut xb, g, &load(chunk));
            }
            xb = mul_vec(&self.sinv, &xb);
            border.copy_from_slice(&xb);
        }
        // backward: x_i = y_i − W_i x_{i+1} − V_i x_n
        let mut next = [0.0; B];
        for (i, (chunk, w)) in body.chunks_exact_mut(B).zip(&self.w).enumerate().rev() {
            let mut xi = load(chunk);
            if i + 1 < m {
                mul_vec_sub(&mut xi, w, &next);
            }
            if self.cyclic {
                mul_vec_sub(&mut xi, &self.v[i], &xb);
            }
            chunk.copy_from_slice(&xi);
            next = xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::linalg::DenseLu;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn random(b: usize, n: usize, cyclic: bool, seed: u64) -> BlockTridiagonal {
        let mut s = seed;
        let mut a = BlockTridiagonal::new(b, n, cyclic).expect("size");
        let d = a.dim();
        for r in 0..d {
            for c in 0..d {
                if let Some(e) = a.entry_mut(r, c) {
                    *e = lcg(&mut s);
                }
            }
        }
        a
    }

    /// Factors resized from a larger matrix (`set_blocks`, the multirate
    /// step's windows) solve a smaller one bit for bit as fresh factors do,
    /// through the block elimination and through the condensation of a
    /// chain-pattern matrix.
    #[test]
    fn resized_factors_equal_fresh_ones() {
        for (b, condense) in [(3, false), (2, false), (3, true)] {
            let mut big_lu =
                BlockTridiagonalLu::new(random(b, 12, false, 3).structure()).expect("structure");
            big_lu.set_condensation(condense);
            for (n, seed) in [(12, 3), (7, 4), (9, 5), (1, 6), (7, 7)] {
                let mut a = random(b, n, false, seed);
                if condense {
                    // the chain pattern: x rows ẋ = v, z rows of v only
                    let mut cj = ChainJacobian::new(b, n, false).expect("size");
                    let mut st = seed;
                    for r in cj.rows_mut() {
                        r.x_v = 1.0;
                        (r.v_x, r.v_v, r.v_xn, r.v_vn) = (-1.0, -2.0, 0.3, lcg(&mut st));
                        (r.v_xp, r.v_vp, r.v_z, r.z_v, r.z_z) =
                            (0.2, lcg(&mut st), 0.5, lcg(&mut st), -3.0);
                    }
                    cj.write_blocks(&mut a).expect("structure");
                }
                big_lu.set_blocks(n).expect("size");
                big_lu.factor_shifted(4.0, &a).expect("regular");
                assert_eq!(big_lu.is_condensed(), condense);
                let mut fresh = BlockTridiagonalLu::new(a.structure()).expect("structure");
                fresh.set_condensation(condense);
                fresh.factor_shifted(4.0, &a).expect("regular");
                let mut st = seed + 100;
                let rhs: Vec<f64> = (0..a.dim()).map(|_| lcg(&mut st)).collect();
                let (mut x, mut y) = (rhs.clone(), rhs);
                big_lu.solve(&mut x).expect("length");
                fresh.solve(&mut y).expect("length");
                assert_eq!(x, y, "b {b} n {n} condensed {condense}");
            }
        }
        let mut lu = BlockTridiagonalLu::new(random(3, 5, true, 1).structure()).expect("cyclic");
        assert!(lu.set_blocks(2).is_err());
    }

    fn check(b: usize, n: usize, cyclic: bool, shift: f64) {
        let a = random(b, n, cyclic, 11 + (b * 100 + n) as u64);
        let dim = a.dim();
        let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
        lu.factor_shifted(shift, &a).expect("regular");
        let dense = a.to_dense();
        let mut dlu = DenseLu::new(dim);
        dlu.factor_with(|i, j| if i == j { shift } else { 0.0 } - dense[(i, j)])
            .expect("regular");
        let mut s = 5u64;
        let rhs: Vec<f64> = (0..dim).map(|_| lcg(&mut s)).collect();
        let (mut x, mut y) = (rhs.clone(), rhs.clone());
        lu.solve(&mut x).expect("length");
        dlu.solve(&mut y);
        // residual of the block solution
        let mut ax = vec![0.0; dim];
        a.mul_vec(&x, &mut ax).expect("length");
        for i in 0..dim {
            let r = shift * x[i] - ax[i] - rhs[i];
            assert!(r.abs() < 1e-12, "b {b} n {n} cyclic {cyclic}: residual {r}");
            assert!(
                (x[i] - y[i]).abs() < 1e-11,
                "b {b} n {n}: {} vs {}",
                x[i],
                y[i]
            );
        }
    }

    #[test]
    fn block_solution_matches_dense_lu() {
        for b in 1..=8 {
            for n in [1, 2, 3, 4, 7, 30] {
                check(b, n, false, 6.0);
                if n >= 3 {
                    check(b, n, true, 6.0);
                }
            }
        }
    }

    /// `W` random right-hand sides solved interleaved equal, bit for bit,
    /// the same right-hand sides solved one at a time; returns the columns
    /// (right-hand sides, solutions).
    fn assert_interleaved_equals_single_solves<const W: usize>(
        lu: &BlockTridiagonalLu,
        dim: usize,
        seed: u64,
    ) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let mut seed = seed;
        let cols: Vec<Vec<f64>> = (0..W)
            .map(|_| (0..dim).map(|_| lcg(&mut seed)).collect())
            .collect();
        let mut x = vec![0.0; W * dim];
        for (c, col) in cols.iter().enumerate() {
            for (r, v) in col.iter().enumerate() {
                x[r * W + c] = *v;
            }
        }
        lu.solve_interleaved::<W>(&mut x, &mut vec![0.0; dim]);
        let mut sols = Vec::new();
        for (c, col) in cols.iter().enumerate() {
            let mut one = col.clone();
            lu.solve(&mut one).expect("length");
            let got: Vec<f64> = (0..dim).map(|r| x[r * W + c]).collect();
            assert_eq!(one, got, "{:?}, W {W}, column {c}", lu.structure());
            sols.push(got);
        }
        (cols, sols)
    }

    #[test]
    fn interleaved_right_hand_sides_are_bit_identical_to_single_solves() {
        for b in 1..=8 {
            for (n, cyclic) in [(1, false), (5, false), (3, true), (7, true)] {
                let a = random(b, n, cyclic, 17 + b as u64);
                let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
                lu.factor_shifted(6.0, &a).expect("regular");
                let dim = b * n;
                assert_interleaved_equals_single_solves::<8>(&lu, dim, 5);
            }
        }
    }

    /// A random matrix with the pattern of a chain's Jacobian (module docs of
    /// `condensed`): `x` row `(x_i, v_i)`, `z` row `(v_i, z_i, v_{i+1})`,
    /// `v` row everything of bodies `i − 1, i, i + 1` but `z_{i+1}`.
    fn random_chain(b: usize, n: usize, cyclic: bool, seed: u64) -> BlockTridiagonal {
        let mut s = seed;
        let mut a = BlockTridiagonal::new(b, n, cyclic).expect("size");
        let allowed = |r: usize, c: usize| {
            let (bi, ri) = (r / b, r % b);
            let (bj, cj) = (c / b, c % b);
            let up = bj == bi + 1 || (cyclic && bi == n - 1 && bj == 0);
            let lo = bj + 1 == bi || (cyclic && bi == 0 && bj == n - 1);
            match (ri, bi == bj, up, lo) {
                (0, true, _, _) => cj <= 1,
                (0, _, _, _) => false,
                (1, _, true, _) => cj <= 1,
                (1, _, _, _) => true,
                (_, true, _, _) => cj >= 1,
                (_, _, true, _) => cj == 1,
                _ => false,
            }
        };
        let d = a.dim();
        for r in 0..d {
            for c in 0..d {
                if allowed(r, c) {
                    if let Some(e) = a.entry_mut(r, c) {
                        *e = lcg(&mut s);
                    }
                }
            }
        }
        a
    }

    fn dense_solve(a: &BlockTridiagonal, shift: f64, rhs: &[f64]) -> Vec<f64> {
        let dense = a.to_dense();
        let mut dlu = DenseLu::new(a.dim());
        dlu.factor_with(|i, j| if i == j { shift } else { 0.0 } - dense[(i, j)])
            .expect("regular");
        let mut y = rhs.to_vec();
        dlu.solve(&mut y);
        y
    }

    #[test]
    fn condensed_solution_of_chain_matrices_matches_dense_lu() {
        // oracle: the dense LU with partial pivoting of the same matrix
        for b in [2, 3] {
            for n in [1, 2, 3, 4, 7, 30] {
                for cyclic in [false, true] {
                    if cyclic && n < 3 {
                        continue;
                    }
                    let a = random_chain(b, n, cyclic, 3 + (b * 100 + n) as u64);
                    let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
                    lu.factor_shifted(6.0, &a).expect("regular");
                    assert!(lu.is_condensed(), "b {b} n {n} cyclic {cyclic}");
                    let mut s = 17u64;
                    let rhs: Vec<f64> = (0..a.dim()).map(|_| lcg(&mut s)).collect();
                    let y = dense_solve(&a, 6.0, &rhs);
                    let mut x = rhs.clone();
                    lu.solve(&mut x).expect("length");
                    for i in 0..a.dim() {
                        assert!(
                            (x[i] - y[i]).abs() < 1e-12,
                            "b {b} n {n} cyclic {cyclic} entry {i}: {} vs {}",
                            x[i],
                            y[i]
                        );
                    }
                    // the same factors through the block elimination
                    lu.set_condensation(false);
                    lu.factor_shifted(6.0, &a).expect("regular");
                    assert!(!lu.is_condensed());
                    let mut z = rhs.clone();
                    lu.solve(&mut z).expect("length");
                    for i in 0..a.dim() {
                        assert!((z[i] - x[i]).abs() < 1e-12);
                    }
                }
            }
        }
    }

    /// A random chain-form Jacobian: every one of the 13 entries per body
    /// random, also those of neighbours an open chain does not have (which
    /// both paths must ignore).
    fn random_chain_form(b: usize, n: usize, cyclic: bool, seed: u64) -> ChainJacobian {
        let mut s = seed;
        let mut j = ChainJacobian::new(b, n, cyclic).expect("size");
        for r in j.rows_mut() {
            let mut e = || lcg(&mut s);
            *r = crate::system::ChainRow {
                x_x: e(),
                x_v: e(),
                v_x: e(),
                v_v: e(),
                v_z: e(),
                v_xn: e(),
                v_vn: e(),
                v_xp: e(),
                v_vp: e(),
                v_zp: e(),
                z_v: e(),
                z_z: e(),
                z_vn: e(),
            };
            if b == 2 {
                (r.v_z, r.v_zp, r.z_v, r.z_z, r.z_vn) = (0.0, 0.0, 0.0, 0.0, 0.0);
            }
        }
        j
    }

    #[test]
    fn chain_form_factors_equal_the_block_path_bit_for_bit_and_match_dense_lu() {
        // the current path (block store, pattern check, condensation) and the
        // dense LU with partial pivoting as the two oracles
        for b in [2, 3] {
            for n in [1, 2, 3, 4, 7, 30] {
                for cyclic in [false, true] {
                    if cyclic && n < 3 {
                        continue;
                    }
                    let j = random_chain_form(b, n, cyclic, 11 + (b * 100 + n) as u64);
                    let mut a = BlockTridiagonal::with_structure(j.structure()).expect("blocks");
                    j.write_blocks(&mut a).expect("structure");
                    let mut via_blocks = BlockTridiagonalLu::new(a.structure()).expect("structure");
                    via_blocks.factor_shifted(6.0, &a).expect("regular");
                    assert!(via_blocks.is_condensed(), "b {b} n {n} cyclic {cyclic}");
                    let mut direct = BlockTridiagonalLu::new(j.structure()).expect("structure");
                    direct.factor_chain_shifted(6.0, &j).expect("regular");
                    assert!(direct.is_condensed());
                    let mut s = 23u64;
                    let rhs: Vec<f64> = (0..a.dim()).map(|_| lcg(&mut s)).collect();
                    let (mut x, mut y) = (rhs.clone(), rhs.clone());
                    direct.solve(&mut x).expect("length");
                    via_blocks.solve(&mut y).expect("length");
                    assert_eq!(x, y, "b {b} n {n} cyclic {cyclic}: not bit-identical");
                    let d = dense_solve(&a, 6.0, &rhs);
                    for i in 0..a.dim() {
                        assert!(
                            (x[i] - d[i]).abs() < 1e-12,
                            "b {b} n {n} cyclic {cyclic} entry {i}: {} vs {}",
                            x[i],
                            d[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn chain_form_failures_are_reported() {
        let j = ChainJacobian::new(3, 5, true).expect("size");
        let mut lu = BlockTridiagonalLu::new(j.structure()).expect("structure");
        // shift 0 of the zero matrix: singular; shift 2: 2 I
        assert!(matches!(
            lu.factor_chain_shifted(0.0, &j),
            Err(Error::SingularMatrix { .. })
        ));
        assert!(!lu.is_condensed());
        lu.factor_chain_shifted(2.0, &j).expect("regular");
        let mut x = vec![2.0; 15];
        lu.solve(&mut x).expect("length");
        assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-15));
        // another structure, a forbidden condensation, a non-finite entry
        let other = ChainJacobian::new(3, 5, false).expect("size");
        assert!(matches!(
            lu.factor_chain_shifted(2.0, &other),
            Err(Error::DimensionMismatch { .. })
        ));
        lu.set_condensation(false);
        assert!(matches!(
            lu.factor_chain_shifted(2.0, &j),
            Err(Error::Unsupported { .. })
        ));
        lu.set_condensation(true);
        let mut bad = j.clone();
        bad.rows_mut()[2].v_v = f64::NAN;
        assert!(lu.factor_chain_shifted(2.0, &bad).is_err());
        assert!(!lu.is_condensed());
    }

    #[test]
    fn matrices_off_the_chain_pattern_use_the_block_elimination() {
        // each forbidden entry of block row 1 of a 3-state cyclic chain, in turn
        let base = random_chain(3, 5, true, 41);
        let forbidden = [
            (3, 5),
            (3, 6),
            (5, 3),
            (5, 6),
            (5, 8),
            (4, 8),
            (5, 0),
            (3, 0),
        ];
        for (r, c) in forbidden {
            let mut a = base.clone();
            *a.entry_mut(r, c).expect("inside the structure") = 0.5;
            let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
            lu.factor_shifted(6.0, &a).expect("regular");
            assert!(!lu.is_condensed(), "entry ({r}, {c})");
            let rhs: Vec<f64> = (0..15).map(|k| k as f64 - 7.0).collect();
            let y = dense_solve(&a, 6.0, &rhs);
            let mut x = rhs.clone();
            lu.solve(&mut x).expect("length");
            for i in 0..15 {
                assert!((x[i] - y[i]).abs() < 1e-12, "entry ({r}, {c})");
            }
        }
        // a NaN on the pattern is refused by both eliminations
        let mut a = base.clone();
        *a.entry_mut(4, 4).expect("diagonal") = f64::NAN;
        let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
        assert!(lu.factor_shifted(6.0, &a).is_err());
        assert!(!lu.is_condensed());
    }

    /// The condensed interleaved solve (`Condensed::solve_interleaved`):
    /// bit-identical to the single condensed solves for every chunk width the
    /// variational columns use, and equal to nalgebra's dense LU with partial
    /// pivoting (an independent factorisation) of the same matrix.
    #[test]
    fn condensed_interleaved_right_hand_sides_are_bit_identical_to_single_solves() {
        for b in [2, 3] {
            for (n, cyclic) in [
                (1, false),
                (4, false),
                (30, false),
                (3, true),
                (7, true),
                (30, true),
            ] {
                let a = random_chain(b, n, cyclic, 5 + n as u64);
                let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
                lu.factor_shifted(6.0, &a).expect("regular");
                assert!(lu.is_condensed());
                let dim = b * n;
                let mut m = a.to_dense().map(|v| -v);
                for i in 0..dim {
                    m[(i, i)] += 6.0;
                }
                let dense = m.lu();
                let (rhs, sols) = assert_interleaved_equals_single_solves::<8>(&lu, dim, 9);
                assert_interleaved_equals_single_solves::<4>(&lu, dim, 10);
                assert_interleaved_equals_single_solves::<2>(&lu, dim, 11);
                assert_interleaved_equals_single_solves::<1>(&lu, dim, 12);
                for (r, x) in rhs.iter().zip(&sols) {
                    let y = dense
                        .solve(&nalgebra::DVector::from_column_slice(r))
                        .expect("regular");
                    for i in 0..dim {
                        assert!(
                            (x[i] - y[i]).abs() < 1e-12,
                            "b {b} n {n} cyclic {cyclic} entry {i}: {} vs {}",
                            x[i],
                            y[i]
                        );
                    }
                }
            }
        }
    }

    /// The other two ways of solving the columns with condensed factors
    /// (one at a time; block factors kept as well) give the same solutions,
    /// while the single solves stay condensed.
    #[test]
    fn interleaved_solve_modes_agree_on_condensed_matrices() {
        for (b, n, cyclic) in [(2, 30, true), (3, 30, true), (3, 6, false)] {
            let a = random_chain(b, n, cyclic, 23);
            let dim = b * n;
            let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
            lu.factor_shifted(6.0, &a).expect("regular");
            let (_, reference) = assert_interleaved_equals_single_solves::<8>(&lu, dim, 3);
            // one at a time: bit-identical
            lu.set_interleaved_solve(InterleavedSolve::CondensedOneByOne);
            lu.factor_shifted(6.0, &a).expect("regular");
            let (_, one) = assert_interleaved_equals_single_solves::<8>(&lu, dim, 3);
            assert_eq!(one, reference);
            // block factors: the block elimination's rounding
            lu.set_interleaved_solve(InterleavedSolve::BlockFactors);
            lu.factor_shifted(6.0, &a).expect("regular");
            assert!(lu.is_condensed() && lu.block_too);
            let mut seed = 3u64;
            let cols: Vec<Vec<f64>> = (0..8)
                .map(|_| (0..dim).map(|_| lcg(&mut seed)).collect())
                .collect();
            let mut x = vec![0.0; 8 * dim];
            for (c, col) in cols.iter().enumerate() {
                for (r, v) in col.iter().enumerate() {
                    x[r * 8 + c] = *v;
                }
            }
            lu.solve_interleaved::<8>(&mut x, &mut vec![0.0; dim]);
            for (c, want) in reference.iter().enumerate() {
                for (r, w) in want.iter().enumerate() {
                    assert!(
                        (x[r * 8 + c] - w).abs() < 1e-12,
                        "b {b} column {c} entry {r}"
                    );
                }
            }
        }
    }

    #[test]
    fn singular_and_mismatched_matrices_are_reported() {
        let a = BlockTridiagonal::new(3, 5, true).expect("size");
        let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
        // shift 0 of the zero matrix: singular
        assert!(lu.factor_shifted(0.0, &a).is_err());
        assert!(lu.factor_shifted(2.0, &a).is_ok());
        let mut x = vec![2.0; 15];
        lu.solve(&mut x).expect("length");
        assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-15));
        assert!(lu.solve(&mut [0.0; 3]).is_err());
        let other = BlockTridiagonal::new(3, 5, false).expect("size");
        assert!(lu.factor_shifted(1.0, &other).is_err());
        assert!(lu.factor_shifted(f64::NAN, &a).is_err());
        assert!(BlockTridiagonalLu::new(JacobianStructure::Dense).is_err());
        assert!(
            BlockTridiagonalLu::new(JacobianStructure::BlockTridiagonal {
                block: 9,
                blocks: 4,
                cyclic: false
            })
            .is_err()
        );
        assert!(
            BlockTridiagonalLu::new(JacobianStructure::BlockTridiagonal {
                block: 3,
                blocks: 2,
                cyclic: true
            })
            .is_err()
        );
    }

    #[test]
    fn growth_beyond_the_limit_is_reported() {
        // 2 × 2 blocks: a nearly singular pivot block makes the Schur
        // complement explode although the whole matrix is well conditioned
        let mut a = BlockTridiagonal::new(1, 2, false).expect("size");
        *a.entry_mut(0, 0).expect("d") = -1e-12;
        *a.entry_mut(0, 1).expect("u") = -1.0;
        *a.entry_mut(1, 0).expect("l") = -1.0;
        *a.entry_mut(1, 1).expect("d") = 0.0;
        let mut lu = BlockTridiagonalLu::new(a.structure()).expect("structure");
        assert!(lu.factor_shifted(0.0, &a).is_err());
    }
}

//! Structured Jacobians: block-tridiagonal matrices, optionally with the two
//! corner blocks of a cyclic chain.
//!
//! A chain of `N` bodies with state interleaved per body (`(x_i, v_i, z_i)`,
//! block size 3) and contact `i` between body `i` and `i+1` has a Jacobian
//! whose block row `i` couples only blocks `i − 1`, `i`, `i + 1` (mod `N` for a
//! cyclic chain). [`BlockTridiagonal`] stores exactly those blocks, so that an
//! implicit integrator can factor its iteration matrix in `O(N)` instead of
//! `O(N³)` (see `BlockTridiagonalLu` in [`crate::integrate`]).

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// Largest block size of a [`JacobianStructure::BlockTridiagonal`] that a
/// system reports and that `integrate::BlockTridiagonalLu` factors: a cell of
/// a chain, `q, q̇` of up to four degrees of freedom, or fewer with their
/// contacts' internal entries (a blade and a contact node with a LuGre
/// bristle: 5).
pub const MAX_BLOCK: usize = 8;

/// The sparsity structure of a system's Jacobian `∂F/∂y`, as reported by
/// [`OdeJacobian::jacobian_structure`](super::OdeJacobian::jacobian_structure).
///
/// ```
/// use stickslip::system::JacobianStructure;
/// let s = JacobianStructure::BlockTridiagonal { block: 3, blocks: 30, cyclic: true };
/// assert_eq!(s.dim(), Some(90));
/// assert_eq!(JacobianStructure::Dense.dim(), None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum JacobianStructure {
    /// No structure an integrator can exploit: a full `dim × dim` matrix.
    #[default]
    Dense,
    /// `blocks` block rows of `block × block` blocks: block row `i` has
    /// nonzeros only in block columns `i − 1`, `i`, `i + 1`; with `cyclic`
    /// also the corner blocks `(0, blocks − 1)` and `(blocks − 1, 0)`
    /// (indices mod `blocks`). Cyclic needs `blocks ≥ 3`, open `blocks ≥ 1`.
    BlockTridiagonal {
        /// Size of one (square) block: the state stride per body.
        block: usize,
        /// Number of block rows (bodies).
        blocks: usize,
        /// Whether the last block row couples back to the first.
        cyclic: bool,
    },
}

impl JacobianStructure {
    /// State dimension the structure describes, `None` for [`Self::Dense`].
    pub fn dim(&self) -> Option<usize> {
        match *self {
            Self::Dense => None,
            Self::BlockTridiagonal { block, blocks, .. } => Some(block * blocks),
        }
    }

    /// `(block, blocks, cyclic)` of a block structure, `None` for [`Self::Dense`].
    fn block_parts(self) -> Option<(usize, usize, bool)> {
        match self {
            Self::Dense => None,
            Self::BlockTridiagonal {
                block,
                blocks,
                cyclic,
            } => Some((block, blocks, cyclic)),
        }
    }
}

/// A block-tridiagonal matrix, optionally block-*cyclic*-tridiagonal
/// (with the corner blocks `(0, n−1)` and `(n−1, 0)`), `n` block rows of
/// `b × b` blocks. Entries are addressed by their global `(row, column)`;
/// those outside the structure are zero and cannot be set.
///
/// ```
/// use stickslip::system::BlockTridiagonal;
/// let mut a = BlockTridiagonal::new(2, 4, true)?;
/// *a.entry_mut(0, 7).expect("corner block (0, 3)") = 2.5;
/// assert_eq!(a.get(0, 7), 2.5);
/// assert!(a.entry_mut(0, 4).is_none()); // block (0, 2): outside the structure
/// assert_eq!(a.to_dense()[(0, 7)], 2.5);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BlockTridiagonal {
    b: usize,
    n: usize,
    cyclic: bool,
    /// Block `(i, i)`, row-major, `b²` entries per block row.
    diag: Vec<f64>,
    /// Block `(i, i + 1 mod n)`; unused (zero) for `i = n − 1` of an open chain.
    upper: Vec<f64>,
    /// Block `(i, i − 1 mod n)`; unused (zero) for `i = 0` of an open chain.
    lower: Vec<f64>,
}

/// At least 1 block row, 3 for a cyclic matrix (with two blocks the corners
/// would coincide with the off-diagonal blocks).
pub(crate) fn check_block_rows(blocks: usize, cyclic: bool) -> Result<()> {
    let min = if cyclic { 3 } else { 1 };
    if blocks < min {
        return Err(Error::DimensionMismatch {
            what: "block rows of a block-tridiagonal matrix",
            expected: min,
            found: blocks,
        });
    }
    Ok(())
}

impl BlockTridiagonal {
    /// Zero matrix of `blocks` block rows of `block × block` blocks; a cyclic
    /// one needs `blocks ≥ 3` (with two blocks the corners would coincide with
    /// the off-diagonal blocks).
    pub fn new(block: usize, blocks: usize, cyclic: bool) -> Result<Self> {
        check_block_rows(blocks, cyclic)?;
        if block == 0 {
            return Err(Error::DimensionMismatch {
                what: "block size of a block-tridiagonal matrix",
                expected: 1,
                found: 0,
            });
        }
        let len = block
            .checked_mul(block)
            .and_then(|b2| b2.checked_mul(blocks))
            .ok_or(Error::DimensionMismatch {
                what: "entries of a block-tridiagonal matrix",
                expected: usize::MAX,
                found: usize::MAX,
            })?;
        Ok(Self {
            b: block,
            n: blocks,
            cyclic,
            diag: vec![0.0; len],
            upper: vec![0.0; len],
            lower: vec![0.0; len],
        })
    }

    /// Resizes to `blocks` block rows of the same block size and topology,
    /// reusing the buffers (no allocation when `blocks` is at most the
    /// largest size they have held); the entries are to be overwritten.
    pub(crate) fn set_blocks(&mut self, blocks: usize) -> Result<()> {
        let min = if self.cyclic { 3 } else { 1 };
        if blocks < min {
            return Err(Error::DimensionMismatch {
                what: "block rows of a block-tridiagonal matrix",
                expected: min,
                found: blocks,
            });
        }
        let len = (self.b * self.b)
            .checked_mul(blocks)
            .ok_or(Error::DimensionMismatch {
                what: "entries of a block-tridiagonal matrix",
                expected: usize::MAX,
                found: usize::MAX,
            })?;
        self.n = blocks;
        for v in [&mut self.diag, &mut self.upper, &mut self.lower] {
            v.resize(len, 0.0);
        }
        Ok(())
    }

    /// A zero matrix of the given structure; `None` for
    /// [`JacobianStructure::Dense`] or an inadmissible size.
    pub fn with_structure(structure: JacobianStructure) -> Option<Self> {
        let (block, blocks, cyclic) = structure.block_parts()?;
        Self::new(block, blocks, cyclic).ok()
    }

    /// The structure of this matrix.
    pub fn structure(&self) -> JacobianStructure {
        JacobianStructure::BlockTridiagonal {
            block: self.b,
            blocks: self.n,
            cyclic: self.cyclic,
        }
    }

    /// Block size `b`.
    pub fn block_size(&self) -> usize {
        self.b
    }
    /// Number of block rows `n`.
    pub fn blocks(&self) -> usize {
        self.n
    }
    /// Whether the corner blocks are part of the structure.
    pub fn is_cyclic(&self) -> bool {
        self.cyclic
    }
    /// Matrix dimension `n · b`.
    pub fn dim(&self) -> usize {
        self.n * self.b
    }

    /// Sets every entry to zero.
    pub fn fill_zero(&mut self) {
        self.diag.fill(0.0);
        self.upper.fill(0.0);
        self.lower.fill(0.0);
    }

    /// Where entry `(row, col)` lives: (which array, offset), if inside the structure.
    #[inline]
    fn locate(&self, row: usize, col: usize) -> Option<(u8, usize)> {
        let (b, n) = (self.b, self.n);
        if row >= n * b || col >= n * b {
            return None;
        }
        // the chain's strides 3 and 2 as constants: no integer division
        let split = |k: usize| match b {
            3 => (k / 3, k % 3),
            2 => (k / 2, k % 2),
            _ => (k / b, k % b),
        };
        let (bi, ri) = split(row);
        let (bj, cj) = split(col);
        let at = bi * b * b + ri * b + cj;
        if bj == bi {
            Some((0, at))
        } else if bj == bi + 1 || (self.cyclic && bi == n - 1 && bj == 0) {
            Some((1, at))
        } else if bj + 1 == bi || (self.cyclic && bi == 0 && bj == n - 1) {
            Some((2, at))
        } else {
            None
        }
    }

    /// Entry `(row, col)` (zero outside the structure).
    #[inline]
    pub fn get(&self, row: usize, col: usize) -> f64 {
        match self.locate(row, col) {
            Some((0, at)) => self.diag[at],
            Some((1, at)) => self.upper[at],
            Some((_, at)) => self.lower[at],
            None => 0.0,
        }
    }

    /// Mutable entry `(row, col)`, `None` outside the structure.
    #[inline]
    pub fn entry_mut(&mut self, row: usize, col: usize) -> Option<&mut f64> {
        match self.locate(row, col)? {
            (0, at) => self.diag.get_mut(at),
            (1, at) => self.upper.get_mut(at),
            (_, at) => self.lower.get_mut(at),
        }
    }

    /// Diagonal block `i` (row-major `b × b`).
    pub fn diagonal_block(&self, i: usize) -> &[f64] {
        let b2 = self.b * self.b;
        &self.diag[i * b2..(i + 1) * b2]
    }
    /// Block `(i, i + 1 mod n)` (row-major).
    pub fn upper_block(&self, i: usize) -> &[f64] {
        let b2 = self.b * self.b;
        &self.upper[i * b2..(i + 1) * b2]
    }
    /// Block `(i, i − 1 mod n)` (row-major).
    pub fn lower_block(&self, i: usize) -> &[f64] {
        let b2 = self.b * self.b;
        &self.lower[i * b2..(i + 1) * b2]
    }

    /// The three block arrays (diagonal, upper, lower; row-major blocks), for
    /// entrywise combinations of matrices of one structure.
    pub(crate) fn parts(&self) -> [&[f64]; 3] {
        [&self.diag, &self.upper, &self.lower]
    }
    /// [`Self::parts`], mutably.
    pub(crate) fn parts_mut(&mut self) -> [&mut [f64]; 3] {
        [&mut self.diag, &mut self.upper, &mut self.lower]
    }

    /// `out = A x`; lengths must be [`Self::dim`].
    pub fn mul_vec(&self, x: &[f64], out: &mut [f64]) -> Result<()> {
        let dim = self.dim();
        for (what, len) in [("x", x.len()), ("out", out.len())] {
            if len != dim {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: dim,
                    found: len,
                });
            }
        }
        let (b, n) = (self.b, self.n);
        for i in 0..n {
            let row = &mut out[i * b..(i + 1) * b];
            row.fill(0.0);
            let mut add = |blk: &[f64], j: usize| {
                let xj = &x[j * b..(j + 1) * b];
                for (r, o) in row.iter_mut().enumerate() {
                    *o += blk[r * b..(r + 1) * b]
                        .iter()
                        .zip(xj)
                        .map(|(a, v)| a * v)
                        .sum::<f64>();
                }
            };
            add(self.diagonal_block(i), i);
            if i + 1 < n {
                add(self.upper_block(i), i + 1);
            } else if self.cyclic {
                add(self.upper_block(i), 0);
            }
            if i > 0 {
                add(self.lower_block(i), i - 1);
            } else if self.cyclic {
                add(self.lower_block(i), n - 1);
            }
        }
        Ok(())
    }

    /// The matrix as a dense `dim × dim` matrix (for tests and small systems).
    pub fn to_dense(&self) -> DMatrix<f64> {
        let d = self.dim();
        let mut m = DMatrix::zeros(d, d);
        self.write_dense(&mut m);
        m
    }

    /// Writes the matrix into the dense `dim × dim` matrix `out` (no allocation);
    /// does nothing if `out` has another size.
    pub fn write_dense(&self, out: &mut DMatrix<f64>) {
        let d = self.dim();
        if out.nrows() != d || out.ncols() != d {
            return;
        }
        out.fill(0.0);
        let (b, n) = (self.b, self.n);
        for bi in 0..n {
            let mut put = |blk: &[f64], bj: usize| {
                for r in 0..b {
                    for c in 0..b {
                        out[(bi * b + r, bj * b + c)] = blk[r * b + c];
                    }
                }
            };
            put(self.diagonal_block(bi), bi);
            if bi + 1 < n {
                put(self.upper_block(bi), bi + 1);
            } else if self.cyclic {
                put(self.upper_block(bi), 0);
            }
            if bi > 0 {
                put(self.lower_block(bi), bi - 1);
            } else if self.cyclic {
                put(self.lower_block(bi), n - 1);
            }
        }
    }
}

/// The entries of `∂F/∂y` that one body's rows of a chain may hold (state
/// `(x_i, v_i)` or `(x_i, v_i, z_i)` per body, contact `i` between bodies `i`
/// and `i + 1`, `docs/model.md` sec. 4): the kinematic row `ẋ_i`, the
/// momentum row `v̇_i` (bodies `i − 1`, `i`, `i + 1`, the internal states of
/// contacts `i − 1` and `i`) and the internal-state row `ż_i` of contact `i`
/// (LuGre, eq. 3 of the paper: driven by `v_i`, `v_{i+1}` and `z_i`). Names:
/// `row_column`, `n` the next body `i + 1`, `p` the previous one `i − 1`
/// (mod `N` for a cyclic chain; zero where the neighbour does not exist).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChainRow {
    /// `∂ẋ_i/∂x_i`.
    pub x_x: f64,
    /// `∂ẋ_i/∂v_i` (1 for `ẋ_i = v_i`).
    pub x_v: f64,
    /// `∂v̇_i/∂x_i`.
    pub v_x: f64,
    /// `∂v̇_i/∂v_i`.
    pub v_v: f64,
    /// `∂v̇_i/∂z_i` (three states per body).
    pub v_z: f64,
    /// `∂v̇_i/∂x_{i+1}`.
    pub v_xn: f64,
    /// `∂v̇_i/∂v_{i+1}`.
    pub v_vn: f64,
    /// `∂v̇_i/∂x_{i−1}`.
    pub v_xp: f64,
    /// `∂v̇_i/∂v_{i−1}`.
    pub v_vp: f64,
    /// `∂v̇_i/∂z_{i−1}` (three states per body).
    pub v_zp: f64,
    /// `∂ż_i/∂v_i` (three states per body).
    pub z_v: f64,
    /// `∂ż_i/∂z_i` (three states per body).
    pub z_z: f64,
    /// `∂ż_i/∂v_{i+1}` (three states per body).
    pub z_vn: f64,
}

/// The Jacobian of a chain in its own sparse form: one [`ChainRow`] per body,
/// the thirteen entries the chain's sparsity allows (of the 27 of a
/// 3 × 3 block row). Implicit integrators condense `σ I − J` of this form
/// onto the velocities without building and checking the block store
/// ([`OdeJacobian::chain_jacobian`](super::OdeJacobian::chain_jacobian)).
///
/// ```
/// use stickslip::system::{BlockTridiagonal, ChainJacobian};
/// let mut j = ChainJacobian::new(3, 4, true)?;
/// j.rows_mut()[0].z_vn = 2.0; // ∂ż_0/∂v_1
/// let mut b = BlockTridiagonal::new(3, 4, true)?;
/// j.write_blocks(&mut b)?;
/// assert_eq!(b.get(2, 4), 2.0);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJacobian {
    b: usize,
    cyclic: bool,
    rows: Vec<ChainRow>,
}

impl ChainJacobian {
    /// Zero Jacobian of `bodies` bodies of `states` (2 or 3) states; a cyclic
    /// chain needs `bodies ≥ 3`, an open one `bodies ≥ 1`.
    pub fn new(states: usize, bodies: usize, cyclic: bool) -> Result<Self> {
        if states != 2 && states != 3 {
            return Err(Error::Unsupported {
                what: "a chain Jacobian with other than 2 or 3 states per body",
                reason: "the chain form is (x, v) or (x, v, z) per body",
            });
        }
        let min = if cyclic { 3 } else { 1 };
        if bodies < min {
            return Err(Error::DimensionMismatch {
                what: "bodies of a chain Jacobian",
                expected: min,
                found: bodies,
            });
        }
        if bodies.checked_mul(states).is_none() {
            return Err(Error::DimensionMismatch {
                what: "bodies of a chain Jacobian",
                expected: usize::MAX / states,
                found: bodies,
            });
        }
        Ok(Self {
            b: states,
            cyclic,
            rows: vec![ChainRow::default(); bodies],
        })
    }

    /// A zero Jacobian for `structure` (block size 2 or 3); `None` otherwise.
    pub fn with_structure(structure: JacobianStructure) -> Option<Self> {
        let (block, blocks, cyclic) = structure.block_parts()?;
        Self::new(block, blocks, cyclic).ok()
    }

    /// The block structure of the same matrix.
    pub fn structure(&self) -> JacobianStructure {
        JacobianStructure::BlockTridiagonal {
            block: self.b,
            blocks: self.rows.len(),
            cyclic: self.cyclic,
        }
    }

    /// States per body (2 or 3).
    pub fn states(&self) -> usize {
        self.b
    }
    /// Whether the last body couples back to the first.
    pub fn is_cyclic(&self) -> bool {
        self.cyclic
    }
    /// One row set per body.
    pub fn rows(&self) -> &[ChainRow] {
        &self.rows
    }
    /// [`Self::rows`], mutably.
    pub fn rows_mut(&mut self) -> &mut [ChainRow] {
        &mut self.rows
    }
    /// Sets every entry to zero.
    pub fn fill_zero(&mut self) {
        self.rows.fill(ChainRow::default());
    }

    /// Resizes to `bodies` bodies of the same states and topology (entries
    /// of kept bodies unchanged, new ones zero), reusing the buffer: no
    /// allocation when `bodies` is at most the largest size it has held.
    pub(crate) fn set_bodies(&mut self, bodies: usize) -> Result<()> {
        let min = if self.cyclic { 3 } else { 1 };
        if bodies < min {
            return Err(Error::DimensionMismatch {
                what: "bodies of a chain Jacobian",
                expected: min,
                found: bodies,
            });
        }
        self.rows.resize(bodies, ChainRow::default());
        Ok(())
    }

    /// Writes the matrix into the block store `out` of the same structure
    /// (every entry of `out` is overwritten; the entries of neighbours an
    /// open chain does not have are ignored).
    pub fn write_blocks(&self, out: &mut BlockTridiagonal) -> Result<()> {
        if out.structure() != self.structure() {
            return Err(Error::DimensionMismatch {
                what: "block store of a chain Jacobian",
                expected: self.structure().dim().unwrap_or(0),
                found: out.dim(),
            });
        }
        out.fill_zero();
        let (s, n, cyc) = (self.b, self.rows.len(), self.cyclic);
        let s2 = s * s;
        let [diag, upper, lower] = out.parts_mut();
        for (i, r) in self.rows.iter().enumerate() {
            let d = &mut diag[s2 * i..s2 * (i + 1)];
            d[0] = r.x_x;
            d[1] = r.x_v;
            d[s] = r.v_x;
            d[s + 1] = r.v_v;
            if s == 3 {
                d[5] = r.v_z;
                d[7] = r.z_v;
                d[8] = r.z_z;
            }
            if cyc || i + 1 < n {
                let u = &mut upper[s2 * i..s2 * (i + 1)];
                u[s] = r.v_xn;
                u[s + 1] = r.v_vn;
                if s == 3 {
                    u[7] = r.z_vn;
                }
            }
            if cyc || i > 0 {
                let l = &mut lower[s2 * i..s2 * (i + 1)];
                l[s] = r.v_xp;
                l[s + 1] = r.v_vp;
                if s == 3 {
                    l[5] = r.v_zp;
                }
            }
        }
        Ok(())
    }
}

/// Storage a model writes its Jacobian entries into: a dense matrix, or the
/// block-(cyclic-)tridiagonal store whose structure was detected from those
/// same entries (so no entry falls outside it).
pub(crate) trait JacobianSink {
    fn zero(&mut self);
    fn add(&mut self, row: usize, col: usize, value: f64);
}

impl JacobianSink for DMatrix<f64> {
    #[inline]
    fn zero(&mut self) {
        self.fill(0.0);
    }
    #[inline]
    fn add(&mut self, row: usize, col: usize, value: f64) {
        self[(row, col)] += value;
    }
}

impl JacobianSink for BlockTridiagonal {
    #[inline]
    fn zero(&mut self) {
        self.fill_zero();
    }
    #[inline]
    fn add(&mut self, row: usize, col: usize, value: f64) {
        if let Some(e) = self.entry_mut(row, col) {
            *e += value;
        }
    }
}

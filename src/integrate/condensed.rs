//! Condensation of the chain's iteration matrix onto the body velocities.
//!
//! On a chain of bodies (state `(x_i, v_i)` or `(x_i, v_i, z_i)` per body,
//! `docs/model.md` sec. 4) the iteration matrix `M = σ I − J` of an implicit
//! step has a sparsity that the 3 × 3 (2 × 2) block elimination of
//! [`super::BlockTridiagonalLu`] does not use:
//!
//! * the kinematic row `ẋ_i = v_i` couples `x_i` to `v_i` only;
//! * the internal-state row of contact `i` (between bodies `i` and `i + 1`)
//!   couples `z_i` to `v_i`, `z_i` and `v_{i+1}` only (LuGre, eq. 3 of the
//!   paper: `ż = v_rel − σ0 |v_rel| z / g(v_rel)`);
//! * the momentum row of body `i` couples `v_i` to everything of bodies
//!   `i − 1`, `i` and `i + 1` except `z_{i+1}` (body `i` feels contacts
//!   `i − 1` and `i` only).
//!
//! Eliminating `x_i` and `z_i` (static condensation, Guyan 1965; here exact,
//! a Schur complement) leaves one scalar (cyclic) tridiagonal system for the
//! velocities, solved by the Thomas algorithm with a bordered last row
//! (Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 4.3.6 and 4.5.1).
//! With `m` the entries of `M` of block row `i` (`D` the diagonal block, `U`
//! the block `(i, i+1)`, `L` the block `(i, i−1)`, components `0 = x`,
//! `1 = v`, `2 = z`):
//!
//! ```text
//! k_x,i = (r_x,i − D01 k_v,i) / D00
//! k_z,i = (r_z,i − D21 k_v,i − U21 k_v,i+1) / D22
//! a_i k_v,i−1 + d_i k_v,i + c_i k_v,i+1 = r_v,i − D10 r_x,i/D00 − D12 r_z,i/D22
//!                                      − U10 r_x,i+1/D00' − L10 r_x,i−1/D00'' − L12 r_z,i−1/D22''
//! ```
//!
//! with `d_i = D11 − D10 D01/D00 − D12 D21/D22 − L12 U21''/D22''`,
//! `c_i = U11 − U10 D01'/D00' − D12 U21/D22`, `a_i = L11 − L10 D01''/D00'' − L12 D21''/D22''`
//! (`'` of body `i + 1`, `''` of body `i − 1`). A factorisation costs about
//! 40 flops per body and a solve about 25, against about 400 and 90 of the
//! 3 × 3 block elimination.
//!
//! From a block store the pattern is checked entry by entry at every
//! factorisation (a matrix of another pattern is refused, not approximated)
//! and the 13 entries per body are taken into the chain form
//! ([`ChainJacobian`]); a system that writes the chain form itself
//! ([`crate::system::OdeJacobian::chain_jacobian`]) skips both, and the same
//! operations on the same entries give the same bits. As in the block
//! elimination, pivots that are zero, not finite, or grow beyond
//! [`GROWTH_LIMIT`] times the largest entry of `M` are refused; the caller
//! then uses the block elimination.

use super::block_lu::GROWTH_LIMIT;
use crate::system::{BlockTridiagonal, ChainJacobian, ChainRow};

/// The factors of one body (velocity row `i`), stored together: one
/// cache line and a half per body, read in order by a solve.
#[derive(Debug, Clone, Copy, Default)]
struct Body {
    /// `1/D00`, `−D01/D00`: `k_x = ix r_x + qx k_v`.
    ix: f64,
    qx: f64,
    /// `1/D22`, `−D21/D22`, `−U21/D22`: `k_z = iz r_z + tz k_v + tu k_v'`
    /// (zero for two states per body).
    iz: f64,
    tz: f64,
    tu: f64,
    /// Right-hand-side reduction: `D10/D00`, `D12/D22`, `U10/D00'`,
    /// `L10/D00''`, `L12/D22''`.
    cx0: f64,
    cz0: f64,
    cxu: f64,
    cxl: f64,
    czl: f64,
    /// Thomas factors of the velocity system: sub-diagonal `a_i`, inverse
    /// pivot, normalised super-diagonal `w_i`, border column `g_i` and the
    /// border-row multiplier `h_i` (cyclic).
    a: f64,
    ipiv: f64,
    w: f64,
    g: f64,
    h: f64,
}

/// Factors of the velocity condensation of `σ I − A` (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct Condensed {
    /// States per body: 2 (`x, v`) or 3 (`x, v, z`).
    b: usize,
    cyclic: bool,
    bodies: Vec<Body>,
    /// Inverse of the border pivot (cyclic).
    sinv: f64,
    /// The chain entries taken from a block store ([`Self::factor`]).
    rows: Vec<ChainRow>,
}

impl Condensed {
    /// Buffers for `blocks` bodies of `block` states; `None` for block sizes
    /// other than 2 and 3 or fewer than 3 bodies (cyclic) or 1 (open).
    pub(crate) fn new(block: usize, blocks: usize, cyclic: bool) -> Option<Self> {
        if !(block == 2 || block == 3) || blocks < if cyclic { 3 } else { 1 } {
            return None;
        }
        Some(Self {
            b: block,
            cyclic,
            bodies: vec![Body::default(); blocks],
            sinv: 0.0,
            rows: vec![ChainRow::default(); blocks],
        })
    }

    /// Resizes the buffers to `blocks` bodies (no allocation within their
    /// capacity); `blocks` is admissible for the topology (checked by the caller).
    pub(crate) fn set_blocks(&mut self, blocks: usize) {
        self.bodies.resize(blocks, Body::default());
        self.rows.resize(blocks, ChainRow::default());
    }

    /// Factors `shift·I − A`; `false` if `A` does not have the chain's
    /// pattern, a pivot is zero or not finite, or the pivots grow beyond
    /// [`GROWTH_LIMIT`] times the largest entry.
    pub(crate) fn factor(&mut self, shift: f64, a: &BlockTridiagonal) -> bool {
        if a.block_size() != self.b
            || a.blocks() != self.bodies.len()
            || a.is_cyclic() != self.cyclic
        {
            return false;
        }
        // the pattern check and the chain entries into `rows` (moved out and
        // back: no allocation), then the factorisation of the chain form
        let mut rows = std::mem::take(&mut self.rows);
        rows.resize(self.bodies.len(), ChainRow::default());
        let ok = match self.b {
            2 => chain_rows::<2>(a, self.cyclic, &mut rows),
            _ => chain_rows::<3>(a, self.cyclic, &mut rows),
        } && self.factor_rows(shift, &rows);
        self.rows = rows;
        ok
    }

    /// Factors `shift·I − J` with `J` given in the chain form (no pattern
    /// check: the form has only the chain's entries); `false` if `J` has
    /// another structure, a pivot is zero or not finite, or the pivots grow
    /// beyond [`GROWTH_LIMIT`] times the largest entry. The same operations
    /// on the same entries as [`Self::factor`] of the block store
    /// [`ChainJacobian::write_blocks`] writes, so the same bits.
    pub(crate) fn factor_chain(&mut self, shift: f64, a: &ChainJacobian) -> bool {
        if a.states() != self.b
            || a.rows().len() != self.bodies.len()
            || a.is_cyclic() != self.cyclic
        {
            return false;
        }
        self.factor_rows(shift, a.rows())
    }

    fn factor_rows(&mut self, shift: f64, rows: &[ChainRow]) -> bool {
        match self.b {
            2 => self.factor_b::<false>(shift, rows),
            _ => self.factor_b::<true>(shift, rows),
        }
    }

    fn factor_b<const Z3: bool>(&mut self, shift: f64, rows: &[ChainRow]) -> bool {
        let n = self.bodies.len();
        if rows.len() != n {
            return false;
        }
        let cyc = self.cyclic;
        let has_up = |i: usize| cyc || i + 1 < n;
        let has_lo = |i: usize| cyc || i > 0;
        let mut scale = shift.abs();
        // pass 1: the local eliminations of x_i and z_i
        for (i, (body, r)) in self.bodies.iter_mut().zip(rows).enumerate() {
            let up = has_up(i);
            let lo = has_lo(i);
            // the largest entry: the scale of the growth test
            let mut big = r
                .x_x
                .abs()
                .fmax(r.x_v.abs())
                .fmax(r.v_x.abs())
                .fmax(r.v_v.abs());
            if up {
                big = big.fmax(r.v_xn.abs()).fmax(r.v_vn.abs());
            }
            if lo {
                big = big.fmax(r.v_xp.abs()).fmax(r.v_vp.abs());
            }
            if Z3 {
                big = big.fmax(r.v_z.abs()).fmax(r.z_v.abs()).fmax(r.z_z.abs());
                if up {
                    big = big.fmax(r.z_vn.abs());
                }
                if lo {
                    big = big.fmax(r.v_zp.abs());
                }
            }
            scale = scale.fmax(big);
            let d00 = shift - r.x_x;
            if d00 == 0.0 || !d00.is_finite() {
                return false;
            }
            body.ix = 1.0 / d00;
            body.qx = r.x_v * body.ix;
            if Z3 {
                let d22 = shift - r.z_z;
                if d22 == 0.0 || !d22.is_finite() {
                    return false;
                }
                body.iz = 1.0 / d22;
                body.tz = r.z_v * body.iz;
                body.tu = if up { r.z_vn * body.iz } else { 0.0 };
            }
        }
        if !scale.is_finite() {
            return false;
        }
        // pass 2: the velocity rows, their right-hand-side reduction and
        // their Thomas factors (rows 0..m; cyclic: v_{n−1} is the border)
        let m = if cyc { n - 1 } else { n };
        let mut growth = 0.0f64;
        let (mut w_prev, mut g_prev) = (0.0, 0.0);
        // border row: coefficient of v_0 (corner) and of v_{n−2}, diagonal
        let (mut hb, mut ab, mut db) = (0.0, 0.0, 0.0);
        for (i, r) in rows.iter().enumerate() {
            let p = if i == 0 { n - 1 } else { i - 1 };
            let q = if i + 1 == n { 0 } else { i + 1 };
            let (pqx, pix, ptz, ptu, piz) = {
                let b = &self.bodies[p];
                (b.qx, b.ix, b.tz, b.tu, b.iz)
            };
            let (qqx, qix) = (self.bodies[q].qx, self.bodies[q].ix);
            let body = &mut self.bodies[i];
            // M = shift·I − A: M_v· = −A_v· off the diagonal
            let mut di = shift - r.v_v - r.v_x * body.qx;
            body.cx0 = -r.v_x * body.ix;
            if Z3 {
                di -= r.v_z * body.tz;
                body.cz0 = -r.v_z * body.iz;
            }
            let (mut ai, mut ci) = (0.0, 0.0);
            body.cxl = 0.0;
            body.czl = 0.0;
            if has_lo(i) {
                ai = -r.v_vp - r.v_xp * pqx;
                body.cxl = -r.v_xp * pix;
                if Z3 {
                    ai -= r.v_zp * ptz;
                    di -= r.v_zp * ptu;
                    body.czl = -r.v_zp * piz;
                }
            }
            body.cxu = 0.0;
            if has_up(i) {
                ci = -r.v_vn - r.v_xn * qqx;
                body.cxu = -r.v_xn * qix;
                if Z3 {
                    ci -= r.v_z * body.tu;
                }
            }
            growth = growth.fmax(ai.abs()).fmax(di.abs()).fmax(ci.abs());
            if i == m {
                // the border row (cyclic)
                (hb, ab, db) = (ci, ai, di);
                break;
            }
            let piv = if i == 0 { di } else { di - ai * w_prev };
            growth = growth.fmax(piv.abs());
            if piv == 0.0 || !piv.is_finite() {
                return false;
            }
            body.a = ai;
            body.ipiv = 1.0 / piv;
            if cyc {
                let mut e = if i == 0 { ai } else { -ai * g_prev };
                if i + 1 == m {
                    e += ci;
                }
                body.g = e * body.ipiv;
            }
            body.w = if i + 1 < m { ci * body.ipiv } else { 0.0 };
            w_prev = body.w;
            g_prev = body.g;
        }
        if cyc {
            // border row: h_j v_j + s v_{n−1}, eliminated against rows j < m
            let mut s = db;
            let mut h = hb;
            for (j, body) in self.bodies[..m].iter_mut().enumerate() {
                if j + 1 == m {
                    h += ab;
                }
                body.h = h;
                s -= h * body.g;
                h = -h * body.w;
            }
            growth = growth.fmax(s.abs());
            if s == 0.0 || !s.is_finite() {
                return false;
            }
            self.sinv = 1.0 / s;
        }
        growth.is_finite() && growth <= GROWTH_LIMIT * scale
    }
}

/// The larger of two floats as one `maxsd`: `a` unless `b > a`. Unlike
/// [`f64::max`] (a NaN check and a blend) a NaN `a` is kept; in
/// [`Condensed::factor_b`] the accumulators start from a finite value, so a
/// NaN entry is ignored as by `f64::max` (its pivot then fails the finiteness
/// test), and the scale and growth of finite entries are the same numbers.
trait FastMax {
    fn fmax(self, b: f64) -> f64;
}

impl FastMax for f64 {
    #[inline(always)]
    fn fmax(self, b: f64) -> f64 {
        if b > self {
            b
        } else {
            self
        }
    }
}

/// The chain entries of the block store `a` into `rows` (the entries of
/// neighbours an open chain does not have as zero); `false` if an entry
/// outside the chain's pattern does not vanish (a NaN does not vanish).
fn chain_rows<const B: usize>(a: &BlockTridiagonal, cyc: bool, rows: &mut [ChainRow]) -> bool {
    let n = rows.len();
    let z3 = B == 3;
    for (i, r) in rows.iter_mut().enumerate() {
        let d = &a.diagonal_block(i)[..B * B];
        let u = &a.upper_block(i)[..B * B];
        let l = &a.lower_block(i)[..B * B];
        let up = cyc || i + 1 < n;
        let lo = cyc || i > 0;
        // entries that must vanish: row x only (x_i, v_i); row z only
        // (v_i, z_i, v_{i+1}); row v not z_{i+1}
        let mut off = 0.0;
        if up {
            off += u[..B].iter().map(|e| e.abs()).sum::<f64>();
        }
        if lo {
            off += l[..B].iter().map(|e| e.abs()).sum::<f64>();
        }
        if z3 {
            off += d[2].abs() + d[6].abs();
            if lo {
                off += l[6].abs() + l[7].abs() + l[8].abs();
            }
            if up {
                off += u[5].abs() + u[6].abs() + u[8].abs();
            }
        }
        if off != 0.0 {
            return false;
        }
        *r = ChainRow {
            x_x: d[0],
            x_v: d[1],
            v_x: d[B],
            v_v: d[B + 1],
            ..ChainRow::default()
        };
        if up {
            r.v_xn = u[B];
            r.v_vn = u[B + 1];
        }
        if lo {
            r.v_xp = l[B];
            r.v_vp = l[B + 1];
        }
        if z3 {
            r.v_z = d[5];
            r.z_v = d[7];
            r.z_z = d[8];
            if up {
                r.z_vn = u[7];
            }
            if lo {
                r.v_zp = l[5];
            }
        }
    }
    true
}

impl Condensed {
    /// Solves `(σ I − A) x = r` in place with the last successful factors
    /// (`x.len()` is the dimension).
    pub(crate) fn solve(&self, x: &mut [f64]) {
        match self.b {
            2 => self.solve_b::<2>(x),
            _ => self.solve_b::<3>(x),
        }
    }

    fn solve_b<const B: usize>(&self, x: &mut [f64]) {
        let (xs, _) = x.as_chunks_mut::<B>();
        let n = self.bodies.len().min(xs.len());
        if n == 0 {
            return;
        }
        let z3 = B == 3;
        let cyc = self.cyclic;
        let m = if cyc { n - 1 } else { n };
        // reduced right-hand side of velocity row i (reads the x and z slots
        // of bodies i − 1, i, i + 1, which stay untouched until the end)
        let reduce = |xs: &[[f64; B]], i: usize, b: &Body| {
            let (p, q) = (
                if i == 0 { n - 1 } else { i - 1 },
                if i + 1 == n { 0 } else { i + 1 },
            );
            let mut r = xs[i][1] - b.cx0 * xs[i][0] - b.cxu * xs[q][0] - b.cxl * xs[p][0];
            if z3 {
                r -= b.cz0 * xs[i][B - 1] + b.czl * xs[p][B - 1];
            }
            r
        };
        // forward: y_i = (r_i − a_i y_{i−1}) / piv_i; border Σ h_j y_j
        let mut y_prev = 0.0;
        let mut hy = 0.0;
        for (i, b) in self.bodies[..m].iter().enumerate() {
            let y = (reduce(xs, i, b) - b.a * y_prev) * b.ipiv;
            hy += b.h * y;
            // the x slot still holds r_x: y goes into the v slot
            xs[i][1] = y;
            y_prev = y;
        }
        let vb = if cyc {
            let r = reduce(xs, n - 1, &self.bodies[n - 1]);
            (r - hy) * self.sinv
        } else {
            0.0
        };
        // backward: v_i = y_i − w_i v_{i+1} − g_i v_B, then x_i and z_i
        let mut v_next = vb;
        for (i, b) in self.bodies[..m].iter().enumerate().rev() {
            let v = xs[i][1] - b.w * v_next - b.g * vb;
            let xi = &mut xs[i];
            xi[1] = v;
            xi[0] = b.ix * xi[0] + b.qx * v;
            if z3 {
                // v_{i+1}: the border v_{n−1} for i = m − 1 (cyclic), none (open)
                let vn = if i + 1 < m || cyc { v_next } else { 0.0 };
                xi[B - 1] = b.iz * xi[B - 1] + b.tz * v + b.tu * vn;
            }
            v_next = v;
        }
        if cyc {
            let b = &self.bodies[n - 1];
            let v0 = xs[0][1];
            let xi = &mut xs[n - 1];
            xi[1] = vb;
            xi[0] = b.ix * xi[0] + b.qx * vb;
            if z3 {
                xi[B - 1] = b.iz * xi[B - 1] + b.tz * vb + b.tu * v0;
            }
        }
    }

    /// Solves `(σ I − A) X = R` in place for `W` right-hand sides stored
    /// interleaved (entry `r` of right-hand side `c` at `x[r W + c]`,
    /// `x.len()` is `W` times the dimension). Every right-hand side goes
    /// through the same operations in the same order as in [`Self::solve`]
    /// (bit-identical results); the `W` independent recurrences run side by
    /// side in the inner loops, so they vectorise and overlap.
    pub(crate) fn solve_interleaved<const W: usize>(&self, x: &mut [f64]) {
        match self.b {
            2 => self.solve_interleaved_b::<2, W>(x),
            _ => self.solve_interleaved_b::<3, W>(x),
        }
    }

    fn solve_interleaved_b<const B: usize, const W: usize>(&self, x: &mut [f64]) {
        let n = self.bodies.len().min(x.len() / (B * W));
        if n == 0 {
            return;
        }
        let z3 = B == 3;
        let cyc = self.cyclic;
        let m = if cyc { n - 1 } else { n };
        // entry `r` of body `i`, all W right-hand sides
        let at = |i: usize, r: usize| (i * B + r) * W;
        let row = |x: &[f64], i: usize, r: usize| -> [f64; W] {
            let mut a = [0.0; W];
            a.copy_from_slice(&x[at(i, r)..at(i, r) + W]);
            a
        };
        // reduced right-hand sides of velocity row i, as in `solve_b`
        let reduce = |x: &[f64], i: usize, b: &Body| -> [f64; W] {
            let (p, q) = (
                if i == 0 { n - 1 } else { i - 1 },
                if i + 1 == n { 0 } else { i + 1 },
            );
            let (v, xi, xq, xp) = (row(x, i, 1), row(x, i, 0), row(x, q, 0), row(x, p, 0));
            let mut r = [0.0; W];
            for c in 0..W {
                r[c] = v[c] - b.cx0 * xi[c] - b.cxu * xq[c] - b.cxl * xp[c];
            }
            if z3 {
                let (zi, zp) = (row(x, i, B - 1), row(x, p, B - 1));
                for c in 0..W {
                    r[c] -= b.cz0 * zi[c] + b.czl * zp[c];
                }
            }
            r
        };
        // forward: y_i = (r_i − a_i y_{i−1}) / piv_i; border Σ h_j y_j
        let mut y_prev = [0.0; W];
        let mut hy = [0.0; W];
        for (i, b) in self.bodies[..m].iter().enumerate() {
            let r = reduce(x, i, b);
            let mut y = [0.0; W];
            for c in 0..W {
                y[c] = (r[c] - b.a * y_prev[c]) * b.ipiv;
                hy[c] += b.h * y[c];
            }
            x[at(i, 1)..at(i, 1) + W].copy_from_slice(&y);
            y_prev = y;
        }
        let mut vb = [0.0; W];
        if cyc {
            let r = reduce(x, n - 1, &self.bodies[n - 1]);
            for c in 0..W {
                vb[c] = (r[c] - hy[c]) * self.sinv;
            }
        }
        // backward: v_i = y_i − w_i v_{i+1} − g_i v_B, then x_i and z_i
        let mut v_next = vb;
        for (i, b) in self.bodies[..m].iter().enumerate().rev() {
            let y = row(x, i, 1);
            let mut v = [0.0; W];
            for c in 0..W {
                v[c] = y[c] - b.w * v_next[c] - b.g * vb[c];
            }
            x[at(i, 1)..at(i, 1) + W].copy_from_slice(&v);
            let xs = &mut x[at(i, 0)..at(i, 0) + W];
            for c in 0..W {
                xs[c] = b.ix * xs[c] + b.qx * v[c];
            }
            if z3 {
                let vn = if i + 1 < m || cyc { v_next } else { [0.0; W] };
                let zs = &mut x[at(i, B - 1)..at(i, B - 1) + W];
                for c in 0..W {
                    zs[c] = b.iz * zs[c] + b.tz * v[c] + b.tu * vn[c];
                }
            }
            v_next = v;
        }
        if cyc {
            let b = &self.bodies[n - 1];
            let v0 = row(x, 0, 1);
            x[at(n - 1, 1)..at(n - 1, 1) + W].copy_from_slice(&vb);
            let xs = &mut x[at(n - 1, 0)..at(n - 1, 0) + W];
            for c in 0..W {
                xs[c] = b.ix * xs[c] + b.qx * vb[c];
            }
            if z3 {
                let zs = &mut x[at(n - 1, B - 1)..at(n - 1, B - 1) + W];
                for c in 0..W {
                    zs[c] = b.iz * zs[c] + b.tz * vb[c] + b.tu * v0[c];
                }
            }
        }
    }
}

//! The Delassus operator of a banded structure (a chain or ring of bodies,
//! each contact between neighbours) applied in `O(N)`, never formed.
//!
//! For a ring, `W = M + hθC + h²θ²K` is cyclic-tridiagonal and every contact
//! row `w_jᵀ` of `H` touches one dof and its neighbours, so
//!
//! * `u = u_free − G P = u_free − H W⁻¹ Hᵀ P` costs one `O(N)` solve with the
//!   block-(cyclic-)tridiagonal LU of `W`;
//! * the Newton system of a fixed mode set, `(diag(α) G + diag(β)) δP = r`
//!   (stick rows `α = −1`, `β = −ε`; slip rows `α = h N g′`, `β = 1`), is the
//!   Schur complement of the saddle-point system
//!
//! ```text
//!   [ W        −Hᵀ     ] [ y  ]   [ 0 ]
//!   [ diag(α)H diag(β) ] [ δP ] = [ r ]        (MJ-9)
//! ```
//!
//! whose unknowns, ordered per body (`y_i`, then the impulses of the contacts
//! anchored at body `i`), make it block-(cyclic-)tridiagonal again with
//! blocks `1 + c` (`c` contacts per body, padded with dummy rows `δP = 0`),
//! so it is factored by [`BlockTridiagonalLu`] in `O(N)`.
//!
//! Only the diagonal `G_jj` and the uniqueness bound (MJ-8) need `G` itself.
//! `G_jj = Σ_{a,b} w_ja w_jb (W⁻¹)_ab` needs the entries of `W⁻¹` between
//! dofs of one contact only — neighbours of its anchor, so at most two
//! apart (a three-dof contact `{i−1, i, i+1}` pairs `i − 1` with `i + 1`):
//! the selected inversion of the symmetric
//! tridiagonal part `T = L D Lᵀ` (Takahashi's recurrence,
//! `Z_{i,i+1} = −l_i Z_{i+1,i+1}`, `Z_ii = 1/d_i + l_i² Z_{i+1,i+1}`, with
//! `l_i = T_{i,i+1}/d_i`, and one step further `Z_{i,i+2} = −l_i Z_{i+1,i+2}`;
//! pairs across a ring's corner from the columns `T⁻¹ e_0`, `T⁻¹ e_{n−1}`),
//! corrected for the two corner entries `c` of a
//! ring by the Sherman–Morrison–Woodbury formula
//! `W⁻¹ = Z − Z U (C⁻¹ + UᵀZU)⁻¹ UᵀZ`, `U = [e_0, e_{n−1}]`,
//! `C = [[0, c], [c, 0]]` (two more tridiagonal solves): `O(N)` in all
//! ([`Ring::diagonal_fast`]). The columns of `G` (`O(N)` each,
//! [`Ring::column`]) serve the exact uniqueness eigenvalue up to 256
//! contacts and a fallback.

use nalgebra::DMatrix;

use super::relay::Delassus;
use crate::integrate::BlockTridiagonalLu;
use crate::system::BlockTridiagonal;

/// Largest block of the saddle-point system (one dof and its contacts).
const MAX_BLOCK: usize = 4;

/// The `O(N)` Delassus operator of a banded structure.
#[derive(Debug, Clone)]
pub(crate) struct Ring {
    n: usize,
    /// Block size of (MJ-9): `1 + c`.
    bs: usize,
    /// Factors of `W` (block size 1).
    w_lu: BlockTridiagonalLu,
    /// Rows of `H`: `(dof, weight)` per contact.
    rows: Vec<Vec<(usize, f64)>>,
    /// Position of contact `j`'s impulse in the unknowns of (MJ-9).
    slot: Vec<usize>,
    /// `−` the matrix of (MJ-9) (the LU factors `σI − A` with `σ = 0`).
    kkt: BlockTridiagonal,
    kkt_lu: BlockTridiagonalLu,
    /// `G_jj`.
    diag: Vec<f64>,
    /// `W_ii`.
    w_diag: Vec<f64>,
    /// `W_{i,i+1}` (`n − 1` entries).
    w_off: Vec<f64>,
    /// `W_{0,n−1}` of a ring (0 on a chain).
    w_corner: f64,
    /// `n`-vector workspace.
    y: Vec<f64>,
    /// `W⁻¹Hᵀp` of the `p` of the last [`Delassus::velocities`] or
    /// [`Delassus::shift_velocities`] call.
    yp: Vec<f64>,
    /// `y = W⁻¹HᵀδP` of the last [`Delassus::solve_rows`] (MJ-9).
    y_step: Vec<f64>,
    /// Workspace of (MJ-9).
    z: Vec<f64>,
    /// Bodies a local solve of (MJ-9) keeps on each side of an active
    /// contact's anchor (beyond them `y = 0`): `d` with
    /// `ρ^d / (1 − ρ) ≤ 10⁻¹⁷`, `ρ < 1` the largest off-diagonal row sum of
    /// `W` over its diagonal (the entries of `W⁻¹` at distance `d` are at
    /// most `ρ^d / (1 − ρ)` of the diagonal: Neumann series of the Jacobi
    /// splitting). 0: no local solves (`W` not diagonally dominant, or the
    /// halo longer than `n / 8`).
    halo: usize,
    /// Bodies of the segments of a local solve.
    body_on: Vec<bool>,
    /// Block Thomas workspace of a local solve: `D_k⁻¹ U_k` (b² per body)
    /// and the forward-substituted right-hand side (b per body).
    t_c: Vec<f64>,
    t_x: Vec<f64>,
}

/// Bodies a local solve keeps beyond an active contact's anchor (see
/// [`Ring`]'s `halo`), from the rows of `W`.
fn local_halo(w: &DMatrix<f64>, n: usize) -> usize {
    let mut rho: f64 = 0.0;
    for i in 0..n {
        let d = w[(i, i)];
        let off: f64 = (0..n).filter(|&k| k != i).map(|k| w[(i, k)].abs()).sum();
        if d.is_nan() || d <= 0.0 {
            return 0;
        }
        rho = rho.max(off / d);
    }
    if rho.is_nan() || rho >= 0.5 {
        return 0;
    }
    let d = if rho == 0.0 {
        1.0
    } else {
        ((1e-17 * (1.0 - rho)).ln() / rho.ln()).ceil().max(1.0)
    };
    if d > (n / 8) as f64 {
        0
    } else {
        d as usize
    }
}

/// Solves `a x = r` for the `b × b` row-major `a` and `cols` right-hand
/// columns `r` (row-major `b × cols`) by Gaussian elimination with partial
/// pivoting, in place (`r` becomes `x`); `false` on a zero or non-finite pivot.
fn small_solve(b: usize, a: &mut [f64], r: &mut [f64], cols: usize) -> bool {
    for k in 0..b {
        let mut piv = k;
        for i in k + 1..b {
            if a[i * b + k].abs() > a[piv * b + k].abs() {
                piv = i;
            }
        }
        let pk = a[piv * b + k];
        if pk == 0.0 || !pk.is_finite() {
            return false;
        }
        if piv != k {
            for c in 0..b {
                a.swap(k * b + c, piv * b + c);
            }
            for c in 0..cols {
                r.swap(k * cols + c, piv * cols + c);
            }
        }
        for i in k + 1..b {
            let f = a[i * b + k] / pk;
            if f == 0.0 {
                continue;
            }
            for c in k..b {
                a[i * b + c] -= f * a[k * b + c];
            }
            for c in 0..cols {
                r[i * cols + c] -= f * r[k * cols + c];
            }
        }
    }
    for k in (0..b).rev() {
        for c in 0..cols {
            let mut acc = r[k * cols + c];
            for j in k + 1..b {
                acc -= a[k * b + j] * r[j * cols + c];
            }
            r[k * cols + c] = acc / a[k * b + k];
        }
    }
    true
}

/// Cyclic distance of dofs `i`, `k` on a ring of `n` (plain distance if `n < 3`).
fn dist(i: usize, k: usize, n: usize) -> usize {
    let d = i.abs_diff(k);
    if n >= 3 {
        d.min(n - d)
    } else {
        d
    }
}

impl Ring {
    /// The banded form of `W` and `H`, if the structure has one: every
    /// nonzero `(i, k)` of `W` with `|i − k| ≤ 1` (cyclically), every contact
    /// anchored at a dof all its dofs are neighbours of, at most 3 contacts
    /// per anchor, `W` symmetric. `None` otherwise, or if the block
    /// elimination of `W` is unreliable (growth, [`crate::integrate::GROWTH_LIMIT`]).
    pub(crate) fn detect(w: &DMatrix<f64>, directions: &[Vec<(usize, f64)>]) -> Option<Self> {
        let n = w.nrows();
        if n == 0 || directions.is_empty() {
            return None;
        }
        let mut cyclic = false;
        for k in 0..n {
            for i in 0..n {
                let a = w[(i, k)];
                if a == 0.0 {
                    continue;
                }
                if a != w[(k, i)] || dist(i, k, n) > 1 {
                    return None;
                }
                if i.abs_diff(k) > 1 {
                    cyclic = true;
                }
            }
        }
        // rows of H (duplicate dofs merged) and anchors
        let mut rows = Vec::with_capacity(directions.len());
        let mut anchor = Vec::with_capacity(directions.len());
        let mut per = vec![0usize; n];
        for d in directions {
            let mut row: Vec<(usize, f64)> = Vec::with_capacity(d.len());
            for &(i, wt) in d {
                if i >= n {
                    return None;
                }
                match row.iter_mut().find(|e| e.0 == i) {
                    Some(e) => e.1 += wt,
                    None => row.push((i, wt)),
                }
            }
            row.retain(|e| e.1 != 0.0);
            // anchor: a dof of the contact (nonzero weight, so the diagonal
            // block of (MJ-9) is regular) all of whose dofs are neighbours;
            // the least loaded one
            let a = row
                .iter()
                .map(|e| e.0)
                .filter(|&a| row.iter().all(|e| dist(e.0, a, n) <= 1))
                .min_by_key(|&a| per[a])?;
            for e in &row {
                if e.0.abs_diff(a) > 1 {
                    cyclic = true;
                }
            }
            per[a] += 1;
            rows.push(row);
            anchor.push(a);
        }
        let c = per.iter().copied().max().unwrap_or(0);
        let bs = 1 + c;
        if bs > MAX_BLOCK || (cyclic && n < 3) {
            return None;
        }
        // factors of W
        let mut wb = BlockTridiagonal::new(1, n, cyclic).ok()?;
        for k in 0..n {
            for i in 0..n {
                let a = w[(i, k)];
                if a != 0.0 {
                    *wb.entry_mut(i, k)? = -a;
                }
            }
        }
        let mut w_lu = BlockTridiagonalLu::new(wb.structure()).ok()?;
        w_lu.factor_shifted(0.0, &wb).ok()?;
        // the constant part of (MJ-9), negated: W and −Hᵀ; dummy rows
        let mut kkt = BlockTridiagonal::new(bs, n, cyclic).ok()?;
        for k in 0..n {
            for i in 0..n {
                let a = w[(i, k)];
                if a != 0.0 {
                    *kkt.entry_mut(bs * i, bs * k)? = -a;
                }
            }
        }
        let mut used = vec![0usize; n];
        let mut slot = Vec::with_capacity(rows.len());
        for (j, row) in rows.iter().enumerate() {
            let a = anchor[j];
            let s = bs * a + 1 + used[a];
            used[a] += 1;
            slot.push(s);
            for &(i, wt) in row {
                *kkt.entry_mut(bs * i, s)? = wt;
            }
        }
        for (a, &u) in used.iter().enumerate() {
            for r in u..c {
                let s = bs * a + 1 + r;
                *kkt.entry_mut(s, s)? = -1.0;
            }
        }
        let kkt_lu = BlockTridiagonalLu::new(kkt.structure()).ok()?;
        let m = rows.len();
        let w_diag = (0..n).map(|i| w[(i, i)]).collect();
        let w_off = (0..n.saturating_sub(1)).map(|i| w[(i, i + 1)]).collect();
        let w_corner = if cyclic { w[(0, n - 1)] } else { 0.0 };
        let halo = local_halo(w, n);
        Some(Self {
            n,
            bs,
            w_lu,
            rows,
            slot,
            kkt,
            kkt_lu,
            diag: vec![0.0; m],
            w_diag,
            w_off,
            w_corner,
            y: vec![0.0; n],
            yp: vec![0.0; n],
            y_step: vec![0.0; n],
            z: vec![0.0; bs * n],
            halo,
            body_on: vec![false; n],
            t_c: vec![0.0; bs * bs * n],
            t_x: vec![0.0; bs * n],
        })
    }

    /// Column `j` of `G` (`O(N)`); records `G_jj` (the set-up calls this
    /// for every `j` before the first step).
    pub(crate) fn column(&mut self, j: usize, out: &mut [f64]) {
        self.y.fill(0.0);
        for &(i, wt) in &self.rows[j] {
            self.y[i] += wt;
        }
        self.w_lu.solve_in_place(&mut self.y);
        for (o, row) in out.iter_mut().zip(&self.rows) {
            *o = row.iter().map(|&(i, wt)| wt * self.y[i]).sum();
        }
        self.diag[j] = out[j];
    }

    /// `G_jj` of every contact in `O(N)` (module docs: selected inversion of
    /// the tridiagonal part, Woodbury for the ring's corners), recorded for
    /// [`Delassus::diag`]. `false` (nothing recorded) if a pivot of the
    /// `L D Lᵀ` elimination is not positive or the result not finite:
    /// then [`Self::column`] gives the diagonal.
    pub(crate) fn diagonal_fast(&mut self) -> bool {
        let n = self.n;
        // pivots d_i and multipliers l_i of T = L D Lᵀ
        let mut d = vec![0.0; n];
        let mut l = vec![0.0; n];
        for i in 0..n {
            let prev = if i > 0 {
                self.w_off[i - 1] * l[i - 1]
            } else {
                0.0
            };
            d[i] = self.w_diag[i] - prev;
            if !(d[i] > 0.0 && d[i].is_finite()) {
                return false;
            }
            if i + 1 < n {
                l[i] = self.w_off[i] / d[i];
            }
        }
        // Takahashi: Z_ii and Z_{i,i+1} of Z = T⁻¹
        let mut z_ii = vec![0.0; n];
        let mut z_up = vec![0.0; n];
        z_ii[n - 1] = 1.0 / d[n - 1];
        for i in (0..n.saturating_sub(1)).rev() {
            z_up[i] = -l[i] * z_ii[i + 1];
            z_ii[i] = 1.0 / d[i] + l[i] * l[i] * z_ii[i + 1];
        }
        // T⁻¹ e_0 and T⁻¹ e_{n−1} for the corners
        let solve_t = |rhs: &mut [f64]| {
            for i in 1..n {
                rhs[i] -= l[i - 1] * rhs[i - 1];
            }
            for i in 0..n {
                rhs[i] /= d[i];
            }
            for i in (0..n - 1).rev() {
                rhs[i] -= l[i] * rhs[i + 1];
            }
        };
        let c = self.w_corner;
        // T⁻¹ e_{n−1} and T⁻¹ e_0: the columns Z_{·,n−1} and Z_{·,0}, which hold
        // the pairs across the corner (cyclic distance 1 or 2: (0, n−1),
        // (1, n−1), (0, n−2)), and the Woodbury correction
        let mut y1 = vec![0.0; n];
        y1[n - 1] = 1.0;
        solve_t(&mut y1);
        let mut y0 = vec![0.0; n];
        y0[0] = 1.0;
        solve_t(&mut y0);
        let mut s = [[0.0; 2]; 2];
        if c != 0.0 {
            // S = (C⁻¹ + UᵀZU)⁻¹, C⁻¹ = [[0, 1/c], [1/c, 0]]
            let a = [[y0[0], y1[0] + 1.0 / c], [y0[n - 1] + 1.0 / c, y1[n - 1]]];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            if !(det.is_finite() && det != 0.0) {
                return false;
            }
            s = [
                [a[1][1] / det, -a[0][1] / det],
                [-a[1][0] / det, a[0][0] / det],
            ];
        }
        // (W⁻¹)_ab for dofs a, b of one contact: neighbours of its anchor, so
        // |a − b| ≤ 2 cyclically (a three-dof contact {i−1, i, i+1} pairs
        // i − 1 with i + 1)
        let winv = |a: usize, b: usize| -> f64 {
            let (lo, hi) = (a.min(b), a.max(b));
            let zab = if lo == hi {
                z_ii[lo]
            } else if hi == lo + 1 {
                z_up[lo]
            } else if hi == lo + 2 {
                // Takahashi one further: Z_{i,i+2} = −l_i Z_{i+1,i+2}
                -l[lo] * z_up[lo + 1]
            } else if hi == n - 1 {
                // across the corner: Z_{lo,n−1} = (T⁻¹ e_{n−1})_lo
                y1[lo]
            } else if lo == 0 {
                // Z_{0,hi} = (T⁻¹ e_0)_hi
                y0[hi]
            } else {
                // not a pair of one banded contact (detect excludes it): the
                // caller falls back on the columns
                f64::NAN
            };
            if c == 0.0 {
                return zab;
            }
            let ya = [y0[a], y1[a]];
            let yb = [y0[b], y1[b]];
            let mut corr = 0.0;
            for p in 0..2 {
                for q in 0..2 {
                    corr += ya[p] * s[p][q] * yb[q];
                }
            }
            zab - corr
        };
        let mut diag = vec![0.0; self.rows.len()];
        for (j, row) in self.rows.iter().enumerate() {
            let mut g = 0.0;
            for &(a, wa) in row {
                for &(b, wb) in row {
                    g += wa * wb * winv(a, b);
                }
            }
            if !g.is_finite() {
                return false;
            }
            diag[j] = g;
        }
        self.diag = diag;
        true
    }

    /// A bound on `γ = h λ_max(D^½ G D^½)` of (MJ-8) in `O(N)`:
    /// `λ_max(D^½ H W⁻¹ Hᵀ D^½) ≤ ‖D^½H‖₂² / λ_min(W)` with
    /// `‖A‖₂² ≤ ‖A‖₁ ‖A‖_∞` and `λ_min(W) ≥ min_i (W_ii − Σ_{k≠i} |W_ik|)`
    /// (Gershgorin; `W` symmetric). `None` if that lower bound is not
    /// positive.
    pub(crate) fn gamma_bound(&self, h: f64, d: &[f64]) -> Option<f64> {
        let n = self.n;
        let mut mu = f64::INFINITY;
        for i in 0..n {
            let mut off = 0.0;
            if i > 0 {
                off += self.w_off[i - 1].abs();
            }
            if i + 1 < n {
                off += self.w_off[i].abs();
            }
            if n >= 3 && (i == 0 || i == n - 1) {
                off += self.w_corner.abs();
            }
            mu = mu.min(self.w_diag[i] - off);
        }
        if mu.is_nan() || mu <= 0.0 {
            return None;
        }
        let mut col = vec![0.0; n];
        let mut row_max: f64 = 0.0;
        for (row, &dj) in self.rows.iter().zip(d) {
            let sd = dj.sqrt();
            let mut r = 0.0;
            for &(i, wt) in row {
                col[i] += sd * wt.abs();
                r += sd * wt.abs();
            }
            row_max = row_max.max(r);
        }
        let col_max = col.iter().copied().fold(0.0, f64::max);
        Some(h * col_max * row_max / mu)
    }

    /// Solves `W x = rhs` in place (`O(N)`).
    pub(crate) fn solve_w(&self, rhs: &mut [f64]) {
        self.w_lu.solve_in_place(rhs);
    }

    /// `out = W⁻¹ Hᵀ p` (`O(N)`).
    pub(crate) fn winv_ht(&self, p: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (row, &pj) in self.rows.iter().zip(p) {
            for &(i, wt) in row {
                out[i] += wt * pj;
            }
        }
        self.w_lu.solve_in_place(out);
    }

    /// `W⁻¹Hᵀp` of the `p` of the last [`Delassus::velocities`] (or
    /// [`Delassus::shift_velocities`]) call: after
    /// a one-step solve, of its solution (the solver's last evaluation is at
    /// its final `p`), so the step's velocity update needs no further solve.
    pub(crate) fn last_winv_ht(&self) -> &[f64] {
        &self.yp
    }

    /// Dofs.
    pub(crate) fn dofs(&self) -> usize {
        self.n
    }
}

impl Delassus for Ring {
    fn diag(&self, i: usize) -> f64 {
        self.diag[i]
    }

    fn velocities(&mut self, u_free: &[f64], p: &[f64], u: &mut [f64]) {
        let mut y = std::mem::take(&mut self.yp);
        self.winv_ht(p, &mut y);
        for ((o, row), &uf) in u.iter_mut().zip(&self.rows).zip(u_free) {
            *o = uf - row.iter().map(|&(i, wt)| wt * y[i]).sum::<f64>();
        }
        self.yp = y;
    }

    fn solve_rows(&mut self, alpha: &[f64], beta: &[f64], rhs: &mut [f64]) -> bool {
        // rows of the contacts, negated: −α H_j, −β_j
        for (j, row) in self.rows.iter().enumerate() {
            let s = self.slot[j];
            for &(i, wt) in row {
                match self.kkt.entry_mut(s, self.bs * i) {
                    Some(e) => *e = -alpha[j] * wt,
                    None => return false,
                }
            }
            match self.kkt.entry_mut(s, s) {
                Some(e) => *e = -beta[j],
                None => return false,
            }
        }
        if self.kkt_lu.factor_shifted(0.0, &self.kkt).is_err() {
            return false;
        }
        self.z.fill(0.0);
        for (j, &s) in self.slot.iter().enumerate() {
            self.z[s] = rhs[j];
        }
        self.kkt_lu.solve_in_place(&mut self.z);
        for (j, &s) in self.slot.iter().enumerate() {
            rhs[j] = self.z[s];
        }
        for (y, z) in self.y_step.iter_mut().zip(self.z.iter().step_by(self.bs)) {
            *y = *z;
        }
        rhs.iter().all(|v| v.is_finite())
    }

    fn shift_velocities(&mut self, t: f64, u_free: &[f64], _p: &[f64], u: &mut [f64]) {
        // W⁻¹Hᵀ(p + t δP) = W⁻¹Hᵀp + t y
        for (a, &b) in self.yp.iter_mut().zip(&self.y_step) {
            *a += t * b;
        }
        let y = &self.yp;
        for ((o, row), &uf) in u.iter_mut().zip(&self.rows).zip(u_free) {
            *o = uf - row.iter().map(|&(i, wt)| wt * y[i]).sum::<f64>();
        }
    }

    fn has_local_solve(&self) -> bool {
        self.halo > 0
    }

    fn solve_rows_local(
        &mut self,
        alpha: &[f64],
        beta: &[f64],
        rhs: &mut [f64],
        active: &[bool],
    ) -> Option<bool> {
        let (n, bs) = (self.n, self.bs);
        if self.halo == 0 {
            return None;
        }
        let cyclic = self.kkt.is_cyclic();
        // bodies: every active contact's anchor ± (halo + 1)
        self.body_on.fill(false);
        let reach = self.halo + 1;
        for (j, _) in active.iter().enumerate().filter(|e| *e.1) {
            let a = self.slot[j] / bs;
            let (lo, hi) = if cyclic {
                (a + n - reach, a + n + reach)
            } else {
                (n + a.saturating_sub(reach), n + (a + reach).min(n - 1))
            };
            for k in lo..=hi {
                self.body_on[k % n] = true;
            }
        }
        if self.body_on.iter().filter(|&&o| o).count() > n / 2 {
            return None;
        }
        // contact rows of the segments: active ones of this Newton step,
        // the others `δP = 0`
        for (j, row) in self.rows.iter().enumerate() {
            let s = self.slot[j];
            if !self.body_on[s / bs] {
                continue;
            }
            let (a, d) = if active[j] {
                (alpha[j], beta[j])
            } else {
                (0.0, 1.0)
            };
            for &(i, wt) in row {
                // inside the structure: checked by `solve_rows` at set-up
                if let Some(e) = self.kkt.entry_mut(s, bs * i) {
                    *e = -a * wt;
                }
            }
            if let Some(e) = self.kkt.entry_mut(s, s) {
                *e = -d;
            }
        }
        // right-hand side of `kkt z = −rhs` (kkt holds − the matrix of
        // MJ-9): 0 in the rows of `W` and of dummy and inactive contacts
        for i in 0..n {
            if self.body_on[i] {
                self.z[bs * i..bs * (i + 1)].fill(0.0);
            }
        }
        for (j, &s) in self.slot.iter().enumerate() {
            if active[j] {
                self.z[s] = -rhs[j];
            }
        }
        let b2 = bs * bs;
        let mut ok = true;
        // block Thomas on every segment (a maximal run of marked bodies),
        // `y = 0` beyond its ends
        for start in 0..n {
            let prev = if start == 0 { n - 1 } else { start - 1 };
            let opens = self.body_on[start] && (!self.body_on[prev] || (!cyclic && start == 0));
            if !opens {
                continue;
            }
            let mut len = 0usize;
            while len < n && self.body_on[(start + len) % n] && (cyclic || start + len < n) {
                len += 1;
            }
            for k in 0..len {
                let i = (start + k) % n;
                let mut a = [0.0; MAX_BLOCK * MAX_BLOCK];
                let mut r = [0.0; MAX_BLOCK * (MAX_BLOCK + 1)];
                let cols = bs + 1;
                a[..b2].copy_from_slice(self.kkt.diagonal_block(i));
                let up = self.kkt.upper_block(i);
                for row in 0..bs {
                    for c in 0..bs {
                        r[row * cols + c] = if k + 1 < len { up[row * bs + c] } else { 0.0 };
                    }
                    r[row * cols + bs] = self.z[bs * i + row];
                }
                if k > 0 {
                    // D_k = A_k − L_k C_{k−1}, r_k −= L_k x_{k−1}
                    let lw = self.kkt.lower_block(i);
                    let c_prev = &self.t_c[(k - 1) * b2..k * b2];
                    let x_prev = &self.t_x[(k - 1) * bs..k * bs];
                    for row in 0..bs {
                        for t in 0..bs {
                            let l = lw[row * bs + t];
                            if l == 0.0 {
                                continue;
                            }
                            for c in 0..bs {
                                a[row * bs + c] -= l * c_prev[t * bs + c];
                            }
                            r[row * cols + bs] -= l * x_prev[t];
                        }
                    }
                }
                if !small_solve(bs, &mut a[..b2], &mut r[..bs * cols], cols) {
                    ok = false;
                    break;
                }
                for row in 0..bs {
                    for c in 0..bs {
                        self.t_c[k * b2 + row * bs + c] = r[row * cols + c];
                    }
                    self.t_x[k * bs + row] = r[row * cols + bs];
                }
            }
            if !ok {
                break;
            }
            // back substitution: z_k = x_k − C_k z_{k+1}
            for k in (0..len).rev() {
                let i = (start + k) % n;
                for row in 0..bs {
                    let mut v = self.t_x[k * bs + row];
                    if k + 1 < len {
                        let inext = (start + k + 1) % n;
                        for c in 0..bs {
                            v -= self.t_c[k * b2 + row * bs + c] * self.z[bs * inext + c];
                        }
                    }
                    self.z[bs * i + row] = v;
                }
            }
        }
        if !ok {
            return Some(false);
        }
        for (i, y) in self.y_step.iter_mut().enumerate() {
            *y = if self.body_on[i] { self.z[bs * i] } else { 0.0 };
        }
        for (j, &s) in self.slot.iter().enumerate() {
            rhs[j] = if active[j] { self.z[s] } else { 0.0 };
        }
        Some(rhs.iter().all(|v| v.is_finite()))
    }

    fn offdiag_dot(&mut self, i: usize, p: &[f64]) -> f64 {
        // O(N) per call: the Gauss–Seidel fallback costs O(N²) per sweep here
        let mut y = std::mem::take(&mut self.y);
        self.winv_ht(p, &mut y);
        let gi: f64 = self.rows[i].iter().map(|&(d, wt)| wt * y[d]).sum();
        self.y = y;
        gi - self.diag[i] * p[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `G_jj` by the `O(N)` selected inversion equals the column-by-column
    /// `G` (an independent computation: one `W` solve per column), on a ring
    /// with corner stiffness, a ring whose corner lies only in a contact,
    /// and a chain.
    #[test]
    fn fast_diagonal_equals_columns() {
        for (n, corner) in [(7usize, -0.3), (9, 0.0), (3, -0.2), (8, f64::NAN)] {
            let chain = corner.is_nan();
            let mut w = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                w[(i, i)] = 2.0 + 0.1 * i as f64;
                if i + 1 < n {
                    let e = -0.4 - 0.05 * i as f64;
                    w[(i, i + 1)] = e;
                    w[(i + 1, i)] = e;
                }
            }
            if !chain {
                w[(0, n - 1)] = corner;
                w[(n - 1, 0)] = corner;
            }
            let contacts = if chain { n - 1 } else { n };
            let dirs: Vec<Vec<(usize, f64)>> = (0..contacts)
                .map(|j| vec![(j, 1.0), ((j + 1) % n, -0.5 - 0.1 * j as f64)])
                .collect();
            let mut ring = Ring::detect(&w, &dirs).expect("banded");
            let mut col = vec![0.0; contacts];
            let mut by_columns = vec![0.0; contacts];
            for (j, g) in by_columns.iter_mut().enumerate() {
                ring.column(j, &mut col);
                *g = col[j];
            }
            assert!(ring.diagonal_fast());
            for (j, &g) in by_columns.iter().enumerate() {
                let fast = ring.diag(j);
                assert!(
                    (fast - g).abs() <= 1e-13 * g.abs(),
                    "n {n}, j {j}: {fast} vs {g}"
                );
            }
            // the O(N) bound lies above the exact γ (every column, symmetric G)
            let d: Vec<f64> = (0..contacts).map(|j| 1.0 + 0.2 * j as f64).collect();
            let mut g = DMatrix::<f64>::zeros(contacts, contacts);
            for j in 0..contacts {
                ring.column(j, &mut col);
                for i in 0..contacts {
                    g[(i, j)] = 0.1 * (d[i] * d[j]).sqrt() * col[i];
                }
            }
            let sym = 0.5 * (&g + g.transpose());
            let exact = sym.symmetric_eigenvalues().max();
            let bound = ring.gamma_bound(0.1, &d).expect("W diagonally dominant");
            assert!(bound >= exact * (1.0 - 1e-12), "{bound} < {exact}");
        }
    }

    /// A symmetric, diagonally dominant (cyclic-)tridiagonal `W` of `n`
    /// dofs with unequal entries; corner `corner` (0 for a chain).
    fn banded_w(n: usize, corner: f64) -> DMatrix<f64> {
        let mut w = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            w[(i, i)] = 2.2 + 0.13 * (i % 5) as f64;
            if i + 1 < n {
                let e = -0.35 - 0.07 * (i % 3) as f64;
                w[(i, i + 1)] = e;
                w[(i + 1, i)] = e;
            }
        }
        if corner != 0.0 {
            w[(0, n - 1)] += corner;
            w[(n - 1, 0)] += corner;
        }
        w
    }

    /// `G = H W⁻¹ Hᵀ` formed dense from `W⁻¹` by nalgebra's LU: the oracle,
    /// independent of the banded factorisation, the selected inversion and
    /// the Woodbury correction.
    fn dense_g(w: &DMatrix<f64>, dirs: &[Vec<(usize, f64)>]) -> DMatrix<f64> {
        let n = w.nrows();
        let winv = w.clone().lu().try_inverse().expect("W regular");
        let mut hm = DMatrix::<f64>::zeros(dirs.len(), n);
        for (j, d) in dirs.iter().enumerate() {
            for &(i, wt) in d {
                hm[(j, i)] += wt;
            }
        }
        &hm * winv * hm.transpose()
    }

    /// The fast diagonal, every column and the `O(N)` bound on `γ` against
    /// the dense `G`, on rings and chains whose contacts join dofs one
    /// apart, two apart through a middle dof (three-dof contacts
    /// `{i−1, i, i+1}`, e.g. a node between two blades, also across the
    /// ring's corner on both sides), and mixed.
    #[test]
    fn fast_diagonal_and_columns_equal_dense_g_for_one_and_two_apart_contacts() {
        // contact j of n dofs: 2-dof (j, j+1), or 3-dof centred on j
        let two = |n: usize, j: usize| vec![(j, -1.0), ((j + 1) % n, 1.0 + 0.1 * (j % 4) as f64)];
        let three = |n: usize, j: usize| {
            vec![
                ((j + n - 1) % n, 0.5 + 0.05 * (j % 3) as f64),
                (j, -1.0),
                ((j + 1) % n, 0.7 - 0.1 * (j % 2) as f64),
            ]
        };
        // (label, n, corner of W, contacts)
        type Case = (&'static str, usize, f64, Vec<Vec<(usize, f64)>>);
        let mut cases: Vec<Case> = Vec::new();
        for (n, corner) in [(9usize, -0.3), (9, 0.0), (4, -0.25), (5, 0.0), (3, -0.2)] {
            cases.push(("one apart", n, corner, (0..n).map(|j| two(n, j)).collect()));
            cases.push((
                "two apart",
                n,
                corner,
                (0..n).map(|j| three(n, j)).collect(),
            ));
            cases.push((
                "mixed",
                n,
                corner,
                (0..n)
                    .map(|j| if j % 2 == 0 { three(n, j) } else { two(n, j) })
                    .collect(),
            ));
        }
        // a chain with 3-dof contacts inside only, and two contacts per anchor
        let n = 8;
        cases.push((
            "chain, two apart",
            n,
            0.0,
            (1..n - 1).map(|j| three(n, j)).collect(),
        ));
        let mut both: Vec<Vec<(usize, f64)>> = (1..n - 1).map(|j| three(n, j)).collect();
        both.extend((0..n - 1).map(|j| two(n, j)));
        cases.push(("chain, mixed, two per anchor", n, 0.0, both));
        // a long ring: the corner far from most contacts
        let n = 40;
        cases.push((
            "long ring, mixed",
            n,
            -0.4,
            (0..n)
                .map(|j| if j % 3 == 0 { three(n, j) } else { two(n, j) })
                .collect(),
        ));
        for (label, n, corner, dirs) in cases {
            let w = banded_w(n, corner);
            let g = dense_g(&w, &dirs);
            let m = dirs.len();
            let mut ring = Ring::detect(&w, &dirs).expect("banded");
            let big = g.amax();
            let mut col = vec![0.0; m];
            for j in 0..m {
                ring.column(j, &mut col);
                for i in 0..m {
                    assert!(
                        (col[i] - g[(i, j)]).abs() <= 1e-12 * big,
                        "{label}, n {n}: G[{i},{j}] column {} vs dense {}",
                        col[i],
                        g[(i, j)]
                    );
                }
            }
            assert!(ring.diagonal_fast(), "{label}, n {n}");
            for j in 0..m {
                let (fast, exact) = (ring.diag(j), g[(j, j)]);
                assert!(
                    (fast - exact).abs() <= 1e-12 * exact.abs(),
                    "{label}, n {n}, corner {corner}: fast G[{j},{j}] = {fast}, dense {exact}"
                );
            }
            // the O(N) bound lies above the exact γ of the dense G
            let d: Vec<f64> = (0..m).map(|j| 0.5 + 0.3 * (j % 4) as f64).collect();
            let h = 0.05;
            let s = DMatrix::from_fn(m, m, |i, k| {
                h * (d[i] * d[k]).sqrt() * 0.5 * (g[(i, k)] + g[(k, i)])
            });
            let exact = s.symmetric_eigenvalues().max();
            let bound = ring.gamma_bound(h, &d).expect("W diagonally dominant");
            assert!(
                bound >= exact * (1.0 - 1e-12),
                "{label}, n {n}: bound {bound} < exact γ {exact}"
            );
        }
    }

    /// Contacts whose dofs lie two apart *without* the middle dof (blade
    /// `2i` to blade `2i + 2` past a node, `w = e_{2i+2} − e_{2i}`) have no
    /// anchor all their dofs neighbour: the banded form is refused (the
    /// dense path takes them), on a chain and on a ring.
    #[test]
    fn contacts_two_apart_without_the_middle_dof_are_not_banded() {
        for corner in [0.0, -0.3] {
            let n = 10;
            let w = banded_w(n, corner);
            let dirs: Vec<Vec<(usize, f64)>> = (0..n / 2 - 1)
                .map(|i| vec![(2 * i, -1.0), (2 * i + 2, 1.0)])
                .collect();
            assert!(Ring::detect(&w, &dirs).is_none());
            // an explicit zero weight on the middle dof does not anchor it either
            let dirs: Vec<Vec<(usize, f64)>> = (0..n / 2 - 1)
                .map(|i| vec![(2 * i, -1.0), (2 * i + 1, 0.0), (2 * i + 2, 1.0)])
                .collect();
            assert!(Ring::detect(&w, &dirs).is_none());
        }
    }
}

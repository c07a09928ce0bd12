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
//! Only the diagonal `G_jj` and the uniqueness bound (MJ-8) need `G` itself;
//! they are computed column by column in the set-up (`O(N²)` once).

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
    /// `n`-vector workspace.
    y: Vec<f64>,
    /// Workspace of (MJ-9).
    z: Vec<f64>,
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
        Some(Self {
            n,
            bs,
            w_lu,
            rows,
            slot,
            kkt,
            kkt_lu,
            diag: vec![0.0; m],
            y: vec![0.0; n],
            z: vec![0.0; bs * n],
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
        let mut y = std::mem::take(&mut self.y);
        self.winv_ht(p, &mut y);
        for ((o, row), &uf) in u.iter_mut().zip(&self.rows).zip(u_free) {
            *o = uf - row.iter().map(|&(i, wt)| wt * y[i]).sum::<f64>();
        }
        self.y = y;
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
        rhs.iter().all(|v| v.is_finite())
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

//! Chains of masses coupled by friction contacts: the open triplet of Fig. 3c
//! (eq. 8) and the cyclic chain of blades of Fig. 8 (eq. 12).

use nalgebra::DMatrix;

use super::structure::JacobianSink;
use super::{
    BlockTridiagonal, ChainJacobian, FrictionSystem, JacobianStructure, OdeJacobian, OdeSystem,
    OdeWindow,
};
use super::{Contact, Matrices, MechanicalSystem};
use crate::error::{finite, non_negative, positive, Error, Result};
use crate::excitation::{check_bodies, Excitation};
use crate::friction::{ContactState, FrictionLaw};

/// Whether the last body is coupled back to the first.
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::Topology;
/// let law = Arctangent::new(Stribeck::coulomb(0.3)?, 100.0)?;
/// let ring = Chain::cyclic(4, law, Zero, ChainParams::default())?;
/// assert_eq!((ring.topology(), ring.contacts()), (Topology::Cyclic, 4));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    /// `M` bodies, `M − 1` contacts (the triplet of Fig. 3c).
    Open,
    /// `N` bodies, `N` contacts, contact `N−1` joins body `N−1` and body 0
    /// (the bladed disk, eq. 12).
    Cyclic,
}

/// The uniform parameters of a chain, per unit body mass.
///
/// ```
/// use stickslip::system::ChainParams;
/// let p = ChainParams { damping: 0.01, normal_load: 0.5, coupling: 0.0 };
/// assert_eq!(p, ChainParams { normal_load: 0.5, ..ChainParams::default() });
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainParams {
    /// Viscous damping ratio `D` of each body (relative to its own natural frequency).
    pub damping: f64,
    /// Normal load per unit mass `N0/m` of every contact (`n0 = N0/A` when scaled).
    pub normal_load: f64,
    /// Linear coupling stiffness per unit mass in parallel with every contact
    /// (`κ = k_c/k` when scaled; the residual stiffness of open contacts).
    pub coupling: f64,
}

impl Default for ChainParams {
    /// `D = 0.01`, `N0/m = 1`, no linear coupling.
    fn default() -> Self {
        Self {
            damping: 0.01,
            normal_load: 1.0,
            coupling: 0.0,
        }
    }
}

/// Borrowed view of a chain's parameters: the one kernel both chain types use.
struct Kernel<'a, L> {
    laws: &'a [L],
    loads: &'a [f64],
    omega: &'a [f64],
    coupling: &'a [f64],
    damping: f64,
    stride: usize,
}

impl<L: FrictionLaw> Kernel<'_, L> {
    #[inline]
    fn bodies(&self) -> usize {
        self.omega.len()
    }
    #[inline]
    fn contacts(&self) -> usize {
        self.laws.len()
    }
    /// Bodies `(j, j+1 mod N)` joined by contact `j`.
    #[inline]
    fn ends(&self, j: usize) -> (usize, usize) {
        let b = j + 1;
        (j, if b == self.bodies() { 0 } else { b })
    }
    #[inline]
    fn contact(&self, j: usize, y: &[f64]) -> ContactState {
        let (a, b) = self.ends(j);
        let s = self.stride;
        let z = if s == 3 { y[s * j + 2] } else { 0.0 };
        ContactState::sliding(y[s * b + 1] - y[s * a + 1]).with_z(z)
    }

    /// Eq. 8 / 12 per unit mass: `ẍ_i + 2Dω_i ẋ_i + ω_i² x_i = F_i(t) + Q_i − Q_{i−1}`,
    /// `Q_j = n_j f_j + k_j (x_{j+1} − x_j)` the force of contact `j` on body `j`.
    #[inline]
    fn rhs<E: Excitation + ?Sized>(&self, exc: &E, t: f64, y: &[f64], dy: &mut [f64]) {
        if self.stride == 3 {
            self.rhs_b::<3, E>(exc, t, y, dy)
        } else {
            self.rhs_b::<2, E>(exc, t, y, dy)
        }
    }

    /// [`Self::rhs`] for `B` states per body, the state seen as one array
    /// of `B` per body (no index arithmetic and no bounds check per entry
    /// inside the loops); the same operations in the same order as the
    /// index form before it, so the same bits.
    #[inline]
    fn rhs_b<const B: usize, E: Excitation + ?Sized>(
        &self,
        exc: &E,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) {
        let nb = self.bodies();
        let ys = &y.as_chunks::<B>().0[..nb];
        let ds = &mut dy.as_chunks_mut::<B>().0[..nb];
        // excitation forces a chunk at a time through a stack buffer (no allocation)
        const CHUNK: usize = 32;
        let mut forces = [0.0; CHUNK];
        let bodies = self.omega.chunks(CHUNK).zip(ys.chunks(CHUNK));
        for (c, ((omegas, yc), dc)) in bodies.zip(ds.chunks_mut(CHUNK)).enumerate() {
            let forces = &mut forces[..omegas.len()];
            exc.forces(t, c * CHUNK, forces);
            for (((&w, yi), di), &fi) in omegas.iter().zip(yc).zip(dc).zip(&*forces) {
                let (x, v) = (yi[0], yi[1]);
                di[0] = v;
                di[1] = fi - w * w * x - 2.0 * self.damping * w * v;
                if B == 3 {
                    di[B - 1] = 0.0;
                }
            }
        }
        let contacts = self.laws.iter().zip(self.loads).zip(self.coupling);
        for (j, ((law, &n), &k)) in contacts.enumerate() {
            let b = if j + 1 == nb { 0 } else { j + 1 };
            let (ya, yb) = (&ys[j], &ys[b]);
            let z = if B == 3 { ya[B - 1] } else { 0.0 };
            let (f, zdot) =
                law.coefficient_and_rate(&ContactState::sliding(yb[1] - ya[1]).with_z(z));
            let q = n * f + k * (yb[0] - ya[0]);
            ds[j][1] += q;
            ds[b][1] -= q;
            if B == 3 {
                ds[j][B - 1] = zdot;
            }
        }
    }

    /// `∂F/∂y` into `jac` (dense or block-tridiagonal): every entry is a sum
    /// of contributions added after a zero fill, in the same order for both
    /// storages, so they hold bit-identical values.
    fn jacobian<J: JacobianSink + ?Sized>(&self, y: &[f64], jac: &mut J) {
        let s = self.stride;
        jac.zero();
        for (i, &w) in self.omega.iter().enumerate() {
            jac.add(s * i, s * i + 1, 1.0);
            jac.add(s * i + 1, s * i, -w * w);
            jac.add(s * i + 1, s * i + 1, -2.0 * self.damping * w);
        }
        for (j, law) in self.laws.iter().enumerate() {
            let (a, b) = self.ends(j);
            let p = law.partials(&self.contact(j, y));
            let (n, k) = (self.loads[j], self.coupling[j]);
            // ∂Q_j: v_rel = v_b − v_a, x_rel = x_b − x_a
            for (row, sign) in [(s * a + 1, 1.0), (s * b + 1, -1.0)] {
                jac.add(row, s * b + 1, sign * n * p.df_dv);
                jac.add(row, s * a + 1, -(sign * n * p.df_dv));
                jac.add(row, s * b, sign * k);
                jac.add(row, s * a, -(sign * k));
                if s == 3 {
                    jac.add(row, s * j + 2, sign * n * p.df_dz);
                }
            }
            if s == 3 {
                let zr = s * j + 2;
                jac.add(zr, s * b + 1, p.dzdot_dv);
                jac.add(zr, s * a + 1, -p.dzdot_dv);
                jac.add(zr, zr, p.dzdot_dz);
            }
        }
    }

    /// [`Self::jacobian`] into the block store with the block offsets written
    /// out (no index search per entry): the same entries, added in the same
    /// order, so the same bits. `jac` has this chain's block structure.
    fn jacobian_blocks(&self, y: &[f64], jac: &mut BlockTridiagonal) {
        let s = self.stride;
        let s2 = s * s;
        jac.fill_zero();
        let [diag, upper, lower] = jac.parts_mut();
        for (i, &w) in self.omega.iter().enumerate() {
            let d = &mut diag[s2 * i..s2 * (i + 1)];
            d[1] += 1.0;
            d[s] += -w * w;
            d[s + 1] += -2.0 * self.damping * w;
        }
        for (j, law) in self.laws.iter().enumerate() {
            let (a, b) = self.ends(j);
            let p = law.partials(&self.contact(j, y));
            let (n, k) = (self.loads[j], self.coupling[j]);
            // row v_a: columns of body b in block (a, b) = upper(a), of body a
            // (and z_j) in diag(a); row v_b: body b in diag(b), body a (and
            // z_j) in block (b, a) = lower(b)
            for (sign, row_blk, b_in_upper) in [(1.0, a, true), (-1.0, b, false)] {
                let at = s2 * row_blk + s;
                // (block holding body b's columns, block holding body a's)
                let (blk_b, blk_a): (&mut [f64], &mut [f64]) = if b_in_upper {
                    (&mut *upper, &mut *diag)
                } else {
                    (&mut *diag, &mut *lower)
                };
                blk_b[at + 1] += sign * n * p.df_dv;
                blk_a[at + 1] += -(sign * n * p.df_dv);
                blk_b[at] += sign * k;
                blk_a[at] += -(sign * k);
                if s == 3 {
                    // z_j is a component of body a
                    blk_a[at + 2] += sign * n * p.df_dz;
                }
            }
            if s == 3 {
                let at = s2 * a + 2 * s;
                upper[at + 1] += p.dzdot_dv;
                diag[at + 1] += -p.dzdot_dv;
                diag[at + 2] += p.dzdot_dz;
            }
        }
    }

    /// Zeroes `jac` and adds the linear blade entries of every chain row
    /// (`ẋ = v`, `v̇ = −ω² x − 2Dω v`); the rows, for the contacts to follow.
    fn linear_chain_rows<'j>(&self, jac: &'j mut ChainJacobian) -> &'j mut [super::ChainRow] {
        jac.fill_zero();
        let rows = jac.rows_mut();
        for (r, &w) in rows.iter_mut().zip(self.omega) {
            r.x_v += 1.0;
            r.v_x += -w * w;
            r.v_v += -2.0 * self.damping * w;
        }
        rows
    }

    /// [`Self::jacobian`] into the chain form (one [`super::ChainRow`] per body):
    /// the same entries as [`Self::jacobian_blocks`], added in the same order,
    /// so the same bits. `jac` has this chain's structure.
    fn jacobian_chain(&self, y: &[f64], jac: &mut ChainJacobian) {
        let s = self.stride;
        let rows = self.linear_chain_rows(jac);
        for (j, law) in self.laws.iter().enumerate() {
            let (a, b) = self.ends(j);
            let p = law.partials(&self.contact(j, y));
            let (n, k) = (self.loads[j], self.coupling[j]);
            chain_contact_rows(rows, (Some(a), Some(b)), n, k, &p, s == 3);
        }
    }

    /// [`Self::rhs`] at `(t, y)` (and at `(t₁, y)` if `later` is given) and
    /// [`Self::jacobian_chain`] at `(t, y)` in one pass over the contacts: each
    /// law evaluated once ([`FrictionLaw::coefficient_rate_and_partials`], one
    /// `exp` for LuGre's `g` and `g'`), every entry of `dy`, `dy1` and `jac`
    /// computed by the same operations in the same order as in the two
    /// functions, so the same bits.
    fn rhs_and_jacobian_chain<E: Excitation + ?Sized>(
        &self,
        exc: &E,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut ChainJacobian,
        mut later: Option<(f64, &mut [f64])>,
    ) {
        let s = self.stride;
        const CHUNK: usize = 32;
        let mut forces = [0.0; CHUNK];
        let mut forces1 = [0.0; CHUNK];
        for (c, omegas) in self.omega.chunks(CHUNK).enumerate() {
            let first = c * CHUNK;
            let m = omegas.len();
            exc.forces(t, first, &mut forces[..m]);
            if let Some((t1, _)) = &later {
                exc.forces(*t1, first, &mut forces1[..m]);
            }
            for (k, &w) in omegas.iter().enumerate() {
                let i = first + k;
                let (x, v) = (y[s * i], y[s * i + 1]);
                dy[s * i] = v;
                dy[s * i + 1] = forces[k] - w * w * x - 2.0 * self.damping * w * v;
                if s == 3 {
                    dy[s * i + 2] = 0.0;
                }
                if let Some((_, dy1)) = &mut later {
                    dy1[s * i] = v;
                    dy1[s * i + 1] = forces1[k] - w * w * x - 2.0 * self.damping * w * v;
                    if s == 3 {
                        dy1[s * i + 2] = 0.0;
                    }
                }
            }
        }
        let rows = self.linear_chain_rows(jac);
        for (j, law) in self.laws.iter().enumerate() {
            let (a, b) = self.ends(j);
            let (f, zdot, p) = law.coefficient_rate_and_partials(&self.contact(j, y));
            let (n, k) = (self.loads[j], self.coupling[j]);
            // the right-hand sides (as in `rhs`; the contacts do not depend on t)
            let q = n * f + k * (y[s * b] - y[s * a]);
            dy[s * a + 1] += q;
            dy[s * b + 1] -= q;
            if s == 3 {
                dy[s * j + 2] = zdot;
            }
            if let Some((_, dy1)) = &mut later {
                dy1[s * a + 1] += q;
                dy1[s * b + 1] -= q;
                if s == 3 {
                    dy1[s * j + 2] = zdot;
                }
            }
            // the chain form (as in `jacobian_chain`)
            chain_contact_rows(rows, (Some(a), Some(b)), n, k, &p, s == 3);
        }
    }

    /// Block-tridiagonal structure, one block per body (cyclic chains of
    /// fewer than 3 bodies are reported dense: their corner blocks coincide
    /// with the off-diagonal ones).
    fn structure(&self, cyclic: bool) -> JacobianStructure {
        let blocks = self.bodies();
        if cyclic && blocks < 3 {
            JacobianStructure::Dense
        } else {
            JacobianStructure::BlockTridiagonal {
                block: self.stride,
                blocks,
                cyclic,
            }
        }
    }

    /// Whether contact `j` exists and joins the window's local bodies
    /// `la − 1`, `la` (local index `la` of the window buffer, the left halo
    /// at 0): contact `j = first + la − 1 (mod N)`; an open chain has no
    /// contact left of body 0 and none after its last body.
    #[inline]
    fn window_contact(&self, cyclic: bool, first: usize, la: usize) -> Option<usize> {
        let nb = self.bodies();
        let j = (first + nb + la - 1) % nb; // contact j joins global bodies j, j + 1
        let exists = j < self.contacts() && !(la == 0 && !cyclic && first == 0);
        exists.then_some(j)
    }

    /// Eq. 8 / 12 on the window of the `dy.len() / stride` bodies `first,
    /// first + 1, …` (mod `N`), `y` holding the left halo body, the window
    /// and the right halo body ([`super::OdeWindow::rhs_window`]): the same
    /// forces as [`Self::rhs`] on those bodies.
    fn rhs_window<E: Excitation + ?Sized>(
        &self,
        exc: &E,
        cyclic: bool,
        t: f64,
        first: usize,
        y: &[f64],
        dy: &mut [f64],
    ) {
        let s = self.stride;
        let nb = self.bodies();
        let m = dy.len() / s;
        let omega = self.omega;
        // excitation forces a chunk at a time (no allocation), both sides of the wrap
        const CHUNK: usize = 32;
        let mut forces = [0.0; CHUNK];
        let mut c0 = 0;
        while c0 < m {
            let g0 = (first + c0) % nb;
            let len = (m - c0).min(CHUNK).min(nb - g0);
            exc.forces(t, g0, &mut forces[..len]);
            for (q, &f) in forces[..len].iter().enumerate() {
                let c = c0 + q;
                let w = omega[g0 + q];
                let (x, v) = (y[s * (c + 1)], y[s * (c + 1) + 1]);
                dy[s * c] = v;
                dy[s * c + 1] = f - w * w * x - 2.0 * self.damping * w * v;
                if s == 3 {
                    dy[s * c + 2] = 0.0;
                }
            }
            c0 += len;
        }
        // contacts: the one from the left halo to body 0, then one per body
        // (local buffer index la = c, lb = c + 1 for c = 0 ..= m)
        for la in 0..=m {
            let Some(j) = self.window_contact(cyclic, first, la) else {
                continue;
            };
            let lb = la + 1;
            let z = if s == 3 { y[s * la + 2] } else { 0.0 };
            let st = ContactState::sliding(y[s * lb + 1] - y[s * la + 1]).with_z(z);
            let (f, zdot) = self.laws[j].coefficient_and_rate(&st);
            let q = self.loads[j] * f + self.coupling[j] * (y[s * lb] - y[s * la]);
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

    /// The partials, normal load and coupling stiffness of the window
    /// contact between buffer bodies `la` and `la + 1` (`la = 0`: the left
    /// halo and the window's first body), if the contact exists.
    fn window_contact_partials(
        &self,
        cyclic: bool,
        first: usize,
        y: &[f64],
        la: usize,
    ) -> Option<(crate::friction::Partials, f64, f64)> {
        let s = self.stride;
        let j = self.window_contact(cyclic, first, la)?;
        let lb = la + 1;
        let z = if s == 3 { y[s * la + 2] } else { 0.0 };
        let st = ContactState::sliding(y[s * lb + 1] - y[s * la + 1]).with_z(z);
        Some((self.laws[j].partials(&st), self.loads[j], self.coupling[j]))
    }

    /// `dy += (∂F/∂y_halo) ẏ_halo` for the window of [`Self::rhs_window`]:
    /// the two boundary contacts' entries of the chain form towards the halo
    /// bodies (from [`chain_contact_rows`] on the contact's two rows, the ones
    /// [`Self::jacobian_window`] leaves out) times the halo rates `ydot`, laid
    /// out as `y`.
    fn window_halo_rates(
        &self,
        cyclic: bool,
        first: usize,
        y: &[f64],
        ydot: &[f64],
        dy: &mut [f64],
    ) {
        let s = self.stride;
        let bristle = s == 3;
        let m = dy.len() / s;
        for la in [0, m] {
            let Some((p, n, k)) = self.window_contact_partials(cyclic, first, y, la) else {
                continue;
            };
            // the contact's rows a (buffer body la) and b (la + 1) in full
            let mut pair = [super::ChainRow::default(); 2];
            chain_contact_rows(&mut pair, (Some(0), Some(1)), n, k, &p, bristle);
            if la == 0 {
                // left halo a, window body 0 = b: b's entries towards its previous body
                let (h, r) = (&ydot[..s], &pair[1]);
                dy[1] += r.v_xp * h[0] + r.v_vp * h[1] + if bristle { r.v_zp * h[2] } else { 0.0 };
            } else {
                // window body m − 1 = a, right halo b: a's entries towards its next body
                let (h, r) = (&ydot[s * (m + 1)..s * (m + 2)], &pair[0]);
                dy[s * (m - 1) + 1] += r.v_xn * h[0] + r.v_vn * h[1];
                if bristle {
                    dy[s * (m - 1) + 2] += r.z_vn * h[1];
                }
            }
        }
    }

    /// `∂F/∂y` of the window of [`Self::rhs_window`] with respect to its own
    /// bodies into `jac`, an open chain form of the window's bodies (the
    /// halo's columns left out).
    fn jacobian_window(&self, cyclic: bool, first: usize, y: &[f64], jac: &mut ChainJacobian) {
        let s = self.stride;
        let nb = self.bodies();
        jac.fill_zero();
        let rows = jac.rows_mut();
        let m = rows.len();
        for (c, r) in rows.iter_mut().enumerate() {
            let w = self.omega[(first + c) % nb];
            r.x_v += 1.0;
            r.v_x += -w * w;
            r.v_v += -2.0 * self.damping * w;
        }
        for la in 0..=m {
            let Some((p, n, k)) = self.window_contact_partials(cyclic, first, y, la) else {
                continue;
            };
            let lb = la + 1;
            let ends = ((la >= 1).then(|| la - 1), (lb <= m).then(|| lb - 1));
            chain_contact_rows(rows, ends, n, k, &p, s == 3);
        }
    }

    fn mechanical_energy(&self, y: &[f64]) -> f64 {
        let s = self.stride;
        let mut e = 0.0;
        for (i, &w) in self.omega.iter().enumerate() {
            let (x, v) = (y[s * i], y[s * i + 1]);
            e += 0.5 * (v * v + w * w * x * x);
        }
        for j in 0..self.contacts() {
            let (a, b) = self.ends(j);
            let d = y[s * b] - y[s * a];
            e += 0.5 * self.coupling[j] * d * d;
        }
        e
    }

    fn viscous_power(&self, y: &[f64]) -> f64 {
        let s = self.stride;
        self.omega
            .iter()
            .enumerate()
            .map(|(i, &w)| 2.0 * self.damping * w * y[s * i + 1] * y[s * i + 1])
            .sum()
    }
}

/// Validates chain parameters, returning the state stride (2 or 3).
fn validate<L: FrictionLaw>(
    laws: &[L],
    loads: &[f64],
    omega: &[f64],
    coupling: &[f64],
    damping: f64,
    cyclic: bool,
) -> Result<usize> {
    let bodies = omega.len();
    if bodies < 2 {
        return Err(Error::TooFew {
            what: "bodies",
            min: 2,
            found: bodies,
        });
    }
    let contacts = if cyclic { bodies } else { bodies - 1 };
    for (what, len) in [
        ("laws", laws.len()),
        ("normal_loads", loads.len()),
        ("couplings", coupling.len()),
    ] {
        if len != contacts {
            return Err(Error::DimensionMismatch {
                what,
                expected: contacts,
                found: len,
            });
        }
    }
    non_negative("damping", damping)?;
    for &w in omega {
        positive("natural_frequency", w)?;
    }
    for &n in loads {
        positive("normal_load", n)?;
    }
    for &k in coupling {
        non_negative("coupling", k)?;
        finite("coupling", k)?;
    }
    if laws.iter().any(|l| l.needs_holding()) {
        return Err(Error::Unsupported {
            what: "a holding-force law (switch model, set-valued law) in a chain",
            reason: "two contacts act on each body, so the holding force of one contact depends \
                     on its neighbours' (paper, sec. 2.2); use Arctangent or LuGre",
        });
    }
    let states = laws[0].internal_states();
    if states > 1 || laws.iter().any(|l| l.internal_states() != states) {
        return Err(Error::Unsupported {
            what: "friction laws with different or more than one internal state in one chain",
            reason: "the chain state is (x, v, z) per body with one z per contact",
        });
    }
    Ok(2 + states)
}

macro_rules! chain_impls {
    ($t:ident $(, $n:ident)?) => {
        impl<$(const $n: usize,)? L: FrictionLaw, E: Excitation> OdeSystem for $t<$($n,)? L, E> {
            fn dim(&self) -> usize {
                self.kernel().stride * self.kernel().bodies()
            }
            fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
                self.kernel().rhs(&self.excitation, t, y, dy)
            }
            fn next_kink(&self, t: f64) -> Option<f64> {
                self.excitation.next_kink(t)
            }
            fn period(&self) -> Option<f64> {
                self.excitation.period()
            }
        }
        impl<$(const $n: usize,)? L: FrictionLaw, E: Excitation> OdeJacobian for $t<$($n,)? L, E> {
            fn jacobian(&self, _t: f64, y: &[f64], jac: &mut DMatrix<f64>) {
                self.kernel().jacobian(y, jac)
            }
            fn jacobian_structure(&self) -> JacobianStructure {
                self.kernel().structure(self.is_cyclic())
            }
            fn block_jacobian(&self, _t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
                if jac.structure() != self.jacobian_structure() || y.len() != self.dim() {
                    return false;
                }
                self.kernel().jacobian_blocks(y, jac);
                true
            }
            fn chain_jacobian(&self, _t: f64, y: &[f64], jac: &mut ChainJacobian) -> bool {
                if jac.structure() != self.jacobian_structure() || y.len() != self.dim() {
                    return false;
                }
                self.kernel().jacobian_chain(y, jac);
                true
            }
            fn rhs_and_chain_jacobian(
                &self,
                t: f64,
                y: &[f64],
                dy: &mut [f64],
                jac: &mut ChainJacobian,
                later: Option<(f64, &mut [f64])>,
            ) -> bool {
                let n = self.dim();
                let fits = later.as_ref().map_or(true, |(_, d)| d.len() == n);
                if jac.structure() != self.jacobian_structure()
                    || y.len() != n
                    || dy.len() != n
                    || !fits
                {
                    self.rhs(t, y, dy);
                    if let Some((t1, dy1)) = later {
                        self.rhs(t1, y, dy1);
                    }
                    return false;
                }
                self.kernel()
                    .rhs_and_jacobian_chain(&self.excitation, t, y, dy, jac, later);
                true
            }
            fn jacobian_kinks(&self) -> usize {
                let k = self.kernel();
                if k.laws.iter().any(FrictionLaw::has_velocity_kink) {
                    k.contacts()
                } else {
                    0
                }
            }
            fn jacobian_kink(&self, j: usize, _t: f64, y: &[f64]) -> f64 {
                let k = self.kernel();
                match k.laws.get(j) {
                    Some(law) if law.has_velocity_kink() => k.contact(j, y).v_rel,
                    _ => 1.0,
                }
            }
        }
        impl<$(const $n: usize,)? L: FrictionLaw, E: Excitation> OdeWindow for $t<$($n,)? L, E> {
            fn cells(&self) -> usize {
                self.kernel().bodies()
            }
            fn cell_states(&self) -> usize {
                self.kernel().stride
            }
            fn topology(&self) -> Topology {
                if self.is_cyclic() {
                    Topology::Cyclic
                } else {
                    Topology::Open
                }
            }
            fn rhs_window(&self, t: f64, first: usize, y: &[f64], dy: &mut [f64]) {
                self.kernel()
                    .rhs_window(&self.excitation, self.is_cyclic(), t, first, y, dy)
            }
            fn jacobian_window(
                &self,
                _t: f64,
                first: usize,
                y: &[f64],
                jac: &mut ChainJacobian,
            ) -> bool {
                let k = self.kernel();
                let m = jac.rows().len();
                if jac.is_cyclic()
                    || jac.states() != k.stride
                    || m >= k.bodies()
                    || first >= k.bodies()
                    || y.len() != k.stride * (m + 2)
                {
                    return false;
                }
                k.jacobian_window(self.is_cyclic(), first, y, jac);
                true
            }
            fn halo_rates_window(
                &self,
                _t: f64,
                first: usize,
                y: &[f64],
                ydot: &[f64],
                dy: &mut [f64],
            ) -> bool {
                let k = self.kernel();
                let s = k.stride;
                let m = dy.len() / s;
                if m == 0
                    || dy.len() != s * m
                    || m >= k.bodies()
                    || first >= k.bodies()
                    || y.len() != s * (m + 2)
                    || ydot.len() != y.len()
                {
                    return false;
                }
                k.window_halo_rates(self.is_cyclic(), first, y, ydot, dy);
                true
            }
            fn cell_kink(&self, cell: usize, t0: f64, t1: f64) -> Option<f64> {
                self.excitation.next_kink_of(cell, t0).filter(|&k| k < t1)
            }
        }
        impl<$(const $n: usize,)? L: FrictionLaw, E: Excitation> FrictionSystem for $t<$($n,)? L, E> {
            fn contacts(&self) -> usize {
                self.kernel().contacts()
            }
            fn relative_velocity(&self, j: usize, y: &[f64]) -> f64 {
                self.kernel().contact(j, y).v_rel
            }
            fn relative_displacement(&self, j: usize, y: &[f64]) -> f64 {
                let k = self.kernel();
                let (a, b) = k.ends(j);
                y[k.stride * b] - y[k.stride * a]
            }
            fn friction_coefficient(&self, j: usize, _t: f64, y: &[f64]) -> f64 {
                let k = self.kernel();
                k.laws[j].coefficient(&k.contact(j, y))
            }
            fn normal_load(&self, j: usize) -> f64 {
                self.kernel().loads[j]
            }
            fn contact_energy(&self, j: usize, y: &[f64]) -> f64 {
                let k = self.kernel();
                k.loads[j] * k.laws[j].stored_energy(k.contact(j, y).z)
            }
            fn contact_dissipation(&self, j: usize, _t: f64, y: &[f64]) -> f64 {
                let k = self.kernel();
                k.loads[j] * k.laws[j].dissipation_rate(&k.contact(j, y))
            }
            fn mechanical_energy(&self, y: &[f64]) -> f64 {
                self.kernel().mechanical_energy(y)
            }
            fn input_power(&self, t: f64, y: &[f64]) -> f64 {
                let k = self.kernel();
                (0..k.bodies())
                    .map(|i| self.excitation.force(t, i) * y[k.stride * i + 1])
                    .sum()
            }
            fn viscous_power(&self, y: &[f64]) -> f64 {
                self.kernel().viscous_power(y)
            }
            fn slip_velocity(&self, j: usize, _t: f64, y: &[f64]) -> f64 {
                let k = self.kernel();
                let c = k.contact(j, y);
                c.v_rel - k.laws[j].state_rate(&c)
            }
        }
    };
}

/// Cyclic chain of `N` blades coupled by friction contacts, eq. 12, with `N`
/// fixed at compile time. Per unit blade mass:
///
/// `ẍ_i + 2Dω_i ẋ_i + ω_i² x_i = n_i f_i − n_{i−1} f_{i−1} + k_i (x_{i+1} − x_i) − k_{i−1} (x_i − x_{i−1}) + F_i(t)`,
///
/// contact `i` between blade `i` and blade `i+1 (mod N)`,
/// `v_rel,i = ẋ_{i+1} − ẋ_i`. State interleaved per blade: `(x_i, ẋ_i, z_i)`
/// with `z_i` the internal state of contact `i` (absent for memoryless laws,
/// stride 2). Each contact has its own law instance and normal load, each blade
/// its own natural frequency (mistuning).
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::{ChainParams, CyclicChain, OdeSystem};
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
/// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
/// let disk = CyclicChain::<30, _, _>::uniform(law, wave, ChainParams { normal_load: 0.5, ..Default::default() })?;
/// assert_eq!(disk.dim(), 90);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct CyclicChain<const N: usize, L, E> {
    laws: [L; N],
    loads: [f64; N],
    omega: [f64; N],
    coupling: [f64; N],
    damping: f64,
    excitation: E,
    stride: usize,
}

impl<const N: usize, L: FrictionLaw + Clone, E: Excitation> CyclicChain<N, L, E> {
    /// Tuned chain: every blade with natural frequency 1, every contact with
    /// law `law` and the parameters `params`.
    pub fn uniform(law: L, excitation: E, params: ChainParams) -> Result<Self> {
        Self::new(
            std::array::from_fn(|_| law.clone()),
            [params.normal_load; N],
            [1.0; N],
            [params.coupling; N],
            params.damping,
            excitation,
        )
    }
}

impl<const N: usize, L: FrictionLaw, E: Excitation> CyclicChain<N, L, E> {
    /// Chain with per-contact laws, normal loads and coupling stiffnesses and
    /// per-blade natural frequencies (all per unit mass); `N ≥ 2`.
    pub fn new(
        laws: [L; N],
        normal_loads: [f64; N],
        natural_frequencies: [f64; N],
        couplings: [f64; N],
        damping: f64,
        excitation: E,
    ) -> Result<Self> {
        let stride = validate(
            &laws,
            &normal_loads,
            &natural_frequencies,
            &couplings,
            damping,
            true,
        )?;
        check_bodies(&excitation, natural_frequencies.len())?;
        Ok(Self {
            laws,
            loads: normal_loads,
            omega: natural_frequencies,
            coupling: couplings,
            damping,
            excitation,
            stride,
        })
    }

    /// The same chain with per-blade natural frequencies (mistuning).
    pub fn with_natural_frequencies(self, natural_frequencies: [f64; N]) -> Result<Self> {
        Self::new(
            self.laws,
            self.loads,
            natural_frequencies,
            self.coupling,
            self.damping,
            self.excitation,
        )
    }

    /// The excitation.
    pub fn excitation(&self) -> &E {
        &self.excitation
    }
    /// Per-blade natural frequencies.
    pub fn natural_frequencies(&self) -> &[f64; N] {
        &self.omega
    }
    /// Per-contact normal loads (per unit mass).
    pub fn normal_loads(&self) -> &[f64; N] {
        &self.loads
    }
    /// Per-contact friction laws.
    pub fn laws(&self) -> &[L; N] {
        &self.laws
    }
    /// Viscous damping ratio `D`.
    pub fn damping(&self) -> f64 {
        self.damping
    }
    /// Per-contact linear coupling stiffnesses.
    pub fn couplings(&self) -> &[f64; N] {
        &self.coupling
    }

    fn is_cyclic(&self) -> bool {
        true
    }

    fn kernel(&self) -> Kernel<'_, L> {
        Kernel {
            laws: &self.laws,
            loads: &self.loads,
            omega: &self.omega,
            coupling: &self.coupling,
            damping: self.damping,
            stride: self.stride,
        }
    }
}

/// A chain of run-time size, open (the friction-coupled triplet of Fig. 3c,
/// eq. 8) or cyclic (eq. 12); same equations and state layout as
/// [`CyclicChain`]. In an open chain of `M` bodies the `z` slot of the last
/// body is unused (its rate is zero).
///
/// ```
/// use std::f64::consts::PI;
/// use stickslip::prelude::*;
/// use stickslip::system::{Chain, ChainParams, FrictionSystem};
/// // Fig. 3c: outer masses driven with phase shift π, middle mass free
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
/// let load = Harmonic::per_body(0.3, vec![1.0, 0.0, 1.0], vec![0.0, 0.0, PI])?;
/// let triplet = Chain::open(3, law, load, ChainParams::default())?;
/// assert_eq!(triplet.contacts(), 2);
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Chain<L, E> {
    laws: Vec<L>,
    loads: Vec<f64>,
    omega: Vec<f64>,
    coupling: Vec<f64>,
    damping: f64,
    cyclic: bool,
    excitation: E,
    stride: usize,
}

impl<L: FrictionLaw + Clone, E: Excitation> Chain<L, E> {
    /// Open chain of `bodies` tuned bodies (`bodies − 1` contacts).
    pub fn open(bodies: usize, law: L, excitation: E, params: ChainParams) -> Result<Self> {
        Self::uniform(bodies, Topology::Open, law, excitation, params)
    }
    /// Cyclic chain of `bodies` tuned bodies (`bodies` contacts).
    pub fn cyclic(bodies: usize, law: L, excitation: E, params: ChainParams) -> Result<Self> {
        Self::uniform(bodies, Topology::Cyclic, law, excitation, params)
    }
    fn uniform(
        bodies: usize,
        topology: Topology,
        law: L,
        excitation: E,
        params: ChainParams,
    ) -> Result<Self> {
        let contacts = match topology {
            Topology::Open => bodies.saturating_sub(1),
            Topology::Cyclic => bodies,
        };
        Self::new(
            topology,
            vec![law; contacts],
            vec![params.normal_load; contacts],
            vec![1.0; bodies],
            vec![params.coupling; contacts],
            params.damping,
            excitation,
        )
    }
}

impl<L: FrictionLaw, E: Excitation> Chain<L, E> {
    /// Chain with per-contact laws, normal loads and couplings and per-body
    /// natural frequencies; the lengths must match the topology.
    pub fn new(
        topology: Topology,
        laws: Vec<L>,
        normal_loads: Vec<f64>,
        natural_frequencies: Vec<f64>,
        couplings: Vec<f64>,
        damping: f64,
        excitation: E,
    ) -> Result<Self> {
        let cyclic = topology == Topology::Cyclic;
        let stride = validate(
            &laws,
            &normal_loads,
            &natural_frequencies,
            &couplings,
            damping,
            cyclic,
        )?;
        check_bodies(&excitation, natural_frequencies.len())?;
        Ok(Self {
            laws,
            loads: normal_loads,
            omega: natural_frequencies,
            coupling: couplings,
            damping,
            cyclic,
            excitation,
            stride,
        })
    }

    /// The same chain with per-body natural frequencies (mistuning), one per
    /// body.
    pub fn with_natural_frequencies(self, natural_frequencies: Vec<f64>) -> Result<Self> {
        if natural_frequencies.len() != self.omega.len() {
            return Err(Error::DimensionMismatch {
                what: "natural_frequencies (one per body)",
                expected: self.omega.len(),
                found: natural_frequencies.len(),
            });
        }
        let topology = self.topology();
        Self::new(
            topology,
            self.laws,
            self.loads,
            natural_frequencies,
            self.coupling,
            self.damping,
            self.excitation,
        )
    }

    /// Open or cyclic.
    pub fn topology(&self) -> Topology {
        if self.cyclic {
            Topology::Cyclic
        } else {
            Topology::Open
        }
    }
    /// The excitation.
    pub fn excitation(&self) -> &E {
        &self.excitation
    }
    /// Per-body natural frequencies.
    pub fn natural_frequencies(&self) -> &[f64] {
        &self.omega
    }
    /// Per-contact normal loads (per unit mass).
    pub fn normal_loads(&self) -> &[f64] {
        &self.loads
    }
    /// Per-contact friction laws.
    pub fn laws(&self) -> &[L] {
        &self.laws
    }
    /// Viscous damping ratio `D`.
    pub fn damping(&self) -> f64 {
        self.damping
    }
    /// Per-contact linear coupling stiffnesses.
    pub fn couplings(&self) -> &[f64] {
        &self.coupling
    }

    fn is_cyclic(&self) -> bool {
        self.cyclic
    }

    fn kernel(&self) -> Kernel<'_, L> {
        Kernel {
            laws: &self.laws,
            loads: &self.loads,
            omega: &self.omega,
            coupling: &self.coupling,
            damping: self.damping,
            stride: self.stride,
        }
    }
}

chain_impls!(CyclicChain, N);
chain_impls!(Chain);

impl<L: FrictionLaw + Clone> Kernel<'_, L> {
    /// `M = I`, `C = diag(2Dω_i)`, `K = diag(ω_i²) + Σ_j k_j w_j w_jᵀ`, contact
    /// `j` between bodies `j` and `j + 1 (mod N)`.
    fn to_mechanical<E: Excitation>(&self, excitation: E) -> Result<MechanicalSystem<L, E>> {
        let n = self.bodies();
        let mut m = Matrices::diagonal(
            &vec![1.0; n],
            &self
                .omega
                .iter()
                .map(|&w| 2.0 * self.damping * w)
                .collect::<Vec<_>>(),
            &self.omega.iter().map(|&w| w * w).collect::<Vec<_>>(),
        )?;
        let mut contacts = Vec::with_capacity(self.contacts());
        for j in 0..self.contacts() {
            let (a, b) = self.ends(j);
            let k = self.coupling[j];
            if k != 0.0 {
                m.stiffness[(a, a)] += k;
                m.stiffness[(b, b)] += k;
                m.stiffness[(a, b)] -= k;
                m.stiffness[(b, a)] -= k;
            }
            contacts.push(Contact::between(a, b, self.loads[j], self.laws[j].clone())?);
        }
        MechanicalSystem::new(m, contacts, excitation)
    }
}

impl<const N: usize, L: FrictionLaw + Clone, E: Excitation + Clone> CyclicChain<N, L, E> {
    /// The same chain as a [`MechanicalSystem`] (same state layout and
    /// trajectory; block-cyclic-tridiagonal Jacobian): `M = I`,
    /// `C = diag(2Dω_i)`, `K = diag(ω_i²)` plus the coupling springs, contact
    /// `i` = [`Contact::between`]`(i, i + 1 mod N)`. Follow with
    /// [`MechanicalSystem::with_tangential_stiffness`] for a ring of Jenkins
    /// contacts (with a holding-force law).
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 30, 1)?;
    /// let disk = CyclicChain::<30, _, _>::uniform(law, wave, ChainParams::default())?;
    /// let mech = disk.to_mechanical()?;
    /// assert_eq!(mech.jacobian_structure(), disk.jacobian_structure());
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    pub fn to_mechanical(&self) -> Result<MechanicalSystem<L, E>> {
        self.kernel().to_mechanical(self.excitation.clone())
    }
}

impl<L: FrictionLaw + Clone, E: Excitation + Clone> Chain<L, E> {
    /// The same chain as a [`MechanicalSystem`], as for
    /// [`CyclicChain::to_mechanical`] (open chains: contacts `j` between bodies
    /// `j` and `j + 1`).
    pub fn to_mechanical(&self) -> Result<MechanicalSystem<L, E>> {
        self.kernel().to_mechanical(self.excitation.clone())
    }
}

/// Where each body's entries sit in a chain's flat state vector.
///
/// The state is interleaved per body `i`: `x_i` at `stride·i`, `ẋ_i` at
/// `stride·i + 1` and, for a dynamic law (stride 3), the internal state `z_i`
/// of contact `i` (LuGre's bristle deflection) at `stride·i + 2`; memoryless
/// laws have stride 2 and no `z`. An open chain of `M` bodies has `M − 1`
/// contacts: the `z` slot of its last body is unused.
///
/// The index methods do not check `i`: for `i ≥ bodies()` they return an
/// index `≥ dim()`, and indexing a state with it panics as slices do.
///
/// ```
/// use stickslip::prelude::*;
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
/// let ring = Chain::cyclic(4, law, Zero, ChainParams::default())?;
/// let l = ring.layout();
/// assert_eq!((l.stride(), l.dim()), (3, 12));
/// let mut y = ring.rest_state();
/// y[l.velocity(2)] = 0.5; // blade 2 moves
/// assert_eq!(ring.relative_velocity(1, &y), 0.5); // contact 1: ẋ_2 − ẋ_1
/// assert_eq!(l.internal_state(3), Some(11));
/// # Ok::<(), stickslip::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainLayout {
    bodies: usize,
    contacts: usize,
    stride: usize,
}

impl ChainLayout {
    /// Number of bodies (blades).
    pub fn bodies(&self) -> usize {
        self.bodies
    }
    /// Number of contacts.
    pub fn contacts(&self) -> usize {
        self.contacts
    }
    /// Entries per body: 3 for a dynamic law (`x, ẋ, z`), 2 otherwise.
    pub fn stride(&self) -> usize {
        self.stride
    }
    /// Length of the state vector, `stride · bodies`.
    pub fn dim(&self) -> usize {
        self.stride * self.bodies
    }
    /// Index of the displacement `x_i` of body `i`.
    pub fn position(&self, i: usize) -> usize {
        self.stride * i
    }
    /// Index of the velocity `ẋ_i` of body `i`.
    pub fn velocity(&self, i: usize) -> usize {
        self.stride * i + 1
    }
    /// Index of the internal state `z_j` of contact `j`; `None` for memoryless
    /// laws and for `j ≥ contacts()`.
    pub fn internal_state(&self, j: usize) -> Option<usize> {
        (self.stride == 3 && j < self.contacts).then_some(self.stride * j + 2)
    }
}

impl<const N: usize, L: FrictionLaw, E: Excitation> CyclicChain<N, L, E> {
    /// Where each blade's entries sit in the state ([`ChainLayout`]).
    pub fn layout(&self) -> ChainLayout {
        ChainLayout {
            bodies: N,
            contacts: N,
            stride: self.stride,
        }
    }

    /// The same chain with per-contact normal loads (per unit mass).
    pub fn with_normal_loads(self, normal_loads: [f64; N]) -> Result<Self> {
        Self::new(
            self.laws,
            normal_loads,
            self.omega,
            self.coupling,
            self.damping,
            self.excitation,
        )
    }

    /// The same chain with per-contact linear coupling stiffnesses (per unit mass).
    pub fn with_couplings(self, couplings: [f64; N]) -> Result<Self> {
        Self::new(
            self.laws,
            self.loads,
            self.omega,
            couplings,
            self.damping,
            self.excitation,
        )
    }
}

impl<L: FrictionLaw, E: Excitation> Chain<L, E> {
    /// Where each body's entries sit in the state ([`ChainLayout`]).
    pub fn layout(&self) -> ChainLayout {
        ChainLayout {
            bodies: self.omega.len(),
            contacts: self.laws.len(),
            stride: self.stride,
        }
    }

    /// The same chain with per-contact normal loads (per unit mass; one per contact).
    pub fn with_normal_loads(self, normal_loads: Vec<f64>) -> Result<Self> {
        let topology = self.topology();
        Self::new(
            topology,
            self.laws,
            normal_loads,
            self.omega,
            self.coupling,
            self.damping,
            self.excitation,
        )
    }

    /// The same chain with per-contact linear coupling stiffnesses (per unit
    /// mass; one per contact).
    pub fn with_couplings(self, couplings: Vec<f64>) -> Result<Self> {
        let topology = self.topology();
        Self::new(
            topology,
            self.laws,
            self.loads,
            self.omega,
            couplings,
            self.damping,
            self.excitation,
        )
    }
}

/// Adds contact `(a, b)`'s entries (normal load `n`, coupling `k`, law
/// partials `p`; bristle state `z_j` in body `a` when `bristle`) to the chain
/// rows: row `v_a` sees body `b` as its next body, row `v_b` sees `a` as its
/// previous one. An end that is `None` lies outside the rows (a window's
/// halo body, `jacobian_window`): its row is not written, nor the other
/// row's column for it. Shared by the kernel's `jacobian_chain`, its fused
/// step start and the window Jacobian, so all add the same entries in the
/// same order (same bits).
#[inline(always)]
fn chain_contact_rows(
    rows: &mut [super::ChainRow],
    (a, b): (Option<usize>, Option<usize>),
    n: f64,
    k: f64,
    p: &crate::friction::Partials,
    bristle: bool,
) {
    // row v_a: body b is the next body of a, z_j its own
    if let Some(a) = a {
        let sign = 1.0;
        let ra = &mut rows[a];
        if b.is_some() {
            ra.v_vn += sign * n * p.df_dv;
            ra.v_xn += sign * k;
        }
        ra.v_v += -(sign * n * p.df_dv);
        ra.v_x += -(sign * k);
        if bristle {
            ra.v_z += sign * n * p.df_dz;
        }
    }
    // row v_b: body a is the previous body of b, z_j of body a
    if let Some(b) = b {
        let sign = -1.0;
        let rb = &mut rows[b];
        rb.v_v += sign * n * p.df_dv;
        rb.v_x += sign * k;
        if a.is_some() {
            rb.v_vp += -(sign * n * p.df_dv);
            rb.v_xp += -(sign * k);
            if bristle {
                rb.v_zp += sign * n * p.df_dz;
            }
        }
    }
    if let (Some(a), true) = (a, bristle) {
        let ra = &mut rows[a];
        if b.is_some() {
            ra.z_vn += p.dzdot_dv;
        }
        ra.z_v += -p.dzdot_dv;
        ra.z_z += p.dzdot_dz;
    }
}

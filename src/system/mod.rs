//! Systems of ordinary differential equations, and the models of the paper.
//!
//! [`OdeSystem`] is what every integrator needs: the state dimension and the
//! right-hand side written in place. [`OdeJacobian`] is the separate capability
//! that implicit integrators require; every shipped model provides it
//! analytically from the friction laws' [`Partials`](crate::friction::Partials).
//! [`FrictionSystem`] exposes the contacts: their relative velocities (the
//! Filippov switching functions `h_j(x) = v_rel,j` of sec. 2.4), friction
//! coefficients and normal loads.
//!
//! Models: [`Oscillator`] (Fig. 3a, eq. 6), [`Belt`] (Fig. 3b, eq. 7),
//! [`Chain`] (open triplet of Fig. 3c, eq. 8, or a cyclic chain, eq. 12, of
//! run-time size) and [`CyclicChain`] (eq. 12, size fixed at compile time);
//! [`MechanicalSystem`] for any structure `M q̈ + C q̇ + K q + Σ w_j λ_j = f(t)`
//! with friction contacts, Jenkins elements and reduced-order models (module
//! [`mechanical`]), into which the paper's models convert.

mod chain;
pub mod mechanical;
#[cfg(feature = "io")]
pub mod rom;
mod single;
mod structure;

pub use chain::{Chain, ChainLayout, ChainParams, CyclicChain, Topology};
pub use mechanical::{Contact, Matrices, MechanicalSystem};
pub use single::{Belt, BeltContact, MassParams, Oscillator, OscillatorParams};
pub(crate) use structure::check_block_rows;
pub use structure::{BlockTridiagonal, ChainJacobian, ChainRow, JacobianStructure, MAX_BLOCK};

use nalgebra::DMatrix;

/// A first-order system `y' = F(t, y)`.
///
/// ```
/// use stickslip::system::OdeSystem;
/// /// Undamped unit oscillator.
/// struct Harmonic;
/// impl OdeSystem for Harmonic {
///     fn dim(&self) -> usize { 2 }
///     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = y[1]; dy[1] = -y[0]; }
/// }
/// let mut dy = [0.0; 2];
/// Harmonic.rhs(0.0, &[1.0, 0.0], &mut dy);
/// assert_eq!(dy, [0.0, -1.0]);
/// ```
pub trait OdeSystem {
    /// Number of state variables.
    fn dim(&self) -> usize;

    /// Right-hand side `dy = F(t, y)`; `y` and `dy` have length [`Self::dim`].
    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]);

    /// The state at rest: zeros, with internal friction states at zero too.
    fn rest_state(&self) -> Vec<f64> {
        vec![0.0; self.dim()]
    }

    /// The first time strictly after `t` at which `F` has a kink in `t`
    /// (e.g. a pulse edge of the excitation); integrators step onto it.
    fn next_kink(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }

    /// Period of the (asymptotic) forcing, if periodic.
    fn period(&self) -> Option<f64> {
        None
    }

    /// Number of mode guards of a hybrid system (the switch model's stick and
    /// slip modes). A system whose right-hand side is discontinuous in the
    /// state carries its discrete mode in the state vector (with zero rate),
    /// so that `F` is smooth within each mode; guard `k` tells when the
    /// current mode stops holding, and [`Self::switch_mode`] changes it.
    /// [`solve`](crate::integrate::solve) locates the guards' zeros on the
    /// dense output and switches there, so no step straddles a discontinuity.
    fn guards(&self) -> usize {
        0
    }

    /// Value of guard `k` (< [`Self::guards`]) at `(t, y)`: positive while the
    /// mode stored in `y` holds, crossing zero where it ends.
    fn guard(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        let _ = (k, t, y);
        1.0
    }

    /// Whether guard `k` can dip below zero and back within one step for
    /// physical reasons, well above the round-off level of the state
    /// (default `false`). [`solve`](crate::integrate::solve) then checks the
    /// accurate (retaken) solution where the dense output's guard lies
    /// deepest below zero when the interpolant's first root turned out early,
    /// so that a real dip behind an early root still ends the mode (the slip
    /// guard `m ṡ` of a Jenkins slider, `ṡ` through `ü`, which jumps with
    /// other contacts' switches). Guards that sit at the round-off level
    /// right after a switch (a set-valued contact's `m u̇ ± ν`) keep `false`:
    /// there the check would switch on noise.
    fn guard_dips_are_physical(&self, k: usize) -> bool {
        let _ = k;
        false
    }

    /// Applies the mode switch of guard `k` to `y` at time `t`: changes the
    /// discrete entries of the state, and may project the continuous part onto
    /// the switching surface (a correction at the level of the integration
    /// error, e.g. `v_rel = 0` exactly for the set-valued law).
    fn switch_mode(&self, k: usize, t: f64, y: &mut [f64]) {
        let _ = (k, t, y);
    }

    /// Whether state entry `i` is a discrete mode entry of a hybrid system
    /// (constant between switches, changed only by [`Self::switch_mode`]);
    /// `false` by default. Shooting leaves these entries out of the monodromy
    /// matrix ([`crate::periodic`]).
    fn is_mode_entry(&self, i: usize) -> bool {
        let _ = i;
        false
    }

    /// Sets the discrete entries of `y` consistent with its continuous part
    /// (e.g. stick where the relative velocity is zero and the contact can hold).
    /// [`solve`](crate::integrate::solve) calls it on the initial state.
    fn consistent_modes(&self, t: f64, y: &mut [f64]) {
        let _ = (t, y);
    }
}

/// Jacobian `∂F/∂y` of an [`OdeSystem`], for implicit integrators.
///
/// ```
/// use nalgebra::DMatrix;
/// use stickslip::system::{OdeJacobian, OdeSystem};
/// struct Decay;
/// impl OdeSystem for Decay {
///     fn dim(&self) -> usize { 1 }
///     fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) { dy[0] = -3.0 * y[0]; }
/// }
/// impl OdeJacobian for Decay {
///     fn jacobian(&self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) { jac[(0, 0)] = -3.0; }
/// }
/// let mut j = DMatrix::zeros(1, 1);
/// Decay.jacobian(0.0, &[1.0], &mut j);
/// assert_eq!(j[(0, 0)], -3.0);
/// ```
pub trait OdeJacobian: OdeSystem {
    /// Writes `∂F/∂y` at `(t, y)` into the `dim × dim` matrix `jac`
    /// (every entry is overwritten).
    fn jacobian(&self, t: f64, y: &[f64], jac: &mut DMatrix<f64>);

    /// The sparsity structure of `∂F/∂y` that implicit integrators may exploit
    /// (through [`Self::block_jacobian`]); [`JacobianStructure::Dense`] by
    /// default. The chains report
    /// [`JacobianStructure::BlockTridiagonal`] with one block per body.
    fn jacobian_structure(&self) -> JacobianStructure {
        JacobianStructure::Dense
    }

    /// Writes `∂F/∂y` at `(t, y)` into `jac`, a matrix of the structure
    /// [`Self::jacobian_structure`] reports (every entry of the structure is
    /// overwritten), and returns `true`; the entries must equal those of
    /// [`Self::jacobian`]. The default writes nothing and returns `false`, and
    /// integrators then use the dense [`Self::jacobian`].
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::{BlockTridiagonal, ChainParams, CyclicChain};
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 5, 1)?;
    /// let chain = CyclicChain::<5, _, _>::uniform(law, wave, ChainParams::default())?;
    /// let mut blocks = BlockTridiagonal::with_structure(chain.jacobian_structure())
    ///     .expect("a chain is block-cyclic-tridiagonal");
    /// let y = vec![0.01; chain.dim()];
    /// assert!(chain.block_jacobian(0.0, &y, &mut blocks));
    /// let mut dense = nalgebra::DMatrix::zeros(15, 15);
    /// chain.jacobian(0.0, &y, &mut dense);
    /// assert_eq!(blocks.to_dense(), dense);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn block_jacobian(&self, t: f64, y: &[f64], jac: &mut BlockTridiagonal) -> bool {
        let _ = (t, y, jac);
        false
    }

    /// Writes `∂F/∂y` at `(t, y)` into `jac`, the chain form of the structure
    /// [`Self::jacobian_structure`] reports (every entry overwritten; the
    /// entries must equal those of [`Self::block_jacobian`]), and returns
    /// `true`. Implicit integrators then factor `σ I − J` by the velocity
    /// condensation straight from these entries, without the block store.
    /// The default writes nothing and returns `false` (the integrators use
    /// [`Self::block_jacobian`]); the chains implement it.
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::{BlockTridiagonal, ChainJacobian, ChainParams, CyclicChain};
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 5, 1)?;
    /// let chain = CyclicChain::<5, _, _>::uniform(law, wave, ChainParams::default())?;
    /// let mut rows = ChainJacobian::with_structure(chain.jacobian_structure()).expect("a chain");
    /// let y = vec![0.01; chain.dim()];
    /// assert!(chain.chain_jacobian(0.0, &y, &mut rows));
    /// let mut from_rows = BlockTridiagonal::with_structure(chain.jacobian_structure()).expect("blocks");
    /// rows.write_blocks(&mut from_rows)?;
    /// let mut blocks = from_rows.clone();
    /// assert!(chain.block_jacobian(0.0, &y, &mut blocks));
    /// assert_eq!(from_rows, blocks);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn chain_jacobian(&self, t: f64, y: &[f64], jac: &mut ChainJacobian) -> bool {
        let _ = (t, y, jac);
        false
    }

    /// The step start of a Rosenbrock method in one call: `F(t, y)` into
    /// `dy`, `F(t₁, y)` into `dy1` if `later = Some((t₁, dy1))` (the forward
    /// difference of `∂F/∂t`), and, like [`Self::chain_jacobian`], `∂F/∂y` at
    /// `(t, y)` into `jac`; returns whether the chain form was written. The
    /// values are those of [`OdeSystem::rhs`] and [`Self::chain_jacobian`] bit for
    /// bit. The default calls them one after the other; the chains evaluate
    /// each contact's friction law once for all three (only the excitation
    /// depends on `t`).
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::{ChainJacobian, ChainParams, CyclicChain};
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 5, 1)?;
    /// let chain = CyclicChain::<5, _, _>::uniform(law, wave, ChainParams::default())?;
    /// let mut fused = ChainJacobian::with_structure(chain.jacobian_structure()).expect("a chain");
    /// let mut alone = fused.clone();
    /// let y: Vec<f64> = (0..chain.dim()).map(|i| 1e-3 * i as f64).collect();
    /// let n = chain.dim();
    /// let (mut f, mut f1, mut g, mut g1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    /// assert!(chain.rhs_and_chain_jacobian(2.0, &y, &mut f, &mut fused, Some((2.5, &mut f1))));
    /// chain.rhs(2.0, &y, &mut g);
    /// chain.rhs(2.5, &y, &mut g1);
    /// assert!(chain.chain_jacobian(2.0, &y, &mut alone));
    /// assert_eq!((f, f1, fused), (g, g1, alone));
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn rhs_and_chain_jacobian(
        &self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
        jac: &mut ChainJacobian,
        later: Option<(f64, &mut [f64])>,
    ) -> bool {
        self.rhs(t, y, dy);
        if let Some((t1, dy1)) = later {
            self.rhs(t1, y, dy1);
        }
        self.chain_jacobian(t, y, jac)
    }

    /// Number of **kink indicators**: scalar functions `κ_k(t, y)` whose
    /// zeros are surfaces on which `∂F/∂y` jumps while `F` itself stays
    /// continuous (the LuGre law's `|v_rel|` in `g(v_rel)` and in
    /// `|v_rel| z / g(v_rel)`: `κ_j = v_rel,j`). `0` by default: the system
    /// has none, and nothing changes for it.
    ///
    /// The variational integrator
    /// [`Rodas4Variational`](crate::periodic::Rodas4Variational) ends its
    /// steps on the zero crossings of these functions, so that no step's
    /// Jacobian straddles a jump. Because `F` is continuous there
    /// (`f⁺ − f⁻ = 0`), the saltation matrix of such a crossing is the
    /// identity (Leine & Nijmeijer, *Dynamics and Bifurcations of
    /// Non-Smooth Mechanical Systems*, 2004, ch. 7) and the columns pass it
    /// unchanged. Unlike [`OdeSystem::guards`] the indicators change no mode.
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::{ChainParams, OdeJacobian};
    /// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 4, 1)?;
    /// let lugre = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let chain = Chain::cyclic(4, lugre, wave.clone(), ChainParams::default())?;
    /// assert_eq!(chain.jacobian_kinks(), 4); // one per contact: v_rel = 0
    /// let atan = Arctangent::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 30.0)?;
    /// let chain = Chain::cyclic(4, atan, wave, ChainParams::default())?;
    /// assert_eq!(chain.jacobian_kinks(), 0); // smooth law
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn jacobian_kinks(&self) -> usize {
        0
    }

    /// Value of kink indicator `k` (< [`Self::jacobian_kinks`]) at `(t, y)`:
    /// its sign tells on which side of the kink surface `y` lies.
    fn jacobian_kink(&self, k: usize, t: f64, y: &[f64]) -> f64 {
        let _ = (k, t, y);
        1.0
    }
}

/// A chain of **cells** (bodies with their states) whose right-hand side and
/// Jacobian can be evaluated on a **window**: a contiguous run of cells, with
/// the states of the two cells next to it (the **halo**) given. The opt-in
/// capability of the multirate step
/// [`MultirateRodas4`](crate::integrate::MultirateRodas4), which integrates a
/// window again with its own substeps while the rest of the chain keeps the
/// long step (Savcenco, Hundsdorfer & Verwer, BIT 47 (2007) 137–155).
///
/// The state is laid out by cell: cell `i` owns entries
/// `s·i .. s·(i + 1)` (`s` = [`Self::cell_states`]), and `F` of a cell depends
/// only on its own states and on those of its two neighbours (cell `i − 1`
/// and `i + 1`, modulo [`Self::cells`] in a cyclic chain), as in eq. 8 / 12.
/// The chains [`Chain`] and [`CyclicChain`] implement it (any excitation; the
/// cell kinks are [`Excitation::next_kink_of`](crate::excitation::Excitation::next_kink_of)).
///
/// # Panics
///
/// Like [`OdeSystem::rhs`], the methods index like slices: a window
/// `first ≥ cells()` or buffers of other lengths than documented may panic.
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::{ChainParams, OdeWindow};
/// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
/// let wave = RampedHalfSine::running_wave(1.0, 0.1, 1.0, 6, 1)?;
/// let ring = Chain::cyclic(6, law, wave, ChainParams::default())?;
/// let y: Vec<f64> = (0..18).map(|i| 1e-3 * (i as f64).sin()).collect();
/// let mut full = vec![0.0; 18];
/// ring.rhs(1.0, &y, &mut full);
/// // the window of cells 5, 0 (across the wrap), halo cells 4 and 1
/// let halo: Vec<f64> = [4, 5, 0, 1].iter().flat_map(|&i| y[3 * i..3 * i + 3].to_vec()).collect();
/// let mut dy = vec![0.0; 6];
/// ring.rhs_window(1.0, 5, &halo, &mut dy);
/// // the same forces, summed in another order: equal to rounding
/// let want = [&full[15..18], &full[..3]].concat();
/// assert!(dy.iter().zip(&want).all(|(a, b)| (a - b).abs() <= 1e-14 * b.abs().max(1.0)));
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait OdeWindow: OdeJacobian {
    /// Number of cells (bodies).
    fn cells(&self) -> usize;

    /// States per cell (2: `x, v`; 3: `x, v, z`); `cells() · cell_states()`
    /// is [`OdeSystem::dim`].
    fn cell_states(&self) -> usize;

    /// Whether the last cell is coupled to the first.
    fn topology(&self) -> Topology;

    /// `F` of the window of the `m = dy.len() / cell_states()` cells
    /// `first, first + 1, …` (modulo `cells()` in a cyclic chain) at `t`
    /// into `dy`. `y` holds `m + 2` cells: the left halo cell `first − 1`,
    /// the window, the right halo cell `first + m`; halo cells that do not
    /// exist (the ends of an open chain) are ignored. With the true states in
    /// `y`, `dy` equals the window's rows of [`OdeSystem::rhs`].
    fn rhs_window(&self, t: f64, first: usize, y: &[f64], dy: &mut [f64]);

    /// `∂F/∂y` of the same window with respect to its own cells (the halo's
    /// columns left out: the halo is a given function of time) into `jac`,
    /// an **open** chain form of `m < cells()` cells; every entry overwritten.
    /// Returns `false` (writing nothing) if `jac` or `y` do not fit.
    fn jacobian_window(&self, t: f64, first: usize, y: &[f64], jac: &mut ChainJacobian) -> bool;

    /// Adds `(∂F/∂y_halo) ẏ_halo` of the same window to `dy`: the halo's
    /// columns, which [`Self::jacobian_window`] leaves out, times the halo's
    /// rates `ydot` (laid out as `y`; only the two halo cells are read).
    /// With it a multirate step forms the window's `∂F/∂t` exactly along the
    /// halo's motion instead of by a difference quotient, which straddles the
    /// `|v_rel|` kink of a contact at a velocity reversal. Returns `false`
    /// (adding nothing) if the system does not provide it (the default) or
    /// the lengths do not fit.
    fn halo_rates_window(
        &self,
        _t: f64,
        _first: usize,
        _y: &[f64],
        _ydot: &[f64],
        _dy: &mut [f64],
    ) -> bool {
        false
    }

    /// The first kink of cell `cell`'s right-hand side in time (a pulse edge
    /// of its excitation, [`Excitation::next_kink_of`](crate::excitation::Excitation::next_kink_of))
    /// strictly after `t0` and before `t1`, if any.
    fn cell_kink(&self, cell: usize, t0: f64, t1: f64) -> Option<f64>;
}

/// A mechanical system with friction contacts.
///
/// # Panics
///
/// The methods index like slices: a contact index `j ≥ contacts()` or a
/// state shorter than [`OdeSystem::dim`] panics (out of bounds). Check `j`
/// against [`Self::contacts`] first where it comes from user input;
/// [`Event::zero_relative_velocity`](crate::integrate::Event::zero_relative_velocity)
/// is checked by [`solve`](crate::integrate::solve).
///
/// ```
/// use stickslip::prelude::*;
/// use stickslip::system::{FrictionSystem, Oscillator};
/// let law = Arctangent::new(Stribeck::coulomb(0.3)?, 100.0)?;
/// let osc = Oscillator::new(1.0, 0.0, 0.5, law, Zero)?;
/// assert_eq!(osc.contacts(), 1);
/// // v_rel = −ẋ (eq. 6)
/// assert_eq!(osc.relative_velocity(0, &[0.0, 2.0]), -2.0);
/// # Ok::<(), stickslip::Error>(())
/// ```
pub trait FrictionSystem: OdeSystem {
    /// Number of friction contacts.
    fn contacts(&self) -> usize;
    /// Relative velocity `v_rel,j` of contact `j` in state `y`: the switching
    /// function `h_j(x)` of the Filippov formulation (eq. 9–11).
    fn relative_velocity(&self, j: usize, y: &[f64]) -> f64;
    /// Relative displacement of contact `j` (same sign convention as `v_rel`;
    /// for a contact with a moving belt, the belt's travel is not included).
    fn relative_displacement(&self, j: usize, y: &[f64]) -> f64;
    /// Friction coefficient `f_j` at contact `j` at `(t, y)`.
    fn friction_coefficient(&self, j: usize, t: f64, y: &[f64]) -> f64;
    /// Normal load `N0` of contact `j`.
    fn normal_load(&self, j: usize) -> f64;
    /// Energy stored elastically in contact `j` (LuGre bristles:
    /// `N0 σ0 z²/2`), zero for memoryless laws.
    fn contact_energy(&self, j: usize, y: &[f64]) -> f64;
    /// Power dissipated in contact `j`: `N0 (f_j v_rel,j − d/dt(σ0 z_j²/2))`.
    /// Non-negative for passive laws.
    fn contact_dissipation(&self, j: usize, t: f64, y: &[f64]) -> f64;
    /// Kinetic plus potential energy of the bodies and linear couplings.
    fn mechanical_energy(&self, y: &[f64]) -> f64;
    /// Power fed in by the excitation, `Σ F_i ẋ_i`.
    fn input_power(&self, t: f64, y: &[f64]) -> f64;
    /// Power dissipated by viscous damping.
    fn viscous_power(&self, y: &[f64]) -> f64;

    /// Whether contact `j` sticks at `(t, y)`, for models that know it
    /// exactly (a holding-force law in its stick mode that can hold, `|f_hold| ≤
    /// f_s`; a switch-model contact crossing its band without holding is not
    /// stuck); `None` for smooth laws, whose stick is micro-slip judged by a
    /// threshold on `|v_rel|`.
    fn sticking(&self, j: usize, t: f64, y: &[f64]) -> Option<bool> {
        let _ = (j, t, y);
        None
    }

    /// Slip velocity of contact `j`: the part of the relative velocity that
    /// is not elastic deflection of the contact, `v_rel,j − ż_j` (LuGre:
    /// `σ0 |v_rel| z / g(v_rel)`, eq. 5). A stuck dynamic contact still moves
    /// elastically (`v_rel ≠ 0`) but hardly slips. The default, for laws
    /// without internal state, is `v_rel,j`.
    ///
    /// ```
    /// use stickslip::prelude::*;
    /// use stickslip::system::FrictionSystem;
    /// let law = LuGre::new(Stribeck::new(0.4, 0.3, 0.01, 2.0)?, 1e4, 100.0, 0.0)?;
    /// let osc = Oscillator::new(1.0, 0.0, 0.5, law, Zero)?;
    /// // undeflected bristles: all relative motion is elastic, no slip
    /// assert_eq!(osc.slip_velocity(0, 0.0, &[0.0, 0.3, 0.0]), 0.0);
    /// // steady sliding: all relative motion is slip
    /// let y = [0.0, -0.3, law.steady_state(0.3)];
    /// assert!((osc.slip_velocity(0, 0.0, &y) - 0.3).abs() < 1e-12);
    /// # Ok::<(), stickslip::Error>(())
    /// ```
    fn slip_velocity(&self, j: usize, t: f64, y: &[f64]) -> f64 {
        let _ = t;
        self.relative_velocity(j, y)
    }
}

//! The state and work types the stages of [`Twin::step`](super::Twin::step) share: the Newmark
//! state of the scalar (axial, torsion) and lateral DOF groups (MODEL.md §7), the assembled
//! linear system per DOF group (§1.2, §8), the working arrays of one step, the step's boundary
//! values, and the node state the probes report (SI, absolute speeds).

use crate::loads::bit::History;
use crate::loads::contact::ContactForce;
use crate::solver::{Blocks, Chain, Factor, M4, M5, V4};

/// Newmark state of a scalar DOF group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScalarState<const N: usize> {
    /// Displacement (axial u in m, or twist φ in rad).
    pub x: [f64; N],
    /// Velocity.
    pub v: [f64; N],
    /// Acceleration.
    pub a: [f64; N],
}

impl<const N: usize> ScalarState<N> {
    pub(super) fn zeros() -> Self {
        Self {
            x: [0.0; N],
            v: [0.0; N],
            a: [0.0; N],
        }
    }

    /// The start-of-step history of node `i`.
    pub(super) fn history(&self, i: usize) -> History {
        History {
            u: self.x[i],
            v: self.v[i],
            a: self.a[i],
        }
    }
}

/// Newmark state of the lateral DOFs `[v, w, θy, θz]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LateralState<const N: usize> {
    /// Displacement.
    pub x: [V4; N],
    /// Velocity.
    pub v: [V4; N],
    /// Acceleration.
    pub a: [V4; N],
}

impl<const N: usize> LateralState<N> {
    pub(super) fn zeros() -> Self {
        Self {
            x: [V4::zeros(); N],
            v: [V4::zeros(); N],
            a: [V4::zeros(); N],
        }
    }
}

/// The full state of one node, for probes and plots (SI, absolute speeds).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeState {
    /// Measured depth, m.
    pub depth_m: f64,
    /// Axial displacement (+ down), m.
    pub u_m: f64,
    /// Axial velocity, m/s.
    pub u_dot_m_s: f64,
    /// Lateral displacements (v, w), m.
    pub lateral_m: [f64; 2],
    /// Lateral velocities, m/s.
    pub lateral_dot_m_s: [f64; 2],
    /// Bending rotations (θy, θz), rad.
    pub bending_rad: [f64; 2],
    /// Twist relative to the wellhead φ, rad.
    pub twist_rad: f64,
    /// Absolute angular speed Ω + φ̇, rad/s.
    pub speed_rad_s: f64,
    /// Angular acceleration, rad/s².
    pub accel_rad_s2: f64,
    /// Contact normal force, N.
    pub contact_n: f64,
    /// Axial wall friction force on the node (+ down), N (0 with the paper's friction law).
    pub contact_axial_n: f64,
    /// Wall friction moment about the string axis, N·m.
    pub contact_torque_nm: f64,
}

/// The paper's four probe positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Probe {
    /// The wellhead (prescribed top).
    Wellhead,
    /// Top of the heavy-weight pipe.
    HwdpTop,
    /// Top of the BHA (first drill collar).
    BhaTop,
    /// The bit.
    Bit,
}

/// Sum over elements in the node ranges for mass, stiffness, damping; the linear system.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct System<const N: usize> {
    pub ax_k: Chain<N>,
    pub ax_m: Chain<N>,
    /// Fluid drag on the axial DOFs (diagonal).
    pub ax_c: [f64; N],
    pub to_k: Chain<N>,
    pub to_m: Chain<N>,
    pub to_c: [f64; N],
    pub la_k: Blocks<N>,
    pub la_m: Blocks<N>,
    /// Lateral fluid drag on v, w (diagonal).
    pub la_c: [f64; N],
    /// Effective (Newmark) axial and torsional matrices (constant) and their factorisations
    /// (all rows but the bit's).
    pub ax_hat: Chain<N>,
    pub to_hat: Chain<N>,
    pub ax_fact: Factor<N>,
    pub to_fact: Factor<N>,
    /// Effective lateral matrix of this step (K_N refreshed) and its diagonal inverses.
    pub la_hat: Blocks<N>,
    pub la_dinv: [M4; N],
    /// Constant gravity loads on the axial DOFs, N.
    pub gravity: [f64; N],
    /// Lateral weight toward the low side on the high-side DOF, −q sin i per node, N (zero
    /// without a survey).
    pub lat_gravity: [f64; N],
    /// Wellhead share: gravity of the top half element (N), fluid torsional drag (N·m·s/rad).
    pub top_gravity: f64,
    pub top_tors_drag: f64,
    /// Nodal mass times eccentricity, kg·m.
    pub ecc: [f64; N],
    pub any_ecc: bool,
    /// Static element axial forces (frozen geometric stiffness), N.
    pub frozen_n: [f64; N],
    pub frozen_t: [f64; N],
}

/// Working arrays of one step (iterates, right-hand sides, scratch).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Work<const N: usize> {
    pub ax_r: [f64; N],
    pub to_r: [f64; N],
    pub la_r: [V4; N],
    pub ax_x: [f64; N],
    pub to_x: [f64; N],
    pub la_x: [V4; N],
    pub scratch_a: [f64; N],
    pub scratch_b: [f64; N],
    pub scratch_c: [f64; N],
    pub scratch_d: [f64; N],
    pub la_tmp: [V4; N],
    /// Inverse Schur complements of the coupled torsion + lateral 5×5 block chain from the
    /// first wall-contact row down (direct solver with contact, `solve/direct.rs`).
    pub co_sinv: [M5; N],
    /// Per node, how the last two iterates of the direct solver's contact Newton differ
    /// (`FRICTION_FLIP`, `ENTERED` in `solve/direct.rs`): the next linearisation is safeguarded
    /// accordingly.
    pub contact_change: [u8; N],
    /// The axial factorisation with the axial wall friction's tangent (direct solver, the
    /// sliding law).
    pub ax_fric: Factor<N>,
    /// The step whose lateral factorisation `la_sinv`/`la_w` holds (direct solver).
    pub factored_step: u64,
    /// First row from which `la_sinv`/`la_w` do not hold this step's constant lateral matrix
    /// (below it the direct solver used the coupled contact chain); N: all rows valid.
    pub la_fact_from: usize,
    pub la_sinv: [M4; N],
    pub la_w: [M4; N],
    pub la_rhs: [V4; N],
    /// Contact evaluated at the current iterate.
    pub contact: [ContactForce; N],
    /// Bit results of the current iterate.
    pub bit_force: f64,
    pub bit_torque: f64,
    pub bit_stuck: bool,
}

impl<const N: usize> Work<N> {
    /// Zeroed arrays, no factorisation held, bit stuck.
    pub(super) fn zeros() -> Self {
        Self {
            ax_r: [0.0; N],
            to_r: [0.0; N],
            la_r: [V4::zeros(); N],
            ax_x: [0.0; N],
            to_x: [0.0; N],
            la_x: [V4::zeros(); N],
            scratch_a: [0.0; N],
            scratch_b: [0.0; N],
            scratch_c: [0.0; N],
            scratch_d: [0.0; N],
            la_tmp: [V4::zeros(); N],
            co_sinv: [M5::zeros(); N],
            contact_change: [0; N],
            ax_fric: Factor {
                inv: [0.0; N],
                cp: [0.0; N],
            },
            factored_step: u64::MAX,
            la_fact_from: N,
            la_sinv: [M4::zeros(); N],
            la_w: [M4::zeros(); N],
            la_rhs: [V4::zeros(); N],
            contact: [ContactForce::default(); N],
            bit_force: 0.0,
            bit_torque: 0.0,
            bit_stuck: true,
        }
    }
}

/// Per-step boundary values the solvers need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepLoads {
    /// Top speed during the step, rad/s.
    pub omega: f64,
    /// Rock-surface position u_r relative to the top (the frame of the axial DOFs), m.
    pub rock_u: f64,
    /// Rock-surface velocity in that frame (minus the top's feed speed), m/s.
    pub rock_v: f64,
    /// The top's feed speed during the step (absolute axial speed = stored + this), m/s.
    pub top_v: f64,
    /// W_a sin(nθ_top), N.
    pub harmonic: f64,
    /// The static WOB the axial boundary holds this step (the feed's WOB, or the set-point with
    /// the applied-force bit), N: the recovery state's bit force.
    pub w_static: f64,
    /// W(t) = W0 + harmonic, N.
    pub w_applied: f64,
}

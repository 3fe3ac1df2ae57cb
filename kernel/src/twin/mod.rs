//! `Twin<N>`: the drill-string digital twin with N elements. It owns every array of the model and
//! state; [`Twin::step`] is the list of the stages of one fixed time step, one file each (the
//! rapier `physics_pipeline/` pattern: a step's stages as files under the type they extend):
//!
//! 1. **input** (`input.rs`) — validate the surface input field by field, hold the
//!    last good value of a rejected or missing channel, re-anchor the input clock; hold a
//!    channel that contradicts another (bit below the hole, hook load below the block while
//!    rotating, negative flow, a bit-depth jump); then the rig's operating state
//!    (`crate::operation`) from the held channels; at the end of a slips period whose string
//!    length (bit depth + block position) differs from the twin's, the re-mesh to it
//!    (`remesh.rs`, issue 14 item 3: a stand added or laid down; the twin restarts from the
//!    static state at the new length);
//! 2. **estimator** (`correct.rs`) — the online estimator's innovations (docs/estimation.md),
//!    and its corrections applied: friction scales written into the model, the top-speed
//!    correction and the WOB offset;
//! 3. **top drive** (`drive.rs`, `boundary.rs`) — the top's speed for the step: the measured
//!    one (kinematic, MODEL.md §3.1) or the top drive's as a machine ([`crate::top_drive`],
//!    `[top_drive] mode = "machine"`, driven by the speed set-point); it is piecewise constant
//!    per step either way: the relative
//!    twist rates jump by −ΔΩ so that absolute speeds stay continuous (MODEL.md §3.1 twist
//!    formulation); the clock, the top angle and the boundary loads of the step;
//! 4. **assemble** (`assemble.rs`) — refresh the geometric stiffness K_N once per step (§2.3),
//!    the effective lateral blocks, and the Newmark right-hand side R̂ (§7, eq. 13) with gravity,
//!    fluid drag on the rigid rotation, eccentric mass (§1.4) and tool pulses (§5);
//!    With a mud motor (`motor.rs`) its torque pair is added to the right-hand side;
//! 5. **solve** (`solve/`) — bounded node iteration (§8) or direct block solve (§8.4), with bit
//!    (§3.2, §4) and contact (§6) inside;
//! 6. **update** (`update.rs`) — Newmark velocities and accelerations (eqs. 11–12);
//! 7. **output** (`output.rs`, `recover.rs`) — a non-finite or diverged state is detected and
//!    reset to the defined recovery state (the static state of `static_state.rs`); then
//!    reactions, probes, stick state and severity.
//!
//! `state.rs` holds the state and work types the stages share; `cut.rs` the depth-of-cut bit
//! law's bottom-hole profile and moving rock (issue 15 item 1), which stages 3, 5, 6 and the
//! static state call into.
//!
//! Twist formulation: the torsional DOF stored is φ = θx − θ_top (MODEL.md §3.1), so nothing
//! grows without bound; fluid drag, bit and contact friction use the absolute speed Ω + φ̇.
//! Stretch formulation, the same for the axial DOF: stored u − u_top, with the top fed by the
//! WOB set-point through [`crate::feed`] (never a jump of the rock, PHYSICS-REVIEW §C1); fluid
//! drag and the rock dashpot use the absolute speed u̇ + u̇_top, and [`Twin::node`] reports the
//! absolute u and u̇.

mod assemble;
mod boundary;
mod correct;
mod cut;
mod drive;
mod input;
mod motor;
mod output;
mod recover;
mod remesh;
mod solve;
mod state;
mod static_state;
mod update;

use drilltwin_shared::config::{Config, ConfigError, GeometricUpdate, Initial, Solver};
use drilltwin_shared::units::kn_to_n;
use drilltwin_shared::wire::{Estimate, Health, SurfaceInput};

use crate::estimate::estimator::{self, Estimator};
use crate::estimate::severity::Severity;
use crate::feed::{Feed, FeedParams};
use crate::loads::cutting::Profile;
use crate::model::Model;
use crate::newmark::Newmark;
use crate::operation::{Classifier, RigParams};
use crate::solver::V4;
use crate::top_drive::{Drive, DriveParams};

pub use input::{
    BLOCK_POSITION_RANGE_M, FLOW_ZERO_TOLERANCE_M3_S, MAX_DEPTH_M, MAX_FLOW_M3_S,
    MAX_STANDPIPE_PRESSURE_PA, TIME_REANCHOR_STEPS,
};
pub use recover::DIVERGED_ABS;
pub use remesh::{MIN_PIPE_ELEMENT_M, RemeshError};
pub use state::{LateralState, NodeState, Probe, ScalarState};
pub(crate) use state::{StepLoads, System, Work};

/// The drill-string twin with `N` elements (N free nodes; node N − 1 is the bit).
#[derive(Debug, Clone, PartialEq)]
pub struct Twin<const N: usize> {
    pub(crate) model: Model<N>,
    pub(crate) nm: Newmark,
    pub(crate) solver: Solver,
    pub(crate) max_sweeps: u32,
    pub(crate) tolerance: f64,
    pub(crate) geometric: GeometricUpdate,
    pub(crate) sys: System<N>,
    pub(crate) ax: ScalarState<N>,
    pub(crate) to: ScalarState<N>,
    pub(crate) la: LateralState<N>,
    pub(crate) work: Work<N>,
    pub(crate) loads: StepLoads,
    /// Bit stuck at the start of the step.
    pub(crate) stuck: bool,
    /// The lateral DOFs are live. While false, lateral state and forcing are exactly zero (no
    /// eccentric mass, no perturbation), so the homogeneous lateral system stays exactly zero and
    /// its refresh and solve are skipped: an exact shortcut, not an approximation.
    pub(crate) lateral_live: bool,
    /// Free-hanging bit displacement (W = 0) and the string's axial compliance at the bit.
    bit_u_free: f64,
    bit_compliance: f64,
    /// The rock surface in the hole (absolute; the top's initial frame), m.
    rock_u: f64,
    /// The bottom-hole profile of the depth-of-cut law (`cut.rs`; unused with the paper's law)
    /// and the hole depth of the static state the top's follow counts from, m.
    profile: Profile,
    hole_ref: f64,
    /// The axial top feed from the WOB set-point (`crate::feed`) and its parameters.
    feed: Feed,
    feed_params: FeedParams,
    /// The feed's lift mode off bottom ([`FeedParams::lift`]) and the feed WOB when the twin
    /// was last fed by the set-point (the top's place on bottom that the lift is measured
    /// from), N.
    lift_params: FeedParams,
    lift_base_n: f64,
    steps: u64,
    time: f64,
    theta_top: f64,
    omega: f64,
    last_good: SurfaceInput,
    /// Consecutive steps whose input time was finite but behind the held time (and
    /// non-decreasing among themselves), and the latest such time: see [`TIME_REANCHOR_STEPS`].
    time_behind: u32,
    time_behind_last: f64,
    /// The channels ([`drilltwin_shared::wire::Channels`] bits) accepted at least once: a
    /// measured channel's held value before its first good one is the construction default,
    /// not a measurement, and the operating-state classifier must not read it.
    seen: u32,
    /// Consecutive steps whose bit depth jumped by more than `rig.max_depth_jump_m` from the
    /// held one (see [`drilltwin_shared::wire::Health::DEPTH_JUMP`]).
    depth_jump_steps: u32,
    /// `[rig]` in SI and the operating-state classifier (`crate::operation`).
    rig: RigParams,
    classifier: Classifier,
    tool_on_since: Option<f64>,
    severity: Severity,
    /// The online estimator (docs/estimation.md; it holds the configured bit-law parameters it
    /// identifies).
    estimator: Estimator,
    /// The configured wellbore contact friction μ_w the estimator's wall-friction scale scales.
    mu_wall_nominal: f64,
    /// The μ_w currently written into `model.wall` (the nominal one until the scale moves).
    mu_wall_applied: f64,
    /// Buoyed weight of the string G_b, N (the estimator's static axial balance).
    buoyed_weight: f64,
    /// The top drive as a machine (`[top_drive] mode = "machine"`): its parameters (None: the
    /// kinematic top), its state, and the top half-element's inertia it carries, kg·m².
    drive_params: Option<DriveParams>,
    drive: Drive,
    drive_j_extra: f64,
    /// The top is held (string in the slips): top speed 0 whatever the input ([`Twin::hold_top`]).
    top_held: bool,
    /// The mud motor (`[motor]`, `motor.rs`): its law and place in the chain.
    motor: Option<motor::MotorPlace>,
    /// The configuration the twin was built from, its top pipe section at the string length
    /// of the last re-mesh: [`Twin::remesh`] rebuilds the model from it as construction does.
    cfg: Config,
    /// The re-mesh rule's state (`remesh.rs`).
    remesh: remesh::Remesh,
    estimate: Estimate,
}

impl<const N: usize> Twin<N> {
    /// Build a twin from a configuration, validated up front.
    pub fn new(cfg: &Config) -> Result<Self, ConfigError> {
        if N < 2 {
            return Err(ConfigError::TooFewElements {
                elements: cfg.sim.elements,
                sections: 2,
            });
        }
        let mut model = Model::<N>::new(cfg)?;
        let motor = motor::place(&mut model, cfg)?;
        let nm = Newmark::new(cfg.sim.dt_s, cfg.sim.newmark_gamma, cfg.sim.newmark_beta);
        let sys = System::assemble(&model, &nm);
        let zero_input = SurfaceInput::new(0.0, 0.0, model.wob, false);
        let mut twin = Self {
            nm,
            solver: cfg.sim.solver,
            max_sweeps: cfg.sim.max_sweeps,
            tolerance: cfg.sim.tolerance,
            geometric: cfg.sim.geometric_update,
            sys,
            ax: ScalarState::zeros(),
            to: ScalarState::zeros(),
            la: LateralState::zeros(),
            work: Work::zeros(),
            loads: StepLoads::default(),
            stuck: true,
            lateral_live: false,
            bit_u_free: 0.0,
            bit_compliance: 0.0,
            rock_u: 0.0,
            profile: Profile::new(model.cut.map_or(1.0, |c| c.blades)),
            hole_ref: 0.0,
            feed: Feed::new(model.wob),
            feed_params: FeedParams::new(1.0, 1.0, 0.0, cfg.sim.dt_s),
            lift_params: FeedParams::new(1.0, 1.0, 0.0, cfg.sim.dt_s),
            lift_base_n: model.wob,
            steps: 0,
            time: 0.0,
            theta_top: 0.0,
            omega: 0.0,
            last_good: zero_input,
            time_behind: 0,
            time_behind_last: 0.0,
            seen: 0,
            depth_jump_steps: 0,
            rig: RigParams::new(cfg, cfg.sim.dt_s),
            classifier: Classifier::new(cfg.sim.dt_s),
            tool_on_since: None,
            severity: Severity::new(cfg.sim.severity_window_s, cfg.sim.dt_s),
            estimator: Estimator::new(estimator::Params::new(
                &cfg.estimator,
                {
                    let (law, nominal) = Self::ident_law(&model);
                    estimator::BitParams::new(&cfg.estimator, law, nominal)
                },
                model.elem[0].gj,
                model.elem[0].rho_j,
                cfg.sim.dt_s,
            )),
            mu_wall_nominal: cfg.contact.friction,
            mu_wall_applied: cfg.contact.friction,
            buoyed_weight: 0.0,
            drive_params: None,
            drive: Drive::default(),
            drive_j_extra: 0.0,
            top_held: false,
            motor,
            cfg: cfg.clone(),
            remesh: remesh::Remesh::new(cfg),
            estimate: Estimate::default(),
            model,
        };
        let (omega, _) = twin.initial_point();
        twin.last_good.surface_speed_rad_s = omega;
        twin.settle();
        twin.init_drive(omega);
        twin.estimate = twin.make_estimate(0.0, 0, 0.0, Health(0));
        Ok(twin)
    }

    /// The configured initial top speed (rad/s) and WOB (N): `sim.initial`.
    fn initial_point(&self) -> (f64, f64) {
        match self.cfg.sim.initial {
            Initial::Rest => (0.0, self.model.wob),
            Initial::Steady => (self.model.surface_speed, self.model.wob),
        }
    }

    /// What construction computes from the model and its assembled system, for [`Twin::new`]
    /// and [`Twin::remesh`] alike: the motor's dashpot, the buoyed weight, the static
    /// compliance and the rock position, the feed's parameters, the static state at the
    /// configured initial point with the frozen geometric stiffness taken there, and the
    /// lateral blocks.
    fn settle(&mut self) {
        self.assemble_motor();
        // A surveyed well loads the lateral DOFs from the start (weight, tension × curvature).
        self.lateral_live = self.sys.any_ecc || self.model.placement.is_some();
        self.buoyed_weight = self.sys.top_gravity + self.sys.gravity.iter().sum::<f64>();
        self.calibrate_bit();
        self.rock_u = self.rock_position(self.model.wob);
        let op = &self.cfg.operation;
        let dt = self.nm.dt;
        self.feed_params = FeedParams::new(
            op.wob_feed_time_constant_s,
            kn_to_n(op.wob_feed_rate_kn_s),
            self.top_to_rock_compliance(),
            dt,
        );
        self.lift_params = FeedParams::lift(self.top_to_rock_compliance(), dt);
        let (omega, wob) = self.initial_point();
        self.set_static_state(omega, wob);
        // Frozen geometric stiffness: the initial static tension and torque.
        for e in 0..N {
            self.sys.frozen_n[e] = self.element_force(e);
            self.sys.frozen_t[e] = self.element_torque(e);
        }
        self.refresh_lateral();
    }

    /// Advance the twin by one fixed time step with surface input `input`, and return the
    /// estimate at the end of the step. Never panics; non-finite or implausible input is
    /// rejected field by field (last good value held, flagged), and a non-finite state is reset.
    pub fn step(&mut self, input: &SurfaceInput) -> Estimate {
        let mut health = self.accept_input(input);
        self.classify();
        self.follow_string_length(&mut health);
        let (omega, w0) = self.apply_estimator(health);
        let omega = self.top_speed(omega, &mut health);
        self.apply_boundary(omega, w0);
        self.assemble(&mut health);
        self.motor_loads(&mut health);
        let (sweeps, residual) = self.solve(&mut health);
        self.update();
        self.output(omega, sweeps, residual, health)
    }

    /// The model (geometry, properties, probes).
    pub fn model(&self) -> &Model<N> {
        &self.model
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.nm.dt
    }

    /// Twin time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The last estimate.
    pub fn estimate(&self) -> &Estimate {
        &self.estimate
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The operating state and pumps flag of the last step (`crate::operation`).
    pub fn operating_state(
        &self,
    ) -> (
        drilltwin_shared::wire::OperatingState,
        drilltwin_shared::wire::Pumps,
    ) {
        (self.classifier.state(), self.classifier.pumps())
    }

    /// Is the impact tool running (switched on, with enough flow when a flow channel is valid)?
    pub fn tool_running(&self) -> bool {
        self.tool_on_since.is_some()
    }

    /// The axial top feed: its WOB (N), the top position (m, + down from the initial static
    /// state) and the top's feed speed in the last step (m/s). The absolute axial displacement
    /// and speed of a node are the stored ones plus these ([`Twin::node`] reports them so).
    /// With the applied-force bit (Option A) the feed is not used: the top stays at 0 and the
    /// bit force is the set-point.
    pub fn axial_top(&self) -> (f64, f64, f64) {
        (
            self.feed.wob_n(),
            self.feed.position_m(),
            self.feed.speed_m_s(),
        )
    }

    /// The static axial compliance from the top to the rock, C_string + 1/k_r (m/N): how far
    /// the top feeds per newton of WOB (≈ 6.7 µm/N for the paper string).
    pub fn axial_compliance_m_n(&self) -> f64 {
        self.feed_params.compliance_m_n
    }

    /// Size of this twin in bytes (all state lives inline).
    pub const fn size_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// Set the lateral displacement and velocity of node `i` (a what-if perturbation, also used
    /// by tests to push a node into the wall). Ignored for the bit (restrained) or out of range.
    pub fn perturb_lateral(&mut self, i: usize, pos_m: [f64; 2], vel_m_s: [f64; 2]) {
        if i + 1 >= N || !pos_m.iter().chain(vel_m_s.iter()).all(|x| x.is_finite()) {
            return;
        }
        self.la.x[i][0] = pos_m[0];
        self.la.x[i][1] = pos_m[1];
        self.la.v[i][0] = vel_m_s[0];
        self.la.v[i][1] = vel_m_s[1];
        self.la.a[i] = V4::zeros();
        if !self.lateral_live {
            self.lateral_live = true;
            self.refresh_lateral();
        }
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Twins for the stage unit tests.
    use super::Twin;
    use drilltwin_shared::config::{Config, Initial};

    /// The paper case (tool on) at 32 elements, starting as configured by `f`.
    pub fn paper(f: impl FnOnce(&mut Config)) -> Twin<32> {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        cfg.sim.initial = Initial::Steady;
        f(&mut cfg);
        Twin::<32>::new(&cfg).expect("valid paper case")
    }
}

//! `Twin<N>`: the drill-string digital twin with N elements. Owns every array of the model and
//! state; [`Twin::step`] strings the stages of one fixed time step together:
//!
//! 1. **input** — validate the surface input, hold the last good value of a rejected channel;
//! 2. **top drive** — the top speed is piecewise constant per step: the relative twist rates
//!    jump by −ΔΩ so that absolute speeds stay continuous (MODEL.md §3.1 twist formulation);
//! 3. **assemble** — refresh the geometric stiffness K_N once per step (§2.3), the effective
//!    lateral blocks, and the Newmark right-hand side R̂ (§7, eq. 13) with gravity, fluid drag
//!    on the rigid rotation, eccentric mass (§1.4) and tool pulses (§5);
//! 4. **solve** — bounded node iteration (§8) or direct block solve (§8.4), with bit (§3.2, §4)
//!    and contact (§6) inside;
//! 5. **update** — Newmark velocities and accelerations (eqs. 11–12);
//! 6. **estimate** — reactions, probes, stick state and severity; a non-finite state is detected
//!    and reset to the defined recovery state.
//!
//! Twist formulation: the torsional DOF stored is φ = θx − θ_top (MODEL.md §3.1), so nothing
//! grows without bound; fluid drag, bit and contact friction use the absolute speed Ω + φ̇.

use drilltwin_shared::config::{Config, ConfigError, GeometricUpdate, Initial, Solver};
use drilltwin_shared::wire::{Channels, Estimate, Health, SurfaceInput};

use crate::bit::{self, Axial, History};
use crate::contact::ContactForce;
use crate::element;
use crate::estimator::Severity;
use crate::model::Model;
use crate::newmark::Newmark;
use crate::observer::{self, Observer};
use crate::solver::{Blocks, Chain, Factor, M4, M5, V4, thomas};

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
    fn zeros() -> Self {
        Self {
            x: [0.0; N],
            v: [0.0; N],
            a: [0.0; N],
        }
    }
    fn history(&self, i: usize) -> History {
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
    fn zeros() -> Self {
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
    /// first wall-contact row down (direct solver with contact, [`crate::solver::direct`]).
    pub co_sinv: [M5; N],
    /// Per node, how the last two iterates of the direct solver's contact Newton differ
    /// ([`crate::solver::direct::FRICTION_FLIP`], [`crate::solver::direct::ENTERED`]): the next
    /// linearisation is safeguarded accordingly.
    pub contact_change: [u8; N],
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

/// Per-step boundary values the solvers need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct StepLoads {
    /// Top speed during the step, rad/s.
    pub omega: f64,
    /// Rock-surface position u_r, m.
    pub rock_u: f64,
    /// W_a sin(nθ_top), N.
    pub harmonic: f64,
    /// W(t) = W0 + harmonic, N.
    pub w_applied: f64,
}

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
    steps: u64,
    time: f64,
    theta_top: f64,
    omega: f64,
    last_good: SurfaceInput,
    /// Consecutive steps whose input time was finite but behind the held time (and
    /// non-decreasing among themselves), and the latest such time: see [`TIME_REANCHOR_STEPS`].
    time_behind: u32,
    time_behind_last: f64,
    tool_on_since: Option<f64>,
    severity: Severity,
    /// The online estimator (docs/estimation.md) and the configured μ_c, μ_s it scales.
    observer: Observer,
    mu_nominal: (f64, f64),
    /// The configured wellbore contact friction μ_w the estimator's wall-friction scale scales.
    mu_wall_nominal: f64,
    /// The μ_w currently written into `model.wall` (the nominal one until the scale moves).
    mu_wall_applied: f64,
    /// Buoyed weight of the string G_b, N (the estimator's static axial balance).
    buoyed_weight: f64,
    estimate: Estimate,
}

/// After this many consecutive steps whose input time is finite, behind the held time and
/// non-decreasing among themselves, the input clock is taken as the new time base (accepted,
/// no longer flagged). Without it a single far-future time stamp (a glitch such as 1e300 s)
/// would be held forever and every later input flagged `HELD_TIME` (found by the input property
/// test, tests/kernel_input_props.rs).
pub const TIME_REANCHOR_STEPS: u32 = 64;

/// A state value (SI: m, rad, m/s, rad/s, m/s², rad/s²) beyond this magnitude means the step
/// diverged: it is reset like a non-finite state (`STATE_RECOVERED`). Far above anything
/// physical (a 1e15 N/m^1.5 contact impact gives ≈ 1e9 m/s²), far below overflow.
pub const DIVERGED_ABS: f64 = 1.0e12;

/// Relative floor of the convergence measure (MODEL.md §8.2: absolute floors ≈ 1e-12).
pub(crate) const INC_FLOOR: f64 = 1e-12;

impl<const N: usize> Twin<N> {
    /// Build a twin from a configuration, validated up front.
    pub fn new(cfg: &Config) -> Result<Self, ConfigError> {
        if N < 2 {
            return Err(ConfigError::TooFewElements {
                elements: cfg.sim.elements,
                sections: 2,
            });
        }
        let model = Model::<N>::new(cfg)?;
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
            work: Work {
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
                factored_step: u64::MAX,
                la_fact_from: N,
                la_sinv: [M4::zeros(); N],
                la_w: [M4::zeros(); N],
                la_rhs: [V4::zeros(); N],
                contact: [ContactForce::default(); N],
                bit_force: 0.0,
                bit_torque: 0.0,
                bit_stuck: true,
            },
            loads: StepLoads::default(),
            stuck: true,
            lateral_live: false,
            bit_u_free: 0.0,
            bit_compliance: 0.0,
            steps: 0,
            time: 0.0,
            theta_top: 0.0,
            omega: 0.0,
            last_good: zero_input,
            time_behind: 0,
            time_behind_last: 0.0,
            tool_on_since: None,
            severity: Severity::new(cfg.sim.severity_window_s, cfg.sim.dt_s),
            observer: Observer::new(observer::Params::new(
                &cfg.estimator,
                model.elem[0].gj,
                model.elem[0].rho_j,
                cfg.sim.dt_s,
            )),
            mu_nominal: (model.bit.mu_c, model.bit.mu_s),
            mu_wall_nominal: cfg.contact.friction,
            mu_wall_applied: cfg.contact.friction,
            buoyed_weight: 0.0,
            estimate: Estimate::default(),
            model,
        };
        twin.lateral_live = twin.sys.any_ecc;
        twin.buoyed_weight = twin.sys.top_gravity + twin.sys.gravity.iter().sum::<f64>();
        twin.calibrate_bit();
        let (omega, wob) = match cfg.sim.initial {
            Initial::Rest => (0.0, twin.model.wob),
            Initial::Steady => (twin.model.surface_speed, twin.model.wob),
        };
        twin.last_good.surface_speed_rad_s = omega;
        twin.set_static_state(omega, wob);
        // Frozen geometric stiffness: the initial static tension and torque.
        for e in 0..N {
            twin.sys.frozen_n[e] = twin.element_force(e);
            twin.sys.frozen_t[e] = twin.element_torque(e);
        }
        twin.refresh_lateral();
        twin.estimate = twin.make_estimate(0.0, 0, 0.0, Health(0));
        Ok(twin)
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

    /// Size of this twin in bytes (all state lives inline).
    pub const fn size_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    // ---------------------------------------------------------------------------------------
    // Static states

    /// Static axial solve `K u = gravity − F_bit e_bit` and the rock position that gives W0.
    fn calibrate_bit(&mut self) {
        let (mut u, mut w) = ([0.0; N], [0.0; N]);
        let mut rhs = self.sys.gravity;
        thomas(
            &self.sys.ax_k.d,
            &self.sys.ax_k.o,
            &rhs,
            None,
            &mut u,
            &mut w,
        );
        self.bit_u_free = u[N - 1];
        rhs = [0.0; N];
        rhs[N - 1] = -1.0;
        thomas(
            &self.sys.ax_k.d,
            &self.sys.ax_k.o,
            &rhs,
            None,
            &mut u,
            &mut w,
        );
        self.bit_compliance = -u[N - 1];
    }

    /// Rock-surface position for WOB set-point `w0` (static bit force = w0).
    fn rock_position(&self, w0: f64) -> f64 {
        let k_r = match self.model.bit_axial {
            Axial::RockSpring { stiffness, .. } => stiffness,
            Axial::Force => f64::INFINITY,
        };
        self.bit_u_free - w0 * (self.bit_compliance + 1.0 / k_r)
    }

    /// Set the state to static axial equilibrium at bit force `w0` and, if `omega > 0`, uniform
    /// rotation at `omega` with the steady wind-up (bit slipping); otherwise at rest, bit stuck.
    fn set_static_state(&mut self, omega: f64, w0: f64) {
        self.ax = ScalarState::zeros();
        self.to = ScalarState::zeros();
        self.la = LateralState::zeros();
        let mut rhs = self.sys.gravity;
        rhs[N - 1] -= w0;
        let mut w = [0.0; N];
        thomas(
            &self.sys.ax_k.d,
            &self.sys.ax_k.o,
            &rhs,
            None,
            &mut self.ax.x,
            &mut w,
        );
        if omega != 0.0 {
            let mut r = [0.0; N];
            for (i, ri) in r.iter_mut().enumerate() {
                *ri = -self.sys.to_c[i] * omega;
            }
            r[N - 1] -= self.model.bit.slip_torque(w0, omega);
            thomas(
                &self.sys.to_k.d,
                &self.sys.to_k.o,
                &r,
                None,
                &mut self.to.x,
                &mut w,
            );
            self.stuck = false;
        } else {
            self.stuck = true;
        }
        self.omega = omega;
        self.work.ax_x = self.ax.x;
        self.work.to_x = self.to.x;
        self.work.bit_force = w0;
        self.work.bit_stuck = self.stuck;
        self.work.bit_torque = if omega != 0.0 {
            self.model.bit.slip_torque(w0, omega)
        } else {
            0.0
        };
        self.work.contact = [ContactForce::default(); N];
    }

    // ---------------------------------------------------------------------------------------
    // Element forces from the current state

    fn element_force(&self, e: usize) -> f64 {
        let up = if e > 0 { self.ax.x[e - 1] } else { 0.0 };
        let p = &self.model.elem[e];
        p.ea * (self.ax.x[e] - up) / p.length
    }

    fn element_torque(&self, e: usize) -> f64 {
        let up = if e > 0 { self.to.x[e - 1] } else { 0.0 };
        let p = &self.model.elem[e];
        p.gj * (self.to.x[e] - up) / p.length
    }

    /// Refresh the effective lateral blocks with the geometric stiffness of this step and invert
    /// their diagonals (MODEL.md §2.3: once per step).
    fn refresh_lateral(&mut self) -> bool {
        let nm = self.nm;
        let beta = self.model.beta;
        let alpha = self.model.alpha;
        let kl = 1.0 + nm.a1 * beta;
        let km = nm.a0 + nm.a1 * alpha;
        for i in 0..N {
            self.sys.la_hat.d[i] = self.sys.la_k.d[i] * kl + self.sys.la_m.d[i] * km;
            let c = nm.a1 * self.sys.la_c[i];
            self.sys.la_hat.d[i][(0, 0)] += c;
            self.sys.la_hat.d[i][(1, 1)] += c;
            self.sys.la_hat.o[i] = self.sys.la_k.o[i] * kl + self.sys.la_m.o[i] * km;
        }
        if self.geometric != GeometricUpdate::Off {
            for e in 0..N {
                let (n_e, t_e) = match self.geometric {
                    GeometricUpdate::Frozen => (self.sys.frozen_n[e], self.sys.frozen_t[e]),
                    _ => (self.element_force(e), self.element_torque(e)),
                };
                let p = &self.model.elem[e];
                let half = p.q * p.length / 2.0;
                let kg = element::geometric_axial(n_e + half, n_e - half, p.length)
                    + element::geometric_torsion(t_e, p.length);
                add_element_blocks(&mut self.sys.la_hat, e, &kg);
            }
        }
        // Bit: lateral displacement restrained (v = w = 0), rotations free (MODEL.md §3.2).
        let b = N - 1;
        for k in 0..2 {
            for j in 0..4 {
                self.sys.la_hat.d[b][(k, j)] = 0.0;
                self.sys.la_hat.d[b][(j, k)] = 0.0;
                self.sys.la_hat.o[b][(j, k)] = 0.0;
            }
            self.sys.la_hat.d[b][(k, k)] = 1.0;
        }
        let mut ok = true;
        if self.solver != Solver::NodeIteration {
            return ok;
        }
        for i in 0..N {
            match self.sys.la_hat.d[i].try_inverse() {
                Some(inv) => self.sys.la_dinv[i] = inv,
                None => {
                    ok = false;
                    self.sys.la_dinv[i] = M4::zeros();
                }
            }
        }
        ok
    }

    // ---------------------------------------------------------------------------------------
    // The step

    /// Advance the twin by one fixed time step with surface input `input`, and return the
    /// estimate at the end of the step. Never panics; non-finite or implausible input is
    /// rejected field by field (last good value held, flagged), and a non-finite state is reset.
    pub fn step(&mut self, input: &SurfaceInput) -> Estimate {
        let mut health = self.accept_input(input);
        let good = self.last_good;
        let nm = self.nm;

        // Estimator (docs/estimation.md): innovations against the previous step's outputs, then
        // the top-speed correction, the friction scale and the WOB offset for this step.
        let (mut omega_new, mut w0) = (good.surface_speed_rad_s, good.wob_setpoint_n);
        if self.observer.enabled() {
            let torque = (!health.has(Health::HELD_TORQUE)).then_some(good.surface_torque_nm);
            let hook = (!health.has(Health::HELD_HOOK_LOAD)).then_some(good.hook_load_n);
            let nominal = crate::bit::BitLaw {
                mu_c: self.mu_nominal.0,
                mu_s: self.mu_nominal.1,
                ..self.model.bit
            };
            self.observer.update(
                torque,
                hook,
                self.estimate.surface_torque_nm,
                self.estimate.hook_load_n,
                self.buoyed_weight,
                nominal.slip_torque(w0, omega_new),
                w0,
                // the twin's wellbore friction torque (resisting positive), previous step
                -self.work.contact.iter().map(|c| c.torque).sum::<f64>(),
            );
            let s = self.observer.friction_scale();
            self.model.bit.mu_c = self.mu_nominal.0 * s;
            self.model.bit.mu_s = self.mu_nominal.1 * s;
            // Only written when the scale moved (a loop over every node's wall otherwise costs
            // ≈ 8 Ir per node on every step: benches/README, gungraun).
            let mu_w = self.mu_wall_nominal * self.observer.wall_friction_scale();
            if mu_w != self.mu_wall_applied {
                for wall in self.model.wall.iter_mut().flatten() {
                    wall.friction = mu_w;
                }
                self.mu_wall_applied = mu_w;
            }
            omega_new += self.observer.speed_correction();
            w0 = (w0 + self.observer.wob_offset()).max(0.0);
        }

        // Top drive: piecewise-constant speed per step; absolute node speeds stay continuous.
        let d_omega = omega_new - self.omega;
        if d_omega != 0.0 {
            for v in self.to.v.iter_mut() {
                *v -= d_omega;
            }
        }
        self.omega = omega_new;
        self.steps += 1;
        self.time = self.steps as f64 * nm.dt;
        self.theta_top = wrap_angle(self.theta_top + omega_new * nm.dt);

        // Boundary loads of this step.
        let harmonic = self.model.wob_amplitude * libm::sin(self.model.bit_factor * self.theta_top);
        self.loads = StepLoads {
            omega: omega_new,
            rock_u: self.rock_position(w0),
            harmonic,
            w_applied: (w0 + harmonic).max(0.0),
        };
        let tool_on = good.tool_on != 0 && self.model.tool.is_some();
        self.tool_on_since = match (tool_on, self.tool_on_since) {
            (true, None) => Some(self.time - nm.dt),
            (true, s) => s,
            (false, _) => None,
        };

        // Assemble.
        if self.lateral_live
            && self.geometric == GeometricUpdate::PerStep
            && !self.refresh_lateral()
        {
            health.0 |= Health::STATE_RECOVERED;
        }
        self.assemble_rhs();

        // Solve.
        let (sweeps, residual) = match self.solver {
            Solver::NodeIteration => self.solve_node_iteration(),
            Solver::Direct => self.solve_direct(),
        };
        // A non-finite convergence measure is as unconverged as it gets (and must not reach
        // the estimate).
        let residual = if residual.is_finite() {
            residual
        } else {
            f64::MAX
        };
        if residual > self.tolerance {
            health.0 |= Health::NOT_CONVERGED;
        }

        // Update.
        for i in 0..N {
            (self.ax.x[i], self.ax.v[i], self.ax.a[i]) =
                nm.update(self.work.ax_x[i], self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            (self.to.x[i], self.to.v[i], self.to.a[i]) =
                nm.update(self.work.to_x[i], self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        if self.lateral_live {
            for i in 0..N {
                let x1 = self.work.la_x[i];
                let a1 = (x1 - self.la.x[i]) * nm.a0 - self.la.v[i] * nm.a2 - self.la.a[i] * nm.a3;
                self.la.v[i] += self.la.a[i] * nm.a6 + a1 * nm.a7;
                self.la.a[i] = a1;
                self.la.x[i] = x1;
            }
        }
        self.stuck = self.work.bit_stuck;

        // Estimate (with recovery from a non-finite or diverged state, and from an estimate
        // that would carry a non-finite number: derived values such as the contact force or
        // the reactions can overflow while the state itself is still finite).
        if !self.state_sane() {
            self.recover(omega_new, w0, &mut health);
        }
        let est = self.make_estimate(good.time_s, sweeps, residual, health);
        self.estimate = if estimate_finite(&est) {
            est
        } else {
            self.recover(omega_new, w0, &mut health);
            self.make_estimate(good.time_s, sweeps, residual, health)
        };
        self.estimate
    }

    /// Reset to the defined recovery state (static equilibrium at the held set-points).
    fn recover(&mut self, omega: f64, w0: f64, health: &mut Health) {
        health.0 |= Health::STATE_RECOVERED;
        log::warn!(
            "drilltwin: non-finite or diverged state at t = {} s; reset to steady state",
            self.time
        );
        self.set_static_state(omega, w0);
        self.severity.reset();
        self.observer.reset_injection();
        self.refresh_lateral();
    }

    /// Validate the input field by field against the model's limits; update the held values.
    fn accept_input(&mut self, input: &SurfaceInput) -> Health {
        let mut h = 0u32;
        let valid = input.valid;
        let lim = self.model.limits;
        let mut take = |bit: u32, held: u32, value: f64, lo: f64, hi: f64, slot: &mut f64| {
            if !valid.has(bit) {
                h |= held;
            } else if !value.is_finite() || value < lo || value > hi {
                h |= held | Health::INPUT_REJECTED;
            } else {
                *slot = value;
            }
        };
        let mut g = self.last_good;
        take(
            Channels::SPEED,
            Health::HELD_SPEED,
            input.surface_speed_rad_s,
            0.0,
            lim[0],
            &mut g.surface_speed_rad_s,
        );
        take(
            Channels::WOB,
            Health::HELD_WOB,
            input.wob_setpoint_n,
            0.0,
            lim[1],
            &mut g.wob_setpoint_n,
        );
        take(
            Channels::TORQUE,
            Health::HELD_TORQUE,
            input.surface_torque_nm,
            -lim[2],
            lim[2],
            &mut g.surface_torque_nm,
        );
        take(
            Channels::HOOK_LOAD,
            Health::HELD_HOOK_LOAD,
            input.hook_load_n,
            0.0,
            lim[3],
            &mut g.hook_load_n,
        );
        if valid.has(Channels::TOOL) {
            if input.tool_on <= 1 {
                g.tool_on = input.tool_on;
            } else {
                h |= Health::HELD_TOOL | Health::INPUT_REJECTED;
            }
        } else {
            h |= Health::HELD_TOOL;
        }
        let t = input.time_s;
        if t.is_finite() && t >= self.last_good.time_s {
            g.time_s = t;
            self.time_behind = 0;
        } else if t.is_finite() {
            // Behind the held time: a glitch, unless it persists (then the held time was one).
            if self.time_behind == 0 || t >= self.time_behind_last {
                self.time_behind = self.time_behind.saturating_add(1);
            } else {
                self.time_behind = 1;
            }
            self.time_behind_last = t;
            if self.time_behind >= TIME_REANCHOR_STEPS {
                log::warn!("drilltwin: input clock re-anchored at {t} s");
                g.time_s = t;
                self.time_behind = 0;
            } else {
                h |= Health::HELD_TIME | Health::INPUT_REJECTED;
            }
        } else {
            self.time_behind = 0;
            h |= Health::HELD_TIME | Health::INPUT_REJECTED;
        }
        g.valid = Channels(Channels::ALL);
        self.last_good = g;
        Health(h)
    }

    /// Build R̂ = F + M(a0 u + a2 u̇ + a3 ü) + C(a1 u + a4 u̇ + a5 ü) for all groups, and the
    /// predictor as the starting iterate.
    fn assemble_rhs(&mut self) {
        let nm = self.nm;
        let beta = self.model.beta;
        let alpha = self.model.alpha;
        let omega = self.loads.omega;
        let (ya, za, yt, zt) = (
            &mut self.work.scratch_a,
            &mut self.work.scratch_b,
            &mut self.work.scratch_c,
            &mut self.work.ax_x,
        );
        // Axial and torsional history terms (ax_x / to_x are reused as scratch before the predictor).
        for i in 0..N {
            ya[i] = nm.mass_term(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            za[i] = nm.damp_term(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
        }
        for i in 0..N {
            self.work.ax_r[i] = self.sys.gravity[i]
                + self.sys.ax_m.row_mul(ya, i)
                + beta * self.sys.ax_k.row_mul(za, i)
                + self.sys.ax_c[i] * za[i];
        }
        for i in 0..N {
            yt[i] = nm.mass_term(self.to.x[i], self.to.v[i], self.to.a[i]);
            zt[i] = nm.damp_term(self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        for i in 0..N {
            self.work.to_r[i] = -self.sys.to_c[i] * omega
                + self.sys.to_m.row_mul(yt, i)
                + beta * self.sys.to_k.row_mul(zt, i)
                + self.sys.to_c[i] * zt[i];
        }
        // Lateral (only while live; otherwise R̂, state and iterate are exactly zero):
        // R̂ = M(y + αz) + βK z + c∘z with y, z the history terms.
        if self.lateral_live {
            for i in 0..N {
                let (x, v, a) = (self.la.x[i], self.la.v[i], self.la.a[i]);
                let z = x * nm.a1 + v * nm.a4 + a * nm.a5;
                self.work.la_rhs[i] = x * nm.a0 + v * nm.a2 + a * nm.a3 + z * alpha;
                self.work.la_x[i] = z;
            }
            for i in 0..N {
                let z = self.work.la_x[i];
                let mut r = self.sys.la_m.row_mul(&self.work.la_rhs, i)
                    + self.sys.la_k.row_mul(&self.work.la_x, i) * beta;
                r[0] += self.sys.la_c[i] * z[0];
                r[1] += self.sys.la_c[i] * z[1];
                self.work.la_r[i] = r;
            }
            // Eccentric mass loads (MODEL.md §1.4), explicit from the state at t.
            if self.sys.any_ecc {
                for i in 0..N {
                    let me = self.sys.ecc[i];
                    if me == 0.0 {
                        continue;
                    }
                    let th = self.theta_top + self.to.x[i];
                    let w = omega + self.to.v[i];
                    let acc = self.to.a[i];
                    let (s, c) = (libm::sin(th), libm::cos(th));
                    self.work.la_r[i][0] += me * (w * w * c + acc * s);
                    self.work.la_r[i][1] += me * (w * w * s - acc * c);
                }
            }
            // Bit lateral restraint.
            self.work.la_r[N - 1][0] = 0.0;
            self.work.la_r[N - 1][1] = 0.0;
        }
        // Tool pulses (MODEL.md §5, eq. 4).
        if let (Some(p), Some(t_on)) = (self.model.tool, self.tool_on_since) {
            let (f, t) = p.loads(self.time - t_on);
            let n = self.model.tool_node;
            self.work.ax_r[n] += f;
            self.work.to_r[n] += t;
            if let (true, Some(u)) = (self.model.tool_force_pair, self.model.tool_upper_node) {
                self.work.ax_r[u] -= f;
            }
        }
        // Predictor.
        for i in 0..N {
            self.work.ax_x[i] = nm.predict(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            self.work.to_x[i] = nm.predict(self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        if self.lateral_live {
            for i in 0..N {
                let mut x =
                    self.la.x[i] + self.la.v[i] * nm.dt + self.la.a[i] * (0.5 * nm.dt * nm.dt);
                if i == N - 1 {
                    x[0] = 0.0;
                    x[1] = 0.0;
                }
                self.work.la_x[i] = x;
            }
        }
    }

    /// All state finite and below [`DIVERGED_ABS`]? One branch-free pass over the largest
    /// magnitude, compared as IEEE bit patterns (NaN and ±inf sort above every finite value, so
    /// no separate finiteness test is needed). A finite but diverged state (found by the
    /// numerical-fault test: speeds of 1e162 rad/s after a contact overflow) is caught by the
    /// magnitude before it overflows an output.
    fn state_sane(&self) -> bool {
        // |x| as bits: for IEEE doubles without the sign, the integer order is the order of
        // the magnitudes, and +inf and every NaN sort above every finite value. So one integer
        // max per value (compare + select; f64::max needs NaN handling on top) decides both
        // "finite" and "≤ DIVERGED_ABS".
        const MAG: u64 = !(1u64 << 63);
        let bits = |x: f64| x.to_bits() & MAG;
        let mut big = bits(self.work.bit_force).max(bits(self.work.bit_torque));
        for i in 0..N {
            big = big
                .max(bits(self.ax.x[i]))
                .max(bits(self.ax.v[i]))
                .max(bits(self.ax.a[i]))
                .max(bits(self.to.x[i]))
                .max(bits(self.to.v[i]))
                .max(bits(self.to.a[i]));
        }
        if self.lateral_live {
            for i in 0..N {
                for v in [&self.la.x[i], &self.la.v[i], &self.la.a[i]] {
                    for &x in v.iter() {
                        big = big.max(bits(x));
                    }
                }
            }
        }
        big <= DIVERGED_ABS.to_bits()
    }

    // ---------------------------------------------------------------------------------------
    // Solver helpers shared by both solvers

    /// History of node i's axial DOF.
    pub(crate) fn ax_hist(&self, i: usize) -> History {
        self.ax.history(i)
    }

    /// History of node i's torsional DOF.
    pub(crate) fn to_hist(&self, i: usize) -> History {
        self.to.history(i)
    }

    /// Node-local axial solve of the bit (rock spring / applied force) for the displacement
    /// `above` of the node above it. Returns (displacement, bit force).
    pub(crate) fn bit_axial_local(&self, above: f64) -> (f64, f64) {
        let b = N - 1;
        let rhs = self.work.ax_r[b] - self.sys.ax_hat.o[b] * above;
        self.bit_axial_row(self.sys.ax_hat.d[b], rhs)
    }

    /// Solve the bit's axial row `k̂ u = rhs − F_bit(u)` (a node-local row, or the chain
    /// condensed onto the bit). Returns (u, bit force).
    pub(crate) fn bit_axial_row(&self, khat: f64, rhs: f64) -> (f64, f64) {
        let b = N - 1;
        let l = self.loads;
        bit::solve_axial(
            self.model.bit_axial,
            &self.nm,
            khat,
            rhs,
            self.ax_hist(b),
            l.rock_u,
            l.harmonic,
            l.w_applied,
        )
    }

    /// The bit force used in the bit torque: dynamic (current iterate) or the applied W(t).
    pub(crate) fn torque_wob(&self) -> f64 {
        if self.model.dynamic_wob {
            self.work.bit_force
        } else {
            self.loads.w_applied
        }
    }

    /// Node-local stick/slip solve of the bit (MODEL.md §4) for the twist `above` of the node
    /// above it and bit force `w`.
    pub(crate) fn bit_torsion_local(&self, above: f64, w: f64) -> bit::TorsionResult {
        let b = N - 1;
        let rhs = self.work.to_r[b] - self.sys.to_hat.o[b] * above;
        self.bit_torsion_row(self.sys.to_hat.d[b], rhs, w)
    }

    /// Stick/slip solve of the bit's torsional row `k̂ φ = rhs − T_bit(φ)` (a node-local row, or
    /// the chain condensed onto the bit) for bit force `w`.
    pub(crate) fn bit_torsion_row(&self, khat: f64, rhs: f64, w: f64) -> bit::TorsionResult {
        let b = N - 1;
        bit::solve_torsion(
            &self.model.bit,
            &self.nm,
            khat,
            rhs,
            self.to_hist(b),
            self.loads.omega,
            w,
            self.stuck,
        )
    }

    /// Lateral velocity at node i for a trial displacement.
    pub(crate) fn la_velocity(&self, i: usize, x: &V4) -> V4 {
        let nm = &self.nm;
        (x - self.la.x[i]) * nm.a1 - self.la.v[i] * nm.a4 - self.la.a[i] * nm.a5
    }

    /// Absolute speed of node i for a trial twist.
    pub(crate) fn spin(&self, i: usize, phi: f64) -> f64 {
        self.loads.omega
            + self
                .nm
                .velocity(phi, self.to.x[i], self.to.v[i], self.to.a[i])
    }

    /// Increment scales max|x − x_t| for translations and rotations at the current iterate.
    pub(crate) fn increment_scales(&self) -> (f64, f64) {
        let (mut tr, mut rot) = (0.0f64, 0.0f64);
        for i in 0..N {
            tr = tr.max(libm::fabs(self.work.ax_x[i] - self.ax.x[i]));
            rot = rot.max(libm::fabs(self.work.to_x[i] - self.to.x[i]));
        }
        if self.lateral_live {
            for i in 0..N {
                let d = self.work.la_x[i] - self.la.x[i];
                tr = tr.max(libm::fabs(d[0])).max(libm::fabs(d[1]));
                rot = rot.max(libm::fabs(d[2])).max(libm::fabs(d[3]));
            }
        }
        (tr.max(INC_FLOOR), rot.max(INC_FLOOR))
    }

    // ---------------------------------------------------------------------------------------
    // Outputs

    fn make_estimate(
        &mut self,
        input_time: f64,
        sweeps: u32,
        residual: f64,
        mut health: Health,
    ) -> Estimate {
        let b = N - 1;
        let omega = self.omega;
        let speed = |twin: &Self, node: Option<usize>| match node {
            Some(i) => omega + twin.to.v[i],
            None => omega,
        };
        // Surface torque: reaction of the top node (MODEL.md §3.1).
        let k0 = -self.sys.to_k.o[0];
        let m0 = self.sys.to_m.o[0];
        let surface_torque = -k0 * self.to.x[0] - self.model.beta * k0 * self.to.v[0]
            + m0 * self.to.a[0]
            + self.sys.top_tors_drag * omega;
        let ka0 = -self.sys.ax_k.o[0];
        let ma0 = self.sys.ax_m.o[0];
        let hook = self.sys.top_gravity + ka0 * self.ax.x[0] + self.model.beta * ka0 * self.ax.v[0]
            - ma0 * self.ax.a[0];
        let (mut fmax, mut fnode) = (0.0f64, None);
        for i in 0..N {
            let f = self.work.contact[i].normal;
            if f > fmax {
                fmax = f;
                fnode = Some(i);
            }
        }
        if fnode.is_some() {
            health.0 |= Health::CONTACT;
        }
        if self.work.bit_force <= 0.0 {
            health.0 |= Health::BIT_OFF_BOTTOM;
        }
        let bit_speed = omega + self.to.v[b];
        self.severity.push(bit_speed);
        if !self.severity.full() {
            health.0 |= Health::SEVERITY_WINDOW_FILLING;
        }
        let mut est = Estimate {
            time_s: self.time,
            input_time_s: input_time,
            // The measured speed accepted (or held) this step; the twin's top turns at this
            // plus the observer's `speed_correction_rad_s`.
            surface_speed_rad_s: self.last_good.surface_speed_rad_s,
            hwdp_top_speed_rad_s: speed(self, self.model.hwdp_top),
            bha_top_speed_rad_s: speed(self, self.model.bha_top),
            bit_speed_rad_s: bit_speed,
            bit_angular_accel_rad_s2: self.to.a[b],
            bit_twist_rad: self.to.x[b],
            bit_torque_nm: self.work.bit_torque,
            bit_force_n: self.work.bit_force,
            bit_axial_velocity_m_s: self.ax.v[b],
            surface_torque_nm: surface_torque,
            hook_load_n: hook,
            max_contact_force_n: fmax,
            max_contact_depth_m: fnode.map(|i| self.model.depth[i]).unwrap_or(0.0),
            severity: self.severity.value(),
            residual,
            health,
            sweeps,
            stuck: self.stuck as u8,
            ..Estimate::default()
        };
        self.observer.fill(&mut est);
        est
    }

    /// State of node `i` (0 = top free node, N − 1 = bit); `None` past the end.
    pub fn node(&self, i: usize) -> Option<NodeState> {
        if i >= N {
            return None;
        }
        let l = &self.la;
        Some(NodeState {
            depth_m: self.model.depth[i],
            u_m: self.ax.x[i],
            u_dot_m_s: self.ax.v[i],
            lateral_m: [l.x[i][0], l.x[i][1]],
            lateral_dot_m_s: [l.v[i][0], l.v[i][1]],
            bending_rad: [l.x[i][2], l.x[i][3]],
            twist_rad: self.to.x[i],
            speed_rad_s: self.omega + self.to.v[i],
            accel_rad_s2: self.to.a[i],
            contact_n: self.work.contact[i].normal,
        })
    }

    /// State at one of the paper's four probe positions.
    pub fn probe(&self, p: Probe) -> NodeState {
        let node = match p {
            Probe::Wellhead => None,
            Probe::HwdpTop => self.model.hwdp_top,
            Probe::BhaTop => self.model.bha_top,
            Probe::Bit => Some(N - 1),
        };
        match node.and_then(|i| self.node(i)) {
            Some(s) => s,
            None => NodeState {
                speed_rad_s: self.omega,
                ..NodeState::default()
            },
        }
    }

    /// Iterate over all node states (no allocation).
    pub fn nodes(&self) -> impl Iterator<Item = NodeState> + '_ {
        (0..N).filter_map(|i| self.node(i))
    }

    /// Switch the solver, its sweep bound and tolerance at run time (e.g. to degrade gracefully,
    /// or to compare solvers from the same state). Out-of-range values are rejected.
    pub fn set_solver(
        &mut self,
        solver: Solver,
        max_sweeps: u32,
        tolerance: f64,
    ) -> Result<(), ConfigError> {
        use drilltwin_shared::config::Key;
        if !(1..=1000).contains(&max_sweeps) {
            return Err(ConfigError::OutOfRange {
                key: Key {
                    path: "sim.max_sweeps",
                    section: None,
                },
                value: max_sweeps as f64,
                min: 1.0,
                max: 1000.0,
            });
        }
        if !tolerance.is_finite() || !(1e-15..=1.0).contains(&tolerance) {
            return Err(ConfigError::OutOfRange {
                key: Key {
                    path: "sim.tolerance",
                    section: None,
                },
                value: tolerance,
                min: 1e-15,
                max: 1.0,
            });
        }
        self.solver = solver;
        self.max_sweeps = max_sweeps;
        self.tolerance = tolerance;
        self.work.factored_step = u64::MAX;
        self.refresh_lateral();
        Ok(())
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

/// Every `f64` of an estimate finite?
fn estimate_finite(e: &Estimate) -> bool {
    let acc = e.f64_fields().iter().fold(0.0, |acc, x| acc + x * 0.0);
    acc == 0.0
}

/// Wrap an angle into [0, 2π) (the top angle only feeds periodic terms).
fn wrap_angle(x: f64) -> f64 {
    let tau = 2.0 * core::f64::consts::PI;
    if (0.0..tau).contains(&x) {
        x
    } else {
        x - libm::floor(x / tau) * tau
    }
}

/// Scatter an 8×8 lateral element matrix of element `e` into the block chain.
fn add_element_blocks<const N: usize>(b: &mut Blocks<N>, e: usize, k: &element::M8) {
    let lower = k.fixed_view::<4, 4>(4, 4);
    b.d[e] += lower;
    if e > 0 {
        b.d[e - 1] += k.fixed_view::<4, 4>(0, 0);
    }
    b.o[e] += k.fixed_view::<4, 4>(0, 4);
}

impl<const N: usize> System<N> {
    /// Assemble the linear matrices, loads and fluid coefficients from the model.
    fn assemble(model: &Model<N>, nm: &Newmark) -> Self {
        let mut s = Self {
            ax_k: Chain::zeros(),
            ax_m: Chain::zeros(),
            ax_c: [0.0; N],
            to_k: Chain::zeros(),
            to_m: Chain::zeros(),
            to_c: [0.0; N],
            la_k: Blocks::zeros(),
            la_m: Blocks::zeros(),
            la_c: [0.0; N],
            ax_hat: Chain::zeros(),
            to_hat: Chain::zeros(),
            ax_fact: Factor {
                inv: [0.0; N],
                cp: [0.0; N],
            },
            to_fact: Factor {
                inv: [0.0; N],
                cp: [0.0; N],
            },
            la_hat: Blocks::zeros(),
            la_dinv: [M4::zeros(); N],
            gravity: [0.0; N],
            top_gravity: 0.0,
            top_tors_drag: 0.0,
            ecc: [0.0; N],
            any_ecc: false,
            frozen_n: [0.0; N],
            frozen_t: [0.0; N],
        };
        let add_bar = |c: &mut Chain<N>, e: usize, dd: f64, oo: f64| {
            c.d[e] += dd;
            if e > 0 {
                c.d[e - 1] += dd;
            }
            c.o[e] += oo;
        };
        for (e, p) in model.elem.iter().enumerate() {
            let l = p.length;
            let ka = element::bar_stiffness(p.ea, l);
            let kt = element::bar_stiffness(p.gj, l);
            add_bar(&mut s.ax_k, e, ka, -ka);
            add_bar(&mut s.to_k, e, kt, -kt);
            let (md, mo) = element::bar_mass(p.rho_a, l, model.consistent);
            add_bar(&mut s.ax_m, e, md, mo);
            let (jd, jo) = element::bar_mass(p.rho_j, l, model.consistent);
            add_bar(&mut s.to_m, e, jd, jo);
            add_element_blocks(&mut s.la_k, e, &element::bending_stiffness(p.ei, l));
            add_element_blocks(
                &mut s.la_m,
                e,
                &element::lateral_mass(p.m_lat, l, model.consistent),
            );
            let half = |x: f64| x * l / 2.0;
            s.gravity[e] += half(p.q);
            s.ax_c[e] += half(p.c_axial);
            s.to_c[e] += half(p.c_tors);
            s.la_c[e] += half(p.c_lat);
            s.ecc[e] += half(p.rho_a) * p.eccentricity;
            if e > 0 {
                s.gravity[e - 1] += half(p.q);
                s.ax_c[e - 1] += half(p.c_axial);
                s.to_c[e - 1] += half(p.c_tors);
                s.la_c[e - 1] += half(p.c_lat);
                s.ecc[e - 1] += half(p.rho_a) * p.eccentricity;
            } else {
                s.top_gravity = half(p.q);
                s.top_tors_drag = half(p.c_tors);
            }
        }
        s.any_ecc = s.ecc.iter().any(|&x| x != 0.0);
        // Effective axial and torsional matrices: K̂ = (1 + a1 β) K + a0 M + a1 C_fluid.
        let kl = 1.0 + nm.a1 * model.beta;
        for i in 0..N {
            s.ax_hat.d[i] = kl * s.ax_k.d[i] + nm.a0 * s.ax_m.d[i] + nm.a1 * s.ax_c[i];
            s.ax_hat.o[i] = kl * s.ax_k.o[i] + nm.a0 * s.ax_m.o[i];
            s.to_hat.d[i] = kl * s.to_k.d[i] + nm.a0 * s.to_m.d[i] + nm.a1 * s.to_c[i];
            s.to_hat.o[i] = kl * s.to_k.o[i] + nm.a0 * s.to_m.o[i];
        }
        s.ax_fact = Factor::new(&s.ax_hat.d, &s.ax_hat.o);
        s.to_fact = Factor::new(&s.to_hat.d, &s.to_hat.o);
        s
    }
}

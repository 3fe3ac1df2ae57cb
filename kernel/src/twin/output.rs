//! Stage 7 of [`Twin::step`] and the twin's outputs: the estimate of the step (MODEL.md §3.1 for
//! the surface torque and hook load as the reactions of the prescribed top node; bit speed,
//! torque and force, the largest contact force and its depth, stick state, the severity window,
//! the estimator's fields), with the state check and recovery of `recover.rs` before it; and
//! the node states and the paper's four probes.

use drilltwin_shared::wire::{Estimate, Health, OperatingState};

use super::recover::estimate_finite;
use super::{NodeState, Probe, Twin};

impl<const N: usize> Twin<N> {
    /// Stage 7: check the state (recovering a non-finite or diverged one at the step's top speed
    /// `omega` and the static WOB of its axial boundary, the feed's, which is where the top
    /// stands), then build, store and return
    /// the estimate. An estimate that would carry a non-finite number (derived values such as
    /// the contact force or the reactions can overflow while the state itself is still finite)
    /// recovers too.
    #[inline]
    pub(super) fn output(
        &mut self,
        omega: f64,
        sweeps: u32,
        residual: f64,
        mut health: Health,
    ) -> Estimate {
        let w0 = self.loads.w_static;
        if !self.state_sane() {
            self.recover(omega, w0, &mut health);
        }
        let input_time = self.last_good.time_s;
        let est = self.make_estimate(input_time, sweeps, residual, health);
        self.estimate = if estimate_finite(&est) {
            est
        } else {
            self.recover(omega, w0, &mut health);
            self.make_estimate(input_time, sweeps, residual, health)
        };
        self.estimate
    }

    /// The estimate of the current state (pushes the bit speed into the severity window).
    pub(super) fn make_estimate(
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
        let surface_torque = self.surface_torque();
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
        let (motor_speed, motor_torque, motor_dp) = self.motor_output(&mut health);
        self.severity.push(bit_speed);
        if !self.severity.full() {
            health.0 |= Health::SEVERITY_WINDOW_FILLING;
        }
        let mut est = Estimate {
            time_s: self.time,
            input_time_s: input_time,
            // The measured speed accepted (or held) this step; the twin's top turns at this
            // plus the estimator's `speed_correction_rad_s`.
            surface_speed_rad_s: self.last_good.surface_speed_rad_s,
            hwdp_top_speed_rad_s: speed(self, self.model.hwdp_top),
            bha_top_speed_rad_s: speed(self, self.model.bha_top),
            bit_speed_rad_s: bit_speed,
            bit_angular_accel_rad_s2: self.to.a[b],
            bit_twist_rad: self.to.x[b],
            bit_torque_nm: self.work.bit_torque,
            bit_force_n: self.work.bit_force,
            bit_axial_velocity_m_s: self.ax.v[b] + self.feed.speed_m_s(),
            surface_torque_nm: surface_torque,
            // In slips the rotary table carries the string: the hook none of it.
            hook_load_n: if self.classifier.state() == OperatingState::InSlips {
                0.0
            } else {
                hook
            },
            max_contact_force_n: fmax,
            max_contact_depth_m: fnode.map(|i| self.model.depth[i]).unwrap_or(0.0),
            severity: self.severity.value(),
            residual,
            health,
            sweeps,
            stuck: self.stuck as u8,
            operating_state: self.classifier.state().code(),
            pumps: self.classifier.pumps().code(),
            top_drive_speed_rad_s: omega,
            top_drive_torque_nm: match self.drive_params {
                Some(_) => self.drive.torque_nm(),
                None => surface_torque,
            },
            motor_speed_rad_s: motor_speed,
            motor_torque_nm: motor_torque,
            motor_differential_pressure_pa: motor_dp,
            wall_friction: self.mu_wall_applied,
            ..Estimate::default()
        };
        // The bit-law parameters in use (identified by the estimator when it is on).
        match self.model.cut {
            Some(law) => {
                est.bit_torque_energy_pa = law.torque_energy;
                est.bit_contact_friction = law.mu_gamma;
            }
            None => {
                est.bit_coulomb_friction = self.model.bit.mu_c;
                est.bit_static_friction = self.model.bit.mu_s;
            }
        }
        self.estimator.fill(&mut est);
        est
    }

    /// Surface torque: the reaction of the top node (MODEL.md §3.1), the string's torque at the
    /// quill, N·m.
    #[inline]
    pub(super) fn surface_torque(&self) -> f64 {
        let k0 = -self.sys.to_k.o[0];
        let m0 = self.sys.to_m.o[0];
        -k0 * self.to.x[0] - self.model.beta * k0 * self.to.v[0]
            + m0 * self.to.a[0]
            + self.sys.top_tors_drag * self.omega
    }

    /// State of node `i` (0 = top free node, N − 1 = bit); `None` past the end.
    pub fn node(&self, i: usize) -> Option<NodeState> {
        if i >= N {
            return None;
        }
        let l = &self.la;
        Some(NodeState {
            depth_m: self.model.depth[i],
            u_m: self.ax.x[i] + self.feed.position_m(),
            u_dot_m_s: self.ax.v[i] + self.feed.speed_m_s(),
            lateral_m: [l.x[i][0], l.x[i][1]],
            lateral_dot_m_s: [l.v[i][0], l.v[i][1]],
            bending_rad: [l.x[i][2], l.x[i][3]],
            twist_rad: self.to.x[i],
            speed_rad_s: self.omega + self.to.v[i],
            accel_rad_s2: self.to.a[i],
            contact_n: self.work.contact[i].normal,
            contact_axial_n: self.work.contact[i].axial,
            contact_torque_nm: self.work.contact[i].torque,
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
}

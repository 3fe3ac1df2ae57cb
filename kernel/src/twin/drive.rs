//! Stage 3 of [`Twin::step`], first half: the top's speed for this step. With the kinematic top
//! (MODEL.md §3.1, the default) it is the measured speed plus the estimator's correction, as
//! before, untouched. With the top drive as a machine ([`crate::top_drive`], issue 15 item 2)
//! it is the drive's quill speed after one backward-Euler step on the speed set-point (the
//! `SPEED_SETPOINT` channel; without it the measured speed, flagged
//! `Health::DRIVE_INPUT_MISSING`), plus the estimator's correction.
//!
//! The reference frame does not change: the torsional DOFs stay the twist relative to the top,
//! whose speed is piecewise constant per step; `boundary.rs` shifts the relative twist rates by
//! −ΔΩ whatever set Ω. The drive's load is the string's torque at the quill linearised over the
//! step (the reaction of the top node at the start of the step T_s, plus the twist that the
//! speed difference between the quill and the first node puts into the top element in one step,
//! plus the change of its Rayleigh and fluid damping torque):
//!
//! ```text
//!   T_s(Ω') ≈ T_s + k₀·Δt·(Ω' − ω₀) + (β·k₀ + D₀)·(Ω' − Ω),   ω₀ = Ω + φ̇₀ (node 0, absolute)
//! ```
//!
//! so `k = k₀·Δt + β·k₀ + D₀` enters the drive's implicit equation (the top row's own stiffness
//! and damping) and the first node's motion is lagged one step (a staggered coupling). The top
//! half-element's inertia is added to J_TD.

use drilltwin_shared::config::TopDriveMode;
use drilltwin_shared::wire::{Channels, Health};

use super::Twin;
use crate::model::element;
use crate::top_drive::{Drive, DriveParams};

impl<const N: usize> Twin<N> {
    /// Set up the top drive (machine mode) turning steadily at the initial top speed `omega`
    /// with the initial surface torque.
    pub(super) fn init_drive(&mut self, omega: f64) {
        if self.cfg.top_drive.mode != TopDriveMode::Machine {
            return;
        }
        let e0 = &self.model.elem[0];
        let z = libm::sqrt(e0.gj * e0.rho_j);
        let p = DriveParams::new(&self.cfg.top_drive, z, self.nm.dt);
        self.drive_j_extra = element::bar_mass(e0.rho_j, e0.length, self.model.consistent).0;
        self.omega = omega;
        self.drive = Drive::steady(&p, omega, self.surface_torque());
        self.drive_params = Some(p);
    }

    /// The top's speed for this step: `omega` (measured + correction) with the kinematic top;
    /// the drive's new speed plus the estimator's correction with the machine; 0 while the top
    /// is held ([`Twin::hold_top`]).
    #[inline]
    pub(super) fn top_speed(&mut self, omega: f64, health: &mut Health) -> f64 {
        let Some(p) = self.drive_params else {
            return if self.top_held { 0.0 } else { omega };
        };
        let t_s = self.surface_torque();
        if self.top_held {
            self.drive.hold(t_s);
            return 0.0;
        }
        let good = self.last_good;
        let set = if good.valid.has(Channels::SPEED_SETPOINT) {
            good.speed_setpoint_rad_s
        } else {
            health.0 |= Health::DRIVE_INPUT_MISSING;
            good.surface_speed_rad_s
        };
        let delta = if self.estimator.enabled() {
            self.estimator.speed_correction()
        } else {
            0.0
        };
        let k0 = -self.sys.to_k.o[0];
        let damp = self.model.beta * k0 + self.sys.top_tors_drag;
        let k = k0 * self.nm.dt + damp;
        let w0 = self.omega + self.to.v[0];
        // T_s(Ω') with Ω' = ω' + δ: b collects everything but k·ω'.
        let b = t_s - k0 * self.nm.dt * w0 - damp * self.omega + k * delta;
        let w = self.drive.step(&p, set, b, k, self.drive_j_extra);
        if self.drive.limited() {
            health.0 |= Health::DRIVE_AT_LIMIT;
        }
        w + delta
    }

    /// Hold the top (the string in the slips, set on the rotary table) or release it. While held
    /// the top's speed is 0 whatever the measured speed (kinematic top) or the set-point (top
    /// drive as a machine: the drive is stopped, its speed and controller integral reset, and
    /// its torque is the string's reaction); released, the kinematic top takes the measured
    /// speed again and the drive starts from rest. For the rig-day operating states.
    pub fn hold_top(&mut self, held: bool) {
        self.top_held = held;
    }

    /// The top is held ([`Twin::hold_top`]).
    pub fn top_held(&self) -> bool {
        self.top_held
    }

    /// The top drive as a machine: its state (None with the kinematic top).
    pub fn top_drive(&self) -> Option<(&DriveParams, &Drive)> {
        self.drive_params.as_ref().map(|p| (p, &self.drive))
    }
}

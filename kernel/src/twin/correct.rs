//! Stage 2 of [`Twin::step`]: the online estimator (docs/estimation.md, equations in the head of
//! [`crate::estimate::estimator`]). Its innovations are taken against the previous step's
//! outputs (surface torque, hook load, wellbore friction torque); its corrections act on this
//! step: the friction scales are written into the model's bit law (μ_c, μ_s; MODEL.md §4; with
//! the depth-of-cut law its torque scale, both torque parts) and
//! walls (μ_w; §6, eq. 8), and the top-speed correction and the WOB offset shift the held
//! set-points that the top drive and the bit see. In an operating state known not to be on
//! bottom on the hook (`crate::operation`: off bottom, tripping, in slips) the innovations are
//! not used (adaptation frozen); the measured hook load is taken less `rig.block_weight_kn`.
//! The torque innovation is taken against the
//! twin's motor torque (`Estimate::top_drive_torque_nm`): with the top drive as a machine it
//! includes J_TD·θ̈, as the rig's torque from motor current does (issue 15 item 2).

use drilltwin_shared::wire::{Health, OperatingState};

use super::Twin;
use crate::estimate::estimator::{BitSense, IdentLaw};

impl<const N: usize> Twin<N> {
    /// Update the estimator with this step's accepted input (`health` says which channels were
    /// held) and apply its corrections. Returns the top speed (rad/s) and the WOB set-point (N)
    /// of this step: the held set-points, corrected when the estimator is on.
    #[inline]
    pub(super) fn apply_estimator(&mut self, health: Health) -> (f64, f64) {
        let good = self.last_good;
        let (mut omega, mut w0) = (good.surface_speed_rad_s, good.wob_setpoint_n);
        if !self.estimator.enabled() {
            return (omega, w0);
        }
        // The twin's boundary is the drilling one (bit on bottom, string on the hook): in a
        // state known to be another (off bottom, tripping, in slips) the measured torque and
        // hook load say nothing about the bit law or the WOB, so the adaptation is frozen.
        let drilling = matches!(
            self.classifier.state(),
            OperatingState::Unknown | OperatingState::Drilling | OperatingState::Sliding
        );
        let torque =
            (drilling && !health.has(Health::HELD_TORQUE)).then_some(good.surface_torque_nm);
        // The channel weighs the block too (`rig.block_weight_kn`); the twin's hook load is the
        // string's.
        let hook = (drilling && !health.has(Health::HELD_HOOK_LOAD))
            .then_some(good.hook_load_n - self.rig.block_weight_n);
        let sense = self.bit_sense(w0, omega);
        self.estimator.update(
            torque,
            hook,
            // the twin's torque as the rig measures it: the motor's T_string + J_TD·θ̈ with the
            // top drive as a machine, the surface torque (the same value) with a kinematic top
            self.estimate.top_drive_torque_nm,
            self.estimate.hook_load_n,
            self.buoyed_weight,
            sense,
            w0,
            // the twin's wellbore friction torque (resisting positive), previous step
            -self.work.contact.iter().map(|c| c.torque).sum::<f64>(),
        );
        let [p1, p2] = self.estimator.bit_params();
        match self.model.cut.as_mut() {
            Some(law) => {
                law.torque_energy = p1;
                law.mu_gamma = p2;
            }
            None => {
                self.model.bit.mu_c = p1;
                self.model.bit.mu_s = p2;
            }
        }
        // Only written when the scale moved (a loop over every node's wall otherwise costs
        // ≈ 8 Ir per node on every step: benches/README, gungraun).
        let scale = self.estimator.wall_friction_scale();
        let mu_w = self.mu_wall_nominal * scale;
        if mu_w != self.mu_wall_applied {
            // Each wall's own (hole section's) μ_w, scaled.
            for wall in self.model.wall.iter_mut().flatten() {
                wall.friction = wall.friction_nominal * scale;
            }
            self.mu_wall_applied = mu_w;
        }
        omega += self.estimator.speed_correction();
        w0 = (w0 + self.estimator.wob_offset()).max(0.0);
        (omega, w0)
    }

    /// The configured bit law's torque sensitivities to the identified parameters at the WOB
    /// set-point `w0` and the surface speed `omega` (estimator head, "Identification"): the
    /// paper law's slip torque W·R·(μ_c·(1 − e^(−γΩ)) + μ_s·e^(−γΩ)) and break-out torque
    /// μ_s·W·R; the depth-of-cut law's ½·n·a²·ε_T·d_n + ½·μγ·a·W_f at its static split of W.
    fn bit_sense(&self, w0: f64, omega: f64) -> BitSense {
        match self.model.cut {
            Some(law) => {
                let (d_n, w_f, _) = law.at_weight(w0);
                BitSense {
                    mean: [
                        0.5 * law.blades * law.radius * law.radius * d_n,
                        0.5 * law.radius * w_f,
                    ],
                    breakout: 0.0,
                }
            }
            None => {
                let wr = w0.max(0.0) * self.model.bit.radius;
                let e = libm::exp(-self.model.bit.gamma * libm::fabs(omega));
                BitSense {
                    mean: [wr * (1.0 - e), wr * e],
                    breakout: wr,
                }
            }
        }
    }

    /// The law the estimator identifies and its configured parameters (paper: μ_c, μ_s; depth
    /// of cut: ε_T in Pa, μγ).
    pub(super) fn ident_law(model: &crate::model::Model<N>) -> (IdentLaw, [f64; 2]) {
        match model.cut {
            Some(law) => (IdentLaw::DepthOfCut, [law.torque_energy, law.mu_gamma]),
            None => (IdentLaw::Paper, [model.bit.mu_c, model.bit.mu_s]),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::twin::test_support::paper;
    use drilltwin_shared::wire::{Channels, SurfaceInput};

    /// Disabled, the stage passes the held set-points through and leaves the model alone.
    #[test]
    fn disabled_estimator_passes_set_points_through() {
        let mut t = paper(|c| c.estimator.enabled = false);
        let mut i = SurfaceInput::new(0.001, 12.0, 150e3, true);
        i.surface_torque_nm = 30e3;
        i.valid = Channels(Channels::MEASURED);
        let h = t.accept_input(&i);
        let bit = t.model.bit;
        assert_eq!(t.apply_estimator(h), (12.0, 150e3));
        assert_eq!(t.model.bit, bit);
    }

    /// With a measured torque well above the twin's (identification on), the identified μ_c
    /// grows and is written into the bit law (μ_s shifted with it), the speed correction is the estimator's, and the WOB
    /// set-point carries its offset (a hook load below the twin's: more WOB).
    #[test]
    fn corrections_reach_the_model_and_the_set_points() {
        let mut t = paper(|c| c.estimator.identify_bit_law = true);
        let (mu_c, mu_s) = (t.model.bit.mu_c, t.model.bit.mu_s);
        let mut out = (0.0, 0.0);
        for k in 1..=200 {
            let mut i = SurfaceInput::new(k as f64 * t.dt(), 12.0, 140e3, true);
            i.surface_torque_nm = t.estimate.surface_torque_nm + 2e3;
            i.hook_load_n = t.estimate.hook_load_n - 20e3;
            i.valid = Channels(Channels::MEASURED);
            let h = t.accept_input(&i);
            out = t.apply_estimator(h);
        }
        let s = t.estimator.friction_scale();
        assert!(s > 1.0, "friction scale {s}");
        let [p1, p2] = t.estimator.bit_params();
        assert!(p1 > mu_c, "μ_c {p1}");
        // no break-away peaks seen: μ_s shifted with μ_c, the velocity weakening kept
        assert!(((p2 - p1) - (mu_s - mu_c)).abs() < 1e-12, "μ_s {p2}");
        assert_eq!((t.model.bit.mu_c, t.model.bit.mu_s), (p1, p2));
        assert_eq!(out.0, 12.0 + t.estimator.speed_correction());
        assert!(t.estimator.speed_correction() != 0.0);
        assert!(t.estimator.wob_offset() > 0.0);
        assert_eq!(out.1, 140e3 + t.estimator.wob_offset());
    }
}

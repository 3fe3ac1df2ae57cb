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
use crate::loads::bit::BitLaw;
use crate::loads::cutting::DepthOfCut;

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
        let nominal = BitLaw {
            mu_c: self.mu_nominal.0,
            mu_s: self.mu_nominal.1,
            ..self.model.bit
        };
        self.estimator.update(
            torque,
            hook,
            // the twin's torque as the rig measures it: the motor's T_string + J_TD·θ̈ with the
            // top drive as a machine, the surface torque (the same value) with a kinematic top
            self.estimate.top_drive_torque_nm,
            self.estimate.hook_load_n,
            self.buoyed_weight,
            match self.model.cut {
                Some(law) => {
                    DepthOfCut {
                        torque_scale: 1.0,
                        ..law
                    }
                    .at_weight(w0)
                    .2
                }
                None => nominal.slip_torque(w0, omega),
            },
            w0,
            // the twin's wellbore friction torque (resisting positive), previous step
            -self.work.contact.iter().map(|c| c.torque).sum::<f64>(),
        );
        let s = self.estimator.friction_scale();
        self.model.bit.mu_c = self.mu_nominal.0 * s;
        self.model.bit.mu_s = self.mu_nominal.1 * s;
        if let Some(law) = self.model.cut.as_mut() {
            law.torque_scale = s;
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

    /// With a measured torque well above the twin's, the friction scale grows and is written
    /// into the bit law (μ_c, μ_s scaled alike), the speed correction is the estimator's, and
    /// the WOB set-point carries its offset (a hook load below the twin's: more WOB).
    #[test]
    fn corrections_reach_the_model_and_the_set_points() {
        let mut t = paper(|_| {});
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
        assert_eq!(t.model.bit.mu_c, mu_c * s);
        assert_eq!(t.model.bit.mu_s, mu_s * s);
        assert_eq!(out.0, 12.0 + t.estimator.speed_correction());
        assert!(t.estimator.speed_correction() != 0.0);
        assert!(t.estimator.wob_offset() > 0.0);
        assert_eq!(out.1, 140e3 + t.estimator.wob_offset());
    }
}

//! The twin's side of the depth-of-cut bit law ([`crate::loads::cutting`]; issue 15 item 1):
//! the bottom-hole profile as part of the twin's state, the rock surface it gives the step's
//! boundary, its cut at the end of the step, and the moving rock.
//!
//! * **Boundary** (stage 3): the rock surface the axial solve sees is the profile ahead of the
//!   blade at the angle predicted for the end of the step, in the twin's axial frame (minus the
//!   top position, like the rock spring's u_r).
//! * **The moving rock**: the hole deepens as the bit cuts; the hole depth is the profile's mean.
//!   The top is fed by the WOB set-point as before (stretch formulation, [`crate::feed`]) *plus*
//!   the hole's advance since the static state, so that at a constant set-point the top follows
//!   the bit down at the law's own ROP and the WOB holds (a driller feeding off the brake at the
//!   rate the bit drills). The feed's static compliance is C_string + 1/(2·n·a·ζ·ε): in steady
//!   drilling the bit stands d_n/2 below the profile's mean, so a WOB change ΔW moves it by
//!   ΔW/(2·n·a·ζ·ε) relative to the hole.
//! * **Cut** (start of stage 6, before the Newmark update): the blade turned by the bit's angle
//!   increment of the step ([`Twin::bit_turn`], the one place that says how far the bit turned)
//!   while the bit moved from its start to its end position: the profile is cut.
//! * **Static state**: the profile of steady drilling at the static WOB below the bit (rotating),
//!   or the bit indented by the same depth into a flat bottom (at rest); a recovery re-seats the
//!   profile under the bit without moving the top (the hole reference shifts with it).

use super::Twin;
use crate::loads::cutting::{self, AxialCut, DepthOfCut};

impl<const N: usize> Twin<N> {
    /// The rock surface ahead of the blade at the end of this step in the twin's axial frame,
    /// with the top at `top_u` (stage 3, the depth-of-cut law only).
    #[inline]
    pub(super) fn cut_surface(&self, top_u: f64) -> f64 {
        let b = N - 1;
        let dt = self.nm.dt;
        // The bit's absolute speed at the step's start (the relative rates already carry this
        // step's top speed) and its acceleration: the angle it will have turned, predicted.
        let omega = self.omega + self.to.v[b];
        let turn = omega * dt + 0.5 * self.to.a[b] * dt * dt;
        self.profile.surface_ahead(turn) - top_u
    }

    /// The hole's advance since the static state, m (+ down): what the top follows.
    #[inline]
    pub(super) fn hole_advance(&self) -> f64 {
        self.profile.hole_depth() - self.hole_ref
    }

    /// The bit's axial row under the depth-of-cut law.
    #[inline]
    pub(super) fn cut_axial_row(&self, law: &DepthOfCut, khat: f64, rhs: f64) -> AxialCut {
        let b = N - 1;
        cutting::solve_axial(
            law,
            &self.nm,
            khat,
            rhs,
            self.ax_hist(b),
            self.loads.rock_u,
            self.loads.top_v,
        )
    }

    /// Depth of cut per blade and wear-flat force of the current iterate (the bit position
    /// `ax_x` and force `bit_force` of the axial solve just made).
    #[inline]
    pub(super) fn cut_state(&self, law: &DepthOfCut) -> (f64, f64) {
        let d_n = (self.work.ax_x[N - 1] - self.loads.rock_u).max(0.0);
        let w_f = (self.work.bit_force - law.cutting_weight(d_n))
            .max(0.0)
            .min(law.contact_max);
        (d_n, w_f)
    }

    /// The angle the bit turned in this step for the solved twist `phi_end` (rad): the top's
    /// turn plus the change of the bit's twist. The one accessor of "how far the bit turned".
    #[inline]
    pub(super) fn bit_turn(&self, phi_end: f64) -> f64 {
        self.loads.omega * self.nm.dt + (phi_end - self.to.x[N - 1])
    }

    /// Cut the profile with the solved step (call before the Newmark update).
    #[inline]
    pub(super) fn cut_rock(&mut self) {
        if self.model.cut.is_none() {
            return;
        }
        let b = N - 1;
        let top_end = self.feed.position_m();
        let top_start = top_end - self.loads.top_v * self.nm.dt;
        let turn = self.bit_turn(self.work.to_x[b]);
        self.profile
            .sweep(turn, self.ax.x[b] + top_start, self.work.ax_x[b] + top_end);
    }

    /// Re-seat the profile under the bit of a static state at bit force `w0`, rotating or not,
    /// keeping the hole reference continuous (the top does not jump).
    pub(super) fn seat_profile(&mut self, law: &DepthOfCut, w0: f64) {
        let before = self.profile.hole_depth();
        let (d_n, _, _) = law.at_weight(w0);
        let u_bit = self.ax.x[N - 1] + self.feed.position_m();
        if self.omega != 0.0 {
            self.profile.reset(u_bit, d_n);
        } else {
            // At rest: a flat bottom with the bit indented by d_n.
            self.profile.reset(u_bit - d_n, 0.0);
        }
        self.hole_ref += self.profile.hole_depth() - before;
    }

    /// The depth-of-cut law's state: (depth of cut per blade d_n of the last step, m; hole
    /// depth, m, absolute in the twin's axial frame (+ down), its advance since the start
    /// included). `None` with the paper's law.
    pub fn depth_of_cut(&self) -> Option<(f64, f64)> {
        let law = self.model.cut?;
        Some((self.cut_state(&law).0, self.profile.hole_depth()))
    }
}

#[cfg(test)]
mod tests {
    use crate::twin::test_support::paper;
    use drilltwin_shared::config::{BitLawKind, Initial};
    use drilltwin_shared::wire::SurfaceInput;

    fn pdc(initial: Initial) -> crate::Twin<32> {
        paper(|c| {
            c.bit_rock.law = BitLawKind::DepthOfCut;
            c.operation.wob_amplitude_kn = 0.0;
            c.tool.enabled = false;
            c.estimator.enabled = false;
            c.sim.initial = initial;
        })
    }

    /// The steady static state: the bit force is the WOB, the torque the law's at that weight,
    /// the depth of cut the law's split of it; one step later still (to rounding of the
    /// dynamics: the string starts in its steady wind-up).
    #[test]
    fn steady_state_is_the_law_at_the_set_point() {
        let mut t = pdc(Initial::Steady);
        let law = t.model.cut.unwrap();
        let (d_n, _, torque) = law.at_weight(140e3);
        assert_eq!(t.estimate().bit_torque_nm, torque);
        assert!((4e3..=8e3).contains(&torque), "{torque}");
        let omega = t.model.surface_speed;
        let e = t.step(&SurfaceInput::new(t.dt(), omega, 140e3, true));
        assert!((e.bit_force_n - 140e3).abs() < 2e3, "{}", e.bit_force_n);
        let (d, _) = t.depth_of_cut().unwrap();
        assert!((d - d_n).abs() < 0.05 * d_n, "{d} vs {d_n}");
        assert!(!t.stuck);
    }

    /// At rest the bit is indented into a flat bottom: a step without rotation cuts nothing and
    /// the hole does not move; turning, the hole deepens and the top follows it.
    #[test]
    fn the_rock_moves_only_when_the_bit_cuts() {
        let mut t = pdc(Initial::Rest);
        let h0 = t.depth_of_cut().unwrap().1;
        for k in 1..=200 {
            t.step(&SurfaceInput::new(k as f64 * t.dt(), 0.0, 140e3, true));
        }
        assert_eq!(t.depth_of_cut().unwrap().1, h0);
        let omega = t.model.surface_speed;
        for k in 201..3000 {
            t.step(&SurfaceInput::new(k as f64 * t.dt(), omega, 140e3, true));
        }
        let h1 = t.depth_of_cut().unwrap().1;
        assert!(h1 > h0, "the hole deepens: {h0} → {h1}");
        // The top follows the hole as it stood at the step's start (a constant set-point adds
        // nothing to the feed).
        t.step(&SurfaceInput::new(3000.0 * t.dt(), omega, 140e3, true));
        assert_eq!(t.feed.position_m(), h1 - h0);
    }
}

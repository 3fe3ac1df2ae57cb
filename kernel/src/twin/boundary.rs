//! Stage 3 of [`Twin::step`]: the top drive, the top feed and the boundary values of the step.
//! The top speed Ω is piecewise constant per step; because the stored torsional DOF is the twist
//! relative to the top (MODEL.md §3.1), a speed change ΔΩ shifts every relative twist rate by
//! −ΔΩ so that the absolute node speeds stay continuous. The axial top is fed the same way
//! (the stretch formulation): the stored axial DOF is u − u_top, the top's feed speed u̇_top
//! (from the WOB set-point through [`crate::feed`]) is piecewise constant per step and a change
//! shifts every relative axial velocity by −Δu̇_top; the rock, fixed in the hole, sits at
//! u_r − u_top in that frame and moves at −u̇_top. With the applied-force bit (Option A) the
//! top stays fixed and the bit force is the set-point itself. Off bottom and in slips (the
//! operating state, `crate::operation`) the feed follows the measured gap between bit and hole
//! bottom instead, so the bit hangs free and tagging bottom is a contact event
//! ([`Twin::feed_target`]). Then the clock, the top angle θ_top (wrapped:
//! it only feeds periodic terms), the WOB harmonic `W_a sin(n θ_top)` (§3.2), and the time since
//! the impact tool was switched on (§5; the tool runs while its channel says so and, with a
//! flow channel, the flow is at or above its rated minimum).

use super::{StepLoads, Twin};
use crate::loads::bit::Axial;

impl<const N: usize> Twin<N> {
    /// Turn the top at `omega` (rad/s) for this step and feed it towards WOB set-point `w0` (N):
    /// shift the relative twist rates and axial velocities, advance the clock, and set the
    /// step's boundary loads.
    #[inline]
    pub(super) fn apply_boundary(&mut self, omega: f64, w0: f64) {
        let dt = self.nm.dt;
        let d_omega = omega - self.omega;
        if d_omega != 0.0 {
            for v in self.to.v.iter_mut() {
                *v -= d_omega;
            }
        }
        self.omega = omega;
        // The rock-spring boundary (Option B) is fed; the applied-force boundary (Option A) is
        // the idealised experiment of MODEL.md §3.2 whose bit force *is* the set-point (the
        // free-vibration validations step it to 0), with the top fixed.
        let v_before = self.feed.speed_m_s();
        let (w_feed, top_u, top_v) = match self.model.bit_axial {
            Axial::RockSpring { .. } => {
                let (w_set, lifting) = self.feed_target(w0);
                let p = if lifting {
                    self.lift_params
                } else {
                    self.feed_params
                };
                let out = match self.model.cut {
                    // The depth-of-cut law's rock moves: the top also follows the hole
                    // (`cut.rs`); off bottom the hole does not advance, so the lift mode's
                    // gap is measured from the hole as it is.
                    Some(_) => {
                        let follow = self.hole_advance();
                        self.feed.step_following(&p, w_set, follow)
                    }
                    None => self.feed.step(&p, w_set),
                };
                if !lifting {
                    self.lift_base_n = out.0;
                }
                out
            }
            Axial::Force => (w0, 0.0, 0.0),
        };
        // Lifted, the feed's WOB is negative (the bit hangs above the rock); the static WOB of
        // the step is then 0.
        let w_feed = w_feed.max(0.0);
        let d_v = top_v - v_before;
        if d_v != 0.0 {
            for v in self.ax.v.iter_mut() {
                *v -= d_v;
            }
        }
        self.steps += 1;
        self.time = self.steps as f64 * dt;
        self.theta_top = wrap_angle(self.theta_top + omega * dt);

        let harmonic = self.model.wob_amplitude * libm::sin(self.model.bit_factor * self.theta_top);
        self.loads = StepLoads {
            omega,
            rock_u: match self.model.cut {
                Some(_) => self.cut_surface(top_u),
                None => self.rock_u - top_u,
            },
            rock_v: -top_v,
            top_v,
            harmonic,
            w_static: w_feed,
            w_applied: (w_feed + harmonic).max(0.0),
        };
        // Pumps off turns the tool off: with a flow channel the tool runs only at or above its
        // rated minimum flow (`tool.min_flow_l_min`); without one its own channel decides. Off
        // bottom it is off too: its pulses are impacts against the rock (MODEL.md §5), which a
        // free-hanging bit does not have (applied to it as external forces they would shake
        // the string, and their mean's step at switch-off rings the lightly damped axial
        // modes: 0.4 m/s at the bit, measured).
        let tool_on = self.last_good.tool_on != 0
            && self.model.tool.is_some()
            && self.classifier.tool_flow_ok()
            && !self.classifier.state().off_bottom();
        self.tool_on_since = match (tool_on, self.tool_on_since) {
            (true, None) => Some(self.time - dt),
            (true, s) => s,
            (false, _) => None,
        };
    }
}

impl<const N: usize> Twin<N> {
    /// The feed's target (as a feed WOB, N) and whether it is the lift mode, for this step (issue 14 item 2,
    /// [`crate::feed`]). The measured bit depth is the block's: a rig derives it from the block
    /// position, blind to the string's stretch. So off bottom or in slips, with both depths
    /// known, the top follows the block: it stands `gap` above where it stood when last on
    /// bottom (feed WOB W_b then; target W_b − gap/C, the lift mode). Picking up first
    /// releases the stretch of W_b (the bit stays on bottom for the first W_b·C of block
    /// travel, as on a rig), then the bit hangs free; lowering back, the bit tags bottom at the
    /// block's speed and the WOB builds as the block returns to where it drilled. Back on
    /// bottom the lift mode goes on (target min(W_b − gap/C, w0)) while the feed WOB is
    /// negative (the bit above the rock), then the WOB set-point `w0` takes over through the
    /// rate-bounded feed, from where the top stands. Without depths (the paper case) it is
    /// always the set-point.
    pub(super) fn feed_target(&self, w0: f64) -> (f64, bool) {
        let gap = self.classifier.gap_m();
        let c = self.feed_params.compliance_m_n;
        let off_bottom = self.classifier.state().off_bottom();
        if off_bottom && gap.is_finite() {
            (self.lift_base_n - gap / c, true)
        } else if self.feed.wob_n() < 0.0 && gap.is_finite() {
            ((self.lift_base_n - gap / c).min(w0), true)
        } else {
            (w0, false)
        }
    }
}

/// Wrap an angle into [0, 2π) (the top angle only feeds periodic terms).
pub(super) fn wrap_angle(x: f64) -> f64 {
    let tau = 2.0 * core::f64::consts::PI;
    if (0.0..tau).contains(&x) {
        x
    } else {
        x - libm::floor(x / tau) * tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twin::test_support::paper;
    use core::f64::consts::PI;

    #[test]
    fn wrap_angle_maps_into_one_turn() {
        let tau = 2.0 * PI;
        // Inside [0, 2π): returned bit for bit.
        for x in [0.0, 1e-300, 1.0, PI, tau - 1e-12] {
            assert_eq!(wrap_angle(x).to_bits(), x.to_bits(), "{x}");
        }
        assert_eq!(wrap_angle(tau), 0.0);
        assert!((wrap_angle(-0.25) - (tau - 0.25)).abs() < 1e-15);
        assert!((wrap_angle(7.0) - (7.0 - tau)).abs() < 1e-15);
        assert!((wrap_angle(-3.0 * tau - 1.0) - (tau - 1.0)).abs() < 1e-12);
        // Far out (many turns): still in range.
        for x in [1e6, -1e6, 123_456.789, -0.0] {
            let w = wrap_angle(x);
            assert!((0.0..tau).contains(&w), "{x} -> {w}");
            let turns = (x - w) / tau;
            assert!((turns - libm::round(turns)).abs() < 1e-6, "{x} -> {w}");
        }
    }

    /// A change of the top speed shifts the relative twist rates by −ΔΩ: absolute node speeds
    /// are continuous across the step boundary.
    #[test]
    fn top_speed_change_keeps_absolute_speeds() {
        let mut t = paper(|_| {});
        let before: [f64; 32] = core::array::from_fn(|i| t.omega + t.to.v[i]);
        t.apply_boundary(t.omega + 1.5, t.model.wob);
        for (i, b) in before.iter().enumerate() {
            assert!((t.omega + t.to.v[i] - b).abs() < 1e-12, "node {i}");
        }
        assert_eq!(t.steps, 1);
        assert_eq!(t.time, t.nm.dt);
        assert_eq!(t.loads.omega, t.omega);
    }

    /// A change of the WOB set-point feeds the top (stretch formulation): the rock does not
    /// move in the hole, the top's feed speed jumps by what the feed gives and the relative axial
    /// velocities by minus that, so absolute axial speeds are continuous; the rock's position in
    /// the twin's frame is its place in the hole minus the top position. A constant set-point
    /// leaves the rock exactly where the static state put it.
    #[test]
    fn wob_change_feeds_the_top_and_keeps_absolute_axial_speeds() {
        let mut t = paper(|_| {});
        let rock = t.rock_position(t.model.wob);
        t.apply_boundary(t.omega, t.model.wob);
        assert_eq!(t.loads.rock_u.to_bits(), rock.to_bits());
        assert_eq!((t.loads.top_v, t.feed.position_m()), (0.0, 0.0));
        for k in 0..50 {
            let before: [f64; 32] = core::array::from_fn(|i| t.ax.v[i] + t.feed.speed_m_s());
            t.apply_boundary(t.omega, t.model.wob + 50e3);
            for (i, b) in before.iter().enumerate() {
                assert!(
                    (t.ax.v[i] + t.loads.top_v - b).abs() < 1e-15,
                    "step {k} node {i}"
                );
            }
            assert_eq!(t.loads.top_v, t.feed.speed_m_s());
            assert_eq!(t.loads.rock_v, -t.loads.top_v);
            assert_eq!(t.loads.rock_u, t.rock_u - t.feed.position_m());
            assert_eq!(t.rock_u, rock, "the rock stays in the hole");
        }
        assert!(t.loads.top_v > 0.0 && t.feed.position_m() > 0.0, "fed down");
    }

    /// The tool's pulse clock starts at the beginning of the first step with the tool on and
    /// stops when it is switched off.
    #[test]
    fn tool_clock_starts_and_stops() {
        let mut t = paper(|_| {});
        t.last_good.tool_on = 1;
        t.apply_boundary(t.omega, t.model.wob);
        assert_eq!(t.tool_on_since, Some(0.0));
        t.apply_boundary(t.omega, t.model.wob);
        assert_eq!(t.tool_on_since, Some(0.0));
        t.last_good.tool_on = 0;
        t.apply_boundary(t.omega, t.model.wob);
        assert_eq!(t.tool_on_since, None);
    }
}

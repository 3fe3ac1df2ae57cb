//! The twin's static states: the initial state of [`Twin::new`] and the defined recovery state
//! of `recover.rs`. Axial static equilibrium `K u = gravity − W0 e_bit` (buoyed weight per node,
//! MODEL.md §1.3; the bit force W0 at the bit, §3.2) and, rotating, the steady wind-up
//! `K φ = −C_fluid Ω − T_slip(W0, Ω) e_bit` (fluid drag on the rigid rotation, §1.5; the
//! slipping bit, §4, or the depth-of-cut law's torque at W0 with its bottom-hole profile seated
//! under the bit, `cut.rs`). The rock position u_r that gives a set-point W0 comes from the string's
//! static compliance at the bit, calibrated once.
//!
//! In a surveyed well (`crate::model::placement`) the axial solve is the soft-string tension
//! of the path (gravity `q ΔTVD`; no axial friction at rest or in steady rotation, where the
//! axial sliding speed is zero), and the string is then laid on the wall in one bounded pass,
//! node by node (`place_in_hole`): the lateral load of the hole `f` (lateral weight and T·κ of
//! that tension, `Twin::hole_loads`) is balanced by the wall — turning, by the wall's normal
//! force and the friction of the spin together, `f = F_n (n + μ_w s t)`, so the contact normal
//! is `f̂` turned back by `atan(μ_w s)` and `F_n = |f| / √(1 + μ_w² s²)` (s = sgn_ε of the
//! sliding speed R_s Ω, or its smooth resolved form) — at radius `r = δ + (F_n/K_h)^{2/3}`
//! (`δ + F_n/K_c` for the linear law). Turning, the wind-up takes the friction moments
//! `T_f = −μ_w s F_n R_s` of those contacts too. Each node's balance is exact for the string
//! as a chain of independent nodes; what the bending and geometric stiffness between nodes at
//! different offsets add is left to the first steps (a small transient, measured in
//! `tests/physics/curved_hole.rs`), not iterated here. Not done with a mud motor (its steady
//! state re-solves the torsion without the wall's moments).

use super::Twin;
use crate::loads::bit::Axial;
use crate::loads::contact::ContactForce;
use crate::solver::thomas;

use super::{LateralState, ScalarState};

impl<const N: usize> Twin<N> {
    /// Static axial solve `K u = gravity − F_bit e_bit` and the rock position that gives W0.
    pub(super) fn calibrate_bit(&mut self) {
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

    /// Rock-surface position for WOB set-point `w0` (static bit force = w0) with the top at 0.
    #[inline]
    pub(super) fn rock_position(&self, w0: f64) -> f64 {
        self.bit_u_free - w0 * self.top_to_rock_compliance()
    }

    /// Static axial compliance from the top to the rock, C_string + 1/k_r (m/N): the top feed
    /// per newton of WOB.
    pub(super) fn top_to_rock_compliance(&self) -> f64 {
        let k_r = match (self.model.bit_axial, self.model.cut) {
            // The bit stands d_n/2 below the hole's mean depth in steady drilling (`cut.rs`).
            (_, Some(law)) => 2.0 * law.cutting_stiffness(),
            (Axial::RockSpring { stiffness, .. }, None) => stiffness,
            (Axial::Force, None) => f64::INFINITY,
        };
        self.bit_compliance + 1.0 / k_r
    }

    /// Set the state to static axial equilibrium at bit force `w0` and, if `omega > 0`, uniform
    /// rotation at `omega` with the steady wind-up (bit slipping); otherwise at rest, bit stuck.
    pub(super) fn set_static_state(&mut self, omega: f64, w0: f64) {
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
            r[N - 1] -= self.static_bit_torque(w0, omega);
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
            self.static_bit_torque(w0, omega)
        } else {
            0.0
        };
        self.work.contact = [ContactForce::default(); N];
        if self.model.placement.is_some() {
            self.place_in_hole(omega);
        }
        // With a mud motor the torsional part is solved again with the motor's steady speed.
        self.motor_static_state(omega, w0);
        if let Some(law) = self.model.cut {
            self.seat_profile(&law, w0);
        }
    }

    /// Lay the string on the wall of the surveyed hole at spin `omega` (module head): lateral
    /// positions and contact states per node, and turning, the wind-up with the wall's friction
    /// moments. One pass over the nodes (bounded).
    fn place_in_hole(&mut self, omega: f64) {
        let nm = self.nm;
        for i in 0..N - 1 {
            let Some(wall) = self.model.wall[i] else {
                continue;
            };
            let f = self.hole_loads(i);
            let f_mag = libm::sqrt(f[0] * f[0] + f[1] * f[1]);
            if !(f_mag > 0.0) || !f_mag.is_finite() {
                continue;
            }
            // The friction direction of the spin alone (no axial or whirl sliding).
            let vc = wall.radius * omega;
            let s = if wall.sliding {
                vc / libm::sqrt(vc * vc + wall.reg_speed * wall.reg_speed)
            } else if libm::fabs(vc) >= wall.reg_speed {
                if vc > 0.0 { 1.0 } else { -1.0 }
            } else {
                vc / wall.reg_speed
            };
            let m = wall.friction * s;
            let root = libm::sqrt(1.0 + m * m);
            let f_n = f_mag / root;
            // n = f̂ turned by −atan(m): cos = 1/root, sin = m/root.
            let (fy, fz) = (f[0] / f_mag, f[1] / f_mag);
            let n = [(fy + m * fz) / root, (fz - m * fy) / root];
            let pen = if wall.hertz {
                libm::pow(f_n / wall.stiffness, 2.0 / 3.0)
            } else {
                f_n / wall.stiffness
            };
            let r = wall.clearance + pen;
            self.la.x[i][0] = r * n[0];
            self.la.x[i][1] = r * n[1];
            self.work.contact[i] = wall.evaluate(
                [self.la.x[i][0], self.la.x[i][1]],
                [0.0, 0.0],
                omega,
                0.0,
                nm.a1,
            );
        }
        self.work.la_x = self.la.x;
        if omega != 0.0 {
            let mut r = [0.0; N];
            for (i, ri) in r.iter_mut().enumerate() {
                *ri = -self.sys.to_c[i] * omega + self.work.contact[i].torque;
            }
            r[N - 1] -= self.work.bit_torque;
            let mut w = [0.0; N];
            thomas(
                &self.sys.to_k.d,
                &self.sys.to_k.o,
                &r,
                None,
                &mut self.to.x,
                &mut w,
            );
            self.work.to_x = self.to.x;
        }
    }

    /// The slipping bit's torque at bit force `w0` and speed `omega` of the configured law.
    fn static_bit_torque(&self, w0: f64, omega: f64) -> f64 {
        match self.model.cut {
            Some(law) => law.at_weight(w0).2,
            None => self.model.bit.slip_torque(w0, omega),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::twin::test_support::paper;
    use drilltwin_shared::config::Initial;

    /// At rest, every element carries the buoyed weight below it minus W0 (tension positive),
    /// so the hook load is the string's buoyed weight G_b minus W0 and the bit force is W0.
    #[test]
    fn static_state_balances_weight_and_wob() {
        for initial in [Initial::Rest, Initial::Steady] {
            let t = paper(|c| c.sim.initial = initial);
            let w0 = t.model.wob;
            assert!(w0 > 0.0);
            let g_b = t.buoyed_weight;
            let total: f64 = t.sys.top_gravity + t.sys.gravity.iter().sum::<f64>();
            assert_eq!(g_b, total);
            // Sanity of the weight itself: 5.4 km of mostly 5½" pipe, buoyed, ≈ 1.3 MN.
            assert!(g_b > 1.0e6 && g_b < 2.0e6, "G_b = {g_b}");
            let mut below = 0.0;
            for e in (0..32).rev() {
                below += t.sys.gravity[e];
                let n_e = t.element_force(e);
                assert!(
                    (n_e - (below - w0)).abs() <= 1e-9 * g_b,
                    "{initial:?} element {e}: {n_e} vs {}",
                    below - w0
                );
            }
            let est = t.estimate();
            assert!(
                (est.hook_load_n - (g_b - w0)).abs() <= 1e-9 * g_b,
                "{initial:?}: hook {} vs G_b − W0 = {}",
                est.hook_load_n,
                g_b - w0
            );
            assert_eq!(est.bit_force_n, w0);
            assert_eq!(t.stuck, initial == Initial::Rest);
            assert!(t.ax.v.iter().chain(t.ax.a.iter()).all(|&x| x == 0.0));
        }
    }

    /// Rotating, the steady wind-up balances the fluid drag and the bit's slip torque: the
    /// surface torque is their sum and the bit torque is the slip torque at (W0, Ω).
    #[test]
    fn steady_wind_up_balances_drag_and_bit_torque() {
        let t = paper(|c| c.sim.initial = Initial::Steady);
        let omega = t.model.surface_speed;
        let slip = t.model.bit.slip_torque(t.model.wob, omega);
        let drag: f64 = t.sys.top_tors_drag * omega + t.sys.to_c.iter().sum::<f64>() * omega;
        let est = t.estimate();
        assert_eq!(est.bit_torque_nm, slip);
        assert!(
            (est.surface_torque_nm - (slip + drag)).abs() <= 1e-9 * (slip + drag),
            "{} vs {}",
            est.surface_torque_nm,
            slip + drag
        );
        assert!(slip > 0.0 && drag > 0.0);
    }

    /// The calibrated rock position gives the set-point as the static bit force of the rock
    /// spring, for any W0.
    #[test]
    fn rock_position_gives_the_set_point() {
        let t = paper(|_| {});
        let crate::loads::bit::Axial::RockSpring { stiffness, .. } = t.model.bit_axial else {
            panic!("the paper case has a rock spring");
        };
        for w0 in [0.0, 50e3, 140e3, 300e3] {
            let mut s = paper(|_| {});
            s.set_static_state(0.0, w0);
            let u_bit = s.ax.x[31];
            let f = stiffness * (u_bit - t.rock_position(w0));
            assert!((f - w0).abs() <= 1e-6 * w0.max(1.0), "W0 {w0}: {f}");
        }
    }
}

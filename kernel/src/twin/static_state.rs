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
//! `T_f = −μ_w s F_n R_s` of those contacts too. That node-by-node balance is the start of a
//! bounded Newton iteration of the whole string at rest (`relax_in_hole`: bending and tension
//! between nodes at different offsets — the BHA's stiff collars between stabilizers and the
//! restrained bit need it: without it the first step throws the near-bit nodes at 30 m/s);
//! turning, each contact is then turned back by atan(μ_w s) node by node, so the torque's
//! geometric stiffness and the position dependence of the friction are left to the first
//! steps (the transient is measured in `tests/physics/curved_hole.rs`). Not done with a mud motor (its steady
//! state re-solves the torsion without the wall's moments).

use super::Twin;
use crate::loads::bit::Axial;
use crate::loads::contact::ContactForce;
use crate::solver::thomas;

use super::assemble::add_element_blocks;
use super::{LateralState, ScalarState};
use crate::model::element;
use crate::solver::{block_factor, block_solve};

/// Wall penetration at normal force `f_n` (Hertz or linear law), m.
fn penetration(wall: &crate::loads::contact::Wall, f_n: f64) -> f64 {
    if wall.hertz {
        libm::pow(f_n / wall.stiffness, 2.0 / 3.0)
    } else {
        f_n / wall.stiffness
    }
}

/// Newton iterations of the static lateral equilibrium in a surveyed hole (bound).
const STATIC_NEWTON: usize = 60;
/// Largest lateral step of one of them, m.
const STATIC_STEP_M: f64 = 0.01;
/// Their convergence: the largest lateral step, m.
const STATIC_TOLERANCE_M: f64 = 1e-10;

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
            self.wind_up(omega, self.static_bit_torque(w0, omega), false);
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

    /// The steady wind-up at uniform spin `omega` into the torsional state: `K_t φ = −c_t ω`
    /// with the bit torque `bit_torque` at the bit and, with `wall`, each node's wall friction
    /// moment (the contact states in the work area).
    fn wind_up(&mut self, omega: f64, bit_torque: f64, wall: bool) {
        let mut r = [0.0; N];
        for (i, ri) in r.iter_mut().enumerate() {
            *ri = -self.sys.to_c[i] * omega;
            if wall {
                *ri += self.work.contact[i].torque;
            }
        }
        r[N - 1] -= bit_torque;
        let mut w = [0.0; N];
        thomas(
            &self.sys.to_k.d,
            &self.sys.to_k.o,
            &r,
            None,
            &mut self.to.x,
            &mut w,
        );
    }

    /// Lay the string on the wall of the surveyed hole at spin `omega` (module head): lateral
    /// positions and contact states per node, and turning, the wind-up with the wall's friction
    /// moments. Bounded: one pass, the static Newton's bound, one pass.
    fn place_in_hole(&mut self, omega: f64) {
        let nm = self.nm;
        // Node by node, at rest: the wall's normal force balances the hole's load.
        for i in 0..N - 1 {
            let Some(wall) = self.model.wall[i] else {
                continue;
            };
            let f = self.hole_loads(i);
            let f_mag = libm::sqrt(f[0] * f[0] + f[1] * f[1]);
            if !(f_mag > 0.0 && f_mag.is_finite()) {
                continue;
            }
            let r = wall.clearance + penetration(&wall, f_mag);
            self.la.x[i][0] = r * f[0] / f_mag;
            self.la.x[i][1] = r * f[1] / f_mag;
        }
        // The whole string at rest (bending and tension between the nodes).
        self.relax_in_hole();
        // Turning: each contact turned back by atan(μ_w s) about the hole's axis, its normal
        // force reduced by √(1 + μ_w² s²), so that normal force and friction balance the same load.
        for i in 0..N - 1 {
            let Some(wall) = self.model.wall[i] else {
                continue;
            };
            let c = self.work.contact[i];
            if omega != 0.0 && c.normal > 0.0 {
                let (_, s, _, _, _) = wall.direction(0.0, wall.radius * omega);
                let m = wall.friction * s;
                let root = libm::sqrt(1.0 + m * m);
                let f_n = c.normal / root;
                // n turned by −atan(m): cos = 1/root, sin = m/root.
                let (ny, nz) = (c.n[0], c.n[1]);
                let n = [(ny + m * nz) / root, (nz - m * ny) / root];
                let r = wall.clearance + penetration(&wall, f_n);
                self.la.x[i][0] = r * n[0];
                self.la.x[i][1] = r * n[1];
            }
            let x = self.la.x[i];
            self.work.contact[i] = wall.evaluate([x[0], x[1]], [0.0, 0.0], omega, 0.0, nm.a1);
        }
        self.work.la_x = self.la.x;
        if omega != 0.0 {
            self.wind_up(omega, self.work.bit_torque, true);
            self.work.to_x = self.to.x;
        }
    }

    /// Static lateral equilibrium of the string at rest on the wall from the node-by-node
    /// placement (module head): bounded Newton on `K_s x = f_hole + f_wall(x)` with `K_s` the
    /// bending and axial-force geometric stiffness of the static state (the dynamic step's K
    /// at t = 0 but for the torque's geometric term) and the wall's normal force linearised
    /// (`k_n n nᵀ + F_n/r (I − n nᵀ)`). Steps are limited to 1 cm per node. Leaves the contact states at the result; `sys.la_hat` and the
    /// lateral factorisation are scratch here (the callers refresh them).
    fn relax_in_hole(&mut self) {
        let omega = 0.0;
        let b = N - 1;
        let a1 = self.nm.a1;
        let hat = &mut self.sys.la_hat;
        hat.d = self.sys.la_k.d;
        hat.o = self.sys.la_k.o;
        for e in 0..N {
            let p = &self.model.elem[e];
            let n_e = self.element_force(e);
            let half = p.q * p.length / 2.0;
            let kg = element::geometric_axial(n_e + half, n_e - half, p.length);
            add_element_blocks(&mut self.sys.la_hat, e, &kg);
        }
        // Bit: lateral displacement restrained, as in the dynamic step.
        for k in 0..2 {
            for j in 0..4 {
                self.sys.la_hat.d[b][(k, j)] = 0.0;
                self.sys.la_hat.d[b][(j, k)] = 0.0;
                self.sys.la_hat.o[b][(j, k)] = 0.0;
            }
            self.sys.la_hat.d[b][(k, k)] = 1.0;
        }
        let mut jac = [[0.0f64; 3]; N];
        for _ in 0..STATIC_NEWTON {
            for i in 0..N {
                let mut r = -self.sys.la_hat.row_mul(&self.la.x, i);
                jac[i] = [0.0; 3];
                if i < b {
                    let f = self.hole_loads(i);
                    r[0] += f[0];
                    r[1] += f[1];
                    if let Some(wall) = self.model.wall[i] {
                        let x = self.la.x[i];
                        let c = wall.evaluate([x[0], x[1]], [0.0, 0.0], omega, 0.0, a1);
                        r[0] += c.force[0];
                        r[1] += c.force[1];
                        if c.normal > 0.0 {
                            let rad = wall.clearance + c.penetration;
                            let g = c.normal / rad;
                            let (ny, nz) = (c.n[0], c.n[1]);
                            jac[i] = [
                                c.tangent * ny * ny + g * (1.0 - ny * ny),
                                (c.tangent - g) * ny * nz,
                                c.tangent * nz * nz + g * (1.0 - nz * nz),
                            ];
                        }
                        self.work.contact[i] = c;
                    }
                } else {
                    r[0] = 0.0;
                    r[1] = 0.0;
                }
                self.work.la_r[i] = r;
            }
            for i in 0..N {
                let d = &mut self.sys.la_hat.d[i];
                d[(0, 0)] += jac[i][0];
                d[(0, 1)] += jac[i][1];
                d[(1, 0)] += jac[i][1];
                d[(1, 1)] += jac[i][2];
            }
            block_factor(
                &self.sys.la_hat.d,
                &self.sys.la_hat.o,
                &mut self.work.la_sinv,
                &mut self.work.la_w,
            );
            block_solve(
                &self.sys.la_hat.o,
                &self.work.la_sinv,
                &self.work.la_w,
                &self.work.la_r,
                &mut self.work.la_tmp,
            );
            for i in 0..N {
                let d = &mut self.sys.la_hat.d[i];
                d[(0, 0)] -= jac[i][0];
                d[(0, 1)] -= jac[i][1];
                d[(1, 0)] -= jac[i][1];
                d[(1, 1)] -= jac[i][2];
            }
            let mut big = 0.0f64;
            for dx in self.work.la_tmp.iter() {
                big = big.max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
            }
            if !big.is_finite() {
                break;
            }
            let scale = if big > STATIC_STEP_M {
                STATIC_STEP_M / big
            } else {
                1.0
            };
            for i in 0..N {
                self.la.x[i] += self.work.la_tmp[i] * scale;
            }
            if big < STATIC_TOLERANCE_M {
                break;
            }
        }
        for i in 0..b {
            if let Some(wall) = self.model.wall[i] {
                let x = self.la.x[i];
                self.work.contact[i] = wall.evaluate([x[0], x[1]], [0.0, 0.0], omega, 0.0, a1);
            }
        }
        self.work.factored_step = u64::MAX;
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

//! The paper's node iteration (MODEL.md §8, eqs. 14–15): symmetric block Gauss–Seidel on the
//! Newmark-effective system, one "iteration step" = a down sweep (top → bit) then an up sweep
//! (bit → top), always using the newest neighbour values.
//!
//! At each node the three DOF groups are relaxed in turn:
//! * axial: `u_i = (R̂_i − K̂_{i,i±1} u_{i±1}) / K̂_ii`, at the bit with the rock spring (§3.2),
//!   at a contact node with the sliding law's axial wall friction (`crate::loads::contact`)
//!   linearised in the axial speed (2 local Newton steps);
//! * torsion: the same, at the bit with the stick/slip procedure (§4), at a contact node with
//!   the friction moment linearised in the spin (2 local Newton steps);
//! * lateral: `x_i = K̂_ii⁻¹ (R̂_i − K̂_{i,i±1} x_{i±1})`, then the contact check (§6): a node past
//!   its clearance gets the Hertz force with the tangent `dF_n/dr · n nᵀ` added through a
//!   Sherman–Morrison update of the precomputed K̂_ii⁻¹ (3 local Newton steps), so it cannot
//!   tunnel through the wall.
//!
//! Convergence (§8.2): ε = max over translations and rotations of the largest change in the
//! sweep divided by the largest step increment. The loop is bounded by `max_sweeps`; at the bound
//! the last iterate is accepted and the caller flags the step (§8.4).

use crate::solver::V4;
use crate::twin::Twin;

/// Local Newton steps for a contact node's lateral solve.
const CONTACT_NEWTON: usize = 3;
/// Local Newton steps for the friction moment in the torsional solve.
const FRICTION_NEWTON: usize = 2;

impl<const N: usize> Twin<N> {
    /// Run bounded node-iteration sweeps from the predictor. Returns (sweeps, final ε).
    pub(in crate::twin) fn solve_node_iteration(&mut self) -> (u32, f64) {
        let mut eps = f64::INFINITY;
        let mut k = 0u32;
        while k < self.max_sweeps {
            k += 1;
            let mut delta = [0.0f64; 2];
            for i in 0..N {
                self.relax_node(i, &mut delta);
            }
            for i in (0..N - 1).rev() {
                self.relax_node(i, &mut delta);
            }
            let (s_tr, s_rot) = self.increment_scales();
            eps = (delta[0] / s_tr).max(delta[1] / s_rot);
            if !eps.is_finite() {
                break;
            }
            if eps <= self.tolerance {
                break;
            }
        }
        (k, eps)
    }

    /// Relax node `i` (all three DOF groups), accumulating the largest changes
    /// `delta = [translation, rotation]`.
    fn relax_node(&mut self, i: usize, delta: &mut [f64; 2]) {
        let nm = self.nm;
        let is_bit = i == N - 1;

        // Axial.
        let u = if is_bit {
            let (u, f) = self.bit_axial_local(self.work.ax_x[i - 1]);
            self.work.bit_force = f;
            u
        } else {
            let b = self.work.ax_r[i] - self.sys.ax_hat.off_mul(&self.work.ax_x, i);
            let d = self.sys.ax_hat.d[i];
            match self.model.wall[i] {
                // Axial wall friction (the sliding law): local Newton on the node's row.
                Some(wall) if wall.sliding && self.work.contact[i].normal > 0.0 => {
                    let c = self.work.contact[i];
                    let vc = wall.radius * self.spin(i, self.work.to_x[i]) + c.whirl;
                    let mut u = self.work.ax_x[i];
                    for _ in 0..FRICTION_NEWTON {
                        let (f, rate) = wall.friction_axial(c.normal, vc, self.axial_speed(i, u));
                        let k = rate * nm.a1;
                        u = (b + f - k * u) / (d - k);
                    }
                    u
                }
                _ => b / d,
            }
        };
        delta[0] = delta[0].max(libm::fabs(u - self.work.ax_x[i]));
        self.work.ax_x[i] = u;

        // Torsion.
        let phi = if is_bit {
            let r = self.bit_torsion_local(self.work.to_x[i - 1], self.torque_wob());
            self.work.bit_torque = r.torque;
            self.work.bit_stuck = r.stuck;
            r.phi
        } else {
            let b = self.work.to_r[i] - self.sys.to_hat.off_mul(&self.work.to_x, i);
            let d = self.sys.to_hat.d[i];
            match self.model.wall[i] {
                Some(wall) if self.work.contact[i].normal > 0.0 => {
                    let normal = self.work.contact[i].normal;
                    let whirl = self.work.contact[i].whirl;
                    let ua = self.axial_speed(i, u);
                    let mut phi = self.work.to_x[i];
                    for _ in 0..FRICTION_NEWTON {
                        let (t, rate) = wall.friction_torque(normal, whirl, self.spin(i, phi), ua);
                        let k = rate * nm.a1;
                        phi = (b + t - k * phi) / (d - k);
                    }
                    phi
                }
                _ => b / d,
            }
        };
        delta[1] = delta[1].max(libm::fabs(phi - self.work.to_x[i]));
        self.work.to_x[i] = phi;

        // Lateral.
        if !self.lateral_live {
            return;
        }
        let mut b = self.work.la_r[i] - self.sys.la_hat.off_mul(&self.work.la_x, i);
        let dinv = self.sys.la_dinv[i];
        let x = if is_bit {
            b[0] = 0.0;
            b[1] = 0.0;
            dinv * b
        } else {
            let mut x = dinv * b;
            if let Some(wall) = self.model.wall[i] {
                let spin = self.spin(i, phi);
                let ua = self.axial_speed(i, u);
                let mut c = wall.evaluate([x[0], x[1]], self.la_pos_vel(i, &x), spin, ua, nm.a1);
                if c.penetration > 0.0 {
                    for _ in 0..CONTACT_NEWTON {
                        let n4 = V4::new(c.n[0], c.n[1], 0.0, 0.0);
                        let f4 = V4::new(c.force[0], c.force[1], 0.0, 0.0);
                        let rhs = b + f4 + n4 * (c.tangent * n4.dot(&x));
                        let y = dinv * rhs;
                        let z = dinv * n4;
                        x = y - z * (c.tangent * n4.dot(&y) / (1.0 + c.tangent * n4.dot(&z)));
                        c = wall.evaluate([x[0], x[1]], self.la_pos_vel(i, &x), spin, ua, nm.a1);
                    }
                }
                self.work.contact[i] = c;
            }
            x
        };
        let dx = x - self.work.la_x[i];
        delta[0] = delta[0].max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
        delta[1] = delta[1].max(libm::fabs(dx[2])).max(libm::fabs(dx[3]));
        self.work.la_x[i] = x;
    }
}

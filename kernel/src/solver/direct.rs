//! Direct block-tridiagonal solve of the Newmark-effective system (MODEL.md §8.4): scalar Thomas
//! for the axial and torsional chains, block Thomas for the lateral 4×4 chain.
//!
//! The local nonlinearities are linearised at the current iterate and the global system is
//! solved exactly; this repeats (bounded by `max_sweeps`) until the increment test of §8.2
//! passes, a Newton-like iteration with the same fixed point as converged node iteration:
//! * bit axial: the rock spring's tangent k_r + a1 c_r on the bit's diagonal while it is active;
//! * bit torsion: the node-local stick/slip oracle of §4 decides; a stuck bit is a fixed row
//!   (φ_b = φ*), a slipping bit adds the slope of the velocity-weakening torque;
//! * contact: `dF_n/dr · n nᵀ` on the node's lateral diagonal block, the friction moment's
//!   rate on its torsional diagonal.
//!
//! Without contact the lateral factorisation is computed once per step and reused.

use super::{V4, block_factor, block_solve, thomas};
use crate::bit;
use crate::twin::Twin;

impl<const N: usize> Twin<N> {
    /// Run bounded direct iterations from the predictor. Returns (iterations, final ε).
    pub(crate) fn solve_direct(&mut self) -> (u32, f64) {
        let nm = self.nm;
        let b = N - 1;
        let mut eps = f64::INFINITY;
        let mut k = 0u32;
        while k < self.max_sweeps {
            k += 1;
            let mut delta = [0.0f64; 2];

            // Axial chain, with the rock spring's tangent on the bit row while it is active.
            let h_ax = self.ax_hist(b);
            let (_, f_now) = self.bit_axial_local(self.work.ax_x[b - 1]);
            // Only the bit row differs from the constant matrix: the prefactored solve applies.
            let r = &mut self.work.scratch_b;
            *r = self.work.ax_r;
            let mut d_last = self.sys.ax_hat.d[b];
            let l = self.loads;
            match self.model.bit_axial {
                bit::Axial::RockSpring { stiffness, damping } if f_now > 0.0 => {
                    let kt = stiffness + damping * nm.a1;
                    let c0 = -stiffness * l.rock_u
                        + damping * (-nm.a1 * h_ax.u - nm.a4 * h_ax.v - nm.a5 * h_ax.a)
                        + l.harmonic;
                    d_last += kt;
                    r[b] -= c0;
                }
                bit::Axial::RockSpring { .. } => {}
                bit::Axial::Force => r[b] -= l.w_applied,
            }
            self.sys.ax_fact.solve(
                &self.sys.ax_hat.o,
                r,
                d_last,
                None,
                &mut self.work.scratch_c,
            );
            // Node-local correction of the bit at the new neighbour values, so the accepted state
            // always agrees with the bit's contact state (exact for the piecewise-linear spring).
            let (u, f) = self.bit_axial_local(self.work.scratch_c[b - 1]);
            self.work.scratch_c[b] = u;
            self.work.bit_force = f;
            for i in 0..N {
                delta[0] = delta[0].max(libm::fabs(self.work.scratch_c[i] - self.work.ax_x[i]));
            }
            self.work.ax_x = self.work.scratch_c;

            // Torsional chain: contact friction rates on the diagonals; a stuck bit is a fixed
            // row, a slipping bit adds the slope of the velocity-weakening torque.
            let w = self.torque_wob();
            let h = self.to_hist(b);
            let res = self.bit_torsion_local(self.work.to_x[b - 1], w);
            let d = &mut self.work.scratch_a;
            let r = &mut self.work.scratch_b;
            *r = self.work.to_r;
            let mut rows_modified = false;
            for i in 0..b {
                if let Some(wall) = self.model.wall[i] {
                    let c = &self.work.contact[i];
                    if c.normal > 0.0 {
                        let phi0 = self.work.to_x[i];
                        let spin = self.loads.omega
                            + nm.velocity(phi0, self.to.x[i], self.to.v[i], self.to.a[i]);
                        let (t, rate) = wall.friction_torque(c.normal, self.work.whirl[i], spin);
                        let kk = rate * nm.a1;
                        if !rows_modified && kk != 0.0 {
                            *d = self.sys.to_hat.d;
                            rows_modified = true;
                        }
                        if kk != 0.0 {
                            d[i] -= kk;
                        }
                        r[i] += t - kk * phi0;
                    }
                }
            }
            let mut d_last = self.sys.to_hat.d[b];
            let fixed = if res.stuck {
                Some(res.phi)
            } else {
                let om = self.loads.omega + nm.velocity(res.phi, h.u, h.v, h.a);
                let slope = w.max(0.0) * self.model.bit.radius * self.model.bit.dmu(om) * nm.a1;
                d_last += slope;
                r[b] += -res.torque + slope * res.phi;
                None
            };
            if rows_modified {
                d[b] = d_last;
                thomas(
                    d,
                    &self.sys.to_hat.o,
                    r,
                    fixed,
                    &mut self.work.scratch_c,
                    &mut self.work.scratch_d,
                );
            } else {
                self.sys.to_fact.solve(
                    &self.sys.to_hat.o,
                    r,
                    d_last,
                    fixed,
                    &mut self.work.scratch_c,
                );
            }
            // Node-local stick/slip correction of the bit at the new neighbour values: accepted
            // twist, torque and stick state always agree, and a changed decision shows in ε.
            let res = self.bit_torsion_local(self.work.scratch_c[b - 1], w);
            self.work.scratch_c[b] = res.phi;
            self.work.bit_torque = res.torque;
            self.work.bit_stuck = res.stuck;
            for i in 0..N {
                delta[1] = delta[1].max(libm::fabs(self.work.scratch_c[i] - self.work.to_x[i]));
            }
            self.work.to_x = self.work.scratch_c;

            // Lateral chain.
            if self.lateral_live {
                self.solve_lateral_direct(&mut delta);
            }

            let (s_tr, s_rot) = self.increment_scales();
            eps = (delta[0] / s_tr).max(delta[1] / s_rot);
            if !eps.is_finite() || eps <= self.tolerance {
                break;
            }
        }
        (k, eps)
    }

    /// One direct solve of the lateral chain with contact tangents at the current iterate.
    fn solve_lateral_direct(&mut self, delta: &mut [f64; 2]) {
        let nm = self.nm;
        let b = N - 1;
        let any_contact = self.work.contact.iter().any(|c| c.normal > 0.0);
        if any_contact {
            self.work.la_dmod = self.sys.la_hat.d;
            self.work.la_rhs = self.work.la_r;
            for i in 0..b {
                let c = self.work.contact[i];
                if c.normal > 0.0 {
                    let n4 = V4::new(c.n[0], c.n[1], 0.0, 0.0);
                    self.work.la_dmod[i] += n4 * n4.transpose() * c.tangent;
                    self.work.la_rhs[i] += V4::new(c.force[0], c.force[1], 0.0, 0.0)
                        + n4 * (c.tangent * n4.dot(&self.work.la_x[i]));
                }
            }
            block_factor(
                &self.work.la_dmod,
                &self.sys.la_hat.o,
                &mut self.work.la_sinv,
                &mut self.work.la_w,
            );
            self.work.factored_step = u64::MAX;
            block_solve(
                &self.sys.la_hat.o,
                &self.work.la_sinv,
                &self.work.la_w,
                &self.work.la_rhs,
                &mut self.work.la_tmp,
            );
        } else {
            if self.work.factored_step != self.steps() {
                block_factor(
                    &self.sys.la_hat.d,
                    &self.sys.la_hat.o,
                    &mut self.work.la_sinv,
                    &mut self.work.la_w,
                );
                self.work.factored_step = self.steps();
            }
            block_solve(
                &self.sys.la_hat.o,
                &self.work.la_sinv,
                &self.work.la_w,
                &self.work.la_r,
                &mut self.work.la_tmp,
            );
        }
        for i in 0..N {
            let dx = self.work.la_tmp[i] - self.work.la_x[i];
            delta[0] = delta[0].max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
            delta[1] = delta[1].max(libm::fabs(dx[2])).max(libm::fabs(dx[3]));
        }
        self.work.la_x = self.work.la_tmp;
        // Contact at the new iterate.
        for i in 0..b {
            if let Some(wall) = self.model.wall[i] {
                let x = self.work.la_x[i];
                let spin = self.spin(i, self.work.to_x[i]);
                let c = wall.evaluate([x[0], x[1]], self.la_pos_vel(i, &x), spin, nm.a1);
                self.work.whirl[i] = c.whirl;
                self.work.contact[i] = c;
            }
        }
    }
}

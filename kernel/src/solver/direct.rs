//! Direct block-tridiagonal solve of the Newmark-effective system (MODEL.md §8.4): scalar Thomas
//! for the axial and torsional chains, block Thomas for the lateral 4×4 chain.
//!
//! The bit is the last node of both scalar chains, so the chains are *condensed* onto it
//! (forward elimination of every node above, [`Factor::condense`]): the bit's condensed row
//! `k̂_c x_b = b_c − load(x_b)` is its exact equation with the whole string attached, and the
//! node-local laws solve it exactly, after which back substitution gives the rest of the chain:
//! * bit axial: the unilateral rock spring / applied WOB of §3.2 ([`crate::bit::solve_axial`]),
//!   exact for the piecewise-linear spring;
//! * bit torsion: the implicit stick/slip procedure of §4 ([`crate::bit::solve_torsion`]) with the
//!   bit force of the same step: the stick test compares the *whole string's* holding torque
//!   with T_s, so the stick/slip decision cannot flip between iterations.
//!
//! Axial does not depend on torsion and torsion only on the bit force, so without wellbore
//! contact one pass (axial, then torsion) is the exact solution of the step, at any Δt: the
//! solver stops after it and reports ε = 0. With contact the wall loads are linearised at the
//! current iterate (`dF_n/dr · n nᵀ` on the node's lateral diagonal block, the friction
//! moment's rate on its torsional diagonal) and the pass repeats, bounded by `max_sweeps`,
//! until the increment test of §8.2 passes — a Newton-like iteration with the same fixed point
//! as converged node iteration. Only the rows from the first contact node down are refactored.
//!
//! Without contact the lateral factorisation is computed once per step and reused.

use super::{Factor, V4, block_factor_from, block_solve};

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

            // Axial chain condensed onto the bit; the rock spring / WOB law solves its row.
            let (kc, bc) = self.sys.ax_fact.condense(
                &self.sys.ax_hat.o,
                &self.work.ax_r,
                self.sys.ax_hat.d[b],
                &mut self.work.scratch_c,
            );
            let (u, f) = self.bit_axial_row(kc, bc);
            self.sys
                .ax_fact
                .back_substitute(&mut self.work.scratch_c, u);
            self.work.bit_force = f;
            for i in 0..N {
                delta[0] = delta[0].max(libm::fabs(self.work.scratch_c[i] - self.work.ax_x[i]));
            }
            self.work.ax_x = self.work.scratch_c;

            // Torsional chain: contact friction rates on the diagonals (refactored from the
            // first contact row), then condensed onto the bit for the stick/slip law.
            let w = self.torque_wob();
            let mut contact_used = false;
            let mut first_mod = N;
            self.work.scratch_b = self.work.to_r;
            for i in 0..b {
                if let Some(wall) = self.model.wall[i] {
                    let c = &self.work.contact[i];
                    if c.normal > 0.0 {
                        contact_used = true;
                        let phi0 = self.work.to_x[i];
                        let spin = self.loads.omega
                            + nm.velocity(phi0, self.to.x[i], self.to.v[i], self.to.a[i]);
                        let (t, rate) = wall.friction_torque(c.normal, self.work.whirl[i], spin);
                        let kk = rate * nm.a1;
                        if kk != 0.0 {
                            if first_mod == N {
                                self.work.scratch_a = self.sys.to_hat.d;
                                first_mod = i;
                            }
                            self.work.scratch_a[i] -= kk;
                        }
                        self.work.scratch_b[i] += t - kk * phi0;
                    }
                }
            }
            let fact: &Factor<N> = if first_mod < N {
                let m = &mut self.work.to_fmod;
                m.inv[..first_mod].copy_from_slice(&self.sys.to_fact.inv[..first_mod]);
                m.cp[..first_mod].copy_from_slice(&self.sys.to_fact.cp[..first_mod]);
                m.refactor_from(&self.work.scratch_a, &self.sys.to_hat.o, first_mod);
                &self.work.to_fmod
            } else {
                &self.sys.to_fact
            };
            let (kc, bc) = fact.condense(
                &self.sys.to_hat.o,
                &self.work.scratch_b,
                self.sys.to_hat.d[b],
                &mut self.work.scratch_c,
            );
            let res = self.bit_torsion_row(kc, bc, w);
            let fact: &Factor<N> = if first_mod < N {
                &self.work.to_fmod
            } else {
                &self.sys.to_fact
            };
            fact.back_substitute(&mut self.work.scratch_c, res.phi);
            self.work.bit_torque = res.torque;
            self.work.bit_stuck = res.stuck;
            for i in 0..N {
                delta[1] = delta[1].max(libm::fabs(self.work.scratch_c[i] - self.work.to_x[i]));
            }
            self.work.to_x = self.work.scratch_c;

            // Lateral chain.
            if self.lateral_live {
                contact_used |= self.solve_lateral_direct(&mut delta);
            }

            if !contact_used {
                // No wall load was linearised in this pass and none is active at its result:
                // the pass solved the step exactly.
                eps = 0.0;
                break;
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
    /// Returns whether any node was in contact before or after the solve (the pass was then
    /// not exact).
    fn solve_lateral_direct(&mut self, delta: &mut [f64; 2]) -> bool {
        let nm = self.nm;
        let b = N - 1;
        // The stored factorisation holds this step's constant matrix above `la_fact_from` (the
        // first row it was factored with contact tangents); only rows from the first row that
        // differs are refactored.
        let base_valid = self.work.factored_step == self.steps();
        let first_contact = self.work.contact[..b]
            .iter()
            .position(|c| c.normal > 0.0)
            .unwrap_or(N);
        let any_contact = first_contact < N;
        let first = if base_valid {
            first_contact.min(self.work.la_fact_from)
        } else {
            0
        };
        if any_contact {
            self.work.la_dmod[first..].copy_from_slice(&self.sys.la_hat.d[first..]);
            self.work.la_rhs = self.work.la_r;
            for i in first_contact..b {
                let c = self.work.contact[i];
                if c.normal > 0.0 {
                    let n4 = V4::new(c.n[0], c.n[1], 0.0, 0.0);
                    self.work.la_dmod[i] += n4 * n4.transpose() * c.tangent;
                    self.work.la_rhs[i] += V4::new(c.force[0], c.force[1], 0.0, 0.0)
                        + n4 * (c.tangent * n4.dot(&self.work.la_x[i]));
                }
            }
            block_factor_from(
                &self.work.la_dmod,
                &self.sys.la_hat.o,
                &mut self.work.la_sinv,
                &mut self.work.la_w,
                first,
            );
            self.work.la_fact_from = first_contact;
            block_solve(
                &self.sys.la_hat.o,
                &self.work.la_sinv,
                &self.work.la_w,
                &self.work.la_rhs,
                &mut self.work.la_tmp,
            );
        } else {
            // `first` is `la_fact_from` here (no contact row), or 0 for a new step's matrix.
            if first < N {
                block_factor_from(
                    &self.sys.la_hat.d,
                    &self.sys.la_hat.o,
                    &mut self.work.la_sinv,
                    &mut self.work.la_w,
                    first,
                );
            }
            self.work.la_fact_from = N;
            block_solve(
                &self.sys.la_hat.o,
                &self.work.la_sinv,
                &self.work.la_w,
                &self.work.la_r,
                &mut self.work.la_tmp,
            );
        }
        self.work.factored_step = self.steps();
        for i in 0..N {
            let dx = self.work.la_tmp[i] - self.work.la_x[i];
            delta[0] = delta[0].max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
            delta[1] = delta[1].max(libm::fabs(dx[2])).max(libm::fabs(dx[3]));
        }
        self.work.la_x = self.work.la_tmp;
        // Contact at the new iterate.
        let mut contact_after = false;
        for i in 0..b {
            if let Some(wall) = self.model.wall[i] {
                let x = self.work.la_x[i];
                let spin = self.spin(i, self.work.to_x[i]);
                let c = wall.evaluate([x[0], x[1]], self.la_pos_vel(i, &x), spin, nm.a1);
                contact_after |= c.normal > 0.0;
                self.work.whirl[i] = c.whirl;
                self.work.contact[i] = c;
            }
        }
        any_contact || contact_after
    }
}

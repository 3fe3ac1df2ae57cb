//! Direct block-tridiagonal solve of the Newmark-effective system (MODEL.md §8.4): scalar Thomas
//! for the axial and torsional chains, block Thomas for the lateral 4×4 chain, and a coupled
//! 5×5 block Thomas (torsion + lateral) below the first node in wellbore contact.
//!
//! The bit is the last node of both scalar chains, so the chains are *condensed* onto it
//! (forward elimination of every node above, [`crate::solver::Factor::condense`]): the bit's condensed row
//! `k̂_c x_b = b_c − load(x_b)` is its exact equation with the whole string attached, and the
//! node-local laws solve it exactly, after which back substitution gives the rest of the chain:
//! * bit axial: the unilateral rock spring / applied WOB of §3.2 ([`crate::loads::bit::solve_axial`]),
//!   exact for the piecewise-linear spring;
//! * bit torsion: the implicit stick/slip procedure of §4 ([`crate::loads::bit::solve_torsion`]) with the
//!   bit force of the same step: the stick test compares the *whole string's* holding torque
//!   with T_s, so the stick/slip decision cannot flip between iterations.
//!
//! Axial does not depend on torsion and torsion only on the bit force, so without wellbore
//! contact one pass (axial, then torsion, then lateral) is the exact solution of the step, at
//! any Δt: the solver stops after it and reports ε = 0.
//!
//! **Wall contact (MODEL.md §6, eqs. 6–8).** The wall friction couples a contact node's spin
//! and its lateral motion through the contact point's sliding speed
//! `v_rel = R_s θ̇x + t·(v̇, ẇ)`, and inside the regularisation band |v_rel| < v_ε (a node
//! rolling on the wall, backward whirl) that coupling is a very stiff viscous law
//! (μ_w F_n / v_ε). Solving torsion and lateral one after the other (block Gauss–Seidel between
//! the chains) cannot converge there: the friction flips sign from pass to pass. So from the
//! first contact row down the two chains are solved as **one** 5×5 block chain
//! `[φ, v, w, θy, θz]`, with the contact loads linearised at the current iterate (Newton):
//!
//! `K̂ − J = K̂ + k_n h hᵀ + μ_w s k_n e hᵀ + c_b e eᵀ`, with `h = (0, n)`, `e = (R_s, t)`,
//! `k_n = dF_n/dr` (incl. the dashpot's Newmark term), `s = sgn_ε(v_rel)` and
//! `c_b = μ_w F_n sgn_ε′(v_rel) a1` (zero outside the band), and right-hand side
//! `R̂ + f(x₀) − J x₀` with `f = (T_f, −F_n n + F_t t)`. The curvature term F_n/r of the
//! normal direction and the position part of the whirl speed are left out of J (the iteration
//! converges to the same fixed point, somewhat more slowly). Rows above the first contact keep
//! the separate factorisations (the chains are not coupled there); the bit's coupled row is
//! condensed onto its torsion for the stick/slip law.
//!
//! Two safeguards keep the Newton iteration from cycling on the non-smooth parts of the law
//! (found on the rolling-contact regime of an eccentric BHA, where it otherwise failed to
//! converge on 58–69 % of the steps, even with 30 iterations):
//! * a node whose friction was saturated on opposite sides at the last two iterates is
//!   linearised with the band law `s = v_rel / v_ε` (exact inside the band, where the
//!   solution of such a node lies) instead of the saturated law, whose zero slope throws the
//!   iterate to the other side again;
//! * a node that enters contact during the iteration is linearised, for the rest of the step,
//!   with the secant `F_n / (r − δ)` through the wall instead of the tangent: the dashpot makes
//!   F_n jump at r = δ when the node arrives moving (c_c ṙ > 0), and the tangent model of such a
//!   law pulls the node back out, free, in again, … The secant model never pulls, and converges
//!   to the node resting on the wall with the force equilibrium needs.
//!
//! The pass repeats, bounded by
//! `max_sweeps`, until the increment test of §8.2 passes — the same fixed point as converged
//! node iteration.
//!
//! **Axial wall friction** (the resolved sliding law, `contact.friction_law = "sliding"`,
//! [`crate::loads::contact`]): its axial part `F_a(u̇, v_c)` is smooth (C¹), so the axial chain
//! takes its Newton tangent on the diagonal, `K̂_ii − a1 ∂F_a/∂u̇`, right-hand side
//! `R̂_i + F_a − a1 ∂F_a/∂u̇ u_i`, refactored from the first contact row down (O(N) per
//! iteration) and still condensed onto the bit; the circumferential part enters the coupled
//! chain through the same `T_f`, `∂T_f/∂θ̇` as the paper's law (`s = v_c/S`, `s′ = ∂g_c/∂v_c`).
//! The cross term `∂F_a/∂v_c` between the axial and the coupled chain is left to the outer
//! iteration (block Gauss–Seidel: the axial pass uses the circumferential speed of the last
//! iterate, the coupled pass the axial speed of this one); measured to converge as well as the
//! coupled 6×6 alternative would need (`tests/robustness`, the deviated heavy-contact test).
//! The paper's law has no axial friction: the axial pass is then the constant factorisation,
//! bit for bit as before.
//!
//! Without contact the lateral factorisation is computed once per step and reused.

use crate::solver::{M4, M5, V4, V5, block_factor_from, block_factor_rows, block_solve, inverse5};
use crate::twin::Twin;

/// `[a, b₀, b₁, b₂, b₃]`.
#[inline]
fn v5(a: f64, b: &V4) -> V5 {
    V5::new(a, b[0], b[1], b[2], b[3])
}

/// The lateral part of a coupled vector.
#[inline]
fn lat(x: &V5) -> V4 {
    V4::new(x[1], x[2], x[3], x[4])
}

/// `blockdiag(a, B)`.
#[inline]
fn m5(a: f64, b: &M4) -> M5 {
    let mut m = M5::zeros();
    m[(0, 0)] = a;
    m.fixed_view_mut::<4, 4>(1, 1).copy_from(b);
    m
}

/// Relative rounding of the iterate (64 ulp): increments below it times the state's magnitude
/// are not resolved (surveyed holes only, `solve_direct`).
const ROUNDING: f64 = 64.0 * f64::EPSILON;

/// `Work::contact_change`: the node's wall friction was saturated on opposite
/// sides at the last two iterates (it crossed its whole band).
const FRICTION_FLIP: u8 = 1 << 0;
/// `Work::contact_change`: the node was free at the previous iterate and is in
/// contact at the last one.
const ENTERED: u8 = 1 << 1;

impl<const N: usize> Twin<N> {
    /// Run bounded direct iterations from the predictor. Returns (iterations, final ε).
    pub(in crate::twin) fn solve_direct(&mut self) -> (u32, f64) {
        let b = N - 1;
        if self.lateral_live {
            // Linearise the wall loads at the predictor.
            self.update_contacts(false);
        }
        let mut eps = f64::INFINITY;
        let mut k = 0u32;
        while k < self.max_sweeps {
            k += 1;
            let mut delta = [0.0f64; 2];

            // Axial chain condensed onto the bit; the rock spring / WOB law solves its row.
            // With axial wall friction (the sliding law) its contact rows carry the friction's
            // Newton tangent (module head), refactored from the first such row down.
            let first_drag = if self.lateral_live {
                self.work.contact[..b]
                    .iter()
                    .position(|c| c.axial_rate != 0.0)
            } else {
                None
            };
            let (kc, bc) = match first_drag {
                None => self.sys.ax_fact.condense(
                    &self.sys.ax_hat.o,
                    &self.work.ax_r,
                    self.sys.ax_hat.d[b],
                    &mut self.work.scratch_c,
                ),
                Some(first) => {
                    self.linearise_axial_friction(first);
                    self.work.ax_fric.condense(
                        &self.sys.ax_hat.o,
                        &self.work.scratch_a,
                        self.sys.ax_hat.d[b],
                        &mut self.work.scratch_c,
                    )
                }
            };
            let (u, f) = self.bit_axial_row(kc, bc);
            match first_drag {
                None => self
                    .sys
                    .ax_fact
                    .back_substitute(&mut self.work.scratch_c, u),
                Some(_) => self
                    .work
                    .ax_fric
                    .back_substitute(&mut self.work.scratch_c, u),
            }
            self.work.bit_force = f;
            for i in 0..N {
                delta[0] = delta[0].max(libm::fabs(self.work.scratch_c[i] - self.work.ax_x[i]));
            }
            self.work.ax_x = self.work.scratch_c;

            let w = self.torque_wob();
            let first_contact = if self.lateral_live {
                self.work.contact[..b].iter().position(|c| c.normal > 0.0)
            } else {
                None
            };
            let contact_used = match first_contact {
                Some(first) => {
                    self.solve_coupled(first, w, &mut delta);
                    true
                }
                None => {
                    // Torsional chain condensed onto the bit for the stick/slip law.
                    let (kc, bc) = self.sys.to_fact.condense(
                        &self.sys.to_hat.o,
                        &self.work.to_r,
                        self.sys.to_hat.d[b],
                        &mut self.work.scratch_c,
                    );
                    let res = self.bit_torsion_row(kc, bc, w);
                    self.sys
                        .to_fact
                        .back_substitute(&mut self.work.scratch_c, res.phi);
                    self.work.bit_torque = res.torque;
                    self.work.bit_stuck = res.stuck;
                    for i in 0..N {
                        delta[1] =
                            delta[1].max(libm::fabs(self.work.scratch_c[i] - self.work.to_x[i]));
                    }
                    self.work.to_x = self.work.scratch_c;
                    self.lateral_live && self.solve_lateral_direct(&mut delta)
                }
            };

            if !contact_used {
                // No wall load was linearised in this pass and none is active at its result:
                // the pass solved the step exactly.
                eps = 0.0;
                break;
            }
            let (s_tr, s_rot) = self.increment_scales();
            if self.model.placement.is_some() {
                // In a surveyed hole the string rests on the wall, where a standing string's
                // step increment is zero: a change at the rounding of the state itself is no
                // change (else every step at rest reads as unconverged).
                let (x_tr, x_rot) = self.state_scales();
                if delta[0] <= ROUNDING * x_tr {
                    delta[0] = 0.0;
                }
                if delta[1] <= ROUNDING * x_rot {
                    delta[1] = 0.0;
                }
            }
            eps = (delta[0] / s_tr).max(delta[1] / s_rot);
            if !eps.is_finite() || eps <= self.tolerance {
                break;
            }
        }
        (k, eps)
    }

    /// The axial chain with the axial wall friction linearised at the current iterate (rows
    /// from `first` down): diagonal `K̂_ii − a1 ∂F_a/∂u̇` into `scratch_d`, right-hand side
    /// `R̂_i + F_a − a1 ∂F_a/∂u̇ u_i` into `scratch_a`, and the factorisation into `ax_fric`
    /// (the constant one above `first`).
    fn linearise_axial_friction(&mut self, first: usize) {
        let a1 = self.nm.a1;
        for i in 0..N {
            let c = &self.work.contact[i];
            let k = c.axial_rate * a1;
            self.work.scratch_d[i] = self.sys.ax_hat.d[i] - k;
            self.work.scratch_a[i] = self.work.ax_r[i] + c.axial - k * self.work.ax_x[i];
        }
        self.work.ax_fric = self.sys.ax_fact;
        self.work
            .ax_fric
            .refactor_from(&self.work.scratch_d, &self.sys.ax_hat.o, first);
    }

    /// Evaluate the wall contact of every node at the current iterate (`la_x`, `to_x`), and with
    /// `track_flips` note the nodes whose friction jumped across its band since the last
    /// evaluation. Returns whether any node is in contact.
    fn update_contacts(&mut self, track_flips: bool) -> bool {
        let nm = self.nm;
        let mut any = false;
        for i in 0..N - 1 {
            if let Some(wall) = self.model.wall[i] {
                let x = self.work.la_x[i];
                let spin = self.spin(i, self.work.to_x[i]);
                let ua = self.axial_speed(i, self.work.ax_x[i]);
                let c = wall.evaluate([x[0], x[1]], self.la_pos_vel(i, &x), spin, ua, nm.a1);
                any |= c.normal > 0.0;
                let old = self.work.contact[i];
                let mut change = 0u8;
                if track_flips && c.normal > 0.0 {
                    // Sticky for the rest of the step: a node that entered keeps the secant.
                    if old.normal <= 0.0 || self.work.contact_change[i] & ENTERED != 0 {
                        change |= ENTERED;
                    }
                    if old.normal > 0.0
                        && old.torque_rate == 0.0
                        && c.torque_rate == 0.0
                        && old.torque * c.torque < 0.0
                    {
                        change |= FRICTION_FLIP;
                    }
                }
                self.work.contact_change[i] = change;
                self.work.contact[i] = c;
            }
        }
        any
    }

    /// One direct solve of the lateral chain without contact loads (no node is in contact at
    /// the current iterate). Returns whether a node is in contact at the result (the pass was
    /// then not exact).
    fn solve_lateral_direct(&mut self, delta: &mut [f64; 2]) -> bool {
        // The stored factorisation holds this step's constant matrix above `la_fact_from`;
        // only the rows below it are refactored (all of them for a new step's matrix).
        let first = if self.work.factored_step == self.steps() {
            self.work.la_fact_from
        } else {
            0
        };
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
        self.work.factored_step = self.steps();
        block_solve(
            &self.sys.la_hat.o,
            &self.work.la_sinv,
            &self.work.la_w,
            &self.work.la_r,
            &mut self.work.la_tmp,
        );
        for i in 0..N {
            let dx = self.work.la_tmp[i] - self.work.la_x[i];
            delta[0] = delta[0].max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
            delta[1] = delta[1].max(libm::fabs(dx[2])).max(libm::fabs(dx[3]));
        }
        self.work.la_x = self.work.la_tmp;
        self.update_contacts(true)
    }

    /// One Newton pass of the torsional and lateral chains together, coupled (5×5 blocks) from
    /// row `first` (the first node in contact) down, with the wall loads linearised at the
    /// current iterate (module head). Updates `to_x`, `la_x`, the bit torque and stick state and
    /// the contact state at the result.
    fn solve_coupled(&mut self, first: usize, w: f64, delta: &mut [f64; 2]) {
        let nm = self.nm;
        let b = N - 1;
        let first = first.min(b);

        // Rows above `first`: this step's constant lateral factorisation (the torsional one is
        // constant for the run).
        let valid_to = if self.work.factored_step == self.steps() {
            self.work.la_fact_from
        } else {
            0
        };
        if valid_to < first {
            block_factor_rows(
                &self.sys.la_hat.d,
                &self.sys.la_hat.o,
                &mut self.work.la_sinv,
                &mut self.work.la_w,
                valid_to,
                first,
            );
        }
        self.work.la_fact_from = valid_to.max(first);
        self.work.factored_step = self.steps();

        // Forward elimination above `first`: torsion g (Factor convention: divided by the
        // pivot) into scratch_c, lateral z into la_tmp.
        let (to_o, la_o) = (&self.sys.to_hat.o, &self.sys.la_hat.o);
        for i in 0..first {
            self.work.scratch_c[i] = if i == 0 {
                self.work.to_r[0] * self.sys.to_fact.inv[0]
            } else {
                (self.work.to_r[i] - to_o[i] * self.work.scratch_c[i - 1]) * self.sys.to_fact.inv[i]
            };
            self.work.la_tmp[i] = if i == 0 {
                self.work.la_r[0]
            } else {
                self.work.la_r[i] - self.work.la_w[i] * self.work.la_tmp[i - 1]
            };
        }

        // Coupled rows: factor and forward-eliminate together; z into (scratch_c, la_tmp).
        let mut s_bit = M5::zeros();
        let mut z_bit = V5::zeros();
        let mut z_prev = V5::zeros();
        for i in first..N {
            let mut d = m5(self.sys.to_hat.d[i], &self.sys.la_hat.d[i]);
            let mut r = v5(self.work.to_r[i], &self.work.la_r[i]);
            if i < b
                && let Some(wall) = self.model.wall[i]
            {
                let c = self.work.contact[i];
                if c.normal > 0.0 {
                    let rs = wall.radius;
                    let h = V5::new(0.0, c.n[0], c.n[1], 0.0, 0.0);
                    let e = V5::new(rs, -c.n[1], c.n[0], 0.0, 0.0);
                    // μ_w s from F_t = T_f / R_s = −μ_w F_n s; c_b from dT_f/dω = −μ_w F_n R_s² s′.
                    let change = self.work.contact_change[i];
                    // Normal stiffness: the tangent dF_n/dr, or on entry into contact the secant
                    // F_n / (r − δ) through the wall (module head).
                    let k_n = if change & ENTERED != 0 && c.penetration > 0.0 {
                        c.normal / c.penetration
                    } else {
                        c.tangent
                    };
                    let (mu_s, c_b, f_t) = if change & FRICTION_FLIP != 0 {
                        // Saturated on the other side than at the last iterate: the solution
                        // is in the band (a rolling contact) or close to it, where Newton on
                        // the saturated law jumps from side to side. Linearise with the band
                        // law s = v_rel / v_ε instead (exact inside the band).
                        let v_rel = rs * self.spin(i, self.work.to_x[i]) + c.whirl;
                        let mu_s = wall.friction * v_rel / wall.reg_speed;
                        let c_b = wall.friction * c.normal * nm.a1 / wall.reg_speed;
                        (mu_s, c_b, -mu_s * c.normal)
                    } else {
                        (
                            -c.torque / (rs * c.normal),
                            -c.torque_rate * nm.a1 / (rs * rs),
                            c.torque / rs,
                        )
                    };
                    let a = h * h.transpose() * k_n
                        + e * h.transpose() * (mu_s * k_n)
                        + e * e.transpose() * c_b;
                    let x0 = v5(self.work.to_x[i], &self.work.la_x[i]);
                    d += a;
                    // f(x₀) = (T_f, −F_n n + F_t t) with the (possibly band-law) F_t.
                    let f0 = V5::new(
                        f_t * rs,
                        -c.normal * c.n[0] - f_t * c.n[1],
                        -c.normal * c.n[1] + f_t * c.n[0],
                        0.0,
                        0.0,
                    );
                    r += f0 + a * x0;
                }
            }
            let (s, z) = if i == 0 {
                (d, r)
            } else if i == first {
                // The row above is uncoupled: its Schur complement is block-diagonal.
                // (`la_w[first]` is not part of the factored rows above: computed here.)
                let mut s = d;
                s[(0, 0)] -= to_o[i] * self.sys.to_fact.cp[i - 1];
                let wl = la_o[i].transpose() * self.work.la_sinv[i - 1];
                let mut sl = s.fixed_view_mut::<4, 4>(1, 1);
                sl -= wl * la_o[i];
                let z = r - v5(
                    to_o[i] * self.work.scratch_c[i - 1],
                    &(wl * self.work.la_tmp[i - 1]),
                );
                (s, z)
            } else {
                let o = m5(to_o[i], &la_o[i]);
                let wi = o.transpose() * self.work.co_sinv[i - 1];
                (d - wi * o, r - wi * z_prev)
            };
            if i < b {
                self.work.co_sinv[i] = inverse5(&s).unwrap_or_else(M5::zeros);
                self.work.scratch_c[i] = z[0];
                self.work.la_tmp[i] = lat(&z);
                z_prev = z;
            } else {
                s_bit = s;
                z_bit = z;
            }
        }

        // The bit's coupled row condensed onto its torsion: eliminate its lateral DOFs, solve
        // the stick/slip law on the scalar row, then recover them.
        let s_ll: M4 = s_bit.fixed_view::<4, 4>(1, 1).into_owned();
        let s_ll_inv = s_ll.try_inverse().unwrap_or_else(M4::zeros);
        let s_tl = V4::new(s_bit[(0, 1)], s_bit[(0, 2)], s_bit[(0, 3)], s_bit[(0, 4)]);
        let s_lt = V4::new(s_bit[(1, 0)], s_bit[(2, 0)], s_bit[(3, 0)], s_bit[(4, 0)]);
        let z_l = lat(&z_bit);
        let kc = s_bit[(0, 0)] - s_tl.dot(&(s_ll_inv * s_lt));
        let bc = z_bit[0] - s_tl.dot(&(s_ll_inv * z_l));
        let res = self.bit_torsion_row(kc, bc, w);
        self.work.bit_torque = res.torque;
        self.work.bit_stuck = res.stuck;
        let x_bit_l = s_ll_inv * (z_l - s_lt * res.phi);

        // Back substitution, into (scratch_c, la_tmp).
        self.work.scratch_c[b] = res.phi;
        self.work.la_tmp[b] = x_bit_l;
        let mut x_next = v5(res.phi, &x_bit_l);
        for i in (first..b).rev() {
            let o = m5(to_o[i + 1], &la_o[i + 1]);
            let z = v5(self.work.scratch_c[i], &self.work.la_tmp[i]);
            let x = self.work.co_sinv[i] * (z - o * x_next);
            self.work.scratch_c[i] = x[0];
            self.work.la_tmp[i] = lat(&x);
            x_next = x;
        }
        for i in (0..first).rev() {
            self.work.scratch_c[i] -= self.sys.to_fact.cp[i] * self.work.scratch_c[i + 1];
            let g = self.work.la_tmp[i] - la_o[i + 1] * self.work.la_tmp[i + 1];
            self.work.la_tmp[i] = self.work.la_sinv[i] * g;
        }

        for i in 0..N {
            delta[1] = delta[1].max(libm::fabs(self.work.scratch_c[i] - self.work.to_x[i]));
            let dx = self.work.la_tmp[i] - self.work.la_x[i];
            delta[0] = delta[0].max(libm::fabs(dx[0])).max(libm::fabs(dx[1]));
            delta[1] = delta[1].max(libm::fabs(dx[2])).max(libm::fabs(dx[3]));
        }
        self.work.to_x = self.work.scratch_c;
        self.work.la_x = self.work.la_tmp;
        self.update_contacts(true);
    }
}

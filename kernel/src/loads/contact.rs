//! Hertz–Coulomb wellbore contact at a node (MODEL.md §6, paper eqs. 6–8), with the paper's
//! circumferential friction or friction resolved along the sliding velocity (deviated wells).
//!
//! With radial offset r = √(v² + w²), normal n = (v, w)/r, tangent t = (−w, v)/r and radial
//! clearance δ = R_hole − R_contact:
//!
//! * (6) `F_n = K_h (r − δ)^{3/2} + c_c ṙ` while r > δ (never negative), or `K_c (r − δ)` for the
//!   linear law;
//! * (7) `F_t = −μ_w F_n sgn_ε(v_rel)`, (8) `T_f = −μ_w F_n R_s sgn_ε(v_rel)`, with the contact
//!   point's sliding speed `v_rel = R_s θ̇x + (v ẇ − w v̇)/r` and `sgn_ε(s) = s / max(|s|, v_ε)`;
//! * force on the node `(f_y, f_z) = −F_n n + F_t t`, moment about x `T_f`.
//!
//! **Resolved sliding friction** (`contact.friction_law = "sliding"`; MODEL.md has no section:
//! Johancsik, Friesen & Dawson, SPE 11380, 1984 — the friction of a contact acts against the
//! contact point's sliding velocity, so the axial drag of a trip and the torque of rotation
//! share one μ_w F_n). With the sliding velocity `v_s = (u̇, v_c)`, `u̇` the node's *absolute*
//! axial speed (stored relative speed + the top's speed: the stretch formulation) and
//! `v_c = R_s θ̇x + (v ẇ − w v̇)/r`:
//!
//! * `F = −μ_w F_n v_s / S`, `S = √(u̇² + v_c² + v_ε²)` — smooth (C¹, no kink at a band edge),
//!   |F| → μ_w F_n once |v_s| ≫ v_ε;
//! * axial force on the node `F_a = −μ_w F_n u̇ / S`, circumferential `F_t = −μ_w F_n v_c / S`,
//!   `T_f = R_s F_t`;
//! * its Jacobian in `(u̇, v_c)` (for the solvers' Newton tangents):
//!   `∂F_a/∂u̇ = −μ_w F_n (v_c² + v_ε²)/S³`, `∂F_t/∂v_c = −μ_w F_n (u̇² + v_ε²)/S³`,
//!   `∂F_a/∂v_c = ∂F_t/∂u̇ = μ_w F_n u̇ v_c / S³`.
//!
//! The node solve linearises F_n in r (tangent `dF_n/dr`, including the Newmark-consistent
//! `c_c a1`) and T_f in the spin (tangent through `sgn_ε′`), so that a node pressed into the wall
//! converges in a few local Newton steps instead of oscillating between sweeps (MODEL.md §8.2).

/// Contact law parameters at one node, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Radial clearance δ, m.
    pub clearance: f64,
    /// Contact radius R_s, m.
    pub radius: f64,
    /// Stiffness: K_h (N/m^1.5) for Hertz, K_c (N/m) for linear.
    pub stiffness: f64,
    /// Hertz (true) or linear (false).
    pub hertz: bool,
    /// Dashpot c_c, N·s/m.
    pub damping: f64,
    /// Friction μ_w.
    pub friction: f64,
    /// Regularisation speed v_ε, m/s.
    pub reg_speed: f64,
    /// The configured μ_w here (the hole section's), which the estimator's wall-friction scale
    /// multiplies into `friction`.
    pub friction_nominal: f64,
    /// Resolved sliding friction (true) or the paper's circumferential law (false).
    pub sliding: bool,
}

/// The contact state evaluated at one lateral position and velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce {
    /// Normal force F_n ≥ 0, N.
    pub normal: f64,
    /// dF_n/dr including the dashpot's Newmark term, N/m.
    pub tangent: f64,
    /// Unit normal (y, z) (zero when there is no contact).
    pub n: [f64; 2],
    /// Lateral force on the node (y, z), N.
    pub force: [f64; 2],
    /// Friction moment about the string axis, N·m.
    pub torque: f64,
    /// d T_f / d θ̇x (≤ 0), N·m·s/rad.
    pub torque_rate: f64,
    /// Penetration r − δ, m (≤ 0 when free).
    pub penetration: f64,
    /// Whirl part of the sliding speed (v ẇ − w v̇)/r, m/s.
    pub whirl: f64,
    /// Axial friction force on the node F_a, N (0 with the paper's law).
    pub axial: f64,
    /// ∂F_a/∂u̇ (≤ 0), N·s/m.
    pub axial_rate: f64,
    /// ∂F_a/∂v_c = ∂F_t/∂u̇, N·s/m.
    pub cross_rate: f64,
}

/// The resolved friction direction `v_s / S` and its derivatives, for sliding velocity
/// `(ua, vc)` and regularisation `eps`: `(g_a, g_c, ∂g_a/∂u̇, ∂g_c/∂v_c, ∂g_a/∂v_c)`.
#[inline]
fn resolved(ua: f64, vc: f64, eps: f64) -> (f64, f64, f64, f64, f64) {
    let s2 = ua * ua + vc * vc + eps * eps;
    let s = libm::sqrt(s2);
    let s3 = s2 * s;
    (
        ua / s,
        vc / s,
        (vc * vc + eps * eps) / s3,
        (ua * ua + eps * eps) / s3,
        -ua * vc / s3,
    )
}

/// `sgn_ε(s) = s / max(|s|, v_ε)` and its derivative.
#[inline]
fn sgn_eps(s: f64, eps: f64) -> (f64, f64) {
    let a = libm::fabs(s);
    if a >= eps {
        (if s >= 0.0 { 1.0 } else { -1.0 }, 0.0)
    } else {
        (s / eps, 1.0 / eps)
    }
}

impl Wall {
    /// The configured law's friction direction at sliding velocity (absolute axial speed
    /// `axial_speed`, circumferential `vc`) and its rates, `(g_a, g_c, ∂g_a/∂u̇, ∂g_c/∂v_c,
    /// ∂g_a/∂v_c)`: the resolved, smooth direction of the sliding law, or the paper's
    /// `sgn_ε(v_c)` with no axial part. The one place the law is chosen.
    #[inline]
    pub fn direction(&self, axial_speed: f64, vc: f64) -> (f64, f64, f64, f64, f64) {
        if self.sliding {
            resolved(axial_speed, vc, self.reg_speed)
        } else {
            let (sg, dsg) = sgn_eps(vc, self.reg_speed);
            (0.0, sg, 0.0, dsg, 0.0)
        }
    }

    /// Evaluate the contact at position (v, w), velocity (v̇, ẇ), absolute spin ω and absolute
    /// axial speed `axial_speed` (used by the sliding law only).
    /// `a1` is the Newmark constant γ/(βΔt) that relates a displacement change to a velocity change.
    pub fn evaluate(
        &self,
        pos: [f64; 2],
        vel: [f64; 2],
        spin: f64,
        axial_speed: f64,
        a1: f64,
    ) -> ContactForce {
        let r = libm::sqrt(pos[0] * pos[0] + pos[1] * pos[1]);
        let pen = r - self.clearance;
        if pen <= 0.0 || r <= 0.0 {
            return ContactForce {
                penetration: pen,
                ..ContactForce::default()
            };
        }
        let n = [pos[0] / r, pos[1] / r];
        let t = [-n[1], n[0]];
        let rdot = n[0] * vel[0] + n[1] * vel[1];
        let (elastic, k_el) = if self.hertz {
            let s = libm::sqrt(pen);
            (self.stiffness * pen * s, 1.5 * self.stiffness * s)
        } else {
            (self.stiffness * pen, self.stiffness)
        };
        // Dashpot only while pressing in: no sticky pull at separation.
        let damp = if rdot > 0.0 { self.damping * rdot } else { 0.0 };
        let normal = (elastic + damp).max(0.0);
        let tangent = k_el + if rdot > 0.0 { self.damping * a1 } else { 0.0 };
        let v_rel = self.radius * spin + (pos[0] * vel[1] - pos[1] * vel[0]) / r;
        let mu_n = self.friction * normal;
        let (ga, sg, dga, dsg, dx) = self.direction(axial_speed, v_rel);
        let (axial, axial_rate, cross_rate) = (-mu_n * ga, -mu_n * dga, -mu_n * dx);
        let ft = -mu_n * sg;
        ContactForce {
            normal,
            tangent,
            n,
            force: [-normal * n[0] + ft * t[0], -normal * n[1] + ft * t[1]],
            torque: ft * self.radius,
            torque_rate: -mu_n * self.radius * self.radius * dsg,
            penetration: pen,
            whirl: v_rel - self.radius * spin,
            axial,
            axial_rate,
            cross_rate,
        }
    }

    /// Friction moment T_f and its rate dT_f/dω at absolute spin `spin` for a given normal force,
    /// whirl speed and absolute axial speed (the torsional side of eq. 8, used inside the
    /// torsional node solve).
    pub fn friction_torque(
        &self,
        normal: f64,
        whirl: f64,
        spin: f64,
        axial_speed: f64,
    ) -> (f64, f64) {
        if normal <= 0.0 {
            return (0.0, 0.0);
        }
        let (_, sg, _, dsg, _) = self.direction(axial_speed, self.radius * spin + whirl);
        let k = -self.friction * normal * self.radius;
        (k * sg, k * self.radius * dsg)
    }

    /// Axial friction force F_a and its rate ∂F_a/∂u̇ at absolute axial speed `axial_speed` for a
    /// given normal force and circumferential sliding speed `vc` (the axial node solve; zero
    /// with the paper's law).
    pub fn friction_axial(&self, normal: f64, vc: f64, axial_speed: f64) -> (f64, f64) {
        if normal <= 0.0 || !self.sliding {
            return (0.0, 0.0);
        }
        let (ga, _, dga, _, _) = resolved(axial_speed, vc, self.reg_speed);
        let k = -self.friction * normal;
        (k * ga, k * dga)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall() -> Wall {
        Wall {
            clearance: 0.0968,
            radius: 0.06985,
            stiffness: 1.3e10,
            hertz: true,
            damping: 0.0,
            friction: 0.25,
            reg_speed: 1e-3,
            friction_nominal: 0.25,
            sliding: false,
        }
    }

    #[test]
    fn hertz_force_at_1mm_and_friction_opposes_sliding() {
        let w = wall();
        // MODEL.md §11 item 10: K_h = 1.3e10 at 1 mm penetration → 411 kN.
        let c = w.evaluate([0.0968 + 1e-3, 0.0], [0.0, 0.0], 10.0, 0.0, 2e4);
        assert!((c.normal - 411.1e3).abs() < 1e3, "{}", c.normal);
        // Pushes the node back toward the axis.
        assert!(c.force[0] < 0.0);
        // Positive spin: the contact point slides in +t = +z here, so friction acts in −z and
        // the friction moment opposes the spin.
        assert!(c.force[1] < 0.0);
        assert!(c.torque < 0.0);
        assert!((c.torque + 0.25 * c.normal * w.radius).abs() < 1e-6 * c.normal);
        // Reversed spin reverses friction.
        let c2 = w.evaluate([0.0968 + 1e-3, 0.0], [0.0, 0.0], -10.0, 0.0, 2e4);
        assert!(c2.force[1] > 0.0 && c2.torque > 0.0);
        // Inside the clearance: nothing.
        let free = w.evaluate([0.05, 0.05], [1.0, 0.0], 10.0, 0.0, 2e4);
        assert_eq!(free.normal, 0.0);
        assert_eq!(free.force, [0.0, 0.0]);
        // Tangent is dF/dr.
        let h = 1e-9;
        let c3 = w.evaluate([0.0968 + 1e-3 + h, 0.0], [0.0, 0.0], 10.0, 0.0, 2e4);
        assert!(((c3.normal - c.normal) / h - c.tangent).abs() / c.tangent < 1e-3);
    }

    /// The resolved law: friction opposes the sliding velocity (axial and circumferential), its
    /// magnitude is μ_w F_n once sliding is fast against v_ε, and the rates are the Jacobian.
    #[test]
    fn sliding_law_opposes_the_sliding_velocity_and_its_rates_are_the_jacobian() {
        let w = Wall {
            sliding: true,
            ..wall()
        };
        let pos = [0.0968 + 1e-3, 0.0];
        for (spin, ua) in [
            (10.0, 0.3),
            (10.0, -0.3),
            (0.0, 0.5),
            (-3.0, -0.1),
            (0.0, 0.0),
        ] {
            let c = w.evaluate(pos, [0.0, 0.0], spin, ua, 2e4);
            let vc = w.radius * spin;
            let ft = c.torque / w.radius;
            // Anti-parallel to (ua, vc).
            assert!(
                (c.axial * vc - ft * ua).abs() <= 1e-9 * c.normal,
                "{spin} {ua}"
            );
            assert!(c.axial * ua + ft * vc <= 0.0);
            let mag = (c.axial * c.axial + ft * ft).sqrt();
            let speed = (ua * ua + vc * vc).sqrt();
            let expect = 0.25 * c.normal * speed / (speed * speed + 1e-6).sqrt();
            assert!((mag - expect).abs() <= 1e-9 * c.normal, "{mag} vs {expect}");
            // Rates by finite differences.
            let h = 1e-7;
            let cu = w.evaluate(pos, [0.0, 0.0], spin, ua + h, 2e4);
            let cs = w.evaluate(pos, [0.0, 0.0], spin + h / w.radius, ua, 2e4);
            let tol = 1e-5 * c.normal / 1e-3;
            assert!(((cu.axial - c.axial) / h - c.axial_rate).abs() <= tol);
            assert!(((cs.axial - c.axial) / h - c.cross_rate).abs() <= tol);
            assert!(((cu.torque - c.torque) / h / w.radius - c.cross_rate).abs() <= tol);
            let dts = (cs.torque - c.torque) / (h / w.radius);
            assert!((dts - c.torque_rate).abs() <= tol * w.radius * w.radius);
            // The node-solve helpers agree with the full evaluation.
            let (t, rate) = w.friction_torque(c.normal, c.whirl, spin, ua);
            assert_eq!((t, rate), (c.torque, c.torque_rate));
            let (fa, arate) = w.friction_axial(c.normal, vc, ua);
            assert_eq!((fa, arate), (c.axial, c.axial_rate));
        }
        // The paper's law has no axial friction.
        let c = wall().evaluate(pos, [0.0, 0.0], 10.0, 0.3, 2e4);
        assert_eq!((c.axial, c.axial_rate, c.cross_rate), (0.0, 0.0, 0.0));
    }
}

//! Hertz–Coulomb wellbore contact at a node (MODEL.md §6, paper eqs. 6–8).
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
    /// Evaluate the contact at position (v, w), velocity (v̇, ẇ) and absolute spin ω.
    /// `a1` is the Newmark constant γ/(βΔt) that relates a displacement change to a velocity change.
    pub fn evaluate(&self, pos: [f64; 2], vel: [f64; 2], spin: f64, a1: f64) -> ContactForce {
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
        let (sg, dsg) = sgn_eps(v_rel, self.reg_speed);
        let ft = -self.friction * normal * sg;
        ContactForce {
            normal,
            tangent,
            n,
            force: [-normal * n[0] + ft * t[0], -normal * n[1] + ft * t[1]],
            torque: ft * self.radius,
            torque_rate: -self.friction * normal * self.radius * self.radius * dsg,
            penetration: pen,
            whirl: v_rel - self.radius * spin,
        }
    }

    /// Friction moment T_f and its rate dT_f/dω at absolute spin `spin` for a given normal force
    /// and whirl speed (the torsional side of eq. 8, used inside the torsional node solve).
    pub fn friction_torque(&self, normal: f64, whirl: f64, spin: f64) -> (f64, f64) {
        if normal <= 0.0 {
            return (0.0, 0.0);
        }
        let (sg, dsg) = sgn_eps(self.radius * spin + whirl, self.reg_speed);
        let k = -self.friction * normal * self.radius;
        (k * sg, k * self.radius * dsg)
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
        }
    }

    #[test]
    fn hertz_force_at_1mm_and_friction_opposes_sliding() {
        let w = wall();
        // MODEL.md §11 item 10: K_h = 1.3e10 at 1 mm penetration → 411 kN.
        let c = w.evaluate([0.0968 + 1e-3, 0.0], [0.0, 0.0], 10.0, 2e4);
        assert!((c.normal - 411.1e3).abs() < 1e3, "{}", c.normal);
        // Pushes the node back toward the axis.
        assert!(c.force[0] < 0.0);
        // Positive spin: the contact point slides in +t = +z here, so friction acts in −z and
        // the friction moment opposes the spin.
        assert!(c.force[1] < 0.0);
        assert!(c.torque < 0.0);
        assert!((c.torque + 0.25 * c.normal * w.radius).abs() < 1e-6 * c.normal);
        // Reversed spin reverses friction.
        let c2 = w.evaluate([0.0968 + 1e-3, 0.0], [0.0, 0.0], -10.0, 2e4);
        assert!(c2.force[1] > 0.0 && c2.torque > 0.0);
        // Inside the clearance: nothing.
        let free = w.evaluate([0.05, 0.05], [1.0, 0.0], 10.0, 2e4);
        assert_eq!(free.normal, 0.0);
        assert_eq!(free.force, [0.0, 0.0]);
        // Tangent is dF/dr.
        let h = 1e-9;
        let c3 = w.evaluate([0.0968 + 1e-3 + h, 0.0], [0.0, 0.0], 10.0, 2e4);
        assert!(((c3.normal - c.normal) / h - c.tangent).abs() / c.tangent < 1e-3);
    }
}

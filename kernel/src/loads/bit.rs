//! Bit–rock interaction: the axial rock spring / applied WOB (MODEL.md §3.2) and the
//! velocity-weakening stick/slip torque law with a true stick phase (MODEL.md §4, paper eq. 5,
//! Navarro-López & Cortés 2007 in the implicit Newmark form).
//!
//! Both are node-local solves of the bit node's equation `k̂ x = b − load(x)`, where `b` already
//! holds the effective right-hand side minus the neighbour couplings. They are pure functions of
//! the local state, used by the node iteration and (through their tangents) by the direct solver.

use crate::newmark::Newmark;

/// The bit law's parameters in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BitLaw {
    /// μ_c.
    pub mu_c: f64,
    /// μ_s.
    pub mu_s: f64,
    /// γ, s/rad.
    pub gamma: f64,
    /// Bit radius R_b, m.
    pub radius: f64,
    /// Zero-velocity band D_v, rad/s.
    pub stick_band: f64,
}

impl BitLaw {
    /// Friction coefficient μ_b(ω) = μ_c + (μ_s − μ_c)·exp(−γ|ω|).
    #[inline]
    pub fn mu(&self, w: f64) -> f64 {
        self.mu_c + (self.mu_s - self.mu_c) * libm::exp(-self.gamma * libm::fabs(w))
    }

    /// d μ_b / d|ω|.
    #[inline]
    pub fn dmu(&self, w: f64) -> f64 {
        -self.gamma * (self.mu_s - self.mu_c) * libm::exp(-self.gamma * libm::fabs(w))
    }

    /// Static torque limit T_s = μ_s W R_b for bit force `w_n` (≥ 0).
    #[inline]
    pub fn static_limit(&self, w_n: f64) -> f64 {
        self.mu_s * w_n.max(0.0) * self.radius
    }

    /// Slip torque W R_b μ_b(ω) sgn(ω).
    #[inline]
    pub fn slip_torque(&self, w_n: f64, omega: f64) -> f64 {
        let t = w_n.max(0.0) * self.radius * self.mu(omega);
        if omega >= 0.0 { t } else { -t }
    }
}

/// History of one scalar DOF at the start of the step (displacement, velocity, acceleration).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct History {
    /// u_t
    pub u: f64,
    /// u̇_t
    pub v: f64,
    /// ü_t
    pub a: f64,
}

/// Result of the torsional bit solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionResult {
    /// Solved bit twist φ_b (relative to the top), rad.
    pub phi: f64,
    /// Bit torque (positive resists forward rotation), N·m.
    pub torque: f64,
    /// The bit is stuck at the end of the step.
    pub stuck: bool,
}

/// Solve the bit's torsional equation `k̂ φ = b − T_bit` with the stick/slip procedure of
/// MODEL.md §4 (implicit form). `omega_top` is the top speed Ω during the step (the bit's
/// absolute speed is Ω + φ̇), `w_n` the bit force used in T_s and the slip torque, `was_stuck`
/// the stick state at the start of the step. Work is bounded: at most 6 Newton iterations.
#[allow(clippy::too_many_arguments)]
pub fn solve_torsion(
    law: &BitLaw,
    nm: &Newmark,
    khat: f64,
    b: f64,
    h: History,
    omega_top: f64,
    w_n: f64,
    was_stuck: bool,
) -> TorsionResult {
    // Stick candidate: the end-of-step twist that makes the absolute bit speed zero.
    let phi_star = nm.displacement_for_velocity(-omega_top, h.u, h.v, h.a);
    let t_req = b - khat * phi_star;
    let t_s = law.static_limit(w_n);
    let omega_t = omega_top + h.v;
    let candidate = was_stuck || libm::fabs(omega_t) < law.stick_band;
    if candidate && libm::fabs(t_req) <= t_s {
        return TorsionResult {
            phi: phi_star,
            torque: t_req,
            stuck: true,
        };
    }
    // Slip, in the direction of the applied torque when breaking loose, else of the motion.
    let dir = if candidate {
        if t_req >= 0.0 { 1.0 } else { -1.0 }
    } else if omega_t >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let wr = w_n.max(0.0) * law.radius;
    let (phi, om) = slip(law, nm, khat, b, h, omega_top, wr, dir);
    if om * dir >= 0.0 {
        return TorsionResult {
            phi,
            torque: dir * wr * law.mu(om),
            stuck: false,
        };
    }
    // The slip solution reverses the bit within the step: it comes to rest. It stays stuck if
    // the torque needed to hold it is within the static limit ...
    if libm::fabs(t_req) <= t_s {
        return TorsionResult {
            phi: phi_star,
            torque: t_req,
            stuck: true,
        };
    }
    // ... otherwise it slips on in the direction the string drives it (one more bounded solve).
    let dir2 = if t_req >= 0.0 { 1.0 } else { -1.0 };
    let (phi2, om2) = slip(law, nm, khat, b, h, omega_top, wr, dir2);
    if om2 * dir2 >= 0.0 {
        return TorsionResult {
            phi: phi2,
            torque: dir2 * wr * law.mu(om2),
            stuck: false,
        };
    }
    // Both directions reverse (only possible at a vanishing friction band): hold the bit at rest
    // with the torque saturated at the static limit.
    TorsionResult {
        phi: (b - dir2 * t_s) / khat,
        torque: dir2 * t_s,
        stuck: true,
    }
}

/// Newton solve of `k̂ φ = b − dir·W R μ(|ω(φ)|)` along one slip direction (≤ 6 iterations).
/// Returns the twist and the bit's absolute speed there.
#[allow(clippy::too_many_arguments)]
fn slip(
    law: &BitLaw,
    nm: &Newmark,
    khat: f64,
    b: f64,
    h: History,
    omega_top: f64,
    wr: f64,
    dir: f64,
) -> (f64, f64) {
    let omega_of = |phi: f64| omega_top + nm.velocity(phi, h.u, h.v, h.a);
    let mut phi = (b - dir * wr * law.mu(omega_top + h.v)) / khat;
    for _ in 0..6 {
        let om = omega_of(phi);
        let f = khat * phi - b + dir * wr * law.mu(om);
        // d/dφ of dir·W R μ(|ω|) = dir·W R μ'(|ω|)·sgn(ω)·a1; on the slip branch sgn(ω) = dir.
        let fp = khat + wr * law.dmu(om) * nm.a1;
        if fp <= 0.0 || !fp.is_finite() {
            break;
        }
        let step = f / fp;
        phi -= step;
        if libm::fabs(step) <= 1e-15 * (1.0 + libm::fabs(phi)) {
            break;
        }
    }
    (phi, omega_of(phi))
}

/// Axial bit model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axial {
    /// Unilateral rock spring `F = ⟨k_r (u − u_r) + c_r u̇ + W_a s(t)⟩₊` (Option B).
    RockSpring {
        /// k_r, N/m.
        stiffness: f64,
        /// c_r, N·s/m.
        damping: f64,
    },
    /// Applied force W(t) (Option A).
    Force,
}

/// Solve the bit's axial equation `k̂ u = b − F_bit(u)`. `rock_u` is the rock-surface position
/// u_r, `harmonic` the W_a sin(nΩt) term, `w_applied` the force W(t) for Option A. Returns the
/// solved displacement and the bit force (≥ 0 for the rock spring; bit bounce gives 0).
#[allow(clippy::too_many_arguments)]
pub fn solve_axial(
    model: Axial,
    nm: &Newmark,
    khat: f64,
    b: f64,
    h: History,
    rock_u: f64,
    harmonic: f64,
    w_applied: f64,
) -> (f64, f64) {
    match model {
        Axial::Force => ((b - w_applied) / khat, w_applied),
        Axial::RockSpring { stiffness, damping } => {
            // F(u) = kt·u + c0, exact for the piecewise-linear spring.
            let kt = stiffness + damping * nm.a1;
            // The dashpot's velocity at u = 0 (Newmark-consistent).
            let c0 = -stiffness * rock_u + damping * nm.velocity(0.0, h.u, h.v, h.a) + harmonic;
            let u = (b - c0) / (khat + kt);
            let f = kt * u + c0;
            if f > 0.0 { (u, f) } else { (b / khat, 0.0) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> BitLaw {
        BitLaw {
            mu_c: 0.02,
            mu_s: 0.08,
            gamma: 0.18,
            radius: 0.1667,
            stick_band: 1e-3,
        }
    }

    #[test]
    fn paper_torques() {
        let l = law();
        let w = 140e3;
        assert!((l.static_limit(w) - 1867.0).abs() < 1.0);
        let t120 = l.slip_torque(w, 12.566);
        assert!((t120 - 613.0).abs() < 2.0, "{t120}");
        assert_eq!(l.slip_torque(0.0, 5.0), 0.0);
    }

    /// A stuck bit stays stuck while the torque the string applies is below T_s, and breaks free
    /// above it (issue test 6, at the level of the local law).
    #[test]
    fn sticks_below_and_breaks_above_static_limit() {
        let l = law();
        let nm = Newmark::new(1e-4, 0.5, 0.25);
        let khat = 1.0e9;
        let w = 140e3;
        let t_s = l.static_limit(w);
        let h = History {
            u: -3.0,
            v: 0.0,
            a: 0.0,
        };
        // b chosen so that T_req = b − k̂ φ* is just below / above T_s (top not rotating).
        let phi_star = h.u;
        for (frac, expect_stuck) in [
            (0.5, true),
            (0.999, true),
            (-0.999, true),
            (1.001, false),
            (-1.5, false),
        ] {
            let b = khat * phi_star + frac * t_s;
            let r = solve_torsion(&l, &nm, khat, b, h, 0.0, w, true);
            assert_eq!(r.stuck, expect_stuck, "frac {frac}");
            if r.stuck {
                assert!((r.torque - frac * t_s).abs() < 1e-6 * t_s);
            } else {
                // slipping in the direction of the applied torque, torque at about T_s
                assert!(r.torque * frac > 0.0);
                assert!(libm::fabs(r.torque) <= t_s * (1.0 + 1e-9));
                let om = nm.velocity(r.phi, h.u, h.v, h.a);
                assert!(om * frac > 0.0);
            }
        }
    }

    /// A bit that the slip solve would reverse within the step may only be held stuck if the
    /// holding torque is within T_s; with zero static friction it never holds any torque.
    #[test]
    fn reversal_never_holds_more_than_static_limit() {
        let nm = Newmark::new(1e-4, 0.5, 0.25);
        let khat = 1.0e9;
        let h = History {
            u: 0.0,
            v: -0.2,
            a: 0.0,
        }; // bit moving slowly backward (top at rest)
        for (mu_s, w) in [(0.0, 140e3), (0.08, 140e3), (0.08, 0.0)] {
            let l = BitLaw {
                mu_s,
                mu_c: mu_s.min(0.02),
                ..law()
            };
            for frac in [-3.0, -0.5, 0.0, 0.5, 3.0] {
                let phi_star = nm.displacement_for_velocity(0.0, h.u, h.v, h.a);
                let b = khat * phi_star + frac * 1867.0;
                let r = solve_torsion(&l, &nm, khat, b, h, 0.0, w, false);
                let t_s = l.static_limit(w);
                if r.stuck {
                    assert!(
                        libm::fabs(r.torque) <= t_s * (1.0 + 1e-12) + 1e-9,
                        "mu_s {mu_s} frac {frac}: {r:?}"
                    );
                } else {
                    assert!(libm::fabs(r.torque) <= t_s + 1e-9);
                }
                // the returned state satisfies the node equation k̂φ = b − T
                assert!(libm::fabs(khat * r.phi - (b - r.torque)) <= 1e-6 * libm::fabs(b).max(1.0));
            }
        }
    }

    #[test]
    fn rock_spring_is_unilateral() {
        let nm = Newmark::new(1e-4, 0.5, 0.25);
        let m = Axial::RockSpring {
            stiffness: 5e8,
            damping: 0.0,
        };
        let h = History::default();
        // bit above the rock: no force
        let (u, f) = solve_axial(m, &nm, 1e9, -1e6, h, 0.0, 0.0, 0.0);
        assert_eq!(f, 0.0);
        assert!((u + 1e-3).abs() < 1e-12);
        // pushed into the rock: force = k_r·u, equilibrium k̂u = b − F
        let (u, f) = solve_axial(m, &nm, 1e9, 1.5e6, h, 0.0, 0.0, 0.0);
        assert!((f - 5e8 * u).abs() < 1e-6);
        assert!((1e9 * u - (1.5e6 - f)).abs() < 1e-6);
    }
}

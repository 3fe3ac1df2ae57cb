//! Newmark-β time integration (MODEL.md §7, paper eqs. 9–13).
//!
//! With constants a0…a7 (Bathe's table) the step solves `K̂ u_{t+Δt} = R̂` with
//! `K̂ = K + a0 M + a1 C` and `R̂ = F + M(a0 u + a2 u̇ + a3 ü) + C(a1 u + a4 u̇ + a5 ü)`, then
//! updates `ü = a0 (u' − u) − a2 u̇ − a3 ü` (11) and `u̇' = u̇ + a6 ü + a7 ü'` (12).
//! Unconditionally stable for γ ≥ ½, β ≥ ¼(½ + γ)² (checked by config validation).

/// The integration constants for one (Δt, γ, β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newmark {
    /// Time step, s.
    pub dt: f64,
    /// γ (paper's α).
    pub gamma: f64,
    /// β.
    pub beta: f64,
    /// 1/(βΔt²)
    pub a0: f64,
    /// γ/(βΔt)
    pub a1: f64,
    /// 1/(βΔt)
    pub a2: f64,
    /// 1/(2β) − 1
    pub a3: f64,
    /// γ/β − 1
    pub a4: f64,
    /// (Δt/2)(γ/β − 2)
    pub a5: f64,
    /// Δt(1 − γ)
    pub a6: f64,
    /// γΔt
    pub a7: f64,
}

impl Newmark {
    /// Constants for time step `dt` and weights `gamma`, `beta` (validated by the caller).
    pub fn new(dt: f64, gamma: f64, beta: f64) -> Self {
        Self {
            dt,
            gamma,
            beta,
            a0: 1.0 / (beta * dt * dt),
            a1: gamma / (beta * dt),
            a2: 1.0 / (beta * dt),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: dt / 2.0 * (gamma / beta - 2.0),
            a6: dt * (1.0 - gamma),
            a7: gamma * dt,
        }
    }

    /// Mass-side history term `a0 u + a2 u̇ + a3 ü`.
    #[inline]
    pub fn mass_term(&self, u: f64, v: f64, a: f64) -> f64 {
        self.a0 * u + self.a2 * v + self.a3 * a
    }

    /// Damping-side history term `a1 u + a4 u̇ + a5 ü`.
    #[inline]
    pub fn damp_term(&self, u: f64, v: f64, a: f64) -> f64 {
        self.a1 * u + self.a4 * v + self.a5 * a
    }

    /// Predictor `u + Δt u̇ + ½Δt² ü`.
    #[inline]
    pub fn predict(&self, u: f64, v: f64, a: f64) -> f64 {
        u + self.dt * v + 0.5 * self.dt * self.dt * a
    }

    /// Newmark-consistent velocity at the end of the step for a trial end displacement `u1`.
    #[inline]
    pub fn velocity(&self, u1: f64, u: f64, v: f64, a: f64) -> f64 {
        self.a1 * (u1 - u) - self.a4 * v - self.a5 * a
    }

    /// End-of-step (displacement, velocity, acceleration) from the solved displacement `u1`
    /// (eqs. 11–12).
    #[inline]
    pub fn update(&self, u1: f64, u: f64, v: f64, a: f64) -> (f64, f64, f64) {
        let a1 = self.a0 * (u1 - u) - self.a2 * v - self.a3 * a;
        let v1 = v + self.a6 * a + self.a7 * a1;
        (u1, v1, a1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Undamped SDOF m ü + k u = 0 with average acceleration: amplitude preserved, discrete
    /// frequency (2/Δt)·atan(ωΔt/2) (MODEL.md §11 item 9).
    #[test]
    fn sdof_amplitude_and_discrete_frequency() {
        let (m, k) = (2.0, 800.0);
        let w = libm::sqrt(k / m); // 20 rad/s
        let dt = 0.02; // ωΔt = 0.4, coarse on purpose so the period error is visible
        let nm = Newmark::new(dt, 0.5, 0.25);
        let khat = k + nm.a0 * m;
        let (mut u, mut v, mut a) = (1.0, 0.0, -k / m);
        let mut crossings = [0.0f64; 64];
        let mut nc = 0;
        let mut max_amp: f64 = 0.0;
        let steps = 20_000;
        for i in 0..steps {
            let r = m * nm.mass_term(u, v, a);
            let u1 = r / khat;
            let (u2, v2, a2) = nm.update(u1, u, v, a);
            if u > 0.0 && u2 <= 0.0 && nc < crossings.len() {
                // linear interpolation of the downward zero crossing
                crossings[nc] = (i as f64 + u / (u - u2)) * dt;
                nc += 1;
            }
            (u, v, a) = (u2, v2, a2);
            // discrete energy is conserved exactly for the trapezoidal rule
            max_amp = max_amp.max(libm::sqrt(u * u + v * v / (w * w)));
        }
        assert!((max_amp - 1.0).abs() < 1e-9, "amplitude drift {max_amp}");
        let period = (crossings[nc - 1] - crossings[0]) / (nc - 1) as f64;
        let w_discrete = 2.0 * core::f64::consts::PI / period;
        let w_expected = 2.0 / dt * libm::atan(w * dt / 2.0);
        assert!(
            (w_discrete - w_expected).abs() / w_expected < 1e-4,
            "{w_discrete} vs {w_expected}"
        );
        // ...and it really differs from the continuous ω at this Δt (the test can fail).
        assert!((w_discrete - w).abs() / w > 5e-3);
    }
}

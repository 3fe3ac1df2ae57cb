//! Newmark-β time integration (MODEL.md §7, paper eqs. 9–13).
//!
//! With constants a0…a7 (Bathe's table) the step solves `K̂ u_{t+Δt} = R̂` with
//! `K̂ = K + a0 M + a1 C` and `R̂ = F + M(a0 u + a2 u̇ + a3 ü) + C(a1 u + a4 u̇ + a5 ü)`, then
//! updates `ü = a0 (u' − u) − a2 u̇ − a3 ü` (11) and `u̇' = u̇ + a6 ü + a7 ü'` (12).
//! Unconditionally stable for γ ≥ ½, β ≥ ¼(½ + γ)² (checked by config validation).
//!
//! The formulas are written once, generic over the DOF value [`Dof`]: an `f64` (axial u,
//! twist φ) or a node's lateral 4-vector `[v, w, θy, θz]` (`crate::solver::V4`), so the lateral
//! group is integrated by the same code as the scalar groups. Every operation is element-wise, in
//! the same order for both, so a lateral component is integrated bit for bit like a scalar.

use core::ops::{Add, Mul, Sub};

/// A DOF value the integrator works on: anything that adds, subtracts and scales by an `f64`
/// element-wise (`f64` and the lateral 4-vector).
pub trait Dof: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> {}

impl<T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f64, Output = T>> Dof for T {}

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
    pub fn mass_term<T: Dof>(&self, u: T, v: T, a: T) -> T {
        u * self.a0 + v * self.a2 + a * self.a3
    }

    /// Damping-side history term `a1 u + a4 u̇ + a5 ü`.
    #[inline]
    pub fn damp_term<T: Dof>(&self, u: T, v: T, a: T) -> T {
        u * self.a1 + v * self.a4 + a * self.a5
    }

    /// Predictor `u + Δt u̇ + ½Δt² ü`.
    #[inline]
    pub fn predict<T: Dof>(&self, u: T, v: T, a: T) -> T {
        u + v * self.dt + a * (0.5 * self.dt * self.dt)
    }

    /// Newmark-consistent velocity at the end of the step for a trial end displacement `u1`.
    #[inline]
    pub fn velocity<T: Dof>(&self, u1: T, u: T, v: T, a: T) -> T {
        (u1 - u) * self.a1 - v * self.a4 - a * self.a5
    }

    /// The end displacement whose Newmark-consistent velocity is `v1` (the inverse of
    /// [`Newmark::velocity`]): `u + (a5 ü + a4 u̇ + v1) / a1`.
    #[inline]
    pub fn displacement_for_velocity(&self, v1: f64, u: f64, v: f64, a: f64) -> f64 {
        u + (a * self.a5 + v * self.a4 + v1) / self.a1
    }

    /// End-of-step (displacement, velocity, acceleration) from the solved displacement `u1`
    /// (eqs. 11–12).
    #[inline]
    pub fn update<T: Dof>(&self, u1: T, u: T, v: T, a: T) -> (T, T, T) {
        let a1 = (u1 - u) * self.a0 - v * self.a2 - a * self.a3;
        let v1 = v + a * self.a6 + a1 * self.a7;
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
    /// The lateral 4-vector is integrated by the same formulas, element by element and in the
    /// same order, as four scalars: bit for bit.
    #[test]
    fn four_vector_integrates_like_four_scalars() {
        type V = nalgebra::SVector<f64, 4>;
        let nm = Newmark::new(1e-3, 0.5, 0.25);
        let (u1, u, v, a) = (
            V::new(1.25e-3, -3.5e-4, 7.0e-2, 0.0),
            V::new(1.0e-3, -2.0e-4, 6.9e-2, -1e-9),
            V::new(0.31, -0.07, 1.9, 4.0),
            V::new(-12.0, 3.3, 250.0, -0.5),
        );
        let (x4, v4, a4) = nm.update(u1, u, v, a);
        let m4 = nm.mass_term(u, v, a);
        let d4 = nm.damp_term(u, v, a);
        let p4 = nm.predict(u, v, a);
        let w4 = nm.velocity(u1, u, v, a);
        for k in 0..4 {
            let (x, vv, aa) = nm.update(u1[k], u[k], v[k], a[k]);
            assert_eq!(
                [x4[k], v4[k], a4[k]].map(f64::to_bits),
                [x, vv, aa].map(f64::to_bits)
            );
            assert_eq!(m4[k].to_bits(), nm.mass_term(u[k], v[k], a[k]).to_bits());
            assert_eq!(d4[k].to_bits(), nm.damp_term(u[k], v[k], a[k]).to_bits());
            assert_eq!(p4[k].to_bits(), nm.predict(u[k], v[k], a[k]).to_bits());
            assert_eq!(
                w4[k].to_bits(),
                nm.velocity(u1[k], u[k], v[k], a[k]).to_bits()
            );
        }
        // The update's velocity is the Newmark-consistent one, and the inverse is exact enough.
        let (_, v1, _) = nm.update(u1[0], u[0], v[0], a[0]);
        assert!((v1 - nm.velocity(u1[0], u[0], v[0], a[0])).abs() < 1e-12);
        let back = nm.displacement_for_velocity(v1, u[0], v[0], a[0]);
        assert!((back - u1[0]).abs() < 1e-15, "{back} vs {}", u1[0]);
    }
}

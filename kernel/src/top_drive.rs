//! The top drive as a machine (issue 15 item 2; replaces the kinematic top of MODEL.md §3.1 when
//! `[top_drive] mode = "machine"`): drive inertia J_TD referred to the quill (motors through the
//! gear, J_motor·g² + J_quill, from the data sheet), a PI speed controller on the set-point with
//! a torque limit and anti-windup, and the optional soft-torque tuning.
//!
//! ```text
//!   J_TD·dω/dt = T_m − T_s,          T_m = sat(K_p·(Ω_set − ω) + K_i·∫(Ω_set − ω) dt, ±T_max)
//!   T_s(ω) ≈ b + k·ω                 (the string's torque at the quill over the step, linearised)
//! ```
//!
//! One backward-Euler step per twin step, implicit in ω (so the controller's own stiffness and
//! damping, K_i and K_p, and the top row's stiffness and damping in `k`, are stable at any Δt):
//!
//! ```text
//!   (J/Δt + K_p + K_i·Δt + k)·ω' = J/Δt·ω + K_p·Ω_set + K_i·(I + Δt·Ω_set) − b,   I' = I + Δt·(Ω_set − ω')
//! ```
//!
//! and if |T_m| > T_max: T_m = ±T_max, `(J/Δt + k)·ω' = J/Δt·ω + T_m − b`, I held (anti-windup:
//! the integral does not wind up while the torque is limited). The twin (`twin/boundary.rs`)
//! supplies `b` and `k` from its top element: T_s is the reaction at the top node (MODEL.md §3.1)
//! at the start of the step, advanced by the twist the speed difference between the quill and
//! the first node puts into the top element over the step, `k = k₀·Δt + β·k₀ + D₀`
//! (element stiffness k₀ = GJ/L, its Rayleigh β part, the top half-element's fluid drag D₀),
//! plus the top half-element's inertia added to J_TD. The first node's own motion over the step
//! is taken from the start of the step (a staggered coupling, lagged one step); the quill speed
//! ω' is then the twin's top speed for the whole step, so the twist formulation (DOFs relative to
//! the top) is unchanged: the top's speed is piecewise constant per step as before, only its
//! source is the drive instead of the measured speed. The rig's measured torque (motor current)
//! is the motor's, T_m = T_s + J_TD·θ̈: the twin reports T_m to compare with it, and the
//! estimator's torque innovation uses it.
//!
//! **Soft torque** (impedance matching): the drive's impedance seen from the string is
//! Z_TD(iω) = K_p + i(J_TD·ω − K_i/ω). With K_p = Z (the top pipe's √(GJ·ρJ)) and
//! K_i = J_TD·ω_s², Z_TD(iω_s) = Z: a torsional wave at ω_s arriving at the top is absorbed
//! (reflection coefficient (Z − Z_TD)/(Z + Z_TD) = 0) instead of reflected, which is how the
//! soft-torque systems damp stick–slip (Kyllingstad & Nessjøen 2009, SPE/IADC 119660
//! "SoftSpeed", not retrieved; Dwars 2015, SPE/IADC-173037-MS "Recent Advances in Soft Torque
//! Rotary Systems"). The measured torque of a top drive includes J_TD·θ̈ and the string torque
//! is T_TD − J_TD·θ̈ (e.g. Schlumberger WO2019/232516, "estimating drillstring torque from
//! top-drive torque, speed and inertia").

use drilltwin_shared::config::{SpeedController, TopDriveConfig};
use drilltwin_shared::units::{knm_to_nm, rpm_to_rad_s};

/// The drive's parameters in SI, with Δt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveParams {
    /// Drive inertia at the quill J_TD, kg·m² (the top half-element's inertia not included).
    pub inertia_kg_m2: f64,
    /// Proportional gain K_p, N·m·s/rad.
    pub kp: f64,
    /// Integral gain K_i, N·m/rad.
    pub ki: f64,
    /// Torque limit T_max, N·m.
    pub max_torque_nm: f64,
    /// Speed limit (the set-point is clamped to [0, this]), rad/s.
    pub max_speed_rad_s: f64,
    /// Δt, s.
    pub dt: f64,
}

impl DriveParams {
    /// From `[top_drive]`, the top pipe's impedance Z = √(GJ·ρJ) (N·m·s/rad, used by soft
    /// torque) and Δt (s).
    pub fn new(cfg: &TopDriveConfig, pipe_impedance: f64, dt: f64) -> Self {
        let j = cfg.inertia_kg_m2();
        let tau = 2.0 * core::f64::consts::PI;
        let (kp, ki) = match cfg.controller {
            SpeedController::Pi => {
                let kp = j * tau * cfg.speed_bandwidth_hz;
                (kp, kp * tau * cfg.integral_corner_hz)
            }
            SpeedController::SoftTorque => {
                let ws = tau * cfg.soft_torque_frequency_hz;
                (
                    cfg.soft_torque_impedance_scale * pipe_impedance,
                    j * ws * ws,
                )
            }
        };
        Self {
            inertia_kg_m2: j,
            kp,
            ki,
            max_torque_nm: knm_to_nm(cfg.rated_torque_knm),
            max_speed_rad_s: rpm_to_rad_s(cfg.max_speed_rpm),
            dt,
        }
    }

    /// The drive's impedance seen from the string at angular frequency `w` (rad/s > 0), as
    /// (real, imaginary) N·m·s/rad: K_p + i(J·ω − K_i/ω).
    pub fn impedance(&self, w: f64) -> (f64, f64) {
        (self.kp, self.inertia_kg_m2 * w - self.ki / w)
    }
}

/// The drive's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drive {
    /// Quill speed ω, rad/s.
    omega: f64,
    /// Integral of the speed error ∫(Ω_set − ω) dt, rad.
    integral: f64,
    /// Motor torque T_m of the last step, N·m.
    torque: f64,
    /// Quill acceleration of the last step (ω' − ω)/Δt, rad/s².
    accel: f64,
    /// The torque was at its limit in the last step.
    limited: bool,
}

impl Drive {
    /// Turning steadily at `omega` (rad/s) with motor torque `torque` (N·m): the integral set so
    /// that the PI delivers it with no speed error (0 if K_i = 0).
    pub fn steady(p: &DriveParams, omega: f64, torque: f64) -> Self {
        let torque = torque.clamp(-p.max_torque_nm, p.max_torque_nm);
        Self {
            omega,
            integral: if p.ki > 0.0 { torque / p.ki } else { 0.0 },
            torque,
            accel: 0.0,
            limited: false,
        }
    }

    /// Quill speed, rad/s.
    pub fn speed_rad_s(&self) -> f64 {
        self.omega
    }

    /// Motor torque of the last step (what the rig measures from the motor current), N·m.
    pub fn torque_nm(&self) -> f64 {
        self.torque
    }

    /// Quill acceleration of the last step, rad/s².
    pub fn accel_rad_s2(&self) -> f64 {
        self.accel
    }

    /// The torque was at its limit in the last step.
    pub fn limited(&self) -> bool {
        self.limited
    }

    /// Hold the quill (the string in the slips, or the drive locked): speed, acceleration and
    /// the controller's integral to 0; the motor torque is then the string's reaction `t_s`
    /// (N·m). Released (the next [`Drive::step`]), the drive starts from rest.
    pub fn hold(&mut self, t_s: f64) {
        *self = Self {
            torque: t_s,
            ..Self::default()
        };
    }

    /// One backward-Euler step towards set-point `set` (rad/s, clamped to [0, max speed]) with
    /// the string's torque at the quill `b + k·ω'` (N·m; `k` ≥ 0, N·m·s/rad) and the extra
    /// inertia `j_extra` (kg·m², the top half-element). Returns the new quill speed. Non-finite
    /// `set`, `b` or `k` leave the drive as it is (the caller validates them; never a NaN state).
    pub fn step(&mut self, p: &DriveParams, set: f64, b: f64, k: f64, j_extra: f64) -> f64 {
        if !(set.is_finite() && b.is_finite() && k.is_finite() && k >= 0.0) {
            return self.omega;
        }
        let set = set.clamp(0.0, p.max_speed_rad_s);
        let dt = p.dt;
        let m = (p.inertia_kg_m2 + j_extra.max(0.0)) / dt;
        let (kp, ki) = (p.kp, p.ki);
        let w = (m * self.omega + kp * set + ki * (self.integral + dt * set) - b)
            / (m + kp + ki * dt + k);
        let integral = self.integral + dt * (set - w);
        let t = kp * (set - w) + ki * integral;
        let (w, integral, t, limited) = if t.abs() <= p.max_torque_nm {
            (w, integral, t, false)
        } else {
            let t = p.max_torque_nm.copysign(t);
            ((m * self.omega + t - b) / (m + k), self.integral, t, true)
        };
        *self = Self {
            omega: w,
            integral,
            torque: t,
            accel: (w - self.omega) / dt,
            limited,
        };
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn params(kp: f64, ki: f64, dt: f64) -> DriveParams {
        DriveParams {
            inertia_kg_m2: 1000.0,
            kp,
            ki,
            max_torque_nm: 60e3,
            max_speed_rad_s: 30.0,
            dt,
        }
    }

    /// The drive's own balance holds every step: T_m − T_s − J·(ω' − ω)/Δt = 0, with T_s the
    /// linearised string load at the new speed.
    #[test]
    fn torque_balance_holds() {
        let p = params(12566.0, 15791.0, 1e-3);
        let mut d = Drive::default();
        for k in 0..5000 {
            let (b, kk) = (3000.0 + 500.0 * libm::sin(k as f64 * 1e-3), 40.0);
            let w0 = d.speed_rad_s();
            let w = d.step(&p, 12.0, b, kk, 0.0);
            let r = d.torque_nm() - (b + kk * w) - p.inertia_kg_m2 * (w - w0) / p.dt;
            assert!(
                r.abs() < 1e-6 * (1.0 + d.torque_nm().abs()),
                "step {k}: {r}"
            );
        }
    }

    /// The torque limit holds, and the integral does not wind up while it is limited: after a
    /// long overload the drive returns to the set-point without a large overshoot.
    #[test]
    fn torque_limit_with_anti_windup() {
        let p = params(12566.0, 15791.0, 1e-3);
        let mut d = Drive::default();
        // An overload the drive cannot carry: 80 kN·m of string torque.
        for _ in 0..20_000 {
            d.step(&p, 12.0, 80e3, 0.0, 0.0);
            assert!(d.torque_nm().abs() <= p.max_torque_nm);
        }
        assert!(d.limited());
        assert!(d.integral.abs() < 1.0, "integral {}", d.integral);
        let mut peak = f64::MIN;
        for _ in 0..20_000 {
            let w = d.step(&p, 12.0, 5e3, 0.0, 0.0);
            peak = peak.max(w);
        }
        assert!((d.speed_rad_s() - 12.0).abs() < 1e-3, "{}", d.speed_rad_s());
        // Rigid-string PI step response overshoot at ζ = K_p/(2√(J·K_i)) = 1.58: a few %.
        assert!(peak < 12.0 * 1.1, "peak {peak}");
    }

    /// Non-finite inputs leave the state as it is.
    #[test]
    fn non_finite_inputs_hold_the_state() {
        let p = params(12566.0, 15791.0, 1e-3);
        let mut d = Drive::steady(&p, 12.0, 3000.0);
        let before = d;
        for (s, b, k) in [
            (f64::NAN, 0.0, 0.0),
            (12.0, f64::INFINITY, 0.0),
            (12.0, 0.0, f64::NAN),
            (12.0, 0.0, -1.0),
        ] {
            assert_eq!(d.step(&p, s, b, k, 0.0), 12.0);
            assert_eq!(d, before);
        }
        // A set-point above the limit is clamped, a negative one to 0.
        let mut d = Drive::default();
        for _ in 0..100_000 {
            d.step(&p, 1e9, 0.0, 0.0, 0.0);
        }
        assert!((d.speed_rad_s() - p.max_speed_rad_s).abs() < 1e-6);
    }

    /// Steady: the PI holds the speed with the given torque, no drift.
    #[test]
    fn steady_state_is_steady() {
        let p = params(12566.0, 15791.0, 1e-3);
        let mut d = Drive::steady(&p, 12.0, 3000.0);
        for _ in 0..1000 {
            d.step(&p, 12.0, 3000.0, 0.0, 0.0);
        }
        assert!((d.speed_rad_s() - 12.0).abs() < 1e-12);
        assert!((d.torque_nm() - 3000.0).abs() < 1e-9);
    }

    /// Soft torque: Z_TD(iω_s) = Z (real, matched) at the tuning frequency.
    #[test]
    fn soft_torque_impedance_at_its_frequency() {
        let cfg = TopDriveConfig {
            controller: SpeedController::SoftTorque,
            soft_torque_frequency_hz: 0.1,
            ..TopDriveConfig::default()
        };
        let z = 330.0;
        let p = DriveParams::new(&cfg, z, 1e-3);
        assert_eq!(p.inertia_kg_m2, 1000.0);
        let (re, im) = p.impedance(2.0 * PI * 0.1);
        assert_eq!(re, z);
        assert!(im.abs() < 1e-9 * z, "{im}");
        // Off the tuning frequency the drive is mass-like above it and spring-like below.
        assert!(p.impedance(2.0 * PI * 1.0).1 > 0.0);
        assert!(p.impedance(2.0 * PI * 0.01).1 < 0.0);
    }
}

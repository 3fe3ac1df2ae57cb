//! The positive-displacement mud motor's law (issue 15 item 3; `[motor]`): no-load speed ∝ flow,
//! torque ∝ differential pressure, leakage ∝ differential pressure (the data sheet's speed line):
//!
//! ```text
//!   ω_rel = 2π·r·(Q − c_l·ΔP),   T = k_T·ΔP
//!   ⇒ T = D_m·(ω_free − ω_rel),  ω_free = 2π·r·Q,  D_m = k_T / (2π·r·c_l)
//! ```
//!
//! (r: revolutions per m³ at no load, k_T: torque per pascal, c_l: leakage per pascal). In the
//! twin (`twin/motor.rs`) this is an internal torque pair between the stator node (above) and
//! the rotor node (below) of the power-section element, whose torsional stiffness is replaced
//! by it: a dashpot D_m on the relative speed (implicit, in the Newmark-effective matrix) and a
//! constant pair ±D_m·ω_free on the right-hand side. With no flow (ω_free = 0) the motor is
//! stopped and the dashpot alone carries the torque (a locked motor creeps at T/D_m). The
//! same data-sheet line as the truth crate's `MudMotor` (another model family: there a split node
//! in a characteristics solver; here an element of the FE chain).

use drilltwin_shared::config::MotorConfig;
use drilltwin_shared::units::{BAR, L_MIN};

/// The motor's parameters in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorParams {
    /// No-load speed per flow 2π·r, rad per m³.
    pub rad_per_m3: f64,
    /// Torque per differential pressure k_T, N·m/Pa.
    pub torque_per_pa: f64,
    /// Slope of the torque–speed line D_m = k_T/(2π·r·c_l), N·m·s/rad.
    pub slope: f64,
    /// Data-sheet maximum differential pressure, Pa.
    pub max_dp_pa: f64,
    /// Height of the power section above the bit, m.
    pub height_above_bit_m: f64,
}

impl MotorParams {
    /// From a validated `[motor]` section.
    pub fn new(cfg: &MotorConfig) -> Self {
        // rev/L → rad/m³; N·m/bar → N·m/Pa; L/min/bar → m³/s/Pa.
        let rad_per_m3 = 2.0 * core::f64::consts::PI * cfg.rev_per_l * 1.0e3;
        let torque_per_pa = cfg.torque_per_pressure_nm_bar / BAR;
        let leak = cfg.leakage_l_min_bar * L_MIN / BAR;
        Self {
            rad_per_m3,
            torque_per_pa,
            slope: torque_per_pa / (rad_per_m3 * leak),
            max_dp_pa: cfg.max_differential_pressure_bar * BAR,
            height_above_bit_m: cfg.height_above_bit_m,
        }
    }

    /// No-load speed at flow `q` (m³/s; non-finite or negative: 0), rad/s.
    pub fn free_speed(&self, q: f64) -> f64 {
        if q.is_finite() && q > 0.0 {
            self.rad_per_m3 * q
        } else {
            0.0
        }
    }

    /// Torque at flow `q` and rotor speed relative to the stator `w_rel` (rad/s), N·m.
    pub fn torque(&self, q: f64, w_rel: f64) -> f64 {
        self.slope * (self.free_speed(q) - w_rel)
    }

    /// Differential pressure for torque `t`, Pa.
    pub fn differential_pressure(&self, t: f64) -> f64 {
        t / self.torque_per_pa
    }

    /// Stall torque at flow `q` (the line at ω_rel = 0), N·m.
    pub fn stall_torque(&self, q: f64) -> f64 {
        self.slope * self.free_speed(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    /// The data sheet's points: 90 rpm at 3000 L/min no load, 20 kN·m at 40 bar, 25 % speed drop
    /// at 40 bar and 3000 L/min; ΔP ∝ T.
    #[test]
    fn data_sheet_line() {
        let m = MotorParams::new(&MotorConfig::default());
        let q = 3000.0 * L_MIN;
        let rpm = |w: f64| w * 30.0 / PI;
        assert!((rpm(m.free_speed(q)) - 90.0).abs() < 1e-9);
        let t40 = 20e3;
        assert!((m.differential_pressure(t40) - 40.0 * BAR).abs() < 1e-6);
        // At 40 bar the speed is ω_free − T/D_m = 75 % of free.
        let w = m.free_speed(q) - t40 / m.slope;
        assert!((w / m.free_speed(q) - 0.75).abs() < 1e-12);
        assert!((m.torque(q, w) - t40).abs() < 1e-9);
        assert!((m.stall_torque(q) - 80e3).abs() < 1e-6);
        assert_eq!(m.free_speed(f64::NAN), 0.0);
        assert_eq!(m.free_speed(-1.0), 0.0);
    }
}

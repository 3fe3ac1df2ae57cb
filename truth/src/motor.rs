//! A positive-displacement mud motor (PDM) as a split node in the torsional line.
//!
//! The power section sits at one node of the BHA: the stator side (above) turns with the string,
//! the rotor side (below: rotor, bearing section, bit) at the string's speed plus the motor's.
//! Data-sheet line (speed ∝ flow, torque ∝ differential pressure, leakage linear in ΔP):
//!
//! ```text
//!   ω_rel = 2π·r·(Q − c_l·ΔP),   T = k_T·ΔP
//!   ⇒ T = D_m·(ω_free − ω_rel),  ω_free = 2π·r·Q,  D_m = k_T / (2π·r·c_l)
//! ```
//!
//! (r: revolutions per m³ at no load, k_T: torque per pascal, c_l: leakage per pascal). The
//! motor is massless (its rotor inertia is in the cells below); with the two characteristics
//! `T + Z_u·ω_a = a` (above) and `T − Z_d·ω_b = b` (below) the node is linear and solved in
//! closed form: `T·(1 + D_m/Z_d + D_m/Z_u) = D_m·(ω_free + b/Z_d + a/Z_u)`.

/// A mud motor's data-sheet parameters and position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudMotor {
    /// Height of the power section above the bit, m.
    pub height_above_bit_m: f64,
    /// No-load revolutions per m³ of flow (data sheet rev/gal × 264.17).
    pub rev_per_m3: f64,
    /// Torque per differential pressure, N·m/Pa.
    pub torque_per_pa: f64,
    /// Leakage per differential pressure, m³/s per Pa.
    pub leakage_m3_s_pa: f64,
}

impl MudMotor {
    /// An illustrative large-bore motor [A]: 30 rev/m³ (0.11 rev/gal: 90 rpm at 3000 l/min),
    /// 20 kN·m at 4 MPa, 25 % speed drop at 4 MPa and 3000 l/min; power section 9 m above the bit.
    pub fn example() -> Self {
        let q = 0.05;
        Self {
            height_above_bit_m: 9.0,
            rev_per_m3: 30.0,
            torque_per_pa: 20.0e3 / 4.0e6,
            leakage_m3_s_pa: 0.25 * q / 4.0e6,
        }
    }

    /// No-load speed at flow `q_m3_s`, rad/s.
    pub fn free_speed(&self, q_m3_s: f64) -> f64 {
        2.0 * std::f64::consts::PI * self.rev_per_m3 * q_m3_s
    }

    /// Slope of the torque–speed line D_m, N·m·s/rad.
    pub fn slope(&self) -> f64 {
        self.torque_per_pa
            / (2.0 * std::f64::consts::PI * self.rev_per_m3 * self.leakage_m3_s_pa.max(1e-30))
    }

    /// Solve the split node: (torque, stator speed, rotor speed).
    pub(crate) fn solve(&self, q_m3_s: f64, a: f64, b: f64, zu: f64, zd: f64) -> (f64, f64, f64) {
        let d = self.slope();
        let t = d * (self.free_speed(q_m3_s) + b / zd + a / zu) / (1.0 + d / zd + d / zu);
        (t, (a - t) / zu, (t - b) / zd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_satisfies_the_motor_line_and_both_characteristics() {
        let m = MudMotor::example();
        let (a, b, zu, zd) = (3000.0, -1200.0, 6604.0, 6604.0);
        let q = 0.05;
        let (t, wa, wb) = m.solve(q, a, b, zu, zd);
        assert!((t + zu * wa - a).abs() < 1e-9);
        assert!((t - zd * wb - b).abs() < 1e-9);
        assert!((t - m.slope() * (m.free_speed(q) - (wb - wa))).abs() < 1e-6);
        // No load (a, b such that T = 0 would need ω_rel = ω_free): free speed 90 rpm at 3000 l/min.
        assert!((m.free_speed(q) * 30.0 / std::f64::consts::PI - 90.0).abs() < 1e-9);
    }
}

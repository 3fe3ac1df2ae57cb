//! The rotary drives' configuration: `[top_drive]`, the top drive as a machine (issue 15 item 2;
//! MODEL.md §3.1 for the kinematic top it replaces), from a top drive's data sheet (rated torque,
//! maximum speed, motor inertia, gear ratio) and its speed controller (a stiff PI or soft
//! torque); `[motor]`, a positive-displacement mud motor in the BHA (issue 15 item 3) from its
//! data sheet (rev/L, torque per differential pressure, the leakage line, max ΔP). The kernel
//! converts them to SI in `drilltwin_kernel::top_drive::DriveParams::new` and
//! `drilltwin_kernel::motor::MotorParams::new`.

use serde::{Deserialize, Serialize};

/// How the top of the string turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TopDriveMode {
    /// The measured surface speed is imposed on the top node (MODEL.md §3.1; right with
    /// ≥ 10 Hz quill-speed data). The default: the paper case.
    #[default]
    Kinematic,
    /// The top node turns with a top drive: inertia J_TD, a speed controller on the speed
    /// set-point (the `SPEED_SETPOINT` channel; without it the measured speed), a torque limit.
    /// The measured speed and torque become outputs to compare with.
    Machine,
}

/// The top drive's speed controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpeedController {
    /// A stiff PI: K_p = J_TD·2π·f_bw, K_i = K_p·2π·f_i.
    #[default]
    Pi,
    /// Soft torque (impedance matching): K_p = Z of the top pipe (√(GJ·ρJ) of the first
    /// section), K_i = J_TD·(2π·f_s)², so that the drive's impedance K_p + i(J_TD·ω − K_i/ω)
    /// equals Z at the tuning frequency f_s.
    SoftTorque,
}

/// `[top_drive]`: the top drive (used in `mode = "machine"`).
///
/// Defaults [A]: an illustrative AC top drive, two motors of 4.5 kg·m² each through a 10.5 : 1
/// gear with 7.75 kg·m² at the quill (J_TD = 9·10.5² + 7.75 = 1000 kg·m²), 60 kN·m rated torque,
/// 250 rpm, a 2 Hz speed loop with a 0.2 Hz integral corner (the truth crate's `TopDrive::stiff`),
/// soft torque tuned to 0.1 Hz (the paper string's first torsional mode is 0.104 Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TopDriveConfig {
    /// Kinematic (the default) or machine.
    pub mode: TopDriveMode,
    /// Speed controller.
    pub controller: SpeedController,
    /// Rated (limit) torque of the drive at the quill, kN·m.
    pub rated_torque_knm: f64,
    /// Maximum quill speed, rpm (the set-point is clamped to it).
    pub max_speed_rpm: f64,
    /// Inertia of all drive motors' rotors at the motor shaft, kg·m².
    pub motor_inertia_kg_m2: f64,
    /// Gear ratio, motor rpm per quill rpm.
    pub gear_ratio: f64,
    /// Inertia on the quill side of the gear (bull gear, quill, saver sub), kg·m².
    pub quill_inertia_kg_m2: f64,
    /// PI speed-loop bandwidth f_bw, Hz (K_p = J_TD·2π·f_bw).
    pub speed_bandwidth_hz: f64,
    /// PI integral corner f_i, Hz (K_i = K_p·2π·f_i).
    pub integral_corner_hz: f64,
    /// Soft-torque tuning frequency f_s, Hz (K_i = J_TD·(2π·f_s)²).
    pub soft_torque_frequency_hz: f64,
    /// Soft torque: K_p as a multiple of the top pipe's impedance Z (1 = matched).
    pub soft_torque_impedance_scale: f64,
}

impl Default for TopDriveConfig {
    fn default() -> Self {
        Self {
            mode: TopDriveMode::Kinematic,
            controller: SpeedController::Pi,
            rated_torque_knm: 60.0,
            max_speed_rpm: 250.0,
            motor_inertia_kg_m2: 9.0,
            gear_ratio: 10.5,
            quill_inertia_kg_m2: 7.75,
            speed_bandwidth_hz: 2.0,
            integral_corner_hz: 0.2,
            soft_torque_frequency_hz: 0.1,
            soft_torque_impedance_scale: 1.0,
        }
    }
}

impl TopDriveConfig {
    /// The drive's inertia referred to the quill, J_TD = J_motor·g² + J_quill, kg·m².
    pub fn inertia_kg_m2(&self) -> f64 {
        self.motor_inertia_kg_m2 * self.gear_ratio * self.gear_ratio + self.quill_inertia_kg_m2
    }
}

/// `[motor]`: a positive-displacement mud motor (PDM) in the BHA, off by default. Its power
/// section splits the string at `height_above_bit_m`: the stator turns with the string above,
/// the rotor (with the bearing section and the bit below it) at the string's speed plus the
/// motor's. Data-sheet line: no-load speed ∝ flow (`rev_per_l`), torque ∝ differential pressure
/// (`torque_per_pressure_nm_bar`), speed lost to leakage ∝ differential pressure
/// (`leakage_l_min_bar`): `ω_rel = 2π·r·(Q − c_l·ΔP)`, `T = k_T·ΔP`.
///
/// Defaults [A]: the truth crate's `MudMotor::example` — 0.03 rev/L (90 rpm at 3000 L/min),
/// 500 N·m/bar (20 kN·m at 40 bar), 18.75 L/min/bar of leakage (25 % speed drop at 40 bar and
/// 3000 L/min), 40 bar maximum differential pressure, power section 9 m above the bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotorConfig {
    /// A motor is run.
    pub enabled: bool,
    /// Height of the power section (the stator/rotor split) above the bit, m.
    pub height_above_bit_m: f64,
    /// No-load revolutions per litre of flow, rev/L.
    pub rev_per_l: f64,
    /// Torque per differential pressure, N·m/bar.
    pub torque_per_pressure_nm_bar: f64,
    /// Leakage flow per differential pressure, L/min per bar (> 0: the slope of the speed line).
    pub leakage_l_min_bar: f64,
    /// Maximum differential pressure of the data sheet, bar (above it: flagged, stall region).
    pub max_differential_pressure_bar: f64,
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            height_above_bit_m: 9.0,
            rev_per_l: 0.03,
            torque_per_pressure_nm_bar: 500.0,
            leakage_l_min_bar: 18.75,
            max_differential_pressure_bar: 40.0,
        }
    }
}

//! The rotary drive's configuration: `[top_drive]`, the top drive as a machine (issue 15 item 2;
//! MODEL.md §3.1 for the kinematic top it replaces), from a top drive's data sheet (rated torque,
//! maximum speed, motor inertia, gear ratio) and its speed controller (a stiff PI or soft
//! torque). The kernel converts it to SI in `drilltwin_kernel::top_drive::DriveParams::new`.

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

//! One output row per sample of a run: the `timeseries.csv` columns, in oilfield display units.
//!
//! This is the edge where the kernel's SI [`Estimate`] becomes rpm / kN / kN·m, converted once
//! through `drilltwin_shared::units`.

use drilltwin_shared::Estimate;
use drilltwin_shared::units::{n_to_kn, nm_to_knm, rad_s_to_rpm};
use serde::{Deserialize, Serialize};

/// One row of `timeseries.csv`. Field names are the CSV column names (a public contract: add
/// columns at the end, never rename).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Row {
    /// Time, s.
    pub t_s: f64,
    /// Top-drive speed, rpm.
    pub surface_rpm: f64,
    /// Speed at the top of the HWDP, rpm.
    pub hwdp_top_rpm: f64,
    /// Speed at the top of the BHA (first drill collar), rpm.
    pub bha_top_rpm: f64,
    /// Bit speed, rpm.
    pub bit_rpm: f64,
    /// Computed surface (wellhead) torque, kN·m.
    pub surface_torque_knm: f64,
    /// Bit–rock torque, kN·m.
    pub bit_torque_knm: f64,
    /// Bit axial force (WOB at the bit), kN.
    pub wob_kn: f64,
    /// Computed hook load, kN.
    pub hookload_kn: f64,
    /// Bit axial velocity (positive down), m/s.
    pub bit_axial_velocity_m_s: f64,
    /// Bit angular acceleration, rad/s².
    pub bit_angular_accel_rad_s2: f64,
    /// Largest wellbore contact force, kN.
    pub max_contact_force_kn: f64,
    /// Bit stuck (1) or slipping (0).
    pub stuck: u8,
    /// Solver sweeps used.
    pub sweeps: u32,
    /// Final sweep increment (relative).
    pub residual: f64,
    /// Health bits (`drilltwin_shared::Health`).
    pub flags: u32,
    /// Measured depth of the largest contact, m.
    pub max_contact_depth_m: f64,
    /// Bit twist relative to the wellhead, rad.
    pub bit_twist_rad: f64,
    /// Stick–slip severity over the sliding window.
    pub severity: f64,
    /// Surface-torque innovation (measured − twin) used this step, kN·m (docs/estimation.md).
    pub torque_innovation_knm: f64,
    /// Estimate quality: torque innovation RMS over the innovation window, kN·m.
    pub torque_innovation_rms_knm: f64,
    /// Hook-load innovation (measured − twin), low-passed, kN.
    pub hookload_innovation_kn: f64,
    /// Observer top-speed correction (twin top − measured surface speed), rpm.
    pub speed_correction_rpm: f64,
    /// Adapted friction scale on μ_c and μ_s (ratio).
    pub friction_scale_ratio: f64,
    /// Adapted WOB offset, kN.
    pub wob_offset_kn: f64,
    /// Estimator state bits (`drilltwin_shared::EstimatorFlags`).
    pub estimator_flags: u8,
}

impl Row {
    /// Convert a kernel estimate (SI) to a display row.
    pub fn from_estimate(e: &Estimate) -> Self {
        Self {
            t_s: e.time_s,
            surface_rpm: rad_s_to_rpm(e.surface_speed_rad_s),
            hwdp_top_rpm: rad_s_to_rpm(e.hwdp_top_speed_rad_s),
            bha_top_rpm: rad_s_to_rpm(e.bha_top_speed_rad_s),
            bit_rpm: rad_s_to_rpm(e.bit_speed_rad_s),
            surface_torque_knm: nm_to_knm(e.surface_torque_nm),
            bit_torque_knm: nm_to_knm(e.bit_torque_nm),
            wob_kn: n_to_kn(e.bit_force_n),
            hookload_kn: n_to_kn(e.hook_load_n),
            bit_axial_velocity_m_s: e.bit_axial_velocity_m_s,
            bit_angular_accel_rad_s2: e.bit_angular_accel_rad_s2,
            max_contact_force_kn: n_to_kn(e.max_contact_force_n),
            stuck: e.stuck,
            sweeps: e.sweeps,
            residual: e.residual,
            flags: e.health.0,
            max_contact_depth_m: e.max_contact_depth_m,
            bit_twist_rad: e.bit_twist_rad,
            severity: e.severity,
            torque_innovation_knm: nm_to_knm(e.torque_innovation_nm),
            torque_innovation_rms_knm: nm_to_knm(e.torque_innovation_rms_nm),
            hookload_innovation_kn: n_to_kn(e.hook_load_innovation_n),
            speed_correction_rpm: rad_s_to_rpm(e.speed_correction_rad_s),
            friction_scale_ratio: e.friction_scale,
            wob_offset_kn: n_to_kn(e.wob_offset_n),
            estimator_flags: e.estimator,
        }
    }
}

//! What the kernel consumes and produces each fixed step: [`SurfaceInput`] (the surface state at
//! the step's end time) and [`Estimate`] (the twin's output, SI), with its [`Health`] and
//! [`EstimatorFlags`] bits and the one list of its fields ([`Estimate::FIELD_NAMES`],
//! [`Estimate::fields`]).

use serde::{Deserialize, Serialize};

// The derive macro and the trait it expands to (one name, two namespaces), from `super`.
#[cfg(feature = "iceoryx2")]
use super::ZeroCopySend;

use super::Channels;

/// What the kernel consumes each fixed step: the surface state at the step's end time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.SurfaceInput.v2")
)]
#[repr(C)]
pub struct SurfaceInput {
    /// Rig time of this input, s.
    pub time_s: f64,
    /// Top-drive speed (commanded or measured), rad/s.
    pub surface_speed_rad_s: f64,
    /// WOB set-point W0, N.
    pub wob_setpoint_n: f64,
    /// Measured surface torque, N·m (used by the estimator when its channel is valid).
    pub surface_torque_nm: f64,
    /// Measured hook load, N (used by the estimator when its channel is valid).
    pub hook_load_n: f64,
    /// Bit depth (measured), m ([`Channels::DEPTH`]).
    pub bit_depth_m: f64,
    /// Hole depth (measured), m ([`Channels::HOLE_DEPTH`]).
    pub hole_depth_m: f64,
    /// Block position, m ([`Channels::BLOCK_POSITION`]).
    pub block_position_m: f64,
    /// Flow in, m³/s ([`Channels::FLOW`]).
    pub flow_in_m3_s: f64,
    /// Surface speed set-point, rad/s ([`Channels::SPEED_SETPOINT`]).
    pub speed_setpoint_rad_s: f64,
    /// Standpipe pressure, Pa ([`Channels::STANDPIPE_PRESSURE`]).
    pub standpipe_pressure_pa: f64,
    /// Which channels are valid ([`Channels`] bits).
    pub valid: Channels,
    /// Impact tool running (1) or not (0).
    pub tool_on: u8,
    /// Explicit padding (keeps the layout free of implicit padding bytes).
    pub _pad: [u8; 3],
}

impl SurfaceInput {
    /// An input with speed, WOB set-point and tool state valid; torque and hook load 0 with their
    /// bits clear, the rig-state channels (depths, block, flow, speed set-point, standpipe
    /// pressure) NaN with their bits clear.
    pub fn new(time_s: f64, surface_speed_rad_s: f64, wob_setpoint_n: f64, tool_on: bool) -> Self {
        Self {
            time_s,
            surface_speed_rad_s,
            wob_setpoint_n,
            surface_torque_nm: 0.0,
            hook_load_n: 0.0,
            bit_depth_m: f64::NAN,
            hole_depth_m: f64::NAN,
            block_position_m: f64::NAN,
            flow_in_m3_s: f64::NAN,
            speed_setpoint_rad_s: f64::NAN,
            standpipe_pressure_pa: f64::NAN,
            valid: Channels(Channels::SPEED | Channels::WOB | Channels::TOOL),
            tool_on: tool_on as u8,
            _pad: [0; 3],
        }
    }
}

/// Health bits on an [`Estimate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[repr(transparent)]
pub struct Health(pub u32);

impl Health {
    /// At least one input field was present but not plausible (non-finite, out of range) and was
    /// rejected; the last good value was held.
    pub const INPUT_REJECTED: u32 = 1 << 0;
    /// The solver hit its sweep bound before the tolerance; the last iterate was accepted.
    pub const NOT_CONVERGED: u32 = 1 << 1;
    /// The state became non-finite; the twin was reset to its defined recovery state.
    pub const STATE_RECOVERED: u32 = 1 << 2;
    /// Input time was non-finite or went backwards (the last good time is held). A finite time
    /// that stays behind the held one for 64 consecutive steps (`TIME_REANCHOR_STEPS` in the
    /// kernel) becomes the new time base and is accepted again.
    pub const HELD_TIME: u32 = 1 << 3;
    /// Surface speed not used this step (invalid or rejected); last good value held.
    pub const HELD_SPEED: u32 = 1 << 4;
    /// WOB set-point not used this step; last good value held.
    pub const HELD_WOB: u32 = 1 << 5;
    /// Surface torque not used; last good value held.
    pub const HELD_TORQUE: u32 = 1 << 6;
    /// Hook load not used; last good value held.
    pub const HELD_HOOK_LOAD: u32 = 1 << 7;
    /// Tool state not used; last good value held.
    pub const HELD_TOOL: u32 = 1 << 8;
    /// The bit is off bottom (bit force zero).
    pub const BIT_OFF_BOTTOM: u32 = 1 << 9;
    /// At least one node is in contact with the wellbore.
    pub const CONTACT: u32 = 1 << 10;
    /// The stick–slip severity window is not full yet (after the start or a state recovery):
    /// `severity` covers less than `sim.severity_window_s` and is not comparable with a full
    /// window's (a start-up transient reads as a large severity). A state, not a fault.
    pub const SEVERITY_WINDOW_FILLING: u32 = 1 << 11;
    /// The estimator is out of reach and its injection is backed off (weight below 1/2): the
    /// estimate is (nearly) the open-loop twin's. The reason is on the estimator flags
    /// ([`EstimatorFlags::OUT_OF_REACH`], [`EstimatorFlags::reach_reason`]). A state, not a fault.
    pub const ESTIMATOR_OPEN_LOOP: u32 = 1 << 12;
    /// Contradicting channels: the bit depth is deeper than the hole depth by more than
    /// `rig.bit_below_hole_tolerance_m`. The bit depth is held (last good value). Issue 14.
    pub const BIT_BELOW_HOLE: u32 = 1 << 13;
    /// Contradicting channels: the hook load is below the block weight (`rig.block_weight_kn`)
    /// by more than `rig.hook_below_block_tolerance_kn` while the string rotates (the hook
    /// always carries the block; in slips the string cannot rotate). The hook load is held (and
    /// `HELD_HOOK_LOAD` set, so the estimator does not use it).
    pub const HOOK_BELOW_BLOCK: u32 = 1 << 14;
    /// Negative flow in beyond the flow meter's zero noise (`FLOW_ZERO_TOLERANCE_M3_S` in the
    /// kernel): held, with `INPUT_REJECTED`.
    pub const NEGATIVE_FLOW: u32 = 1 << 15;
    /// The bit depth jumped by more than `rig.max_depth_jump_m` (a stand) within one step:
    /// held. A new depth that persists for `rig.depth_jump_reanchor_s` is taken as the new base
    /// (a re-zeroed depth tracker), as a persistent time jump is.
    pub const DEPTH_JUMP: u32 = 1 << 16;
    /// A rig-state channel (bit depth, hole depth, block position or flow in) that had a value
    /// was not taken this step (missing, implausible or contradicting): its last good value is
    /// held. One bit for the four: the `Health` bits are shared out (13–18 are the operating
    /// states', 19–20 top drive / motor, 21–22 rig-data checks, 23 bit law).
    pub const HELD_RIG: u32 = 1 << 17;
    /// The string length the rig gave at the end of a slips period (the sum of bit depth, block
    /// position and `rig.stick_up_offset_m`) is one the twin cannot re-mesh to: shorter than its
    /// BHA with a metre per pipe element, longer than `rig.max_string_length_ratio` × the configured
    /// length, or one the configuration does not validate with. The twin keeps its string;
    /// set on every step until a slips period ends with a length it takes (kernel
    /// `twin/remesh.rs`, issue 14 item 3).
    pub const STRING_LENGTH_REFUSED: u32 = 1 << 18;

    /// The contradiction bits: channels that contradict each other (or a channel that
    /// contradicts itself from one step to the next). Not in [`Self::INPUT_MASK`]: each value
    /// alone is plausible.
    pub const CONTRADICTION_MASK: u32 =
        Self::BIT_BELOW_HOLE | Self::HOOK_BELOW_BLOCK | Self::NEGATIVE_FLOW | Self::DEPTH_JUMP;

    /// A drive's input channel is missing this step: the top drive as a machine
    /// (`[top_drive] mode = "machine"`) without the speed set-point (the measured surface speed
    /// is the controller's set-point), or a mud motor (`[motor]`) without a flow value yet (the
    /// motor is taken as stopped, no flow).
    pub const DRIVE_INPUT_MISSING: u32 = 1 << 19;
    /// A drive at its limit this step: the top drive's motor torque at the rated torque, or the
    /// mud motor's differential pressure above its data sheet's maximum (stall region).
    pub const DRIVE_AT_LIMIT: u32 = 1 << 20;

    /// Every bit that reports on the input rather than on the physics: a rejected value, and
    /// each held channel (time, speed, WOB, torque, hook load, tool, the rig-state channels).
    /// The contradictions ([`Self::CONTRADICTION_MASK`]) are reported apart.
    pub const INPUT_MASK: u32 = Self::INPUT_REJECTED
        | Self::HELD_TIME
        | Self::HELD_SPEED
        | Self::HELD_WOB
        | Self::HELD_TORQUE
        | Self::HELD_HOOK_LOAD
        | Self::HELD_TOOL
        | Self::HELD_RIG;

    /// Is `bit` set?
    pub const fn has(self, bit: u32) -> bool {
        self.0 & bit != 0
    }

    /// Every bit's short name, in bit order: the `flags` text column of the estimate CSVs,
    /// the live line and the session summary name the bits from here; docs/flags.md is
    /// generated from this list and the bits' doc comments above (the host's `output::flags`
    /// tests fail when a bit is defined without a name here, or the docs drift).
    pub const NAMES: [(u32, &'static str); 21] = [
        (Self::INPUT_REJECTED, "input-rejected"),
        (Self::NOT_CONVERGED, "not-converged"),
        (Self::STATE_RECOVERED, "state-recovered"),
        (Self::HELD_TIME, "held-time"),
        (Self::HELD_SPEED, "held-speed"),
        (Self::HELD_WOB, "held-wob"),
        (Self::HELD_TORQUE, "held-torque"),
        (Self::HELD_HOOK_LOAD, "held-hook-load"),
        (Self::HELD_TOOL, "held-tool"),
        (Self::BIT_OFF_BOTTOM, "bit-off-bottom"),
        (Self::CONTACT, "contact"),
        (Self::SEVERITY_WINDOW_FILLING, "severity-window-filling"),
        (Self::ESTIMATOR_OPEN_LOOP, "estimator-open-loop"),
        (Self::BIT_BELOW_HOLE, "bit-below-hole"),
        (Self::HOOK_BELOW_BLOCK, "hook-below-block"),
        (Self::NEGATIVE_FLOW, "negative-flow"),
        (Self::DEPTH_JUMP, "depth-jump"),
        (Self::HELD_RIG, "held-rig"),
        (Self::STRING_LENGTH_REFUSED, "string-length-refused"),
        (Self::DRIVE_INPUT_MISSING, "drive-input-missing"),
        (Self::DRIVE_AT_LIMIT, "drive-at-limit"),
    ];

    /// The short name of one bit ([`Self::NAMES`]); `"unnamed"` for a bit without one.
    pub const fn name(bit: u32) -> &'static str {
        let mut i = 0;
        while i < Self::NAMES.len() {
            if Self::NAMES[i].0 == bit {
                return Self::NAMES[i].1;
            }
            i += 1;
        }
        "unnamed"
    }

    /// The names of the bits set, in bit order (an unnamed set bit is left out; the number
    /// stays in the `health_bits` column).
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .iter()
            .filter(move |(bit, _)| self.0 & bit != 0)
            .map(|(_, name)| *name)
    }
}

/// The twin's estimate after one step (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.Estimate.v4")
)]
#[repr(C)]
pub struct Estimate {
    /// Twin time at the end of the step, s.
    pub time_s: f64,
    /// Time stamp of the input this step consumed, s.
    pub input_time_s: f64,
    /// Measured top-drive speed accepted this step (the held value if the sample's was
    /// rejected), rad/s. The twin's top node turns at this plus `speed_correction_rad_s`.
    pub surface_speed_rad_s: f64,
    /// Speed at the top of the HWDP, rad/s.
    pub hwdp_top_speed_rad_s: f64,
    /// Speed at the top of the BHA (first collar), rad/s.
    pub bha_top_speed_rad_s: f64,
    /// Bit speed, rad/s.
    pub bit_speed_rad_s: f64,
    /// Bit angular acceleration, rad/s².
    pub bit_angular_accel_rad_s2: f64,
    /// Bit twist relative to the wellhead (θ_bit − θ_top), rad.
    pub bit_twist_rad: f64,
    /// Bit–rock torque (positive resists rotation), N·m.
    pub bit_torque_nm: f64,
    /// Bit axial force (weight on bit at the bit), N.
    pub bit_force_n: f64,
    /// Bit axial velocity (positive down), m/s.
    pub bit_axial_velocity_m_s: f64,
    /// Computed surface torque (top-drive reaction), N·m.
    pub surface_torque_nm: f64,
    /// Computed hook load (top axial reaction), N.
    pub hook_load_n: f64,
    /// Largest wellbore contact normal force along the string, N.
    pub max_contact_force_n: f64,
    /// Measured depth of that contact, m (0 when no contact).
    pub max_contact_depth_m: f64,
    /// Stick–slip severity over the sliding window: (max − min) / (2·mean) of bit speed.
    pub severity: f64,
    /// Final sweep increment relative to the step increment (MODEL.md §8.2).
    pub residual: f64,
    /// Surface-torque innovation e = T_measured − T_twin used this step, N·m (0 when the torque
    /// channel was not used). docs/estimation.md.
    pub torque_innovation_nm: f64,
    /// Estimate quality: RMS of the torque innovation over `estimator.innovation_window_s`, N·m.
    pub torque_innovation_rms_nm: f64,
    /// Hook-load innovation H_measured − H_twin, low-passed over the innovation window, N.
    pub hook_load_innovation_n: f64,
    /// Top-speed correction δ of the observer (twin top speed − measured surface speed), rad/s.
    pub speed_correction_rad_s: f64,
    /// The bit law's torque at the operating point over the configured law's (1 = as
    /// configured): the single adapted scale on μ_c and μ_s (or on both torque parts of the
    /// depth-of-cut law) with `estimator.identify_bit_law = false`, the ratio the identified
    /// parameters give otherwise (docs/estimation.md "Identification").
    pub friction_scale: f64,
    /// Adapted WOB offset added to the WOB set-point, N.
    pub wob_offset_n: f64,
    /// The twin's top (quill) speed this step, rad/s: with a kinematic top the measured speed
    /// plus `speed_correction_rad_s`; with the top drive as a machine the drive's speed (plus
    /// the same correction) — to compare with the measured `surface_speed_rad_s`.
    pub top_drive_speed_rad_s: f64,
    /// The twin's top-drive motor torque, N·m: with the top drive as a machine
    /// T_string + J_TD·θ̈ (what a rig measures from motor current, to compare with the measured
    /// torque); with a kinematic top `surface_torque_nm` (no drive inertia is modelled).
    pub top_drive_torque_nm: f64,
    /// Mud motor (`[motor]`): rotor speed relative to the stator, rad/s (0 without a motor).
    /// The bit turns at the string's speed above the motor plus this.
    pub motor_speed_rad_s: f64,
    /// Mud motor: its torque on the rotor, N·m (0 without a motor).
    pub motor_torque_nm: f64,
    /// Mud motor: its differential pressure ΔP = T / k_T, Pa (0 without a motor): the standpipe
    /// pressure rises by this over the off-bottom pressure.
    pub motor_differential_pressure_pa: f64,
    /// The paper law's Coulomb friction μ_c in use (identified online by the estimator,
    /// docs/estimation.md "Identification"; 0 with the depth-of-cut law).
    pub bit_coulomb_friction: f64,
    /// The paper law's static friction μ_s in use (identified from break-away peaks; 0 with the
    /// depth-of-cut law).
    pub bit_static_friction: f64,
    /// The depth-of-cut law's specific energy of the cutting torque ε_T in use, Pa (identified
    /// from the mean torque; 0 with the paper law).
    pub bit_torque_energy_pa: f64,
    /// The depth-of-cut law's wear-flat friction μγ in use (identified from the mean torque; 0
    /// with the paper law).
    pub bit_contact_friction: f64,
    /// The wellbore contact friction μ_w in use (the estimator's wall-friction scale × the
    /// configured `contact.friction`).
    pub wall_friction: f64,
    /// Break-away peak innovation (measured − twin surface-torque peak, less the mean
    /// innovation) that drives the μ_s identification, N·m (0 while μ_s is not observable).
    pub breakout_innovation_nm: f64,
    /// Health bits ([`Health`]).
    pub health: Health,
    /// Sweeps (node iteration) or iterations (direct) used this step.
    pub sweeps: u32,
    /// Bit stuck (1) or slipping (0).
    pub stuck: u8,
    /// Estimator state bits ([`EstimatorFlags`]).
    pub estimator: u8,
    /// Operating state code ([`super::OperatingState`]; 0 = unknown).
    pub operating_state: u8,
    /// Pumps code ([`super::Pumps`]: 0 unknown, 1 off, 2 on).
    pub pumps: u8,
    /// Explicit padding.
    pub _pad: [u8; 4],
}

/// Number of `f64` fields of [`Estimate`].
pub const ESTIMATE_F64_FIELDS: usize = 34;
/// Number of integer fields of [`Estimate`]: `health`, `sweeps`, `stuck`, `estimator`,
/// `operating_state`, `pumps`.
pub const ESTIMATE_INT_FIELDS: usize = 6;
/// Number of fields of [`Estimate`] (the padding is not a field).
pub const ESTIMATE_FIELDS: usize = ESTIMATE_F64_FIELDS + ESTIMATE_INT_FIELDS;

impl Estimate {
    /// The name of every field, in declaration order: the [`Estimate::f64_fields`] first, then
    /// the [`Estimate::int_fields`]. Index `i` names `fields()[i]`. With [`Estimate::fields`]
    /// this is the one list that comparisons (`drilltwin replay`) and display tables (the
    /// host's CSV columns) iterate, so a new field cannot be missed; the host tests that the
    /// names and the values match the struct's own (serde) field names.
    pub const FIELD_NAMES: [&'static str; ESTIMATE_FIELDS] = [
        "time_s",
        "input_time_s",
        "surface_speed_rad_s",
        "hwdp_top_speed_rad_s",
        "bha_top_speed_rad_s",
        "bit_speed_rad_s",
        "bit_angular_accel_rad_s2",
        "bit_twist_rad",
        "bit_torque_nm",
        "bit_force_n",
        "bit_axial_velocity_m_s",
        "surface_torque_nm",
        "hook_load_n",
        "max_contact_force_n",
        "max_contact_depth_m",
        "severity",
        "residual",
        "torque_innovation_nm",
        "torque_innovation_rms_nm",
        "hook_load_innovation_n",
        "speed_correction_rad_s",
        "friction_scale",
        "wob_offset_n",
        "top_drive_speed_rad_s",
        "top_drive_torque_nm",
        "motor_speed_rad_s",
        "motor_torque_nm",
        "motor_differential_pressure_pa",
        "bit_coulomb_friction",
        "bit_static_friction",
        "bit_torque_energy_pa",
        "bit_contact_friction",
        "wall_friction",
        "breakout_innovation_nm",
        "health",
        "sweeps",
        "stuck",
        "estimator",
        "operating_state",
        "pumps",
    ];

    /// Every `f64` field, in declaration order: the one list that finiteness checks (the
    /// kernel's recovery, the fuzz targets, the tests) iterate, so a new field cannot be missed.
    pub fn f64_fields(&self) -> [f64; ESTIMATE_F64_FIELDS] {
        [
            self.time_s,
            self.input_time_s,
            self.surface_speed_rad_s,
            self.hwdp_top_speed_rad_s,
            self.bha_top_speed_rad_s,
            self.bit_speed_rad_s,
            self.bit_angular_accel_rad_s2,
            self.bit_twist_rad,
            self.bit_torque_nm,
            self.bit_force_n,
            self.bit_axial_velocity_m_s,
            self.surface_torque_nm,
            self.hook_load_n,
            self.max_contact_force_n,
            self.max_contact_depth_m,
            self.severity,
            self.residual,
            self.torque_innovation_nm,
            self.torque_innovation_rms_nm,
            self.hook_load_innovation_n,
            self.speed_correction_rad_s,
            self.friction_scale,
            self.wob_offset_n,
            self.top_drive_speed_rad_s,
            self.top_drive_torque_nm,
            self.motor_speed_rad_s,
            self.motor_torque_nm,
            self.motor_differential_pressure_pa,
            self.bit_coulomb_friction,
            self.bit_static_friction,
            self.bit_torque_energy_pa,
            self.bit_contact_friction,
            self.wall_friction,
            self.breakout_innovation_nm,
        ]
    }

    /// Every integer field, in declaration order: `health` (bits), `sweeps`, `stuck`,
    /// `estimator` (bits), `operating_state`, `pumps` (codes).
    pub fn int_fields(&self) -> [u32; ESTIMATE_INT_FIELDS] {
        [
            self.health.0,
            self.sweeps,
            u32::from(self.stuck),
            u32::from(self.estimator),
            u32::from(self.operating_state),
            u32::from(self.pumps),
        ]
    }

    /// Every field as an `f64` (the integers converted exactly), in the order of
    /// [`Estimate::FIELD_NAMES`]. Two estimates are bit-identical iff these are, bit for bit.
    pub fn fields(&self) -> [f64; ESTIMATE_FIELDS] {
        let mut out = [0.0; ESTIMATE_FIELDS];
        for (o, v) in out.iter_mut().zip(self.f64_fields()) {
            *o = v;
        }
        for (o, v) in out
            .iter_mut()
            .skip(ESTIMATE_F64_FIELDS)
            .zip(self.int_fields())
        {
            *o = f64::from(v);
        }
        out
    }
}

// The f64 fields plus health (4), sweeps (4), stuck, estimator, operating_state, pumps and
// the padding (8): a new field of any type breaks this and must be added to `f64_fields` if it
// is an f64.
const _: () = assert!(
    core::mem::size_of::<Estimate>() == ESTIMATE_F64_FIELDS * 8 + 4 + 4 + 1 + 1 + 1 + 1 + 4
);

/// Bits of [`Estimate::estimator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EstimatorFlags;

impl EstimatorFlags {
    /// The estimator is enabled in the configuration.
    pub const ENABLED: u8 = 1 << 0;
    /// The torque innovation RMS is above `estimator.quality_threshold_knm`.
    pub const POOR_QUALITY: u8 = 1 << 1;
    /// The torque channel was not used this step (invalid, rejected or implausible innovation):
    /// no injection, friction adaptation frozen.
    pub const TORQUE_UNUSED: u8 = 1 << 2;
    /// The hook-load channel was not used this step: WOB-offset adaptation frozen.
    pub const HOOK_UNUSED: u8 = 1 << 3;
    /// The top-speed correction is saturated at `estimator.max_speed_correction_rpm`.
    pub const SATURATED: u8 = 1 << 4;
    /// Out of reach (kernel `estimate::reach`, docs/estimation.md "Out of reach"): a mean torque
    /// misfit that the bounded friction adaptation cannot absorb, or an injection saturated
    /// most of the time. The adaptation is held and the injection backs off to the open-loop
    /// boundary ([`Health::ESTIMATOR_OPEN_LOOP`] while it is backed off); the reason is the
    /// code in bits 6–7 ([`Self::reach_reason`]).
    pub const OUT_OF_REACH: u8 = 1 << 5;
    /// Bits 6–7: the out-of-reach reason code ([`Self::REACH_NONE`] in reach).
    pub const REACH_REASON_MASK: u8 = 0b1100_0000;
    /// Shift of the reason code in the flags.
    pub const REACH_REASON_SHIFT: u32 = 6;
    /// Reason code: in reach.
    pub const REACH_NONE: u8 = 0;
    /// Reason code: the measured surface torque is above what the model can produce with its
    /// friction scales at their bounds (e.g. along-string friction the model does not have).
    pub const REACH_TORQUE_ABOVE_MODEL: u8 = 1;
    /// Reason code: the measured surface torque is below what the model can produce.
    pub const REACH_TORQUE_BELOW_MODEL: u8 = 2;
    /// Reason code: the top-speed correction is saturated most of the time (the onset of a
    /// misfit, before the mean has seen it).
    pub const REACH_INJECTION_SATURATED: u8 = 3;

    /// The out-of-reach reason code of the flags `bits` (0 in reach).
    pub const fn reach_reason(bits: u8) -> u8 {
        (bits & Self::REACH_REASON_MASK) >> Self::REACH_REASON_SHIFT
    }

    /// Every single-bit flag's short name, in bit order (as [`Health::NAMES`]; the reason
    /// code's names are [`Self::REACH_NAMES`]).
    pub const NAMES: [(u8, &'static str); 6] = [
        (Self::ENABLED, "estimator-enabled"),
        (Self::POOR_QUALITY, "poor-quality"),
        (Self::TORQUE_UNUSED, "torque-unused"),
        (Self::HOOK_UNUSED, "hook-unused"),
        (Self::SATURATED, "correction-saturated"),
        (Self::OUT_OF_REACH, "out-of-reach"),
    ];

    /// The reason codes' short names (index: code).
    pub const REACH_NAMES: [&'static str; 4] = [
        "in-reach",
        "torque-above-model",
        "torque-below-model",
        "speed-correction-saturated",
    ];

    /// The names of the flags set in `bits`, in bit order, then the out-of-reach reason
    /// (`reach-torque-above-model`, …) when there is one.
    pub fn names(bits: u8) -> impl Iterator<Item = &'static str> {
        let reason = Self::reach_reason(bits) as usize;
        Self::NAMES
            .iter()
            .filter(move |(bit, _)| bits & bit != 0)
            .map(|(_, name)| *name)
            .chain((reason != 0).then(|| Self::REACH_NAMES[reason]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The out-of-reach reason code sits in bits 6–7, above every other estimator flag, and
    /// round-trips.
    #[test]
    fn reach_reason_code_round_trips_and_overlaps_no_flag() {
        let others = EstimatorFlags::ENABLED
            | EstimatorFlags::POOR_QUALITY
            | EstimatorFlags::TORQUE_UNUSED
            | EstimatorFlags::HOOK_UNUSED
            | EstimatorFlags::SATURATED
            | EstimatorFlags::OUT_OF_REACH;
        assert_eq!(others & EstimatorFlags::REACH_REASON_MASK, 0);
        for code in [
            EstimatorFlags::REACH_NONE,
            EstimatorFlags::REACH_TORQUE_ABOVE_MODEL,
            EstimatorFlags::REACH_TORQUE_BELOW_MODEL,
            EstimatorFlags::REACH_INJECTION_SATURATED,
        ] {
            let bits = others | (code << EstimatorFlags::REACH_REASON_SHIFT);
            assert_eq!(EstimatorFlags::reach_reason(bits), code);
        }
        assert_eq!(Health::ESTIMATOR_OPEN_LOOP & Health::INPUT_MASK, 0);
    }

    #[test]
    fn estimate_field_names_are_unique_and_name_the_values() {
        let names = Estimate::FIELD_NAMES;
        for (i, a) in names.iter().enumerate() {
            assert!(!names[i + 1..].contains(a), "{a} twice");
        }
        let e = Estimate {
            input_time_s: 3.5,
            friction_scale: 1.25,
            health: Health(Health::CONTACT),
            sweeps: 7,
            stuck: 1,
            estimator: EstimatorFlags::SATURATED,
            ..Estimate::default()
        };
        let f = e.fields();
        let at = |n: &str| f[names.iter().position(|x| *x == n).unwrap()];
        assert_eq!(at("input_time_s"), 3.5);
        assert_eq!(at("friction_scale"), 1.25);
        assert_eq!(at("health"), f64::from(Health::CONTACT));
        assert_eq!(at("sweeps"), 7.0);
        assert_eq!(at("stuck"), 1.0);
        assert_eq!(at("estimator"), f64::from(EstimatorFlags::SATURATED));
        assert_eq!(f[..ESTIMATE_F64_FIELDS], e.f64_fields());
    }
}

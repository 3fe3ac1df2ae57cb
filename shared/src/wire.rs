//! Fixed-size, pointer-free payloads that cross a boundary: the kernel's per-step input and its
//! estimate, and the host's surface samples. All are `#[repr(C)]` and `Copy`, so they can be sent
//! zero-copy through shared memory (iceoryx2) and recorded byte-for-byte.
//!
//! Units are SI and carried in every field name (`bit_torque_nm`, `surface_speed_rad_s`).

use serde::{Deserialize, Serialize};

/// Per-channel validity bits (which fields of a sample/input carry a real measurement).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[repr(transparent)]
pub struct Channels(pub u32);

impl Channels {
    /// Surface (top-drive) speed.
    pub const SPEED: u32 = 1 << 0;
    /// WOB set-point / surface WOB.
    pub const WOB: u32 = 1 << 1;
    /// Surface torque.
    pub const TORQUE: u32 = 1 << 2;
    /// Hook load.
    pub const HOOK_LOAD: u32 = 1 << 3;
    /// Tool on/off.
    pub const TOOL: u32 = 1 << 4;
    /// Block position / bit depth.
    pub const DEPTH: u32 = 1 << 5;
    /// Flow in.
    pub const FLOW: u32 = 1 << 6;
    /// Every channel.
    pub const ALL: u32 = (1 << 7) - 1;

    /// All channels valid.
    pub const fn all() -> Self {
        Self(Self::ALL)
    }
    /// Is channel `bit` marked valid?
    pub const fn has(self, bit: u32) -> bool {
        self.0 & bit != 0
    }
}

/// What the kernel consumes each fixed step: the surface state at the step's end time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct SurfaceInput {
    /// Rig time of this input, s.
    pub time_s: f64,
    /// Top-drive speed (commanded or measured), rad/s.
    pub surface_speed_rad_s: f64,
    /// WOB set-point W0, N.
    pub wob_setpoint_n: f64,
    /// Measured surface torque, N·m (not yet used to drive the model).
    pub surface_torque_nm: f64,
    /// Measured hook load, N (not yet used to drive the model).
    pub hook_load_n: f64,
    /// Which channels are valid ([`Channels`] bits).
    pub valid: Channels,
    /// Impact tool running (1) or not (0).
    pub tool_on: u8,
    /// Explicit padding (keeps the layout free of implicit padding bytes).
    pub _pad: [u8; 3],
}

impl SurfaceInput {
    /// An input with every channel valid.
    pub fn new(time_s: f64, surface_speed_rad_s: f64, wob_setpoint_n: f64, tool_on: bool) -> Self {
        Self {
            time_s,
            surface_speed_rad_s,
            wob_setpoint_n,
            surface_torque_nm: 0.0,
            hook_load_n: 0.0,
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
    /// Input time was non-finite or went backwards.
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

    /// Is `bit` set?
    pub const fn has(self, bit: u32) -> bool {
        self.0 & bit != 0
    }
}

/// The twin's estimate after one step (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[repr(C)]
pub struct Estimate {
    /// Twin time at the end of the step, s.
    pub time_s: f64,
    /// Time stamp of the input this step consumed, s.
    pub input_time_s: f64,
    /// Top-drive speed used, rad/s.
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
    /// Health bits ([`Health`]).
    pub health: Health,
    /// Sweeps (node iteration) or iterations (direct) used this step.
    pub sweeps: u32,
    /// Bit stuck (1) or slipping (0).
    pub stuck: u8,
    /// Explicit padding.
    pub _pad: [u8; 7],
}

/// A surface sample as ingested by the host (one row of a rig feed), in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[repr(C)]
pub struct SurfaceSample {
    /// Sequence number assigned by the host, from 0, no gaps.
    pub seq: u64,
    /// Source time stamp (rig time), s.
    pub source_time_s: f64,
    /// Host receive time (monotonic since host start), s.
    pub receive_time_s: f64,
    /// Top-drive speed, rad/s.
    pub surface_speed_rad_s: f64,
    /// Surface torque, N·m.
    pub surface_torque_nm: f64,
    /// Hook load, N.
    pub hook_load_n: f64,
    /// Surface WOB / WOB set-point, N.
    pub wob_n: f64,
    /// Bit depth (or block position), m.
    pub bit_depth_m: f64,
    /// Flow in, m³/s.
    pub flow_in_m3_s: f64,
    /// Which channels are valid ([`Channels`] bits).
    pub valid: Channels,
    /// Impact tool running (1) or not (0).
    pub tool_on: u8,
    /// Explicit padding.
    pub _pad: [u8; 3],
}

//! What ingest produces: a surface sample ([`SurfaceSample`], one row of a rig feed in SI) and
//! the per-channel validity bits ([`Channels`]) that mark which fields carry a measurement (an
//! invalid channel is NaN with its bit cleared, never zero).

use serde::{Deserialize, Serialize};

// The derive macro and the trait it expands to (one name, two namespaces), from `super`.
#[cfg(feature = "iceoryx2")]
use super::ZeroCopySend;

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

/// A surface sample as ingested by the host (one row of a rig feed), in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.SurfaceSample.v1")
)]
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

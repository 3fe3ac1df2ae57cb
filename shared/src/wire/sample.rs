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
    /// Bit depth (measured depth of the bit).
    pub const DEPTH: u32 = 1 << 5;
    /// Flow in.
    pub const FLOW: u32 = 1 << 6;
    /// The channels of a [`SurfaceSample`] of the first wire version (bits 0–6: speed, WOB,
    /// torque, hook load, tool, bit depth, flow). It keeps that meaning: code and tests that mark
    /// "every channel" with it do not claim the rig-state channels of [`Channels::RIG`].
    pub const ALL: u32 = (1 << 7) - 1;
    /// The channels a [`SurfaceInput`](super::SurfaceInput) of the first wire version carried
    /// (speed, WOB set-point, torque, hook load, tool): what a kernel input with "every channel
    /// valid" meant before the depth, flow and rig-state fields reached the kernel.
    pub const MEASURED: u32 = Self::SPEED | Self::WOB | Self::TORQUE | Self::HOOK_LOAD | Self::TOOL;
    /// Block (travelling block / top drive) position.
    pub const BLOCK_POSITION: u32 = 1 << 7;
    /// Hole depth (measured depth of the bottom of the hole).
    pub const HOLE_DEPTH: u32 = 1 << 8;
    /// Surface speed set-point (the driller's / top-drive controller's commanded speed).
    pub const SPEED_SETPOINT: u32 = 1 << 9;
    /// Standpipe pressure.
    pub const STANDPIPE_PRESSURE: u32 = 1 << 10;
    /// The rig-state channels added in wire version 2 (issue 14).
    pub const RIG: u32 =
        Self::BLOCK_POSITION | Self::HOLE_DEPTH | Self::SPEED_SETPOINT | Self::STANDPIPE_PRESSURE;
    /// Every channel of this wire version: [`Channels::ALL`] and [`Channels::RIG`].
    pub const EVERY: u32 = Self::ALL | Self::RIG;

    /// The channels of [`Channels::ALL`] valid.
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
    type_name("drilltwin.SurfaceSample.v2")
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
    /// Bit depth (measured), m.
    pub bit_depth_m: f64,
    /// Flow in, m³/s.
    pub flow_in_m3_s: f64,
    /// Block position (height of the travelling block above its reference), m.
    pub block_position_m: f64,
    /// Hole depth (measured), m.
    pub hole_depth_m: f64,
    /// Surface speed set-point, rad/s.
    pub speed_setpoint_rad_s: f64,
    /// Standpipe pressure, Pa.
    pub standpipe_pressure_pa: f64,
    /// Which channels are valid ([`Channels`] bits).
    pub valid: Channels,
    /// Impact tool running (1) or not (0).
    pub tool_on: u8,
    /// Explicit padding.
    pub _pad: [u8; 3],
}

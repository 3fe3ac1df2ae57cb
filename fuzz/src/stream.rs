//! The decoder of fuzz bytes into a `kernel_input` stream, in `core` only (no std, no heap), so
//! that the same bytes decode to the same `SurfaceInput`s in the fuzz target (std) and on the
//! MCU (the emulated Cortex-M harness, `mcu-harness/`, includes this file by path and replays
//! the fuzz corpus through it): the byte cursor, the special-float channel values, the rig-clock
//! model, the four twin variants the first byte selects and their plausible-input limits.

use drilltwin_shared::config::{Config, Initial, MassModel, Solver};
use drilltwin_shared::units::{kn_to_n, knm_to_nm, rpm_to_rad_s};
use drilltwin_shared::wire::{Channels, SurfaceInput};

/// Reads fuzz bytes front to back; past the end every read yields zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    /// Wrap `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }
    /// Bytes left.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// Nothing left?
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }
    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    /// The next eight bytes, little-endian.
    pub fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        u64::from_le_bytes(b)
    }
    /// Up to `n` bytes.
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let n = n.min(self.data.len());
        let (a, b) = self.data.split_at(n);
        self.data = b;
        a
    }
    /// Everything left.
    pub fn rest(&mut self) -> &'a [u8] {
        let r = self.data;
        self.data = &[];
        r
    }
}

/// A value for a channel whose plausible range is `[lo, hi]`: the special floats (NaN, ±inf,
/// subnormals, ±max, ±0), raw bit patterns, and values spread over `[lo − 0.2 span, hi + 0.2
/// span]` (mostly in range, some just out).
pub fn channel_value(b: &mut Bytes<'_>, lo: f64, hi: f64) -> f64 {
    match b.u8() % 16 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => f64::from_bits(b.u64() & ((1 << 52) - 1)) * if b.u8() & 1 == 0 { 1.0 } else { -1.0 },
        4 => f64::MAX,
        5 => -f64::MAX,
        6 => 0.0,
        7 => -0.0,
        8 => f64::from_bits(b.u64()),
        9 => -(1.0 + f64::from(b.u16())),
        _ => {
            let span = hi - lo;
            lo - 0.2 * span + 1.4 * span * f64::from(b.u16()) / 65535.0
        }
    }
}

/// Rig-clock model of a decoded stream: `clock` is the rig's own time (advances by `dt` per
/// input, jumps forward on a feed gap); glitches put other values in `time_s` without moving it.
pub fn input_time(b: &mut Bytes<'_>, clock: &mut f64, dt: f64) -> f64 {
    match b.u8() % 12 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => *clock,                                   // repeated
        4 => *clock - dt * (1.0 + f64::from(b.u16())), // backwards glitch
        5 => {
            // a feed gap: the rig clock itself jumps forward
            *clock += 0.01 * f64::from(b.u16());
            *clock
        }
        6 => f64::from_bits(b.u64()),
        7 => 1.0e300, // far-future glitch
        _ => {
            *clock += dt;
            *clock
        }
    }
}

/// Plausible-input limits in SI: speed, WOB, torque, hook load (as in the kernel's model).
pub type Limits = [f64; 4];

/// Most inputs of one stream that are stepped (keeps fuzz executions short).
pub const MAX_STREAM_STEPS: u64 = 4096;

/// Number of twin variants a `kernel_input` stream's first byte selects from.
pub const VARIANTS: usize = 4;

/// Twin variant `v` (0..[`VARIANTS`]) of the `kernel_input` target at `elements` elements: the
/// paper case with the tool on/off, started at rest or steady, with the direct solver or the node
/// iteration (20 sweeps), and with an eccentric collar (live lateral DOFs, contact).
pub fn variant_config(v: usize, elements: u32) -> Config {
    let mut c = Config::paper(v.is_multiple_of(2));
    c.sim.elements = elements;
    match v {
        1 => c.sim.initial = Initial::Steady,
        2 => {
            c.sim.solver = Solver::NodeIteration;
            c.sim.max_sweeps = 20;
        }
        3 => {
            // Eccentric collar: the lateral DOFs are live (eccentric loads, contact).
            c.sim.mass = MassModel::Lumped;
            c.sim.initial = Initial::Steady;
            c.string.sections[3].eccentricity_mm = 20.0;
        }
        _ => {}
    }
    c
}

/// The plausible-input limits of a configuration in SI (speed, WOB, torque, hook load).
pub fn limits(c: &Config) -> Limits {
    let l = &c.input;
    [
        rpm_to_rad_s(l.max_surface_rpm),
        kn_to_n(l.max_wob_kn),
        knm_to_nm(l.max_surface_torque_knm),
        kn_to_n(l.max_hook_load_kn),
    ]
}

/// Decode the next input of a `kernel_input` stream (after the variant byte) and the number of
/// consecutive steps (1..=64) it is fed for. `clock` is the rig clock ([`input_time`]).
pub fn next_input(
    b: &mut Bytes<'_>,
    clock: &mut f64,
    dt: f64,
    lim: &Limits,
) -> (SurfaceInput, u64) {
    let valid = Channels(u32::from(b.u8()) | (u32::from(b.u8() & 0x80) << 24));
    let tool_on = match b.u8() {
        x if x < 100 => 0,
        x if x < 200 => 1,
        x => x,
    };
    let t = input_time(b, clock, dt);
    let input = SurfaceInput {
        time_s: t,
        surface_speed_rad_s: channel_value(b, 0.0, lim[0]),
        wob_setpoint_n: channel_value(b, 0.0, lim[1]),
        surface_torque_nm: channel_value(b, -lim[2], lim[2]),
        hook_load_n: channel_value(b, 0.0, lim[3]),
        // The rig-state channels: not drawn from the data (their bits, 5–10, can be set by the
        // valid byte: then NaN is rejected, which the oracle models).
        bit_depth_m: f64::NAN,
        hole_depth_m: f64::NAN,
        block_position_m: f64::NAN,
        flow_in_m3_s: f64::NAN,
        speed_setpoint_rad_s: f64::NAN,
        standpipe_pressure_pa: f64::NAN,
        valid,
        tool_on,
        _pad: [0; 3],
    };
    let repeat = 1 + u64::from(b.u8() % 64);
    (input, repeat)
}

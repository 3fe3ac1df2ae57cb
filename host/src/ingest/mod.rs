//! Rig-data ingest: the edge where outside feeds (WITS Level 0 streams, CSV, LAS 2.0 and
//! WITSML 1.4.1 log files) become [`SurfaceSample`]s in SI units.
//!
//! * [`units`] resolves unit strings (`KDN`, `kft.lbf`, `L/M`, …) to SI factors.
//! * [`wits0`] is a streaming WITS0 parser (and writer).
//! * [`csv`] reads and writes CSV surface data; its reader is the one reader of tabular rig
//!   data: [`las`] (LAS 2.0 time-indexed logs) and [`witsml_log`] (WITSML 1.4.1 time-based
//!   `log` documents) parse their format's header into the same columns and hand it their rows,
//!   so names, units, the mapping file, nulls, bad cells and the counts are the CSV reader's.
//!   [`open_rig_file`] picks the format ([`InputFormat`]) by extension or content.
//!
//! Both readers produce a [`ChannelUpdate`]: per channel either a value (SI), an explicit null
//! (the source said "no measurement") or nothing. A null marks the channel invalid; it is never
//! turned into zero. In a [`SurfaceSample`] an invalid channel has its [`Channels`] bit cleared
//! and its field set to NaN, so code that ignores the valid bits still cannot mistake it for a
//! plausible reading.

pub mod csv;
pub mod las;
pub mod units;
pub mod wits0;
pub mod witsml_log;

use std::io::{BufReader, Read};
use std::path::Path;

use drilltwin_shared::{Channels, SurfaceSample};
use units::Quantity;

/// The format of a rig data file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFormat {
    /// Delimited text with a header row ([`csv`]).
    Csv,
    /// LAS 2.0, time-indexed ([`las`]).
    Las,
    /// WITSML 1.4.1 time-based `log` ([`witsml_log`]).
    Witsml,
}

impl InputFormat {
    /// Its name in messages.
    pub const fn name(self) -> &'static str {
        match self {
            InputFormat::Csv => "CSV",
            InputFormat::Las => "LAS",
            InputFormat::Witsml => "WITSML log",
        }
    }

    /// The format of a file: by extension (`.las`; `.xml`, `.witsml`; `.csv`, `.txt`, `.tsv`),
    /// else by its first non-blank character (`~` LAS, `<` XML), else CSV.
    pub fn detect(path: &Path, head: &[u8]) -> InputFormat {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("las") => return InputFormat::Las,
            Some("xml" | "witsml") => return InputFormat::Witsml,
            Some("csv" | "tsv" | "txt") => return InputFormat::Csv,
            _ => {}
        }
        let first = head
            .strip_prefix(b"\xEF\xBB\xBF".as_slice())
            .unwrap_or(head)
            .iter()
            .find(|c| !c.is_ascii_whitespace());
        match first {
            Some(b'~') => InputFormat::Las,
            Some(b'<') => InputFormat::Witsml,
            _ => InputFormat::Csv,
        }
    }
}

impl std::str::FromStr for InputFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "csv" => Ok(InputFormat::Csv),
            "las" => Ok(InputFormat::Las),
            "witsml" | "xml" => Ok(InputFormat::Witsml),
            _ => Err(format!(
                "unknown input format {s:?}: use csv, las or witsml (or leave it out: by extension or content)"
            )),
        }
    }
}

/// Open a rig data file as a reader of [`SurfaceSample`]s: `format`, or the one
/// [`InputFormat::detect`] finds.
pub fn open_rig_file(
    path: &Path,
    format: Option<InputFormat>,
    opts: csv::CsvOptions,
) -> Result<csv::CsvSurfaceReader<BufReader<std::fs::File>>, csv::CsvError> {
    let open = || {
        std::fs::File::open(path).map_err(|e| csv::CsvError::Csv {
            line: 0,
            message: format!("{}: {e}", path.display()),
        })
    };
    let format = match format {
        Some(f) => f,
        None => {
            let mut head = [0u8; 512];
            let mut f = open()?;
            let mut n = 0;
            while n < head.len() {
                match f.read(&mut head[n..]) {
                    Ok(0) => break,
                    Ok(k) => n += k,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(_) => break,
                }
            }
            InputFormat::detect(path, &head[..n])
        }
    };
    let file = BufReader::new(open()?);
    match format {
        InputFormat::Csv => csv::CsvSurfaceReader::new(file, opts),
        InputFormat::Las => las::reader(file, opts),
        InputFormat::Witsml => witsml_log::reader(file, opts),
    }
}

/// A surface channel an ingest source can carry.
///
/// Channels with a [`SurfaceSample`] field (see [`Channel::sample_bit`]) flow on to the kernel;
/// the other one ([`Channel::Rop`]: the kernel takes the hole's progress from the depths) is
/// parsed, converted and counted, and kept on the [`ChannelUpdate`] only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Top-drive / rotary speed (rad/s).
    SurfaceSpeed,
    /// Surface (rotary) torque (N·m).
    SurfaceTorque,
    /// Hook load (N).
    HookLoad,
    /// Surface weight on bit (N).
    Wob,
    /// Bit depth, measured (m).
    BitDepth,
    /// Hole depth, measured (m).
    HoleDepth,
    /// Rate of penetration (m/s). Not in [`SurfaceSample`].
    Rop,
    /// Standpipe pressure (Pa).
    StandpipePressure,
    /// Mud flow in (m³/s).
    FlowIn,
    /// Impact tool on (1) / off (0).
    ToolOn,
    /// Block position (m).
    BlockPosition,
    /// Surface speed set-point (rad/s).
    SpeedSetpoint,
}

impl Channel {
    /// Number of channels.
    pub const COUNT: usize = 12;

    /// Every channel, in index order.
    pub const ALL: [Channel; Channel::COUNT] = [
        Channel::SurfaceSpeed,
        Channel::SurfaceTorque,
        Channel::HookLoad,
        Channel::Wob,
        Channel::BitDepth,
        Channel::HoleDepth,
        Channel::Rop,
        Channel::StandpipePressure,
        Channel::FlowIn,
        Channel::ToolOn,
        Channel::BlockPosition,
        Channel::SpeedSetpoint,
    ];

    /// Dense index (0..[`Channel::COUNT`]).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The quantity this channel measures (a unit for it must measure the same).
    pub const fn quantity(self) -> Quantity {
        match self {
            Channel::SurfaceSpeed | Channel::SpeedSetpoint => Quantity::AngularSpeed,
            Channel::SurfaceTorque => Quantity::Torque,
            Channel::HookLoad | Channel::Wob => Quantity::Force,
            Channel::BitDepth | Channel::HoleDepth | Channel::BlockPosition => Quantity::Length,
            Channel::Rop => Quantity::Velocity,
            Channel::StandpipePressure => Quantity::Pressure,
            Channel::FlowIn => Quantity::Flow,
            Channel::ToolOn => Quantity::Dimensionless,
        }
    }

    /// The canonical name (used in mapping files and messages).
    pub const fn name(self) -> &'static str {
        match self {
            Channel::SurfaceSpeed => "surface_speed",
            Channel::SurfaceTorque => "surface_torque",
            Channel::HookLoad => "hook_load",
            Channel::Wob => "wob",
            Channel::BitDepth => "bit_depth",
            Channel::HoleDepth => "hole_depth",
            Channel::Rop => "rop",
            Channel::StandpipePressure => "standpipe_pressure",
            Channel::FlowIn => "flow_in",
            Channel::ToolOn => "tool_on",
            Channel::BlockPosition => "block_position",
            Channel::SpeedSetpoint => "speed_setpoint",
        }
    }

    /// Resolve a channel from a name or common alias (case-insensitive; spaces and `-` read as
    /// `_`). Returns `None` for unknown names.
    pub fn from_name(name: &str) -> Option<Channel> {
        let n = name.trim().to_ascii_lowercase().replace([' ', '-'], "_");
        // CSV names, WITS0 mnemonics (RIG-DATA notes, record 01) and common curve mnemonics
        // of EDR LAS / WITSML time logs (`SRPM`, `STOR`, `SWOB`, `BDEP`, `HDEP`, `BLKPOS`, `TFLO`).
        let c = match n.as_str() {
            "surface_speed" | "surface" | "speed" | "rpm" | "rotary_speed" | "surface_rpm"
            | "top_drive_speed" | "td_speed" | "rpma" | "srpm" | "tdrpm" | "td_rpm" | "rotsp" => {
                Channel::SurfaceSpeed
            }
            "surface_torque" | "torque" | "rotary_torque" | "td_torque" | "tq" | "tqa" | "stor"
            | "torq" | "tdtq" | "tdtrq" | "str_torq" => Channel::SurfaceTorque,
            "hook_load" | "hookload" | "hkld" | "hkla" | "hkl" | "hook" => Channel::HookLoad,
            "wob" | "weight_on_bit" | "surface_wob" | "woba" | "swob" => Channel::Wob,
            "bit_depth" | "depth_bit" | "dbtm" | "bdep" | "bitdep" | "bit_dep" | "bdepth"
            | "dbit" => Channel::BitDepth,
            "hole_depth" | "depth_hole" | "dmea" | "hdep" | "holedep" | "hole_dep" | "hdepth"
            | "tdep" => Channel::HoleDepth,
            "rop" | "rate_of_penetration" | "ropa" => Channel::Rop,
            "standpipe_pressure" | "spp" | "standpipe" | "sppa" | "sppr" => {
                Channel::StandpipePressure
            }
            "flow_in" | "flowin" | "flow" | "mud_flow_in" | "mfia" | "mfi" | "tflo" | "flin"
            | "flwi" => Channel::FlowIn,
            "tool_on" | "tool" => Channel::ToolOn,
            "block_position" | "block_height" | "block" | "bpos" | "blkpos" | "bhgt" | "blkh"
            | "block_pos" => Channel::BlockPosition,
            "speed_setpoint"
            | "rpm_setpoint"
            | "surface_speed_setpoint"
            | "speed_set_point"
            | "td_speed_setpoint" => Channel::SpeedSetpoint,
            _ => return None,
        };
        Some(c)
    }

    /// The [`Channels`] bit of the [`SurfaceSample`] field carrying this channel, if any.
    pub const fn sample_bit(self) -> Option<u32> {
        match self {
            Channel::SurfaceSpeed => Some(Channels::SPEED),
            Channel::SurfaceTorque => Some(Channels::TORQUE),
            Channel::HookLoad => Some(Channels::HOOK_LOAD),
            Channel::Wob => Some(Channels::WOB),
            Channel::BitDepth => Some(Channels::DEPTH),
            Channel::FlowIn => Some(Channels::FLOW),
            Channel::ToolOn => Some(Channels::TOOL),
            Channel::HoleDepth => Some(Channels::HOLE_DEPTH),
            Channel::StandpipePressure => Some(Channels::STANDPIPE_PRESSURE),
            Channel::BlockPosition => Some(Channels::BLOCK_POSITION),
            Channel::SpeedSetpoint => Some(Channels::SPEED_SETPOINT),
            Channel::Rop => None,
        }
    }

    /// Read this channel's SI value from a sample (`None` if the channel has no field there or
    /// its valid bit is clear).
    pub fn get(self, s: &SurfaceSample) -> Option<f64> {
        let bit = self.sample_bit()?;
        if !s.valid.has(bit) {
            return None;
        }
        Some(match self {
            Channel::SurfaceSpeed => s.surface_speed_rad_s,
            Channel::SurfaceTorque => s.surface_torque_nm,
            Channel::HookLoad => s.hook_load_n,
            Channel::Wob => s.wob_n,
            Channel::BitDepth => s.bit_depth_m,
            Channel::FlowIn => s.flow_in_m3_s,
            Channel::ToolOn => f64::from(s.tool_on),
            Channel::HoleDepth => s.hole_depth_m,
            Channel::StandpipePressure => s.standpipe_pressure_pa,
            Channel::BlockPosition => s.block_position_m,
            Channel::SpeedSetpoint => s.speed_setpoint_rad_s,
            Channel::Rop => return None,
        })
    }
}

impl core::fmt::Display for Channel {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// The state of one channel in an update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ChannelValue {
    /// The source did not mention the channel: leave whatever was held.
    #[default]
    Absent,
    /// The source said "no measurement" (a null sentinel, an empty cell, a rejected value):
    /// the channel becomes invalid.
    Null,
    /// A measurement, SI units, finite.
    Value(f64),
}

/// A partial update of the surface state: per channel a value, a null or nothing.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelUpdate {
    values: [ChannelValue; Channel::COUNT],
}

impl ChannelUpdate {
    /// An update that mentions no channel.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set a channel's value (SI). A non-finite value is stored as [`ChannelValue::Null`].
    pub fn set(&mut self, ch: Channel, si: f64) {
        self.values[ch.index()] = if si.is_finite() {
            ChannelValue::Value(si)
        } else {
            ChannelValue::Null
        };
    }

    /// Mark a channel explicitly invalid.
    pub fn set_null(&mut self, ch: Channel) {
        self.values[ch.index()] = ChannelValue::Null;
    }

    /// The state of a channel.
    pub fn get(&self, ch: Channel) -> ChannelValue {
        self.values[ch.index()]
    }

    /// The value of a channel, if it carries one.
    pub fn value(&self, ch: Channel) -> Option<f64> {
        match self.values[ch.index()] {
            ChannelValue::Value(v) => Some(v),
            _ => None,
        }
    }

    /// Is no channel mentioned at all?
    pub fn is_empty(&self) -> bool {
        self.values.iter().all(|v| *v == ChannelValue::Absent)
    }

    /// [`Channels`] bits of the sample channels that carry a value.
    pub fn valid_bits(&self) -> Channels {
        let mut bits = 0;
        for ch in Channel::ALL {
            if let (Some(bit), ChannelValue::Value(_)) = (ch.sample_bit(), self.get(ch)) {
                bits |= bit;
            }
        }
        Channels(bits)
    }

    /// Merge into a held sample: values set the field and its valid bit, nulls clear the bit
    /// (field NaN), absent channels are left as they were. `seq` and times are not touched.
    pub fn apply_to(&self, s: &mut SurfaceSample) {
        for ch in Channel::ALL {
            let Some(bit) = ch.sample_bit() else { continue };
            let v = match self.get(ch) {
                ChannelValue::Absent => continue,
                ChannelValue::Null => {
                    s.valid.0 &= !bit;
                    f64::NAN
                }
                ChannelValue::Value(v) => {
                    s.valid.0 |= bit;
                    v
                }
            };
            match ch {
                Channel::SurfaceSpeed => s.surface_speed_rad_s = v,
                Channel::SurfaceTorque => s.surface_torque_nm = v,
                Channel::HookLoad => s.hook_load_n = v,
                Channel::Wob => s.wob_n = v,
                Channel::BitDepth => s.bit_depth_m = v,
                Channel::FlowIn => s.flow_in_m3_s = v,
                Channel::ToolOn => {
                    if v.is_nan() {
                        s.tool_on = 0;
                    } else {
                        s.tool_on = u8::from(v >= 0.5);
                    }
                }
                Channel::HoleDepth => s.hole_depth_m = v,
                Channel::StandpipePressure => s.standpipe_pressure_pa = v,
                Channel::BlockPosition => s.block_position_m = v,
                Channel::SpeedSetpoint => s.speed_setpoint_rad_s = v,
                Channel::Rop => {}
            }
        }
    }

    /// A fresh sample holding only this update: channels with a value are valid, every other
    /// field is NaN (tool state 0) with its bit clear.
    pub fn to_sample(&self, seq: u64, source_time_s: f64, receive_time_s: f64) -> SurfaceSample {
        let mut s = invalid_sample(seq, source_time_s, receive_time_s);
        self.apply_to(&mut s);
        s
    }
}

/// A sample with every channel invalid (bits clear, fields NaN, tool state 0).
pub fn invalid_sample(seq: u64, source_time_s: f64, receive_time_s: f64) -> SurfaceSample {
    SurfaceSample {
        seq,
        source_time_s,
        receive_time_s,
        surface_speed_rad_s: f64::NAN,
        surface_torque_nm: f64::NAN,
        hook_load_n: f64::NAN,
        wob_n: f64::NAN,
        bit_depth_m: f64::NAN,
        flow_in_m3_s: f64::NAN,
        block_position_m: f64::NAN,
        hole_depth_m: f64::NAN,
        speed_setpoint_rad_s: f64::NAN,
        standpipe_pressure_pa: f64::NAN,
        valid: Channels(0),
        tool_on: 0,
        _pad: [0; 3],
    }
}

/// Push onto a bounded diagnostics queue, dropping the oldest entry when full.
pub(crate) fn push_bounded<T>(q: &mut std::collections::VecDeque<T>, cap: usize, item: T) {
    if cap == 0 {
        return;
    }
    while q.len() >= cap {
        q.pop_front();
    }
    q.push_back(item);
}

/// Shorten untrusted text for a diagnostic (at most `max` bytes, on a char boundary).
pub(crate) fn clip(s: &str, max: usize) -> String {
    if s.len() <= max {
        return s.to_string();
    }
    let mut end = max;
    while end > 0 && !s.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}…", &s[..end])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn update_semantics() {
        let mut held = invalid_sample(0, 0.0, 0.0);
        let mut u = ChannelUpdate::new();
        assert!(u.is_empty());
        u.set(Channel::SurfaceSpeed, 12.0);
        u.set(Channel::Wob, 1.0e5);
        u.set(Channel::Rop, 0.01); // not a sample field: no bit
        u.apply_to(&mut held);
        assert_eq!(held.valid, Channels(Channels::SPEED | Channels::WOB));
        assert_eq!(held.surface_speed_rad_s, 12.0);

        // Absent leaves the held value; null clears the bit and never leaves a zero.
        let mut u2 = ChannelUpdate::new();
        u2.set_null(Channel::Wob);
        u2.apply_to(&mut held);
        assert_eq!(held.valid, Channels(Channels::SPEED));
        assert_eq!(held.surface_speed_rad_s, 12.0);
        assert!(held.wob_n.is_nan());
        assert_eq!(Channel::Wob.get(&held), None);
        assert_eq!(Channel::SurfaceSpeed.get(&held), Some(12.0));

        // A non-finite value is a null.
        let mut u3 = ChannelUpdate::new();
        u3.set(Channel::HookLoad, f64::INFINITY);
        assert_eq!(u3.get(Channel::HookLoad), ChannelValue::Null);
    }

    #[test]
    fn names_round_trip() {
        for ch in Channel::ALL {
            assert_eq!(Channel::from_name(ch.name()), Some(ch));
            assert_eq!(Channel::ALL[ch.index()], ch);
        }
        assert_eq!(Channel::from_name("Hook Load"), Some(Channel::HookLoad));
        assert_eq!(Channel::from_name("nope"), None);
    }

    #[test]
    fn bounded_queue_and_clip() {
        let mut q = std::collections::VecDeque::new();
        for i in 0..10 {
            push_bounded(&mut q, 3, i);
        }
        assert_eq!(q.into_iter().collect::<Vec<_>>(), vec![7, 8, 9]);
        assert_eq!(clip("abcdef", 3), "abc…");
        assert_eq!(clip("ab", 3), "ab");
        assert_eq!(clip("ééé", 3), "é…");
    }
}

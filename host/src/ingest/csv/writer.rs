//! The CSV surface writer ([`CsvSurfaceWriter`], [`write_samples`]): samples in display units
//! under header names the reader reads back ([`WRITER_COLUMNS`]).

use std::io::Write;

use drilltwin_shared::SurfaceSample;
use drilltwin_shared::units::{KPA, L_MIN, n_to_kn, nm_to_knm, rad_s_to_rpm};

use super::super::Channel;

use super::*;

/// The columns [`CsvSurfaceWriter`] writes, in order.
pub const WRITER_COLUMNS: [&str; 8] = [
    "t_s",
    "surface_rpm",
    "surface_torque_knm",
    "hookload_kn",
    "wob_kn",
    "bit_depth_m",
    "flow_in_l_min",
    "tool_on",
];

/// The columns of [`CsvSurfaceWriter::rig`]: every channel a rig hands over (the rig-day stream,
/// [`crate::source::rigday`]), in order.
pub const RIG_WRITER_COLUMNS: [&str; 12] = [
    "t_s",
    "surface_rpm",
    "speed_setpoint_rpm",
    "surface_torque_knm",
    "hookload_kn",
    "wob_kn",
    "block_position_m",
    "bit_depth_m",
    "hole_depth_m",
    "flow_in_l_min",
    "standpipe_pressure_kpa",
    "tool_on",
];

/// Which column set a [`CsvSurfaceWriter`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layout {
    /// [`WRITER_COLUMNS`].
    Basic,
    /// [`RIG_WRITER_COLUMNS`].
    Rig,
}

/// Writes [`SurfaceSample`]s as CSV in display units ([`WRITER_COLUMNS`], or
/// [`RIG_WRITER_COLUMNS`] with [`CsvSurfaceWriter::rig`]); invalid channels are empty cells.
/// [`CsvSurfaceReader`] reads the output back.
pub struct CsvSurfaceWriter<W: Write> {
    w: ::csv::Writer<W>,
    extra: usize,
    layout: Layout,
}

impl<W: Write> CsvSurfaceWriter<W> {
    /// Start a file: writes the header.
    pub fn new(inner: W) -> Result<Self, CsvError> {
        Self::with_extra_columns(inner, &[])
    }

    /// Start a file with extra columns after [`WRITER_COLUMNS`] (written by
    /// [`write_with_extra`](Self::write_with_extra)). Give them names the reader does not map to
    /// a channel (e.g. `true_bit_rpm`), so that reading the file back ignores them.
    pub fn with_extra_columns(inner: W, extra: &[&str]) -> Result<Self, CsvError> {
        Self::start(inner, Layout::Basic, extra)
    }

    /// Start a file with every rig channel ([`RIG_WRITER_COLUMNS`]: also the speed set-point,
    /// block position, hole depth and standpipe pressure) and the given extra columns.
    pub fn rig(inner: W, extra: &[&str]) -> Result<Self, CsvError> {
        Self::start(inner, Layout::Rig, extra)
    }

    fn start(inner: W, layout: Layout, extra: &[&str]) -> Result<Self, CsvError> {
        let mut w = ::csv::Writer::from_writer(inner);
        let head: &[&str] = match layout {
            Layout::Basic => &WRITER_COLUMNS,
            Layout::Rig => &RIG_WRITER_COLUMNS,
        };
        w.write_record(head.iter().chain(extra))
            .map_err(|e| CsvError::from_csv(&e))?;
        Ok(Self {
            w,
            extra: extra.len(),
            layout,
        })
    }

    /// Write one sample (extra columns, if any, stay empty).
    pub fn write(&mut self, s: &SurfaceSample) -> Result<(), CsvError> {
        self.write_with_extra(s, &[])
    }

    /// Write one sample and the values of the extra columns (missing ones are empty cells,
    /// surplus ones are ignored).
    pub fn write_with_extra(&mut self, s: &SurfaceSample, extra: &[f64]) -> Result<(), CsvError> {
        let cell = |ch: Channel, f: fn(f64) -> f64| ch.get(s).map(|v| f(v).to_string());
        let time = Some(s.source_time_s.to_string());
        let tool = Channel::ToolOn.get(s).map(|v| (v as u8).to_string());
        let row: Vec<Option<String>> = match self.layout {
            Layout::Basic => vec![
                time,
                cell(Channel::SurfaceSpeed, rad_s_to_rpm),
                cell(Channel::SurfaceTorque, nm_to_knm),
                cell(Channel::HookLoad, n_to_kn),
                cell(Channel::Wob, n_to_kn),
                cell(Channel::BitDepth, |m| m),
                cell(Channel::FlowIn, |q| q / L_MIN),
                tool,
            ],
            Layout::Rig => vec![
                time,
                cell(Channel::SurfaceSpeed, rad_s_to_rpm),
                cell(Channel::SpeedSetpoint, rad_s_to_rpm),
                cell(Channel::SurfaceTorque, nm_to_knm),
                cell(Channel::HookLoad, n_to_kn),
                cell(Channel::Wob, n_to_kn),
                cell(Channel::BlockPosition, |m| m),
                cell(Channel::BitDepth, |m| m),
                cell(Channel::HoleDepth, |m| m),
                cell(Channel::FlowIn, |q| q / L_MIN),
                cell(Channel::StandpipePressure, |p| p / KPA),
                tool,
            ],
        };
        let extra = (0..self.extra).map(|i| extra.get(i).map(f64::to_string).unwrap_or_default());
        self.w
            .write_record(row.into_iter().map(Option::unwrap_or_default).chain(extra))
            .map_err(|e| CsvError::from_csv(&e))
    }

    /// Flush buffered rows.
    pub fn flush(&mut self) -> Result<(), CsvError> {
        self.w.flush().map_err(|e| CsvError::Csv {
            line: 0,
            message: e.to_string(),
        })
    }

    /// Flush and return the inner writer.
    pub fn into_inner(self) -> Result<W, CsvError> {
        self.w.into_inner().map_err(|e| CsvError::Csv {
            line: 0,
            message: e.to_string(),
        })
    }
}

/// Write `samples` as CSV ([`WRITER_COLUMNS`]) to `out`, flushing at the end.
pub fn write_samples<'a>(
    out: impl Write,
    samples: impl IntoIterator<Item = &'a SurfaceSample>,
) -> Result<(), CsvError> {
    let mut w = CsvSurfaceWriter::new(out)?;
    for s in samples {
        w.write(s)?;
    }
    w.flush()
}

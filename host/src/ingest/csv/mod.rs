//! CSV surface data: a reader (header-named channels with units → [`drilltwin_shared::SurfaceSample`]s in SI) and
//! a writer whose output the reader reads back.
//!
//! # Column rule
//!
//! Each header cell is split into a *name* and a *unit* by [`split_header`]:
//!
//! 1. A unit in brackets or parentheses at the end: `rpm [rpm]`, `torque (kN.m)`,
//!    `Hook Load [klbf]`.
//! 2. Otherwise a snake-case unit suffix: the last two `_`-separated tokens read as `a/b`
//!    (`flow_in_l_min` → `L/min`, `rop_m_h` → `m/h`, `speed_rad_s` → `rad/s`), else the last
//!    token (`surface_rpm`, `torque_knm`, `hookload_klbf`, `bit_depth_m`, `t_s`) — whichever is
//!    a known unit ([`super::units::parse_unit`]).
//! 3. Otherwise there is no unit; a name that is itself a unit of its channel (`rpm`) is
//!    accepted.
//!
//! The name then selects the channel ([`Channel::from_name`]: `surface`, `torque`, `hookload`,
//! `wob`, `bit_depth`, `flow_in`, `tool_on`, …) and the unit must measure that channel's
//! quantity. Columns with unknown names are ignored (listed by
//! [`CsvSurfaceReader::ignored_columns`]). A [`CsvMapping`] (a small TOML file) overrides the
//! rule for the columns it names.
//!
//! # Time
//!
//! The time column (`t`, `time`, `timestamp`, `datetime`, `date time`, `date/time`) holds either
//! a number in a time unit (`s`, `ms`, `min`, `h`; converted to seconds) or ISO 8601 / RFC 3339
//! date-times (`2024-03-01T12:00:00.250Z`, with `Z` or an offset; without an offset UTC is
//! assumed; a space instead of the `T` and `/` in the date are accepted, as spreadsheets and EDR
//! exports write them), converted to seconds since the first sample. With a time unit it must
//! be a number; without a unit the first non-empty cell decides. A row whose time is before the
//! previous row's is skipped (dropped by the source's time gate, warned with its line) or starts
//! a new segment ([`TimeBack`]).
//!
//! # Delimiter, units row, decimal comma
//!
//! The delimiter is given ([`CsvOptions::delimiter`], `--delimiter`) or sniffed from the header
//! line: the most frequent of `,`, `;` and tab outside quotes. With `;` or tab, a number with
//! one comma and no point is read with a decimal comma (`12,5`). A line under the header in
//! which no cell is a number or a date-time and at least one cell is a unit (`rpm`, `kN.m`,
//! `(klbf)`) is a *units row*, as EDR exports write them: each of its units is attached to
//! the header above it (`RPM` + `rpm` → `RPM [rpm]`; a header with its own unit must agree).
//! It is not a data row (not counted in [`CsvStats::rows`]); line numbers stay the file's.
//!
//! # Bad input
//!
//! Empty cells and null tokens (`nan`, `null`, `NA`, the sentinels `-9999`, `-999.25`) mark the
//! channel invalid for that row. A bad cell (not a number) is reported with line, column and
//! value and marks the channel invalid; the row is still used. A row without a usable time, or
//! with the wrong number of fields, is skipped. Everything is counted in [`CsvStats`]; in
//! [strict](CsvOptions::strict) mode the first problem ends the iteration with an error.
//!
//! # Memory bound
//!
//! The reader holds one record at a time. A record longer than
//! [`CsvOptions::max_line_bytes`] (a line, or the lines of one quoted field that spans line
//! breaks) ends the reading with [`CsvError::LineTooLong`], in strict mode and not: the bytes
//! are counted as they arrive, under the `csv` crate's buffer, so an over-long record is never
//! buffered beyond the limit (plus the 8 KiB read buffer). It is fatal for the file because
//! there is no sound place to resynchronise: inside an unterminated quoted field every later
//! line break belongs to the field. The over-long record counts as one skipped row
//! ([`CsvStats::rows_skipped`]); the rows after it are not read.
//!
//! Files: the header rule and the mapping file (`mapping.rs`), the reader (`reader.rs`) with
//! its hostile-input guard (`line_bound.rs`), the writer (`writer.rs`); the errors are here.

use thiserror::Error;

use super::units::UnitError;
use super::{Channel, InputFormat};

mod line_bound;
mod mapping;
mod reader;
mod writer;

use line_bound::*;
pub use mapping::*;
pub use reader::*;
pub use writer::*;

/// Longest cell text quoted in a diagnostic.
pub(super) const QUOTE_MAX: usize = 48;
/// Longest header text quoted in a per-row diagnostic (so that the kept diagnostics stay small
/// whatever the header's length).
pub(super) const HEADER_QUOTE_MAX: usize = 128;

/// Error reading CSV surface data or its mapping file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CsvError {
    /// The CSV layer failed (I/O, invalid UTF-8); `line` is 0 when unknown.
    #[error("line {line}: CSV: {message}")]
    Csv {
        /// Line number (1-based), 0 if unknown.
        line: u64,
        /// The underlying error.
        message: String,
    },
    /// A column's unit is unknown or measures the wrong quantity.
    #[error("column `{column}`: {source}")]
    Unit {
        /// Header text of the column.
        column: String,
        /// The unit problem.
        source: UnitError,
    },
    /// A channel column needs a unit and has none.
    #[error(
        "column `{column}` ({channel}) has no unit; write e.g. `{column}_<unit>` or `{column} [<unit>]`"
    )]
    MissingUnit {
        /// Header text of the column.
        column: String,
        /// The channel it maps to.
        channel: Channel,
    },
    /// Two columns map to the same channel.
    #[error("columns `{first}` and `{second}` both map to {channel}")]
    DuplicateChannel {
        /// The channel (or `time`).
        channel: String,
        /// First column.
        first: String,
        /// Second column.
        second: String,
    },
    /// No column holds time.
    #[error("no time column (expected `t_s`, `time`, `timestamp` or a mapping to `time`)")]
    NoTimeColumn,
    /// The mapping file could not be read or parsed.
    #[error("mapping file: {message}")]
    Mapping {
        /// What went wrong.
        message: String,
    },
    /// A mapping entry names an unknown channel.
    #[error("mapping file: column `{column}`: unknown channel `{channel}`")]
    UnknownChannel {
        /// The column.
        column: String,
        /// The channel name given.
        channel: String,
    },
    /// A cell is not a valid value for its column.
    #[error("line {line}, column `{column}`: bad value `{value}`")]
    BadValue {
        /// Line number (1-based, the header is line 1).
        line: u64,
        /// Header text of the column.
        column: String,
        /// The cell (clipped).
        value: String,
    },
    /// A row without a time value (row skipped).
    #[error("line {line}, column `{column}`: no time value (row skipped)")]
    MissingTime {
        /// Line number.
        line: u64,
        /// Header text of the time column.
        column: String,
    },
    /// A record (line) longer than [`CsvOptions::max_line_bytes`]: fatal, the rest of the file
    /// is not read (see the module docs, *Memory bound*).
    #[error(
        "line {line}: line longer than the limit of {limit_bytes} bytes; the rest of the file is not read"
    )]
    LineTooLong {
        /// Line number (1-based) on which the over-long record starts.
        line: u64,
        /// The limit, bytes.
        limit_bytes: usize,
    },
    /// A header that carries a unit and a units row that says another.
    #[error("column `{column}`: the units row says `{row_unit}`, the header another unit")]
    UnitsRowDisagrees {
        /// Header text of the column.
        column: String,
        /// The units-row cell.
        row_unit: String,
    },
    /// The time went back (see [`TimeBack`]); `shift_s` is the new segment's total shift, or
    /// `None` when the rows are skipped.
    #[error("line {line}: time went back by {back_s:.3} s; {}", match shift_s {
        None => format!("rows are dropped (counted as backwards time) until the time passes {until_s} s again; `--time-back segment` keeps them as a new segment"),
        Some(s) => format!("a new segment starts here, its times shifted by {s:.3} s"),
    })]
    TimeBack {
        /// Line number.
        line: u64,
        /// How far back, s.
        back_s: f64,
        /// Skip: the time (in the file's own time scale) to pass; segment: unused context.
        until_s: f64,
        /// The shift of the new segment, s, or `None` (skip).
        shift_s: Option<f64>,
    },
    /// A LAS or WITSML file that breaks its format's rules (or uses a part of it not read
    /// here): what, and where.
    #[error("line {line}: {format}: {message}")]
    Format {
        /// The format ([`InputFormat::name`]).
        format: &'static str,
        /// Line number (1-based), 0 if unknown.
        line: u64,
        /// What is wrong, with the text found.
        message: String,
    },
    /// A row with the wrong number of fields (row skipped).
    #[error("line {line}: {found} fields, header has {expected} (row skipped)")]
    FieldCount {
        /// Line number.
        line: u64,
        /// Fields in the header.
        expected: usize,
        /// Fields in this row.
        found: usize,
    },
}

impl CsvError {
    /// A structural problem of a LAS or WITSML file (a section, a header line, an element).
    pub fn format(format: InputFormat, line: u64, message: impl Into<String>) -> Self {
        CsvError::Format {
            format: format.name(),
            line,
            message: message.into(),
        }
    }

    fn from_csv(e: &::csv::Error) -> Self {
        if let ::csv::ErrorKind::Io(io) = e.kind()
            && let Some(LineTooLong { line, limit_bytes }) =
                io.get_ref().and_then(|x| x.downcast_ref::<LineTooLong>())
        {
            return CsvError::LineTooLong {
                line: *line,
                limit_bytes: *limit_bytes,
            };
        }
        let line = e.position().map_or(0, ::csv::Position::line);
        CsvError::Csv {
            line,
            message: e.to_string(),
        }
    }
}

#[cfg(test)]
mod tests;

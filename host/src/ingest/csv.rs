//! CSV surface data: a reader (header-named channels with units → [`SurfaceSample`]s in SI) and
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
//! The time column (`t`, `time`, `timestamp`, `datetime`) holds either seconds (a float, used as
//! is) or ISO 8601 / RFC 3339 date-times (`2024-03-01T12:00:00.250Z`, with `Z` or an offset;
//! without an offset UTC is assumed), converted to seconds since the first sample. With unit
//! `s` it must be seconds; without a unit the first non-empty cell decides.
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

use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::io::{BufReader, Read, Write};
use std::path::Path;

use drilltwin_shared::SurfaceSample;
use drilltwin_shared::units::{L_MIN, n_to_kn, nm_to_knm, rad_s_to_rpm};
use serde::Deserialize;
use thiserror::Error;
use time::format_description::well_known::{Iso8601, Rfc3339};
use time::{OffsetDateTime, PrimitiveDateTime};

use super::units::{Quantity, Unit, UnitError, parse_unit, parse_unit_for};
use super::{Channel, ChannelUpdate, clip, push_bounded};

/// Longest cell text quoted in a diagnostic.
const QUOTE_MAX: usize = 48;
/// Longest header text quoted in a per-row diagnostic (so that the kept diagnostics stay small
/// whatever the header's length).
const HEADER_QUOTE_MAX: usize = 128;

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

/// Split a header cell into (name, unit) by the rule in the module docs. The name is trimmed;
/// the unit is `None` when the header carries none.
pub fn split_header(header: &str) -> (String, Option<String>) {
    let h = header.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(body) = h.strip_suffix(close)
            && let Some(i) = body.rfind(open)
        {
            return (
                body[..i].trim().to_string(),
                Some(body[i + 1..].trim().to_string()),
            );
        }
    }
    let is_unit = |s: &str| parse_unit(s).is_ok_and(|u| u.quantity != Quantity::Dimensionless);
    let tokens: Vec<&str> = h.split('_').collect();
    if tokens.len() >= 3 {
        let n = tokens.len();
        let two = format!("{}/{}", tokens[n - 2], tokens[n - 1]);
        if is_unit(&two) {
            return (tokens[..n - 2].join("_"), Some(two));
        }
    }
    if tokens.len() >= 2 {
        let n = tokens.len();
        if is_unit(tokens[n - 1]) {
            return (tokens[..n - 1].join("_"), Some(tokens[n - 1].to_string()));
        }
    }
    (h.to_string(), None)
}

/// How a time column is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeFormat {
    /// Seconds (float), used as is.
    Seconds,
    /// ISO 8601 / RFC 3339 date-times, converted to seconds since the first sample.
    Iso8601,
    /// Decided by the first non-empty cell.
    Auto,
}

/// What a column feeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColumnTarget {
    /// The time column.
    Time(TimeFormat),
    /// A channel, with the unit of the column's values.
    Channel(Channel, Unit),
    /// Not used.
    Ignore,
}

/// Column name → target, from a TOML mapping file:
///
/// ```toml
/// [columns]
/// "TIME"        = { channel = "time", unit = "iso8601" }   # or unit = "s"
/// "Surface RPM" = { channel = "surface_speed", unit = "rpm" }
/// "TQ"          = { channel = "surface_torque", unit = "kft.lbf" }
/// "Comment"     = { channel = "ignore" }
/// ```
///
/// Column names match case-insensitively (trimmed). Channel names are [`Channel::name`]s or
/// aliases ([`Channel::from_name`]), plus `time` and `ignore`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CsvMapping {
    columns: Vec<(String, ColumnTarget)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MappingFile {
    columns: BTreeMap<String, MappingEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MappingEntry {
    channel: String,
    #[serde(default)]
    unit: Option<String>,
}

impl CsvMapping {
    /// Parse a mapping from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, CsvError> {
        let file: MappingFile = toml::from_str(text).map_err(|e| CsvError::Mapping {
            message: e.to_string(),
        })?;
        let mut columns = Vec::with_capacity(file.columns.len());
        for (column, entry) in file.columns {
            let target = match entry.channel.trim().to_ascii_lowercase().as_str() {
                "ignore" => ColumnTarget::Ignore,
                "time" => ColumnTarget::Time(time_format(&column, entry.unit.as_deref())?),
                _ => {
                    let ch = Channel::from_name(&entry.channel).ok_or_else(|| {
                        CsvError::UnknownChannel {
                            column: column.clone(),
                            channel: entry.channel.clone(),
                        }
                    })?;
                    channel_target(&column, ch, entry.unit.as_deref())?
                }
            };
            columns.push((column.trim().to_string(), target));
        }
        Ok(Self { columns })
    }

    /// Read and parse a mapping file.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, CsvError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| CsvError::Mapping {
            message: format!("{}: {e}", path.display()),
        })?;
        Self::from_toml_str(&text)
    }

    /// The target of a column, if the mapping names it.
    pub fn get(&self, column: &str) -> Option<ColumnTarget> {
        let c = column.trim();
        self.columns
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(c))
            .map(|(_, t)| *t)
    }
}

fn time_format(column: &str, unit: Option<&str>) -> Result<TimeFormat, CsvError> {
    match unit.map(|u| u.trim().to_ascii_lowercase()) {
        None => Ok(TimeFormat::Auto),
        Some(u) if u == "iso8601" || u == "rfc3339" || u == "iso" => Ok(TimeFormat::Iso8601),
        Some(u) => {
            parse_unit_for(&u, Quantity::Time).map_err(|source| CsvError::Unit {
                column: column.to_string(),
                source,
            })?;
            Ok(TimeFormat::Seconds)
        }
    }
}

fn channel_target(column: &str, ch: Channel, unit: Option<&str>) -> Result<ColumnTarget, CsvError> {
    let unit = match unit {
        Some(u) => parse_unit_for(u, ch.quantity()).map_err(|source| CsvError::Unit {
            column: column.to_string(),
            source,
        })?,
        None if ch.quantity() == Quantity::Dimensionless => {
            parse_unit("").map_err(|source| CsvError::Unit {
                column: column.to_string(),
                source,
            })?
        }
        None => {
            return Err(CsvError::MissingUnit {
                column: column.to_string(),
                channel: ch,
            });
        }
    };
    Ok(ColumnTarget::Channel(ch, unit))
}

/// Resolve a header cell by the column rule (no mapping).
pub fn resolve_header(header: &str) -> Result<ColumnTarget, CsvError> {
    let (name, unit) = split_header(header);
    let lname = name.to_ascii_lowercase();
    if matches!(
        lname.as_str(),
        "t" | "time" | "timestamp" | "datetime" | "date_time"
    ) {
        return Ok(ColumnTarget::Time(time_format(header, unit.as_deref())?));
    }
    let Some(ch) = Channel::from_name(&name) else {
        return Ok(ColumnTarget::Ignore);
    };
    match unit {
        Some(u) => channel_target(header, ch, Some(&u)),
        None => match parse_unit_for(&name, ch.quantity()) {
            // The name is itself a unit of this channel, e.g. a bare `rpm` column.
            Ok(u) if ch.quantity() != Quantity::Dimensionless => Ok(ColumnTarget::Channel(ch, u)),
            _ => channel_target(header, ch, None),
        },
    }
}

/// Reader options.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// Column overrides (see [`CsvMapping`]).
    pub mapping: Option<CsvMapping>,
    /// Stop at the first bad row (yielding its error) instead of counting and going on.
    pub strict: bool,
    /// Field delimiter.
    pub delimiter: u8,
    /// Cell texts meaning "no value" (compared case-insensitively, after trimming). An empty
    /// cell always means "no value".
    pub null_tokens: Vec<String>,
    /// Numeric sentinels (raw, before unit conversion) meaning "no value".
    pub null_values: Vec<f64>,
    /// How many recent diagnostics to keep.
    pub max_diagnostics: usize,
    /// Longest line accepted, bytes, not counting its line terminator (`\n`, `\r` or `\r\n`);
    /// a line break inside a quoted field does not end the line, so this bounds the length of
    /// one CSV record. A longer one ends the reading with [`CsvError::LineTooLong`] (module
    /// docs, *Memory bound*). Default [`DEFAULT_MAX_LINE_BYTES`].
    pub max_line_bytes: usize,
}

/// Default [`CsvOptions::max_line_bytes`]: 64 KiB. Real rig CSV rows are below 1 KiB (a time
/// stamp and a few dozen numeric channels of ≤ 20 characters each; even a 200-column export is
/// ≈ 4 KiB), so 64 KiB leaves a factor ≥ 16 for wide exports and long headers, while the memory
/// one record can take stays bounded (the record and its field index: a few hundred KiB at
/// most, whatever the file).
pub const DEFAULT_MAX_LINE_BYTES: usize = 64 * 1024;

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            mapping: None,
            strict: false,
            delimiter: b',',
            null_tokens: ["nan", "null", "na", "n/a", "none"]
                .map(String::from)
                .to_vec(),
            null_values: vec![-9999.0, -999.25],
            max_diagnostics: 64,
            max_line_bytes: DEFAULT_MAX_LINE_BYTES,
        }
    }
}

/// Counts of everything read: `rows == rows_ok + rows_bad + rows_skipped`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CsvStats {
    /// Data rows read (excluding the header).
    pub rows: u64,
    /// Rows emitted with every cell usable.
    pub rows_ok: u64,
    /// Rows emitted with at least one bad cell (those channels invalid).
    pub rows_bad: u64,
    /// Rows not emitted (no usable time, wrong field count, unreadable).
    pub rows_skipped: u64,
    /// Channel cells that were empty or null (channel invalid).
    pub cells_null: u64,
    /// Cells that could not be parsed.
    pub cells_bad: u64,
}

/// The payload of the I/O error [`LineBound`] returns (turned into [`CsvError::LineTooLong`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("line {line}: line longer than {limit_bytes} bytes")]
struct LineTooLong {
    line: u64,
    limit_bytes: usize,
}

/// Where [`LineBound`] is in the CSV syntax: the states of `csv-core`'s reader (quote `"`,
/// doubled quotes, no escape, no comments) that decide whether a line break ends the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quoting {
    /// At the start of a field (or of a record): a `"` opens a quoted field.
    FieldStart,
    /// In an unquoted field: a `"` is literal.
    Unquoted,
    /// In a quoted field: line breaks and delimiters are part of the field.
    Quoted,
    /// Just after a `"` in a quoted field: `""` is a literal quote, anything else closes it.
    QuoteInQuoted,
}

/// A [`Read`] adapter under the `csv` reader that counts the bytes of the current record (since
/// the last line terminator outside quotes) and fails with [`LineTooLong`] when it would exceed
/// the limit. The bytes before the overflow are returned first, so every complete record
/// before the over-long one is parsed; then every read fails.
struct LineBound<R> {
    inner: R,
    limit: usize,
    delimiter: u8,
    state: Quoting,
    /// Bytes of the current record so far.
    len: usize,
    /// Physical line (1-based, counting `\n`) of the next byte.
    line: u64,
    /// Line on which the current record started.
    record_line: u64,
    /// Set once the limit was exceeded.
    failed: Option<LineTooLong>,
}

impl<R> LineBound<R> {
    fn new(inner: R, limit: usize, delimiter: u8) -> Self {
        Self {
            inner,
            limit,
            delimiter,
            state: Quoting::FieldStart,
            len: 0,
            line: 1,
            record_line: 1,
            failed: None,
        }
    }

    /// Account for one byte; `false` if it makes the record too long (the byte is not taken).
    fn take(&mut self, c: u8) -> bool {
        let term = c == b'\n' || c == b'\r';
        let ends_record = term && self.state != Quoting::Quoted;
        if ends_record {
            self.state = Quoting::FieldStart;
            self.len = 0;
        } else {
            if self.len == self.limit {
                self.failed = Some(LineTooLong {
                    line: self.record_line,
                    limit_bytes: self.limit,
                });
                return false;
            }
            if self.len == 0 {
                self.record_line = self.line;
            }
            self.len += 1;
            self.state = match self.state {
                Quoting::FieldStart if c == b'"' => Quoting::Quoted,
                Quoting::Quoted if c == b'"' => Quoting::QuoteInQuoted,
                Quoting::Quoted => Quoting::Quoted,
                Quoting::QuoteInQuoted if c == b'"' => Quoting::Quoted,
                _ if c == self.delimiter => Quoting::FieldStart,
                _ => Quoting::Unquoted,
            };
        }
        if c == b'\n' {
            self.line += 1;
        }
        true
    }

    fn error(e: LineTooLong) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::InvalidData, e)
    }
}

impl<R: Read> Read for LineBound<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if let Some(e) = self.failed {
            return Err(Self::error(e));
        }
        let n = self.inner.read(buf)?;
        for (i, &c) in buf[..n].iter().enumerate() {
            if !self.take(c) {
                return match (i, self.failed) {
                    (0, Some(e)) => Err(Self::error(e)),
                    _ => Ok(i),
                };
            }
        }
        Ok(n)
    }
}

#[derive(Debug, Clone)]
struct Column {
    index: usize,
    header: String,
    channel: Channel,
    unit: Unit,
}

/// Reads CSV surface data as an iterator of [`SurfaceSample`]s (seq from 0, `source_time_s`
/// from the time column, `receive_time_s` = `source_time_s`, valid bits per row).
///
/// Not strict: yields only `Ok` samples, except a fatal I/O error (yielded once, then the end).
/// Strict: the first problem is yielded as `Err` and ends the iteration.
pub struct CsvSurfaceReader<R> {
    rdr: ::csv::Reader<LineBound<R>>,
    opts: CsvOptions,
    headers: Vec<String>,
    time_index: usize,
    time_format: TimeFormat,
    columns: Vec<Column>,
    ignored: Vec<String>,
    origin: Option<OffsetDateTime>,
    seq: u64,
    record: ::csv::StringRecord,
    stats: CsvStats,
    diags: VecDeque<CsvError>,
    done: bool,
}

impl CsvSurfaceReader<BufReader<File>> {
    /// Open a CSV file.
    pub fn from_path(path: impl AsRef<Path>, opts: CsvOptions) -> Result<Self, CsvError> {
        let path = path.as_ref();
        let f = File::open(path).map_err(|e| CsvError::Csv {
            line: 0,
            message: format!("{}: {e}", path.display()),
        })?;
        Self::new(BufReader::new(f), opts)
    }
}

impl<R: Read> CsvSurfaceReader<R> {
    /// Read the header and resolve every column.
    pub fn new(inner: R, opts: CsvOptions) -> Result<Self, CsvError> {
        let mut rdr = ::csv::ReaderBuilder::new()
            .delimiter(opts.delimiter)
            .flexible(true)
            .trim(::csv::Trim::All)
            .from_reader(LineBound::new(inner, opts.max_line_bytes, opts.delimiter));
        let headers: Vec<String> = rdr
            .headers()
            .map_err(|e| CsvError::from_csv(&e))?
            .iter()
            .map(String::from)
            .collect();
        let mut time: Option<(usize, TimeFormat)> = None;
        let mut columns: Vec<Column> = Vec::new();
        let mut ignored = Vec::new();
        for (index, header) in headers.iter().enumerate() {
            let target = match opts.mapping.as_ref().and_then(|m| m.get(header)) {
                Some(t) => t,
                None => resolve_header(header)?,
            };
            match target {
                ColumnTarget::Time(fmt) => {
                    if let Some((first, _)) = time {
                        return Err(CsvError::DuplicateChannel {
                            channel: "time".into(),
                            first: headers[first].clone(),
                            second: header.clone(),
                        });
                    }
                    time = Some((index, fmt));
                }
                ColumnTarget::Channel(channel, unit) => {
                    if let Some(c) = columns.iter().find(|c| c.channel == channel) {
                        return Err(CsvError::DuplicateChannel {
                            channel: channel.name().into(),
                            first: c.header.clone(),
                            second: header.clone(),
                        });
                    }
                    columns.push(Column {
                        index,
                        header: header.clone(),
                        channel,
                        unit,
                    });
                }
                ColumnTarget::Ignore => ignored.push(header.clone()),
            }
        }
        let (time_index, time_format) = time.ok_or(CsvError::NoTimeColumn)?;
        Ok(Self {
            rdr,
            opts,
            headers,
            time_index,
            time_format,
            columns,
            ignored,
            origin: None,
            seq: 0,
            record: ::csv::StringRecord::new(),
            stats: CsvStats::default(),
            diags: VecDeque::new(),
            done: false,
        })
    }

    /// The channels read, with the column feeding each and its unit.
    pub fn channels(&self) -> Vec<(Channel, &str, Unit)> {
        self.columns
            .iter()
            .map(|c| (c.channel, c.header.as_str(), c.unit))
            .collect()
    }

    /// Header cells of the columns that are not used.
    pub fn ignored_columns(&self) -> &[String] {
        &self.ignored
    }

    /// The date-time of the first sample, when the time column is ISO 8601.
    pub fn time_origin(&self) -> Option<OffsetDateTime> {
        self.origin
    }

    /// Counts so far.
    pub fn stats(&self) -> &CsvStats {
        &self.stats
    }

    /// The most recent problems, oldest first (at most [`CsvOptions::max_diagnostics`]).
    pub fn diagnostics(&self) -> impl Iterator<Item = &CsvError> {
        self.diags.iter()
    }

    fn report(&mut self, e: CsvError) {
        log::debug!("CSV: {e}");
        push_bounded(&mut self.diags, self.opts.max_diagnostics, e);
    }

    /// The time column's header, clipped for a diagnostic.
    fn time_header(&self) -> String {
        self.headers
            .get(self.time_index)
            .map(|h| clip(h, HEADER_QUOTE_MAX))
            .unwrap_or_default()
    }

    fn is_null_token(&self, cell: &str) -> bool {
        cell.is_empty()
            || self
                .opts
                .null_tokens
                .iter()
                .any(|t| t.trim().eq_ignore_ascii_case(cell))
    }

    fn is_null_value(&self, v: f64) -> bool {
        self.opts
            .null_values
            .iter()
            .any(|&n| (v - n).abs() <= 1e-9 * n.abs().max(1.0))
    }

    fn parse_time(&mut self, cell: &str) -> Option<f64> {
        if self.time_format == TimeFormat::Auto {
            self.time_format = if parse_finite(cell).is_some() {
                TimeFormat::Seconds
            } else {
                TimeFormat::Iso8601
            };
        }
        match self.time_format {
            TimeFormat::Seconds | TimeFormat::Auto => parse_finite(cell),
            TimeFormat::Iso8601 => {
                let dt = parse_datetime(cell)?;
                let origin = *self.origin.get_or_insert(dt);
                Some((dt - origin).as_seconds_f64())
            }
        }
    }

    /// Turn the current record into a sample, or `Err` if the row must be skipped. Cell
    /// problems are pushed onto `problems`.
    fn convert(
        &mut self,
        line: u64,
        problems: &mut Vec<CsvError>,
    ) -> Result<SurfaceSample, CsvError> {
        if self.record.len() != self.headers.len() {
            return Err(CsvError::FieldCount {
                line,
                expected: self.headers.len(),
                found: self.record.len(),
            });
        }
        let record = std::mem::take(&mut self.record);
        let result = self.convert_record(&record, line, problems);
        self.record = record;
        result
    }

    fn convert_record(
        &mut self,
        record: &::csv::StringRecord,
        line: u64,
        problems: &mut Vec<CsvError>,
    ) -> Result<SurfaceSample, CsvError> {
        let tcell = record.get(self.time_index).unwrap_or("");
        if self.is_null_token(tcell) {
            return Err(CsvError::MissingTime {
                line,
                column: self.time_header(),
            });
        }
        let Some(t) = self.parse_time(tcell) else {
            let value = clip(tcell, QUOTE_MAX);
            return Err(CsvError::BadValue {
                line,
                column: self.time_header(),
                value,
            });
        };
        let mut update = ChannelUpdate::new();
        for c in &self.columns {
            let cell = record.get(c.index).unwrap_or("");
            if self.is_null_token(cell) {
                update.set_null(c.channel);
                self.stats.cells_null += 1;
                continue;
            }
            let raw = if c.channel == Channel::ToolOn {
                parse_flag(cell)
            } else {
                parse_finite(cell)
            };
            match raw {
                Some(v) if self.is_null_value(v) && c.channel != Channel::ToolOn => {
                    update.set_null(c.channel);
                    self.stats.cells_null += 1;
                }
                Some(v) => update.set(c.channel, c.unit.to_si(v)),
                None => {
                    update.set_null(c.channel);
                    self.stats.cells_bad += 1;
                    problems.push(CsvError::BadValue {
                        line,
                        column: clip(&c.header, HEADER_QUOTE_MAX),
                        value: clip(cell, QUOTE_MAX),
                    });
                }
            }
        }
        Ok(update.to_sample(self.seq, t, t))
    }
}

fn parse_finite(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

fn parse_flag(s: &str) -> Option<f64> {
    match s.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "on" | "yes" => Some(1.0),
        "0" | "false" | "off" | "no" => Some(0.0),
        other => parse_finite(other).filter(|v| *v == 0.0 || *v == 1.0),
    }
}

/// Parse an ISO 8601 / RFC 3339 date-time; without an offset, UTC.
pub fn parse_datetime(s: &str) -> Option<OffsetDateTime> {
    let s = s.trim();
    OffsetDateTime::parse(s, &Rfc3339)
        .or_else(|_| OffsetDateTime::parse(s, &Iso8601::DEFAULT))
        .ok()
        .or_else(|| {
            PrimitiveDateTime::parse(s, &Iso8601::DEFAULT)
                .ok()
                .map(|p| p.assume_utc())
        })
}

impl<R: Read> Iterator for CsvSurfaceReader<R> {
    type Item = Result<SurfaceSample, CsvError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            match self.rdr.read_record(&mut self.record) {
                Ok(false) => {
                    self.done = true;
                    return None;
                }
                Ok(true) => {}
                Err(e) => {
                    let err = CsvError::from_csv(&e);
                    self.stats.rows += 1;
                    self.stats.rows_skipped += 1;
                    if e.is_io_error() || self.opts.strict {
                        self.done = true;
                        return Some(Err(err));
                    }
                    self.report(err);
                    continue;
                }
            }
            let line = self.record.position().map_or(0, ::csv::Position::line);
            self.stats.rows += 1;
            let mut problems = Vec::new();
            match self.convert(line, &mut problems) {
                Ok(sample) => {
                    if let (true, Some(first)) = (self.opts.strict, problems.first()) {
                        self.stats.rows_bad += 1;
                        self.done = true;
                        return Some(Err(first.clone()));
                    }
                    if problems.is_empty() {
                        self.stats.rows_ok += 1;
                    } else {
                        self.stats.rows_bad += 1;
                    }
                    for p in problems {
                        self.report(p);
                    }
                    self.seq += 1;
                    return Some(Ok(sample));
                }
                Err(e) => {
                    self.stats.rows_skipped += 1;
                    if self.opts.strict {
                        self.done = true;
                        return Some(Err(e));
                    }
                    self.report(e);
                }
            }
        }
        None
    }
}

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

/// Writes [`SurfaceSample`]s as CSV in display units ([`WRITER_COLUMNS`]); invalid channels are
/// empty cells. [`CsvSurfaceReader`] reads the output back.
pub struct CsvSurfaceWriter<W: Write> {
    w: ::csv::Writer<W>,
    extra: usize,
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
        let mut w = ::csv::Writer::from_writer(inner);
        w.write_record(WRITER_COLUMNS.iter().chain(extra))
            .map_err(|e| CsvError::from_csv(&e))?;
        Ok(Self {
            w,
            extra: extra.len(),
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
        let row = [
            Some(s.source_time_s.to_string()),
            cell(Channel::SurfaceSpeed, rad_s_to_rpm),
            cell(Channel::SurfaceTorque, nm_to_knm),
            cell(Channel::HookLoad, n_to_kn),
            cell(Channel::Wob, n_to_kn),
            cell(Channel::BitDepth, |m| m),
            cell(Channel::FlowIn, |q| q / L_MIN),
            Channel::ToolOn.get(s).map(|v| (v as u8).to_string()),
        ];
        let extra = (0..self.extra).map(|i| extra.get(i).map(f64::to_string).unwrap_or_default());
        self.w
            .write_record(
                row.iter()
                    .map(|c| c.clone().unwrap_or_default())
                    .chain(extra),
            )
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

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::Channels;
    use std::f64::consts::PI;

    fn read(text: &str, opts: CsvOptions) -> (Vec<SurfaceSample>, CsvStats, Vec<String>) {
        let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
        let v: Vec<SurfaceSample> = r.by_ref().map(|s| s.unwrap()).collect();
        let d = r.diagnostics().map(|e| e.to_string()).collect();
        (v, *r.stats(), d)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    #[test]
    fn header_rule() {
        let cases: &[(&str, &str, Option<&str>)] = &[
            ("surface_rpm", "surface", Some("rpm")),
            ("rpm [rpm]", "rpm", Some("rpm")),
            ("torque_knm", "torque", Some("knm")),
            ("torque (kN.m)", "torque", Some("kN.m")),
            ("hookload_klbf", "hookload", Some("klbf")),
            ("flow_in_l_min", "flow_in", Some("l/min")),
            ("rop_m_h", "rop", Some("m/h")),
            ("bit_depth_m", "bit_depth", Some("m")),
            ("t_s", "t", Some("s")),
            ("tool_on", "tool_on", None),
            ("sensor_1", "sensor_1", None),
            (" Hook Load [KDN] ", "Hook Load", Some("KDN")),
        ];
        for &(h, name, unit) in cases {
            assert_eq!(
                split_header(h),
                (name.to_string(), unit.map(String::from)),
                "{h}"
            );
        }
        assert!(matches!(
            resolve_header("surface_rpm"),
            Ok(ColumnTarget::Channel(Channel::SurfaceSpeed, _))
        ));
        assert!(matches!(
            resolve_header("rpm"),
            Ok(ColumnTarget::Channel(Channel::SurfaceSpeed, _))
        ));
        assert_eq!(resolve_header("comment"), Ok(ColumnTarget::Ignore));
        assert_eq!(
            resolve_header("wob").unwrap_err().to_string(),
            "column `wob` (wob) has no unit; write e.g. `wob_<unit>` or `wob [<unit>]`"
        );
        assert_eq!(
            resolve_header("wob [kPa]").unwrap_err().to_string(),
            "column `wob [kPa]`: unit `kPa` measures pressure, expected force"
        );
    }

    #[test]
    fn reads_units_from_headers() {
        let text = "t_s,surface_rpm,torque (kN.m),hookload_klbf,wob [KDN],bit_depth_ft,flow_in_gpm,tool_on,comment\n\
                    0.0,60,10,100,2,1000,500,1,x\n\
                    0.5,,,,,,,0,y\n";
        let (v, st, d) = read(text, CsvOptions::default());
        assert!(d.is_empty(), "{d:?}");
        assert_eq!(v.len(), 2);
        let s = &v[0];
        assert_eq!(s.seq, 0);
        assert!(close(s.surface_speed_rad_s, 2.0 * PI));
        assert_eq!(s.surface_torque_nm, 10_000.0);
        assert!(close(s.hook_load_n, 444_822.161_526_05));
        assert_eq!(s.wob_n, 20_000.0);
        assert!(close(s.bit_depth_m, 304.8));
        assert!(close(s.flow_in_m3_s, 500.0 * 3.785_411_784e-3 / 60.0));
        assert_eq!((s.tool_on, s.valid), (1, Channels(Channels::ALL)));
        // Empty cells: invalid, NaN, never zero.
        let s = &v[1];
        assert_eq!((s.seq, s.source_time_s), (1, 0.5));
        assert_eq!(s.valid, Channels(Channels::TOOL));
        assert!(s.wob_n.is_nan() && s.surface_speed_rad_s.is_nan());
        assert_eq!(
            st,
            CsvStats {
                rows: 2,
                rows_ok: 2,
                cells_null: 6,
                ..CsvStats::default()
            }
        );
    }

    #[test]
    fn iso_time_relative_to_first_sample() {
        let text = "time,rpm\n\
                    2024-03-01T12:00:00.250Z,60\n\
                    2024-03-01T13:00:01.250+01:00,61\n\
                    2024-03-01T12:00:02.750Z,62\n";
        let mut r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
        let t: Vec<f64> = r.by_ref().map(|s| s.unwrap().source_time_s).collect();
        assert_eq!(t, vec![0.0, 1.0, 2.5]);
        let origin = r.time_origin().unwrap();
        assert_eq!(origin.unix_timestamp(), 1_709_294_400);
    }

    #[test]
    fn bad_rows_are_counted_and_reported() {
        let text = "t_s,surface_rpm,wob_kn\n\
                    0,60,10\n\
                    1,sixty,10\n\
                    ,60,10\n\
                    2,60\n\
                    3,-999.25,NaN\n\
                    x,1,1\n\
                    4,inf,1\n";
        let (v, st, d) = read(text, CsvOptions::default());
        assert_eq!(
            v.iter().map(|s| s.source_time_s).collect::<Vec<_>>(),
            vec![0.0, 1.0, 3.0, 4.0]
        );
        assert_eq!(
            v.iter().map(|s| s.seq).collect::<Vec<_>>(),
            vec![0, 1, 2, 3]
        );
        assert_eq!(v[1].valid, Channels(Channels::WOB));
        assert_eq!(v[2].valid, Channels(0));
        assert_eq!(
            st,
            CsvStats {
                rows: 7,
                rows_ok: 2,
                rows_bad: 2,
                rows_skipped: 3,
                cells_null: 2,
                cells_bad: 2
            }
        );
        assert_eq!(
            d,
            vec![
                "line 3, column `surface_rpm`: bad value `sixty`",
                "line 4, column `t_s`: no time value (row skipped)",
                "line 5: 2 fields, header has 3 (row skipped)",
                "line 7, column `t_s`: bad value `x`",
                "line 8, column `surface_rpm`: bad value `inf`",
            ]
        );
    }

    #[test]
    fn strict_mode_fails_on_first_error() {
        let text = "t_s,surface_rpm\n0,60\n1,bad\n2,60\n";
        let opts = CsvOptions {
            strict: true,
            ..CsvOptions::default()
        };
        let r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
        let v: Vec<_> = r.collect();
        assert_eq!(v.len(), 2);
        assert!(v[0].is_ok());
        assert_eq!(
            v[1].as_ref().unwrap_err().to_string(),
            "line 3, column `surface_rpm`: bad value `bad`"
        );
    }

    #[test]
    fn header_errors() {
        let e = |t: &str| {
            CsvSurfaceReader::new(t.as_bytes(), CsvOptions::default())
                .err()
                .unwrap()
        };
        assert_eq!(e("surface_rpm\n1\n"), CsvError::NoTimeColumn);
        assert!(matches!(
            e("t_s,wob_kn,wob [KDN]\n"),
            CsvError::DuplicateChannel { .. }
        ));
        assert!(matches!(e("t_s,t\n"), CsvError::DuplicateChannel { .. }));
        assert!(matches!(e("t_s,torque\n"), CsvError::MissingUnit { .. }));
    }

    #[test]
    fn mapping_file() {
        let toml = r#"
            [columns]
            "TIME" = { channel = "time", unit = "iso8601" }
            "Surface RPM" = { channel = "surface_speed", unit = "RPM" }
            "TQ" = { channel = "surface_torque", unit = "kft.lbf" }
            "WOB" = { channel = "wob", unit = "kkgf" }
            "rop_m_h" = { channel = "ignore" }
        "#;
        let mapping = CsvMapping::from_toml_str(toml).unwrap();
        let text = "time,surface rpm,tq,wob,rop_m_h,hookload_kn\n\
                    2024-03-01T00:00:00Z,120,1,10,5,500\n";
        let opts = CsvOptions {
            mapping: Some(mapping),
            ..CsvOptions::default()
        };
        let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
        assert_eq!(r.ignored_columns(), ["rop_m_h".to_string()]);
        let s = r.next().unwrap().unwrap();
        assert!(close(s.surface_speed_rad_s, 4.0 * PI));
        assert!(close(s.surface_torque_nm, 1_355.817_948_331_4));
        assert!(close(s.wob_n, 98_066.5));
        assert_eq!(s.hook_load_n, 500_000.0);

        let bad = "[columns]\nX = { channel = \"warp_drive\", unit = \"kN\" }\n";
        assert_eq!(
            CsvMapping::from_toml_str(bad).unwrap_err().to_string(),
            "mapping file: column `X`: unknown channel `warp_drive`"
        );
        let bad = "[columns]\nX = { channel = \"wob\", unit = \"rpm\" }\n";
        assert!(matches!(
            CsvMapping::from_toml_str(bad),
            Err(CsvError::Unit { .. })
        ));
        assert!(matches!(
            CsvMapping::from_toml_str("columns = 3"),
            Err(CsvError::Mapping { .. })
        ));
    }

    #[test]
    fn writer_round_trip() {
        let mut samples = Vec::new();
        for i in 0..50u64 {
            let mut u = ChannelUpdate::new();
            let x = i as f64;
            if i % 3 != 0 {
                u.set(Channel::SurfaceSpeed, 0.1 * x + 1.0 / 3.0);
            }
            if i % 4 != 1 {
                u.set(Channel::SurfaceTorque, 1234.5678 * x);
            }
            u.set(Channel::HookLoad, 1.0e6 + x * PI);
            if i % 5 != 2 {
                u.set(Channel::Wob, 5.0e4 * x.sin());
            }
            u.set(Channel::BitDepth, 2500.0 + x * 0.01);
            if i % 7 != 3 {
                u.set(Channel::FlowIn, 0.04 + x * 1e-4);
            }
            if i % 2 == 0 {
                u.set(Channel::ToolOn, (i % 4 == 0) as u8 as f64);
            }
            samples.push(u.to_sample(i, 0.01 * x + 100.0, 0.01 * x + 100.0));
        }
        let mut buf = Vec::new();
        write_samples(&mut buf, &samples).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with(
            "t_s,surface_rpm,surface_torque_knm,hookload_kn,wob_kn,bit_depth_m,flow_in_l_min,tool_on\n"
        ));
        let (back, st, d) = read(&text, CsvOptions::default());
        assert!(d.is_empty(), "{d:?}");
        assert_eq!(st.rows_ok, 50);
        assert_eq!(back.len(), samples.len());
        for (a, b) in samples.iter().zip(&back) {
            assert_eq!((a.seq, a.valid, a.tool_on), (b.seq, b.valid, b.tool_on));
            assert_eq!(a.source_time_s, b.source_time_s);
            for ch in Channel::ALL {
                match (ch.get(a), ch.get(b)) {
                    (Some(x), Some(y)) => {
                        assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{ch}")
                    }
                    (None, None) => {}
                    other => panic!("{ch}: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn fixture_header_units() {
        let text = include_str!("../../tests/data/surface_header_units.csv");
        let (v, st, d) = read(text, CsvOptions::default());
        assert_eq!(v.len(), 3);
        assert!(close(v[0].hook_load_n, 152.0 * 9_806.65));
        assert_eq!(v[1].source_time_s, 1.0);
        assert!(!v[1].valid.has(Channels::TORQUE));
        assert!(!v[2].valid.has(Channels::SPEED)); // -999.25 sentinel
        assert!(!v[2].valid.has(Channels::WOB)); // `bad`
        assert_eq!(
            st,
            CsvStats {
                rows: 3,
                rows_ok: 2,
                rows_bad: 1,
                cells_null: 2,
                cells_bad: 1,
                ..CsvStats::default()
            }
        );
        assert_eq!(d, vec!["line 4, column `WOB (kkgf)`: bad value `bad`"]);
    }

    #[test]
    fn fixture_mnemonics_with_mapping_file() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
        let mapping = CsvMapping::from_path(format!("{dir}/surface_mnemonics.toml")).unwrap();
        let opts = CsvOptions {
            mapping: Some(mapping),
            strict: true,
            ..CsvOptions::default()
        };
        let r = CsvSurfaceReader::from_path(format!("{dir}/surface_mnemonics.csv"), opts).unwrap();
        let v: Vec<SurfaceSample> = r.map(|s| s.unwrap()).collect();
        assert_eq!(v.len(), 2);
        assert!(close(v[0].surface_speed_rad_s, 3.0 * PI));
        assert!(close(v[0].surface_torque_nm, 15.0 * 1_355.817_948_331_4));
        assert!(close(v[0].hook_load_n, 300.0 * 4_448.221_615_260_5));
        assert!(close(v[1].bit_depth_m, 8000.5 * 0.3048));
        assert!(close(v[1].flow_in_m3_s, 600.0 * 3.785_411_784e-3 / 60.0));
        assert_eq!(v[1].valid.0, Channels::ALL & !Channels::TOOL);
    }

    fn with_limit(limit: usize) -> CsvOptions {
        CsvOptions {
            max_line_bytes: limit,
            ..CsvOptions::default()
        }
    }

    #[test]
    fn line_at_the_limit_is_accepted_one_byte_over_is_fatal() {
        let header = "t_s,surface_rpm,comment";
        let row = |len: usize| {
            let mut r = String::from("1,60,");
            r.push_str(&"x".repeat(len - r.len()));
            r
        };
        let limit = 100;
        for (term, n) in [("\n", 1), ("\r\n", 2), ("", 0)] {
            // At the limit (the terminator not counted): read, also at the end of the file.
            let text = format!("{header}\n0,60,a\n{}{term}", row(limit));
            let (v, st, d) = read(&text, with_limit(limit));
            assert!(d.is_empty(), "{d:?}");
            assert_eq!((v.len(), st.rows_ok), (2, 2), "terminator {term:?}");

            // One byte over: the row before it is read, then one error, then the end.
            let text = format!("{header}\n0,60,a\n{}{term}2,60,b\n", row(limit + 1));
            let mut r = CsvSurfaceReader::new(text.as_bytes(), with_limit(limit)).unwrap();
            assert_eq!(r.next().unwrap().unwrap().source_time_s, 0.0);
            let e = r.next().unwrap().unwrap_err();
            assert_eq!(
                e,
                CsvError::LineTooLong {
                    line: 3,
                    limit_bytes: limit
                }
            );
            assert_eq!(
                e.to_string(),
                "line 3: line longer than the limit of 100 bytes; the rest of the file is not read"
            );
            assert!(r.next().is_none());
            assert_eq!(
                *r.stats(),
                CsvStats {
                    rows: 2,
                    rows_ok: 1,
                    rows_skipped: 1,
                    ..CsvStats::default()
                },
                "terminator {term:?} ({n} bytes)"
            );
        }
        // Strict mode: the same error.
        let text = format!("{header}\n{}\n", row(limit + 1));
        let opts = CsvOptions {
            strict: true,
            ..with_limit(limit)
        };
        let v: Vec<_> = CsvSurfaceReader::new(text.as_bytes(), opts)
            .unwrap()
            .collect();
        assert_eq!(
            v,
            vec![Err(CsvError::LineTooLong {
                line: 2,
                limit_bytes: limit
            })]
        );
        // An over-long header.
        let text = format!("t_s,{}\n0\n", "c".repeat(limit));
        assert_eq!(
            CsvSurfaceReader::new(text.as_bytes(), with_limit(limit)).err(),
            Some(CsvError::LineTooLong {
                line: 1,
                limit_bytes: limit
            })
        );
    }

    #[test]
    fn quoted_line_breaks_do_not_end_the_line() {
        // A quoted field with line breaks is one record: its bytes count together, and the
        // error names the line on which the record starts.
        let limit = 40;
        let field = format!("\"{}\"", "ab\n".repeat(12)); // 38 bytes
        let ok = format!("t_s,comment\n0,{field}\n1,\"say \"\"hi\"\"\"\n");
        let (v, st, d) = read(&ok, with_limit(limit));
        assert!(d.is_empty(), "{d:?}");
        assert_eq!((v.len(), st.rows_ok), (2, 2));
        let long = format!("t_s,comment\n0,\"{}\"\n1,x\n", "ab\n".repeat(13));
        let mut r = CsvSurfaceReader::new(long.as_bytes(), with_limit(limit)).unwrap();
        assert_eq!(
            r.next(),
            Some(Err(CsvError::LineTooLong {
                line: 2,
                limit_bytes: limit
            }))
        );
        // A stray quote inside an unquoted field is literal (as for the csv crate): the line
        // ends at its line break.
        let text = format!("t_s,comment\n0,a\"b\n{}", "1,x\n".repeat(100));
        let (v, st, _) = read(&text, with_limit(limit));
        assert_eq!((v.len(), st.rows_ok, st.rows_skipped), (101, 101, 0));
    }

    /// A header, a 10 MB line (`7777…`) and a short last line, generated as read; counts the
    /// bytes taken from it.
    struct LongLine {
        header: &'static [u8],
        pos: usize,
    }

    const LONG: usize = 10_000_000;

    impl Read for LongLine {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let end = self.header.len() + LONG;
            let tail = b"\n2,60\n";
            let mut n = 0;
            for b in buf.iter_mut() {
                *b = match self.pos {
                    p if p < self.header.len() => self.header[p],
                    p if p < end => b'7',
                    p if p < end + tail.len() => tail[p - end],
                    _ => break,
                };
                self.pos += 1;
                n += 1;
            }
            Ok(n)
        }
    }

    #[test]
    fn a_10_mb_line_fails_fast_with_bounded_memory() {
        // Without the bound the csv crate would buffer the whole line (10 MB here, without end
        // in general). With it the reader stops after reading at most the limit and one read
        // buffer of the line: that is all it can have buffered.
        let src = LongLine {
            header: b"t_s,surface_rpm\n0,60\n1,",
            pos: 0,
        };
        let mut r = CsvSurfaceReader::new(src, CsvOptions::default()).unwrap();
        assert!(r.next().unwrap().is_ok());
        assert_eq!(
            r.next(),
            Some(Err(CsvError::LineTooLong {
                line: 3,
                limit_bytes: DEFAULT_MAX_LINE_BYTES
            }))
        );
        assert!(r.next().is_none());
        let taken = r.rdr.get_ref().inner.pos;
        assert!(
            taken <= DEFAULT_MAX_LINE_BYTES + 64 * 1024,
            "read {taken} bytes of a 10 MB line"
        );
        assert_eq!((r.stats().rows, r.stats().rows_skipped), (2, 1));
    }

    #[test]
    fn datetime_forms() {
        assert!(parse_datetime("2024-03-01T12:00:00.250Z").is_some());
        assert!(parse_datetime("2024-03-01T12:00:00+02:00").is_some());
        assert!(parse_datetime("2024-03-01T12:00:00").is_some());
        assert!(parse_datetime("yesterday").is_none());
    }
}

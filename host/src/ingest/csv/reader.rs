//! The CSV surface reader ([`CsvSurfaceReader`]): header → columns, rows → [`SurfaceSample`]s
//! in SI (null tokens, bad cells, skipped rows and their diagnostics, strict mode, the time
//! column in seconds or ISO 8601), counted in [`CsvStats`].

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use drilltwin_shared::SurfaceSample;
use time::format_description::well_known::{Iso8601, Rfc3339};
use time::{OffsetDateTime, PrimitiveDateTime};

use super::super::units::Unit;
use super::super::{Channel, ChannelUpdate, clip, push_bounded};

use super::*;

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

#[derive(Debug, Clone)]
pub(super) struct Column {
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
    pub(super) rdr: ::csv::Reader<LineBound<R>>,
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
    reported: u64,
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
            reported: 0,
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

    /// Problems met so far (every one that went into [`Self::diagnostics`], also those the
    /// bound has dropped since): the newest `problems_reported() - n` diagnostics are the ones
    /// met since the count was `n` (as far as the bound kept them).
    pub fn problems_reported(&self) -> u64 {
        self.reported
    }

    fn report(&mut self, e: CsvError) {
        log::debug!("CSV: {e}");
        self.reported += 1;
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

pub(super) fn parse_finite(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

pub(super) fn parse_flag(s: &str) -> Option<f64> {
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

//! The CSV surface reader ([`CsvSurfaceReader`]): the delimiter (given or sniffed from the
//! header line), header → columns (with an optional units row under the header), rows →
//! [`SurfaceSample`]s in SI (null tokens, bad cells, skipped rows and their diagnostics, strict
//! mode, the time column as a number in a time unit or ISO 8601, time going back), counted in
//! [`CsvStats`] and per column ([`CsvSurfaceReader::column_counts`]).

use std::collections::VecDeque;
use std::fs::File;
use std::io::{BufReader, Chain, Cursor, Read};
use std::path::Path;

use drilltwin_shared::SurfaceSample;
use time::format_description::well_known::{Iso8601, Rfc3339};
use time::{OffsetDateTime, PrimitiveDateTime};

use super::super::las::LasRecords;
use super::super::units::{Quantity, Unit, parse_unit};
use super::super::{Channel, ChannelUpdate, InputFormat, clip, push_bounded};

use super::*;

/// Reader options.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvOptions {
    /// Column overrides (see [`CsvMapping`]).
    pub mapping: Option<CsvMapping>,
    /// Stop at the first bad row (yielding its error) instead of counting and going on.
    pub strict: bool,
    /// Field delimiter; `None`: sniffed from the header line (the most frequent of `,`, `;` and
    /// tab outside quotes; `,` when none occurs). With a delimiter other than `,` a decimal
    /// comma is accepted in numbers (`12,5` = 12.5), as European spreadsheet exports write them.
    pub delimiter: Option<u8>,
    /// What to do with rows whose time is before the previous row's ([`TimeBack`]).
    pub time_back: TimeBack,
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
            delimiter: None,
            time_back: TimeBack::Skip,
            null_tokens: ["nan", "null", "na", "n/a", "none"]
                .map(String::from)
                .to_vec(),
            null_values: vec![-9999.0, -999.25],
            max_diagnostics: 64,
            max_line_bytes: DEFAULT_MAX_LINE_BYTES,
        }
    }
}

/// What the reader does with a row whose time is before the previous row's (a logger restart,
/// a clock reset, two files appended).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimeBack {
    /// Pass the rows on as they are: the source's time gate drops them (counted as "backwards
    /// time") until the time passes the last good row's again. Warned with the line number
    /// where each such run starts.
    #[default]
    Skip,
    /// Start a new segment: from that row on, times are shifted so that the row follows the
    /// previous one by the last positive time step; every later row keeps its spacing. Warned
    /// with the line number and the shift.
    Segment,
}

impl std::str::FromStr for TimeBack {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "skip" => Ok(Self::Skip),
            "segment" => Ok(Self::Segment),
            _ => Err(format!("unknown --time-back {s:?}: use skip or segment")),
        }
    }
}

/// Null and bad cells of one channel column ([`CsvSurfaceReader::column_counts`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnCounts {
    /// Header text of the column (with the unit of a units row, if there was one).
    pub header: String,
    /// The channel it feeds.
    pub channel: Channel,
    /// Cells that were empty or a null token / sentinel.
    pub null: u64,
    /// Cells that could not be parsed.
    pub bad: u64,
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
    null: u64,
    bad: u64,
}

/// The input with the header line read ahead (for sniffing) and put back in front.
type Ahead<R> = Chain<Cursor<Vec<u8>>, R>;

/// Where the reader's records come from: CSV text, the `~A` lines of a LAS file, or records a
/// whole-document parser made (a WITSML log). Each record carries its file line as its
/// position, so every diagnostic names the line of the file it came from.
pub(crate) enum Records<R> {
    /// CSV (the `csv` crate under the line guard).
    Csv(::csv::Reader<LineBound<Ahead<R>>>),
    /// LAS `~A` data lines, read one at a time.
    Las(LasRecords<R>),
    /// Records already parsed (a WITSML `<logData>`).
    Parsed(std::vec::IntoIter<::csv::StringRecord>),
}

/// The head of a table of rig data, whatever its format: the column names as written (for the
/// mapping file) and with their units (`NAME [unit]`, for the column rule), and, for formats
/// that name their index, the time column and how it is written.
pub(crate) struct TableHead {
    /// The format.
    pub(crate) format: InputFormat,
    /// What the format's own header said ([`CsvSurfaceReader::format_note`]).
    pub(crate) note: String,
    /// Column names as written (LAS / WITSML: the mnemonics).
    pub(crate) raw_headers: Vec<String>,
    /// Column names with their units.
    pub(crate) headers: Vec<String>,
    /// The index column and its time format, when the format names it.
    pub(crate) index: Option<(usize, TimeFormat)>,
    /// CSV: the delimiter (LAS: b' ', WITSML: b',').
    pub(crate) delimiter: u8,
    /// Whether `12,5` reads as 12.5.
    pub(crate) decimal_comma: bool,
    /// CSV: whether a units row was read.
    pub(crate) units_row: bool,
}

/// A record that could not be read: the error, and whether it ends the file (I/O, a line
/// over the limit) or only skips the row.
type RecordError = (CsvError, bool);

impl<R: Read> Records<R> {
    /// Read the next record into `rec`; `Ok(false)` at the end.
    fn read(&mut self, rec: &mut ::csv::StringRecord) -> Result<bool, RecordError> {
        match self {
            Records::Csv(r) => r
                .read_record(rec)
                .map_err(|e| (CsvError::from_csv(&e), e.is_io_error())),
            Records::Las(r) => r.read(rec),
            Records::Parsed(it) => Ok(it.next().map(|r| *rec = r).is_some()),
        }
    }
}

/// Time-going-back bookkeeping ([`TimeBack`]).
#[derive(Debug, Clone, Copy, Default)]
struct TimeTrack {
    /// Time of the last row that did not go back (shifted), s.
    last: Option<f64>,
    /// The last positive time step, s.
    step: f64,
    /// Shift added to every row from the current segment on, s.
    offset: f64,
    /// In a run of rows that go back (skip mode).
    going_back: bool,
    /// Rows that went back (skip mode) or started a new segment (segment mode).
    rows: u64,
}

/// Reads CSV surface data as an iterator of [`SurfaceSample`]s (seq from 0, `source_time_s`
/// from the time column, `receive_time_s` = `source_time_s`, valid bits per row).
///
/// Not strict: yields only `Ok` samples, except a fatal I/O error (yielded once, then the end).
/// Strict: the first problem is yielded as `Err` and ends the iteration.
pub struct CsvSurfaceReader<R> {
    pub(super) rdr: Records<R>,
    opts: CsvOptions,
    format: InputFormat,
    format_note: String,
    delimiter: u8,
    decimal_comma: bool,
    units_row: bool,
    pending: Option<Result<::csv::StringRecord, RecordError>>,
    time_track: TimeTrack,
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
    /// Read the header (and a units row under it, if there is one) and resolve every column.
    pub fn new(mut inner: R, opts: CsvOptions) -> Result<Self, CsvError> {
        let head = read_first_line(&mut inner, opts.max_line_bytes).map_err(|e| CsvError::Csv {
            line: 1,
            message: e.to_string(),
        })?;
        let delimiter = opts.delimiter.unwrap_or_else(|| sniff_delimiter(&head));
        let mut rdr = ::csv::ReaderBuilder::new()
            .delimiter(delimiter)
            .flexible(true)
            .trim(::csv::Trim::All)
            .from_reader(LineBound::new(
                Cursor::new(head).chain(inner),
                opts.max_line_bytes,
                delimiter,
            ));
        let raw_headers: Vec<String> = rdr
            .headers()
            .map_err(|e| CsvError::from_csv(&e))?
            .iter()
            .map(String::from)
            .collect();
        let mut first = ::csv::StringRecord::new();
        let pending = match rdr.read_record(&mut first) {
            Ok(true) => Some(Ok(first)),
            Ok(false) => None,
            Err(e) => Some(Err((CsvError::from_csv(&e), e.is_io_error()))),
        };
        let decimal_comma = delimiter != b',';
        let units = match &pending {
            Some(Ok(r)) if is_units_row(r, decimal_comma) => Some(r.clone()),
            _ => None,
        };
        let mut headers = raw_headers.clone();
        if let Some(u) = &units {
            for (h, cell) in headers.iter_mut().zip(u.iter()) {
                *h = with_unit_of_row(h, cell)?;
            }
        }
        let head = TableHead {
            format: InputFormat::Csv,
            note: String::new(),
            raw_headers,
            headers,
            index: None,
            delimiter,
            decimal_comma,
            units_row: units.is_some(),
        };
        Self::assemble(
            Records::Csv(rdr),
            head,
            if units.is_some() { None } else { pending },
            opts,
        )
    }

    /// The reader over `rdr` with the columns of `head` resolved by the column rule (or the
    /// mapping); `pending` is a record read ahead.
    pub(crate) fn assemble(
        rdr: Records<R>,
        head: TableHead,
        pending: Option<Result<::csv::StringRecord, RecordError>>,
        opts: CsvOptions,
    ) -> Result<Self, CsvError> {
        let TableHead {
            format,
            note,
            raw_headers,
            headers,
            index,
            delimiter,
            decimal_comma,
            units_row,
        } = head;
        let mut time: Option<(usize, TimeFormat)> = index;
        let mut columns: Vec<Column> = Vec::new();
        let mut ignored = Vec::new();
        for (index, header) in headers.iter().enumerate() {
            if time.is_some_and(|(i, _)| i == index) {
                // The log's own index (LAS: the first curve; WITSML: `indexCurve`).
                continue;
            }
            let mapped = opts
                .mapping
                .as_ref()
                .and_then(|m| m.get(&raw_headers[index]).or_else(|| m.get(header)));
            let target = match mapped {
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
                        null: 0,
                        bad: 0,
                    });
                }
                ColumnTarget::Ignore => ignored.push(header.clone()),
            }
        }
        let (time_index, time_format) = time.ok_or(CsvError::NoTimeColumn)?;
        Ok(Self {
            rdr,
            opts,
            format,
            format_note: note,
            delimiter,
            decimal_comma,
            units_row,
            pending,
            time_track: TimeTrack::default(),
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

    /// The file format read.
    pub fn format(&self) -> InputFormat {
        self.format
    }

    /// What the format's own header said (LAS: version, wrap, NULL, STRT/STOP/STEP; WITSML:
    /// the log's name, index type and null value); empty for CSV.
    pub fn format_note(&self) -> &str {
        &self.format_note
    }

    /// The field delimiter in use (given, or sniffed from the header line).
    pub fn delimiter(&self) -> u8 {
        self.delimiter
    }

    /// Whether the line under the header was a units row (read as the columns' units, not as
    /// data).
    pub fn has_units_row(&self) -> bool {
        self.units_row
    }

    /// The time column's header and how its values are read (`Auto` until the first value).
    pub fn time_column(&self) -> (&str, TimeFormat) {
        (
            self.headers.get(self.time_index).map_or("", String::as_str),
            self.time_format,
        )
    }

    /// Null and bad cells per channel column so far.
    pub fn column_counts(&self) -> Vec<ColumnCounts> {
        self.columns
            .iter()
            .map(|c| ColumnCounts {
                header: c.header.clone(),
                channel: c.channel,
                null: c.null,
                bad: c.bad,
            })
            .collect()
    }

    /// Rows whose time went back (skip mode: passed on for the time gate to drop; segment mode:
    /// the rows that started a new segment).
    pub fn time_back_rows(&self) -> u64 {
        self.time_track.rows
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
            self.time_format = if parse_number(cell, self.decimal_comma).is_some() {
                TimeFormat::Number {
                    seconds_per_unit: 1.0,
                }
            } else {
                TimeFormat::Iso8601
            };
        }
        match self.time_format {
            TimeFormat::Number { seconds_per_unit } => {
                parse_number(cell, self.decimal_comma).map(|v| v * seconds_per_unit)
            }
            TimeFormat::Auto => parse_number(cell, self.decimal_comma),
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
        let t = self.track_time(t, line);
        let mut update = ChannelUpdate::new();
        for i in 0..self.columns.len() {
            let (index, channel, unit) = {
                let c = &self.columns[i];
                (c.index, c.channel, c.unit)
            };
            let cell = record.get(index).unwrap_or("");
            if self.is_null_token(cell) {
                update.set_null(channel);
                self.stats.cells_null += 1;
                self.columns[i].null += 1;
                continue;
            }
            let raw = if channel == Channel::ToolOn {
                parse_flag(cell)
            } else {
                parse_number(cell, self.decimal_comma)
            };
            match raw {
                Some(v) if self.is_null_value(v) && channel != Channel::ToolOn => {
                    update.set_null(channel);
                    self.stats.cells_null += 1;
                    self.columns[i].null += 1;
                }
                Some(v) => update.set(channel, unit.to_si(v)),
                None => {
                    update.set_null(channel);
                    self.stats.cells_bad += 1;
                    self.columns[i].bad += 1;
                    problems.push(CsvError::BadValue {
                        line,
                        column: clip(&self.columns[i].header, HEADER_QUOTE_MAX),
                        value: clip(cell, QUOTE_MAX),
                    });
                }
            }
        }
        Ok(update.to_sample(self.seq, t, t))
    }

    /// Apply [`CsvOptions::time_back`] to the row time `t` (s) of line `line`: the time to use.
    fn track_time(&mut self, t: f64, line: u64) -> f64 {
        let tr = &mut self.time_track;
        let shifted = t + tr.offset;
        let Some(last) = tr.last else {
            tr.last = Some(shifted);
            return shifted;
        };
        if shifted >= last {
            if shifted > last {
                tr.step = shifted - last;
            }
            tr.going_back = false;
            tr.last = Some(shifted);
            return shifted;
        }
        let back_s = last - shifted;
        match self.opts.time_back {
            TimeBack::Skip => {
                tr.rows += 1;
                let first = !tr.going_back;
                tr.going_back = true;
                if first {
                    self.report(CsvError::TimeBack {
                        line,
                        back_s,
                        until_s: last - self.time_track.offset,
                        shift_s: None,
                    });
                }
                shifted
            }
            TimeBack::Segment => {
                tr.rows += 1;
                let shift = back_s + tr.step;
                tr.offset += shift;
                let t_new = shifted + shift;
                tr.last = Some(t_new);
                self.report(CsvError::TimeBack {
                    line,
                    back_s,
                    until_s: last - self.time_track.offset + shift,
                    shift_s: Some(self.time_track.offset),
                });
                t_new
            }
        }
    }
}

pub(super) fn parse_finite(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// A finite number; with `decimal_comma`, one `,` and no `.` reads as a decimal point.
pub(super) fn parse_number(s: &str, decimal_comma: bool) -> Option<f64> {
    let s = s.trim();
    if decimal_comma && !s.contains('.') && s.matches(',').count() == 1 {
        return parse_finite(&s.replace(',', "."));
    }
    parse_finite(s)
}

/// The first line of `inner` (with its terminator), at most `limit + 2` bytes (a longer line is
/// left to [`LineBound`] to refuse). Read byte by byte: it is one line, and nothing past it is
/// consumed.
fn read_first_line<R: Read>(inner: &mut R, limit: usize) -> std::io::Result<Vec<u8>> {
    let mut line = Vec::new();
    let mut b = [0u8; 1];
    while line.len() < limit.saturating_add(2) {
        match inner.read(&mut b) {
            Ok(0) => break,
            Ok(_) => {
                line.push(b[0]);
                if b[0] == b'\n' {
                    break;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(line)
}

/// The delimiter of a header line: the most frequent of `,`, `;`, tab outside double quotes
/// (`,` on a tie or when none occurs).
pub fn sniff_delimiter(header: &[u8]) -> u8 {
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for &c in header {
        match c {
            b'"' => quoted = !quoted,
            b',' if !quoted => counts[0] += 1,
            b';' if !quoted => counts[1] += 1,
            b'\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let mut best = (b',', counts[0]);
    for (d, n) in [(b';', counts[1]), (b'\t', counts[2])] {
        if n > best.1 {
            best = (d, n);
        }
    }
    best.0
}

/// A units-row cell without the brackets or parentheses some exports put around it.
fn strip_brackets(cell: &str) -> &str {
    cell.strip_prefix('[')
        .and_then(|c| c.strip_suffix(']'))
        .or_else(|| cell.strip_prefix('(').and_then(|c| c.strip_suffix(')')))
        .unwrap_or(cell)
}

/// Whether the first row under the header is a units row: no cell is a number or a date-time,
/// and at least one cell is a unit of a physical quantity (`rpm`, `kN.m`, `klbf`, `m` …).
fn is_units_row(record: &::csv::StringRecord, decimal_comma: bool) -> bool {
    let mut physical = false;
    for cell in record.iter().map(str::trim).filter(|c| !c.is_empty()) {
        if parse_number(cell, decimal_comma).is_some() || parse_datetime(cell).is_some() {
            return false;
        }
        let cell = strip_brackets(cell);
        if parse_unit(cell).is_ok_and(|u| u.quantity != Quantity::Dimensionless) {
            physical = true;
        }
    }
    physical
}

/// The header `h` with the unit of its units-row cell: `RPM` + `rpm` → `RPM [rpm]`. A cell that
/// is no unit (`date`, `hh:mm:ss`, empty) leaves the header as it is; a header that carries its
/// own unit must agree with the row.
fn with_unit_of_row(h: &str, cell: &str) -> Result<String, CsvError> {
    let cell = strip_brackets(cell.trim()).trim();
    let Ok(row_unit) = parse_unit(cell) else {
        return Ok(h.to_string());
    };
    if cell.is_empty() || row_unit.quantity == Quantity::Dimensionless {
        return Ok(h.to_string());
    }
    match split_header(h) {
        (_, Some(own)) => match parse_unit(&own) {
            Ok(u) if u.quantity == row_unit.quantity && u.factor == row_unit.factor => {
                Ok(h.to_string())
            }
            _ => Err(CsvError::UnitsRowDisagrees {
                column: h.to_string(),
                row_unit: cell.to_string(),
            }),
        },
        (name, None) => Ok(format!("{name} [{cell}]")),
    }
}

pub(super) fn parse_flag(s: &str) -> Option<f64> {
    match s.trim().to_ascii_lowercase().as_str() {
        "1" | "true" | "on" | "yes" => Some(1.0),
        "0" | "false" | "off" | "no" => Some(0.0),
        other => parse_finite(other).filter(|v| *v == 0.0 || *v == 1.0),
    }
}

/// Parse an ISO 8601 / RFC 3339 date-time; without an offset, UTC. The date and the time may
/// be separated by a space instead of `T` (`2024-03-01 12:00:00.250`, as spreadsheets and EDR
/// exports write them), and the date may use `/` (`2024/03/01`).
pub fn parse_datetime(s: &str) -> Option<OffsetDateTime> {
    let s = s.trim();
    let b = s.as_bytes();
    let normalised;
    let s = if b.len() > 11
        && b[..4].iter().all(u8::is_ascii_digit)
        && matches!(b[4], b'-' | b'/')
        && b[7] == b[4]
        && (b[10] == b' ' || b[4] == b'/')
    {
        let mut t = s.replacen('/', "-", 2);
        if t.as_bytes()[10] == b' ' {
            t.replace_range(10..11, "T");
        }
        // A space before the offset (`12:00:00 +01:00`, `12:00:00 Z`) is dropped too.
        normalised = t
            .replacen(" +", "+", 1)
            .replacen(" -", "-", 1)
            .replacen(" Z", "Z", 1);
        normalised.as_str()
    } else {
        s
    };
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
            let read = match self.pending.take() {
                Some(Ok(r)) => {
                    self.record = r;
                    Ok(true)
                }
                Some(Err(e)) => Err(e),
                None => self.rdr.read(&mut self.record),
            };
            match read {
                Ok(false) => {
                    self.done = true;
                    return None;
                }
                Ok(true) => {}
                Err((err, fatal)) => {
                    self.stats.rows += 1;
                    self.stats.rows_skipped += 1;
                    if fatal || self.opts.strict {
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

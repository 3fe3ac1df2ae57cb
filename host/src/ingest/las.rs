//! LAS 2.0 time-indexed logs (Canadian Well Logging Society, *LAS Version 2.0*, 1992): the
//! header sections parsed into the columns of the one tabular reader
//! ([`super::csv::CsvSurfaceReader`]), the `~A` lines handed to it one at a time.
//!
//! # What is read
//!
//! * `~Version`: `VERS` 2.0 (1.2 is read the same way; 3.0 is refused: its data sections are
//!   another syntax) and `WRAP NO`. `WRAP YES` (one time step's values spread over several
//!   lines) is refused with what to export instead.
//! * `~Well`: `NULL` (added to the null values, counted as null per column as the CSV reader
//!   counts them), `STRT`, `STOP`, `STEP` (shown in the start table; the data's own index is
//!   what is used).
//! * `~Curve`: one line per column, `MNEM.UNIT  API CODE : DESCRIPTION`. The mnemonic and unit
//!   go through the CSV column rule as the header `MNEM [UNIT]` (the alias table
//!   [`super::Channel::from_name`], the unit table [`super::units`]), and a `--mapping` file
//!   matches the mnemonic. The first curve is the index (LAS 2.0): it must be time — a time
//!   unit (`S`, `MS`, `MIN`, `H`: numbers converted to seconds), no unit (numbers in seconds or
//!   ISO 8601 date-times), or a date-time pattern as the unit (`YYYY-MM-DDTHH:MM:SS`,
//!   `DD/MM/YYYY-HH:MM:SS`, `MM/DD/YYYY HH:MM:SS`; fields `YYYY` `YY` `MM` `DD` `HH` `MM` `SS`,
//!   seconds may carry a fraction). A depth index (`M`, `FT`) is refused: the twin needs a
//!   time-indexed log.
//! * `~Parameter`, `~Other` and any other section before `~A` are skipped.
//! * `~A`: space- (or tab-) delimited values, one time step per line, as many as curves. A
//!   date-time index written with a space between date and time (`2024-03-01 12:00:00`) is
//!   read as one value. `#` lines and blank lines are skipped.
//!
//! Errors name the line, the curve (its `MNEM [UNIT]`) and the value as the CSV reader's do; a
//! structural problem (a missing section, `WRAP YES`, a depth index) is a
//! [`CsvError::Format`] naming the line.
//!
//! # Memory bound
//!
//! Lines are read one at a time, each at most [`CsvOptions::max_line_bytes`]: a longer header
//! line ends the reading; a longer `~A` line is skipped (counted, warned with its line) and the
//! next line read, since in LAS a line break always ends a line. At most [`MAX_CURVES`] curves.

use std::io::{BufRead, BufReader, Read};

use super::InputFormat;
use super::csv::parse_datetime;
use super::csv::{CsvError, CsvOptions, CsvSurfaceReader, Records, TableHead, TimeFormat};
use super::units::{Quantity, parse_unit};

/// Most curves a LAS file may declare (a wide EDR export has a few hundred).
pub const MAX_CURVES: usize = 1024;

/// A LAS file as a reader of surface samples (the module docs say what is read).
pub fn reader<R: Read>(inner: R, mut opts: CsvOptions) -> Result<CsvSurfaceReader<R>, CsvError> {
    let limit = opts.max_line_bytes;
    let mut inner = BufReader::new(inner);
    let head = read_header(&mut inner, limit)?;
    if let Some(null) = head.null {
        opts.null_values.push(null);
    }
    let (index_mnem, index_unit, _) = &head.curves[0];
    let (fmt, pattern) = index_format(index_mnem, index_unit, head.curves_line)?;
    let raw_headers: Vec<String> = head.curves.iter().map(|c| c.0.clone()).collect();
    let headers: Vec<String> = head
        .curves
        .iter()
        .map(|(m, u, _)| {
            if u.is_empty() {
                m.clone()
            } else {
                format!("{m} [{u}]")
            }
        })
        .collect();
    let note = head.note();
    let records = LasRecords {
        inner,
        line: head.data_line,
        curves: head.curves.len(),
        limit,
        pattern,
        buf: Vec::new(),
        done: false,
    };
    CsvSurfaceReader::assemble(
        Records::Las(records),
        TableHead {
            format: InputFormat::Las,
            note,
            raw_headers,
            headers,
            index: Some((0, fmt)),
            delimiter: b' ',
            decimal_comma: false,
            units_row: false,
        },
        None,
        opts,
    )
}

/// What the header sections said.
#[derive(Debug, Default)]
struct LasHeader {
    version: String,
    /// Lines of `VERS` and `WRAP`.
    version_line: u64,
    wrap_line: u64,
    wrap: String,
    null: Option<f64>,
    null_text: Option<String>,
    strt: Option<String>,
    stop: Option<String>,
    step: Option<String>,
    /// (mnemonic, unit, line).
    curves: Vec<(String, String, u64)>,
    /// Line of the `~C` section head.
    curves_line: u64,
    /// Line of the `~A` section head.
    data_line: u64,
}

impl LasHeader {
    fn note(&self) -> String {
        let mut s = format!("LAS {}, WRAP {}", self.version, self.wrap);
        if let Some(n) = &self.null_text {
            s.push_str(&format!(", NULL {n}"));
        }
        for (k, v) in [
            ("STRT", &self.strt),
            ("STOP", &self.stop),
            ("STEP", &self.step),
        ] {
            if let Some(v) = v {
                s.push_str(&format!(", {k} {v}"));
            }
        }
        s.push_str(&format!(
            "; {} curves, data from line {}",
            self.curves.len(),
            self.data_line + 1
        ));
        s
    }
}

fn err(line: u64, message: impl Into<String>) -> CsvError {
    CsvError::format(InputFormat::Las, line, message)
}

/// Read the sections up to and including the `~A` line.
fn read_header<R: BufRead>(r: &mut R, limit: usize) -> Result<LasHeader, CsvError> {
    let mut h = LasHeader::default();
    let mut section: Option<char> = None;
    let mut seen = [false; 3]; // ~V, ~W, ~C
    let mut buf = Vec::new();
    let mut line = 0u64;
    loop {
        line += 1;
        let long = read_line(r, &mut buf, limit).map_err(|e| err(line, e.to_string()))?;
        let Some(long) = long else {
            return Err(err(
                line - 1,
                if section.is_none() {
                    "no LAS sections (a LAS file starts with `~Version`)".to_string()
                } else {
                    "no `~A` (data) section".to_string()
                },
            ));
        };
        if long {
            return Err(err(
                line,
                format!("header line longer than the limit of {limit} bytes"),
            ));
        }
        let text = std::str::from_utf8(&buf)
            .map_err(|_| err(line, "not UTF-8 text"))?
            .trim();
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        if let Some(rest) = text.strip_prefix('~') {
            let c = rest.chars().next().map(|c| c.to_ascii_uppercase());
            match c {
                Some('A') => {
                    h.data_line = line;
                    break;
                }
                Some('V') => seen[0] = true,
                Some('W') => seen[1] = true,
                Some('C') => {
                    seen[2] = true;
                    h.curves_line = line;
                }
                _ => {}
            }
            section = c.or(Some(' '));
            continue;
        }
        let Some(sec) = section else {
            return Err(err(
                line,
                format!(
                    "text before the first section: `{}` (a LAS file starts with `~Version`)",
                    super::clip(text, 48)
                ),
            ));
        };
        if !matches!(sec, 'V' | 'W' | 'C') {
            continue; // ~Parameter, ~Other, …
        }
        let (mnem, unit, value) = split_line(text).ok_or_else(|| {
            err(
                line,
                format!(
                    "`{}`: not a header line (`MNEM.UNIT  VALUE : DESCRIPTION`)",
                    super::clip(text, 48)
                ),
            )
        })?;
        let key = mnem.to_ascii_uppercase();
        match (sec, key.as_str()) {
            ('V', "VERS") => {
                h.version = value.to_string();
                h.version_line = line;
            }
            ('V', "WRAP") => {
                h.wrap = value.to_ascii_uppercase();
                h.wrap_line = line;
            }
            ('W', "NULL") => {
                h.null_text = Some(value.to_string());
                h.null = Some(
                    value
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            err(
                                line,
                                format!("NULL value `{}` is not a number", super::clip(value, 48)),
                            )
                        })?,
                );
            }
            ('W', "STRT") => h.strt = Some(join_unit(value, unit)),
            ('W', "STOP") => h.stop = Some(join_unit(value, unit)),
            ('W', "STEP") => h.step = Some(join_unit(value, unit)),
            ('C', _) => {
                if h.curves.len() == MAX_CURVES {
                    return Err(err(line, format!("more than {MAX_CURVES} curves")));
                }
                if mnem.is_empty() {
                    return Err(err(line, "a curve without a mnemonic"));
                }
                h.curves.push((mnem.to_string(), unit.to_string(), line));
            }
            _ => {}
        }
    }
    if !seen[0] {
        return Err(err(h.data_line, "no `~Version` section before `~A`"));
    }
    let vers = h.version.parse::<f64>().ok();
    match vers {
        Some(v) if (v - 2.0).abs() < 1e-9 || (v - 1.2).abs() < 1e-9 => {}
        Some(v) if v >= 3.0 => {
            return Err(err(
                h.version_line,
                format!(
                    "VERS {}: LAS 3.0 is not read (its data sections have another syntax); export LAS 2.0",
                    h.version
                ),
            ));
        }
        _ => {
            return Err(err(
                if h.version_line == 0 {
                    h.data_line
                } else {
                    h.version_line
                },
                format!(
                    "VERS `{}`: not a LAS version read here (2.0 or 1.2)",
                    super::clip(&h.version, 48)
                ),
            ));
        }
    }
    match h.wrap.as_str() {
        "NO" => {}
        "YES" => {
            return Err(err(
                h.wrap_line,
                "WRAP YES (one time step's values wrapped over several lines) is not read; export with WRAP NO (one line per time step)",
            ));
        }
        "" => h.wrap = "NO (not stated)".into(),
        w => {
            return Err(err(
                h.wrap_line,
                format!("WRAP `{}`: expected YES or NO", super::clip(w, 48)),
            ));
        }
    }
    if !seen[2] || h.curves.is_empty() {
        return Err(err(h.data_line, "no curves (`~Curve` section) before `~A`"));
    }
    Ok(h)
}

fn join_unit(value: &str, unit: &str) -> String {
    if unit.is_empty() {
        value.to_string()
    } else {
        format!("{value} {unit}")
    }
}

/// Split a header line `MNEM.UNIT  VALUE : DESCRIPTION` into (mnemonic, unit, value). The unit
/// runs from the first `.` to the first white space (a date-time pattern unit holds colons:
/// `DD/MM/YYYY-HH:MM:SS`); the description starts at the last `:`
/// that is not inside a time (`12:00:00`: digits on both sides).
fn split_line(text: &str) -> Option<(&str, &str, &str)> {
    let dot = text.find('.')?;
    let mnem = text[..dot].trim();
    let rest = &text[dot + 1..];
    let unit_end = rest.find(char::is_whitespace).unwrap_or(rest.len());
    // `MNEM.UNIT: DESCRIPTION` (no space before the colon): the colon is not the unit's.
    let unit_end = if rest[..unit_end].ends_with(':') {
        unit_end - 1
    } else {
        unit_end
    };
    let unit = &rest[..unit_end];
    let rest = &rest[unit_end..];
    let b = rest.as_bytes();
    let colon = (0..b.len()).rev().find(|&i| {
        b[i] == b':'
            && !(i > 0 && b[i - 1].is_ascii_digit() && b.get(i + 1).is_some_and(u8::is_ascii_digit))
    });
    let value = colon.map_or(rest, |i| &rest[..i]).trim();
    Some((mnem, unit, value))
}

/// How the index curve is written, from its unit.
fn index_format(
    mnem: &str,
    unit: &str,
    line: u64,
) -> Result<(TimeFormat, Option<DatePattern>), CsvError> {
    let u = unit.trim();
    if u.is_empty()
        || ["datetime", "date_time", "iso8601", "iso", "utc"]
            .contains(&u.to_ascii_lowercase().as_str())
    {
        return Ok((TimeFormat::Auto, None));
    }
    if let Some(p) = DatePattern::parse(u) {
        return Ok((TimeFormat::Iso8601, Some(p)));
    }
    match parse_unit(u) {
        Ok(unit) if unit.quantity == Quantity::Time => Ok((
            TimeFormat::Number {
                seconds_per_unit: unit.factor,
            },
            None,
        )),
        Ok(unit) if unit.quantity == Quantity::Length => Err(err(
            line,
            format!(
                "the index curve `{mnem}` is in `{u}`: a depth-indexed log; the twin needs a time-indexed log (index in s, ms, min, h or date-times)"
            ),
        )),
        _ => Err(err(
            line,
            format!(
                "the index curve `{mnem}` has the unit `{}`: not a time unit (s, ms, min, h), a date-time pattern (YYYY-MM-DDTHH:MM:SS, DD/MM/YYYY-HH:MM:SS) or empty",
                super::clip(u, 48)
            ),
        )),
    }
}

/// A date-time pattern written as the index curve's unit (`DD/MM/YYYY-HH:MM:SS`): index cells
/// in it are rewritten to ISO 8601 for the reader.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DatePattern {
    parts: Vec<Part>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Part {
    /// A numeric field: which one (0 year, 1 month, 2 day, 3 hour, 4 minute, 5 second) and
    /// its width in digits.
    Field(usize, usize),
    /// A literal separator.
    Lit(char),
}

impl DatePattern {
    /// Parse a pattern; `None` unless it has a year, month, day, hour and minute field.
    fn parse(unit: &str) -> Option<DatePattern> {
        let u: Vec<char> = unit.to_ascii_uppercase().chars().collect();
        let mut parts = Vec::new();
        let mut seen = [false; 6];
        let mut i = 0;
        while i < u.len() {
            let c = u[i];
            let run = u[i..].iter().take_while(|&&x| x == c).count();
            let field = match (c, run) {
                ('Y', 4 | 2) => Some(0),
                ('M', 2) if !seen[1] && !seen[3] => Some(1),
                ('M', 2) if seen[3] => Some(4),
                ('D', 2) => Some(2),
                ('H', 2) => Some(3),
                ('S', 2) => Some(5),
                _ => None,
            };
            match field {
                Some(f) if !seen[f] => {
                    seen[f] = true;
                    parts.push(Part::Field(f, run));
                    i += run;
                }
                Some(_) => return None,
                None if matches!(c, '/' | '-' | ':' | '.' | ' ' | 'T') && run == 1 => {
                    parts.push(Part::Lit(c));
                    i += 1;
                }
                None => return None,
            }
        }
        seen[..5]
            .iter()
            .all(|&s| s)
            .then_some(DatePattern { parts })
    }

    /// The cell as ISO 8601 (`YYYY-MM-DDTHH:MM:SS[.fff]`), or `None` if it does not fit.
    fn to_iso(&self, cell: &str) -> Option<String> {
        let b = cell.as_bytes();
        let mut v = [0u32; 6];
        let mut frac = "";
        let mut at = 0;
        for (k, p) in self.parts.iter().enumerate() {
            match *p {
                Part::Lit(c) => {
                    let got = *b.get(at)?;
                    if !(got == c as u8 || (c == 'T' && got == b't')) {
                        return None;
                    }
                    at += 1;
                }
                Part::Field(f, w) => {
                    let digits = b.get(at..at + w)?;
                    if !digits.iter().all(u8::is_ascii_digit) {
                        return None;
                    }
                    v[f] = std::str::from_utf8(digits).ok()?.parse().ok()?;
                    at += w;
                    if f == 0 && w == 2 {
                        v[0] += 2000;
                    }
                    if f == 5
                        && !matches!(self.parts.get(k + 1), Some(Part::Lit('.')))
                        && b.get(at) == Some(&b'.')
                    {
                        let n = b[at + 1..]
                            .iter()
                            .take_while(|c| c.is_ascii_digit())
                            .count();
                        frac = &cell[at..at + 1 + n];
                        at += 1 + n;
                    }
                }
            }
        }
        (at == b.len()).then(|| {
            format!(
                "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}{frac}",
                v[0], v[1], v[2], v[3], v[4], v[5]
            )
        })
    }
}

/// The `~A` lines of a LAS file, one record per line ([`Records::Las`]).
pub(crate) struct LasRecords<R> {
    inner: BufReader<R>,
    /// Line number of the last line read.
    line: u64,
    curves: usize,
    limit: usize,
    pattern: Option<DatePattern>,
    buf: Vec<u8>,
    done: bool,
}

impl<R: Read> LasRecords<R> {
    /// The next data line as a record (its position the file line); `Err((e, fatal))` for a
    /// line that is skipped (not fatal) or ends the file (fatal).
    pub(crate) fn read(&mut self, rec: &mut ::csv::StringRecord) -> Result<bool, (CsvError, bool)> {
        while !self.done {
            self.line += 1;
            let line = self.line;
            let long = match read_line(&mut self.inner, &mut self.buf, self.limit) {
                Ok(Some(long)) => long,
                Ok(None) => {
                    self.done = true;
                    return Ok(false);
                }
                Err(e) => {
                    self.done = true;
                    return Err((err(line, e.to_string()), true));
                }
            };
            if long {
                return Err((
                    err(
                        line,
                        format!(
                            "line longer than the limit of {} bytes (skipped)",
                            self.limit
                        ),
                    ),
                    false,
                ));
            }
            let Ok(text) = std::str::from_utf8(&self.buf) else {
                return Err((err(line, "not UTF-8 text (line skipped)"), false));
            };
            let text = text.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            if text.starts_with('~') {
                self.done = true;
                return Err((
                    err(
                        line,
                        "a section after `~A` (LAS 2.0: `~A` is the last section); the rest is not read",
                    ),
                    true,
                ));
            }
            rec.clear();
            let mut tokens = text.split_ascii_whitespace();
            let n = text.split_ascii_whitespace().count();
            let first = if n == self.curves + 1 {
                // A date-time index with a space between date and time.
                match (tokens.next(), tokens.next()) {
                    (Some(a), Some(b)) => {
                        let joined = format!("{a} {b}");
                        if parse_datetime(&joined).is_some()
                            || self
                                .pattern
                                .as_ref()
                                .is_some_and(|p| p.to_iso(&joined).is_some())
                        {
                            Some(joined)
                        } else {
                            rec.push_field(a);
                            rec.push_field(b);
                            None
                        }
                    }
                    _ => None,
                }
            } else {
                None
            };
            if let Some(f) = first {
                rec.push_field(&self.index_cell(&f));
            } else if rec.is_empty()
                && let Some(t) = tokens.next()
            {
                rec.push_field(&self.index_cell(t));
            }
            for t in tokens {
                rec.push_field(t);
            }
            let mut pos = ::csv::Position::new();
            pos.set_line(line);
            rec.set_position(Some(pos));
            return Ok(true);
        }
        Ok(false)
    }

    /// The index cell, rewritten to ISO 8601 when the index unit is a date-time pattern and the
    /// cell fits it as a valid date-time (a cell that does not is left as written, for the
    /// reader to report).
    fn index_cell(&self, cell: &str) -> String {
        match &self.pattern {
            Some(p) => p
                .to_iso(cell)
                .filter(|iso| parse_datetime(iso).is_some())
                .unwrap_or_else(|| cell.to_string()),
            None => cell.to_string(),
        }
    }
}

/// Read one line into `buf` without its terminator (`\n` or `\r\n`), keeping at most `limit`
/// bytes (the rest of a longer line is consumed, not kept). `Ok(None)` at the end of the input,
/// else `Ok(Some(longer_than_limit))`.
fn read_line<R: BufRead>(
    r: &mut R,
    buf: &mut Vec<u8>,
    limit: usize,
) -> std::io::Result<Option<bool>> {
    buf.clear();
    let mut any = false;
    let mut long = false;
    loop {
        let avail = match r.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if avail.is_empty() {
            return Ok(any.then_some(long));
        }
        any = true;
        let nl = avail.iter().position(|&c| c == b'\n');
        let chunk = &avail[..nl.unwrap_or(avail.len())];
        let room = limit.saturating_sub(buf.len());
        if chunk.len() > room {
            long = true;
            buf.extend_from_slice(&chunk[..room]);
        } else {
            buf.extend_from_slice(chunk);
        }
        let used = nl.map_or(avail.len(), |i| i + 1);
        r.consume(used);
        if nl.is_some() {
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
            return Ok(Some(long));
        }
    }
}

#[cfg(test)]
mod tests;

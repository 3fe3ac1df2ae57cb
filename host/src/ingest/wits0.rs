//! WITS Level 0: a streaming parser (rig feed → [`Frame`] → partial [`SurfaceSample`] update)
//! and a writer (sample → frame), see `shared/notes/RIG-DATA.md` §3.1.
//!
//! A frame is `&&`, then data lines `RRII<value>` (2-digit record, 2-digit item, ASCII value),
//! then `!!`, each line ended by CR LF or LF. The parser is incremental: [`Wits0Parser::feed`]
//! takes byte chunks split anywhere (TCP reads, stdin, file blocks) and yields each frame as
//! soon as its `!!` line is complete. [`Wits0Reader`] wraps any [`Read`].
//!
//! Robustness rules:
//! * Item codes are mapped to channels with units by an [`ItemMap`] (default
//!   [`ItemMap::record01_metric`]); values are converted to SI once, here. Unmapped items are
//!   counted and ignored (their values may be text, e.g. a well name).
//! * A configurable null sentinel (default `-9999`, `-999.25`) marks the channel invalid — never
//!   zero. So does an empty or non-numeric value of a mapped item (counted as malformed).
//! * Malformed input never stops the parser and is never turned into a value: every kind is
//!   counted in [`Wits0Stats`], and the most recent [`Wits0Config::max_diagnostics`]
//!   diagnostics (with line numbers) are kept; memory stays bounded whatever the input (a line is
//!   buffered up to [`Wits0Config::max_line_len`] bytes only).
//! * A frame without `!!` before the next `&&` (or before the end of the stream) is discarded
//!   whole, as is a frame longer than [`Wits0Config::max_frame_lines`]. A frame whose lines are
//!   partly malformed is kept with the good lines (and [`Frame::bad_lines`] says how many were
//!   not).
//! * Pason's `1984PASON/EDR` header lines (and any other configured
//!   [`Wits0Config::header_lines`]) are counted and ignored, inside or outside a frame.
//!
//! Not handled here: the Pason keep-alive handshake (sending `&&\r\n0111-9999\r\n!!\r\n` every
//! 30 s) belongs to the TCP client; DATE/TIME items (0105/0106) are not decoded — the caller
//! stamps frames with its own clock.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::io::{self, Read, Write};

use drilltwin_shared::SurfaceSample;
use thiserror::Error;

use super::units::{Unit, UnitError, parse_unit_for};
use super::{Channel, ChannelUpdate, clip, push_bounded};

/// How many bytes of an offending line a diagnostic quotes.
const QUOTE_MAX: usize = 48;

/// One entry of an [`ItemMap`]: WITS item code → channel, with the unit the feed sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ItemMapping {
    /// Item code `RRII` as a number (`0108` → 108).
    pub code: u16,
    /// The channel the item feeds.
    pub channel: Channel,
    /// The unit of the value on the wire.
    pub unit: Unit,
}

/// Error building an [`ItemMap`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ItemMapError {
    /// The item code is not a 4-digit code (0000–9999).
    #[error("item code {code} is not a 4-digit WITS code")]
    BadCode {
        /// The code given.
        code: u16,
    },
    /// The unit string is unknown or measures another quantity than the channel.
    #[error("item {code:04} ({channel}): {source}")]
    Unit {
        /// The item code.
        code: u16,
        /// The channel it was mapped to.
        channel: Channel,
        /// The unit problem.
        source: UnitError,
    },
}

/// Mapping from WITS item code to channel and unit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ItemMap {
    entries: Vec<ItemMapping>,
}

impl ItemMap {
    /// A map with no entries.
    pub fn empty() -> Self {
        Self::default()
    }

    fn preset(table: &[(u16, Channel, &str)]) -> Self {
        let mut m = Self::empty();
        for &(code, channel, unit) in table {
            // The preset tables are constant and covered by tests; a failure here is a bug in
            // the table, reported by leaving the entry out rather than panicking.
            if let Err(e) = m.insert(code, channel, unit) {
                log::error!("WITS0 preset table: {e}");
            }
        }
        m
    }

    /// Record 01 (general time-based), metric units: 0108 bit depth `M`, 0110 hole depth `M`,
    /// 0113 ROP `M/HR`, 0114 hook load `KDN`, 0116 WOB `KDN`, 0118 torque `KNM`, 0120 speed `RPM`,
    /// 0121 standpipe pressure `KPA`, 0130 flow in `L/M`.
    pub fn record01_metric() -> Self {
        Self::preset(&[
            (108, Channel::BitDepth, "M"),
            (110, Channel::HoleDepth, "M"),
            (113, Channel::Rop, "M/HR"),
            (114, Channel::HookLoad, "KDN"),
            (116, Channel::Wob, "KDN"),
            (118, Channel::SurfaceTorque, "KNM"),
            (120, Channel::SurfaceSpeed, "RPM"),
            (121, Channel::StandpipePressure, "KPA"),
            (130, Channel::FlowIn, "L/M"),
        ])
    }

    /// Record 01, FPS units: the same items in `F`, `F/HR`, `KLB`, `KFLB`, `RPM`, `PSI`, `GPM`.
    pub fn record01_fps() -> Self {
        Self::preset(&[
            (108, Channel::BitDepth, "F"),
            (110, Channel::HoleDepth, "F"),
            (113, Channel::Rop, "F/HR"),
            (114, Channel::HookLoad, "KLB"),
            (116, Channel::Wob, "KLB"),
            (118, Channel::SurfaceTorque, "KFLB"),
            (120, Channel::SurfaceSpeed, "RPM"),
            (121, Channel::StandpipePressure, "PSI"),
            (130, Channel::FlowIn, "GPM"),
        ])
    }

    /// Map `code` to `channel` in `unit` (replacing any earlier mapping of `code`). The unit
    /// must measure the channel's quantity.
    pub fn insert(&mut self, code: u16, channel: Channel, unit: &str) -> Result<(), ItemMapError> {
        if code > 9999 {
            return Err(ItemMapError::BadCode { code });
        }
        let unit =
            parse_unit_for(unit, channel.quantity()).map_err(|source| ItemMapError::Unit {
                code,
                channel,
                source,
            })?;
        let m = ItemMapping {
            code,
            channel,
            unit,
        };
        match self.entries.iter_mut().find(|e| e.code == code) {
            Some(e) => *e = m,
            None => self.entries.push(m),
        }
        Ok(())
    }

    /// The mapping of `code`, if any.
    pub fn get(&self, code: u16) -> Option<&ItemMapping> {
        self.entries.iter().find(|e| e.code == code)
    }

    /// All entries, in insertion order.
    pub fn entries(&self) -> &[ItemMapping] {
        &self.entries
    }
}

/// Parser configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Wits0Config {
    /// Item code → channel and unit.
    pub items: ItemMap,
    /// Raw values (before unit conversion) that mean "no measurement".
    pub nulls: Vec<f64>,
    /// Whole lines (trimmed, compared case-insensitively) that are vendor headers: counted and
    /// ignored.
    pub header_lines: Vec<String>,
    /// Longest accepted line, bytes, without its line ending.
    pub max_line_len: usize,
    /// Most lines accepted between `&&` and `!!`.
    pub max_frame_lines: usize,
    /// How many recent diagnostics to keep.
    pub max_diagnostics: usize,
}

impl Default for Wits0Config {
    fn default() -> Self {
        Self {
            items: ItemMap::record01_metric(),
            nulls: vec![-9999.0, -999.25],
            header_lines: vec!["1984PASON/EDR".to_string()],
            max_line_len: 256,
            max_frame_lines: 512,
            max_diagnostics: 64,
        }
    }
}

/// Something malformed in the stream. Never fatal: counted in [`Wits0Stats`] and kept (the most
/// recent ones) as a diagnostic.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Wits0Error {
    /// A data line inside a frame does not start with a 4-digit item code.
    #[error("line {line}: bad item code in `{text}`")]
    BadCode {
        /// Line number (1-based).
        line: u64,
        /// The line (clipped).
        text: String,
    },
    /// A mapped item's value is not a finite number.
    #[error("line {line}: item {code:04}: value `{value}` is not a finite number")]
    NonNumeric {
        /// Line number.
        line: u64,
        /// Item code.
        code: u16,
        /// The value (clipped).
        value: String,
    },
    /// A mapped item has no value.
    #[error("line {line}: item {code:04}: empty value")]
    EmptyValue {
        /// Line number.
        line: u64,
        /// Item code.
        code: u16,
    },
    /// A data line or a `!!` outside a frame.
    #[error("line {line}: `{text}` outside a frame")]
    OutsideFrame {
        /// Line number.
        line: u64,
        /// The line (clipped).
        text: String,
    },
    /// A line longer than the limit (its content was dropped unread).
    #[error("line {line}: longer than {max} bytes")]
    OversizeLine {
        /// Line number.
        line: u64,
        /// The limit.
        max: usize,
    },
    /// A frame with no `!!` before the next `&&` (or the end of the stream); discarded.
    #[error("line {line}: frame opened at line {start} has no `!!` (discarded)")]
    UnterminatedFrame {
        /// Line where the problem was seen (the next `&&`, or the last line).
        line: u64,
        /// Line of the frame's `&&`.
        start: u64,
    },
    /// A frame with more lines than the limit; discarded.
    #[error("line {line}: frame opened at line {start} exceeds {max} lines (discarded)")]
    OversizeFrame {
        /// Line where the limit was crossed.
        line: u64,
        /// Line of the frame's `&&`.
        start: u64,
        /// The limit.
        max: usize,
    },
}

impl Wits0Error {
    /// The line number the diagnostic refers to.
    pub fn line(&self) -> u64 {
        match self {
            Wits0Error::BadCode { line, .. }
            | Wits0Error::NonNumeric { line, .. }
            | Wits0Error::EmptyValue { line, .. }
            | Wits0Error::OutsideFrame { line, .. }
            | Wits0Error::OversizeLine { line, .. }
            | Wits0Error::UnterminatedFrame { line, .. }
            | Wits0Error::OversizeFrame { line, .. } => *line,
        }
    }
}

/// Counts of everything the parser has seen: every line and every frame lands in exactly one
/// bucket of each family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Wits0Stats {
    /// Lines seen (ended by LF, or the unterminated last line at [`Wits0Parser::finish`]).
    pub lines: u64,
    /// Blank lines (ignored).
    pub lines_blank: u64,
    /// Vendor header lines (ignored).
    pub lines_header: u64,
    /// `&&` / `!!` lines that opened / closed a frame.
    pub lines_delimiter: u64,
    /// Data lines of a mapped item whose number was used (in emitted frames).
    pub items_mapped: u64,
    /// Data lines of a mapped item with a null sentinel, channel marked invalid (in emitted
    /// frames).
    pub values_null: u64,
    /// Data lines of an unmapped item, ignored (in emitted frames).
    pub items_unmapped: u64,
    /// Well-formed data lines lost with their frame (unterminated, or over the line limit).
    pub lines_discarded: u64,
    /// Malformed: bad item code.
    pub lines_bad_code: u64,
    /// Malformed: non-numeric (or non-finite) value of a mapped item.
    pub lines_non_numeric: u64,
    /// Malformed: empty value of a mapped item.
    pub lines_empty_value: u64,
    /// Malformed: data (or `!!`) outside a frame.
    pub lines_outside_frame: u64,
    /// Malformed: line over the length limit.
    pub lines_oversize: u64,
    /// Frames emitted.
    pub frames_ok: u64,
    /// Frames emitted that had at least one malformed line (a subset of `frames_ok`).
    pub frames_with_bad_lines: u64,
    /// Malformed frames: no `!!` before the next `&&` or the end of the stream.
    pub frames_unterminated: u64,
    /// Malformed frames: over the line limit.
    pub frames_oversize: u64,
}

impl Wits0Stats {
    /// Sum of the per-line buckets; equals [`Wits0Stats::lines`] once no frame is open (after
    /// [`Wits0Parser::finish`], or between frames): every line is accounted for exactly once.
    pub fn lines_accounted(&self) -> u64 {
        self.lines_blank
            + self.lines_header
            + self.lines_delimiter
            + self.items_mapped
            + self.values_null
            + self.items_unmapped
            + self.lines_discarded
            + self.lines_malformed()
    }
    /// Malformed lines, all kinds.
    pub fn lines_malformed(&self) -> u64 {
        self.lines_bad_code
            + self.lines_non_numeric
            + self.lines_empty_value
            + self.lines_outside_frame
            + self.lines_oversize
    }
    /// Malformed (discarded) frames, all kinds.
    pub fn frames_malformed(&self) -> u64 {
        self.frames_unterminated + self.frames_oversize
    }
}

/// One complete frame: a partial update of the surface channels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Line number of the `&&`.
    pub start_line: u64,
    /// Line number of the `!!`.
    pub end_line: u64,
    /// The channels this frame mentions (SI).
    pub update: ChannelUpdate,
    /// Mapped items whose value was used.
    pub items_mapped: u32,
    /// Mapped items carrying a null sentinel.
    pub nulls: u32,
    /// Unmapped items (ignored).
    pub items_unmapped: u32,
    /// Malformed lines inside this frame (their channels are marked invalid).
    pub bad_lines: u32,
}

impl Frame {
    /// A fresh sample from this frame alone (see [`ChannelUpdate::to_sample`]).
    pub fn to_sample(&self, seq: u64, source_time_s: f64, receive_time_s: f64) -> SurfaceSample {
        self.update.to_sample(seq, source_time_s, receive_time_s)
    }
}

#[derive(Debug, Clone)]
struct OpenFrame {
    start_line: u64,
    lines: usize,
    oversize: bool,
    frame: Frame,
}

/// Incremental WITS0 parser. Feed it bytes; it hands back complete frames.
#[derive(Debug, Clone)]
pub struct Wits0Parser {
    cfg: Wits0Config,
    line: Vec<u8>,
    line_overflow: bool,
    /// Number of the line being assembled (1-based).
    line_no: u64,
    open: Option<OpenFrame>,
    stats: Wits0Stats,
    diags: VecDeque<Wits0Error>,
}

impl Default for Wits0Parser {
    fn default() -> Self {
        Self::new(Wits0Config::default())
    }
}

impl Wits0Parser {
    /// A parser with the given configuration.
    pub fn new(cfg: Wits0Config) -> Self {
        Self {
            line: Vec::with_capacity(cfg.max_line_len.saturating_add(1).min(4096)),
            cfg,
            line_overflow: false,
            line_no: 1,
            open: None,
            stats: Wits0Stats::default(),
            diags: VecDeque::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &Wits0Config {
        &self.cfg
    }

    /// Counts so far.
    pub fn stats(&self) -> &Wits0Stats {
        &self.stats
    }

    /// The most recent diagnostics, oldest first (at most [`Wits0Config::max_diagnostics`]).
    pub fn diagnostics(&self) -> impl Iterator<Item = &Wits0Error> {
        self.diags.iter()
    }

    /// Take the kept diagnostics (e.g. to log them), leaving none.
    pub fn take_diagnostics(&mut self) -> Vec<Wits0Error> {
        self.diags.drain(..).collect()
    }

    /// Feed a chunk of bytes (split anywhere); complete frames are appended to `out`.
    pub fn feed(&mut self, chunk: &[u8], out: &mut Vec<Frame>) {
        // One byte more than the limit so a CR before the LF does not count against it.
        let cap = self.cfg.max_line_len.saturating_add(1);
        let mut rest = chunk;
        while !rest.is_empty() {
            match rest.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    self.append(&rest[..i], cap);
                    self.end_line(out);
                    rest = &rest[i + 1..];
                }
                None => {
                    self.append(rest, cap);
                    rest = &[];
                }
            }
        }
    }

    /// End of stream: process an unterminated last line and discard (and report) an open frame.
    /// The parser can be fed again afterwards (line numbers continue).
    pub fn finish(&mut self, out: &mut Vec<Frame>) {
        if !self.line.is_empty() || self.line_overflow {
            self.end_line(out);
        }
        if let Some(open) = self.open.take()
            && !open.oversize
        {
            self.discard(&open.frame);
            self.stats.frames_unterminated += 1;
            let line = self.line_no.saturating_sub(1).max(open.start_line);
            self.report(Wits0Error::UnterminatedFrame {
                line,
                start: open.start_line,
            });
        }
    }

    fn append(&mut self, bytes: &[u8], cap: usize) {
        let room = cap.saturating_sub(self.line.len());
        if bytes.len() > room {
            self.line.extend_from_slice(&bytes[..room]);
            self.line_overflow = true;
        } else {
            self.line.extend_from_slice(bytes);
        }
    }

    /// Account for the well-formed data lines of a frame that will not be emitted.
    fn discard(&mut self, f: &Frame) {
        self.stats.lines_discarded +=
            u64::from(f.items_mapped) + u64::from(f.nulls) + u64::from(f.items_unmapped);
    }

    fn report(&mut self, e: Wits0Error) {
        log::debug!("WITS0: {e}");
        push_bounded(&mut self.diags, self.cfg.max_diagnostics, e);
    }

    fn end_line(&mut self, out: &mut Vec<Frame>) {
        let line_no = self.line_no;
        self.line_no += 1;
        self.stats.lines += 1;
        let mut raw = std::mem::take(&mut self.line);
        let overflow = std::mem::replace(&mut self.line_overflow, false);
        if raw.last() == Some(&b'\r') {
            raw.pop();
        }
        if overflow || raw.len() > self.cfg.max_line_len {
            self.stats.lines_oversize += 1;
            self.report(Wits0Error::OversizeLine {
                line: line_no,
                max: self.cfg.max_line_len,
            });
            // It is still a line of the open frame: it counts against the frame's line limit
            // (an over-long line used to escape it, so a frame of them was emitted whole).
            if self.count_frame_line(line_no)
                && let Some(open) = &mut self.open
            {
                open.frame.bad_lines += 1;
            }
        } else {
            self.process_line(raw.trim_ascii(), line_no, out);
        }
        raw.clear();
        self.line = raw;
    }

    /// Count one more line of the open frame (if any, and not already over the limit). Returns
    /// false if there is no such frame or this line takes it over [`Wits0Config::max_frame_lines`]
    /// (then the frame is marked oversize, discarded and reported; the line is not counted in
    /// any bucket here).
    fn count_frame_line(&mut self, line_no: u64) -> bool {
        let max = self.cfg.max_frame_lines;
        let Some(open) = &mut self.open else {
            return false;
        };
        if open.oversize {
            return false;
        }
        open.lines += 1;
        if open.lines <= max {
            return true;
        }
        open.oversize = true;
        let start = open.start_line;
        let f = open.frame;
        self.discard(&f);
        self.stats.frames_oversize += 1;
        self.report(Wits0Error::OversizeFrame {
            line: line_no,
            start,
            max,
        });
        false
    }

    fn process_line(&mut self, text: &[u8], line_no: u64, out: &mut Vec<Frame>) {
        if text.is_empty() {
            self.stats.lines_blank += 1;
            return;
        }
        if text == b"&&" {
            self.stats.lines_delimiter += 1;
            if let Some(open) = self.open.take()
                && !open.oversize
            {
                self.discard(&open.frame);
                self.stats.frames_unterminated += 1;
                self.report(Wits0Error::UnterminatedFrame {
                    line: line_no,
                    start: open.start_line,
                });
            }
            self.open = Some(OpenFrame {
                start_line: line_no,
                lines: 0,
                oversize: false,
                frame: Frame {
                    start_line: line_no,
                    end_line: line_no,
                    update: ChannelUpdate::new(),
                    items_mapped: 0,
                    nulls: 0,
                    items_unmapped: 0,
                    bad_lines: 0,
                },
            });
            return;
        }
        if text == b"!!" {
            match self.open.take() {
                Some(open) => {
                    self.stats.lines_delimiter += 1;
                    if !open.oversize {
                        let mut f = open.frame;
                        f.end_line = line_no;
                        self.stats.frames_ok += 1;
                        self.stats.items_mapped += u64::from(f.items_mapped);
                        self.stats.values_null += u64::from(f.nulls);
                        self.stats.items_unmapped += u64::from(f.items_unmapped);
                        if f.bad_lines > 0 {
                            self.stats.frames_with_bad_lines += 1;
                        }
                        out.push(f);
                    }
                }
                None => {
                    self.stats.lines_outside_frame += 1;
                    self.report(Wits0Error::OutsideFrame {
                        line: line_no,
                        text: "!!".into(),
                    });
                }
            }
            return;
        }
        if self
            .cfg
            .header_lines
            .iter()
            .any(|h| text.eq_ignore_ascii_case(h.trim().as_bytes()))
        {
            self.stats.lines_header += 1;
            return;
        }
        if self.open.is_none() {
            self.stats.lines_outside_frame += 1;
            let text = clip(&String::from_utf8_lossy(text), QUOTE_MAX);
            self.report(Wits0Error::OutsideFrame {
                line: line_no,
                text,
            });
            return;
        }
        // A line of an oversize frame, or the one that takes it over the limit: discarded.
        if !self.count_frame_line(line_no) {
            self.stats.lines_discarded += 1;
            return;
        }
        let Some(open) = &mut self.open else {
            return;
        };
        let code = match text.get(..4) {
            Some(d) if d.iter().all(u8::is_ascii_digit) => d
                .iter()
                .fold(0u16, |acc, &b| acc * 10 + u16::from(b - b'0')),
            _ => {
                open.frame.bad_lines += 1;
                self.stats.lines_bad_code += 1;
                let text = clip(&String::from_utf8_lossy(text), QUOTE_MAX);
                self.report(Wits0Error::BadCode {
                    line: line_no,
                    text,
                });
                return;
            }
        };
        let Some(&m) = self.cfg.items.get(code) else {
            open.frame.items_unmapped += 1;
            return;
        };
        let value = text[4..].trim_ascii();
        if value.is_empty() {
            open.frame.bad_lines += 1;
            open.frame.update.set_null(m.channel);
            self.stats.lines_empty_value += 1;
            self.report(Wits0Error::EmptyValue {
                line: line_no,
                code,
            });
            return;
        }
        let parsed = std::str::from_utf8(value)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.is_finite());
        let Some(raw) = parsed else {
            open.frame.bad_lines += 1;
            open.frame.update.set_null(m.channel);
            self.stats.lines_non_numeric += 1;
            let value = clip(&String::from_utf8_lossy(value), QUOTE_MAX);
            self.report(Wits0Error::NonNumeric {
                line: line_no,
                code,
                value,
            });
            return;
        };
        if self
            .cfg
            .nulls
            .iter()
            .any(|&n| (raw - n).abs() <= 1e-9 * n.abs().max(1.0))
        {
            open.frame.nulls += 1;
            open.frame.update.set_null(m.channel);
            return;
        }
        open.frame.items_mapped += 1;
        open.frame.update.set(m.channel, m.unit.to_si(raw));
    }
}

/// Frames from any byte source (file, stdin, TCP stream), as an iterator.
///
/// Yields each frame as soon as its `!!` line has been read. At end of input the parser is
/// [finished](Wits0Parser::finish). An I/O error is yielded once and ends the iteration.
#[derive(Debug)]
pub struct Wits0Reader<R> {
    inner: R,
    parser: Wits0Parser,
    pending: VecDeque<Frame>,
    scratch: Vec<Frame>,
    buf: Vec<u8>,
    done: bool,
}

impl<R: Read> Wits0Reader<R> {
    /// Read from `inner` with the given parser configuration.
    pub fn new(inner: R, cfg: Wits0Config) -> Self {
        Self {
            inner,
            parser: Wits0Parser::new(cfg),
            pending: VecDeque::new(),
            scratch: Vec::new(),
            buf: vec![0; 8192],
            done: false,
        }
    }

    /// The parser (for its stats and diagnostics).
    pub fn parser(&self) -> &Wits0Parser {
        &self.parser
    }

    /// The parser, mutable (e.g. to [take its diagnostics](Wits0Parser::take_diagnostics)).
    pub fn parser_mut(&mut self) -> &mut Wits0Parser {
        &mut self.parser
    }
}

impl<R: Read> Iterator for Wits0Reader<R> {
    type Item = io::Result<Frame>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(f) = self.pending.pop_front() {
                return Some(Ok(f));
            }
            if self.done {
                return None;
            }
            match self.inner.read(&mut self.buf) {
                Ok(0) => {
                    self.done = true;
                    self.parser.finish(&mut self.scratch);
                }
                Ok(n) => {
                    let n = n.min(self.buf.len());
                    self.parser.feed(&self.buf[..n], &mut self.scratch);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
            self.pending.extend(self.scratch.drain(..));
        }
    }
}

/// Writes [`SurfaceSample`]s as WITS0 frames (CR LF line endings).
#[derive(Debug, Clone, PartialEq)]
pub struct Wits0Writer {
    items: ItemMap,
    null: Option<f64>,
    decimals: usize,
}

impl Wits0Writer {
    /// A writer using `items` for codes and units; invalid channels are left out, values get 3
    /// decimals.
    pub fn new(items: ItemMap) -> Self {
        Self {
            items,
            null: None,
            decimals: 3,
        }
    }

    /// Write invalid channels as this null sentinel instead of leaving them out.
    pub fn with_null(mut self, null: Option<f64>) -> Self {
        self.null = null;
        self
    }

    /// Number of decimals written per value.
    pub fn with_decimals(mut self, decimals: usize) -> Self {
        self.decimals = decimals.min(17);
        self
    }

    /// The frame text for one sample. Items whose channel has no [`SurfaceSample`] field (hole
    /// depth, ROP, standpipe pressure) are not written.
    pub fn frame_string(&self, s: &SurfaceSample) -> String {
        let mut out = String::from("&&\r\n");
        for m in self.items.entries() {
            if m.channel.sample_bit().is_none() {
                continue;
            }
            // Writing to a String cannot fail.
            let _ = match (m.channel.get(s), self.null) {
                (Some(si), _) => {
                    write!(
                        out,
                        "{:04}{:.*}\r\n",
                        m.code,
                        self.decimals,
                        m.unit.from_si(si)
                    )
                }
                (None, Some(null)) => write!(out, "{:04}{}\r\n", m.code, null),
                (None, None) => Ok(()),
            };
        }
        out.push_str("!!\r\n");
        out
    }

    /// Write one frame for `s` to `out` (in a single `write_all`).
    pub fn write_frame(&self, s: &SurfaceSample, out: &mut impl Write) -> io::Result<()> {
        out.write_all(self.frame_string(s).as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::super::ChannelValue;
    use super::*;
    use drilltwin_shared::Channels;
    use std::f64::consts::PI;

    fn parse_all(cfg: Wits0Config, input: &[u8]) -> (Vec<Frame>, Wits0Parser) {
        let mut p = Wits0Parser::new(cfg);
        let mut out = Vec::new();
        p.feed(input, &mut out);
        p.finish(&mut out);
        (out, p)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1.0)
    }

    fn value(f: &Frame, ch: Channel) -> f64 {
        f.update
            .value(ch)
            .unwrap_or_else(|| panic!("{ch} missing: {:?}", f.update.get(ch)))
    }

    /// Golden test: every record-01 item code of the metric preset, with its unit conversion.
    #[test]
    fn golden_record01_metric() {
        let map = ItemMap::record01_metric();
        let pinned: Vec<(u16, Channel, &str)> = map
            .entries()
            .iter()
            .map(|m| (m.code, m.channel, m.unit.canonical))
            .collect();
        assert_eq!(
            pinned,
            vec![
                (108, Channel::BitDepth, "m"),
                (110, Channel::HoleDepth, "m"),
                (113, Channel::Rop, "m/h"),
                (114, Channel::HookLoad, "kdaN"),
                (116, Channel::Wob, "kdaN"),
                (118, Channel::SurfaceTorque, "kN.m"),
                (120, Channel::SurfaceSpeed, "rpm"),
                (121, Channel::StandpipePressure, "kPa"),
                (130, Channel::FlowIn, "L/min"),
            ]
        );
        let input = b"&&\r\n0108 2512.5\r\n0110 2600\r\n0113 36\r\n0114 150\r\n0116 12.5\r\n\
0118 25\r\n0120 120\r\n0121 20000\r\n0130 3000\r\n!!\r\n";
        let (frames, p) = parse_all(Wits0Config::default(), input);
        assert_eq!(frames.len(), 1, "{:?}", p.diagnostics().collect::<Vec<_>>());
        let f = &frames[0];
        assert_eq!(value(f, Channel::BitDepth), 2512.5);
        assert_eq!(value(f, Channel::HoleDepth), 2600.0);
        assert!(close(value(f, Channel::Rop), 0.01));
        // KDN is 10 kN: 150 KDN = 1.5 MN, 12.5 KDN = 125 kN.
        assert_eq!(value(f, Channel::HookLoad), 1.5e6);
        assert_eq!(value(f, Channel::Wob), 1.25e5);
        assert_eq!(value(f, Channel::SurfaceTorque), 25_000.0);
        assert!(close(value(f, Channel::SurfaceSpeed), 4.0 * PI));
        assert_eq!(value(f, Channel::StandpipePressure), 2.0e7);
        assert!(close(value(f, Channel::FlowIn), 0.05));
        assert_eq!(f.items_mapped, 9);
        assert_eq!(p.stats().items_mapped, 9);
        assert_eq!(p.stats().frames_ok, 1);
        assert_eq!(p.stats().lines_malformed(), 0);

        let s = f.to_sample(7, 1.0, 2.0);
        assert_eq!(s.seq, 7);
        assert_eq!(
            s.valid,
            Channels(
                Channels::DEPTH
                    | Channels::HOOK_LOAD
                    | Channels::WOB
                    | Channels::TORQUE
                    | Channels::SPEED
                    | Channels::FLOW
            )
        );
        assert_eq!(s.hook_load_n, 1.5e6);
        assert!(!s.valid.has(Channels::TOOL));
    }

    /// Golden test: the FPS preset.
    #[test]
    fn golden_record01_fps() {
        let cfg = Wits0Config {
            items: ItemMap::record01_fps(),
            ..Wits0Config::default()
        };
        let input = b"&&\n0108 1000\n0110 1100\n0113 100\n0114 300\n0116 20\n0118 15\n0120 90\n\
0121 3000\n0130 600\n!!\n";
        let (frames, _) = parse_all(cfg, input);
        let f = &frames[0];
        assert!(close(value(f, Channel::BitDepth), 304.8));
        assert!(close(value(f, Channel::HoleDepth), 335.28));
        assert!(close(value(f, Channel::Rop), 30.48 / 3600.0));
        assert!(close(
            value(f, Channel::HookLoad),
            300.0 * 4_448.221_615_260_5
        ));
        assert!(close(value(f, Channel::Wob), 20.0 * 4_448.221_615_260_5));
        assert!(close(
            value(f, Channel::SurfaceTorque),
            15.0 * 1_355.817_948_331_4
        ));
        assert!(close(value(f, Channel::SurfaceSpeed), 3.0 * PI));
        assert!(close(
            value(f, Channel::StandpipePressure),
            3000.0 * 6_894.757_293_168
        ));
        assert!(close(
            value(f, Channel::FlowIn),
            600.0 * 3.785_411_784e-3 / 60.0
        ));
    }

    #[test]
    fn item_map_rejects_wrong_units() {
        let mut m = ItemMap::empty();
        let e = m.insert(120, Channel::SurfaceSpeed, "KPA").unwrap_err();
        assert_eq!(
            e.to_string(),
            "item 0120 (surface_speed): unit `KPA` measures pressure, expected angular speed"
        );
        assert!(matches!(
            m.insert(10000, Channel::Wob, "kN"),
            Err(ItemMapError::BadCode { .. })
        ));
        m.insert(211, Channel::Wob, "kN").unwrap();
        m.insert(211, Channel::Wob, "KDN").unwrap();
        assert_eq!(m.entries().len(), 1);
        assert_eq!(m.get(211).map(|e| e.unit.factor), Some(1.0e4));
    }

    #[test]
    fn crlf_and_lf_agree() {
        let lf = b"&&\n0120 60\n  0116  10 \n!!\n&&\n0118 2\n!!\n".to_vec();
        let crlf: Vec<u8> = String::from_utf8(lf.clone())
            .unwrap()
            .replace('\n', "\r\n")
            .into();
        let (a, pa) = parse_all(Wits0Config::default(), &lf);
        let (b, pb) = parse_all(Wits0Config::default(), &crlf);
        assert_eq!(a, b);
        assert_eq!(pa.stats(), pb.stats());
        assert_eq!(a.len(), 2);
        assert_eq!(value(&a[0], Channel::Wob), 1.0e5);
        assert!(close(value(&a[0], Channel::SurfaceSpeed), 2.0 * PI));
        assert_eq!(
            a[0].update.get(Channel::SurfaceTorque),
            ChannelValue::Absent
        );
    }

    #[test]
    fn nulls_mark_invalid_never_zero() {
        let input = b"&&\r\n0120 -9999\r\n0116 -999.25\r\n0118 -9999.00\r\n0114 100\r\n!!\r\n";
        let (frames, p) = parse_all(Wits0Config::default(), input);
        let f = &frames[0];
        for ch in [Channel::SurfaceSpeed, Channel::Wob, Channel::SurfaceTorque] {
            assert_eq!(f.update.get(ch), ChannelValue::Null, "{ch}");
        }
        assert_eq!(f.nulls, 3);
        assert_eq!(p.stats().values_null, 3);
        let s = f.to_sample(0, 0.0, 0.0);
        assert_eq!(s.valid, Channels(Channels::HOOK_LOAD));
        assert!(s.surface_speed_rad_s.is_nan() && s.wob_n.is_nan());

        // A held sample: a null clears a previously valid channel.
        let mut held = f.to_sample(0, 0.0, 0.0);
        held.wob_n = 5.0;
        held.valid.0 |= Channels::WOB;
        f.update.apply_to(&mut held);
        assert!(!held.valid.has(Channels::WOB));
        assert!(held.wob_n.is_nan());

        // Configurable sentinels: -9999 no longer special, 0 becomes null.
        let cfg = Wits0Config {
            nulls: vec![0.0],
            ..Wits0Config::default()
        };
        let (frames, _) = parse_all(cfg, b"&&\n0114 -9999\n0116 0\n!!\n");
        assert_eq!(value(&frames[0], Channel::HookLoad), -9.999e7);
        assert_eq!(frames[0].update.get(Channel::Wob), ChannelValue::Null);
    }

    #[test]
    fn every_malformed_kind_is_counted_with_line_numbers() {
        let long = format!("0108{}", "1".repeat(300));
        let input = format!(
            "0120 60\r\n\
             &&\r\n\
             01A8 5\r\n\
             0108 abc\r\n\
             0116 NaN\r\n\
             0118\r\n\
             0120 60\r\n\
             {long}\r\n\
             !!\r\n\
             !!\r\n\
             &&\r\n\
             0120 30\r\n\
             &&\r\n\
             0120 90\r\n\
             !!\r\n\
             &&\r\n\
             0120 10\r\n"
        );
        let (frames, p) = parse_all(Wits0Config::default(), input.as_bytes());
        let st = p.stats();
        assert_eq!(st.lines_outside_frame, 2, "{st:?}"); // line 1 data, line 10 stray `!!`
        assert_eq!(st.lines_bad_code, 1);
        assert_eq!(st.lines_non_numeric, 2); // `abc`, `NaN`
        assert_eq!(st.lines_empty_value, 1);
        assert_eq!(st.lines_oversize, 1);
        assert_eq!(st.frames_unterminated, 2); // line 11 frame, line 16 frame (end of stream)
        assert_eq!(st.frames_ok, 2);
        assert_eq!(st.frames_with_bad_lines, 1);
        assert_eq!(st.lines, 17);
        assert_eq!(st.lines_accounted(), st.lines);
        assert_eq!(st.lines_discarded, 2); // `0120 30` (line 12), `0120 10` (line 17)

        // The first frame keeps its good line; its bad channels are invalid, not zero.
        let f = &frames[0];
        assert_eq!((f.start_line, f.end_line, f.bad_lines), (2, 9, 5));
        assert!(close(value(f, Channel::SurfaceSpeed), 2.0 * PI));
        assert_eq!(f.update.get(Channel::BitDepth), ChannelValue::Null);
        assert_eq!(f.update.get(Channel::Wob), ChannelValue::Null);
        assert_eq!(f.update.get(Channel::SurfaceTorque), ChannelValue::Null);
        // The unterminated frame (line 11) is discarded: the next frame has 90 rpm only.
        assert!(close(value(&frames[1], Channel::SurfaceSpeed), 3.0 * PI));

        let d: Vec<String> = p.diagnostics().map(|e| e.to_string()).collect();
        assert_eq!(
            d,
            vec![
                "line 1: `0120 60` outside a frame",
                "line 3: bad item code in `01A8 5`",
                "line 4: item 0108: value `abc` is not a finite number",
                "line 5: item 0116: value `NaN` is not a finite number",
                "line 6: item 0118: empty value",
                "line 8: longer than 256 bytes",
                "line 10: `!!` outside a frame",
                "line 13: frame opened at line 11 has no `!!` (discarded)",
                "line 17: frame opened at line 16 has no `!!` (discarded)",
            ]
        );
    }

    #[test]
    fn oversize_frame_is_discarded_and_parser_recovers() {
        let cfg = Wits0Config {
            max_frame_lines: 3,
            ..Wits0Config::default()
        };
        let input = b"&&\n0120 1\n0120 2\n0120 3\n0120 4\n0120 5\n!!\n&&\n0120 60\n!!\n";
        let (frames, p) = parse_all(cfg, input);
        assert_eq!(frames.len(), 1);
        assert!(close(value(&frames[0], Channel::SurfaceSpeed), 2.0 * PI));
        assert_eq!(p.stats().frames_oversize, 1);
        assert_eq!(p.stats().lines_discarded, 5);
        assert_eq!(p.stats().lines_accounted(), p.stats().lines);
        assert_eq!(
            p.diagnostics().map(|e| e.to_string()).collect::<Vec<_>>(),
            vec!["line 5: frame opened at line 1 exceeds 3 lines (discarded)"]
        );
        // A stream that never closes its frame does not grow memory: lines are discarded.
        let cfg = Wits0Config {
            max_frame_lines: 3,
            ..Wits0Config::default()
        };
        let mut p = Wits0Parser::new(cfg);
        let mut out = Vec::new();
        p.feed(b"&&\n", &mut out);
        for _ in 0..10_000 {
            p.feed(b"0120 60\n", &mut out);
        }
        assert!(out.is_empty());
        assert_eq!(p.stats().lines_discarded, 10_000);
    }

    /// Fuzz regression (wits0 target): over-long lines count against the frame's line limit.
    /// They used to be counted as bad lines without the limit check, so a frame made of them
    /// (here 2 good lines + 2 over-long ones with a limit of 3) was emitted instead of discarded.
    #[test]
    fn oversize_lines_count_against_the_frame_limit() {
        let cfg = Wits0Config {
            max_line_len: 8,
            max_frame_lines: 3,
            ..Wits0Config::default()
        };
        let input = b"&&\n0120 1\n0120 2222222\n0120 3\n0120 4444444\n!!\n&&\n0120 60\n!!\n";
        let (frames, p) = parse_all(cfg, input);
        assert_eq!(frames.len(), 1, "{:?}", p.diagnostics().collect::<Vec<_>>());
        assert!(close(value(&frames[0], Channel::SurfaceSpeed), 2.0 * PI));
        let s = p.stats();
        assert_eq!(s.frames_oversize, 1);
        assert_eq!(s.lines_oversize, 2);
        // The two good lines of the discarded frame.
        assert_eq!(s.lines_discarded, 2);
        assert_eq!(s.lines_accounted(), s.lines);
        assert_eq!(
            p.diagnostics().map(|e| e.to_string()).collect::<Vec<_>>(),
            vec![
                "line 3: longer than 8 bytes",
                "line 5: longer than 8 bytes",
                "line 5: frame opened at line 1 exceeds 3 lines (discarded)",
            ]
        );
    }

    #[test]
    fn diagnostics_are_bounded() {
        let cfg = Wits0Config {
            max_diagnostics: 8,
            ..Wits0Config::default()
        };
        let mut p = Wits0Parser::new(cfg);
        let mut out = Vec::new();
        for _ in 0..1000 {
            p.feed(b"garbage\n", &mut out);
        }
        // One enormous line without a newline: buffered up to the limit only.
        p.feed(&vec![b'x'; 1 << 20], &mut out);
        assert!(p.line.capacity() < 4096);
        p.finish(&mut out);
        assert_eq!(p.stats().lines_outside_frame, 1000);
        assert_eq!(p.stats().lines_oversize, 1);
        assert_eq!(p.diagnostics().count(), 8);
        assert_eq!(p.diagnostics().last().map(Wits0Error::line), Some(1001));
        assert_eq!(p.take_diagnostics().len(), 8);
        assert_eq!(p.diagnostics().count(), 0);
    }

    #[test]
    fn pason_header_lines_are_tolerated() {
        let input = b"1984PASON/EDR\r\n&&\r\n1984PASON/EDR\r\n0120 120\r\n!!\r\n\
                      &&\r\n1984pason/edr\r\n0116 10\r\n!!\r\n";
        let (frames, p) = parse_all(Wits0Config::default(), input);
        assert_eq!(frames.len(), 2);
        assert_eq!(p.stats().lines_header, 3);
        assert_eq!(p.stats().lines_malformed(), 0);
        assert_eq!(p.stats().items_unmapped, 0);
    }

    #[test]
    fn unmapped_items_are_counted_even_with_text_values() {
        let (frames, p) = parse_all(Wits0Config::default(), b"&&\n0101WELL-A\n0105240301\n!!\n");
        assert_eq!(frames[0].items_unmapped, 2);
        assert!(frames[0].update.is_empty());
        assert_eq!(p.stats().items_unmapped, 2);
        assert_eq!(p.stats().lines_malformed(), 0);
    }

    /// A stream with every feature, cut at every possible place, parses identically.
    #[test]
    fn chunk_boundaries_anywhere() {
        let long = "9".repeat(400);
        let stream = format!(
            "1984PASON/EDR\r\n&&\r\n0108 2512.5\r\n0110 2600\r\n0113 36\r\n0114 150\r\n\
             0116 -999.25\r\n0118 25\r\n0120 120\r\n0121 20000\r\n0130 3000\r\n!!\r\n\
             junk\n&&\n0120 abc\n01x0 1\n{long}\n0118\n!!\n\n&&\n0120 60\n&&\n0120 61\n!!\r\n\
             !!\n&&\r\n0114 -9999\r\n!!"
        );
        let bytes = stream.as_bytes();
        let (whole, pw) = parse_all(Wits0Config::default(), bytes);
        assert_eq!(whole.len(), 4);
        assert_eq!(pw.stats().lines_accounted(), pw.stats().lines);
        let diags_whole: Vec<_> = pw.diagnostics().cloned().collect();

        // Byte by byte.
        let mut p = Wits0Parser::default();
        let mut out = Vec::new();
        for b in bytes {
            p.feed(std::slice::from_ref(b), &mut out);
        }
        p.finish(&mut out);
        assert_eq!(out, whole);
        assert_eq!(p.stats(), pw.stats());
        assert_eq!(p.diagnostics().cloned().collect::<Vec<_>>(), diags_whole);

        // Every single split point.
        for cut in 0..=bytes.len() {
            let mut p = Wits0Parser::default();
            let mut out = Vec::new();
            p.feed(&bytes[..cut], &mut out);
            p.feed(&bytes[cut..], &mut out);
            p.finish(&mut out);
            assert_eq!(out, whole, "cut at {cut}");
            assert_eq!(p.stats(), pw.stats(), "cut at {cut}");
        }

        // Pseudo-random chunk sizes.
        let mut seed = 0x2545_f491_u64;
        for _ in 0..50 {
            let mut p = Wits0Parser::default();
            let mut out = Vec::new();
            let mut rest = bytes;
            while !rest.is_empty() {
                seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                let n = ((seed >> 33) as usize % 17 + 1).min(rest.len());
                p.feed(&rest[..n], &mut out);
                rest = &rest[n..];
            }
            p.finish(&mut out);
            assert_eq!(out, whole);
        }
    }

    /// The fixture file: Pason headers, an unmapped text item, a null and a malformed value.
    #[test]
    fn fixture_pason_metric() {
        let bytes = include_bytes!("../../tests/data/wits0_pason_metric.wits");
        let mut r = Wits0Reader::new(&bytes[..], Wits0Config::default());
        let frames: Vec<Frame> = r.by_ref().map(|f| f.unwrap()).collect();
        assert_eq!(frames.len(), 2);
        assert_eq!(value(&frames[0], Channel::HookLoad), 1.523e6);
        assert!(close(value(&frames[0], Channel::SurfaceTorque), 21_500.0));
        assert_eq!(frames[1].update.get(Channel::HookLoad), ChannelValue::Null);
        assert_eq!(
            frames[1].update.get(Channel::SurfaceSpeed),
            ChannelValue::Null
        );
        assert_eq!(value(&frames[1], Channel::Wob), 1.21e5);
        let st = r.parser().stats();
        assert_eq!(
            (
                st.lines_header,
                st.items_unmapped,
                st.values_null,
                st.lines_non_numeric
            ),
            (2, 1, 1, 1)
        );
        assert_eq!(st.lines_accounted(), st.lines);
        assert_eq!(st.lines, 20);
    }

    /// A reader that hands out one byte per `read` call, with an interruption now and then.
    struct Trickle<'a> {
        data: &'a [u8],
        calls: usize,
    }

    impl Read for Trickle<'_> {
        fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
            self.calls += 1;
            if self.calls.is_multiple_of(7) {
                return Err(io::Error::from(io::ErrorKind::Interrupted));
            }
            match (self.data.split_first(), buf.first_mut()) {
                (Some((&b, rest)), Some(slot)) => {
                    *slot = b;
                    self.data = rest;
                    Ok(1)
                }
                _ => Ok(0),
            }
        }
    }

    #[test]
    fn reader_over_a_trickling_source() {
        let input = b"&&\r\n0120 60\r\n!!\r\n&&\r\n0116 10\r\n!!";
        let r = Wits0Reader::new(
            Trickle {
                data: input,
                calls: 0,
            },
            Wits0Config::default(),
        );
        let frames: Vec<Frame> = r.map(|f| f.unwrap()).collect();
        assert_eq!(frames.len(), 2); // the last `!!` has no line ending: closed at end of input
        assert_eq!(value(&frames[1], Channel::Wob), 1.0e5);
    }

    #[test]
    fn reader_yields_io_error_once() {
        struct Broken;
        impl Read for Broken {
            fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
                Err(io::Error::other("link down"))
            }
        }
        let mut r = Wits0Reader::new(Broken, Wits0Config::default());
        assert!(matches!(r.next(), Some(Err(_))));
        assert!(r.next().is_none());
    }

    #[test]
    fn writer_round_trip_and_pinned_text() {
        let mut u = ChannelUpdate::new();
        u.set(Channel::SurfaceSpeed, 120.0 * PI / 30.0);
        u.set(Channel::SurfaceTorque, 12_345.0);
        u.set(Channel::HookLoad, 1.2e6);
        u.set(Channel::Wob, 1.5e5);
        u.set(Channel::BitDepth, 2500.25);
        u.set(Channel::FlowIn, 0.04);
        let s = u.to_sample(3, 10.0, 10.0);
        let w = Wits0Writer::new(ItemMap::record01_metric());
        assert_eq!(
            w.frame_string(&s),
            "&&\r\n01082500.250\r\n0114120.000\r\n011615.000\r\n011812.345\r\n\
             0120120.000\r\n01302400.000\r\n!!\r\n"
        );
        for map in [ItemMap::record01_metric(), ItemMap::record01_fps()] {
            let w = Wits0Writer::new(map.clone()).with_decimals(9);
            let mut buf = Vec::new();
            w.write_frame(&s, &mut buf).unwrap();
            let cfg = Wits0Config {
                items: map,
                ..Wits0Config::default()
            };
            let (frames, p) = parse_all(cfg, &buf);
            assert_eq!(p.stats().lines_malformed(), 0);
            let back = frames[0].to_sample(3, 10.0, 10.0);
            assert_eq!(back.valid, s.valid);
            for ch in Channel::ALL {
                if let Some(v) = ch.get(&s) {
                    let b = ch.get(&back).unwrap();
                    assert!((b - v).abs() <= 1e-6 * v.abs().max(1.0), "{ch}: {b} vs {v}");
                }
            }
        }
        // Invalid channels: left out, or written as the null sentinel (which parses as null).
        let mut u = ChannelUpdate::new();
        u.set(Channel::SurfaceSpeed, PI);
        let s = u.to_sample(0, 0.0, 0.0);
        let w = Wits0Writer::new(ItemMap::record01_metric()).with_null(Some(-999.25));
        let text = w.frame_string(&s);
        assert!(text.contains("0116-999.25\r\n"));
        let (frames, _) = parse_all(Wits0Config::default(), text.as_bytes());
        assert_eq!(frames[0].update.get(Channel::Wob), ChannelValue::Null);
        assert_eq!(
            frames[0].to_sample(0, 0.0, 0.0).valid,
            Channels(Channels::SPEED)
        );
    }
}

//! The incremental frame parser ([`Wits0Parser`]): bytes split anywhere → lines → frames
//! ([`Frame`]: a partial update of the surface channels, and the raw values of the
//! [`Wits0Config::capture`] items), every malformed thing counted and bounded (see the module
//! docs of [`super`]).

use std::collections::VecDeque;

use drilltwin_shared::SurfaceSample;

use super::super::{ChannelUpdate, ChannelValue, clip, push_bounded};

use super::*;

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
    /// The [`Wits0Config::capture`] items, raw (the feed's unit): slot `i` is `capture[i]`.
    pub captured: [ChannelValue; MAX_CAPTURED],
}

impl Frame {
    /// A fresh sample from this frame alone (see [`ChannelUpdate::to_sample`]).
    pub fn to_sample(&self, seq: u64, source_time_s: f64, receive_time_s: f64) -> SurfaceSample {
        self.update.to_sample(seq, source_time_s, receive_time_s)
    }
}

#[derive(Debug, Clone)]
pub(super) struct OpenFrame {
    start_line: u64,
    lines: usize,
    oversize: bool,
    frame: Frame,
}

/// Incremental WITS0 parser. Feed it bytes; it hands back complete frames.
#[derive(Debug, Clone)]
pub struct Wits0Parser {
    cfg: Wits0Config,
    pub(super) line: Vec<u8>,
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
                    captured: [ChannelValue::Absent; MAX_CAPTURED],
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
        // Where the value goes: a channel (SI), or a capture slot (raw).
        let target = match self.cfg.items.get(code) {
            Some(&m) => Ok(m),
            None => match self
                .cfg
                .capture
                .iter()
                .take(MAX_CAPTURED)
                .position(|&c| c == code)
            {
                Some(slot) => Err(slot),
                None => {
                    open.frame.items_unmapped += 1;
                    return;
                }
            },
        };
        let set_null = |f: &mut Frame| match target {
            Ok(m) => f.update.set_null(m.channel),
            Err(slot) => f.captured[slot] = ChannelValue::Null,
        };
        let value = text[4..].trim_ascii();
        if value.is_empty() {
            open.frame.bad_lines += 1;
            set_null(&mut open.frame);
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
            set_null(&mut open.frame);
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
            set_null(&mut open.frame);
            return;
        }
        open.frame.items_mapped += 1;
        match target {
            Ok(m) => open.frame.update.set(m.channel, m.unit.to_si(raw)),
            Err(slot) => open.frame.captured[slot] = ChannelValue::Value(raw),
        }
    }
}

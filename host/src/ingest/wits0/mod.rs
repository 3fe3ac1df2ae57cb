//! WITS Level 0: a streaming parser (rig feed → [`Frame`] → partial [`drilltwin_shared::SurfaceSample`] update)
//! and a writer (sample → frame), see `shared/notes/RIG-DATA.md` §3.1.
//!
//! A frame is `&&`, then data lines `RRII<value>` (2-digit record, 2-digit item, ASCII value),
//! then `!!`, each line ended by CR LF or LF. The parser is incremental: [`Wits0Parser::feed`]
//! takes byte chunks split anywhere (TCP reads, stdin, file blocks) and yields each frame as
//! soon as its `!!` line is complete. [`Wits0Reader`] wraps any [`std::io::Read`].
//!
//! Robustness rules:
//! * Item codes are mapped to channels with units by an [`ItemMap`] (default
//!   [`ItemMap::record01_metric`]); values are converted to SI once, here. Items listed in
//!   [`Wits0Config::capture`] are kept raw in [`Frame::captured`] (the estimates' record read
//!   back, `output/wits0_record.rs`). Other items are counted and ignored (their values may be
//!   text, e.g. a well name).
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
//!
//! Files: the item map (`items.rs`), the frame parser's state machine (`parser.rs`), the
//! reader over any [`std::io::Read`] (`reader.rs`), the writer (`writer.rs`); the
//! configuration, the errors and the counters are here.

use thiserror::Error;

mod items;
mod parser;
mod reader;
mod writer;

pub use items::*;
pub use parser::*;
pub use reader::*;
pub use writer::*;

/// How many bytes of an offending line a diagnostic quotes.
pub(super) const QUOTE_MAX: usize = 48;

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
    /// Item codes kept raw, in the feed's own unit, in [`Frame::captured`] (slot `i` for
    /// `capture[i]`; at most [`MAX_CAPTURED`], the rest are unmapped): items that feed no
    /// surface channel, e.g. a record of the twin's estimates read back
    /// (`output/wits0_record.rs`). A code also in [`Self::items`] feeds its channel only.
    pub capture: Vec<u16>,
}

/// Most item codes a parser keeps raw ([`Wits0Config::capture`]).
pub const MAX_CAPTURED: usize = 16;

impl Default for Wits0Config {
    fn default() -> Self {
        Self {
            items: ItemMap::record01_metric(),
            nulls: vec![-9999.0, -999.25],
            header_lines: vec!["1984PASON/EDR".to_string()],
            max_line_len: 256,
            max_frame_lines: 512,
            max_diagnostics: 64,
            capture: Vec::new(),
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
    /// Data lines of a mapped (or captured) item whose number was used (in emitted frames).
    pub items_mapped: u64,
    /// Data lines of a mapped (or captured) item with a null sentinel, channel marked invalid
    /// (in emitted frames).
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

#[cfg(test)]
mod tests;

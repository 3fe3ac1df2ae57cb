//! Session recording files: every input sample, estimate and event of a run, replayable
//! ([`replay`]) and exportable ([`export_csv`]), robust to crashes (torn tails) and bit rot
//! (per-record CRC). The format (header, records, the event codes [`EV_KERNEL_LOST`] …) is
//! defined here; [`RecordWriter`] (`writer.rs`) and [`RecordReader`] (`reader.rs`) implement it.
//!
//! # Format (all integers little-endian)
//!
//! Header:
//!
//! | bytes | field |
//! |---|---|
//! | 8 | magic [`MAGIC`] = `DTWINREC` |
//! | 2 | format version (u16), [`FORMAT_VERSION`] |
//! | 2 + n | tool version string: u16 length, UTF-8 bytes |
//! | 4 + m | config blob (postcard bytes of the run's config, opaque here): u32 length, bytes |
//! | 8 | 64-bit FNV-1a hash of the config blob ([`drilltwin_shared::config::fnv1a64`], the same hash as `Config::hash64`) |
//! | 1 (+ 13) | runner options present (1) or not (0); if present: u8 interpolation ([`Interpolation::code`]: 1 hold, 2 linear, 0 unknown), u32 publish interval in steps, u64 `f64::to_bits` of the gap that re-anchors the grid, s ([`RunnerOptions`]) |
//! | 4 | CRC32 of the header bytes after the magic, up to and including the previous field |
//!
//! Version 1 (no runner options), 2 (runner options, `Estimate` v1), 3 (config without the
//! well path), 4 (estimate records without their sequence number) and 5 (`SurfaceSample` v1)
//! files are refused with [`RecordError::UnsupportedVersion`]: their payloads use
//! older layouts (see [`FORMAT_VERSION_V1`], [`FORMAT_VERSION`]).
//! The wait strategy (busy-poll, spin-then-block) is not recorded: it changes when estimates
//! arrive, never their values.
//!
//! Then records, each `[u32 length][u32 CRC32 of payload][payload]`, payload = postcard of
//! [`Record`].
//!
//! # Reading damaged files
//!
//! * A file that ends inside a record (a crash while writing) yields every whole record and then
//!   [`RecordError::TornTail`] with the offset of the torn record.
//! * A record whose CRC does not match yields [`RecordError::Corrupt`] (offset and index) and
//!   reading goes on with the next record (the length field framed it).
//! * A length field over the limit (default [`DEFAULT_MAX_RECORD_LEN`]) is rejected with
//!   [`RecordError::Oversize`] before anything is allocated; reading stops, as framing is lost.

use std::io;

use drilltwin_shared::config::fnv1a64;
use drilltwin_shared::wire::{Interpolation, RunnerOptions};
use drilltwin_shared::{Estimate, SurfaceSample};
use serde::{Deserialize, Serialize};
use thiserror::Error;

mod export;
mod reader;
pub mod replay;
mod writer;

pub use export::{ExportSummary, INPUT_EXTRA_COLUMNS, export, export_csv, export_inputs_csv};
pub use reader::{EstimateKey, RecordReader, Recording, read};
pub use writer::{FlushPolicy, RecordWriter, Recorder};

/// The first 8 bytes of every recording.
pub const MAGIC: [u8; 8] = *b"DTWINREC";
/// The format version this build writes and reads: 3 = runner options in the header, records
/// with `Estimate` v2 (the estimator fields) and a config with the `[estimator]` section; 4 =
/// the same header and records with a config holding the well path (`well.survey`,
/// `well.hole`, `linear_mass_kg_m`), whose postcard layout a version-3 config blob does not
/// have; 5 = estimate records carry the kernel's estimate sequence number
/// ([`Record::Estimate`]), so `replay` aligns estimates by it and a lost record cannot shift the
/// comparison; 6 = input records of `SurfaceSample` v2 (block position, hole depth, speed
/// set-point, standpipe pressure) and a config with the WOB feed (`operation.wob_feed_*`); 7 =
/// estimate records with the operating state and pumps codes, the top-drive and the motor fields
/// (`Estimate` v3) and a config with `[rig]`, `tool.min_flow_l_min`, `[top_drive]` and `[motor]`;
/// 8 = estimate records with the identified bit-law parameters, μ_w and the break-away
/// innovation (`Estimate` v4), a config with the identification keys of `[estimator]`,
/// `contact.friction_law`, the re-mesh keys of `[rig]` and `rig.correct_stretch`, and the
/// events [`EV_TIME_ORIGIN`] / [`EV_TIME_OFFSET`].
pub const FORMAT_VERSION: u16 = 8;
/// The oldest format whose header layout this build still parses: 1 (no runner options).
/// Versions 1 to 7 parse but are refused ([`RecordError::UnsupportedVersion`]): their records
/// and config blobs are postcard of the older `Estimate` / `Config` layouts, which this build
/// cannot decode. Re-run them with the build that wrote them (`Header::tool_version`).
pub const FORMAT_VERSION_V1: u16 = 1;
/// Default limit on a record's payload length, bytes (1 MiB).
pub const DEFAULT_MAX_RECORD_LEN: u32 = 1 << 20;
/// Limit on the header's config blob, bytes (16 MiB).
pub const MAX_CONFIG_LEN: u32 = 16 << 20;
/// Bytes of record framing before each payload (length + CRC).
pub const RECORD_HEAD_LEN: u64 = 8;

/// Recorded event: the kernel was lost (`t_s` = host wall time since start).
pub const EV_KERNEL_LOST: u32 = 1;
/// Recorded event: a kernel serves the session again (its twin starts afresh).
pub const EV_RECONNECTED: u32 = 2;
/// Recorded event: estimates were lost.
pub const EV_ESTIMATE_GAP: u32 = 3;
/// Recorded event: the kernel that serves the session after a reconnect runs with other runner
/// options than the header's (the estimates after it follow those).
pub const EV_RUNNER_CHANGED: u32 = 4;
/// Recorded event: the input's time origin, the date-time of its first sample (`t_s` = Unix
/// time of it, s; the estimates' `input_time_s` count from it). Written once, when an input
/// with date-time stamps (an ISO time column) gives its first sample; followed by
/// [`EV_TIME_OFFSET`]. `export --csv` echoes the estimates' absolute time from it.
pub const EV_TIME_ORIGIN: u32 = 5;
/// Recorded event: the UTC offset the input's date-times were written in (`t_s` = offset, s),
/// right after [`EV_TIME_ORIGIN`].
pub const EV_TIME_OFFSET: u32 = 6;

/// The tool version written into recordings.
pub fn tool_version() -> String {
    format!("drilltwin {}", env!("CARGO_PKG_VERSION"))
}

/// One recorded item.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Record {
    /// A surface sample as ingested (SI).
    Input(SurfaceSample),
    /// A twin estimate (SI) with the kernel's sequence number
    /// ([`drilltwin_shared::wire::EstimateMsg::seq`]: from 0 per kernel, without gaps on the
    /// sending side; it starts again at 0 after an [`EV_RECONNECTED`] event).
    Estimate {
        /// The estimate's sequence number.
        seq: u64,
        /// The estimate.
        estimate: Estimate,
    },
    /// A discrete event (operator mark, mode change, …).
    Event {
        /// Time of the event, s.
        t_s: f64,
        /// Event code.
        code: u32,
    },
}

/// The recording header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// Format version.
    pub version: u16,
    /// Version string of the tool that wrote the file (e.g. `drilltwin 0.1.0`).
    pub tool_version: String,
    /// The run's configuration, postcard bytes (opaque here).
    pub config: Vec<u8>,
    /// FNV-1a 64 hash of `config`.
    pub config_hash: u64,
    /// The runner options of the kernel that produced the estimates (version ≥ 2; `None` if
    /// the file is version 1 or no kernel served the session).
    pub runner: Option<RunnerOptions>,
}

impl Header {
    /// A header for the current format version, hashing `config`.
    pub fn new(tool_version: impl Into<String>, config: Vec<u8>) -> Self {
        let config_hash = fnv1a64(&config);
        Self {
            version: FORMAT_VERSION,
            tool_version: tool_version.into(),
            config,
            config_hash,
            runner: None,
        }
    }

    /// With these runner options.
    pub fn with_runner(mut self, runner: Option<RunnerOptions>) -> Self {
        self.runner = runner;
        self
    }

    /// The encoded header bytes.
    pub fn encode(&self) -> Result<Vec<u8>, RecordError> {
        let tool = self.tool_version.as_bytes();
        let tool_len = u16::try_from(tool.len()).map_err(|_| RecordError::BadHeader {
            what: format!(
                "tool version string is {} bytes (max {})",
                tool.len(),
                u16::MAX
            ),
        })?;
        let cfg_len = u32::try_from(self.config.len())
            .ok()
            .filter(|&n| n <= MAX_CONFIG_LEN)
            .ok_or_else(|| RecordError::BadHeader {
                what: format!(
                    "config blob is {} bytes (max {MAX_CONFIG_LEN})",
                    self.config.len()
                ),
            })?;
        let mut out = Vec::with_capacity(32 + tool.len() + self.config.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&tool_len.to_le_bytes());
        out.extend_from_slice(tool);
        out.extend_from_slice(&cfg_len.to_le_bytes());
        out.extend_from_slice(&self.config);
        out.extend_from_slice(&self.config_hash.to_le_bytes());
        if self.version >= 2 {
            match &self.runner {
                None => out.push(0),
                Some(r) => {
                    out.push(1);
                    out.push(r.interpolation.map_or(0, Interpolation::code));
                    out.extend_from_slice(&r.publish_every.to_le_bytes());
                    out.extend_from_slice(&r.max_gap_s_bits.to_le_bytes());
                }
            }
        }
        let crc = crc32fast::hash(&out[MAGIC.len()..]);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }
}

/// Error writing or reading a recording.
#[derive(Debug, Error)]
pub enum RecordError {
    /// An I/O error (disk full, permission, device gone) at this file offset.
    #[error("I/O error at byte {offset}: {source}")]
    Io {
        /// File offset of the failed operation.
        offset: u64,
        /// The error.
        source: io::Error,
    },
    /// The writer failed earlier; it refuses to write more (the file may end in a torn record).
    #[error("recorder failed earlier at byte {offset}; no further records written")]
    WriterFailed {
        /// Offset of the failure.
        offset: u64,
    },
    /// Not a recording.
    #[error("not a drilltwin recording (bad magic)")]
    BadMagic,
    /// A format version this build cannot read.
    #[error("unsupported recording format version {found} (this build reads {supported})")]
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// Version supported.
        supported: u16,
    },
    /// The file ends inside the header.
    #[error("file ends inside the header (at byte {offset})")]
    TornHeader {
        /// Bytes available.
        offset: u64,
    },
    /// The header is malformed.
    #[error("bad header: {what}")]
    BadHeader {
        /// What is wrong.
        what: String,
    },
    /// The config blob does not match its hash.
    #[error("config hash mismatch (stored {stored:#018x}, computed {computed:#018x})")]
    ConfigHashMismatch {
        /// Hash in the header.
        stored: u64,
        /// Hash of the blob.
        computed: u64,
    },
    /// The file ends in the middle of a record (e.g. a crash while writing).
    #[error(
        "torn tail: file ends inside the record at byte {offset}, after {whole_records} whole records"
    )]
    TornTail {
        /// Offset of the torn record's start.
        offset: u64,
        /// Whole records before it.
        whole_records: u64,
    },
    /// A record whose CRC does not match its payload (skipped).
    #[error(
        "record {index} at byte {offset}: CRC mismatch (stored {stored:#010x}, computed {computed:#010x})"
    )]
    Corrupt {
        /// Offset of the record start.
        offset: u64,
        /// Record index (0-based).
        index: u64,
        /// CRC in the file.
        stored: u32,
        /// CRC of the payload read.
        computed: u32,
    },
    /// A length field over the limit (rejected unallocated; reading stops).
    #[error("record {index} at byte {offset}: length {len} exceeds the limit of {max} bytes")]
    Oversize {
        /// Offset of the record start.
        offset: u64,
        /// Record index.
        index: u64,
        /// Length field.
        len: u32,
        /// Limit.
        max: u32,
    },
    /// A record with a good CRC whose payload does not decode (skipped).
    #[error("record {index} at byte {offset}: payload does not decode: {message}")]
    Decode {
        /// Offset of the record start.
        offset: u64,
        /// Record index.
        index: u64,
        /// Decoder message.
        message: String,
    },
    /// A record could not be encoded, or is over the limit.
    #[error("cannot encode record {index}: {message}")]
    Encode {
        /// Index the record would have had.
        index: u64,
        /// What went wrong.
        message: String,
    },
    /// Writing the export output failed.
    #[error("export output: {0}")]
    Output(io::Error),
}

#[cfg(test)]
mod tests;

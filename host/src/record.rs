//! Session recording files: every input sample, estimate and event of a run, replayable and
//! exportable, robust to crashes (torn tails) and bit rot (per-record CRC).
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
//! | 1 (+ 13) | runner options present (1) or not (0); if present: u8 interpolation (1 hold, 2 linear), u32 publish interval in steps, u64 `f64::to_bits` of the gap that re-anchors the grid, s ([`RunnerOptions`]) |
//! | 4 | CRC32 of the header bytes after the magic, up to and including the previous field |
//!
//! Version 1 (no runner options) and 2 (runner options, `Estimate` v1) files are refused with
//! [`RecordError::UnsupportedVersion`]: their payloads use the layouts from before the
//! estimator (see [`FORMAT_VERSION_V1`]).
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

use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::Path;

use drilltwin_shared::config::fnv1a64;
use drilltwin_shared::{Estimate, SurfaceSample};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::output::Row;
use crate::output::csv::EstimateCsv;

/// The first 8 bytes of every recording.
pub const MAGIC: [u8; 8] = *b"DTWINREC";
/// The format version this build writes and reads: 3 = runner options in the header, records
/// with `Estimate` v2 (the estimator fields) and a config with the `[estimator]` section.
pub const FORMAT_VERSION: u16 = 3;
/// The oldest format whose header layout this build still parses: 1 (no runner options).
/// Versions 1 and 2 parse but are refused ([`RecordError::UnsupportedVersion`]): their records
/// and config blobs are postcard of the older `Estimate` / `Config` layouts, which this build
/// cannot decode. Re-run them with the build that wrote them (`Header::tool_version`).
pub const FORMAT_VERSION_V1: u16 = 1;
/// Default limit on a record's payload length, bytes (1 MiB).
pub const DEFAULT_MAX_RECORD_LEN: u32 = 1 << 20;
/// Limit on the header's config blob, bytes (16 MiB).
pub const MAX_CONFIG_LEN: u32 = 16 << 20;
/// Bytes of record framing before each payload (length + CRC).
pub const RECORD_HEAD_LEN: u64 = 8;

/// One recorded item.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Record {
    /// A surface sample as ingested (SI).
    Input(SurfaceSample),
    /// A twin estimate (SI).
    Estimate(Estimate),
    /// A discrete event (operator mark, mode change, …).
    Event {
        /// Time of the event, s.
        t_s: f64,
        /// Event code.
        code: u32,
    },
}

/// The kernel runner options that, with the configuration, determine the estimates of a
/// recording (what `drilltwin replay` needs to reproduce it without being told).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunnerOptions {
    /// Between-sample input: 1 hold, 2 linear (as [`drilltwin_shared::wire::interp_code`]).
    pub interp: u8,
    /// Publish interval, steps.
    pub publish_every: u32,
    /// The gap that re-anchors the grid, s, as `f64::to_bits`.
    pub max_gap_s_bits: u64,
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
                    out.push(r.interp);
                    out.extend_from_slice(&r.publish_every.to_le_bytes());
                    out.extend_from_slice(&r.max_gap_s_bits.to_le_bytes());
                }
            }
        }
        let crc = crc32fast::hash(&out[MAGIC.len()..]);
        out.extend_from_slice(&crc.to_le_bytes());
        Ok(out)
    }

    /// Read and check a header; returns it and its length in bytes.
    pub fn read(r: &mut impl Read) -> Result<(Self, u64), RecordError> {
        let mut hr = HeaderReader {
            r,
            offset: 0,
            crc: crc32fast::Hasher::new(),
        };
        let mut magic = [0u8; 8];
        hr.exact(&mut magic, false)?;
        if magic != MAGIC {
            return Err(RecordError::BadMagic);
        }
        let mut b2 = [0u8; 2];
        hr.exact(&mut b2, true)?;
        let version = u16::from_le_bytes(b2);
        if version != FORMAT_VERSION {
            return Err(RecordError::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        hr.exact(&mut b2, true)?;
        let mut tool = vec![0u8; usize::from(u16::from_le_bytes(b2))];
        hr.exact(&mut tool, true)?;
        let tool_version = String::from_utf8(tool).map_err(|_| RecordError::BadHeader {
            what: "tool version string is not UTF-8".into(),
        })?;
        let mut b4 = [0u8; 4];
        hr.exact(&mut b4, true)?;
        let cfg_len = u32::from_le_bytes(b4);
        if cfg_len > MAX_CONFIG_LEN {
            return Err(RecordError::BadHeader {
                what: format!("config blob length {cfg_len} exceeds {MAX_CONFIG_LEN}"),
            });
        }
        let mut config = Vec::new();
        hr.exact_vec(&mut config, cfg_len as usize)?;
        let mut b8 = [0u8; 8];
        hr.exact(&mut b8, true)?;
        let config_hash = u64::from_le_bytes(b8);
        let mut runner = None;
        if version >= 2 {
            let mut b1 = [0u8; 1];
            hr.exact(&mut b1, true)?;
            match b1[0] {
                0 => {}
                1 => {
                    hr.exact(&mut b1, true)?;
                    let interp = b1[0];
                    hr.exact(&mut b4, true)?;
                    let publish_every = u32::from_le_bytes(b4);
                    hr.exact(&mut b8, true)?;
                    runner = Some(RunnerOptions {
                        interp,
                        publish_every,
                        max_gap_s_bits: u64::from_le_bytes(b8),
                    });
                }
                other => {
                    return Err(RecordError::BadHeader {
                        what: format!("runner options flag is {other} (expected 0 or 1)"),
                    });
                }
            }
        }
        let computed_crc = hr.crc.clone().finalize();
        hr.exact(&mut b4, false)?;
        let stored_crc = u32::from_le_bytes(b4);
        if stored_crc != computed_crc {
            return Err(RecordError::BadHeader {
                what: format!(
                    "header CRC mismatch (stored {stored_crc:#010x}, computed {computed_crc:#010x})"
                ),
            });
        }
        let computed = fnv1a64(&config);
        if computed != config_hash {
            return Err(RecordError::ConfigHashMismatch {
                stored: config_hash,
                computed,
            });
        }
        let len = hr.offset;
        Ok((
            Self {
                version,
                tool_version,
                config,
                config_hash,
                runner,
            },
            len,
        ))
    }
}

struct HeaderReader<'a, R> {
    r: &'a mut R,
    offset: u64,
    crc: crc32fast::Hasher,
}

impl<R: Read> HeaderReader<'_, R> {
    fn exact(&mut self, buf: &mut [u8], hash: bool) -> Result<(), RecordError> {
        let n = read_full(&mut *self.r, buf).map_err(|source| RecordError::Io {
            offset: self.offset,
            source,
        })?;
        if n < buf.len() {
            return Err(RecordError::TornHeader {
                offset: self.offset + n as u64,
            });
        }
        if hash {
            self.crc.update(buf);
        }
        self.offset += n as u64;
        Ok(())
    }

    /// Read `len` bytes into `v`, growing it in steps so a lying length cannot force a large
    /// allocation before the bytes are actually there.
    fn exact_vec(&mut self, v: &mut Vec<u8>, len: usize) -> Result<(), RecordError> {
        const STEP: usize = 64 * 1024;
        while v.len() < len {
            let start = v.len();
            let n = STEP.min(len - start);
            v.resize(start + n, 0);
            self.exact(&mut v[start..], true)?;
        }
        Ok(())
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

/// Read until `buf` is full or the input ends; returns the bytes read.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k.min(buf.len() - n),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// When the writer pushes buffered bytes to the OS.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlushPolicy {
    /// Only when the buffer fills, on [`RecordWriter::flush`] and at the end (fastest).
    Buffered,
    /// After every record (a crash loses at most the record being written).
    EveryRecord,
    /// After every `n` records.
    Every(u32),
}

/// Writes a recording to any [`Write`]. I/O errors are returned, never panicked on; after the
/// first one the writer refuses further records ([`RecordError::WriterFailed`]), so a torn record
/// can only be the last thing in the file.
#[derive(Debug)]
pub struct RecordWriter<W: Write> {
    w: W,
    offset: u64,
    records: u64,
    policy: FlushPolicy,
    since_flush: u32,
    max_len: u32,
    scratch: Vec<u8>,
    failed_at: Option<u64>,
}

/// A recording written to a file through a buffer.
pub type Recorder = RecordWriter<BufWriter<File>>;

impl Recorder {
    /// Create (truncate) `path` and write the header; [`FlushPolicy::Buffered`].
    pub fn create(path: impl AsRef<Path>, header: &Header) -> Result<Self, RecordError> {
        let f = File::create(path).map_err(|source| RecordError::Io { offset: 0, source })?;
        Self::from_file(f, header)
    }

    /// Write the header to an open (empty) file; [`FlushPolicy::Buffered`].
    pub fn from_file(f: File, header: &Header) -> Result<Self, RecordError> {
        RecordWriter::new(BufWriter::with_capacity(64 * 1024, f), header)
    }

    /// Flush the buffer and ask the OS to put the data on disk.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.flush()?;
        let offset = self.offset;
        self.w
            .get_ref()
            .sync_all()
            .map_err(|source| RecordError::Io { offset, source })
    }
}

impl<W: Write> RecordWriter<W> {
    /// Write the header to `w` and return a writer for records.
    pub fn new(mut w: W, header: &Header) -> Result<Self, RecordError> {
        let bytes = header.encode()?;
        w.write_all(&bytes)
            .map_err(|source| RecordError::Io { offset: 0, source })?;
        Ok(Self {
            w,
            offset: bytes.len() as u64,
            records: 0,
            policy: FlushPolicy::Buffered,
            since_flush: 0,
            max_len: DEFAULT_MAX_RECORD_LEN,
            scratch: Vec::with_capacity(512),
            failed_at: None,
        })
    }

    /// Set the flush policy.
    pub fn with_policy(mut self, policy: FlushPolicy) -> Self {
        self.policy = policy;
        self
    }

    /// Records written so far.
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Bytes written so far (header included; some may still be buffered).
    pub fn bytes_written(&self) -> u64 {
        self.offset
    }

    fn io(&mut self, source: io::Error) -> RecordError {
        self.failed_at = Some(self.offset);
        RecordError::Io {
            offset: self.offset,
            source,
        }
    }

    /// Append one record.
    pub fn write(&mut self, rec: &Record) -> Result<(), RecordError> {
        if let Some(offset) = self.failed_at {
            return Err(RecordError::WriterFailed { offset });
        }
        self.scratch.clear();
        self.scratch
            .extend_from_slice(&[0u8; RECORD_HEAD_LEN as usize]);
        let buf = std::mem::take(&mut self.scratch);
        let mut buf = postcard::to_extend(rec, buf).map_err(|e| RecordError::Encode {
            index: self.records,
            message: e.to_string(),
        })?;
        let payload_len = buf.len() - RECORD_HEAD_LEN as usize;
        let len = u32::try_from(payload_len)
            .ok()
            .filter(|&n| n <= self.max_len)
            .ok_or_else(|| RecordError::Encode {
                index: self.records,
                message: format!("payload {payload_len} bytes exceeds {}", self.max_len),
            })?;
        let crc = crc32fast::hash(&buf[RECORD_HEAD_LEN as usize..]);
        buf[..4].copy_from_slice(&len.to_le_bytes());
        buf[4..8].copy_from_slice(&crc.to_le_bytes());
        let res = self.w.write_all(&buf);
        let n = buf.len() as u64;
        self.scratch = buf;
        if let Err(e) = res {
            return Err(self.io(e));
        }
        self.offset += n;
        self.records += 1;
        self.since_flush += 1;
        let due = match self.policy {
            FlushPolicy::Buffered => false,
            FlushPolicy::EveryRecord => true,
            FlushPolicy::Every(k) => self.since_flush >= k.max(1),
        };
        if due {
            self.flush()?;
        }
        Ok(())
    }

    /// Push buffered bytes to the underlying writer.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        if let Some(offset) = self.failed_at {
            return Err(RecordError::WriterFailed { offset });
        }
        self.since_flush = 0;
        match self.w.flush() {
            Ok(()) => Ok(()),
            Err(e) => Err(self.io(e)),
        }
    }

    /// Flush and return the underlying writer.
    pub fn into_inner(mut self) -> Result<W, RecordError> {
        self.flush()?;
        Ok(self.w)
    }
}

/// Reads a recording: the header on construction, then records as an iterator.
///
/// After [`RecordError::TornTail`], [`RecordError::Oversize`] or an I/O error the iteration
/// ends; after [`RecordError::Corrupt`] or [`RecordError::Decode`] it continues.
#[derive(Debug)]
pub struct RecordReader<R> {
    r: R,
    header: Header,
    offset: u64,
    index: u64,
    max_len: u32,
    buf: Vec<u8>,
    done: bool,
}

impl RecordReader<BufReader<File>> {
    /// Open a recording file.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let f = File::open(path).map_err(|source| RecordError::Io { offset: 0, source })?;
        Self::new(BufReader::with_capacity(64 * 1024, f))
    }
}

impl<R: Read> RecordReader<R> {
    /// Read and check the header.
    pub fn new(mut r: R) -> Result<Self, RecordError> {
        let (header, offset) = Header::read(&mut r)?;
        Ok(Self {
            r,
            header,
            offset,
            index: 0,
            max_len: DEFAULT_MAX_RECORD_LEN,
            buf: Vec::new(),
            done: false,
        })
    }

    /// Set the record length limit.
    pub fn with_max_record_len(mut self, max: u32) -> Self {
        self.max_len = max;
        self
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Offset of the next record.
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Whole records read so far (including corrupt ones).
    pub fn whole_records(&self) -> u64 {
        self.index
    }

    fn next_record(&mut self) -> Result<Option<Record>, RecordError> {
        let start = self.offset;
        let torn = RecordError::TornTail {
            offset: start,
            whole_records: self.index,
        };
        let mut head = [0u8; RECORD_HEAD_LEN as usize];
        let n = read_full(&mut self.r, &mut head).map_err(|source| RecordError::Io {
            offset: start,
            source,
        })?;
        if n == 0 {
            return Ok(None);
        }
        if n < head.len() {
            return Err(torn);
        }
        let [l0, l1, l2, l3, c0, c1, c2, c3] = head;
        let len = u32::from_le_bytes([l0, l1, l2, l3]);
        let stored = u32::from_le_bytes([c0, c1, c2, c3]);
        if len > self.max_len {
            return Err(RecordError::Oversize {
                offset: start,
                index: self.index,
                len,
                max: self.max_len,
            });
        }
        self.buf.resize(len as usize, 0);
        let n = read_full(&mut self.r, &mut self.buf).map_err(|source| RecordError::Io {
            offset: start + RECORD_HEAD_LEN,
            source,
        })?;
        if n < self.buf.len() {
            return Err(torn);
        }
        let index = self.index;
        self.index += 1;
        self.offset = start + RECORD_HEAD_LEN + u64::from(len);
        let computed = crc32fast::hash(&self.buf);
        if computed != stored {
            return Err(RecordError::Corrupt {
                offset: start,
                index,
                stored,
                computed,
            });
        }
        match postcard::from_bytes::<Record>(&self.buf) {
            Ok(rec) => Ok(Some(rec)),
            Err(e) => Err(RecordError::Decode {
                offset: start,
                index,
                message: e.to_string(),
            }),
        }
    }
}

impl<R: Read> Iterator for RecordReader<R> {
    type Item = Result<Record, RecordError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_record() {
            Ok(Some(rec)) => Some(Ok(rec)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                if !matches!(e, RecordError::Corrupt { .. } | RecordError::Decode { .. }) {
                    self.done = true;
                }
                Some(Err(e))
            }
        }
    }
}

/// What [`export_csv`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExportSummary {
    /// Estimate rows written.
    pub estimates: u64,
    /// Input and event records (not exported).
    pub other_records: u64,
    /// Records skipped as corrupt or undecodable.
    pub bad_records: u64,
    /// Problems met (messages of the first 16), e.g. a torn tail.
    pub problems: Vec<String>,
}

/// Write the estimates of a recording as CSV in display units (rpm, kN, kN·m; the columns of
/// the one display table, [`crate::output::Row::COLUMNS`], as in `timeseries.csv`). Corrupt records are skipped and a torn tail ends the export; both are
/// reported in the summary. I/O errors reading the recording or writing `out` are returned.
pub fn export_csv(
    reader: impl IntoIterator<Item = Result<Record, RecordError>>,
    out: impl Write,
) -> Result<ExportSummary, RecordError> {
    let out_err = |e: ::csv::Error| RecordError::Output(io::Error::other(e.to_string()));
    let mut w = EstimateCsv::new(out).map_err(out_err)?;
    let mut summary = ExportSummary::default();
    fn note(s: &mut ExportSummary, e: &RecordError) {
        if s.problems.len() < 16 {
            s.problems.push(e.to_string());
        }
    }
    for item in reader {
        let e = match item {
            Ok(Record::Estimate(e)) => e,
            Ok(_) => {
                summary.other_records += 1;
                continue;
            }
            Err(err @ (RecordError::Corrupt { .. } | RecordError::Decode { .. })) => {
                summary.bad_records += 1;
                note(&mut summary, &err);
                continue;
            }
            Err(err @ (RecordError::TornTail { .. } | RecordError::Oversize { .. })) => {
                note(&mut summary, &err);
                break;
            }
            Err(err) => return Err(err),
        };
        w.write(&Row::from_estimate(&e)).map_err(out_err)?;
        summary.estimates += 1;
    }
    w.flush().map_err(RecordError::Output)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::units::rad_s_to_rpm;
    use drilltwin_shared::{Channels, Health};

    fn sample(i: u64) -> SurfaceSample {
        let x = i as f64;
        SurfaceSample {
            seq: i,
            source_time_s: x * 0.01,
            receive_time_s: x * 0.01 + 1e-4,
            surface_speed_rad_s: 12.0 + x.sin(),
            surface_torque_nm: 15_000.0 + x,
            hook_load_n: 1.2e6 - x,
            wob_n: 1.0e5 + x.cos(),
            bit_depth_m: 2500.0 + x * 1e-3,
            flow_in_m3_s: 0.04,
            valid: Channels((i as u32) & Channels::ALL),
            tool_on: (i % 2) as u8,
            _pad: [0; 3],
        }
    }

    fn estimate(i: u64) -> Estimate {
        let x = i as f64;
        Estimate {
            time_s: x * 0.01,
            input_time_s: x * 0.01,
            surface_speed_rad_s: 12.0,
            hwdp_top_speed_rad_s: 11.0 + x.sin(),
            bha_top_speed_rad_s: 10.0,
            bit_speed_rad_s: 9.0 + x.cos(),
            bit_angular_accel_rad_s2: -3.0,
            bit_twist_rad: 20.0 + x,
            bit_torque_nm: 8_000.0,
            bit_force_n: 1.0e5,
            bit_axial_velocity_m_s: 0.01,
            surface_torque_nm: 16_000.0,
            hook_load_n: 1.1e6,
            max_contact_force_n: 3.0e3,
            max_contact_depth_m: 1500.0,
            severity: 0.8,
            residual: 1e-9,
            health: Health((i as u32) & 0x7ff),
            sweeps: (i % 50) as u32,
            stuck: i.is_multiple_of(3) as u8,
            torque_innovation_nm: -250.0,
            torque_innovation_rms_nm: 400.0,
            hook_load_innovation_n: 2.0e3,
            speed_correction_rad_s: core::f64::consts::PI / 30.0, // 1 rpm
            friction_scale: 1.25,
            wob_offset_n: -4.0e3,
            estimator: (i as u8) & 0x1f,
            ..Estimate::default()
        }
    }

    fn mixed(i: u64) -> Record {
        match i % 3 {
            0 => Record::Input(sample(i)),
            1 => Record::Estimate(estimate(i)),
            _ => Record::Event {
                t_s: i as f64,
                code: i as u32,
            },
        }
    }

    fn header() -> Header {
        Header::new("drilltwin 0.1.0-test", vec![1, 2, 3, 4, 5, 250])
    }

    /// A small recording in memory and the offset of every record boundary.
    fn small_file(n: u64) -> (Vec<u8>, Vec<u64>) {
        let mut w = RecordWriter::new(Vec::new(), &header()).unwrap();
        let mut bounds = vec![w.bytes_written()];
        for i in 0..n {
            w.write(&mixed(i)).unwrap();
            bounds.push(w.bytes_written());
        }
        (w.into_inner().unwrap(), bounds)
    }

    #[test]
    fn round_trip_ten_thousand_mixed_records() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.dtrec");
        let mut rec = Recorder::create(&path, &header()).unwrap();
        for i in 0..10_000 {
            rec.write(&mixed(i)).unwrap();
        }
        assert_eq!(rec.records(), 10_000);
        rec.finish().unwrap();

        let r = RecordReader::open(&path).unwrap();
        assert_eq!(r.header(), &header());
        assert_eq!(r.header().config_hash, fnv1a64(&[1, 2, 3, 4, 5, 250]));
        let back: Vec<Record> = r.map(|x| x.unwrap()).collect();
        assert_eq!(back.len(), 10_000);
        for (i, b) in back.iter().enumerate() {
            assert_eq!(*b, mixed(i as u64), "record {i}");
        }
    }

    #[test]
    fn truncation_at_every_byte_offset() {
        let (bytes, bounds) = small_file(6);
        let header_len = bounds[0] as usize;
        for cut in 0..=bytes.len() {
            let r = RecordReader::new(&bytes[..cut]);
            if cut < header_len {
                assert!(
                    matches!(r, Err(RecordError::TornHeader { .. })),
                    "cut {cut}: {:?}",
                    r.err()
                );
                continue;
            }
            let r = r.unwrap();
            let items: Vec<_> = r.collect();
            let whole = bounds.iter().filter(|&&b| b as usize <= cut).count() - 1;
            let recs: Vec<Record> = items
                .iter()
                .filter_map(|x| x.as_ref().ok().copied())
                .collect();
            assert_eq!(recs.len(), whole, "cut {cut}");
            for (i, r) in recs.iter().enumerate() {
                assert_eq!(*r, mixed(i as u64));
            }
            if bounds.contains(&(cut as u64)) {
                assert_eq!(items.len(), whole, "cut {cut}: clean end");
            } else {
                assert_eq!(items.len(), whole + 1);
                match items.last() {
                    Some(Err(RecordError::TornTail {
                        offset,
                        whole_records,
                    })) => {
                        assert_eq!(*offset, bounds[whole], "cut {cut}");
                        assert_eq!(*whole_records, whole as u64);
                    }
                    other => panic!("cut {cut}: {other:?}"),
                }
            }
        }
    }

    #[test]
    fn bit_flip_in_payload_is_reported_and_skipped() {
        let (mut bytes, bounds) = small_file(5);
        let at = bounds[2] as usize + RECORD_HEAD_LEN as usize + 3;
        bytes[at] ^= 0x10;
        let items: Vec<_> = RecordReader::new(&bytes[..]).unwrap().collect();
        assert_eq!(items.len(), 5);
        match &items[2] {
            Err(RecordError::Corrupt { offset, index, .. }) => {
                assert_eq!((*offset, *index), (bounds[2], 2));
            }
            other => panic!("{other:?}"),
        }
        for i in [0, 1, 3, 4] {
            assert_eq!(*items[i].as_ref().unwrap(), mixed(i as u64));
        }
    }

    #[test]
    fn any_single_byte_corruption_never_panics() {
        let (bytes, _) = small_file(4);
        for at in 0..bytes.len() {
            for flip in [0x01u8, 0x80, 0xff] {
                let mut b = bytes.clone();
                b[at] ^= flip;
                if let Ok(r) = RecordReader::new(&b[..]) {
                    let n = r.take(100).count();
                    assert!(n <= 5, "byte {at}");
                }
            }
        }
    }

    #[test]
    fn absurd_length_field_is_rejected_unallocated() {
        let (mut bytes, bounds) = small_file(3);
        let at = bounds[1] as usize;
        bytes[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let mut r = RecordReader::new(&bytes[..]).unwrap();
        assert_eq!(r.next().unwrap().unwrap(), mixed(0));
        match r.next() {
            Some(Err(RecordError::Oversize {
                offset,
                index,
                len,
                max,
            })) => {
                assert_eq!(
                    (offset, index, len, max),
                    (bounds[1], 1, u32::MAX, DEFAULT_MAX_RECORD_LEN)
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(r.buf.capacity() < 4096);
        assert!(r.next().is_none());

        // A configurable, smaller limit.
        let (bytes, _) = small_file(1);
        let mut r = RecordReader::new(&bytes[..])
            .unwrap()
            .with_max_record_len(8);
        assert!(matches!(
            r.next(),
            Some(Err(RecordError::Oversize { max: 8, .. }))
        ));
    }

    #[test]
    fn header_checks() {
        let (bytes, bounds) = small_file(0);
        assert_eq!(bytes.len() as u64, bounds[0]);
        let mut b = bytes.clone();
        b[0] = b'X';
        assert!(matches!(
            RecordReader::new(&b[..]),
            Err(RecordError::BadMagic)
        ));
        let mut b = bytes.clone();
        b[8] = 9;
        assert!(matches!(
            RecordReader::new(&b[..]),
            Err(RecordError::UnsupportedVersion {
                found: 9,
                supported: FORMAT_VERSION
            })
        ));
        // A config byte changed: CRC catches it.
        let mut b = bytes.clone();
        let cfg_at = 8 + 2 + 2 + "drilltwin 0.1.0-test".len() + 4;
        b[cfg_at] ^= 1;
        assert!(matches!(
            RecordReader::new(&b[..]),
            Err(RecordError::BadHeader { .. })
        ));
        // A hash that does not match its blob.
        let mut h = header();
        h.config_hash ^= 1;
        let b = h.encode().unwrap();
        assert!(matches!(
            RecordReader::new(&b[..]),
            Err(RecordError::ConfigHashMismatch { .. })
        ));
        // An absurd config length is rejected before allocating.
        let mut b = bytes;
        b[cfg_at - 4..cfg_at].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            RecordReader::new(&b[..]),
            Err(RecordError::BadHeader { .. })
        ));
        // An empty file.
        assert!(matches!(
            RecordReader::new(&[][..]),
            Err(RecordError::TornHeader { offset: 0 })
        ));
    }

    /// A writer that accepts `room` bytes, then fails like a full disk.
    struct FullDisk {
        room: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.room == 0 {
                return Err(io::Error::new(
                    io::ErrorKind::StorageFull,
                    "no space left on device",
                ));
            }
            let n = buf.len().min(self.room);
            self.room -= n;
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn io_errors_are_returned_not_panicked() {
        let mut w = RecordWriter::new(FullDisk { room: 300 }, &header()).unwrap();
        let mut err = None;
        for i in 0..100 {
            if let Err(e) = w.write(&mixed(i)) {
                err = Some((i, e));
                break;
            }
        }
        let (i, e) = err.expect("the disk fills up");
        assert!(i > 0);
        assert!(matches!(e, RecordError::Io { .. }), "{e}");
        assert!(e.to_string().contains("no space left"));
        // The writer is poisoned: nothing more is appended after a torn record.
        assert!(matches!(
            w.write(&mixed(0)),
            Err(RecordError::WriterFailed { .. })
        ));
        assert!(matches!(w.flush(), Err(RecordError::WriterFailed { .. })));

        // The header itself does not fit.
        assert!(matches!(
            RecordWriter::new(FullDisk { room: 4 }, &header()),
            Err(RecordError::Io { offset: 0, .. })
        ));

        // A real device that is always full (Linux), through the buffered file recorder.
        if Path::new("/dev/full").exists() {
            let mut rec = Recorder::create("/dev/full", &header()).unwrap();
            let mut failed = false;
            for i in 0..10_000 {
                if rec.write(&mixed(i)).is_err() {
                    failed = true;
                    break;
                }
            }
            if !failed {
                failed = rec.flush().is_err();
            }
            assert!(failed);
        }
    }

    #[test]
    fn version_3_keeps_the_runner_options_and_older_versions_are_refused() {
        let runner = RunnerOptions {
            interp: 1,
            publish_every: 7,
            max_gap_s_bits: 60.0f64.to_bits(),
        };
        // Version 3 with and without runner options.
        for r in [Some(runner), None] {
            let h = header().with_runner(r);
            let mut w = RecordWriter::new(Vec::new(), &h).unwrap();
            w.write(&mixed(0)).unwrap();
            let bytes = w.into_inner().unwrap();
            let rd = RecordReader::new(&bytes[..]).unwrap();
            assert_eq!(rd.header().version, FORMAT_VERSION);
            assert_eq!(rd.header().runner, r);
            assert_eq!(rd.header(), &h);
            let recs: Vec<Record> = rd.map(|x| x.unwrap()).collect();
            assert_eq!(recs, [mixed(0)]);
        }
        // A version 1 file, byte for byte as the first format wrote it, and a version 2 header:
        // their payloads are the pre-estimator layouts, so both are refused by version.
        let mut v1 = Vec::new();
        v1.extend_from_slice(&MAGIC);
        v1.extend_from_slice(&1u16.to_le_bytes());
        let tool = b"drilltwin 0.1.0";
        v1.extend_from_slice(&(tool.len() as u16).to_le_bytes());
        v1.extend_from_slice(tool);
        let cfg = [9u8, 8, 7];
        v1.extend_from_slice(&3u32.to_le_bytes());
        v1.extend_from_slice(&cfg);
        v1.extend_from_slice(&fnv1a64(&cfg).to_le_bytes());
        let crc = crc32fast::hash(&v1[8..]);
        v1.extend_from_slice(&crc.to_le_bytes());
        let mut h1 = Header::new("drilltwin 0.1.0", cfg.to_vec());
        h1.version = FORMAT_VERSION_V1;
        assert_eq!(h1.encode().unwrap(), v1, "v1 encoding is unchanged");
        let mut h2 = header().with_runner(Some(runner));
        h2.version = 2;
        for (old, bytes) in [(1u16, v1), (2, h2.encode().unwrap())] {
            match RecordReader::new(&bytes[..]) {
                Err(e @ RecordError::UnsupportedVersion { found, supported }) => {
                    assert_eq!((found, supported), (old, FORMAT_VERSION));
                    assert!(e.to_string().contains(&format!("version {old}")), "{e}");
                }
                other => panic!("version {old}: {other:?}"),
            }
        }
        // A bad runner flag is a header error naming the field.
        let mut b = header().encode().unwrap();
        let at = b.len() - 5;
        b[at] = 7;
        match RecordReader::new(&b[..]) {
            Err(RecordError::BadHeader { what }) => {
                assert!(what.contains("runner options flag is 7"))
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn flush_policies() {
        #[derive(Default)]
        struct Count {
            flushes: usize,
        }
        impl Write for Count {
            fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
                Ok(buf.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                self.flushes += 1;
                Ok(())
            }
        }
        for (policy, expect) in [
            (FlushPolicy::Buffered, 0),
            (FlushPolicy::EveryRecord, 10),
            (FlushPolicy::Every(3), 3),
        ] {
            let mut w = RecordWriter::new(Count::default(), &header())
                .unwrap()
                .with_policy(policy);
            for i in 0..10 {
                w.write(&mixed(i)).unwrap();
            }
            assert_eq!(w.w.flushes, expect, "{policy:?}");
        }
    }

    #[test]
    fn export_csv_in_display_units() {
        let (mut bytes, bounds) = small_file(7); // estimates at 1, 4; record 6 torn below
        bytes.truncate(bounds[7] as usize - 2);
        let mut out = Vec::new();
        let summary = export_csv(RecordReader::new(&bytes[..]).unwrap(), &mut out).unwrap();
        assert_eq!(summary.estimates, 2);
        assert_eq!(summary.other_records, 4);
        assert_eq!(summary.problems.len(), 1);
        assert!(
            summary.problems[0].starts_with("torn tail"),
            "{:?}",
            summary.problems
        );

        let text = String::from_utf8(out).unwrap();
        let mut rdr = ::csv::Reader::from_reader(text.as_bytes());
        let headers: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(headers, Row::COLUMNS);
        let rows: Vec<::csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 2);
        let col = |name: &str| Row::COLUMNS.iter().position(|c| *c == name).unwrap();
        let get = |name: &str| rows[0][col(name)].parse::<f64>().unwrap();
        let e = estimate(1);
        assert!((get("surface_rpm") - rad_s_to_rpm(12.0)).abs() < 1e-9);
        assert_eq!(get("bit_torque_knm"), 8.0);
        assert_eq!(get("surface_torque_knm"), 16.0);
        assert_eq!(get("bit_force_kn"), 100.0);
        assert_eq!(get("hookload_kn"), 1100.0);
        assert_eq!(get("max_contact_force_kn"), 3.0);
        assert_eq!(get("bit_twist_rad"), e.bit_twist_rad);
        assert_eq!(get("health_bits"), f64::from(e.health.0));
        assert_eq!(get("stuck_flag"), 0.0);
        // The estimator's fields, in display units.
        assert_eq!(get("torque_innovation_knm"), -0.25);
        assert_eq!(get("torque_innovation_rms_knm"), 0.4);
        assert_eq!(get("hookload_innovation_kn"), 2.0);
        assert!((get("speed_correction_rpm") - 1.0).abs() < 1e-12);
        assert_eq!(get("friction_scale_ratio"), 1.25);
        assert_eq!(get("wob_offset_kn"), -4.0);
        assert_eq!(get("estimator_bits"), f64::from(e.estimator));
        assert_ne!(
            e.estimator, 0,
            "the test estimate must carry estimator bits"
        );
    }
}

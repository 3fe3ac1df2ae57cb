//! Writing a recording ([`RecordWriter`], [`Recorder`] for a buffered file): the header, then
//! `[length][CRC][postcard payload]` per record, flushed per [`FlushPolicy`]. I/O errors are
//! returned, never panicked on, and poison the writer (a torn record can only be last).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use super::{DEFAULT_MAX_RECORD_LEN, Header, RECORD_HEAD_LEN, Record, RecordError};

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
    pub(super) w: W,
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

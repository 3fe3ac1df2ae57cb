//! Reading a recording: the header (magic, version, CRC, config hash) and then the records as
//! an iterator ([`RecordReader`]) that survives damage: a torn tail ends it, a corrupt record
//! is reported and skipped, an oversize length is refused before anything is allocated;
//! [`read`] takes a whole file into a [`Recording`].

use std::fs::File;
use std::io::{self, BufReader, Read};
use std::path::Path;

use anyhow::Context;
use drilltwin_shared::config::fnv1a64;
use drilltwin_shared::wire::{Interpolation, RunnerOptions};
use drilltwin_shared::{Estimate, SurfaceSample};

use super::{
    DEFAULT_MAX_RECORD_LEN, EV_RECONNECTED, FORMAT_VERSION, Header, MAGIC, MAX_CONFIG_LEN,
    RECORD_HEAD_LEN, Record, RecordError,
};

impl Header {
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
                    let interpolation = Interpolation::from_code(u32::from(b1[0]));
                    hr.exact(&mut b4, true)?;
                    let publish_every = u32::from_le_bytes(b4);
                    hr.exact(&mut b8, true)?;
                    runner = Some(RunnerOptions {
                        interpolation,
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
    pub(super) buf: Vec<u8>,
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

/// Where an estimate sits in a session: which kernel served it (`segment`, counting kernel
/// restarts, each of which starts a fresh twin) and its sequence number from that kernel.
/// `replay` compares estimates with equal keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EstimateKey {
    /// Kernels that served the session before this one (0 for the first).
    pub segment: u32,
    /// [`drilltwin_shared::wire::EstimateMsg::seq`].
    pub seq: u64,
}

/// A recording, read whole.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Header.
    pub header: Header,
    /// Inputs, in order.
    pub inputs: Vec<SurfaceSample>,
    /// Estimates, in order.
    pub estimates: Vec<Estimate>,
    /// The key of each of `estimates` (same index): the kernel segment (the number of
    /// [`super::EV_RECONNECTED`] events before it) and the kernel's sequence number.
    pub estimate_keys: Vec<EstimateKey>,
    /// Events `(t_s, code)`.
    pub events: Vec<(f64, u32)>,
    /// Problems met (corrupt records, torn tail).
    pub problems: Vec<String>,
}

/// Read a whole recording (damaged records are skipped and listed in `problems`).
pub fn read(path: &Path) -> anyhow::Result<Recording> {
    let r = RecordReader::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let header = r.header().clone();
    let mut rec = Recording {
        header,
        inputs: Vec::new(),
        estimates: Vec::new(),
        estimate_keys: Vec::new(),
        events: Vec::new(),
        problems: Vec::new(),
    };
    let mut segment = 0u32;
    for item in r {
        match item {
            Ok(Record::Input(s)) => rec.inputs.push(s),
            Ok(Record::Estimate { seq, estimate }) => {
                rec.estimates.push(estimate);
                rec.estimate_keys.push(EstimateKey { segment, seq });
            }
            Ok(Record::Event { t_s, code }) => {
                segment += u32::from(code == EV_RECONNECTED);
                rec.events.push((t_s, code));
            }
            Err(e) => rec.problems.push(e.to_string()),
        }
    }
    Ok(rec)
}

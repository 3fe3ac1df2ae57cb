//! Recording reader: arbitrary bytes as a recording file, and (first byte odd) a structure-aware
//! mode that writes a valid recording with fuzzed header strings and record payloads (correct
//! CRCs, so the postcard decoder is reached), then flips a bit, overwrites a length field and/or
//! truncates it where the fuzz bytes say. Asserted: errors, never a panic; after an error that
//! ends reading the iterator stays ended; heap use stays within the record-length limit plus a
//! bound proportional to the input (a lying length field must not allocate unboundedly).
#![no_main]

use drilltwin_fuzz::{Bytes, HeapProbe, TrackingAlloc};
use drilltwin_host::record::{
    DEFAULT_MAX_RECORD_LEN, Header, RECORD_HEAD_LEN, RecordError, RecordReader,
};
use libfuzzer_sys::fuzz_target;

#[global_allocator]
static A: TrackingAlloc = TrackingAlloc;

fn build(b: &mut Bytes<'_>) -> Vec<u8> {
    let n = usize::from(b.u8() % 32);
    let tool = String::from_utf8_lossy(b.take(n)).into_owned();
    let n = usize::from(b.u8());
    let cfg = b.take(n).to_vec();
    let mut out = Header::new(tool, cfg)
        .encode()
        .expect("small header encodes");
    // Records with fuzzed payloads and correct CRCs.
    let records = b.u8() % 16;
    for _ in 0..records {
        let n = usize::from(b.u8());
        let payload = b.take(n);
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc(payload).to_le_bytes());
        out.extend_from_slice(payload);
    }
    // Damage: flip a bit, overwrite 4 bytes with a length, truncate.
    let ops = b.u8();
    if ops & 1 == 1 && !out.is_empty() {
        let i = usize::from(b.u16()) % out.len();
        out[i] ^= 1 << (b.u8() % 8);
    }
    if ops & 2 == 2 && out.len() >= 4 {
        let i = usize::from(b.u16()) % (out.len() - 3);
        let len = match b.u8() % 4 {
            0 => u32::MAX,
            1 => DEFAULT_MAX_RECORD_LEN,
            2 => DEFAULT_MAX_RECORD_LEN + 1,
            _ => u32::from(b.u16()),
        };
        out[i..i + 4].copy_from_slice(&len.to_le_bytes());
    }
    if ops & 4 == 4 && !out.is_empty() {
        let n = usize::from(b.u16()) % out.len();
        out.truncate(n);
    }
    out
}

fn crc(bytes: &[u8]) -> u32 {
    // CRC-32 (IEEE), as the recording format uses (crc32fast).
    let mut c = !0u32;
    for &x in bytes {
        c ^= u32::from(x);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                (c >> 1) ^ 0xEDB8_8320
            } else {
                c >> 1
            };
        }
    }
    !c
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let file = if b.u8() & 1 == 1 {
        build(&mut b)
    } else {
        b.rest().to_vec()
    };
    let probe = HeapProbe::start();
    if let Ok(r) = RecordReader::new(file.as_slice()) {
        let mut ended = false;
        let mut n = 0u64;
        for item in r {
            assert!(!ended, "records after an error that ends reading");
            n += 1;
            if let Err(e) = item {
                let _ = e.to_string();
                ended = !matches!(e, RecordError::Corrupt { .. } | RecordError::Decode { .. });
            }
            assert!(n <= file.len() as u64 / RECORD_HEAD_LEN + 1);
        }
    }
    let heap = probe.finish();
    assert!(
        heap.peak_above_start <= DEFAULT_MAX_RECORD_LEN as usize + 128 * 1024 + 4 * file.len(),
        "heap {heap:?} for a {}-byte file",
        file.len()
    );
});

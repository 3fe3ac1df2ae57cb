//! WITS0 stream parser: arbitrary bytes fed in arbitrary chunks (first byte: chunk size and
//! limits preset). Asserted: no panic; after `finish` every line is accounted for exactly once;
//! every valid channel value of an emitted frame is finite; a frame holds at most the
//! configured number of lines; heap use stays within a bound proportional to the input.
#![no_main]

use drilltwin_fuzz::{Bytes, HeapProbe, TrackingAlloc};
use drilltwin_host::ingest::wits0::{Frame, Wits0Config, Wits0Parser, Wits0Reader};
use drilltwin_host::ingest::{Channel, ChannelValue};
use libfuzzer_sys::fuzz_target;

#[global_allocator]
static A: TrackingAlloc = TrackingAlloc;

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let mode = b.u8();
    let chunk = 1 + usize::from(b.u8());
    let mut cfg = Wits0Config::default();
    if mode & 1 == 1 {
        // Small limits so the fuzzer reaches the oversize paths.
        cfg.max_line_len = 8;
        cfg.max_frame_lines = 3;
        cfg.max_diagnostics = 2;
    }
    let max_frame_lines = cfg.max_frame_lines;
    let stream = b.rest();
    let probe = HeapProbe::start();
    let mut p = Wits0Parser::new(cfg.clone());
    let mut frames = Vec::new();
    for c in stream.chunks(chunk) {
        p.feed(c, &mut frames);
    }
    p.finish(&mut frames);
    let heap = probe.finish();
    let s = *p.stats();
    assert_eq!(s.lines_accounted(), s.lines, "{s:?}");
    assert_eq!(s.frames_ok, frames.len() as u64);
    for f in &frames {
        assert!(
            (f.items_mapped + f.nulls + f.items_unmapped + f.bad_lines) as usize <= max_frame_lines
        );
        for ch in Channel::ALL {
            if let ChannelValue::Value(v) = f.update.get(ch) {
                assert!(v.is_finite(), "{ch}: {v}");
            }
        }
    }
    // Diagnostics, the line buffer and the frames: bounded by the input, not amplified.
    let bound =
        64 * 1024 + 16 * stream.len() + 2 * frames.capacity() * std::mem::size_of::<Frame>();
    assert!(
        heap.peak_above_start <= bound,
        "heap {heap:?} for {} bytes",
        stream.len()
    );
    // The reader over the same bytes yields the same frames.
    let r: Vec<_> = Wits0Reader::new(stream, cfg)
        .map(|f| f.expect("no I/O error"))
        .collect();
    assert_eq!(r, frames);
});

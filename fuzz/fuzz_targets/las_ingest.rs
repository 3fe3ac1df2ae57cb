//! LAS ingest: arbitrary bytes as a LAS 2.0 file (first byte: strict / a small line limit of
//! 64–1024 bytes instead of the default 64 KiB). Asserted: no panic; the row accounting adds up;
//! sample sequence numbers count from 0; every time stamp and every valid channel value is
//! finite; heap use is bounded by a constant that depends on the line limit and the curve count
//! bound, not on the input's size (the header's curves are kept: 256 KiB + 64 B per byte of the
//! limit, or of the input when that is shorter, plus 96 B per input byte for the curve table).
#![no_main]

use drilltwin_fuzz::{Bytes, HeapProbe, TrackingAlloc};
use drilltwin_host::ingest::csv::CsvOptions;
use drilltwin_host::ingest::{Channel, las};
use libfuzzer_sys::fuzz_target;

#[global_allocator]
static A: TrackingAlloc = TrackingAlloc;

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let mode = b.u8();
    let rest = b.rest();
    let mut opts = CsvOptions {
        strict: mode & 1 == 1,
        ..CsvOptions::default()
    };
    if mode & 8 == 8 {
        opts.max_line_bytes = 64 * (1 + usize::from(mode >> 4));
    }
    let limit = opts.max_line_bytes;
    let probe = HeapProbe::start();
    let Ok(mut rdr) = las::reader(rest, opts) else {
        return;
    };
    let mut n = 0u64;
    while let Some(item) = rdr.next() {
        let Ok(s) = item else { continue };
        assert_eq!(s.seq, n);
        n += 1;
        assert!(s.source_time_s.is_finite());
        for ch in Channel::ALL {
            if let Some(v) = ch.get(&s) {
                assert!(v.is_finite(), "{ch} = {v}");
            }
        }
    }
    let st = *rdr.stats();
    assert_eq!(
        st.rows,
        st.rows_ok + st.rows_bad + st.rows_skipped,
        "{st:?}"
    );
    if mode & 1 == 0 {
        assert_eq!(n, st.rows_ok + st.rows_bad, "{st:?}");
    }
    let heap = probe.finish();
    assert!(
        heap.peak_above_start <= 256 * 1024 + 64 * rest.len().min(limit) + 96 * rest.len(),
        "heap {heap:?} for {} bytes, line limit {limit}",
        rest.len()
    );
});

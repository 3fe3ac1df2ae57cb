//! WITSML log ingest: arbitrary bytes as a WITSML 1.4.1 `log` document (first byte: strict or
//! not). Asserted: no panic; the row accounting adds up; sample sequence numbers count from 0;
//! every time stamp and every valid channel value is finite; heap use is linear in the input
//! (the document is parsed whole: 1 MiB + 256 B per input byte), never more.
#![no_main]

use drilltwin_fuzz::{Bytes, HeapProbe, TrackingAlloc};
use drilltwin_host::ingest::csv::CsvOptions;
use drilltwin_host::ingest::{Channel, witsml_log};
use libfuzzer_sys::fuzz_target;

#[global_allocator]
static A: TrackingAlloc = TrackingAlloc;

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let mode = b.u8();
    let rest = b.rest();
    let opts = CsvOptions {
        strict: mode & 1 == 1,
        ..CsvOptions::default()
    };
    let probe = HeapProbe::start();
    let Ok(mut rdr) = witsml_log::reader(rest, opts) else {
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
        heap.peak_above_start <= 1024 * 1024 + 256 * rest.len(),
        "heap {heap:?} for {} bytes",
        rest.len()
    );
});

//! `drilltwin replay` as a CI gate (issue 16, FINDINGS M11): a recording whose estimates differ
//! from the replay exits non-zero, and estimates are paired by the kernel's sequence number, so
//! one estimate record lost to a flipped byte is one unmatched estimate, not thousands of
//! differences.

use crate::procs as common;

use std::path::Path;
use std::time::Duration;

use common::{Proc, host_args, samples, small_config, write_csv};
use drilltwin::host::link::instance::remove_instance_files;
use drilltwin::host::record::{Record, RecordReader};

const T: Duration = Duration::from_secs(60);

/// Record a live session of `n` samples (kernel + host processes) into `rec`.
fn record_session(dir: &Path, inst: &str, n: usize, rec: &Path) {
    let cfg = small_config(dir);
    let csv = dir.join("in.csv");
    write_csv(&csv, &samples(n, 0.0, 1.0e-3));
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max");
    args.extend(["--record", rec.to_str().unwrap()]);
    let mut h = Proc::spawn("host", &args, None);
    assert!(h.wait(T).success(), "{}", h.stderr_text());
    k.term();
    assert!(k.wait(T).success(), "{}", k.stderr_text());
    remove_instance_files(inst);
}

/// Flip one byte inside the payload of the estimate record with sequence number `seq`;
/// returns its offset.
fn corrupt_estimate(rec: &Path, seq: u64) -> u64 {
    let mut r = RecordReader::open(rec).unwrap();
    let at = loop {
        let start = r.offset();
        match r.next() {
            Some(Ok(Record::Estimate { seq: s, .. })) if s == seq => break start,
            Some(Ok(_)) => {}
            other => panic!("no estimate {seq} in the recording: {other:?}"),
        }
    };
    let mut bytes = std::fs::read(rec).unwrap();
    bytes[at as usize + 8 + 12] ^= 0x40;
    std::fs::write(rec, bytes).unwrap();
    at
}

#[test]
fn replay_pairs_estimates_by_seq_and_exits_non_zero_on_a_lost_record() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("s.rec");
    record_session(dir.path(), "t_replay_seq", 3000, &rec);
    // Intact: identical, exit 0.
    let mut p = Proc::spawn(
        "replay-ok",
        &["replay", rec.to_str().unwrap(), "--inproc"],
        None,
    );
    assert!(p.wait(T).success(), "{}", p.stderr_text());
    assert!(
        p.stdout_text().contains("bit-identical"),
        "{}",
        p.stdout_text()
    );

    // One estimate record in the middle lost to a flipped byte.
    let at = corrupt_estimate(&rec, 1500);
    let mut p = Proc::spawn(
        "replay-bad",
        &["replay", rec.to_str().unwrap(), "--inproc"],
        None,
    );
    let status = p.wait(T);
    let out = p.stdout_text();
    let err = p.stderr_text();
    eprintln!("REPLAY of a recording with estimate 1500 corrupt (byte {at}):\n{out}\n{err}");
    assert!(
        !status.success(),
        "a differing replay must exit non-zero:\n{out}\n{err}"
    );
    assert!(err.contains("replay differs"), "{err}");
    // Aligned by seq: every other estimate is compared and identical; the lost one is named.
    assert!(out.contains("0 differ"), "{out}");
    assert!(out.contains("1 only in the replay (seq 1500)"), "{out}");
    assert!(out.contains("CRC mismatch"), "{out}");
}

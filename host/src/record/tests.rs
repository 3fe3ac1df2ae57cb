//! The recording format round trip and its damage cases: truncation at every byte, bit flips,
//! absurd lengths, header checks, full disks, versions, flush policies, and the export.

use std::io::{self, Write};
use std::path::Path;

use super::*;
use crate::output::Row;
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
        block_position_m: 20.0 - 0.01 * x,
        hole_depth_m: 3000.5 + x,
        speed_setpoint_rad_s: 12.0,
        standpipe_pressure_pa: 2.0e7 + x,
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
        1 => Record::Estimate {
            seq: i,
            estimate: estimate(i),
        },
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
    // A flipped byte in the header is an error; in a record's CRC or payload, that record is
    // reported and the other three read (four items); in a length field, framing is lost and
    // the rest of the file is read as whatever frames it happens to hold, each taking at
    // least its 8-byte head, so the iteration still ends.
    let (bytes, bounds) = small_file(4);
    let in_length_field = |at: usize| {
        bounds[..4]
            .iter()
            .any(|&b| (b as usize..b as usize + 4).contains(&at))
    };
    for at in 0..bytes.len() {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut b = bytes.clone();
            b[at] ^= flip;
            let r = RecordReader::new(&b[..]);
            if at < bounds[0] as usize {
                assert!(r.is_err(), "header byte {at}");
                continue;
            }
            let n = r.unwrap().take(1000).count();
            if in_length_field(at) {
                assert!(
                    n <= bytes.len() / RECORD_HEAD_LEN as usize + 1,
                    "byte {at}: {n}"
                );
            } else {
                assert_eq!(n, 4, "byte {at}");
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
        interpolation: Some(Interpolation::Hold),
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
    // their payloads are the pre-estimator layouts, so both are refused by version (and so are
    // versions 3 and 4: older config layouts, estimate records without their seq).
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
    let mut h3 = header().with_runner(Some(runner));
    h3.version = 3;
    let mut h4 = header().with_runner(Some(runner));
    h4.version = 4;
    let mut h5 = header().with_runner(Some(runner));
    h5.version = 5;
    for (old, bytes) in [
        (1u16, v1),
        (2, h2.encode().unwrap()),
        (3, h3.encode().unwrap()),
        (4, h4.encode().unwrap()),
        (5, h5.encode().unwrap()),
    ] {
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
    assert_eq!(headers, crate::output::csv::columns());
    let rows: Vec<::csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| Row::COLUMNS.iter().position(|c| *c == name).unwrap();
    let get = |name: &str| rows[0][col(name)].parse::<f64>().unwrap();
    let e = estimate(1);
    // Numbers are written at their column's precision (output::columns::precision): within
    // half the last digit written.
    assert!((get("surface_rpm") - rad_s_to_rpm(12.0)).abs() <= 0.005);
    assert_eq!(get("bit_torque_knm"), 8.0);
    assert_eq!(get("surface_torque_knm"), 16.0);
    assert_eq!(get("bit_force_kn"), 100.0);
    assert_eq!(get("hookload_kn"), 1100.0);
    assert_eq!(get("max_contact_force_kn"), 3.0);
    assert!((get("bit_twist_rad") - e.bit_twist_rad).abs() <= 0.5e-5);
    assert_eq!(get("health_bits"), f64::from(e.health.0));
    assert_eq!(get("stuck_flag"), 0.0);
    // The estimator's fields, in display units.
    assert_eq!(get("torque_innovation_knm"), -0.25);
    assert_eq!(get("torque_innovation_rms_knm"), 0.4);
    assert_eq!(get("hookload_innovation_kn"), 2.0);
    assert!((get("speed_correction_rpm") - 1.0).abs() <= 0.005);
    assert_eq!(get("friction_scale_ratio"), 1.25);
    assert_eq!(get("wob_offset_kn"), -4.0);
    assert_eq!(get("estimator_bits"), f64::from(e.estimator));
    assert_ne!(
        e.estimator, 0,
        "the test estimate must carry estimator bits"
    );
}

/// `export --inputs`: the recorded surface samples come back through the CSV reader as they
/// were recorded — every channel, valid or empty, the time, at full precision.
#[test]
fn export_inputs_csv_reads_back_as_the_recorded_samples() {
    use crate::ingest::Channel;
    use crate::ingest::csv::{CsvOptions, CsvSurfaceReader, RIG_WRITER_COLUMNS};
    let mut w = RecordWriter::new(Vec::new(), &header()).unwrap();
    let mut recorded = Vec::new();
    for i in 0..9u64 {
        let mut s = sample(i);
        // Every rig channel valid, but one channel missing in some samples.
        s.valid = Channels(Channels::EVERY & !if i % 4 == 1 { Channels::WOB } else { 0 });
        w.write(&Record::Input(s)).unwrap();
        recorded.push(s);
        w.write(&Record::Estimate {
            seq: i,
            estimate: estimate(i),
        })
        .unwrap();
    }
    let bytes = w.into_inner().unwrap();
    let mut out = Vec::new();
    let summary = export_inputs_csv(RecordReader::new(&bytes[..]).unwrap(), &mut out).unwrap();
    assert_eq!((summary.inputs, summary.estimates), (9, 0));
    assert_eq!(summary.other_records, 9);
    let text = String::from_utf8(out).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let expect: Vec<&str> = RIG_WRITER_COLUMNS
        .iter()
        .chain(INPUT_EXTRA_COLUMNS.iter())
        .copied()
        .collect();
    assert_eq!(head, expect);
    let back: Vec<SurfaceSample> = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default())
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(back.len(), recorded.len());
    for (b, r) in back.iter().zip(&recorded) {
        assert_eq!(b.source_time_s, r.source_time_s);
        for ch in Channel::ALL {
            match (ch.get(b), ch.get(r)) {
                (Some(x), Some(y)) => assert!(
                    (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                    "{ch:?} sample {}: {x} read back, {y} recorded",
                    r.seq
                ),
                (x, y) => assert_eq!(x.is_some(), y.is_some(), "{ch:?} sample {}", r.seq),
            }
        }
    }
    // The sequence numbers ride along in their own column.
    let seq_col = head.iter().position(|c| *c == "input_seq").unwrap();
    let seqs: Vec<u64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(seq_col).unwrap().parse().unwrap())
        .collect();
    assert_eq!(seqs, (0..9).collect::<Vec<u64>>());
}

//! The CSV reader and writer: the header rule, units, time formats, bad input, the line bound,
//! strict mode, the mapping file, and the round trip.

use std::io::Read;

use drilltwin_shared::SurfaceSample;

use super::super::{Channel, ChannelUpdate};

use super::*;
use drilltwin_shared::Channels;
use std::f64::consts::PI;

fn read(text: &str, opts: CsvOptions) -> (Vec<SurfaceSample>, CsvStats, Vec<String>) {
    let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
    let v: Vec<SurfaceSample> = r.by_ref().map(|s| s.unwrap()).collect();
    let d = r.diagnostics().map(|e| e.to_string()).collect();
    (v, *r.stats(), d)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

#[test]
fn header_rule() {
    let cases: &[(&str, &str, Option<&str>)] = &[
        ("surface_rpm", "surface", Some("rpm")),
        ("rpm [rpm]", "rpm", Some("rpm")),
        ("torque_knm", "torque", Some("knm")),
        ("torque (kN.m)", "torque", Some("kN.m")),
        ("hookload_klbf", "hookload", Some("klbf")),
        ("flow_in_l_min", "flow_in", Some("l/min")),
        ("rop_m_h", "rop", Some("m/h")),
        ("bit_depth_m", "bit_depth", Some("m")),
        ("t_s", "t", Some("s")),
        ("tool_on", "tool_on", None),
        ("sensor_1", "sensor_1", None),
        (" Hook Load [KDN] ", "Hook Load", Some("KDN")),
    ];
    for &(h, name, unit) in cases {
        assert_eq!(
            split_header(h),
            (name.to_string(), unit.map(String::from)),
            "{h}"
        );
    }
    assert!(matches!(
        resolve_header("surface_rpm"),
        Ok(ColumnTarget::Channel(Channel::SurfaceSpeed, _))
    ));
    assert!(matches!(
        resolve_header("rpm"),
        Ok(ColumnTarget::Channel(Channel::SurfaceSpeed, _))
    ));
    assert_eq!(resolve_header("comment"), Ok(ColumnTarget::Ignore));
    assert_eq!(
        resolve_header("wob").unwrap_err().to_string(),
        "column `wob` (wob) has no unit; write e.g. `wob_<unit>` or `wob [<unit>]`"
    );
    assert_eq!(
        resolve_header("wob [kPa]").unwrap_err().to_string(),
        "column `wob [kPa]`: unit `kPa` measures pressure, expected force"
    );
}

/// The rig-state channels of wire v2 from CSV headers, each in a non-SI unit converted by the one
/// unit table: block position in ft, hole depth in ft, speed set-point in rpm, standpipe
/// pressure in psi and in bar, flow in L/min and bit depth in m; empty cells stay invalid (NaN).
#[test]
fn reads_rig_state_channels_with_units() {
    let text = "time [s],block_position_ft,hole_depth_ft,bit_depth_m,speed_setpoint_rpm,\
                standpipe_pressure_psi,flow_in_l_min\n\
                0.0,100,10000,3000.5,120,3000,2400\n\
                0.01,,,,,,\n";
    let (v, _, d) = read(text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    let s = &v[0];
    assert!(close(s.block_position_m, 30.48));
    assert!(close(s.hole_depth_m, 3048.0));
    assert_eq!(s.bit_depth_m, 3000.5);
    assert!(close(s.speed_setpoint_rad_s, 4.0 * PI));
    assert!(close(s.standpipe_pressure_pa, 3000.0 * 6_894.757_293_168));
    assert!(close(s.flow_in_m3_s, 0.04));
    assert_eq!(
        s.valid,
        Channels(
            Channels::BLOCK_POSITION
                | Channels::HOLE_DEPTH
                | Channels::DEPTH
                | Channels::SPEED_SETPOINT
                | Channels::STANDPIPE_PRESSURE
                | Channels::FLOW
        )
    );
    let s = &v[1];
    assert_eq!(s.valid, Channels(0));
    assert!(s.block_position_m.is_nan() && s.hole_depth_m.is_nan());
    assert!(s.speed_setpoint_rad_s.is_nan() && s.standpipe_pressure_pa.is_nan());
    // Aliases and bracketed units; a wrong quantity is an error naming the column.
    let text = "t_s,BPOS [m],DMEA [m],SPP [bar],rpm_setpoint [rad/s]\n1,12.5,2000,200,3\n";
    let (v, _, d) = read(text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    assert_eq!((v[0].block_position_m, v[0].hole_depth_m), (12.5, 2000.0));
    assert!(close(v[0].standpipe_pressure_pa, 2.0e7));
    assert_eq!(v[0].speed_setpoint_rad_s, 3.0);
    assert_eq!(
        resolve_header("block_position [kN]")
            .unwrap_err()
            .to_string(),
        "column `block_position [kN]`: unit `kN` measures force, expected length"
    );
    assert_eq!(
        resolve_header("standpipe_pressure_m")
            .unwrap_err()
            .to_string(),
        "column `standpipe_pressure_m`: unit `m` measures length, expected pressure"
    );
}

#[test]
fn reads_units_from_headers() {
    let text = "t_s,surface_rpm,torque (kN.m),hookload_klbf,wob [KDN],bit_depth_ft,flow_in_gpm,tool_on,comment\n\
                0.0,60,10,100,2,1000,500,1,x\n\
                0.5,,,,,,,0,y\n";
    let (v, st, d) = read(text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(v.len(), 2);
    let s = &v[0];
    assert_eq!(s.seq, 0);
    assert!(close(s.surface_speed_rad_s, 2.0 * PI));
    assert_eq!(s.surface_torque_nm, 10_000.0);
    assert!(close(s.hook_load_n, 444_822.161_526_05));
    assert_eq!(s.wob_n, 20_000.0);
    assert!(close(s.bit_depth_m, 304.8));
    assert!(close(s.flow_in_m3_s, 500.0 * 3.785_411_784e-3 / 60.0));
    assert_eq!((s.tool_on, s.valid), (1, Channels(Channels::ALL)));
    // Empty cells: invalid, NaN, never zero.
    let s = &v[1];
    assert_eq!((s.seq, s.source_time_s), (1, 0.5));
    assert_eq!(s.valid, Channels(Channels::TOOL));
    assert!(s.wob_n.is_nan() && s.surface_speed_rad_s.is_nan());
    assert_eq!(
        st,
        CsvStats {
            rows: 2,
            rows_ok: 2,
            cells_null: 6,
            ..CsvStats::default()
        }
    );
}

#[test]
fn iso_time_relative_to_first_sample() {
    let text = "time,rpm\n\
                2024-03-01T12:00:00.250Z,60\n\
                2024-03-01T13:00:01.250+01:00,61\n\
                2024-03-01T12:00:02.750Z,62\n";
    let mut r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
    let t: Vec<f64> = r.by_ref().map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, vec![0.0, 1.0, 2.5]);
    let origin = r.time_origin().unwrap();
    assert_eq!(origin.unix_timestamp(), 1_709_294_400);
}

#[test]
fn bad_rows_are_counted_and_reported() {
    let text = "t_s,surface_rpm,wob_kn\n\
                0,60,10\n\
                1,sixty,10\n\
                ,60,10\n\
                2,60\n\
                3,-999.25,NaN\n\
                x,1,1\n\
                4,inf,1\n";
    let (v, st, d) = read(text, CsvOptions::default());
    assert_eq!(
        v.iter().map(|s| s.source_time_s).collect::<Vec<_>>(),
        vec![0.0, 1.0, 3.0, 4.0]
    );
    assert_eq!(
        v.iter().map(|s| s.seq).collect::<Vec<_>>(),
        vec![0, 1, 2, 3]
    );
    assert_eq!(v[1].valid, Channels(Channels::WOB));
    assert_eq!(v[2].valid, Channels(0));
    assert_eq!(
        st,
        CsvStats {
            rows: 7,
            rows_ok: 2,
            rows_bad: 2,
            rows_skipped: 3,
            cells_null: 2,
            cells_bad: 2
        }
    );
    assert_eq!(
        d,
        vec![
            "line 3, column `surface_rpm`: bad value `sixty`",
            "line 4, column `t_s`: no time value (row skipped)",
            "line 5: 2 fields, header has 3 (row skipped)",
            "line 7, column `t_s`: bad value `x`",
            "line 8, column `surface_rpm`: bad value `inf`",
        ]
    );
}

#[test]
fn strict_mode_fails_on_first_error() {
    let text = "t_s,surface_rpm\n0,60\n1,bad\n2,60\n";
    let opts = CsvOptions {
        strict: true,
        ..CsvOptions::default()
    };
    let r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
    let v: Vec<_> = r.collect();
    assert_eq!(v.len(), 2);
    assert!(v[0].is_ok());
    assert_eq!(
        v[1].as_ref().unwrap_err().to_string(),
        "line 3, column `surface_rpm`: bad value `bad`"
    );
}

#[test]
fn header_errors() {
    let e = |t: &str| {
        CsvSurfaceReader::new(t.as_bytes(), CsvOptions::default())
            .err()
            .unwrap()
    };
    assert_eq!(e("surface_rpm\n1\n"), CsvError::NoTimeColumn);
    assert!(matches!(
        e("t_s,wob_kn,wob [KDN]\n"),
        CsvError::DuplicateChannel { .. }
    ));
    assert!(matches!(e("t_s,t\n"), CsvError::DuplicateChannel { .. }));
    assert!(matches!(e("t_s,torque\n"), CsvError::MissingUnit { .. }));
}

#[test]
fn mapping_file() {
    let toml = r#"
        [columns]
        "TIME" = { channel = "time", unit = "iso8601" }
        "Surface RPM" = { channel = "surface_speed", unit = "RPM" }
        "TQ" = { channel = "surface_torque", unit = "kft.lbf" }
        "WOB" = { channel = "wob", unit = "kkgf" }
        "rop_m_h" = { channel = "ignore" }
    "#;
    let mapping = CsvMapping::from_toml_str(toml).unwrap();
    let text = "time,surface rpm,tq,wob,rop_m_h,hookload_kn\n\
                2024-03-01T00:00:00Z,120,1,10,5,500\n";
    let opts = CsvOptions {
        mapping: Some(mapping),
        ..CsvOptions::default()
    };
    let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
    assert_eq!(r.ignored_columns(), ["rop_m_h".to_string()]);
    let s = r.next().unwrap().unwrap();
    assert!(close(s.surface_speed_rad_s, 4.0 * PI));
    assert!(close(s.surface_torque_nm, 1_355.817_948_331_4));
    assert!(close(s.wob_n, 98_066.5));
    assert_eq!(s.hook_load_n, 500_000.0);

    let bad = "[columns]\nX = { channel = \"warp_drive\", unit = \"kN\" }\n";
    assert_eq!(
        CsvMapping::from_toml_str(bad).unwrap_err().to_string(),
        "mapping file: column `X`: unknown channel `warp_drive`"
    );
    let bad = "[columns]\nX = { channel = \"wob\", unit = \"rpm\" }\n";
    assert!(matches!(
        CsvMapping::from_toml_str(bad),
        Err(CsvError::Unit { .. })
    ));
    assert!(matches!(
        CsvMapping::from_toml_str("columns = 3"),
        Err(CsvError::Mapping { .. })
    ));
}

#[test]
fn writer_round_trip() {
    let mut samples = Vec::new();
    for i in 0..50u64 {
        let mut u = ChannelUpdate::new();
        let x = i as f64;
        if i % 3 != 0 {
            u.set(Channel::SurfaceSpeed, 0.1 * x + 1.0 / 3.0);
        }
        if i % 4 != 1 {
            u.set(Channel::SurfaceTorque, 1234.5678 * x);
        }
        u.set(Channel::HookLoad, 1.0e6 + x * PI);
        if i % 5 != 2 {
            u.set(Channel::Wob, 5.0e4 * x.sin());
        }
        u.set(Channel::BitDepth, 2500.0 + x * 0.01);
        if i % 7 != 3 {
            u.set(Channel::FlowIn, 0.04 + x * 1e-4);
        }
        if i % 2 == 0 {
            u.set(Channel::ToolOn, (i % 4 == 0) as u8 as f64);
        }
        samples.push(u.to_sample(i, 0.01 * x + 100.0, 0.01 * x + 100.0));
    }
    let mut buf = Vec::new();
    write_samples(&mut buf, &samples).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.starts_with(
        "t_s,surface_rpm,surface_torque_knm,hookload_kn,wob_kn,bit_depth_m,flow_in_l_min,tool_on\n"
    ));
    let (back, st, d) = read(&text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(st.rows_ok, 50);
    assert_eq!(back.len(), samples.len());
    for (a, b) in samples.iter().zip(&back) {
        assert_eq!((a.seq, a.valid, a.tool_on), (b.seq, b.valid, b.tool_on));
        assert_eq!(a.source_time_s, b.source_time_s);
        for ch in Channel::ALL {
            match (ch.get(a), ch.get(b)) {
                (Some(x), Some(y)) => {
                    assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{ch}")
                }
                (None, None) => {}
                other => panic!("{ch}: {other:?}"),
            }
        }
    }
}

#[test]
fn fixture_header_units() {
    let text = include_str!("../../../tests/data/surface_header_units.csv");
    let (v, st, d) = read(text, CsvOptions::default());
    assert_eq!(v.len(), 3);
    assert!(close(v[0].hook_load_n, 152.0 * 9_806.65));
    assert_eq!(v[1].source_time_s, 1.0);
    assert!(!v[1].valid.has(Channels::TORQUE));
    assert!(!v[2].valid.has(Channels::SPEED)); // -999.25 sentinel
    assert!(!v[2].valid.has(Channels::WOB)); // `bad`
    assert_eq!(
        st,
        CsvStats {
            rows: 3,
            rows_ok: 2,
            rows_bad: 1,
            cells_null: 2,
            cells_bad: 1,
            ..CsvStats::default()
        }
    );
    assert_eq!(d, vec!["line 4, column `WOB (kkgf)`: bad value `bad`"]);
}

#[test]
fn fixture_mnemonics_with_mapping_file() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let mapping = CsvMapping::from_path(format!("{dir}/surface_mnemonics.toml")).unwrap();
    let opts = CsvOptions {
        mapping: Some(mapping),
        strict: true,
        ..CsvOptions::default()
    };
    let r = CsvSurfaceReader::from_path(format!("{dir}/surface_mnemonics.csv"), opts).unwrap();
    let v: Vec<SurfaceSample> = r.map(|s| s.unwrap()).collect();
    assert_eq!(v.len(), 2);
    assert!(close(v[0].surface_speed_rad_s, 3.0 * PI));
    assert!(close(v[0].surface_torque_nm, 15.0 * 1_355.817_948_331_4));
    assert!(close(v[0].hook_load_n, 300.0 * 4_448.221_615_260_5));
    assert!(close(v[1].bit_depth_m, 8000.5 * 0.3048));
    assert!(close(v[1].flow_in_m3_s, 600.0 * 3.785_411_784e-3 / 60.0));
    assert_eq!(v[1].valid.0, Channels::ALL & !Channels::TOOL);
}

fn with_limit(limit: usize) -> CsvOptions {
    CsvOptions {
        max_line_bytes: limit,
        ..CsvOptions::default()
    }
}

#[test]
fn line_at_the_limit_is_accepted_one_byte_over_is_fatal() {
    let header = "t_s,surface_rpm,comment";
    let row = |len: usize| {
        let mut r = String::from("1,60,");
        r.push_str(&"x".repeat(len - r.len()));
        r
    };
    let limit = 100;
    for (term, n) in [("\n", 1), ("\r\n", 2), ("", 0)] {
        // At the limit (the terminator not counted): read, also at the end of the file.
        let text = format!("{header}\n0,60,a\n{}{term}", row(limit));
        let (v, st, d) = read(&text, with_limit(limit));
        assert!(d.is_empty(), "{d:?}");
        assert_eq!((v.len(), st.rows_ok), (2, 2), "terminator {term:?}");

        // One byte over: the row before it is read, then one error, then the end.
        let text = format!("{header}\n0,60,a\n{}{term}2,60,b\n", row(limit + 1));
        let mut r = CsvSurfaceReader::new(text.as_bytes(), with_limit(limit)).unwrap();
        assert_eq!(r.next().unwrap().unwrap().source_time_s, 0.0);
        let e = r.next().unwrap().unwrap_err();
        assert_eq!(
            e,
            CsvError::LineTooLong {
                line: 3,
                limit_bytes: limit
            }
        );
        assert_eq!(
            e.to_string(),
            "line 3: line longer than the limit of 100 bytes; the rest of the file is not read"
        );
        assert!(r.next().is_none());
        assert_eq!(
            *r.stats(),
            CsvStats {
                rows: 2,
                rows_ok: 1,
                rows_skipped: 1,
                ..CsvStats::default()
            },
            "terminator {term:?} ({n} bytes)"
        );
    }
    // Strict mode: the same error.
    let text = format!("{header}\n{}\n", row(limit + 1));
    let opts = CsvOptions {
        strict: true,
        ..with_limit(limit)
    };
    let v: Vec<_> = CsvSurfaceReader::new(text.as_bytes(), opts)
        .unwrap()
        .collect();
    assert_eq!(
        v,
        vec![Err(CsvError::LineTooLong {
            line: 2,
            limit_bytes: limit
        })]
    );
    // An over-long header.
    let text = format!("t_s,{}\n0\n", "c".repeat(limit));
    assert_eq!(
        CsvSurfaceReader::new(text.as_bytes(), with_limit(limit)).err(),
        Some(CsvError::LineTooLong {
            line: 1,
            limit_bytes: limit
        })
    );
}

#[test]
fn quoted_line_breaks_do_not_end_the_line() {
    // A quoted field with line breaks is one record: its bytes count together, and the
    // error names the line on which the record starts.
    let limit = 40;
    let field = format!("\"{}\"", "ab\n".repeat(12)); // 38 bytes
    let ok = format!("t_s,comment\n0,{field}\n1,\"say \"\"hi\"\"\"\n");
    let (v, st, d) = read(&ok, with_limit(limit));
    assert!(d.is_empty(), "{d:?}");
    assert_eq!((v.len(), st.rows_ok), (2, 2));
    let long = format!("t_s,comment\n0,\"{}\"\n1,x\n", "ab\n".repeat(13));
    let mut r = CsvSurfaceReader::new(long.as_bytes(), with_limit(limit)).unwrap();
    assert_eq!(
        r.next(),
        Some(Err(CsvError::LineTooLong {
            line: 2,
            limit_bytes: limit
        }))
    );
    // A stray quote inside an unquoted field is literal (as for the csv crate): the line
    // ends at its line break.
    let text = format!("t_s,comment\n0,a\"b\n{}", "1,x\n".repeat(100));
    let (v, st, _) = read(&text, with_limit(limit));
    assert_eq!((v.len(), st.rows_ok, st.rows_skipped), (101, 101, 0));
}

/// A header, a 10 MB line (`7777…`) and a short last line, generated as read; counts the
/// bytes taken from it.
struct LongLine {
    header: &'static [u8],
    pos: usize,
}

const LONG: usize = 10_000_000;

impl Read for LongLine {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let end = self.header.len() + LONG;
        let tail = b"\n2,60\n";
        let mut n = 0;
        for b in buf.iter_mut() {
            *b = match self.pos {
                p if p < self.header.len() => self.header[p],
                p if p < end => b'7',
                p if p < end + tail.len() => tail[p - end],
                _ => break,
            };
            self.pos += 1;
            n += 1;
        }
        Ok(n)
    }
}

#[test]
fn a_10_mb_line_fails_fast_with_bounded_memory() {
    // Without the bound the csv crate would buffer the whole line (10 MB here, without end
    // in general). With it the reader stops after reading at most the limit and one read
    // buffer of the line: that is all it can have buffered.
    let src = LongLine {
        header: b"t_s,surface_rpm\n0,60\n1,",
        pos: 0,
    };
    let mut r = CsvSurfaceReader::new(src, CsvOptions::default()).unwrap();
    assert!(r.next().unwrap().is_ok());
    assert_eq!(
        r.next(),
        Some(Err(CsvError::LineTooLong {
            line: 3,
            limit_bytes: DEFAULT_MAX_LINE_BYTES
        }))
    );
    assert!(r.next().is_none());
    let Records::Csv(rdr) = &r.rdr else {
        unreachable!("a CSV reader")
    };
    let taken = rdr.get_ref().inner.get_ref().1.pos;
    assert!(
        taken <= DEFAULT_MAX_LINE_BYTES + 64 * 1024,
        "read {taken} bytes of a 10 MB line"
    );
    assert_eq!((r.stats().rows, r.stats().rows_skipped), (2, 1));
}

#[test]
fn datetime_forms() {
    assert!(parse_datetime("2024-03-01T12:00:00.250Z").is_some());
    assert!(parse_datetime("2024-03-01T12:00:00+02:00").is_some());
    assert!(parse_datetime("2024-03-01T12:00:00").is_some());
    assert!(parse_datetime("yesterday").is_none());
    // Spreadsheet / EDR style: a space instead of `T`, `/` in the date, a space before the offset.
    let iso = parse_datetime("2024-03-01T12:00:00.250Z").unwrap();
    assert_eq!(parse_datetime("2024-03-01 12:00:00.250"), Some(iso));
    assert_eq!(parse_datetime("2024/03/01 12:00:00.250"), Some(iso));
    assert_eq!(parse_datetime("2024-03-01 12:00:00.250 Z"), Some(iso));
    assert_eq!(parse_datetime("2024-03-01 14:00:00.250 +02:00"), Some(iso));
    assert!(parse_datetime("2024-03-01 noon").is_none());
}

#[test]
fn space_separated_iso_times_are_read() {
    // FINDINGS' iso_space.csv: every row was refused.
    let text =
        "time,rpm\n2024-03-01 12:00:00,60\n2024-03-01 12:00:00.5,61\n2024-03-01 12:00:01,62\n";
    let (v, st, d) = read(text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    let t: Vec<f64> = v.iter().map(|s| s.source_time_s).collect();
    assert_eq!(t, vec![0.0, 0.5, 1.0]);
    assert_eq!(st.rows_ok, 3);
}

#[test]
fn delimiter_is_sniffed_and_decimal_comma_accepted_with_it() {
    assert_eq!(sniff_delimiter(b"t_s;rpm;\"a,b\"\n"), b';');
    assert_eq!(sniff_delimiter(b"t_s\trpm\ttorque_knm\n"), b'\t');
    assert_eq!(sniff_delimiter(b"t_s,rpm\n"), b',');
    assert_eq!(sniff_delimiter(b"t_s\n"), b',');
    let text = "t_s;surface_rpm;torque_knm\n0,5;60;12,25\n1;61;12\n";
    let mut r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
    assert_eq!(r.delimiter(), b';');
    let v: Vec<SurfaceSample> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(v[0].source_time_s, 0.5);
    assert_eq!(v[0].surface_torque_nm, 12_250.0);
    assert_eq!(v[1].surface_torque_nm, 12_000.0);
    let text = "t_s\tsurface_rpm\n0\t60\n";
    let (v, _, d) = read(text, CsvOptions::default());
    assert!(
        d.is_empty() && close(v[0].surface_speed_rad_s, 2.0 * PI),
        "{d:?}"
    );
    // With `,` as the delimiter a comma is never a decimal point; a given delimiter wins.
    let text = "t_s;rpm\n0;60\n";
    let opts = CsvOptions {
        delimiter: Some(b','),
        ..CsvOptions::default()
    };
    assert!(CsvSurfaceReader::new(text.as_bytes(), opts).is_err());
}

#[test]
fn a_units_row_under_the_header_gives_the_units() {
    let text = "Time,RPM,TQ,Hook Load,WOB,Comment\n\
                s,rpm,kft.lbf,(klbf),t,\n\
                0,60,10,100,14,x\n\
                1,61,11,101,15,y\n";
    let mapping = CsvMapping::from_toml_str(
        "[columns]\n\"TQ\" = { channel = \"surface_torque\", unit = \"kft.lbf\" }\n",
    )
    .unwrap();
    let opts = CsvOptions {
        mapping: Some(mapping),
        ..CsvOptions::default()
    };
    let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
    assert!(r.has_units_row());
    let ch: Vec<(Channel, String, &str)> = r
        .channels()
        .into_iter()
        .map(|(c, h, u)| (c, h.to_string(), u.canonical))
        .collect();
    assert_eq!(
        ch,
        vec![
            (Channel::SurfaceSpeed, "RPM [rpm]".to_string(), "rpm"),
            (
                Channel::SurfaceTorque,
                "TQ [kft.lbf]".to_string(),
                "kft.lbf"
            ),
            (Channel::HookLoad, "Hook Load [klbf]".to_string(), "klbf"),
            (Channel::Wob, "WOB [t]".to_string(), "kkgf"),
        ]
    );
    let v: Vec<SurfaceSample> = r.by_ref().map(Result::unwrap).collect();
    // The units row is not a data row.
    assert_eq!(v.len(), 2);
    assert_eq!(r.stats().rows, 2);
    assert!(close(v[0].surface_speed_rad_s, 2.0 * PI));
    assert!(close(v[0].wob_n, 14.0 * 9_806.65));
    // Line numbers stay the file's: the first data row is line 3.
    let text = "Time,RPM\ns,rpm\n0,60\n1,sixty\n";
    let (_, _, d) = read(text, CsvOptions::default());
    assert_eq!(
        d,
        vec!["line 4, column `RPM [rpm]`: bad value `sixty`".to_string()]
    );
    // A header with its own unit must agree with the row.
    let text = "Time,RPM (rpm)\ns,rad/s\n0,60\n";
    let e = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).err();
    assert!(
        matches!(e, Some(CsvError::UnitsRowDisagrees { .. })),
        "{e:?}"
    );
    // A first data row is never a units row.
    let text = "t_s,surface_rpm\n0,60\n";
    let r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
    assert!(!r.has_units_row());
}

#[test]
fn time_units_and_tonnes() {
    let text = "t_ms,surface_rpm,wob_tonne\n0,60,10\n250,60,10\n";
    let (v, _, d) = read(text, CsvOptions::default());
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(v[1].source_time_s, 0.25);
    assert!(close(v[0].wob_n, 98_066.5));
    let text = "time (min),surface_rpm\n0,60\n1.5,60\n";
    let (v, _, _) = read(text, CsvOptions::default());
    assert_eq!(v[1].source_time_s, 90.0);
}

#[test]
fn time_going_back_is_reported_with_its_line_and_skipped_or_segmented() {
    let text = "t_s,surface_rpm\n0,60\n1,60\n2,60\n0,60\n1,60\n2,60\n3,60\n";
    // Skip: the rows are passed on (the source's time gate drops them), one warning per run.
    let mut r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
    let t: Vec<f64> = r.by_ref().map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, vec![0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 3.0]);
    assert_eq!(r.time_back_rows(), 2);
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(d.len(), 1, "{d:?}");
    assert!(
        d[0].starts_with("line 5: time went back by 2.000 s; rows are dropped"),
        "{d:?}"
    );
    // Segment: a new segment one step after the last row, its spacing kept.
    let opts = CsvOptions {
        time_back: TimeBack::Segment,
        ..CsvOptions::default()
    };
    let mut r = CsvSurfaceReader::new(text.as_bytes(), opts).unwrap();
    let t: Vec<f64> = r.by_ref().map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert_eq!(r.time_back_rows(), 1);
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(
        d,
        vec!["line 5: time went back by 2.000 s; a new segment starts here, its times shifted by 3.000 s".to_string()]
    );
}

#[test]
fn null_and_bad_cells_are_counted_per_column() {
    let text = "t_s,surface_rpm,torque_knm,wob_kn\n0,60,,1\n1,60,nan,x\n2,,-999.25,2\n";
    let mut r = CsvSurfaceReader::new(text.as_bytes(), CsvOptions::default()).unwrap();
    let _: Vec<_> = r.by_ref().collect();
    let c: Vec<(String, u64, u64)> = r
        .column_counts()
        .into_iter()
        .map(|c| (c.header, c.null, c.bad))
        .collect();
    assert_eq!(
        c,
        vec![
            ("surface_rpm".to_string(), 1, 0),
            ("torque_knm".to_string(), 3, 0),
            ("wob_kn".to_string(), 0, 1),
        ]
    );
}

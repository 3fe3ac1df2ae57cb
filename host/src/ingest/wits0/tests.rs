//! The WITS0 parser, reader and writer: frames split anywhere, nulls, malformed and hostile
//! input, bounds, Pason headers, the item map, the round trip.

use std::io::{self, Read};

use super::super::{Channel, ChannelUpdate};

use super::super::ChannelValue;
use super::*;
use drilltwin_shared::Channels;
use std::f64::consts::PI;

fn parse_all(cfg: Wits0Config, input: &[u8]) -> (Vec<Frame>, Wits0Parser) {
    let mut p = Wits0Parser::new(cfg);
    let mut out = Vec::new();
    p.feed(input, &mut out);
    p.finish(&mut out);
    (out, p)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

fn value(f: &Frame, ch: Channel) -> f64 {
    f.update
        .value(ch)
        .unwrap_or_else(|| panic!("{ch} missing: {:?}", f.update.get(ch)))
}

/// Golden test: every record-01 item code of the metric preset, with its unit conversion.
#[test]
fn golden_record01_metric() {
    let map = ItemMap::record01_metric();
    let pinned: Vec<(u16, Channel, &str)> = map
        .entries()
        .iter()
        .map(|m| (m.code, m.channel, m.unit.canonical))
        .collect();
    assert_eq!(
        pinned,
        vec![
            (108, Channel::BitDepth, "m"),
            (110, Channel::HoleDepth, "m"),
            (113, Channel::Rop, "m/h"),
            (114, Channel::HookLoad, "kdaN"),
            (116, Channel::Wob, "kdaN"),
            (118, Channel::SurfaceTorque, "kN.m"),
            (120, Channel::SurfaceSpeed, "rpm"),
            (121, Channel::StandpipePressure, "kPa"),
            (130, Channel::FlowIn, "L/min"),
        ]
    );
    let input = b"&&\r\n0108 2512.5\r\n0110 2600\r\n0113 36\r\n0114 150\r\n0116 12.5\r\n\
0118 25\r\n0120 120\r\n0121 20000\r\n0130 3000\r\n!!\r\n";
    let (frames, p) = parse_all(Wits0Config::default(), input);
    assert_eq!(frames.len(), 1, "{:?}", p.diagnostics().collect::<Vec<_>>());
    let f = &frames[0];
    assert_eq!(value(f, Channel::BitDepth), 2512.5);
    assert_eq!(value(f, Channel::HoleDepth), 2600.0);
    assert!(close(value(f, Channel::Rop), 0.01));
    // KDN is 10 kN: 150 KDN = 1.5 MN, 12.5 KDN = 125 kN.
    assert_eq!(value(f, Channel::HookLoad), 1.5e6);
    assert_eq!(value(f, Channel::Wob), 1.25e5);
    assert_eq!(value(f, Channel::SurfaceTorque), 25_000.0);
    assert!(close(value(f, Channel::SurfaceSpeed), 4.0 * PI));
    assert_eq!(value(f, Channel::StandpipePressure), 2.0e7);
    assert!(close(value(f, Channel::FlowIn), 0.05));
    assert_eq!(f.items_mapped, 9);
    assert_eq!(p.stats().items_mapped, 9);
    assert_eq!(p.stats().frames_ok, 1);
    assert_eq!(p.stats().lines_malformed(), 0);

    let s = f.to_sample(7, 1.0, 2.0);
    assert_eq!(s.seq, 7);
    assert_eq!(
        s.valid,
        Channels(
            Channels::DEPTH
                | Channels::HOOK_LOAD
                | Channels::WOB
                | Channels::TORQUE
                | Channels::SPEED
                | Channels::FLOW
        )
    );
    assert_eq!(s.hook_load_n, 1.5e6);
    assert!(!s.valid.has(Channels::TOOL));
}

/// Golden test: the FPS preset.
#[test]
fn golden_record01_fps() {
    let cfg = Wits0Config {
        items: ItemMap::record01_fps(),
        ..Wits0Config::default()
    };
    let input = b"&&\n0108 1000\n0110 1100\n0113 100\n0114 300\n0116 20\n0118 15\n0120 90\n\
0121 3000\n0130 600\n!!\n";
    let (frames, _) = parse_all(cfg, input);
    let f = &frames[0];
    assert!(close(value(f, Channel::BitDepth), 304.8));
    assert!(close(value(f, Channel::HoleDepth), 335.28));
    assert!(close(value(f, Channel::Rop), 30.48 / 3600.0));
    assert!(close(
        value(f, Channel::HookLoad),
        300.0 * 4_448.221_615_260_5
    ));
    assert!(close(value(f, Channel::Wob), 20.0 * 4_448.221_615_260_5));
    assert!(close(
        value(f, Channel::SurfaceTorque),
        15.0 * 1_355.817_948_331_4
    ));
    assert!(close(value(f, Channel::SurfaceSpeed), 3.0 * PI));
    assert!(close(
        value(f, Channel::StandpipePressure),
        3000.0 * 6_894.757_293_168
    ));
    assert!(close(
        value(f, Channel::FlowIn),
        600.0 * 3.785_411_784e-3 / 60.0
    ));
}

#[test]
fn item_map_rejects_wrong_units() {
    let mut m = ItemMap::empty();
    let e = m.insert(120, Channel::SurfaceSpeed, "KPA").unwrap_err();
    assert_eq!(
        e.to_string(),
        "item 0120 (surface_speed): unit `KPA` measures pressure, expected angular speed"
    );
    assert!(matches!(
        m.insert(10000, Channel::Wob, "kN"),
        Err(ItemMapError::BadCode { .. })
    ));
    m.insert(211, Channel::Wob, "kN").unwrap();
    m.insert(211, Channel::Wob, "KDN").unwrap();
    assert_eq!(m.entries().len(), 1);
    assert_eq!(m.get(211).map(|e| e.unit.factor), Some(1.0e4));
}

#[test]
fn crlf_and_lf_agree() {
    let lf = b"&&\n0120 60\n  0116  10 \n!!\n&&\n0118 2\n!!\n".to_vec();
    let crlf: Vec<u8> = String::from_utf8(lf.clone())
        .unwrap()
        .replace('\n', "\r\n")
        .into();
    let (a, pa) = parse_all(Wits0Config::default(), &lf);
    let (b, pb) = parse_all(Wits0Config::default(), &crlf);
    assert_eq!(a, b);
    assert_eq!(pa.stats(), pb.stats());
    assert_eq!(a.len(), 2);
    assert_eq!(value(&a[0], Channel::Wob), 1.0e5);
    assert!(close(value(&a[0], Channel::SurfaceSpeed), 2.0 * PI));
    assert_eq!(
        a[0].update.get(Channel::SurfaceTorque),
        ChannelValue::Absent
    );
}

#[test]
fn nulls_mark_invalid_never_zero() {
    let input = b"&&\r\n0120 -9999\r\n0116 -999.25\r\n0118 -9999.00\r\n0114 100\r\n!!\r\n";
    let (frames, p) = parse_all(Wits0Config::default(), input);
    let f = &frames[0];
    for ch in [Channel::SurfaceSpeed, Channel::Wob, Channel::SurfaceTorque] {
        assert_eq!(f.update.get(ch), ChannelValue::Null, "{ch}");
    }
    assert_eq!(f.nulls, 3);
    assert_eq!(p.stats().values_null, 3);
    let s = f.to_sample(0, 0.0, 0.0);
    assert_eq!(s.valid, Channels(Channels::HOOK_LOAD));
    assert!(s.surface_speed_rad_s.is_nan() && s.wob_n.is_nan());

    // A held sample: a null clears a previously valid channel.
    let mut held = f.to_sample(0, 0.0, 0.0);
    held.wob_n = 5.0;
    held.valid.0 |= Channels::WOB;
    f.update.apply_to(&mut held);
    assert!(!held.valid.has(Channels::WOB));
    assert!(held.wob_n.is_nan());

    // Configurable sentinels: -9999 no longer special, 0 becomes null.
    let cfg = Wits0Config {
        nulls: vec![0.0],
        ..Wits0Config::default()
    };
    let (frames, _) = parse_all(cfg, b"&&\n0114 -9999\n0116 0\n!!\n");
    assert_eq!(value(&frames[0], Channel::HookLoad), -9.999e7);
    assert_eq!(frames[0].update.get(Channel::Wob), ChannelValue::Null);
}

#[test]
fn every_malformed_kind_is_counted_with_line_numbers() {
    let long = format!("0108{}", "1".repeat(300));
    let input = format!(
        "0120 60\r\n\
         &&\r\n\
         01A8 5\r\n\
         0108 abc\r\n\
         0116 NaN\r\n\
         0118\r\n\
         0120 60\r\n\
         {long}\r\n\
         !!\r\n\
         !!\r\n\
         &&\r\n\
         0120 30\r\n\
         &&\r\n\
         0120 90\r\n\
         !!\r\n\
         &&\r\n\
         0120 10\r\n"
    );
    let (frames, p) = parse_all(Wits0Config::default(), input.as_bytes());
    let st = p.stats();
    assert_eq!(st.lines_outside_frame, 2, "{st:?}"); // line 1 data, line 10 stray `!!`
    assert_eq!(st.lines_bad_code, 1);
    assert_eq!(st.lines_non_numeric, 2); // `abc`, `NaN`
    assert_eq!(st.lines_empty_value, 1);
    assert_eq!(st.lines_oversize, 1);
    assert_eq!(st.frames_unterminated, 2); // line 11 frame, line 16 frame (end of stream)
    assert_eq!(st.frames_ok, 2);
    assert_eq!(st.frames_with_bad_lines, 1);
    assert_eq!(st.lines, 17);
    assert_eq!(st.lines_accounted(), st.lines);
    assert_eq!(st.lines_discarded, 2); // `0120 30` (line 12), `0120 10` (line 17)

    // The first frame keeps its good line; its bad channels are invalid, not zero.
    let f = &frames[0];
    assert_eq!((f.start_line, f.end_line, f.bad_lines), (2, 9, 5));
    assert!(close(value(f, Channel::SurfaceSpeed), 2.0 * PI));
    assert_eq!(f.update.get(Channel::BitDepth), ChannelValue::Null);
    assert_eq!(f.update.get(Channel::Wob), ChannelValue::Null);
    assert_eq!(f.update.get(Channel::SurfaceTorque), ChannelValue::Null);
    // The unterminated frame (line 11) is discarded: the next frame has 90 rpm only.
    assert!(close(value(&frames[1], Channel::SurfaceSpeed), 3.0 * PI));

    let d: Vec<String> = p.diagnostics().map(|e| e.to_string()).collect();
    assert_eq!(
        d,
        vec![
            "line 1: `0120 60` outside a frame",
            "line 3: bad item code in `01A8 5`",
            "line 4: item 0108: value `abc` is not a finite number",
            "line 5: item 0116: value `NaN` is not a finite number",
            "line 6: item 0118: empty value",
            "line 8: longer than 256 bytes",
            "line 10: `!!` outside a frame",
            "line 13: frame opened at line 11 has no `!!` (discarded)",
            "line 17: frame opened at line 16 has no `!!` (discarded)",
        ]
    );
}

#[test]
fn oversize_frame_is_discarded_and_parser_recovers() {
    let cfg = Wits0Config {
        max_frame_lines: 3,
        ..Wits0Config::default()
    };
    let input = b"&&\n0120 1\n0120 2\n0120 3\n0120 4\n0120 5\n!!\n&&\n0120 60\n!!\n";
    let (frames, p) = parse_all(cfg, input);
    assert_eq!(frames.len(), 1);
    assert!(close(value(&frames[0], Channel::SurfaceSpeed), 2.0 * PI));
    assert_eq!(p.stats().frames_oversize, 1);
    assert_eq!(p.stats().lines_discarded, 5);
    assert_eq!(p.stats().lines_accounted(), p.stats().lines);
    assert_eq!(
        p.diagnostics().map(|e| e.to_string()).collect::<Vec<_>>(),
        vec!["line 5: frame opened at line 1 exceeds 3 lines (discarded)"]
    );
    // A stream that never closes its frame does not grow memory: lines are discarded.
    let cfg = Wits0Config {
        max_frame_lines: 3,
        ..Wits0Config::default()
    };
    let mut p = Wits0Parser::new(cfg);
    let mut out = Vec::new();
    p.feed(b"&&\n", &mut out);
    for _ in 0..10_000 {
        p.feed(b"0120 60\n", &mut out);
    }
    assert!(out.is_empty());
    assert_eq!(p.stats().lines_discarded, 10_000);
}

/// Fuzz regression (wits0 target): over-long lines count against the frame's line limit.
/// They used to be counted as bad lines without the limit check, so a frame made of them
/// (here 2 good lines + 2 over-long ones with a limit of 3) was emitted instead of discarded.
#[test]
fn oversize_lines_count_against_the_frame_limit() {
    let cfg = Wits0Config {
        max_line_len: 8,
        max_frame_lines: 3,
        ..Wits0Config::default()
    };
    let input = b"&&\n0120 1\n0120 2222222\n0120 3\n0120 4444444\n!!\n&&\n0120 60\n!!\n";
    let (frames, p) = parse_all(cfg, input);
    assert_eq!(frames.len(), 1, "{:?}", p.diagnostics().collect::<Vec<_>>());
    assert!(close(value(&frames[0], Channel::SurfaceSpeed), 2.0 * PI));
    let s = p.stats();
    assert_eq!(s.frames_oversize, 1);
    assert_eq!(s.lines_oversize, 2);
    // The two good lines of the discarded frame.
    assert_eq!(s.lines_discarded, 2);
    assert_eq!(s.lines_accounted(), s.lines);
    assert_eq!(
        p.diagnostics().map(|e| e.to_string()).collect::<Vec<_>>(),
        vec![
            "line 3: longer than 8 bytes",
            "line 5: longer than 8 bytes",
            "line 5: frame opened at line 1 exceeds 3 lines (discarded)",
        ]
    );
}

#[test]
fn diagnostics_are_bounded() {
    let cfg = Wits0Config {
        max_diagnostics: 8,
        ..Wits0Config::default()
    };
    let mut p = Wits0Parser::new(cfg);
    let mut out = Vec::new();
    for _ in 0..1000 {
        p.feed(b"garbage\n", &mut out);
    }
    // One enormous line without a newline: buffered up to the limit only.
    p.feed(&vec![b'x'; 1 << 20], &mut out);
    assert!(p.line.capacity() < 4096);
    p.finish(&mut out);
    assert_eq!(p.stats().lines_outside_frame, 1000);
    assert_eq!(p.stats().lines_oversize, 1);
    assert_eq!(p.diagnostics().count(), 8);
    assert_eq!(p.diagnostics().last().map(Wits0Error::line), Some(1001));
    assert_eq!(p.take_diagnostics().len(), 8);
    assert_eq!(p.diagnostics().count(), 0);
}

#[test]
fn pason_header_lines_are_tolerated() {
    let input = b"1984PASON/EDR\r\n&&\r\n1984PASON/EDR\r\n0120 120\r\n!!\r\n\
                  &&\r\n1984pason/edr\r\n0116 10\r\n!!\r\n";
    let (frames, p) = parse_all(Wits0Config::default(), input);
    assert_eq!(frames.len(), 2);
    assert_eq!(p.stats().lines_header, 3);
    assert_eq!(p.stats().lines_malformed(), 0);
    assert_eq!(p.stats().items_unmapped, 0);
}

#[test]
fn unmapped_items_are_counted_even_with_text_values() {
    let (frames, p) = parse_all(Wits0Config::default(), b"&&\n0101WELL-A\n0105240301\n!!\n");
    assert_eq!(frames[0].items_unmapped, 2);
    assert!(frames[0].update.is_empty());
    assert_eq!(p.stats().items_unmapped, 2);
    assert_eq!(p.stats().lines_malformed(), 0);
}

/// A stream with every feature, cut at every possible place, parses identically.
#[test]
fn chunk_boundaries_anywhere() {
    let long = "9".repeat(400);
    let stream = format!(
        "1984PASON/EDR\r\n&&\r\n0108 2512.5\r\n0110 2600\r\n0113 36\r\n0114 150\r\n\
         0116 -999.25\r\n0118 25\r\n0120 120\r\n0121 20000\r\n0130 3000\r\n!!\r\n\
         junk\n&&\n0120 abc\n01x0 1\n{long}\n0118\n!!\n\n&&\n0120 60\n&&\n0120 61\n!!\r\n\
         !!\n&&\r\n0114 -9999\r\n!!"
    );
    let bytes = stream.as_bytes();
    let (whole, pw) = parse_all(Wits0Config::default(), bytes);
    assert_eq!(whole.len(), 4);
    assert_eq!(pw.stats().lines_accounted(), pw.stats().lines);
    let diags_whole: Vec<_> = pw.diagnostics().cloned().collect();

    // Byte by byte.
    let mut p = Wits0Parser::default();
    let mut out = Vec::new();
    for b in bytes {
        p.feed(std::slice::from_ref(b), &mut out);
    }
    p.finish(&mut out);
    assert_eq!(out, whole);
    assert_eq!(p.stats(), pw.stats());
    assert_eq!(p.diagnostics().cloned().collect::<Vec<_>>(), diags_whole);

    // Every single split point.
    for cut in 0..=bytes.len() {
        let mut p = Wits0Parser::default();
        let mut out = Vec::new();
        p.feed(&bytes[..cut], &mut out);
        p.feed(&bytes[cut..], &mut out);
        p.finish(&mut out);
        assert_eq!(out, whole, "cut at {cut}");
        assert_eq!(p.stats(), pw.stats(), "cut at {cut}");
    }

    // Pseudo-random chunk sizes.
    let mut seed = 0x2545_f491_u64;
    for _ in 0..50 {
        let mut p = Wits0Parser::default();
        let mut out = Vec::new();
        let mut rest = bytes;
        while !rest.is_empty() {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let n = ((seed >> 33) as usize % 17 + 1).min(rest.len());
            p.feed(&rest[..n], &mut out);
            rest = &rest[n..];
        }
        p.finish(&mut out);
        assert_eq!(out, whole);
    }
}

/// The fixture file: Pason headers, an unmapped text item, a null and a malformed value.
#[test]
fn fixture_pason_metric() {
    let bytes = include_bytes!("../../../tests/data/wits0_pason_metric.wits");
    let mut r = Wits0Reader::new(&bytes[..], Wits0Config::default());
    let frames: Vec<Frame> = r.by_ref().map(|f| f.unwrap()).collect();
    assert_eq!(frames.len(), 2);
    assert_eq!(value(&frames[0], Channel::HookLoad), 1.523e6);
    assert!(close(value(&frames[0], Channel::SurfaceTorque), 21_500.0));
    assert_eq!(frames[1].update.get(Channel::HookLoad), ChannelValue::Null);
    assert_eq!(
        frames[1].update.get(Channel::SurfaceSpeed),
        ChannelValue::Null
    );
    assert_eq!(value(&frames[1], Channel::Wob), 1.21e5);
    let st = r.parser().stats();
    assert_eq!(
        (
            st.lines_header,
            st.items_unmapped,
            st.values_null,
            st.lines_non_numeric
        ),
        (2, 1, 1, 1)
    );
    assert_eq!(st.lines_accounted(), st.lines);
    assert_eq!(st.lines, 20);
}

/// A reader that hands out one byte per `read` call, with an interruption now and then.
struct Trickle<'a> {
    data: &'a [u8],
    calls: usize,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.calls += 1;
        if self.calls.is_multiple_of(7) {
            return Err(io::Error::from(io::ErrorKind::Interrupted));
        }
        match (self.data.split_first(), buf.first_mut()) {
            (Some((&b, rest)), Some(slot)) => {
                *slot = b;
                self.data = rest;
                Ok(1)
            }
            _ => Ok(0),
        }
    }
}

#[test]
fn reader_over_a_trickling_source() {
    let input = b"&&\r\n0120 60\r\n!!\r\n&&\r\n0116 10\r\n!!";
    let r = Wits0Reader::new(
        Trickle {
            data: input,
            calls: 0,
        },
        Wits0Config::default(),
    );
    let frames: Vec<Frame> = r.map(|f| f.unwrap()).collect();
    assert_eq!(frames.len(), 2); // the last `!!` has no line ending: closed at end of input
    assert_eq!(value(&frames[1], Channel::Wob), 1.0e5);
}

#[test]
fn reader_yields_io_error_once() {
    struct Broken;
    impl Read for Broken {
        fn read(&mut self, _: &mut [u8]) -> io::Result<usize> {
            Err(io::Error::other("link down"))
        }
    }
    let mut r = Wits0Reader::new(Broken, Wits0Config::default());
    assert!(matches!(r.next(), Some(Err(_))));
    assert!(r.next().is_none());
}

#[test]
fn writer_round_trip_and_pinned_text() {
    let mut u = ChannelUpdate::new();
    u.set(Channel::SurfaceSpeed, 120.0 * PI / 30.0);
    u.set(Channel::SurfaceTorque, 12_345.0);
    u.set(Channel::HookLoad, 1.2e6);
    u.set(Channel::Wob, 1.5e5);
    u.set(Channel::BitDepth, 2500.25);
    u.set(Channel::FlowIn, 0.04);
    let s = u.to_sample(3, 10.0, 10.0);
    let w = Wits0Writer::new(ItemMap::record01_metric());
    assert_eq!(
        w.frame_string(&s),
        "&&\r\n01082500.250\r\n0114120.000\r\n011615.000\r\n011812.345\r\n\
         0120120.000\r\n01302400.000\r\n!!\r\n"
    );
    for map in [ItemMap::record01_metric(), ItemMap::record01_fps()] {
        let w = Wits0Writer::new(map.clone()).with_decimals(9);
        let mut buf = Vec::new();
        w.write_frame(&s, &mut buf).unwrap();
        let cfg = Wits0Config {
            items: map,
            ..Wits0Config::default()
        };
        let (frames, p) = parse_all(cfg, &buf);
        assert_eq!(p.stats().lines_malformed(), 0);
        let back = frames[0].to_sample(3, 10.0, 10.0);
        assert_eq!(back.valid, s.valid);
        for ch in Channel::ALL {
            if let Some(v) = ch.get(&s) {
                let b = ch.get(&back).unwrap();
                assert!((b - v).abs() <= 1e-6 * v.abs().max(1.0), "{ch}: {b} vs {v}");
            }
        }
    }
    // Invalid channels: left out, or written as the null sentinel (which parses as null).
    let mut u = ChannelUpdate::new();
    u.set(Channel::SurfaceSpeed, PI);
    let s = u.to_sample(0, 0.0, 0.0);
    let w = Wits0Writer::new(ItemMap::record01_metric()).with_null(Some(-999.25));
    let text = w.frame_string(&s);
    assert!(text.contains("0116-999.25\r\n"));
    let (frames, _) = parse_all(Wits0Config::default(), text.as_bytes());
    assert_eq!(frames[0].update.get(Channel::Wob), ChannelValue::Null);
    assert_eq!(
        frames[0].to_sample(0, 0.0, 0.0).valid,
        Channels(Channels::SPEED)
    );
}

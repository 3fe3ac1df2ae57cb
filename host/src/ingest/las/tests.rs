//! LAS reader: sections, the index, nulls, bad cells, and the error messages (line, curve,
//! value).

use drilltwin_shared::units::{KFT_LBF, KLBF};

use super::super::Channel;
use super::super::csv::{CsvError, CsvOptions, CsvSurfaceReader, TimeFormat};
use super::*;

const HEAD: &str = "~Version information
 VERS.                  2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.                   NO : ONE LINE PER TIME STEP
~Well information
 STRT.S                 0.0 : START
 STOP.S                 0.2 : STOP
 STEP.S                 0.1 : STEP
 NULL.              -999.25 : NULL VALUE
 WELL.           15/9-F-5   : WELL
~Curve information
 TIME.S                     : ELAPSED TIME
 SRPM.rpm                   : SURFACE RPM
 STOR.kft.lbf               : SURFACE TORQUE
 SWOB.klbf                  : WOB
 MYST.xx                    : A CURVE THE RULE DOES NOT KNOW
~Parameter information
 BS  .in              8.500 : BIT SIZE
~Other
 free text
~A  TIME  SRPM  STOR  SWOB  MYST
";

fn las(data: &str) -> Result<CsvSurfaceReader<&'static [u8]>, CsvError> {
    let text: &'static str = Box::leak(format!("{HEAD}{data}").into_boxed_str());
    reader(text.as_bytes(), CsvOptions::default())
}

#[test]
fn curves_units_nulls_and_bad_cells() {
    let mut r =
        las("0.0 120 10.0 31.5 1\n0.1 -999.25 10.5 31.5 1\n# comment\n\n0.2 121 x 31.0 1\n")
            .unwrap();
    assert_eq!(r.format(), InputFormat::Las);
    assert!(
        r.format_note().contains("NULL -999.25"),
        "{}",
        r.format_note()
    );
    assert!(
        r.format_note().contains("STEP 0.1 S"),
        "{}",
        r.format_note()
    );
    assert_eq!(
        r.time_column(),
        (
            "TIME [S]",
            TimeFormat::Number {
                seconds_per_unit: 1.0
            }
        )
    );
    let ch: Vec<_> = r
        .channels()
        .iter()
        .map(|c| (c.0, c.1.to_string()))
        .collect();
    assert_eq!(
        ch,
        vec![
            (Channel::SurfaceSpeed, "SRPM [rpm]".to_string()),
            (Channel::SurfaceTorque, "STOR [kft.lbf]".to_string()),
            (Channel::Wob, "SWOB [klbf]".to_string()),
        ]
    );
    assert_eq!(r.ignored_columns(), ["MYST [xx]"]);
    let s: Vec<_> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(s.len(), 3);
    assert!((s[0].surface_torque_nm - 10.0 * KFT_LBF).abs() < 1e-6);
    assert!((s[0].wob_n - 31.5 * KLBF).abs() < 1e-6);
    assert_eq!(Channel::SurfaceSpeed.get(&s[1]), None, "NULL is null");
    assert_eq!(
        Channel::SurfaceTorque.get(&s[2]),
        None,
        "a bad cell is null"
    );
    assert!((s[2].source_time_s - 0.2).abs() < 1e-12);
    let counts = r.column_counts();
    assert_eq!((counts[0].null, counts[0].bad), (1, 0));
    assert_eq!((counts[1].null, counts[1].bad), (0, 1));
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    // The header has 20 lines; the comment and the blank line count.
    assert_eq!(d, ["line 25, column `STOR [kft.lbf]`: bad value `x`"]);
}

#[test]
fn date_time_index_forms() {
    let iso = HEAD.replace(
        " TIME.S                     : ELAPSED TIME",
        " TIME.                      : DATE TIME",
    );
    let text = format!("{iso}2024-03-01T12:00:00Z 120 10 31 1\n2024-03-01 12:00:01 120 10 31 1\n");
    let r = reader(text.as_bytes(), CsvOptions::default()).unwrap();
    let t: Vec<f64> = r.map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, [0.0, 1.0]);

    let pat = HEAD.replace(
        " TIME.S                     : ELAPSED TIME",
        " TIME.DD/MM/YYYY-HH:MM:SS   : DATE TIME",
    );
    let text = format!(
        "{pat}01/03/2024-12:00:00 120 10 31 1\n01/03/2024-12:00:02.5 120 10 31 1\n31/02/2024-12:00:03 120 10 31 1\n"
    );
    let mut r = reader(text.as_bytes(), CsvOptions::default()).unwrap();
    assert_eq!(r.time_column().1, TimeFormat::Iso8601);
    let t: Vec<f64> = r.by_ref().map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, [0.0, 2.5]);
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(
        d,
        ["line 23, column `TIME [DD/MM/YYYY-HH:MM:SS]`: bad value `31/02/2024-12:00:03`"]
    );

    let min = HEAD.replace("TIME.S   ", "TIME.MIN ");
    let text = format!("{min}1.5 120 10 31 1\n");
    let t: Vec<f64> = reader(text.as_bytes(), CsvOptions::default())
        .unwrap()
        .map(|s| s.unwrap().source_time_s)
        .collect();
    assert_eq!(t, [90.0]);
}

#[test]
fn field_count_names_the_line() {
    let mut r = las("0.0 120 10.0 31.5\n0.1 120 10 31 1\n").unwrap();
    assert_eq!(r.by_ref().count(), 1);
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(d, ["line 21: 4 fields, header has 5 (row skipped)"]);
    assert_eq!(r.stats().rows_skipped, 1);
}

fn head_err(text: &str) -> String {
    match reader(text.as_bytes(), CsvOptions::default()) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn structural_errors_say_what_and_where() {
    assert_eq!(
        head_err(&HEAD.replace("WRAP.                   NO", "WRAP.                  YES")),
        "line 3: LAS: WRAP YES (one time step's values wrapped over several lines) is not read; export with WRAP NO (one line per time step)"
    );
    assert!(head_err(&HEAD.replace("2.0 : CWLS", "3.0 : CWLS")).contains("LAS 3.0 is not read"),);
    assert_eq!(
        head_err(&HEAD.replace(" TIME.S   ", " DEPT.M   ")),
        "line 10: LAS: the index curve `DEPT` is in `M`: a depth-indexed log; the twin needs a time-indexed log (index in s, ms, min, h or date-times)"
    );
    assert_eq!(
        head_err(&HEAD.replace("-999.25 : NULL", "  none  : NULL")),
        "line 8: LAS: NULL value `none` is not a number"
    );
    assert_eq!(
        head_err(&HEAD.replace("~A  TIME  SRPM  STOR  SWOB  MYST\n", "")),
        "line 19: LAS: no `~A` (data) section"
    );
    assert_eq!(
        head_err("just text\n"),
        "line 1: LAS: text before the first section: `just text` (a LAS file starts with `~Version`)"
    );
    assert_eq!(
        head_err(&HEAD.replace(" SWOB.klbf ", " SWOB.furlong ")),
        "column `SWOB [furlong]`: unknown unit `furlong`"
    );
    let e = head_err(&HEAD.replace("SRPM.rpm  ", "SRPM.klbf "));
    assert_eq!(
        e,
        "column `SRPM [klbf]`: unit `klbf` measures force, expected angular speed"
    );
}

#[test]
fn a_section_after_the_data_ends_the_file() {
    let mut r = las("0.0 120 10 31 1\n~Other\n0.1 120 10 31 1\n").unwrap();
    assert!(r.next().unwrap().is_ok());
    let e = r.next().unwrap().unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 22: LAS: a section after `~A` (LAS 2.0: `~A` is the last section); the rest is not read"
    );
    assert!(r.next().is_none());
}

#[test]
fn a_long_data_line_is_skipped_not_buffered() {
    let long = "9".repeat(200_000);
    let mut r = las(&format!("0.0 120 10 31 1\n{long}\n0.2 120 10 31 1\n")).unwrap();
    let n = r.by_ref().filter(Result::is_ok).count();
    assert_eq!(n, 2);
    assert_eq!(r.stats().rows_skipped, 1);
}

#[test]
fn header_lines_split() {
    assert_eq!(split_line("STRT.S 0.0 : START"), Some(("STRT", "S", "0.0")));
    assert_eq!(
        split_line("STRT.   2024-03-01T12:00:00 : START"),
        Some(("STRT", "", "2024-03-01T12:00:00"))
    );
    assert_eq!(
        split_line("STRT.   2024-03-01T12:00:00"),
        Some(("STRT", "", "2024-03-01T12:00:00"))
    );
    assert_eq!(
        split_line("STOR.kft.lbf   : TORQUE"),
        Some(("STOR", "kft.lbf", ""))
    );
    assert_eq!(split_line("no dot here"), None);
}

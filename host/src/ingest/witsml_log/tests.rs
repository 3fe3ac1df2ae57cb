//! WITSML log reader: lists, index types, nulls, bad cells, and the error messages.

use drilltwin_shared::units::{KLBF, KNM};

use super::super::Channel;
use super::super::csv::{CsvError, CsvOptions, CsvSurfaceReader, TimeFormat};
use super::*;

fn doc(index_type: &str, index_unit: &str, rows: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<logs xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1">
  <log uidWell="W1" uidWellbore="B1" uid="L1">
    <nameWell>15/9-F-5</nameWell>
    <name>Surface time log</name>
    <indexType>{index_type}</indexType>
    <indexCurve>TIME</indexCurve>
    <nullValue>-999.25</nullValue>
    <logCurveInfo uid="TIME"><mnemonic>TIME</mnemonic><unit>{index_unit}</unit></logCurveInfo>
    <logCurveInfo uid="RPM"><mnemonic>RPM</mnemonic><unit>rpm</unit></logCurveInfo>
    <logCurveInfo uid="TQA"><mnemonic>TQA</mnemonic><unit>kN.m</unit></logCurveInfo>
    <logCurveInfo uid="HKLD"><mnemonic>HKLD</mnemonic><unit>klbf</unit></logCurveInfo>
    <logData>
      <mnemonicList>TIME,RPM,TQA,HKLD</mnemonicList>
      <unitList>{index_unit},rpm,kN.m,klbf</unitList>
{rows}
    </logData>
  </log>
</logs>
"#
    )
}

fn open(text: &str) -> Result<CsvSurfaceReader<&[u8]>, CsvError> {
    reader(text.as_bytes(), CsvOptions::default())
}

#[test]
fn date_time_log_with_nulls_and_a_bad_cell() {
    let text = doc(
        "date time",
        "unitless",
        "      <data>2024-03-01T12:00:00.000Z,120,10.5,250</data>
      <data>2024-03-01T12:00:01.000Z,-999.25,,251</data>
      <data>2024-03-01T12:00:02.000Z,121,ten,252</data>",
    );
    let mut r = open(&text).unwrap();
    assert_eq!(r.format(), InputFormat::Witsml);
    assert_eq!(r.time_column(), ("TIME", TimeFormat::Iso8601));
    assert!(
        r.format_note().contains("`Surface time log`"),
        "{}",
        r.format_note()
    );
    let ch: Vec<_> = r
        .channels()
        .iter()
        .map(|c| (c.0, c.1.to_string()))
        .collect();
    assert_eq!(
        ch,
        vec![
            (Channel::SurfaceSpeed, "RPM [rpm]".to_string()),
            (Channel::SurfaceTorque, "TQA [kN.m]".to_string()),
            (Channel::HookLoad, "HKLD [klbf]".to_string()),
        ]
    );
    let s: Vec<_> = r.by_ref().map(Result::unwrap).collect();
    assert_eq!(
        s.iter().map(|s| s.source_time_s).collect::<Vec<_>>(),
        [0.0, 1.0, 2.0]
    );
    assert!((s[0].surface_torque_nm - 10.5 * KNM).abs() < 1e-9);
    assert!((s[0].hook_load_n - 250.0 * KLBF).abs() < 1e-6);
    assert_eq!(Channel::SurfaceSpeed.get(&s[1]), None);
    assert_eq!(Channel::SurfaceTorque.get(&s[1]), None);
    let counts = r.column_counts();
    assert_eq!((counts[0].null, counts[1].null, counts[1].bad), (1, 1, 1));
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(d, ["line 18, column `TQA [kN.m]`: bad value `ten`"]);
}

#[test]
fn elapsed_time_in_its_unit() {
    let text = doc(
        "elapsed time",
        "ms",
        "<data>0,120,10,250</data>\n<data>250,120,10,250</data>",
    );
    let r = open(&text).unwrap();
    assert_eq!(
        r.time_column().1,
        TimeFormat::Number {
            seconds_per_unit: 1e-3
        }
    );
    let t: Vec<f64> = r.map(|s| s.unwrap().source_time_s).collect();
    assert_eq!(t, [0.0, 0.25]);
}

fn head_err(text: &str) -> String {
    match open(text) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn errors_say_what_and_where() {
    assert_eq!(
        head_err(&doc("measured depth", "m", "")),
        "line 6: WITSML log: indexType `measured depth`: a depth- or otherwise-indexed log; the twin needs a time log (`date time` or `elapsed time`)"
    );
    assert_eq!(
        head_err(&doc("elapsed time", "s", "").replace("<indexCurve>TIME", "<indexCurve>ETIM")),
        "line 3: WITSML log: indexCurve `ETIM` is not in the mnemonic list `TIME,RPM,TQA,HKLD`"
    );
    assert_eq!(
        head_err(&doc("elapsed time", "s", "").replace("<unitList>s,rpm,", "<unitList>s,")),
        "line 13: WITSML log: <unitList> has 3 units for 4 mnemonics"
    );
    assert_eq!(
        head_err(&doc("elapsed time", "s", "").replace(",klbf</unitList>", ",furlong</unitList>")),
        "column `HKLD [furlong]`: unknown unit `furlong`"
    );
    assert_eq!(
        head_err("<trajectorys/>"),
        "line 1: WITSML log: no <log> element (root `trajectorys`; expected a WITSML 1.4.1 `logs` document)"
    );
    assert!(head_err("<logs><log>").starts_with("line 1: WITSML log: XML: "));
    let d = doc("elapsed time", "s", "");
    let two = d.replace("</logs>", "<log><logData/></log></logs>");
    assert_eq!(
        head_err(&two),
        "line 19: WITSML log: 2 <log> elements; one log per file"
    );
}

#[test]
fn a_short_row_is_skipped_with_its_line() {
    let text = doc(
        "elapsed time",
        "s",
        "<data>0,120,10,250</data>\n<data>1,120</data>",
    );
    let mut r = open(&text).unwrap();
    assert_eq!(r.by_ref().count(), 1);
    let d: Vec<String> = r.diagnostics().map(ToString::to_string).collect();
    assert_eq!(d, ["line 17: 2 fields, header has 4 (row skipped)"]);
}

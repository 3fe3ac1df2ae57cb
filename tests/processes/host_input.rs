//! `drilltwin host` never exits 0 when nothing useful was done (issue 16 item 1, FINDINGS M3,
//! B2 and M1 in part): a CSV file without a surface-speed column, a header-only file and a file
//! with no usable row are refused with a message that says what the file needs — while a
//! kernel is up and would have served them — and the first input problems (line, column,
//! value) are printed as warnings by default, not only under `RUST_LOG=debug`.
//! The input files are in `tests/data/rig/`.

use crate::procs as common;

use std::time::Duration;

use common::{Proc, host_args, small_config};
use drilltwin::host::link::instance::remove_instance_files;

const T: Duration = Duration::from_secs(60);

fn data(name: &str) -> String {
    format!("{}/tests/data/rig/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn files_that_cannot_drive_the_twin_are_refused_and_input_problems_are_warned() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let inst = "t_host_input";
    // A kernel that would serve every one of these sessions.
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    for (file, says) in [
        ("no_rpm.csv", "no surface-speed column"),
        ("header_only.csv", "no data rows under the header"),
        ("bad_time.csv", "none of its 12 data rows is usable"),
    ] {
        let path = data(file);
        let out = dir.path().join(format!("{file}.est.csv"));
        let mut args = host_args(inst, &path, cfg, "max");
        args.extend(["--out", out.to_str().unwrap()]);
        let mut h = Proc::spawn(file, &args, None);
        let status = h.wait(T);
        let err = h.stderr_text();
        assert!(
            !status.success(),
            "{file}: exit 0 although nothing was estimated:\n{err}"
        );
        assert!(err.contains(says), "{file}: {err}");
        // What to do: the header the file needs.
        assert!(
            err.contains("surface-speed column with its unit"),
            "{file}: {err}"
        );
        assert!(!out.exists(), "{file}: an estimate file was created");
        if file == "bad_time.csv" {
            // The first 10 problems by default, with line, column and value; then a note.
            assert!(
                err.contains("line 2, column `Time`: bad value `about 12:00`"),
                "{err}"
            );
            assert!(err.contains("line 11, column `Time`"), "{err}");
            assert!(!err.contains("line 12, column `Time`"), "{err}");
            assert!(
                err.contains("any further input problems are counted"),
                "{err}"
            );
        }
    }
    // Bad cells in used rows: the row is used (the channel held) and the cell is warned about.
    let path = data("text_cells.csv");
    let mut h = Proc::spawn("text_cells", &host_args(inst, &path, cfg, "max"), None);
    let status = h.wait(T);
    let err = h.stderr_text();
    assert!(status.success(), "{err}");
    assert!(
        err.contains("line 12, column `Torque (kft.lbf)`: bad value `twelve`"),
        "{err}"
    );
    assert!(
        err.contains("line 13, column `WOB (klbf)`: bad value `31.5 klbf`"),
        "{err}"
    );
    k.term();
    assert!(k.wait(T).success(), "{}", k.stderr_text());
    remove_instance_files(inst);
}

/// An EDR export as rigs hand them over (issue 16 item 1; FINDINGS M1, M2): `;`-separated with
/// decimal commas, a units row under the header, space-separated date-times, a torque mnemonic
/// the header rule does not know (`STOR`, read through `--mapping`), hook load in tonnes, null
/// cells, and a logger restart that sends the clock 2 s back. On main every row was refused
/// (no time column: the `;` header is one column). Now: the table of how each column is read at
/// start, every row accounted for, the null cells counted per column in the summary, and the
/// time reset named with its line — skipped by default, kept as a new segment on request.
#[test]
fn an_edr_export_with_a_units_row_and_a_clock_reset_is_read_and_reported() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let inst = "t_host_edr";
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let path = data("edr_export.csv");
    let mapping = data("edr_mapping.toml");
    for (mode, passed, back) in [("segment", 40, 0), ("skip", 25, 15)] {
        let out = dir.path().join(format!("edr_{mode}.csv"));
        let rec = dir.path().join(format!("edr_{mode}.rec"));
        let mut args = host_args(inst, &path, cfg, "max");
        args.extend([
            "--mapping",
            &mapping,
            "--time-back",
            mode,
            "--out",
            out.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ]);
        let mut h = Proc::spawn(mode, &args, None);
        let status = h.wait(T);
        let err = h.stderr_text();
        assert!(status.success(), "{mode}: {err}");
        for says in [
            "delimiter ';' (sniffed from the header), decimal comma accepted, units row on line 2",
            "time `Date Time`",
            "`RPM [rpm]`",
            "→ surface_speed",
            "`STOR [kN.m]`",
            "→ surface_torque",
            "`Hook Load [t]`",
            "ignored: `Comment`",
            // The null cells, per column, with the summary.
            "`STOR [kN.m]` 1 null, 0 bad",
            "`Hook Load [t]` 1 null, 0 bad",
            "`WOB [kN]` 1 null, 0 bad",
            // The clock reset, with its line (the 26th data row is line 28).
            "line 28: time went back by 1.900 s",
        ] {
            assert!(err.contains(says), "{mode}: no `{says}` in:\n{err}");
        }
        assert!(
            err.contains(&format!("sent {passed} (")),
            "{mode}: expected {passed} passed:\n{err}"
        );
        if back > 0 {
            assert!(
                err.contains(&format!("{back} rows went back in time")),
                "{err}"
            );
            assert!(err.contains(&format!("backwards time {back})")), "{err}");
        } else {
            assert!(
                err.contains("time went back at 1 row; it started a new segment"),
                "{err}"
            );
        }
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.lines().count() > 1, "{mode}: no estimates written");
        // The rig's absolute time comes back on every estimate (issue 16 item 4): the input's
        // first date-time plus the estimate's input time, in the last column.
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let head = r.headers().unwrap().clone();
        let col = |n: &str| head.iter().position(|c| c == n).unwrap();
        assert_eq!(head.len() - 1, col("input_time_iso"));
        assert_eq!(head.len() - 2, col("flags"));
        for row in r.records().map(Result::unwrap) {
            let t: f64 = row[col("input_t_s")].parse().unwrap();
            let iso = &row[col("input_time_iso")];
            let ms = (t * 1000.0).round() as i64;
            let want = format!(
                "2024-03-01T12:{:02}:{:02}.{:03}+00:00",
                ms / 60_000,
                ms / 1000 % 60,
                ms % 1000
            );
            assert_eq!(iso, want, "{mode}: input_t_s {t}");
        }
        // One session, one truth: the recording's export is the `--out` file, byte for byte.
        let exported = dir.path().join(format!("edr_{mode}_export.csv"));
        let mut e = Proc::spawn(
            "export",
            &[
                "export",
                rec.to_str().unwrap(),
                "--csv",
                "--out",
                exported.to_str().unwrap(),
            ],
            None,
        );
        assert!(e.wait(T).success(), "{}", e.stderr_text());
        assert_eq!(std::fs::read_to_string(&exported).unwrap(), text, "{mode}");
    }
    k.term();
    assert!(k.wait(T).success(), "{}", k.stderr_text());
    remove_instance_files(inst);
}

/// LAS 2.0 and WITSML 1.4.1 time logs as rigs hand them over (issue 14 item 5): a LAS export
/// with a `DD/MM/YYYY-HH:MM:SS` index, US units (rpm, kft.lbf, klbf, gpm, psi), the LAS `NULL`
/// in two cells, a `***` overflow cell and a curve the rule does not know (`GASA`); a WITSML
/// `log` with a `date time` index, metric units (kN, kN.m, L/min, kPa), the log's `nullValue`,
/// an empty cell, a bad cell and an ignored depth curve. Each through `host --input` by its
/// extension, and the LAS again under a name without one (sniffed from its `~`): the start table
/// (format, curves → channel [unit] × factor, ignored curves), the bad cell warned with line,
/// curve and value, the null and bad cells counted per curve in the summary, every row sent.
#[test]
fn las_and_witsml_time_logs_are_read_like_csv() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let inst = "t_host_logs";
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let sniffed = dir.path().join("rig_time_log.export");
    std::fs::copy(data("rig_time_log.las"), &sniffed).unwrap();
    let cases: [(String, &[&str]); 3] = [
        (
            data("rig_time_log.las"),
            &[
                "LAS 2.0, WRAP NO, NULL -999.25, STRT 01/03/2024-12:00:00.0 DD/MM/YYYY-HH:MM:SS",
                "STEP 0.1 S; 8 curves",
                "time `TIME [DD/MM/YYYY-HH:MM:SS]`: ISO 8601 date-times",
                "`SRPM [RPM]`",
                "→ surface_speed",
                "`STOR [KFT.LBF]` → surface_torque",
                "[kft.lbf] × 1355.82 → N.m",
                "`HKLD [KLBF]`",
                "→ hook_load           [klbf   ] × 4448.22 → N",
                "`TFLO [GPM]`",
                "`SPPA [PSI]`",
                "ignored: `GASA [%]`",
                "line 49, column `STOR [KFT.LBF]`: bad value `***`",
                "`SRPM [RPM]` 1 null, 0 bad",
                "`STOR [KFT.LBF]` 0 null, 1 bad",
                "`SWOB [KLBF]` 1 null, 0 bad",
                "sent 40 (",
            ],
        ),
        (
            data("rig_time_log.xml"),
            &[
                "WITSML 1.4.1 log `Surface time log 1 s`, index `TIME` (date time), nullValue -999.25; 8 columns, 40 <data> rows",
                "time `TIME`: ISO 8601 date-times",
                "`TQA [kN.m]`   → surface_torque      [kN.m ] × 1000 → N.m",
                "`HKLA [kN]`",
                "`MFIA [L/min]`",
                "`SPPA [kPa]`",
                "ignored: `DEPT_TVD [m]`",
                "line 55, column `WOBA [kN]`: bad value `NaN kN`",
                "`TQA [kN.m]` 1 null, 0 bad",
                "`HKLA [kN]` 1 null, 0 bad",
                "`WOBA [kN]` 0 null, 1 bad",
                "sent 40 (",
            ],
        ),
        (
            sniffed.to_str().unwrap().to_string(),
            &[
                "LAS 2.0, WRAP NO",
                "`STOR [KFT.LBF]` 0 null, 1 bad",
                "sent 40 (",
            ],
        ),
    ];
    for (path, says) in cases {
        let out = dir.path().join("est.csv");
        let mut args = host_args(inst, &path, cfg, "max");
        args.extend(["--out", out.to_str().unwrap()]);
        let mut h = Proc::spawn("log", &args, None);
        let status = h.wait(T);
        let err = h.stderr_text();
        assert!(status.success(), "{path}: {err}");
        for s in says {
            assert!(err.contains(s), "{path}: no `{s}` in:\n{err}");
        }
        let rows = std::fs::read_to_string(&out).unwrap().lines().count();
        assert!(rows > 1, "{path}: no estimates written");
    }
    // `--format` overrides the extension: the WITSML file read as LAS is refused, saying why.
    let xml = data("rig_time_log.xml");
    let mut args = host_args(inst, &xml, cfg, "max");
    args.extend(["--format", "las"]);
    let mut h = Proc::spawn("format", &args, None);
    let status = h.wait(T);
    let err = h.stderr_text();
    assert!(!status.success(), "{err}");
    assert!(
        err.contains("LAS: text before the first section: `<?xml"),
        "{err}"
    );
    k.term();
    assert!(k.wait(T).success(), "{}", k.stderr_text());
    remove_instance_files(inst);
}

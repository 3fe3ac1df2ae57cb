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

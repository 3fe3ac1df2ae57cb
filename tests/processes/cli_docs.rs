//! The command line documents itself (issue 16 item 5, FINDINGS n1, n2): `completions` for
//! bash, zsh and fish; `--version` names the git commit; `--help` ends with examples and says
//! how to get more log output; `-v`/`-q` set the log level beside (and over) `RUST_LOG`.

use crate::procs as common;

use std::process::Command;

use common::BIN;

/// Run `drilltwin args` with `RUST_LOG` = `rust_log`; (success, stdout, stderr).
fn drilltwin(args: &[&str], rust_log: &str) -> (bool, String, String) {
    let o = Command::new(BIN)
        .args(args)
        .env("RUST_LOG", rust_log)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn data(name: &str) -> String {
    format!("{}/tests/data/rig/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn completions_version_and_help_examples() {
    for (shell, marker) in [
        ("bash", "complete -F _drilltwin"),
        ("zsh", "#compdef drilltwin"),
        ("fish", "complete -c drilltwin"),
    ] {
        let (ok, out, err) = drilltwin(&["completions", shell], "warn");
        assert!(ok, "{shell}: {err}");
        assert!(out.contains(marker), "{shell}: {out}");
        // Subcommands and their flags are in it (fish writes `-l input`).
        assert!(out.contains("replay") && out.contains("input"), "{shell}");
    }
    let (ok, out, _) = drilltwin(&["--version"], "warn");
    assert!(ok);
    let head = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match head {
        Some(h) => assert!(out.contains(&format!("(git {h}, ")), "{out} vs HEAD {h}"),
        None => assert!(out.contains("(git "), "{out}"),
    }
    let (ok, out, _) = drilltwin(&["--help"], "warn");
    assert!(ok);
    assert!(
        out.contains("Examples:") && out.contains("drilltwin replay s.rec"),
        "{out}"
    );
    assert!(out.contains("RUST_LOG") && out.contains("-v"), "{out}");
    let (ok, out, _) = drilltwin(&["host", "--help"], "warn");
    assert!(ok);
    assert!(
        out.contains("Examples:") && out.contains("drilltwin kernel --instance rig1 &"),
        "{out}"
    );
}

#[test]
fn verbose_and_quiet_flags_set_the_log_level_over_rust_log() {
    // bad_time.csv has 12 bad rows: 10 are warned about; every one is logged at debug level
    // ("CSV: line …"). The file is refused before any kernel is needed.
    let file = data("bad_time.csv");
    let host = [
        "host",
        "--input",
        file.as_str(),
        "--instance",
        "t_cli_log",
        "--quiet",
    ];
    let debug_line = "CSV: line 13, column `Time`";
    let (ok, _, err) = drilltwin(&host, "warn");
    assert!(!ok);
    assert!(!err.contains(debug_line), "{err}");
    let mut vv = vec!["-vv"];
    vv.extend(host);
    let (ok, _, err) = drilltwin(&vv, "warn");
    assert!(!ok);
    assert!(err.contains(debug_line), "-vv: {err}");
    let mut q = vec!["-q"];
    q.extend(host);
    let (ok, _, err) = drilltwin(&q, "debug");
    assert!(!ok);
    assert!(!err.contains(debug_line), "-q over RUST_LOG=debug: {err}");
    assert!(err.contains("none of its 12 data rows is usable"), "{err}");
}

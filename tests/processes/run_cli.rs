//! `drilltwin run` says what its truth is (issue 16 item 4, FINDINGS M12): by default a truth
//! twin with hidden parameters drawn from the seed (as `evaluate`), named in the summary with
//! its values; `--truth same` is the self-consistency check and says so. The hidden truth is
//! really another rig: the twin's error against it is larger than against itself.

use crate::procs as common;

use std::time::Duration;

use common::{Proc, small_config};

const T: Duration = Duration::from_secs(120);

/// `drilltwin run` with `extra` arguments; returns stdout.
fn run(dir: &std::path::Path, name: &str, extra: &[&str]) -> String {
    let cfg = small_config(dir);
    let out = dir.join(name);
    let mut args = vec![
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--duration",
        "3",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    let mut p = Proc::spawn(name, &args, None);
    assert!(p.wait(T).success(), "{}", p.stderr_text());
    p.stdout_text()
}

/// The RMS error figure of the summary, rpm.
fn rms(out: &str) -> f64 {
    let after = out
        .split("RMS error ")
        .nth(1)
        .unwrap_or_else(|| panic!("{out}"));
    after.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn run_uses_hidden_truth_parameters_by_default_and_says_what_its_truth_is() {
    let dir = tempfile::tempdir().unwrap();
    let hidden = run(dir.path(), "run-hidden", &[]);
    assert!(
        hidden.contains("truth: the twin's model with hidden parameters (seed 1): mu_c "),
        "{hidden}"
    );
    let same = run(dir.path(), "run-same", &["--truth", "same"]);
    assert!(
        same.contains("truth: the estimating twin's own model and parameters (--truth same, --perturb 0): a self-consistency check, not accuracy"),
        "{same}"
    );
    let (e_hidden, e_same) = (rms(&hidden), rms(&same));
    eprintln!("RUN bit-rpm RMS error: hidden truth {e_hidden} rpm, same truth {e_same} rpm");
    assert!(e_hidden > e_same, "hidden {e_hidden} vs same {e_same}");
}

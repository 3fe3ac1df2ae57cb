//! The estimator out of reach, as a person sees it (issue 15 item 5): `drilltwin kernel` +
//! `drilltwin host` streaming a surface torque 15 kN·m above what the processes' usual feed
//! carries (≈ 35 kN·m at 120 rpm, far beyond what the 32-element paper twin can produce) — the
//! live line says "estimator out of reach: torque +… kN·m above model, open loop" and the
//! summary gives the time fraction out of reach with its reason.

use crate::procs as common;

use std::time::Duration;

use common::{Proc, host_args, samples, small_config, write_csv};

const T: Duration = Duration::from_secs(60);

#[test]
fn live_line_and_summary_say_the_estimator_is_out_of_reach() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let mut s = samples(20_000, 0.0, 1e-3);
    for x in &mut s {
        x.surface_torque_nm += 15e3;
    }
    write_csv(&csv, &s);
    let inst = "t_reach_out";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    // with the live line (not --quiet): on a pipe it is one line per 5 s and a final one
    let args: Vec<&str> = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max")
        .into_iter()
        .filter(|a| *a != "--quiet")
        .collect();
    let mut h = Proc::spawn("host", &args, None);
    let st = h.wait(T);
    let err = h.stderr_text();
    assert!(st.success(), "{err}");
    let last_line = err
        .lines()
        .rfind(|l| l.starts_with("t "))
        .unwrap_or_else(|| panic!("no live line:\n{err}"));
    assert!(
        last_line.contains("| estimator out of reach: torque +")
            && last_line.ends_with("kN·m above model, open loop"),
        "{last_line}"
    );
    let summary = err
        .lines()
        .find(|l| l.starts_with("estimator: "))
        .unwrap_or_else(|| panic!("no estimator summary:\n{err}"));
    assert!(
        summary.starts_with("estimator: out of reach 9") && summary.contains("(torque above model"),
        "{summary}"
    );
}

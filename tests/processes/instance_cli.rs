//! One kernel per instance, one host per kernel, nothing left behind (issue 16 item 4,
//! FINDINGS M10 and m20): a second `kernel` on an instance refuses to start and names the
//! running one's pid; a second `host` on a busy kernel gives up with "kernel busy with session
//! X" while the first session streams on undisturbed; `replay` and `run` leave no file of their
//! private instance in `/dev/shm`.

use crate::procs as common;

use std::time::Duration;

use common::{Proc, host_args, samples, small_config, write_csv};
use drilltwin::host::link::instance::remove_instance_files;

const T: Duration = Duration::from_secs(60);

/// Files in /dev/shm whose name contains `pat`.
fn shm_files(pat: &str) -> Vec<String> {
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.contains(pat))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_second_kernel_and_a_second_host_are_refused_and_the_first_session_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let inst = "t_inst_busy";
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    k.wait_line("kernel: instance", Duration::from_secs(20));
    // A second kernel on the same instance refuses to start, naming the first.
    let mut k2 = Proc::spawn("kernel2", &["kernel", "--instance", inst], None);
    let status = k2.wait(Duration::from_secs(20));
    let err = k2.stderr_text();
    assert!(!status.success(), "{err}");
    assert!(
        err.contains(&format!(
            "another kernel (pid {}) already serves instance `{inst}`",
            k.pid()
        )),
        "{err}"
    );
    // Host A streams 6 s of rig time at rig pace.
    let a_csv = dir.path().join("a.csv");
    write_csv(&a_csv, &samples(600, 0.0, 0.01));
    let mut a = Proc::spawn(
        "host-a",
        &host_args(inst, a_csv.to_str().unwrap(), cfg, "rig"),
        None,
    );
    a.wait_line("connected to kernel", Duration::from_secs(20));
    // Host B on the same instance is refused while A streams.
    let b_csv = dir.path().join("b.csv");
    write_csv(&b_csv, &samples(100, 0.0, 0.01));
    let mut b = Proc::spawn(
        "host-b",
        &host_args(inst, b_csv.to_str().unwrap(), cfg, "max"),
        None,
    );
    let status = b.wait(T);
    let err = b.stderr_text();
    assert!(!status.success(), "{err}");
    assert!(err.contains("kernel busy with session"), "{err}");
    // A was not disturbed: it finishes with every sample accounted for, no kernel loss.
    let status = a.wait(T);
    let err = a.stderr_text();
    assert!(status.success(), "{err}");
    assert!(!err.contains("kernel lost"), "{err}");
    // And the kernel serves the next host once A is done.
    let mut c = Proc::spawn(
        "host-c",
        &host_args(inst, b_csv.to_str().unwrap(), cfg, "max"),
        None,
    );
    assert!(c.wait(T).success(), "{}", c.stderr_text());
    k.term();
    assert!(k.wait(T).success(), "{}", k.stderr_text());
    remove_instance_files(inst);
    assert_eq!(shm_files(&format!("dt_{inst}_")), Vec::<String>::new());
}

#[test]
fn replay_and_run_leave_nothing_in_dev_shm() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let out = dir.path().join("run");
    let mut r = Proc::spawn(
        "run",
        &[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    let pid = r.pid();
    assert!(r.wait(T).success(), "{}", r.stderr_text());
    assert_eq!(shm_files(&format!("dt_run-{pid}-")), Vec::<String>::new());
    // Replay through a kernel child (its own private instance).
    let mut p = Proc::spawn(
        "replay",
        &["replay", out.join("session.rec").to_str().unwrap()],
        None,
    );
    let pid = p.pid();
    assert!(
        p.wait(T).success(),
        "{}\n{}",
        p.stdout_text(),
        p.stderr_text()
    );
    assert_eq!(
        shm_files(&format!("dt_replay-{pid}-")),
        Vec::<String>::new()
    );
}

//! WITS0 as rigs run it (issue 16 item 2; FINDINGS B3, M7, M8, M9), between real `kernel` and
//! `host` processes: `--wits-units fps` reads a US feed in klbf / kft·lbf and says so at start;
//! a `tcp://` feed that is not up yet, then drops, is reconnected with back-off and the host does
//! not end; a `listen://` host reads the next client after one leaves; the accounting closes
//! across the gaps; a stdin replay without `--rate-hz` and a tool-on config without a tool
//! channel are warned about.

use crate::procs as common;

use std::io::Write;
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use common::{Proc, accounting_line, num_after, small_config};
use drilltwin::host::link::instance::remove_instance_files;

const T: Duration = Duration::from_secs(60);

/// `n` record-01 frames from a US rig: 120 rpm, hook load 319.2 klb, WOB 31.5 klb, 7 kft·lbf.
fn us_frames(n: usize) -> String {
    "&&\r\n0120120.0\r\n0114319.2\r\n011631.5\r\n01187.0\r\n!!\r\n".repeat(n)
}

/// A port nothing listens on (bound, then released).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A kernel for `inst`, given a moment to create its services: a host that opens them at the
/// same instant can fail both with `HangsInCreation` (an IPC start-up race seen under parallel
/// test load, not a WITS0 matter).
fn start_kernel(inst: &str) -> Proc {
    let k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    k.wait_line("kernel: instance", T);
    std::thread::sleep(Duration::from_millis(500));
    k
}

fn stop_kernel(mut k: Proc, inst: &str) {
    k.term();
    k.wait(T);
    remove_instance_files(inst);
}

#[test]
fn us_units_are_read_as_fps_with_the_table_printed_and_replay_warnings_given() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let wits = dir.path().join("us.wits");
    std::fs::write(&wits, us_frames(300)).unwrap();
    let inst = "t_wits0_units";
    let k = start_kernel(inst);
    for units in ["fps", "metric"] {
        let rec = dir.path().join(format!("{units}.rec"));
        let args = [
            "host",
            "--input",
            "wits0:-",
            "--rate-hz",
            "100",
            "--wits-units",
            units,
            "--config",
            cfg,
            "--instance",
            inst,
            "--record",
            rec.to_str().unwrap(),
            "--quiet",
        ];
        let mut h = Proc::spawn(units, &args, Some(&wits));
        let st = h.wait(T);
        let err = h.stderr_text();
        assert!(st.success(), "{err}");
        // The table, once, at start.
        let want = if units == "fps" {
            "0114 hook_load [klbf], 0116 wob [klbf], 0118 surface_torque [kft.lbf], 0120 surface_speed [rpm]"
        } else {
            "0114 hook_load [kdaN], 0116 wob [kdaN], 0118 surface_torque [kN.m]"
        };
        let line = err
            .lines()
            .find(|l| l.starts_with(&format!("WITS0 units {units} (--wits-units): ")))
            .unwrap_or_else(|| panic!("no units line:\n{err}"));
        assert!(line.contains(want), "{line}");
        // --rate-hz given, tool off in the config: no replay warning, no tool warning.
        assert!(!err.contains("without --rate-hz"), "{err}");
        assert!(!err.contains("tool-state channel"), "{err}");
        let r = drilltwin::host::record::read(&rec).unwrap();
        assert_eq!(r.inputs.len(), 300);
        let s = r.inputs[10];
        let (hl_kn, wob_kn, tq_knm) = (
            s.hook_load_n / 1e3,
            s.wob_n / 1e3,
            s.surface_torque_nm / 1e3,
        );
        if units == "fps" {
            // 319.2 klbf = 1419.9 kN, 31.5 klbf = 140.1 kN, 7 kft·lbf = 9.49 kN·m.
            assert!((hl_kn - 1419.87).abs() < 0.1, "{hl_kn}");
            assert!((wob_kn - 140.12).abs() < 0.05, "{wob_kn}");
            assert!((tq_knm - 9.4906).abs() < 0.001, "{tq_knm}");
        } else {
            // The same numbers read as metric (KDN, KNM): what main did silently.
            assert!((hl_kn - 3192.0).abs() < 0.1, "{hl_kn}");
            assert!((tq_knm - 7.0).abs() < 1e-6, "{tq_knm}");
        }
    }
    // A stdin replay without --rate-hz, with a config that has the tool on: both warned, once.
    let tool_cfg = dir.path().join("tool.toml");
    std::fs::write(
        &tool_cfg,
        common::SMALL_TOML.replace("enabled = false", "enabled = true"),
    )
    .unwrap();
    let args = [
        "host",
        "--input",
        "wits0:-",
        "--config",
        tool_cfg.to_str().unwrap(),
        "--instance",
        inst,
        "--quiet",
    ];
    let mut h = Proc::spawn("no-rate", &args, Some(&wits));
    let st = h.wait(T);
    let err = h.stderr_text();
    assert!(st.success(), "{err}");
    assert_eq!(
        err.matches("warning: WITS0 on stdin without --rate-hz")
            .count(),
        1,
        "{err}"
    );
    assert!(err.contains("rig time is its arrival time"), "{err}");
    assert_eq!(
        err.matches("has no tool-state channel: the twin runs with the tool OFF")
            .count(),
        1,
        "{err}"
    );
    stop_kernel(k, inst);
}

/// Accept one client on `l` (within `T`), send it `n` frames and close.
fn serve(l: &TcpListener, n: usize) {
    let (mut s, _) = l.accept().unwrap();
    s.write_all(us_frames(n).as_bytes()).unwrap();
    s.flush().unwrap();
    drop(s);
}

#[test]
fn a_tcp_feed_not_up_yet_then_dropping_is_reconnected_and_the_accounting_closes() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let inst = "t_wits_reconnect";
    let k = start_kernel(inst);
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let input = format!("wits0:tcp://{addr}");
    let rec = dir.path().join("tcp.rec");
    let args = [
        "host",
        "--input",
        &input,
        "--rate-hz",
        "100",
        "--wits-keepalive",
        "0",
        "--config",
        cfg.to_str().unwrap(),
        "--instance",
        inst,
        "--record",
        rec.to_str().unwrap(),
        "--quiet",
    ];
    let mut h = Proc::spawn("host-tcp", &args, None);
    // Nothing listens yet: refused, retried with back-off (0.5 s, then 1 s, …).
    h.wait_line("cannot connect", Duration::from_secs(20));
    h.wait_line("attempt 2, retrying in 1.0 s", Duration::from_secs(20));
    let l = TcpListener::bind(&addr).unwrap();
    serve(&l, 40);
    h.wait_line("link lost after 40 frames", Duration::from_secs(20));
    // The server comes back: the host reconnects (0.5 s after a link that delivered).
    serve(&l, 25);
    // Then the server goes away for good: the host keeps retrying and does not end.
    drop(l);
    h.wait_line("link lost after 25 frames", Duration::from_secs(20));
    assert!(
        h.child.as_mut().unwrap().try_wait().unwrap().is_none(),
        "the host ended:\n{}",
        h.stderr_text()
    );
    // Let the host loop take the last frames, then stop it as Ctrl-C would.
    std::thread::sleep(Duration::from_millis(1500));
    h.term();
    let st = h.wait(T);
    let err = h.stderr_text();
    assert!(st.success(), "{err}");
    assert!(err.contains("stopped by signal"), "{err}");
    assert!(err.contains("link back after"), "{err}");
    let acc = accounting_line(&err);
    assert_eq!(num_after(&acc, "samples: read "), 65, "{acc}");
    assert_eq!(num_after(&acc, "sent "), 65, "{acc}");
    assert_eq!(num_after(&acc, "consumed "), 65, "{acc}");
    assert_eq!(num_after(&acc, "unaccounted "), 0, "{acc}");
    assert_eq!(num_after(&acc, "link: connects "), 2, "{acc}");
    assert_eq!(num_after(&acc, ", lost "), 2, "{acc}");
    assert!(num_after(&acc, "failed attempts ") >= 2, "{acc}");
    // Both connections' frames are recorded, on one grid: k / 100 Hz across the gap.
    let r = drilltwin::host::record::read(&rec).unwrap();
    assert_eq!(r.inputs.len(), 65);
    assert!((r.inputs[64].source_time_s - 0.64).abs() < 1e-9);
    stop_kernel(k, inst);
}

#[test]
fn a_listening_host_reads_the_next_client_after_one_leaves() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let inst = "t_wits_listen";
    let k = start_kernel(inst);
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let input = format!("wits0:listen://{addr}");
    let args = [
        "host",
        "--input",
        &input,
        "--rate-hz",
        "100",
        "--wits-keepalive",
        "0",
        "--config",
        cfg.to_str().unwrap(),
        "--instance",
        inst,
        "--quiet",
    ];
    let mut h = Proc::spawn("host-listen", &args, None);
    h.wait_line("waiting for a WITS0 client", Duration::from_secs(20));
    for (i, n) in [30, 20].into_iter().enumerate() {
        let t0 = Instant::now();
        let mut s = loop {
            match TcpStream::connect(&addr) {
                Ok(s) => break s,
                Err(_) if t0.elapsed() < Duration::from_secs(10) => {
                    std::thread::sleep(Duration::from_millis(50));
                }
                Err(e) => panic!("client {i}: {e}\n{}", h.stderr_text()),
            }
        };
        s.write_all(us_frames(n).as_bytes()).unwrap();
        drop(s);
        h.wait_line(
            &format!("client left after {n} frames"),
            Duration::from_secs(20),
        );
    }
    std::thread::sleep(Duration::from_millis(1000));
    h.term();
    let st = h.wait(T);
    let err = h.stderr_text();
    assert!(st.success(), "{err}");
    let acc = accounting_line(&err);
    assert_eq!(num_after(&acc, "samples: read "), 50, "{acc}");
    assert_eq!(num_after(&acc, "consumed "), 50, "{acc}");
    assert_eq!(num_after(&acc, "unaccounted "), 0, "{acc}");
    assert_eq!(num_after(&acc, "link: connects "), 2, "{acc}");
    stop_kernel(k, inst);
}

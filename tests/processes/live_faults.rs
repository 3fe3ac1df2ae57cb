//! Fault injection in the live path (issue 7), with real `drilltwin kernel` and `drilltwin host`
//! processes over iceoryx2, each case in its own instance: (a) a faulty source (drops,
//! duplicates, reorders, late samples, stalls, bad values, NaN and backwards time stamps),
//! (b) SIGSTOP of the kernel, (c) SIGSTOP of the host, (d) a full disk while recording (a
//! 160 KiB tmpfs), (e) a burst of input faster than the kernel with a tiny credit window (and
//! without back-pressure). Every case ends with the host's accounting line, which is parsed and
//! closed exactly ([`Acc::assert_closed`]), and printed as a table row (`ACCOUNTING` lines).

use crate::procs as common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{
    Acc, Proc, SIGCONT, SIGSTOP, accounting_line, host_args, samples, small_config, wait_line,
    write_csv,
};

const T: Duration = Duration::from_secs(120);

fn report(case: &str, h: &Proc) -> Acc {
    let line = accounting_line(&h.stderr_text());
    let acc = Acc::parse(&line);
    eprintln!("{line}");
    eprintln!(
        "ACCOUNTING {}\nACCOUNTING {}",
        Acc::header().replace('\n', "\nACCOUNTING "),
        acc.row(case)
    );
    acc.assert_closed(&line);
    acc
}

/// Every field of every recorded estimate is finite.
fn estimates_finite(rec: &Path) -> usize {
    let r = drilltwin::host::record::read(rec).unwrap();
    for (i, e) in r.estimates.iter().enumerate() {
        let v = e.f64_fields();
        assert!(v.iter().all(|x| x.is_finite()), "estimate {i}: {e:?}");
    }
    r.estimates.len()
}

#[test]
fn a_faulty_source_every_sample_accounted() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 20_000;
    write_csv(&csv, &samples(n, 0.0, 1e-3));
    let inst = "t_flt_source";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let rec = dir.path().join("f.rec");
    let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max");
    let spec = "seed=11,drop=0.01,dup=0.01,reorder=0.01,late=0.01,late_by=5,stall=0.0005,stall_ms=30,value=0.01,nan_time=0.005,backwards=0.005";
    args.extend(["--inject-faults", spec, "--record", rec.to_str().unwrap()]);
    let mut h = Proc::spawn("host", &args, None);
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    let acc = report("(a) faulty source", &h);
    let line = accounting_line(&h.stderr_text());
    assert_eq!(acc.read, n as u64);
    assert!(acc.inj_drop > 0 && acc.inj_dup > 0, "{line}");
    // Every NaN and every backwards time stamp the injector made reached the kernel and was
    // rejected there (duplicates of them, reordered and late samples add to the counts).
    let nan = common::num_after(&line, "NaN time ");
    let back = common::num_after(&line, "time back ");
    assert!(acc.k_rej_nan >= nan && nan > 0, "{line}");
    assert!(acc.k_rej_back >= back && back > 0, "{line}");
    // Nothing lost on the way: the credit window kept the kernel's buffer from overflowing.
    assert_eq!(
        (acc.dropped, acc.unacked, acc.est_lost),
        (0, 0, 0),
        "{line}"
    );
    // Bad values are held by the twin, never passed on as non-finite estimates.
    assert_eq!(estimates_finite(&rec) as u64, acc.est);
}

/// Stream at x2 rig pace, SIGSTOP `victim` for 1.5 s after the host connected, then SIGCONT;
/// returns the host (finished) and the (notice, recovery) times.
fn sigstop_case(inst: &str, stop_kernel: bool) -> (Acc, Duration, Duration, Proc, Proc) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 20_000; // 20 s rig time, 10 s at x2
    write_csv(&csv, &samples(n, 0.0, 1e-3));
    let k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "x2");
    let mut h = Proc::spawn("host", &args, None);
    h.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(1000));
    let victim = if stop_kernel { &k } else { &h };
    victim.signal(SIGSTOP);
    let stopped = Instant::now();
    // Who notices: the host notices a stopped kernel, the kernel a stopped host.
    let (lines, pat) = if stop_kernel {
        (&h.stderr, "kernel lost")
    } else {
        (&k.stderr, "treating it as gone")
    };
    let seen = wait_line(lines, pat, Duration::from_secs(10)).map(|(t, _)| t);
    let elapsed = stopped.elapsed();
    if elapsed < Duration::from_millis(1500) {
        std::thread::sleep(Duration::from_millis(1500) - elapsed);
    }
    victim.signal(SIGCONT);
    let resumed = Instant::now();
    let seen = seen.unwrap_or_else(|| panic!("{pat:?} not reported within 10 s"));
    let notice = seen - stopped;
    let (back, _) = h.wait_line("reconnected to kernel", Duration::from_secs(10));
    let recovery = back.saturating_duration_since(resumed);
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    let case = if stop_kernel {
        "(b) SIGSTOP kernel 1.5 s"
    } else {
        "(c) SIGSTOP host 1.5 s"
    };
    let acc = report(case, &h);
    eprintln!(
        "RECOVERY {case}: loss noticed after {notice:?}, SIGCONT -> host reconnected after {recovery:?}"
    );
    assert_eq!(acc.sent, n as u64);
    assert_eq!((acc.losses, acc.reconnects), (1, 1));
    assert_eq!(
        (acc.dropped, acc.not_resent, acc.unacked, acc.est_lost),
        (0, 0, 0, 0)
    );
    assert_eq!(acc.consumed, n as u64);
    (acc, notice, recovery, h, k)
}

#[test]
fn b_sigstop_of_the_kernel_is_reported_lost_and_back() {
    let (acc, notice, _, h, _k) = sigstop_case("t_flt_stop_kernel", true);
    assert!(notice < Duration::from_secs(2), "{notice:?}");
    // The same runner incarnation came back: nothing counted twice.
    assert_eq!(acc.recounted, 0);
    assert!(h.stderr_text().contains("kernel lost"));
}

#[test]
fn c_sigstop_of_the_host_the_kernel_times_it_out_and_serves_it_again() {
    let (acc, notice, _, _h, k) = sigstop_case("t_flt_stop_host", false);
    assert!(notice < Duration::from_secs(2), "{notice:?}");
    assert_eq!(acc.recounted, 0);
    // The kernel is still up and served two incarnations of the session.
    k.term();
    let (_, summary) = k.wait_line("session(s)", Duration::from_secs(10));
    assert!(summary.contains("2 session(s)"), "{summary}");
    assert!(summary.contains("host timeouts 1"), "{summary}");
}

struct Tmpfs(std::path::PathBuf);

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn d_full_disk_while_recording_is_reported_and_the_recording_stays_readable() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 20_000;
    let input = samples(n, 0.0, 1e-3);
    write_csv(&csv, &input);
    let mnt = dir.path().join("small");
    std::fs::create_dir(&mnt).unwrap();
    let ok = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=160k", "tmpfs"])
        .arg(&mnt)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(
        ok,
        "cannot mount a tmpfs (needs root): this test emulates the full disk with one"
    );
    let _guard = Tmpfs(mnt.clone());
    let inst = "t_flt_disk";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let rec = mnt.join("r.rec");
    let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max");
    args.extend(["--record", rec.to_str().unwrap()]);
    let mut h = Proc::spawn("host", &args, None);
    let st = h.wait(T);
    let err = h.stderr_text();
    // Reported: the failure while recording, and the exit status.
    assert!(!st.success(), "{err}");
    assert!(err.contains("recording stopped"), "{err}");
    assert!(
        err.contains("No space left on device") || err.contains("space"),
        "{err}"
    );
    assert!(err.contains("the recording is incomplete"), "{err}");
    // The stream itself went on: every sample accounted for.
    let acc = report("(d) full disk (160 KiB tmpfs) while recording", &h);
    assert_eq!(
        (acc.sent, acc.consumed, acc.dropped),
        (n as u64, n as u64, 0)
    );
    // The recording is readable up to its last whole record: at most a torn tail, and every
    // recorded input is the CSV's, in order.
    let r = drilltwin::host::record::read(&rec).unwrap();
    assert!(r.problems.len() <= 1, "{:?}", r.problems);
    if let Some(p) = r.problems.first() {
        assert!(p.starts_with("torn tail"), "{p}");
    }
    assert!(
        !r.inputs.is_empty() && r.inputs.len() < n,
        "{}",
        r.inputs.len()
    );
    for (a, b) in r.inputs.iter().zip(&input) {
        assert_eq!(a.source_time_s.to_bits(), b.source_time_s.to_bits());
    }
    assert!(r.header.runner.is_some());
    eprintln!(
        "FULL-DISK: recording holds {} inputs, {} estimates; problems {:?}; size {} bytes",
        r.inputs.len(),
        r.estimates.len(),
        r.problems,
        std::fs::metadata(&rec).unwrap().len()
    );
}

#[test]
fn e_burst_faster_than_the_kernel() {
    let dir = tempfile::tempdir().unwrap();
    // A kernel much slower than the input: 64 elements at dt 1e-4, 10 steps per 1 ms sample.
    let cfg = dir.path().join("slow.toml");
    std::fs::write(
        &cfg,
        "[sim]\nelements = 64\ndt_s = 1.0e-4\noutput_hz = 1000.0\n[tool]\nenabled = false\n",
    )
    .unwrap();
    let csv = dir.path().join("in.csv");
    let n = 4000;
    write_csv(&csv, &samples(n, 0.0, 1e-3));
    let csv = csv.to_str().unwrap();
    let cfg = cfg.to_str().unwrap();
    // With back-pressure and a window of 2: the host waits, nothing is lost.
    let inst = "t_flt_burst";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let mut args = host_args(inst, csv, cfg, "max");
    args.extend(["--flow", "credit:2"]);
    let mut h = Proc::spawn("host", &args, None);
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    let acc = report("(e) burst, credit window 2", &h);
    assert_eq!(
        (acc.sent, acc.consumed, acc.dropped),
        (n as u64, n as u64, 0)
    );
    assert!(acc.max_in_flight <= 2, "{acc:?}");
    assert!(acc.stalls > 0, "the host never had to wait: {acc:?}");
    // Without back-pressure: the kernel's 256-sample buffer overflows; every overwritten sample
    // is counted as dropped, none is unaccounted.
    let inst = "t_flt_burst_ovw";
    let _k2 = Proc::spawn("kernel2", &["kernel", "--instance", inst], None);
    let mut args = host_args(inst, csv, cfg, "max");
    args.extend(["--flow", "overwrite"]);
    let mut h = Proc::spawn("host-ovw", &args, None);
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    let acc = report("(e) burst, no back-pressure (overwrite)", &h);
    assert_eq!(acc.sent, n as u64);
    assert!(acc.dropped > 0, "the buffer never overflowed: {acc:?}");
    assert_eq!(acc.consumed + acc.dropped, n as u64);
}

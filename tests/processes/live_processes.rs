//! Multi-process tests of the live soft sensor: `drilltwin kernel` + `drilltwin host` as real
//! processes over iceoryx2 (each test in its own instance, so they run in parallel), including
//! kill -9 of either side. Every child is killed by a Drop guard; every wait is bounded.

use crate::procs as common;

use std::time::{Duration, Instant};

use common::{Proc, host_args, num_after, samples, small_config, write_csv};
use drilltwin::host::ingest::csv::{CsvOptions, CsvSurfaceReader};
use drilltwin::host::link::stepper::encode_config;
use drilltwin::host::output::Row;
use drilltwin::host::record::{self, replay};
use drilltwin::shared::Interpolation;

const T: Duration = Duration::from_secs(60);

fn accounting(p: &Proc) -> String {
    p.stderr_text()
        .lines()
        .find(|l| l.starts_with("samples: read"))
        .unwrap_or_else(|| panic!("no accounting line:\n{}", p.stderr_text()))
        .to_string()
}

#[test]
fn hundred_thousand_samples_end_to_end_bit_identical_to_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 100_000;
    // 1.5 ms apart on a 1 ms grid: one or two steps per sample, off-grid times.
    write_csv(&csv, &samples(n, 100.0, 1.5e-3));
    let inst = "t_e2e_100k";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let rec = dir.path().join("run.rec");
    let out = dir.path().join("est.csv");
    let t0 = Instant::now();
    let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max");
    args.extend([
        "--record",
        rec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut h = Proc::spawn("host", &args, None);
    let st = h.wait(T);
    let wall = t0.elapsed();
    let acc = accounting(&h);
    eprintln!("{acc}\nwall {wall:?}");
    assert!(st.success(), "{}", h.stderr_text());
    assert_eq!(num_after(&acc, "read "), n as u64);
    assert_eq!(num_after(&acc, "sent "), n as u64);
    assert_eq!(num_after(&acc, "consumed "), n as u64);
    assert_eq!(num_after(&acc, "rejected "), 0);
    assert_eq!(num_after(&acc, "dropped "), 0);
    assert_eq!(num_after(&acc, "unacknowledged "), 0);
    assert_eq!(num_after(&acc, "lost "), 0);

    // The same inputs in-process: CSV reader -> Resampler -> AnyTwin.
    let inputs: Vec<_> = CsvSurfaceReader::from_path(&csv, CsvOptions::default())
        .unwrap()
        .map(|s| s.unwrap())
        .collect();
    assert_eq!(inputs.len(), n);
    let (cfg_v, _) = drilltwin::host::config_file::load(Some(&cfg)).unwrap();
    let blob = encode_config(&cfg_v).unwrap();
    let want = replay::run_inproc(&blob, &inputs, Interpolation::Linear, None).unwrap();
    let r = record::read(&rec).unwrap();
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert_eq!(r.inputs.len(), n);
    for (a, b) in r.inputs.iter().zip(&inputs) {
        assert_eq!(
            (a.source_time_s.to_bits(), a.surface_speed_rad_s.to_bits()),
            (b.source_time_s.to_bits(), b.surface_speed_rad_s.to_bits())
        );
    }
    let d = replay::compare(&r.estimates, &want);
    assert!(d.identical(), "{d:?}");
    assert_eq!(r.estimates.len(), ((n - 1) as f64 * 1.5) as usize);
    // The estimate CSV (`--out`) has one row per estimate, in the columns of `export --csv`
    // and `timeseries.csv` (the same names for the same data: `t_s` the twin's time,
    // `input_t_s` the rig time).
    let mut csv_out = csv::Reader::from_path(&out).unwrap();
    assert_eq!(
        csv_out.headers().unwrap(),
        &drilltwin::host::output::csv::columns()[..]
    );
    let rows: Vec<Row> = csv_out.deserialize().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), want.len());
    // Each row is its estimate written at the columns' precision (output::columns::precision),
    // exactly: read back and written again, the cells are the same text.
    for (row, e) in rows.iter().zip(&r.estimates) {
        assert_eq!(row.cells(), Row::from_estimate(e).cells());
    }
    eprintln!(
        "THROUGHPUT {} samples, {} steps in {wall:?}: {:.0} samples/s",
        n,
        want.len(),
        n as f64 / wall.as_secs_f64()
    );
}

#[test]
fn kill9_of_the_kernel_is_noticed_and_a_restarted_kernel_serves() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 20_000;
    write_csv(&csv, &samples(n, 0.0, 1e-3)); // 20 s rig time
    let inst = "t_e2e_kill_kernel";
    let mut k1 = Proc::spawn("kernel1", &["kernel", "--instance", inst], None);
    let mut h = Proc::spawn(
        "host",
        &host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "x8"),
        None,
    );
    h.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(700));
    k1.kill9();
    let killed = Instant::now();
    let (seen, line) = h.wait_line("kernel lost", Duration::from_secs(5));
    let notice = seen - killed;
    eprintln!("KILL9-KERNEL noticed after {notice:?}: {line}");
    assert!(notice < Duration::from_secs(1), "{notice:?}");
    let restart = Instant::now();
    let _k2 = Proc::spawn("kernel2", &["kernel", "--instance", inst], None);
    let (back, _) = h.wait_line("reconnected to kernel", Duration::from_secs(10));
    eprintln!(
        "KILL9-KERNEL recovery: kill -> reconnect {:?}, restart -> reconnect {:?}",
        back - killed,
        back - restart
    );
    let st = h.wait(T);
    let acc = accounting(&h);
    eprintln!("{acc}");
    assert!(st.success(), "{}", h.stderr_text());
    assert_eq!(num_after(&acc, "sent "), n as u64);
    assert_eq!(num_after(&acc, "dropped "), 0);
    assert_eq!(num_after(&acc, "unacknowledged "), 0);
    assert_eq!(num_after(&acc, "lost "), 0);
    assert_eq!(num_after(&acc, "kernel losses "), 1);
    assert_eq!(num_after(&acc, "reconnects "), 1);
}

#[test]
fn kill9_of_the_host_leaves_the_kernel_serving_the_next_host() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let long = dir.path().join("long.csv");
    write_csv(&long, &samples(50_000, 0.0, 1e-3));
    let short = dir.path().join("short.csv");
    let n2 = 3000;
    write_csv(&short, &samples(n2, 0.0, 1e-3));
    let inst = "t_e2e_kill_host";
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    let mut h1 = Proc::spawn(
        "host1",
        &host_args(inst, long.to_str().unwrap(), cfg.to_str().unwrap(), "x4"),
        None,
    );
    h1.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(500));
    h1.kill9();
    let killed = Instant::now();
    // The kernel notices the silent host (its peer timeout is 500 ms) and keeps running.
    let (seen, _) = k.wait_line("treating it as gone", Duration::from_secs(5));
    eprintln!("KILL9-HOST noticed by the kernel after {:?}", seen - killed);
    assert!(seen - killed < Duration::from_secs(1));
    let mut h2 = Proc::spawn(
        "host2",
        &host_args(inst, short.to_str().unwrap(), cfg.to_str().unwrap(), "max"),
        None,
    );
    let st = h2.wait(T);
    let acc = accounting(&h2);
    assert!(st.success(), "{}", h2.stderr_text());
    assert_eq!(num_after(&acc, "sent "), n2 as u64);
    assert_eq!(num_after(&acc, "consumed "), n2 as u64);
    assert_eq!(num_after(&acc, "lost "), 0);
    // The kernel is still alive, then ends cleanly on SIGTERM and reports both sessions.
    assert!(k.child.as_mut().unwrap().try_wait().unwrap().is_none());
    k.term();
    let st = k.wait(Duration::from_secs(10));
    assert!(st.success(), "{st:?}");
    let (_, summary) = k.wait_line("session(s)", Duration::from_secs(2));
    assert!(summary.contains("2 session(s)"), "{summary}");
    assert!(summary.contains("host timeouts 1"), "{summary}");
}

/// Files of iceoryx2 instance `inst` in /dev/shm and /tmp/iceoryx2 (recursively), except the
/// one 16-byte `global_mgmt` file per prefix that iceoryx2 keeps by design (DEPS-NOTES §1).
fn iox_files(inst: &str) -> Vec<String> {
    let prefix = format!("dt_{inst}_");
    let mut out = Vec::new();
    let mut dirs = vec![
        std::path::PathBuf::from("/dev/shm"),
        std::path::PathBuf::from("/tmp/iceoryx2"),
    ];
    while let Some(d) = dirs.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
                continue;
            }
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with(&prefix) && !name.ends_with(".global_mgmt") {
                out.push(p.display().to_string());
            }
        }
    }
    out
}

#[test]
fn sigterm_and_sigint_end_host_and_kernel_cleanly_and_leave_nothing_stale() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    write_csv(&csv, &samples(30_000, 0.0, 1e-3)); // 30 s rig time, ~7 s at x4
    let inst = "t_e2e_signals";
    for f in iox_files(inst) {
        let _ = std::fs::remove_file(f);
    }
    let mut k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    for (i, (sig, name)) in [(common::SIGTERM, "SIGTERM"), (common::SIGINT, "SIGINT")]
        .into_iter()
        .enumerate()
    {
        let rec = dir.path().join(format!("h{i}.rec"));
        let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "x4");
        args.extend(["--record", rec.to_str().unwrap()]);
        let mut h = Proc::spawn(name, &args, None);
        h.wait_line("connected to kernel", T);
        std::thread::sleep(Duration::from_millis(800));
        h.signal(sig);
        let sent_at = Instant::now();
        let st = h.wait(Duration::from_secs(10));
        eprintln!("host {name}: exited {st:?} after {:?}", sent_at.elapsed());
        assert!(st.success(), "host on {name}: {st:?}\n{}", h.stderr_text());
        let err = h.stderr_text();
        assert!(err.contains("stopped by signal"), "{err}");
        // The final accounting is printed and closes: what was in flight is named.
        let line = common::accounting_line(&err);
        let acc = common::Acc::parse(&line);
        acc.assert_closed(&line);
        assert!(acc.sent > 0 && acc.sent < 30_000, "{line}");
        assert_eq!((acc.dropped, acc.est_lost), (0, 0), "{line}");
        // The recording is closed and readable: every sample sent is in it, no torn tail.
        let r = record::read(&rec).unwrap();
        assert!(r.problems.is_empty(), "{:?}", r.problems);
        assert_eq!(r.inputs.len() as u64, acc.sent);
        assert_eq!(r.estimates.len() as u64, acc.est);
        assert!(r.header.runner.is_some());
        // The kernel saw the host's goodbye (no timeout) and keeps serving.
        assert!(k.child.as_mut().unwrap().try_wait().unwrap().is_none());
    }
    // SIGTERM of the kernel while a host streams: the host is told at once, waits, and a new
    // kernel serves it to the end.
    let mut h = Proc::spawn(
        "host3",
        &host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "x8"),
        None,
    );
    h.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(500));
    k.signal(common::SIGINT);
    let st = k.wait(Duration::from_secs(10));
    assert!(st.success(), "kernel on SIGINT: {st:?}");
    let (_, summary) = k.wait_line("session(s)", Duration::from_secs(2));
    assert!(summary.contains("3 session(s)"), "{summary}");
    assert!(summary.contains("host timeouts 0"), "{summary}");
    h.wait_line("kernel announced its shutdown", Duration::from_secs(5));
    let mut k2 = Proc::spawn("kernel2", &["kernel", "--instance", inst], None);
    h.wait_line("reconnected to kernel", Duration::from_secs(10));
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    let line = common::accounting_line(&h.stderr_text());
    let acc = common::Acc::parse(&line);
    acc.assert_closed(&line);
    assert_eq!(
        (acc.sent, acc.consumed, acc.dropped),
        (30_000, 30_000, 0),
        "{line}"
    );
    assert_eq!((acc.losses, acc.reconnects), (1, 1), "{line}");
    k2.term();
    assert!(k2.wait(Duration::from_secs(10)).success());
    let (_, summary) = k2.wait_line("session(s)", Duration::from_secs(2));
    // It found nothing stale of its predecessor (which ended cleanly).
    assert!(summary.contains("stale nodes cleaned 0/0"), "{summary}");
    // Both ended cleanly: no node or port files of this instance remain.
    std::thread::sleep(Duration::from_millis(100));
    let left = iox_files(inst);
    assert!(left.is_empty(), "stale iceoryx2 files: {left:?}");
}

#[test]
fn ctrl_c_of_drilltwin_run_stops_kernel_child_and_host_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let cfg = dir.path().join("mid.toml");
    // 256 elements at dt 1e-4: several seconds of wall time even on an idle machine, so the
    // run is still streaming when the signal comes (32 elements finished 60 s in 0.8 s).
    std::fs::write(
        &cfg,
        "[sim]\nelements = 256\ndt_s = 1.0e-4\noutput_hz = 200.0\n[tool]\nenabled = false\n",
    )
    .unwrap();
    let mut p = Proc::spawn_group(
        "run",
        &[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--duration",
            "600",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let (_, line) = p.wait_line("kernel child pid", T);
    let pid: i32 = line.rsplit(' ').next().unwrap().parse().unwrap();
    p.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(800));
    // A terminal's Ctrl-C: SIGINT to the whole process group (run and its kernel child).
    p.signal_group(common::SIGINT);
    let st = p.wait(Duration::from_secs(15));
    let so = p.stdout_text();
    let err = p.stderr_text();
    assert!(st.success(), "{st:?}\n{err}\n{so}");
    assert!(so.contains("stopped by signal"), "{so}");
    assert!(!err.contains("restarting it"), "{err}");
    let line = common::accounting_line(&so);
    let acc = common::Acc::parse(&line);
    acc.assert_closed(&line);
    assert_eq!((acc.dropped, acc.est_lost), (0, 0), "{line}");
    assert!(!common::pid_alive(pid), "kernel child {pid} still alive");
    let r = record::read(&out.join("session.rec")).unwrap();
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert_eq!(r.inputs.len() as u64, acc.sent);
}

#[test]
fn fifo_and_cpu_are_applied_or_warned_and_the_kernel_serves_either_way() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    let n = 2000;
    write_csv(&csv, &samples(n, 0.0, 1e-3));
    for (inst, extra) in [
        ("t_e2e_rt_ok", vec!["--fifo", "10", "--cpu", "1"]),
        ("t_e2e_rt_bad", vec!["--fifo", "0", "--cpu", "4095"]),
    ] {
        let mut args = vec!["kernel", "--instance", inst];
        args.extend(extra.iter().copied());
        let mut k = Proc::spawn(inst, &args, None);
        k.wait_line("kernel: instance", T);
        // Wait until the runner thread reported its scheduling (applied or warned).
        let t0 = Instant::now();
        let report = loop {
            let text = k.stderr_text();
            let rt: Vec<String> = text
                .lines()
                .filter(|l| l.starts_with("realtime:") || l.contains("warning: cannot"))
                .map(String::from)
                .collect();
            if rt.len() >= 2 || t0.elapsed() > Duration::from_secs(20) {
                break rt;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        eprintln!("REALTIME {inst} {extra:?}: {report:?}");
        assert_eq!(report.len(), 2, "{report:?}");
        // What the kernel says it got is what the OS shows for its runner thread.
        let pid = k.pid();
        let task = std::fs::read_dir(format!("/proc/{pid}/task"))
            .unwrap()
            .flatten()
            .find(|t| {
                std::fs::read_to_string(t.path().join("comm"))
                    .map(|c| c.trim() == "kernel-runner")
                    .unwrap_or(false)
            })
            .expect("kernel-runner thread")
            .path();
        let sched = std::fs::read_to_string(task.join("sched")).unwrap();
        let policy_fifo = sched
            .lines()
            .any(|l| l.starts_with("policy") && l.trim_end().ends_with(" 1"));
        let status = std::fs::read_to_string(task.join("status")).unwrap();
        let cpus = status
            .lines()
            .find(|l| l.starts_with("Cpus_allowed_list"))
            .unwrap()
            .to_string();
        let claims_fifo = report.iter().any(|l| l.contains("under SCHED_FIFO"));
        let claims_pin = report.iter().any(|l| l.contains("pinned to CPU 1"));
        assert_eq!(claims_fifo, policy_fifo, "{report:?} vs {sched}");
        assert_eq!(
            claims_pin,
            cpus.trim_end().ends_with("\t1"),
            "{report:?} vs {cpus}"
        );
        if inst == "t_e2e_rt_bad" {
            // Priority 0 is invalid for SCHED_FIFO and CPU 4095 does not exist: both warn.
            assert!(!claims_fifo && !claims_pin, "{report:?}");
        }
        let mut h = Proc::spawn(
            "host",
            &host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max"),
            None,
        );
        let st = h.wait(T);
        assert!(st.success(), "{}", h.stderr_text());
        let line = accounting(&h);
        assert_eq!(num_after(&line, "consumed "), n as u64, "{line}");
        k.term();
        assert!(k.wait(Duration::from_secs(10)).success());
    }
}

#[test]
fn a_recording_replays_bit_identically_with_the_kernel_options_it_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    // 2.5 ms apart on the 1 ms grid: hold and linear differ between samples.
    write_csv(&csv, &samples(2000, 0.0, 2.5e-3));
    let inst = "t_e2e_rec_opts";
    let k = Proc::spawn(
        "kernel",
        &[
            "kernel",
            "--instance",
            inst,
            "--interp",
            "hold",
            "--publish-every",
            "3",
        ],
        None,
    );
    let rec = dir.path().join("r.rec");
    let mut args = host_args(inst, csv.to_str().unwrap(), cfg.to_str().unwrap(), "max");
    args.extend(["--record", rec.to_str().unwrap()]);
    let mut h = Proc::spawn("host", &args, None);
    assert!(h.wait(T).success(), "{}", h.stderr_text());
    k.term();
    let r = record::read(&rec).unwrap();
    let runner = r.header.runner.expect("runner options in the header");
    assert_eq!(
        (runner.interpolation, runner.publish_every),
        (Some(Interpolation::Hold), 3)
    );
    assert_eq!(r.header.version, drilltwin::host::record::FORMAT_VERSION);
    // Neither replay is told the options, both reproduce the recording bit for bit.
    for (name, extra) in [
        ("replay-inproc", vec!["--inproc"]),
        ("replay-kernel", vec![]),
    ] {
        let mut args = vec!["replay", rec.to_str().unwrap()];
        args.extend(extra);
        let mut p = Proc::spawn(name, &args, None);
        assert!(p.wait(T).success(), "{}", p.stderr_text());
        assert!(
            p.stdout_text().contains("bit-identical"),
            "{}",
            p.stdout_text()
        );
    }
    // Overriding them is allowed, differs, says why, and exits non-zero (any difference does).
    let mut p = Proc::spawn(
        "replay-override",
        &[
            "replay",
            rec.to_str().unwrap(),
            "--inproc",
            "--interp",
            "linear",
        ],
        None,
    );
    assert!(!p.wait(T).success(), "{}", p.stdout_text());
    let out = p.stdout_text();
    assert!(
        out.contains("differ") && out.contains("overrides the recorded kernel's Hold"),
        "{out}"
    );
    assert!(
        p.stderr_text().contains("replay differs"),
        "{}",
        p.stderr_text()
    );
}

//! Multi-process tests of the live soft sensor: `drilltwin kernel` + `drilltwin host` as real
//! processes over iceoryx2 (each test in its own instance, so they run in parallel), including
//! kill -9 of either side. Every child is killed by a Drop guard; every wait is bounded.

#[path = "procs/mod.rs"]
mod common;

use std::time::{Duration, Instant};

use common::{Proc, num_after, samples, small_config, write_csv};
use drilltwin_host::ingest::csv::{CsvOptions, CsvSurfaceReader};
use drilltwin_host::kernel_cmd::encode_config;
use drilltwin_host::replay;
use drilltwin_host::runner::Interpolation;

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
    let mut h = Proc::spawn(
        "host",
        &[
            "host",
            "--input",
            csv.to_str().unwrap(),
            "--pace",
            "max",
            "--config",
            cfg.to_str().unwrap(),
            "--instance",
            inst,
            "--record",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        None,
    );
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
    let (cfg_v, _) = drilltwin_host::config_file::load(Some(&cfg)).unwrap();
    let blob = encode_config(&cfg_v).unwrap();
    let want = replay::run_inproc(&blob, &inputs, Interpolation::Linear, None).unwrap();
    let r = replay::read(&rec).unwrap();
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
    // The estimate CSV has one row per estimate.
    let rows = std::fs::read_to_string(&out).unwrap().lines().count() - 1;
    assert_eq!(rows, want.len());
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
        &[
            "host",
            "--input",
            csv.to_str().unwrap(),
            "--pace",
            "x8",
            "--config",
            cfg.to_str().unwrap(),
            "--instance",
            inst,
            "--quiet",
        ],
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
        &[
            "host",
            "--input",
            long.to_str().unwrap(),
            "--pace",
            "x4",
            "--config",
            cfg.to_str().unwrap(),
            "--instance",
            inst,
            "--quiet",
        ],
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
        &[
            "host",
            "--input",
            short.to_str().unwrap(),
            "--pace",
            "max",
            "--config",
            cfg.to_str().unwrap(),
            "--instance",
            inst,
            "--quiet",
        ],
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

//! `drilltwin run` (smoke, and kill -9 of its kernel child), `synth` → `host` through a CSV
//! file and through WITS0 on stdin, recording → `replay` (in-process and via a kernel
//! process) bit-identical, and `export --csv`.

use crate::procs as common;

use std::time::{Duration, Instant};

use common::{Proc, num_after, small_config};

const T: Duration = Duration::from_secs(120);

fn accounting(text: &str) -> String {
    text.lines()
        .find(|l| l.starts_with("samples: read"))
        .unwrap_or_else(|| panic!("no accounting line:\n{text}"))
        .to_string()
}

#[test]
fn run_smoke_with_the_embedded_default() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut p = Proc::spawn(
        "run",
        &["run", "--duration", "2", "--out", out.to_str().unwrap()],
        None,
    );
    let st = p.wait(T);
    let so = p.stdout_text();
    assert!(st.success(), "{}\n{so}", p.stderr_text());
    let acc = accounting(&so);
    assert_eq!(num_after(&acc, "sent "), 201);
    assert_eq!(num_after(&acc, "dropped "), 0);
    assert_eq!(num_after(&acc, "lost "), 0);
    assert!(so.contains("twin vs truth"), "{so}");
    for f in ["estimates.csv", "session.rec", "truth.csv"] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Its recording replays bit-identically in-process.
    let mut r = Proc::spawn(
        "replay",
        &[
            "replay",
            out.join("session.rec").to_str().unwrap(),
            "--inproc",
        ],
        None,
    );
    assert!(r.wait(T).success(), "{}", r.stderr_text());
    assert!(
        r.stdout_text().contains("bit-identical"),
        "{}",
        r.stdout_text()
    );
}

#[test]
fn run_restarts_a_killed_kernel_child_and_the_host_reconnects() {
    let dir = tempfile::tempdir().unwrap();
    // dt 1e-4 with 256 elements: 60 s of rig time takes several seconds even on an idle
    // machine, so the kernel is still stepping when it is killed (32 elements finished 30 s
    // in well under a second once the direct step became one pass).
    let cfg = dir.path().join("mid.toml");
    std::fs::write(
        &cfg,
        "[sim]\nelements = 256\ndt_s = 1.0e-4\noutput_hz = 200.0\n[tool]\nenabled = false\n",
    )
    .unwrap();
    let mut p = Proc::spawn(
        "run",
        &[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--duration",
            "60",
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ],
        None,
    );
    let (_, line) = p.wait_line("kernel child pid", T);
    let pid: i32 = line.rsplit(' ').next().unwrap().parse().unwrap();
    p.wait_line("connected to kernel", T);
    std::thread::sleep(Duration::from_millis(400));
    let killed = Instant::now();
    // SAFETY: kill(2) of the run's child, a process this test started indirectly.
    assert_eq!(unsafe { kill(pid, 9) }, 0);
    let (seen, _) = p.wait_line("kernel lost", Duration::from_secs(5));
    let (back, _) = p.wait_line("reconnected to kernel", Duration::from_secs(10));
    eprintln!(
        "RUN-KILL9 noticed after {:?}, reconnected after {:?}",
        seen - killed,
        back - killed
    );
    assert!(seen - killed < Duration::from_secs(1));
    let st = p.wait(T);
    let so = p.stdout_text();
    assert!(st.success(), "{}\n{so}", p.stderr_text());
    assert!(so.contains("kernel restarts 1"), "{so}");
    let acc = accounting(&so);
    assert_eq!(num_after(&acc, "sent "), 6001);
    assert_eq!(num_after(&acc, "unacknowledged "), 0);
    assert_eq!(num_after(&acc, "lost "), 0);
    // The kernel is restarted at once (no wait for the host's peer timeout), and nothing its
    // predecessor consumed is counted as dropped by the new one.
    assert_eq!(num_after(&acc, "| dropped "), 0, "{acc}");
    assert_eq!(num_after(&acc, "consumed "), 6001, "{acc}");
    assert_eq!(num_after(&acc, "unaccounted "), 0, "{acc}");
}

unsafe extern "C" {
    fn kill(pid: i32, sig: i32) -> i32;
}

#[test]
fn synth_to_host_through_csv_and_through_wits0_on_stdin_then_replay_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let d = |f: &str| dir.path().join(f).to_str().unwrap().to_string();
    let cfg = small_config(dir.path());
    let cfg = cfg.to_str().unwrap();
    let mut s = Proc::spawn(
        "synth",
        &[
            "synth",
            "--config",
            cfg,
            "--duration",
            "10",
            "--rate-hz",
            "100",
            "--seed",
            "7",
            "--out",
            &d("s.csv"),
        ],
        None,
    );
    assert!(s.wait(T).success(), "{}", s.stderr_text());
    let mut s = Proc::spawn(
        "synth-w",
        &[
            "synth",
            "--config",
            cfg,
            "--duration",
            "10",
            "--rate-hz",
            "100",
            "--seed",
            "7",
            "--format",
            "wits0",
            "--out",
            &d("s.wits"),
        ],
        None,
    );
    assert!(s.wait(T).success(), "{}", s.stderr_text());
    let csv_text = std::fs::read_to_string(d("s.csv")).unwrap();
    assert!(csv_text.lines().next().unwrap().contains("true_bit_rpm"));
    assert_eq!(csv_text.lines().count(), 1002);
    assert!(std::path::Path::new(&d("s.truth.csv")).exists());

    let inst = "t_tools_synth";
    let _k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    for (name, input, extra, stdin) in [
        ("host-csv", d("s.csv"), vec!["--pace", "max"], None),
        (
            "host-wits",
            "wits0:-".to_string(),
            vec!["--rate-hz", "100"],
            Some(dir.path().join("s.wits")),
        ),
    ] {
        let rec = d(&format!("{name}.rec"));
        let mut args = vec![
            "host",
            "--input",
            &input,
            "--config",
            cfg,
            "--instance",
            inst,
            "--record",
            &rec,
            "--quiet",
        ];
        args.extend(extra);
        let mut h = Proc::spawn(name, &args, stdin.as_deref());
        let st = h.wait(T);
        let acc = accounting(&h.stderr_text());
        assert!(st.success(), "{}", h.stderr_text());
        assert_eq!(num_after(&acc, "read "), 1001, "{name}: {acc}");
        assert_eq!(num_after(&acc, "sent "), 1001, "{name}: {acc}");
        assert_eq!(num_after(&acc, "consumed "), 1001, "{name}: {acc}");
        assert_eq!(num_after(&acc, "lost "), 0, "{name}: {acc}");
        // 10 s at dt 1 ms, one estimate per step.
        assert_eq!(num_after(&acc, "received "), 10_000, "{name}: {acc}");
        let mut r = Proc::spawn("replay", &["replay", &rec, "--inproc"], None);
        assert!(r.wait(T).success(), "{}", r.stderr_text());
        assert!(
            r.stdout_text().contains("bit-identical"),
            "{}",
            r.stdout_text()
        );
    }
    // Both transports carry the same stream (WITS0 rounds to 6 decimals of its units).
    let a = drilltwin::host::record::read(std::path::Path::new(&d("host-csv.rec"))).unwrap();
    let b = drilltwin::host::record::read(std::path::Path::new(&d("host-wits.rec"))).unwrap();
    for (x, y) in a.inputs.iter().zip(&b.inputs) {
        assert!((x.source_time_s - y.source_time_s).abs() < 1e-9);
        assert!((x.surface_speed_rad_s - y.surface_speed_rad_s).abs() < 1e-5);
        assert!((x.hook_load_n - y.hook_load_n).abs() < 1.0);
    }
    // Replay through a kernel process, and export.
    let mut r = Proc::spawn("replay-proc", &["replay", &d("host-csv.rec")], None);
    assert!(r.wait(T).success(), "{}", r.stderr_text());
    assert!(
        r.stdout_text().contains("bit-identical"),
        "{}",
        r.stdout_text()
    );
    let mut e = Proc::spawn(
        "export",
        &["export", &d("host-csv.rec"), "--csv", "--out", &d("x.csv")],
        None,
    );
    assert!(e.wait(T).success(), "{}", e.stderr_text());
    let x = std::fs::read_to_string(d("x.csv")).unwrap();
    assert_eq!(x.lines().count(), 10_001);
    assert!(
        x.lines()
            .next()
            .unwrap()
            .starts_with("t_s,input_t_s,surface_rpm")
    );
    // The recorded inputs, in the columns `host --input` reads back.
    let mut e = Proc::spawn(
        "export-inputs",
        &[
            "export",
            &d("host-csv.rec"),
            "--csv",
            "--inputs",
            "--out",
            &d("in.csv"),
        ],
        None,
    );
    assert!(e.wait(T).success(), "{}", e.stderr_text());
    // 10 s at 100 Hz: 1001 samples (the 10,000 estimates are the other records).
    assert!(
        e.stderr_text()
            .contains("exported 1001 inputs (10000 other records"),
        "{}",
        e.stderr_text()
    );
    // Read back, they are the samples of the file the host was fed.
    let read = |f: &str| -> Vec<drilltwin::shared::SurfaceSample> {
        let opts = drilltwin::host::ingest::csv::CsvOptions::default();
        drilltwin::host::ingest::csv::CsvSurfaceReader::from_path(std::path::Path::new(&d(f)), opts)
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    let (fed, exported) = (read("s.csv"), read("in.csv"));
    assert_eq!(fed.len(), 1001);
    assert_eq!(exported.len(), fed.len());
    for (x, y) in exported.iter().zip(&fed) {
        assert_eq!(x.valid, y.valid);
        assert_eq!(x.source_time_s, y.source_time_s);
        assert!((x.surface_speed_rad_s - y.surface_speed_rad_s).abs() < 1e-12);
        assert!((x.surface_torque_nm - y.surface_torque_nm).abs() < 1e-9);
        assert!((x.hook_load_n - y.hook_load_n).abs() < 1e-6);
    }
}

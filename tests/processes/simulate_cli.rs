//! `drilltwin simulate` end to end on the embedded default (issue: what it must show), and its
//! CLI paths: `--config`, `--bha`, and the error paths (bad key, bad value, missing file).

use std::path::Path;
use std::process::Command;

use drilltwin::host::output::Row;
use drilltwin::host::study::analysis::{amplitude_spectrum, summarize};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drilltwin"))
}

fn read_rows(path: &Path) -> Vec<Row> {
    let mut r = csv::Reader::from_path(path).unwrap();
    r.deserialize().map(|x| x.unwrap()).collect()
}

/// The display columns of `timeseries.csv`: the same names, in the same order, as `drilltwin
/// export --csv` and `drilltwin host --out` (one table, `drilltwin::host::output::Row`).
const COLUMNS: &str = "t_s,input_t_s,surface_rpm,hwdp_top_rpm,bha_top_rpm,bit_rpm,bit_angular_accel_rad_s2,bit_twist_rad,bit_torque_knm,bit_force_kn,bit_axial_velocity_m_s,surface_torque_knm,hookload_kn,max_contact_force_kn,max_contact_depth_m,severity_ratio,residual_ratio,health_bits,sweeps_count,stuck_flag,torque_innovation_knm,torque_innovation_rms_knm,hookload_innovation_kn,speed_correction_rpm,friction_scale_ratio,wob_offset_kn,estimator_bits,operating_state_code,pumps_code,top_drive_rpm,top_drive_torque_knm,motor_rpm,motor_torque_knm,motor_differential_pressure_bar,bit_coulomb_friction_ratio,bit_static_friction_ratio,bit_torque_energy_mpa,bit_contact_friction_ratio,wall_friction_ratio,breakout_innovation_knm,flags,input_time_iso";

/// Amplitude of the spectrum of `x` at `f_hz` relative to the median amplitude in [lo, hi] Hz.
fn line_strength(x: &[f64], fs: f64, f_hz: f64, lo: f64, hi: f64) -> f64 {
    let s = amplitude_spectrum(x, fs);
    let df = s.freq_hz[1] - s.freq_hz[0];
    let k = (f_hz / df).round() as usize;
    let peak = s.amplitude[k.saturating_sub(2)..=k + 2]
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    let mut band: Vec<f64> = s
        .freq_hz
        .iter()
        .zip(&s.amplitude)
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(_, a)| *a)
        .collect();
    band.sort_by(|a, b| a.partial_cmp(b).unwrap());
    peak / band[band.len() / 2].max(1e-300)
}

/// The paper's case, both BHAs, 40 s: conventional shows stick–slip at about the first
/// torsional mode, composite shows the tool's 10 Hz in bit force and bit speed, and a wider,
/// higher bit-force range.
#[test]
fn paper_case_both_bhas() {
    let out = tempfile::tempdir().unwrap();
    let st = bin()
        .args(["simulate", "--duration", "40", "--quiet", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&st.stdout);
    assert!(
        st.status.success(),
        "{}\n{}",
        stdout,
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(
        stdout.contains("paper conventional") && stdout.contains("drilltwin composite"),
        "{stdout}"
    );

    for b in ["conventional", "composite"] {
        let header = std::fs::read_to_string(out.path().join(b).join("timeseries.csv")).unwrap();
        assert_eq!(header.lines().next().unwrap(), COLUMNS);
        assert_eq!(COLUMNS, drilltwin::host::output::csv::columns().join(","));
    }
    for f in [
        "fig07_bit_axial_force.png",
        "fig08_bit_axial_force_spectrum.png",
        "fig09_rotational_speed.png",
        "fig10_bit_speed_psd.png",
        "fig11_angular_acceleration.png",
        "fig12_torque.png",
        "fig13_phase_diagram.png",
    ] {
        let len = std::fs::metadata(out.path().join(f)).unwrap().len();
        assert!(len > 10_000, "{f} is {len} bytes");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    for b in ["conventional", "composite"] {
        let run = &summary["bha"][b]["run"];
        for k in [
            "elements",
            "dt_s",
            "steps",
            "wall_time_s",
            "real_time_factor",
            "max_sweeps",
            "median_sweeps",
            "unconverged_steps",
        ] {
            assert!(!run[k].is_null(), "summary.json bha.{b}.run.{k} missing");
        }
        let s = &summary["bha"][b]["summary"];
        for k in [
            "bit_rpm_min",
            "bit_rpm_max",
            "bit_rpm_mean",
            "stick_time_fraction",
            "stick_slip_severity",
            "wob_min_kn",
            "wob_max_kn",
            "surface_torque_min_knm",
            "surface_torque_max_knm",
            "bit_torque_amplitude_knm",
        ] {
            assert!(s[k].is_number(), "summary.json bha.{b}.summary.{k} missing");
        }
    }

    let conv = read_rows(&out.path().join("conventional/timeseries.csv"));
    let comp = read_rows(&out.path().join("composite/timeseries.csv"));
    let fs = 1.0 / (conv[1].t_s - conv[0].t_s);

    // Conventional: stick–slip. Stuck samples have bit speed ≈ 0; peak 1.6–2.6× surface.
    let sc = summarize(&conv, 0.0);
    assert!(
        sc.stick_time_fraction > 0.02,
        "no sticking: {}",
        sc.stick_time_fraction
    );
    for r in conv.iter().filter(|r| r.stuck_flag == 1) {
        assert!(
            r.bit_rpm.abs() < 0.01,
            "stuck but turning at {} rpm (t = {})",
            r.bit_rpm,
            r.t_s
        );
    }
    let ratio = sc.bit_rpm_max / 120.0;
    assert!(
        (1.6..=2.6).contains(&ratio),
        "peak {} rpm = {ratio:.2}× surface",
        sc.bit_rpm_max
    );
    // Period near the first torsional mode (0.104 Hz → 9.6 s; tests/physics/validation_analytic.rs).
    let period = sc.stick_slip_period_s.expect("no stick-slip period");
    assert!((period - 9.6).abs() < 1.0, "stick-slip period {period} s");

    // Composite: the tool's 10 Hz (and harmonics) in bit force and bit speed.
    let after: Vec<&Row> = comp.iter().filter(|r| r.t_s >= 5.0).collect();
    let wob: Vec<f64> = after.iter().map(|r| r.bit_force_kn).collect();
    let rpm: Vec<f64> = after.iter().map(|r| r.bit_rpm).collect();
    let wob_line = line_strength(&wob, fs, 10.0, 5.0, 50.0);
    let rpm_line = line_strength(&rpm, fs, 10.0, 5.0, 50.0);
    let rpm_conv: Vec<f64> = conv
        .iter()
        .filter(|r| r.t_s >= 5.0)
        .map(|r| r.bit_rpm)
        .collect();
    let rpm_line_conv = line_strength(&rpm_conv, fs, 10.0, 5.0, 50.0);
    println!(
        "10 Hz line / band median: bit force {wob_line:.0}, bit speed {rpm_line:.0} (conventional {rpm_line_conv:.1})"
    );
    assert!(wob_line > 100.0 && rpm_line > 30.0 && rpm_line > 10.0 * rpm_line_conv);
    assert!(
        line_strength(&wob, fs, 30.0, 5.0, 50.0) > 10.0,
        "no 30 Hz harmonic in the bit force"
    );
    // Bit force range wider and higher than conventional.
    let sk = summarize(&comp, 0.0);
    assert!(
        sk.wob_max_kn > sc.wob_max_kn + 30.0,
        "{} vs {}",
        sk.wob_max_kn,
        sc.wob_max_kn
    );
    assert!(sk.wob_max_kn - sk.wob_min_kn > 5.0 * (sc.wob_max_kn - sc.wob_min_kn));
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn config_file_and_bha_selection() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(
        dir.path(),
        "short.toml",
        "[sim]\nduration_s = 1.0\nelements = 32\ndt_s = 5.0e-4\n[operation]\nsurface_rpm = 90.0\n",
    );
    let out = dir.path().join("out");
    let st = bin()
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--bha",
            "conventional",
            "--config",
        ])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(out.join("conventional/timeseries.csv").exists());
    assert!(
        !out.join("composite").exists(),
        "--bha conventional ran the composite BHA"
    );
    let rows = read_rows(&out.join("conventional/timeseries.csv"));
    assert!((rows.last().unwrap().t_s - 1.0).abs() < 1e-9);
    assert!(
        (rows.last().unwrap().surface_rpm - 90.0).abs() < 1e-9,
        "config not applied"
    );
    assert!((rows[1].t_s - rows[0].t_s - 1.0 / 200.0).abs() < 1e-9);
    // `drilltwin config` prints a TOML that loads back as the default.
    let printed = bin().arg("config").output().unwrap();
    assert!(printed.status.success());
    let p = write(
        dir.path(),
        "printed.toml",
        &String::from_utf8_lossy(&printed.stdout),
    );
    let st = bin()
        .args([
            "simulate",
            "--quiet",
            "--no-plots",
            "--bha",
            "composite",
            "--duration",
            "0.05",
            "--elements",
            "32",
            "--config",
        ])
        .arg(&p)
        .arg("--out")
        .arg(dir.path().join("o2"))
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

#[test]
fn error_paths_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = bin()
            .args(args)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let bad_key = write(dir.path(), "bad_key.toml", "[sim]\ndt_sec = 1e-4\n");
    let (code, err) = run(&["simulate", "--quiet", "--config", bad_key.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("dt_sec") && err.contains("bad_key.toml"),
        "{err}"
    );

    let bad_value = write(dir.path(), "bad_value.toml", "[bit_rock]\nmu_s = -0.5\n");
    let (code, err) = run(&[
        "simulate",
        "--quiet",
        "--config",
        bad_value.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("bit_rock.mu_s") && err.contains("-0.5"),
        "{err}"
    );

    let bad_geom = write(
        dir.path(),
        "bad_geom.toml",
        "[[string.sections]]\nname = 'p'\nkind = 'pipe'\nod_mm = 127.0\nid_mm = 140.0\nlength_m = 100.0\n[[string.sections]]\nname = 'b'\nkind = 'bit'\nod_mm = 215.9\nid_mm = 0.0\nlength_m = 0.3\n",
    );
    let (code, err) = run(&[
        "simulate",
        "--quiet",
        "--config",
        bad_geom.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("string.sections[0].id_mm") && err.contains("140"),
        "{err}"
    );

    let (code, err) = run(&[
        "simulate",
        "--quiet",
        "--config",
        "/nonexistent/drilltwin.toml",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent/drilltwin.toml"), "{err}");

    let (code, err) = run(&["simulate", "--quiet", "--elements", "100"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("sim.elements") && err.contains("100"), "{err}");

    let (code, err) = run(&["simulate", "--quiet", "--dt=-1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("sim.dt_s"), "{err}");
}

/// A configuration whose `sim.elements` is no compiled size is refused the same way by every
/// command (exit 2, the one message naming the key, the value and the compiled sizes).
#[test]
fn an_element_count_that_is_not_compiled_is_one_error_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "e100.toml", "[sim]\nelements = 100\n");
    let cfg = cfg.to_str().unwrap();
    for args in [
        vec!["simulate", "--quiet", "--no-plots", "--config", cfg],
        vec!["synth", "--config", cfg, "--duration", "0.1"],
        vec!["kernel", "--config", cfg],
    ] {
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("e100.toml")
                && err.contains(
                    "sim.elements = 100 is not a compiled size (compiled: [32, 64, 128, 256])"
                ),
            "{args:?}: {err}"
        );
    }
}

/// `bench step --cpu N` with a CPU number past what a `cpu_set_t` can name is an error naming
/// the option and the value (exit 1), not an index past the set (an abort).
#[test]
fn bench_cpu_out_of_range_is_an_error() {
    let o = bin()
        .args([
            "bench",
            "step",
            "--cpu",
            "5000",
            "--elements",
            "32",
            "--steps",
            "10",
            "--warmup",
            "0",
            "--no-contact",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{:?}: {err}", o.status);
    assert!(
        err.contains("--cpu 5000") && err.contains("beyond the largest CPU number"),
        "{err}"
    );
}

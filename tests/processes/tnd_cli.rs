//! `drilltwin tnd` end to end on the two example wells (issue 13): outputs, the figures'
//! consistency with an independent computation, `--overlay`, and the error paths (bad survey
//! file, bad arguments) with their exit codes. Both example configs are loaded and validated.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use drilltwin::host::config_file;
use drilltwin::host::study::tnd::model::Tnd;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drilltwin"))
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn run(args: &[&str], out: &Path) -> Output {
    bin()
        .arg("tnd")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

#[test]
fn both_examples_load_and_validate() {
    for name in ["deviated.toml", "volve-15-9-F-5.toml"] {
        let (cfg, _) = config_file::load(Some(&example(name))).unwrap();
        assert_eq!(cfg.validate(), Ok(()), "{name}");
        assert!(
            !cfg.well.survey.is_empty() && !cfg.well.hole.is_empty(),
            "{name}"
        );
        assert!(cfg.well.survey_file.is_none());
    }
    let (v, _) = config_file::load(Some(&example("volve-15-9-F-5.toml"))).unwrap();
    assert_eq!(v.well.survey.len(), 100);
    assert_eq!(v.well.survey[0], [145.9, 0.0, 0.0]);
    assert_eq!(v.well.survey[99], [3790.0, 52.67, 22.04]);
    assert!((v.string_length_m() - 3126.43).abs() < 1e-9);
    // Attribution stays with the data.
    for f in ["volve-15-9-F-5.toml", "volve-15-9-F-5.survey.csv"] {
        let text = std::fs::read_to_string(example(f)).unwrap();
        assert!(
            text.contains(
                "Contains data from the Volve field, Equinor ASA and the Volve licence partners"
            ),
            "{f}"
        );
    }
}

/// Volve at the configured depth: the files are written, the table is printed, and the
/// rotating hook load equals Σ w_k ΔTVD_k over the components (no friction while rotating), an
/// identity computed here from the survey path and the config's weights, not by the model.
#[test]
fn volve_outputs_and_rotating_weight() {
    let out = tempfile::tempdir().unwrap();
    let stdout = ok(&run(
        &[
            "--config",
            example("volve-15-9-F-5.toml").to_str().unwrap(),
            "--mu",
            "0.2,0.3",
        ],
        out.path(),
    ));
    print!("{stdout}");
    for f in ["tnd.csv", "profile.csv", "summary.json", "broomstick.png"] {
        assert!(out.path().join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let header = std::fs::read_to_string(out.path().join("tnd.csv")).unwrap();
    assert!(header.starts_with("bit_depth_m,friction_case,friction_factor,pick_up_hook_load_kn,slack_off_hook_load_kn,rotating_hook_load_kn,drilling_hook_load_kn,off_bottom_torque_kn_m,drilling_torque_kn_m\n"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    let rows = summary["at_final_depth"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let rot = rows[0]["rotating_kn"].as_f64().unwrap();

    let (cfg, _) = config_file::load(Some(&example("volve-15-9-F-5.toml"))).unwrap();
    let tnd = Tnd::from_config(&cfg).unwrap();
    let mut bottom = cfg.string_length_m();
    let mut want = 0.0;
    for c in tnd.components.iter().rev() {
        let top = (bottom - c.length_m).max(0.0);
        want += c.weight_n_m * (tnd.path.at(bottom).tvd - tnd.path.at(top).tvd);
        bottom = top;
    }
    assert!(
        (rot - want / 1e3).abs() < 1e-3 * want / 1e3,
        "rotating {rot} kN vs Σ w ΔTVD {} kN",
        want / 1e3
    );
    for r in rows {
        let (up, down) = (
            r["pick_up_kn"].as_f64().unwrap(),
            r["slack_off_kn"].as_f64().unwrap(),
        );
        assert!(up > rot && rot > down, "{r}");
    }
    assert!(stdout.contains("bit at 3126.4 m MD"), "{stdout}");
}

/// `--overlay`: a trip out of the deviated well made from the model at μ 0.25 is fitted back
/// and the fit printed; a file without tripping samples is an error, not a silent nothing.
#[test]
fn overlay_on_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, _) = config_file::load(Some(&example("deviated.toml"))).unwrap();
    let tnd = Tnd::from_config(&cfg).unwrap();
    let mut csv = String::from("time [s],Bit Depth [ft],Hook Load [klbf]\n");
    let mut d = 5400.0;
    let mut t = 0.0;
    while d > 3000.0 {
        let h = tnd
            .solve(
                d,
                0.0,
                0.0,
                drilltwin::host::study::tnd::model::Motion::PickUp,
                drilltwin::host::study::tnd::model::Friction::Uniform(0.25),
                None,
            )
            .unwrap()
            .hook_load_n;
        csv.push_str(&format!("{t},{},{}\n", d / 0.3048, h / 4448.221615260505));
        d -= 0.5;
        t += 1.0;
    }
    let trip = dir.path().join("trip.csv");
    std::fs::write(&trip, csv).unwrap();
    let stdout = ok(&run(
        &[
            "--config",
            example("deviated.toml").to_str().unwrap(),
            "--overlay",
            trip.to_str().unwrap(),
            "--no-plots",
        ],
        &dir.path().join("out"),
    ));
    print!("{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("best-fit friction factor pick-up: mu "))
        .expect("fit printed");
    let mu: f64 = line["best-fit friction factor pick-up: mu ".len()..][..5]
        .parse()
        .unwrap();
    assert!((mu - 0.25).abs() < 2e-3, "{line}");
    assert!(
        !stdout.contains("slack-off: mu"),
        "no slack-off samples, no slack-off fit"
    );

    let still = dir.path().join("still.csv");
    std::fs::write(
        &still,
        "t_s,bit_depth_m,hookload_kn\n0,3000,900\n1,3000,900\n2,3000,900\n",
    )
    .unwrap();
    let o = run(
        &[
            "--config",
            example("deviated.toml").to_str().unwrap(),
            "--overlay",
            still.to_str().unwrap(),
            "--no-plots",
        ],
        &dir.path().join("out2"),
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no off-bottom, non-rotating samples while tripping")
            && err.contains("3 not moving"),
        "{err}"
    );
}

/// The Volve survey written as a WITSML 1.4.1 trajectory (stations in reverse order, MD in feet,
/// inclination in radians) loads to the same stations as its CSV.
#[test]
fn a_witsml_trajectory_gives_the_same_survey_as_its_csv() {
    let (csv_cfg, _) = config_file::load(Some(&example("volve-15-9-F-5.toml"))).unwrap();
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<trajectorys xmlns=\"http://www.witsml.org/schemas/1series\" version=\"1.4.1.1\">\n<trajectory uidWell=\"W\" uidWellbore=\"B\" uid=\"T\">\n",
    );
    for (k, st) in csv_cfg.well.survey.iter().enumerate().rev() {
        xml.push_str(&format!(
            "<trajectoryStation uid=\"s{k}\"><md uom=\"ft\">{}</md><incl uom=\"rad\">{}</incl><azi uom=\"dega\">{}</azi></trajectoryStation>\n",
            st[0] / 0.3048,
            st[1].to_radians(),
            st[2]
        ));
    }
    xml.push_str("</trajectory>\n</trajectorys>\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("t.xml"), xml).unwrap();
    let toml = std::fs::read_to_string(example("volve-15-9-F-5.toml"))
        .unwrap()
        .replace("volve-15-9-F-5.survey.csv", "t.xml");
    assert!(toml.contains("\"t.xml\""));
    std::fs::write(dir.path().join("c.toml"), toml).unwrap();
    let (xml_cfg, _) = config_file::load(Some(&dir.path().join("c.toml"))).unwrap();
    assert_eq!(xml_cfg.validate(), Ok(()));
    let (a, b) = (&csv_cfg.well.survey, &xml_cfg.well.survey);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b.iter()) {
        for j in 0..3 {
            assert!((x[j] - y[j]).abs() < 1e-9, "{x:?} vs {y:?}");
        }
    }
}

#[test]
fn error_paths() {
    let dir = tempfile::tempdir().unwrap();
    // A survey file with a bad cell: exit code 2 (configuration), the file, line and column.
    std::fs::write(
        dir.path().join("s.csv"),
        "md_m,inc_deg,azi_deg\n0,0,0\n6000,x,0\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("c.toml"),
        "[well]\nsurvey_file = \"s.csv\"\n",
    )
    .unwrap();
    let o = run(
        &["--config", dir.path().join("c.toml").to_str().unwrap()],
        &dir.path().join("o"),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("s.csv line 3: column `inc_deg`: `x` is not a number"),
        "{err}"
    );
    // A survey file whose stations are invalid: the validation error names the file.
    std::fs::write(
        dir.path().join("s.csv"),
        "md_m,inc_deg,azi_deg\n0,0,0\n6000,0,400\n",
    )
    .unwrap();
    let o = run(
        &["--config", dir.path().join("c.toml").to_str().unwrap()],
        &dir.path().join("o"),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("well.survey read from")
            && err.contains("well.survey[1]: azimuth azi_deg = 400"),
        "{err}"
    );
    // Survey and survey file together.
    std::fs::write(
        dir.path().join("c2.toml"),
        "[well]\nsurvey_file = \"s.csv\"\nsurvey = [[0.0, 0.0, 0.0], [6000.0, 0.0, 0.0]]\n",
    )
    .unwrap();
    let o = run(
        &["--config", dir.path().join("c2.toml").to_str().unwrap()],
        &dir.path().join("o"),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("given together with well.survey"));
    // Bad arguments: a friction factor out of range, a depth below the survey.
    let o = run(&["--mu", "0.2,3"], &dir.path().join("o"));
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--mu 3"));
    let o = run(
        &[
            "--config",
            example("deviated.toml").to_str().unwrap(),
            "--to-m",
            "6000",
        ],
        &dir.path().join("o"),
    );
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("below the survey's last station at 5500 m"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

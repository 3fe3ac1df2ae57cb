//! `drilltwin evaluate --drives`: the twin's top drive as a machine and its mud motor against the
//! truth of another model family (`drilltwin-truth`: distributed wave equations by
//! characteristics, its own top drive and motor, `truth/src/{top,motor}.rs`; issue 15 item 6,
//! the top-drive and motor part). Conventional paper BHA and string, paper bit law in both.
//!
//! Cases (truth → what the estimating twins see):
//!
//! * **top drive, stiff PI, 1 Hz**: the truth's top drive (`TopDrive::stiff`: J 1000 kg·m², 2 Hz
//!   speed loop, 0.2 Hz integral corner, 60 kN·m) spins the string from rest to the configured
//!   set-point; the twins see 1 Hz samples of the quill speed (0.5 rpm noise), the motor torque
//!   (1 % noise; it includes J·θ̈), the hook load (2 kN) and the set-point, linearly
//!   interpolated by the runner's resampler. Twins: `[top_drive] mode = "machine"` with the same
//!   data sheet, driven by the set-point (estimator on, and open loop), and the kinematic twin
//!   imposing the 1 Hz measured speed (estimator on: what the twin did before).
//! * **top drive, soft torque, 1 Hz**: the same with the truth's and the twin's soft torque
//!   (K_p = Z of the drill pipe, K_i = J·(2π·0.1 Hz)²).
//! * **mud motor, 100 Hz and 1 Hz**: the truth's motor (`MudMotor::example`, 9 m above the bit)
//!   at 3000 L/min under the configured surface speed (prescribed quill speed); the twins see
//!   speed, torque, hook load and flow. Twins: `[motor]` with the same data sheet (estimator
//!   on, and open loop) and a twin without the motor (estimator on: the 100–200 rpm error).
//!
//! Figures over the samples after the convergence window, against the truth at 100 Hz:
//! bit-rpm RMS error as % of the mean measured surface speed, the mean bit rpm error as % of the
//! true mean bit rpm, and the stick/slip agreement.

use drilltwin_shared::config::{SpeedController, TopDriveMode};
use drilltwin_shared::units::{L_MIN, rad_s_to_rpm};
use drilltwin_shared::wire::Channels;
use drilltwin_shared::{Config, Estimate, SurfaceSample};
use drilltwin_truth::output::Gaussian;
use drilltwin_truth::{MudMotor, Options, Sample, Simulator, Top, TopDrive};
use serde::Serialize;

use super::evaluate::{TRUTH_HZ, run_twin};
use crate::config_file::{Bha, bha_variant};

/// The motor case's flow, L/min (the truth's `MudMotor::example` reference flow).
pub const MOTOR_FLOW_L_MIN: f64 = 3000.0;

/// The options of the drive cases.
#[derive(Debug, Clone)]
pub struct DriveOptions {
    /// Simulated time per case, s.
    pub duration_s: f64,
    /// Convergence window left out of the figures, s.
    pub converge_s: f64,
    /// Elements of the estimating twins.
    pub elements: u32,
    /// Time step of the twins, s.
    pub dt_s: f64,
    /// Noise seed.
    pub seed: u64,
    /// Write each twin's time series with the truth's as CSV into this folder.
    pub dump: Option<std::path::PathBuf>,
}

/// One twin's figures in one case.
#[derive(Debug, Clone, Serialize)]
pub struct DriveResult {
    /// Case name.
    pub case: String,
    /// Input rate, Hz.
    pub rate_hz: f64,
    /// The estimating twin.
    pub twin: String,
    /// Bit-rpm RMS error, % of the mean measured surface speed.
    pub bit_rpm_rms_pct: f64,
    /// Mean bit rpm error, % of the true mean bit rpm.
    pub mean_bit_rpm_err_pct: f64,
    /// True and estimated mean bit rpm.
    pub true_mean_bit_rpm: f64,
    /// Estimated mean bit rpm.
    pub est_mean_bit_rpm: f64,
    /// Stick/slip agreement per sample.
    pub stick_accuracy: f64,
    /// Twin's top-speed RMS error against the truth's quill speed, rpm.
    pub top_rpm_rms: f64,
    /// True and estimated mean motor (rotor relative to stator) rpm (0 without a motor).
    pub true_mean_motor_rpm: f64,
    /// Estimated mean motor rpm.
    pub est_mean_motor_rpm: f64,
}

/// The truth's samples at 100 Hz for a case.
fn truth_run(
    cfg: &Config,
    o: &Options,
    flow: Option<f64>,
    duration_s: f64,
) -> anyhow::Result<Vec<Sample>> {
    let mut sim = Simulator::new(cfg, o).map_err(|e| anyhow::anyhow!("truth: {e}"))?;
    if let Some(q) = flow {
        sim.set_flow(q);
    }
    let mut v = Vec::new();
    sim.run(duration_s, TRUTH_HZ, |s| v.push(*s))
        .map_err(|e| anyhow::anyhow!("truth: {e}"))?;
    Ok(v)
}

/// The surface channels a rig would send, every `every`-th truth sample, with the noise of
/// `drilltwin synth` (0.5 rpm, 1 %, 2 kN) on the measured ones; set-point, WOB set-point and
/// flow as commanded.
fn rig_stream(cfg: &Config, truth: &[Sample], every: usize, seed: u64) -> Vec<SurfaceSample> {
    let mut g = Gaussian::new(seed);
    let wob = cfg.operation.wob_kn * 1e3;
    truth
        .iter()
        .step_by(every)
        .enumerate()
        .map(|(i, s)| {
            let mut valid = Channels::MEASURED | Channels::SPEED_SETPOINT;
            if s.flow_m3_s.is_finite() {
                valid |= Channels::FLOW;
            }
            SurfaceSample {
                seq: i as u64,
                source_time_s: s.t_s,
                receive_time_s: s.t_s,
                surface_speed_rad_s: (s.surface_speed_rad_s
                    + 0.5 * core::f64::consts::PI / 30.0 * g.draw())
                .max(0.0),
                surface_torque_nm: s.surface_torque_nm * (1.0 + 0.01 * g.draw()),
                hook_load_n: s.hook_load_n + 2e3 * g.draw(),
                wob_n: wob,
                flow_in_m3_s: s.flow_m3_s,
                speed_setpoint_rad_s: s.speed_setpoint_rad_s,
                valid: Channels(valid),
                ..SurfaceSample::default()
            }
        })
        .collect()
}

/// The figures of `est` (on the 100 Hz grid from the first sample's time) against `truth`.
fn figures(
    case: &str,
    rate: f64,
    twin: &str,
    est: &[Estimate],
    truth: &[Sample],
    from: usize,
) -> DriveResult {
    let n = est.len().min(truth.len());
    let (mut sq, mut st, mut top, mut eb, mut tb, mut ms, mut k) =
        (0.0, 0usize, 0.0, 0.0, 0.0f64, 0.0f64, 0usize);
    let (mut em, mut tm) = (0.0, 0.0);
    for i in from..n {
        let (e, t) = (&est[i], &truth[i]);
        sq += (e.bit_speed_rad_s - t.bit_speed_rad_s).powi(2);
        st += usize::from((e.stuck != 0) == t.stuck);
        top += (e.top_drive_speed_rad_s - t.surface_speed_rad_s).powi(2);
        eb += e.bit_speed_rad_s;
        tb += t.bit_speed_rad_s;
        ms += t.surface_speed_rad_s;
        em += e.motor_speed_rad_s;
        tm += t.motor_speed_rad_s;
        k += 1;
    }
    let kf = k.max(1) as f64;
    let rpm = rad_s_to_rpm;
    DriveResult {
        case: case.into(),
        rate_hz: rate,
        twin: twin.into(),
        bit_rpm_rms_pct: 100.0 * (sq / kf).sqrt() / (ms / kf).abs().max(1e-9),
        mean_bit_rpm_err_pct: 100.0 * (eb - tb) / tb.abs().max(1e-9),
        true_mean_bit_rpm: rpm(tb / kf),
        est_mean_bit_rpm: rpm(eb / kf),
        stick_accuracy: st as f64 / kf,
        top_rpm_rms: rpm((top / kf).sqrt()),
        true_mean_motor_rpm: rpm(tm / kf),
        est_mean_motor_rpm: rpm(em / kf),
    }
}

/// Write `est` against `truth` (100 Hz grid) as CSV.
fn dump(
    dir: &std::path::Path,
    name: &str,
    est: &[Estimate],
    truth: &[Sample],
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    let file: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let p = dir.join(format!("{file}.csv"));
    let mut w = csv::Writer::from_path(&p)?;
    w.write_record([
        "t_s",
        "true_bit_rpm",
        "est_bit_rpm",
        "true_surface_rpm",
        "est_top_rpm",
        "true_surface_torque_knm",
        "est_top_drive_torque_knm",
        "true_motor_rpm",
        "est_motor_rpm",
        "true_stuck",
        "est_stuck",
    ])?;
    for (e, t) in est.iter().zip(truth) {
        w.write_record(
            [
                t.t_s,
                rad_s_to_rpm(t.bit_speed_rad_s),
                rad_s_to_rpm(e.bit_speed_rad_s),
                rad_s_to_rpm(t.surface_speed_rad_s),
                rad_s_to_rpm(e.top_drive_speed_rad_s),
                t.surface_torque_nm * 1e-3,
                e.top_drive_torque_nm * 1e-3,
                rad_s_to_rpm(t.motor_speed_rad_s),
                rad_s_to_rpm(e.motor_speed_rad_s),
                f64::from(u8::from(t.stuck)),
                f64::from(e.stuck),
            ]
            .map(|x| format!("{x:.5}")),
        )?;
    }
    w.flush()?;
    Ok(())
}

/// Run the drive cases (sequentially; each is a truth run and up to three twins).
pub fn drive_cases(base: &Config, o: &DriveOptions) -> anyhow::Result<Vec<DriveResult>> {
    anyhow::ensure!(
        o.duration_s > o.converge_s && o.converge_s >= 0.0,
        "--duration must exceed --converge"
    );
    let mut nominal = bha_variant(base, Bha::Conventional, "evaluate --drives")
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    nominal.sim.elements = o.elements;
    nominal.sim.dt_s = o.dt_s;
    let from = (o.converge_s * TRUTH_HZ).round() as usize;
    let mut out = Vec::new();
    let variant = |c: &Config, f: &dyn Fn(&mut Config)| {
        let mut c = c.clone();
        f(&mut c);
        c
    };
    // Top drive cases.
    for (name, controller) in [
        ("top drive, stiff PI", SpeedController::Pi),
        ("top drive, soft torque", SpeedController::SoftTorque),
    ] {
        let mut to = Options::from_config(&nominal);
        let td = nominal.top_drive.clone();
        let j = td.inertia_kg_m2();
        to.top = Top::Drive(match controller {
            SpeedController::Pi => TopDrive {
                inertia_kg_m2: j,
                kp_nm_s_rad: j * 2.0 * core::f64::consts::PI * td.speed_bandwidth_hz,
                ki_nm_rad: j
                    * 2.0
                    * core::f64::consts::PI
                    * td.speed_bandwidth_hz
                    * 2.0
                    * core::f64::consts::PI
                    * td.integral_corner_hz,
                max_torque_nm: td.rated_torque_knm * 1e3,
            },
            SpeedController::SoftTorque => {
                let p = &nominal.string.sections[0];
                let g = nominal.material.youngs_modulus_gpa * 1e9
                    / (2.0 * (1.0 + nominal.material.poisson_ratio));
                let (od, id) = (p.od_mm * 1e-3, p.id_mm * 1e-3);
                let jp = core::f64::consts::PI / 32.0 * (od.powi(4) - id.powi(4));
                let z = jp * (g * nominal.material.density_kg_m3).sqrt();
                TopDrive::soft_torque(j, z, td.soft_torque_frequency_hz, td.rated_torque_knm * 1e3)
            }
        });
        let truth = truth_run(&nominal, &to, None, o.duration_s)?;
        let rate = 1.0;
        let stream = rig_stream(&nominal, &truth, (TRUTH_HZ / rate) as usize, o.seed);
        let machine = |est: bool| {
            variant(&nominal, &|c| {
                c.top_drive.mode = TopDriveMode::Machine;
                c.top_drive.controller = controller;
                c.estimator.enabled = est;
            })
        };
        for (twin, cfg) in [
            ("machine, estimator", machine(true)),
            ("machine, open loop", machine(false)),
            ("kinematic (1 Hz speed), estimator", nominal.clone()),
        ] {
            let est = run_twin(&cfg, &stream, truth.len())?;
            if let Some(d) = &o.dump {
                dump(d, &format!("{name} {rate}hz {twin}"), &est, &truth)?;
            }
            out.push(figures(name, rate, twin, &est, &truth, from));
        }
    }
    // Mud motor case.
    let mut mo = Options::from_config(&nominal);
    mo.motor = Some(MudMotor::example());
    let q = MOTOR_FLOW_L_MIN * L_MIN;
    let truth = truth_run(&nominal, &mo, Some(q), o.duration_s)?;
    for rate in [100.0, 1.0] {
        let stream = rig_stream(&nominal, &truth, (TRUTH_HZ / rate) as usize, o.seed);
        let with_motor = |est: bool| {
            variant(&nominal, &|c| {
                c.motor.enabled = true;
                c.estimator.enabled = est;
            })
        };
        for (twin, cfg) in [
            ("motor, estimator", with_motor(true)),
            ("motor, open loop", with_motor(false)),
            ("no motor, estimator", nominal.clone()),
        ] {
            let est = run_twin(&cfg, &stream, truth.len())?;
            if let Some(d) = &o.dump {
                dump(d, &format!("mud motor {rate}hz {twin}"), &est, &truth)?;
            }
            out.push(figures("mud motor", rate, twin, &est, &truth, from));
        }
    }
    Ok(out)
}

/// The results as a table.
pub fn drive_table(rs: &[DriveResult]) -> String {
    let mut s = String::from(
        "| case | input | twin | bit-rpm RMS % | mean bit rpm (true / est) | mean error % | stick/slip agree | top rpm RMS | mean motor rpm (true / est) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rs {
        s += &format!(
            "| {} | {} Hz | {} | {:.1} | {:.1} / {:.1} | {:+.1} | {:.1} % | {:.2} | {:.1} / {:.1} |\n",
            r.case,
            r.rate_hz,
            r.twin,
            r.bit_rpm_rms_pct,
            r.true_mean_bit_rpm,
            r.est_mean_bit_rpm,
            r.mean_bit_rpm_err_pct,
            100.0 * r.stick_accuracy,
            r.top_rpm_rms,
            r.true_mean_motor_rpm,
            r.est_mean_motor_rpm
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Short runs of every case: finite figures for every twin; the motor-aware twin's mean
    /// motor speed within 2 rpm of the truth's and its mean bit speed much closer than the
    /// motorless twin's (over 10–40 s the stick–slip phase still moves the means by ≈ 15 %:
    /// measured 17 % at 5–20 s, so no tighter bound here; the 120 s figures are in
    /// docs/estimation.md); the machine twin's top speed tracks the truth's quill.
    #[test]
    fn drive_cases_run_and_the_motor_matters() {
        let o = DriveOptions {
            duration_s: 40.0,
            converge_s: 10.0,
            elements: 32,
            dt_s: 1e-3,
            seed: 7,
            dump: None,
        };
        let r = std::thread::Builder::new()
            .stack_size(crate::twin_any::TWIN_STACK_BYTES)
            .spawn(move || drive_cases(&Config::default(), &o).unwrap())
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(r.len(), 12);
        for x in &r {
            assert!(
                x.bit_rpm_rms_pct.is_finite() && x.top_rpm_rms.is_finite(),
                "{x:?}"
            );
        }
        let get = |case: &str, rate: f64, twin: &str| {
            r.iter()
                .find(|x| x.case == case && x.rate_hz == rate && x.twin == twin)
                .unwrap()
        };
        for rate in [100.0, 1.0] {
            let with = get("mud motor", rate, "motor, open loop");
            let without = get("mud motor", rate, "no motor, estimator");
            println!("{rate} Hz: with {with:?}\nwithout {without:?}");
            assert!(
                with.mean_bit_rpm_err_pct.abs() + 15.0 < without.mean_bit_rpm_err_pct.abs(),
                "{with:?} {without:?}"
            );
            assert!(
                (with.est_mean_motor_rpm - with.true_mean_motor_rpm).abs() < 2.0,
                "{with:?}"
            );
            assert_eq!(without.est_mean_motor_rpm, 0.0);
        }
        let m = get("top drive, stiff PI", 1.0, "machine, open loop");
        assert!(m.top_rpm_rms < 5.0, "{m:?}");
    }
}

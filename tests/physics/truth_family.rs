//! The twin against the truth simulator of another model family (`drilltwin-truth`: distributed
//! axial–torsional wave equations solved by characteristics; the twin: a finite-element beam
//! with Newmark integration) on the paper's case, conventional BHA, from rest to 120 rpm, 60 s.
//! Both are summarised by the same code (`drilltwin_host::study::analysis::summarize`).
//!
//! They discretise the same physics (MODEL.md §1.5 damping, §3 boundaries, §4 bit law), so their
//! limit cycles must agree within bands stated from what differs:
//!
//! * stick–slip period and first stick: set by the string's first torsional mode and the bit
//!   law, both resolved by either model (the twin's f1 and the truth's f1 agree with the transfer
//!   matrix to < 0.3 %): 2 % and 0.3 s;
//! * bit-speed peak: both carry the stiffness-proportional (Rayleigh) damping that limits the
//!   slip phase's higher harmonics (without it the twin's peak is not mesh converged: 498 / 296 /
//!   332 rpm at 64 / 128 / 256 elements; the truth's is 294 rpm): 3 %;
//! * stick fraction: the exact set-valued stick of the truth against the twin's velocity band
//!   D_v = 1e-3 rad/s and its re-stick chatter: ±0.02;
//! * bit-speed minimum (the backward slip at re-stick, PHYSICS-REVIEW §C5): ±3 rpm;
//! * surface torque: the truth resolves the sharp torque fronts the bit sends up at stick and
//!   break-out, which the twin's 100 m pipe elements (128 elements) cut off above ≈ 8–17 Hz; its
//!   range grows with the mesh (max 11.4 / 12.2 / 13.7 kN·m at 64 / 128 / 256 elements). The
//!   truth's range must contain the twin's and exceed it by < 25 %.

use drilltwin::host::config_file::{Bha, bha_variant};
use drilltwin::host::ingest::csv::{CsvOptions, CsvSurfaceReader, WRITER_COLUMNS};
use drilltwin::host::output::Row;
use drilltwin::host::simulate::run_bha;
use drilltwin::host::source::synth::TRUTH_COLUMNS;
use drilltwin::host::study::analysis::{BhaSummary, summarize};
use drilltwin::host::twin_any::TWIN_STACK_BYTES;
use drilltwin::shared::Config;
use drilltwin::shared::units::{n_to_kn, nm_to_knm, rad_s_to_rpm};
use drilltwin_truth::{CsvWriter, Options, Sample, SensorNoise, Simulator, WobColumn, output};

fn paper_conventional() -> Config {
    bha_variant(&Config::default(), Bha::Conventional, "embedded default").unwrap()
}

fn twin_summary(cfg: Config) -> BhaSummary {
    std::thread::Builder::new()
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || {
            run_bha(&cfg, Bha::Conventional, &indicatif::ProgressBar::hidden())
                .unwrap()
                .summary
        })
        .unwrap()
        .join()
        .unwrap()
}

fn row(s: &Sample) -> Row {
    Row {
        t_s: s.t_s,
        surface_rpm: rad_s_to_rpm(s.surface_speed_rad_s),
        bit_rpm: rad_s_to_rpm(s.bit_speed_rad_s),
        surface_torque_knm: nm_to_knm(s.surface_torque_nm),
        bit_torque_knm: nm_to_knm(s.bit_torque_nm),
        bit_force_kn: n_to_kn(s.wob_at_bit_n),
        hookload_kn: n_to_kn(s.hook_load_n),
        bit_axial_velocity_m_s: s.bit_axial_velocity_m_s,
        stuck_flag: u8::from(s.stuck),
        ..Row::default()
    }
}

fn truth_summary(cfg: &Config) -> BhaSummary {
    let mut sim = Simulator::new(cfg, &Options::from_config(cfg)).unwrap();
    let mut rows = Vec::new();
    // 100 Hz (the twin samples at 200 Hz; 200 Hz does not divide the truth's 2 ms step).
    sim.run(cfg.sim.duration_s, 100.0, |s| rows.push(row(s)))
        .unwrap();
    summarize(&rows, 0.0)
}

#[test]
fn paper_case_limit_cycle_against_the_twin() {
    let cfg = paper_conventional();
    assert_eq!(cfg.sim.duration_s, 60.0);
    let twin = twin_summary(cfg.clone());
    let truth = truth_summary(&cfg);
    let p = |s: &BhaSummary| s.stick_slip_period_s.unwrap_or(f64::NAN);
    let f = |s: &BhaSummary| s.first_stick_time_s.unwrap_or(f64::NAN);
    println!("| paper case, conventional, 60 s        | twin (FE, 128 el.) | truth (MOC) |");
    println!("|---|---|---|");
    println!(
        "| stick–slip period, s                  | {:.2} | {:.2} |",
        p(&twin),
        p(&truth)
    );
    println!(
        "| first stick, s                        | {:.2} | {:.2} |",
        f(&twin),
        f(&truth)
    );
    println!(
        "| bit rpm min – max                     | {:.1} – {:.1} | {:.1} – {:.1} |",
        twin.bit_rpm_min, twin.bit_rpm_max, truth.bit_rpm_min, truth.bit_rpm_max
    );
    println!(
        "| stick fraction                        | {:.3} | {:.3} |",
        twin.stick_time_fraction, truth.stick_time_fraction
    );
    println!(
        "| surface torque min – max, kN·m        | {:.2} – {:.2} | {:.2} – {:.2} |",
        twin.surface_torque_min_knm,
        twin.surface_torque_max_knm,
        truth.surface_torque_min_knm,
        truth.surface_torque_max_knm
    );
    println!(
        "| bit torque min – max, kN·m            | {:.2} – {:.2} | {:.2} – {:.2} |",
        twin.bit_torque_min_knm,
        twin.bit_torque_max_knm,
        truth.bit_torque_min_knm,
        truth.bit_torque_max_knm
    );
    println!(
        "| WOB at the bit min – max, kN          | {:.1} – {:.1} | {:.1} – {:.1} |",
        twin.wob_min_kn, twin.wob_max_kn, truth.wob_min_kn, truth.wob_max_kn
    );
    println!(
        "| hook load min – max, kN               | {:.1} – {:.1} | {:.1} – {:.1} |",
        twin.hookload_min_kn, twin.hookload_max_kn, truth.hookload_min_kn, truth.hookload_max_kn
    );
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(p(&truth), p(&twin)) <= 0.02, "period");
    assert!((f(&truth) - f(&twin)).abs() <= 0.3, "first stick");
    assert!(rel(truth.bit_rpm_max, twin.bit_rpm_max) <= 0.03, "peak");
    assert!(
        (truth.bit_rpm_min - twin.bit_rpm_min).abs() <= 3.0,
        "minimum"
    );
    assert!(
        (truth.stick_time_fraction - twin.stick_time_fraction).abs() <= 0.02,
        "stick fraction"
    );
    let (tw, tr) = (
        twin.surface_torque_max_knm - twin.surface_torque_min_knm,
        truth.surface_torque_max_knm - truth.surface_torque_min_knm,
    );
    assert!(
        truth.surface_torque_min_knm <= twin.surface_torque_min_knm
            && truth.surface_torque_max_knm >= twin.surface_torque_max_knm
            && tr <= 1.25 * tw,
        "surface torque range {tr} vs {tw}"
    );
}

/// The truth CSV has the synth columns and units, and the host's reader reads it back.
#[test]
fn truth_csv_is_read_by_the_host() {
    assert_eq!(output::SURFACE_COLUMNS, WRITER_COLUMNS);
    assert_eq!(output::TRUTH_COLUMNS, TRUTH_COLUMNS);
    let cfg = paper_conventional();
    let mut sim = Simulator::new(&cfg, &Options::from_config(&cfg)).unwrap();
    let mut samples = Vec::new();
    let mut w = CsvWriter::new(
        Vec::new(),
        WobColumn::Surface,
        Some(SensorNoise::synth_like(3)),
    )
    .unwrap();
    sim.run(5.0, 100.0, |s| {
        samples.push(*s);
        w.write(s).unwrap();
    })
    .unwrap();
    let text = w.finish().unwrap();
    let rdr = CsvSurfaceReader::new(text.as_slice(), CsvOptions::default()).unwrap();
    let ignored: Vec<String> = rdr.ignored_columns().to_vec();
    let back: Vec<_> = rdr.map(|r| r.unwrap()).collect();
    assert_eq!(back.len(), samples.len());
    assert!(
        TRUTH_COLUMNS.iter().all(|c| ignored.iter().any(|i| i == c)),
        "{ignored:?}"
    );
    for (b, s) in back.iter().zip(&samples) {
        assert!((b.source_time_s - s.t_s).abs() < 1e-9);
        // Within 6σ of the synth noise figures.
        assert!((b.surface_speed_rad_s - s.surface_speed_rad_s).abs() < 6.0 * 0.5 * 0.105);
        assert!((b.hook_load_n - s.hook_load_n).abs() < 6.0 * 2e3);
        assert!(
            (b.surface_torque_nm - s.surface_torque_nm).abs()
                <= 6.0 * 0.01 * s.surface_torque_nm.abs() + 1e-6
        );
        assert!((b.bit_depth_m - s.bit_depth_m).abs() < 1e-9);
        // Surface WOB = off-bottom reference − (noisy) hook load: 140 kN ± noise at rest.
        assert!((b.wob_n - (s.surface_wob_n + s.hook_load_n - b.hook_load_n)).abs() < 1e-3);
    }
}

/// The paper's case with the PDC-like depth-of-cut bit (examples/pdc.toml) in the twin, against
/// the truth simulator with its own depth-of-cut law (`Rgd::pdc_default`, the same parameters)
/// on the same configuration, conventional BHA, from rest to 120 rpm, 60 s. The two laws are
/// separate implementations of Richard–Germay–Detournay (the twin's: set-valued on the FE bit
/// rows, a 256-bin angle-indexed profile; the truth's: set-valued on the characteristics, a
/// 4096-bin profile), and the axial tops differ: the twin's top follows its hole (a driller
/// feeding at the bit's ROP), the truth's block moves at the law's steady ROP at 140 kN and
/// 120 rpm (a constant feed; during stick it keeps going, so the truth's WOB rises while the
/// twin's holds). Printed as the table of docs/bit-law.md; the bands asserted are the issue's
/// must-show, not fitted to the run:
/// * the twin's mean bit torque over 30–60 s within 4–8 kN·m (realistic PDC magnitude);
/// * the truth's within the same band (both laws at the same parameters);
/// * mean bit speed over the last three periods within 2 % of the surface speed in both (no
///   drift of the bit's angle).
#[test]
fn pdc_law_limit_cycle_against_the_truth() {
    use drilltwin::shared::config::BitLawKind;
    use drilltwin_truth::{AxialTop, BitLaw, Rgd};
    let mut cfg = paper_conventional();
    cfg.bit_rock.law = BitLawKind::DepthOfCut;
    cfg.operation.wob_amplitude_kn = 0.0;
    let radius = cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
    let rgd = Rgd::pdc_default(radius);
    let omega = cfg.operation.surface_rpm * std::f64::consts::PI / 30.0;
    // The law's steady ROP at W0: W = n·a·ζ·ε·d_n + a·σ·ℓ, ROP = n·d_n·Ω/2π.
    let d_n = (cfg.operation.wob_kn * 1e3 - rgd.contact_force_max()) / rgd.cutting_stiffness();
    let rop = f64::from(rgd.blades) * d_n * omega / (2.0 * std::f64::consts::PI);

    let twin_run = std::thread::Builder::new()
        .stack_size(TWIN_STACK_BYTES)
        .spawn({
            let cfg = cfg.clone();
            move || run_bha(&cfg, Bha::Conventional, &indicatif::ProgressBar::hidden()).unwrap()
        })
        .unwrap()
        .join()
        .unwrap();
    let twin = twin_run.summary.clone();

    let mut o = Options::from_config(&cfg);
    o.bit_law = BitLaw::Rgd(rgd);
    o.axial_top = AxialTop::Block;
    let mut sim = Simulator::new(&cfg, &o).unwrap();
    sim.set_block_velocity(rop);
    let mut rows = Vec::new();
    let mut hole = (f64::NAN, f64::NAN);
    sim.run(cfg.sim.duration_s, 100.0, |s| {
        if (s.t_s - 30.0).abs() < 0.005 {
            hole.0 = s.hole_depth_m;
        }
        hole.1 = s.hole_depth_m;
        rows.push(row(s));
    })
    .unwrap();
    let truth = summarize(&rows, 0.0);

    let late = |rows: &[Row], f: fn(&Row) -> f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r.t_s >= 30.0).map(f).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    // The mean bit speed over the last three whole periods of the oscillation (a window of a
    // fractional number of periods biases it by up to a few rpm).
    let periods = |rows: &[Row], s: &BhaSummary| {
        let from = rows.last().map_or(0.0, |r| r.t_s) - 3.0 * s.stick_slip_period_s.unwrap_or(10.0);
        let v: Vec<f64> = rows
            .iter()
            .filter(|r| r.t_s >= from)
            .map(|r| r.bit_rpm)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let twin_torque = late(&twin_run.rows, |r| r.bit_torque_knm);
    let truth_torque = late(&rows, |r| r.bit_torque_knm);
    let twin_wob = late(&twin_run.rows, |r| r.bit_force_kn);
    let truth_wob = late(&rows, |r| r.bit_force_kn);
    let twin_rpm = periods(&twin_run.rows, &twin);
    let truth_rpm = periods(&rows, &truth);
    let p = |s: &BhaSummary| s.stick_slip_period_s.unwrap_or(f64::NAN);
    let f = |s: &BhaSummary| s.first_stick_time_s.unwrap_or(f64::NAN);
    println!(
        "| paper case, conventional, PDC depth-of-cut bit, 60 s | twin (FE, 128 el.) | truth (MOC) |"
    );
    println!("|---|---|---|");
    println!(
        "| stick–slip period, s | {:.2} | {:.2} |",
        p(&twin),
        p(&truth)
    );
    println!("| first stick, s | {:.2} | {:.2} |", f(&twin), f(&truth));
    println!(
        "| bit rpm min – max | {:.1} – {:.1} | {:.1} – {:.1} |",
        twin.bit_rpm_min, twin.bit_rpm_max, truth.bit_rpm_min, truth.bit_rpm_max
    );
    println!("| bit rpm mean, last 3 periods | {twin_rpm:.1} | {truth_rpm:.1} |");
    println!(
        "| stick fraction | {:.3} | {:.3} |",
        twin.stick_time_fraction, truth.stick_time_fraction
    );
    println!(
        "| bit torque mean 30–60 s, min – max, kN·m | {twin_torque:.2}; {:.2} – {:.2} | {truth_torque:.2}; {:.2} – {:.2} |",
        twin.bit_torque_min_knm,
        twin.bit_torque_max_knm,
        truth.bit_torque_min_knm,
        truth.bit_torque_max_knm
    );
    println!(
        "| WOB at the bit mean 30–60 s, min – max, kN | {twin_wob:.1}; {:.1} – {:.1} | {truth_wob:.1}; {:.1} – {:.1} |",
        twin.wob_min_kn, twin.wob_max_kn, truth.wob_min_kn, truth.wob_max_kn
    );
    println!(
        "| surface torque min – max, kN·m | {:.2} – {:.2} | {:.2} – {:.2} |",
        twin.surface_torque_min_knm,
        twin.surface_torque_max_knm,
        truth.surface_torque_min_knm,
        truth.surface_torque_max_knm
    );
    println!(
        "| truth ROP 30–60 s, m/h (block at {:.1}) | — | {:.1} |",
        rop * 3600.0,
        (hole.1 - hole.0) / 30.0 * 3600.0
    );
    assert!(
        (4.0..=8.0).contains(&twin_torque),
        "twin bit torque {twin_torque}"
    );
    assert!(
        (4.0..=8.0).contains(&truth_torque),
        "truth bit torque {truth_torque}"
    );
    let surface = cfg.operation.surface_rpm;
    assert!(
        (twin_rpm - surface).abs() <= 0.02 * surface,
        "twin mean rpm {twin_rpm}"
    );
    assert!(
        (truth_rpm - surface).abs() <= 0.02 * surface,
        "truth mean rpm {truth_rpm}"
    );
}

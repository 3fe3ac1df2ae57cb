//! The default time step (1 ms) against a 10× finer one (0.1 ms) on the embedded paper case:
//! both BHAs, 60 s from rest, 128 elements, the direct solver. The default dt is only valid if
//! it gives the same answers (issue 5: "showing with the same fidelity tests that the answers do
//! not change").
//!
//! Compared sample by sample at the 200 Hz output: bit speed, stick state, bit force, surface
//! torque, hook load, and the bit torque averaged over 0.1 s (the tool's 10 Hz pulses and the
//! stick instants are resolved to one step, so the raw bit torque differs by up to one step
//! around them); and the paper metrics of `simulate` (stick fraction, severity, period, bit
//! force range). The bounds are fractions of the quantity's scale chosen from what the soft
//! sensor must resolve (bit speed to 1 % of the surface speed — a fifth of the estimation goal
//! of issue 6), not from the measured differences, which `--nocapture` prints.
use crate::common;

use drilltwin::host::config_file::Bha;
use drilltwin::host::output::Row;
use drilltwin::host::simulate::run_bha;
use drilltwin::host::study::analysis::BhaSummary;
use drilltwin::kernel::Config;
use drilltwin::shared::wire::Health;
use indicatif::ProgressBar;

fn run(bha: Bha, dt: f64) -> (Vec<Row>, BhaSummary) {
    let mut cfg = Config::paper(bha == Bha::Composite);
    cfg.sim.dt_s = dt;
    cfg.sim.duration_s = 60.0;
    cfg.sim.output_hz = 200.0;
    let r = run_bha(&cfg, bha, &ProgressBar::hidden()).expect("paper case runs");
    (r.rows, r.summary)
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v * v;
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}

fn means(x: &[f64], m: usize) -> Vec<f64> {
    x.chunks_exact(m)
        .map(|c| c.iter().sum::<f64>() / m as f64)
        .collect()
}

fn compare(bha: Bha) {
    let (fine, sf) = run(bha, 1e-4);
    let (coarse, sc) = run(bha, 1e-3);
    assert_eq!(fine.len(), coarse.len(), "same output grid");
    let pairs = || fine.iter().zip(coarse.iter());
    for (a, b) in pairs() {
        assert!((a.t_s - b.t_s).abs() < 1e-9, "{} vs {}", a.t_s, b.t_s);
    }
    let surface_rpm = sf.surface_rpm_mean;
    let d_rpm = rms(pairs().map(|(a, b)| a.bit_rpm - b.bit_rpm));
    let max_rpm = pairs()
        .map(|(a, b)| (a.bit_rpm - b.bit_rpm).abs())
        .fold(0.0, f64::max);
    let stuck_disagree = pairs()
        .filter(|(a, b)| a.stuck_flag != b.stuck_flag)
        .count() as f64
        / fine.len() as f64;
    let d_wob = rms(pairs().map(|(a, b)| a.bit_force_kn - b.bit_force_kn));
    let d_tsurf = rms(pairs().map(|(a, b)| a.surface_torque_knm - b.surface_torque_knm));
    let tsurf_scale = rms(fine.iter().map(|a| a.surface_torque_knm));
    let d_hook = rms(pairs().map(|(a, b)| a.hookload_kn - b.hookload_kn));
    let tb_f = means(
        &fine.iter().map(|a| a.bit_torque_knm).collect::<Vec<_>>(),
        20,
    );
    let tb_c = means(
        &coarse.iter().map(|a| a.bit_torque_knm).collect::<Vec<_>>(),
        20,
    );
    let d_tbit = rms(tb_f.iter().zip(&tb_c).map(|(a, b)| a - b));
    let tbit_scale = rms(tb_f.iter().copied());
    println!(
        "{bha:?}: bit rpm RMS diff {d_rpm:.4} rpm (max {max_rpm:.3}), stuck disagreement {:.3} %, \
         WOB RMS diff {d_wob:.3} kN, surface torque RMS diff {d_tsurf:.4} kN·m (scale {tsurf_scale:.3}), \
         hook load RMS diff {d_hook:.4} kN, 0.1-s bit torque RMS diff {d_tbit:.4} kN·m (scale {tbit_scale:.3})",
        100.0 * stuck_disagree
    );
    println!(
        "{bha:?}: stick fraction {:.4} / {:.4}, severity {:.4} / {:.4}, period {:?} / {:?} s, \
         bit force {:.2}–{:.2} / {:.2}–{:.2} kN",
        sf.stick_time_fraction,
        sc.stick_time_fraction,
        sf.stick_slip_severity,
        sc.stick_slip_severity,
        sf.stick_slip_period_s,
        sc.stick_slip_period_s,
        sf.wob_min_kn,
        sf.wob_max_kn,
        sc.wob_min_kn,
        sc.wob_max_kn
    );
    assert!(d_rpm <= 0.01 * surface_rpm, "bit rpm RMS diff {d_rpm}");
    assert!(max_rpm <= 0.05 * surface_rpm, "bit rpm max diff {max_rpm}");
    assert!(
        stuck_disagree <= 0.01,
        "stick state differs on {stuck_disagree}"
    );
    assert!(d_wob <= 0.02 * sf.wob_mean_kn, "WOB RMS diff {d_wob}");
    assert!(
        d_tsurf <= 0.02 * tsurf_scale,
        "surface torque RMS diff {d_tsurf}"
    );
    assert!(d_hook <= 1e-4 * 1422.0, "hook load RMS diff {d_hook}");
    assert!(d_tbit <= 0.05 * tbit_scale, "bit torque RMS diff {d_tbit}");
    assert!((sf.stick_time_fraction - sc.stick_time_fraction).abs() <= 0.01);
    assert!(
        (sf.stick_slip_severity - sc.stick_slip_severity).abs() <= 0.02 * sf.stick_slip_severity
    );
    let (pf, pc) = (
        sf.stick_slip_period_s.expect("stick-slip at 0.1 ms"),
        sc.stick_slip_period_s.expect("stick-slip at 1 ms"),
    );
    assert!((pf - pc).abs() <= 0.01 * pf, "period {pf} vs {pc}");
    for (f, c) in [
        (sf.wob_min_kn, sc.wob_min_kn),
        (sf.wob_max_kn, sc.wob_max_kn),
    ] {
        assert!((f - c).abs() <= 0.01 * f, "bit force extreme {f} vs {c}");
    }
    // Both are solved exactly: no step of either run is flagged unconverged.
    for r in fine.iter().chain(&coarse) {
        assert_eq!(
            r.health_bits & Health::NOT_CONVERGED,
            0,
            "unconverged at t = {}",
            r.t_s
        );
    }
}

#[test]
fn one_ms_matches_a_tenth_of_a_ms_conventional() {
    common::big_stack(|| compare(Bha::Conventional));
}

#[test]
fn one_ms_matches_a_tenth_of_a_ms_composite() {
    common::big_stack(|| compare(Bha::Composite));
}

//! The online estimator (kernel `observer`, docs/estimation.md): open loop is bit-identical when
//! it is off or has no channels, it stays bounded on noisy, biased and missing channels, and a
//! reduced `drilltwin evaluate` shows it beats the open-loop twin.

use crate::common;

use common::{OMEGA, big_stack, twin};
use drilltwin::host::study::evaluate::{EvalOptions, evaluate, overall};
use drilltwin::kernel::{Config, Estimate, Health, SurfaceInput};
use drilltwin::shared::{Channels, EstimatorFlags};

fn small(enabled: bool) -> Config {
    let mut c = Config::paper(false);
    c.sim.elements = 32;
    c.sim.dt_s = 1e-3;
    c.estimator.enabled = enabled;
    c
}

/// The estimator's own fields (docs/estimation.md), which the physics comparison leaves out.
const ESTIMATOR_FIELDS: [&str; 7] = [
    "torque_innovation_nm",
    "torque_innovation_rms_nm",
    "hook_load_innovation_n",
    "speed_correction_rad_s",
    "friction_scale",
    "wob_offset_n",
    "estimator",
];

/// The physics fields of an estimate as bits: every field of `Estimate::FIELD_NAMES` but the
/// estimator's own, and the health without the torque/hook-load channel-held bits.
fn physics(e: &Estimate) -> Vec<u64> {
    Estimate::FIELD_NAMES
        .iter()
        .zip(e.fields())
        .filter(|(name, _)| !ESTIMATOR_FIELDS.contains(name))
        .map(|(name, v)| match *name {
            // HELD_TORQUE / HELD_HOOK_LOAD report which channels came in, not the physics.
            "health" => u64::from(e.health.0 & !(Health::HELD_TORQUE | Health::HELD_HOOK_LOAD)),
            _ => v.to_bits(),
        })
        .collect()
}

/// Off, or on without a torque and hook-load channel: the twin is the open-loop twin, bit for
/// bit. Off with the channels present: still the open-loop twin.
#[test]
fn open_loop_is_bit_identical() {
    big_stack(|| {
        let mut off = twin::<32>(&small(false));
        let mut on_no_channels = twin::<32>(&small(true));
        let mut off_with_channels = twin::<32>(&small(false));
        for k in 1..=40_000u64 {
            let t = k as f64 * 1e-3;
            let u = SurfaceInput::new(t, OMEGA, 140e3, false);
            let mut v = u;
            v.surface_torque_nm = 9e3 + 1e3 * (0.3 * t).sin();
            v.hook_load_n = 1.4e6;
            v.valid = Channels(Channels::MEASURED);
            let a = off.step(&u);
            let b = on_no_channels.step(&u);
            let c = off_with_channels.step(&v);
            assert_eq!(physics(&a), physics(&b), "step {k}");
            assert_eq!(physics(&a), physics(&c), "step {k}");
            assert_eq!(b.speed_correction_rad_s, 0.0);
            assert_eq!(b.friction_scale, 1.0);
            assert_eq!(b.wob_offset_n, 0.0);
            assert!(b.estimator & EstimatorFlags::TORQUE_UNUSED != 0);
            assert_eq!(a.estimator, 0);
        }
    });
}

/// Noisy, biased, implausible and missing channels: the correction stays within its bounds,
/// the state stays finite (no recovery), an invalid torque channel is not used, and a torque
/// biased by +50 % moves the friction scale up, within its bounds.
#[test]
fn bounded_on_bad_channels() {
    big_stack(|| {
        let cfg = small(true);
        let x = cfg.estimator.clone();
        let max_delta = x.max_speed_correction_rpm * std::f64::consts::PI / 30.0;
        let mut tw = twin::<32>(&cfg);
        // The plant the biased sensor measures: an open-loop twin of the same string.
        let mut plant = twin::<32>(&small(false));
        let mut last = *tw.estimate();
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for k in 1..=120_000u64 {
            let t = k as f64 * 1e-3;
            let mut u = SurfaceInput::new(t, OMEGA, 140e3, false);
            let truth = plant.step(&u);
            // measured = the plant's torque × 1.5 (a biased sensor) + 10 % noise. Not the
            // estimating twin's own torque × 1.5, as this test once had: that closes a
            // positive feedback e = 0.5 T̂ that no rig has (it rings the mean-free injection).
            u.surface_torque_nm = truth.surface_torque_nm * 1.5 + 2e3 * rnd();
            u.hook_load_n = truth.hook_load_n + 5e3 * rnd();
            u.valid = Channels(Channels::MEASURED);
            let phase = (k / 5000) % 4;
            match phase {
                1 => u.valid = Channels(Channels::MEASURED & !Channels::TORQUE),
                2 if k % 3 == 0 => u.surface_torque_nm = f64::NAN,
                3 if k % 100 == 0 => u.hook_load_n = 1e12,
                _ => {}
            }
            let e = tw.step(&u);
            assert!(!e.health.has(Health::STATE_RECOVERED), "step {k}");
            assert!(e.bit_speed_rad_s.is_finite() && e.surface_torque_nm.is_finite());
            assert!(e.speed_correction_rad_s.abs() <= max_delta + 1e-12);
            assert!(
                (x.friction_scale_min..=x.friction_scale_max).contains(&e.friction_scale),
                "{}",
                e.friction_scale
            );
            assert!(e.wob_offset_n.abs() <= x.max_wob_offset_kn * 1e3 + 1e-9);
            if phase == 1 {
                assert!(e.estimator & EstimatorFlags::TORQUE_UNUSED != 0);
                assert_eq!(e.torque_innovation_nm, 0.0);
            }
            last = e;
        }
        // The +50 % torque bias moved the friction scale up (the direction that explains it).
        assert!(last.friction_scale > 1.0, "{}", last.friction_scale);
    });
}

/// A reduced `drilltwin evaluate` (2 cases, one with the tool, 60 s, 100 Hz input): the
/// estimator's bit-speed error is at most half the open loop's in every case, and below 5 % of
/// the surface speed overall. Margin: the full evaluation (docs/estimation.md) gives an overall
/// ratio ≈ 6–9× and a worst-case ratio ≥ 2.5× at 100 Hz, so 2× per case holds with room, and
/// it fails if the observer is disabled or its sign is wrong (ratio ≤ 1).
#[test]
fn estimator_beats_open_loop_in_a_reduced_evaluation() {
    let o = EvalOptions {
        cases: 2,
        mismatch: false,
        seed: 1,
        duration_s: 60.0,
        converge_s: 30.0,
        elements: 64,
        dt_s: 1e-3,
        rates_hz: vec![100.0],
        threads: 2,
        dump: None,
        family: false,
    };
    let r = evaluate(&Config::default(), &o).expect("evaluation runs");
    assert_eq!(r.len(), 2);
    for c in &r {
        assert!(
            2.0 * c.estimator.bit_rpm_rms_pct <= c.open_loop.bit_rpm_rms_pct,
            "case {}: estimator {:.2} % vs open loop {:.2} %",
            c.case.index,
            c.estimator.bit_rpm_rms_pct,
            c.open_loop.bit_rpm_rms_pct
        );
    }
    let refs: Vec<_> = r.iter().collect();
    let (e, l) = overall(&refs);
    assert!(e.bit_rpm_rms_pct <= 5.0, "{e:?}");
    assert!(e.wob_rms_kn < l.wob_rms_kn, "{e:?} vs {l:?}");
}

/// The severity window fills for `sim.severity_window_s` after the start: until then every
/// estimate carries `Health::SEVERITY_WINDOW_FILLING` (its severity covers a shorter span, and
/// the spin-up from rest reads as a large one), afterwards none does.
#[test]
fn severity_window_filling_is_flagged_until_full() {
    big_stack(|| {
        let cfg = small(false);
        let window_steps = (cfg.sim.severity_window_s / cfg.sim.dt_s).round() as u64;
        let mut t = twin::<32>(&cfg);
        assert!(t.estimate().health.has(Health::SEVERITY_WINDOW_FILLING));
        let (mut last_filling, mut first_full) = (0u64, None);
        for k in 1..=window_steps + 2_000 {
            let e = t.step(&SurfaceInput::new(k as f64 * 1e-3, OMEGA, 140e3, false));
            if e.health.has(Health::SEVERITY_WINDOW_FILLING) {
                last_filling = k;
                assert!(first_full.is_none(), "filling again at step {k}");
            } else {
                first_full.get_or_insert(k);
            }
        }
        let full = first_full.expect("the severity window never filled");
        assert_eq!(full, last_filling + 1);
        // full within 1 % of the window (the ring's decimation rounds the slot spacing)
        let off = (full as f64 - window_steps as f64).abs() / window_steps as f64;
        assert!(
            off < 0.01,
            "full at step {full} for a {window_steps}-step window"
        );
    });
}

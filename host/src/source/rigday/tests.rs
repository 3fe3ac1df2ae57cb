//! The rig-day stream as scripted: states, connections, depths, steps, noise, determinism.

use std::sync::OnceLock;

use drilltwin_shared::units::{L_MIN, n_to_kn, nm_to_knm, rad_s_to_rpm};
use drilltwin_shared::wire::{OperatingState, Pumps};
use drilltwin_shared::{Config, SurfaceSample};

use super::*;

const RATE_HZ: f64 = 10.0;

fn day() -> &'static [(SurfaceSample, RigTruth)] {
    static DAY: OnceLock<Vec<(SurfaceSample, RigTruth)>> = OnceLock::new();
    DAY.get_or_init(|| {
        let cfg = Config::paper(false);
        RigDayStream::new(&cfg, &RigDayScenario::default(), RATE_HZ, None, 7)
            .unwrap()
            .map(Result::unwrap)
            .collect()
    })
}

/// Runs of equal state: (state, first index, last index).
fn runs(d: &[(SurfaceSample, RigTruth)]) -> Vec<(OperatingState, usize, usize)> {
    let mut out: Vec<(OperatingState, usize, usize)> = Vec::new();
    for (i, (_, t)) in d.iter().enumerate() {
        match out.last_mut() {
            Some(r) if r.0 == t.state => r.2 = i,
            _ => out.push((t.state, i, i)),
        }
    }
    out
}

fn std_dev(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn connections_add_a_stand_and_keep_the_bit_where_it_was() {
    let d = day();
    let sc = RigDayScenario::default();
    let slips: Vec<_> = runs(d)
        .into_iter()
        .filter(|r| r.0 == OperatingState::InSlips)
        .collect();
    // Two connections between the three stands, one stand laid down and one picked up on the
    // trip, the connection that ends the day.
    // The label starts once the slips carry the string (2.7 s into the slips operation, whose
    // start changes the tally): compare with the tally 5 s before.
    let early = (5.0 * RATE_HZ) as usize;
    let changes: Vec<f64> = slips
        .iter()
        .map(|&(_, a, b)| d[b].1.string_length_m - d[a - early].1.string_length_m)
        .collect();
    let st = sc.stand_m;
    assert_eq!(changes, vec![st, st, -st, st, st], "tally changes");
    for &(_, a, b) in &slips {
        let (before, first, last, after) = (&d[a - 1], &d[a], &d[b], &d[b + 1]);
        // The bit does not move in the slips; the tally and the block change by the stand.
        assert!(
            (after.0.bit_depth_m - before.0.bit_depth_m).abs() < 0.05,
            "bit depth across the slips at t = {}: {} → {}",
            first.1.t_s,
            before.0.bit_depth_m,
            after.0.bit_depth_m
        );
        let dl = last.1.string_length_m - d[a - early].1.string_length_m;
        let dh = after.1.block_height_m - before.1.block_height_m;
        assert!(
            (dh - dl).abs() < 1e-6,
            "block moved {dh} m for a tally change of {dl} m"
        );
        // The kinematic script, not the truth simulator, in the slips; the hook carries the
        // block only in the middle of it.
        assert!(
            d[a..=b]
                .iter()
                .all(|x| !x.1.simulated && x.1.pumps == Pumps::Off)
        );
        let mid = &d[(a + b) / 2].0;
        assert!((n_to_kn(mid.hook_load_n) - sc.block_weight_kn).abs() < 10.0);
    }
    assert!(d.iter().all(|x| x.1.simulated || x.1.pumps == Pumps::Off));
    assert!(
        d.iter()
            .filter(|x| x.1.state == OperatingState::InSlips)
            .all(|x| !x.1.simulated)
    );
}

fn hole_depth_advances_a_stand_per_stand_and_only_while_drilling() {
    let d = day();
    let sc = RigDayScenario::default();
    // The end of each drilled stand: the last drilling sample before each pick-up.
    let ends: Vec<usize> = runs(d)
        .windows(2)
        .filter(|w| w[0].0 == OperatingState::Drilling && w[1].2 - w[1].1 > 100)
        .map(|w| w[0].2)
        .collect();
    assert_eq!(
        ends.len(),
        4,
        "three stands and the tag after the trip: {ends:?}"
    );
    let start_rig_hole = d[0].0.hole_depth_m;
    let mut prev = start_rig_hole;
    let mut prev_true = d[0].1.hole_depth_m;
    for (k, &i) in ends[..3].iter().enumerate() {
        let (s, t) = &d[i];
        // The rig's hole depth: the tally less the block at the floor end.
        let expect = t.string_length_m - sc.block_low_m;
        assert!(
            (s.hole_depth_m - expect).abs() < 0.1,
            "stand {k}: hole depth {} expected {expect}",
            s.hole_depth_m
        );
        let adv = s.hole_depth_m - prev;
        let adv_true = t.hole_depth_m - prev_true;
        // Stand 1 starts `start_off_bottom_m` above bottom, the others after the pick-up.
        if k > 0 {
            assert!(
                (adv - sc.stand_m).abs() < 0.1,
                "stand {k}: rig hole +{adv} m"
            );
            assert!(
                (adv_true - sc.stand_m).abs() < 0.1,
                "stand {k}: true hole +{adv_true} m"
            );
        }
        prev = s.hole_depth_m;
        prev_true = t.hole_depth_m;
    }
    // Outside drilling samples the hole does not deepen (rig or truth), and it never shallows.
    let mut outside = (0.0, 0.0);
    for w in d.windows(2) {
        let (dr, dt) = (
            w[1].0.hole_depth_m - w[0].0.hole_depth_m,
            w[1].1.hole_depth_m - w[0].1.hole_depth_m,
        );
        assert!(dr >= 0.0 && dt >= 0.0);
        if w[1].1.state != OperatingState::Drilling {
            outside.0 += dr;
            outside.1 += dt;
        }
    }
    // The rig's block-derived depth does not see the string's dynamic compression while the
    // string is lowered to tag (2–5 cm at 0.05 m/s): its hole depth may creep ahead of the
    // truth's contact by that much at the first tag of the day.
    assert!(
        outside.0 < 0.1 && outside.1 < 0.01,
        "hole deepened off bottom by {outside:?} m"
    );
    // The rig's depths are block-derived: on bottom they read deeper than the true bit by the
    // string's compression (≈ 1.2 m at 180 kN); hanging still they agree.
    // At the floor end of stand 3 (the lowest block before the pick-up), still compressed.
    let lowest = (ends[1]..ends[2])
        .min_by(|&i, &j| d[i].1.block_height_m.total_cmp(&d[j].1.block_height_m))
        .unwrap();
    let (s, t) = &d[lowest];
    let over = s.bit_depth_m - t.bit_depth_m;
    assert!(
        (0.8..1.6).contains(&over),
        "rig over true bit depth on bottom: {over} m"
    );
    let (s, t) = (&d[0].0, &d[0].1);
    assert!((s.bit_depth_m - t.bit_depth_m).abs() < 0.03);
}

fn states_follow_the_script() {
    let d = day();
    let sc = RigDayScenario::default();
    let r = runs(d);
    // Runs in order (the label's dwell makes every run ≥ 1 s), merging repeats, without the
    // swings of the quill after a stop: with the set-point at 0 the string unwinds through the
    // soft-torque drive and the quill swings forward past 5 rpm for seconds — rotating by the
    // definition (the surface turns), but no operation of the script; counted apart.
    let mut seq: Vec<OperatingState> = Vec::new();
    let mut swings = 0;
    for &(s, a, b) in &r {
        assert!(
            (b - a + 1) as f64 >= RATE_HZ || b + 1 == d.len(),
            "{s:?} for {} samples at t = {}",
            b - a + 1,
            d[a].1.t_s
        );
        if s == OperatingState::RotatingOffBottom
            && d[a..=b].iter().all(|x| x.0.speed_setpoint_rad_s == 0.0)
        {
            swings += 1;
            continue;
        }
        if seq.last() != Some(&s) {
            seq.push(s);
        }
    }
    // Each of the 5 stops (after 3 stands, after the tag that ends the trip, … ) swings once or
    // twice.
    assert!((4..=10).contains(&swings), "{swings} unwinding swings");
    use OperatingState::*;
    let stand = [
        OffBottomStill,
        RotatingOffBottom,
        Drilling,
        RotatingOffBottom,
        OffBottomStill,
    ];
    let mut expect: Vec<OperatingState> = Vec::new();
    for k in 0..3 {
        expect.extend(stand);
        if k < 2 {
            expect.push(InSlips);
        }
    }
    // The trip: a stand's move is tripping only at ≥ 0.25 m/s (its 0.1 m/s² ramps are still).
    expect.extend([
        TrippingOut,
        OffBottomStill,
        InSlips,
        OffBottomStill,
        TrippingOut,
        OffBottomStill,
        TrippingIn,
        OffBottomStill,
        InSlips,
        OffBottomStill,
        TrippingIn,
        OffBottomStill,
    ]);
    // After the trip: circulate, tag, pick up, the day's last connection, hanging.
    expect.extend([
        RotatingOffBottom,
        Drilling,
        RotatingOffBottom,
        OffBottomStill,
        InSlips,
        OffBottomStill,
    ]);
    assert_eq!(seq, expect);
    let last_trip_in = r.iter().rposition(|x| x.0 == TrippingIn).unwrap();
    assert!(
        r[last_trip_in..].iter().any(|x| x.0 == Drilling),
        "the tag after the trip touches bottom"
    );
    // Every state of the code table appears but unknown (the truth always knows) and sliding
    // (the day never stops rotating on bottom).
    for s in OperatingState::ALL {
        let want = !matches!(s, Unknown | Sliding);
        assert_eq!(d.iter().any(|x| x.1.state == s), want, "{s:?}");
    }
    // Pumps off ⇔ flow below the threshold; the pump-off while rotating off bottom.
    for (s, t) in d {
        let q = s.flow_in_m3_s / L_MIN;
        if q < 0.9 * truth_label::PUMPS_ON_L_MIN {
            assert!(t.pumps == Pumps::Off, "t = {}: flow {q} L/min", t.t_s);
        } else if q > 1.1 * truth_label::PUMPS_ON_L_MIN {
            assert!(t.pumps == Pumps::On, "t = {}: flow {q} L/min", t.t_s);
        }
    }
    let pump_off_rotating = d
        .iter()
        .filter(|x| x.1.state == RotatingOffBottom && x.1.pumps == Pumps::Off)
        .count() as f64
        / RATE_HZ;
    assert!(pump_off_rotating >= sc.pump_off_s, "{pump_off_rotating} s");
    // Tripping: no rotation, pumps off, the bit moves a stand per trip run, up to the block's
    // travel while accelerating and decelerating below the trip speed (2 × v²/2a, still).
    let ramps = truth_label::TRIP_SPEED_M_S.powi(2) / super::scenario::BLOCK_ACCEL_M_S2;
    for &(s, a, b) in r.iter().filter(|x| matches!(x.0, TrippingIn | TrippingOut)) {
        assert!(
            d[a..=b]
                .iter()
                .all(|x| x.1.pumps == Pumps::Off && x.0.speed_setpoint_rad_s == 0.0)
        );
        let moved = d[b].1.bit_depth_m - d[a].1.bit_depth_m;
        let sign = if s == TrippingIn { 1.0 } else { -1.0 };
        assert!(
            (sign * moved - sc.stand_m).abs() < 0.5 + ramps,
            "{s:?} moved the bit {moved} m"
        );
    }
}

fn wob_and_rpm_steps_while_drilling() {
    let d = day();
    let sc = RigDayScenario::default();
    let drilling: Vec<&(SurfaceSample, RigTruth)> = d
        .iter()
        .filter(|x| x.1.state == OperatingState::Drilling)
        .collect();
    // Mean true WOB at the bit over 200 s windows: the scenario's WOB before the step, the
    // stepped WOB after; the set-point 120 then 150 rpm.
    let mean = |v: &[&(SurfaceSample, RigTruth)], f: fn(&(SurfaceSample, RigTruth)) -> f64| {
        v.iter().map(|x| f(x)).sum::<f64>() / v.len() as f64
    };
    let w = (200.0 * RATE_HZ) as usize;
    let first = &drilling[w..2 * w];
    let wob = |x: &(SurfaceSample, RigTruth)| n_to_kn(x.1.wob_at_bit_n);
    let rig_wob = |x: &(SurfaceSample, RigTruth)| n_to_kn(x.0.wob_n);
    assert!(
        (mean(first, wob) - sc.wob_kn).abs() < 3.0,
        "{}",
        mean(first, wob)
    );
    assert!(
        (mean(first, rig_wob) - sc.wob_kn).abs() < 5.0,
        "{}",
        mean(first, rig_wob)
    );
    let last = &drilling[drilling.len() - 2 * w..drilling.len() - w];
    assert!(
        (mean(last, wob) - sc.wob_step_to_kn).abs() < 3.0,
        "{}",
        mean(last, wob)
    );
    assert!((mean(last, rig_wob) - sc.wob_step_to_kn).abs() < 5.0);
    let set = |x: &(SurfaceSample, RigTruth)| rad_s_to_rpm(x.0.speed_setpoint_rad_s);
    assert!((mean(first, set) - sc.rpm).abs() < 1e-9);
    assert!((mean(last, set) - sc.rpm_step_to).abs() < 1e-9);
    // Realistic torque from the truth's depth-of-cut law (issue 15: 4–8 kN·m at 140 kN; more
    // at 160–180 kN); the surface reads the bit's plus the pipe's drag.
    let bit_tq = mean(last, |x| nm_to_knm(x.1.bit_torque_nm));
    let surf_tq = mean(last, |x| nm_to_knm(x.0.surface_torque_nm));
    assert!(
        (8.0..15.0).contains(&bit_tq) && surf_tq > bit_tq,
        "{bit_tq} {surf_tq}"
    );
    // Hook load: the block plus the paper string's 1–1.6 MN hanging.
    let hang = n_to_kn(d[0].0.hook_load_n) - sc.block_weight_kn;
    assert!((1000.0..1600.0).contains(&hang), "{hang} kN");
}

fn noise_levels_as_stated() {
    let d = day();
    // The first 30 s: hanging still, pumps off, not rotating: the truth's channels are constant,
    // what varies is the sensors' noise.
    let still = &d[1..(29.0 * RATE_HZ) as usize];
    assert!(
        still
            .iter()
            .all(|x| x.1.state == OperatingState::OffBottomStill)
    );
    let check = |name: &str, got: f64, want: f64| {
        assert!(
            (got / want - 1.0).abs() < 0.15,
            "{name}: σ {got} expected {want}"
        );
    };
    check(
        "rpm",
        std_dev(still.iter().map(|x| rad_s_to_rpm(x.0.surface_speed_rad_s))),
        NOISE_RPM,
    );
    check(
        "hook load",
        std_dev(still.iter().map(|x| n_to_kn(x.0.hook_load_n))),
        NOISE_HOOK_KN,
    );
    check(
        "WOB",
        std_dev(still.iter().map(|x| n_to_kn(x.0.wob_n))),
        NOISE_HOOK_KN,
    );
    check(
        "block",
        std_dev(still.iter().map(|x| x.0.block_position_m)),
        NOISE_BLOCK_M,
    );
    check(
        "bit depth",
        std_dev(still.iter().map(|x| x.0.bit_depth_m)),
        NOISE_BLOCK_M,
    );
    check(
        "torque",
        std_dev(still.iter().map(|x| nm_to_knm(x.0.surface_torque_nm))),
        NOISE_TORQUE_KNM,
    );
    // Circulating steadily (drilling, long after the tag): relative flow and pressure noise.
    let drill: Vec<_> = d
        .iter()
        .filter(|x| x.1.state == OperatingState::Drilling)
        .skip(3000)
        .take(3000)
        .collect();
    let rel = |f: fn(&SurfaceSample) -> f64| {
        let m = drill.iter().map(|x| f(&x.0)).sum::<f64>() / drill.len() as f64;
        std_dev(drill.iter().map(|x| f(&x.0))) / m
    };
    check("flow", rel(|s| s.flow_in_m3_s), NOISE_FLOW_REL);
    check(
        "standpipe pressure",
        rel(|s| s.standpipe_pressure_pa),
        NOISE_SPP_REL,
    );
    // Hole depth and the set-point carry no noise.
    assert!(
        still
            .iter()
            .all(|x| x.0.hole_depth_m == still[0].0.hole_depth_m)
    );
}

/// One day at 10 Hz (≈ 20 s to generate in test-release), every check on it: nextest runs each
/// test in its own process, so one test shares the day.
#[test]
fn rig_day_as_scripted() {
    connections_add_a_stand_and_keep_the_bit_where_it_was();
    hole_depth_advances_a_stand_per_stand_and_only_while_drilling();
    states_follow_the_script();
    wob_and_rpm_steps_while_drilling();
    noise_levels_as_stated();
}

#[test]
fn deterministic_from_the_seed() {
    let cfg = Config::paper(false);
    let sc = RigDayScenario::default();
    let run = |seed| -> Vec<(SurfaceSample, RigTruth)> {
        RigDayStream::new(&cfg, &sc, 100.0, Some(120.0), seed)
            .unwrap()
            .map(Result::unwrap)
            .collect()
    };
    let (a, b, c) = (run(3), run(3), run(4));
    assert_eq!(a.len(), 12_001);
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    assert_ne!(format!("{a:?}"), format!("{c:?}"));
    // The same truth, other noise.
    assert!(a.iter().zip(&c).all(|(x, y)| x.1 == y.1));
}

#[test]
fn bad_rates_and_durations_are_refused() {
    let cfg = Config::paper(false);
    let sc = RigDayScenario::default();
    let e = RigDayStream::new(&cfg, &sc, 30.0, None, 1)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("--rate-hz 30"), "{e}");
    let e = RigDayStream::new(&cfg, &sc, 100.0, Some(-1.0), 1)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("--duration -1"), "{e}");
}

#[test]
fn the_csv_reads_back_every_rig_channel() {
    use crate::ingest::Channel;
    use crate::ingest::csv::{CsvOptions, CsvSurfaceReader};
    let cfg = Config::paper(false);
    let mut buf = Vec::new();
    let n = write_csv(
        &cfg,
        &RigDayScenario::default(),
        10.0,
        Some(5.0),
        1,
        &mut buf,
    )
    .unwrap();
    assert_eq!(n, 51);
    let r = CsvSurfaceReader::new(&buf[..], CsvOptions::default()).unwrap();
    let mut chans: Vec<Channel> = r.channels().iter().map(|c| c.0).collect();
    chans.sort_by_key(|c| c.index());
    let mut want: Vec<Channel> = Channel::ALL
        .into_iter()
        .filter(|c| *c != Channel::Rop)
        .collect();
    want.sort_by_key(|c| c.index());
    assert_eq!(chans, want);
    assert_eq!(r.ignored_columns().len(), RIG_TRUTH_COLUMNS.len());
    let back: Vec<SurfaceSample> = r.map(Result::unwrap).collect();
    let orig: Vec<_> = RigDayStream::new(&cfg, &RigDayScenario::default(), 10.0, Some(5.0), 1)
        .unwrap()
        .map(|x| x.unwrap().0)
        .collect();
    for (a, b) in back.iter().zip(&orig) {
        assert_eq!(a.valid, b.valid);
        for ch in Channel::ALL {
            if let (Some(x), Some(y)) = (ch.get(a), ch.get(b)) {
                assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{ch}: {x} vs {y}");
            }
        }
    }
}

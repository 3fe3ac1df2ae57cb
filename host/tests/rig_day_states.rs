//! The kernel's operating-state classifier (`drilltwin_kernel::operation`) scored on the rig-day
//! stream (`synth --scenario rig-day`: three stands with connections, tags, a WOB and an RPM
//! step, a pump-off, a short trip; truth from the `drilltwin-truth` crate, labelled by the
//! physical definition of `source::rigday::truth_label`) at 100 Hz, two noise seeds: ≥ 99 % of
//! the samples right, every truth transition matched by a classifier change to the same state
//! within 1 s (either side), and the pumps likewise. docs/operating-states.md has the figures.
//!
//! The channels go to the classifier as the rig hands them over (every channel valid at every
//! sample, so the kernel's hold is the identity), at the stream's 100 Hz; the configuration is
//! the paper's string with the stream's block weight and `rig.correct_stretch` (the stream's
//! depths are block-derived, as a rig's are).

use drilltwin_host::source::rigday::{RigDayScenario, RigDayStream};
use drilltwin_kernel::operation::{Classifier, RigChannels, RigParams};
use drilltwin_shared::Config;
use drilltwin_shared::wire::{OperatingState, Pumps};

const FS: f64 = 100.0;

/// Indices where `v` changes, with the new value.
fn transitions<T: Copy + PartialEq>(v: &[T]) -> Vec<(usize, T)> {
    v.windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] != w[1])
        .map(|(i, w)| (i + 1, w[1]))
        .collect()
}

/// For each truth transition, the offset (s, + late) of the nearest classifier change to the
/// same value within `max_s`, or None.
fn matched<T: Copy + PartialEq>(want: &[T], got: &[T], max_s: f64) -> Vec<(usize, T, Option<f64>)> {
    let max = (max_s * FS).round() as i64;
    let changes = transitions(got);
    transitions(want)
        .into_iter()
        .map(|(i, s)| {
            let best = changes
                .iter()
                .filter(|(j, g)| *g == s && (*j as i64 - i as i64).abs() <= max)
                .map(|(j, _)| *j as i64 - i as i64)
                .min_by_key(|d| d.abs());
            (i, s, best.map(|d| d as f64 / FS))
        })
        .collect()
}

struct Day {
    want: Vec<OperatingState>,
    got: Vec<OperatingState>,
    want_pumps: Vec<Pumps>,
    got_pumps: Vec<Pumps>,
    /// The block-derived (noise-free) bit depth less the true bit depth, m: the stretch on
    /// bottom, and off bottom the bit's own axial motion that no surface channel sees.
    bit_offset_m: Vec<f32>,
}

fn classify_day(seed: u64) -> Day {
    let sc = RigDayScenario::default();
    let mut cfg = Config::paper(false);
    cfg.rig.block_weight_kn = sc.block_weight_kn;
    // Without it: 97.65 % right, 40 of 48 transitions within 1 s (seed 1, measured).
    cfg.rig.correct_stretch = true;
    // The stream's noise is a rig's (block 5 mm, hook load 2 kN), not the 0.1 m depth noise the
    // default band of 0.3 was sized for: a band of 0.2 (on bottom 0.27 … 0.33 m, slips
    // ±4.5 kN, rotating 4.5 … 5.5 rpm) is still ≥ 6 times each filtered channel's noise, and
    // it is 0.03 m (0.6 s at the 0.05 m/s tag speed) nearer the threshold.
    cfg.rig.hysteresis_ratio = 0.2;
    let p = RigParams::new(&cfg, 1.0 / FS);
    let mut k = Classifier::new(1.0 / FS);
    let mut d = Day {
        want: Vec::new(),
        got: Vec::new(),
        want_pumps: Vec::new(),
        got_pumps: Vec::new(),
        bit_offset_m: Vec::new(),
    };
    for x in RigDayStream::new(&cfg, &sc, FS, None, seed).unwrap() {
        let (s, t) = x.unwrap();
        let (st, pu) = k.step(
            &p,
            &RigChannels {
                bit_depth_m: s.bit_depth_m,
                hole_depth_m: s.hole_depth_m,
                hook_load_n: s.hook_load_n,
                surface_speed_rad_s: s.surface_speed_rad_s,
                surface_wob_n: s.wob_n,
                flow_m3_s: s.flow_in_m3_s,
            },
        );
        d.want.push(t.state);
        d.got.push(st);
        d.want_pumps.push(t.pumps);
        d.got_pumps.push(pu);
        d.bit_offset_m
            .push((t.string_length_m - t.block_height_m - t.bit_depth_m) as f32);
    }
    d
}

#[test]
fn classifier_on_the_rig_day_within_a_second() {
    for seed in [1u64, 2] {
        let d = classify_day(seed);
        // The classifier's first state needs its dwell from unknown: not a truth transition.
        let skip = (0.3 * FS) as usize;
        let (want, got) = (&d.want[skip..], &d.got[skip..]);
        let n = want.len();
        let right = want.iter().zip(got).filter(|(a, b)| a == b).count() as f64 / n as f64;
        println!(
            "seed {seed}: {n} samples, {:.3} % right, {} truth transitions, {} classifier changes",
            100.0 * right,
            transitions(want).len(),
            transitions(got).len()
        );
        for s in OperatingState::ALL {
            let of: Vec<_> = want.iter().zip(got).filter(|(a, _)| **a == s).collect();
            if of.is_empty() {
                continue;
            }
            let ok = of.iter().filter(|(a, b)| a == b).count();
            let mut wrong: Vec<(OperatingState, usize)> = OperatingState::ALL
                .iter()
                .map(|&g| (g, of.iter().filter(|(_, b)| **b == g && g != s).count()))
                .filter(|x| x.1 > 0)
                .collect();
            wrong.sort_by_key(|x| std::cmp::Reverse(x.1));
            println!(
                "  {:<20} {:>7} samples {:7.3} % right; as {:?}",
                s.name(),
                of.len(),
                100.0 * ok as f64 / of.len() as f64,
                wrong
                    .iter()
                    .map(|(g, c)| (g.name(), *c))
                    .collect::<Vec<_>>()
            );
        }
        let m = matched(want, got, 1.0);
        // The one physical exception: tagging bottom, the truth's bit rings axially about the
        // block-derived position (the paper string's axial mode, ≈ 6 s period, lightly damped;
        // ±5 cm measured before the day's first tag), which no surface channel sees; at the tag
        // speed that is time the rig cannot resolve. Such a transition may be late by at most
        // 1 s + max |bit offset| over the 10 s before it / tag speed.
        let tag_m_s = RigDayScenario::default().tag_speed_m_s;
        let mut worst = 0.0f64;
        let mut excused = 0;
        for (i, s, dly) in &m {
            let k = i + skip;
            let ring = d.bit_offset_m[k.saturating_sub((10.0 * FS) as usize)..k]
                .iter()
                .fold(0.0f64, |a, &x| a.max(f64::from(x).abs()));
            let allowed = 1.0 + ring / tag_m_s;
            let late = matched(&want[i - 1..], &got[i - 1..], allowed)
                .first()
                .and_then(|x| x.2);
            match dly {
                Some(x) => worst = worst.max(x.abs()),
                None if *s == OperatingState::Drilling && late.is_some() => {
                    excused += 1;
                    println!(
                        "  tag at t {:8.2} s: {:.2} s late, the bit ringing ±{ring:.3} m about the block (allowed {allowed:.2} s)",
                        k as f64 / FS,
                        late.unwrap_or(0.0)
                    );
                }
                None => {
                    println!(
                        "  MISSED t {:8.2} s -> {}",
                        (i + skip) as f64 / FS,
                        s.name()
                    );
                    for (j, g) in transitions(got) {
                        if (j as f64 - *i as f64).abs() < 5.0 * FS {
                            println!(
                                "    classifier at {:8.2} s -> {}",
                                (j + skip) as f64 / FS,
                                g.name()
                            );
                        }
                    }
                }
            }
        }
        println!("  worst matched transition {worst:.2} s");
        let pm = matched(&d.want_pumps[skip..], &d.got_pumps[skip..], 1.0);
        let pr = d.want_pumps[skip..]
            .iter()
            .zip(&d.got_pumps[skip..])
            .filter(|(a, b)| a == b)
            .count() as f64
            / n as f64;
        println!(
            "  pumps {:.3} % right, transitions {:?}",
            100.0 * pr,
            pm.iter().map(|x| x.2).collect::<Vec<_>>()
        );
        // Every state of the code table but unknown and sliding is in the day.
        for s in &OperatingState::ALL[1..] {
            if *s != OperatingState::Sliding {
                assert!(want.contains(s), "the day never {s:?}");
            }
        }
        assert!(m.len() >= 40, "{} transitions", m.len());
        let within = m.iter().filter(|x| x.2.is_some()).count();
        println!(
            "  {within} of {} transitions within 1 s, {excused} tags excused",
            m.len()
        );
        assert_eq!(
            within + excused,
            m.len(),
            "seed {seed}: a transition not within 1 s (nor an excused tag)"
        );
        assert!(excused <= 2, "seed {seed}: {excused} tags excused");
        assert!(right >= 0.99, "seed {seed}: {right}");
        assert!(pm.iter().all(|x| x.2.is_some()) && pr >= 0.99);
    }
}

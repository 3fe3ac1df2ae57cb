//! The operating-state classifier (`drilltwin_kernel::operation`) on a scripted rig sequence
//! with channel noise (`support/rig_script.rs`: drilling → off bottom rotating → pumps off → in
//! slips → tripping out → in slips → tripping in → tag bottom → drilling; 1 kN RMS hook load and
//! WOB, 0.1 m RMS depths, 1 % flow): every transition recognised within 1 s of the truth, no
//! extra transition (no chatter), ≥ 99 % of the samples right — for the state and for the pumps.
//! Three noise seeds. Also each missing channel: what becomes unknown, and that nothing is
//! guessed.

mod support;

use drilltwin_kernel::operation::{Classifier, RigChannels, RigParams};
use drilltwin_shared::config::Config;
use drilltwin_shared::wire::{OperatingState, Pumps};
use support::rig_script::{self, BLOCK_N, Definition, FS, Sample};

fn params() -> RigParams {
    let mut c = Config::default();
    c.rig.block_weight_kn = BLOCK_N / 1e3;
    RigParams::new(&c, 1.0 / FS)
}

fn channels(s: &Sample) -> RigChannels {
    RigChannels {
        bit_depth_m: s.noisy.bit_depth_m,
        hole_depth_m: s.noisy.hole_depth_m,
        hook_load_n: s.noisy.hook_load_n,
        surface_speed_rad_s: s.noisy.speed_rad_s,
        surface_wob_n: s.noisy.wob_n,
        flow_m3_s: s.noisy.flow_m3_s,
    }
}

fn run(seq: &[Sample], spoil: impl Fn(&mut RigChannels)) -> (Vec<OperatingState>, Vec<Pumps>) {
    let p = params();
    let mut k = Classifier::new(1.0 / FS);
    let mut states = Vec::with_capacity(seq.len());
    let mut pumps = Vec::with_capacity(seq.len());
    for s in seq {
        let mut c = channels(s);
        spoil(&mut c);
        let (st, pu) = k.step(&p, &c);
        states.push(st);
        pumps.push(pu);
    }
    (states, pumps)
}

/// Every transition within 1 s, no chatter, ≥ 99 % right; the figures printed.
#[test]
fn scripted_sequence_is_classified_within_a_second() {
    let d = Definition::default();
    for seed in [1u64, 2, 3] {
        let seq = rig_script::sequence(&d, seed);
        // The script visits every state it claims to (the truth side of the test).
        let want: Vec<OperatingState> = seq.iter().map(|s| s.state).collect();
        let want_pumps: Vec<Pumps> = seq.iter().map(|s| s.pumps).collect();
        for s in [
            OperatingState::Drilling,
            OperatingState::RotatingOffBottom,
            OperatingState::OffBottomStill,
            OperatingState::InSlips,
            OperatingState::TrippingOut,
            OperatingState::TrippingIn,
        ] {
            assert!(want.contains(&s), "script never {s:?}");
        }
        let (got, got_pumps) = run(&seq, |_| {});
        // The first 0.2 s (the minimum dwell from unknown) is not a transition of the truth.
        let skip = (0.3 * FS) as usize;
        let (right, delays, changes) = rig_script::score(&want[skip..], &got[skip..], 1.0);
        let truth_changes = delays.len();
        println!(
            "seed {seed}: {} samples, state right {:.3} %, {} transitions, {} classifier changes",
            seq.len() - skip,
            100.0 * right,
            truth_changes,
            changes
        );
        for (i, s, dly) in &delays {
            println!(
                "  t {:7.2} s  -> {:<20} after {:?} s",
                (i + skip) as f64 / FS,
                s.name(),
                dly
            );
            assert!(
                dly.is_some(),
                "seed {seed}: {s:?} at sample {} not within 1 s",
                i + skip
            );
        }
        assert!(truth_changes >= 9, "{truth_changes}");
        assert_eq!(changes, truth_changes, "seed {seed}: chatter");
        assert!(right >= 0.99, "seed {seed}: {right}");
        let (right_p, delays_p, changes_p) =
            rig_script::score(&want_pumps[skip..], &got_pumps[skip..], 1.0);
        println!(
            "  pumps right {:.3} %, transitions {:?}",
            100.0 * right_p,
            delays_p.iter().map(|d| d.2).collect::<Vec<_>>()
        );
        assert!(delays_p.iter().all(|d| d.2.is_some()));
        assert_eq!(delays_p.len(), 2);
        assert_eq!(changes_p, 2);
        assert!(right_p >= 0.99);
    }
}

/// Missing channels: without the hook load, in slips is never claimed and standing still off
/// bottom is unknown; without depths, on bottom comes from the surface WOB and no off-bottom
/// state (still, rotating, tripping) is claimed; without flow the pumps are unknown. Whatever
/// it does claim is right.
#[test]
fn missing_channels_give_unknown_not_a_guess() {
    let d = Definition::default();
    let seq = rig_script::sequence(&d, 7);
    let want: Vec<OperatingState> = seq.iter().map(|s| s.state).collect();
    // (what to remove, states it must never claim)
    type Spoil = fn(&mut RigChannels);
    let cases: [(&str, Spoil, &[OperatingState]); 3] = [
        (
            "hook load",
            |c| c.hook_load_n = f64::NAN,
            &[OperatingState::InSlips, OperatingState::OffBottomStill],
        ),
        (
            "depths",
            |c| {
                c.bit_depth_m = f64::NAN;
                c.hole_depth_m = f64::NAN
            },
            &[
                OperatingState::TrippingIn,
                OperatingState::TrippingOut,
                OperatingState::RotatingOffBottom,
                OperatingState::OffBottomStill,
            ],
        ),
        ("flow", |c| c.flow_m3_s = f64::NAN, &[]),
    ];
    for (name, spoil, never) in cases {
        let (got, pumps) = run(&seq, spoil);
        let mut unknown = 0;
        let mut wrong = 0;
        for (g, w) in got.iter().zip(&want) {
            assert!(!never.contains(g), "without {name}: claimed {g:?}");
            if *g == OperatingState::Unknown {
                unknown += 1;
            } else if g != w {
                wrong += 1;
            }
        }
        let claimed = got.len() - unknown;
        println!(
            "without {name}: unknown {:.1} %, wrong {:.2} % of the claimed",
            100.0 * unknown as f64 / got.len() as f64,
            100.0 * wrong as f64 / claimed.max(1) as f64
        );
        if name == "flow" {
            assert!(pumps.iter().all(|p| *p == Pumps::Unknown));
            assert_eq!(got, run(&seq, |_| {}).0, "flow does not enter the state");
        } else {
            assert!(unknown > 0, "without {name}: nothing unknown");
        }
    }
    // Without the depths, what is claimed (drilling from the surface WOB, in slips from the
    // hook load) is right but for the transition lags.
    let (got, _) = run(&seq, |c| {
        c.bit_depth_m = f64::NAN;
        c.hole_depth_m = f64::NAN
    });
    let wrong = got
        .iter()
        .zip(&want)
        .filter(|(g, w)| **g != OperatingState::Unknown && g != w)
        .count();
    assert!(wrong as f64 <= 0.01 * got.len() as f64, "{wrong}");
}

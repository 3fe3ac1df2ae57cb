//! The twin through every operating state without a reset (issue 14 item 2): the scripted rig
//! sequence of `support/rig_script.rs` (noise on every channel) fed to the paper twin at its
//! 1 ms step (each 100 Hz sample held for ten steps), and the contradictions of the bad-input
//! must-show injected into it.
//!
//! Shown: the state on the estimate within 1 s of the truth at every transition and ≥ 99 % of
//! the steps right; off bottom the bit hangs free (bit force 0, `BIT_OFF_BOTTOM`) once the
//! measured gap exceeds what the feed's lag can leave; tagging bottom is a contact event whose
//! force stays within the set-point plus twice the collar's impedance times the approach speed;
//! in slips the hook carries none of the string; the tool runs only with the pumps on; the
//! estimator's adaptation (friction scale, WOB offset, the identified bit-law parameters and μ_w)
//! is frozen off bottom; no state recovery, time and steps continue.
//! Then each contradiction flagged with its bit and held, the bit force physically bounded
//! through them.

mod support;

use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::config::Initial;
use drilltwin_shared::wire::{Channels, OperatingState};
use support::rig_script::{self, BLOCK_N, Definition, FS, Sample, WOB_N};

const N: usize = 32;
const STEPS_PER_SAMPLE: usize = 10;

fn config() -> Config {
    let mut c = Config::paper(true);
    c.sim.elements = N as u32;
    c.sim.initial = Initial::Steady;
    c.estimator.enabled = true;
    c.rig.block_weight_kn = BLOCK_N / 1e3;
    c.operation.wob_kn = WOB_N / 1e3;
    c
}

fn input(s: &Sample, t: f64) -> SurfaceInput {
    let mut i = SurfaceInput::new(t, s.noisy.speed_rad_s, s.noisy.wob_n, true);
    i.hook_load_n = s.noisy.hook_load_n;
    i.bit_depth_m = s.noisy.bit_depth_m;
    i.hole_depth_m = s.noisy.hole_depth_m;
    i.flow_in_m3_s = s.noisy.flow_m3_s;
    i.valid = Channels(
        Channels::SPEED
            | Channels::WOB
            | Channels::TOOL
            | Channels::HOOK_LOAD
            | Channels::DEPTH
            | Channels::HOLE_DEPTH
            | Channels::FLOW,
    );
    i
}

/// The twin's buoyed string weight on the hook, N: its static hook load plus its WOB (the
/// measured hook load of the script then matches the twin but for the noise).
fn string_weight(c: &Config) -> f64 {
    let t = Twin::<N>::new(c).expect("valid");
    t.estimate().hook_load_n + c.operation.wob_kn * 1e3
}

/// Impedance of the bottom (collar) section, N·s/m: A·√(Eρ).
fn collar_impedance(c: &Config) -> f64 {
    let s = c
        .string
        .sections
        .iter()
        .rev()
        .nth(1)
        .expect("a collar above the bit");
    let a = core::f64::consts::PI / 4.0 * ((s.od_mm / 1e3).powi(2) - (s.id_mm / 1e3).powi(2));
    a * (c.material.youngs_modulus_gpa * 1e9 * c.material.density_kg_m3).sqrt()
}

/// One estimate per step, with the sample it came from.
fn run(
    seq: &[Sample],
    mut spoil: impl FnMut(usize, &mut SurfaceInput),
) -> (Twin<N>, Vec<(usize, Estimate)>) {
    let cfg = config();
    let mut twin = Twin::<N>::new(&cfg).expect("valid");
    let dt = twin.dt();
    let mut out = Vec::with_capacity(seq.len() * STEPS_PER_SAMPLE);
    let mut k = 0u64;
    for (j, s) in seq.iter().enumerate() {
        for _ in 0..STEPS_PER_SAMPLE {
            k += 1;
            let mut i = input(s, k as f64 * dt);
            spoil(j, &mut i);
            out.push((j, twin.step(&i)));
        }
    }
    (twin, out)
}

#[test]
fn the_twin_runs_through_every_state() {
    let d = Definition::default();
    let cfg = config();
    let seq = rig_script::sequence_with(&d, 11, string_weight(&cfg));
    let (twin, est) = run(&seq, |_, _| {});
    assert_eq!(
        twin.steps(),
        (seq.len() * STEPS_PER_SAMPLE) as u64,
        "no step lost"
    );
    assert!(
        est.iter()
            .all(|(_, e)| !e.health.has(Health::STATE_RECOVERED)),
        "a state recovery (reset)"
    );
    assert!(
        est.windows(2).all(|w| w[1].1.time_s > w[0].1.time_s),
        "time continues"
    );

    // The state, at the sample rate (the last step of each sample).
    let got: Vec<OperatingState> = est
        .chunks(STEPS_PER_SAMPLE)
        .map(|c| OperatingState::from_code(c[STEPS_PER_SAMPLE - 1].1.operating_state))
        .collect();
    let want: Vec<OperatingState> = seq.iter().map(|s| s.state).collect();
    let skip = (0.3 * FS) as usize;
    let (right, delays, changes) = rig_script::score(&want[skip..], &got[skip..], 1.0);
    println!(
        "state right {:.3} %, {} transitions (delays {:?}), {changes} changes",
        100.0 * right,
        delays.len(),
        delays.iter().map(|d| d.2).collect::<Vec<_>>()
    );
    assert!(delays.iter().all(|d| d.2.is_some()));
    assert_eq!(changes, delays.len(), "chatter");
    assert!(right >= 0.99, "{right}");

    // Off bottom by more than 2 m (the measured gap is the block's: the first W_b·C ≈ 1.35 m
    // of it release the string's stretch with the bit still on bottom, then the lift mode's
    // lag and the axial ringing): bit free.
    let (mut free, mut off) = (0usize, 0usize);
    // In slips: the hook carries none of the string. Tool: on only with the pumps on.
    let (mut slips, mut slips_hook) = (0usize, 0usize);
    let mut fmax_off = 0.0f64;
    let mut fmax = 0.0f64;
    let mut adapt_frozen = true;
    let mut prev: Option<Estimate> = None;
    for (j, e) in &est {
        let s = &seq[*j];
        let gap = s.clean.hole_depth_m - s.clean.bit_depth_m;
        let state = OperatingState::from_code(e.operating_state);
        fmax = fmax.max(e.bit_force_n);
        if gap > 2.0 {
            off += 1;
            fmax_off = fmax_off.max(e.bit_force_n);
            if e.bit_force_n == 0.0 && e.health.has(Health::BIT_OFF_BOTTOM) {
                free += 1;
            }
        }
        if state == OperatingState::InSlips {
            slips += 1;
            if e.hook_load_n == 0.0 {
                slips_hook += 1;
            }
        }
        if state.off_bottom()
            && let Some(p) = prev
            && OperatingState::from_code(p.operating_state) == state
            && (p.friction_scale != e.friction_scale
                || p.wob_offset_n != e.wob_offset_n
                || p.bit_coulomb_friction != e.bit_coulomb_friction
                || p.bit_static_friction != e.bit_static_friction
                || p.wall_friction != e.wall_friction
                || e.breakout_innovation_nm != 0.0)
        {
            adapt_frozen = false;
        }

        prev = Some(*e);
    }
    println!(
        "off bottom (gap > 2 m): {off} steps, bit free on {free} ({:.2} %), max bit force there {:.1} kN; in slips {slips} steps, hook 0 on {slips_hook}; max bit force {:.1} kN",
        100.0 * free as f64 / off.max(1) as f64,
        fmax_off / 1e3,
        fmax / 1e3
    );
    assert!(off > 100_000, "{off}");
    assert!(free as f64 >= 0.99 * off as f64, "{free} of {off}");
    assert_eq!(slips_hook, slips);
    assert!(slips > 30_000);
    assert!(adapt_frozen, "the estimator adapted off bottom");

    // Tagging bottom is a contact event at the bit's own speed v_c (the block's approach,
    // 0.1 m/s, plus what is left of the axial ringing excited by the pick-up: the paper
    // string's axial modes have ζ ≈ 0.3 %, PHYSICS-REVIEW §C4). Physics bound on the bit force
    // anywhere in the run: the largest static WOB the twin was fed (set-point plus the
    // estimator's offset) + the tool's axial pulse + the WOB harmonic + 2·Z·v_c (a wave
    // launched at v_c, doubled at the stiff rock) + 10 kN (the paper case's steady band).
    let tag_from = est
        .iter()
        .position(|(j, _)| seq[*j].segment == "tag bottom")
        .unwrap();
    let first = (tag_from..est.len())
        .find(|&k| est[k].1.bit_force_n > 0.0)
        .unwrap();
    let v_c = est[first - 1].1.bit_axial_velocity_m_s.abs();
    let offset = est
        .iter()
        .map(|(_, e)| e.wob_offset_n.abs())
        .fold(0.0, f64::max);
    let z = collar_impedance(&cfg);
    let bound = WOB_N
        + offset
        + cfg.tool.axial_force_kn * 1e3
        + cfg.operation.wob_amplitude_kn * 1e3
        + 2.0 * z * v_c
        + 10e3;
    println!(
        "tag: first contact at {:.2} s with the measured gap {:.3} m (the stretch W_b·C still to release), bit speed {v_c:.3} m/s; collar Z {z:.3e} N·s/m; bound {:.1} kN (offset {:.1} kN); max {:.1} kN",
        est[first].1.time_s,
        seq[est[first].0].clean.hole_depth_m - seq[est[first].0].clean.bit_depth_m,
        bound / 1e3,
        offset / 1e3,
        fmax / 1e3
    );
    assert!(fmax <= bound, "max bit force {fmax} > {bound}");
    assert!(v_c < 0.5, "the bit met the rock at {v_c} m/s");
}

/// The tool follows the flow: pumps off (flow below the tool's rated minimum) → not running.
#[test]
fn pumps_off_turns_the_tool_off() {
    let cfg = config();
    let mut twin = Twin::<N>::new(&cfg).expect("valid");
    let dt = twin.dt();
    let d = Definition::default();
    let seq = rig_script::sequence(&d, 5);
    let s = seq[1000];
    let mut k = 0u64;
    for flow_l_min in [3000.0, 0.0, 1400.0, 1600.0] {
        for _ in 0..2000 {
            k += 1;
            let mut i = input(&s, k as f64 * dt);
            i.flow_in_m3_s = flow_l_min * drilltwin_shared::units::L_MIN;
            twin.step(&i);
        }
        assert_eq!(
            twin.tool_running(),
            flow_l_min >= 1500.0,
            "{flow_l_min} L/min"
        );
    }
}

/// The contradictions injected into the drilling part of the sequence, one at a time for 0.5 s
/// each: each flagged with its own bit on every step it lasts, the channel held (the state
/// does not change because of it), the bit force within the drilling bound, no reset.
#[test]
fn contradictions_are_flagged_held_and_bounded() {
    let d = Definition::default();
    let seq: Vec<Sample> = rig_script::sequence_with(&d, 13, string_weight(&config()))
        .into_iter()
        .take(240 * FS as usize)
        .collect();
    type Spoil = fn(&mut SurfaceInput);
    let cases: [(&str, u32, Spoil); 4] = [
        ("bit below hole", Health::BIT_BELOW_HOLE, |i| {
            i.bit_depth_m = i.hole_depth_m + 5.0
        }),
        ("hook below block", Health::HOOK_BELOW_BLOCK, |i| {
            i.hook_load_n = 100e3
        }),
        ("negative flow", Health::NEGATIVE_FLOW, |i| {
            i.flow_in_m3_s = -0.01
        }),
        ("depth jump", Health::DEPTH_JUMP, |i| i.bit_depth_m -= 40.0),
    ];
    let cfg = config();
    for (name, bit, spoil) in cases {
        // Samples 100 s … 100.5 s (drilling, bit on bottom; shorter than the depth jump's
        // re-anchoring time).
        let (from, to) = (100 * FS as usize, 100 * FS as usize + 50);
        let (twin, est) = run(&seq, |j, i| {
            if (from..to).contains(&j) {
                spoil(i)
            }
        });
        let mut flagged = 0;
        let mut fmax = 0.0f64;
        for (j, e) in &est {
            assert!(!e.health.has(Health::STATE_RECOVERED), "{name}: reset");
            fmax = fmax.max(e.bit_force_n);
            if (from..to).contains(j) {
                if e.health.has(bit) {
                    flagged += 1;
                }
                assert_eq!(
                    OperatingState::from_code(e.operating_state),
                    OperatingState::Drilling,
                    "{name}: state moved"
                );
            } else if *j > to + 10 {
                assert!(!e.health.has(bit), "{name}: flagged after");
            }
        }
        let steps = (to - from) * STEPS_PER_SAMPLE;
        // Drilling only: the static WOB fed (set-point + offset) + tool pulse + harmonic +
        // the steady band.
        let offset = est
            .iter()
            .map(|(_, e)| e.wob_offset_n.abs())
            .fold(0.0, f64::max);
        let bound = WOB_N
            + offset
            + cfg.tool.axial_force_kn * 1e3
            + cfg.operation.wob_amplitude_kn * 1e3
            + 10e3;
        println!(
            "{name}: flagged {flagged} of {steps} steps, max bit force {:.1} kN (bound {:.1})",
            fmax / 1e3,
            bound / 1e3
        );
        assert_eq!(flagged, steps, "{name}");
        assert!(fmax <= bound, "{name}: {fmax}");
        assert_eq!(twin.steps(), (seq.len() * STEPS_PER_SAMPLE) as u64);
    }
}

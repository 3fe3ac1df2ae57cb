//! The WOB set-point reaches the string through the axial top feed (`drilltwin_kernel::feed`),
//! never as a jump of the rock (PHYSICS-REVIEW §C1): a 10 kN step, 1 kN RMS white noise and a
//! one-sample (10 ms) spike to 1000 kN on the WOB channel, and the same on the hook-load channel
//! (through the estimator's WOB offset), against a twin that saw the constant input.
//!
//! The bound: the twin's bit force may differ from the reference's by no more than the static
//! change the feed has made so far (the feed's WOB, whose every move is bounded by its rate
//! bound ṙ_max and its low-pass) plus the largest force wave a top moving at the feed's speed
//! can launch into the string and have doubled at the stiff rock, `2 Z v_max` (Z = EA/c of
//! the top section, v_max = ṙ_max·C the feed's largest speed: ≈ 8.8 kN for the paper string).
//! Before the feed, the same inputs gave 10.5 MN (step) and 0–4.6 MN (noise) of bit force.
//! And the bit must not leave the bottom where the reference does not.

use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::units::kn_to_n;
use drilltwin_shared::wire::Channels;

const N: usize = 32;
/// 120 rpm in rad/s.
const OMEGA: f64 = 120.0 * core::f64::consts::PI / 30.0;
/// The input sample period (a 100 Hz rig stream, held between samples), s.
const SAMPLE_S: f64 = 0.01;
/// The disturbance starts here, s; the runs end at `END_S`.
const START_S: f64 = 5.0;
const END_S: f64 = 45.0;

#[derive(Clone, Copy, Debug)]
enum Channel {
    Wob,
    HookLoad,
}

#[derive(Clone, Copy, Debug)]
enum Disturbance {
    Step10kN,
    Noise1kNRms,
    /// One sample (10 ms) raised by this much, N.
    Spike(f64),
}

/// The disturbance in N at rig time `t` (0 before START_S), piecewise constant per sample.
fn disturbance(d: Disturbance, t: f64) -> f64 {
    if t < START_S {
        return 0.0;
    }
    let sample = ((t - START_S) / SAMPLE_S).floor() as u64;
    match d {
        Disturbance::Step10kN => 10e3,
        // Deterministic white noise, uniform with RMS 1 kN (a splitmix hash per sample).
        Disturbance::Noise1kNRms => {
            let mut z = sample.wrapping_add(0x9e37_79b9_7f4a_7c15);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            let u = (z >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
            (2.0 * u - 1.0) * 3f64.sqrt() * 1e3
        }
        Disturbance::Spike(a) => {
            if sample == 0 {
                a
            } else {
                0.0
            }
        }
    }
}

fn config(estimator: bool) -> Config {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = N as u32;
    cfg.estimator.enabled = estimator;
    cfg
}

struct Run {
    est: Vec<Estimate>,
    feed_wob: Vec<f64>,
}

/// Run from the initial state to END_S with the disturbance on `channel` (None: reference).
fn run(cfg: &Config, disturbed: Option<(Channel, Disturbance)>) -> Run {
    let mut t = Box::new(Twin::<N>::new(cfg).expect("paper case"));
    let dt = t.dt();
    let wob = kn_to_n(cfg.operation.wob_kn);
    // The measured hook load the reference twin has at rest: G_b − W0 (no WOB offset).
    let hook = t.estimate().hook_load_n;
    let steps = (END_S / dt).round() as u64;
    let mut out = Run {
        est: Vec::with_capacity(steps as usize),
        feed_wob: Vec::with_capacity(steps as usize),
    };
    for k in 1..=steps {
        let time = k as f64 * dt;
        let mut i = SurfaceInput::new(time, OMEGA, wob, true);
        i.hook_load_n = hook;
        i.valid = Channels(Channels::SPEED | Channels::WOB | Channels::HOOK_LOAD | Channels::TOOL);
        match disturbed {
            Some((Channel::Wob, d)) => i.wob_setpoint_n += disturbance(d, time),
            Some((Channel::HookLoad, d)) => i.hook_load_n += disturbance(d, time),
            None => {}
        }
        out.est.push(t.step(&i));
        out.feed_wob.push(t.axial_top().0);
    }
    out
}

/// What a disturbed run did against the reference.
#[derive(Debug)]
struct Comparison {
    /// max |F − F_ref|, N.
    bit_force: f64,
    /// max |feed WOB − feed WOB_ref|, N.
    feed: f64,
    /// max |F − F_ref − (feed WOB − feed WOB_ref)|: the dynamic part, N.
    dynamic: f64,
    /// max of |F − F_ref| − (max |feed WOB − feed WOB_ref| so far + 2 Z v_max), N (≤ 0: within
    /// the bound).
    excess: f64,
    /// Samples off bottom where the reference is on bottom.
    off_bottom: usize,
}

fn compare(a: &Run, r: &Run, wave: f64) -> Comparison {
    let mut c = Comparison {
        bit_force: 0.0,
        feed: 0.0,
        dynamic: 0.0,
        excess: f64::MIN,
        off_bottom: 0,
    };
    for k in 0..a.est.len() {
        let df = a.est[k].bit_force_n - r.est[k].bit_force_n;
        let dw = a.feed_wob[k] - r.feed_wob[k];
        c.feed = c.feed.max(dw.abs());
        c.bit_force = c.bit_force.max(df.abs());
        c.dynamic = c.dynamic.max((df - dw).abs());
        c.excess = c.excess.max(df.abs() - (c.feed + wave));
        if a.est[k].health.has(Health::BIT_OFF_BOTTOM)
            && !r.est[k].health.has(Health::BIT_OFF_BOTTOM)
        {
            c.off_bottom += 1;
        }
    }
    c
}

/// The WOB channel with the estimator off (with it on and the hook load valid, the WOB level is
/// the hook load's: W_set + ΔW = G_b − H̄, and the set-point does not reach the string at all),
/// the hook-load channel with the estimator on (its WOB offset is what moves the feed).
#[test]
fn wob_and_hook_load_disturbances_stay_within_the_feed_bound() {
    let probe = Twin::<N>::new(&config(false)).expect("paper case");
    let top = probe.model().elem[0];
    // Z = EA / c = √(EA ρA) of the top section; the feed's largest speed ṙ_max·C.
    let z = (top.ea * top.rho_a).sqrt();
    let compliance = probe.axial_compliance_m_n();
    let cfg0 = config(false);
    let v_max = kn_to_n(cfg0.operation.wob_feed_rate_kn_s) * compliance;
    let wave = 2.0 * z * v_max;
    println!(
        "Z = {z:.4e} N·s/m, C = {compliance:.4e} m/N, v_max = {v_max:.4e} m/s, \
         2 Z v_max = {:.3} kN",
        wave / 1e3
    );
    assert!(
        (compliance - 6.74e-6).abs() < 0.01e-6,
        "the paper string's C: {compliance}"
    );
    for (channel, estimator) in [(Channel::Wob, false), (Channel::HookLoad, true)] {
        let cfg = config(estimator);
        let reference = run(&cfg, None);
        let spikes: &[f64] = match channel {
            // to 1000 kN, the largest set-point the input accepts (`input.max_wob_kn`; a
            // +1000 kN spike, 1140 kN, is rejected and held there)
            Channel::Wob => &[860e3],
            // +1000 kN is beyond the estimator's hook-innovation gate (300 kN) and not used;
            // +250 kN is used and reaches the feed through the hook-load low-pass
            Channel::HookLoad => &[1000e3, 250e3],
        };
        let cases = [Disturbance::Step10kN, Disturbance::Noise1kNRms]
            .into_iter()
            .chain(spikes.iter().map(|&a| Disturbance::Spike(a)));
        for d in cases {
            let a = run(&cfg, Some((channel, d)));
            let c = compare(&a, &reference, wave);
            println!(
                "{channel:?} {d:?}: max |F − F_ref| {:.3} kN, max |Δ feed WOB| {:.3} kN, \
                 dynamic part {:.3} kN, margin to the bound {:.3} kN, off bottom (not in ref) {}",
                c.bit_force / 1e3,
                c.feed / 1e3,
                c.dynamic / 1e3,
                -c.excess / 1e3,
                c.off_bottom
            );
            assert!(
                c.excess <= 0.0,
                "{channel:?} {d:?}: beyond the bound: {c:?}"
            );
            assert_eq!(c.off_bottom, 0, "{channel:?} {d:?}: bit off bottom: {c:?}");
            match d {
                // The step arrives in full (the feed tracks it; 40 s ≫ τ): 10 kN ± 3 %.
                Disturbance::Step10kN => {
                    assert!((c.feed - 10e3).abs() < 0.3e3, "{c:?}");
                    // The static balance through the fed top: over the last 10 s the mean hook
                    // load is lower, and the mean bit force higher, by the feed's WOB change.
                    let tail = |r: &Run, f: fn(&Estimate) -> f64| {
                        let n = (10.0 / probe.dt()).round() as usize;
                        r.est[r.est.len() - n..].iter().map(f).sum::<f64>() / n as f64
                    };
                    let dw = a.feed_wob[a.feed_wob.len() - 1]
                        - reference.feed_wob[reference.feed_wob.len() - 1];
                    let dh = tail(&a, |e| e.hook_load_n) - tail(&reference, |e| e.hook_load_n);
                    let db = tail(&a, |e| e.bit_force_n) - tail(&reference, |e| e.bit_force_n);
                    println!(
                        "  last 10 s: Δ feed WOB {:.3} kN, Δ mean hook load {:.3} kN, \
                         Δ mean bit force {:.3} kN",
                        dw / 1e3,
                        dh / 1e3,
                        db / 1e3
                    );
                    assert!((dh + dw).abs() < 0.05 * dw.abs(), "hook {dh} vs feed {dw}");
                    assert!((db - dw).abs() < 0.05 * dw.abs(), "bit {db} vs feed {dw}");
                }
                // A spike on the WOB set-point moves the feed by at most ṙ_max × one sample,
                // and it does move it (the spike was accepted).
                Disturbance::Spike(_) if matches!(channel, Channel::Wob) => assert!(
                    c.feed <= kn_to_n(cfg.operation.wob_feed_rate_kn_s) * SAMPLE_S + 1e-6
                        && c.feed > 0.0,
                    "{c:?}"
                ),
                // Through the hook-load path: the gated one not at all, the used one low-passed
                // by the estimator's two stages of τ_W/2 (250 kN × 10 ms / 5 s ≈ 0.5 kN) and the
                // feed's.
                Disturbance::Spike(a) => {
                    assert!(c.feed <= a * SAMPLE_S / 5.0, "{c:?}");
                    assert_eq!(c.feed == 0.0, a > 300e3, "{c:?}");
                }
                Disturbance::Noise1kNRms => assert!(c.feed < 0.2e3, "{c:?}"),
            }
        }
    }
}

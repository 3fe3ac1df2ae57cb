//! Property test of the kernel's input edge (issue 7): arbitrary `SurfaceInput` streams — NaN,
//! ±inf, subnormals, huge and negative values, every channel invalid, time repeated / going
//! backwards / jumping / non-finite, tool states other than 0 and 1 — mixed with good input,
//! into a `Twin<32>` (paper case, tool on).
//!
//! Properties, on every step:
//! * no panic, and every `f64` of the estimate is finite;
//! * the input health bits are exactly those of the acceptance rule, written down
//!   independently of the kernel (`tests/common/input_oracle.rs`, shared with the fuzz target): a channel without its valid bit is `HELD_*`; a present but
//!   non-finite or out-of-range value is `HELD_*` + `INPUT_REJECTED`; likewise the tool state
//!   (only 0 and 1) and the time (finite and not behind the held time, see
//!   `TIME_REANCHOR_STEPS`); the held surface speed and input time are the ones the rule says.
//!
//! And once good input resumes on the rig clock:
//! * the health is clean (no input, recovery or convergence bit) within `TIME_REANCHOR_STEPS`
//!   (64) steps — at once unless the held time was a far-future glitch — and stays clean for
//!   the rest of the [`RECOVERY_STEPS`] window;
//! * in *exact* cases (half of them: every value the rule accepts is the good value, everything
//!   else is rejected or marked invalid) the twin's estimates equal, bit for bit, those of a
//!   reference twin that saw only good input — on every step of the stream and of the recovery
//!   window: rejected input has no effect at all on the physics, so the bit speed is within a
//!   band of 0 of the reference from the first good step on (bound: 0 steps).
//!
//! Mixed cases (the other half) also accept off-nominal plausible values (0–460 rpm, up to
//! 1150 kN: up to 1.15 × each limit, so also just-rejected ones, …). Those change the physics legitimately; the paper case at N = 32 is in a
//! stick–slip limit cycle (≈ 8 s period, bit speed −0.3…28 rad/s at 120 rpm) that such an
//! excursion phase-shifts for longer than any test window, so no bit-speed band against the
//! reference is asserted for them — only finiteness and the health properties. Their return to
//! the reference's *regime* (windowed statistics within stated bands after a measured,
//! bounded recovery time) is asserted by `tests/physics/mixed_recovery.rs`.
//!
//! 64 cases (streams of up to 64 × 40 steps), deterministic seed; `DRILLTWIN_PROPTEST_CASES`
//! raises the count for a longer run.

use crate::common;

use common::input_oracle::InputOracle;
use common::{OMEGA, big_stack, twin};
use drilltwin::kernel::twin::TIME_REANCHOR_STEPS;
use drilltwin::kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin::shared::units::{kn_to_n, knm_to_nm, rpm_to_rad_s};
use drilltwin::shared::wire::Channels;
use proptest::prelude::*;
use proptest::test_runner::{Config as PtConfig, RngAlgorithm, TestRng, TestRunner};

const N: usize = 32;

/// Steps of good input after the stream over which the recovery properties are checked.
const RECOVERY_STEPS: u64 = 2_000;

/// A field value relative to the channel's plausible range `[lo, hi]`.
#[derive(Debug, Clone, Copy)]
enum Val {
    Nan,
    PosInf,
    NegInf,
    /// A subnormal (either sign).
    Subnormal(u64, bool),
    Max,
    NegMax,
    /// 1e10 … 1e300.
    Huge(f64),
    /// −1e300 … −1e-300.
    Negative(f64),
    Zero,
    NegZero,
    /// A fraction of the range: in range for 0..1, just out above.
    Frac(f64),
    /// The good input's value for this channel.
    Nominal,
    /// Any bit pattern.
    Bits(u64),
}

impl Val {
    /// The value; in an exact case every value the rule would accept is the good one.
    fn get(self, lo: f64, hi: f64, nominal: f64, exact: bool) -> f64 {
        let v = self.raw(lo, hi, nominal);
        if exact && v.is_finite() && lo <= v && v <= hi {
            nominal
        } else {
            v
        }
    }

    fn raw(self, lo: f64, hi: f64, nominal: f64) -> f64 {
        match self {
            Val::Nominal => nominal,
            Val::Nan => f64::NAN,
            Val::PosInf => f64::INFINITY,
            Val::NegInf => f64::NEG_INFINITY,
            Val::Subnormal(m, neg) => {
                let x = f64::from_bits(m);
                if neg { -x } else { x }
            }
            Val::Max => f64::MAX,
            Val::NegMax => -f64::MAX,
            Val::Huge(x) | Val::Negative(x) => x,
            Val::Zero => 0.0,
            Val::NegZero => -0.0,
            Val::Frac(f) => lo + f * (hi - lo),
            Val::Bits(b) => f64::from_bits(b),
        }
    }
}

fn val() -> impl Strategy<Value = Val> {
    prop_oneof![
        1 => Just(Val::Nan),
        1 => Just(Val::PosInf),
        1 => Just(Val::NegInf),
        1 => (1u64..(1 << 52), any::<bool>()).prop_map(|(m, s)| Val::Subnormal(m, s)),
        1 => Just(Val::Max),
        1 => Just(Val::NegMax),
        1 => (10.0f64..300.0).prop_map(|e| Val::Huge(10f64.powf(e))),
        1 => (-300.0f64..300.0).prop_map(|e| Val::Negative(-(10f64.powf(e)))),
        1 => Just(Val::Zero),
        1 => Just(Val::NegZero),
        3 => (0.0f64..1.15).prop_map(Val::Frac),
        3 => Just(Val::Nominal),
        1 => any::<u64>().prop_map(Val::Bits),
    ]
}

/// The time stamp of one input relative to the rig clock.
#[derive(Debug, Clone, Copy)]
enum Time {
    /// The rig clock advances by dt (the normal case).
    Advance,
    /// Same stamp as the previous input.
    Repeat,
    /// A glitch behind the clock by this many seconds (the clock does not move).
    Backwards(f64),
    /// A feed gap: the rig clock itself jumps forward by this many seconds.
    Jump(f64),
    /// A far-future glitch.
    Future(f64),
    Nan,
    PosInf,
    NegInf,
}

fn time() -> impl Strategy<Value = Time> {
    prop_oneof![
        8 => Just(Time::Advance),
        1 => Just(Time::Repeat),
        1 => (1e-6f64..1e3).prop_map(Time::Backwards),
        1 => (1e-3f64..1e4).prop_map(Time::Jump),
        1 => (1e6f64..1e300).prop_map(Time::Future),
        1 => Just(Time::Nan),
        1 => Just(Time::PosInf),
        1 => Just(Time::NegInf),
    ]
}

/// One stream item: an input repeated for `repeat` steps (time re-evaluated each step).
#[derive(Debug, Clone)]
struct Item {
    good: bool,
    time: Time,
    vals: [Val; 4],
    valid: u32,
    tool: u8,
    repeat: u32,
}

fn item() -> impl Strategy<Value = Item> {
    (
        any::<bool>(),
        time(),
        [val(), val(), val(), val()],
        prop_oneof![3 => Just(Channels::ALL), 1 => Just(0u32), 2 => any::<u32>()],
        prop_oneof![3 => 0u8..=1, 1 => any::<u8>()],
        1u32..=40,
    )
        .prop_map(|(good, time, vals, valid, tool, repeat)| Item {
            good,
            time,
            vals,
            valid,
            tool,
            repeat,
        })
}

fn limits(cfg: &Config) -> [f64; 4] {
    let l = &cfg.input;
    [
        rpm_to_rad_s(l.max_surface_rpm),
        kn_to_n(l.max_wob_kn),
        knm_to_nm(l.max_surface_torque_knm),
        kn_to_n(l.max_hook_load_kn),
    ]
}

/// The good input at rig time `t`.
fn good(t: f64) -> SurfaceInput {
    let mut g = SurfaceInput::new(t, OMEGA, 140e3, true);
    g.valid = Channels::all();
    g.surface_torque_nm = 5e3;
    g.hook_load_n = 1.4e6;
    g
}

/// Bits that must be clear on a normal estimate (CONTACT and BIT_OFF_BOTTOM are states).
const ABNORMAL: u32 = Health::INPUT_MASK | Health::STATE_RECOVERED | Health::NOT_CONVERGED;

fn fields(e: &Estimate) -> [f64; drilltwin::shared::wire::ESTIMATE_F64_FIELDS] {
    e.f64_fields()
}

/// Warm-up of good input before the stream starts, steps (5 s at dt = 1 ms: rotating, bit
/// slipping).
const WARMUP: u64 = 5_000;
/// Longest stream, steps (64 items × 40 repeats).
const MAX_STREAM: u64 = 64 * 40;

/// The physics of an estimate: everything but the input time stamp and the input health bits.
fn physics(e: &Estimate) -> Vec<u64> {
    let mut v: Vec<u64> = fields(e)
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != 1)
        .map(|(_, x)| x.to_bits())
        .collect();
    v.extend([
        u64::from(e.health.0 & !Health::INPUT_MASK),
        u64::from(e.sweeps),
        u64::from(e.stuck),
    ]);
    v
}

fn one_case(
    template: &Twin<N>,
    reference: &[Estimate],
    lim: [f64; 4],
    exact: bool,
    stream: &[Item],
) -> Result<(), TestCaseError> {
    let mut t = Box::new(template.clone());
    let dt = t.dt();
    let mut clock = WARMUP as f64 * dt;
    let mut oracle = InputOracle::new(good(clock), lim);
    let nominal = good(0.0);
    let mut steps = 0u64;
    let mut prev_time = clock;
    for it in stream {
        for _ in 0..it.repeat {
            let ts = match it.time {
                Time::Advance => {
                    clock += dt;
                    clock
                }
                Time::Repeat => prev_time,
                Time::Backwards(s) => clock - s,
                Time::Jump(s) => {
                    clock += s;
                    clock
                }
                Time::Future(s) => clock + s,
                Time::Nan => f64::NAN,
                Time::PosInf => f64::INFINITY,
                Time::NegInf => f64::NEG_INFINITY,
            };
            prev_time = ts;
            let input = if it.good {
                good(ts)
            } else {
                SurfaceInput {
                    time_s: ts,
                    surface_speed_rad_s: it.vals[0].get(
                        0.0,
                        lim[0],
                        nominal.surface_speed_rad_s,
                        exact,
                    ),
                    wob_setpoint_n: it.vals[1].get(0.0, lim[1], nominal.wob_setpoint_n, exact),
                    surface_torque_nm: it.vals[2].get(
                        -lim[2],
                        lim[2],
                        nominal.surface_torque_nm,
                        exact,
                    ),
                    hook_load_n: it.vals[3].get(0.0, lim[3], nominal.hook_load_n, exact),
                    valid: Channels(it.valid),
                    // An accepted tool state other than the good one (on) changes the physics.
                    tool_on: if exact && it.tool == 0 { 1 } else { it.tool },
                    _pad: [0; 3],
                }
            };
            let want = oracle.accept(&input);
            let e = t.step(&input);
            steps += 1;
            prop_assert!(
                fields(&e).iter().all(|x| x.is_finite()),
                "step {steps}: non-finite estimate for {input:?}: {e:?}"
            );
            prop_assert_eq!(
                e.health.0 & Health::INPUT_MASK,
                want,
                "step {}: input {:?}, health {:#x}",
                steps,
                input,
                e.health.0
            );
            prop_assert_eq!(
                e.surface_speed_rad_s.to_bits(),
                oracle.held.surface_speed_rad_s.to_bits()
            );
            prop_assert_eq!(e.input_time_s.to_bits(), oracle.held.time_s.to_bits());
            if exact {
                let r = &reference[(WARMUP + steps - 1) as usize];
                prop_assert_eq!(
                    physics(&e),
                    physics(r),
                    "step {}: differs from the reference",
                    steps
                );
            }
        }
    }
    // Good input again on the rig clock.
    let mut clean_since = None;
    for k in 1..=RECOVERY_STEPS {
        clock += dt;
        let e = t.step(&good(clock));
        prop_assert!(
            fields(&e).iter().all(|x| x.is_finite()),
            "recovery step {k}: {e:?}"
        );
        if e.health.0 & ABNORMAL == 0 {
            clean_since.get_or_insert(k);
        } else {
            prop_assert!(
                clean_since.is_none(),
                "recovery step {}: health {:#x} after it was clean",
                k,
                e.health.0
            );
        }
        if exact {
            let r = &reference[(WARMUP + steps + k - 1) as usize];
            prop_assert_eq!(
                physics(&e),
                physics(r),
                "recovery step {}: differs from the reference",
                k
            );
        }
    }
    let since = clean_since.unwrap_or(u64::MAX);
    prop_assert!(
        since <= u64::from(TIME_REANCHOR_STEPS),
        "health not clean within {} steps of good input (clean since step {since})",
        TIME_REANCHOR_STEPS
    );
    Ok(())
}

#[test]
fn arbitrary_input_streams_are_flagged_and_recovered_from() {
    // With the online estimator off (bit-exact comparison against the reference in exact
    // cases) and on, the default (the observer reacts to the torque and hook-load channels'
    // values and validity, so only finiteness and the health properties are asserted).
    big_stack(|| {
        for estimator in [false, true] {
            input_streams(estimator);
        }
    });
}

fn input_streams(estimator: bool) {
    {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = N as u32;
        cfg.estimator.enabled = estimator;
        let lim = limits(&cfg);
        let mut template = twin::<N>(&cfg);
        let dt = template.dt();
        for k in 1..=WARMUP {
            template.step(&good(k as f64 * dt));
        }
        // Reference estimates for every step after the warm-up, long enough for any case
        // (index = steps since construction − 1).
        let mut reference = vec![Estimate::default(); WARMUP as usize];
        let mut r = template.clone();
        for k in 1..=MAX_STREAM + RECOVERY_STEPS {
            reference.push(r.step(&good((WARMUP + k) as f64 * dt)));
        }
        let cases = std::env::var("DRILLTWIN_PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64);
        let mut runner = TestRunner::new_with_rng(
            PtConfig {
                cases,
                failure_persistence: None,
                max_shrink_iters: 64,
                ..PtConfig::default()
            },
            TestRng::deterministic_rng(RngAlgorithm::ChaCha),
        );
        let strategy = (any::<bool>(), proptest::collection::vec(item(), 1..=64));
        let result = runner.run(&strategy, |(exact, stream)| {
            one_case(&template, &reference, lim, exact && !estimator, &stream)
        });
        if let Err(e) = result {
            panic!("estimator {estimator}: {e}");
        }
    }
}

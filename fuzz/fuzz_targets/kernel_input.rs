//! Arbitrary bytes → a stream of `SurfaceInput`s (NaN, ±inf, subnormals, ±max, negative and
//! out-of-range values, invalid channels, time repeated / backwards / jumping / non-finite,
//! mixed with plausible input) → `Twin::<32>::step`.
//!
//! Asserted on every step: every `f64` of the estimate is finite; the input health bits are
//! exactly those of the acceptance rule (written down independently, the oracle shared with the
//! property test: `tests/common/input_oracle.rs`); the
//! held surface speed and input time are the ones the rule says. After the stream, plausible
//! input with a monotone clock clears every input flag within `TIME_REANCHOR_STEPS + 1` steps.
//!
//! Twins are built once per process (one per variant) and cloned per execution.
#![no_main]

use std::sync::OnceLock;

use drilltwin_fuzz::{
    Bytes, InputOracle, MAX_STREAM_STEPS, VARIANTS, count_non_finite, count_steps, estimate_fields,
    limits, next_input, print_counts_at_exit, variant_config,
};
use drilltwin_kernel::twin::TIME_REANCHOR_STEPS;
use drilltwin_kernel::{Health, SurfaceInput, Twin};
use drilltwin_shared::units::rpm_to_rad_s;
use drilltwin_shared::wire::Channels;
use libfuzzer_sys::fuzz_target;

const N: usize = 32;
/// Most inputs stepped per execution (keeps executions short).
const MAX_STEPS: u64 = MAX_STREAM_STEPS;

struct Variant {
    twin: Box<Twin<N>>,
    limits: [f64; 4],
}

fn variants() -> &'static [Variant] {
    static V: OnceLock<Vec<Variant>> = OnceLock::new();
    V.get_or_init(|| {
        (0..VARIANTS)
            .map(|v| {
                let c = variant_config(v, N as u32);
                Variant {
                    twin: Box::new(Twin::<N>::new(&c).expect("fuzz variant config is valid")),
                    limits: limits(&c),
                }
            })
            .collect()
    })
}

thread_local! {
    static TWIN: std::cell::RefCell<Option<Box<Twin<N>>>> = const { std::cell::RefCell::new(None) };
}

fn check(e: &drilltwin_kernel::Estimate, step: u64) {
    if estimate_fields(e).iter().any(|x| !x.is_finite()) {
        count_non_finite();
        panic!("non-finite estimate at step {step}: {e:?}");
    }
}

fuzz_target!(|data: &[u8]| {
    print_counts_at_exit();
    let mut b = Bytes::new(data);
    let vs = variants();
    let v = &vs[usize::from(b.u8()) % vs.len()];
    let lim = v.limits;
    TWIN.with(|cell| {
        let mut slot = cell.borrow_mut();
        let twin = match slot.as_mut() {
            Some(t) => {
                t.clone_from(&v.twin);
                t
            }
            None => slot.insert(v.twin.clone()),
        };
        let dt = twin.dt();
        // The held input at construction: speed 0 (rest) or the operating speed (steady).
        let mut held = SurfaceInput::new(0.0, twin.estimate().surface_speed_rad_s, 0.0, false);
        held.valid = Channels::all();
        let mut oracle = InputOracle::new(held, lim);
        let mut clock = 0.0f64;
        let mut steps = 0u64;
        while !b.is_empty() && steps < MAX_STEPS {
            let (input, repeat) = next_input(&mut b, &mut clock, dt, &lim);
            for _ in 0..repeat.min(MAX_STEPS - steps) {
                let want = oracle.accept(&input);
                let held = oracle.held;
                let e = twin.step(&input);
                steps += 1;
                check(&e, steps);
                assert_eq!(
                    e.health.0 & Health::INPUT_MASK,
                    want,
                    "step {steps}: input {input:?} health {:#x}",
                    e.health.0
                );
                assert_eq!(
                    e.surface_speed_rad_s.to_bits(),
                    held.surface_speed_rad_s.to_bits(),
                    "step {steps}: speed not the held/accepted one"
                );
                assert_eq!(
                    e.input_time_s.to_bits(),
                    held.time_s.to_bits(),
                    "step {steps}: input time not the held/accepted one"
                );
            }
        }
        // Plausible input again, on a monotone clock after the rig clock: every input flag
        // clears within TIME_REANCHOR_STEPS + 1 steps (time may have been held far ahead).
        let mut clean_at = None;
        for k in 1..=u64::from(TIME_REANCHOR_STEPS) + 1 {
            let mut good =
                SurfaceInput::new(clock + k as f64 * dt, rpm_to_rad_s(120.0), 140e3, true);
            good.valid = Channels::all();
            good.hook_load_n = 1.4e6;
            good.surface_torque_nm = 5e3;
            let e = twin.step(&good);
            steps += 1;
            check(&e, steps);
            if e.health.0 & Health::INPUT_MASK == 0 {
                clean_at.get_or_insert(k);
            } else {
                assert!(clean_at.is_none(), "input flags came back on good input");
            }
        }
        assert!(
            clean_at.is_some(),
            "input flags did not clear on good input"
        );
        count_steps(steps);
    });
});

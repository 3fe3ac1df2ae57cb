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
    Bytes, InputOracle, channel_value, count_non_finite, count_steps, estimate_fields, input_time,
    print_counts_at_exit,
};
use drilltwin_kernel::twin::TIME_REANCHOR_STEPS;
use drilltwin_kernel::{Config, Health, SurfaceInput, Twin};
use drilltwin_shared::config::{Initial, MassModel, Solver};
use drilltwin_shared::units::{kn_to_n, knm_to_nm, rpm_to_rad_s};
use drilltwin_shared::wire::Channels;
use libfuzzer_sys::fuzz_target;

const N: usize = 32;
/// Most inputs stepped per execution (keeps executions short).
const MAX_STEPS: u64 = 4096;

struct Variant {
    twin: Box<Twin<N>>,
    limits: [f64; 4],
}

fn config(v: usize) -> Config {
    let mut c = Config::paper(v % 2 == 0);
    c.sim.elements = N as u32;
    match v {
        1 => c.sim.initial = Initial::Steady,
        2 => {
            c.sim.solver = Solver::NodeIteration;
            c.sim.max_sweeps = 20;
        }
        3 => {
            // Eccentric collar: the lateral DOFs are live (eccentric loads, contact).
            c.sim.mass = MassModel::Lumped;
            c.sim.initial = Initial::Steady;
            c.string.sections[3].eccentricity_mm = 20.0;
        }
        _ => {}
    }
    c
}

fn variants() -> &'static [Variant] {
    static V: OnceLock<Vec<Variant>> = OnceLock::new();
    V.get_or_init(|| {
        (0..4)
            .map(|v| {
                let c = config(v);
                let l = &c.input;
                Variant {
                    twin: Box::new(Twin::<N>::new(&c).expect("fuzz variant config is valid")),
                    limits: [
                        rpm_to_rad_s(l.max_surface_rpm),
                        kn_to_n(l.max_wob_kn),
                        knm_to_nm(l.max_surface_torque_knm),
                        kn_to_n(l.max_hook_load_kn),
                    ],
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
            let valid = Channels(u32::from(b.u8()) | (u32::from(b.u8() & 0x80) << 24));
            let tool_on = match b.u8() {
                x if x < 100 => 0,
                x if x < 200 => 1,
                x => x,
            };
            let t = input_time(&mut b, &mut clock, dt);
            let input = SurfaceInput {
                time_s: t,
                surface_speed_rad_s: channel_value(&mut b, 0.0, lim[0]),
                wob_setpoint_n: channel_value(&mut b, 0.0, lim[1]),
                surface_torque_nm: channel_value(&mut b, -lim[2], lim[2]),
                hook_load_n: channel_value(&mut b, 0.0, lim[3]),
                valid,
                tool_on,
                _pad: [0; 3],
            };
            let repeat = 1 + u64::from(b.u8() % 64);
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

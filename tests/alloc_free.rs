//! Item 8: zero heap allocations over 10⁴ steps, counted by a global allocator in this test
//! binary (its own file, so the counting allocator sees nothing else).

use std::alloc::System;

use drilltwin::kernel::{Config, SurfaceInput, Twin};
use drilltwin::shared::config::Solver;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn ten_thousand_steps_allocate_nothing() {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(|| {
            for solver in [Solver::Direct, Solver::NodeIteration] {
                let mut cfg = Config::paper(true);
                cfg.sim.elements = 64;
                cfg.sim.solver = solver;
                let mut twin = Box::new(Twin::<64>::new(&cfg).unwrap());
                // lateral DOFs live and in contact part of the time: the full code path
                twin.perturb_lateral(20, [0.09, 0.0], [0.5, 0.0]);
                let omega = 12.566_370_614_359_172;
                let region = Region::new(GLOBAL);
                let mut acc = 0.0;
                for k in 1..=10_000u64 {
                    let e = twin.step(&SurfaceInput::new(k as f64 * 1e-4, omega, 140e3, true));
                    acc += e.bit_speed_rad_s;
                }
                let stats = region.change();
                assert!(acc.is_finite());
                assert_eq!(stats.allocations, 0, "{solver:?}: {stats:?}");
                assert_eq!(stats.reallocations, 0, "{solver:?}: {stats:?}");
            }
        })
        .unwrap()
        .join()
        .unwrap();
}

//! `drilltwin_host::bench` end to end on a small case: report structure, both solvers and both
//! cases present, and zero heap allocations in the timed loop (the counting allocator is this
//! test binary's global allocator). No timing is asserted: performance lives in benchmarks.

use drilltwin_host::bench::{
    CountingAlloc, StepBenchOptions, counting_allocator_installed, run_step_bench,
};
use drilltwin_shared::config::Solver;

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

#[test]
fn step_bench_small_case_reports_both_solvers_and_no_allocations() {
    assert!(counting_allocator_installed());
    let args = StepBenchOptions {
        elements: 128,
        steps: 2_000,
        warmup: 0.0, // the contact case starts pressed into the wall
        solver: Some(Solver::NodeIteration),
        ..StepBenchOptions::default()
    };
    let r = run_step_bench(&args).expect("bench runs");
    assert_eq!(r.elements, 128);
    assert_eq!(r.solver, "node_iteration");
    assert_eq!(r.cases.len(), 4);
    assert_eq!(r.ratios.len(), 2);
    assert!(r.state_bytes > 0);
    for c in &r.cases {
        assert_eq!(c.steps, 2_000);
        assert_eq!(c.allocations, Some(0), "{} {}", c.case, c.solver);
        assert_eq!(c.sweeps.histogram.iter().sum::<u64>(), 2_000);
        assert_eq!(c.histogram_log2.iter().map(|b| b.count).sum::<u64>(), 2_000);
        let s = c.step_ns;
        assert!(s.min <= s.median && s.median <= s.p99 && s.p99 <= s.p999);
        assert!(s.p999 <= s.p9999 && s.p9999 <= s.max);
    }
    let contact: Vec<_> = r.cases.iter().filter(|c| c.case == "contact").collect();
    assert!(
        contact.iter().all(|c| c.contact_steps > 0),
        "contact case has contact"
    );
    let json = serde_json::to_value(&r).unwrap();
    for k in [
        "elements",
        "dt_s",
        "steps",
        "real_time_factor",
        "step_ns",
        "deadline_misses",
        "sweeps",
        "allocations",
        "state_bytes",
    ] {
        assert!(json.get(k).is_some(), "missing key {k}");
    }
    for k in ["min", "median", "p99", "p999", "p9999", "max"] {
        assert!(json["step_ns"].get(k).is_some(), "missing step_ns.{k}");
    }
    // The text report renders every case.
    let text = r.to_string();
    assert!(text.contains("case paper") && text.contains("case contact"));
}

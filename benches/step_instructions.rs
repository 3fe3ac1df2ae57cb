//! Instruction counts of 100 kernel steps (gungraun 0.20 under callgrind): N ∈ {32, 64, 128,
//! 256} × solver {direct, node_iteration} × tool {on, off}, from the paper case after 0.5 s of
//! simulated time (the set-up is not counted); the paper case with the depth-of-cut bit law
//! (examples/pdc.toml), tool off, at N = 32, 128 (direct) and 128 (node iteration); and the
//! direct solver with the top drive as a machine (`[top_drive] mode = "machine"`, driven by the
//! set-point channel; issue 15 item 2). Deterministic, so usable as a CI regression gate.
//!
//! Needs valgrind and the runner at exactly the library's version:
//! `cargo install gungraun-runner --version 0.20.0 --locked` (≈ 4 min), then
//! `cargo bench --bench step_instructions`. It builds without the runner (`cargo build --benches`).

mod common;

use std::hint::black_box;

use common::Bench;
use drilltwin::shared::config::Solver;
use gungraun::{library_benchmark, library_benchmark_group, main};

/// Simulated warm-up before counting, s (shorter than criterion's 2 s: set-up runs under valgrind).
const WARMUP_S: f64 = 0.5;
/// Steps counted per benchmark.
const STEPS: usize = 100;

fn direct_on(n: u32) -> Bench {
    Bench::warmed(n, Solver::Direct, true, WARMUP_S)
}
fn direct_off(n: u32) -> Bench {
    Bench::warmed(n, Solver::Direct, false, WARMUP_S)
}
fn direct_on_machine(n: u32) -> Bench {
    Bench::warmed_machine(n, Solver::Direct, true, WARMUP_S)
}
fn node_iteration_on(n: u32) -> Bench {
    Bench::warmed(n, Solver::NodeIteration, true, WARMUP_S)
}
fn node_iteration_off(n: u32) -> Bench {
    Bench::warmed(n, Solver::NodeIteration, false, WARMUP_S)
}
fn direct_depth_of_cut_off(n: u32) -> Bench {
    Bench::warmed_depth_of_cut(n, Solver::Direct, false, WARMUP_S)
}
fn node_iteration_depth_of_cut_off(n: u32) -> Bench {
    Bench::warmed_depth_of_cut(n, Solver::NodeIteration, false, WARMUP_S)
}

#[library_benchmark]
#[benches::direct_tool_on(args = [32, 64, 128, 256], setup = direct_on)]
#[benches::direct_tool_off(args = [32, 64, 128, 256], setup = direct_off)]
#[benches::direct_tool_on_top_drive_machine(args = [32, 128], setup = direct_on_machine)]
#[benches::node_iteration_tool_on(args = [32, 64, 128, 256], setup = node_iteration_on)]
#[benches::node_iteration_tool_off(args = [32, 64, 128, 256], setup = node_iteration_off)]
#[benches::direct_depth_of_cut_tool_off(args = [32, 128], setup = direct_depth_of_cut_off)]
#[benches::node_iteration_depth_of_cut_tool_off(args = [128], setup = node_iteration_depth_of_cut_off)]
fn steps_100(mut b: Bench) -> Bench {
    for _ in 0..STEPS {
        black_box(b.step());
    }
    b
}

library_benchmark_group!(name = step_group, benchmarks = [steps_100]);
main!(library_benchmark_groups = step_group);

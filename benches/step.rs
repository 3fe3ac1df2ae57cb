//! Wall time of one kernel step (criterion): N ∈ {32, 64, 128, 256} × solver {direct,
//! node_iteration} × tool {on, off}, each from the paper case after 2 s of simulated time.
//!
//! `cargo bench --bench step` (filter: `cargo bench --bench step -- 'step/128'`). The state keeps
//! advancing across iterations, as in real use, so the figure is the mean over a stretch of the
//! trajectory; the per-step distribution and tail are `drilltwin bench step`'s job.
//!
//! `remesh/N`: one re-mesh of the string (issue 14 item 3, `Twin::remesh`: the model rebuilt on
//! the construction's mesh, the system assembled, the static state), alternately a stand
//! (28.5 m) longer and back, from the paper case (direct solver, tool on) after 2 s.

mod common;

use std::time::Duration;

use common::{Bench, SIZES, solver_label};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use drilltwin::shared::config::Solver;

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    for n in SIZES {
        for solver in [Solver::Direct, Solver::NodeIteration] {
            for tool in [true, false] {
                let mut b = Bench::warmed(n, solver, tool, 2.0);
                g.throughput(Throughput::Elements(u64::from(n)));
                let id = format!(
                    "{}/tool_{}",
                    solver_label(solver),
                    if tool { "on" } else { "off" }
                );
                g.bench_function(BenchmarkId::new(id, n), |bch| bch.iter(|| b.step()));
            }
        }
    }
    g.finish();
}

fn remesh(c: &mut Criterion) {
    let mut g = c.benchmark_group("remesh");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    for n in SIZES {
        let mut b = Bench::warmed(n, Solver::Direct, true, 2.0);
        let l0 = b.string_length_m();
        let mut longer = false;
        g.bench_function(BenchmarkId::from_parameter(n), |bch| {
            bch.iter(|| {
                longer = !longer;
                b.remesh(if longer { l0 + 28.5 } else { l0 });
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step, remesh);
criterion_main!(benches);

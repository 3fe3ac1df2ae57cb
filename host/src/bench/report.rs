//! What the benchmarks report: order statistics of step times ([`StepNs`]), sweeps, the log-2
//! histogram, per case and solver ([`CaseReport`]), the step benchmark's report with its
//! platform baseline ([`StepBenchReport`]), the IPC report ([`IpcBenchReport`]), and their text
//! form (`Display`).

use drilltwin_shared::config::Solver;
use serde::Serialize;
use std::fmt::{self, Write as _};

use super::*;

/// Step-time order statistics, ns (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepNs {
    /// Fastest step.
    pub min: u64,
    /// Median.
    pub median: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// 99.99th percentile.
    pub p9999: u64,
    /// Slowest step.
    pub max: u64,
    /// Mean.
    pub mean: f64,
}

impl StepNs {
    /// Order statistics of `v` (sorted in place).
    pub fn from_samples(v: &mut [u32]) -> Self {
        v.sort_unstable();
        let n = v.len();
        let at = |q: f64| ipc::percentile(v, q);
        let sum: u64 = v.iter().map(|&x| u64::from(x)).sum();
        Self {
            min: v.first().map_or(0, |&x| u64::from(x)),
            median: at(0.5),
            p99: at(0.99),
            p999: at(0.999),
            p9999: at(0.9999),
            max: v.last().map_or(0, |&x| u64::from(x)),
            mean: if n == 0 { 0.0 } else { sum as f64 / n as f64 },
        }
    }
}

/// Sweeps (node iteration) or iterations (direct) used per step.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
pub struct SweepStats {
    /// Median.
    pub median: u32,
    /// Maximum.
    pub max: u32,
    /// `histogram[k]` = steps that used k sweeps (k = 0 ..= sim.max_sweeps).
    pub histogram: Vec<u64>,
}

/// One bucket of the log-2 step-time histogram: steps with `lo_ns <= t < 2 lo_ns`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Bucket {
    /// Lower edge, ns (a power of two).
    pub lo_ns: u64,
    /// Steps in the bucket.
    pub count: u64,
}

/// The figures of one case with one solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseReport {
    /// `paper` or `contact`.
    pub case: &'static str,
    /// `direct` or `node_iteration`.
    pub solver: &'static str,
    /// Eccentricity on the BHA sections, mm (0 for the paper case).
    pub eccentricity_mm: f64,
    /// Timed steps.
    pub steps: u64,
    /// Simulated time / wall time of the whole timed loop.
    pub real_time_factor: f64,
    /// dt / median step time.
    pub real_time_factor_median: f64,
    /// Step-time statistics.
    pub step_ns: StepNs,
    /// Steps slower than dt.
    pub deadline_misses: u64,
    /// Steps slower than 5 % of dt (the goal's bound on the maximum).
    pub over_5pct_dt: u64,
    /// Sweeps per step.
    pub sweeps: SweepStats,
    /// Steps flagged NOT_CONVERGED.
    pub unconverged_steps: u64,
    /// Steps with at least one node in wall contact.
    pub contact_steps: u64,
    /// Heap allocations during the timed loop (`None`: counting allocator not installed).
    pub allocations: Option<u64>,
    /// Log-2 histogram of step times (non-empty range).
    pub histogram_log2: Vec<Bucket>,
}

/// Node iteration against direct for one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ratio {
    /// `paper` or `contact`.
    pub case: &'static str,
    /// Median step time, node iteration / direct.
    pub median: f64,
    /// p99 step time, node iteration / direct.
    pub p99: f64,
    /// Maximum step time, node iteration / direct.
    pub max: f64,
}

/// The result of [`run_step_bench`]. The top-level figures are those of the primary case
/// (`paper`, the primary solver); `cases` has every case and solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepBenchReport {
    /// Elements.
    pub elements: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// Timed steps per case.
    pub steps: u64,
    /// Primary solver.
    pub solver: &'static str,
    /// Tool on.
    pub tool: bool,
    /// Largest axial Courant number of the mesh at dt.
    pub courant: f64,
    /// Primary: simulated time / wall time.
    pub real_time_factor: f64,
    /// Primary: dt / median step.
    pub real_time_factor_median: f64,
    /// Primary: step times.
    pub step_ns: StepNs,
    /// Primary: steps slower than dt.
    pub deadline_misses: u64,
    /// Primary: sweeps.
    pub sweeps: SweepStats,
    /// Primary: allocations in the timed loop.
    pub allocations: Option<u64>,
    /// `Twin::<N>::size_bytes()`.
    pub state_bytes: usize,
    /// Warm-up before timing, simulated s.
    pub warmup_s: f64,
    /// CPU the benchmark thread was pinned to.
    pub cpu: Option<usize>,
    /// 1-minute load average before and after the run.
    pub load_before: Option<f64>,
    /// See `load_before`.
    pub load_after: Option<f64>,
    /// Every case and solver.
    pub cases: Vec<CaseReport>,
    /// Node iteration / direct per case.
    pub ratios: Vec<Ratio>,
    /// The platform's own tail: the same timed loop around a fixed workload.
    pub platform: PlatformReport,
}

/// What the platform alone does to a timed loop: the step benchmark's timing loop around a
/// fixed, deterministic arithmetic workload (no memory traffic, no branches that depend on
/// data) calibrated to the primary case's median step, run for as many iterations on the same
/// thread and CPU. Whatever tail this loop shows (timer interrupts, hypervisor exits, steal
/// time, preemption) is the platform's, not the kernel's: the floor under the kernel's tail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlatformReport {
    /// Dependent multiply-adds per timed iteration (calibrated).
    pub work_ops: u64,
    /// Iteration-time statistics.
    pub step_ns: StepNs,
    /// Iterations slower than dt.
    pub deadline_misses: u64,
    /// Iterations slower than 5 % of dt.
    pub over_5pct_dt: u64,
    /// Local timer interrupts per second on the pinned CPU during this loop
    /// (`/proc/interrupts` LOC), if pinned and readable.
    pub timer_interrupts_per_s: Option<f64>,
    /// Log-2 histogram of iteration times.
    pub histogram_log2: Vec<Bucket>,
}

/// The name of a solver (the configuration's and the command line's).
pub fn solver_name(s: Solver) -> &'static str {
    match s {
        Solver::Direct => "direct",
        Solver::NodeIteration => "node_iteration",
    }
}

pub(super) fn fmt_ns(ns: f64) -> String {
    if ns >= 1e6 {
        format!("{:.2} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{ns:.0} ns")
    }
}

impl fmt::Display for StepBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let dt_ns = self.dt_s * 1e9;
        writeln!(
            f,
            "drilltwin bench step: N = {} elements, dt = {} s (Courant {:.2}), tool {}, {} timed steps per run after {} s warm-up",
            self.elements,
            self.dt_s,
            self.courant,
            if self.tool { "on" } else { "off" },
            self.steps,
            self.warmup_s
        )?;
        writeln!(
            f,
            "state {} bytes, cpu {}, load (1 min) before {} after {}",
            self.state_bytes,
            self.cpu.map_or("unpinned".to_string(), |c| c.to_string()),
            self.load_before.map_or("?".into(), |l| format!("{l:.2}")),
            self.load_after.map_or("?".into(), |l| format!("{l:.2}")),
        )?;
        for c in &self.cases {
            let s = &c.step_ns;
            writeln!(f)?;
            writeln!(
                f,
                "== case {} (eccentricity {} mm), solver {} ==",
                c.case, c.eccentricity_mm, c.solver
            )?;
            writeln!(
                f,
                "step time: min {}  median {}  p99 {}  p99.9 {}  p99.99 {}  max {}  (mean {})",
                fmt_ns(s.min as f64),
                fmt_ns(s.median as f64),
                fmt_ns(s.p99 as f64),
                fmt_ns(s.p999 as f64),
                fmt_ns(s.p9999 as f64),
                fmt_ns(s.max as f64),
                fmt_ns(s.mean)
            )?;
            writeln!(
                f,
                "real-time factor {:.1} (overall), {:.1} (median); max step = {:.2} % of dt; deadline misses {}; steps > 5 % dt {}",
                c.real_time_factor,
                c.real_time_factor_median,
                s.max as f64 / dt_ns * 100.0,
                c.deadline_misses,
                c.over_5pct_dt
            )?;
            writeln!(
                f,
                "allocations in the timed loop: {}; unconverged steps {}; contact steps {}",
                c.allocations
                    .map_or("not measured (no counting allocator)".into(), |a| a
                        .to_string()),
                c.unconverged_steps,
                c.contact_steps
            )?;
            let mut line = String::from("sweeps used:");
            for (k, &n) in c.sweeps.histogram.iter().enumerate() {
                if n > 0 {
                    let _ = write!(line, "  {k}: {n}");
                }
            }
            writeln!(
                f,
                "{line}  (median {}, max {})",
                c.sweeps.median, c.sweeps.max
            )?;
            writeln!(f, "step-time histogram (log2 buckets):")?;
            let peak = c.histogram_log2.iter().map(|b| b.count).max().unwrap_or(1);
            for b in &c.histogram_log2 {
                // Bar length is logarithmic in the count so that rare tail buckets stay visible.
                let bar = if b.count == 0 {
                    0
                } else {
                    1 + ((b.count as f64).log10() / (peak as f64).log10().max(1e-9) * 49.0) as usize
                };
                writeln!(
                    f,
                    "  [{:>10}, {:>10})  {:>9}  {}",
                    fmt_ns(b.lo_ns as f64),
                    fmt_ns(2.0 * b.lo_ns as f64),
                    b.count,
                    "#".repeat(bar)
                )?;
            }
        }
        let p = &self.platform;
        writeln!(f)?;
        writeln!(
            f,
            "== platform: the same timed loop around a fixed {}-op workload (no kernel) ==",
            p.work_ops
        )?;
        writeln!(
            f,
            "iteration time: min {}  median {}  p99 {}  p99.9 {}  p99.99 {}  max {}; deadline misses {}; > 5 % dt {}; timer interrupts {}",
            fmt_ns(p.step_ns.min as f64),
            fmt_ns(p.step_ns.median as f64),
            fmt_ns(p.step_ns.p99 as f64),
            fmt_ns(p.step_ns.p999 as f64),
            fmt_ns(p.step_ns.p9999 as f64),
            fmt_ns(p.step_ns.max as f64),
            p.deadline_misses,
            p.over_5pct_dt,
            p.timer_interrupts_per_s
                .map_or("not measured (unpinned)".into(), |r| format!("{r:.0}/s")),
        )?;
        if !self.ratios.is_empty() {
            writeln!(f)?;
            writeln!(f, "node iteration / direct (step time):")?;
            for r in &self.ratios {
                writeln!(
                    f,
                    "  {:8} median {:.2}×  p99 {:.2}×  max {:.2}×",
                    r.case, r.median, r.p99, r.max
                )?;
            }
        }
        Ok(())
    }
}

/// Round-trip figures of one wait strategy, ns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IpcStrategyReport {
    /// `busy_poll` or `spin_then_block`.
    pub strategy: &'static str,
    /// Spin time for spin-then-block, µs.
    pub spin_us: Option<u64>,
    /// Round trips measured.
    pub n: usize,
    /// Median round trip, ns.
    pub p50_ns: u64,
    /// 99th percentile, ns.
    pub p99_ns: u64,
    /// 99.9th percentile, ns.
    pub p999_ns: u64,
    /// Maximum, ns.
    pub max_ns: u64,
    /// Sustained rate with one sample in flight (ping-pong), samples/s: the difference of a
    /// long and a short measurement, so set-up and warm-up cancel.
    pub samples_per_s: f64,
}

/// The result of [`run_ipc_bench`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IpcBenchReport {
    /// One entry per wait strategy.
    pub strategies: Vec<IpcStrategyReport>,
    /// 1-minute load average before and after.
    pub load_before: Option<f64>,
    /// See `load_before`.
    pub load_after: Option<f64>,
}

impl fmt::Display for IpcBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "drilltwin bench ipc: host → runner → host round trip (LagStepper kernel), load before {} after {}",
            self.load_before.map_or("?".into(), |l| format!("{l:.2}")),
            self.load_after.map_or("?".into(), |l| format!("{l:.2}")),
        )?;
        for s in &self.strategies {
            writeln!(
                f,
                "  {:16} n {:>8}  p50 {:>10}  p99 {:>10}  p99.9 {:>10}  max {:>10}  sustained {:.0} samples/s",
                s.strategy,
                s.n,
                fmt_ns(s.p50_ns as f64),
                fmt_ns(s.p99_ns as f64),
                fmt_ns(s.p999_ns as f64),
                fmt_ns(s.max_ns as f64),
                s.samples_per_s
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_statistics_nearest_rank() {
        let mut v: Vec<u32> = (1..=10_000).rev().collect();
        let s = StepNs::from_samples(&mut v);
        assert_eq!(
            (s.min, s.median, s.p99, s.p999, s.p9999, s.max),
            (1, 5000, 9900, 9990, 9999, 10_000)
        );
        assert!((s.mean - 5000.5).abs() < 1e-9);
    }
}

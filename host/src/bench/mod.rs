//! `drilltwin bench`: wall-clock benchmarks of the kernel step and of the IPC round trip.
//!
//! * [`run_step_bench`] (`drilltwin bench step`) steps the paper's case for `--steps` steps after
//!   a warm-up, timing every step with [`Instant`] into a preallocated buffer (nothing is
//!   allocated in the timed loop). It runs two cases, each with both solvers:
//!   - `paper`: the configured case (by default the embedded paper case, composite BHA, tool on).
//!     The string is vertical, so its lateral DOFs stay exactly zero and the kernel skips them;
//!   - `contact`: the same with an eccentric mass on every BHA section
//!     (`--eccentricity-mm`, MODEL.md §1.4) and a lateral push of the node at the top of the BHA
//!     into the wall, so the lateral chain and the contact law are live.
//!
//!   Each case is reported with the direct block-tridiagonal solver and with node iteration side
//!   by side, with the node-iteration / direct ratio, so the cost of the paper's iteration is
//!   always shown against the exact solve of the same system.
//! * [`run_ipc_bench`] (`drilltwin bench ipc`) measures host → runner → host round trips with
//!   [`ipc::measure_round_trip`] for each wait strategy, and the sustained ping-pong rate.
//!
//! Heap allocations the benchmark thread makes in the timed loop are counted by
//! [`CountingAlloc`] when the binary installs it as its `#[global_allocator]` (the `drilltwin` binary does); otherwise they are reported as
//! not measured. Timings are only meaningful from a release build on a quiet machine: every
//! report carries the 1-minute load average before and after.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::fmt::{self, Write as _};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use drilltwin_kernel::Twin;
use drilltwin_shared::config::{Config, Solver};
use drilltwin_shared::units::{kn_to_n, rpm_to_rad_s};
use drilltwin_shared::{Health, SurfaceInput};
use serde::Serialize;

pub mod ipc;

use crate::config_file::{self, ConfigFileError};
use crate::link::transport::WaitStrategy;
use crate::twin_any::{AnyTwin, TWIN_STACK_BYTES};

// -------------------------------------------------------------------------------------------
// Allocation counting

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Allocations made by this thread. A `Cell<u64>` with a const initialiser: no destructor,
    /// no lazy registration, so the allocator can use it without allocating itself.
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// Count one allocation, process-wide and for the calling thread.
fn count_allocation() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // `try_with`: a thread that allocates while its thread-locals are torn down is still
    // counted process-wide.
    let _ = THREAD_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// A global allocator that forwards to [`System`] and counts allocations (alloc, alloc_zeroed
/// and realloc; frees are not counted), process-wide ([`allocation_count`]) and per thread
/// ([`thread_allocation_count`]: what the timed loop reports, so that another thread's
/// allocations, e.g. a test harness's, are not charged to the kernel). Install it in a binary
/// with `#[global_allocator] static A: drilltwin_host::bench::CountingAlloc = CountingAlloc;`.
/// Cost: one relaxed atomic increment and one thread-local increment per allocation.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

// SAFETY: every method forwards unchanged to `System`, which upholds the `GlobalAlloc` contract;
// the counter has no effect on the memory returned.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations counted by [`CountingAlloc`] since the start of the process (0 if it is not the
/// global allocator).
pub fn allocation_count() -> u64 {
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// Allocations the calling thread made, as counted by [`CountingAlloc`] (0 if it is not the
/// global allocator).
pub fn thread_allocation_count() -> u64 {
    THREAD_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// True if [`CountingAlloc`] is this process's global allocator (one probe allocation).
pub fn counting_allocator_installed() -> bool {
    let before = thread_allocation_count();
    let probe = std::hint::black_box(Box::new(0u64));
    drop(probe);
    thread_allocation_count() > before
}

// -------------------------------------------------------------------------------------------
// Options

/// Options of [`run_step_bench`] (`drilltwin bench step`).
#[derive(Debug, Clone)]
pub struct StepBenchOptions {
    /// Number of elements: 32, 64, 128 or 256.
    pub elements: u32,
    /// Timed steps per case and solver.
    pub steps: u64,
    /// Primary solver (the top-level figures); the other one is always run as the comparison.
    /// `None`: the configuration's `sim.solver`.
    pub solver: Option<Solver>,
    /// Time step, s (overrides sim.dt_s).
    pub dt: Option<f64>,
    /// Impact tool on (tool.enabled and the tool channel of the input).
    pub tool: bool,
    /// Pin the benchmark thread to this CPU (sched_setaffinity).
    pub cpu: Option<usize>,
    /// Configuration file (TOML); `None`: the embedded paper case.
    pub config: Option<PathBuf>,
    /// Simulated time stepped before timing starts, s.
    pub warmup: f64,
    /// Eccentricity of every BHA section in the contact case, mm.
    pub eccentricity_mm: f64,
    /// Skip the contact case (only the configured case, both solvers).
    pub no_contact: bool,
}

impl Default for StepBenchOptions {
    fn default() -> Self {
        Self {
            elements: 128,
            steps: 1_000_000,
            solver: None,
            dt: None,
            tool: true,
            cpu: None,
            config: None,
            warmup: 2.0,
            eccentricity_mm: 20.0,
            no_contact: false,
        }
    }
}

/// Options of [`run_ipc_bench`] (`drilltwin bench ipc`).
#[derive(Debug, Clone)]
pub struct IpcBenchOptions {
    /// Round trips measured per wait strategy (after 1,000 warm-up round trips).
    pub samples: usize,
    /// Spin time of the spin-then-block strategy, µs.
    pub spin_us: u64,
}

impl Default for IpcBenchOptions {
    fn default() -> Self {
        Self {
            samples: 100_000,
            spin_us: 200,
        }
    }
}

// -------------------------------------------------------------------------------------------
// Reports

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

fn fmt_ns(ns: f64) -> String {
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

// -------------------------------------------------------------------------------------------
// The step benchmark

/// What one timed run drives the twin with.
#[derive(Debug, Clone, Copy)]
struct Drive {
    omega: f64,
    w0: f64,
    tool_on: bool,
}

/// Counters of one timed loop.
#[derive(Debug, Default)]
struct LoopFacts {
    wall: Duration,
    unconverged: u64,
    contact: u64,
    allocations: u64,
}

/// Step `steps` times without timing.
fn warm<const N: usize>(twin: &mut Twin<N>, d: Drive, steps: u64) {
    let dt = twin.dt();
    for _ in 0..steps {
        let t = (twin.steps() + 1) as f64 * dt;
        std::hint::black_box(twin.step(&SurfaceInput::new(t, d.omega, d.w0, d.tool_on)));
    }
}

/// The timed loop: `ns[k]` = wall time of step k; `sweeps[s]` counts steps that used s sweeps.
/// Nothing here allocates: both buffers are sized by the caller.
fn timed<const N: usize>(
    twin: &mut Twin<N>,
    d: Drive,
    ns: &mut [u32],
    sweeps: &mut [u64],
) -> LoopFacts {
    let dt = twin.dt();
    let last = sweeps.len() - 1;
    let (mut unconverged, mut contact) = (0u64, 0u64);
    let k0 = twin.steps();
    let a0 = thread_allocation_count();
    let start = Instant::now();
    for (k, slot) in ns.iter_mut().enumerate() {
        let input = SurfaceInput::new((k0 + k as u64 + 1) as f64 * dt, d.omega, d.w0, d.tool_on);
        let t0 = Instant::now();
        let e = twin.step(std::hint::black_box(&input));
        let el = t0.elapsed();
        *slot = u32::try_from(el.as_nanos()).unwrap_or(u32::MAX);
        sweeps[(e.sweeps as usize).min(last)] += 1;
        unconverged += u64::from(e.health.has(Health::NOT_CONVERGED));
        contact += u64::from(e.health.has(Health::CONTACT));
    }
    let wall = start.elapsed();
    LoopFacts {
        wall,
        unconverged,
        contact,
        allocations: thread_allocation_count() - a0,
    }
}

/// The fixed workload of [`PlatformReport`]: `ops` dependent multiply-adds.
#[inline(never)]
fn platform_work(ops: u64) -> f64 {
    let mut x = std::hint::black_box(1.0f64);
    let (a, b) = (
        std::hint::black_box(0.999_999_9),
        std::hint::black_box(1e-7),
    );
    for _ in 0..ops {
        x = x * a + b;
    }
    x
}

/// Local timer interrupts (`LOC`) of `cpu` so far, from /proc/interrupts.
fn timer_interrupts(cpu: usize) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/interrupts").ok()?;
    let line = text.lines().find(|l| l.trim_start().starts_with("LOC:"))?;
    line.split_whitespace().nth(1 + cpu)?.parse().ok()
}

/// Run [`PlatformReport`]'s loop: calibrate the workload to `target_ns`, then time `ns.len()`
/// iterations.
fn run_platform(target_ns: u64, dt_s: f64, cpu: Option<usize>, ns: &mut [u32]) -> PlatformReport {
    // Calibrate: the median of 2,000 iterations of 1,000 ops.
    let mut cal = vec![0u32; 2_000];
    for slot in cal.iter_mut() {
        let t0 = Instant::now();
        std::hint::black_box(platform_work(1_000));
        *slot = u32::try_from(t0.elapsed().as_nanos()).unwrap_or(u32::MAX);
    }
    let per_1000 = StepNs::from_samples(&mut cal).median.max(1);
    let work_ops = (target_ns.saturating_mul(1_000) / per_1000).max(1);
    let irq0 = cpu.and_then(timer_interrupts);
    let start = Instant::now();
    for slot in ns.iter_mut() {
        let t0 = Instant::now();
        std::hint::black_box(platform_work(work_ops));
        *slot = u32::try_from(t0.elapsed().as_nanos()).unwrap_or(u32::MAX);
    }
    let wall = start.elapsed().as_secs_f64();
    let irq1 = cpu.and_then(timer_interrupts);
    let dt_ns = dt_s * 1e9;
    let deadline_misses = ns.iter().filter(|&&t| f64::from(t) > dt_ns).count() as u64;
    let over_5pct_dt = ns.iter().filter(|&&t| f64::from(t) > 0.05 * dt_ns).count() as u64;
    let histogram_log2 = log2_histogram(ns);
    PlatformReport {
        work_ops,
        step_ns: StepNs::from_samples(ns),
        deadline_misses,
        over_5pct_dt,
        timer_interrupts_per_s: match (irq0, irq1) {
            (Some(a), Some(b)) if wall > 0.0 => Some(b.saturating_sub(a) as f64 / wall),
            _ => None,
        },
        histogram_log2,
    }
}

/// One case with one solver, on a twin of any size.
fn run_case(
    cfg: &Config,
    case: &'static str,
    eccentricity_mm: f64,
    perturb: bool,
    args: &StepBenchOptions,
    counting: bool,
    ns: &mut [u32],
) -> anyhow::Result<(CaseReport, usize, f64)> {
    let mut twin = AnyTwin::new(cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let d = Drive {
        omega: rpm_to_rad_s(cfg.operation.surface_rpm),
        w0: kn_to_n(cfg.operation.wob_kn),
        tool_on: cfg.tool.enabled,
    };
    let dt = twin.dt();
    let warm_steps = (args.warmup / dt).round().max(0.0) as u64;
    let mut sweeps = vec![0u64; cfg.sim.max_sweeps as usize + 1];
    macro_rules! go {
        ($t:expr) => {{
            let t = &mut **$t;
            if perturb {
                push_into_wall(t);
            }
            warm(t, d, warm_steps);
            timed(t, d, ns, &mut sweeps)
        }};
    }
    let facts = match &mut twin {
        AnyTwin::E32(t) => go!(t),
        AnyTwin::E64(t) => go!(t),
        AnyTwin::E128(t) => go!(t),
        AnyTwin::E256(t) => go!(t),
    };
    let dt_ns = dt * 1e9;
    let deadline_misses = ns.iter().filter(|&&x| f64::from(x) > dt_ns).count() as u64;
    let over_5pct_dt = ns.iter().filter(|&&x| f64::from(x) > 0.05 * dt_ns).count() as u64;
    let histogram_log2 = log2_histogram(ns);
    let step_ns = StepNs::from_samples(ns);
    let total: u64 = sweeps.iter().sum();
    let mut acc = 0;
    let median = sweeps
        .iter()
        .position(|&c| {
            acc += c;
            acc * 2 >= total
        })
        .unwrap_or(0) as u32;
    let max = sweeps.iter().rposition(|&c| c > 0).unwrap_or(0) as u32;
    let steps = ns.len() as u64;
    Ok((
        CaseReport {
            case,
            solver: solver_name(cfg.sim.solver),
            eccentricity_mm,
            steps,
            real_time_factor: steps as f64 * dt / facts.wall.as_secs_f64().max(1e-12),
            real_time_factor_median: dt_ns / (step_ns.median.max(1) as f64),
            step_ns,
            deadline_misses,
            over_5pct_dt,
            sweeps: SweepStats {
                median,
                max,
                histogram: sweeps,
            },
            unconverged_steps: facts.unconverged,
            contact_steps: facts.contact,
            allocations: counting.then_some(facts.allocations),
            histogram_log2,
        },
        twin.size_bytes(),
        twin.courant(),
    ))
}

/// Push the node at the top of the BHA (or the middle node) 1 mm past its wall clearance, moving
/// outward, so the contact case starts with an impact and the lateral chain is live.
fn push_into_wall<const N: usize>(twin: &mut Twin<N>) {
    let m = twin.model();
    let i = m.bha_top.unwrap_or(N / 2).min(N - 2);
    let r = m.wall[i].map_or(0.01, |w| w.clearance + 1e-3);
    twin.perturb_lateral(i, [r, 0.0], [0.5, 0.0]);
}

/// Log-2 buckets over the non-empty range of `ns`.
fn log2_histogram(ns: &[u32]) -> Vec<Bucket> {
    let mut counts = [0u64; 33];
    for &x in ns {
        counts[(32 - x.max(1).leading_zeros() - 1) as usize] += 1;
    }
    let lo = counts.iter().position(|&c| c > 0).unwrap_or(0);
    let hi = counts.iter().rposition(|&c| c > 0).unwrap_or(0);
    (lo..=hi)
        .map(|b| Bucket {
            lo_ns: 1u64 << b,
            count: counts[b],
        })
        .collect()
}

/// Build the benchmark's configuration from the arguments.
fn bench_config(args: &StepBenchOptions) -> anyhow::Result<(Config, String)> {
    let (mut cfg, origin) = config_file::load(args.config.as_deref())?;
    cfg.sim.elements = args.elements;
    if let Some(dt) = args.dt {
        cfg.sim.dt_s = dt;
    }
    if let Some(s) = args.solver {
        cfg.sim.solver = s;
    }
    cfg.tool.enabled = args.tool;
    cfg.validate().map_err(|error| ConfigFileError::Invalid {
        origin: format!("{origin} + command line"),
        error,
    })?;
    crate::twin_any::check_compiled(cfg.sim.elements)
        .map_err(|e| anyhow::anyhow!("--elements: {e}"))?;
    if !(args.eccentricity_mm.is_finite() && args.eccentricity_mm >= 0.0) {
        anyhow::bail!("--eccentricity-mm must be finite and >= 0");
    }
    Ok((cfg, origin))
}

/// Run the step benchmark (see the module docs). Runs on its own thread with a large stack
/// (twins are built on the stack before they are boxed), pinned to `args.cpu` if given.
pub fn run_step_bench(args: &StepBenchOptions) -> anyhow::Result<StepBenchReport> {
    let (cfg, _origin) = bench_config(args)?;
    if args.steps == 0 {
        anyhow::bail!("--steps must be at least 1");
    }
    let steps = usize::try_from(args.steps)?;
    let args = args.clone();
    std::thread::Builder::new()
        .name("bench-step".into())
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || -> anyhow::Result<StepBenchReport> {
            if let Some(c) = args.cpu {
                crate::sys::pin_to_cpu(c).map_err(|e| anyhow::anyhow!("--cpu {c}: {e}"))?;
            }
            let load_before = crate::sys::load_average();
            let counting = counting_allocator_installed();
            let mut ns = vec![0u32; steps];
            let primary = cfg.sim.solver;
            let other = match primary {
                Solver::Direct => Solver::NodeIteration,
                Solver::NodeIteration => Solver::Direct,
            };
            let mut contact_cfg = cfg.clone();
            for s in contact_cfg.string.sections.iter_mut() {
                if s.kind.is_bha() {
                    s.eccentricity_mm = args.eccentricity_mm;
                }
            }
            let mut plan: Vec<(&'static str, &Config, f64, bool)> =
                vec![("paper", &cfg, 0.0, false)];
            if !args.no_contact {
                plan.push(("contact", &contact_cfg, args.eccentricity_mm, true));
            }
            let (mut cases, mut state_bytes, mut courant) = (Vec::new(), 0, 0.0);
            for &(name, c, ecc, perturb) in &plan {
                for solver in [primary, other] {
                    let mut c = c.clone();
                    c.sim.solver = solver;
                    let (r, sb, co) = run_case(&c, name, ecc, perturb, &args, counting, &mut ns)?;
                    (state_bytes, courant) = (sb, co);
                    cases.push(r);
                }
            }
            let ratios = plan
                .iter()
                .filter_map(|&(name, ..)| {
                    let get = |s: &str| cases.iter().find(|c| c.case == name && c.solver == s);
                    let (ni, di) = (get("node_iteration")?, get("direct")?);
                    let q = |a: u64, b: u64| a as f64 / (b.max(1) as f64);
                    Some(Ratio {
                        case: name,
                        median: q(ni.step_ns.median, di.step_ns.median),
                        p99: q(ni.step_ns.p99, di.step_ns.p99),
                        max: q(ni.step_ns.max, di.step_ns.max),
                    })
                })
                .collect();
            let p = cases[0].clone();
            let platform = run_platform(p.step_ns.median, cfg.sim.dt_s, args.cpu, &mut ns);
            Ok(StepBenchReport {
                elements: cfg.sim.elements as usize,
                dt_s: cfg.sim.dt_s,
                steps: args.steps,
                solver: solver_name(primary),
                tool: cfg.tool.enabled,
                courant,
                real_time_factor: p.real_time_factor,
                real_time_factor_median: p.real_time_factor_median,
                step_ns: p.step_ns,
                deadline_misses: p.deadline_misses,
                sweeps: p.sweeps,
                allocations: p.allocations,
                state_bytes,
                warmup_s: args.warmup,
                cpu: args.cpu,
                load_before,
                load_after: crate::sys::load_average(),
                cases,
                ratios,
                platform,
            })
        })?
        .join()
        .map_err(|_| anyhow::anyhow!("benchmark thread panicked"))?
}

// -------------------------------------------------------------------------------------------
// The IPC benchmark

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

/// Measure the IPC round trip for busy-poll and spin-then-block.
pub fn run_ipc_bench(args: &IpcBenchOptions) -> anyhow::Result<IpcBenchReport> {
    let load_before = crate::sys::load_average();
    let short = (args.samples / 10).max(100);
    let mut strategies = Vec::new();
    for (name, w, spin) in [
        ("busy_poll", WaitStrategy::BusyPoll, None),
        (
            "spin_then_block",
            WaitStrategy::SpinThenBlock {
                spin: Duration::from_micros(args.spin_us),
            },
            Some(args.spin_us),
        ),
    ] {
        let t = Instant::now();
        ipc::measure_round_trip(short, w)?;
        let t_short = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let s = ipc::measure_round_trip(args.samples, w)?;
        let t_long = t.elapsed().as_secs_f64();
        let extra = args.samples.saturating_sub(short) as f64;
        let samples_per_s = if t_long > t_short && extra > 0.0 {
            extra / (t_long - t_short)
        } else {
            args.samples as f64 / t_long.max(1e-12)
        };
        strategies.push(IpcStrategyReport {
            strategy: name,
            spin_us: spin,
            n: s.n,
            p50_ns: s.p50,
            p99_ns: s.p99,
            p999_ns: s.p999,
            max_ns: s.max,
            samples_per_s,
        });
    }
    Ok(IpcBenchReport {
        strategies,
        load_before,
        load_after: crate::sys::load_average(),
    })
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

    /// The JSON report carries every key the issue names, for every case, plus the platform
    /// baseline, and its counts add up.
    #[test]
    fn step_report_has_the_issue_keys_and_adds_up() {
        let args = StepBenchOptions {
            elements: 32,
            steps: 2_000,
            warmup: 0.1,
            ..StepBenchOptions::default()
        };
        let r = run_step_bench(&args).expect("bench runs");
        let j = serde_json::to_value(&r).expect("serialises");
        for k in [
            "elements",
            "dt_s",
            "steps",
            "real_time_factor",
            "deadline_misses",
            "allocations",
            "platform",
        ] {
            assert!(j.get(k).is_some(), "key {k} missing");
        }
        for k in ["min", "median", "p99", "p999", "p9999", "max"] {
            assert!(j["step_ns"][k].is_u64(), "step_ns.{k} missing");
            assert!(j["platform"]["step_ns"][k].is_u64(), "platform.step_ns.{k}");
        }
        for k in ["median", "max"] {
            assert!(j["sweeps"][k].is_u64(), "sweeps.{k} missing");
        }
        assert_eq!(r.cases.len(), 4, "paper and contact, both solvers");
        for c in &r.cases {
            let s = &c.step_ns;
            assert!(s.min <= s.median && s.median <= s.p99 && s.p99 <= s.max);
            assert_eq!(c.sweeps.histogram.iter().sum::<u64>(), 2_000);
            assert_eq!(c.histogram_log2.iter().map(|b| b.count).sum::<u64>(), 2_000);
            assert!(c.deadline_misses <= c.over_5pct_dt);
        }
        // The contact case has wall contact; the vertical paper case never does.
        for c in &r.cases {
            assert_eq!(
                c.contact_steps > 0,
                c.case == "contact",
                "{} {}",
                c.case,
                c.solver
            );
        }
        let p = &r.platform;
        assert!(p.work_ops >= 1 && p.deadline_misses <= p.over_5pct_dt);
        assert_eq!(p.histogram_log2.iter().map(|b| b.count).sum::<u64>(), 2_000);
    }

    #[test]
    fn log2_buckets_cover_the_range() {
        let h = log2_histogram(&[1, 3, 1000, 1023, 1024, 0]);
        assert_eq!(h.first().map(|b| b.lo_ns), Some(1));
        assert_eq!(h.last().map(|b| (b.lo_ns, b.count)), Some((1024, 1)));
        assert_eq!(h.iter().map(|b| b.count).sum::<u64>(), 6);
        assert_eq!(h.iter().find(|b| b.lo_ns == 512).map(|b| b.count), Some(2));
    }
}

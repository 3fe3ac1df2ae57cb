//! The platform's own tail under the step benchmark: the same timed loop around a fixed
//! arithmetic workload calibrated to the kernel's median step, and the timer-interrupt rate of
//! the pinned CPU (`/proc/interrupts`), so the kernel's tail can be told from the platform's.

use std::time::Instant;

use super::*;

/// The fixed workload of [`PlatformReport`]: `ops` dependent multiply-adds.
#[inline(never)]
pub(super) fn platform_work(ops: u64) -> f64 {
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
pub(super) fn timer_interrupts(cpu: usize) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/interrupts").ok()?;
    let line = text.lines().find(|l| l.trim_start().starts_with("LOC:"))?;
    line.split_whitespace().nth(1 + cpu)?.parse().ok()
}

/// Run [`PlatformReport`]'s loop: calibrate the workload to `target_ns`, then time `ns.len()`
/// iterations.
pub(super) fn run_platform(
    target_ns: u64,
    dt_s: f64,
    cpu: Option<usize>,
    ns: &mut [u32],
) -> PlatformReport {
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

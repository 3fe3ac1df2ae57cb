//! `drilltwin kernel`: the kernel-runner process — [`crate::link::kernel_end::run_kernel`] with the real
//! twin ([`AnyTwin`]) as its [`Stepper`].
//!
//! Each host session's configuration blob is postcard-decoded into a
//! [`drilltwin_shared::Config`], validated, and a twin of its `sim.elements` is built (on the
//! runner thread, which has a [`TWIN_STACK_BYTES`] stack). Estimates are published every
//! `round(1 / (sim.output_hz · dt))` steps unless `--publish-every` overrides it. With
//! `--config FILE` the runner is *locked* to that configuration: a host sending another one is
//! rejected (the host reports it and exits with an error).
//!
//! SIGINT/SIGTERM stop the runner cleanly (it announces its shutdown to the host); pinning and
//! SCHED_FIFO requests that the system refuses are warnings, not errors.

use std::sync::atomic::AtomicBool;

use anyhow::Context;
use drilltwin_shared::Config;
use drilltwin_shared::config::fnv1a64;

use crate::link::kernel_end::{KernelOptions, KernelReport, RunnerError, run_kernel};
use crate::link::stepper::{Stepper, TwinStepper, decode_config};
use crate::link::transport::{self as ipc, IpcOptions, WaitStrategy};
use crate::twin_any::TWIN_STACK_BYTES;
use drilltwin_shared::Interpolation;

/// Options of `drilltwin kernel`.
#[derive(Debug, Clone)]
pub struct KernelCmd {
    /// IPC instance.
    pub instance: String,
    /// Lock to this configuration (hash of its blob), if given.
    pub locked: Option<(Config, u64)>,
    /// Pin to a CPU.
    pub cpu: Option<usize>,
    /// SCHED_FIFO priority.
    pub fifo: Option<i32>,
    /// Wait strategy.
    pub wait: WaitStrategy,
    /// Between-sample input.
    pub interpolation: Interpolation,
    /// Publish interval override.
    pub publish_every: Option<u32>,
    /// Gap that re-anchors the grid, s.
    pub max_gap_s: f64,
}

/// Run the kernel until SIGINT/SIGTERM (or `stop`). Returns its report.
pub fn run(cmd: &KernelCmd, stop: &'static AtomicBool) -> anyhow::Result<KernelReport> {
    let mut opts = KernelOptions::default()
        .ipc(IpcOptions::new(cmd.instance.clone()).wait(cmd.wait))
        .interpolation(cmd.interpolation)
        .max_gap_s(cmd.max_gap_s);
    opts.publish_override = cmd.publish_every;
    let (cpu, fifo) = (cmd.cpu, cmd.fifo);
    let locked = cmd.locked.clone();
    let handle = std::thread::Builder::new()
        .name("kernel-runner".into())
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || {
            let mut factory = move |blob: &[u8]| -> Result<Box<dyn Stepper>, String> {
                let cfg = decode_config(blob)?;
                if let Some((_, hash)) = &locked
                    && fnv1a64(blob) != *hash
                {
                    return Err(format!(
                        "configuration {:016x} differs from the kernel's --config ({hash:016x})",
                        fnv1a64(blob)
                    ));
                }
                let st = TwinStepper::new(&cfg)?;
                log::info!(
                    "twin: {} elements, dt {} s, publish every {} steps",
                    st.twin().elements(),
                    st.twin().dt(),
                    st.publish_every().unwrap_or(1)
                );
                Ok(Box::new(st))
            };
            // Pin / prioritise this (the runner) thread here rather than in run_kernel, so the
            // outcome is reported at start, not only in the final report.
            let warnings = realtime_at_start(cpu, fifo);
            let mut r = run_kernel(&opts, &mut factory, stop)?;
            r.realtime_warnings = warnings;
            Ok::<_, RunnerError>(r)
        })
        .context("cannot start the kernel thread")?;
    let report = handle
        .join()
        .map_err(|_| anyhow::anyhow!("kernel thread panicked"))??;
    Ok(report)
}

/// Apply `--cpu` / `--fifo` to the calling thread and print what is in effect (checked with
/// `sched_getaffinity` / `sched_getscheduler`) or the warning; the kernel continues either way.
pub fn realtime_at_start(cpu: Option<usize>, fifo: Option<i32>) -> Vec<String> {
    let warnings = crate::sys::apply_realtime(cpu, fifo);
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    if let Some(c) = cpu
        && !warnings.iter().any(|w| w.contains("pin"))
    {
        eprintln!(
            "realtime: runner thread pinned to CPU {c}{}",
            if crate::sys::pinned_only_to(c) {
                ""
            } else {
                " (NOT confirmed by sched_getaffinity)"
            }
        );
    }
    if let Some(p) = fifo
        && !warnings.iter().any(|w| w.contains("SCHED_FIFO"))
    {
        eprintln!(
            "realtime: runner thread under SCHED_FIFO priority {p}{}",
            if crate::sys::is_fifo() {
                ""
            } else {
                " (NOT confirmed by sched_getscheduler)"
            }
        );
    }
    warnings
}

/// A one-line summary of a kernel report.
pub fn summary_line(r: &KernelReport) -> String {
    let consumed: u64 = r.sessions.iter().map(|s| s.consumed).sum();
    let dropped: u64 = r.sessions.iter().map(|s| s.dropped).sum();
    let steps: u64 = r.sessions.iter().map(|s| s.resample.steps).sum();
    let est: u64 = r.sessions.iter().map(|s| s.estimates).sum();
    let rejected: u64 = r.sessions.iter().map(|s| s.resample.rejected).sum();
    format!(
        "kernel {:016x}: {} session(s), consumed {consumed}, dropped {dropped}, rejected {rejected}, steps {steps}, estimates {est}, host timeouts {}, configs rejected {}, stale nodes cleaned {}/{}",
        r.instance,
        r.sessions.len(),
        r.host_timeouts,
        r.configs_rejected,
        r.cleanup.removed,
        r.cleanup.dead
    )
}

/// Install the stop handler (SIGINT/SIGTERM).
pub fn stop_flag() -> anyhow::Result<&'static AtomicBool> {
    Ok(ipc::install_stop_signal_handler()?)
}

//! `drilltwin kernel`: the kernel-runner process — [`crate::link::kernel_end::run_kernel`] with
//! the real twin as its stepper ([`crate::link::stepper::twin_factory`]).
//!
//! Each host session's configuration blob is decoded, validated and built into a twin of its
//! `sim.elements` on the runner thread, which has a [`TWIN_STACK_BYTES`] stack. Estimates are
//! published every `round(1 / (sim.output_hz · dt))` steps unless `--publish-every` overrides
//! it. With `--config FILE` the runner is *locked* to that configuration: a host sending
//! another one is rejected (the host reports it and exits with an error).
//!
//! One kernel per instance: a second `drilltwin kernel --instance X` refuses to start and names
//! the first one's pid ([`KernelLock`]); a second host on a busy kernel is refused too (see
//! [`crate::link::kernel_end`]).
//!
//! SIGINT/SIGTERM stop the runner cleanly (it announces its shutdown to the host); pinning and
//! SCHED_FIFO requests that the system refuses are warnings, not errors ([`crate::sys`]).

use std::path::PathBuf;

use anyhow::Context;
use drilltwin_shared::Interpolation;
use drilltwin_shared::config::fnv1a64;

use super::args::{self, WaitArg};
use crate::config_file;
use crate::link::instance::KernelLock;
use crate::link::kernel_end::{KernelOptions, RunnerError, run_kernel};
use crate::link::stepper::{encode_config, twin_factory};
use crate::link::transport::{IpcOptions, install_stop_signal_handler, iox_config};
use crate::resample::DEFAULT_MAX_GAP_S;
use crate::twin_any::TWIN_STACK_BYTES;

/// Arguments of `drilltwin kernel`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Accept only this configuration (hosts sending another are rejected).
    #[arg(long)]
    config: Option<PathBuf>,
    /// IPC instance name (host and kernel must agree).
    #[arg(long, default_value = "default")]
    instance: String,
    /// Pin the runner thread to this CPU (a warning if not permitted).
    #[arg(long)]
    cpu: Option<usize>,
    /// Run under SCHED_FIFO at this priority (a warning if not permitted).
    #[arg(long)]
    fifo: Option<i32>,
    #[command(flatten)]
    wait: WaitArg,
    /// Between-sample input.
    #[arg(long, value_parser = args::interpolation(), default_value = "linear")]
    interp: Interpolation,
    /// Publish every N steps (default: from sim.output_hz of the host's configuration).
    #[arg(long)]
    publish_every: Option<u32>,
}

/// Run the kernel until SIGINT/SIGTERM.
pub fn run(a: Args) -> anyhow::Result<()> {
    let locked = match &a.config {
        Some(p) => {
            let (cfg, _) = config_file::load_compiled(Some(p))?;
            Some(fnv1a64(&encode_config(&cfg)?))
        }
        None => None,
    };
    // A valid instance name, and this process its only kernel (until it exits, however).
    iox_config(&a.instance)?;
    let _lock = KernelLock::acquire(&a.instance)?;
    let stop = install_stop_signal_handler()?;
    eprintln!(
        "kernel: instance {:?}, pid {}",
        a.instance,
        std::process::id()
    );
    let mut opts = KernelOptions::default()
        .ipc(IpcOptions::new(a.instance.clone()).wait(a.wait.strategy()))
        .interpolation(a.interp)
        .max_gap_s(DEFAULT_MAX_GAP_S);
    opts.publish_override = a.publish_every;
    let (cpu, fifo) = (a.cpu, a.fifo);
    let handle = std::thread::Builder::new()
        .name("kernel-runner".into())
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || {
            let mut factory = twin_factory(locked);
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
    eprintln!("{}", report.summary());
    Ok(())
}

/// Apply `--cpu` / `--fifo` to the calling thread and print what is in effect (checked with
/// `sched_getaffinity` / `sched_getscheduler`) or the warning; the kernel continues either way.
fn realtime_at_start(cpu: Option<usize>, fifo: Option<i32>) -> Vec<String> {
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

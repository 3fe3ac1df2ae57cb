//! The `drilltwin` binary as processes: the live link between real `kernel` and `host`
//! processes ([`live_processes`]: throughput, kill -9, signals, recordings, replay), fault
//! injection and the accounting ([`live_faults`]), `run` / `synth` / WITS0 / `export`
//! ([`live_tools`]), `simulate` plus the command line's error paths ([`simulate_cli`]), and
//! `tnd` (outputs, overlay fit, error paths: [`tnd_cli`]), and the estimator out of reach on
//! the live line and in the summary ([`estimator_reach`]).
//! One test binary; each file is a module.

#[path = "../procs/mod.rs"]
mod procs;

mod estimator_reach;
mod live_faults;
mod live_processes;
mod live_tools;
mod simulate_cli;
mod tnd_cli;

//! The `drilltwin` binary as processes: the live link between real `kernel` and `host`
//! processes ([`live_processes`]: throughput, kill -9, signals, recordings, replay), fault
//! injection and the accounting ([`live_faults`]), `run` / `synth` / WITS0 / `export`
//! ([`live_tools`]), `simulate` plus the command line's error paths ([`simulate_cli`]), and
//! `tnd` (outputs, overlay fit, error paths: [`tnd_cli`]), `replay` as a CI gate
//! ([`replay_cli`]).
//! Inputs that cannot drive the twin are refused loudly ([`host_input`]); one kernel per
//! instance, one host per kernel, a clean /dev/shm ([`instance_cli`]); what `run`'s truth is
//! ([`run_cli`]); completions, `--version`, `--help` examples, `-v`/`-q` ([`cli_docs`]); the
//! estimator out of reach on the live line and in the summary ([`estimator_reach`]); WITS0
//! as rigs run it: units, reconnect, next client, replay and tool warnings ([`wits0_rig`]);
//! the estimates back to the rig: a WITS0 client reading them back, the live view in a headless
//! browser ([`rig_out`]).
//! One test binary; each file is a module.

#[path = "../procs/mod.rs"]
mod procs;

mod cli_docs;
mod estimator_reach;
mod host_input;
mod instance_cli;
mod live_faults;
mod live_processes;
mod live_tools;
mod replay_cli;
mod rig_out;
mod run_cli;
mod simulate_cli;
mod tnd_cli;
mod wits0_rig;

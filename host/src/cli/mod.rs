//! The `drilltwin` command line: [`Cli`] parses the arguments, [`run`] hands each command to its
//! file in one line. A command file holds the command's arguments (clap) and its `run`: it uses
//! the library and the shared flags of `cli/args.rs`, never another command file, and the library
//! never uses `cli`.
//!
//! * `drilltwin config` — print the full default configuration as commented TOML (`cli/config.rs`);
//! * `drilltwin simulate` — the paper's case end to end (conventional vs composite BHA):
//!   time series, summary, the paper's figures and the side-by-side table (`cli/simulate.rs`);
//! * `drilltwin run` — the live soft sensor on a built-in synthetic rig stream: a kernel child
//!   process (restarted if it dies) plus the host (`cli/run.rs`);
//! * `drilltwin kernel` — the kernel-runner process (`cli/kernel.rs`);
//! * `drilltwin host` — stream a CSV file or a WITS0 feed to a kernel (`cli/host.rs`);
//! * `drilltwin synth` — write a synthetic rig stream with its truth (`cli/synth.rs`);
//! * `drilltwin replay` / `drilltwin export` — re-run or export a recording (`cli/replay.rs`,
//!   `cli/export.rs`);
//! * `drilltwin evaluate` — estimator vs open loop against synthetic truth (`cli/evaluate.rs`);
//! * `drilltwin bench step|ipc` — step-time distribution (both solvers, paper + contact case) and
//!   IPC round trip (`cli/bench.rs`);
//! * `drilltwin tnd` — static soft-string torque and drag over the configured survey: the
//!   broomstick chart, CSV, overlay friction fit (`cli/tnd.rs`).
//!
//! Exit codes: 0 success, 2 bad configuration or arguments, 1 any other failure.

use clap::{Parser, Subcommand};

use crate::config_file::ConfigFileError;

mod args;
mod bench;
mod config;
mod evaluate;
mod export;
mod host;
mod kernel;
mod replay;
mod run;
mod simulate;
mod synth;
mod tnd;

/// drilltwin — an onboard digital twin of a rotating drill string.
#[derive(Debug, Parser)]
#[command(name = "drilltwin", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the full default configuration (the paper's case) as commented TOML.
    Config,
    /// Benchmarks: per-step timing of the kernel (`bench step`) and the IPC round trip (`bench ipc`).
    Bench {
        /// Which benchmark.
        #[command(subcommand)]
        what: bench::BenchCommand,
    },
    /// Simulate the paper's case: conventional vs composite BHA, plots, summary, table.
    Simulate(simulate::Args),
    /// Run the live soft sensor on a built-in synthetic rig stream of the configured well:
    /// kernel child process + host, as fast as possible; prints a summary.
    Run(run::Args),
    /// The kernel runner: owns one twin (built from the configuration the host sends), steps it
    /// on rig time and publishes estimates over iceoryx2. Ends on SIGINT/SIGTERM.
    Kernel(kernel::Args),
    /// Stream surface data to a kernel and write its estimates.
    Host(host::Args),
    /// Write a synthetic rig stream (truth twin + sensor noise) with the true downhole channels.
    Synth(synth::Args),
    /// Measure the online estimator against truth twins with hidden parameters (and open loop).
    Evaluate(evaluate::Args),
    /// Re-run a recording and compare against its estimates.
    Replay(replay::Args),
    /// Export a recording's estimates.
    Export(export::Args),
    /// Torque and drag (soft string, static) over the configured survey, hole and string: hook
    /// load and surface torque vs bit depth for a list of friction factors (broomstick chart,
    /// CSV); `--overlay` fits the friction factor to measured hook loads.
    Tnd(tnd::Args),
}

/// Run the command line; returns the process exit code.
pub fn main() -> i32 {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<ConfigFileError>().is_some() {
                2
            } else {
                1
            }
        }
    }
}

/// Execute a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config => config::run(),
        Command::Bench { what } => bench::run(what),
        Command::Simulate(a) => simulate::run(a),
        Command::Run(a) => run::run(a),
        Command::Kernel(a) => kernel::run(a),
        Command::Host(a) => host::run(a),
        Command::Synth(a) => synth::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Replay(a) => replay::run(a),
        Command::Export(a) => export::run(a),
        Command::Tnd(a) => tnd::run(a),
    }
}

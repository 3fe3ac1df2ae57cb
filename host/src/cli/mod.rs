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
//!   broomstick chart, CSV, overlay friction fit (`cli/tnd.rs`);
//! * `drilltwin completions bash|zsh|fish|…` — a shell completion script (clap_complete),
//!   written here from [`Cli`] itself.
//!
//! Global flags: `-v` (info), `-vv` (debug), `-vvv` (trace), `-q` (errors only) set the log
//! level; without them `RUST_LOG` does (default `warn`). `--version` names the git commit and
//! the build profile (`host/build.rs`). `--help` ends with examples.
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

/// The version line: the package version, the git commit and the build profile.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (git ",
    env!("DRILLTWIN_GIT_HASH"),
    ", ",
    env!("DRILLTWIN_BUILD_PROFILE"),
    ")"
);

/// Examples at the end of `drilltwin --help`.
const EXAMPLES: &str = "\
Examples:
  drilltwin simulate --duration 30 --out sim         the paper's case, figures and table
  drilltwin run --duration 60                        soft sensor on a synthetic rig stream
  drilltwin kernel --instance rig1 &                 the kernel process, then a host:
  drilltwin host --instance rig1 --input rig.csv --out est.csv --record s.rec
  drilltwin replay s.rec                             re-run a recording; exit 1 if it differs
  drilltwin export --csv s.rec > est.csv             a recording's estimates as CSV
  drilltwin export --csv --inputs s.rec > in.csv     its inputs, in columns `host --input` reads
  drilltwin completions bash > ~/.local/share/bash-completion/completions/drilltwin

Logging: -v info, -vv debug, -vvv trace, -q errors only; without them RUST_LOG (default warn),
e.g. RUST_LOG=debug prints every input problem of a CSV file.";

/// Examples at the end of `drilltwin host --help`.
const HOST_EXAMPLES: &str = "\
Examples:
  drilltwin kernel --instance rig1 &
  drilltwin host --instance rig1 --input rig.csv --out est.csv --pace max
  drilltwin host --instance rig1 --input edr_time_log.las --mapping rig.toml --pace max
  drilltwin host --instance rig1 --input wits0:tcp://10.0.0.5:5000 --wits-units fps --record live.rec
  cat feed.wits | drilltwin host --instance rig1 --input wits0:- --rate-hz 1

A CSV file needs a time column (`t_s` in seconds, or `time` with ISO 8601 date-times) and a
surface-speed column with its unit (e.g. `rpm (rpm)`); a file without one, or without a usable
row, is refused. The first 10 input problems (line, column, value) are printed as warnings.
LAS 2.0 and WITSML 1.4.1 time logs are read the same way, curve by curve (`MNEM [UNIT]`);
the format comes from the extension (.las, .xml) or the content, or `--format`.";

/// drilltwin — an onboard digital twin of a rotating drill string.
#[derive(Debug, Parser)]
#[command(name = "drilltwin", version = VERSION, about, after_help = EXAMPLES)]
pub struct Cli {
    /// More log output: -v info, -vv debug, -vvv trace (overrides RUST_LOG).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Log errors only (overrides RUST_LOG; `host --quiet` hides the live line).
    #[arg(short = 'q', global = true, conflicts_with = "verbose")]
    pub quiet_log: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// The log filter the flags ask for (`None`: `RUST_LOG`, default `warn`).
    pub fn log_filter(&self) -> Option<&'static str> {
        match (self.quiet_log, self.verbose) {
            (true, _) => Some("error"),
            (false, 0) => None,
            (false, 1) => Some("info"),
            (false, 2) => Some("debug"),
            (false, _) => Some("trace"),
        }
    }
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
    #[command(after_help = HOST_EXAMPLES)]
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
    /// Print a shell completion script, e.g. `drilltwin completions bash >
    /// ~/.local/share/bash-completion/completions/drilltwin`, or for zsh into a directory of
    /// `$fpath` as `_drilltwin`, or for fish into `~/.config/fish/completions/drilltwin.fish`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

/// Run the command line; returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match cli.log_filter() {
        Some(level) => env_logger::Builder::new().parse_filters(level).init(),
        None => env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
            .init(),
    }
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
        Command::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "drilltwin",
                &mut std::io::stdout(),
            );
            Ok(())
        }
    }
}

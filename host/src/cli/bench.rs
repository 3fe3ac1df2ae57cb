//! `drilltwin bench step|ipc`: the kernel step-time benchmark and the IPC round trip
//! ([`crate::bench`]); prints the text report or one JSON object.

use std::path::PathBuf;

use clap::{Subcommand, ValueEnum};
use drilltwin_shared::config::Solver;

use super::args::choice;
use crate::bench::{IpcBenchOptions, StepBenchOptions, run_ipc_bench, run_step_bench, solver_name};

/// `drilltwin bench …` subcommands.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Time every kernel step of the paper case (and a contact case), both solvers side by side.
    Step(StepArgs),
    /// Host → kernel runner → host round-trip latency over iceoryx2 for each wait strategy.
    Ipc(IpcArgs),
}

/// On / off switch on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// The solvers by name ([`solver_name`]).
const SOLVERS: [Solver; 2] = [Solver::Direct, Solver::NodeIteration];

/// Arguments of `drilltwin bench step`.
#[derive(Debug, Clone, clap::Args)]
pub struct StepArgs {
    /// Number of elements: 32, 64, 128 or 256.
    #[arg(long, default_value_t = 128)]
    elements: u32,
    /// Timed steps per case and solver.
    #[arg(long, default_value_t = 1_000_000)]
    steps: u64,
    /// Primary solver (the top-level figures); the other one is always run as the comparison.
    /// Default: the configuration's `sim.solver`.
    #[arg(long, value_parser = choice(&SOLVERS, solver_name, |s| match s {
        Solver::Direct => "Block-tridiagonal direct solve (MODEL.md §8.4)",
        Solver::NodeIteration => "The paper's node iteration (MODEL.md §8)",
    }))]
    solver: Option<Solver>,
    /// Time step, s (overrides sim.dt_s).
    #[arg(long)]
    dt: Option<f64>,
    /// Impact tool on or off (tool.enabled and the tool channel of the input).
    #[arg(long, value_enum, default_value = "on")]
    tool: OnOff,
    /// Pin the benchmark thread to this CPU (sched_setaffinity).
    #[arg(long)]
    cpu: Option<usize>,
    /// Print one JSON object on stdout instead of the text report.
    #[arg(long)]
    json: bool,
    /// Configuration file (TOML); default: the embedded paper case.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Simulated time stepped before timing starts, s.
    #[arg(long, default_value_t = 2.0)]
    warmup: f64,
    /// Eccentricity of every BHA section in the contact case, mm.
    #[arg(long, default_value_t = 20.0)]
    eccentricity_mm: f64,
    /// Skip the contact case (only the configured case, both solvers).
    #[arg(long)]
    no_contact: bool,
}

/// Arguments of `drilltwin bench ipc`.
#[derive(Debug, Clone, clap::Args)]
pub struct IpcArgs {
    /// Round trips measured per wait strategy (after 1,000 warm-up round trips).
    #[arg(long, default_value_t = 100_000)]
    samples: usize,
    /// Spin time of the spin-then-block strategy, µs.
    #[arg(long, default_value_t = 200)]
    spin_us: u64,
    /// Print one JSON object on stdout instead of the text report.
    #[arg(long)]
    json: bool,
}

/// Run a benchmark and print its report (text or JSON) on stdout.
pub fn run(cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Step(a) => {
            let r = run_step_bench(&StepBenchOptions {
                elements: a.elements,
                steps: a.steps,
                solver: a.solver,
                dt: a.dt,
                tool: a.tool == OnOff::On,
                cpu: a.cpu,
                config: a.config,
                warmup: a.warmup,
                eccentricity_mm: a.eccentricity_mm,
                no_contact: a.no_contact,
            })?;
            print(&r, a.json)?;
        }
        BenchCommand::Ipc(a) => {
            let r = run_ipc_bench(&IpcBenchOptions {
                samples: a.samples,
                spin_us: a.spin_us,
            })?;
            print(&r, a.json)?;
        }
    }
    Ok(())
}

/// Print a report as one JSON object or as its text form.
fn print<R: serde::Serialize + std::fmt::Display>(r: &R, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(r)?);
    } else {
        print!("{r}");
    }
    Ok(())
}

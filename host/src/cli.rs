//! The `drilltwin` command line.
//!
//! * `drilltwin config` — print the full default configuration as commented TOML;
//! * `drilltwin simulate` — the paper's case end to end (conventional vs composite BHA):
//!   time series, summary, the paper's figures and the side-by-side table.
//!
//! Exit codes: 0 success, 2 bad configuration or arguments, 1 any other failure.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use crate::config_file::{self, Bha, ConfigFileError};
use crate::simulate::{SimulateOptions, simulate, table};

/// drilltwin — an onboard digital twin of a rotating drill string.
#[derive(Debug, Parser)]
#[command(name = "drilltwin", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Which BHAs `simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BhaChoice {
    /// Conventional BHA only.
    Conventional,
    /// Composite (impact tool) BHA only.
    Composite,
    /// Both, side by side.
    Both,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print the full default configuration (the paper's case) as commented TOML.
    Config,
    /// Simulate the paper's case: conventional vs composite BHA, plots, summary, table.
    Simulate {
        /// Configuration file (TOML); keys it leaves out take the embedded defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Which BHA(s) to run.
        #[arg(long, value_enum, default_value = "both")]
        bha: BhaChoice,
        /// Simulated duration, s (overrides sim.duration_s).
        #[arg(long)]
        duration: Option<f64>,
        /// Time step, s (overrides sim.dt_s).
        #[arg(long)]
        dt: Option<f64>,
        /// Number of elements: 32, 64, 128 or 256 (overrides sim.elements).
        #[arg(long)]
        elements: Option<u32>,
        /// Output folder.
        #[arg(long, default_value = "./drilltwin-out")]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Do not draw the PNG figures.
        #[arg(long)]
        no_plots: bool,
    },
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
        Command::Config => {
            print!("{}", config_file::DEFAULT_TOML);
            Ok(())
        }
        Command::Simulate {
            config,
            bha,
            duration,
            dt,
            elements,
            out,
            quiet,
            no_plots,
        } => {
            let (mut cfg, origin) = config_file::load(config.as_deref())?;
            if let Some(d) = duration {
                cfg.sim.duration_s = d;
            }
            if let Some(d) = dt {
                cfg.sim.dt_s = d;
            }
            if let Some(n) = elements {
                cfg.sim.elements = n;
            }
            cfg.validate().map_err(|error| ConfigFileError::Invalid {
                origin: format!("{origin} + command line"),
                error,
            })?;
            if !drilltwin_shared::config::COMPILED_ELEMENTS.contains(&cfg.sim.elements) {
                return Err(ConfigFileError::Invalid {
                    origin: origin.clone(),
                    error: drilltwin_shared::ConfigError::OutOfRange {
                        key: drilltwin_shared::config::Key {
                            path: "sim.elements (compiled sizes: 32, 64, 128, 256)",
                            section: None,
                        },
                        value: cfg.sim.elements as f64,
                        min: 32.0,
                        max: 256.0,
                    },
                }
                .into());
            }
            let bhas = match bha {
                BhaChoice::Conventional => vec![Bha::Conventional],
                BhaChoice::Composite => vec![Bha::Composite],
                BhaChoice::Both => vec![Bha::Conventional, Bha::Composite],
            };
            let runs = simulate(
                &cfg,
                &origin,
                &SimulateOptions {
                    bhas,
                    out: out.clone(),
                    quiet,
                    no_plots,
                },
            )?;
            println!("{}", table(&runs));
            for r in &runs {
                let f = &r.facts;
                println!(
                    "{}: {} elements, dt {} s, {} steps, {} solver, real-time factor {:.1}, sweeps median {} max {}, unconverged steps {}",
                    r.bha.name(),
                    f.elements,
                    f.dt_s,
                    f.steps,
                    f.solver,
                    f.real_time_factor,
                    f.median_sweeps,
                    f.max_sweeps,
                    f.unconverged_steps
                );
            }
            println!("outputs in {}", out.display());
            Ok(())
        }
    }
}

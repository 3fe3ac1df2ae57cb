//! `drilltwin simulate`: the paper's case end to end, in-process ([`crate::simulate`]), with the
//! command line's overrides of the configuration; prints the side-by-side table with the paper
//! ([`crate::study::paper::table`]) and the run facts.

use std::path::PathBuf;

use clap::ValueEnum;

use super::args::ConfigArg;
use crate::config_file::{Bha, ConfigFileError};
use crate::simulate::{EstimateInput, SimulateOptions, simulate};

/// Arguments of `drilltwin simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArg,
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
    /// Drive the twin from a synthetic rig stream (truth twin with hidden parameters drawn
    /// from --seed, sensor noise at --rate-hz); the twin corrects itself from the measured
    /// torque and hook load unless estimator.enabled = false. Writes truth.csv beside
    /// timeseries.csv.
    #[arg(long)]
    estimate: bool,
    /// `--estimate`: sample rate of the synthetic stream, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// `--estimate`: seed of the hidden parameters and the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Which BHAs `simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BhaChoice {
    /// Conventional BHA only.
    Conventional,
    /// Composite (impact tool) BHA only.
    Composite,
    /// Both, side by side.
    Both,
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (mut cfg, origin) = a.config.load()?;
    if let Some(d) = a.duration {
        cfg.sim.duration_s = d;
    }
    if let Some(d) = a.dt {
        cfg.sim.dt_s = d;
    }
    if let Some(n) = a.elements {
        cfg.sim.elements = n;
    }
    cfg.validate().map_err(|error| ConfigFileError::Invalid {
        origin: format!("{origin} + command line"),
        error,
    })?;
    crate::twin_any::check_compiled(cfg.sim.elements).map_err(|error| {
        ConfigFileError::NotCompiled {
            origin: format!("{origin} + command line"),
            error,
        }
    })?;
    let bhas = match a.bha {
        BhaChoice::Conventional => vec![Bha::Conventional],
        BhaChoice::Composite => vec![Bha::Composite],
        BhaChoice::Both => vec![Bha::Conventional, Bha::Composite],
    };
    let runs = simulate(
        &cfg,
        &origin,
        &SimulateOptions {
            bhas,
            out: a.out.clone(),
            quiet: a.quiet,
            no_plots: a.no_plots,
            estimate: a.estimate.then_some(EstimateInput {
                rate_hz: a.rate_hz,
                seed: a.seed,
            }),
        },
    )?;
    let summaries: Vec<_> = runs.iter().map(|r| (r.bha, &r.summary)).collect();
    println!("{}", crate::study::paper::table(&summaries));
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
    println!("outputs in {}", a.out.display());
    Ok(())
}

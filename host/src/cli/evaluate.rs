//! `drilltwin evaluate`: the online estimator against truth twins with hidden parameters, and
//! the open-loop twin ([`crate::study::evaluate`]); prints the table, optionally writes JSON.

use std::path::PathBuf;

use anyhow::Context;

use super::args::ConfigArg;
use crate::study::drives::{DriveOptions, drive_cases, drive_table};
use crate::study::evaluate::{EvalOptions, cases, evaluate, table};

/// Arguments of `drilltwin evaluate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArg,
    /// Cases with hidden-parameter draws (odd cases with the impact tool).
    #[arg(long, default_value_t = 8)]
    cases: usize,
    /// Skip the three model-mismatch cases.
    #[arg(long)]
    no_mismatch: bool,
    /// Seed of case 0 (evaluation: 1; the defaults were calibrated on 1000).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Simulated time per case, s.
    #[arg(long, default_value_t = 120.0)]
    duration: f64,
    /// Convergence window excluded from the figures, s.
    #[arg(long, default_value_t = 30.0)]
    converge: f64,
    /// Elements of the estimating twins (and of the truth unless mismatched).
    #[arg(long, default_value_t = 64)]
    elements: u32,
    /// Time step of all twins, s.
    #[arg(long, default_value_t = 1e-3)]
    dt: f64,
    /// Input rates, Hz (comma separated; each must divide 100).
    #[arg(long, value_delimiter = ',', default_value = "100,1")]
    rates: Vec<f64>,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Also write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write each case's time series (truth, estimator, open loop) as CSV into this folder.
    #[arg(long)]
    dump: Option<PathBuf>,
    /// Against truth of another model family instead of the truth twins: the drilltwin-truth
    /// simulator with the paper's or the depth-of-cut bit law against twins with either law,
    /// and one case out of reach (docs/estimation.md, "Across model families").
    #[arg(long)]
    family: bool,
    /// Instead: the top drive at 1 Hz (stiff PI, soft torque) and the mud motor against the
    /// truth crate's (another model family), the twin's top drive as a machine and its motor
    /// against the kinematic / motorless twin (`study::drives`).
    #[arg(long)]
    drives: bool,
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (cfg, _) = a.config.load_compiled()?;
    if a.drives {
        let o = DriveOptions {
            duration_s: a.duration,
            converge_s: a.converge,
            elements: a.elements,
            dt_s: a.dt,
            seed: a.seed,
            dump: a.dump.clone(),
        };
        let t0 = std::time::Instant::now();
        let r = drive_cases(&cfg, &o)?;
        println!("{}", drive_table(&r));
        println!(
            "drive cases: {} s each ({} s convergence), {} elements, dt {} s, seed {}, {:.0} s wall",
            o.duration_s,
            o.converge_s,
            o.elements,
            o.dt_s,
            o.seed,
            t0.elapsed().as_secs_f64()
        );
        if let Some(p) = a.json {
            std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
        return Ok(());
    }
    let o = EvalOptions {
        cases: a.cases,
        mismatch: !a.no_mismatch,
        seed: a.seed,
        duration_s: a.duration,
        converge_s: a.converge,
        elements: a.elements,
        dt_s: a.dt,
        rates_hz: a.rates,
        threads: a.threads,
        dump: a.dump,
        family: a.family,
    };
    let t0 = std::time::Instant::now();
    let r = evaluate(&cfg, &o)?;
    println!("{}", table(&r));
    println!(
        "{} cases × {} rates, {} s each ({} s convergence), {} elements, dt {} s, {:.0} s wall",
        cases(&o).len(),
        o.rates_hz.len(),
        o.duration_s,
        o.converge_s,
        o.elements,
        o.dt_s,
        t0.elapsed().as_secs_f64()
    );
    if let Some(p) = a.json {
        std::fs::write(&p, serde_json::to_string_pretty(&r)?)
            .with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}

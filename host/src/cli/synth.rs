//! `drilltwin synth`: write a synthetic rig stream (CSV or WITS0, [`crate::source::synth`]) to a
//! file or stdout; for WITS0 into a file, its truth goes to `FILE.truth.csv`. With
//! `--scenario rig-day` (or a scenario file) it writes a rig's day instead
//! ([`crate::source::rigday`]: every rig channel and the truth, CSV).

use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::Context;

use super::args::{ConfigArg, choice};
use crate::source::synth::{self, Format, Hidden, SynthOptions};

/// Arguments of `drilltwin synth`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArg,
    /// Output format.
    #[arg(long, default_value = "csv", value_parser = choice(&Format::ALL, Format::name, |f| match f {
        Format::Csv => "CSV (the ingest writer's columns + the truth columns)",
        Format::Wits0 => "WITS0 record-01 metric frames (surface channels only; the truth goes to a side file)",
    }))]
    format: Format,
    /// Output file (default: stdout). For WITS0 the truth goes to FILE.truth.csv.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Sample rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// Rig time, s (default: sim.duration_s).
    #[arg(long)]
    duration: Option<f64>,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Relative perturbation of the truth twin's bit-rock parameters.
    #[arg(long, default_value_t = 0.0)]
    perturb: f64,
    /// Also draw hidden truth parameters from the seed (issue 6 ranges: μ_c, μ_s, γ,
    /// damping, WOB offset; printed to stderr).
    #[arg(long)]
    hidden: bool,
    /// What to synthesise: `steady` (the twin as truth at the configured operating point), `rig-day`
    /// (stands drilled with connections, a WOB and an RPM step, a pump-off, a short trip; the
    /// truth simulator of another model family; CSV with every rig channel and the scripted
    /// state; default length one day's program, with --duration the day repeated), or a
    /// scenario file (TOML, a `[rig_day]` table overriding the rig-day defaults).
    #[arg(long, default_value = "steady")]
    scenario: String,
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (cfg, _) = a.config.load_compiled()?;
    if a.scenario != "steady" {
        return rig_day(&a, &cfg);
    }
    let hidden = a.hidden.then(|| Hidden::draw(a.seed));
    if let Some(h) = &hidden {
        eprintln!("synth: hidden truth parameters {h:?}");
    }
    let o = SynthOptions {
        rate_hz: a.rate_hz,
        duration_s: a.duration.unwrap_or(cfg.sim.duration_s),
        seed: a.seed,
        perturb: a.perturb,
        hidden,
    };
    let create = |p: &std::path::Path| {
        std::fs::File::create(p)
            .map(BufWriter::new)
            .with_context(|| format!("cannot create {}", p.display()))
    };
    let s = match &a.out {
        Some(p) => {
            let mut f = create(p)?;
            let mut truth = match a.format {
                Format::Wits0 => Some(create(&p.with_extension("truth.csv"))?),
                Format::Csv => None,
            };
            synth::write(
                &cfg,
                &o,
                a.format,
                &mut f,
                truth.as_mut().map(|t| t as &mut dyn Write),
            )?
        }
        None => {
            let mut so = std::io::stdout().lock();
            synth::write(&cfg, &o, a.format, &mut so, None)?
        }
    };
    eprintln!("synth: {} samples", s.samples);
    Ok(())
}

/// `--scenario rig-day` or a scenario file.
fn rig_day(a: &Args, cfg: &drilltwin_shared::Config) -> anyhow::Result<()> {
    use crate::source::rigday::{self, RigDayScenario};
    let sc = if a.scenario == "rig-day" {
        RigDayScenario::default()
    } else {
        let p = std::path::Path::new(&a.scenario);
        let text = std::fs::read_to_string(p).with_context(|| {
            format!(
                "--scenario {}: not `steady`, `rig-day` or a readable scenario file",
                a.scenario
            )
        })?;
        RigDayScenario::from_toml_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
    };
    anyhow::ensure!(
        a.format == Format::Csv,
        "--scenario {}: the rig day is written as CSV only (every rig channel and its truth columns)",
        a.scenario
    );
    anyhow::ensure!(
        !a.hidden && a.perturb == 0.0,
        "--hidden and --perturb act on the steady twin-as-truth stream; the rig day's truth is the truth simulator"
    );
    let n = match &a.out {
        Some(p) => {
            let mut f = std::fs::File::create(p)
                .map(BufWriter::new)
                .with_context(|| format!("cannot create {}", p.display()))?;
            let n = rigday::write_csv(cfg, &sc, a.rate_hz, a.duration, a.seed, &mut f)?;
            f.flush()?;
            n
        }
        None => {
            let mut so = BufWriter::new(std::io::stdout().lock());
            let n = rigday::write_csv(cfg, &sc, a.rate_hz, a.duration, a.seed, &mut so)?;
            so.flush()?;
            n
        }
    };
    eprintln!(
        "synth: rig day, {n} samples ({:.0} s of rig time at {} Hz)",
        n.saturating_sub(1) as f64 / a.rate_hz,
        a.rate_hz
    );
    // The CSV has no place for the block weight: say what reading it back needs.
    eprintln!(
        "synth: the hook load includes the block ({} kN) and the depths are block-derived: read \
         it back with [rig] block_weight_kn = {} and correct_stretch = true",
        sc.block_weight_kn, sc.block_weight_kn
    );
    Ok(())
}

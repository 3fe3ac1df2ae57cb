//! `drilltwin simulate`: the paper's case end to end, in-process — one twin per BHA stepped at the
//! fixed dt with the configured operating point, sampled at `output_hz`, then the time series,
//! the summary and the paper's figures (the side-by-side table: [`crate::study::paper`]).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use drilltwin_shared::config::Initial;
use drilltwin_shared::units::{kn_to_n, rpm_to_rad_s};
use drilltwin_shared::{Config, Health, SurfaceInput};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use crate::config_file::{Bha, bha_variant};
use crate::output::Row;
use crate::study::analysis::{BhaSummary, summarize};
use crate::study::plot::{Run, write_paper_figures};
use crate::twin_any::{AnyTwin, TWIN_STACK_BYTES};

/// Run facts of one BHA.
#[derive(Debug, Clone, Serialize)]
pub struct RunFacts {
    /// Elements.
    pub elements: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the stepping loop, s.
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// Largest sweeps/iterations in a step.
    pub max_sweeps: u32,
    /// Median sweeps/iterations per step.
    pub median_sweeps: u32,
    /// Steps that hit the sweep bound unconverged.
    pub unconverged_steps: u64,
    /// Largest axial Courant number of the mesh.
    pub courant: f64,
    /// Twin size in memory, bytes.
    pub twin_bytes: usize,
    /// Solver.
    pub solver: String,
}

/// One BHA's result.
#[derive(Debug, Clone)]
pub struct BhaRun {
    /// Which BHA.
    pub bha: Bha,
    /// Output samples.
    pub rows: Vec<Row>,
    /// Run facts.
    pub facts: RunFacts,
    /// Paper metrics.
    pub summary: BhaSummary,
}

/// Options of one `simulate` invocation (already merged with the config).
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// BHAs to run.
    pub bhas: Vec<Bha>,
    /// Output folder.
    pub out: PathBuf,
    /// No progress bar.
    pub quiet: bool,
    /// Skip the PNG figures.
    pub no_plots: bool,
    /// `--estimate`: drive each BHA's twin from a synthetic rig stream instead of the set-point
    /// (docs/estimation.md); `None`: the set-point run.
    pub estimate: Option<EstimateInput>,
}

/// The surface data of `simulate --estimate`: a truth twin of the same BHA with hidden
/// parameters drawn from `seed` ([`crate::source::synth::Hidden::draw`]), sampled with sensor noise at
/// `rate_hz`, fed to the twin through the runner's resampler. The twin corrects itself from the
/// measured torque and hook load if `estimator.enabled` (the open-loop baseline otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateInput {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Seed of the hidden parameters and the noise.
    pub seed: u64,
}

/// Step one BHA's twin through `cfg.sim.duration_s`.
pub fn run_bha(cfg: &Config, bha: Bha, bar: &ProgressBar) -> anyhow::Result<BhaRun> {
    run_bha_with(cfg, bha, bar, None).map(|(r, _)| r)
}

/// [`run_bha`], optionally driven by a synthetic rig stream (`simulate --estimate`); then also
/// returns the truth at the stream's samples.
pub fn run_bha_with(
    cfg: &Config,
    bha: Bha,
    bar: &ProgressBar,
    estimate: Option<EstimateInput>,
) -> anyhow::Result<(BhaRun, Vec<crate::source::synth::Truth>)> {
    let mut twin = AnyTwin::new(cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let mut truth = Vec::new();
    let mut feed = match estimate {
        Some(x) => {
            let so = crate::source::synth::SynthOptions {
                rate_hz: x.rate_hz,
                duration_s: cfg.sim.duration_s,
                seed: x.seed,
                perturb: 0.0,
                hidden: Some(crate::source::synth::Hidden::draw(x.seed)),
            };
            let mut stream = crate::source::synth::SynthStream::new(cfg, &so)?;
            let mut r = crate::resample::Resampler::new(
                twin.dt(),
                drilltwin_shared::Interpolation::Linear,
                crate::resample::DEFAULT_MAX_GAP_S,
            );
            let mut pending = std::collections::VecDeque::new();
            let mut buf = Vec::new();
            let truth = &mut truth;
            Some(std::iter::from_fn(move || {
                while pending.is_empty() {
                    let (sample, tr) = stream.next()?;
                    truth.push(tr);
                    buf.clear();
                    r.push(&sample, &mut buf);
                    pending.extend(buf.iter().copied());
                }
                pending.pop_front()
            }))
        }
        None => None,
    };
    let dt = twin.dt();
    let steps = (cfg.sim.duration_s / dt).round() as u64;
    let every = ((1.0 / (cfg.sim.output_hz * dt)).round() as u64).max(1);
    let omega = rpm_to_rad_s(cfg.operation.surface_rpm);
    let w0 = kn_to_n(cfg.operation.wob_kn);
    let spin = cfg.sim.spinup_s;
    let ramp = matches!(cfg.sim.initial, Initial::Rest) && spin > 0.0;
    let tool_on = bha == Bha::Composite;
    let mut rows = Vec::with_capacity((steps / every + 2) as usize);
    rows.push(Row::from_estimate(&twin.estimate()));
    let mut hist = vec![0u64; cfg.sim.max_sweeps as usize + 1];
    let mut unconverged = 0u64;
    bar.set_length(steps);
    let t0 = Instant::now();
    let mut last_draw = Instant::now();
    for k in 1..=steps {
        let t = k as f64 * dt;
        let speed = if ramp {
            omega * (t / spin).min(1.0)
        } else {
            omega
        };
        let input = match feed.as_mut() {
            Some(f) => match f.next() {
                Some(u) => u,
                None => break,
            },
            None => SurfaceInput::new(t, speed, w0, tool_on),
        };
        let e = twin.step(&input);
        let slot = (e.sweeps as usize).min(hist.len() - 1);
        hist[slot] += 1;
        if e.health.has(Health::NOT_CONVERGED) {
            unconverged += 1;
        }
        if k % every == 0 {
            rows.push(Row::from_estimate(&e));
        }
        if k % 2048 == 0 && last_draw.elapsed().as_millis() >= 100 {
            last_draw = Instant::now();
            let wall = t0.elapsed().as_secs_f64();
            bar.set_position(k);
            bar.set_message(format!(
                "{t:7.2}/{:.1} s simulated, RTF {:5.2}",
                cfg.sim.duration_s,
                t / wall.max(1e-9)
            ));
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    bar.finish_with_message(format!(
        "{:.1} s simulated in {wall:.1} s",
        steps as f64 * dt
    ));
    let total: u64 = hist.iter().sum();
    let median = {
        let mut acc = 0;
        hist.iter().position(|&c| {
            acc += c;
            acc * 2 >= total
        })
    };
    let facts = RunFacts {
        elements: twin.elements(),
        dt_s: dt,
        steps,
        simulated_s: steps as f64 * dt,
        wall_time_s: wall,
        real_time_factor: steps as f64 * dt / wall.max(1e-12),
        max_sweeps: hist.iter().rposition(|&c| c > 0).unwrap_or(0) as u32,
        median_sweeps: median.unwrap_or(0) as u32,
        unconverged_steps: unconverged,
        courant: twin.courant(),
        twin_bytes: twin.size_bytes(),
        solver: format!("{:?}", cfg.sim.solver),
    };
    let summary = summarize(&rows, 0.0);
    drop(feed);
    Ok((
        BhaRun {
            bha,
            rows,
            facts,
            summary,
        },
        truth,
    ))
}

#[derive(Serialize)]
struct SummaryFile<'a> {
    tool_version: &'static str,
    config_origin: &'a str,
    config_hash: String,
    bha: serde_json::Map<String, serde_json::Value>,
}

/// Run the simulation for every requested BHA (in parallel threads) and write all outputs.
pub fn simulate(cfg: &Config, origin: &str, opts: &SimulateOptions) -> anyhow::Result<Vec<BhaRun>> {
    let mut variants = Vec::new();
    for &b in &opts.bhas {
        variants.push((b, bha_variant(cfg, b, origin)?));
    }
    let multi = MultiProgress::with_draw_target(if opts.quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    });
    let style = ProgressStyle::with_template("{prefix:>12} [{bar:30}] {msg}  ETA {eta}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    let mut handles = Vec::new();
    let estimate = opts.estimate;
    for (b, c) in variants {
        let bar = multi.add(ProgressBar::new(1));
        bar.set_style(style.clone());
        bar.set_prefix(b.name());
        let h = std::thread::Builder::new()
            .name(format!("simulate-{}", b.name()))
            .stack_size(TWIN_STACK_BYTES)
            .spawn(move || run_bha_with(&c, b, &bar, estimate))
            .context("cannot spawn simulation thread")?;
        handles.push(h);
    }
    let mut runs = Vec::new();
    let mut truths = Vec::new();
    for h in handles {
        let (r, t) = h
            .join()
            .map_err(|_| anyhow::anyhow!("simulation thread panicked"))??;
        runs.push(r);
        truths.push(t);
    }
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("cannot create {}", opts.out.display()))?;
    for (r, t) in runs.iter().zip(&truths) {
        let dir = opts.out.join(r.bha.name());
        crate::output::csv::write_timeseries(&dir, &r.rows)?;
        if opts.estimate.is_some() {
            crate::output::csv::write_truth(&dir, t)?;
        }
    }
    let mut bha = serde_json::Map::new();
    for r in &runs {
        bha.insert(
            r.bha.name().into(),
            serde_json::json!({ "summary": r.summary, "run": r.facts }),
        );
    }
    let file = SummaryFile {
        tool_version: env!("CARGO_PKG_VERSION"),
        config_origin: origin,
        config_hash: cfg
            .hash64()
            .map(|h| format!("{h:016x}"))
            .unwrap_or_default(),
        bha,
    };
    let mut f = std::fs::File::create(opts.out.join("summary.json"))
        .context("cannot write summary.json")?;
    f.write_all(serde_json::to_string_pretty(&file)?.as_bytes())?;
    if !opts.no_plots {
        let plot_runs: Vec<Run<'_>> = runs
            .iter()
            .map(|r| Run {
                label: r.bha.name(),
                rows: &r.rows,
            })
            .collect();
        write_paper_figures(&opts.out, &plot_runs)?;
    }
    Ok(runs)
}

//! The `drilltwin` command line.
//!
//! * `drilltwin config` — print the full default configuration as commented TOML;
//! * `drilltwin simulate` — the paper's case end to end (conventional vs composite BHA):
//!   time series, summary, the paper's figures and the side-by-side table;
//! * `drilltwin run` — the live soft sensor on a built-in synthetic rig stream: a kernel child
//!   process (restarted if it dies) plus the host ([`crate::run_cmd`]);
//! * `drilltwin kernel` — the kernel-runner process ([`crate::kernel_cmd`]);
//! * `drilltwin host` — stream a CSV file or a WITS0 feed to a kernel ([`crate::host_cmd`],
//!   [`crate::sources`]);
//! * `drilltwin synth` — write a synthetic rig stream with its truth ([`crate::synth`]);
//! * `drilltwin replay` / `drilltwin export` — re-run or export a recording ([`crate::replay`]);
//! * `drilltwin evaluate` — estimator vs open loop against synthetic truth ([`crate::evaluate`]);
//! * `drilltwin bench step|ipc` — step-time distribution (both solvers, paper + contact case) and
//!   IPC round trip ([`crate::bench`]).
//!
//! Exit codes: 0 success, 2 bad configuration or arguments, 1 any other failure.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

use std::time::Duration;

use anyhow::Context;
use drilltwin_shared::config::fnv1a64;

use crate::config_file::{self, Bha, ConfigFileError};
use crate::host_cmd::{self, HostCmd};
use crate::kernel_cmd::{self, KernelCmd};
use crate::link::host_end::FlowControl;
use crate::link::transport::WaitStrategy;
use crate::record;
use crate::run_cmd::{self, RunCmd};
use crate::simulate::{SimulateOptions, simulate, table};
use crate::source::synth::{self, SynthOptions};
use crate::source::{self, Pace, SourceSpec};
use drilltwin_shared::Interpolation;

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

/// How the IPC loops wait when idle (`--wait`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WaitChoice {
    /// Busy-poll (lowest latency, burns a core).
    Busy,
    /// Spin 200 µs, then block on the wake-up event (default).
    Spin,
}

impl WaitChoice {
    fn strategy(self) -> WaitStrategy {
        match self {
            WaitChoice::Busy => WaitStrategy::BusyPoll,
            WaitChoice::Spin => WaitStrategy::default(),
        }
    }
    fn arg(self) -> &'static str {
        match self {
            WaitChoice::Busy => "busy",
            WaitChoice::Spin => "spin",
        }
    }
}

/// Between-sample input of the kernel (`--interp`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum InterpChoice {
    /// Linear between samples (default).
    Linear,
    /// Zero-order hold.
    Hold,
}

impl From<InterpChoice> for Interpolation {
    fn from(c: InterpChoice) -> Self {
        match c {
            InterpChoice::Linear => Interpolation::Linear,
            InterpChoice::Hold => Interpolation::Hold,
        }
    }
}

/// `--flow` of `drilltwin host`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlowArg(pub FlowControl);

impl std::str::FromStr for FlowArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "overwrite" {
            return Ok(FlowArg(FlowControl::Overwrite));
        }
        s.strip_prefix("credit:")
            .and_then(|n| n.parse::<usize>().ok())
            .filter(|n| (1..=crate::link::transport::SAMPLE_BUFFER / 2).contains(n))
            .map(|window| FlowArg(FlowControl::Credit { window }))
            .ok_or_else(|| {
                format!(
                    "bad --flow {s:?}: use credit:N with N in 1..={} or overwrite",
                    crate::link::transport::SAMPLE_BUFFER / 2
                )
            })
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
        what: crate::bench::BenchCommand,
    },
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
    },
    /// Run the live soft sensor on a built-in synthetic rig stream of the configured well:
    /// kernel child process + host, as fast as possible; prints a summary.
    Run {
        /// Configuration file (TOML); default: the embedded paper's case.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Rig time to stream, s.
        #[arg(long, default_value_t = 60.0)]
        duration: f64,
        /// Output folder (estimates.csv, session.rec, truth.csv).
        #[arg(long, default_value = "./drilltwin-run")]
        out: PathBuf,
        /// Sample rate of the synthetic stream, Hz.
        #[arg(long, default_value_t = 100.0)]
        rate_hz: f64,
        /// Noise seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Relative perturbation of the truth twin's bit-rock parameters.
        #[arg(long, default_value_t = 0.0)]
        perturb: f64,
        /// Wait strategy of both processes.
        #[arg(long, value_enum, default_value = "spin")]
        wait: WaitChoice,
    },
    /// The kernel runner: owns one twin (built from the configuration the host sends), steps it
    /// on rig time and publishes estimates over iceoryx2. Ends on SIGINT/SIGTERM.
    Kernel {
        /// Accept only this configuration (hosts sending another are rejected).
        #[arg(long)]
        config: Option<PathBuf>,
        /// IPC instance name (host and kernel must agree).
        #[arg(long, default_value = "default")]
        instance: String,
        /// Pin the runner thread to this CPU (a warning if not permitted).
        #[arg(long)]
        cpu: Option<usize>,
        /// Run under SCHED_FIFO at this priority (a warning if not permitted).
        #[arg(long)]
        fifo: Option<i32>,
        /// Idle wait strategy.
        #[arg(long, value_enum, default_value = "spin")]
        wait: WaitChoice,
        /// Between-sample input.
        #[arg(long, value_enum, default_value = "linear")]
        interp: InterpChoice,
        /// Publish every N steps (default: from sim.output_hz of the host's configuration).
        #[arg(long)]
        publish_every: Option<u32>,
    },
    /// Stream surface data to a kernel and write its estimates.
    Host {
        /// FILE.csv | wits0:tcp://HOST:PORT | wits0:listen://ADDR:PORT | wits0:- (stdin).
        #[arg(long)]
        input: SourceSpec,
        /// Configuration file (TOML) sent to the kernel; default: the embedded paper's case.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Estimates CSV (display units).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Recording file.
        #[arg(long)]
        record: Option<PathBuf>,
        /// File replay pace: rig | xN | max.
        #[arg(long, default_value = "rig")]
        pace: Pace,
        /// WITS0: stamp frame k at k / R s (default: the receive clock).
        #[arg(long)]
        rate_hz: Option<f64>,
        /// IPC instance name.
        #[arg(long, default_value = "default")]
        instance: String,
        /// Idle wait strategy.
        #[arg(long, value_enum, default_value = "spin")]
        wait: WaitChoice,
        /// Give up if no kernel serves the session within this many seconds (0: wait forever).
        #[arg(long, default_value_t = 10.0)]
        connect_timeout: f64,
        /// No live line.
        #[arg(long)]
        quiet: bool,
        /// WITS0 over TCP: send the Pason handshake / keep-alive frame `&&␍␊0111-9999␍␊!!␍␊`
        /// on connect and every this many seconds (0: never). Pason EDRs send nothing without it;
        /// other servers ignore it (item 0111 with the null value -9999).
        #[arg(long, default_value_t = crate::source::wits0_link::DEFAULT_KEEPALIVE_S)]
        wits_keepalive: f64,
        /// Flow control: `credit:N` (at most N samples unacknowledged, 1..=128; default
        /// credit:64) or `overwrite` (never wait; overwritten samples are counted as dropped).
        #[arg(long, default_value = "credit:64", hide = true)]
        flow: FlowArg,
        /// Testing aid: inject faults into the input ([`crate::source::faulty`] spec, e.g.
        /// `seed=1,drop=0.01,dup=0.01`).
        #[arg(long, hide = true)]
        inject_faults: Option<crate::source::faulty::FaultSpec>,
    },
    /// Write a synthetic rig stream (truth twin + sensor noise) with the true downhole channels.
    Synth {
        /// Configuration file (TOML); default: the embedded paper's case.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Output format.
        #[arg(long, value_enum, default_value = "csv")]
        format: synth::Format,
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
    },
    /// Measure the online estimator against truth twins with hidden parameters (and open loop).
    Evaluate {
        /// Configuration file (TOML); default: the embedded paper's case.
        #[arg(long)]
        config: Option<PathBuf>,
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
    },
    /// Re-run a recording and compare against its estimates.
    Replay {
        /// The recording.
        rec: PathBuf,
        /// In-process (Resampler + twin) instead of a kernel process.
        #[arg(long)]
        inproc: bool,
        /// Between-sample input (default: the recorded kernel's, from the recording header;
        /// linear for recordings without it).
        #[arg(long, value_enum)]
        interp: Option<InterpChoice>,
        /// Publish interval in steps (default: the recorded kernel's; for recordings without
        /// it, from the configuration).
        #[arg(long)]
        publish_every: Option<u32>,
    },
    /// Export a recording's estimates.
    Export {
        /// The recording.
        rec: PathBuf,
        /// CSV (the only format).
        #[arg(long, required = true)]
        csv: bool,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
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
        Command::Bench { what } => crate::bench::main(what),
        Command::Simulate {
            config,
            bha,
            duration,
            dt,
            elements,
            out,
            quiet,
            no_plots,
            estimate,
            rate_hz,
            seed,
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
            crate::twin_any::check_compiled(cfg.sim.elements).map_err(|error| {
                ConfigFileError::NotCompiled {
                    origin: format!("{origin} + command line"),
                    error,
                }
            })?;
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
                    estimate: estimate.then_some(crate::simulate::EstimateInput { rate_hz, seed }),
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
        Command::Run {
            config,
            duration,
            out,
            rate_hz,
            seed,
            perturb,
            wait,
        } => {
            let (cfg, _) = config_file::load_compiled(config.as_deref())?;
            let stop = kernel_cmd::stop_flag()?;
            run_cmd::run(
                &RunCmd {
                    config: cfg,
                    synth: SynthOptions {
                        rate_hz,
                        duration_s: duration,
                        seed,
                        perturb,
                        hidden: None,
                    },
                    out: Some(out),
                    wait: wait.strategy(),
                    wait_arg: wait.arg(),
                },
                stop,
            )
        }
        Command::Kernel {
            config,
            instance,
            cpu,
            fifo,
            wait,
            interp,
            publish_every,
        } => {
            let locked = match config {
                Some(p) => {
                    let (cfg, _) = config_file::load_compiled(Some(&p))?;
                    let blob = crate::link::stepper::encode_config(&cfg)?;
                    Some((cfg, fnv1a64(&blob)))
                }
                None => None,
            };
            let stop = kernel_cmd::stop_flag()?;
            let cmd = KernelCmd {
                instance,
                locked,
                cpu,
                fifo,
                wait: wait.strategy(),
                interpolation: interp.into(),
                publish_every,
                max_gap_s: crate::resample::DEFAULT_MAX_GAP_S,
            };
            eprintln!(
                "kernel: instance {:?}, pid {}",
                cmd.instance,
                std::process::id()
            );
            let r = kernel_cmd::run(&cmd, stop)?;
            eprintln!("{}", kernel_cmd::summary_line(&r));
            Ok(())
        }
        Command::Host {
            input,
            config,
            out,
            record,
            pace,
            rate_hz,
            instance,
            wait,
            connect_timeout,
            quiet,
            wits_keepalive,
            flow,
            inject_faults,
        } => {
            let (cfg, _) = config_file::load_compiled(config.as_deref())?;
            let stop = kernel_cmd::stop_flag()?;
            anyhow::ensure!(
                wits_keepalive.is_finite() && wits_keepalive >= 0.0,
                "--wits-keepalive {wits_keepalive} must be a number of seconds ≥ 0"
            );
            let link = source::Wits0Link {
                keepalive: (wits_keepalive > 0.0).then(|| Duration::from_secs_f64(wits_keepalive)),
            };
            let mut src = source::open(&input, pace, rate_hz, link)?;
            let cmd = HostCmd {
                instance,
                config: cfg,
                out_csv: out,
                record,
                wait: wait.strategy(),
                connect_timeout: (connect_timeout > 0.0)
                    .then(|| Duration::from_secs_f64(connect_timeout)),
                live: !quiet,
                flow: flow.0,
            };
            let s = match inject_faults {
                Some(spec) => {
                    eprintln!("injecting faults: {spec:?}");
                    let mut faulty = crate::source::faulty::FaultySource::new(src, spec);
                    let mut s = host_cmd::run(&cmd, &mut faulty, &mut |_| {}, stop)?;
                    s.faults = Some(faulty.fault_stats());
                    s
                }
                None => host_cmd::run(&cmd, src.as_mut(), &mut |_| {}, stop)?,
            };
            eprintln!("{}", s.accounting());
            if s.report.unaccounted() != 0 {
                anyhow::bail!(
                    "{} samples unaccounted for (a bug): {}",
                    s.report.unaccounted(),
                    s.accounting()
                );
            }
            if let Some(e) = &s.record_error {
                anyhow::bail!(
                    "the recording is incomplete ({e}); its whole records up to the failure are readable"
                );
            }
            if s.report.stopped {
                eprintln!("stopped by signal");
            } else if s.faults.is_none() && cmd.flow != FlowControl::Overwrite && !s.all_accounted()
            {
                anyhow::bail!("not every sample/estimate is accounted for");
            }
            Ok(())
        }
        Command::Synth {
            config,
            format,
            out,
            rate_hz,
            duration,
            seed,
            perturb,
            hidden,
        } => {
            let (cfg, _) = config_file::load_compiled(config.as_deref())?;
            let hidden = hidden.then(|| synth::Hidden::draw(seed));
            if let Some(h) = &hidden {
                eprintln!("synth: hidden truth parameters {h:?}");
            }
            let o = SynthOptions {
                rate_hz,
                duration_s: duration.unwrap_or(cfg.sim.duration_s),
                seed,
                perturb,
                hidden,
            };
            let s = match &out {
                Some(p) => {
                    let mut f = std::io::BufWriter::new(
                        std::fs::File::create(p)
                            .with_context(|| format!("cannot create {}", p.display()))?,
                    );
                    let mut truth = match format {
                        synth::Format::Wits0 => {
                            let tp = p.with_extension("truth.csv");
                            Some(std::io::BufWriter::new(
                                std::fs::File::create(&tp)
                                    .with_context(|| format!("cannot create {}", tp.display()))?,
                            ))
                        }
                        synth::Format::Csv => None,
                    };
                    synth::write(
                        &cfg,
                        &o,
                        format,
                        &mut f,
                        truth.as_mut().map(|t| t as &mut dyn std::io::Write),
                    )?
                }
                None => {
                    let mut so = std::io::stdout().lock();
                    synth::write(&cfg, &o, format, &mut so, None)?
                }
            };
            eprintln!("synth: {} samples", s.samples);
            Ok(())
        }
        Command::Evaluate {
            config,
            cases,
            no_mismatch,
            seed,
            duration,
            converge,
            elements,
            dt,
            rates,
            threads,
            json,
            dump,
        } => {
            let (cfg, _) = config_file::load_compiled(config.as_deref())?;
            let o = crate::evaluate::EvalOptions {
                cases,
                mismatch: !no_mismatch,
                seed,
                duration_s: duration,
                converge_s: converge,
                elements,
                dt_s: dt,
                rates_hz: rates,
                threads,
                dump,
            };
            let t0 = std::time::Instant::now();
            let r = crate::evaluate::evaluate(&cfg, &o)?;
            println!("{}", crate::evaluate::table(&r));
            println!(
                "{} cases × {} rates, {} s each ({} s convergence), {} elements, dt {} s, {:.0} s wall",
                crate::evaluate::cases(&o).len(),
                o.rates_hz.len(),
                o.duration_s,
                o.converge_s,
                o.elements,
                o.dt_s,
                t0.elapsed().as_secs_f64()
            );
            if let Some(p) = json {
                std::fs::write(&p, serde_json::to_string_pretty(&r)?)
                    .with_context(|| format!("cannot write {}", p.display()))?;
            }
            Ok(())
        }
        Command::Replay {
            rec,
            inproc,
            interp,
            publish_every,
        } => {
            let r = record::replay::replay(&rec, inproc, interp.map(Into::into), publish_every)?;
            println!("{}", r.summary());
            if !r.diff.identical() && r.caveats.is_empty() {
                anyhow::bail!("replay differs although version and configuration match");
            }
            Ok(())
        }
        Command::Export { rec, csv: _, out } => {
            let s = record::export(&rec, out.as_deref())?;
            eprintln!(
                "exported {} estimates ({} other records, {} bad){}",
                s.estimates,
                s.other_records,
                s.bad_records,
                if s.problems.is_empty() {
                    String::new()
                } else {
                    format!("; problems: {}", s.problems.join("; "))
                }
            );
            Ok(())
        }
    }
}

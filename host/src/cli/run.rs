//! `drilltwin run`: the whole soft sensor in one command, on a built-in synthetic rig stream.
//!
//! * The kernel runs as a **child process** (`<this executable> kernel --instance run-<pid>-…`,
//!   a unique iceoryx2 instance), kept alive by [`crate::link::supervisor::KernelSupervisor`]:
//!   if it dies (kill -9, crash) it is restarted, and the host reconnects and resends what was
//!   not acknowledged.
//! * The host streams the synthetic stream of the configured well (the paper's by default,
//!   [`crate::source::synth::SynthSource`]) as fast as the kernel consumes it through a host
//!   session ([`crate::session`]), writes `estimates.csv`, `session.rec` and `truth.csv` into
//!   `--out`, and finally prints the accounting and a truth-vs-estimate summary
//!   ([`crate::study::truth_compare`]).
//! * Ctrl-C / SIGTERM end both cleanly (the host announces its stop, the child gets SIGTERM).

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::Duration;

use anyhow::Context;

use super::args::{ConfigArg, WaitArg};
use crate::link::host_end::FlowControl;
use crate::link::supervisor::{KernelSupervisor, unique_instance};
use crate::link::transport::install_stop_signal_handler;
use crate::session::{self, SessionOptions};
use crate::source::synth::{self, SynthOptions, SynthSource};
use crate::study::truth_compare::TruthCompare;

/// Arguments of `drilltwin run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    config: ConfigArg,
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
    #[command(flatten)]
    wait: WaitArg,
}

/// Run it. Returns the process exit code's cause as an error.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (cfg, _) = a.config.load_compiled()?;
    let stop = install_stop_signal_handler()?;
    let so = SynthOptions {
        rate_hz: a.rate_hz,
        duration_s: a.duration,
        seed: a.seed,
        perturb: a.perturb,
        hidden: None,
    };
    let out = &a.out;
    let instance = unique_instance("run");
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut sup = KernelSupervisor::start(
        vec![
            "--instance".into(),
            instance.clone(),
            "--wait".into(),
            a.wait.value().into(),
        ],
        Some(stop),
    )?;
    let rx = synth::spawn(cfg.clone(), so.clone())?;
    let mut src = SynthSource::new(rx);
    let truth = src.truth();
    let rate = so.rate_hz;
    let cmp = Rc::new(RefCell::new(TruthCompare::default()));
    let c2 = cmp.clone();
    let t2 = truth.clone();
    let mut extra = move |e: &drilltwin_shared::wire::EstimateMsg| {
        c2.borrow_mut().push(&e.estimate, &t2.borrow(), rate);
    };
    let opts = SessionOptions {
        instance,
        config: cfg,
        out_csv: Some(out.join("estimates.csv")),
        record: Some(out.join("session.rec")),
        wait: a.wait.strategy(),
        connect_timeout: Some(Duration::from_secs(30)),
        live: true,
        flow: FlowControl::default(),
    };
    let result = session::run(&opts, &mut src, &mut extra, stop);
    let restarts = sup.restarts();
    sup.shutdown();
    let summary = result?;
    if let Some(e) = src.take_error() {
        return Err(e.context("synthetic stream failed"));
    }
    crate::output::csv::write_truth(out, &truth.borrow())?;
    println!("{}", summary.accounting());
    if let Some(e) = &summary.record_error {
        println!("recording incomplete: {e}");
    }
    println!("{}", cmp.borrow().summary());
    if let Some(r) = summary.reach.summary() {
        println!("{r}");
    }
    println!(
        "kernel restarts {restarts}; {} estimates; rig time {:.1} s in {:.1} s wall",
        summary.report.estimates, so.duration_s, summary.wall_s
    );
    println!(
        "outputs in {} (estimates.csv, session.rec, truth.csv)",
        out.display()
    );
    if summary.report.stopped {
        println!("stopped by signal");
    } else if !summary.all_accounted() {
        anyhow::bail!("accounting incomplete: {}", summary.accounting());
    }
    Ok(())
}

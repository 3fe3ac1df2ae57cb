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
//! * The truth is a twin of the same model with **hidden parameters** by default (`--truth
//!   hidden`: bit–rock friction, γ, damping and a WOB offset drawn from `--seed` in the ranges
//!   `evaluate` uses, [`Hidden::draw`]), so the summary measures the estimator against a rig it
//!   does not know exactly; `--truth same` makes the truth the estimating twin's own model and
//!   parameters, a self-consistency check. Both are said before streaming and in the summary.
//! * The kernel's iceoryx2 instance is private to the run; its files are removed from
//!   `/dev/shm` at the end ([`crate::link::instance::remove_instance_files`]).
//! * Ctrl-C / SIGTERM end both cleanly (the host announces its stop, the child gets SIGTERM).

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::Duration;

use anyhow::Context;

use super::args::{ConfigArg, WaitArg};
use crate::link::host_end::FlowControl;
use crate::link::instance::remove_instance_files;
use crate::link::supervisor::{KernelSupervisor, unique_instance};
use crate::link::transport::install_stop_signal_handler;
use crate::session::{self, SessionOptions};
use crate::source::synth::{self, Hidden, SynthOptions, SynthSource};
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
    /// Relative perturbation of the truth twin's bit-rock parameters (on top of `--truth`).
    #[arg(long, default_value_t = 0.0)]
    perturb: f64,
    /// What the truth twin is: `hidden` — the same model with hidden bit-rock friction, γ,
    /// damping and WOB offset drawn from `--seed` (as `evaluate`); `same` — the estimating
    /// twin's own model and parameters (a self-consistency check, not accuracy).
    #[arg(long, value_enum, default_value_t = TruthKind::Hidden)]
    truth: TruthKind,
    #[command(flatten)]
    wait: WaitArg,
}

/// `--truth` of `drilltwin run`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TruthKind {
    /// The same model with hidden parameters drawn from the seed.
    Hidden,
    /// The estimating twin's own model and parameters.
    Same,
}

/// One line that says what the truth is.
fn describe_truth(hidden: Option<&Hidden>, perturb: f64, seed: u64) -> String {
    let perturbed = if perturb > 0.0 {
        format!(
            ", bit-rock and rock parameters perturbed by up to ±{:.0} %",
            100.0 * perturb
        )
    } else {
        String::new()
    };
    match hidden {
        Some(h) => format!(
            "truth: the twin's model with hidden parameters (seed {seed}): mu_c {:.4}, mu_s {:.4}, gamma x{:.2}, damping x{:.2}, WOB offset {:+.1} %{perturbed}",
            h.mu_c,
            h.mu_s,
            h.gamma_scale,
            h.damping_scale,
            100.0 * h.wob_offset_rel
        ),
        None if perturb > 0.0 => format!("truth: the twin's model and parameters{perturbed}"),
        None => "truth: the estimating twin's own model and parameters (--truth same, --perturb 0): a self-consistency check, not accuracy".into(),
    }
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
        hidden: (a.truth == TruthKind::Hidden).then(|| Hidden::draw(a.seed)),
    };
    let truth_line = describe_truth(so.hidden.as_ref(), so.perturb, so.seed);
    eprintln!("{truth_line}");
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
        instance: instance.clone(),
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
    remove_instance_files(&instance);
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
    println!("{truth_line}");
    if let Some(r) = summary.reach.summary() {
        println!("{r}");
    }
    if let Some(r) = summary.states.summary() {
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

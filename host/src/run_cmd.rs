//! `drilltwin run`: the whole soft sensor in one command, on a built-in synthetic rig stream.
//!
//! * The kernel runs as a **child process** (`<this executable> kernel --instance run-<pid>-…`,
//!   a unique iceoryx2 instance), watched by a supervisor thread: if it dies (kill -9, crash) it
//!   is restarted, and the host reconnects and resends what was not acknowledged. The child gets
//!   `PR_SET_PDEATHSIG` = SIGTERM, so it never outlives a killed `run`.
//! * The host streams a [`crate::synth`] stream of the configured well (the paper's by default)
//!   as fast as the kernel consumes it, writes `estimates.csv`, `session.rec` and `truth.csv`
//!   into `--out`, and finally prints the accounting and a truth-vs-estimate summary.
//! * Ctrl-C / SIGTERM end both cleanly (the host announces its stop, the child gets SIGTERM).

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context;
use drilltwin_shared::Config;
use drilltwin_shared::units::rad_s_to_rpm;

use crate::host_cmd::{self, HostCmd};
use crate::link::supervisor::{KernelSupervisor, unique_instance};
use crate::link::transport::WaitStrategy;
use crate::source::synth::{self, SynthOptions, SynthSource};

/// Options of `drilltwin run`.
#[derive(Debug, Clone)]
pub struct RunCmd {
    /// The configuration (kernel and truth twin).
    pub config: Config,
    /// The synthetic stream.
    pub synth: SynthOptions,
    /// Output folder (`None`: no files).
    pub out: Option<PathBuf>,
    /// Wait strategy of both processes.
    pub wait: WaitStrategy,
    /// `--wait` value passed to the kernel child.
    pub wait_arg: &'static str,
}

#[derive(Default)]
struct Compare {
    n: u64,
    sq: f64,
    est_sum: f64,
    true_sum: f64,
    stuck_agree: u64,
    est_stuck: u64,
    true_stuck: u64,
    severity: SeverityStats,
}

/// Summary of the estimates' stick–slip severity: the maximum over full windows only
/// (`Health::SEVERITY_WINDOW_FILLING` clear); a severity over a window that is still filling
/// (start-up, after a recovery) is counted but not in the maximum, so that the spin-up
/// transient does not read as stick–slip.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct SeverityStats {
    /// Largest full-window severity (None: no full window yet).
    max_full: Option<f64>,
    /// Estimates whose window was still filling.
    filling: u64,
}

impl SeverityStats {
    fn push(&mut self, e: &drilltwin_shared::Estimate) {
        if e.health
            .has(drilltwin_shared::Health::SEVERITY_WINDOW_FILLING)
        {
            self.filling += 1;
        } else if e.severity.is_finite() {
            self.max_full = Some(self.max_full.map_or(e.severity, |m| m.max(e.severity)));
        }
    }

    /// "max severity …" for the summary line.
    fn describe(&self) -> String {
        let max = match self.max_full {
            Some(m) => format!("{m:.2}"),
            None => "n/a (no full window)".into(),
        };
        format!(
            "max severity {max} (full windows; {} estimates before the window filled not counted)",
            self.filling
        )
    }
}

/// Run it. Returns the process exit code's cause as an error.
pub fn run(cmd: &RunCmd, stop: &'static AtomicBool) -> anyhow::Result<()> {
    let instance = unique_instance("run");
    if let Some(d) = &cmd.out {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let mut sup = KernelSupervisor::start(
        vec![
            "--instance".into(),
            instance.clone(),
            "--wait".into(),
            cmd.wait_arg.into(),
        ],
        Some(stop),
    )?;
    let rx = synth::spawn(cmd.config.clone(), cmd.synth.clone())?;
    let mut src = SynthSource::new(rx);
    let truth = src.truth();
    let rate = cmd.synth.rate_hz;
    let cmp = Rc::new(RefCell::new(Compare::default()));
    let c2 = cmp.clone();
    let t2 = truth.clone();
    let mut extra = move |e: &drilltwin_shared::wire::EstimateMsg| {
        let x = e.estimate.input_time_s * rate;
        let k = x.round();
        let mut c = c2.borrow_mut();
        c.severity.push(&e.estimate);
        if (x - k).abs() > 1e-6 || k < 0.0 {
            return;
        }
        if let Some(t) = t2.borrow().get(k as usize) {
            let (a, b) = (
                rad_s_to_rpm(e.estimate.bit_speed_rad_s),
                rad_s_to_rpm(t.bit_speed_rad_s),
            );
            c.n += 1;
            c.sq += (a - b) * (a - b);
            c.est_sum += a;
            c.true_sum += b;
            c.stuck_agree += u64::from(e.estimate.stuck == t.stuck);
            c.est_stuck += u64::from(e.estimate.stuck != 0);
            c.true_stuck += u64::from(t.stuck != 0);
        }
    };
    let hc = HostCmd {
        instance,
        config: cmd.config.clone(),
        out_csv: cmd.out.as_ref().map(|d| d.join("estimates.csv")),
        record: cmd.out.as_ref().map(|d| d.join("session.rec")),
        wait: cmd.wait,
        connect_timeout: Some(Duration::from_secs(30)),
        live: true,
        flow: crate::link::host_end::FlowControl::default(),
    };
    let result = host_cmd::run(&hc, &mut src, &mut extra, stop);
    let restarts = sup.restarts();
    sup.shutdown();
    let summary = result?;
    if let Some(e) = src.take_error() {
        return Err(e.context("synthetic stream failed"));
    }
    if let Some(d) = &cmd.out {
        crate::output::csv::write_truth(d, &truth.borrow())?;
    }
    println!("{}", summary.accounting());
    if let Some(e) = &summary.record_error {
        println!("recording incomplete: {e}");
    }
    let c = cmp.borrow();
    let nf = c.n.max(1) as f64;
    println!(
        "twin vs truth at {} sample times: bit rpm mean {:.1} (truth {:.1}), RMS error {:.2} rpm; stuck {:.1} % of the time (truth {:.1} %), stick state agrees {:.1} %; {}",
        c.n,
        c.est_sum / nf,
        c.true_sum / nf,
        (c.sq / nf).sqrt(),
        100.0 * c.est_stuck as f64 / nf,
        100.0 * c.true_stuck as f64 / nf,
        100.0 * c.stuck_agree as f64 / nf,
        c.severity.describe()
    );
    println!(
        "kernel restarts {restarts}; {} estimates; rig time {:.1} s in {:.1} s wall",
        summary.report.estimates, cmd.synth.duration_s, summary.wall_s
    );
    if let Some(d) = &cmd.out {
        println!(
            "outputs in {} (estimates.csv, session.rec, truth.csv)",
            d.display()
        );
    }
    if summary.report.stopped {
        println!("stopped by signal");
    } else if !summary.all_accounted() {
        anyhow::bail!("accounting incomplete: {}", summary.accounting());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::{Estimate, Health};

    fn est(severity: f64, filling: bool) -> Estimate {
        Estimate {
            severity,
            health: Health(if filling {
                Health::SEVERITY_WINDOW_FILLING | Health::CONTACT
            } else {
                Health::CONTACT
            }),
            ..Estimate::default()
        }
    }

    /// A start-up spike while the window fills is not the maximum; full windows are.
    #[test]
    fn severity_summary_ignores_filling_windows() {
        let mut s = SeverityStats::default();
        s.push(&est(42.66, true));
        s.push(&est(3.0, true));
        assert_eq!(s.max_full, None);
        assert!(s.describe().contains("n/a"), "{}", s.describe());
        s.push(&est(0.02, false));
        s.push(&est(0.05, false));
        s.push(&est(0.01, false));
        assert_eq!(s.max_full, Some(0.05));
        assert_eq!(s.filling, 2);
        assert!(
            s.describe()
                .starts_with("max severity 0.05 (full windows; 2 "),
            "{}",
            s.describe()
        );
    }
}

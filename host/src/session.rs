//! One host session (the library half of `drilltwin host` and of `drilltwin run`): stream a
//! [`CountedSource`] to the kernel runner through the host end of the link
//! ([`crate::link::host_end::run_host_source`]), recording every sample as it is sent, and write
//! what comes back to the sinks.
//!
//! Outputs:
//! * `--out FILE.csv`: one row per estimate in display units (rpm, kN, kN·m), the
//!   [`crate::output::Row`] columns of `simulate`'s `timeseries.csv` and `export --csv`
//!   (`t_s` the twin's time from 0 at the first sample, `input_t_s` the rig time of the step's
//!   input);
//! * `--record FILE.rec`: a [`crate::record`] recording — header with the configuration blob,
//!   every sample as sent (`Input`, with the host's seq), every estimate, and events
//!   ([`crate::record::EV_KERNEL_LOST`], [`crate::record::EV_RECONNECTED`],
//!   [`crate::record::EV_ESTIMATE_GAP`]); `drilltwin replay` re-runs it;
//! * a live line on stderr (bit rpm, stick state, severity, kernel health, the estimator out of
//!   reach), throttled ([`crate::output::live_line`]);
//! * the final accounting ([`SessionSummary::accounting`]): samples read / sent / consumed /
//!   rejected / dropped with reasons, estimates received / lost; and the estimator's time out
//!   of reach with its reasons ([`SessionSummary::reach`], [`crate::output::reach`]); the time
//!   per operating state and the held / contradicting rig channels ([`SessionSummary::states`],
//!   [`crate::output::states`]).

use std::cell::{Cell, RefCell};
use std::fs::File;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::Config;
use drilltwin_shared::wire::EstimateMsg;
use time::OffsetDateTime;

use crate::link::host_end::{HostEvent, HostHandler, HostOptions, HostReport};
use crate::link::stepper::encode_config;
use crate::link::transport::{IpcOptions, WaitStrategy};
use crate::output::Row;
use crate::output::csv::EstimateCsv;
use crate::output::live_line::LiveLine;
use crate::output::reach::ReachTally;
use crate::output::states::StateTally;
use crate::record::{
    EV_ESTIMATE_GAP, EV_KERNEL_LOST, EV_RECONNECTED, EV_RUNNER_CHANGED, EV_TIME_OFFSET,
    EV_TIME_ORIGIN, Header, Record, Recorder, tool_version,
};
use crate::source::{CountedSource, InjectedStats, Pull, SampleSource, SourceStats};
use drilltwin_shared::wire::RunnerOptions;

/// Options of one host session.
#[derive(Debug, Clone)]
pub struct SessionOptions {
    /// IPC instance.
    pub instance: String,
    /// The configuration sent to the kernel.
    pub config: Config,
    /// Estimates CSV.
    pub out_csv: Option<PathBuf>,
    /// Recording.
    pub record: Option<PathBuf>,
    /// Wait strategy.
    pub wait: WaitStrategy,
    /// Give up if no kernel serves the session this long (`None`: wait forever).
    pub connect_timeout: Option<Duration>,
    /// Print the live line.
    pub live: bool,
    /// Flow control towards the kernel.
    pub flow: crate::link::host_end::FlowControl,
}

/// The result of one host session.
#[derive(Debug, Clone)]
pub struct SessionSummary {
    /// The host loop's accounting.
    pub report: HostReport,
    /// The source's counters.
    pub source: SourceStats,
    /// Wall time, s.
    pub wall_s: f64,
    /// Records written to the recording.
    pub recorded: u64,
    /// Kernel losses seen, with the time from the last heartbeat to the notice.
    pub losses: Vec<Duration>,
    /// The recording failed (disk full, …): the message. Records before it stay readable.
    pub record_error: Option<String>,
    /// Faults injected between the source and the host loop, if the caller wrapped the source in
    /// the testing aid [`crate::source::faulty::FaultySource`] (it sets this after the run).
    pub faults: Option<InjectedStats>,
    /// The estimator's out-of-reach state over the session ([`ReachTally::summary`]).
    pub reach: ReachTally,
    /// The source's own report on its input ([`CountedSource::input_report`]: null and bad
    /// cells per column, time going back), printed with the summary.
    pub input_report: Vec<String>,
    /// Time per operating state and the rig-channel flags ([`StateTally::summary`]).
    pub states: StateTally,
}

impl SessionSummary {
    /// The final accounting line. At the source: `read = passed + rejected` (+ injected faults,
    /// if any); after it: `sent = consumed + rejected by the kernel + dropped + not resent -
    /// recounted + unacknowledged`, which [`HostReport::unaccounted`] checks.
    pub fn accounting(&self) -> String {
        let r = &self.report;
        let s = &self.source;
        let faults = self
            .faults
            .map(|f| format!(" | {}", f.line()))
            .unwrap_or_default();
        format!(
            "samples: read {} | rejected {} at the source (unparseable {}, non-finite time {}, backwards time {}){} | waiting at the source {} (read, not due yet when the host stopped){faults} | sent {} (+{} resent after reconnects) | consumed {} (by the kernels, each sample once) | kernel rejected {} (NaN/inf time {}, time went back {}) | dropped {} (seq gaps seen by the kernel: overwritten in its input buffer) | not resent {} | recounted {} | unacknowledged {} (in flight at the end) | unaccounted {}; estimates: received {} | lost {} (seq gaps); kernel losses {} reconnects {}; credit stalls {} max in flight {}; {:.2} s wall, {:.0} samples/s",
            s.read,
            s.rejected(),
            s.rejected_parse,
            s.rejected_nonfinite_time,
            s.rejected_backwards_time,
            s.link.line(),
            {
                // Admitted by the source but not taken by the next stage (the fault injector,
                // or the host loop): a paced file holds its next sample until it is due.
                let taken = self.faults.map_or(r.published, |f| f.pulled);
                s.read.saturating_sub(s.rejected() + taken)
            },
            r.published,
            r.resent,
            r.kernel_consumed,
            r.kernel_rejected(),
            r.kernel_rejected_nonfinite_time,
            r.kernel_rejected_backwards_time,
            r.kernel_dropped,
            r.not_resent,
            r.recounted,
            r.unacknowledged(),
            r.unaccounted(),
            r.estimates,
            r.estimates_lost,
            r.kernel_losses,
            r.reconnects,
            r.credit_stalls,
            r.max_in_flight,
            self.wall_s,
            r.published as f64 / self.wall_s.max(1e-9),
        )
    }

    /// True if every sample sent was consumed (or rejected by the kernel for its time stamp),
    /// none is unaccounted and no estimate was lost.
    pub fn all_accounted(&self) -> bool {
        let r = &self.report;
        r.acknowledged == r.published
            && r.kernel_dropped == 0
            && r.not_resent == 0
            && r.unaccounted() == 0
            && r.estimates_lost == 0
            && self.source.passed == r.published
    }
}

type Shared<T> = Rc<RefCell<T>>;

struct Rec {
    /// The file, until the header is written (when a kernel reports its runner options).
    file: Option<File>,
    header: Header,
    runner: Option<RunnerOptions>,
    w: Option<Recorder>,
    records: u64,
    error: Option<String>,
}

impl Rec {
    /// Write the header (with `runner`) if not done yet.
    fn open(&mut self, runner: Option<RunnerOptions>) {
        if let Some(f) = self.file.take() {
            self.runner = runner;
            let h = self.header.clone().with_runner(runner);
            match Recorder::from_file(f, &h) {
                Ok(w) => self.w = Some(w),
                Err(e) => {
                    eprintln!("recording stopped: {e}");
                    self.error = Some(e.to_string());
                }
            }
        }
    }

    fn put(&mut self, r: &Record) {
        self.open(None);
        if let Some(w) = self.w.as_mut() {
            match w.write(r) {
                Ok(()) => self.records += 1,
                Err(e) => {
                    eprintln!("recording stopped: {e}");
                    self.error = Some(e.to_string());
                    self.w = None;
                }
            }
        }
    }
}

struct RecSource<'a> {
    inner: &'a mut dyn CountedSource,
    rec: Shared<Rec>,
    seq: u64,
    /// The input's time origin once its first sample is out (the estimate CSV's absolute time).
    origin: Rc<Cell<Option<OffsetDateTime>>>,
}

impl SampleSource for RecSource<'_> {
    fn pull(&mut self) -> Pull {
        let p = self.inner.pull();
        if let Pull::Sample(mut s) = p {
            s.seq = self.seq;
            self.seq += 1;
            if self.origin.get().is_none()
                && let Some(o) = self.inner.time_origin()
            {
                self.origin.set(Some(o));
                let mut rec = self.rec.borrow_mut();
                rec.put(&Record::Event {
                    t_s: o.unix_timestamp_nanos() as f64 * 1e-9,
                    code: EV_TIME_ORIGIN,
                });
                rec.put(&Record::Event {
                    t_s: f64::from(o.offset().whole_seconds()),
                    code: EV_TIME_OFFSET,
                });
            }
            self.rec.borrow_mut().put(&Record::Input(s));
            return Pull::Sample(s);
        }
        p
    }
}

struct Out<'a> {
    csv: Option<EstimateCsv<File>>,
    origin: Rc<Cell<Option<OffsetDateTime>>>,
    csv_error: Option<String>,
    rec: Shared<Rec>,
    extra: &'a mut dyn FnMut(&EstimateMsg),
    t0: Instant,
    live: Option<LiveLine>,
    losses: Vec<Duration>,
    reach: ReachTally,
    states: StateTally,
}

impl Out<'_> {
    fn set_kernel(&mut self, state: &'static str) {
        if let Some(l) = self.live.as_mut() {
            l.set_kernel(state);
        }
    }
}

impl HostHandler for Out<'_> {
    fn on_estimate(&mut self, e: &EstimateMsg) {
        self.reach.note(&e.estimate);
        self.states.note(&e.estimate);
        if let Some(l) = self.live.as_mut() {
            l.note(e.estimate.health.0);
            l.set_estimator(self.reach.live_text());
        }
        if let Some(w) = self.csv.as_mut() {
            w.set_time_origin(self.origin.get());
        }
        if let Some(w) = self.csv.as_mut()
            && let Err(err) = w.write(&Row::from_estimate(&e.estimate))
        {
            eprintln!("estimate CSV stopped: {err}");
            self.csv_error = Some(err.to_string());
            self.csv = None;
        }
        self.rec.borrow_mut().put(&Record::Estimate {
            seq: e.seq,
            estimate: e.estimate,
        });
        (self.extra)(e);
        if let Some(l) = self.live.as_mut() {
            l.show(e, false);
        }
    }

    fn on_event(&mut self, ev: &HostEvent) {
        let t = self.t0.elapsed().as_secs_f64();
        let nl = if self.live.as_ref().is_some_and(LiveLine::tty) {
            "\n"
        } else {
            ""
        };
        match ev {
            HostEvent::Connected {
                kernel_instance,
                runner,
            } => {
                self.set_kernel("ok");
                eprintln!(
                    "{nl}connected to kernel {kernel_instance:016x} (interpolation {:?}, publish every {} steps)",
                    runner.interpolation, runner.publish_every
                );
                self.rec.borrow_mut().open(Some(*runner));
            }
            HostEvent::KernelLost { silent_for } => {
                self.set_kernel("LOST");
                self.losses.push(*silent_for);
                eprintln!(
                    "{nl}kernel lost (no heartbeat for {} ms); waiting for a kernel to serve the session",
                    silent_for.as_millis()
                );
                self.rec.borrow_mut().put(&Record::Event {
                    t_s: t,
                    code: EV_KERNEL_LOST,
                });
            }
            HostEvent::KernelStopped => {
                self.set_kernel("STOPPED");
                self.losses.push(Duration::ZERO);
                eprintln!("{nl}kernel announced its shutdown; waiting for a kernel");
                self.rec.borrow_mut().put(&Record::Event {
                    t_s: t,
                    code: EV_KERNEL_LOST,
                });
            }
            HostEvent::Reconnected {
                kernel_instance,
                resent,
                runner,
            } => {
                self.set_kernel("ok");
                eprintln!(
                    "{nl}reconnected to kernel {kernel_instance:016x}; resent {resent} unacknowledged samples"
                );
                let mut rec = self.rec.borrow_mut();
                rec.put(&Record::Event {
                    t_s: t,
                    code: EV_RECONNECTED,
                });
                let opts = *runner;
                if rec.runner != Some(opts) {
                    eprintln!(
                        "{nl}warning: this kernel runs with other options than the recording's header: {opts:?}"
                    );
                    rec.put(&Record::Event {
                        t_s: t,
                        code: EV_RUNNER_CHANGED,
                    });
                }
            }
            HostEvent::EstimateGap { expected, got } => {
                eprintln!(
                    "{nl}estimate gap: expected seq {expected}, got {got} ({} lost)",
                    got - expected
                );
                self.rec.borrow_mut().put(&Record::Event {
                    t_s: t,
                    code: EV_ESTIMATE_GAP,
                });
            }
        }
    }
}

/// Stream `source` to the kernel of `opts.instance`; `extra` sees every estimate too.
pub fn run(
    opts: &SessionOptions,
    source: &mut dyn CountedSource,
    extra: &mut dyn FnMut(&EstimateMsg),
    stop: &AtomicBool,
) -> anyhow::Result<SessionSummary> {
    let blob = encode_config(&opts.config)?;
    let rec = Rc::new(RefCell::new(Rec {
        file: match &opts.record {
            Some(p) => Some(
                File::create(p)
                    .with_context(|| format!("cannot create recording {}", p.display()))?,
            ),
            None => None,
        },
        header: Header::new(tool_version(), blob.clone()),
        runner: None,
        w: None,
        records: 0,
        error: None,
    }));
    let csv = match &opts.out_csv {
        Some(p) => Some(
            EstimateCsv::new(
                File::create(p).with_context(|| format!("cannot create {}", p.display()))?,
            )
            .with_context(|| format!("cannot write {}", p.display()))?,
        ),
        None => None,
    };
    let origin = Rc::new(Cell::new(None));
    let mut out = Out {
        csv,
        origin: origin.clone(),
        csv_error: None,
        rec: rec.clone(),
        extra,
        t0: Instant::now(),
        live: opts
            .live
            .then(|| LiveLine::new(std::io::stderr().is_terminal())),
        losses: Vec::new(),
        reach: ReachTally::default(),
        states: StateTally::default(),
    };
    let host = HostOptions::new(opts.instance.clone(), blob)
        .ipc(IpcOptions::new(opts.instance.clone()).wait(opts.wait))
        .connect_timeout(opts.connect_timeout)
        .flow(opts.flow);
    let mut src = RecSource {
        inner: source,
        rec: rec.clone(),
        seq: 0,
        origin,
    };
    let t0 = Instant::now();
    let result = crate::link::host_end::run_host_source(&host, &mut src, &mut out, stop);
    let wall_s = t0.elapsed().as_secs_f64();
    let source_stats = src.inner.stats();
    let input_report = src.inner.input_report();
    if let Ok(r) = &result
        && let Some(e) = r.last_estimate
        && let Some(l) = out.live.as_mut()
    {
        l.show(&e, true);
        if l.tty() {
            eprintln!();
        }
    }
    if let Some(mut w) = out.csv.take() {
        w.flush().context("cannot write the estimate CSV")?;
    }
    let losses = std::mem::take(&mut out.losses);
    let reach = std::mem::take(&mut out.reach);
    let states = std::mem::take(&mut out.states);
    drop(out);
    let mut rec = rec.borrow_mut();
    // No kernel ever served the session: a header without runner options.
    rec.open(None);
    if let Some(w) = rec.w.take()
        && let Err(e) = w.finish()
    {
        // Reported (and in the summary), not fatal: the accounting still matters, and every
        // whole record before the failure stays readable.
        eprintln!("recording: cannot finish: {e}");
        rec.error.get_or_insert(e.to_string());
    }
    let report = result?;
    Ok(SessionSummary {
        report,
        source: source_stats,
        wall_s,
        recorded: rec.records,
        losses,
        record_error: rec.error.clone(),
        faults: None,
        reach,
        input_report,
        states,
    })
}

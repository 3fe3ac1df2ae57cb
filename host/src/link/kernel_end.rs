//! The kernel end of the link (`drilltwin kernel`): receive the configuration and surface samples over
//! iceoryx2, step the twin at its fixed `dt` on **rig time**, publish estimates and heartbeats.
//!
//! Rig time is turned into fixed steps by [`crate::resample::Resampler`] (see there), one per
//! session, on the stepper's `dt`.
//!
//! # Accounting
//! Each session counts the samples it consumed, the gaps in the received `seq` (`dropped`:
//! a sample the host published that never arrived), rejected (time stamp non-finite or
//! backwards) and duplicate samples. A sample is counted when it is acknowledged (all its steps
//! taken), so every heartbeat satisfies `consumed + rejected + dropped == ack_next_seq -
//! resend_from` exactly. Every [`EstimateMsg`] carries the running totals including the sample
//! being stepped, and its `input_seq`; the heartbeat carries `ack_next_seq`, the host's
//! back-pressure credit (see [`super::host_end`]).
//!
//! # Where a session starts counting
//! A new session does not trust [`ConfigMsg::first_seq`]: the configuration service keeps the
//! host's last message for late subscribers, so a runner restarted quickly may read one that is
//! older than the host's current position. The session stays unsynchronised (heartbeat state
//! `WAITING`, nothing is acknowledged) until the first host heartbeat of that session arrives;
//! heartbeats have no history, so its `resend_from` is current, and drops are counted from
//! there. Only then does the runner announce `RUNNING`, which is what makes the host (re)send.
//!
//! # Sessions and liveness
//! A host session starts with a [`ConfigMsg`]; the runner builds a fresh stepper from its blob
//! through the [`StepperFactory`] and stamps `fnv1a64(blob)` on every estimate. The session ends
//! when the host says so (finished / stopping), or when the host's heartbeat has been silent for
//! the peer timeout (host killed). While a session runs, another host's configuration is refused
//! (counted in [`KernelReport::sessions_refused`]; that host sees the heartbeat serving another
//! session and gives up with "kernel busy with session X"): a live session is never taken over.
//! The runner itself keeps running and serves the next host. One runner process per instance:
//! `drilltwin kernel` holds [`super::instance::KernelLock`], so a second one refuses to start
//! ([`IpcError::KernelRunning`]).

use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use drilltwin_shared::wire::{
    ConfigMsg, EstimateMsg, Heartbeat, Interpolation, SurfaceInput, SurfaceSample, peer_state, role,
};
use thiserror::Error;

use crate::resample::{DEFAULT_MAX_GAP_S, ResampleStats, Resampler};

use super::stepper::{Stepper, StepperFactory};
use super::transport::{
    self as ipc, CleanupReport, Clock, Idler, IpcError, IpcOptions, KernelPorts, WaitStrategy,
};

/// Options of [`run_kernel`] (builder style; `Default` is the CLI default).
#[derive(Debug, Clone)]
pub struct KernelOptions {
    /// IPC instance, heartbeat, timeout, wait strategy.
    pub ipc: IpcOptions,
    /// Between-sample input.
    pub interpolation: Interpolation,
    /// Publish an estimate every `publish_every` steps (≥ 1), unless the stepper asks for its
    /// own interval ([`Stepper::publish_every`]).
    pub publish_every: u32,
    /// Publish every this many steps whatever the stepper asks for (`--publish-every`).
    pub publish_override: Option<u32>,
    /// Forward time jumps longer than this re-anchor the grid, s.
    pub max_gap_s: f64,
    /// Estimate back-pressure: publish at most this many estimates beyond the host's
    /// acknowledged estimate seq (clamped to `ESTIMATE_BUFFER / 2`). `None`: never wait; a
    /// host that falls behind loses the oldest estimates and counts them as gaps.
    pub estimate_window: Option<usize>,
    /// Pin the runner thread to this CPU (`--cpu`).
    pub cpu: Option<usize>,
    /// Run under SCHED_FIFO with this priority (`--fifo`).
    pub fifo_priority: Option<i32>,
    /// Test hook: on stop, vanish without a goodbye heartbeat (emulates SIGKILL in-process).
    #[cfg(test)]
    pub(crate) silent_stop: bool,
}

impl Default for KernelOptions {
    fn default() -> Self {
        Self {
            ipc: IpcOptions::default(),
            interpolation: Interpolation::default(),
            publish_every: 1,
            publish_override: None,
            max_gap_s: DEFAULT_MAX_GAP_S,
            estimate_window: Some(ipc::ESTIMATE_BUFFER / 2),
            cpu: None,
            fifo_priority: None,
            #[cfg(test)]
            silent_stop: false,
        }
    }
}

impl KernelOptions {
    /// Defaults for IPC instance `instance`.
    pub fn new(instance: impl Into<String>) -> Self {
        Self {
            ipc: IpcOptions::new(instance),
            ..Self::default()
        }
    }
    /// Replace the IPC options.
    pub fn ipc(mut self, ipc: IpcOptions) -> Self {
        self.ipc = ipc;
        self
    }
    /// Set the wait strategy.
    pub fn wait(mut self, w: WaitStrategy) -> Self {
        self.ipc.wait = w;
        self
    }
    /// Set the interpolation.
    pub fn interpolation(mut self, i: Interpolation) -> Self {
        self.interpolation = i;
        self
    }
    /// Publish every `k` steps.
    pub fn publish_every(mut self, k: u32) -> Self {
        self.publish_every = k;
        self
    }
    /// Set the gap that re-anchors the grid, s.
    pub fn max_gap_s(mut self, s: f64) -> Self {
        self.max_gap_s = s;
        self
    }
    /// Set (or disable) the estimate back-pressure window.
    pub fn estimate_window(mut self, w: Option<usize>) -> Self {
        self.estimate_window = w;
        self
    }
    /// Pin to a CPU.
    pub fn cpu(mut self, cpu: usize) -> Self {
        self.cpu = Some(cpu);
        self
    }
    /// Use SCHED_FIFO at `priority` (1–99).
    pub fn fifo(mut self, priority: i32) -> Self {
        self.fifo_priority = Some(priority);
        self
    }
}

/// Errors of [`run_kernel`].
#[derive(Debug, Error)]
pub enum RunnerError {
    /// `publish_every` is 0.
    #[error("invalid kernel options: publish_every must be at least 1")]
    PublishEveryZero,
    /// `max_gap_s` is not a positive number.
    #[error("invalid kernel options: max_gap_s = {0} must be positive")]
    MaxGap(f64),
    /// The IPC layer failed.
    #[error(transparent)]
    Ipc(#[from] IpcError),
}

impl KernelReport {
    /// A one-line summary (`drilltwin kernel` prints it when it ends).
    pub fn summary(&self) -> String {
        let consumed: u64 = self.sessions.iter().map(|s| s.consumed).sum();
        let dropped: u64 = self.sessions.iter().map(|s| s.dropped).sum();
        let steps: u64 = self.sessions.iter().map(|s| s.resample.steps).sum();
        let est: u64 = self.sessions.iter().map(|s| s.estimates).sum();
        let rejected: u64 = self.sessions.iter().map(|s| s.resample.rejected).sum();
        format!(
            "kernel {:016x}: {} session(s), consumed {consumed}, dropped {dropped}, rejected {rejected}, steps {steps}, estimates {est}, host timeouts {}, hosts refused (busy) {}, configs rejected {}, stale nodes cleaned {}/{}",
            self.instance,
            self.sessions.len(),
            self.host_timeouts,
            self.sessions_refused,
            self.configs_rejected,
            self.cleanup.removed,
            self.cleanup.dead
        )
    }
}

/// Why a session ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SessionEnd {
    /// The host reported that every sample was sent.
    Finished,
    /// The host announced its shutdown.
    HostStopped,
    /// The host's heartbeat went silent (killed, hung).
    HostLost,
    /// The runner was stopped.
    RunnerStopped,
}

/// The accounting of one host session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SessionReport {
    /// Host session id.
    pub session: u64,
    /// Hash of its configuration.
    pub config_hash: u64,
    /// Samples consumed.
    pub consumed: u64,
    /// Samples missing (gaps in seq).
    pub dropped: u64,
    /// Samples rejected (non-finite or backwards time stamp; also in `resample`).
    pub rejected: u64,
    /// Samples with a seq already seen (ignored).
    pub duplicates: u64,
    /// The seq the session counted from (`consumed + rejected + dropped` cover
    /// `start_seq .. start_seq + consumed + rejected + dropped`).
    pub start_seq: u64,
    /// `seq` of the first sample received (the host's `first_seq` for this runner is where
    /// drop counting starts, see [`ConfigMsg::first_seq`]).
    pub first_input_seq: Option<u64>,
    /// `seq` of the newest consumed sample.
    pub last_input_seq: Option<u64>,
    /// Resampler counters (rejected time stamps, resyncs, steps).
    pub resample: ResampleStats,
    /// Estimates published.
    pub estimates: u64,
    /// Why it ended.
    pub end: SessionEnd,
}

/// What [`run_kernel`] did.
#[derive(Debug, Clone, Default)]
pub struct KernelReport {
    /// This runner's instance id (in its heartbeats).
    pub instance: u64,
    /// Stale resources found at start.
    pub cleanup: CleanupReport,
    /// Pinning / SCHED_FIFO requests that could not be honoured.
    pub realtime_warnings: Vec<String>,
    /// Every session served, in order.
    pub sessions: Vec<SessionReport>,
    /// Sessions whose configuration the factory rejected.
    pub configs_rejected: u64,
    /// Samples received outside any session (discarded).
    pub discarded: u64,
    /// Sessions ended by a host heartbeat timeout.
    pub host_timeouts: u64,
    /// Host sessions refused because another host's session was being served.
    pub sessions_refused: u64,
}

struct Session {
    id: u64,
    hash: u64,
    stepper: Box<dyn Stepper>,
    resampler: Resampler,
    /// Publish every this many steps (the stepper's wish, else the runner option).
    publish_every: u32,
    /// Next expected sample seq; `None` until the host's heartbeat synchronised the session.
    next_seq: Option<u64>,
    /// The seq the session counts from (the host's `resend_from` at synchronisation).
    start_seq: u64,
    /// Incarnation of this session in this runner (see [`Heartbeat::epoch`]).
    epoch: u64,
    consumed: u64,
    dropped: u64,
    rejected_nonfinite_time: u64,
    rejected_backwards_time: u64,
    /// Seq gap before the sample being stepped (counted as dropped when it is acknowledged).
    pending_gap: u64,
    duplicates: u64,
    first_input_seq: Option<u64>,
    last_input_seq: Option<u64>,
    estimates: u64,
    last_seen: Instant,
    /// Inputs of the sample being consumed that are not stepped yet (waiting for credit).
    pending: std::collections::VecDeque<SurfaceInput>,
    /// `seq` of the sample `pending` belongs to.
    pending_seq: u64,
    /// The host's next expected estimate seq (its heartbeat): the estimate credit base.
    host_est_ack: u64,
}

impl Session {
    /// The sample being stepped is done: count it and acknowledge it.
    fn commit(&mut self) {
        self.consumed += 1;
        self.dropped += self.pending_gap;
        self.pending_gap = 0;
        self.next_seq = Some(self.pending_seq + 1);
    }

    fn report(&self, end: SessionEnd) -> SessionReport {
        SessionReport {
            session: self.id,
            config_hash: self.hash,
            consumed: self.consumed,
            dropped: self.dropped,
            rejected: self.rejected_nonfinite_time + self.rejected_backwards_time,
            duplicates: self.duplicates,
            start_seq: self.start_seq,
            first_input_seq: self.first_input_seq,
            last_input_seq: self.last_input_seq,
            resample: self.resampler.stats(),
            estimates: self.estimates,
            end,
        }
    }
}

struct Runner<'a> {
    opts: &'a KernelOptions,
    ports: KernelPorts,
    clock: Clock,
    instance: u64,
    hb_seq: u64,
    session: Option<Session>,
    rejected: Option<(u64, u64)>,
    /// Sessions that must not be restarted by a repeated config (finished, stopped, rejected).
    closed: HashSet<u64>,
    /// Sessions refused while another was served (each logged and counted once).
    refused: HashSet<u64>,
    inputs: Vec<SurfaceInput>,
    report: KernelReport,
    next_hb: Instant,
    /// Sessions started so far (the next session's epoch).
    epochs: u64,
}

impl Runner<'_> {
    fn heartbeat(&mut self, state_override: Option<u32>) -> Result<(), IpcError> {
        let sess = self.session.take();
        let r = self.heartbeat_with(sess.as_ref(), state_override);
        self.session = sess;
        r
    }

    fn heartbeat_with(
        &mut self,
        sess: Option<&Session>,
        state_override: Option<u32>,
    ) -> Result<(), IpcError> {
        let mut hb = Heartbeat {
            seq: self.hb_seq,
            t_ns: self.clock.ns(),
            instance: self.instance,
            role: role::KERNEL,
            state: peer_state::WAITING,
            ..Heartbeat::default()
        };
        if let Some(s) = sess {
            // Unsynchronised: the host must not (re)send yet (see the module docs).
            hb.state = if s.next_seq.is_some() {
                peer_state::RUNNING
            } else {
                peer_state::WAITING
            };
            hb.session = s.id;
            hb.config_hash = s.hash;
            hb.ack_next_seq = s.next_seq.unwrap_or(s.start_seq);
            hb.resend_from = s.start_seq;
            hb.epoch = s.epoch;
            hb.consumed = s.consumed;
            hb.dropped = s.dropped;
            hb.rejected_nonfinite_time = s.rejected_nonfinite_time;
            hb.rejected_backwards_time = s.rejected_backwards_time;
            hb.steps = s.resampler.stats().steps;
            hb.estimates = s.estimates;
            hb.publish_every = s.publish_every;
            hb.interp = u32::from(self.opts.interpolation.code());
            hb.max_gap_s_bits = self.opts.max_gap_s.to_bits();
        } else if let Some((id, hash)) = self.rejected {
            hb.state = peer_state::CONFIG_REJECTED;
            hb.session = id;
            hb.config_hash = hash;
        }
        if let Some(st) = state_override {
            hb.state = st;
        }
        self.hb_seq += 1;
        self.ports.hb.send(hb)?;
        self.ports.wake.notify();
        self.next_hb = Instant::now() + self.opts.ipc.heartbeat_period;
        Ok(())
    }

    fn end_session(&mut self, end: SessionEnd) {
        if let Some(s) = self.session.take() {
            log::info!(
                "session {:016x} ended ({end:?}): consumed {} dropped {} steps {} estimates {}",
                s.id,
                s.consumed,
                s.dropped,
                s.resampler.stats().steps,
                s.estimates
            );
            if end != SessionEnd::HostLost {
                self.closed.insert(s.id);
            }
            self.report.sessions.push(s.report(end));
        }
    }
}

/// Run the kernel side until `stop` is set: serve host sessions one after the other, building a
/// fresh stepper per session through `factory`. Returns the accounting of every session.
///
/// Stale iceoryx2 resources of crashed earlier runs in the same instance are removed first.
pub fn run_kernel(
    opts: &KernelOptions,
    factory: &mut dyn StepperFactory,
    stop: &AtomicBool,
) -> Result<KernelReport, RunnerError> {
    if opts.publish_every == 0 {
        return Err(RunnerError::PublishEveryZero);
    }
    if opts.max_gap_s.is_nan() || opts.max_gap_s <= 0.0 {
        return Err(RunnerError::MaxGap(opts.max_gap_s));
    }
    let realtime_warnings = crate::sys::apply_realtime(opts.cpu, opts.fifo_priority);
    let cfg = ipc::iox_config(&opts.ipc.instance)?;
    let cleanup = ipc::cleanup_stale(&cfg)?;
    let ports = KernelPorts::open(&cfg, &opts.ipc)?;
    let instance = ipc::random_id();
    let mut r = Runner {
        opts,
        ports,
        clock: Clock::new(),
        instance,
        hb_seq: 0,
        session: None,
        rejected: None,
        closed: HashSet::new(),
        refused: HashSet::new(),
        inputs: Vec::new(),
        report: KernelReport {
            instance,
            cleanup,
            realtime_warnings,
            ..KernelReport::default()
        },
        next_hb: Instant::now(),
        epochs: 0,
    };
    let mut idler = Idler::new(opts.ipc.wait);
    r.heartbeat(None)?;
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        let mut busy = false;
        let mut ack_moved = false;

        while let Some(m) = r.ports.config.recv()? {
            busy = true;
            r.config(&m, factory)?;
        }
        while let Some(hb) = r.ports.host_hb.recv()? {
            busy = true;
            if let Some(s) = &mut r.session
                && hb.session == s.id
            {
                s.last_seen = Instant::now();
                s.host_est_ack = hb.ack_next_seq;
                if s.next_seq.is_none() {
                    s.next_seq = Some(hb.resend_from);
                    s.start_seq = hb.resend_from;
                    log::info!(
                        "session {:016x} synchronised: counting from seq {}",
                        s.id,
                        hb.resend_from
                    );
                }
                match hb.state {
                    peer_state::FINISHED => r.end_session(SessionEnd::Finished),
                    peer_state::STOPPING => r.end_session(SessionEnd::HostStopped),
                    _ => {}
                }
                ack_moved = true;
            }
        }
        for _ in 0..64 {
            // Finish the current sample's steps (as far as credit allows) before taking the
            // next one out of the buffer: a sample waiting in the buffer is unacknowledged,
            // which is what holds the host back.
            match r.step_pending()? {
                Progress::Idle => {}
                Progress::Stepped => {
                    busy = true;
                    ack_moved = true;
                    break;
                }
                Progress::Finished => {
                    busy = true;
                    ack_moved = true;
                }
                Progress::Blocked => break,
            }
            let Some(s) = r.ports.samples.recv()? else {
                break;
            };
            busy = true;
            ack_moved = true;
            r.sample(&s)?;
        }
        if ack_moved {
            r.heartbeat(None)?;
        }

        let now = Instant::now();
        if let Some(s) = &r.session
            && now.duration_since(s.last_seen) > opts.ipc.peer_timeout
        {
            log::warn!(
                "host of session {:016x} silent for {:?}: treating it as gone",
                s.id,
                now.duration_since(s.last_seen)
            );
            r.report.host_timeouts += 1;
            r.end_session(SessionEnd::HostLost);
            ipc::cleanup_dead(&r.ports.node);
            r.heartbeat(None)?;
        }
        if now >= r.next_hb {
            if opts.ipc.wait == WaitStrategy::BusyPoll {
                r.ports.wake.drain()?;
            }
            r.heartbeat(None)?;
        }
        if busy {
            idler.busy();
        } else {
            idler.idle(&r.ports.wake, r.next_hb)?;
        }
    }
    r.end_session(SessionEnd::RunnerStopped);
    #[cfg(test)]
    if opts.silent_stop {
        return Ok(r.report);
    }
    r.heartbeat(Some(peer_state::STOPPING))?;
    Ok(r.report)
}

impl Runner<'_> {
    fn config(&mut self, m: &ConfigMsg, factory: &mut dyn StepperFactory) -> Result<(), IpcError> {
        if !m.is_intact() {
            log::warn!("ignoring a corrupt configuration message");
            return Ok(());
        }
        if let Some(s) = &mut self.session
            && s.id == m.session
        {
            s.last_seen = Instant::now();
            return Ok(());
        }
        if self.closed.contains(&m.session) {
            return Ok(());
        }
        if let Some(s) = &self.session {
            // Busy: the session's host is alive (a silent one is timed out in the loop, after
            // which this host's repeated configuration is taken). The refused host sees our
            // heartbeat serving another session and reports "kernel busy with session X".
            if self.refused.insert(m.session) {
                self.report.sessions_refused += 1;
                log::warn!(
                    "session {:016x} refused: busy with session {:016x}",
                    m.session,
                    s.id
                );
            }
            return Ok(());
        }
        self.refused.remove(&m.session);
        // Whatever is still buffered was sent by the previous host: a new host sends nothing
        // before it has seen us running its session.
        while self.ports.samples.recv()?.is_some() {
            self.report.discarded += 1;
        }
        match factory.build(m.bytes()) {
            Ok(stepper) => {
                let dt = stepper.dt_s();
                log::info!(
                    "session {:016x}: config {:016x} accepted, dt = {dt} s",
                    m.session,
                    m.hash
                );
                self.rejected = None;
                let publish_every = self
                    .opts
                    .publish_override
                    .or(stepper.publish_every())
                    .unwrap_or(self.opts.publish_every)
                    .max(1);
                self.session = Some(Session {
                    id: m.session,
                    hash: m.hash,
                    publish_every,
                    stepper,
                    resampler: Resampler::new(dt, self.opts.interpolation, self.opts.max_gap_s),
                    next_seq: None,
                    start_seq: m.first_seq,
                    epoch: {
                        self.epochs += 1;
                        self.epochs
                    },
                    consumed: 0,
                    dropped: 0,
                    rejected_nonfinite_time: 0,
                    rejected_backwards_time: 0,
                    pending_gap: 0,
                    duplicates: 0,
                    first_input_seq: None,
                    last_input_seq: None,
                    estimates: 0,
                    last_seen: Instant::now(),
                    pending: std::collections::VecDeque::new(),
                    pending_seq: 0,
                    host_est_ack: 0,
                });
            }
            Err(reason) => {
                log::warn!(
                    "session {:016x}: configuration rejected: {reason}",
                    m.session
                );
                self.report.configs_rejected += 1;
                self.closed.insert(m.session);
                self.rejected = Some((m.session, m.hash));
            }
        }
        self.heartbeat(None)
    }

    fn sample(&mut self, s: &SurfaceSample) -> Result<(), IpcError> {
        let Some(mut sess) = self.session.take() else {
            self.report.discarded += 1;
            return Ok(());
        };
        self.consume(&mut sess, s);
        self.session = Some(sess);
        Ok(())
    }

    fn consume(&mut self, sess: &mut Session, s: &SurfaceSample) {
        sess.last_seen = Instant::now();
        let n = match sess.next_seq {
            Some(n) => n,
            None => {
                // The host sends only after we announced RUNNING, i.e. after synchronising; a
                // sample before that is a leftover of an earlier host.
                self.report.discarded += 1;
                return;
            }
        };
        if s.seq < n {
            sess.duplicates += 1;
            return;
        }
        let gap = s.seq - n;
        sess.first_input_seq.get_or_insert(s.seq);
        sess.last_input_seq = Some(s.seq);
        self.inputs.clear();
        if !sess.resampler.push(s, &mut self.inputs) {
            if s.source_time_s.is_finite() {
                sess.rejected_backwards_time += 1;
            } else {
                sess.rejected_nonfinite_time += 1;
            }
            sess.dropped += gap;
            sess.next_seq = Some(s.seq + 1);
            return;
        }
        sess.pending.extend(self.inputs.drain(..));
        sess.pending_seq = s.seq;
        sess.pending_gap = gap;
        if sess.pending.is_empty() {
            sess.commit();
        }
    }

    /// Step the current sample's pending inputs: at most [`STEP_BUDGET`] per call (so the loop
    /// keeps serving heartbeats during a long catch-up), and only while the host has room for
    /// the estimates.
    fn step_pending(&mut self) -> Result<Progress, IpcError> {
        let Some(mut sess) = self.session.take() else {
            return Ok(Progress::Idle);
        };
        let r = self.step_session(&mut sess);
        self.session = Some(sess);
        r
    }

    fn step_session(&mut self, sess: &mut Session) -> Result<Progress, IpcError> {
        if sess.pending.is_empty() {
            return Ok(Progress::Idle);
        }
        let k = u64::from(sess.publish_every);
        let window = self
            .opts
            .estimate_window
            .map(|w| w.clamp(1, ipc::ESTIMATE_BUFFER / 2));
        let mut stepped = 0;
        while stepped < STEP_BUDGET {
            let step = sess.resampler.stats().steps - sess.pending.len() as u64 + 1;
            let publishes = step.is_multiple_of(k);
            if publishes
                && let Some(w) = window
                && sess.estimates >= sess.host_est_ack.saturating_add(w as u64)
            {
                break;
            }
            let Some(u) = sess.pending.pop_front() else {
                break;
            };
            let t0 = Instant::now();
            let estimate = sess.stepper.step(&u);
            let step_time_ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
            stepped += 1;
            if publishes {
                self.ports.estimates.send(EstimateMsg {
                    seq: sess.estimates,
                    input_seq: sess.pending_seq,
                    session: sess.id,
                    config_hash: sess.hash,
                    step,
                    step_time_ns,
                    // Including the sample being stepped.
                    consumed: sess.consumed + 1,
                    dropped: sess.dropped + sess.pending_gap,
                    estimate,
                })?;
                sess.estimates += 1;
                // Wake a blocked host during a long catch-up (a 1 Hz feed produces thousands
                // of estimates per sample).
                if sess.estimates.is_multiple_of(64) {
                    self.ports.wake.notify();
                }
            }
        }
        if sess.pending.is_empty() {
            // Acknowledge only now: a heartbeat during the catch-up must not tell the host
            // that this sample is done while its estimates are still being produced.
            sess.commit();
            return Ok(Progress::Finished);
        }
        Ok(if stepped > 0 {
            Progress::Stepped
        } else {
            Progress::Blocked
        })
    }
}

/// Steps per loop iteration at most (heartbeats and host messages are served in between).
const STEP_BUDGET: usize = 1024;

enum Progress {
    /// Nothing pending.
    Idle,
    /// Some steps taken, more pending.
    Stepped,
    /// The pending sample is complete.
    Finished,
    /// Pending steps wait for estimate credit.
    Blocked,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::stepper::{ConfigBlobError, StepperError};

    #[test]
    fn bad_options_are_errors() {
        let stop = AtomicBool::new(false);
        let mut f = |_: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
            Err(StepperError::Blob(ConfigBlobError::Decode(
                postcard::Error::DeserializeBadEncoding,
            )))
        };
        let o = KernelOptions::new("t_rn_badopt").publish_every(0);
        assert!(matches!(
            run_kernel(&o, &mut f, &stop),
            Err(RunnerError::PublishEveryZero)
        ));
    }
}

//! The host end of the link (`drilltwin host`): send the configuration, stream surface samples to the
//! kernel runner over iceoryx2, receive estimates, and account for every message.
//!
//! # Flow control: back-pressure, not silent loss
//! iceoryx2's safe overflow would overwrite the oldest sample in the runner's buffer when the
//! kernel falls behind. The default [`FlowControl::Credit`] prevents that: the host publishes
//! sample `seq` only if `seq < ack + window`, where `ack` is the runner's `ack_next_seq` (from its
//! heartbeat, or `input_seq + 1` of the newest estimate). The window is clamped to half the
//! runner's buffer ([`super::transport::SAMPLE_BUFFER`]), so even a resend after a reconnect cannot
//! overflow it. A slow kernel therefore slows the host down: the host pulls the next sample from
//! its source only when it has credit (the source — a file, a socket — buffers), and the stalls
//! are counted in [`HostReport::credit_stalls`]. [`FlowControl::Overwrite`] is the alternative
//! for a feed that must never wait: the host publishes freely, overwritten samples show up as
//! gaps in the seq the runner receives and are counted as `dropped` on every estimate.
//!
//! Estimates are back-pressured the same way in the other direction: the host acknowledges the
//! next estimate seq it expects in its heartbeat (sent at least every 128 drained estimates),
//! and the runner publishes at most `estimate_window` (default `ESTIMATE_BUFFER / 2`) beyond it,
//! pausing its catch-up otherwise ([`super::kernel_end::KernelOptions::estimate_window`]). This
//! matters for slow feeds: one 1 Hz sample at `dt = 1 ms` yields 1000 steps in a burst, and a
//! descheduled host would otherwise lose the oldest estimates. With the window disabled, lost
//! estimates are still never silent: the host counts gaps in [`EstimateMsg::seq`]
//! ([`HostReport::estimates_lost`], [`HostEvent::EstimateGap`]).
//!
//! # Where counting starts, and takeovers
//! Every host heartbeat carries `resend_from`, the first sample seq the host would (re)send to a
//! runner taking its session over. A runner starts counting a new session (drops included) from
//! the first host heartbeat it receives for it, and announces `RUNNING` only then (see
//! [`super::kernel_end`]): [`ConfigMsg::first_seq`] alone would be stale for a runner restarted
//! within the peer timeout, since the configuration service hands late subscribers the host's
//! last message. A `RUNNING` heartbeat for our session from another runner instance (or a new
//! incarnation of the session in the same runner, [`Heartbeat::epoch`]) is a takeover: the
//! previous runner is reported lost at once, without waiting for the peer timeout.
//!
//! # Accounting across runners
//! The unacknowledged samples are kept (and resent) until a runner *heartbeat* acknowledges them
//! (an estimate's `input_seq` only moves the credit: its sample may still be half-stepped). Each
//! runner incarnation reports exact counters for the seq range it covered, so at any time
//! `published == consumed + rejected + dropped + not_resent - recounted + unacknowledged`
//! ([`HostReport::unaccounted`] is the difference, 0 unless there is a bug), where `not_resent`
//! counts seqs between two incarnations that no runner saw (only possible with
//! [`FlowControl::Overwrite`], whose resend ring is bounded) and `recounted` seqs two
//! incarnations both counted.
//!
//! # Liveness
//! The runner is considered gone after `peer_timeout` (500 ms) without a heartbeat, or at once
//! when it announces its shutdown. The host reports it ([`HostEvent::KernelLost`]), keeps its
//! unacknowledged samples, re-publishes the configuration, and when a runner serves its session
//! again ([`HostEvent::Reconnected`]) resends the unacknowledged samples and continues.
//!
//! # A busy kernel
//! A runner serving another host's live session refuses ours (see [`super::kernel_end`]). While
//! unserved, a host that sees the runner's heartbeat serving another session for
//! `BUSY_TIMEOUTS` (3) peer timeouts gives up with [`LiveError::KernelBusy`] ("kernel busy with
//! session X"); a host that vanished is timed out by the runner after one peer timeout, so the
//! next host is still served.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use drilltwin_shared::config::{CONFIG_BLOB_MAX, fnv1a64};
use drilltwin_shared::wire::{
    ConfigMsg, EstimateMsg, Heartbeat, RunnerOptions, SurfaceSample, peer_state, role,
};
use thiserror::Error;

use super::transport::{
    self as ipc, Clock, HostPorts, Idler, IpcError, IpcOptions, SAMPLE_BUFFER, WaitStrategy,
};
use crate::source::{IterSource, Pull, SampleSource};

/// How the host keeps the runner's input buffer from overflowing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlowControl {
    /// At most `window` samples beyond the runner's acknowledgement (back-pressure).
    Credit {
        /// Samples in flight (clamped to `1 ..= SAMPLE_BUFFER / 2`).
        window: usize,
    },
    /// Publish without waiting; overwritten samples are counted by the runner as `dropped`.
    Overwrite,
}

impl Default for FlowControl {
    fn default() -> Self {
        FlowControl::Credit { window: 64 }
    }
}

/// Options of [`run_host`] (builder style).
#[derive(Debug, Clone)]
pub struct HostOptions {
    /// IPC instance, heartbeat, timeout, wait strategy.
    pub ipc: IpcOptions,
    /// The configuration sent to the runner (postcard [`drilltwin_shared::Config`]).
    pub config_blob: Vec<u8>,
    /// Flow control.
    pub flow: FlowControl,
    /// Give up with [`LiveError::NoKernel`] if no runner serves the session for this long
    /// (at start or after losing it). `None` waits forever.
    pub connect_timeout: Option<Duration>,
    /// Test hook: on stop, vanish without a goodbye heartbeat (emulates SIGKILL in-process).
    #[cfg(test)]
    pub(crate) silent_stop: bool,
}

impl HostOptions {
    /// Options for IPC instance `instance` sending `config_blob`.
    pub fn new(instance: impl Into<String>, config_blob: Vec<u8>) -> Self {
        Self {
            ipc: IpcOptions::new(instance),
            config_blob,
            flow: FlowControl::default(),
            connect_timeout: Some(Duration::from_secs(10)),
            #[cfg(test)]
            silent_stop: false,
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
    /// Set the flow control.
    pub fn flow(mut self, f: FlowControl) -> Self {
        self.flow = f;
        self
    }
    /// Set (or clear) the connect timeout.
    pub fn connect_timeout(mut self, t: Option<Duration>) -> Self {
        self.connect_timeout = t;
        self
    }
}

/// Something the host noticed, passed to [`HostHandler::on_event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HostEvent {
    /// A runner accepted the configuration and serves this session.
    Connected {
        /// Runner instance id.
        kernel_instance: u64,
        /// Its options.
        runner: RunnerOptions,
    },
    /// The runner's heartbeat went silent (killed, hung) or it stopped serving this session.
    KernelLost {
        /// Time since its last heartbeat.
        silent_for: Duration,
    },
    /// The runner announced its shutdown.
    KernelStopped,
    /// A runner serves this session again; unacknowledged samples were resent.
    Reconnected {
        /// Runner instance id (differs from the previous one after a restart).
        kernel_instance: u64,
        /// Samples resent.
        resent: u64,
        /// Its options.
        runner: RunnerOptions,
    },
    /// Estimates were lost (gap in their seq).
    EstimateGap {
        /// Expected seq.
        expected: u64,
        /// Received seq.
        got: u64,
    },
}

/// Receives the host loop's output.
pub trait HostHandler {
    /// One estimate, in seq order.
    fn on_estimate(&mut self, e: &EstimateMsg);
    /// A liveness or accounting event (default: logged).
    fn on_event(&mut self, ev: &HostEvent) {
        match ev {
            HostEvent::KernelLost { .. } | HostEvent::EstimateGap { .. } => {
                log::warn!("{ev:?}")
            }
            _ => log::info!("{ev:?}"),
        }
    }
}

struct FnHandler<F: FnMut(&EstimateMsg)>(F);

impl<F: FnMut(&EstimateMsg)> HostHandler for FnHandler<F> {
    fn on_estimate(&mut self, e: &EstimateMsg) {
        (self.0)(e)
    }
}

/// Errors of [`run_host`].
#[derive(Debug, Error)]
pub enum LiveError {
    /// The configuration blob exceeds the wire limit.
    #[error("configuration blob of {len} bytes exceeds {max} bytes")]
    ConfigTooLarge {
        /// Blob length.
        len: usize,
        /// Limit.
        max: usize,
    },
    /// The runner's stepper factory rejected the configuration.
    #[error("the kernel rejected configuration {hash:016x} (see the kernel's log)")]
    ConfigRejected {
        /// Configuration hash.
        hash: u64,
    },
    /// No runner served the session within the connect timeout.
    #[error("no kernel runner served the session within {0:?}")]
    NoKernel(Duration),
    /// The runner serves another host's live session and refuses ours.
    #[error(
        "kernel busy with session {session:016x}: another host is streaming to instance `{instance}`; wait for it to finish, or start a kernel with another --instance"
    )]
    KernelBusy {
        /// The session the runner serves.
        session: u64,
        /// The instance.
        instance: String,
    },
    /// The IPC layer failed.
    #[error(transparent)]
    Ipc(#[from] IpcError),
}

/// What [`run_host`] did. `published == acknowledged`, `unaccounted() == 0` and
/// `estimates_lost == 0` on a clean run.
#[derive(Debug, Clone, Default)]
pub struct HostReport {
    /// This host's session id.
    pub session: u64,
    /// Hash of the configuration sent.
    pub config_hash: u64,
    /// Samples published (first transmissions).
    pub published: u64,
    /// Samples sent again after a reconnect.
    pub resent: u64,
    /// The highest acknowledgement (runner heartbeat or estimate `input_seq + 1`).
    pub kernel_ack: u64,
    /// The last runner heartbeat's acknowledgement: every seq below it was consumed, rejected
    /// or counted dropped by some runner.
    pub acknowledged: u64,
    /// Samples consumed (accepted and stepped), summed over every runner incarnation that served
    /// the session (each counted once, see the module docs).
    pub kernel_consumed: u64,
    /// Samples the runners rejected for a non-finite time stamp.
    pub kernel_rejected_nonfinite_time: u64,
    /// Samples the runners rejected for a time stamp behind the previous one.
    pub kernel_rejected_backwards_time: u64,
    /// Samples the runners counted missing (seq gaps: overwritten in their input buffer).
    pub kernel_dropped: u64,
    /// Seqs between two runner incarnations that neither covered (not resent after a reconnect:
    /// only with [`FlowControl::Overwrite`]).
    pub not_resent: u64,
    /// Seqs two runner incarnations both counted.
    pub recounted: u64,
    /// The options of the runner that served the session last.
    pub runner: Option<RunnerOptions>,
    /// Estimates received.
    pub estimates: u64,
    /// Estimates lost (gaps in seq).
    pub estimates_lost: u64,
    /// Estimates carrying another configuration hash.
    pub hash_mismatches: u64,
    /// Estimates of other sessions (ignored).
    pub foreign_estimates: u64,
    /// Times the runner was lost (timeout, stop, session dropped).
    pub kernel_losses: u64,
    /// Times a runner served the session again after a loss.
    pub reconnects: u64,
    /// Times the host had to wait for credit.
    pub credit_stalls: u64,
    /// Largest number of unacknowledged samples.
    pub max_in_flight: u64,
    /// The newest estimate.
    pub last_estimate: Option<EstimateMsg>,
    /// True if the loop ended on the stop flag rather than at the end of the input.
    pub stopped: bool,
}

impl HostReport {
    /// Samples the runners rejected (both reasons).
    pub fn kernel_rejected(&self) -> u64 {
        self.kernel_rejected_nonfinite_time + self.kernel_rejected_backwards_time
    }
    /// Published samples no runner acknowledged (in flight when the host stopped).
    pub fn unacknowledged(&self) -> u64 {
        self.published.saturating_sub(self.acknowledged)
    }
    /// `published - (consumed + rejected + dropped + not_resent - recounted + unacknowledged)`:
    /// 0 when every sample is accounted for.
    pub fn unaccounted(&self) -> i128 {
        let covered = i128::from(self.kernel_consumed)
            + i128::from(self.kernel_rejected())
            + i128::from(self.kernel_dropped)
            + i128::from(self.not_resent)
            - i128::from(self.recounted)
            + i128::from(self.unacknowledged());
        i128::from(self.published) - covered
    }
}

/// Per-incarnation counters of a runner.
#[derive(Debug, Clone, Copy, Default)]
struct Counts {
    consumed: u64,
    dropped: u64,
    rejected_nonfinite_time: u64,
    rejected_backwards_time: u64,
}

impl Counts {
    fn of(hb: &Heartbeat) -> Self {
        Self {
            consumed: hb.consumed,
            dropped: hb.dropped,
            rejected_nonfinite_time: hb.rejected_nonfinite_time,
            rejected_backwards_time: hb.rejected_backwards_time,
        }
    }
    fn plus(self, o: Self) -> Self {
        Self {
            consumed: self.consumed + o.consumed,
            dropped: self.dropped + o.dropped,
            rejected_nonfinite_time: self.rejected_nonfinite_time + o.rejected_nonfinite_time,
            rejected_backwards_time: self.rejected_backwards_time + o.rejected_backwards_time,
        }
    }
}

struct Host<'a, H: HostHandler> {
    opts: &'a HostOptions,
    ports: HostPorts,
    handler: &'a mut H,
    clock: Clock,
    instance: u64,
    session: u64,
    config: ConfigMsg,
    hb_seq: u64,
    next_hb: Instant,
    /// `expected_est` in the last heartbeat (the runner's estimate credit).
    hb_est_ack: u64,
    rep: HostReport,
    // link
    connected: bool,
    kernel_instance: Option<u64>,
    /// (instance, epoch) of the runner incarnation serving (or last served) the session.
    kernel_key: Option<(u64, u64)>,
    /// Counters of earlier incarnations, and of the current one.
    folded: Counts,
    current: Counts,
    /// The highest heartbeat acknowledgement: the ring keeps every seq from here on.
    ring_ack: u64,
    last_seen: Instant,
    unserved_since: Instant,
    /// While unserved: the other session a runner has been serving, and since when.
    busy_with: Option<(u64, Instant)>,
    kernel_estimates: u64,
    /// The runner's acknowledgement from its heartbeat alone (sent after a whole sample's
    /// steps, so together with `kernel_estimates` it tells when the session is drained).
    kernel_hb_ack: u64,
    // accounting
    ack: u64,
    next_seq: u64,
    expected_est: u64,
    ring: VecDeque<SurfaceSample>,
    resend_idx: usize,
    stalled: bool,
}

impl<H: HostHandler> Host<'_, H> {
    /// The first seq a runner taking the session over will be sent.
    fn resend_from(&self) -> u64 {
        self.ring
            .iter()
            .map(|s| s.seq)
            .find(|&q| q >= self.ring_ack)
            .unwrap_or(self.next_seq)
            .max(self.ring_ack.min(self.next_seq))
    }

    fn heartbeat(&mut self, state: u32) -> Result<(), IpcError> {
        let resend_from = self.resend_from();
        self.ports.hb.send(Heartbeat {
            seq: self.hb_seq,
            t_ns: self.clock.ns(),
            instance: self.instance,
            session: self.session,
            config_hash: self.config.hash,
            ack_next_seq: self.expected_est,
            consumed: self.rep.published,
            dropped: self.rep.estimates_lost,
            steps: 0,
            estimates: self.rep.estimates,
            resend_from,
            state,
            role: role::HOST,
            ..Heartbeat::default()
        })?;
        self.hb_seq += 1;
        self.hb_est_ack = self.expected_est;
        self.next_hb = Instant::now() + self.opts.ipc.heartbeat_period;
        if !self.connected {
            // Until a runner serves us: keep offering the configuration (history keeps the
            // newest copy for a runner that subscribes later).
            self.config.first_seq = resend_from;
            self.ports.config.send(self.config)?;
        }
        self.ports.wake.notify();
        Ok(())
    }

    fn lose(&mut self, ev: HostEvent) {
        if self.connected {
            self.connected = false;
            self.rep.kernel_losses += 1;
            self.unserved_since = Instant::now();
            self.handler.on_event(&ev);
        }
    }

    fn window(&self) -> u64 {
        match self.opts.flow {
            FlowControl::Credit { window } => window.clamp(1, SAMPLE_BUFFER / 2) as u64,
            FlowControl::Overwrite => u64::MAX,
        }
    }

    /// A runner incarnation we have not seen serves the session: fold the previous one's
    /// counters and check that the seq ranges they covered join up.
    fn new_incarnation(&mut self, hb: &Heartbeat) {
        self.folded = self.folded.plus(self.current);
        self.current = Counts::default();
        let prev_end = self.kernel_hb_ack;
        let start = hb.resend_from;
        if start > prev_end {
            self.rep.not_resent += start - prev_end;
        } else {
            self.rep.recounted += prev_end - start;
        }
        self.kernel_hb_ack = start;
        self.kernel_key = Some((hb.instance, hb.epoch));
        self.kernel_instance = Some(hb.instance);
        // Its estimate seq starts again at 0.
        self.expected_est = 0;
        self.kernel_estimates = 0;
    }

    fn on_kernel_hb(&mut self, hb: &Heartbeat) -> Result<(), LiveError> {
        let current = Some(hb.instance) == self.kernel_instance;
        if hb.state == peer_state::STOPPING && current {
            // Its goodbye carries no session (it ended them all first).
            self.lose(HostEvent::KernelStopped);
            return Ok(());
        }
        if hb.session != self.session {
            if self.connected && current {
                // Our runner dropped the session (it timed us out, or serves another host).
                let silent_for = self.last_seen.elapsed();
                self.lose(HostEvent::KernelLost { silent_for });
            }
            let serving =
                hb.session != 0 && matches!(hb.state, peer_state::RUNNING | peer_state::WAITING);
            self.busy_with = match self.busy_with {
                _ if self.connected || !serving => None,
                Some((s, since)) if s == hb.session => Some((s, since)),
                _ => Some((hb.session, Instant::now())),
            };
            return Ok(());
        }
        self.busy_with = None;
        let key = (hb.instance, hb.epoch);
        match hb.state {
            peer_state::RUNNING => {
                if self.connected && self.kernel_key != Some(key) {
                    // Another runner (or a new incarnation of the session) serves us: the one
                    // we streamed to is gone, e.g. restarted within the peer timeout.
                    let silent_for = self.last_seen.elapsed();
                    self.lose(HostEvent::KernelLost { silent_for });
                }
                if self.kernel_key != Some(key) {
                    self.new_incarnation(hb);
                }
                self.last_seen = Instant::now();
                let runner = RunnerOptions::from_heartbeat(hb);
                if !self.connected {
                    self.connected = true;
                    if self.rep.runner.is_none() {
                        self.handler.on_event(&HostEvent::Connected {
                            kernel_instance: hb.instance,
                            runner,
                        });
                    } else {
                        self.rep.reconnects += 1;
                        // Resend everything unacknowledged; the runner ignores duplicates.
                        self.resend_idx = 0;
                        let resent = self.ring.iter().filter(|s| s.seq >= self.ring_ack).count();
                        self.handler.on_event(&HostEvent::Reconnected {
                            kernel_instance: hb.instance,
                            resent: resent as u64,
                            runner,
                        });
                    }
                }
                self.rep.runner = Some(runner);
                self.ack = self.ack.max(hb.ack_next_seq);
                self.ring_ack = self.ring_ack.max(hb.ack_next_seq);
                self.kernel_hb_ack = hb.ack_next_seq;
                self.current = Counts::of(hb);
                self.kernel_estimates = hb.estimates;
            }
            peer_state::WAITING => {
                // A runner set up our session and waits for a heartbeat to synchronise on.
                if self.connected && current && self.kernel_key != Some(key) {
                    let silent_for = self.last_seen.elapsed();
                    self.lose(HostEvent::KernelLost { silent_for });
                }
                self.next_hb = Instant::now();
            }
            peer_state::CONFIG_REJECTED => {
                return Err(LiveError::ConfigRejected {
                    hash: hb.config_hash,
                });
            }
            _ => {}
        }
        Ok(())
    }

    fn on_estimate(&mut self, e: &EstimateMsg) {
        if e.session != self.session {
            self.rep.foreign_estimates += 1;
            return;
        }
        if e.seq > self.expected_est {
            self.rep.estimates_lost += e.seq - self.expected_est;
            self.handler.on_event(&HostEvent::EstimateGap {
                expected: self.expected_est,
                got: e.seq,
            });
        }
        self.expected_est = e.seq + 1;
        if e.config_hash != self.config.hash {
            self.rep.hash_mismatches += 1;
        }
        self.ack = self.ack.max(e.input_seq + 1);
        self.rep.estimates += 1;
        self.rep.last_estimate = Some(*e);
        self.handler.on_estimate(e);
    }

    /// Publish what credit allows; returns true if anything was sent. A source that has
    /// nothing yet sets `due` to when it expects its next sample.
    fn publish(
        &mut self,
        samples: &mut dyn SampleSource,
        exhausted: &mut bool,
        due: &mut Option<Instant>,
    ) -> Result<bool, IpcError> {
        *due = None;
        while self.ring.front().is_some_and(|s| s.seq < self.ring_ack) {
            self.ring.pop_front();
            self.resend_idx = self.resend_idx.saturating_sub(1);
        }
        if !self.connected {
            return Ok(false);
        }
        let mut sent = false;
        while let Some(s) = self.ring.get(self.resend_idx) {
            self.ports.samples.send(*s)?;
            self.resend_idx += 1;
            self.rep.resent += 1;
            sent = true;
        }
        let window = self.window();
        while !*exhausted {
            if self.next_seq >= self.ack.saturating_add(window) {
                if !self.stalled {
                    self.stalled = true;
                    self.rep.credit_stalls += 1;
                }
                break;
            }
            self.stalled = false;
            let mut s = match samples.pull() {
                Pull::Sample(s) => s,
                Pull::Pending(until) => {
                    *due = until;
                    break;
                }
                Pull::Done => {
                    *exhausted = true;
                    break;
                }
            };
            s.seq = self.next_seq;
            self.ports.samples.send(s)?;
            self.next_seq += 1;
            self.rep.published += 1;
            self.ring.push_back(s);
            if self.ring.len() > SAMPLE_BUFFER {
                self.ring.pop_front();
                self.resend_idx = self.resend_idx.saturating_sub(1);
            }
            self.resend_idx = self.ring.len();
            sent = true;
        }
        let in_flight = self.next_seq.saturating_sub(self.ack);
        self.rep.max_in_flight = self.rep.max_in_flight.max(in_flight);
        Ok(sent)
    }
}

/// Stream `samples` to the kernel runner of `opts.ipc.instance` and pass every estimate to
/// `on_estimate`, until the input is exhausted and fully accounted for (every sample acknowledged,
/// every estimate of the session received or counted lost), or until `stop` is set.
///
/// Each sample's `seq` is re-stamped with the host's publish counter (from 0, no gaps).
pub fn run_host(
    opts: &HostOptions,
    samples: impl Iterator<Item = SurfaceSample>,
    on_estimate: impl FnMut(&EstimateMsg),
    stop: &AtomicBool,
) -> Result<HostReport, LiveError> {
    let mut h = FnHandler(on_estimate);
    run_host_with(opts, samples, &mut h, stop)
}

/// [`run_host`] with a handler that also receives [`HostEvent`]s.
pub fn run_host_with<H: HostHandler>(
    opts: &HostOptions,
    samples: impl Iterator<Item = SurfaceSample>,
    handler: &mut H,
    stop: &AtomicBool,
) -> Result<HostReport, LiveError> {
    let mut src = IterSource(samples);
    run_host_source(opts, &mut src, handler, stop)
}

/// [`run_host_with`] for a [`SampleSource`] that may have nothing yet ([`Pull::Pending`]).
pub fn run_host_source<H: HostHandler>(
    opts: &HostOptions,
    samples: &mut dyn SampleSource,
    handler: &mut H,
    stop: &AtomicBool,
) -> Result<HostReport, LiveError> {
    if opts.config_blob.len() > CONFIG_BLOB_MAX {
        return Err(LiveError::ConfigTooLarge {
            len: opts.config_blob.len(),
            max: CONFIG_BLOB_MAX,
        });
    }
    let session = ipc::random_id();
    let config = ConfigMsg::new(session, &opts.config_blob).ok_or(LiveError::ConfigTooLarge {
        len: opts.config_blob.len(),
        max: CONFIG_BLOB_MAX,
    })?;
    let cfg = ipc::iox_config(&opts.ipc.instance)?;
    ipc::cleanup_stale(&cfg)?;
    let ports = HostPorts::open(&cfg, &opts.ipc)?;
    let now = Instant::now();
    let mut h = Host {
        opts,
        ports,
        handler,
        clock: Clock::new(),
        instance: ipc::random_id(),
        session,
        config,
        hb_seq: 0,
        next_hb: now,
        hb_est_ack: 0,
        rep: HostReport {
            session,
            config_hash: fnv1a64(&opts.config_blob),
            ..Default::default()
        },
        connected: false,
        kernel_instance: None,
        kernel_key: None,
        folded: Counts::default(),
        current: Counts::default(),
        ring_ack: 0,
        last_seen: now,
        unserved_since: now,
        busy_with: None,
        kernel_estimates: 0,
        kernel_hb_ack: 0,
        ack: 0,
        next_seq: 0,
        expected_est: 0,
        ring: VecDeque::new(),
        resend_idx: 0,
        stalled: false,
    };
    let mut exhausted = false;
    let mut due: Option<Instant> = None;
    let mut idler = Idler::new(opts.ipc.wait);
    h.heartbeat(peer_state::RUNNING)?;
    loop {
        if stop.load(Ordering::Relaxed) {
            h.rep.stopped = true;
            break;
        }
        let mut busy = false;
        while let Some(hb) = h.ports.kernel_hb.recv()? {
            busy = true;
            h.on_kernel_hb(&hb)?;
        }
        while let Some(e) = h.ports.estimates.recv()? {
            busy = true;
            h.on_estimate(&e);
        }
        if h.expected_est >= h.hb_est_ack + EST_ACK_STRIDE || h.expected_est < h.hb_est_ack {
            // Return estimate credit to the runner promptly.
            h.heartbeat(peer_state::RUNNING)?;
        }
        if h.publish(samples, &mut exhausted, &mut due)? {
            busy = true;
            h.ports.wake.notify();
        }
        if exhausted
            && h.connected
            && h.ring.is_empty()
            && h.kernel_hb_ack >= h.next_seq
            && h.kernel_estimates <= h.expected_est
        {
            break;
        }
        let now = Instant::now();
        if h.connected && now.duration_since(h.last_seen) > opts.ipc.peer_timeout {
            let silent_for = now.duration_since(h.last_seen);
            h.lose(HostEvent::KernelLost { silent_for });
            ipc::cleanup_dead(&h.ports.node);
        }
        if !h.connected
            && let Some((session, since)) = h.busy_with
            && now.duration_since(since) > opts.ipc.peer_timeout * BUSY_TIMEOUTS
        {
            return Err(LiveError::KernelBusy {
                session,
                instance: opts.ipc.instance.clone(),
            });
        }
        if !h.connected
            && let Some(t) = opts.connect_timeout
            && now.duration_since(h.unserved_since) > t
        {
            return Err(LiveError::NoKernel(t));
        }
        if now >= h.next_hb {
            if opts.ipc.wait == WaitStrategy::BusyPoll {
                h.ports.wake.drain()?;
            }
            h.heartbeat(peer_state::RUNNING)?;
        }
        if busy {
            idler.busy();
        } else {
            let deadline = due.map_or(h.next_hb, |d| d.min(h.next_hb));
            idler.idle(&h.ports.wake, deadline)?;
        }
    }
    h.rep.kernel_ack = h.ack;
    h.rep.acknowledged = h.kernel_hb_ack;
    let total = h.folded.plus(h.current);
    h.rep.kernel_consumed = total.consumed;
    h.rep.kernel_dropped = total.dropped;
    h.rep.kernel_rejected_nonfinite_time = total.rejected_nonfinite_time;
    h.rep.kernel_rejected_backwards_time = total.rejected_backwards_time;
    #[cfg(test)]
    if opts.silent_stop {
        return Ok(h.rep);
    }
    let state = if h.rep.stopped {
        peer_state::STOPPING
    } else {
        peer_state::FINISHED
    };
    h.heartbeat(state)?;
    Ok(h.rep)
}

/// A runner that serves another session for this many peer timeouts while we wait is busy
/// with a live host (a silent one it would have timed out after one peer timeout).
const BUSY_TIMEOUTS: u32 = 3;

/// Acknowledge drained estimates to the runner at least every this many.
const EST_ACK_STRIDE: u64 = 128;

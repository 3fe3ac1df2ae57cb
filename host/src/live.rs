//! The host-side loop (`drilltwin host`): send the configuration, stream surface samples to the
//! kernel runner over iceoryx2, receive estimates, and account for every message.
//!
//! # Flow control: back-pressure, not silent loss
//! iceoryx2's safe overflow would overwrite the oldest sample in the runner's buffer when the
//! kernel falls behind. The default [`FlowControl::Credit`] prevents that: the host publishes
//! sample `seq` only if `seq < ack + window`, where `ack` is the runner's `ack_next_seq` (from its
//! heartbeat, or `input_seq + 1` of the newest estimate). The window is clamped to half the
//! runner's buffer ([`crate::ipc::SAMPLE_BUFFER`]), so even a resend after a reconnect cannot
//! overflow it. A slow kernel therefore slows the host down: the host pulls the next sample from
//! its source only when it has credit (the source — a file, a socket — buffers), and the stalls
//! are counted in [`HostReport::credit_stalls`]. [`FlowControl::Overwrite`] is the alternative
//! for a feed that must never wait: the host publishes freely, overwritten samples show up as
//! gaps in the seq the runner receives and are counted as `dropped` on every estimate.
//!
//! Estimates are back-pressured the same way in the other direction: the host acknowledges the
//! next estimate seq it expects in its heartbeat (sent at least every 128 drained estimates),
//! and the runner publishes at most `estimate_window` (default `ESTIMATE_BUFFER / 2`) beyond it,
//! pausing its catch-up otherwise ([`crate::runner::KernelOptions::estimate_window`]). This
//! matters for slow feeds: one 1 Hz sample at `dt = 1 ms` yields 1000 steps in a burst, and a
//! descheduled host would otherwise lose the oldest estimates. With the window disabled, lost
//! estimates are still never silent: the host counts gaps in [`EstimateMsg::seq`]
//! ([`HostReport::estimates_lost`], [`HostEvent::EstimateGap`]).
//!
//! # Where counting starts, and takeovers
//! Every host heartbeat carries `resend_from`, the first sample seq the host would (re)send to a
//! runner taking its session over. A runner starts counting a new session (drops included) from
//! the first host heartbeat it receives for it, and announces `RUNNING` only then (see
//! [`crate::runner`]): [`ConfigMsg::first_seq`] alone would be stale for a runner restarted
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

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use drilltwin_shared::config::{CONFIG_BLOB_MAX, fnv1a64};
use drilltwin_shared::wire::{
    ConfigMsg, EstimateMsg, Heartbeat, SurfaceSample, interp_code, peer_state, role,
};
use thiserror::Error;

use crate::ipc::{
    self, Clock, HostPorts, Idler, IpcError, IpcOptions, SAMPLE_BUFFER, WaitStrategy,
};
use crate::runner::{self, Interpolation, KernelOptions, LagStepper, Stepper};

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

/// The runner options that shape the estimates, as a runner reports them in its heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunnerInfo {
    /// Between-sample input.
    pub interpolation: Option<Interpolation>,
    /// Publish interval of the session, steps.
    pub publish_every: u32,
    /// Gap that re-anchors the grid, s, as `f64::to_bits`.
    pub max_gap_s_bits: u64,
}

impl RunnerInfo {
    /// From a runner heartbeat.
    pub fn from_heartbeat(hb: &Heartbeat) -> Self {
        Self {
            interpolation: match hb.interp {
                interp_code::HOLD => Some(Interpolation::Hold),
                interp_code::LINEAR => Some(Interpolation::Linear),
                _ => None,
            },
            publish_every: hb.publish_every,
            max_gap_s_bits: hb.max_gap_s_bits,
        }
    }
    /// The gap that re-anchors the grid, s.
    pub fn max_gap_s(&self) -> f64 {
        f64::from_bits(self.max_gap_s_bits)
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
        runner: RunnerInfo,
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
        runner: RunnerInfo,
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
    /// Inconsistent options.
    #[error("invalid host options: {0}")]
    InvalidOptions(&'static str),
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
    pub runner: Option<RunnerInfo>,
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
            return Ok(());
        }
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
                let runner = RunnerInfo::from_heartbeat(hb);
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

/// What a [`SampleSource`] has for the host loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pull {
    /// The next sample.
    Sample(SurfaceSample),
    /// Nothing yet (a paced replay, a socket); ask again, at the latest at the given instant
    /// (`None`: the host polls at its own pace, at least every heartbeat period).
    Pending(Option<Instant>),
    /// The source is exhausted.
    Done,
}

/// A non-blocking sample source for [`run_host_source`]: a live feed or a paced replay must
/// never block the host loop (heartbeats, estimates, liveness run in the same loop).
pub trait SampleSource {
    /// The next sample, if one is available now.
    fn pull(&mut self) -> Pull;
}

/// Any iterator is a source that is always ready.
#[derive(Debug)]
pub struct IterSource<I>(pub I);

impl<I: Iterator<Item = SurfaceSample>> SampleSource for IterSource<I> {
    fn pull(&mut self) -> Pull {
        self.0.next().map_or(Pull::Done, Pull::Sample)
    }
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
    let config = ConfigMsg::new(session, &opts.config_blob)
        .ok_or(LiveError::InvalidOptions("configuration blob too large"))?;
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

/// Acknowledge drained estimates to the runner at least every this many.
const EST_ACK_STRIDE: u64 = 128;

/// The `q`-quantile (nearest rank, `0 < q ≤ 1`) of an ascending slice; 0 for an empty slice.
/// Shared by the latency statistics here and the step-time statistics of `drilltwin bench`.
pub fn percentile<T: Copy + Into<u64>>(sorted: &[T], q: f64) -> u64 {
    let n = sorted.len();
    if n == 0 {
        return 0;
    }
    let i = ((n as f64 * q).ceil() as usize).clamp(1, n) - 1;
    sorted[i].into()
}

/// Round-trip latency percentiles, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatencyStats {
    /// Round trips measured.
    pub n: usize,
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Maximum.
    pub max: u64,
}

impl LatencyStats {
    /// Percentiles of `v` (sorted in place).
    pub fn from_samples(v: &mut [u64]) -> Self {
        v.sort_unstable();
        let n = v.len();
        let at = |q: f64| percentile(v, q);
        Self {
            n,
            p50: at(0.5),
            p99: at(0.99),
            p999: at(0.999),
            max: v.last().copied().unwrap_or(0),
        }
    }
}

static RTT_RUN: AtomicU64 = AtomicU64::new(0);

/// Measure `n` host → runner → host round trips through the real runner loop (after 1,000
/// warm-up round trips): the host publishes one sample, the runner steps once (a [`LagStepper`]
/// with the sample spacing as `dt`) and publishes the estimate, the host receives it. Both sides
/// use `strategy`; each call uses its own iceoryx2 instance.
pub fn measure_round_trip(n: usize, strategy: WaitStrategy) -> Result<LatencyStats, LiveError> {
    const DT: f64 = 1e-3;
    const WARMUP: usize = 1000;
    let instance = format!(
        "rtt_{}_{}",
        std::process::id(),
        RTT_RUN.fetch_add(1, Ordering::Relaxed)
    );
    let notify = strategy != WaitStrategy::BusyPoll;
    let ipc_opts = IpcOptions::new(instance.clone())
        .wait(strategy)
        .notify_peer(notify);
    let kopts = KernelOptions::default()
        .ipc(ipc_opts.clone())
        .interpolation(Interpolation::Hold)
        .publish_every(1);
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let stop_k = stop.clone();
    let kernel = std::thread::spawn(move || {
        let mut factory = |_: &[u8]| -> Result<Box<dyn Stepper>, String> {
            Ok(Box::new(LagStepper::new(DT, 0.05)))
        };
        runner::run_kernel(&kopts, &mut factory, &stop_k)
    });
    let result = rtt_host(&ipc_opts, n, WARMUP, DT);
    stop.store(true, Ordering::Relaxed);
    let joined = kernel.join();
    let stats = result?;
    match joined {
        Ok(Ok(_)) => Ok(stats),
        Ok(Err(e)) => Err(LiveError::InvalidOptions(match e {
            runner::RunnerError::InvalidOptions(s) => s,
            runner::RunnerError::Ipc(_) => "kernel runner failed during the measurement",
        })),
        Err(_) => Err(LiveError::InvalidOptions("kernel runner thread panicked")),
    }
}

fn rtt_host(o: &IpcOptions, n: usize, warmup: usize, dt: f64) -> Result<LatencyStats, LiveError> {
    let cfg = ipc::iox_config(&o.instance)?;
    let mut ports = HostPorts::open(&cfg, o)?;
    let session = ipc::random_id();
    let config = ConfigMsg::new(session, b"rtt").ok_or(LiveError::InvalidOptions("config"))?;
    let mut idler = Idler::new(o.wait);
    let t_start = Instant::now();
    let mut next_offer = t_start;
    // Handshake: offer the configuration until the runner serves the session.
    'hs: loop {
        if t_start.elapsed() > Duration::from_secs(10) {
            return Err(LiveError::NoKernel(Duration::from_secs(10)));
        }
        if Instant::now() >= next_offer {
            ports.config.send(config)?;
            ports.hb.send(Heartbeat {
                session,
                state: peer_state::RUNNING,
                role: role::HOST,
                ..Heartbeat::default()
            })?;
            ports.wake.notify();
            next_offer = Instant::now() + Duration::from_millis(20);
        }
        while let Some(hb) = ports.kernel_hb.recv()? {
            if hb.session == session && hb.state == peer_state::RUNNING {
                break 'hs;
            }
        }
        idler.idle(&ports.wake, next_offer)?;
    }
    let mut lat = Vec::with_capacity(n);
    let mut last_hb = Instant::now();
    for i in 0..=(warmup + n) {
        let s = SurfaceSample {
            seq: i as u64,
            source_time_s: i as f64 * dt,
            surface_speed_rad_s: 12.0,
            valid: drilltwin_shared::Channels::all(),
            ..SurfaceSample::default()
        };
        let t0 = Instant::now();
        ports.samples.send(s)?;
        ports.wake.notify();
        if i == 0 {
            // The first sample only anchors the runner's clock: no step, no estimate.
            continue;
        }
        idler.busy();
        loop {
            let mut got = false;
            while let Some(e) = ports.estimates.recv()? {
                if e.input_seq == i as u64 {
                    got = true;
                }
            }
            if got {
                break;
            }
            if t0.elapsed() > Duration::from_secs(5) {
                return Err(LiveError::NoKernel(Duration::from_secs(5)));
            }
            idler.idle(&ports.wake, Instant::now() + Duration::from_millis(10))?;
        }
        let dt_ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if i > warmup {
            lat.push(dt_ns);
        }
        // Keep the runner's host timeout quiet, return its estimate credit (one estimate per
        // round trip) and drain its heartbeats.
        while ports.kernel_hb.recv()?.is_some() {}
        if i % 128 == 0 || last_hb.elapsed() > Duration::from_millis(50) {
            ports.hb.send(Heartbeat {
                session,
                state: peer_state::RUNNING,
                role: role::HOST,
                ack_next_seq: i as u64,
                ..Heartbeat::default()
            })?;
            if o.wait == WaitStrategy::BusyPoll {
                ports.wake.drain()?;
            }
            last_hb = Instant::now();
        }
    }
    ports.hb.send(Heartbeat {
        session,
        state: peer_state::FINISHED,
        role: role::HOST,
        ..Heartbeat::default()
    })?;
    ports.wake.notify();
    Ok(LatencyStats::from_samples(&mut lat))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::{
        KernelReport, Resampler, RunnerError, SessionEnd, SessionReport, run_kernel,
    };
    use drilltwin_shared::wire::Estimate;
    use drilltwin_shared::{Channels, Config};
    use std::sync::{Arc, Mutex};
    use std::thread::JoinHandle;

    const DT: f64 = 1e-3;
    const TAU: f64 = 0.05;

    fn feed(n: usize, spacing: f64) -> Vec<SurfaceSample> {
        (0..n)
            .map(|i| {
                let t = 100.0 + i as f64 * spacing;
                SurfaceSample {
                    seq: i as u64,
                    source_time_s: t,
                    surface_speed_rad_s: 10.0 + 3.0 * (t * 0.7).sin(),
                    wob_n: 1.4e5 + 1e3 * (t * 1.3).cos(),
                    surface_torque_nm: 1.0e4 + i as f64,
                    hook_load_n: 1.0e6,
                    valid: Channels::all(),
                    tool_on: u8::from(i % 7 == 0),
                    ..SurfaceSample::default()
                }
            })
            .collect()
    }

    /// The mock stepper called directly on the resampled input: what the IPC run must match.
    fn reference(samples: &[SurfaceSample], interp: Interpolation, k: u64) -> Vec<Estimate> {
        let mut r = Resampler::new(DT, interp, crate::runner::DEFAULT_MAX_GAP_S);
        let mut st = LagStepper::new(DT, TAU);
        let mut inputs = Vec::new();
        for s in samples {
            r.push(s, &mut inputs);
        }
        inputs
            .iter()
            .enumerate()
            .filter_map(|(i, u)| {
                let e = st.step(u);
                (i as u64 + 1).is_multiple_of(k).then_some(e)
            })
            .collect()
    }

    struct Kernel {
        stop: Arc<AtomicBool>,
        handle: JoinHandle<Result<KernelReport, RunnerError>>,
    }

    impl Kernel {
        fn spawn(opts: KernelOptions, work: Duration) -> Self {
            let stop = Arc::new(AtomicBool::new(false));
            let s = stop.clone();
            let handle = std::thread::spawn(move || {
                let mut factory = move |blob: &[u8]| -> Result<Box<dyn Stepper>, String> {
                    if blob == b"reject me" {
                        return Err("test rejection".into());
                    }
                    Ok(Box::new(LagStepper::new(DT, TAU).with_work(work)))
                };
                run_kernel(&opts, &mut factory, &s)
            });
            Self { stop, handle }
        }
        fn stop(self) -> KernelReport {
            // Give the runner time to read the host's last heartbeat (FINISHED/STOPPING) before it
            // is told to stop: the session's end reason is part of what these tests check, and
            // on a loaded 2-core CI machine the runner thread may not have been scheduled yet.
            std::thread::sleep(Duration::from_millis(1000));
            self.stop.store(true, Ordering::Relaxed);
            self.handle.join().unwrap().unwrap()
        }
    }

    fn blob() -> Vec<u8> {
        let mut buf = vec![0u8; CONFIG_BLOB_MAX];
        let n = postcard::to_slice(&Config::default(), &mut buf)
            .unwrap()
            .len();
        buf.truncate(n);
        buf
    }

    fn stream(opts: &HostOptions, samples: Vec<SurfaceSample>) -> (HostReport, Vec<EstimateMsg>) {
        let mut got = Vec::new();
        let stop = AtomicBool::new(false);
        let rep = run_host(opts, samples.into_iter(), |e| got.push(*e), &stop).unwrap();
        (rep, got)
    }

    fn only_session(k: &KernelReport) -> SessionReport {
        assert_eq!(k.sessions.len(), 1, "{:?}", k.sessions);
        k.sessions[0]
    }

    fn assert_matches_reference(got: &[EstimateMsg], want: &[Estimate]) {
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert_eq!(g.seq, i as u64);
            assert_eq!(&g.estimate, w, "estimate {i}");
        }
    }

    #[test]
    fn hundred_thousand_samples_all_accounted_and_identical() {
        let inst = "t_live_100k";
        let n = 100_000;
        // 1.5 dt apart: one or two steps per sample, off-grid sample times.
        let samples = feed(n, 1.5 * DT);
        let want = reference(&samples, Interpolation::Linear, 1);
        let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
        let cfg = blob();
        let t0 = Instant::now();
        let (h, got) = stream(&HostOptions::new(inst, cfg), samples);
        let elapsed = t0.elapsed();
        let kr = k.stop();
        let s = only_session(&kr);
        eprintln!(
            "100k samples, {} estimates in {elapsed:?}; {h:?}",
            got.len()
        );
        assert_eq!(h.published, n as u64);
        assert_eq!(h.kernel_ack, n as u64);
        assert_eq!((s.consumed, s.dropped, s.duplicates), (n as u64, 0, 0));
        assert_eq!(s.end, SessionEnd::Finished);
        assert_eq!(
            (h.estimates_lost, h.hash_mismatches, h.kernel_losses),
            (0, 0, 0)
        );
        assert!(h.max_in_flight <= 64);
        let hash = Config::default().hash64().unwrap();
        assert!(
            got.iter()
                .all(|e| e.config_hash == hash && e.session == h.session)
        );
        assert_eq!(got.last().unwrap().consumed, n as u64);
        assert_matches_reference(&got, &want);
        assert_eq!(s.resample.steps, want.len() as u64);
    }

    #[test]
    fn one_hz_and_hundred_hz_input_with_the_same_dt() {
        for (inst, hz, n, interp) in [
            ("t_live_1hz", 1.0, 30, Interpolation::Linear),
            ("t_live_100hz", 100.0, 3000, Interpolation::Hold),
        ] {
            let samples = feed(n, 1.0 / hz);
            let k_every = 10;
            let want = reference(&samples, interp, k_every);
            let kopts = KernelOptions::new(inst)
                .interpolation(interp)
                .publish_every(10);
            let k = Kernel::spawn(kopts, Duration::ZERO);
            let (h, got) = stream(&HostOptions::new(inst, blob()), samples.clone());
            let s = only_session(&k.stop());
            let span = samples[n - 1].source_time_s - samples[0].source_time_s;
            let steps = (span / DT).round() as u64;
            assert_eq!(s.resample.steps, steps, "{hz} Hz");
            assert_eq!(s.consumed, n as u64);
            assert_eq!(h.estimates, steps / k_every, "{h:?}");
            assert_matches_reference(&got, &want);
            // The twin caught up exactly to the newest sample, on the dt grid.
            let last = got.last().unwrap().estimate;
            assert!((last.input_time_s - samples[n - 1].source_time_s).abs() < 1e-9);
            assert!(got.iter().all(|e| e.step % k_every == 0));
        }
    }

    #[test]
    fn slow_kernel_back_pressure_loses_nothing() {
        let inst = "t_live_bp";
        let n = 2000;
        let samples = feed(n, DT);
        let want = reference(&samples, Interpolation::Linear, 1);
        let k = Kernel::spawn(KernelOptions::new(inst), Duration::from_micros(40));
        let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 4 });
        let (h, got) = stream(&opts, samples);
        let s = only_session(&k.stop());
        assert_eq!((s.consumed, s.dropped), (n as u64, 0));
        assert!(h.max_in_flight <= 4, "{h:?}");
        assert!(h.credit_stalls > 0, "the host never had to wait: {h:?}");
        assert_eq!(h.estimates_lost, 0);
        assert_matches_reference(&got, &want);
    }

    #[test]
    fn overwrite_mode_counts_every_drop() {
        let inst = "t_live_ovw";
        let n = 5000;
        let k = Kernel::spawn(KernelOptions::new(inst), Duration::from_micros(20));
        let opts = HostOptions::new(inst, blob()).flow(FlowControl::Overwrite);
        let (h, got) = stream(&opts, feed(n, DT));
        let s = only_session(&k.stop());
        assert!(s.dropped > 0, "buffer never overflowed: {s:?}");
        assert_eq!(s.consumed + s.dropped, n as u64, "{s:?}");
        assert_eq!(s.last_input_seq, Some(n as u64 - 1));
        assert_eq!(
            (h.kernel_consumed, h.kernel_dropped),
            (s.consumed, s.dropped)
        );
        let last = got.last().unwrap();
        assert_eq!((last.consumed, last.dropped), (s.consumed, s.dropped));
        assert_eq!(h.estimates_lost, 0);
    }

    #[test]
    fn next_host_is_served_after_a_host_vanishes() {
        let inst = "t_live_hostrst";
        let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
        // Host A vanishes (no goodbye) after 200 estimates.
        let mut a = HostOptions::new(inst, blob());
        a.silent_stop = true;
        let stop_a = AtomicBool::new(false);
        let mut n_a = 0;
        let ra = run_host(
            &a,
            feed(1_000_000, DT).into_iter(),
            |_| {
                n_a += 1;
                if n_a == 200 {
                    stop_a.store(true, Ordering::Relaxed);
                }
            },
            &stop_a,
        )
        .unwrap();
        assert!(ra.stopped);
        // Longer than the runner's host timeout (500 ms), shorter than the 1 s requirement.
        std::thread::sleep(Duration::from_millis(900));
        let samples = feed(1000, 1.5 * DT);
        let want = reference(&samples, Interpolation::Linear, 1);
        let mut other = Config::default();
        other.operation.surface_rpm = 90.0;
        let mut b_blob = vec![0u8; CONFIG_BLOB_MAX];
        let len = postcard::to_slice(&other, &mut b_blob).unwrap().len();
        b_blob.truncate(len);
        let (hb, got) = stream(&HostOptions::new(inst, b_blob), samples);
        let kr = k.stop();
        assert_eq!(kr.sessions.len(), 2, "{:?}", kr.sessions);
        assert_eq!(kr.sessions[0].end, SessionEnd::HostLost);
        assert_eq!(kr.host_timeouts, 1);
        assert_eq!(kr.sessions[1].end, SessionEnd::Finished);
        assert_eq!(kr.sessions[1].consumed, 1000);
        assert_eq!(kr.sessions[1].config_hash, other.hash64().unwrap());
        assert_ne!(ra.session, hb.session);
        assert_matches_reference(&got, &want);
    }

    #[derive(Default)]
    struct Events {
        list: Vec<(Instant, HostEvent)>,
        estimates: u64,
    }

    struct Recorder {
        ev: Arc<Mutex<Events>>,
        stop_kernel_at: u64,
        kernel_stop: Arc<AtomicBool>,
        stopped_at: Arc<Mutex<Option<Instant>>>,
    }

    impl HostHandler for Recorder {
        fn on_estimate(&mut self, _e: &EstimateMsg) {
            let mut ev = self.ev.lock().unwrap();
            ev.estimates += 1;
            if ev.estimates == self.stop_kernel_at {
                *self.stopped_at.lock().unwrap() = Some(Instant::now());
                self.kernel_stop.store(true, Ordering::Relaxed);
            }
        }
        fn on_event(&mut self, e: &HostEvent) {
            self.ev.lock().unwrap().list.push((Instant::now(), *e));
        }
    }

    #[test]
    fn kernel_restart_is_noticed_and_the_stream_resumes() {
        let inst = "t_live_kernrst";
        let n = 3000;
        let mut ko = KernelOptions::new(inst);
        ko.silent_stop = true;
        let k1 = Kernel::spawn(ko.clone(), Duration::from_micros(100));
        let ev = Arc::new(Mutex::new(Events::default()));
        let stopped_at = Arc::new(Mutex::new(None));
        let mut rec = Recorder {
            ev: ev.clone(),
            stop_kernel_at: 500,
            kernel_stop: k1.stop.clone(),
            stopped_at: stopped_at.clone(),
        };
        let host = std::thread::spawn(move || {
            let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
            let stop = AtomicBool::new(false);
            run_host_with(&opts, feed(n, DT).into_iter(), &mut rec, &stop)
        });
        let r1 = k1.handle.join().unwrap().unwrap();
        std::thread::sleep(Duration::from_millis(700));
        let k2 = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
        let h = host.join().unwrap().unwrap();
        let r2 = k2.stop();
        let ev = ev.lock().unwrap();
        let lost = ev
            .list
            .iter()
            .find(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
            .expect("kernel loss not reported");
        let notice = lost.0 - stopped_at.lock().unwrap().unwrap();
        eprintln!("kernel loss noticed after {notice:?}; {h:?}");
        assert!(notice < Duration::from_secs(1), "{notice:?}");
        assert!(
            ev.list
                .iter()
                .any(|(_, e)| matches!(e, HostEvent::Reconnected { .. }))
        );
        assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
        assert_eq!(h.published, n as u64);
        assert_eq!(h.kernel_ack, n as u64);
        assert_eq!(h.estimates_lost, 0);
        let s1 = only_session(&r1);
        let s2 = only_session(&r2);
        assert_eq!(s1.session, s2.session);
        assert_ne!(r1.instance, r2.instance);
        // No hole: the new runner starts at or before the first sample the old one missed.
        assert!(s2.first_input_seq.unwrap() <= s1.last_input_seq.unwrap() + 1);
        assert_eq!(s2.last_input_seq, Some(n as u64 - 1));
        assert_eq!(s2.dropped, 0);
    }

    #[test]
    fn kernel_restarted_at_once_counts_nothing_as_dropped() {
        // The restart race: a runner started within the peer timeout reads the host's last
        // configuration message (the service keeps it) with a stale first_seq. It must count
        // from the host's heartbeat instead, and the host must take the new runner over at once.
        let inst = "t_live_fastrst";
        let n = 3000;
        let mut ko = KernelOptions::new(inst);
        ko.silent_stop = true;
        let k1 = Kernel::spawn(ko, Duration::from_micros(100));
        let ev = Arc::new(Mutex::new(Events::default()));
        let mut rec = Recorder {
            ev: ev.clone(),
            stop_kernel_at: 500,
            kernel_stop: k1.stop.clone(),
            stopped_at: Arc::new(Mutex::new(None)),
        };
        let host = std::thread::spawn(move || {
            let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
            let stop = AtomicBool::new(false);
            run_host_with(&opts, feed(n, DT).into_iter(), &mut rec, &stop)
        });
        let r1 = k1.handle.join().unwrap().unwrap();
        // No pause: the new runner is up long before the host's 500 ms peer timeout.
        let k2 = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
        let h = host.join().unwrap().unwrap();
        let r2 = k2.stop();
        let (s1, s2) = (only_session(&r1), only_session(&r2));
        eprintln!("fast restart: {s1:?}\n{s2:?}\n{h:?}");
        assert_eq!((s1.dropped, s2.dropped, s2.rejected), (0, 0, 0));
        assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
        assert_eq!((h.published, h.acknowledged), (n as u64, n as u64));
        assert_eq!((h.kernel_dropped, h.not_resent, h.recounted), (0, 0, 0));
        assert_eq!(h.unaccounted(), 0);
        // Every sample accounted for: runner 1 covered 0.., runner 2 took over where the host
        // last saw runner 1's acknowledgement (at or before where runner 1 really got to) and
        // covered everything up to n, without a gap.
        assert_eq!(s1.start_seq, 0);
        assert!(
            s2.start_seq <= s1.consumed,
            "{} > {}",
            s2.start_seq,
            s1.consumed
        );
        assert_eq!(s2.start_seq + s2.consumed, n as u64);
        assert_eq!(h.kernel_consumed, n as u64);
        assert_eq!(s2.first_input_seq, Some(s2.start_seq));
        assert_eq!(s2.last_input_seq, Some(n as u64 - 1));
        assert_eq!(h.estimates_lost, 0);
        // The takeover was noticed without waiting for the peer timeout.
        let ev = ev.lock().unwrap();
        assert!(
            ev.list
                .iter()
                .any(|(_, e)| matches!(e, HostEvent::Reconnected { .. }))
        );
    }

    /// Not a test by itself: the kernel process that the kill -9 tests start (this test binary
    /// re-executed with `DT_CHILD_INSTANCE` set). Ends on SIGTERM/SIGINT.
    #[test]
    #[ignore]
    fn child_kernel_process() {
        let Ok(inst) = std::env::var("DT_CHILD_INSTANCE") else {
            return;
        };
        let stop = ipc::install_stop_signal_handler().unwrap();
        let mut factory = |_: &[u8]| -> Result<Box<dyn Stepper>, String> {
            Ok(Box::new(LagStepper::new(DT, TAU)))
        };
        let r = run_kernel(&KernelOptions::new(inst), &mut factory, stop).unwrap();
        let consumed: u64 = r.sessions.iter().map(|s| s.consumed).sum();
        println!(
            "CHILD-REPORT sessions={} consumed={consumed} dead={} removed={}",
            r.sessions.len(),
            r.cleanup.dead,
            r.cleanup.removed
        );
    }

    fn spawn_child_kernel(inst: &str) -> std::process::Child {
        std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--exact",
                "live::tests::child_kernel_process",
                "--ignored",
                "--nocapture",
            ])
            .env("DT_CHILD_INSTANCE", inst)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    }

    fn alive_nodes(inst: &str) -> u32 {
        ipc::cleanup_stale(&ipc::iox_config(inst).unwrap())
            .map(|r| r.alive)
            .unwrap_or(0)
    }

    fn wait_until(what: &str, mut f: impl FnMut() -> bool) {
        let t0 = Instant::now();
        while !f() {
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "timed out waiting for {what}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    #[test]
    fn stale_resources_of_a_killed_kernel_are_removed_at_start() {
        let inst = "t_live_stale";
        let mut child = spawn_child_kernel(inst);
        wait_until("child kernel", || alive_nodes(inst) >= 1);
        // Let it finish creating its services: a process killed *while creating* a service
        // leaves it "hanging in creation", which iceoryx2 cannot recover (see ipc docs).
        std::thread::sleep(Duration::from_millis(300));
        child.kill().unwrap(); // SIGKILL: no cleanup in the child
        child.wait().unwrap();
        let stop = AtomicBool::new(true);
        let mut f = |_: &[u8]| -> Result<Box<dyn Stepper>, String> {
            Ok(Box::new(LagStepper::new(DT, TAU)))
        };
        let r = run_kernel(&KernelOptions::new(inst), &mut f, &stop).unwrap();
        assert_eq!(
            (r.cleanup.dead, r.cleanup.removed),
            (1, 1),
            "{:?}",
            r.cleanup
        );
    }

    #[test]
    fn kill9_of_the_kernel_process_is_noticed_and_a_new_one_serves() {
        let inst = "t_live_kill9";
        let n = 4000;
        let mut k1 = spawn_child_kernel(inst);
        let ev = Arc::new(Mutex::new(Events::default()));
        let mut rec = Recorder {
            ev: ev.clone(),
            stop_kernel_at: u64::MAX,
            kernel_stop: Arc::new(AtomicBool::new(false)),
            stopped_at: Arc::new(Mutex::new(None)),
        };
        let host = std::thread::spawn(move || {
            let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
            let stop = AtomicBool::new(false);
            // Paced input (~2 kHz) so that the stream outlives the kill.
            let paced = feed(n, DT).into_iter().inspect(|_| {
                std::thread::sleep(Duration::from_micros(500));
            });
            run_host_with(&opts, paced, &mut rec, &stop)
        });
        wait_until("estimates", || ev.lock().unwrap().estimates >= 300);
        k1.kill().unwrap();
        let killed_at = Instant::now();
        k1.wait().unwrap();
        wait_until("loss report", || {
            ev.lock()
                .unwrap()
                .list
                .iter()
                .any(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
        });
        let k2 = spawn_child_kernel(inst);
        let h = host.join().unwrap().unwrap();
        // SIGTERM ends the new kernel cleanly (its own handler, not iceoryx2's).
        // SAFETY: plain kill(2) on our own child.
        unsafe { libc::kill(k2.id() as libc::pid_t, libc::SIGTERM) };
        let out = k2.wait_with_output().unwrap();
        assert!(out.status.success(), "{:?}", out.status);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let line = stdout
            .lines()
            .find(|l| l.starts_with("CHILD-REPORT"))
            .unwrap_or("");
        assert!(line.contains("sessions=1"), "{stdout}");
        let ev = ev.lock().unwrap();
        let lost = ev
            .list
            .iter()
            .find(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
            .unwrap();
        let notice = lost.0 - killed_at;
        eprintln!("kill -9 noticed after {notice:?}; {line}; {h:?}");
        assert!(notice < Duration::from_secs(1), "{notice:?}");
        assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
        assert_eq!(
            (h.published, h.kernel_ack, h.estimates_lost),
            (n as u64, n as u64, 0)
        );
    }

    #[test]
    fn rejected_config_and_missing_kernel_are_errors() {
        let inst = "t_live_reject";
        let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
        let stop = AtomicBool::new(false);
        let r = run_host(
            &HostOptions::new(inst, b"reject me".to_vec()),
            feed(10, DT).into_iter(),
            |_| {},
            &stop,
        );
        assert!(matches!(r, Err(LiveError::ConfigRejected { .. })), "{r:?}");
        assert_eq!(k.stop().configs_rejected, 1);

        let o = HostOptions::new("t_live_nokernel", blob())
            .connect_timeout(Some(Duration::from_millis(300)));
        let r = run_host(&o, feed(10, DT).into_iter(), |_| {}, &stop);
        assert!(matches!(r, Err(LiveError::NoKernel(_))), "{r:?}");
    }

    #[test]
    fn stop_flag_ends_the_host() {
        let stop = AtomicBool::new(true);
        let o = HostOptions::new("t_live_stop", blob());
        let r = run_host(&o, feed(10, DT).into_iter(), |_| {}, &stop).unwrap();
        assert!(r.stopped);
    }

    #[test]
    fn round_trip_latency() {
        let spin = |us| WaitStrategy::SpinThenBlock {
            spin: Duration::from_micros(us),
        };
        for strategy in [
            WaitStrategy::BusyPoll,
            WaitStrategy::default(),
            spin(0),
            spin(2000),
        ] {
            let s = measure_round_trip(2000, strategy).unwrap();
            eprintln!("RTT {strategy:?}: {s:?}");
            assert_eq!(s.n, 2000);
            assert!(s.p50 > 0 && s.p50 <= s.p99 && s.p99 <= s.p999 && s.p999 <= s.max);
        }
    }

    #[test]
    fn percentiles() {
        let mut v: Vec<u64> = (1..=1000).rev().collect();
        let s = LatencyStats::from_samples(&mut v);
        assert_eq!((s.p50, s.p99, s.p999, s.max), (500, 990, 999, 1000));
    }
}

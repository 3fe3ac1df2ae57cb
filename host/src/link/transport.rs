//! The transport of the link: iceoryx2 plumbing shared by the kernel end ([`super::kernel_end`])
//! and the host end ([`super::host_end`]): service names, the per-instance iceoryx2 prefix, node and port builders,
//! wait strategies, liveness clock, stale-resource cleanup and signal handling.
//!
//! # Services (all inside one iceoryx2 prefix per instance)
//!
//! | service | pattern | direction | payload | notes |
//! |---|---|---|---|---|
//! | [`SVC_SAMPLES`] | pub/sub | host → runner | [`SurfaceSample`] | buffer [`SAMPLE_BUFFER`], back-pressured by the host |
//! | [`SVC_CONFIG`] | pub/sub | host → runner | [`ConfigMsg`] | history 1: a late runner still gets it (possibly stale: a new session counts from the host's next heartbeat, see [`super::kernel_end`]) |
//! | [`SVC_HOST_HEARTBEAT`] | pub/sub | host → runner | [`Heartbeat`] | liveness + host state |
//! | [`SVC_ESTIMATES`] | pub/sub | runner → host | [`EstimateMsg`] | buffer [`ESTIMATE_BUFFER`], seq-checked by the host |
//! | [`SVC_KERNEL_HEARTBEAT`] | pub/sub | runner → host | [`Heartbeat`] | liveness + input acknowledgement |
//! | [`SVC_WAKE_KERNEL`], [`SVC_WAKE_HOST`] | event | either | – | wake-ups for [`WaitStrategy::SpinThenBlock`] |
//!
//! Both sides open every service with the same settings through this module, so either side may
//! start first (`open_or_create`).
//!
//! # Signals
//! Nodes are created with iceoryx2's signal handling **disabled** (its lazily installed handlers
//! would otherwise swallow Ctrl-C in a busy loop, DEPS-NOTES §1). Callers own the shutdown: pass
//! a stop flag, e.g. the one from [`install_stop_signal_handler`].
//!
//! # Liveness
//! Each side publishes a [`Heartbeat`] every `heartbeat_period` and treats the peer as gone when
//! none arrived for `peer_timeout` (defaults 50 ms / 500 ms, well inside the 1 s requirement).
//! On a timeout the side calls `try_cleanup_dead_nodes`, which removes a SIGKILLed peer's stale
//! ports from the services (iceoryx2's file-lock monitoring tells dead from alive). A clean
//! shutdown announces itself with [`drilltwin_shared::wire::peer_state::STOPPING`]/[`drilltwin_shared::wire::peer_state::FINISHED`], so the peer
//! does not have to wait for the timeout.
//!
//! # Stale resources
//! Every node creation (and [`cleanup_stale`], called by both loops at start) removes the
//! resources of nodes whose process died, so a restart after SIGKILL needs no manual cleanup.
//! One case iceoryx2 0.10 cannot repair: a process killed *while creating a service* (the first
//! few ms of a start) leaves that service "hanging in creation"; opening it fails with
//! `HangsInCreation` ([`IpcError::Service`]). Remedy, when nothing of the instance runs:
//! `rm /tmp/iceoryx2/services/dt_<instance>_*`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use drilltwin_shared::wire::{ConfigMsg, EstimateMsg, Heartbeat, SurfaceSample};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use thiserror::Error;

/// Surface samples, host → runner.
pub const SVC_SAMPLES: &str = "drilltwin/samples";
/// Configuration blob, host → runner.
pub const SVC_CONFIG: &str = "drilltwin/config";
/// Host heartbeat, host → runner.
pub const SVC_HOST_HEARTBEAT: &str = "drilltwin/host_heartbeat";
/// Estimates, runner → host.
pub const SVC_ESTIMATES: &str = "drilltwin/estimates";
/// Runner heartbeat (with the input acknowledgement), runner → host.
pub const SVC_KERNEL_HEARTBEAT: &str = "drilltwin/kernel_heartbeat";
/// Event the host notifies after publishing; the runner waits on it.
pub const SVC_WAKE_KERNEL: &str = "drilltwin/wake_kernel";
/// Event the runner notifies after publishing; the host waits on it.
pub const SVC_WAKE_HOST: &str = "drilltwin/wake_host";

/// Capacity of the runner's sample buffer. The host's credit window is clamped to it, so the
/// buffer can never overflow under [`super::host_end::FlowControl::Credit`].
pub const SAMPLE_BUFFER: usize = 256;
/// Capacity of the host's estimate buffer. Lossless as long as the runner cannot get more than
/// this many estimates ahead of the host (see [`super::host_end`] for the bound).
pub const ESTIMATE_BUFFER: usize = 2048;
/// Heartbeat buffer (only the newest heartbeat matters; older ones may be overwritten).
const HEARTBEAT_BUFFER: usize = 8;
/// Publishers per service: the live one plus room for stale ones of crashed peers that have not
/// been cleaned up yet.
const MAX_PUBLISHERS: usize = 4;
/// Subscribers per service (the peer, a stale one, and a monitor).
const MAX_SUBSCRIBERS: usize = 4;

/// Errors of the IPC layer. iceoryx2's own error values are kept as their `Debug` text, with the
/// service they concern.
#[derive(Debug, Error)]
pub enum IpcError {
    /// The instance name cannot be used as an iceoryx2 file-name prefix.
    #[error("invalid IPC instance name {0:?}: use 1–40 characters [A-Za-z0-9_-]")]
    InvalidInstance(String),
    /// The iceoryx2 node could not be created.
    #[error("cannot create iceoryx2 node: {0}")]
    Node(String),
    /// A service could not be opened or created (e.g. incompatible settings from another build).
    #[error("cannot open service {service}: {reason}")]
    Service {
        /// Service name.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// A publisher, subscriber, notifier or listener could not be created.
    #[error("cannot create port on {service}: {reason}")]
    Port {
        /// Service name.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Receiving failed.
    #[error("receive on {service} failed: {reason}")]
    Receive {
        /// Service name.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Sending failed.
    #[error("send on {service} failed: {reason}")]
    Send {
        /// Service name.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Waiting on the wake-up event failed.
    #[error("waiting on {service} failed: {reason}")]
    Wait {
        /// Service name.
        service: &'static str,
        /// iceoryx2's reason.
        reason: String,
    },
    /// Listing nodes for the stale-resource cleanup failed.
    #[error("cannot list iceoryx2 nodes: {0}")]
    NodeList(String),
    /// Installing the SIGINT/SIGTERM handler failed.
    #[error("cannot install signal handler: {0}")]
    Signal(std::io::Error),
    /// Another kernel runner already serves this instance ([`super::instance::KernelLock`]).
    #[error(
        "another kernel{} already serves instance `{instance}`: stop it first, or start this one with another --instance",
        .pid.map(|p| format!(" (pid {p})")).unwrap_or_default()
    )]
    KernelRunning {
        /// The instance.
        instance: String,
        /// The running kernel's pid, when it could be asked.
        pid: Option<u32>,
    },
    /// The instance lock could not be taken for another reason.
    #[error("cannot take the kernel lock of instance `{instance}`: {reason}")]
    Lock {
        /// The instance.
        instance: String,
        /// The OS error.
        reason: String,
    },
}

/// How a loop waits when it found nothing to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitStrategy {
    /// Spin on the subscribers (lowest latency, ~1.3 µs RTT hop here; burns a core).
    BusyPoll,
    /// Spin for `spin`, then block on the wake-up event until a peer notifies or the next
    /// periodic deadline (heartbeat) is due. ~6 µs p50 on this VM with `spin = 200 µs`.
    SpinThenBlock {
        /// How long to spin before blocking.
        spin: Duration,
    },
}

impl Default for WaitStrategy {
    fn default() -> Self {
        WaitStrategy::SpinThenBlock {
            spin: Duration::from_micros(200),
        }
    }
}

/// Which iceoryx2 world to join: everything of one runner/host pair lives under one prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IpcOptions {
    /// Instance name; becomes the iceoryx2 prefix `dt_<instance>_`. Runner and host must agree.
    pub instance: String,
    /// Publish a heartbeat at least this often.
    pub heartbeat_period: Duration,
    /// The peer is considered gone after this long without a heartbeat.
    pub peer_timeout: Duration,
    /// How to wait when idle.
    pub wait: WaitStrategy,
    /// Notify the peer's wake-up event after publishing. Required if the peer uses
    /// [`WaitStrategy::SpinThenBlock`]; may be switched off when both sides busy-poll.
    pub notify_peer: bool,
}

impl Default for IpcOptions {
    fn default() -> Self {
        Self {
            instance: "default".into(),
            heartbeat_period: Duration::from_millis(50),
            peer_timeout: Duration::from_millis(500),
            wait: WaitStrategy::default(),
            notify_peer: true,
        }
    }
}

impl IpcOptions {
    /// Defaults with this instance name.
    pub fn new(instance: impl Into<String>) -> Self {
        Self {
            instance: instance.into(),
            ..Self::default()
        }
    }
    /// Set the wait strategy.
    pub fn wait(mut self, w: WaitStrategy) -> Self {
        self.wait = w;
        self
    }
    /// Set the heartbeat period.
    pub fn heartbeat_period(mut self, d: Duration) -> Self {
        self.heartbeat_period = d;
        self
    }
    /// Set the peer timeout.
    pub fn peer_timeout(mut self, d: Duration) -> Self {
        self.peer_timeout = d;
        self
    }
    /// Notify the peer after publishing (default true).
    pub fn notify_peer(mut self, on: bool) -> Self {
        self.notify_peer = on;
        self
    }
}

/// The iceoryx2 configuration for `instance`: defaults with the prefix `dt_<instance>_`.
///
/// The config is built explicitly and always passed to iceoryx2, so iceoryx2 never looks for a
/// config file and never prints "No config file was loaded".
pub fn iox_config(instance: &str) -> Result<Config, IpcError> {
    let ok = !instance.is_empty()
        && instance.len() <= 40
        && instance
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
    if !ok {
        return Err(IpcError::InvalidInstance(instance.into()));
    }
    let prefix = format!("dt_{instance}_");
    let mut cfg = Config::default();
    cfg.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|_| IpcError::InvalidInstance(instance.into()))?;
    Ok(cfg)
}

/// What [`cleanup_stale`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CleanupReport {
    /// Live nodes in this prefix (other than the caller's).
    pub alive: u32,
    /// Dead nodes found (a crashed earlier run).
    pub dead: u32,
    /// Dead nodes whose resources were removed.
    pub removed: u32,
}

/// Remove the shared-memory resources of nodes in this prefix whose process died (SIGKILL,
/// crash). Safe to call at any time; live nodes are untouched.
pub fn cleanup_stale(cfg: &Config) -> Result<CleanupReport, IpcError> {
    let mut rep = CleanupReport::default();
    Node::<ipc::Service>::list(cfg, |st| {
        match st {
            NodeState::Alive(_) => rep.alive += 1,
            NodeState::Dead(view) => {
                rep.dead += 1;
                let name = view
                    .details()
                    .as_ref()
                    .map(|d| d.name().to_string())
                    .unwrap_or_default();
                match view.try_remove_stale_resources() {
                    Ok(()) => {
                        rep.removed += 1;
                        log::info!("removed stale iceoryx2 resources of dead node {name:?}");
                    }
                    Err(e) => log::warn!("cannot remove stale resources of node {name:?}: {e:?}"),
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(|e| IpcError::NodeList(format!("{e:?}")))?;
    Ok(rep)
}

fn node(cfg: &Config, name: &str) -> Result<Node<ipc::Service>, IpcError> {
    let name = NodeName::new(name).map_err(|e| IpcError::Node(format!("{e:?}")))?;
    NodeBuilder::new()
        .name(&name)
        .config(cfg)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| IpcError::Node(format!("{e:?}")))
}

fn svc_name(service: &'static str) -> Result<ServiceName, IpcError> {
    ServiceName::new(service).map_err(|e| IpcError::Service {
        service,
        reason: format!("{e:?}"),
    })
}

type PubSubFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

fn pubsub<T: std::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    service: &'static str,
    buffer: usize,
    history: usize,
) -> Result<PubSubFactory<T>, IpcError> {
    node.service_builder(&svc_name(service)?)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(buffer)
        .history_size(history)
        .enable_safe_overflow(true)
        .max_publishers(MAX_PUBLISHERS)
        .max_subscribers(MAX_SUBSCRIBERS)
        .open_or_create()
        .map_err(|e| IpcError::Service {
            service,
            reason: format!("{e:?}"),
        })
}

fn event(node: &Node<ipc::Service>, service: &'static str) -> Result<EventFactory, IpcError> {
    node.service_builder(&svc_name(service)?)
        .event()
        .open_or_create()
        .map_err(|e| IpcError::Service {
            service,
            reason: format!("{e:?}"),
        })
}

/// A publisher with its service name (for errors) and the factory that keeps the service open.
pub(crate) struct Tx<T: std::fmt::Debug + ZeroCopySend + 'static> {
    service: &'static str,
    port: Publisher<ipc::Service, T, ()>,
    _factory: PubSubFactory<T>,
}

impl<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> Tx<T> {
    fn open(
        node: &Node<ipc::Service>,
        service: &'static str,
        buffer: usize,
        history: usize,
    ) -> Result<Self, IpcError> {
        let factory = pubsub::<T>(node, service, buffer, history)?;
        let port = factory
            .publisher_builder()
            .create()
            .map_err(|e| IpcError::Port {
                service,
                reason: format!("{e:?}"),
            })?;
        Ok(Self {
            service,
            port,
            _factory: factory,
        })
    }

    /// Copy `msg` into shared memory and deliver it to every connected subscriber.
    pub(crate) fn send(&self, msg: T) -> Result<(), IpcError> {
        self.port
            .send_copy(msg)
            .map(|_| ())
            .map_err(|e| IpcError::Send {
                service: self.service,
                reason: format!("{e:?}"),
            })
    }
}

/// A subscriber with its service name (for errors).
pub(crate) struct Rx<T: std::fmt::Debug + ZeroCopySend + 'static> {
    service: &'static str,
    port: Subscriber<ipc::Service, T, ()>,
    _factory: PubSubFactory<T>,
}

impl<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> Rx<T> {
    fn open(
        node: &Node<ipc::Service>,
        service: &'static str,
        buffer: usize,
        history: usize,
    ) -> Result<Self, IpcError> {
        let factory = pubsub::<T>(node, service, buffer, history)?;
        let port = factory
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| IpcError::Port {
                service,
                reason: format!("{e:?}"),
            })?;
        Ok(Self {
            service,
            port,
            _factory: factory,
        })
    }

    /// The next message, if any (copied out of shared memory).
    pub(crate) fn recv(&self) -> Result<Option<T>, IpcError> {
        match self.port.receive() {
            Ok(Some(s)) => Ok(Some(*s)),
            Ok(None) => Ok(None),
            Err(e) => Err(IpcError::Receive {
                service: self.service,
                reason: format!("{e:?}"),
            }),
        }
    }
}

/// Wake-up event pair of one side: notify the peer, wait for the peer.
pub(crate) struct Wake {
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    listen_service: &'static str,
    notify: bool,
    notify_failures: u64,
    _n: EventFactory,
    _l: EventFactory,
}

impl Wake {
    fn open(
        node: &Node<ipc::Service>,
        notify_service: &'static str,
        listen_service: &'static str,
        notify: bool,
    ) -> Result<Self, IpcError> {
        let n = event(node, notify_service)?;
        let l = event(node, listen_service)?;
        let notifier = n.notifier_builder().create().map_err(|e| IpcError::Port {
            service: notify_service,
            reason: format!("{e:?}"),
        })?;
        let listener = l.listener_builder().create().map_err(|e| IpcError::Port {
            service: listen_service,
            reason: format!("{e:?}"),
        })?;
        Ok(Self {
            notifier,
            listener,
            listen_service,
            notify,
            notify_failures: 0,
            _n: n,
            _l: l,
        })
    }

    /// Wake the peer (if enabled). A failed notify (e.g. the peer just died) is counted, not
    /// fatal: liveness is decided by heartbeats.
    pub(crate) fn notify(&mut self) {
        if self.notify && self.notifier.notify().is_err() {
            self.notify_failures += 1;
            if self.notify_failures == 1 {
                log::warn!("notify failed (peer gone?); further failures are counted silently");
            }
        }
    }

    /// Drop pending wake-ups (busy-poll mode never blocks, so they would pile up).
    pub(crate) fn drain(&self) -> Result<(), IpcError> {
        self.listener
            .try_wait(|_| {})
            .map(|_| ())
            .map_err(|e| self.wait_err(e))
    }

    fn wait_err(&self, e: ListenerWaitError) -> IpcError {
        IpcError::Wait {
            service: self.listen_service,
            reason: format!("{e:?}"),
        }
    }

    /// Block until the peer notifies or `timeout` passes. A signal interrupting the wait is
    /// not an error (the caller checks its stop flag).
    pub(crate) fn block(&self, timeout: Duration) -> Result<(), IpcError> {
        match self.listener.timed_wait(|_| {}, timeout) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
            Err(e) => Err(self.wait_err(e)),
        }
    }
}

/// In [`WaitStrategy::SpinThenBlock`], spin without yielding for this long, then yield the CPU
/// on every poll until the spin phase ends.
const YIELD_AFTER: Duration = Duration::from_micros(20);

/// Idle handling for one loop: spin, then (optionally) block.
pub(crate) struct Idler {
    strategy: WaitStrategy,
    idle_since: Option<Instant>,
}

impl Idler {
    pub(crate) fn new(strategy: WaitStrategy) -> Self {
        Self {
            strategy,
            idle_since: None,
        }
    }

    /// The loop did some work: reset the spin phase.
    pub(crate) fn busy(&mut self) {
        self.idle_since = None;
    }

    /// The loop found nothing to do; wait at most until `deadline`.
    pub(crate) fn idle(&mut self, wake: &Wake, deadline: Instant) -> Result<(), IpcError> {
        let now = Instant::now();
        let since = *self.idle_since.get_or_insert(now);
        match self.strategy {
            WaitStrategy::BusyPoll => {
                std::hint::spin_loop();
                Ok(())
            }
            WaitStrategy::SpinThenBlock { spin } => {
                let idle_for = now.duration_since(since);
                if idle_for < spin {
                    // Yield after a short pure spin: when the peer shares our core (other load
                    // on a 2-vCPU box), pure spinning would keep it off the CPU for the whole
                    // spin phase (measured: ~420 µs RTT instead of a few µs).
                    if idle_for < YIELD_AFTER {
                        std::hint::spin_loop();
                    } else {
                        std::thread::yield_now();
                    }
                    Ok(())
                } else {
                    // A notify that arrived since our last poll is still pending, so this
                    // returns at once; no lost wake-up.
                    wake.block(deadline.saturating_duration_since(now))
                }
            }
        }
    }
}

/// The runner's ports.
pub(crate) struct KernelPorts {
    /// Samples from the host.
    pub(crate) samples: Rx<SurfaceSample>,
    /// Configuration from the host.
    pub(crate) config: Rx<ConfigMsg>,
    /// Host heartbeats.
    pub(crate) host_hb: Rx<Heartbeat>,
    /// Estimates to the host.
    pub(crate) estimates: Tx<EstimateMsg>,
    /// Own heartbeats.
    pub(crate) hb: Tx<Heartbeat>,
    /// Wake-ups.
    pub(crate) wake: Wake,
    /// The node (last: dropped after the ports).
    pub(crate) node: Node<ipc::Service>,
}

impl KernelPorts {
    /// Create the runner's node and open every service.
    pub(crate) fn open(cfg: &Config, opts: &IpcOptions) -> Result<Self, IpcError> {
        let node = node(cfg, "drilltwin-kernel")?;
        Ok(Self {
            samples: Rx::open(&node, SVC_SAMPLES, SAMPLE_BUFFER, 0)?,
            config: Rx::open(&node, SVC_CONFIG, 2, 1)?,
            host_hb: Rx::open(&node, SVC_HOST_HEARTBEAT, HEARTBEAT_BUFFER, 0)?,
            estimates: Tx::open(&node, SVC_ESTIMATES, ESTIMATE_BUFFER, 0)?,
            hb: Tx::open(&node, SVC_KERNEL_HEARTBEAT, HEARTBEAT_BUFFER, 0)?,
            wake: Wake::open(&node, SVC_WAKE_HOST, SVC_WAKE_KERNEL, opts.notify_peer)?,
            node,
        })
    }
}

/// The host's ports.
pub(crate) struct HostPorts {
    /// Samples to the runner.
    pub(crate) samples: Tx<SurfaceSample>,
    /// Configuration to the runner.
    pub(crate) config: Tx<ConfigMsg>,
    /// Own heartbeats.
    pub(crate) hb: Tx<Heartbeat>,
    /// Estimates from the runner.
    pub(crate) estimates: Rx<EstimateMsg>,
    /// Runner heartbeats.
    pub(crate) kernel_hb: Rx<Heartbeat>,
    /// Wake-ups.
    pub(crate) wake: Wake,
    /// The node (last: dropped after the ports).
    pub(crate) node: Node<ipc::Service>,
}

impl HostPorts {
    /// Create the host's node and open every service.
    pub(crate) fn open(cfg: &Config, opts: &IpcOptions) -> Result<Self, IpcError> {
        let node = node(cfg, "drilltwin-host")?;
        Ok(Self {
            samples: Tx::open(&node, SVC_SAMPLES, SAMPLE_BUFFER, 0)?,
            config: Tx::open(&node, SVC_CONFIG, 2, 1)?,
            hb: Tx::open(&node, SVC_HOST_HEARTBEAT, HEARTBEAT_BUFFER, 0)?,
            estimates: Rx::open(&node, SVC_ESTIMATES, ESTIMATE_BUFFER, 0)?,
            kernel_hb: Rx::open(&node, SVC_KERNEL_HEARTBEAT, HEARTBEAT_BUFFER, 0)?,
            wake: Wake::open(&node, SVC_WAKE_KERNEL, SVC_WAKE_HOST, opts.notify_peer)?,
            node,
        })
    }
}

/// Remove dead peers' ports from our services (cheap; called on a peer timeout).
pub(crate) fn cleanup_dead(node: &Node<ipc::Service>) {
    let st = node.try_cleanup_dead_nodes();
    if st.cleanups > 0 || st.failed_cleanups > 0 {
        log::info!(
            "cleaned up {} dead iceoryx2 node(s) ({} failed)",
            st.cleanups,
            st.failed_cleanups
        );
    }
}

/// A monotonic clock in ns since `start`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Clock {
    start: Instant,
}

impl Clock {
    pub(crate) fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
    pub(crate) fn ns(&self) -> u64 {
        u64::try_from(self.start.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }
}

/// A random non-zero 64-bit id (instance / session), from the std hasher's random keys, the pid
/// and the clock.
pub fn random_id() -> u64 {
    use std::collections::hash_map::RandomState;
    use std::hash::{BuildHasher, Hasher};
    let mut h = RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0),
    );
    h.finish().max(1)
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_stop_signal(_sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::SeqCst);
}

/// Install SIGINT and SIGTERM handlers that set (and only set) the returned flag, for
/// [`super::kernel_end::run_kernel`] / [`super::host_end::run_host`]. Both loops check the flag at least
/// every heartbeat period, so Ctrl-C and SIGTERM end them cleanly.
pub fn install_stop_signal_handler() -> Result<&'static AtomicBool, IpcError> {
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction with a plain handler and an empty mask is valid; the
        // handler only performs an atomic store.
        let rc = unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_stop_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(sig, &sa, std::ptr::null_mut())
        };
        if rc != 0 {
            return Err(IpcError::Signal(std::io::Error::last_os_error()));
        }
    }
    Ok(&STOP)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instance_names() {
        assert!(iox_config("t_ok-1").is_ok());
        assert!(matches!(iox_config(""), Err(IpcError::InvalidInstance(_))));
        assert!(matches!(
            iox_config("a/b"),
            Err(IpcError::InvalidInstance(_))
        ));
        assert!(matches!(
            iox_config(&"x".repeat(41)),
            Err(IpcError::InvalidInstance(_))
        ));
    }

    #[test]
    fn cleanup_on_empty_prefix_finds_nothing() {
        let cfg = iox_config("t_ipc_cleanup").unwrap();
        let rep = cleanup_stale(&cfg).unwrap();
        assert_eq!(rep.dead, 0);
    }

    #[test]
    fn both_sides_open_the_same_services() {
        let cfg = iox_config("t_ipc_open").unwrap();
        let o = IpcOptions::new("t_ipc_open");
        let k = KernelPorts::open(&cfg, &o).unwrap();
        let h = HostPorts::open(&cfg, &o).unwrap();
        let s = SurfaceSample {
            seq: 3,
            ..Default::default()
        };
        h.samples.send(s).unwrap();
        assert_eq!(k.samples.recv().unwrap(), Some(s));
        assert_eq!(k.samples.recv().unwrap(), None);
        let rep = cleanup_stale(&cfg).unwrap();
        assert_eq!((rep.alive, rep.dead), (2, 0));
    }

    #[test]
    fn random_ids_differ() {
        assert_ne!(random_id(), random_id());
        assert_ne!(random_id(), 0);
    }
}

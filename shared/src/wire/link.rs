//! The messages of the live link between the host and the kernel runner: the configuration
//! ([`ConfigMsg`]), the estimates with their accounting ([`EstimateMsg`]), the heartbeats
//! ([`Heartbeat`], [`role`], [`peer_state`]), and the runner options that shape the estimates
//! ([`Interpolation`], [`RunnerOptions`]).

// The derive macro and the trait it expands to (one name, two namespaces), from `super`.
#[cfg(feature = "iceoryx2")]
use super::ZeroCopySend;

use super::Estimate;
use crate::config::CONFIG_BLOB_MAX;

/// Kernel runner → host: one published estimate with its accounting.
///
/// Sequence numbers are per runner instance and session: `seq` counts published estimates from
/// 0 without gaps, so the host detects lost estimates by a jump in `seq`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.EstimateMsg.v1")
)]
#[repr(C)]
pub struct EstimateMsg {
    /// Estimate sequence number, from 0, no gaps on the sending side.
    pub seq: u64,
    /// `seq` of the newest [`super::SurfaceSample`] that went into this step.
    pub input_seq: u64,
    /// The host session this estimate belongs to (see [`ConfigMsg::session`]).
    pub session: u64,
    /// [`crate::config::fnv1a64`] of the configuration blob the stepper was built from.
    pub config_hash: u64,
    /// Step index within the session, from 1.
    pub step: u64,
    /// Wall time of this step's `step()` call, ns.
    pub step_time_ns: u64,
    /// Samples consumed so far in this session (including the one in `input_seq`).
    pub consumed: u64,
    /// Samples missing so far in this session (gaps in the received `seq`).
    pub dropped: u64,
    /// The twin's output.
    pub estimate: Estimate,
}

/// Who sent a [`Heartbeat`].
pub mod role {
    /// The kernel runner.
    pub const KERNEL: u32 = 1;
    /// The host.
    pub const HOST: u32 = 2;
}

/// The sender's state in a [`Heartbeat`] (`u32` on the wire: unknown values must be tolerated).
pub mod peer_state {
    /// Runner: up, no host session accepted yet (or the last one ended).
    pub const WAITING: u32 = 1;
    /// Runner: stepping for `session`. Host: streaming `session`.
    pub const RUNNING: u32 = 2;
    /// Runner: the configuration of `session` was rejected; nothing will be stepped for it.
    pub const CONFIG_REJECTED: u32 = 3;
    /// Host: every sample of `session` has been sent and accounted for; the session is over.
    pub const FINISHED: u32 = 4;
    /// Either side: shutting down (Ctrl-C, SIGTERM, stop requested).
    pub const STOPPING: u32 = 5;
}

/// Liveness and accounting, published periodically by both sides (and by the runner whenever
/// its input acknowledgement moves, which is what the host's back-pressure window runs on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.Heartbeat.v2")
)]
#[repr(C)]
pub struct Heartbeat {
    /// Heartbeat sequence number of this sender, from 0.
    pub seq: u64,
    /// Sender's monotonic clock, ns since it started.
    pub t_ns: u64,
    /// Random id of the sending process instance (changes on every restart).
    pub instance: u64,
    /// Session served (runner) or owned (host); 0 = none.
    pub session: u64,
    /// Hash of the configuration in use (0 = none).
    pub config_hash: u64,
    /// Runner: every sample with `seq < ack_next_seq` has been taken out of the input buffer
    /// (consumed or counted as dropped). Host: next expected estimate `seq`.
    pub ack_next_seq: u64,
    /// Runner: samples consumed (accepted and fully stepped) in this session, counted when
    /// acknowledged, so `consumed + rejected_* + dropped == ack_next_seq - resend_from`.
    /// Host: samples published.
    pub consumed: u64,
    /// Runner: samples missing (seq gaps) in this session. Host: estimates missing.
    pub dropped: u64,
    /// Runner: steps taken in this session. Host: 0.
    pub steps: u64,
    /// Runner: estimates published in this session. Host: estimates received.
    pub estimates: u64,
    /// Host: the first sample seq it will (re)send to a runner that takes its session over
    /// (the oldest unacknowledged one). A runner starting a session counts drops from the
    /// first of these it receives (heartbeats have no history, so it is never stale).
    /// Runner: the seq its session started counting from.
    pub resend_from: u64,
    /// Runner: incarnation of the session (changes when the runner restarts a session, e.g.
    /// after timing the host out), so the host can tell fresh counters from continued ones.
    /// Host: 0.
    pub epoch: u64,
    /// Runner: samples rejected in this session for a non-finite time stamp. Host: 0.
    pub rejected_nonfinite_time: u64,
    /// Runner: samples rejected in this session for a time stamp behind the previous one.
    /// Host: 0.
    pub rejected_backwards_time: u64,
    /// Runner: its gap that re-anchors the grid, s, as `f64::to_bits`. Host: 0.
    pub max_gap_s_bits: u64,
    /// Runner: publish interval in steps of the session. Host: 0.
    pub publish_every: u32,
    /// Runner: between-sample input, an [`Interpolation::code`]. Host: 0 (unknown).
    pub interp: u32,
    /// One of [`peer_state`].
    pub state: u32,
    /// One of [`role`].
    pub role: u32,
}

/// How the kernel runner forms the input of a step between two samples (`--interp`). On the
/// wire as its [`Interpolation::code`]: a [`Heartbeat`]'s `interp` and a recording's header
/// byte (0 there means unknown).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Interpolation {
    /// Zero-order hold of the previous sample.
    Hold = 1,
    /// Linear between the previous and the newest sample.
    #[default]
    Linear = 2,
}

impl Interpolation {
    /// Every variant, in the order of the command line's choices.
    pub const ALL: [Interpolation; 2] = [Interpolation::Linear, Interpolation::Hold];

    /// The wire code (1 hold, 2 linear).
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The variant of a wire code; `None` for 0 (unknown) or any other value.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Interpolation::Hold),
            2 => Some(Interpolation::Linear),
            _ => None,
        }
    }

    /// The command-line name (`hold`, `linear`).
    pub const fn name(self) -> &'static str {
        match self {
            Interpolation::Hold => "hold",
            Interpolation::Linear => "linear",
        }
    }

    /// The variant of a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == name)
    }
}

/// The kernel runner options that, with the configuration, determine the estimates: what a
/// runner reports in its [`Heartbeat`] and what a recording's header keeps, so that a replay
/// reproduces the run without being told.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunnerOptions {
    /// Between-sample input (`None`: unknown).
    pub interpolation: Option<Interpolation>,
    /// Publish interval of the session, steps.
    pub publish_every: u32,
    /// Gap that re-anchors the grid, s, as `f64::to_bits`.
    pub max_gap_s_bits: u64,
}

impl RunnerOptions {
    /// From a runner heartbeat.
    pub fn from_heartbeat(hb: &Heartbeat) -> Self {
        Self {
            interpolation: Interpolation::from_code(hb.interp),
            publish_every: hb.publish_every,
            max_gap_s_bits: hb.max_gap_s_bits,
        }
    }

    /// The gap that re-anchors the grid, s.
    pub fn max_gap_s(&self) -> f64 {
        f64::from_bits(self.max_gap_s_bits)
    }
}

/// Host → runner: the configuration, once per session, as a postcard blob.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "iceoryx2",
    derive(ZeroCopySend),
    type_name("drilltwin.ConfigMsg.v1")
)]
#[repr(C)]
pub struct ConfigMsg {
    /// Host session id (random, non-zero); a new value means a new host session.
    pub session: u64,
    /// [`crate::config::fnv1a64`] of `blob[..len]`.
    pub hash: u64,
    /// The first sample `seq` the host will (re)send to the runner that accepts this message:
    /// 0 for a new session, the first unacknowledged seq when a restarted runner takes over.
    /// Missing seqs are counted as dropped from here.
    pub first_seq: u64,
    /// Valid bytes in `blob`.
    pub len: u32,
    /// Explicit padding.
    pub _pad: u32,
    /// The postcard-encoded [`crate::Config`] (or any blob the runner's stepper factory takes).
    pub blob: [u8; CONFIG_BLOB_MAX],
}

impl ConfigMsg {
    /// A message carrying `blob`; `None` if it exceeds [`CONFIG_BLOB_MAX`].
    pub fn new(session: u64, blob: &[u8]) -> Option<Self> {
        if blob.len() > CONFIG_BLOB_MAX {
            return None;
        }
        let mut m = Self {
            session,
            hash: crate::config::fnv1a64(blob),
            first_seq: 0,
            len: blob.len() as u32,
            _pad: 0,
            blob: [0; CONFIG_BLOB_MAX],
        };
        m.blob[..blob.len()].copy_from_slice(blob);
        Some(m)
    }

    /// The valid part of the blob (empty if `len` is corrupt).
    pub fn bytes(&self) -> &[u8] {
        self.blob.get(..self.len as usize).unwrap_or(&[])
    }

    /// Does `hash` match the bytes?
    pub fn is_intact(&self) -> bool {
        (self.len as usize) <= CONFIG_BLOB_MAX && crate::config::fnv1a64(self.bytes()) == self.hash
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_codes_and_names() {
        for i in Interpolation::ALL {
            assert_eq!(Interpolation::from_code(u32::from(i.code())), Some(i));
            assert_eq!(Interpolation::from_name(i.name()), Some(i));
        }
        assert_eq!(
            (Interpolation::Hold.code(), Interpolation::Linear.code()),
            (1, 2)
        );
        assert_eq!(Interpolation::from_code(0), None);
        assert_eq!(Interpolation::from_code(3), None);
        assert_eq!(Interpolation::from_name("cubic"), None);
    }

    #[test]
    fn config_msg_round_trip() {
        let m = ConfigMsg::new(7, b"hello").unwrap();
        assert_eq!(m.bytes(), b"hello");
        assert!(m.is_intact());
        assert!(ConfigMsg::new(1, &[0u8; CONFIG_BLOB_MAX + 1]).is_none());
        let mut bad = m;
        bad.blob[0] ^= 1;
        assert!(!bad.is_intact());
    }
}

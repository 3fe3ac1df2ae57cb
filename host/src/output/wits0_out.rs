//! The estimates sent to the rig's EDR as WITS0 (`host --wits-out tcp://HOST:PORT |
//! listen://ADDR:PORT`): the record of [`super::wits0_record`], one frame every
//! `1 / --wits-out-hz` s of rig time (the estimate's input time: the rig's pace live, and
//! deterministic for a file; a time that goes back restarts the grid), the latest estimate at
//! that moment (sample and hold, no averaging: the severity is already a windowed figure).
//!
//! A dead EDR never blocks or stops the estimation: the host loop only formats the frame and
//! hands it to a sender thread through a bounded queue without waiting ([`Wits0Out::note`]);
//! the thread keeps the link up with the one reconnect logic of the WITS0 links
//! ([`crate::tcp_link::Reconnector`]: `tcp://` reconnects with back-off, `listen://` serves the
//! next client) and writes with a timeout. Every frame made is counted once, in
//! [`Wits0OutStats`]: sent, or dropped because no EDR was connected, because the queue was full
//! (the sender busy connecting or writing), or because its write failed. The summary line says
//! so ([`Wits0OutStats::line`]).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use drilltwin_shared::wire::EstimateMsg;

use super::wits0_record::EstimateRecord;
use crate::source::LinkStats;
use crate::tcp_link::{Poll, Reconnector};

/// Frames queued for the sender thread at most (the rest are dropped, counted).
const QUEUE: usize = 8;
/// A write that takes longer than this fails (the link is then treated as lost).
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);
/// How often the sender thread looks at its link while no frame comes.
const IDLE_POLL: Duration = Duration::from_millis(50);

/// Where the frames go (`--wits-out`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Wits0OutSpec {
    /// `tcp://HOST:PORT`: the host connects to the EDR.
    Connect(String),
    /// `listen://ADDR:PORT`: the EDR connects to the host.
    Listen(String),
}

impl std::str::FromStr for Wits0OutSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "bad --wits-out {s:?}: use tcp://HOST:PORT (connect to the EDR) or listen://ADDR:PORT (the EDR connects)"
            )
        };
        let (kind, addr) = s.split_once("://").ok_or_else(bad)?;
        if addr
            .rsplit_once(':')
            .is_none_or(|(h, p)| h.is_empty() || p.parse::<u16>().is_err())
        {
            return Err(bad());
        }
        match kind {
            "tcp" => Ok(Self::Connect(addr.to_string())),
            "listen" => Ok(Self::Listen(addr.to_string())),
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for Wits0OutSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Connect(a) => write!(f, "tcp://{a}"),
            Self::Listen(a) => write!(f, "listen://{a}"),
        }
    }
}

/// Counts of the frames made and what became of each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Wits0OutStats {
    /// Frames made (one per period of rig time with an estimate).
    pub frames: u64,
    /// Written to an EDR.
    pub sent: u64,
    /// Dropped: no EDR connected.
    pub dropped_disconnected: u64,
    /// Dropped: the queue to the sender was full (busy connecting or writing).
    pub dropped_busy: u64,
    /// Dropped: the write failed (the link was lost with it).
    pub dropped_write_failed: u64,
    /// The link's counters.
    pub link: LinkStats,
}

impl Wits0OutStats {
    /// Frames dropped, all reasons.
    pub fn dropped(&self) -> u64 {
        self.dropped_disconnected + self.dropped_busy + self.dropped_write_failed
    }

    /// The summary line: "WITS0 out listen://…: frames 60 | sent 52 | dropped 8 (no EDR
    /// connected 8, sender busy 0, write failed 0) | link: connects 2, …".
    pub fn line(&self, spec: &Wits0OutSpec) -> String {
        format!(
            "WITS0 out {spec}: frames {} | sent {} | dropped {} (no EDR connected {}, sender busy {}, write failed {}) | queued at the end {}{}",
            self.frames,
            self.sent,
            self.dropped(),
            self.dropped_disconnected,
            self.dropped_busy,
            self.dropped_write_failed,
            self.frames.saturating_sub(self.sent + self.dropped()),
            self.link.line()
        )
    }
}

/// The WITS0 output: the frame grid on the host loop's side, the sender thread behind it.
pub struct Wits0Out {
    spec: Wits0OutSpec,
    record: EstimateRecord,
    period_s: f64,
    next_due_s: Option<f64>,
    last_t_s: f64,
    tx: Option<SyncSender<String>>,
    shared: Arc<Mutex<Wits0OutStats>>,
    thread: Option<JoinHandle<()>>,
}

impl Wits0Out {
    /// Start the output: bind (`listen://`, an error if the address cannot be had) or start
    /// connecting (`tcp://`), and the sender thread. `hz` must be > 0.
    pub fn start(spec: Wits0OutSpec, record: EstimateRecord, hz: f64) -> anyhow::Result<Self> {
        anyhow::ensure!(
            hz.is_finite() && hz > 0.0 && hz <= 100.0,
            "--wits-out-hz {hz}: give a rate in (0, 100] Hz (EDRs take 1 Hz)"
        );
        let label = format!("WITS0 out {spec}");
        let initial = Duration::from_secs_f64(crate::source::wits0_link::DEFAULT_BACKOFF_INITIAL_S);
        let max = Duration::from_secs_f64(crate::source::wits0_link::DEFAULT_BACKOFF_MAX_S);
        let rc = match &spec {
            Wits0OutSpec::Connect(a) => Reconnector::connect(&label, a, initial, max),
            Wits0OutSpec::Listen(a) => {
                let rc = Reconnector::listen(&label, a, initial, max)?;
                if let Some(a) = rc.local_addr() {
                    eprintln!("{label}: waiting for an EDR on {a}");
                }
                rc
            }
        };
        let (tx, rx) = sync_channel::<String>(QUEUE);
        let shared = Arc::new(Mutex::new(Wits0OutStats::default()));
        let sh = shared.clone();
        let thread = std::thread::Builder::new()
            .name("wits0-out".into())
            .spawn(move || send_loop(rc, &rx, &sh))?;
        Ok(Self {
            spec,
            record,
            period_s: 1.0 / hz,
            next_due_s: None,
            last_t_s: f64::NEG_INFINITY,
            tx: Some(tx),
            shared,
            thread: Some(thread),
        })
    }

    /// One estimate from the host loop: a frame if one is due. Never waits.
    pub fn note(&mut self, m: &EstimateMsg) {
        let t = m.estimate.input_time_s;
        if !t.is_finite() {
            return;
        }
        // Time went back (a new segment, a re-anchored clock): a new grid.
        if t < self.last_t_s {
            self.next_due_s = None;
        }
        self.last_t_s = t;
        if self.next_due_s.is_some_and(|due| t < due) {
            return;
        }
        let due = self.next_due_s.unwrap_or(t);
        // The next slot after t on the grid (a gap skips the slots it covered).
        let k = ((t - due) / self.period_s).floor() + 1.0;
        self.next_due_s = Some(due + k * self.period_s);
        let mut frame = String::with_capacity(160);
        self.record.write_frame(&m.estimate, &mut frame);
        let busy = match self.tx.as_ref().map(|tx| tx.try_send(frame)) {
            Some(Ok(())) => false,
            Some(Err(TrySendError::Full(_) | TrySendError::Disconnected(_))) | None => true,
        };
        if let Ok(mut g) = self.shared.lock() {
            g.frames += 1;
            if busy {
                g.dropped_busy += 1;
            }
        }
    }

    /// Stop: the frames still queued are sent if an EDR is connected (dropped, counted,
    /// otherwise), then the counts.
    pub fn finish(mut self) -> Wits0OutStats {
        self.tx = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.stats()
    }

    /// The counts so far.
    pub fn stats(&self) -> Wits0OutStats {
        self.shared.lock().map(|g| *g).unwrap_or_default()
    }

    /// Where the frames go.
    pub fn spec(&self) -> &Wits0OutSpec {
        &self.spec
    }
}

/// Has the peer closed (or reset) the connection? Reads and discards what it sent (an EDR may
/// send its own keep-alive frames) without blocking.
fn peer_gone(s: &mut TcpStream) -> Option<String> {
    if let Err(e) = s.set_nonblocking(true) {
        return Some(e.to_string());
    }
    let mut buf = [0u8; 512];
    let gone = loop {
        match s.read(&mut buf) {
            Ok(0) => break Some("closed by the EDR".to_string()),
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break None,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => break Some(e.to_string()),
        }
    };
    if let Err(e) = s.set_nonblocking(false) {
        return Some(e.to_string());
    }
    gone
}

fn send_loop(mut rc: Reconnector, rx: &Receiver<String>, shared: &Mutex<Wits0OutStats>) {
    let bump = |f: &dyn Fn(&mut Wits0OutStats)| {
        if let Ok(mut g) = shared.lock() {
            f(&mut g);
        }
    };
    // The link and the frames it carried.
    let mut link: Option<(TcpStream, u64)> = None;
    let mut open = true;
    while open {
        if link.is_none()
            && let Poll::Up(s) = rc.poll()
        {
            let _ = s.set_nodelay(true);
            match s.set_write_timeout(Some(WRITE_TIMEOUT)) {
                Ok(()) => link = Some((s, 0)),
                Err(e) => rc.lost(0, &e.to_string()),
            }
        }
        if let Some((s, n)) = link.as_mut()
            && let Some(why) = peer_gone(s)
        {
            rc.lost(*n, &why);
            link = None;
        }
        let st = rc.stats();
        bump(&|g| g.link = st);
        let frame = match rx.recv_timeout(IDLE_POLL) {
            Ok(f) => f,
            Err(RecvTimeoutError::Timeout) => continue,
            Err(RecvTimeoutError::Disconnected) => {
                open = false;
                continue;
            }
        };
        let Some((s, n)) = link.as_mut() else {
            bump(&|g| g.dropped_disconnected += 1);
            continue;
        };
        match s.write_all(frame.as_bytes()).and_then(|()| s.flush()) {
            Ok(()) => {
                *n += 1;
                bump(&|g| g.sent += 1);
            }
            Err(e) => {
                bump(&|g| g.dropped_write_failed += 1);
                rc.lost(*n, &e.to_string());
                link = None;
            }
        }
    }
    // The queue is closed: what is left in it was drained above (recv gives every queued
    // frame before Disconnected).
    let st = rc.stats();
    bump(&|g| g.link = st);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::Wits0Units;
    use drilltwin_shared::Estimate;

    fn msg(t: f64) -> EstimateMsg {
        EstimateMsg {
            estimate: Estimate {
                input_time_s: t,
                ..Estimate::default()
            },
            ..EstimateMsg::default()
        }
    }

    #[test]
    fn specs_parse_and_bad_ones_say_what_to_give() {
        assert_eq!(
            "tcp://edr:5000".parse(),
            Ok(Wits0OutSpec::Connect("edr:5000".into()))
        );
        assert_eq!(
            "listen://0.0.0.0:7000"
                .parse::<Wits0OutSpec>()
                .unwrap()
                .to_string(),
            "listen://0.0.0.0:7000"
        );
        for bad in ["edr:5000", "udp://a:1", "tcp://a", "tcp://:1", "tcp://a:x"] {
            let e = bad.parse::<Wits0OutSpec>().unwrap_err();
            assert!(e.contains("tcp://HOST:PORT"), "{bad}: {e}");
        }
    }

    /// No EDR: every frame made on the rig-time grid (1 Hz over 0..=4.95 s: 5 frames; a time
    /// going back starts a new grid) is counted as dropped, none is lost from the books, and
    /// the host loop never waits.
    #[test]
    fn without_an_edr_frames_are_made_on_the_grid_and_counted_as_dropped() {
        let spec: Wits0OutSpec = "listen://127.0.0.1:0".parse().unwrap();
        let mut out = Wits0Out::start(
            spec.clone(),
            EstimateRecord::default_for(Wits0Units::Metric),
            1.0,
        )
        .unwrap();
        let t = std::time::Instant::now();
        for k in 0..100 {
            out.note(&msg(k as f64 * 0.05));
        }
        out.note(&msg(0.5));
        assert!(t.elapsed() < Duration::from_millis(500));
        let st = out.finish();
        assert_eq!(st.frames, 6, "{st:?}");
        assert_eq!(st.sent, 0);
        assert_eq!(st.dropped(), 6, "{st:?}");
        let line = st.line(&spec);
        assert!(line.contains("frames 6 | sent 0 | dropped 6"), "{line}");
        assert!(line.contains("queued at the end 0"), "{line}");
    }
}

//! A WITS0 stream as a source: TCP (connect or listen) or stdin, read by a thread (blocking
//! reads) and handed over through a bounded channel ([`Wits0Source`]).
//!
//! WITS0 frames carry no usable time (DATE/TIME items are not decoded), so they are stamped
//! either on a nominal grid `k / rate` (`--rate-hz`, deterministic) or by the receive clock.
//! Frames are partial updates: each is merged into the held surface state.
//!
//! # Units
//! The item codes are read with the record-01 item map of [`Wits0Units`] (`--wits-units
//! metric|fps`, default metric: [`ItemMap::record01_metric`] / [`ItemMap::record01_fps`]);
//! [`describe_items`] is the one line printed at start and at every connect.
//!
//! # Reconnect
//! The one reconnect logic of both WITS0 directions, [`crate::tcp_link::Reconnector`]: a
//! `tcp://` link that cannot be opened (refused, unreachable) or that drops is retried with
//! a bounded, doubling back-off ([`Wits0Link::backoff_initial`] 0.5 s → [`Wits0Link::backoff_max`]
//! 10 s, reset after a connection that delivered a frame); every attempt is printed. A
//! `listen://` source keeps listening after a client leaves and reads the next one. Neither
//! ends the host: only stdin (at its end) or a stop signal does. The parser is new for every
//! connection (a frame cut by the drop is counted as unterminated), the held surface state is
//! reset to invalid (no value from before the gap is carried over), and the frame counter —
//! and so the `--rate-hz` grid and the receive clock — runs on across connections.
//! The counts of connects, losses, failed attempts and time down are in
//! [`SourceStats::link`].
//!
//! # Pason handshake / keep-alive
//! A Pason EDR (DOCU225) sends WITS0 only once the peer has sent it a valid packet, and keeps
//! the link only while it goes on receiving them (RIG-DATA.md §3.1). Over TCP (both `tcp://` and
//! `listen://`) the host therefore writes [`KEEPALIVE_FRAME`] (`&&`, `0111-9999` — record 01
//! item 11 with the null value — `!!`) as soon as the link is up and then every
//! [`Wits0Link::keepalive`] (default [`DEFAULT_KEEPALIVE_S`] = 30 s, the period witskit's Pason
//! reader uses; `--wits-keepalive 0` turns it off). It is on by default because without it a
//! Pason feed is silent, while other WITS0 servers ignore a null-valued item. A failed write
//! ends the keep-alive (the read side reports the broken link); stdin has no return channel.

use std::io::Read;
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use super::{CountedSource, LinkStats, Pull, SampleSource, SourceSpec, SourceStats, TimeGate};
use crate::ingest::wits0::{ItemMap, Wits0Config, Wits0Reader};
use crate::ingest::{Channel, invalid_sample};
use crate::tcp_link::{Poll, Reconnector};

/// The Pason handshake / keep-alive frame.
pub const KEEPALIVE_FRAME: &[u8] = b"&&\r\n0111-9999\r\n!!\r\n";
/// Default keep-alive period, s (`--wits-keepalive`).
pub const DEFAULT_KEEPALIVE_S: f64 = 30.0;

/// First reconnect delay, s.
pub const DEFAULT_BACKOFF_INITIAL_S: f64 = 0.5;
/// Longest reconnect delay, s.
pub const DEFAULT_BACKOFF_MAX_S: f64 = 10.0;

/// The units a WITS0 feed sends (`--wits-units`): selects the record-01 item map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wits0Units {
    /// Metric: [`ItemMap::record01_metric`] (`KDN`, `KNM`, `M`, …).
    #[default]
    Metric,
    /// US oilfield (FPS): [`ItemMap::record01_fps`] (`KLB`, `KFLB`, `F`, …).
    Fps,
}

impl Wits0Units {
    /// As written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Wits0Units::Metric => "metric",
            Wits0Units::Fps => "fps",
        }
    }

    /// The item map for these units.
    pub fn item_map(self) -> ItemMap {
        match self {
            Wits0Units::Metric => ItemMap::record01_metric(),
            Wits0Units::Fps => ItemMap::record01_fps(),
        }
    }
}

impl std::str::FromStr for Wits0Units {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "metric" | "si" => Ok(Wits0Units::Metric),
            "fps" | "us" | "imperial" => Ok(Wits0Units::Fps),
            _ => Err(format!("unknown WITS0 units {s:?}: use metric or fps")),
        }
    }
}

/// One line saying which item feeds which channel in which unit, e.g.
/// `WITS0 units fps: 0114 hook_load [klbf], 0116 wob [klbf], …`.
pub fn describe_items(units: Wits0Units, map: &ItemMap) -> String {
    let items: Vec<String> = map
        .entries()
        .iter()
        .map(|e| format!("{:04} {} [{}]", e.code, e.channel.name(), e.unit.canonical))
        .collect();
    format!(
        "WITS0 units {} (--wits-units): {}",
        units.name(),
        items.join(", ")
    )
}

/// Options of a WITS0 link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wits0Link {
    /// Send [`KEEPALIVE_FRAME`] on connect and then this often (`None`: never).
    pub keepalive: Option<Duration>,
    /// The units of the feed (the item map).
    pub units: Wits0Units,
    /// First delay before a reconnect attempt (`tcp://`); doubled after each failure.
    pub backoff_initial: Duration,
    /// Longest delay between reconnect attempts.
    pub backoff_max: Duration,
}

impl Default for Wits0Link {
    fn default() -> Self {
        Self {
            keepalive: Some(Duration::from_secs_f64(DEFAULT_KEEPALIVE_S)),
            units: Wits0Units::Metric,
            backoff_initial: Duration::from_secs_f64(DEFAULT_BACKOFF_INITIAL_S),
            backoff_max: Duration::from_secs_f64(DEFAULT_BACKOFF_MAX_S),
        }
    }
}

/// Write [`KEEPALIVE_FRAME`] to `w` now and every `period` until a write fails or `done` is
/// set (checked at least every 100 ms). Returns the frames written.
fn keepalive_loop(mut w: impl std::io::Write, period: Duration, done: &AtomicBool) -> u64 {
    let mut sent = 0;
    let mut next = Instant::now();
    while !done.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= next {
            if let Err(e) = w.write_all(KEEPALIVE_FRAME).and_then(|()| w.flush()) {
                log::warn!("WITS0 keep-alive stopped after {sent} frames: {e}");
                break;
            }
            sent += 1;
            next = now + period;
        }
        std::thread::sleep(
            next.saturating_duration_since(now)
                .min(Duration::from_millis(100)),
        );
    }
    sent
}

fn start_keepalive(s: &TcpStream, link: Wits0Link) -> anyhow::Result<Option<Arc<AtomicBool>>> {
    let Some(period) = link.keepalive else {
        return Ok(None);
    };
    let w = s
        .try_clone()
        .context("cannot clone the WITS0 socket for the keep-alive")?;
    let done = Arc::new(AtomicBool::new(false));
    let d = done.clone();
    std::thread::Builder::new()
        .name("wits0-keepalive".into())
        .spawn(move || {
            let n = keepalive_loop(w, period, &d);
            log::info!("WITS0 keep-alive: {n} frames sent");
        })
        .context("cannot start the WITS0 keep-alive thread")?;
    Ok(Some(done))
}

/// What the reader thread shares with the source: the counters it keeps.
#[derive(Debug, Default, Clone, Copy)]
struct ThreadStats {
    /// Malformed (discarded) frames, summed over every connection.
    rejected_parse: u64,
    /// Frames handed into the channel.
    sent: u64,
    link: LinkStats,
}

/// A WITS0 stream read by a thread.
pub struct Wits0Source {
    rx: Receiver<SurfaceSample>,
    shared: Arc<Mutex<ThreadStats>>,
    done: Arc<AtomicBool>,
    gate: TimeGate,
    stats: SourceStats,
}

impl Drop for Wits0Source {
    fn drop(&mut self) {
        // Ends the reader thread's back-off and accept waits.
        self.done.store(true, Ordering::Relaxed);
    }
}

impl SampleSource for Wits0Source {
    fn pull(&mut self) -> Pull {
        loop {
            match self.rx.try_recv() {
                Ok(s) => {
                    self.stats.read += 1;
                    if self.gate.admit(s.source_time_s, &mut self.stats) {
                        return Pull::Sample(s);
                    }
                }
                Err(TryRecvError::Empty) => {
                    return Pull::Pending(Some(Instant::now() + Duration::from_millis(1)));
                }
                Err(TryRecvError::Disconnected) => return Pull::Done,
            }
        }
    }
}

impl CountedSource for Wits0Source {
    /// `read` counts every frame the thread produced (those still in the channel included,
    /// so they show as "waiting at the source") plus the discarded ones.
    fn stats(&self) -> SourceStats {
        let r = self.shared.lock().map(|g| *g).unwrap_or_default();
        SourceStats {
            read: r.sent.max(self.stats.read) + r.rejected_parse,
            rejected_parse: r.rejected_parse,
            link: r.link,
            ..self.stats
        }
    }
}

/// Where the reader thread gets its connections.
enum Feed {
    Stdin,
    /// `tcp://` or `listen://`: the one reconnect logic ([`crate::tcp_link`]).
    Net(Reconnector),
}

/// Sleep `d`, waking early if `done` is set. Returns false if it was.
fn sleep_unless(d: Duration, done: &AtomicBool) -> bool {
    let until = Instant::now() + d;
    while !done.load(Ordering::Relaxed) {
        let now = Instant::now();
        if now >= until {
            return true;
        }
        std::thread::sleep((until - now).min(Duration::from_millis(50)));
    }
    false
}

/// What a WITS0 session (`input`) should be warned about at start, once: a stdin replay without
/// `--rate-hz` (frames carry no time we decode, so rig time is the arrival time and a file is
/// squeezed into the time it takes to read), and a config with the tool on while the item map
/// has no tool-state channel (the twin then runs with the tool off).
pub fn start_warnings(
    input: &SourceSpec,
    rate_hz: Option<f64>,
    units: Wits0Units,
    tool_enabled: bool,
) -> Vec<String> {
    let mut w = Vec::new();
    if *input == SourceSpec::Wits0Stdin && rate_hz.is_none() {
        w.push(
            "WITS0 on stdin without --rate-hz: DATE/TIME items (0105/0106) are not decoded, so \
             each frame's rig time is its arrival time; a file replayed this way is squeezed into \
             the time it takes to read (pass --rate-hz R, the rate the frames were written at)"
                .to_string(),
        );
    }
    let has_tool = units
        .item_map()
        .entries()
        .iter()
        .any(|e| e.channel == Channel::ToolOn);
    if tool_enabled && !has_tool {
        w.push(format!(
            "the config has the tool on (tool.enabled = true) but the WITS0 item map ({}) has no \
             tool-state channel: the twin runs with the tool OFF (health flag HELD_TOOL = 256 on every \
             estimate); use a CSV input with a tool_on column, or a config with tool.enabled = false",
            units.name()
        ));
    }
    w
}

/// A WITS0 source: `rate_hz` stamps frames at `k / rate_hz`, else by the receive clock; over
/// TCP with the keep-alive of `link`, reconnecting (`tcp://`) or accepting the next client
/// (`listen://`) when the link drops.
pub fn wits0_source(
    spec: &SourceSpec,
    rate_hz: Option<f64>,
    link: Wits0Link,
) -> anyhow::Result<Wits0Source> {
    let name = spec.to_string();
    let label = format!("WITS0 {name}");
    let mut feed = match spec {
        SourceSpec::Wits0Stdin => Feed::Stdin,
        SourceSpec::Wits0Tcp(addr) => Feed::Net(Reconnector::connect(
            &label,
            addr,
            link.backoff_initial,
            link.backoff_max,
        )),
        SourceSpec::Wits0Listen(addr) => {
            let rc = Reconnector::listen(&label, addr, link.backoff_initial, link.backoff_max)?;
            if let Some(a) = rc.local_addr() {
                eprintln!("waiting for a WITS0 client on {a}");
            }
            Feed::Net(rc)
        }
        SourceSpec::Csv(_) => anyhow::bail!("not a WITS0 source"),
    };
    let cfg = Wits0Config {
        items: link.units.item_map(),
        ..Wits0Config::default()
    };
    let units_line = describe_items(link.units, &cfg.items);
    if matches!(feed, Feed::Stdin) {
        eprintln!("{units_line}");
    }
    let (tx, rx) = sync_channel::<SurfaceSample>(1024);
    let shared = Arc::new(Mutex::new(ThreadStats::default()));
    let done = Arc::new(AtomicBool::new(false));
    let (sh, dn) = (shared.clone(), done.clone());
    std::thread::Builder::new()
        .name("wits0-reader".into())
        .spawn(move || {
            let t0 = Instant::now();
            let mut k = 0u64;
            let publish = |rc: &Reconnector| {
                if let Ok(mut g) = sh.lock() {
                    g.link = rc.stats();
                }
            };
            loop {
                let stream: Box<dyn Read + Send> = match &mut feed {
                    Feed::Stdin => Box::new(std::io::stdin()),
                    Feed::Net(rc) => {
                        let s = loop {
                            let p = rc.poll();
                            publish(rc);
                            match p {
                                Poll::Up(s) => break Some(s),
                                Poll::Wait(d) => {
                                    if !sleep_unless(d, &dn) {
                                        break None;
                                    }
                                }
                            }
                        };
                        let Some(s) = s else { break };
                        eprintln!("{units_line}");
                        match start_keepalive(&s, link) {
                            Ok(ka) => Box::new(KeepaliveStream { s, ka }),
                            Err(e) => {
                                log::warn!("{e:#}");
                                Box::new(KeepaliveStream { s, ka: None })
                            }
                        }
                    }
                };
                // Every connection starts from an invalid state and a fresh parser.
                let mut r = Wits0Reader::new(stream, cfg.clone());
                let mut held = invalid_sample(0, 0.0, 0.0);
                let mut frames = 0u64;
                let mut end = String::from("end of input");
                let mut receiver_gone = false;
                for item in r.by_ref() {
                    let f = match item {
                        Ok(f) => f,
                        Err(e) => {
                            end = e.to_string();
                            break;
                        }
                    };
                    let recv = t0.elapsed().as_secs_f64();
                    f.update.apply_to(&mut held);
                    held.seq = k;
                    held.source_time_s = rate_hz.map_or(recv, |r| k as f64 / r);
                    held.receive_time_s = recv;
                    if tx.send(held).is_err() {
                        receiver_gone = true;
                        break;
                    }
                    k += 1;
                    frames += 1;
                    if let Ok(mut g) = sh.lock() {
                        g.sent += 1;
                    }
                }
                let malformed = r.parser().stats().frames_malformed();
                if let Ok(mut g) = sh.lock() {
                    g.rejected_parse += malformed;
                }
                drop(r);
                let rc = match &mut feed {
                    Feed::Net(rc) if !receiver_gone && !dn.load(Ordering::Relaxed) => rc,
                    Feed::Net(_) => break,
                    Feed::Stdin => {
                        if end != "end of input" {
                            log::warn!("WITS0 input ends: {end}");
                        }
                        break;
                    }
                };
                rc.lost(frames, &end);
                publish(rc);
            }
        })
        .context("cannot start the WITS0 reader thread")?;
    Ok(Wits0Source {
        rx,
        shared,
        done,
        gate: TimeGate::default(),
        stats: SourceStats::default(),
    })
}

/// A TCP stream whose keep-alive thread is stopped when the stream is dropped.
struct KeepaliveStream {
    s: TcpStream,
    ka: Option<Arc<AtomicBool>>,
}

impl Read for KeepaliveStream {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.s.read(buf)
    }
}

impl Drop for KeepaliveStream {
    fn drop(&mut self) {
        if let Some(k) = &self.ka {
            k.store(true, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    /// A local "EDR": accepts the host's connection, records what the host writes, and sends
    /// WITS0 frames only after the first handshake arrived (as a Pason EDR does).
    /// When each keep-alive frame arrived, and every byte the host wrote.
    type Received = (Vec<Instant>, Vec<u8>);

    fn edr(frames: usize) -> (String, std::thread::JoinHandle<Received>) {
        use std::io::Write;
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = l.local_addr().unwrap().to_string();
        let h = std::thread::spawn(move || {
            let (mut s, _) = l.accept().unwrap();
            s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
            let t0 = Instant::now();
            let mut got = Vec::new();
            let mut at = Vec::new();
            let mut sent = 0;
            let mut buf = [0u8; 256];
            while t0.elapsed() < Duration::from_millis(1500) {
                match s.read(&mut buf) {
                    Ok(0) => break,
                    Ok(n) => {
                        got.extend_from_slice(&buf[..n]);
                        let frames_in = got
                            .windows(KEEPALIVE_FRAME.len())
                            .filter(|w| *w == KEEPALIVE_FRAME)
                            .count();
                        while at.len() < frames_in {
                            at.push(Instant::now());
                        }
                    }
                    Err(_) => {}
                }
                if !at.is_empty() && sent < frames {
                    s.write_all(b"&&\r\n0120120.0\r\n0114150.0\r\n!!\r\n")
                        .unwrap();
                    sent += 1;
                }
            }
            (at, got)
        });
        (addr, h)
    }

    #[test]
    fn pason_keepalive_frames_arrive_on_connect_and_periodically() {
        let (addr, edr_thread) = edr(5);
        let spec = SourceSpec::Wits0Tcp(addr);
        let t0 = Instant::now();
        let link = Wits0Link {
            keepalive: Some(Duration::from_millis(200)),
            ..Wits0Link::default()
        };
        let mut src = wits0_source(&spec, Some(1.0), link).unwrap();
        let (at, got) = edr_thread.join().unwrap();
        // Every byte the host wrote is a whole keep-alive frame.
        assert_eq!(got.len() % KEEPALIVE_FRAME.len(), 0, "{got:?}");
        assert_eq!(got.len() / KEEPALIVE_FRAME.len(), at.len());
        // The first on connect (generous bound for a loaded machine), then every ~200 ms over
        // the EDR's 1.5 s: at least 4 in all, not more than one per period.
        assert!(at[0] - t0 < Duration::from_millis(1000), "{:?}", at[0] - t0);
        assert!((4..=9).contains(&at.len()), "{} frames", at.len());
        for w in at.windows(2) {
            assert!(
                w[1] - w[0] >= Duration::from_millis(150),
                "{:?}",
                w[1] - w[0]
            );
        }
        // The EDR answered the handshake: its frames came through.
        let mut samples = 0;
        let t = Instant::now();
        // (The link then drops and is retried: the source does not end by itself.)
        while t.elapsed() < Duration::from_secs(10) && samples < 5 {
            match src.pull() {
                Pull::Sample(_) => samples += 1,
                Pull::Done => break,
                Pull::Pending(_) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        assert_eq!(samples, 5);
        assert_eq!(src.stats().read, 5);
    }

    /// Pull until `n` samples arrived or `timeout` passed.
    fn pull_n(src: &mut Wits0Source, n: usize, timeout: Duration) -> Vec<SurfaceSample> {
        let mut got = Vec::new();
        let t = Instant::now();
        while t.elapsed() < timeout && got.len() < n {
            match src.pull() {
                Pull::Sample(s) => got.push(s),
                Pull::Done => break,
                Pull::Pending(_) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        got
    }

    fn fast_link() -> Wits0Link {
        Wits0Link {
            keepalive: None,
            units: Wits0Units::Fps,
            backoff_initial: Duration::from_millis(20),
            backoff_max: Duration::from_millis(80),
        }
    }

    /// A server that is not up at first, then serves 3 frames (the last one cut), closes, and
    /// serves 2 more: the source reconnects, counts the cut frame as malformed, and carries on
    /// the `--rate-hz` grid.
    #[test]
    fn tcp_reconnects_with_backoff_and_counts_across_connections() {
        use std::io::Write;
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let addr = format!("127.0.0.1:{port}");
        let mut src =
            wits0_source(&SourceSpec::Wits0Tcp(addr.clone()), Some(10.0), fast_link()).unwrap();
        std::thread::sleep(Duration::from_millis(300));
        let l = TcpListener::bind(&addr).unwrap();
        let (mut s, _) = l.accept().unwrap();
        s.write_all(b"&&\r\n0114319.2\r\n0120120\r\n!!\r\n&&\r\n0114319.2\r\n!!\r\n&&\r\n0114")
            .unwrap();
        drop(s);
        let first = pull_n(&mut src, 2, Duration::from_secs(10));
        assert_eq!(first.len(), 2);
        // US units: 319.2 klbf.
        assert!((first[0].hook_load_n - 319.2 * 4_448.221_615_260_5).abs() < 1.0);
        let (mut s, _) = l.accept().unwrap();
        s.write_all(b"&&\r\n0116031.5\r\n!!\r\n&&\r\n0116031.5\r\n!!\r\n")
            .unwrap();
        drop(s);
        let second = pull_n(&mut src, 2, Duration::from_secs(10));
        assert_eq!(second.len(), 2);
        // A new connection starts from an invalid state: the hook load of before the gap is
        // not carried over; the grid runs on (frame 2 at 0.2 s).
        assert_eq!(second[0].valid.0 & drilltwin_shared::Channels::HOOK_LOAD, 0);
        assert!((second[0].source_time_s - 0.2).abs() < 1e-12);
        // Wait for the second loss to be counted.
        let t = Instant::now();
        while src.stats().link.losses < 2 && t.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(10));
        }
        let st = src.stats();
        assert_eq!(st.link.connects, 2, "{st:?}");
        assert_eq!(st.link.losses, 2, "{st:?}");
        assert!(st.link.connect_failures >= 2, "{st:?}");
        assert!(st.link.down_ms >= 200, "{st:?}");
        // 4 frames passed + 1 cut frame discarded = 5 read.
        assert_eq!((st.read, st.passed, st.rejected_parse), (5, 4, 1), "{st:?}");
    }

    #[test]
    fn units_parse_and_the_table_names_item_channel_and_unit() {
        assert_eq!("fps".parse(), Ok(Wits0Units::Fps));
        assert_eq!("METRIC".parse(), Ok(Wits0Units::Metric));
        assert!("furlongs".parse::<Wits0Units>().is_err());
        let fps = describe_items(Wits0Units::Fps, &Wits0Units::Fps.item_map());
        assert!(fps.starts_with("WITS0 units fps (--wits-units): "), "{fps}");
        assert!(fps.contains("0116 wob [klbf]"), "{fps}");
        assert!(fps.contains("0118 surface_torque [kft.lbf]"), "{fps}");
        let m = describe_items(Wits0Units::Metric, &Wits0Units::Metric.item_map());
        assert!(m.contains("0116 wob [kdaN]"), "{m}");
    }

    #[test]
    fn no_keepalive_when_switched_off() {
        let (addr, edr_thread) = edr(0);
        let link = Wits0Link {
            keepalive: None,
            ..Wits0Link::default()
        };
        let _src = wits0_source(&SourceSpec::Wits0Tcp(addr), None, link).unwrap();
        let (at, got) = edr_thread.join().unwrap();
        assert!(at.is_empty() && got.is_empty(), "{got:?}");
        assert_eq!(
            Wits0Link::default().keepalive,
            Some(Duration::from_secs(30))
        );
    }

    #[test]
    fn wits0_replay_and_tool_warnings_only_when_they_apply() {
        let stdin = SourceSpec::Wits0Stdin;
        let tcp = SourceSpec::Wits0Tcp("h:1".into());
        let w = start_warnings(&stdin, None, Wits0Units::Metric, true);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("without --rate-hz"), "{w:?}");
        assert!(w[1].contains("no tool-state channel"), "{w:?}");
        assert!(start_warnings(&stdin, Some(100.0), Wits0Units::Fps, false).is_empty());
        // A live feed is stamped by the receive clock on purpose: no replay warning.
        assert!(start_warnings(&tcp, None, Wits0Units::Metric, false).is_empty());
    }
}

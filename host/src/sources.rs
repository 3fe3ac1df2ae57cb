//! Input sources of `drilltwin host`: where surface samples come from, and how fast.
//!
//! | `--input` | source |
//! |---|---|
//! | `FILE.csv` (any path) | a CSV file ([`crate::ingest::csv`]), replayed per `--pace` |
//! | `wits0:tcp://HOST:PORT` | WITS0 from a TCP server (we connect) |
//! | `wits0:listen://ADDR:PORT` | WITS0 from the first client that connects to us |
//! | `wits0:-` | WITS0 on stdin |
//!
//! Every source is a non-blocking [`SampleSource`]: a paced file says when its next sample is
//! due; a WITS0 stream is read by a thread (blocking reads) and handed over through a bounded
//! channel, so a slow kernel back-pressures the socket rather than growing memory.
//!
//! WITS0 frames carry no usable time (DATE/TIME items are not decoded), so they are stamped
//! either on a nominal grid `k / rate` (`--rate-hz`, deterministic) or by the receive clock.
//! Frames are partial updates: each is merged into the held surface state.
//!
//! Before anything is sent, samples with a non-finite or backwards time are rejected here and
//! counted with their reason ([`SourceStats`]), so the kernel never has to.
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
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use crate::ingest::csv::{CsvOptions, CsvSurfaceReader};
use crate::ingest::invalid_sample;
use crate::ingest::wits0::{Wits0Config, Wits0Reader};
use crate::live::{Pull, SampleSource};

/// Where samples come from (`--input`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SourceSpec {
    /// A CSV file.
    Csv(PathBuf),
    /// WITS0 client: connect to `HOST:PORT`.
    Wits0Tcp(String),
    /// WITS0 server: listen on `ADDR:PORT`, read the first client.
    Wits0Listen(String),
    /// WITS0 on stdin.
    Wits0Stdin,
}

impl std::str::FromStr for SourceSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(rest) = s.strip_prefix("wits0:") {
            if rest == "-" {
                return Ok(SourceSpec::Wits0Stdin);
            }
            if let Some(a) = rest.strip_prefix("tcp://") {
                return Ok(SourceSpec::Wits0Tcp(a.to_string()));
            }
            if let Some(a) = rest.strip_prefix("listen://") {
                return Ok(SourceSpec::Wits0Listen(a.to_string()));
            }
            return Err(format!(
                "unknown WITS0 source {s:?}: use wits0:tcp://HOST:PORT, wits0:listen://ADDR:PORT or wits0:-"
            ));
        }
        Ok(SourceSpec::Csv(PathBuf::from(s)))
    }
}

/// How fast a file is replayed (`--pace`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// At rig pace (sample times in real time).
    Rig,
    /// `N` times rig pace.
    Factor(f64),
    /// As fast as the kernel consumes.
    Max,
}

impl std::str::FromStr for Pace {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rig" => Ok(Pace::Rig),
            "max" => Ok(Pace::Max),
            _ => s
                .strip_prefix('x')
                .and_then(|n| n.parse::<f64>().ok())
                .filter(|n| n.is_finite() && *n > 0.0)
                .map(Pace::Factor)
                .ok_or_else(|| format!("bad pace {s:?}: use rig, xN (e.g. x10) or max")),
        }
    }
}

/// Counts of a source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceStats {
    /// Rows / frames read.
    pub read: u64,
    /// Rows / frames that could not be used (unparseable, no time, discarded frames).
    pub rejected_parse: u64,
    /// Samples with a non-finite time stamp.
    pub rejected_nonfinite_time: u64,
    /// Samples whose time went backwards.
    pub rejected_backwards_time: u64,
    /// Samples handed to the host loop.
    pub passed: u64,
}

impl SourceStats {
    /// Every rejection.
    pub fn rejected(&self) -> u64 {
        self.rejected_parse + self.rejected_nonfinite_time + self.rejected_backwards_time
    }
}

/// A [`SampleSource`] with counters.
pub trait CountedSource: SampleSource {
    /// Counters so far.
    fn stats(&self) -> SourceStats;
    /// Faults injected, if this is a [`crate::faults::FaultySource`].
    fn faults(&self) -> Option<crate::faults::FaultStats> {
        None
    }
}

impl<T: SampleSource + ?Sized> SampleSource for Box<T> {
    fn pull(&mut self) -> Pull {
        (**self).pull()
    }
}

impl<T: CountedSource + ?Sized> CountedSource for Box<T> {
    fn stats(&self) -> SourceStats {
        (**self).stats()
    }
    fn faults(&self) -> Option<crate::faults::FaultStats> {
        (**self).faults()
    }
}

/// Rejects samples with a non-finite or backwards time (counting them).
#[derive(Debug, Default, Clone)]
struct TimeGate {
    last: Option<f64>,
}

impl TimeGate {
    fn admit(&mut self, t: f64, st: &mut SourceStats) -> bool {
        if !t.is_finite() {
            st.rejected_nonfinite_time += 1;
            return false;
        }
        if self.last.is_some_and(|l| t < l) {
            st.rejected_backwards_time += 1;
            return false;
        }
        self.last = Some(t);
        st.passed += 1;
        true
    }
}

/// Any iterator of samples, paced on its sample times.
pub struct PacedSource<I> {
    inner: I,
    pace: Pace,
    next: Option<SurfaceSample>,
    origin: Option<(f64, Instant)>,
    gate: TimeGate,
    stats: SourceStats,
    parse_rejects: Box<dyn Fn() -> u64>,
    done: bool,
}

impl<I: Iterator<Item = SurfaceSample>> PacedSource<I> {
    /// Pace `inner`; `parse_rejects` reports how many rows the iterator skipped so far.
    pub fn new(inner: I, pace: Pace, parse_rejects: Box<dyn Fn() -> u64>) -> Self {
        Self {
            inner,
            pace,
            next: None,
            origin: None,
            gate: TimeGate::default(),
            stats: SourceStats::default(),
            parse_rejects,
            done: false,
        }
    }
}

impl<I: Iterator<Item = SurfaceSample>> SampleSource for PacedSource<I> {
    fn pull(&mut self) -> Pull {
        loop {
            if self.next.is_none() {
                if self.done {
                    return Pull::Done;
                }
                match self.inner.next() {
                    Some(s) => {
                        self.stats.read += 1;
                        if self.gate.admit(s.source_time_s, &mut self.stats) {
                            self.next = Some(s);
                        }
                        continue;
                    }
                    None => {
                        self.done = true;
                        return Pull::Done;
                    }
                }
            }
            let s = self.next.expect("checked above");
            let speed = match self.pace {
                Pace::Max => None,
                Pace::Rig => Some(1.0),
                Pace::Factor(f) => Some(f),
            };
            if let Some(f) = speed {
                let (t0, w0) = *self.origin.get_or_insert((s.source_time_s, Instant::now()));
                let due = w0 + Duration::from_secs_f64(((s.source_time_s - t0) / f).max(0.0));
                if Instant::now() < due {
                    return Pull::Pending(Some(due));
                }
            }
            self.next = None;
            return Pull::Sample(s);
        }
    }
}

impl<I: Iterator<Item = SurfaceSample>> CountedSource for PacedSource<I> {
    fn stats(&self) -> SourceStats {
        SourceStats {
            rejected_parse: (self.parse_rejects)(),
            read: self.stats.read + (self.parse_rejects)(),
            ..self.stats
        }
    }
}

/// A CSV file source.
pub fn csv_source(path: &std::path::Path, pace: Pace) -> anyhow::Result<Box<dyn CountedSource>> {
    let reader = CsvSurfaceReader::from_path(path, CsvOptions::default())
        .with_context(|| format!("cannot read {}", path.display()))?;
    let skipped = Arc::new(Mutex::new(0u64));
    let sk = skipped.clone();
    struct It<R: Read> {
        r: CsvSurfaceReader<R>,
        skipped: Arc<Mutex<u64>>,
    }
    impl<R: Read> Iterator for It<R> {
        type Item = SurfaceSample;
        fn next(&mut self) -> Option<SurfaceSample> {
            let item = self.r.next();
            if let Ok(mut g) = self.skipped.lock() {
                *g = self.r.stats().rows_skipped;
            }
            match item {
                Some(Ok(s)) => Some(s),
                Some(Err(e)) => {
                    log::warn!("CSV input ends: {e}");
                    None
                }
                None => None,
            }
        }
    }
    let it = It { r: reader, skipped };
    Ok(Box::new(PacedSource::new(
        it,
        pace,
        Box::new(move || sk.lock().map(|g| *g).unwrap_or(0)),
    )))
}

/// The Pason handshake / keep-alive frame.
pub const KEEPALIVE_FRAME: &[u8] = b"&&\r\n0111-9999\r\n!!\r\n";
/// Default keep-alive period, s (`--wits-keepalive`).
pub const DEFAULT_KEEPALIVE_S: f64 = 30.0;

/// Options of a WITS0 TCP link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wits0Link {
    /// Send [`KEEPALIVE_FRAME`] on connect and then this often (`None`: never).
    pub keepalive: Option<Duration>,
}

impl Default for Wits0Link {
    fn default() -> Self {
        Self {
            keepalive: Some(Duration::from_secs_f64(DEFAULT_KEEPALIVE_S)),
        }
    }
}

/// Write [`KEEPALIVE_FRAME`] to `w` now and every `period` until a write fails or `done` is
/// set (checked at least every 100 ms). Returns the frames written.
fn keepalive_loop(
    mut w: impl std::io::Write,
    period: Duration,
    done: &std::sync::atomic::AtomicBool,
) -> u64 {
    use std::sync::atomic::Ordering;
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

fn start_keepalive(
    s: &TcpStream,
    link: Wits0Link,
) -> anyhow::Result<Option<Arc<std::sync::atomic::AtomicBool>>> {
    let Some(period) = link.keepalive else {
        return Ok(None);
    };
    let w = s
        .try_clone()
        .context("cannot clone the WITS0 socket for the keep-alive")?;
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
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

/// A WITS0 stream read by a thread.
pub struct Wits0Source {
    rx: Receiver<SurfaceSample>,
    shared: Arc<Mutex<SourceStats>>,
    gate: TimeGate,
    stats: SourceStats,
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
    fn stats(&self) -> SourceStats {
        let r = self.shared.lock().map(|g| *g).unwrap_or_default();
        SourceStats {
            read: self.stats.read + r.rejected_parse,
            rejected_parse: r.rejected_parse,
            ..self.stats
        }
    }
}

/// A WITS0 source: `rate_hz` stamps frames at `k / rate_hz`, else by the receive clock; over
/// TCP with the keep-alive of `link`.
pub fn wits0_source(
    spec: &SourceSpec,
    rate_hz: Option<f64>,
    link: Wits0Link,
) -> anyhow::Result<Wits0Source> {
    let mut keepalive = None;
    let reader: Box<dyn Read + Send> = match spec {
        SourceSpec::Wits0Stdin => Box::new(std::io::stdin()),
        SourceSpec::Wits0Tcp(addr) => {
            let s =
                TcpStream::connect(addr).with_context(|| format!("cannot connect to {addr}"))?;
            keepalive = start_keepalive(&s, link)?;
            Box::new(s)
        }
        SourceSpec::Wits0Listen(addr) => {
            let l = TcpListener::bind(addr).with_context(|| format!("cannot listen on {addr}"))?;
            eprintln!("waiting for a WITS0 client on {}", l.local_addr()?);
            let (s, peer) = l.accept().context("accept failed")?;
            eprintln!("WITS0 client {peer} connected");
            keepalive = start_keepalive(&s, link)?;
            Box::new(s)
        }
        SourceSpec::Csv(_) => anyhow::bail!("not a WITS0 source"),
    };
    let (tx, rx) = sync_channel::<SurfaceSample>(1024);
    let shared = Arc::new(Mutex::new(SourceStats::default()));
    let sh = shared.clone();
    std::thread::Builder::new()
        .name("wits0-reader".into())
        .spawn(move || {
            let t0 = Instant::now();
            let mut r = Wits0Reader::new(reader, Wits0Config::default());
            let mut held = invalid_sample(0, 0.0, 0.0);
            for (k, item) in (0u64..).zip(r.by_ref()) {
                let f = match item {
                    Ok(f) => f,
                    Err(e) => {
                        log::warn!("WITS0 input ends: {e}");
                        break;
                    }
                };
                let recv = t0.elapsed().as_secs_f64();
                f.update.apply_to(&mut held);
                held.seq = k;
                held.source_time_s = rate_hz.map_or(recv, |r| k as f64 / r);
                held.receive_time_s = recv;
                if tx.send(held).is_err() {
                    break;
                }
            }
            let st = r.parser().stats();
            if let Ok(mut g) = sh.lock() {
                g.rejected_parse = st.frames_malformed();
            }
            if let Some(k) = keepalive {
                k.store(true, std::sync::atomic::Ordering::Relaxed);
            }
        })
        .context("cannot start the WITS0 reader thread")?;
    Ok(Wits0Source {
        rx,
        shared,
        gate: TimeGate::default(),
        stats: SourceStats::default(),
    })
}

/// Open the source named by `spec`.
pub fn open(
    spec: &SourceSpec,
    pace: Pace,
    rate_hz: Option<f64>,
    link: Wits0Link,
) -> anyhow::Result<Box<dyn CountedSource>> {
    match spec {
        SourceSpec::Csv(p) => csv_source(p, pace),
        _ => Ok(Box::new(wits0_source(spec, rate_hz, link)?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_and_paces_parse() {
        assert_eq!("wits0:-".parse(), Ok(SourceSpec::Wits0Stdin));
        assert_eq!(
            "wits0:tcp://h:1".parse(),
            Ok(SourceSpec::Wits0Tcp("h:1".into()))
        );
        assert_eq!(
            "wits0:listen://0.0.0.0:5".parse(),
            Ok(SourceSpec::Wits0Listen("0.0.0.0:5".into()))
        );
        assert!("wits0:udp://x".parse::<SourceSpec>().is_err());
        assert_eq!("a.csv".parse(), Ok(SourceSpec::Csv("a.csv".into())));
        assert_eq!("x2.5".parse(), Ok(Pace::Factor(2.5)));
        assert_eq!("rig".parse(), Ok(Pace::Rig));
        assert!("x0".parse::<Pace>().is_err());
    }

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
        while t.elapsed() < Duration::from_secs(10) {
            match src.pull() {
                Pull::Sample(_) => samples += 1,
                Pull::Done => break,
                Pull::Pending(_) => std::thread::sleep(Duration::from_millis(5)),
            }
        }
        assert_eq!(samples, 5);
    }

    #[test]
    fn no_keepalive_when_switched_off() {
        let (addr, edr_thread) = edr(0);
        let link = Wits0Link { keepalive: None };
        let _src = wits0_source(&SourceSpec::Wits0Tcp(addr), None, link).unwrap();
        let (at, got) = edr_thread.join().unwrap();
        assert!(at.is_empty() && got.is_empty(), "{got:?}");
        assert_eq!(
            Wits0Link::default().keepalive,
            Some(Duration::from_secs(30))
        );
    }

    #[test]
    fn bad_times_are_rejected_and_pacing_waits() {
        let mk = |t: f64| SurfaceSample {
            source_time_s: t,
            ..SurfaceSample::default()
        };
        let v = vec![mk(0.0), mk(f64::NAN), mk(0.05), mk(0.01), mk(0.1)];
        let mut p = PacedSource::new(v.into_iter(), Pace::Factor(1.0), Box::new(|| 0));
        let t0 = Instant::now();
        let mut got = Vec::new();
        loop {
            match p.pull() {
                Pull::Sample(s) => got.push(s.source_time_s),
                Pull::Pending(Some(d)) => {
                    std::thread::sleep(d.saturating_duration_since(Instant::now()))
                }
                Pull::Pending(None) => {}
                Pull::Done => break,
            }
        }
        assert_eq!(got, [0.0, 0.05, 0.1]);
        assert!(t0.elapsed() >= Duration::from_millis(100));
        let st = p.stats();
        assert_eq!((st.read, st.passed, st.rejected()), (5, 3, 2));
    }
}

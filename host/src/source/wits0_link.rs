//! A WITS0 stream as a source: TCP (connect or listen) or stdin, read by a thread (blocking
//! reads) and handed over through a bounded channel ([`Wits0Source`]).
//!
//! WITS0 frames carry no usable time (DATE/TIME items are not decoded), so they are stamped
//! either on a nominal grid `k / rate` (`--rate-hz`, deterministic) or by the receive clock.
//! Frames are partial updates: each is merged into the held surface state.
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
use std::sync::mpsc::{Receiver, TryRecvError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use super::{CountedSource, Pull, SampleSource, SourceSpec, SourceStats, TimeGate};
use crate::ingest::invalid_sample;
use crate::ingest::wits0::{Wits0Config, Wits0Reader};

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

#[cfg(test)]
mod tests {
    use super::*;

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
}

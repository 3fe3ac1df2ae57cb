//! A TCP link that keeps itself up, the one reconnect logic of both WITS0 directions: the rig
//! feed in (`source/wits0_link.rs`, `host --input wits0:tcp://…|wits0:listen://…`) and the
//! estimates out (`output/wits0_out.rs`, `host --wits-out tcp://…|listen://…`).
//!
//! * `tcp://HOST:PORT` ([`Reconnector::connect`]): connect (5 s timeout per resolved address);
//!   a failed attempt or a lost link is retried after a bounded, doubling back-off
//!   (`initial` → `max`, reset after a connection that carried a frame);
//! * `listen://ADDR:PORT` ([`Reconnector::listen`]): accept one client after the other.
//!
//! [`Reconnector::poll`] never sleeps: it says when to ask again, so the caller can go on with
//! its own work between attempts (the WITS0 output drains its frame queue meanwhile, the input
//! reader sleeps). Every attempt, connect and loss is printed with the link's label, and
//! counted in [`LinkStats`] (connects, losses, failed attempts, time down).

use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::source::LinkStats;

/// How often a listening endpoint looks for a new client.
const ACCEPT_POLL: Duration = Duration::from_millis(50);

enum Endpoint {
    Connect(String),
    Listen(TcpListener),
}

/// The outcome of one [`Reconnector::poll`].
#[derive(Debug)]
pub enum Poll {
    /// A connection is up (blocking mode).
    Up(TcpStream),
    /// No connection now: ask again after this long.
    Wait(Duration),
}

/// A `tcp://` or `listen://` endpoint with its back-off state and counters.
pub struct Reconnector {
    label: String,
    endpoint: Endpoint,
    initial: Duration,
    max: Duration,
    backoff: Duration,
    next_attempt: Instant,
    /// Failed attempts since the last connection.
    attempt: u64,
    /// When the link went down (or the first attempt failed), for the gap.
    down_since: Option<Instant>,
    stats: LinkStats,
}

impl Reconnector {
    /// Connect to `addr` (`HOST:PORT`), retrying with back-off `initial` → `max`. `label` starts
    /// every message ("WITS0 wits0:tcp://…").
    pub fn connect(label: &str, addr: &str, initial: Duration, max: Duration) -> Self {
        Self::new(label, Endpoint::Connect(addr.to_string()), initial, max)
    }

    /// Listen on `addr` (`ADDR:PORT`; port 0 picks one, see [`Self::local_addr`]).
    pub fn listen(
        label: &str,
        addr: &str,
        initial: Duration,
        max: Duration,
    ) -> anyhow::Result<Self> {
        let l = TcpListener::bind(addr).with_context(|| format!("cannot listen on {addr}"))?;
        l.set_nonblocking(true)
            .with_context(|| format!("cannot listen on {addr}"))?;
        Ok(Self::new(label, Endpoint::Listen(l), initial, max))
    }

    fn new(label: &str, endpoint: Endpoint, initial: Duration, max: Duration) -> Self {
        Self {
            label: label.to_string(),
            endpoint,
            initial,
            max: max.max(initial),
            backoff: initial,
            next_attempt: Instant::now(),
            attempt: 0,
            down_since: None,
            stats: LinkStats::default(),
        }
    }

    /// The listening address (`None` for `tcp://`).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match &self.endpoint {
            Endpoint::Listen(l) => l.local_addr().ok(),
            Endpoint::Connect(_) => None,
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Try to bring the link up if an attempt is due (a `tcp://` attempt blocks for at most the
    /// connect timeout; a `listen://` one does not block).
    pub fn poll(&mut self) -> Poll {
        let now = Instant::now();
        if now < self.next_attempt {
            return Poll::Wait(self.next_attempt - now);
        }
        let got = match &self.endpoint {
            Endpoint::Connect(addr) => match connect(addr) {
                Ok(s) => {
                    eprintln!("{}: connected to {addr}", self.label);
                    Ok(s)
                }
                Err(e) => Err(format!("cannot connect ({e})")),
            },
            Endpoint::Listen(l) => match l.accept() {
                Ok((s, peer)) => {
                    eprintln!("{}: client {peer} connected", self.label);
                    s.set_nonblocking(false)
                        .map(|()| s)
                        .map_err(|e| format!("accept failed ({e})"))
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    return Poll::Wait(ACCEPT_POLL);
                }
                Err(e) => Err(format!("accept failed ({e})")),
            },
        };
        match got {
            Ok(s) => {
                self.stats.connects += 1;
                if let Some(d) = self.down_since.take() {
                    let gap = d.elapsed();
                    self.stats.down_ms = self
                        .stats
                        .down_ms
                        .saturating_add(u64::try_from(gap.as_millis()).unwrap_or(u64::MAX));
                    eprintln!(
                        "{}: link back after {:.1} s down ({} failed attempts)",
                        self.label,
                        gap.as_secs_f64(),
                        self.attempt
                    );
                }
                self.attempt = 0;
                Poll::Up(s)
            }
            Err(why) => {
                self.down_since.get_or_insert(now);
                let wait = self.backoff;
                if matches!(self.endpoint, Endpoint::Connect(_)) {
                    self.attempt += 1;
                    self.stats.connect_failures += 1;
                    eprintln!(
                        "{}: {why}; attempt {}, retrying in {:.1} s",
                        self.label,
                        self.attempt,
                        wait.as_secs_f64()
                    );
                    self.backoff = (self.backoff * 2).min(self.max);
                } else {
                    eprintln!(
                        "{}: {why}; retrying in {:.1} s",
                        self.label,
                        wait.as_secs_f64()
                    );
                }
                self.next_attempt = Instant::now() + wait;
                Poll::Wait(wait)
            }
        }
    }

    /// The link ended after carrying `frames` frames (`why`: what ended it). A `tcp://` link
    /// waits its back-off before the next attempt (the initial one after a link that carried a
    /// frame); a `listen://` one waits for the next client.
    pub fn lost(&mut self, frames: u64, why: &str) {
        self.stats.losses += 1;
        self.down_since = Some(Instant::now());
        match self.endpoint {
            Endpoint::Listen(_) => eprintln!(
                "{}: client left after {frames} frames ({why}); waiting for the next client",
                self.label
            ),
            Endpoint::Connect(_) => {
                if frames > 0 {
                    self.backoff = self.initial;
                }
                eprintln!(
                    "{}: link lost after {frames} frames ({why}); reconnecting in {:.1} s",
                    self.label,
                    self.backoff.as_secs_f64()
                );
                self.next_attempt = Instant::now() + self.backoff;
                self.backoff = (self.backoff * 2).min(self.max);
            }
        }
    }
}

/// Connect to `addr` (resolved each attempt; 5 s connect timeout per address).
fn connect(addr: &str) -> std::io::Result<TcpStream> {
    let mut last = None;
    for a in addr.to_socket_addrs()? {
        match TcpStream::connect_timeout(&a, Duration::from_secs(5)) {
            Ok(s) => return Ok(s),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other(format!("{addr} resolves to no address"))))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    /// Refused twice (0.02 s, then 0.04 s back-off), then up; lost after a frame: the back-off
    /// starts again at the initial delay; counted throughout.
    #[test]
    fn connect_backs_off_doubling_and_resets_after_a_link_that_carried_frames() {
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let addr = format!("127.0.0.1:{port}");
        let mut rc = Reconnector::connect("test", &addr, ms(20), ms(40));
        let Poll::Wait(w1) = rc.poll() else {
            panic!("connected to nothing")
        };
        assert_eq!(w1, ms(20));
        std::thread::sleep(w1);
        let Poll::Wait(w2) = rc.poll() else {
            panic!("connected to nothing")
        };
        assert_eq!(w2, ms(40));
        // Not due yet: no attempt, the remaining wait.
        assert!(matches!(rc.poll(), Poll::Wait(w) if w <= ms(40)));
        assert_eq!(rc.stats().connect_failures, 2);
        let l = TcpListener::bind(&addr).unwrap();
        std::thread::sleep(w2);
        assert!(matches!(rc.poll(), Poll::Up(_)));
        drop(l);
        rc.lost(1, "test");
        let st = rc.stats();
        assert_eq!((st.connects, st.losses, st.connect_failures), (1, 1, 2));
        assert!(st.down_ms >= 60, "{st:?}");
        // Reset to the initial delay after a link that carried a frame.
        assert!(matches!(rc.poll(), Poll::Wait(w) if w <= ms(20)));
    }

    #[test]
    fn listen_accepts_one_client_after_the_other_without_blocking() {
        let mut rc = Reconnector::listen("test", "127.0.0.1:0", ms(20), ms(40)).unwrap();
        let addr = rc.local_addr().unwrap();
        assert!(matches!(rc.poll(), Poll::Wait(w) if w == ACCEPT_POLL));
        for i in 0..2 {
            let _c = TcpStream::connect(addr).unwrap();
            let t = Instant::now();
            loop {
                match rc.poll() {
                    Poll::Up(_) => break,
                    Poll::Wait(w) => std::thread::sleep(w),
                }
                assert!(t.elapsed() < Duration::from_secs(5), "client {i}");
            }
            rc.lost(0, "test");
        }
        assert_eq!(rc.stats().connects, 2);
        assert_eq!(rc.stats().losses, 2);
    }
}

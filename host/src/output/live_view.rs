//! A live view a person can watch (`host --view 127.0.0.1:PORT`): the host serves one small page
//! (`live_view.html`, embedded in the binary: no CDN, no internet) that polls `/state.json`
//! every 0.5 s and shows bit rpm, surface rpm, bit torque, WOB at the bit, the stick/slip state
//! and severity, the operating state, the estimate's quality (`output/quality.rs`) and the flags
//! a person must see: the live line's flag table ([`super::live_line::flag_names`]: kernel,
//! rig-channel and drive bits, ORed over the estimates since the last update) and the
//! estimator's out-of-reach text ([`super::reach`]), plus the age of the newest estimate (a
//! stopped or lost kernel shows as an estimate that does not come).
//!
//! Never in the estimate path's way: the host loop formats a snapshot at most every
//! [`UPDATE_EVERY`] (4 Hz) and swaps it in under a lock it only tries; a thread of its own
//! serves the requests one at a time with std's TCP (no async runtime), each bounded by a
//! 1 s read / write timeout, so a stuck browser delays only the page.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::wire::{EstimateMsg, OperatingState, Pumps};

use super::Row;
use super::live_line::flag_names;
use super::quality::{quality_code, quality_name};
use super::reach::ReachTally;

/// The page.
pub const PAGE: &str = include_str!("live_view.html");

/// How often the host loop refreshes the snapshot at most.
pub const UPDATE_EVERY: Duration = Duration::from_millis(250);

/// The latest snapshot: its JSON (without the age) and when it was made.
type Snapshot = Arc<Mutex<Option<(String, Instant)>>>;

/// The live view: the snapshot on the host loop's side, the server thread behind it.
pub struct LiveView {
    addr: SocketAddr,
    snapshot: Snapshot,
    next: Instant,
    health: u32,
    reach: ReachTally,
    done: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl LiveView {
    /// Bind `addr` (an error naming it if it cannot be had) and start serving.
    pub fn start(addr: &str) -> anyhow::Result<Self> {
        let l = TcpListener::bind(addr)
            .with_context(|| format!("--view {addr}: cannot listen there"))?;
        l.set_nonblocking(true)
            .with_context(|| format!("--view {addr}"))?;
        let addr = l.local_addr()?;
        let snapshot: Snapshot = Arc::new(Mutex::new(None));
        let done = Arc::new(AtomicBool::new(false));
        let (snap, dn) = (snapshot.clone(), done.clone());
        let thread = std::thread::Builder::new()
            .name("live-view".into())
            .spawn(move || serve(&l, &snap, &dn))
            .context("cannot start the live view's thread")?;
        Ok(Self {
            addr,
            snapshot,
            next: Instant::now(),
            health: 0,
            reach: ReachTally::default(),
            done,
            thread: Some(thread),
        })
    }

    /// The address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// One estimate from the host loop (cheap unless a snapshot is due).
    pub fn note(&mut self, m: &EstimateMsg) {
        let e = &m.estimate;
        self.health |= e.health.0;
        self.reach.note(e);
        let now = Instant::now();
        if now < self.next {
            return;
        }
        let Ok(mut slot) = self.snapshot.try_lock() else {
            // The server is copying the last one: the next estimate tries again.
            return;
        };
        self.next = now + UPDATE_EVERY;
        let r = Row::from_estimate(e);
        let q = quality_code(e);
        let flags: Vec<&str> = flag_names(self.health).collect();
        self.health = 0;
        let json = serde_json::json!({
            "seq": m.seq,
            "input_t_s": r.input_t_s,
            "bit_rpm": r.bit_rpm,
            "surface_rpm": r.surface_rpm,
            "bit_torque_knm": r.bit_torque_knm,
            "bit_force_kn": r.bit_force_kn,
            "stuck": r.stuck_flag,
            "severity": r.severity_ratio,
            "operating_state": format!(
                "{}, {}",
                OperatingState::from_code(e.operating_state).name(),
                Pumps::from_code(e.pumps).name()
            ),
            "quality": q,
            "quality_name": quality_name(q),
            "flags": flags,
            "estimator": self.reach.live_text(),
        });
        *slot = Some((json.to_string(), now));
    }

    /// Stop serving.
    pub fn stop(mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}

fn serve(l: &TcpListener, snapshot: &Mutex<Option<(String, Instant)>>, done: &AtomicBool) {
    while !done.load(Ordering::Relaxed) {
        match l.accept() {
            Ok((s, _)) => {
                if let Err(e) = answer(s, snapshot) {
                    log::debug!("live view: {e}");
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(20));
            }
            Err(e) => {
                log::warn!("live view: accept: {e}");
                std::thread::sleep(Duration::from_millis(200));
            }
        }
    }
}

/// The `/state.json` body: the snapshot with the age of its estimate, or `{"seq":null}`.
fn state_json(snapshot: &Mutex<Option<(String, Instant)>>) -> String {
    match &*snapshot.lock().unwrap_or_else(|p| p.into_inner()) {
        Some((json, at)) => {
            let age = at.elapsed().as_millis();
            // `json` is an object: put the age in front of its fields.
            format!(
                "{{\"age_ms\":{age},{}",
                json.strip_prefix('{').unwrap_or("}")
            )
        }
        None => "{\"seq\":null}".to_string(),
    }
}

/// Answer one request (HTTP/1.0-style: one response, then close).
fn answer(mut s: TcpStream, snapshot: &Mutex<Option<(String, Instant)>>) -> std::io::Result<()> {
    s.set_nonblocking(false)?;
    s.set_read_timeout(Some(Duration::from_secs(1)))?;
    s.set_write_timeout(Some(Duration::from_secs(1)))?;
    let mut head = Vec::with_capacity(1024);
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") && head.len() < 8192 {
        let n = s.read(&mut buf)?;
        if n == 0 {
            break;
        }
        head.extend_from_slice(&buf[..n]);
    }
    let line = head.split(|&b| b == b'\n').next().unwrap_or_default();
    let line = String::from_utf8_lossy(line);
    let mut parts = line.split_whitespace();
    let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let (status, kind, body) = match (method, path.split('?').next().unwrap_or("")) {
        ("GET", "/" | "/index.html") => ("200 OK", "text/html; charset=utf-8", PAGE.to_string()),
        ("GET", "/state.json") => ("200 OK", "application/json", state_json(snapshot)),
        ("GET", _) => (
            "404 Not Found",
            "text/plain; charset=utf-8",
            "not found: the page is / and its data /state.json\n".to_string(),
        ),
        _ => (
            "405 Method Not Allowed",
            "text/plain; charset=utf-8",
            "GET only\n".to_string(),
        ),
    };
    write!(
        s,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    s.write_all(body.as_bytes())?;
    s.flush()
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::units::rpm_to_rad_s;
    use drilltwin_shared::{Estimate, Health};

    fn get(addr: SocketAddr, path: &str) -> String {
        let mut s = TcpStream::connect(addr).unwrap();
        write!(s, "GET {path} HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap();
        out
    }

    /// The page, the state before and after an estimate (with its flags and quality), a 404.
    #[test]
    fn serves_the_page_and_the_latest_state() {
        let mut v = LiveView::start("127.0.0.1:0").unwrap();
        let a = v.addr();
        let page = get(a, "/");
        assert!(page.starts_with("HTTP/1.1 200 OK\r\n"), "{page}");
        assert!(page.contains("id=\"bit_rpm\""));
        assert!(get(a, "/state.json").ends_with("{\"seq\":null}"));
        let m = EstimateMsg {
            seq: 41,
            estimate: Estimate {
                bit_speed_rad_s: rpm_to_rad_s(97.5),
                health: Health(Health::HELD_SPEED | Health::HELD_RIG),
                ..Estimate::default()
            },
            ..EstimateMsg::default()
        };
        v.note(&m);
        let st = get(a, "/state.json?x=1");
        let body = st.split("\r\n\r\n").nth(1).unwrap();
        let j: serde_json::Value = serde_json::from_str(body).unwrap();
        assert_eq!(j["seq"], 41);
        assert!((j["bit_rpm"].as_f64().unwrap() - 97.5).abs() < 1e-9);
        assert_eq!(j["flags"], serde_json::json!(["held-speed", "held-rig"]));
        assert_eq!(j["quality_name"], "not-backed", "estimator off");
        assert!(j["age_ms"].as_u64().is_some());
        assert!(get(a, "/nope").starts_with("HTTP/1.1 404"));
        v.stop();
    }
}

//! The estimates back to the rig (issue 16 item 3), between real `kernel` and `host` processes:
//! * `--wits-out listen://`: a TCP client — an EDR — reads the record and parses it back with the
//!   crate's own WITS0 reader; every item's value is the estimate's of `--out`'s row at the same
//!   twin time, within the record's resolution; the client drops and reconnects, the frames
//!   resume, and the frames made meanwhile are counted as dropped;
//! * `--view`: the page opened in a real headless browser (Debian's `chromium`, driven over the
//!   DevTools protocol with a minimal WebSocket client here): the bit rpm it displays updates.
//!   Without a browser the test FAILS, saying how to install one — unless
//!   `DRILLTWIN_NO_BROWSER=1` opts out (documented in README "Estimates back to the rig").

use crate::procs as common;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{Proc, num_after, samples, small_config, write_csv};
use drilltwin::host::ingest::wits0::Wits0Reader;
use drilltwin::host::link::instance::remove_instance_files;
use drilltwin::host::output::wits0_record::EstimateRecord;
use drilltwin::shared::units::rad_s_to_rpm;

const T: Duration = Duration::from_secs(60);

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A kernel for `inst`, given a moment to create its services (see `wits0_rig.rs`).
fn start_kernel(inst: &str) -> Proc {
    let k = Proc::spawn("kernel", &["kernel", "--instance", inst], None);
    k.wait_line("kernel: instance", T);
    std::thread::sleep(Duration::from_millis(500));
    k
}

fn stop_kernel(mut k: Proc, inst: &str) {
    k.term();
    k.wait(T);
    remove_instance_files(inst);
}

/// Connect to `addr`, retrying for 10 s.
fn connect(addr: &str) -> TcpStream {
    let t0 = Instant::now();
    loop {
        match TcpStream::connect(addr) {
            Ok(s) => return s,
            Err(e) if t0.elapsed() > Duration::from_secs(10) => panic!("connect {addr}: {e}"),
            Err(_) => std::thread::sleep(Duration::from_millis(50)),
        }
    }
}

/// The `--out` CSV as columns by name.
fn read_out(path: &std::path::Path) -> BTreeMap<String, Vec<f64>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let names: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let mut cols: BTreeMap<String, Vec<f64>> = names.iter().map(|n| (n.clone(), vec![])).collect();
    for row in r.records() {
        let row = row.unwrap();
        for (n, v) in names.iter().zip(row.iter()) {
            cols.get_mut(n).unwrap().push(v.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// The default record plus the twin time (`t_s` of `--out`) at 8009 with 6 decimals, so that
/// each frame names the row it was made from.
const MAP: &str = "[items]
input_time_s = { item = 8008, unit = \"S\", decimals = 3 }
time_s = { item = 8009, unit = \"S\", decimals = 6 }
bit_speed_rad_s = { item = 8010, unit = \"RPM\", decimals = 2 }
bit_torque_nm = { item = 8011, unit = \"KNM\", decimals = 3 }
bit_force_n = { item = 8012, unit = \"KDN\", decimals = 3 }
stuck = { item = 8013, decimals = 0 }
severity = { item = 8014, decimals = 3 }
quality = { item = 8015, decimals = 0 }
";

#[test]
fn an_edr_reads_the_estimates_back_and_after_it_reconnects_the_frames_resume() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    // 30 s of rig data at 100 Hz, replayed at rig pace (the host is stopped long before).
    write_csv(&csv, &samples(3000, 0.0, 0.01));
    let map = dir.path().join("out_map.toml");
    std::fs::write(&map, MAP).unwrap();
    let record = EstimateRecord::load(&map).unwrap();
    let out = dir.path().join("est.csv");
    let inst = "t_rig_out_wits";
    let k = start_kernel(inst);
    let addr = format!("127.0.0.1:{}", free_port());
    let wits_out = format!("listen://{addr}");
    let args = [
        "host",
        "--input",
        csv.to_str().unwrap(),
        "--pace",
        "rig",
        "--config",
        cfg.to_str().unwrap(),
        "--instance",
        inst,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--wits-out",
        &wits_out,
        "--wits-out-hz",
        "10",
        "--wits-out-map",
        map.to_str().unwrap(),
    ];
    let mut h = Proc::spawn("host-wits-out", &args, None);
    h.wait_line("WITS0 out (item map", T);
    h.wait_line("waiting for an EDR", T);
    // Past the twin's start (the bit spins up from rest in the first second).
    std::thread::sleep(Duration::from_millis(2500));
    // Two connections of 10 frames each, 1.5 s apart (≈ 15 frames made with no EDR).
    let mut frames: Vec<Vec<Vec<Option<f64>>>> = Vec::new();
    for c in 0..2 {
        let s = connect(&addr);
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        let mut r = Wits0Reader::new(s, record.reader_config());
        let got: Vec<Vec<Option<f64>>> = r
            .by_ref()
            .take(10)
            .map(|f| record.decode(&f.unwrap_or_else(|e| panic!("client {c}: {e}"))))
            .collect();
        assert_eq!(got.len(), 10, "client {c}:\n{}", h.stderr_text());
        // Every line was one of the record's items, each with a number (or the null).
        let st = r.parser().stats();
        assert_eq!(st.items_unmapped + st.lines_malformed(), 0, "{st:?}");
        frames.push(got);
        drop(r);
        if c == 0 {
            h.wait_line("client left after", T);
            std::thread::sleep(Duration::from_millis(1500));
        }
    }
    h.term();
    let st = h.wait(T);
    let err = h.stderr_text();
    assert!(st.success(), "{err}");
    stop_kernel(k, inst);

    // The summary counts the frames made while no EDR was connected as dropped.
    let line = err
        .lines()
        .find(|l| l.starts_with(&format!("WITS0 out {wits_out}: frames ")))
        .unwrap_or_else(|| panic!("no WITS0 out summary:\n{err}"));
    let made = num_after(line, "frames ");
    let sent = num_after(line, "| sent ");
    let no_edr = num_after(line, "no EDR connected ");
    assert!(sent >= 20, "{line}");
    assert!(no_edr >= 8, "{line}");
    assert_eq!(
        made,
        sent + num_after(line, "| dropped ") + num_after(line, "queued at the end "),
        "{line}"
    );
    assert_eq!(num_after(line, "link: connects "), 2, "{line}");

    // Each frame is the estimate of `--out`'s row at its twin time, within the record's
    // resolution (one unit in the last decimal written: both round the same f64).
    let rows = read_out(&out);
    let t_s = &rows["t_s"];
    let col = |name: &str, i: usize| rows[name][i];
    let mut rpm = Vec::new();
    for (c, conn) in frames.iter().enumerate() {
        for (k, v) in conn.iter().enumerate() {
            let t = v[1].unwrap_or_else(|| panic!("frame {c}/{k} has no time: {v:?}"));
            let i = t_s
                .iter()
                .position(|x| (x - t).abs() < 5e-7)
                .unwrap_or_else(|| panic!("no --out row at t_s {t}"));
            let bit_rpm = rad_s_to_rpm(v[2].unwrap());
            assert!(
                (bit_rpm - col("bit_rpm", i)).abs() <= 0.01 + 1e-9,
                "{t}: {bit_rpm} vs {}",
                col("bit_rpm", i)
            );
            assert!((v[0].unwrap() - col("input_t_s", i)).abs() <= 1e-3 + 1e-9);
            assert!((v[3].unwrap() / 1e3 - col("bit_torque_knm", i)).abs() <= 1e-3 + 1e-9);
            assert!((v[4].unwrap() / 1e3 - col("bit_force_kn", i)).abs() <= 1e-2 + 1e-9);
            assert_eq!(v[5].unwrap(), col("stuck_flag", i));
            match v[6] {
                Some(sev) => assert!((sev - col("severity_ratio", i)).abs() <= 1e-3 + 1e-9),
                None => assert!(col("severity_ratio", i).is_nan()),
            }
            assert!((0.0..=3.0).contains(&v[7].unwrap()));
            rpm.push((c, t, bit_rpm));
        }
    }
    // 10 Hz of rig time within a connection; the second starts after the gap.
    for w in frames[0].windows(2).chain(frames[1].windows(2)) {
        let dt = w[1][0].unwrap() - w[0][0].unwrap();
        assert!((dt - 0.1).abs() < 0.02, "{dt}");
    }
    let gap = frames[1][0][0].unwrap() - frames[0][9][0].unwrap();
    assert!(
        gap > 1.0,
        "the second connection's frames follow the gap: {gap} s"
    );
    // The values track the estimates: a bit speed in rpm, not constant. (Not a check of the
    // estimate: on this synthetic torque the estimator is out of reach and the bit runs above
    // the surface's 106–134 rpm; the check of the values is the comparison with `--out`.)
    assert!(
        rpm.iter().all(|(_, _, r)| (0.0..400.0).contains(r)),
        "{rpm:?}"
    );
    assert!(
        rpm.iter().any(|x| (x.2 - rpm[0].2).abs() > 0.1),
        "bit rpm never changed: {rpm:?}"
    );
}

/// A child killed on drop.
struct Guard(Child);

impl Drop for Guard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The headless browser: `$DRILLTWIN_BROWSER`, else Debian's `chromium`.
fn browser() -> Option<String> {
    if let Ok(b) = std::env::var("DRILLTWIN_BROWSER") {
        return Some(b);
    }
    [
        "/usr/bin/chromium",
        "/usr/bin/chromium-browser",
        "/usr/bin/google-chrome",
    ]
    .into_iter()
    .find(|p| std::path::Path::new(p).exists())
    .map(str::to_string)
}

/// A plain HTTP/1.1 GET of `path` from `addr` (DevTools closes an HTTP/1.0 request unread):
/// the body, read to its `Content-Length`.
fn http_get(addr: &str, path: &str) -> String {
    let mut s = connect(addr);
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(
        format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").as_bytes(),
    )
    .unwrap();
    let mut r = BufReader::new(s);
    let mut len = 0;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).unwrap() == 0 || line == "\r\n" {
            break;
        }
        if let Some((k, v)) = line.split_once(':')
            && k.eq_ignore_ascii_case("content-length")
        {
            len = v.trim().parse().unwrap();
        }
    }
    let mut body = vec![0u8; len];
    r.read_exact(&mut body).unwrap();
    String::from_utf8(body).unwrap()
}

/// The smallest WebSocket client the DevTools protocol needs: text frames out (masked), text
/// frames in (unmasked, possibly fragmented).
struct Ws(TcpStream);

impl Ws {
    fn open(url: &str) -> Ws {
        let rest = url.strip_prefix("ws://").expect("ws:// URL");
        let (host, path) = rest.split_once('/').unwrap();
        let mut s = connect(host);
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        write!(
            s,
            "GET /{path} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
        )
        .unwrap();
        let mut head = Vec::new();
        let mut b = [0u8; 1];
        while !head.ends_with(b"\r\n\r\n") {
            s.read_exact(&mut b).unwrap();
            head.push(b[0]);
        }
        let head = String::from_utf8_lossy(&head);
        assert!(head.starts_with("HTTP/1.1 101"), "{head}");
        Ws(s)
    }

    fn send(&mut self, text: &str) {
        let p = text.as_bytes();
        let mut f = vec![0x81u8];
        match p.len() {
            n if n < 126 => f.push(0x80 | n as u8),
            n if n < 65536 => {
                f.push(0x80 | 126);
                f.extend_from_slice(&(n as u16).to_be_bytes());
            }
            n => {
                f.push(0x80 | 127);
                f.extend_from_slice(&(n as u64).to_be_bytes());
            }
        }
        let mask = [0x37u8, 0xfa, 0x21, 0x3d];
        f.extend_from_slice(&mask);
        f.extend(p.iter().enumerate().map(|(i, b)| b ^ mask[i % 4]));
        self.0.write_all(&f).unwrap();
    }

    fn recv(&mut self) -> String {
        let mut msg = Vec::new();
        loop {
            let mut h = [0u8; 2];
            self.0.read_exact(&mut h).unwrap();
            let len = match h[1] & 0x7f {
                126 => {
                    let mut l = [0u8; 2];
                    self.0.read_exact(&mut l).unwrap();
                    u64::from(u16::from_be_bytes(l))
                }
                127 => {
                    let mut l = [0u8; 8];
                    self.0.read_exact(&mut l).unwrap();
                    u64::from_be_bytes(l)
                }
                n => u64::from(n),
            };
            let mut p = vec![0u8; len as usize];
            self.0.read_exact(&mut p).unwrap();
            msg.extend_from_slice(&p);
            if h[0] & 0x80 != 0 {
                return String::from_utf8(msg).unwrap();
            }
        }
    }

    /// Evaluate `expr` in the page: its value (a string).
    fn eval(&mut self, id: u64, expr: &str) -> String {
        let req = serde_json::json!({
            "id": id,
            "method": "Runtime.evaluate",
            "params": { "expression": expr, "returnByValue": true }
        });
        self.send(&req.to_string());
        loop {
            let v: serde_json::Value = serde_json::from_str(&self.recv()).unwrap();
            if v["id"] == id {
                return v["result"]["result"]["value"]
                    .as_str()
                    .unwrap_or_default()
                    .to_string();
            }
        }
    }
}

#[test]
fn the_live_view_in_a_headless_browser_shows_the_bit_rpm_updating() {
    let Some(chromium) = browser() else {
        if std::env::var("DRILLTWIN_NO_BROWSER").is_ok_and(|v| v == "1") {
            eprintln!("DRILLTWIN_NO_BROWSER=1: the live view's browser test is opted out");
            return;
        }
        panic!(
            "no headless browser for the live view's test: install Debian's chromium \
             (`apt-get install -y chromium`; scripts/test.sh does), point DRILLTWIN_BROWSER at \
             one, or opt out with DRILLTWIN_NO_BROWSER=1"
        );
    };
    let dir = tempfile::tempdir().unwrap();
    let cfg = small_config(dir.path());
    let csv = dir.path().join("in.csv");
    // 60 s at 100 Hz at rig pace: the surface speed swings 120 ± 14 rpm with a 9 s period.
    write_csv(&csv, &samples(6000, 0.0, 0.01));
    let inst = "t_rig_out_view";
    let k = start_kernel(inst);
    let view = format!("127.0.0.1:{}", free_port());
    let args = [
        "host",
        "--input",
        csv.to_str().unwrap(),
        "--pace",
        "rig",
        "--config",
        cfg.to_str().unwrap(),
        "--instance",
        inst,
        "--quiet",
        "--view",
        &view,
    ];
    let mut h = Proc::spawn("host-view", &args, None);
    h.wait_line("live view: http://", T);
    // Past the twin's start (the bit spins up from rest, and may back-spin, in the first second).
    std::thread::sleep(Duration::from_millis(2500));
    let url = format!("http://{view}/");
    let profile = dir.path().join("chromium-profile");
    let mut child = Command::new(&chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--remote-debugging-port=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(&url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {chromium}: {e}"));
    let stderr = child.stderr.take().unwrap();
    let _browser = Guard(child);
    // "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/…"
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(ws) = line.split("DevTools listening on ").nth(1) {
                let _ = tx.send(ws.to_string());
            }
        }
    });
    let ws = rx
        .recv_timeout(T)
        .expect("the browser never said where its DevTools listen");
    let devtools = ws
        .strip_prefix("ws://")
        .unwrap()
        .split('/')
        .next()
        .unwrap()
        .to_string();
    // The page target that shows the view.
    let t0 = Instant::now();
    let page_ws = loop {
        let list: serde_json::Value =
            serde_json::from_str(&http_get(&devtools, "/json/list")).unwrap_or_default();
        let page = list.as_array().into_iter().flatten().find(|t| {
            t["type"] == "page" && t["url"].as_str().is_some_and(|u| u.starts_with(&url))
        });
        if let Some(p) = page {
            break p["webSocketDebuggerUrl"].as_str().unwrap().to_string();
        }
        assert!(t0.elapsed() < T, "no page for {url}: {list}");
        std::thread::sleep(Duration::from_millis(200));
    };
    let mut ws = Ws::open(&page_ws);
    let mut id = 0;
    let mut reading = |ws: &mut Ws| -> Option<f64> {
        id += 1;
        ws.eval(id, "document.getElementById('bit_rpm').textContent")
            .trim()
            .parse()
            .ok()
    };
    // The first displayed value (the page shows "–" until an estimate came).
    let t0 = Instant::now();
    let first = loop {
        if let Some(v) = reading(&mut ws) {
            break v;
        }
        assert!(
            t0.elapsed() < T,
            "the page never showed a bit rpm:\n{}",
            h.stderr_text()
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    // A later one: the page polls every 0.5 s; the bit speed follows the surface swing.
    std::thread::sleep(Duration::from_millis(1500));
    let t1 = Instant::now();
    let second = loop {
        let v = reading(&mut ws).expect("the bit rpm went away");
        if v != first || t1.elapsed() > Duration::from_secs(10) {
            break v;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    id += 1;
    let quality = ws.eval(id, "document.getElementById('quality').textContent");
    id += 1;
    let state = ws.eval(id, "document.getElementById('state').textContent");
    eprintln!("displayed bit rpm {first} then {second}; estimate {quality}; state {state}");
    assert_ne!(first, second, "the displayed bit rpm did not update");
    // A bit speed in rpm (see the WITS0 test on why not closer to the surface's).
    for v in [first, second] {
        assert!(v.abs() < 400.0, "implausible bit rpm {v}");
    }
    assert!(
        ["backed", "degraded", "out-of-reach", "not-backed"].contains(&quality.as_str()),
        "{quality}"
    );
    assert!(!state.contains("waiting"), "{state}");
    drop(ws);
    h.term();
    let st = h.wait(T);
    assert!(st.success(), "{}", h.stderr_text());
    stop_kernel(k, inst);
}

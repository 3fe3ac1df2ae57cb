//! Helpers shared by the process-level tests: spawning `drilltwin` with a Drop guard (no test
//! leaves a process behind, even when it fails), stderr line capture with time stamps, bounded
//! waits, and a small fast configuration.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The `drilltwin` binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_drilltwin");

/// 32 elements, dt 1 ms, an estimate every step: 10^5 samples run in seconds.
pub const SMALL_TOML: &str = "[sim]\nelements = 32\ndt_s = 1.0e-3\noutput_hz = 1000.0\nduration_s = 10.0\n[tool]\nenabled = false\n";

/// Captured stderr lines with their arrival time.
pub type Lines = Arc<Mutex<Vec<(Instant, String)>>>;

/// A child process, killed (SIGKILL) and reaped on drop unless already waited for.
pub struct Proc {
    pub child: Option<Child>,
    pub stderr: Lines,
    pub stdout: Lines,
    pub name: String,
}

fn capture(r: impl std::io::Read + Send + 'static, echo: Option<String>) -> Lines {
    let lines: Lines = Arc::new(Mutex::new(Vec::new()));
    let l = lines.clone();
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines() {
            let Ok(line) = line else { break };
            if let Some(name) = &echo {
                eprintln!("[{name}] {line}");
            }
            l.lock().unwrap().push((Instant::now(), line));
        }
    });
    lines
}

impl Proc {
    /// Spawn `drilltwin <args>` with optional stdin file.
    pub fn spawn(name: &str, args: &[&str], stdin: Option<&Path>) -> Proc {
        Self::spawn_with(name, args, stdin, false)
    }

    /// Spawn `drilltwin <args>` as the leader of its own process group (so that a signal to the
    /// group, like a terminal's Ctrl-C, reaches it and its children but not the test).
    pub fn spawn_group(name: &str, args: &[&str]) -> Proc {
        Self::spawn_with(name, args, None, true)
    }

    fn spawn_with(name: &str, args: &[&str], stdin: Option<&Path>, group: bool) -> Proc {
        let mut cmd = Command::new(BIN);
        if group {
            use std::os::unix::process::CommandExt;
            cmd.process_group(0);
        }
        cmd.args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .env("RUST_LOG", "warn");
        match stdin {
            Some(p) => cmd.stdin(std::fs::File::open(p).unwrap()),
            None => cmd.stdin(Stdio::null()),
        };
        let mut child = cmd.spawn().unwrap_or_else(|e| panic!("spawn {name}: {e}"));
        let stderr = capture(child.stderr.take().unwrap(), Some(name.to_string()));
        let stdout = capture(child.stdout.take().unwrap(), Some(format!("{name}:out")));
        Proc {
            child: Some(child),
            stderr,
            stdout,
            name: name.to_string(),
        }
    }

    /// The pid.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().unwrap().id()
    }

    /// SIGKILL now; returns when reaped.
    pub fn kill9(&mut self) {
        let c = self.child.as_mut().unwrap();
        c.kill().unwrap();
        c.wait().unwrap();
    }

    /// Send SIGTERM.
    pub fn term(&self) {
        self.signal(SIGTERM);
    }

    /// Send `sig` to the child.
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child.
        assert_eq!(
            unsafe { libc_kill(self.pid() as i32, sig) },
            0,
            "kill {sig}"
        );
    }

    /// Send `sig` to the child's process group (it must have been spawned with `spawn_group`).
    pub fn signal_group(&self, sig: i32) {
        // SAFETY: kill(2) on the process group our child leads.
        assert_eq!(
            unsafe { libc_kill(-(self.pid() as i32), sig) },
            0,
            "kill -{sig}"
        );
    }

    /// Wait for exit, at most `timeout` (then kill and panic).
    pub fn wait(&mut self, timeout: Duration) -> ExitStatus {
        let t0 = Instant::now();
        let c = self.child.as_mut().unwrap();
        loop {
            if let Some(st) = c.try_wait().unwrap() {
                // Let the capture threads drain.
                std::thread::sleep(Duration::from_millis(50));
                return st;
            }
            if t0.elapsed() > timeout {
                let _ = c.kill();
                let _ = c.wait();
                panic!("{} did not finish within {timeout:?}", self.name);
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// First stderr line containing `pat`, waiting at most `timeout`.
    pub fn wait_line(&self, pat: &str, timeout: Duration) -> (Instant, String) {
        wait_line(&self.stderr, pat, timeout).unwrap_or_else(|| {
            panic!(
                "{}: no stderr line with {pat:?} within {timeout:?}",
                self.name
            )
        })
    }

    /// All stderr text.
    pub fn stderr_text(&self) -> String {
        text(&self.stderr)
    }

    /// All stdout text.
    pub fn stdout_text(&self) -> String {
        text(&self.stdout)
    }
}

pub fn text(l: &Lines) -> String {
    l.lock()
        .unwrap()
        .iter()
        .map(|(_, s)| s.as_str())
        .collect::<Vec<_>>()
        .join("\n")
}

pub fn wait_line(l: &Lines, pat: &str, timeout: Duration) -> Option<(Instant, String)> {
    let t0 = Instant::now();
    loop {
        if let Some(x) = l.lock().unwrap().iter().find(|(_, s)| s.contains(pat)) {
            return Some(x.clone());
        }
        if t0.elapsed() > timeout {
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

unsafe extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}

pub const SIGINT: i32 = 2;
pub const SIGKILL: i32 = 9;
pub const SIGTERM: i32 = 15;
pub const SIGCONT: i32 = 18;
pub const SIGSTOP: i32 = 19;

/// Does a process with this pid exist (kill(pid, 0))?
pub fn pid_alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks for existence.
    unsafe { libc_kill(pid, 0) == 0 }
}

/// The accounting line of `drilltwin host` / `run`, parsed.
#[derive(Debug, Clone, Copy, Default)]
pub struct Acc {
    pub read: u64,
    pub src_rejected: u64,
    pub src_waiting: u64,
    pub held_back: u64,
    pub pulled: u64,
    pub passed: u64,
    pub inj_drop: u64,
    pub inj_dup: u64,
    pub sent: u64,
    pub resent: u64,
    pub consumed: u64,
    pub k_rejected: u64,
    pub k_rej_nan: u64,
    pub k_rej_back: u64,
    pub dropped: u64,
    pub not_resent: u64,
    pub recounted: u64,
    pub unacked: u64,
    pub unaccounted: i64,
    pub est: u64,
    pub est_lost: u64,
    pub losses: u64,
    pub reconnects: u64,
    pub stalls: u64,
    pub max_in_flight: u64,
}

impl Acc {
    /// Parse the line (the one starting with `samples: read`).
    pub fn parse(line: &str) -> Acc {
        let faults = line.contains("injected faults");
        let unacc = {
            let i = line.find("unaccounted ").expect("unaccounted");
            line[i + 12..]
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '-')
                .collect::<String>()
                .parse()
                .unwrap()
        };
        Acc {
            read: num_after(line, "read "),
            src_rejected: num_after(line, "rejected "),
            src_waiting: num_after(line, "waiting at the source "),
            held_back: if faults {
                num_after(line, "held back ")
            } else {
                0
            },
            pulled: if faults {
                num_after(line, "pulled ")
            } else {
                0
            },
            passed: if faults {
                num_after(line, "passed ")
            } else {
                0
            },
            inj_drop: if faults { num_after(line, "(drop ") } else { 0 },
            inj_dup: if faults { num_after(line, "dup ") } else { 0 },
            sent: num_after(line, "sent "),
            resent: num_after(line, "(+"),
            consumed: num_after(line, "consumed "),
            k_rejected: num_after(line, "kernel rejected "),
            k_rej_nan: num_after(line, "NaN/inf time "),
            k_rej_back: num_after(line, "time went back "),
            dropped: num_after(line, "| dropped "),
            not_resent: num_after(line, "not resent "),
            recounted: num_after(line, "recounted "),
            unacked: num_after(line, "unacknowledged "),
            unaccounted: unacc,
            est: num_after(line, "received "),
            est_lost: num_after(line, "lost "),
            losses: num_after(line, "kernel losses "),
            reconnects: num_after(line, "reconnects "),
            stalls: num_after(line, "credit stalls "),
            max_in_flight: num_after(line, "max in flight "),
        }
    }

    /// Every sample in a named bucket: at the source, through the fault injector, and after
    /// the host sent it. Panics (with the line) otherwise.
    pub fn assert_closed(&self, line: &str) {
        if self.pulled > 0 || line.contains("injected faults") {
            assert_eq!(
                self.read,
                self.pulled + self.src_rejected + self.src_waiting,
                "source: {line}"
            );
            assert_eq!(
                self.pulled - self.inj_drop + self.inj_dup,
                self.passed + self.held_back,
                "injector: {line}"
            );
            assert_eq!(self.passed, self.sent, "host: {line}");
        } else {
            assert_eq!(
                self.read,
                self.sent + self.src_rejected + self.src_waiting,
                "source: {line}"
            );
        }
        assert_eq!(self.k_rejected, self.k_rej_nan + self.k_rej_back, "{line}");
        assert_eq!(
            self.sent as i64,
            (self.consumed + self.k_rejected + self.dropped + self.not_resent + self.unacked)
                as i64
                - self.recounted as i64,
            "kernel side: {line}"
        );
        assert_eq!(self.unaccounted, 0, "{line}");
    }

    /// The markdown table header matching [`Acc::row`].
    pub fn header() -> &'static str {
        "| case | read | src rej / waiting | injected drop / dup | sent | resent | consumed | kernel rej (NaN / back) | dropped | not resent | recounted | unacked | unaccounted | est recv | est lost | losses / reconnects |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    }

    /// One markdown table row.
    pub fn row(&self, case: &str) -> String {
        format!(
            "| {case} | {} | {} / {} | {} / {} | {} | {} | {} | {} ({} / {}) | {} | {} | {} | {} | {} | {} | {} | {} / {} |",
            self.read,
            self.src_rejected,
            self.src_waiting,
            self.inj_drop,
            self.inj_dup,
            self.sent,
            self.resent,
            self.consumed,
            self.k_rejected,
            self.k_rej_nan,
            self.k_rej_back,
            self.dropped,
            self.not_resent,
            self.recounted,
            self.unacked,
            self.unaccounted,
            self.est,
            self.est_lost,
            self.losses,
            self.reconnects
        )
    }
}

/// The accounting line in `text`.
pub fn accounting_line(text: &str) -> String {
    text.lines()
        .find(|l| l.starts_with("samples: read"))
        .unwrap_or_else(|| panic!("no accounting line:\n{text}"))
        .to_string()
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(c) = self.child.as_mut()
            && c.try_wait().ok().flatten().is_none()
        {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// The number after `key` in `text` (e.g. `"sent "` → 100000).
pub fn num_after(text: &str, key: &str) -> u64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in {text}"));
    text[i + key.len()..]
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect::<String>()
        .parse()
        .unwrap_or_else(|_| panic!("no number after {key:?} in {text}"))
}

/// `drilltwin host` streaming the CSV `csv` with configuration `cfg` to instance `inst` at
/// `--pace pace`, without the live line.
pub fn host_args<'a>(inst: &'a str, csv: &'a str, cfg: &'a str, pace: &'a str) -> Vec<&'a str> {
    vec![
        "host",
        "--input",
        csv,
        "--pace",
        pace,
        "--config",
        cfg,
        "--instance",
        inst,
        "--quiet",
    ]
}

/// Write the small configuration into `dir`.
pub fn small_config(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(&p, SMALL_TOML).unwrap();
    p
}

/// `n` deterministic surface samples `spacing` apart, starting at `t0`.
pub fn samples(n: usize, t0: f64, spacing: f64) -> Vec<drilltwin::shared::SurfaceSample> {
    use drilltwin::shared::{Channels, SurfaceSample};
    (0..n)
        .map(|i| {
            let t = t0 + i as f64 * spacing;
            SurfaceSample {
                seq: i as u64,
                source_time_s: t,
                receive_time_s: t,
                surface_speed_rad_s: 12.566 + 1.5 * (t * 0.7).sin(),
                surface_torque_nm: 2.0e4 + 500.0 * (t * 3.0).cos(),
                hook_load_n: 1.4e6,
                wob_n: 1.4e5 + 2e3 * (t * 0.3).sin(),
                bit_depth_m: 5450.4,
                flow_in_m3_s: f64::NAN,
                valid: Channels(Channels::ALL & !Channels::FLOW),
                tool_on: 0,
                _pad: [0; 3],
            }
        })
        .collect()
}

/// Write samples as CSV with the ingest writer.
pub fn write_csv(path: &Path, s: &[drilltwin::shared::SurfaceSample]) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    drilltwin::host::ingest::csv::write_samples(f, s).unwrap();
}

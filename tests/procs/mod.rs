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
        let mut cmd = Command::new(BIN);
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
        // SAFETY: kill(2) on our own child.
        unsafe { libc_kill(self.pid() as i32, 15) };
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

/// Write the small configuration into `dir`.
pub fn small_config(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(&p, SMALL_TOML).unwrap();
    p
}

/// `n` deterministic surface samples `spacing` apart, starting at `t0`.
pub fn samples(n: usize, t0: f64, spacing: f64) -> Vec<drilltwin_shared::SurfaceSample> {
    use drilltwin_shared::{Channels, SurfaceSample};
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
pub fn write_csv(path: &Path, s: &[drilltwin_shared::SurfaceSample]) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    drilltwin_host::ingest::csv::write_samples(f, s).unwrap();
}

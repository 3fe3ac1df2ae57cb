//! The kernel as a child process (`drilltwin run`, `drilltwin replay`): [`KernelSupervisor`]
//! starts `<this executable> kernel …` on a unique iceoryx2 instance ([`unique_instance`]),
//! restarts it when it dies (kill -9, crash), and terminates it when dropped. The child gets
//! `PR_SET_PDEATHSIG` = SIGTERM, so it never outlives a killed parent.

use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

use super::transport as ipc;

/// A kernel child process, restarted when it dies, terminated on drop.
pub struct KernelSupervisor {
    stop: Arc<AtomicBool>,
    restarts: Arc<AtomicU64>,
    pid: Arc<AtomicU32>,
    handle: Option<std::thread::JoinHandle<()>>,
}

fn spawn_kernel(exe: &std::path::Path, args: &[String]) -> std::io::Result<Child> {
    let mut cmd = Command::new(exe);
    cmd.arg("kernel").args(args).stdin(Stdio::null());
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt;
        // SAFETY: prctl is async-signal-safe and touches only the child's own attributes.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
                Ok(())
            });
        }
    }
    cmd.spawn()
}

/// Ask a child to stop (SIGTERM), then SIGKILL it after `grace`.
pub fn terminate(child: &mut Child, grace: Duration) {
    // SAFETY: plain kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let t0 = Instant::now();
    while t0.elapsed() < grace {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
}

impl KernelSupervisor {
    /// Start `<exe> kernel <args>` and keep it running (unless `process_stop`, this process's
    /// signal flag, is set when it exits).
    pub fn start(
        args: Vec<String>,
        process_stop: Option<&'static AtomicBool>,
    ) -> anyhow::Result<Self> {
        let exe = std::env::current_exe().context("cannot find the drilltwin executable")?;
        let stop = Arc::new(AtomicBool::new(false));
        let restarts = Arc::new(AtomicU64::new(0));
        let pid = Arc::new(AtomicU32::new(0));
        let first = spawn_kernel(&exe, &args).context("cannot start the kernel child")?;
        pid.store(first.id(), Ordering::SeqCst);
        eprintln!("kernel child pid {}", first.id());
        let (s, r, p) = (stop.clone(), restarts.clone(), pid.clone());
        let handle = std::thread::Builder::new()
            .name("kernel-supervisor".into())
            .spawn(move || {
                let mut child = first;
                loop {
                    if s.load(Ordering::SeqCst) {
                        terminate(&mut child, Duration::from_secs(3));
                        return;
                    }
                    match child.try_wait() {
                        Ok(None) => {}
                        Ok(Some(status)) => {
                            if s.load(Ordering::SeqCst) {
                                return;
                            }
                            if process_stop.is_some_and(|f| f.load(Ordering::SeqCst)) {
                                // Ctrl-C reaches the whole process group: the child stopped
                                // because we are stopping; do not bring it back.
                                eprintln!("kernel child exited ({status}) on the stop signal");
                                return;
                            }
                            eprintln!("kernel child exited ({status}); restarting it");
                            // At once: the new kernel synchronises on the host's next heartbeat
                            // (never on the stale configuration message), see super::host_end.
                            match spawn_kernel(&exe, &args) {
                                Ok(c) => {
                                    r.fetch_add(1, Ordering::SeqCst);
                                    p.store(c.id(), Ordering::SeqCst);
                                    eprintln!("kernel child pid {}", c.id());
                                    child = c;
                                }
                                Err(e) => {
                                    eprintln!("cannot restart the kernel: {e}");
                                    std::thread::sleep(Duration::from_millis(500));
                                }
                            }
                        }
                        Err(e) => eprintln!("cannot watch the kernel child: {e}"),
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            })
            .context("cannot start the supervisor thread")?;
        Ok(Self {
            stop,
            restarts,
            pid,
            handle: Some(handle),
        })
    }

    /// Restarts so far.
    pub fn restarts(&self) -> u64 {
        self.restarts.load(Ordering::SeqCst)
    }

    /// The current child's pid.
    pub fn pid(&self) -> u32 {
        self.pid.load(Ordering::SeqCst)
    }

    /// Stop the child and the supervisor.
    pub fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

impl Drop for KernelSupervisor {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// A unique instance name for this process.
pub fn unique_instance(prefix: &str) -> String {
    format!(
        "{prefix}-{}-{:06x}",
        std::process::id(),
        ipc::random_id() & 0xff_ffff
    )
}

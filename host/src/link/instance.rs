//! An IPC instance's ownership and its files: [`KernelLock`] (one kernel runner per instance:
//! a second one refuses to start, naming the first one's pid) and [`remove_instance_files`]
//! (the shared-memory files of a private, finished instance, so `run` and `replay` leave
//! nothing in `/dev/shm`).
//!
//! The lock is a Unix socket in Linux's abstract namespace, named after the instance's
//! iceoryx2 prefix: the kernel releases it when the process ends, however it ends (SIGKILL
//! included), and it leaves no file behind. Elsewhere than Linux there is no lock.

/// Held by the one kernel runner of an instance, for as long as it runs.
#[derive(Debug)]
pub struct KernelLock {
    #[cfg(target_os = "linux")]
    _socket: std::os::unix::net::UnixListener,
}

/// The lock's abstract socket name for `instance`.
#[cfg(target_os = "linux")]
fn lock_name(instance: &str) -> String {
    format!("drilltwin/kernel/dt_{instance}_")
}

/// The pid of the process listening on an abstract socket (`SO_PEERCRED` of a connection).
#[cfg(target_os = "linux")]
fn owner_pid(addr: &std::os::unix::net::SocketAddr) -> Option<u32> {
    use std::os::fd::AsRawFd;
    let s = std::os::unix::net::UnixStream::connect_addr(addr).ok()?;
    // SAFETY: `ucred` is plain data; getsockopt writes at most `len` bytes into it, and the
    // fd stays open (owned by `s`) for the call.
    let (rc, cred) = unsafe {
        let mut cred: libc::ucred = std::mem::zeroed();
        let mut len = std::mem::size_of::<libc::ucred>() as libc::socklen_t;
        let rc = libc::getsockopt(
            s.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_PEERCRED,
            (&raw mut cred).cast(),
            &mut len,
        );
        (rc, cred)
    };
    (rc == 0 && cred.pid > 0).then(|| cred.pid.unsigned_abs())
}

impl KernelLock {
    /// Take the instance, or fail with [`super::transport::IpcError::KernelRunning`] if
    /// another kernel runner holds it.
    pub fn acquire(instance: &str) -> Result<Self, super::transport::IpcError> {
        #[cfg(target_os = "linux")]
        {
            use super::transport::IpcError;
            use std::os::linux::net::SocketAddrExt;
            use std::os::unix::net::{SocketAddr, UnixListener};
            let name = lock_name(instance);
            let lock_err = |e: std::io::Error| IpcError::Lock {
                instance: instance.to_string(),
                reason: e.to_string(),
            };
            let addr = SocketAddr::from_abstract_name(name.as_bytes()).map_err(lock_err)?;
            match UnixListener::bind_addr(&addr) {
                Ok(l) => Ok(Self { _socket: l }),
                Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => {
                    Err(IpcError::KernelRunning {
                        instance: instance.to_string(),
                        pid: owner_pid(&addr),
                    })
                }
                Err(e) => Err(lock_err(e)),
            }
        }
        #[cfg(not(target_os = "linux"))]
        {
            let _ = instance;
            Ok(Self {})
        }
    }
}

/// Where iceoryx2 keeps its shared-memory segments and management files.
const SHM_DIR: &str = "/dev/shm";

/// Remove every file of `instance` from `/dev/shm` (those named `dt_<instance>_…`); returns
/// how many were removed. Only for a private instance whose processes have all ended (the
/// unique instances of `run` and `replay`, [`super::supervisor::unique_instance`]): iceoryx2
/// leaves a small management file per prefix behind even after a clean shutdown.
pub fn remove_instance_files(instance: &str) -> usize {
    let prefix = format!("dt_{instance}_");
    let Ok(dir) = std::fs::read_dir(SHM_DIR) else {
        return 0;
    };
    let mut removed = 0;
    for entry in dir.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed += 1,
                Err(e) => log::warn!("cannot remove {}: {e}", entry.path().display()),
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn a_second_lock_on_an_instance_is_refused_with_the_owner_pid_and_freed_on_drop() {
        let a = KernelLock::acquire("t_lock_unit").unwrap();
        match KernelLock::acquire("t_lock_unit") {
            Err(super::super::transport::IpcError::KernelRunning { instance, pid }) => {
                assert_eq!(instance, "t_lock_unit");
                assert_eq!(pid, Some(std::process::id()));
            }
            other => panic!("{other:?}"),
        }
        drop(a);
        assert!(KernelLock::acquire("t_lock_unit").is_ok());
    }
}

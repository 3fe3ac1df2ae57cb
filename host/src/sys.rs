//! OS glue, one copy each (Linux, through `libc`): pin the calling thread to a CPU (checked
//! against the size of `cpu_set_t` before `CPU_SET` indexes it), switch it to SCHED_FIFO, ask
//! whether either is in effect, and read the load average. `drilltwin kernel` turns a refusal
//! into a warning and runs on ([`apply_realtime`]); `drilltwin bench step` refuses to measure
//! on a CPU it could not pin ([`pin_to_cpu`]'s error).

use thiserror::Error;

/// CPUs a `cpu_set_t` can name (`0 .. CPU_SETSIZE`).
pub const CPU_SET_CAPACITY: usize = 8 * std::mem::size_of::<libc::cpu_set_t>();

/// Why the thread could not be pinned.
#[derive(Debug, Error)]
pub enum PinError {
    /// The CPU number does not fit a `cpu_set_t`.
    #[error("cannot pin to CPU {cpu}: beyond the largest CPU number {max}")]
    OutOfRange {
        /// The requested CPU.
        cpu: usize,
        /// The largest CPU number a `cpu_set_t` holds.
        max: usize,
    },
    /// `sched_setaffinity` refused (no such CPU online, not permitted).
    #[error("cannot pin to CPU {cpu}: {source}")]
    Os {
        /// The requested CPU.
        cpu: usize,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Why the thread could not be switched to SCHED_FIFO.
#[derive(Debug, Error)]
#[error("cannot switch to SCHED_FIFO priority {priority}: {source}")]
pub struct FifoError {
    /// The requested priority.
    pub priority: i32,
    /// The OS error (not permitted, invalid priority).
    pub source: std::io::Error,
}

/// Pin the calling thread to `cpu`.
pub fn pin_to_cpu(cpu: usize) -> Result<(), PinError> {
    if cpu >= CPU_SET_CAPACITY {
        return Err(PinError::OutOfRange {
            cpu,
            max: CPU_SET_CAPACITY - 1,
        });
    }
    // SAFETY: `cpu_set_t` is plain data; `cpu` is below its capacity (checked above), so
    // CPU_SET writes inside it; sched_setaffinity reads `size_of::<cpu_set_t>()` bytes of it.
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc != 0 {
        return Err(PinError::Os {
            cpu,
            source: std::io::Error::last_os_error(),
        });
    }
    Ok(())
}

/// Is the calling thread allowed to run on `cpu` and on no other (`sched_getaffinity`)?
pub fn pinned_only_to(cpu: usize) -> bool {
    if cpu >= CPU_SET_CAPACITY {
        return false;
    }
    // SAFETY: a zeroed cpu_set_t is valid; sched_getaffinity fills it for this thread; `cpu` is
    // below its capacity, so CPU_ISSET reads inside it.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) == 0
            && libc::CPU_ISSET(cpu, &set)
            && libc::CPU_COUNT(&set) == 1
    }
}

/// Switch the calling thread to SCHED_FIFO at `priority` (1–99).
pub fn set_fifo(priority: i32) -> Result<(), FifoError> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: plain syscall on the calling thread with a valid parameter struct.
    let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if rc != 0 {
        return Err(FifoError {
            priority,
            source: std::io::Error::last_os_error(),
        });
    }
    Ok(())
}

/// Does the calling thread run under SCHED_FIFO (`sched_getscheduler`)?
pub fn is_fifo() -> bool {
    // SAFETY: plain syscall on the calling thread.
    unsafe { libc::sched_getscheduler(0) == libc::SCHED_FIFO }
}

/// Pin the calling thread to `cpu` and/or switch it to SCHED_FIFO. Failures (not permitted,
/// no such CPU) are returned as warnings and logged; the caller continues unpinned /
/// unprioritised.
pub fn apply_realtime(cpu: Option<usize>, fifo_priority: Option<i32>) -> Vec<String> {
    let mut warnings = Vec::new();
    if let Some(cpu) = cpu
        && let Err(e) = pin_to_cpu(cpu)
    {
        warnings.push(format!("{e}; running unpinned"));
    }
    if let Some(prio) = fifo_priority
        && let Err(e) = set_fifo(prio)
    {
        warnings.push(format!("{e}; running SCHED_OTHER"));
    }
    for w in &warnings {
        log::warn!("{w}");
    }
    warnings
}

/// The 1-minute load average (Linux), if readable.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A CPU number past `cpu_set_t` is an error naming it, not an index past the set.
    #[test]
    fn cpu_beyond_the_set_is_an_error() {
        for cpu in [CPU_SET_CAPACITY, 5000, usize::MAX] {
            let e = pin_to_cpu(cpu).unwrap_err();
            assert!(matches!(e, PinError::OutOfRange { .. }), "{e}");
            assert!(e.to_string().contains(&format!("CPU {cpu}")), "{e}");
            assert!(!pinned_only_to(cpu));
        }
    }

    #[test]
    fn realtime_failures_are_warnings() {
        let w = apply_realtime(Some(100_000), None);
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("unpinned"), "{w:?}");
        // Negative priority is invalid for SCHED_FIFO whatever the privileges.
        let w = apply_realtime(None, Some(-5));
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("SCHED_OTHER"), "{w:?}");
    }

    #[test]
    fn load_average_is_a_number_here() {
        assert!(load_average().is_some_and(|l| l >= 0.0));
    }
}

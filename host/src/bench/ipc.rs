//! `drilltwin bench ipc` ([`run_ipc_bench`]): host → kernel runner → host round trips through the
//! real runner loop ([`measure_round_trip`]: a [`LagStepper`] kernel end on a thread, a minimal host
//! on this one), and the nearest-rank percentiles both benchmarks report ([`percentile`],
//! [`LatencyStats`]).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use super::report::{IpcBenchReport, IpcStrategyReport};
use std::time::{Duration, Instant};

use drilltwin_shared::config::CONFIG_BLOB_MAX;
use drilltwin_shared::wire::{
    ConfigMsg, Heartbeat, Interpolation, SurfaceSample, peer_state, role,
};

use crate::link::host_end::LiveError;
use crate::link::kernel_end::{KernelOptions, RunnerError, run_kernel};
use crate::link::stepper::{LagStepper, Stepper, StepperError};
use crate::link::transport::{self as ipc, HostPorts, Idler, IpcOptions, WaitStrategy};

/// The `q`-quantile (nearest rank, `0 < q ≤ 1`) of an ascending slice; 0 for an empty slice.
/// Shared by the latency statistics here and the step-time statistics of `drilltwin bench step`.
pub fn percentile<T: Copy + Into<u64>>(sorted: &[T], q: f64) -> u64 {
    let n = sorted.len();
    if n == 0 {
        return 0;
    }
    let i = ((n as f64 * q).ceil() as usize).clamp(1, n) - 1;
    sorted[i].into()
}

/// Round-trip latency percentiles, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatencyStats {
    /// Round trips measured.
    pub n: usize,
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// Maximum.
    pub max: u64,
}

impl LatencyStats {
    /// Percentiles of `v` (sorted in place).
    pub fn from_samples(v: &mut [u64]) -> Self {
        v.sort_unstable();
        let n = v.len();
        let at = |q: f64| percentile(v, q);
        Self {
            n,
            p50: at(0.5),
            p99: at(0.99),
            p999: at(0.999),
            max: v.last().copied().unwrap_or(0),
        }
    }
}

/// Why [`measure_round_trip`] measured nothing.
#[derive(Debug, thiserror::Error)]
pub enum RoundTripError {
    /// The host side (handshake, send, receive, no kernel in time).
    #[error("round trip, host side: {0}")]
    Host(#[from] LiveError),
    /// The kernel runner on its thread failed.
    #[error("round trip, kernel side: {0}")]
    Kernel(RunnerError),
    /// The kernel runner's thread panicked.
    #[error("round trip: the kernel runner thread panicked")]
    KernelPanicked,
}

static RTT_RUN: AtomicU64 = AtomicU64::new(0);

/// Measure `n` host → runner → host round trips through the real runner loop (after 1,000
/// warm-up round trips): the host publishes one sample, the runner steps once (a [`LagStepper`]
/// with the sample spacing as `dt`) and publishes the estimate, the host receives it. Both sides
/// use `strategy`; each call uses its own iceoryx2 instance.
pub fn measure_round_trip(
    n: usize,
    strategy: WaitStrategy,
) -> Result<LatencyStats, RoundTripError> {
    const DT: f64 = 1e-3;
    const WARMUP: usize = 1000;
    let instance = format!(
        "rtt_{}_{}",
        std::process::id(),
        RTT_RUN.fetch_add(1, Ordering::Relaxed)
    );
    let notify = strategy != WaitStrategy::BusyPoll;
    let ipc_opts = IpcOptions::new(instance.clone())
        .wait(strategy)
        .notify_peer(notify);
    let kopts = KernelOptions::default()
        .ipc(ipc_opts.clone())
        .interpolation(Interpolation::Hold)
        .publish_every(1);
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let stop_k = stop.clone();
    let kernel = std::thread::spawn(move || {
        let mut factory = |_: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
            Ok(Box::new(LagStepper::new(DT, 0.05)))
        };
        run_kernel(&kopts, &mut factory, &stop_k)
    });
    let result = rtt_host(&ipc_opts, n, WARMUP, DT);
    stop.store(true, Ordering::Relaxed);
    let joined = kernel.join();
    let stats = result?;
    match joined {
        Ok(Ok(_)) => Ok(stats),
        Ok(Err(e)) => Err(RoundTripError::Kernel(e)),
        Err(_) => Err(RoundTripError::KernelPanicked),
    }
}

fn rtt_host(o: &IpcOptions, n: usize, warmup: usize, dt: f64) -> Result<LatencyStats, LiveError> {
    let cfg = ipc::iox_config(&o.instance)?;
    let mut ports = HostPorts::open(&cfg, o)?;
    let session = ipc::random_id();
    let config = ConfigMsg::new(session, b"rtt").ok_or(LiveError::ConfigTooLarge {
        len: 3,
        max: CONFIG_BLOB_MAX,
    })?;
    let mut idler = Idler::new(o.wait);
    let t_start = Instant::now();
    let mut next_offer = t_start;
    // Handshake: offer the configuration until the runner serves the session.
    'hs: loop {
        if t_start.elapsed() > Duration::from_secs(10) {
            return Err(LiveError::NoKernel(Duration::from_secs(10)));
        }
        if Instant::now() >= next_offer {
            ports.config.send(config)?;
            ports.hb.send(Heartbeat {
                session,
                state: peer_state::RUNNING,
                role: role::HOST,
                ..Heartbeat::default()
            })?;
            ports.wake.notify();
            next_offer = Instant::now() + Duration::from_millis(20);
        }
        while let Some(hb) = ports.kernel_hb.recv()? {
            if hb.session == session && hb.state == peer_state::RUNNING {
                break 'hs;
            }
        }
        idler.idle(&ports.wake, next_offer)?;
    }
    let mut lat = Vec::with_capacity(n);
    let mut last_hb = Instant::now();
    for i in 0..=(warmup + n) {
        let s = SurfaceSample {
            seq: i as u64,
            source_time_s: i as f64 * dt,
            surface_speed_rad_s: 12.0,
            valid: drilltwin_shared::Channels::all(),
            ..SurfaceSample::default()
        };
        let t0 = Instant::now();
        ports.samples.send(s)?;
        ports.wake.notify();
        if i == 0 {
            // The first sample only anchors the runner's clock: no step, no estimate.
            continue;
        }
        idler.busy();
        loop {
            let mut got = false;
            while let Some(e) = ports.estimates.recv()? {
                if e.input_seq == i as u64 {
                    got = true;
                }
            }
            if got {
                break;
            }
            if t0.elapsed() > Duration::from_secs(5) {
                return Err(LiveError::NoKernel(Duration::from_secs(5)));
            }
            idler.idle(&ports.wake, Instant::now() + Duration::from_millis(10))?;
        }
        let dt_ns = u64::try_from(t0.elapsed().as_nanos()).unwrap_or(u64::MAX);
        if i > warmup {
            lat.push(dt_ns);
        }
        // Keep the runner's host timeout quiet, return its estimate credit (one estimate per
        // round trip) and drain its heartbeats.
        while ports.kernel_hb.recv()?.is_some() {}
        if i % 128 == 0 || last_hb.elapsed() > Duration::from_millis(50) {
            ports.hb.send(Heartbeat {
                session,
                state: peer_state::RUNNING,
                role: role::HOST,
                ack_next_seq: i as u64,
                ..Heartbeat::default()
            })?;
            if o.wait == WaitStrategy::BusyPoll {
                ports.wake.drain()?;
            }
            last_hb = Instant::now();
        }
    }
    ports.hb.send(Heartbeat {
        session,
        state: peer_state::FINISHED,
        role: role::HOST,
        ..Heartbeat::default()
    })?;
    ports.wake.notify();
    Ok(LatencyStats::from_samples(&mut lat))
}

/// Options of [`run_ipc_bench`] (`drilltwin bench ipc`).
#[derive(Debug, Clone)]
pub struct IpcBenchOptions {
    /// Round trips measured per wait strategy (after 1,000 warm-up round trips).
    pub samples: usize,
    /// Spin time of the spin-then-block strategy, µs.
    pub spin_us: u64,
}

impl Default for IpcBenchOptions {
    fn default() -> Self {
        Self {
            samples: 100_000,
            spin_us: 200,
        }
    }
}

/// Measure the IPC round trip for busy-poll and spin-then-block.
pub fn run_ipc_bench(args: &IpcBenchOptions) -> anyhow::Result<IpcBenchReport> {
    let load_before = crate::sys::load_average();
    let short = (args.samples / 10).max(100);
    let mut strategies = Vec::new();
    for (name, w, spin) in [
        ("busy_poll", WaitStrategy::BusyPoll, None),
        (
            "spin_then_block",
            WaitStrategy::SpinThenBlock {
                spin: Duration::from_micros(args.spin_us),
            },
            Some(args.spin_us),
        ),
    ] {
        let t = Instant::now();
        measure_round_trip(short, w)?;
        let t_short = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let s = measure_round_trip(args.samples, w)?;
        let t_long = t.elapsed().as_secs_f64();
        let extra = args.samples.saturating_sub(short) as f64;
        let samples_per_s = if t_long > t_short && extra > 0.0 {
            extra / (t_long - t_short)
        } else {
            args.samples as f64 / t_long.max(1e-12)
        };
        strategies.push(IpcStrategyReport {
            strategy: name,
            spin_us: spin,
            n: s.n,
            p50_ns: s.p50,
            p99_ns: s.p99,
            p999_ns: s.p999,
            max_ns: s.max,
            samples_per_s,
        });
    }
    Ok(IpcBenchReport {
        strategies,
        load_before,
        load_after: crate::sys::load_average(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_latency() {
        let spin = |us| WaitStrategy::SpinThenBlock {
            spin: Duration::from_micros(us),
        };
        for strategy in [
            WaitStrategy::BusyPoll,
            WaitStrategy::default(),
            spin(0),
            spin(2000),
        ] {
            let s = measure_round_trip(2000, strategy).unwrap();
            eprintln!("RTT {strategy:?}: {s:?}");
            assert_eq!(s.n, 2000);
            assert!(s.p50 > 0 && s.p50 <= s.p99 && s.p99 <= s.p999 && s.p999 <= s.max);
        }
    }

    #[test]
    fn percentiles() {
        let mut v: Vec<u64> = (1..=1000).rev().collect();
        let s = LatencyStats::from_samples(&mut v);
        assert_eq!((s.p50, s.p99, s.p999, s.max), (500, 990, 999, 1000));
    }
}

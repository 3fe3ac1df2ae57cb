//! The two ends of the link together, in-process (kernel end on a thread, [`LagStepper`]
//! stand-in) and across processes (this test binary re-executed as a kernel): accounting,
//! flow control, rig-time stepping, restarts, kill -9, rejected configurations.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use drilltwin_shared::config::CONFIG_BLOB_MAX;
use drilltwin_shared::wire::{Estimate, EstimateMsg, Interpolation, SurfaceSample};
use drilltwin_shared::{Channels, Config};

use super::host_end::*;
use super::kernel_end::{
    KernelOptions, KernelReport, RunnerError, SessionEnd, SessionReport, run_kernel,
};
use super::stepper::{ConfigBlobError, LagStepper, Stepper, StepperError};
use super::transport as ipc;
use crate::resample::Resampler;

const DT: f64 = 1e-3;
const TAU: f64 = 0.05;

fn feed(n: usize, spacing: f64) -> Vec<SurfaceSample> {
    (0..n)
        .map(|i| {
            let t = 100.0 + i as f64 * spacing;
            SurfaceSample {
                seq: i as u64,
                source_time_s: t,
                surface_speed_rad_s: 10.0 + 3.0 * (t * 0.7).sin(),
                wob_n: 1.4e5 + 1e3 * (t * 1.3).cos(),
                surface_torque_nm: 1.0e4 + i as f64,
                hook_load_n: 1.0e6,
                valid: Channels::all(),
                tool_on: u8::from(i % 7 == 0),
                ..SurfaceSample::default()
            }
        })
        .collect()
}

/// The mock stepper called directly on the resampled input: what the IPC run must match.
fn reference(samples: &[SurfaceSample], interp: Interpolation, k: u64) -> Vec<Estimate> {
    let mut r = Resampler::new(DT, interp, crate::resample::DEFAULT_MAX_GAP_S);
    let mut st = LagStepper::new(DT, TAU);
    let mut inputs = Vec::new();
    for s in samples {
        r.push(s, &mut inputs);
    }
    inputs
        .iter()
        .enumerate()
        .filter_map(|(i, u)| {
            let e = st.step(u);
            (i as u64 + 1).is_multiple_of(k).then_some(e)
        })
        .collect()
}

struct Kernel {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<Result<KernelReport, RunnerError>>,
}

impl Kernel {
    fn spawn(opts: KernelOptions, work: Duration) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let s = stop.clone();
        let handle = std::thread::spawn(move || {
            let mut factory = move |blob: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
                if blob == b"reject me" {
                    return Err(StepperError::Blob(ConfigBlobError::Decode(
                        postcard::Error::DeserializeBadEncoding,
                    )));
                }
                Ok(Box::new(LagStepper::new(DT, TAU).with_work(work)))
            };
            run_kernel(&opts, &mut factory, &s)
        });
        Self { stop, handle }
    }
    fn stop(self) -> KernelReport {
        // Give the runner time to read the host's last heartbeat (FINISHED/STOPPING) before it
        // is told to stop: the session's end reason is part of what these tests check, and
        // on a loaded 2-core CI machine the runner thread may not have been scheduled yet.
        std::thread::sleep(Duration::from_millis(1000));
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap().unwrap()
    }
}

fn blob() -> Vec<u8> {
    let mut buf = vec![0u8; CONFIG_BLOB_MAX];
    let n = postcard::to_slice(&Config::default(), &mut buf)
        .unwrap()
        .len();
    buf.truncate(n);
    buf
}

fn stream(opts: &HostOptions, samples: Vec<SurfaceSample>) -> (HostReport, Vec<EstimateMsg>) {
    let mut got = Vec::new();
    let stop = AtomicBool::new(false);
    let rep = run_host(opts, samples.into_iter(), |e| got.push(*e), &stop).unwrap();
    (rep, got)
}

fn only_session(k: &KernelReport) -> SessionReport {
    assert_eq!(k.sessions.len(), 1, "{:?}", k.sessions);
    k.sessions[0]
}

fn assert_matches_reference(got: &[EstimateMsg], want: &[Estimate]) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.seq, i as u64);
        assert_eq!(&g.estimate, w, "estimate {i}");
    }
}

#[test]
fn hundred_thousand_samples_all_accounted_and_identical() {
    let inst = "t_live_100k";
    let n = 100_000;
    // 1.5 dt apart: one or two steps per sample, off-grid sample times.
    let samples = feed(n, 1.5 * DT);
    let want = reference(&samples, Interpolation::Linear, 1);
    let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
    let cfg = blob();
    let t0 = Instant::now();
    let (h, got) = stream(&HostOptions::new(inst, cfg), samples);
    let elapsed = t0.elapsed();
    let kr = k.stop();
    let s = only_session(&kr);
    eprintln!(
        "100k samples, {} estimates in {elapsed:?}; {h:?}",
        got.len()
    );
    assert_eq!(h.published, n as u64);
    assert_eq!(h.kernel_ack, n as u64);
    assert_eq!((s.consumed, s.dropped, s.duplicates), (n as u64, 0, 0));
    assert_eq!(s.end, SessionEnd::Finished);
    assert_eq!(
        (h.estimates_lost, h.hash_mismatches, h.kernel_losses),
        (0, 0, 0)
    );
    assert!(h.max_in_flight <= 64);
    let hash = Config::default().hash64().unwrap();
    assert!(
        got.iter()
            .all(|e| e.config_hash == hash && e.session == h.session)
    );
    assert_eq!(got.last().unwrap().consumed, n as u64);
    assert_matches_reference(&got, &want);
    assert_eq!(s.resample.steps, want.len() as u64);
}

#[test]
fn one_hz_and_hundred_hz_input_with_the_same_dt() {
    for (inst, hz, n, interp) in [
        ("t_live_1hz", 1.0, 30, Interpolation::Linear),
        ("t_live_100hz", 100.0, 3000, Interpolation::Hold),
    ] {
        let samples = feed(n, 1.0 / hz);
        let k_every = 10;
        let want = reference(&samples, interp, k_every);
        let kopts = KernelOptions::new(inst)
            .interpolation(interp)
            .publish_every(10);
        let k = Kernel::spawn(kopts, Duration::ZERO);
        let (h, got) = stream(&HostOptions::new(inst, blob()), samples.clone());
        let s = only_session(&k.stop());
        let span = samples[n - 1].source_time_s - samples[0].source_time_s;
        let steps = (span / DT).round() as u64;
        assert_eq!(s.resample.steps, steps, "{hz} Hz");
        assert_eq!(s.consumed, n as u64);
        assert_eq!(h.estimates, steps / k_every, "{h:?}");
        assert_matches_reference(&got, &want);
        // The twin caught up exactly to the newest sample, on the dt grid.
        let last = got.last().unwrap().estimate;
        assert!((last.input_time_s - samples[n - 1].source_time_s).abs() < 1e-9);
        assert!(got.iter().all(|e| e.step % k_every == 0));
    }
}

#[test]
fn slow_kernel_back_pressure_loses_nothing() {
    let inst = "t_live_bp";
    let n = 2000;
    let samples = feed(n, DT);
    let want = reference(&samples, Interpolation::Linear, 1);
    let k = Kernel::spawn(KernelOptions::new(inst), Duration::from_micros(40));
    let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 4 });
    let (h, got) = stream(&opts, samples);
    let s = only_session(&k.stop());
    assert_eq!((s.consumed, s.dropped), (n as u64, 0));
    assert!(h.max_in_flight <= 4, "{h:?}");
    assert!(h.credit_stalls > 0, "the host never had to wait: {h:?}");
    assert_eq!(h.estimates_lost, 0);
    assert_matches_reference(&got, &want);
}

#[test]
fn overwrite_mode_counts_every_drop() {
    let inst = "t_live_ovw";
    let n = 5000;
    let k = Kernel::spawn(KernelOptions::new(inst), Duration::from_micros(20));
    let opts = HostOptions::new(inst, blob()).flow(FlowControl::Overwrite);
    let (h, got) = stream(&opts, feed(n, DT));
    let s = only_session(&k.stop());
    assert!(s.dropped > 0, "buffer never overflowed: {s:?}");
    assert_eq!(s.consumed + s.dropped, n as u64, "{s:?}");
    assert_eq!(s.last_input_seq, Some(n as u64 - 1));
    assert_eq!(
        (h.kernel_consumed, h.kernel_dropped),
        (s.consumed, s.dropped)
    );
    let last = got.last().unwrap();
    assert_eq!((last.consumed, last.dropped), (s.consumed, s.dropped));
    assert_eq!(h.estimates_lost, 0);
}

#[test]
fn next_host_is_served_after_a_host_vanishes() {
    let inst = "t_live_hostrst";
    let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
    // Host A vanishes (no goodbye) after 200 estimates.
    let mut a = HostOptions::new(inst, blob());
    a.silent_stop = true;
    let stop_a = AtomicBool::new(false);
    let mut n_a = 0;
    let ra = run_host(
        &a,
        feed(1_000_000, DT).into_iter(),
        |_| {
            n_a += 1;
            if n_a == 200 {
                stop_a.store(true, Ordering::Relaxed);
            }
        },
        &stop_a,
    )
    .unwrap();
    assert!(ra.stopped);
    // Longer than the runner's host timeout (500 ms), shorter than the 1 s requirement.
    std::thread::sleep(Duration::from_millis(900));
    let samples = feed(1000, 1.5 * DT);
    let want = reference(&samples, Interpolation::Linear, 1);
    let mut other = Config::default();
    other.operation.surface_rpm = 90.0;
    let mut b_blob = vec![0u8; CONFIG_BLOB_MAX];
    let len = postcard::to_slice(&other, &mut b_blob).unwrap().len();
    b_blob.truncate(len);
    let (hb, got) = stream(&HostOptions::new(inst, b_blob), samples);
    let kr = k.stop();
    assert_eq!(kr.sessions.len(), 2, "{:?}", kr.sessions);
    assert_eq!(kr.sessions[0].end, SessionEnd::HostLost);
    assert_eq!(kr.host_timeouts, 1);
    assert_eq!(kr.sessions[1].end, SessionEnd::Finished);
    assert_eq!(kr.sessions[1].consumed, 1000);
    assert_eq!(kr.sessions[1].config_hash, other.hash64().unwrap());
    assert_ne!(ra.session, hb.session);
    assert_matches_reference(&got, &want);
}

#[derive(Default)]
struct Events {
    list: Vec<(Instant, HostEvent)>,
    estimates: u64,
}

struct Recorder {
    ev: Arc<Mutex<Events>>,
    stop_kernel_at: u64,
    kernel_stop: Arc<AtomicBool>,
    stopped_at: Arc<Mutex<Option<Instant>>>,
}

impl HostHandler for Recorder {
    fn on_estimate(&mut self, _e: &EstimateMsg) {
        let mut ev = self.ev.lock().unwrap();
        ev.estimates += 1;
        if ev.estimates == self.stop_kernel_at {
            *self.stopped_at.lock().unwrap() = Some(Instant::now());
            self.kernel_stop.store(true, Ordering::Relaxed);
        }
    }
    fn on_event(&mut self, e: &HostEvent) {
        self.ev.lock().unwrap().list.push((Instant::now(), *e));
    }
}

#[test]
fn kernel_restart_is_noticed_and_the_stream_resumes() {
    let inst = "t_live_kernrst";
    let n = 3000;
    let mut ko = KernelOptions::new(inst);
    ko.silent_stop = true;
    let k1 = Kernel::spawn(ko.clone(), Duration::from_micros(100));
    let ev = Arc::new(Mutex::new(Events::default()));
    let stopped_at = Arc::new(Mutex::new(None));
    let mut rec = Recorder {
        ev: ev.clone(),
        stop_kernel_at: 500,
        kernel_stop: k1.stop.clone(),
        stopped_at: stopped_at.clone(),
    };
    let host = std::thread::spawn(move || {
        let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
        let stop = AtomicBool::new(false);
        run_host_with(&opts, feed(n, DT).into_iter(), &mut rec, &stop)
    });
    let r1 = k1.handle.join().unwrap().unwrap();
    std::thread::sleep(Duration::from_millis(700));
    let k2 = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
    let h = host.join().unwrap().unwrap();
    let r2 = k2.stop();
    let ev = ev.lock().unwrap();
    let lost = ev
        .list
        .iter()
        .find(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
        .expect("kernel loss not reported");
    let notice = lost.0 - stopped_at.lock().unwrap().unwrap();
    eprintln!("kernel loss noticed after {notice:?}; {h:?}");
    assert!(notice < Duration::from_secs(1), "{notice:?}");
    assert!(
        ev.list
            .iter()
            .any(|(_, e)| matches!(e, HostEvent::Reconnected { .. }))
    );
    assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
    assert_eq!(h.published, n as u64);
    assert_eq!(h.kernel_ack, n as u64);
    assert_eq!(h.estimates_lost, 0);
    let s1 = only_session(&r1);
    let s2 = only_session(&r2);
    assert_eq!(s1.session, s2.session);
    assert_ne!(r1.instance, r2.instance);
    // No hole: the new runner starts at or before the first sample the old one missed.
    assert!(s2.first_input_seq.unwrap() <= s1.last_input_seq.unwrap() + 1);
    assert_eq!(s2.last_input_seq, Some(n as u64 - 1));
    assert_eq!(s2.dropped, 0);
}

#[test]
fn kernel_restarted_at_once_counts_nothing_as_dropped() {
    // The restart race: a runner started within the peer timeout reads the host's last
    // configuration message (the service keeps it) with a stale first_seq. It must count
    // from the host's heartbeat instead, and the host must take the new runner over at once.
    let inst = "t_live_fastrst";
    let n = 3000;
    let mut ko = KernelOptions::new(inst);
    ko.silent_stop = true;
    let k1 = Kernel::spawn(ko, Duration::from_micros(100));
    let ev = Arc::new(Mutex::new(Events::default()));
    let mut rec = Recorder {
        ev: ev.clone(),
        stop_kernel_at: 500,
        kernel_stop: k1.stop.clone(),
        stopped_at: Arc::new(Mutex::new(None)),
    };
    let host = std::thread::spawn(move || {
        let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
        let stop = AtomicBool::new(false);
        run_host_with(&opts, feed(n, DT).into_iter(), &mut rec, &stop)
    });
    let r1 = k1.handle.join().unwrap().unwrap();
    // No pause: the new runner is up long before the host's 500 ms peer timeout.
    let k2 = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
    let h = host.join().unwrap().unwrap();
    let r2 = k2.stop();
    let (s1, s2) = (only_session(&r1), only_session(&r2));
    eprintln!("fast restart: {s1:?}\n{s2:?}\n{h:?}");
    assert_eq!((s1.dropped, s2.dropped, s2.rejected), (0, 0, 0));
    assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
    assert_eq!((h.published, h.acknowledged), (n as u64, n as u64));
    assert_eq!((h.kernel_dropped, h.not_resent, h.recounted), (0, 0, 0));
    assert_eq!(h.unaccounted(), 0);
    // Every sample accounted for: runner 1 covered 0.., runner 2 took over where the host
    // last saw runner 1's acknowledgement (at or before where runner 1 really got to) and
    // covered everything up to n, without a gap.
    assert_eq!(s1.start_seq, 0);
    assert!(
        s2.start_seq <= s1.consumed,
        "{} > {}",
        s2.start_seq,
        s1.consumed
    );
    assert_eq!(s2.start_seq + s2.consumed, n as u64);
    assert_eq!(h.kernel_consumed, n as u64);
    assert_eq!(s2.first_input_seq, Some(s2.start_seq));
    assert_eq!(s2.last_input_seq, Some(n as u64 - 1));
    assert_eq!(h.estimates_lost, 0);
    // The takeover was noticed without waiting for the peer timeout.
    let ev = ev.lock().unwrap();
    assert!(
        ev.list
            .iter()
            .any(|(_, e)| matches!(e, HostEvent::Reconnected { .. }))
    );
}

/// Not a test by itself: the kernel process that the kill -9 tests start (this test binary
/// re-executed with `DT_CHILD_INSTANCE` set). Ends on SIGTERM/SIGINT.
#[test]
#[ignore]
fn child_kernel_process() {
    let Ok(inst) = std::env::var("DT_CHILD_INSTANCE") else {
        return;
    };
    let stop = ipc::install_stop_signal_handler().unwrap();
    let mut factory = |_: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
        Ok(Box::new(LagStepper::new(DT, TAU)))
    };
    let r = run_kernel(&KernelOptions::new(inst), &mut factory, stop).unwrap();
    let consumed: u64 = r.sessions.iter().map(|s| s.consumed).sum();
    println!(
        "CHILD-REPORT sessions={} consumed={consumed} dead={} removed={}",
        r.sessions.len(),
        r.cleanup.dead,
        r.cleanup.removed
    );
}

fn spawn_child_kernel(inst: &str) -> std::process::Child {
    std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "link::tests::child_kernel_process",
            "--ignored",
            "--nocapture",
        ])
        .env("DT_CHILD_INSTANCE", inst)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

fn alive_nodes(inst: &str) -> u32 {
    ipc::cleanup_stale(&ipc::iox_config(inst).unwrap())
        .map(|r| r.alive)
        .unwrap_or(0)
}

fn wait_until(what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn stale_resources_of_a_killed_kernel_are_removed_at_start() {
    let inst = "t_live_stale";
    let mut child = spawn_child_kernel(inst);
    wait_until("child kernel", || alive_nodes(inst) >= 1);
    // Let it finish creating its services: a process killed *while creating* a service
    // leaves it "hanging in creation", which iceoryx2 cannot recover (see ipc docs).
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap(); // SIGKILL: no cleanup in the child
    child.wait().unwrap();
    let stop = AtomicBool::new(true);
    let mut f = |_: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
        Ok(Box::new(LagStepper::new(DT, TAU)))
    };
    let r = run_kernel(&KernelOptions::new(inst), &mut f, &stop).unwrap();
    assert_eq!(
        (r.cleanup.dead, r.cleanup.removed),
        (1, 1),
        "{:?}",
        r.cleanup
    );
}

#[test]
fn kill9_of_the_kernel_process_is_noticed_and_a_new_one_serves() {
    let inst = "t_live_kill9";
    let n = 4000;
    let mut k1 = spawn_child_kernel(inst);
    let ev = Arc::new(Mutex::new(Events::default()));
    let mut rec = Recorder {
        ev: ev.clone(),
        stop_kernel_at: u64::MAX,
        kernel_stop: Arc::new(AtomicBool::new(false)),
        stopped_at: Arc::new(Mutex::new(None)),
    };
    let host = std::thread::spawn(move || {
        let opts = HostOptions::new(inst, blob()).flow(FlowControl::Credit { window: 8 });
        let stop = AtomicBool::new(false);
        // Paced input (~2 kHz) so that the stream outlives the kill.
        let paced = feed(n, DT).into_iter().inspect(|_| {
            std::thread::sleep(Duration::from_micros(500));
        });
        run_host_with(&opts, paced, &mut rec, &stop)
    });
    wait_until("estimates", || ev.lock().unwrap().estimates >= 300);
    k1.kill().unwrap();
    let killed_at = Instant::now();
    k1.wait().unwrap();
    wait_until("loss report", || {
        ev.lock()
            .unwrap()
            .list
            .iter()
            .any(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
    });
    let k2 = spawn_child_kernel(inst);
    let h = host.join().unwrap().unwrap();
    // SIGTERM ends the new kernel cleanly (its own handler, not iceoryx2's).
    // SAFETY: plain kill(2) on our own child.
    unsafe { libc::kill(k2.id() as libc::pid_t, libc::SIGTERM) };
    let out = k2.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("CHILD-REPORT"))
        .unwrap_or("");
    assert!(line.contains("sessions=1"), "{stdout}");
    let ev = ev.lock().unwrap();
    let lost = ev
        .list
        .iter()
        .find(|(_, e)| matches!(e, HostEvent::KernelLost { .. }))
        .unwrap();
    let notice = lost.0 - killed_at;
    eprintln!("kill -9 noticed after {notice:?}; {line}; {h:?}");
    assert!(notice < Duration::from_secs(1), "{notice:?}");
    assert_eq!((h.kernel_losses, h.reconnects), (1, 1));
    assert_eq!(
        (h.published, h.kernel_ack, h.estimates_lost),
        (n as u64, n as u64, 0)
    );
}

#[test]
fn rejected_config_and_missing_kernel_are_errors() {
    let inst = "t_live_reject";
    let k = Kernel::spawn(KernelOptions::new(inst), Duration::ZERO);
    let stop = AtomicBool::new(false);
    let r = run_host(
        &HostOptions::new(inst, b"reject me".to_vec()),
        feed(10, DT).into_iter(),
        |_| {},
        &stop,
    );
    assert!(matches!(r, Err(LiveError::ConfigRejected { .. })), "{r:?}");
    assert_eq!(k.stop().configs_rejected, 1);

    let o = HostOptions::new("t_live_nokernel", blob())
        .connect_timeout(Some(Duration::from_millis(300)));
    let r = run_host(&o, feed(10, DT).into_iter(), |_| {}, &stop);
    assert!(matches!(r, Err(LiveError::NoKernel(_))), "{r:?}");
}

#[test]
fn stop_flag_ends_the_host() {
    let stop = AtomicBool::new(true);
    let o = HostOptions::new("t_live_stop", blob());
    let r = run_host(&o, feed(10, DT).into_iter(), |_| {}, &stop).unwrap();
    assert!(r.stopped);
}

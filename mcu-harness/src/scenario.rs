//! The two scenarios the harness runs, in `core` only, so the MCU binary and the host reference
//! execute the same code and print the same `result` lines:
//!
//! * **paper** — the benchmarks' paper case (`Config::paper(true)`, composite BHA, tool on,
//!   direct solver at the default dt, constant surface input at the configured rpm and WOB, as
//!   `benches/common`): [`WARMUP_STEPS`] untimed steps, then [`PAPER_STEPS`] steps each inside
//!   an instruction window.
//! * **streams** — every file of the baked-in `kernel_input` fuzz corpus, then
//!   [`Streams::random`] pseudo-random byte strings (fixed seed), each decoded by the fuzz
//!   target's own decoder (`fuzz/src/stream.rs`: the variant byte selects one of four twins,
//!   then inputs with NaN/±inf/subnormal channels, broken clocks and invalid tool states, each
//!   repeated 1..64 times, at most [`Streams::steps`] ≤ `MAX_STREAM_STEPS` steps per stream),
//!   every step inside a window.
//!
//! Each estimate goes into an FNV-1a digest of its bits, so "the same K steps give the same
//! estimates" is one line to compare between the target and the host. The instruction counts
//! themselves are taken outside the guest (QEMU plugin, `qemu/insn_windows.c`) at the
//! [`Probe`] markers; the guest prints how many windows each scenario opened (`target windows`
//! lines), so the counts can be assigned to scenarios.
//!
//! Lines: `result …` (must match between the target and the host build), `target …` (MCU-only:
//! stack, windows), `error …` (the run failed; the binary exits non-zero).

use core::fmt::{self, Write};
use core::hint::black_box;
use core::mem::MaybeUninit;

use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::units::{kn_to_n, rpm_to_rad_s};

use crate::stream::{self, Bytes};

/// Untimed steps before the timed ones: 0.5 s at the default dt, as the gungraun benchmark.
pub const WARMUP_STEPS: u32 = 500;
/// Timed (windowed) steps of the paper case.
pub const PAPER_STEPS: u32 = 2000;
/// Stack painted below the current stack pointer before a run of steps, bytes: far more than a
/// step needs (a step that reaches the bottom is reported as `saturated`).
pub const STEP_PAINT_BYTES: usize = 64 * 1024;
/// Stack painted before `Twin::new` (which returns the whole state by value), bytes.
pub const CONSTRUCT_PAINT_BYTES: usize = 3 * 1024 * 1024;

/// Which adversarial streams run beside the corpus files.
#[derive(Clone, Copy)]
pub struct Streams {
    /// Pseudo-random streams (64 B .. 3 KB of bytes each, the variant byte cycling 0..3).
    pub random: u32,
    /// Most steps per stream (at most the fuzz target's `MAX_STREAM_STEPS`).
    pub steps: u64,
}

impl Streams {
    /// From the settings `DRILLTWIN_MCU_RANDOM_STREAMS` and `DRILLTWIN_MCU_STREAM_STEPS`
    /// (unset: 8 streams, 4096 steps), `None` if one is not a number.
    pub const fn from_settings(random: Option<&str>, steps: Option<&str>) -> Option<Self> {
        let random = match random {
            Some(s) => match parse(s) {
                Some(v) if v <= u32::MAX as u64 => v as u32,
                _ => return None,
            },
            None => 8,
        };
        let steps = match steps {
            Some(s) => match parse(s) {
                Some(v) => v,
                None => return None,
            },
            None => stream::MAX_STREAM_STEPS,
        };
        Some(Self { random, steps })
    }
}

const fn parse(s: &str) -> Option<u64> {
    let b = s.as_bytes();
    if b.is_empty() {
        return None;
    }
    let mut v: u64 = 0;
    let mut i = 0;
    while i < b.len() {
        if !b[i].is_ascii_digit() || v > u64::MAX / 10 - 1 {
            return None;
        }
        v = v * 10 + (b[i] - b'0') as u64;
        i += 1;
    }
    Some(v)
}

/// Longest pseudo-random stream, bytes.
const RANDOM_MAX_BYTES: usize = 3000;

/// Pseudo-random stream `i` (xorshift64*, seeded by `i`) into `buf`.
fn random_stream(i: u32, buf: &mut [u8; RANDOM_MAX_BYTES]) -> &[u8] {
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15 ^ (u64::from(i) << 17 | u64::from(i));
    let mut next = move || {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    let len = 64 + (next() % (RANDOM_MAX_BYTES as u64 - 63)) as usize;
    for b in buf.iter_mut().take(len) {
        *b = (next() >> 56) as u8;
    }
    buf[0] = (i % 4) as u8;
    &buf[..len]
}

/// Instrumentation the scenarios call; the host's is a no-op.
pub trait Probe {
    /// Open an instruction window (a call to the `begin` marker function).
    fn begin(&mut self);
    /// Close it (a call to the `end` marker function).
    fn end(&mut self);
    /// Ask for a snapshot of the instruction mix of the windows since the last one.
    fn snapshot(&mut self);
    /// The current stack pointer (0 where unknown).
    fn sp(&self) -> usize;
    /// Fill up to `bytes` of the free stack below the current frame with a known pattern.
    fn paint_stack(&mut self, bytes: usize);
    /// Deepest stack use below `sp_ref` since the last paint: `(bytes, reached the painted
    /// bottom)`, or `None` where the stack is not measured (the host).
    fn stack_used(&self, sp_ref: usize) -> Option<(usize, bool)>;
}

/// The scenario could not run (the reason has been printed as an `error` line).
#[derive(Debug)]
pub struct Failed;

impl From<fmt::Error> for Failed {
    fn from(_: fmt::Error) -> Self {
        Failed
    }
}

/// FNV-1a over the bits of every estimate of a run.
#[derive(Clone, Copy)]
pub struct Digest(u64);

impl Digest {
    /// The empty digest.
    pub const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// Add every field of `e` (the f64s by their bits, the health, sweeps and state bytes).
    pub fn add(&mut self, e: &Estimate) {
        for x in e.f64_fields() {
            self.word(x.to_bits());
        }
        self.word(u64::from(e.health.0) | (u64::from(e.sweeps) << 32));
        self.word(u64::from(e.stuck) | (u64::from(e.estimator) << 8));
    }
}

/// What a run of steps saw, beside its digest.
struct Tally {
    digest: Digest,
    steps: u64,
    non_finite: u64,
    health_any: u32,
    sweeps_max: u32,
    last: Estimate,
}

impl Tally {
    fn new() -> Self {
        Self {
            digest: Digest::new(),
            steps: 0,
            non_finite: 0,
            health_any: 0,
            sweeps_max: 0,
            last: Estimate::default(),
        }
    }

    fn add(&mut self, e: &Estimate) {
        self.digest.add(e);
        self.steps += 1;
        if e.f64_fields().iter().any(|x| !x.is_finite()) {
            self.non_finite += 1;
        }
        self.health_any |= e.health.0;
        self.sweeps_max = self.sweeps_max.max(e.sweeps);
        self.last = *e;
    }
}

/// One step inside an instruction window.
#[inline(always)]
fn windowed_step<const N: usize, P: Probe>(
    twin: &mut Twin<N>,
    input: &SurfaceInput,
    probe: &mut P,
) -> Estimate {
    let input = black_box(*input);
    probe.begin();
    let e = twin.step(&input);
    probe.end();
    black_box(e)
}

/// Build the twin of `cfg` into `slot` (by value, as `Twin::new` returns it).
fn build<'a, const N: usize>(
    slot: &'a mut MaybeUninit<Twin<N>>,
    cfg: &Config,
    what: &str,
    out: &mut dyn Write,
) -> Result<&'a mut Twin<N>, Failed> {
    match Twin::<N>::new(cfg) {
        Ok(t) => Ok(slot.write(t)),
        Err(e) => {
            writeln!(out, "error {what} n={N}: configuration rejected: {e:?}")?;
            Err(Failed)
        }
    }
}

fn report_stack<P: Probe>(
    probe: &P,
    sp_ref: usize,
    what: &str,
    out: &mut dyn Write,
) -> Result<(), Failed> {
    if let Some((bytes, saturated)) = probe.stack_used(sp_ref) {
        let sat = if saturated { " saturated" } else { "" };
        writeln!(out, "target stack {what} bytes={bytes}{sat}")?;
    }
    Ok(())
}

/// The paper case: build, warm up, then [`PAPER_STEPS`] windowed steps. Opens one empty
/// calibration window first (the marker overhead), then one window per step.
pub fn paper<const N: usize, P: Probe>(
    slot: &mut MaybeUninit<Twin<N>>,
    probe: &mut P,
    out: &mut dyn Write,
) -> Result<(), Failed> {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = N as u32;
    let sp = probe.sp();
    probe.paint_stack(CONSTRUCT_PAINT_BYTES);
    let twin = build(slot, &cfg, "paper", out)?;
    report_stack(probe, sp, "construct", out)?;

    let omega = rpm_to_rad_s(cfg.operation.surface_rpm);
    let w0 = kn_to_n(cfg.operation.wob_kn);
    let dt = twin.dt();
    let mut t = 0.0;
    for _ in 0..WARMUP_STEPS {
        t += dt;
        twin.step(&SurfaceInput::new(t, omega, w0, true));
    }

    probe.begin();
    probe.end();
    writeln!(out, "target windows calibration 1")?;

    let sp = probe.sp();
    probe.paint_stack(STEP_PAINT_BYTES);
    let mut tally = Tally::new();
    let mut twist_max = 0.0f64;
    for _ in 0..PAPER_STEPS {
        t += dt;
        let e = windowed_step(twin, &SurfaceInput::new(t, omega, w0, true), probe);
        twist_max = twist_max.max(e.bit_twist_rad.abs());
        tally.add(&e);
    }
    report_stack(probe, sp, "step", out)?;
    probe.snapshot();
    writeln!(out, "target windows paper {PAPER_STEPS}")?;
    let e = &tally.last;
    writeln!(
        out,
        "result paper n={N} steps={} digest={:016x} non_finite={} health_any={:#x} sweeps_max={} \
         bit_speed_rad_s={:.6} bit_torque_nm={:.3} bit_twist_max_rad={:.4} hook_load_n={:.1}",
        tally.steps,
        tally.digest.0,
        tally.non_finite,
        tally.health_any,
        tally.sweeps_max,
        e.bit_speed_rad_s,
        e.bit_torque_nm,
        twist_max,
        e.hook_load_n,
    )?;
    if tally.non_finite != 0 {
        writeln!(
            out,
            "error paper n={N}: {} non-finite estimates",
            tally.non_finite
        )?;
        return Err(Failed);
    }
    Ok(())
}

/// Every stream of `corpus` (length-prefixed files, see build.rs), then the pseudo-random ones,
/// each on a freshly built twin of the variant its first byte selects. One window per step.
pub fn streams<const N: usize, P: Probe>(
    slot: &mut MaybeUninit<Twin<N>>,
    corpus: &[u8],
    set: Streams,
    probe: &mut P,
    out: &mut dyn Write,
) -> Result<(), Failed> {
    let mut rest = corpus;
    let mut index = 0u32;
    let mut stack_max = (0usize, false);
    let mut failed = false;
    let cap = set.steps.min(stream::MAX_STREAM_STEPS);
    let mut buf = [0u8; RANDOM_MAX_BYTES];
    loop {
        let data = if let Some((len, tail)) = rest.split_first_chunk::<4>() {
            let len = u32::from_le_bytes(*len) as usize;
            let Some((data, tail)) = tail.split_at_checked(len) else {
                writeln!(
                    out,
                    "error corpus: stream {index} truncated ({len} bytes announced)"
                )?;
                return Err(Failed);
            };
            rest = tail;
            data
        } else if !rest.is_empty() {
            writeln!(out, "error corpus: {} trailing bytes", rest.len())?;
            return Err(Failed);
        } else if let Some(r) = index
            .checked_sub(corpus_files(corpus))
            .filter(|&r| r < set.random)
        {
            random_stream(r, &mut buf)
        } else {
            break;
        };
        let len = data.len();

        let mut b = Bytes::new(data);
        let variant = usize::from(b.u8()) % stream::VARIANTS;
        let cfg = stream::variant_config(variant, N as u32);
        let lim = stream::limits(&cfg);
        let twin = build(slot, &cfg, "stream", out)?;
        let dt = twin.dt();
        let mut clock = 0.0f64;
        let mut tally = Tally::new();
        let sp = probe.sp();
        probe.paint_stack(STEP_PAINT_BYTES);
        while !b.is_empty() && tally.steps < cap {
            let (input, repeat) = stream::next_input(&mut b, &mut clock, dt, &lim);
            for _ in 0..repeat.min(cap - tally.steps) {
                let e = windowed_step(twin, &input, probe);
                tally.add(&e);
            }
        }
        if let Some((bytes, sat)) = probe.stack_used(sp) {
            stack_max = (stack_max.0.max(bytes), stack_max.1 | sat);
        }
        writeln!(
            out,
            "target windows stream{index} variant={variant} {}",
            tally.steps
        )?;
        writeln!(
            out,
            "result stream {index} n={N} variant={variant} bytes={len} steps={} digest={:016x} \
             non_finite={} health_any={:#x} sweeps_max={} recovered={}",
            tally.steps,
            tally.digest.0,
            tally.non_finite,
            tally.health_any,
            tally.sweeps_max,
            tally.health_any & Health::STATE_RECOVERED != 0,
        )?;
        if tally.non_finite != 0 {
            writeln!(
                out,
                "error stream {index} n={N}: {} non-finite estimates",
                tally.non_finite
            )?;
            failed = true;
        }
        index += 1;
    }
    if stack_max.0 != 0 || stack_max.1 {
        let sat = if stack_max.1 { " saturated" } else { "" };
        writeln!(out, "target stack streams bytes={}{sat}", stack_max.0)?;
    }
    probe.snapshot();
    writeln!(
        out,
        "result streams n={N} count={index} random={} steps_cap={cap}",
        set.random
    )?;
    if failed { Err(Failed) } else { Ok(()) }
}

/// Number of length-prefixed files in `corpus` (well-formed prefix only).
fn corpus_files(corpus: &[u8]) -> u32 {
    let mut rest = corpus;
    let mut n = 0;
    while let Some((len, tail)) = rest.split_first_chunk::<4>() {
        match tail.split_at_checked(u32::from_le_bytes(*len) as usize) {
            Some((_, t)) => rest = t,
            None => break,
        }
        n += 1;
    }
    n
}

//! Helpers shared by the fuzz targets: a heap-tracking global allocator (so a target can assert
//! that an input never makes the code under test allocate more than a stated bound), a byte
//! cursor, the decoder of fuzz bytes into `SurfaceInput` streams, the input-acceptance oracle
//! (the property test's, `tests/common/input_oracle.rs`, included by path) and the step counter
//! printed at exit.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use drilltwin_shared::wire::Estimate;

/// `System` plus live/peak byte accounting and the largest single request.
pub struct TrackingAlloc;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LARGEST: AtomicUsize = AtomicUsize::new(0);

fn note_alloc(size: usize) {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(live, Ordering::Relaxed);
    LARGEST.fetch_max(size, Ordering::Relaxed);
}

// SAFETY: forwards every call to `System` unchanged; the counters are plain atomics.
unsafe impl GlobalAlloc for TrackingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            note_alloc(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            note_alloc(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            note_alloc(new_size);
        }
        p
    }
}

/// Heap use of one fuzz input, measured between [`HeapProbe::start`] and [`HeapProbe::finish`].
pub struct HeapProbe {
    base: usize,
}

/// What a [`HeapProbe`] saw.
#[derive(Debug, Clone, Copy)]
pub struct HeapUse {
    /// Peak live bytes above the live bytes at the start.
    pub peak_above_start: usize,
    /// Largest single allocation request, bytes.
    pub largest: usize,
}

impl HeapProbe {
    /// Start measuring (resets the peak and the largest request).
    pub fn start() -> Self {
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        LARGEST.store(0, Ordering::Relaxed);
        Self { base }
    }
    /// Stop measuring.
    pub fn finish(self) -> HeapUse {
        HeapUse {
            peak_above_start: PEAK.load(Ordering::Relaxed).saturating_sub(self.base),
            largest: LARGEST.load(Ordering::Relaxed),
        }
    }
}

/// Reads fuzz bytes front to back; past the end every read yields zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    /// Wrap `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }
    /// Bytes left.
    pub fn len(&self) -> usize {
        self.data.len()
    }
    /// Nothing left?
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }
    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    /// The next eight bytes, little-endian.
    pub fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        for x in &mut b {
            *x = self.u8();
        }
        u64::from_le_bytes(b)
    }
    /// Up to `n` bytes.
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let n = n.min(self.data.len());
        let (a, b) = self.data.split_at(n);
        self.data = b;
        a
    }
    /// Everything left.
    pub fn rest(&mut self) -> &'a [u8] {
        let r = self.data;
        self.data = &[];
        r
    }
}

/// A value for a channel whose plausible range is `[lo, hi]`: the special floats (NaN, ±inf,
/// subnormals, ±max, ±0), raw bit patterns, and values spread over `[lo − 0.2 span, hi + 0.2
/// span]` (mostly in range, some just out).
pub fn channel_value(b: &mut Bytes<'_>, lo: f64, hi: f64) -> f64 {
    match b.u8() % 16 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => f64::from_bits(b.u64() & ((1 << 52) - 1)) * if b.u8() & 1 == 0 { 1.0 } else { -1.0 },
        4 => f64::MAX,
        5 => -f64::MAX,
        6 => 0.0,
        7 => -0.0,
        8 => f64::from_bits(b.u64()),
        9 => -(1.0 + f64::from(b.u16())),
        _ => {
            let span = hi - lo;
            lo - 0.2 * span + 1.4 * span * f64::from(b.u16()) / 65535.0
        }
    }
}

/// Rig-clock model of a decoded stream: `clock` is the rig's own time (advances by `dt` per
/// input, jumps forward on a feed gap); glitches put other values in `time_s` without moving it.
pub fn input_time(b: &mut Bytes<'_>, clock: &mut f64, dt: f64) -> f64 {
    match b.u8() % 12 {
        0 => f64::NAN,
        1 => f64::INFINITY,
        2 => f64::NEG_INFINITY,
        3 => *clock,                                   // repeated
        4 => *clock - dt * (1.0 + f64::from(b.u16())), // backwards glitch
        5 => {
            // a feed gap: the rig clock itself jumps forward
            *clock += 0.01 * f64::from(b.u16());
            *clock
        }
        6 => f64::from_bits(b.u64()),
        7 => 1.0e300, // far-future glitch
        _ => {
            *clock += dt;
            *clock
        }
    }
}

// The input-acceptance oracle, shared with the property test (`tests/common/input_oracle.rs`).
#[path = "../../tests/common/input_oracle.rs"]
mod input_oracle;
pub use input_oracle::{InputOracle, Limits};

/// Every `f64` field of an estimate ([`Estimate::f64_fields`]).
pub fn estimate_fields(e: &Estimate) -> [f64; drilltwin_shared::wire::ESTIMATE_F64_FIELDS] {
    e.f64_fields()
}

static STEPS: AtomicU64 = AtomicU64::new(0);
static RUNS: AtomicU64 = AtomicU64::new(0);
static NON_FINITE: AtomicU64 = AtomicU64::new(0);

/// Count `n` stepped inputs of one fuzz execution.
pub fn count_steps(n: u64) {
    STEPS.fetch_add(n, Ordering::Relaxed);
    RUNS.fetch_add(1, Ordering::Relaxed);
}

/// Count a non-finite estimate field (the target then panics, so this is for the exit line).
pub fn count_non_finite() {
    NON_FINITE.fetch_add(1, Ordering::Relaxed);
}

extern "C" fn print_counts() {
    eprintln!(
        "drilltwin-fuzz kernel_input: executions {} inputs stepped {} non-finite outputs {}",
        RUNS.load(Ordering::Relaxed),
        STEPS.load(Ordering::Relaxed),
        NON_FINITE.load(Ordering::Relaxed)
    );
}

unsafe extern "C" {
    fn atexit(cb: extern "C" fn()) -> i32;
}

/// Print the step counter when the process exits (libFuzzer ends with `exit`).
pub fn print_counts_at_exit() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // SAFETY: registers a plain `extern "C"` function with no captured state.
        unsafe {
            atexit(print_counts);
        }
    });
}

//! Helpers shared by the fuzz targets: a heap-tracking global allocator (so a target can assert
//! that an input never makes the code under test allocate more than a stated bound), a byte
//! cursor and the decoder of fuzz bytes into `SurfaceInput` streams (both in `src/stream.rs`, which is
//! `core` only so the MCU harness replays the corpus through the same code), the
//! input-acceptance oracle (the property test's, `tests/common/input_oracle.rs`, included by path),
//! and the step counter printed at exit.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use drilltwin_shared::wire::Estimate;

mod stream;
pub use stream::{
    Bytes, Limits, MAX_STREAM_STEPS, VARIANTS, channel_value, input_time, limits, next_input,
    variant_config,
};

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

// The input-acceptance oracle, shared with the property test (`tests/common/input_oracle.rs`,
// which names its own `Limits`, the same `[f64; 4]` as `stream::Limits`).
#[path = "../../tests/common/input_oracle.rs"]
mod input_oracle;
pub use input_oracle::InputOracle;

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

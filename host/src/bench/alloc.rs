//! The counting allocator: [`System`] plus a process-wide and a per-thread allocation count, so
//! the step benchmark can report the heap allocations of its timed loop (the `drilltwin`
//! binary and `host/tests/bench.rs` install it as their `#[global_allocator]`).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

pub(super) static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Allocations made by this thread. A `Cell<u64>` with a const initialiser: no destructor,
    /// no lazy registration, so the allocator can use it without allocating itself.
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// Count one allocation, process-wide and for the calling thread.
pub(super) fn count_allocation() {
    ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // `try_with`: a thread that allocates while its thread-locals are torn down is still
    // counted process-wide.
    let _ = THREAD_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// A global allocator that forwards to [`System`] and counts allocations (alloc, alloc_zeroed
/// and realloc; frees are not counted), process-wide ([`allocation_count`]) and per thread
/// ([`thread_allocation_count`]: what the timed loop reports, so that another thread's
/// allocations, e.g. a test harness's, are not charged to the kernel). Install it in a binary
/// with `#[global_allocator] static A: drilltwin_host::bench::CountingAlloc = CountingAlloc;`.
/// Cost: one relaxed atomic increment and one thread-local increment per allocation.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

// SAFETY: every method forwards unchanged to `System`, which upholds the `GlobalAlloc` contract;
// the counter has no effect on the memory returned.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations counted by [`CountingAlloc`] since the start of the process (0 if it is not the
/// global allocator).
pub fn allocation_count() -> u64 {
    ALLOCATIONS.load(Ordering::Relaxed)
}

/// Allocations the calling thread made, as counted by [`CountingAlloc`] (0 if it is not the
/// global allocator).
pub fn thread_allocation_count() -> u64 {
    THREAD_ALLOCATIONS.try_with(Cell::get).unwrap_or(0)
}

/// True if [`CountingAlloc`] is this process's global allocator (one probe allocation).
pub fn counting_allocator_installed() -> bool {
    let before = thread_allocation_count();
    let probe = std::hint::black_box(Box::new(0u64));
    drop(probe);
    thread_allocation_count() > before
}

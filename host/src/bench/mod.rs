//! `drilltwin bench`: wall-clock benchmarks of the kernel step and of the IPC round trip.
//!
//! * [`run_step_bench`] (`drilltwin bench step`) steps the paper's case for `--steps` steps after
//!   a warm-up, timing every step with [`std::time::Instant`] into a preallocated buffer (nothing is
//!   allocated in the timed loop). It runs two cases, each with both solvers:
//!   - `paper`: the configured case (by default the embedded paper case, composite BHA, tool on).
//!     The string is vertical, so its lateral DOFs stay exactly zero and the kernel skips them;
//!   - `contact`: the same with an eccentric mass on every BHA section
//!     (`--eccentricity-mm`, MODEL.md §1.4) and a lateral push of the node at the top of the BHA
//!     into the wall, so the lateral chain and the contact law are live.
//!
//!   Each case is reported with the direct block-tridiagonal solver and with node iteration side
//!   by side, with the node-iteration / direct ratio, so the cost of the paper's iteration is
//!   always shown against the exact solve of the same system.
//! * [`run_ipc_bench`] (`drilltwin bench ipc`) measures host → runner → host round trips with
//!   [`ipc::measure_round_trip`] for each wait strategy, and the sustained ping-pong rate.
//!
//! Heap allocations the benchmark thread makes in the timed loop are counted by
//! [`CountingAlloc`] when the binary installs it as its `#[global_allocator]` (the `drilltwin` binary does); otherwise they are reported as
//! not measured. Timings are only meaningful from a release build on a quiet machine: every
//! report carries the 1-minute load average before and after.
//!
//! Files: the counting allocator (`alloc.rs`), the step benchmark (`step.rs`) and its
//! platform baseline (`platform.rs`), the IPC round trip ([`ipc`]), the reports and their text
//! form (`report.rs`).

mod alloc;
pub mod ipc;
mod platform;
mod report;
mod step;

pub use alloc::*;
pub use ipc::{IpcBenchOptions, run_ipc_bench};
use platform::*;
pub use report::*;
pub use step::*;

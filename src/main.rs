//! The `drilltwin` binary: a thin wrapper over `drilltwin_host::cli`.
//!
//! It installs the counting allocator (`System` plus one relaxed atomic increment per
//! allocation) so that `drilltwin bench step` can report heap allocations in its timed loop.

#[global_allocator]
static ALLOC: drilltwin_host::bench::CountingAlloc = drilltwin_host::bench::CountingAlloc;

fn main() {
    std::process::exit(drilltwin_host::cli::main());
}

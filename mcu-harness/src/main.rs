//! The kernel on the target: a `no_std`, `no_main` binary for `thumbv7em-none-eabihf` that
//! builds the paper case at a compiled N (feature `n32`/`n64`/`n128`/`n256`), steps it, replays
//! the `kernel_input` fuzz corpus, and reports over semihosting (run under QEMU by
//! `scripts/target.sh`, which also counts instructions per step with a TCG plugin).
//!
//! Built for the host, the same scenarios run as an ordinary program (`drilltwin-mcu
//! [N…]`): its `result` lines are the bit-for-bit reference for the target's. MODEL.md is not
//! implemented here; only the kernel's public root API is used (`Twin::new`, `step`, `dt`,
//! `size_bytes`, `Config::paper`).
#![cfg_attr(target_os = "none", no_std, no_main)]

mod scenario;
// The fuzz target's decoder, shared by path so the same bytes decode to the same inputs here
// (core only). The fuzz crate uses the items this binary does not.
#[allow(dead_code)]
#[path = "../../fuzz/src/stream.rs"]
mod stream;

#[cfg(target_os = "none")]
mod mcu;

#[cfg(not(target_os = "none"))]
mod host;
#[cfg(not(target_os = "none"))]
mod report;

/// The adversarial streams (see build.rs).
static CORPUS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/corpus.bin"));

#[cfg(not(target_os = "none"))]
fn main() -> std::process::ExitCode {
    host::main()
}

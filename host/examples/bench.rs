//! `drilltwin bench …` as a stand-alone example, until the subcommand is wired into `cli.rs`:
//! the same argument parser ([`BenchCommand`]) and the same counting allocator as the binary.
//!
//! `cargo run --release -p drilltwin-host --example bench -- step --elements 128 --steps 1000000`
//! `cargo run --release -p drilltwin-host --example bench -- ipc --samples 100000`

use clap::Parser;
use drilltwin_host::bench::{self, BenchCommand, CountingAlloc};

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// drilltwin bench (example front end).
#[derive(Debug, Parser)]
#[command(name = "bench")]
struct Cli {
    #[command(subcommand)]
    what: BenchCommand,
}

fn main() -> anyhow::Result<()> {
    bench::main(Cli::parse().what)
}

//! The host side: the same scenarios as the MCU binary, as the bit-for-bit reference
//! (`drilltwin-mcu [N…]`, default all four sizes), and the report that turns the emulated
//! runs' logs into the benchmark table (`drilltwin-mcu report DIR`, see [`crate::report`]).

use std::fmt::Write as _;
use std::io::Write as _;
use std::mem::MaybeUninit;
use std::process::ExitCode;

use drilltwin_kernel::Twin;

use crate::scenario::{self, Probe, Streams};

/// Host probe: no markers, no stack measurement.
struct Host;

impl Probe for Host {
    fn begin(&mut self) {}
    fn end(&mut self) {}
    fn snapshot(&mut self) {}
    fn sp(&self) -> usize {
        0
    }
    fn paint_stack(&mut self, _bytes: usize) {}
    fn stack_used(&self, _sp_ref: usize) -> Option<(usize, bool)> {
        None
    }
}

fn run<const N: usize>(set: Streams) -> (String, bool) {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "host n={N} state_bytes={} size_of={}",
        Twin::<N>::size_bytes(),
        std::mem::size_of::<Twin<N>>()
    );
    let mut slot: Box<MaybeUninit<Twin<N>>> = Box::new_uninit();
    let ok = scenario::paper::<N, _>(&mut slot, &mut Host, &mut out).is_ok()
        & scenario::streams::<N, _>(&mut slot, crate::CORPUS, set, &mut Host, &mut out).is_ok();
    (out, ok)
}

/// Stack of the thread that builds a twin (`Twin::new` returns the state by value).
const STACK_BYTES: usize = 64 << 20;

/// `drilltwin-mcu [N…]` or `drilltwin-mcu report DIR`.
pub fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("report") {
        return match args.get(1) {
            Some(dir) if args.len() == 2 => crate::report::main(std::path::Path::new(dir)),
            _ => {
                eprintln!("usage: drilltwin-mcu report DIR");
                ExitCode::from(2)
            }
        };
    }
    let mut sizes = Vec::new();
    for a in &args {
        match a.parse::<usize>() {
            Ok(n @ (32 | 64 | 128 | 256)) => sizes.push(n),
            _ => {
                eprintln!("drilltwin-mcu: N must be 32, 64, 128 or 256, got {a:?}");
                return ExitCode::from(2);
            }
        }
    }
    if sizes.is_empty() {
        sizes = vec![32, 64, 128, 256];
    }
    // The same settings the MCU build bakes in (scripts/target.sh exports them for both).
    let (r, s) = (
        std::env::var("DRILLTWIN_MCU_RANDOM_STREAMS").ok(),
        std::env::var("DRILLTWIN_MCU_STREAM_STEPS").ok(),
    );
    let Some(set) = Streams::from_settings(r.as_deref(), s.as_deref()) else {
        eprintln!(
            "drilltwin-mcu: DRILLTWIN_MCU_RANDOM_STREAMS={r:?} / DRILLTWIN_MCU_STREAM_STEPS={s:?}: not a number"
        );
        return ExitCode::from(2);
    };
    let mut all_ok = true;
    for n in sizes {
        let job = std::thread::Builder::new()
            .stack_size(STACK_BYTES)
            .spawn(move || match n {
                32 => run::<32>(set),
                64 => run::<64>(set),
                128 => run::<128>(set),
                _ => run::<256>(set),
            });
        let (out, ok) = match job.map(|h| h.join()) {
            Ok(Ok(r)) => r,
            _ => {
                eprintln!("drilltwin-mcu: the N = {n} run did not finish");
                return ExitCode::FAILURE;
            }
        };
        let _ = std::io::stdout().write_all(out.as_bytes());
        all_ok &= ok;
    }
    if all_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

//! The MCU side: reset entry (cortex-m-rt), semihosting output and exit, the instruction-window
//! marker functions the QEMU plugin keys on, and stack painting. The twin lives in `.bss`.

use core::arch::asm;
use core::fmt::Write;
use core::mem::MaybeUninit;

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use drilltwin_kernel::Twin;

use crate::scenario::{self, Probe, Streams};

/// The compiled number of elements.
pub const N: usize = if cfg!(feature = "n32") {
    32
} else if cfg!(feature = "n64") {
    64
} else if cfg!(feature = "n128") {
    128
} else if cfg!(feature = "n256") {
    256
} else {
    0
};
const _: () = assert!(
    N != 0,
    "build the MCU binary with one of the features n32, n64, n128, n256"
);

/// The adversarial streams, as set at build time (scripts/target.sh exports the settings).
const STREAMS: Streams = match Streams::from_settings(
    option_env!("DRILLTWIN_MCU_RANDOM_STREAMS"),
    option_env!("DRILLTWIN_MCU_STREAM_STEPS"),
) {
    Some(s) => s,
    None => panic!("DRILLTWIN_MCU_RANDOM_STREAMS / DRILLTWIN_MCU_STREAM_STEPS: not a number"),
};

/// The state, in `.bss` so the ELF's section sizes show it.
static mut TWIN: MaybeUninit<Twin<N>> = MaybeUninit::uninit();

const PATTERN: u32 = 0xC0DE_5AC5;

/// Opens an instruction window (the plugin keys on this function's address).
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn drilltwin_mark_begin() {
    // Not `nomem`: the asm is a compiler barrier, so no memory access moves across the marker.
    unsafe { asm!("nop", options(nostack, preserves_flags)) }
}

/// Closes an instruction window. A body unlike `begin`'s, so the two are never merged.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn drilltwin_mark_end() {
    unsafe { asm!("nop", "nop", options(nostack, preserves_flags)) }
}

/// Asks the plugin for an instruction-mix snapshot.
#[unsafe(no_mangle)]
#[inline(never)]
pub extern "C" fn drilltwin_mark_snapshot() {
    unsafe { asm!("nop", "nop", "nop", options(nostack, preserves_flags)) }
}

#[inline(always)]
fn sp_now() -> usize {
    let sp: usize;
    unsafe { asm!("mov {}, sp", out(reg) sp, options(nomem, nostack, preserves_flags)) };
    sp
}

struct Mcu {
    painted_bottom: usize,
    painted_top: usize,
}

impl Probe for Mcu {
    fn begin(&mut self) {
        drilltwin_mark_begin();
    }
    fn end(&mut self) {
        drilltwin_mark_end();
    }
    fn snapshot(&mut self) {
        drilltwin_mark_snapshot();
    }
    fn sp(&self) -> usize {
        sp_now()
    }
    #[inline(never)]
    fn paint_stack(&mut self, bytes: usize) {
        // Below this function's own frame (minus a margin) nothing is live.
        let top = (sp_now() - 64) & !3;
        let heap = cortex_m_rt::heap_start() as usize;
        let bottom = top.saturating_sub(bytes).max(heap + 3) & !3;
        let mut a = bottom;
        while a < top {
            unsafe { core::ptr::write_volatile(a as *mut u32, PATTERN) };
            a += 4;
        }
        self.painted_bottom = bottom;
        self.painted_top = top;
    }
    fn stack_used(&self, sp_ref: usize) -> Option<(usize, bool)> {
        let mut a = self.painted_bottom;
        while a < self.painted_top {
            if unsafe { core::ptr::read_volatile(a as *const u32) } != PATTERN {
                return Some((sp_ref.saturating_sub(a), a == self.painted_bottom));
            }
            a += 4;
        }
        Some((0, false))
    }
}

fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    // Not under a debugger or QEMU: stay here.
    loop {
        cortex_m::asm::wfi();
    }
}

#[entry]
fn main() -> ! {
    let Ok(mut out) = hio::hstdout() else {
        exit(false)
    };
    let mut probe = Mcu {
        painted_bottom: 0,
        painted_top: 0,
    };
    let _ = writeln!(
        out,
        "target n={N} state_bytes={} size_of={} stack_top={:#x} heap_start={:#x}",
        Twin::<N>::size_bytes(),
        core::mem::size_of::<Twin<N>>(),
        sp_now(),
        cortex_m_rt::heap_start() as usize,
    );
    // SAFETY: the only reference to TWIN, taken once here (the pointer is never null).
    let Some(slot) = (unsafe { (&raw mut TWIN).as_mut() }) else {
        exit(false)
    };
    let ok = scenario::paper::<N, _>(slot, &mut probe, &mut out).is_ok()
        & scenario::streams::<N, _>(slot, crate::CORPUS, STREAMS, &mut probe, &mut out).is_ok();
    let _ = writeln!(out, "target done ok={ok}");
    exit(ok)
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut out) = hio::hstdout() {
        let _ = writeln!(out, "error panic: {info}");
    }
    exit(false)
}

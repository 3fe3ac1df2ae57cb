//! A `no_std`, `no_main` binary that links `drilltwin-kernel` and `drilltwin-shared` and steps a
//! twin. It fails to link if either crate pulls in `std` (duplicate `panic_impl`) or needs a heap
//! ("no global memory allocator found"): the library build alone does not catch the latter
//! (DEPS-NOTES §2). It builds and runs on the host target; prints `nostd-check OK`.
#![no_std]
#![no_main]

use drilltwin_kernel::{Config, SurfaceInput, Twin};

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe { exit(101) }
}

#[link(name = "c")]
unsafe extern "C" {
    fn write(fd: i32, b: *const u8, n: usize) -> isize;
    fn exit(code: i32) -> !;
}

fn say(msg: &str) {
    unsafe {
        write(1, msg.as_ptr(), msg.len());
    }
}

/// Entry point called by the C runtime.
#[unsafe(no_mangle)]
pub extern "C" fn main(_argc: i32, _argv: *const *const u8) -> i32 {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = 32;
    let mut twin = match Twin::<32>::new(&cfg) {
        Ok(t) => t,
        Err(_) => {
            say("nostd-check FAILED: config rejected\n");
            return 1;
        }
    };
    let mut ok = true;
    for k in 1..=2000u32 {
        let e = twin.step(&SurfaceInput::new(
            k as f64 * twin.dt(),
            12.566,
            140e3,
            true,
        ));
        ok &= e.bit_speed_rad_s.is_finite() && e.hook_load_n > 1.0e6;
    }
    // the config's postcard encoding (into a stack buffer) and hash, also without a heap
    ok &= cfg.hash64().is_some();
    // the well path and hole of a surveyed config, sampled at every node, without a heap
    for s in [
        [0.0, 0.0, 0.0],
        [1500.0, 0.0, 0.0],
        [2100.0, 60.0, 0.0],
        [5500.0, 60.0, 0.0],
    ] {
        ok &= cfg.well.survey.push(s).is_ok();
    }
    match drilltwin_kernel::well::Well::from_config(&cfg) {
        Ok(well) => {
            let mds: [f64; 32] = core::array::from_fn(|i| 170.0 * (i + 1) as f64);
            let mut out = [drilltwin_kernel::well::WellPoint::default(); 32];
            well.sample(&mds, &mut out);
            ok &= out[31].path.tvd > 3000.0 && out[31].path.tvd.is_finite();
        }
        Err(_) => ok = false,
    }
    ok &= cfg.hash64().is_some();
    if ok {
        say("nostd-check OK\n");
        0
    } else {
        say("nostd-check FAILED\n");
        1
    }
}

/// The precompiled x86_64 libcore references this symbol; with panic = "abort" it is never called.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}

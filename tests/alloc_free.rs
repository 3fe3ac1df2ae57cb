//! Item 8: zero heap allocations over 10⁴ steps, counted by a global allocator in this test
//! binary (its own file). Only the stepping thread's allocations are counted, so the test
//! harness's own threads (output capture, timers) cannot make it fail.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use drilltwin::kernel::{Config, SurfaceInput, Twin};
use drilltwin::shared::config::{Solver, TopDriveMode};
use drilltwin::shared::wire::Channels;

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ten_thousand_steps_allocate_nothing() {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(|| {
            // Both solvers with the paper's bit law, and both with the depth-of-cut law (its
            // bottom-hole profile is a fixed-size array inside the twin); the top drive as a
            // machine (issue 15 item 2); the estimator with its bit-law identification fed a
            // measured torque and hook load throughout (issue 15 item 4).
            for (solver, depth_of_cut, mode) in [
                (Solver::Direct, false, TopDriveMode::Kinematic),
                (Solver::NodeIteration, false, TopDriveMode::Kinematic),
                (Solver::Direct, true, TopDriveMode::Kinematic),
                (Solver::NodeIteration, true, TopDriveMode::Kinematic),
                (Solver::Direct, false, TopDriveMode::Machine),
            ] {
                let mut cfg = Config::paper(true);
                cfg.sim.elements = 64;
                cfg.sim.solver = solver;
                if depth_of_cut {
                    cfg.bit_rock.law = drilltwin::shared::config::BitLawKind::DepthOfCut;
                    cfg.operation.wob_amplitude_kn = 0.0;
                }
                cfg.top_drive.mode = mode;
                cfg.estimator.identify_bit_law = true;
                let mut twin = Box::new(Twin::<64>::new(&cfg).unwrap());
                // lateral DOFs live and in contact part of the time: the full code path
                twin.perturb_lateral(20, [0.09, 0.0], [0.5, 0.0]);
                let omega = 12.566_370_614_359_172;
                let mut acc = 0.0;
                let before = ALLOCS.load(Ordering::Relaxed);
                COUNTING.with(|c| c.set(true));
                for k in 1..=10_000u64 {
                    // measured torque (swinging: the break-away identification runs too) and
                    // hook load: the estimator and its identification on every step
                    let mut u = SurfaceInput::new(k as f64 * 1e-4, omega, 140e3, true);
                    u.surface_torque_nm = 9e3 + 3e3 * (k as f64 * 1e-3).sin();
                    u.hook_load_n = 1.3e6;
                    u.valid = Channels(Channels::MEASURED);
                    let e = twin.step(&u);
                    acc += e.bit_speed_rad_s + e.max_contact_force_n;
                }
                COUNTING.with(|c| c.set(false));
                let n = ALLOCS.load(Ordering::Relaxed) - before;
                assert!(acc.is_finite());
                assert!(acc > 0.0);
                assert_eq!(
                    n, 0,
                    "{solver:?} (depth of cut {depth_of_cut}, {mode:?}): {n} allocations in 10^4 steps"
                );
            }
            // The counter does count: a Vec on this thread is seen.
            COUNTING.with(|c| c.set(true));
            let v: Vec<u8> = Vec::with_capacity(std::hint::black_box(64));
            COUNTING.with(|c| c.set(false));
            drop(v);
            assert!(ALLOCS.load(Ordering::Relaxed) >= 1);
        })
        .unwrap()
        .join()
        .unwrap();
}

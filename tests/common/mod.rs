//! Helpers shared by the workspace-level tests.
#![allow(dead_code)]

use drilltwin::kernel::{Config, Estimate, SurfaceInput, Twin};

pub mod input_oracle;

/// Run `f` on a thread with a stack large enough to build any twin.
pub fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("test thread panicked")
}

/// A boxed twin.
pub fn twin<const N: usize>(cfg: &Config) -> Box<Twin<N>> {
    Box::new(Twin::<N>::new(cfg).expect("valid config"))
}

/// Step at constant surface speed / WOB for `steps` steps, collecting every `every`-th estimate.
pub fn run<const N: usize>(
    t: &mut Twin<N>,
    steps: u64,
    rad_s: f64,
    wob_n: f64,
    tool: bool,
    every: u64,
) -> Vec<Estimate> {
    let dt = t.dt();
    let t0 = t.time();
    let mut out = Vec::new();
    for k in 1..=steps {
        let e = t.step(&SurfaceInput::new(t0 + k as f64 * dt, rad_s, wob_n, tool));
        if k % every == 0 {
            out.push(e);
        }
    }
    out
}

/// The paper's 120 rpm in rad/s.
pub const OMEGA: f64 = 120.0 * std::f64::consts::PI / 30.0;

//! Step the embedded default case (paper Table 1/2, composite BHA) for a few seconds in-process
//! and print the bit estimate once per simulated second.
//!
//! `cargo run --release --example paper_case -- [seconds] [conventional]`
use drilltwin::kernel::{Config, SurfaceInput, Twin};
use drilltwin::shared::units::{n_to_kn, nm_to_knm, rad_s_to_rpm};

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let composite = args.next().as_deref() != Some("conventional");
    let cfg = Config::paper(composite);
    let h = std::thread::Builder::new().stack_size(64 << 20).spawn(move || {
        let mut twin = Box::new(Twin::<128>::new(&cfg).expect("default config is valid"));
        println!("twin size {} bytes, courant {:.2}", Twin::<128>::size_bytes(), twin.model().courant(cfg.sim.dt_s));
        let dt = twin.dt();
        let steps = (seconds / dt).round() as u64;
        let every = (1.0 / dt).round() as u64;
        let omega = cfg.operation.surface_rpm * std::f64::consts::PI / 30.0;
        let w0 = cfg.operation.wob_kn * 1e3;
        let t0 = std::time::Instant::now();
        let mut max_sweeps = 0;
        for k in 1..=steps {
            let e = twin.step(&SurfaceInput::new(k as f64 * dt, omega, w0, composite));
            max_sweeps = max_sweeps.max(e.sweeps);
            if k % every == 0 || k < 3 {
                println!(
                    "t={:7.3} bit {:7.2} rpm  Tbit {:6.3} kNm  WOB {:7.2} kN  Tsurf {:7.3} kNm  hook {:8.1} kN  stuck {} sweeps {} res {:.1e} flags {:#x}",
                    e.time_s, rad_s_to_rpm(e.bit_speed_rad_s), nm_to_knm(e.bit_torque_nm), n_to_kn(e.bit_force_n),
                    nm_to_knm(e.surface_torque_nm), n_to_kn(e.hook_load_n), e.stuck, e.sweeps, e.residual, e.health.0
                );
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        println!("{steps} steps in {wall:.2} s: {:.2} us/step, real-time factor {:.1}, max sweeps {max_sweeps}", wall / steps as f64 * 1e6, seconds / wall);
    }).unwrap();
    h.join().unwrap();
}

//! Configuration: arbitrary bytes as a TOML file (`config_file::parse`, i.e. serde + validate)
//! and as a postcard blob (what the kernel process receives). Asserted: no panic; a config that
//! validates survives a postcard round trip, and if it is for N = 32 a twin builds from it and
//! its first steps give finite estimates (a validated config must give a usable model).
#![no_main]

use drilltwin_fuzz::estimate_fields;
use drilltwin_host::config_file;
use drilltwin_kernel::{Config, SurfaceInput, Twin};
use drilltwin_shared::config::CONFIG_BLOB_MAX;
use libfuzzer_sys::fuzz_target;

fn exercise(cfg: &Config) {
    let mut buf = [0u8; CONFIG_BLOB_MAX];
    if let Ok(bytes) = postcard::to_slice(cfg, &mut buf) {
        let back: Config = postcard::from_bytes(bytes).expect("a config round-trips");
        assert_eq!(back.hash64(), cfg.hash64());
    }
    if cfg.sim.elements == 32 {
        match Twin::<32>::new(cfg) {
            Ok(twin) => {
                let mut twin = Box::new(twin);
                let w = cfg.operation.surface_rpm * std::f64::consts::PI / 30.0;
                for k in 1..=20 {
                    let e = twin.step(&SurfaceInput::new(
                        k as f64 * twin.dt(),
                        w,
                        cfg.operation.wob_kn * 1e3,
                        cfg.tool.enabled,
                    ));
                    assert!(
                        estimate_fields(&e).iter().all(|x| x.is_finite()),
                        "non-finite estimate from a validated config: {e:?}\n{cfg:?}"
                    );
                }
            }
            // The mesher may still refuse a string (too few elements for its sections).
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(cfg) = config_file::parse(text, "fuzz")
    {
        exercise(&cfg);
    }
    if let Ok(cfg) = postcard::from_bytes::<Config>(data) {
        match cfg.validate() {
            Ok(()) => exercise(&cfg),
            Err(e) => {
                let _ = e.to_string();
            }
        }
    }
});

//! Build script of the target harness.
//!
//! * For the MCU (`target_os = "none"`): puts `memory.x` on the linker search path and links the
//!   binaries with cortex-m-rt's `link.x` (per-crate, so no `.cargo/config.toml` is needed and no
//!   other crate is affected).
//! * For every build: bakes the adversarial input streams into the binary. Each file of the
//!   folders in `DRILLTWIN_MCU_CORPUS` (`:`-separated; default: the committed seeds of the
//!   `kernel_input` fuzz target) becomes one stream, in file-name order, in
//!   `$OUT_DIR/corpus.bin` as a little-endian `u32` length followed by the bytes. The MCU binary
//!   and the host reference include the same file, so they replay the same streams (and the
//!   same pseudo-random ones, `scenario::Streams`).
use std::path::PathBuf;
use std::{env, fs};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let manifest = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));

    if env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("none") {
        fs::copy(manifest.join("memory.x"), out.join("memory.x")).expect("copy memory.x");
        println!("cargo:rustc-link-search={}", out.display());
        println!("cargo:rustc-link-arg-bins=-Tlink.x");
    }
    println!("cargo:rerun-if-changed=memory.x");

    println!("cargo:rerun-if-env-changed=DRILLTWIN_MCU_CORPUS");
    let dirs = env::var("DRILLTWIN_MCU_CORPUS").unwrap_or_else(|_| {
        manifest
            .join("../fuzz/seeds/kernel_input")
            .display()
            .to_string()
    });
    let mut files = Vec::new();
    for dir in dirs.split(':').filter(|d| !d.is_empty()) {
        println!("cargo:rerun-if-changed={dir}");
        let entries = fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("DRILLTWIN_MCU_CORPUS: cannot read folder {dir}: {e}"));
        for e in entries {
            let p = e.expect("read_dir entry").path();
            if p.is_file() {
                files.push(p);
            }
        }
    }
    files.sort_by(|a, b| a.file_name().cmp(&b.file_name()).then(a.cmp(b)));
    let mut blob = Vec::new();
    for p in &files {
        let data = fs::read(p).unwrap_or_else(|e| panic!("read {}: {e}", p.display()));
        let len = u32::try_from(data.len()).expect("corpus file below 4 GiB");
        blob.extend_from_slice(&len.to_le_bytes());
        blob.extend_from_slice(&data);
    }
    // Read by the MCU binary through option_env! (scenario::Streams).
    println!("cargo:rerun-if-env-changed=DRILLTWIN_MCU_RANDOM_STREAMS");
    println!("cargo:rerun-if-env-changed=DRILLTWIN_MCU_STREAM_STEPS");
    fs::write(out.join("corpus.bin"), &blob).expect("write corpus.bin");
}

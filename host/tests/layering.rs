//! The host's layering, checked on its own sources (the code, not the comments): the library
//! never uses the command line (`crate::cli`), a command file (`src/cli/*.rs` other than
//! `mod.rs`) uses no other command file (only the shared flags of `cli::args`), and the host end
//! of the link does not use the kernel end (they share only the wire types and the transport).

use std::path::{Path, PathBuf};

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The lines of `p` that are code: comments (`//`, `//!`, `///`) left out.
fn code(p: &Path) -> Vec<(usize, String)> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim_start().starts_with("//"))
        .map(|(i, l)| (i + 1, l.to_string()))
        .collect()
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn the_library_never_uses_the_command_line() {
    let mut files = Vec::new();
    rs_files(&src(), &mut files);
    let cli = src().join("cli");
    let mut bad = Vec::new();
    for f in files.iter().filter(|f| !f.starts_with(&cli)) {
        for (n, l) in code(f) {
            if l.contains("crate::cli") {
                bad.push(format!("{}:{n}: {l}", f.display()));
            }
        }
    }
    assert!(files.len() > 40, "{} files: wrong folder?", files.len());
    assert!(bad.is_empty(), "the library uses cli:\n{}", bad.join("\n"));
}

#[test]
fn a_command_file_uses_no_other_command_file() {
    let mut files = Vec::new();
    rs_files(&src().join("cli"), &mut files);
    let mut bad = Vec::new();
    for f in files.iter().filter(|f| !f.ends_with("mod.rs")) {
        for (n, l) in code(f) {
            let other =
                l.contains("crate::cli") || (l.contains("super::") && !l.contains("super::args"));
            if other {
                bad.push(format!("{}:{n}: {l}", f.display()));
            }
        }
    }
    assert!(files.len() >= 11, "{} command files", files.len());
    assert!(
        bad.is_empty(),
        "command files using each other:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_host_end_does_not_use_the_kernel_end() {
    let f = src().join("link").join("host_end.rs");
    let bad: Vec<String> = code(&f)
        .into_iter()
        .filter(|(_, l)| l.contains("kernel_end") || l.contains("stepper::"))
        .map(|(n, l)| format!("{n}: {l}"))
        .collect();
    assert!(
        bad.is_empty(),
        "host_end.rs uses the kernel end:\n{}",
        bad.join("\n")
    );
}

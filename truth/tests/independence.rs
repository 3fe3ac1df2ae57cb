//! The truth simulator must not share the twin's dynamics: no dependency on the kernel crate in
//! the manifest and no use of its modules (twin, solver, bit, contact, …) in any source file.

use std::path::Path;

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn no_kernel_dependency_or_import() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    for line in manifest.lines().map(str::trim) {
        assert!(
            !(line.starts_with("drilltwin-kernel") || line.starts_with("drilltwin-host")),
            "truth/Cargo.toml depends on the twin: {line}"
        );
    }
    let mut files = Vec::new();
    for d in ["src", "tests", "benches"] {
        if root.join(d).is_dir() {
            sources(&root.join(d), &mut files);
        }
    }
    assert!(files.len() >= 8, "found only {files:?}");
    // Spelled in pieces so that this file does not match itself.
    let forbidden = [
        ["drilltwin", "_kernel"].concat(),
        ["drilltwin", "::kernel"].concat(),
        ["drilltwin", "_host"].concat(),
    ];
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in &forbidden {
                assert!(
                    !code.contains(word.as_str()),
                    "{}:{}: uses the twin's code: {line}",
                    f.display(),
                    n + 1
                );
            }
        }
    }
}

//! The kernel's layering, checked: the layer table in the head of `kernel/src/lib.rs` is read,
//! and every `crate::…` and `super::…` path in the code of `kernel/src/**/*.rs` (comments and
//! string literals left out) must point into the same top-level module or into a strictly lower
//! layer. So `solver` importing `twin`, or `model` importing `twin`, fails here, and so does a
//! module that lib.rs declares but the table does not place.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Top-level module → layer, from the rows `//! | <layer> | [`a`], [`b`] | … |` of lib.rs.
fn layer_table(lib_rs: &str) -> BTreeMap<String, u32> {
    let mut layers = BTreeMap::new();
    for line in lib_rs.lines() {
        let Some(row) = line.trim_start().strip_prefix("//! |") else {
            continue;
        };
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let Ok(layer) = cells[0].parse::<u32>() else {
            continue;
        };
        for name in cells[1].split(',') {
            let name = name.trim().trim_start_matches("[`").trim_end_matches("`]");
            assert!(
                layers.insert(name.to_string(), layer).is_none(),
                "lib.rs places `{name}` twice"
            );
        }
    }
    layers
}

/// The modules lib.rs declares (`pub mod x;` / `mod x;`).
fn declared_modules(lib_rs: &str) -> Vec<String> {
    let code = strip(lib_rs);
    code.lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub ").unwrap_or(l);
            l.strip_prefix("mod ")?
                .strip_suffix(';')
                .map(|m| m.trim().to_string())
        })
        .collect()
}

/// Names lib.rs re-exports from its own modules (`pub use twin::{Probe, Twin};` → Twin ↦ twin).
fn reexports(lib_rs: &str, modules: &[String]) -> BTreeMap<String, String> {
    let code = strip(lib_rs);
    let mut map = BTreeMap::new();
    for stmt in code.split(';') {
        let Some(path) = stmt.trim().strip_prefix("pub use ") else {
            continue;
        };
        let path = path.trim().trim_start_matches("crate::");
        let Some((module, rest)) = path.split_once("::") else {
            continue;
        };
        if !modules.iter().any(|m| m == module) {
            continue;
        }
        let rest = rest.trim().trim_start_matches('{').trim_end_matches('}');
        for name in rest.split(',') {
            let name = name.split(" as ").last().unwrap_or(name).trim();
            if !name.is_empty() {
                map.insert(name.to_string(), module.to_string());
            }
        }
    }
    map
}

/// The code with comments and the contents of string literals replaced by spaces (line
/// structure kept).
fn strip(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
            i += 2;
            while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                if b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            out.push('"');
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if b.get(i) == Some(&b'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            out.push('"');
            i += 1;
        } else {
            let c = src[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The identifier at the start of `s` (after whitespace).
fn ident(s: &str) -> &str {
    let s = s.trim_start();
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

/// The first path segment of each item of a `{a::X, b::{Y, Z}, c}` group starting at `s[0] == '{'`.
fn group_heads(s: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut start = 1;
    for (k, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' | ',' if depth == 1 => {
                let h = ident(&s[start..k]);
                if !h.is_empty() {
                    heads.push(h.to_string());
                }
                start = k + 1;
                if c == '}' {
                    break;
                }
            }
            '}' => depth -= 1,
            _ => {}
        }
    }
    heads
}

/// One path found in the code.
#[derive(Debug)]
struct Edge {
    /// Line number (1-based).
    line: usize,
    /// Resolved absolute path head: `[]` for the crate root, then the segments.
    target: Vec<String>,
}

/// Every `crate::` and `super::` path of a file whose module path is `module` (`["twin",
/// "solve", "direct"]`), resolved to absolute module paths. Inline `mod x { … }` blocks (the
/// tests) extend the module path for the `super::` inside them.
fn edges(code: &str, module: &[String]) -> Vec<Edge> {
    let mut out = Vec::new();
    // Stack of (inline module name, brace depth at which it opened).
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut line = 1usize;
    let chars: Vec<(usize, char)> = code.char_indices().collect();
    let mut k = 0;
    while k < chars.len() {
        let (i, c) = chars[k];
        let prev_ident = k > 0 && (is_ident(chars[k - 1].1) || chars[k - 1].1 == ':');
        match c {
            '\n' => line += 1,
            '{' => depth += 1,
            '}' => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            _ if !prev_ident && code[i..].starts_with("mod ") => {
                let name = ident(&code[i + 4..]);
                let after = code[i + 4..].trim_start()[name.len()..].trim_start();
                if after.starts_with('{') {
                    inline.push((name.to_string(), depth));
                }
            }
            _ if !prev_ident
                && (code[i..].starts_with("crate::") || code[i..].starts_with("super::")) =>
            {
                let mut here: Vec<String> = module.to_vec();
                here.extend(inline.iter().map(|(n, _)| n.clone()));
                let mut rest = &code[i..];
                let mut base: Vec<String>;
                if let Some(r) = rest.strip_prefix("crate::") {
                    base = Vec::new();
                    rest = r;
                } else {
                    base = here;
                    while let Some(r) = rest.strip_prefix("super::") {
                        base.pop();
                        rest = r;
                    }
                }
                let heads = if rest.trim_start().starts_with('{') {
                    group_heads(rest.trim_start())
                } else {
                    vec![ident(rest).to_string()]
                };
                for h in heads {
                    let mut target = base.clone();
                    target.push(h);
                    out.push(Edge { line, target });
                }
                // Skip past the prefix so `super::super::` is not read twice.
                let skip = code[i..].len() - rest.len();
                let stop = i + skip;
                while k < chars.len() && chars[k].0 < stop {
                    if chars[k].1 == '\n' {
                        line += 1;
                    }
                    k += 1;
                }
                continue;
            }
            _ => {}
        }
        k += 1;
    }
    out
}

/// Module path of a source file: `twin/solve/direct.rs` → `[twin, solve, direct]`,
/// `twin/mod.rs` → `[twin]`, `lib.rs` → `[]`.
fn module_path(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("under src/");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .expect("read src dir")
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The violations of the layering among `files` (relative path, module path, source), and the
/// number of cross-module edges checked.
fn check(lib_rs: &str, files: &[(String, Vec<String>, String)]) -> (Vec<String>, usize) {
    let layers = layer_table(lib_rs);
    let modules = declared_modules(lib_rs);
    let reexported = reexports(lib_rs, &modules);
    let mut bad = Vec::new();
    for m in &modules {
        if !layers.contains_key(m) {
            bad.push(format!(
                "lib.rs declares `{m}` but its layer table does not place it"
            ));
        }
    }
    for m in layers.keys() {
        if !modules.contains(m) {
            bad.push(format!(
                "lib.rs's layer table places `{m}`, which it does not declare"
            ));
        }
    }
    let mut checked = 0;
    for (name, module, src) in files {
        let Some(from) = module.first() else {
            continue; // lib.rs: declarations and re-exports only
        };
        let Some(&from_layer) = layers.get(from) else {
            continue; // reported above
        };
        for e in edges(&strip(src), module) {
            let Some(head) = e.target.first() else {
                continue;
            };
            let to = if layers.contains_key(head) {
                head.clone()
            } else if let Some(m) = reexported.get(head) {
                m.clone()
            } else if head == "*" || !head.starts_with(|c: char| c.is_lowercase()) {
                // `super::*` or an item of the crate root that is not a re-export of a module
                // (the root defines none): nothing to check.
                continue;
            } else {
                bad.push(format!(
                    "{name}:{}: `{}` is not a module of lib.rs's layer table",
                    e.line,
                    e.target.join("::")
                ));
                continue;
            };
            if &to == from {
                continue;
            }
            checked += 1;
            let to_layer = layers[&to];
            if to_layer >= from_layer {
                bad.push(format!(
                    "{name}:{}: `{from}` (layer {from_layer}) uses `{}` (layer {to_layer}): \
                     a module may only use strictly lower layers",
                    e.line,
                    e.target.join("::")
                ));
            }
        }
    }
    (bad, checked)
}

fn kernel_sources() -> (String, Vec<(String, Vec<String>, String)>) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rs_files(&src, &mut files);
    let lib_rs = fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    let files = files
        .iter()
        .map(|f| {
            (
                f.strip_prefix(&src)
                    .expect("under src")
                    .display()
                    .to_string(),
                module_path(&src, f),
                fs::read_to_string(f).expect("read source"),
            )
        })
        .collect();
    (lib_rs, files)
}

#[test]
fn kernel_layers_only_use_lower_layers() {
    let (lib_rs, files) = kernel_sources();
    let layers = layer_table(&lib_rs);
    assert!(
        layers.len() >= 4,
        "no layer table found in lib.rs: {layers:?}"
    );
    let (bad, checked) = check(&lib_rs, &files);
    println!(
        "{} files, {checked} cross-module edges, layers {layers:?}",
        files.len()
    );
    assert!(bad.is_empty(), "layering violations:\n{}", bad.join("\n"));
    // The parser really sees the imports: the twin uses the solver and the model.
    assert!(checked >= 20, "only {checked} edges found");
}

/// The checker itself: an upward edge in any spelling is reported, a downward one is not.
#[test]
fn checker_reports_upward_edges() {
    let lib_rs = "//! | layer | modules |\n//! |---|---|\n//! | 0 | [`solver`] |\n\
                  //! | 1 | [`model`], [`loads`] |\n//! | 2 | [`twin`] |\n\
                  pub mod loads;\npub mod model;\npub mod solver;\npub mod twin;\n\
                  pub use twin::{Probe, Twin};\n";
    let file = |path: &str, module: &[&str], src: &str| {
        (
            path.to_string(),
            module.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            src.to_string(),
        )
    };
    let ok = [
        file(
            "twin/mod.rs",
            &["twin"],
            "use crate::solver::V4;\nuse crate::{model::Model, loads::bit};",
        ),
        file(
            "twin/solve/direct.rs",
            &["twin", "solve", "direct"],
            "use super::super::Twin;\nuse crate::solver::M4;",
        ),
        file(
            "model/mod.rs",
            &["model"],
            "use crate::solver::Chain; // crate::twin in a comment\nconst S: &str = \"crate::twin\";",
        ),
        file(
            "solver/mod.rs",
            &["solver"],
            "mod tests { use super::*; use super::Chain; }",
        ),
    ];
    let (bad, checked) = check(lib_rs, &ok);
    assert!(bad.is_empty(), "{bad:?}");
    assert_eq!(checked, 5);
    let upward = [
        ("solver/mod.rs", &["solver"][..], "use crate::twin::Twin;"),
        (
            "solver/mod.rs",
            &["solver"][..],
            "use crate::{model::Model};",
        ),
        (
            "solver/direct.rs",
            &["solver", "direct"][..],
            "fn f() { let _ = crate::Twin::<4>::size_bytes(); }",
        ),
        (
            "model/mesh.rs",
            &["model", "mesh"][..],
            "use super::super::twin::Probe;",
        ),
        ("model/mod.rs", &["model"][..], "use crate::loads::bit;"),
        (
            "loads/bit.rs",
            &["loads", "bit"][..],
            "mod tests {\n use super::super::super::model::Model;\n}",
        ),
    ];
    for (path, module, src) in upward {
        let (bad, _) = check(lib_rs, &[file(path, module, src)]);
        assert_eq!(bad.len(), 1, "{path}: {src}: {bad:?}");
    }
    // A declared module the table does not place.
    let (bad, _) = check(&format!("{lib_rs}pub mod extra;\n"), &[]);
    assert_eq!(bad.len(), 1, "{bad:?}");
}

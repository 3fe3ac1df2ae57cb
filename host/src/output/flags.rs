//! The estimate's flags as words (issue 16 item 4): the `flags` text column of every estimate
//! CSV (`host --out`, `run`'s `estimates.csv`, `export --csv`, `timeseries.csv`), decoded from
//! the one name table of each bit field — [`Health::NAMES`] and [`EstimatorFlags::NAMES`] /
//! [`EstimatorFlags::REACH_NAMES`] in `drilltwin_shared::wire` — and the docs table
//! (docs/flags.md), generated from the same names and the bits' doc comments and checked by the
//! tests below, so a bit without a name or a stale docs table fails the build's tests.

use drilltwin_shared::Health;
use drilltwin_shared::wire::EstimatorFlags;

/// Separator of the names in the `flags` column (not a CSV delimiter: no quoting needed).
pub const SEPARATOR: char = '|';

/// The `flags` cell of an estimate: the names of its set `Health` bits, then its estimator
/// flags' (`estimator-enabled` left out: it says only that the estimator is configured, which
/// every row of a session shares) and the out-of-reach reason, joined by [`SEPARATOR`]; empty
/// when none is set.
pub fn text(health: u32, estimator: u8) -> String {
    let est = EstimatorFlags::names(estimator).filter(|n| *n != "estimator-enabled");
    let mut s = String::new();
    for name in Health(health).names().chain(est) {
        if !s.is_empty() {
            s.push(SEPARATOR);
        }
        s.push_str(name);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const STEP_RS: &str = include_str!("../../../shared/src/wire/step.rs");
    const DOCS: &str = include_str!("../../../docs/flags.md");

    /// `pub const NAME: TYPE = 1 << K;` declarations inside `impl TYPE_NAME { … }` of step.rs,
    /// with their doc comments joined into one line: (name, bit number, doc).
    fn declared(impl_of: &str, ty: &str) -> Vec<(String, u32, String)> {
        let start = STEP_RS
            .find(&format!("impl {impl_of} {{"))
            .unwrap_or_else(|| panic!("impl {impl_of} not found"));
        let body = &STEP_RS[start..];
        let body = &body[..body.find("\n}\n").unwrap()];
        let mut out = Vec::new();
        let mut doc: Vec<String> = Vec::new();
        for line in body.lines().map(str::trim) {
            if let Some(d) = line.strip_prefix("///") {
                doc.push(d.trim().to_string());
                continue;
            }
            let prefix = "pub const ";
            if let Some(rest) = line.strip_prefix(prefix)
                && let Some((name, value)) = rest.split_once(&format!(": {ty} = 1 << "))
            {
                let bit: u32 = value.trim_end_matches(';').parse().unwrap();
                out.push((name.to_string(), bit, doc.join(" ")));
            }
            doc.clear();
        }
        out
    }

    #[test]
    fn every_health_bit_declared_has_a_name_and_no_name_is_twice() {
        let decl = declared("Health", "u32");
        assert!(decl.len() >= 20, "{decl:?}");
        for (name, bit, _) in &decl {
            let n = Health::name(1 << bit);
            assert_ne!(
                n, "unnamed",
                "Health::{name} (bit {bit}) has no entry in Health::NAMES"
            );
            assert_eq!(n, name.to_lowercase().replace('_', "-"), "Health::{name}");
        }
        assert_eq!(
            decl.len(),
            Health::NAMES.len(),
            "Health::NAMES has a bit not declared"
        );
        for (i, (b, _)) in Health::NAMES.iter().enumerate() {
            assert!(b.is_power_of_two());
            assert!(Health::NAMES[i + 1..].iter().all(|(c, _)| c != b));
        }
    }

    #[test]
    fn every_estimator_flag_declared_has_a_name() {
        let decl = declared("EstimatorFlags", "u8");
        assert_eq!(decl.len(), EstimatorFlags::NAMES.len());
        for (name, bit, _) in &decl {
            assert!(
                EstimatorFlags::NAMES.iter().any(|(b, _)| *b == 1 << bit),
                "EstimatorFlags::{name} has no name"
            );
        }
    }

    #[test]
    fn text_names_the_set_bits_in_bit_order() {
        assert_eq!(text(0, EstimatorFlags::ENABLED), "");
        assert_eq!(
            text(Health::NOT_CONVERGED | Health::CONTACT, 0),
            "not-converged|contact"
        );
        let reach = EstimatorFlags::ENABLED
            | EstimatorFlags::OUT_OF_REACH
            | (EstimatorFlags::REACH_TORQUE_ABOVE_MODEL << EstimatorFlags::REACH_REASON_SHIFT);
        assert_eq!(
            text(Health::ESTIMATOR_OPEN_LOOP, reach),
            "estimator-open-loop|out-of-reach|torque-above-model"
        );
    }

    /// docs/flags.md's tables, as generated from the names and the doc comments.
    fn docs_tables() -> String {
        let mut s = String::from("| bit | value | name | meaning |\n|---:|---:|---|---|\n");
        for (name, bit, doc) in declared("Health", "u32") {
            s.push_str(&format!(
                "| {bit} | {} | `{}` | {} (`Health::{name}`) |\n",
                1u64 << bit,
                Health::name(1 << bit),
                doc.replace('|', "\\|")
            ));
        }
        s.push_str("\n| bit | value | name | meaning |\n|---:|---:|---|---|\n");
        for (name, bit, doc) in declared("EstimatorFlags", "u8") {
            let n = EstimatorFlags::NAMES
                .iter()
                .find(|(b, _)| *b == 1 << bit)
                .map_or("?", |(_, n)| n);
            s.push_str(&format!(
                "| {bit} | {} | `{n}` | {} (`EstimatorFlags::{name}`) |\n",
                1u64 << bit,
                doc.replace('|', "\\|")
            ));
        }
        s.push_str("\n| reason code (bits 6–7) | name |\n|---:|---|\n");
        for (code, n) in EstimatorFlags::REACH_NAMES.iter().enumerate() {
            s.push_str(&format!("| {code} | `{n}` |\n"));
        }
        s
    }

    /// The tables in docs/flags.md are the generated ones (`DRILLTWIN_WRITE_DOCS=1` rewrites
    /// them between the markers).
    #[test]
    fn docs_flags_md_is_the_generated_table() {
        let begin = "<!-- generated: host/src/output/flags.rs -->\n";
        let end = "<!-- end generated -->";
        let want = docs_tables();
        let (head, rest) = DOCS.split_once(begin).expect("docs/flags.md: begin marker");
        let (have, tail) = rest.split_once(end).expect("docs/flags.md: end marker");
        if have != want {
            if std::env::var_os("DRILLTWIN_WRITE_DOCS").is_some() {
                let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/flags.md");
                std::fs::write(path, format!("{head}{begin}{want}{end}{tail}")).unwrap();
                return;
            }
            panic!(
                "docs/flags.md is stale: run `DRILLTWIN_WRITE_DOCS=1 cargo test -p drilltwin-host flags` \
                 and commit it"
            );
        }
    }
}

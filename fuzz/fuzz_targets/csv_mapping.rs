//! The column-mapping file (`--mapping`): arbitrary bytes as its TOML text, and, when it parses,
//! a CSV file whose header is the mapping's own column names (plus a time column) read through
//! it. Asserted: no panic; every column the mapping names resolves by [`CsvMapping::get`], also
//! with other letter case and surrounding spaces; a reader built on it either refuses the header
//! with an error or reads its rows with the accounting adding up and every valid channel value
//! finite.
#![no_main]

use drilltwin_host::ingest::Channel;
use drilltwin_host::ingest::csv::{CsvMapping, CsvOptions, CsvSurfaceReader};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(mapping) = CsvMapping::from_toml_str(text) else {
        return;
    };
    let Ok(table) = text.parse::<toml::Table>() else {
        panic!("a mapping that parsed is TOML");
    };
    let names: Vec<String> = table
        .get("columns")
        .and_then(|c| c.as_table())
        .map(|c| c.keys().cloned().collect())
        .unwrap_or_default();
    let mut header = vec!["t_s".to_string()];
    for n in &names {
        assert!(mapping.get(n).is_some(), "{n:?}");
        assert!(
            mapping
                .get(&format!(" {} ", n.to_ascii_uppercase()))
                .is_some(),
            "{n:?}"
        );
        if n.contains(['"', ',', '\n', '\r']) || n.trim().is_empty() {
            continue;
        }
        header.push(n.trim().to_string());
    }
    let row: Vec<&str> = std::iter::once("0.5")
        .chain(header[1..].iter().map(|_| "1"))
        .collect();
    let csv = format!(
        "{}\n{}\n{}\n",
        header.join(","),
        row.join(","),
        row.join(",")
    );
    let opts = CsvOptions {
        mapping: Some(mapping),
        ..CsvOptions::default()
    };
    let Ok(mut rdr) = CsvSurfaceReader::new(csv.as_bytes(), opts) else {
        return;
    };
    for s in rdr.by_ref().flatten() {
        for ch in Channel::ALL {
            if let Some(v) = ch.get(&s) {
                assert!(v.is_finite(), "{ch} = {v}");
            }
        }
    }
    let st = *rdr.stats();
    assert_eq!(
        st.rows,
        st.rows_ok + st.rows_bad + st.rows_skipped,
        "{st:?}"
    );
});

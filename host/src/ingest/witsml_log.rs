//! WITSML 1.4.1 time-based `log` documents (Energistics WITSML 1.4.1.1 data schema, object
//! `log`: the form a store returns for `GetFromStore` of a log, or a file exported from one)
//! parsed into the columns and rows of the one tabular reader
//! ([`super::csv::CsvSurfaceReader`]). XML is read with `roxmltree`, as the WITSML trajectory
//! reader does (`crate::survey_file`); elements are matched by local name, so the WITSML
//! namespace may be declared or not.
//!
//! # What is read
//!
//! * Exactly one `<log>` (under `<logs>` or as the root).
//! * `<indexType>`: `date time` (index cells are ISO 8601 date-times, converted to seconds since
//!   the first row) or `elapsed time` (numbers in the index curve's unit, `s` when none). A depth
//!   index (`measured depth`, `vertical depth`) is refused: the twin needs a time log.
//! * `<indexCurve>`: the index column's mnemonic (the first column when absent).
//! * `<nullValue>` of the log: added to the null values (a number) or null tokens (text), so
//!   such cells count as null per column as the CSV reader counts them. Empty cells (`,,`) are
//!   null too. (A `<logCurveInfo>`'s own `nullValue` is not read: the log's applies to every
//!   column.)
//! * `<logData>`: `<mnemonicList>` and `<unitList>` (comma-separated) name the columns and their
//!   units — the `logCurveInfo` `mnemonic` / `unit` pairs when a list is absent — and each
//!   `<data>` is one comma-separated row. Several `<logData>` must share the mnemonic list;
//!   their rows are read in order.
//!
//! Mnemonic and unit go through the CSV column rule as the header `MNEM [unit]` (alias table
//! [`super::Channel::from_name`], units [`super::units`]); a `--mapping` file matches the
//! mnemonic. WITSML's dimensionless units (`unitless`, `Euc`, `none`) count as no unit. A row's
//! diagnostics name the line of its `<data>` element, the column and the value.
//!
//! # Memory bound
//!
//! The document is read whole (XML has no line-by-line form): at most [`MAX_DOCUMENT_BYTES`];
//! a larger file is refused with what to do.

use std::io::Read;

use super::InputFormat;
use super::csv::{CsvError, CsvOptions, CsvSurfaceReader, Records, TableHead, TimeFormat};
use super::units::{Quantity, parse_unit_for};

/// Largest WITSML document read, bytes (64 MiB: a day of a 1 s time log with 20 curves is
/// ≈ 20 MB of XML).
pub const MAX_DOCUMENT_BYTES: usize = 64 * 1024 * 1024;

fn err(line: u64, message: impl Into<String>) -> CsvError {
    CsvError::format(InputFormat::Witsml, line, message)
}

/// A WITSML log document as a reader of surface samples (the module docs say what is read).
pub fn reader<R: Read>(inner: R, opts: CsvOptions) -> Result<CsvSurfaceReader<R>, CsvError> {
    let mut bytes = Vec::new();
    inner
        .take(MAX_DOCUMENT_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(0, e.to_string()))?;
    if bytes.len() > MAX_DOCUMENT_BYTES {
        return Err(err(
            0,
            format!(
                "document larger than {} MiB; split the log by time (a store's GetFromStore with startDateTimeIndex / endDateTimeIndex)",
                MAX_DOCUMENT_BYTES >> 20
            ),
        ));
    }
    let text = String::from_utf8(bytes).map_err(|_| err(0, "not UTF-8 text"))?;
    let (head, rows, opts) = parse(&text, opts)?;
    CsvSurfaceReader::assemble(Records::Parsed(rows.into_iter()), head, None, opts)
}

/// Is `n` an element named `name` (local name, any namespace)?
fn is(n: &roxmltree::Node<'_, '_>, name: &str) -> bool {
    n.is_element() && n.tag_name().name() == name
}

/// The first child element of `parent` named `name`.
fn child<'a, 'i>(parent: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    parent.children().find(|n| is(n, name))
}

/// The log's columns and rows.
fn parse(
    text: &str,
    mut opts: CsvOptions,
) -> Result<(TableHead, Vec<::csv::StringRecord>, CsvOptions), CsvError> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| err(u64::from(e.pos().row), format!("XML: {e}")))?;
    let line_of = |n: roxmltree::Node<'_, '_>| u64::from(doc.text_pos_at(n.range().start).row);
    let logs: Vec<_> = doc.descendants().filter(|n| is(n, "log")).collect();
    let log = match logs.as_slice() {
        [one] => *one,
        [] => {
            return Err(err(
                line_of(doc.root_element()),
                format!(
                    "no <log> element (root `{}`; expected a WITSML 1.4.1 `logs` document)",
                    doc.root_element().tag_name().name()
                ),
            ));
        }
        [_, second, ..] => {
            return Err(err(
                line_of(*second),
                format!("{} <log> elements; one log per file", logs.len()),
            ));
        }
    };
    let text_of = |n: roxmltree::Node<'_, '_>| n.text().unwrap_or("").trim().to_string();
    let name = child(log, "name").map(text_of).unwrap_or_default();
    let index_type = child(log, "indexType").map(text_of);
    let index_curve = child(log, "indexCurve").map(text_of);
    if let Some(n) = child(log, "nullValue")
        .map(text_of)
        .filter(|n| !n.is_empty())
    {
        match n.parse::<f64>() {
            Ok(v) if v.is_finite() => opts.null_values.push(v),
            _ => opts.null_tokens.push(n),
        }
    }
    // logCurveInfo: mnemonic → unit (for a logData without a unitList, or without lists).
    let infos: Vec<(String, String)> = log
        .children()
        .filter(|n| is(n, "logCurveInfo"))
        .map(|c| {
            (
                child(c, "mnemonic").map(text_of).unwrap_or_default(),
                child(c, "unit").map(text_of).unwrap_or_default(),
            )
        })
        .collect();
    let datas: Vec<_> = log.children().filter(|n| is(n, "logData")).collect();
    let Some(&first_data) = datas.first() else {
        return Err(err(line_of(log), "the log has no <logData>"));
    };
    let list = |n: roxmltree::Node<'_, '_>, name: &str| {
        child(n, name).map(|l| {
            text_of(l)
                .split(',')
                .map(|s| s.trim().to_string())
                .collect::<Vec<_>>()
        })
    };
    let mnemonics = list(first_data, "mnemonicList")
        .unwrap_or_else(|| infos.iter().map(|i| i.0.clone()).collect());
    if mnemonics.is_empty() || mnemonics.iter().all(String::is_empty) {
        return Err(err(
            line_of(first_data),
            "no columns: neither a <mnemonicList> nor <logCurveInfo> mnemonics",
        ));
    }
    let units = match list(first_data, "unitList") {
        Some(u) if u.len() == mnemonics.len() => u,
        Some(u) => {
            return Err(err(
                line_of(first_data),
                format!(
                    "<unitList> has {} units for {} mnemonics",
                    u.len(),
                    mnemonics.len()
                ),
            ));
        }
        None => mnemonics
            .iter()
            .map(|m| {
                infos
                    .iter()
                    .find(|i| i.0.eq_ignore_ascii_case(m))
                    .map(|i| i.1.clone())
                    .unwrap_or_default()
            })
            .collect(),
    };
    for d in &datas[1..] {
        if let Some(m) = list(*d, "mnemonicList")
            && m != mnemonics
        {
            return Err(err(
                line_of(*d),
                "a second <logData> with another <mnemonicList>",
            ));
        }
    }
    let index = match &index_curve {
        Some(ic) if !ic.is_empty() => mnemonics
            .iter()
            .position(|m| m.eq_ignore_ascii_case(ic))
            .ok_or_else(|| {
                err(
                    line_of(log),
                    format!(
                        "indexCurve `{}` is not in the mnemonic list `{}`",
                        super::clip(ic, 48),
                        super::clip(&mnemonics.join(","), 128)
                    ),
                )
            })?,
        _ => 0,
    };
    let dimensionless = |u: &str| {
        u.is_empty()
            || ["unitless", "euc", "none", "n/a"].contains(&u.to_ascii_lowercase().as_str())
    };
    let fmt = match index_type
        .as_deref()
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("date time") => TimeFormat::Iso8601,
        Some("elapsed time") | None => {
            let u = &units[index];
            if dimensionless(u) {
                if index_type.is_some() {
                    TimeFormat::Number {
                        seconds_per_unit: 1.0,
                    }
                } else {
                    TimeFormat::Auto
                }
            } else {
                let unit = parse_unit_for(u, Quantity::Time).map_err(|e| {
                    err(
                        line_of(first_data),
                        format!("index curve `{}`: {e}", mnemonics[index]),
                    )
                })?;
                TimeFormat::Number {
                    seconds_per_unit: unit.factor,
                }
            }
        }
        Some(other) => {
            return Err(err(
                child(log, "indexType").map_or(0, line_of),
                format!(
                    "indexType `{}`: a depth- or otherwise-indexed log; the twin needs a time log (`date time` or `elapsed time`)",
                    super::clip(other, 48)
                ),
            ));
        }
    };
    let headers: Vec<String> = mnemonics
        .iter()
        .zip(&units)
        .map(|(m, u)| {
            if dimensionless(u) {
                m.clone()
            } else {
                format!("{m} [{u}]")
            }
        })
        .collect();
    let mut rows = Vec::new();
    for d in &datas {
        for row in d.children().filter(|n| is(n, "data")) {
            let mut rec = ::csv::StringRecord::new();
            for cell in row.text().unwrap_or("").split(',') {
                rec.push_field(cell.trim());
            }
            let mut pos = ::csv::Position::new();
            pos.set_line(line_of(row));
            rec.set_position(Some(pos));
            rows.push(rec);
        }
    }
    let note = format!(
        "WITSML 1.4.1 log{}, index `{}` ({}){}; {} columns, {} <data> rows",
        if name.is_empty() {
            String::new()
        } else {
            format!(" `{}`", super::clip(&name, 64))
        },
        super::clip(&mnemonics[index], 48),
        index_type.as_deref().unwrap_or("indexType not stated"),
        child(log, "nullValue")
            .map(text_of)
            .filter(|n| !n.is_empty())
            .map(|n| format!(", nullValue {}", super::clip(&n, 24)))
            .unwrap_or_default(),
        mnemonics.len(),
        rows.len()
    );
    Ok((
        TableHead {
            format: InputFormat::Witsml,
            note,
            raw_headers: mnemonics,
            headers,
            index: Some((index, fmt)),
            delimiter: b',',
            decimal_comma: false,
            units_row: false,
        },
        rows,
        opts,
    ))
}

#[cfg(test)]
mod tests;

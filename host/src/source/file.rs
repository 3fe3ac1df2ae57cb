//! A rig data file as a source ([`csv_source`]): CSV, LAS 2.0 or a WITSML 1.4.1 log (by
//! `--format`, else by extension or content: [`crate::ingest::open_rig_file`]), the rows of
//! [`crate::ingest::csv`]'s reader,
//! paced per `--pace` ([`super::pace`]); rows the reader skipped count as parse rejections.
//! How the file is read ([`FileOptions`]: mapping file, delimiter, time going back) is printed
//! at start as one table: each column → channel, unit and factor to SI, the time column and
//! its format, the ignored columns ([`describe`]); the null and bad cells of each column are
//! reported with the session summary ([`super::CountedSource::input_report`]).
//!
//! A file is refused before anything is streamed when it cannot give the twin what it needs:
//! no surface-speed column (the twin's top would stand still), or no usable row (a header
//! only, or every row skipped). The first [`WARN_FIRST_PROBLEMS`] input problems (line,
//! column, value) are printed as warnings as they are met; every problem is logged at debug
//! level (`-vv`, `RUST_LOG=debug`), and skipped rows are counted in the accounting
//! (`unparseable`).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use super::{CountedSource, Pace, PacedSource};
use crate::ingest::csv::{
    ColumnCounts, CsvMapping, CsvOptions, CsvSurfaceReader, TimeBack, TimeFormat,
};
use crate::ingest::{Channel, InputFormat, open_rig_file};

/// How a file source reads its file (`--format`, `--mapping`, `--delimiter`, `--time-back`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileOptions {
    /// The file format; `None`: by extension or content ([`InputFormat::detect`]).
    pub format: Option<InputFormat>,
    /// A column-mapping TOML file ([`CsvMapping`]) for the columns the header rule cannot read.
    pub mapping: Option<PathBuf>,
    /// The field delimiter; `None` sniffs it from the header line.
    pub delimiter: Option<u8>,
    /// Rows whose time goes back: skipped (default) or a new segment.
    pub time_back: TimeBack,
}

impl FileOptions {
    fn csv_options(&self) -> anyhow::Result<CsvOptions> {
        let mapping = match &self.mapping {
            Some(p) => Some(
                CsvMapping::from_path(p).with_context(|| format!("--mapping {}", p.display()))?,
            ),
            None => None,
        };
        Ok(CsvOptions {
            mapping,
            delimiter: self.delimiter,
            time_back: self.time_back,
            ..CsvOptions::default()
        })
    }
}

/// Parse `--delimiter`: one character, or `tab` / `\\t`.
pub fn parse_delimiter(s: &str) -> Result<u8, String> {
    match s {
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        _ if s.len() == 1 && s.is_ascii() && s != "\"" && s != "\n" => Ok(s.as_bytes()[0]),
        _ => Err(format!(
            "bad --delimiter {s:?}: use one ASCII character such as `,` or `;`, or `tab`"
        )),
    }
}

fn delimiter_name(d: u8) -> String {
    match d {
        b'\t' => "tab".to_string(),
        d => format!("'{}'", char::from(d)),
    }
}

/// A unit factor with six significant digits, plainly where that reads well.
fn fmt_factor(f: f64) -> String {
    if f == 0.0 || (1e-3..1e6).contains(&f.abs()) {
        let s = format!(
            "{:.*}",
            (5 - f.abs().log10().floor() as i32).max(0) as usize,
            f
        );
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{f:.5e}")
    }
}

/// The first line of a CSV file's start table: delimiter, decimal comma, units row.
fn csv_line<R: Read>(label: &str, r: &CsvSurfaceReader<R>, opts: &FileOptions) -> String {
    format!(
        "input {label}: delimiter {} ({}){}{}",
        delimiter_name(r.delimiter()),
        if opts.delimiter.is_some() {
            "given"
        } else {
            "sniffed from the header"
        },
        if r.delimiter() == b',' {
            ""
        } else {
            ", decimal comma accepted"
        },
        if r.has_units_row() {
            ", units row on line 2"
        } else {
            ""
        }
    )
}

/// The table printed at start: how each column is read.
pub fn describe<R: Read>(label: &str, r: &CsvSurfaceReader<R>, opts: &FileOptions) -> String {
    let mut out = if r.format() == InputFormat::Csv {
        csv_line(label, r, opts)
    } else {
        format!("input {label}: {}", r.format_note())
    };
    if let Some(m) = &opts.mapping {
        out.push_str(&format!(", mapping {}", m.display()));
    }
    let (time_header, fmt) = r.time_column();
    let fmt = match fmt {
        TimeFormat::Iso8601 => "ISO 8601 date-times → s since the first row".to_string(),
        TimeFormat::Number {
            seconds_per_unit: 1.0,
        } => "s".to_string(),
        TimeFormat::Number { seconds_per_unit } => format!("× {seconds_per_unit} → s"),
        TimeFormat::Auto => "s or ISO 8601, decided by the first row".to_string(),
    };
    out.push_str(&format!("\n  time `{time_header}`: {fmt}"));
    let rows: Vec<(String, String, String, String)> = r
        .channels()
        .into_iter()
        .map(|(ch, col, unit)| {
            (
                format!("`{col}`"),
                ch.name().to_string(),
                unit.canonical.to_string(),
                format!(
                    "× {} → {}",
                    fmt_factor(unit.factor),
                    ch.quantity().si_unit()
                ),
            )
        })
        .collect();
    let w0 = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    let w1 = rows.iter().map(|r| r.1.len()).max().unwrap_or(0);
    let w2 = rows.iter().map(|r| r.2.len()).max().unwrap_or(0);
    for (col, ch, unit, factor) in rows {
        let pad = w0 - col.chars().count();
        out.push_str(&format!(
            "\n  {col}{:pad$} → {ch:w1$}  [{unit:w2$}] {factor}",
            ""
        ));
    }
    let ignored = r.ignored_columns();
    if !ignored.is_empty() {
        out.push_str(&format!("\n  ignored: `{}`", ignored.join("`, `")));
    }
    out.push_str(match opts.time_back {
        TimeBack::Skip => "\n  rows going back in time: dropped (--time-back segment keeps them)",
        TimeBack::Segment => "\n  rows going back in time: start a new segment",
    });
    out
}

/// The per-column null/bad line of the summary, empty if every cell was good.
pub fn cell_report(
    label: &str,
    counts: &[ColumnCounts],
    time_back_rows: u64,
    tb: TimeBack,
) -> Vec<String> {
    let mut lines = Vec::new();
    let bad: Vec<String> = counts
        .iter()
        .filter(|c| c.null + c.bad > 0)
        .map(|c| format!("`{}` {} null, {} bad", c.header, c.null, c.bad))
        .collect();
    if !bad.is_empty() {
        lines.push(format!(
            "input {label}: cells without a value (channel held): {}",
            bad.join("; ")
        ));
    }
    if time_back_rows > 0 {
        lines.push(match tb {
            TimeBack::Skip => format!(
                "input {label}: {time_back_rows} rows went back in time and were dropped (--time-back segment keeps them)"
            ),
            TimeBack::Segment => format!(
                "input {label}: time went back at {time_back_rows} row{}; {} a new segment",
                if time_back_rows == 1 { "" } else { "s" },
                if time_back_rows == 1 { "it started" } else { "each started" }
            ),
        });
    }
    lines
}

/// How many input problems (line, column, value) a CSV source prints as warnings.
pub const WARN_FIRST_PROBLEMS: u64 = 10;

/// The time formats and channel names a CSV header may use, for the messages that refuse a file.
const HEADER_HINT: &str = "a time column (`t_s` in seconds, or `time`/`timestamp` with ISO 8601 \
date-times such as `2024-03-01T12:00:00Z`) and a surface-speed column with its unit, e.g. \
`rpm (rpm)` or `surface_speed_rad_s` (names: surface_speed, rpm, rotary_speed, surface_rpm, \
top_drive_speed, td_speed, rpma)";

/// What the summary reports of the reader ([`cell_report`]), updated as rows are read.
#[derive(Debug, Default)]
struct Tally {
    skipped: u64,
    counts: Vec<ColumnCounts>,
    time_back_rows: u64,
}

struct It<R: Read> {
    r: CsvSurfaceReader<R>,
    tally: Arc<Mutex<Tally>>,
    label: String,
    /// Problems seen (the reader's count at the last look).
    seen: u64,
}

impl<R: Read> It<R> {
    /// Print the problems met since the last look, up to [`WARN_FIRST_PROBLEMS`] in all.
    fn warn_new_problems(&mut self) {
        let total = self.r.problems_reported();
        let new = total - self.seen;
        if new == 0 {
            return;
        }
        // The newest `m` kept diagnostics are problems `total - m .. total`.
        let kept: Vec<_> = self.r.diagnostics().collect();
        let m = kept.len().min(usize::try_from(new).unwrap_or(usize::MAX));
        for (k, d) in kept[kept.len() - m..].iter().enumerate() {
            let n = total - m as u64 + k as u64;
            if n < WARN_FIRST_PROBLEMS {
                eprintln!("warning: {}: {d}", self.label);
            }
            if n + 1 == WARN_FIRST_PROBLEMS {
                eprintln!(
                    "warning: {}: any further input problems are counted, not printed (-vv or RUST_LOG=debug prints them)",
                    self.label
                );
            }
        }
        self.seen = total;
    }
}

impl<R: Read> Iterator for It<R> {
    type Item = SurfaceSample;
    fn next(&mut self) -> Option<SurfaceSample> {
        let item = self.r.next();
        if let Ok(mut g) = self.tally.lock() {
            g.skipped = self.r.stats().rows_skipped;
            g.time_back_rows = self.r.time_back_rows();
            let (st, counts) = (self.r.stats(), &g.counts);
            // The per-column counts only change with a null or bad cell.
            if st.cells_null + st.cells_bad != counts.iter().map(|c| c.null + c.bad).sum::<u64>() {
                g.counts = self.r.column_counts();
            }
        }
        self.warn_new_problems();
        match item {
            Some(Ok(s)) => Some(s),
            Some(Err(e)) => {
                log::warn!("input ends: {e}");
                None
            }
            None => None,
        }
    }
}

/// A CSV file source. Refuses (with what to do) a file without a surface-speed column or
/// without a usable row; reads the first row ahead to know.
pub fn csv_source(
    path: &Path,
    pace: Pace,
    opts: &FileOptions,
) -> anyhow::Result<Box<dyn CountedSource>> {
    let reader = open_rig_file(path, opts.format, opts.csv_options()?)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let label = path.display().to_string();
    eprintln!("{}", describe(&label, &reader, opts));
    let channels = reader.channels();
    if !channels.iter().any(|c| c.0 == Channel::SurfaceSpeed) {
        let read: Vec<String> = channels
            .iter()
            .map(|(ch, col, _)| format!("`{col}` → {ch}"))
            .collect();
        let ignored = reader.ignored_columns();
        anyhow::bail!(
            "{label}: no surface-speed column, so the twin's top would not turn; the file needs {HEADER_HINT}.\n  columns read: {}{}",
            if read.is_empty() {
                "none besides time".to_string()
            } else {
                read.join(", ")
            },
            if ignored.is_empty() {
                String::new()
            } else {
                format!("; ignored: `{}`", ignored.join("`, `"))
            }
        );
    }
    let tally = Arc::new(Mutex::new(Tally::default()));
    let (sk, rep) = (tally.clone(), tally.clone());
    let mut it = It {
        r: reader,
        tally,
        label: label.clone(),
        seen: 0,
    };
    let Some(first) = it.next() else {
        let st = *it.r.stats();
        if st.rows == 0 {
            anyhow::bail!(
                "{label}: no data rows under the header, nothing to stream; the file needs rows of {HEADER_HINT}"
            );
        }
        anyhow::bail!(
            "{label}: none of its {} data rows is usable ({} skipped; the first problems are printed above); the file needs {HEADER_HINT}",
            st.rows,
            st.rows_skipped
        );
    };
    let tb = opts.time_back;
    // Known from the first row on: the date-time it was stamped with (ISO time column).
    let origin = it.r.time_origin();
    Ok(Box::new(
        PacedSource::new(
            std::iter::once(first).chain(it),
            pace,
            Box::new(move || sk.lock().map(|g| g.skipped).unwrap_or(0)),
        )
        .with_report(Box::new(move || {
            rep.lock()
                .map(|g| cell_report(&label, &g.counts, g.time_back_rows, tb))
                .unwrap_or_default()
        }))
        .with_time_origin(origin),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_print_with_six_significant_digits() {
        assert_eq!(fmt_factor(std::f64::consts::PI / 30.0), "0.10472");
        assert_eq!(fmt_factor(1000.0), "1000");
        assert_eq!(fmt_factor(9806.65), "9806.65");
        assert_eq!(fmt_factor(1.0), "1");
        assert_eq!(fmt_factor(1.0 / 60_000.0), "1.66667e-5");
        assert_eq!(fmt_factor(4448.2216152605), "4448.22");
    }

    #[test]
    fn delimiters_parse() {
        assert_eq!(parse_delimiter(";"), Ok(b';'));
        assert_eq!(parse_delimiter("tab"), Ok(b'\t'));
        assert_eq!(parse_delimiter("\\t"), Ok(b'\t'));
        assert!(parse_delimiter(";;").is_err());
        assert!(parse_delimiter("\"").is_err());
    }
}

//! A CSV file as a source ([`csv_source`]): the rows of [`crate::ingest::csv`]'s reader,
//! paced per `--pace` ([`super::pace`]); rows the reader skipped count as parse rejections.
//!
//! A file is refused before anything is streamed when it cannot give the twin what it needs:
//! no surface-speed column (the twin's top would stand still), or no usable row (a header
//! only, or every row skipped). The first [`WARN_FIRST_PROBLEMS`] input problems (line,
//! column, value) are printed as warnings as they are met; every problem is logged at debug
//! level (`-vv`, `RUST_LOG=debug`), and skipped rows are counted in the accounting
//! (`unparseable`).

use std::io::Read;
use std::path::Path;
use std::sync::{Arc, Mutex};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use super::{CountedSource, Pace, PacedSource};
use crate::ingest::Channel;
use crate::ingest::csv::{CsvOptions, CsvSurfaceReader};

/// How many input problems (line, column, value) a CSV source prints as warnings.
pub const WARN_FIRST_PROBLEMS: u64 = 10;

/// The time formats and channel names a CSV header may use, for the messages that refuse a file.
const HEADER_HINT: &str = "a time column (`t_s` in seconds, or `time`/`timestamp` with ISO 8601 \
date-times such as `2024-03-01T12:00:00Z`) and a surface-speed column with its unit, e.g. \
`rpm (rpm)` or `surface_speed_rad_s` (names: surface_speed, rpm, rotary_speed, surface_rpm, \
top_drive_speed, td_speed, rpma)";

struct It<R: Read> {
    r: CsvSurfaceReader<R>,
    skipped: Arc<Mutex<u64>>,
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
        if let Ok(mut g) = self.skipped.lock() {
            *g = self.r.stats().rows_skipped;
        }
        self.warn_new_problems();
        match item {
            Some(Ok(s)) => Some(s),
            Some(Err(e)) => {
                log::warn!("CSV input ends: {e}");
                None
            }
            None => None,
        }
    }
}

/// A CSV file source. Refuses (with what to do) a file without a surface-speed column or
/// without a usable row; reads the first row ahead to know.
pub fn csv_source(path: &Path, pace: Pace) -> anyhow::Result<Box<dyn CountedSource>> {
    let reader = CsvSurfaceReader::from_path(path, CsvOptions::default())
        .with_context(|| format!("cannot read {}", path.display()))?;
    let label = path.display().to_string();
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
    let skipped = Arc::new(Mutex::new(0u64));
    let sk = skipped.clone();
    let mut it = It {
        r: reader,
        skipped,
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
    Ok(Box::new(PacedSource::new(
        std::iter::once(first).chain(it),
        pace,
        Box::new(move || sk.lock().map(|g| *g).unwrap_or(0)),
    )))
}

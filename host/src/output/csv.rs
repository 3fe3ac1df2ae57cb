//! CSV writers: estimate rows from the one column table ([`Row`], [`EstimateCsv`]: `host
//! --out`, `run`'s `estimates.csv`, `export --csv`; then the flags as words and the input's
//! absolute time, [`ANNOTATION_COLUMNS`]), `simulate`'s `timeseries.csv`
//! ([`write_timeseries`]) and the truth of a synthetic run ([`write_truth`]: `simulate
//! --estimate`, `run`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use time::OffsetDateTime;

use super::Row;
use crate::source::synth::{TRUTH_COLUMNS, Truth};

/// The columns every estimate CSV writes after the one table's ([`Row::COLUMNS`]), derived
/// from the row and the session rather than stored on the `Estimate`; always the last two,
/// whatever the table gains:
/// * `flags` — the names of the set health and estimator bits ([`super::flags::text`],
///   docs/flags.md), empty when none is set;
/// * `input_time_iso` — the rig's absolute time of the input the estimate consumed (RFC 3339,
///   milliseconds, in the input's UTC offset), when the input had date-time stamps (an ISO time
///   column); empty otherwise. Joins the estimates back to the rig's own data. After a clock
///   reset kept as a new segment (`--time-back segment`) the rows carry the continued time axis
///   (the origin plus the shifted input time), not the reset clock's stamp.
pub const ANNOTATION_COLUMNS: [&str; 2] = ["flags", "input_time_iso"];

/// Every column of an estimate CSV, in order: [`Row::COLUMNS`] then [`ANNOTATION_COLUMNS`].
pub fn columns() -> Vec<&'static str> {
    Row::COLUMNS
        .iter()
        .chain(ANNOTATION_COLUMNS.iter())
        .copied()
        .collect()
}

/// `origin + t_s` as RFC 3339 with milliseconds in the origin's UTC offset
/// (`2024-03-01T12:00:00.010+00:00`); `None` for a non-finite or absurd time.
pub fn iso_time(origin: OffsetDateTime, t_s: f64) -> Option<String> {
    let ms = (t_s * 1000.0).round();
    if !ms.is_finite() || ms.abs() > 1e15 {
        return None;
    }
    let at = origin.checked_add(time::Duration::milliseconds(ms as i64))?;
    at.format(ISO_MS).ok()
}

const ISO_MS: &[time::format_description::BorrowedFormatItem<'static>] = time::macros::format_description!(
    "[year]-[month]-[day]T[hour]:[minute]:[second].[subsecond digits:3][offset_hour sign:mandatory]:[offset_minute]"
);

/// Estimate rows as CSV: the header ([`columns`]) at once, then one row per estimate.
pub struct EstimateCsv<W: Write> {
    w: ::csv::Writer<W>,
    origin: Option<OffsetDateTime>,
}

impl<W: Write> EstimateCsv<W> {
    /// Write the header to `w` (also when no row follows).
    pub fn new(w: W) -> Result<Self, ::csv::Error> {
        let mut w = ::csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(w);
        w.write_record(columns())?;
        Ok(Self { w, origin: None })
    }

    /// The input's time origin (the date-time of its first sample), once it is known: the
    /// rows from now on get their `input_time_iso`.
    pub fn set_time_origin(&mut self, origin: Option<OffsetDateTime>) {
        self.origin = origin;
    }

    /// Append one row, each number at its column's precision ([`super::columns::precision`]),
    /// then the [`ANNOTATION_COLUMNS`].
    pub fn write(&mut self, row: &Row) -> Result<(), ::csv::Error> {
        let flags = super::flags::text(row.health_bits, row.estimator_bits);
        let iso = self
            .origin
            .and_then(|o| iso_time(o, row.input_t_s))
            .unwrap_or_default();
        let cells = row.cells();
        self.w.write_record(
            cells
                .iter()
                .map(String::as_str)
                .chain([flags.as_str(), iso.as_str()]),
        )
    }

    /// Flush the buffered rows to the underlying writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Write `DIR/timeseries.csv` (creating `DIR`).
pub fn write_timeseries(dir: &Path, rows: &[Row]) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("timeseries.csv");
    let f =
        std::fs::File::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
    let mut w = EstimateCsv::new(f).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.write(r)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// Write `DIR/truth.csv`: the true downhole channels of a synthetic run at its samples
/// (`t_s` + [`TRUTH_COLUMNS`], display units).
pub fn write_truth(dir: &Path, truth: &[Truth]) -> anyhow::Result<PathBuf> {
    let path = dir.join("truth.csv");
    let mut w = ::csv::Writer::from_path(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    w.write_record(std::iter::once("t_s").chain(TRUTH_COLUMNS))?;
    for t in truth {
        w.write_record(
            std::iter::once(t.t_s)
                .chain(t.display())
                .map(|v| v.to_string()),
        )?;
    }
    w.flush()?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::Estimate;

    #[test]
    fn header_without_rows_and_rows_read_back() {
        let mut buf = Vec::new();
        EstimateCsv::new(&mut buf).unwrap().flush().unwrap();
        assert_eq!(
            String::from_utf8(buf).unwrap().trim_end(),
            columns().join(",")
        );
        assert!(columns().join(",").ends_with(",flags,input_time_iso"));
        let e = Estimate {
            time_s: 1.5,
            bit_force_n: 1.4e5,
            stuck: 1,
            ..Estimate::default()
        };
        let mut buf = Vec::new();
        let mut w = EstimateCsv::new(&mut buf).unwrap();
        w.write(&Row::from_estimate(&e)).unwrap();
        w.flush().unwrap();
        drop(w);
        let mut r = ::csv::Reader::from_reader(&buf[..]);
        let back: Vec<Row> = r.deserialize().map(|x| x.unwrap()).collect();
        assert_eq!(back, [Row::from_estimate(&e)]);
    }

    /// The annotation columns: the flags as words, the absolute time from the origin in the
    /// input's offset (empty before the origin is known and for a non-finite time).
    #[test]
    fn flags_and_iso_time_annotate_each_row() {
        use drilltwin_shared::Health;
        let origin = time::macros::datetime!(2024-03-01 12:00:00 +01:00);
        let e = Estimate {
            input_time_s: 90.0106,
            health: Health(Health::CONTACT | Health::HELD_WOB),
            ..Estimate::default()
        };
        let mut buf = Vec::new();
        let mut w = EstimateCsv::new(&mut buf).unwrap();
        w.write(&Row::from_estimate(&e)).unwrap();
        w.set_time_origin(Some(origin));
        w.write(&Row::from_estimate(&e)).unwrap();
        w.write(&Row::from_estimate(&Estimate {
            input_time_s: f64::NAN,
            ..e
        }))
        .unwrap();
        w.flush().unwrap();
        drop(w);
        let text = String::from_utf8(buf).unwrap();
        let rows: Vec<&str> = text.lines().skip(1).collect();
        assert!(rows[0].ends_with(",held-wob|contact,"), "{}", rows[0]);
        assert!(
            rows[1].ends_with(",held-wob|contact,2024-03-01T12:01:30.011+01:00"),
            "{}",
            rows[1]
        );
        assert!(rows[2].ends_with(",held-wob|contact,"), "{}", rows[2]);
    }
}

//! CSV writers: estimate rows from the one column table ([`Row`], [`EstimateCsv`]: `host
//! --out`, `run`'s `estimates.csv`, `export --csv`), `simulate`'s `timeseries.csv`
//! ([`write_timeseries`]) and the truth of a synthetic run ([`write_truth`]: `simulate
//! --estimate`, `run`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;

use super::Row;
use crate::source::synth::{TRUTH_COLUMNS, Truth};

/// Estimate rows as CSV: the header ([`Row::COLUMNS`]) at once, then one row per estimate.
pub struct EstimateCsv<W: Write> {
    w: ::csv::Writer<W>,
}

impl<W: Write> EstimateCsv<W> {
    /// Write the header to `w` (also when no row follows).
    pub fn new(w: W) -> Result<Self, ::csv::Error> {
        let mut w = ::csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(w);
        w.write_record(Row::COLUMNS)?;
        Ok(Self { w })
    }

    /// Append one row, each number at its column's precision ([`super::columns::precision`]).
    pub fn write(&mut self, row: &Row) -> Result<(), ::csv::Error> {
        self.w.write_record(row.cells())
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
            Row::COLUMNS.join(",")
        );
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
}

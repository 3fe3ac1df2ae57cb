//! `drilltwin export REC --csv`: a recording's estimates as CSV in display units, through the
//! one column table ([`crate::output::Row`]), so the export has the columns of
//! `timeseries.csv` and `host --out`.

use std::io::{self, Write};
use std::path::Path;

use anyhow::Context;

use super::{Record, RecordError, RecordReader};
use crate::output::Row;
use crate::output::csv::EstimateCsv;

/// What [`export_csv`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExportSummary {
    /// Estimate rows written.
    pub estimates: u64,
    /// Input and event records (not exported).
    pub other_records: u64,
    /// Records skipped as corrupt or undecodable.
    pub bad_records: u64,
    /// Problems met (messages of the first 16), e.g. a torn tail.
    pub problems: Vec<String>,
}

/// Write the estimates of a recording as CSV in display units (rpm, kN, kN·m; the columns of
/// the one display table, [`crate::output::Row::COLUMNS`], as in `timeseries.csv`). Corrupt records are skipped and a torn tail ends the export; both are
/// reported in the summary. I/O errors reading the recording or writing `out` are returned.
pub fn export_csv(
    reader: impl IntoIterator<Item = Result<Record, RecordError>>,
    out: impl Write,
) -> Result<ExportSummary, RecordError> {
    let out_err = |e: ::csv::Error| RecordError::Output(io::Error::other(e.to_string()));
    let mut w = EstimateCsv::new(out).map_err(out_err)?;
    let mut summary = ExportSummary::default();
    fn note(s: &mut ExportSummary, e: &RecordError) {
        if s.problems.len() < 16 {
            s.problems.push(e.to_string());
        }
    }
    for item in reader {
        let e = match item {
            Ok(Record::Estimate { estimate, .. }) => estimate,
            Ok(_) => {
                summary.other_records += 1;
                continue;
            }
            Err(err @ (RecordError::Corrupt { .. } | RecordError::Decode { .. })) => {
                summary.bad_records += 1;
                note(&mut summary, &err);
                continue;
            }
            Err(err @ (RecordError::TornTail { .. } | RecordError::Oversize { .. })) => {
                note(&mut summary, &err);
                break;
            }
            Err(err) => return Err(err),
        };
        w.write(&Row::from_estimate(&e)).map_err(out_err)?;
        summary.estimates += 1;
    }
    w.flush().map_err(RecordError::Output)?;
    Ok(summary)
}

/// `drilltwin export REC --csv`: the estimates as CSV ([`crate::output::Row::COLUMNS`]).
pub fn export(path: &Path, out: Option<&Path>) -> anyhow::Result<ExportSummary> {
    let r = RecordReader::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let s = match out {
        Some(p) => {
            let f = std::fs::File::create(p)
                .with_context(|| format!("cannot create {}", p.display()))?;
            export_csv(r, std::io::BufWriter::new(f))?
        }
        None => export_csv(r, std::io::stdout().lock())?,
    };
    Ok(s)
}

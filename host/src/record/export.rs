//! `drilltwin export REC --csv [--inputs]`: a recording's estimates as CSV in display units,
//! through the one column table ([`crate::output::Row`]), so the export has the columns of
//! `timeseries.csv` and `host --out`; or its inputs (the surface samples as ingested) in the
//! columns the CSV reader reads back, so a recorded session can be fed to `host` again.

use std::io::{self, Write};
use std::path::Path;

use anyhow::Context;

use super::{EV_TIME_OFFSET, EV_TIME_ORIGIN, Record, RecordError, RecordReader};
use crate::ingest::csv::CsvSurfaceWriter;
use crate::output::Row;
use crate::output::csv::EstimateCsv;

/// What [`export_csv`] / [`export_inputs_csv`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ExportSummary {
    /// Estimate rows written.
    pub estimates: u64,
    /// Input (surface sample) rows written.
    pub inputs: u64,
    /// Records of the other kinds (not exported).
    pub other_records: u64,
    /// Records skipped as corrupt or undecodable.
    pub bad_records: u64,
    /// Problems met (messages of the first 16), e.g. a torn tail.
    pub problems: Vec<String>,
}

impl ExportSummary {
    /// Rows written, of either kind.
    pub fn rows(&self) -> u64 {
        self.estimates + self.inputs
    }
}

/// Read every record: `write` gets each good one and says whether it wrote it (else it counts
/// as another kind). Corrupt records are skipped, a torn tail ends the export; both go to the
/// summary's problems. I/O errors reading the recording or writing are returned.
fn for_each_record(
    reader: impl IntoIterator<Item = Result<Record, RecordError>>,
    summary: &mut ExportSummary,
    mut write: impl FnMut(Record, &mut ExportSummary) -> Result<bool, RecordError>,
) -> Result<(), RecordError> {
    fn note(s: &mut ExportSummary, e: &RecordError) {
        if s.problems.len() < 16 {
            s.problems.push(e.to_string());
        }
    }
    for item in reader {
        match item {
            Ok(r) => {
                if !write(r, summary)? {
                    summary.other_records += 1;
                }
            }
            Err(err @ (RecordError::Corrupt { .. } | RecordError::Decode { .. })) => {
                summary.bad_records += 1;
                note(summary, &err);
            }
            Err(err @ (RecordError::TornTail { .. } | RecordError::Oversize { .. })) => {
                note(summary, &err);
                break;
            }
            Err(err) => return Err(err),
        }
    }
    Ok(())
}

/// The date-time of a recorded origin (Unix time, s) in its UTC offset (s).
fn time_origin(unix_s: f64, offset_s: f64) -> Option<time::OffsetDateTime> {
    let nanos = (unix_s * 1e9).round();
    if !nanos.is_finite() || !offset_s.is_finite() || offset_s.abs() > 86_400.0 {
        return None;
    }
    let utc = time::OffsetDateTime::from_unix_timestamp_nanos(nanos as i128).ok()?;
    let offset = time::UtcOffset::from_whole_seconds(offset_s as i32).ok()?;
    Some(utc.to_offset(offset))
}

fn out_err(e: impl std::fmt::Display) -> RecordError {
    RecordError::Output(io::Error::other(e.to_string()))
}

/// Write the estimates of a recording as CSV in display units (rpm, kN, kN·m; the columns of
/// the one display table, [`crate::output::Row::COLUMNS`], as in `timeseries.csv`). Corrupt
/// records are skipped and a torn tail ends the export; both are reported in the summary. I/O
/// errors reading the recording or writing `out` are returned.
pub fn export_csv(
    reader: impl IntoIterator<Item = Result<Record, RecordError>>,
    out: impl Write,
) -> Result<ExportSummary, RecordError> {
    let mut w = EstimateCsv::new(out).map_err(out_err)?;
    let mut summary = ExportSummary::default();
    let mut origin_unix_s = None;
    for_each_record(reader, &mut summary, |r, s| match r {
        // The input's time origin, for the rows' `input_time_iso` (as `host --out` wrote it).
        Record::Event {
            t_s,
            code: EV_TIME_ORIGIN,
        } => {
            origin_unix_s = Some(t_s);
            Ok(false)
        }
        Record::Event {
            t_s,
            code: EV_TIME_OFFSET,
        } => {
            w.set_time_origin(origin_unix_s.and_then(|u| time_origin(u, t_s)));
            Ok(false)
        }
        Record::Estimate { estimate, .. } => {
            w.write(&Row::from_estimate(&estimate)).map_err(out_err)?;
            s.estimates += 1;
            Ok(true)
        }
        _ => Ok(false),
    })?;
    w.flush().map_err(RecordError::Output)?;
    Ok(summary)
}

/// Write the surface samples of a recording (the inputs as ingested, SI) as CSV in display
/// units, in the columns the CSV reader reads back
/// ([`crate::ingest::csv::RIG_WRITER_COLUMNS`], every rig channel; a channel that was not valid
/// is an empty cell), then [`INPUT_EXTRA_COLUMNS`]: so `drilltwin host --input` can run a
/// recorded session's inputs again. Numbers are written in full (shortest round-trip form):
/// what is exported is what the twin was fed.
pub fn export_inputs_csv(
    reader: impl IntoIterator<Item = Result<Record, RecordError>>,
    out: impl Write,
) -> Result<ExportSummary, RecordError> {
    let mut w = CsvSurfaceWriter::rig(out, &INPUT_EXTRA_COLUMNS).map_err(out_err)?;
    let mut summary = ExportSummary::default();
    for_each_record(reader, &mut summary, |r, s| match r {
        Record::Input(sample) => {
            w.write_with_extra(&sample, &[sample.seq as f64, sample.receive_time_s])
                .map_err(out_err)?;
            s.inputs += 1;
            Ok(true)
        }
        _ => Ok(false),
    })?;
    w.flush().map_err(out_err)?;
    Ok(summary)
}

/// The columns [`export_inputs_csv`] writes after the rig channels: the sample's sequence
/// number and its receive time, s (names the CSV reader maps to no channel).
pub const INPUT_EXTRA_COLUMNS: [&str; 2] = ["input_seq", "receive_t_s"];

/// `drilltwin export REC --csv [--inputs]`: the estimates ([`crate::output::Row::COLUMNS`]) or
/// the inputs ([`export_inputs_csv`]) as CSV, to `out` or stdout.
pub fn export(path: &Path, out: Option<&Path>, inputs: bool) -> anyhow::Result<ExportSummary> {
    let r = RecordReader::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let run = |w: &mut dyn Write| {
        if inputs {
            export_inputs_csv(r, w)
        } else {
            export_csv(r, w)
        }
    };
    let s = match out {
        Some(p) => {
            let f = std::fs::File::create(p)
                .with_context(|| format!("cannot create {}", p.display()))?;
            run(&mut std::io::BufWriter::new(f))?
        }
        None => run(&mut std::io::stdout().lock())?,
    };
    Ok(s)
}

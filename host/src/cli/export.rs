//! `drilltwin export REC --csv [--inputs]`: a recording's estimates (or, with `--inputs`, its
//! surface samples as ingested) as CSV in display units ([`crate::record::export`]: the
//! estimates in the columns of `timeseries.csv`, the inputs in the columns `host --input` reads
//! back).

use std::path::PathBuf;

/// Arguments of `drilltwin export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording.
    rec: PathBuf,
    /// CSV (the only format).
    #[arg(long, required = true)]
    csv: bool,
    /// Export the recorded inputs (surface samples as ingested, every rig channel, in the
    /// columns `drilltwin host --input` reads back) instead of the estimates.
    #[arg(long)]
    inputs: bool,
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run it. A recording with nothing of the asked kind in it is an error (non-zero exit).
pub fn run(a: Args) -> anyhow::Result<()> {
    let _ = a.csv;
    let s = crate::record::export(&a.rec, a.out.as_deref(), a.inputs)?;
    let (n, kind) = if a.inputs {
        (s.inputs, "inputs")
    } else {
        (s.estimates, "estimates")
    };
    let problems = if s.problems.is_empty() {
        String::new()
    } else {
        format!("; problems: {}", s.problems.join("; "))
    };
    eprintln!(
        "exported {n} {kind} ({} other records, {} bad){problems}",
        s.other_records, s.bad_records
    );
    if n == 0 {
        anyhow::bail!(
            "{} holds no {kind}: nothing exported ({} other records, {} bad)",
            a.rec.display(),
            s.other_records,
            s.bad_records
        );
    }
    Ok(())
}

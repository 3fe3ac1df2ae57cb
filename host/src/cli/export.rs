//! `drilltwin export REC --csv`: a recording's estimates as CSV in display units
//! ([`crate::record::export`], the columns of `timeseries.csv`).

use std::path::PathBuf;

/// Arguments of `drilltwin export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording.
    rec: PathBuf,
    /// CSV (the only format).
    #[arg(long, required = true)]
    csv: bool,
    /// Output file (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let _ = a.csv;
    let s = crate::record::export(&a.rec, a.out.as_deref())?;
    eprintln!(
        "exported {} estimates ({} other records, {} bad){}",
        s.estimates,
        s.other_records,
        s.bad_records,
        if s.problems.is_empty() {
            String::new()
        } else {
            format!("; problems: {}", s.problems.join("; "))
        }
    );
    Ok(())
}

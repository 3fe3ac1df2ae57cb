//! `drilltwin replay REC`: re-run a recording through a kernel process (or in-process) and
//! compare every field of every estimate with the recorded ones ([`crate::record::replay`]).
//! Any difference is an error (exit status 1, for CI use), also one a caveat explains (another
//! version, an override of the kernel options, a damaged recording): the notes say why.

use std::path::PathBuf;

use drilltwin_shared::Interpolation;

use super::args;
use crate::record::replay::replay;

/// Arguments of `drilltwin replay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording.
    rec: PathBuf,
    /// In-process (Resampler + twin) instead of a kernel process.
    #[arg(long)]
    inproc: bool,
    /// Between-sample input (default: the recorded kernel's, from the recording header;
    /// linear for recordings without it).
    #[arg(long, value_parser = args::interpolation())]
    interp: Option<Interpolation>,
    /// Publish interval in steps (default: the recorded kernel's; for recordings without
    /// it, from the configuration).
    #[arg(long)]
    publish_every: Option<u32>,
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let r = replay(&a.rec, a.inproc, a.interp, a.publish_every)?;
    println!("{}", r.summary());
    if !r.diff.identical() {
        if r.caveats.is_empty() {
            anyhow::bail!(
                "replay differs from the recording although version and configuration match"
            );
        }
        anyhow::bail!(
            "replay differs from the recording ({} note(s) above say why)",
            r.caveats.len()
        );
    }
    Ok(())
}

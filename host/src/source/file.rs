//! A CSV file as a source ([`csv_source`]): the rows of [`crate::ingest::csv`]'s reader,
//! paced per `--pace` ([`super::pace`]); rows the reader skipped count as parse rejections.

use std::io::Read;
use std::sync::{Arc, Mutex};

use anyhow::Context;
use drilltwin_shared::SurfaceSample;

use super::{CountedSource, Pace, PacedSource};
use crate::ingest::csv::{CsvOptions, CsvSurfaceReader};

/// A CSV file source.
pub fn csv_source(path: &std::path::Path, pace: Pace) -> anyhow::Result<Box<dyn CountedSource>> {
    let reader = CsvSurfaceReader::from_path(path, CsvOptions::default())
        .with_context(|| format!("cannot read {}", path.display()))?;
    let skipped = Arc::new(Mutex::new(0u64));
    let sk = skipped.clone();
    struct It<R: Read> {
        r: CsvSurfaceReader<R>,
        skipped: Arc<Mutex<u64>>,
    }
    impl<R: Read> Iterator for It<R> {
        type Item = SurfaceSample;
        fn next(&mut self) -> Option<SurfaceSample> {
            let item = self.r.next();
            if let Ok(mut g) = self.skipped.lock() {
                *g = self.r.stats().rows_skipped;
            }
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
    let it = It { r: reader, skipped };
    Ok(Box::new(PacedSource::new(
        it,
        pace,
        Box::new(move || sk.lock().map(|g| *g).unwrap_or(0)),
    )))
}

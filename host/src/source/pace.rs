//! How fast a file is replayed (`--pace`: rig time, a multiple of it, or as fast as the kernel
//! consumes) and the time gate in front of it: [`PacedSource`] paces any iterator of samples on
//! their time stamps and rejects non-finite or backwards times (`TimeGate`, in `source/mod.rs`).

use std::time::{Duration, Instant};

use drilltwin_shared::SurfaceSample;

use super::{CountedSource, Pull, SampleSource, SourceStats, TimeGate};

/// How fast a file is replayed (`--pace`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// At rig pace (sample times in real time).
    Rig,
    /// `N` times rig pace.
    Factor(f64),
    /// As fast as the kernel consumes.
    Max,
}

impl std::str::FromStr for Pace {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "rig" => Ok(Pace::Rig),
            "max" => Ok(Pace::Max),
            _ => s
                .strip_prefix('x')
                .and_then(|n| n.parse::<f64>().ok())
                .filter(|n| n.is_finite() && *n > 0.0)
                .map(Pace::Factor)
                .ok_or_else(|| format!("bad pace {s:?}: use rig, xN (e.g. x10) or max")),
        }
    }
}

/// Any iterator of samples, paced on its sample times.
pub struct PacedSource<I> {
    inner: I,
    pace: Pace,
    next: Option<SurfaceSample>,
    origin: Option<(f64, Instant)>,
    gate: TimeGate,
    stats: SourceStats,
    parse_rejects: Box<dyn Fn() -> u64>,
    report: Option<Box<dyn Fn() -> Vec<String>>>,
    time_origin: Option<time::OffsetDateTime>,
    done: bool,
}

impl<I: Iterator<Item = SurfaceSample>> PacedSource<I> {
    /// Pace `inner`; `parse_rejects` reports how many rows the iterator skipped so far.
    pub fn new(inner: I, pace: Pace, parse_rejects: Box<dyn Fn() -> u64>) -> Self {
        Self {
            inner,
            pace,
            next: None,
            origin: None,
            gate: TimeGate::default(),
            stats: SourceStats::default(),
            parse_rejects,
            report: None,
            time_origin: None,
            done: false,
        }
    }

    /// Lines for the session summary from the iterator's side (per-column cell counts …).
    #[must_use]
    pub fn with_report(mut self, report: Box<dyn Fn() -> Vec<String>>) -> Self {
        self.report = Some(report);
        self
    }

    /// The input's time origin ([`CountedSource::time_origin`]).
    #[must_use]
    pub fn with_time_origin(mut self, origin: Option<time::OffsetDateTime>) -> Self {
        self.time_origin = origin;
        self
    }
}

impl<I: Iterator<Item = SurfaceSample>> SampleSource for PacedSource<I> {
    fn pull(&mut self) -> Pull {
        loop {
            if self.next.is_none() {
                if self.done {
                    return Pull::Done;
                }
                match self.inner.next() {
                    Some(s) => {
                        self.stats.read += 1;
                        if self.gate.admit(s.source_time_s, &mut self.stats) {
                            self.next = Some(s);
                        }
                        continue;
                    }
                    None => {
                        self.done = true;
                        return Pull::Done;
                    }
                }
            }
            let s = self.next.expect("checked above");
            let speed = match self.pace {
                Pace::Max => None,
                Pace::Rig => Some(1.0),
                Pace::Factor(f) => Some(f),
            };
            if let Some(f) = speed {
                let (t0, w0) = *self.origin.get_or_insert((s.source_time_s, Instant::now()));
                let due = w0 + Duration::from_secs_f64(((s.source_time_s - t0) / f).max(0.0));
                if Instant::now() < due {
                    return Pull::Pending(Some(due));
                }
            }
            self.next = None;
            return Pull::Sample(s);
        }
    }
}

impl<I: Iterator<Item = SurfaceSample>> CountedSource for PacedSource<I> {
    fn stats(&self) -> SourceStats {
        SourceStats {
            rejected_parse: (self.parse_rejects)(),
            read: self.stats.read + (self.parse_rejects)(),
            ..self.stats
        }
    }

    fn input_report(&self) -> Vec<String> {
        self.report.as_ref().map(|r| r()).unwrap_or_default()
    }
    fn time_origin(&self) -> Option<time::OffsetDateTime> {
        self.time_origin
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_times_are_rejected_and_pacing_waits() {
        let mk = |t: f64| SurfaceSample {
            source_time_s: t,
            ..SurfaceSample::default()
        };
        let v = vec![mk(0.0), mk(f64::NAN), mk(0.05), mk(0.01), mk(0.1)];
        let mut p = PacedSource::new(v.into_iter(), Pace::Factor(1.0), Box::new(|| 0));
        let t0 = Instant::now();
        let mut got = Vec::new();
        loop {
            match p.pull() {
                Pull::Sample(s) => got.push(s.source_time_s),
                Pull::Pending(Some(d)) => {
                    std::thread::sleep(d.saturating_duration_since(Instant::now()))
                }
                Pull::Pending(None) => {}
                Pull::Done => break,
            }
        }
        assert_eq!(got, [0.0, 0.05, 0.1]);
        assert!(t0.elapsed() >= Duration::from_millis(100));
        let st = p.stats();
        assert_eq!((st.read, st.passed, st.rejected()), (5, 3, 2));
    }
}

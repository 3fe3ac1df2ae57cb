//! Where surface samples come from, and how fast: the non-blocking [`SampleSource`] the host end
//! of the link pulls from ([`Pull`]), [`CountedSource`] (a source with counters,
//! [`SourceStats`]), and every implementation side by side:
//!
//! | `--input` / use | source |
//! |---|---|
//! | `FILE.csv` (any path) | a CSV file ([`file`](mod@file), [`crate::ingest::csv`]), replayed per `--pace` ([`pace`]) |
//! | `wits0:tcp://HOST:PORT` | WITS0 from a TCP server (we connect, and reconnect with back-off; [`wits0_link`]) |
//! | `wits0:listen://ADDR:PORT` | WITS0 from the clients that connect to us, one after the other |
//! | `wits0:-` | WITS0 on stdin |
//! | `drilltwin run` | a synthetic rig stream of a truth twin ([`synth`]) |
//! | `drilltwin synth --scenario rig-day` | a rig day from the truth simulator of another model family, written as CSV ([`rigday`]) |
//! | an iterator (tests, replay) | [`IterSource`] |
//! | testing aid, any of the above wrapped | the fault injector ([`faulty`]) |
//!
//! Every source is non-blocking: a paced file says when its next sample is due; a WITS0
//! stream or the synthetic stream is produced by a thread and handed over through a bounded
//! channel, so a slow kernel back-pressures the producer rather than growing memory.
//!
//! Before anything is sent, samples with a non-finite or backwards time are rejected at the
//! source and counted with their reason ([`SourceStats`], `TimeGate`), so the kernel never
//! has to.

use std::path::PathBuf;
use std::time::Instant;

use drilltwin_shared::SurfaceSample;

pub mod faulty;
pub mod file;
pub mod pace;
pub mod rigday;
pub mod synth;
pub mod wits0_link;

pub use file::{FileOptions, csv_source};
pub use pace::{Pace, PacedSource};
pub use wits0_link::{Wits0Link, Wits0Source, Wits0Units, wits0_source};

/// What a [`SampleSource`] has for the host loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pull {
    /// The next sample.
    Sample(SurfaceSample),
    /// Nothing yet (a paced replay, a socket); ask again, at the latest at the given instant
    /// (`None`: the host polls at its own pace, at least every heartbeat period).
    Pending(Option<Instant>),
    /// The source is exhausted.
    Done,
}

/// A non-blocking sample source for [`crate::link::host_end::run_host_source`]: a live feed or a paced replay must
/// never block the host loop (heartbeats, estimates, liveness run in the same loop).
pub trait SampleSource {
    /// The next sample, if one is available now.
    fn pull(&mut self) -> Pull;
}

/// Any iterator is a source that is always ready.
#[derive(Debug)]
pub struct IterSource<I>(pub I);

impl<I: Iterator<Item = SurfaceSample>> SampleSource for IterSource<I> {
    fn pull(&mut self) -> Pull {
        self.0.next().map_or(Pull::Done, Pull::Sample)
    }
}

/// Where samples come from (`--input`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SourceSpec {
    /// A CSV file.
    Csv(PathBuf),
    /// WITS0 client: connect to `HOST:PORT`.
    Wits0Tcp(String),
    /// WITS0 server: listen on `ADDR:PORT`, read each client that connects, one at a time.
    Wits0Listen(String),
    /// WITS0 on stdin.
    Wits0Stdin,
}

impl std::fmt::Display for SourceSpec {
    /// As written on the command line (`--input`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SourceSpec::Csv(p) => write!(f, "{}", p.display()),
            SourceSpec::Wits0Tcp(a) => write!(f, "wits0:tcp://{a}"),
            SourceSpec::Wits0Listen(a) => write!(f, "wits0:listen://{a}"),
            SourceSpec::Wits0Stdin => f.write_str("wits0:-"),
        }
    }
}

impl std::str::FromStr for SourceSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if let Some(rest) = s.strip_prefix("wits0:") {
            if rest == "-" {
                return Ok(SourceSpec::Wits0Stdin);
            }
            if let Some(a) = rest.strip_prefix("tcp://") {
                return Ok(SourceSpec::Wits0Tcp(a.to_string()));
            }
            if let Some(a) = rest.strip_prefix("listen://") {
                return Ok(SourceSpec::Wits0Listen(a.to_string()));
            }
            return Err(format!(
                "unknown WITS0 source {s:?}: use wits0:tcp://HOST:PORT, wits0:listen://ADDR:PORT or wits0:-"
            ));
        }
        Ok(SourceSpec::Csv(PathBuf::from(s)))
    }
}

/// Counts of a source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceStats {
    /// Rows / frames read.
    pub read: u64,
    /// Rows / frames that could not be used (unparseable, no time, discarded frames).
    pub rejected_parse: u64,
    /// Samples with a non-finite time stamp.
    pub rejected_nonfinite_time: u64,
    /// Samples whose time went backwards.
    pub rejected_backwards_time: u64,
    /// Samples handed to the host loop.
    pub passed: u64,
    /// A network link's connects, losses and time down (zero for files and stdin).
    pub link: LinkStats,
}

/// Counts of a network source's link ([`wits0_link`]): how often it was up, lost, retried,
/// and for how long it was down in all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LinkStats {
    /// Connections made (`tcp://`) or clients accepted (`listen://`).
    pub connects: u64,
    /// Connections that ended (server closed, reset, client left).
    pub losses: u64,
    /// Connect attempts that failed (refused, unreachable, timed out).
    pub connect_failures: u64,
    /// Time with no connection after the first failure or loss, ms (the gap in the data),
    /// summed over the gaps that ended in a new connection.
    pub down_ms: u64,
}

impl LinkStats {
    /// One part of the accounting line, empty if the source has no link.
    pub fn line(&self) -> String {
        if self.connects == 0 && self.connect_failures == 0 {
            return String::new();
        }
        format!(
            " | link: connects {}, lost {}, failed attempts {}, down {:.1} s",
            self.connects,
            self.losses,
            self.connect_failures,
            self.down_ms as f64 / 1000.0
        )
    }
}

impl SourceStats {
    /// Every rejection.
    pub fn rejected(&self) -> u64 {
        self.rejected_parse + self.rejected_nonfinite_time + self.rejected_backwards_time
    }
}

/// A [`SampleSource`] with counters.
pub trait CountedSource: SampleSource {
    /// Counters so far.
    fn stats(&self) -> SourceStats;

    /// Lines for the session summary about the input itself (a CSV file: null and bad cells per
    /// column, time going back); none by default.
    fn input_report(&self) -> Vec<String> {
        Vec::new()
    }

    /// The input's time origin when its time stamps are date-times (an ISO time column): the
    /// date-time of its first sample, from which the samples' `source_time_s` count. `None`
    /// for inputs timed in seconds (and by default).
    fn time_origin(&self) -> Option<time::OffsetDateTime> {
        None
    }
}

impl<T: SampleSource + ?Sized> SampleSource for Box<T> {
    fn pull(&mut self) -> Pull {
        (**self).pull()
    }
}

impl<T: CountedSource + ?Sized> CountedSource for Box<T> {
    fn stats(&self) -> SourceStats {
        (**self).stats()
    }
    fn input_report(&self) -> Vec<String> {
        (**self).input_report()
    }
    fn time_origin(&self) -> Option<time::OffsetDateTime> {
        (**self).time_origin()
    }
}

/// What a wrapping source between a source and the host loop injected, counted: the testing
/// aid [`faulty::FaultySource`] reports it; the host's accounting line prints it (the production
/// path knows only this record, not the wrapper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InjectedStats {
    /// Samples taken from the wrapped source.
    pub pulled: u64,
    /// Samples handed on (to the host loop), duplicates included.
    pub passed: u64,
    /// Dropped.
    pub dropped: u64,
    /// Delivered twice (the extra copies).
    pub duplicated: u64,
    /// Delivered after their successor.
    pub reordered: u64,
    /// Delivered `late_by` samples late.
    pub late: u64,
    /// Stalls of the feed.
    pub stalls: u64,
    /// One channel value corrupted.
    pub corrupted_value: u64,
    /// Time stamp set to NaN.
    pub nan_time: u64,
    /// Time stamp moved back.
    pub backwards_time: u64,
}

impl InjectedStats {
    /// `pulled - dropped + duplicated - passed`: samples still held (0 once the source is done).
    pub fn held(&self) -> i128 {
        i128::from(self.pulled) - i128::from(self.dropped) + i128::from(self.duplicated)
            - i128::from(self.passed)
    }

    /// One line for the accounting.
    pub fn line(&self) -> String {
        format!(
            "injected faults: pulled {} -> passed {} (drop {}, dup {}, reorder {}, late {}, stall {}, bad value {}, NaN time {}, time back {}, held back {})",
            self.pulled,
            self.passed,
            self.dropped,
            self.duplicated,
            self.reordered,
            self.late,
            self.stalls,
            self.corrupted_value,
            self.nan_time,
            self.backwards_time,
            self.held()
        )
    }
}

/// Rejects samples with a non-finite or backwards time (counting them).
#[derive(Debug, Default, Clone)]
pub(crate) struct TimeGate {
    last: Option<f64>,
}

impl TimeGate {
    pub(crate) fn admit(&mut self, t: f64, st: &mut SourceStats) -> bool {
        if !t.is_finite() {
            st.rejected_nonfinite_time += 1;
            return false;
        }
        if self.last.is_some_and(|l| t < l) {
            st.rejected_backwards_time += 1;
            return false;
        }
        self.last = Some(t);
        st.passed += 1;
        true
    }
}

/// Open the source named by `spec`.
pub fn open(
    spec: &SourceSpec,
    pace: Pace,
    rate_hz: Option<f64>,
    link: Wits0Link,
    file: &FileOptions,
) -> anyhow::Result<Box<dyn CountedSource>> {
    match spec {
        SourceSpec::Csv(p) => csv_source(p, pace, file),
        _ => Ok(Box::new(wits0_source(spec, rate_hz, link)?)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_and_paces_parse() {
        assert_eq!("wits0:-".parse(), Ok(SourceSpec::Wits0Stdin));
        assert_eq!(
            "wits0:tcp://h:1".parse(),
            Ok(SourceSpec::Wits0Tcp("h:1".into()))
        );
        assert_eq!(
            "wits0:listen://0.0.0.0:5".parse(),
            Ok(SourceSpec::Wits0Listen("0.0.0.0:5".into()))
        );
        assert!("wits0:udp://x".parse::<SourceSpec>().is_err());
        assert_eq!("a.csv".parse(), Ok(SourceSpec::Csv("a.csv".into())));
        assert_eq!("x2.5".parse(), Ok(Pace::Factor(2.5)));
        assert_eq!("rig".parse(), Ok(Pace::Rig));
        assert!("x0".parse::<Pace>().is_err());
    }
}

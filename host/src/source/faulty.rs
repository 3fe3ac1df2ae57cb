//! **Testing aid** — a fault-injecting sample source, in the spirit of smoltcp's
//! `FaultInjector`: it wraps any [`CountedSource`] and, seeded and at configurable rates, drops,
//! duplicates, reorders, delivers late, stalls and corrupts samples (bad values, NaN time stamps,
//! time going backwards). It is public so that the process-level tests can drive a real
//! `drilltwin host` with it (hidden option `--inject-faults SPEC`); it is not meant for
//! production feeds.
//!
//! A pure wrapper: the [`CountedSource`] trait knows nothing about it. Every fault is counted
//! ([`InjectedStats`], [`FaultySource::fault_stats`]), so a test can close the books: samples pulled from
//! the wrapped source `- dropped + duplicated == passed` (handed to the host loop), and what the
//! host sends is accounted for by the kernel ([`crate::link::host_end::HostReport::unaccounted`]).
//!
//! `SPEC` is a comma-separated list of `key=value` ([`FaultSpec`]'s fields), e.g.
//! `seed=7,drop=0.01,dup=0.01,reorder=0.01,late=0.01,late_by=5,stall=0.001,stall_ms=20,value=0.01,nan_time=0.005,backwards=0.005`.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use drilltwin_shared::SurfaceSample;

use super::{CountedSource, InjectedStats, Pull, SampleSource, SourceStats};
use crate::rng::SplitMix64;

/// Fault rates (probabilities per sample, `0 ..= 1`) and parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultSpec {
    /// Seed of the fault sequence (same seed and input: same faults).
    pub seed: u64,
    /// Drop the sample (`drop`).
    pub drop: f64,
    /// Deliver it twice (`dup`).
    pub duplicate: f64,
    /// Deliver it after the next one (`reorder`).
    pub reorder: f64,
    /// Deliver it `late_by` samples later (`late`).
    pub late: f64,
    /// How many samples later a late sample comes (`late_by`, ≥ 1; default 5).
    pub late_by: u32,
    /// Stall the feed for `stall_ms` before the sample (`stall`).
    pub stall: f64,
    /// Stall length, ms (`stall_ms`; default 20).
    pub stall_ms: u64,
    /// Replace one channel's value by NaN, ±inf, 1e300 or a negative value (`value`).
    pub corrupt_value: f64,
    /// Replace the time stamp by NaN (`nan_time`).
    pub nan_time: f64,
    /// Move the time stamp 1 s back (`backwards`).
    pub backwards_time: f64,
}

impl std::str::FromStr for FaultSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let mut f = FaultSpec {
            late_by: 5,
            stall_ms: 20,
            ..FaultSpec::default()
        };
        for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let (k, v) = item
                .split_once('=')
                .ok_or_else(|| format!("fault spec item {item:?} is not key=value"))?;
            let rate = |v: &str| -> Result<f64, String> {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| (0.0..=1.0).contains(x))
                    .ok_or_else(|| format!("fault rate {k} = {v:?} is not a probability in 0..=1"))
            };
            let int = |v: &str| -> Result<u64, String> {
                v.parse::<u64>()
                    .map_err(|_| format!("fault parameter {k} = {v:?} is not an unsigned integer"))
            };
            match k {
                "seed" => f.seed = int(v)?,
                "drop" => f.drop = rate(v)?,
                "dup" => f.duplicate = rate(v)?,
                "reorder" => f.reorder = rate(v)?,
                "late" => f.late = rate(v)?,
                "late_by" => {
                    f.late_by =
                        u32::try_from(int(v)?)
                            .ok()
                            .filter(|&n| n >= 1)
                            .ok_or_else(|| {
                                format!("fault parameter late_by = {v:?} must be 1 ..= 2^32-1")
                            })?
                }
                "stall" => f.stall = rate(v)?,
                "stall_ms" => f.stall_ms = int(v)?,
                "value" => f.corrupt_value = rate(v)?,
                "nan_time" => f.nan_time = rate(v)?,
                "backwards" => f.backwards_time = rate(v)?,
                _ => return Err(format!("unknown fault spec key {k:?}")),
            }
        }
        Ok(f)
    }
}

/// Wraps a source and injects faults (see the module docs).
pub struct FaultySource<S> {
    inner: S,
    spec: FaultSpec,
    rng: SplitMix64,
    /// Ready to hand on.
    out: VecDeque<SurfaceSample>,
    /// Held back: (samples still to pass before release, sample).
    held: Vec<(u32, SurfaceSample)>,
    stall_until: Option<Instant>,
    stats: InjectedStats,
    done: bool,
}

impl<S: CountedSource> FaultySource<S> {
    /// Wrap `inner`.
    pub fn new(inner: S, spec: FaultSpec) -> Self {
        Self {
            inner,
            spec,
            rng: SplitMix64::new(spec.seed),
            out: VecDeque::new(),
            held: Vec::new(),
            stall_until: None,
            stats: InjectedStats::default(),
            done: false,
        }
    }

    /// Counters so far.
    pub fn fault_stats(&self) -> InjectedStats {
        self.stats
    }

    fn next_u64(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// True with probability `p`.
    fn hit(&mut self, p: f64) -> bool {
        self.rng.uniform() < p
    }

    fn corrupt_value(&mut self, s: &mut SurfaceSample) {
        let bad = match self.next_u64() % 5 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 1e300,
            _ => -1.0e4,
        };
        match self.next_u64() % 4 {
            0 => s.surface_speed_rad_s = bad,
            1 => s.wob_n = bad,
            2 => s.surface_torque_nm = bad,
            _ => s.hook_load_n = bad,
        }
    }

    /// Take one sample from the inner source through the fault pipeline.
    fn take(&mut self, mut s: SurfaceSample) {
        self.stats.pulled += 1;
        // Every sample taken moves the held-back ones closer to their release.
        let mut released = Vec::new();
        self.held.retain_mut(|(left, h)| {
            *left -= 1;
            if *left == 0 {
                released.push(*h);
                false
            } else {
                true
            }
        });
        let spec = self.spec;
        if self.hit(spec.drop) {
            self.stats.dropped += 1;
        } else {
            if self.hit(spec.corrupt_value) {
                self.corrupt_value(&mut s);
                self.stats.corrupted_value += 1;
            }
            if self.hit(spec.nan_time) {
                s.source_time_s = f64::NAN;
                self.stats.nan_time += 1;
            } else if self.hit(spec.backwards_time) {
                s.source_time_s -= 1.0;
                self.stats.backwards_time += 1;
            }
            if self.hit(spec.reorder) {
                self.held.push((1, s));
                self.stats.reordered += 1;
            } else if self.hit(spec.late) {
                self.held.push((spec.late_by.max(1), s));
                self.stats.late += 1;
            } else {
                self.out.push_back(s);
                if self.hit(spec.duplicate) {
                    self.out.push_back(s);
                    self.stats.duplicated += 1;
                }
            }
        }
        self.out.extend(released);
        if self.hit(spec.stall) {
            self.stats.stalls += 1;
            self.stall_until = Some(Instant::now() + Duration::from_millis(spec.stall_ms));
        }
    }
}

impl<S: CountedSource> SampleSource for FaultySource<S> {
    fn pull(&mut self) -> Pull {
        loop {
            if let Some(t) = self.stall_until {
                if Instant::now() < t {
                    return Pull::Pending(Some(t));
                }
                self.stall_until = None;
            }
            if let Some(s) = self.out.pop_front() {
                self.stats.passed += 1;
                return Pull::Sample(s);
            }
            if self.done {
                return Pull::Done;
            }
            match self.inner.pull() {
                Pull::Sample(s) => self.take(s),
                Pull::Pending(t) => return Pull::Pending(t),
                Pull::Done => {
                    // Nothing is lost at the end: release what is still held, in order.
                    self.done = true;
                    let held = std::mem::take(&mut self.held);
                    self.out.extend(held.into_iter().map(|(_, s)| s));
                }
            }
        }
    }
}

impl<S: CountedSource> CountedSource for FaultySource<S> {
    fn stats(&self) -> SourceStats {
        SourceStats {
            passed: self.stats.passed,
            ..self.inner.stats()
        }
    }
    fn input_report(&self) -> Vec<String> {
        self.inner.input_report()
    }
    fn time_origin(&self) -> Option<time::OffsetDateTime> {
        self.inner.time_origin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{Pace, PacedSource};

    fn feed(n: usize) -> PacedSource<std::vec::IntoIter<SurfaceSample>> {
        let v: Vec<SurfaceSample> = (0..n)
            .map(|i| SurfaceSample {
                seq: i as u64,
                source_time_s: i as f64 * 1e-2,
                surface_speed_rad_s: 10.0,
                ..SurfaceSample::default()
            })
            .collect();
        PacedSource::new(v.into_iter(), Pace::Max, Box::new(|| 0))
    }

    fn drain(f: &mut FaultySource<impl CountedSource>) -> Vec<SurfaceSample> {
        let mut v = Vec::new();
        loop {
            match f.pull() {
                Pull::Sample(s) => v.push(s),
                Pull::Pending(Some(t)) => {
                    std::thread::sleep(t.saturating_duration_since(Instant::now()))
                }
                Pull::Pending(None) => {}
                Pull::Done => return v,
            }
        }
    }

    #[test]
    fn every_fault_is_counted_and_nothing_is_held_at_the_end() {
        let spec: FaultSpec =
            "seed=3,drop=0.05,dup=0.05,reorder=0.05,late=0.05,late_by=4,stall=0.002,stall_ms=1,value=0.05,nan_time=0.02,backwards=0.02"
                .parse()
                .unwrap();
        let mut f = FaultySource::new(feed(5000), spec);
        let out = drain(&mut f);
        let st = f.fault_stats();
        eprintln!("{}", st.line());
        assert_eq!(st.pulled, 5000);
        assert_eq!(st.held(), 0);
        assert_eq!(out.len() as u64, st.passed);
        assert_eq!(st.passed, st.pulled - st.dropped + st.duplicated);
        for (n, what) in [
            (st.dropped, "drop"),
            (st.duplicated, "dup"),
            (st.reordered, "reorder"),
            (st.late, "late"),
            (st.corrupted_value, "value"),
            (st.nan_time, "nan"),
            (st.backwards_time, "backwards"),
        ] {
            assert!(n > 20, "{what}: {n}");
        }
        // Every NaN time stamp made is handed on (a duplicated one twice).
        let nan = out.iter().filter(|s| s.source_time_s.is_nan()).count() as u64;
        assert!(
            (st.nan_time..=st.nan_time + st.duplicated).contains(&nan),
            "{nan} NaN time stamps for {st:?}"
        );
        // The stats the host sees: passed is what it got.
        assert_eq!(f.stats().passed, st.passed);
        // Same seed, same faults.
        let mut g = FaultySource::new(feed(5000), spec);
        let again = drain(&mut g);
        assert_eq!(g.fault_stats(), st);
        assert_eq!(format!("{again:?}"), format!("{out:?}"));
    }

    #[test]
    fn bad_specs_name_the_key_and_value() {
        let e = "drop=1.5".parse::<FaultSpec>().unwrap_err();
        assert!(e.contains("drop") && e.contains("1.5"), "{e}");
        let e = "bogus=1".parse::<FaultSpec>().unwrap_err();
        assert!(e.contains("bogus"), "{e}");
        let e = "late_by=0".parse::<FaultSpec>().unwrap_err();
        assert!(e.contains("late_by"), "{e}");
        assert!("seed".parse::<FaultSpec>().is_err());
        assert_eq!("".parse::<FaultSpec>().unwrap().late_by, 5);
    }
}

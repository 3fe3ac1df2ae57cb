//! `tnd --overlay`: measured (bit depth, hook load) from a rig data file, classified by trip
//! direction, and the friction factor that fits them best.
//!
//! The file goes through the rig-data ingest (`crate::ingest::open_rig_file`: CSV, LAS 2.0 or
//! a WITSML 1.4.1 log by extension or content; named channels with units, optional mapping
//! file). Used are samples with a valid hook load and bit depth
//! that are
//!
//! * not rotating: |surface speed| below [`ROTATING_RPM`] (a file without a speed column counts
//!   as not rotating, with a note; a sample whose speed is invalid is not used);
//! * off bottom: WOB below [`ON_BOTTOM_KN`] (the same rule for a missing WOB column);
//! * moving: the bit-depth trend over [`TREND_WINDOW_S`] before and after the sample, both at
//!   least [`MOVING_M_S`] the same way — up is tripping out (pick-up), down tripping in
//!   (slack-off); a stationary string's hook load (or one in slips) lies anywhere between the
//!   two and tells nothing about μ. The first and last sample of a file have no trend on one
//!   side and count as stationary.
//!
//! The fit per direction minimises the sum of squared hook-load residuals over one uniform
//! friction factor μ ∈ [0, 1]: a coarse scan (step 0.02) brackets the minimum, golden-section
//! search refines it to 1e-4. The model is evaluated on a bit-depth grid ([`GRID_M`]) over the
//! samples' range and interpolated linearly between grid depths.

use std::path::Path;

use anyhow::Context;
use drilltwin_shared::units::rad_s_to_rpm;

use super::model::{Friction, Motion, Tnd};
use crate::ingest::csv::{CsvMapping, CsvOptions};
use crate::ingest::{Channel, open_rig_file};

/// Speed below which a sample counts as not rotating, rpm.
pub const ROTATING_RPM: f64 = 5.0;
/// WOB below which a sample counts as off bottom, kN.
pub const ON_BOTTOM_KN: f64 = 10.0;
/// Half-window of the bit-depth trend, s.
pub const TREND_WINDOW_S: f64 = 5.0;
/// Slowest bit speed that counts as tripping, m/s (0.05 m/s = 180 m/h, above drilling ROP and
/// well below tripping speeds of 0.2–1 m/s).
pub const MOVING_M_S: f64 = 0.05;
/// Bit-depth grid of the model in the fit, m.
pub const GRID_M: f64 = 10.0;

/// One measured point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Time, s.
    pub t_s: f64,
    /// Bit depth, m.
    pub bit_md_m: f64,
    /// Hook load, N.
    pub hook_load_n: f64,
}

/// The measured points by direction and what was left out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlay {
    /// Tripping out.
    pub pick_up: Vec<Point>,
    /// Tripping in.
    pub slack_off: Vec<Point>,
    /// Samples read.
    pub samples: usize,
    /// Left out: no valid hook load or bit depth.
    pub no_hook_or_depth: usize,
    /// Left out: rotating or speed invalid.
    pub rotating: usize,
    /// Left out: on bottom or WOB invalid.
    pub on_bottom: usize,
    /// Left out: not moving (or no trend).
    pub stationary: usize,
    /// Notes (missing columns, reader diagnostics).
    pub notes: Vec<String>,
}

/// Read and classify a rig data file.
pub fn read(path: &Path, mapping: Option<&Path>) -> anyhow::Result<Overlay> {
    let mut opts = CsvOptions::default();
    if let Some(m) = mapping {
        opts.mapping = Some(CsvMapping::from_path(m)?);
    }
    let mut rdr =
        open_rig_file(path, None, opts).with_context(|| format!("overlay {}", path.display()))?;
    let chans: Vec<Channel> = rdr.channels().iter().map(|c| c.0).collect();
    for need in [Channel::HookLoad, Channel::BitDepth] {
        anyhow::ensure!(
            chans.contains(&need),
            "overlay {}: no {need} column (columns read: {:?})",
            path.display(),
            rdr.channels()
                .iter()
                .map(|c| c.1.to_string())
                .collect::<Vec<_>>()
        );
    }
    let has_speed = chans.contains(&Channel::SurfaceSpeed);
    let has_wob = chans.contains(&Channel::Wob);
    let mut o = Overlay::default();
    if !has_speed {
        o.notes
            .push("no surface speed column: every sample taken as not rotating".into());
    }
    if !has_wob {
        o.notes
            .push("no WOB column: every sample taken as off bottom".into());
    }
    let mut kept = Vec::new();
    for s in rdr.by_ref() {
        let s = s.with_context(|| format!("overlay {}", path.display()))?;
        o.samples += 1;
        let (Some(h), Some(d)) = (Channel::HookLoad.get(&s), Channel::BitDepth.get(&s)) else {
            o.no_hook_or_depth += 1;
            continue;
        };
        if has_speed {
            match Channel::SurfaceSpeed.get(&s) {
                Some(w) if rad_s_to_rpm(w).abs() < ROTATING_RPM => {}
                _ => {
                    o.rotating += 1;
                    continue;
                }
            }
        }
        if has_wob {
            match Channel::Wob.get(&s) {
                Some(w) if w < ON_BOTTOM_KN * 1e3 => {}
                _ => {
                    o.on_bottom += 1;
                    continue;
                }
            }
        }
        kept.push(Point {
            t_s: s.source_time_s,
            bit_md_m: d,
            hook_load_n: h,
        });
    }
    let stats = *rdr.stats();
    if stats.rows_skipped > 0 || stats.cells_bad > 0 {
        o.notes.push(format!(
            "reader: {} of {} rows skipped, {} bad cells",
            stats.rows_skipped, stats.rows, stats.cells_bad
        ));
    }
    classify(&kept, &mut o);
    Ok(o)
}

/// Split points (time order) by the bit-depth trend.
pub fn classify(points: &[Point], o: &mut Overlay) {
    let n = points.len();
    let (mut lo, mut hi) = (0usize, 0usize);
    for (i, p) in points.iter().enumerate() {
        while lo < i && points[lo].t_s < p.t_s - TREND_WINDOW_S {
            lo += 1;
        }
        if hi < i {
            hi = i;
        }
        while hi + 1 < n && points[hi + 1].t_s <= p.t_s + TREND_WINDOW_S {
            hi += 1;
        }
        // Both half-windows must move the same way: a sample just after the string stopped
        // (in slips, hook load dropping) has a moving past but a still future.
        let speed = |a: &Point, b: &Point| {
            let dt = b.t_s - a.t_s;
            if dt > 0.0 {
                (b.bit_md_m - a.bit_md_m) / dt
            } else {
                0.0
            }
        };
        let (back, fwd) = (speed(&points[lo], p), speed(p, &points[hi]));
        if back <= -MOVING_M_S && fwd <= -MOVING_M_S {
            o.pick_up.push(*p);
        } else if back >= MOVING_M_S && fwd >= MOVING_M_S {
            o.slack_off.push(*p);
        } else {
            o.stationary += 1;
        }
    }
}

/// The best friction factor for one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// μ (uniform in the whole hole).
    pub mu: f64,
    /// Samples fitted.
    pub samples: usize,
    /// RMS hook-load residual at μ, N.
    pub rms_n: f64,
    /// The fit sits on a bound of [0, 1] (the data want a μ outside it).
    pub at_bound: bool,
}

/// Fit μ to `points` moving as `motion` (pick-up or slack-off). `None` without points.
pub fn fit(tnd: &Tnd, points: &[Point], motion: Motion) -> anyhow::Result<Option<Fit>> {
    if points.is_empty() {
        return Ok(None);
    }
    let (d0, d1) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.bit_md_m), b.max(p.bit_md_m))
    });
    let lo = (d0 / GRID_M).floor() * GRID_M;
    let lo = lo.max(tnd.fixed_length_m()).min(d0);
    let n = (((d1 - lo) / GRID_M).ceil() as usize).max(1);
    let grid: Vec<f64> = (0..=n).map(|k| (lo + k as f64 * GRID_M).min(d1)).collect();
    let sse = |mu: f64| -> anyhow::Result<f64> {
        let h: Vec<f64> = grid
            .iter()
            .map(|&d| {
                tnd.solve(d, 0.0, 0.0, motion, Friction::Uniform(mu), None)
                    .map(|l| l.hook_load_n)
            })
            .collect::<Result<_, _>>()?;
        let mut s = 0.0;
        for p in points {
            let x = ((p.bit_md_m - lo) / GRID_M).clamp(0.0, n as f64);
            let k = (x.floor() as usize).min(n.saturating_sub(1));
            let f = x - k as f64;
            let model = if n == 0 {
                h[0]
            } else {
                h[k] + f * (h[(k + 1).min(n)] - h[k])
            };
            let r = p.hook_load_n - model;
            s += r * r;
        }
        Ok(s)
    };
    // Coarse scan, then golden section in the bracket around the best scan point.
    let mut best = (0.0, f64::INFINITY);
    for k in 0..=50 {
        let mu = k as f64 * 0.02;
        let s = sse(mu)?;
        if s < best.1 {
            best = (mu, s);
        }
    }
    let (mut a, mut b) = ((best.0 - 0.02f64).max(0.0), (best.0 + 0.02f64).min(1.0));
    let g = (5.0f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
    let (mut f1, mut f2) = (sse(x1)?, sse(x2)?);
    while b - a > 1e-4 {
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = sse(x1)?;
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = sse(x2)?;
        }
    }
    let mu = 0.5 * (a + b);
    let s = sse(mu)?;
    Ok(Some(Fit {
        mu,
        samples: points.len(),
        rms_n: (s / points.len() as f64).sqrt(),
        at_bound: !(1e-3..=1.0 - 1e-3).contains(&mu),
    }))
}

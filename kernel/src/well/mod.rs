//! The well: its path (minimum curvature through the survey, [`survey`]) and the hole along it
//! (casing, liner, open hole by measured depth, [`hole`]) — issue 13's well description, what
//! the string in a curved hole needs per node.
//!
//! MODEL.md's paper case is a vertical well and has no section for this; the references are in
//! each module's head. Built once from a validated configuration ([`Well::from_config`]); per
//! node it gives inclination, azimuth, TVD, north/east, the unit tangent, the curvature vector
//! (dogleg severity, high-side and right components) and the hole section (diameter, friction,
//! cased or open) — [`Well::sample`] evaluates a whole mesh in increasing depth in
//! O(N + stations + sections), without allocation, so it can be redone whenever the string
//! moves. No survey = vertical; no hole list = one open hole of today's diameter and friction.
//!
//! The dynamic twin places its nodes on it (`crate::model::placement`, issue 13 item 2);
//! `drilltwin tnd` (host) integrates the soft-string model over it.

pub mod hole;
pub mod survey;

pub use hole::{Hole, HoleAt, HoleCursor};
pub use survey::{Cursor, MAX_PATH_STATIONS, PathPoint, WellPath, ratio_factor};

use drilltwin_shared::config::{Config, ConfigError};

/// The path and the hole at one measured depth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WellPoint {
    /// Position, direction and curvature.
    pub path: PathPoint,
    /// Hole section.
    pub hole: HoleAt,
}

/// A well: path and hole.
#[derive(Debug, Clone, PartialEq)]
pub struct Well {
    /// The minimum-curvature path.
    pub path: WellPath,
    /// The hole sections by depth.
    pub hole: Hole,
}

impl Well {
    /// The well of a configuration (validated first).
    pub fn from_config(cfg: &Config) -> Result<Self, ConfigError> {
        Ok(Self {
            hole: Hole::from_config(cfg)?,
            path: WellPath::from_config(cfg)?,
        })
    }

    /// Path and hole at measured depth `md`.
    pub fn at(&self, md: f64) -> WellPoint {
        WellPoint {
            path: self.path.at(md),
            hole: self.hole.at(md),
        }
    }

    /// Evaluate every depth of `mds` (increasing, e.g. the mesh nodes) into `out` (the shorter
    /// of the two decides) in one sorted sweep.
    pub fn sample(&self, mds: &[f64], out: &mut [WellPoint]) {
        let mut p = self.path.cursor();
        let mut h = self.hole.cursor();
        for (md, o) in mds.iter().zip(out.iter_mut()) {
            *o = WellPoint {
                path: p.at(*md),
                hole: h.at(*md),
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_matches_pointwise_lookups() {
        let mut cfg = Config::default();
        for s in [
            [0.0, 0.0, 0.0],
            [1500.0, 0.0, 0.0],
            [2100.0, 60.0, 10.0],
            [5500.0, 60.0, 10.0],
        ] {
            cfg.well.survey.push(s).unwrap();
        }
        cfg.well
            .hole
            .push(drilltwin_shared::config::HoleSection {
                kind: drilltwin_shared::config::HoleKind::Casing,
                bottom_md_m: 1500.0,
                inner_diameter_mm: 381.3,
                friction: Some(0.2),
            })
            .unwrap();
        let w = Well::from_config(&cfg).unwrap();
        let mds: [f64; 256] = core::array::from_fn(|i| 5450.4 * (i + 1) as f64 / 256.0);
        let mut out = [WellPoint::default(); 256];
        w.sample(&mds, &mut out);
        for (md, o) in mds.iter().zip(out.iter()) {
            assert_eq!(*o, w.at(*md));
        }
        // In the 60° hold: inclination 60°, no curvature, open hole.
        let hold = w.at(3000.0);
        assert!((hold.path.inc - core::f64::consts::PI / 3.0).abs() < 1e-12);
        assert!(hold.path.dls == 0.0 && !hold.hole.cased);
        // In the build: 3°/30 m towards the high side.
        let build = w.at(1800.0);
        assert!((build.path.dls_deg_per_30m() - 3.0).abs() < 1e-9);
        assert!((build.path.curvature_high_side - build.path.dls).abs() < 1e-15);
    }
}

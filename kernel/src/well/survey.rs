//! Minimum-curvature well path: survey stations → position, direction and curvature at any
//! measured depth.
//!
//! MODEL.md has no section for it (the paper's well is vertical); the method is the standard
//! one of Sawaryn & Thorogood, "A Compendium of Directional Calculations Based on the Minimum
//! Curvature Method", SPE Drilling & Completion 20(1), 2005 (SPE 84246). Frame: north, east,
//! down (TVD); unit tangent `t = (sin i cos a, sin i sin a, cos i)`.
//!
//! Between two stations 1 → 2, ΔL apart, the path is the circular arc through both tangents:
//!
//! * dogleg `β = atan2(|t1 × t2|, t1 · t2)` (exact at any angle, [`dogleg_rad`]);
//! * ratio factor `RF = (2/β) tan(β/2)` ([`ratio_factor`], → 1 for β → 0 by its series, no
//!   0/0), and `p2 = p1 + ΔL/2 · RF · (t1 + t2)`;
//! * at a fraction `f` of the interval (φ = f β along the arc, `u = (t2 − cos β t1)/sin β` the
//!   in-plane normal at station 1), written with `sinc x = sin x / x` so that nothing divides
//!   by a small β:
//!   * `t(f) = [(1−f) sinc((1−f)β) t1 + f sinc(fβ) t2] / sinc β`,
//!   * `p(f) = p1 + ΔL [f sinc(fβ) t1 + (f²/2) sinc²(fβ/2)/sinc β · (t2 − cos β t1)]`,
//!   * curvature vector `κ(f) = dt/ds = [cos(fβ) (t2 − cos β t1)/sinc β − β sin(fβ) t1] / ΔL`,
//!     magnitude β/ΔL (the dogleg severity), pointing to the centre of the arc.
//!
//! The curvature is also given in the hole's own frame: high side `h = ∂t/∂i = (cos i cos a,
//! cos i sin a, −sin i)` and right `r = (−sin a, cos a, 0)`, so `κ_h = di/ds` (build > 0, drop
//! < 0) and `κ_r = sin i · da/ds` (turn right > 0). At inclination 0 the high side is
//! undefined; there the reference azimuth is that of the bend itself (a bend out of vertical is
//! all build).
//!
//! Above MD 0 and below the last station the path continues straight along the end tangent.
//! Lookups: [`WellPath::at`] (binary search, O(log S)) or a [`Cursor`] for a sweep in increasing
//! MD (O(N + S) for N depths and S stations): no allocation, no panics, bounded loops.

use drilltwin_shared::config::{Config, ConfigError, MAX_STATIONS, Station, dogleg_rad, tangent};
use drilltwin_shared::units::deg_to_rad;

/// Stations a path holds: the survey plus an implied tie-on at MD 0.
pub const MAX_PATH_STATIONS: usize = MAX_STATIONS + 1;

/// `sin x / x`, with its series near 0.
#[inline]
fn sinc(x: f64) -> f64 {
    if libm::fabs(x) < 1e-4 {
        let x2 = x * x;
        1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)
    } else {
        libm::sin(x) / x
    }
}

/// Minimum-curvature ratio factor `RF = (2/β) tan(β/2)`; its series `1 + β²/12 + β⁴/120` below
/// β = 1e-4 rad (there the truncation error is below 1e-18), so RF → 1 without a 0/0.
pub fn ratio_factor(beta: f64) -> f64 {
    if libm::fabs(beta) < 1e-4 {
        let b2 = beta * beta;
        1.0 + b2 / 12.0 * (1.0 + b2 / 10.0)
    } else {
        libm::tan(beta / 2.0) / (beta / 2.0)
    }
}

#[inline]
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline]
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// One station of the path with its position (derived once, at construction).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Node {
    md: f64,
    t: [f64; 3],
    p: [f64; 3],
    /// Dogleg of the interval from this station to the next, rad (0 for the last).
    beta: f64,
}

/// The path at one measured depth (SI: m, rad, 1/m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PathPoint {
    /// Measured depth, m.
    pub md: f64,
    /// Inclination from vertical, rad (0 ..= π).
    pub inc: f64,
    /// Azimuth clockwise from north, rad (0 ..< 2π; 0 where vertical).
    pub azi: f64,
    /// True vertical depth, m.
    pub tvd: f64,
    /// North displacement, m.
    pub north: f64,
    /// East displacement, m.
    pub east: f64,
    /// Unit tangent (north, east, down), pointing down-hole.
    pub tangent: [f64; 3],
    /// Curvature vector dt/ds (north, east, down), 1/m: towards the centre of the bend.
    pub curvature: [f64; 3],
    /// Curvature magnitude (dogleg severity), rad/m.
    pub dls: f64,
    /// Curvature towards the high side (build rate di/ds), rad/m.
    pub curvature_high_side: f64,
    /// Curvature towards the right (turn, sin i · da/ds), rad/m.
    pub curvature_right: f64,
}

impl PathPoint {
    /// Dogleg severity, degrees per 30 m.
    pub fn dls_deg_per_30m(&self) -> f64 {
        drilltwin_shared::units::rad_to_deg(self.dls) * 30.0
    }
}

/// A minimum-curvature well path through up to [`MAX_PATH_STATIONS`] stations.
#[derive(Debug, Clone, PartialEq)]
pub struct WellPath {
    nodes: [Node; MAX_PATH_STATIONS],
    len: usize,
}

impl WellPath {
    /// A vertical well (the path of a config without a survey).
    pub fn vertical() -> Self {
        let mut nodes = [Node::default(); MAX_PATH_STATIONS];
        nodes[0].t = [0.0, 0.0, 1.0];
        Self { nodes, len: 1 }
    }

    /// The path of a configuration's `well.survey` (vertical if it has none). The survey is
    /// checked first ([`drilltwin_shared::config::validate_survey`]).
    pub fn from_config(cfg: &Config) -> Result<Self, ConfigError> {
        Self::from_stations(&cfg.well.survey)
    }

    /// The path through stations `[md_m, inc_deg, azi_deg]` (checked first; empty = vertical).
    /// A first station below MD 0 gets a vertical tie-on station at MD 0 above it.
    pub fn from_stations(stations: &[Station]) -> Result<Self, ConfigError> {
        if stations.len() > MAX_STATIONS {
            return Err(ConfigError::TooManyStations {
                stations: stations.len(),
                max: MAX_STATIONS,
            });
        }
        drilltwin_shared::config::validate_survey(stations)?;
        let mut path = Self::vertical();
        let Some(first) = stations.first() else {
            return Ok(path);
        };
        // Without a tie-on, the first station is the path's start at MD 0's place.
        let mut n = if first[0] > 0.0 { 1 } else { 0 };
        for s in stations {
            path.nodes[n] = Node {
                md: s[0],
                t: tangent(deg_to_rad(s[1]), deg_to_rad(s[2])),
                p: [0.0; 3],
                beta: 0.0,
            };
            n += 1;
        }
        path.len = n;
        for k in 1..n {
            let (a, b) = (path.nodes[k - 1], path.nodes[k]);
            let beta = dogleg_rad(&a.t, &b.t);
            let dl = b.md - a.md;
            path.nodes[k - 1].beta = beta;
            path.nodes[k].p = add(a.p, scale(add(a.t, b.t), 0.5 * dl * ratio_factor(beta)));
        }
        Ok(path)
    }

    /// Number of stations (including an implied tie-on).
    pub fn stations(&self) -> usize {
        self.len
    }

    /// Measured depth of the last station, m (0 for a vertical path: it extends straight).
    pub fn end_md(&self) -> f64 {
        self.nodes[self.len - 1].md
    }

    /// The interval index for `md`: the largest k ≤ len − 2 with md_k ≤ md (0 above the first
    /// station; 0 for a one-station path), by binary search.
    fn interval(&self, md: f64) -> usize {
        let (mut lo, mut hi) = (0usize, self.len.saturating_sub(2));
        // Invariant: answer in [lo, hi]; ≤ log2(MAX_PATH_STATIONS) + 1 iterations.
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if self.nodes[mid].md <= md {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        lo
    }

    /// The path at measured depth `md` (binary search over the stations). At a station the
    /// interval below it gives the curvature (it changes there).
    pub fn at(&self, md: f64) -> PathPoint {
        self.eval(self.interval(md), md)
    }

    /// As [`WellPath::at`], but at a station the interval above it gives the curvature (the
    /// lower end of an element that ends on a station).
    pub fn at_from_above(&self, md: f64) -> PathPoint {
        let k = self.interval(md);
        let k = if k > 0 && md <= self.nodes[k].md {
            k - 1
        } else {
            k
        };
        self.eval(k, md)
    }

    /// Measured depths of the stations (including an implied tie-on), top to bottom, m.
    pub fn station_mds(&self) -> impl Iterator<Item = f64> + '_ {
        self.nodes[..self.len].iter().map(|n| n.md)
    }

    /// A cursor for a sweep in increasing measured depth.
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor { path: self, k: 0 }
    }

    /// Evaluate every depth of `mds` (increasing, else each lookup restarts its search) into
    /// `out` (the shorter of the two decides), O(N + S).
    pub fn sweep(&self, mds: &[f64], out: &mut [PathPoint]) {
        let mut c = self.cursor();
        for (md, o) in mds.iter().zip(out.iter_mut()) {
            *o = c.at(*md);
        }
    }

    /// The point at `md` in interval `k` (from station k to k + 1, both included; straight
    /// beyond the ends).
    fn eval(&self, k: usize, md: f64) -> PathPoint {
        let a = self.nodes[k];
        let straight = |from: &Node| {
            point(
                md,
                from.t,
                add(from.p, scale(from.t, md - from.md)),
                [0.0; 3],
            )
        };
        if k + 1 >= self.len || md < a.md || !md.is_finite() {
            // A one-station path, above the first station, or a NaN depth: straight on.
            return straight(&a);
        }
        let b = self.nodes[k + 1];
        if md > b.md {
            // Below the last station: straight on along its tangent.
            return straight(&b);
        }
        let dl = b.md - a.md;
        let f = ((md - a.md) / dl).clamp(0.0, 1.0);
        let beta = a.beta;
        let sb = sinc(beta).max(f64::MIN_POSITIVE);
        let (cb, fb) = (libm::cos(beta), f * beta);
        let w = add(b.t, scale(a.t, -cb)); // t2 − cos β t1, magnitude sin β
        let t = add(
            scale(a.t, (1.0 - f) * sinc((1.0 - f) * beta) / sb),
            scale(b.t, f * sinc(fb) / sb),
        );
        let s2 = sinc(fb / 2.0);
        let p = add(
            a.p,
            scale(
                add(
                    scale(a.t, f * sinc(fb)),
                    scale(w, 0.5 * f * f * s2 * s2 / sb),
                ),
                dl,
            ),
        );
        let kappa = scale(
            add(
                scale(w, libm::cos(fb) / sb),
                scale(a.t, -beta * libm::sin(fb)),
            ),
            1.0 / dl,
        );
        point(md, t, p, kappa)
    }
}

/// Assemble a [`PathPoint`] from tangent, position and curvature vector.
fn point(md: f64, t: [f64; 3], p: [f64; 3], kappa: [f64; 3]) -> PathPoint {
    let horizontal = libm::sqrt(t[0] * t[0] + t[1] * t[1]);
    let inc = libm::atan2(horizontal, t[2]);
    let mut azi = libm::atan2(t[1], t[0]);
    if azi < 0.0 {
        azi += 2.0 * core::f64::consts::PI;
    }
    if azi >= 2.0 * core::f64::consts::PI {
        azi = 0.0;
    }
    let dls = libm::sqrt(dot(kappa, kappa));
    // Frame: at (near) vertical the azimuth of the bend itself.
    let ref_azi = if horizontal < 1e-12 && dls > 0.0 {
        libm::atan2(kappa[1], kappa[0])
    } else {
        azi
    };
    let (si, ci) = (libm::sin(inc), libm::cos(inc));
    let (sa, ca) = (libm::sin(ref_azi), libm::cos(ref_azi));
    let high = [ci * ca, ci * sa, -si];
    let right = [-sa, ca, 0.0];
    PathPoint {
        md,
        inc,
        azi: if horizontal < 1e-12 { 0.0 } else { azi },
        tvd: p[2],
        north: p[0],
        east: p[1],
        tangent: t,
        curvature: kappa,
        dls,
        curvature_high_side: dot(kappa, high),
        curvature_right: dot(kappa, right),
    }
}

/// A sweep over a [`WellPath`] in increasing measured depth: each lookup moves forward from the
/// previous interval (a lookup above it searches again).
#[derive(Debug, Clone)]
pub struct Cursor<'a> {
    path: &'a WellPath,
    k: usize,
}

impl Cursor<'_> {
    /// The path at `md`.
    pub fn at(&mut self, md: f64) -> PathPoint {
        let p = self.path;
        if md.is_nan() || md < p.nodes[self.k].md {
            self.k = p.interval(md);
        } else {
            while self.k + 2 < p.len && p.nodes[self.k + 1].md <= md {
                self.k += 1;
            }
        }
        p.eval(self.k, md)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        libm::fabs(a - b) <= tol
    }

    #[test]
    fn ratio_factor_is_smooth_through_zero() {
        assert_eq!(ratio_factor(0.0), 1.0);
        // Both branches agree at the switch, to rounding.
        let b = 1e-4;
        let series = 1.0 + b * b / 12.0 * (1.0 + b * b / 10.0);
        assert!(close(series, libm::tan(b / 2.0) / (b / 2.0), 1e-15));
        assert!(close(ratio_factor(PI / 2.0), 4.0 / PI, 1e-15));
    }

    #[test]
    fn vertical_path() {
        let p = WellPath::vertical();
        let q = p.at(1234.5);
        assert_eq!(
            (q.tvd, q.north, q.east, q.inc, q.dls),
            (1234.5, 0.0, 0.0, 0.0, 0.0)
        );
        let cfg = Config::default();
        assert_eq!(WellPath::from_config(&cfg).unwrap(), p);
    }

    /// A quarter circle: vertical at 0 to horizontal (north) at ΔL; R = 2ΔL/π. The arc's
    /// points are exact: at φ = fβ, N = R(1 − cos φ), TVD = R sin φ.
    #[test]
    fn interpolation_on_a_quarter_circle() {
        let dl = 300.0;
        let r = 2.0 * dl / PI;
        let p = WellPath::from_stations(&[[0.0, 0.0, 0.0], [dl, 90.0, 0.0]]).unwrap();
        for k in 0..=30 {
            let md = dl * k as f64 / 30.0;
            let phi = md / r;
            let q = p.at(md);
            assert!(close(q.north, r * (1.0 - libm::cos(phi)), 1e-9), "{k}");
            assert!(close(q.tvd, r * libm::sin(phi), 1e-9));
            assert!(close(q.east, 0.0, 1e-12));
            assert!(close(q.inc, phi, 1e-12));
            assert!(close(q.dls, 1.0 / r, 1e-15), "{} {}", q.dls, 1.0 / r);
            assert!(
                close(q.curvature_high_side, 1.0 / r, 1e-15),
                "{}",
                q.curvature_high_side
            );
            assert!(
                close(q.curvature_right, 0.0, 1e-15),
                "{}",
                q.curvature_right
            );
        }
        // Straight on below the last station (horizontal north).
        let q = p.at(dl + 100.0);
        assert!(close(q.north, r + 100.0, 1e-9) && close(q.tvd, r, 1e-9) && q.dls == 0.0);
    }

    /// A right turn at 90° inclination (a horizontal arc): all curvature is to the right.
    #[test]
    fn turn_is_right_curvature() {
        let p = WellPath::from_stations(&[[0.0, 90.0, 0.0], [100.0, 90.0, 30.0]]).unwrap();
        let q = p.at(50.0);
        let k = (30.0 * PI / 180.0) / 100.0;
        assert!(close(q.curvature_right, k, 1e-15));
        assert!(close(q.curvature_high_side, 0.0, 1e-15));
        assert!(close(q.azi, 15.0 * PI / 180.0, 1e-12));
        // A left turn is negative.
        let p = WellPath::from_stations(&[[0.0, 90.0, 30.0], [100.0, 90.0, 0.0]]).unwrap();
        assert!(close(p.at(50.0).curvature_right, -k, 1e-15));
    }

    #[test]
    fn tiny_doglegs_lose_no_precision() {
        // 1e-7 rad over 30 m: positions stay within rounding of the straight line and the
        // curvature is β/ΔL exactly.
        let inc = 1e-7 * 180.0 / PI;
        let p = WellPath::from_stations(&[[0.0, 0.0, 0.0], [30.0, inc, 45.0]]).unwrap();
        let q = p.at(15.0);
        assert!(q.tvd.is_finite() && close(q.tvd, 15.0, 1e-12));
        assert!(close(q.dls, 1e-7 / 30.0, 1e-20));
        assert!(close(q.curvature_high_side, 1e-7 / 30.0, 1e-20));
    }

    #[test]
    fn tie_on_and_cursor_agree_with_search() {
        let st = [
            [145.9, 0.0, 0.0],
            [195.3, 0.28, 98.15],
            [397.1, 7.66, 171.91],
            [760.4, 18.5, 128.65],
            [1000.0, 25.0, 100.0],
        ];
        let p = WellPath::from_stations(&st).unwrap();
        assert_eq!(p.stations(), 6);
        let mut c = p.cursor();
        let mut md = -10.0;
        while md < 1200.0 {
            assert_eq!(c.at(md), p.at(md), "{md}");
            md += 7.3;
        }
        // Going back up re-searches.
        assert_eq!(c.at(200.0), p.at(200.0));
        // At a station: the interval below (at) or above (at_from_above) gives the curvature;
        // position and tangent agree to rounding.
        let (below, above) = (p.at(397.1), p.at_from_above(397.1));
        assert!((below.tvd - above.tvd).abs() < 1e-9 && below.curvature != above.curvature);
        let just_above = p.at(397.1 - 1e-9);
        for k in 0..3 {
            assert!((above.curvature[k] - just_above.curvature[k]).abs() < 1e-12);
        }
        // Above the tie-on: straight up the vertical.
        let q = p.at(-10.0);
        assert!(close(q.tvd, -10.0, 1e-12));
        // NaN depth: finite geometry, no panic.
        assert!(p.at(f64::NAN).tangent.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn bad_survey_is_an_error() {
        assert!(WellPath::from_stations(&[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).is_err());
        assert!(WellPath::from_stations(&[[0.0, 190.0, 0.0]]).is_err());
    }
}

//! The well path as the truth simulator sees it: per measured depth, the inclination, its build
//! and turn rates (the two components of the curvature vector in the high-side frame), the hole
//! diameter and the string–wall friction factor.
//!
//! Only what the soft-string normal force needs (Johancsik, Friesen & Dawson 1984, SPE 11380;
//! 3-D form as in Aadnøy's torque-and-drag texts, not retrieved):
//!
//! ```text
//!   n(s) = √( (T·sin i·α′)² + (w_b·sin i − T·i′)² )      [N/m]
//! ```
//!
//! with T the effective tension (positive in tension), w_b the buoyed weight per length, i the
//! inclination, i′ = di/ds (build rate, > 0 building) and α′ = dα/ds (turn rate) along the
//! measured depth s (downward). The axial weight component is w_b·cos i.
//!
//! The path is a trait, so the well survey of the `well` branch (minimum curvature, hole sections)
//! plugs in by implementing [`WellPath`]; [`Survey`] is a small minimum-curvature implementation of
//! its own (tangent interpolation on the great circle between stations, constant dogleg per
//! interval) and [`Vertical`], [`Slant`] and [`BuildHold`] are closed-form paths for the tests.

use std::f64::consts::PI;

/// The well path at one measured depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Inclination from vertical, rad.
    pub inclination_rad: f64,
    /// Build rate di/ds, rad/m (positive while the inclination grows with depth).
    pub build_rate_rad_m: f64,
    /// Turn rate dα/ds, rad/m.
    pub turn_rate_rad_m: f64,
    /// Hole diameter here, m; `None` = the configuration's (section or well or bit diameter).
    pub hole_diameter_m: Option<f64>,
    /// String–wall friction factor μ_w.
    pub friction: f64,
}

impl PathPoint {
    /// Curvature |dt/ds| = √(i′² + (sin i·α′)²), rad/m.
    pub fn curvature_rad_m(&self) -> f64 {
        self.build_rate_rad_m
            .hypot(self.inclination_rad.sin() * self.turn_rate_rad_m)
    }
}

/// A well path: what the string sees at measured depth `md_m` (0 = wellhead, downward).
pub trait WellPath: Send + Sync {
    /// The path at measured depth `md_m`, m.
    fn at(&self, md_m: f64) -> PathPoint;
}

/// A vertical hole: no normal force from gravity or curvature, hence no wall friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertical {
    /// Friction factor (inactive in a vertical hole; kept for the hole's description).
    pub friction: f64,
}

impl WellPath for Vertical {
    fn at(&self, _md_m: f64) -> PathPoint {
        PathPoint {
            inclination_rad: 0.0,
            build_rate_rad_m: 0.0,
            turn_rate_rad_m: 0.0,
            hole_diameter_m: None,
            friction: self.friction,
        }
    }
}

/// A straight hole at constant inclination from the wellhead down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slant {
    /// Inclination, rad.
    pub inclination_rad: f64,
    /// Friction factor.
    pub friction: f64,
}

impl WellPath for Slant {
    fn at(&self, _md_m: f64) -> PathPoint {
        PathPoint {
            inclination_rad: self.inclination_rad,
            build_rate_rad_m: 0.0,
            turn_rate_rad_m: 0.0,
            hole_diameter_m: None,
            friction: self.friction,
        }
    }
}

/// Vertical to the kick-off point, a constant build rate to the hold inclination, then straight.
/// A hold inclination that is never reached before the bit gives a constant-curvature path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildHold {
    /// Kick-off measured depth, m.
    pub kickoff_md_m: f64,
    /// Build rate, rad/m (e.g. 3°/30 m = 1.745e-3).
    pub build_rate_rad_m: f64,
    /// Hold inclination, rad.
    pub hold_inclination_rad: f64,
    /// Friction factor.
    pub friction: f64,
}

impl WellPath for BuildHold {
    fn at(&self, md_m: f64) -> PathPoint {
        let built = (md_m - self.kickoff_md_m).max(0.0) * self.build_rate_rad_m;
        let (inc, rate) = if md_m <= self.kickoff_md_m {
            (0.0, 0.0)
        } else if built < self.hold_inclination_rad {
            (built, self.build_rate_rad_m)
        } else {
            (self.hold_inclination_rad, 0.0)
        };
        PathPoint {
            inclination_rad: inc,
            build_rate_rad_m: rate,
            turn_rate_rad_m: 0.0,
            hole_diameter_m: None,
            friction: self.friction,
        }
    }
}

/// A hole section: from the previous section's bottom (or the wellhead) to `bottom_md_m`, with its
/// own diameter and friction factor (casing ≈ 0.2, open hole ≈ 0.3 are typical).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoleSection {
    /// Bottom of the section, measured depth, m.
    pub bottom_md_m: f64,
    /// Hole (or casing inner) diameter, m.
    pub diameter_m: f64,
    /// Friction factor μ_w.
    pub friction: f64,
}

/// A survey: stations (MD, inclination, azimuth) interpolated by minimum curvature (the tangent
/// turns at a constant rate on the great circle between two stations), and hole sections by MD.
/// Below the last station the path continues straight; below the last hole section the last
/// section's diameter and friction hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Survey {
    stations: Vec<(f64, [f64; 3])>,
    holes: Vec<HoleSection>,
}

/// Why a survey was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum SurveyError {
    /// Fewer than one station.
    Empty,
    /// Station `index` has a measured depth not above the previous one's.
    NotIncreasing {
        /// Station index.
        index: usize,
        /// Its measured depth, m.
        md_m: f64,
    },
    /// Station `index` has a non-finite value or an inclination outside 0–π.
    BadAngle {
        /// Station index.
        index: usize,
    },
    /// Hole section `index` is not deeper than the previous one or has a non-positive diameter
    /// or a negative friction factor.
    BadHole {
        /// Hole section index.
        index: usize,
    },
}

impl std::fmt::Display for SurveyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Empty => write!(f, "survey: no stations"),
            Self::NotIncreasing { index, md_m } => write!(
                f,
                "survey: station {index} at MD {md_m} m is not below the previous one"
            ),
            Self::BadAngle { index } => write!(
                f,
                "survey: station {index}: inclination outside 0–180° or a non-finite angle"
            ),
            Self::BadHole { index } => write!(
                f,
                "survey: hole section {index}: not deeper than the previous, or diameter ≤ 0, or friction < 0"
            ),
        }
    }
}

impl std::error::Error for SurveyError {}

fn tangent(inc: f64, azi: f64) -> [f64; 3] {
    let (si, ci) = inc.sin_cos();
    let (sa, ca) = azi.sin_cos();
    [si * ca, si * sa, ci]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Survey {
    /// A survey from `(md_m, inclination_rad, azimuth_rad)` stations and hole sections (may be
    /// empty: then the configuration's hole and `default_friction` hold everywhere).
    pub fn new(
        stations: &[(f64, f64, f64)],
        holes: &[HoleSection],
        default_friction: f64,
    ) -> Result<Self, SurveyError> {
        if stations.is_empty() {
            return Err(SurveyError::Empty);
        }
        let mut st = Vec::with_capacity(stations.len());
        for (index, &(md, inc, azi)) in stations.iter().enumerate() {
            if !(md.is_finite() && inc.is_finite() && azi.is_finite() && (0.0..=PI).contains(&inc))
            {
                return Err(SurveyError::BadAngle { index });
            }
            if let Some(&(prev, _)) = st.last()
                && md <= prev
            {
                return Err(SurveyError::NotIncreasing { index, md_m: md });
            }
            st.push((md, tangent(inc, azi)));
        }
        let mut prev = f64::NEG_INFINITY;
        for (index, h) in holes.iter().enumerate() {
            if !(h.bottom_md_m > prev && h.diameter_m > 0.0 && h.friction >= 0.0) {
                return Err(SurveyError::BadHole { index });
            }
            prev = h.bottom_md_m;
        }
        let mut holes = holes.to_vec();
        if holes.is_empty() {
            holes.push(HoleSection {
                bottom_md_m: f64::INFINITY,
                diameter_m: f64::NAN,
                friction: default_friction,
            });
        }
        Ok(Self {
            stations: st,
            holes,
        })
    }

    /// Tangent and its derivative d t/ds at `md_m`.
    fn tangent_at(&self, md_m: f64) -> ([f64; 3], [f64; 3]) {
        let st = &self.stations;
        let i = st.partition_point(|&(md, _)| md <= md_m);
        if i == 0 {
            return (st[0].1, [0.0; 3]);
        }
        if i == st.len() {
            return (st[i - 1].1, [0.0; 3]);
        }
        let (m1, t1) = st[i - 1];
        let (m2, t2) = st[i];
        let beta = dot(t1, t2).clamp(-1.0, 1.0).acos();
        let len = m2 - m1;
        let f = (md_m - m1) / len;
        if beta < 1e-12 {
            return (t1, [0.0; 3]);
        }
        let sb = beta.sin();
        let (a, b) = (((1.0 - f) * beta).sin() / sb, (f * beta).sin() / sb);
        let (da, db) = (
            -((1.0 - f) * beta).cos() * beta / (sb * len),
            (f * beta).cos() * beta / (sb * len),
        );
        let t = [0, 1, 2].map(|k| a * t1[k] + b * t2[k]);
        let dt = [0, 1, 2].map(|k| da * t1[k] + db * t2[k]);
        (t, dt)
    }
}

impl WellPath for Survey {
    fn at(&self, md_m: f64) -> PathPoint {
        let (t, dt) = self.tangent_at(md_m);
        let inc = t[2].clamp(-1.0, 1.0).acos();
        let (si, ci) = inc.sin_cos();
        // High-side frame: e_i = ∂t/∂i, e_α = (−sin α, cos α, 0); dt/ds = i′·e_i + sin i·α′·e_α.
        let horiz = t[0].hypot(t[1]);
        let (ca, sa) = if horiz > 1e-12 {
            (t[0] / horiz, t[1] / horiz)
        } else {
            (1.0, 0.0)
        };
        let e_i = [ci * ca, ci * sa, -si];
        let e_a = [-sa, ca, 0.0];
        let build = dot(dt, e_i);
        let turn_sin = dot(dt, e_a);
        let turn = if si > 1e-9 { turn_sin / si } else { 0.0 };
        let h = self.holes[self
            .holes
            .partition_point(|h| h.bottom_md_m < md_m)
            .min(self.holes.len() - 1)];
        PathPoint {
            inclination_rad: inc,
            build_rate_rad_m: build,
            turn_rate_rad_m: turn,
            hole_diameter_m: h.diameter_m.is_finite().then_some(h.diameter_m),
            friction: h.friction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn build_hold_segments() {
        let p = BuildHold {
            kickoff_md_m: 1000.0,
            build_rate_rad_m: 1e-3,
            hold_inclination_rad: 0.5,
            friction: 0.3,
        };
        assert_eq!(p.at(500.0).inclination_rad, 0.0);
        assert!((p.at(1200.0).inclination_rad - 0.2).abs() < 1e-12);
        assert_eq!(p.at(1200.0).build_rate_rad_m, 1e-3);
        assert_eq!(p.at(2000.0).inclination_rad, 0.5);
        assert_eq!(p.at(2000.0).build_rate_rad_m, 0.0);
    }

    #[test]
    fn survey_reproduces_a_build_and_a_turn() {
        // A 30 m interval building from 10° to 13° at constant azimuth: i′ = 0.1°/m, no turn.
        let d = PI / 180.0;
        let s = Survey::new(
            &[(1000.0, 10.0 * d, 0.3), (1030.0, 13.0 * d, 0.3)],
            &[],
            0.25,
        )
        .unwrap();
        let p = s.at(1015.0);
        assert!((p.inclination_rad - 11.5 * d).abs() < 1e-9);
        assert!((p.build_rate_rad_m - 0.1 * d).abs() < 1e-9);
        assert!(p.turn_rate_rad_m.abs() < 1e-9);
        // A pure turn at 90° inclination: 0° → 3° azimuth over 30 m.
        let s = Survey::new(
            &[(0.0, 90.0 * d, 0.0), (30.0, 90.0 * d, 3.0 * d)],
            &[],
            0.25,
        )
        .unwrap();
        let p = s.at(10.0);
        assert!((p.turn_rate_rad_m - 0.1 * d).abs() < 1e-9, "{p:?}");
        assert!(p.build_rate_rad_m.abs() < 1e-9);
        assert!((p.curvature_rad_m() - 0.1 * d).abs() < 1e-9);
    }

    #[test]
    fn survey_errors_and_hole_sections() {
        assert_eq!(Survey::new(&[], &[], 0.2), Err(SurveyError::Empty));
        assert_eq!(
            Survey::new(&[(0.0, 0.0, 0.0), (0.0, 0.1, 0.0)], &[], 0.2),
            Err(SurveyError::NotIncreasing {
                index: 1,
                md_m: 0.0
            })
        );
        assert_eq!(
            Survey::new(&[(0.0, 4.0, 0.0)], &[], 0.2),
            Err(SurveyError::BadAngle { index: 0 })
        );
        let holes = [
            HoleSection {
                bottom_md_m: 1500.0,
                diameter_m: 0.315,
                friction: 0.2,
            },
            HoleSection {
                bottom_md_m: 6000.0,
                diameter_m: 0.311,
                friction: 0.3,
            },
        ];
        let s = Survey::new(&[(0.0, 0.0, 0.0)], &holes, 0.25).unwrap();
        assert_eq!(s.at(100.0).friction, 0.2);
        assert_eq!(s.at(1600.0).hole_diameter_m, Some(0.311));
        assert_eq!(s.at(9000.0).friction, 0.3);
    }
}

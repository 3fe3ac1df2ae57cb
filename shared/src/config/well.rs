//! The well path and the hole along it — the `[well]` schema of issue 13: survey stations
//! (`well.survey`), hole sections by measured depth (`[[well.hole]]`), and their checks
//! ([`Config::validate`] calls [`Config::validate_well`]).
//!
//! MODEL.md has no section for a well path (the paper's well is vertical). The geometry follows
//! the minimum-curvature method (Sawaryn & Thorogood, "A Compendium of Directional Calculations
//! Based on the Minimum Curvature Method", SPE Drilling & Completion 20(1), 2005, SPE 84246):
//! each survey interval is a circular arc whose dogleg β is the angle between the unit tangents
//! of its two stations. This file holds what validation needs of it ([`tangent`],
//! [`dogleg_rad`]); interpolation to any depth lives in the kernel (`drilltwin_kernel::well`).
//!
//! # Survey
//!
//! `survey = [[md_m, inc_deg, azi_deg], …]` (up to [`MAX_STATIONS`] stations): measured depth
//! from the rig floor (the string's top), inclination from vertical, azimuth clockwise from
//! north. No survey (the default) is a vertical well. The path starts at MD 0 at the wellhead;
//! if the first station is deeper, a vertical tie-on station (0 m, 0°, 0°) is implied above it.
//! A host may read the stations from a file instead (`survey_file`): it loads the file into
//! `survey` and clears `survey_file` before validating, so a config that still names a file is
//! an error ([`ConfigError::SurveyFileNotLoaded`]) and the kernel never sees a path.
//!
//! # Hole sections
//!
//! `[[well.hole]]` tables, top to bottom, each from the previous one's `bottom_md_m` (the first
//! from MD 0) down to its own: `kind` (riser, casing, liner, open_hole), `inner_diameter_mm` (a
//! casing's drift-relevant inner diameter, an open hole's gauge) and `friction` (the
//! string–wall friction factor there; typical 0.15–0.25 cased, 0.25–0.4 open hole; default
//! `contact.friction`). Below the last listed section the hole is open hole of
//! `well.hole_diameter_mm` (default: the bit diameter) with `contact.friction`, which is also the
//! whole hole when no section is listed (today's behaviour). A string section's own
//! `hole_diameter_mm` ties a hole size to a string component, not to a depth, and cannot be
//! combined with a hole list.

use heapless::Vec;
use serde::{Deserialize, Serialize};

use super::{Config, ConfigError, SectionKind};

/// Maximum number of survey stations (the Volve 15/9-F-5 survey has 100).
pub const MAX_STATIONS: usize = 256;
/// Maximum number of hole sections.
pub const MAX_HOLE_SECTIONS: usize = 16;
/// Largest accepted dogleg severity of a survey interval, degrees per 30 m.
///
/// 30°/30 m is above every build rate a rotating drill string is run through: rotary-steerable
/// systems build at up to ≈ 10–15°/30 m, motors in medium-radius wells at up to ≈ 20–30°/30 m
/// (short-radius wells need articulated tools this model does not describe). Beyond it the
/// soft-string and beam models are doubtful, and a value that high almost always is a survey
/// error: a swapped column, radians read as degrees, a missing or duplicated station.
pub const MAX_DOGLEG_DEG_PER_30M: f64 = 30.0;
/// Longest `well.survey_file` path, bytes.
pub const MAX_SURVEY_FILE: usize = 256;
/// Deepest accepted measured depth, m (the same bound as the string length).
pub const MAX_MD_M: f64 = 20_000.0;

/// One survey station: `[md_m, inc_deg, azi_deg]`.
pub type Station = [f64; 3];

/// What a hole section is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoleKind {
    /// Marine riser (cased: steel wall).
    Riser,
    /// Casing run to surface.
    Casing,
    /// Liner (casing hung from the previous string).
    Liner,
    /// Open hole (rock wall).
    OpenHole,
}

impl HoleKind {
    /// Steel wall (riser, casing, liner) rather than rock.
    pub fn is_cased(self) -> bool {
        !matches!(self, HoleKind::OpenHole)
    }
}

/// One hole section, from the previous section's bottom (or MD 0) to `bottom_md_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoleSection {
    /// Riser, casing, liner or open hole.
    pub kind: HoleKind,
    /// Measured depth of the section's bottom (a casing shoe), m.
    pub bottom_md_m: f64,
    /// Inner diameter (casing) or gauge (open hole), mm.
    pub inner_diameter_mm: f64,
    /// String–wall friction factor in this section (default: `contact.friction`).
    #[serde(default)]
    pub friction: Option<f64>,
}

/// Unit tangent (north, east, down) of inclination `inc` and azimuth `azi`, radians.
pub fn tangent(inc: f64, azi: f64) -> [f64; 3] {
    let s = libm::sin(inc);
    [s * libm::cos(azi), s * libm::sin(azi), libm::cos(inc)]
}

/// The dogleg β between two unit tangents, radians, as `atan2(|t1 × t2|, t1 · t2)`: exact to
/// rounding for every angle (the textbook `acos(cos Δi − sin i1 sin i2 (1 − cos Δa))` loses
/// half the digits of a small β).
pub fn dogleg_rad(t1: &[f64; 3], t2: &[f64; 3]) -> f64 {
    let c = [
        t1[1] * t2[2] - t1[2] * t2[1],
        t1[2] * t2[0] - t1[0] * t2[2],
        t1[0] * t2[1] - t1[1] * t2[0],
    ];
    let sin = libm::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    let cos = t1[0] * t2[0] + t1[1] * t2[1] + t1[2] * t2[2];
    libm::atan2(sin, cos)
}

/// Dogleg severity of the interval between two stations, degrees per 30 m.
pub fn dogleg_severity_deg_per_30m(a: &Station, b: &Station) -> f64 {
    let d = core::f64::consts::PI / 180.0;
    let beta = dogleg_rad(&tangent(a[1] * d, a[2] * d), &tangent(b[1] * d, b[2] * d));
    beta / d * 30.0 / (b[0] - a[0])
}

fn station_value(
    station: usize,
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    max_inclusive: bool,
) -> Result<(), ConfigError> {
    let above = if max_inclusive {
        value > max
    } else {
        value >= max
    };
    if !value.is_finite() || value < min || above {
        return Err(ConfigError::SurveyStation {
            station,
            field,
            value,
            min,
            max,
        });
    }
    Ok(())
}

fn hole_value(
    section: usize,
    field: &'static str,
    value: f64,
    min_exclusive: f64,
    max: f64,
) -> Result<(), ConfigError> {
    if !value.is_finite() || value <= min_exclusive || value > max {
        return Err(ConfigError::HoleSectionValue {
            section,
            field,
            value,
            min: min_exclusive,
            max,
        });
    }
    Ok(())
}

/// Check a survey on its own: every station's values, MD strictly increasing, every interval's
/// dogleg severity at most [`MAX_DOGLEG_DEG_PER_30M`] (including the one from the implied
/// vertical tie-on at MD 0 to a first station below it). The first error wins.
pub fn validate_survey(stations: &[Station]) -> Result<(), ConfigError> {
    const TIE_ON: Station = [0.0, 0.0, 0.0];
    for (i, s) in stations.iter().enumerate() {
        station_value(i, "md_m", s[0], 0.0, MAX_MD_M, true)?;
        station_value(i, "inc_deg", s[1], 0.0, 180.0, true)?;
        station_value(i, "azi_deg", s[2], 0.0, 360.0, false)?;
        // The first interval is from the implied vertical tie-on at MD 0, if the first
        // station is deeper.
        let prev = match i {
            0 if s[0] > 0.0 => Some(&TIE_ON),
            0 => None,
            _ => Some(&stations[i - 1]),
        };
        if let Some(prev) = prev {
            if s[0] <= prev[0] {
                return Err(ConfigError::SurveyMdNotIncreasing {
                    station: i,
                    md_m: s[0],
                    previous_md_m: prev[0],
                });
            }
            let dls = dogleg_severity_deg_per_30m(prev, s);
            if dls > MAX_DOGLEG_DEG_PER_30M {
                return Err(ConfigError::DoglegTooSevere {
                    station: i,
                    from_md_m: prev[0],
                    to_md_m: s[0],
                    dls_deg_per_30m: dls,
                    limit_deg_per_30m: MAX_DOGLEG_DEG_PER_30M,
                });
            }
        }
    }
    Ok(())
}

impl Config {
    /// The measured depth of the bit when the string hangs from the rig floor: the string
    /// length, m.
    pub fn bit_md_m(&self) -> f64 {
        self.string_length_m()
    }

    /// The hole section at measured depth `md_m`: its index in `well.hole` (`None` below the
    /// last listed one, i.e. the default open hole), inner diameter (mm), friction factor and
    /// whether it is cased. A depth on a shoe belongs to the section above.
    pub fn hole_at_md(&self, md_m: f64) -> (Option<usize>, f64, f64, bool) {
        match self.well.hole.iter().position(|h| md_m <= h.bottom_md_m) {
            Some(j) => {
                let h = &self.well.hole[j];
                (
                    Some(j),
                    h.inner_diameter_mm,
                    h.friction.unwrap_or(self.contact.friction),
                    h.kind.is_cased(),
                )
            }
            None => (
                None,
                self.well
                    .hole_diameter_mm
                    .unwrap_or(self.bit_rock.bit_diameter_mm),
                self.contact.friction,
                false,
            ),
        }
    }

    /// The `[well]` survey and hole checks; called by [`Config::validate`] after the string's
    /// own checks (it needs the string's length and contact diameters).
    pub fn validate_well(&self) -> Result<(), ConfigError> {
        let w = &self.well;
        if w.survey_file.is_some() {
            return Err(ConfigError::SurveyFileNotLoaded);
        }
        validate_survey(&w.survey)?;
        let bit_md = self.bit_md_m();
        if let Some(last) = w.survey.last()
            && last[0] < bit_md
        {
            return Err(ConfigError::SurveyEndsAboveBit {
                last_md_m: last[0],
                bit_md_m: bit_md,
            });
        }

        let mut previous = 0.0;
        for (j, h) in w.hole.iter().enumerate() {
            hole_value(j, "bottom_md_m", h.bottom_md_m, 0.0, MAX_MD_M)?;
            hole_value(j, "inner_diameter_mm", h.inner_diameter_mm, 0.0, 2000.0)?;
            if let Some(mu) = h.friction
                && (!mu.is_finite() || !(0.0..=2.0).contains(&mu))
            {
                return Err(ConfigError::HoleSectionValue {
                    section: j,
                    field: "friction",
                    value: mu,
                    min: 0.0,
                    max: 2.0,
                });
            }
            if h.bottom_md_m <= previous {
                return Err(ConfigError::HoleSectionsUnsorted {
                    section: j,
                    bottom_md_m: h.bottom_md_m,
                    previous_bottom_md_m: previous,
                });
            }
            previous = h.bottom_md_m;
        }
        if w.hole.is_empty() {
            return Ok(());
        }
        if let Some(i) = self
            .string
            .sections
            .iter()
            .position(|s| s.hole_diameter_mm.is_some())
        {
            return Err(ConfigError::HoleDiameterWithHoleList { section: i });
        }

        // Every component has passed through every hole section above its bottom end on the way
        // in (and the pipe sweeps of `tnd` move it there), so it must fit each of them: the
        // string's contact diameter strictly inside (as the kernel's wall needs clearance), the
        // bit through every section it has left behind and any cased one it is in.
        let mut bottom = 0.0;
        for (i, s) in self.string.sections.iter().enumerate() {
            bottom += s.length_m;
            let mut top_j = 0.0;
            for (j, h) in w.hole.iter().enumerate() {
                if top_j >= bottom {
                    break;
                }
                let id = h.inner_diameter_mm;
                if s.kind == SectionKind::Bit {
                    let passed = h.bottom_md_m < bottom || h.kind.is_cased();
                    let bit = s.od_mm.max(self.bit_rock.bit_diameter_mm);
                    if passed && id < bit {
                        return Err(ConfigError::HoleSectionTooSmall {
                            hole_section: j,
                            string_section: i,
                            inner_diameter_mm: id,
                            component_mm: bit,
                        });
                    }
                } else {
                    let contact = s.contact_diameter_mm.unwrap_or(s.od_mm);
                    if id <= contact {
                        return Err(ConfigError::HoleSectionTooSmall {
                            hole_section: j,
                            string_section: i,
                            inner_diameter_mm: id,
                            component_mm: contact,
                        });
                    }
                }
                top_j = h.bottom_md_m;
            }
        }
        Ok(())
    }
}

/// The survey list type of `well.survey`.
pub type Survey = Vec<Station, MAX_STATIONS>;
/// The hole list type of `well.hole`.
pub type HoleList = Vec<HoleSection, MAX_HOLE_SECTIONS>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dogleg_is_exact_for_small_and_large_angles() {
        let d = core::f64::consts::PI / 180.0;
        let t1 = tangent(30.0 * d, 40.0 * d);
        // A 1e-9 rad change in inclination is a 1e-9 rad dogleg.
        let t2 = tangent(30.0 * d + 1e-9, 40.0 * d);
        let b = dogleg_rad(&t1, &t2);
        assert!((b - 1e-9).abs() < 1e-15, "{b}");
        // Pure azimuth change at 90° inclination: β = Δa.
        let b = dogleg_rad(&tangent(90.0 * d, 10.0 * d), &tangent(90.0 * d, 70.0 * d));
        assert!((b - 60.0 * d).abs() < 1e-14);
        // 3°/30 m over 30 m.
        let dls = dogleg_severity_deg_per_30m(&[1500.0, 0.0, 0.0], &[1530.0, 3.0, 0.0]);
        assert!((dls - 3.0).abs() < 1e-12);
    }

    /// The largest configuration the schema can hold: every list full, every name 32 bytes,
    /// every optional set.
    fn largest() -> Config {
        let mut c = Config::default();
        let proto = c.string.sections[3].clone();
        c.string.sections.clear();
        for i in 0..crate::config::MAX_SECTIONS {
            let mut s = proto.clone();
            s.name.clear();
            for _ in 0..crate::config::MAX_NAME {
                let _ = s.name.push('x');
            }
            s.length_m = 10.0;
            s.contact_diameter_mm = Some(230.0);
            s.hole_diameter_mm = None;
            s.eccentricity_mm = 1.0;
            s.linear_mass_kg_m = Some(300.0);
            if i + 1 == crate::config::MAX_SECTIONS {
                s.kind = SectionKind::Bit;
                s.od_mm = 333.4;
                s.id_mm = 0.0;
                s.contact_diameter_mm = None;
            }
            let _ = c.string.sections.push(s);
        }
        for k in 0..MAX_STATIONS {
            let _ = c
                .well
                .survey
                .push([k as f64 * 10.0 + 0.123, 0.1 * (k % 7) as f64, 12.5]);
        }
        for j in 0..MAX_HOLE_SECTIONS {
            let _ = c.well.hole.push(HoleSection {
                kind: HoleKind::Casing,
                bottom_md_m: 10.0 * (j + 1) as f64,
                inner_diameter_mm: 400.0,
                friction: Some(0.2),
            });
        }
        c.well.hole_diameter_mm = Some(340.0);
        c
    }

    #[test]
    fn largest_config_fits_the_blob_and_round_trips() {
        let c = largest();
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.well.survey.len(), MAX_STATIONS);
        let mut buf = [0u8; crate::config::CONFIG_BLOB_MAX];
        let n = postcard::to_slice(&c, &mut buf).unwrap().len();
        let back: Config = postcard::from_bytes(&buf[..n]).unwrap();
        assert_eq!(back, c);
        assert!(c.hash64().is_some());
        assert_eq!(back.hash64(), c.hash64());
        // The same config without its survey hashes differently.
        let mut d = c.clone();
        d.well.survey.clear();
        assert_ne!(d.hash64(), c.hash64());
        // A margin for schema growth: the largest config takes less than 2/3 of the bound.
        assert!(n < crate::config::CONFIG_BLOB_MAX * 2 / 3, "{n} bytes");
        let msg = crate::wire::ConfigMsg::new(1, &buf[..n]).unwrap();
        assert!(msg.is_intact());
        assert_eq!(postcard::from_bytes::<Config>(msg.bytes()).unwrap(), c);
    }

    #[test]
    fn hole_at_md_without_and_with_a_list() {
        let mut c = Config::default();
        assert_eq!(c.hole_at_md(100.0), (None, 333.4, 0.25, false));
        c.well
            .hole
            .push(HoleSection {
                kind: HoleKind::Casing,
                bottom_md_m: 1500.0,
                inner_diameter_mm: 381.3,
                friction: Some(0.2),
            })
            .unwrap();
        assert_eq!(c.hole_at_md(0.0), (Some(0), 381.3, 0.2, true));
        assert_eq!(c.hole_at_md(1500.0), (Some(0), 381.3, 0.2, true));
        assert_eq!(c.hole_at_md(1500.001), (None, 333.4, 0.25, false));
        assert_eq!(c.validate(), Ok(()));
    }
}

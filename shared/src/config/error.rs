//! [`ConfigError`]: which key, which value, what was allowed; and [`Key`], the TOML path of the
//! offending key.

/// A configuration error: which key, which value, what was allowed. Each invalid setting has its
/// own variant so that callers (and tests) can tell them apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConfigError {
    /// A number is NaN or infinite.
    NonFinite {
        /// TOML key.
        key: Key,
        /// The value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A number is outside its allowed range `[min, max]`.
    OutOfRange {
        /// TOML key.
        key: Key,
        /// The value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A section's inner diameter is not smaller than its outer diameter.
    IdNotLessThanOd {
        /// Section index (0 = top).
        section: usize,
        /// ID, mm.
        id_mm: f64,
        /// OD, mm.
        od_mm: f64,
    },
    /// The hole is not larger than a component's contact diameter.
    HoleTooSmall {
        /// Section index.
        section: usize,
        /// Hole diameter, mm.
        hole_mm: f64,
        /// Component contact diameter, mm.
        component_mm: f64,
    },
    /// Newmark parameters outside unconditional stability (γ ≥ ½, β ≥ ¼(½+γ)²).
    UnstableNewmark {
        /// γ.
        gamma: f64,
        /// β.
        beta: f64,
        /// Smallest stable β for this γ.
        beta_min: f64,
    },
    /// Fewer elements than sections (every section needs at least one).
    TooFewElements {
        /// Configured elements.
        elements: u32,
        /// Number of sections.
        sections: usize,
    },
    /// The element count is not one this kernel was built for.
    ElementsMismatch {
        /// Configured elements.
        configured: u32,
        /// Compiled size.
        compiled: usize,
    },
    /// The string needs at least one section, and its last section must be the bit.
    NoBit,
    /// A bit section above the last section.
    BitNotLast {
        /// Section index.
        section: usize,
    },
    /// `preset = "custom"` timing exceeds the period.
    ToolTimingExceedsPeriod {
        /// t_a + t_f + t_t, s.
        busy_s: f64,
        /// 1/f, s.
        period_s: f64,
    },
    /// A setting that does not combine with `bit_rock.law = "depth_of_cut"` (the law is the
    /// axial boundary: `bit_rock.axial_model` must be `"rock_spring"`, and it makes its own axial
    /// excitation: `operation.wob_amplitude_kn` must be 0).
    NotWithDepthOfCut {
        /// TOML key.
        key: Key,
        /// The value (0 for a non-numeric setting).
        value: f64,
    },
    /// μ_s < μ_c.
    StaticBelowDynamic {
        /// μ_s.
        mu_s: f64,
        /// μ_c.
        mu_c: f64,
    },
    /// A survey station's value is not a number or outside its range (`md_m` 0 ..= 20000,
    /// `inc_deg` 0 ..= 180, `azi_deg` 0 ..< 360).
    SurveyStation {
        /// Station index in `well.survey` (0 = first).
        station: usize,
        /// `md_m`, `inc_deg` or `azi_deg`.
        field: &'static str,
        /// The value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Upper bound (exclusive for `azi_deg`).
        max: f64,
    },
    /// A survey station is not deeper than the one before it.
    SurveyMdNotIncreasing {
        /// Station index.
        station: usize,
        /// Its measured depth, m.
        md_m: f64,
        /// The previous station's measured depth, m.
        previous_md_m: f64,
    },
    /// A survey interval bends more than the dogleg-severity limit.
    DoglegTooSevere {
        /// Index of the interval's lower station.
        station: usize,
        /// MD of the interval's upper station, m.
        from_md_m: f64,
        /// MD of the interval's lower station, m.
        to_md_m: f64,
        /// Dogleg severity, °/30 m.
        dls_deg_per_30m: f64,
        /// The limit, °/30 m.
        limit_deg_per_30m: f64,
    },
    /// The survey ends above the bit (the string is longer than the surveyed hole).
    SurveyEndsAboveBit {
        /// MD of the last station, m.
        last_md_m: f64,
        /// MD of the bit (the string length), m.
        bit_md_m: f64,
    },
    /// A hole section's value is not a number or outside its range.
    HoleSectionValue {
        /// Index in `well.hole`.
        section: usize,
        /// `bottom_md_m`, `inner_diameter_mm` or `friction`.
        field: &'static str,
        /// The value.
        value: f64,
        /// Lower bound (exclusive, except 0 for `friction`).
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// Hole sections not listed top to bottom (a bottom not below the previous one's).
    HoleSectionsUnsorted {
        /// Index in `well.hole`.
        section: usize,
        /// Its `bottom_md_m`.
        bottom_md_m: f64,
        /// The previous section's `bottom_md_m` (0 for the first).
        previous_bottom_md_m: f64,
    },
    /// A string component does not fit a hole section it passes through.
    HoleSectionTooSmall {
        /// Index in `well.hole`.
        hole_section: usize,
        /// Index in `string.sections`.
        string_section: usize,
        /// The hole section's inner diameter, mm.
        inner_diameter_mm: f64,
        /// The component's contact diameter (the bit: its diameter), mm.
        component_mm: f64,
    },
    /// More survey stations than a well path holds (only through the API: the config's list
    /// has that capacity).
    TooManyStations {
        /// Stations given.
        stations: usize,
        /// Capacity.
        max: usize,
    },
    /// `well.survey_file` is set: the host must load it into `well.survey` first.
    SurveyFileNotLoaded,
    /// A string section sets `hole_diameter_mm` while `well.hole` lists hole sections.
    HoleDiameterWithHoleList {
        /// Index in `string.sections`.
        section: usize,
    },
}

/// A configuration key: a static TOML path, optionally inside a section of the string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The key path, e.g. `"sim.dt_s"` or, for a section field, `"od_mm"`.
    pub path: &'static str,
    /// For `string.sections[i].<path>`: the section index.
    pub section: Option<usize>,
}

impl Key {
    pub(super) const fn top(path: &'static str) -> Self {
        Self {
            path,
            section: None,
        }
    }
    pub(super) const fn sec(section: usize, path: &'static str) -> Self {
        Self {
            path,
            section: Some(section),
        }
    }
}

impl core::fmt::Display for Key {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.section {
            Some(i) => write!(f, "string.sections[{i}].{}", self.path),
            None => f.write_str(self.path),
        }
    }
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            ConfigError::NonFinite {
                key,
                value,
                min,
                max,
            } => {
                write!(
                    f,
                    "{key} = {value} is not a finite number (allowed {min} ..= {max})"
                )
            }
            ConfigError::OutOfRange {
                key,
                value,
                min,
                max,
            } => {
                write!(
                    f,
                    "{key} = {value} is out of range (allowed {min} ..= {max})"
                )
            }
            ConfigError::IdNotLessThanOd {
                section,
                id_mm,
                od_mm,
            } => write!(
                f,
                "string.sections[{section}].id_mm = {id_mm} must be smaller than od_mm = {od_mm}"
            ),
            ConfigError::HoleTooSmall {
                section,
                hole_mm,
                component_mm,
            } => write!(
                f,
                "string.sections[{section}]: hole diameter {hole_mm} mm must exceed the component's contact diameter {component_mm} mm"
            ),
            ConfigError::UnstableNewmark {
                gamma,
                beta,
                beta_min,
            } => write!(
                f,
                "sim.newmark_beta = {beta} with sim.newmark_gamma = {gamma} is not unconditionally stable (need gamma >= 0.5 and beta >= {beta_min})"
            ),
            ConfigError::TooFewElements { elements, sections } => write!(
                f,
                "sim.elements = {elements} is fewer than the {sections} sections (each needs at least one element)"
            ),
            ConfigError::ElementsMismatch {
                configured,
                compiled,
            } => write!(
                f,
                "sim.elements = {configured} does not match this kernel's compiled size {compiled}"
            ),
            ConfigError::NoBit => {
                f.write_str("string.sections: the last section must be the bit (kind = \"bit\")")
            }
            ConfigError::BitNotLast { section } => write!(
                f,
                "string.sections[{section}].kind = \"bit\" but the bit must be the last section"
            ),
            ConfigError::ToolTimingExceedsPeriod { busy_s, period_s } => write!(
                f,
                "tool: axial_contact_s + fluid_transit_s + torsional_contact_s = {busy_s} s exceeds the period 1/frequency_hz = {period_s} s"
            ),
            ConfigError::NotWithDepthOfCut { key, value } => {
                if key.path == "bit_rock.axial_model" {
                    write!(
                        f,
                        "{key} = \"force\" does not combine with bit_rock.law = \"depth_of_cut\" (the law is the axial boundary; use \"rock_spring\")"
                    )
                } else {
                    write!(
                        f,
                        "{key} = {value} must be 0 with bit_rock.law = \"depth_of_cut\" (the law makes its own axial excitation)"
                    )
                }
            }
            ConfigError::StaticBelowDynamic { mu_s, mu_c } => {
                write!(
                    f,
                    "bit_rock.mu_s = {mu_s} must not be below bit_rock.mu_c = {mu_c}"
                )
            }
            ConfigError::SurveyStation {
                station,
                field,
                value,
                min,
                max,
            } => {
                let what = match field {
                    "md_m" => "measured depth",
                    "inc_deg" => "inclination",
                    _ => "azimuth",
                };
                write!(
                    f,
                    "well.survey[{station}]: {what} {field} = {value} is out of range "
                )?;
                if field == "azi_deg" {
                    write!(f, "(allowed {min} ..< {max}; north is 0)")
                } else {
                    write!(f, "(allowed {min} ..= {max})")
                }
            }
            ConfigError::SurveyMdNotIncreasing {
                station,
                md_m,
                previous_md_m,
            } => write!(
                f,
                "well.survey[{station}]: md_m = {md_m} is not deeper than the station above it (md_m = {previous_md_m}); stations must be listed top to bottom with increasing measured depth"
            ),
            ConfigError::DoglegTooSevere {
                station,
                from_md_m,
                to_md_m,
                dls_deg_per_30m,
                limit_deg_per_30m,
            } => write!(
                f,
                "well.survey[{station}]: the interval {from_md_m} m -> {to_md_m} m bends {dls_deg_per_30m:.2} deg/30 m, above the dogleg-severity limit of {limit_deg_per_30m} deg/30 m (check for swapped columns, radians read as degrees or a missing station)"
            ),
            ConfigError::SurveyEndsAboveBit {
                last_md_m,
                bit_md_m,
            } => write!(
                f,
                "well.survey: the last station is at md_m = {last_md_m}, above the bit at {bit_md_m} m (the string length); the survey must reach the bit"
            ),
            ConfigError::HoleSectionValue {
                section,
                field,
                value,
                min,
                max,
            } => {
                if field == "friction" {
                    write!(
                        f,
                        "well.hole[{section}].friction = {value} is out of range (allowed {min} ..= {max})"
                    )
                } else {
                    write!(
                        f,
                        "well.hole[{section}].{field} = {value} is out of range (allowed above {min}, up to {max})"
                    )
                }
            }
            ConfigError::HoleSectionsUnsorted {
                section,
                bottom_md_m,
                previous_bottom_md_m,
            } => write!(
                f,
                "well.hole[{section}].bottom_md_m = {bottom_md_m} is not below the previous section's bottom ({previous_bottom_md_m} m); list hole sections top to bottom, each from the previous bottom to its own, without overlap"
            ),
            ConfigError::HoleSectionTooSmall {
                hole_section,
                string_section,
                inner_diameter_mm,
                component_mm,
            } => write!(
                f,
                "well.hole[{hole_section}]: inner diameter {inner_diameter_mm} mm does not pass string.sections[{string_section}] (contact diameter {component_mm} mm), which runs through it"
            ),
            ConfigError::SurveyFileNotLoaded => f.write_str(
                "well.survey_file is set but was not loaded into well.survey (only a host reading the config file can load it)",
            ),
            ConfigError::TooManyStations { stations, max } => write!(
                f,
                "well.survey: {stations} stations, more than the {max} a well path holds"
            ),
            ConfigError::HoleDiameterWithHoleList { section } => write!(
                f,
                "string.sections[{section}].hole_diameter_mm cannot be combined with a [[well.hole]] list (the list gives the hole by depth; set the diameter there)"
            ),
        }
    }
}

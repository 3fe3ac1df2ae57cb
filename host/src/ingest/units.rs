//! Unit strings as rig feeds and CSV headers spell them, resolved to a quantity kind and a factor
//! to SI.
//!
//! Every channel is converted exactly once, at ingest: `si = raw * unit.factor`. The factors come
//! from [`drilltwin_shared::units`] (the only place unit constants live); this module only knows
//! how the outside world *spells* them.
//!
//! Spelling is tolerant: matching is case-insensitive and ignores white space and the separators
//! `.`, `·`, `*`, `-`, `_` (so `kN.m`, `kNm`, `KNM`, `kN·m` are one unit) and `³`/`^3` are read as
//! `3`. Note the WITS spellings: `KDN` is kilo-**deca**-newton (10 kN), `KFLB` is kft·lbf, `L/M`
//! is litres per minute, `F` is feet.

use drilltwin_shared::units as u;
use thiserror::Error;

/// The physical quantity a unit measures (and so which SI unit its factor converts to).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Force, SI unit N.
    Force,
    /// Torque, SI unit N·m.
    Torque,
    /// Angular speed, SI unit rad/s.
    AngularSpeed,
    /// Pressure, SI unit Pa.
    Pressure,
    /// Volumetric flow rate, SI unit m³/s.
    Flow,
    /// Linear speed (rate of penetration), SI unit m/s.
    Velocity,
    /// Length / depth, SI unit m.
    Length,
    /// Time, SI unit s.
    Time,
    /// Plane angle (survey inclination, azimuth), SI unit rad.
    Angle,
    /// A pure number (flags such as tool on/off); factor 1.
    Dimensionless,
}

impl Quantity {
    /// The SI unit this quantity is expressed in after conversion.
    pub const fn si_unit(self) -> &'static str {
        match self {
            Quantity::Force => "N",
            Quantity::Torque => "N.m",
            Quantity::AngularSpeed => "rad/s",
            Quantity::Pressure => "Pa",
            Quantity::Flow => "m3/s",
            Quantity::Velocity => "m/s",
            Quantity::Length => "m",
            Quantity::Time => "s",
            Quantity::Angle => "rad",
            Quantity::Dimensionless => "1",
        }
    }
}

impl core::fmt::Display for Quantity {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Quantity::Force => "force",
            Quantity::Torque => "torque",
            Quantity::AngularSpeed => "angular speed",
            Quantity::Pressure => "pressure",
            Quantity::Flow => "flow rate",
            Quantity::Velocity => "velocity",
            Quantity::Length => "length",
            Quantity::Time => "time",
            Quantity::Angle => "angle",
            Quantity::Dimensionless => "dimensionless",
        };
        f.write_str(s)
    }
}

/// A resolved unit: what it measures and how to get to SI (`si = raw * factor`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// The quantity measured.
    pub quantity: Quantity,
    /// Multiply a raw value by this to get SI.
    pub factor: f64,
    /// Canonical spelling (for messages and writers), e.g. `"kN.m"`.
    pub canonical: &'static str,
}

impl Unit {
    /// Raw value in this unit → SI.
    #[inline]
    pub fn to_si(self, raw: f64) -> f64 {
        raw * self.factor
    }
    /// SI value → this unit.
    #[inline]
    pub fn from_si(self, si: f64) -> f64 {
        si / self.factor
    }
}

/// A unit string that could not be used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UnitError {
    /// The string names no unit this module knows.
    #[error("unknown unit `{unit}`")]
    Unknown {
        /// The unit string as given.
        unit: String,
    },
    /// The unit is known but measures another quantity than the channel needs.
    #[error("unit `{unit}` measures {found}, expected {expected}")]
    WrongQuantity {
        /// The unit string as given.
        unit: String,
        /// The quantity the channel needs.
        expected: Quantity,
        /// The quantity the unit measures.
        found: Quantity,
    },
}

/// (normalised spelling, quantity, factor, canonical spelling). Normalised = lower case with the
/// separators removed, see [`normalise`].
const TABLE: &[(&str, Quantity, f64, &str)] = &[
    // Force.
    ("n", Quantity::Force, 1.0, "N"),
    ("kn", Quantity::Force, u::KN, "kN"),
    ("kdn", Quantity::Force, u::KDN, "kdaN"),
    ("kdan", Quantity::Force, u::KDN, "kdaN"),
    ("klbf", Quantity::Force, u::KLBF, "klbf"),
    ("klb", Quantity::Force, u::KLBF, "klbf"),
    ("kip", Quantity::Force, u::KLBF, "klbf"),
    ("kips", Quantity::Force, u::KLBF, "klbf"),
    ("lbf", Quantity::Force, u::LBF, "lbf"),
    ("kkgf", Quantity::Force, u::KKGF, "kkgf"),
    ("tf", Quantity::Force, u::KKGF, "kkgf"),
    // Metric tonne(-force), as European rigs log hook load and WOB: 1 t = 1000 kgf.
    ("t", Quantity::Force, u::KKGF, "kkgf"),
    ("tonne", Quantity::Force, u::KKGF, "kkgf"),
    ("tonnes", Quantity::Force, u::KKGF, "kkgf"),
    // Torque.
    ("nm", Quantity::Torque, 1.0, "N.m"),
    ("knm", Quantity::Torque, u::KNM, "kN.m"),
    ("kftlbf", Quantity::Torque, u::KFT_LBF, "kft.lbf"),
    ("kftlb", Quantity::Torque, u::KFT_LBF, "kft.lbf"),
    ("kflb", Quantity::Torque, u::KFT_LBF, "kft.lbf"),
    ("klbfft", Quantity::Torque, u::KFT_LBF, "kft.lbf"),
    ("ftlbf", Quantity::Torque, u::FT_LBF, "ft.lbf"),
    ("ftlb", Quantity::Torque, u::FT_LBF, "ft.lbf"),
    ("lbfft", Quantity::Torque, u::FT_LBF, "ft.lbf"),
    // Angular speed (factor = rad/s per rpm).
    (
        "rpm",
        Quantity::AngularSpeed,
        core::f64::consts::PI / 30.0,
        "rpm",
    ),
    (
        "rev/min",
        Quantity::AngularSpeed,
        core::f64::consts::PI / 30.0,
        "rpm",
    ),
    (
        "r/min",
        Quantity::AngularSpeed,
        core::f64::consts::PI / 30.0,
        "rpm",
    ),
    ("rad/s", Quantity::AngularSpeed, 1.0, "rad/s"),
    // Pressure.
    ("pa", Quantity::Pressure, 1.0, "Pa"),
    ("kpa", Quantity::Pressure, u::KPA, "kPa"),
    ("mpa", Quantity::Pressure, u::MPA, "MPa"),
    ("psi", Quantity::Pressure, u::PSI, "psi"),
    ("bar", Quantity::Pressure, u::BAR, "bar"),
    // Flow.
    ("l/min", Quantity::Flow, u::L_MIN, "L/min"),
    ("l/m", Quantity::Flow, u::L_MIN, "L/min"),
    ("lpm", Quantity::Flow, u::L_MIN, "L/min"),
    ("m3/s", Quantity::Flow, u::M3_S, "m3/s"),
    ("gpm", Quantity::Flow, u::GPM, "gpm"),
    // WITSML unit dictionary spellings.
    ("galus/min", Quantity::Flow, u::GPM, "gpm"),
    ("gal[us]/min", Quantity::Flow, u::GPM, "gpm"),
    ("m3/min", Quantity::Flow, 1000.0 * u::L_MIN, "m3/min"),
    ("gal/min", Quantity::Flow, u::GPM, "gpm"),
    ("usgpm", Quantity::Flow, u::GPM, "gpm"),
    // Velocity (rate of penetration).
    ("m/h", Quantity::Velocity, u::M_H, "m/h"),
    ("m/hr", Quantity::Velocity, u::M_H, "m/h"),
    ("ft/h", Quantity::Velocity, u::FT_H, "ft/h"),
    ("ft/hr", Quantity::Velocity, u::FT_H, "ft/h"),
    ("f/h", Quantity::Velocity, u::FT_H, "ft/h"),
    ("f/hr", Quantity::Velocity, u::FT_H, "ft/h"),
    ("fph", Quantity::Velocity, u::FT_H, "ft/h"),
    ("m/s", Quantity::Velocity, 1.0, "m/s"),
    // Length.
    ("m", Quantity::Length, 1.0, "m"),
    ("ft", Quantity::Length, u::FT, "ft"),
    ("f", Quantity::Length, u::FT, "ft"),
    // Time.
    ("s", Quantity::Time, 1.0, "s"),
    ("sec", Quantity::Time, 1.0, "s"),
    ("ms", Quantity::Time, 1e-3, "ms"),
    ("min", Quantity::Time, 60.0, "min"),
    ("h", Quantity::Time, 3600.0, "h"),
    ("hr", Quantity::Time, 3600.0, "h"),
    // Angle (survey files).
    ("deg", Quantity::Angle, u::DEG, "deg"),
    ("degree", Quantity::Angle, u::DEG, "deg"),
    ("degrees", Quantity::Angle, u::DEG, "deg"),
    ("°", Quantity::Angle, u::DEG, "deg"),
    ("rad", Quantity::Angle, 1.0, "rad"),
    // Dimensionless.
    ("1", Quantity::Dimensionless, 1.0, "1"),
    ("-", Quantity::Dimensionless, 1.0, "1"),
    ("", Quantity::Dimensionless, 1.0, "1"),
];

/// Lower-case, drop white space and the separators `. · * - _`, read `³` / `^3` as `3`. A string
/// made only of separators (e.g. `-`) is kept as is so it can mean "dimensionless".
fn normalise(s: &str) -> String {
    let t = s.trim();
    let mut out = String::with_capacity(t.len());
    for c in t.chars() {
        match c {
            '.' | '·' | '*' | '-' | '_' | '^' => {}
            '³' => out.push('3'),
            c if c.is_whitespace() => {}
            c => out.extend(c.to_lowercase()),
        }
    }
    if out.is_empty() && !t.is_empty() {
        return t.to_string();
    }
    out
}

/// Parse a unit string (see the module docs for the spellings accepted).
///
/// An empty string is [`Quantity::Dimensionless`].
pub fn parse_unit(s: &str) -> Result<Unit, UnitError> {
    let key = normalise(s);
    TABLE
        .iter()
        .find(|(k, ..)| *k == key)
        .map(|&(_, quantity, factor, canonical)| Unit {
            quantity,
            factor,
            canonical,
        })
        .ok_or_else(|| UnitError::Unknown {
            unit: s.to_string(),
        })
}

/// Parse a unit string and require it to measure `expected`.
pub fn parse_unit_for(s: &str, expected: Quantity) -> Result<Unit, UnitError> {
    let unit = parse_unit(s)?;
    if unit.quantity != expected {
        return Err(UnitError::WrongQuantity {
            unit: s.to_string(),
            expected,
            found: unit.quantity,
        });
    }
    Ok(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si(s: &str, raw: f64) -> (Quantity, f64) {
        let unit = parse_unit(s).unwrap_or_else(|e| panic!("{e}"));
        (unit.quantity, unit.to_si(raw))
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn force_spellings() {
        for s in ["N", "n", " N "] {
            assert_eq!(si(s, 1.0), (Quantity::Force, 1.0));
        }
        for s in ["kN", "KN", "kn"] {
            assert_eq!(si(s, 2.0), (Quantity::Force, 2000.0));
        }
        // KDN is kilo-DECA-newton: 10 kN.
        for s in ["KDN", "kdN", "kdaN"] {
            assert_eq!(si(s, 1.0), (Quantity::Force, 10_000.0));
        }
        for s in ["klbf", "KLB", "kip"] {
            let (q, v) = si(s, 1.0);
            assert_eq!(q, Quantity::Force);
            assert!(close(v, 4_448.221_615_260_5), "{s}: {v}");
        }
        let (q, v) = si("kkgf", 1.0);
        assert_eq!(q, Quantity::Force);
        assert!(close(v, 9_806.65));
    }

    #[test]
    fn torque_spellings() {
        for s in ["kN.m", "kNm", "KNM", "kN·m", "kN*m", "kN-m", "kn m"] {
            assert_eq!(si(s, 1.5), (Quantity::Torque, 1500.0), "{s}");
        }
        for s in ["kft.lbf", "kftlbf", "KFLB", "kft·lbf", "KFT-LB"] {
            let (q, v) = si(s, 1.0);
            assert_eq!(q, Quantity::Torque, "{s}");
            assert!(close(v, 1_355.817_948_331_4), "{s}: {v}");
        }
        for s in ["N.m", "Nm", "N·m"] {
            assert_eq!(si(s, 7.0), (Quantity::Torque, 7.0), "{s}");
        }
    }

    #[test]
    fn speed_pressure_flow_rate_depth() {
        let (q, v) = si("RPM", 60.0);
        assert_eq!(q, Quantity::AngularSpeed);
        assert!(close(v, 2.0 * core::f64::consts::PI));
        assert_eq!(si("rad/s", 3.0), (Quantity::AngularSpeed, 3.0));

        assert_eq!(si("kPa", 2.0), (Quantity::Pressure, 2000.0));
        assert_eq!(si("KPA", 2.0), (Quantity::Pressure, 2000.0));
        assert_eq!(si("bar", 2.0), (Quantity::Pressure, 2.0e5));
        let (q, v) = si("psi", 1.0);
        assert_eq!(q, Quantity::Pressure);
        assert!(close(v, 6_894.757_293_168));

        for s in ["L/min", "L/M", "l/min", "LPM"] {
            let (q, v) = si(s, 60.0);
            assert_eq!(q, Quantity::Flow, "{s}");
            assert!(close(v, 1.0e-3), "{s}: {v}");
        }
        for s in ["m3/s", "m³/s", "m^3/s", "M3/S"] {
            assert_eq!(si(s, 0.5), (Quantity::Flow, 0.5), "{s}");
        }
        let (q, v) = si("gpm", 1.0);
        assert_eq!(q, Quantity::Flow);
        assert!(close(v, 3.785_411_784e-3 / 60.0));

        for s in ["m/h", "M/HR", "m/hr"] {
            let (q, v) = si(s, 36.0);
            assert_eq!(q, Quantity::Velocity, "{s}");
            assert!(close(v, 0.01), "{s}: {v}");
        }
        for s in ["ft/h", "F/HR", "ft/hr"] {
            let (q, v) = si(s, 3600.0);
            assert_eq!(q, Quantity::Velocity, "{s}");
            assert!(close(v, 0.3048), "{s}: {v}");
        }

        assert_eq!(si("m", 12.0), (Quantity::Length, 12.0));
        assert_eq!(si("M", 12.0), (Quantity::Length, 12.0));
        for s in ["ft", "F", "FT"] {
            let (q, v) = si(s, 10.0);
            assert_eq!(q, Quantity::Length, "{s}");
            assert!(close(v, 3.048), "{s}: {v}");
        }
        for s in ["deg", "DEG", "degrees", "°"] {
            let (q, v) = si(s, 180.0);
            assert_eq!(q, Quantity::Angle, "{s}");
            assert!(close(v, core::f64::consts::PI), "{s}: {v}");
        }
        assert_eq!(si("rad", 1.5), (Quantity::Angle, 1.5));
        assert_eq!(si("", 1.0), (Quantity::Dimensionless, 1.0));
        assert_eq!(si("-", 1.0), (Quantity::Dimensionless, 1.0));
    }

    #[test]
    fn errors_name_the_unit() {
        let e = parse_unit("furlong/fortnight").unwrap_err();
        assert_eq!(e.to_string(), "unknown unit `furlong/fortnight`");
        let e = parse_unit_for("kPa", Quantity::Force).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unit `kPa` measures pressure, expected force"
        );
        assert!(parse_unit_for("KDN", Quantity::Force).is_ok());
    }

    #[test]
    fn from_si_inverts_to_si() {
        for &(k, ..) in TABLE {
            let unit = parse_unit(k).unwrap();
            assert!(close(unit.from_si(unit.to_si(123.456)), 123.456), "{k}");
        }
    }
}

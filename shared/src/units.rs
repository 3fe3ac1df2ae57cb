//! Unit conversions: the one place where oilfield / display units meet SI.
//!
//! The kernel works in SI only (m, kg, s, N, N·m, rad, rad/s). Configuration files, CSV columns and
//! rig feeds use the units named in their keys (`od_mm`, `wob_kn`, `surface_rpm`, `torque_knm`, …).
//! Every conversion between the two goes through the constants and functions here, so that a unit
//! mistake can only be made (and fixed) once.

/// Standard gravity, m/s².
pub const G_STANDARD: f64 = 9.806_65;
/// One millimetre in metres.
pub const MM: f64 = 1.0e-3;
/// One kilonewton in newtons.
pub const KN: f64 = 1.0e3;
/// One kilo-deca-newton (WITS `KDN`) in newtons: 10 kN.
pub const KDN: f64 = 1.0e4;
/// One kilopound-force (klbf) in newtons.
pub const KLBF: f64 = 4_448.221_615_260_5;
/// One tonne-force (kkgf, 1000 kgf) in newtons.
pub const KKGF: f64 = 1_000.0 * G_STANDARD;
/// One kilonewton-metre in newton-metres.
pub const KNM: f64 = 1.0e3;
/// One kilo foot-pound-force (kft·lbf) in newton-metres.
pub const KFT_LBF: f64 = 1_355.817_948_331_4;
/// One foot in metres.
pub const FT: f64 = 0.3048;
/// One gigapascal in pascals.
pub const GPA: f64 = 1.0e9;
/// One kilopascal in pascals.
pub const KPA: f64 = 1.0e3;
/// One psi in pascals.
pub const PSI: f64 = 6_894.757_293_168;
/// One bar in pascals.
pub const BAR: f64 = 1.0e5;
/// One megapascal in pascals.
pub const MPA: f64 = 1.0e6;
/// One pound-force in newtons.
pub const LBF: f64 = KLBF / 1.0e3;
/// One foot-pound-force (ft·lbf) in newton-metres.
pub const FT_LBF: f64 = KFT_LBF / 1.0e3;
/// One cubic metre per second in m³/s (the SI flow unit; named so flow conversions read alike).
pub const M3_S: f64 = 1.0;
/// One g/cm³ in kg/m³.
pub const G_CM3: f64 = 1.0e3;
/// One litre per minute in m³/s.
pub const L_MIN: f64 = 1.0e-3 / 60.0;
/// One US gallon per minute in m³/s.
pub const GPM: f64 = 3.785_411_784e-3 / 60.0;
/// One metre per hour in m/s.
pub const M_H: f64 = 1.0 / 3600.0;
/// One foot per hour in m/s.
pub const FT_H: f64 = FT / 3600.0;

/// One degree (of arc) in radians.
pub const DEG: f64 = core::f64::consts::PI / 180.0;

/// degrees → radians.
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * DEG
}

/// radians → degrees.
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    rad / DEG
}

/// rpm → rad/s.
#[inline]
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * core::f64::consts::PI / 30.0
}

/// rad/s → rpm.
#[inline]
pub fn rad_s_to_rpm(w: f64) -> f64 {
    w * 30.0 / core::f64::consts::PI
}

/// kN → N.
#[inline]
pub fn kn_to_n(kn: f64) -> f64 {
    kn * KN
}

/// N → kN.
#[inline]
pub fn n_to_kn(n: f64) -> f64 {
    n / KN
}

/// kN·m → N·m.
#[inline]
pub fn knm_to_nm(knm: f64) -> f64 {
    knm * KNM
}

/// N·m → kN·m.
#[inline]
pub fn nm_to_knm(nm: f64) -> f64 {
    nm / KNM
}

/// mm → m.
#[inline]
pub fn mm_to_m(mm: f64) -> f64 {
    mm * MM
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert!((rad_s_to_rpm(rpm_to_rad_s(120.0)) - 120.0).abs() < 1e-12);
        assert!((rpm_to_rad_s(120.0) - 12.566_370_614_359_172).abs() < 1e-12);
        assert!((n_to_kn(kn_to_n(140.0)) - 140.0).abs() < 1e-12);
        assert!((nm_to_knm(knm_to_nm(1.6)) - 1.6).abs() < 1e-12);
        // 1 klbf = 4.448 kN, 1 KDN = 10 kN, 1 kft·lbf = 1.356 kN·m.
        assert!((KLBF / KN - 4.448_221_615).abs() < 1e-9);
        assert!((KDN / KN - 10.0).abs() < 1e-12);
        assert!((KFT_LBF / KNM - 1.355_817_948).abs() < 1e-9);
        // 1 bar = 100 kPa = 14.5038 psi.
        assert!((BAR / KPA - 100.0).abs() < 1e-12);
        assert!((BAR / PSI - 14.503_773_773).abs() < 1e-8);
        assert!((LBF - 4.448_221_615_260_5).abs() < 1e-12);
    }
}

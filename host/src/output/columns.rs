//! The one table from a kernel [`Estimate`] (SI) to its display columns (rpm, kN, kN·m): one
//! column per `Estimate` field, its name carrying its display unit, converted once through
//! `drilltwin_shared::units`. `simulate`'s `timeseries.csv`, `drilltwin host --out` (and
//! `run`'s `estimates.csv`) and `drilltwin export --csv` are all written from this table
//! ([`Row`], [`Row::COLUMNS`]), so the same data has the same column name everywhere, and
//! each number is written at the precision of its display unit ([`precision`], [`Row::cells`]).
//!
//! The columns are in the order `export --csv` has always had: the estimate's physics fields,
//! its health, sweeps and stick state, then the estimator's fields (docs/estimation.md),
//! appended when the estimator came so that earlier positions did not move. A new column goes
//! at the end; a name is never reused for other data.

use drilltwin_shared::Estimate;
use drilltwin_shared::units::{BAR, MPA, n_to_kn, nm_to_knm, rad_s_to_rpm};
use drilltwin_shared::wire::ESTIMATE_FIELDS;
use serde::{Deserialize, Serialize};

/// Declares [`Row`] from one list: `column: type = |estimate| display value`, and the
/// `Estimate` field each column shows (checked against `Estimate::FIELD_NAMES` by the tests).
macro_rules! columns {
    ($( $(#[$doc:meta])* $col:ident : $ty:ty = $field:ident, |$e:ident| $value:expr; )*) => {
        /// One estimate in display units: one field per column of `timeseries.csv`,
        /// `drilltwin host --out` and `drilltwin export --csv` (field names are the column
        /// names; a public contract: add columns at the end, never rename).
        #[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
        pub struct Row {
            $( $(#[$doc])* pub $col: $ty, )*
        }

        impl Row {
            /// The column names, in order.
            pub const COLUMNS: [&'static str; ESTIMATE_FIELDS] = [$(stringify!($col)),*];
            /// The `Estimate` field (an entry of `Estimate::FIELD_NAMES`) each column shows.
            pub const SOURCE_FIELDS: [&'static str; ESTIMATE_FIELDS] = [$(stringify!($field)),*];

            /// Convert a kernel estimate (SI) to a display row.
            pub fn from_estimate(e: &Estimate) -> Self {
                Self { $( $col: { let $e = e; $value }, )* }
            }

            /// The row as CSV cells, each number at the precision of its column's display
            /// unit ([`precision`]).
            pub fn cells(&self) -> [String; ESTIMATE_FIELDS] {
                [$( Cell::cell(&self.$col, stringify!($col)) ),*]
            }
        }
    };
}

/// How a column's numbers are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// This many decimals, trailing zeros dropped.
    Decimals(usize),
    /// Scientific with this many significant digits (a quantity that lives near zero: the
    /// solver's residual ratio).
    Significant(usize),
}

/// How a column is written, from the display unit its name ends in: the resolution a reader of
/// the estimates can use, well below the twin's accuracy (0.01 rpm, 1 N, 1 N·m, 1 mm, 1 µs of
/// time) and far short of f64's 17 digits (`119.99999999999999` becomes `120`). Longest suffix
/// first; a column without a known unit keeps 6 decimals.
pub fn precision(column: &str) -> Precision {
    use Precision::{Decimals, Significant};
    const RULES: &[(&str, Precision)] = &[
        ("residual_ratio", Significant(3)),
        ("_rad_s2", Decimals(3)),
        ("_m_s", Decimals(5)),
        ("_rpm", Decimals(2)),
        ("_knm", Decimals(3)),
        ("_kn", Decimals(3)),
        ("_mpa", Decimals(3)),
        ("_rad", Decimals(5)),
        ("_ratio", Decimals(5)),
        ("_s", Decimals(6)),
        ("_m", Decimals(3)),
    ];
    RULES
        .iter()
        .find(|(suffix, _)| column.ends_with(suffix))
        .map_or(Decimals(6), |&(_, p)| p)
}

/// A column value as a CSV cell.
trait Cell {
    fn cell(&self, column: &str) -> String;
}

impl Cell for f64 {
    /// At the column's [`precision`], trailing zeros dropped; `-0` is `0`; NaN stays `NaN`.
    fn cell(&self, column: &str) -> String {
        if !self.is_finite() {
            return self.to_string();
        }
        let s = match precision(column) {
            Precision::Decimals(d) => format!("{:.*}", d, self),
            Precision::Significant(_) if *self == 0.0 => return "0".to_string(),
            Precision::Significant(n) => return format!("{:.*e}", n.saturating_sub(1), self),
        };
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            s.as_str()
        };
        if s == "-0" {
            "0".to_string()
        } else {
            s.to_string()
        }
    }
}

macro_rules! int_cell {
    ($($t:ty),*) => {$(
        impl Cell for $t {
            fn cell(&self, _column: &str) -> String {
                self.to_string()
            }
        }
    )*};
}
int_cell!(u8, u16, u32, u64, i8, i16, i32, i64);

columns! {
    /// Twin time at the end of the step, s (from 0 at the first sample in a live session).
    t_s: f64 = time_s, |e| e.time_s;
    /// Time stamp of the input the step consumed (rig time in a live session), s.
    input_t_s: f64 = input_time_s, |e| e.input_time_s;
    /// Top-drive speed accepted this step, rpm.
    surface_rpm: f64 = surface_speed_rad_s, |e| rad_s_to_rpm(e.surface_speed_rad_s);
    /// Speed at the top of the HWDP, rpm.
    hwdp_top_rpm: f64 = hwdp_top_speed_rad_s, |e| rad_s_to_rpm(e.hwdp_top_speed_rad_s);
    /// Speed at the top of the BHA (first drill collar), rpm.
    bha_top_rpm: f64 = bha_top_speed_rad_s, |e| rad_s_to_rpm(e.bha_top_speed_rad_s);
    /// Bit speed, rpm.
    bit_rpm: f64 = bit_speed_rad_s, |e| rad_s_to_rpm(e.bit_speed_rad_s);
    /// Bit angular acceleration, rad/s².
    bit_angular_accel_rad_s2: f64 = bit_angular_accel_rad_s2, |e| e.bit_angular_accel_rad_s2;
    /// Bit twist relative to the wellhead, rad.
    bit_twist_rad: f64 = bit_twist_rad, |e| e.bit_twist_rad;
    /// Bit–rock torque, kN·m.
    bit_torque_knm: f64 = bit_torque_nm, |e| nm_to_knm(e.bit_torque_nm);
    /// Bit axial force (WOB at the bit), kN.
    bit_force_kn: f64 = bit_force_n, |e| n_to_kn(e.bit_force_n);
    /// Bit axial velocity (positive down), m/s.
    bit_axial_velocity_m_s: f64 = bit_axial_velocity_m_s, |e| e.bit_axial_velocity_m_s;
    /// Computed surface (wellhead) torque, kN·m.
    surface_torque_knm: f64 = surface_torque_nm, |e| nm_to_knm(e.surface_torque_nm);
    /// Computed hook load, kN.
    hookload_kn: f64 = hook_load_n, |e| n_to_kn(e.hook_load_n);
    /// Largest wellbore contact force, kN.
    max_contact_force_kn: f64 = max_contact_force_n, |e| n_to_kn(e.max_contact_force_n);
    /// Measured depth of the largest contact, m.
    max_contact_depth_m: f64 = max_contact_depth_m, |e| e.max_contact_depth_m;
    /// Stick–slip severity over the sliding window, (max − min) / (2·mean) of bit speed.
    severity_ratio: f64 = severity, |e| e.severity;
    /// Final sweep increment relative to the step increment.
    residual_ratio: f64 = residual, |e| e.residual;
    /// Health bits (`drilltwin_shared::Health`).
    health_bits: u32 = health, |e| e.health.0;
    /// Solver sweeps (node iteration) or iterations (direct) used.
    sweeps_count: u32 = sweeps, |e| e.sweeps;
    /// Bit stuck (1) or slipping (0).
    stuck_flag: u8 = stuck, |e| e.stuck;
    /// Surface-torque innovation (measured − twin) used this step, kN·m (docs/estimation.md).
    torque_innovation_knm: f64 = torque_innovation_nm, |e| nm_to_knm(e.torque_innovation_nm);
    /// Estimate quality: torque innovation RMS over the innovation window, kN·m.
    torque_innovation_rms_knm: f64 = torque_innovation_rms_nm,
        |e| nm_to_knm(e.torque_innovation_rms_nm);
    /// Hook-load innovation (measured − twin), low-passed, kN.
    hookload_innovation_kn: f64 = hook_load_innovation_n, |e| n_to_kn(e.hook_load_innovation_n);
    /// Observer top-speed correction (twin top − measured surface speed), rpm.
    speed_correction_rpm: f64 = speed_correction_rad_s, |e| rad_s_to_rpm(e.speed_correction_rad_s);
    /// Adapted friction scale on μ_c and μ_s (ratio).
    friction_scale_ratio: f64 = friction_scale, |e| e.friction_scale;
    /// Adapted WOB offset, kN.
    wob_offset_kn: f64 = wob_offset_n, |e| n_to_kn(e.wob_offset_n);
    /// Estimator state bits (`drilltwin_shared::EstimatorFlags`).
    estimator_bits: u8 = estimator, |e| e.estimator;
    /// Operating state code (`drilltwin_shared::wire::OperatingState`: 0 unknown, 1 drilling,
    /// 2 sliding, 3 rotating off bottom, 4 off bottom still, 5 tripping in, 6 tripping out,
    /// 7 in slips; docs/operating-states.md).
    operating_state_code: u8 = operating_state, |e| e.operating_state;
    /// Pumps code (`drilltwin_shared::wire::Pumps`: 0 unknown, 1 off, 2 on).
    pumps_code: u8 = pumps, |e| e.pumps;
    /// The twin's top (quill) speed, rpm (kinematic: measured + correction; machine: the drive's).
    top_drive_rpm: f64 = top_drive_speed_rad_s, |e| rad_s_to_rpm(e.top_drive_speed_rad_s);
    /// The twin's top-drive motor torque T_string + J_TD·θ̈, kN·m (kinematic: the surface torque).
    top_drive_torque_knm: f64 = top_drive_torque_nm, |e| nm_to_knm(e.top_drive_torque_nm);
    /// Mud motor: rotor speed relative to the stator, rpm (0 without a motor).
    motor_rpm: f64 = motor_speed_rad_s, |e| rad_s_to_rpm(e.motor_speed_rad_s);
    /// Mud motor: torque on the rotor, kN·m.
    motor_torque_knm: f64 = motor_torque_nm, |e| nm_to_knm(e.motor_torque_nm);
    /// Mud motor: differential pressure, bar.
    motor_differential_pressure_bar: f64 = motor_differential_pressure_pa,
        |e| e.motor_differential_pressure_pa / BAR;
    /// Paper law: the Coulomb friction μ_c in use, identified online (0 with the depth-of-cut
    /// law; docs/estimation.md "Identification").
    bit_coulomb_friction_ratio: f64 = bit_coulomb_friction, |e| e.bit_coulomb_friction;
    /// Paper law: the static friction μ_s in use, identified from break-away peaks.
    bit_static_friction_ratio: f64 = bit_static_friction, |e| e.bit_static_friction;
    /// Depth-of-cut law: the specific energy of the cutting torque ε_T in use, MPa (0 with the
    /// paper law).
    bit_torque_energy_mpa: f64 = bit_torque_energy_pa, |e| e.bit_torque_energy_pa / MPA;
    /// Depth-of-cut law: the wear-flat friction μγ in use.
    bit_contact_friction_ratio: f64 = bit_contact_friction, |e| e.bit_contact_friction;
    /// The wellbore contact friction μ_w in use.
    wall_friction_ratio: f64 = wall_friction, |e| e.wall_friction;
    /// Break-away peak innovation driving the μ_s identification, kN·m (0 when not observable).
    breakout_innovation_knm: f64 = breakout_innovation_nm, |e| nm_to_knm(e.breakout_innovation_nm);
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::units::rpm_to_rad_s;

    /// An estimate whose field `i` (in `Estimate::FIELD_NAMES` order) is `value(i)`, built
    /// through serde by field name, so it checks the names against the struct.
    fn estimate_by_name(value: impl Fn(usize) -> f64) -> Estimate {
        let mut m = serde_json::Map::new();
        for (i, name) in Estimate::FIELD_NAMES.iter().enumerate() {
            let v = value(i);
            let j = if i < drilltwin_shared::wire::ESTIMATE_F64_FIELDS {
                serde_json::json!(v)
            } else {
                serde_json::json!(v as u64)
            };
            m.insert((*name).into(), j);
        }
        m.insert("_pad".into(), serde_json::json!([0, 0, 0, 0]));
        serde_json::from_value(serde_json::Value::Object(m)).expect("every field named")
    }

    /// `Estimate::FIELD_NAMES` are the struct's own field names, in the order of `fields()`.
    #[test]
    fn field_names_are_the_struct_fields() {
        let e = estimate_by_name(|i| i as f64 + 1.0);
        let f = e.fields();
        for (i, name) in Estimate::FIELD_NAMES.iter().enumerate() {
            assert_eq!(f[i], i as f64 + 1.0, "{name}");
        }
        // And nothing else: the struct has exactly these fields (plus the padding).
        let v = serde_json::to_value(e).unwrap();
        assert_eq!(
            v.as_object().unwrap().len(),
            Estimate::FIELD_NAMES.len() + 1
        );
    }

    /// Every `Estimate` field has exactly one column, and column `c` shows exactly its
    /// `SOURCE_FIELDS[c]`: changing one field changes one column, the right one.
    #[test]
    fn one_column_per_field() {
        let mut sources = Row::SOURCE_FIELDS.to_vec();
        sources.sort_unstable();
        let mut names = Estimate::FIELD_NAMES.to_vec();
        names.sort_unstable();
        assert_eq!(sources, names);
        let base = Row::from_estimate(&estimate_by_name(|_| 1.0));
        let base = serde_json::to_value(base).unwrap();
        for (i, name) in Estimate::FIELD_NAMES.iter().enumerate() {
            let row = Row::from_estimate(&estimate_by_name(|j| if j == i { 2.0 } else { 1.0 }));
            let row = serde_json::to_value(row).unwrap();
            let changed: Vec<&str> = Row::COLUMNS
                .iter()
                .copied()
                .filter(|c| row[c] != base[c])
                .collect();
            let col = Row::COLUMNS[Row::SOURCE_FIELDS.iter().position(|s| s == name).unwrap()];
            assert_eq!(changed, [col], "field {name}");
        }
    }

    #[test]
    fn cells_have_the_precision_of_their_unit() {
        let e = Estimate {
            time_s: 12.345_678_9,
            bit_speed_rad_s: rpm_to_rad_s(119.999_999_999_999_99),
            bit_torque_nm: 2_500.000_000_000_001,
            bit_force_n: -0.000_1,
            severity: f64::NAN,
            health: drilltwin_shared::Health(5),
            ..Estimate::default()
        };
        let r = Row::from_estimate(&e);
        let c = r.cells();
        let cell = |name: &str| c[Row::COLUMNS.iter().position(|n| *n == name).unwrap()].clone();
        assert_eq!(cell("t_s"), "12.345679");
        assert_eq!(cell("bit_rpm"), "120");
        assert_eq!(cell("bit_torque_knm"), "2.5");
        assert_eq!(cell("bit_force_kn"), "0");
        assert_eq!(cell("severity_ratio"), "NaN");
        assert_eq!(cell("health_bits"), "5");
        use Precision::{Decimals, Significant};
        assert_eq!(precision("bit_axial_velocity_m_s"), Decimals(5));
        assert_eq!(precision("max_contact_depth_m"), Decimals(3));
        assert_eq!(precision("bit_angular_accel_rad_s2"), Decimals(3));
        assert_eq!(precision("no_unit"), Decimals(6));
        assert_eq!(precision("residual_ratio"), Significant(3));
        assert_eq!(1.234_567e-7.cell("residual_ratio"), "1.23e-7");
        assert_eq!(0.0.cell("residual_ratio"), "0");
    }

    #[test]
    fn display_units() {
        let e = Estimate {
            bit_speed_rad_s: rpm_to_rad_s(60.0),
            bit_force_n: 1.5e5,
            bit_torque_nm: 2.5e3,
            speed_correction_rad_s: rpm_to_rad_s(-1.0),
            stuck: 1,
            ..Estimate::default()
        };
        let r = Row::from_estimate(&e);
        assert!((r.bit_rpm - 60.0).abs() < 1e-12);
        assert_eq!((r.bit_force_kn, r.bit_torque_knm), (150.0, 2.5));
        assert!((r.speed_correction_rpm + 1.0).abs() < 1e-12);
        assert_eq!(r.stuck_flag, 1);
    }
}

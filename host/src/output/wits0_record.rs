//! The twin's estimates as a WITS0 record for the rig's EDR (`host --wits-out`), as third-party
//! soft sensors feed an EDR's displays: which estimate goes to which item, in which unit and
//! with how many decimals ([`EstimateRecord`]), the default table ([`DEFAULT_ITEMS`], the one
//! list; the README's copy is generated from it, [`default_items_markdown`], and checked), an item-map
//! file (`--wits-out-map FILE`, TOML), the frame text, and reading a frame back
//! ([`EstimateRecord::decode`], with the crate's own WITS0 parser).
//!
//! **Record 80.** Record 01 (and the other predefined records, 01–25) carry what the rig
//! measures, and record 01 is what `host --input wits0:…` reads; the estimates go to record 80,
//! the first of the records 80–99 that WITS leaves to custom (user-defined) records, so no item
//! collides with a rig input. Items 01–07 of every WITS record are its header (well id,
//! sidetrack, record id, sequence id, date, time, activity code) and are left free: the
//! estimates start at item 08. An item-map file may use any record but 01.
//!
//! Units: SI inside, converted once here through the unit table of `ingest/units.rs` (whose
//! factors are `drilltwin_shared::units`): `--wits-units metric|fps` picks the default table's
//! column; a file names each item's unit. A value that is not finite is sent as the WITS null
//! `-9999` (the EDR shows no value rather than a wrong one).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use drilltwin_shared::Estimate;
use serde::Deserialize;

use super::quality::quality_code;
use crate::ingest::ChannelValue;
use crate::ingest::units::{Quantity, Unit, parse_unit_for};
use crate::ingest::wits0::{Frame, ItemMap, MAX_CAPTURED, Wits0Config};
use crate::source::Wits0Units;

/// The null value written for a value that is not finite.
pub const NULL_VALUE: f64 = -9999.0;

/// The record the default items are in.
pub const DEFAULT_RECORD: u16 = 80;

/// The name of the one item that is not an `Estimate` field: the quality code
/// (`output/quality.rs`: 0 backed, 1 degraded, 2 out of reach, 3 not backed).
pub const QUALITY_FIELD: &str = "quality";

/// One row of the default table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DefaultItem {
    /// Item code `RRII`.
    pub code: u16,
    /// An `Estimate` field name (`Estimate::FIELD_NAMES`) or [`QUALITY_FIELD`].
    pub field: &'static str,
    /// Unit with `--wits-units metric` (WITS spelling).
    pub metric: &'static str,
    /// Unit with `--wits-units fps`.
    pub fps: &'static str,
    /// Decimals written.
    pub decimals: u8,
    /// What it is, for the table printed at start and in the README.
    pub what: &'static str,
}

/// The default record: the estimates a driller watches, and the quality to trust them by.
pub const DEFAULT_ITEMS: [DefaultItem; 7] = [
    DefaultItem {
        code: 8008,
        field: "input_time_s",
        metric: "S",
        fps: "S",
        decimals: 3,
        what: "rig time of the estimate's input",
    },
    DefaultItem {
        code: 8010,
        field: "bit_speed_rad_s",
        metric: "RPM",
        fps: "RPM",
        decimals: 2,
        what: "bit speed",
    },
    DefaultItem {
        code: 8011,
        field: "bit_torque_nm",
        metric: "KNM",
        fps: "KFLB",
        decimals: 3,
        what: "bit torque",
    },
    DefaultItem {
        code: 8012,
        field: "bit_force_n",
        metric: "KDN",
        fps: "KLB",
        decimals: 3,
        what: "WOB at the bit",
    },
    DefaultItem {
        code: 8013,
        field: "stuck",
        metric: "",
        fps: "",
        decimals: 0,
        what: "stick/slip state: 1 stuck, 0 slipping",
    },
    DefaultItem {
        code: 8014,
        field: "severity",
        metric: "",
        fps: "",
        decimals: 3,
        what: "stick-slip severity (max - min) / (2 mean) of bit speed",
    },
    DefaultItem {
        code: 8015,
        field: QUALITY_FIELD,
        metric: "",
        fps: "",
        decimals: 0,
        what: "estimate quality: 0 backed, 1 degraded, 2 out of reach, 3 not backed",
    },
];

/// [`DEFAULT_ITEMS`] as a markdown table (the README's copy is checked against it).
pub fn default_items_markdown() -> String {
    let mut t = String::from(
        "| item | estimate field | metric | fps | decimals | what |\n|---|---|---|---|---:|---|\n",
    );
    for d in DEFAULT_ITEMS {
        let unit = |u: &str| {
            if u.is_empty() {
                "—".to_string()
            } else {
                u.to_string()
            }
        };
        // Writing to a String cannot fail.
        let _ = writeln!(
            t,
            "| {:04} | `{}` | {} | {} | {} | {} |",
            d.code,
            d.field,
            unit(d.metric),
            unit(d.fps),
            d.decimals,
            d.what
        );
    }
    t
}

/// What an item sends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ItemSource {
    /// `Estimate::fields()[i]` (SI).
    Field(usize),
    /// The quality code.
    Quality,
}

/// One item of the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutItem {
    /// Item code `RRII`.
    pub code: u16,
    /// The field's name (an `Estimate` field or [`QUALITY_FIELD`]).
    pub field: &'static str,
    /// What it sends.
    pub source: ItemSource,
    /// The unit on the wire.
    pub unit: Unit,
    /// Decimals written.
    pub decimals: u8,
}

/// The record of estimates sent to the EDR: its items in order.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateRecord {
    items: Vec<OutItem>,
}

/// An item-map file: `[items] FIELD = { item = RRII, unit = "…", decimals = N }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    items: std::collections::BTreeMap<String, MapEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapEntry {
    item: u16,
    #[serde(default)]
    unit: String,
    #[serde(default = "default_decimals")]
    decimals: u8,
}

fn default_decimals() -> u8 {
    3
}

/// The quantity an `Estimate` field measures, from the SI unit its name ends in (`None`: one
/// without a WITS spelling, the angular acceleration in rad/s²).
fn field_quantity(field: &str) -> Option<Quantity> {
    const RULES: [(&str, Option<Quantity>); 9] = [
        ("_rad_s2", None),
        ("_rad_s", Some(Quantity::AngularSpeed)),
        ("_m_s", Some(Quantity::Velocity)),
        ("_nm", Some(Quantity::Torque)),
        ("_n", Some(Quantity::Force)),
        ("_pa", Some(Quantity::Pressure)),
        ("_rad", Some(Quantity::Angle)),
        ("_m", Some(Quantity::Length)),
        ("_s", Some(Quantity::Time)),
    ];
    RULES
        .iter()
        .find(|(suffix, _)| field.ends_with(suffix))
        .map_or(Some(Quantity::Dimensionless), |&(_, q)| q)
}

impl EstimateRecord {
    /// The default record ([`DEFAULT_ITEMS`]) in `units`.
    pub fn default_for(units: Wits0Units) -> Self {
        let mut r = Self { items: Vec::new() };
        for d in DEFAULT_ITEMS {
            let unit = match units {
                Wits0Units::Metric => d.metric,
                Wits0Units::Fps => d.fps,
            };
            // The table is constant and covered by a test; an entry that does not resolve is a
            // bug in the table, left out (and caught by the test) rather than a panic.
            match r.push(d.code, d.field, unit, d.decimals) {
                Ok(()) => {}
                Err(e) => log::error!("WITS0 output default table: {e}"),
            }
        }
        r
    }

    /// Parse an item-map file's text: every item it lists, in item-code order, and nothing
    /// else (the default items are not added).
    pub fn from_toml(text: &str) -> anyhow::Result<Self> {
        let f: MapFile = toml::from_str(text).context("not a WITS0 output item map")?;
        anyhow::ensure!(
            !f.items.is_empty(),
            "the item map lists no item: give at least one `[items]` entry"
        );
        let mut entries: Vec<_> = f.items.into_iter().collect();
        entries.sort_by_key(|(_, e)| e.item);
        let mut r = Self { items: Vec::new() };
        for (field, e) in entries {
            r.push(e.item, &field, &e.unit, e.decimals)?;
        }
        Ok(r)
    }

    /// Read an item-map file (`--wits-out-map`).
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the WITS0 item map {}", path.display()))?;
        Self::from_toml(&text).with_context(|| format!("WITS0 item map {}", path.display()))
    }

    fn push(&mut self, code: u16, field: &str, unit: &str, decimals: u8) -> anyhow::Result<()> {
        anyhow::ensure!(
            (100..=9999).contains(&code),
            "{field}: item {code} is not a WITS item code RRII (record 01–99, item 01–99)"
        );
        anyhow::ensure!(
            code / 100 != 1,
            "{field}: item {code:04} is in record 01, which carries the rig's own measurements \
             (the host's WITS0 input); use a custom record, 80–99 (default {DEFAULT_RECORD})"
        );
        anyhow::ensure!(
            !code.is_multiple_of(100),
            "{field}: item {code:04}: item numbers run 01–99"
        );
        if let Some(other) = self.items.iter().find(|i| i.code == code) {
            anyhow::bail!(
                "{field}: item {code:04} is already {}: one item per field",
                other.field
            );
        }
        anyhow::ensure!(
            self.items.len() < MAX_CAPTURED,
            "{field}: at most {MAX_CAPTURED} items in the record"
        );
        anyhow::ensure!(decimals <= 9, "{field}: decimals = {decimals}: at most 9");
        let (field, source, quantity) = if field == QUALITY_FIELD {
            (QUALITY_FIELD, ItemSource::Quality, Quantity::Dimensionless)
        } else {
            let i = Estimate::FIELD_NAMES
                .iter()
                .position(|f| *f == field)
                .with_context(|| {
                    format!(
                        "unknown estimate field `{field}`: use `{QUALITY_FIELD}` or one of {}",
                        Estimate::FIELD_NAMES.join(", ")
                    )
                })?;
            let q = field_quantity(field)
                .with_context(|| format!("{field}: its unit has no WITS spelling"))?;
            (Estimate::FIELD_NAMES[i], ItemSource::Field(i), q)
        };
        let unit = parse_unit_for(unit, quantity).with_context(|| {
            format!(
                "{field} (item {code:04}) measures {quantity}: give a {quantity} unit (SI: `{}`)",
                quantity.si_unit()
            )
        })?;
        self.items.push(OutItem {
            code,
            field,
            source,
            unit,
            decimals,
        });
        Ok(())
    }

    /// The items, in the order sent.
    pub fn items(&self) -> &[OutItem] {
        &self.items
    }

    /// One line for the start: `WITS0 out (metric): 8010 bit_speed_rad_s [rpm], …`.
    pub fn describe(&self, units: &str) -> String {
        let items: Vec<String> = self
            .items
            .iter()
            .map(|i| {
                let u = if i.unit.canonical.is_empty() || i.unit.canonical == "1" {
                    String::new()
                } else {
                    format!(" [{}]", i.unit.canonical)
                };
                format!("{:04} {}{u}", i.code, i.field)
            })
            .collect();
        format!("WITS0 out ({units}): {}", items.join(", "))
    }

    /// The items' values of `e`, in the wire units.
    fn values(&self, e: &Estimate) -> impl Iterator<Item = (&OutItem, f64)> {
        let fields = e.fields();
        let q = f64::from(quality_code(e));
        self.items.iter().map(move |i| {
            let si = match i.source {
                ItemSource::Field(k) => fields[k],
                ItemSource::Quality => q,
            };
            (i, i.unit.from_si(si))
        })
    }

    /// The frame for `e` (CR LF line endings), appended to `out`.
    pub fn write_frame(&self, e: &Estimate, out: &mut String) {
        out.push_str("&&\r\n");
        for (i, v) in self.values(e) {
            // Writing to a String cannot fail.
            let _ = if v.is_finite() {
                write!(out, "{:04}{:.*}\r\n", i.code, usize::from(i.decimals), v)
            } else {
                write!(out, "{:04}{NULL_VALUE}\r\n", i.code)
            };
        }
        out.push_str("!!\r\n");
    }

    /// A parser configuration that reads this record back: its item codes captured raw, no
    /// rig channel mapped.
    pub fn reader_config(&self) -> Wits0Config {
        Wits0Config {
            items: ItemMap::empty(),
            capture: self.items.iter().map(|i| i.code).collect(),
            ..Wits0Config::default()
        }
    }

    /// A frame read with [`Self::reader_config`] back to SI values, one per item in order
    /// (`None`: absent, null or malformed).
    pub fn decode(&self, f: &Frame) -> Vec<Option<f64>> {
        self.items
            .iter()
            .zip(f.captured)
            .map(|(i, v)| match v {
                ChannelValue::Value(raw) => Some(i.unit.to_si(raw)),
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ingest::wits0::Wits0Parser;
    use drilltwin_shared::units::{KFT_LBF, KLBF, rpm_to_rad_s};

    fn estimate() -> Estimate {
        Estimate {
            input_time_s: 12.5,
            bit_speed_rad_s: rpm_to_rad_s(123.456),
            bit_torque_nm: 4_321.0,
            bit_force_n: 140_000.0,
            stuck: 1,
            severity: f64::NAN,
            estimator: drilltwin_shared::wire::EstimatorFlags::ENABLED,
            ..Estimate::default()
        }
    }

    /// The README's table of the default items is this table (generated from it, not copied).
    #[test]
    fn the_readme_shows_the_default_table() {
        let readme = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md"),
        )
        .unwrap();
        let t = default_items_markdown();
        assert!(readme.contains(&t), "README.md should contain:\n{t}");
    }

    /// Every default item resolves, in both unit systems, and none is in record 01.
    #[test]
    fn the_default_table_resolves_and_stays_out_of_record_01() {
        for units in [Wits0Units::Metric, Wits0Units::Fps] {
            let r = EstimateRecord::default_for(units);
            assert_eq!(r.items().len(), DEFAULT_ITEMS.len(), "{units:?}");
            assert!(r.items().iter().all(|i| i.code / 100 == DEFAULT_RECORD));
        }
        let d = EstimateRecord::default_for(Wits0Units::Fps).describe("fps");
        assert!(d.contains("8011 bit_torque_nm [kft.lbf]"), "{d}");
        assert!(d.contains("8012 bit_force_n [klbf]"), "{d}");
        assert!(
            d.contains("8015 quality,") || d.ends_with("8015 quality"),
            "{d}"
        );
    }

    /// The frame in metric and fps, read back with the crate's parser: the values within the
    /// decimals written; a NaN goes as the null and reads back as none.
    #[test]
    fn frames_read_back_with_the_parser_in_both_unit_systems() {
        let e = estimate();
        for (units, torque, wob) in [
            (Wits0Units::Metric, "80114.321\r\n", "801214.000\r\n"),
            (
                Wits0Units::Fps,
                &*format!("8011{:.3}\r\n", 4_321.0 / KFT_LBF),
                &*format!("8012{:.3}\r\n", 140_000.0 / KLBF),
            ),
        ] {
            let r = EstimateRecord::default_for(units);
            let mut text = String::new();
            r.write_frame(&e, &mut text);
            assert!(
                text.starts_with("&&\r\n800812.500\r\n8010123.46\r\n"),
                "{text}"
            );
            assert!(text.contains(torque) && text.contains(wob), "{text}");
            assert!(
                text.contains("80131\r\n8014-9999\r\n80150\r\n!!\r\n"),
                "{text}"
            );
            let mut p = Wits0Parser::new(r.reader_config());
            let mut frames = Vec::new();
            p.feed(text.as_bytes(), &mut frames);
            assert_eq!(frames.len(), 1);
            let v = r.decode(&frames[0]);
            assert!((v[1].unwrap() - rpm_to_rad_s(123.46)).abs() < 1e-9);
            assert!((v[2].unwrap() - 4_321.0).abs() < 1.0, "{v:?}");
            assert!((v[3].unwrap() - 140_000.0).abs() < 10.0, "{v:?}");
            assert_eq!((v[4], v[5], v[6]), (Some(1.0), None, Some(0.0)));
        }
    }

    #[test]
    fn an_item_map_file_sets_items_units_and_decimals() {
        let r = EstimateRecord::from_toml(
            "[items]\nbit_speed_rad_s = { item = 9001, unit = \"rad/s\", decimals = 4 }\n\
             time_s = { item = 8009, unit = \"s\", decimals = 6 }\nquality = { item = 9002 }\n",
        )
        .unwrap();
        let codes: Vec<u16> = r.items().iter().map(|i| i.code).collect();
        assert_eq!(codes, [8009, 9001, 9002]);
        let mut text = String::new();
        r.write_frame(&estimate(), &mut text);
        assert_eq!(
            text,
            format!(
                "&&\r\n80090.000000\r\n9001{:.4}\r\n90020.000\r\n!!\r\n",
                rpm_to_rad_s(123.456)
            )
        );
    }

    /// Each refusal names the field and what to do.
    #[test]
    fn bad_item_maps_are_refused_naming_the_field() {
        let err = |t: &str| format!("{:#}", EstimateRecord::from_toml(t).unwrap_err());
        let e = err("[items]\nbit_speed_rad_s = { item = 120, unit = \"RPM\" }\n");
        assert!(e.contains("record 01") && e.contains("80–99"), "{e}");
        let e = err("[items]\nbit_speed_rad_s = { item = 8010, unit = \"KNM\" }\n");
        assert!(
            e.contains("bit_speed_rad_s") && e.contains("angular speed"),
            "{e}"
        );
        let e = err("[items]\nbit_rpm = { item = 8010, unit = \"RPM\" }\n");
        assert!(e.contains("unknown estimate field `bit_rpm`"), "{e}");
        let e = err(
            "[items]\nbit_speed_rad_s = { item = 8010, unit = \"RPM\" }\nseverity = { item = 8010 }\n",
        );
        assert!(e.contains("already"), "{e}");
        let e = err("[items]\n");
        assert!(e.contains("lists no item"), "{e}");
        let e = err("[items]\nbit_speed_rad_s = { item = 8010, units = \"RPM\" }\n");
        assert!(e.contains("units"), "{e}");
    }
}

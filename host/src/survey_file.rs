//! Survey files (`[well] survey_file`): directional survey stations read from CSV into
//! `well.survey` (measured depth, inclination, azimuth; SI conversion through
//! [`crate::ingest::units`], stored in the config's units m and degrees).
//!
//! # CSV
//!
//! A header row, then one station per row. Columns are found by name, with the unit in the
//! header as for rig data ([`crate::ingest::csv::split_header`]: `MD (ft)`, `md_m`,
//! `Inc [deg]`, `azi_deg`, …):
//!
//! * measured depth: `md`, `measured_depth`, `depth`, `dmea` — a length unit (m, ft);
//! * inclination: `inc`, `incl`, `inclination` — an angle unit (deg, rad);
//! * azimuth: `azi`, `az`, `azimuth` — an angle unit.
//!
//! Other columns (TVD, north, east, DLS of a survey export) are ignored. `#` starts a comment
//! line. Every row must hold three numbers: a configuration is not rig data, so a bad cell is
//! an error naming the line, the column and the value, never a skipped row. More than
//! [`MAX_STATIONS`] stations is an error. The values themselves are checked by
//! `Config::validate` (increasing MD, ranges, dogleg severity) once the survey is in the config.
//!
//! # WITSML 1.4.1 trajectory
//!
//! A file whose first non-blank character is `<` is read as a WITSML 1.4.1 `trajectorys`
//! document (the form a WITSML store returns for `GetFromStore` of a trajectory, or a file
//! exported from one): exactly one `trajectory`, its `trajectoryStation`s with `md`, `incl` and
//! `azi`, each with a `uom` attribute from the WITSML unit dictionary — lengths `m`, `ft`,
//! `ftUS` (the US survey foot, 1200/3937 m), angles `dega`, `rad`, `gon` (other units are an
//! error naming the station and the unit, through the same conversion table as CSV where it has
//! the unit). Stations are a set in WITSML (no order is promised), so they are sorted by MD.
//! A station whose `statusTrajStation` is `rejected` or `invalid` is left out and counted in a
//! warning (the survey's producer marked it as not to be used); every other station must hold
//! the three numbers — a missing or bad value is an error naming the station (`uid`), the
//! element, the line and the value.

use std::path::{Path, PathBuf};

use drilltwin_shared::config::{MAX_STATIONS, Station, Survey};
use thiserror::Error;

use crate::ingest::csv::split_header;
use crate::ingest::units::{Quantity, Unit, parse_unit_for};

/// Why a survey file could not be read.
#[derive(Debug, Error)]
pub enum SurveyFileError {
    /// The file could not be opened or read.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A column is missing or has no usable unit.
    #[error("{path}: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// What is wrong with the header.
        message: String,
    },
    /// A row is malformed.
    #[error("{path} line {line}: {message}")]
    Row {
        /// The file.
        path: PathBuf,
        /// Line number (1-based; the header is line 1 unless comments precede it).
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// Which survey quantity a header names, from its name part.
fn role(name: &str) -> Option<usize> {
    let n = name.trim().to_ascii_lowercase().replace([' ', '-'], "_");
    match n.as_str() {
        "md" | "measured_depth" | "depth" | "dmea" => Some(0),
        "inc" | "incl" | "inclination" => Some(1),
        "azi" | "az" | "azimuth" => Some(2),
        _ => None,
    }
}

const ROLES: [(&str, Quantity, &str); 3] = [
    ("measured depth", Quantity::Length, "MD (m) or md_ft"),
    ("inclination", Quantity::Angle, "Inc (deg) or inc_deg"),
    ("azimuth", Quantity::Angle, "Azi (deg) or azi_deg"),
];

/// Read a survey file: CSV, or WITSML 1.4.1 trajectory XML when it starts with `<`.
pub fn read(path: &Path) -> Result<Survey, SurveyFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| SurveyFileError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if text.trim_start().starts_with('<') {
        parse_witsml(&text, path)
    } else {
        parse(&text, path)
    }
}

/// A WITSML `uom` as a factor to SI (metres, radians), for the three station elements.
fn witsml_factor(uom: &str, quantity: Quantity) -> Option<f64> {
    match (quantity, uom) {
        (Quantity::Length, "ftUS") => Some(1200.0 / 3937.0),
        (Quantity::Angle, "dega") => Some(core::f64::consts::PI / 180.0),
        (Quantity::Angle, "gon") => Some(core::f64::consts::PI / 200.0),
        (Quantity::Length, "m" | "ft") | (Quantity::Angle, "rad") => {
            parse_unit_for(uom, quantity).ok().map(|u| u.to_si(1.0))
        }
        _ => None,
    }
}

/// Parse WITSML 1.4.1 trajectory XML text (see the module head); `path` names it in errors.
pub fn parse_witsml(text: &str, path: &Path) -> Result<Survey, SurveyFileError> {
    let at = |line: u32, message: String| SurveyFileError::Row {
        path: path.to_path_buf(),
        line: u64::from(line),
        message,
    };
    let header_err = |message: String| SurveyFileError::Header {
        path: path.to_path_buf(),
        message,
    };
    let doc = roxmltree::Document::parse(text).map_err(|e| at(e.pos().row, format!("XML: {e}")))?;
    let line_of = |n: roxmltree::Node<'_, '_>| doc.text_pos_at(n.range().start).row;
    let root = doc.root_element();
    if root.tag_name().name() != "trajectorys" {
        return Err(header_err(format!(
            "WITSML: the root element is `{}`, expected `trajectorys` (a WITSML 1.4.1 trajectory)",
            root.tag_name().name()
        )));
    }
    let trajs: Vec<_> = root
        .children()
        .filter(|n| n.has_tag_name("trajectory"))
        .collect();
    let traj = match trajs.as_slice() {
        [t] => *t,
        [] => return Err(header_err("WITSML: no `trajectory` element".into())),
        many => {
            return Err(header_err(format!(
                "WITSML: {} `trajectory` elements (uids {}); a survey file holds one",
                many.len(),
                many.iter()
                    .map(|t| t.attribute("uid").unwrap_or("?"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    };
    let mut stations: Vec<Station> = Vec::new();
    let mut left_out = 0usize;
    for st in traj
        .children()
        .filter(|n| n.has_tag_name("trajectoryStation"))
    {
        let uid = st.attribute("uid").unwrap_or("(no uid)");
        let status = st
            .children()
            .find(|n| n.has_tag_name("statusTrajStation"))
            .and_then(|n| n.text())
            .map(str::trim);
        if matches!(status, Some("rejected" | "invalid")) {
            left_out += 1;
            continue;
        }
        let mut v: Station = [0.0; 3];
        for (r, (tag, quantity)) in [
            ("md", Quantity::Length),
            ("incl", Quantity::Angle),
            ("azi", Quantity::Angle),
        ]
        .into_iter()
        .enumerate()
        {
            let line = line_of(st);
            let el = st
                .children()
                .find(|n| n.has_tag_name(tag))
                .ok_or_else(|| at(line, format!("trajectoryStation {uid}: no `{tag}`")))?;
            let line = line_of(el);
            let cell = el.text().unwrap_or("").trim();
            let raw: f64 = cell.parse().map_err(|_| {
                at(
                    line,
                    format!("trajectoryStation {uid}: `{tag}` `{cell}` is not a number"),
                )
            })?;
            if !raw.is_finite() {
                return Err(at(
                    line,
                    format!("trajectoryStation {uid}: `{tag}` `{cell}` is not a finite number"),
                ));
            }
            let uom = el.attribute("uom").ok_or_else(|| {
                at(
                    line,
                    format!("trajectoryStation {uid}: `{tag}` has no `uom` attribute"),
                )
            })?;
            let f = witsml_factor(uom, quantity).ok_or_else(|| {
                at(
                    line,
                    format!("trajectoryStation {uid}: `{tag}` uom `{uom}` is not a unit this reader knows (lengths m, ft, ftUS; angles dega, rad, gon)"),
                )
            })?;
            let si = raw * f;
            v[r] = if r == 0 {
                si
            } else {
                drilltwin_shared::units::rad_to_deg(si)
            };
        }
        stations.push(v);
    }
    if left_out > 0 {
        log::warn!(
            "{}: {left_out} trajectory station(s) marked rejected/invalid by the survey left out",
            path.display()
        );
    }
    if stations.is_empty() {
        return Err(header_err("WITSML: no usable trajectoryStation".into()));
    }
    stations.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut survey = Survey::new();
    for st in stations {
        survey.push(st).map_err(|_| {
            header_err(format!(
                "more than {MAX_STATIONS} stations (the most a configuration holds)"
            ))
        })?;
    }
    Ok(survey)
}

/// Parse survey CSV text; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<Survey, SurveyFileError> {
    let header_err = |message: String| SurveyFileError::Header {
        path: path.to_path_buf(),
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| header_err(format!("CSV header: {e}")))?
        .clone();
    let mut cols: [Option<(usize, Unit)>; 3] = [None; 3];
    for (index, h) in headers.iter().enumerate() {
        let (name, unit) = split_header(h);
        let Some(r) = role(&name) else { continue };
        let (what, quantity, example) = ROLES[r];
        if cols[r].is_some() {
            return Err(header_err(format!("two {what} columns (second: `{h}`)")));
        }
        let unit = unit.ok_or_else(|| {
            header_err(format!(
                "column `{h}` ({what}) has no unit; write e.g. `{example}`"
            ))
        })?;
        let unit = parse_unit_for(&unit, quantity)
            .map_err(|e| header_err(format!("column `{h}` ({what}): {e}")))?;
        cols[r] = Some((index, unit));
    }
    let mut found = [(0usize, None::<Unit>); 3];
    for (r, c) in cols.iter().enumerate() {
        let (what, _, example) = ROLES[r];
        let (index, unit) = c.ok_or_else(|| {
            header_err(format!(
                "no {what} column (expected a header such as `{example}`; found: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            ))
        })?;
        found[r] = (index, Some(unit));
    }

    let mut survey = Survey::new();
    let mut record = csv::StringRecord::new();
    loop {
        let more = rdr
            .read_record(&mut record)
            .map_err(|e| SurveyFileError::Row {
                path: path.to_path_buf(),
                line: e.position().map_or(0, csv::Position::line),
                message: e.to_string(),
            })?;
        if !more {
            break;
        }
        let line = record.position().map_or(0, csv::Position::line);
        let row_err = |message: String| SurveyFileError::Row {
            path: path.to_path_buf(),
            line,
            message,
        };
        if record.iter().all(str::is_empty) {
            continue;
        }
        let mut st: Station = [0.0; 3];
        for (r, (index, unit)) in found.iter().enumerate() {
            let h = headers.get(*index).unwrap_or_default();
            let cell = record.get(*index).unwrap_or_default();
            let raw: f64 = cell
                .parse()
                .map_err(|_| row_err(format!("column `{h}`: `{cell}` is not a number")))?;
            if !raw.is_finite() {
                return Err(row_err(format!(
                    "column `{h}`: `{cell}` is not a finite number"
                )));
            }
            let si = unit.map_or(raw, |u| u.to_si(raw));
            // The config holds metres and degrees.
            st[r] = if r == 0 {
                si
            } else {
                drilltwin_shared::units::rad_to_deg(si)
            };
        }
        survey.push(st).map_err(|_| {
            row_err(format!(
                "more than {MAX_STATIONS} stations (the most a configuration holds)"
            ))
        })?;
    }
    if survey.is_empty() {
        return Err(header_err("no stations".into()));
    }
    Ok(survey)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(text: &str) -> Result<Survey, SurveyFileError> {
        parse(text, Path::new("s.csv"))
    }

    #[test]
    fn units_in_the_header() {
        let s = p("md_m,inc_deg,azi_deg\n0,0,0\n100.5,1.5,200\n").unwrap();
        assert_eq!(s.as_slice(), &[[0.0, 0.0, 0.0], [100.5, 1.5, 200.0]]);
        let s = p(
            "# exported\nMD (ft), TVD (ft), Inc (deg), Azi [rad]\n1000, 999, 2, 3.14159265358979\n",
        )
        .unwrap();
        assert!((s[0][0] - 304.8).abs() < 1e-9);
        assert!((s[0][1] - 2.0).abs() < 1e-12);
        assert!((s[0][2] - 180.0).abs() < 1e-9);
    }

    const WITSML: &str = r#"<?xml version="1.0" encoding="utf-8"?>
<trajectorys xmlns="http://www.witsml.org/schemas/1series" version="1.4.1.1">
  <trajectory uidWell="W1" uidWellbore="B1" uid="T1">
    <nameWell>test</nameWell>
    <trajectoryStation uid="s3">
      <typeTrajStation>MWD</typeTrajStation>
      <md uom="ft">3280.84</md><tvd uom="ft">3200</tvd>
      <incl uom="dega">12.5</incl><azi uom="dega">145.25</azi>
    </trajectoryStation>
    <trajectoryStation uid="s1">
      <typeTrajStation>tie in point</typeTrajStation>
      <md uom="m">0</md><incl uom="dega">0</incl><azi uom="dega">0</azi>
    </trajectoryStation>
    <trajectoryStation uid="s2">
      <md uom="m">500</md><incl uom="rad">0.0872664626</incl><azi uom="gon">100</azi>
    </trajectoryStation>
    <trajectoryStation uid="bad">
      <statusTrajStation>rejected</statusTrajStation>
      <md uom="m">700</md><incl uom="dega">80</incl><azi uom="dega">0</azi>
    </trajectoryStation>
  </trajectory>
</trajectorys>
"#;

    #[test]
    fn witsml_trajectory_stations_sorted_in_config_units() {
        let s = parse_witsml(WITSML, Path::new("t.xml")).unwrap();
        assert_eq!(s.len(), 3, "the rejected station is left out");
        assert_eq!(s[0], [0.0, 0.0, 0.0]);
        assert!((s[1][0] - 500.0).abs() < 1e-12);
        assert!((s[1][1] - 5.0).abs() < 1e-8);
        assert!((s[1][2] - 90.0).abs() < 1e-12, "100 gon = 90 deg");
        assert!((s[2][0] - 1000.0).abs() < 1e-3, "3280.84 ft = 1000 m");
        assert!((s[2][1] - 12.5).abs() < 1e-12);
        assert!((s[2][2] - 145.25).abs() < 1e-12);
        let us = WITSML.replace(
            r#"<md uom="ft">3280.84</md>"#,
            r#"<md uom="ftUS">3937</md>"#,
        );
        let s = parse_witsml(&us, Path::new("t.xml")).unwrap();
        assert!(
            (s[2][0] - 1200.0).abs() < 1e-9,
            "3937 US survey ft = 1200 m"
        );
    }

    #[test]
    fn witsml_errors_name_the_station_element_line_and_value() {
        let w = |from: &str, to: &str| {
            parse_witsml(&WITSML.replace(from, to), Path::new("t.xml"))
                .unwrap_err()
                .to_string()
        };
        let e = w(
            r#"<incl uom="dega">12.5</incl>"#,
            r#"<incl uom="dega">x</incl>"#,
        );
        assert_eq!(
            e,
            "t.xml line 8: trajectoryStation s3: `incl` `x` is not a number"
        );
        let e = w(r#"<azi uom="gon">"#, r#"<azi uom="mil">"#);
        assert!(e.contains("trajectoryStation s2: `azi` uom `mil`"), "{e}");
        let e = w(r#"<md uom="m">500</md>"#, "");
        assert!(e.contains("trajectoryStation s2: no `md`"), "{e}");
        let e = w(r#"<md uom="m">500</md>"#, "<md>500</md>");
        assert!(e.contains("`md` has no `uom`"), "{e}");
        let e = w(
            "</trajectory>
",
            "</trajectory><trajectory uid=\"T2\"></trajectory>
",
        );
        assert!(e.contains("2 `trajectory` elements (uids T1, T2)"), "{e}");
        let e = w("<trajectorys ", "<wells ");
        assert!(e.contains("XML") || e.contains("root element"), "{e}");
        let e = parse_witsml(
            "<trajectorys><trajectory uid=\"a\"/></trajectorys>",
            Path::new("t.xml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("no usable trajectoryStation"), "{e}");
    }

    #[test]
    fn errors_name_line_column_and_value() {
        let e = p("md_m,inc_deg,azi_deg\n0,0,0\n10,abc,0\n")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "s.csv line 3: column `inc_deg`: `abc` is not a number");
        let e = p("md,inc_deg,azi_deg\n0,0,0\n").unwrap_err().to_string();
        assert!(
            e.contains("column `md` (measured depth) has no unit"),
            "{e}"
        );
        let e = p("md_m,inc_deg\n0,0\n").unwrap_err().to_string();
        assert!(e.contains("no azimuth column"), "{e}");
        let e = p("md_kn,inc_deg,azi_deg\n0,0,0\n").unwrap_err().to_string();
        assert!(e.contains("md_kn"), "{e}");
        let e = p("md_m,inc_deg,azi_deg\n").unwrap_err().to_string();
        assert!(e.contains("no stations"), "{e}");
        let e = p("md_m,inc_deg,azi_deg\n0,0,inf\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a finite number"), "{e}");
        let mut big = String::from("md_m,inc_deg,azi_deg\n");
        for k in 0..=MAX_STATIONS {
            big.push_str(&format!("{k},0,0\n"));
        }
        let e = p(&big).unwrap_err().to_string();
        assert!(e.contains("more than 256 stations"), "{e}");
    }
}

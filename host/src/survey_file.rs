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

/// Read a survey CSV file.
pub fn read(path: &Path) -> Result<Survey, SurveyFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| SurveyFileError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    parse(&text, path)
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

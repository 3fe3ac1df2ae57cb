//! The column rule: a header cell → name + unit ([`split_header`]) → channel and unit
//! ([`resolve_header`]), and the mapping file ([`CsvMapping`]) that overrides it for the columns
//! it names (see the module docs of [`super`]).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::super::Channel;
use super::super::units::{Quantity, Unit, parse_unit, parse_unit_for};

use super::*;

/// Split a header cell into (name, unit) by the rule in the module docs. The name is trimmed;
/// the unit is `None` when the header carries none.
pub fn split_header(header: &str) -> (String, Option<String>) {
    let h = header.trim();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let Some(body) = h.strip_suffix(close)
            && let Some(i) = body.rfind(open)
        {
            return (
                body[..i].trim().to_string(),
                Some(body[i + 1..].trim().to_string()),
            );
        }
    }
    let is_unit = |s: &str| parse_unit(s).is_ok_and(|u| u.quantity != Quantity::Dimensionless);
    let tokens: Vec<&str> = h.split('_').collect();
    if tokens.len() >= 3 {
        let n = tokens.len();
        let two = format!("{}/{}", tokens[n - 2], tokens[n - 1]);
        if is_unit(&two) {
            return (tokens[..n - 2].join("_"), Some(two));
        }
    }
    if tokens.len() >= 2 {
        let n = tokens.len();
        if is_unit(tokens[n - 1]) {
            return (tokens[..n - 1].join("_"), Some(tokens[n - 1].to_string()));
        }
    }
    (h.to_string(), None)
}

/// How a time column is written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeFormat {
    /// A number in a time unit (`s`, `ms`, `min`, `h`), converted to seconds by the factor.
    Number {
        /// Seconds per unit of the column (1 for `s`, 0.001 for `ms`, 60 for `min`).
        seconds_per_unit: f64,
    },
    /// ISO 8601 / RFC 3339 date-times, converted to seconds since the first sample.
    Iso8601,
    /// Decided by the first non-empty cell.
    Auto,
}

/// What a column feeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ColumnTarget {
    /// The time column.
    Time(TimeFormat),
    /// A channel, with the unit of the column's values.
    Channel(Channel, Unit),
    /// Not used.
    Ignore,
}

/// Column name → target, from a TOML mapping file:
///
/// ```toml
/// [columns]
/// "TIME"        = { channel = "time", unit = "iso8601" }   # or unit = "s"
/// "Surface RPM" = { channel = "surface_speed", unit = "rpm" }
/// "TQ"          = { channel = "surface_torque", unit = "kft.lbf" }
/// "Comment"     = { channel = "ignore" }
/// ```
///
/// Column names match case-insensitively (trimmed). Channel names are [`Channel::name`]s or
/// aliases ([`Channel::from_name`]), plus `time` and `ignore`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CsvMapping {
    columns: Vec<(String, ColumnTarget)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MappingFile {
    columns: BTreeMap<String, MappingEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MappingEntry {
    channel: String,
    #[serde(default)]
    unit: Option<String>,
}

impl CsvMapping {
    /// Parse a mapping from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, CsvError> {
        let file: MappingFile = toml::from_str(text).map_err(|e| CsvError::Mapping {
            message: e.to_string(),
        })?;
        let mut columns = Vec::with_capacity(file.columns.len());
        for (column, entry) in file.columns {
            let target = match entry.channel.trim().to_ascii_lowercase().as_str() {
                "ignore" => ColumnTarget::Ignore,
                "time" => ColumnTarget::Time(time_format(&column, entry.unit.as_deref())?),
                _ => {
                    let ch = Channel::from_name(&entry.channel).ok_or_else(|| {
                        CsvError::UnknownChannel {
                            column: column.clone(),
                            channel: entry.channel.clone(),
                        }
                    })?;
                    channel_target(&column, ch, entry.unit.as_deref())?
                }
            };
            columns.push((column.trim().to_string(), target));
        }
        Ok(Self { columns })
    }

    /// Read and parse a mapping file.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, CsvError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| CsvError::Mapping {
            message: format!("{}: {e}", path.display()),
        })?;
        Self::from_toml_str(&text)
    }

    /// The target of a column, if the mapping names it.
    pub fn get(&self, column: &str) -> Option<ColumnTarget> {
        let c = column.trim();
        self.columns
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(c))
            .map(|(_, t)| *t)
    }
}

pub(super) fn time_format(column: &str, unit: Option<&str>) -> Result<TimeFormat, CsvError> {
    match unit.map(|u| u.trim().to_ascii_lowercase()) {
        None => Ok(TimeFormat::Auto),
        Some(u) if u == "iso8601" || u == "rfc3339" || u == "iso" => Ok(TimeFormat::Iso8601),
        Some(u) => {
            let unit = parse_unit_for(&u, Quantity::Time).map_err(|source| CsvError::Unit {
                column: column.to_string(),
                source,
            })?;
            Ok(TimeFormat::Number {
                seconds_per_unit: unit.factor,
            })
        }
    }
}

pub(super) fn channel_target(
    column: &str,
    ch: Channel,
    unit: Option<&str>,
) -> Result<ColumnTarget, CsvError> {
    let unit = match unit {
        Some(u) => parse_unit_for(u, ch.quantity()).map_err(|source| CsvError::Unit {
            column: column.to_string(),
            source,
        })?,
        None if ch.quantity() == Quantity::Dimensionless => {
            parse_unit("").map_err(|source| CsvError::Unit {
                column: column.to_string(),
                source,
            })?
        }
        None => {
            return Err(CsvError::MissingUnit {
                column: column.to_string(),
                channel: ch,
            });
        }
    };
    Ok(ColumnTarget::Channel(ch, unit))
}

/// Resolve a header cell by the column rule (no mapping).
pub fn resolve_header(header: &str) -> Result<ColumnTarget, CsvError> {
    let (name, unit) = split_header(header);
    let lname = name.to_ascii_lowercase().replace([' ', '-', '/'], "_");
    if matches!(
        lname.as_str(),
        "t" | "time" | "timestamp" | "time_stamp" | "datetime" | "date_time" | "date_and_time"
    ) {
        return Ok(ColumnTarget::Time(time_format(header, unit.as_deref())?));
    }
    let Some(ch) = Channel::from_name(&name) else {
        return Ok(ColumnTarget::Ignore);
    };
    match unit {
        Some(u) => channel_target(header, ch, Some(&u)),
        None => match parse_unit_for(&name, ch.quantity()) {
            // The name is itself a unit of this channel, e.g. a bare `rpm` column.
            Ok(u) if ch.quantity() != Quantity::Dimensionless => Ok(ColumnTarget::Channel(ch, u)),
            _ => channel_target(header, ch, None),
        },
    }
}

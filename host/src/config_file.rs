//! Configuration files: the embedded, commented default (the paper's case), TOML loading with
//! defaults for every key a file leaves out, and the conventional / composite BHA variants.
//!
//! Errors name the file, the key and the value: unknown keys and type errors come from the TOML
//! parser (with line and column), out-of-range values from `Config::validate`.
//!
//! `[well] survey_file = "FILE"` is read here ([`crate::survey_file`]), relative to the config
//! file's folder (to the working directory for a text without a file), into `well.survey`
//! before validation; `survey` and `survey_file` together are an error.

use std::path::{Path, PathBuf};

use drilltwin_shared::config::{Config, ConfigError, Section, SectionKind};

/// The embedded default configuration, as commented TOML (`drilltwin config` prints it).
pub const DEFAULT_TOML: &str = include_str!("default_config.toml");

/// Why a configuration could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The IO error.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key or a value of the wrong type.
    #[error("{origin}: {message}")]
    Parse {
        /// File name or "embedded default".
        origin: String,
        /// The parser's message (names the key, line and column).
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{origin}: {error}")]
    Invalid {
        /// File name or "embedded default".
        origin: String,
        /// What is wrong.
        error: ConfigError,
    },
    /// `sim.elements` is not a size this build was compiled for.
    #[error("{origin}: {error}")]
    NotCompiled {
        /// File name or "embedded default".
        origin: String,
        /// The element count.
        error: crate::twin_any::NotCompiled,
    },
    /// `well.survey_file` could not be used.
    #[error("{origin}: well.survey_file: {message}")]
    Survey {
        /// File name or "embedded default".
        origin: String,
        /// What went wrong (names the survey file, line and column).
        message: String,
    },
    /// The requested BHA cannot be built from this string.
    #[error("{origin}: {message}")]
    Bha {
        /// File name or "embedded default".
        origin: String,
        /// What is missing.
        message: String,
    },
}

/// Parse and validate a TOML configuration text. `origin` names it in errors; a
/// `survey_file` is resolved against the working directory.
pub fn parse(text: &str, origin: &str) -> Result<Config, ConfigFileError> {
    parse_in(text, origin, None)
}

/// Parse and validate a TOML configuration text whose relative paths (`survey_file`) are
/// resolved against `base` (the config file's folder; `None`: the working directory).
pub fn parse_in(text: &str, origin: &str, base: Option<&Path>) -> Result<Config, ConfigFileError> {
    let mut cfg: Config = toml::from_str(text).map_err(|e| ConfigFileError::Parse {
        origin: origin.to_string(),
        message: e.to_string().trim_end().to_string(),
    })?;
    let origin = match cfg.well.survey_file.take() {
        None => origin.to_string(),
        Some(file) => {
            let survey_err = |message: String| ConfigFileError::Survey {
                origin: origin.to_string(),
                message,
            };
            if !cfg.well.survey.is_empty() {
                return Err(survey_err(format!(
                    "{file:?} given together with well.survey; set one of them"
                )));
            }
            let path = match base {
                Some(b) => b.join(file.as_str()),
                None => PathBuf::from(file.as_str()),
            };
            cfg.well.survey =
                crate::survey_file::read(&path).map_err(|e| survey_err(e.to_string()))?;
            format!(
                "{origin} (well.survey read from {}: station k is its k-th data row, from 0)",
                path.display()
            )
        }
    };
    cfg.validate()
        .map_err(|error| ConfigFileError::Invalid { origin, error })?;
    Ok(cfg)
}

/// Load the configuration from `path`, or the embedded default when `None`.
pub fn load(path: Option<&Path>) -> Result<(Config, String), ConfigFileError> {
    match path {
        None => Ok((
            parse(DEFAULT_TOML, "embedded default")?,
            "embedded default".to_string(),
        )),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|source| ConfigFileError::Read {
                path: p.to_path_buf(),
                source,
            })?;
            let origin = p.display().to_string();
            Ok((parse_in(&text, &origin, p.parent())?, origin))
        }
    }
}

/// [`load`], and check that `sim.elements` is a compiled size
/// ([`crate::twin_any::check_compiled`]): what every command that builds a twin loads.
pub fn load_compiled(path: Option<&Path>) -> Result<(Config, String), ConfigFileError> {
    let (cfg, origin) = load(path)?;
    crate::twin_any::check_compiled(cfg.sim.elements).map_err(|error| {
        ConfigFileError::NotCompiled {
            origin: origin.clone(),
            error,
        }
    })?;
    Ok((cfg, origin))
}

/// Which BHA to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bha {
    /// The tool replaced by a collar of the same length, tool off (MODEL.md §9.1).
    Conventional,
    /// The composite speed-up BHA: tool section present and running.
    Composite,
}

impl Bha {
    /// Lower-case name used for output folders and tables.
    pub fn name(self) -> &'static str {
        match self {
            Bha::Conventional => "conventional",
            Bha::Composite => "composite",
        }
    }
}

/// The configuration of one BHA. Conventional: every `tool` section becomes a collar with the
/// OD/ID of the nearest collar above it (the paper's "short drill collar with the same size"),
/// and the tool is off. Composite: the string must contain a tool section; the tool is on.
pub fn bha_variant(cfg: &Config, bha: Bha, origin: &str) -> Result<Config, ConfigFileError> {
    let mut c = cfg.clone();
    match bha {
        Bha::Composite => {
            if !c
                .string
                .sections
                .iter()
                .any(|s| s.kind == SectionKind::Tool)
            {
                return Err(ConfigFileError::Bha {
                    origin: origin.to_string(),
                    message:
                        "--bha composite needs a section with kind = \"tool\" in string.sections"
                            .into(),
                });
            }
            c.tool.enabled = true;
        }
        Bha::Conventional => {
            c.tool.enabled = false;
            let mut last_collar: Option<(f64, f64)> = None;
            for s in c.string.sections.iter_mut() {
                match s.kind {
                    SectionKind::Collar => last_collar = Some((s.od_mm, s.id_mm)),
                    SectionKind::Tool => {
                        let (od, id) = last_collar.unwrap_or((228.6, 76.2));
                        *s = Section {
                            name: heapless::String::try_from("short drill collar")
                                .unwrap_or_default(),
                            kind: SectionKind::Collar,
                            od_mm: od,
                            id_mm: id,
                            contact_diameter_mm: None,
                            ..s.clone()
                        };
                    }
                    _ => {}
                }
            }
        }
    }
    c.validate().map_err(|error| ConfigFileError::Invalid {
        origin: origin.to_string(),
        error,
    })?;
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_default_equals_config_default() {
        let cfg = parse(DEFAULT_TOML, "embedded").unwrap();
        assert_eq!(cfg, Config::default());
    }

    #[test]
    fn partial_file_keeps_defaults_and_sections_replace() {
        let cfg = parse("[operation]\nsurface_rpm = 90.0\n", "t").unwrap();
        assert_eq!(cfg.operation.surface_rpm, 90.0);
        assert_eq!(cfg.operation.wob_kn, 140.0);
        assert_eq!(cfg.string.sections.len(), 10);
        let text = "[[string.sections]]\nname='p'\nkind='pipe'\nod_mm=127.0\nid_mm=108.6\nlength_m=3000.0\n\
                    [[string.sections]]\nname='b'\nkind='bit'\nod_mm=215.9\nid_mm=0.0\nlength_m=0.3\n\
                    [bit_rock]\nbit_diameter_mm=215.9\n";
        let cfg = parse(text, "t").unwrap();
        assert_eq!(cfg.string.sections.len(), 2);
    }

    #[test]
    fn errors_name_the_key() {
        let e = parse("[sim]\ndt_sec = 0.001\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dt_sec") && e.contains("f.toml"), "{e}");
        let e = parse("[sim]\ndt_s = -1.0\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sim.dt_s") && e.contains("-1"), "{e}");
        let e = parse("[sim]\ndt_s = \"fast\"\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dt_s"), "{e}");
        let e = parse("[[string.sections]]\nname='p'\nkind='pipe'\nod_mm=127.0\nid_mm=130.0\nlength_m=3000.0\n[[string.sections]]\nname='b'\nkind='bit'\nod_mm=215.9\nid_mm=0.0\nlength_m=0.3\n", "f.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("string.sections[0].id_mm"), "{e}");
    }

    #[test]
    fn conventional_variant_replaces_the_tool() {
        let cfg = Config::default();
        let conv = bha_variant(&cfg, Bha::Conventional, "d").unwrap();
        assert!(!conv.tool.enabled);
        assert!(
            conv.string
                .sections
                .iter()
                .all(|s| s.kind != SectionKind::Tool)
        );
        assert_eq!(conv.string.sections[8].od_mm, 228.6);
        assert_eq!(conv.string.sections[8].length_m, 4.0);
        assert_eq!(conv.string_length_m(), cfg.string_length_m());
        assert!(bha_variant(&conv, Bha::Composite, "d").is_err());
    }
}

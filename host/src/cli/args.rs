//! What several commands share: the `--config` and `--wait` flags ([`ConfigArg`],
//! [`WaitArg`], flattened into each command's arguments) and [`choice`], a value parser that
//! reads a library enum by the enum's own names, so the command line keeps no mirror of it.

use std::path::PathBuf;

use clap::ValueEnum;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use drilltwin_shared::{Config, Interpolation};

use crate::config_file::{self, ConfigFileError};
use crate::link::transport::WaitStrategy;

/// `--config FILE`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ConfigArg {
    /// Configuration file (TOML); keys it leaves out take the embedded defaults (the paper's
    /// case).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

impl ConfigArg {
    /// The configuration (or the embedded default) and where it came from.
    pub fn load(&self) -> Result<(Config, String), ConfigFileError> {
        config_file::load(self.config.as_deref())
    }

    /// [`ConfigArg::load`], checked to be of a compiled element count.
    pub fn load_compiled(&self) -> Result<(Config, String), ConfigFileError> {
        config_file::load_compiled(self.config.as_deref())
    }
}

/// `--wait`.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct WaitArg {
    /// Idle wait strategy of the IPC loops.
    #[arg(long, value_enum, default_value = "spin")]
    pub wait: WaitChoice,
}

/// How the IPC loops wait when idle (`--wait`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WaitChoice {
    /// Busy-poll (lowest latency, burns a core).
    Busy,
    /// Spin 200 µs, then block on the wake-up event (default).
    Spin,
}

impl WaitArg {
    /// The strategy.
    pub fn strategy(self) -> WaitStrategy {
        match self.wait {
            WaitChoice::Busy => WaitStrategy::BusyPoll,
            WaitChoice::Spin => WaitStrategy::default(),
        }
    }

    /// The flag's value, to pass it on to a child process.
    pub fn value(self) -> &'static str {
        match self.wait {
            WaitChoice::Busy => "busy",
            WaitChoice::Spin => "spin",
        }
    }
}

/// A value parser for a library enum: its values `all`, named by `name` (the enum's own names),
/// each with its help line.
pub fn choice<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
    help: fn(T) -> &'static str,
) -> impl TypedValueParser<Value = T> {
    let values: Vec<PossibleValue> = all
        .iter()
        .map(|&v| PossibleValue::new(name(v)).help(help(v)))
        .collect();
    PossibleValuesParser::new(values).try_map(move |s: String| {
        all.iter()
            .copied()
            .find(|&v| name(v) == s)
            .ok_or("not one of the possible values")
    })
}

/// `--interp`: [`Interpolation`] by its names.
pub fn interpolation() -> impl TypedValueParser<Value = Interpolation> {
    choice(&Interpolation::ALL, Interpolation::name, |i| match i {
        Interpolation::Linear => "Linear between samples (default)",
        Interpolation::Hold => "Zero-order hold",
    })
}

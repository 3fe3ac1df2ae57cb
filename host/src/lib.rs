//! # drilltwin-host
//!
//! The std side of drilltwin: the `drilltwin` command line ([`cli`]), the in-process simulation
//! of the paper's case, rig-data ingest ([`ingest`]: CSV, WITS0), recording and replay
//! ([`record`]), spectra and summary metrics ([`analysis`]) and the paper's figures ([`plot`]).
//! Nothing about the physics lives here: every run calls `drilltwin_kernel::Twin::step`.

pub mod analysis;
pub mod cli;
pub mod config_file;
pub mod ingest;
pub mod plot;
pub mod record;
pub mod simulate;
pub mod timeseries;
pub mod twin_any;

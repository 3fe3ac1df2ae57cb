//! # drilltwin-host
//!
//! The std side of drilltwin: the `drilltwin` command line ([`cli`]), the in-process simulation
//! of the paper's case, rig-data ingest ([`ingest`]: CSV, WITS0), recording and replay
//! ([`record`]), spectra and summary metrics ([`analysis`]) and the paper's figures ([`plot`]).
//! Nothing about the physics lives here: every run calls `drilltwin_kernel::Twin::step`.

pub mod analysis;
pub mod ingest;
pub mod ipc;
pub mod live;
pub mod plot;
pub mod record;
pub mod runner;
pub mod timeseries;

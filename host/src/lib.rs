//! # drilltwin-host
//!
//! The std side of drilltwin: the `drilltwin` command line ([`cli`]), the in-process simulation
//! of the paper's case ([`simulate`]), rig-data ingest ([`ingest`]: CSV, WITS0), recording and
//! replay ([`record`]), spectra and summary metrics ([`analysis`]), the paper's figures
//! ([`plot`]) and the live soft sensor over iceoryx2 shared memory ([`ipc`], [`runner`] on the
//! kernel side, [`live`] on the host side) with its processes: [`kernel_cmd`] (`drilltwin
//! kernel`), [`host_cmd`] + [`sources`] (`drilltwin host`), [`run_cmd`] (`drilltwin run`),
//! [`synth`] (synthetic rig streams) and [`replay`] (re-running recordings).
//! [`bench`] has the step and IPC benchmarks behind `drilltwin bench`; [`evaluate`] measures the
//! online estimator against truth data (`drilltwin evaluate`, docs/estimation.md); [`faults`]
//! is a testing aid (a fault-injecting sample source for the live path).
//! Nothing about the physics lives here: every run calls `drilltwin_kernel::Twin::step`.

pub mod bench;
pub mod cli;
pub mod config_file;
pub mod ingest;
pub mod link;
pub mod output;
pub mod record;
pub mod resample;
pub mod rng;
pub mod session;
pub mod simulate;
pub mod source;
pub mod study;
pub mod sys;
pub mod twin_any;

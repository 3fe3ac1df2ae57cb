//! Root package of the drilltwin workspace: owns the workspace-level integration tests and
//! benchmarks and the `drilltwin` binary. It re-exports the three crates for them.
pub use drilltwin_host as host;
pub use drilltwin_kernel as kernel;
pub use drilltwin_shared as shared;

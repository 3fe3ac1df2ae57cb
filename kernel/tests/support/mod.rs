//! Shared helpers of the kernel integration tests.

pub mod rig_script;

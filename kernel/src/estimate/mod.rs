//! What the twin estimates beyond its state, from the state and the surface measurements:
//!
//! * [`severity`] — the stick–slip severity `(max − min) / (2·mean)` of the bit speed over a
//!   sliding window (bounded memory and work);
//! * [`estimator`] — the online estimator configured by `[estimator]`: an impedance-matched
//!   output-injection observer at the top from the measured surface torque, and bounded
//!   identification of the bit law's parameters (μ_c, μ_s from the mean and the break-away
//!   peaks; ε_T, μγ of the depth-of-cut law), of the wall friction scale and of a WOB offset from
//!   the measured torque and hook load (docs/estimation.md; MODEL.md §3.1, §4, §6);
//! * [`reach`] — the estimator's out-of-reach supervisor (issue 15 item 5): a torque misfit the
//!   bounded adaptation cannot explain is detected with hysteresis, and the injection backs off
//!   smoothly to the open-loop boundary.
//!
//! All are a few scalars with a fixed handful of flops per step; the twin applies them in its
//! estimator and output stages (`twin/correct.rs`, `twin/output.rs`).

pub mod estimator;
pub mod reach;
pub mod severity;

//! Physics of the twin against analytic results and the paper's case: modes and wave travel
//! times ([`validation_analytic`]), the time-step fidelity of the default dt ([`dt_fidelity`]),
//! the online estimator ([`estimator`]), and the return to the regime after off-nominal input
//! ([`mixed_recovery`]). One test binary; each file is a module.

#[path = "../common/mod.rs"]
mod common;

mod dt_fidelity;
mod estimator;
mod mixed_recovery;
mod validation_analytic;

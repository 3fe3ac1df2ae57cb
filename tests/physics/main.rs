//! Physics of the twin against analytic results and the paper's case: modes and wave travel
//! times ([`validation_analytic`]), the time-step fidelity of the default dt ([`dt_fidelity`]),
//! the online estimator ([`estimator`]) and its online identification of the bit law against
//! truth of another model family ([`identification`]), and the return to the regime after off-nominal input
//! ([`mixed_recovery`]); the well path by minimum curvature ([`well_path`]), static torque and
//! drag against closed forms ([`tnd_analytic`]), and the twin against the truth simulator of
//! another model family ([`truth_family`]). One test binary; each file is a module.

#[path = "../common/mod.rs"]
mod common;

mod curved_hole;
mod dt_fidelity;
mod estimator;
mod identification;
mod mixed_recovery;
mod tnd_analytic;
mod truth_family;
mod validation_analytic;
mod well_path;

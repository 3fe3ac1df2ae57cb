//! Studies of runs, for people: spectra and the paper's metrics ([`analysis`]), the paper's
//! figures ([`plot`]), the side-by-side table with the paper ([`paper`]), the estimator against
//! hidden-parameter truth twins ([`evaluate`], `drilltwin evaluate`), the top drive and mud motor
//! against the truth crate's ([`drives`], `drilltwin evaluate --drives`), and the twin against the
//! truth of a synthetic run ([`truth_compare`], `drilltwin run`'s summary), and static
//! soft-string torque and drag over the configured survey with its broomstick chart and overlay
//! friction fit ([`tnd`], `drilltwin tnd`).

pub mod analysis;
pub mod drives;
pub mod evaluate;
pub mod paper;
pub mod plot;
pub mod tnd;
pub mod truth_compare;

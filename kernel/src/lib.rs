//! # drilltwin-kernel
//!
//! An onboard digital twin of a rotating drill string: a fixed-size finite-element model of the
//! whole string (axial, torsional and lateral motion, wellbore contact, bit–rock stick–slip, an
//! optional composite axial + torsional impact tool above the bit), stepped at a fixed rate by
//! Newmark-β with a bounded node iteration or a direct block solve. It estimates what no surface
//! sensor sees: bit speed, bit torque, weight on bit, stick state and severity, contact along
//! the string.
//!
//! `#![no_std]`, no allocation, no panics on any input, deterministic. All state lives in
//! fixed-size arrays sized by the const generic `N` (the number of elements).
//!
//! ## Layers, bottom-up
//!
//! A module uses only modules of strictly lower layers (and `drilltwin-shared`);
//! `kernel/tests/layering.rs` reads this table and every `crate::` / `super::` path under
//! `src/` and fails on an edge that goes up or sideways.
//!
//! | layer | modules | what | MODEL.md |
//! |---|---|---|---|
//! | 0 | [`newmark`], [`solver`] | the numerics: Newmark-β constants, predictor and update, generic over a scalar and the lateral 4-vector; pure linear algebra of the Newmark-effective system (scalar and 4×4-block tridiagonal chains, Thomas and block-Thomas factorisations, static condensation onto the bit, the 5×5 inverse), which knows nothing of the twin | §7, §8.4 |
//! | 1 | [`loads`], [`estimate`], [`well`], [`feed`], [`operation`], [`top_drive`], [`motor`] | the laws, each a pure function of local state: bit–rock (rock spring / applied WOB, stick/slip; or the depth-of-cut law `loads::cutting`, set-valued and exact on the bit's rows, with its bottom-hole profile indexed by bit angle), Hertz–Coulomb wellbore contact, impact-tool pulses; the stick–slip severity window and the online estimator (output injection at the top, bounded friction and WOB adaptation, and its out-of-reach supervisor `estimate::reach`: a misfit the bounded adaptation cannot absorb, detected with hysteresis and a reason code, backs the injection off to the open-loop boundary; docs/estimation.md); the well path (minimum curvature through the survey: inclination, azimuth, TVD, curvature per measured depth) and the hole sections by depth; the axial top feed (an auto-driller-like, rate-bounded two-stage low-pass from the WOB set-point to the top's position and speed, and off bottom its lift mode following the block); the rig's operating state from the surface channels (drilling, off bottom, in slips, tripping, pumps; filtered, with hysteresis and a minimum dwell); the top drive as a machine (drive inertia, PI speed controller with torque limit and anti-windup, soft torque; backward Euler); the mud motor's data-sheet line (speed ∝ flow, torque ∝ ΔP, leakage ∝ ΔP) | §3.1, §3.2, §4, §5, §6; issue 13; issue 14; issue 15 items 1, 2, 3; PHYSICS-REVIEW §C1 |
//! | 2 | [`model`] | validated configuration → the immutable SI model on the fixed mesh (mesher, section properties, walls, bit law, tool, probes) and the element matrices | §1, §2, §9 |
//! | 3 | [`twin`] | `Twin<N>`: owns model and state; [`Twin::step`] is its list of stages, one file each under `twin/`: input → estimator → top drive → assemble → solve (`twin/solve/`: node iteration, direct) → update → output, with recovery, and the re-mesh of the string to the rig's length at a connection (`twin/remesh.rs`) | §3.1, §7, §8 |
//!
//! ## Units
//!
//! SI everywhere inside the kernel. Configuration units (mm, kN, rpm, …) are converted where the
//! configuration is read into parameters, through `drilltwin_shared::units`:
//! [`model::Model::new`], [`loads::tool::Pulses::from_config`] (which it calls) and
//! [`estimate::estimator::Params::new`] (which the twin calls). Nothing downstream of them sees
//! another unit. Wire types come from `drilltwin-shared` and carry the unit in every name.
#![no_std]
#![deny(missing_docs)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
// Index loops over several parallel fixed-size arrays read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod estimate;
pub mod feed;
pub mod loads;
pub mod model;
pub mod motor;
pub mod newmark;
pub mod operation;
pub mod solver;
pub mod top_drive;
pub mod twin;
pub mod well;

pub use drilltwin_shared::config::{Config, ConfigError};
pub use drilltwin_shared::wire::{Estimate, Health, SurfaceInput};
pub use twin::{NodeState, Probe, Twin};

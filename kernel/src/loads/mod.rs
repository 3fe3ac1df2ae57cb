//! The nonlinear or time-dependent loads on the string, each a pure function of local
//! state (no knowledge of the twin, the mesh or the solver):
//!
//! * [`bit`] — bit–rock interaction: the unilateral rock spring or applied WOB (MODEL.md §3.2)
//!   and the velocity-weakening stick/slip torque with a true stick phase (§4), as node-local
//!   solves of the bit's row;
//! * [`cutting`] — the depth-of-cut bit law (Richard–Germay–Detournay: cutting ∝ depth of cut,
//!   wear-flat friction; issue 15 item 1), set-valued and solved exactly on the bit's rows, and
//!   its bottom-hole profile (a fixed-size ring buffer of past bit positions indexed by bit
//!   angle: the delay of one blade passage);
//! * [`contact`] — Hertz–Coulomb wellbore contact at a node, with its tangents (§6, eqs. 6–8);
//! * [`tool`] — the composite impact tool's axial and torsional pulses (§5, eqs. 1, 2, 4).

pub mod bit;
pub mod contact;
pub mod cutting;
pub mod tool;

//! The string placed in the well: the minimum-curvature path and the hole section sampled at
//! every node (issue 13 item 2; [`crate::well`] for the path and hole themselves).
//!
//! MODEL.md has no section for it (the paper's well is vertical). Per node `i` at measured
//! depth `s_i` it holds the inclination `i` (as sin i), the curvature vector of the centre line
//! in the node's own lateral frame — high side `h` (the lateral DOF `v`) and right `r` (the
//! lateral DOF `w`; `(t, h, r)` is right-handed with `t` the down-hole tangent, the string's
//! axis x) — and the TVD, from which each element's mean `cos i = ΔTVD / L` follows (so the
//! axial weight of the string integrates to `q · ΔTVD` along the path exactly). The lateral DOFs
//! stay relative to the hole's centre line, each in its node's (h, r) frame; the frames' twist
//! between nodes (a turning hole: `da · cos i` per element) is neglected, exact for a planar
//! well such as `examples/deviated.toml`.
//!
//! The loads built on it (soft string, Johancsik et al. SPE 11380, 1984; Aadnøy et al. JCPT
//! 49(10), 2010): per node, over its tributary length, the lateral weight `−q sin i` toward the
//! low side and the effective tension × curvature `T κ` toward the inside of the bend
//! (`Twin::hole_loads`), the axial weight `q cos i` on the axial chain
//! (`System::assemble`). Built once in [`crate::model::Model::new`] with [`crate::well::Well::sample`]
//! (no allocation); the string is not re-placed while it runs (its node depths are the
//! configured string's: a trip of metres moves the geometry under the nodes negligibly).

use crate::well::{Well, WellPoint};

/// The path at the nodes (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement<const N: usize> {
    /// sin i at each node.
    pub sin_inc: [f64; N],
    /// Curvature of the centre line (high side, right) at each node, 1/m.
    pub curvature: [[f64; 2]; N],
    /// TVD of each node, m.
    pub tvd: [f64; N],
}

impl<const N: usize> Placement<N> {
    /// Sample `well` at the node depths `depth` (increasing); returns the placement and the
    /// well points (hole section per node).
    pub fn sample(well: &Well, depth: &[f64; N]) -> (Self, [WellPoint; N]) {
        let mut pts = [WellPoint::default(); N];
        well.sample(depth, &mut pts);
        let mut p = Self {
            sin_inc: [0.0; N],
            curvature: [[0.0; 2]; N],
            tvd: [0.0; N],
        };
        for (i, w) in pts.iter().enumerate() {
            p.sin_inc[i] = libm::sin(w.path.inc);
            p.curvature[i] = [w.path.curvature_high_side, w.path.curvature_right];
            p.tvd[i] = w.path.tvd;
        }
        (p, pts)
    }

    /// ΔTVD of element `e` (from node e − 1, the wellhead at TVD 0 for e = 0, to node e), m.
    pub fn delta_tvd(&self, e: usize) -> f64 {
        let above = if e > 0 { self.tvd[e - 1] } else { 0.0 };
        self.tvd[e] - above
    }
}

//! The string placed in the well: the minimum-curvature path and the hole section sampled at
//! every node (issue 13 item 2; [`crate::well`] for the path and hole themselves).
//!
//! MODEL.md has no section for it (the paper's well is vertical). Per node `i` at measured
//! depth `s_i` it holds the inclination `i` (as sin i), the TVD — from which each element's
//! mean `cos i = ΔTVD / L` follows, so the axial weight of the string integrates to `q · ΔTVD`
//! along the path exactly — and the bend of the centre line over the node's two half elements
//! in the node's own lateral frame, high side `h` (the lateral DOF `v`) and right `r` (the
//! lateral DOF `w`; `(t, h, r)` is right-handed with `t` the down-hole tangent, the string's
//! axis x): `b↑ = (t_i − t(m_i))·(h, r)` and `b↓ = (t(m_{i+1}) − t_i)·(h, r)`, with `m_e` the
//! midpoint of element e. These are `∫κ ds` over each half element (the finite form of the
//! soft-string `T κ` load: `N_e b` is exact for a constant tension over the half element
//! however long it is, where `κ(s_i) · L/2` is not — a 214 m pipe element of the 64-element
//! mesh spans a third of the 600 m build). The lateral DOFs stay relative to the hole's centre
//! line, each in its node's (h, r) frame; the frames' twist between nodes (a turning hole:
//! `da · cos i` per element) is neglected, exact for a planar well such as
//! `examples/deviated.toml`. Where the hole is vertical the high side is taken at the node's
//! azimuth (north when 0).
//!
//! The loads built on it (soft string, Johancsik et al. SPE 11380, 1984; Aadnøy et al. JCPT
//! 49(10), 2010): per node the lateral weight `−q sin i · ℓ_i` toward the low side (ℓ_i its
//! tributary length) and the effective tension × curvature `N↑ b↑ + N↓ b↓` toward the inside of
//! the bend (`Twin::hole_loads`), the axial weight `q ΔTVD/2` per element end on the axial chain
//! (`System::assemble`). Built once in [`crate::model::Model::new`] with
//! [`crate::well::Well::sample`] and a path cursor over the element midpoints (no allocation);
//! the string is not re-placed while it runs (its node depths are the configured string's: a
//! trip of metres moves the geometry under the nodes negligibly).

use crate::well::{Well, WellPoint};

/// The path at the nodes (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement<const N: usize> {
    /// sin i at each node.
    pub sin_inc: [f64; N],
    /// Bend of the centre line over the half element above each node, (high side, right):
    /// `(t_i − t(m_i))·(h_i, r_i)`, rad.
    pub bend_above: [[f64; 2]; N],
    /// Bend over the half element below each node: `(t(m_{i+1}) − t_i)·(h_i, r_i)`, rad (zero at
    /// the bit).
    pub bend_below: [[f64; 2]; N],
    /// TVD of each node, m.
    pub tvd: [f64; N],
}

#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

impl<const N: usize> Placement<N> {
    /// Sample `well` at the node depths `depth` (increasing; node −1, the wellhead, at MD 0);
    /// returns the placement and the well points (hole section per node).
    pub fn sample(well: &Well, depth: &[f64; N]) -> (Self, [WellPoint; N]) {
        let mut pts = [WellPoint::default(); N];
        well.sample(depth, &mut pts);
        let mut p = Self {
            sin_inc: [0.0; N],
            bend_above: [[0.0; 2]; N],
            bend_below: [[0.0; 2]; N],
            tvd: [0.0; N],
        };
        let mut mids = well.path.cursor();
        for (i, w) in pts.iter().enumerate() {
            let (si, ci) = (libm::sin(w.path.inc), libm::cos(w.path.inc));
            let (sa, ca) = (libm::sin(w.path.azi), libm::cos(w.path.azi));
            let h = [ci * ca, ci * sa, -si];
            let r = [-sa, ca, 0.0];
            let top = if i > 0 { depth[i - 1] } else { 0.0 };
            let t_node = w.path.tangent;
            let above = sub(t_node, mids.at(0.5 * (top + depth[i])).tangent);
            p.bend_above[i] = [dot(above, h), dot(above, r)];
            if i + 1 < N {
                let below = sub(mids.at(0.5 * (depth[i] + depth[i + 1])).tangent, t_node);
                p.bend_below[i] = [dot(below, h), dot(below, r)];
            }
            p.sin_inc[i] = si;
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

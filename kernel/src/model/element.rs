//! Element matrices of the 2-node, 12-DOF Euler–Bernoulli drill-string beam (MODEL.md §1.2, §2).
//!
//! The 12 element DOFs `[u v w θx θy θz]₁,₂` split exactly into three uncoupled groups in every
//! linear and geometric matrix of MODEL.md: axial u (2×2), torsion θx (2×2) and lateral
//! `[v w θy θz]` (8×8, both bending planes plus the torsion–flexure coupling). The kernel stores
//! and solves each group separately, which is the same 6×6 node block with its known zero pattern.
//!
//! Lateral DOF order inside a node: `[v, w, θy, θz]` (indices 0..4); an element's lateral vector is
//! node 1 then node 2 (0..8). The x–y plane uses (v, θz), the x–z plane (w, θy) with the sign map
//! S = diag(1, −1, 1, −1) because θy = −w′ (MODEL.md §0, §1.2).

use nalgebra::SMatrix;

/// 8×8 lateral element matrix.
pub type M8 = SMatrix<f64, 8, 8>;

/// Lateral element indices of the x–y plane DOFs (v1, θz1, v2, θz2).
const XY: [usize; 4] = [0, 3, 4, 7];
/// Lateral element indices of the x–z plane DOFs (w1, θy1, w2, θy2).
const XZ: [usize; 4] = [1, 2, 5, 6];
/// Sign map for the x–z plane (θy = −w′).
const S: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Place a 4×4 bending-plane matrix (x–y form) into both planes of an 8×8 lateral matrix.
fn both_planes(kb: &[[f64; 4]; 4]) -> M8 {
    let mut m = M8::zeros();
    for a in 0..4 {
        for b in 0..4 {
            m[(XY[a], XY[b])] = kb[a][b];
            m[(XZ[a], XZ[b])] = S[a] * S[b] * kb[a][b];
        }
    }
    m
}

/// Axial (or torsional) 2-node stiffness coefficient: `K = k·[[1,−1],[−1,1]]`, k = EA/L (GJ/L).
#[inline]
pub fn bar_stiffness(modulus_times_area: f64, length: f64) -> f64 {
    modulus_times_area / length
}

/// Axial (or torsional) 2-node mass as (diagonal, off-diagonal) entries for a mass per length
/// `mu` (ρA or ρJ): consistent `μL/6·[[2,1],[1,2]]` or lumped `μL/2·I` (MODEL.md §1.2).
#[inline]
pub fn bar_mass(mu: f64, length: f64, consistent: bool) -> (f64, f64) {
    if consistent {
        (mu * length / 3.0, mu * length / 6.0)
    } else {
        (mu * length / 2.0, 0.0)
    }
}

/// Bending stiffness of both planes (MODEL.md §1.2 K_b, and S·K_b·S for x–z).
pub fn bending_stiffness(ei: f64, l: f64) -> M8 {
    let c = ei / (l * l * l);
    let kb = [
        [12.0 * c, 6.0 * l * c, -12.0 * c, 6.0 * l * c],
        [6.0 * l * c, 4.0 * l * l * c, -6.0 * l * c, 2.0 * l * l * c],
        [-12.0 * c, -6.0 * l * c, 12.0 * c, -6.0 * l * c],
        [6.0 * l * c, 2.0 * l * l * c, -6.0 * l * c, 4.0 * l * l * c],
    ];
    both_planes(&kb)
}

/// Lateral mass of both planes for mass per length `m_lat` (steel + internal mud + added mass):
/// consistent `m L/420·[…]` (MODEL.md §1.2 M_b) or lumped HRZ (translations mL/2, rotations
/// mL³/78, i.e. the consistent diagonal scaled to the element mass).
pub fn lateral_mass(m_lat: f64, l: f64, consistent: bool) -> M8 {
    if consistent {
        let c = m_lat * l / 420.0;
        let mb = [
            [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
            [
                22.0 * l * c,
                4.0 * l * l * c,
                13.0 * l * c,
                -3.0 * l * l * c,
            ],
            [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
            [
                -13.0 * l * c,
                -3.0 * l * l * c,
                -22.0 * l * c,
                4.0 * l * l * c,
            ],
        ];
        both_planes(&mb)
    } else {
        let t = m_lat * l / 2.0;
        let r = m_lat * l * l * l / 78.0;
        let mb = [
            [t, 0.0, 0.0, 0.0],
            [0.0, r, 0.0, 0.0],
            [0.0, 0.0, t, 0.0],
            [0.0, 0.0, 0.0, r],
        ];
        both_planes(&mb)
    }
}

/// Geometric (axial force–flexure) stiffness for an axial force varying linearly from `n1` at node
/// 1 to `n2` at node 2, tension positive (MODEL.md §2.1, `K_G = ∫ N N′ᵀN′ dx`).
pub fn geometric_axial(n1: f64, n2: f64, l: f64) -> M8 {
    let s = n1 + n2;
    let kb = [
        [
            3.0 * s / (5.0 * l),
            n2 / 10.0,
            -3.0 * s / (5.0 * l),
            n1 / 10.0,
        ],
        [
            n2 / 10.0,
            l * (3.0 * n1 + n2) / 30.0,
            -n2 / 10.0,
            -l * s / 60.0,
        ],
        [
            -3.0 * s / (5.0 * l),
            -n2 / 10.0,
            3.0 * s / (5.0 * l),
            -n1 / 10.0,
        ],
        [
            n1 / 10.0,
            -l * s / 60.0,
            -n1 / 10.0,
            l * (n1 + 3.0 * n2) / 30.0,
        ],
    ];
    both_planes(&kb)
}

/// Torsion–flexure coupling stiffness for element torque `t` (MODEL.md §2.2, from
/// `U_T = (T/2) ∫ (v′w″ − w′v″) dx`; validated by the Greenhill load 8.9868 EI/L).
pub fn geometric_torsion(t: f64, l: f64) -> M8 {
    // (row, col, value) in lateral element indices: v1 0, w1 1, θy1 2, θz1 3, v2 4, w2 5, θy2 6, θz2 7.
    let a = t / l;
    let h = t / 2.0;
    let entries = [
        (0, 2, -a),
        (0, 6, a),
        (1, 3, -a),
        (1, 7, a),
        (2, 4, a),
        (2, 7, -h),
        (3, 5, a),
        (3, 6, h),
        (4, 6, -a),
        (5, 7, -a),
    ];
    let mut m = M8::zeros();
    for (r, c, v) in entries {
        m[(r, c)] = v;
        m[(c, r)] = v;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_symmetric_and_rigid_modes() {
        let l = 3.0;
        for m in [
            bending_stiffness(2.0e6, l),
            lateral_mass(300.0, l, true),
            lateral_mass(300.0, l, false),
            geometric_axial(1.0e5, 0.8e5, l),
            geometric_torsion(2.0e3, l),
        ] {
            assert!((m - m.transpose()).norm() < 1e-9 * m.norm().max(1.0));
        }
        // Rigid translation in v carries no bending strain energy.
        let k = bending_stiffness(2.0e6, l);
        let mut rigid = nalgebra::SVector::<f64, 8>::zeros();
        rigid[0] = 1.0;
        rigid[4] = 1.0;
        assert!((k * rigid).norm() < 1e-6);
        // Lateral consistent mass integrates to the element mass in each plane.
        let m = lateral_mass(300.0, l, true);
        let mut v = nalgebra::SVector::<f64, 8>::zeros();
        v[1] = 1.0;
        v[5] = 1.0;
        assert!(((v.transpose() * m * v)[0] - 900.0).abs() < 1e-9);
    }

    #[test]
    fn uniform_geometric_matches_przemieniecki() {
        let (n, l) = (1.0e4, 2.0);
        let g = geometric_axial(n, n, l);
        let c = n / (30.0 * l);
        assert!((g[(0, 0)] - 36.0 * c).abs() < 1e-9);
        assert!((g[(0, 3)] - 3.0 * l * c).abs() < 1e-9);
        assert!((g[(3, 3)] - 4.0 * l * l * c).abs() < 1e-9);
        assert!((g[(3, 7)] + l * l * c).abs() < 1e-9);
    }
}

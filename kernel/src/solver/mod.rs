//! Solvers for the Newmark-effective system `K̂ u = R̂` (MODEL.md §8): the paper's bounded node
//! iteration ([`node_iteration`], symmetric block Gauss–Seidel with the local nonlinearities
//! inside the sweep) and the block-tridiagonal direct solve ([`direct`], block Thomas with the
//! local nonlinearities linearised at the current iterate). Both stop at the configured sweep
//! bound and report the final increment; both converge to the same fixed point.
//!
//! The system is stored per DOF group (see [`crate::element`]): scalar tridiagonal chains for
//! axial u and torsion φ, and a 4×4 block-tridiagonal chain for the lateral DOFs.

pub mod direct;
pub mod node_iteration;

use nalgebra::{SMatrix, SVector};

/// Lateral node vector `[v, w, θy, θz]`.
pub type V4 = SVector<f64, 4>;
/// Lateral node block.
pub type M4 = SMatrix<f64, 4, 4>;

/// A symmetric scalar tridiagonal matrix over the N free nodes. `o[i]` couples node `i − 1` and
/// node `i`; `o[0]` couples node 0 to the (prescribed) wellhead and is kept for reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain<const N: usize> {
    /// Diagonal.
    pub d: [f64; N],
    /// Off-diagonal to the node above.
    pub o: [f64; N],
}

impl<const N: usize> Chain<N> {
    /// All zeros.
    pub fn zeros() -> Self {
        Self {
            d: [0.0; N],
            o: [0.0; N],
        }
    }

    /// `(A x)_i` for the free nodes (the wellhead value is zero).
    #[inline]
    pub fn row_mul(&self, x: &[f64; N], i: usize) -> f64 {
        let mut s = self.d[i] * x[i];
        if i > 0 {
            s += self.o[i] * x[i - 1];
        }
        if i + 1 < N {
            s += self.o[i + 1] * x[i + 1];
        }
        s
    }

    /// Off-diagonal part of row i times x (everything but the diagonal).
    #[inline]
    pub fn off_mul(&self, x: &[f64; N], i: usize) -> f64 {
        let mut s = 0.0;
        if i > 0 {
            s += self.o[i] * x[i - 1];
        }
        if i + 1 < N {
            s += self.o[i + 1] * x[i + 1];
        }
        s
    }
}

/// A symmetric 4×4-block tridiagonal matrix. `o[i]` is the block with rows of node `i − 1` and
/// columns of node `i` (the block below the diagonal is its transpose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blocks<const N: usize> {
    /// Diagonal blocks.
    pub d: [M4; N],
    /// Blocks coupling to the node above.
    pub o: [M4; N],
}

impl<const N: usize> Blocks<N> {
    /// All zeros.
    pub fn zeros() -> Self {
        Self {
            d: [M4::zeros(); N],
            o: [M4::zeros(); N],
        }
    }

    /// `(A x)_i`.
    #[inline]
    pub fn row_mul(&self, x: &[V4; N], i: usize) -> V4 {
        self.d[i] * x[i] + self.off_mul(x, i)
    }

    /// Off-diagonal part of row i times x.
    #[inline]
    pub fn off_mul(&self, x: &[V4; N], i: usize) -> V4 {
        let mut s = V4::zeros();
        if i > 0 {
            s += self.o[i].tr_mul(&x[i - 1]);
        }
        if i + 1 < N {
            s += self.o[i + 1] * x[i + 1];
        }
        s
    }
}

/// Scalar Thomas solve of `(d, o)` with right-hand side `rhs`; if `fixed_last` is set, the last
/// row is replaced by `x[N−1] = value` (a stuck bit). `work` is scratch. Returns `false` on a
/// zero or non-finite pivot (the caller flags the step).
pub fn thomas<const N: usize>(
    d: &[f64; N],
    o: &[f64; N],
    rhs: &[f64; N],
    fixed_last: Option<f64>,
    x: &mut [f64; N],
    work: &mut [f64; N],
) -> bool {
    if N == 0 {
        return true;
    }
    // work = modified super-diagonal c', x = modified rhs g.
    let mut denom = d[0];
    let mut ok = true;
    for i in 0..N {
        let last = i + 1 == N;
        let (di, sub, r) = match (last, fixed_last) {
            (true, Some(v)) => (1.0, 0.0, v),
            _ => (d[i], if i > 0 { o[i] } else { 0.0 }, rhs[i]),
        };
        let (cprev, gprev) = if i > 0 {
            (work[i - 1], x[i - 1])
        } else {
            (0.0, 0.0)
        };
        denom = di - sub * cprev;
        if denom == 0.0 || !denom.is_finite() {
            ok = false;
            denom = if di != 0.0 { di } else { 1.0 };
        }
        work[i] = if last { 0.0 } else { o[i + 1] / denom };
        x[i] = (r - sub * gprev) / denom;
    }
    let _ = denom;
    for i in (0..N.saturating_sub(1)).rev() {
        x[i] -= work[i] * x[i + 1];
    }
    ok
}

/// The constant part of a scalar Thomas factorisation: for rows 0..N−1 (all but the last, which
/// carries the bit and changes from iteration to iteration) the reciprocal pivots and the
/// modified super-diagonal. Computed once per matrix; a solve is then multiplications only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factor<const N: usize> {
    /// 1 / pivot of rows 0..N−1.
    pub inv: [f64; N],
    /// Modified super-diagonal c'_i = o[i+1] / pivot_i of rows 0..N−1.
    pub cp: [f64; N],
}

impl<const N: usize> Factor<N> {
    /// Factor the first N − 1 rows of `(d, o)`.
    pub fn new(d: &[f64; N], o: &[f64; N]) -> Self {
        let mut f = Self {
            inv: [0.0; N],
            cp: [0.0; N],
        };
        for i in 0..N.saturating_sub(1) {
            let piv = if i == 0 {
                d[0]
            } else {
                d[i] - o[i] * f.cp[i - 1]
            };
            f.inv[i] = if piv != 0.0 && piv.is_finite() {
                1.0 / piv
            } else {
                0.0
            };
            f.cp[i] = o[i + 1] * f.inv[i];
        }
        f
    }

    /// Solve `(d, o) x = rhs` where only the last diagonal may differ from the factored matrix
    /// (`d_last`), or the last row is fixed to `x[N−1] = v`. Same result as [`thomas`] up to
    /// rounding.
    pub fn solve(
        &self,
        o: &[f64; N],
        rhs: &[f64; N],
        d_last: f64,
        fixed_last: Option<f64>,
        x: &mut [f64; N],
    ) {
        if N == 0 {
            return;
        }
        let last = N - 1;
        for i in 0..last {
            x[i] = if i == 0 {
                rhs[0] * self.inv[0]
            } else {
                (rhs[i] - o[i] * x[i - 1]) * self.inv[i]
            };
        }
        x[last] = match fixed_last {
            Some(v) => v,
            None if last == 0 => rhs[0] / d_last,
            None => (rhs[last] - o[last] * x[last - 1]) / (d_last - o[last] * self.cp[last - 1]),
        };
        for i in (0..last).rev() {
            x[i] -= self.cp[i] * x[i + 1];
        }
    }
}

/// Block-Thomas factorisation of a [`Blocks`] matrix: `sinv[i] = S_i⁻¹`, `w[i] = o[i]ᵀ S_{i−1}⁻¹`
/// with `S_0 = D_0`, `S_i = D_i − w[i] o[i]`. Returns `false` if a pivot is singular.
pub fn block_factor<const N: usize>(
    d: &[M4; N],
    o: &[M4; N],
    sinv: &mut [M4; N],
    w: &mut [M4; N],
) -> bool {
    let mut ok = true;
    for i in 0..N {
        let s = if i == 0 {
            d[0]
        } else {
            w[i] = o[i].transpose() * sinv[i - 1];
            d[i] - w[i] * o[i]
        };
        match s.try_inverse() {
            Some(inv) => sinv[i] = inv,
            None => {
                ok = false;
                sinv[i] = M4::zeros();
            }
        }
    }
    ok
}

/// Solve with a factorisation from [`block_factor`].
pub fn block_solve<const N: usize>(
    o: &[M4; N],
    sinv: &[M4; N],
    w: &[M4; N],
    rhs: &[V4; N],
    x: &mut [V4; N],
) {
    for i in 0..N {
        x[i] = if i == 0 {
            rhs[0]
        } else {
            rhs[i] - w[i] * x[i - 1]
        };
    }
    for i in (0..N).rev() {
        let g = if i + 1 < N {
            x[i] - o[i + 1] * x[i + 1]
        } else {
            x[i]
        };
        x[i] = sinv[i] * g;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thomas_matches_dense() {
        const N: usize = 6;
        let d = [4.0, 5.0, 6.0, 5.0, 4.0, 7.0];
        let o = [-1.0, -1.5, -2.0, -1.0, -0.5, -2.5];
        let rhs = [1.0, 2.0, -1.0, 0.5, 3.0, -2.0];
        let mut x = [0.0; N];
        let mut w = [0.0; N];
        assert!(thomas(&d, &o, &rhs, None, &mut x, &mut w));
        let c = Chain { d, o };
        for i in 0..N {
            assert!((c.row_mul(&x, i) - rhs[i]).abs() < 1e-12);
        }
        // fixed last row
        assert!(thomas(&d, &o, &rhs, Some(0.25), &mut x, &mut w));
        assert!((x[N - 1] - 0.25).abs() < 1e-15);
        for i in 0..N - 1 {
            assert!((c.row_mul(&x, i) - rhs[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn prefactored_thomas_matches_full_thomas() {
        const N: usize = 7;
        let d = [4.0, 5.0, 6.0, 5.0, 4.0, 7.0, 3.0];
        let o = [-1.0, -1.5, -2.0, -1.0, -0.5, -2.5, -1.2];
        let rhs = [1.0, 2.0, -1.0, 0.5, 3.0, -2.0, 0.7];
        let f = Factor::new(&d, &o);
        let (mut a, mut b, mut w) = ([0.0; N], [0.0; N], [0.0; N]);
        for (d_last, fixed) in [(3.0, None), (9.5, None), (3.0, Some(0.4))] {
            let mut dd = d;
            dd[N - 1] = d_last;
            thomas(&dd, &o, &rhs, fixed, &mut a, &mut w);
            f.solve(&o, &rhs, d_last, fixed, &mut b);
            for i in 0..N {
                assert!((a[i] - b[i]).abs() < 1e-13, "{i}: {} vs {}", a[i], b[i]);
            }
        }
    }

    #[test]
    fn block_thomas_matches_row_products() {
        const N: usize = 5;
        let mut a = Blocks::<N>::zeros();
        for i in 0..N {
            a.d[i] = M4::from_fn(|r, c| {
                if r == c {
                    10.0 + i as f64
                } else {
                    0.3 * ((r + 2 * c + i) % 3) as f64
                }
            });
            a.d[i] = 0.5 * (a.d[i] + a.d[i].transpose());
            a.o[i] = M4::from_fn(|r, c| -0.7 + 0.1 * (r as f64) - 0.05 * (c as f64));
        }
        let rhs: [V4; N] = core::array::from_fn(|i| V4::new(1.0, -2.0 + i as f64, 0.5, 3.0));
        let mut sinv = [M4::zeros(); N];
        let mut w = [M4::zeros(); N];
        assert!(block_factor(&a.d, &a.o, &mut sinv, &mut w));
        let mut x = [V4::zeros(); N];
        block_solve(&a.o, &sinv, &w, &rhs, &mut x);
        for i in 0..N {
            assert!((a.row_mul(&x, i) - rhs[i]).norm() < 1e-10);
        }
    }
}

//! Pure linear algebra of the Newmark-effective system `K̂ u = R̂` (MODEL.md §8.4), with no
//! knowledge of the twin: the system is stored per DOF group (see
//! [`crate::model::element`]) as scalar symmetric tridiagonal chains ([`Chain`], axial u and
//! torsion φ) and a symmetric 4×4-block tridiagonal chain ([`Blocks`], the lateral DOFs);
//! [`thomas`] and the prefactored [`Factor`] (with static condensation onto the last node, the
//! bit) solve the chains, [`block_factor`] / [`block_solve`] the block chain, and [`inverse5`]
//! inverts the 5×5 blocks of the coupled torsion + lateral contact rows. The solvers that use
//! them, with the bit and contact laws inside, are stages of the twin (`twin/solve/`).

use nalgebra::{SMatrix, SVector};

/// Lateral node vector `[v, w, θy, θz]`.
pub type V4 = SVector<f64, 4>;
/// Lateral node block.
pub type M4 = SMatrix<f64, 4, 4>;
/// Coupled torsion + lateral node vector `[φ, v, w, θy, θz]` (a wall-contact row of the direct
/// solver, where the friction couples the spin and the lateral motion).
pub type V5 = SVector<f64, 5>;
/// Coupled torsion + lateral node block.
pub type M5 = SMatrix<f64, 5, 5>;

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

    /// Static condensation onto the last node (MODEL.md §8.4): forward-eliminate `rhs` through
    /// the factored rows into `g` and return `(k̂_c, b_c)`, the last row with every node above it
    /// eliminated, so that `k̂_c x_last = b_c − load(x_last)` is the *exact* scalar equation of
    /// the last node (the bit) for any node-local load law. `d_last` is the last diagonal. Finish
    /// with [`Factor::back_substitute`] once `x_last` is known.
    pub fn condense(
        &self,
        o: &[f64; N],
        rhs: &[f64; N],
        d_last: f64,
        g: &mut [f64; N],
    ) -> (f64, f64) {
        if N == 0 {
            return (1.0, 0.0);
        }
        let last = N - 1;
        for i in 0..last {
            g[i] = if i == 0 {
                rhs[0] * self.inv[0]
            } else {
                (rhs[i] - o[i] * g[i - 1]) * self.inv[i]
            };
        }
        if last == 0 {
            (d_last, rhs[0])
        } else {
            (
                d_last - o[last] * self.cp[last - 1],
                rhs[last] - o[last] * g[last - 1],
            )
        }
    }

    /// Back substitution after [`Factor::condense`]: `g` becomes the solution with last value
    /// `x_last`.
    pub fn back_substitute(&self, g: &mut [f64; N], x_last: f64) {
        if N == 0 {
            return;
        }
        let last = N - 1;
        g[last] = x_last;
        for i in (0..last).rev() {
            g[i] -= self.cp[i] * g[i + 1];
        }
    }

    /// Re-factor rows `first..N−1` for the diagonal `d` (rows above `first` must already hold
    /// the factorisation of a matrix that agrees with `d` there). Work is proportional to the
    /// rows below `first`: a diagonal change near the bit costs only those rows.
    pub fn refactor_from(&mut self, d: &[f64; N], o: &[f64; N], first: usize) {
        for i in first..N.saturating_sub(1) {
            let piv = if i == 0 {
                d[0]
            } else {
                d[i] - o[i] * self.cp[i - 1]
            };
            self.inv[i] = if piv != 0.0 && piv.is_finite() {
                1.0 / piv
            } else {
                0.0
            };
            self.cp[i] = o[i + 1] * self.inv[i];
        }
    }
}

/// Inverse of a 5×5 block by Gauss–Jordan elimination with partial pivoting, in fixed-size
/// loops (the coupled contact chain of the direct solver inverts one per row; nalgebra's general
/// `try_inverse` for sizes above 4 goes through a heavier LU path). `None` if a pivot is zero or
/// not finite.
pub fn inverse5(m: &M5) -> Option<M5> {
    let mut a = *m;
    let mut inv = M5::identity();
    for c in 0..5 {
        let mut p = c;
        let mut best = libm::fabs(a[(c, c)]);
        for r in c + 1..5 {
            let v = libm::fabs(a[(r, c)]);
            if v > best {
                best = v;
                p = r;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        if p != c {
            a.swap_rows(p, c);
            inv.swap_rows(p, c);
        }
        let d = 1.0 / a[(c, c)];
        for k in 0..5 {
            a[(c, k)] *= d;
            inv[(c, k)] *= d;
        }
        for r in 0..5 {
            if r != c {
                let f = a[(r, c)];
                if f != 0.0 {
                    for k in 0..5 {
                        a[(r, k)] -= f * a[(c, k)];
                        inv[(r, k)] -= f * inv[(c, k)];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// Block-Thomas factorisation of a [`Blocks`] matrix: `sinv[i] = S_i⁻¹`, `w[i] = o[i]ᵀ S_{i−1}⁻¹`
/// with `S_0 = D_0`, `S_i = D_i − w[i] o[i]`. Returns `false` if a pivot is singular.
pub fn block_factor<const N: usize>(
    d: &[M4; N],
    o: &[M4; N],
    sinv: &mut [M4; N],
    w: &mut [M4; N],
) -> bool {
    block_factor_from(d, o, sinv, w, 0)
}

/// [`block_factor`] of rows `first..N` only: rows above `first` must already hold the
/// factorisation of a matrix that agrees with `d` there (a change of the diagonal blocks from
/// row `first` down — wall contact in the BHA — costs only those rows). `d` is read from
/// `first` on.
pub fn block_factor_from<const N: usize>(
    d: &[M4; N],
    o: &[M4; N],
    sinv: &mut [M4; N],
    w: &mut [M4; N],
    first: usize,
) -> bool {
    block_factor_rows(d, o, sinv, w, first, N)
}

/// [`block_factor_from`] of rows `first..end` only (`end` ≤ N): the rows above a coupled
/// wall-contact part of the chain (the direct solver's coupled contact rows).
pub fn block_factor_rows<const N: usize>(
    d: &[M4; N],
    o: &[M4; N],
    sinv: &mut [M4; N],
    w: &mut [M4; N],
    first: usize,
    end: usize,
) -> bool {
    let mut ok = true;
    for i in first..end.min(N) {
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
    fn condensed_last_row_solves_the_chain_exactly() {
        const N: usize = 7;
        let d = [4.0, 5.0, 6.0, 5.0, 4.0, 7.0, 3.0];
        let o = [-1.0, -1.5, -2.0, -1.0, -0.5, -2.5, -1.2];
        let rhs = [1.0, 2.0, -1.0, 0.5, 3.0, -2.0, 0.7];
        let f = Factor::new(&d, &o);
        let mut g = [0.0; N];
        let (kc, bc) = f.condense(&o, &rhs, d[N - 1], &mut g);
        // A nonlinear last-node law: load(x) = 2 x³. Solve kc x = bc − 2x³ by bisection.
        let (mut lo, mut hi) = (-10.0f64, 10.0f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if kc * mid - bc + 2.0 * mid * mid * mid > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        f.back_substitute(&mut g, 0.5 * (lo + hi));
        let c = Chain { d, o };
        for i in 0..N - 1 {
            assert!((c.row_mul(&g, i) - rhs[i]).abs() < 1e-12, "row {i}");
        }
        let x = g[N - 1];
        assert!((c.row_mul(&g, N - 1) + 2.0 * x * x * x - rhs[N - 1]).abs() < 1e-10);
        // Partial refactorisation equals a fresh one.
        let mut d2 = d;
        d2[4] += 3.0;
        d2[5] -= 1.0;
        let mut f2 = f;
        f2.refactor_from(&d2, &o, 4);
        assert_eq!(f2, Factor::new(&d2, &o));
    }

    #[test]
    fn inverse5_inverts_and_refuses_singular() {
        // A non-symmetric, row-permutation-needing matrix (zero leading pivot).
        let m = M5::from_fn(|r, c| {
            if r == 0 && c == 0 {
                0.0
            } else {
                1.0 / (1.0 + r as f64 + 2.0 * c as f64) + if r == c { 3.0 } else { 0.0 }
            }
        });
        let inv = inverse5(&m).expect("regular");
        assert!((m * inv - M5::identity()).norm() < 1e-13);
        assert!((inv - m.try_inverse().unwrap()).norm() < 1e-12);
        let mut sing = m;
        sing.set_column(4, &nalgebra::SVector::<f64, 5>::zeros());
        assert!(inverse5(&sing).is_none());
        assert!(inverse5(&M5::zeros()).is_none());
        let mut nan = m;
        nan[(2, 2)] = f64::NAN;
        assert!(inverse5(&nan).is_none_or(|i| i.iter().any(|x| !x.is_finite())));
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
        // Refactoring from row 3 after a change there equals a fresh factorisation.
        let mut d2 = a.d;
        d2[3][(0, 0)] += 5.0;
        d2[4][(1, 1)] += 2.0;
        let (mut s2, mut w2) = (sinv, w);
        assert!(block_factor_from(&d2, &a.o, &mut s2, &mut w2, 3));
        let (mut s3, mut w3) = ([M4::zeros(); N], [M4::zeros(); N]);
        assert!(block_factor(&d2, &a.o, &mut s3, &mut w3));
        assert_eq!((s2, w2[1..].to_vec()), (s3, w3[1..].to_vec()));
    }
}

//! The set-valued node laws: a massless node between characteristic impedances with a Coulomb
//! (or one-sided) resistance, solved in closed form — the implicit (Moreau-type) treatment of
//! dry friction, exact stick without a regularisation (Acary & Brogliato 2008, *Numerical
//! Methods for Nonsmooth Dynamical Systems*, for the method; not retrieved).

/// Solve `k·v + F = p` with `F ∈ cap·Sgn(v)` (k > 0, cap ≥ 0). Returns (v, F).
#[inline]
pub(crate) fn coulomb(p: f64, k: f64, cap: f64) -> (f64, f64) {
    coulomb_asym(p, k, cap, cap)
}

/// Solve `k·v + F = p` with `F = hi` for v > 0, `F = −lo` for v < 0 and `F ∈ [−lo, hi]` at rest
/// (k > 0, lo, hi ≥ 0). Returns (v, F).
#[inline]
pub(crate) fn coulomb_asym(p: f64, k: f64, lo: f64, hi: f64) -> (f64, f64) {
    if p > hi {
        ((p - hi) / k, hi)
    } else if p < -lo {
        ((p + lo) / k, -lo)
    } else {
        (0.0, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stick_and_slip() {
        assert_eq!(coulomb(3.0, 2.0, 5.0), (0.0, 3.0));
        assert_eq!(coulomb(9.0, 2.0, 5.0), (2.0, 5.0));
        assert_eq!(coulomb(-9.0, 2.0, 5.0), (-2.0, -5.0));
        assert_eq!(coulomb_asym(-1.5, 1.0, 1.0, 4.0), (-0.5, -1.0));
        assert_eq!(coulomb_asym(3.0, 1.0, 1.0, 4.0), (0.0, 3.0));
    }
}

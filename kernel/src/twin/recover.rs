//! The state check and the defined recovery of [`Twin::step`] (cf. rapier's
//! `physics_pipeline/quarantine.rs`): a state value that is non-finite or beyond
//! [`DIVERGED_ABS`], or an estimate that would carry a non-finite number, resets the twin to the
//! static equilibrium at the held set-points (`static_state.rs`), forgets the severity window and
//! the estimator's injection state, and flags the step `STATE_RECOVERED`. The twin never stops
//! and never panics: the next step starts from a defined state.

use drilltwin_shared::wire::{Estimate, Health};

use super::Twin;

/// A state value (SI: m, rad, m/s, rad/s, m/s², rad/s²) beyond this magnitude means the step
/// diverged: it is reset like a non-finite state (`STATE_RECOVERED`). Far above anything
/// physical (a 1e15 N/m^1.5 contact impact gives ≈ 1e9 m/s²), far below overflow.
pub const DIVERGED_ABS: f64 = 1.0e12;

impl<const N: usize> Twin<N> {
    /// All state finite and below [`DIVERGED_ABS`]? One branch-free pass over the largest
    /// magnitude, compared as IEEE bit patterns (NaN and ±inf sort above every finite value, so
    /// no separate finiteness test is needed). A finite but diverged state (found by the
    /// numerical-fault test: speeds of 1e162 rad/s after a contact overflow) is caught by the
    /// magnitude before it overflows an output.
    #[inline]
    pub(super) fn state_sane(&self) -> bool {
        // |x| as bits: for IEEE doubles without the sign, the integer order is the order of
        // the magnitudes, and +inf and every NaN sort above every finite value. So one integer
        // max per value (compare + select; f64::max needs NaN handling on top) decides both
        // "finite" and "≤ DIVERGED_ABS".
        const MAG: u64 = !(1u64 << 63);
        let bits = |x: f64| x.to_bits() & MAG;
        let mut big = bits(self.work.bit_force).max(bits(self.work.bit_torque));
        for i in 0..N {
            big = big
                .max(bits(self.ax.x[i]))
                .max(bits(self.ax.v[i]))
                .max(bits(self.ax.a[i]))
                .max(bits(self.to.x[i]))
                .max(bits(self.to.v[i]))
                .max(bits(self.to.a[i]));
        }
        if self.lateral_live {
            for i in 0..N {
                for v in [&self.la.x[i], &self.la.v[i], &self.la.a[i]] {
                    for &x in v.iter() {
                        big = big.max(bits(x));
                    }
                }
            }
        }
        big <= DIVERGED_ABS.to_bits()
    }

    /// Reset to the defined recovery state (static equilibrium at the step's set-points `omega`,
    /// `w0`), and flag it in `health`.
    pub(super) fn recover(&mut self, omega: f64, w0: f64, health: &mut Health) {
        health.0 |= Health::STATE_RECOVERED;
        log::warn!(
            "drilltwin: non-finite or diverged state at t = {} s; reset to steady state",
            self.time
        );
        self.set_static_state(omega, w0);
        self.severity.reset();
        self.estimator.reset_injection();
        self.refresh_lateral();
    }
}

/// Every `f64` of an estimate finite?
#[inline]
pub(super) fn estimate_finite(e: &Estimate) -> bool {
    let acc = e.f64_fields().iter().fold(0.0, |acc, x| acc + x * 0.0);
    acc == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twin::test_support::paper;
    use drilltwin_shared::wire::SurfaceInput;

    fn input<const N: usize>(t: &Twin<N>) -> SurfaceInput {
        SurfaceInput::new(t.time() + t.dt(), 12.0, 140e3, true)
    }

    #[test]
    fn state_check_sees_non_finite_and_diverged_values() {
        let mut t = paper(|_| {});
        assert!(t.state_sane());
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 2.0 * DIVERGED_ABS] {
            let mut s = t.clone();
            s.to.a[17] = bad;
            assert!(!s.state_sane(), "{bad}");
            let mut s = t.clone();
            s.work.bit_force = -bad;
            assert!(!s.state_sane(), "{bad}");
        }
        let mut s = t.clone();
        s.ax.v[3] = DIVERGED_ABS;
        assert!(s.state_sane(), "the bound itself is sane");
        // Lateral values count only while the lateral DOFs are live (they are exactly zero
        // otherwise).
        t.perturb_lateral(10, [1e-3, 0.0], [0.0, 0.0]);
        assert!(t.lateral_live && t.state_sane());
        t.la.v[10][3] = f64::NAN;
        assert!(!t.state_sane());
    }

    /// A non-finite value in the state is caught at the end of the step: the twin is reset to
    /// the static state at the step's set-points, the severity window restarts, the estimate is
    /// finite and flagged, and the next step is clean again.
    #[test]
    fn recovers_from_a_non_finite_state() {
        let mut t = paper(|c| c.estimator.enabled = false);
        for _ in 0..50 {
            let e = t.step(&input(&t));
            assert!(!e.health.has(Health::STATE_RECOVERED));
        }
        t.to.v[20] = f64::NAN;
        let e = t.step(&input(&t));
        assert!(e.health.has(Health::STATE_RECOVERED), "{e:?}");
        assert!(estimate_finite(&e));
        assert!(t.state_sane());
        // The recovery state is the static state at (12 rad/s, 140 kN).
        let mut reference = paper(|c| c.estimator.enabled = false);
        reference.set_static_state(12.0, 140e3);
        assert_eq!(t.ax.x, reference.ax.x);
        assert_eq!(t.to.x, reference.to.x);
        assert!(t.to.v.iter().chain(t.ax.v.iter()).all(|&v| v == 0.0));
        assert_eq!(e.bit_speed_rad_s, 12.0);
        assert_eq!(e.severity, 0.0, "window restarted with one sample");
        let next = t.step(&input(&t));
        assert!(!next.health.has(Health::STATE_RECOVERED), "{next:?}");
        assert!(estimate_finite(&next));
    }

    /// A finite state beyond DIVERGED_ABS is reset the same way.
    #[test]
    fn recovers_from_a_diverged_state() {
        let mut t = paper(|_| {});
        t.step(&input(&t));
        t.ax.a[5] = 1e300;
        let e = t.step(&input(&t));
        assert!(e.health.has(Health::STATE_RECOVERED), "{e:?}");
        assert!(estimate_finite(&e) && t.state_sane());
    }

    #[test]
    fn estimate_finiteness_sees_nan_and_infinity_in_any_field() {
        let e = Estimate::default();
        assert!(estimate_finite(&e));
        let spoiled = [
            Estimate {
                time_s: f64::NAN,
                ..e
            },
            Estimate {
                residual: f64::INFINITY,
                ..e
            },
            Estimate {
                wob_offset_n: -f64::INFINITY,
                ..e
            },
        ];
        for f in spoiled {
            assert!(!estimate_finite(&f), "{f:?}");
        }
        let large = Estimate {
            hook_load_n: f64::MAX,
            ..e
        };
        assert!(estimate_finite(&large));
    }
}

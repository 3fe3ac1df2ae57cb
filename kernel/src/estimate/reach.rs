//! Knowing when the estimator is out of its depth (issue 15 item 5; docs/estimation.md "Out of
//! reach"): detection, with hysteresis, of a torque misfit that the bounded adaptation cannot
//! absorb, and the back-off of the output injection to the open-loop boundary.
//!
//! The estimator (`estimator.rs`) explains the mean torque innovation ē by its friction scales
//! and injects the innovation's fluctuation about ē at the top. Both are bounded. A misfit
//! beyond the bounds (a surface torque the twin cannot produce: along-string friction it does
//! not model, a mis-scaled sensor, a bit law of the wrong magnitude) pinned the scales at a
//! bound and saturated the injection, and the estimate became worse than the open-loop twin's
//! (FINDINGS B1: mean bit speed 158.5 rpm at 120 rpm surface). This supervisor computes, per
//! used torque sample:
//!
//! * the **headroom** of the adaptation in each direction — what its scales could still add
//!   or take away at the operating point, from the sensitivities of the mean torque balance
//!   `T̄ ≈ s·T_ref + s_w·T_w` (estimator head):
//!   `H↑ = (s_max − s)·T_ref + (s_w,max − s_w)·T̄_w/s_w`,
//!   `H↓ = (s − s_min)·T_ref + (s_w − s_w,min)·T̄_w/s_w` (0 with the scales at their bound);
//! * the **unexplained mean** `u↑ = ē − H↑` (measured torque above the model) and
//!   `u↓ = −ē − H↓` (below);
//! * the **saturated fraction** σ of the applied injection over a short window τ_σ
//!   ([`SATURATION_WINDOW_S`]), `σ ← σ + α(τ_σ)(1[|λ·δ_raw| > δ_max] − σ)`: in a tracked state
//!   the injection does not saturate; a step of the misfit saturates it at once (the mean lets
//!   the step through into `e − ē` for ≈ τ_w), long before ē has seen it;
//! * the **drift** of the mean, `ē − ē₂` (ē₂ the second low-pass stage, ≈ τ_w dē/dt).
//!
//! **Trip** (out of reach, with the reason, [`ReachReason`]): `u↑ > m` (torque above the model),
//! `u↓ > m` (below), or `σ > 1/2` (injection saturated), m the configured margin; a mean reason
//! replaces a saturation one. **Clear** when `u↑ < m/2`, `u↓ < m/2`, `σ < 1/4`, the mean has
//! settled (`|ē − ē₂| < m/4`, below) and at least τ_w has passed since the trip
//! ([`ReachParams::dwell_steps`]) — hysteresis: no chatter at the threshold, and the onset of a
//! misfit (σ high first, ē catching up for ≈ τ_w) stays one episode: without the dwell, σ
//! (of the applied injection, 0 once backed off) fell below 1/4 in ≈ 0.35 s, the state cleared
//! and re-tripped every ≈ 0.7 s until ē passed the margin.
//!
//! **Back-off.** The estimator multiplies its injection by a weight λ and, out of reach, stops
//! adapting on the mean and relaxes its friction scales to the configured values: the misfit is
//! not theirs. On a trip λ drops to 0 at once (the speed correction then decays with the
//! injection time constant, so the twin's top speed stays continuous): the open-loop boundary.
//! Kept at 0, the twin would be an open-loop twin with a stick–slip phase of its own, as good
//! or as bad as the open-loop twin's by chance. But a misfit of the mean alone leaves the
//! fluctuation of the innovation about its mean the real string's: once the mean has settled
//! (`|ē − ē₂| < m/4`, [`SETTLED`]; ≈ 5.3 τ_w after a step; moving again above m/2,
//! [`UNSETTLED`]) and the injection is not saturated
//! (σ < 1/4), λ returns to 1 with `λ ← λ + α(τ_r)(1 − λ)` and the twin tracks the bit again —
//! still flagged out of reach, with the adaptation held. Measured (kernel/tests/reach.rs,
//! docs/estimation.md): ±15 kN·m on the measured torque, bit-speed RMS below the open loop's
//! in every case, ≈ 2 rpm once the injection is back.
//!
//! The innovation statistics keep running on the unused misfit: that is what lets the state
//! clear when the misfit goes away. A few scalars, a fixed handful of flops per step, no
//! allocation.

use drilltwin_shared::wire::EstimatorFlags;

/// Why the estimator is out of reach: the reason code on the estimate (bits 6–7 of
/// `Estimate::estimator`, `EstimatorFlags::reach_reason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReachReason;

impl ReachReason {
    /// In reach.
    pub const NONE: u8 = EstimatorFlags::REACH_NONE;
    /// The measured torque is above what the model can produce with its scales at their bounds.
    pub const TORQUE_ABOVE_MODEL: u8 = EstimatorFlags::REACH_TORQUE_ABOVE_MODEL;
    /// The measured torque is below what the model can produce.
    pub const TORQUE_BELOW_MODEL: u8 = EstimatorFlags::REACH_TORQUE_BELOW_MODEL;
    /// The injection is saturated most of the time (a fluctuation the twin cannot follow).
    pub const INJECTION_SATURATED: u8 = EstimatorFlags::REACH_INJECTION_SATURATED;
}

/// Saturated fraction of the applied injection (over [`SATURATION_WINDOW_S`]) above which the
/// estimator is out of reach: the onset of a misfit, before the mean has seen it.
pub const SATURATION_TRIP: f64 = 0.5;
/// Window of the saturated fraction, s: short, so that the onset of a misfit (a step of the
/// innovation that the mean lets through into the injection for ≈ τ_w) trips in ≈ 0.35 s,
/// long enough to ignore a single saturated sample.
pub const SATURATION_WINDOW_S: f64 = 0.5;
/// The mean counts as settled when its drift |ē − ē₂| is below this fraction of the margin.
/// For a step D of the misfit that is ≈ 5.3 τ_w after it (ē − ē₂ = D (t/τ_w) e^(−t/τ_w)), when
/// the leak of the mean's lag into the mean-free injection, D e^(−t/τ_w)/Z, is down to
/// ≈ 1.1 rpm per kN·m of margin on the paper pipe (Z ≈ 401 N·m·s/rad).
pub const SETTLED: f64 = 0.25;
/// Once settled, the mean counts as moving again only when its drift exceeds this fraction of
/// the margin (hysteresis of the settled state).
pub const UNSETTLED: f64 = 0.5;
/// λ below which the injection counts as off (the estimate is the open-loop twin's).
pub const OPEN_LOOP_WEIGHT: f64 = 1e-3;

/// The supervisor's parameters (from the estimator's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachParams {
    /// Margin m on the unexplained mean torque, N·m (0: the supervisor is off).
    pub margin_nm: f64,
    /// α(τ_r) of the injection weight's return to 1.
    pub a_return: f64,
    /// α([`SATURATION_WINDOW_S`]) of the saturated fraction.
    pub a_sat: f64,
    /// Used torque samples out of reach before it may clear (the innovation window τ_w / Δt):
    /// after a saturation trip at the onset of a misfit, ē needs ≈ τ_w to show it.
    pub dwell_steps: u32,
}

/// The supervisor's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    out: bool,
    reason: u8,
    weight: f64,
    saturated: f64,
    unexplained: f64,
    settled: bool,
    out_steps: u32,
}

impl Default for Reach {
    fn default() -> Self {
        Self::new()
    }
}

impl Reach {
    /// In reach, full injection.
    pub const fn new() -> Self {
        Self {
            out: false,
            reason: ReachReason::NONE,
            weight: 1.0,
            saturated: 0.0,
            unexplained: 0.0,
            settled: true,
            out_steps: 0,
        }
    }

    /// Out of reach?
    pub fn out(&self) -> bool {
        self.out
    }

    /// The reason ([`ReachReason`]; `NONE` in reach).
    pub fn reason(&self) -> u8 {
        self.reason
    }

    /// Injection weight λ ∈ [0, 1] (1: full injection, 0: the open-loop boundary).
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// Where λ is going: 1 in reach, and out of reach on the mean once the mean has settled;
    /// 0 out of reach otherwise.
    pub fn target(&self) -> f64 {
        let inject = !self.out || (self.settled && self.saturated < 0.5 * SATURATION_TRIP);
        if inject { 1.0 } else { 0.0 }
    }

    /// Out of reach with the injection backed off (λ → 0): the estimate is the open-loop twin's.
    pub fn open_loop(&self) -> bool {
        self.out && self.target() == 0.0
    }

    /// Out of reach with the injection weight below 1/2 (backing off, at the open-loop boundary,
    /// or not yet half way back): what `Health::ESTIMATOR_OPEN_LOOP` on the estimate says.
    pub fn backed_off(&self) -> bool {
        self.out && self.weight < 0.5
    }

    /// Saturated fraction σ of the injection.
    pub fn saturated_fraction(&self) -> f64 {
        self.saturated
    }

    /// The largest unexplained mean torque, N·m: `max(u↑, u↓)` (negative: within reach by that
    /// much).
    pub fn unexplained(&self) -> f64 {
        self.unexplained
    }

    /// One update with the step's mean innovation `e_mean` (N·m), its drift `drift` (N·m: ē
    /// less its second low-pass stage ē₂, ≈ τ_w dē/dt), the adaptation's headroom `up`/`down`
    /// (N·m, ≥ 0) and whether the applied injection saturated this step. Call only with a used
    /// torque sample; without one, [`Reach::hold`].
    pub fn update(
        &mut self,
        p: &ReachParams,
        e_mean: f64,
        drift: f64,
        up: f64,
        down: f64,
        saturated: bool,
    ) {
        if p.margin_nm.is_nan() || p.margin_nm <= 0.0 {
            return;
        }
        self.saturated += p.a_sat * (f64::from(u8::from(saturated)) - self.saturated);
        let u_up = e_mean - up.max(0.0);
        let u_down = -e_mean - down.max(0.0);
        self.unexplained = if u_up.is_finite() && u_down.is_finite() {
            u_up.max(u_down)
        } else {
            0.0
        };
        let m = p.margin_nm;
        let trip = if u_up > m {
            ReachReason::TORQUE_ABOVE_MODEL
        } else if u_down > m {
            ReachReason::TORQUE_BELOW_MODEL
        } else if self.saturated > SATURATION_TRIP {
            ReachReason::INJECTION_SATURATED
        } else {
            ReachReason::NONE
        };
        let mean_reason =
            |r: u8| r == ReachReason::TORQUE_ABOVE_MODEL || r == ReachReason::TORQUE_BELOW_MODEL;
        // Out of reach on the mean, the fluctuation is still the real string's once the mean
        // has settled: inject it again (the adaptation stays off).
        // With hysteresis: out of reach and open loop, ē also carries the open-loop twin's own
        // stick–slip mismatch (≈ ±0.5 kN·m of drift on the paper case), which must not flip λ.
        let d = libm::fabs(drift);
        if d < SETTLED * m {
            self.settled = true;
        } else if d > UNSETTLED * m || d.is_nan() {
            self.settled = false;
        }
        if trip != ReachReason::NONE {
            // A mean beyond reach is the more telling reason: saturation does not replace it.
            if !(self.out && mean_reason(self.reason) && !mean_reason(trip)) {
                self.reason = trip;
            }
            if !self.out {
                self.out_steps = 0;
            }
            self.out = true;
        } else if self.out
            && self.out_steps >= p.dwell_steps
            && d < SETTLED * m
            && u_up < 0.5 * m
            && u_down < 0.5 * m
            && self.saturated < 0.5 * SATURATION_TRIP
        {
            self.out = false;
            self.reason = ReachReason::NONE;
        }
        if self.out {
            self.out_steps = self.out_steps.saturating_add(1);
        }
        self.hold(p);
    }

    /// Without a torque sample: the state is held, λ keeps relaxing toward its target.
    pub fn hold(&mut self, p: &ReachParams) {
        let target = self.target();
        if target < self.weight {
            // Back off at once: the speed correction follows its target with the injection
            // time constant, so the twin's top speed stays continuous.
            self.weight = target;
        }
        self.weight += p.a_return * (target - self.weight);
        if !self.out && self.weight > 1.0 - 1e-12 {
            self.weight = 1.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> ReachParams {
        ReachParams {
            margin_nm: 2e3,
            a_return: 1.0 - libm::exp(-1e-3 / 5.0),
            a_sat: 1.0 - libm::exp(-1e-3 / SATURATION_WINDOW_S),
            dwell_steps: 10_000,
        }
    }

    /// Trips on an unexplained mean above the margin with the right reason, stays out between
    /// half the margin and the margin (hysteresis), clears below half of it. λ drops to 0 at
    /// the trip, comes back with τ_r once the mean has settled (still out of reach), and never
    /// jumps up.
    #[test]
    fn trips_holds_and_clears_with_hysteresis() {
        let p = p();
        let mut r = Reach::new();
        let moving = 1e9; // drift: the mean is not settled
        r.update(&p, 2.5e3, moving, 600.0, 600.0, false);
        assert!(!r.out(), "1.9 kN·m unexplained is inside the margin");
        assert_eq!(r.weight(), 1.0);
        r.update(&p, 2.7e3, moving, 600.0, 600.0, false);
        assert!(r.out() && r.open_loop());
        assert_eq!(r.reason(), ReachReason::TORQUE_ABOVE_MODEL);
        assert_eq!(r.weight(), 0.0);
        // between m/2 and m: stays out; the mean still moving: λ stays 0
        for _ in 0..10_000 {
            r.update(&p, 2.0e3, moving, 600.0, 600.0, false);
        }
        assert!(r.out() && r.weight() == 0.0);
        // the mean settles: λ returns with τ_r = 5 s (e^-2 left after 10 s), still out of reach
        let mut last = r.weight();
        for _ in 0..10_000 {
            r.update(&p, 2.0e3, 0.1e3, 600.0, 600.0, false);
            assert!(r.weight() >= last && r.weight() - last <= p.a_return);
            last = r.weight();
        }
        assert!(r.out() && !r.open_loop());
        assert!(
            (1.0 - r.weight() - libm::exp(-2.0)).abs() < 1e-3,
            "{}",
            r.weight()
        );
        // below m/2: in reach again
        r.update(&p, 1.5e3, 0.0, 600.0, 600.0, false);
        assert!(!r.out() && r.reason() == ReachReason::NONE);
        // below the model
        r.update(&p, -3e3, moving, 600.0, 600.0, false);
        assert_eq!(r.reason(), ReachReason::TORQUE_BELOW_MODEL);
        assert_eq!(r.weight(), 0.0);
        // the headroom counts: 2.7 kN·m above with 1 kN·m headroom is within reach
        let mut r = Reach::new();
        r.update(&p, 2.7e3, moving, 1e3, 0.0, false);
        assert!(!r.out());
        assert!((r.unexplained() - 1.7e3).abs() < 1e-9);
    }

    /// A saturated injection trips once the fraction passes 1/2 (after τ_σ ln 2), and a mean
    /// beyond reach then replaces the reason; a saturation glitch with a settled mean clears
    /// again once σ has fallen below 1/4 and the dwell τ_w since the trip has passed.
    #[test]
    fn saturation_trips_fast_and_gives_way_to_the_mean() {
        let p = p();
        let mut r = Reach::new();
        let mut k_trip = None;
        for k in 0..2_000 {
            r.update(&p, 0.0, 0.0, 600.0, 600.0, true);
            if r.out() && k_trip.is_none() {
                k_trip = Some(k);
            }
        }
        assert_eq!(r.reason(), ReachReason::INJECTION_SATURATED);
        let t = (k_trip.unwrap() + 1) as f64 * 1e-3;
        assert!(
            (t - SATURATION_WINDOW_S * core::f64::consts::LN_2).abs() < 2e-3,
            "{t}"
        );
        r.update(&p, 5e3, 1e9, 600.0, 600.0, true);
        assert_eq!(r.reason(), ReachReason::TORQUE_ABOVE_MODEL);
        // saturation alone does not replace a mean reason
        r.update(&p, 5e3, 1e9, 600.0, 600.0, true);
        assert_eq!(r.reason(), ReachReason::TORQUE_ABOVE_MODEL);

        let mut g = Reach::new();
        for _ in 0..400 {
            g.update(&p, 0.0, 0.0, 600.0, 600.0, true);
        }
        assert!(g.out() && g.weight() == 0.0);
        // σ is below 1/4 after ≈ 0.35 s, but the state is held for the dwell (τ_w) since the
        // trip: the onset of a misfit that ē has not seen yet stays one episode
        for _ in 0..2_000 {
            g.update(&p, 0.0, 0.0, 600.0, 600.0, false);
        }
        assert!(g.out(), "cleared before the dwell");
        for _ in 0..8_000 {
            g.update(&p, 0.0, 0.0, 600.0, 600.0, false);
        }
        assert!(!g.out(), "σ {}", g.saturated_fraction());
    }

    /// Without torque samples the state is held and λ keeps relaxing toward its target.
    #[test]
    fn hold_keeps_the_state() {
        let p = p();
        let mut r = Reach::new();
        r.update(&p, 5e3, 1e9, 0.0, 0.0, false);
        assert!(r.out() && r.weight() == 0.0);
        r.update(&p, 5e3, 0.0, 0.0, 0.0, false);
        for _ in 0..1_000 {
            r.hold(&p);
        }
        assert!(r.out() && r.weight() > 0.0 && r.weight() < 1.0);
    }

    /// Margin 0 switches the supervisor off.
    #[test]
    fn zero_margin_is_off() {
        let mut p = p();
        p.margin_nm = 0.0;
        let mut r = Reach::new();
        r.update(&p, 1e9, 1e9, 0.0, 0.0, true);
        assert!(!r.out() && r.weight() == 1.0);
    }
}

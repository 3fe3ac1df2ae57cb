//! The axial top feed: how the WOB set-point reaches the string (PHYSICS-REVIEW §C1; MODEL.md
//! §3.2 for the static balance it keeps). An auto-driller-like feed of the top: the set-point W
//! passes two first-order stages of time constant τ/2 each, the first with its rate bounded by
//! ṙ_max, and the feed position is the static stretch that this smoothed WOB needs,
//!
//! ```text
//! W₁ ← W₁ + sat(α (W − W₁), ±ṙ_max Δt),   W₂ ← W₂ + α (W₁ − W₂),   α = 1 − exp(−Δt/(τ/2)),
//! u_top = (W₂ − W_ref) · (C_string + 1/k_r),   u̇_top = (u_top − u_top⁻)/Δt,
//! ```
//!
//! with C_string the string's static axial compliance at the bit and W_ref the WOB of the
//! twin's initial static state (u_top = 0 there). The top moves down by C per newton of WOB, as
//! a driller feeds off the brake, instead of the rock jumping up by C per newton within one step
//! (the old boundary: 6.74 mm per kN, a 10 kN step gave a 10.5 MN bit-force spike, 1 kN RMS noise
//! 0–4.6 MN). Why this cannot excite the axial modes (first mode ≈ 0.5 Hz, ζ ≈ 0.3 %, Q ≈ 170):
//!
//! * two stages of 2.5 s (default τ = 5 s) attenuate set-point content at 0.5 Hz by
//!   1 + (ω₁τ/2)² ≈ 62 (−36 dB), so even at the resonance's Q the string sees less than 3× of
//!   what is left: 1 kN RMS white noise at 100 Hz moves the feed's WOB by tens of newtons;
//! * W₂ is the low-pass of a continuous (rate-bounded) W₁, so the feed speed is continuous and
//!   bounded by ṙ_max·C (5 kN/s → 3.4 cm/s): a top moving at speed v launches at most a force
//!   wave Z·v into the pipe (Z = EA/c of the top section, ≈ 1.3·10⁵ N·s/m for 5½" pipe: ≤ 4.4 kN),
//!   and it starts smoothly;
//! * a one-sample spike of any size moves W₁ by at most ṙ_max·Δt_sample (50 N at 10 ms).
//!
//! It drives the rock-spring boundary (MODEL.md §3.2 Option B, the default). The applied-force
//! boundary (Option A) is the idealised experiment whose bit force is the set-point itself
//! (the free-vibration validations step it to 0); it takes no feed.
//!
//! Off bottom (issue 14 item 2) the same feed follows the measured gap g between bit and hole
//! bottom instead (the lift mode, [`FeedParams::lift`]): the target W = W_b − g/C puts the top
//! g above where it stood when last on bottom (feed WOB W_b): the block's motion, since a
//! rig's bit depth is the block's. The bit leaves the rock once g > W_b·C and hangs free; it
//! tags bottom on the way back at the block's speed. The twin decides the mode
//! (`twin/boundary.rs`).
//!
//! With the depth-of-cut bit law the rock moves (the hole deepens as the bit cuts): the top
//! then also follows the hole's advance ([`Feed::step_following`], `twin/cut.rs`), as a driller
//! feeds at the rate the bit drills, so that a constant set-point holds the WOB.
//!
//! The feed is open loop on purpose (a feed-forward from the static compliance, like the
//! estimator's WOB offset): a loop on the twin's own bit force would close over the nearly
//! undamped axial modes. For a constant set-point W = W_ref every increment is exactly zero, so
//! the twin is bit-identical to a fixed top.

/// Time constant of the feed while it follows the measured bit depth off bottom (the lift
/// mode, issue 14 item 2), s: two stages of 1 s. The target is the measured gap between bit
/// and hole bottom (already filtered by the operating-state classifier's tracker), which moves
/// as fast as the block does; 2 s follows a 0.5 m/s trip with a 1 m lag and cuts what is left
/// of the tracker's noise at the 0.5 Hz axial mode 120-fold (1 + (ω₁·1 s)² ≈ 11 per stage).
pub const LIFT_TIME_CONSTANT_S: f64 = 2.0;
/// Largest top speed of the lift mode, m/s: 1.5 m/s, above the fastest block motion of a trip
/// (≈ 1 m/s), so that it bounds only glitches.
pub const LIFT_MAX_SPEED_M_S: f64 = 1.5;

/// The feed's parameters for one Δt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedParams {
    /// α(τ/2) of each stage.
    pub alpha: f64,
    /// Largest change of W₁ per step, ṙ_max Δt, N.
    pub max_step_n: f64,
    /// Static axial compliance from the top to the rock, C_string + 1/k_r, m/N.
    pub compliance_m_n: f64,
    /// Δt, s.
    pub dt: f64,
}

impl FeedParams {
    /// The lift mode's parameters ([`LIFT_TIME_CONSTANT_S`], [`LIFT_MAX_SPEED_M_S`]): the same
    /// two stages on a target expressed as a feed WOB (−gap / C), rate-bounded in speed.
    pub fn lift(compliance_m_n: f64, dt: f64) -> Self {
        let rate = if compliance_m_n > 0.0 {
            LIFT_MAX_SPEED_M_S / compliance_m_n
        } else {
            0.0
        };
        Self::new(LIFT_TIME_CONSTANT_S, rate, compliance_m_n, dt)
    }

    /// From the feed time constant τ (s, > 0), the rate bound ṙ_max (N/s, > 0), the compliance
    /// (m/N) and Δt (s).
    pub fn new(tau_s: f64, rate_n_s: f64, compliance_m_n: f64, dt: f64) -> Self {
        let alpha = if tau_s > 0.0 {
            1.0 - libm::exp(-dt / (0.5 * tau_s))
        } else {
            1.0
        };
        Self {
            alpha,
            max_step_n: rate_n_s * dt,
            compliance_m_n,
            dt,
        }
    }
}

/// The feed's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feed {
    w_ref: f64,
    w1: f64,
    w2: f64,
    position: f64,
    speed: f64,
    /// The hole's advance the top follows, m ([`Feed::step_following`]; 0 otherwise).
    follow: f64,
}

impl Feed {
    /// At rest at WOB `w_ref` (N), feed position 0.
    pub fn new(w_ref: f64) -> Self {
        Self {
            w_ref,
            w1: w_ref,
            w2: w_ref,
            position: 0.0,
            speed: 0.0,
            follow: 0.0,
        }
    }

    /// One step towards set-point `w_set` (N; a non-finite value is ignored: the feed holds).
    /// Returns the feed's WOB W₂ (N), the top position at the end of the step (m, + down) and
    /// the top speed during the step (m/s).
    #[inline]
    pub fn step(&mut self, p: &FeedParams, w_set: f64) -> (f64, f64, f64) {
        let position = self.smooth(p, w_set) * p.compliance_m_n;
        self.moved_to(p, position)
    }

    /// [`Feed::step`] with the top also following the hole's advance `follow_m` (m, + down,
    /// since the reference state): with a moving rock (the depth-of-cut bit law) the top feeds
    /// at the rate the bit drills, so that a constant set-point holds the WOB. A non-finite
    /// `follow_m` is ignored (the top holds its follow).
    #[inline]
    pub fn step_following(&mut self, p: &FeedParams, w_set: f64, follow_m: f64) -> (f64, f64, f64) {
        if follow_m.is_finite() {
            self.follow = follow_m;
        }
        let position = self.smooth(p, w_set) * p.compliance_m_n + self.follow;
        self.moved_to(p, position)
    }

    /// The two stages; returns W₂ − W_ref.
    #[inline]
    fn smooth(&mut self, p: &FeedParams, w_set: f64) -> f64 {
        let d = p.alpha * (w_set - self.w1);
        if d.is_finite() {
            // max/min, not clamp: clamp asserts its bounds, and the kernel must not panic.
            self.w1 += d.max(-p.max_step_n).min(p.max_step_n);
        }
        self.w2 += p.alpha * (self.w1 - self.w2);
        self.w2 - self.w_ref
    }

    #[inline]
    fn moved_to(&mut self, p: &FeedParams, position: f64) -> (f64, f64, f64) {
        self.speed = (position - self.position) / p.dt;
        self.position = position;
        (self.w2, self.position, self.speed)
    }

    /// The feed's WOB W₂, N.
    pub fn wob_n(&self) -> f64 {
        self.w2
    }

    /// The top position, m (+ down, 0 at the initial static state).
    pub fn position_m(&self) -> f64 {
        self.position
    }

    /// The top speed of the last step, m/s.
    pub fn speed_m_s(&self) -> f64 {
        self.speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: f64 = 6.74e-6;

    fn params(dt: f64) -> FeedParams {
        FeedParams::new(5.0, 5e3, C, dt)
    }

    /// A constant set-point at the reference leaves every output exactly zero / W_ref.
    #[test]
    fn constant_set_point_is_exactly_still() {
        let p = params(1e-3);
        let mut f = Feed::new(140e3);
        for _ in 0..10_000 {
            assert_eq!(f.step(&p, 140e3), (140e3, 0.0, 0.0));
        }
    }

    /// A 10 kN step: no overshoot, 10–90 % rise of two equal stages (3.36 τ/2 = 8.4 s), the
    /// feed speed continuous (per-step change ≤ α ṙ_max C) and below ṙ_max·C, the final
    /// position 10 kN × C.
    #[test]
    fn step_is_smooth_bounded_and_settles() {
        let dt = 1e-3;
        let p = params(dt);
        let mut f = Feed::new(140e3);
        let (mut t10, mut t90, mut vmax, mut dvmax, mut wmax) =
            (None, None, 0.0f64, 0.0f64, 0.0f64);
        let mut v_prev = 0.0;
        for k in 1..=60_000 {
            let (w, _, v) = f.step(&p, 150e3);
            let t = k as f64 * dt;
            if t10.is_none() && w >= 141e3 {
                t10 = Some(t);
            }
            if t90.is_none() && w >= 149e3 {
                t90 = Some(t);
            }
            vmax = vmax.max(v.abs());
            dvmax = dvmax.max((v - v_prev).abs());
            wmax = wmax.max(w);
            v_prev = v;
        }
        let rise = t90.unwrap() - t10.unwrap();
        assert!((rise - 3.357 * 2.5).abs() < 0.05, "rise {rise} s");
        assert!(wmax <= 150e3, "overshoot {wmax}");
        assert!(vmax <= 5e3 * C * 1.0001, "speed {vmax}");
        assert!(dvmax <= p.alpha * 5e3 * C * 1.0001, "speed jump {dvmax}");
        // Two equal stages settle as (1 + t/τ₂) e^(−t/τ₂), τ₂ = 2.5 s: after 60 s ≈ 1e-8.
        let left = 10e3 * (1.0 + 24.0) * libm::exp(-24.0);
        assert!((f.wob_n() - 150e3).abs() <= 1.01 * left, "{}", f.wob_n());
        assert!((f.position_m() - 10e3 * C).abs() <= 1.01 * left * C);
    }

    /// Following the hole: the top position is the set-point's stretch plus the follow; a
    /// constant set-point adds nothing, the speed is the follow's rate, a non-finite follow is
    /// ignored (the last one held).
    #[test]
    fn following_adds_the_hole_advance() {
        let dt = 1e-3;
        let p = params(dt);
        let mut f = Feed::new(140e3);
        let mut g = Feed::new(140e3);
        for k in 1..=1000 {
            let follow = 4.4e-3 * k as f64 * dt;
            let (w, x, v) = f.step_following(&p, 150e3, follow);
            let (w0, x0, v0) = g.step(&p, 150e3);
            assert_eq!(w, w0);
            assert!((x - (x0 + follow)).abs() < 1e-15);
            assert!((v - (v0 + 4.4e-3)).abs() < 1e-9);
        }
        let x = f.position_m();
        f.step_following(&p, 150e3, f64::NAN);
        g.step(&p, 150e3);
        assert!(
            (f.position_m() - (g.position_m() + 4.4e-3)).abs() < 1e-15,
            "{x}"
        );
    }

    /// A one-sample (10 ms) 1000 kN spike moves W₁ by at most ṙ_max × 10 ms, and the feed's WOB
    /// by less; NaN and infinite set-points are ignored.
    #[test]
    fn spikes_and_non_finite_set_points_are_bounded() {
        let dt = 1e-3;
        let p = params(dt);
        let mut f = Feed::new(140e3);
        let mut wmax = 0.0f64;
        for k in 0..30_000 {
            let w = if k < 10 { 1140e3 } else { 140e3 };
            wmax = wmax.max(f.step(&p, w).0);
        }
        assert!(wmax - 140e3 <= 50.0 + 1e-9, "{}", wmax - 140e3);
        assert!(wmax > 140e3);
        let mut g = Feed::new(140e3);
        for w in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
            assert_eq!(g.step(&p, w), (140e3, 0.0, 0.0));
        }
    }
}

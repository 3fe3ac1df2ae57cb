//! Downhole estimates derived from the twin state: the stick–slip severity over a sliding window.
//!
//! Severity is the industry's stick–slip index on bit speed, `(max − min) / (2·mean)` over the
//! last `window_s` seconds (issue definition). The window is a fixed ring of [`SLOTS`] decimated
//! samples (one every `window_s / SLOTS` seconds), so memory and work are bounded: a push is O(1)
//! except every `SLOTS`-th step, when min/max are rescanned (O(SLOTS)). The mean is floored at
//! [`MEAN_FLOOR_RAD_S`] so that a stalled bit gives a finite number.
//!
//! The online correction of the twin from measured surface torque and hook load is in
//! [`super::estimator`].

/// Ring size of the severity window.
pub const SLOTS: usize = 256;
/// Floor of the mean bit speed in the severity denominator, rad/s (≈ 0.1 rpm).
pub const MEAN_FLOOR_RAD_S: f64 = 0.01;

/// Sliding-window stick–slip severity.
#[derive(Debug, Clone, PartialEq)]
pub struct Severity {
    ring: [f64; SLOTS],
    len: usize,
    head: usize,
    every: u32,
    count: u32,
    min: f64,
    max: f64,
    sum: f64,
}

impl Severity {
    /// A window of `window_s` seconds for a twin stepping at `dt_s`.
    pub fn new(window_s: f64, dt_s: f64) -> Self {
        let every = libm::round(window_s / dt_s / SLOTS as f64);
        let every = if every.is_finite() && every >= 1.0 {
            every.min(u32::MAX as f64) as u32
        } else {
            1
        };
        Self {
            ring: [0.0; SLOTS],
            len: 0,
            head: 0,
            every,
            count: 0,
            min: 0.0,
            max: 0.0,
            sum: 0.0,
        }
    }

    /// Forget the history.
    pub fn reset(&mut self) {
        *self = Self {
            every: self.every,
            ..Self::new(1.0, 1.0)
        };
    }

    /// Offer one step's bit speed; every `every`-th value enters the ring.
    pub fn push(&mut self, bit_speed: f64) {
        if !bit_speed.is_finite() {
            return;
        }
        self.count += 1;
        if self.count < self.every && self.len > 0 {
            return;
        }
        self.count = 0;
        let old = self.ring[self.head];
        self.ring[self.head] = bit_speed;
        self.head = (self.head + 1) % SLOTS;
        if self.len < SLOTS {
            self.len += 1;
            self.sum += bit_speed;
            if self.len == 1 {
                self.min = bit_speed;
                self.max = bit_speed;
            } else {
                self.min = self.min.min(bit_speed);
                self.max = self.max.max(bit_speed);
            }
        } else {
            self.sum += bit_speed - old;
            if old <= self.min || old >= self.max {
                self.rescan();
            } else {
                self.min = self.min.min(bit_speed);
                self.max = self.max.max(bit_speed);
            }
        }
    }

    fn rescan(&mut self) {
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for &x in &self.ring[..self.len] {
            lo = lo.min(x);
            hi = hi.max(x);
            sum += x;
        }
        self.min = lo;
        self.max = hi;
        self.sum = sum;
    }

    /// Does the window hold a full `window_s` of history (every slot filled)? Until then
    /// [`Severity::value`] is over a shorter span.
    pub fn full(&self) -> bool {
        self.len == SLOTS
    }

    /// `(max − min) / (2·max(mean, floor))` over the window (0 with no samples).
    pub fn value(&self) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        let mean = (self.sum / self.len as f64).max(MEAN_FLOOR_RAD_S);
        (self.max - self.min) / (2.0 * mean)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn severity_of_a_sine_and_a_constant() {
        let dt = 1e-3;
        let mut s = Severity::new(10.0, dt);
        for i in 0..30_000 {
            let t = i as f64 * dt;
            s.push(12.0 + 6.0 * libm::sin(2.0 * core::f64::consts::PI * 0.5 * t));
        }
        // (18 − 6) / (2·12) = 0.5
        assert!((s.value() - 0.5).abs() < 0.01, "{}", s.value());
        let mut c = Severity::new(10.0, dt);
        for _ in 0..20_000 {
            c.push(12.0);
        }
        assert_eq!(c.value(), 0.0);
        c.push(f64::NAN);
        assert!(c.value().is_finite());
    }

    /// The window is full after `window_s` of pushes (SLOTS decimated samples), not before,
    /// and empty again after a reset.
    #[test]
    fn full_after_one_window() {
        let dt = 1e-3;
        let mut s = Severity::new(10.0, dt);
        let steps = (10.0 / dt) as usize;
        let mut first_full = None;
        for k in 1..=steps + 100 {
            s.push(12.0);
            if s.full() {
                first_full.get_or_insert(k);
            }
        }
        let k = first_full.expect("never full");
        // one slot every round(10 s / 1 ms / 256) = 39 steps, the first at once
        assert_eq!(k, 1 + (SLOTS - 1) * 39, "full at step {k}");
        assert!((k as f64 * dt - 10.0).abs() < 0.1, "{k}");
        s.reset();
        assert!(!s.full());
    }
}

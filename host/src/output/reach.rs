//! What a person sees of the estimator's out-of-reach supervisor (issue 15 item 5; kernel
//! `estimate::reach`, docs/estimation.md "Out of reach"): the live line's
//! "estimator out of reach: torque +15.0 kN·m above model, open loop" and the session summary's
//! time fraction out of reach, with its reasons.
//!
//! Read from the estimates only: [`EstimatorFlags::OUT_OF_REACH`] and its reason code
//! ([`EstimatorFlags::reach_reason`]), [`Health::ESTIMATOR_OPEN_LOOP`] (the injection backed
//! off: "open loop"; otherwise the injection is back and only the adaptation is held), and the
//! torque innovation `T_meas − T_twin` of the estimates that used the torque, low-passed over
//! [`MEAN_WINDOW_S`] of rig time (the size of the misfit). The time fraction is the fraction of
//! estimates (the kernel publishes one every fixed number of steps).

use drilltwin_shared::Health;
use drilltwin_shared::units::nm_to_knm;
use drilltwin_shared::wire::{Estimate, EstimatorFlags};

/// Window of the torque-innovation mean shown on the live line, s of rig time (the kernel's
/// default innovation window).
pub const MEAN_WINDOW_S: f64 = 10.0;

/// Counts of the out-of-reach state over a session, and the latest state.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReachTally {
    /// Estimates with the estimator enabled.
    pub estimates: u64,
    /// Of them, out of reach.
    pub out: u64,
    /// Of them, with the injection backed off (open loop).
    pub open_loop: u64,
    /// Out of reach by reason code (index: [`EstimatorFlags::reach_reason`]).
    pub by_reason: [u64; 4],
    last_flags: u8,
    last_health: u32,
    last_time_s: Option<f64>,
    mean_innovation_nm: Option<f64>,
}

/// The reason code as text ("torque above model", …).
pub fn reason_text(code: u8) -> &'static str {
    match code {
        EstimatorFlags::REACH_TORQUE_ABOVE_MODEL => "torque above model",
        EstimatorFlags::REACH_TORQUE_BELOW_MODEL => "torque below model",
        EstimatorFlags::REACH_INJECTION_SATURATED => "speed correction saturated",
        _ => "no reason code",
    }
}

impl ReachTally {
    /// Count one estimate.
    pub fn note(&mut self, e: &Estimate) {
        if e.estimator & EstimatorFlags::ENABLED == 0 {
            return;
        }
        self.estimates += 1;
        self.last_flags = e.estimator;
        self.last_health = e.health.0;
        if e.estimator & EstimatorFlags::OUT_OF_REACH != 0 {
            self.out += 1;
            let r = usize::from(EstimatorFlags::reach_reason(e.estimator));
            if let Some(n) = self.by_reason.get_mut(r) {
                *n += 1;
            }
            if e.health.has(Health::ESTIMATOR_OPEN_LOOP) {
                self.open_loop += 1;
            }
        }
        let t = e.input_time_s;
        if e.estimator & EstimatorFlags::TORQUE_UNUSED == 0
            && e.torque_innovation_nm.is_finite()
            && t.is_finite()
        {
            let x = e.torque_innovation_nm;
            self.mean_innovation_nm = Some(match (self.mean_innovation_nm, self.last_time_s) {
                (Some(m), Some(t0)) => {
                    let a = 1.0 - (-(t - t0).max(0.0) / MEAN_WINDOW_S).exp();
                    m + a * (x - m)
                }
                _ => x,
            });
            self.last_time_s = Some(t);
        }
    }

    /// Is the latest estimate out of reach?
    pub fn out_now(&self) -> bool {
        self.last_flags & EstimatorFlags::OUT_OF_REACH != 0
    }

    /// The live line's part if the latest estimate is out of reach: "estimator out of reach:
    /// torque +15.0 kN·m above model, open loop" (the mean torque innovation; "adaptation held"
    /// once the injection is back).
    pub fn live_text(&self) -> Option<String> {
        if !self.out_now() {
            return None;
        }
        let code = EstimatorFlags::reach_reason(self.last_flags);
        let what = match (code, self.mean_innovation_nm) {
            (
                EstimatorFlags::REACH_TORQUE_ABOVE_MODEL | EstimatorFlags::REACH_TORQUE_BELOW_MODEL,
                Some(m),
            ) => {
                if code == EstimatorFlags::REACH_TORQUE_ABOVE_MODEL {
                    format!("torque {:+.1} kN·m above model", nm_to_knm(m))
                } else {
                    format!("torque {:.1} kN·m below model", nm_to_knm(-m))
                }
            }
            _ => reason_text(code).to_string(),
        };
        let mode = if self.last_health & Health::ESTIMATOR_OPEN_LOOP != 0 {
            "open loop"
        } else {
            "adaptation held"
        };
        Some(format!("estimator out of reach: {what}, {mode}"))
    }

    /// The summary line: "estimator: out of reach 99.8 % of the time (torque above model
    /// 99.8 %), open loop 40.1 %", or "estimator: in reach all the time"; `None` with the
    /// estimator off (or no estimate).
    pub fn summary(&self) -> Option<String> {
        if self.estimates == 0 {
            return None;
        }
        if self.out == 0 {
            return Some("estimator: in reach all the time".to_string());
        }
        let pct = |n: u64| 100.0 * n as f64 / self.estimates as f64;
        let reasons: Vec<String> = self
            .by_reason
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, n)| **n > 0)
            .map(|(r, n)| format!("{} {:.1} %", reason_text(r as u8), pct(*n)))
            .collect();
        Some(format!(
            "estimator: out of reach {:.1} % of the time ({}), open loop {:.1} %",
            pct(self.out),
            reasons.join(", "),
            pct(self.open_loop)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(t: f64, flags: u8, health: u32, innovation_nm: f64) -> Estimate {
        Estimate {
            input_time_s: t,
            estimator: EstimatorFlags::ENABLED | flags,
            health: Health(health),
            torque_innovation_nm: innovation_nm,
            ..Default::default()
        }
    }

    const ABOVE: u8 = EstimatorFlags::OUT_OF_REACH
        | (EstimatorFlags::REACH_TORQUE_ABOVE_MODEL << EstimatorFlags::REACH_REASON_SHIFT);

    /// The line and summary: 15 kN·m above the model, backed off, then the injection
    /// back; the time fraction and the reason in the summary.
    #[test]
    fn line_and_summary_say_out_of_reach_with_the_reason() {
        let mut r = ReachTally::default();
        for k in 0..100 {
            r.note(&est(k as f64 * 0.1, 0, 0, 100.0));
        }
        assert_eq!(r.live_text(), None);
        assert_eq!(
            r.summary().as_deref(),
            Some("estimator: in reach all the time")
        );
        for k in 100..1100 {
            r.note(&est(
                k as f64 * 0.1,
                ABOVE,
                Health::ESTIMATOR_OPEN_LOOP,
                15e3,
            ));
        }
        assert_eq!(
            r.live_text().as_deref(),
            Some("estimator out of reach: torque +15.0 kN·m above model, open loop")
        );
        for k in 1100..1200 {
            r.note(&est(k as f64 * 0.1, ABOVE, 0, 15e3));
        }
        assert_eq!(
            r.live_text().as_deref(),
            Some("estimator out of reach: torque +15.0 kN·m above model, adaptation held")
        );
        assert_eq!(
            r.summary().as_deref(),
            Some(
                "estimator: out of reach 91.7 % of the time (torque above model 91.7 %), open loop 83.3 %"
            )
        );
    }

    /// The mean skips estimates that did not use the torque, follows the rig time, and the
    /// estimator off gives no summary.
    #[test]
    fn mean_skips_unused_torque_and_off_is_silent() {
        let mut r = ReachTally::default();
        let below = EstimatorFlags::OUT_OF_REACH
            | (EstimatorFlags::REACH_TORQUE_BELOW_MODEL << EstimatorFlags::REACH_REASON_SHIFT);
        r.note(&est(0.0, below, 0, -8e3));
        r.note(&est(
            1.0,
            below | EstimatorFlags::TORQUE_UNUSED,
            0,
            f64::NAN,
        ));
        assert_eq!(
            r.live_text().as_deref(),
            Some("estimator out of reach: torque 8.0 kN·m below model, adaptation held")
        );
        let sat = EstimatorFlags::OUT_OF_REACH
            | (EstimatorFlags::REACH_INJECTION_SATURATED << EstimatorFlags::REACH_REASON_SHIFT);
        r.note(&est(2.0, sat, Health::ESTIMATOR_OPEN_LOOP, 3e3));
        assert_eq!(
            r.live_text().as_deref(),
            Some("estimator out of reach: speed correction saturated, open loop")
        );
        let mut off = ReachTally::default();
        off.note(&Estimate::default());
        assert_eq!(off.summary(), None);
        assert_eq!(off.estimates, 0);
    }
}

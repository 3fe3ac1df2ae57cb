//! The twin against the truth of a synthetic run, at the truth's sample times (`drilltwin
//! run`'s summary line): bit-rpm mean and RMS error, stuck fraction and stick-state agreement,
//! and the estimates' stick–slip severity over full windows only ([`TruthCompare`]).

use drilltwin_shared::units::rad_s_to_rpm;
use drilltwin_shared::{Estimate, Health};

use crate::source::synth::Truth;

/// Running comparison of estimates with the truth.
#[derive(Debug, Default, Clone)]
pub struct TruthCompare {
    n: u64,
    sq: f64,
    est_sum: f64,
    true_sum: f64,
    stuck_agree: u64,
    est_stuck: u64,
    true_stuck: u64,
    severity: SeverityStats,
}

impl TruthCompare {
    /// Take one estimate. It is compared with `truth[k]` when its input time is the `k`-th
    /// sample time of a stream at `rate_hz` (the truth's index); every estimate counts for the
    /// severity.
    pub fn push(&mut self, e: &Estimate, truth: &[Truth], rate_hz: f64) {
        self.severity.push(e);
        let x = e.input_time_s * rate_hz;
        let k = x.round();
        if (x - k).abs() > 1e-6 || k < 0.0 {
            return;
        }
        if let Some(t) = truth.get(k as usize) {
            let (a, b) = (
                rad_s_to_rpm(e.bit_speed_rad_s),
                rad_s_to_rpm(t.bit_speed_rad_s),
            );
            self.n += 1;
            self.sq += (a - b) * (a - b);
            self.est_sum += a;
            self.true_sum += b;
            self.stuck_agree += u64::from(e.stuck == t.stuck);
            self.est_stuck += u64::from(e.stuck != 0);
            self.true_stuck += u64::from(t.stuck != 0);
        }
    }

    /// The summary line.
    pub fn summary(&self) -> String {
        let nf = self.n.max(1) as f64;
        format!(
            "twin vs truth at {} sample times: bit rpm mean {:.1} (truth {:.1}), RMS error {:.2} rpm; stuck {:.1} % of the time (truth {:.1} %), stick state agrees {:.1} %; {}",
            self.n,
            self.est_sum / nf,
            self.true_sum / nf,
            (self.sq / nf).sqrt(),
            100.0 * self.est_stuck as f64 / nf,
            100.0 * self.true_stuck as f64 / nf,
            100.0 * self.stuck_agree as f64 / nf,
            self.severity.describe()
        )
    }
}

/// Summary of the estimates' stick–slip severity: the maximum over full windows only
/// (`Health::SEVERITY_WINDOW_FILLING` clear); a severity over a window that is still filling
/// (start-up, after a recovery) is counted but not in the maximum, so that the spin-up
/// transient does not read as stick–slip.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct SeverityStats {
    /// Largest full-window severity (None: no full window yet).
    max_full: Option<f64>,
    /// Estimates whose window was still filling.
    filling: u64,
}

impl SeverityStats {
    fn push(&mut self, e: &Estimate) {
        if e.health.has(Health::SEVERITY_WINDOW_FILLING) {
            self.filling += 1;
        } else if e.severity.is_finite() {
            self.max_full = Some(self.max_full.map_or(e.severity, |m| m.max(e.severity)));
        }
    }

    /// "max severity …" for the summary line.
    fn describe(&self) -> String {
        let max = match self.max_full {
            Some(m) => format!("{m:.2}"),
            None => "n/a (no full window)".into(),
        };
        format!(
            "max severity {max} (full windows; {} estimates before the window filled not counted)",
            self.filling
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(severity: f64, filling: bool) -> Estimate {
        Estimate {
            severity,
            health: Health(if filling {
                Health::SEVERITY_WINDOW_FILLING | Health::CONTACT
            } else {
                Health::CONTACT
            }),
            ..Estimate::default()
        }
    }

    /// A start-up spike while the window fills is not the maximum; full windows are.
    #[test]
    fn severity_summary_ignores_filling_windows() {
        let mut s = SeverityStats::default();
        s.push(&est(42.66, true));
        s.push(&est(3.0, true));
        assert_eq!(s.max_full, None);
        assert!(s.describe().contains("n/a"), "{}", s.describe());
        s.push(&est(0.02, false));
        s.push(&est(0.05, false));
        s.push(&est(0.01, false));
        assert_eq!(s.max_full, Some(0.05));
        assert_eq!(s.filling, 2);
        assert!(
            s.describe()
                .starts_with("max severity 0.05 (full windows; 2 "),
            "{}",
            s.describe()
        );
    }
}

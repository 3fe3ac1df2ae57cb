//! The estimate's quality as one number, for the rig's displays (the WITS0 output's quality
//! item, `output/wits0_record.rs`) and the live view: how far the estimate is backed by the
//! measurements, read from the kernel's `Health` bits and estimator flags (docs/estimation.md,
//! "Out of reach"). The worst that applies wins:
//!
//! | code | name | when |
//! |---:|---|---|
//! | 0 | `backed` | the estimator on and in reach, every input taken |
//! | 1 | `degraded` | an input channel held, rejected or contradicting ([`Health::INPUT_MASK`], [`Health::CONTRADICTION_MASK`]), the solver at its bound or the state recovered, the severity window still filling, or the torque innovation RMS above the estimator's threshold |
//! | 2 | `out-of-reach` | the estimator out of reach, its adaptation held (the injection back) |
//! | 3 | `not-backed` | the estimate is the open-loop twin's: the estimator off, its injection backed off ([`Health::ESTIMATOR_OPEN_LOOP`]) or the measured torque not used this step |

use drilltwin_shared::Health;
use drilltwin_shared::wire::{Estimate, EstimatorFlags};

/// The quality codes and names, by code (the table of the module docs).
pub const QUALITY: [(u8, &str); 4] = [
    (0, "backed"),
    (1, "degraded"),
    (2, "out-of-reach"),
    (3, "not-backed"),
];

/// The quality code of `e` (0–3, see the module docs).
pub fn quality_code(e: &Estimate) -> u8 {
    let h = e.health;
    let est = e.estimator;
    if est & EstimatorFlags::ENABLED == 0
        || h.has(Health::ESTIMATOR_OPEN_LOOP)
        || est & EstimatorFlags::TORQUE_UNUSED != 0
    {
        return 3;
    }
    if est & EstimatorFlags::OUT_OF_REACH != 0 {
        return 2;
    }
    let degraded = Health::INPUT_MASK
        | Health::CONTRADICTION_MASK
        | Health::NOT_CONVERGED
        | Health::STATE_RECOVERED
        | Health::SEVERITY_WINDOW_FILLING;
    if h.0 & degraded != 0 || est & EstimatorFlags::POOR_QUALITY != 0 {
        return 1;
    }
    0
}

/// The name of quality `code` (`"?"` for a code not in [`QUALITY`]).
pub fn quality_name(code: u8) -> &'static str {
    QUALITY
        .iter()
        .find(|(c, _)| *c == code)
        .map_or("?", |(_, n)| n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(health: u32, flags: u8) -> Estimate {
        Estimate {
            health: Health(health),
            estimator: flags,
            ..Estimate::default()
        }
    }

    /// Each rule alone gives its code, and the worst wins.
    #[test]
    fn the_worst_that_applies_wins() {
        let on = EstimatorFlags::ENABLED;
        assert_eq!(quality_code(&est(0, on)), 0);
        assert_eq!(quality_code(&est(Health::CONTACT, on)), 0, "a state");
        assert_eq!(quality_code(&est(Health::HELD_SPEED, on)), 1);
        assert_eq!(quality_code(&est(Health::BIT_BELOW_HOLE, on)), 1);
        assert_eq!(quality_code(&est(Health::SEVERITY_WINDOW_FILLING, on)), 1);
        assert_eq!(quality_code(&est(0, on | EstimatorFlags::POOR_QUALITY)), 1);
        let out = on | EstimatorFlags::OUT_OF_REACH;
        assert_eq!(quality_code(&est(Health::HELD_SPEED, out)), 2);
        assert_eq!(quality_code(&est(Health::ESTIMATOR_OPEN_LOOP, out)), 3);
        assert_eq!(quality_code(&est(0, on | EstimatorFlags::TORQUE_UNUSED)), 3);
        assert_eq!(quality_code(&est(0, 0)), 3, "estimator off");
        assert_eq!(quality_name(2), "out-of-reach");
        assert_eq!(quality_name(9), "?");
    }
}

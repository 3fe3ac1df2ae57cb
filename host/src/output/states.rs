//! What a person sees of the rig's operating state (issue 14 item 2; kernel `operation`,
//! docs/operating-states.md): the live line's state name and pumps, and the session summary's
//! time per state, the held and contradicting channels (`Health` bits 13–17), a string length
//! the twin refused to re-mesh to (bit 18) and the drives' missing input or limit (bits 19–20),
//! counted over the estimates. Names from the one table, `drilltwin_shared::wire::{OperatingState, Pumps}`.

use drilltwin_shared::Health;
use drilltwin_shared::wire::{Estimate, OperatingState, Pumps};

/// The rig-channel and drive health bits the live line and the summary count (names from the
/// one table, [`Health::name`]): the held and contradicting rig channels (bits 13–17), a
/// refused string length (bit 18) and the top drive / mud motor's missing input or limit
/// (bits 19–20).
pub const RIG_HEALTH: [u32; 8] = [
    Health::BIT_BELOW_HOLE,
    Health::HOOK_BELOW_BLOCK,
    Health::NEGATIVE_FLOW,
    Health::DEPTH_JUMP,
    Health::HELD_RIG,
    Health::STRING_LENGTH_REFUSED,
    Health::DRIVE_INPUT_MISSING,
    Health::DRIVE_AT_LIMIT,
];

/// Time per state and the rig-channel flags over a session.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StateTally {
    /// Estimates counted.
    pub estimates: u64,
    /// Rig time per state (index: code), s.
    pub time_s: [f64; OperatingState::ALL.len()],
    /// Estimates with the pumps off / on / unknown (index: code).
    pub pumps: [u64; Pumps::ALL.len()],
    /// Estimates with each bit of [`RIG_HEALTH`].
    pub flagged: [u64; RIG_HEALTH.len()],
    last_time_s: Option<f64>,
    last_state: u8,
}

impl StateTally {
    /// Count one estimate: the rig time since the previous one goes to the previous state.
    pub fn note(&mut self, e: &Estimate) {
        self.estimates += 1;
        if let Some(t0) = self.last_time_s {
            let dt = e.input_time_s - t0;
            if dt.is_finite() && dt > 0.0 {
                let i = usize::from(OperatingState::from_code(self.last_state).code());
                self.time_s[i] += dt;
            }
        }
        self.last_time_s = Some(e.input_time_s);
        self.last_state = e.operating_state;
        let p = usize::from(Pumps::from_code(e.pumps).code());
        self.pumps[p] += 1;
        for (n, bit) in self.flagged.iter_mut().zip(RIG_HEALTH) {
            if e.health.has(bit) {
                *n += 1;
            }
        }
    }

    /// The summary line: "operating states: drilling 240.0 s (62.1 %), in-slips 45.0 s …;
    /// pumps off 12.3 %; rig channels: held-rig 2 estimates, depth-jump 1"; `None` before an
    /// estimate.
    pub fn summary(&self) -> Option<String> {
        if self.estimates == 0 {
            return None;
        }
        let total: f64 = self.time_s.iter().sum();
        let mut parts = Vec::new();
        for (s, t) in OperatingState::ALL.iter().zip(self.time_s) {
            if t > 0.0 {
                parts.push(format!(
                    "{} {:.1} s ({:.1} %)",
                    s.name(),
                    t,
                    100.0 * t / total.max(1e-300)
                ));
            }
        }
        if parts.is_empty() {
            parts.push("no rig time".into());
        }
        let n = self.estimates as f64;
        let pumps: Vec<String> = Pumps::ALL
            .iter()
            .zip(self.pumps)
            .filter(|(_, c)| *c > 0)
            .map(|(p, c)| format!("{} {:.1} %", p.name(), 100.0 * c as f64 / n))
            .collect();
        let flags: Vec<String> = RIG_HEALTH
            .iter()
            .zip(self.flagged)
            .filter(|(_, c)| *c > 0)
            .map(|(bit, c)| format!("{} {c}", Health::name(*bit)))
            .collect();
        Some(format!(
            "operating states: {}; {}; rig channels held/contradicting, drives: {} (estimates)",
            parts.join(", "),
            pumps.join(", "),
            if flags.is_empty() {
                "none".to_string()
            } else {
                flags.join(", ")
            }
        ))
    }

    /// The state and pumps of the latest estimate, for the live line ("drilling, pumps-on").
    pub fn live_text(e: &Estimate) -> String {
        format!(
            "{} {}",
            OperatingState::from_code(e.operating_state).name(),
            Pumps::from_code(e.pumps).name()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est(t: f64, s: OperatingState, p: Pumps, health: u32) -> Estimate {
        Estimate {
            input_time_s: t,
            operating_state: s.code(),
            pumps: p.code(),
            health: Health(health),
            ..Estimate::default()
        }
    }

    /// Time goes to the state that held over it; pumps and flags are counted per estimate.
    #[test]
    fn time_per_state_and_flags() {
        let mut t = StateTally::default();
        assert_eq!(t.summary(), None);
        t.note(&est(0.0, OperatingState::Drilling, Pumps::On, 0));
        t.note(&est(
            3.0,
            OperatingState::InSlips,
            Pumps::Off,
            Health::HELD_RIG,
        ));
        t.note(&est(
            4.0,
            OperatingState::InSlips,
            Pumps::Off,
            Health::DEPTH_JUMP,
        ));
        assert_eq!(t.time_s[OperatingState::Drilling.code() as usize], 3.0);
        assert_eq!(t.time_s[OperatingState::InSlips.code() as usize], 1.0);
        let s = t.summary().unwrap();
        assert!(s.contains("drilling 3.0 s (75.0 %)"), "{s}");
        assert!(s.contains("in-slips 1.0 s (25.0 %)"), "{s}");
        assert!(s.contains("pumps-off 66.7 %"), "{s}");
        assert!(
            s.contains("held-rig 1, depth-jump 1") || s.contains("depth-jump 1, held-rig 1"),
            "{s}"
        );
        assert_eq!(
            StateTally::live_text(&est(0.0, OperatingState::TrippingOut, Pumps::Off, 0)),
            "tripping-out pumps-off"
        );
    }
}

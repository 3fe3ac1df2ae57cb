//! The rig-day stream's truth label: the operating state of each sample by a physical definition
//! on the truth's own quantities (true bit and hole depth, true quill speed, the block's
//! noise-free speed, the string's load on the hook in the slips), debounced by a minimum dwell,
//! written in the one code table [`OperatingState`] / [`Pumps`] (`shared/src/wire/operation.rs`;
//! docs/operating-states.md "The rig-day truth"). No MODEL.md equation: labelling, not physics.
//!
//! The definition (what a drilling engineer calls the state, from what the truth knows):
//! * **in slips**: the slips carry the string — inside the script's slips operation, the
//!   string's load on the hook below [`SLIPS_STRING_FRACTION`] of its hanging weight;
//! * **on bottom**: the true bit within [`ON_BOTTOM_GAP_M`] of the true hole bottom;
//! * **rotating**: the true quill speed at or above [`ROTATING_RPM`] (forward: a string
//!   unwinding backwards after a stop is not rotating);
//! * **moving** (tripping in / out): the block's noise-free speed at or above
//!   [`TRIP_SPEED_M_S`], down = in;
//! * **pumps on**: the scripted (noise-free) flow at or above [`PUMPS_ON_L_MIN`].
//!
//! combined by the priority of the kernel's classifier (in slips, on bottom, moving, still) in
//! [`physical_state`], the one place that maps the truth onto the code table. A state then has
//! to last [`MIN_DWELL_S`] to be one ([`Debounce`]): a shorter run is absorbed into the state
//! before it, and an accepted state is dated back to its first sample (an offline debounce,
//! with a look-ahead of the dwell) so that the label changes when the physics does.

use std::collections::VecDeque;

use drilltwin_shared::wire::{OperatingState, Pumps};

/// On bottom: the true bit within this of the true hole bottom, m. 0.3 m (≈ 1 ft), the
/// on-bottom tolerance of rig-state detection (`rig.on_bottom_tolerance_m`'s default): a bit
/// bouncing at a tag by centimetres is on bottom; a bit picked up by more than a foot is not.
pub const ON_BOTTOM_GAP_M: f64 = 0.3;
/// Rotating: the true quill speed at or above this, rpm (`rig.rotating_rpm`'s default: below it
/// a top drive is parked or creeping).
pub const ROTATING_RPM: f64 = 5.0;
/// Tripping: the block moving at this speed or faster, m/s (`rig.trip_speed_m_s`'s default:
/// tripping runs at 0.3–1 m/s, a pick-up or a tag at ≤ 0.1 m/s is not a trip).
pub const TRIP_SPEED_M_S: f64 = 0.25;
/// In slips: the string's load on the hook below this fraction of its hanging weight (the slips
/// carry at least 90 % of it; the slack-off onto the slips takes 3 s in the script).
pub const SLIPS_STRING_FRACTION: f64 = 0.1;
/// Pumps on: the flow at or above this, L/min (`rig.pumps_on_l_min`'s default, ≈ 50 gpm: far
/// below any circulating rate, above a flow meter's zero).
pub const PUMPS_ON_L_MIN: f64 = 200.0;
/// A state must last this long to be one, s: no rig operation is shorter than a second (setting
/// slips takes ≈ 2 s), so a shorter run is a flicker of the definition at its threshold.
pub const MIN_DWELL_S: f64 = 1.0;

/// What the truth knows about one sample, for the definition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physical {
    /// The slips carry the string.
    pub in_slips: bool,
    /// True hole depth − true bit depth, m.
    pub gap_m: f64,
    /// True quill speed, rpm.
    pub quill_rpm: f64,
    /// Block speed, m/s (+ down).
    pub block_down_m_s: f64,
}

/// The state by the definition of the module head (before the dwell).
pub fn physical_state(p: &Physical) -> OperatingState {
    let rotating = p.quill_rpm >= ROTATING_RPM;
    if p.in_slips {
        OperatingState::InSlips
    } else if p.gap_m <= ON_BOTTOM_GAP_M {
        if rotating {
            OperatingState::Drilling
        } else {
            OperatingState::Sliding
        }
    } else if p.block_down_m_s.abs() >= TRIP_SPEED_M_S {
        if p.block_down_m_s > 0.0 {
            OperatingState::TrippingIn
        } else {
            OperatingState::TrippingOut
        }
    } else if rotating {
        OperatingState::RotatingOffBottom
    } else {
        OperatingState::OffBottomStill
    }
}

/// Pumps by the definition.
pub fn physical_pumps(flow_l_min: f64) -> Pumps {
    if flow_l_min >= PUMPS_ON_L_MIN {
        Pumps::On
    } else {
        Pumps::Off
    }
}

/// The minimum-dwell debounce with look-ahead: items go in with their raw state, come out
/// [`Self::delay`] items later labelled with the debounced state (a new state is taken once it
/// lasted `dwell` items, from its first item on).
#[derive(Debug)]
pub struct Debounce<T> {
    dwell: usize,
    queue: VecDeque<(T, OperatingState)>,
    current: Option<OperatingState>,
    candidate: OperatingState,
    count: usize,
}

impl<T> Debounce<T> {
    /// A debounce of `dwell` items (≥ 1).
    pub fn new(dwell: usize) -> Self {
        let dwell = dwell.max(1);
        Self {
            dwell,
            queue: VecDeque::with_capacity(dwell + 1),
            current: None,
            candidate: OperatingState::Unknown,
            count: 0,
        }
    }

    /// Items held back (the look-ahead).
    pub fn delay(&self) -> usize {
        self.dwell
    }

    /// Put one item in with its raw state; returns the item that leaves, labelled.
    pub fn push(&mut self, item: T, raw: OperatingState) -> Option<(T, OperatingState)> {
        let current = *self.current.get_or_insert(raw);
        if raw == current {
            self.count = 0;
        } else if raw == self.candidate && self.count > 0 {
            self.count += 1;
        } else {
            self.candidate = raw;
            self.count = 1;
        }
        self.queue.push_back((item, current));
        if self.count >= self.dwell {
            self.current = Some(raw);
            let n = self.queue.len();
            for q in self.queue.range_mut(n - self.count..) {
                q.1 = raw;
            }
            self.count = 0;
        }
        if self.queue.len() > self.dwell {
            self.queue.pop_front()
        } else {
            None
        }
    }

    /// The items still held, at the end of the stream (a run shorter than the dwell at the end
    /// keeps the state before it).
    pub fn pop_end(&mut self) -> Option<(T, OperatingState)> {
        self.queue.pop_front()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use OperatingState::*;

    fn run(raw: &[OperatingState], dwell: usize) -> Vec<OperatingState> {
        let mut d = Debounce::new(dwell);
        let mut out = Vec::new();
        for (i, &r) in raw.iter().enumerate() {
            if let Some((j, s)) = d.push(i, r) {
                assert_eq!(j, out.len());
                out.push(s);
            }
        }
        while let Some((_, s)) = d.pop_end() {
            out.push(s);
        }
        out
    }

    /// Runs shorter than the dwell are absorbed, longer ones dated back to their start.
    #[test]
    fn short_runs_absorbed_long_runs_dated_back() {
        let raw = [
            Drilling, Drilling, InSlips, InSlips, Drilling, Drilling, InSlips, InSlips, InSlips,
            Sliding, InSlips, InSlips,
        ];
        assert_eq!(
            run(&raw, 3),
            [
                Drilling, Drilling, Drilling, Drilling, Drilling, Drilling, InSlips, InSlips,
                InSlips, InSlips, InSlips, InSlips,
            ]
        );
        // A short run at the end keeps the state before it.
        assert_eq!(
            run(&[Drilling, Drilling, Drilling, Sliding], 2),
            [Drilling; 4]
        );
        assert_eq!(
            run(&[Drilling, Sliding, Sliding], 1),
            [Drilling, Sliding, Sliding]
        );
    }

    /// The priority of the definition: slips, bottom, moving, still.
    #[test]
    fn priority_of_the_definition() {
        let p = Physical {
            in_slips: false,
            gap_m: 0.1,
            quill_rpm: 120.0,
            block_down_m_s: 0.0,
        };
        assert_eq!(physical_state(&p), Drilling);
        assert_eq!(
            physical_state(&Physical {
                in_slips: true,
                ..p
            }),
            InSlips
        );
        let off = Physical { gap_m: 3.0, ..p };
        assert_eq!(physical_state(&off), RotatingOffBottom);
        assert_eq!(
            physical_state(&Physical {
                quill_rpm: -17.0,
                ..off
            }),
            OffBottomStill
        );
        assert_eq!(
            physical_state(&Physical {
                block_down_m_s: -0.5,
                ..off
            }),
            TrippingOut
        );
        assert_eq!(physical_pumps(199.0), Pumps::Off);
        assert_eq!(physical_pumps(200.0), Pumps::On);
    }
}

//! Stage 1 of [`Twin::step`]: the surface input, validated field by field against the model's
//! plausibility limits (`[input]` in the configuration, converted once in
//! [`crate::model`]). A missing channel (its valid bit clear) holds the last good value and sets
//! its `HELD_*` bit; a present but non-finite or out-of-range value does the same and also sets
//! `INPUT_REJECTED`. Input time must be finite and non-decreasing, except that a time that stays
//! behind the held one for [`TIME_REANCHOR_STEPS`] consecutive steps becomes the new time base.
//!
//! Channels that contradict each other (issue 14; thresholds in `[rig]`) are held too, each
//! with its own bit, never a reset: a bit depth deeper than the hole depth
//! ([`Health::BIT_BELOW_HOLE`]), a hook load below the block weight while rotating
//! ([`Health::HOOK_BELOW_BLOCK`], with `HELD_HOOK_LOAD`), a negative flow beyond the meter's
//! zero noise ([`Health::NEGATIVE_FLOW`]), a bit depth that jumps by more than a stand in one
//! step ([`Health::DEPTH_JUMP`]; taken as the new depth if it persists). A rig-state channel
//! (bit depth, hole depth, block position, flow) that had a value and is not taken sets
//! [`Health::HELD_RIG`]. Then [`Twin::classify`] runs the operating-state classifier on the
//! held channels.

use drilltwin_shared::wire::{Channels, Health, SurfaceInput};

use super::Twin;
use crate::operation::RigChannels;

/// Plausibility bounds of the rig-state channels (wire version 2, issue 14), SI. They are held
/// like the others, and a present but implausible value is rejected (`INPUT_REJECTED`, last good
/// value held; `HELD_RIG` for bit depth, hole depth, block position and flow once they had a
/// value). The operating-state classifier reads bit depth, hole depth and flow.
///
/// Bit and hole depth, m: 0 … 20 000 (the longest string `validate` accepts; the deepest wells
/// are ≈ 12.3 km).
pub const MAX_DEPTH_M: f64 = 20_000.0;
/// Block position, m: −10 … 100 (a derrick is ≤ 60 m high; below the reference by a few metres
/// at most).
pub const BLOCK_POSITION_RANGE_M: (f64, f64) = (-10.0, 100.0);
/// Flow in, m³/s: 0 … 0.5 (30 000 L/min; the largest rig pumps deliver ≈ 6000 L/min together).
pub const MAX_FLOW_M3_S: f64 = 0.5;
/// Standpipe pressure, Pa: 0 … 1e8 (1000 bar; rig pumps are rated ≤ 7500 psi ≈ 517 bar).
pub const MAX_STANDPIPE_PRESSURE_PA: f64 = 1.0e8;

/// After this many consecutive steps whose input time is finite, behind the held time and
/// non-decreasing among themselves, the input clock is taken as the new time base (accepted,
/// no longer flagged). Without it a single far-future time stamp (a glitch such as 1e300 s)
/// would be held forever and every later input flagged `HELD_TIME` (found by the input property
/// test, tests/kernel_input_props.rs).
pub const TIME_REANCHOR_STEPS: u32 = 64;

/// A flow meter's zero noise, m³/s (50 L/min): a flow in between −this and 0 is taken as it is
/// (the pumps are off); one below −this is held and flagged [`Health::NEGATIVE_FLOW`] (with
/// `INPUT_REJECTED`: no flow is negative).
pub const FLOW_ZERO_TOLERANCE_M3_S: f64 = 50.0 * drilltwin_shared::units::L_MIN;

impl<const N: usize> Twin<N> {
    /// Validate the input field by field against the model's limits and the channels against
    /// each other; update the held values.
    pub(super) fn accept_input(&mut self, input: &SurfaceInput) -> Health {
        let mut h = 0u32;
        let valid = input.valid;
        let lim = self.model.limits;
        let mut seen = self.seen;
        let mut take = |bit: u32, held: u32, value: f64, lo: f64, hi: f64, slot: &mut f64| {
            if !valid.has(bit) {
                h |= held;
            } else if !value.is_finite() || value < lo || value > hi {
                h |= held | Health::INPUT_REJECTED;
            } else {
                *slot = value;
                seen |= bit;
            }
        };
        let mut g = self.last_good;
        take(
            Channels::SPEED,
            Health::HELD_SPEED,
            input.surface_speed_rad_s,
            0.0,
            lim[0],
            &mut g.surface_speed_rad_s,
        );
        take(
            Channels::WOB,
            Health::HELD_WOB,
            input.wob_setpoint_n,
            0.0,
            lim[1],
            &mut g.wob_setpoint_n,
        );
        take(
            Channels::TORQUE,
            Health::HELD_TORQUE,
            input.surface_torque_nm,
            -lim[2],
            lim[2],
            &mut g.surface_torque_nm,
        );
        take(
            Channels::HOOK_LOAD,
            Health::HELD_HOOK_LOAD,
            input.hook_load_n,
            0.0,
            lim[3],
            &mut g.hook_load_n,
        );
        // Contradiction: the hook always carries the block, and a string in slips cannot
        // rotate, so a hook load well below the block weight while rotating is a fault.
        let rig = self.rig;
        if valid.has(Channels::HOOK_LOAD)
            && h & Health::HELD_HOOK_LOAD == 0
            && g.surface_speed_rad_s >= rig.rotating_rad_s
            && g.hook_load_n < rig.block_weight_n - rig.hook_below_block_n
        {
            g.hook_load_n = self.last_good.hook_load_n;
            h |= Health::HOOK_BELOW_BLOCK | Health::HELD_HOOK_LOAD;
            seen = (seen & !Channels::HOOK_LOAD) | (self.seen & Channels::HOOK_LOAD);
        }
        // The rig-state channels: held like the others; HELD_RIG when one that had a value is
        // not taken (missing, implausible, contradicting).
        let plausible = |bit: u32, value: f64, lo: f64, hi: f64, h: &mut u32| -> Option<f64> {
            if !valid.has(bit) {
                None
            } else if value.is_finite() && value >= lo && value <= hi {
                Some(value)
            } else {
                *h |= Health::INPUT_REJECTED;
                None
            }
        };
        // A rig-state channel takes its candidate (valid, plausible, not contradicting), else
        // holds its value, with HELD_RIG once it had one.
        let store = |candidate: Option<f64>, slot: &mut f64, h: &mut u32| match candidate {
            Some(v) => *slot = v,
            None if slot.is_finite() => *h |= Health::HELD_RIG,
            None => {}
        };
        // Hole depth first: the bit depth is checked against it.
        let hole = plausible(
            Channels::HOLE_DEPTH,
            input.hole_depth_m,
            0.0,
            MAX_DEPTH_M,
            &mut h,
        );
        store(hole, &mut g.hole_depth_m, &mut h);
        let bit = match plausible(Channels::DEPTH, input.bit_depth_m, 0.0, MAX_DEPTH_M, &mut h) {
            Some(v) if g.hole_depth_m.is_finite() && v > g.hole_depth_m + rig.bit_below_hole_m => {
                h |= Health::BIT_BELOW_HOLE;
                None
            }
            Some(v)
                if g.bit_depth_m.is_finite()
                    && libm::fabs(v - g.bit_depth_m) > rig.max_depth_jump_m =>
            {
                self.depth_jump_steps = self.depth_jump_steps.saturating_add(1);
                if self.depth_jump_steps > rig.depth_reanchor_steps {
                    log::warn!("drilltwin: bit depth re-anchored at {v} m after a jump");
                    self.depth_jump_steps = 0;
                    Some(v)
                } else {
                    h |= Health::DEPTH_JUMP;
                    None
                }
            }
            Some(v) => {
                self.depth_jump_steps = 0;
                Some(v)
            }
            None => None,
        };
        store(bit, &mut g.bit_depth_m, &mut h);
        let block = plausible(
            Channels::BLOCK_POSITION,
            input.block_position_m,
            BLOCK_POSITION_RANGE_M.0,
            BLOCK_POSITION_RANGE_M.1,
            &mut h,
        );
        store(block, &mut g.block_position_m, &mut h);
        let flow = input.flow_in_m3_s;
        let flow =
            if valid.has(Channels::FLOW) && flow.is_finite() && flow < -FLOW_ZERO_TOLERANCE_M3_S {
                h |= Health::NEGATIVE_FLOW | Health::INPUT_REJECTED;
                None
            } else {
                plausible(
                    Channels::FLOW,
                    flow,
                    -FLOW_ZERO_TOLERANCE_M3_S,
                    MAX_FLOW_M3_S,
                    &mut h,
                )
            };
        store(flow, &mut g.flow_in_m3_s, &mut h);
        if let Some(v) = plausible(
            Channels::SPEED_SETPOINT,
            input.speed_setpoint_rad_s,
            0.0,
            lim[0],
            &mut h,
        ) {
            g.speed_setpoint_rad_s = v;
        }
        if let Some(v) = plausible(
            Channels::STANDPIPE_PRESSURE,
            input.standpipe_pressure_pa,
            0.0,
            MAX_STANDPIPE_PRESSURE_PA,
            &mut h,
        ) {
            g.standpipe_pressure_pa = v;
        }
        if valid.has(Channels::TOOL) {
            if input.tool_on <= 1 {
                g.tool_on = input.tool_on;
            } else {
                h |= Health::HELD_TOOL | Health::INPUT_REJECTED;
            }
        } else {
            h |= Health::HELD_TOOL;
        }
        let t = input.time_s;
        if t.is_finite() && t >= self.last_good.time_s {
            g.time_s = t;
            self.time_behind = 0;
        } else if t.is_finite() {
            // Behind the held time: a glitch, unless it persists (then the held time was one).
            if self.time_behind == 0 || t >= self.time_behind_last {
                self.time_behind = self.time_behind.saturating_add(1);
            } else {
                self.time_behind = 1;
            }
            self.time_behind_last = t;
            if self.time_behind >= TIME_REANCHOR_STEPS {
                log::warn!("drilltwin: input clock re-anchored at {t} s");
                g.time_s = t;
                self.time_behind = 0;
            } else {
                h |= Health::HELD_TIME | Health::INPUT_REJECTED;
            }
        } else {
            self.time_behind = 0;
            h |= Health::HELD_TIME | Health::INPUT_REJECTED;
        }
        // The held input: the set-point and measured channels always (a held value is a value),
        // a rig-state channel from its first good value on (before it: NaN, bit clear).
        let mut held = Channels::SPEED
            | Channels::WOB
            | Channels::TORQUE
            | Channels::HOOK_LOAD
            | Channels::TOOL;
        for (bit, x) in [
            (Channels::DEPTH, g.bit_depth_m),
            (Channels::FLOW, g.flow_in_m3_s),
            (Channels::HOLE_DEPTH, g.hole_depth_m),
            (Channels::BLOCK_POSITION, g.block_position_m),
            (Channels::SPEED_SETPOINT, g.speed_setpoint_rad_s),
            (Channels::STANDPIPE_PRESSURE, g.standpipe_pressure_pa),
        ] {
            if x.is_finite() {
                held |= bit;
            }
        }
        g.valid = Channels(held);
        self.last_good = g;
        self.seen = seen;
        Health(h)
    }

    /// The rig's operating state from the held channels (`crate::operation`); a measured
    /// channel never accepted yet is absent (NaN), not its construction default.
    pub(super) fn classify(&mut self) {
        let g = &self.last_good;
        let seen = |bit: u32, x: f64| if self.seen & bit != 0 { x } else { f64::NAN };
        let c = RigChannels {
            bit_depth_m: g.bit_depth_m,
            hole_depth_m: g.hole_depth_m,
            hook_load_n: seen(Channels::HOOK_LOAD, g.hook_load_n),
            surface_speed_rad_s: seen(Channels::SPEED, g.surface_speed_rad_s),
            surface_wob_n: seen(Channels::WOB, g.wob_setpoint_n),
            flow_m3_s: g.flow_in_m3_s,
        };
        self.classifier.step(&self.rig, &c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::twin::Twin;
    use crate::twin::test_support::paper;

    const HELD_ANY: u32 = Health::HELD_SPEED
        | Health::HELD_WOB
        | Health::HELD_TORQUE
        | Health::HELD_HOOK_LOAD
        | Health::HELD_TOOL
        | Health::HELD_TIME;

    fn good(t: f64) -> SurfaceInput {
        let mut i = SurfaceInput::new(t, 10.0, 120e3, true);
        i.surface_torque_nm = 9e3;
        i.hook_load_n = 1.2e6;
        i.valid = Channels(Channels::MEASURED);
        i
    }

    /// A complete, plausible input is taken as it is, with no health bit.
    #[test]
    fn plausible_input_is_accepted() {
        let mut t = paper(|_| {});
        let h = t.accept_input(&good(0.5));
        assert_eq!(h, Health(0));
        let g = t.last_good;
        assert_eq!(
            (
                g.time_s,
                g.surface_speed_rad_s,
                g.wob_setpoint_n,
                g.surface_torque_nm,
                g.hook_load_n,
                g.tool_on
            ),
            (0.5, 10.0, 120e3, 9e3, 1.2e6, 1)
        );
    }

    /// A channel whose valid bit is clear holds the last good value and sets only its HELD bit;
    /// a present but implausible one holds it too and sets INPUT_REJECTED.
    #[test]
    fn missing_channels_are_held_and_implausible_ones_rejected() {
        let mut t = paper(|_| {});
        assert_eq!(t.accept_input(&good(0.1)), Health(0));
        let before = t.last_good;

        let mut missing = good(0.2);
        missing.surface_speed_rad_s = 99.0;
        missing.wob_setpoint_n = 1.0;
        missing.surface_torque_nm = 1.0;
        missing.hook_load_n = 1.0;
        missing.tool_on = 0;
        missing.valid = Channels(0);
        let h = t.accept_input(&missing);
        assert_eq!(h.0, HELD_ANY & !Health::HELD_TIME, "{h:?}");
        assert!(!h.has(Health::INPUT_REJECTED));
        let g = t.last_good;
        assert_eq!(g.surface_speed_rad_s, before.surface_speed_rad_s);
        assert_eq!(g.wob_setpoint_n, before.wob_setpoint_n);
        assert_eq!(g.surface_torque_nm, before.surface_torque_nm);
        assert_eq!(g.hook_load_n, before.hook_load_n);
        assert_eq!(g.tool_on, before.tool_on);
        assert_eq!(g.time_s, 0.2, "time has no valid bit: it is always read");

        let lim = t.model.limits;
        // (how to spoil a good input given the limits, the HELD bit that it must set)
        type Case = (fn(&mut SurfaceInput, [f64; 4]), u32);
        let cases: [Case; 9] = [
            (|i, _| i.surface_speed_rad_s = f64::NAN, Health::HELD_SPEED),
            (
                |i, l| i.surface_speed_rad_s = l[0] * 1.001,
                Health::HELD_SPEED,
            ),
            (|i, _| i.surface_speed_rad_s = -0.1, Health::HELD_SPEED),
            (|i, _| i.wob_setpoint_n = -1.0, Health::HELD_WOB),
            (
                |i, l| i.surface_torque_nm = -l[2] * 1.01,
                Health::HELD_TORQUE,
            ),
            (
                |i, _| i.surface_torque_nm = f64::INFINITY,
                Health::HELD_TORQUE,
            ),
            (|i, l| i.hook_load_n = l[3] + 1.0, Health::HELD_HOOK_LOAD),
            (|i, _| i.tool_on = 2, Health::HELD_TOOL),
            (|i, _| i.time_s = f64::NAN, Health::HELD_TIME),
        ];
        for (k, (spoil, held)) in cases.into_iter().enumerate() {
            let before = t.last_good;
            let mut i = good(0.3 + k as f64 * 1e-3);
            spoil(&mut i, lim);
            let h = t.accept_input(&i);
            assert_eq!(h.0, held | Health::INPUT_REJECTED, "case {k}: {h:?}");
            let g = t.last_good;
            match held {
                Health::HELD_SPEED => assert_eq!(g.surface_speed_rad_s, before.surface_speed_rad_s),
                Health::HELD_WOB => assert_eq!(g.wob_setpoint_n, before.wob_setpoint_n),
                Health::HELD_TORQUE => assert_eq!(g.surface_torque_nm, before.surface_torque_nm),
                Health::HELD_HOOK_LOAD => assert_eq!(g.hook_load_n, before.hook_load_n),
                Health::HELD_TOOL => assert_eq!(g.tool_on, before.tool_on),
                _ => assert_eq!(g.time_s, before.time_s),
            }
        }
        // The limits themselves are plausible.
        let mut edge = good(1.0);
        edge.surface_speed_rad_s = lim[0];
        edge.surface_torque_nm = -lim[2];
        edge.hook_load_n = lim[3];
        assert_eq!(t.accept_input(&edge), Health(0));
    }

    /// The rig-state channels (wire v2): taken when valid and plausible, held when missing,
    /// held and flagged INPUT_REJECTED when implausible (NaN, negative depth, out of range);
    /// absent until their first good value (NaN, bit clear in the held input).
    #[test]
    fn rig_state_channels_are_held_and_checked() {
        let mut t = paper(|_| {});
        assert_eq!(t.accept_input(&good(0.1)), Health(0));
        assert!(t.last_good.bit_depth_m.is_nan());
        assert!(!t.last_good.valid.has(Channels::DEPTH));
        let mut i = good(0.2);
        i.bit_depth_m = 2500.0;
        i.hole_depth_m = 2501.5;
        i.block_position_m = 12.25;
        i.flow_in_m3_s = 0.04;
        i.speed_setpoint_rad_s = 12.0;
        i.standpipe_pressure_pa = 2.0e7;
        i.valid = Channels(Channels::EVERY);
        assert_eq!(t.accept_input(&i), Health(0));
        let g = t.last_good;
        assert_eq!(
            (
                g.bit_depth_m,
                g.hole_depth_m,
                g.block_position_m,
                g.flow_in_m3_s,
                g.speed_setpoint_rad_s,
                g.standpipe_pressure_pa
            ),
            (2500.0, 2501.5, 12.25, 0.04, 12.0, 2.0e7)
        );
        assert!(g.valid.has(Channels::EVERY));
        // Missing: held, HELD_RIG (they had values).
        let mut m = good(0.3);
        m.bit_depth_m = 1.0;
        assert_eq!(t.accept_input(&m), Health(Health::HELD_RIG));
        assert_eq!(t.last_good.bit_depth_m, 2500.0);
        // Implausible: held, INPUT_REJECTED (and HELD_RIG for the four rig channels with a
        // HELD bit; NEGATIVE_FLOW for a negative flow beyond the zero noise).
        type Spoil = fn(&mut SurfaceInput);
        let r = Health::INPUT_REJECTED;
        let rig = r | Health::HELD_RIG;
        let cases: [(Spoil, u32); 8] = [
            (|i| i.bit_depth_m = -1.0, rig),
            (|i| i.hole_depth_m = f64::NAN, rig),
            (|i| i.hole_depth_m = MAX_DEPTH_M * 1.01, rig),
            (|i| i.block_position_m = BLOCK_POSITION_RANGE_M.1 + 1.0, rig),
            (|i| i.flow_in_m3_s = -0.01, rig | Health::NEGATIVE_FLOW),
            (|i| i.flow_in_m3_s = MAX_FLOW_M3_S * 2.0, rig),
            (|i| i.speed_setpoint_rad_s = f64::INFINITY, r),
            (|i| i.standpipe_pressure_pa = -1.0, r),
        ];
        for (k, (spoil, want)) in cases.into_iter().enumerate() {
            let mut i = i;
            i.time_s = 0.4 + k as f64 * 1e-3;
            spoil(&mut i);
            assert_eq!(t.accept_input(&i), Health(want), "case {k}");
            assert_eq!(
                (t.last_good.bit_depth_m, t.last_good.hole_depth_m),
                (2500.0, 2501.5),
                "case {k}"
            );
            assert_eq!(t.last_good.flow_in_m3_s, 0.04, "case {k}");
            assert_eq!(t.last_good.standpipe_pressure_pa, 2.0e7, "case {k}");
        }
    }

    /// The contradictions (issue 14): each flagged with its own bit and the offending channel
    /// held; a flow just below zero (meter noise) is taken; a persistent depth jump becomes the
    /// new depth after `rig.depth_jump_reanchor_s`.
    #[test]
    fn contradicting_channels_are_held_with_their_bit() {
        let mut t = paper(|c| c.rig.block_weight_kn = 350.0);
        let mut i = good(0.1);
        i.hook_load_n = 1.6e6;
        i.bit_depth_m = 2500.0;
        i.hole_depth_m = 2500.5;
        i.flow_in_m3_s = 0.05;
        i.valid =
            Channels(Channels::MEASURED | Channels::DEPTH | Channels::HOLE_DEPTH | Channels::FLOW);
        assert_eq!(t.accept_input(&i), Health(0));
        let step = |t: &mut Twin<32>, i: &mut SurfaceInput| {
            i.time_s += 1e-3;
            t.accept_input(i).0
        };
        // Bit 1.2 m below the hole: held.
        let mut b = i;
        b.bit_depth_m = 2501.7;
        assert_eq!(
            step(&mut t, &mut b),
            Health::BIT_BELOW_HOLE | Health::HELD_RIG
        );
        assert_eq!(t.last_good.bit_depth_m, 2500.0);
        // 0.9 m below: within the tolerance, taken.
        b.bit_depth_m = 2501.4;
        assert_eq!(step(&mut t, &mut b), 0);
        assert_eq!(t.last_good.bit_depth_m, 2501.4);
        // Hook load below the block weight while rotating: held, and the estimator's channel
        // marked held; not rotating, it is taken (a slips reading).
        let mut k = b;
        k.hook_load_n = 200e3;
        assert_eq!(
            step(&mut t, &mut k),
            Health::HOOK_BELOW_BLOCK | Health::HELD_HOOK_LOAD
        );
        assert_eq!(t.last_good.hook_load_n, 1.6e6);
        k.surface_speed_rad_s = 0.0;
        assert_eq!(step(&mut t, &mut k), 0);
        assert_eq!(t.last_good.hook_load_n, 200e3);
        // Negative flow: within the meter's zero noise taken, beyond it held.
        let mut f = k;
        f.flow_in_m3_s = -0.5 * FLOW_ZERO_TOLERANCE_M3_S;
        assert_eq!(step(&mut t, &mut f), 0);
        f.flow_in_m3_s = -2.0 * FLOW_ZERO_TOLERANCE_M3_S;
        assert_eq!(
            step(&mut t, &mut f),
            Health::NEGATIVE_FLOW | Health::INPUT_REJECTED | Health::HELD_RIG
        );
        assert_eq!(t.last_good.flow_in_m3_s, -0.5 * FLOW_ZERO_TOLERANCE_M3_S);
        // A jump by more than a stand: held for depth_jump_reanchor_s, then taken.
        let mut j = f;
        j.flow_in_m3_s = 0.05;
        j.hole_depth_m = 3000.0;
        j.bit_depth_m = 2501.4 - 31.0;
        let steps = t.rig.depth_reanchor_steps;
        assert_eq!(steps, 1000, "1 s at 1 ms");
        for n in 0..steps {
            assert_eq!(
                step(&mut t, &mut j),
                Health::DEPTH_JUMP | Health::HELD_RIG,
                "step {n}"
            );
            assert_eq!(t.last_good.bit_depth_m, 2501.4);
        }
        assert_eq!(step(&mut t, &mut j), 0);
        assert_eq!(t.last_good.bit_depth_m, 2470.4);
        // A one-step spike is held and the next good sample taken.
        j.bit_depth_m = 2600.0;
        assert_eq!(step(&mut t, &mut j), Health::DEPTH_JUMP | Health::HELD_RIG);
        j.bit_depth_m = 2470.5;
        assert_eq!(step(&mut t, &mut j), 0);
        assert_eq!(t.last_good.bit_depth_m, 2470.5);
    }

    /// A time stamp behind the held one is held and flagged for TIME_REANCHOR_STEPS − 1 steps;
    /// on the TIME_REANCHOR_STEPS-th consecutive one (non-decreasing among themselves) it becomes
    /// the time base. A time that falls back within the run restarts the count, and a
    /// non-finite one resets it.
    #[test]
    fn time_reanchors_after_persistent_backward_steps() {
        let mut t = paper(|_| {});
        assert_eq!(t.accept_input(&good(1e300)), Health(0));
        let flagged = Health::HELD_TIME | Health::INPUT_REJECTED;
        let behind = |k: u32| good(1.0 + k as f64 * 1e-3);
        for k in 1..TIME_REANCHOR_STEPS {
            assert_eq!(t.accept_input(&behind(k)).0, flagged, "step {k}");
            assert_eq!(t.last_good.time_s, 1e300);
        }
        assert_eq!(t.accept_input(&behind(TIME_REANCHOR_STEPS)), Health(0));
        assert_eq!(t.last_good.time_s, 1.0 + TIME_REANCHOR_STEPS as f64 * 1e-3);
        assert_eq!(t.time_behind, 0);

        // Glitch again; a time falling back inside the run restarts the count at 1.
        assert_eq!(t.accept_input(&good(1e300)), Health(0));
        for k in 1..TIME_REANCHOR_STEPS / 2 {
            assert_eq!(t.accept_input(&behind(k)).0, flagged);
        }
        assert_eq!(t.accept_input(&behind(0)).0, flagged);
        assert_eq!(t.time_behind, 1);
        // ... and a non-finite time resets it to 0.
        assert_eq!(t.accept_input(&good(f64::NAN)).0, flagged);
        assert_eq!(t.time_behind, 0);
        for k in 1..TIME_REANCHOR_STEPS {
            assert_eq!(t.accept_input(&behind(k)).0, flagged, "step {k}");
        }
        assert_eq!(t.accept_input(&behind(TIME_REANCHOR_STEPS)), Health(0));
    }

    /// Through `step`: a rejected speed keeps the twin's top turning at the held speed, and the
    /// estimate reports the held value and the bits.
    #[test]
    fn step_holds_a_rejected_speed() {
        let mut t = paper(|c| c.estimator.enabled = false);
        let dt = t.dt();
        let e1 = t.step(&SurfaceInput::new(dt, 11.0, 140e3, true));
        assert_eq!(e1.surface_speed_rad_s, 11.0);
        assert!(!e1.health.has(Health::INPUT_REJECTED));
        let e2 = t.step(&SurfaceInput::new(2.0 * dt, f64::NAN, 140e3, true));
        assert!(e2.health.has(Health::INPUT_REJECTED) && e2.health.has(Health::HELD_SPEED));
        assert_eq!(e2.surface_speed_rad_s, 11.0);
        assert_eq!(t.omega, 11.0);
        assert!(e2.bit_speed_rad_s.is_finite());
    }
}

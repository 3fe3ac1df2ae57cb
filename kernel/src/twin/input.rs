//! Stage 1 of [`Twin::step`]: the surface input, validated field by field against the model's
//! plausibility limits (`[input]` in the configuration, converted once in
//! [`crate::model`]). A missing channel (its valid bit clear) holds the last good value and sets
//! its `HELD_*` bit; a present but non-finite or out-of-range value does the same and also sets
//! `INPUT_REJECTED`. Input time must be finite and non-decreasing, except that a time that stays
//! behind the held one for [`TIME_REANCHOR_STEPS`] consecutive steps becomes the new time base.

use drilltwin_shared::wire::{Channels, Health, SurfaceInput};

use super::Twin;

/// Plausibility bounds of the rig-state channels (wire version 2, issue 14), SI. They are held
/// like the others, and a present but implausible value is rejected (`INPUT_REJECTED`, last good
/// value held); no kernel stage uses them yet (the block-driven top and the operating states
/// will), so they have no `HELD_*` bit of their own yet.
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

impl<const N: usize> Twin<N> {
    /// Validate the input field by field against the model's limits; update the held values.
    pub(super) fn accept_input(&mut self, input: &SurfaceInput) -> Health {
        let mut h = 0u32;
        let valid = input.valid;
        let lim = self.model.limits;
        let mut take = |bit: u32, held: u32, value: f64, lo: f64, hi: f64, slot: &mut f64| {
            if !valid.has(bit) {
                h |= held;
            } else if !value.is_finite() || value < lo || value > hi {
                h |= held | Health::INPUT_REJECTED;
            } else {
                *slot = value;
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
        // The rig-state channels: held like the others, no HELD bit of their own (see
        // MAX_DEPTH_M); a rejected one still sets INPUT_REJECTED.
        let mut rig = |bit: u32, value: f64, lo: f64, hi: f64, slot: &mut f64| {
            if valid.has(bit) {
                if value.is_finite() && value >= lo && value <= hi {
                    *slot = value;
                } else {
                    h |= Health::INPUT_REJECTED;
                }
            }
        };
        rig(
            Channels::DEPTH,
            input.bit_depth_m,
            0.0,
            MAX_DEPTH_M,
            &mut g.bit_depth_m,
        );
        rig(
            Channels::HOLE_DEPTH,
            input.hole_depth_m,
            0.0,
            MAX_DEPTH_M,
            &mut g.hole_depth_m,
        );
        rig(
            Channels::BLOCK_POSITION,
            input.block_position_m,
            BLOCK_POSITION_RANGE_M.0,
            BLOCK_POSITION_RANGE_M.1,
            &mut g.block_position_m,
        );
        rig(
            Channels::FLOW,
            input.flow_in_m3_s,
            0.0,
            MAX_FLOW_M3_S,
            &mut g.flow_in_m3_s,
        );
        rig(
            Channels::SPEED_SETPOINT,
            input.speed_setpoint_rad_s,
            0.0,
            lim[0],
            &mut g.speed_setpoint_rad_s,
        );
        rig(
            Channels::STANDPIPE_PRESSURE,
            input.standpipe_pressure_pa,
            0.0,
            MAX_STANDPIPE_PRESSURE_PA,
            &mut g.standpipe_pressure_pa,
        );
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
        Health(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        // Missing: held, no flag.
        let mut m = good(0.3);
        m.bit_depth_m = 1.0;
        assert_eq!(t.accept_input(&m), Health(0));
        assert_eq!(t.last_good.bit_depth_m, 2500.0);
        // Implausible: held, INPUT_REJECTED (and nothing else).
        type Spoil = fn(&mut SurfaceInput);
        let cases: [Spoil; 8] = [
            |i| i.bit_depth_m = -1.0,
            |i| i.hole_depth_m = f64::NAN,
            |i| i.hole_depth_m = MAX_DEPTH_M * 1.01,
            |i| i.block_position_m = BLOCK_POSITION_RANGE_M.1 + 1.0,
            |i| i.flow_in_m3_s = -0.01,
            |i| i.flow_in_m3_s = MAX_FLOW_M3_S * 2.0,
            |i| i.speed_setpoint_rad_s = f64::INFINITY,
            |i| i.standpipe_pressure_pa = -1.0,
        ];
        for (k, spoil) in cases.into_iter().enumerate() {
            let mut i = i;
            i.time_s = 0.4 + k as f64 * 1e-3;
            spoil(&mut i);
            assert_eq!(
                t.accept_input(&i),
                Health(Health::INPUT_REJECTED),
                "case {k}"
            );
            assert_eq!(
                (t.last_good.bit_depth_m, t.last_good.hole_depth_m),
                (2500.0, 2501.5),
                "case {k}"
            );
            assert_eq!(t.last_good.flow_in_m3_s, 0.04, "case {k}");
            assert_eq!(t.last_good.standpipe_pressure_pa, 2.0e7, "case {k}");
        }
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

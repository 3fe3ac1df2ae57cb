//! The kernel's input-acceptance rule written down a second time, independently of the
//! kernel's own (`Twin::step`'s input stage): which input health bits ([`Health::INPUT_MASK`])
//! an input must raise given the held (last good) input, and the new held input.
//!
//! * a channel without its valid bit is `HELD_*`; a present but non-finite or out-of-range
//!   value is `HELD_*` + `INPUT_REJECTED` (ranges: speed `0 ..= max`, WOB `0 ..= max`, torque
//!   `−max ..= max`, hook load `0 ..= max`, from `[input]`);
//! * the tool state is accepted as 0 or 1 only;
//! * a rig-state channel (bit depth, hole depth, block position, flow, speed set-point,
//!   standpipe pressure) with its valid bit is held if finite and in range (depths
//!   `0 ..= MAX_DEPTH_M`, block `BLOCK_POSITION_RANGE_M`, flow
//!   `−FLOW_ZERO_TOLERANCE_M3_S ..= MAX_FLOW_M3_S`, speed set-point `0 ..= max speed`, pressure
//!   `0 ..= MAX_STANDPIPE_PRESSURE_PA`), else `INPUT_REJECTED`; bit depth, hole depth, block
//!   position and flow set `HELD_RIG` when not taken while they hold a value;
//! * not mirrored: the cross-channel contradictions (bit below the hole, hook load below the
//!   block while rotating, a bit-depth jump: `Health::CONTRADICTION_MASK`, outside
//!   `INPUT_MASK`), which the generators of both users never reach (their rig-state channels
//!   are NaN and the block weight is 0); `kernel/src/twin/input.rs` tests them;
//! * the time is accepted if finite and not behind the held time; a finite time that stays
//!   behind for `TIME_REANCHOR_STEPS` consecutive steps (not going back further) becomes the
//!   new time base.
//!
//! The one oracle of the property test (`tests/robustness/kernel_input_props.rs`) and the fuzz
//! target (`fuzz/fuzz_targets/kernel_input.rs`). The fuzz crate includes this file by path,
//! which is why it names the crates `drilltwin_kernel` / `drilltwin_shared` and not the root
//! package's `drilltwin::…`.

use drilltwin_kernel::twin::{
    BLOCK_POSITION_RANGE_M, FLOW_ZERO_TOLERANCE_M3_S, MAX_DEPTH_M, MAX_FLOW_M3_S,
    MAX_STANDPIPE_PRESSURE_PA, TIME_REANCHOR_STEPS,
};
use drilltwin_shared::wire::{Channels, Health, SurfaceInput};

/// Plausible-input limits in SI: speed, WOB, torque, hook load (as in the kernel's model).
pub type Limits = [f64; 4];

/// The acceptance rule with its state: the held input and the time re-anchoring run.
#[derive(Debug, Clone)]
pub struct InputOracle {
    /// The held (last accepted) value of every channel, the tool state and the time.
    pub held: SurfaceInput,
    behind: u32,
    behind_last: f64,
    lim: Limits,
}

impl InputOracle {
    /// Start from the held input `held` with the limits `lim`.
    pub fn new(held: SurfaceInput, lim: Limits) -> Self {
        Self {
            held,
            behind: 0,
            behind_last: 0.0,
            lim,
        }
    }

    /// The input health bits `input` must raise; updates the held input.
    pub fn accept(&mut self, input: &SurfaceInput) -> u32 {
        let mut h = 0;
        let lim = self.lim;
        let held = &mut self.held;
        let mut chan = |bit: u32, flag: u32, v: f64, lo: f64, hi: f64, slot: &mut f64| {
            if !input.valid.has(bit) {
                h |= flag;
            } else if v.is_finite() && lo <= v && v <= hi {
                *slot = v;
            } else {
                h |= flag | Health::INPUT_REJECTED;
            }
        };
        chan(
            Channels::SPEED,
            Health::HELD_SPEED,
            input.surface_speed_rad_s,
            0.0,
            lim[0],
            &mut held.surface_speed_rad_s,
        );
        chan(
            Channels::WOB,
            Health::HELD_WOB,
            input.wob_setpoint_n,
            0.0,
            lim[1],
            &mut held.wob_setpoint_n,
        );
        chan(
            Channels::TORQUE,
            Health::HELD_TORQUE,
            input.surface_torque_nm,
            -lim[2],
            lim[2],
            &mut held.surface_torque_nm,
        );
        chan(
            Channels::HOOK_LOAD,
            Health::HELD_HOOK_LOAD,
            input.hook_load_n,
            0.0,
            lim[3],
            &mut held.hook_load_n,
        );
        for (bit, v, lo, hi, slot, has_held_bit) in [
            (
                Channels::DEPTH,
                input.bit_depth_m,
                0.0,
                MAX_DEPTH_M,
                &mut held.bit_depth_m,
                true,
            ),
            (
                Channels::HOLE_DEPTH,
                input.hole_depth_m,
                0.0,
                MAX_DEPTH_M,
                &mut held.hole_depth_m,
                true,
            ),
            (
                Channels::BLOCK_POSITION,
                input.block_position_m,
                BLOCK_POSITION_RANGE_M.0,
                BLOCK_POSITION_RANGE_M.1,
                &mut held.block_position_m,
                true,
            ),
            (
                Channels::FLOW,
                input.flow_in_m3_s,
                -FLOW_ZERO_TOLERANCE_M3_S,
                MAX_FLOW_M3_S,
                &mut held.flow_in_m3_s,
                true,
            ),
            (
                Channels::SPEED_SETPOINT,
                input.speed_setpoint_rad_s,
                0.0,
                lim[0],
                &mut held.speed_setpoint_rad_s,
                false,
            ),
            (
                Channels::STANDPIPE_PRESSURE,
                input.standpipe_pressure_pa,
                0.0,
                MAX_STANDPIPE_PRESSURE_PA,
                &mut held.standpipe_pressure_pa,
                false,
            ),
        ] {
            let taken = input.valid.has(bit) && v.is_finite() && lo <= v && v <= hi;
            if input.valid.has(bit) && !taken {
                h |= Health::INPUT_REJECTED;
            }
            if taken {
                *slot = v;
            } else if has_held_bit && slot.is_finite() {
                h |= Health::HELD_RIG;
            }
        }
        if !input.valid.has(Channels::TOOL) {
            h |= Health::HELD_TOOL;
        } else if input.tool_on <= 1 {
            held.tool_on = input.tool_on;
        } else {
            h |= Health::HELD_TOOL | Health::INPUT_REJECTED;
        }
        let t = input.time_s;
        if t.is_finite() && t >= held.time_s {
            held.time_s = t;
            self.behind = 0;
        } else if t.is_finite() {
            self.behind = if self.behind == 0 || t >= self.behind_last {
                self.behind + 1
            } else {
                1
            };
            self.behind_last = t;
            if self.behind >= TIME_REANCHOR_STEPS {
                held.time_s = t;
                self.behind = 0;
            } else {
                h |= Health::HELD_TIME | Health::INPUT_REJECTED;
            }
        } else {
            self.behind = 0;
            h |= Health::HELD_TIME | Health::INPUT_REJECTED;
        }
        h
    }
}

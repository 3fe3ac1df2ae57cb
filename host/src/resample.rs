//! Rig time → fixed steps: the stage between the link's kernel end and the twin
//! ([`Resampler`]), used alike by `drilltwin kernel` (per session), replay in-process,
//! `simulate --estimate` and `evaluate`.
//!
//! The twin's clock runs on the grid `t_k = t_0 + k·dt`, anchored at the first sample's source
//! time stamp. When a sample with time `T_n` arrives, the runner takes every step whose end time
//! lies in `(T_{n-1}, T_n]`, so the twin always catches up to the newest sample and never runs
//! ahead of the data (no wall-clock pacing; 1 Hz and 100 Hz feeds use the same `dt`). The input
//! of a step ending at `t` is, per [`Interpolation`]:
//! * `Hold`: sample `n-1` (zero-order hold), except that a step ending exactly at `T_n` uses
//!   sample `n`;
//! * `Linear`: the straight line between samples `n-1` and `n` for every numeric channel valid in
//!   both; validity bits and the tool flag are held as above.
//!
//! Samples with a non-finite or backwards time stamp are rejected (counted). A forward jump of
//! more than `max_gap` re-anchors the grid at the new sample instead of stepping through the gap.
//!
//!
//! The default gap is [`DEFAULT_MAX_GAP_S`] (60 s) everywhere.

use drilltwin_shared::wire::{Channels, Interpolation, SurfaceInput, SurfaceSample};

/// The default gap that re-anchors the grid, s: a forward jump in rig time longer than this
/// starts a new grid at the new sample instead of stepping through the gap (`drilltwin
/// kernel`, replay, `simulate --estimate` and `evaluate` alike).
pub const DEFAULT_MAX_GAP_S: f64 = 60.0;

/// Counters of a [`Resampler`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ResampleStats {
    /// Samples accepted.
    pub accepted: u64,
    /// Samples rejected (non-finite or backwards time).
    pub rejected: u64,
    /// Of `rejected`: non-finite time stamp.
    pub rejected_nonfinite_time: u64,
    /// Of `rejected`: time stamp behind the previous accepted sample's.
    pub rejected_backwards_time: u64,
    /// Grid re-anchors after a gap longer than `max_gap`.
    pub resyncs: u64,
    /// Inputs produced (= steps).
    pub steps: u64,
}

/// Turns irregular surface samples into one [`SurfaceInput`] per fixed step on rig time (see the
/// module docs). Pure and deterministic: the tests use it to compute the reference run.
#[derive(Debug, Clone)]
pub struct Resampler {
    dt_s: f64,
    interp: Interpolation,
    max_gap_s: f64,
    prev: Option<SurfaceSample>,
    anchor_s: f64,
    k: u64,
    stats: ResampleStats,
}

/// The channels a sample passes on to the kernel: every channel of the wire.
const CH_MASK: u32 = Channels::EVERY;

impl Resampler {
    /// A resampler for step `dt_s`; gaps longer than `max_gap_s` re-anchor the grid.
    pub fn new(dt_s: f64, interp: Interpolation, max_gap_s: f64) -> Self {
        Self {
            dt_s,
            interp,
            max_gap_s,
            prev: None,
            anchor_s: 0.0,
            k: 0,
            stats: ResampleStats::default(),
        }
    }

    /// Twin time (end of the last step), s; `None` before the first sample.
    pub fn time_s(&self) -> Option<f64> {
        self.prev.map(|_| self.anchor_s + self.k as f64 * self.dt_s)
    }

    /// Counters so far.
    pub fn stats(&self) -> ResampleStats {
        self.stats
    }

    /// Feed one sample; appends the inputs of every step it completes to `out` (not cleared).
    /// Returns false if the sample was rejected.
    pub fn push(&mut self, s: &SurfaceSample, out: &mut Vec<SurfaceInput>) -> bool {
        let t = s.source_time_s;
        if !t.is_finite() {
            self.stats.rejected += 1;
            self.stats.rejected_nonfinite_time += 1;
            return false;
        }
        let Some(prev) = self.prev else {
            self.anchor_s = t;
            self.k = 0;
            self.prev = Some(*s);
            self.stats.accepted += 1;
            return true;
        };
        if t < prev.source_time_s {
            self.stats.rejected += 1;
            self.stats.rejected_backwards_time += 1;
            return false;
        }
        self.stats.accepted += 1;
        let now = self.anchor_s + self.k as f64 * self.dt_s;
        if t - now > self.max_gap_s {
            self.anchor_s = t;
            self.k = 0;
            self.prev = Some(*s);
            self.stats.resyncs += 1;
            return true;
        }
        let eps = self.dt_s * 1e-6;
        let span = t - prev.source_time_s;
        loop {
            let te = self.anchor_s + (self.k + 1) as f64 * self.dt_s;
            if te > t + eps {
                break;
            }
            self.k += 1;
            let at_new = te >= t - eps;
            let held = if at_new { s } else { &prev };
            let mut u = to_input(te, held);
            if self.interp == Interpolation::Linear && !at_new && span > 0.0 {
                let w = ((te - prev.source_time_s) / span).clamp(0.0, 1.0);
                let both = prev.valid.0 & s.valid.0;
                let mut next = to_input(te, s);
                for (bit, value) in LERPED {
                    if both & bit != 0 {
                        let b = *value(&mut next);
                        let a = value(&mut u);
                        *a += w * (b - *a);
                    }
                }
            }
            out.push(u);
            self.stats.steps += 1;
        }
        self.prev = Some(*s);
        true
    }
}

/// Where one channel's value sits in an input.
type Field = fn(&mut SurfaceInput) -> &mut f64;

/// The channels linear interpolation blends, each with its valid bit and its value in an input
/// (the tool state is discrete and always held).
const LERPED: [(u32, Field); 10] = [
    (Channels::SPEED, |u| &mut u.surface_speed_rad_s),
    (Channels::WOB, |u| &mut u.wob_setpoint_n),
    (Channels::TORQUE, |u| &mut u.surface_torque_nm),
    (Channels::HOOK_LOAD, |u| &mut u.hook_load_n),
    (Channels::DEPTH, |u| &mut u.bit_depth_m),
    (Channels::HOLE_DEPTH, |u| &mut u.hole_depth_m),
    (Channels::BLOCK_POSITION, |u| &mut u.block_position_m),
    (Channels::FLOW, |u| &mut u.flow_in_m3_s),
    (Channels::SPEED_SETPOINT, |u| &mut u.speed_setpoint_rad_s),
    (Channels::STANDPIPE_PRESSURE, |u| {
        &mut u.standpipe_pressure_pa
    }),
];

fn to_input(time_s: f64, s: &SurfaceSample) -> SurfaceInput {
    SurfaceInput {
        time_s,
        surface_speed_rad_s: s.surface_speed_rad_s,
        wob_setpoint_n: s.wob_n,
        surface_torque_nm: s.surface_torque_nm,
        hook_load_n: s.hook_load_n,
        bit_depth_m: s.bit_depth_m,
        hole_depth_m: s.hole_depth_m,
        block_position_m: s.block_position_m,
        flow_in_m3_s: s.flow_in_m3_s,
        speed_setpoint_rad_s: s.speed_setpoint_rad_s,
        standpipe_pressure_pa: s.standpipe_pressure_pa,
        valid: Channels(s.valid.0 & CH_MASK),
        tool_on: s.tool_on,
        _pad: [0; 3],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seq: u64, t: f64, speed: f64) -> SurfaceSample {
        SurfaceSample {
            seq,
            source_time_s: t,
            surface_speed_rad_s: speed,
            wob_n: 2.0 * speed,
            valid: Channels::all(),
            tool_on: seq as u8 & 1,
            ..SurfaceSample::default()
        }
    }

    #[test]
    fn linear_interpolates_on_the_grid() {
        let mut r = Resampler::new(0.25, Interpolation::Linear, 60.0);
        let mut out = Vec::new();
        assert!(r.push(&sample(0, 10.0, 0.0), &mut out));
        assert!(out.is_empty());
        assert_eq!(r.time_s(), Some(10.0));
        assert!(r.push(&sample(1, 11.0, 4.0), &mut out));
        let t: Vec<f64> = out.iter().map(|u| u.time_s).collect();
        assert_eq!(t, [10.25, 10.5, 10.75, 11.0]);
        let v: Vec<f64> = out.iter().map(|u| u.surface_speed_rad_s).collect();
        assert_eq!(v, [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(out[1].wob_setpoint_n, 4.0);
        // Flags are held: the previous sample until the step that ends at the new one.
        assert_eq!(
            out.iter().map(|u| u.tool_on).collect::<Vec<_>>(),
            [0, 0, 0, 1]
        );
        assert_eq!(r.stats().steps, 4);
    }

    #[test]
    fn hold_keeps_previous_until_the_new_time() {
        let mut r = Resampler::new(0.25, Interpolation::Hold, 60.0);
        let mut out = Vec::new();
        r.push(&sample(0, 0.0, 1.0), &mut out);
        r.push(&sample(1, 0.6, 5.0), &mut out);
        // Steps end at 0.25, 0.5; the grid does not reach 0.6 yet.
        assert_eq!(
            out.iter()
                .map(|u| u.surface_speed_rad_s)
                .collect::<Vec<_>>(),
            [1.0, 1.0]
        );
        out.clear();
        r.push(&sample(2, 1.0, 9.0), &mut out);
        // 0.75 lies after 0.6: sample 1 held; 1.0 is the new sample's time.
        assert_eq!(
            out.iter()
                .map(|u| u.surface_speed_rad_s)
                .collect::<Vec<_>>(),
            [5.0, 9.0]
        );
    }

    /// The rig-state channels (wire v2) reach the kernel input: interpolated like the others
    /// when both neighbours carry them, held otherwise, with their valid bits; a channel missing
    /// in the new sample is held from the previous one until the step that ends at the new one.
    #[test]
    fn rig_state_channels_reach_the_input() {
        let rig = |seq: u64, t: f64, x: f64, valid: u32| SurfaceSample {
            bit_depth_m: 3000.0 + x,
            hole_depth_m: 3001.0 + x,
            block_position_m: 20.0 - x,
            flow_in_m3_s: 0.04 + 0.001 * x,
            speed_setpoint_rad_s: 12.0 + x,
            standpipe_pressure_pa: 2.0e7 + 1e5 * x,
            valid: Channels(valid),
            ..sample(seq, t, 1.0)
        };
        let every = Channels::EVERY;
        let mut r = Resampler::new(0.25, Interpolation::Linear, 60.0);
        let mut out = Vec::new();
        r.push(&rig(0, 0.0, 0.0, every), &mut out);
        r.push(&rig(1, 1.0, 4.0, every), &mut out);
        assert_eq!(out.len(), 4);
        let u = out[1];
        assert_eq!(u.valid, Channels(every));
        assert_eq!(
            (u.bit_depth_m, u.hole_depth_m, u.block_position_m),
            (3002.0, 3003.0, 18.0)
        );
        assert_eq!(u.speed_setpoint_rad_s, 14.0);
        assert!((u.flow_in_m3_s - 0.042).abs() < 1e-15);
        assert_eq!(u.standpipe_pressure_pa, 2.0e7 + 2e5);
        // The new sample lacks the rig-state channels: held from the previous one, then gone.
        out.clear();
        r.push(
            &rig(
                2,
                2.0,
                8.0,
                Channels::ALL & !Channels::DEPTH & !Channels::FLOW,
            ),
            &mut out,
        );
        assert_eq!(out.len(), 4);
        assert_eq!(out[0].valid, Channels(every));
        assert_eq!(out[0].block_position_m, 16.0, "held, not interpolated");
        let last = out[3];
        assert_eq!(
            last.valid.0 & (Channels::RIG | Channels::DEPTH | Channels::FLOW),
            0
        );
    }

    #[test]
    fn faster_than_dt_and_bad_times() {
        let mut r = Resampler::new(1e-2, Interpolation::Linear, 60.0);
        let mut out = Vec::new();
        // 1 kHz samples with a 10 ms step: one step every 10 samples.
        for i in 0..=100u64 {
            r.push(&sample(i, i as f64 * 1e-3, 1.0), &mut out);
        }
        assert_eq!(out.len(), 10);
        assert!(!r.push(&sample(101, f64::NAN, 1.0), &mut out));
        assert!(!r.push(&sample(102, 0.05, 1.0), &mut out));
        assert_eq!(r.stats().rejected, 2);
        // A jump longer than max_gap re-anchors instead of stepping through it.
        assert!(r.push(&sample(103, 1000.0, 1.0), &mut out));
        assert_eq!(out.len(), 10);
        assert_eq!(r.stats().resyncs, 1);
        assert_eq!(r.time_s(), Some(1000.0));
        r.push(&sample(104, 1000.02, 1.0), &mut out);
        assert_eq!(out.len(), 12);
    }
}

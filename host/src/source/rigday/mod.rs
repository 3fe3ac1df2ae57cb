//! The rig's day as data (issue 14 item 4): `drilltwin synth --scenario rig-day` — stands drilled
//! with connections between them, a WOB step and an RPM step while drilling, a pump-off, a short
//! trip out and in, at 100 Hz with every channel a rig hands over, sensor noise, and the truth
//! alongside.
//!
//! # The program ([`scenario`])
//!
//! A day is a fixed sequence of operations built from [`RigDayScenario`] (defaults, or a
//! `[rig_day]` TOML file): per stand *pumps on → rotate → rotate off bottom (the driller zeros
//! the WOB on the hook load) → tag bottom → drill the stand down* and, between stands, the
//! connection *pick up → stop rotating → pumps off → slips (block up a stand, a stand added) →
//! pick up out of the slips*. Stand 1 has the WOB step half-way down, stand 2 a pump-off while
//! rotating off bottom and the RPM step half-way down. After the last stand: the short trip
//! (`trip_stands` pulled, laid down in the slips but the last, and run back in), circulate, tag
//! bottom, pick up, a connection — so that a repeated day (`--duration` longer than one day)
//! continues seamlessly, a stand deeper per stand drilled, the string longer by as much.
//!
//! # Which segments are simulated, which are scripted
//!
//! * **Truth-simulated** (the `drilltwin-truth` crate: distributed axial–torsional wave
//!   equations, another model family than the twin): every sample with the string on the hook
//!   — rotating and not, off bottom, tagging, drilling, the pick-ups, tripping a stand in or
//!   out. The truth's block is driven at the script's velocity (trapezoidal moves at
//!   0.1 m/s²); its top drive is a soft-torque PI drive ([`SOFT_TORQUE_HZ`]) following the
//!   script's speed set-point; the bit obeys the Richard–Germay–Detournay depth-of-cut law
//!   (`Rgd::pdc_default`), so the hole deepens only while the bit cuts and the WOB, the bit
//!   torque and the contact (tag) come from the truth. While drilling, the block speed is the
//!   law's steady rate of penetration at the scenario's WOB and the current set-point
//!   (`ROP = n·d_n·Ω/2π`, `d_n = (W − aσℓ)/(n·a·ζ·ε)`): the truth has no autodriller, so *the
//!   WOB step is a step of the block speed* to the ROP that holds the new WOB in steady state;
//!   the WOB at the bit then follows through the string's compliance (about a minute).
//! * **Kinematic script**: the time in slips. The string stands still (bit rpm, torque and WOB
//!   0, stuck), the hook carries the block (its string weight ramps off and back on over 3 s),
//!   the block moves a stand empty, the tally changes by a stand. At the pick-up a new truth
//!   simulator is built for the new string length, hanging in static equilibrium with the bit
//!   as far off bottom as it was when the slips were set; the true bit depth is carried across
//!   (in the slips the string is at its static stretch: the truth's residual axial ringing after
//!   the pick-up, centimetres, is dropped there).
//! * Not modelled: the impact tool (the truth runs without its loads; `tool_on` is 0), the
//!   time between stands a real crew loses, hole friction beyond the configuration's vertical
//!   well.
//!
//! # Channels (what the rig reads; SI in the stream, display units in the CSV)
//!
//! | channel | value | noise (σ) |
//! |---|---|---|
//! | surface rpm | the truth's quill speed (0 in slips) | [`NOISE_RPM`] rpm (not in slips) |
//! | speed set-point | the script's set-point | none (a set-point) |
//! | surface torque | the truth's top-drive motor torque (0 in slips) | [`NOISE_TORQUE_REL`] relative + [`NOISE_TORQUE_KNM`] kN·m |
//! | hook load | truth hook load + block weight (block only in slips) | [`NOISE_HOOK_KN`] kN |
//! | WOB | off-bottom reference − measured hook load; the reference is the mean measured hook load of the last 10 s of rotating off bottom before each tag (at the start: the hanging weight) | inherits the hook load's |
//! | block position | block height above the rig floor | [`NOISE_BLOCK_M`] m |
//! | bit depth | pipe tally − measured block height (held in slips, as a rig's depth tracker does) | inherits the block's |
//! | hole depth | the running maximum of the noise-free block-derived bit depth | none |
//! | flow in | the script's pump rate | [`NOISE_FLOW_REL`] relative |
//! | standpipe pressure | `standpipe_kpa · (Q/Q_rated)²` | [`NOISE_SPP_REL`] relative |
//!
//! The rig's bit and hole depths are block-derived and so do not see the string's stretch: on
//! bottom they read deeper than the true bit by the compression at the WOB (≈ 6.8 µm/N on the
//! paper's string, about 1.2 m at 180 kN), exactly as a rig's do. The truth columns carry the
//! true bit and hole depths (`true_bit_depth_m`, `true_hole_depth_m`).
//!
//! # Truth columns ([`RIG_TRUTH_COLUMNS`])
//!
//! `true_operating_state_code` and `true_pumps_code` (the one code table,
//! `drilltwin_shared::wire::{OperatingState, Pumps}`, that the kernel's classifier writes too),
//! true bit rpm, bit torque (kN·m), WOB at the bit (kN), stuck (0/1), true bit and hole depth
//! (m), the string length (the tally, m), `truth_simulated` (1: the truth simulator, 0: the
//! kinematic script), the noise-free block height (m). The state is a physical definition on the
//! truth's quantities with a minimum dwell ([`truth_label`]: on bottom = the true bit within
//! 0.3 m of the true hole bottom, rotating = the true quill speed ≥ 5 rpm, tripping = the block
//! at ≥ 0.25 m/s, in slips = the slips carry the string), not the script's intent.
//!
//! Deterministic: the noise is the seeded SplitMix64 + Box–Muller generator ([`crate::rng`]),
//! the truth is deterministic.

pub mod scenario;
pub mod stream;
pub mod truth_label;

pub use scenario::{Op, RigDayScenario, ScenarioError};
pub use stream::{
    NOISE_BLOCK_M, NOISE_FLOW_REL, NOISE_HOOK_KN, NOISE_RPM, NOISE_SPP_REL, NOISE_TORQUE_KNM,
    NOISE_TORQUE_REL, RIG_TRUTH_COLUMNS, RigDayStream, RigTruth, SOFT_TORQUE_HZ, TRUTH_DT_S,
};

use std::io::Write;

use drilltwin_shared::Config;
use drilltwin_shared::units::{n_to_kn, nm_to_knm, rad_s_to_rpm};

use crate::ingest::csv::CsvSurfaceWriter;

impl RigTruth {
    /// The truth columns in display units ([`RIG_TRUTH_COLUMNS`]).
    pub fn columns(&self) -> [f64; 11] {
        [
            f64::from(self.state.code()),
            f64::from(self.pumps.code()),
            rad_s_to_rpm(self.bit_speed_rad_s),
            nm_to_knm(self.bit_torque_nm),
            n_to_kn(self.wob_at_bit_n),
            f64::from(self.stuck),
            self.bit_depth_m,
            self.hole_depth_m,
            self.string_length_m,
            f64::from(u8::from(self.simulated)),
            self.block_height_m,
        ]
    }
}

/// Generate a rig day and write it as CSV ([`crate::ingest::csv::RIG_WRITER_COLUMNS`] +
/// [`RIG_TRUTH_COLUMNS`]); returns the number of samples. Run it on a thread with a normal
/// stack: the truth simulator lives on the heap.
pub fn write_csv(
    cfg: &Config,
    sc: &RigDayScenario,
    rate_hz: f64,
    duration_s: Option<f64>,
    seed: u64,
    out: &mut dyn Write,
) -> anyhow::Result<u64> {
    let stream = RigDayStream::new(cfg, sc, rate_hz, duration_s, seed)?;
    let mut w = CsvSurfaceWriter::rig(out, &RIG_TRUTH_COLUMNS)?;
    let mut n = 0u64;
    for item in stream {
        let (s, tr) = item?;
        w.write_with_extra(&s, &tr.columns())?;
        n += 1;
    }
    w.flush()?;
    Ok(n)
}

#[cfg(test)]
mod tests;

//! `[rig]`: the rig's operating-state thresholds and the cross-channel checks (issue 14 items 2
//! and its bad-input must-show; kernel `operation`, docs/operating-states.md). Every default
//! says which rig practice it comes from. None of them moves the twin's physics when the bit
//! depth, hole depth and flow channels are absent (the paper case stays bit-identical).

use serde::{Deserialize, Serialize};

use super::{ConfigError, Key, validate::check};

/// Operating-state classification and channel-contradiction thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rig {
    /// Weight of the travelling equipment (block, hook, top drive) that the hook-load channel
    /// includes, kN. On a rig the deadline load cell weighs the block too (a 500 t top drive and
    /// block: 300–400 kN); in slips the hook carries only this. 0 (default): the channel is the
    /// string's load alone, the block tared off as many EDR displays do — the convention the
    /// estimator's hook-load innovation assumed before `[rig]` existed; the estimator compares
    /// the measured hook load minus this with the twin's.
    pub block_weight_kn: f64,
    /// In slips when the hook load is within this of the block weight, kN. 45 kN ≈ 10 klbf,
    /// the band rig-state detection on EDR data uses (a joint of drill pipe weighs ≈ 3 kN, a
    /// stand in mud ≈ 8 kN: only the first few stands of a well are lighter than this).
    pub slips_margin_kn: f64,
    /// On bottom when the bit depth is within this of the hole depth, m. 0.3 m (≈ 1 ft): the
    /// usual on-bottom tolerance of rig-state detection; depth trackers drift by centimetres.
    pub on_bottom_tolerance_m: f64,
    /// Correct the bit and hole depths for the string's stretch before comparing them with
    /// `on_bottom_tolerance_m` (kernel `operation`: the gap becomes the bit's, using the
    /// surface WOB and the string's axial compliance from `[string]`). A rig's block-derived
    /// bit depth reads deeper than the bit by W·C on bottom (≈ 1.2 m at 180 kN on the paper's
    /// string) and its hole depth by the same at the WOB it was drilled with; without the
    /// correction the pick-up and the tag are seen metres (seconds) late or early. Set it for
    /// such rig data (`synth --scenario rig-day` is). false (default): the depth channels are
    /// taken as the bit's (a depth tracker that corrects the stretch itself, or data without
    /// stretch — the scripted sequence of kernel/tests/operating_states.rs).
    pub correct_stretch: bool,
    /// Without bit or hole depth: on bottom when the surface WOB channel is at least this, kN.
    /// 10 kN: an off-bottom surface WOB is zero within the hook-load noise (a few kN); drilling
    /// WOB is ≥ 20 kN.
    pub on_bottom_wob_kn: f64,
    /// Rotating when the surface speed is at least this, rpm. 5 rpm: below it a top drive is
    /// parked or creeping (connection make-up turns at 20–60 rpm but only in slips).
    pub rotating_rpm: f64,
    /// Pumps on when the flow in is at least this, L/min. 200 L/min (≈ 50 gpm): far below any
    /// circulating rate (2000–4500 L/min in 8½"–12¼" hole), above a flow meter's zero drift.
    pub pumps_on_l_min: f64,
    /// Moving (tripping) when the bit-depth speed is at least this, m/s. 0.25 m/s (≈ 50 ft/min):
    /// tripping runs at 0.3–1 m/s (a stand a minute is 0.5 m/s); a drilling feed (≤ 100 m/h =
    /// 0.03 m/s) and a slow pick-up off bottom or approach to tag bottom (≈ 0.1 m/s) stay below
    /// it by more than four times the tracked speed's noise at 0.1 m RMS depth noise.
    pub trip_speed_m_s: f64,
    /// Hysteresis of every threshold, as a fraction: a band `x·(1 ± h/2)` centred on each
    /// threshold `x`, entered past one edge and left past the other. 0.3 (on bottom: 0.255 …
    /// 0.345 m; slips: ±6.75 kN): several times the filtered noise of each channel at rig noise
    /// levels (0.1 m depth, 1 kN hook load), so states do not chatter, and centred so that a slow
    /// crossing is seen half a band after the threshold.
    pub hysteresis_ratio: f64,
    /// A new state is taken only after it was seen for this long, s. 0.1 s: a twentieth of the
    /// fastest real transition (setting slips takes ≈ 2 s); with the hysteresis it keeps noise
    /// from chattering, and with the 0.5 s delay of the tracked bit-depth speed every transition
    /// is still recognised within 1 s (worst 0.78 s on the scripted sequence).
    pub min_dwell_s: f64,
    /// Contradiction: a bit depth deeper than the hole depth by more than this is held
    /// (`Health::BIT_BELOW_HOLE`), m. 1 m (issue 14): the hole depth is the deepest bit depth,
    /// so a bit deeper than it is a depth-tracker fault.
    pub bit_below_hole_tolerance_m: f64,
    /// Contradiction: a hook load below the block weight by more than this while rotating is
    /// held (`Health::HOOK_BELOW_BLOCK`), kN. 50 kN: above a deadline sensor's error (1–2 % of
    /// its 2500–4500 kN range) so that calibration error alone does not trip it.
    pub hook_below_block_tolerance_kn: f64,
    /// Contradiction: a bit depth that moves by more than this within one step is held
    /// (`Health::DEPTH_JUMP`), m. 30 m: a stand (three joints of ≈ 9.5 m); no real motion moves
    /// the bit that far in a step.
    pub max_depth_jump_m: f64,
    /// A jumped bit depth that persists this long is taken as the new depth (a re-zeroed
    /// tracker), s. 1 s: 100 samples at 100 Hz, long past any one-sample spike.
    pub depth_jump_reanchor_s: f64,
    /// The height of the string's top above the block-position reading, m: the string length
    /// the rig gives is bit depth + block position + this (issue 14 item 3, the re-mesh at a
    /// connection; kernel `twin/remesh.rs`). Negative when the block-position reference sits
    /// above the quill's pin (the top of the string). 0 (default): the block position is the
    /// string's top above the rig floor, as in the rig-day stream.
    pub stick_up_offset_m: f64,
    /// The twin re-meshes its string at the end of a slips period when the rig's string length
    /// differs from its own by more than this, m. 0.5 m: far above the block and depth noise
    /// (centimetres once low-passed) and below the shortest pipe added to a string (a pup
    /// joint, ≈ 1.5 m; a stand is ≈ 28–30 m).
    pub remesh_threshold_m: f64,
    /// A slips period re-meshes the string only if it lasted at least this long, s. 5 s: a
    /// connection or a trip's slips cycle takes ≥ 20 s (setting the slips alone ≈ 2 s), so a
    /// shorter dip of the hook load to the block weight is not taken for one.
    pub remesh_min_slips_s: f64,
    /// The longest string the twin re-meshes to, as a multiple of the configured string length.
    /// N is fixed, so the pipe elements grow with the string, and the error of the string's
    /// first modes with the square of the element length (linear elements): 1.25 (default)
    /// covers a bit run's 4–20 % growth, with pipe elements at most ≈ 1.3 times the configured
    /// mesh's (≈ 1.6 times its modal error, estimated from the h² scaling, not measured).
    pub max_string_length_ratio: f64,
}

impl Default for Rig {
    fn default() -> Self {
        Self {
            block_weight_kn: 0.0,
            slips_margin_kn: 45.0,
            on_bottom_tolerance_m: 0.3,
            correct_stretch: false,
            on_bottom_wob_kn: 10.0,
            rotating_rpm: 5.0,
            pumps_on_l_min: 200.0,
            trip_speed_m_s: 0.25,
            hysteresis_ratio: 0.3,
            min_dwell_s: 0.1,
            bit_below_hole_tolerance_m: 1.0,
            hook_below_block_tolerance_kn: 50.0,
            max_depth_jump_m: 30.0,
            depth_jump_reanchor_s: 1.0,
            stick_up_offset_m: 0.0,
            remesh_threshold_m: 0.5,
            remesh_min_slips_s: 5.0,
            max_string_length_ratio: 1.25,
        }
    }
}

impl Rig {
    /// Check every field (error names the `rig.*` key and the value).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = Key::top;
        check(k("rig.block_weight_kn"), self.block_weight_kn, 0.0, 5000.0)?;
        check(k("rig.slips_margin_kn"), self.slips_margin_kn, 1.0, 1000.0)?;
        check(
            k("rig.on_bottom_tolerance_m"),
            self.on_bottom_tolerance_m,
            0.01,
            10.0,
        )?;
        check(
            k("rig.on_bottom_wob_kn"),
            self.on_bottom_wob_kn,
            0.1,
            1000.0,
        )?;
        check(k("rig.rotating_rpm"), self.rotating_rpm, 0.1, 100.0)?;
        check(k("rig.pumps_on_l_min"), self.pumps_on_l_min, 1.0, 20000.0)?;
        check(k("rig.trip_speed_m_s"), self.trip_speed_m_s, 0.01, 5.0)?;
        check(k("rig.hysteresis_ratio"), self.hysteresis_ratio, 0.0, 0.9)?;
        check(k("rig.min_dwell_s"), self.min_dwell_s, 0.0, 5.0)?;
        check(
            k("rig.bit_below_hole_tolerance_m"),
            self.bit_below_hole_tolerance_m,
            0.0,
            100.0,
        )?;
        check(
            k("rig.hook_below_block_tolerance_kn"),
            self.hook_below_block_tolerance_kn,
            0.0,
            1000.0,
        )?;
        check(
            k("rig.max_depth_jump_m"),
            self.max_depth_jump_m,
            0.1,
            1000.0,
        )?;
        check(
            k("rig.depth_jump_reanchor_s"),
            self.depth_jump_reanchor_s,
            0.0,
            600.0,
        )?;
        check(
            k("rig.stick_up_offset_m"),
            self.stick_up_offset_m,
            -30.0,
            30.0,
        )?;
        check(
            k("rig.remesh_threshold_m"),
            self.remesh_threshold_m,
            0.01,
            100.0,
        )?;
        check(
            k("rig.remesh_min_slips_s"),
            self.remesh_min_slips_s,
            0.0,
            3600.0,
        )?;
        check(
            k("rig.max_string_length_ratio"),
            self.max_string_length_ratio,
            1.0,
            10.0,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    /// The defaults validate; a bad value is refused with its key and value.
    #[test]
    fn defaults_validate_and_bad_values_name_their_key() {
        assert_eq!(Config::default().validate(), Ok(()));
        let mut c = Config::default();
        c.rig.trip_speed_m_s = -1.0;
        match c.validate() {
            Err(ConfigError::OutOfRange { key, value, .. }) => {
                assert_eq!(key.path, "rig.trip_speed_m_s");
                assert_eq!(value, -1.0);
            }
            other => panic!("{other:?}"),
        }
        let mut c = Config::default();
        c.rig.block_weight_kn = f64::NAN;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::NonFinite { key, .. }) if key.path == "rig.block_weight_kn"
        ));
        let mut c = Config::default();
        c.tool.min_flow_l_min = -5.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::OutOfRange { key, .. }) if key.path == "tool.min_flow_l_min"
        ));
    }
}

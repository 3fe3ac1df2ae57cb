//! The rig's operating state (issue 14 item 2; docs/operating-states.md): each step, from the
//! held surface channels — bit depth against hole depth (on bottom within a tolerance), hook load
//! against the block weight (in slips), surface speed (rotating), the bit depth's speed
//! (tripping in/out) and flow in (pumps) — the state of [`OperatingState`] and the
//! [`Pumps`] flag beside it. Bounded (a fixed number of flops per step), no allocation,
//! deterministic; no MODEL.md equation: this is rig-state detection on the surface channels,
//! not physics.
//!
//! Noise: each channel passes a first-order low-pass ([`LOW_PASS_S`]); the bit depth passes a
//! critically damped second-order tracker of bandwidth ω = [`TRACKER_BANDWIDTH_RAD_S`] that
//! gives its position and speed (type 2: no lag on a constant trip speed; the speed is the
//! true one through two first-order lags of 1/ω, a delay of 2/ω = 0.5 s). With σ the depth
//! noise (RMS) of samples Δt apart, the tracked speed's noise is σ·√(Δt·ω³/4): 0.04 m/s for
//! σ = 0.1 m at 100 Hz, a sixth of the trip threshold (0.25 m/s) and a fifth of the margin
//! between a slow 0.1 m/s pick-up and it. ω = 4 rad/s was chosen on the scripted sequence of
//! kernel/tests/operating_states.rs (ω = 3: worst transition 0.94 s; ω = 5: chatter on the
//! 0.1 m/s tag-bottom approach unless the dwell is 0.15 s).
//! Every threshold has a hysteresis band (`rig.hysteresis_ratio`) and a new state must persist
//! for `rig.min_dwell_s` before it is taken, so noise does not chatter; every transition is
//! still recognised within 1 s (kernel/tests/operating_states.rs).
//!
//! Rules, in priority order (hysteresis on each comparison):
//! 1. hook load ≤ block weight + slips margin → in slips;
//! 2. on bottom (hole depth − bit depth ≤ tolerance; without the depths, surface WOB ≥
//!    `rig.on_bottom_wob_kn`) → drilling if rotating, else sliding;
//!    with `rig.correct_stretch` the gap is the bit's, not the block's (below);
//! 3. |bit-depth speed| ≥ trip speed → tripping in (down) / out (up), rotating or not;
//! 4. known to be off bottom, out of slips and not moving → rotating off bottom, or off bottom
//!    still;
//! 5. otherwise unknown.
//!
//! **The string's stretch** (`rig.correct_stretch`). A rig's bit depth is the pipe tally less the
//! block height: it does not know that the string shortens by W·C when the bit carries W (C the
//! string's static axial compliance, Σ L/(E·A); ≈ 6.8 µm/kN on the paper's string, 1.2 m at
//! 180 kN), so on bottom it reads deeper than the bit by W·C, and the hole depth (the deepest
//! bit depth) deeper than the true hole by W_h·C, W_h the WOB when it last advanced. Picking up,
//! the bit leaves bottom only once the block has risen by W_h·C; tagging, the bit touches when
//! the measured gap is still W_h·C. No fixed tolerance copes (W_h·C changes by 0.14 m between
//! 160 and 180 kN, 1.4 s of a 0.1 m/s pick-up). With the correction the gap compared is the
//! bit's: (hole − C(hole)·W_h) − (bit − C(bit)·W), W the filtered surface WOB (≥ 0), C(d) the
//! configured string's compliance plus (d − its length)/(E·A) of its top section (the string
//! grows by the stands added: C at the measured depth, not the configured length).
//!
//! What it cannot tell without a channel: no hook load → in slips is never recognised and a
//! string standing still off bottom is unknown (it might be in slips); no bit depth → no
//! motion: on bottom from the surface WOB (drilling / sliding) and in slips from the hook load,
//! every off-bottom state unknown (still, rotating or tripping cannot be told apart); no hole
//! depth → on/off bottom from the surface WOB; no surface WOB either → unknown unless moving;
//! no flow → pumps unknown (and the tool follows its own channel alone).

use drilltwin_shared::config::Config;
use drilltwin_shared::units::{L_MIN, kn_to_n, rpm_to_rad_s};
use drilltwin_shared::wire::{OperatingState, Pumps};

/// Time constant of the first-order low-pass on hook load, surface speed, surface WOB, flow
/// and hole depth, s. 0.1 s cuts 1 kN RMS of 100 Hz hook-load noise to ≈ 0.2 kN and lags a
/// transition by ≈ 0.1 s.
pub const LOW_PASS_S: f64 = 0.1;
/// Bandwidth of the bit-depth tracker, rad/s (see the module head).
pub const TRACKER_BANDWIDTH_RAD_S: f64 = 4.0;
/// The tool stops below its rated minimum flow and starts again at 5 % above it: a narrow
/// band (the rating is a hard limit of the tool, not a detection threshold).
pub const TOOL_FLOW_HYSTERESIS: f64 = 0.05;

/// The classifier's thresholds in SI, from `[rig]` (and `tool.min_flow_l_min`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigParams {
    /// Block weight in the hook-load channel, N.
    pub block_weight_n: f64,
    /// In-slips margin above the block weight, N.
    pub slips_margin_n: f64,
    /// On-bottom tolerance, m.
    pub on_bottom_m: f64,
    /// On-bottom surface WOB without depths, N.
    pub on_bottom_wob_n: f64,
    /// Rotating speed threshold, rad/s.
    pub rotating_rad_s: f64,
    /// Pumps-on flow, m³/s.
    pub pumps_on_m3_s: f64,
    /// Trip speed, m/s.
    pub trip_speed_m_s: f64,
    /// Hysteresis fraction.
    pub hysteresis: f64,
    /// Minimum dwell, steps.
    pub dwell_steps: u32,
    /// The tool's rated minimum flow, m³/s.
    pub tool_min_flow_m3_s: f64,
    /// Bit below hole tolerance, m.
    pub bit_below_hole_m: f64,
    /// Hook below block tolerance, N.
    pub hook_below_block_n: f64,
    /// Largest bit-depth move per step, m.
    pub max_depth_jump_m: f64,
    /// Steps after which a persistent jumped depth is taken.
    pub depth_reanchor_steps: u32,
    /// Bandwidth ω of the bit-depth tracker, rad/s ([`TRACKER_BANDWIDTH_RAD_S`]).
    pub tracker_bandwidth_rad_s: f64,
    /// Correct the depths for the string's stretch (`rig.correct_stretch`, module head).
    pub correct_stretch: bool,
    /// The configured string's static axial compliance Σ L/(E·A), m/N.
    pub compliance_m_n: f64,
    /// Compliance per metre of the top section, 1/(E·A), m/N per m.
    pub compliance_per_m: f64,
    /// The configured string's length, m.
    pub string_length_m: f64,
    /// Step, s.
    pub dt: f64,
}

impl RigParams {
    /// From a validated configuration and the step `dt` (s).
    pub fn new(cfg: &Config, dt: f64) -> Self {
        let r = &cfg.rig;
        let steps = |s: f64| {
            let n = libm::ceil(s / dt);
            if n.is_finite() && n >= 0.0 {
                n.min(u32::MAX as f64) as u32
            } else {
                0
            }
        };
        let e = cfg.material.youngs_modulus_gpa * 1e9;
        let per_m = |od_mm: f64, id_mm: f64| {
            let (od, id) = (od_mm * 1e-3, id_mm * 1e-3);
            let a = core::f64::consts::FRAC_PI_4 * (od * od - id * id);
            if a > 0.0 && e > 0.0 {
                1.0 / (e * a)
            } else {
                0.0
            }
        };
        let sections = &cfg.string.sections;
        let compliance_m_n = sections
            .iter()
            .map(|s| s.length_m * per_m(s.od_mm, s.id_mm))
            .sum();
        let compliance_per_m = sections.first().map_or(0.0, |s| per_m(s.od_mm, s.id_mm));
        Self {
            correct_stretch: r.correct_stretch,
            compliance_m_n,
            compliance_per_m,
            string_length_m: sections.iter().map(|s| s.length_m).sum(),
            block_weight_n: kn_to_n(r.block_weight_kn),
            slips_margin_n: kn_to_n(r.slips_margin_kn),
            on_bottom_m: r.on_bottom_tolerance_m,
            on_bottom_wob_n: kn_to_n(r.on_bottom_wob_kn),
            rotating_rad_s: rpm_to_rad_s(r.rotating_rpm),
            pumps_on_m3_s: r.pumps_on_l_min * L_MIN,
            trip_speed_m_s: r.trip_speed_m_s,
            hysteresis: r.hysteresis_ratio,
            dwell_steps: steps(r.min_dwell_s),
            tool_min_flow_m3_s: cfg.tool.min_flow_l_min * L_MIN,
            bit_below_hole_m: r.bit_below_hole_tolerance_m,
            hook_below_block_n: kn_to_n(r.hook_below_block_tolerance_kn),
            max_depth_jump_m: r.max_depth_jump_m,
            depth_reanchor_steps: steps(r.depth_jump_reanchor_s),
            tracker_bandwidth_rad_s: TRACKER_BANDWIDTH_RAD_S,
            dt,
        }
    }
}

/// The held surface channels the classifier reads (NaN = never seen).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigChannels {
    /// Bit depth, m.
    pub bit_depth_m: f64,
    /// Hole depth, m.
    pub hole_depth_m: f64,
    /// Hook load (with the block weight, if the channel carries it), N.
    pub hook_load_n: f64,
    /// Surface speed, rad/s.
    pub surface_speed_rad_s: f64,
    /// Surface WOB (set-point channel), N.
    pub surface_wob_n: f64,
    /// Flow in, m³/s.
    pub flow_m3_s: f64,
}

/// A first-order low-pass that starts at its first finite input (NaN before).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LowPass(f64);

impl LowPass {
    fn step(&mut self, x: f64, alpha: f64) -> f64 {
        if x.is_finite() {
            self.0 = if self.0.is_finite() {
                self.0 + alpha * (x - self.0)
            } else {
                x
            };
        }
        self.0
    }
}

/// "x is above threshold `thr`" with a band of `h·thr` centred on it: turns true at
/// x ≥ thr·(1 + h/2), false again at x < thr·(1 − h/2). Centred, so that a slow crossing is
/// recognised half a band after the threshold either way.
#[inline]
fn above(state: bool, x: f64, thr: f64, h: f64) -> bool {
    if state {
        x >= thr * (1.0 - 0.5 * h)
    } else {
        x >= thr * (1.0 + 0.5 * h)
    }
}

/// "x is at or below threshold `thr`", with the centred band of [`above`].
#[inline]
fn below(state: bool, x: f64, thr: f64, h: f64) -> bool {
    if state {
        x <= thr * (1.0 + 0.5 * h)
    } else {
        x <= thr * (1.0 - 0.5 * h)
    }
}

/// A value that changes only after the new value persisted for `dwell` consecutive steps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Debounced<T> {
    current: T,
    candidate: T,
    count: u32,
}

impl<T: Copy + PartialEq> Debounced<T> {
    fn new(x: T) -> Self {
        Self {
            current: x,
            candidate: x,
            count: 0,
        }
    }

    fn step(&mut self, raw: T, dwell: u32) -> T {
        if raw == self.current {
            self.count = 0;
        } else {
            if raw == self.candidate {
                self.count = self.count.saturating_add(1);
            } else {
                self.candidate = raw;
                self.count = 1;
            }
            if self.count >= dwell {
                self.current = raw;
                self.count = 0;
            }
        }
        self.current
    }
}

/// The operating-state classifier's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Classifier {
    alpha: f64,
    hook: LowPass,
    speed: LowPass,
    wob: LowPass,
    flow: LowPass,
    hole: LowPass,
    /// Bit-depth tracker: position (m), speed (m/s, + down); NaN until the first depth.
    depth: f64,
    depth_speed: f64,
    on_bottom: bool,
    in_slips: bool,
    rotating: bool,
    moving: bool,
    pumps_on: bool,
    tool_flow: bool,
    /// The deepest hole depth seen, m (NaN before one), and the filtered surface WOB when it
    /// last advanced, N (the stretch in the hole depth, `rig.correct_stretch`).
    hole_max_m: f64,
    wob_at_hole_n: f64,
    state: Debounced<OperatingState>,
    pumps: Debounced<Pumps>,
}

impl Classifier {
    /// A classifier that has seen nothing (state unknown) for steps of `dt` s.
    pub fn new(dt: f64) -> Self {
        let alpha = if dt > 0.0 && dt.is_finite() {
            1.0 - libm::exp(-dt / LOW_PASS_S)
        } else {
            1.0
        };
        Self {
            alpha,
            hook: LowPass(f64::NAN),
            speed: LowPass(f64::NAN),
            wob: LowPass(f64::NAN),
            flow: LowPass(f64::NAN),
            hole: LowPass(f64::NAN),
            depth: f64::NAN,
            depth_speed: 0.0,
            on_bottom: false,
            in_slips: false,
            rotating: false,
            moving: false,
            pumps_on: false,
            tool_flow: false,
            hole_max_m: f64::NAN,
            wob_at_hole_n: 0.0,
            state: Debounced::new(OperatingState::Unknown),
            pumps: Debounced::new(Pumps::Unknown),
        }
    }

    /// Classify one step of the held channels `c`. Non-finite channels count as absent (a
    /// filter keeps its last value; one that never saw a value makes its rule unknown).
    pub fn step(&mut self, p: &RigParams, c: &RigChannels) -> (OperatingState, Pumps) {
        let a = self.alpha;
        let h = p.hysteresis;
        let hook = self.hook.step(c.hook_load_n, a);
        let speed = self.speed.step(c.surface_speed_rad_s, a);
        let wob = self.wob.step(c.surface_wob_n, a);
        let flow = self.flow.step(c.flow_m3_s, a);
        let hole = self.hole.step(c.hole_depth_m, a);
        self.track_depth(c.bit_depth_m, p.dt, p.tracker_bandwidth_rad_s);

        let slips_known = hook.is_finite();
        if slips_known {
            self.in_slips = below(self.in_slips, hook - p.block_weight_n, p.slips_margin_n, h);
        }
        if c.hole_depth_m.is_finite()
            && (self.hole_max_m.is_nan() || c.hole_depth_m > self.hole_max_m)
        {
            self.hole_max_m = c.hole_depth_m;
            self.wob_at_hole_n = if wob.is_finite() { wob.max(0.0) } else { 0.0 };
        }
        let bottom_known = if hole.is_finite() && self.depth.is_finite() {
            let mut gap = hole - self.depth;
            if p.correct_stretch && wob.is_finite() {
                let c_at = |d: f64| {
                    (p.compliance_m_n + (d - p.string_length_m) * p.compliance_per_m).max(0.0)
                };
                gap -= c_at(hole) * self.wob_at_hole_n - c_at(self.depth) * wob.max(0.0);
            }
            self.on_bottom = below(self.on_bottom, gap, p.on_bottom_m, h);
            true
        } else if wob.is_finite() {
            self.on_bottom = above(self.on_bottom, wob, p.on_bottom_wob_n, h);
            true
        } else {
            false
        };
        if speed.is_finite() {
            self.rotating = above(self.rotating, speed, p.rotating_rad_s, h);
        }
        let moving_known = self.depth.is_finite();
        if moving_known {
            self.moving = above(
                self.moving,
                libm::fabs(self.depth_speed),
                p.trip_speed_m_s,
                h,
            );
        }
        let raw = if slips_known && self.in_slips {
            OperatingState::InSlips
        } else if bottom_known && self.on_bottom {
            if self.rotating {
                OperatingState::Drilling
            } else {
                OperatingState::Sliding
            }
        } else if moving_known && self.moving {
            if self.depth_speed > 0.0 {
                OperatingState::TrippingIn
            } else {
                OperatingState::TrippingOut
            }
        } else if bottom_known && slips_known && moving_known {
            if self.rotating {
                OperatingState::RotatingOffBottom
            } else {
                OperatingState::OffBottomStill
            }
        } else {
            OperatingState::Unknown
        };
        let raw_pumps = if flow.is_finite() {
            self.pumps_on = above(self.pumps_on, flow, p.pumps_on_m3_s, h);
            // The tool's rating is a hard limit: off below it, on again 5 % above it.
            self.tool_flow = if self.tool_flow {
                flow >= p.tool_min_flow_m3_s
            } else {
                flow >= p.tool_min_flow_m3_s * (1.0 + TOOL_FLOW_HYSTERESIS)
            };
            if self.pumps_on { Pumps::On } else { Pumps::Off }
        } else {
            Pumps::Unknown
        };
        (
            self.state.step(raw, p.dwell_steps),
            self.pumps.step(raw_pumps, p.dwell_steps),
        )
    }

    /// The critically damped tracker x̂' = v̂ + 2ω e, v̂' = ω² e, e = x − x̂ (explicit, one
    /// step of `dt`); it starts at the first finite depth with speed 0.
    fn track_depth(&mut self, x: f64, dt: f64, w: f64) {
        if !x.is_finite() {
            return;
        }
        if !self.depth.is_finite() {
            self.depth = x;
            self.depth_speed = 0.0;
            return;
        }
        let e = x - self.depth;
        self.depth += dt * (self.depth_speed + 2.0 * w * e);
        self.depth_speed += dt * w * w * e;
    }

    /// The measured gap between the bit and the hole bottom, m (filtered hole depth − tracked
    /// bit depth; NaN without both depths).
    pub fn gap_m(&self) -> f64 {
        self.hole.0 - self.depth
    }

    /// The state taken at the last step.
    pub fn state(&self) -> OperatingState {
        self.state.current
    }

    /// The pumps flag taken at the last step.
    pub fn pumps(&self) -> Pumps {
        self.pumps.current
    }

    /// Does the flow allow the tool to run? True without a flow channel (the tool channel
    /// alone decides then); else flow at or above the tool's rated minimum (with a 5 % band).
    pub fn tool_flow_ok(&self) -> bool {
        !self.flow.0.is_finite() || self.tool_flow
    }

    /// The tracked bit depth (m) and its speed (m/s, + down); NaN and 0 before a depth.
    pub fn tracked_depth(&self) -> (f64, f64) {
        (self.depth, self.depth_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(dt: f64) -> RigParams {
        let mut c = Config::default();
        c.rig.block_weight_kn = 350.0;
        RigParams::new(&c, dt)
    }

    fn drilling() -> RigChannels {
        RigChannels {
            bit_depth_m: 2500.0,
            hole_depth_m: 2500.0,
            hook_load_n: 1.6e6,
            surface_speed_rad_s: 12.0,
            surface_wob_n: 150e3,
            flow_m3_s: 0.05,
        }
    }

    fn settle(k: &mut Classifier, p: &RigParams, c: &RigChannels) -> (OperatingState, Pumps) {
        let mut out = (OperatingState::Unknown, Pumps::Unknown);
        for _ in 0..1000 {
            out = k.step(p, c);
        }
        out
    }

    /// Each rule on clean channels, and what is unknown without which channel.
    #[test]
    fn each_rule_on_clean_channels() {
        let dt = 0.01;
        let p = params(dt);
        let d = drilling();
        let mut k = Classifier::new(dt);
        assert_eq!(k.state(), OperatingState::Unknown);
        assert_eq!(
            settle(&mut k, &p, &d),
            (OperatingState::Drilling, Pumps::On)
        );
        let mut c = d;
        c.surface_speed_rad_s = 0.0;
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::Sliding);
        c.bit_depth_m = 2490.0;
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::OffBottomStill);
        c.surface_speed_rad_s = 12.0;
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::RotatingOffBottom);
        c.hook_load_n = 360e3;
        c.flow_m3_s = 0.0;
        assert_eq!(
            settle(&mut k, &p, &c),
            (OperatingState::InSlips, Pumps::Off)
        );
        // Without the hook load: off bottom and still is unknown (it may be in slips).
        let mut k = Classifier::new(dt);
        let mut c = d;
        c.hook_load_n = f64::NAN;
        c.bit_depth_m = 2490.0;
        c.flow_m3_s = f64::NAN;
        assert_eq!(
            settle(&mut k, &p, &c),
            (OperatingState::Unknown, Pumps::Unknown)
        );
        assert!(
            k.tool_flow_ok(),
            "no flow channel: the tool channel decides"
        );
        // Without depths: on bottom from the surface WOB.
        let mut k = Classifier::new(dt);
        let mut c = d;
        c.bit_depth_m = f64::NAN;
        c.hole_depth_m = f64::NAN;
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::Drilling);
        c.surface_wob_n = 0.0;
        assert_eq!(
            settle(&mut k, &p, &c).0,
            OperatingState::Unknown,
            "no motion known"
        );
        c.hook_load_n = 360e3;
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::InSlips);
        c.surface_wob_n = f64::NAN;
        c.hook_load_n = 1.6e6;
        let mut k = Classifier::new(dt);
        assert_eq!(settle(&mut k, &p, &c).0, OperatingState::Unknown);
    }

    /// Tripping from the bit-depth speed: a constant 0.5 m/s down / up is tripping in / out.
    #[test]
    fn tripping_from_the_depth_speed() {
        let dt = 0.01;
        let p = params(dt);
        for (v, want) in [
            (0.5, OperatingState::TrippingIn),
            (-0.5, OperatingState::TrippingOut),
            (0.05, OperatingState::RotatingOffBottom),
        ] {
            let mut k = Classifier::new(dt);
            let mut c = drilling();
            c.hole_depth_m = 3000.0;
            let mut got = OperatingState::Unknown;
            for i in 0..300 {
                c.bit_depth_m = 2000.0 + v * i as f64 * dt;
                got = k.step(&p, &c).0;
            }
            assert_eq!(got, want, "v {v}");
            if v.abs() > 0.1 {
                assert!(
                    (k.tracked_depth().1 - v).abs() < 1e-3,
                    "{:?}",
                    k.tracked_depth()
                );
            }
        }
    }

    /// The tool runs from its rated minimum flow, stops just below it.
    #[test]
    fn tool_flow_band() {
        let dt = 0.01;
        let p = params(dt);
        let mut k = Classifier::new(dt);
        let mut c = drilling();
        for (flow_l_min, ok) in [
            (1400.0, false),
            (1600.0, true),
            (1510.0, true),
            (1490.0, false),
        ] {
            c.flow_m3_s = flow_l_min * L_MIN;
            settle(&mut k, &p, &c);
            assert_eq!(k.tool_flow_ok(), ok, "{flow_l_min} L/min");
        }
    }

    /// Noise around a threshold does not chatter: the state changes at most once.
    #[test]
    fn noise_at_a_threshold_does_not_chatter() {
        let dt = 0.01;
        let p = params(dt);
        let mut k = Classifier::new(dt);
        let mut c = drilling();
        // Hook load right at block + margin, ±1 kN of deterministic pseudo-noise.
        let mut x = 0x1234_5678u32;
        let mut changes = 0;
        let mut last = None;
        for i in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let u = x as f64 / u32::MAX as f64 - 0.5;
            c.hook_load_n = 350e3 + 45e3 + 3.46e3 * u;
            let s = k.step(&p, &c).0;
            // After the start (unknown → the first state).
            if i > 100 && last.is_some_and(|l| l != s) {
                changes += 1;
            }
            last = Some(s);
        }
        assert!(changes <= 1, "{changes} changes");
    }
}

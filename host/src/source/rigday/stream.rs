//! The rig-day stream ([`RigDayStream`]): the program of [`super::scenario`] run against the
//! truth simulator of another model family (`drilltwin-truth`) where it can simulate the
//! segment, and as a kinematic script where it cannot (in slips), sampled into rig channels
//! with sensor noise ([`super`] has the tables).

use std::sync::Arc;

use drilltwin_shared::config::{BitAxial, Initial};
use drilltwin_shared::units::{KPA, L_MIN, MM, kn_to_n, rad_s_to_rpm, rpm_to_rad_s};
use drilltwin_shared::{Channels, Config, SurfaceSample};
use drilltwin_truth::{AxialTop, BitLaw, Options, Rgd, Simulator, Top, TopDrive, Vertical};

use drilltwin_shared::wire::{OperatingState, Pumps};

use super::scenario::{BLOCK_ACCEL_M_S2, Op, RPM_RATE_RPM_S, RigDayScenario, SLIPS_RAMP_S};
use super::truth_label::{
    Debounce, MIN_DWELL_S, Physical, SLIPS_STRING_FRACTION, physical_pumps, physical_state,
};
use crate::rng::Noise;
use crate::source::synth::Truth;

/// Surface speed noise, rpm (σ).
pub const NOISE_RPM: f64 = 0.5;
/// Surface torque noise: relative part (σ).
pub const NOISE_TORQUE_REL: f64 = 0.01;
/// Surface torque noise: absolute part, kN·m (σ).
pub const NOISE_TORQUE_KNM: f64 = 0.1;
/// Hook load noise, kN (σ); the WOB channel inherits it.
pub const NOISE_HOOK_KN: f64 = 2.0;
/// Block position noise, m (σ); the bit-depth channel inherits it.
pub const NOISE_BLOCK_M: f64 = 0.005;
/// Flow-in noise, relative (σ).
pub const NOISE_FLOW_REL: f64 = 0.01;
/// Standpipe pressure noise, relative (σ).
pub const NOISE_SPP_REL: f64 = 0.01;
/// The truth simulator's step, s (its grids need Δx = c·Δt; 5 ms resolves to 100 Hz).
pub const TRUTH_DT_S: f64 = 5.0e-3;
/// Soft-torque tuning frequency of the truth's top drive, Hz.
pub const SOFT_TORQUE_HZ: f64 = 0.1;

/// The truth of one rig-day sample (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigTruth {
    /// Rig time, s.
    pub t_s: f64,
    /// The operating state by the truth's physical definition, debounced
    /// ([`super::truth_label`]).
    pub state: OperatingState,
    /// Pumps by the noise-free flow ([`super::truth_label::PUMPS_ON_L_MIN`]).
    pub pumps: Pumps,
    /// Bit speed, rad/s.
    pub bit_speed_rad_s: f64,
    /// Bit torque, N·m.
    pub bit_torque_nm: f64,
    /// WOB at the bit, N.
    pub wob_at_bit_n: f64,
    /// Bit stuck (ω = 0 exactly in the truth; 1 in slips).
    pub stuck: u8,
    /// True bit depth (with the string's stretch), m.
    pub bit_depth_m: f64,
    /// True hole depth, m.
    pub hole_depth_m: f64,
    /// String length (the pipe tally), m.
    pub string_length_m: f64,
    /// True if the truth simulator produced this sample, false if the kinematic script did
    /// (in slips).
    pub simulated: bool,
    /// Block height above the rig floor (noise-free), m.
    pub block_height_m: f64,
}

/// Names of the truth columns of a rig-day CSV, in the order of [`RigTruth::columns`]
/// (ignored by the CSV reader).
pub const RIG_TRUTH_COLUMNS: [&str; 11] = [
    "true_operating_state_code",
    "true_pumps_code",
    "true_bit_rpm",
    "true_bit_torque_knm",
    "true_wob_at_bit_kn",
    "true_stuck",
    "true_bit_depth_m",
    "true_hole_depth_m",
    "string_length_m",
    "truth_simulated",
    "true_block_height_m",
];

impl RigTruth {
    /// The downhole truth in the form `drilltwin run`'s comparison takes.
    pub fn truth(&self) -> Truth {
        Truth {
            t_s: self.t_s,
            bit_speed_rad_s: self.bit_speed_rad_s,
            bit_torque_nm: self.bit_torque_nm,
            wob_at_bit_n: self.wob_at_bit_n,
            stuck: self.stuck,
        }
    }
}

/// What the stream knows about the current operation.
struct Current {
    op: Op,
    /// Rig time at its start, s.
    t0: f64,
    /// Flow and set-point at its start.
    flow0: f64,
    set0: f64,
    /// Block height at its start, m.
    h0: f64,
    /// Its duration when known in advance (moves, waits, ramps, slips), s.
    dur: f64,
}

/// The truth simulator of the current string, with its offsets to rig geometry.
struct Leg {
    sim: Simulator,
    /// Rig time at which it was built, s.
    t0: f64,
    /// Block height at that time, m.
    h0: f64,
    /// True bit depth − (truth bit depth − h0), m (continuity across string changes).
    c: f64,
}

/// A rig day (repeated until `duration_s`) as `(sample, truth)` at `rate_hz` (see [`super`]).
pub struct RigDayStream {
    sc: RigDayScenario,
    cfg: Config,
    base_length_m: f64,
    law: Rgd,
    rate_hz: f64,
    n: u64,
    k: u64,
    noise: Noise,
    program: Vec<Op>,
    next_op: usize,
    cur: Current,
    leg: Option<Leg>,
    // Controls.
    flow: f64,
    set: f64,
    block_v: f64,
    // Rig geometry (noise-free).
    length_m: f64,
    block_m: f64,
    rig_hole_m: f64,
    true_hole_m: f64,
    true_bit_m: f64,
    rig_bit_frozen_m: f64,
    string_hook_n: f64,
    next_string_hook_n: f64,
    // The driller's WOB zero.
    wob_ref_n: f64,
    zero_sum: f64,
    zero_n: u64,
    last_true_wob: f64,
    slips_next: Option<Leg>,
    /// The block height at the previous sample, m (the block's speed for the label).
    prev_block_m: f64,
    /// The truth label's minimum dwell (holds the last [`MIN_DWELL_S`] of samples back).
    label: Debounce<(SurfaceSample, RigTruth)>,
    /// The program (or `duration_s`) has ended: only the held samples are left.
    source_done: bool,
}

/// Why a rig-day stream cannot be built.
pub type RigDayError = anyhow::Error;

impl RigDayStream {
    /// Build the stream for `cfg` (the string; the truth runs it without the impact tool's
    /// loads) and the scenario. `duration_s`: `None` = one day's program.
    pub fn new(
        cfg: &Config,
        sc: &RigDayScenario,
        rate_hz: f64,
        duration_s: Option<f64>,
        seed: u64,
    ) -> Result<Self, RigDayError> {
        sc.validate()?;
        let per = 1.0 / (rate_hz * TRUTH_DT_S);
        anyhow::ensure!(
            rate_hz.is_finite() && rate_hz > 0.0 && per >= 1.0 && (per - per.round()).abs() < 1e-9,
            "--rate-hz {rate_hz}: the rig-day stream needs a divisor of {} Hz (200, 100, 50, 20, 10, 1, …)",
            1.0 / TRUTH_DT_S
        );
        let mut c = cfg.clone();
        c.tool.enabled = false;
        c.sim.initial = Initial::Rest;
        c.bit_rock.axial_model = BitAxial::RockSpring;
        anyhow::ensure!(
            c.string
                .sections
                .first()
                .is_some_and(|s| s.kind == drilltwin_shared::config::SectionKind::Pipe),
            "the rig-day stream adds stands to the top section, which must be drill pipe"
        );
        let base_length_m = c.string_length_m();
        let law = Rgd::pdc_default(c.bit_rock.bit_diameter_mm * MM / 2.0);
        let program = sc.day();
        let n = match duration_s {
            Some(d) => {
                anyhow::ensure!(d.is_finite() && d >= 0.0, "--duration {d}: must be ≥ 0");
                (d * rate_hz + 1e-9).floor() as u64 + 1
            }
            None => u64::MAX,
        };
        let block_m = sc.start_block_m();
        let length_m = base_length_m;
        let rig_bit = length_m - block_m;
        let mut s = Self {
            sc: sc.clone(),
            cfg: c,
            base_length_m,
            law,
            rate_hz,
            n,
            k: 0,
            noise: Noise::new(seed),
            program,
            next_op: 0,
            cur: Current {
                op: Op::Wait {
                    s: 0.0,
                    zero_wob: false,
                },
                t0: 0.0,
                flow0: 0.0,
                set0: 0.0,
                h0: block_m,
                dur: 0.0,
            },
            leg: None,
            flow: 0.0,
            set: 0.0,
            block_v: 0.0,
            length_m,
            block_m,
            rig_hole_m: rig_bit + sc.start_off_bottom_m,
            true_hole_m: rig_bit + sc.start_off_bottom_m,
            true_bit_m: rig_bit,
            rig_bit_frozen_m: rig_bit,
            string_hook_n: 0.0,
            next_string_hook_n: 0.0,
            wob_ref_n: 0.0,
            zero_sum: 0.0,
            zero_n: 0,
            last_true_wob: 0.0,
            slips_next: None,
            prev_block_m: block_m,
            label: Debounce::new((MIN_DWELL_S * rate_hz).round() as usize),
            source_done: false,
        };
        let leg = s.build_leg(0.0, sc.start_off_bottom_m, 0.0)?;
        s.string_hook_n = leg.sim.sample().hook_load_n;
        s.wob_ref_n = s.string_hook_n + kn_to_n(sc.block_weight_kn);
        s.leg = Some(leg);
        Ok(s)
    }

    /// The number of samples (`u64::MAX` when the stream runs to the end of one day's program;
    /// see [`Self::day_program_s`] for an estimate).
    pub fn len_hint(&self) -> u64 {
        self.n
    }

    /// A truth simulator for the current string length, built at rig time `t0` with the bit
    /// `off_bottom_m` off bottom and true bit depth continuity offset `c`.
    fn build_leg(&self, t0: f64, off_bottom_m: f64, c: f64) -> Result<Leg, RigDayError> {
        let mut cfg = self.cfg.clone();
        cfg.string.sections[0].length_m += self.length_m - self.base_length_m;
        anyhow::ensure!(
            cfg.string.sections[0].length_m > 100.0,
            "rig-day: the top pipe section would be {:.1} m long",
            cfg.string.sections[0].length_m
        );
        let mut o = Options::from_config(&cfg);
        o.dt_s = TRUTH_DT_S;
        o.bit_law = BitLaw::Rgd(self.law);
        let s = &cfg.string.sections[0];
        let (od, id) = (s.od_mm * MM, s.id_mm * MM);
        let j = std::f64::consts::PI / 32.0 * (od.powi(4) - id.powi(4));
        let e = cfg.material.youngs_modulus_gpa * 1e9;
        let g = e / (2.0 * (1.0 + cfg.material.poisson_ratio));
        let z = j * (g * cfg.material.density_kg_m3).sqrt();
        o.top = Top::Drive(TopDrive::soft_torque(1000.0, z, SOFT_TORQUE_HZ, 60e3));
        o.axial_top = AxialTop::Block;
        o.path = Arc::new(Vertical {
            friction: cfg.contact.friction,
        });
        o.off_bottom_m = off_bottom_m.max(1e-3);
        let mut sim =
            Simulator::new(&cfg, &o).map_err(|e| anyhow::anyhow!("rig-day truth: {e}"))?;
        sim.set_speed_setpoint(0.0);
        sim.set_block_velocity(0.0);
        sim.set_flow(self.flow);
        Ok(Leg {
            sim,
            t0,
            h0: self.block_m,
            c,
        })
    }

    /// Start the next operation at rig time `t` (repeating the day when the program ends).
    fn start_next(&mut self, t: f64) -> Result<bool, RigDayError> {
        if self.next_op >= self.program.len() {
            if self.n == u64::MAX {
                return Ok(false);
            }
            self.next_op = 0;
        }
        let op = self.program[self.next_op];
        self.next_op += 1;
        let dur = match op {
            Op::Wait { s, .. }
            | Op::Pumps { s, .. }
            | Op::Rotate { s, .. }
            | Op::Slips { s, .. } => s,
            Op::Move { dist_m, v_m_s, .. } => trapezoid_s(dist_m.abs(), v_m_s),
            Op::Tag { .. } | Op::Drill { .. } => f64::INFINITY,
        };
        self.cur = Current {
            op,
            t0: t,
            flow0: self.flow,
            set0: self.set,
            h0: self.block_m,
            dur,
        };
        self.zero_sum = 0.0;
        self.zero_n = 0;
        if let Op::Slips { length_m, .. } = op {
            // Set the slips: the truth of this string ends here; the next string's truth is
            // built now (to know its hanging weight) and starts when the slips are pulled.
            self.rig_bit_frozen_m = self.length_m - self.block_m;
            // In the slips the string hangs at its static stretch (the truth's residual axial
            // ringing after the pick-up, centimetres, is dropped): true = tally − block + c.
            if let Some(leg) = &self.leg {
                self.true_bit_m = self.length_m - self.block_m + leg.c;
            }
            self.leg = None;
            self.length_m += length_m;
            let off = self.true_hole_m - self.true_bit_m;
            let mut leg = self.build_leg(0.0, off, 0.0)?;
            self.next_string_hook_n = leg.sim.sample().hook_load_n;
            leg.h0 = f64::NAN;
            self.slips_next = Some(leg);
        }
        Ok(true)
    }

    /// Is the current operation over (checked after a sample at rig time `t`)?
    fn op_done(&self, t: f64, true_wob: f64) -> bool {
        let el = t - self.cur.t0;
        match self.cur.op {
            Op::Tag {
                until_wob_n, max_m, ..
            } => true_wob >= until_wob_n || self.cur.h0 - self.block_m >= max_m,
            Op::Drill { until_block_m, .. } => self.block_m <= until_block_m,
            _ => el >= self.cur.dur - 1e-9,
        }
    }

    /// Controls for the interval [t, t + 1/rate).
    fn controls(&mut self, t: f64) {
        let dt = 1.0 / self.rate_hz;
        let el = t - self.cur.t0;
        let ramp = |from: f64, to: f64, s: f64, el: f64| {
            // Snap to the target at the ramp's last sample (el + dt is s up to rounding).
            if s <= 0.0 || el + dt >= s - 1e-9 {
                to
            } else {
                from + (to - from) * ((el + dt) / s)
            }
        };
        self.block_v = 0.0;
        match self.cur.op {
            Op::Wait { .. } | Op::Slips { .. } => {}
            Op::Pumps { to_m3_s, s } => self.flow = ramp(self.cur.flow0, to_m3_s, s, el),
            Op::Rotate { to_rad_s, s } => self.set = ramp(self.cur.set0, to_rad_s, s, el),
            Op::Move { dist_m, v_m_s, .. } => {
                let d = dist_m.abs();
                let x = |tau: f64| trapezoid_x(d, v_m_s, tau);
                self.block_v = dist_m.signum() * (x(el + dt) - x(el)) / dt;
            }
            Op::Tag { v_m_s, .. } => self.block_v = v_m_s,
            Op::Drill { wob_n, rad_s, .. } => {
                let step = rpm_to_rad_s(RPM_RATE_RPM_S) * dt;
                if (rad_s - self.set).abs() <= step {
                    self.set = rad_s;
                } else {
                    self.set += step.copysign(rad_s - self.set);
                }
                let d_n =
                    (wob_n - self.law.contact_force_max()).max(0.0) / self.law.cutting_stiffness();
                self.block_v =
                    d_n * f64::from(self.law.blades) * self.set / (2.0 * std::f64::consts::PI);
            }
        }
    }

    /// The kinematic block height and hook load in slips at elapsed time `el`.
    fn slips_kinematics(&self, el: f64) -> (f64, f64) {
        let Op::Slips { s, block_up_m, .. } = self.cur.op else {
            return (self.block_m, 0.0);
        };
        let move_s = (s - 2.0 * SLIPS_RAMP_S - 4.0).max(1.0);
        let tau = (el - SLIPS_RAMP_S - 2.0).clamp(0.0, move_s);
        let v = block_up_m.abs() / (0.6 * move_s); // trapezoid reaching its distance in move_s
        let h = self.cur.h0
            + block_up_m.signum()
                * trapezoid_x(
                    block_up_m.abs(),
                    v,
                    tau * trapezoid_s(block_up_m.abs(), v) / move_s,
                );
        let hook = if el < SLIPS_RAMP_S {
            self.string_hook_n * (1.0 - el / SLIPS_RAMP_S)
        } else if el > s - SLIPS_RAMP_S {
            self.next_string_hook_n * ((el - (s - SLIPS_RAMP_S)) / SLIPS_RAMP_S).min(1.0)
        } else {
            0.0
        };
        (h, hook)
    }
}

/// Duration of a trapezoidal move of `d` m at up to `v` m/s with [`BLOCK_ACCEL_M_S2`].
fn trapezoid_s(d: f64, v: f64) -> f64 {
    let a = BLOCK_ACCEL_M_S2;
    if d <= v * v / a {
        2.0 * (d / a).sqrt()
    } else {
        d / v + v / a
    }
}

/// Distance covered at time `tau` of that move (clamped to `[0, d]`).
fn trapezoid_x(d: f64, v: f64, tau: f64) -> f64 {
    let a = BLOCK_ACCEL_M_S2;
    let total = trapezoid_s(d, v);
    let tau = tau.clamp(0.0, total);
    let vp = v.min((a * d).sqrt());
    let ta = vp / a;
    let x = if tau < ta {
        0.5 * a * tau * tau
    } else if tau <= total - ta {
        0.5 * a * ta * ta + vp * (tau - ta)
    } else {
        let r = total - tau;
        d - 0.5 * a * r * r
    };
    x.clamp(0.0, d)
}

/// A rough length of one day's program, s (drilling time from the steady ROP).
fn estimate_day_s(sc: &RigDayScenario, program: &[Op], law: &Rgd) -> f64 {
    let mut t = 0.0;
    let mut h = sc.start_block_m();
    for op in program {
        t += match *op {
            Op::Wait { s, .. }
            | Op::Pumps { s, .. }
            | Op::Rotate { s, .. }
            | Op::Slips { s, .. } => s,
            Op::Move { dist_m, v_m_s, .. } => trapezoid_s(dist_m.abs(), v_m_s),
            Op::Tag { v_m_s, .. } => 2.0 / v_m_s,
            Op::Drill {
                wob_n,
                rad_s,
                until_block_m,
            } => {
                let d_n = (wob_n - law.contact_force_max()) / law.cutting_stiffness();
                let v = d_n * f64::from(law.blades) * rad_s / (2.0 * std::f64::consts::PI);
                let dt = (h - until_block_m).max(0.0) / v;
                h = until_block_m;
                dt
            }
        };
        if let Op::Slips { block_up_m, .. } = *op {
            h += block_up_m;
        }
    }
    t
}

impl Iterator for RigDayStream {
    type Item = anyhow::Result<(SurfaceSample, RigTruth)>;

    fn next(&mut self) -> Option<Self::Item> {
        // The samples come out the label's dwell late: a new state is taken once it lasted the
        // dwell, dated back to its first sample.
        while !self.source_done {
            match self.produce() {
                Some(Ok(x)) => {
                    let raw = x.1.state;
                    if let Some(((s, mut tr), state)) = self.label.push(x, raw) {
                        tr.state = state;
                        return Some(Ok((s, tr)));
                    }
                }
                Some(Err(e)) => {
                    self.source_done = true;
                    return Some(Err(e));
                }
                None => self.source_done = true,
            }
        }
        self.label.pop_end().map(|((s, mut tr), state)| {
            tr.state = state;
            Ok((s, tr))
        })
    }
}

impl RigDayStream {
    /// The next sample with its raw (not yet debounced) truth state.
    fn produce(&mut self) -> Option<anyhow::Result<(SurfaceSample, RigTruth)>> {
        if self.k >= self.n {
            return None;
        }
        let t = self.k as f64 / self.rate_hz;
        match self.sample_at(t) {
            Ok(Some(x)) => {
                self.k += 1;
                Some(Ok(x))
            }
            Ok(None) => {
                self.k = self.n;
                None
            }
            Err(e) => {
                self.k = self.n;
                Some(Err(e))
            }
        }
    }
}

impl RigDayStream {
    /// The sample at rig time `t` (the state is at `t`), then the controls and the step to the
    /// next sample time. `None` when a one-day program has ended.
    fn sample_at(&mut self, t: f64) -> anyhow::Result<Option<(SurfaceSample, RigTruth)>> {
        if self.k == 0 {
            if !self.start_next(t)? {
                return Ok(None);
            }
        } else if self.op_done(t, self.last_true_wob) && !self.start_next_skipping_done(t)? {
            return Ok(None);
        }
        let block_weight = kn_to_n(self.sc.block_weight_kn);
        let el = t - self.cur.t0;
        let spp = self.spp_pa();
        let slips = self.slips_kinematics(el);
        let nz = &mut self.noise;
        let (sample, truth) = match &self.leg {
            Some(leg) => {
                let ts = leg.sim.sample();
                self.block_m = leg.h0 - ts.block_position_m;
                self.true_bit_m = ts.bit_depth_m - leg.h0 + leg.c;
                self.true_hole_m = self.true_hole_m.max(self.true_bit_m);
                let rig_bit = self.length_m - self.block_m;
                self.rig_hole_m = self.rig_hole_m.max(rig_bit);
                let hook = ts.hook_load_n + block_weight;
                let state = physical_state(&Physical {
                    in_slips: false,
                    gap_m: self.true_hole_m - self.true_bit_m,
                    quill_rpm: rad_s_to_rpm(ts.surface_speed_rad_s),
                    block_down_m_s: (self.prev_block_m - self.block_m) * self.rate_hz,
                });
                self.last_true_wob = ts.wob_at_bit_n;
                let hook_meas = hook + kn_to_n(NOISE_HOOK_KN) * nz.normal();
                let block_meas = self.block_m + NOISE_BLOCK_M * nz.normal();
                let s = rig_sample(
                    self.k,
                    t,
                    RigReading {
                        rpm_rad_s: ts.surface_speed_rad_s + rpm_to_rad_s(NOISE_RPM) * nz.normal(),
                        set_rad_s: self.set,
                        torque_nm: ts.surface_torque_nm * (1.0 + NOISE_TORQUE_REL * nz.normal())
                            + 1e3 * NOISE_TORQUE_KNM * nz.normal(),
                        hook_n: hook_meas,
                        wob_n: self.wob_ref_n - hook_meas,
                        block_m: block_meas,
                        bit_depth_m: self.length_m - block_meas,
                        hole_depth_m: self.rig_hole_m,
                        flow_m3_s: self.flow * (1.0 + NOISE_FLOW_REL * nz.normal()),
                        spp_pa: spp * (1.0 + NOISE_SPP_REL * nz.normal()),
                    },
                );
                let tr = RigTruth {
                    t_s: t,
                    state,
                    pumps: physical_pumps(self.flow / L_MIN),
                    bit_speed_rad_s: ts.bit_speed_rad_s,
                    bit_torque_nm: ts.bit_torque_nm,
                    wob_at_bit_n: ts.wob_at_bit_n,
                    stuck: u8::from(ts.stuck),
                    bit_depth_m: self.true_bit_m,
                    hole_depth_m: self.true_hole_m,
                    string_length_m: self.length_m,
                    simulated: true,
                    block_height_m: self.block_m,
                };
                if let Op::Wait { s, zero_wob: true } = self.cur.op
                    && el >= s - 10.0
                {
                    self.zero_sum += hook_meas;
                    self.zero_n += 1;
                }
                (s, tr)
            }
            None => {
                let (h, hook_string) = slips;
                self.block_m = h;
                // The slips carry the string once its load on the hook is below a tenth of
                // its hanging weight (the old string's while setting, the new one's when
                // picking up).
                let hanging = if el < 0.5 * self.cur.dur {
                    self.string_hook_n
                } else {
                    self.next_string_hook_n
                };
                let state = physical_state(&Physical {
                    in_slips: hook_string <= SLIPS_STRING_FRACTION * hanging,
                    gap_m: self.true_hole_m - self.true_bit_m,
                    quill_rpm: 0.0,
                    block_down_m_s: (self.prev_block_m - self.block_m) * self.rate_hz,
                });
                let hook_meas = block_weight + hook_string + kn_to_n(NOISE_HOOK_KN) * nz.normal();
                let s = rig_sample(
                    self.k,
                    t,
                    RigReading {
                        rpm_rad_s: 0.0,
                        set_rad_s: 0.0,
                        torque_nm: 1e3 * NOISE_TORQUE_KNM * nz.normal(),
                        hook_n: hook_meas,
                        wob_n: self.wob_ref_n - hook_meas,
                        block_m: h + NOISE_BLOCK_M * nz.normal(),
                        bit_depth_m: self.rig_bit_frozen_m,
                        hole_depth_m: self.rig_hole_m,
                        flow_m3_s: 0.0,
                        spp_pa: 0.0,
                    },
                );
                let tr = RigTruth {
                    t_s: t,
                    state,
                    pumps: physical_pumps(0.0),
                    bit_speed_rad_s: 0.0,
                    bit_torque_nm: 0.0,
                    wob_at_bit_n: 0.0,
                    stuck: 1,
                    bit_depth_m: self.true_bit_m,
                    hole_depth_m: self.true_hole_m,
                    string_length_m: self.length_m,
                    simulated: false,
                    block_height_m: self.block_m,
                };
                self.last_true_wob = 0.0;
                (s, tr)
            }
        };
        self.prev_block_m = self.block_m;
        // Controls for [t, t + dt), then advance.
        self.controls(t);
        let t1 = (self.k + 1) as f64 / self.rate_hz;
        if let Some(leg) = &mut self.leg {
            leg.sim.set_speed_setpoint(self.set);
            leg.sim.set_block_velocity(self.block_v);
            leg.sim.set_flow(self.flow);
            leg.sim.run_to(t1 - leg.t0);
        }
        if let (Op::Wait { zero_wob: true, s }, true) = (self.cur.op, self.zero_n > 0)
            && t1 - self.cur.t0 >= s - 1e-9
        {
            self.wob_ref_n = self.zero_sum / self.zero_n as f64;
        }
        Ok(Some((sample, truth)))
    }

    /// Start operations until one is not over at `t` (a slips op ends with the pick-up: the
    /// next string's truth starts).
    fn start_next_skipping_done(&mut self, t: f64) -> anyhow::Result<bool> {
        if let Op::Slips { .. } = self.cur.op
            && let Some(mut leg) = self.slips_next.take()
        {
            leg.t0 = t;
            leg.h0 = self.block_m;
            // True bit depth continues: true = truth bit depth − h0 + c.
            leg.c = self.true_bit_m - (self.length_m - self.block_m);
            debug_assert!(leg.c.abs() < 1e-6, "the static offset stays 0: {}", leg.c);
            self.string_hook_n = self.next_string_hook_n;
            self.leg = Some(leg);
        }
        if !self.start_next(t)? {
            return Ok(false);
        }
        Ok(true)
    }

    fn spp_pa(&self) -> f64 {
        let q = self.flow / (self.sc.flow_l_min * L_MIN);
        self.sc.standpipe_kpa * KPA * q * q
    }

    /// A rough length of one day's program, s (drilling at the steady rate of penetration).
    pub fn day_program_s(&self) -> f64 {
        estimate_day_s(&self.sc, &self.program, &self.law)
    }
}

/// What the rig's sensors read at one sample (SI).
struct RigReading {
    rpm_rad_s: f64,
    set_rad_s: f64,
    torque_nm: f64,
    hook_n: f64,
    wob_n: f64,
    block_m: f64,
    bit_depth_m: f64,
    hole_depth_m: f64,
    flow_m3_s: f64,
    spp_pa: f64,
}

fn rig_sample(k: u64, t: f64, r: RigReading) -> SurfaceSample {
    SurfaceSample {
        seq: k,
        source_time_s: t,
        receive_time_s: t,
        surface_speed_rad_s: r.rpm_rad_s,
        surface_torque_nm: r.torque_nm,
        hook_load_n: r.hook_n,
        wob_n: r.wob_n,
        bit_depth_m: r.bit_depth_m,
        flow_in_m3_s: r.flow_m3_s,
        block_position_m: r.block_m,
        hole_depth_m: r.hole_depth_m,
        speed_setpoint_rad_s: r.set_rad_s,
        standpipe_pressure_pa: r.spp_pa,
        valid: Channels(Channels::EVERY),
        tool_on: 0,
        _pad: [0; 3],
    }
}

//! A scripted rig sequence for the operating-state tests: drilling → pick-up → rotating off
//! bottom → rotation and pumps off → in slips → tripping out a stand → in slips → tripping in →
//! rotation and pumps on → tag bottom → drilling, at 100 Hz, with the clean channels, noisy
//! channels (1 kN RMS hook load and WOB, 0.1 m RMS bit and hole depth, 1 % flow, 0.5 % speed)
//! and the truth label of every sample.
//!
//! Levels: block weight 350 kN, buoyed string weight 1300 kN on the hook, WOB 150 kN,
//! 120 rpm, 3000 L/min, ROP 20 m/h at 150 kN, trip speed 0.5 m/s, pick-up 0.1 m/s.
//!
//! The truth label is the state's *definition* applied to the clean channels (on bottom:
//! hole − bit ≤ tolerance; in slips: hook − block ≤ margin; rotating: rpm ≥ threshold; moving:
//! |bit-depth speed| ≥ trip speed; pumps: flow ≥ threshold), in the classifier's priority
//! order. The tests check that the classifier recovers it from the noisy channels — through
//! its filters, hysteresis and dwell — within 1 s of every transition.

#![allow(dead_code)]

use drilltwin_shared::units::{L_MIN, rpm_to_rad_s};
use drilltwin_shared::wire::{OperatingState, Pumps};

/// Sample rate, Hz.
pub const FS: f64 = 100.0;
/// Block weight, N.
pub const BLOCK_N: f64 = 350e3;
/// Buoyed string weight on the hook, N.
pub const STRING_N: f64 = 1300e3;
/// Drilling WOB, N.
pub const WOB_N: f64 = 150e3;
/// Drilling speed, rpm.
pub const RPM: f64 = 120.0;
/// Drilling flow, L/min.
pub const FLOW_L_MIN: f64 = 3000.0;
/// Hole depth at the start, m.
pub const HOLE0_M: f64 = 2500.0;

/// The thresholds of the definition (the `[rig]` defaults with this block weight).
#[derive(Debug, Clone, Copy)]
pub struct Definition {
    /// On-bottom tolerance, m.
    pub on_bottom_m: f64,
    /// Slips margin, N.
    pub slips_margin_n: f64,
    /// Rotating, rpm.
    pub rotating_rpm: f64,
    /// Trip speed, m/s.
    pub trip_m_s: f64,
    /// Pumps on, L/min.
    pub pumps_l_min: f64,
}

impl Default for Definition {
    fn default() -> Self {
        Self {
            on_bottom_m: 0.3,
            slips_margin_n: 45e3,
            rotating_rpm: 5.0,
            trip_m_s: 0.25,
            pumps_l_min: 200.0,
        }
    }
}

/// One sample's channels (SI).
#[derive(Debug, Clone, Copy, Default)]
pub struct Channels {
    /// Bit depth, m.
    pub bit_depth_m: f64,
    /// Hole depth, m.
    pub hole_depth_m: f64,
    /// Hook load with the block, N.
    pub hook_load_n: f64,
    /// Surface WOB, N.
    pub wob_n: f64,
    /// Surface speed, rad/s.
    pub speed_rad_s: f64,
    /// Flow in, m³/s.
    pub flow_m3_s: f64,
}

/// One sample.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Noise-free channels.
    pub clean: Channels,
    /// Channels with noise.
    pub noisy: Channels,
    /// Bit-depth speed (clean), m/s, + down.
    pub bit_speed_m_s: f64,
    /// Truth label.
    pub state: OperatingState,
    /// Truth pumps.
    pub pumps: Pumps,
    /// The segment's name.
    pub segment: &'static str,
}

/// What the rig is told to do for a while.
#[derive(Debug, Clone, Copy)]
struct Segment {
    name: &'static str,
    duration_s: f64,
    /// Block (bit) speed target, m/s, + down; on bottom a positive target keeps the bit there.
    v: f64,
    rpm: f64,
    flow_l_min: f64,
    slips: bool,
    wob_n: f64,
}

const fn seg(
    name: &'static str,
    duration_s: f64,
    v: f64,
    rpm: f64,
    flow_l_min: f64,
    slips: bool,
    wob_n: f64,
) -> Segment {
    Segment {
        name,
        duration_s,
        v,
        rpm,
        flow_l_min,
        slips,
        wob_n,
    }
}

const SCRIPT: [Segment; 16] = [
    seg("drilling", 240.0, 0.1, RPM, FLOW_L_MIN, false, WOB_N),
    seg("pick-up", 15.0, -0.1, RPM, FLOW_L_MIN, false, 0.0),
    seg(
        "rotating off bottom",
        20.0,
        0.0,
        RPM,
        FLOW_L_MIN,
        false,
        0.0,
    ),
    seg("rotation, pumps off", 10.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("still", 5.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("in slips", 25.0, 0.0, 0.0, 0.0, true, 0.0),
    seg("out of slips", 5.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("tripping out", 56.0, -0.5, 0.0, 0.0, false, 0.0),
    seg("stop", 5.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("in slips 2", 20.0, 0.0, 0.0, 0.0, true, 0.0),
    seg("out of slips 2", 5.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("tripping in", 56.0, 0.5, 0.0, 0.0, false, 0.0),
    seg("stop 2", 5.0, 0.0, 0.0, 0.0, false, 0.0),
    seg("rotation, pumps on", 20.0, 0.0, RPM, FLOW_L_MIN, false, 0.0),
    seg("tag bottom", 20.0, 0.1, RPM, FLOW_L_MIN, false, WOB_N),
    seg("drilling 2", 200.0, 0.1, RPM, FLOW_L_MIN, false, WOB_N),
];

/// xorshift64* with Box–Muller normals: deterministic noise.
pub struct Noise(u64);

impl Noise {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// A standard normal.
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

fn toward(x: f64, target: f64, max_step: f64) -> f64 {
    x + (target - x).clamp(-max_step, max_step)
}

/// The label by the definition.
pub fn label(d: &Definition, c: &Channels, bit_speed: f64) -> (OperatingState, Pumps) {
    let rotating = c.speed_rad_s >= rpm_to_rad_s(d.rotating_rpm);
    let state = if c.hook_load_n - BLOCK_N <= d.slips_margin_n {
        OperatingState::InSlips
    } else if c.hole_depth_m - c.bit_depth_m <= d.on_bottom_m {
        if rotating {
            OperatingState::Drilling
        } else {
            OperatingState::Sliding
        }
    } else if bit_speed.abs() >= d.trip_m_s {
        if bit_speed > 0.0 {
            OperatingState::TrippingIn
        } else {
            OperatingState::TrippingOut
        }
    } else if rotating {
        OperatingState::RotatingOffBottom
    } else {
        OperatingState::OffBottomStill
    };
    let pumps = if c.flow_m3_s >= d.pumps_l_min * L_MIN {
        Pumps::On
    } else {
        Pumps::Off
    };
    (state, pumps)
}

/// The whole sequence at [`FS`], noise from `seed`.
pub fn sequence(d: &Definition, seed: u64) -> Vec<Sample> {
    sequence_with(d, seed, STRING_N)
}

/// The sequence with the buoyed string weight `string_n` (N) on the hook.
pub fn sequence_with(d: &Definition, seed: u64, string_n: f64) -> Vec<Sample> {
    let dt = 1.0 / FS;
    let mut noise = Noise::new(seed);
    let (mut bit, mut hole) = (HOLE0_M, HOLE0_M);
    let (mut v, mut rpm, mut flow, mut hook_frac, mut wob) = (0.0, RPM, FLOW_L_MIN, 1.0, WOB_N);
    let mut out = Vec::new();
    let mut t = 0.0;
    for s in SCRIPT {
        let n = (s.duration_s * FS).round() as usize;
        for _ in 0..n {
            t += dt;
            rpm = toward(rpm, s.rpm, 40.0 * dt);
            flow = toward(flow, s.flow_l_min, 1000.0 * dt);
            hook_frac = toward(hook_frac, if s.slips { 0.0 } else { 1.0 }, dt / 2.0);
            let on_bottom = bit >= hole;
            let mut speed;
            if hook_frac < 1.0 {
                // Slips set (or being set/released): the string does not move.
                v = 0.0;
                speed = 0.0;
            } else {
                v = toward(v, s.v, 0.5 * dt);
                speed = v;
            }
            if on_bottom && speed >= 0.0 {
                wob = toward(wob, s.wob_n, 30e3 * dt);
                let rop = 20.0 / 3600.0 * wob / WOB_N;
                hole += rop * dt;
                bit = hole;
                speed = rop;
                v = v.min(rop);
            } else {
                wob = 0.0;
                bit += speed * dt;
                if bit > hole {
                    speed -= (bit - hole) / dt;
                    bit = hole;
                }
            }
            let clean = Channels {
                bit_depth_m: bit,
                hole_depth_m: hole,
                hook_load_n: BLOCK_N + hook_frac * (string_n - wob),
                wob_n: wob,
                speed_rad_s: rpm_to_rad_s(rpm),
                flow_m3_s: flow * L_MIN,
            };
            let noisy = Channels {
                bit_depth_m: clean.bit_depth_m + 0.1 * noise.normal(),
                hole_depth_m: clean.hole_depth_m + 0.1 * noise.normal(),
                hook_load_n: clean.hook_load_n + 1e3 * noise.normal(),
                wob_n: (clean.wob_n + 1e3 * noise.normal()).max(0.0),
                speed_rad_s: clean.speed_rad_s * (1.0 + 0.005 * noise.normal()),
                flow_m3_s: clean.flow_m3_s * (1.0 + 0.01 * noise.normal()),
            };
            let (state, pumps) = label(d, &clean, speed);
            out.push(Sample {
                t,
                clean,
                noisy,
                bit_speed_m_s: speed,
                state,
                pumps,
                segment: s.name,
            });
        }
    }
    out
}

/// The truth transitions: (index of the first sample of the new label, the new label).
pub fn transitions<T: Copy + PartialEq>(labels: &[T]) -> Vec<(usize, T)> {
    labels
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] != w[1])
        .map(|(i, w)| (i + 1, w[1]))
        .collect()
}

/// A truth transition scored: (its sample, the new label, the delay to it, s, if within the bound).
pub type Delay<T> = (usize, T, Option<f64>);

/// Checks `got` against `want` per sample: the share right, and for each truth transition the
/// delay (s, from the transition to the first sample at or after it where `got` has the new
/// label; `None` if not within `max_s`); and the number of changes of `got`.
pub fn score<T: Copy + PartialEq>(
    want: &[T],
    got: &[T],
    max_s: f64,
) -> (f64, Vec<Delay<T>>, usize) {
    let right = want.iter().zip(got).filter(|(a, b)| a == b).count();
    let max = (max_s * FS).round() as usize;
    let delays = transitions(want)
        .into_iter()
        .map(|(i, s)| {
            let d = (i..(i + max + 1).min(got.len()))
                .find(|&j| got[j] == s)
                .map(|j| (j - i) as f64 / FS);
            (i, s, d)
        })
        .collect();
    let changes = transitions(got).len();
    (right as f64 / want.len() as f64, delays, changes)
}

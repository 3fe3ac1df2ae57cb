//! Bit-identity guard of the kernel's step: FNV-1a hashes of the bit patterns of every field of
//! every `Estimate` (all `f64_fields()`, health, sweeps, stuck, estimator flags) over a run, plus
//! every node's state at its end, for six cases that together reach every stage of `Twin::step`:
//! the paper case open loop and with the estimator fed measured torque and hook load, hostile
//! input (rejected and missing channels, a time glitch long enough to re-anchor the clock), and
//! an eccentric BHA thrown into the wall (live lateral DOFs, contact, the wall-friction scale)
//! with each solver.
//!
//! The expected hashes were recorded on commit 9939be0 (before the kernel's layout move of
//! issue 12, `kernel/src/twin.rs` as one file) with `cargo nextest run --cargo-profile
//! test-release -p drilltwin-kernel --test bit_identity --no-capture`; the layout move left all
//! six equal. A refactoring that is meant to change nothing must leave them equal; a change of
//! the physics or of the floating-point order of operations changes them, and then they must be
//! re-recorded on purpose (say so in the commit).
//!
//! Re-recorded once since: the three eccentric cases (live lateral DOFs), when the lateral
//! Newmark update became the generic `Newmark::update`. Its velocity `u̇ + a6 ü + a7 ü'` is
//! summed left to right like the scalar groups' (`(u̇ + a6 ü) + a7 ü'`); the hand-typed lateral
//! copy summed `u̇ + (a6 ü + a7 ü')`, one rounding apart. Before: eccentric_contact_direct
//! 0x55b0ec8248b85e33, eccentric_contact_node_iteration 0x99962e696e6adee4,
//! eccentric_frozen_force_bit 0x8ab353036810732c. The paper cases (lateral DOFs exactly zero)
//! did not change.
//!
//! Estimate fields appended after the recording (the top drive's, issue 15 item 2) are left out
//! of the hash ([`RECORDED_F64_FIELDS`]); with the kinematic top (the default) they are exact
//! copies of recorded fields, asserted by `kinematic_top_drive_fields`.
//!
//! Re-recorded again (branch rigday, issue 14 item 1): the WOB set-point now reaches the string
//! through the axial top feed (`kernel/src/feed.rs`: a rate-bounded two-stage low-pass moving
//! the top, stretch formulation) instead of a jump of the rock surface within one step
//! (PHYSICS-REVIEW §C1). With a constant set-point every increment of the feed is exactly zero,
//! so `paper_case_open_loop` did not change; nor did `eccentric_frozen_force_bit`, whose
//! applied-force bit (Option A) takes the set-point as the bit force with the top fixed, as
//! before (which also shows the stretch formulation exactly neutral while the top stands
//! still). The four rock-spring cases with measured hook load run the estimator's WOB offset,
//! which varies from step to step and now moves the feed: they changed, as they must. Before:
//! paper_case_with_estimator 0x7a53794e02407fba, paper_case_hostile_input 0x6a20d07a6b05ba5b,
//! eccentric_contact_direct 0x6ad50f89b90cf1d4, eccentric_contact_node_iteration
//! 0xd42b313079d35fb2.

use drilltwin_kernel::{Config, Estimate, SurfaceInput, Twin};
use drilltwin_shared::config::{Initial, Solver};
use drilltwin_shared::wire::Channels;

/// The `Estimate` f64 fields that existed when the hashes were recorded (up to
/// `wob_offset_n`); the top-drive fields appended by issue 15 item 2 are checked by
/// [`kinematic_top_drive_fields`] instead.
const RECORDED_F64_FIELDS: usize = 23;

/// 120 rpm in rad/s.
const OMEGA: f64 = 120.0 * core::f64::consts::PI / 30.0;
/// The paper's WOB set-point, N.
const WOB_N: f64 = 140e3;

/// 64-bit FNV-1a over 64-bit words.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.word(x.to_bits());
    }
    fn estimate(&mut self, e: &Estimate) {
        // The fields the hashes were recorded with; later fields are checked on their own
        // (`kinematic_top_drive_fields`), so that appending a field does not move the hashes.
        for x in &e.f64_fields()[..RECORDED_F64_FIELDS] {
            self.f(*x);
        }
        self.word(e.health.0 as u64);
        self.word(e.sweeps as u64);
        self.word(e.stuck as u64);
        self.word(e.estimator as u64);
    }
    fn nodes<const N: usize>(&mut self, t: &Twin<N>) {
        for s in t.nodes() {
            for x in [
                s.depth_m,
                s.u_m,
                s.u_dot_m_s,
                s.lateral_m[0],
                s.lateral_m[1],
                s.lateral_dot_m_s[0],
                s.lateral_dot_m_s[1],
                s.bending_rad[0],
                s.bending_rad[1],
                s.twist_rad,
                s.speed_rad_s,
                s.accel_rad_s2,
                s.contact_n,
            ] {
                self.f(x);
            }
        }
    }
}

/// Run `steps` steps with the inputs `input(k, previous estimate)` and hash everything.
fn run<const N: usize>(
    cfg: &Config,
    steps: u64,
    prepare: impl FnOnce(&mut Twin<N>),
    mut input: impl FnMut(u64, f64, &Estimate) -> SurfaceInput,
) -> (u64, Estimate) {
    let mut t = Box::new(Twin::<N>::new(cfg).expect("valid config"));
    prepare(&mut t);
    let dt = t.dt();
    let mut h = Fnv::new();
    let mut last = *t.estimate();
    h.estimate(&last);
    for k in 1..=steps {
        let inp = input(k, k as f64 * dt, &last);
        last = t.step(&inp);
        h.estimate(&last);
    }
    h.nodes(&t);
    (h.0, last)
}

/// Measured torque and hook load that differ from the twin's own (so the estimator works):
/// 8 % more torque with a 0.3 Hz fluctuation, 6 kN less hook load.
fn measured(k: u64, t: f64, prev: &Estimate, tool: bool) -> SurfaceInput {
    let mut i = SurfaceInput::new(t, OMEGA, WOB_N, tool);
    i.surface_torque_nm = 1.08 * prev.surface_torque_nm
        + 400.0 * libm::sin(2.0 * core::f64::consts::PI * 0.3 * t)
        + (k % 5) as f64;
    i.hook_load_n = prev.hook_load_n - 6e3;
    i.valid = Channels(Channels::MEASURED);
    i
}

fn check(name: &str, got: u64, expected: u64, last: &Estimate) {
    println!("{name}: {got:#018x}  (last estimate: {last:?})");
    assert_eq!(
        got, expected,
        "{name}: hash {got:#018x} differs from the recorded {expected:#018x}"
    );
}

/// The brief's reference: 2000 steps of `Config::paper(true)` at N = 32, constant input.
#[test]
fn paper_case_open_loop() {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = 32;
    let (h, last) = run::<32>(
        &cfg,
        2000,
        |_| {},
        |_, t, _| SurfaceInput::new(t, OMEGA, WOB_N, true),
    );
    assert!(last.stuck <= 1 && last.time_s > 1.99);
    check("paper_case_open_loop", h, 0xae29f6b200dd0687, &last);
}

/// The paper case with measured torque and hook load: the estimator's speed correction,
/// friction scale and WOB offset all act.
#[test]
fn paper_case_with_estimator() {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = 32;
    let (h, last) = run::<32>(&cfg, 2000, |_| {}, |k, t, prev| measured(k, t, prev, true));
    assert!(last.friction_scale != 1.0 && last.wob_offset_n != 0.0);
    check("paper_case_with_estimator", h, 0xe767094f6b0e7f1a, &last);
}

/// Hostile input: NaN and out-of-range values, missing channels, a bad tool code, and a time
/// stamp far in the future followed by 100 steps behind it (the clock re-anchors).
#[test]
fn paper_case_hostile_input() {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = 32;
    let (h, last) = run::<32>(
        &cfg,
        600,
        |_| {},
        |k, t, prev| {
            let mut i = measured(k, t, prev, k % 200 < 120);
            match k % 17 {
                1 => i.surface_speed_rad_s = f64::NAN,
                3 => i.wob_setpoint_n = -5.0,
                5 => i.surface_torque_nm = f64::INFINITY,
                7 => i.hook_load_n = 1e12,
                9 => i.tool_on = 7,
                11 => i.valid = Channels(Channels::SPEED | Channels::WOB),
                // (not during the glitch: a non-finite time restarts the re-anchoring count)
                13 if !(250..400).contains(&k) => i.time_s = f64::NAN,
                _ => {}
            }
            if k == 250 {
                i.time_s = 1e300;
            }
            i
        },
    );
    assert!(last.input_time_s < 1.0, "the clock re-anchored");
    check("paper_case_hostile_input", h, 0x3accebe5651bedce, &last);
}

/// The paper case with a 20 mm eccentric mass on every BHA section, started steady, the node at
/// the top of the BHA thrown 1 mm into the wall (live lateral DOFs, wall contact, the
/// wall-friction scale), measured torque and hook load.
fn eccentric(solver: Solver, dt_s: f64) -> Config {
    let mut c = Config::paper(true);
    c.sim.elements = 32;
    c.sim.dt_s = dt_s;
    c.sim.solver = solver;
    c.sim.initial = Initial::Steady;
    for s in c.string.sections.iter_mut() {
        if s.kind.is_bha() {
            s.eccentricity_mm = 20.0;
        }
    }
    c
}

fn throw_into_wall<const N: usize>(t: &mut Twin<N>) {
    let i = t.model().bha_top.expect("paper BHA");
    let r = t.model().wall[i].expect("wall").clearance + 1e-3;
    t.perturb_lateral(i, [r, 0.0], [0.5, 0.0]);
}

#[test]
fn eccentric_contact_direct() {
    let cfg = eccentric(Solver::Direct, 1e-3);
    let (h, last) = run::<32>(&cfg, 1500, throw_into_wall, |k, t, prev| {
        measured(k, t, prev, true)
    });
    check("eccentric_contact_direct", h, 0xef7e31530488cb44, &last);
}

#[test]
fn eccentric_contact_node_iteration() {
    let cfg = eccentric(Solver::NodeIteration, 1e-4);
    let (h, last) = run::<32>(&cfg, 1500, throw_into_wall, |k, t, prev| {
        measured(k, t, prev, true)
    });
    check(
        "eccentric_contact_node_iteration",
        h,
        0x1ae996ea9f6a8ea9,
        &last,
    );
}

/// The frozen geometric stiffness and the force-controlled bit with the static WOB in the
/// torque (other branches of assembly and of the bit solve), eccentric, direct solver.
#[test]
fn eccentric_frozen_force_bit() {
    let mut cfg = eccentric(Solver::Direct, 1e-3);
    cfg.sim.geometric_update = drilltwin_shared::config::GeometricUpdate::Frozen;
    cfg.bit_rock.axial_model = drilltwin_shared::config::BitAxial::Force;
    cfg.bit_rock.dynamic_wob_in_torque = false;
    let (h, last) = run::<32>(&cfg, 1000, throw_into_wall, |k, t, prev| {
        measured(k, t, prev, false)
    });
    check("eccentric_frozen_force_bit", h, 0xc35a4578858ca77a, &last);
}

/// With the kinematic top (the default) the top-drive fields appended to the estimate are the
/// twin's top speed (measured + correction) and its surface torque, bit for bit, every step.
#[test]
fn kinematic_top_drive_fields() {
    let mut cfg = Config::paper(true);
    cfg.sim.elements = 32;
    cfg.sim.initial = Initial::Steady;
    let mut t = Box::new(Twin::<32>::new(&cfg).expect("valid config"));
    let dt = t.dt();
    let mut last = *t.estimate();
    for k in 1..=500u64 {
        let inp = measured(k, k as f64 * dt, &last, true);
        last = t.step(&inp);
        assert_eq!(
            last.top_drive_speed_rad_s.to_bits(),
            (last.surface_speed_rad_s + last.speed_correction_rad_s).to_bits(),
            "step {k}"
        );
        assert_eq!(
            last.top_drive_torque_nm.to_bits(),
            last.surface_torque_nm.to_bits(),
            "step {k}"
        );
    }
    assert!(t.top_drive().is_none());
}

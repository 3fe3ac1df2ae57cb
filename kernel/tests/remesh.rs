//! The string re-meshed at connections (issue 14 item 3; `kernel/src/twin/remesh.rs`): a
//! scripted rig sequence at 100 Hz — drill, pick up, tag bottom, then three connections (pick
//! up, stop, pumps off, slips, the block up a stand empty, out of the slips, circulate, tag,
//! drill) and a trip stand pulled and laid down — fed to the paper twin (32 elements, 1 ms,
//! estimator on, each sample held for ten steps). Every rig channel a rig derives from the
//! block: the tally less the block height is the bit depth (held in the slips), its running
//! maximum the hole depth, the hook load the block plus the string's buoyed weight less the WOB.
//!
//! Shown: the twin re-meshes once per slips period, at its end, to the tally (to 0.1 m), four
//! times (three stands added, one laid down); the bit keeps its clearance above the rock across
//! the re-mesh (to 2 mm) and after each connection meets the rock at the same measured gap as
//! before the first (to 0.1 m: the hole bottom tracked through the connections); the learned
//! friction scale and WOB offset are equal before and after; no state recovery. A length beyond
//! the configured maximum is refused and flagged until a slips period ends with one the twin
//! takes; refused lengths leave the twin unchanged; without a block position nothing re-meshes.

use drilltwin_kernel::twin::RemeshError;
use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::config::{Initial, SectionKind};
use drilltwin_shared::units::{L_MIN, rpm_to_rad_s};
use drilltwin_shared::wire::{Channels, OperatingState};

const N: usize = 32;
const FS: f64 = 100.0;
const STEPS_PER_SAMPLE: usize = 10;
const BLOCK_N: f64 = 350e3;
const WOB_N: f64 = 150e3;
const RPM: f64 = 120.0;
const FLOW_L_MIN: f64 = 2500.0;
const STAND_M: f64 = 28.5;
/// The measured hook load reads this much below the twin's (the estimator learns a WOB offset).
const HOOK_BIAS_N: f64 = -10e3;

fn config() -> Config {
    let mut c = Config::paper(false);
    c.sim.elements = N as u32;
    c.sim.initial = Initial::Steady;
    c.estimator.enabled = true;
    c.rig.block_weight_kn = BLOCK_N / 1e3;
    c.operation.wob_kn = WOB_N / 1e3;
    c.operation.surface_rpm = RPM;
    c
}

/// Buoyed weight per metre of the top (pipe) section, N/m: k_b ρ g A.
fn pipe_weight_n_m(c: &Config) -> f64 {
    let s = &c.string.sections[0];
    let a = core::f64::consts::PI / 4.0 * ((s.od_mm / 1e3).powi(2) - (s.id_mm / 1e3).powi(2));
    let rho = c.material.density_kg_m3;
    let k_b = 1.0 - c.well.mud_density_g_cm3 * 1e3 / rho;
    k_b * rho * drilltwin_shared::units::G_STANDARD * a
}

/// xorshift64* with Box–Muller normals: deterministic noise.
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

/// One sample: the input and what the script knows.
#[derive(Clone, Copy)]
struct Sample {
    input: SurfaceInput,
    /// Noise-free measured gap, hole − bit depth, m.
    gap_m: f64,
    /// The tally, m.
    tally_m: f64,
    /// In a drilling phase (on bottom, WOB fed).
    drilling: bool,
}

/// The rig as scripted (noise-free state, noisy channels).
struct Rig {
    t: f64,
    tally: f64,
    block: f64,
    hole: f64,
    frozen_bit: Option<f64>,
    hook_frac: f64,
    wob: f64,
    rpm: f64,
    flow: f64,
    string0_n: f64,
    length0_m: f64,
    q_n_m: f64,
    torque_nm: f64,
    block_valid: bool,
    noise: Noise,
    out: Vec<Sample>,
}

fn toward(x: f64, target: f64, max_step: f64) -> f64 {
    x + (target - x).clamp(-max_step, max_step)
}

impl Rig {
    fn bit(&self) -> f64 {
        self.frozen_bit.unwrap_or(self.tally - self.block)
    }

    fn push(&mut self, drilling: bool) {
        let dt = 1.0 / FS;
        self.t += dt;
        let bit = self.bit();
        self.hole = self.hole.max(bit);
        let string = self.string0_n + self.q_n_m * (self.tally - self.length0_m);
        let nz = &mut self.noise;
        let hook = BLOCK_N + self.hook_frac * (string - self.wob + HOOK_BIAS_N) + 1e3 * nz.normal();
        let mut i = SurfaceInput::new(
            self.t,
            rpm_to_rad_s(self.rpm) * (1.0 + 0.005 * nz.normal()),
            (self.wob + 1e3 * nz.normal()).max(0.0),
            false,
        );
        i.surface_torque_nm = self.torque_nm + 200.0 * nz.normal();
        i.hook_load_n = hook;
        i.bit_depth_m = bit + 0.01 * nz.normal();
        i.hole_depth_m = self.hole;
        i.block_position_m = self.block + 0.01 * nz.normal();
        i.flow_in_m3_s = self.flow * L_MIN * (1.0 + 0.01 * nz.normal());
        let mut valid = Channels::SPEED
            | Channels::WOB
            | Channels::TORQUE
            | Channels::HOOK_LOAD
            | Channels::DEPTH
            | Channels::HOLE_DEPTH
            | Channels::FLOW;
        if self.block_valid {
            valid |= Channels::BLOCK_POSITION;
        }
        i.valid = Channels(valid);
        self.out.push(Sample {
            input: i,
            gap_m: self.hole - bit,
            tally_m: self.tally,
            drilling,
        });
    }

    /// Hold for `s` seconds, ramping speed and flow to the targets.
    fn wait(&mut self, s: f64, rpm: f64, flow: f64) {
        let dt = 1.0 / FS;
        for _ in 0..(s * FS).round() as usize {
            self.rpm = toward(self.rpm, rpm, 40.0 * dt);
            self.flow = toward(self.flow, flow, 1000.0 * dt);
            self.push(false);
        }
    }

    /// Drill for `s` seconds at 20 m/h (the block down with the bit; the WOB at its set-point).
    fn drill(&mut self, s: f64) {
        let dt = 1.0 / FS;
        for _ in 0..(s * FS).round() as usize {
            self.wob = toward(self.wob, WOB_N, 30e3 * dt);
            self.block -= 20.0 / 3600.0 * dt;
            self.push(true);
        }
    }

    /// Move the block by `dist` m (+ up) at `v` m/s with the string on the hook; the surface WOB
    /// follows the measured gap (gone over the first metre).
    fn move_block(&mut self, dist: f64, v: f64) {
        let dt = 1.0 / FS;
        let n = (dist.abs() / v * FS).round() as usize;
        for _ in 0..n {
            self.block += dist.signum() * v * dt;
            self.wob = (WOB_N * (1.0 - (self.hole - self.bit()))).clamp(0.0, WOB_N);
            self.push(false);
        }
    }

    /// Lower the block at `v` m/s until the measured bit depth is back at the hole depth.
    fn tag(&mut self, v: f64) {
        let dt = 1.0 / FS;
        while self.bit() < self.hole {
            self.block -= v * dt;
            self.wob = (WOB_N * (1.0 - (self.hole - self.bit()))).clamp(0.0, WOB_N);
            self.push(false);
        }
    }

    /// The slips: the string's weight off the hook (2 s), the block moves `block_m` (+ up) empty
    /// over 20 s while the tally changes by `tally_m`, 5 s still, the string picked up (2 s).
    fn slips(&mut self, tally_m: f64, block_m: f64) {
        let dt = 1.0 / FS;
        self.frozen_bit = Some(self.bit());
        for _ in 0..300 {
            self.hook_frac = toward(self.hook_frac, 0.0, dt / 2.0);
            self.push(false);
        }
        self.tally += tally_m;
        for _ in 0..2000 {
            self.block += block_m / 2000.0;
            self.push(false);
        }
        for _ in 0..500 {
            self.push(false);
        }
        while self.hook_frac < 1.0 {
            self.hook_frac = toward(self.hook_frac, 1.0, dt / 2.0);
            self.push(false);
        }
        assert!((self.frozen_bit.unwrap() - (self.tally - self.block)).abs() < 1e-6);
        self.frozen_bit = None;
    }

    /// Pick up 2 m off bottom, stop rotating and the pumps.
    fn pick_up_and_stop(&mut self) {
        self.move_block(2.0, 0.1);
        self.wait(5.0, 0.0, FLOW_L_MIN);
        self.wait(5.0, 0.0, 0.0);
    }

    /// Pumps and rotation on, then tag bottom at 0.05 m/s and drill 30 s.
    fn circulate_tag_and_drill(&mut self) {
        self.wait(5.0, 0.0, FLOW_L_MIN);
        self.wait(10.0, RPM, FLOW_L_MIN);
        self.tag(0.05);
        self.drill(30.0);
    }
}

/// The script: drill, pick up and tag (the reference contact), then `connections` connections
/// and, with `trip`, a stand pulled and laid down.
fn script(c: &Config, connections: usize, trip: bool, block_valid: bool) -> Vec<Sample> {
    let twin = Twin::<N>::new(c).expect("valid");
    let string0_n = twin.estimate().hook_load_n + WOB_N;
    let length0_m = c.string_length_m();
    let block = 5.0;
    let mut r = Rig {
        t: 0.0,
        tally: length0_m,
        block,
        hole: length0_m - block,
        frozen_bit: None,
        hook_frac: 1.0,
        wob: WOB_N,
        rpm: RPM,
        flow: FLOW_L_MIN,
        string0_n,
        length0_m,
        q_n_m: pipe_weight_n_m(c),
        // 15 % above the twin's own surface torque: the friction scale adapts while drilling.
        torque_nm: 1.15 * twin.estimate().surface_torque_nm,
        block_valid,
        noise: Noise(0x9e37_79b9_7f4a_7c15),
        out: Vec::new(),
    };
    r.drill(30.0);
    r.move_block(2.0, 0.1);
    r.wait(10.0, RPM, FLOW_L_MIN);
    r.tag(0.05);
    r.drill(30.0);
    for _ in 0..connections {
        r.pick_up_and_stop();
        r.slips(STAND_M, STAND_M);
        r.wait(5.0, 0.0, 0.0);
        r.circulate_tag_and_drill();
    }
    if trip {
        r.pick_up_and_stop();
        r.move_block(STAND_M, 0.5);
        r.slips(-STAND_M, -STAND_M);
        r.wait(10.0, 0.0, 0.0);
    }
    r.out
}

/// What each step gave: the estimate and the twin's string, clearance and axial feed.
struct Step {
    sample: usize,
    est: Estimate,
    length_m: f64,
    remeshes: u32,
    clearance_m: f64,
    feed_wob_n: f64,
    compliance_m_n: f64,
}

fn run(c: &Config, seq: &[Sample]) -> Vec<Step> {
    let mut twin = Twin::<N>::new(c).expect("valid");
    let dt = twin.dt();
    let mut out = Vec::with_capacity(seq.len() * STEPS_PER_SAMPLE);
    let mut k = 0u64;
    for (j, s) in seq.iter().enumerate() {
        for _ in 0..STEPS_PER_SAMPLE {
            k += 1;
            let mut i = s.input;
            i.time_s = k as f64 * dt;
            let est = twin.step(&i);
            out.push(Step {
                sample: j,
                est,
                length_m: twin.string_length_m(),
                remeshes: twin.remeshes(),
                clearance_m: twin.bit_clearance_m(),
                feed_wob_n: twin.axial_top().0,
                compliance_m_n: twin.axial_compliance_m_n(),
            });
        }
    }
    out
}

/// The first step at or after `from` where the bit touches the rock after being off it.
fn first_contact(steps: &[Step], from: usize) -> Option<usize> {
    let off = (from..steps.len()).find(|&k| steps[k].est.bit_force_n <= 0.0)?;
    (off..steps.len()).find(|&k| steps[k].est.bit_force_n > 0.0)
}

#[test]
fn the_string_is_re_meshed_at_every_connection() {
    let c = config();
    let seq = script(&c, 3, true, true);
    let steps = run(&c, &seq);
    let l0 = c.string_length_m();

    assert!(
        steps
            .iter()
            .all(|s| !s.est.health.has(Health::STATE_RECOVERED)
                && !s.est.health.has(Health::STRING_LENGTH_REFUSED)
                && s.est.f64_fields().iter().all(|x| x.is_finite())),
        "a recovery, a refusal or a non-finite estimate"
    );
    // Where the twin re-meshed: once per slips period, on the step the state left the slips.
    let at: Vec<usize> = (1..steps.len())
        .filter(|&k| steps[k].remeshes != steps[k - 1].remeshes)
        .collect();
    assert_eq!(at.len(), 4, "three connections and a trip stand: {at:?}");
    assert_eq!(steps.last().unwrap().remeshes, 4);
    let want = [
        l0 + STAND_M,
        l0 + 2.0 * STAND_M,
        l0 + 3.0 * STAND_M,
        l0 + 2.0 * STAND_M,
    ];
    for (n, &k) in at.iter().enumerate() {
        let (before, after) = (&steps[k - 1], &steps[k]);
        assert_eq!(
            OperatingState::from_code(before.est.operating_state),
            OperatingState::InSlips
        );
        assert_ne!(
            OperatingState::from_code(after.est.operating_state),
            OperatingState::InSlips
        );
        // The tally, to 0.1 m.
        let tally = seq[after.sample].tally_m;
        assert_eq!(tally, want[n]);
        println!(
            "re-mesh {n} at t = {:.2} s: {:.3} m → {:.3} m (tally {tally} m); clearance {:.4} → {:.4} m",
            after.est.time_s,
            before.length_m,
            after.length_m,
            before.clearance_m,
            after.clearance_m
        );
        assert!(
            (after.length_m - tally).abs() <= 0.1,
            "{} vs {tally}",
            after.length_m
        );
        // The bit's clearance above the rock as the feed stood for it (−W_feed·C) is kept.
        let static_before = -before.feed_wob_n * before.compliance_m_n;
        assert!(
            (after.clearance_m - static_before).abs() < 2e-3,
            "clearance {} vs {static_before}",
            after.clearance_m
        );
        assert!(
            static_before > 0.5,
            "off bottom in the slips: {static_before}"
        );
        // The learned scales carried across: equal, and learned (not the configured ones).
        assert_eq!(before.est.friction_scale, after.est.friction_scale);
        assert_eq!(before.est.wob_offset_n, after.est.wob_offset_n);
        assert!(
            (after.est.friction_scale - 1.0).abs() > 0.01,
            "{}",
            after.est.friction_scale
        );
        assert!(after.est.wob_offset_n > 5e3, "{}", after.est.wob_offset_n);
    }
    // The hole bottom tracked: after each connection the bit meets the rock at the measured gap
    // it met it at before the first (the stretch the pick-up released), to 0.1 m.
    let reference = first_contact(&steps, 0).expect("the first tag");
    let g_ref = seq[steps[reference].sample].gap_m;
    assert!(
        g_ref > 0.5 && g_ref < 2.0,
        "reference contact at gap {g_ref} m"
    );
    for &k in &at[..3] {
        let hit = first_contact(&steps, k).expect("a tag after the connection");
        let g = seq[steps[hit].sample].gap_m;
        println!("contact after re-mesh at the measured gap {g:.3} m (before: {g_ref:.3} m)");
        assert!((g - g_ref).abs() <= 0.1, "{g} vs {g_ref}");
        // The WOB offset at the end of the drilling after the connection: what it was at the
        // end of the drilling before (means over the last 5 s) (`the_wob_offset_is_carried_to_the_longer_string` shows the
        // carry itself, without the tag's transient).
        let last_before = (0..k)
            .rev()
            .find(|&j| seq[steps[j].sample].drilling)
            .unwrap();
        let drilled = |j: &usize| seq[steps[*j].sample].drilling;
        let start = (hit..steps.len()).find(drilled).unwrap();
        let last_after = (start..steps.len()).take_while(drilled).last().unwrap();
        // Means over the last 5 s (the offset reads the noisy WOB channel, 1 kN RMS, each step).
        let mean = |last: usize| {
            let w = &steps[last + 1 - 5000..=last];
            w.iter().map(|s| s.est.wob_offset_n).sum::<f64>() / w.len() as f64
        };
        let d = mean(last_after) - mean(last_before);
        println!("WOB offset at the end of the next stand's drilling: {d:+.0} N");
        assert!(d.abs() < 1e3, "{d}");
    }
    // In the slips the hook carries none of the string.
    assert!(
        steps
            .iter()
            .filter(|s| s.est.operating_state == OperatingState::InSlips.code())
            .all(|s| s.est.hook_load_n == 0.0)
    );
}

#[test]
fn a_length_beyond_the_maximum_is_refused_and_flagged_until_one_is_taken() {
    let mut c = config();
    c.rig.max_string_length_ratio = 1.001;
    let seq = script(&c, 1, true, true);
    let steps = run(&c, &seq);
    assert!(steps.iter().all(|s| s.remeshes == 0));
    let l0 = steps[0].length_m;
    assert!(steps.iter().all(|s| s.length_m == l0));
    let flagged: Vec<bool> = steps
        .iter()
        .map(|s| s.est.health.has(Health::STRING_LENGTH_REFUSED))
        .collect();
    // Set from the end of the connection's slips period to the end of the trip's (which lays
    // the stand down again: the tally is the twin's length), and never before or after.
    let on = flagged.iter().position(|&f| f).expect("flagged");
    let off = on + flagged[on..].iter().position(|&f| !f).expect("cleared");
    assert!(flagged[off..].iter().all(|&f| !f));
    for k in [on, off] {
        assert_eq!(
            steps[k - 1].est.operating_state,
            OperatingState::InSlips.code(),
            "step {k}"
        );
    }
    assert!(
        steps
            .iter()
            .all(|s| !s.est.health.has(Health::STATE_RECOVERED))
    );
}

#[test]
fn without_a_block_position_nothing_is_re_meshed() {
    let c = config();
    let seq = script(&c, 1, false, false);
    let steps = run(&c, &seq);
    assert!(
        steps
            .iter()
            .any(|s| s.est.operating_state == OperatingState::InSlips.code())
    );
    assert!(
        steps
            .iter()
            .all(|s| s.remeshes == 0 && !s.est.health.has(Health::STRING_LENGTH_REFUSED))
    );
}

#[test]
fn refused_lengths_leave_the_twin_unchanged() {
    let c = config();
    let mut twin = Twin::<N>::new(&c).expect("valid");
    for _ in 0..100 {
        let i = SurfaceInput::new(twin.time() + twin.dt(), 12.0, WOB_N, false);
        twin.step(&i);
    }
    let before = twin.clone();
    println!(
        "Twin<{N}>: {} bytes, of which the configuration copy {} bytes",
        Twin::<N>::size_bytes(),
        core::mem::size_of::<Config>()
    );
    let l0 = c.string_length_m();
    let bha: f64 = c.string.sections[1..].iter().map(|s| s.length_m).sum();
    assert_eq!(twin.remesh(f64::NAN), Err(RemeshError::NotFinite));
    assert!(matches!(
        twin.remesh(bha + 1.0),
        Err(RemeshError::TooShort { min_m, .. }) if min_m > bha + 1.0
    ));
    assert!(matches!(
        twin.remesh(-5.0),
        Err(RemeshError::TooShort { .. })
    ));
    assert!(matches!(
        twin.remesh(1.3 * l0),
        Err(RemeshError::TooLong { max_m, .. }) if (max_m - 1.25 * l0).abs() < 1e-9
    ));
    assert!(matches!(
        twin.remesh(f64::INFINITY),
        Err(RemeshError::NotFinite)
    ));
    // (Debug, not ==: the twin holds NaN for channels never seen.)
    assert_eq!(
        format!("{twin:?}"),
        format!("{before:?}"),
        "a refused re-mesh changed the twin"
    );
    // A hole section the longer string cannot pass: refused by the configuration's check.
    use drilltwin_shared::config::{HoleKind, HoleSection};
    let mut narrow = c.clone();
    for (kind, bottom_md_m, inner_diameter_mm) in [
        (HoleKind::Casing, l0 + 5.0, 340.0),
        (HoleKind::OpenHole, l0 + 200.0, 300.0),
    ] {
        let _ = narrow.well.hole.push(HoleSection {
            kind,
            bottom_md_m,
            inner_diameter_mm,
            friction: None,
        });
    }
    let mut t = Twin::<N>::new(&narrow).expect("valid: the string ends above the narrow hole");
    let copy = t.clone();
    assert!(matches!(
        t.remesh(l0 + STAND_M),
        Err(RemeshError::Config(_))
    ));
    assert_eq!(format!("{t:?}"), format!("{copy:?}"));
    // Top section not drill pipe.
    let mut hw = c.clone();
    hw.string.sections[0].kind = SectionKind::Hwdp;
    let mut t = Twin::<N>::new(&hw).expect("valid");
    assert_eq!(t.remesh(l0 + STAND_M), Err(RemeshError::TopNotPipe));

    // Taken: only the pipe elements change; back to the configured length, the model's again.
    let model0 = twin.model().clone();
    twin.remesh(l0 + STAND_M).expect("a stand longer");
    assert_eq!(twin.remeshes(), 1);
    assert!((twin.string_length_m() - (l0 + STAND_M)).abs() < 1e-9);
    let pipe = model0.mesh.counts[0] as usize;
    for e in 0..N {
        let (a, b) = (&model0.elem[e], &twin.model().elem[e]);
        if e < pipe {
            assert!((b.length - (a.length + STAND_M / pipe as f64)).abs() < 1e-9);
        } else {
            assert_eq!(a, b, "BHA element {e} changed");
        }
    }
    twin.remesh(l0).expect("back");
    for e in 0..N {
        assert!((twin.model().elem[e].length - model0.elem[e].length).abs() < 1e-9);
    }
}

/// The WOB offset learned on the hook load is carried to the longer string: re-meshed while
/// drilling (a stand longer, the measured hook load heavier by its weight from then on), the
/// offset stays where it was — the estimator's hook-load low-pass shifted by the weight change.
/// Without the shift it would read the stand's weight (≈ 6.6 kN) off and take τ_W to return.
#[test]
fn the_wob_offset_is_carried_to_the_longer_string() {
    let c = config();
    let mut twin = Twin::<N>::new(&c).expect("valid");
    let hook0 = twin.estimate().hook_load_n;
    let stand_n = pipe_weight_n_m(&c) * STAND_M;
    let mut noise = Noise(7);
    let mut step = |twin: &mut Twin<N>, extra_n: f64| {
        let mut i = SurfaceInput::new(twin.time() + twin.dt(), rpm_to_rad_s(RPM), WOB_N, false);
        i.hook_load_n = BLOCK_N + hook0 + HOOK_BIAS_N + extra_n + 1e3 * noise.normal();
        i.valid = Channels(Channels::SPEED | Channels::WOB | Channels::HOOK_LOAD);
        twin.step(&i)
    };
    for _ in 0..60_000 {
        step(&mut twin, 0.0);
    }
    let before = twin.estimate().wob_offset_n;
    assert!((before + HOOK_BIAS_N).abs() < 1e3, "learned {before}");
    let scale = twin.estimate().friction_scale;
    twin.remesh(c.string_length_m() + STAND_M)
        .expect("a stand longer");
    assert_eq!(twin.estimate().wob_offset_n, before);
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        let e = step(&mut twin, stand_n);
        worst = worst.max((e.wob_offset_n - before).abs());
        assert!(!e.health.has(Health::STATE_RECOVERED));
    }
    println!("WOB offset within {worst:.0} N of {before:.0} N over 5 s on the longer string");
    assert!(worst < 1e3, "{worst}");
    assert_eq!(twin.estimate().friction_scale, scale);
}

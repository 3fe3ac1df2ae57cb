//! The top drive as a machine (issue 15 item 2; `kernel/src/top_drive.rs`, `twin/drive.rs`):
//! the PI's closed loop against its closed form on a rigid load, the twin's drive on the paper
//! string (stiff PI against soft torque), the motor torque's J_TD·θ̈, the set-point channel's
//! absence and bad values (held and flagged, never a panic), and holding the top.

use core::f64::consts::PI;

use drilltwin_kernel::top_drive::{Drive, DriveParams};
use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::config::{Initial, SpeedController, TopDriveMode};
use drilltwin_shared::wire::Channels;

const OMEGA: f64 = 120.0 * PI / 30.0;

/// Closed-form step response of the PI speed loop on a rigid load of inertia J (no load torque):
/// `J ω̇ = K_p e + K_i ∫e`, e = Ω − ω, gives E(s)/Ω = s/(s² + 2ζω_n s + ω_n²) per unit step,
/// ω_n = √(K_i/J), ζ = K_p/(2√(J K_i)); underdamped:
/// `ω/Ω = 1 − e^{−σt} (cos ω_d t − (σ/ω_d) sin ω_d t)`, σ = ζω_n, ω_d = ω_n√(1 − ζ²).
fn closed_form(j: f64, kp: f64, ki: f64, t: f64) -> f64 {
    let wn = (ki / j).sqrt();
    let zeta = kp / (2.0 * (j * ki).sqrt());
    let (s, wd) = (zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
    1.0 - (-s * t).exp() * ((wd * t).cos() - s / wd * (wd * t).sin())
}

/// (10–90 % rise time, peak overshoot) of a sampled unit step response.
fn rise_and_overshoot(y: &[(f64, f64)]) -> (f64, f64) {
    let t10 = y.iter().find(|p| p.1 >= 0.1).map(|p| p.0).unwrap();
    let t90 = y.iter().find(|p| p.1 >= 0.9).map(|p| p.0).unwrap();
    let peak = y.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    (t90 - t10, peak - 1.0)
}

/// A set-point step on a rigid string (the drive's inertia plus a rigid string's, no load
/// torque): rise time and overshoot of the backward-Euler drive agree with the closed form to
/// the integrator's first-order error (ω_n·Δt ≈ 0.3 %).
#[test]
fn pi_step_on_a_rigid_string_matches_the_closed_form() {
    let dt = 1e-3;
    let j_string = 250.0; // a rigid string's polar inertia, kg·m²
    let p = DriveParams {
        inertia_kg_m2: 1000.0,
        kp: 2000.0,
        ki: 12_000.0,
        max_torque_nm: 1e9,
        max_speed_rad_s: 100.0,
        dt,
    };
    let j = p.inertia_kg_m2 + j_string;
    let mut d = Drive::default();
    let (mut sim, mut exact) = (Vec::new(), Vec::new());
    for k in 1..=10_000 {
        let t = k as f64 * dt;
        let w = d.step(&p, OMEGA, 0.0, 0.0, j_string);
        sim.push((t, w / OMEGA));
        exact.push((t, closed_form(j, p.kp, p.ki, t)));
    }
    let (rs, os) = rise_and_overshoot(&sim);
    let (re, oe) = rise_and_overshoot(&exact);
    println!("rise {rs:.4} s (closed form {re:.4}), overshoot {os:.4} ({oe:.4})");
    assert!(oe > 0.2, "an underdamped case: overshoot {oe}");
    assert!((rs - re).abs() < 0.01 * re, "rise {rs} vs {re}");
    assert!((os - oe).abs() < 0.01 * oe, "overshoot {os} vs {oe}");
    // Settling on the set-point (integral action): the envelope e^{−σt} is 3.4e-4 at 10 s.
    assert!((sim.last().unwrap().1 - 1.0).abs() < 1e-3);
}

fn machine(controller: SpeedController) -> Config {
    let mut cfg = Config::paper(false);
    cfg.sim.elements = 32;
    cfg.sim.initial = Initial::Steady;
    cfg.estimator.enabled = false;
    cfg.top_drive.mode = TopDriveMode::Machine;
    cfg.top_drive.controller = controller;
    cfg
}

/// The set-point channel at 120 rpm (the measured speed is what the rig would see; here the
/// set-point, which the machine mode does not impose).
fn setpoint_input(t: f64) -> SurfaceInput {
    let mut i = SurfaceInput::new(t, OMEGA, 140e3, false);
    i.speed_setpoint_rad_s = OMEGA;
    i.valid = Channels(i.valid.0 | Channels::SPEED_SETPOINT);
    i
}

struct Stats {
    stuck_fraction: f64,
    bit_rpm: (f64, f64),
    top_rpm: (f64, f64),
    /// Bit-rpm range (max − min) over 30–40 s and over 50–60 s.
    early_late_range: (f64, f64),
    /// max |T_m − (T_s + J_eff·θ̈)| over the run, N·m, and the range of T_s.
    balance_error_nm: f64,
    torque_range_nm: f64,
}

fn run_60s(cfg: &Config) -> Stats {
    let mut t = Box::new(Twin::<32>::new(cfg).unwrap());
    let dt = t.dt();
    let (j, j_extra) = {
        let (p, _) = t.top_drive().unwrap();
        let e0 = &t.model().elem[0];
        (p.inertia_kg_m2, e0.rho_j * e0.length / 3.0)
    };
    let (mut stuck, mut n) = (0u32, 0u32);
    let (mut bmin, mut bmax, mut tmin, mut tmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let (mut err, mut smin, mut smax) = (0.0f64, f64::MAX, f64::MIN);
    let mut windows = [(f64::MAX, f64::MIN); 2];
    let steps = (60.0 / dt) as u64;
    for k in 1..=steps {
        let e: Estimate = t.step(&setpoint_input(k as f64 * dt));
        assert!(e.f64_fields().iter().all(|x| x.is_finite()), "step {k}");
        let (_, d) = t.top_drive().unwrap();
        err = err.max(
            (e.top_drive_torque_nm - e.surface_torque_nm - (j + j_extra) * d.accel_rad_s2()).abs(),
        );
        smin = smin.min(e.surface_torque_nm);
        smax = smax.max(e.surface_torque_nm);
        if e.time_s >= 30.0 {
            n += 1;
            stuck += u32::from(e.stuck);
            let b = e.bit_speed_rad_s * 30.0 / PI;
            let w = e.top_drive_speed_rad_s * 30.0 / PI;
            bmin = bmin.min(b);
            bmax = bmax.max(b);
            tmin = tmin.min(w);
            tmax = tmax.max(w);
            let win = if e.time_s < 40.0 {
                Some(0)
            } else if e.time_s >= 50.0 {
                Some(1)
            } else {
                None
            };
            if let Some(i) = win {
                windows[i] = (windows[i].0.min(b), windows[i].1.max(b));
            }
        }
    }
    Stats {
        stuck_fraction: f64::from(stuck) / f64::from(n),
        bit_rpm: (bmin, bmax),
        top_rpm: (tmin, tmax),
        early_late_range: (windows[0].1 - windows[0].0, windows[1].1 - windows[1].0),
        balance_error_nm: err,
        torque_range_nm: smax - smin,
    }
}

/// On the paper string (conventional BHA, 140 kN, from rest to a 120 rpm set-point), the stiff PI drive
/// (2 Hz speed loop) behaves like the kinematic top: the string sticks and slips, the quill
/// speed stays near the set-point. Soft torque (K_p = Z of the drill pipe, K_i = J·(2π·0.1 Hz)²)
/// absorbs the torsional wave at the top: no stick over 30–60 s and the oscillation decays
/// (the bit-rpm range over 50–60 s less than half that over 30–40 s) while the quill itself
/// moves. The same contrast the
/// truth crate shows with its own top drive (truth/README: stiff 12 % stick, soft 117–122 rpm).
#[test]
fn stiff_pi_sticks_and_soft_torque_cures_on_the_paper_string() {
    // From rest (the steady state is an exact, if unstable, equilibrium).
    let from_rest = |c| {
        let mut cfg = machine(c);
        cfg.sim.initial = Initial::Rest;
        cfg
    };
    let stiff = run_60s(&from_rest(SpeedController::Pi));
    let soft = run_60s(&from_rest(SpeedController::SoftTorque));
    for (name, s) in [("stiff", &stiff), ("soft", &soft)] {
        println!(
            "{name}: stuck {:.3}, bit {:.1}…{:.1} rpm (range 30–40 s {:.1}, 50–60 s {:.1}), quill {:.1}…{:.1} rpm, |T_m − T_s − J·θ̈| ≤ {:.1} N·m (T_s range {:.0} N·m)",
            s.stuck_fraction,
            s.bit_rpm.0,
            s.bit_rpm.1,
            s.early_late_range.0,
            s.early_late_range.1,
            s.top_rpm.0,
            s.top_rpm.1,
            s.balance_error_nm,
            s.torque_range_nm
        );
    }
    assert!(
        stiff.stuck_fraction > 0.05,
        "stiff PI: {}",
        stiff.stuck_fraction
    );
    assert!(
        stiff.bit_rpm.1 > 200.0,
        "stiff PI slip peak {}",
        stiff.bit_rpm.1
    );
    assert!(
        stiff.top_rpm.0 > 110.0 && stiff.top_rpm.1 < 130.0,
        "stiff quill {:?}",
        stiff.top_rpm
    );
    assert_eq!(soft.stuck_fraction, 0.0);
    // The oscillation decays under soft torque (and does not under the stiff PI).
    assert!(
        soft.early_late_range.1 < 0.5 * soft.early_late_range.0,
        "soft: {:?}",
        soft.early_late_range
    );
    assert!(stiff.early_late_range.1 > 0.8 * stiff.early_late_range.0);
    // The motor torque is the string's plus the drive's inertial torque; what the staggered
    // coupling leaves is the first node's motion over one step, small against the torque swing.
    for s in [&stiff, &soft] {
        assert!(
            s.balance_error_nm < 0.02 * s.torque_range_nm.max(1e3),
            "balance {} vs range {}",
            s.balance_error_nm,
            s.torque_range_nm
        );
    }
}

/// Without the set-point channel the measured speed is the set-point (flagged every step); a
/// present but bad set-point (NaN, ∞, negative, above the speed limit) is rejected and the last
/// good one held, flagged INPUT_REJECTED; the twin stays finite.
#[test]
fn set_point_missing_or_bad_is_held_and_flagged() {
    let mut t = Box::new(Twin::<32>::new(&machine(SpeedController::Pi)).unwrap());
    let dt = t.dt();
    let e = t.step(&SurfaceInput::new(dt, OMEGA, 140e3, false));
    assert!(e.health.has(Health::DRIVE_INPUT_MISSING));
    let e = t.step(&setpoint_input(2.0 * dt));
    assert!(!e.health.has(Health::DRIVE_INPUT_MISSING));
    assert!(!e.health.has(Health::INPUT_REJECTED));
    for (k, bad) in [f64::NAN, f64::INFINITY, -1.0, 1e6].into_iter().enumerate() {
        for j in 0..200 {
            let mut i = setpoint_input((3 + k * 200 + j) as f64 * dt);
            i.speed_setpoint_rad_s = bad;
            let e = t.step(&i);
            assert!(e.health.has(Health::INPUT_REJECTED), "{bad}");
            assert!(!e.health.has(Health::DRIVE_INPUT_MISSING), "{bad}");
            assert!(e.f64_fields().iter().all(|x| x.is_finite()), "{bad}");
            // Held at 120 rpm: the quill stays near it.
            assert!(
                (e.top_drive_speed_rad_s - OMEGA).abs() < 0.1 * OMEGA,
                "{bad}: {e:?}"
            );
        }
    }
}

/// Holding the top stops it (speed 0, the motor torque the string's reaction); released, the
/// drive spins the string up from rest to the set-point.
#[test]
fn hold_and_release_the_top() {
    let mut t = Box::new(Twin::<32>::new(&machine(SpeedController::Pi)).unwrap());
    let dt = t.dt();
    t.hold_top(true);
    assert!(t.top_held());
    let mut k = 0u64;
    for _ in 0..2000 {
        k += 1;
        let e = t.step(&setpoint_input(k as f64 * dt));
        assert_eq!(e.top_drive_speed_rad_s, 0.0);
        assert_eq!(t.top_drive().unwrap().1.speed_rad_s(), 0.0);
    }
    t.hold_top(false);
    let mut last = 0.0;
    for _ in 0..10_000 {
        k += 1;
        last = t.step(&setpoint_input(k as f64 * dt)).top_drive_speed_rad_s;
    }
    assert!((last - OMEGA).abs() < 0.1 * OMEGA, "after release: {last}");
    // The kinematic top is held too, and released takes the measured speed again.
    let mut cfg = machine(SpeedController::Pi);
    cfg.top_drive.mode = TopDriveMode::Kinematic;
    let mut t = Box::new(Twin::<32>::new(&cfg).unwrap());
    t.hold_top(true);
    assert_eq!(t.step(&setpoint_input(dt)).top_drive_speed_rad_s, 0.0);
    t.hold_top(false);
    assert_eq!(
        t.step(&setpoint_input(2.0 * dt)).top_drive_speed_rad_s,
        OMEGA
    );
}

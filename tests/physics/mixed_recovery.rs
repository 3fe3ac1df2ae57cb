//! Statistical recovery after *mixed* bad input (issue 7): rejected samples (NaN, ±inf, 1e300,
//! non-finite time) interleaved with accepted but off-nominal values (surface speed 0 or
//! 300 rpm for 2 s, the WOB set-point at `input.max_wob_kn` for 0.26 s, ±150 kN·m
//! surface-torque spikes, the tool switched off). Accepted values change the physics legitimately, so the stick–slip phase
//! shifts and no step-by-step band against a reference run can hold (`kernel_input_props.rs`
//! asserts the bit-exact band for the rejected-only cases). What must hold is that the twin
//! returns to the same *regime*: after good nominal input resumes, from `T_rec` on, the twin's
//! statistics over a span of [`SPAN_S`] (≈ 7 stick–slip periods of ≈ 8.5 s at N = 32) agree with
//! those of a reference twin that saw only good input, over the same span (see [`check`] for the
//! statistics and bands), and no health bit is set that the reference does not also show.
//!
//! `T_rec` is measured, not assumed (the test prints it for every scenario), and bounded per
//! scenario from the physics:
//!
//! * a speed excursion (0 or 300 rpm for 2 s, with the tool off) only disturbs the torsional
//!   stick–slip cycle (period ≈ 8 s at N = 32): measured recovery 50 s (stop) and 30 s
//!   (overspeed), i.e. up to ≈ 6 periods — the cycle of this lightly damped string is
//!   irregular, and a 2-s stop moves it to a low-sticking pattern for about 50 s — bound
//!   [`T_REC_TORSIONAL_S`] = 100 s ≈ 12 periods;
//! * after a WOB set-point at the limit for 0.26 s the mean bit force is still ≈ 5× W0 20 s
//!   later and relaxes over ≈ 2–3 min — a slow axial transient of the 5 km string and the
//!   bit–rock contact (its mechanism was not analysed further), not a torsional period:
//!   measured 180 s, bound [`T_REC_AXIAL_S`] = 240 s.
//!
//! The check must be able to fail: every scenario is also run with the odd input *persisting*
//! after "recovery" (speed held at 0 or 300 rpm, the WOB at the limit) and the same check
//! must reject it; and right after the disturbance (the span starting at 0 s) the check must
//! fail too, so a band that passes anything shows.
//!
//! Estimator off: the observer feeds the measured torque back into the physics (it then pulls
//! the twin onto the reference's trajectory, a much stronger property that is not the subject
//! here). N = 32, dt = 1 ms; ≈ 3.2 M steps in all, ≈ 6 s in `test-release`.

use crate::common;

use common::{OMEGA, big_stack, twin};
use drilltwin::kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin::shared::units::kn_to_n;
use drilltwin::shared::wire::Channels;

const N: usize = 32;

/// Good input before the disturbance, s (the reference is then well inside its limit cycle).
const WARMUP_S: f64 = 30.0;
/// Length of the span the statistics are taken over, s.
const SPAN_S: f64 = 60.0;
/// Recovery bound for torsional disturbances (speed, tool, torque), s.
const T_REC_TORSIONAL_S: f64 = 100.0;
/// Recovery bound for a WOB excursion (axial relaxation), s.
const T_REC_AXIAL_S: f64 = 240.0;
/// After `T_rec` the check must also hold for the spans starting this much later (sustained).
const LATER_S: [f64; 2] = [30.0, 60.0];

const ABNORMAL: u32 = Health::INPUT_REJECTED
    | Health::HELD_TIME
    | Health::HELD_SPEED
    | Health::HELD_WOB
    | Health::HELD_TORQUE
    | Health::HELD_HOOK_LOAD
    | Health::HELD_TOOL
    | Health::STATE_RECOVERED
    | Health::NOT_CONVERGED;

/// Good nominal input at rig time `t` (every channel valid).
fn good(t: f64) -> SurfaceInput {
    let mut g = SurfaceInput::new(t, OMEGA, 140e3, true);
    g.valid = Channels::all();
    g.surface_torque_nm = 5e3;
    g.hook_load_n = 1.4e6;
    g
}

/// A disturbance: odd accepted values and rejected samples, as a function of the step in it.
#[derive(Debug, Clone, Copy)]
enum Scenario {
    /// Surface speed 0 for 2 s, every 7th speed NaN, every 11th WOB +inf, every 13th time NaN.
    SpeedStop,
    /// Surface speed 300 rpm and the tool off for 2 s, ±150 kN·m torque spikes (5 ms every
    /// 50 ms), every 9th torque 1e300, every 23rd tool state 7.
    Overspeed,
    /// WOB at the limit for 0.26 s inside 2 s of torque spikes, every 11th WOB +inf, every
    /// 13th time NaN, every 17th hook load −1.
    WobAtLimit,
}

const DISTURBANCE_STEPS: u64 = 2_000;

impl Scenario {
    fn input(self, i: u64, t: f64, max_wob_n: f64) -> SurfaceInput {
        let mut u = good(t);
        let spikes = |u: &mut SurfaceInput| {
            if i % 50 < 5 {
                u.surface_torque_nm = if i % 100 < 50 { 150e3 } else { -150e3 };
            }
        };
        match self {
            Scenario::SpeedStop => {
                u.surface_speed_rad_s = 0.0;
                if i % 7 == 3 {
                    u.surface_speed_rad_s = f64::NAN;
                }
                if i % 11 == 5 {
                    u.wob_setpoint_n = f64::INFINITY;
                }
                if i % 13 == 2 {
                    u.time_s = f64::NAN;
                }
            }
            Scenario::Overspeed => {
                u.surface_speed_rad_s = 300.0 * std::f64::consts::PI / 30.0;
                u.tool_on = 0;
                spikes(&mut u);
                if i % 9 == 4 {
                    u.surface_torque_nm = 1e300;
                }
                if i % 23 == 7 {
                    u.tool_on = 7;
                }
            }
            Scenario::WobAtLimit => {
                if (500..760).contains(&i) {
                    u.wob_setpoint_n = max_wob_n;
                }
                spikes(&mut u);
                if i % 11 == 5 {
                    u.wob_setpoint_n = f64::INFINITY;
                }
                if i % 13 == 2 {
                    u.time_s = f64::NAN;
                }
                if i % 17 == 1 {
                    u.hook_load_n = -1.0;
                }
            }
        }
        u
    }

    /// The odd input kept after the disturbance (the negative control).
    fn persisting(self, t: f64, max_wob_n: f64) -> SurfaceInput {
        let mut u = good(t);
        match self {
            Scenario::SpeedStop => u.surface_speed_rad_s = 0.0,
            Scenario::Overspeed => u.surface_speed_rad_s = 300.0 * std::f64::consts::PI / 30.0,
            Scenario::WobAtLimit => u.wob_setpoint_n = max_wob_n,
        }
        u
    }

    fn t_rec_s(self) -> f64 {
        match self {
            Scenario::SpeedStop | Scenario::Overspeed => T_REC_TORSIONAL_S,
            Scenario::WobAtLimit => T_REC_AXIAL_S,
        }
    }
}

/// Statistics of a span of estimates.
#[derive(Debug, Clone, Copy)]
struct Stats {
    /// Mean bit speed, rpm.
    bit_rpm: f64,
    /// Fraction of steps with the bit stuck.
    stick: f64,
    /// Mean bit torque, kN·m.
    bit_torque_knm: f64,
    /// Mean bit force (the WOB the bit sees), kN.
    bit_force_kn: f64,
    /// Largest bit speed, rpm (the slip peak).
    max_bit_rpm: f64,
    /// Range of the bit twist, rad.
    twist_range: f64,
    /// Union of the health bits.
    health: u32,
}

fn stats(e: &[Estimate]) -> Stats {
    let n = e.len() as f64;
    let rpm = 30.0 / std::f64::consts::PI;
    let mean = |f: fn(&Estimate) -> f64| e.iter().map(f).sum::<f64>() / n;
    let twist = |f: fn(f64, f64) -> f64, init| e.iter().map(|x| x.bit_twist_rad).fold(init, f);
    Stats {
        bit_rpm: mean(|x| x.bit_speed_rad_s) * rpm,
        stick: e.iter().filter(|x| x.stuck != 0).count() as f64 / n,
        bit_torque_knm: mean(|x| x.bit_torque_nm) / 1e3,
        bit_force_kn: mean(|x| x.bit_force_n) / 1e3,
        max_bit_rpm: e.iter().map(|x| x.bit_speed_rad_s).fold(f64::MIN, f64::max) * rpm,
        twist_range: twist(f64::max, f64::MIN) - twist(f64::min, f64::MAX),
        health: e.iter().fold(0, |h, x| h | x.health.0),
    }
}

/// The twin's span statistics against the reference's over the same span. Bands:
///
/// * mean bit speed: both strings turn at the surface's 120 rpm on average, and over a span of
///   length W a string's mean bit speed differs from it by at most (twist range)/W (the bit
///   angle is the top angle plus the twist); so the two means may differ by the sum of the two
///   bounds, computed from the twist ranges the runs show;
/// * stick fraction: ±0.04 (the reference's own 60-s spans range over 0.06–0.13);
/// * mean bit torque: ±10 %; mean bit force: ±2 % (it sits at W0 + the bit's weight share);
/// * slip peak (largest bit speed): ±15 %; twist range: ±25 %;
/// * health: no input, recovery or convergence bit, and no state bit (contact, bit off
///   bottom) the reference does not show.
fn check(twin: &Stats, reference: &Stats) -> Result<(), String> {
    let w = SPAN_S;
    let rpm = 30.0 / std::f64::consts::PI;
    let speed_band = (twin.twist_range + reference.twist_range) / w * rpm;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let mut bad = Vec::new();
    if (twin.bit_rpm - reference.bit_rpm).abs() > speed_band {
        bad.push(format!(
            "mean bit speed {:.2} rpm vs {:.2} (band ±{speed_band:.2})",
            twin.bit_rpm, reference.bit_rpm
        ));
    }
    if (twin.stick - reference.stick).abs() > 0.04 {
        bad.push(format!(
            "stick fraction {:.3} vs {:.3} (band ±0.04)",
            twin.stick, reference.stick
        ));
    }
    if rel(twin.bit_torque_knm, reference.bit_torque_knm) > 0.10 {
        bad.push(format!(
            "mean bit torque {:.3} kN·m vs {:.3} (band ±10 %)",
            twin.bit_torque_knm, reference.bit_torque_knm
        ));
    }
    if rel(twin.bit_force_kn, reference.bit_force_kn) > 0.02 {
        bad.push(format!(
            "mean bit force {:.1} kN vs {:.1} (band ±2 %)",
            twin.bit_force_kn, reference.bit_force_kn
        ));
    }
    if rel(twin.max_bit_rpm, reference.max_bit_rpm) > 0.15 {
        bad.push(format!(
            "slip peak {:.1} rpm vs {:.1} (band ±15 %)",
            twin.max_bit_rpm, reference.max_bit_rpm
        ));
    }
    if rel(twin.twist_range, reference.twist_range) > 0.25 {
        bad.push(format!(
            "twist range {:.2} rad vs {:.2} (band ±25 %)",
            twin.twist_range, reference.twist_range
        ));
    }
    if twin.health & ABNORMAL != 0 {
        bad.push(format!(
            "abnormal health bits {:#x}",
            twin.health & ABNORMAL
        ));
    }
    let extra = twin.health & !ABNORMAL & !reference.health;
    if extra != 0 {
        bad.push(format!("health bits the reference never shows {extra:#x}"));
    }
    if bad.is_empty() {
        Ok(())
    } else {
        Err(bad.join("; "))
    }
}

/// Estimates of the twin (disturbed, then good or persisting input) and of the reference, from
/// the first step after the disturbance, for `after_s` seconds.
fn run(
    template: &Twin<N>,
    scenario: Scenario,
    persist: bool,
    max_wob_n: f64,
    after_s: f64,
) -> (Vec<Estimate>, Vec<Estimate>) {
    let mut t = Box::new(template.clone());
    let mut r = Box::new(template.clone());
    let dt = t.dt();
    let mut k = (WARMUP_S / dt).round() as u64;
    for i in 0..DISTURBANCE_STEPS {
        k += 1;
        let time = k as f64 * dt;
        t.step(&scenario.input(i, time, max_wob_n));
        r.step(&good(time));
    }
    let steps = (after_s / dt).round() as usize;
    let (mut a, mut b) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    for _ in 0..steps {
        k += 1;
        let time = k as f64 * dt;
        let input = if persist {
            scenario.persisting(time, max_wob_n)
        } else {
            good(time)
        };
        let e = t.step(&input);
        assert!(e.f64_fields().iter().all(|x| x.is_finite()), "{e:?}");
        a.push(e);
        b.push(r.step(&good(time)));
    }
    (a, b)
}

/// The check on the span starting `start_s` after good input resumed.
fn check_at(a: &[Estimate], b: &[Estimate], dt: f64, start_s: f64) -> Result<(), String> {
    let i = (start_s / dt).round() as usize;
    let n = (SPAN_S / dt).round() as usize;
    check(&stats(&a[i..i + n]), &stats(&b[i..i + n]))
}

#[test]
fn mixed_bad_and_odd_input_returns_to_the_reference_regime() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = N as u32;
        cfg.estimator.enabled = false;
        let max_wob_n = kn_to_n(cfg.input.max_wob_kn);
        let mut template = twin::<N>(&cfg);
        let dt = template.dt();
        assert_eq!(dt, 1e-3);
        for k in 1..=(WARMUP_S / dt).round() as u64 {
            template.step(&good(k as f64 * dt));
        }
        for scenario in [
            Scenario::SpeedStop,
            Scenario::Overspeed,
            Scenario::WobAtLimit,
        ] {
            let t_rec = scenario.t_rec_s();
            let horizon = t_rec + LATER_S[LATER_S.len() - 1] + SPAN_S;
            let (a, b) = run(&template, scenario, false, max_wob_n, horizon);
            // The measured recovery time: the first 10-s mark from which every span checked
            // up to T_rec + the later spans passes (printed; the bound is asserted below).
            let marks: Vec<f64> = (0..)
                .map(|j| 10.0 * j as f64)
                .take_while(|&s| s <= t_rec + LATER_S[LATER_S.len() - 1])
                .collect();
            let pass: Vec<bool> = marks
                .iter()
                .map(|&s| check_at(&a, &b, dt, s).is_ok())
                .collect();
            let measured = (0..marks.len())
                .find(|&j| pass[j..].iter().all(|&p| p))
                .map(|j| marks[j]);
            println!(
                "{scenario:?}: measured recovery {measured:?} s (bound {t_rec} s); spans from 0 s \
                 passing: {:?}",
                marks
                    .iter()
                    .zip(&pass)
                    .filter(|p| *p.1)
                    .map(|p| *p.0)
                    .collect::<Vec<_>>()
            );
            for later in std::iter::once(0.0).chain(LATER_S) {
                if let Err(e) = check_at(&a, &b, dt, t_rec + later) {
                    panic!(
                        "{scenario:?}: not recovered at T_rec + {later} s = {} s: {e}",
                        t_rec + later
                    );
                }
            }
            // The check discriminates: just after the disturbance it fails (these scenarios
            // all need tens of seconds) …
            let early = check_at(&a, &b, dt, 0.0);
            assert!(
                early.is_err(),
                "{scenario:?}: the check passes right after the disturbance"
            );
            println!("{scenario:?}: at 0 s: {}", early.unwrap_err());
            // … and with the odd input persisting it fails at T_rec.
            let (p, q) = run(&template, scenario, true, max_wob_n, t_rec + SPAN_S);
            let persisting = check_at(&p, &q, dt, t_rec);
            assert!(
                persisting.is_err(),
                "{scenario:?}: the check passes with the odd input persisting"
            );
            println!("{scenario:?}: persisting: {}", persisting.unwrap_err());
        }
    });
}

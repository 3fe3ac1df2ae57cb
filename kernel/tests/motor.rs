//! The mud motor in the twin (issue 15 item 3; `kernel/src/motor.rs`, `twin/motor.rs`): its
//! steady speed at a flow against the data-sheet line solved in closed form with the bit law,
//! its stall torque with the bit held, bit rpm = string rpm + motor rpm, no flow (stopped),
//! missing and bad flow values (held and flagged, never a panic).

use core::f64::consts::PI;

use drilltwin_kernel::motor::MotorParams;
use drilltwin_kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin_shared::config::Initial;
use drilltwin_shared::units::{BAR, L_MIN};
use drilltwin_shared::wire::Channels;

fn cfg() -> Config {
    let mut c = Config::paper(false);
    c.sim.elements = 32;
    c.sim.initial = Initial::Rest;
    c.estimator.enabled = false;
    c.motor.enabled = true;
    c
}

fn input(t: f64, rpm: f64, flow_l_min: Option<f64>) -> SurfaceInput {
    let mut i = SurfaceInput::new(t, rpm * PI / 30.0, 140e3, false);
    if let Some(q) = flow_l_min {
        i.flow_in_m3_s = q * L_MIN;
        i.valid = Channels(i.valid.0 | Channels::FLOW);
    }
    i
}

fn run(
    c: &Config,
    seconds: f64,
    rpm: f64,
    flow_l_min: Option<f64>,
) -> (Box<Twin<32>>, Vec<Estimate>) {
    let mut t = Box::new(Twin::<32>::new(c).unwrap());
    let dt = t.dt();
    let mut out = Vec::new();
    for k in 1..=(seconds / dt) as u64 {
        let e = t.step(&input(k as f64 * dt, rpm, flow_l_min));
        assert!(e.f64_fields().iter().all(|x| x.is_finite()), "step {k}");
        out.push(e);
    }
    (t, out)
}

fn mean(v: &[Estimate], f: impl Fn(&Estimate) -> f64) -> f64 {
    v.iter().map(&f).sum::<f64>() / v.len() as f64
}

/// Sliding (surface 0 rpm) on bottom at 3000 L/min: the motor turns the bit alone. Its steady
/// speed solves the data-sheet line against the bit's slip torque,
/// D_m·(ω_free − ω) = W·R·μ(ω) (+ the rotor's small fluid drag, bounded below), solved here by
/// bisection from the model's bit law, independent of the twin's dynamics; the twin's mean bit
/// speed over the last 40 s of 120 s agrees within 1 %, and the bit speed is the motor's. (The
/// string above still rings from the motor's reactive torque, ≈ ±7 rpm at the bit after 120 s:
/// the stator swings; the means are over four periods.)
///
/// With a constant friction coefficient (μ_s = μ_c): with the paper's velocity-weakening law the
/// sliding string sticks and slips through the motor (bit 0 … 200 rpm, mean motor speed
/// 89.2 rpm against 89.2 closed form; measured, not asserted).
#[test]
fn steady_speed_at_a_flow_sliding() {
    let mut c = cfg();
    c.bit_rock.mu_s = c.bit_rock.mu_c;
    let q_l_min = 3000.0;
    let (t, e) = run(&c, 120.0, 0.0, Some(q_l_min));
    let last = &e[e.len() - (40.0 / t.dt()) as usize..];
    let m = MotorParams::new(&c.motor);
    let q = q_l_min * L_MIN;
    let bit = t.model().bit;
    let w0 = t.model().wob;
    let f = |w: f64| m.torque(q, w) - bit.slip_torque(w0, w);
    let (mut lo, mut hi) = (0.0, m.free_speed(q));
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let closed = 0.5 * (lo + hi);
    let bit_rpm = mean(last, |x| x.bit_speed_rad_s) * 30.0 / PI;
    let motor_rpm = mean(last, |x| x.motor_speed_rad_s) * 30.0 / PI;
    let torque = mean(last, |x| x.motor_torque_nm);
    let spread = last
        .iter()
        .map(|x| x.bit_speed_rad_s)
        .fold(f64::MIN, f64::max)
        - last
            .iter()
            .map(|x| x.bit_speed_rad_s)
            .fold(f64::MAX, f64::min);
    println!("bit rpm spread over the window {:.2}", spread * 30.0 / PI);
    println!(
        "sliding at {q_l_min} L/min: bit {bit_rpm:.2} rpm, motor {motor_rpm:.2} rpm, closed form {:.2} rpm (free {:.2}); motor torque {:.0} N·m, ΔP {:.2} bar",
        closed * 30.0 / PI,
        m.free_speed(q) * 30.0 / PI,
        torque,
        m.differential_pressure(torque) / BAR
    );
    assert!((bit_rpm / (closed * 30.0 / PI) - 1.0).abs() < 0.01);
    assert!((motor_rpm - bit_rpm).abs() < 0.01 * bit_rpm);
    assert!(
        last.iter()
            .all(|x| !x.health.has(Health::DRIVE_INPUT_MISSING))
    );
    // The motor's torque is the bit's (plus the rotor's drag, which is below 1 %).
    let bit_torque = mean(last, |x| x.bit_torque_nm);
    assert!(
        (torque - bit_torque).abs() < 0.01 * bit_torque,
        "{torque} vs {bit_torque}"
    );
}

/// Rotating at 60 rpm with 2000 L/min (constant friction, as above): bit rpm = string rpm +
/// motor rpm at every sample, with the string's speed at the stator node (the 9 m below the
/// power section are stiff: within 0.5 rpm), and the motor near its line's speed.
#[test]
fn bit_rpm_is_string_rpm_plus_motor_rpm() {
    let mut c = cfg();
    c.bit_rock.mu_s = c.bit_rock.mu_c;
    let mut t = Box::new(Twin::<32>::new(&c).unwrap());
    let (stator, _) = t.motor_nodes().unwrap();
    let dt = t.dt();
    let (mut worst, mut motor_sum, mut n) = (0.0f64, 0.0, 0u32);
    for k in 1..=(60.0 / dt) as u64 {
        let e = t.step(&input(k as f64 * dt, 60.0, Some(2000.0)));
        if e.time_s >= 30.0 {
            let string = t.node(stator).unwrap().speed_rad_s;
            worst = worst.max((e.bit_speed_rad_s - string - e.motor_speed_rad_s).abs());
            motor_sum += e.motor_speed_rad_s;
            n += 1;
        }
    }
    let motor = motor_sum / f64::from(n) * 30.0 / PI;
    println!(
        "60 rpm + motor at 2000 L/min: |bit − (stator + motor)| ≤ {:.3} rpm, mean motor {motor:.2} rpm",
        worst * 30.0 / PI
    );
    assert!(worst * 30.0 / PI < 0.5);
    assert!(motor > 55.0 && motor < 60.0, "motor {motor} (free 60 rpm)");
}

/// The bit held (a friction no torque can break at 140 kN), no rotation at the surface: the
/// motor stalls at the line's stall torque D_m·ω_free, its ΔP beyond the data sheet's maximum
/// (flagged DRIVE_AT_LIMIT). The reactive torque winds the 5 km string up backwards (26.7 kN·m
/// needs ≈ 100 rad of wind-up) with time constant D_m/k_string ≈ 8.5e3/252 ≈ 34 s, so the
/// stall torque is reached after several of them: mean over 240–250 s.
#[test]
fn stall_torque_with_the_bit_held() {
    let mut c = cfg();
    // μ = 2 (the validated maximum): 46.7 kN·m to break the bit out at 140 kN, against the
    // line's 26.7 kN·m stall torque at 1000 L/min.
    c.bit_rock.mu_s = 2.0;
    c.bit_rock.mu_c = 2.0;
    let q_l_min = 1000.0;
    let (t, e) = run(&c, 250.0, 0.0, Some(q_l_min));
    let m = MotorParams::new(&c.motor);
    let stall = m.stall_torque(q_l_min * L_MIN);
    let last = &e[e.len() - (2.0 / t.dt()) as usize..];
    let torque = mean(last, |x| x.motor_torque_nm);
    println!("stall at {q_l_min} L/min: {torque:.0} N·m (line {stall:.0})");
    assert!(last.iter().all(|x| x.stuck == 1));
    assert!((torque / stall - 1.0).abs() < 0.01, "{torque} vs {stall}");
    assert!(last.iter().all(|x| x.health.has(Health::DRIVE_AT_LIMIT)));
}

/// No flow: the motor is stopped, the bit turns with the string (the stopped motor creeps
/// backwards by T/D_m, a fraction of an rpm); without a flow value at all the same, flagged.
/// A bad flow value (NaN, negative, above the plausible bound) is rejected and held.
#[test]
fn no_flow_missing_and_bad_flow() {
    let c = cfg();
    for flow in [Some(0.0), None] {
        let (t, e) = run(&c, 30.0, 60.0, flow);
        let last = &e[e.len() - (5.0 / t.dt()) as usize..];
        let bit = mean(last, |x| x.bit_speed_rad_s) * 30.0 / PI;
        let motor = mean(last, |x| x.motor_speed_rad_s) * 30.0 / PI;
        println!("flow {flow:?}: bit {bit:.3} rpm, motor {motor:.3} rpm");
        assert!(motor.abs() < 1.0 && motor <= 0.0, "{motor}");
        assert_eq!(
            last.iter()
                .all(|x| x.health.has(Health::DRIVE_INPUT_MISSING)),
            flow.is_none()
        );
    }
    let mut t = Box::new(Twin::<32>::new(&c).unwrap());
    let dt = t.dt();
    for k in 1..=1000u64 {
        t.step(&input(k as f64 * dt, 0.0, Some(2000.0)));
    }
    let before = t.estimate().motor_speed_rad_s;
    for (j, bad) in [f64::NAN, -1.0, f64::INFINITY, 1e6].into_iter().enumerate() {
        let mut i = input((1001 + j) as f64 * dt, 0.0, Some(2000.0));
        i.flow_in_m3_s = bad;
        let e = t.step(&i);
        assert!(e.health.has(Health::INPUT_REJECTED), "{bad}");
        assert!(
            !e.health.has(Health::DRIVE_INPUT_MISSING),
            "{bad}: held, not missing"
        );
        assert!(
            (e.motor_speed_rad_s - before).abs() < 0.05 * before.abs().max(1.0),
            "{bad}"
        );
    }
}

/// Placement: the power section is the element at the configured height; a motor above the
/// string's top element is refused with the key named.
#[test]
fn placement_and_refusal() {
    let c = cfg();
    let t = Twin::<32>::new(&c).unwrap();
    let (s, r) = t.motor_nodes().unwrap();
    let d = t.model().depth;
    println!(
        "stator node {s} at {:.2} m, rotor node {r} at {:.2} m, bit {:.2} m",
        d[s], d[r], d[31]
    );
    // The rotor's top is the first node at or below 9 m above the bit, the stator the one above.
    assert!(d[r] >= d[31] - 9.0 - 1e-9 && d[s] < d[31] - 9.0);
    let mut c = cfg();
    c.motor.height_above_bit_m = 6000.0;
    let err = Twin::<32>::new(&c).unwrap_err();
    assert!(
        format!("{err}").contains("motor.height_above_bit_m"),
        "{err}"
    );
}

//! Out of reach (issue 15 item 5): a surface torque the twin cannot produce.
//!
//! A truth twin (the paper's string with hidden bit friction, estimator off) is stepped at
//! 120 rpm; its surface torque plus an offset and 1 % noise, its speed with 0.5 rpm noise and its
//! hook load are what the estimating twin sees at every step. Figures: bit-speed RMS against
//! the truth after a 30 s convergence window, estimator and open loop.

use drilltwin_kernel::{Config, Estimate, SurfaceInput, Twin};
use drilltwin_shared::wire::{Channels, EstimatorFlags, Health};

const OUT_OF_REACH: u8 = EstimatorFlags::OUT_OF_REACH;

const OMEGA: f64 = 120.0 * core::f64::consts::PI / 30.0;
const WOB_N: f64 = 140e3;

fn big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("test thread panicked")
}

/// A seeded normal generator (SplitMix64 + Box–Muller).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(f64::MIN_POSITIVE);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * core::f64::consts::PI * u2).cos()
    }
}

fn cfg(estimator: bool) -> Config {
    let mut c = Config::paper(false);
    c.sim.elements = 32;
    c.estimator.enabled = estimator;
    c
}

struct Run {
    est: Vec<Estimate>,
    ol: Vec<Estimate>,
    truth: Vec<Estimate>,
}

/// Truth with μ_c, μ_s; the measured torque gets `offset(t)` added.
fn run(mu_c: f64, mu_s: f64, seconds: f64, offset: impl Fn(f64) -> f64) -> Run {
    let mut tc = cfg(false);
    tc.bit_rock.mu_c = mu_c;
    tc.bit_rock.mu_s = mu_s;
    let mut truth = Box::new(Twin::<32>::new(&tc).unwrap());
    let mut est = Box::new(Twin::<32>::new(&cfg(true)).unwrap());
    let mut ol = Box::new(Twin::<32>::new(&cfg(false)).unwrap());
    let mut n = Noise(7);
    let steps = (seconds / 1e-3) as u64;
    let mut r = Run {
        est: vec![],
        ol: vec![],
        truth: vec![],
    };
    for k in 1..=steps {
        let t = k as f64 * 1e-3;
        let tr = truth.step(&SurfaceInput::new(t, OMEGA, WOB_N, false));
        let mut u = SurfaceInput::new(t, OMEGA + 0.0524 * n.normal(), WOB_N, false);
        u.surface_torque_nm = tr.surface_torque_nm * (1.0 + 0.01 * n.normal()) + offset(t);
        u.hook_load_n = tr.hook_load_n + 2e3 * n.normal();
        u.valid = Channels(Channels::ALL & !Channels::FLOW);
        let e = est.step(&u);
        let o = ol.step(&u);
        if k % 10 == 0 {
            r.est.push(e);
            r.ol.push(o);
            r.truth.push(tr);
        }
    }
    r
}

fn rms_rpm(a: &[Estimate], b: &[Estimate], from_s: f64, to_s: f64) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (x, y) in a.iter().zip(b) {
        if x.time_s >= from_s && x.time_s < to_s {
            s += (x.bit_speed_rad_s - y.bit_speed_rad_s).powi(2);
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt() * 30.0 / core::f64::consts::PI
}

fn mean_rpm(a: &[Estimate], from_s: f64, to_s: f64) -> f64 {
    let v: Vec<f64> = a
        .iter()
        .filter(|x| x.time_s >= from_s && x.time_s < to_s)
        .map(|x| x.bit_speed_rad_s)
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64 * 30.0 / core::f64::consts::PI
}

fn out_fraction(a: &[Estimate], from_s: f64, to_s: f64) -> f64 {
    let v: Vec<bool> = a
        .iter()
        .filter(|x| x.time_s >= from_s && x.time_s < to_s)
        .map(|x| x.estimator & OUT_OF_REACH != 0)
        .collect();
    v.iter().filter(|&&b| b).count() as f64 / v.len().max(1) as f64
}

/// The reason code and the open-loop health bit are what the estimates say: the reason
/// `reason` from `from_s` on; backed off (`Health::ESTIMATOR_OPEN_LOOP`) over [1 s, 40 s) while
/// the mean settles, back (not backed off, still out of reach) from 80 s on.
fn check_reason_and_open_loop(a: &[Estimate], reason: u8, from_s: f64) {
    for e in a.iter().filter(|e| e.time_s >= from_s) {
        assert_eq!(
            EstimatorFlags::reach_reason(e.estimator),
            reason,
            "t {}",
            e.time_s
        );
    }
    for e in a {
        let backed_off = e.health.has(Health::ESTIMATOR_OPEN_LOOP);
        if (1.0..40.0).contains(&e.time_s) {
            assert!(backed_off, "not backed off at {} s", e.time_s);
        } else if e.time_s >= 80.0 {
            assert!(!backed_off, "still backed off at {} s", e.time_s);
        }
    }
}

fn first_out(a: &[Estimate], from_s: f64) -> Option<f64> {
    a.iter()
        .find(|x| x.time_s >= from_s && x.estimator & OUT_OF_REACH != 0)
        .map(|x| x.time_s)
}

fn last_out(a: &[Estimate]) -> Option<f64> {
    a.iter()
        .rev()
        .find(|x| x.estimator & OUT_OF_REACH != 0)
        .map(|x| x.time_s)
}

/// 5 % of the surface speed, rpm.
const FIVE_PCT_RPM: f64 = 6.0;

/// The case: a measured surface torque 15 kN·m above anything the twin can produce,
/// from the start. The estimator trips within a second (reason: torque above the model), does
/// not spin the twin's string (FINDINGS B1: mean bit speed 158.5 rpm at 120 rpm; here within
/// 3 % of the truth's), does not pin the friction scale, is no worse than the open loop over
/// the evaluation window, and tracks the bit again once the mean has settled (injection back,
/// still flagged).
#[test]
fn torque_above_the_model_is_no_worse_than_open_loop() {
    big_stack(|| {
        let r = run(0.015, 0.06, 120.0, |_| 15e3);
        let t_trip = first_out(&r.est, 0.0).expect("never out of reach");
        assert!(t_trip < 1.0, "tripped at {t_trip} s");
        assert!(
            r.est
                .iter()
                .all(|e| e.time_s < 1.0 || e.estimator & OUT_OF_REACH != 0)
        );
        let (est, ol) = (
            rms_rpm(&r.est, &r.truth, 30.0, 120.0),
            rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
        );
        assert!(est <= ol, "estimator {est:.2} rpm vs open loop {ol:.2} rpm");
        let (m_est, m_true) = (mean_rpm(&r.est, 10.0, 30.0), mean_rpm(&r.truth, 10.0, 30.0));
        assert!(
            (m_est - m_true).abs() < 0.03 * m_true,
            "{m_est} vs {m_true}"
        );
        let s_max = r.est.iter().map(|e| e.friction_scale).fold(0.0, f64::max);
        assert!(s_max < 1.05, "friction scale up to {s_max}");
        check_reason_and_open_loop(&r.est, EstimatorFlags::REACH_TORQUE_ABOVE_MODEL, 5.0);
        let late = rms_rpm(&r.est, &r.truth, 90.0, 120.0);
        assert!(
            late < FIVE_PCT_RPM,
            "tracking after the mean settled: {late:.2} rpm"
        );
    });
}

/// The same 15 kN·m below the model: reason "below", no worse than the open loop.
#[test]
fn torque_below_the_model_is_no_worse_than_open_loop() {
    big_stack(|| {
        let r = run(0.015, 0.06, 120.0, |_| -15e3);
        assert!(first_out(&r.est, 0.0).expect("never out of reach") < 1.0);
        check_reason_and_open_loop(&r.est, EstimatorFlags::REACH_TORQUE_BELOW_MODEL, 5.0);
        let (est, ol) = (
            rms_rpm(&r.est, &r.truth, 30.0, 120.0),
            rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
        );
        assert!(est <= ol, "estimator {est:.2} rpm vs open loop {ol:.2} rpm");
        assert!(rms_rpm(&r.est, &r.truth, 90.0, 120.0) < FIVE_PCT_RPM);
    });
}

/// A misfit that comes (20 s) and goes (60 s): out of reach within a second of its onset, in
/// reach again after it is gone (hysteresis: once ē has decayed below m/2 and settled; measured
/// 107 s), tracking after.
#[test]
fn recovers_when_the_misfit_goes_away() {
    big_stack(|| {
        let r = run(0.015, 0.06, 180.0, |t| {
            if (20.0..60.0).contains(&t) { 15e3 } else { 0.0 }
        });
        assert_eq!(out_fraction(&r.est, 0.0, 20.0), 0.0);
        let t_trip = first_out(&r.est, 20.0).expect("never out of reach");
        assert!(t_trip < 21.0, "tripped at {t_trip} s");
        let t_clear = last_out(&r.est).unwrap();
        // ē decays with τ_w = 10 s and must settle (|ē − ē₂| < m/4): ≈ 5 τ_w after the end
        assert!(t_clear > 60.0 && t_clear < 120.0, "cleared at {t_clear} s");
        let (est, ol) = (
            rms_rpm(&r.est, &r.truth, 30.0, 120.0),
            rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
        );
        assert!(est <= ol, "estimator {est:.2} rpm vs open loop {ol:.2} rpm");
        let late = rms_rpm(&r.est, &r.truth, 120.0, 180.0);
        assert!(late < FIVE_PCT_RPM, "{late:.2} rpm");
    });
}

/// Episodes out of reach (rising edges of the flag).
fn episodes(a: &[Estimate]) -> usize {
    a.windows(2)
        .filter(|w| w[0].estimator & OUT_OF_REACH == 0 && w[1].estimator & OUT_OF_REACH != 0)
        .count()
        + usize::from(a.first().is_some_and(|e| e.estimator & OUT_OF_REACH != 0))
}

/// Moderate misfits, from just beyond the margin plus the headroom (≈ 2.6 kN·m here) to 8 kN·m:
/// the onset saturates the injection at once while ē needs up to 20 s to pass the margin. One
/// episode each (the dwell τ_w after a trip holds the state: without it ±8 kN·m cleared once
/// σ of the backed-off injection fell and re-tripped — 2 episodes, measured), and no worse than
/// the open loop.
#[test]
fn a_moderate_misfit_is_one_episode() {
    big_stack(|| {
        for off in [3e3, 5e3, 8e3, -5e3, -8e3] {
            let r = run(0.015, 0.06, 120.0, move |_| off);
            let t = first_out(&r.est, 0.0).expect("never out of reach");
            assert!(t < 25.0, "{off}: tripped at {t} s");
            assert_eq!(episodes(&r.est), 1, "{off}");
            let (est, ol) = (
                rms_rpm(&r.est, &r.truth, 30.0, 120.0),
                rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
            );
            assert!(
                est <= ol,
                "{off}: estimator {est:.2} rpm vs open loop {ol:.2} rpm"
            );
        }
    });
}

/// Normal cases (hidden bit friction within the ranges, no misfit): never out of
/// reach, and the estimator beats the open loop by 2× or more.
#[test]
fn normal_cases_do_not_trip() {
    big_stack(|| {
        for (mu_c, mu_s) in [(0.015, 0.06), (0.03, 0.05), (0.01, 0.08)] {
            let r = run(mu_c, mu_s, 120.0, |_| 0.0);
            assert_eq!(first_out(&r.est, 0.0), None, "μ_c {mu_c} μ_s {mu_s}");
            let (est, ol) = (
                rms_rpm(&r.est, &r.truth, 30.0, 120.0),
                rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
            );
            assert!(2.0 * est < ol, "μ_c {mu_c}: {est:.2} vs {ol:.2}");
        }
    });
}

/// The table of docs/estimation.md ("Out of reach"): `cargo nextest run --cargo-profile
/// test-release -p drilltwin-kernel --test reach --run-ignored only --no-capture`.
#[test]
#[ignore]
fn table_out_of_reach() {
    big_stack(|| {
        println!(
            "| case | μ_c, μ_s | misfit | first out, s | out of reach | bit rpm RMS 30–120 s est / OL | 120–180 s est / OL | mean bit rpm 10–30 s est / OL / truth |"
        );
        println!("|---|---|---|---:|---:|---:|---:|---:|");
        let window = |t: f64| {
            if (20.0..60.0).contains(&t) { 15e3 } else { 0.0 }
        };
        let cases: [(&str, f64, f64, f64); 12] = [
            ("a", 0.015, 0.06, 0.0),
            ("b", 0.03, 0.05, 0.0),
            ("c", 0.01, 0.08, 0.0),
            ("a", 0.015, 0.06, 15e3),
            ("a", 0.015, 0.06, -15e3),
            ("a", 0.015, 0.06, f64::NAN),
            ("d", 0.025, 0.07, 15e3),
            ("d", 0.025, 0.07, -15e3),
            ("e", 0.012, 0.052, 15e3),
            ("e", 0.012, 0.052, -15e3),
            ("e", 0.012, 0.052, 8e3),
            ("e", 0.012, 0.052, f64::NAN),
        ];
        for (name, mu_c, mu_s, off) in cases {
            let r = run(mu_c, mu_s, 180.0, |t| {
                if off.is_nan() { window(t) } else { off }
            });
            let misfit = if off.is_nan() {
                "+15 kN·m at 20–60 s".to_string()
            } else if off == 0.0 {
                "none".to_string()
            } else {
                format!("{:+.0} kN·m", off / 1e3)
            };
            println!(
                "| {name} | {mu_c}, {mu_s} | {misfit} | {} | {:.1} % | {:.1} / {:.1} | {:.1} / {:.1} | {:.1} / {:.1} / {:.1} |",
                first_out(&r.est, 0.0).map_or("—".into(), |t| format!("{t:.2}")),
                100.0 * out_fraction(&r.est, 0.0, 180.0),
                rms_rpm(&r.est, &r.truth, 30.0, 120.0),
                rms_rpm(&r.ol, &r.truth, 30.0, 120.0),
                rms_rpm(&r.est, &r.truth, 120.0, 180.0),
                rms_rpm(&r.ol, &r.truth, 120.0, 180.0),
                mean_rpm(&r.est, 10.0, 30.0),
                mean_rpm(&r.ol, 10.0, 30.0),
                mean_rpm(&r.truth, 10.0, 30.0),
            );
        }
    });
}

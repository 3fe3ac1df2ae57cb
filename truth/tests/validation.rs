//! Validation of the truth simulator against closed forms (issue brief item 7). Every expected
//! value is computed here from the configuration's inputs (section lengths and diameters, steel,
//! mud), independently of the simulator's grid: transfer matrices of the continuous sections,
//! travel times L/c, soft-string sums, the depth-of-cut law's steady state.
//!
//! Each test fails when the physics is wrong: a wrong impedance, inertia, wave speed, source sign,
//! friction split or bit-law intercept moves the measured figure outside the stated tolerance.

use std::f64::consts::PI;
use std::sync::Arc;

use drilltwin_shared::Config;
use drilltwin_shared::config::{Section, SectionKind};
use drilltwin_shared::units::G_STANDARD;
use drilltwin_truth::{AxialTop, BitLaw, Options, Rgd, Sample, Simulator, Slant, Top, TopDrive};

// ---------------------------------------------------------------------------------------------
// Independent closed forms

struct Sec {
    len: f64,
    area: f64,
    polar: f64,
    r_contact: f64,
}

struct Geo {
    secs: Vec<Sec>,
    e: f64,
    g: f64,
    rho: f64,
    rho_f: f64,
}

impl Geo {
    fn new(cfg: &Config) -> Self {
        let secs = cfg
            .string
            .sections
            .iter()
            .map(|s| {
                let (od, id) = (s.od_mm / 1000.0, s.id_mm / 1000.0);
                Sec {
                    len: s.length_m,
                    area: PI / 4.0 * (od * od - id * id),
                    polar: PI / 32.0 * (od.powi(4) - id.powi(4)),
                    r_contact: s.contact_diameter_mm.unwrap_or(s.od_mm) / 2000.0,
                }
            })
            .collect();
        let e = cfg.material.youngs_modulus_gpa * 1e9;
        Self {
            secs,
            e,
            g: e / (2.0 * (1.0 + cfg.material.poisson_ratio)),
            rho: cfg.material.density_kg_m3,
            rho_f: cfg.well.mud_density_g_cm3 * 1000.0,
        }
    }

    fn length(&self) -> f64 {
        self.secs.iter().map(|s| s.len).sum()
    }

    /// End force of the continuous string for a fixed top and unit top force at circular
    /// frequency `w` (section transfer matrices); its zeros are the top-fixed / bit-free modes.
    fn end_force(&self, w: f64, axial: bool) -> f64 {
        let (mut x, mut f) = (0.0f64, 1.0f64);
        for s in &self.secs {
            let (stiff, c) = if axial {
                (self.e * s.area, (self.e / self.rho).sqrt())
            } else {
                (self.g * s.polar, (self.g / self.rho).sqrt())
            };
            let k = w / c;
            let (sn, cs) = (k * s.len).sin_cos();
            (x, f) = (cs * x + sn / (stiff * k) * f, -stiff * k * sn * x + cs * f);
        }
        f
    }

    /// First top-fixed / bit-free natural frequency, Hz.
    fn first_frequency(&self, axial: bool) -> f64 {
        let (mut w0, dw) = (1e-4, 1e-3);
        let mut f0 = self.end_force(w0, axial);
        loop {
            let w1 = w0 + dw;
            let f1 = self.end_force(w1, axial);
            if f0 * f1 <= 0.0 {
                let (mut a, mut b) = (w0, w1);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if self.end_force(a, axial) * self.end_force(m, axial) <= 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                return 0.25 * (a + b) / PI;
            }
            assert!(w1 < 50.0, "no root");
            (w0, f0) = (w1, f1);
        }
    }
}

/// Frequency of the largest Hann-windowed DTFT peak of `y` in [lo, hi] Hz (grid + golden section).
fn peak_frequency(y: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let n = y.len();
    let mean = y.iter().sum::<f64>() / n as f64;
    let yw: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| (v - mean) * (0.5 - 0.5 * (2.0 * PI * i as f64 / n as f64).cos()))
        .collect();
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, v) in yw.iter().enumerate() {
            let (s, c) = (2.0 * PI * f * i as f64 * dt).sin_cos();
            re += v * c;
            im += v * s;
        }
        re * re + im * im
    };
    let steps = 400;
    let (mut best, mut fb) = (0.0, lo);
    for k in 0..=steps {
        let f = lo + (hi - lo) * k as f64 / steps as f64;
        let p = power(f);
        if p > best {
            (best, fb) = (p, f);
        }
    }
    let df = (hi - lo) / steps as f64;
    let (mut a, mut b) = (fb - df, fb + df);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if power(c) > power(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

fn check(name: &str, measured: f64, expected: f64, tol_rel: f64) {
    let e = (measured - expected) / expected;
    println!(
        "{name}: measured {measured:.6} expected {expected:.6} ({:+.4} %)",
        100.0 * e
    );
    assert!(
        e.abs() <= tol_rel,
        "{name}: {measured} vs {expected} ({:+.3} % > {} %)",
        100.0 * e,
        100.0 * tol_rel
    );
}

fn conventional() -> Config {
    let mut c = Config::paper(false);
    c.damping.mud_plastic_viscosity_pa_s = 0.0;
    c
}

fn run(sim: &mut Simulator, secs: f64, rate_hz: f64) -> Vec<Sample> {
    let mut v = Vec::new();
    sim.run(secs, rate_hz, |s| v.push(*s)).unwrap();
    v
}

// ---------------------------------------------------------------------------------------------
// Natural frequencies (1 %)

/// The configured internal damping (β = 0.32 ms) shifts f1 by ≈ 0.2 % through its first-order
/// splitting (see `line.rs`): 1 % at the default Δt. Without it the grid is exact up to its
/// travel-time rounding (≤ 1/(2K): 0.03 % at Δt = 1 ms), so that case runs at 1 ms with 0.1 %.
fn with_and_without_internal_damping() -> [(Config, Option<f64>, f64); 2] {
    let c = conventional();
    let mut undamped = c.clone();
    undamped.damping.rayleigh_beta_s = 0.0;
    [(c, None, 0.01), (undamped, Some(1e-3), 0.001)]
}

/// First top-fixed / bit-free frequency of the paper string, free vibration against the
/// transfer matrix (and MODEL.md §11.4/5), with and without internal damping.
fn first_frequency_check(axial: bool) {
    let (label, model, band) = if axial {
        ("axial", 0.1854, (0.1, 0.3))
    } else {
        ("torsional", 0.1046, (0.05, 0.2))
    };
    for (cfg, dt, tol) in with_and_without_internal_damping() {
        let expected = Geo::new(&cfg).first_frequency(axial);
        check(
            &format!("{label} transfer matrix vs MODEL §11"),
            expected,
            model,
            0.01,
        );
        let mut c = cfg.clone();
        let mut o = Options::from_config(&c);
        if let Some(dt) = dt {
            o.dt_s = dt;
        }
        if axial {
            // Bit end free: the applied-force bit law with zero force.
            c.bit_rock.axial_model = drilltwin_shared::config::BitAxial::Force;
            c.operation.wob_kn = 0.0;
            c.operation.wob_amplitude_kn = 0.0;
            c.operation.surface_rpm = 0.0;
            o.axial_top = AxialTop::Block;
        } else {
            o.off_bottom_m = 1.0;
        }
        let mut sim = Simulator::new(&c, &o).unwrap();
        // A short pulse at the top (block speed, or quill speed), then the top held.
        if axial {
            sim.set_block_velocity(0.1);
            sim.run_to(0.3);
            sim.set_block_velocity(0.0);
        } else {
            sim.set_speed_setpoint(1.0);
            sim.run_to(0.5);
            sim.set_speed_setpoint(0.0);
        }
        let s = run(&mut sim, 200.0, 20.0);
        let y: Vec<f64> = s
            .iter()
            .map(|s| {
                if axial {
                    s.bit_axial_velocity_m_s
                } else {
                    s.bit_speed_rad_s
                }
            })
            .collect();
        let f = peak_frequency(&y, 0.05, band.0, band.1);
        let beta = c.damping.rayleigh_beta_s;
        check(
            &format!("{label} f1 (bit speed spectrum peak, β = {beta} s), Hz"),
            f,
            expected,
            tol,
        );
    }
}

#[test]
fn torsional_first_frequency_of_the_paper_string() {
    first_frequency_check(false);
}

#[test]
fn axial_first_frequency_of_the_paper_string() {
    first_frequency_check(true);
}

// ---------------------------------------------------------------------------------------------
// Wave travel times (exact to the grid: ±Δt/2 per passage)

/// The paper's case with its string replaced by `sections` (name, kind, OD mm, ID mm, length m).
fn string_of(sections: &[(&str, SectionKind, f64, f64, f64)]) -> Config {
    let mut c = Config::paper(false);
    c.string.sections.clear();
    for &(n, kind, od_mm, id_mm, length_m) in sections {
        let mut name = heapless::String::new();
        let _ = name.push_str(n);
        let _ = c.string.sections.push(Section {
            name,
            kind,
            od_mm,
            id_mm,
            length_m,
            contact_diameter_mm: None,
            hole_diameter_mm: None,
            eccentricity_mm: 0.0,
            linear_mass_kg_m: None,
        });
    }
    c
}

/// A uniform 5½" pipe (its "bit" is 0.4 m of the same pipe), no damping.
fn uniform_pipe(len: f64) -> Config {
    let mut c = string_of(&[
        ("pipe", SectionKind::Pipe, 139.7, 121.4, len - 0.4),
        ("bit (pipe section)", SectionKind::Bit, 139.7, 121.4, 0.4),
    ]);
    c.damping.mud_plastic_viscosity_pa_s = 0.0;
    c.damping.rayleigh_beta_s = 0.0;
    c
}

/// Speed step at the top of a free-ended string: the bit starts L/c after the top, and the top
/// torque flips from +ZΩ to −ZΩ when the free end's reflection returns, 2L/c after the start.
fn travel_times(cfg: &Config, dt: f64) -> (f64, f64, f64) {
    let mut o = Options::from_config(cfg);
    o.dt_s = dt;
    o.off_bottom_m = 1.0;
    let mut sim = Simulator::new(cfg, &o).unwrap();
    sim.set_speed_setpoint(1.0);
    let secs = 2.5 * Geo::new(cfg).length() / (cfg_ct(cfg));
    let s = run(&mut sim, secs, 1.0 / dt);
    let t_top = s.iter().find(|s| s.surface_speed_rad_s > 0.0).unwrap().t_s;
    let t_bit = s.iter().find(|s| s.bit_speed_rad_s > 1e-6).unwrap().t_s;
    let t_back = s
        .iter()
        .filter(|s| s.t_s > t_top)
        .find(|s| s.surface_torque_nm < 0.0)
        .map_or(f64::NAN, |s| s.t_s);
    (t_top, t_bit, t_back)
}

fn cfg_ct(cfg: &Config) -> f64 {
    let e = cfg.material.youngs_modulus_gpa * 1e9;
    (e / (2.0 * (1.0 + cfg.material.poisson_ratio)) / cfg.material.density_kg_m3).sqrt()
}

#[test]
fn torsional_travel_time_uniform_pipe_and_paper_string() {
    for (label, cfg) in [
        ("uniform 3000 m pipe", uniform_pipe(3000.0)),
        ("paper string", {
            let mut c = conventional();
            c.damping.rayleigh_beta_s = 0.0;
            c
        }),
    ] {
        let len = Geo::new(&cfg).length();
        let one_way = len / cfg_ct(&cfg);
        for dt in [1e-3, 2.5e-4] {
            let (t_top, t_bit, t_back) = travel_times(&cfg, dt);
            println!(
                "[{label}, dt {dt}] L/c {one_way:.5} s: bit starts after {:.5} s; 2L/c {:.5} s: top torque reverses after {:.5} s",
                t_bit - t_top,
                2.0 * one_way,
                t_back - t_top
            );
            assert!(
                ((t_bit - t_top) - one_way).abs() <= 0.5 * dt + 1e-9,
                "{label}: one-way {} vs {one_way}",
                t_bit - t_top
            );
            if label.starts_with("uniform") {
                // Only a uniform pipe reflects at the free end alone (the paper string reflects
                // at every impedance step, and the top torque does not change sign then).
                assert!(
                    ((t_back - t_top) - 2.0 * one_way).abs() <= dt + 1e-9,
                    "{label}: round trip {} vs {}",
                    t_back - t_top,
                    2.0 * one_way
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Soft string on a straight slant (1 %)

fn slant_options(cfg: &Config, inc_deg: f64, mu: f64) -> Options {
    let mut o = Options::from_config(cfg);
    o.path = Arc::new(Slant {
        inclination_rad: inc_deg * PI / 180.0,
        friction: mu,
    });
    o.off_bottom_m = 50.0;
    o
}

/// Σ over sections of f(section) · (buoyed weight of the section).
fn weighted_sum(cfg: &Config, f: impl Fn(&Sec) -> f64) -> f64 {
    let geo = Geo::new(cfg);
    geo.secs
        .iter()
        .map(|s| (geo.rho - geo.rho_f) * G_STANDARD * s.area * s.len * f(s))
        .sum()
}

fn mean_after(s: &[Sample], t0: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    let v: Vec<f64> = s.iter().filter(|s| s.t_s >= t0).map(f).collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// The string's Couette drag torque at `omega` with the configured mud viscosity, N·m: MODEL.md
/// §1.5, 4π·μ·R_o²·R_h²/(R_h² − R_o²) per length, not on stabilizers (nor on the bit, which fills
/// the hole); the hole is the bit's diameter.
fn couette_torque(cfg: &Config, omega: f64) -> f64 {
    let mu_p = cfg.damping.mud_plastic_viscosity_pa_s;
    let r_h = cfg.bit_rock.bit_diameter_mm / 2000.0;
    cfg.string
        .sections
        .iter()
        .filter(|s| s.kind != SectionKind::Stabilizer && s.od_mm / 2000.0 < r_h)
        .map(|s| {
            let r_o = s.od_mm / 2000.0;
            4.0 * PI * mu_p * r_o * r_o * r_h * r_h / (r_h * r_h - r_o * r_o) * s.length_m
        })
        .sum::<f64>()
        * omega
}

#[test]
fn rotating_off_bottom_torque_and_hook_load_on_a_slant() {
    // Coulomb friction does not damp oscillations about steady sliding, and the string sticks
    // and breaks out while spinning up; a viscous mud (0.4 Pa·s, ζ₁ ≈ 10 %) lets the break-out
    // oscillation die within the run, and its Couette torque is added to the expectation.
    let mut cfg = conventional();
    let mu_p = 0.4;
    cfg.damping.mud_plastic_viscosity_pa_s = mu_p;
    let (inc, mu, omega) = (30.0_f64, 0.25, 2.0 * PI);
    let o = slant_options(&cfg, inc, mu);
    let mut sim = Simulator::new(&cfg, &o).unwrap();
    sim.set_speed_setpoint(omega);
    let s = run(&mut sim, 120.0, 10.0);
    let (si, ci) = (inc * PI / 180.0).sin_cos();
    let friction = weighted_sum(&cfg, |s| mu * si * s.r_contact);
    let drag = couette_torque(&cfg, omega);
    println!("friction {friction:.1} N·m, Couette {drag:.1} N·m");
    let hook = weighted_sum(&cfg, |_| ci);
    check(
        "rotating off-bottom surface torque μ·Σq·sin i·L·r + Couette, N·m",
        mean_after(&s, 100.0, |s| s.surface_torque_nm),
        friction + drag,
        0.01,
    );
    check(
        "rotating off-bottom hook load Σq·L·cos i, N",
        mean_after(&s, 100.0, |s| s.hook_load_n),
        hook,
        0.01,
    );
    // Fully sliding: the bit turns with the top.
    check(
        "bit speed, rad/s",
        mean_after(&s, 100.0, |s| s.bit_speed_rad_s),
        omega,
        0.01,
    );
}

/// Soft string through a build: rotating off bottom in a build-and-hold well, the surface torque
/// is ∫ μ·r·|w_b·sin i − T·i′| dx + Couette, with T the static (frictionless, rotating) tension —
/// integrated here on a 0.05 m grid from the sections and the path's closed form. A wrong sign
/// of the tension term (the string pulled to the inside of the bend, against its weight) would
/// miss by 7.6 % (of the friction torque, computed the same way with the sign flipped).
#[test]
fn rotating_off_bottom_torque_through_a_build_section() {
    let mut cfg = conventional();
    let mu_p = 0.4;
    cfg.damping.mud_plastic_viscosity_pa_s = mu_p;
    let (mu, omega) = (0.25, 2.0 * PI);
    let path = drilltwin_truth::BuildHold {
        kickoff_md_m: 1500.0,
        build_rate_rad_m: 3f64.to_radians() / 30.0,
        hold_inclination_rad: 60f64.to_radians(),
        friction: mu,
    };
    let mut o = Options::from_config(&cfg);
    o.path = Arc::new(path);
    o.off_bottom_m = 50.0;
    let mut sim = Simulator::new(&cfg, &o).unwrap();
    sim.set_speed_setpoint(omega);
    let s = run(&mut sim, 150.0, 10.0);
    // The expectation, bottom up: T(x) = Σ below w·cos i; dM = μ r |w sin i − T i′| dx.
    let geo = Geo::new(&cfg);
    let len = geo.length();
    let h = 0.05;
    let sec_at = |x: f64| {
        let mut top = 0.0;
        for s in &geo.secs {
            if x < top + s.len {
                return s;
            }
            top += s.len;
        }
        geo.secs.last().unwrap()
    };
    let (mut tension, mut torque, mut x) = (0.0, 0.0, len);
    while x > 0.0 {
        let xm = x - 0.5 * h;
        let sec = sec_at(xm);
        let w = (geo.rho - geo.rho_f) * G_STANDARD * sec.area;
        let built = (xm - 1500.0).max(0.0) * path.build_rate_rad_m;
        let (inc, rate) = if xm <= 1500.0 {
            (0.0, 0.0)
        } else if built < path.hold_inclination_rad {
            (built, path.build_rate_rad_m)
        } else {
            (path.hold_inclination_rad, 0.0)
        };
        let t_mid = tension + 0.5 * w * inc.cos() * h;
        torque += mu * sec.r_contact * (w * inc.sin() - t_mid * rate).abs() * h;
        tension += w * inc.cos() * h;
        x -= h;
    }
    let drag = couette_torque(&cfg, omega);
    println!(
        "soft-string friction {torque:.1} N·m, Couette {drag:.1} N·m, static hook load {tension:.0} N"
    );
    check(
        "rotating off-bottom torque, build-and-hold, N·m",
        mean_after(&s, 130.0, |s| s.surface_torque_nm),
        torque + drag,
        0.01,
    );
    check(
        "rotating off-bottom hook load, build-and-hold, N",
        mean_after(&s, 130.0, |s| s.hook_load_n),
        tension,
        0.01,
    );
}

#[test]
fn pick_up_and_slack_off_hook_loads_on_a_slant() {
    let cfg = conventional();
    let (inc, mu) = (30.0_f64, 0.25);
    let (si, ci) = (inc * PI / 180.0).sin_cos();
    for (label, v, sign) in [("pick-up", -0.3, 1.0), ("slack-off", 0.3, -1.0)] {
        let mut o = slant_options(&cfg, inc, mu);
        o.axial_top = AxialTop::Block;
        let mut sim = Simulator::new(&cfg, &o).unwrap();
        sim.set_speed_setpoint(0.0);
        // A 10 s ramp of the block speed (≫ the 5.4 s axial period), then constant.
        let mut out = Vec::new();
        sim.run(0.0, 10.0, |s| out.push(*s)).unwrap();
        for k in 1..=600 {
            let t = k as f64 * 0.1;
            sim.set_block_velocity(v * (t / 10.0).min(1.0));
            sim.run_to(t);
            out.push(sim.sample());
        }
        let expected = weighted_sum(&cfg, |_| ci + sign * mu * si);
        check(
            &format!("{label} hook load Σq·L·(cos i ± μ sin i), N"),
            mean_after(&out, 30.0, |s| s.hook_load_n),
            expected,
            0.01,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Depth-of-cut law in the coupled simulator: steady drilling

fn short_string(collar_m: f64) -> Config {
    string_of(&[
        ("collar", SectionKind::Collar, 203.2, 71.4, collar_m),
        ("PDC bit", SectionKind::Bit, 333.4, 0.0, 0.4),
    ])
}

/// A 20 m collar on a block driven at the ROP and a speed source: the bit follows the block
/// (the string is 10× stiffer than the cutting), so the law's steady state is reached. (On the
/// paper's 5.4 km string, or a 300 m collar, steady drilling with this law is unstable — the
/// regenerative torsional and axial self-excitation the law is known for; see truth/README.md.)
#[test]
fn rgd_steady_drilling_depth_of_cut_wob_and_torque() {
    let cfg = short_string(20.0);
    for (rop_m_h, rpm, dt) in [(16.0, 120.0, 2e-3), (8.0, 60.0, 1e-3), (30.0, 150.0, 5e-4)] {
        let law = Rgd::pdc_default(cfg.bit_rock.bit_diameter_mm / 2000.0);
        let mut o = Options::from_config(&cfg);
        o.dt_s = dt;
        o.bit_law = BitLaw::Rgd(law);
        o.axial_top = AxialTop::Block;
        let mut sim = Simulator::new(&cfg, &o).unwrap();
        let (v, omega) = (rop_m_h / 3600.0, rpm * PI / 30.0);
        sim.set_block_velocity(v);
        sim.set_speed_setpoint(omega);
        let s = run(&mut sim, 60.0, 100.0);
        let (d_n, w, t) = law.steady(v, omega);
        assert!(w < 300e3 && w > law.contact_force_max(), "{w}");
        let label = format!("[{rop_m_h} m/h, {rpm} rpm, dt {dt}]");
        check(
            &format!("{label} bit ROP, m/s"),
            mean_after(&s, 50.0, |s| s.bit_axial_velocity_m_s),
            v,
            0.01,
        );
        check(
            &format!("{label} depth of cut per revolution n·d_n = 2π·ROP/Ω, m"),
            mean_after(&s, 50.0, |s| s.depth_of_cut_m),
            law.blades as f64 * d_n,
            0.01,
        );
        check(
            &format!("{label} WOB = aζεd + aσℓ, N"),
            mean_after(&s, 50.0, |s| s.wob_at_bit_n),
            w,
            0.01,
        );
        check(
            &format!("{label} bit torque = ½a²εd + ½μγa·aσℓ, N·m"),
            mean_after(&s, 50.0, |s| s.bit_torque_nm),
            t,
            0.01,
        );
        // Steady, not oscillating about it: the bit speed stays within 1 % of Ω.
        let (lo, hi) = s
            .iter()
            .filter(|s| s.t_s >= 50.0)
            .fold((f64::MAX, f64::MIN), |(lo, hi), s| {
                (lo.min(s.bit_speed_rad_s), hi.max(s.bit_speed_rad_s))
            });
        assert!(
            lo > 0.99 * omega && hi < 1.01 * omega,
            "{label}: {lo}..{hi}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Top drive and mud motor

fn stick_fraction(s: &[Sample], t0: f64) -> f64 {
    let w: Vec<&Sample> = s.iter().filter(|s| s.t_s >= t0).collect();
    w.iter().filter(|s| s.stuck).count() as f64 / w.len() as f64
}

/// The rig's torque is the motor's: string torque + J·θ̈ (backward Euler: J·Δω/Δt), and the PI
/// loop holds the mean speed on a set-point step.
#[test]
fn top_drive_torque_includes_the_drive_inertia_and_tracks_the_setpoint() {
    let cfg = Config::paper(false);
    let mut o = Options::from_config(&cfg);
    let td = TopDrive::stiff();
    o.top = Top::Drive(td);
    let mut sim = Simulator::new(&cfg, &o).unwrap();
    let dt = sim.dt();
    sim.set_speed_setpoint(60.0 * PI / 30.0);
    let mut s = run(&mut sim, 30.0, 1.0 / dt);
    sim.set_speed_setpoint(100.0 * PI / 30.0);
    let more = run(&mut sim, 60.0, 1.0 / dt);
    s.extend(more.into_iter().skip(1));
    let mut worst = 0.0f64;
    for w in s.windows(2) {
        let inertial =
            td.inertia_kg_m2 * (w[1].surface_speed_rad_s - w[0].surface_speed_rad_s) / dt;
        let e = w[1].surface_torque_nm - w[1].string_torque_top_nm - inertial;
        worst = worst.max(e.abs() / (1.0 + w[1].surface_torque_nm.abs()));
    }
    println!("largest |T_motor − T_string − J·Δω/Δt| / |T_motor| = {worst:.2e}");
    assert!(worst < 1e-9);
    // J·θ̈ is a real part of the measured torque in stick–slip (issue 15: 0.5–2 kN·m).
    let swing = s
        .windows(2)
        .map(|w| (w[1].surface_torque_nm - w[1].string_torque_top_nm).abs())
        .fold(0.0, f64::max);
    println!("largest J·θ̈ = {swing:.0} N·m");
    assert!(swing > 200.0);
    check(
        "mean quill speed after the step to 100 rpm, rad/s",
        mean_after(&s, 60.0, |s| s.surface_speed_rad_s),
        100.0 * PI / 30.0,
        0.01,
    );
}

/// Impedance matching at the top (soft torque) absorbs the torsional waves the bit sends up:
/// the paper case's stick–slip, present with a stiff speed controller, dies out.
#[test]
fn soft_torque_cures_the_paper_case_stick_slip() {
    let cfg = Config::paper(false);
    let geo = Geo::new(&cfg);
    let z_dp = geo.secs[0].polar * (geo.g * geo.rho).sqrt();
    let f1 = geo.first_frequency(false);
    let mut out = Vec::new();
    for top in [
        TopDrive::stiff(),
        TopDrive::soft_torque(1000.0, z_dp, f1, 60e3),
    ] {
        let mut o = Options::from_config(&cfg);
        o.top = Top::Drive(top);
        let mut sim = Simulator::new(&cfg, &o).unwrap();
        sim.set_speed_setpoint(cfg.operation.surface_rpm * PI / 30.0);
        let s = run(&mut sim, 120.0, 100.0);
        let frac = stick_fraction(&s, 60.0);
        let (lo, hi) = s
            .iter()
            .filter(|s| s.t_s >= 90.0)
            .fold((f64::MAX, f64::MIN), |(lo, hi), s| {
                (lo.min(s.bit_speed_rad_s), hi.max(s.bit_speed_rad_s))
            });
        println!(
            "K_p {:.0}, K_i {:.0}: stick fraction after 60 s {frac:.3}, bit speed 90–120 s {:.1}–{:.1} rpm",
            top.kp_nm_s_rad,
            top.ki_nm_rad,
            lo * 30.0 / PI,
            hi * 30.0 / PI
        );
        out.push((frac, lo, hi));
    }
    assert!(out[0].0 > 0.03, "stiff top drive: stick–slip expected");
    let omega = cfg.operation.surface_rpm * PI / 30.0;
    assert!(out[1].0 == 0.0 && out[1].1 > 0.9 * omega && out[1].2 < 1.1 * omega);
}

/// Bit speed = string speed + motor speed; the motor's speed ∝ flow off bottom, less T/D_m
/// under the bit's torque on bottom.
#[test]
fn mud_motor_adds_its_speed_at_the_bit() {
    let mut cfg = Config::paper(false);
    cfg.operation.surface_rpm = 40.0;
    let motor = drilltwin_truth::MudMotor::example();
    let q = 3000.0 / 60_000.0;
    let omega = 40.0 * PI / 30.0;
    for on_bottom in [false, true] {
        let mut o = Options::from_config(&cfg);
        o.motor = Some(motor);
        o.off_bottom_m = if on_bottom { 0.0 } else { 5.0 };
        let mut sim = Simulator::new(&cfg, &o).unwrap();
        // Pumps on over 20 s (the motor's reaction would otherwise ring the string's first
        // torsional mode, which the mud damps only slowly).
        let mut s = Vec::new();
        for k in 0..=800 {
            let t = k as f64 * 0.1;
            sim.set_flow(q * (t / 20.0).min(1.0));
            sim.run_to(t);
            s.push(sim.sample());
        }
        let bit = mean_after(&s, 60.0, |s| s.bit_speed_rad_s);
        let rel = mean_after(&s, 60.0, |s| s.motor_speed_rad_s);
        let torque = mean_after(&s, 60.0, |s| s.bit_torque_nm);
        println!(
            "on bottom {on_bottom}: bit {:.2} rpm, motor {:.2} rpm, bit torque {torque:.0} N·m",
            bit * 30.0 / PI,
            rel * 30.0 / PI
        );
        // The motor line under the bit's torque (its rotor-side drag is < 0.1 % of it).
        check(
            &format!("motor speed ω_free − T/D_m (on bottom: {on_bottom}), rad/s"),
            rel,
            motor.free_speed(q) - torque / motor.slope(),
            0.002,
        );
        if on_bottom {
            // On bottom the bit's velocity weakening, passed through the motor, makes the
            // string oscillate slowly about its mean: the mean string speed is not checked.
            assert!(torque > 400.0, "{torque}");
        } else {
            check(
                "bit speed = string + motor speed off bottom, rad/s",
                bit,
                omega + motor.free_speed(q),
                0.01,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bad input: a clear error naming the option, never a panic

#[test]
fn bad_options_are_refused_with_their_name() {
    let cfg = Config::paper(false);
    let err = |o: &Options, c: &Config| Simulator::new(c, o).err().map(|e| e.to_string());
    assert!(
        err(&Options::from_config(&cfg), &Config::default())
            .unwrap()
            .contains("tool.enabled")
    );
    for dt in [0.0, -1.0, f64::NAN, 1.0] {
        let mut o = Options::from_config(&cfg);
        o.dt_s = dt;
        assert!(err(&o, &cfg).unwrap().contains("dt_s"), "{dt}");
    }
    let mut o = Options::from_config(&cfg);
    o.off_bottom_m = -2.0;
    assert!(err(&o, &cfg).unwrap().contains("off_bottom_m"));
    let mut o = Options::from_config(&cfg);
    o.motor = Some(drilltwin_truth::MudMotor {
        height_above_bit_m: 1e6,
        ..drilltwin_truth::MudMotor::example()
    });
    assert!(err(&o, &cfg).unwrap().contains("motor"));
    let mut bad = cfg.clone();
    bad.sim.dt_s = f64::NAN;
    assert!(
        err(&Options::from_config(&bad), &bad)
            .unwrap()
            .contains("sim.dt_s")
    );
    let mut sim = Simulator::new(&cfg, &Options::from_config(&cfg)).unwrap();
    let e = sim.run(1.0, 300.0, |_| {}).unwrap_err().to_string();
    assert!(e.contains("rate_hz"), "{e}");
}

/// `sim.initial = "steady"`: uniform rotation with the steady torque profile is an equilibrium
/// (surface torque = bit torque of the law at Ω and W0 + Couette drag, unchanged after 2 s).
#[test]
fn steady_initial_state_is_an_equilibrium() {
    let mut cfg = Config::paper(false);
    cfg.sim.initial = drilltwin_shared::config::Initial::Steady;
    let omega = cfg.operation.surface_rpm * PI / 30.0;
    let law = drilltwin_truth::PaperLaw {
        mu_c: cfg.bit_rock.mu_c,
        mu_s: cfg.bit_rock.mu_s,
        gamma_s_rad: cfg.bit_rock.gamma_s_rad,
        radius_m: cfg.bit_rock.bit_diameter_mm / 2000.0,
    };
    let drag = couette_torque(&cfg, omega);
    let expected = law.slip_torque(cfg.operation.wob_kn * 1e3, omega) + drag;
    for top in [Top::Speed, Top::Drive(TopDrive::stiff())] {
        let mut o = Options::from_config(&cfg);
        o.top = top;
        let mut sim = Simulator::new(&cfg, &o).unwrap();
        let s = run(&mut sim, 2.0, 10.0);
        check(
            "steady surface torque at t = 0, N·m",
            s[0].surface_torque_nm,
            expected,
            0.001,
        );
        let last = s.last().unwrap();
        check(
            "surface torque after 2 s, N·m",
            last.surface_torque_nm,
            expected,
            0.005,
        );
        check(
            "bit speed after 2 s, rad/s",
            last.bit_speed_rad_s,
            omega,
            0.001,
        );
    }
}

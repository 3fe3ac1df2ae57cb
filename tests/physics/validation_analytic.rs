//! Independent analytic validation of the drill-string kernel (MODEL.md §11).
//!
//! Every expected value here is derived in this file from the configuration *inputs* (section
//! diameters and lengths, steel and mud constants) by closed forms or by transfer matrices and
//! characteristics of the continuous sections — never from the kernel's own assembly, mesh or
//! solver. The kernel is only driven through its public `Twin` API (construction, `step`,
//! `estimate`, `node`, `probe`); §11 items 7–8 use the kernel's element matrices with an
//! assembly and eigen-solve of our own.
//!
//! Checks, each on the paper's Table 1 string and on a second geometry of our own
//! (3000 m of 127 mm pipe + 150 m of 165 mm collars + an 8½" bit, different steel and mud):
//!
//! 1. static hook load and stretch (effective tension, buoyancy factor 1 − ρ_f/ρ), 1 %;
//! 2. static wind-up φ_bit = T_bit / k_t, k_t = 1/Σ L/GJ (steady start and a damped spin-up), 1 %;
//! 3. first torsional natural frequency, top fixed / bit free: free-vibration run vs the root of
//!    the continuous-section transfer-matrix characteristic equation, 1 %;
//! 4. first axial natural frequency, top fixed / bit free, same method, 1 %;
//! 5. torsional wave travel time Σ L/c_t (c_t = √(G/ρ)) to the pipe end and to the bit, 2 %,
//!    measured against an exact method-of-characteristics (Goupillaud layered medium) solution;
//! 6. Euler load π²EI/L² (pinned–pinned) and Greenhill torque 2z·EI/L, tan z = z
//!    (clamped–clamped), from the kernel's element functions, 0.5 %.
//!
//! Runs use the direct solver, Δt = 1 ms (0.2 ms for the wave test), and no lateral DOFs (no
//! eccentricity), so each twin costs a few µs per step.

use std::f64::consts::PI;

use drilltwin::kernel::model::element::{bending_stiffness, geometric_axial, geometric_torsion};
use drilltwin::kernel::{Config, Probe, SurfaceInput, Twin};
use drilltwin::shared::config::{BitAxial, Initial, Solver, paper_sections};
use nalgebra::{DMatrix, SymmetricEigen};

/// Standard gravity used for weights, m/s² (the conventional value, as MODEL.md §9.3 uses).
const G0: f64 = 9.806_65;

// -------------------------------------------------------------------------------------------
// Independent section properties and closed forms

/// One continuous section: length, steel area, polar moment.
#[derive(Debug, Clone, Copy)]
struct Sec {
    len: f64,
    area: f64,
    polar: f64,
}

/// A string as the checker sees it: sections top to bottom plus material and mud.
#[derive(Debug, Clone)]
struct Geo {
    secs: Vec<Sec>,
    e: f64,
    g: f64,
    rho: f64,
    rho_f: f64,
}

impl Geo {
    fn from_config(cfg: &Config) -> Self {
        let secs = cfg
            .string
            .sections
            .iter()
            .map(|s| {
                let (od, id) = (s.od_mm * 1e-3, s.id_mm * 1e-3);
                Sec {
                    len: s.length_m,
                    area: PI / 4.0 * (od * od - id * id),
                    polar: PI / 32.0 * (od.powi(4) - id.powi(4)),
                }
            })
            .collect();
        let e = cfg.material.youngs_modulus_gpa * 1e9;
        Self {
            secs,
            e,
            g: e / (2.0 * (1.0 + cfg.material.poisson_ratio)),
            rho: cfg.material.density_kg_m3,
            rho_f: cfg.well.mud_density_g_cm3 * 1e3,
        }
    }

    fn length(&self) -> f64 {
        self.secs.iter().map(|s| s.len).sum()
    }

    /// Buoyed weight per length of a section, N/m: (1 − ρ_f/ρ) ρ g A.
    fn q(&self, s: &Sec) -> f64 {
        (1.0 - self.rho_f / self.rho) * self.rho * G0 * s.area
    }

    /// Buoyed weight of the whole string, N.
    fn buoyed_weight(&self) -> f64 {
        self.secs.iter().map(|s| self.q(s) * s.len).sum()
    }

    /// Static effective tension with the top fixed and bit force `wob` pushing up:
    /// returns (hook load, bit displacement) = (N(0), ∫₀ᴸ N/EA dx), integrated section by section
    /// from the bit up with N linear inside each section.
    fn static_axial(&self, wob: f64) -> (f64, f64) {
        let mut n_below = -wob;
        let mut stretch = 0.0;
        for s in self.secs.iter().rev() {
            let q = self.q(s);
            stretch += (n_below * s.len + q * s.len * s.len / 2.0) / (self.e * s.area);
            n_below += q * s.len;
        }
        (n_below, stretch)
    }

    /// Top-to-bit torsional stiffness k_t = 1/Σ L/GJ, N·m/rad.
    fn torsional_stiffness(&self) -> f64 {
        1.0 / self
            .secs
            .iter()
            .map(|s| s.len / (self.g * s.polar))
            .sum::<f64>()
    }

    /// Torsional wave speed √(G/ρ), m/s (one steel, so the same in every section).
    fn c_t(&self) -> f64 {
        (self.g / self.rho).sqrt()
    }

    /// End force of the continuous string at circular frequency `w` for a fixed top and a unit
    /// force at the top (transfer matrix of each uniform section, [[cos, sin/(Sk)], [−Sk sin, cos]]).
    /// Its zeros are the top-fixed / bit-free natural frequencies.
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
            let sk = stiff * k;
            (x, f) = (cs * x + sn / sk * f, -sk * sn * x + cs * f);
        }
        f
    }

    /// Lowest natural frequency (Hz), top fixed / bit free: first sign change of the end force,
    /// refined by bisection.
    fn first_frequency(&self, axial: bool) -> f64 {
        let dw = 1e-3;
        let mut w0 = 1e-4;
        let mut f0 = self.end_force(w0, axial);
        loop {
            let w1 = w0 + dw;
            let f1 = self.end_force(w1, axial);
            if f0 * f1 <= 0.0 {
                let (mut a, mut b, mut fa) = (w0, w1, f0);
                for _ in 0..100 {
                    let m = 0.5 * (a + b);
                    let fm = self.end_force(m, axial);
                    if fa * fm <= 0.0 {
                        b = m;
                    } else {
                        (a, fa) = (m, fm);
                    }
                }
                return 0.5 * (a + b) / (2.0 * PI);
            }
            assert!(w1 < 100.0, "no root below 100 rad/s");
            (w0, f0) = (w1, f1);
        }
    }

    /// Exact torsional response of the continuous string to a prescribed top speed `omega(t)`
    /// (bit end free), by the method of characteristics on a Goupillaud medium: every section is a
    /// pair of delay lines (down- and up-going speed waves) of `len/h` cells of travel time h/c;
    /// at each section boundary the waves scatter with the impedances Z = J√(Gρ). Returns the
    /// sample interval and the speed history at every section boundary (0 = top, last = bit).
    fn characteristics(
        &self,
        h: f64,
        t_end: f64,
        omega: impl Fn(f64) -> f64,
    ) -> (f64, Vec<Vec<f64>>) {
        let tau = h / self.c_t();
        let z: Vec<f64> = self
            .secs
            .iter()
            .map(|s| s.polar * (self.g * self.rho).sqrt())
            .collect();
        let cells: Vec<usize> = self
            .secs
            .iter()
            .map(|s| {
                let n = (s.len / h).round();
                assert!(
                    (n * h - s.len).abs() < 1e-9 * s.len.max(1.0),
                    "length {} not a multiple of {h}",
                    s.len
                );
                n as usize
            })
            .collect();
        let ns = self.secs.len();
        let mut down: Vec<Vec<f64>> = cells.iter().map(|&n| vec![0.0; n]).collect();
        let mut up: Vec<Vec<f64>> = cells.iter().map(|&n| vec![0.0; n]).collect();
        let steps = (t_end / tau).ceil() as usize;
        let mut hist = vec![Vec::with_capacity(steps + 1); ns + 1];
        let (mut d_in, mut u_in) = (vec![0.0; ns + 1], vec![0.0; ns + 1]);
        for k in 0..=steps {
            let t = k as f64 * tau;
            // Phase 1: read the waves arriving at every boundary (entered n cells ago).
            for j in 0..=ns {
                d_in[j] = if j > 0 {
                    down[j - 1][k % cells[j - 1]]
                } else {
                    0.0
                };
                u_in[j] = if j < ns { up[j][k % cells[j]] } else { 0.0 };
            }
            // Phase 2: scatter and send the outgoing waves.
            for j in 0..=ns {
                let (d_out, u_out, w) = if j == 0 {
                    let w = omega(t);
                    (w - u_in[0], 0.0, w)
                } else if j == ns {
                    // Free end: zero torque, T = −Z(d − u) = 0.
                    (0.0, d_in[j], 2.0 * d_in[j])
                } else {
                    let (za, zb) = (z[j - 1], z[j]);
                    let d_out = (2.0 * za * d_in[j] + (zb - za) * u_in[j]) / (za + zb);
                    let u_out = d_out + u_in[j] - d_in[j];
                    (d_out, u_out, d_in[j] + u_out)
                };
                if j < ns {
                    let n = cells[j];
                    down[j][k % n] = d_out;
                }
                if j > 0 {
                    let n = cells[j - 1];
                    up[j - 1][k % n] = u_out;
                }
                hist[j].push(w);
            }
        }
        (tau, hist)
    }
}

// -------------------------------------------------------------------------------------------
// Signal helpers

/// Frequency (Hz) of the largest peak of the Hann-windowed DTFT of `y` (mean removed) in
/// [f_lo, f_hi]: a fine grid search, refined by golden-section search on |X(f)|².
fn peak_frequency(y: &[f64], dt: f64, f_lo: f64, f_hi: f64) -> f64 {
    let n = y.len();
    let mean = y.iter().sum::<f64>() / n as f64;
    let yw: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(k, v)| (v - mean) * 0.5 * (1.0 - (2.0 * PI * k as f64 / (n - 1) as f64).cos()))
        .collect();
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        let w = 2.0 * PI * f * dt;
        for (k, v) in yw.iter().enumerate() {
            let (s, c) = (w * k as f64).sin_cos();
            re += v * c;
            im -= v * s;
        }
        re * re + im * im
    };
    let grid = 600;
    let df = (f_hi - f_lo) / grid as f64;
    let (mut best, mut best_p) = (f_lo, f64::NEG_INFINITY);
    for i in 0..=grid {
        let f = f_lo + i as f64 * df;
        let p = power(f);
        if p > best_p {
            (best, best_p) = (f, p);
        }
    }
    let (mut a, mut b) = (best - df, best + df);
    let r = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (c, d) = (b - r * (b - a), a + r * (b - a));
        if power(c) > power(d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// First upward crossing of `level` at or after `t_min` in a uniformly sampled series
/// (sample k at time k·dt), linearly interpolated.
fn crossing(y: &[f64], dt: f64, level: f64, t_min: f64) -> f64 {
    let k0 = (t_min / dt).floor().max(0.0) as usize;
    for k in k0.max(1)..y.len() {
        if y[k - 1] < level && y[k] >= level {
            return (k as f64 - 1.0 + (level - y[k - 1]) / (y[k] - y[k - 1])) * dt;
        }
    }
    panic!("level {level} never crossed after t = {t_min} s");
}

/// Raised-cosine ramp 0 → 1 over [t0, t0 + tau].
fn ramp(t: f64, t0: f64, tau: f64) -> f64 {
    if t <= t0 {
        0.0
    } else if t >= t0 + tau {
        1.0
    } else {
        0.5 * (1.0 - (PI * (t - t0) / tau).cos())
    }
}

fn rel(measured: f64, expected: f64) -> f64 {
    (measured - expected) / expected
}

fn check(name: &str, measured: f64, expected: f64, tol: f64) {
    let e = rel(measured, expected);
    println!(
        "{name:<58} measured {measured:>14.6} expected {expected:>14.6} error {:>+8.4} % (tol {} %) {}",
        100.0 * e,
        100.0 * tol,
        if e.abs() <= tol { "PASS" } else { "FAIL" }
    );
    assert!(
        e.abs() <= tol,
        "{name}: measured {measured} vs expected {expected} ({:+.4} %, tol {} %)",
        100.0 * e,
        100.0 * tol
    );
}

/// Run `f` on a thread with a big stack (a `Twin<N>` is large) and propagate its panic.
fn on_big_stack<R: Send + 'static>(f: impl FnOnce() -> R + Send + 'static) -> R {
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(f)
        .expect("spawn")
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}

fn twin<const N: usize>(cfg: &Config) -> Box<Twin<N>> {
    Box::new(Twin::<N>::new(cfg).expect("valid config"))
}

// -------------------------------------------------------------------------------------------
// Configurations

const RPM120: f64 = 120.0 * PI / 30.0;

/// The paper's Table 1 string (composite BHA, last collar 15 m), tool pulses off.
fn table1(elements: u32) -> Config {
    let mut c = Config::paper(true);
    c.tool.enabled = false;
    c.sim.elements = elements;
    c
}

/// Our own second geometry: 3000 m of 5" (127.0 × 108.6 mm) pipe, 150 m of 6½" (165.1 × 71.4 mm)
/// collars, an 8½" (215.9 mm) solid 0.3 m bit; E = 210 GPa, ν = 0.29, ρ = 7800 kg/m³; mud
/// 1.25 g/cm³; WOB 80 kN at 90 rpm.
fn second(elements: u32) -> Config {
    let mut c = Config::paper(false);
    let base = paper_sections(true);
    let mut pipe = base[0].clone();
    (pipe.od_mm, pipe.id_mm, pipe.length_m) = (127.0, 108.6, 3000.0);
    let mut collar = base[2].clone();
    (collar.od_mm, collar.id_mm, collar.length_m) = (165.1, 71.4, 150.0);
    let mut bit = base[base.len() - 1].clone();
    (bit.od_mm, bit.id_mm, bit.length_m) = (215.9, 0.0, 0.3);
    c.string.sections.clear();
    for s in [pipe, collar, bit] {
        c.string.sections.push(s).expect("capacity");
    }
    c.material.youngs_modulus_gpa = 210.0;
    c.material.poisson_ratio = 0.29;
    c.material.density_kg_m3 = 7800.0;
    c.well.mud_density_g_cm3 = 1.25;
    c.bit_rock.bit_diameter_mm = 215.9;
    c.operation.wob_kn = 80.0;
    c.operation.surface_rpm = 90.0;
    c.tool.enabled = false;
    c.sim.elements = elements;
    c
}

/// No damping of any kind (free vibration), no WOB harmonic, direct solver, Δt = 1 ms.
fn undamped(c: &mut Config) {
    c.damping.rayleigh_alpha_per_s = 0.0;
    c.damping.rayleigh_beta_s = 0.0;
    c.damping.mud_plastic_viscosity_pa_s = 0.0;
    c.operation.wob_amplitude_kn = 0.0;
    c.sim.solver = Solver::Direct;
    c.sim.dt_s = 1e-3;
}

// -------------------------------------------------------------------------------------------
// 1. Static hook load and stretch

fn static_axial_check<const N: usize>(label: &str, base: Config) {
    let geo = Geo::from_config(&base);
    println!(
        "[{label}] length {:.1} m, buoyancy factor {:.4}, buoyed weight {:.2} kN",
        geo.length(),
        1.0 - geo.rho_f / geo.rho,
        geo.buoyed_weight() / 1e3
    );
    for wob_kn in [base.operation.wob_kn, 0.0] {
        let mut cfg = base.clone();
        cfg.operation.wob_kn = wob_kn;
        cfg.sim.initial = Initial::Rest;
        let (hook, stretch) = geo.static_axial(wob_kn * 1e3);
        let (t0, t1) = on_big_stack(move || {
            let mut tw = twin::<N>(&cfg);
            let e0 = *tw.estimate();
            let u0 = tw.node(N - 1).expect("bit").u_m;
            // One step at zero speed and the same WOB: still the static state.
            let e1 = tw.step(&SurfaceInput::new(tw.dt(), 0.0, wob_kn * 1e3, false));
            let u1 = tw.node(N - 1).expect("bit").u_m;
            ((e0.hook_load_n, u0), (e1.hook_load_n, u1))
        });
        check(
            &format!("[{label}] hook load, WOB {wob_kn} kN (construction), N"),
            t0.0,
            hook,
            0.01,
        );
        check(
            &format!("[{label}] hook load, WOB {wob_kn} kN (one step), N"),
            t1.0,
            hook,
            0.01,
        );
        check(
            &format!("[{label}] bit displacement, WOB {wob_kn} kN, m"),
            t0.1,
            stretch,
            0.01,
        );
        check(
            &format!("[{label}] bit displacement after one step, WOB {wob_kn} kN, m"),
            t1.1,
            stretch,
            0.01,
        );
    }
}

#[test]
fn static_hook_load_and_stretch_table1() {
    let cfg = table1(128);
    let geo = Geo::from_config(&cfg);
    // MODEL.md §11.1 quotes 1562.8 kN buoyed, 1422.8 kN hook load, 6.61 m / 5.67 m stretch.
    let (h140, s140) = geo.static_axial(140e3);
    let (h0, s0) = geo.static_axial(0.0);
    println!(
        "[Table 1] derived: hook {:.1} kN @140, {:.1} kN @0; stretch {:.3} m @140, {:.3} m @0 (MODEL §11.1: 1422.8, 1562.8, 5.67, 6.61)",
        h140 / 1e3,
        h0 / 1e3,
        s140,
        s0
    );
    check(
        "[Table 1] own derivation vs MODEL §11.1 hook load @140 kN",
        h140,
        1422.8e3,
        0.01,
    );
    check(
        "[Table 1] own derivation vs MODEL §11.1 stretch @0 kN",
        s0,
        6.61,
        0.01,
    );
    static_axial_check::<128>("Table 1", cfg);
}

#[test]
fn static_hook_load_and_stretch_second_geometry() {
    static_axial_check::<64>("3000 m 5in + 150 m 6.5in DC", second(64));
}

// -------------------------------------------------------------------------------------------
// 2. Static wind-up

/// Steady start with constant bit friction (μ_c = μ_s = μ, so T_bit = μ W R_b exactly) and no
/// mud viscosity: the bit twist is −T_bit/k_t.
fn windup_steady<const N: usize>(label: &str, mut cfg: Config, mu: f64) -> f64 {
    cfg.bit_rock.mu_c = mu;
    cfg.bit_rock.mu_s = mu;
    cfg.damping.mud_plastic_viscosity_pa_s = 0.0;
    cfg.operation.wob_amplitude_kn = 0.0;
    cfg.sim.initial = Initial::Steady;
    let geo = Geo::from_config(&cfg);
    let t_bit = mu * cfg.operation.wob_kn * 1e3 * cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
    let kt = geo.torsional_stiffness();
    let expected = t_bit / kt;
    println!("[{label}] k_t = {kt:.2} N·m/rad, T_bit = {t_bit:.1} N·m, wind-up {expected:.4} rad");
    let (twist0, twist1, torque) = on_big_stack(move || {
        let mut tw = twin::<N>(&cfg);
        let e0 = *tw.estimate();
        let omega = cfg.operation.surface_rpm * PI / 30.0;
        let mut e = e0;
        for k in 1..=1000 {
            e = tw.step(&SurfaceInput::new(
                k as f64 * tw.dt(),
                omega,
                cfg.operation.wob_kn * 1e3,
                false,
            ));
        }
        (e0.bit_twist_rad, e.bit_twist_rad, e.bit_torque_nm)
    });
    check(
        &format!("[{label}] steady bit torque, N·m"),
        torque,
        t_bit,
        0.01,
    );
    check(
        &format!("[{label}] steady wind-up (initial state), rad"),
        -twist0,
        expected,
        0.01,
    );
    check(
        &format!("[{label}] steady wind-up after 1000 steps, rad"),
        -twist1,
        expected,
        0.01,
    );
    kt
}

#[test]
fn static_windup_table1() {
    let kt = windup_steady::<128>("Table 1", table1(128), 0.03);
    check(
        "[Table 1] own k_t vs MODEL §11.2 (244.0 N·m/rad)",
        kt,
        244.0,
        0.01,
    );
}

#[test]
fn static_windup_second_geometry() {
    windup_steady::<64>("3000 m 5in + 150 m 6.5in DC", second(64), 0.04);
}

/// Dynamic: from rest, spin the top up with a 5 s smooth ramp against constant bit friction,
/// with heavy stiffness-proportional damping (β_R = 1 s, ζ₁ ≈ 33 %) and no mud drag, and let it
/// settle: the bit twist must come to −T_bit/k_t and the bit speed to the top speed.
#[test]
fn dynamic_windup_table1() {
    const N: usize = 64;
    let mu = 0.03;
    let mut cfg = table1(N as u32);
    undamped(&mut cfg);
    cfg.damping.rayleigh_beta_s = 1.0;
    cfg.bit_rock.mu_c = mu;
    cfg.bit_rock.mu_s = mu;
    cfg.sim.initial = Initial::Rest;
    let geo = Geo::from_config(&cfg);
    let w = cfg.operation.wob_kn * 1e3;
    let t_bit = mu * w * cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
    let expected = t_bit / geo.torsional_stiffness();
    let (twist, speed, torque) = on_big_stack(move || {
        let mut tw = twin::<N>(&cfg);
        let dt = tw.dt();
        let mut e = *tw.estimate();
        for k in 1..=45_000 {
            let t = k as f64 * dt;
            e = tw.step(&SurfaceInput::new(
                t,
                RPM120 * ramp(t - 0.5 * dt, 0.0, 5.0),
                w,
                false,
            ));
        }
        (e.bit_twist_rad, e.bit_speed_rad_s, e.bit_torque_nm)
    });
    check(
        "[Table 1] dynamic spin-up: bit speed after 45 s, rad/s",
        speed,
        RPM120,
        0.01,
    );
    check(
        "[Table 1] dynamic spin-up: bit torque after 45 s, N·m",
        torque,
        t_bit,
        0.01,
    );
    check(
        "[Table 1] dynamic spin-up: settled wind-up, rad",
        -twist,
        expected,
        0.01,
    );
}

// -------------------------------------------------------------------------------------------
// 3 + 4. Torsional and axial natural frequencies (top fixed, bit free)

/// One free-vibration run for both: steady start with constant bit friction μ at W0 (wound up,
/// static axial state at W0), axial bit force model = applied force, then at t = 0 the WOB
/// set-point steps to 0. With W = 0 the bit carries neither force nor torque, so both the
/// torsional wind-up and the axial W0 compression are released at a constant top speed (top
/// fixed in twist and axially). The bit's speed and axial velocity are recorded for `secs`.
fn free_vibration<const N: usize>(label: &str, mut cfg: Config, mu: f64, secs: f64) {
    undamped(&mut cfg);
    cfg.bit_rock.mu_c = mu;
    cfg.bit_rock.mu_s = mu;
    cfg.bit_rock.axial_model = BitAxial::Force;
    cfg.sim.initial = Initial::Steady;
    let geo = Geo::from_config(&cfg);
    let f_t = geo.first_frequency(false);
    let f_a = geo.first_frequency(true);
    println!("[{label}] transfer matrix: torsional f1 = {f_t:.5} Hz, axial f1 = {f_a:.5} Hz");
    let omega = cfg.operation.surface_rpm * PI / 30.0;
    let (dt, speed, axial, min_speed) = on_big_stack(move || {
        let mut tw = twin::<N>(&cfg);
        let dt = tw.dt();
        let steps = (secs / dt).round() as usize;
        let every = 10;
        let (mut sp, mut ax) = (Vec::new(), Vec::new());
        let mut min_speed = f64::INFINITY;
        for k in 1..=steps {
            let e = tw.step(&SurfaceInput::new(k as f64 * dt, omega, 0.0, false));
            min_speed = min_speed.min(e.bit_speed_rad_s);
            if k % every == 0 {
                sp.push(e.bit_speed_rad_s - omega);
                ax.push(e.bit_axial_velocity_m_s);
            }
        }
        (dt * every as f64, sp, ax, min_speed)
    });
    // The bit never stops (no zero-speed stick logic involved).
    assert!(min_speed > 0.0, "bit speed reached {min_speed} rad/s");
    let amp_t = speed.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let amp_a = axial.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!(
        "[{label}] bit speed deviation amplitude {amp_t:.3} rad/s, bit axial velocity amplitude {amp_a:.3} m/s"
    );
    let ft_meas = peak_frequency(&speed, dt, 0.02, 2.0);
    let fa_meas = peak_frequency(&axial, dt, 0.02, 2.0);
    check(
        &format!("[{label}] torsional f1 (bit speed spectrum peak), Hz"),
        ft_meas,
        f_t,
        0.01,
    );
    check(
        &format!("[{label}] axial f1 (bit axial velocity spectrum peak), Hz"),
        fa_meas,
        f_a,
        0.01,
    );
}

#[test]
fn natural_frequencies_table1() {
    let geo = Geo::from_config(&table1(128));
    let (ft, fa) = (geo.first_frequency(false), geo.first_frequency(true));
    println!(
        "[Table 1] MODEL §11.4/5: torsional 0.1046 Hz (lumped bit), axial 0.1854 Hz; ours {ft:.5}, {fa:.5}"
    );
    check(
        "[Table 1] own transfer-matrix torsional f1 vs MODEL §11.4, Hz",
        ft,
        0.1046,
        0.01,
    );
    check(
        "[Table 1] own transfer-matrix axial f1 vs MODEL §11.5, Hz",
        fa,
        0.1854,
        0.01,
    );
    free_vibration::<128>("Table 1", table1(128), 0.05, 64.0);
}

#[test]
fn natural_frequencies_second_geometry() {
    free_vibration::<64>("3000 m 5in + 150 m 6.5in DC", second(64), 0.05, 64.0);
}

// -------------------------------------------------------------------------------------------
// 5. Torsional wave travel time

/// Steady rotation with no bit torque (μ = 0) and no damping; at t0 the top speed rises by ΔΩ
/// along a raised-cosine ramp of `tau`. Arrival times:
/// * at a drill-pipe node well above the first impedance step, the ramp arrives undistorted:
///   50 % crossing delay vs depth/c_t;
/// * at the pipe end (probe HwdpTop) and at the bit, where reflections from the BHA's impedance
///   steps shape the response, the kernel's 50 %-of-first-rise crossing is compared with the same
///   crossing of the exact characteristics solution, whose front is at Σ L/c_t by construction:
///   travel time = Σ L/c_t + (t_kernel − t_exact).
fn travel_time<const N: usize>(label: &str, mut cfg: Config, h_cells: f64, tau: f64) {
    undamped(&mut cfg);
    cfg.sim.dt_s = 2e-4;
    cfg.bit_rock.mu_c = 0.0;
    cfg.bit_rock.mu_s = 0.0;
    cfg.sim.initial = Initial::Steady;
    let geo = Geo::from_config(&cfg);
    let c = geo.c_t();
    let omega0 = cfg.operation.surface_rpm * PI / 30.0;
    let d_omega = 2.0;
    let t0 = 0.1;
    let l_pipe = geo.secs[0].len;
    let l_total = geo.length();
    let t_end = t0 + tau + l_total / c * 1.25;
    let top = move |t: f64| omega0 + d_omega * ramp(t, t0, tau);
    let wob = cfg.operation.wob_kn * 1e3;
    let (dt, mid_depth, mid, pipe_end_depth, pipe_end, bit) = on_big_stack(move || {
        let mut tw = twin::<N>(&cfg);
        let dt = tw.dt();
        // A drill-pipe node near mid-pipe.
        let depth = tw.model().depth;
        let mid_node = (0..N)
            .min_by(|&a, &b| {
                (depth[a] - 0.5 * l_pipe)
                    .abs()
                    .total_cmp(&(depth[b] - 0.5 * l_pipe).abs())
            })
            .expect("nodes");
        let steps = (t_end / dt).ceil() as usize;
        let (mut m, mut p, mut b) = (vec![0.0], vec![0.0], vec![0.0]);
        let mut pe_depth = 0.0;
        for k in 1..=steps {
            // Speed is held over a step: sample the ramp at mid-step.
            tw.step(&SurfaceInput::new(
                k as f64 * dt,
                top((k as f64 - 0.5) * dt),
                wob,
                false,
            ));
            m.push(tw.node(mid_node).expect("node").speed_rad_s - omega0);
            let pe = tw.probe(Probe::HwdpTop);
            pe_depth = pe.depth_m;
            p.push(pe.speed_rad_s - omega0);
            b.push(tw.probe(Probe::Bit).speed_rad_s - omega0);
        }
        (dt, depth[mid_node], m, pe_depth, p, b)
    });
    assert!(
        (pipe_end_depth - l_pipe).abs() < 1e-6 * l_pipe,
        "probe at {pipe_end_depth} m, pipe end {l_pipe} m"
    );

    // Mid-pipe: undistorted ramp, half-amplitude delay.
    let t_top_half = t0 + tau / 2.0;
    let t_mid = crossing(&mid, dt, 0.5 * d_omega, 0.0) - t_top_half;
    check(
        &format!("[{label}] travel time to mid-pipe node at {mid_depth:.1} m, s"),
        t_mid,
        mid_depth / c,
        0.02,
    );

    // Pipe end and bit against the exact solution.
    let (tau_c, hist) = geo.characteristics(h_cells, t_end, |t| top(t) - omega0);
    let pipe_end_exact = &hist[1];
    let bit_exact = &hist[geo.secs.len()];
    for (name, kernel, exact, expected) in [
        (
            "pipe end (HwdpTop probe)",
            &pipe_end,
            pipe_end_exact,
            l_pipe / c,
        ),
        ("bit", &bit, bit_exact, l_total / c),
    ] {
        // Level: half of the exact response's maximum within the first ramp time after the front.
        let k_front = (t0 + expected) / tau_c;
        let k_lo = k_front.floor() as usize;
        let k_hi = ((t0 + expected + tau) / tau_c).ceil() as usize;
        let peak = exact[k_lo..=k_hi.min(exact.len() - 1)]
            .iter()
            .fold(0.0f64, |m, v| m.max(*v));
        let level = 0.5 * peak;
        let t_ex = crossing(exact, tau_c, level, 0.0);
        let t_k = crossing(kernel, dt, level, 0.0);
        // The exact solution is identically zero before its front.
        let before = exact[..k_lo.saturating_sub(1)]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            before < 1e-9,
            "exact solution nonzero before its front: {before}"
        );
        println!(
            "[{label}] {name}: level {level:.4} rad/s; exact crossing {t_ex:.4} s, kernel crossing {t_k:.4} s, exact front {:.4} s",
            t0 + expected
        );
        check(
            &format!("[{label}] torsional travel time surface → {name}, s"),
            expected + (t_k - t_ex),
            expected,
            0.02,
        );
    }
}

#[test]
fn torsional_travel_time_table1() {
    let geo = Geo::from_config(&table1(256));
    let t = geo.length() / geo.c_t();
    println!(
        "[Table 1] Σ L/c_t = {t:.4} s (c_t = {:.1} m/s); MODEL §11.3: 1.716 s",
        geo.c_t()
    );
    check("[Table 1] own Σ L/c_t vs MODEL §11.3, s", t, 1.716, 0.02);
    travel_time::<256>("Table 1", table1(256), 0.1, 0.2);
}

#[test]
fn torsional_travel_time_second_geometry() {
    travel_time::<128>("3000 m 5in + 150 m 6.5in DC", second(128), 0.1, 0.2);
}

// -------------------------------------------------------------------------------------------
// 6. Geometric stiffness: Euler buckling and Greenhill torque from the element functions

/// Assemble n equal elements of a lateral 8×8 element matrix into a global (n+1)·4 matrix
/// (node DOFs [v, w, θy, θz]), then keep the free DOFs.
fn assemble(
    n: usize,
    elem: impl Fn() -> drilltwin::kernel::model::element::M8,
    free: &[usize],
) -> DMatrix<f64> {
    let dofs = 4 * (n + 1);
    let mut k = DMatrix::<f64>::zeros(dofs, dofs);
    let m = elem();
    for e in 0..n {
        for a in 0..8 {
            for b in 0..8 {
                k[(4 * e + a, 4 * e + b)] += m[(a, b)];
            }
        }
    }
    DMatrix::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])])
}

/// Largest |μ| of K φ = (1/μ)·G φ, K symmetric positive definite: eigenvalues of L⁻¹ G L⁻ᵀ.
fn largest_inverse_eigen(k: DMatrix<f64>, g: DMatrix<f64>) -> f64 {
    let l = k.cholesky().expect("K positive definite").l();
    let li = l.clone().try_inverse().expect("L invertible");
    let a = &li * g * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    SymmetricEigen::new(a)
        .eigenvalues
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

#[test]
fn euler_buckling_pinned_pinned() {
    // 229-mm collar span of 11 m (MODEL §11.8: P_E = 2.22 MN).
    let (od, id, len): (f64, f64, f64) = (0.2286, 0.0762, 11.0);
    let ei = 206e9 * PI / 64.0 * (od.powi(4) - id.powi(4));
    let n = 24;
    let l = len / n as f64;
    // Pinned–pinned: v = w = 0 at both ends, rotations free.
    let fixed = [0, 1, 4 * n, 4 * n + 1];
    let free: Vec<usize> = (0..4 * (n + 1)).filter(|d| !fixed.contains(d)).collect();
    let k = assemble(n, || bending_stiffness(ei, l), &free);
    // Unit tension: K_G(1); compression P buckles when K − P K_G(1) is singular.
    let g = assemble(n, || geometric_axial(1.0, 1.0, l), &free);
    let p_cr = 1.0 / largest_inverse_eigen(k, g);
    let expected = PI * PI * ei / (len * len);
    println!(
        "Euler load of an 11 m 229-mm collar: {:.4} MN (MODEL §11.8: 2.22 MN)",
        expected / 1e6
    );
    check(
        "Euler load π²EI/L², pinned–pinned, 24 elements, N",
        p_cr,
        expected,
        0.005,
    );
}

#[test]
fn greenhill_torque_clamped_clamped() {
    // Own derivation: with u = v + i w, EI u'''' − i T u''' = 0 gives u = A + Bx + Cx² + D e^{iκx},
    // κ = T/EI; clamping both ends leads to 2(1 − e^{iκL}) + iκL(1 + e^{iκL}) = 0, i.e.
    // tan z = z with z = κL/2. First root z ∈ (π, 3π/2) by bisection on sin z − z cos z.
    let f = |z: f64| z.sin() - z * z.cos();
    let (mut a, mut b) = (PI, 1.5 * PI);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(a) * f(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    let coeff = a + b; // 2z
    println!("Greenhill coefficient 2z = {coeff:.5} (MODEL §2.2: 8.9868)");
    let (ei, len) = (3.0e7, 12.0);
    let n = 40;
    let l = len / n as f64;
    // Clamped–clamped: all lateral DOFs zero at both ends.
    let free: Vec<usize> = (4..4 * n).collect();
    let k = assemble(n, || bending_stiffness(ei, l), &free);
    let g = assemble(n, || geometric_torsion(1.0, l), &free);
    let t_cr = 1.0 / largest_inverse_eigen(k, g);
    check(
        "Greenhill torque 2z·EI/L, clamped–clamped, 40 elements, N·m",
        t_cr,
        coeff * ei / len,
        0.005,
    );
    check(
        "own Greenhill coefficient vs MODEL §2.2 8.9868",
        coeff,
        8.9868,
        0.005,
    );
}

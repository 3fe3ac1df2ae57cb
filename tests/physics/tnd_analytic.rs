//! The soft-string torque-and-drag model (`drilltwin tnd`) against closed forms (issue 13):
//!
//! * a straight slant section of constant inclination i: pick-up / slack-off hook load
//!   `T = T_bit + q L (cos i ± μ sin i)`, rotating off-bottom torque `μ q sin i L r`;
//! * a weightless string through a constant-curvature bend of total angle Δθ (the capstan):
//!   `T_out = T_in e^{±μ Δθ}`, rotating torque `μ T_in Δθ r`;
//! * a horizontal section: drag `μ q L`;
//! * tension and weight together in a build and a drop of constant curvature (closed forms
//!   of the linear ODE, Aadnøy & Andersen 2001).
//!
//! Each is asserted to 1e-6 relative (the brief asks ≤ 1 %): these cases are exact for the
//! model's integration, so anything looser would hide an error. Wrong physics (a missing
//! cos i, friction on the wrong sign, tension not in the normal force) moves them by 10–60 %.
//! Also: buoyed weight from the config (ρ, mud, linear mass), a config-driven case through a
//! bend, and the overlay fit on a synthetic trip at a known μ with noise.

use std::f64::consts::PI;

use drilltwin::host::study::tnd::model::{Component, Friction, Motion, Tnd};
use drilltwin::host::study::tnd::overlay::{self, Point};
use drilltwin::kernel::well::{Hole, WellPath};
use drilltwin::shared::config::Config;

const DEG: f64 = PI / 180.0;

fn model(stations: &[[f64; 3]], q: f64, r: f64, length: f64) -> Tnd {
    Tnd {
        path: WellPath::from_stations(stations).unwrap(),
        hole: Hole::from_config(&Config::default()).unwrap(),
        components: vec![Component {
            name: "pipe".into(),
            length_m: length,
            weight_n_m: q,
            contact_radius_m: r,
        }],
        pipe_adjustable: false,
        max_element_m: 10.0,
        block_weight_n: 0.0,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

fn solve(t: &Tnd, tension: f64, m: Motion, mu: f64) -> (f64, f64) {
    let l = t
        .solve(
            t.string_length_m(),
            tension,
            0.0,
            m,
            Friction::Uniform(mu),
            None,
        )
        .unwrap();
    (l.hook_load_n, l.surface_torque_nm)
}

#[test]
fn slant_section_hook_load_and_torque() {
    // 3000 m at 35°, q = 300 N/m, tool joints r = 0.0841 m, 20 kN below the section.
    let (l, inc, q, r, t_bit, mu) = (3000.0, 35.0, 300.0, 0.0841, 20e3, 0.3);
    let t = model(&[[0.0, inc, 0.0], [l, inc, 0.0]], q, r, l);
    let (c, s) = ((inc * DEG).cos(), (inc * DEG).sin());
    let up = t_bit + q * l * (c + mu * s);
    let down = t_bit + q * l * (c - mu * s);
    let (h_up, _) = solve(&t, t_bit, Motion::PickUp, mu);
    let (h_down, _) = solve(&t, t_bit, Motion::SlackOff, mu);
    let (h_rot, m_rot) = solve(&t, t_bit, Motion::Rotating, mu);
    println!(
        "slant: pick-up {h_up:.3} N (closed form {up:.3}), slack-off {h_down:.3} ({down:.3}), torque {m_rot:.4} N.m"
    );
    assert!(rel(h_up, up) < 1e-6, "pick-up {h_up} vs {up}");
    assert!(rel(h_down, down) < 1e-6, "slack-off {h_down} vs {down}");
    assert!(rel(h_rot, t_bit + q * l * c) < 1e-6);
    let torque = mu * q * s * l * r;
    assert!(rel(m_rot, torque) < 1e-6, "torque {m_rot} vs {torque}");
}

#[test]
fn capstan_through_a_constant_curvature_bend() {
    // Weightless string, 100 kN in, through a 60° build over 600 m (3°/30 m), and through a
    // 3-D bend (30° → 75° inclination while turning 0 → 120° azimuth).
    let (t_in, mu, r) = (100e3, 0.25, 0.08);
    for stations in [
        [[0.0, 0.0, 0.0], [600.0, 60.0, 0.0]],
        [[0.0, 30.0, 0.0], [1200.0, 75.0, 120.0]],
    ] {
        let t = model(&stations, 0.0, r, stations[1][0]);
        let a = drilltwin::shared::config::tangent(stations[0][1] * DEG, stations[0][2] * DEG);
        let b = drilltwin::shared::config::tangent(stations[1][1] * DEG, stations[1][2] * DEG);
        let theta = drilltwin::shared::config::dogleg_rad(&a, &b);
        let (up, _) = solve(&t, t_in, Motion::PickUp, mu);
        let (down, _) = solve(&t, t_in, Motion::SlackOff, mu);
        let (rot, m) = solve(&t, t_in, Motion::Rotating, mu);
        let want_up = t_in * (mu * theta).exp();
        let want_down = t_in * (-mu * theta).exp();
        println!(
            "capstan {:.2} deg: out {up:.3} N (e^(mu theta) {want_up:.3}), in {down:.3} ({want_down:.3})",
            theta / DEG
        );
        assert!(rel(up, want_up) < 1e-6, "{up} vs {want_up}");
        assert!(rel(down, want_down) < 1e-6, "{down} vs {want_down}");
        assert!(rel(rot, t_in) < 1e-9);
        assert!(rel(m, mu * t_in * theta * r) < 1e-6, "{m}");
    }
}

/// Weight and tension together in a vertical-plane bend of radius R (Aadnøy & Andersen's
/// closed forms, derived here): with the string in tension, the normal force per length is
/// `T/R − w sin i` in a build (tension pulls to the high side, weight to the low side) and
/// `T/R + w sin i` in a drop. Going up (pick-up, μ; slack-off: −μ), in terms of the
/// inclination i:
///
/// * build (i grows downhole): `dT/di + μT = R w (μ sin i − cos i)`, so
///   `T_top = (T_bot − R w F(i_bot)) e^{μ(i_bot − i_top)} + R w F(i_top)`,
///   `F(i) = [(μ² − 1) sin i − 2μ cos i] / (1 + μ²)`;
/// * drop (i shrinks downhole): `dT/di − μT = R w (cos i + μ sin i)`, so
///   `T_top = (T_bot − R w G(i_bot)) e^{μ(i_top − i_bot)} + R w G(i_top)`,
///   `G(i) = [(1 − μ²) sin i − 2μ cos i] / (1 + μ²)`.
///
/// A wrong sign between the tension and the weight term moves these by ≈ 5 %.
#[test]
fn bend_with_weight_closed_form() {
    let (w, t_bot, l) = (300.0, 300e3, 600.0);
    let r_bend = l / (60.0 * DEG);
    let f = |mu: f64, i: f64| ((mu * mu - 1.0) * i.sin() - 2.0 * mu * i.cos()) / (1.0 + mu * mu);
    let g = |mu: f64, i: f64| ((1.0 - mu * mu) * i.sin() - 2.0 * mu * i.cos()) / (1.0 + mu * mu);
    for mu in [0.2, 0.35] {
        let build = model(&[[0.0, 0.0, 0.0], [l, 60.0, 0.0]], w, 0.08, l);
        let drop = model(&[[0.0, 60.0, 0.0], [l, 0.0, 0.0]], w, 0.08, l);
        let (ib, it) = (60.0 * DEG, 0.0);
        for (m, sm) in [(Motion::PickUp, mu), (Motion::SlackOff, -mu)] {
            let want =
                (t_bot - r_bend * w * f(sm, ib)) * (sm * (ib - it)).exp() + r_bend * w * f(sm, it);
            let (got, _) = solve(&build, t_bot, m, mu);
            println!("build mu {mu} {m:?}: {got:.3} N, closed form {want:.3}");
            assert!(rel(got, want) < 1e-6, "build {m:?} {got} vs {want}");
            // Drop: bottom at 0°, top at 60°.
            let (ib2, it2) = (0.0, 60.0 * DEG);
            let want = (t_bot - r_bend * w * g(sm, ib2)) * (sm * (it2 - ib2)).exp()
                + r_bend * w * g(sm, it2);
            let (got, _) = solve(&drop, t_bot, m, mu);
            println!("drop mu {mu} {m:?}: {got:.3} N, closed form {want:.3}");
            assert!(rel(got, want) < 1e-6, "drop {m:?} {got} vs {want}");
        }
    }
}

#[test]
fn horizontal_section_drag() {
    let (l, q, mu, t_bit) = (2000.0, 250.0, 0.35, 50e3);
    let t = model(&[[0.0, 90.0, 45.0], [l, 90.0, 45.0]], q, 0.08, l);
    let (up, _) = solve(&t, t_bit, Motion::PickUp, mu);
    let (down, _) = solve(&t, t_bit, Motion::SlackOff, mu);
    let (rot, m) = solve(&t, t_bit, Motion::Rotating, mu);
    assert!(rel(up, t_bit + mu * q * l) < 1e-6, "{up}");
    assert!(rel(down, t_bit - mu * q * l) < 1e-6, "{down}");
    assert!(rel(rot, t_bit) < 1e-9);
    assert!(rel(m, mu * q * l * 0.08) < 1e-6);
}

/// The config path: buoyed weight `m g (1 − ρ_mud/ρ_steel)` per section, with a section's
/// `linear_mass_kg_m` in place of ρA, in a vertical well (hook load = buoyed weight for any μ).
#[test]
fn config_string_is_buoyed() {
    let text = "[[string.sections]]\nname='p'\nkind='pipe'\nod_mm=127.0\nid_mm=108.61\nlength_m=3000.0\nlinear_mass_kg_m=29.0\n\
                [[string.sections]]\nname='b'\nkind='bit'\nod_mm=215.9\nid_mm=0.0\nlength_m=0.3\n\
                [bit_rock]\nbit_diameter_mm=215.9\n[tool]\nenabled=false\n[well]\nmud_density_g_cm3=1.2\n";
    let cfg = drilltwin::host::config_file::parse(text, "t").unwrap();
    let t = Tnd::from_config(&cfg).unwrap();
    let k_b = 1.0 - 1200.0 / 7850.0;
    let bit_mass = 7850.0 * PI / 4.0 * 0.2159f64.powi(2) * 0.3;
    let want = k_b * 9.80665 * (29.0 * 3000.0 + bit_mass);
    for m in [Motion::PickUp, Motion::SlackOff, Motion::Rotating] {
        let (h, torque) = solve(&t, 0.0, m, 0.3);
        assert!(rel(h, want) < 1e-9, "{m:?}: {h} vs {want}");
        assert_eq!(torque, 0.0);
    }
}

/// A config with a build: pick-up > rotating > slack-off; the rotating hook load is the buoyed
/// weight projected on the vertical (∫ q cos i ds = q · TVD for one section) whatever μ; drag
/// and torque grow with μ; the bit-depth sweep shortens the pipe.
#[test]
fn deviated_config_orders_and_projects() {
    let text = "[[string.sections]]\nname='p'\nkind='pipe'\nod_mm=139.7\nid_mm=121.4\nlength_m=3000.0\n\
                [[string.sections]]\nname='b'\nkind='bit'\nod_mm=333.4\nid_mm=0.0\nlength_m=0.4\n\
                [tool]\nenabled=false\n\
                [well]\nsurvey=[[0.0,0.0,0.0],[500.0,0.0,0.0],[1100.0,60.0,0.0],[4000.0,60.0,0.0]]\n";
    let cfg = drilltwin::host::config_file::parse(text, "t").unwrap();
    let t = Tnd::from_config(&cfg).unwrap();
    let d = t.string_length_m();
    let l2 = t
        .depth_loads(d, 100e3, 1e3, Friction::Uniform(0.2))
        .unwrap();
    let l3 = t
        .depth_loads(d, 100e3, 1e3, Friction::Uniform(0.3))
        .unwrap();
    assert!(l3.pick_up_n > l2.pick_up_n && l2.pick_up_n > l2.rotating_n);
    assert!(l2.rotating_n > l2.slack_off_n && l2.slack_off_n > l3.slack_off_n);
    assert!(l3.off_bottom_torque_nm > l2.off_bottom_torque_nm && l2.off_bottom_torque_nm > 0.0);
    assert!((l2.rotating_n - l3.rotating_n).abs() < 1e-6);
    assert!((l2.drilling_n - (l2.rotating_n - 100e3)).abs() < 1e-6);
    // Rotating hook load = q_pipe · TVD(bit − 0.4) + bit weight · cos 60°.
    let k_b = 1.0 - 1800.0 / 7850.0;
    let q = k_b * 7850.0 * 9.80665 * PI / 4.0 * (0.1397f64.powi(2) - 0.1214f64.powi(2));
    let q_bit = k_b * 7850.0 * 9.80665 * PI / 4.0 * 0.3334f64.powi(2);
    let tvd_pipe = t.path.at(d - 0.4).tvd;
    let want = q * tvd_pipe + q_bit * 0.4 * 0.5;
    assert!(
        rel(l2.rotating_n, want) < 1e-9,
        "{} vs {want}",
        l2.rotating_n
    );
    // A shallower bit: the pipe is shortened.
    let shallow = t
        .depth_loads(1000.0, 0.0, 0.0, Friction::Uniform(0.2))
        .unwrap();
    assert!(shallow.rotating_n < l2.rotating_n);
    assert!(
        t.depth_loads(0.1, 0.0, 0.0, Friction::Uniform(0.2))
            .is_err()
    );
    assert!(
        t.depth_loads(4100.0, 0.0, 0.0, Friction::Uniform(0.2))
            .is_err()
    );
}

/// The overlay fit on a synthetic trip built from the model at a known μ with noise: a trip
/// out from 3000 m to 600 m at 0.4 m/s and back in, 1 Hz, 10 kN Gaussian noise on the hook
/// load; plus rotating, on-bottom and stationary samples with wrong loads that must be left
/// out. The fit recovers μ per direction within 0.01.
#[test]
fn overlay_fit_recovers_a_known_friction_factor() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/deviated.toml"
    ))
    .unwrap();
    let cfg = drilltwin::host::config_file::parse(&text, "deviated").unwrap();
    let tnd = Tnd::from_config(&cfg).unwrap();
    let (mu_out, mu_in) = (0.27, 0.22);
    // Deterministic noise: xorshift + Box–Muller.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut noise = move |sigma: f64| {
        let (u1, u2) = (uniform().max(1e-300), uniform());
        sigma * (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    };
    let mut csv = String::from("t_s,bit_depth_m,hookload_kn,surface_rpm,wob_kn\n");
    let mut t = 0.0;
    let mut row = |t: f64, d: f64, h_n: f64, rpm: f64, wob: f64| {
        csv.push_str(&format!("{t},{d},{},{rpm},{wob}\n", h_n / 1e3));
    };
    let hook = |d: f64, m: Motion, mu: f64| {
        tnd.solve(d, 0.0, 0.0, m, Friction::Uniform(mu), None)
            .unwrap()
            .hook_load_n
    };
    // Rotating on bottom before the trip (left out: rotating, on bottom).
    for _ in 0..60 {
        row(t, 3000.0, 999e3, 120.0, 150.0);
        t += 1.0;
    }
    // Trip out.
    let mut d = 3000.0;
    while d > 600.0 {
        row(
            t,
            d,
            hook(d, Motion::PickUp, mu_out) + noise(10e3),
            0.0,
            0.0,
        );
        t += 1.0;
        d -= 0.4;
    }
    // Stationary in slips-like pause (left out: not moving).
    for _ in 0..120 {
        row(t, 600.0, 5e3, 0.0, 0.0);
        t += 1.0;
    }
    // Trip in.
    while d < 3000.0 {
        row(
            t,
            d,
            hook(d, Motion::SlackOff, mu_in) + noise(10e3),
            0.0,
            0.0,
        );
        t += 1.0;
        d += 0.4;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("trip.csv");
    std::fs::write(&path, csv).unwrap();
    let o = overlay::read(&path, None).unwrap();
    assert_eq!(o.rotating, 60);
    assert!(o.stationary >= 100, "{}", o.stationary);
    assert!(o.pick_up.len() > 5500 && o.slack_off.len() > 5500);
    let up = overlay::fit(&tnd, &o.pick_up, Motion::PickUp)
        .unwrap()
        .unwrap();
    let down = overlay::fit(&tnd, &o.slack_off, Motion::SlackOff)
        .unwrap()
        .unwrap();
    println!(
        "fit: pick-up mu {:.4} (true {mu_out}, RMS {:.2} kN), slack-off mu {:.4} (true {mu_in}, RMS {:.2} kN)",
        up.mu,
        up.rms_n / 1e3,
        down.mu,
        down.rms_n / 1e3
    );
    assert!((up.mu - mu_out).abs() < 0.01, "{}", up.mu);
    assert!((down.mu - mu_in).abs() < 0.01, "{}", down.mu);
    // The residual is the noise.
    assert!((up.rms_n / 10e3 - 1.0).abs() < 0.1 && (down.rms_n / 10e3 - 1.0).abs() < 0.1);
    let _: Option<Point> = o.pick_up.first().copied();
}

//! The well path (issue 13): minimum curvature against a survey computed by hand, positions to
//! 1 mm; interpolation between stations on an exact circular arc; the example configs' paths.

use drilltwin::kernel::well::{Well, WellPath};
use drilltwin::shared::config::Config;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Stations (MD m, inc °, azi °): (0, 0, 0) tie-on, (500, 0, 0), (800, 30, 45), (1100, 45, 90).
///
/// Hand computation (minimum curvature, ΔN = ΔL/2 (sin i1 cos a1 + sin i2 cos a2) RF, ΔE the
/// same with sin a, ΔTVD = ΔL/2 (cos i1 + cos i2) RF, RF = (2/β) tan(β/2),
/// cos β = cos(i2 − i1) − sin i1 sin i2 (1 − cos(a2 − a1))):
///
/// * 0 → 500: β = 0, RF = 1, ΔTVD = 500.
/// * 500 → 800 (ΔL 300): cos β = cos 30° = 0.866025404, β = 30° = 0.523598776 rad,
///   RF = 3.819718634 · tan 15° = 3.819718634 · 0.267949192 = 1.023490523;
///   sin i2 cos a2 = sin i2 sin a2 = 0.5 · 0.707106781 = 0.353553391;
///   ΔN = ΔE = 150 · 0.353553391 · 1.023490523 = 54.2788;
///   ΔTVD = 150 · (1 + 0.866025404) · 1.023490523 = 286.4789.
///   At 800 m: N 54.2788, E 54.2788, TVD 786.4789; DLS 30°/300 m = 3.0°/30 m.
/// * 800 → 1100 (ΔL 300): cos β = cos 15° − 0.5 · 0.707106781 · (1 − cos 45°)
///   = 0.965925826 − 0.353553391 · 0.292893219 = 0.862372436, β = 0.530859125 rad (30.416°),
///   RF = (2/0.530859125) · tan(0.265429563) = 1.024165526;
///   ΔN = 150 · (0.353553391 + 0.707106781 · cos 90° = 0) · 1.024165526 = 54.3146;
///   ΔE = 150 · (0.353553391 + 0.707106781) · 1.024165526 = 162.9437;
///   ΔTVD = 150 · (0.866025404 + 0.707106781) · 1.024165526 = 241.6722.
///   At 1100 m: N 108.5934, E 217.2225, TVD 1028.1511; DLS 30.416°/300 m = 3.0416°/30 m.
#[test]
fn minimum_curvature_matches_the_hand_computation_to_1_mm() {
    let path =
        WellPath::from_stations(&[[500.0, 0.0, 0.0], [800.0, 30.0, 45.0], [1100.0, 45.0, 90.0]])
            .expect("valid survey");
    assert_eq!(path.stations(), 4, "tie-on at MD 0 implied");
    let expect = [
        (500.0, 0.0, 0.0, 500.0, 0.0),
        (800.0, 54.2788, 54.2788, 786.4789, 3.0),
        (1100.0, 108.5934, 217.2225, 1028.1511, 3.0416),
    ];
    for (md, n, e, tvd, _) in expect {
        let p = path.at(md);
        for (what, got, want) in [
            ("north", p.north, n),
            ("east", p.east, e),
            ("tvd", p.tvd, tvd),
        ] {
            assert!(
                (got - want).abs() <= 1e-3,
                "MD {md}: {what} {got:.4} m, hand computation {want:.4} m"
            );
        }
    }
    // Inclination and azimuth at the stations come back as surveyed; the DLS of each interval
    // (just above its lower station) is the hand computation's.
    let p = path.at(800.0);
    assert!((p.inc - 30.0 * DEG).abs() < 1e-12 && (p.azi - 45.0 * DEG).abs() < 1e-12);
    for (md, .., dls) in expect.iter().skip(1) {
        let q = path.at(md - 1.0);
        assert!(
            (q.dls_deg_per_30m() - dls).abs() < 1e-4,
            "{md}: {}",
            q.dls_deg_per_30m()
        );
    }
}

/// Between stations the path is the arc itself: on a 3°/30 m build from vertical (radius
/// R = 30/(3° in rad) = 572.958 m) the point s metres into the build is at
/// N = R (1 − cos(s/R)), TVD = 1500 + R sin(s/R), inclination s/R.
#[test]
fn interpolation_follows_the_arc() {
    let path = WellPath::from_stations(&[[1500.0, 0.0, 0.0], [2100.0, 60.0, 0.0]]).unwrap();
    let r = 30.0 / (3.0 * DEG);
    for s in [0.0, 1.0, 77.7, 300.0, 599.0, 600.0] {
        let p = path.at(1500.0 + s);
        let phi = s / r;
        assert!((p.north - r * (1.0 - phi.cos())).abs() < 1e-9, "{s}");
        assert!((p.tvd - (1500.0 + r * phi.sin())).abs() < 1e-9, "{s}");
        assert!((p.inc - phi).abs() < 1e-12);
        if s > 0.0 {
            assert!((p.dls_deg_per_30m() - 3.0).abs() < 1e-9);
        }
    }
}

/// A configuration's well: the path and hole the kernel offers per node, on the deviated
/// example.
#[test]
fn deviated_example_well() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/deviated.toml"
    ))
    .unwrap();
    let cfg = drilltwin::host::config_file::parse(&text, "examples/deviated.toml").unwrap();
    let well = Well::from_config(&cfg).unwrap();
    let bit = well.at(cfg.string_length_m());
    assert!((bit.path.inc - 60.0 * DEG).abs() < 1e-9);
    assert!(!bit.hole.cased);
    assert!(well.at(1000.0).hole.cased);
    // TVD at the bit: 1500 + R sin 60° + (MD − 2100) cos 60°.
    let r = 30.0 / (3.0 * DEG);
    let tvd = 1500.0 + r * (60.0 * DEG).sin() + (cfg.string_length_m() - 2100.0) * 0.5;
    assert!((bit.path.tvd - tvd).abs() < 1e-6, "{} {tvd}", bit.path.tvd);
    // No survey: vertical everywhere.
    let v = Well::from_config(&Config::default()).unwrap();
    assert_eq!(v.at(5000.0).path.tvd, 5000.0);
}

/// `linear_mass_kg_m` sets a section's mass and buoyed weight per length in the kernel's model
/// (stiffness stays the body's); without it the model is the body's ρA, as before.
#[test]
fn linear_mass_sets_mass_and_weight_per_length() {
    use drilltwin::kernel::model::Model;
    let base = Config::default();
    let mut heavy = base.clone();
    heavy.string.sections[0].linear_mass_kg_m = Some(40.0);
    let (a, b) = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            (
                Model::<32>::new(&{
                    let mut c = base;
                    c.sim.elements = 32;
                    c
                })
                .unwrap()
                .elem[0],
                Model::<32>::new(&{
                    let mut c = heavy;
                    c.sim.elements = 32;
                    c
                })
                .unwrap()
                .elem[0],
            )
        })
        .unwrap()
        .join()
        .unwrap();
    // Paper pipe body 139.7 × 121.4 mm: ρA = 7850 · π/4 · (0.1397² − 0.1214²) = 29.46 kg/m.
    assert!((a.rho_a - 29.46).abs() < 0.01, "{}", a.rho_a);
    assert!((b.rho_a - 40.0).abs() < 1e-12);
    let k_b = 1.0 - 1800.0 / 7850.0;
    assert!((b.q - k_b * 9.80665 * 40.0).abs() < 1e-9);
    assert_eq!(a.ea, b.ea);
}

//! The string in the curved hole (issue 13 item 2) on `examples/deviated.toml` at N = 64: the
//! dynamic twin against the static soft-string model of another family (`drilltwin tnd`,
//! Johancsik et al. 1984), and where its contacts are.
//!
//! * static hook load (at rest, bit on bottom at W0, and after 1 s at rest) against tnd's hook
//!   load without axial drag, within 2 % (a vertical-hole twin gives the string's whole
//!   buoyed weight: +30 %);
//! * contact where it should be, at rest: every node of the 60° hold on the low side, the
//!   tensioned string in the build on its inside (high side), the vertical cased section above the kick-off free;
//!   and no drop from the centre line at t = 0: the static state is the balance on the wall
//!   (lateral speeds stay below 1 mm/s over the first second; without the static Newton of
//!   `static_state.rs` the near-bit nodes reach 30 m/s in the first step, measured).
//!
//! Not here (measured and reported instead, see the branch report): the rotating off-bottom
//! torque and the trip's pick-up / slack-off lines.

use std::path::Path;

use drilltwin::host::config_file;
use drilltwin::host::study::tnd::model::{Friction, Motion, Tnd};
use drilltwin::kernel::{Config, Health, SurfaceInput, Twin};
use drilltwin::shared::config::Initial;

use crate::common::{big_stack, twin};

const N: usize = 64;

fn deviated() -> Config {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/deviated.toml");
    let (mut cfg, _) = config_file::load(Some(&path)).expect("examples/deviated.toml");
    cfg.sim.elements = N as u32;
    cfg
}

fn tnd(cfg: &Config) -> Tnd {
    Tnd::from_config(cfg).expect("tnd of the deviated example")
}

/// Mean surface torque and hook load over the last `avg_s` of `secs` at constant input.
fn hold(t: &mut Twin<N>, secs: f64, avg_s: f64, rad_s: f64, wob: f64) -> (f64, f64, f64) {
    let steps = (secs / t.dt()).round() as u64;
    let avg = (avg_s / t.dt()).round() as u64;
    let (mut tq, mut hk, mut unc) = (0.0, 0.0, 0.0);
    for k in 1..=steps {
        let e = t.step(&SurfaceInput::new(t.time() + t.dt(), rad_s, wob, false));
        if e.health.has(Health::NOT_CONVERGED) {
            unc += 1.0;
        }
        if k > steps - avg {
            tq += e.surface_torque_nm / avg as f64;
            hk += e.hook_load_n / avg as f64;
        }
    }
    (tq, hk, unc)
}

#[test]
fn static_hook_load_matches_tnd_within_2_percent() {
    big_stack(|| {
        let mut cfg = deviated();
        cfg.sim.initial = Initial::Rest;
        let mut t = twin::<N>(&cfg);
        let m = tnd(&cfg);
        let w0 = cfg.operation.wob_kn * 1e3;
        let reference = m
            .solve(
                m.string_length_m(),
                -w0,
                0.0,
                Motion::Rotating,
                Friction::Configured,
                None,
            )
            .expect("tnd solve")
            .hook_load_n;
        let at_start = t.estimate().hook_load_n;
        let (_, after, _) = hold(&mut t, 1.0, 0.2, 0.0, w0);
        println!(
            "static hook load: twin {at_start:.0} N, after 1 s {after:.0} N; tnd {reference:.0} N"
        );
        for h in [at_start, after] {
            assert!(
                (h - reference).abs() <= 0.02 * reference,
                "twin {h} vs tnd {reference}"
            );
        }
    });
}

#[test]
fn the_string_rests_on_the_low_side_of_the_hold_and_the_inside_of_the_build() {
    big_stack(|| {
        let mut cfg = deviated();
        cfg.sim.initial = Initial::Rest;
        let mut t = twin::<N>(&cfg);
        let w0 = cfg.operation.wob_kn * 1e3;
        let mut v_max: f64 = 0.0;
        for _ in 0..1000 {
            t.step(&SurfaceInput::new(t.time() + t.dt(), 0.0, w0, false));
            for n in t.nodes() {
                v_max = v_max
                    .max(n.lateral_dot_m_s[0].abs())
                    .max(n.lateral_dot_m_s[1].abs());
            }
        }
        println!("largest lateral speed over the first second at rest: {v_max:.2e} m/s");
        assert!(v_max < 1e-3, "the string drops: {v_max} m/s");
        let (mut hold_nodes, mut build_nodes) = (0, 0);
        for n in t.nodes() {
            let (v, w) = (n.lateral_m[0], n.lateral_m[1]);
            let md = n.depth_m;
            if md < 1250.0 {
                // Vertical, cased, above the kick-off: no contact.
                assert!(n.contact_n == 0.0, "{md} m: ({v}, {w}), {} N", n.contact_n);
            } else if md > 1550.0 && md < 2050.0 {
                // The build under tension: pulled to its inside, the high side.
                assert!(
                    n.contact_n > 0.0 && v > 0.0 && w.abs() < 1e-6 * v,
                    "{md} m: ({v}, {w})"
                );
                build_nodes += 1;
            } else if md > 2150.0 && md < 5100.0 {
                // The 60° hold: the low side.
                assert!(
                    n.contact_n > 0.0 && v < 0.0 && w.abs() < 1e-6 * -v,
                    "{md} m: ({v}, {w})"
                );
                hold_nodes += 1;
            }
        }
        assert!(
            build_nodes >= 2 && hold_nodes >= 10,
            "{build_nodes} {hold_nodes}"
        );
    });
}

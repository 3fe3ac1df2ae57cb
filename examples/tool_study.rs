//! Does the composite impact tool suppress stick–slip in the coupled model? Runs the paper case
//! with the tool in several settings and prints stick fraction, severity and bit-speed range.
//!
//! `cargo run --release --example tool_study -- [duration_s] [elements]`
use drilltwin::host::config_file::Bha;
use drilltwin::host::simulate::run_bha;
use drilltwin::host::twin_any::TWIN_STACK_BYTES;
use drilltwin::shared::config::{Config, PulseShape, ToolApplication, ToolPreset};
use indicatif::ProgressBar;

fn main() {
    let mut args = std::env::args().skip(1);
    let duration: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(60.0);
    let elements: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(128);
    let base = {
        let mut c = Config::paper(true);
        c.sim.duration_s = duration;
        c.sim.elements = elements;
        c
    };
    let mut cases: Vec<(&str, Bha, Config)> = Vec::new();
    let mut push = |name: &'static str, bha: Bha, f: &dyn Fn(&mut Config)| {
        let mut c = if bha == Bha::Conventional {
            Config::paper(false)
        } else {
            base.clone()
        };
        c.sim.duration_s = duration;
        c.sim.elements = elements;
        f(&mut c);
        cases.push((name, bha, c));
    };
    push("conventional", Bha::Conventional, &|_| {});
    push("composite P1 (default)", Bha::Composite, &|_| {});
    push("P1, static W in T_bit", Bha::Composite, &|c| {
        c.bit_rock.dynamic_wob_in_torque = false
    });
    push("P1, axial pulses only", Bha::Composite, &|c| {
        c.tool.torque_knm = 0.0
    });
    push("P1, torsional pulses only", Bha::Composite, &|c| {
        c.tool.axial_force_kn = 0.0
    });
    push("P1, force pair", Bha::Composite, &|c| {
        c.tool.application = ToolApplication::ForcePair
    });
    push("P2 half-sine impacts", Bha::Composite, &|c| {
        c.tool.preset = ToolPreset::P2
    });
    push("P1, 5x torque (8 kN·m)", Bha::Composite, &|c| {
        c.tool.torque_knm = 8.0
    });
    push("P1, rock k_r = 1e9", Bha::Composite, &|c| {
        c.bit_rock.rock_stiffness_n_m = 1e9
    });
    push("custom rect 10 % duty", Bha::Composite, &|c| {
        c.tool.preset = ToolPreset::Custom;
        c.tool.shape = PulseShape::Rect;
        c.tool.axial_contact_s = 0.01;
        c.tool.fluid_transit_s = 0.04;
        c.tool.torsional_contact_s = 0.01;
    });
    push(
        "P1, eccentric BHA 1 mm (lateral live)",
        Bha::Composite,
        &|c| {
            for s in c.string.sections.iter_mut() {
                if s.kind.is_bha() {
                    s.eccentricity_mm = 1.0;
                }
            }
        },
    );
    println!(
        "| case | stick fraction | severity | bit rpm min – max | WOB min – max kN | surface torque min – max kN·m | unconverged |"
    );
    println!("|---|---|---|---|---|---|---|");
    for chunk in cases.chunks(2) {
        let handles: Vec<_> = chunk
            .iter()
            .cloned()
            .map(|(name, bha, c)| {
                std::thread::Builder::new()
                    .stack_size(TWIN_STACK_BYTES)
                    .spawn(move || (name, run_bha(&c, bha, &ProgressBar::hidden())))
                    .unwrap()
            })
            .collect();
        for h in handles {
            let (name, r) = h.join().unwrap();
            match r {
                Ok(r) => {
                    let s = &r.summary;
                    println!(
                        "| {name} | {:.3} | {:.2} | {:.1} – {:.1} | {:.1} – {:.1} | {:.1} – {:.1} | {} |",
                        s.stick_time_fraction,
                        s.stick_slip_severity,
                        s.bit_rpm_min,
                        s.bit_rpm_max,
                        s.wob_min_kn,
                        s.wob_max_kn,
                        s.surface_torque_min_knm,
                        s.surface_torque_max_knm,
                        r.facts.unconverged_steps
                    );
                }
                Err(e) => println!("| {name} | error: {e} |"),
            }
        }
    }
}

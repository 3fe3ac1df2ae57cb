//! Wall time of one simulated second of the truth simulator (criterion): the paper case
//! (vertical, paper law, Δt = 2 ms), the paper string in a build-and-hold well (wall friction at
//! every node below the kick-off), and the depth-of-cut law with the block driven. The real-time
//! factor is 1 s divided by the reported time (the issue brief asks ≥ 100×).

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use drilltwin_shared::Config;
use drilltwin_truth::{AxialTop, BitLaw, BuildHold, Options, Rgd, Simulator};

fn cases() -> Vec<(&'static str, Config, Options)> {
    let cfg = Config::paper(false);
    let paper = Options::from_config(&cfg);
    let mut deviated = Options::from_config(&cfg);
    deviated.path = Arc::new(BuildHold {
        kickoff_md_m: 1500.0,
        build_rate_rad_m: 3f64.to_radians() / 30.0,
        hold_inclination_rad: 60f64.to_radians(),
        friction: 0.25,
    });
    let mut rgd = Options::from_config(&cfg);
    rgd.bit_law = BitLaw::Rgd(Rgd::pdc_default(cfg.bit_rock.bit_diameter_mm / 2000.0));
    rgd.axial_top = AxialTop::Block;
    vec![
        ("paper case", cfg.clone(), paper),
        ("deviated (build-hold 60°)", cfg.clone(), deviated),
        ("depth-of-cut law, block driven", cfg, rgd),
    ]
}

fn one_second(c: &mut Criterion) {
    let mut g = c.benchmark_group("truth: one simulated second");
    g.sample_size(20);
    for (name, cfg, o) in cases() {
        let mut sim = Simulator::new(&cfg, &o).expect("valid case");
        sim.set_block_velocity(15.0 / 3600.0);
        // Into the stick–slip / drilling regime first.
        sim.run_to(20.0);
        let steps = (1.0 / sim.dt()).round() as usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                for _ in 0..steps {
                    sim.step();
                }
                std::hint::black_box(sim.sample())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, one_second);
criterion_main!(benches);

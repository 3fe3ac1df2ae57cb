//! `drilltwin-truth`: write a rig-like CSV stream with truth columns from the independent
//! simulator (see the crate docs). Exits non-zero, with a message naming the option or key, when
//! nothing useful can be done.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use clap::{Parser, ValueEnum};
use drilltwin_shared::Config;
use drilltwin_shared::units::{L_MIN, M_H, rpm_to_rad_s};
use drilltwin_truth::{
    AxialTop, BitLaw, BuildHold, CsvWriter, MudMotor, Options, Rgd, SensorNoise, Simulator, Slant,
    Top, TopDrive, WobColumn,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum LawArg {
    /// The paper's velocity-weakening law ([bit_rock]).
    Paper,
    /// The depth-of-cut law (PDC-like defaults).
    Rgd,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TopArg {
    /// Ideal speed source.
    Speed,
    /// Top drive, stiff PI speed controller.
    Stiff,
    /// Top drive, soft-torque tuning.
    Soft,
}

/// Truth stream of the distributed axial–torsional simulator (another model family than the twin).
#[derive(Debug, Parser)]
#[command(version)]
struct Args {
    /// Configuration (TOML, the drilltwin schema); default: the paper's case, conventional BHA.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Simulated time, s (default: sim.duration_s).
    #[arg(long)]
    duration: Option<f64>,
    /// Time step, s.
    #[arg(long, default_value_t = 5e-3)]
    dt: f64,
    /// Output rate, Hz (must divide 1/dt).
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// Bit law.
    #[arg(long, value_enum, default_value_t = LawArg::Paper)]
    bit_law: LawArg,
    /// Top boundary.
    #[arg(long, value_enum, default_value_t = TopArg::Speed)]
    top: TopArg,
    /// Soft-torque tuning frequency, Hz.
    #[arg(long, default_value_t = 0.1)]
    soft_frequency_hz: f64,
    /// Constant inclination from the surface, degrees (a slant); 0 = vertical.
    #[arg(long, default_value_t = 0.0)]
    inclination_deg: f64,
    /// Kick-off depth of a build-and-hold path, m (with --build-deg-30m and --hold-deg).
    #[arg(long)]
    kickoff_m: Option<f64>,
    /// Build rate of a build-and-hold path, °/30 m.
    #[arg(long, default_value_t = 3.0)]
    build_deg_30m: f64,
    /// Hold inclination of a build-and-hold path, degrees.
    #[arg(long, default_value_t = 60.0)]
    hold_deg: f64,
    /// Wall friction factor (default: contact.friction).
    #[arg(long)]
    friction: Option<f64>,
    /// Drive the block down at this rate, m/h (default: hook fixed).
    #[arg(long)]
    block_rop_m_h: Option<f64>,
    /// Run the example mud motor at this flow, l/min.
    #[arg(long)]
    motor_flow_l_min: Option<f64>,
    /// Start with the bit this far off bottom, m.
    #[arg(long, default_value_t = 0.0)]
    off_bottom_m: f64,
    /// Add synth-like sensor noise with this seed.
    #[arg(long)]
    noise_seed: Option<u64>,
    /// Write the configured WOB set-point in the wob_kn column instead of the surface WOB.
    #[arg(long)]
    wob_setpoint: bool,
    /// Output CSV (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

fn run(a: Args) -> Result<u64, String> {
    let cfg = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            toml::from_str::<Config>(&text).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => Config::paper(false),
    };
    let mut o = Options::from_config(&cfg);
    o.dt_s = a.dt;
    o.off_bottom_m = a.off_bottom_m;
    let friction = a.friction.unwrap_or(cfg.contact.friction);
    let deg = std::f64::consts::PI / 180.0;
    if let Some(kickoff_md_m) = a.kickoff_m {
        o.path = Arc::new(BuildHold {
            kickoff_md_m,
            build_rate_rad_m: a.build_deg_30m * deg / 30.0,
            hold_inclination_rad: a.hold_deg * deg,
            friction,
        });
    } else if a.inclination_deg != 0.0 {
        o.path = Arc::new(Slant {
            inclination_rad: a.inclination_deg * deg,
            friction,
        });
    }
    let radius_m = cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
    if a.bit_law == LawArg::Rgd {
        o.bit_law = BitLaw::Rgd(Rgd::pdc_default(radius_m));
    }
    o.top = match a.top {
        TopArg::Speed => Top::Speed,
        TopArg::Stiff => Top::Drive(TopDrive::stiff()),
        TopArg::Soft => {
            // Impedance of the top section's pipe: J·√(Gρ).
            let s = &cfg.string.sections[0];
            let (od, id) = (s.od_mm * 1e-3, s.id_mm * 1e-3);
            let j = std::f64::consts::PI / 32.0 * (od.powi(4) - id.powi(4));
            let e = cfg.material.youngs_modulus_gpa * 1e9;
            let g = e / (2.0 * (1.0 + cfg.material.poisson_ratio));
            let z = j * (g * cfg.material.density_kg_m3).sqrt();
            Top::Drive(TopDrive::soft_torque(1000.0, z, a.soft_frequency_hz, 60e3))
        }
    };
    if a.block_rop_m_h.is_some() {
        o.axial_top = AxialTop::Block;
    }
    if a.motor_flow_l_min.is_some() {
        o.motor = Some(MudMotor::example());
    }
    let mut sim = Simulator::new(&cfg, &o).map_err(|e| e.to_string())?;
    if let Some(v) = a.block_rop_m_h {
        sim.set_block_velocity(v * M_H);
    }
    if let Some(q) = a.motor_flow_l_min {
        sim.set_flow(q * L_MIN);
    }
    if a.top != TopArg::Speed && cfg.sim.spinup_s == 0.0 {
        // A top drive follows its set-point; a step set-point is what a driller's knob gives.
        sim.set_speed_setpoint(rpm_to_rad_s(cfg.operation.surface_rpm));
    }
    let out: Box<dyn Write> = match &a.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| format!("{}: {e}", p.display()))?,
        )),
        None => Box::new(std::io::BufWriter::new(std::io::stdout().lock())),
    };
    let wob = if a.wob_setpoint {
        WobColumn::SetPoint(cfg.operation.wob_kn)
    } else {
        WobColumn::Surface
    };
    let mut w = CsvWriter::new(out, wob, a.noise_seed.map(SensorNoise::synth_like))
        .map_err(|e| e.to_string())?;
    let mut err = None;
    let n = sim
        .run(a.duration.unwrap_or(cfg.sim.duration_s), a.rate_hz, |s| {
            if err.is_none()
                && let Err(e) = w.write(s)
            {
                err = Some(e);
            }
        })
        .map_err(|e| e.to_string())?;
    if let Some(e) = err {
        return Err(e.to_string());
    }
    w.finish().map_err(|e| e.to_string())?;
    Ok(n)
}

fn main() {
    match run(Args::parse()) {
        Ok(n) if n > 0 => {}
        Ok(_) => {
            eprintln!("drilltwin-truth: no samples written");
            std::process::exit(1);
        }
        Err(e) => {
            eprintln!("drilltwin-truth: {e}");
            std::process::exit(2);
        }
    }
}

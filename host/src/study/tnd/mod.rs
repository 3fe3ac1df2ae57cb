//! `drilltwin tnd`: the static soft-string torque-and-drag model over the configured survey,
//! hole and string — hook load and surface torque against bit depth for a list of friction
//! factors (the "broomstick" chart), as CSV and PNG, with measured points and a friction fit
//! from a rig data file (`--overlay`). It is a different model family from the dynamic twin
//! (static, soft string, no dynamics), so it is the twin's independent static check.
//!
//! * [`model`] — the equations (Johancsik et al. 1984, SPE 11380; Aadnøy et al. 2010) and the
//!   bottom-up integration;
//! * [`chart`] — the broomstick PNG;
//! * [`overlay`] — measured points by trip direction and the best-fit friction factor.
//!
//! The bit-depth sweep uses the configured string with its top section (drill pipe) shortened
//! or extended so that the bit sits at each depth; everything below the pipe stays as
//! configured. The friction lines apply each listed factor in the whole hole, cased and open
//! alike ([`model::Friction::Uniform`]); the "configured" line uses each hole section's own
//! factor ([`model::Friction::Configured`]).
//!
//! Outputs in `--out`: `tnd.csv` (one row per bit depth and friction case), `profile.csv`
//! (along the string at the deepest bit depth, configured factors), `summary.json`, and
//! `broomstick.png` unless `--no-plots`.

pub mod chart;
pub mod model;
pub mod overlay;

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use drilltwin_kernel::loads::bit::BitLaw;
use drilltwin_shared::units::{kn_to_n, n_to_kn, nm_to_knm, rad_to_deg, rpm_to_rad_s};
use serde::Serialize;

use crate::config_file;
use model::{DepthLoads, Friction, Motion, Tnd};

/// Arguments of `drilltwin tnd`.
#[derive(Debug, Clone, clap::Args)]
pub struct TndArgs {
    /// Configuration file (TOML); default: the embedded paper's case (vertical).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Friction factors of the μ lines, applied in the whole hole (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "0.1,0.2,0.3,0.4")]
    pub mu: Vec<f64>,
    /// WOB of the drilling case, kN (default: operation.wob_kn).
    #[arg(long)]
    pub wob_kn: Option<f64>,
    /// Bit torque of the drilling case, kN·m (default: the configured bit law's sliding torque
    /// at operation.wob_kn and operation.surface_rpm, as the twin has it).
    #[arg(long)]
    pub bit_torque_knm: Option<f64>,
    /// Shallowest bit depth, m (default: the first multiple of --step-m at or below the length
    /// of everything under the drill pipe).
    #[arg(long)]
    pub from_m: Option<f64>,
    /// Deepest bit depth, m (default: the configured string length).
    #[arg(long)]
    pub to_m: Option<f64>,
    /// Bit-depth step, m.
    #[arg(long, default_value_t = 30.0)]
    pub step_m: f64,
    /// Longest integration element, m.
    #[arg(long, default_value_t = 10.0)]
    pub max_element_m: f64,
    /// Travelling-block (top drive, hook) weight added to every hook load, kN.
    #[arg(long, default_value_t = 0.0)]
    pub block_weight_kn: f64,
    /// Output folder.
    #[arg(long, default_value = "./drilltwin-tnd")]
    pub out: PathBuf,
    /// Rig data file (CSV, LAS 2.0 or WITSML 1.4.1 log, as `drilltwin host` reads) with hook
    /// load and bit depth: plotted over the lines, and the best friction factor per trip
    /// direction printed.
    #[arg(long)]
    pub overlay: Option<PathBuf>,
    /// Column mapping file (TOML) for the overlay file.
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// Do not draw the PNG chart.
    #[arg(long)]
    pub no_plots: bool,
    /// Chart title (default: the config file name).
    #[arg(long)]
    pub title: Option<String>,
}

/// One friction case at the deepest bit depth (display units).
#[derive(Debug, Clone, Serialize)]
pub struct FinalRow {
    /// "mu 0.20" or "configured".
    pub friction_case: String,
    /// Hook load tripping out, kN.
    pub pick_up_kn: f64,
    /// Hook load tripping in, kN.
    pub slack_off_kn: f64,
    /// Hook load rotating off bottom, kN.
    pub rotating_kn: f64,
    /// Hook load drilling, kN.
    pub drilling_kn: f64,
    /// Surface torque rotating off bottom, kN·m.
    pub off_bottom_torque_knm: f64,
    /// Surface torque drilling, kN·m.
    pub drilling_torque_knm: f64,
}

/// A fit result (display units).
#[derive(Debug, Clone, Serialize)]
pub struct FitRow {
    /// "pick-up" or "slack-off".
    pub direction: &'static str,
    /// Best uniform friction factor.
    pub mu: f64,
    /// Samples used.
    pub samples: usize,
    /// RMS residual, kN.
    pub rms_kn: f64,
    /// On a bound of [0, 1].
    pub at_bound: bool,
}

/// What `tnd` computed.
#[derive(Debug, Clone, Serialize)]
pub struct TndReport {
    /// Config origin.
    pub origin: String,
    /// Deepest bit depth, m.
    pub bit_md_m: f64,
    /// TVD there, m.
    pub bit_tvd_m: f64,
    /// Inclination there, °.
    pub bit_inc_deg: f64,
    /// WOB of the drilling case, kN.
    pub wob_kn: f64,
    /// Bit torque of the drilling case, kN·m.
    pub bit_torque_knm: f64,
    /// Bit depths swept.
    pub depths: usize,
    /// Per friction case at the deepest bit depth.
    pub at_final_depth: Vec<FinalRow>,
    /// Overlay fits, per direction with samples.
    pub fits: Vec<FitRow>,
    /// Overlay accounting, if an overlay was read.
    pub overlay: Option<String>,
}

fn case_label(f: Friction) -> String {
    match f {
        Friction::Uniform(m) => format!("mu {m:.2}"),
        Friction::Configured => "configured".into(),
    }
}

fn final_row(f: Friction, l: &DepthLoads) -> FinalRow {
    FinalRow {
        friction_case: case_label(f),
        pick_up_kn: n_to_kn(l.pick_up_n),
        slack_off_kn: n_to_kn(l.slack_off_n),
        rotating_kn: n_to_kn(l.rotating_n),
        drilling_kn: n_to_kn(l.drilling_n),
        off_bottom_torque_knm: nm_to_knm(l.off_bottom_torque_nm),
        drilling_torque_knm: nm_to_knm(l.drilling_torque_nm),
    }
}

/// The bit depths of the sweep.
fn depths(tnd: &Tnd, args: &TndArgs) -> anyhow::Result<Vec<f64>> {
    anyhow::ensure!(
        args.step_m.is_finite() && args.step_m > 0.0,
        "--step-m {} must be a positive number of metres",
        args.step_m
    );
    let configured = tnd.string_length_m();
    let to = args.to_m.unwrap_or(configured);
    if !tnd.pipe_adjustable {
        anyhow::ensure!(
            args.from_m.is_none() && (to - configured).abs() < 1e-9,
            "the string's top section is not drill pipe: only the configured bit depth {configured} m can be solved"
        );
        return Ok(vec![configured]);
    }
    let fixed = tnd.fixed_length_m();
    let from = args
        .from_m
        .unwrap_or_else(|| (fixed / args.step_m).ceil() * args.step_m);
    anyhow::ensure!(
        from.is_finite() && to.is_finite() && from >= fixed && to >= from,
        "bit depths --from-m {from} .. --to-m {to} m: need {fixed} m (the string below the drill pipe) <= from <= to"
    );
    let mut v = Vec::new();
    let mut d = from;
    while d < to - 1e-9 && v.len() < 100_000 {
        v.push(d);
        d += args.step_m;
    }
    v.push(to);
    Ok(v)
}

/// Run `drilltwin tnd`: print the table at the deepest depth (and the fits), write the outputs.
pub fn run(args: &TndArgs) -> anyhow::Result<TndReport> {
    let (cfg, origin) = config_file::load(args.config.as_deref())?;
    for &m in &args.mu {
        anyhow::ensure!(
            m.is_finite() && (0.0..=2.0).contains(&m),
            "--mu {m}: friction factors must be within 0 ..= 2"
        );
    }
    anyhow::ensure!(
        args.max_element_m.is_finite() && args.max_element_m >= 0.01,
        "--max-element-m {} must be at least 0.01 m",
        args.max_element_m
    );
    anyhow::ensure!(
        args.block_weight_kn.is_finite() && args.block_weight_kn >= 0.0,
        "--block-weight-kn {} must be a weight >= 0",
        args.block_weight_kn
    );
    let mut tnd = Tnd::from_config(&cfg)?;
    tnd.max_element_m = args.max_element_m;
    tnd.block_weight_n = kn_to_n(args.block_weight_kn);
    let wob_kn = args.wob_kn.unwrap_or(cfg.operation.wob_kn);
    anyhow::ensure!(
        wob_kn.is_finite() && wob_kn >= 0.0,
        "--wob-kn {wob_kn} must be >= 0"
    );
    let law = BitLaw {
        mu_c: cfg.bit_rock.mu_c,
        mu_s: cfg.bit_rock.mu_s,
        gamma: cfg.bit_rock.gamma_s_rad,
        radius: drilltwin_shared::units::mm_to_m(cfg.bit_rock.bit_diameter_mm) / 2.0,
        stick_band: cfg.bit_rock.stick_band_rad_s,
    };
    let bit_torque_knm = args.bit_torque_knm.unwrap_or_else(|| {
        nm_to_knm(law.slip_torque(kn_to_n(wob_kn), rpm_to_rad_s(cfg.operation.surface_rpm)))
    });
    anyhow::ensure!(
        bit_torque_knm.is_finite(),
        "--bit-torque-knm {bit_torque_knm} must be a number"
    );
    let list = depths(&tnd, args)?;
    let mut cases: Vec<Friction> = args.mu.iter().map(|&m| Friction::Uniform(m)).collect();
    cases.push(Friction::Configured);

    let (wob_n, bit_t) = (kn_to_n(wob_kn), bit_torque_knm * 1e3);
    let mut rows: Vec<(Friction, Vec<DepthLoads>)> = Vec::new();
    for &f in &cases {
        let r = list
            .iter()
            .map(|&d| tnd.depth_loads(d, wob_n, bit_t, f))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push((f, r));
    }

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    write_table(&args.out.join("tnd.csv"), &rows)?;
    let bit_md = *list.last().unwrap_or(&tnd.string_length_m());
    write_profile(&args.out.join("profile.csv"), &tnd, bit_md, wob_n, bit_t)?;

    let bit = tnd.path.at(bit_md);
    let mut report = TndReport {
        origin: origin.clone(),
        bit_md_m: bit_md,
        bit_tvd_m: bit.tvd,
        bit_inc_deg: rad_to_deg(bit.inc),
        wob_kn,
        bit_torque_knm,
        depths: list.len(),
        at_final_depth: rows
            .iter()
            .filter_map(|(f, r)| r.last().map(|l| final_row(*f, l)))
            .collect(),
        fits: Vec::new(),
        overlay: None,
    };

    let mut measured = (Vec::new(), Vec::new());
    if let Some(path) = &args.overlay {
        let o = overlay::read(path, args.mapping.as_deref())?;
        let acc = format!(
            "{} samples: {} tripping out, {} tripping in used; left out {} without hook load or bit depth, {} rotating, {} on bottom, {} not moving",
            o.samples,
            o.pick_up.len(),
            o.slack_off.len(),
            o.no_hook_or_depth,
            o.rotating,
            o.on_bottom,
            o.stationary
        );
        for note in &o.notes {
            eprintln!("overlay: {note}");
        }
        for (dir, motion, pts) in [
            ("pick-up", Motion::PickUp, &o.pick_up),
            ("slack-off", Motion::SlackOff, &o.slack_off),
        ] {
            if let Some(fit) = overlay::fit(&tnd, pts, motion)? {
                report.fits.push(FitRow {
                    direction: dir,
                    mu: fit.mu,
                    samples: fit.samples,
                    rms_kn: n_to_kn(fit.rms_n),
                    at_bound: fit.at_bound,
                });
            }
        }
        anyhow::ensure!(
            !report.fits.is_empty(),
            "overlay {}: no off-bottom, non-rotating samples while tripping ({acc})",
            path.display()
        );
        let kn = |v: &[overlay::Point]| -> Vec<(f64, f64)> {
            v.iter()
                .map(|p| (p.bit_md_m, n_to_kn(p.hook_load_n)))
                .collect()
        };
        measured = (kn(&o.pick_up), kn(&o.slack_off));
        report.overlay = Some(acc);
    }

    if !args.no_plots {
        let title = args.title.clone().unwrap_or_else(|| {
            format!(
                "torque and drag (soft string): {}",
                args.config
                    .as_deref()
                    .and_then(|p| p.file_name())
                    .map_or("embedded default".into(), |n| n
                        .to_string_lossy()
                        .to_string())
            )
        });
        let curve = |r: &[DepthLoads], g: fn(&DepthLoads) -> f64| -> Vec<(f64, f64)> {
            r.iter().map(|l| (l.bit_md_m, g(l))).collect()
        };
        let ch = chart::Chart {
            title,
            cases: rows
                .iter()
                .map(|(f, r)| chart::CaseCurves {
                    label: case_label(*f),
                    emphasis: *f == Friction::Configured,
                    pick_up: curve(r, |l| n_to_kn(l.pick_up_n)),
                    slack_off: curve(r, |l| n_to_kn(l.slack_off_n)),
                    off_bottom_torque: curve(r, |l| nm_to_knm(l.off_bottom_torque_nm)),
                    drilling_torque: curve(r, |l| nm_to_knm(l.drilling_torque_nm)),
                })
                .collect(),
            rotating: rows
                .first()
                .map(|(_, r)| curve(r, |l| n_to_kn(l.rotating_n)))
                .unwrap_or_default(),
            drilling: rows
                .first()
                .map(|(_, r)| curve(r, |l| n_to_kn(l.drilling_n)))
                .unwrap_or_default(),
            wob_kn,
            measured_pick_up: measured.0,
            measured_slack_off: measured.1,
        };
        chart::draw(&ch, &args.out.join("broomstick.png"))?;
    }
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&report)?,
    )
    .with_context(|| format!("cannot write {}", args.out.join("summary.json").display()))?;
    Ok(report)
}

/// The text printed by the command.
pub fn summary(r: &TndReport, cfg_note: &str) -> String {
    let mut s = format!(
        "tnd: {}{cfg_note}\nbit at {:.1} m MD (TVD {:.1} m, inclination {:.1} deg), {} bit depths; drilling at WOB {:.1} kN with bit torque {:.2} kN.m\n",
        r.origin, r.bit_md_m, r.bit_tvd_m, r.bit_inc_deg, r.depths, r.wob_kn, r.bit_torque_knm
    );
    s.push_str(&format!(
        "{:<12} {:>12} {:>13} {:>12} {:>12} {:>20} {:>18}\n",
        "friction",
        "pick-up kN",
        "slack-off kN",
        "rotating kN",
        "drilling kN",
        "off-bottom torque kN.m",
        "drilling torque kN.m"
    ));
    for f in &r.at_final_depth {
        s.push_str(&format!(
            "{:<12} {:>12.1} {:>13.1} {:>12.1} {:>12.1} {:>22.2} {:>20.2}\n",
            f.friction_case,
            f.pick_up_kn,
            f.slack_off_kn,
            f.rotating_kn,
            f.drilling_kn,
            f.off_bottom_torque_knm,
            f.drilling_torque_knm
        ));
    }
    if let Some(acc) = &r.overlay {
        s.push_str(&format!("overlay: {acc}\n"));
    }
    for f in &r.fits {
        s.push_str(&format!(
            "best-fit friction factor {}: mu {:.3} ({} samples, RMS residual {:.1} kN){}\n",
            f.direction,
            f.mu,
            f.samples,
            f.rms_kn,
            if f.at_bound {
                " - at a bound of 0..1: the model cannot explain these loads by friction alone"
            } else {
                ""
            }
        ));
    }
    s
}

fn write_table(path: &std::path::Path, rows: &[(Friction, Vec<DepthLoads>)]) -> anyhow::Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    writeln!(
        f,
        "bit_depth_m,friction_case,friction_factor,pick_up_hook_load_kn,slack_off_hook_load_kn,rotating_hook_load_kn,drilling_hook_load_kn,off_bottom_torque_kn_m,drilling_torque_kn_m"
    )?;
    for (fr, r) in rows {
        let (case, mu) = match fr {
            Friction::Uniform(m) => (case_label(*fr), format!("{m}")),
            Friction::Configured => (case_label(*fr), String::new()),
        };
        for l in r {
            writeln!(
                f,
                "{:.3},{case},{mu},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4}",
                l.bit_md_m,
                n_to_kn(l.pick_up_n),
                n_to_kn(l.slack_off_n),
                n_to_kn(l.rotating_n),
                n_to_kn(l.drilling_n),
                nm_to_knm(l.off_bottom_torque_nm),
                nm_to_knm(l.drilling_torque_nm)
            )?;
        }
    }
    f.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn write_profile(
    path: &std::path::Path,
    tnd: &Tnd,
    bit_md: f64,
    wob_n: f64,
    bit_torque_nm: f64,
) -> anyhow::Result<()> {
    let prof = |tension: f64, torque: f64, m: Motion| -> anyhow::Result<Vec<model::ProfileRow>> {
        let mut v = Vec::new();
        tnd.solve(
            bit_md,
            tension,
            torque,
            m,
            Friction::Configured,
            Some(&mut v),
        )?;
        Ok(v)
    };
    let up = prof(0.0, 0.0, Motion::PickUp)?;
    let down = prof(0.0, 0.0, Motion::SlackOff)?;
    let rot = prof(0.0, 0.0, Motion::Rotating)?;
    let drill = prof(-wob_n, bit_torque_nm, Motion::Rotating)?;
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?,
    );
    writeln!(
        f,
        "md_m,tvd_m,north_m,east_m,inc_deg,azi_deg,dls_deg_30m,friction_factor,pick_up_tension_kn,slack_off_tension_kn,rotating_tension_kn,rotating_normal_force_n_m,rotating_torque_kn_m,drilling_tension_kn,drilling_torque_kn_m"
    )?;
    for (((u, d), r), g) in up.iter().zip(&down).zip(&rot).zip(&drill) {
        let p = &u.path;
        writeln!(
            f,
            "{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{},{:.3},{:.3},{:.3},{:.3},{:.4},{:.3},{:.4}",
            u.md_m,
            p.tvd,
            p.north,
            p.east,
            rad_to_deg(p.inc),
            rad_to_deg(p.azi),
            p.dls_deg_per_30m(),
            u.friction,
            n_to_kn(u.tension_n),
            n_to_kn(d.tension_n),
            n_to_kn(r.tension_n),
            r.normal_n_m,
            nm_to_knm(r.torque_nm),
            n_to_kn(g.tension_n),
            nm_to_knm(g.torque_nm)
        )?;
    }
    f.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

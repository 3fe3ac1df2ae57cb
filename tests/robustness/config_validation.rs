//! Config validation one key at a time (issue 7; the well path and hole keys: issue 13): for
//! every key `Config::validate` checks, an invalid value on the default case is rejected with
//! its own error that names the key, the value and the allowed range (in the `Display` text),
//! and no two cases give the same error.

use std::collections::HashSet;

use drilltwin::kernel::{Config, ConfigError, Twin};
use drilltwin::shared::config::{HoleKind, HoleSection, SectionKind, ToolPreset};

type Mutate = fn(&mut Config);

/// (what is set, mutation, text the error must contain: key, value and range; `…` stands for a
/// bound printed with many digits, e.g. the exclusive lower bound `f64::MIN_POSITIVE`).
const CASES: &[(&str, Mutate, &str)] = &[
    (
        "mud density",
        |c| c.well.mud_density_g_cm3 = 3.5,
        "well.mud_density_g_cm3 = 3.5 is out of range (allowed 0 ..= 3)",
    ),
    (
        "mud density NaN",
        |c| c.well.mud_density_g_cm3 = f64::NAN,
        "well.mud_density_g_cm3 = NaN is not a finite number (allowed 0 ..= 3)",
    ),
    (
        "hole diameter",
        |c| c.well.hole_diameter_mm = Some(2500.0),
        "well.hole_diameter_mm = 2500 is out of range (allowed … ..= 2000)",
    ),
    (
        "Young's modulus",
        |c| c.material.youngs_modulus_gpa = 0.5,
        "material.youngs_modulus_gpa = 0.5 is out of range (allowed 1 ..= 1000)",
    ),
    (
        "Poisson ratio",
        |c| c.material.poisson_ratio = 0.5,
        "material.poisson_ratio = 0.5 is out of range (allowed 0 ..= 0.499)",
    ),
    (
        "steel density",
        |c| c.material.density_kg_m3 = 40000.0,
        "material.density_kg_m3 = 40000 is out of range (allowed 1800 ..= 30000)",
    ),
    (
        "steel lighter than mud",
        |c| c.material.density_kg_m3 = 1500.0,
        "material.density_kg_m3 = 1500 is out of range (allowed 1800 ..= 30000)",
    ),
    (
        "BHA refinement",
        |c| c.string.bha_refinement = 0.5,
        "string.bha_refinement = 0.5 is out of range (allowed 1 ..= 1000)",
    ),
    (
        "no bit",
        |c| {
            c.string.sections.pop();
        },
        "the last section must be the bit",
    ),
    (
        "bit not last",
        |c| c.string.sections[3].kind = SectionKind::Bit,
        "string.sections[3].kind = \"bit\" but the bit must be the last section",
    ),
    (
        "section OD",
        |c| c.string.sections[1].od_mm = 2500.0,
        "string.sections[1].od_mm = 2500 is out of range (allowed … ..= 2000)",
    ),
    (
        "section ID",
        |c| c.string.sections[1].id_mm = -1.0,
        "string.sections[1].id_mm = -1 is out of range (allowed 0 ..= 2000)",
    ),
    (
        "ID ≥ OD",
        |c| c.string.sections[2].id_mm = 210.0,
        "string.sections[2].id_mm = 210 must be smaller than od_mm = 203.2",
    ),
    (
        "section length",
        |c| c.string.sections[0].length_m = 25000.0,
        "string.sections[0].length_m = 25000 is out of range (allowed … ..= 20000)",
    ),
    (
        "eccentricity",
        |c| c.string.sections[3].eccentricity_mm = 150.0,
        "string.sections[3].eccentricity_mm = 150 is out of range (allowed 0 ..= 100)",
    ),
    (
        "contact diameter",
        |c| c.string.sections[4].contact_diameter_mm = Some(-5.0),
        "string.sections[4].contact_diameter_mm = -5 is out of range (allowed … ..= 2000)",
    ),
    (
        "section hole diameter",
        |c| c.string.sections[0].hole_diameter_mm = Some(3000.0),
        "string.sections[0].hole_diameter_mm = 3000 is out of range (allowed … ..= 2000)",
    ),
    (
        "bit diameter",
        |c| c.bit_rock.bit_diameter_mm = 2500.0,
        "bit_rock.bit_diameter_mm = 2500 is out of range (allowed … ..= 2000)",
    ),
    (
        "hole too small",
        |c| c.string.sections[4].contact_diameter_mm = Some(340.0),
        "string.sections[4]: hole diameter 333.4 mm must exceed the component's contact diameter 340 mm",
    ),
    (
        "total length",
        |c| {
            for s in c.string.sections.iter_mut() {
                s.length_m = 0.0625;
            }
        },
        "string.sections (total length_m) = 0.625 is out of range (allowed 1 ..= 20000)",
    ),
    (
        "surface rpm",
        |c| c.operation.surface_rpm = 500.0,
        "operation.surface_rpm = 500 is out of range (allowed 0 ..= 400)",
    ),
    (
        "WOB",
        |c| c.operation.wob_kn = -1.0,
        "operation.wob_kn = -1 is out of range (allowed 0 ..= 1000)",
    ),
    (
        "WOB amplitude",
        |c| c.operation.wob_amplitude_kn = 2500.0,
        "operation.wob_amplitude_kn = 2500 is out of range (allowed 0 ..= 1000)",
    ),
    (
        "bit factor",
        |c| c.operation.bit_factor = 0,
        "operation.bit_factor = 0 is out of range (allowed 1 ..= 12)",
    ),
    (
        "mu_c",
        |c| c.bit_rock.mu_c = 2.5,
        "bit_rock.mu_c = 2.5 is out of range (allowed 0 ..= 2)",
    ),
    (
        "mu_s",
        |c| c.bit_rock.mu_s = -0.1,
        "bit_rock.mu_s = -0.1 is out of range (allowed 0 ..= 2)",
    ),
    (
        "mu_s < mu_c",
        |c| c.bit_rock.mu_s = 0.01,
        "bit_rock.mu_s = 0.01 must not be below bit_rock.mu_c = 0.02",
    ),
    (
        "gamma",
        |c| c.bit_rock.gamma_s_rad = 101.0,
        "bit_rock.gamma_s_rad = 101 is out of range (allowed 0 ..= 100)",
    ),
    (
        "rock stiffness",
        |c| c.bit_rock.rock_stiffness_n_m = 1e13,
        "bit_rock.rock_stiffness_n_m = 10000000000000 is out of range (allowed 1000 ..= 1000000000000)",
    ),
    (
        "rock damping",
        |c| c.bit_rock.rock_damping_n_s_m = -1.0,
        "bit_rock.rock_damping_n_s_m = -1 is out of range (allowed 0 ..= 1000000000)",
    ),
    (
        "stick band",
        |c| c.bit_rock.stick_band_rad_s = 0.0,
        "bit_rock.stick_band_rad_s = 0 is out of range (allowed 0.000000001 ..= 1)",
    ),
    (
        "tool force",
        |c| c.tool.axial_force_kn = 20000.0,
        "tool.axial_force_kn = 20000 is out of range (allowed 0 ..= 10000)",
    ),
    (
        "tool torque",
        |c| c.tool.torque_knm = -1.0,
        "tool.torque_knm = -1 is out of range (allowed 0 ..= 1000)",
    ),
    (
        "tool frequency",
        |c| c.tool.frequency_hz = 0.0,
        "tool.frequency_hz = 0 is out of range (allowed 0.01 ..= 1000)",
    ),
    (
        "tool axial contact",
        |c| {
            c.tool.preset = ToolPreset::Custom;
            c.tool.axial_contact_s = -1.0;
        },
        "tool.axial_contact_s = -1 is out of range (allowed 0 ..= 100)",
    ),
    (
        "tool fluid transit",
        |c| {
            c.tool.preset = ToolPreset::Custom;
            c.tool.fluid_transit_s = 101.0;
        },
        "tool.fluid_transit_s = 101 is out of range (allowed 0 ..= 100)",
    ),
    (
        "tool torsional contact",
        |c| {
            c.tool.preset = ToolPreset::Custom;
            c.tool.torsional_contact_s = f64::INFINITY;
        },
        "tool.torsional_contact_s = inf is not a finite number (allowed 0 ..= 100)",
    ),
    (
        "tool timing",
        |c| {
            c.tool.preset = ToolPreset::Custom;
            c.tool.axial_contact_s = 0.08;
        },
        "tool: axial_contact_s + fluid_transit_s + torsional_contact_s = … s exceeds the period 1/frequency_hz = 0.1 s",
    ),
    (
        "Rayleigh alpha",
        |c| c.damping.rayleigh_alpha_per_s = 2000.0,
        "damping.rayleigh_alpha_per_s = 2000 is out of range (allowed 0 ..= 1000)",
    ),
    (
        "Rayleigh beta",
        |c| c.damping.rayleigh_beta_s = -1e-4,
        "damping.rayleigh_beta_s = -0.0001 is out of range (allowed 0 ..= 1)",
    ),
    (
        "mud viscosity",
        |c| c.damping.mud_plastic_viscosity_pa_s = 11.0,
        "damping.mud_plastic_viscosity_pa_s = 11 is out of range (allowed 0 ..= 10)",
    ),
    (
        "drag coefficient",
        |c| c.damping.lateral_drag_coefficient = -1.0,
        "damping.lateral_drag_coefficient = -1 is out of range (allowed 0 ..= 10)",
    ),
    (
        "drag ref speed",
        |c| c.damping.lateral_drag_ref_speed_m_s = 101.0,
        "damping.lateral_drag_ref_speed_m_s = 101 is out of range (allowed 0 ..= 100)",
    ),
    (
        "wall friction",
        |c| c.contact.friction = 3.0,
        "contact.friction = 3 is out of range (allowed 0 ..= 2)",
    ),
    (
        "Hertz stiffness",
        |c| c.contact.hertz_stiffness_n_m1_5 = 1e16,
        "contact.hertz_stiffness_n_m1_5 = 10000000000000000 is out of range (allowed 1000 ..= 1000000000000000)",
    ),
    (
        "linear stiffness",
        |c| c.contact.linear_stiffness_n_m = 10.0,
        "contact.linear_stiffness_n_m = 10 is out of range (allowed 1000 ..= 10000000000000)",
    ),
    (
        "contact damping",
        |c| c.contact.damping_n_s_m = -1.0,
        "contact.damping_n_s_m = -1 is out of range (allowed 0 ..= 1000000000)",
    ),
    (
        "friction reg speed",
        |c| c.contact.friction_reg_speed_m_s = 0.0,
        "contact.friction_reg_speed_m_s = 0 is out of range (allowed 0.000000001 ..= 10)",
    ),
    (
        "dt",
        |c| c.sim.dt_s = 0.5,
        "sim.dt_s = 0.5 is out of range (allowed 0.0000001 ..= 0.1)",
    ),
    (
        "duration",
        |c| c.sim.duration_s = -1.0,
        "sim.duration_s = -1 is out of range (allowed 0 ..= 10000000)",
    ),
    (
        "max sweeps",
        |c| c.sim.max_sweeps = 0,
        "sim.max_sweeps = 0 is out of range (allowed 1 ..= 1000)",
    ),
    (
        "tolerance",
        |c| c.sim.tolerance = 2.0,
        "sim.tolerance = 2 is out of range (allowed 0.000000000000001 ..= 1)",
    ),
    (
        "output rate",
        |c| c.sim.output_hz = 20000.0,
        "sim.output_hz = 20000 is out of range (allowed 0.001 ..= …)",
    ),
    (
        "spin-up",
        |c| c.sim.spinup_s = -1.0,
        "sim.spinup_s = -1 is out of range (allowed 0 ..= 100000)",
    ),
    (
        "severity window",
        |c| c.sim.severity_window_s = 1e-4,
        "sim.severity_window_s = 0.0001 is out of range (allowed … ..= 3600)",
    ),
    (
        "Newmark gamma",
        |c| c.sim.newmark_gamma = 2.0,
        "sim.newmark_gamma = 2 is out of range (allowed 0 ..= 1.5)",
    ),
    (
        "Newmark beta",
        |c| c.sim.newmark_beta = -0.1,
        "sim.newmark_beta = -0.1 is out of range (allowed 0 ..= 1.5)",
    ),
    (
        "Newmark unstable",
        |c| c.sim.newmark_beta = 0.2,
        "sim.newmark_beta = 0.2 with sim.newmark_gamma = 0.5 is not unconditionally stable (need gamma >= 0.5 and beta >= 0.25)",
    ),
    (
        "elements",
        |c| c.sim.elements = 4,
        "sim.elements = 4 is fewer than the 10 sections",
    ),
    (
        "max surface rpm",
        |c| c.input.max_surface_rpm = 20000.0,
        "input.max_surface_rpm = 20000 is out of range (allowed 1 ..= 10000)",
    ),
    (
        "max WOB",
        |c| {
            c.input.max_wob_kn = 0.5;
            c.operation.wob_kn = 0.0;
            c.operation.wob_amplitude_kn = 0.0;
        },
        "input.max_wob_kn = 0.5 is out of range (allowed 1 ..= 100000)",
    ),
    (
        "max surface torque",
        |c| c.input.max_surface_torque_knm = 0.0,
        "input.max_surface_torque_knm = 0 is out of range (allowed 1 ..= 10000)",
    ),
    (
        "max hook load",
        |c| c.input.max_hook_load_kn = 2e6,
        "input.max_hook_load_kn = 2000000 is out of range (allowed 1 ..= 1000000)",
    ),
    (
        "linear mass",
        |c| c.string.sections[0].linear_mass_kg_m = Some(0.0),
        "string.sections[0].linear_mass_kg_m = 0 is out of range (allowed … ..= 10000)",
    ),
    (
        "survey MD not increasing",
        |c| {
            survey(
                c,
                &[
                    [0.0, 0.0, 0.0],
                    [1000.0, 0.0, 0.0],
                    [1000.0, 1.0, 0.0],
                    [6000.0, 1.0, 0.0],
                ],
            )
        },
        "well.survey[2]: md_m = 1000 is not deeper than the station above it (md_m = 1000)",
    ),
    (
        "survey inclination",
        |c| {
            survey(
                c,
                &[[0.0, 0.0, 0.0], [1000.0, 181.0, 0.0], [6000.0, 1.0, 0.0]],
            )
        },
        "well.survey[1]: inclination inc_deg = 181 is out of range (allowed 0 ..= 180)",
    ),
    (
        "survey azimuth",
        |c| {
            survey(
                c,
                &[[0.0, 0.0, 0.0], [1000.0, 1.0, 360.0], [6000.0, 1.0, 0.0]],
            )
        },
        "well.survey[1]: azimuth azi_deg = 360 is out of range (allowed 0 ..< 360; north is 0)",
    ),
    (
        "survey MD",
        |c| survey(c, &[[-5.0, 0.0, 0.0], [6000.0, 1.0, 0.0]]),
        "well.survey[0]: measured depth md_m = -5 is out of range (allowed 0 ..= 20000)",
    ),
    (
        "survey dogleg",
        |c| {
            survey(
                c,
                &[
                    [0.0, 0.0, 0.0],
                    [1000.0, 0.0, 0.0],
                    [1030.0, 45.0, 0.0],
                    [6000.0, 45.0, 0.0],
                ],
            )
        },
        "well.survey[2]: the interval 1000 m -> 1030 m bends 45.00 deg/30 m, above the dogleg-severity limit of 30 deg/30 m",
    ),
    (
        "survey shorter than the string",
        |c| survey(c, &[[0.0, 0.0, 0.0], [5000.0, 10.0, 0.0]]),
        "well.survey: the last station is at md_m = 5000, above the bit at 5450.4 m (the string length); the survey must reach the bit",
    ),
    (
        "survey file not loaded",
        |c| c.well.survey_file = Some("s.csv".try_into().unwrap()),
        "well.survey_file is set but was not loaded",
    ),
    (
        "hole section inner diameter",
        |c| hole(c, &[(HoleKind::Casing, 1500.0, 0.0, None)]),
        "well.hole[0].inner_diameter_mm = 0 is out of range (allowed above 0, up to 2000)",
    ),
    (
        "hole section bottom",
        |c| hole(c, &[(HoleKind::Casing, f64::NAN, 400.0, None)]),
        "well.hole[0].bottom_md_m = NaN is out of range (allowed above 0, up to 20000)",
    ),
    (
        "hole section friction",
        |c| hole(c, &[(HoleKind::Casing, 1500.0, 400.0, Some(2.5))]),
        "well.hole[0].friction = 2.5 is out of range (allowed 0 ..= 2)",
    ),
    (
        "hole sections overlap",
        |c| {
            hole(
                c,
                &[
                    (HoleKind::Riser, 200.0, 500.0, None),
                    (HoleKind::Casing, 150.0, 400.0, None),
                ],
            )
        },
        "well.hole[1].bottom_md_m = 150 is not below the previous section's bottom (200 m)",
    ),
    (
        "hole section narrower than the string",
        |c| {
            hole(
                c,
                &[
                    (HoleKind::Casing, 1500.0, 400.0, None),
                    (HoleKind::Liner, 5400.0, 320.0, None),
                ],
            )
        },
        "well.hole[1]: inner diameter 320 mm does not pass string.sections[4] (contact diameter 328 mm), which runs through it",
    ),
    (
        "casing narrower than the bit",
        |c| hole(c, &[(HoleKind::Casing, 1500.0, 330.0, None)]),
        "well.hole[0]: inner diameter 330 mm does not pass string.sections[9] (contact diameter 333.4 mm)",
    ),
    (
        "section hole diameter with a hole list",
        |c| {
            hole(c, &[(HoleKind::Casing, 1500.0, 400.0, None)]);
            c.string.sections[2].hole_diameter_mm = Some(340.0);
        },
        "string.sections[2].hole_diameter_mm cannot be combined with a [[well.hole]] list",
    ),
];

fn survey(c: &mut Config, stations: &[[f64; 3]]) {
    c.well.survey.clear();
    for s in stations {
        c.well.survey.push(*s).unwrap();
    }
}

fn hole(c: &mut Config, sections: &[(HoleKind, f64, f64, Option<f64>)]) {
    c.well.hole.clear();
    for &(kind, bottom_md_m, inner_diameter_mm, friction) in sections {
        c.well
            .hole
            .push(HoleSection {
                kind,
                bottom_md_m,
                inner_diameter_mm,
                friction,
            })
            .unwrap();
    }
}

/// The identity of an error: variant and key (section index included).
fn identity(e: &ConfigError) -> String {
    match e {
        ConfigError::NonFinite { key, .. } => format!("NonFinite {key}"),
        ConfigError::OutOfRange { key, value, .. } => {
            // Two cases on the same key must differ in the value (e.g. density, two bounds).
            format!("OutOfRange {key} {value}")
        }
        ConfigError::SurveyStation { field, .. } => format!("SurveyStation {field}"),
        ConfigError::HoleSectionValue { field, .. } => format!("HoleSectionValue {field}"),
        ConfigError::HoleSectionTooSmall { string_section, .. } => {
            format!("HoleSectionTooSmall {string_section}")
        }
        other => format!("{other:?}")
            .split([' ', '{'])
            .next()
            .unwrap_or_default()
            .to_string(),
    }
}

#[test]
fn every_invalid_key_is_its_own_error_naming_key_value_and_range() {
    assert_eq!(Config::default().validate(), Ok(()));
    let mut seen = HashSet::new();
    for (what, mutate, text) in CASES {
        let mut c = Config::default();
        mutate(&mut c);
        let err = c
            .validate()
            .expect_err(&format!("{what}: invalid setting accepted"));
        let msg = err.to_string();
        let mut rest = msg.as_str();
        for part in text.split('…') {
            match rest.find(part) {
                Some(i) => rest = &rest[i + part.len()..],
                None => panic!("{what}: error `{msg}` does not match `{text}`"),
            }
        }
        assert!(
            seen.insert(identity(&err)),
            "{what}: same error as an earlier case: {err:?}"
        );
    }
    println!("{} invalid settings, each its own error", CASES.len());
}

/// The element count must be one the kernel was compiled for; only the kernel knows (an MCU
/// build may compile another size), so this one is `Twin::new`'s error, not `validate`'s.
#[test]
fn element_count_must_match_the_compiled_size() {
    let mut c = Config::default();
    c.sim.elements = 64;
    assert_eq!(c.validate(), Ok(()));
    let e = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || Twin::<32>::new(&c).map(|_| ()))
        .expect("spawn")
        .join()
        .expect("no panic")
        .expect_err("64 elements accepted by a 32-element kernel");
    assert_eq!(
        e.to_string(),
        "sim.elements = 64 does not match this kernel's compiled size 32"
    );
}

//! The paper's well and BHAs (Table 1, MODEL.md §9.1): the embedded default string.

use heapless::{String, Vec};

use super::{Config, MAX_SECTIONS, Section, SectionKind};

fn section(
    name: &str,
    kind: SectionKind,
    od_mm: f64,
    id_mm: f64,
    length_m: f64,
    contact_diameter_mm: Option<f64>,
) -> Section {
    let mut n = String::new();
    // Names here are literals shorter than MAX_NAME.
    let _ = n.push_str(name);
    Section {
        name: n,
        kind,
        od_mm,
        id_mm,
        length_m,
        contact_diameter_mm,
        hole_diameter_mm: None,
        eccentricity_mm: 0.0,
        linear_mass_kg_m: None,
    }
}

/// The paper's Table 1 string (MODEL.md §9.1), last collar 15 m (depth column, total 5450.4 m).
/// `conventional = true` replaces the impact tool by a 228.6/76.2 collar of the same length.
pub fn paper_sections(conventional: bool) -> Vec<Section, MAX_SECTIONS> {
    use SectionKind::*;
    let tool = if conventional {
        section("short drill collar", Collar, 228.6, 76.2, 4.0, None)
    } else {
        section("composite impact tool", Tool, 245.0, 40.0, 4.0, None)
    };
    let list = [
        section("drill pipe", Pipe, 139.7, 121.4, 5130.0, None),
        section("heavy weight pipe", Hwdp, 139.7, 92.1, 135.0, None),
        section("drill collar 203", Collar, 203.2, 71.4, 135.0, None),
        section("drill collar 229", Collar, 228.6, 76.2, 18.0, None),
        section("stabilizer", Stabilizer, 328.0, 71.4, 2.0, Some(328.0)),
        section("drill collar 229", Collar, 228.6, 76.2, 9.0, None),
        section("stabilizer", Stabilizer, 328.0, 71.4, 2.0, Some(328.0)),
        section("drill collar 229", Collar, 228.6, 76.2, 15.0, None),
        tool,
        section("PDC bit", Bit, 333.4, 0.0, 0.4, None),
    ];
    let mut v = Vec::new();
    for s in list {
        let _ = v.push(s);
    }
    v
}

impl Config {
    /// The embedded default case with the tool on (`composite`) or replaced by a collar.
    pub fn paper(composite: bool) -> Self {
        let mut c = Config::default();
        c.tool.enabled = composite;
        c.string.sections = paper_sections(!composite);
        c
    }
}

//! Validated configuration → immutable SI model: section properties on the mesh (MODEL.md §1.2,
//! §9.3; a section's `linear_mass_kg_m` replaces the body's ρA in its mass and weight), buoyed
//! weight (§1.3), fluid damping coefficients (§1.5), contact walls (§6), probes, and the string
//! placed in the surveyed well ([`placement`]: inclination, curvature, TVD and the hole section
//! per node; issue 13 item 2). A wall's clearance and μ_w come from the hole section at the
//! node's depth when the configuration lists `[[well.hole]]` sections, else from the string
//! section's hole as before.
//!
//! Configuration units are converted here, through `drilltwin_shared::units`, and in two
//! parameter constructors: [`crate::loads::tool::Pulses::from_config`] (called from here) and
//! [`crate::estimate::estimator::Params::new`] (called by the twin). Nothing downstream of them
//! sees mm, kN or rpm.
//! The mesher ([`mesh`]) and the element matrices ([`element`], MODEL.md §1.2, §2) are its two
//! submodules.
//!
//! Indexing: element `e` (0 = top) joins node `e − 1` to node `e`; "node −1" is the wellhead,
//! whose DOFs are all prescribed (MODEL.md §3.1), so the N free nodes are the lower ends of the N
//! elements and node N − 1 is the bit.

use core::f64::consts::PI;

use drilltwin_shared::config::{
    BitAxial, BitLawKind, Config, ConfigError, ContactLaw, FrictionLaw, MassModel, SectionKind,
};
use drilltwin_shared::units::{
    G_CM3, G_STANDARD, GPA, MPA, kn_to_n, knm_to_nm, mm_to_m, rpm_to_rad_s,
};

use crate::loads::bit::{Axial, BitLaw};
use crate::loads::contact::Wall;
use crate::loads::cutting::DepthOfCut;
use crate::loads::tool::Pulses;

pub mod element;
pub mod mesh;
pub mod placement;

use mesh::Mesh;
use placement::Placement;

/// Per-element section properties, SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ElementProps {
    /// Length, m.
    pub length: f64,
    /// EA, N.
    pub ea: f64,
    /// GJ, N·m².
    pub gj: f64,
    /// EI, N·m².
    pub ei: f64,
    /// ρA, kg/m.
    pub rho_a: f64,
    /// ρJ, kg·m.
    pub rho_j: f64,
    /// Lateral mass per length with internal mud and added mass, kg/m.
    pub m_lat: f64,
    /// Buoyed weight per length q = k_b ρ g A, N/m.
    pub q: f64,
    /// Couette torsional drag per length, N·m·s/(rad·m).
    pub c_tors: f64,
    /// Axial fluid drag per length, N·s/m².
    pub c_axial: f64,
    /// Linearised lateral drag per length, N·s/m².
    pub c_lat: f64,
    /// Mass eccentricity, m.
    pub eccentricity: f64,
    /// Section index.
    pub section: u8,
}

/// The immutable model of one twin.
#[derive(Debug, Clone, PartialEq)]
pub struct Model<const N: usize> {
    /// Element properties, top to bottom.
    pub elem: [ElementProps; N],
    /// Measured depth of each free node, m.
    pub depth: [f64; N],
    /// Contact wall at each node (`None`: not a contact node, i.e. the bit).
    pub wall: [Option<Wall>; N],
    /// The string in the surveyed well (`None`: no survey, the vertical hole of the paper).
    pub placement: Option<Placement<N>>,
    /// Mass consistent (true) or lumped.
    pub consistent: bool,
    /// Bit law.
    pub bit: BitLaw,
    /// Axial bit model.
    pub bit_axial: Axial,
    /// The depth-of-cut law (`bit_rock.law = "depth_of_cut"`): replaces the rock spring and the
    /// paper's torque law at the bit; `None` for the paper's law.
    pub cut: Option<DepthOfCut>,
    /// Use the dynamic bit force in the bit torque.
    pub dynamic_wob: bool,
    /// WOB harmonic amplitude W_a, N.
    pub wob_amplitude: f64,
    /// Bit factor n.
    pub bit_factor: f64,
    /// Tool pulses (`None`: conventional BHA, no tool configured).
    pub tool: Option<Pulses>,
    /// Node where the tool loads act (the tool's lower end, i.e. the tool/bit connection).
    pub tool_node: usize,
    /// Node at the tool's upper end (force-pair reaction), or `None` if it is the wellhead.
    pub tool_upper_node: Option<usize>,
    /// Apply the axial pulse as a force pair.
    pub tool_force_pair: bool,
    /// Probe: node at the top of the HWDP (`None` = wellhead).
    pub hwdp_top: Option<usize>,
    /// Probe: node at the top of the BHA (first collar) (`None` = wellhead).
    pub bha_top: Option<usize>,
    /// Rayleigh α on lateral DOFs, 1/s.
    pub alpha: f64,
    /// Rayleigh β on the linear stiffness, s.
    pub beta: f64,
    /// Default operating point: surface speed, rad/s.
    pub surface_speed: f64,
    /// Default operating point: WOB W0, N.
    pub wob: f64,
    /// Input plausibility limits (speed rad/s, WOB N, torque N·m, hook load N).
    pub limits: [f64; 4],
    /// The elements per section ([`mesh`]): fixed from construction on, a re-mesh of the
    /// string to a new length keeps it (`twin/remesh.rs`).
    pub mesh: Mesh,
}

/// Annulus added-mass coefficient C_m = (D_h² + D²)/(D_h² − D²) (MODEL.md §1.2).
fn added_mass_coefficient(hole: f64, od: f64) -> f64 {
    (hole * hole + od * od) / (hole * hole - od * od)
}

impl<const N: usize> Model<N> {
    /// Build the model from a configuration; validates it first.
    pub fn new(cfg: &Config) -> Result<Self, ConfigError> {
        Self::build(cfg, None)
    }

    /// Build the model from a configuration on a given distribution of the elements over the
    /// sections (a re-mesh keeps the construction's, so that only element lengths change),
    /// or, with `None`, the mesher's ([`Mesh::build`]). Validates the configuration first; a
    /// mesh that does not fit its sections is refused like too few elements.
    pub fn build(cfg: &Config, fixed: Option<Mesh>) -> Result<Self, ConfigError> {
        cfg.validate()?;
        if cfg.sim.elements as usize != N {
            return Err(ConfigError::ElementsMismatch {
                configured: cfg.sim.elements,
                compiled: N,
            });
        }
        let secs = &cfg.string.sections;
        let too_few = ConfigError::TooFewElements {
            elements: cfg.sim.elements,
            sections: secs.len(),
        };
        let mesh = match fixed {
            Some(m) if m.fits(secs.len(), N) => m,
            Some(_) => return Err(too_few),
            None => Mesh::build(secs, N, cfg.string.bha_refinement).ok_or(too_few)?,
        };

        let e_mod = cfg.material.youngs_modulus_gpa * GPA;
        let g_mod = e_mod / (2.0 * (1.0 + cfg.material.poisson_ratio));
        let rho = cfg.material.density_kg_m3;
        let rho_f = cfg.well.mud_density_g_cm3 * G_CM3;
        let k_b = 1.0 - rho_f / rho;
        let mu_p = cfg.damping.mud_plastic_viscosity_pa_s;
        let c_d = cfg.damping.lateral_drag_coefficient;
        let v_ref = cfg.damping.lateral_drag_ref_speed_m_s;

        let mut elem = [ElementProps::default(); N];
        let mut depth = [0.0; N];
        let mut wall = [None; N];
        let mut x = 0.0;
        for (e, props) in elem.iter_mut().enumerate() {
            let s_idx = mesh.section_of(e).unwrap_or(secs.len() - 1);
            let s = &secs[s_idx];
            let od = mm_to_m(s.od_mm);
            let id = mm_to_m(s.id_mm);
            let hole = mm_to_m(cfg.hole_diameter_mm(s_idx));
            let length = s.length_m / mesh.counts[s_idx] as f64;
            let area = PI / 4.0 * (od * od - id * id);
            let inertia = PI / 64.0 * (od * od * od * od - id * id * id * id);
            let polar = 2.0 * inertia;
            let a_i = PI / 4.0 * id * id;
            let a_o = PI / 4.0 * od * od;
            let kind = s.kind;
            let fluid_drag =
                !matches!(kind, SectionKind::Stabilizer | SectionKind::Bit) && hole > od;
            let c_m = if kind == SectionKind::Stabilizer || hole <= od {
                1.0
            } else {
                added_mass_coefficient(hole, od)
            };
            let (ro, rh) = (od / 2.0, hole / 2.0);
            // Mass per length: the section's nominal linear mass (tool joints, upsets) if given,
            // else the body's ρA; stiffness stays the body's.
            let rho_a = s.linear_mass_kg_m.unwrap_or(rho * area);
            *props = ElementProps {
                length,
                ea: e_mod * area,
                gj: g_mod * polar,
                ei: e_mod * inertia,
                rho_a,
                rho_j: rho * polar,
                m_lat: rho_a + rho_f * a_i + c_m * rho_f * a_o,
                q: match s.linear_mass_kg_m {
                    Some(m) => k_b * G_STANDARD * m,
                    None => k_b * rho * G_STANDARD * area,
                },
                c_tors: if fluid_drag {
                    4.0 * PI * mu_p * ro * ro * rh * rh / (rh * rh - ro * ro)
                } else {
                    0.0
                },
                c_axial: if fluid_drag {
                    2.0 * PI * mu_p / libm::log(rh / ro)
                } else {
                    0.0
                },
                c_lat: 0.5 * rho_f * c_d * od * v_ref,
                eccentricity: mm_to_m(s.eccentricity_mm),
                section: s_idx as u8,
            };
            x += length;
            depth[e] = x;
            if kind != SectionKind::Bit {
                let contact_d = mm_to_m(s.contact_diameter_mm.unwrap_or(s.od_mm));
                let (stiffness, hertz) = match cfg.contact.law {
                    ContactLaw::Hertz => (cfg.contact.hertz_stiffness_n_m1_5, true),
                    ContactLaw::Linear => (cfg.contact.linear_stiffness_n_m, false),
                };
                wall[e] = Some(Wall {
                    clearance: (hole - contact_d) / 2.0,
                    radius: contact_d / 2.0,
                    stiffness,
                    hertz,
                    damping: cfg.contact.damping_n_s_m,
                    friction: cfg.contact.friction,
                    reg_speed: cfg.contact.friction_reg_speed_m_s,
                    friction_nominal: cfg.contact.friction,
                    sliding: cfg.contact.friction_law == FrictionLaw::Sliding,
                });
            }
        }

        // The surveyed well at the nodes; with listed hole sections the wall follows them.
        let surveyed = !cfg.well.survey.is_empty();
        let placement = if surveyed || !cfg.well.hole.is_empty() {
            let well = crate::well::Well::from_config(cfg)?;
            let (placement, pts) = Placement::sample(&well, &depth);
            if !cfg.well.hole.is_empty() {
                for (e, w) in wall.iter_mut().enumerate() {
                    if let Some(w) = w {
                        let contact_d = 2.0 * w.radius;
                        w.clearance = (pts[e].hole.diameter - contact_d) / 2.0;
                        w.friction = pts[e].hole.friction;
                        w.friction_nominal = pts[e].hole.friction;
                    }
                }
            }
            surveyed.then_some(placement)
        } else {
            None
        };

        // Probes: the node at the top of a section is the lower node of the element above it.
        let top_node_of = |s: usize| mesh.first_element(s).checked_sub(1);
        let find = |pred: &dyn Fn(SectionKind) -> bool| secs.iter().position(|s| pred(s.kind));
        let hwdp_sec = find(&|k| k == SectionKind::Hwdp).or_else(|| find(&|k| k.is_bha()));
        let bha_sec = find(&|k| {
            matches!(
                k,
                SectionKind::Collar | SectionKind::Stabilizer | SectionKind::Tool
            )
        })
        .or(hwdp_sec);
        let hwdp_top = hwdp_sec.and_then(top_node_of);
        let bha_top = bha_sec.and_then(top_node_of);

        // Tool: the last tool section; its lower node carries the loads.
        let tool_sec = secs.iter().rposition(|s| s.kind == SectionKind::Tool);
        let (tool, tool_node, tool_upper_node) = match tool_sec {
            Some(ts) if cfg.tool.enabled => {
                let last = mesh.first_element(ts) + mesh.counts[ts] as usize - 1;
                (Some(Pulses::from_config(&cfg.tool)), last, top_node_of(ts))
            }
            _ => (None, N.saturating_sub(2), None),
        };

        let b = &cfg.bit_rock;
        let radius = mm_to_m(b.bit_diameter_mm) / 2.0;
        let cut = (b.law == BitLawKind::DepthOfCut).then(|| {
            let d = &b.depth_of_cut;
            DepthOfCut {
                blades: d.blades as f64,
                radius,
                epsilon: d.specific_energy_mpa * MPA,
                zeta: d.zeta,
                contact_max: radius * d.contact_strength_mn_m * MPA,
                mu_gamma: d.contact_friction,
                torque_energy: d.specific_energy_mpa * MPA,
            }
        });
        Ok(Self {
            elem,
            depth,
            wall,
            placement,
            consistent: cfg.sim.mass == MassModel::Consistent,
            bit: BitLaw {
                mu_c: b.mu_c,
                mu_s: b.mu_s,
                gamma: b.gamma_s_rad,
                radius,
                stick_band: b.stick_band_rad_s,
            },
            bit_axial: match b.axial_model {
                BitAxial::RockSpring => Axial::RockSpring {
                    stiffness: b.rock_stiffness_n_m,
                    damping: b.rock_damping_n_s_m,
                },
                BitAxial::Force => Axial::Force,
            },
            cut,
            dynamic_wob: b.dynamic_wob_in_torque,
            wob_amplitude: kn_to_n(cfg.operation.wob_amplitude_kn),
            bit_factor: cfg.operation.bit_factor as f64,
            tool,
            tool_node,
            tool_upper_node,
            tool_force_pair: cfg.tool.application
                == drilltwin_shared::config::ToolApplication::ForcePair,
            hwdp_top,
            bha_top,
            alpha: cfg.damping.rayleigh_alpha_per_s,
            beta: cfg.damping.rayleigh_beta_s,
            surface_speed: rpm_to_rad_s(cfg.operation.surface_rpm),
            wob: kn_to_n(cfg.operation.wob_kn),
            limits: [
                rpm_to_rad_s(cfg.input.max_surface_rpm),
                kn_to_n(cfg.input.max_wob_kn),
                knm_to_nm(cfg.input.max_surface_torque_knm),
                kn_to_n(cfg.input.max_hook_load_kn),
            ],
            mesh,
        })
    }

    /// Total string length, m.
    pub fn length(&self) -> f64 {
        self.depth[N - 1]
    }

    /// Shortest element length, m (sets the Courant number, MODEL.md §8.3).
    pub fn shortest_element(&self) -> f64 {
        self.elem
            .iter()
            .map(|e| e.length)
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest axial Courant number c·Δt/h over the elements for time step `dt`.
    pub fn courant(&self, dt: f64) -> f64 {
        self.elem
            .iter()
            .map(|e| libm::sqrt(e.ea / e.rho_a) * dt / e.length)
            .fold(0.0, f64::max)
    }
}

//! The configuration schema: one serde type, parsed from TOML by the host and sent to the kernel
//! process as a postcard blob.
//!
//! Every field carries its unit in its name (`od_mm`, `wob_kn`, `dt_s`); the kernel converts to SI
//! in one place (`drilltwin_kernel::model`) using [`crate::units`]. `Default` is the embedded
//! default case: the paper's well (Table 1, with the last collar at 15 m as the depth column says,
//! MODEL.md §9.1) and operating point (Table 2).
//!
//! * this file — [`Config`] and its sections (the schema and its defaults), the blob bound and hash;
//! * `paper.rs` — the paper's string (Table 1) and case: [`paper_sections`], [`Config::paper`];
//! * `validate.rs` — [`Config::validate`] checks every field up front;
//! * `rig.rs` — `[rig]`: the operating-state thresholds and channel-contradiction checks;
//! * `error.rs` — [`ConfigError`] names the key (as the TOML path), the value and the allowed range,
//!   so that a validated config can never produce a non-finite or unstable model;
//! * `well.rs` — the well path and hole schema (`well.survey`, `[[well.hole]]`) and their checks;
//! * `drive.rs` — `[top_drive]`, the top drive as a machine, and `[motor]`, a mud motor (issue 15
//!   items 2, 3).

mod drive;
mod error;
mod paper;
mod rig;
mod validate;
mod well;

pub use drive::{MotorConfig, SpeedController, TopDriveConfig, TopDriveMode};
pub use error::{ConfigError, Key};
pub use paper::paper_sections;
pub use rig::Rig;
pub use well::{
    HoleKind, HoleList, HoleSection, MAX_DOGLEG_DEG_PER_30M, MAX_HOLE_SECTIONS, MAX_MD_M,
    MAX_STATIONS, MAX_SURVEY_FILE, Station, Survey, dogleg_rad, dogleg_severity_deg_per_30m,
    tangent, validate_survey,
};

use heapless::{String, Vec};
use serde::{Deserialize, Serialize};

/// Maximum number of string sections in a configuration.
pub const MAX_SECTIONS: usize = 24;
/// Maximum length of a section name, bytes.
pub const MAX_NAME: usize = 32;
/// Element counts compiled into the host binary (const-generic kernel sizes).
pub const COMPILED_ELEMENTS: [u32; 4] = [32, 64, 128, 256];

/// The whole configuration of one twin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// The well: mud and hole.
    pub well: Well,
    /// The drill string, top to bottom.
    pub string: StringConfig,
    /// Steel properties.
    pub material: Material,
    /// Operating point.
    pub operation: Operation,
    /// Bit–rock interaction (MODEL.md §3.2, §4).
    pub bit_rock: BitRock,
    /// The composite impact tool (MODEL.md §5).
    pub tool: Tool,
    /// Damping (MODEL.md §1.5).
    pub damping: Damping,
    /// Wellbore contact (MODEL.md §6).
    pub contact: Contact,
    /// Simulation and solver settings (MODEL.md §7, §8).
    pub sim: Sim,
    /// Plausibility limits for surface input (values outside are rejected and held).
    pub input: InputLimits,
    /// Online correction of the twin from measured surface torque and hook load
    /// (docs/estimation.md).
    pub estimator: EstimatorConfig,
    /// Operating-state thresholds and channel-contradiction checks (`rig.rs`, issue 14).
    pub rig: Rig,
    /// The top drive: kinematic (the measured speed imposed, the default) or a machine.
    pub top_drive: TopDriveConfig,
    /// A mud motor in the BHA (off by default).
    pub motor: MotorConfig,
}

/// Mud, hole and well path (`well.rs` has the survey and hole-section rules).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Well {
    /// Mud density, g/cm³ (paper: 1.8).
    pub mud_density_g_cm3: f64,
    /// Hole diameter, mm; `None` = the bit diameter. A section may override it. With a `hole`
    /// list: the open hole below its last section.
    pub hole_diameter_mm: Option<f64>,
    /// Survey stations `[md_m, inc_deg, azi_deg]`, top to bottom (empty = vertical).
    pub survey: Survey,
    /// A survey file (CSV) the host reads into `survey`, relative to the config file; it never
    /// reaches the kernel (a config still naming one does not validate).
    pub survey_file: Option<String<MAX_SURVEY_FILE>>,
    /// Hole sections by measured depth, top to bottom (empty = one open hole, as before).
    pub hole: HoleList,
}

impl Default for Well {
    fn default() -> Self {
        Self {
            mud_density_g_cm3: 1.8,
            hole_diameter_mm: None,
            survey: Survey::new(),
            survey_file: None,
            hole: HoleList::new(),
        }
    }
}

/// The drill string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StringConfig {
    /// Sections top to bottom. A file that sets this list replaces the whole default string.
    pub sections: Vec<Section, MAX_SECTIONS>,
    /// Element-length weight of BHA sections relative to pipe in the mesher: a BHA element is
    /// about this many times shorter than a pipe element (MODEL.md §7: pipe ≈ one joint or more,
    /// BHA 1–2 m).
    pub bha_refinement: f64,
}

impl Default for StringConfig {
    fn default() -> Self {
        Self {
            sections: paper_sections(false),
            bha_refinement: 24.0,
        }
    }
}

/// What a section is; decides meshing weight, added mass and contact treatment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SectionKind {
    /// Drill pipe.
    Pipe,
    /// Heavy-weight drill pipe.
    Hwdp,
    /// Drill collar.
    Collar,
    /// Stabilizer (contact with C_m = 1, no Couette drag, MODEL.md §1.2, §1.5).
    Stabilizer,
    /// The composite impact tool body.
    Tool,
    /// The bit (the last section).
    Bit,
}

impl SectionKind {
    /// True for everything below the drill pipe and HWDP (meshed finer).
    pub fn is_bha(self) -> bool {
        !matches!(self, SectionKind::Pipe)
    }
}

/// One section of the string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// Free text name (≤ 32 bytes).
    pub name: String<MAX_NAME>,
    /// Section kind.
    pub kind: SectionKind,
    /// Outer diameter, mm (body; used for stiffness and mass).
    pub od_mm: f64,
    /// Inner diameter, mm (0 for a solid bit).
    pub id_mm: f64,
    /// Length, m.
    pub length_m: f64,
    /// Contact diameter, mm (default: `od_mm`); a stabilizer's blade diameter.
    #[serde(default)]
    pub contact_diameter_mm: Option<f64>,
    /// Hole diameter along this section, mm (default: `well.hole_diameter_mm`, then bit diameter).
    #[serde(default)]
    pub hole_diameter_mm: Option<f64>,
    /// Mass eccentricity, mm (MODEL.md §1.4; default 0 = off).
    #[serde(default)]
    pub eccentricity_mm: f64,
    /// Linear mass in air, kg/m, when it differs from the body's ρ·A (pipe with tool joints,
    /// upset ends, tools with internals: e.g. 5-in 19.5 lb/ft pipe is 29 kg/m nominal against
    /// 26.7 kg/m from OD/ID). Default: ρ·A of the body. Sets the mass and weight per length;
    /// stiffness stays that of the body.
    #[serde(default)]
    pub linear_mass_kg_m: Option<f64>,
}

/// Steel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Young's modulus, GPa.
    pub youngs_modulus_gpa: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            youngs_modulus_gpa: 206.0,
            poisson_ratio: 0.3,
            density_kg_m3: 7850.0,
        }
    }
}

/// Operating point (Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Operation {
    /// Surface (top drive) speed, rpm, used by `simulate` when no input series is given.
    pub surface_rpm: f64,
    /// Static weight on bit W0, kN.
    pub wob_kn: f64,
    /// WOB harmonic amplitude Wa in W0 + Wa·sin(nΩt), kN. 3.6 kN was calibrated (MODEL.md §3.2)
    /// against the paper's conventional bit-force band 139.2–146.5 kN.
    pub wob_amplitude_kn: f64,
    /// Bit factor n (1 for PDC, 3 for tri-cone).
    pub bit_factor: u32,
    /// Time constant of the WOB top feed, s: the WOB set-point reaches the string through an
    /// auto-driller-like feed of the top, two first-order stages of half this each (the first
    /// rate-bounded), never as a jump (kernel `feed`, PHYSICS-REVIEW §C1). 5 s: two stages of
    /// 2.5 s attenuate set-point content at the paper string's first axial mode (≈ 0.5 Hz,
    /// ζ ≈ 0.3 %) 62-fold and put τ well above the axial round trip 2L/c ≈ 2 s; an auto-driller
    /// answers a WOB step within ≈ 10 s (10–90 % rise 8.4 s).
    pub wob_feed_time_constant_s: f64,
    /// Largest rate of change of the feed's WOB, kN/s. 5 kN/s: a 10 kN step (initial rate
    /// 4 kN/s) passes unbounded, a one-sample 1000 kN spike of 10 ms moves the feed by 50 N; the
    /// feed speed it allows, 5 kN/s × 6.7 µm/N ≈ 3.4 cm/s (≈ 120 m/h), is above any drilling
    /// feed rate.
    pub wob_feed_rate_kn_s: f64,
}

impl Default for Operation {
    fn default() -> Self {
        Self {
            surface_rpm: 120.0,
            wob_kn: 140.0,
            wob_amplitude_kn: 3.6,
            bit_factor: 1,
            wob_feed_time_constant_s: 5.0,
            wob_feed_rate_kn_s: 5.0,
        }
    }
}

/// How the bit is held axially (MODEL.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BitAxial {
    /// Option B: a unilateral rock spring positioned so that the static bit force is W0.
    RockSpring,
    /// Option A: the force W(t) applied on the bit.
    Force,
}

/// Bit–rock interaction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BitRock {
    /// Coulomb (dynamic) friction coefficient μ_c.
    pub mu_c: f64,
    /// Static friction coefficient μ_s.
    pub mu_s: f64,
    /// Velocity-weakening decay γ, s/rad.
    pub gamma_s_rad: f64,
    /// Bit diameter, mm (R_b = d/2).
    pub bit_diameter_mm: f64,
    /// Axial boundary condition at the bit.
    pub axial_model: BitAxial,
    /// Rock spring stiffness k_r, N/m (Option B). MODEL.md §3.2 suggests 1e8–1e9.
    pub rock_stiffness_n_m: f64,
    /// Rock dashpot c_r, N·s/m (Option B).
    pub rock_damping_n_s_m: f64,
    /// Zero-velocity band D_v, rad/s (MODEL.md §4).
    pub stick_band_rad_s: f64,
    /// Use the dynamic bit force in T_bit (true, MODEL.md §4) or the static W(t) (false).
    pub dynamic_wob_in_torque: bool,
    /// Which bit–rock law acts at the bit: the paper's (default) or the depth-of-cut law.
    pub law: BitLawKind,
    /// The depth-of-cut law's parameters (`[bit_rock.depth_of_cut]`, used with
    /// `law = "depth_of_cut"`).
    pub depth_of_cut: DepthOfCut,
}

/// The bit–rock law (`bit_rock.law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BitLawKind {
    /// The paper's velocity-weakening stick/slip law (MODEL.md §4) on the rock spring or the
    /// applied WOB (§3.2): the default, and the paper case.
    #[default]
    Paper,
    /// The Richard–Germay–Detournay depth-of-cut law (cutting ∝ depth of cut per revolution,
    /// wear-flat friction, the depth of cut from the bit's motion over one blade passage): it
    /// replaces the rock spring, and the rock (the hole bottom) moves as the bit cuts it.
    DepthOfCut,
}

/// The depth-of-cut bit law's parameters (Richard, Germay & Detournay 2007). The defaults are a
/// PDC-like set [A] (the same as `drilltwin_truth::Rgd::pdc_default`, chosen there): 5 blades,
/// ε = 100 MPa (a medium-strength rock's intrinsic specific energy), ζ = 0.8, σℓ = 0.66 MN/m
/// (66 MPa over 10 mm of worn flats: a·σ·ℓ = 110 kN of contact force on the paper's 333 mm bit),
/// μγ = 0.5. On the paper's bit at 140 kN: 2.25 mm/rev, 16 m/h at 120 rpm, bit torque 7.7 kN·m
/// (a real PDC: μ_b = 3T/(D·W) ≈ 0.3–0.6, 4–8 kN·m; PHYSICS-REVIEW §A2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthOfCut {
    /// Number of blades n (the delay of one blade passage is 2π/(nΩ)).
    pub blades: u32,
    /// Intrinsic specific energy ε, MPa (cutting torque T_c = ½a²εd).
    pub specific_energy_mpa: f64,
    /// Ratio ζ of the normal to the tangential cutting force (W_c = aζεd).
    pub zeta: f64,
    /// Wear-flat contact strength σ·ℓ (contact stress × total wear-flat length), MN/m: the
    /// largest contact force is a·σ·ℓ.
    pub contact_strength_mn_m: f64,
    /// Wear-flat friction μ·γ (friction coefficient × the bit's orientation constant): the
    /// frictional torque is ½·μγ·a·W_f.
    pub contact_friction: f64,
}

impl Default for DepthOfCut {
    fn default() -> Self {
        Self {
            blades: 5,
            specific_energy_mpa: 100.0,
            zeta: 0.8,
            contact_strength_mn_m: 0.66,
            contact_friction: 0.5,
        }
    }
}

impl Default for BitRock {
    fn default() -> Self {
        Self {
            mu_c: 0.02,
            mu_s: 0.08,
            gamma_s_rad: 0.18,
            bit_diameter_mm: 333.4,
            axial_model: BitAxial::RockSpring,
            rock_stiffness_n_m: 5.0e8,
            rock_damping_n_s_m: 1.0e5,
            stick_band_rad_s: 1.0e-3,
            dynamic_wob_in_torque: true,
            law: BitLawKind::Paper,
            depth_of_cut: DepthOfCut::default(),
        }
    }
}

/// Pulse presets (MODEL.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ToolPreset {
    /// Rect pulses, t_a = t_t = T/2, no transit or reversing time (default).
    P1,
    /// Half-sine impacts: t_a = t_t = 5 ms, t_f = 20 ms, rest reversing.
    P2,
    /// Explicit times from `axial_contact_s`, `fluid_transit_s`, `torsional_contact_s`, `shape`.
    #[serde(rename = "custom")]
    Custom,
}

/// Pulse shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PulseShape {
    /// 1 during contact.
    Rect,
    /// sin(π τ / w) during contact.
    HalfSine,
}

/// Where the axial pulse acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolApplication {
    /// F on the tool/bit connection node (MODEL.md §5, eq. 4).
    Node,
    /// +F on the lower tool node and −F on the upper (an internal hammer–housing pair).
    ForcePair,
}

/// The composite impact tool.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Tool {
    /// The composite speed-up BHA (true) or the conventional BHA (false).
    pub enabled: bool,
    /// Axial impact force F_A, kN.
    pub axial_force_kn: f64,
    /// Torsional impact torque T_A, kN·m.
    pub torque_knm: f64,
    /// Pulse frequency, Hz (T = 1/f).
    pub frequency_hz: f64,
    /// Timing preset.
    pub preset: ToolPreset,
    /// Custom: axial contact time t_a, s.
    pub axial_contact_s: f64,
    /// Custom: fluid transit time t_f, s.
    pub fluid_transit_s: f64,
    /// Custom: torsional contact time t_t, s.
    pub torsional_contact_s: f64,
    /// Custom: pulse shape.
    pub shape: PulseShape,
    /// Where the axial pulse acts.
    pub application: ToolApplication,
    /// The tool's rated minimum flow, L/min: with a valid flow-in channel the tool runs only at
    /// or above it (pumps off turns it off); without one the tool channel alone decides. 1500
    /// L/min is a typical rated minimum of a fluid hammer for 12¼" hole; set it from the
    /// tool's data sheet.
    pub min_flow_l_min: f64,
}

impl Default for Tool {
    fn default() -> Self {
        Self {
            enabled: true,
            axial_force_kn: 60.0,
            torque_knm: 1.6,
            frequency_hz: 10.0,
            preset: ToolPreset::P1,
            axial_contact_s: 0.05,
            fluid_transit_s: 0.0,
            torsional_contact_s: 0.05,
            shape: PulseShape::Rect,
            application: ToolApplication::Node,
            min_flow_l_min: 1500.0,
        }
    }
}

/// Damping (MODEL.md §1.5). Every coefficient may be 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Damping {
    /// Mass-proportional Rayleigh α, 1/s; applied to the lateral DOFs only (on u and θx it would
    /// be a drag on the absolute rotation, MODEL.md §1.5).
    pub rayleigh_alpha_per_s: f64,
    /// Stiffness-proportional Rayleigh β, s (on the linear stiffness). 3.2e-4 = 1 % at 10 Hz.
    pub rayleigh_beta_s: f64,
    /// Mud plastic viscosity for Couette torsional and axial drag, Pa·s.
    pub mud_plastic_viscosity_pa_s: f64,
    /// Lateral drag coefficient C_D (linearised Morison drag).
    pub lateral_drag_coefficient: f64,
    /// Reference lateral speed for the linearised drag, m/s.
    pub lateral_drag_ref_speed_m_s: f64,
}

impl Default for Damping {
    fn default() -> Self {
        Self {
            rayleigh_alpha_per_s: 0.0,
            rayleigh_beta_s: 3.2e-4,
            mud_plastic_viscosity_pa_s: 0.04,
            lateral_drag_coefficient: 1.0,
            lateral_drag_ref_speed_m_s: 0.1,
        }
    }
}

/// Contact law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactLaw {
    /// F_n = K_h δ^1.5 (eq. 6).
    Hertz,
    /// F_n = K_c δ.
    Linear,
}

/// The wall friction law of a contact node (`contact.friction_law`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// The paper's eqs. 7–8: circumferential friction only, `−μ_w F_n sgn_ε(v_rel)` with
    /// `sgn_ε(s) = s / max(|s|, v_ε)` (no axial drag). The embedded paper case.
    Paper,
    /// Friction resolved along the contact point's sliding velocity, axial and circumferential
    /// (Johancsik et al. 1984): `F = −μ_w F_n v_s / √(|v_s|² + v_ε²)` with `v_s = (u̇_abs,
    /// R_s θ̇x + whirl)`, smooth (C¹) in both components. For deviated wells: it gives the axial
    /// drag that separates pick-up from slack-off.
    Sliding,
}

/// Wellbore contact (MODEL.md §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Contact {
    /// String–wall friction μ_w.
    pub friction: f64,
    /// Hertz stiffness K_h, N/m^1.5.
    pub hertz_stiffness_n_m1_5: f64,
    /// Linear stiffness K_c, N/m (law = "linear").
    pub linear_stiffness_n_m: f64,
    /// Contact law.
    pub law: ContactLaw,
    /// Contact dashpot c_c, N·s/m (acts only while in contact and pressing in).
    pub damping_n_s_m: f64,
    /// Friction regularisation speed v_ε, m/s.
    pub friction_reg_speed_m_s: f64,
    /// Wall friction law: the paper's circumferential-only law or the resolved sliding law.
    pub friction_law: FrictionLaw,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            friction: 0.25,
            hertz_stiffness_n_m1_5: 1.0e10,
            linear_stiffness_n_m: 1.0e8,
            law: ContactLaw::Hertz,
            damping_n_s_m: 5.0e4,
            friction_reg_speed_m_s: 1.0e-3,
            friction_law: FrictionLaw::Paper,
        }
    }
}

/// Linear solver used in each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// The paper's node iteration: symmetric block Gauss–Seidel sweeps (MODEL.md §8).
    NodeIteration,
    /// Block-tridiagonal direct solve (block Thomas) with the local nonlinearities linearised at
    /// the current iterate, repeated up to `max_sweeps` times (MODEL.md §8.4).
    Direct,
}

/// Mass matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassModel {
    /// Consistent (MODEL.md §1.1, default).
    Consistent,
    /// Lumped (row-sum / HRZ for rotations).
    Lumped,
}

/// When the nonlinear coupling stiffness is refreshed (MODEL.md §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GeometricUpdate {
    /// From the current element strain and twist, once per step (default).
    PerStep,
    /// From the initial static state, never refreshed.
    Frozen,
    /// No geometric stiffness.
    Off,
}

/// Initial state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Initial {
    /// Static axial equilibrium at W0, not rotating; the top is then spun up.
    Rest,
    /// Uniform rotation at the surface speed with the steady wind-up.
    Steady,
}

/// Simulation and solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sim {
    /// Time step, s.
    pub dt_s: f64,
    /// Simulated duration for `simulate`, s.
    pub duration_s: f64,
    /// Number of finite elements (one of the compiled sizes).
    pub elements: u32,
    /// Hard bound on solver sweeps (node iteration) or iterations (direct) per step.
    pub max_sweeps: u32,
    /// Convergence tolerance on the sweep increment relative to the step increment (MODEL.md §8.2).
    pub tolerance: f64,
    /// Output sampling rate for time series, Hz.
    pub output_hz: f64,
    /// Initial state.
    pub initial: Initial,
    /// Top-speed ramp time from rest, s (0 = step).
    pub spinup_s: f64,
    /// Solver.
    pub solver: Solver,
    /// Newmark γ (paper's α).
    pub newmark_gamma: f64,
    /// Newmark β.
    pub newmark_beta: f64,
    /// Mass matrix.
    pub mass: MassModel,
    /// Geometric stiffness update policy.
    pub geometric_update: GeometricUpdate,
    /// Sliding window for the stick–slip severity, s.
    pub severity_window_s: f64,
}

impl Default for Sim {
    fn default() -> Self {
        Self {
            dt_s: 1.0e-3,
            duration_s: 60.0,
            elements: 128,
            max_sweeps: 8,
            tolerance: 1.0e-6,
            output_hz: 200.0,
            initial: Initial::Rest,
            spinup_s: 0.0,
            solver: Solver::Direct,
            newmark_gamma: 0.5,
            newmark_beta: 0.25,
            mass: MassModel::Consistent,
            geometric_update: GeometricUpdate::PerStep,
            severity_window_s: 20.0,
        }
    }
}

/// Plausibility limits for surface input. A sample outside them is rejected and the last good
/// value is held (flagged on the estimate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputLimits {
    /// Largest accepted |surface speed|, rpm.
    pub max_surface_rpm: f64,
    /// Largest accepted WOB set-point, kN. Default 1000 kN (≈ 225 klbf): real WOB rarely exceeds
    /// ≈ 450 kN (100 klbf, large roller-cone bits in hard rock; the paper case runs at 140 kN),
    /// so 1000 kN still accepts any real set-point with a factor ≥ 2 to spare, while it rejects
    /// what a WOB channel above it almost always is — a hook load routed to the WOB channel
    /// (the paper string's hook load is ≈ 1400 kN) or a ×10 unit mix-up (daN labelled kN:
    /// 140 kN → 1400 kN) — instead of feeding it to the bit. An accepted set-point of that size is not harmless:
    /// 0.26 s at 2000 kN leaves the paper string in a violent axial–torsional regime for more
    /// than 20 s (docs/reliability.md). `operation.wob_kn` and `operation.wob_amplitude_kn`
    /// must not exceed it. Raise it in the config for an exceptional rig.
    pub max_wob_kn: f64,
    /// Largest accepted |surface torque|, kN·m.
    pub max_surface_torque_knm: f64,
    /// Largest accepted hook load, kN.
    pub max_hook_load_kn: f64,
}

impl Default for InputLimits {
    fn default() -> Self {
        Self {
            max_surface_rpm: 400.0,
            max_wob_kn: 1000.0,
            max_surface_torque_knm: 200.0,
            max_hook_load_kn: 20000.0,
        }
    }
}

/// The online estimator (kernel `observer`, docs/estimation.md): an impedance-matched coupling of
/// the twin's top to the measured surface speed and torque, plus slow, bounded adaptation of the
/// bit–rock friction scale (from the torque innovation) and of a WOB offset (from the hook-load
/// innovation). It uses only channels marked valid; with the torque and hook-load channels
/// absent it leaves the open-loop twin bit-identical.
///
/// Defaults: the time constants are physical (independent of `sim.dt_s`) and were chosen against
/// the paper's case (torsional f1 ≈ 0.104 Hz, stick–slip period ≈ 9.7 s, torsional travel time
/// to the bit ≈ 1.7 s) and calibrated with `drilltwin evaluate --seed 1000` (calibration seeds,
/// disjoint from the evaluation seeds of docs/estimation.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorConfig {
    /// Run the correction (true) or the open-loop twin (false).
    pub enabled: bool,
    /// Scale on the coupling impedance Z = √(GJ·ρJ) of the top element's section (1 = matched:
    /// the twin's up-going wave is absorbed instead of reflected).
    pub impedance_scale: f64,
    /// Time constant of the top-speed correction δ → e/Z, s (low-passes torque noise; the
    /// coupling is matched below ≈ 1/(2π·τ)).
    pub injection_time_constant_s: f64,
    /// Saturation of the top-speed correction |δ|, rpm.
    pub max_speed_correction_rpm: f64,
    /// Time constant of the weak angle restore that keeps the twin's mean top speed equal to the
    /// measured one, s (≫ the stick–slip period).
    pub angle_restore_time_s: f64,
    /// Window of the innovation statistics (low-pass mean and RMS), s (≈ one stick–slip period).
    pub innovation_window_s: f64,
    /// Estimate-quality threshold on the torque innovation RMS, kN·m (flag above it). 1.0 is
    /// ≈ 2.4× the largest RMS of the calibration runs (0.41 kN·m at 1 Hz, `--seed 1000`).
    pub quality_threshold_knm: f64,
    /// A torque innovation larger than this is implausible and not used, kN·m.
    pub max_torque_innovation_knm: f64,
    /// Friction-scale adaptation time constant, s (0 = no adaptation).
    pub friction_time_constant_s: f64,
    /// Lower bound of the friction scale on μ_c and μ_s.
    pub friction_scale_min: f64,
    /// Upper bound of the friction scale on μ_c and μ_s.
    pub friction_scale_max: f64,
    /// Lower bound of the wall-friction scale on `contact.friction` (μ_w). The friction
    /// adaptation shares the mean torque innovation between the bit and the wellbore contact in
    /// proportion to each one's part of the twin's torque (only with contact). The bounds
    /// 0.5–2 around the nominal 0.25 span the usual field friction factors (≈ 0.15–0.5); set from
    /// that, not tuned (checked on `--seed 1000`, never tuned on the evaluation seeds).
    pub wall_friction_scale_min: f64,
    /// Upper bound of the wall-friction scale on μ_w.
    pub wall_friction_scale_max: f64,
    /// WOB-offset adaptation time constant, s (0 = no adaptation): two hook-load low-pass stages
    /// of half this each. 10 s: 0.5 kN RMS WOB error at 100 Hz on the calibration runs.
    pub wob_time_constant_s: f64,
    /// Bound on |WOB offset|, kN.
    pub max_wob_offset_kn: f64,
    /// A hook-load innovation larger than this is implausible and not used, kN.
    pub max_hook_innovation_kn: f64,
    /// Out of reach (docs/estimation.md): margin on the mean torque innovation that the bounded
    /// friction adaptation cannot explain, kN·m. Beyond it (or with the injection saturated
    /// most of the time) the estimator backs off to the open-loop boundary and says so; it
    /// comes back below half of it. 0 = never back off. 2 kN·m is 2× the quality threshold
    /// and ≈ 3× the paper bit's slip torque, the most the friction scale can add at its bound 2
    /// (not tuned on the evaluation seeds).
    pub reach_margin_knm: f64,
    /// Time constant of the return to full injection once the misfit is gone (or, out of reach
    /// on the mean, once the mean has settled), s. The back-off itself is immediate: the
    /// speed correction then decays with `injection_time_constant_s` (no step in the twin's top
    /// speed).
    pub return_time_constant_s: f64,
    /// Identify the bit law's parameters separately (docs/estimation.md "Identification",
    /// issue 15 item 4): the paper law's μ_c from the mean torque and μ_s from the break-away
    /// peaks, the depth-of-cut law's ε_T and μγ from the mean torque, each within the physical
    /// bounds below. false (the default): one friction scale on all of them within
    /// `friction_scale_min`–`friction_scale_max` (the estimator before item 4). Not the default
    /// yet: with it the out-of-reach recovery after a come-and-go +15 kN·m misfit tracks at 7.9
    /// against the required 6 rpm and the mean reason needs ≈ 27 s instead of ≈ 2
    /// (`kernel/tests/reach.rs`; docs/estimation.md "Identification of the bit law").
    pub identify_bit_law: bool,
    /// Paper law: lower bound of the identified Coulomb friction μ_c.
    pub coulomb_friction_min: f64,
    /// Paper law: upper bound of μ_c. 0.5: with μ_s ≤ 0.6 the paper law reaches a PDC's
    /// μ_b = 3T/(D·W) ≈ 0.3–0.6 (PHYSICS-REVIEW §A2), 12.6× the paper's 0.04–0.12.
    pub coulomb_friction_max: f64,
    /// Paper law: lower bound of the identified static friction μ_s (μ_s ≥ μ_c always).
    pub static_friction_min: f64,
    /// Paper law: upper bound of μ_s.
    pub static_friction_max: f64,
    /// Depth-of-cut law: lower bound of the identified specific energy of the cutting torque
    /// ε_T, MPa. 5 MPa with μγ ≥ 0.02 lets the PDC-like set come down to the paper law's torque
    /// (0.6 kN·m at 140 kN, μ_b ≈ 0.04).
    pub torque_energy_min_mpa: f64,
    /// Depth-of-cut law: upper bound of ε_T, MPa. 150 MPa with μγ ≤ 0.8: at most ≈ 12 kN·m at
    /// 140 kN on the paper's bit (μ_b ≈ 0.75, above a sharp PDC's 0.6).
    pub torque_energy_max_mpa: f64,
    /// Depth-of-cut law: lower bound of the identified wear-flat friction μγ.
    pub contact_friction_min: f64,
    /// Depth-of-cut law: upper bound of μγ.
    pub contact_friction_max: f64,
    /// Paper law: μ_s is identified only while the measured surface torque swings more than
    /// this above its mean (break-away peaks: stick–slip), kN·m. 1.0: 10× the 1 % torque noise
    /// of the evaluation at 10 kN·m, well below the 5–15 kN·m swing of stick–slip (not tuned).
    pub breakout_swing_knm: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            impedance_scale: 1.0,
            injection_time_constant_s: 0.05,
            max_speed_correction_rpm: 60.0,
            angle_restore_time_s: 60.0,
            innovation_window_s: 10.0,
            quality_threshold_knm: 1.0,
            max_torque_innovation_knm: 30.0,
            friction_time_constant_s: 60.0,
            friction_scale_min: 0.5,
            friction_scale_max: 2.0,
            wall_friction_scale_min: 0.5,
            wall_friction_scale_max: 2.0,
            wob_time_constant_s: 10.0,
            max_wob_offset_kn: 50.0,
            max_hook_innovation_kn: 300.0,
            reach_margin_knm: 2.0,
            return_time_constant_s: 5.0,
            identify_bit_law: false,
            coulomb_friction_min: 0.005,
            coulomb_friction_max: 0.5,
            static_friction_min: 0.01,
            static_friction_max: 0.6,
            torque_energy_min_mpa: 5.0,
            torque_energy_max_mpa: 150.0,
            contact_friction_min: 0.02,
            contact_friction_max: 0.8,
            breakout_swing_knm: 1.0,
        }
    }
}

impl Config {
    /// Total string length, m.
    pub fn string_length_m(&self) -> f64 {
        self.string.sections.iter().map(|s| s.length_m).sum()
    }

    /// The hole diameter of section `i`, mm: the section's own, else the well's, else the bit's.
    pub fn hole_diameter_mm(&self, i: usize) -> f64 {
        self.string
            .sections
            .get(i)
            .and_then(|s| s.hole_diameter_mm)
            .or(self.well.hole_diameter_mm)
            .unwrap_or(self.bit_rock.bit_diameter_mm)
    }

    /// A 64-bit FNV-1a hash of the postcard encoding: stamped on every estimate so a recording
    /// can tell which configuration produced it. `None` if the config does not fit the buffer.
    pub fn hash64(&self) -> Option<u64> {
        let mut buf = [0u8; CONFIG_BLOB_MAX];
        let bytes = postcard::to_slice(self, &mut buf).ok()?;
        Some(fnv1a64(bytes))
    }
}

/// Upper bound on a postcard-encoded [`Config`], bytes: 16 KiB. The largest config the schema
/// holds — a full survey ([`MAX_STATIONS`] × 24 bytes = 6 KiB), a full hole list and a full
/// string of [`MAX_SECTIONS`] sections with 32-byte names and every option set — takes
/// 9085 bytes (`well::tests::largest_config_fits_the_blob_and_round_trips`).
pub const CONFIG_BLOB_MAX: usize = 16384;

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_paper_length() {
        let c = Config::default();
        assert_eq!(c.validate(), Ok(()));
        assert!((c.string_length_m() - 5450.4).abs() < 1e-9);
        assert!(Config::paper(false).validate().is_ok());
    }

    #[test]
    fn postcard_round_trip_and_hash() {
        let c = Config::default();
        let mut buf = [0u8; CONFIG_BLOB_MAX];
        let n = postcard::to_slice(&c, &mut buf).unwrap().len();
        let back: Config = postcard::from_bytes(&buf[..n]).unwrap();
        assert_eq!(back, c);
        assert_eq!(c.hash64(), back.hash64());
        assert_ne!(Config::paper(false).hash64(), c.hash64());
    }

    #[test]
    fn distinct_errors() {
        let mut c = Config::default();
        c.string.sections[0].id_mm = 150.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::IdNotLessThanOd { section: 0, .. })
        ));

        let mut c = Config::default();
        c.sim.dt_s = 0.0;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, .. }) if key.path == "sim.dt_s")
        );

        let mut c = Config::default();
        c.sim.dt_s = f64::NAN;
        assert!(matches!(c.validate(), Err(ConfigError::NonFinite { .. })));

        let mut c = Config::default();
        c.well.hole_diameter_mm = Some(300.0);
        assert!(matches!(
            c.validate(),
            Err(ConfigError::HoleTooSmall { section: 4, .. })
        ));

        let mut c = Config::default();
        c.sim.newmark_gamma = 0.6;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::UnstableNewmark { .. })
        ));

        let mut c = Config::default();
        c.sim.elements = 5;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::TooFewElements { .. })
        ));

        let mut c = Config::default();
        c.estimator.friction_scale_max = 0.5;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, value, min, max }) if key.path == "estimator.friction_scale_max" && value == 0.5 && min == 1.0 && max == 100.0)
        );

        let mut c = Config::default();
        c.estimator.injection_time_constant_s = 0.0;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, .. }) if key.path == "estimator.injection_time_constant_s")
        );

        let mut c = Config::default();
        c.estimator.reach_margin_knm = -1.0;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, value, .. }) if key.path == "estimator.reach_margin_knm" && value == -1.0)
        );
        c.estimator.reach_margin_knm = 0.0;
        assert!(c.validate().is_ok(), "margin 0 switches the supervisor off");
        c.estimator.return_time_constant_s = 0.0;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, .. }) if key.path == "estimator.return_time_constant_s")
        );

        let mut c = Config::default();
        c.string.sections[3].length_m = -1.0;
        assert!(
            matches!(c.validate(), Err(ConfigError::OutOfRange { key, .. }) if key.section == Some(3))
        );
    }
}

//! The soft-string torque-and-drag model: effective tension and torque integrated from the bit
//! up the configured survey, for tripping out (pick-up), tripping in (slack-off), rotating off
//! bottom and drilling.
//!
//! # Equations
//!
//! Johancsik, Friesen & Dawson, "Torque and Drag in Directional Wells — Prediction and
//! Measurement", SPE/IADC 11380 (1983; JPT June 1984), in the 3-D vector form of Aadnøy,
//! Fazaelizadeh & Hareland, "A 3D Analytical Model for Wellbore Friction", JCPT 49(10), 2010,
//! and Mitchell, "Drillstring Solutions Improve the Torque-Drag Model", IADC/SPE 112623, 2008.
//! The string lies on the well's centre line (soft string: no bending stiffness, no clearance),
//! with buoyed weight per length `w = m g (1 − ρ_mud/ρ_steel)` (the buoyancy-factor method:
//! effective tension, equal to the true tension at the surface, i.e. the hook load) and, with
//! `s` the measured depth, `t` the unit tangent, `κ = dt/ds` the curvature vector of the
//! minimum-curvature path (`drilltwin_kernel::well`) and `d = (0, 0, 1)` down:
//!
//! * equilibrium of an element: `d(T t)/ds + w d + n + f = 0`, so the wall's normal force per
//!   length is `|n| = |T κ + w (d − (d·t) t)|` — tension pulls the string to the inside of a
//!   bend, weight to the low side (`|n| = √((T Δα sin ī)² + (T Δi − w ΔL sin ī)²)/ΔL` in
//!   Johancsik's finite form);
//! * tangential: `dT/ds = −w cos i ∓ μ |n|` — going up, tension grows by the axial weight plus
//!   the friction of the wall's normal force: `+μ|n|` pulling out of the hole (pick-up), `−μ|n|`
//!   running in (slack-off), 0 rotating (the sliding velocity is all circumferential: no axial
//!   drag, Johancsik's assumption);
//! * torque while rotating: `dM/ds = −μ |n| r`, `r` the contact radius (for drill pipe the tool
//!   joints, where it touches the wall).
//!
//! Boundary conditions at the bit: off bottom `T = 0` (plus an optional overpull for tests),
//! drilling `T = −WOB` and `M = T_bit`. The surface values are the hook load `T(0)` (plus an
//! optional travelling-block weight) and the surface torque `M(0)`. Not modelled: buckling
//! (a string in compression keeps the soft-string normal force, without the extra contact of a
//! helix), bending stiffness (stiff-string contact in the BHA), hydraulics (pump pressure,
//! viscous drag), and sheave friction.
//!
//! # Friction
//!
//! [`Friction::Uniform`] applies one factor in the whole hole (cased and open alike: the
//! classic broomstick's μ lines, and what an overlay fit estimates); [`Friction::Configured`]
//! takes each hole section's own factor (`[[well.hole]] friction`, else `contact.friction`).
//!
//! # Integration
//!
//! Bottom to top over elements no longer than `max_element_m`, with breaks at every component
//! end, survey station and hole-section boundary (the curvature is constant within an element),
//! by classical 4th-order Runge–Kutta in T and Simpson's rule on the same stages for M.
//! On a straight section and on a weightless bend the result is exact to rounding
//! (`tests/physics/tnd_analytic.rs`).

use drilltwin_kernel::well::{Hole, PathPoint, WellPath};
use drilltwin_shared::config::{Config, ConfigError, SectionKind};
use drilltwin_shared::units::{G_CM3, G_STANDARD, mm_to_m};

/// One string component for the model (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Name (from the config).
    pub name: String,
    /// Length, m.
    pub length_m: f64,
    /// Buoyed weight per length, N/m.
    pub weight_n_m: f64,
    /// Contact radius (torque arm at the wall), m.
    pub contact_radius_m: f64,
}

/// How the string moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// Pulled out of the hole (friction adds to the hook load).
    PickUp,
    /// Run into the hole (friction takes from the hook load).
    SlackOff,
    /// Rotating without axial motion (no axial drag; torque from the wall).
    Rotating,
}

/// Which friction factors apply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Friction {
    /// One factor everywhere.
    Uniform(f64),
    /// Each hole section's own factor.
    Configured,
}

/// The surface result of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// Hook load (effective tension at the top, plus block weight), N.
    pub hook_load_n: f64,
    /// Surface torque (rotating; 0 otherwise), N·m.
    pub surface_torque_nm: f64,
    /// Lowest effective tension along the string (negative: compression), N.
    pub min_tension_n: f64,
}

/// One row of the along-string profile (at the top of each element, and the bit).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProfileRow {
    /// Measured depth, m.
    pub md_m: f64,
    /// The path there.
    pub path: PathPoint,
    /// Effective tension, N.
    pub tension_n: f64,
    /// Wall normal force per length, N/m.
    pub normal_n_m: f64,
    /// Torque (rotating), N·m.
    pub torque_nm: f64,
    /// Friction factor there.
    pub friction: f64,
}

/// The static model: path, hole, string.
#[derive(Debug, Clone)]
pub struct Tnd {
    /// The well path.
    pub path: WellPath,
    /// The hole sections (for [`Friction::Configured`]).
    pub hole: Hole,
    /// String components, top to bottom; the first one is lengthened or shortened to set the
    /// bit depth when it is drill pipe ([`Tnd::pipe_adjustable`]).
    pub components: Vec<Component>,
    /// The top component may change length (it is drill pipe).
    pub pipe_adjustable: bool,
    /// Longest integration element, m.
    pub max_element_m: f64,
    /// Travelling-block weight added to every hook load, N.
    pub block_weight_n: f64,
}

/// Why a solve cannot be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TndError {
    /// The bit depth needs a negative pipe length or a string change the model cannot make.
    #[error(
        "bit depth {bit_md_m} m: the string below the top drill pipe is {fixed_m} m long; the bit cannot be shallower"
    )]
    TooShallow {
        /// Requested bit depth, m.
        bit_md_m: f64,
        /// Length of everything below the top pipe, m.
        fixed_m: f64,
    },
    /// The string's top section is not drill pipe, so only the configured depth can be solved.
    #[error(
        "bit depth {bit_md_m} m differs from the configured {configured_m} m, but the top section is not drill pipe (only pipe is lengthened or shortened)"
    )]
    NotAdjustable {
        /// Requested bit depth, m.
        bit_md_m: f64,
        /// Configured string length, m.
        configured_m: f64,
    },
    /// The bit would be below the survey.
    #[error("bit depth {bit_md_m} m is below the survey's last station at {end_md_m} m")]
    BelowSurvey {
        /// Requested bit depth, m.
        bit_md_m: f64,
        /// Last station, m.
        end_md_m: f64,
    },
    /// The configuration is invalid.
    #[error("{0}")]
    Config(ConfigError),
}

/// A point of the integration: geometry and friction at one depth.
struct Stage {
    t: [f64; 3],
    k: [f64; 3],
}

impl Stage {
    fn of(p: &PathPoint) -> Self {
        Self {
            t: p.tangent,
            k: p.curvature,
        }
    }

    /// |T κ + w (d − (d·t) t)|, N/m.
    fn normal(&self, tension: f64, w: f64) -> f64 {
        let td = self.t[2];
        let v = [
            tension * self.k[0] - w * td * self.t[0],
            tension * self.k[1] - w * td * self.t[1],
            tension * self.k[2] + w * (1.0 - td * td),
        ];
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    }
}

impl Tnd {
    /// The model of a configuration (validated first): its survey, hole, string and mud.
    pub fn from_config(cfg: &Config) -> Result<Self, TndError> {
        cfg.validate().map_err(TndError::Config)?;
        let path = WellPath::from_config(cfg).map_err(TndError::Config)?;
        let hole = Hole::from_config(cfg).map_err(TndError::Config)?;
        let rho = cfg.material.density_kg_m3;
        let k_b = 1.0 - cfg.well.mud_density_g_cm3 * G_CM3 / rho;
        let components = cfg
            .string
            .sections
            .iter()
            .map(|s| {
                let (od, id) = (mm_to_m(s.od_mm), mm_to_m(s.id_mm));
                let mass = s
                    .linear_mass_kg_m
                    .unwrap_or(rho * std::f64::consts::PI / 4.0 * (od * od - id * id));
                Component {
                    name: s.name.to_string(),
                    length_m: s.length_m,
                    weight_n_m: k_b * G_STANDARD * mass,
                    contact_radius_m: mm_to_m(s.contact_diameter_mm.unwrap_or(s.od_mm)) / 2.0,
                }
            })
            .collect();
        let pipe_adjustable = cfg
            .string
            .sections
            .first()
            .is_some_and(|s| s.kind == SectionKind::Pipe);
        Ok(Self {
            path,
            hole,
            components,
            pipe_adjustable,
            max_element_m: 10.0,
            block_weight_n: 0.0,
        })
    }

    /// The configured string length (the configured bit depth), m.
    pub fn string_length_m(&self) -> f64 {
        self.components.iter().map(|c| c.length_m).sum()
    }

    /// Length of everything below the top component, m (the shallowest bit depth when the top
    /// is pipe).
    pub fn fixed_length_m(&self) -> f64 {
        self.components.iter().skip(1).map(|c| c.length_m).sum()
    }

    /// The components with the top one's length set so the bit is at `bit_md_m`, and each
    /// component's (top, bottom) MD.
    fn placed(&self, bit_md_m: f64) -> Result<Vec<(f64, f64, &Component)>, TndError> {
        let total = self.string_length_m();
        if (bit_md_m - total).abs() > 1e-9 {
            if !self.pipe_adjustable {
                return Err(TndError::NotAdjustable {
                    bit_md_m,
                    configured_m: total,
                });
            }
            if bit_md_m < self.fixed_length_m() {
                return Err(TndError::TooShallow {
                    bit_md_m,
                    fixed_m: self.fixed_length_m(),
                });
            }
        }
        let end = self.path.end_md();
        if self.path.stations() > 1 && bit_md_m > end + 1e-9 {
            return Err(TndError::BelowSurvey {
                bit_md_m,
                end_md_m: end,
            });
        }
        let mut out = Vec::with_capacity(self.components.len());
        let mut bottom = bit_md_m;
        for (i, c) in self.components.iter().enumerate().rev() {
            let top = if i == 0 { 0.0 } else { bottom - c.length_m };
            out.push((top, bottom, c));
            bottom = top;
        }
        Ok(out)
    }

    /// Element boundaries from the bit up to 0 (decreasing MD).
    fn grid(&self, placed: &[(f64, f64, &Component)], bit_md_m: f64) -> Vec<f64> {
        let mut breaks: Vec<f64> = placed.iter().map(|p| p.0).collect();
        breaks.extend(self.path.station_mds());
        breaks.extend(self.hole.boundaries());
        breaks.push(bit_md_m);
        breaks.push(0.0);
        breaks.retain(|b| b.is_finite() && *b >= 0.0 && *b <= bit_md_m);
        breaks.sort_by(|a, b| b.total_cmp(a));
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let h = self.max_element_m.max(1e-3);
        let mut grid = Vec::with_capacity(breaks.len() + (bit_md_m / h) as usize + 2);
        for w in breaks.windows(2) {
            let (lo, hi) = (w[0], w[1]); // lo deeper
            let n = ((lo - hi) / h).ceil().max(1.0) as usize;
            for j in 0..n {
                grid.push(lo - (lo - hi) * j as f64 / n as f64);
            }
        }
        grid.push(0.0);
        grid
    }

    /// Solve one case: bit at `bit_md_m` with effective tension `bit_tension_n` (−WOB drilling,
    /// 0 off bottom) and torque `bit_torque_nm`, moving as `motion`, with `friction`. If
    /// `profile` is given it receives a row per element boundary, bit first.
    pub fn solve(
        &self,
        bit_md_m: f64,
        bit_tension_n: f64,
        bit_torque_nm: f64,
        motion: Motion,
        friction: Friction,
        mut profile: Option<&mut Vec<ProfileRow>>,
    ) -> Result<Loads, TndError> {
        let placed = self.placed(bit_md_m)?;
        let grid = self.grid(&placed, bit_md_m);
        let sign = match motion {
            Motion::PickUp => 1.0,
            Motion::SlackOff => -1.0,
            Motion::Rotating => 0.0,
        };
        let rotating = motion == Motion::Rotating;
        let mut tension = bit_tension_n;
        let mut torque = if rotating { bit_torque_nm } else { 0.0 };
        let mut min_tension = tension;
        let mut comp = 0usize; // index into `placed` (bit first)
        for w in grid.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let ds = lo - hi;
            if ds <= 0.0 {
                continue;
            }
            let mid = 0.5 * (lo + hi);
            while comp + 1 < placed.len() && mid < placed[comp].0 {
                comp += 1;
            }
            let c = placed[comp].2;
            let mu = match friction {
                Friction::Uniform(m) => m,
                Friction::Configured => self.hole.at(mid).friction,
            };
            let (w_n, r) = (c.weight_n_m, c.contact_radius_m);
            let p_lo = self.path.at_from_above(lo);
            let p_mid = self.path.at(mid);
            let p_hi = self.path.at(hi);
            let (s_lo, s_mid, s_hi) = (Stage::of(&p_lo), Stage::of(&p_mid), Stage::of(&p_hi));
            // dT/dx with x = height above `lo` (going up): w cos i + sign μ |n|.
            let rate = |st: &Stage, t: f64| {
                let n = st.normal(t, w_n);
                (w_n * st.t[2] + sign * mu * n, n)
            };
            if let Some(p) = profile.as_deref_mut()
                && p.is_empty()
            {
                p.push(ProfileRow {
                    md_m: lo,
                    path: p_lo,
                    tension_n: tension,
                    normal_n_m: s_lo.normal(tension, w_n),
                    torque_nm: torque,
                    friction: mu,
                });
            }
            let (k1, n1) = rate(&s_lo, tension);
            let (k2, n2) = rate(&s_mid, tension + 0.5 * ds * k1);
            let (k3, n3) = rate(&s_mid, tension + 0.5 * ds * k2);
            let (k4, n4) = rate(&s_hi, tension + ds * k3);
            tension += ds / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            if rotating {
                torque += ds / 6.0 * mu * r * (n1 + 2.0 * n2 + 2.0 * n3 + n4);
            }
            min_tension = min_tension.min(tension);
            if let Some(p) = profile.as_deref_mut() {
                p.push(ProfileRow {
                    md_m: hi,
                    path: p_hi,
                    tension_n: tension,
                    normal_n_m: s_hi.normal(tension, w_n),
                    torque_nm: torque,
                    friction: mu,
                });
            }
        }
        Ok(Loads {
            hook_load_n: tension + self.block_weight_n,
            surface_torque_nm: torque,
            min_tension_n: min_tension,
        })
    }
}

/// The four standard cases at one bit depth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DepthLoads {
    /// Bit depth, m.
    pub bit_md_m: f64,
    /// Hook load tripping out, N.
    pub pick_up_n: f64,
    /// Hook load tripping in, N.
    pub slack_off_n: f64,
    /// Hook load rotating off bottom, N.
    pub rotating_n: f64,
    /// Hook load drilling (rotating on bottom at the WOB), N.
    pub drilling_n: f64,
    /// Surface torque rotating off bottom, N·m.
    pub off_bottom_torque_nm: f64,
    /// Surface torque drilling (with the bit torque), N·m.
    pub drilling_torque_nm: f64,
}

impl Tnd {
    /// All four cases at `bit_md_m` for drilling at `wob_n` with bit torque `bit_torque_nm`.
    pub fn depth_loads(
        &self,
        bit_md_m: f64,
        wob_n: f64,
        bit_torque_nm: f64,
        friction: Friction,
    ) -> Result<DepthLoads, TndError> {
        let up = self.solve(bit_md_m, 0.0, 0.0, Motion::PickUp, friction, None)?;
        let down = self.solve(bit_md_m, 0.0, 0.0, Motion::SlackOff, friction, None)?;
        let rot = self.solve(bit_md_m, 0.0, 0.0, Motion::Rotating, friction, None)?;
        let drill = self.solve(
            bit_md_m,
            -wob_n,
            bit_torque_nm,
            Motion::Rotating,
            friction,
            None,
        )?;
        Ok(DepthLoads {
            bit_md_m,
            pick_up_n: up.hook_load_n,
            slack_off_n: down.hook_load_n,
            rotating_n: rot.hook_load_n,
            drilling_n: drill.hook_load_n,
            off_bottom_torque_nm: rot.surface_torque_nm,
            drilling_torque_nm: drill.surface_torque_nm,
        })
    }
}

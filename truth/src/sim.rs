//! The simulator: one torsional and one axial characteristic line (`crate::line`) for the whole
//! string, coupled by soft-string wall friction along the string and by the bit law at the bottom,
//! with the top boundaries of `crate::top` and an optional mud motor (`crate::motor`).
//!
//! One step Δt (all of it O(K), no iteration except the scalar Newton of the paper law at the bit):
//!
//! 1. axial friction capacities from the lagged tension and the lagged angular speed (the Coulomb
//!    force μ·n·ℓ is split along the sliding velocity (u̇, r·ω): the axial node gets the fraction
//!    |u̇|/|(u̇, rω)| of it, the torsional node |rω|/|(u̇, rω)| — the direction lags one step, the
//!    magnitude and the stick are exact; both at rest: each direction may hold the full μ·n·ℓ);
//! 2. axial sweep; top: hook fixed or block velocity (hook load = the top node's reaction); bit:
//!    the axial bit law (rock spring, applied force, or the depth-of-cut law);
//! 3. torsional friction capacities from the fresh tension and axial speed; torsional sweep;
//!    mud motor; top: prescribed speed or the top drive; bit: the torsional bit law;
//! 4. bit kinematics (trapezoid) and the bottom-hole profile.
//!
//! Units: SI everywhere; the configuration's units are converted once in [`Simulator::new`]
//! through `drilltwin_shared::units`.

use std::sync::Arc;

use drilltwin_shared::config::{BitAxial, Config, ConfigError, Initial};
use drilltwin_shared::units::{MM, kn_to_n, rpm_to_rad_s};

use crate::bit::{PaperLaw, Profile, Rgd};
use crate::line::{Family, Interp, Line, StringModel};
use crate::motor::MudMotor;
use crate::node::coulomb;
use crate::path::{Vertical, WellPath};
use crate::top::{DriveState, TopDrive};

/// Which bit–rock law acts at the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BitLaw {
    /// The paper's velocity-weakening law with the configuration's `[bit_rock]` (MODEL.md §4)
    /// and axial model (rock spring or applied force).
    Paper,
    /// The Richard–Germay–Detournay depth-of-cut law.
    Rgd(Rgd),
}

/// The torsional top boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Top {
    /// The quill turns at the set-point exactly (an ideal speed source).
    Speed,
    /// A top drive with inertia and a PI speed controller on the set-point.
    Drive(TopDrive),
}

/// The axial top boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxialTop {
    /// The hook does not move.
    Hook,
    /// The block moves at the velocity set by [`Simulator::set_block_velocity`] (+ down).
    Block,
}

/// Options of a truth run that the configuration schema does not carry.
#[derive(Clone)]
pub struct Options {
    /// Time step, s (the grids have Δx = c·Δt; 5 ms gives 343 torsional cells of 15.9 m and 213
    /// axial cells of 25.6 m on the paper's 5450 m string, Nyquist 100 Hz; the paper case's limit
    /// cycle changes by < 0.3 % between 5, 2, 1 and 0.5 ms).
    pub dt_s: f64,
    /// Bit law.
    pub bit_law: BitLaw,
    /// Torsional top boundary.
    pub top: Top,
    /// Axial top boundary.
    pub axial_top: AxialTop,
    /// Well path (inclination, curvature, hole diameter and friction per MD).
    pub path: Arc<dyn WellPath>,
    /// A mud motor in the BHA.
    pub motor: Option<MudMotor>,
    /// 0: start on bottom at the configured WOB; > 0: start with the bit this far off bottom, m.
    pub off_bottom_m: f64,
}

impl std::fmt::Debug for Options {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Options")
            .field("dt_s", &self.dt_s)
            .field("bit_law", &self.bit_law)
            .field("top", &self.top)
            .field("axial_top", &self.axial_top)
            .field("motor", &self.motor)
            .field("off_bottom_m", &self.off_bottom_m)
            .finish_non_exhaustive()
    }
}

impl Options {
    /// Paper law, ideal speed source, hook fixed, vertical hole with the configuration's wall
    /// friction factor, on bottom, Δt = 5 ms.
    pub fn from_config(cfg: &Config) -> Self {
        Self {
            dt_s: 5.0e-3,
            bit_law: BitLaw::Paper,
            top: Top::Speed,
            axial_top: AxialTop::Hook,
            path: Arc::new(Vertical {
                friction: cfg.contact.friction,
            }),
            motor: None,
            off_bottom_m: 0.0,
        }
    }
}

/// Why a simulator could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum TruthError {
    /// The configuration is invalid.
    Config(ConfigError),
    /// The impact tool's loads are not modelled here (its section is, as a collar).
    ToolNotModelled,
    /// An option is out of range.
    Option {
        /// The option.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The paper law's slip branch would not be monotone at the bit: the bit cell's impedance is
    /// below the law's largest negative slope (use a smaller Δt).
    NotMonotone {
        /// Bit cell impedance + drag, N·m·s/rad.
        impedance: f64,
        /// γ(μ_s − μ_c)·W·R, N·m·s/rad.
        weakening: f64,
    },
    /// `initial = "steady"` is supported with the paper law only.
    SteadyNeedsPaperLaw,
}

impl std::fmt::Display for TruthError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Config(e) => write!(f, "configuration: {e}"),
            Self::ToolNotModelled => write!(
                f,
                "tool.enabled = true: the impact tool's loads are not modelled by the truth simulator (use the conventional BHA or tool.enabled = false)"
            ),
            Self::Option {
                name,
                value,
                allowed,
            } => write!(f, "option {name} = {value}: allowed {allowed}"),
            Self::NotMonotone {
                impedance,
                weakening,
            } => write!(
                f,
                "bit law not monotone: bit-cell impedance {impedance:.1} N·m·s/rad ≤ velocity weakening {weakening:.1} N·m·s/rad; use a smaller dt"
            ),
            Self::SteadyNeedsPaperLaw => {
                write!(f, "sim.initial = \"steady\" needs the paper bit law")
            }
        }
    }
}

impl std::error::Error for TruthError {}

/// One output sample (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Quill (surface) speed, rad/s.
    pub surface_speed_rad_s: f64,
    /// Surface torque as a rig measures it, N·m: the motor torque with a top drive (it includes
    /// J·θ̈), the string's reaction at the quill with a prescribed speed.
    pub surface_torque_nm: f64,
    /// Torque in the string at the quill, N·m.
    pub string_torque_top_nm: f64,
    /// Speed set-point, rad/s.
    pub speed_setpoint_rad_s: f64,
    /// Hook load, N.
    pub hook_load_n: f64,
    /// Surface WOB: the off-bottom (frictionless static) hook load minus the hook load, N.
    pub surface_wob_n: f64,
    /// Block position from the start, m (+ down).
    pub block_position_m: f64,
    /// Block velocity, m/s (+ down).
    pub block_velocity_m_s: f64,
    /// Bit depth (string length + bit displacement), m.
    pub bit_depth_m: f64,
    /// Hole depth, m.
    pub hole_depth_m: f64,
    /// Mud flow, m³/s (NaN: none set).
    pub flow_m3_s: f64,
    /// True bit speed, rad/s.
    pub bit_speed_rad_s: f64,
    /// True bit torque, N·m.
    pub bit_torque_nm: f64,
    /// True WOB at the bit, N.
    pub wob_at_bit_n: f64,
    /// Bit stuck (ω = 0 exactly).
    pub stuck: bool,
    /// Bit axial speed, m/s (+ down).
    pub bit_axial_velocity_m_s: f64,
    /// Depth of cut per revolution n·d_n (depth-of-cut law), m.
    pub depth_of_cut_m: f64,
    /// Motor (rotor relative to stator) speed, rad/s (0 without a motor).
    pub motor_speed_rad_s: f64,
}

enum LawState {
    Paper {
        law: PaperLaw,
        axial: BitAxial,
        k_r: f64,
        c_r: f64,
        u_rock: f64,
        dynamic_w: bool,
    },
    Rgd {
        law: Rgd,
        profile: Profile,
    },
}

/// The truth simulator (see the module head). Build with [`Simulator::new`], advance with
/// [`Simulator::step`], read with [`Simulator::sample`].
pub struct Simulator {
    dt: f64,
    tors: Line,
    ax: Line,
    t_from_a: Interp,
    law: LawState,
    drive: Option<(TopDrive, DriveState)>,
    axial_top: AxialTop,
    motor: Option<(MudMotor, usize)>,
    flow_m3_s: f64,
    // Set-point schedule.
    target_rad_s: f64,
    spinup_s: f64,
    manual_setpoint: Option<f64>,
    // Static WOB and its harmonic.
    w0: f64,
    w_amp: f64,
    bit_factor: f64,
    // State.
    time: f64,
    steps: u64,
    omega_top: f64,
    theta_top: f64,
    surface_torque: f64,
    string_torque_top: f64,
    setpoint: f64,
    hook_load: f64,
    hook_ref: f64,
    block_v: f64,
    block_x: f64,
    u_bit: f64,
    v_bit: f64,
    theta_bit: f64,
    omega_bit: f64,
    bit_torque: f64,
    bit_force: f64,
    stuck: bool,
    d_n: f64,
    motor_rel: f64,
    length_m: f64,
}

impl Simulator {
    /// Build the simulator for a configuration and the options.
    pub fn new(cfg: &Config, o: &Options) -> Result<Self, TruthError> {
        cfg.validate().map_err(TruthError::Config)?;
        if cfg.tool.enabled {
            return Err(TruthError::ToolNotModelled);
        }
        if !(o.dt_s.is_finite() && o.dt_s > 0.0 && o.dt_s <= 0.05) {
            return Err(TruthError::Option {
                name: "dt_s",
                value: o.dt_s,
                allowed: "0 < dt ≤ 0.05 s",
            });
        }
        if !(o.off_bottom_m.is_finite() && o.off_bottom_m >= 0.0) {
            return Err(TruthError::Option {
                name: "off_bottom_m",
                value: o.off_bottom_m,
                allowed: "≥ 0 m",
            });
        }
        let model = StringModel::from_config(cfg);
        let path = o.path.as_ref();
        let beta = cfg.damping.rayleigh_beta_s;
        let mut tors = Line::new(&model, path, Family::Torsion, o.dt_s, beta);
        let mut ax = Line::new(&model, path, Family::Axial, o.dt_s, beta);
        tors.link(&ax);
        ax.link(&tors);
        let t_from_a = Interp::new(&ax, &tors.depth_m);

        let w0 = kn_to_n(cfg.operation.wob_kn);
        let on_bottom = o.off_bottom_m == 0.0;
        let f_bit0 = if on_bottom { w0 } else { 0.0 };
        let radius_m = cfg.bit_rock.bit_diameter_mm * MM / 2.0;
        let law = match o.bit_law {
            BitLaw::Paper => {
                let law = PaperLaw {
                    mu_c: cfg.bit_rock.mu_c,
                    mu_s: cfg.bit_rock.mu_s,
                    gamma_s_rad: cfg.bit_rock.gamma_s_rad,
                    radius_m,
                };
                let k_bit = tors.bottom_law().1;
                let weak = law.max_weakening(w0);
                if k_bit <= weak {
                    return Err(TruthError::NotMonotone {
                        impedance: k_bit,
                        weakening: weak,
                    });
                }
                let k_r = cfg.bit_rock.rock_stiffness_n_m;
                LawState::Paper {
                    law,
                    axial: cfg.bit_rock.axial_model,
                    k_r,
                    c_r: cfg.bit_rock.rock_damping_n_s_m,
                    u_rock: if on_bottom { -w0 / k_r } else { o.off_bottom_m },
                    dynamic_w: cfg.bit_rock.dynamic_wob_in_torque,
                }
            }
            BitLaw::Rgd(r) => {
                if r.blades == 0
                    || !(r.epsilon_pa > 0.0
                        && r.zeta > 0.0
                        && r.sigma_pa >= 0.0
                        && r.wearflat_m >= 0.0
                        && r.mu >= 0.0
                        && r.gamma >= 0.0
                        && r.radius_m > 0.0)
                {
                    return Err(TruthError::Option {
                        name: "rgd",
                        value: f64::NAN,
                        allowed: "blades ≥ 1, ε, ζ, a > 0, σ, ℓ, μ, γ ≥ 0",
                    });
                }
                let s0 = if on_bottom {
                    -(w0 - r.contact_force_max()).max(0.0) / r.cutting_stiffness()
                } else {
                    o.off_bottom_m
                };
                LawState::Rgd {
                    law: r,
                    profile: Profile::new(r.blades, r.profile_bins, s0),
                }
            }
        };
        if cfg.bit_rock.axial_model == BitAxial::Force && !on_bottom {
            return Err(TruthError::Option {
                name: "off_bottom_m",
                value: o.off_bottom_m,
                allowed: "0 with bit_rock.axial_model = \"force\"",
            });
        }

        let motor = match o.motor {
            Some(m) => {
                let j = tors.node_at(model.length_m - m.height_above_bit_m);
                if j == 0 || j >= tors.cells || !(m.rev_per_m3 > 0.0 && m.torque_per_pa > 0.0) {
                    return Err(TruthError::Option {
                        name: "motor",
                        value: m.height_above_bit_m,
                        allowed: "inside the string, positive rev_per_m3 and torque_per_pa",
                    });
                }
                Some((m, j))
            }
            None => None,
        };

        let hook_ref: f64 = ax.src.iter().sum();
        let mut sim = Self {
            dt: o.dt_s,
            t_from_a,
            law,
            drive: match o.top {
                Top::Speed => None,
                Top::Drive(d) => Some((d, DriveState::default())),
            },
            axial_top: o.axial_top,
            motor,
            flow_m3_s: f64::NAN,
            target_rad_s: rpm_to_rad_s(cfg.operation.surface_rpm),
            spinup_s: cfg.sim.spinup_s,
            manual_setpoint: None,
            w0,
            w_amp: kn_to_n(cfg.operation.wob_amplitude_kn),
            bit_factor: f64::from(cfg.operation.bit_factor),
            time: 0.0,
            steps: 0,
            omega_top: 0.0,
            theta_top: 0.0,
            surface_torque: 0.0,
            string_torque_top: 0.0,
            setpoint: 0.0,
            hook_load: 0.0,
            hook_ref,
            block_v: 0.0,
            block_x: 0.0,
            u_bit: 0.0,
            v_bit: 0.0,
            theta_bit: 0.0,
            omega_bit: 0.0,
            bit_torque: 0.0,
            bit_force: f_bit0,
            stuck: true,
            d_n: 0.0,
            motor_rel: 0.0,
            length_m: model.length_m,
            tors,
            ax,
        };
        sim.static_axial(f_bit0);
        if cfg.sim.initial == Initial::Steady {
            sim.steady_torsion()?;
        }
        Ok(sim)
    }

    /// Static axial equilibrium (frictionless, no motion) with bit force `f_bit`.
    fn static_axial(&mut self, f_bit: f64) {
        let k = self.ax.cells;
        let mut e = vec![0.0; k];
        e[k - 1] = f_bit - self.ax.src[k];
        for j in (1..k).rev() {
            e[j - 1] = e[j] - self.ax.src[j];
        }
        self.hook_load = -e[0] + self.ax.src[0];
        self.ax.set_cells(&e, &vec![0.0; k]);
        if let LawState::Rgd { law, .. } = &self.law {
            self.d_n = (f_bit - law.contact_force_max()).max(0.0) / law.cutting_stiffness();
        }
    }

    /// Uniform rotation at the target speed with the steady torque profile (paper law only).
    fn steady_torsion(&mut self) -> Result<(), TruthError> {
        let LawState::Paper { law, .. } = &self.law else {
            return Err(TruthError::SteadyNeedsPaperLaw);
        };
        let w = self.target_rad_s;
        let k = self.tors.cells;
        let mut caps = vec![0.0; k + 1];
        for (j, c) in caps.iter_mut().enumerate() {
            let g = self.tors.geo[j];
            *c = g.capacity(-self.t_from_a.at(&self.ax.effort, j)) * g.radius_m;
        }
        let mut t = vec![0.0; k];
        let t_bit = law.slip_torque(self.bit_force, w);
        t[k - 1] = t_bit + self.tors.drag[k] * w + caps[k] * w.signum();
        for j in (1..k).rev() {
            t[j - 1] = t[j] + self.tors.drag[j] * w + caps[j] * w.signum();
        }
        self.tors.set_cells(&t, &vec![w; k]);
        self.omega_top = w;
        self.omega_bit = w;
        self.stuck = false;
        self.bit_torque = t_bit;
        self.setpoint = w;
        self.string_torque_top = t[0];
        self.surface_torque = t[0] + self.tors.drag[0] * w;
        if let Some((d, s)) = &mut self.drive {
            s.omega = w;
            s.torque = self.surface_torque;
            s.integral = if d.ki_nm_rad > 0.0 {
                self.surface_torque / d.ki_nm_rad
            } else {
                0.0
            };
        }
        self.spinup_s = 0.0;
        Ok(())
    }

    /// Override the speed set-point from now on, rad/s (the default follows the configuration:
    /// `operation.surface_rpm`, ramped over `sim.spinup_s` from rest).
    pub fn set_speed_setpoint(&mut self, rad_s: f64) {
        self.manual_setpoint = Some(rad_s);
    }

    /// Block velocity, m/s (+ down); used with [`AxialTop::Block`].
    pub fn set_block_velocity(&mut self, m_s: f64) {
        self.block_v = m_s;
    }

    /// Mud flow, m³/s (drives the mud motor; reported in the samples).
    pub fn set_flow(&mut self, m3_s: f64) {
        self.flow_m3_s = m3_s;
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Cells of the torsional and the axial line.
    pub fn cells(&self) -> (usize, usize) {
        (self.tors.cells, self.ax.cells)
    }

    /// Off-bottom reference hook load (frictionless static: Σ buoyed weight × cos i), N.
    pub fn hook_reference_n(&self) -> f64 {
        self.hook_ref
    }

    fn scheduled_setpoint(&self, t: f64) -> f64 {
        if let Some(s) = self.manual_setpoint {
            return s;
        }
        if self.spinup_s > 0.0 {
            self.target_rad_s * (t / self.spinup_s).min(1.0)
        } else {
            self.target_rad_s
        }
    }

    /// Advance one step Δt.
    pub fn step(&mut self) {
        let dt = self.dt;
        let h = 0.5 * dt;
        let t1 = (self.steps + 1) as f64 * dt;

        // 1–2. Axial line.
        if self.ax.has_friction {
            // Lagged tension and angular speed.
            self.ax.update_caps(&self.tors, Family::Axial);
        }
        self.ax.sweep(None);
        let v_top = match self.axial_top {
            AxialTop::Hook => 0.0,
            AxialTop::Block => self.block_v,
        };
        let (b_top, k_top) = self.ax.top_law();
        self.hook_load = self.ax.src[0] - (b_top + k_top * v_top);
        self.ax.emit_top(v_top);
        self.block_x += v_top * dt;

        let ka = self.ax.cells;
        let (a_ax, k_ax) = self.ax.bottom_law();
        let p = a_ax + self.ax.src[ka];
        let wall_ax = self.ax.cap[ka];
        let harmonic = self.w_amp * (self.bit_factor * self.theta_bit).sin();
        let (v_bit, f_bit, w_f) = match &mut self.law {
            LawState::Paper {
                axial,
                k_r,
                c_r,
                u_rock,
                ..
            } => match axial {
                BitAxial::Force => {
                    let f = self.w0 + harmonic;
                    (coulomb(p - f, k_ax, wall_ax).0, f, 0.0)
                }
                BitAxial::RockSpring => {
                    let a = *k_r * (self.u_bit + h * self.v_bit - *u_rock) + harmonic;
                    let b = *k_r * h + *c_r;
                    let (vc, _) = coulomb(p - a, k_ax + b, wall_ax);
                    if a + b * vc > 0.0 {
                        (vc, a + b * vc, 0.0)
                    } else {
                        (coulomb(p, k_ax, wall_ax).0, 0.0, 0.0)
                    }
                }
            },
            LawState::Rgd { law, profile } => {
                let ahead = self.theta_bit + self.omega_bit * dt;
                let s = profile.surface_ahead(ahead, self.theta_bit);
                let d0 = self.u_bit + h * self.v_bit - s;
                let (v, w, wf, d, _) = law.solve_axial(p, k_ax, wall_ax, d0, h);
                self.d_n = d;
                (v, w, wf)
            }
        };
        self.ax.emit_bottom(v_bit);
        let u_new = self.u_bit + h * (self.v_bit + v_bit);

        // 3. Torsional line.
        if self.tors.has_friction {
            // Fresh tension and axial speed.
            self.tors.update_caps(&self.ax, Family::Torsion);
        }
        self.tors.sweep(self.motor.map(|(_, j)| j));
        if let Some((m, j)) = self.motor {
            let (a, b) = self.tors.incoming(j);
            let q = if self.flow_m3_s.is_finite() {
                self.flow_m3_s
            } else {
                0.0
            };
            let (t, wa, wb) = m.solve(q, a, b, self.tors.z[j - 1], self.tors.z[j]);
            self.tors.emit_split(j, wa, wb, t);
            self.motor_rel = wb - wa;
        }
        let set = self.scheduled_setpoint(t1);
        self.setpoint = set;
        let (b0, k0) = self.tors.top_law();
        let omega_top = match &mut self.drive {
            None => set,
            Some((d, s)) => {
                d.step(s, set, b0, k0, dt);
                s.omega
            }
        };
        self.tors.emit_top(omega_top);
        self.string_torque_top = b0 + k0 * omega_top;
        self.surface_torque = match &self.drive {
            None => self.string_torque_top,
            Some((_, s)) => s.torque,
        };

        let kt = self.tors.cells;
        let (a, k_t) = self.tors.bottom_law();
        let wall_t = self.tors.cap[kt];
        let solve = match &self.law {
            LawState::Paper { law, dynamic_w, .. } => {
                let w = if *dynamic_w {
                    f_bit
                } else {
                    self.w0 + harmonic
                };
                law.solve(a, k_t, wall_t, w)
            }
            LawState::Rgd { law, .. } => law.solve_torsion(a, k_t, wall_t, self.d_n, w_f),
        };
        self.tors.emit_bottom(solve.omega);

        // 4. Kinematics and the bottom-hole profile.
        let theta_new = self.theta_bit + h * (self.omega_bit + solve.omega);
        if let LawState::Rgd { profile, .. } = &mut self.law {
            profile.sweep(self.theta_bit, theta_new, self.u_bit, u_new);
        }
        self.theta_top += h * (self.omega_top + omega_top);
        self.omega_top = omega_top;
        self.u_bit = u_new;
        self.v_bit = v_bit;
        self.theta_bit = theta_new;
        self.omega_bit = solve.omega;
        self.bit_torque = solve.torque;
        self.bit_force = f_bit;
        self.stuck = solve.stuck;
        self.ax.commit();
        self.tors.commit();
        self.steps += 1;
        self.time = t1;
    }

    /// The outputs now.
    pub fn sample(&self) -> Sample {
        let hole = match &self.law {
            LawState::Paper { u_rock, axial, .. } => match axial {
                BitAxial::RockSpring => self.length_m + *u_rock,
                BitAxial::Force => self.length_m + self.u_bit,
            },
            LawState::Rgd { .. } => self.length_m + self.u_bit - self.d_n.max(0.0),
        };
        let blades = match &self.law {
            LawState::Rgd { law, .. } => f64::from(law.blades),
            LawState::Paper { .. } => 0.0,
        };
        Sample {
            t_s: self.time,
            surface_speed_rad_s: self.omega_top,
            surface_torque_nm: self.surface_torque,
            string_torque_top_nm: self.string_torque_top,
            speed_setpoint_rad_s: self.setpoint,
            hook_load_n: self.hook_load,
            surface_wob_n: self.hook_ref - self.hook_load,
            block_position_m: self.block_x,
            block_velocity_m_s: match self.axial_top {
                AxialTop::Hook => 0.0,
                AxialTop::Block => self.block_v,
            },
            bit_depth_m: self.length_m + self.u_bit,
            hole_depth_m: hole,
            flow_m3_s: self.flow_m3_s,
            bit_speed_rad_s: self.omega_bit,
            bit_torque_nm: self.bit_torque,
            wob_at_bit_n: self.bit_force,
            stuck: self.stuck,
            bit_axial_velocity_m_s: self.v_bit,
            depth_of_cut_m: blades * self.d_n.max(0.0),
            motor_speed_rad_s: self.motor_rel,
        }
    }

    /// Step to time `t_s` (no step if already there or past it).
    pub fn run_to(&mut self, t_s: f64) {
        let target = (t_s / self.dt).round() as u64;
        while self.steps < target {
            self.step();
        }
    }

    /// Run for `duration_s`, calling `f` with a sample at every multiple of 1/`rate_hz`
    /// (starting with t = 0). `rate_hz` must divide 1/Δt.
    pub fn run(
        &mut self,
        duration_s: f64,
        rate_hz: f64,
        mut f: impl FnMut(&Sample),
    ) -> Result<u64, TruthError> {
        let per = 1.0 / (rate_hz * self.dt);
        let m = per.round();
        if !(rate_hz.is_finite() && rate_hz > 0.0 && m >= 1.0 && (per - m).abs() < 1e-6 * m) {
            return Err(TruthError::Option {
                name: "rate_hz",
                value: rate_hz,
                allowed: "a positive divisor of 1/dt",
            });
        }
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(TruthError::Option {
                name: "duration_s",
                value: duration_s,
                allowed: "≥ 0 s",
            });
        }
        let m = m as u64;
        let n = (duration_s * rate_hz + 1e-9).floor() as u64;
        f(&self.sample());
        for _ in 0..n {
            for _ in 0..m {
                self.step();
            }
            f(&self.sample());
        }
        Ok(n + 1)
    }
}

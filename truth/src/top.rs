//! The top boundary in torsion: a prescribed quill speed, or a top drive as a machine.
//!
//! **Top drive**: drive inertia J (motor, gearbox, quill, referred to the quill), a PI speed
//! controller on the set-point Ω_set with a torque limit (anti-windup: the integral holds while
//! the torque is saturated), acting on the string's top cell (impedance Z₀) through the top node:
//!
//! ```text
//!   J·dω/dt = T_m − T_string,   T_string = b + k·ω
//!   (b: the arriving invariant T − Zω less the internal dashpot's pull of node 1;
//!    k = Z₀ + D₀ + c₀: the top cell's impedance, the lumped drag and the dashpot)
//!   T_m = sat( K_p·(Ω_set − ω) + K_i·∫(Ω_set − ω) dt, ±T_max )
//! ```
//!
//! integrated by backward Euler (implicit in ω, so a stiff controller is stable at any Δt). The
//! rig's measured torque (from motor current) is T_m = T_string + J·θ̈ — it includes the drive's
//! own inertial torque (issue 15 item 2).
//!
//! **Soft torque** (impedance matching, after Kyllingstad & Nessjøen 2009, SPE/IADC 119660
//! "SoftSpeed"; not retrieved, the tuning below is derived here): the drive's impedance seen by
//! the string is Z_TD(iω) = K_p + i(Jω − K_i/ω). With K_p = Z₀ and K_i = J·ω_s², Z_TD(iω_s) = Z₀:
//! a torsional wave at the stick–slip frequency ω_s is absorbed at the top instead of being
//! reflected (reflection coefficient (Z₀ − Z_TD)/(Z₀ + Z_TD) = 0).

/// A top drive's data-sheet and controller parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopDrive {
    /// Drive inertia referred to the quill, kg·m².
    pub inertia_kg_m2: f64,
    /// Proportional gain, N·m·s/rad.
    pub kp_nm_s_rad: f64,
    /// Integral gain, N·m/rad.
    pub ki_nm_rad: f64,
    /// Torque limit, N·m.
    pub max_torque_nm: f64,
}

impl TopDrive {
    /// A stiff speed controller [A]: J = 1000 kg·m², speed-loop bandwidth ≈ 2 Hz
    /// (K_p = J·2π·2), integral corner 0.2 Hz, 60 kN·m limit.
    pub fn stiff() -> Self {
        let j = 1000.0;
        let kp = j * 2.0 * std::f64::consts::PI * 2.0;
        Self {
            inertia_kg_m2: j,
            kp_nm_s_rad: kp,
            ki_nm_rad: kp * 2.0 * std::f64::consts::PI * 0.2,
            max_torque_nm: 60.0e3,
        }
    }

    /// Soft torque tuned to a pipe of impedance `z_pipe` (N·m·s/rad) and the stick–slip
    /// frequency `f_s_hz`: K_p = Z, K_i = J·(2π f_s)².
    pub fn soft_torque(inertia_kg_m2: f64, z_pipe: f64, f_s_hz: f64, max_torque_nm: f64) -> Self {
        let ws = 2.0 * std::f64::consts::PI * f_s_hz;
        Self {
            inertia_kg_m2,
            kp_nm_s_rad: z_pipe,
            ki_nm_rad: inertia_kg_m2 * ws * ws,
            max_torque_nm,
        }
    }
}

/// The top drive's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct DriveState {
    /// Quill speed, rad/s.
    pub(crate) omega: f64,
    /// Integral of the speed error, rad.
    pub(crate) integral: f64,
    /// Motor torque of the last step, N·m.
    pub(crate) torque: f64,
}

impl TopDrive {
    /// One backward-Euler step: updates the quill speed and the motor torque in `s`. The string
    /// loads the quill with `b + k·ω` (see the module head).
    pub(crate) fn step(&self, s: &mut DriveState, set_rad_s: f64, b: f64, k: f64, dt: f64) {
        let m = self.inertia_kg_m2 / dt;
        let (kp, ki) = (self.kp_nm_s_rad, self.ki_nm_rad);
        // Unsaturated: (m + kp + ki dt + k) ω = m ω_n + kp Ω + ki (I + dt Ω) − b.
        let w = (m * s.omega + kp * set_rad_s + ki * (s.integral + dt * set_rad_s) - b)
            / (m + kp + ki * dt + k);
        let integral = s.integral + dt * (set_rad_s - w);
        let t = kp * (set_rad_s - w) + ki * integral;
        if t.abs() <= self.max_torque_nm {
            *s = DriveState {
                omega: w,
                integral,
                torque: t,
            };
        } else {
            let t = self.max_torque_nm.copysign(t);
            let w = (m * s.omega + t - b) / (m + k);
            s.omega = w;
            s.torque = t;
        }
    }
}

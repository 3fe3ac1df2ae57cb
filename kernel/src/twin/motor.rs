//! The mud motor in the twin's torsional chain ([`crate::motor`], `[motor]`, issue 15 item 3).
//!
//! The power section is the element `e` whose lower node is the first at or below the motor's
//! position (`height_above_bit_m` above the bit): node `e − 1` is the stator (it turns with the
//! string above), node `e` the rotor's top (the rotor, bearing section and bit below turn with
//! it). The element's torsional stiffness is removed (its GJ set to 0 in the model before the
//! system is assembled, so its elastic torque and its torsion–flexure coupling are 0) and
//! replaced by the motor's torque pair T = D_m·(ω_free − (φ̇_e − φ̇_{e−1})):
//!
//! * the dashpot D_m on the relative speed enters the Newmark-effective matrix like any damper,
//!   `K̂ += a1·D_m` on the two diagonal entries and `−a1·D_m` on their coupling (implicit,
//!   stable at any Δt), and its history term `D_m·(z_e − z_{e−1})` the right-hand side, with
//!   `z = a1·φ + a4·φ̇ + a5·φ̈` (MODEL.md §7);
//! * the constant part ±D_m·ω_free (flow from the `FLOW` channel; none yet: 0, flagged
//!   `Health::DRIVE_INPUT_MISSING`, the motor stopped) is a load on the rotor and its reaction on
//!   the stator.
//!
//! The relative speed is frame-independent, so the twist formulation (DOFs relative to the
//! top) holds as it is; the rotor side's twist grows by ω_rel per second (no wrap: f64 keeps
//! 1e-10 rad resolution at 10⁶ rad, ≈ 30 h at 90 rpm). The bit speed the bit law sees is the
//! absolute Ω + φ̇_bit, the string's plus the motor's. The static state (start, recovery) solves
//! the steady motor speed from the bit's slip torque and the rotor's fluid drag by bisection
//! (bounded: 60 halvings) and winds the string with the original element stiffness across the
//! motor (any stiffness gives the same torques; the rotor's twist offset is arbitrary).

use drilltwin_shared::config::{Config, ConfigError, Key};
use drilltwin_shared::wire::{Channels, Health};

use super::Twin;
use crate::model::{Model, element};
use crate::motor::MotorParams;
use crate::solver::{Factor, thomas};

/// The motor's placement in the chain: its parameters, the power-section element `e` (stator
/// node e − 1, rotor node e) and that element's removed torsional stiffness GJ/L.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotorPlace {
    pub params: MotorParams,
    pub elem: usize,
    pub kt_removed: f64,
}

/// Place the motor of `cfg` in `model` (None without one): the element whose lower node is the
/// first at or below the motor's depth, never the top element; its GJ is set to 0.
pub(super) fn place<const N: usize>(
    model: &mut Model<N>,
    cfg: &Config,
) -> Result<Option<MotorPlace>, ConfigError> {
    if !cfg.motor.enabled {
        return Ok(None);
    }
    let params = MotorParams::new(&cfg.motor);
    let md = model.depth[N - 1] - params.height_above_bit_m;
    let Some(e) = (1..N).find(|&i| model.depth[i] >= md - 1e-9) else {
        return Err(ConfigError::OutOfRange {
            key: Key {
                path: "motor.height_above_bit_m",
                section: None,
            },
            value: params.height_above_bit_m,
            min: 0.0,
            max: model.depth[N - 1] - model.depth[0],
        });
    };
    let p = &mut model.elem[e];
    let kt_removed = element::bar_stiffness(p.gj, p.length);
    p.gj = 0.0;
    Ok(Some(MotorPlace {
        params,
        elem: e,
        kt_removed,
    }))
}

impl<const N: usize> Twin<N> {
    /// The mud motor's nodes (stator node, rotor node; the power section is the element between
    /// them), None without a motor.
    pub fn motor_nodes(&self) -> Option<(usize, usize)> {
        self.motor.map(|m| (m.elem - 1, m.elem))
    }

    /// Add the motor's dashpot to the assembled Newmark-effective torsional matrix and refactor
    /// it (once, at construction).
    pub(super) fn assemble_motor(&mut self) {
        let Some(m) = self.motor else { return };
        let (e, c) = (m.elem, self.nm.a1 * m.params.slope);
        self.sys.to_hat.d[e - 1] += c;
        self.sys.to_hat.d[e] += c;
        self.sys.to_hat.o[e] -= c;
        self.sys.to_fact = Factor::new(&self.sys.to_hat.d, &self.sys.to_hat.o);
    }

    /// The flow the motor sees this step, m³/s (0 while the channel has had no good value,
    /// flagged).
    fn motor_flow(&self, health: &mut Health) -> f64 {
        if self.last_good.valid.has(Channels::FLOW) {
            self.last_good.flow_in_m3_s
        } else {
            health.0 |= Health::DRIVE_INPUT_MISSING;
            0.0
        }
    }

    /// The motor's loads on this step's right-hand side: the dashpot's history term and the
    /// pair ±D_m·ω_free.
    #[inline]
    pub(super) fn motor_loads(&mut self, health: &mut Health) {
        let Some(m) = self.motor else { return };
        let q = self.motor_flow(health);
        let e = m.elem;
        let nm = self.nm;
        let z = |i: usize| nm.damp_term(self.to.x[i], self.to.v[i], self.to.a[i]);
        let d = m.params.slope;
        let t = d * (z(e) - z(e - 1)) + d * m.params.free_speed(q);
        self.work.to_r[e] += t;
        self.work.to_r[e - 1] -= t;
    }

    /// The motor's outputs: (rotor speed relative to the stator rad/s, torque N·m, differential
    /// pressure Pa), zeros without a motor; flags a differential pressure above the data sheet's
    /// maximum.
    pub(super) fn motor_output(&self, health: &mut Health) -> (f64, f64, f64) {
        let Some(m) = self.motor else {
            return (0.0, 0.0, 0.0);
        };
        let e = m.elem;
        let w_rel = self.to.v[e] - self.to.v[e - 1];
        let q = if self.last_good.valid.has(Channels::FLOW) {
            self.last_good.flow_in_m3_s
        } else {
            0.0
        };
        let t = m.params.torque(q, w_rel);
        let dp = m.params.differential_pressure(t);
        if dp > m.params.max_dp_pa {
            health.0 |= Health::DRIVE_AT_LIMIT;
        }
        (w_rel, t, dp)
    }

    /// The steady state with the motor (after [`Twin::set_static_state`]'s axial solve, if
    /// rotating at `omega` > 0 with WOB `w0`): the steady motor speed ω_r solving
    /// D_m·(ω_free − ω_r) = T_slip(W0, Ω + ω_r) + D_rotor·(Ω + ω_r) (bisection on [−Ω, ω_free];
    /// the bit held, ω_r = −Ω, if even that cannot turn it), the string wound for those torques,
    /// the rotor nodes at relative speed ω_r.
    pub(super) fn motor_static_state(&mut self, omega: f64, w0: f64) {
        let Some(m) = self.motor else { return };
        if omega == 0.0 {
            return;
        }
        let e = m.elem;
        let q = if self.last_good.valid.has(Channels::FLOW) {
            self.last_good.flow_in_m3_s
        } else {
            0.0
        };
        let d_rotor: f64 = self.sys.to_c[e..].iter().sum();
        let bit = self.model.bit;
        let f = |wr: f64| {
            let wb = omega + wr;
            m.params.torque(q, wr) - bit.slip_torque(w0, wb.max(0.0)) - d_rotor * wb
        };
        let (mut lo, mut hi) = (-omega, m.params.free_speed(q).max(0.0));
        let wr = if f(lo) <= 0.0 {
            lo
        } else {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let wb = omega + wr;
        let t_bit = if wb > 0.0 {
            bit.slip_torque(w0, wb)
        } else {
            0.0
        };
        let (mut d, mut o) = (self.sys.to_k.d, self.sys.to_k.o);
        d[e - 1] += m.kt_removed;
        d[e] += m.kt_removed;
        o[e] -= m.kt_removed;
        let mut r = [0.0; N];
        for (i, ri) in r.iter_mut().enumerate() {
            let w = if i >= e { wb } else { omega };
            *ri = -self.sys.to_c[i] * w;
        }
        r[N - 1] -= t_bit;
        let mut scratch = [0.0; N];
        self.to = super::ScalarState::zeros();
        thomas(&d, &o, &r, None, &mut self.to.x, &mut scratch);
        for v in self.to.v[e..].iter_mut() {
            *v = wr;
        }
        self.stuck = wb <= 0.0;
        self.work.to_x = self.to.x;
        self.work.bit_stuck = self.stuck;
        self.work.bit_torque = t_bit;
    }
}

//! Composite impact tool pulses (MODEL.md §5, paper eqs. 1, 2, 4).
//!
//! With τ = (t − t_on) mod T and the unit pulse p(τ; s, w) (rect: 1, half-sine: sin(π(τ−s)/w)
//! for s ≤ τ < s + w, else 0):
//!
//! * `F_tool(t) = F_A · p(τ; 0, t_a)` (eq. 1), positive downward;
//! * `T_tool(t) = T_A · p(τ; t_a + t_f, t_t)` (eq. 2), positive in the rotation direction;
//! * `T = t_a + t_f + t_t + t_r = 1/f`, applied at the tool node (eq. 4) or as a force pair.
//!
//! Presets: P1 rect, t_a = t_t = T/2, t_f = t_r = 0 (default); P2 half-sine, t_a = t_t = 5 ms,
//! t_f = 20 ms, the rest reversing time.

use drilltwin_shared::config::{PulseShape, Tool, ToolPreset};
use drilltwin_shared::units::{kn_to_n, knm_to_nm};

/// Resolved pulse timing and amplitudes, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulses {
    /// F_A, N.
    pub force: f64,
    /// T_A, N·m.
    pub torque: f64,
    /// Period T, s.
    pub period: f64,
    /// Axial contact time t_a, s.
    pub t_a: f64,
    /// Fluid transit time t_f, s.
    pub t_f: f64,
    /// Torsional contact time t_t, s.
    pub t_t: f64,
    /// Pulse shape.
    pub shape: PulseShape,
}

impl Pulses {
    /// Resolve a tool configuration (validated) into pulse timing.
    pub fn from_config(t: &Tool) -> Self {
        let period = 1.0 / t.frequency_hz;
        let (t_a, t_f, t_t, shape) = match t.preset {
            ToolPreset::P1 => (period / 2.0, 0.0, period / 2.0, PulseShape::Rect),
            ToolPreset::P2 => {
                let scale = (period / 0.1).min(1.0);
                (
                    0.005 * scale,
                    0.020 * scale,
                    0.005 * scale,
                    PulseShape::HalfSine,
                )
            }
            ToolPreset::Custom => (
                t.axial_contact_s,
                t.fluid_transit_s,
                t.torsional_contact_s,
                t.shape,
            ),
        };
        Self {
            force: kn_to_n(t.axial_force_kn),
            torque: knm_to_nm(t.torque_knm),
            period,
            t_a,
            t_f,
            t_t,
            shape,
        }
    }

    /// Reversing time t_r = T − t_a − t_f − t_t, s.
    pub fn reversing(&self) -> f64 {
        (self.period - self.t_a - self.t_f - self.t_t).max(0.0)
    }

    fn unit(&self, tau: f64, start: f64, width: f64) -> f64 {
        if width <= 0.0 || tau < start || tau >= start + width {
            return 0.0;
        }
        match self.shape {
            PulseShape::Rect => 1.0,
            PulseShape::HalfSine => libm::sin(core::f64::consts::PI * (tau - start) / width),
        }
    }

    /// (axial force N, torque N·m) at `t_since_on` seconds after the tool was switched on.
    pub fn loads(&self, t_since_on: f64) -> (f64, f64) {
        if t_since_on.is_nan() || t_since_on < 0.0 || !t_since_on.is_finite() {
            return (0.0, 0.0);
        }
        let tau = t_since_on - libm::floor(t_since_on / self.period) * self.period;
        (
            self.force * self.unit(tau, 0.0, self.t_a),
            self.torque * self.unit(tau, self.t_a + self.t_f, self.t_t),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p1_amplitude_period_duty_alternation() {
        let p = Pulses::from_config(&Tool::default());
        assert_eq!(p.period, 0.1);
        let dt = 1e-5;
        let n = 100_000; // 1 s = 10 periods
        let (mut f_on, mut t_on, mut both) = (0usize, 0usize, 0usize);
        let mut fmax: f64 = 0.0;
        let mut rising = [0.0f64; 16];
        let mut nr = 0;
        let mut prev = 0.0;
        for i in 0..n {
            let t = (i as f64 + 0.5) * dt;
            let (f, tq) = p.loads(t);
            fmax = fmax.max(f);
            if f > 0.0 {
                f_on += 1;
            }
            if tq > 0.0 {
                t_on += 1;
            }
            if f > 0.0 && tq > 0.0 {
                both += 1;
            }
            if f > 0.0 && prev == 0.0 && nr < rising.len() {
                rising[nr] = t;
                nr += 1;
            }
            prev = f;
        }
        assert_eq!(fmax, 60e3);
        assert!((f_on as f64 / n as f64 - 0.5).abs() < 1e-3);
        assert!((t_on as f64 / n as f64 - 0.5).abs() < 1e-3);
        assert_eq!(both, 0, "axial and torsional pulses alternate");
        assert!(((rising[nr - 1] - rising[0]) / (nr - 1) as f64 - 0.1).abs() < 1e-4);
    }

    #[test]
    fn custom_delay_and_half_sine() {
        let cfg = Tool {
            preset: ToolPreset::Custom,
            axial_contact_s: 0.01,
            fluid_transit_s: 0.02,
            torsional_contact_s: 0.01,
            shape: PulseShape::HalfSine,
            ..Tool::default()
        };
        let p = Pulses::from_config(&cfg);
        assert!((p.reversing() - 0.06).abs() < 1e-12);
        // axial peak at 5 ms, torque starts at t_a + t_f = 30 ms, peaks at 35 ms
        assert!((p.loads(0.005).0 - 60e3).abs() < 1e-6);
        assert_eq!(p.loads(0.029).1, 0.0);
        assert!((p.loads(0.035).1 - 1.6e3).abs() < 1e-6);
        assert_eq!(p.loads(0.045).1, 0.0);
        // next period
        assert!((p.loads(0.105).0 - 60e3).abs() < 1e-3);
        assert_eq!(p.loads(-1.0), (0.0, 0.0));
        assert_eq!(p.loads(f64::NAN), (0.0, 0.0));
    }
}

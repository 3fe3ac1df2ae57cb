//! Rig-like CSV of the truth simulator: the columns and display units of `drilltwin synth`
//! (`drilltwin_host::ingest::csv::WRITER_COLUMNS` then `drilltwin_host::synth::TRUTH_COLUMNS`; a
//! root-package test checks they are the same and that the host's reader reads the file), then
//! truth columns of this simulator that synth does not have. The unit conversions of the edge are
//! here and only here, through `drilltwin_shared::units`.
//!
//! Optional sensor noise (same figures as synth: 0.5 rpm, 1 % of torque, 2 kN of hook load) from
//! a seeded xorshift64* generator with Marsaglia's polar method, so a file is reproducible.

use std::io::Write;

use drilltwin_shared::units::{L_MIN, kn_to_n, n_to_kn, nm_to_knm, rad_s_to_rpm, rpm_to_rad_s};

use crate::sim::Sample;

/// The surface columns (as `drilltwin_host::ingest::csv::WRITER_COLUMNS`).
pub const SURFACE_COLUMNS: [&str; 8] = [
    "t_s",
    "surface_rpm",
    "surface_torque_knm",
    "hookload_kn",
    "wob_kn",
    "bit_depth_m",
    "flow_in_l_min",
    "tool_on",
];

/// The truth columns shared with `drilltwin synth` (as `drilltwin_host::synth::TRUTH_COLUMNS`).
pub const TRUTH_COLUMNS: [&str; 4] = [
    "true_bit_rpm",
    "true_bit_torque_knm",
    "true_wob_at_bit_kn",
    "true_stuck",
];

/// Truth columns of this simulator only (ignored by the host's reader: unknown names).
pub const EXTRA_TRUTH_COLUMNS: [&str; 5] = [
    "true_hookload_kn",
    "true_surface_rpm",
    "true_hole_depth_m",
    "true_depth_of_cut_mm",
    "true_motor_rpm",
];

/// What the `wob_kn` column carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WobColumn {
    /// The surface WOB a rig shows: the off-bottom hook load minus the hook load (noisy when
    /// the hook load is).
    Surface,
    /// A constant set-point, kN (what `drilltwin synth` writes today; the present host applies
    /// the WOB channel as a set-point).
    SetPoint(f64),
}

/// Sensor noise standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Surface speed, rpm.
    pub rpm: f64,
    /// Surface torque, relative.
    pub torque_rel: f64,
    /// Hook load, kN.
    pub hook_kn: f64,
    /// Seed.
    pub seed: u64,
}

impl SensorNoise {
    /// The figures of `drilltwin synth` (0.5 rpm, 1 %, 2 kN).
    pub fn synth_like(seed: u64) -> Self {
        Self {
            rpm: 0.5,
            torque_rel: 0.01,
            hook_kn: 2.0,
            seed,
        }
    }
}

/// A deterministic standard-normal generator (xorshift64*, polar method).
#[derive(Debug, Clone)]
pub struct Gaussian {
    x: u64,
    cached: Option<f64>,
}

impl Gaussian {
    /// A generator for `seed` (any value).
    pub fn new(seed: u64) -> Self {
        Self {
            x: seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1,
            cached: None,
        }
    }

    fn unit(&mut self) -> f64 {
        self.x ^= self.x >> 12;
        self.x ^= self.x << 25;
        self.x ^= self.x >> 27;
        let r = self.x.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (r >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }

    /// One N(0, 1) draw.
    pub fn draw(&mut self) -> f64 {
        if let Some(c) = self.cached.take() {
            return c;
        }
        loop {
            let (u, v) = (self.unit(), self.unit());
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.cached = Some(v * f);
                return u * f;
            }
        }
    }
}

/// Writes [`Sample`]s as rig-like CSV (see the module head).
pub struct CsvWriter<W: Write> {
    out: W,
    wob: WobColumn,
    noise: Option<(SensorNoise, Gaussian)>,
}

fn cell(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

impl<W: Write> CsvWriter<W> {
    /// Start a file (writes the header).
    pub fn new(mut out: W, wob: WobColumn, noise: Option<SensorNoise>) -> std::io::Result<Self> {
        let header: Vec<&str> = SURFACE_COLUMNS
            .iter()
            .chain(TRUTH_COLUMNS.iter())
            .chain(EXTRA_TRUTH_COLUMNS.iter())
            .copied()
            .collect();
        writeln!(out, "{}", header.join(","))?;
        Ok(Self {
            out,
            wob,
            noise: noise.map(|n| (n, Gaussian::new(n.seed))),
        })
    }

    /// Write one sample.
    pub fn write(&mut self, s: &Sample) -> std::io::Result<()> {
        let (mut rpm, mut torque, mut hook) =
            (s.surface_speed_rad_s, s.surface_torque_nm, s.hook_load_n);
        if let Some((n, g)) = &mut self.noise {
            rpm += rpm_to_rad_s(n.rpm) * g.draw();
            torque *= 1.0 + n.torque_rel * g.draw();
            hook += kn_to_n(n.hook_kn) * g.draw();
        }
        let wob_kn = match self.wob {
            WobColumn::Surface => n_to_kn(self.noise_free_ref(s) - hook),
            WobColumn::SetPoint(kn) => kn,
        };
        let row = [
            cell(s.t_s),
            cell(rad_s_to_rpm(rpm)),
            cell(nm_to_knm(torque)),
            cell(n_to_kn(hook)),
            cell(wob_kn),
            cell(s.bit_depth_m),
            cell(s.flow_m3_s / L_MIN),
            "0".to_string(),
            cell(rad_s_to_rpm(s.bit_speed_rad_s)),
            cell(nm_to_knm(s.bit_torque_nm)),
            cell(n_to_kn(s.wob_at_bit_n)),
            u8::from(s.stuck).to_string(),
            cell(n_to_kn(s.hook_load_n)),
            cell(rad_s_to_rpm(s.surface_speed_rad_s)),
            cell(s.hole_depth_m),
            cell(s.depth_of_cut_m / 1e-3),
            cell(rad_s_to_rpm(s.motor_speed_rad_s)),
        ];
        writeln!(self.out, "{}", row.join(","))
    }

    /// The off-bottom reference hook load of a sample (hook load + surface WOB).
    fn noise_free_ref(&self, s: &Sample) -> f64 {
        s.hook_load_n + s.surface_wob_n
    }

    /// Flush and return the inner writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_is_deterministic_and_standard() {
        let mut a = Gaussian::new(7);
        let mut b = Gaussian::new(7);
        let xs: Vec<f64> = (0..40_000).map(|_| a.draw()).collect();
        assert!(
            xs.iter()
                .zip((0..40_000).map(|_| b.draw()))
                .all(|(x, y)| *x == y)
        );
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.02 && (var - 1.0).abs() < 0.03,
            "{mean} {var}"
        );
    }

    #[test]
    fn header_and_row_widths_agree() {
        let mut w = CsvWriter::new(Vec::new(), WobColumn::Surface, None).unwrap();
        w.write(&Sample {
            flow_m3_s: f64::NAN,
            ..Sample::default()
        })
        .unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        assert_eq!(
            lines[0].split(',').count(),
            lines[1].split(',').count(),
            "{text}"
        );
        assert!(lines[0].starts_with("t_s,surface_rpm,"));
        // No flow: an empty cell, as the host's writer does for an invalid channel.
        assert_eq!(lines[1].split(',').nth(6), Some(""));
    }
}

//! A synthetic rig stream made by a "truth" twin (`drilltwin synth` writes it, `drilltwin run`
//! streams it through [`SynthSource`]).
//!
//! A twin built from the configuration (optionally with perturbed bit–rock and rock parameters,
//! so the estimating twin does not know the truth exactly) is stepped at its fixed `dt` with the
//! configured operating point (surface rpm, WOB set-point, tool on/off). At `rate_hz` it is
//! sampled into what a rig would record, in SI [`SurfaceSample`]s:
//!
//! | channel | value |
//! |---|---|
//! | surface speed | the truth twin's top-drive speed + N(0, 0.5 rpm) |
//! | surface torque | the truth twin's computed surface torque × (1 + N(0, 1 %)) |
//! | hook load | the truth twin's computed hook load + N(0, 2 kN) |
//! | WOB | the WOB set-point (a set-point, no noise) |
//! | bit depth | the string length |
//! | tool on | the configured tool state |
//!
//! With [`SynthOptions::hidden`] the truth twin also gets hidden bit–rock, damping and WOB-offset
//! parameters ([`Hidden`], issue 6's ranges): the set-point stays the reported WOB channel, the
//! truth is stepped with the offset WOB.
//!
//! and, separately ([`Truth`]), the true downhole channels: bit rpm, bit torque, WOB at the bit,
//! stuck. The noise comes from the seeded SplitMix64 + Box–Muller generator ([`crate::rng`]), so a run is
//! deterministic given the configuration and the seed.
//!
//! [`SynthStream`] produces the samples lazily (it owns the twin; build it on a thread with a
//! big stack, [`crate::twin_any::TWIN_STACK_BYTES`]); [`spawn`] runs it on such a thread and
//! hands the samples over a bounded channel; [`write`](fn@write) writes them (CSV or WITS0) with
//! the ingest writers, so what `synth` writes, `host` reads.

use std::cell::RefCell;
use std::io::Write;
use std::rc::Rc;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::time::{Duration, Instant};

use anyhow::Context;
use drilltwin_shared::units::{kn_to_n, n_to_kn, nm_to_knm, rad_s_to_rpm, rpm_to_rad_s};
use drilltwin_shared::{Channels, Config, Estimate, SurfaceInput, SurfaceSample};

use super::{CountedSource, Pull, SampleSource, SourceStats};
use crate::ingest::csv::CsvSurfaceWriter;
use crate::ingest::wits0::{ItemMap, Wits0Writer};
use crate::rng::Noise;
use crate::twin_any::{AnyTwin, TWIN_STACK_BYTES};

/// Surface speed noise, rpm (standard deviation).
pub const NOISE_RPM: f64 = 0.5;
/// Relative surface torque noise (standard deviation).
pub const NOISE_TORQUE_REL: f64 = 0.01;
/// Hook load noise, kN (standard deviation).
pub const NOISE_HOOK_KN: f64 = 2.0;

/// Names of the truth columns `synth` appends to its CSV (ignored by the CSV reader).
pub const TRUTH_COLUMNS: [&str; 4] = [
    "true_bit_rpm",
    "true_bit_torque_knm",
    "true_wob_at_bit_kn",
    "true_stuck",
];

/// Options of a synthetic stream.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Rig time to cover, s.
    pub duration_s: f64,
    /// Noise and perturbation seed.
    pub seed: u64,
    /// Relative perturbation of the truth twin's bit–rock and rock parameters (0 = the
    /// configuration exactly).
    pub perturb: f64,
    /// Hidden truth parameters applied after `perturb` (`None`: none). See [`Hidden`].
    pub hidden: Option<Hidden>,
}

impl Default for SynthOptions {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            duration_s: 60.0,
            seed: 1,
            perturb: 0.0,
            hidden: None,
        }
    }
}

/// Hidden parameters of a truth twin (issue 6): the bit–rock friction law, the damping and an
/// offset between the WOB set-point (what the rig reports) and the true static WOB at the bit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Hidden {
    /// μ_c of the truth.
    pub mu_c: f64,
    /// μ_s of the truth (≥ μ_c).
    pub mu_s: f64,
    /// Factor on γ.
    pub gamma_scale: f64,
    /// Factor on every damping coefficient (Rayleigh β, mud viscosity).
    pub damping_scale: f64,
    /// True static WOB = set-point × (1 + this).
    pub wob_offset_rel: f64,
}

impl Hidden {
    /// Draw from the ranges: μ_c ∈ [0.01, 0.03], μ_s ∈ [0.05, 0.08] (and ≥ μ_c),
    /// γ × [0.5, 1.5], damping × [0.5, 1.5], WOB offset ∈ [−10 %, +10 %], uniform.
    pub fn draw(seed: u64) -> Self {
        let mut n = Noise::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D).wrapping_add(11));
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * n.uniform();
        let mu_c = u(0.01, 0.03);
        let mu_s = u(0.05, 0.08).max(mu_c);
        Self {
            mu_c,
            mu_s,
            gamma_scale: u(0.5, 1.5),
            damping_scale: u(0.5, 1.5),
            wob_offset_rel: u(-0.1, 0.1),
        }
    }

    /// `cfg` with the hidden friction law and damping (the WOB offset acts in the stream).
    pub fn apply(&self, cfg: &Config) -> Config {
        let mut c = cfg.clone();
        c.bit_rock.mu_c = self.mu_c;
        c.bit_rock.mu_s = self.mu_s;
        c.bit_rock.gamma_s_rad *= self.gamma_scale;
        c.damping.rayleigh_beta_s *= self.damping_scale;
        c.damping.mud_plastic_viscosity_pa_s *= self.damping_scale;
        c
    }
}

/// The true downhole channels at a sample time (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Truth {
    /// Rig time, s.
    pub t_s: f64,
    /// Bit speed, rad/s.
    pub bit_speed_rad_s: f64,
    /// Bit torque, N·m.
    pub bit_torque_nm: f64,
    /// WOB at the bit (bit axial force), N.
    pub wob_at_bit_n: f64,
    /// Bit stuck (1) or not (0).
    pub stuck: u8,
}

impl Truth {
    fn from_estimate(t_s: f64, e: &Estimate) -> Self {
        Self {
            t_s,
            bit_speed_rad_s: e.bit_speed_rad_s,
            bit_torque_nm: e.bit_torque_nm,
            wob_at_bit_n: e.bit_force_n,
            stuck: e.stuck,
        }
    }

    /// The truth columns in display units ([`TRUTH_COLUMNS`]).
    pub fn display(&self) -> [f64; 4] {
        [
            rad_s_to_rpm(self.bit_speed_rad_s),
            nm_to_knm(self.bit_torque_nm),
            n_to_kn(self.wob_at_bit_n),
            f64::from(self.stuck),
        ]
    }
}

/// The truth twin's configuration: `cfg` with `mu_c`, `mu_s` and the rock stiffness scaled by
/// independent factors in `1 ± perturb`.
pub fn truth_config(cfg: &Config, perturb: f64, seed: u64) -> Config {
    let mut c = cfg.clone();
    if perturb > 0.0 {
        let mut n = Noise::new(seed.wrapping_mul(31).wrapping_add(7));
        let mut f = || 1.0 + perturb * (2.0 * n.uniform() - 1.0);
        c.bit_rock.mu_c *= f();
        c.bit_rock.mu_s *= f();
        c.bit_rock.rock_stiffness_n_m *= f();
    }
    c
}

/// A lazily generated synthetic stream (see the module docs). Yields `(sample, truth)` for
/// `t = k / rate_hz`, `k = 0 ..= duration · rate`.
pub struct SynthStream {
    twin: AnyTwin,
    noise: Noise,
    dt: f64,
    rate_hz: f64,
    k: u64,
    n: u64,
    steps: u64,
    omega: f64,
    w0: f64,
    w_true: f64,
    tool_on: bool,
    depth_m: f64,
}

impl SynthStream {
    /// Build the truth twin (call on a thread with a big stack).
    pub fn new(cfg: &Config, o: &SynthOptions) -> anyhow::Result<Self> {
        anyhow::ensure!(
            o.rate_hz.is_finite() && o.rate_hz > 0.0,
            "--rate-hz must be positive"
        );
        anyhow::ensure!(
            o.duration_s.is_finite() && o.duration_s >= 0.0,
            "--duration must be non-negative"
        );
        let mut tc = truth_config(cfg, o.perturb, o.seed);
        if let Some(h) = &o.hidden {
            tc = h.apply(&tc);
            // The truth starts in equilibrium at its true WOB.
            tc.operation.wob_kn *= 1.0 + h.wob_offset_rel;
        }
        let twin = AnyTwin::new(&tc).map_err(|e| anyhow::anyhow!("truth twin: {e}"))?;
        let w0 = kn_to_n(cfg.operation.wob_kn);
        Ok(Self {
            dt: twin.dt(),
            twin,
            noise: Noise::new(o.seed),
            rate_hz: o.rate_hz,
            k: 0,
            n: (o.duration_s * o.rate_hz).floor() as u64 + 1,
            steps: 0,
            omega: rpm_to_rad_s(cfg.operation.surface_rpm),
            w0,
            w_true: w0 * (1.0 + o.hidden.map_or(0.0, |h| h.wob_offset_rel)),
            tool_on: cfg.tool.enabled,
            depth_m: cfg.string_length_m(),
        })
    }

    /// Number of samples the stream yields.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// True if the stream yields nothing.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
}

impl Iterator for SynthStream {
    type Item = (SurfaceSample, Truth);

    fn next(&mut self) -> Option<Self::Item> {
        if self.k >= self.n {
            return None;
        }
        let t = self.k as f64 / self.rate_hz;
        let target = (t / self.dt).round() as u64;
        let mut e = self.twin.estimate();
        while self.steps < target {
            self.steps += 1;
            let ts = self.steps as f64 * self.dt;
            e = self.twin.step(&SurfaceInput::new(
                ts,
                self.omega,
                self.w_true,
                self.tool_on,
            ));
        }
        let surface = if self.k == 0 {
            self.omega
        } else {
            e.surface_speed_rad_s
        };
        let nz = &mut self.noise;
        let s = SurfaceSample {
            seq: self.k,
            source_time_s: t,
            receive_time_s: t,
            surface_speed_rad_s: surface + rpm_to_rad_s(NOISE_RPM) * nz.normal(),
            surface_torque_nm: e.surface_torque_nm * (1.0 + NOISE_TORQUE_REL * nz.normal()),
            hook_load_n: e.hook_load_n + kn_to_n(NOISE_HOOK_KN) * nz.normal(),
            wob_n: self.w0,
            bit_depth_m: self.depth_m,
            flow_in_m3_s: f64::NAN,
            valid: Channels(Channels::ALL & !Channels::FLOW),
            tool_on: u8::from(self.tool_on),
            _pad: [0; 3],
        };
        self.k += 1;
        Some((s, Truth::from_estimate(t, &e)))
    }
}

/// Run a [`SynthStream`] on its own big-stack thread; the samples arrive on the returned
/// channel (bounded, so the generator runs only as far ahead as the consumer allows). A
/// construction error arrives as the first (and only) item.
pub fn spawn(
    cfg: Config,
    o: SynthOptions,
) -> anyhow::Result<Receiver<anyhow::Result<(SurfaceSample, Truth)>>> {
    let (tx, rx): (SyncSender<_>, _) = sync_channel(4096);
    std::thread::Builder::new()
        .name("synth".into())
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || match SynthStream::new(&cfg, &o) {
            Ok(s) => {
                for item in s {
                    if tx.send(Ok(item)).is_err() {
                        return;
                    }
                }
            }
            Err(e) => {
                let _ = tx.send(Err(e));
            }
        })
        .context("cannot start the synth thread")?;
    Ok(rx)
}

/// Output format of [`write`](fn@write).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CSV ([`crate::ingest::csv::WRITER_COLUMNS`] + [`TRUTH_COLUMNS`]).
    Csv,
    /// WITS0 record-01 metric frames (surface channels only; the truth goes to a side file).
    Wits0,
}

impl Format {
    /// Every format.
    pub const ALL: [Format; 2] = [Format::Csv, Format::Wits0];

    /// The format's name (`csv`, `wits0`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Wits0 => "wits0",
        }
    }
}

/// What [`write`](fn@write) wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SynthSummary {
    /// Samples written.
    pub samples: u64,
}

/// Generate the stream and write it: CSV with the truth columns, or WITS0 frames (and, if
/// `truth` is given, the truth as CSV there).
pub fn write(
    cfg: &Config,
    o: &SynthOptions,
    format: Format,
    out: &mut dyn Write,
    mut truth: Option<&mut dyn Write>,
) -> anyhow::Result<SynthSummary> {
    let rx = spawn(cfg.clone(), o.clone())?;
    let mut n = 0u64;
    match format {
        Format::Csv => {
            let mut w = CsvSurfaceWriter::with_extra_columns(out, &TRUTH_COLUMNS)?;
            for item in rx {
                let (s, tr) = item?;
                w.write_with_extra(&s, &tr.display())?;
                n += 1;
            }
            w.flush()?;
        }
        Format::Wits0 => {
            let w = Wits0Writer::new(ItemMap::record01_metric()).with_decimals(6);
            let mut tw = truth.as_mut().map(|t| ::csv::Writer::from_writer(&mut **t));
            if let Some(tw) = tw.as_mut() {
                tw.write_record(std::iter::once("t_s").chain(TRUTH_COLUMNS))?;
            }
            for item in rx {
                let (s, tr) = item?;
                out.write_all(w.frame_string(&s).as_bytes())?;
                if let Some(tw) = tw.as_mut() {
                    let d = tr.display();
                    tw.write_record(std::iter::once(tr.t_s).chain(d).map(|v| v.to_string()))?;
                }
                n += 1;
            }
            if let Some(mut tw) = tw {
                tw.flush()?;
            }
            out.flush()?;
        }
    }
    Ok(SynthSummary { samples: n })
}

/// The synthetic stream of [`spawn`] as a source for the host loop: every sample it hands on
/// is counted read and passed, and its truth kept (the truth at sample `k` is `truth()[k]`).
pub struct SynthSource {
    rx: Receiver<anyhow::Result<(SurfaceSample, Truth)>>,
    truth: Rc<RefCell<Vec<Truth>>>,
    stats: SourceStats,
    error: Option<anyhow::Error>,
}

impl SynthSource {
    /// A source of the stream `rx` (from [`spawn`]).
    pub fn new(rx: Receiver<anyhow::Result<(SurfaceSample, Truth)>>) -> Self {
        Self {
            rx,
            truth: Rc::new(RefCell::new(Vec::new())),
            stats: SourceStats::default(),
            error: None,
        }
    }

    /// The truth of every sample handed on so far (shared: it grows while the host runs).
    pub fn truth(&self) -> Rc<RefCell<Vec<Truth>>> {
        self.truth.clone()
    }

    /// The error that ended the stream early, if any.
    pub fn take_error(&mut self) -> Option<anyhow::Error> {
        self.error.take()
    }
}

impl SampleSource for SynthSource {
    fn pull(&mut self) -> Pull {
        match self.rx.try_recv() {
            Ok(Ok((s, t))) => {
                self.stats.read += 1;
                self.stats.passed += 1;
                self.truth.borrow_mut().push(t);
                Pull::Sample(s)
            }
            Ok(Err(e)) => {
                self.error = Some(e);
                Pull::Done
            }
            Err(TryRecvError::Empty) => {
                Pull::Pending(Some(Instant::now() + Duration::from_micros(200)))
            }
            Err(TryRecvError::Disconnected) => Pull::Done,
        }
    }
}

impl CountedSource for SynthSource {
    fn stats(&self) -> SourceStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_is_deterministic() {
        let mut cfg = Config::default();
        cfg.sim.elements = 32;
        cfg.sim.dt_s = 1e-3;
        let o = SynthOptions {
            rate_hz: 50.0,
            duration_s: 1.0,
            seed: 3,
            perturb: 0.1,
            hidden: None,
        };
        let run = || {
            let (tx, rx) = std::sync::mpsc::channel();
            let (cfg, o) = (cfg.clone(), o.clone());
            std::thread::Builder::new()
                .stack_size(TWIN_STACK_BYTES)
                .spawn(move || {
                    let v: Vec<_> = SynthStream::new(&cfg, &o).unwrap().collect();
                    tx.send(v).unwrap();
                })
                .unwrap();
            rx.recv().unwrap()
        };
        let a = run();
        assert_eq!(a.len(), 51);
        // Debug text: flow_in is NaN (no flow channel), and NaN != NaN.
        assert_eq!(format!("{a:?}"), format!("{:?}", run()));
        assert!((a[10].0.source_time_s - 0.2).abs() < 1e-12);
        assert!(a[50].1.bit_speed_rad_s.is_finite());
    }
}

//! `drilltwin evaluate`: how well the twin estimates the bit from surface data, with the online
//! estimator (kernel `observer`) and open loop (docs/estimation.md).
//!
//! For each case a truth twin ([`crate::source::synth`]) is made with hidden parameters drawn from the
//! issue's ranges ([`Hidden::draw`]), with or without the impact tool, and optionally a model
//! mismatch the estimating twin does not share (element count, lumped mass, contact stiffness).
//! Its surface channels (speed, torque, hook load, WOB set-point, tool state) with sensor noise
//! are sampled at 100 Hz and, by taking every 100th sample, at 1 Hz. Two twins of the nominal
//! configuration see only those channels through the runner's [`Resampler`] (linear): the
//! estimator (`estimator.enabled = true`) and the open-loop baseline (`false`). Both are
//! compared with the true downhole channels on the 100 Hz grid after the convergence window:
//!
//! * bit-speed RMS error as % of the mean measured surface speed;
//! * stick/slip classification accuracy per sample;
//! * mean |severity error| (both severities from the same 20 s window on the 100 Hz series);
//! * bit-torque RMS error (kN·m) and WOB-at-bit RMS error (kN);
//! * the fraction of the estimates flagged out of reach (kernel `estimate::reach`).
//!
//! With `--family` the truth is instead of another model family (issue 15 item 6): the
//! `drilltwin-truth` simulator (distributed axial–torsional wave equations solved by
//! characteristics, its own bit laws), with the paper's or the PDC-like depth-of-cut bit law,
//! against estimating twins with either law — each combination — written as a rig CSV with
//! noise on every channel and read back by the CSV reader ([`Mismatch::Family`]).
//!
//! One mismatch case is built to be out of the twin's reach (issue 15 item 5): the measured
//! surface torque [`OUT_OF_REACH_TORQUE_NM`] above the truth's, as an unmodelled along-string
//! friction or a mis-scaled sensor would make it. It is left out of the overall rows (they stay
//! comparable with the cases the twin can explain) and shown on its own row.

use std::sync::Mutex;

use anyhow::Context;
use drilltwin_kernel::estimate::severity::Severity;
use drilltwin_shared::config::{BitLawKind, MassModel, SectionKind};
use drilltwin_shared::units::{kn_to_n, n_to_kn, nm_to_knm, rpm_to_rad_s};
use drilltwin_shared::wire::EstimatorFlags;
use drilltwin_shared::{Config, Estimate, SurfaceInput, SurfaceSample};
use serde::Serialize;

use crate::config_file::{Bha, bha_variant};
use crate::ingest::csv::{CsvOptions, CsvSurfaceReader};
use crate::resample::{DEFAULT_MAX_GAP_S, Resampler};
use crate::source::synth::{Hidden, SynthOptions, SynthStream, Truth};
use crate::twin_any::{AnyTwin, TWIN_STACK_BYTES};
use drilltwin_shared::Interpolation;

/// Truth sampling rate (the comparison grid), Hz.
pub const TRUTH_HZ: f64 = 100.0;

/// The out-of-reach case's offset on the measured surface torque, N·m (issue 15: "a surface
/// torque 15 kN·m above anything the twin can produce").
pub const OUT_OF_REACH_TORQUE_NM: f64 = 15e3;

/// A bit–rock law (the cases against truth of another model family).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Law {
    /// The paper's velocity-weakening law (MODEL.md §4).
    Paper,
    /// The PDC-like depth-of-cut law (Richard–Germay–Detournay; the twin's
    /// `bit_rock.law = "depth_of_cut"` with its default set, the truth's `Rgd::pdc_default`).
    DepthOfCut,
}

impl Law {
    fn label(self) -> &'static str {
        match self {
            Law::Paper => "paper law",
            Law::DepthOfCut => "depth-of-cut law",
        }
    }
}

/// A model mismatch of the truth the estimating twin does not share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Mismatch {
    /// Same model structure (only the hidden parameters differ).
    None,
    /// Truth with this many elements.
    Elements(u32),
    /// Truth with the lumped mass matrix.
    Lumped,
    /// 20 mm eccentricity on the BHA in both twins (so that contact happens), the truth's
    /// Hertz contact stiffness × 10.
    ContactStiffness,
    /// The measured surface torque [`OUT_OF_REACH_TORQUE_NM`] above the truth's (both twins
    /// see it): out of the twin's reach.
    TorqueAboveModel,
    /// Truth of another model family: the `drilltwin-truth` simulator (distributed wave
    /// equations by characteristics, soft-string friction) with bit law `truth`, the estimating
    /// twins with bit law `twin`; with `torque_above` the measured surface torque also
    /// [`OUT_OF_REACH_TORQUE_NM`] above the truth's.
    Family {
        /// The truth's bit law.
        truth: Law,
        /// The estimating twins' bit law.
        twin: Law,
        /// The out-of-reach offset on the measured torque.
        torque_above: bool,
    },
}

impl Mismatch {
    /// Built to be out of the twin's reach (left out of the overall rows).
    pub fn out_of_reach(self) -> bool {
        matches!(
            self,
            Mismatch::TorqueAboveModel
                | Mismatch::Family {
                    torque_above: true,
                    ..
                }
        )
    }
}

/// One evaluation case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Case {
    /// Case index.
    pub index: usize,
    /// Seed of the hidden parameters and the noise.
    pub seed: u64,
    /// Impact tool on.
    pub tool: bool,
    /// The truth's hidden parameters.
    pub hidden: Hidden,
    /// The truth's model mismatch.
    pub mismatch: Mismatch,
}

/// Options of an evaluation.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    /// Cases with hidden-parameter draws only (half of them with the tool).
    pub cases: usize,
    /// Also the three model-mismatch cases.
    pub mismatch: bool,
    /// Seed of case 0 (case i uses seed + i; mismatch cases seed + 100 + j).
    pub seed: u64,
    /// Simulated time per case, s.
    pub duration_s: f64,
    /// Convergence window excluded from the figures, s.
    pub converge_s: f64,
    /// Elements of the estimating twins (and of the truth unless mismatched).
    pub elements: u32,
    /// Time step of all twins, s.
    pub dt_s: f64,
    /// Input rates, Hz (each must divide 100 Hz).
    pub rates_hz: Vec<f64>,
    /// Worker threads.
    pub threads: usize,
    /// Write each case's time series (truth, estimator, open loop) as CSV into this folder.
    pub dump: Option<std::path::PathBuf>,
    /// Instead of the truth twins: the cases against truth of another model family
    /// ([`Mismatch::Family`]: each bit law in the truth against each in the twin, and one out of
    /// reach).
    pub family: bool,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            cases: 8,
            mismatch: true,
            seed: 1,
            duration_s: 120.0,
            converge_s: 30.0,
            elements: 64,
            dt_s: 1e-3,
            rates_hz: vec![100.0, 1.0],
            threads: 2,
            dump: None,
            family: false,
        }
    }
}

/// Figures of one twin against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Metrics {
    /// Bit-speed RMS error, % of the mean measured surface speed.
    pub bit_rpm_rms_pct: f64,
    /// Stick/slip classification accuracy, fraction of samples.
    pub stick_accuracy: f64,
    /// Mean |severity error|.
    pub severity_abs_err: f64,
    /// Bit-torque RMS error, kN·m.
    pub bit_torque_rms_knm: f64,
    /// WOB-at-bit RMS error, kN.
    pub wob_rms_kn: f64,
    /// Mean torque-innovation RMS reported on the estimates (quality figure), kN·m.
    pub quality_knm: f64,
    /// Fraction of the estimates flagged out of reach (`EstimatorFlags::OUT_OF_REACH`).
    pub out_of_reach: f64,
}

/// One case at one input rate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Input rate, Hz.
    pub rate_hz: f64,
    /// With the estimator.
    pub estimator: Metrics,
    /// Open loop.
    pub open_loop: Metrics,
    /// True severity (mean after convergence), for context.
    pub true_severity: f64,
}

/// The cases of `o`, in order.
pub fn cases(o: &EvalOptions) -> Vec<Case> {
    if o.family {
        return [
            (Law::Paper, Law::Paper, false),
            (Law::DepthOfCut, Law::Paper, false),
            (Law::Paper, Law::DepthOfCut, false),
            (Law::DepthOfCut, Law::DepthOfCut, false),
            (Law::DepthOfCut, Law::DepthOfCut, true),
        ]
        .into_iter()
        .enumerate()
        .map(|(j, (truth, twin, torque_above))| {
            let seed = o.seed + 200 + j as u64;
            Case {
                index: j,
                seed,
                tool: false,
                hidden: Hidden::draw(seed),
                mismatch: Mismatch::Family {
                    truth,
                    twin,
                    torque_above,
                },
            }
        })
        .collect();
    }
    let mut v: Vec<Case> = (0..o.cases)
        .map(|i| {
            let seed = o.seed + i as u64;
            Case {
                index: i,
                seed,
                tool: i % 2 == 1,
                hidden: Hidden::draw(seed),
                mismatch: Mismatch::None,
            }
        })
        .collect();
    if o.mismatch {
        let alt = if o.elements == 128 { 64 } else { 128 };
        for (j, m) in [
            Mismatch::Elements(alt),
            Mismatch::Lumped,
            Mismatch::ContactStiffness,
            Mismatch::TorqueAboveModel,
        ]
        .into_iter()
        .enumerate()
        {
            let seed = o.seed + 100 + j as u64;
            v.push(Case {
                index: v.len(),
                seed,
                tool: false,
                hidden: Hidden::draw(seed),
                mismatch: m,
            });
        }
    }
    v
}

/// The estimating twins' (nominal) configuration of a case.
fn nominal_config(base: &Config, o: &EvalOptions, c: &Case) -> anyhow::Result<Config> {
    let bha = if c.tool {
        Bha::Composite
    } else {
        Bha::Conventional
    };
    let mut cfg = bha_variant(base, bha, "evaluate").map_err(|e| anyhow::anyhow!("{e}"))?;
    cfg.sim.elements = o.elements;
    cfg.sim.dt_s = o.dt_s;
    if let Mismatch::Family {
        twin: Law::DepthOfCut,
        ..
    } = c.mismatch
    {
        cfg.bit_rock.law = BitLawKind::DepthOfCut;
        cfg.operation.wob_amplitude_kn = 0.0;
    }
    if c.mismatch == Mismatch::ContactStiffness {
        for s in cfg.string.sections.iter_mut() {
            if s.kind.is_bha() && s.kind != SectionKind::Bit && s.kind != SectionKind::Hwdp {
                s.eccentricity_mm = 20.0;
            }
        }
    }
    Ok(cfg)
}

/// The truth's configuration before the hidden parameters: the nominal one with the mismatch.
fn truth_base(nominal: &Config, c: &Case) -> Config {
    let mut t = nominal.clone();
    match c.mismatch {
        Mismatch::None => {}
        Mismatch::Elements(n) => t.sim.elements = n,
        Mismatch::Lumped => t.sim.mass = MassModel::Lumped,
        Mismatch::ContactStiffness => t.contact.hertz_stiffness_n_m1_5 *= 10.0,
        Mismatch::TorqueAboveModel | Mismatch::Family { .. } => {}
    }
    t
}

/// The truth of another model family for case `c` ([`Mismatch::Family`]): the `drilltwin-truth`
/// simulator on `base`'s conventional BHA with the case's hidden friction and damping, its true
/// WOB offset, and its bit law — the paper's with the hook fixed on the rock spring, or the
/// PDC-like depth-of-cut law with the block fed at that law's steady ROP at the true WOB and the
/// surface speed (the hole then deepens at about that rate and the WOB holds) — sampled at
/// [`TRUTH_HZ`], written as a rig CSV with sensor noise on every channel (speed 0.5 rpm, torque
/// 1 %, hook load 2 kN and with it the surface WOB; `drilltwin-truth`'s writer) and read back
/// by the host's CSV reader, as a rig file would be.
fn family_truth(
    base: &Config,
    o: &EvalOptions,
    c: &Case,
    law: Law,
) -> anyhow::Result<(Vec<SurfaceSample>, Vec<Truth>)> {
    use drilltwin_truth::{AxialTop, BitLaw, CsvWriter, Rgd, SensorNoise, Simulator, WobColumn};
    let mut cfg = c.hidden.apply(
        &bha_variant(base, Bha::Conventional, "evaluate").map_err(|e| anyhow::anyhow!("{e}"))?,
    );
    cfg.operation.wob_kn *= 1.0 + c.hidden.wob_offset_rel;
    let mut opts = drilltwin_truth::Options::from_config(&cfg);
    let mut block = None;
    if law == Law::DepthOfCut {
        cfg.operation.wob_amplitude_kn = 0.0;
        let rgd = Rgd::pdc_default(cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0);
        let d_n = (kn_to_n(cfg.operation.wob_kn) - rgd.contact_force_max()).max(0.0)
            / rgd.cutting_stiffness();
        block = Some(
            f64::from(rgd.blades) * d_n * rpm_to_rad_s(cfg.operation.surface_rpm)
                / (2.0 * std::f64::consts::PI),
        );
        opts.bit_law = BitLaw::Rgd(rgd);
        opts.axial_top = AxialTop::Block;
    }
    let mut sim = Simulator::new(&cfg, &opts).map_err(|e| anyhow::anyhow!("truth: {e}"))?;
    if let Some(v) = block {
        sim.set_block_velocity(v);
    }
    let mut w = CsvWriter::new(
        Vec::new(),
        WobColumn::Surface,
        Some(SensorNoise::synth_like(c.seed)),
    )?;
    let mut truth = Vec::new();
    let mut werr = None;
    sim.run(o.duration_s, TRUTH_HZ, |s| {
        if let Err(e) = w.write(s) {
            werr.get_or_insert(e);
        }
        truth.push(Truth {
            t_s: s.t_s,
            bit_speed_rad_s: s.bit_speed_rad_s,
            bit_torque_nm: s.bit_torque_nm,
            wob_at_bit_n: s.wob_at_bit_n,
            stuck: u8::from(s.stuck),
        });
    })
    .map_err(|e| anyhow::anyhow!("truth: {e}"))?;
    if let Some(e) = werr {
        return Err(e.into());
    }
    let text = w.finish()?;
    let samples = CsvSurfaceReader::new(text.as_slice(), CsvOptions::default())
        .map_err(|e| anyhow::anyhow!("truth CSV: {e}"))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| anyhow::anyhow!("truth CSV: {e}"))?;
    Ok((samples, truth))
}

/// Run `cfg`'s twin on `samples` and return its estimate on the truth grid (one per truth
/// sample from the first sample's time on).
pub(crate) fn run_twin(
    cfg: &Config,
    samples: &[SurfaceSample],
    n_truth: usize,
) -> anyhow::Result<Vec<Estimate>> {
    let mut twin = AnyTwin::new(cfg).map_err(|e| anyhow::anyhow!("twin: {e}"))?;
    let dt = twin.dt();
    let every = ((1.0 / (TRUTH_HZ * dt)).round() as u64).max(1);
    let mut r = Resampler::new(dt, Interpolation::Linear, DEFAULT_MAX_GAP_S);
    let mut buf: Vec<SurfaceInput> = Vec::new();
    let mut out = Vec::with_capacity(n_truth);
    out.push(twin.estimate());
    let mut step = 0u64;
    for s in samples {
        buf.clear();
        r.push(s, &mut buf);
        for u in &buf {
            step += 1;
            let e = twin.step(u);
            if step.is_multiple_of(every) && out.len() < n_truth {
                out.push(e);
            }
        }
    }
    Ok(out)
}

fn severities(speeds: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut s = Severity::new(20.0, 1.0 / TRUTH_HZ);
    speeds
        .map(|w| {
            s.push(w);
            s.value()
        })
        .collect()
}

fn metrics(
    est: &[Estimate],
    truth: &[Truth],
    true_sev: &[f64],
    from: usize,
    mean_surface: f64,
) -> Metrics {
    let n = est.len().min(truth.len());
    let sev = severities(est.iter().map(|e| e.bit_speed_rad_s));
    let (mut sw, mut st, mut sv, mut sq, mut sb, mut sq2, mut k) =
        (0.0, 0usize, 0.0, 0.0, 0.0, 0.0, 0usize);
    let mut out = 0usize;
    for i in from..n {
        let (e, t) = (&est[i], &truth[i]);
        sw += (e.bit_speed_rad_s - t.bit_speed_rad_s).powi(2);
        st += usize::from(e.stuck == t.stuck);
        sv += (sev[i] - true_sev[i]).abs();
        sq += (e.bit_torque_nm - t.bit_torque_nm).powi(2);
        sb += (e.bit_force_n - t.wob_at_bit_n).powi(2);
        sq2 += e.torque_innovation_rms_nm;
        out += usize::from(e.estimator & EstimatorFlags::OUT_OF_REACH != 0);
        k += 1;
    }
    let kf = k.max(1) as f64;
    Metrics {
        bit_rpm_rms_pct: 100.0 * (sw / kf).sqrt() / mean_surface.max(1e-9),
        stick_accuracy: st as f64 / kf,
        severity_abs_err: sv / kf,
        bit_torque_rms_knm: nm_to_knm((sq / kf).sqrt()),
        wob_rms_kn: n_to_kn((sb / kf).sqrt()),
        quality_knm: nm_to_knm(sq2 / kf),
        out_of_reach: out as f64 / kf,
    }
}

fn dump(
    dir: &std::path::Path,
    c: &Case,
    rate: f64,
    truth: &[Truth],
    est: &[Estimate],
    ol: &[Estimate],
) -> anyhow::Result<()> {
    use drilltwin_shared::units::rad_s_to_rpm;
    std::fs::create_dir_all(dir)?;
    let p = dir.join(format!("case{}_{}hz.csv", c.index, rate));
    let mut w = csv::Writer::from_path(&p).with_context(|| format!("{}", p.display()))?;
    w.write_record([
        "t_s",
        "true_bit_rpm",
        "est_bit_rpm",
        "ol_bit_rpm",
        "true_stuck",
        "est_stuck",
        "ol_stuck",
        "true_bit_torque_knm",
        "est_bit_torque_knm",
        "ol_bit_torque_knm",
        "true_wob_kn",
        "est_wob_kn",
        "ol_wob_kn",
        "torque_innovation_knm",
        "torque_innovation_rms_knm",
        "speed_correction_rpm",
        "friction_scale_ratio",
        "wob_offset_kn",
        "bit_param1",
        "bit_param2",
        "breakout_innovation_knm",
        "estimator_bits",
    ])?;
    for ((t, e), l) in truth.iter().zip(est).zip(ol) {
        w.write_record(
            [
                t.t_s,
                rad_s_to_rpm(t.bit_speed_rad_s),
                rad_s_to_rpm(e.bit_speed_rad_s),
                rad_s_to_rpm(l.bit_speed_rad_s),
                f64::from(t.stuck),
                f64::from(e.stuck),
                f64::from(l.stuck),
                nm_to_knm(t.bit_torque_nm),
                nm_to_knm(e.bit_torque_nm),
                nm_to_knm(l.bit_torque_nm),
                n_to_kn(t.wob_at_bit_n),
                n_to_kn(e.bit_force_n),
                n_to_kn(l.bit_force_n),
                nm_to_knm(e.torque_innovation_nm),
                nm_to_knm(e.torque_innovation_rms_nm),
                rad_s_to_rpm(e.speed_correction_rad_s),
                e.friction_scale,
                n_to_kn(e.wob_offset_n),
                // the identified bit parameters: paper μ_c, μ_s; depth of cut ε_T (MPa), μγ
                e.bit_coulomb_friction + e.bit_torque_energy_pa * 1e-6,
                e.bit_static_friction + e.bit_contact_friction,
                nm_to_knm(e.breakout_innovation_nm),
                f64::from(e.estimator),
            ]
            .map(|x| format!("{x:.6}")),
        )?;
    }
    w.flush()?;
    Ok(())
}

/// Evaluate one case at every rate.
pub fn run_case(base: &Config, o: &EvalOptions, c: &Case) -> anyhow::Result<Vec<CaseResult>> {
    let nominal = nominal_config(base, o, c)?;
    let tb = truth_base(&nominal, c);
    let so = SynthOptions {
        rate_hz: TRUTH_HZ,
        duration_s: o.duration_s,
        seed: c.seed,
        perturb: 0.0,
        hidden: Some(c.hidden),
    };
    let (mut samples, truth): (Vec<SurfaceSample>, Vec<Truth>) = match c.mismatch {
        Mismatch::Family { truth, .. } => family_truth(base, o, c, truth)?,
        _ => SynthStream::new(&tb, &so)?.unzip(),
    };
    if c.mismatch.out_of_reach() {
        for s in &mut samples {
            s.surface_torque_nm += OUT_OF_REACH_TORQUE_NM;
        }
    }
    let from = (o.converge_s * TRUTH_HZ).round() as usize;
    let true_sev = severities(truth.iter().map(|t| t.bit_speed_rad_s));
    let tail = from.min(samples.len())..samples.len();
    let mean_surface = samples[tail.clone()]
        .iter()
        .map(|s| s.surface_speed_rad_s)
        .sum::<f64>()
        / tail.len().max(1) as f64;
    let mut out = Vec::new();
    for &rate in &o.rates_hz {
        let k = (TRUTH_HZ / rate).round().max(1.0) as usize;
        let sub: Vec<SurfaceSample> = samples.iter().step_by(k).copied().collect();
        let mut on = nominal.clone();
        on.estimator.enabled = true;
        let mut off = nominal.clone();
        off.estimator.enabled = false;
        let est = run_twin(&on, &sub, truth.len())?;
        let ol = run_twin(&off, &sub, truth.len())?;
        if let Some(dir) = &o.dump {
            dump(dir, c, rate, &truth, &est, &ol)?;
        }
        out.push(CaseResult {
            case: *c,
            rate_hz: rate,
            estimator: metrics(&est, &truth, &true_sev, from, mean_surface),
            open_loop: metrics(&ol, &truth, &true_sev, from, mean_surface),
            true_severity: true_sev[from.min(true_sev.len() - 1)..].iter().sum::<f64>()
                / (true_sev.len().saturating_sub(from)).max(1) as f64,
        });
    }
    Ok(out)
}

/// Run every case on `o.threads` big-stack worker threads; results in case order.
pub fn evaluate(base: &Config, o: &EvalOptions) -> anyhow::Result<Vec<CaseResult>> {
    anyhow::ensure!(
        o.duration_s > o.converge_s && o.converge_s >= 0.0,
        "--duration must exceed --converge"
    );
    for &r in &o.rates_hz {
        let k = TRUTH_HZ / r;
        anyhow::ensure!(
            r > 0.0 && (k - k.round()).abs() < 1e-9,
            "--rates: {r} Hz does not divide {TRUTH_HZ} Hz"
        );
    }
    let all = cases(o);
    let queue = Mutex::new(all.clone().into_iter());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|sc| -> anyhow::Result<()> {
        let mut hs = Vec::new();
        for w in 0..o.threads.max(1) {
            let (queue, results) = (&queue, &results);
            let h = std::thread::Builder::new()
                .name(format!("evaluate-{w}"))
                .stack_size(TWIN_STACK_BYTES)
                .spawn_scoped(sc, move || -> anyhow::Result<()> {
                    loop {
                        let next = queue
                            .lock()
                            .map_err(|_| anyhow::anyhow!("poisoned"))?
                            .next();
                        let Some(c) = next else { return Ok(()) };
                        let r = run_case(base, o, &c)
                            .with_context(|| format!("case {} (seed {})", c.index, c.seed))?;
                        results
                            .lock()
                            .map_err(|_| anyhow::anyhow!("poisoned"))?
                            .extend(r);
                    }
                })
                .context("cannot spawn an evaluation thread")?;
            hs.push(h);
        }
        for h in hs {
            h.join()
                .map_err(|_| anyhow::anyhow!("evaluation thread panicked"))??;
        }
        Ok(())
    })?;
    let mut v = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("poisoned"))?;
    v.sort_by(|a, b| {
        b.rate_hz
            .total_cmp(&a.rate_hz)
            .then(a.case.index.cmp(&b.case.index))
    });
    Ok(v)
}

/// Mean of the figures over results (overall row).
pub fn overall(rs: &[&CaseResult]) -> (Metrics, Metrics) {
    let n = rs.len().max(1) as f64;
    let avg = |f: &dyn Fn(&CaseResult) -> Metrics| {
        let mut m = Metrics::default();
        for r in rs {
            let x = f(r);
            m.bit_rpm_rms_pct += x.bit_rpm_rms_pct / n;
            m.stick_accuracy += x.stick_accuracy / n;
            m.severity_abs_err += x.severity_abs_err / n;
            m.bit_torque_rms_knm += x.bit_torque_rms_knm / n;
            m.wob_rms_kn += x.wob_rms_kn / n;
            m.quality_knm += x.quality_knm / n;
            m.out_of_reach += x.out_of_reach / n;
        }
        m
    };
    (avg(&|r| r.estimator), avg(&|r| r.open_loop))
}

fn case_label(c: &Case) -> String {
    let m = match c.mismatch {
        Mismatch::None => String::new(),
        Mismatch::Elements(n) => format!(", truth {n} el."),
        Mismatch::Lumped => ", truth lumped".into(),
        Mismatch::ContactStiffness => ", contact K_h ×10".into(),
        Mismatch::TorqueAboveModel => format!(
            ", torque {:+.0} kN·m beyond the model",
            nm_to_knm(OUT_OF_REACH_TORQUE_NM)
        ),
        Mismatch::Family {
            truth,
            twin,
            torque_above,
        } => format!(
            ", truth MOC {} / twin {}{}",
            truth.label(),
            twin.label(),
            if torque_above {
                format!(
                    ", torque {:+.0} kN·m beyond the model",
                    nm_to_knm(OUT_OF_REACH_TORQUE_NM)
                )
            } else {
                String::new()
            }
        ),
    };
    format!(
        "{} s{}{} μc {:.3} μs {:.3} γ×{:.2} c×{:.2} W{:+.1}%",
        c.index,
        c.seed,
        if c.tool { " tool" } else { "" },
        c.hidden.mu_c,
        c.hidden.mu_s,
        c.hidden.gamma_scale,
        c.hidden.damping_scale,
        100.0 * c.hidden.wob_offset_rel
    ) + &m
}

/// A filter over results (a group row of the table).
type Filter = dyn Fn(&CaseResult) -> bool;

/// The evaluation table (markdown): per case and rate, estimator / open loop, and overall rows.
pub fn table(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "| rate | case | true sev. | bit rpm RMS % est / OL (ratio) | stick acc. est / OL | sev. err est / OL | bit torque RMS kN·m est / OL | WOB RMS kN est / OL | quality kN·m | out of reach |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let row = |rate: f64, label: &str, sev: String, e: &Metrics, l: &Metrics| {
        format!(
            "| {rate} Hz | {label} | {sev} | {:.1} / {:.1} ({:.1}×) | {:.3} / {:.3} | {:.2} / {:.2} | {:.2} / {:.2} | {:.1} / {:.1} | {:.2} | {:.1} % |\n",
            e.bit_rpm_rms_pct,
            l.bit_rpm_rms_pct,
            l.bit_rpm_rms_pct / e.bit_rpm_rms_pct.max(1e-9),
            e.stick_accuracy,
            l.stick_accuracy,
            e.severity_abs_err,
            l.severity_abs_err,
            e.bit_torque_rms_knm,
            l.bit_torque_rms_knm,
            e.wob_rms_kn,
            l.wob_rms_kn,
            e.quality_knm,
            100.0 * e.out_of_reach
        )
    };
    let mut rates: Vec<f64> = results.iter().map(|r| r.rate_hz).collect();
    rates.dedup();
    for &rate in &rates {
        let rs: Vec<&CaseResult> = results.iter().filter(|r| r.rate_hz == rate).collect();
        for r in &rs {
            s += &row(
                rate,
                &case_label(&r.case),
                format!("{:.2}", r.true_severity),
                &r.estimator,
                &r.open_loop,
            );
        }
        let groups: [(&str, &Filter); 4] = [
            ("**overall**", &|_| true),
            ("overall, no tool", &|r| !r.case.tool),
            ("overall, tool", &|r| r.case.tool),
            ("overall, mismatch cases", &|r| {
                r.case.mismatch != Mismatch::None
            }),
        ];
        // The out-of-reach case is not averaged in (module head).
        let in_reach = |r: &&CaseResult| !r.case.mismatch.out_of_reach();
        for (name, f) in groups {
            let g: Vec<&CaseResult> = rs
                .iter()
                .copied()
                .filter(in_reach)
                .filter(|r| f(r))
                .collect();
            if g.is_empty() {
                continue;
            }
            let (e, l) = overall(&g);
            s += &row(rate, &format!("{name} ({})", g.len()), "".into(), &e, &l);
        }
    }
    s
}

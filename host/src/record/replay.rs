//! `drilltwin replay`: re-run a recording and compare every field of every estimate
//! ([`compare`], `Estimate::FIELD_NAMES`).
//!
//! Replay feeds the recorded inputs (the samples exactly as the host sent them) through a
//! kernel — a child process over iceoryx2 (default), or in-process with the same
//! [`Resampler`] + twin the runner uses (`--inproc`) — and compares the estimates with the
//! recorded ones field by field, bit for bit. They are identical when the tool version and
//! the configuration hash match, the kernel options match, and the recorded run had no kernel
//! restart (a restarted kernel starts a fresh twin; the recording marks it with an event).
//! The kernel options (interpolation, publish interval, gap that re-anchors the grid) come from
//! the recording's header (format ≥ 2, written from what the kernel reported); `--interp` and
//! `--publish-every` override them (noted as a caveat when they differ), and for a version-1
//! recording they default to linear and the configuration's interval. Otherwise the summary
//! gives the number of differing estimates and the largest absolute difference per field.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context;
use drilltwin_shared::config::fnv1a64;
use drilltwin_shared::{Estimate, SurfaceInput, SurfaceSample};

use super::{EV_RECONNECTED, EV_RUNNER_CHANGED, Header, read, tool_version};
use crate::link::host_end::{HostOptions, run_host};
use crate::link::stepper::{Stepper, TwinStepper, decode_config};
use crate::link::supervisor::{KernelSupervisor, unique_instance};
use crate::resample::{DEFAULT_MAX_GAP_S, Resampler};
use crate::twin_any::TWIN_STACK_BYTES;
use drilltwin_shared::Interpolation;

/// Run `inputs` in-process exactly as the runner would: [`Resampler`] on the twin's dt, one
/// step per grid point, an estimate every `publish_every` steps (the config's unless given).
/// Builds the twin on its own big-stack thread.
pub fn run_inproc(
    cfg_blob: &[u8],
    inputs: &[SurfaceSample],
    interp: Interpolation,
    publish_every: Option<u32>,
) -> anyhow::Result<Vec<Estimate>> {
    let cfg = decode_config(cfg_blob)?;
    let inputs = inputs.to_vec();
    std::thread::Builder::new()
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || -> anyhow::Result<Vec<Estimate>> {
            let mut st = TwinStepper::new(&cfg)?;
            let k = u64::from(publish_every.or(st.publish_every()).unwrap_or(1).max(1));
            let mut r = Resampler::new(st.dt_s(), interp, DEFAULT_MAX_GAP_S);
            let mut buf: Vec<SurfaceInput> = Vec::new();
            let mut out = Vec::new();
            let mut step = 0u64;
            for s in &inputs {
                buf.clear();
                r.push(s, &mut buf);
                for u in &buf {
                    step += 1;
                    let e = st.step(u);
                    if step.is_multiple_of(k) {
                        out.push(e);
                    }
                }
            }
            Ok(out)
        })
        .context("cannot start the replay thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("replay thread panicked"))?
}

/// Run `inputs` through a `drilltwin kernel` child process over iceoryx2.
pub fn run_via_kernel(
    cfg_blob: &[u8],
    inputs: &[SurfaceSample],
    interp: Interpolation,
    publish_every: Option<u32>,
) -> anyhow::Result<Vec<Estimate>> {
    let instance = unique_instance("replay");
    let mut args = vec![
        "--instance".to_string(),
        instance.clone(),
        "--interp".into(),
        interp.name().into(),
    ];
    if let Some(k) = publish_every {
        args.extend(["--publish-every".into(), k.to_string()]);
    }
    let mut sup = KernelSupervisor::start(args, None)?;
    let opts = HostOptions::new(instance, cfg_blob.to_vec())
        .connect_timeout(Some(Duration::from_secs(30)));
    let stop = AtomicBool::new(false);
    let mut got = Vec::new();
    let r = run_host(
        &opts,
        inputs.iter().copied(),
        |e| got.push(e.estimate),
        &stop,
    );
    sup.shutdown();
    let rep = r?;
    anyhow::ensure!(
        rep.kernel_ack == rep.published && rep.estimates_lost == 0,
        "replay run incomplete: {rep:?}"
    );
    Ok(got)
}

/// Field-by-field comparison of two estimate series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diff {
    /// Estimates compared (the shorter length).
    pub compared: usize,
    /// Recorded / replayed lengths.
    pub lengths: (usize, usize),
    /// Estimates with at least one field not bit-identical.
    pub differing: usize,
    /// Per field of [`Estimate::FIELD_NAMES`], in its order: name, count differing, max abs
    /// difference (SI).
    pub fields: Vec<(&'static str, usize, f64)>,
}

impl Diff {
    /// Bit-identical, same length.
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.lengths.0 == self.lengths.1
    }
}

/// Compare two estimate series bit for bit, every field of [`Estimate::FIELD_NAMES`].
pub fn compare(recorded: &[Estimate], replayed: &[Estimate]) -> Diff {
    let n = recorded.len().min(replayed.len());
    let mut fields: Vec<(&'static str, usize, f64)> = Estimate::FIELD_NAMES
        .iter()
        .map(|name| (*name, 0, 0.0))
        .collect();
    let mut differing = 0;
    for (a, b) in recorded[..n].iter().zip(&replayed[..n]) {
        let mut any = false;
        for (slot, (x, y)) in fields
            .iter_mut()
            .zip(a.fields().into_iter().zip(b.fields()))
        {
            if x.to_bits() != y.to_bits() {
                any = true;
                slot.1 += 1;
                let d = (x - y).abs();
                if d.is_nan() {
                    slot.2 = f64::INFINITY;
                } else {
                    slot.2 = slot.2.max(d);
                }
            }
        }
        differing += usize::from(any);
    }
    Diff {
        compared: n,
        lengths: (recorded.len(), replayed.len()),
        differing,
        fields,
    }
}

/// What `drilltwin replay` found.
#[derive(Debug, Clone)]
pub struct ReplayReport {
    /// The comparison.
    pub diff: Diff,
    /// Reasons the result need not be identical (version, hash, restarts).
    pub caveats: Vec<String>,
    /// Inputs replayed.
    pub inputs: usize,
}

impl ReplayReport {
    /// A human summary.
    pub fn summary(&self) -> String {
        let d = &self.diff;
        let mut s = format!(
            "replay: {} inputs; estimates recorded {} replayed {}; compared {}; ",
            self.inputs, d.lengths.0, d.lengths.1, d.compared
        );
        if d.identical() {
            s.push_str("bit-identical");
        } else {
            s.push_str(&format!("{} differ", d.differing));
            for (name, count, max) in &d.fields {
                if *count > 0 {
                    s.push_str(&format!(
                        "\n  {name:<26} {count:>8} differ, max |diff| {max:.6e}"
                    ));
                }
            }
        }
        for c in &self.caveats {
            s.push_str(&format!("\n  note: {c}"));
        }
        s
    }
}

/// The runner options to replay a recording with: the overrides if given, else the header's
/// (format ≥ 2), else the defaults (linear, the configuration's interval). Differences between
/// an override and the header are appended to `caveats`.
pub fn replay_options(
    header: &Header,
    interp: Option<Interpolation>,
    publish_every: Option<u32>,
    caveats: &mut Vec<String>,
) -> (Interpolation, Option<u32>) {
    let rec_interp = header.runner.and_then(|r| r.interpolation);
    let rec_every = header.runner.map(|r| r.publish_every).filter(|&k| k >= 1);
    if let (Some(a), Some(b)) = (interp, rec_interp)
        && a != b
    {
        caveats.push(format!(
            "--interp {a:?} overrides the recorded kernel's {b:?}"
        ));
    }
    if let (Some(a), Some(b)) = (publish_every, rec_every)
        && a != b
    {
        caveats.push(format!(
            "--publish-every {a} overrides the recorded kernel's {b}"
        ));
    }
    if let Some(r) = header.runner {
        let g = f64::from_bits(r.max_gap_s_bits);
        if g.to_bits() != DEFAULT_MAX_GAP_S.to_bits() {
            caveats.push(format!(
                "the recorded kernel re-anchored the grid after gaps of {g} s, this replay after {DEFAULT_MAX_GAP_S} s"
            ));
        }
    }
    (
        interp.or(rec_interp).unwrap_or(Interpolation::Linear),
        publish_every.or(rec_every),
    )
}

/// Replay a recording (see the module docs); `interp` and `publish_every` override the
/// recorded runner options.
pub fn replay(
    path: &Path,
    inproc: bool,
    interp: Option<Interpolation>,
    publish_every: Option<u32>,
) -> anyhow::Result<ReplayReport> {
    let rec = read(path)?;
    let mut caveats = Vec::new();
    let (interp, publish_every) = replay_options(&rec.header, interp, publish_every, &mut caveats);
    if rec.events.iter().any(|e| e.1 == EV_RUNNER_CHANGED) {
        caveats.push(
            "a kernel that served the recorded run after a reconnect had other runner options"
                .into(),
        );
    }
    if rec.header.tool_version != tool_version() {
        caveats.push(format!(
            "recorded by {:?}, replayed by {:?}",
            rec.header.tool_version,
            tool_version()
        ));
    }
    if fnv1a64(&rec.header.config) != rec.header.config_hash {
        caveats.push("configuration hash does not match the header's blob".into());
    }
    let restarts = rec.events.iter().filter(|e| e.1 == EV_RECONNECTED).count();
    if restarts > 0 {
        caveats.push(format!(
            "the recorded run reconnected {restarts} time(s): each restarted kernel began a fresh twin"
        ));
    }
    for p in &rec.problems {
        caveats.push(format!("recording: {p}"));
    }
    let replayed = if inproc {
        run_inproc(&rec.header.config, &rec.inputs, interp, publish_every)?
    } else {
        run_via_kernel(&rec.header.config, &rec.inputs, interp, publish_every)?
    };
    Ok(ReplayReport {
        diff: compare(&rec.estimates, &replayed),
        caveats,
        inputs: rec.inputs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A replay that differs from the recording only in an estimator field is reported as
    /// different, with that field named: the comparison covers every field of `Estimate`.
    #[test]
    fn a_difference_in_any_field_is_reported() {
        let recorded = vec![Estimate::default(); 3];
        let mut replayed = recorded.clone();
        replayed[1].friction_scale = 1.25;
        let d = compare(&recorded, &replayed);
        assert!(!d.identical(), "{d:?}");
        assert_eq!(d.differing, 1);
        let changed: Vec<_> = d.fields.iter().filter(|f| f.1 > 0).collect();
        assert_eq!(changed, [&("friction_scale", 1, 1.25)]);
        // The integer fields too.
        let mut replayed = recorded.clone();
        replayed[2].estimator = 3;
        let d = compare(&recorded, &replayed);
        assert_eq!(d.differing, 1, "{d:?}");
        assert!(d.fields.iter().any(|f| f.0 == "estimator" && f.1 == 1));
    }
}

//! `drilltwin replay`: re-run a recording and compare every field of every estimate
//! ([`compare`], `Estimate::FIELD_NAMES`).
//!
//! Replay feeds the recorded inputs (the samples exactly as the host sent them) through a
//! kernel — a child process over iceoryx2 (default), or in-process with the same
//! [`Resampler`] + twin the runner uses (`--inproc`) — and compares the estimates with the
//! recorded ones field by field, bit for bit, pairing them by their key ([`EstimateKey`]: the
//! kernel's estimate sequence number, recorded with each estimate), so a record lost to a bad
//! CRC or an estimate the live link lost is one unmatched estimate, not a shifted series. They are identical when the tool version and
//! the configuration hash match, the kernel options match, and the recorded run had no kernel
//! restart (a restarted kernel starts a fresh twin; the recording marks it with an event).
//! The kernel options (interpolation, publish interval, gap that re-anchors the grid) come from
//! the recording's header (format ≥ 2, written from what the kernel reported); `--interp` and
//! `--publish-every` override them (noted as a caveat when they differ), and for a version-1
//! recording they default to linear and the configuration's interval. Otherwise the summary
//! gives the number of differing and unmatched estimates and the largest absolute difference
//! per field; `drilltwin replay` then exits non-zero.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context;
use drilltwin_shared::config::fnv1a64;
use drilltwin_shared::{Estimate, SurfaceInput, SurfaceSample};

use super::{EV_RECONNECTED, EV_RUNNER_CHANGED, EstimateKey, Header, read, tool_version};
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
    Ok(run_inproc_keyed(cfg_blob, inputs, interp, publish_every)?
        .into_iter()
        .map(|(_, e)| e)
        .collect())
}

/// [`run_inproc`] with each estimate's key: the sequence number a kernel would publish it
/// under (from 0, one kernel).
pub fn run_inproc_keyed(
    cfg_blob: &[u8],
    inputs: &[SurfaceSample],
    interp: Interpolation,
    publish_every: Option<u32>,
) -> anyhow::Result<Vec<(EstimateKey, Estimate)>> {
    let cfg = decode_config(cfg_blob)?;
    let inputs = inputs.to_vec();
    std::thread::Builder::new()
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || -> anyhow::Result<Vec<(EstimateKey, Estimate)>> {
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
                        let seq = out.len() as u64;
                        out.push((EstimateKey { segment: 0, seq }, e));
                    }
                }
            }
            Ok(out)
        })
        .context("cannot start the replay thread")?
        .join()
        .map_err(|_| anyhow::anyhow!("replay thread panicked"))?
}

/// Run `inputs` through a `drilltwin kernel` child process over iceoryx2; each estimate with
/// its key (the kernel's sequence number).
pub fn run_via_kernel(
    cfg_blob: &[u8],
    inputs: &[SurfaceSample],
    interp: Interpolation,
    publish_every: Option<u32>,
) -> anyhow::Result<Vec<(EstimateKey, Estimate)>> {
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
    let opts = HostOptions::new(instance.clone(), cfg_blob.to_vec())
        .connect_timeout(Some(Duration::from_secs(30)));
    let stop = AtomicBool::new(false);
    let mut got = Vec::new();
    let r = run_host(
        &opts,
        inputs.iter().copied(),
        |e| {
            got.push((
                EstimateKey {
                    segment: 0,
                    seq: e.seq,
                },
                e.estimate,
            ))
        },
        &stop,
    );
    sup.shutdown();
    // The instance was private to this replay: leave nothing in /dev/shm.
    crate::link::instance::remove_instance_files(&instance);
    let rep = r?;
    anyhow::ensure!(
        rep.kernel_ack == rep.published && rep.estimates_lost == 0,
        "replay run incomplete: {rep:?}"
    );
    Ok(got)
}

/// How many unmatched keys a [`Diff`] lists by name.
pub const UNMATCHED_LISTED: usize = 5;

/// Field-by-field comparison of two estimate series, aligned by [`EstimateKey`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diff {
    /// Estimates compared (those whose key is in both series).
    pub compared: usize,
    /// Recorded / replayed lengths.
    pub lengths: (usize, usize),
    /// Compared estimates with at least one field not bit-identical.
    pub differing: usize,
    /// Per field of [`Estimate::FIELD_NAMES`], in its order: name, count differing, max abs
    /// difference (SI).
    pub fields: Vec<(&'static str, usize, f64)>,
    /// Recorded estimates whose key the replay did not produce: count, and the first
    /// [`UNMATCHED_LISTED`] keys.
    pub only_recorded: (usize, Vec<EstimateKey>),
    /// Replayed estimates whose key is not in the recording (e.g. a record lost to a bad CRC,
    /// or an estimate the live link lost): count, and the first [`UNMATCHED_LISTED`] keys.
    pub only_replayed: (usize, Vec<EstimateKey>),
}

impl Diff {
    /// Every estimate has its counterpart and every field is bit-identical.
    pub fn identical(&self) -> bool {
        self.differing == 0 && self.only_recorded.0 == 0 && self.only_replayed.0 == 0
    }
}

/// Compare two estimate series bit for bit by index (both from one kernel, sequence numbers
/// 0, 1, …), every field of [`Estimate::FIELD_NAMES`].
pub fn compare(recorded: &[Estimate], replayed: &[Estimate]) -> Diff {
    let keyed = |v: &[Estimate]| -> Vec<(EstimateKey, Estimate)> {
        v.iter()
            .enumerate()
            .map(|(i, e)| {
                (
                    EstimateKey {
                        segment: 0,
                        seq: i as u64,
                    },
                    *e,
                )
            })
            .collect()
    };
    compare_keyed(&keyed(recorded), &keyed(replayed))
}

/// Compare two estimate series bit for bit, every field of [`Estimate::FIELD_NAMES`], pairing
/// the estimates with equal keys: a record missing from one side is counted once (in
/// [`Diff::only_recorded`] or [`Diff::only_replayed`]) and does not shift the rest.
pub fn compare_keyed(
    recorded: &[(EstimateKey, Estimate)],
    replayed: &[(EstimateKey, Estimate)],
) -> Diff {
    let mut fields: Vec<(&'static str, usize, f64)> = Estimate::FIELD_NAMES
        .iter()
        .map(|name| (*name, 0, 0.0))
        .collect();
    let by_key: std::collections::HashMap<EstimateKey, &Estimate> =
        replayed.iter().map(|(k, e)| (*k, e)).collect();
    let mut matched = std::collections::HashSet::new();
    let mut differing = 0;
    let mut compared = 0;
    let mut only_recorded = (0, Vec::new());
    let note = |u: &mut (usize, Vec<EstimateKey>), k: EstimateKey| {
        u.0 += 1;
        if u.1.len() < UNMATCHED_LISTED {
            u.1.push(k);
        }
    };
    for (k, a) in recorded {
        let Some(b) = by_key.get(k) else {
            note(&mut only_recorded, *k);
            continue;
        };
        matched.insert(*k);
        compared += 1;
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
    let mut only_replayed = (0, Vec::new());
    for (k, _) in replayed {
        if !matched.contains(k) {
            note(&mut only_replayed, *k);
        }
    }
    Diff {
        compared,
        lengths: (recorded.len(), replayed.len()),
        differing,
        fields,
        only_recorded,
        only_replayed,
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
            for (what, (n, keys)) in [
                ("only in the recording", &d.only_recorded),
                ("only in the replay", &d.only_replayed),
            ] {
                if *n > 0 {
                    let listed: Vec<String> = keys.iter().map(key_name).collect();
                    let more = if *n > keys.len() { ", …" } else { "" };
                    s.push_str(&format!("; {n} {what} (seq {}{more})", listed.join(", ")));
                }
            }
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

/// `seq 12`, or `kernel 2 seq 12` after a kernel restart.
fn key_name(k: &EstimateKey) -> String {
    if k.segment == 0 {
        k.seq.to_string()
    } else {
        format!("{} of kernel {}", k.seq, k.segment + 1)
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
    let recorded: Vec<(EstimateKey, Estimate)> = rec
        .estimate_keys
        .iter()
        .copied()
        .zip(rec.estimates.iter().copied())
        .collect();
    let replayed = if inproc {
        run_inproc_keyed(&rec.header.config, &rec.inputs, interp, publish_every)?
    } else {
        run_via_kernel(&rec.header.config, &rec.inputs, interp, publish_every)?
    };
    Ok(ReplayReport {
        diff: compare_keyed(&recorded, &replayed),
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

//! `drilltwin bench step`: the paper case and a contact case, each with both solvers, every step
//! timed into a preallocated buffer after a warm-up (nothing allocates in the timed loop; the
//! counting allocator checks it), with the platform baseline of [`super::platform`].

use crate::config_file::{self, ConfigFileError};
use crate::twin_any::{AnyTwin, TWIN_STACK_BYTES};
use drilltwin_kernel::Twin;
use drilltwin_shared::config::{Config, Solver};
use drilltwin_shared::units::{kn_to_n, rpm_to_rad_s};
use drilltwin_shared::{Health, SurfaceInput};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::*;

/// Options of [`run_step_bench`] (`drilltwin bench step`).
#[derive(Debug, Clone)]
pub struct StepBenchOptions {
    /// Number of elements: 32, 64, 128 or 256.
    pub elements: u32,
    /// Timed steps per case and solver.
    pub steps: u64,
    /// Primary solver (the top-level figures); the other one is always run as the comparison.
    /// `None`: the configuration's `sim.solver`.
    pub solver: Option<Solver>,
    /// Time step, s (overrides sim.dt_s).
    pub dt: Option<f64>,
    /// Impact tool on (tool.enabled and the tool channel of the input).
    pub tool: bool,
    /// Pin the benchmark thread to this CPU (sched_setaffinity).
    pub cpu: Option<usize>,
    /// Configuration file (TOML); `None`: the embedded paper case.
    pub config: Option<PathBuf>,
    /// Simulated time stepped before timing starts, s.
    pub warmup: f64,
    /// Eccentricity of every BHA section in the contact case, mm.
    pub eccentricity_mm: f64,
    /// Skip the contact case (only the configured case, both solvers).
    pub no_contact: bool,
}

impl Default for StepBenchOptions {
    fn default() -> Self {
        Self {
            elements: 128,
            steps: 1_000_000,
            solver: None,
            dt: None,
            tool: true,
            cpu: None,
            config: None,
            warmup: 2.0,
            eccentricity_mm: 20.0,
            no_contact: false,
        }
    }
}

/// What one timed run drives the twin with.
#[derive(Debug, Clone, Copy)]
pub(super) struct Drive {
    omega: f64,
    w0: f64,
    tool_on: bool,
}

/// Counters of one timed loop.
#[derive(Debug, Default)]
pub(super) struct LoopFacts {
    wall: Duration,
    unconverged: u64,
    contact: u64,
    allocations: u64,
}

/// Step `steps` times without timing.
pub(super) fn warm<const N: usize>(twin: &mut Twin<N>, d: Drive, steps: u64) {
    let dt = twin.dt();
    for _ in 0..steps {
        let t = (twin.steps() + 1) as f64 * dt;
        std::hint::black_box(twin.step(&SurfaceInput::new(t, d.omega, d.w0, d.tool_on)));
    }
}

/// The timed loop: `ns[k]` = wall time of step k; `sweeps[s]` counts steps that used s sweeps.
/// Nothing here allocates: both buffers are sized by the caller.
pub(super) fn timed<const N: usize>(
    twin: &mut Twin<N>,
    d: Drive,
    ns: &mut [u32],
    sweeps: &mut [u64],
) -> LoopFacts {
    let dt = twin.dt();
    let last = sweeps.len() - 1;
    let (mut unconverged, mut contact) = (0u64, 0u64);
    let k0 = twin.steps();
    let a0 = thread_allocation_count();
    let start = Instant::now();
    for (k, slot) in ns.iter_mut().enumerate() {
        let input = SurfaceInput::new((k0 + k as u64 + 1) as f64 * dt, d.omega, d.w0, d.tool_on);
        let t0 = Instant::now();
        let e = twin.step(std::hint::black_box(&input));
        let el = t0.elapsed();
        *slot = u32::try_from(el.as_nanos()).unwrap_or(u32::MAX);
        sweeps[(e.sweeps as usize).min(last)] += 1;
        unconverged += u64::from(e.health.has(Health::NOT_CONVERGED));
        contact += u64::from(e.health.has(Health::CONTACT));
    }
    let wall = start.elapsed();
    LoopFacts {
        wall,
        unconverged,
        contact,
        allocations: thread_allocation_count() - a0,
    }
}

/// One case with one solver, on a twin of any size.
pub(super) fn run_case(
    cfg: &Config,
    case: &'static str,
    eccentricity_mm: f64,
    perturb: bool,
    args: &StepBenchOptions,
    counting: bool,
    ns: &mut [u32],
) -> anyhow::Result<(CaseReport, usize, f64)> {
    let mut twin = AnyTwin::new(cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let d = Drive {
        omega: rpm_to_rad_s(cfg.operation.surface_rpm),
        w0: kn_to_n(cfg.operation.wob_kn),
        tool_on: cfg.tool.enabled,
    };
    let dt = twin.dt();
    let warm_steps = (args.warmup / dt).round().max(0.0) as u64;
    let mut sweeps = vec![0u64; cfg.sim.max_sweeps as usize + 1];
    macro_rules! go {
        ($t:expr) => {{
            let t = &mut **$t;
            if perturb {
                push_into_wall(t);
            }
            warm(t, d, warm_steps);
            timed(t, d, ns, &mut sweeps)
        }};
    }
    let facts = match &mut twin {
        AnyTwin::E32(t) => go!(t),
        AnyTwin::E64(t) => go!(t),
        AnyTwin::E128(t) => go!(t),
        AnyTwin::E256(t) => go!(t),
    };
    let dt_ns = dt * 1e9;
    let deadline_misses = ns.iter().filter(|&&x| f64::from(x) > dt_ns).count() as u64;
    let over_5pct_dt = ns.iter().filter(|&&x| f64::from(x) > 0.05 * dt_ns).count() as u64;
    let histogram_log2 = log2_histogram(ns);
    let step_ns = StepNs::from_samples(ns);
    let total: u64 = sweeps.iter().sum();
    let mut acc = 0;
    let median = sweeps
        .iter()
        .position(|&c| {
            acc += c;
            acc * 2 >= total
        })
        .unwrap_or(0) as u32;
    let max = sweeps.iter().rposition(|&c| c > 0).unwrap_or(0) as u32;
    let steps = ns.len() as u64;
    Ok((
        CaseReport {
            case,
            solver: solver_name(cfg.sim.solver),
            eccentricity_mm,
            steps,
            real_time_factor: steps as f64 * dt / facts.wall.as_secs_f64().max(1e-12),
            real_time_factor_median: dt_ns / (step_ns.median.max(1) as f64),
            step_ns,
            deadline_misses,
            over_5pct_dt,
            sweeps: SweepStats {
                median,
                max,
                histogram: sweeps,
            },
            unconverged_steps: facts.unconverged,
            contact_steps: facts.contact,
            allocations: counting.then_some(facts.allocations),
            histogram_log2,
        },
        twin.size_bytes(),
        twin.courant(),
    ))
}

/// Push the node at the top of the BHA (or the middle node) 1 mm past its wall clearance, moving
/// outward, so the contact case starts with an impact and the lateral chain is live.
pub(super) fn push_into_wall<const N: usize>(twin: &mut Twin<N>) {
    let m = twin.model();
    let i = m.bha_top.unwrap_or(N / 2).min(N - 2);
    let r = m.wall[i].map_or(0.01, |w| w.clearance + 1e-3);
    twin.perturb_lateral(i, [r, 0.0], [0.5, 0.0]);
}

/// Log-2 buckets over the non-empty range of `ns`.
pub(super) fn log2_histogram(ns: &[u32]) -> Vec<Bucket> {
    let mut counts = [0u64; 33];
    for &x in ns {
        counts[(32 - x.max(1).leading_zeros() - 1) as usize] += 1;
    }
    let lo = counts.iter().position(|&c| c > 0).unwrap_or(0);
    let hi = counts.iter().rposition(|&c| c > 0).unwrap_or(0);
    (lo..=hi)
        .map(|b| Bucket {
            lo_ns: 1u64 << b,
            count: counts[b],
        })
        .collect()
}

/// Build the benchmark's configuration from the arguments.
pub(super) fn bench_config(args: &StepBenchOptions) -> anyhow::Result<(Config, String)> {
    let (mut cfg, origin) = config_file::load(args.config.as_deref())?;
    cfg.sim.elements = args.elements;
    if let Some(dt) = args.dt {
        cfg.sim.dt_s = dt;
    }
    if let Some(s) = args.solver {
        cfg.sim.solver = s;
    }
    cfg.tool.enabled = args.tool;
    cfg.validate().map_err(|error| ConfigFileError::Invalid {
        origin: format!("{origin} + command line"),
        error,
    })?;
    crate::twin_any::check_compiled(cfg.sim.elements)
        .map_err(|e| anyhow::anyhow!("--elements: {e}"))?;
    if !(args.eccentricity_mm.is_finite() && args.eccentricity_mm >= 0.0) {
        anyhow::bail!("--eccentricity-mm must be finite and >= 0");
    }
    Ok((cfg, origin))
}

/// Run the step benchmark (see the module docs). Runs on its own thread with a large stack
/// (twins are built on the stack before they are boxed), pinned to `args.cpu` if given.
pub fn run_step_bench(args: &StepBenchOptions) -> anyhow::Result<StepBenchReport> {
    let (cfg, _origin) = bench_config(args)?;
    if args.steps == 0 {
        anyhow::bail!("--steps must be at least 1");
    }
    let steps = usize::try_from(args.steps)?;
    let args = args.clone();
    std::thread::Builder::new()
        .name("bench-step".into())
        .stack_size(TWIN_STACK_BYTES)
        .spawn(move || -> anyhow::Result<StepBenchReport> {
            if let Some(c) = args.cpu {
                crate::sys::pin_to_cpu(c).map_err(|e| anyhow::anyhow!("--cpu {c}: {e}"))?;
            }
            let load_before = crate::sys::load_average();
            let counting = counting_allocator_installed();
            let mut ns = vec![0u32; steps];
            let primary = cfg.sim.solver;
            let other = match primary {
                Solver::Direct => Solver::NodeIteration,
                Solver::NodeIteration => Solver::Direct,
            };
            let mut contact_cfg = cfg.clone();
            for s in contact_cfg.string.sections.iter_mut() {
                if s.kind.is_bha() {
                    s.eccentricity_mm = args.eccentricity_mm;
                }
            }
            let mut plan: Vec<(&'static str, &Config, f64, bool)> =
                vec![("paper", &cfg, 0.0, false)];
            if !args.no_contact {
                plan.push(("contact", &contact_cfg, args.eccentricity_mm, true));
            }
            let (mut cases, mut state_bytes, mut courant) = (Vec::new(), 0, 0.0);
            for &(name, c, ecc, perturb) in &plan {
                for solver in [primary, other] {
                    let mut c = c.clone();
                    c.sim.solver = solver;
                    let (r, sb, co) = run_case(&c, name, ecc, perturb, &args, counting, &mut ns)?;
                    (state_bytes, courant) = (sb, co);
                    cases.push(r);
                }
            }
            let ratios = plan
                .iter()
                .filter_map(|&(name, ..)| {
                    let get = |s: &str| cases.iter().find(|c| c.case == name && c.solver == s);
                    let (ni, di) = (get("node_iteration")?, get("direct")?);
                    let q = |a: u64, b: u64| a as f64 / (b.max(1) as f64);
                    Some(Ratio {
                        case: name,
                        median: q(ni.step_ns.median, di.step_ns.median),
                        p99: q(ni.step_ns.p99, di.step_ns.p99),
                        max: q(ni.step_ns.max, di.step_ns.max),
                    })
                })
                .collect();
            let p = cases[0].clone();
            let platform = run_platform(p.step_ns.median, cfg.sim.dt_s, args.cpu, &mut ns);
            Ok(StepBenchReport {
                elements: cfg.sim.elements as usize,
                dt_s: cfg.sim.dt_s,
                steps: args.steps,
                solver: solver_name(primary),
                tool: cfg.tool.enabled,
                courant,
                real_time_factor: p.real_time_factor,
                real_time_factor_median: p.real_time_factor_median,
                step_ns: p.step_ns,
                deadline_misses: p.deadline_misses,
                sweeps: p.sweeps,
                allocations: p.allocations,
                state_bytes,
                warmup_s: args.warmup,
                cpu: args.cpu,
                load_before,
                load_after: crate::sys::load_average(),
                cases,
                ratios,
                platform,
            })
        })?
        .join()
        .map_err(|_| anyhow::anyhow!("benchmark thread panicked"))?
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON report carries every key the issue names, for every case, plus the platform
    /// baseline, and its counts add up.
    #[test]
    fn step_report_has_the_issue_keys_and_adds_up() {
        let args = StepBenchOptions {
            elements: 32,
            steps: 2_000,
            warmup: 0.1,
            ..StepBenchOptions::default()
        };
        let r = run_step_bench(&args).expect("bench runs");
        let j = serde_json::to_value(&r).expect("serialises");
        for k in [
            "elements",
            "dt_s",
            "steps",
            "real_time_factor",
            "deadline_misses",
            "allocations",
            "platform",
        ] {
            assert!(j.get(k).is_some(), "key {k} missing");
        }
        for k in ["min", "median", "p99", "p999", "p9999", "max"] {
            assert!(j["step_ns"][k].is_u64(), "step_ns.{k} missing");
            assert!(j["platform"]["step_ns"][k].is_u64(), "platform.step_ns.{k}");
        }
        for k in ["median", "max"] {
            assert!(j["sweeps"][k].is_u64(), "sweeps.{k} missing");
        }
        assert_eq!(r.cases.len(), 4, "paper and contact, both solvers");
        for c in &r.cases {
            let s = &c.step_ns;
            assert!(s.min <= s.median && s.median <= s.p99 && s.p99 <= s.max);
            assert_eq!(c.sweeps.histogram.iter().sum::<u64>(), 2_000);
            assert_eq!(c.histogram_log2.iter().map(|b| b.count).sum::<u64>(), 2_000);
            assert!(c.deadline_misses <= c.over_5pct_dt);
        }
        // The contact case has wall contact; the vertical paper case never does.
        for c in &r.cases {
            assert_eq!(
                c.contact_steps > 0,
                c.case == "contact",
                "{} {}",
                c.case,
                c.solver
            );
        }
        let p = &r.platform;
        assert!(p.work_ops >= 1 && p.deadline_misses <= p.over_5pct_dt);
        assert_eq!(p.histogram_log2.iter().map(|b| b.count).sum::<u64>(), 2_000);
    }

    #[test]
    fn log2_buckets_cover_the_range() {
        let h = log2_histogram(&[1, 3, 1000, 1023, 1024, 0]);
        assert_eq!(h.first().map(|b| b.lo_ns), Some(1));
        assert_eq!(h.last().map(|b| (b.lo_ns, b.count)), Some((1024, 1)));
        assert_eq!(h.iter().map(|b| b.count).sum::<u64>(), 6);
        assert_eq!(h.iter().find(|b| b.lo_ns == 512).map(|b| b.count), Some(2));
    }
}

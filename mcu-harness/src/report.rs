//! The benchmark table of `scripts/target.sh`: reads the emulated runs' files from a folder and
//! prints, per float mode and N, the instructions per step (paper case: median, p99, max; the
//! fuzz corpus: max and its ratio to the paper median), the estimated time per step at a stated
//! clock, RAM (state, stack of one step, stack of `Twin::new`), flash, the instruction mix, and
//! whether the target's estimates are bit-identical to the host build's.
//!
//! Files per run, named `<mode>-<n>.<kind>` (written by scripts/target.sh):
//! `guest` (semihosting output), `windows` (the plugin's instructions per window), `mix` (the
//! plugin's per-mnemonic snapshots: first the paper windows, then the streams'), `size`
//! (`arm-none-eabi-size -A`), `syms` (`arm-none-eabi-nm -C -S --size-sort`), `static`
//! (counts from the disassembly); and `host-<mode>-<n>.guest`, the host build's output with the
//! same stream settings.
//!
//! The cycle model (instructions → µs) is [`Mode::cycles`]; its assumptions are printed with
//! the table and written down in benches/README.md.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::ExitCode;

/// A float mode: how the binary was built, what part it stands for, and the cycle model.
///
/// Estimated cycles of a step: the instructions, plus `extra_dp_mul` per hardware f64 multiply
/// or multiply-accumulate, `extra_div` per hardware f64 divide or square root, `extra_mem` per
/// load or store and `extra_branch` per branch or call; `band` scales that central figure to the
/// low and high end. The constants are assumptions about the part, not measurements: see
/// [`MODES`] and benches/README.md.
#[derive(Clone, Copy)]
pub struct Mode {
    /// File-name key.
    pub key: &'static str,
    /// Table label.
    pub label: &'static str,
    /// Clock of the part the estimate is for, MHz.
    pub mhz: f64,
    /// Extra cycles per hardware f64 multiply / multiply-accumulate.
    pub extra_dp_mul: f64,
    /// Extra cycles per hardware f64 divide / square root (beyond its issue cycle).
    pub extra_div: f64,
    /// Extra cycles per load or store.
    pub extra_mem: f64,
    /// Extra cycles per branch or call.
    pub extra_branch: f64,
    /// Factors on the central estimate for the low and high end of the range.
    pub band: [f64; 2],
    /// The assumptions, in words.
    pub why: &'static str,
}

/// The two modes scripts/target.sh builds.
pub const MODES: [Mode; 2] = [
    Mode {
        key: "m7",
        label: "f64 on the double-precision FPU (FPv5-D16), Cortex-M7",
        mhz: 480.0,
        extra_dp_mul: 1.0,
        extra_div: 28.0,
        extra_mem: 0.0,
        extra_branch: 0.0,
        band: [0.75, 1.5],
        why: "1 cycle per instruction, +1 per f64 multiply/MAC (2-cycle issue), +28 per f64 \
              divide/sqrt; low end ×0.75 (dual issue), high end ×1.5 (D-cache misses: the state \
              is larger than the 16 KB D-cache and than the 128 KB DTCM from N = 64 on)",
    },
    Mode {
        key: "m4",
        label: "f64 in software (the FPU is single precision), Cortex-M4F",
        mhz: 168.0,
        extra_dp_mul: 0.0,
        extra_div: 0.0,
        extra_mem: 1.0,
        extra_branch: 1.0,
        band: [0.8, 1.3],
        why: "1 cycle per instruction, +1 per load/store (2 cycles unless pipelined), +1 per \
              branch (taken branches refill the 3-stage pipeline, about half are taken); low end \
              ×0.8 (pipelined loads), high end ×1.3 (flash wait states the ART cache does not \
              hide at 168 MHz)",
    },
];

impl Mode {
    /// Central estimate of the cycles of a step with mix `m` (per step).
    fn cycles(&self, insns: f64, m: &Mix) -> f64 {
        insns
            + self.extra_dp_mul * m.dp_mul
            + self.extra_div * m.div
            + self.extra_mem * (m.fmem + m.imem)
            + self.extra_branch * m.branch
    }
}

/// Instruction classes per step.
struct Mix {
    total: f64,
    farith: f64,
    dp_mul: f64,
    div: f64,
    fmem: f64,
    imem: f64,
    branch: f64,
}

impl Mix {
    fn of(mix: &BTreeMap<String, u64>, steps: usize) -> Self {
        let per = |pred: &dyn Fn(&str) -> bool| {
            mix.iter()
                .filter(|(m, _)| pred(m))
                .map(|(_, c)| *c)
                .sum::<u64>() as f64
                / steps.max(1) as f64
        };
        let any = |x: &str, ps: &[&str]| ps.iter().any(|p| x.starts_with(p));
        Self {
            total: per(&|_| true),
            farith: per(&|x| {
                x.ends_with(".f64")
                    && any(
                        x,
                        &[
                            "vadd", "vsub", "vmul", "vmla", "vmls", "vnm", "vfma", "vfms",
                        ],
                    )
            }),
            dp_mul: per(&|x| {
                x.ends_with(".f64") && any(x, &["vmul", "vmla", "vmls", "vnm", "vfma", "vfms"])
            }),
            div: per(&|x| x == "vdiv.f64" || x == "vsqrt.f64"),
            fmem: per(&|x| any(x, &["vldr", "vstr", "vldm", "vstm", "vpush", "vpop"])),
            imem: per(&|x| any(x, &["ldr", "str", "ldm", "stm", "push", "pop"])),
            branch: per(&|x| {
                (x.starts_with('b') && !any(x, &["bic", "bfi", "bfc"]))
                    || any(x, &["cbz", "cbnz", "tbb", "tbh"])
            }),
        }
    }
}

/// The sizes scripts/target.sh builds.
pub const SIZES: [usize; 4] = [32, 64, 128, 256];

/// One emulated run.
struct Run {
    state_bytes: u64,
    construct_stack: u64,
    step_stack: u64,
    stream_stack: u64,
    calibration: u64,
    paper: Vec<u64>,
    /// Per stream: variant and its steps' counts.
    streams: Vec<(u8, Vec<u64>)>,
    paper_mix: BTreeMap<String, u64>,
    flash: u64,
    text: u64,
    rodata: u64,
    bss: u64,
    kernel_code: u64,
    soft_float_code: u64,
    static_counts: String,
    results: Vec<String>,
}

fn read(dir: &Path, name: &str) -> Result<String, String> {
    fs::read_to_string(dir.join(name)).map_err(|e| format!("{}: {e}", dir.join(name).display()))
}

fn field(line: &str, key: &str) -> Option<u64> {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

fn load(dir: &Path, mode: &str, n: usize) -> Result<Run, String> {
    let base = format!("{mode}-{n}");
    let guest = read(dir, &format!("{base}.guest"))?;
    let windows: Vec<u64> = read(dir, &format!("{base}.windows"))?
        .lines()
        .map(|l| {
            l.trim()
                .parse::<u64>()
                .map_err(|e| format!("{base}.windows: {l:?}: {e}"))
        })
        .collect::<Result<_, _>>()?;
    let mut run = Run {
        state_bytes: 0,
        construct_stack: 0,
        step_stack: 0,
        stream_stack: 0,
        calibration: 0,
        paper: Vec::new(),
        streams: Vec::new(),
        paper_mix: BTreeMap::new(),
        flash: 0,
        text: 0,
        rodata: 0,
        bss: 0,
        kernel_code: 0,
        soft_float_code: 0,
        static_counts: read(dir, &format!("{base}.static")).unwrap_or_default(),
        results: Vec::new(),
    };
    if !guest.lines().any(|l| l == "target done ok=true") {
        return Err(format!("{base}.guest: the run did not finish with ok=true"));
    }
    let mut next = 0usize;
    let mut take = |count: usize| -> Result<Vec<u64>, String> {
        let w = windows
            .get(next..next + count)
            .ok_or_else(|| format!("{base}: fewer plugin windows than the guest announced"))?;
        next += count;
        Ok(w.to_vec())
    };
    for l in guest.lines() {
        let words: Vec<&str> = l.split_whitespace().collect();
        match words.as_slice() {
            ["target", first, ..] if first.starts_with("n=") => {
                run.state_bytes = field(l, "state_bytes").unwrap_or(0);
            }
            ["target", "stack", what, bytes, ..] => {
                let b = field(bytes, "bytes").unwrap_or(0);
                match *what {
                    "construct" => run.construct_stack = b,
                    "step" => run.step_stack = b,
                    "streams" => run.stream_stack = b,
                    _ => {}
                }
                if l.ends_with("saturated") {
                    return Err(format!("{base}: stack measurement saturated: {l}"));
                }
            }
            ["target", "windows", "calibration", c] => {
                let c = c.parse().map_err(|_| format!("{base}: {l}"))?;
                run.calibration = *take(c)?.first().unwrap_or(&0);
            }
            ["target", "windows", "paper", c] => {
                run.paper = take(c.parse().map_err(|_| format!("{base}: {l}"))?)?;
            }
            ["target", "windows", s, v, c] if s.starts_with("stream") => {
                let v = field(v, "variant").unwrap_or(0) as u8;
                run.streams
                    .push((v, take(c.parse().map_err(|_| format!("{base}: {l}"))?)?));
            }
            ["result", ..] => run.results.push(l.to_string()),
            _ => {}
        }
    }
    if next != windows.len() {
        return Err(format!(
            "{base}: the plugin counted {} windows, the guest announced {next}",
            windows.len()
        ));
    }
    let cal = run.calibration;
    for w in run
        .paper
        .iter_mut()
        .chain(run.streams.iter_mut().flat_map(|s| s.1.iter_mut()))
    {
        *w = w.saturating_sub(cal);
    }
    for l in read(dir, &format!("{base}.mix"))?.lines() {
        if l == "end" {
            break;
        }
        if let Some((m, c)) = l.rsplit_once(' ') {
            run.paper_mix.insert(m.to_string(), c.parse().unwrap_or(0));
        }
    }
    for l in read(dir, &format!("{base}.size"))?.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if let [name, size, _addr] = w.as_slice() {
            let s: u64 = size.parse().unwrap_or(0);
            match *name {
                ".vector_table" | ".text" | ".rodata" | ".data" => {
                    run.flash += s;
                    if *name == ".text" {
                        run.text = s;
                    } else if *name == ".rodata" {
                        run.rodata = s;
                    }
                }
                ".bss" => run.bss = s,
                _ => {}
            }
        }
    }
    for l in read(dir, &format!("{base}.syms"))?.lines() {
        let mut w = l.splitn(4, ' ');
        let (Some(_addr), Some(size), Some(kind), Some(name)) =
            (w.next(), w.next(), w.next(), w.next())
        else {
            continue;
        };
        if !matches!(kind, "t" | "T" | "W" | "w") {
            continue;
        }
        let size = u64::from_str_radix(size, 16).unwrap_or(0);
        if name.contains("drilltwin_kernel") || name.contains("nalgebra") || name.contains("libm") {
            run.kernel_code += size;
        } else if name.starts_with("__aeabi_d")
            || name.contains("compiler_builtins::float")
            || name.starts_with("__adddf3")
            || name.starts_with("__muldf3")
            || name.starts_with("__divdf3")
        {
            run.soft_float_code += size;
        }
    }
    run.results.sort();
    Ok(run)
}

/// Median (the ⌈n/2⌉-th smallest), p99 and max of `v`.
fn stats(v: &[u64]) -> (u64, u64, u64) {
    let mut s = v.to_vec();
    s.sort_unstable();
    if s.is_empty() {
        return (0, 0, 0);
    }
    let at = |q: f64| s[((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    (at(0.5), at(0.99), s[s.len() - 1])
}

fn kb(b: u64) -> String {
    format!("{:.1} KB", b as f64 / 1000.0)
}

fn thousands(x: u64) -> String {
    let s = x.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// Print the table for the runs in `dir`.
pub fn main(dir: &Path) -> ExitCode {
    match table(dir) {
        Ok((text, ok)) => {
            print!("{text}");
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("drilltwin-mcu report: {e}");
            ExitCode::FAILURE
        }
    }
}

fn per_step(mix: &BTreeMap<String, u64>, steps: usize, pred: impl Fn(&str) -> bool) -> f64 {
    mix.iter()
        .filter(|(m, _)| pred(m))
        .map(|(_, c)| *c)
        .sum::<u64>() as f64
        / steps.max(1) as f64
}

fn table(dir: &Path) -> Result<(String, bool), String> {
    let mut o = String::new();
    let mut all_match = true;
    let mut runs: BTreeMap<(&str, usize), Run> = BTreeMap::new();
    for m in MODES {
        for n in SIZES {
            if dir.join(format!("{}-{n}.guest", m.key)).exists() {
                runs.insert((m.key, n), load(dir, m.key, n)?);
            }
        }
    }
    if runs.is_empty() {
        return Err(format!("no runs in {}", dir.display()));
    }
    let _ = writeln!(
        o,
        "### Instructions per step on the target (paper case, direct solver, dt = 1 ms, tool on; \
         {} warm-up steps, then {} counted)\n",
        crate::scenario::WARMUP_STEPS,
        crate::scenario::PAPER_STEPS
    );
    let _ = writeln!(
        o,
        "| float mode | N | instructions / step: median | p99 | max | est. µs / step (range) | \
         share of a 1 ms step | RAM: state | + stack of one step | stack of `Twin::new` | \
         flash (total) | of which kernel + nalgebra + libm | soft-float routines | host bit-identical |"
    );
    let _ = writeln!(
        o,
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"
    );
    for m in MODES {
        for n in SIZES {
            let Some(r) = runs.get(&(m.key, n)) else {
                continue;
            };
            let (med, p99, max) = stats(&r.paper);
            let mix = Mix::of(&r.paper_mix, r.paper.len());
            let us = m.cycles(med as f64, &mix) / m.mhz;
            let host = read(dir, &format!("host-{}-{n}.guest", m.key)).unwrap_or_default();
            let mut host_results: Vec<String> = host
                .lines()
                .filter(|l| l.starts_with("result"))
                .map(str::to_string)
                .collect();
            host_results.sort();
            let same = !host_results.is_empty() && host_results == r.results;
            all_match &= same;
            let _ = writeln!(
                o,
                "| {} | {n} | **{}** | {} | {} | **{:.1}** ({:.1}–{:.1}) | {:.1} % | {} | {} | {} | {} | {} | {} | {} |",
                m.key,
                thousands(med),
                thousands(p99),
                thousands(max),
                us,
                us * m.band[0],
                us * m.band[1],
                us / 10.0,
                kb(r.state_bytes),
                kb(r.step_stack),
                kb(r.construct_stack),
                kb(r.flash),
                kb(r.kernel_code),
                kb(r.soft_float_code),
                if same {
                    format!("yes ({} result lines)", r.results.len())
                } else if host_results.is_empty() {
                    "no host run".to_string()
                } else {
                    "**DIFFERS**".to_string()
                },
            );
        }
    }
    let _ = writeln!(o);
    for m in MODES {
        let _ = writeln!(
            o,
            "* **{}**: {}; est. µs at {} MHz: {}.",
            m.key, m.label, m.mhz, m.why
        );
    }
    let _ = writeln!(
        o,
        "* Instructions: QEMU TCG plugin (`mcu-harness/qemu/insn_windows.c`), exact guest \
         instruction counts between marker calls, minus the empty window's count (the marker \
         overhead); not cycles.\n* RAM: state = the twin in `.bss` (`Twin::<N>::size_bytes()` \
         on the target), stack = high-water mark of a painted stack.\n"
    );

    let _ = writeln!(
        o,
        "### Worst step over adversarial input (the `kernel_input` fuzz corpus, decoded by the fuzz target's decoder)\n"
    );
    let _ = writeln!(
        o,
        "| float mode | N | streams | steps | paper median | corpus median | corpus max | max / paper median | worst per variant (0 paper, 1 steady tool off, 2 node iteration ≤ 20 sweeps, 3 eccentric collar) |"
    );
    let _ = writeln!(o, "|---|---:|---:|---:|---:|---:|---:|---:|---|");
    for m in MODES {
        for n in SIZES {
            let Some(r) = runs.get(&(m.key, n)) else {
                continue;
            };
            if r.streams.is_empty() {
                continue;
            }
            let (pmed, _, _) = stats(&r.paper);
            let all: Vec<u64> = r.streams.iter().flat_map(|s| s.1.iter().copied()).collect();
            let (cmed, _, cmax) = stats(&all);
            let mut per_variant = String::new();
            for v in 0..4u8 {
                let vs: Vec<u64> = r
                    .streams
                    .iter()
                    .filter(|s| s.0 == v)
                    .flat_map(|s| s.1.iter().copied())
                    .collect();
                if !vs.is_empty() {
                    let (vm, _, vx) = stats(&vs);
                    let _ = write!(
                        per_variant,
                        "{}v{v}: median {} max {} ({} steps)",
                        if per_variant.is_empty() { "" } else { "; " },
                        thousands(vm),
                        thousands(vx),
                        vs.len()
                    );
                }
            }
            let _ = writeln!(
                o,
                "| {} | {n} | {} | {} | {} | {} | **{}** | **{:.2}** | {} |",
                m.key,
                r.streams.len(),
                thousands(all.len() as u64),
                thousands(pmed),
                thousands(cmed),
                thousands(cmax),
                cmax as f64 / pmed.max(1) as f64,
                per_variant,
            );
        }
    }
    let _ = writeln!(o);

    let _ = writeln!(o, "### Instruction mix per step (paper case)\n");
    let _ = writeln!(
        o,
        "| float mode | N | f64 arithmetic (vadd/vsub/vmul/vmla/vmls/vnm*) | f64 div + sqrt | FP load/store (vldr/vstr/vldm/vstm/vpush/vpop) | integer load/store | branches + calls | other |"
    );
    let _ = writeln!(o, "|---|---:|---:|---:|---:|---:|---:|---:|");
    for m in MODES {
        for n in SIZES {
            let Some(r) = runs.get(&(m.key, n)) else {
                continue;
            };
            let x = Mix::of(&r.paper_mix, r.paper.len());
            let (total, fdiv, farith, fmem, imem, br) =
                (x.total, x.div, x.farith, x.fmem, x.imem, x.branch);
            let other = total - fdiv - farith - fmem - imem - br;
            let _ = writeln!(
                o,
                "| {} | {n} | {:.0} | {:.1} | {:.0} | {:.0} | {:.0} | {:.0} |",
                m.key, farith, fdiv, fmem, imem, br, other
            );
        }
    }
    let _ = writeln!(o);
    if let (Some(h), Some(s)) = (runs.get(&("m7", 128)), runs.get(&("m4", 128))) {
        let x = Mix::of(&h.paper_mix, h.paper.len());
        let mla = per_step(&h.paper_mix, h.paper.len(), |x| {
            x == "vmla.f64" || x == "vmls.f64" || x.starts_with("vnml")
        });
        // A multiply-accumulate is a multiply and an add in software.
        let ops = x.farith + x.div + mla;
        let (hm, _, _) = stats(&h.paper);
        let (sm, _, _) = stats(&s.paper);
        let _ = writeln!(
            o,
            "Software f64 at N = 128: {} − {} = {} more instructions per step for {:.0} f64 \
             operations (a hardware multiply-accumulate counted as two) ≈ {:.0} instructions \
             per software f64 operation, call and argument moves included.\n",
            thousands(sm),
            thousands(hm),
            thousands(sm.saturating_sub(hm)),
            ops,
            sm.saturating_sub(hm) as f64 / ops.max(1.0),
        );
    }
    let _ = writeln!(o, "### Static counts in the disassembly (whole binary)\n");
    for m in MODES {
        for n in SIZES {
            if let Some(r) = runs.get(&(m.key, n)) {
                let _ = writeln!(o, "* {} N = {n}: {}", m.key, r.static_counts.trim());
            }
        }
    }
    let _ = writeln!(
        o,
        "\nSections (bytes): {}",
        runs.iter()
            .map(|((k, n), r)| format!(
                "{k}-{n} .text {} .rodata {} .bss {}",
                r.text, r.rodata, r.bss
            ))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let _ = writeln!(
        o,
        "\nHost cross-check: {}",
        if all_match {
            "every `result` line (digest of every estimate's bits, per scenario and stream) is identical to the host build's"
        } else {
            "**at least one run differs from the host build** (see the table)"
        }
    );
    Ok((o, all_match))
}

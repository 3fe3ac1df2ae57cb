//! Shared set-up of the step benchmarks: a twin of the paper case at a chosen size, solver and
//! tool state (and bit law), stepped through a warm-up so the timed steps start from a developed state
//! (rotating, stick–slip and tool pulses under way) rather than from the initial static state.

use drilltwin::host::twin_any::{AnyTwin, TWIN_STACK_BYTES};
use drilltwin::shared::config::{Config, Solver, TopDriveMode};
use drilltwin::shared::units::{kn_to_n, rpm_to_rad_s};
use drilltwin::shared::wire::Channels;
use drilltwin::shared::{Estimate, SurfaceInput};

/// A warmed-up twin and the constant surface input it is driven with.
pub struct Bench {
    twin: AnyTwin,
    omega: f64,
    w0: f64,
    tool_on: bool,
    /// Send the speed set-point channel (the top drive as a machine follows it).
    setpoint: bool,
    dt: f64,
    t: f64,
}

impl Bench {
    /// The paper case (embedded default, composite BHA) with `elements` elements, `solver`, the
    /// tool on or off, stepped for `warmup_s` simulated seconds, each solver at its operating
    /// point: the direct solver at the default dt (1 ms), the node iteration at 0.1 ms (where it
    /// converges, README: defaults). Built on a thread with a large stack (twins are
    /// constructed on the stack before they are boxed).
    pub fn warmed(elements: u32, solver: Solver, tool: bool, warmup_s: f64) -> Self {
        Self::warmed_with(elements, solver, tool, warmup_s, |_| {})
    }

    /// [`Bench::warmed`] with the PDC-like depth-of-cut bit (examples/pdc.toml: the law's
    /// default set, no WOB harmonic) instead of the paper's law.
    #[allow(dead_code)] // used by `step_instructions` only
    pub fn warmed_depth_of_cut(elements: u32, solver: Solver, tool: bool, warmup_s: f64) -> Self {
        Self::warmed_with(elements, solver, tool, warmup_s, |cfg| {
            cfg.bit_rock.law = drilltwin::shared::config::BitLawKind::DepthOfCut;
            cfg.operation.wob_amplitude_kn = 0.0;
        })
    }

    /// [`Bench::warmed`] with the top drive as a machine, driven by the speed set-point channel
    /// at the same speed (issue 15 item 2).
    #[allow(dead_code)] // used by `step_instructions` only
    pub fn warmed_machine(elements: u32, solver: Solver, tool: bool, warmup_s: f64) -> Self {
        Self::warmed_with(elements, solver, tool, warmup_s, |cfg| {
            cfg.top_drive.mode = TopDriveMode::Machine;
        })
    }

    fn warmed_with(
        elements: u32,
        solver: Solver,
        tool: bool,
        warmup_s: f64,
        edit: fn(&mut Config),
    ) -> Self {
        std::thread::Builder::new()
            .stack_size(TWIN_STACK_BYTES)
            .spawn(move || {
                let mut cfg = Config::paper(true);
                cfg.sim.elements = elements;
                cfg.sim.solver = solver;
                if solver == Solver::NodeIteration {
                    cfg.sim.dt_s = 1e-4;
                }
                cfg.tool.enabled = tool;
                edit(&mut cfg);
                let twin = AnyTwin::new(&cfg).expect("paper case is valid");
                let dt = twin.dt();
                let mut b = Bench {
                    twin,
                    omega: rpm_to_rad_s(cfg.operation.surface_rpm),
                    w0: kn_to_n(cfg.operation.wob_kn),
                    tool_on: tool,
                    setpoint: cfg.top_drive.mode == TopDriveMode::Machine,
                    dt,
                    t: 0.0,
                };
                for _ in 0..(warmup_s / dt).round() as u64 {
                    b.step();
                }
                b
            })
            .expect("spawn set-up thread")
            .join()
            .expect("set-up thread")
    }

    /// One step with the constant input.
    #[inline]
    pub fn step(&mut self) -> Estimate {
        self.t += self.dt;
        let mut input = SurfaceInput::new(self.t, self.omega, self.w0, self.tool_on);
        if self.setpoint {
            input.speed_setpoint_rad_s = self.omega;
            input.valid = Channels(input.valid.0 | Channels::SPEED_SETPOINT);
        }
        self.twin.step(std::hint::black_box(&input))
    }
}

impl Bench {
    /// Re-mesh the string to `length_m` (issue 14 item 3): a connection (+ a stand) or a trip
    /// stand laid down (− one).
    #[allow(dead_code)] // used by the re-mesh benchmarks only
    pub fn remesh(&mut self, length_m: f64) {
        self.twin
            .remesh(std::hint::black_box(length_m))
            .expect("a stand longer or shorter is within the limits");
    }

    /// The string's length, m.
    #[allow(dead_code)] // used by the re-mesh benchmarks only
    pub fn string_length_m(&self) -> f64 {
        self.twin.string_length_m().0
    }
}

/// The compiled sizes benchmarked.
#[allow(dead_code)] // used by `step` only; gungraun needs literal arguments
pub const SIZES: [u32; 4] = [32, 64, 128, 256];

/// Benchmark label of a solver.
#[allow(dead_code)] // used by `step` only
pub fn solver_label(s: Solver) -> &'static str {
    match s {
        Solver::Direct => "direct",
        Solver::NodeIteration => "node_iteration",
    }
}

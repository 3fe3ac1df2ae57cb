//! # drilltwin-host
//!
//! The std side of drilltwin, in layers: each module uses only modules of the layers below it
//! (and `drilltwin_shared`, `drilltwin_kernel`). Nothing about the physics lives here: every run
//! calls `drilltwin_kernel::Twin::step`.
//!
//! # The command line
//! * [`cli`] — parse, then one file per command (`cli/host.rs`, `cli/kernel.rs`, …). It uses
//!   the library; the library never uses it, and no command file uses another
//!   (`host/tests/layering.rs` checks both).
//!
//! # What the commands run
//! * [`session`] — one host session: a source through the link to a kernel, the estimates to
//!   the sinks (estimate CSV, recording, live line), the accounting (`host`, `run`);
//! * [`simulate`] — the paper's case in-process, conventional vs composite (`simulate`);
//! * [`record`] — recordings: the format, [`record::RecordWriter`], [`record::RecordReader`],
//!   [`record::replay`] (re-run and compare every field), [`record::export_csv`];
//! * [`study`] — spectra and the paper's metrics, figures and table, the estimator against
//!   hidden-parameter truth (`evaluate`), the twin against the truth of a synthetic run, and
//!   [`study::tnd`]: static soft-string torque and drag over the configured survey and hole,
//!   the broomstick chart and the overlay friction fit (`tnd`);
//! * [`bench`](mod@bench) — the step-time and IPC round-trip benchmarks (`bench step|ipc`).
//!
//! # The live link and its ends
//! * [`link`] — [`link::transport`] (iceoryx2 services, ports, wake-ups, liveness),
//!   [`link::host_end`] (credit, heartbeats, accounting, reconnects), [`link::kernel_end`]
//!   (sessions, rig-time stepping, estimates), [`link::stepper`] (what the kernel end steps:
//!   the twin, or a stand-in; the configuration blob), [`link::supervisor`] (the kernel as a
//!   restarted child process). The host end does not use the kernel end.
//! * [`output`] — the one `Estimate` → display-column table ([`output::Row`]: the columns of
//!   `timeseries.csv`, `host --out` and `export --csv`), the CSV writers, the live line.
//!
//! # Samples, steps and twins
//! * [`source`] — where samples come from: the non-blocking [`source::SampleSource`] and every
//!   implementation (CSV file, WITS0 link, synthetic stream, iterator; the fault injector as a
//!   pure wrapper, a testing aid);
//! * [`config_file`] — TOML configuration files, the embedded commented default, BHA variants;
//!   [`survey_file`] — a well survey from CSV (`well.survey_file`);
//! * [`ingest`] — rig feeds (CSV, WITS0) → `SurfaceSample`s in SI, units converted once;
//! * [`resample`] — rig time → one input per fixed step;
//! * [`twin_any`] — a twin of any compiled size, the one place `sim.elements` meets them;
//! * [`sys`] (pinning, SCHED_FIFO, load average) and [`rng`] (SplitMix64, Box–Muller);
//! * [`tcp_link`] — a TCP link that keeps itself up (`tcp://` with back-off, `listen://` for
//!   the next client), the one reconnect logic of the WITS0 input and the WITS0 output.
//!
//! # One sample's path (`drilltwin host --input rig.csv`)
//! 1. `cli/host.rs` loads the configuration ([`config_file`]) and opens the input
//!    ([`source::open`] → `source/file.rs`);
//! 2. `ingest/csv/reader.rs` reads the row (header rule `ingest/csv/mapping.rs`, line bound
//!    `ingest/csv/line_bound.rs`, units `ingest/units.rs`) into a `SurfaceSample` in SI
//!    (`shared/src/wire/sample.rs`);
//! 3. `source/pace.rs` releases it at rig pace after the time gate (`source/mod.rs`);
//! 4. `session.rs` records it as sent (`record/writer.rs`) and hands it to `link/host_end.rs`,
//!    which stamps its seq and publishes it under credit through `link/transport.rs`;
//! 5. in the kernel process (`cli/kernel.rs`), `link/kernel_end.rs` takes it into the session,
//!    `resample.rs` turns rig time into `SurfaceInput`s on the twin's dt
//!    (`shared/src/wire/step.rs`), `link/stepper.rs` steps `twin_any.rs`'s twin:
//!    `drilltwin_kernel::Twin::step` → `Estimate`;
//! 6. the `EstimateMsg` (`shared/src/wire/link.rs`) comes back through `link/transport.rs` to
//!    `link/host_end.rs` (seq check, acknowledgement) and `session.rs`, which writes it as an
//!    `output/columns.rs` row (`output/csv.rs`, `--out`), as a record (`--record`) and on the
//!    live line (`output/live_line.rs`); the accounting closes the books at the end.

pub mod bench;
pub mod cli;
pub mod config_file;
pub mod ingest;
pub mod link;
pub mod output;
pub mod record;
pub mod resample;
pub mod rng;
pub mod session;
pub mod simulate;
pub mod source;
pub mod study;
pub mod survey_file;
pub mod sys;
pub mod tcp_link;
pub mod twin_any;

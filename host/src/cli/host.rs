//! `drilltwin host`: open the `--input` source ([`crate::source::open`]), optionally wrap it in
//! the fault injector (testing aid, hidden `--inject-faults`), stream it to a kernel through a
//! host session ([`crate::session`]) and check the accounting: an unaccounted sample, an
//! incomplete recording, or (without faults or overwrite flow control) a sample or estimate not
//! accounted for is an error, and so is an input of which no sample was usable (a CSV file
//! without a surface-speed column or without a usable row is refused before it is streamed:
//! [`crate::source::file`]). The estimates go back to the rig too, if asked: a WITS0 record to
//! the EDR (`--wits-out`, [`crate::output::wits0_out`]) and a live web page (`--view`,
//! [`crate::output::live_view`]), both fed from the session's estimates without waiting.

use std::path::PathBuf;
use std::time::Duration;

use super::args::{ConfigArg, WaitArg};
use crate::ingest::InputFormat;
use crate::ingest::csv::TimeBack;
use crate::link::host_end::FlowControl;
use crate::link::transport::{SAMPLE_BUFFER, install_stop_signal_handler};
use crate::output::live_view::LiveView;
use crate::output::wits0_out::{Wits0Out, Wits0OutSpec};
use crate::output::wits0_record::EstimateRecord;
use crate::session::{self, SessionOptions};
use crate::source::faulty::{FaultSpec, FaultySource};
use crate::source::wits0_link::DEFAULT_KEEPALIVE_S;
use crate::source::{self, FileOptions, Pace, SourceSpec, Wits0Link, Wits0Units};

/// Arguments of `drilltwin host`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// FILE (.csv, .las, .xml: CSV, LAS 2.0 or a WITSML 1.4.1 log) | wits0:tcp://HOST:PORT |
    /// wits0:listen://ADDR:PORT | wits0:- (stdin).
    #[arg(long)]
    input: SourceSpec,
    /// File: its format, `csv`, `las` or `witsml`; default: by extension (`.las`, `.xml`,
    /// `.csv`), else by content (`~` LAS, `<` XML, else CSV).
    #[arg(long)]
    format: Option<InputFormat>,
    #[command(flatten)]
    config: ConfigArg,
    /// Estimates CSV (display units).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Recording file.
    #[arg(long)]
    record: Option<PathBuf>,
    /// File: a column-mapping TOML file for columns (LAS / WITSML: curve mnemonics) the header rule cannot read
    /// (`[columns] "TQ" = { channel = "surface_torque", unit = "kft.lbf" }`).
    #[arg(long)]
    mapping: Option<PathBuf>,
    /// CSV: the field delimiter (`,`, `;`, `tab` …); default: sniffed from the header line.
    #[arg(long, value_parser = source::file::parse_delimiter)]
    delimiter: Option<u8>,
    /// CSV: rows whose time goes back: `skip` (dropped, counted) or `segment` (kept, as a new
    /// segment shifted to follow the previous row).
    #[arg(long, default_value = "skip")]
    time_back: TimeBack,
    /// File replay pace: rig | xN | max.
    #[arg(long, default_value = "rig")]
    pace: Pace,
    /// WITS0: stamp frame k at k / R s (default: the receive clock).
    #[arg(long)]
    rate_hz: Option<f64>,
    /// IPC instance name.
    #[arg(long, default_value = "default")]
    instance: String,
    #[command(flatten)]
    wait: WaitArg,
    /// Give up if no kernel serves the session within this many seconds (0: wait forever).
    #[arg(long, default_value_t = 10.0)]
    connect_timeout: f64,
    /// No live line.
    #[arg(long)]
    quiet: bool,
    /// WITS0 over TCP: send the Pason handshake / keep-alive frame `&&␍␊0111-9999␍␊!!␍␊`
    /// on connect and every this many seconds (0: never). Pason EDRs send nothing without it;
    /// other servers ignore it (item 0111 with the null value -9999).
    #[arg(long, default_value_t = DEFAULT_KEEPALIVE_S)]
    wits_keepalive: f64,
    /// WITS0: the units the feed sends, `metric` (record 01: KDN, KNM, M, KPA, L/M) or `fps`
    /// (US: KLB, KFLB, F, PSI, GPM). The item → channel [unit] table is printed at start.
    #[arg(long, default_value = "metric")]
    wits_units: Wits0Units,
    /// Send the estimates to the rig's EDR as WITS0: `tcp://HOST:PORT` (connect, reconnecting
    /// with back-off) or `listen://ADDR:PORT` (the EDR connects; one client after the other).
    /// Record 80, items 8008–8015 in `--wits-units` (table: `output/wits0_record.rs`, README
    /// "Estimates back to the rig"). A dead EDR never stops the estimation: frames dropped are
    /// counted in the summary.
    #[arg(long)]
    wits_out: Option<Wits0OutSpec>,
    /// WITS0 output: frames per second of rig time.
    #[arg(long, default_value_t = 1.0)]
    wits_out_hz: f64,
    /// WITS0 output: an item-map file instead of the default record (TOML:
    /// `[items] bit_speed_rad_s = { item = 8010, unit = "RPM", decimals = 2 }`).
    #[arg(long)]
    wits_out_map: Option<PathBuf>,
    /// Serve a live web page of the estimates at ADDR:PORT (e.g. 127.0.0.1:8080).
    #[arg(long)]
    view: Option<String>,
    /// Flow control: `credit:N` (at most N samples unacknowledged, 1..=128; default
    /// credit:64) or `overwrite` (never wait; overwritten samples are counted as dropped).
    #[arg(long, default_value = "credit:64", hide = true)]
    flow: FlowArg,
    /// Testing aid: inject faults into the input ([`crate::source::faulty`] spec, e.g.
    /// `seed=1,drop=0.01,dup=0.01`).
    #[arg(long, hide = true)]
    inject_faults: Option<FaultSpec>,
}

/// `--flow` of `drilltwin host`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FlowArg(FlowControl);

impl std::str::FromStr for FlowArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "overwrite" {
            return Ok(FlowArg(FlowControl::Overwrite));
        }
        s.strip_prefix("credit:")
            .and_then(|n| n.parse::<usize>().ok())
            .filter(|n| (1..=SAMPLE_BUFFER / 2).contains(n))
            .map(|window| FlowArg(FlowControl::Credit { window }))
            .ok_or_else(|| {
                format!(
                    "bad --flow {s:?}: use credit:N with N in 1..={} or overwrite",
                    SAMPLE_BUFFER / 2
                )
            })
    }
}

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (cfg, _) = a.config.load_compiled()?;
    let stop = install_stop_signal_handler()?;
    anyhow::ensure!(
        a.wits_keepalive.is_finite() && a.wits_keepalive >= 0.0,
        "--wits-keepalive {} must be a number of seconds ≥ 0",
        a.wits_keepalive
    );
    let link = Wits0Link {
        keepalive: (a.wits_keepalive > 0.0).then(|| Duration::from_secs_f64(a.wits_keepalive)),
        units: a.wits_units,
        ..Wits0Link::default()
    };
    if !matches!(a.input, SourceSpec::Csv(_)) {
        for w in
            source::wits0_link::start_warnings(&a.input, a.rate_hz, a.wits_units, cfg.tool.enabled)
        {
            eprintln!("warning: {w}");
        }
    }
    let file = FileOptions {
        format: a.format,
        mapping: a.mapping,
        delimiter: a.delimiter,
        time_back: a.time_back,
    };
    // The outputs back to the rig, before the input opens: a bad map file or a busy port is
    // refused before anything is streamed.
    let mut wits_out = match &a.wits_out {
        Some(spec) => {
            let record = match &a.wits_out_map {
                Some(p) => EstimateRecord::load(p)?,
                None => EstimateRecord::default_for(a.wits_units),
            };
            let units = match &a.wits_out_map {
                Some(p) => format!("item map {}", p.display()),
                None => format!("record 80, --wits-units {}", a.wits_units.name()),
            };
            eprintln!(
                "{}; every {:.3} s of rig time",
                record.describe(&units),
                1.0 / a.wits_out_hz
            );
            Some(Wits0Out::start(spec.clone(), record, a.wits_out_hz)?)
        }
        None => {
            anyhow::ensure!(
                a.wits_out_map.is_none(),
                "--wits-out-map needs --wits-out (where to send the record)"
            );
            None
        }
    };
    let mut view = match &a.view {
        Some(addr) => {
            let v = LiveView::start(addr)?;
            eprintln!("live view: http://{}/", v.addr());
            Some(v)
        }
        None => None,
    };
    let mut extra = |m: &drilltwin_shared::wire::EstimateMsg| {
        if let Some(w) = wits_out.as_mut() {
            w.note(m);
        }
        if let Some(v) = view.as_mut() {
            v.note(m);
        }
    };
    let mut src = source::open(&a.input, a.pace, a.rate_hz, link, &file)?;
    let opts = SessionOptions {
        instance: a.instance,
        config: cfg,
        out_csv: a.out,
        record: a.record,
        wait: a.wait.strategy(),
        connect_timeout: (a.connect_timeout > 0.0)
            .then(|| Duration::from_secs_f64(a.connect_timeout)),
        live: !a.quiet,
        flow: a.flow.0,
    };
    let s = match a.inject_faults {
        Some(spec) => {
            eprintln!("injecting faults: {spec:?}");
            let mut faulty = FaultySource::new(src, spec);
            let mut s = session::run(&opts, &mut faulty, &mut extra, stop)?;
            s.faults = Some(faulty.fault_stats());
            s
        }
        None => session::run(&opts, src.as_mut(), &mut extra, stop)?,
    };
    if let Some(v) = view.take() {
        v.stop();
    }
    if let Some(w) = wits_out.take() {
        let spec = w.spec().clone();
        eprintln!("{}", w.finish().line(&spec));
    }
    eprintln!("{}", s.accounting());
    for line in &s.input_report {
        eprintln!("{line}");
    }
    if let Some(r) = s.reach.summary() {
        eprintln!("{r}");
    }
    if let Some(r) = s.states.summary() {
        eprintln!("{r}");
    }
    if s.report.unaccounted() != 0 {
        anyhow::bail!(
            "{} samples unaccounted for (a bug): {}",
            s.report.unaccounted(),
            s.accounting()
        );
    }
    if let Some(e) = &s.record_error {
        anyhow::bail!(
            "the recording is incomplete ({e}); its whole records up to the failure are readable"
        );
    }
    if s.source.passed == 0 && !s.report.stopped {
        anyhow::bail!(
            "no sample of {} was usable (read {}, rejected {}): nothing was estimated; see the warnings above",
            a.input,
            s.source.read,
            s.source.rejected()
        );
    }
    if s.report.stopped {
        eprintln!("stopped by signal");
    } else if s.faults.is_none() && opts.flow != FlowControl::Overwrite && !s.all_accounted() {
        anyhow::bail!("not every sample/estimate is accounted for");
    }
    Ok(())
}

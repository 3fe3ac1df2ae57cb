//! PNG recreations of the paper's Figs. 7–13, comparing the conventional and the composite BHA.
//!
//! [`write_paper_figures`] takes one or two runs (their output [`Row`]s) and writes one PNG per
//! figure. Each run keeps one colour throughout (conventional blue, composite red; picked from
//! the label, otherwise by position), panels of the same figure share their axis ranges so the
//! two BHAs compare at a glance, and long series are decimated to a min/max pair per pixel
//! column before drawing. Text is rendered with the vendored DejaVu Sans through `ab_glyph`, so
//! no system font library is linked. Non-finite samples are skipped, empty runs draw an empty
//! panel marked "no data".

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;

use crate::output::Row;
use crate::study::analysis::{Spectrum, amplitude_spectrum, welch_psd};

/// One run to plot: a label for legends and captions (e.g. "conventional", "composite") and
/// its output rows in time order.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// Legend / caption label; containing "conv" or "comp" picks the BHA's colour.
    pub label: &'a str,
    /// The run's output rows, uniformly sampled, in time order.
    pub rows: &'a [Row],
}

/// Image size of every figure, pixels.
const SIZE: (u32, u32) = (1600, 900);
/// Conventional BHA colour.
const CONVENTIONAL: RGBColor = RGBColor(31, 119, 180);
/// Composite BHA colour.
const COMPOSITE: RGBColor = RGBColor(214, 39, 40);
/// Further runs, if there are more than two.
const OTHERS: [RGBColor; 3] = [
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
/// Colours of the four drill-string positions in Fig. 9 (the bit uses the run's colour).
const SURFACE: RGBColor = RGBColor(40, 40, 40);
const HWDP_TOP: RGBColor = RGBColor(44, 160, 44);
const BHA_TOP: RGBColor = RGBColor(255, 127, 14);
/// Length of the zoom window at the end of a run (Figs. 7 and 12), s.
const ZOOM_S: f64 = 2.0;
/// Upper frequency of the Fig. 8 spectrum, Hz.
const FIG8_MAX_HZ: f64 = 50.0;
/// Lowest value shown on a logarithmic axis, relative to the largest.
const FLOOR: f64 = 1e-7;

pub(crate) const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");

/// Register the vendored font with plotters once (ab_glyph draws nothing without it).
pub(crate) fn ensure_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            for family in ["sans-serif", "serif", "monospace"] {
                plotters::style::register_font(family, FontStyle::Normal, FONT_BYTES).map_err(
                    |_| format!("the vendored font could not be registered as {family}"),
                )?;
            }
            Ok(())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// A run's colour: by label ("conv…" / "comp…"), otherwise by its position.
fn run_colour(run: &Run<'_>, index: usize) -> RGBColor {
    let label = run.label.to_ascii_lowercase();
    if label.contains("conv") {
        CONVENTIONAL
    } else if label.contains("comp") {
        COMPOSITE
    } else {
        match index {
            0 => CONVENTIONAL,
            1 => COMPOSITE,
            i => OTHERS[(i - 2) % OTHERS.len()],
        }
    }
}

/// One curve of a panel.
struct Series {
    label: String,
    colour: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
    /// The curve is not monotone in x (draw it both ways; see `draw_series_on`).
    retrace: bool,
}

/// How a panel's axes are scaled.
#[derive(Clone, Copy, PartialEq)]
enum Scale {
    Linear,
    LogY,
    LogLog,
}

/// One chart: caption, axis descriptions, shared ranges and curves.
struct Panel {
    caption: String,
    x_desc: String,
    y_desc: String,
    x: (f64, f64),
    y: (f64, f64),
    scale: Scale,
    series: Vec<Series>,
    /// Labelled points (e.g. the start of a phase trajectory).
    markers: Vec<(f64, f64, String, RGBColor)>,
}

/// Reduce a time-ordered curve to at most about `2 · buckets` points, keeping the minimum and
/// the maximum of each of `buckets` equal chunks in their original order, so that a dense
/// oscillation still draws as its full envelope. Non-finite points are dropped.
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let buckets = buckets.max(1);
    if finite.len() <= 2 * buckets {
        return finite;
    }
    let chunk = finite.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for c in finite.chunks(chunk) {
        let mut lo = 0;
        let mut hi = 0;
        for (i, p) in c.iter().enumerate() {
            if p.1 < c[lo].1 {
                lo = i;
            }
            if p.1 > c[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(c[a]);
        if b != a {
            out.push(c[b]);
        }
    }
    out
}

/// Thin an unordered curve (a phase trajectory) to at most `max_points` by taking every n-th
/// point; non-finite points are dropped.
fn thin(points: Vec<(f64, f64)>, max_points: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .into_iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let step = finite.len().div_ceil(max_points.max(1)).max(1);
    finite.into_iter().step_by(step).collect()
}

/// Finite min and max of `values`, if any.
fn bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A linear axis range around `b` with 5 % padding, never empty; (0, 1) when there is no data.
fn padded(b: Option<(f64, f64)>) -> (f64, f64) {
    match b {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) => {
            let d = (lo.abs() * 0.05).max(1.0);
            (lo - d, hi + d)
        }
        Some((lo, hi)) => {
            let d = 0.05 * (hi - lo);
            (lo - d, hi + d)
        }
    }
}

/// A time range exactly spanning the data (no padding), never empty.
fn time_range(b: Option<(f64, f64)>) -> (f64, f64) {
    match b {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((lo, _)) => (lo, lo + 1.0),
        None => (0.0, 1.0),
    }
}

/// A logarithmic axis range for the positive values among `values`: from the smallest of them,
/// but at most `floor_ratio` below the largest, up to twice the largest.
fn log_range(values: impl Iterator<Item = f64>, floor_ratio: f64) -> (f64, f64) {
    match bounds(values.filter(|v| *v > 0.0)) {
        Some((lo, hi)) => (lo.max(hi * floor_ratio), hi * 2.0),
        None => (1e-6, 1.0),
    }
}

/// Tick label of a logarithmic axis: plain decimals from 0.001 to 9999, else "1e5" style.
fn log_tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e4).contains(&a) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

fn draw_series_on<'a, 'b: 'a, X, Y>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>,
    panel: &Panel,
    clamp_y: Option<f64>,
) -> anyhow::Result<()>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_desc.as_str())
        .y_desc(panel.y_desc.as_str())
        .label_style((FONT, 18))
        .axis_desc_style((FONT, 20))
        .light_line_style(RGBColor(235, 235, 235));
    match panel.scale {
        Scale::Linear => {
            mesh.x_labels(12).y_labels(8);
        }
        Scale::LogY => {
            mesh.x_labels(12).y_label_formatter(&log_tick);
        }
        Scale::LogLog => {
            mesh.x_label_formatter(&log_tick)
                .y_label_formatter(&log_tick);
        }
    }
    mesh.draw()?;
    let mut labelled = false;
    for s in &panel.series {
        let style = s.colour.stroke_width(s.width);
        let floor = clamp_y.unwrap_or(f64::NEG_INFINITY);
        if s.retrace {
            // plotters-bitmap 0.3.7 drops 1-px horizontal segments drawn right-to-left (its fast
            // path fills an empty rectangle), which dots out e.g. the stick phase of a phase
            // trajectory. Drawing the curve backwards as well covers every such segment.
            let back = s.points.iter().rev().map(move |&(x, y)| (x, y.max(floor)));
            chart.draw_series(LineSeries::new(back, style))?;
        }
        let pts = s.points.iter().map(move |&(x, y)| (x, y.max(floor)));
        let drawn = chart.draw_series(LineSeries::new(pts, style))?;
        if !s.label.is_empty() {
            labelled = true;
            let colour = s.colour;
            drawn.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
        }
    }
    for (x, y, text, colour) in &panel.markers {
        let colour = *colour;
        chart.draw_series(std::iter::once(
            EmptyElement::at((*x, *y))
                + Circle::new((0, 0), 6, colour.filled())
                + Text::new(
                    text.clone(),
                    (10, -10),
                    (FONT, 20).into_font().color(&BLACK),
                ),
        ))?;
    }
    if labelled {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font((FONT, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, panel: &Panel) -> anyhow::Result<()> {
    let empty = panel.series.iter().all(|s| s.points.is_empty());
    let caption = if empty {
        format!("{} (no data)", panel.caption)
    } else {
        panel.caption.clone()
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(caption, (FONT, 24))
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(95);
    let (x0, x1) = panel.x;
    let (y0, y1) = panel.y;
    match panel.scale {
        Scale::Linear => {
            let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
            draw_series_on(&mut chart, panel, None)?;
        }
        Scale::LogY => {
            let mut chart = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
            draw_series_on(&mut chart, panel, Some(y0))?;
        }
        Scale::LogLog => {
            let mut chart =
                builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
            draw_series_on(&mut chart, panel, Some(y0))?;
        }
    }
    Ok(())
}

/// Draw `panels` stacked (`columns == 1`) or side by side under `title` into `path`.
fn draw_figure(
    path: &Path,
    title: &str,
    panels: &[Panel],
    side_by_side: bool,
) -> anyhow::Result<()> {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let body = root.margin(10, 4, 4, 24).titled(title, (FONT, 30))?;
    let n = panels.len().max(1);
    let areas = if side_by_side {
        body.split_evenly((1, n))
    } else {
        body.split_evenly((n, 1))
    };
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Horizontal pixels available to a panel's plotting area (for decimation).
const COLUMNS: usize = SIZE.0 as usize - 120;

fn column(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<f64> {
    rows.iter().map(f).collect()
}

fn time_curve(rows: &[Row], f: impl Fn(&Row) -> f64, buckets: usize) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.t_s, f(r))).collect();
    decimate(&pts, buckets)
}

/// Sampling rate of a run from its time stamps (uniform sampling assumed).
fn rate(rows: &[Row]) -> Option<f64> {
    let ts: Vec<f64> = rows
        .iter()
        .map(|r| r.t_s)
        .filter(|t| t.is_finite())
        .collect();
    match ts.as_slice() {
        [first, .., last] if last > first => Some((ts.len() - 1) as f64 / (last - first)),
        _ => None,
    }
}

fn spectrum_curve(spec: &Spectrum, max_hz: f64, log_x: bool) -> Vec<(f64, f64)> {
    let pts: Vec<(f64, f64)> = spec
        .freq_hz
        .iter()
        .zip(&spec.amplitude)
        .filter(|(f, _)| **f <= max_hz && (!log_x || **f > 0.0))
        .map(|(f, a)| (*f, *a))
        .collect();
    decimate(&pts, COLUMNS)
}

/// Panel caption for run `i`: "(a) conventional BHA".
fn caption(i: usize, run: &Run<'_>) -> String {
    let letter = char::from(b'a' + (i % 26) as u8);
    format!("({letter}) {} BHA", run.label)
}

/// Shared time range of all runs.
fn all_time(runs: &[Run<'_>]) -> (f64, f64) {
    time_range(bounds(
        runs.iter().flat_map(|r| r.rows.iter().map(|row| row.t_s)),
    ))
}

/// Shared range of the y values of all series in `panels`.
fn shared_y(panels: &[Panel]) -> (f64, f64) {
    padded(bounds(panels.iter().flat_map(|p| {
        p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1))
    })))
}

/// Rows of the last [`ZOOM_S`] seconds of a run.
fn tail(rows: &[Row]) -> &[Row] {
    let Some(end) = rows.iter().rev().map(|r| r.t_s).find(|t| t.is_finite()) else {
        return rows;
    };
    let start = rows.partition_point(|r| r.t_s < end - ZOOM_S);
    &rows[start..]
}

/// Overlay of one quantity of every run (one curve per run, run colours), plus optionally a
/// zoom panel over the last [`ZOOM_S`] seconds.
fn overlay_time(
    runs: &[Run<'_>],
    f: impl Fn(&Row) -> f64 + Copy,
    caption_text: &str,
    y_desc: &str,
    with_zoom: bool,
) -> Vec<Panel> {
    let series = |zoom: bool| -> Vec<Series> {
        runs.iter()
            .enumerate()
            .map(|(i, run)| Series {
                label: run.label.to_string(),
                colour: run_colour(run, i),
                width: if zoom { 2 } else { 1 },
                points: time_curve(if zoom { tail(run.rows) } else { run.rows }, f, COLUMNS),
                retrace: false,
            })
            .collect()
    };
    let mut panels = vec![Panel {
        caption: caption_text.to_string(),
        x_desc: "Time t, s".into(),
        y_desc: y_desc.into(),
        x: all_time(runs),
        y: (0.0, 1.0),
        scale: Scale::Linear,
        series: series(false),
        markers: Vec::new(),
    }];
    if with_zoom {
        let s = series(true);
        let x = time_range(bounds(s.iter().flat_map(|s| s.points.iter().map(|p| p.0))));
        panels.push(Panel {
            caption: format!("{caption_text}: last {ZOOM_S} s of each run (zoom)"),
            x_desc: "Time t, s".into(),
            y_desc: y_desc.into(),
            x,
            y: (0.0, 1.0),
            scale: Scale::Linear,
            series: s,
            markers: Vec::new(),
        });
    }
    let y = shared_y(&panels);
    for p in &mut panels {
        p.y = y;
    }
    panels
}

/// One panel per run, curves from `curves(run, colour)`, shared x and y ranges.
fn per_run_time(
    runs: &[Run<'_>],
    y_desc: &str,
    curves: impl Fn(&Run<'_>, RGBColor) -> Vec<Series>,
) -> Vec<Panel> {
    let x = all_time(runs);
    let mut panels: Vec<Panel> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| Panel {
            caption: caption(i, run),
            x_desc: "Time t, s".into(),
            y_desc: y_desc.into(),
            x,
            y: (0.0, 1.0),
            scale: Scale::Linear,
            series: curves(run, run_colour(run, i)),
            markers: Vec::new(),
        })
        .collect();
    let y = shared_y(&panels);
    for p in &mut panels {
        p.y = y;
    }
    panels
}

fn fig07(runs: &[Run<'_>]) -> Vec<Panel> {
    overlay_time(
        runs,
        |r| r.bit_force_kn,
        "Bit axial force",
        "Axial force at the bit, kN",
        true,
    )
}

fn fig08(runs: &[Run<'_>]) -> Vec<Panel> {
    let series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let spec = rate(run.rows)
                .map(|fs| amplitude_spectrum(&column(run.rows, |r| r.bit_force_kn), fs))
                .unwrap_or_default();
            Series {
                label: run.label.to_string(),
                colour: run_colour(run, i),
                width: 2,
                points: spectrum_curve(&spec, FIG8_MAX_HZ, false),
                retrace: false,
            }
        })
        .collect();
    let y = log_range(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        FLOOR,
    );
    let nyquist = runs
        .iter()
        .filter_map(|r| rate(r.rows))
        .fold(0.0f64, |m, fs| m.max(fs / 2.0));
    let x1 = if nyquist > 0.0 {
        nyquist.min(FIG8_MAX_HZ)
    } else {
        FIG8_MAX_HZ
    };
    vec![Panel {
        caption: "Amplitude spectrum of the bit axial force (mean removed, Hann window)".into(),
        x_desc: "Frequency f, Hz".into(),
        y_desc: "Amplitude, kN".into(),
        x: (0.0, x1),
        y,
        scale: Scale::LogY,
        series,
        markers: Vec::new(),
    }]
}

fn fig09(runs: &[Run<'_>]) -> Vec<Panel> {
    per_run_time(runs, "Rotational speed, r/min", |run, colour| {
        let curve = |name: &str, c: RGBColor, w: u32, f: fn(&Row) -> f64| Series {
            label: name.to_string(),
            colour: c,
            width: w,
            points: time_curve(run.rows, f, COLUMNS),
            retrace: false,
        };
        vec![
            curve("wellhead", SURFACE, 2, |r| r.surface_rpm),
            curve("top of HWDP", HWDP_TOP, 1, |r| r.hwdp_top_rpm),
            curve("top of BHA", BHA_TOP, 1, |r| r.bha_top_rpm),
            curve("bit", colour, 1, |r| r.bit_rpm),
        ]
    })
}

/// Welch segment length for a run of `n` samples: a quarter of the run (≥ 64 samples).
fn welch_segment(n: usize) -> usize {
    (n / 4).max(64.min(n))
}

fn fig10(runs: &[Run<'_>]) -> Vec<Panel> {
    let series: Vec<Series> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let spec = rate(run.rows)
                .map(|fs| {
                    welch_psd(
                        &column(run.rows, |r| r.bit_rpm),
                        fs,
                        welch_segment(run.rows.len()),
                    )
                })
                .unwrap_or_default();
            Series {
                label: run.label.to_string(),
                colour: run_colour(run, i),
                width: 2,
                points: spectrum_curve(&spec, f64::INFINITY, true),
                retrace: false,
            }
        })
        .collect();
    let y = log_range(
        series.iter().flat_map(|s| s.points.iter().map(|p| p.1)),
        FLOOR,
    );
    let x = match bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.0))) {
        Some((lo, hi)) if lo > 0.0 && hi > lo => (lo, hi),
        _ => (0.01, 100.0),
    };
    vec![Panel {
        caption: "Welch PSD of the bit speed (Hann, 50 % overlap, segment = run / 4)".into(),
        x_desc: "Frequency f, Hz".into(),
        y_desc: "PSD of bit speed, (r/min)²/Hz".into(),
        x,
        y,
        scale: Scale::LogLog,
        series,
        markers: Vec::new(),
    }]
}

fn fig11(runs: &[Run<'_>]) -> Vec<Panel> {
    per_run_time(runs, "Bit angular acceleration, rad/s²", |run, colour| {
        vec![Series {
            label: "bit".into(),
            colour,
            width: 1,
            points: time_curve(run.rows, |r| r.bit_angular_accel_rad_s2, COLUMNS),
            retrace: false,
        }]
    })
}

fn fig12(runs: &[Run<'_>]) -> Vec<Panel> {
    let mut panels = per_run_time(runs, "Torque, kN·m", |run, colour| {
        vec![
            Series {
                label: "wellhead (surface)".into(),
                colour: SURFACE,
                width: 2,
                points: time_curve(run.rows, |r| r.surface_torque_knm, COLUMNS),
                retrace: false,
            },
            Series {
                label: "bit".into(),
                colour,
                width: 1,
                points: time_curve(run.rows, |r| r.bit_torque_knm, COLUMNS),
                retrace: false,
            },
        ]
    });
    // The paper magnifies the composite bit torque; a zoom on the last seconds of every run
    // shows the 10 Hz micro-amplitude fluctuation instead of an inset.
    let mut zoom = overlay_time(
        runs,
        |r| r.bit_torque_knm,
        "Bit torque",
        "Bit torque, kN·m",
        true,
    );
    if zoom.len() == 2 {
        panels.push(zoom.remove(1));
    }
    panels
}

fn fig13(runs: &[Run<'_>]) -> Vec<Panel> {
    let mut panels: Vec<Panel> = runs
        .iter()
        .enumerate()
        .map(|(i, run)| {
            let colour = run_colour(run, i);
            let pts = thin(
                run.rows
                    .iter()
                    .map(|r| (r.bit_twist_rad, (r.bit_rpm - r.surface_rpm) * PI / 30.0))
                    .collect(),
                60_000,
            );
            let markers = pts
                .first()
                .map(|&(x, y)| vec![(x, y, "start".to_string(), BLACK)])
                .unwrap_or_default();
            Panel {
                caption: caption(i, run),
                x_desc: "Relative angular displacement (bit twist), rad".into(),
                y_desc: "Relative angular velocity ω_bit − ω_wellhead, rad/s".into(),
                x: (0.0, 1.0),
                y: (0.0, 1.0),
                scale: Scale::Linear,
                series: vec![Series {
                    label: String::new(),
                    colour,
                    width: 1,
                    points: pts,
                    retrace: true,
                }],
                markers,
            }
        })
        .collect();
    let x = padded(bounds(panels.iter().flat_map(|p| {
        p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0))
    })));
    let y = shared_y(&panels);
    for p in &mut panels {
        p.x = x;
        p.y = y;
    }
    panels
}

/// Write the PNG recreations of the paper's Figs. 7–13 for `runs` (normally the conventional
/// and the composite BHA) into `out_dir` (created if missing), returning the paths written:
///
/// * `fig07_bit_axial_force.png`: bit axial force vs time, runs overlaid, plus a zoom on the
///   last 2 s;
/// * `fig08_bit_axial_force_spectrum.png`: amplitude spectrum of the bit axial force,
///   0–50 Hz, log amplitude;
/// * `fig09_rotational_speed.png`: wellhead, HWDP-top, BHA-top and bit speed, one panel per run;
/// * `fig10_bit_speed_psd.png`: Welch PSD of the bit speed, log–log;
/// * `fig11_angular_acceleration.png`: bit angular acceleration, one panel per run;
/// * `fig12_torque.png`: surface and bit torque, one panel per run, plus a bit-torque zoom;
/// * `fig13_phase_diagram.png`: bit-minus-wellhead angular velocity (rad/s) vs bit twist (rad),
///   one panel per run.
///
/// Spectra are taken over each run's whole record. With no runs, every figure is written with an
/// empty panel.
pub fn write_paper_figures(out_dir: &Path, runs: &[Run<'_>]) -> anyhow::Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let none = [Run {
        label: "no runs",
        rows: &[],
    }];
    let runs = if runs.is_empty() { &none[..] } else { runs };

    type Build = fn(&[Run<'_>]) -> Vec<Panel>;
    let figures: [(&str, &str, Build, bool); 7] = [
        (
            "fig07_bit_axial_force.png",
            "Fig. 7 (recreated): axial force of the bit",
            fig07,
            false,
        ),
        (
            "fig08_bit_axial_force_spectrum.png",
            "Fig. 8 (recreated): axial force frequency spectrum of the drill bit",
            fig08,
            false,
        ),
        (
            "fig09_rotational_speed.png",
            "Fig. 9 (recreated): rotational speed of the drill string",
            fig09,
            false,
        ),
        (
            "fig10_bit_speed_psd.png",
            "Fig. 10 (recreated): PSD of drill-bit torsional vibration (bit speed)",
            fig10,
            false,
        ),
        (
            "fig11_angular_acceleration.png",
            "Fig. 11 (recreated): angular acceleration of the drill bit",
            fig11,
            false,
        ),
        (
            "fig12_torque.png",
            "Fig. 12 (recreated): torque of the drill string",
            fig12,
            false,
        ),
        (
            "fig13_phase_diagram.png",
            "Fig. 13 (recreated): phase diagram of drill-bit motion relative to the wellhead",
            fig13,
            true,
        ),
    ];
    let mut written = Vec::with_capacity(figures.len());
    for (name, title, build, side_by_side) in figures {
        let path = out_dir.join(name);
        draw_figure(&path, title, &build(runs), side_by_side)
            .with_context(|| format!("drawing {name}"))?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 60 s at 200 Hz: a stick–slip-like conventional run, or a composite run with 10 Hz
    /// axial and torsional excitation around steady rotation.
    fn synthetic(composite: bool) -> Vec<Row> {
        (0..12_000)
            .map(|i| {
                let t = i as f64 / 200.0;
                let w = 2.0 * PI * 0.1 * t;
                let imp = (2.0 * PI * 10.0 * t).sin();
                let (bit, wob, torque) = if composite {
                    let decay = (-t / 15.0).exp();
                    (
                        120.0 + 60.0 * decay * w.sin() + 3.0 * imp,
                        185.0 + 15.0 * imp,
                        15.0 + 2.0 * decay * w.cos() + 2.4 * imp,
                    )
                } else {
                    (
                        (120.0 + 150.0 * w.sin()).max(0.0),
                        143.0 + 3.5 * (2.0 * PI * 0.2 * t).sin(),
                        17.0 + 6.0 * w.cos(),
                    )
                };
                Row {
                    t_s: t,
                    surface_rpm: 120.0,
                    hwdp_top_rpm: 120.0 + 0.4 * (bit - 120.0),
                    bha_top_rpm: bit + 1.0,
                    bit_rpm: bit,
                    surface_torque_knm: 18.0 + 0.5 * (torque - 15.0),
                    bit_torque_knm: torque,
                    bit_force_kn: wob,
                    hookload_kn: 1200.0,
                    bit_angular_accel_rad_s2: 30.0 * w.cos()
                        + if composite { 20.0 * imp } else { 0.0 },
                    stuck_flag: u8::from(bit == 0.0),
                    bit_twist_rad: 20.0 - 5.0 * w.cos(),
                    ..Row::default()
                }
            })
            .collect()
    }

    fn check_pngs(paths: &[PathBuf]) {
        assert_eq!(paths.len(), 7);
        for p in paths {
            let bytes = std::fs::read(p).unwrap();
            assert!(
                bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
                "{} is no PNG",
                p.display()
            );
            assert!(
                bytes.len() > 20_000,
                "{} is only {} bytes",
                p.display(),
                bytes.len()
            );
        }
    }

    #[test]
    fn writes_all_figures_for_two_runs() {
        let conv = synthetic(false);
        let comp = synthetic(true);
        let dir = tempfile::tempdir().unwrap();
        let runs = [
            Run {
                label: "conventional",
                rows: &conv,
            },
            Run {
                label: "composite",
                rows: &comp,
            },
        ];
        let start = std::time::Instant::now();
        let paths = write_paper_figures(dir.path(), &runs).unwrap();
        eprintln!("7 figures in {:?}", start.elapsed());
        check_pngs(&paths);
        let names: Vec<String> = paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names[0], "fig07_bit_axial_force.png");
        assert_eq!(names[6], "fig13_phase_diagram.png");
        if let Ok(keep) = std::env::var("DRILLTWIN_KEEP_PLOTS") {
            for p in &paths {
                std::fs::copy(p, Path::new(&keep).join(p.file_name().unwrap())).unwrap();
            }
        }
    }

    #[test]
    fn empty_nan_and_single_runs_do_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        write_paper_figures(dir.path(), &[]).unwrap();
        write_paper_figures(
            dir.path(),
            &[Run {
                label: "conventional",
                rows: &[],
            }],
        )
        .unwrap();
        let mut rows = synthetic(false);
        rows.truncate(500);
        for r in rows.iter_mut().step_by(7) {
            r.bit_force_kn = f64::NAN;
            r.bit_rpm = f64::NAN;
            r.bit_twist_rad = f64::NAN;
        }
        let one = [Row::default()];
        let paths = write_paper_figures(
            &dir.path().join("nested"),
            &[
                Run {
                    label: "composite",
                    rows: &rows,
                },
                Run {
                    label: "single",
                    rows: &one,
                },
            ],
        )
        .unwrap();
        check_pngs(&paths);
    }

    #[test]
    fn decimation_keeps_the_envelope() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, if i % 2 == 0 { -1.0 } else { 1.0 } * (i as f64)))
            .collect();
        let d = decimate(&pts, 1000);
        assert!(d.len() <= 2000);
        let (lo, hi) = bounds(d.iter().map(|p| p.1)).unwrap();
        assert_eq!((lo, hi), (-99_998.0, 99_999.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order kept");
        let with_nan = [(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0)];
        assert_eq!(decimate(&with_nan, 10), vec![(0.0, 1.0), (2.0, 3.0)]);
        assert!(decimate(&[], 10).is_empty());
    }

    #[test]
    fn colours_follow_labels() {
        let conv = Run {
            label: "Conventional BHA",
            rows: &[],
        };
        let comp = Run {
            label: "composite",
            rows: &[],
        };
        assert_eq!(run_colour(&conv, 1), CONVENTIONAL);
        assert_eq!(run_colour(&comp, 0), COMPOSITE);
        assert_eq!(
            run_colour(
                &Run {
                    label: "x",
                    rows: &[]
                },
                0
            ),
            CONVENTIONAL
        );
    }
}

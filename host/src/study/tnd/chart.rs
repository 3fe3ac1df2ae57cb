//! The broomstick chart: hook load and surface torque against bit depth (depth downwards) for a
//! list of friction factors, with measured points over the lines (`--overlay`).
//!
//! Left panel: hook load tripping out (pick-up, solid) and in (slack-off, dashed) per friction
//! factor, rotating off bottom and drilling (independent of μ in the soft-string model: no axial
//! drag while rotating). Right panel: surface torque rotating off bottom (solid) and drilling
//! (dashed) per friction factor. The configured hole-section factors draw as a thick line.
//! Text uses the vendored font (`crate::study::plot::ensure_font`).

use std::path::Path;

use anyhow::Context;
use plotters::prelude::*;

use crate::study::plot::{FONT, ensure_font};

/// One friction case's curves (kN, kN·m against bit depth m).
#[derive(Debug, Clone)]
pub struct CaseCurves {
    /// Legend label, e.g. "μ 0.20" or "configured".
    pub label: String,
    /// Thick line (the configured case).
    pub emphasis: bool,
    /// (bit depth, pick-up hook load) points.
    pub pick_up: Vec<(f64, f64)>,
    /// (bit depth, slack-off hook load).
    pub slack_off: Vec<(f64, f64)>,
    /// (bit depth, off-bottom torque).
    pub off_bottom_torque: Vec<(f64, f64)>,
    /// (bit depth, drilling torque).
    pub drilling_torque: Vec<(f64, f64)>,
}

/// What the chart shows.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title (well name, string).
    pub title: String,
    /// Per friction case.
    pub cases: Vec<CaseCurves>,
    /// (bit depth, rotating off-bottom hook load).
    pub rotating: Vec<(f64, f64)>,
    /// (bit depth, drilling hook load).
    pub drilling: Vec<(f64, f64)>,
    /// WOB of the drilling line, kN (for the legend).
    pub wob_kn: f64,
    /// Measured (bit depth, hook load) tripping out.
    pub measured_pick_up: Vec<(f64, f64)>,
    /// Measured (bit depth, hook load) tripping in.
    pub measured_slack_off: Vec<(f64, f64)>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(214, 39, 40),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];
const CONFIGURED: RGBColor = RGBColor(148, 103, 189);

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1.0);
    (lo - pad, hi + pad)
}

/// Draw the chart into a PNG at `path`.
pub fn draw(chart: &Chart, path: &Path) -> anyhow::Result<()> {
    ensure_font()?;
    let root = BitMapBackend::new(path, (1600, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(50);
    title_area.titled(&chart.title, (FONT, 26))?;
    let (left, right) = body.split_horizontally(800);

    let depths = chart
        .cases
        .iter()
        .flat_map(|c| c.pick_up.iter().map(|p| p.0))
        .chain(chart.rotating.iter().map(|p| p.0));
    let (_, d_max) = range(depths);
    let d_max = d_max.max(1.0);

    // Hook load panel.
    let hooks = chart
        .cases
        .iter()
        .flat_map(|c| c.pick_up.iter().chain(c.slack_off.iter()).map(|p| p.1))
        .chain(
            chart
                .rotating
                .iter()
                .chain(chart.drilling.iter())
                .map(|p| p.1),
        )
        .chain(
            chart
                .measured_pick_up
                .iter()
                .chain(chart.measured_slack_off.iter())
                .map(|p| p.1),
        );
    let (h0, h1) = range(hooks);
    let mut c = ChartBuilder::on(&left)
        .caption("hook load vs bit depth", (FONT, 22))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(h0.min(0.0)..h1, d_max..0.0)?;
    c.configure_mesh()
        .x_desc("hook load, kN")
        .y_desc("bit depth (MD), m")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let swap = |v: &[(f64, f64)]| v.iter().map(|&(d, x)| (x, d)).collect::<Vec<_>>();
    for (i, case) in chart.cases.iter().enumerate() {
        let colour = if case.emphasis {
            CONFIGURED
        } else {
            PALETTE[i % PALETTE.len()]
        };
        let width = if case.emphasis { 4 } else { 2 };
        c.draw_series(LineSeries::new(
            swap(&case.pick_up),
            colour.stroke_width(width),
        ))?
        .label(format!(
            "{} pick-up (solid) / slack-off (dashed)",
            case.label
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
        c.draw_series(DashedLineSeries::new(
            swap(&case.slack_off),
            10,
            6,
            colour.stroke_width(width),
        ))?;
    }
    c.draw_series(LineSeries::new(
        swap(&chart.rotating),
        BLACK.stroke_width(2),
    ))?
    .label("rotating off bottom (any μ)")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
    let grey = RGBColor(120, 120, 120);
    c.draw_series(DashedLineSeries::new(
        swap(&chart.drilling),
        4,
        4,
        grey.stroke_width(2),
    ))?
    .label(format!("drilling, WOB {:.0} kN (any μ)", chart.wob_kn))
    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(3)));
    let (up_c, down_c) = (RGBColor(200, 0, 0), RGBColor(0, 0, 200));
    if !chart.measured_pick_up.is_empty() {
        c.draw_series(
            swap(&chart.measured_pick_up)
                .into_iter()
                .map(|p| Circle::new(p, 2, up_c.filled())),
        )?
        .label("measured, tripping out")
        .legend(move |(x, y)| Circle::new((x + 12, y), 4, up_c.filled()));
    }
    if !chart.measured_slack_off.is_empty() {
        c.draw_series(
            swap(&chart.measured_slack_off)
                .into_iter()
                .map(|p| Circle::new(p, 2, down_c.filled())),
        )?
        .label("measured, tripping in")
        .legend(move |(x, y)| Circle::new((x + 12, y), 4, down_c.filled()));
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;

    // Torque panel.
    let torques = chart.cases.iter().flat_map(|c| {
        c.off_bottom_torque
            .iter()
            .chain(c.drilling_torque.iter())
            .map(|p| p.1)
    });
    let (_, t1) = range(torques);
    let mut c = ChartBuilder::on(&right)
        .caption("surface torque vs bit depth", (FONT, 22))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t1.max(1.0), d_max..0.0)?;
    c.configure_mesh()
        .x_desc("surface torque, kN·m")
        .y_desc("bit depth (MD), m")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for (i, case) in chart.cases.iter().enumerate() {
        let colour = if case.emphasis {
            CONFIGURED
        } else {
            PALETTE[i % PALETTE.len()]
        };
        let width = if case.emphasis { 4 } else { 2 };
        c.draw_series(LineSeries::new(
            swap(&case.off_bottom_torque),
            colour.stroke_width(width),
        ))?
        .label(format!(
            "{} off bottom (solid) / drilling (dashed)",
            case.label
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3)));
        c.draw_series(DashedLineSeries::new(
            swap(&case.drilling_torque),
            10,
            6,
            colour.stroke_width(width),
        ))?;
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    root.present()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

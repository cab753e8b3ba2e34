//! Line plots as PNG with plotters' bitmap backend and the DejaVu Sans font kept in the
//! repository (`assets/fonts/`), so that no system font library is needed at run time.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use super::error::RunError;

static FONT: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");
static REGISTERED: OnceLock<bool> = OnceLock::new();
const FAMILY: &str = "sans-serif";

/// Line style of a series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Line {
    /// Solid line.
    Solid,
    /// Dashed line.
    Dashed,
}

/// One curve.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Line style.
    pub line: Line,
}

impl Series {
    /// A solid series.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            line: Line::Solid,
        }
    }

    /// A dashed series.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            line: Line::Dashed,
        }
    }
}

/// A single-panel line plot.
pub struct Plot {
    /// Output file name inside the run's folder (e.g. `angle.png`).
    pub file: String,
    /// Title above the panel.
    pub title: String,
    /// X-axis label with unit, e.g. `t [s]`.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Curves, drawn in order.
    pub series: Vec<Series>,
    /// Optional fixed y range; otherwise the data's range with a margin.
    pub y_range: Option<(f64, f64)>,
    /// Where the legend goes (choose a corner the curves leave free).
    pub legend: Legend,
}

/// Legend placement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Legend {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Right, halfway up.
    MiddleRight,
    /// Bottom right.
    LowerRight,
}

/// Colours of successive series (colour-blind-safe set).
const COLORS: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
];

fn ensure_font() -> Result<(), RunError> {
    let ok = *REGISTERED.get_or_init(|| register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(RunError::invalid(
            "assets/fonts/DejaVuSans.ttf",
            "the embedded font could not be loaded",
        ))
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let pad = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    (lo, hi)
}

/// A caption size that fits the title in the 1000 px width (DejaVu Sans averages about 0.55
/// of its size per character).
fn title_size(title: &str) -> u32 {
    let chars = title.chars().count().max(1) as f64;
    (940.0 / (0.55 * chars)).clamp(12.0, 26.0) as u32
}

/// Renders `plot` to `dir/plot.file` (1000×600 px).
pub fn render(dir: &Path, plot: &Plot) -> Result<(), RunError> {
    ensure_font()?;
    let path = dir.join(&plot.file);
    let draw_err = |e: &dyn std::fmt::Display| RunError::invalid(plot.file.clone(), e);
    {
        let root = BitMapBackend::new(&path, (1000, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let (x0, x1) = range(
            plot.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let (y0, y1) = plot.y_range.unwrap_or_else(|| {
            let (lo, hi) = range(
                plot.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.1)),
            );
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        });
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, (FAMILY, title_size(&plot.title)))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(84)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| draw_err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style((FAMILY, 16))
            .axis_desc_style((FAMILY, 19))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| draw_err(&e))?;
        for (i, s) in plot.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let style = color.stroke_width(2);
            let points = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let legend = move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            };
            match s.line {
                Line::Solid => chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(|e| draw_err(&e))?
                    .label(&s.label)
                    .legend(legend),
                Line::Dashed => chart
                    .draw_series(DashedLineSeries::new(points, 10, 6, style))
                    .map_err(|e| draw_err(&e))?
                    .label(&s.label)
                    .legend(legend),
            };
        }
        chart
            .configure_series_labels()
            .position(match plot.legend {
                Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
                Legend::UpperRight => SeriesLabelPosition::UpperRight,
                Legend::MiddleRight => SeriesLabelPosition::MiddleRight,
                Legend::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .label_font((FAMILY, 17))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(|e| draw_err(&e))?;
        root.present().map_err(|e| draw_err(&e))?;
    }
    Ok(())
}

//! One x–y plot over plotters' chart layer: `ChartBuilder` (label areas, margins),
//! `configure_mesh` (grid, ticks, tick labels, axis labels), linear or logarithmic coordinates
//! (`log_scale`), `LineSeries` / `DashedLineSeries` / `Circle` series, and
//! `configure_series_labels` for the legend. The line chart draws one panel, the Bode chart two.
//!
//! plotters chooses neither tick values nor legend places the way a report needs, so this
//! module hands it both: the ticks from [`crate::axis`] (labels that never overlap, no binary
//! noise, engineering notation, typographic minus) through `with_key_points`, and the legend
//! corner that hides no data, found by testing the curves' pixels against the legend's box.

use std::ops::Range;

use plotters::chart::{ChartBuilder, ChartContext, SeriesAnno, SeriesLabelPosition};
use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::drawing::DrawingArea;
use plotters::element::{Circle, DashedPathElement, EmptyElement, PathElement, Rectangle};
use plotters::prelude::{DrawingBackend, IntoLogRange, LogCoord};
use plotters::series::{DashedLineSeries, LineSeries};
use plotters::style::{Color, RGBColor};

use crate::ReportError;
use crate::axis::{StepKind, Tick, Ticks, linear_ticks, log_ticks};
use crate::font::size;
use crate::render::{
    AXIS, Bounds, GRID_MAJOR, GRID_MINOR, LINE_WIDTH, Style, WHITE, clip_polylines, text_size,
};

/// Scale of the x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Evenly spaced values.
    #[default]
    Linear,
    /// Decades evenly spaced (points with x ≤ 0 are skipped).
    Log10,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line (a gap where a point is not finite).
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
    /// A dot at every point, no line.
    Markers,
}

/// A curve to draw, in data units.
pub(crate) struct Curve<'c> {
    /// The points (non-finite ones break the line).
    pub points: &'c [(f64, f64)],
    /// Line, dashes or markers.
    pub style: LineStyle,
    /// Its colour.
    pub colour: RGBColor,
    /// Its legend entry (`None`: not in the legend).
    pub name: Option<&'c str>,
}

/// The axes of a panel.
pub(crate) struct Axes<'a> {
    /// x range in data units (positive on a log axis).
    pub x: (f64, f64),
    /// Linear or log10 x.
    pub x_scale: Scale,
    /// y range.
    pub y: (f64, f64),
    /// Step sizes for the y ticks.
    pub y_kind: StepKind,
    /// x-axis label, if any.
    pub x_label: Option<&'a str>,
    /// y-axis label, if any.
    pub y_label: Option<&'a str>,
    /// Whether the x ticks carry labels (the upper panel of a Bode chart has none).
    pub x_tick_labels: bool,
}

impl Axes<'_> {
    /// x in the units the pixels are linear in (log10 on a log axis).
    fn x_linear(&self, x: f64) -> f64 {
        match self.x_scale {
            Scale::Linear => x,
            Scale::Log10 => x.log10(),
        }
    }

    fn x_linear_range(&self) -> (f64, f64) {
        (self.x_linear(self.x.0), self.x_linear(self.x.1))
    }
}

/// Where a panel's plot sits in its drawing area, and its ticks.
pub(crate) struct Layout {
    /// Left gap before the y label, backend pixels.
    margin_left: i32,
    /// Gap above the plot.
    margin_top: i32,
    /// Gap right of the plot (room for the last x tick label, and an outside legend).
    pub margin_right: i32,
    /// Height of the x tick-label area below the plot.
    x_area: i32,
    /// Width of the y tick-label area left of the plot.
    pub y_area: i32,
    /// The plot, in absolute backend pixels (left, top, right, bottom).
    pub plot: (i32, i32, i32, i32),
    /// x ticks (positions in data units).
    x_ticks: Ticks,
    /// y ticks.
    y_ticks: Ticks,
}

impl Layout {
    /// Pixel x of a data x.
    pub fn x_px(&self, axes: &Axes<'_>, x: f64) -> f64 {
        let (a, b) = axes.x_linear_range();
        let (l, _, r, _) = self.plot;
        f64::from(l) + (axes.x_linear(x) - a) / (b - a) * f64::from(r - l)
    }

    /// Pixel y of a data y.
    fn y_px(&self, axes: &Axes<'_>, y: f64) -> f64 {
        let (_, t, _, b) = self.plot;
        f64::from(b) - (y - axes.y.0) / (axes.y.1 - axes.y.0) * f64::from(b - t)
    }
}

/// Tick-mark length, backend pixels.
pub(crate) fn tick_len(style: &Style) -> i32 {
    style.em(6.0)
}

/// Widest tick label of `ticks`, backend pixels.
fn widest<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, style: &Style, ticks: &Ticks) -> i32 {
    let text = style.text(size::TICK);
    ticks
        .major
        .iter()
        .map(|t| text_size(area, &t.label, &text).0)
        .max()
        .unwrap_or(0)
}

/// Height of the x-axis area below the plot.
pub(crate) fn x_area_height(style: &Style, axes: &Axes<'_>) -> i32 {
    let ticks = if axes.x_tick_labels {
        2 * tick_len(style) + style.font_size(size::TICK).round() as i32
    } else {
        tick_len(style)
    };
    let label = if axes.x_label.is_some() {
        style.em(8.0) + style.font_size(size::LABEL).round() as i32
    } else {
        0
    };
    ticks + label
}

/// Gap below the x-axis label, backend pixels.
pub(crate) fn margin_bottom(style: &Style) -> i32 {
    style.em(8.0)
}

/// y ticks for a plot `height` backend pixels tall.
pub(crate) fn y_ticks_for(style: &Style, axes: &Axes<'_>, height: i32) -> Ticks {
    let max = ((f64::from(height) / (style.font_size(size::TICK) * 2.3)) as usize).clamp(3, 12);
    linear_ticks(axes.y.0, axes.y.1, max, axes.y_kind, &|_| true)
}

/// Width of the y-axis area for ticks `y_ticks`.
pub(crate) fn y_area_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    axes: &Axes<'_>,
    y_ticks: &Ticks,
) -> i32 {
    let label = if axes.y_label.is_some() {
        style.font_size(size::LABEL).round() as i32 + style.em(10.0)
    } else {
        0
    };
    label + widest(area, style, y_ticks) + 2 * tick_len(style)
}

/// Lays out a panel in `area`: `y_area` forces the y-axis width (to align stacked panels),
/// `reserve_right` keeps room right of the plot (an outside legend).
pub(crate) fn layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    axes: &Axes<'_>,
    y_area: Option<i32>,
    reserve_right: i32,
) -> Layout {
    let ((x0, y0), (x1, y1)) = {
        let r = area.get_pixel_range();
        ((r.0.start, r.1.start), (r.0.end, r.1.end))
    };
    let margin_left = style.em(12.0);
    let margin_top = style.em(2.0);
    let margin_right = style.em(24.0) + reserve_right;
    let x_area = x_area_height(style, axes);
    let bottom = y1 - margin_bottom(style) - x_area;
    let top = y0 + margin_top;
    let y_ticks = y_ticks_for(style, axes, bottom - top);
    let y_area = y_area.unwrap_or_else(|| y_area_width(area, style, axes, &y_ticks));
    let left = x0 + margin_left + y_area;
    let right = x1 - margin_right;
    let x_ticks = x_ticks_for(area, style, axes, right - left);
    Layout {
        margin_left,
        margin_top,
        margin_right,
        x_area,
        y_area,
        plot: (left, top, right, bottom),
        x_ticks,
        y_ticks,
    }
}

/// x ticks over `width` backend pixels whose labels do not overlap, in data units.
fn x_ticks_for<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    axes: &Axes<'_>,
    width: i32,
) -> Ticks {
    let text = style.text(size::TICK);
    let gap = f64::from(style.em(14.0));
    let (a, b) = axes.x_linear_range();
    let span = b - a;
    let fits = |ticks: &[Tick]| {
        ticks.windows(2).all(|w| {
            let d = (w[1].pos - w[0].pos) / span * f64::from(width);
            let half = f64::from(
                text_size(area, &w[0].label, &text).0 + text_size(area, &w[1].label, &text).0,
            ) / 2.0;
            d >= half + gap
        })
    };
    match axes.x_scale {
        Scale::Linear => {
            let max = ((f64::from(width) / f64::from(style.em(60.0))) as usize).clamp(3, 14);
            linear_ticks(a, b, max, StepKind::Decimal, &fits)
        }
        Scale::Log10 => {
            let ticks = log_ticks(a, b, &fits);
            let natural = |u: f64| 10f64.powf(u);
            Ticks {
                major: ticks
                    .major
                    .into_iter()
                    .map(|t| Tick {
                        pos: natural(t.pos),
                        label: t.label,
                    })
                    .collect(),
                minor: ticks.minor.into_iter().map(natural).collect(),
            }
        }
    }
}

/// The label of the tick at `value` (empty if `value` is no tick).
pub(crate) fn label_of(ticks: &Ticks, value: f64) -> String {
    ticks
        .major
        .iter()
        .find(|t| (t.pos - value).abs() <= 1e-9 * t.pos.abs().max(value.abs()).max(1e-300))
        .map_or_else(String::new, |t| t.label.clone())
}

/// Size of the legend box plotters draws for `names` (its own layout: text lines 1.25 font
/// heights apart, the sample area, a margin all round), backend pixels.
pub(crate) fn legend_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    names: &[&str],
) -> (i32, i32) {
    let text = style.text(size::LEGEND);
    let width = names
        .iter()
        .map(|n| text_size(area, n, &text).0)
        .max()
        .unwrap_or(0);
    let line = style.font_size(size::LEGEND);
    let height = line * (1.25 * (names.len().max(1) - 1) as f64 + 1.0);
    (
        width + legend_sample_area(style) + 2 * legend_margin(style),
        height.round() as i32 + 2 * legend_margin(style),
    )
}

fn legend_margin(style: &Style) -> i32 {
    style.em(9.0)
}

/// Width of the line sample and the gap before the name.
fn legend_sample_area(style: &Style) -> i32 {
    style.em(44.0)
}

/// The corners an automatic legend tries, in order of preference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

/// Corners tried by an automatic legend, in order of preference.
pub(crate) const AUTO_CORNERS: [Corner; 4] = [
    Corner::UpperRight,
    Corner::UpperLeft,
    Corner::LowerRight,
    Corner::LowerLeft,
];

/// The legend's box in `corner` of the plot, absolute backend pixels.
pub(crate) fn corner_box(
    style: &Style,
    layout: &Layout,
    (w, h): (i32, i32),
    corner: Corner,
) -> Bounds {
    let inset = style.em(8.0);
    let (l, t, r, b) = layout.plot;
    let (left, top) = match corner {
        Corner::UpperLeft => (l + inset, t + inset),
        Corner::LowerLeft => (l + inset, b - inset - h),
        Corner::LowerRight => (r - inset - w, b - inset - h),
        Corner::UpperRight => (r - inset - w, t + inset),
    };
    Bounds {
        x: (f64::from(left), f64::from(left + w)),
        y: (f64::from(top), f64::from(top + h)),
    }
}

/// Pixels along the curves, every few pixels (what a legend box must not cover).
pub(crate) fn curve_samples(
    axes: &Axes<'_>,
    layout: &Layout,
    curves: &[Curve<'_>],
) -> Vec<(f64, f64)> {
    let bounds = data_bounds(axes);
    let spacing = 3.0;
    let mut out = Vec::new();
    for c in curves {
        let (lines, dots) = clip_polylines(&linear_points(axes, c.points), &bounds);
        let px = |p: (f64, f64)| (pixel_x(axes, layout, p.0), layout.y_px(axes, p.1));
        for line in &lines {
            for w in line.windows(2) {
                let (a, b) = (px(w[0]), px(w[1]));
                let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                let n = (len / spacing).ceil().max(1.0) as usize;
                for k in 0..=n {
                    let t = k as f64 / n as f64;
                    out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                }
            }
        }
        out.extend(dots.into_iter().map(px));
        if c.style == LineStyle::Markers {
            out.extend(
                linear_points(axes, c.points)
                    .into_iter()
                    .filter(|p| bounds.contains(*p))
                    .map(px),
            );
        }
    }
    out
}

/// Pixel x of an x already in linear units.
fn pixel_x(axes: &Axes<'_>, layout: &Layout, u: f64) -> f64 {
    let (a, b) = axes.x_linear_range();
    let (l, _, r, _) = layout.plot;
    f64::from(l) + (u - a) / (b - a) * f64::from(r - l)
}

/// The data box in linear units.
fn data_bounds(axes: &Axes<'_>) -> Bounds {
    let (a, b) = axes.x_linear_range();
    Bounds {
        x: (a.min(b), a.max(b)),
        y: (axes.y.0.min(axes.y.1), axes.y.0.max(axes.y.1)),
    }
}

/// Points with x in linear units (non-positive x on a log axis become gaps).
fn linear_points(axes: &Axes<'_>, points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .map(|&(x, y)| {
            let u = match axes.x_scale {
                Scale::Linear => x,
                Scale::Log10 if x > 0.0 => x.log10(),
                Scale::Log10 => f64::NAN,
            };
            if u.is_finite() && y.is_finite() {
                (u, y)
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect()
}

/// How many of `samples` a box covers (with a clearance around it).
pub(crate) fn overlap(b: &Bounds, samples: &[(f64, f64)], clearance: f64) -> usize {
    let r = Bounds {
        x: (b.x.0 - clearance, b.x.1 + clearance),
        y: (b.y.0 - clearance, b.y.1 + clearance),
    };
    samples.iter().filter(|p| r.contains(**p)).count()
}

/// Where a panel's legend goes.
pub(crate) enum LegendSpot {
    /// No legend in this panel.
    None,
    /// Inside the plot, with its top-left corner here (absolute backend pixels).
    At(i32, i32),
}

/// A plotters coordinate whose mapping is plotters' own (`RangedCoordf64` or, on a log axis,
/// `LogCoord`) and whose key points are given ticks. plotters' `with_key_points` does the same
/// for the log axis, but on a linear `f64` axis it drops the label formatter
/// (`RangedCoordf64` formats through its own `ValueFormatter`, which the wrapper does not
/// forward), so one small type serves both.
pub(crate) struct TickedAxis {
    mapping: Mapping,
    major: Vec<f64>,
    minor: Vec<f64>,
}

enum Mapping {
    Linear(RangedCoordf64),
    Log(LogCoord<f64>),
}

impl TickedAxis {
    /// A linear axis over `range` with key points (tick marks, labels) at `points`.
    pub(crate) fn linear(range: (f64, f64), points: Vec<f64>) -> Self {
        Self {
            mapping: Mapping::Linear((range.0..range.1).into()),
            major: points,
            minor: Vec::new(),
        }
    }

    fn new(range: (f64, f64), scale: Scale, ticks: &Ticks) -> Self {
        let mapping = match scale {
            Scale::Linear => Mapping::Linear((range.0..range.1).into()),
            Scale::Log10 => Mapping::Log((range.0..range.1).log_scale().into()),
        };
        Self {
            mapping,
            major: ticks.major.iter().map(|t| t.pos).collect(),
            minor: ticks.minor.clone(),
        }
    }
}

impl Ranged for TickedAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        match &self.mapping {
            Mapping::Linear(c) => c.map(value, limit),
            Mapping::Log(c) => c.map(value, limit),
        }
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        match &self.mapping {
            Mapping::Linear(c) => c.range(),
            Mapping::Log(c) => c.range(),
        }
    }
}

/// Registers a series' legend entry: its name and a sample of its line style.
fn annotate<'a, DB: DrawingBackend + 'a>(
    anno: &mut SeriesAnno<'a, DB>,
    curve: &Curve<'_>,
    style: &Style,
) {
    anno.label(curve.name.unwrap_or_default());
    let stroke = style.stroke(curve.colour, LINE_WIDTH);
    let dot = style.fill(curve.colour);
    let sample = style.em(36.0);
    match curve.style {
        LineStyle::Solid => {
            anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + sample, y)], stroke));
        }
        LineStyle::Dashed => {
            let (on, off) = (style.px(9.0), style.px(5.0));
            anno.legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + sample, y)], on, off, stroke)
            });
        }
        LineStyle::Markers => {
            let r = style.em(4.0);
            anno.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Circle::new((sample / 5, 0), r, dot)
                    + Circle::new((sample / 2, 0), r, dot)
                    + Circle::new((4 * sample / 5, 0), r, dot)
            });
        }
    }
}

/// Draws a panel laid out by [`layout`]: grid, axes and labels, the curves, dashed vertical
/// `markers` (data x), the frame, and the legend if `legend` says where.
pub(crate) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    axes: &Axes<'_>,
    layout: &Layout,
    curves: &[Curve<'_>],
    markers: &[f64],
    legend: &LegendSpot,
) -> Result<(), ReportError> {
    let mut chart = ChartBuilder::on(area)
        .margin_left(layout.margin_left)
        .margin_top(layout.margin_top)
        .margin_right(layout.margin_right)
        .margin_bottom(margin_bottom(style))
        .x_label_area_size(layout.x_area)
        .y_label_area_size(layout.y_area)
        .build_cartesian_2d(
            TickedAxis::new(axes.x, axes.x_scale, &layout.x_ticks),
            TickedAxis::new(axes.y, Scale::Linear, &layout.y_ticks),
        )
        .map_err(ReportError::render)?;
    let x_label = |v: &f64| {
        if axes.x_tick_labels {
            label_of(&layout.x_ticks, *v)
        } else {
            String::new()
        }
    };
    let y_label = |v: &f64| label_of(&layout.y_ticks, *v);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .label_style(style.text(size::TICK))
        .axis_desc_style(style.text(size::LABEL))
        .bold_line_style(style.stroke(GRID_MAJOR, 1.0))
        .light_line_style(style.stroke(GRID_MINOR, 1.0))
        .axis_style(style.stroke(AXIS, 1.2))
        .set_all_tick_mark_size(tick_len(style));
    if let Some(label) = axes.x_label {
        mesh.x_desc(label);
    }
    if let Some(label) = axes.y_label {
        mesh.y_desc(label);
    }
    mesh.draw().map_err(ReportError::render)?;

    let (y_lo, y_hi) = axes.y;
    let marker_style = style.stroke(RGBColor(0x55, 0x55, 0x55), 1.5);
    for &m in markers {
        chart
            .draw_series(DashedLineSeries::new(
                [(m, y_lo), (m, y_hi)],
                style.px(7.0),
                style.px(5.0),
                marker_style,
            ))
            .map_err(ReportError::render)?;
    }

    let bounds = data_bounds(axes);
    let natural = |(u, y): (f64, f64)| match axes.x_scale {
        Scale::Linear => (u, y),
        Scale::Log10 => (10f64.powf(u), y),
    };
    for c in curves {
        let stroke = style.stroke(c.colour, LINE_WIDTH);
        let dot = style.fill(c.colour);
        if c.name.is_some() {
            let anno = chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(ReportError::render)?;
            annotate(anno, c, style);
        }
        let points = linear_points(axes, c.points);
        let radius = style.px(if c.style == LineStyle::Markers {
            3.5
        } else {
            3.0
        });
        if c.style == LineStyle::Markers {
            let inside: Vec<(f64, f64)> = points
                .into_iter()
                .filter(|p| p.0.is_finite() && bounds.contains(*p))
                .map(natural)
                .collect();
            chart
                .draw_series(inside.into_iter().map(|p| Circle::new(p, radius, dot)))
                .map_err(ReportError::render)?;
            continue;
        }
        let (lines, dots) = clip_polylines(&points, &bounds);
        for line in lines {
            let line: Vec<(f64, f64)> = line.into_iter().map(natural).collect();
            if c.style == LineStyle::Dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        line,
                        style.px(9.0),
                        style.px(5.0),
                        stroke,
                    ))
                    .map_err(ReportError::render)?;
            } else {
                chart
                    .draw_series(LineSeries::new(line, stroke))
                    .map_err(ReportError::render)?;
            }
        }
        chart
            .draw_series(
                dots.into_iter()
                    .map(natural)
                    .map(|p| Circle::new(p, radius, dot)),
            )
            .map_err(ReportError::render)?;
    }

    // The frame, drawn last so that it stays crisp over the data.
    let (x_lo, x_hi) = axes.x;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(x_lo, y_hi), (x_hi, y_lo)],
            style.stroke(AXIS, 1.2),
        )))
        .map_err(ReportError::render)?;

    if let LegendSpot::At(x, y) = *legend {
        let (px, py) = (layout.plot.0, layout.plot.1);
        draw_legend(&mut chart, style, (x - px, y - py))?;
    }
    Ok(())
}

/// Draws the series labels of `chart` with the legend's top-left corner at `corner` of its
/// plotting area.
fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    style: &Style,
    (x, y): (i32, i32),
) -> Result<(), ReportError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(x, y))
        .margin(legend_margin(style))
        .legend_area_size(legend_sample_area(style))
        .label_font(style.text(size::LEGEND))
        .background_style(WHITE.mix(0.92).filled())
        .border_style(style.stroke(RGBColor(0x99, 0x99, 0x99), 1.0))
        .draw()
        .map_err(ReportError::render)
}

/// Draws a legend alone (outside any plot) with its top-left corner at `(x, y)` of `area`,
/// by plotters' series labels on an empty chart.
pub(crate) fn draw_outside_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    style: &Style,
    curves: &[Curve<'_>],
    (x, y): (i32, i32),
) -> Result<(), ReportError> {
    let mut chart = ChartBuilder::on(area)
        .build_cartesian_2d(
            RangedCoordf64::from(0.0..1.0),
            RangedCoordf64::from(0.0..1.0),
        )
        .map_err(ReportError::render)?;
    let named: Vec<&Curve<'_>> = curves.iter().filter(|c| c.name.is_some()).collect();
    for c in &named {
        let anno = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(ReportError::render)?;
        annotate(anno, c, style);
    }
    draw_legend(&mut chart, style, (x, y))
}

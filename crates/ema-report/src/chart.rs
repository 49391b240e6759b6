//! Line charts: one or more series of (x, y) points on linear or logarithmic x.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;

use crate::ReportError;
use crate::axis::{StepKind, with_margin};
use crate::panel::{
    self, AUTO_CORNERS, Axes, Corner, Curve, LegendSpot, corner_box, curve_samples, legend_size,
    overlap,
};
use crate::render::{Figure, Style, draw_title, render_methods, series_colour};

// How a curve is drawn and how an axis is scaled are the panel's, which draws them; a chart
// names them through here.
pub use crate::panel::{LineStyle, Scale};

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPosition {
    /// Upper right inside the plot unless that hides data; then the first free corner among
    /// upper left, lower right, lower left; if every corner hides data, outside on the right.
    #[default]
    Auto,
    /// Inside the plot, upper right corner.
    UpperRight,
    /// Inside the plot, upper left corner.
    UpperLeft,
    /// Inside the plot, lower right corner.
    LowerRight,
    /// Inside the plot, lower left corner.
    LowerLeft,
    /// Right of the plot (the plot is narrowed to make room); never hides data.
    OutsideRight,
    /// No legend.
    Hidden,
}

/// One curve of a [`LineChart`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Name shown in the legend (an empty name leaves the series out of the legend).
    pub name: String,
    /// The points, in drawing order. Non-finite coordinates are skipped (a line is broken
    /// there).
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: LineStyle,
}

impl Series {
    /// A solid-line series.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: LineStyle::Solid,
        }
    }

    /// The same series with another style.
    #[must_use]
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }
}

/// A line chart (title, labelled axes with grid, one colour per series, legend).
///
/// Put units in the axis labels, e.g. `"Rod position (mm)"`.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title above the plot (wrapped if too long).
    pub title: String,
    /// x-axis label, with units.
    pub x_label: String,
    /// y-axis label, with units.
    pub y_label: String,
    /// The curves; colours follow the Okabe–Ito palette in this order.
    pub series: Vec<Series>,
    /// Linear or logarithmic x axis.
    pub x_scale: Scale,
    /// Fixed x range; `None` fits the finite data with a small margin (exact data range on a
    /// log axis).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the finite data inside the x range with a small margin.
    pub y_range: Option<(f64, f64)>,
    /// Width and height in pixels (text is sized for 900 × 540 and grows with larger sizes).
    pub size: (u32, u32),
    /// Legend placement.
    pub legend: LegendPosition,
}

impl Default for LineChart {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            series: Vec::new(),
            x_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            size: (900, 540),
            legend: LegendPosition::Auto,
        }
    }
}

impl LineChart {
    /// An empty 900 × 540 chart with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Adds a series (builder style).
    #[must_use]
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// Checks a user range; returns it in axis units.
pub(crate) fn axis_range(
    title: &str,
    axis: &str,
    range: (f64, f64),
    scale: Scale,
) -> Result<(f64, f64), ReportError> {
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(ReportError::invalid(
            title,
            format!("{axis} range ({lo}, {hi}) must be finite and increasing"),
        ));
    }
    match scale {
        Scale::Linear => Ok((lo, hi)),
        Scale::Log10 if lo > 0.0 => Ok((lo.log10(), hi.log10())),
        Scale::Log10 => Err(ReportError::invalid(
            title,
            format!("{axis} range ({lo}, {hi}) must be positive on a logarithmic axis"),
        )),
    }
}

/// Min and max of the finite values.
pub(crate) fn finite_extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })
}

/// (low, high) of an axis, in data units.
type Span = (f64, f64);

impl LineChart {
    /// The x and y ranges (x in data units, positive on a log axis), checked.
    fn ranges(&self) -> Result<(Span, Span), ReportError> {
        let usable = |&(x, y): &(f64, f64)| {
            x.is_finite() && y.is_finite() && (self.x_scale == Scale::Linear || x > 0.0)
        };
        let all = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| usable(p))
        };
        if all().next().is_none() {
            return Err(ReportError::EmptyChart {
                title: self.title.clone(),
            });
        }
        let x = match self.x_range {
            Some(r) => {
                axis_range(&self.title, "x", r, self.x_scale)?;
                r
            }
            None => {
                let (a, b) = finite_extent(all().map(|p| p.0)).unwrap_or((0.0, 1.0));
                match self.x_scale {
                    Scale::Linear => with_margin(a, b, 0.02),
                    Scale::Log10 if b > a => (a, b),
                    Scale::Log10 => (a / 10f64.sqrt(), b * 10f64.sqrt()),
                }
            }
        };
        let y = match self.y_range {
            Some(r) => axis_range(&self.title, "y", r, Scale::Linear)?,
            None => {
                let inside = finite_extent(all().filter(|p| p.0 >= x.0 && p.0 <= x.1).map(|p| p.1));
                let (a, b) = inside
                    .or_else(|| finite_extent(all().map(|p| p.1)))
                    .unwrap_or((0.0, 1.0));
                with_margin(a, b, 0.05)
            }
        };
        Ok((x, y))
    }
}

render_methods!(LineChart);

impl Figure for LineChart {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), ReportError> {
        let (x, y) = self.ranges()?;
        let area = draw_title(root, style, &self.title)?;
        let axes = Axes {
            x,
            x_scale: self.x_scale,
            y,
            y_kind: StepKind::Decimal,
            x_label: (!self.x_label.is_empty()).then_some(self.x_label.as_str()),
            y_label: (!self.y_label.is_empty()).then_some(self.y_label.as_str()),
            x_tick_labels: true,
        };
        let curves: Vec<Curve<'_>> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| Curve {
                points: &s.points,
                style: s.style,
                colour: series_colour(i),
                name: (!s.name.trim().is_empty()).then_some(s.name.as_str()),
            })
            .collect();
        let names: Vec<&str> = curves.iter().filter_map(|c| c.name).collect();
        let legend_wh = (!names.is_empty() && self.legend != LegendPosition::Hidden)
            .then(|| legend_size(&area, style, &names));
        let layout = panel::layout(&area, style, &axes, None, 0);
        let corner = |c: Corner, wh| corner_box(style, &layout, wh, c);
        let spot = match (legend_wh, self.legend) {
            (None, _) => Some(LegendSpot::None),
            (Some(wh), LegendPosition::Auto) => {
                let samples = curve_samples(&axes, &layout, &curves);
                AUTO_CORNERS
                    .iter()
                    .map(|c| corner(*c, wh))
                    .find(|b| overlap(b, &samples, f64::from(style.px(4.0))) == 0)
                    .map(|b| LegendSpot::At(b.x.0 as i32, b.y.0 as i32))
            }
            (Some(wh), fixed) => {
                let c = match fixed {
                    LegendPosition::UpperLeft => Some(Corner::UpperLeft),
                    LegendPosition::LowerRight => Some(Corner::LowerRight),
                    LegendPosition::LowerLeft => Some(Corner::LowerLeft),
                    LegendPosition::OutsideRight => None,
                    _ => Some(Corner::UpperRight),
                };
                c.map(|c| {
                    let b = corner(c, wh);
                    LegendSpot::At(b.x.0 as i32, b.y.0 as i32)
                })
            }
        };
        let Some(spot) = spot else {
            // Outside on the right: the plot narrows, the legend goes in the strip.
            let reserve = legend_wh.map_or(0, |(w, _)| w + style.em(12.0));
            let layout = panel::layout(&area, style, &axes, None, reserve);
            panel::draw(
                &area,
                style,
                &axes,
                &layout,
                &curves,
                &[],
                &LegendSpot::None,
            )?;
            let (base_x, base_y) = area.get_base_pixel();
            let strip_left = layout.plot.2 + style.em(12.0) - base_x;
            let strip = area.margin(0, 0, strip_left, 0);
            return panel::draw_outside_legend(&strip, style, &curves, (0, layout.plot.1 - base_y));
        };
        panel::draw(&area, style, &axes, &layout, &curves, &[], &spot)
    }
}

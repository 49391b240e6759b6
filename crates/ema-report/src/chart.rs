//! Line charts: one or more series of (x, y) points on linear or logarithmic x.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::style::Color;

use crate::ReportError;
use crate::axis::{StepKind, Tick, Ticks, linear_ticks, log_ticks, with_margin};
use crate::canvas::{
    self, Canvas, Figure, FrameSpec, LINE_WIDTH, Mapping, Polyline, Rect, TextOpts, clip_polylines,
    dash_polyline, draw_axes, draw_grid, draw_title, max_label_width, sample_polyline,
    series_colour, x_axis_height, y_axis_width,
};
use crate::font::size;
use crate::legend::{AUTO_CORNERS, LegendEntry, corner_box, draw_legend, legend_size, overlap};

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

    /// Writes the chart as SVG to `svg_path` and as PNG to `png_path`, each atomically.
    ///
    /// # Errors
    /// [`ReportError::EmptyChart`] if no series has a finite point,
    /// [`ReportError::InvalidFigure`] for an unusable range or size, [`ReportError::Io`] if a
    /// file cannot be written. Nothing is written on a data error.
    pub fn render(&self, svg_path: &Path, png_path: &Path) -> Result<(), ReportError> {
        canvas::render_files(self, svg_path, png_path)
    }

    /// The chart as an SVG document (for inlining in HTML).
    ///
    /// # Errors
    /// As [`LineChart::render`], without the I/O errors.
    pub fn render_svg_string(&self) -> Result<String, ReportError> {
        canvas::render_svg_string(self)
    }

    /// Writes only the PNG, atomically.
    ///
    /// # Errors
    /// As [`LineChart::render`].
    pub fn render_png(&self, png_path: &Path) -> Result<(), ReportError> {
        canvas::write_png(self, png_path)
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

/// Ticks for an x axis spanning `range` (axis units) over `width` logical pixels, with labels
/// that do not overlap.
pub(crate) fn x_ticks<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    range: (f64, f64),
    scale: Scale,
    width: f64,
) -> Ticks {
    let opts = TextOpts::new(canvas.font(size::TICK));
    let gap = canvas.em(14.0);
    let span = range.1 - range.0;
    let fits = |ticks: &[Tick]| {
        ticks.windows(2).all(|w| {
            let d = (w[1].pos - w[0].pos) / span * width;
            let half = (canvas.text_size(&w[0].label, &opts).0
                + canvas.text_size(&w[1].label, &opts).0)
                / 2.0;
            d >= half + gap
        })
    };
    match scale {
        Scale::Linear => {
            let max = ((width / canvas.em(60.0)) as usize).clamp(3, 14);
            linear_ticks(range.0, range.1, max, StepKind::Decimal, &fits)
        }
        Scale::Log10 => log_ticks(range.0, range.1, &fits),
    }
}

/// Ticks for a y axis over `height` logical pixels.
pub(crate) fn y_ticks<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    range: (f64, f64),
    kind: StepKind,
    height: f64,
) -> Ticks {
    let max = ((height / (canvas.font(size::TICK) * 2.3)) as usize).clamp(3, 12);
    linear_ticks(range.0, range.1, max, kind, &|_| true)
}

/// Series in axis units, with their styles.
struct Prepared<'c> {
    entries: Vec<LegendEntry<'c>>,
    curves: Vec<(Polyline, LineStyle, plotters::style::RGBColor)>,
    x: (f64, f64),
    y: (f64, f64),
}

impl LineChart {
    fn prepare(&self) -> Result<Prepared<'_>, ReportError> {
        let curves: Vec<_> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .map(|&(x, y)| {
                        let u = match self.x_scale {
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
                    .collect();
                (pts, s.style, series_colour(i))
            })
            .collect();
        let all = || {
            curves
                .iter()
                .flat_map(|c| c.0.iter())
                .filter(|p| p.0.is_finite())
        };
        if all().next().is_none() {
            return Err(ReportError::EmptyChart {
                title: self.title.clone(),
            });
        }
        let x = match self.x_range {
            Some(r) => axis_range(&self.title, "x", r, self.x_scale)?,
            None => {
                let (a, b) = finite_extent(all().map(|p| p.0)).unwrap_or((0.0, 1.0));
                match self.x_scale {
                    Scale::Linear => with_margin(a, b, 0.02),
                    Scale::Log10 if b > a => (a, b),
                    Scale::Log10 => (a - 0.5, b + 0.5),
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
        let entries = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.name.trim().is_empty())
            .map(|(i, s)| LegendEntry {
                name: s.name.as_str(),
                colour: series_colour(i),
                style: s.style,
            })
            .collect();
        Ok(Prepared {
            entries,
            curves,
            x,
            y,
        })
    }
}

/// Clipped pixel polylines, isolated points and marker points of one curve.
pub(crate) struct Traced {
    pub lines: Vec<Vec<(f64, f64)>>,
    pub dots: Vec<(f64, f64)>,
}

pub(crate) fn trace(points: &[(f64, f64)], m: &Mapping, style: LineStyle) -> Traced {
    let px: Vec<(f64, f64)> = points.iter().map(|&p| m.px(p)).collect();
    match style {
        LineStyle::Markers => Traced {
            lines: Vec::new(),
            dots: px.into_iter().filter(|p| m.rect.contains(*p)).collect(),
        },
        _ => {
            let (lines, dots) = clip_polylines(&px, &m.rect);
            Traced { lines, dots }
        }
    }
}

pub(crate) fn samples_of<'t>(traced: impl IntoIterator<Item = &'t Traced>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for t in traced {
        for l in &t.lines {
            sample_polyline(l, 3.0, &mut out);
        }
        out.extend_from_slice(&t.dots);
    }
    out
}

pub(crate) fn draw_traced<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    t: &Traced,
    style: LineStyle,
    colour: plotters::style::RGBColor,
) -> Result<(), ReportError> {
    let c = colour.mix(1.0);
    for line in &t.lines {
        if style == LineStyle::Dashed {
            for d in dash_polyline(line, 9.0, 5.0) {
                canvas.line(&d, c, LINE_WIDTH)?;
            }
        } else {
            canvas.line(line, c, LINE_WIDTH)?;
        }
    }
    let r = if style == LineStyle::Markers {
        3.5
    } else {
        3.0
    };
    for &p in &t.dots {
        canvas.dot(p, r, c)?;
    }
    Ok(())
}

impl Figure for LineChart {
    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, canvas: &Canvas<'_, DB>) -> Result<(), ReportError> {
        let p = self.prepare()?;
        let top = draw_title(canvas, &self.title)?;
        let legend_wh = if p.entries.is_empty() || self.legend == LegendPosition::Hidden {
            None
        } else {
            Some(legend_size(canvas, &p.entries))
        };
        let has_x = !self.x_label.is_empty();
        let has_y = !self.y_label.is_empty();
        let bottom = canvas.height - x_axis_height(canvas, true, has_x);
        let layout = |reserve_right: f64| {
            let y_t = y_ticks(canvas, p.y, StepKind::Decimal, bottom - top);
            let left = y_axis_width(canvas, max_label_width(canvas, &y_t), has_y);
            // Room for the last x tick label to overhang the plot.
            let right = canvas.width - canvas.em(24.0) - reserve_right;
            let x_t = x_ticks(canvas, p.x, self.x_scale, right - left);
            let m = Mapping {
                rect: Rect {
                    left,
                    top,
                    right,
                    bottom,
                },
                x: p.x,
                y: p.y,
            };
            (m, x_t, y_t)
        };
        let outside = |wh: (f64, f64)| wh.0 + canvas.em(12.0);
        let mut legend_box = None;
        let (mut m, mut x_t, mut y_t) = layout(0.0);
        let mut traced: Vec<Traced> = p.curves.iter().map(|c| trace(&c.0, &m, c.1)).collect();
        if let Some(wh) = legend_wh {
            let corner = match self.legend {
                LegendPosition::Auto => {
                    let samples = samples_of(&traced);
                    AUTO_CORNERS
                        .iter()
                        .copied()
                        .find(|c| overlap(&corner_box(canvas, &m.rect, wh, *c), &samples, 4.0) == 0)
                        .unwrap_or(LegendPosition::OutsideRight)
                }
                other => other,
            };
            if corner == LegendPosition::OutsideRight {
                (m, x_t, y_t) = layout(outside(wh));
                traced = p.curves.iter().map(|c| trace(&c.0, &m, c.1)).collect();
                let left = m.rect.right + canvas.em(12.0);
                legend_box = Some(Rect {
                    left,
                    top: m.rect.top,
                    right: left + wh.0,
                    bottom: m.rect.top + wh.1,
                });
            } else {
                legend_box = Some(corner_box(canvas, &m.rect, wh, corner));
            }
        }
        let spec = FrameSpec {
            x_ticks: &x_t,
            y_ticks: &y_t,
            x_label: has_x.then_some(self.x_label.as_str()),
            y_label: has_y.then_some(self.y_label.as_str()),
            x_tick_labels: true,
            y_axis_left: 0.0,
        };
        draw_grid(canvas, &m, &spec)?;
        for (t, c) in traced.iter().zip(&p.curves) {
            draw_traced(canvas, t, c.1, c.2)?;
        }
        draw_axes(canvas, &m, &spec)?;
        if let Some(b) = legend_box {
            draw_legend(canvas, &p.entries, &b)?;
        }
        Ok(())
    }
}

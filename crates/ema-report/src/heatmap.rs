//! Heat maps: a value per (x category, y category) cell, coloured on a colour-blind-safe
//! scale with a colour bar, optionally printed in each cell.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::style::{Color, RGBColor};

use crate::ReportError;
use crate::axis::{StepKind, format_fixed, format_significant, with_margin};
use crate::canvas::{
    self, AXIS, Align, Canvas, Figure, Rect, TEXT, TextOpts, draw_title, max_label_width,
};
use crate::chart::{finite_extent, y_ticks};
use crate::font::size;

/// How numbers printed in heat-map cells are formatted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ValueFormat {
    /// Three significant digits ([`ValueFormat::Significant`]`(3)`).
    #[default]
    Auto,
    /// A fixed number of decimals, e.g. `Fixed(1)` prints `12.3`.
    Fixed(usize),
    /// A number of significant digits; engineering notation (`1.50e6`) outside
    /// [0.001, 100 000).
    Significant(usize),
}

impl ValueFormat {
    /// Formats one value (`n/a` for NaN, a typographic minus sign for negatives).
    pub fn format(&self, value: f64) -> String {
        match *self {
            Self::Auto => format_significant(value, 3),
            Self::Fixed(d) => format_fixed(value, d),
            Self::Significant(n) => format_significant(value, n),
        }
    }
}

/// A heat map: `values[row][column]`, row `i` labelled `y_ticks[i]` (row 0 at the bottom, as
/// on a y axis), column `j` labelled `x_ticks[j]` (left to right).
///
/// Colours follow the viridis scale (perceptually uniform, readable by colour-blind readers
/// and in grey-scale print); non-finite values are drawn as grey `n/a` cells.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Title above the map.
    pub title: String,
    /// Label of the column variable, with units.
    pub x_label: String,
    /// Label of the row variable, with units.
    pub y_label: String,
    /// One label per column (or none at all).
    pub x_ticks: Vec<String>,
    /// One label per row (or none at all).
    pub y_ticks: Vec<String>,
    /// The values, `values[row y][column x]`; every row has the same length.
    pub values: Vec<Vec<f64>>,
    /// What the colour means, with units (label of the colour bar).
    pub value_label: String,
    /// Print each value in its cell.
    pub annotate: bool,
    /// Format of the printed values.
    pub value_format: ValueFormat,
    /// Fixed colour-scale range; `None` spans the finite values.
    pub value_range: Option<(f64, f64)>,
    /// Width and height in pixels.
    pub size: (u32, u32),
}

impl Default for HeatMap {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_ticks: Vec::new(),
            y_ticks: Vec::new(),
            values: Vec::new(),
            value_label: String::new(),
            annotate: true,
            value_format: ValueFormat::Auto,
            value_range: None,
            size: (900, 600),
        }
    }
}

impl HeatMap {
    /// Writes the map as SVG to `svg_path` and as PNG to `png_path`, each atomically.
    ///
    /// # Errors
    /// [`ReportError::EmptyChart`] without any cell, [`ReportError::InvalidFigure`] if the
    /// rows are ragged or the tick lists do not match the values, [`ReportError::Io`] if a file
    /// cannot be written.
    pub fn render(&self, svg_path: &Path, png_path: &Path) -> Result<(), ReportError> {
        canvas::render_files(self, svg_path, png_path)
    }

    /// The map as an SVG document.
    ///
    /// # Errors
    /// As [`HeatMap::render`], without the I/O errors.
    pub fn render_svg_string(&self) -> Result<String, ReportError> {
        canvas::render_svg_string(self)
    }

    /// Writes only the PNG, atomically.
    ///
    /// # Errors
    /// As [`HeatMap::render`].
    pub fn render_png(&self, png_path: &Path) -> Result<(), ReportError> {
        canvas::write_png(self, png_path)
    }

    fn shape(&self) -> Result<(usize, usize), ReportError> {
        let rows = self.values.len();
        let cols = self.values.first().map_or(0, Vec::len);
        if rows == 0 || cols == 0 {
            return Err(ReportError::EmptyChart {
                title: self.title.clone(),
            });
        }
        if let Some((i, r)) = self
            .values
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != cols)
        {
            return Err(ReportError::invalid(
                &self.title,
                format!("row {i} has {} values, row 0 has {cols}", r.len()),
            ));
        }
        if !self.x_ticks.is_empty() && self.x_ticks.len() != cols {
            return Err(ReportError::invalid(
                &self.title,
                format!("{} x tick labels for {cols} columns", self.x_ticks.len()),
            ));
        }
        if !self.y_ticks.is_empty() && self.y_ticks.len() != rows {
            return Err(ReportError::invalid(
                &self.title,
                format!("{} y tick labels for {rows} rows", self.y_ticks.len()),
            ));
        }
        Ok((rows, cols))
    }

    fn colour_range(&self) -> Result<(f64, f64), ReportError> {
        match self.value_range {
            Some(r) => crate::chart::axis_range(&self.title, "value", r, crate::Scale::Linear),
            None => {
                let (a, b) =
                    finite_extent(self.values.iter().flatten().copied()).unwrap_or((0.0, 1.0));
                Ok(if b > a {
                    (a, b)
                } else {
                    with_margin(a, b, 0.0)
                })
            }
        }
    }
}

/// viridis, sampled at 0, 0.1, ..., 1.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (0x44, 0x01, 0x54),
    (0x48, 0x24, 0x75),
    (0x41, 0x44, 0x87),
    (0x35, 0x5f, 0x8d),
    (0x2a, 0x78, 0x8e),
    (0x21, 0x91, 0x8c),
    (0x22, 0xa8, 0x84),
    (0x44, 0xbf, 0x70),
    (0x7a, 0xd1, 0x51),
    (0xbd, 0xdf, 0x26),
    (0xfd, 0xe7, 0x25),
];

/// The viridis colour at `t` in [0, 1] (clamped).
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Text colour readable on `bg`.
fn text_on(bg: RGBColor) -> RGBColor {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let lum = 0.2126 * lin(bg.0) + 0.7152 * lin(bg.1) + 0.0722 * lin(bg.2);
    if lum < 0.25 {
        RGBColor(0xff, 0xff, 0xff)
    } else {
        TEXT
    }
}

const NA_FILL: RGBColor = RGBColor(0xe4, 0xe4, 0xe4);

impl Figure for HeatMap {
    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, canvas: &Canvas<'_, DB>) -> Result<(), ReportError> {
        let (rows, cols) = self.shape()?;
        let (vmin, vmax) = self.colour_range()?;
        let top = draw_title(canvas, &self.title)?;
        let tick = TextOpts::new(canvas.font(size::TICK));
        let label = TextOpts::new(canvas.font(size::LABEL));
        let has_x = !self.x_label.is_empty();
        let has_y = !self.y_label.is_empty();
        let has_v = !self.value_label.is_empty();

        // Left: row labels.
        let y_lab_w = self
            .y_ticks
            .iter()
            .map(|t| canvas.text_size(t, &tick).0)
            .fold(0.0, f64::max);
        let left = canvas.em(12.0)
            + if has_y {
                label.size + canvas.em(10.0)
            } else {
                0.0
            }
            + y_lab_w
            + canvas.em(8.0);
        let x_lab_w = self
            .x_ticks
            .iter()
            .map(|t| canvas.text_size(t, &tick).0)
            .fold(0.0, f64::max);
        // Right: the colour bar, whose tick labels depend on its height; two passes.
        let bar_w = canvas.em(22.0);
        let layout = |bar_tick_w: f64| {
            let right_reserve = canvas.em(28.0)
                + bar_w
                + canvas.em(10.0)
                + bar_tick_w
                + if has_v {
                    canvas.em(12.0) + label.size
                } else {
                    0.0
                }
                + canvas.em(12.0);
            let right = canvas.width - right_reserve;
            let col_w = (right - left) / cols as f64;
            // Bottom: column labels, vertical if they do not fit side by side.
            let vertical_x = x_lab_w > col_w - canvas.em(8.0);
            let x_lab_h = if self.x_ticks.is_empty() {
                0.0
            } else if vertical_x {
                x_lab_w
            } else {
                tick.size
            };
            let bottom = canvas.height
                - canvas.em(8.0)
                - x_lab_h
                - if has_x {
                    canvas.em(10.0) + label.size
                } else {
                    0.0
                }
                - canvas.em(10.0);
            let plot = Rect {
                left,
                top,
                right,
                bottom,
            };
            let bar_ticks = y_ticks(canvas, (vmin, vmax), StepKind::Decimal, plot.height());
            (plot, col_w, vertical_x, x_lab_h, bar_ticks)
        };
        let first = layout(canvas.em(40.0));
        let (plot, col_w, vertical_x, x_lab_h, bar_ticks) =
            layout(max_label_width(canvas, &first.4));
        let row_h = plot.height() / rows as f64;

        // Cells.
        let span = vmax - vmin;
        for (i, row) in self.values.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let cell = Rect {
                    left: plot.left + col_w * j as f64,
                    right: plot.left + col_w * (j + 1) as f64,
                    top: plot.bottom - row_h * (i + 1) as f64,
                    bottom: plot.bottom - row_h * i as f64,
                };
                let fill = if v.is_finite() {
                    viridis((v - vmin) / span)
                } else {
                    NA_FILL
                };
                canvas.fill_rect(&cell, fill.mix(1.0))?;
                if self.annotate {
                    let text = self.value_format.format(v);
                    let mut opts =
                        TextOpts::new(canvas.font(size::ANNOTATION)).colour(if v.is_finite() {
                            text_on(fill)
                        } else {
                            RGBColor(0x66, 0x66, 0x66)
                        });
                    let avail_w = col_w - canvas.em(8.0);
                    let avail_h = row_h - canvas.em(4.0);
                    let w = canvas.text_size(&text, &opts).0;
                    let shrink = (avail_w / w.max(1e-9)).min(avail_h / opts.size).min(1.0);
                    opts.size *= shrink;
                    if opts.size >= canvas.font(size::MIN_ANNOTATION) {
                        let c = (
                            (cell.left + cell.right) / 2.0,
                            (cell.top + cell.bottom) / 2.0,
                        );
                        canvas.text(&text, c, &opts)?;
                    }
                }
            }
        }
        // Thin white separators between cells, and a frame.
        let sep = RGBColor(0xff, 0xff, 0xff).mix(1.0);
        for j in 1..cols {
            let x = plot.left + col_w * j as f64;
            canvas.line(&[(x, plot.top), (x, plot.bottom)], sep, 1.5)?;
        }
        for i in 1..rows {
            let y = plot.bottom - row_h * i as f64;
            canvas.line(&[(plot.left, y), (plot.right, y)], sep, 1.5)?;
        }
        canvas.stroke_rect(&plot, AXIS.mix(1.0), 1.0)?;

        // Row and column labels.
        for (i, t) in self.y_ticks.iter().enumerate() {
            let y = plot.bottom - row_h * (i as f64 + 0.5);
            canvas.text(
                t,
                (plot.left - canvas.em(8.0), y),
                &tick.align(Align::Right),
            )?;
        }
        for (j, t) in self.x_ticks.iter().enumerate() {
            let x = plot.left + col_w * (j as f64 + 0.5);
            if vertical_x {
                let w = canvas.text_size(t, &tick).0;
                let y = plot.bottom + canvas.em(8.0) + w / 2.0;
                canvas.text(t, (x, y), &tick.vertical())?;
            } else {
                canvas.text(
                    t,
                    (x, plot.bottom + canvas.em(8.0) + tick.size * 0.5),
                    &tick,
                )?;
            }
        }
        if has_x {
            let y = plot.bottom + canvas.em(8.0) + x_lab_h + canvas.em(10.0) + label.size * 0.5;
            canvas.text(&self.x_label, ((plot.left + plot.right) / 2.0, y), &label)?;
        }
        if has_y {
            let x = canvas.em(12.0) + label.size * 0.5;
            canvas.text(
                &self.y_label,
                (x, (plot.top + plot.bottom) / 2.0),
                &label.vertical(),
            )?;
        }

        // Colour bar.
        let bar = Rect {
            left: plot.right + canvas.em(28.0),
            right: plot.right + canvas.em(28.0) + bar_w,
            top: plot.top,
            bottom: plot.bottom,
        };
        let strips = 128;
        for k in 0..strips {
            let t0 = k as f64 / strips as f64;
            let t1 = (k + 1) as f64 / strips as f64;
            let strip = Rect {
                left: bar.left,
                right: bar.right,
                top: bar.bottom - t1 * bar.height() - 0.5,
                bottom: bar.bottom - t0 * bar.height(),
            };
            canvas.fill_rect(&strip, viridis((t0 + t1) / 2.0).mix(1.0))?;
        }
        canvas.stroke_rect(&bar, AXIS.mix(1.0), 1.0)?;
        let mut tick_w: f64 = 0.0;
        for t in &bar_ticks.major {
            let y = bar.bottom - (t.pos - vmin) / span * bar.height();
            if y < bar.top - 0.5 || y > bar.bottom + 0.5 {
                continue;
            }
            canvas.line(
                &[(bar.right, y), (bar.right + canvas.em(5.0), y)],
                AXIS.mix(1.0),
                1.2,
            )?;
            canvas.text(
                &t.label,
                (bar.right + canvas.em(9.0), y),
                &tick.align(Align::Left),
            )?;
            tick_w = tick_w.max(canvas.text_size(&t.label, &tick).0);
        }
        if has_v {
            let x = bar.right + canvas.em(10.0) + tick_w + canvas.em(12.0) + label.size * 0.5;
            canvas.text(
                &self.value_label,
                (x, (bar.top + bar.bottom) / 2.0),
                &label.vertical(),
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(0x44, 0x01, 0x54));
        assert_eq!(viridis(1.0), RGBColor(0xfd, 0xe7, 0x25));
        assert_eq!(viridis(f64::NAN), RGBColor(0x44, 0x01, 0x54));
    }

    #[test]
    fn value_formats() {
        assert_eq!(ValueFormat::Auto.format(41.234), "41.2");
        assert_eq!(ValueFormat::Fixed(1).format(41.375), "41.4");
        assert_eq!(ValueFormat::Fixed(0).format(-0.3), "0");
        assert_eq!(ValueFormat::Significant(2).format(1234.0), "1200");
        assert_eq!(ValueFormat::Auto.format(f64::NAN), "n/a");
    }
}

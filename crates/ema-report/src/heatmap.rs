//! Heat maps: a value per (x category, y category) cell, coloured on a colour-blind-safe
//! scale with a colour bar, optionally printed in each cell.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::chart::ChartBuilder;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::drawing::DrawingArea;
use plotters::element::{Rectangle, Text};
use plotters::series::LineSeries;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontTransform, RGBColor};

use crate::ReportError;
use crate::axis::{StepKind, Ticks, format_fixed, format_significant, linear_ticks, with_margin};
use crate::chart::finite_extent;
use crate::font::size;
use crate::panel::{TickedAxis, label_of, margin_bottom, tick_len};
use crate::render::{AXIS, Figure, Style, TEXT, WHITE, draw_title, render_methods, text_size};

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

/// The viridis colour (plotters' `ViridisRGB`) at `t` in [0, 1] (clamped; NaN at 0).
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    ViridisRGB::get_color(t)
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
    if lum < 0.25 { WHITE } else { TEXT }
}

const NA_FILL: RGBColor = RGBColor(0xe4, 0xe4, 0xe4);

/// The label of category `value` (a cell centre) among `labels`.
fn category(labels: &[String], value: f64) -> String {
    let i = value.floor();
    if i >= 0.0 {
        labels.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

render_methods!(HeatMap);

impl Figure for HeatMap {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), ReportError> {
        let (rows, cols) = self.shape()?;
        let (vmin, vmax) = self.colour_range()?;
        let area = draw_title(root, style, &self.title)?;
        let tick = style.text(size::TICK);
        let label_size = style.font_size(size::LABEL).round() as i32;
        let (has_x, has_y, has_v) = (
            !self.x_label.is_empty(),
            !self.y_label.is_empty(),
            !self.value_label.is_empty(),
        );
        let widest = |labels: &[String]| {
            labels
                .iter()
                .map(|t| text_size(&area, t, &tick).0)
                .max()
                .unwrap_or(0)
        };
        let (area_w, area_h) = area.dim_in_pixel();
        let (area_w, area_h) = (
            i32::try_from(area_w).unwrap_or(0),
            i32::try_from(area_h).unwrap_or(0),
        );
        let ticks_gap = 2 * tick_len(style);
        let margin_left = style.em(12.0);
        let margin_top = style.em(2.0);
        let y_area = if has_y {
            label_size + style.em(10.0)
        } else {
            0
        } + widest(&self.y_ticks)
            + ticks_gap;

        // The colour bar's ticks depend on its height, which depends on the column labels'
        // height, which depends on the column width, which depends on the bar's width: the
        // bar's tick labels are measured at a first estimate of the height.
        let bar_w = style.em(22.0);
        let bar_gap = style.em(28.0);
        let bar_ticks_for = |height: i32| -> Ticks {
            let max =
                ((f64::from(height) / (style.font_size(size::TICK) * 2.3)) as usize).clamp(3, 12);
            linear_ticks(vmin, vmax, max, StepKind::Decimal, &|_| true)
        };
        let widest_tick = |ticks: &Ticks| {
            ticks
                .major
                .iter()
                .map(|t| text_size(&area, &t.label, &tick).0)
                .max()
                .unwrap_or(0)
        };
        let bar_label_area = |ticks: &Ticks| {
            ticks_gap
                + widest_tick(ticks)
                + if has_v {
                    style.em(12.0) + label_size
                } else {
                    0
                }
        };
        let x_lab_w = widest(&self.x_ticks);
        let layout = |bar_ticks: &Ticks| {
            let margin_right = bar_gap + bar_w + bar_label_area(bar_ticks) + style.em(12.0);
            let plot_w = area_w - margin_left - y_area - margin_right;
            let col_w = plot_w / i32::try_from(cols).unwrap_or(1).max(1);
            let vertical_x = x_lab_w > col_w - style.em(8.0);
            let x_lab_h = if self.x_ticks.is_empty() {
                0
            } else if vertical_x {
                x_lab_w
            } else {
                style.font_size(size::TICK).round() as i32
            };
            let x_area = tick_len(style)
                + x_lab_h
                + if has_x {
                    style.em(10.0) + label_size
                } else {
                    0
                };
            (margin_right, vertical_x, x_area)
        };
        let estimate = bar_ticks_for(area_h - margin_top - style.em(60.0));
        let (_, _, x_area) = layout(&estimate);
        let bar_ticks = bar_ticks_for(area_h - margin_top - x_area);
        let (margin_right, vertical_x, x_area) = layout(&bar_ticks);

        let (cols_f, rows_f) = (cols as f64, rows as f64);
        let centres = |n: usize| (0..n).map(|i| i as f64 + 0.5).collect::<Vec<f64>>();
        let mut chart = ChartBuilder::on(&area)
            .margin_left(margin_left)
            .margin_top(margin_top)
            .margin_right(margin_right)
            .margin_bottom(margin_bottom(style))
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(
                TickedAxis::linear((0.0, cols_f), centres(cols)),
                TickedAxis::linear((0.0, rows_f), centres(rows)),
            )
            .map_err(ReportError::render)?;
        let x_label = |v: &f64| category(&self.x_ticks, *v);
        let y_label = |v: &f64| category(&self.y_ticks, *v);
        let x_tick_style = if vertical_x {
            tick.transform(FontTransform::Rotate270)
        } else {
            tick.clone()
        };
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .x_label_formatter(&x_label)
            .y_label_formatter(&y_label)
            .label_style(tick.clone())
            .x_label_style(x_tick_style)
            .axis_desc_style(style.text(size::LABEL))
            .axis_style(style.stroke(AXIS, 1.0))
            .set_all_tick_mark_size(tick_len(style) / 2);
        if has_x {
            mesh.x_desc(self.x_label.as_str());
        }
        if has_y {
            mesh.y_desc(self.y_label.as_str());
        }
        mesh.draw().map_err(ReportError::render)?;

        let span = vmax - vmin;
        let fill_of = |v: f64| {
            if v.is_finite() {
                viridis((v - vmin) / span)
            } else {
                NA_FILL
            }
        };
        let cells = self.values.iter().enumerate().flat_map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(move |(j, &v)| (i as f64, j as f64, v))
        });
        chart
            .draw_series(cells.clone().map(|(i, j, v)| {
                Rectangle::new([(j, i), (j + 1.0, i + 1.0)], style.fill(fill_of(v)))
            }))
            .map_err(ReportError::render)?;
        // Thin white separators between cells.
        let separator = style.stroke(WHITE, 1.5);
        for j in 1..cols {
            let x = j as f64;
            chart
                .draw_series(LineSeries::new([(x, 0.0), (x, rows_f)], separator))
                .map_err(ReportError::render)?;
        }
        for i in 1..rows {
            let y = i as f64;
            chart
                .draw_series(LineSeries::new([(0.0, y), (cols_f, y)], separator))
                .map_err(ReportError::render)?;
        }
        if self.annotate {
            let (l, t, r, b) = {
                let (x_px, y_px) = chart.plotting_area().get_pixel_range();
                (x_px.start, y_px.start, x_px.end, y_px.end)
            };
            let col_w = f64::from(r - l) / cols_f;
            let row_h = f64::from(b - t) / rows_f;
            for (i, j, v) in cells {
                let text = self.value_format.format(v);
                let colour = if v.is_finite() {
                    text_on(fill_of(v))
                } else {
                    RGBColor(0x66, 0x66, 0x66)
                };
                let nominal = size::ANNOTATION;
                let probe = style.text(nominal);
                let w = f64::from(text_size(&area, &text, &probe).0.max(1));
                let avail_w = col_w - f64::from(style.em(8.0));
                let avail_h = row_h - f64::from(style.em(4.0));
                let shrink = (avail_w / w)
                    .min(avail_h / style.font_size(nominal))
                    .min(1.0);
                if nominal * shrink < size::MIN_ANNOTATION {
                    continue;
                }
                let mut text_style = style
                    .text(nominal * shrink)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                text_style.color = colour.to_backend_color();
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (j + 0.5, i + 0.5),
                        text_style,
                    )))
                    .map_err(ReportError::render)?;
            }
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, rows_f), (cols_f, 0.0)],
                style.stroke(AXIS, 1.0),
            )))
            .map_err(ReportError::render)?;

        // The colour bar: a chart of its own right of the map, same height.
        let bar_left = area_w - margin_right + bar_gap;
        let bar_area = area.margin(0, 0, bar_left, 0);
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(margin_top)
            .margin_right(style.em(12.0))
            .margin_bottom(margin_bottom(style))
            .x_label_area_size(x_area)
            .right_y_label_area_size(bar_label_area(&bar_ticks))
            .build_cartesian_2d(
                RangedCoordf64::from(0.0..1.0),
                TickedAxis::linear(
                    (vmin, vmax),
                    bar_ticks.major.iter().map(|t| t.pos).collect(),
                ),
            )
            .map_err(ReportError::render)?;
        let bar_label = |v: &f64| label_of(&bar_ticks, *v);
        let mut mesh = bar.configure_mesh();
        mesh.disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&bar_label)
            .label_style(tick.clone())
            .axis_desc_style(style.text(size::LABEL))
            .axis_style(style.stroke(AXIS, 1.2))
            .set_all_tick_mark_size(style.em(5.0));
        mesh.draw().map_err(ReportError::render)?;
        let strips = 128;
        bar.draw_series((0..strips).map(|k| {
            let (t0, t1) = (k as f64 / strips as f64, (k + 1) as f64 / strips as f64);
            Rectangle::new(
                [(0.0, vmin + t1 * span), (1.0, vmin + t0 * span)],
                style.fill(viridis((t0 + t1) / 2.0)),
            )
        }))
        .map_err(ReportError::render)?;
        bar.draw_series(std::iter::once(Rectangle::new(
            [(0.0, vmax), (1.0, vmin)],
            style.stroke(AXIS, 1.0),
        )))
        .map_err(ReportError::render)?;
        if has_v {
            // Read bottom to top, as the map's y label; plotters' right-hand axis label reads
            // top to bottom.
            let (xs, ys) = bar.plotting_area().get_pixel_range();
            let (base_x, base_y) = area.get_base_pixel();
            let x = xs.end + ticks_gap + widest_tick(&bar_ticks) + style.em(12.0) + label_size / 2
                - base_x;
            let y = (ys.start + ys.end) / 2 - base_y;
            let text = style
                .text(size::LABEL)
                .transform(FontTransform::Rotate270)
                .pos(Pos::new(HPos::Center, VPos::Center));
            area.draw_text(&self.value_label, &text, (x, y))
                .map_err(ReportError::render)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_are_plotters_viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(254, 232, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
        assert_eq!(viridis(2.0), viridis(1.0));
    }

    #[test]
    fn value_formats() {
        assert_eq!(ValueFormat::Auto.format(41.234), "41.2");
        assert_eq!(ValueFormat::Fixed(1).format(41.375), "41.4");
        assert_eq!(ValueFormat::Fixed(0).format(-0.3), "0");
        assert_eq!(ValueFormat::Significant(2).format(1234.0), "1200");
        assert_eq!(ValueFormat::Auto.format(f64::NAN), "n/a");
    }

    #[test]
    fn categories_are_found_from_cell_centres() {
        let labels = ["a".to_owned(), "b".to_owned()];
        assert_eq!(category(&labels, 0.5), "a");
        assert_eq!(category(&labels, 1.5), "b");
        assert_eq!(category(&labels, 2.5), "");
        assert_eq!(category(&labels, -0.5), "");
    }
}

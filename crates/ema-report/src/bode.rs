//! Bode charts: magnitude (dB) above phase (degrees) on a shared logarithmic frequency axis.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, RGBColor};

use crate::ReportError;
use crate::axis::{StepKind, with_margin};
use crate::chart::{LegendPosition, LineStyle, Scale, finite_extent};
use crate::font::size;
use crate::panel::{
    self, AUTO_CORNERS, Axes, Corner, Curve, LegendSpot, corner_box, curve_samples, legend_size,
    margin_bottom, overlap, x_area_height, y_area_width, y_ticks_for,
};
use crate::render::{Figure, Style, draw_title, render_methods, series_colour, text_size};

/// One frequency response of a [`BodeChart`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodeSeries {
    /// Name shown in the legend (empty: not in the legend).
    pub name: String,
    /// Frequencies in Hz (points with a non-positive or non-finite frequency are skipped).
    pub freq_hz: Vec<f64>,
    /// Magnitude in dB at each frequency.
    pub magnitude_db: Vec<f64>,
    /// Phase in degrees at each frequency (plotted as given: unwrap it beforehand).
    pub phase_deg: Vec<f64>,
}

/// A Bode chart: magnitude above phase, shared log-frequency axis in Hz, optional vertical
/// markers (bandwidth, resonance, ...) labelled above the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeChart {
    /// Title above the chart.
    pub title: String,
    /// The responses; colours follow the Okabe–Ito palette in this order.
    pub series: Vec<BodeSeries>,
    /// Vertical marker lines at a frequency in Hz, with their label (e.g. `"−3 dB: 12.4 Hz"`).
    pub markers: Vec<(f64, String)>,
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// Legend placement (corners are tried in the magnitude panel, then the phase panel).
    pub legend: LegendPosition,
}

impl Default for BodeChart {
    fn default() -> Self {
        Self {
            title: String::new(),
            series: Vec::new(),
            markers: Vec::new(),
            size: (900, 720),
            legend: LegendPosition::Auto,
        }
    }
}

const MARKER: RGBColor = RGBColor(0x55, 0x55, 0x55);

type Curve2 = Vec<(f64, f64)>;

impl BodeChart {
    /// (magnitude, phase) curves as (frequency Hz, value), checked.
    fn curves(&self) -> Result<Vec<(Curve2, Curve2)>, ReportError> {
        self.series
            .iter()
            .map(|s| {
                let n = s.freq_hz.len();
                if s.magnitude_db.len() != n || s.phase_deg.len() != n {
                    return Err(ReportError::invalid(
                        &self.title,
                        format!(
                            "series \"{}\": {} frequencies, {} magnitudes, {} phases",
                            s.name,
                            n,
                            s.magnitude_db.len(),
                            s.phase_deg.len()
                        ),
                    ));
                }
                let pair = |values: &[f64]| -> Curve2 {
                    s.freq_hz
                        .iter()
                        .copied()
                        .zip(values.iter().copied())
                        .collect()
                };
                Ok((pair(&s.magnitude_db), pair(&s.phase_deg)))
            })
            .collect()
    }
}

/// Greedy rows for marker labels: each label goes in the first row where it overlaps none.
fn marker_rows(spans: &[(f64, f64)], gap: f64) -> Vec<usize> {
    let mut rows: Vec<Vec<(f64, f64)>> = Vec::new();
    spans
        .iter()
        .map(|&(a, b)| {
            let free = rows
                .iter()
                .position(|r| r.iter().all(|&(c, d)| b + gap <= c || d + gap <= a));
            let i = free.unwrap_or(rows.len());
            if i == rows.len() {
                rows.push(Vec::new());
            }
            rows[i].push((a, b));
            i
        })
        .collect()
}

render_methods!(BodeChart);

impl Figure for BodeChart {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), ReportError> {
        let curves = self.curves()?;
        let usable = |p: &&(f64, f64)| p.0 > 0.0 && p.0.is_finite() && p.1.is_finite();
        let all_mag = || curves.iter().flat_map(|c| c.0.iter()).filter(usable);
        let all_ph = || curves.iter().flat_map(|c| c.1.iter()).filter(usable);
        if all_mag().next().is_none() && all_ph().next().is_none() {
            return Err(ReportError::EmptyChart {
                title: self.title.clone(),
            });
        }
        let markers: Vec<(f64, &str)> = self
            .markers
            .iter()
            .filter(|(f, _)| *f > 0.0 && f.is_finite())
            .map(|(f, l)| (*f, l.as_str()))
            .collect();
        let x = {
            let (a, b) = finite_extent(
                all_mag()
                    .chain(all_ph())
                    .map(|p| p.0)
                    .chain(markers.iter().map(|m| m.0)),
            )
            .unwrap_or((1.0, 10.0));
            if b > a {
                (a, b)
            } else {
                (a / 10f64.sqrt(), b * 10f64.sqrt())
            }
        };
        let y_of = |values: &mut dyn Iterator<Item = &(f64, f64)>| {
            let (a, b) = finite_extent(values.map(|p| p.1)).unwrap_or((0.0, 1.0));
            with_margin(a, b, 0.06)
        };
        let mag_axes = Axes {
            x,
            x_scale: Scale::Log10,
            y: y_of(&mut all_mag()),
            y_kind: StepKind::Decimal,
            x_label: None,
            y_label: Some("Magnitude (dB)"),
            x_tick_labels: false,
        };
        let ph_axes = Axes {
            x,
            x_scale: Scale::Log10,
            y: y_of(&mut all_ph()),
            y_kind: StepKind::Degrees,
            x_label: Some("Frequency (Hz)"),
            y_label: Some("Phase (deg)"),
            x_tick_labels: true,
        };
        let names: Vec<Option<&str>> = self
            .series
            .iter()
            .map(|s| (!s.name.trim().is_empty()).then_some(s.name.as_str()))
            .collect();
        let make_curves = |pick: &dyn Fn(&(Curve2, Curve2)) -> &Curve2| -> Vec<Curve<'_>> {
            curves
                .iter()
                .enumerate()
                .map(|(i, c)| Curve {
                    points: pick(c),
                    style: LineStyle::Solid,
                    colour: series_colour(i),
                    name: names[i],
                })
                .collect()
        };
        let mag_curves = make_curves(&|c| &c.0);
        let ph_curves = make_curves(&|c| &c.1);
        let legend_names: Vec<&str> = names.iter().filter_map(|n| n.as_deref()).collect();
        let legend_wh =
            (!legend_names.is_empty() && self.legend != LegendPosition::Hidden).then(|| {
                let area = root;
                legend_size(area, style, &legend_names)
            });

        let area = draw_title(root, style, &self.title)?;
        let label_text = {
            let mut t = style
                .text(size::TICK)
                .pos(Pos::new(HPos::Center, VPos::Center));
            t.color = MARKER.to_backend_color();
            t
        };
        let label_widths: Vec<i32> = markers
            .iter()
            .map(|m| text_size(&area, m.1, &label_text).0)
            .collect();
        let row_height = (style.font_size(size::TICK) * 1.3).round() as i32;
        let gap = style.em(16.0);
        let (area_w, area_h) = area.dim_in_pixel();
        let (area_w, area_h) = (
            i32::try_from(area_w).unwrap_or(0),
            i32::try_from(area_h).unwrap_or(0),
        );
        let (base_x, base_y) = area.get_base_pixel();
        struct Stack<A> {
            mag_area: A,
            ph_area: A,
            mag: panel::Layout,
            ph: panel::Layout,
            label_x: Vec<f64>,
            label_rows: Vec<usize>,
        }
        // Marker labels sit in rows above the magnitude panel; their number depends on where
        // the labels land, which depends on the x mapping: lay out, count rows, lay out again.
        let stack = |rows: usize, reserve: i32| {
            let strip = if markers.is_empty() {
                0
            } else {
                i32::try_from(rows).unwrap_or(1) * row_height + style.em(4.0)
            };
            let (xa_mag, xa_ph) = (
                x_area_height(style, &mag_axes),
                x_area_height(style, &ph_axes),
            );
            let margins = 2 * (style.em(2.0) + margin_bottom(style));
            let plot_h = (area_h - strip - gap - margins - xa_mag - xa_ph) / 2;
            let mag_h = strip + style.em(2.0) + plot_h + xa_mag + margin_bottom(style);
            let (upper, lower) = area.split_vertically(mag_h);
            let mag_area = upper.margin(strip, 0, 0, 0);
            let ph_area = lower.margin(gap, 0, 0, 0);
            let y_area = y_area_width(
                &area,
                style,
                &mag_axes,
                &y_ticks_for(style, &mag_axes, plot_h),
            )
            .max(y_area_width(
                &area,
                style,
                &ph_axes,
                &y_ticks_for(style, &ph_axes, plot_h),
            ));
            let mag = panel::layout(&mag_area, style, &mag_axes, Some(y_area), reserve);
            let ph = panel::layout(&ph_area, style, &ph_axes, Some(y_area), reserve);
            let label_x: Vec<f64> = markers
                .iter()
                .zip(&label_widths)
                .map(|(m, w)| {
                    let half = f64::from(*w) / 2.0 + f64::from(style.em(4.0));
                    let lo = f64::from(base_x) + half;
                    let hi = f64::from(base_x + area_w) - half;
                    mag.x_px(&mag_axes, m.0).clamp(lo, hi.max(lo))
                })
                .collect();
            let spans: Vec<(f64, f64)> = label_x
                .iter()
                .zip(&label_widths)
                .map(|(c, w)| (c - f64::from(*w) / 2.0, c + f64::from(*w) / 2.0))
                .collect();
            let label_rows = marker_rows(&spans, f64::from(style.em(12.0)));
            Stack {
                mag_area,
                ph_area,
                mag,
                ph,
                label_x,
                label_rows,
            }
        };
        let settle = |reserve: i32| {
            let first = stack(1, reserve);
            let rows = first.label_rows.iter().map(|r| r + 1).max().unwrap_or(0);
            if rows > 1 {
                stack(rows, reserve)
            } else {
                first
            }
        };
        let mut s = settle(0);
        let mut spots = (LegendSpot::None, LegendSpot::None);
        let mut outside = None;
        if let Some(wh) = legend_wh {
            let clearance = f64::from(style.px(4.0));
            let free_corner = |axes: &Axes<'_>, layout: &panel::Layout, cs: &[Curve<'_>]| {
                let samples = curve_samples(axes, layout, cs);
                AUTO_CORNERS
                    .iter()
                    .map(|c| corner_box(style, layout, wh, *c))
                    .find(|b| overlap(b, &samples, clearance) == 0)
                    .map(|b| LegendSpot::At(b.x.0 as i32, b.y.0 as i32))
            };
            match self.legend {
                LegendPosition::Auto => {
                    if let Some(spot) = free_corner(&mag_axes, &s.mag, &mag_curves) {
                        spots.0 = spot;
                    } else if let Some(spot) = free_corner(&ph_axes, &s.ph, &ph_curves) {
                        spots.1 = spot;
                    } else {
                        outside = Some(wh);
                    }
                }
                LegendPosition::OutsideRight => outside = Some(wh),
                LegendPosition::Hidden => {}
                fixed => {
                    let corner = match fixed {
                        LegendPosition::UpperLeft => Corner::UpperLeft,
                        LegendPosition::LowerRight => Corner::LowerRight,
                        LegendPosition::LowerLeft => Corner::LowerLeft,
                        _ => Corner::UpperRight,
                    };
                    let b = corner_box(style, &s.mag, wh, corner);
                    spots.0 = LegendSpot::At(b.x.0 as i32, b.y.0 as i32);
                }
            }
            if let Some((w, _)) = outside {
                s = settle(w + style.em(12.0));
            }
        }
        let marker_x: Vec<f64> = markers
            .iter()
            .map(|m| m.0)
            .filter(|f| *f >= x.0 && *f <= x.1)
            .collect();
        panel::draw(
            &s.mag_area,
            style,
            &mag_axes,
            &s.mag,
            &mag_curves,
            &marker_x,
            &spots.0,
        )?;
        panel::draw(
            &s.ph_area, style, &ph_axes, &s.ph, &ph_curves, &marker_x, &spots.1,
        )?;
        let rows = s.label_rows.iter().map(|r| r + 1).max().unwrap_or(0);
        for (i, (_, text)) in markers.iter().enumerate() {
            let row = s.label_rows.get(i).copied().unwrap_or(0);
            let y = f64::from(s.mag.plot.1 - style.em(4.0))
                - (rows - row) as f64 * f64::from(row_height)
                + f64::from(row_height) / 2.0;
            let x = s.label_x.get(i).copied().unwrap_or(0.0);
            area.draw_text(
                text,
                &label_text,
                ((x.round() as i32) - base_x, (y.round() as i32) - base_y),
            )
            .map_err(ReportError::render)?;
        }
        if outside.is_some() {
            let strip_left = s.mag.plot.2 + style.em(12.0) - base_x;
            let strip = area.margin(0, 0, strip_left, 0);
            panel::draw_outside_legend(&strip, style, &mag_curves, (0, s.mag.plot.1 - base_y))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::marker_rows;

    #[test]
    fn overlapping_marker_labels_go_to_separate_rows() {
        assert_eq!(
            marker_rows(&[(0.0, 10.0), (5.0, 15.0), (20.0, 30.0)], 1.0),
            vec![0, 1, 0]
        );
    }
}

//! Bode charts: magnitude (dB) above phase (degrees) on a shared logarithmic frequency axis.

use std::path::Path;

use plotters::backend::DrawingBackend;
use plotters::style::{Color, RGBColor};

use crate::ReportError;
use crate::axis::{StepKind, with_margin};
use crate::canvas::{
    self, Canvas, Figure, FrameSpec, Mapping, Rect, TextOpts, dash_polyline, draw_axes, draw_grid,
    draw_title, max_label_width, series_colour, x_axis_height, y_axis_width,
};
use crate::chart::{
    LegendPosition, LineStyle, Scale, Traced, draw_traced, finite_extent, samples_of, trace,
    x_ticks, y_ticks,
};
use crate::font::size;
use crate::legend::{AUTO_CORNERS, LegendEntry, corner_box, draw_legend, legend_size, overlap};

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

impl BodeChart {
    /// Writes the chart as SVG to `svg_path` and as PNG to `png_path`, each atomically.
    ///
    /// # Errors
    /// [`ReportError::EmptyChart`] if no series has a point with a positive frequency,
    /// [`ReportError::InvalidFigure`] if a series' three vectors differ in length,
    /// [`ReportError::Io`] if a file cannot be written.
    pub fn render(&self, svg_path: &Path, png_path: &Path) -> Result<(), ReportError> {
        canvas::render_files(self, svg_path, png_path)
    }

    /// The chart as an SVG document.
    ///
    /// # Errors
    /// As [`BodeChart::render`], without the I/O errors.
    pub fn render_svg_string(&self) -> Result<String, ReportError> {
        canvas::render_svg_string(self)
    }

    /// Writes only the PNG, atomically.
    ///
    /// # Errors
    /// As [`BodeChart::render`].
    pub fn render_png(&self, png_path: &Path) -> Result<(), ReportError> {
        canvas::write_png(self, png_path)
    }
}

const MARKER: RGBColor = RGBColor(0x55, 0x55, 0x55);

type Curve = Vec<(f64, f64)>;

impl BodeChart {
    /// (magnitude, phase) curves in (log10 f, value) units.
    fn curves(&self) -> Result<Vec<(Curve, Curve)>, ReportError> {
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
                let point = |f: f64, v: f64| {
                    if f > 0.0 && f.is_finite() && v.is_finite() {
                        (f.log10(), v)
                    } else {
                        (f64::NAN, f64::NAN)
                    }
                };
                let mag = s
                    .freq_hz
                    .iter()
                    .zip(&s.magnitude_db)
                    .map(|(&f, &v)| point(f, v))
                    .collect();
                let ph = s
                    .freq_hz
                    .iter()
                    .zip(&s.phase_deg)
                    .map(|(&f, &v)| point(f, v))
                    .collect();
                Ok((mag, ph))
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

impl Figure for BodeChart {
    fn title(&self) -> &str {
        &self.title
    }

    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, canvas: &Canvas<'_, DB>) -> Result<(), ReportError> {
        let curves = self.curves()?;
        let all_mag = || {
            curves
                .iter()
                .flat_map(|c| c.0.iter())
                .filter(|p| p.0.is_finite())
        };
        let all_ph = || {
            curves
                .iter()
                .flat_map(|c| c.1.iter())
                .filter(|p| p.0.is_finite())
        };
        if all_mag().next().is_none() && all_ph().next().is_none() {
            return Err(ReportError::EmptyChart {
                title: self.title.clone(),
            });
        }
        let markers: Vec<(f64, &str)> = self
            .markers
            .iter()
            .filter(|(f, _)| *f > 0.0 && f.is_finite())
            .map(|(f, l)| (f.log10(), l.as_str()))
            .collect();
        let x = {
            let (a, b) = finite_extent(
                all_mag()
                    .chain(all_ph())
                    .map(|p| p.0)
                    .chain(markers.iter().map(|m| m.0)),
            )
            .unwrap_or((0.0, 1.0));
            if b > a { (a, b) } else { (a - 0.5, b + 0.5) }
        };
        let y_of = |pts: &mut dyn Iterator<Item = &(f64, f64)>| {
            let (a, b) = finite_extent(pts.map(|p| p.1)).unwrap_or((0.0, 1.0));
            with_margin(a, b, 0.06)
        };
        let y_mag = y_of(&mut all_mag());
        let y_ph = y_of(&mut all_ph());

        let top = draw_title(canvas, &self.title)?;
        // Marker labels in rows above the magnitude panel.
        let mopts = TextOpts::new(canvas.font(size::TICK));
        let mrow_h = mopts.size * 1.3;
        let widths: Vec<f64> = markers
            .iter()
            .map(|m| canvas.text_size(m.1, &mopts).0)
            .collect();

        let entries: Vec<LegendEntry<'_>> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.name.trim().is_empty())
            .map(|(i, s)| LegendEntry {
                name: s.name.as_str(),
                colour: series_colour(i),
                style: LineStyle::Solid,
            })
            .collect();
        let legend_wh = (!entries.is_empty() && self.legend != LegendPosition::Hidden)
            .then(|| legend_size(canvas, &entries));

        let bottom = canvas.height - x_axis_height(canvas, true, true);
        let gap = canvas.em(16.0);
        struct Layout {
            mag: Mapping,
            ph: Mapping,
            x_t: crate::axis::Ticks,
            mag_t: crate::axis::Ticks,
            ph_t: crate::axis::Ticks,
            label_rows: Vec<usize>,
            label_x: Vec<f64>,
        }
        let layout = |reserve_right: f64, top: f64| {
            // Marker label rows depend on the x mapping, which depends on the left margin,
            // which depends on the tick labels, which depend on the panel height: iterate once.
            let estimate = |rows: usize| {
                let strip = if markers.is_empty() {
                    0.0
                } else {
                    rows as f64 * mrow_h + canvas.em(4.0)
                };
                let panel_h = (bottom - top - strip - gap) / 2.0;
                let mag_t = y_ticks(canvas, y_mag, StepKind::Decimal, panel_h);
                let ph_t = y_ticks(canvas, y_ph, StepKind::Degrees, panel_h);
                let tick_w = max_label_width(canvas, &mag_t).max(max_label_width(canvas, &ph_t));
                let left = y_axis_width(canvas, tick_w, true);
                let right = canvas.width - canvas.em(24.0) - reserve_right;
                let map_x = |u: f64| left + (u - x.0) / (x.1 - x.0) * (right - left);
                let label_x: Vec<f64> = markers
                    .iter()
                    .zip(&widths)
                    .map(|(m, w)| {
                        map_x(m.0).clamp(
                            w / 2.0 + canvas.em(4.0),
                            canvas.width - w / 2.0 - canvas.em(4.0),
                        )
                    })
                    .collect();
                let spans: Vec<(f64, f64)> = label_x
                    .iter()
                    .zip(&widths)
                    .map(|(c, w)| (c - w / 2.0, c + w / 2.0))
                    .collect();
                let label_rows = marker_rows(&spans, canvas.em(12.0));
                let mag_top = top + strip;
                let mag = Mapping {
                    rect: Rect {
                        left,
                        right,
                        top: mag_top,
                        bottom: mag_top + panel_h,
                    },
                    x,
                    y: y_mag,
                };
                let ph = Mapping {
                    rect: Rect {
                        left,
                        right,
                        top: mag_top + panel_h + gap,
                        bottom,
                    },
                    x,
                    y: y_ph,
                };
                let x_t = x_ticks(canvas, x, Scale::Log10, right - left);
                Layout {
                    mag,
                    ph,
                    x_t,
                    mag_t,
                    ph_t,
                    label_rows,
                    label_x,
                }
            };
            let first = estimate(1);
            let rows = first.label_rows.iter().map(|r| r + 1).max().unwrap_or(0);
            if rows > 1 { estimate(rows) } else { first }
        };
        let trace_all = |l: &Layout| -> Vec<(Traced, Traced)> {
            curves
                .iter()
                .map(|c| {
                    (
                        trace(&c.0, &l.mag, LineStyle::Solid),
                        trace(&c.1, &l.ph, LineStyle::Solid),
                    )
                })
                .collect()
        };
        let mut l = layout(0.0, top);
        let mut traced = trace_all(&l);
        let mut legend_box = None;
        if let Some(wh) = legend_wh {
            let mag_samples = samples_of(traced.iter().map(|t| &t.0));
            let ph_samples = samples_of(traced.iter().map(|t| &t.1));
            let chosen = match self.legend {
                LegendPosition::Auto => {
                    let mut found = None;
                    'panels: for (m, s) in [(&l.mag, &mag_samples), (&l.ph, &ph_samples)] {
                        for c in AUTO_CORNERS {
                            let b = corner_box(canvas, &m.rect, wh, c);
                            if overlap(&b, s, 4.0) == 0 {
                                found = Some(b);
                                break 'panels;
                            }
                        }
                    }
                    found
                }
                LegendPosition::OutsideRight => None,
                corner => Some(corner_box(canvas, &l.mag.rect, wh, corner)),
            };
            legend_box = match chosen {
                Some(b) => Some(b),
                None => {
                    l = layout(wh.0 + canvas.em(12.0), top);
                    traced = trace_all(&l);
                    let left = l.mag.rect.right + canvas.em(12.0);
                    Some(Rect {
                        left,
                        right: left + wh.0,
                        top: l.mag.rect.top,
                        bottom: l.mag.rect.top + wh.1,
                    })
                }
            };
        }

        let mag_spec = FrameSpec {
            x_ticks: &l.x_t,
            y_ticks: &l.mag_t,
            x_label: None,
            y_label: Some("Magnitude (dB)"),
            x_tick_labels: false,
            y_axis_left: 0.0,
        };
        let ph_spec = FrameSpec {
            x_ticks: &l.x_t,
            y_ticks: &l.ph_t,
            x_label: Some("Frequency (Hz)"),
            y_label: Some("Phase (deg)"),
            x_tick_labels: true,
            y_axis_left: 0.0,
        };
        draw_grid(canvas, &l.mag, &mag_spec)?;
        draw_grid(canvas, &l.ph, &ph_spec)?;
        let marker_colour = MARKER.mix(1.0);
        for (u, _) in &markers {
            let px = l.mag.x_px(*u);
            for r in [&l.mag.rect, &l.ph.rect] {
                for d in dash_polyline(&[(px, r.top), (px, r.bottom)], 7.0, 5.0) {
                    canvas.line(&d, marker_colour, 1.5)?;
                }
            }
        }
        for (i, p) in traced.iter().enumerate() {
            draw_traced(canvas, &p.0, LineStyle::Solid, series_colour(i))?;
            draw_traced(canvas, &p.1, LineStyle::Solid, series_colour(i))?;
        }
        draw_axes(canvas, &l.mag, &mag_spec)?;
        draw_axes(canvas, &l.ph, &ph_spec)?;
        // Marker labels.
        let rows = l.label_rows.iter().map(|r| r + 1).max().unwrap_or(0);
        for (i, (_, text)) in markers.iter().enumerate() {
            let row = l.label_rows.get(i).copied().unwrap_or(0);
            let y = l.mag.rect.top - canvas.em(4.0) - (rows - row) as f64 * mrow_h + mrow_h / 2.0;
            let x = l.label_x.get(i).copied().unwrap_or(0.0);
            canvas.text(text, (x, y), &mopts.colour(MARKER))?;
        }
        if let Some(b) = legend_box {
            draw_legend(canvas, &entries, &b)?;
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

//! Legends: measuring, placing where they hide the least data, drawing.

use plotters::backend::DrawingBackend;
use plotters::style::{Color, RGBColor};

use crate::ReportError;
use crate::canvas::{Align, Canvas, LINE_WIDTH, Rect, TextOpts, dash_polyline};
use crate::chart::{LegendPosition, LineStyle};
use crate::font::size;

/// One legend line.
pub(crate) struct LegendEntry<'n> {
    pub name: &'n str,
    pub colour: RGBColor,
    pub style: LineStyle,
}

/// Width of the line sample drawn before each name.
fn sample_width<DB: DrawingBackend>(canvas: &Canvas<'_, DB>) -> f64 {
    canvas.em(36.0)
}

fn opts<DB: DrawingBackend>(canvas: &Canvas<'_, DB>) -> TextOpts {
    TextOpts::new(canvas.font(size::LEGEND)).align(Align::Left)
}

fn row_height<DB: DrawingBackend>(canvas: &Canvas<'_, DB>) -> f64 {
    canvas.font(size::LEGEND) * 1.35
}

fn padding<DB: DrawingBackend>(canvas: &Canvas<'_, DB>) -> f64 {
    canvas.em(9.0)
}

/// Size of the legend box in logical pixels.
pub(crate) fn legend_size<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    entries: &[LegendEntry<'_>],
) -> (f64, f64) {
    let o = opts(canvas);
    let text_w = entries
        .iter()
        .map(|e| canvas.text_size(e.name, &o).0)
        .fold(0.0, f64::max);
    let pad = padding(canvas);
    (
        pad * 2.0 + sample_width(canvas) + canvas.em(8.0) + text_w,
        pad * 2.0 + row_height(canvas) * entries.len() as f64 - canvas.em(2.0),
    )
}

/// The box of a legend of `size` in one corner of `plot`.
pub(crate) fn corner_box<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    plot: &Rect,
    (w, h): (f64, f64),
    corner: LegendPosition,
) -> Rect {
    let inset = canvas.em(8.0);
    let (left, top) = match corner {
        LegendPosition::UpperLeft => (plot.left + inset, plot.top + inset),
        LegendPosition::LowerLeft => (plot.left + inset, plot.bottom - inset - h),
        LegendPosition::LowerRight => (plot.right - inset - w, plot.bottom - inset - h),
        _ => (plot.right - inset - w, plot.top + inset),
    };
    Rect {
        left,
        top,
        right: left + w,
        bottom: top + h,
    }
}

/// Corners tried by [`LegendPosition::Auto`], in order of preference.
pub(crate) const AUTO_CORNERS: [LegendPosition; 4] = [
    LegendPosition::UpperRight,
    LegendPosition::UpperLeft,
    LegendPosition::LowerRight,
    LegendPosition::LowerLeft,
];

/// How many data samples a legend box would cover (with a small clearance around it).
pub(crate) fn overlap(b: &Rect, samples: &[(f64, f64)], clearance: f64) -> usize {
    let r = Rect {
        left: b.left - clearance,
        top: b.top - clearance,
        right: b.right + clearance,
        bottom: b.bottom + clearance,
    };
    samples.iter().filter(|p| r.contains(**p)).count()
}

/// Draws the legend box with its top-left corner at `b`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    entries: &[LegendEntry<'_>],
    b: &Rect,
) -> Result<(), ReportError> {
    canvas.fill_rect(b, RGBColor(0xff, 0xff, 0xff).mix(0.92))?;
    canvas.stroke_rect(b, RGBColor(0x99, 0x99, 0x99).mix(1.0), 1.0)?;
    let o = opts(canvas);
    let pad = padding(canvas);
    let sw = sample_width(canvas);
    let row = row_height(canvas);
    for (i, e) in entries.iter().enumerate() {
        let y = b.top + pad + row * (i as f64) + (row - canvas.em(2.0)) / 2.0;
        let x0 = b.left + pad;
        let colour = e.colour.mix(1.0);
        match e.style {
            LineStyle::Solid => canvas.line(&[(x0, y), (x0 + sw, y)], colour, LINE_WIDTH)?,
            LineStyle::Dashed => {
                for d in dash_polyline(&[(x0, y), (x0 + sw, y)], 9.0, 5.0) {
                    canvas.line(&d, colour, LINE_WIDTH)?;
                }
            }
            LineStyle::Markers => {
                for k in [0.2, 0.5, 0.8] {
                    canvas.dot((x0 + sw * k, y), canvas.em(4.0), colour)?;
                }
            }
        }
        canvas.text(e.name, (x0 + sw + canvas.em(8.0), y), &o)?;
    }
    Ok(())
}

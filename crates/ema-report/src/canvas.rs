//! Drawing primitives in logical pixels over any plotters backend, the SVG / PNG render
//! pipeline, and the pieces every figure shares (title, frame, legend, polylines).

use std::path::Path;

use plotters::backend::{BitMapBackend, DrawingBackend, RGBPixel, SVGBackend};
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::element::{Circle, PathElement, Rectangle};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    Color, FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor, RGBColor, ShapeStyle,
    TextStyle,
};

use crate::ReportError;
use crate::axis::Ticks;
use crate::font::{self, size};
use crate::output::{rename_into_place, temporary_sibling, write_file_atomically};

/// Supersampling factor of PNG output: drawn at this multiple of the size, then averaged down,
/// which anti-aliases lines (plotters' bitmap lines are not). Figures over
/// [`SUPERSAMPLE_MAX_PIXELS`] are drawn directly.
const PNG_SUPERSAMPLE: u32 = 2;

/// Largest figure (in pixels) that is supersampled.
const SUPERSAMPLE_MAX_PIXELS: u64 = 8_000_000;

/// SVG drawing units per pixel: plotters writes integer coordinates, so the SVG is drawn on a
/// finer grid and its `viewBox` scaled back to the requested size (quarter-pixel precision,
/// smooth curves when zoomed).
const SVG_UNITS_PER_PX: u32 = 4;

/// Width of data lines, in logical pixels.
pub(crate) const LINE_WIDTH: f64 = 2.0;

/// Largest accepted figure side, in pixels.
const MAX_SIDE: u32 = 10_000;

pub(crate) const TEXT: RGBColor = RGBColor(0x22, 0x22, 0x22);
pub(crate) const AXIS: RGBColor = RGBColor(0x44, 0x44, 0x44);
pub(crate) const GRID_MAJOR: RGBColor = RGBColor(0xcc, 0xcc, 0xcc);
pub(crate) const GRID_MINOR: RGBColor = RGBColor(0xe8, 0xe8, 0xe8);
pub(crate) const WHITE: RGBColor = RGBColor(0xff, 0xff, 0xff);

/// The Okabe–Ito colour-blind-safe palette, ordered for contrast on white (yellow last).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xb2), // blue
    RGBColor(0xd5, 0x5e, 0x00), // vermillion
    RGBColor(0x00, 0x9e, 0x73), // bluish green
    RGBColor(0xcc, 0x79, 0xa7), // reddish purple
    RGBColor(0xe6, 0x9f, 0x00), // orange
    RGBColor(0x56, 0xb4, 0xe9), // sky blue
    RGBColor(0x00, 0x00, 0x00), // black
    RGBColor(0xf0, 0xe4, 0x42), // yellow
];

/// The colour of the `i`-th series (cycles after 8).
pub(crate) fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A figure that can be drawn on a [`Canvas`].
pub(crate) trait Figure {
    /// Title, for error messages.
    fn title(&self) -> &str;
    /// Requested size in pixels.
    fn size(&self) -> (u32, u32);
    /// Checks the data and draws everything.
    fn draw<DB: DrawingBackend>(&self, canvas: &Canvas<'_, DB>) -> Result<(), ReportError>;
}

fn check_size(figure: &impl Figure) -> Result<(u32, u32), ReportError> {
    let (w, h) = figure.size();
    if w < 200 || h < 150 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(ReportError::invalid(
            figure.title(),
            format!("size {w}×{h} px is outside 200×150 ..= {MAX_SIDE}×{MAX_SIDE}"),
        ));
    }
    Ok((w, h))
}

/// Text scale for a figure of size `(w, h)`: 1 at the reference 900 × 540, growing for larger
/// figures (never shrinking, so text stays readable on small ones).
fn text_scale((w, h): (u32, u32)) -> f64 {
    (f64::from(w) / 900.0)
        .min(f64::from(h) / 540.0)
        .clamp(1.0, 4.0)
}

/// Renders a figure to an SVG document in memory.
pub(crate) fn render_svg_string(figure: &impl Figure) -> Result<String, ReportError> {
    font::register_bundled_fonts()?;
    let (w, h) = check_size(figure)?;
    let k = SVG_UNITS_PER_PX;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w * k, h * k)).into_drawing_area();
        root.fill(&WHITE).map_err(ReportError::render)?;
        let canvas = Canvas::new(&root, f64::from(k), text_scale((w, h)), false);
        figure.draw(&canvas)?;
        root.present().map_err(ReportError::render)?;
    }
    // Display size = the requested pixels; drawing units stay in the viewBox.
    let drawn = format!("<svg width=\"{}\" height=\"{}\"", w * k, h * k);
    let shown = format!("<svg width=\"{w}\" height=\"{h}\"");
    if !out.starts_with(&drawn) {
        return Err(ReportError::Render(
            "unexpected SVG header from plotters".to_owned(),
        ));
    }
    Ok(out.replacen(&drawn, &shown, 1))
}

/// Renders a figure to an RGB buffer of its size (supersampled, then averaged down).
pub(crate) fn render_rgb(figure: &impl Figure) -> Result<(u32, u32, Vec<u8>), ReportError> {
    font::register_bundled_fonts()?;
    let (w, h) = check_size(figure)?;
    let k = if u64::from(w) * u64::from(h) <= SUPERSAMPLE_MAX_PIXELS {
        PNG_SUPERSAMPLE
    } else {
        1
    };
    let (bw, bh) = (w * k, h * k);
    let mut big = vec![255u8; (bw as usize) * (bh as usize) * 3];
    {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut big, (bw, bh))
            .map_err(ReportError::render)?;
        let root = backend.into_drawing_area();
        root.fill(&WHITE).map_err(ReportError::render)?;
        let canvas = Canvas::new(&root, f64::from(k), text_scale((w, h)), true);
        figure.draw(&canvas)?;
        root.present().map_err(ReportError::render)?;
    }
    Ok((w, h, downsample(&big, w as usize, h as usize, k as usize)))
}

fn downsample(big: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let bw = w * k;
    let mut small = vec![0u8; w * h * 3];
    let n = (k * k) as u32;
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0u32;
                for dy in 0..k {
                    let row = (y * k + dy) * bw;
                    for dx in 0..k {
                        sum += u32::from(big[(row + x * k + dx) * 3 + c]);
                    }
                }
                small[(y * w + x) * 3 + c] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    small
}

/// Writes the PNG of a figure atomically: encoded by plotters' bitmap backend to a temporary
/// sibling `.png` file, then renamed into place.
pub(crate) fn write_png(figure: &impl Figure, png_path: &Path) -> Result<(), ReportError> {
    let (w, h, rgb) = render_rgb(figure)?;
    let tmp = temporary_sibling(png_path, "png")?;
    let result = encode_png(&tmp, (w, h), &rgb).and_then(|()| rename_into_place(&tmp, png_path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn encode_png(path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<(), ReportError> {
    let mut backend = BitMapBackend::new(path, (w, h));
    backend
        .blit_bitmap((0, 0), (w, h), rgb)
        .map_err(ReportError::render)?;
    backend.present().map_err(ReportError::render)
}

/// Renders a figure to both files (SVG first: nothing is written if the figure is invalid).
pub(crate) fn render_files(
    figure: &impl Figure,
    svg_path: &Path,
    png_path: &Path,
) -> Result<(), ReportError> {
    let svg = render_svg_string(figure)?;
    let (w, h, rgb) = render_rgb(figure)?;
    write_file_atomically(svg_path, svg.as_bytes())?;
    let tmp = temporary_sibling(png_path, "png")?;
    let result = encode_png(&tmp, (w, h), &rgb).and_then(|()| rename_into_place(&tmp, png_path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Points in logical pixels (or in axis units), in drawing order.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// An axis-aligned rectangle in logical pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

impl Rect {
    pub fn width(&self) -> f64 {
        self.right - self.left
    }
    pub fn height(&self) -> f64 {
        self.bottom - self.top
    }
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.left && x <= self.right && y >= self.top && y <= self.bottom
    }
}

/// Horizontal text alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    Left,
    Center,
    Right,
}

/// How a text is drawn.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TextOpts {
    pub size: f64,
    pub align: Align,
    pub bold: bool,
    /// Rotated 90° counter-clockwise (reads bottom to top), as y-axis labels.
    pub vertical: bool,
    pub colour: RGBColor,
}

impl TextOpts {
    pub fn new(size: f64) -> Self {
        Self {
            size,
            align: Align::Center,
            bold: false,
            vertical: false,
            colour: TEXT,
        }
    }
    pub fn align(mut self, align: Align) -> Self {
        self.align = align;
        self
    }
    pub fn bold(mut self) -> Self {
        self.bold = true;
        self
    }
    pub fn vertical(mut self) -> Self {
        self.vertical = true;
        self
    }
    pub fn colour(mut self, colour: RGBColor) -> Self {
        self.colour = colour;
        self
    }
}

/// A drawing surface in logical pixels (the figure's requested size), whatever the backend's
/// resolution.
pub(crate) struct Canvas<'a, DB: DrawingBackend> {
    area: &'a DrawingArea<DB, Shift>,
    /// Backend pixels per logical pixel.
    scale: f64,
    /// Multiplier of every text size (larger figures get larger text).
    pub text_scale: f64,
    /// plotters' `ab_glyph` renderer puts text about 0.2 × size too high in bitmaps; this
    /// moves it back so that PNG and SVG agree.
    bitmap_text_fix: bool,
    /// Logical width and height.
    pub width: f64,
    pub height: f64,
}

impl<'a, DB: DrawingBackend> Canvas<'a, DB> {
    fn new(
        area: &'a DrawingArea<DB, Shift>,
        scale: f64,
        text_scale: f64,
        bitmap_text_fix: bool,
    ) -> Self {
        let (w, h) = area.dim_in_pixel();
        Self {
            area,
            scale,
            text_scale,
            bitmap_text_fix,
            width: f64::from(w) / scale,
            height: f64::from(h) / scale,
        }
    }

    /// Logical length → backend pixels.
    fn px(&self, v: f64) -> i32 {
        (v * self.scale).round() as i32
    }

    fn pt(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (self.px(x), self.px(y))
    }

    fn stroke(&self, colour: RGBAColor, width: f64) -> ShapeStyle {
        ShapeStyle {
            color: colour,
            filled: false,
            stroke_width: ((width * self.scale).round() as u32).max(1),
        }
    }

    /// A font size in plotters' unit for a nominal size from [`font::size`].
    pub fn font(&self, nominal: f64) -> f64 {
        nominal * self.text_scale
    }

    /// A length that grows with the text (paddings, gaps), in logical pixels.
    pub fn em(&self, v: f64) -> f64 {
        v * self.text_scale
    }

    fn text_style(&self, opts: &TextOpts, align: Align) -> TextStyle<'static> {
        let style = if opts.bold {
            FontStyle::Bold
        } else {
            FontStyle::Normal
        };
        let mut desc = FontDesc::new(FontFamily::SansSerif, opts.size * self.scale, style);
        if opts.vertical {
            desc = desc.transform(FontTransform::Rotate270);
        }
        let h = match align {
            Align::Left => HPos::Left,
            Align::Center => HPos::Center,
            Align::Right => HPos::Right,
        };
        TextStyle {
            font: desc,
            color: opts.colour.to_backend_color(),
            pos: Pos::new(h, VPos::Center),
        }
    }

    /// Width and height of a text in logical pixels (height is the font size: ascender to
    /// descender), as laid out horizontally.
    pub fn text_size(&self, text: &str, opts: &TextOpts) -> (f64, f64) {
        let mut o = *opts;
        o.vertical = false;
        let w = self
            .area
            .estimate_text_size(text, &self.text_style(&o, Align::Left))
            .map(|(w, _)| f64::from(w) / self.scale)
            .unwrap_or(0.6 * opts.size * text.chars().count() as f64);
        (w, opts.size)
    }

    /// Draws a text whose vertical centre (or, rotated, horizontal centre) is at `pos`.
    pub fn text(&self, text: &str, pos: (f64, f64), opts: &TextOpts) -> Result<(), ReportError> {
        if text.is_empty() {
            return Ok(());
        }
        let (mut x, mut y) = pos;
        if self.bitmap_text_fix {
            let dy = 0.2 * opts.size;
            if opts.vertical {
                x += dy;
            } else {
                y += dy;
            }
        }
        let style = self.text_style(opts, opts.align);
        self.area
            .draw_text(text, &style, self.pt((x, y)))
            .map_err(ReportError::render)
    }

    /// A polyline.
    pub fn line(
        &self,
        points: &[(f64, f64)],
        colour: RGBAColor,
        width: f64,
    ) -> Result<(), ReportError> {
        if points.len() < 2 {
            return Ok(());
        }
        let pts: Vec<(i32, i32)> = points.iter().map(|&p| self.pt(p)).collect();
        self.area
            .draw(&PathElement::new(pts, self.stroke(colour, width)))
            .map_err(ReportError::render)
    }

    /// A filled rectangle.
    pub fn fill_rect(&self, r: &Rect, colour: RGBAColor) -> Result<(), ReportError> {
        let style = ShapeStyle {
            color: colour,
            filled: true,
            stroke_width: 0,
        };
        self.area
            .draw(&Rectangle::new(
                [self.pt((r.left, r.top)), self.pt((r.right, r.bottom))],
                style,
            ))
            .map_err(ReportError::render)
    }

    /// A rectangle outline.
    pub fn stroke_rect(&self, r: &Rect, colour: RGBAColor, width: f64) -> Result<(), ReportError> {
        self.line(
            &[
                (r.left, r.top),
                (r.right, r.top),
                (r.right, r.bottom),
                (r.left, r.bottom),
                (r.left, r.top),
            ],
            colour,
            width,
        )
    }

    /// A filled circle.
    pub fn dot(
        &self,
        centre: (f64, f64),
        radius: f64,
        colour: RGBAColor,
    ) -> Result<(), ReportError> {
        let style = ShapeStyle {
            color: colour,
            filled: true,
            stroke_width: 1,
        };
        let r = ((radius * self.scale).round() as u32).max(1);
        self.area
            .draw(&Circle::new(self.pt(centre), r, style))
            .map_err(ReportError::render)
    }
}

/// Splits `text` into lines no wider than `max_width` (breaking at spaces).
pub(crate) fn wrap_text<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    text: &str,
    opts: &TextOpts,
    max_width: f64,
) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split_whitespace() {
        let candidate = if current.is_empty() {
            word.to_owned()
        } else {
            format!("{current} {word}")
        };
        if current.is_empty() || canvas.text_size(&candidate, opts).0 <= max_width {
            current = candidate;
        } else {
            lines.push(std::mem::take(&mut current));
            current = word.to_owned();
        }
    }
    if !current.is_empty() {
        lines.push(current);
    }
    lines
}

/// Draws the (wrapped, bold, centred) title at the top; returns the y where content may start.
pub(crate) fn draw_title<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    title: &str,
) -> Result<f64, ReportError> {
    let opts = TextOpts::new(canvas.font(size::TITLE)).bold();
    let top = canvas.em(10.0);
    if title.trim().is_empty() {
        return Ok(top);
    }
    let lines = wrap_text(canvas, title, &opts, canvas.width - canvas.em(40.0));
    let line_height = opts.size * 1.15;
    let mut y = top + opts.size * 0.5;
    for line in &lines {
        canvas.text(line, (canvas.width / 2.0, y), &opts)?;
        y += line_height;
    }
    Ok(top + line_height * lines.len() as f64 + canvas.em(10.0))
}

/// Maps axis units to logical pixels inside a plot rectangle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mapping {
    pub rect: Rect,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Mapping {
    pub fn px(&self, (u, v): (f64, f64)) -> (f64, f64) {
        (self.x_px(u), self.y_px(v))
    }
    pub fn x_px(&self, u: f64) -> f64 {
        self.rect.left + (u - self.x.0) / (self.x.1 - self.x.0) * self.rect.width()
    }
    pub fn y_px(&self, v: f64) -> f64 {
        self.rect.bottom - (v - self.y.0) / (self.y.1 - self.y.0) * self.rect.height()
    }
}

/// Widest tick label, in logical pixels.
pub(crate) fn max_label_width<DB: DrawingBackend>(canvas: &Canvas<'_, DB>, ticks: &Ticks) -> f64 {
    let opts = TextOpts::new(canvas.font(size::TICK));
    ticks
        .major
        .iter()
        .map(|t| canvas.text_size(&t.label, &opts).0)
        .fold(0.0, f64::max)
}

/// Space a y axis needs left of the plot: y label (rotated), gap, tick labels, tick marks.
pub(crate) fn y_axis_width<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    tick_label_width: f64,
    has_label: bool,
) -> f64 {
    let label = if has_label {
        canvas.font(size::LABEL) + canvas.em(10.0)
    } else {
        0.0
    };
    canvas.em(12.0) + label + tick_label_width + canvas.em(10.0)
}

/// Space an x axis needs below the plot: tick marks, tick labels, gap, x label.
pub(crate) fn x_axis_height<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    tick_labels: bool,
    has_label: bool,
) -> f64 {
    let ticks = if tick_labels {
        canvas.em(8.0) + canvas.font(size::TICK)
    } else {
        0.0
    };
    let label = if has_label {
        canvas.em(8.0) + canvas.font(size::LABEL)
    } else {
        0.0
    };
    ticks + label + canvas.em(10.0)
}

/// What to draw around a plot rectangle.
pub(crate) struct FrameSpec<'t> {
    pub x_ticks: &'t Ticks,
    pub y_ticks: &'t Ticks,
    pub x_label: Option<&'t str>,
    pub y_label: Option<&'t str>,
    pub x_tick_labels: bool,
    /// Left edge available for the y label (the label is centred in the y-axis space).
    pub y_axis_left: f64,
}

/// Grid lines (minor, then major), the plot border, tick marks, tick labels and axis labels.
pub(crate) fn draw_grid<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    m: &Mapping,
    spec: &FrameSpec<'_>,
) -> Result<(), ReportError> {
    let r = m.rect;
    let inside_x = |u: f64| {
        let x = m.x_px(u);
        x >= r.left - 0.5 && x <= r.right + 0.5
    };
    let inside_y = |v: f64| {
        let y = m.y_px(v);
        y >= r.top - 0.5 && y <= r.bottom + 0.5
    };
    let minor = GRID_MINOR.mix(1.0);
    let major = GRID_MAJOR.mix(1.0);
    for &u in spec.x_ticks.minor.iter().filter(|u| inside_x(**u)) {
        let x = m.x_px(u);
        canvas.line(&[(x, r.top), (x, r.bottom)], minor, 1.0)?;
    }
    for &v in spec.y_ticks.minor.iter().filter(|v| inside_y(**v)) {
        let y = m.y_px(v);
        canvas.line(&[(r.left, y), (r.right, y)], minor, 1.0)?;
    }
    for t in spec.x_ticks.major.iter().filter(|t| inside_x(t.pos)) {
        let x = m.x_px(t.pos);
        canvas.line(&[(x, r.top), (x, r.bottom)], major, 1.0)?;
    }
    for t in spec.y_ticks.major.iter().filter(|t| inside_y(t.pos)) {
        let y = m.y_px(t.pos);
        canvas.line(&[(r.left, y), (r.right, y)], major, 1.0)?;
    }
    Ok(())
}

/// The border, ticks and labels (drawn after the data so that the border stays crisp).
pub(crate) fn draw_axes<DB: DrawingBackend>(
    canvas: &Canvas<'_, DB>,
    m: &Mapping,
    spec: &FrameSpec<'_>,
) -> Result<(), ReportError> {
    let r = m.rect;
    let axis = AXIS.mix(1.0);
    canvas.stroke_rect(&r, axis, 1.2)?;
    let tick_len = canvas.em(6.0);
    let tick_opts = TextOpts::new(canvas.font(size::TICK));
    for t in &spec.x_ticks.major {
        let x = m.x_px(t.pos);
        if x < r.left - 0.5 || x > r.right + 0.5 {
            continue;
        }
        canvas.line(&[(x, r.bottom), (x, r.bottom + tick_len)], axis, 1.2)?;
        if spec.x_tick_labels {
            let y = r.bottom + tick_len + canvas.em(2.0) + tick_opts.size * 0.5;
            canvas.text(&t.label, (x, y), &tick_opts)?;
        }
    }
    let mut tick_label_width: f64 = 0.0;
    for t in &spec.y_ticks.major {
        let y = m.y_px(t.pos);
        if y < r.top - 0.5 || y > r.bottom + 0.5 {
            continue;
        }
        canvas.line(&[(r.left - tick_len, y), (r.left, y)], axis, 1.2)?;
        let x = r.left - tick_len - canvas.em(4.0);
        canvas.text(&t.label, (x, y), &tick_opts.align(Align::Right))?;
        tick_label_width = tick_label_width.max(canvas.text_size(&t.label, &tick_opts).0);
    }
    let label_opts = TextOpts::new(canvas.font(size::LABEL));
    if let Some(label) = spec.x_label {
        let y = r.bottom
            + tick_len
            + if spec.x_tick_labels {
                canvas.em(10.0) + tick_opts.size
            } else {
                canvas.em(4.0)
            }
            + label_opts.size * 0.5;
        canvas.text(label, ((r.left + r.right) / 2.0, y), &label_opts)?;
    }
    if let Some(label) = spec.y_label {
        let x = spec.y_axis_left + canvas.em(12.0) + label_opts.size * 0.5;
        canvas.text(label, (x, (r.top + r.bottom) / 2.0), &label_opts.vertical())?;
    }
    Ok(())
}

/// Clips the segment `a`–`b` to `r` (Liang–Barsky); `None` if it lies outside.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.left),
        (dx, r.right - a.0),
        (-dy, a.1 - r.top),
        (dy, r.bottom - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Turns points in pixel space (non-finite ones breaking the line) into polylines clipped to
/// `r`; isolated finite points inside `r` are returned separately.
pub(crate) fn clip_polylines(points: &[(f64, f64)], r: &Rect) -> (Vec<Polyline>, Polyline) {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut lines: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut isolated = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let flush = |current: &mut Vec<(f64, f64)>, lines: &mut Vec<Vec<(f64, f64)>>| {
        if current.len() >= 2 {
            lines.push(std::mem::take(current));
        } else {
            current.clear();
        }
    };
    for (i, p) in points.iter().enumerate() {
        if !finite(p) {
            flush(&mut current, &mut lines);
            continue;
        }
        let prev_finite = i > 0 && finite(&points[i - 1]);
        let next_finite = points.get(i + 1).is_some_and(finite);
        if !prev_finite && !next_finite {
            if r.contains(*p) {
                isolated.push(*p);
            }
            continue;
        }
        if !prev_finite {
            continue;
        }
        let a = points[i - 1];
        match clip_segment(a, *p, r) {
            Some((ca, cb)) => {
                if current
                    .last()
                    .is_none_or(|l| (l.0 - ca.0).abs() > 1e-9 || (l.1 - ca.1).abs() > 1e-9)
                {
                    flush(&mut current, &mut lines);
                    current.push(ca);
                }
                current.push(cb);
                if cb != *p {
                    flush(&mut current, &mut lines);
                }
            }
            None => flush(&mut current, &mut lines),
        }
    }
    flush(&mut current, &mut lines);
    (lines, isolated)
}

/// Cuts a polyline into dashes of `on` then gaps of `off` logical pixels (phase continues
/// across vertices).
pub(crate) fn dash_polyline(line: &[(f64, f64)], on: f64, off: f64) -> Vec<Vec<(f64, f64)>> {
    let mut dashes = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut drawing = true;
    let mut left = on;
    for w in line.windows(2) {
        let (mut a, b) = (w[0], w[1]);
        let mut seg = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if drawing && current.is_empty() {
            current.push(a);
        }
        while seg > left {
            let t = left / seg;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if drawing {
                current.push(p);
                dashes.push(std::mem::take(&mut current));
            } else {
                current.push(p);
            }
            drawing = !drawing;
            seg -= left;
            left = if drawing { on } else { off };
            a = p;
            if !drawing {
                current.clear();
            }
        }
        left -= seg;
        if drawing {
            current.push(b);
        }
    }
    if drawing && current.len() >= 2 {
        dashes.push(current);
    }
    dashes
}

/// Points sampled every few pixels along polylines (for legend placement).
pub(crate) fn sample_polyline(line: &[(f64, f64)], spacing: f64, out: &mut Vec<(f64, f64)>) {
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let n = (len / spacing).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        }
    }
    if let Some(&last) = line.last() {
        out.push(last);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_inside_and_cuts_at_border() {
        let r = Rect {
            left: 0.0,
            top: 0.0,
            right: 10.0,
            bottom: 10.0,
        };
        let (lines, iso) = clip_polylines(&[(-5.0, 5.0), (5.0, 5.0), (15.0, 5.0)], &r);
        assert_eq!(lines, vec![vec![(0.0, 5.0), (5.0, 5.0), (10.0, 5.0)]]);
        assert!(iso.is_empty());
        let (lines, iso) =
            clip_polylines(&[(1.0, 1.0), (f64::NAN, 2.0), (3.0, 3.0), (4.0, 4.0)], &r);
        assert_eq!(lines, vec![vec![(3.0, 3.0), (4.0, 4.0)]]);
        assert_eq!(iso, vec![(1.0, 1.0)]);
    }

    #[test]
    fn dashes_alternate() {
        let d = dash_polyline(&[(0.0, 0.0), (25.0, 0.0)], 5.0, 5.0);
        assert_eq!(d.len(), 3);
        assert_eq!(d[0], vec![(0.0, 0.0), (5.0, 0.0)]);
        assert_eq!(d[1], vec![(10.0, 0.0), (15.0, 0.0)]);
    }
}

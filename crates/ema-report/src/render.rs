//! The render pipeline every figure shares (SVG and PNG over plotters' backends) and the few
//! drawing pieces plotters does not provide.
//!
//! What is here, and why plotters' own layer does not cover it:
//! - **Resolution.** plotters' backends take integer coordinates: the SVG is drawn on a grid
//!   [`SVG_UNITS_PER_PX`] times finer and its `viewBox` scaled back to the requested size, and
//!   the PNG is drawn at [`PNG_SUPERSAMPLE`] times its size and averaged down, because
//!   plotters' bitmap lines are not anti-aliased. Every length a figure gives plotters goes
//!   through [`Style`], which knows this factor.
//! - **Text placement.** plotters' bitmap text renderer (`ab_glyph`) places glyphs about
//!   0.2 × size higher than its SVG writer does; [`TextShift`] moves bitmap text back so that
//!   the PNG and the SVG agree.
//! - **Clipping.** plotters clamps a point outside the axis ranges onto the plot's border
//!   (`Rect::truncate`), which draws false lines along the border; [`clip_polylines`] cuts the
//!   segments at the border first.
//! - **Wrapped titles.** plotters' captions are one line.

use std::path::Path;

use plotters::backend::{BitMapBackend, DrawingBackend, RGBPixel, SVGBackend};
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{
    Color, FontDesc, FontFamily, FontStyle, FontTransform, RGBAColor, RGBColor, ShapeStyle,
    TextStyle,
};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::ReportError;
use crate::font::{self, size};
use crate::output::{write_file_atomically, write_through};
use image::ImageEncoder;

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
/// plotters' palettes (`Palette99`, the Material colours) are not colour-blind safe.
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

/// A figure's title (for error messages) and requested size in pixels, which
/// [`render_methods`] reads from its `title` and `size` fields.
pub(crate) trait Frame {
    /// Title and requested size in pixels.
    fn frame(&self) -> (&str, (u32, u32));
}

/// A figure drawn with plotters on a root drawing area.
pub(crate) trait Figure: Frame {
    /// Checks the data and draws everything on `root` (backend pixels, see [`Style`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        style: &Style,
    ) -> Result<(), ReportError>;
}

/// Lengths and text of one rendering: logical pixels (the figure's requested size) to backend
/// pixels, and text sizes that grow with large figures.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Style {
    /// Backend pixels per logical pixel.
    scale: f64,
    /// Multiplier of every text size and text-related gap (1 at 900 × 540).
    text_scale: f64,
}

impl Style {
    /// A logical length in backend pixels.
    pub fn px(&self, logical: f64) -> i32 {
        (logical * self.scale).round() as i32
    }

    /// A gap that grows with the text, in backend pixels.
    pub fn em(&self, logical: f64) -> i32 {
        self.px(logical * self.text_scale)
    }

    /// A nominal text size ([`font::size`]) in backend units.
    pub fn font_size(&self, nominal: f64) -> f64 {
        nominal * self.text_scale * self.scale
    }

    /// The bundled sans-serif at a nominal size.
    pub fn text(&self, nominal: f64) -> TextStyle<'static> {
        TextStyle {
            font: FontDesc::new(
                FontFamily::SansSerif,
                self.font_size(nominal),
                FontStyle::Normal,
            ),
            color: TEXT.to_backend_color(),
            pos: Pos::new(HPos::Left, VPos::Top),
        }
    }

    /// As [`Style::text`], bold.
    pub fn bold_text(&self, nominal: f64) -> TextStyle<'static> {
        let mut style = self.text(nominal);
        style.font = FontDesc::new(
            FontFamily::SansSerif,
            self.font_size(nominal),
            FontStyle::Bold,
        );
        style
    }

    /// A line of `width` logical pixels.
    pub fn stroke(&self, colour: impl Into<RGBAColor>, width: f64) -> ShapeStyle {
        ShapeStyle {
            color: colour.into(),
            filled: false,
            stroke_width: u32::try_from(self.px(width)).unwrap_or(1).max(1),
        }
    }

    /// A filled shape.
    pub fn fill(&self, colour: impl Into<RGBAColor>) -> ShapeStyle {
        ShapeStyle {
            color: colour.into(),
            filled: true,
            stroke_width: 0,
        }
    }
}

/// Width and height of `text` in backend pixels.
pub(crate) fn text_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
) -> (i32, i32) {
    let mut flat = style.clone();
    flat.font = flat.font.transform(FontTransform::None);
    area.estimate_text_size(text, &flat)
        .map_or((0, 0), |(w, h)| {
            (i32::try_from(w).unwrap_or(0), i32::try_from(h).unwrap_or(0))
        })
}

/// Splits `text` into lines no wider than `max_width` backend pixels (breaking at spaces).
pub(crate) fn wrap_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle<'_>,
    max_width: i32,
) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split_whitespace() {
        let candidate = if current.is_empty() {
            word.to_owned()
        } else {
            format!("{current} {word}")
        };
        if current.is_empty() || text_size(area, &candidate, style).0 <= max_width {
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

/// Draws the (wrapped, bold, centred) title at the top of `root`; returns the area below it.
pub(crate) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    style: &Style,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, ReportError> {
    let top = style.em(10.0);
    if title.trim().is_empty() {
        return Ok(root.split_vertically(top).1);
    }
    let text = style
        .bold_text(size::TITLE)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let (width, _) = root.dim_in_pixel();
    let width = i32::try_from(width).unwrap_or(i32::MAX);
    let lines = wrap_text(root, title, &text, width - style.em(40.0));
    let line_height = style.font_size(size::TITLE) * 1.15;
    let mut y = f64::from(top) + style.font_size(size::TITLE) * 0.5;
    for line in &lines {
        root.draw_text(line, &text, (width / 2, y.round() as i32))
            .map_err(ReportError::render)?;
        y += line_height;
    }
    let used = f64::from(top) + line_height * lines.len() as f64 + f64::from(style.em(10.0));
    Ok(root.split_vertically(used.round() as i32).1)
}

fn check_size(figure: &impl Figure) -> Result<(u32, u32), ReportError> {
    let (title, (w, h)) = figure.frame();
    if w < 200 || h < 150 || w > MAX_SIDE || h > MAX_SIDE {
        return Err(ReportError::invalid(
            title,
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

/// Draws a figure of `size` logical pixels on a white `root` of `scale` backend pixels per
/// logical pixel.
fn draw_figure<DB: DrawingBackend>(
    figure: &impl Figure,
    root: &DrawingArea<DB, Shift>,
    scale: u32,
    size: (u32, u32),
) -> Result<(), ReportError> {
    root.fill(&WHITE).map_err(ReportError::render)?;
    let style = Style {
        scale: f64::from(scale),
        text_scale: text_scale(size),
    };
    figure.draw(root, &style)?;
    root.present().map_err(ReportError::render)
}

/// The public render methods of a figure type (the same for every figure), and its
/// [`Frame`] from its fields `title: String` and `size: (u32, u32)`.
macro_rules! render_methods {
    ($figure:ty) => {
        impl $crate::render::Frame for $figure {
            fn frame(&self) -> (&str, (u32, u32)) {
                (&self.title, self.size)
            }
        }

        impl $figure {
            /// Writes the figure as SVG to `svg_path` and as PNG to `png_path`, each atomically
            /// (SVG first: nothing is written if the figure is invalid).
            ///
            /// # Errors
            /// [`ReportError::EmptyChart`] with nothing to plot, [`ReportError::InvalidFigure`]
            /// for inconsistent data, an unusable range or size (see the type's fields),
            /// [`ReportError::Io`] if a file cannot be written.
            pub fn render(&self, svg_path: &Path, png_path: &Path) -> Result<(), ReportError> {
                $crate::render::render_files(self, svg_path, png_path)
            }

            /// The figure as an SVG document (for inlining in HTML).
            ///
            /// # Errors
            /// As `render`, without the I/O errors.
            pub fn render_svg_string(&self) -> Result<String, ReportError> {
                $crate::render::render_svg_string(self)
            }

            /// Writes only the PNG, atomically.
            ///
            /// # Errors
            /// As `render`.
            pub fn render_png(&self, png_path: &Path) -> Result<(), ReportError> {
                $crate::render::write_png(self, png_path)
            }
        }
    };
}
pub(crate) use render_methods;

/// Renders a figure to an SVG document in memory.
pub(crate) fn render_svg_string(figure: &impl Figure) -> Result<String, ReportError> {
    font::register_bundled_fonts()?;
    let (w, h) = check_size(figure)?;
    let k = SVG_UNITS_PER_PX;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w * k, h * k)).into_drawing_area();
        draw_figure(figure, &root, k, (w, h))?;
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
        let root = TextShift::new(backend).into_drawing_area();
        draw_figure(figure, &root, k, (w, h))?;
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
    write_rgb_as_png(png_path, (w, h), &rgb)
}

fn write_rgb_as_png(png_path: &Path, (w, h): (u32, u32), rgb: &[u8]) -> Result<(), ReportError> {
    write_through(png_path, |file| {
        image::codecs::png::PngEncoder::new(file)
            .write_image(rgb, w, h, image::ColorType::Rgb8)
            .map_err(ReportError::render)
    })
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
    write_rgb_as_png(png_path, (w, h), &rgb)
}

/// A bitmap backend whose text is moved down by 0.2 × its size (right, for text rotated a
/// quarter turn), where plotters' SVG writer puts it. Everything else passes through.
pub(crate) struct TextShift<DB> {
    inner: DB,
}

impl<DB> TextShift<DB> {
    fn new(inner: DB) -> Self {
        Self { inner }
    }
}

impl<DB: DrawingBackend> DrawingBackend for TextShift<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        colour: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, colour)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        (x, y): BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let shift = (0.2 * style.size()).round() as i32;
        let pos = match style.transform() {
            FontTransform::Rotate90 => (x - shift, y),
            FontTransform::Rotate270 => (x + shift, y),
            FontTransform::Rotate180 => (x, y - shift),
            _ => (x, y + shift),
        };
        self.inner.draw_text(text, style, pos)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.inner.estimate_text_size(text, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }
}

/// Points in data units, in drawing order.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// An axis-aligned box in data (or pixel) units: `x` and `y` are (low, high).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bounds {
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Bounds {
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x.0 && x <= self.x.1 && y >= self.y.0 && y <= self.y.1
    }
}

/// Clips the segment `a`–`b` to `r` (Liang–Barsky); `None` if it lies outside.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Bounds) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.x.0),
        (dx, r.x.1 - a.0),
        (-dy, a.1 - r.y.0),
        (dy, r.y.1 - a.1),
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

/// Turns points (non-finite ones breaking the line) into polylines clipped to `r`; isolated
/// finite points inside `r` are returned separately (drawn as dots).
pub(crate) fn clip_polylines(points: &[(f64, f64)], r: &Bounds) -> (Vec<Polyline>, Polyline) {
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut lines: Vec<Polyline> = Vec::new();
    let mut isolated = Vec::new();
    let mut current: Polyline = Vec::new();
    let flush = |current: &mut Polyline, lines: &mut Vec<Polyline>| {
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
                let joined = current.last().is_some_and(|l| {
                    (l.0 - ca.0).abs() <= 1e-12 * (1.0 + l.0.abs())
                        && (l.1 - ca.1).abs() <= 1e-12 * (1.0 + l.1.abs())
                });
                if !joined {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_inside_and_cuts_at_border() {
        let r = Bounds {
            x: (0.0, 10.0),
            y: (0.0, 10.0),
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
    fn a_line_leaving_the_range_is_cut_not_flattened_onto_the_border() {
        let r = Bounds {
            x: (0.0, 10.0),
            y: (0.0, 10.0),
        };
        // Up out of the box and back: two pieces, each ending on the top edge.
        let (lines, _) = clip_polylines(&[(0.0, 5.0), (5.0, 15.0), (10.0, 5.0)], &r);
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0], vec![(0.0, 5.0), (2.5, 10.0)]);
        assert_eq!(lines[1], vec![(7.5, 10.0), (10.0, 5.0)]);
    }
}

//! The bundled font (DejaVu Sans) and the text sizes used by every figure.
//!
//! Figures never touch the system's font libraries: the font files are compiled into the crate
//! with `include_bytes!` and registered with plotters' `ab_glyph` text renderer under the family
//! name [`FAMILY`] (`"sans-serif"`), which is also the family an SVG viewer falls back to. The
//! font files and their license (Bitstream Vera / DejaVu, free to redistribute) live in
//! `crates/ema-report/assets/fonts/` (inside the crate, so that it packages).

use std::sync::OnceLock;

use plotters::style::{FontStyle, register_font};

use crate::ReportError;

/// DejaVu Sans (Book), version 2.37 as packaged by Debian's `fonts-dejavu-core`.
pub static DEJAVU_SANS: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// DejaVu Sans Bold, same origin as [`DEJAVU_SANS`]; used for figure titles.
pub static DEJAVU_SANS_BOLD: &[u8] = include_bytes!("../assets/fonts/DejaVuSans-Bold.ttf");

/// The font family name the bundled font is registered under, and written into SVG files.
pub const FAMILY: &str = "sans-serif";

/// Registers the bundled fonts with plotters (idempotent, thread-safe).
///
/// Every render call does this itself; call it directly only when drawing with plotters
/// outside this crate and wanting the same font.
///
/// # Errors
/// [`ReportError::Font`] if a bundled font file cannot be parsed (it can only happen if the
/// asset files were replaced by something that is not a TrueType font).
pub fn register_bundled_fonts() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).is_ok()
            && register_font(FAMILY, FontStyle::Bold, DEJAVU_SANS_BOLD).is_ok()
    });
    if ok { Ok(()) } else { Err(ReportError::Font) }
}

/// Text sizes, in plotters' size unit, for a figure of the reference size 900 × 540 px (larger
/// figures scale them up).
///
/// plotters' size is the font's full ascender-to-descender height: a PNG glyph's em square is
/// 0.86 × that size, and the SVG `font-size` attribute is written as size / 1.24. The values
/// below keep even the SVG `font-size` at or above 22 px (title), 18 px (axis labels) and 15 px
/// (ticks, legend, annotations).
pub(crate) mod size {
    /// Figure title (SVG font-size 22.6 px).
    pub const TITLE: f64 = 28.0;
    /// Axis labels (SVG font-size 18.5 px).
    pub const LABEL: f64 = 23.0;
    /// Tick labels (SVG font-size 15.3 px).
    pub const TICK: f64 = 19.0;
    /// Legend entries.
    pub const LEGEND: f64 = 19.0;
    /// Values printed in heat-map cells (shrunk if a cell is too small, never below
    /// [`MIN_ANNOTATION`]).
    pub const ANNOTATION: f64 = 19.0;
    /// Smallest size a heat-map annotation is shrunk to before it is left out.
    pub const MIN_ANNOTATION: f64 = 12.0;
}

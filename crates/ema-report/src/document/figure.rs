//! A figure's chart: any chart this crate draws, held in a document until it is written, and
//! where its files go.

use std::path::Path;

use crate::{BodeChart, HeatMap, LineChart, ReportError};

/// A chart of any kind this crate draws.
#[derive(Debug, Clone, PartialEq)]
pub enum Chart {
    /// Series of (x, y) points.
    Line(LineChart),
    /// A value per category cell.
    Heat(HeatMap),
    /// Magnitude and phase over frequency.
    Bode(BodeChart),
}

impl Chart {
    /// The chart's title.
    pub fn title(&self) -> &str {
        match self {
            Self::Line(c) => &c.title,
            Self::Heat(c) => &c.title,
            Self::Bode(c) => &c.title,
        }
    }

    /// Writes the chart as SVG and PNG, each atomically.
    ///
    /// # Errors
    /// As [`LineChart::render`].
    pub fn render(&self, svg_path: &Path, png_path: &Path) -> Result<(), ReportError> {
        match self {
            Self::Line(c) => c.render(svg_path, png_path),
            Self::Heat(c) => c.render(svg_path, png_path),
            Self::Bode(c) => c.render(svg_path, png_path),
        }
    }

    /// The chart as an SVG document.
    ///
    /// # Errors
    /// As [`LineChart::render_svg_string`].
    pub fn render_svg_string(&self) -> Result<String, ReportError> {
        match self {
            Self::Line(c) => c.render_svg_string(),
            Self::Heat(c) => c.render_svg_string(),
            Self::Bode(c) => c.render_svg_string(),
        }
    }
}

impl From<LineChart> for Chart {
    fn from(chart: LineChart) -> Self {
        Self::Line(chart)
    }
}

impl From<HeatMap> for Chart {
    fn from(chart: HeatMap) -> Self {
        Self::Heat(chart)
    }
}

impl From<BodeChart> for Chart {
    fn from(chart: BodeChart) -> Self {
        Self::Bode(chart)
    }
}

/// The directory, relative to the report's, where [`Document::write`](super::Document::write)
/// puts chart files.
pub const FIGURE_DIRECTORY: &str = "figures";

/// The path of a chart's file relative to the report's directory.
pub(super) fn chart_file(name: &str, extension: &str) -> String {
    format!("{FIGURE_DIRECTORY}/{name}.{extension}")
}

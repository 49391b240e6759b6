//! The document tree: a title, an introduction and sections of blocks (paragraphs, figures,
//! tables, code), and the charts and tables it holds.

use super::figure::Chart;

/// A report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Document {
    /// Title (the HTML `<title>` and the top heading).
    pub title: String,
    /// Paragraphs before the first section.
    pub intro: Vec<String>,
    /// The sections, in order.
    pub sections: Vec<Section>,
}

/// A section of a [`Document`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// Section heading.
    pub heading: String,
    /// Content, in order.
    pub blocks: Vec<Block>,
}

/// A piece of section content.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text (escaped: no markup is interpreted).
    Paragraph(String),
    /// A figure rendered by this crate: both files are paths relative to the report's
    /// directory (the `figure_dir` of [`Document::to_html`]). Figures are numbered in order.
    Figure {
        /// SVG file, inlined into the HTML.
        svg_file: String,
        /// PNG file, linked from the Markdown.
        png_file: String,
        /// Caption (shown as "Figure N: caption").
        caption: String,
    },
    /// A chart held in the document, written by [`Document::write`] as
    /// `figures/{name}.svg` and `figures/{name}.png`; numbered with the other figures.
    Chart {
        /// File stem (letters, digits, `_` and `-`).
        name: String,
        /// The chart.
        chart: Chart,
        /// Caption (shown as "Figure N: caption").
        caption: String,
    },
    /// A table.
    Table(Table),
    /// Preformatted text (command lines, parameter files, logs).
    Code(String),
}

/// A table of text cells.
///
/// A cell whose whole text is `holds` or `does not hold` (ignoring case and surrounding
/// spaces) gets a green or red background in HTML: a claims table needs no special type.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column headings.
    pub header: Vec<String>,
    /// Rows; shorter rows are padded with empty cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headings and no rows.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (builder style).
    #[must_use]
    pub fn with_row<S: Into<String>>(mut self, row: impl IntoIterator<Item = S>) -> Self {
        self.rows.push(row.into_iter().map(Into::into).collect());
        self
    }

    pub(super) fn columns(&self) -> usize {
        self.rows
            .iter()
            .map(Vec::len)
            .chain(std::iter::once(self.header.len()))
            .max()
            .unwrap_or(0)
    }
}

impl Document {
    /// Every chart held in the document, with its name, in order.
    pub fn charts(&self) -> impl Iterator<Item = (&str, &Chart)> {
        self.sections
            .iter()
            .flat_map(|s| &s.blocks)
            .filter_map(|b| match b {
                Block::Chart { name, chart, .. } => Some((name.as_str(), chart)),
                _ => None,
            })
    }

    /// Every table of the document, in order.
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.sections
            .iter()
            .flat_map(|s| &s.blocks)
            .filter_map(|b| match b {
                Block::Table(t) => Some(t),
                _ => None,
            })
    }
}

//! Report documents: a title, an introduction and sections of paragraphs, figures, tables and
//! code, written as one self-contained HTML file or as Markdown.
//!
//! A figure is either a chart held in the document ([`Block::Chart`], rendered when the
//! document is written: building a document does no I/O) or files already rendered
//! ([`Block::Figure`]).
//!
//! One file per concept: `tree` (the document and its blocks), `figure` (a chart held in it),
//! `markdown` and `html` (the two ways it is written); this one writes its files.

mod figure;
mod html;
mod markdown;
mod tree;

pub use figure::{Chart, FIGURE_DIRECTORY};
pub use tree::{Block, Document, Section, Table};

use std::path::Path;

use crate::ReportError;
use crate::output::{write_file_atomically, written};
use ema_system::output::RunInputs;
use figure::chart_file;

impl Document {
    /// Writes [`Document::to_html`] to `path` atomically.
    ///
    /// # Errors
    /// As [`Document::to_html`], plus [`ReportError::Io`] if the file cannot be written.
    pub fn write_html(&self, path: &Path, figure_dir: &Path) -> Result<(), ReportError> {
        write_file_atomically(path, self.to_html(figure_dir)?.as_bytes())
    }

    /// Writes [`Document::to_markdown`] to `path` atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`] if the file cannot be written.
    pub fn write_markdown(&self, path: &Path) -> Result<(), ReportError> {
        write_file_atomically(path, self.to_markdown().as_bytes())
    }

    /// Writes the whole report into `directory`: every [`Block::Chart`] as
    /// `figures/{name}.svg` and `.png`, then `index.html` (self-contained) and `summary.md`
    /// (linking the PNGs). Every file is written atomically.
    ///
    /// # Errors
    /// [`ReportError::InvalidFigure`] for a chart name that is not a plain file stem or is used
    /// twice; a chart's rendering error; [`ReportError::Io`] if a file cannot be written.
    pub fn write(&self, directory: &Path) -> Result<(), ReportError> {
        let mut names = std::collections::BTreeSet::new();
        for (name, chart) in self.charts() {
            let plain = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !plain || !names.insert(name) {
                return Err(ReportError::invalid(
                    chart.title(),
                    format!(
                        "chart name {name:?} must be a unique, non-empty stem of letters, \
                         digits, `_` and `-`"
                    ),
                ));
            }
        }
        let mut rendered = self.clone();
        for section in &mut rendered.sections {
            for block in &mut section.blocks {
                if let Block::Chart {
                    name,
                    chart,
                    caption,
                } = block
                {
                    let (svg_file, png_file) = (chart_file(name, "svg"), chart_file(name, "png"));
                    chart.render(&directory.join(&svg_file), &directory.join(&png_file))?;
                    *block = Block::Figure {
                        svg_file,
                        png_file,
                        caption: std::mem::take(caption),
                    };
                }
            }
        }
        rendered.write_html(&directory.join("index.html"), directory)?;
        rendered.write_markdown(&directory.join("summary.md"))
    }

    /// [`Document::write`], after refusing any of its files that is one of `inputs` (the
    /// run's parameter file, say): `index.html`, `summary.md` and every figure.
    ///
    /// # Errors
    /// As [`Document::write`]; [`ReportError::Io`] for a file that is an input, before any
    /// file is written.
    pub fn write_guarded(&self, directory: &Path, inputs: &RunInputs) -> Result<(), ReportError> {
        let mut files = vec!["index.html".to_owned(), "summary.md".to_owned()];
        for (name, _) in self.charts() {
            files.push(chart_file(name, "svg"));
            files.push(chart_file(name, "png"));
        }
        for file in files {
            let path = directory.join(file);
            inputs.check(&path).map_err(|e| written(&path, e))?;
        }
        self.write(directory)
    }
}

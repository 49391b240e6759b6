//! The one error type of this crate.

use std::path::PathBuf;

/// Everything that can go wrong while building a figure or a report document.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The figure has nothing to plot: no series, or no finite point in any series (or, for a
    /// heat map, no cell at all).
    #[error("figure \"{title}\" has no finite data to plot")]
    EmptyChart {
        /// Title of the offending figure.
        title: String,
    },
    /// The figure's data or settings are inconsistent (mismatched lengths, an empty or
    /// non-finite axis range, a zero-sized canvas, ...).
    #[error("figure \"{title}\": {reason}")]
    InvalidFigure {
        /// Title of the offending figure.
        title: String,
        /// What is wrong, in words.
        reason: String,
    },
    /// The bundled font could not be parsed or registered with plotters.
    #[error("the bundled font could not be registered with plotters")]
    Font,
    /// plotters reported an error while drawing.
    #[error("drawing failed: {0}")]
    Render(String),
    /// A figure file to be inlined in HTML is not an SVG document this crate accepts.
    #[error("figure file {path} is not an inlinable SVG document: {reason}")]
    InvalidSvg {
        /// The file that was read.
        path: PathBuf,
        /// Why it was rejected.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("write", "rename", "read", ...).
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl ReportError {
    pub(crate) fn invalid(title: &str, reason: impl Into<String>) -> Self {
        Self::InvalidFigure {
            title: title.to_owned(),
            reason: reason.into(),
        }
    }

    pub(crate) fn io(action: &'static str, path: &std::path::Path, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.to_path_buf(),
            source,
        }
    }

    /// Wraps any plotters drawing error (their error types are generic over the backend).
    pub(crate) fn render(error: impl std::fmt::Display) -> Self {
        Self::Render(error.to_string())
    }
}

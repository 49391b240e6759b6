//! # ema-report — figures and report documents
//!
//! Publication-quality figures for design reviews, and the documents that carry them, with no
//! system library involved (the font is bundled, see [`font`]):
//!
//! - [`LineChart`]: series of (x, y) points, linear or log10 x axis, automatic ranges that
//!   skip non-finite points, a colour-blind-safe palette (Okabe–Ito), a legend placed where it
//!   hides no data;
//! - [`HeatMap`]: a value per (x, y) category cell with a colour bar (viridis) and optional
//!   printed values, e.g. a first-mode frequency over anchorage × transmission stiffness;
//! - [`BodeChart`]: magnitude (dB) above phase (deg) on a shared log-frequency axis, with
//!   labelled vertical markers (bandwidth, resonance);
//! - [`Document`]: a report model written as one self-contained HTML file (figures inlined as
//!   SVG) or as Markdown (figures as PNG links).
//!
//! Every figure renders to SVG and PNG with `render(svg_path, png_path)`, or to an SVG string
//! with `render_svg_string()`. Every file is written atomically
//! ([`write_file_atomically`]). The figure and document layer is generic: it knows nothing of
//! actuators. The exceptions are [`studies`], which builds the report of the article's
//! studies from `ema-system`'s results, and [`fault_report`], its section on the fault and
//! heating studies (the dependency runs from this crate to the model, never back, so the
//! model crates do not pull in plotters).
//!
//! ## plotters, and what this crate adds to it
//! Figures are drawn with plotters' own chart layer: `ChartBuilder` (margins, label areas),
//! `configure_mesh` (grid, ticks, tick and axis labels), its linear and `log_scale`
//! coordinates, `LineSeries` / `DashedLineSeries` / `Circle` series, `configure_series_labels`
//! for legends and its `ViridisRGB` colour map. What is kept here is only what plotters lacks
//! for a report:
//! - **tick values and labels** that never overlap (chosen from the measured label widths),
//!   without binary noise (`0.30000000000000004`), in engineering notation for large and small
//!   values, with a typographic minus and angle steps for phases: plotters chooses ticks by a
//!   maximum count, not by the labels' widths, and has neither notation; ours are handed to its
//!   mesh as key points with their labels;
//! - **legend placement** in the first corner where the legend hides no data (plotters'
//!   positions are fixed), or outside the plot;
//! - **clipping**: plotters clamps points outside the axis ranges onto the border, which draws
//!   false lines along it; segments are cut at the border first;
//! - **resolution**: plotters' backends take integer pixels and its bitmap lines are not
//!   anti-aliased, so the SVG is drawn on a 4× finer grid (its `viewBox` scaled back) and the
//!   PNG at 2× and averaged down;
//! - **text placement**: plotters' bitmap text renderer puts glyphs about 0.2 × size higher
//!   than its SVG writer; a thin backend adapter moves bitmap text so that PNG and SVG agree;
//! - **a bundled font** ([`font`]), wrapped titles, marker labels stacked in rows above a Bode
//!   chart, a colour bar beside a heat map, and the report documents ([`Document`]).
//!
//! ## Example
//! ```
//! use ema_report::{Block, Document, LineChart, Section, Series, Table};
//!
//! let dir = std::env::temp_dir().join(format!("ema-report-doc-{}", std::process::id()));
//! let response: Vec<(f64, f64)> = (0..=200)
//!     .map(|i| {
//!         let t = f64::from(i) * 1e-3;
//!         (t * 1e3, 1.0 - (-t / 0.02).exp())
//!     })
//!     .collect();
//! let chart = LineChart::new("Step response", "Time (ms)", "Rod position (mm)")
//!     .with_series(Series::new("model", response));
//! chart.render(&dir.join("step.svg"), &dir.join("step.png"))?;
//!
//! let report = Document {
//!     title: "Step response check".into(),
//!     intro: vec!["Rise time against the requirement.".into()],
//!     sections: vec![Section {
//!         heading: "Results".into(),
//!         blocks: vec![
//!             Block::Figure {
//!                 svg_file: "step.svg".into(),
//!                 png_file: "step.png".into(),
//!                 caption: "Rod position after a 1 mm step command".into(),
//!             },
//!             Block::Table(
//!                 Table::new(["Claim", "Verdict"]).with_row(["rise time < 60 ms", "holds"]),
//!             ),
//!         ],
//!     }],
//! };
//! let html = report.to_html(&dir)?;
//! assert!(html.contains("<svg") && html.contains("class=\"holds\""));
//! assert!(report.to_markdown().contains("![Rod position after a 1 mm step command](step.png)"));
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), ema_report::ReportError>(())
//! ```
#![warn(missing_docs)]

mod axis;
pub mod bode;
pub mod calibration;
pub mod chart;
pub mod design_report;
pub mod document;
pub mod error;
pub mod fault_report;
pub mod font;
pub mod heatmap;
mod output;
mod panel;
mod render;
pub mod studies;

pub use bode::{BodeChart, BodeSeries};
pub use chart::{LegendPosition, LineChart, LineStyle, Scale, Series};
pub use document::{Block, Chart, Document, FIGURE_DIRECTORY, Section, Table};
pub use error::ReportError;
pub use heatmap::{HeatMap, ValueFormat};
pub use output::write_file_atomically;

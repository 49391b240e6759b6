//! Report documents: a title, an introduction and sections of paragraphs, figures, tables and
//! code, written as one self-contained HTML file or as Markdown.
//!
//! A figure is either a chart held in the document ([`Block::Chart`], rendered when the
//! document is written: building a document does no I/O) or files already rendered
//! ([`Block::Figure`]).

use std::fmt::Write as _;
use std::path::Path;

use crate::output::{write_file_atomically, written};
use crate::{BodeChart, HeatMap, LineChart, ReportError};
use ema_solver::markup::escape;
use ema_system::output::RunInputs;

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

/// The directory, relative to the report's, where [`Document::write`] puts chart files.
pub const FIGURE_DIRECTORY: &str = "figures";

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

    fn columns(&self) -> usize {
        self.rows
            .iter()
            .map(Vec::len)
            .chain(std::iter::once(self.header.len()))
            .max()
            .unwrap_or(0)
    }
}

/// The verdict a claims-table cell states, if it states one.
fn verdict(cell: &str) -> Option<&'static str> {
    let c = cell.trim();
    if c.eq_ignore_ascii_case("holds") {
        Some("holds")
    } else if c.eq_ignore_ascii_case("does not hold") {
        Some("does-not-hold")
    } else {
        None
    }
}

/// Escapes text so that Markdown shows it literally (one line: newlines become spaces).
fn escape_markdown(text: &str) -> String {
    let one_line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut out = String::with_capacity(one_line.len());
    let mut chars = one_line.chars().peekable();
    while let Some(c) = chars.next() {
        // `&` only where it could start an entity (`&lt;`, `&#60;`).
        let entity = c == '&'
            && chars
                .peek()
                .is_some_and(|n| n.is_ascii_alphanumeric() || *n == '#');
        if entity
            || matches!(
                c,
                '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '|' | '#'
            )
        {
            out.push('\\');
        }
        out.push(c);
    }
    // A paragraph starting like a list item, a setext underline or a numbered item.
    if out.starts_with(['-', '+', '=']) {
        out.insert(0, '\\');
    } else {
        let digits = out.chars().take_while(char::is_ascii_digit).count();
        let rest = &out[digits..];
        if digits > 0
            && (rest.starts_with(". ") || rest.starts_with(") ") || rest == "." || rest == ")")
        {
            out.insert(digits, '\\');
        }
    }
    out
}

/// A Markdown link target, in angle brackets when it contains spaces or parentheses.
fn markdown_target(path: &str) -> String {
    if path.contains([' ', '(', ')', '<', '>']) {
        format!("<{}>", path.replace('<', "%3C").replace('>', "%3E"))
    } else {
        path.to_owned()
    }
}

const CSS: &str = "\
:root{--fg:#1f2328;--muted:#57606a;--line:#d0d7de;--head:#f3f5f7}
*{box-sizing:border-box}
body{margin:0;color:var(--fg);background:#fff;font:16px/1.55 system-ui,-apple-system,'Segoe UI',Roboto,'DejaVu Sans',sans-serif}
main{max-width:62rem;margin:0 auto;padding:2rem 1.25rem 4rem}
h1{font-size:1.9rem;line-height:1.25;margin:0 0 1rem}
h2{font-size:1.4rem;margin:2.2rem 0 .8rem;padding-bottom:.25rem;border-bottom:1px solid var(--line)}
nav ol{margin:.5rem 0 1.5rem;padding-left:1.4rem;color:var(--muted)}
nav a{color:inherit}
p{margin:.6rem 0}
figure{margin:1.5rem 0;text-align:center}
figure svg{max-width:100%;height:auto;display:block;margin:0 auto}
figcaption{color:var(--muted);font-size:.95rem;margin-top:.4rem}
table{border-collapse:collapse;margin:1rem 0;font-size:.95rem;font-variant-numeric:tabular-nums}
th,td{border:1px solid var(--line);padding:.35rem .7rem;text-align:left;vertical-align:top}
th{background:var(--head);font-weight:600}
tbody tr:nth-child(even) td{background:#fafbfc}
td.holds{background:#d8f3dc!important;color:#14532d;font-weight:600}
td.does-not-hold{background:#fde2e1!important;color:#7f1d1d;font-weight:600}
td.holds::before{content:'\\2713\\00a0'}
td.does-not-hold::before{content:'\\2717\\00a0'}
pre{background:#f6f8fa;border:1px solid var(--line);border-radius:4px;padding:.75rem 1rem;overflow-x:auto;font-size:.9rem;line-height:1.4}
@media print{main{max-width:none;padding:0}h2{break-after:avoid}figure,table,pre{break-inside:avoid}}
";

impl Document {
    /// The document as Markdown: figures as PNG image links (paths as given, relative to the
    /// report's directory), text escaped so that it shows literally.
    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# {}\n", escape_markdown(&self.title));
        for p in &self.intro {
            let _ = writeln!(md, "{}\n", escape_markdown(p));
        }
        let mut figure = 0;
        for s in &self.sections {
            let _ = writeln!(md, "## {}\n", escape_markdown(&s.heading));
            for b in &s.blocks {
                match b {
                    Block::Paragraph(p) => {
                        let _ = writeln!(md, "{}\n", escape_markdown(p));
                    }
                    Block::Figure {
                        png_file, caption, ..
                    } => {
                        figure += 1;
                        let cap = escape_markdown(caption);
                        let _ = writeln!(md, "![{cap}]({})\n", markdown_target(png_file));
                        let _ = writeln!(md, "*Figure {figure}: {cap}*\n");
                    }
                    Block::Chart { name, caption, .. } => {
                        figure += 1;
                        let cap = escape_markdown(caption);
                        let png = chart_file(name, "png");
                        let _ = writeln!(md, "![{cap}]({})\n", markdown_target(&png));
                        let _ = writeln!(md, "*Figure {figure}: {cap}*\n");
                    }
                    Block::Table(t) => md.push_str(&table_markdown(t)),
                    Block::Code(c) => {
                        let longest = longest_run(c, '`');
                        let fence = "`".repeat(longest.max(2) + 1);
                        let body = c.strip_suffix('\n').unwrap_or(c);
                        let _ = writeln!(md, "{fence}text\n{body}\n{fence}\n");
                    }
                }
            }
        }
        md
    }

    /// The document as one self-contained HTML file: each figure's SVG (read from
    /// `figure_dir.join(svg_file)`, or rendered in memory for a [`Block::Chart`]) is inlined,
    /// the CSS is embedded, all text is escaped.
    ///
    /// # Errors
    /// [`ReportError::Io`] if a figure's SVG cannot be read; [`ReportError::InvalidSvg`] if it
    /// is not an `<svg>` document or contains a script; a chart's rendering error.
    pub fn to_html(&self, figure_dir: &Path) -> Result<String, ReportError> {
        let mut h = String::new();
        let title = escape(&self.title);
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
             <title>{title}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n<main>\n<h1>{title}</h1>\n"
        );
        for p in &self.intro {
            let _ = writeln!(h, "<p>{}</p>", escape(p));
        }
        if self.sections.len() > 1 {
            h.push_str("<nav><ol>\n");
            for (i, s) in self.sections.iter().enumerate() {
                let _ = writeln!(
                    h,
                    "<li><a href=\"#section-{}\">{}</a></li>",
                    i + 1,
                    escape(&s.heading)
                );
            }
            h.push_str("</ol></nav>\n");
        }
        let mut figure = 0;
        for (i, s) in self.sections.iter().enumerate() {
            let _ = writeln!(
                h,
                "<section id=\"section-{}\">\n<h2>{}</h2>",
                i + 1,
                escape(&s.heading)
            );
            for b in &s.blocks {
                match b {
                    Block::Paragraph(p) => {
                        let _ = writeln!(h, "<p>{}</p>", escape(p));
                    }
                    Block::Figure {
                        svg_file, caption, ..
                    } => {
                        figure += 1;
                        let path = figure_dir.join(svg_file);
                        let text = std::fs::read_to_string(&path)
                            .map_err(|e| ReportError::io("read figure", &path, e))?;
                        let svg = inline_svg(&text, &path, caption)?;
                        let _ = writeln!(
                            h,
                            "<figure id=\"figure-{figure}\">\n{svg}\n<figcaption>Figure {figure}: {}</figcaption>\n</figure>",
                            escape(caption)
                        );
                    }
                    Block::Chart {
                        name,
                        chart,
                        caption,
                    } => {
                        figure += 1;
                        let text = chart.render_svg_string()?;
                        let svg = inline_svg(&text, Path::new(&chart_file(name, "svg")), caption)?;
                        let _ = writeln!(
                            h,
                            "<figure id=\"figure-{figure}\">\n{svg}\n<figcaption>Figure {figure}: {}</figcaption>\n</figure>",
                            escape(caption)
                        );
                    }
                    Block::Table(t) => h.push_str(&table_html(t)),
                    Block::Code(c) => {
                        let _ = writeln!(h, "<pre><code>{}</code></pre>", escape(c));
                    }
                }
            }
            h.push_str("</section>\n");
        }
        h.push_str("</main>\n</body>\n</html>\n");
        Ok(h)
    }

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

/// The path of a chart's file relative to the report's directory.
fn chart_file(name: &str, extension: &str) -> String {
    format!("{FIGURE_DIRECTORY}/{name}.{extension}")
}

fn longest_run(text: &str, c: char) -> usize {
    let (mut best, mut run) = (0, 0);
    for ch in text.chars() {
        run = if ch == c { run + 1 } else { 0 };
        best = best.max(run);
    }
    best
}

fn table_markdown(t: &Table) -> String {
    let n = t.columns();
    if n == 0 {
        return String::new();
    }
    let row = |cells: &[String]| {
        let mut line = String::from("|");
        for i in 0..n {
            let cell = cells.get(i).map_or(String::new(), |c| escape_markdown(c));
            let _ = write!(line, " {cell} |");
        }
        line.push('\n');
        line
    };
    let mut md = row(&t.header);
    md.push('|');
    md.push_str(&" --- |".repeat(n));
    md.push('\n');
    for r in &t.rows {
        md.push_str(&row(r));
    }
    md.push('\n');
    md
}

fn table_html(t: &Table) -> String {
    let n = t.columns();
    let mut h = String::from("<table>\n");
    if !t.header.is_empty() {
        h.push_str("<thead><tr>");
        for i in 0..n {
            let cell = t.header.get(i).map_or("", String::as_str);
            let _ = write!(h, "<th>{}</th>", escape(cell));
        }
        h.push_str("</tr></thead>\n");
    }
    h.push_str("<tbody>\n");
    for r in &t.rows {
        h.push_str("<tr>");
        for i in 0..n {
            let cell = r.get(i).map_or("", String::as_str);
            match verdict(cell) {
                Some(class) => {
                    let _ = write!(h, "<td class=\"{class}\">{}</td>", escape(cell));
                }
                None => {
                    let _ = write!(h, "<td>{}</td>", escape(cell));
                }
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n");
    h
}

/// Prepares an SVG document (read from `path`) for inlining: prolog removed, `role="img"` and
/// the caption as accessible label added. Scripts and event-handler attributes are refused
/// (the figures this crate writes have none).
fn inline_svg(text: &str, path: &Path, caption: &str) -> Result<String, ReportError> {
    let invalid = |reason: &str| ReportError::InvalidSvg {
        path: path.to_path_buf(),
        reason: reason.to_owned(),
    };
    let mut body = text.trim_start_matches('\u{feff}').trim_start();
    if body.starts_with("<?xml") {
        body = body
            .split_once("?>")
            .map_or("", |(_, rest)| rest)
            .trim_start();
    }
    while body.starts_with("<!--") || body.starts_with("<!DOCTYPE") {
        let end = if body.starts_with("<!--") { "-->" } else { ">" };
        body = body
            .split_once(end)
            .map_or("", |(_, rest)| rest)
            .trim_start();
    }
    let Some(rest) = body.strip_prefix("<svg") else {
        return Err(invalid("it does not start with <svg"));
    };
    let lower = body.to_ascii_lowercase();
    if lower.contains("<script") || lower.contains("javascript:") || has_event_handler(&lower) {
        return Err(invalid("it contains a script or an event handler"));
    }
    Ok(format!(
        "<svg role=\"img\" aria-label=\"{}\"{}",
        escape(caption),
        rest.trim_end()
    ))
}

/// Whether an (ASCII-lowercased) SVG has an `on...=` attribute inside a tag.
fn has_event_handler(svg: &str) -> bool {
    svg.split('<').skip(1).any(|segment| {
        let tag = segment.split('>').next().unwrap_or("");
        tag.match_indices(|c: char| c.is_ascii_whitespace())
            .any(|(i, _)| {
                let attr = &tag[i + 1..];
                attr.strip_prefix("on").is_some_and(|rest| {
                    let name_len = rest.chars().take_while(char::is_ascii_alphabetic).count();
                    name_len > 0 && rest[name_len..].trim_start().starts_with('=')
                })
            })
    })
}

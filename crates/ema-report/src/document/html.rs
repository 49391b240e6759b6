//! The document as one self-contained HTML file: the CSS embedded, each figure's SVG inlined
//! after its scripts are refused, all text escaped.

use std::fmt::Write as _;
use std::path::Path;

use super::figure::chart_file;
use super::tree::{Block, Document, Table};
use crate::ReportError;
use ema_solver::markup::escape;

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

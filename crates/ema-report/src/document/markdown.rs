//! The document as Markdown: text escaped so that it shows literally, figures as PNG links.

use std::fmt::Write as _;

use super::figure::chart_file;
use super::tree::{Block, Document, Table};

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

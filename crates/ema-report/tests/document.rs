//! Report documents: HTML escaping and inlining, Markdown links, claims colouring, atomic
//! writes.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use ema_report::{
    Block, Document, LineChart, ReportError, Section, Series, Table, write_file_atomically,
};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-report-doc-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn report(dir: &std::path::Path) -> Document {
    LineChart::new("Step <response>", "Time (s)", "Position (mm)")
        .with_series(Series::new("a & b", vec![(0.0, 0.0), (1.0, 1.0)]))
        .render(&dir.join("figures/step.svg"), &dir.join("figures/step.png"))
        .unwrap();
    Document {
        title: "Review <script>alert('t')</script>".into(),
        intro: vec!["Intro with <script>alert(1)</script> & \"quotes\"".into()],
        sections: vec![Section {
            heading: "Claims <b>".into(),
            blocks: vec![
                Block::Paragraph("x < y && y > z".into()),
                Block::Figure {
                    svg_file: "figures/step.svg".into(),
                    png_file: "figures/step.png".into(),
                    caption: "Step <response>".into(),
                },
                Block::Table(
                    Table::new(["Claim", "Verdict"])
                        .with_row(["rise time < 60 ms", "holds"])
                        .with_row(["overshoot < 5 %", "does not hold"])
                        .with_row(["it holds here", "not verified"]),
                ),
                Block::Code("let a = b < c;\n```\n".into()),
            ],
        }],
    }
}

#[test]
fn html_escapes_text_and_inlines_svg() {
    let dir = temp_dir("html");
    let html = report(&dir).to_html(&dir).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("<script"), "unescaped script");
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; &quot;quotes&quot;"));
    assert!(html.contains("x &lt; y &amp;&amp; y &gt; z"));
    assert!(html.contains("Claims &lt;b&gt;"));
    assert!(html.contains("<svg role=\"img\" aria-label=\"Step &lt;response&gt;\""));
    assert!(html.contains("<figcaption>Figure 1: Step &lt;response&gt;</figcaption>"));
    assert!(html.contains("let a = b &lt; c;"));
    // Self-contained: no link to the figure files.
    assert!(!html.contains("step.png") && !html.contains("step.svg"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn claims_cells_are_coloured_in_html() {
    let dir = temp_dir("claims");
    let html = report(&dir).to_html(&dir).unwrap();
    assert!(html.contains("<td class=\"holds\">holds</td>"));
    assert!(html.contains("<td class=\"does-not-hold\">does not hold</td>"));
    assert!(html.contains("<td>it holds here</td>"));
    assert!(html.contains("td.holds{background:"));
    assert!(html.contains("td.does-not-hold{background:"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn markdown_links_the_pngs() {
    let dir = temp_dir("md");
    let md = report(&dir).to_markdown();
    assert!(
        md.contains("![Step \\<response\\>](figures/step.png)"),
        "{md}"
    );
    assert!(md.contains("*Figure 1: Step \\<response\\>*"));
    assert!(md.contains("| rise time \\< 60 ms | holds |"));
    assert!(md.contains("````text\nlet a = b < c;\n```\n````"), "{md}");
    assert!(!md.contains("step.svg"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_or_scripted_svg_is_an_error() {
    let dir = temp_dir("bad-svg");
    let doc = |file: &str| Document {
        title: "t".into(),
        intro: Vec::new(),
        sections: vec![Section {
            heading: "s".into(),
            blocks: vec![Block::Figure {
                svg_file: file.into(),
                png_file: "x.png".into(),
                caption: "c".into(),
            }],
        }],
    };
    assert!(matches!(
        doc("missing.svg").to_html(&dir),
        Err(ReportError::Io { .. })
    ));
    std::fs::write(dir.join("evil.svg"), "<svg><script>alert(1)</script></svg>").unwrap();
    assert!(matches!(
        doc("evil.svg").to_html(&dir),
        Err(ReportError::InvalidSvg { .. })
    ));
    std::fs::write(dir.join("onload.svg"), "<svg onload=\"alert(1)\"></svg>").unwrap();
    assert!(matches!(
        doc("onload.svg").to_html(&dir),
        Err(ReportError::InvalidSvg { .. })
    ));
    std::fs::write(
        dir.join("ok.svg"),
        "<?xml version=\"1.0\"?>\n<svg><text>onset=1</text></svg>",
    )
    .unwrap();
    assert!(
        doc("ok.svg")
            .to_html(&dir)
            .unwrap()
            .contains("<svg role=\"img\" aria-label=\"c\"><text>onset=1</text></svg>")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn atomic_write_replaces_and_leaves_no_temporary_file() {
    let dir = temp_dir("atomic");
    let path = dir.join("sub/out.txt");
    write_file_atomically(&path, b"first").unwrap();
    write_file_atomically(&path, b"second").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"second");
    assert_eq!(std::fs::read_dir(dir.join("sub")).unwrap().count(), 1);
    let doc = report(&dir);
    doc.write_html(&dir.join("r.html"), &dir).unwrap();
    doc.write_markdown(&dir.join("r.md")).unwrap();
    assert!(
        std::fs::read_to_string(dir.join("r.html"))
            .unwrap()
            .contains("<svg")
    );
    assert!(matches!(
        write_file_atomically(&dir.join("sub/out.txt/child"), b"x"),
        Err(ReportError::Io { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn markdown_shows_text_literally() {
    let doc = Document {
        title: "T".into(),
        intro: vec![
            "- not a list, *not emphasis*, &lt; stays, A & B".into(),
            "1. not numbered".into(),
        ],
        sections: Vec::new(),
    };
    let md = doc.to_markdown();
    assert!(
        md.contains("\\- not a list, \\*not emphasis\\*, \\&lt; stays, A & B"),
        "{md}"
    );
    assert!(md.contains("1\\. not numbered"), "{md}");
}

#[test]
fn a_document_holding_charts_writes_them_and_links_them() {
    let dir = temp_dir("charts");
    let chart = LineChart::new("Ramp", "x (s)", "y (m)")
        .with_series(Series::new("ramp", vec![(0.0, 0.0), (1.0, 1.0)]));
    let document = Document {
        title: "Charts".into(),
        intro: Vec::new(),
        sections: vec![Section {
            heading: "One".into(),
            blocks: vec![Block::Chart {
                name: "ramp".into(),
                chart: chart.clone().into(),
                caption: "A ramp".into(),
            }],
        }],
    };
    // Building and printing the document does no I/O: the chart is rendered in memory.
    let markdown = document.to_markdown();
    assert!(
        markdown.contains("![A ramp](figures/ramp.png)"),
        "{markdown}"
    );
    assert!(markdown.contains("*Figure 1: A ramp*"));
    let html = document.to_html(&dir).unwrap();
    assert_eq!(html.matches("<svg").count(), 1);
    assert!(!dir.join("figures").exists());
    document.write(&dir).unwrap();
    for file in [
        "index.html",
        "summary.md",
        "figures/ramp.svg",
        "figures/ramp.png",
    ] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let written = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert_eq!(written.matches("<svg").count(), 1);
    assert_eq!(
        std::fs::read_to_string(dir.join("figures/ramp.svg")).unwrap(),
        chart.render_svg_string().unwrap()
    );
    assert_eq!(document.charts().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn chart_names_must_be_plain_and_unique() {
    let dir = temp_dir("names");
    let chart = LineChart::new("Ramp", "x (s)", "y (m)")
        .with_series(Series::new("ramp", vec![(0.0, 0.0), (1.0, 1.0)]));
    let block = |name: &str| Block::Chart {
        name: name.into(),
        chart: chart.clone().into(),
        caption: String::new(),
    };
    for names in [vec!["../escape"], vec![""], vec!["a", "a"], vec!["a b"]] {
        let document = Document {
            sections: vec![Section {
                heading: "S".into(),
                blocks: names.iter().map(|n| block(n)).collect(),
            }],
            ..Document::default()
        };
        assert!(
            matches!(document.write(&dir), Err(ReportError::InvalidFigure { .. })),
            "{names:?}"
        );
    }
    assert!(!dir.join("index.html").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

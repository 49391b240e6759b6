//! Renders sample figures and a sample report, to look at them.
//!
//! ```text
//! cargo run -p ema-report --example render_samples [-- OUTPUT_DIR]
//! ```
//! writes to `/tmp/ema-report-check/` by default: `oscillation.{svg,png}`,
//! `heatmap.{svg,png}`, `bode.{svg,png}`, `report.html` and `report.md`.

use std::f64::consts::PI;
use std::path::PathBuf;

use ema_report::{
    Block, BodeChart, BodeSeries, Document, HeatMap, LineChart, LineStyle, ReportError, Section,
    Series, Table, ValueFormat,
};

fn damped_oscillation() -> LineChart {
    let f_n = 10.0; // Hz
    let w_n = 2.0 * PI * f_n;
    let series = [0.05, 0.1, 0.2, 0.4]
        .iter()
        .zip([
            LineStyle::Solid,
            LineStyle::Solid,
            LineStyle::Dashed,
            LineStyle::Solid,
        ])
        .map(|(&zeta, style)| {
            let w_d = w_n * (1.0f64 - zeta * zeta).sqrt();
            let points = (0..=1000)
                .map(|i| {
                    let t = f64::from(i) * 0.5e-3;
                    (t, 2.0 * (-zeta * w_n * t).exp() * (w_d * t).cos())
                })
                .collect();
            Series::new(format!("ζ = {zeta}"), points).with_style(style)
        })
        .collect();
    LineChart {
        title: "Free response of the first structural mode (f\u{2099} = 10 Hz)".into(),
        x_label: "Time (s)".into(),
        y_label: "Rod displacement (mm)".into(),
        series,
        ..LineChart::default()
    }
}

fn first_mode_map() -> HeatMap {
    let mass: f64 = 60.0; // kg, equivalent moving mass
    let anchorage: [f64; 4] = [2e7, 5e7, 1e8, 2e8]; // N/m
    let transmission = [1e7, 2e7, 5e7, 1e8]; // N/m
    let values = anchorage
        .iter()
        .map(|ka| {
            transmission
                .iter()
                .map(|kt| {
                    let k = 1.0 / (1.0 / ka + 1.0 / kt);
                    (k / mass).sqrt() / (2.0 * PI)
                })
                .collect()
        })
        .collect();
    let label = |k: &f64| format!("{:.0}", k / 1e6);
    HeatMap {
        title: "First-mode frequency over anchorage × transmission stiffness".into(),
        x_label: "Transmission stiffness (MN/m)".into(),
        y_label: "Anchorage stiffness (MN/m)".into(),
        x_ticks: transmission.iter().map(label).collect(),
        y_ticks: anchorage.iter().map(label).collect(),
        values,
        value_label: "First-mode frequency (Hz)".into(),
        annotate: true,
        value_format: ValueFormat::Fixed(0),
        ..HeatMap::default()
    }
}

/// H(s) = ωn² / (s² + 2ζωn s + ωn²) at `f` Hz: (magnitude dB, phase deg).
fn second_order(f: f64, f_n: f64, zeta: f64) -> (f64, f64) {
    let r = f / f_n;
    let re = 1.0 - r * r;
    let im = 2.0 * zeta * r;
    let mag = 1.0 / (re * re + im * im).sqrt();
    (20.0 * mag.log10(), -im.atan2(re).to_degrees())
}

fn bode() -> BodeChart {
    let f_n = 12.0;
    let freq: Vec<f64> = (0..=400)
        .map(|i| 10f64.powf(-1.0 + 4.0 * f64::from(i) / 400.0))
        .collect();
    let series = [0.15, 0.4, 0.7]
        .iter()
        .map(|&zeta| {
            let (magnitude_db, phase_deg) =
                freq.iter().map(|&f| second_order(f, f_n, zeta)).unzip();
            BodeSeries {
                name: format!("ζ = {zeta}"),
                freq_hz: freq.clone(),
                magnitude_db,
                phase_deg,
            }
        })
        .collect();
    // −3 dB bandwidth of the ζ = 0.7 response, by bisection.
    let (mut lo, mut hi) = (1.0, 100.0);
    for _ in 0..60 {
        let mid = f64::sqrt(lo * hi);
        if second_order(mid, f_n, 0.7).0 > -3.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let resonance = f_n * (1.0f64 - 2.0 * 0.15 * 0.15).sqrt();
    BodeChart {
        title: "Position loop closed-loop response (second-order model)".into(),
        series,
        markers: vec![
            (
                resonance,
                format!("resonance (ζ = 0.15): {resonance:.1} Hz"),
            ),
            (lo, format!("−3 dB (ζ = 0.7): {lo:.1} Hz")),
        ],
        ..BodeChart::default()
    }
}

fn main() -> Result<(), ReportError> {
    let dir = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from("/tmp/ema-report-check"), PathBuf::from);
    damped_oscillation().render(&dir.join("oscillation.svg"), &dir.join("oscillation.png"))?;
    first_mode_map().render(&dir.join("heatmap.svg"), &dir.join("heatmap.png"))?;
    bode().render(&dir.join("bode.svg"), &dir.join("bode.png"))?;

    let figure = |name: &str, caption: &str| Block::Figure {
        svg_file: format!("{name}.svg"),
        png_file: format!("{name}.png"),
        caption: caption.into(),
    };
    let report = Document {
        title: "ema-report sample report".into(),
        intro: vec![
            "Sample figures of the ema-report crate, to check their look. Text such as <script>alert(1)</script> & co is escaped.".into(),
        ],
        sections: vec![
            Section {
                heading: "Time response".into(),
                blocks: vec![
                    figure("oscillation", "Free response for four damping ratios"),
                    Block::Paragraph("Lighter damping rings longer.".into()),
                ],
            },
            Section {
                heading: "Stiffness map".into(),
                blocks: vec![figure("heatmap", "First-mode frequency (Hz)")],
            },
            Section {
                heading: "Frequency response".into(),
                blocks: vec![
                    figure("bode", "Closed-loop Bode chart with bandwidth and resonance"),
                    Block::Table(
                        Table::new(["Claim", "Value", "Verdict"])
                            .with_row(["Bandwidth ≥ 8 Hz", "12.2 Hz", "holds"])
                            .with_row(["Resonance peak ≤ 3 dB", "10.7 dB", "does not hold"]),
                    ),
                    Block::Code("cargo run -p ema-report --example render_samples".into()),
                ],
            },
        ],
    };
    report.write_html(&dir.join("report.html"), &dir)?;
    report.write_markdown(&dir.join("report.md"))?;
    println!("wrote {}", dir.display());
    Ok(())
}

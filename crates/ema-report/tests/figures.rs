//! Rendering tests: files are written, PNGs decode at the requested size with visible text,
//! SVGs carry the texts, bad data gives typed errors.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use ema_report::{
    BodeChart, BodeSeries, HeatMap, LegendPosition, LineChart, LineStyle, ReportError, Scale,
    Series, ValueFormat,
};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-report-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Width and height from a PNG's IHDR chunk, after checking the signature.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

fn three_series_chart() -> LineChart {
    let curve = |k: f64| -> Vec<(f64, f64)> {
        (0..=100)
            .map(|i| {
                let t = f64::from(i) / 100.0;
                (t, (-k * t).exp())
            })
            .collect()
    };
    LineChart {
        title: "Three decays".into(),
        x_label: "Time (s)".into(),
        y_label: "Position (mm)".into(),
        series: vec![
            Series::new("slow decay", curve(1.0)),
            Series::new("medium decay", curve(3.0)).with_style(LineStyle::Dashed),
            Series::new("fast decay", curve(9.0)).with_style(LineStyle::Markers),
        ],
        ..LineChart::default()
    }
}

/// The display scale of an SVG written by this crate (viewBox units per pixel).
fn svg_units_per_px(svg: &str) -> f64 {
    let attr = |name: &str| -> &str {
        let start = svg.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        let end = start + svg[start..].find('"').unwrap();
        &svg[start..end]
    };
    let view_width: f64 = attr("viewBox").split(' ').nth(2).unwrap().parse().unwrap();
    let width: f64 = attr("width").parse().unwrap();
    view_width / width
}

/// Every `font-size` in the SVG, in display pixels.
fn svg_font_sizes(svg: &str) -> Vec<f64> {
    let k = svg_units_per_px(svg);
    svg.match_indices("font-size=\"")
        .map(|(i, m)| {
            let rest = &svg[i + m.len()..];
            rest[..rest.find('"').unwrap()].parse::<f64>().unwrap() / k
        })
        .collect()
}

#[test]
fn line_chart_with_three_series_writes_svg_and_png_of_the_requested_size() {
    let dir = temp_dir("three");
    let (svg, png) = (dir.join("chart.svg"), dir.join("chart.png"));
    let mut chart = three_series_chart();
    chart.size = (900, 540);
    chart.render(&svg, &png).unwrap();

    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.starts_with("<svg width=\"900\" height=\"540\""));
    for text in [
        "Three decays",
        "Time (s)",
        "Position (mm)",
        "slow decay",
        "medium decay",
        "fast decay",
    ] {
        assert!(svg_text.contains(text), "SVG lacks {text:?}");
    }
    let png_bytes = std::fs::read(&png).unwrap();
    assert!(png_bytes.len() > 1000);
    assert_eq!(png_size(&png_bytes), (900, 540));
    let decoded = image::load_from_memory(&png_bytes).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (900, 540));
    // No temporary file is left beside the outputs.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn other_sizes_are_honoured() {
    let dir = temp_dir("sizes");
    let mut chart = three_series_chart();
    chart.size = (1200, 700);
    chart
        .render(&dir.join("a.svg"), &dir.join("a.png"))
        .unwrap();
    assert_eq!(
        png_size(&std::fs::read(dir.join("a.png")).unwrap()),
        (1200, 700)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Dark pixels (text) in the rows `rows` of a PNG.
fn dark_pixels(png: &Path, rows: std::ops::Range<u32>) -> usize {
    let img = image::open(png).unwrap().to_rgb8();
    rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y);
            u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) < 200
        })
        .count()
}

#[test]
fn text_is_drawn_in_the_png_with_the_bundled_font() {
    let dir = temp_dir("text");
    let titled = three_series_chart();
    let mut untitled = three_series_chart();
    untitled.title.clear();
    titled
        .render(&dir.join("t.svg"), &dir.join("t.png"))
        .unwrap();
    untitled
        .render(&dir.join("u.svg"), &dir.join("u.png"))
        .unwrap();
    // The title band: glyphs in the titled chart, nothing in the untitled one.
    assert!(dark_pixels(&dir.join("t.png"), 8..36) > 300);
    assert_eq!(dark_pixels(&dir.join("u.png"), 0..8), 0);
    // The x-axis label sits in the bottom rows of both.
    assert!(dark_pixels(&dir.join("u.png"), 505..535) > 100);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn svg_text_sizes_are_readable() {
    let svg = three_series_chart().render_svg_string().unwrap();
    let sizes = svg_font_sizes(&svg);
    assert!(!sizes.is_empty());
    assert!(sizes.iter().all(|&s| s >= 15.0), "{sizes:?}");
    let max = sizes.iter().copied().fold(0.0, f64::max);
    assert!(max >= 22.0, "title {max}");
    assert!(
        sizes.iter().filter(|&&s| s >= 18.0).count() >= 3,
        "title and axis labels"
    );
}

#[test]
fn non_finite_points_are_skipped() {
    let mut chart = three_series_chart();
    chart.series[0].points.insert(10, (f64::NAN, 1.0));
    chart.series[0].points.insert(20, (0.5, f64::INFINITY));
    chart.series[1].points.push((f64::NEG_INFINITY, f64::NAN));
    chart
        .series
        .push(Series::new("only invalid", vec![(f64::NAN, f64::NAN)]));
    chart.series.push(Series::new("empty", Vec::new()));
    let svg = chart.render_svg_string().unwrap();
    assert!(!svg.contains("NaN") && !svg.contains("nan"));
    assert!(svg.contains("only invalid") && svg.contains("empty"));
    assert!(!svg.contains("inf"));
    let dir = temp_dir("nan");
    chart
        .render(&dir.join("n.svg"), &dir.join("n.png"))
        .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_empty_chart_is_a_typed_error_and_writes_nothing() {
    let dir = temp_dir("empty");
    let (svg, png) = (dir.join("e.svg"), dir.join("e.png"));
    let no_series = LineChart::new("Nothing", "x (s)", "y (m)");
    assert!(matches!(
        no_series.render(&svg, &png),
        Err(ReportError::EmptyChart { .. })
    ));
    let all_nan = LineChart::new("Nothing", "x (s)", "y (m)")
        .with_series(Series::new("nan", vec![(f64::NAN, 0.0), (1.0, f64::NAN)]))
        .with_series(Series::new("none", Vec::new()));
    assert!(matches!(
        all_nan.render_svg_string(),
        Err(ReportError::EmptyChart { .. })
    ));
    assert!(matches!(
        all_nan.render(&svg, &png),
        Err(ReportError::EmptyChart { .. })
    ));
    assert!(!svg.exists() && !png.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_ranges_and_sizes_are_typed_errors() {
    let mut chart = three_series_chart();
    chart.x_range = Some((1.0, 1.0));
    assert!(matches!(
        chart.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
    chart.x_range = Some((0.0, 1.0));
    chart.x_scale = Scale::Log10;
    assert!(matches!(
        chart.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
    let mut chart = three_series_chart();
    chart.size = (0, 0);
    assert!(matches!(
        chart.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
}

#[test]
fn tick_labels_have_no_binary_noise() {
    let chart = LineChart::new("Ramp", "x (m)", "y (m)").with_series(Series::new(
        "ramp",
        (0..=10)
            .map(|i| (f64::from(i) * 0.1, f64::from(i) * 0.1))
            .collect(),
    ));
    let svg = chart.render_svg_string().unwrap();
    assert!(svg.contains(">\n0.2\n</text>"), "{svg}");
    assert!(!svg.contains("0000000"));
}

#[test]
fn log_axis_skips_non_positive_x() {
    let pts: Vec<(f64, f64)> = (-5..=300)
        .map(|i| (f64::from(i) * 0.1, f64::from(i)))
        .collect();
    let chart = LineChart {
        x_scale: Scale::Log10,
        legend: LegendPosition::OutsideRight,
        ..LineChart::new("Log", "Frequency (Hz)", "Gain (dB)")
    }
    .with_series(Series::new("gain", pts));
    let svg = chart.render_svg_string().unwrap();
    assert!(svg.contains("Frequency (Hz)") && svg.contains("gain"));
}

fn four_by_four() -> HeatMap {
    HeatMap {
        title: "First-mode frequency".into(),
        x_label: "Transmission stiffness (MN/m)".into(),
        y_label: "Anchorage stiffness (MN/m)".into(),
        x_ticks: ["10", "20", "50", "100"].map(String::from).to_vec(),
        y_ticks: ["20", "50", "100", "200"].map(String::from).to_vec(),
        values: (0..4)
            .map(|i| {
                (0..4)
                    .map(|j| 50.0 + 10.0 * f64::from(i) + 25.0 * f64::from(j))
                    .collect()
            })
            .collect(),
        value_label: "Frequency (Hz)".into(),
        annotate: true,
        value_format: ValueFormat::Fixed(1),
        ..HeatMap::default()
    }
}

#[test]
fn heat_map_renders_cells_labels_and_values() {
    let dir = temp_dir("heat");
    let mut map = four_by_four();
    map.values[2][1] = f64::NAN;
    map.render(&dir.join("h.svg"), &dir.join("h.png")).unwrap();
    let svg = std::fs::read_to_string(dir.join("h.svg")).unwrap();
    for text in [
        "First-mode frequency",
        "Transmission stiffness (MN/m)",
        "Anchorage stiffness (MN/m)",
        "Frequency (Hz)",
        "200",
        "50.0",
        "155.0",
        "n/a",
    ] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    assert_eq!(
        png_size(&std::fs::read(dir.join("h.png")).unwrap()),
        (900, 600)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn heat_map_shape_errors() {
    let mut map = four_by_four();
    map.values[1].pop();
    assert!(matches!(
        map.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
    let mut map = four_by_four();
    map.x_ticks.pop();
    assert!(matches!(
        map.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
    let map = HeatMap::default();
    assert!(matches!(
        map.render_svg_string(),
        Err(ReportError::EmptyChart { .. })
    ));
}

fn second_order(zeta: f64) -> BodeSeries {
    let freq_hz: Vec<f64> = (0..=200)
        .map(|i| 10f64.powf(-1.0 + 3.0 * f64::from(i) / 200.0))
        .collect();
    let (magnitude_db, phase_deg) = freq_hz
        .iter()
        .map(|f| {
            let r = f / 10.0;
            let (re, im) = (1.0 - r * r, 2.0 * zeta * r);
            (
                -10.0 * (re * re + im * im).log10(),
                -im.atan2(re).to_degrees(),
            )
        })
        .unzip();
    BodeSeries {
        name: format!("zeta {zeta}"),
        freq_hz,
        magnitude_db,
        phase_deg,
    }
}

#[test]
fn bode_chart_renders_two_panels_and_markers() {
    let dir = temp_dir("bode");
    let chart = BodeChart {
        title: "Closed loop".into(),
        series: vec![second_order(0.2), second_order(0.7)],
        markers: vec![
            (10.0, "resonance 10 Hz".into()),
            (14.0, "bandwidth 14 Hz".into()),
        ],
        ..BodeChart::default()
    };
    chart
        .render(&dir.join("b.svg"), &dir.join("b.png"))
        .unwrap();
    let svg = std::fs::read_to_string(dir.join("b.svg")).unwrap();
    for text in [
        "Closed loop",
        "Magnitude (dB)",
        "Phase (deg)",
        "Frequency (Hz)",
        "zeta 0.2",
        "zeta 0.7",
        "resonance 10 Hz",
        "bandwidth 14 Hz",
    ] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    assert_eq!(
        png_size(&std::fs::read(dir.join("b.png")).unwrap()),
        (900, 720)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bode_errors() {
    let mut s = second_order(0.5);
    s.phase_deg.pop();
    let chart = BodeChart {
        title: "bad".into(),
        series: vec![s],
        ..BodeChart::default()
    };
    assert!(matches!(
        chart.render_svg_string(),
        Err(ReportError::InvalidFigure { .. })
    ));
    let empty = BodeChart::default();
    assert!(matches!(
        empty.render_svg_string(),
        Err(ReportError::EmptyChart { .. })
    ));
}

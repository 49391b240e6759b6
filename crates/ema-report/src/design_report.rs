//! The report of a design's studies ([`ema_system::design_studies::DesignStudies`]) as a
//! [`Document`]: the model, every mode, each chain's Bode, the step and the profile, the
//! clearance and stiffness sweeps on every chain, and a jam on each chain, under the design's
//! own names.

use crate::studies::modes_table;
use crate::{Block, BodeChart, BodeSeries, Chart, Document, LineChart, Section, Series, Table};
use ema_system::Metrics;
use ema_system::design_studies::{ChainSweep, DESIGN_JAM_ONSET, DesignStudies};

/// A chain's name as the report shows it.
fn chain_label(chain: &str) -> &str {
    if chain.is_empty() { "the chain" } else { chain }
}

fn figure(name: &str, chart: impl Into<Chart>, caption: &str) -> Block {
    Block::Chart {
        name: name.to_owned(),
        chart: chart.into(),
        caption: caption.to_owned(),
    }
}

fn mm(trace: &[(f64, f64)]) -> Vec<(f64, f64)> {
    trace.iter().map(|(t, x)| (*t, x * 1e3)).collect()
}

fn optional_ms(value: Option<f64>) -> String {
    value.map_or_else(|| "not reached".to_owned(), |v| format!("{:.1}", v * 1e3))
}

/// The metrics row of a chain.
fn metrics_row(chain: &str, metrics: &Metrics) -> Vec<String> {
    match metrics {
        Metrics::Step(m) => vec![
            chain_label(chain).to_owned(),
            format!("{:.2}", m.overshoot_percent),
            format!("{:.1}", m.residual_p2p_m * 1e6),
            optional_ms(m.rise_time_s),
            optional_ms(m.settling_time_s),
        ],
        Metrics::Profile(m) => vec![
            chain_label(chain).to_owned(),
            format!("{:.3}", m.max_error_m * 1e3),
            format!("{:.3}", m.rms_error_m * 1e3),
            format!("{:.1}", m.peak_current_a),
            format!("{:.0}", m.peak_speed_rad_s),
        ],
    }
}

fn sweep_section(title: &str, unit: (&str, f64), sweeps: &[ChainSweep]) -> Section {
    let mut blocks = Vec::new();
    let mut chart = LineChart::new(
        format!("Step overshoot against {title}"),
        format!("{title} ({})", unit.0),
        "Overshoot (%)",
    );
    for sweep in sweeps {
        let mut table = Table::new([
            format!("{} ({})", sweep.key, unit.0),
            "overshoot (%)".into(),
            "residual p2p (µm)".into(),
            "first structural mode (Hz)".into(),
        ]);
        let mut points = Vec::new();
        for point in &sweep.points {
            if let Metrics::Step(m) = point.metrics {
                points.push((point.value * unit.1, m.overshoot_percent));
                table = table.with_row([
                    format!("{}", point.value * unit.1),
                    format!("{:.2}", m.overshoot_percent),
                    format!("{:.1}", m.residual_p2p_m * 1e6),
                    point
                        .first_mode_hz
                        .map_or_else(|| "none".to_owned(), |f| format!("{f:.3}")),
                ]);
            }
        }
        chart = chart.with_series(Series::new(sweep.key.clone(), points));
        blocks.push(Block::Paragraph(format!(
            "{}: the step's metrics on {} with its key swept alone, the other chains at their \
             values.",
            sweep.key,
            chain_label(&sweep.chain)
        )));
        blocks.push(Block::Table(table));
    }
    blocks.insert(
        0,
        figure(
            &format!("sweep_{}", title.replace(' ', "_")),
            chart,
            &format!("The 1 mm step's overshoot against each chain's {title}."),
        ),
    );
    let mut heading = format!("{title} on every chain");
    if let Some(first) = heading.get_mut(..1) {
        first.make_ascii_uppercase();
    }
    Section { heading, blocks }
}

/// The whole report of a design's studies; `elapsed_s` is the computation time it states.
pub fn design_report(studies: &DesignStudies, elapsed_s: f64) -> Document {
    let mut sections = Vec::new();
    let (states, inputs, signals) = studies.sizes;
    let chains: Vec<&str> = studies.chains.iter().map(|c| chain_label(c)).collect();
    sections.push(Section {
        heading: "The model".into(),
        blocks: vec![Block::Paragraph(format!(
            "{}: {} drive chain(s) ({}), {states} states, {inputs} inputs, {signals} signals. \
             Every figure below is under the model's own names.",
            studies.name,
            studies.chains.len(),
            chains.join(", ")
        ))],
    });

    sections.push(Section {
        heading: "Modes".into(),
        blocks: vec![
            Block::Paragraph(
                "Structural modes (every motor shaft clamped, controllers frozen), with the \
                 parts that hold each mode's energy (5 % and more):"
                    .into(),
            ),
            Block::Table(modes_table(&studies.modes.structural)),
            Block::Paragraph("Closed-loop modes (the controllers closed):".into()),
            Block::Table(modes_table(&studies.modes.closed_loop)),
        ],
    });

    let mut bode_blocks = Vec::new();
    let series: Vec<BodeSeries> = studies
        .bode
        .iter()
        .map(|(_, report)| BodeSeries {
            name: report.output.clone(),
            freq_hz: report.points.iter().map(|p| p.freq_hz).collect(),
            magnitude_db: report.points.iter().map(|p| p.magnitude_db).collect(),
            phase_deg: report.points.iter().map(|p| p.phase_deg).collect(),
        })
        .collect();
    let markers = studies
        .bode
        .iter()
        .filter_map(|(_, r)| r.bandwidth_hz.map(|b| (b, format!("−3 dB {b:.2} Hz"))))
        .collect();
    bode_blocks.push(figure(
        "bode",
        BodeChart {
            title: "Closed loop: command to each chain's rod".into(),
            series,
            markers,
            ..BodeChart::default()
        },
        "The closed-loop response from the position command to each chain's rod position.",
    ));
    let mut table = Table::new(["output", "−3 dB bandwidth (Hz)"]);
    for (_, report) in &studies.bode {
        table = table.with_row([
            report.output.clone(),
            report
                .bandwidth_hz
                .map_or_else(|| "not reached".to_owned(), |b| format!("{b:.3}")),
        ]);
    }
    bode_blocks.push(Block::Table(table));
    sections.push(Section {
        heading: "Frequency response".into(),
        blocks: bode_blocks,
    });

    for (heading, run, metric_header, file) in [
        (
            "The 1 mm step",
            &studies.step,
            [
                "chain",
                "overshoot (%)",
                "residual p2p 1.5–2 s (µm)",
                "rise 10–90 % (ms)",
                "settling ±5 % (ms)",
            ],
            "step",
        ),
        (
            "The command profile",
            &studies.profile,
            [
                "chain",
                "max error (mm)",
                "RMS error (mm)",
                "peak current (A)",
                "peak speed (rad/s)",
            ],
            "profile",
        ),
    ] {
        let mut chart = LineChart::new(heading, "Time (s)", "Position (mm)");
        for (name, trace) in &run.traces {
            chart = chart.with_series(Series::new(name.clone(), mm(trace)));
        }
        let mut table = Table::new(metric_header);
        for chain in &run.run.chains {
            table = table.with_row(metrics_row(&chain.chain, &chain.metrics));
        }
        sections.push(Section {
            heading: heading.into(),
            blocks: vec![
                figure(
                    file,
                    chart,
                    &format!("{heading}: the command and each chain's rod."),
                ),
                Block::Table(table),
            ],
        });
    }

    sections.push(sweep_section("clearance", ("mm", 1e3), &studies.clearance));
    sections.push(sweep_section(
        "transmission stiffness",
        ("N/m", 1.0),
        &studies.stiffness,
    ));

    let mut table = Table::new([
        "jammed chain",
        "chain",
        "peak contact force (kN)",
        "peak anchorage force (kN)",
        "detection at 1 mm (s)",
    ]);
    let mut residuals = Vec::new();
    for jam in &studies.jams {
        for chain in &jam.report.chains {
            if let Some(f) = chain.faults {
                table = table.with_row([
                    chain_label(&jam.chain).to_owned(),
                    chain_label(&chain.chain).to_owned(),
                    format!("{:.2}", f.peak_contact_force_n * 1e-3),
                    format!("{:.2}", f.peak_anchorage_force_n * 1e-3),
                    f.detection_time_s
                        .map_or_else(|| "not detected".to_owned(), |t| format!("{t:.3}")),
                ]);
            }
        }
        residuals.push(format!(
            "{}: {:.1e}",
            chain_label(&jam.chain),
            jam.report.energy.relative_residual
        ));
    }
    sections.push(Section {
        heading: "A jam on each chain".into(),
        blocks: vec![
            Block::Paragraph(format!(
                "Each chain jammed in turn at {DESIGN_JAM_ONSET} s during the step (a mission \
                 run: the winding's heating and the energy audit on). Energy-balance residual \
                 relative to the energy drawn, per jammed chain: {}.",
                residuals.join("; ")
            )),
            Block::Table(table),
        ],
    });

    Document {
        title: format!("ema: the studies of {}", studies.name),
        intro: vec![format!(
            "Generated by ema {} in {elapsed_s:.1} s of computation.",
            env!("CARGO_PKG_VERSION")
        )],
        sections,
    }
}

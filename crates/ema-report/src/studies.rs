//! The report of the article's studies, built from their results
//! ([`ema_system::studies::Studies`]) as a [`Document`]. This module and [`crate::fault_report`]
//! are the only ones of this crate that know the actuator. They live here, not in
//! `ema-system`, so that the model crates (and everything that depends on them: the benches,
//! the root crate) never pull in plotters and the image encoders; the dependency runs from
//! presentation to model, never back.

use crate::{
    Block, BodeChart, BodeSeries, Chart, Document, HeatMap, LegendPosition, LineChart, LineStyle,
    Scale, Section, Series, Table, ValueFormat,
};
use ema_solver::linear::{EnergyKind, ModalAnalysis, Mode};
use ema_system::studies::{CLEARANCES, STIFFNESSES, Studies, Trace, claims};

/// Metres to millimetres for plotting.
fn mm(trace: &Trace) -> Vec<(f64, f64)> {
    trace.iter().map(|(t, x)| (*t, x * 1e3)).collect()
}

fn stiffness_label(k: f64) -> String {
    let exponent = k.log10().floor();
    let mantissa = k / 10f64.powf(exponent);
    if (mantissa - 1.0).abs() < 1e-9 {
        format!("1e{exponent}")
    } else {
        format!("{mantissa:.0}e{exponent}")
    }
}

fn optional_ms(value: Option<f64>) -> String {
    value.map_or_else(|| "not settled".to_owned(), |v| format!("{:.1}", v * 1e3))
}

fn participation_text(mode: &Mode) -> String {
    let mut kinetic = Vec::new();
    let mut strain = Vec::new();
    for ((part, share), kind) in mode.participation.iter().zip(&mode.participation_kinds) {
        if *share >= 0.05 {
            let text = (part.clone(), *share);
            match kind {
                EnergyKind::Kinetic => kinetic.push(text),
                EnergyKind::Strain => strain.push(text),
            }
        }
    }
    let join = |mut v: Vec<(String, f64)>| {
        v.sort_by(|a, b| b.1.total_cmp(&a.1));
        v.iter()
            .map(|(p, s)| format!("{p} {:.0} %", s * 100.0))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!("{} / {}", join(kinetic), join(strain))
}

/// Every mode of `analysis` with the parts that hold 5 % or more of its kinetic and strain
/// energy.
pub(crate) fn modes_table(analysis: &ModalAnalysis) -> Table {
    let mut table = Table::new([
        "f_n (Hz)",
        "ζ",
        "f_d (Hz)",
        "motion (kinetic energy) / springs (strain energy)",
    ]);
    for mode in &analysis.modes {
        table = table.with_row([
            format!("{:.3}", mode.freq_hz),
            format!("{:.4}", mode.damping_ratio),
            format!("{:.3}", mode.damped_freq_hz),
            participation_text(mode),
        ]);
    }
    table
}

/// A chart block of the document.
fn figure(name: &str, chart: impl Into<Chart>, caption: &str) -> Block {
    Block::Chart {
        name: name.to_owned(),
        chart: chart.into(),
        caption: caption.to_owned(),
    }
}

/// The whole report of the article's studies: the claims with their verdicts, one section per
/// study with its figures and tables, the modes and margins, and how to reproduce it.
/// `elapsed_s` is the computation time the report states. Nothing is rendered or written:
/// [`Document::write`] does that.
pub fn study_report(studies: &Studies, elapsed_s: f64) -> Document {
    let mut sections = Vec::new();

    // The claims.
    let mut claims_table = Table::new(["Claim of the article", "Article", "Our figure", "Verdict"]);
    for claim in claims(studies) {
        claims_table = claims_table.with_row([
            claim.claim,
            claim.article,
            claim.ours,
            if claim.holds {
                "holds"
            } else {
                "does not hold"
            }
            .to_owned(),
        ]);
    }
    sections.push(Section {
        heading: "The article's claims against our model".into(),
        blocks: vec![
            Block::Table(claims_table),
            Block::Paragraph(
                "A numeric claim holds when our figure is within 25 % of the article's; a \
                 qualitative one when our metrics move the way the article says. \
                 docs/studies.md discusses each result, including where and why our numbers \
                 differ."
                    .into(),
            ),
        ],
    });

    // Clearance.
    let mut chart = LineChart::new(
        "Step response of the surface vs clearance",
        "Time (s)",
        "Surface position x_s (mm)",
    );
    let mut table = Table::new([
        "clearance (mm)",
        "overshoot (%)",
        "residual p2p 1.5–2 s (µm)",
        "rise 10–90 % (ms)",
        "settling ±5 % (ms)",
    ]);
    for (b, run) in &studies.clearance.runs {
        chart = chart.with_series(Series::new(format!("b = {} mm", b * 1e3), mm(&run.surface)));
        if let Some(m) = run.step() {
            table = table.with_row([
                format!("{}", b * 1e3),
                format!("{:.2}", m.overshoot_percent),
                format!("{:.1}", m.residual_p2p_m * 1e6),
                optional_ms(m.rise_time_s),
                optional_ms(m.settling_time_s),
            ]);
        }
    }
    sections.push(Section {
        heading: "Clearance → oscillation".into(),
        blocks: vec![
            figure(
                "clearance_step",
                chart,
                "1 mm rod-position step at 0.1 s: surface travel for each total axial clearance b",
            ),
            Block::Table(table),
        ],
    });

    // Stiffness.
    let st = &studies.stiffness;
    let mut chart = LineChart::new(
        "Step response vs anchorage and transmission stiffness",
        "Time (s)",
        "Surface position x_s (mm)",
    );
    for (ka, kt) in [(1e7, 1e7), (5e8, 1e7), (1e7, 5e8), (5e8, 5e8)] {
        if let Some(p) = st.at(ka, kt) {
            chart = chart.with_series(Series::new(
                format!(
                    "K_a {} / K_t {} N/m",
                    stiffness_label(ka),
                    stiffness_label(kt)
                ),
                mm(&p.step.surface),
            ));
        }
    }
    let grid = |f: &dyn Fn(&ema_system::studies::StiffnessPoint) -> f64| -> Vec<Vec<f64>> {
        STIFFNESSES
            .iter()
            .map(|kt| {
                STIFFNESSES
                    .iter()
                    .map(|ka| st.at(*ka, *kt).map_or(f64::NAN, f))
                    .collect()
            })
            .collect()
    };
    let ticks: Vec<String> = STIFFNESSES.iter().map(|k| stiffness_label(*k)).collect();
    let heat = |title: &str, label: &str, values, format| HeatMap {
        title: title.into(),
        x_label: "Anchorage stiffness K_Z1 (N/m)".into(),
        y_label: "Transmission stiffness K_Z2 (N/m)".into(),
        x_ticks: ticks.clone(),
        y_ticks: ticks.clone(),
        values,
        value_label: label.into(),
        annotate: true,
        value_format: format,
        ..HeatMap::default()
    };
    let mut table = Table::new([
        "K_a (N/m)",
        "K_t (N/m)",
        "first mode (Hz)",
        "ζ",
        "series formula (Hz)",
        "overshoot (%)",
        "residual p2p (µm)",
    ]);
    for p in &st.points {
        if let Some(m) = p.step.step() {
            table = table.with_row([
                stiffness_label(p.anchorage),
                stiffness_label(p.transmission),
                format!("{:.2}", p.first_mode.freq_hz),
                format!("{:.4}", p.first_mode.damping_ratio),
                format!("{:.2}", p.series_formula_hz),
                format!("{:.2}", m.overshoot_percent),
                format!("{:.1}", m.residual_p2p_m * 1e6),
            ]);
        }
    }
    sections.push(Section {
        heading: "Structural stiffness → smoothness".into(),
        blocks: vec![
            figure(
                "stiffness_step",
                chart,
                "1 mm step: the soft structure (1e7 N/m both) rings at the surface mode; stiffening \
                 the anchorage helps more than stiffening the transmission",
            ),
            figure(
                "stiffness_mode_frequency",
                heat(
                    "First closed-loop mode frequency",
                    "Frequency (Hz)",
                    grid(&|p| p.first_mode.freq_hz),
                    ValueFormat::Fixed(2),
                ),
                "First closed-loop mode (Hz) over the anchorage × transmission grid",
            ),
            figure(
                "stiffness_mode_damping",
                heat(
                    "First closed-loop mode damping ratio",
                    "Damping ratio ζ",
                    grid(&|p| p.first_mode.damping_ratio),
                    ValueFormat::Fixed(4),
                ),
                "Damping ratio of the first closed-loop mode: a stiff anchorage moves the \
                 deflection into the better-damped transmission",
            ),
            Block::Table(table),
        ],
    });

    // Friction compensation.
    let f = &studies.friction;
    let error_chart = LineChart::new(
        "Profile tracking error with and without force feedback",
        "Time (s)",
        "Error x_cmd − x_r (mm)",
    )
    .with_series(Series::new("no force feedback", mm(&f.without.error)))
    .with_series(
        Series::new(
            format!(
                "force feedback, f = {} Hz",
                studies.base.controller.force_filter_hz
            ),
            mm(&f.with_default_filter.error),
        )
        .with_style(LineStyle::Dashed),
    );
    let cutoff_chart = LineChart {
        x_scale: Scale::Log10,
        ..LineChart::new(
            "Maximum tracking error vs force-filter cut-off",
            "Filter cut-off f (Hz)",
            "Max |x_cmd − x_r| (mm)",
        )
    }
    .with_series(
        Series::new(
            "force feedback",
            f.cutoff_sweep
                .iter()
                .map(|(c, m)| (*c, m.max_error_m * 1e3))
                .collect(),
        )
        .with_style(LineStyle::Markers),
    )
    .with_series(
        Series::new(
            "no force feedback",
            f.cutoff_sweep
                .iter()
                .map(|(c, _)| {
                    (
                        *c,
                        f.without
                            .profile()
                            .map_or(f64::NAN, |m| m.max_error_m * 1e3),
                    )
                })
                .collect(),
        )
        .with_style(LineStyle::Dashed),
    );
    let mut table = Table::new([
        "controller",
        "max error (mm)",
        "relative error (%)",
        "RMS error (mm)",
        "peak current (A)",
    ]);
    let mut add_profile_row = |name: String, m: Option<ema_system::ProfileMetrics>| {
        if let Some(m) = m {
            table = std::mem::take(&mut table).with_row([
                name,
                format!("{:.3}", m.max_error_m * 1e3),
                format!("{:.3}", m.relative_error * 100.0),
                format!("{:.3}", m.rms_error_m * 1e3),
                format!("{:.1}", m.peak_current_a),
            ]);
        }
    };
    add_profile_row("no force feedback".into(), f.without.profile());
    for (c, m) in &f.cutoff_sweep {
        add_profile_row(format!("force feedback, f = {c} Hz"), Some(*m));
    }
    sections.push(Section {
        heading: "Friction compensation by force feedback".into(),
        blocks: vec![
            figure(
                "friction_error",
                error_chart,
                "Tracking error on the 40 s profile",
            ),
            figure(
                "friction_cutoff",
                cutoff_chart,
                "Maximum error against the force filter's cut-off",
            ),
            Block::Table(table),
        ],
    });

    // Profile tracking.
    let p = &studies.profile;
    let tracking = LineChart::new("Profile tracking", "Time (s)", "Position (mm)")
        .with_series(Series::new("command", mm(&p.default_controller.command)))
        .with_series(
            Series::new("rod x_r", mm(&p.default_controller.rod)).with_style(LineStyle::Dashed),
        )
        .with_series(Series::new(
            "surface x_s",
            mm(&p.default_controller.surface),
        ));
    let errors = LineChart::new(
        "Tracking error: default controller vs velocity feed-forward",
        "Time (s)",
        "Error x_cmd − x_r (mm)",
    )
    .with_series(Series::new(
        "default controller",
        mm(&p.default_controller.error),
    ))
    .with_series(Series::new(
        "velocity feed-forward",
        mm(&p.feedforward.error),
    ));
    let mut table = Table::new([
        "controller",
        "max error (mm)",
        "relative error (%)",
        "RMS error (mm)",
        "peak current (A)",
        "peak speed (rad/s)",
    ]);
    for (name, run) in [
        ("default (article's controller)", &p.default_controller),
        ("velocity feed-forward", &p.feedforward),
    ] {
        if let Some(m) = run.profile() {
            table = table.with_row([
                name.to_owned(),
                format!("{:.3}", m.max_error_m * 1e3),
                format!("{:.3}", m.relative_error * 100.0),
                format!("{:.3}", m.rms_error_m * 1e3),
                format!("{:.1}", m.peak_current_a),
                format!("{:.1}", m.peak_speed_rad_s),
            ]);
        }
    }
    sections.push(Section {
        heading: "Profile tracking".into(),
        blocks: vec![
            figure(
                "profile_tracking",
                tracking,
                "The command profile, the rod and the surface",
            ),
            figure("profile_error", errors, "Tracking error of the rod"),
            Block::Table(table),
        ],
    });

    // Modes, Bode, margins.
    let mut blocks = Vec::new();
    let mut margins = Table::new([
        "position sensor",
        "gain margin (dB)",
        "at (Hz)",
        "phase margin (°)",
        "crossover (Hz)",
        "−3 dB bandwidth x_cmd → x_r (Hz)",
    ]);
    let show =
        |v: Option<f64>, digits: usize| v.map_or("—".to_owned(), |v| format!("{v:.digits$}"));
    for analysis in &studies.sensors {
        // The structural modes (shaft clamped) do not depend on the position sensor: shown
        // once, with the motor resolver's analysis.
        if analysis.sensor == "motor" {
            blocks.push(Block::Paragraph(format!(
                "Structural modes (motor shaft clamped), {} feedback:",
                analysis.sensor
            )));
            blocks.push(Block::Table(modes_table(&analysis.modes.structural)));
        }
        blocks.push(Block::Paragraph(format!(
            "Closed-loop modes with {} position feedback:",
            analysis.sensor
        )));
        blocks.push(Block::Table(modes_table(&analysis.modes.closed_loop)));
        margins = margins.with_row([
            analysis.sensor.to_owned(),
            show(analysis.margins.gain_margin_db, 2),
            show(analysis.margins.phase_crossover_hz, 2),
            show(analysis.margins.phase_margin_deg, 1),
            show(analysis.margins.crossover_hz, 2),
            show(analysis.command_to_rod.bandwidth_hz, 2),
        ]);
    }
    blocks.insert(
        0,
        Block::Paragraph(format!(
            "Series formula √(Keq/m)/2π with the default stiffnesses: {:.2} Hz. Participation: \
             share of the mode's kinetic energy per moving part and of its strain energy per \
             spring (parts under 5 % omitted).",
            studies
                .sensors
                .first()
                .map_or(f64::NAN, |a| a.modes.series_formula_hz)
        )),
    );
    let bode_series =
        |pick: &dyn Fn(&ema_system::studies::SensorAnalysis) -> &ema_system::linear::BodeReport| {
            studies
                .sensors
                .iter()
                .map(|a| {
                    let r = pick(a);
                    BodeSeries {
                        name: format!("{} feedback", a.sensor),
                        freq_hz: r.points.iter().map(|p| p.freq_hz).collect(),
                        magnitude_db: r.points.iter().map(|p| p.magnitude_db).collect(),
                        phase_deg: r.points.iter().map(|p| p.phase_deg).collect(),
                    }
                })
                .collect::<Vec<_>>()
        };
    let surface_hz = studies
        .sensors
        .first()
        .and_then(|a| a.modes.closed_loop.modes.first())
        .map(|m| m.freq_hz);
    let markers: Vec<(f64, String)> = surface_hz
        .map(|f| vec![(f, format!("surface mode {f:.2} Hz"))])
        .unwrap_or_default();
    blocks.push(figure(
                "bode_command_to_rod",
        BodeChart {
            title: "Closed loop: position command → rod position".into(),
            series: bode_series(&|a| &a.command_to_rod),
            markers: markers.clone(),
            legend: LegendPosition::Auto,
            ..BodeChart::default()
        },
        "Closed-loop frequency response, motor-resolver vs LVDT position feedback (with the LVDT the \
         loop is unstable at this gain, so its curve is the formal response of an unstable system)",
    ));
    blocks.push(figure(
        "bode_force_to_surface",
        BodeChart {
            title: "Dynamic compliance: external force → surface position".into(),
            series: bode_series(&|a| &a.force_to_surface),
            markers,
            legend: LegendPosition::Auto,
            ..BodeChart::default()
        },
        "Surface position per newton of hinge load (m/N, in dB)",
    ));
    blocks.push(Block::Table(margins));
    sections.push(Section {
        heading: "Modes, frequency response and stability margins".into(),
        blocks,
    });

    sections.push(Section {
        heading: "Reproduce".into(),
        blocks: vec![
            Block::Code(
                "cargo run --release --bin ema -- report --out-dir report\n\
                 ema sweep --param prsm.clearance --values 2e-6,1e-5,2e-5,5e-5 --scenario step --json\n\
                 ema sweep --param structure.anchorage_stiffness --values 1e7,5e7,1e8,5e8 \\\n  \
                 --param2 structure.transmission_stiffness --values2 1e7,5e7,1e8,5e8 --scenario modes\n\
                 ema simulate --scenario profile --set controller.force_feedback=true --json\n\
                 ema modes; ema margins --set controller.position_sensor=lvdt"
                    .into(),
            ),
            Block::Paragraph(format!(
                "Generated by ema {} in {elapsed_s:.1} s of computation ({} step runs, {} profile runs).",
                env!("CARGO_PKG_VERSION"),
                CLEARANCES.len() + STIFFNESSES.len().pow(2),
                2 + studies.friction.cutoff_sweep.len()
            )),
        ],
    });

    Document {
        title: "EMA with planetary roller screw: the article's studies reproduced".into(),
        intro: vec![
            "Nonlinear simulation and linear analysis of the reference electro-mechanical \
             actuator (model spec defaults): clearance, structural stiffness, friction \
             compensation, profile tracking, and the surface resonance."
                .into(),
        ],
        sections,
    }
}

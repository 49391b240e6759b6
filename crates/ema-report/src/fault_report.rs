//! The report's section on faults and heating, from
//! [`ema_system::fault_studies::FaultStudies`]: the jam's forces and current, the frozen
//! sensor's surface excursion, and the winding temperature over the repeated profile.

use crate::{Block, LineChart, LineStyle, Section, Series, Table};
use ema_system::fault_studies::{FROZEN_ONSET, FaultStudies, HEATING_REPEATS, JAM_ONSET};

fn scaled(points: Vec<(f64, f64)>, scale: f64) -> Vec<(f64, f64)> {
    points.into_iter().map(|(t, v)| (t, v * scale)).collect()
}

pub(crate) fn figure(name: &str, chart: LineChart, caption: &str) -> Block {
    Block::Chart {
        name: name.to_owned(),
        chart: chart.into(),
        caption: caption.to_owned(),
    }
}

fn optional_s(value: Option<f64>) -> String {
    value.map_or_else(|| "not detected".to_owned(), |v| format!("{v:.3} s"))
}

/// The section.
pub fn fault_section(studies: &FaultStudies) -> Section {
    let jam = &studies.jam;
    let frozen = &studies.frozen_sensor;
    let heating = &studies.heating;
    let mut blocks = Vec::new();

    let mut table = Table::new(["study", "figure", "value"]);
    if let Some(f) = jam.report.faults {
        table = table
            .with_row([
                format!("jam at {JAM_ONSET} s, profile"),
                "peak contact / anchorage / transmission force".into(),
                format!(
                    "{:.1} / {:.1} / {:.3} kN",
                    f.peak_contact_force_n * 1e-3,
                    f.peak_anchorage_force_n * 1e-3,
                    f.peak_transmission_force_n * 1e-3
                ),
            ])
            .with_row([
                String::new(),
                "peak current; detection at 1 mm".into(),
                format!(
                    "{:.1} A; {}",
                    f.peak_current_a,
                    optional_s(f.detection_time_s)
                ),
            ]);
    }
    if let Some(f) = frozen.report.faults {
        table = table.with_row([
            format!("frozen position sensor at {FROZEN_ONSET} s, step"),
            "surface excursion; detection at 1 mm".into(),
            format!(
                "{:.3} mm; {}",
                f.surface_excursion_m * 1e3,
                optional_s(f.detection_time_s)
            ),
        ]);
    }
    if let Some(t) = heating.report.thermal {
        table = table.with_row([
            format!("profile × {HEATING_REPEATS}, 20 °C ambient"),
            "peak winding / housing temperature (limit)".into(),
            format!(
                "{:.1} / {:.1} °C ({:.0} °C)",
                t.peak_winding_temperature_c, t.peak_housing_temperature_c, t.insulation_limit_c
            ),
        ]);
    }
    let e = &heating.report.energy;
    table = table.with_row([
        "the same".into(),
        "RMS current (continuous rating); energy-balance residual".into(),
        format!(
            "{:.2} A ({:.2} A); {:.1e} of the energy drawn",
            e.rms_current_a, e.continuous_current_a, e.relative_residual
        ),
    ]);
    blocks.push(Block::Table(table));

    let forces = LineChart::new(
        format!("Jam at {JAM_ONSET} s during the profile: forces"),
        "Time (s)",
        "Force (kN)",
    )
    .with_series(Series::new(
        "contact",
        scaled(jam.traces.series("contact_force"), 1e-3),
    ))
    .with_series(Series::new(
        "anchorage",
        scaled(jam.traces.series("anchorage_force"), 1e-3),
    ))
    .with_series(Series::new(
        "transmission",
        scaled(jam.traces.series("transmission_force"), 1e-3),
    ));
    blocks.push(figure(
        "fault_jam_forces",
        forces,
        "The motor drives the nut into the jammed stop: contact and anchorage carry the stall \
         thrust, the transmission only the air load.",
    ));
    let current = LineChart::new(
        format!("Jam at {JAM_ONSET} s during the profile: current"),
        "Time (s)",
        "Motor current (A)",
    )
    .with_series(Series::new("i", jam.traces.series("motor_current")));
    blocks.push(figure(
        "fault_jam_current",
        current,
        "The current sits at its limit until the hot winding's resistance saturates the \
         voltage.",
    ));
    let excursion = LineChart::new(
        format!("Frozen position sensor at {FROZEN_ONSET} s during the step"),
        "Time (s)",
        "Position (mm)",
    )
    .with_series(Series::new(
        "surface x_s",
        scaled(frozen.traces.series("surface_position"), 1e3),
    ))
    .with_series(Series::new(
        "measured",
        scaled(frozen.traces.series("measured_position"), 1e3),
    ))
    .with_series(Series::new(
        "command",
        scaled(frozen.traces.series("position_command"), 1e3),
    ));
    blocks.push(figure(
        "fault_frozen_sensor",
        excursion,
        "From the onset the loop sees a constant reading: the surface moves off the command.",
    ));
    let winding = heating.traces.series("winding_temperature");
    let mut temperature = LineChart::new(
        format!("Winding temperature over the profile × {HEATING_REPEATS}"),
        "Time (s)",
        "Temperature (°C)",
    )
    .with_series(Series::new("winding", winding.clone()))
    .with_series(Series::new(
        "housing",
        heating.traces.series("housing_temperature"),
    ));
    // The insulation limit across the run, so the margin (or its lack) reads off the figure.
    if let (Some(t), Some(&(start, _)), Some(&(end, _))) =
        (heating.report.thermal, winding.first(), winding.last())
    {
        temperature = temperature.with_series(
            Series::new(
                format!("insulation limit {:.0} °C", t.insulation_limit_c),
                vec![(start, t.insulation_limit_c), (end, t.insulation_limit_c)],
            )
            .with_style(LineStyle::Dashed),
        );
    }
    blocks.push(figure(
        "fault_winding_temperature",
        temperature,
        "Two-node network winding → housing → ambient with the hot resistance; the dashed \
         line is the insulation class limit (class F, 155 °C, by default).",
    ));
    blocks.push(Block::Paragraph(
        "These runs add to the spec's 14 states the winding's thermal network, the energy \
         audit and each fault's parts; docs/model.md (section 11) gives the equations and the \
         decided thermal data."
            .into(),
    ));
    Section {
        heading: "Faults, heating and energy".into(),
        blocks,
    }
}

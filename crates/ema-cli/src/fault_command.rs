//! `ema simulate`'s fault and mission options: `--fault`, `--repeat`, `--detection-threshold`,
//! `--thermal`, `--energy`. With `--fault` (or `[[fault]]` tables), `--repeat`, `--thermal`
//! or `--energy` the run is a mission run
//! (`ema_system::mission::run_mission`): the faults, the winding's thermal network and the
//! energy audit on top of the spec's model.

use crate::options::CliError;
use crate::run_output::report_text;
use clap::Args;
use ema_system::error::format_number;
use ema_system::faults::FaultSchedule;
use ema_system::mission::{
    DEFAULT_DETECTION_THRESHOLD, DEFAULT_DRIVE_EFFICIENCY, MissionOptions, MissionReport,
};
use ema_system::{EmaError, RunReport, Scenario};
use std::path::Path;

/// Fault and mission options of `ema simulate`.
#[derive(Debug, Args, Clone, Default)]
pub struct MissionArgs {
    /// A fault `KIND[=VALUE]@ONSET_S` (repeatable), KIND one of jam, winding.phase_loss,
    /// position_sensor.bias (VALUE m), position_sensor.drift (VALUE m/s),
    /// position_sensor.frozen, force_sensor.bias (VALUE N), force_sensor.frozen,
    /// current_limit.derating and bus_voltage.sag (VALUE: fraction of the limit), and
    /// gust=FILE (a CSV `time_s,force_n`, time from the onset, force in N added to
    /// load.external_force); e.g. `--fault jam@0.5`, `--fault gust=gust.csv@0.5`. A chain's
    /// name in front says which chain it acts on (`right.jam@0.5`, as in a design of several
    /// chains); without one it acts on the only chain (the reference's, at the top level), and
    /// a name the model has no chain for is refused, listing its chains. Added to the
    /// `[[fault]]` tables of --config.
    #[arg(long = "fault", value_name = "KIND@ONSET")]
    pub faults: Vec<String>,
    /// Run the profile N times back to back (a mission; the thermal network is on).
    #[arg(long, value_name = "N")]
    pub repeat: Option<usize>,
    /// Tracking error |x_cmd − xr| that detects a fault, m (default 1e-3).
    #[arg(long, value_name = "M")]
    pub detection_threshold: Option<f64>,
    /// Drive efficiency DC bus → motor terminals (default 0.95).
    #[arg(long, value_name = "ETA")]
    pub drive_efficiency: Option<f64>,
    /// A mission run (thermal network and energy audit) even without faults or repeats.
    #[arg(long)]
    pub energy: bool,
    /// A mission run with the winding's thermal network (on by itself with --fault, --repeat
    /// and --energy).
    #[arg(long)]
    pub thermal: bool,
}

impl MissionArgs {
    /// Whether the run is a mission run.
    pub fn is_mission(&self, config: Option<&Path>) -> Result<bool, CliError> {
        Ok(!self.faults.is_empty()
            || self.repeat.is_some()
            || self.energy
            || self.thermal
            || !self.schedule(config)?.is_empty())
    }

    /// The faults of `config`'s `[[fault]]` tables, then those of `--fault`.
    pub fn schedule(&self, config: Option<&Path>) -> Result<FaultSchedule, EmaError> {
        let from_file = match config {
            Some(path) => FaultSchedule::from_config_file(path)?,
            None => FaultSchedule::none(),
        };
        from_file.with_options(&self.faults)
    }

    /// The mission options.
    pub fn options(&self) -> MissionOptions {
        MissionOptions {
            detection_threshold: self
                .detection_threshold
                .unwrap_or(DEFAULT_DETECTION_THRESHOLD),
            repeat: self.repeat.unwrap_or(1),
            drive_efficiency: self.drive_efficiency.unwrap_or(DEFAULT_DRIVE_EFFICIENCY),
            thermal: true,
        }
    }
}

/// A mission run's metrics as text: the scenario's (as a plain run prints them), then the
/// faults' after the first onset, the winding's temperatures and the energy and power, each
/// figure named with its unit; `threshold` is the detection threshold, m.
pub fn mission_text(scenario: Scenario, report: &MissionReport, threshold: f64) -> String {
    let plain = RunReport {
        metrics: report.metrics,
        statistics: report.statistics,
        wall_time_s: report.wall_time_s,
    };
    let mut text = report_text(scenario, &plain);
    let mut line = |name: &str, value: String| {
        text += &format!("  {name:<26} {value}\n");
    };
    line(
        "mission run",
        format!(
            "{} states, {} s",
            report.state_count,
            format_number(report.end_time_s)
        ),
    );
    if let Some(f) = report.faults {
        line("faults from", format!("{} s", format_number(f.onset_s)));
        line("peak contact force", newtons(f.peak_contact_force_n));
        line("peak anchorage force", newtons(f.peak_anchorage_force_n));
        line(
            "peak transmission force",
            newtons(f.peak_transmission_force_n),
        );
        if let Some(jam) = f.peak_jam_force_n {
            line("peak jam-stop force", newtons(jam));
        }
        line("peak current", format!("{:.2} A", f.peak_current_a));
        line(
            "surface excursion",
            format!(
                "{:.4} mm (largest |xs − x_cmd|)",
                f.surface_excursion_m * 1e3
            ),
        );
        line(
            &format!("detection at {} mm", format_number(threshold * 1e3)),
            match f.detection_time_s {
                Some(t) => format!("{:.4} s after the onset", t),
                None => "not detected before the end of the run".into(),
            },
        );
    }
    if let Some(t) = report.thermal {
        let verdict = if t.margin_k >= 0.0 {
            format!("{:.1} K below", t.margin_k)
        } else {
            format!("{:.1} K above", -t.margin_k)
        };
        line(
            "peak winding temperature",
            format!(
                "{:.1} °C ({verdict} the insulation limit {:.0} °C)",
                t.peak_winding_temperature_c, t.insulation_limit_c
            ),
        );
        line(
            "final winding temperature",
            format!("{:.1} °C", t.final_winding_temperature_c),
        );
        line(
            "peak housing temperature",
            format!("{:.1} °C", t.peak_housing_temperature_c),
        );
    }
    let e = &report.energy;
    line(
        "energy drawn",
        format!(
            "{} at the terminals, {} from the bus",
            joules(e.drawn_j),
            joules(e.bus_drawn_j)
        ),
    );
    line(
        "energy regenerated",
        format!(
            "{} at the terminals, {} to the bus",
            joules(e.regenerated_j),
            joules(e.bus_returned_j)
        ),
    );
    line(
        "losses",
        format!(
            "copper {}, conversion (Ke ≠ Kt) {}, viscous {}, gear {}, screw friction {}, \
             contact {}, structural damping {}",
            joules(e.copper_j),
            joules(e.conversion_j),
            joules(e.viscous_j),
            joules(e.gear_j),
            joules(e.friction_j),
            joules(e.contact_j),
            joules(e.structural_damping_j)
        ),
    );
    line("aerodynamic work", joules(e.aerodynamic_work_j));
    if e.jam_work_j != 0.0 {
        line("work into the jam's stop", joules(e.jam_work_j));
    }
    line("stored energy change", joules(e.stored_change_j));
    let balance = if !e.relative_residual.is_finite() {
        format!(
            "{} ({} relative to the energy drawn: not defined)",
            joules(e.residual_j),
            e.relative_residual
        )
    } else if e.relative_residual.abs() > RESIDUAL_FLAG {
        format!(
            "{} ({:.1e} of the energy drawn): the balance does NOT close (more than {} %), so \
             the energy figures above are not to be trusted; tighten --rtol/--atol",
            joules(e.residual_j),
            e.relative_residual,
            RESIDUAL_FLAG * 100.0
        )
    } else {
        format!(
            "{} ({:.1e} of the energy drawn)",
            joules(e.residual_j),
            e.relative_residual
        )
    };
    line("energy-balance residual", balance);
    if !e.unaudited_parts.is_empty() {
        line(
            "not in the audit",
            format!(
                "{}: they apply forces but state no power, so what they exchange is in the \
                 residual",
                e.unaudited_parts.join(", ")
            ),
        );
    }
    let rating = if !e.continuous_current_a.is_finite() {
        format!(
            "the continuous rating is not defined ({} A: check thermal.* — the insulation \
             limit must be above the ambient temperature)",
            e.continuous_current_a
        )
    } else if e.rms_current_a > e.continuous_current_a {
        format!(
            "above the continuous rating {:.2} A",
            e.continuous_current_a
        )
    } else {
        format!(
            "within the continuous rating {:.2} A",
            e.continuous_current_a
        )
    };
    line(
        "current",
        format!(
            "peak {:.2} A, RMS {:.2} A, {rating}",
            e.peak_current_a, e.rms_current_a
        ),
    );
    line(
        "peak power",
        format!(
            "{} at the terminals, {} at the bus, {} to the surface",
            watts(e.peak_terminal_power_w),
            watts(e.peak_bus_power_w),
            watts(e.peak_surface_power_w)
        ),
    );
    if report.chains.len() > 1 {
        for chain in &report.chains {
            let faults = chain.faults.map_or_else(
                || "no fault".to_owned(),
                |f| {
                    format!(
                        "peak contact force {}, detection {}",
                        newtons(f.peak_contact_force_n),
                        f.detection_time_s
                            .map_or("none".to_owned(), |t| format!("{t:.4} s after the onset"))
                    )
                },
            );
            line(
                &format!("chain {}", chain.chain),
                format!(
                    "{faults}; peak current {:.2} A, RMS {:.2} A",
                    chain.peak_current_a, chain.rms_current_a
                ),
            );
        }
    }
    text
}

/// Largest |energy-balance residual| / energy drawn before the text flags it: the audit closes
/// to 1e-5 at the default tolerances, so 1 % is a balance that does not close.
const RESIDUAL_FLAG: f64 = 1e-2;

/// `value` with an SI prefix and four significant figures; a value that is not finite says
/// so rather than printing as a figure.
fn prefixed(value: f64, unit: &str) -> String {
    if !value.is_finite() {
        return format!("{value} {unit} (not finite: undefined or diverged)");
    }
    let magnitude = value.abs();
    let (scale, prefix) = if magnitude >= 1e6 {
        (1e-6, "M")
    } else if magnitude >= 1e3 {
        (1e-3, "k")
    } else if magnitude >= 1.0 || magnitude == 0.0 {
        (1.0, "")
    } else if magnitude >= 1e-3 {
        (1e3, "m")
    } else {
        (1e6, "µ")
    };
    let scaled = value * scale;
    let decimals = 3usize.saturating_sub(scaled.abs().log10().floor().max(0.0) as usize);
    format!("{scaled:.decimals$} {prefix}{unit}")
}

fn joules(value: f64) -> String {
    if value != 0.0 && value.abs() < 1e-6 {
        return format!("{value:.2e} J");
    }
    prefixed(value, "J")
}

fn newtons(value: f64) -> String {
    prefixed(value, "N")
}

fn watts(value: f64) -> String {
    prefixed(value, "W")
}

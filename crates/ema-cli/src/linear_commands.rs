//! `ema modes`, `ema bode`, `ema margins`: the linear analyses.

use crate::commands::{CliError, ParameterArgs};
use clap::Args;
use ema_solver::linear::{ModalAnalysis, Mode, log_space};
use ema_system::EmaError;
use ema_system::linear::{
    LinearOptions, OUTPUTS, frequency_response, modes as modal_report, position_loop_margins,
};
use serde_json::{Value, json};

/// Options of the linearisation shared by the linear commands.
#[derive(Debug, Args, Clone, Default)]
pub struct LinearArgs {
    /// Keep the clearance's dead zone instead of closing the contact.
    #[arg(long)]
    keep_clearance: bool,
    /// Keep the gear efficiency instead of an ideal gear.
    #[arg(long)]
    keep_gear_losses: bool,
    /// Keep the regularised friction (its slope at rest is an artefact of ε).
    #[arg(long)]
    keep_friction: bool,
    /// Keep constant or uncoupled states (they show as poles at 0 and −2πf).
    #[arg(long)]
    keep_inert_states: bool,
}

impl LinearArgs {
    fn options(&self) -> LinearOptions {
        LinearOptions {
            clearance_closed: !self.keep_clearance,
            ideal_gear: !self.keep_gear_losses,
            remove_friction: !self.keep_friction,
            remove_inert_states: !self.keep_inert_states,
            ..LinearOptions::default()
        }
    }
}

/// Options of `ema modes`.
#[derive(Debug, Args)]
pub struct ModesArgs {
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    linear: LinearArgs,
}

fn mode_json(mode: &Mode) -> Value {
    let participation: serde_json::Map<String, Value> = mode
        .participation
        .iter()
        .map(|(part, share)| (part.clone(), json!(share)))
        .collect();
    json!({
        "freq_hz": mode.freq_hz,
        "damping_ratio": mode.damping_ratio,
        "damped_freq_hz": mode.damped_freq_hz,
        "participation": participation,
    })
}

fn poles_json(analysis: &ModalAnalysis) -> Vec<Value> {
    analysis
        .real_poles
        .iter()
        .map(|p| json!({"eigenvalue": p.eigenvalue, "time_constant_s": p.time_constant_s}))
        .collect()
}

/// The parts of a mode holding at least 1 % of its energy of each kind, largest first.
fn where_it_lives(mode: &Mode) -> String {
    let mut kinetic = Vec::new();
    let mut strain = Vec::new();
    for ((part, share), kind) in mode.participation.iter().zip(&mode.participation_kinds) {
        if *share >= 0.01 {
            let entry = (part.as_str(), *share);
            match kind {
                ema_solver::linear::EnergyKind::Kinetic => kinetic.push(entry),
                ema_solver::linear::EnergyKind::Strain => strain.push(entry),
            }
        }
    }
    let describe = |mut list: Vec<(&str, f64)>| {
        list.sort_by(|a, b| b.1.total_cmp(&a.1));
        list.iter()
            .map(|(p, s)| format!("{p} {:.0}%", s * 100.0))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "motion: {} | springs: {}",
        describe(kinetic),
        describe(strain)
    )
}

fn table(title: &str, analysis: &ModalAnalysis) -> String {
    let mut text = format!(
        "{title}\n  {:>10} {:>9} {:>12}  where it lives\n",
        "f_n [Hz]", "zeta", "f_d [Hz]"
    );
    for mode in &analysis.modes {
        text += &format!(
            "  {:>10.3} {:>9.4} {:>12.3}  {}\n",
            mode.freq_hz,
            mode.damping_ratio,
            mode.damped_freq_hz,
            where_it_lives(mode)
        );
    }
    for pole in &analysis.real_poles {
        text += &format!(
            "  real pole {:>12.4e} 1/s   time constant {}\n",
            pole.eigenvalue,
            pole.time_constant_s
                .map_or_else(|| "-".to_owned(), |t| format!("{:.4e} s", t))
        );
    }
    text
}

/// Prints the structural and closed-loop modes.
pub fn modes(args: &ModesArgs) -> Result<(), CliError> {
    let parameters = args.parameters.load()?;
    let report = modal_report(&parameters, &args.linear.options())?;
    if args.json {
        let object = json!({
            "structural": report.structural.modes.iter().map(mode_json).collect::<Vec<_>>(),
            "closed_loop": report.closed_loop.modes.iter().map(mode_json).collect::<Vec<_>>(),
            "real_poles": {
                "structural": poles_json(&report.structural),
                "closed_loop": poles_json(&report.closed_loop),
            },
            "series_formula_hz": report.series_formula_hz,
        });
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        out!(
            "{}",
            table("structural modes (motor shaft clamped)", &report.structural)
        );
        out!("{}", table("closed-loop modes", &report.closed_loop));
        outln!(
            "series formula sqrt(Keq/m)/2pi (anchorage, transmission, nut-rod; surface mass): {:.3} Hz",
            report.series_formula_hz
        );
    }
    Ok(())
}

/// Options of `ema bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    /// Input: `position_command` (m) or `external_force` (N).
    #[arg(long)]
    input: String,
    /// Output (SI units): rod_position, surface_position, motor_position, housing_position,
    /// nut_position, measured_position, transmission_force, contact_force or current.
    #[arg(long)]
    output: String,
    /// Lowest frequency, Hz.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    f_min: f64,
    /// Highest frequency, Hz.
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    f_max: f64,
    /// Number of log-spaced frequencies (2 to 100000).
    #[arg(long, default_value_t = 200)]
    points: usize,
    /// Evaluate exactly these frequencies (Hz, comma-separated, at most 100000) instead of the
    /// grid.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    frequencies: Option<Vec<f64>>,
    /// Print one JSON object.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV.
    #[arg(long)]
    csv: bool,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    linear: LinearArgs,
}

/// Inputs of `ema bode`.
pub const BODE_INPUTS: [&str; 2] = ["position_command", "external_force"];

/// Most frequencies one `ema bode` evaluates.
pub const MAX_BODE_POINTS: usize = 100_000;

/// Checks the options of `ema bode` that the analysis does not: names and point counts.
fn check_bode_args(args: &BodeArgs) -> Result<(), EmaError> {
    let bad = |name: &str, value: String, allowed: String| EmaError::InvalidOption {
        name: name.to_owned(),
        value,
        allowed,
    };
    if !BODE_INPUTS.contains(&args.input.as_str()) {
        return Err(bad("--input", args.input.clone(), BODE_INPUTS.join(" | ")));
    }
    if !OUTPUTS.contains(&args.output.as_str()) {
        return Err(bad("--output", args.output.clone(), OUTPUTS.join(" | ")));
    }
    match &args.frequencies {
        Some(list) if list.is_empty() || list.len() > MAX_BODE_POINTS => Err(bad(
            "--frequencies",
            format!("{} values", list.len()),
            format!("1 to {MAX_BODE_POINTS} values"),
        )),
        Some(_) => Ok(()),
        None if !(2..=MAX_BODE_POINTS).contains(&args.points) => Err(bad(
            "--points",
            args.points.to_string(),
            format!("2 to {MAX_BODE_POINTS}"),
        )),
        None => Ok(()),
    }
}

/// Prints a closed-loop frequency response.
pub fn bode(args: &BodeArgs) -> Result<(), CliError> {
    check_bode_args(args)?;
    let parameters = args.parameters.load()?;
    let frequencies = match &args.frequencies {
        Some(list) => list.clone(),
        None => log_space(args.f_min, args.f_max, args.points)?,
    };
    let report = frequency_response(
        &parameters,
        &args.linear.options(),
        &args.input,
        &args.output,
        &frequencies,
        (args.f_min, args.f_max),
    )?;
    if args.json {
        let points: Vec<Value> = report
            .points
            .iter()
            .map(|p| {
                json!({"freq_hz": p.freq_hz, "magnitude": p.magnitude,
                       "magnitude_db": p.magnitude_db, "phase_deg": p.phase_deg})
            })
            .collect();
        let object = json!({
            "input": report.input, "output": report.output,
            "points": points, "bandwidth_hz": report.bandwidth_hz,
        });
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        if !args.csv {
            outln!(
                "# {} -> {}, -3 dB bandwidth: {}",
                report.input,
                report.output,
                report
                    .bandwidth_hz
                    .map_or("not reached".into(), |b| format!("{b:.4} Hz"))
            );
        }
        outln!("freq_hz,magnitude,magnitude_db,phase_deg");
        for p in &report.points {
            outln!(
                "{},{:e},{},{}",
                p.freq_hz,
                p.magnitude,
                p.magnitude_db,
                p.phase_deg
            );
        }
    }
    Ok(())
}

/// Options of `ema margins`.
#[derive(Debug, Args)]
pub struct MarginsArgs {
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    linear: LinearArgs,
}

/// Prints the position loop's stability margins.
pub fn margins(args: &MarginsArgs) -> Result<(), CliError> {
    let parameters = args.parameters.load()?;
    let m = position_loop_margins(&parameters, &args.linear.options())?;
    if args.json {
        let object = json!({
            "gain_margin_db": m.gain_margin_db,
            "phase_margin_deg": m.phase_margin_deg,
            "crossover_hz": m.crossover_hz,
            "phase_crossover_hz": m.phase_crossover_hz,
        });
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        let show = |v: Option<f64>, unit: &str| {
            v.map_or("none in range".to_owned(), |v| format!("{v:.3} {unit}"))
        };
        outln!("position loop (broken at the position error, unity negative feedback)");
        outln!(
            "  gain margin      {} at {}",
            show(m.gain_margin_db, "dB"),
            show(m.phase_crossover_hz, "Hz")
        );
        outln!(
            "  phase margin     {} at {}",
            show(m.phase_margin_deg, "deg"),
            show(m.crossover_hz, "Hz")
        );
    }
    Ok(())
}

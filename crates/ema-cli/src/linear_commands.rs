//! `ema modes`, `ema bode`, `ema margins`: the linear analyses.

use crate::options::{CliError, ParameterArgs};
use clap::Args;
use ema_solver::linear::{BodePoint, ModalAnalysis, Mode, log_space};
use ema_system::EmaError;
use ema_system::analysis::{self, KeptEffects};
use ema_system::documents::ModesSummary;
use ema_system::error::{count_poles, format_number};
use ema_system::linear::{BodeReport, LinearOptions, OUTPUTS};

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
        LinearOptions::keeping(KeptEffects {
            clearance: self.keep_clearance,
            gear_losses: self.keep_gear_losses,
            friction: self.keep_friction,
            inert_states: self.keep_inert_states,
        })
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

/// `value` with `decimals` decimals when that stays short, in scientific notation otherwise:
/// an absurd parameter set must not print a 144-digit frequency.
fn compact(value: f64, decimals: usize) -> String {
    if value == 0.0 || (1e-3..1e6).contains(&value.abs()) {
        format!("{value:.decimals$}")
    } else {
        format!("{value:.decimals$e}")
    }
}

/// `a ± bi` for an eigenvalue, 1/s.
fn eigenvalue_text(re: f64, im: f64) -> String {
    if im == 0.0 {
        format_number(re)
    } else {
        format!("{} ± {}i", format_number(re), format_number(im.abs()))
    }
}

/// The statement that an analysis is unstable, naming the growing eigenvalues; `None` when it
/// is stable.
fn instability(what: &str, analysis: &ModalAnalysis) -> Option<String> {
    let unstable = analysis.unstable_eigenvalues();
    if unstable.is_empty() {
        return None;
    }
    let list: Vec<String> = unstable
        .iter()
        .map(|l| eigenvalue_text(l.re, l.im))
        .collect();
    Some(format!(
        "{what} is UNSTABLE: {} with Re λ > 0 ({} 1/s) grow without bound; damping ratios \
         there are negative and the modes are not vibrations about rest",
        count_poles(unstable.iter().map(|l| l.im)),
        list.join(", ")
    ))
}

fn table(title: &str, analysis: &ModalAnalysis) -> String {
    let mut text = format!(
        "{title}\n  {:>10} {:>9} {:>12}  where it lives\n",
        "f_n [Hz]", "zeta", "f_d [Hz]"
    );
    for mode in &analysis.modes {
        text += &format!(
            "  {:>10} {:>9} {:>12}  {}\n",
            compact(mode.freq_hz, 3),
            compact(mode.damping_ratio, 4),
            compact(mode.damped_freq_hz, 3),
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

/// Prints the structural and closed-loop modes of the reference or of `--model`'s design.
pub fn modes(args: &ModesArgs) -> Result<(), CliError> {
    let declared = args
        .parameters
        .design()?
        .build(&ema_system::design::BuildOptions::default())?;
    let modes = analysis::modes(&declared.model, &args.linear.options())?;
    // The series formula of a single chain on its own surface.
    let series_formula_hz = declared.series_formula_hz();
    if args.json {
        let summary = ModesSummary::new(&modes, series_formula_hz);
        let object = serde_json::to_value(&summary)?;
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        out!(
            "{}",
            table("structural modes (motor shaft clamped)", &modes.structural)
        );
        out!("{}", table("closed-loop modes", &modes.closed_loop));
        if let Some(series) = series_formula_hz {
            outln!(
                "series formula sqrt(Keq/m)/2pi (anchorage, transmission, nut-rod; surface mass): {} Hz",
                compact(series, 3)
            );
        }
        for statement in [
            instability("the structure (motor shaft clamped)", &modes.structural),
            instability("the closed loop", &modes.closed_loop),
        ]
        .into_iter()
        .flatten()
        {
            outln!("{statement}");
        }
    }
    Ok(())
}

/// Options of `ema bode`.
#[derive(Debug, Args)]
pub struct BodeArgs {
    /// Input: `position_command` (m) or `external_force` (N); with --model, any of the
    /// model's inputs but the command's slope.
    #[arg(long)]
    input: String,
    /// Output (SI units): rod_position, surface_position, motor_position, housing_position,
    /// nut_position, measured_position, transmission_force, contact_force or current; any
    /// state, signal or alias of the model (`left.rod_position` with --model).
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

/// Most frequencies one `ema bode` evaluates.
pub const MAX_BODE_POINTS: usize = 100_000;

/// Checks the options of `ema bode` that the analysis does not: the input and output among
/// `model`'s names, and the point counts.
fn check_bode_args(args: &BodeArgs, model: &ema_solver::model::Model) -> Result<(), EmaError> {
    let bad = |name: &str, value: String, allowed: String| EmaError::InvalidOption {
        name: name.to_owned(),
        value,
        allowed,
    };
    // The command's slope is read only by the feed-forward: the command itself is the input.
    let inputs: Vec<&str> = model
        .input_names()
        .iter()
        .map(String::as_str)
        .filter(|name| *name != "command_rate" && !name.ends_with(".command_rate"))
        .collect();
    if !inputs.contains(&args.input.as_str()) {
        return Err(bad("--input", args.input.clone(), inputs.join(" | ")));
    }
    if model.quantity(&args.output).is_err() {
        // The reference's usual outputs, or the model's states, as examples; any state,
        // signal or alias of the model is an output.
        let examples: Vec<&str> = if OUTPUTS.iter().all(|o| model.quantity(o).is_ok()) {
            OUTPUTS.to_vec()
        } else {
            model.state_names().iter().map(String::as_str).collect()
        };
        let names = model
            .state_names()
            .iter()
            .chain(model.signal_names())
            .map(String::as_str);
        let nearest = ema_system::error::nearest(&args.output, names)
            .map(|n| format!(" (did you mean `{n}`?)"))
            .unwrap_or_default();
        return Err(bad(
            "--output",
            args.output.clone(),
            format!(
                "a state, signal or alias of the model, e.g. {}{nearest}",
                examples.join(" | ")
            ),
        ));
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

/// Refuses a response that has a non-finite number in it: an output the input cannot reach
/// (a gain of exactly 0, −inf dB) or a frequency where the gain leaves the floating-point range.
fn check_bode_points(report: &BodeReport) -> Result<(), EmaError> {
    // A gain of exactly 0 at an ordinary frequency is structural (no path from the input);
    // at 1e300 Hz it is underflow, reported below as a non-finite dB value.
    let ordinary = |p: &&BodePoint| p.freq_hz < 1e9;
    if report.points.iter().any(|p| ordinary(&p))
        && report
            .points
            .iter()
            .filter(ordinary)
            .all(|p| p.magnitude == 0.0)
    {
        return Err(EmaError::InvalidOption {
            name: "--output".into(),
            value: report.output.clone(),
            allowed: format!(
                "an output that input `{}` reaches: the gain to `{}` is exactly 0 at every \
                 frequency asked (−inf dB), so there is no response to report",
                report.input, report.output
            ),
        });
    }
    for p in &report.points {
        for (quantity, value) in [
            ("magnitude", p.magnitude),
            ("magnitude_db", p.magnitude_db),
            ("phase_deg", p.phase_deg),
        ] {
            if !value.is_finite() {
                return Err(EmaError::NonFiniteResult {
                    quantity: format!("{quantity} at {} Hz", format_number(p.freq_hz)),
                    value,
                });
            }
        }
    }
    Ok(())
}

/// Prints a closed-loop frequency response.
pub fn bode(args: &BodeArgs) -> Result<(), CliError> {
    let model = args.parameters.design()?.model()?;
    check_bode_args(args, &model)?;
    let frequencies = match &args.frequencies {
        Some(list) => list.clone(),
        None => log_space(args.f_min, args.f_max, args.points)?,
    };
    let report = analysis::frequency_response(
        &model,
        &args.linear.options(),
        &args.input,
        &args.output,
        &frequencies,
        (args.f_min, args.f_max),
    )?;
    check_bode_points(&report)?;
    if args.json {
        let object = serde_json::to_value(&report)?;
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
    /// With --model: the chain whose position loop is broken (its scope, e.g. `right`);
    /// required when the model has several.
    #[arg(long = "loop", value_name = "CHAIN")]
    chain: Option<String>,
    #[command(flatten)]
    parameters: ParameterArgs,
    #[command(flatten)]
    linear: LinearArgs,
}

/// Prints the stability margins of a chain's position loop.
pub fn margins(args: &MarginsArgs) -> Result<(), CliError> {
    let declared = args
        .parameters
        .design()?
        .build(&ema_system::design::BuildOptions::default())?;
    let point = analysis::LoopPoint::of_chain(&declared, args.chain.as_deref(), "--loop")?;
    // Named, or the only one.
    let chain = args
        .chain
        .clone()
        .or_else(|| declared.chains.first().map(|c| c.scope.clone()))
        .unwrap_or_default();
    // The library refuses an unstable closed loop: margins are a distance to instability
    // only from a stable one.
    let m = analysis::loop_margins(&declared.model, &args.linear.options(), &point)?;
    for (quantity, value) in [
        ("gain_margin_db", m.gain_margin_db),
        ("phase_margin_deg", m.phase_margin_deg),
        ("crossover_hz", m.crossover_hz),
        ("phase_crossover_hz", m.phase_crossover_hz),
    ] {
        if let Some(value) = value.filter(|v| !v.is_finite()) {
            return Err(EmaError::NonFiniteResult {
                quantity: quantity.into(),
                value,
            }
            .into());
        }
    }
    if args.json {
        let object = serde_json::to_value(m)?;
        outln!("{}", serde_json::to_string_pretty(&object)?);
    } else {
        let show = |v: Option<f64>, unit: &str| {
            v.map_or("none in range".to_owned(), |v| format!("{v:.3} {unit}"))
        };
        if chain.is_empty() {
            outln!("position loop (broken at the position error, unity negative feedback)");
        } else {
            outln!(
                "position loop of {chain} (broken at its position error, unity negative feedback)"
            );
        }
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

//! What every command shares: the parameter options (`--model`, `--config`, `--set`), the
//! solver options, and the error a command returns, with the hint of which option to change.

use clap::Args;
use ema_solver::integrate::SolverError;
use ema_system::design::{Design, ParameterSets};
use ema_system::model_file::ModelFile;
use ema_system::output::RunInputs;
use ema_system::solver_choice::DEFAULT_FIXED_STEP;
use ema_system::{EmaError, EmaParameters, Method, SimulationOptions, SolverRequest};
use std::path::PathBuf;

/// Any error a command returns.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// `--model FILE`, `--config FILE` and repeatable `--set KEY=VALUE`, shared by every command.
#[derive(Debug, Args, Clone, Default)]
pub struct ParameterArgs {
    /// A model file (docs/models.md, e.g. models/redundant_pair.toml) instead of the
    /// reference actuator; the keys of --config and --set are then scoped by the model's
    /// parameter sets (`--set right.prsm.clearance=5e-5`; `[right.prsm]` in a file).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// A (partial) TOML parameter file over the defaults (with --model: the shared set's
    /// sections at the top, `[right.prsm]` for a set's).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Override one parameter by its dotted key, e.g. `--set prsm.clearance=5e-5`
    /// (repeatable, applied after --config; with --model, scoped: `right.prsm.clearance=5e-5`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub settings: Vec<String>,
}

impl ParameterArgs {
    /// The reference's parameters: the defaults, then the file, then each setting in order,
    /// validated as a whole. Refused with `--model`, whose parameters are sets
    /// ([`ParameterArgs::design`]).
    pub fn load(&self) -> Result<EmaParameters, EmaError> {
        if let Some(model) = &self.model {
            return Err(EmaError::InvalidOption {
                name: "--model".into(),
                value: model.display().to_string(),
                allowed: "no model file for this command: it runs the reference actuator only"
                    .into(),
            });
        }
        EmaParameters::from_layers(self.config.as_deref(), &self.settings)
    }

    /// What the command runs: the model file's design with --config and --set applied to its
    /// sets, or the reference on the layered parameters.
    pub fn design(&self) -> Result<Design, EmaError> {
        match self.model_file()? {
            None => Ok(Design::reference(&self.load()?)),
            Some((file, sets)) => Ok(file.design().with_parameters(sets)),
        }
    }

    /// The model file of `--model`, if given, and its parameter sets with --config and --set
    /// applied (instance-scoped keys).
    pub fn model_file(&self) -> Result<Option<(ModelFile, ParameterSets)>, EmaError> {
        let Some(path) = &self.model else {
            return Ok(None);
        };
        let file = ModelFile::load(path)?;
        let mut sets = file.parameters().clone();
        if let Some(config) = &self.config {
            sets.merge_toml_file(config)?;
        }
        let sets = sets.with_settings(&self.settings)?;
        Ok(Some((file, sets)))
    }

    /// The run's inputs so far: the model file and the parameter file, if any.
    pub fn inputs(&self) -> RunInputs {
        let mut inputs = RunInputs::new();
        if let Some(model) = &self.model {
            inputs.add("model file", model);
        }
        if let Some(config) = &self.config {
            inputs.add("parameter file", config);
        }
        inputs
    }
}

/// Wall-clock budget of every run the command line starts (each point of a sweep), s, unless
/// `--time-limit` says otherwise: five minutes, about five times what the default step budget
/// takes here, so that it only stops what the step budget cannot bound in time — a slow or
/// overloaded machine, a long profile written to a slow disk — with an error that says so,
/// instead of appearing to hang.
pub const DEFAULT_TIME_LIMIT_S: f64 = 300.0;

/// Integrator options shared by the commands that simulate.
#[derive(Debug, Args, Clone)]
pub struct SolverArgs {
    /// Integration method: `auto` (chosen per run: TR-BDF2 when the run is stiff, else
    /// Dormand–Prince), `adaptive` (Dormand–Prince 5(4)), `trbdf2` (L-stable TR-BDF2),
    /// `rosenbrock` (linearly implicit ROS34PW2), `rk4` (fixed step) or `ros2` (fixed-step,
    /// linearly implicit, L-stable; stable at a 1 ms step).
    #[arg(long, default_value = "auto")]
    pub method: String,
    /// Relative tolerance of the adaptive methods (default 1e-3; 1e-6 with adaptive, 3e-4 with
    /// rosenbrock).
    #[arg(long, allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the adaptive methods, SI units of the states (default 1e-6; 1e-9
    /// with adaptive, 3e-7 with rosenbrock).
    #[arg(long, allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Largest step of the adaptive methods, s (default none; 1e-3 with adaptive).
    #[arg(long, allow_hyphen_values = true)]
    pub max_step: Option<f64>,
    /// Step of the fixed-step methods (`rk4`, `ros2`), s.
    #[arg(long, default_value_t = DEFAULT_FIXED_STEP, allow_hyphen_values = true)]
    pub fixed_step: f64,
    /// Step budget, accepted + rejected steps (default 50000000); the run fails with an error
    /// saying so beyond it.
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Wall-clock budget of each run, s (default 300; `inf` for none); the run fails with an
    /// error saying so beyond it.
    #[arg(long, allow_hyphen_values = true)]
    pub time_limit: Option<f64>,
}

impl SolverArgs {
    /// The simulation options these arguments describe, each checked against its allowed
    /// range by the library; errors name the option as it is written on the command line.
    pub fn try_options(&self) -> Result<SimulationOptions, EmaError> {
        let request = SolverRequest {
            method: self.method.parse().map_err(flag_names)?,
            relative_tolerance: self.rtol,
            absolute_tolerance: self.atol,
            max_step: self.max_step,
            fixed_step: self.fixed_step,
            max_steps: self.max_steps,
            wall_clock_limit_s: Some(self.time_limit.unwrap_or(DEFAULT_TIME_LIMIT_S)),
        };
        request.options().map_err(flag_names)
    }
}

/// `error` with a solver option's name, as the library spells it, written as its flag
/// (`max_step` → `--max-step`).
fn flag_names(error: EmaError) -> EmaError {
    match error {
        EmaError::InvalidOption {
            name,
            value,
            allowed,
        } if SolverRequest::OPTION_NAMES.contains(&name.as_str()) => EmaError::InvalidOption {
            name: format!("--{}", name.replace('_', "-")),
            value,
            allowed,
        },
        other => other,
    }
}

/// A library error with a hint of what to do about it (which option raises the budget that
/// was hit): `ERROR; HINT` on one line.
#[derive(Debug)]
pub struct Hinted {
    error: EmaError,
    hint: String,
}

impl std::fmt::Display for Hinted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}; {}", self.error, self.hint)
    }
}

impl std::error::Error for Hinted {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&self.error)
    }
}

/// `error`, with a hint when it is a solver failure that an option can do something about,
/// and the library's names of the solver options replaced by their flags.
pub fn with_hint(error: EmaError, options: &SimulationOptions) -> CliError {
    let error = flag_names(error);
    if let EmaError::Diverged { .. } = error.root() {
        let hint = match options.method {
            Method::FixedStep(_) | Method::LinearlyImplicit(_) => {
                "use a smaller --fixed-step, or --method trbdf2"
            }
            Method::Auto | Method::Adaptive | Method::Rosenbrock | Method::TrBdf2 => {
                "tighten --rtol/--atol, or try --method trbdf2; check the parameters for \
                 extreme values"
            }
        };
        return Box::new(Hinted {
            error,
            hint: hint.to_owned(),
        });
    }
    let hint = match error.solver_error() {
        Some(stall) if ema_system::sanity::is_round_off_stall(stall) => Some(
            "raising --max-steps will not help: loosen --rtol/--atol, or check the parameters \
             for an extreme stiffness or mass"
                .to_owned(),
        ),
        Some(SolverError::StepBudgetExceeded { .. }) => Some(format!(
            "raise the budget with --max-steps (now {})",
            options.max_steps
        )),
        Some(SolverError::WallClockExceeded { .. }) => Some(format!(
            "raise the budget with --time-limit SECONDS (default {DEFAULT_TIME_LIMIT_S} s, \
             `inf` for none)"
        )),
        Some(SolverError::StepSizeUnderflow { .. }) => Some(
            "the tolerances cannot be met in floating point: loosen --rtol/--atol, or check \
             the parameters for an extreme stiffness or mass"
                .to_owned(),
        ),
        Some(SolverError::NonFiniteState { .. }) => Some(match options.method {
            Method::FixedStep(_) | Method::LinearlyImplicit(_) => {
                "the fixed step is probably too large for this system: use a smaller \
                 --fixed-step or --method auto"
                    .to_owned()
            }
            Method::Auto | Method::Adaptive | Method::Rosenbrock | Method::TrBdf2 => {
                "the model diverged: check the parameters for extreme values".to_owned()
            }
        }),
        _ => None,
    };
    match hint {
        Some(hint) => Box::new(Hinted { error, hint }),
        None => Box::new(error),
    }
}

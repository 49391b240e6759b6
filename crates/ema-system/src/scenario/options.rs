//! How a scenario is integrated: the method and its tolerances and budgets.

use ema_solver::integrate::{AdaptiveOptions, LinearSolver};

/// Default step budget of [`SimulationOptions`] (accepted + rejected steps): 370 times the
/// reference profile's 135 000, twice what the step scenario needs with the most extreme
/// parameters tested (`structure.nut_mass = 1e-3` with `prsm.contact_stiffness = 1e12`:
/// 22.6 million), yet spent in about a minute (1.2–1.7 µs per step at the dev profile's
/// opt-level 1), so that no run with the defaults goes on for long. A run that needs more
/// fails with [`SolverError::StepBudgetExceeded`].
///
/// [`SolverError::StepBudgetExceeded`]: ema_solver::integrate::SolverError::StepBudgetExceeded
pub const DEFAULT_MAX_STEPS: usize = 50_000_000;

/// Which integrator runs the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// The method is chosen per run (the default, [`ema_solver::integrate::Automatic`]):
    /// TR-BDF2 when the Jacobian at the start makes the run stiff over its span (the EMA's
    /// nut mode does for the 40 s profile), Dormand–Prince otherwise (the 2 s step); with
    /// the tolerances of [`SimulationOptions`].
    Auto,
    /// Dormand–Prince 5(4) with the tolerances of [`SimulationOptions`]; its converged
    /// tolerances are those of [`SimulationOptions::dormand_prince`].
    Adaptive,
    /// Classical RK4 with a fixed step, s.
    FixedStep(f64),
    /// The linearly implicit ROS34PW2 (L-stable W-method, order 3(2)) with the tolerances of
    /// [`SimulationOptions`]; its converged tolerances are those of
    /// [`SimulationOptions::rosenbrock`].
    Rosenbrock,
    /// TR-BDF2 (L-stable, order 2 with an embedded order-3 estimate, simplified Newton) with
    /// the tolerances of [`SimulationOptions`].
    TrBdf2,
    /// The fixed-step, linearly implicit, L-stable ROS2 with a new Jacobian every step, with a
    /// fixed step, s: one step per metric sample (1 ms for the profile) stays stable where RK4
    /// needs 0.1 ms.
    LinearlyImplicit(f64),
}

impl Method {
    /// The name `--method` and Python's `method=` take ([`crate::solver_choice`]).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Adaptive => "adaptive",
            Self::FixedStep(_) => "rk4",
            Self::Rosenbrock => "rosenbrock",
            Self::TrBdf2 => "trbdf2",
            Self::LinearlyImplicit(_) => "ros2",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How a scenario is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// The integrator.
    pub method: Method,
    /// Relative tolerance of the adaptive method.
    pub relative_tolerance: f64,
    /// Absolute tolerance of the adaptive method (states are SI: m, rad, A, V, N).
    pub absolute_tolerance: f64,
    /// Largest step, s.
    pub max_step: f64,
    /// Step budget (accepted + rejected; for the fixed-step method, checked before the run).
    pub max_steps: usize,
    /// Wall-clock budget, s (`None`: none; the step budget still bounds the run). A run that
    /// hits either budget fails with [`ema_solver::integrate::SolverError::StepBudgetExceeded`]
    /// or [`ema_solver::integrate::SolverError::WallClockExceeded`].
    pub wall_clock_limit_s: Option<f64>,
    /// Whether the right-hand side reads the command's slope (velocity feed-forward). Then the
    /// nodes of a profile are jumps of the right-hand side and the solver stops at each;
    /// otherwise they are kinks of a continuous command and it steps across them, stopping
    /// only where the command itself jumps. `true` by default (always correct);
    /// [`run_scenario`] sets it from the controller's parameters.
    ///
    /// [`run_scenario`]: super::run_scenario
    pub command_rate_used: bool,
    /// How the implicit methods solve their iteration matrix: dense, sparse, or chosen from
    /// the model's size and structure (the default; the statistics' `sparse_factorisations`
    /// say which ran).
    pub linear_solver: LinearSolver,
}

impl Default for SimulationOptions {
    /// The automatic method at tolerances at which every reported metric is converged:
    /// tightening both tenfold changes none by more than 0.1 % (checked by a test): rtol 1e-3,
    /// atol 1e-6, no largest step (breakpoints and the metric grid's dense output need none).
    /// Step budget [`DEFAULT_MAX_STEPS`]; no wall-clock budget, so that whether a run succeeds
    /// does not depend on the machine (the `ema` command adds one).
    fn default() -> Self {
        Self {
            method: Method::Auto,
            relative_tolerance: 1e-3,
            absolute_tolerance: 1e-6,
            max_step: f64::INFINITY,
            max_steps: DEFAULT_MAX_STEPS,
            wall_clock_limit_s: None,
            command_rate_used: true,
            linear_solver: LinearSolver::Automatic,
        }
    }
}

impl SimulationOptions {
    /// The options of [`Method::Adaptive`] (Dormand–Prince) at which every metric is converged
    /// (tightening both tolerances tenfold changes none by more than 0.5 %, checked by a
    /// test): rtol 1e-6, atol 1e-9, largest step 1 ms.
    pub fn dormand_prince() -> Self {
        Self {
            method: Method::Adaptive,
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            max_step: 1e-3,
            ..Self::default()
        }
    }

    /// The options of [`Method::TrBdf2`]: those of the default, with the method named.
    pub fn trbdf2() -> Self {
        Self {
            method: Method::TrBdf2,
            ..Self::default()
        }
    }

    /// The options of [`Method::Rosenbrock`] at which every metric is converged (tightening
    /// both tolerances tenfold changes none by more than 0.5 %, checked by a test): rtol 3e-4,
    /// atol 3e-7, no largest step (the command's breakpoints bound it).
    pub fn rosenbrock() -> Self {
        Self {
            method: Method::Rosenbrock,
            relative_tolerance: 3e-4,
            absolute_tolerance: 3e-7,
            max_step: f64::INFINITY,
            ..Self::default()
        }
    }

    /// The Dormand–Prince options these simulation options describe.
    pub fn adaptive_options(&self) -> AdaptiveOptions {
        AdaptiveOptions {
            relative_tolerance: self.relative_tolerance,
            absolute_tolerance: self.absolute_tolerance,
            max_step: self.max_step,
            initial_step: None,
            max_steps: self.max_steps,
            wall_clock_limit_s: self.wall_clock_limit_s,
        }
    }
}

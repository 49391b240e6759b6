//! The spec's scenarios (`step`, `profile`), their metrics, and how a run is configured.
//!
//! Metrics are evaluated while the solver runs, from its dense output on a uniform grid
//! (0.1 ms for `step`, 1 ms for `profile`), so a run of any length needs constant memory.

mod accumulators;
mod metrics;
mod options;
mod run;
mod setup;
mod solve;
mod trace;

pub use accumulators::{MetricAccumulator, ProfileAccumulator, StepAccumulator};
pub use metrics::{
    MetricNames, MetricStates, Metrics, ProfileMetrics, StepMetrics, scenario_metrics,
};
pub use options::{DEFAULT_MAX_STEPS, Method, SimulationOptions};
pub use run::{ChainMetrics, ModelRun, RunReport, run_declared, run_design_scenario, run_scenario};
pub use setup::{
    MAX_PROFILE_DURATION_S, PROFILE_SAMPLE_INTERVAL, RESIDUAL_WINDOW, SETTLING_BAND,
    STEP_AMPLITUDE, STEP_DURATION, STEP_SAMPLE_INTERVAL, STEP_TIME, Scenario, ScenarioSetup,
    scenario_setup,
};
pub use solve::{solve_scenario, solve_scenario_span, solve_scenario_with_breakpoints};
pub use trace::{NoTrace, TraceSink};

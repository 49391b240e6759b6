//! Physical sanity of a run: what is refused before it starts (a fixed step that cannot be
//! stable, a largest step that cannot finish), what stops it as *diverged* (a state far beyond
//! any plausible bound), and which results are not results (non-finite metrics).
//!
//! The bounds are looked up by state name ([`OdeSystem::state_name`]), not by position, so
//! that they follow the model's layout whatever it becomes; a state whose name has no bound
//! is not checked.

use crate::command::Command;
use crate::design::{ChainKind, DeclaredModel};
use crate::error::{EmaError, format_number};
use crate::linear::LinearOptions;
use crate::parameters::EmaParameters;
use crate::scenario::{Method, Metrics, ScenarioSetup, SimulationOptions};
use ema_solver::c64;
use ema_solver::integrate::{Observer, SolverError};
use ema_solver::linear::modal_analysis;
use ema_solver::model::{Model, StateKind};
use ema_solver::system::OdeSystem;

/// How far beyond its physical scale a state must go before the run is declared diverged: a
/// hundred times. A run that is merely aggressive (a current at its limit, a position
/// overshooting by 50 %) stays far inside; a numerical divergence grows without bound and
/// crosses it within a few steps.
pub const DIVERGENCE_FACTOR: f64 = 100.0;

/// Smallest position scale, m: the bound on positions is [`DIVERGENCE_FACTOR`] times the
/// larger of the command's peak and this (1 m is beyond the stroke of any aircraft actuator).
pub const MIN_POSITION_SCALE_M: f64 = 0.01;

/// A plausible bound on one state.
#[derive(Debug, Clone, PartialEq)]
pub struct StateBound {
    /// Index in the state vector.
    pub index: usize,
    /// The state's name.
    pub name: String,
    /// Largest plausible |value|, SI.
    pub bound: f64,
    /// Unit of the state, for messages.
    pub unit: &'static str,
    /// What the bound is made of, for messages.
    pub basis: String,
}

/// The bounds that a sane run of `system` (the actuator of `parameters`, following `command`)
/// stays within: the winding current, the motor speed and angle, and every position.
///
/// * `current`: [`DIVERGENCE_FACTOR`] × the larger of the current limit and the stall current
///   `voltage_limit / resistance` (with the limits, no larger current can be driven);
/// * `motor_speed`: × the no-load speed `voltage_limit / Ke`;
/// * `*_position`: × the larger of the command's peak |x_cmd| and [`MIN_POSITION_SCALE_M`];
/// * `motor_angle`: that position bound over the travel per motor radian.
pub fn state_bounds<S: OdeSystem + ?Sized>(
    system: &S,
    parameters: &EmaParameters,
    command: &Command,
) -> Vec<StateBound> {
    let motor = &parameters.motor;
    let controller = &parameters.controller;
    let (low, high) = command.range();
    let position_scale = low.abs().max(high.abs()).max(MIN_POSITION_SCALE_M);
    let position_bound = DIVERGENCE_FACTOR * position_scale;
    let stall_current = controller.voltage_limit / motor.resistance;
    let current_bound = DIVERGENCE_FACTOR * controller.current_limit.max(stall_current);
    let speed_bound = DIVERGENCE_FACTOR * controller.voltage_limit / motor.back_emf_constant;
    let angle_bound = position_bound / parameters.travel_per_motor_radian();
    let factor = format_number(DIVERGENCE_FACTOR);
    let mut bounds = Vec::new();
    for index in 0..system.dimension() {
        let name = system.state_name(index);
        let (bound, unit, basis) = match name {
            "motor_current" => (
                current_bound,
                "A",
                format!(
                    "{factor} × the larger of the current limit and the stall current \
                     voltage_limit/resistance"
                ),
            ),
            "motor_speed" => (
                speed_bound,
                "rad/s",
                format!("{factor} × the no-load speed voltage_limit/Ke"),
            ),
            "motor_angle" => (
                angle_bound,
                "rad",
                format!("{factor} × the command's peak over the travel per motor radian"),
            ),
            other if other.ends_with("_position") => (
                position_bound,
                "m",
                format!(
                    "{factor} × the larger of the command's peak and {} m",
                    format_number(MIN_POSITION_SCALE_M)
                ),
            ),
            _ => continue,
        };
        if bound.is_finite() && bound > 0.0 {
            bounds.push(StateBound {
                index,
                name: name.to_owned(),
                bound,
                unit,
                basis,
            });
        }
    }
    bounds
}

/// The bounds a sane run of the declared model `declared` following `command` stays within:
/// those of [`state_bounds`] on each chain's current, motor speed and angle (from that chain's
/// parameters), and the position bound on every position of the model. For the reference they
/// are [`state_bounds`]'s, state for state.
pub fn model_state_bounds(declared: &DeclaredModel, command: &Command) -> Vec<StateBound> {
    let model = &declared.model;
    let (low, high) = command.range();
    let position_scale = low.abs().max(high.abs()).max(MIN_POSITION_SCALE_M);
    let position_bound = DIVERGENCE_FACTOR * position_scale;
    let factor = format_number(DIVERGENCE_FACTOR);
    let mut bounds: Vec<StateBound> = Vec::new();
    for chain in &declared.chains {
        let p = &chain.parameters;
        let motor = &p.motor;
        let controller = &p.controller;
        let stall_current = controller.voltage_limit / motor.resistance;
        let travel_per_radian = match chain.kind {
            ChainKind::Geared => p.travel_per_motor_radian(),
            ChainKind::DirectDrive => ema_prsm::travel_per_motor_radian(p.prsm.lead, 1.0),
        };
        let h = &chain.handle;
        for (index, bound, unit, basis) in [
            (
                h.motor.current.index(),
                DIVERGENCE_FACTOR * controller.current_limit.max(stall_current),
                "A",
                format!(
                    "{factor} × the larger of the current limit and the stall current \
                     voltage_limit/resistance"
                ),
            ),
            (
                h.motor.rotor.speed_state().index(),
                DIVERGENCE_FACTOR * controller.voltage_limit / motor.back_emf_constant,
                "rad/s",
                format!("{factor} × the no-load speed voltage_limit/Ke"),
            ),
            (
                h.motor.rotor.angle_state().index(),
                position_bound / travel_per_radian,
                "rad",
                format!("{factor} × the command's peak over the travel per motor radian"),
            ),
        ] {
            bounds.push(StateBound {
                index,
                name: model.state_names().get(index).cloned().unwrap_or_default(),
                bound,
                unit,
                basis,
            });
        }
    }
    for (index, state) in model.states().iter().enumerate() {
        if state.kind == StateKind::Position && state.name.ends_with("_position") {
            bounds.push(StateBound {
                index,
                name: state.name.clone(),
                bound: position_bound,
                unit: "m",
                basis: format!(
                    "{factor} × the larger of the command's peak and {} m",
                    format_number(MIN_POSITION_SCALE_M)
                ),
            });
        }
    }
    bounds.retain(|b| b.bound.is_finite() && b.bound > 0.0);
    bounds.sort_by_key(|b| b.index);
    bounds
}

/// The first state seen beyond its bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    /// The bound crossed.
    pub bound: StateBound,
    /// When, s.
    pub time: f64,
    /// The value there, SI.
    pub value: f64,
}

impl Divergence {
    /// The error reporting it.
    pub fn into_error(self) -> EmaError {
        EmaError::Diverged {
            state: self.bound.name,
            time: self.time,
            value: self.value,
            bound: self.bound.bound,
            unit: self.bound.unit,
            basis: self.bound.basis,
        }
    }
}

/// An observer that passes every sample on to `inner` and remembers the first state beyond
/// its [`StateBound`]; [`DivergenceWatch::verdict`] then turns a run that diverged into
/// [`EmaError::Diverged`], whether the solver finished or stopped on a non-finite value.
pub struct DivergenceWatch<O> {
    inner: O,
    bounds: Vec<StateBound>,
    /// Each state's bound by state index (infinite where none): one pass over the state per
    /// sample, which the compiler vectorises; `bounds` is read only when it fails.
    limits: Vec<f64>,
    divergence: Option<Divergence>,
}

impl<O: Observer> DivergenceWatch<O> {
    /// Watches the states of `bounds` ([`state_bounds`]) while `inner` observes.
    pub fn new(bounds: Vec<StateBound>, inner: O) -> Self {
        let size = bounds.iter().map(|b| b.index + 1).max().unwrap_or(0);
        let mut limits = vec![f64::INFINITY; size];
        for bound in &bounds {
            if let Some(limit) = limits.get_mut(bound.index) {
                *limit = limit.min(bound.bound);
            }
        }
        Self {
            inner,
            bounds,
            limits,
            divergence: None,
        }
    }

    /// The first bound, in the order of `bounds`, that `state` is beyond (or NaN at).
    fn first_crossed(&self, state: &[f64]) -> Option<(&StateBound, f64)> {
        // NaN is beyond every bound too: `!(|x| ≤ b)` holds for it.
        let within = state
            .iter()
            .zip(&self.limits)
            .fold(true, |within, (x, limit)| within & (x.abs() <= *limit));
        if within {
            return None;
        }
        self.bounds.iter().find_map(|bound| {
            let value = *state.get(bound.index)?;
            (value.is_nan() || value.abs() > bound.bound).then_some((bound, value))
        })
    }

    /// The first divergence seen, if any.
    pub fn divergence(&self) -> Option<&Divergence> {
        self.divergence.as_ref()
    }

    /// `result`, unless a state left its bound: then the divergence, which explains a later
    /// non-finite state better than the solver can.
    pub fn verdict<T>(self, result: Result<T, EmaError>) -> Result<T, EmaError> {
        match self.divergence {
            Some(divergence) => match &result {
                Ok(_) => Err(divergence.into_error()),
                Err(error) if matches!(error.root(), EmaError::Solver(_)) => {
                    Err(divergence.into_error())
                }
                Err(_) => result,
            },
            None => result,
        }
    }
}

impl<O: Observer> Observer for DivergenceWatch<O> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        // A NaN stops the solver too; the divergence names the state first.
        if self.divergence.is_none()
            && let Some((bound, value)) = self.first_crossed(state)
        {
            self.divergence = Some(Divergence {
                bound: bound.clone(),
                time,
                value,
            });
        }
        self.inner.observe(time, state);
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.inner.observe_step(time, state);
    }
}

/// `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`, the stability function of the classical RK4: a linear
/// mode `λ` stepped with `h` is multiplied by `R(hλ)` each step.
pub fn rk4_amplification(z: c64) -> c64 {
    let one = c64::new(1.0, 0.0);
    one + z * (one + z * (c64::new(0.5, 0.0) + z * (c64::new(1.0 / 6.0, 0.0) + z / 24.0)))
}

/// The fastest decaying eigenvalue, in the sense of RK4's stability, of the linearised closed
/// loop of `parameters` at rest, with the gear losses and the regularised friction kept (they
/// add the stiffest terms of the nonlinear model) and the contact closed.
fn closed_loop_eigenvalues(parameters: &EmaParameters) -> Result<Vec<c64>, EmaError> {
    let (model, _) = crate::actuator::reference_model(parameters)?;
    model_eigenvalues(&model)
}

/// The eigenvalues of `model` linearised at rest with the gear losses and the regularised
/// friction kept and the contact closed (see [`closed_loop_eigenvalues`]).
fn model_eigenvalues(model: &Model) -> Result<Vec<c64>, EmaError> {
    let options = LinearOptions {
        ideal_gear: false,
        remove_friction: false,
        ..LinearOptions::default()
    };
    let model = crate::analysis::state_space(model, &options, None, &[])?;
    let analysis = modal_analysis(&model, &[])?;
    Ok(analysis
        .modes
        .iter()
        .map(|mode| mode.eigenvalue)
        .chain(
            analysis
                .real_poles
                .iter()
                .map(|p| c64::new(p.eigenvalue, 0.0)),
        )
        .collect())
}

/// Largest step for which RK4 is stable on the decaying eigenvalue `lambda` (`|R(hλ)| ≤ 1`),
/// found by bisection along the ray `hλ` from the origin, s; `None` when it does not decay.
fn rk4_step_limit_for(lambda: c64) -> Option<f64> {
    if lambda.re.is_nan() || lambda.re >= 0.0 || !lambda.norm().is_finite() {
        return None;
    }
    // |R| > 1 beyond |z| = 3 on every ray into the left half-plane (the region's farthest
    // point, on the real axis, is at 2.785).
    let mut stable = 0.0;
    let mut unstable = 3.0 / lambda.norm();
    for _ in 0..60 {
        let h = 0.5 * (stable + unstable);
        if rk4_amplification(lambda * h).norm() <= 1.0 {
            stable = h;
        } else {
            unstable = h;
        }
    }
    Some(stable)
}

/// The eigenvalue of `eigenvalues` that limits RK4's stable step most, with that limit, s;
/// `None` when no eigenvalue decays (stability sets no limit).
fn rk4_limiting_eigenvalue(eigenvalues: &[c64]) -> Option<(c64, f64)> {
    eigenvalues
        .iter()
        .filter_map(|&lambda| rk4_step_limit_for(lambda).map(|limit| (lambda, limit)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// Largest step for which RK4 is stable on every decaying eigenvalue of `eigenvalues`
/// (`|R(hλ)| ≤ 1`), s; `None` when no eigenvalue decays (no limit from stability).
pub fn rk4_stable_step_limit(eigenvalues: &[c64]) -> Option<f64> {
    rk4_limiting_eigenvalue(eigenvalues).map(|(_, limit)| limit)
}

/// Refuses a fixed step that RK4 cannot keep stable on this actuator: one beyond the largest
/// stable step of some decaying eigenvalue λ of the linearised closed loop (`|R(hλ)| > 1`).
/// Such a run grows geometrically from the first step and ends in currents of 1e11 A or a
/// non-finite state. Unstable eigenvalues of the model itself (Re λ > 0) are not the step's
/// fault and are left to the run.
pub fn check_fixed_step(parameters: &EmaParameters, step: f64) -> Result<(), EmaError> {
    check_fixed_step_with(&closed_loop_eigenvalues(parameters)?, step)
}

/// [`check_fixed_step`] against the eigenvalues `eigenvalues`.
fn check_fixed_step_with(eigenvalues: &[c64], step: f64) -> Result<(), EmaError> {
    let Some((lambda, limit)) = rk4_limiting_eigenvalue(eigenvalues) else {
        return Ok(());
    };
    let amplification = rk4_amplification(lambda * step).norm();
    if step <= limit || amplification <= 1.0 {
        return Ok(());
    }
    Err(EmaError::InvalidOption {
        name: "fixed_step".into(),
        value: format!("{} s", format_number(step)),
        allowed: format!(
            "at most {} s: the classical RK4 is unstable beyond it on this system (its \
             eigenvalue λ = {}{}{}i 1/s, {} Hz, grows by |R(hλ)| = {} per step at this step); \
             use a smaller step or an adaptive method (rosenbrock for stiff systems)",
            format_number(limit),
            format_number(lambda.re),
            if lambda.im < 0.0 { " − " } else { " + " },
            format_number(lambda.im.abs()),
            format_number(lambda.norm() / std::f64::consts::TAU),
            format_number(amplification)
        ),
    })
}

/// Refuses a largest step that could never finish the run: a step below the round-off of the
/// time at the end of the run (there `t + h == t`, and the run would stall until the budget
/// is spent), or one that needs more than the step budget (`end_time / max_step` steps at
/// least): that is [`SolverError::StepBudgetExceeded`] at t = 0, as for a fixed step.
pub fn check_step_limits(options: &SimulationOptions, end_time: f64) -> Result<(), EmaError> {
    if matches!(options.method, Method::FixedStep(_)) || !options.max_step.is_finite() {
        return Ok(());
    }
    let max_step = options.max_step;
    let bad = |allowed: String| EmaError::InvalidOption {
        name: "max_step".into(),
        value: format!("{} s", format_number(max_step)),
        allowed,
    };
    let round_off = 4.0 * f64::EPSILON * end_time.abs();
    if max_step <= round_off {
        return Err(bad(format!(
            "> {} s: a smaller step is below the round-off of t = {} s, so the run could not \
             advance",
            format_number(round_off),
            format_number(end_time)
        )));
    }
    // Each step is at most `max_step`, so the run needs at least this many: when the budget
    // is smaller, refuse now (as for the fixed step) instead of after spending it.
    if end_time / max_step > options.max_steps as f64 {
        return Err(EmaError::Solver(SolverError::StepBudgetExceeded {
            time: 0.0,
            step: max_step,
            max_steps: options.max_steps,
        }));
    }
    Ok(())
}

/// Every check that can be made before a run of `model` starts: the largest step against
/// the run's length and the budget, and a fixed step against the fastest eigenvalue of its
/// closed loop.
pub fn check_before_model_run(
    model: &Model,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
) -> Result<(), EmaError> {
    check_step_limits(options, setup.end_time)?;
    if let Method::FixedStep(step) = options.method
        && step.is_finite()
        && step > 0.0
    {
        check_fixed_step_with(&model_eigenvalues(model)?, step)?;
    }
    Ok(())
}

/// Refuses a tolerance whose draws are bounded (a uniform distribution, a truncated normal)
/// by a value its parameter refuses (a stiffness to 1e300 N/m, a negative mass): every
/// sample there would fail, so the study is refused before it runs, naming the bound. An
/// unbounded normal is not refused: its tails may fail a few samples, which say so.
pub fn check_tolerance_bounds(
    base: &EmaParameters,
    tolerances: &crate::monte_carlo::ToleranceSet,
) -> Result<(), EmaError> {
    check_tolerance_bounds_for(&crate::design::ParameterSets::single(*base), tolerances)
}

/// As [`check_tolerance_bounds`] for a design's parameter sets (scoped keys).
pub fn check_tolerance_bounds_for(
    base: &crate::design::ParameterSets,
    tolerances: &crate::monte_carlo::ToleranceSet,
) -> Result<(), EmaError> {
    use crate::monte_carlo::Distribution;
    for tolerance in tolerances.tolerances() {
        let (what, (lower, upper)) = match tolerance.distribution {
            Distribution::Uniform { lower, upper } => ("lower/upper", (lower, upper)),
            Distribution::Normal {
                truncation: Some(bounds),
                ..
            } => ("truncate", bounds),
            Distribution::Normal { .. } => continue,
        };
        for bound in [lower, upper] {
            let mut probe = base.clone();
            if let Err(error) = probe.set_number(&tolerance.key, bound) {
                return Err(EmaError::InvalidOption {
                    name: format!("tolerance of {}: {what}", tolerance.key),
                    value: crate::error::format_number(bound),
                    allowed: format!(
                        "values the parameter takes, since the draws reach it ({})",
                        error.root()
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Refuses what a plain scenario run cannot honour: `thermal.enabled`, since the plain
/// scenarios are the spec's model and the winding's thermal network (two more states, hours
/// of time constant, its ambient and insulation limits) runs in a mission run. Without this,
/// such a run would fail later as a divergence, blaming the parameters.
pub fn check_plain_run(parameters: &EmaParameters) -> Result<(), EmaError> {
    if parameters.thermal.enabled {
        return Err(EmaError::InvalidOption {
            name: "thermal.enabled".into(),
            value: "true".into(),
            allowed: "false in a plain scenario run: the winding's thermal network runs in a \
                      mission run (`ema simulate --thermal`, or \
                      `ema_system::mission::run_mission`)"
                .into(),
        });
    }
    Ok(())
}

/// Every check that can be made before a scenario starts: the largest step against the run's
/// length and the budget, and a fixed step against the fastest eigenvalue.
pub fn check_before_run(
    parameters: &EmaParameters,
    setup: &ScenarioSetup,
    options: &SimulationOptions,
) -> Result<(), EmaError> {
    check_step_limits(options, setup.end_time)?;
    if let Method::FixedStep(step) = options.method
        && step.is_finite()
        && step > 0.0
    {
        check_fixed_step(parameters, step)?;
    }
    Ok(())
}

/// Why the relative error of a profile run is undefined, when it is: its command is constant,
/// so there is no range to relate the error to (the metric is NaN).
pub fn relative_error_undefined_reason(metrics: &Metrics) -> Option<&'static str> {
    match metrics {
        Metrics::Profile(m) if m.relative_error.is_nan() && m.max_error_m.is_finite() => Some(
            "the command is constant (its range is 0 m), so there is no range to relate the \
             error to",
        ),
        _ => None,
    }
}

/// Refuses metrics that are not numbers: every reported quantity must be finite, except a
/// relative error that is undefined ([`relative_error_undefined_reason`]).
pub fn check_metrics(metrics: &Metrics) -> Result<(), EmaError> {
    let relative_error_defined = relative_error_undefined_reason(metrics).is_none();
    let quantities = crate::scenario::scenario_metrics(metrics)
        .into_iter()
        .filter(|&(quantity, _)| quantity != "relative_error" || relative_error_defined);
    for (quantity, value) in quantities {
        if let Some(value) = value
            && !value.is_finite()
        {
            return Err(EmaError::NonFiniteResult {
                quantity: quantity.to_owned(),
                value,
            });
        }
    }
    Ok(())
}

pub use crate::error::is_round_off_stall;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Actuator;

    #[test]
    fn rk4_stability_limit_on_the_real_and_imaginary_axes() {
        // Known boundary points of RK4's stability region: −2.785293563 on the real axis and
        // ±2√2 on the imaginary axis.
        let real = rk4_stable_step_limit(&[c64::new(-1.0, 0.0)]).unwrap();
        assert!((real - 2.785_293_563).abs() < 1e-8, "{real}");
        // A lightly damped pair just left of the imaginary axis: close to 2√2/|λ|.
        let lambda = c64::new(-1e-9, 1000.0);
        let limit = rk4_stable_step_limit(&[lambda]).unwrap();
        assert!((limit * 1000.0 - 2.0 * 2f64.sqrt()).abs() < 1e-3, "{limit}");
        // The tightest eigenvalue decides; growing ones do not count.
        let both = rk4_stable_step_limit(&[c64::new(-1.0, 0.0), c64::new(-10.0, 0.0)]).unwrap();
        assert!((both - 0.278_529_356_3).abs() < 1e-9);
        assert_eq!(rk4_stable_step_limit(&[c64::new(5.0, 1.0)]), None);
    }

    #[test]
    fn the_default_fixed_step_passes_and_a_large_one_is_refused() {
        let parameters = EmaParameters::default();
        check_fixed_step(&parameters, 1e-4).unwrap();
        let err = check_fixed_step(&parameters, 3.0).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("fixed_step") && text.contains("unstable"),
            "{text}"
        );
    }

    #[test]
    fn a_largest_step_that_cannot_finish_is_refused() {
        let mut options = SimulationOptions {
            max_step: 1e-300,
            ..SimulationOptions::default()
        };
        let err = check_step_limits(&options, 2.0).unwrap_err();
        assert!(err.to_string().contains("round-off"), "{err}");
        options.max_step = 1e-9;
        let err = check_step_limits(&options, 2.0).unwrap_err();
        assert!(
            matches!(
                err.solver_error(),
                Some(SolverError::StepBudgetExceeded { time, .. }) if *time == 0.0
            ),
            "{err}"
        );
        // 2 s / 1e-7 s = 2e7 steps: within the default budget of 5e7.
        options.max_step = 1e-7;
        check_step_limits(&options, 2.0).unwrap();
        options.max_step = f64::INFINITY;
        check_step_limits(&options, 2.0).unwrap();
    }

    #[test]
    fn bounds_follow_the_state_names_and_catch_a_runaway_state() {
        let parameters = EmaParameters::default();
        let command = Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        };
        let actuator = Actuator::new(&parameters, command.clone()).unwrap();
        let bounds = state_bounds(&actuator, &parameters, &command);
        let names: Vec<&str> = bounds.iter().map(|b| b.name.as_str()).collect();
        for name in [
            "motor_current",
            "motor_speed",
            "motor_angle",
            "rod_position",
        ] {
            assert!(names.contains(&name), "{name} has no bound: {names:?}");
        }
        let current = bounds.iter().find(|b| b.name == "motor_current").unwrap();
        let limit = parameters.controller.current_limit;
        assert!(current.bound >= DIVERGENCE_FACTOR * limit);

        let mut seen = 0;
        let mut watch = DivergenceWatch::new(bounds.clone(), |_: f64, _: &[f64]| seen += 1);
        let mut state = vec![0.0; actuator.dimension()];
        watch.observe(0.0, &state);
        state[current.index] = 0.5 * current.bound;
        watch.observe(0.1, &state);
        assert!(watch.divergence().is_none());
        state[current.index] = -2.0 * current.bound;
        watch.observe(0.2, &state);
        let divergence = watch.divergence().unwrap().clone();
        assert_eq!(divergence.bound.name, "motor_current");
        assert_eq!(divergence.time, 0.2);
        let err = watch.verdict(Ok(())).unwrap_err();
        assert!(err.to_string().contains("diverged"), "{err}");
        assert!(err.to_string().contains("`motor_current`"), "{err}");
        assert_eq!(seen, 3);
    }

    #[test]
    fn a_run_past_the_step_limit_is_stopped_as_diverged_naming_the_state() {
        // RK4 at 1 ms, beyond the 0.3 ms limit: without the watch the solver stops on a
        // non-finite motor speed at t ≈ 0.235 s; the watch names the first state that
        // leaves its bound, earlier.
        let parameters = EmaParameters::default();
        let setup = crate::scenario::scenario_setup(crate::scenario::Scenario::Step, None).unwrap();
        let actuator = Actuator::new(&parameters, setup.command.clone()).unwrap();
        let options = SimulationOptions {
            method: Method::FixedStep(1e-3),
            ..SimulationOptions::default()
        };
        assert!(check_before_run(&parameters, &setup, &options).is_err());
        let bounds = state_bounds(&actuator, &parameters, &setup.command);
        let mut watch = DivergenceWatch::new(bounds, |_: f64, _: &[f64]| {});
        let solved = crate::scenario::solve_scenario(&actuator, &setup, &options, &mut watch);
        let err = watch.verdict(solved).unwrap_err();
        let EmaError::Diverged {
            state, time, value, ..
        } = &err
        else {
            panic!("{err}");
        };
        assert!(*time < 0.235, "{err}");
        assert!(!state.is_empty() && value.abs() > 0.0, "{err}");
        assert!(err.to_string().contains("smaller step"), "{err}");
    }

    #[test]
    fn undefined_and_non_finite_metrics() {
        let profile = |relative_error: f64, rms_error_m: f64| {
            Metrics::Profile(crate::scenario::ProfileMetrics {
                max_error_m: 1e-3,
                relative_error,
                rms_error_m,
                peak_current_a: 1.0,
                peak_speed_rad_s: 1.0,
            })
        };
        let constant = profile(f64::NAN, 1e-4);
        assert!(relative_error_undefined_reason(&constant).is_some());
        check_metrics(&constant).unwrap();
        let err = check_metrics(&profile(0.1, f64::INFINITY)).unwrap_err();
        assert!(err.to_string().contains("rms_error_m"), "{err}");
        assert!(relative_error_undefined_reason(&profile(0.1, 1e-4)).is_none());
    }
}

//! The bounds a run's states must stay inside: a hundred times each state's physical scale,
//! looked up by state name.

use crate::command::Command;
use crate::design::{ChainKind, DeclaredModel};
use crate::error::format_number;
use crate::parameters::EmaParameters;
use ema_solver::model::StateKind;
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

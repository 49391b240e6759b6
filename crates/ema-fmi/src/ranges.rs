//! What the FMU accepts and what it hands back: the physical range of its inputs (by their
//! quantity) and solver tolerances (checked at the set call), the parameters its model can
//! run, and the finiteness of every derivative and output it computes.

use crate::error::FmuError;
use crate::model::InputKind;
use ema_solver::model::Model;
use ema_system::command::MAX_PROFILE_COMMAND_MM;
use ema_system::design::ParameterSets;
use ema_system::error::format_number;
use ema_system::gust::MAX_GUST_FORCE_N;

/// Largest |position_command|, m: the limit of `ema simulate`'s profiles (10 m, beyond the
/// stroke of any aircraft actuator).
pub const MAX_POSITION_COMMAND_M: f64 = MAX_PROFILE_COMMAND_MM * 1e-3;
/// Largest |external_force|, N: the limit of a gust file (10 MN, beyond any control surface's
/// hinge load).
pub const MAX_EXTERNAL_FORCE_N: f64 = MAX_GUST_FORCE_N;
/// Largest |command_rate|, m/s: the largest command over a millisecond.
pub const MAX_COMMAND_RATE_M_S: f64 = MAX_POSITION_COMMAND_M / 1e-3;
/// The relative tolerances the integrator can meet and still mean something: above 10 % the
/// error control passes anything; below 1e-12 it cannot be met in floating point.
pub const RELATIVE_TOLERANCE_RANGE: (f64, f64) = (1e-12, 0.1);
/// The absolute tolerances, in the states' SI units: at most 1 mm of travel (the states'
/// nominal), at least 1e-15.
pub const ABSOLUTE_TOLERANCE_RANGE: (f64, f64) = (1e-15, 1e-3);

fn out_of(name: &str, value: f64, lower: f64, upper: f64, unit: &str) -> FmuError {
    FmuError::OutOfRange {
        name: name.to_owned(),
        value: format_number(value),
        allowed: format!(
            "from {} to {}{unit}",
            format_number(lower),
            format_number(upper)
        ),
    }
}

/// Refuses an input `name` of quantity `kind` beyond its physical range (it is finite
/// already).
pub fn check_input(name: &str, kind: InputKind, value: f64) -> Result<(), FmuError> {
    let (limit, unit) = match kind {
        InputKind::Length => (MAX_POSITION_COMMAND_M, " m"),
        InputKind::Force => (MAX_EXTERNAL_FORCE_N, " N"),
        InputKind::Velocity => (MAX_COMMAND_RATE_M_S, " m/s"),
    };
    if value.abs() <= limit {
        Ok(())
    } else {
        Err(out_of(name, value, -limit, limit, unit))
    }
}

/// Refuses a solver tolerance outside the range the integrator can honour.
pub fn check_tolerance(name: &str, value: f64, relative: bool) -> Result<(), FmuError> {
    let ((lower, upper), unit) = if relative {
        (RELATIVE_TOLERANCE_RANGE, "")
    } else {
        (ABSOLUTE_TOLERANCE_RANGE, " (SI units of the states)")
    };
    if (lower..=upper).contains(&value) {
        Ok(())
    } else {
        Err(out_of(name, value, lower, upper, unit))
    }
}

/// Refuses parameters the FMU's model cannot run: the winding's thermal network adds two
/// states per chain that the model description does not have.
pub fn check_parameters(sets: &ParameterSets) -> Result<(), FmuError> {
    for scope in sets.scopes() {
        let name = if scope.is_empty() {
            THERMAL_SWITCH.to_owned()
        } else {
            format!("{scope}.{THERMAL_SWITCH}")
        };
        check_switch(THERMAL_SWITCH, &name, sets.get(scope)?.thermal.enabled)?;
    }
    Ok(())
}

/// The switch the FMU cannot honour.
const THERMAL_SWITCH: &str = "thermal.enabled";

/// Refuses, at the set call, a switch the FMU's model cannot honour: `local` is its key in
/// its set, `name` the variable (`left.thermal.enabled`).
pub fn check_switch(local: &str, name: &str, value: bool) -> Result<(), FmuError> {
    if local == THERMAL_SWITCH && value {
        return Err(FmuError::OutOfRange {
            name: name.into(),
            value: "true".into(),
            allowed: "false: the FMU is the model without the winding's thermal network (its \
                      two states are not in the model description, the 14-state model for the \
                      reference); run the thermal model with `ema simulate --thermal`"
                .into(),
        });
    }
    Ok(())
}

/// Refuses a non-finite derivative or output, naming it and the state and inputs that gave
/// it.
pub fn check_evaluation(
    model: &Model,
    time: f64,
    state: &[f64],
    inputs: &[f64],
    derivatives: &[f64],
    signals: &[f64],
) -> Result<(), FmuError> {
    let bad = derivatives
        .iter()
        .zip(model.state_names())
        .map(|(v, n)| (v, format!("the derivative of {n}")))
        .chain(
            signals
                .iter()
                .zip(model.signal_names())
                .map(|(v, n)| (v, format!("output {n}"))),
        )
        .find(|(v, _)| !v.is_finite());
    let Some((value, what)) = bad else {
        return Ok(());
    };
    let listed = |values: &[f64], names: &[String]| {
        names
            .iter()
            .zip(values)
            .map(|(n, v)| format!("{n} = {}", format_number(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    Err(FmuError::NonFinite {
        what,
        value: *value,
        time,
        state: format!(
            "{}; inputs {}",
            listed(state, model.state_names()),
            listed(inputs, model.input_names())
        ),
    })
}

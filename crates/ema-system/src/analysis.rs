//! The linear analyses of any declared model: linearisation about an operating point, every
//! structural and closed-loop mode with the participation of each part, the frequency response
//! of any named input–output pair, and the margins of a loop named by its signals.
//!
//! Contract: the model is simplified by its parts' own variants ([`LinearOptions`], the
//! spec's section 5 by default), linearised exactly (dual numbers through the blocks'
//! equations) at rest or at a given state, and analysed with faer. The structural model keeps
//! the translational nodes' states (every rotor clamped, every controller state frozen); the
//! participation comes from the parts' energy stores; a loop is opened by cutting the model at
//! its error signal. Names are the model's (`left.rod_position`); a name it lacks is refused
//! with the nearest it has.

use crate::error::EmaError;
use ema_solver::linear::{
    BodePoint, ModalAnalysis, StabilityMargins, StateSpace, bandwidth_hz, bode,
    closed_loop_stability, modal_analysis, stability_margins,
};
use ema_solver::model::{Linearisation, Model, ModelError, Quantity, Simplifications};

/// How the nonlinear model is simplified before it is linearised (the spec's section 5), and
/// about which point.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOptions {
    /// Contact as a bilateral spring-damper with the clearance closed (default true). When
    /// false, the dead zone is kept: at rest inside the gap the motor is then decoupled from
    /// the nut (reported as a caution), and at rest with no gap the contact sits on its kink
    /// (refused).
    pub clearance_closed: bool,
    /// Current and voltage limits removed (default true).
    pub saturations_inactive: bool,
    /// Gear efficiency set to 1 in the gear (default true): the four-quadrant blend has no
    /// derivative at zero torque and speed.
    pub ideal_gear: bool,
    /// Coulomb, Stribeck and load-dependent friction removed (default true).
    pub remove_friction: bool,
    /// Drop states that are constant or influence nothing (a speed integrator with
    /// `speed_ki = 0`, the force filter without force feedback), default true: they would show
    /// as poles at 0 and −2πf that belong to no dynamics.
    pub remove_inert_states: bool,
    /// The operating point (one value per state of the model); `None` = at rest.
    pub operating_state: Option<Vec<f64>>,
    /// Inputs at the operating point `[position_command m, external_force N]`, set on the
    /// inputs of those names (every other input is 0).
    pub operating_input: [f64; 2],
}

impl Default for LinearOptions {
    fn default() -> Self {
        Self {
            clearance_closed: true,
            saturations_inactive: true,
            ideal_gear: true,
            remove_friction: true,
            remove_inert_states: true,
            operating_state: None,
            operating_input: [0.0, 0.0],
        }
    }
}

/// What the front ends' `keep_*` switches keep of the nonlinear model, each against one of
/// [`LinearOptions`]' simplifications; nothing kept is the default options.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct KeptEffects {
    /// The clearance's dead zone, instead of a closed contact.
    pub clearance: bool,
    /// The gear efficiency, instead of an ideal gear.
    pub gear_losses: bool,
    /// The regularised friction.
    pub friction: bool,
    /// The constant or uncoupled states.
    pub inert_states: bool,
}

impl LinearOptions {
    /// The default options with `kept` left in the model.
    pub fn keeping(kept: KeptEffects) -> Self {
        Self {
            clearance_closed: !kept.clearance,
            ideal_gear: !kept.gear_losses,
            remove_friction: !kept.friction,
            remove_inert_states: !kept.inert_states,
            ..Self::default()
        }
    }

    /// The parts' simplifications these options ask for, by the names the drive and the
    /// controller honour them under.
    pub fn simplifications(&self) -> Simplifications {
        [
            (self.clearance_closed, ema_prsm::CLEARANCE_CLOSED),
            (self.ideal_gear, ema_prsm::IDEAL_GEAR),
            (self.remove_friction, ema_prsm::REMOVE_FRICTION),
            (self.saturations_inactive, ema_control::SATURATIONS_INACTIVE),
        ]
        .into_iter()
        .filter_map(|(asked, simplification)| asked.then_some(simplification))
        .collect()
    }
}

/// A loop of the model, named by its signals: the error signal where it is cut and the
/// measured output that closes it with unity negative feedback (the reference's position
/// loop: `position_error`, `measured_position`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoopPoint {
    /// The signal replaced by the open loop's input (it keeps the signal's name).
    pub error: String,
    /// The output fed back.
    pub feedback: String,
}

impl LoopPoint {
    /// Its name in messages: `position loop` (of `right`) for a chain's position loop, else
    /// the loop cut at its error signal.
    pub fn name(&self) -> String {
        match self.error.strip_suffix("position_error") {
            Some("") => "position loop".to_owned(),
            Some(scope) => format!("position loop of `{}`", scope.trim_end_matches('.')),
            None => format!("loop cut at `{}`", self.error),
        }
    }

    /// The position loop of the chain whose variables are named in `scope` (`""`, `left`).
    pub fn position_loop(scope: &str) -> Self {
        let named = |local: &str| {
            if scope.is_empty() {
                local.to_owned()
            } else {
                format!("{scope}.{local}")
            }
        };
        Self {
            error: named("position_error"),
            feedback: named("measured_position"),
        }
    }

    /// The position loop of `declared`'s chain `chain` (its scope: `right`; `""` for a chain
    /// at the top level), or, when none is named, of its only chain. `option` names the
    /// choice in messages (`--loop`).
    ///
    /// # Errors
    /// [`EmaError::InvalidOption`] under `option` for a name that is not a chain of the model
    /// (listing them, the nearest offered), or for none named when the model has several
    /// chains or none.
    pub fn of_chain(
        declared: &crate::design::DeclaredModel,
        chain: Option<&str>,
        option: &str,
    ) -> Result<Self, EmaError> {
        let scopes: Vec<&str> = declared.chains.iter().map(|c| c.scope.as_str()).collect();
        let listed = scopes
            .iter()
            .map(|s| {
                if s.is_empty() {
                    "\"\" (the top level)"
                } else {
                    s
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        let refused = |value: &str, allowed: String| EmaError::InvalidOption {
            name: option.to_owned(),
            value: value.to_owned(),
            allowed,
        };
        match (chain, scopes.as_slice()) {
            (Some(chain), _) if scopes.contains(&chain) => Ok(Self::position_loop(chain)),
            (Some(chain), _) => Err(refused(
                chain,
                format!(
                    "a chain of the model: {listed}{}",
                    crate::error::nearest(chain, scopes.iter().copied())
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default()
                ),
            )),
            (None, [only]) => Ok(Self::position_loop(only)),
            (None, []) => Err(refused(
                "none",
                "a chain's position loop: the model has no drive chain".into(),
            )),
            (None, _) => Err(refused(
                "none",
                format!("the chain whose position loop is broken: the model has {listed}"),
            )),
        }
    }
}

/// The inputs of `model` at the operating point of `options`.
///
/// # Errors
/// A non-zero operating input on an input the model does not have.
fn operating_inputs(model: &Model, options: &LinearOptions) -> Result<Vec<f64>, EmaError> {
    let mut inputs = vec![0.0; model.input_count()];
    for (name, value) in ["position_command", "external_force"]
        .into_iter()
        .zip(options.operating_input)
    {
        match model.quantity(name) {
            Ok(Quantity::Input(i)) => inputs[i] = value,
            _ if value == 0.0 => {}
            Ok(_) | Err(_) => {
                return Err(EmaError::Model(ModelError::UnknownName {
                    name: format!("{name} (as an input, for the operating point)"),
                    suggestion: None,
                }));
            }
        }
    }
    Ok(inputs)
}

/// `model` simplified as `options` ask, cut at `cut`'s error signal when given.
///
/// # Errors
/// A cut at a signal the model does not have.
pub fn simplified(
    model: &Model,
    options: &LinearOptions,
    cut: Option<&LoopPoint>,
) -> Result<Model, EmaError> {
    let model = model.simplified(&options.simplifications());
    Ok(match cut {
        None => model,
        Some(point) => model.with_cut(&point.error, &point.error)?,
    })
}

/// The linearisation of `model` (simplified, and cut at `cut` when given) with the named
/// `outputs`, about the operating point of `options`, with the cautions its parts raised;
/// inert states kept. Gives the simplified model too (its energy terms name the modes).
///
/// # Errors
/// A name the model does not have; an operating point on a kink.
pub fn linearise(
    model: &Model,
    options: &LinearOptions,
    cut: Option<&LoopPoint>,
    outputs: &[&str],
) -> Result<(Linearisation, Model), EmaError> {
    let model = simplified(model, options, cut)?;
    let state = match &options.operating_state {
        Some(state) => state.clone(),
        None => vec![0.0; model.state_count()],
    };
    let inputs = operating_inputs(&model, options)?;
    let linear = model.linearise(&state, &inputs, outputs)?;
    Ok((linear, model))
}

/// The state-space model of [`linearise`], inert states removed where `options` ask.
///
/// # Errors
/// As [`linearise`].
pub fn state_space(
    model: &Model,
    options: &LinearOptions,
    cut: Option<&LoopPoint>,
    outputs: &[&str],
) -> Result<StateSpace, EmaError> {
    let (linear, _) = linearise(model, options, cut, outputs)?;
    if options.remove_inert_states {
        Ok(linear.model.remove_inert_states()?.0)
    } else {
        Ok(linear.model)
    }
}

/// Every mode of a model: the structure's (translational nodes only, rotors clamped) and the
/// closed loop's, each with the participation of every part.
#[derive(Debug, Clone)]
pub struct ModelModes {
    /// The structure with every rotor clamped and every controller state frozen.
    pub structural: ModalAnalysis,
    /// The whole linearised model with its controllers.
    pub closed_loop: ModalAnalysis,
    /// What the parts noted about the operating point: `(part, reason)`.
    pub cautions: Vec<(String, String)>,
}

/// Both eigen-analyses of `model` (see [`ModelModes`]).
///
/// # Errors
/// As [`linearise`]; an eigen-solver failure.
pub fn modes(model: &Model, options: &LinearOptions) -> Result<ModelModes, EmaError> {
    let (linear, simplified) = linearise(model, options, None, &[])?;
    let structural = linear
        .model
        .restrict_states(&simplified.structural_states())?;
    let closed = if options.remove_inert_states {
        linear.model.remove_inert_states()?.0
    } else {
        linear.model
    };
    Ok(ModelModes {
        structural: modal_analysis(&structural, &simplified.energy_terms(&structural))?,
        closed_loop: modal_analysis(&closed, &simplified.energy_terms(&closed))?,
        cautions: linear.cautions,
    })
}

/// A frequency response of a closed-loop model.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BodeReport {
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// The response at each frequency.
    pub points: Vec<BodePoint>,
    /// −3 dB bandwidth relative to the DC gain, Hz (None when not reached in range).
    pub bandwidth_hz: Option<f64>,
}

/// The frequency response of `model` from the input `input` to the quantity `output` (a
/// state, a signal or an alias) at `frequencies_hz`; the bandwidth is searched over
/// `bandwidth_range` (Hz).
///
/// # Errors
/// A name the model does not have; as [`linearise`].
pub fn frequency_response(
    model: &Model,
    options: &LinearOptions,
    input: &str,
    output: &str,
    frequencies_hz: &[f64],
    bandwidth_range: (f64, f64),
) -> Result<BodeReport, EmaError> {
    if !matches!(model.quantity(input)?, Quantity::Input(_)) {
        return Err(EmaError::Model(ModelError::UnknownName {
            name: format!("{input} (as an input)"),
            suggestion: ema_solver::names::nearest_name(
                input,
                model.input_names().iter().map(String::as_str),
            ),
        }));
    }
    let linear = state_space(model, options, None, &[output])?;
    let i = linear.input_index(input)?;
    let o = linear.output_index(output)?;
    Ok(BodeReport {
        input: input.to_owned(),
        output: output.to_owned(),
        points: bode(&linear, i, o, frequencies_hz)?,
        bandwidth_hz: bandwidth_hz(&linear, i, o, bandwidth_range.0, bandwidth_range.1)?,
    })
}

/// Gain and phase margins of the loop `point` of `model`, broken at its error signal and
/// closed through its feedback output with unity negative feedback, searched over
/// [1e-3 Hz, 1e3 Hz]. The loop must be stable closed: margins of an unstable loop mean
/// nothing, and it is refused with its unstable mode.
///
/// # Errors
/// A name the model does not have; an unstable closed loop; as [`linearise`].
pub fn loop_margins(
    model: &Model,
    options: &LinearOptions,
    point: &LoopPoint,
) -> Result<StabilityMargins, EmaError> {
    let (open, i, o) = open_loop(model, options, point)?;
    let stability = closed_loop_stability(&open, i, o)?;
    if !stability.is_stable() {
        // Only from a stable closed loop are the crossings a distance to instability.
        return Err(EmaError::UnstableLoop {
            loop_name: point.name(),
            poles: stability
                .unstable_poles
                .iter()
                .map(|l| (l.re, l.im))
                .collect(),
        });
    }
    Ok(stability_margins(&open, i, o, 1e-3, 1e3)?)
}

/// The gain and phase crossings of the open loop `point` of `model` (see [`loop_margins`])
/// whatever its closed loop: for a stable closed loop they are its margins; for an unstable one
/// they are numbers without that meaning (a report may still show how far a crossing lies).
///
/// # Errors
/// As [`linearise`].
pub fn open_loop_crossings(
    model: &Model,
    options: &LinearOptions,
    point: &LoopPoint,
) -> Result<StabilityMargins, EmaError> {
    let (open, i, o) = open_loop(model, options, point)?;
    Ok(stability_margins(&open, i, o, 1e-3, 1e3)?)
}

/// The open loop `point` of `model`: its state space, and the indices of its input (the error
/// signal) and its output (the feedback).
fn open_loop(
    model: &Model,
    options: &LinearOptions,
    point: &LoopPoint,
) -> Result<(StateSpace, usize, usize), EmaError> {
    let open = state_space(model, options, Some(point), &[&point.feedback])?;
    let i = open.input_index(&point.error)?;
    let o = open.output_index(&point.feedback)?;
    Ok((open, i, o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kept_effect_drops_its_simplification_alone() {
        assert_eq!(
            LinearOptions::keeping(KeptEffects::default()),
            LinearOptions::default()
        );
        let every = [
            ema_prsm::CLEARANCE_CLOSED,
            ema_prsm::IDEAL_GEAR,
            ema_prsm::REMOVE_FRICTION,
        ];
        let cases = [
            (
                KeptEffects {
                    clearance: true,
                    ..KeptEffects::default()
                },
                Some(ema_prsm::CLEARANCE_CLOSED),
            ),
            (
                KeptEffects {
                    gear_losses: true,
                    ..KeptEffects::default()
                },
                Some(ema_prsm::IDEAL_GEAR),
            ),
            (
                KeptEffects {
                    friction: true,
                    ..KeptEffects::default()
                },
                Some(ema_prsm::REMOVE_FRICTION),
            ),
            (
                KeptEffects {
                    inert_states: true,
                    ..KeptEffects::default()
                },
                None,
            ),
        ];
        for (kept, dropped) in cases {
            let options = LinearOptions::keeping(kept);
            let asked = options.simplifications();
            for simplification in every {
                assert_eq!(
                    asked.contains(simplification),
                    Some(simplification) != dropped,
                    "{kept:?}: {simplification}"
                );
            }
            assert!(asked.contains(ema_control::SATURATIONS_INACTIVE));
            assert_eq!(options.remove_inert_states, !kept.inert_states);
        }
    }
}

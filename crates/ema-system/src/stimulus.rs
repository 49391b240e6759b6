//! What drives a model's inputs in a run: the command, constants, and the faults, each input
//! by name or by the handle its chain declared.
//!
//! Contract: every input of the model gets exactly one source, or the run is refused naming
//! the input. The command's inputs are bound by name ([`InputBindings`]; by default
//! `position_command` to the command, `command_rate` to its slope and `external_force` to
//! zero); a fault's inputs are those its chain declared for it (typed handles, never names); a
//! gust drives the external-force input of its target. A name the model lacks is refused with
//! the nearest it has.

use crate::command::Command;
use crate::design::DeclaredModel;
use crate::error::EmaError;
use crate::faults::{FaultKind, FaultSchedule};
use crate::gust::Gust;
use ema_solver::model::{InputSignal, Model, ModelError, Quantity, STACK_INPUT_COUNT};

/// What an input of the model follows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InputSource {
    /// The command's value, m.
    Command,
    /// The command's value plus a constant offset, m (a sensor offset seen as a shifted
    /// command).
    CommandPlus(f64),
    /// The command's slope, m/s.
    CommandRate,
    /// A constant, in the input's unit.
    Constant(f64),
}

/// The sources of the inputs a run's command drives, by the inputs' names.
#[derive(Debug, Clone, PartialEq)]
pub struct InputBindings {
    required: Vec<(String, InputSource)>,
    optional: Vec<(String, InputSource)>,
}

impl Default for InputBindings {
    fn default() -> Self {
        Self::standard()
    }
}

impl InputBindings {
    /// `position_command` (which the model must have) to the command; `command_rate` to its
    /// slope and `external_force` to zero, where the model has them.
    pub fn standard() -> Self {
        Self {
            required: vec![("position_command".into(), InputSource::Command)],
            optional: vec![
                ("command_rate".into(), InputSource::CommandRate),
                ("external_force".into(), InputSource::Constant(0.0)),
            ],
        }
    }

    /// No binding at all.
    pub fn none() -> Self {
        Self {
            required: Vec::new(),
            optional: Vec::new(),
        }
    }

    /// These bindings and the input `name` (which the model must have) to `source`, in place
    /// of an earlier binding of that name.
    pub fn bind(mut self, name: &str, source: InputSource) -> Self {
        self.required.retain(|(n, _)| n != name);
        self.optional.retain(|(n, _)| n != name);
        self.required.push((name.to_owned(), source));
        self
    }
}

/// A fault input of a chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum FaultInput {
    PositionOffset,
    PositionFrozen,
    ForceOffset,
    ForceFrozen,
    ForceHeld,
    CurrentLimitFactor,
    VoltageLimitFactor,
    Jam,
    PhaseLoss,
}

/// What one input follows, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Drive {
    Source(InputSource),
    Fault {
        chain: usize,
        input: FaultInput,
    },
    /// A gust (index into the gusts) on top of a constant.
    Gust {
        gust: usize,
        constant: f64,
    },
}

/// The inputs of a small model whose inputs are the command, its slope and constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FastInputs {
    template: [f64; STACK_INPUT_COUNT],
    /// Indices masked to the buffer: no bounds check.
    position: Option<u8>,
    rate: Option<u8>,
}

/// How an input's value is made from the command, cheaply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Command,
    CommandPlus,
    Rate,
    Constant,
    Other,
}

/// The inputs of one model in one run (see the module documentation).
#[derive(Debug, Clone)]
pub struct ModelInputs {
    command: Command,
    drives: Vec<Drive>,
    /// Each input's kind of value and the constant it takes (a constant, an offset): one
    /// pass over them per evaluation.
    kinds: Vec<(Kind, f64)>,
    /// For a model of at most eight inputs: the constants in place (0 elsewhere) and where the
    /// command's value and slope go, so that an evaluation copies the buffer and writes two
    /// entries.
    fast: Option<FastInputs>,
    /// The inputs whose value is a fault's or a gust's, with their drives.
    others: Vec<(usize, Drive)>,
    chain_faults: Vec<FaultSchedule>,
    gusts: Vec<(Gust, f64)>,
    /// The reading each chain's frozen force sensor holds, once sampled at its onset.
    held_forces: Vec<Option<f64>>,
}

impl ModelInputs {
    /// The inputs of `declared` following `command`, with `bindings` for the command's inputs
    /// and every fault of the model on the inputs its chain declared.
    ///
    /// # Errors
    /// A binding to a name the model lacks (the nearest is offered), an input with two
    /// sources, an input with none.
    pub fn new(
        declared: &DeclaredModel,
        command: Command,
        bindings: &InputBindings,
    ) -> Result<Self, EmaError> {
        let model = &declared.model;
        let mut drives: Vec<Option<Drive>> = vec![None; model.input_count()];
        let mut assign = |index: usize, drive: Drive, name: &str| -> Result<(), EmaError> {
            match drives.get_mut(index) {
                Some(slot @ None) => {
                    *slot = Some(drive);
                    Ok(())
                }
                _ => Err(EmaError::InvalidOption {
                    name: "input".into(),
                    value: name.to_owned(),
                    allowed: "one source per input: this one is driven twice".into(),
                }),
            }
        };
        for (c, chain) in declared.chains.iter().enumerate() {
            let f = &chain.handle.fault_inputs;
            let mut bind = |index: Option<usize>, input: FaultInput| -> Result<(), EmaError> {
                match index {
                    Some(index) => assign(
                        index,
                        Drive::Fault { chain: c, input },
                        &model.input_names()[index],
                    ),
                    None => Ok(()),
                }
            };
            bind(
                f.controller.position_offset.map(|i| i.index()),
                FaultInput::PositionOffset,
            )?;
            bind(
                f.controller.position_frozen.map(|i| i.index()),
                FaultInput::PositionFrozen,
            )?;
            bind(
                f.controller.force_offset.map(|i| i.index()),
                FaultInput::ForceOffset,
            )?;
            if let Some((frozen, held)) = f.controller.force_frozen {
                bind(Some(frozen.index()), FaultInput::ForceFrozen)?;
                bind(Some(held.index()), FaultInput::ForceHeld)?;
            }
            bind(
                f.controller.current_limit_factor.map(|i| i.index()),
                FaultInput::CurrentLimitFactor,
            )?;
            bind(
                f.controller.voltage_limit_factor.map(|i| i.index()),
                FaultInput::VoltageLimitFactor,
            )?;
            bind(f.jam.map(|i| i.index()), FaultInput::Jam)?;
            bind(f.phase_loss.map(|i| i.index()), FaultInput::PhaseLoss)?;
        }
        let input_index = |name: &str| -> Result<usize, EmaError> {
            match model.quantity(name) {
                Ok(Quantity::Input(i)) => Ok(i),
                _ => Err(EmaError::Model(ModelError::UnknownName {
                    name: format!("{name} (as an input)"),
                    suggestion: ema_solver::names::nearest_name(
                        name,
                        model.input_names().iter().map(String::as_str),
                    ),
                })),
            }
        };
        let mut sources: Vec<(usize, InputSource)> = Vec::new();
        for (name, source) in &bindings.required {
            sources.push((input_index(name)?, *source));
        }
        for (name, source) in &bindings.optional {
            if let Ok(index) = input_index(name) {
                sources.push((index, *source));
            }
        }
        let mut gusts = Vec::new();
        for fault in declared.faults.faults() {
            if let FaultKind::Gust(gust) = &fault.kind {
                let name = match &fault.target {
                    Some(target) => format!("{target}.external_force"),
                    None => "external_force".to_owned(),
                };
                let index = input_index(&name)?;
                let constant = match sources.iter().position(|(i, _)| *i == index) {
                    Some(at) => match sources.remove(at).1 {
                        InputSource::Constant(c) => c,
                        other => {
                            return Err(EmaError::InvalidOption {
                                name: "gust".into(),
                                value: name,
                                allowed: format!(
                                    "an input held constant, to add the gust to (it follows \
                                     {other:?})"
                                ),
                            });
                        }
                    },
                    None => 0.0,
                };
                assign(
                    index,
                    Drive::Gust {
                        gust: gusts.len(),
                        constant,
                    },
                    &name,
                )?;
                gusts.push((gust.clone(), fault.onset));
            }
        }
        for (index, source) in sources {
            assign(index, Drive::Source(source), &model.input_names()[index])?;
        }
        let drives = drives
            .into_iter()
            .enumerate()
            .map(|(index, drive)| {
                drive.ok_or_else(|| EmaError::InvalidOption {
                    name: "input".into(),
                    value: model.input_names()[index].clone(),
                    allowed: "an input with a source: bind it to the command or a constant \
                              (`InputBindings::bind`)"
                        .into(),
                })
            })
            .collect::<Result<Vec<Drive>, EmaError>>()?;
        let mut others = Vec::new();
        let kinds: Vec<(Kind, f64)> = drives
            .iter()
            .enumerate()
            .map(|(index, drive)| match *drive {
                Drive::Source(InputSource::Constant(value)) => (Kind::Constant, value),
                Drive::Source(InputSource::Command) => (Kind::Command, 0.0),
                Drive::Source(InputSource::CommandPlus(offset)) => (Kind::CommandPlus, offset),
                Drive::Source(InputSource::CommandRate) => (Kind::Rate, 0.0),
                other => {
                    others.push((index, other));
                    (Kind::Other, 0.0)
                }
            })
            .collect();
        let fast = (drives.len() <= STACK_INPUT_COUNT
            && others.is_empty()
            && kinds.iter().filter(|(k, _)| *k == Kind::Command).count() <= 1
            && kinds.iter().filter(|(k, _)| *k == Kind::Rate).count() <= 1
            && kinds.iter().all(|(k, _)| *k != Kind::CommandPlus))
        .then(|| {
            let mut template = [0.0; STACK_INPUT_COUNT];
            for (slot, (kind, value)) in template.iter_mut().zip(&kinds) {
                if *kind == Kind::Constant {
                    *slot = *value;
                }
            }
            let at = |wanted: Kind| {
                kinds
                    .iter()
                    .position(|(k, _)| *k == wanted)
                    .and_then(|i| u8::try_from(i).ok())
            };
            FastInputs {
                template,
                position: at(Kind::Command),
                rate: at(Kind::Rate),
            }
        });
        Ok(Self {
            command,
            drives,
            kinds,
            fast,
            others,
            chain_faults: declared.chains.iter().map(|c| c.faults.clone()).collect(),
            gusts,
            held_forces: vec![None; declared.chains.len()],
        })
    }

    /// The command followed.
    pub fn command(&self) -> &Command {
        &self.command
    }

    /// The same inputs with chain `chain`'s frozen force sensor holding `reading` (N), the
    /// reading sampled at its onset. Until a reading is held the freeze stays inactive,
    /// whatever the time.
    pub fn with_held_force(mut self, chain: usize, reading: f64) -> Self {
        if let Some(held) = self.held_forces.get_mut(chain) {
            *held = Some(reading);
        }
        self
    }

    /// The inputs at `time` with chain `chain`'s force sensor not frozen (what it reads at
    /// its onset).
    pub fn inputs_unfrozen(&self, chain: usize, time: f64, inputs: &mut [f64]) {
        self.inputs_at(time, inputs);
        for (slot, drive) in inputs.iter_mut().zip(&self.drives) {
            if let Drive::Fault {
                chain: c,
                input: FaultInput::ForceFrozen,
            } = drive
                && *c == chain
            {
                *slot = 0.0;
            }
        }
    }

    /// The first input index of `name` in `model` (for callers reading an input by name).
    ///
    /// # Errors
    /// A name the model lacks.
    pub fn index_of(model: &Model, name: &str) -> Result<usize, EmaError> {
        match model.quantity(name)? {
            Quantity::Input(i) => Ok(i),
            _ => Err(EmaError::Model(ModelError::UnknownName {
                name: format!("{name} (as an input)"),
                suggestion: None,
            })),
        }
    }

    fn fault_value(&self, chain: usize, input: FaultInput, time: f64) -> f64 {
        let Some(faults) = self.chain_faults.get(chain) else {
            return f64::NAN;
        };
        match input {
            FaultInput::PositionOffset => faults.position_offset(time),
            FaultInput::PositionFrozen => faults.activation("position_sensor.frozen", time),
            FaultInput::ForceOffset => faults.force_offset(time),
            FaultInput::ForceFrozen => match self.held_forces.get(chain).copied().flatten() {
                Some(_) => faults.activation("force_sensor.frozen", time),
                None => 0.0,
            },
            FaultInput::ForceHeld => self
                .held_forces
                .get(chain)
                .copied()
                .flatten()
                .unwrap_or(0.0),
            FaultInput::CurrentLimitFactor => faults.current_limit_factor(time),
            FaultInput::VoltageLimitFactor => faults.voltage_limit_factor(time),
            FaultInput::Jam => faults.activation("jam", time),
            FaultInput::PhaseLoss => faults.activation("winding.phase_loss", time),
        }
    }
}

impl InputSignal for ModelInputs {
    #[inline(always)]
    fn inputs_into(&self, time: f64, buffer: &mut [f64; STACK_INPUT_COUNT], count: usize) {
        match &self.fast {
            Some(fast) => {
                *buffer = fast.template;
                let (position, rate) = self.command.value_and_rate(time);
                let mask = STACK_INPUT_COUNT - 1;
                if let Some(i) = fast.position {
                    buffer[usize::from(i) & mask] = position;
                }
                if let Some(i) = fast.rate {
                    buffer[usize::from(i) & mask] = rate;
                }
            }
            None => self.inputs_at(time, &mut buffer[..count.min(STACK_INPUT_COUNT)]),
        }
    }

    #[inline]
    fn inputs_at(&self, time: f64, inputs: &mut [f64]) {
        let (position, rate) = self.command.value_and_rate(time);
        for (slot, &(kind, value)) in inputs.iter_mut().zip(&self.kinds) {
            *slot = match kind {
                Kind::Command => position,
                Kind::CommandPlus => position + value,
                Kind::Rate => rate,
                Kind::Constant => value,
                Kind::Other => f64::NAN,
            };
        }
        for &(index, drive) in &self.others {
            let value = match drive {
                Drive::Fault { chain, input } => self.fault_value(chain, input, time),
                Drive::Gust { gust, constant } => match self.gusts.get(gust) {
                    Some((g, onset)) if time >= *onset => constant + g.force_at(time - onset),
                    Some(_) => constant,
                    None => f64::NAN,
                },
                Drive::Source(_) => f64::NAN,
            };
            if let Some(slot) = inputs.get_mut(index) {
                *slot = value;
            }
        }
    }
}

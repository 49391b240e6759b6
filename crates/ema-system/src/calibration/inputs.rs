//! The inputs of a model driven by a trace's columns.
//!
//! An input the trace has a column for follows it, linear between rows and held outside them
//! (as a command profile is); `command_rate` without a column of its own follows the slope of
//! the `position_command` column of its scope; `external_force` without one is zero (the
//! standard bindings, [`crate::stimulus::InputBindings::standard`]). Any other input without
//! a column is refused: a fit never drives an input with a value it was not given. The
//! right-hand side jumps where an input's slope does, at every row: the rows are breakpoints.

use super::trace::{Trace, TraceRoles};
use crate::command::ProfileTable;
use crate::error::EmaError;
use ema_solver::model::{InputSignal, Model};

/// What one input follows.
#[derive(Debug, Clone, PartialEq)]
enum Source {
    /// A column's value.
    Value(usize),
    /// A column's slope.
    Slope(usize),
    /// Zero.
    Zero,
}

/// The inputs of one model from one trace (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceInputs {
    tables: Vec<ProfileTable>,
    sources: Vec<Source>,
    breakpoints: Vec<f64>,
}

/// `name`'s last component (`left.command_rate` → `command_rate`) and its scope (`left.`).
fn split_scope(name: &str) -> (&str, &str) {
    match name.rfind('.') {
        Some(at) => (&name[..=at], &name[at + 1..]),
        None => ("", name),
    }
}

impl TraceInputs {
    /// The inputs of `model` from the columns of `trace` that `roles` says drive them.
    ///
    /// # Errors
    /// [`EmaError::Trace`] naming an input that has no column and no standard source.
    pub fn new(model: &Model, trace: &Trace, roles: &TraceRoles) -> Result<Self, EmaError> {
        let mut tables = Vec::new();
        let mut by_input: Vec<Option<usize>> = vec![None; model.input_count()];
        for &(column, input) in &roles.inputs {
            let values = trace.columns()[column].values.clone();
            tables.push(ProfileTable::new(trace.times().to_vec(), values)?);
            if let Some(slot) = by_input.get_mut(input) {
                *slot = Some(tables.len() - 1);
            }
        }
        let mut sources = Vec::with_capacity(model.input_count());
        for (input, name) in model.input_names().iter().enumerate() {
            let source = match by_input[input] {
                Some(table) => Source::Value(table),
                None => {
                    let (scope, local) = split_scope(name);
                    let command = format!("{scope}position_command");
                    let command_table = model
                        .input_names()
                        .iter()
                        .position(|n| *n == command)
                        .and_then(|i| by_input[i]);
                    match (local, command_table) {
                        ("command_rate", Some(table)) => Source::Slope(table),
                        ("external_force", _) => Source::Zero,
                        _ => {
                            return Err(EmaError::Trace {
                                source_name: trace.source_name().map(str::to_owned),
                                location: None,
                                column: Some(name.clone()),
                                reason: format!(
                                    "the model's input `{name}` has no column in the trace: \
                                     give the values that drove it (`command_rate` follows \
                                     the slope of `position_command`, `external_force` is \
                                     zero without a column; no other input has a default)"
                                ),
                            });
                        }
                    }
                }
            };
            sources.push(source);
        }
        let (start, end) = trace.span();
        let breakpoints = if tables.is_empty() {
            Vec::new()
        } else {
            trace
                .times()
                .iter()
                .copied()
                .filter(|&t| t > start && t < end)
                .collect()
        };
        Ok(Self {
            tables,
            sources,
            breakpoints,
        })
    }

    /// The times where an input's slope jumps (the trace's rows inside its span), s.
    pub fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }
}

impl InputSignal for TraceInputs {
    #[inline]
    fn inputs_at(&self, time: f64, inputs: &mut [f64]) {
        for (slot, source) in inputs.iter_mut().zip(&self.sources) {
            *slot = match source {
                Source::Value(table) => self
                    .tables
                    .get(*table)
                    .map_or(f64::NAN, |t| t.value_and_rate(time).0),
                Source::Slope(table) => self
                    .tables
                    .get(*table)
                    .map_or(f64::NAN, |t| t.value_and_rate(time).1),
                Source::Zero => 0.0,
            };
        }
    }
}

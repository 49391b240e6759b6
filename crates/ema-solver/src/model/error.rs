//! What can go wrong declaring, evaluating or linearising a model.

use crate::ParameterError;
use crate::linear::LinearError;
use thiserror::Error;

/// An error of the modelling layer; each says which name or part it concerns.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A block parameter is out of range (the key carries the instance's scope:
    /// `right.prsm.lead`).
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// Two variables of the declaration have the same full name.
    #[error("the name `{name}` is declared twice: give the instances distinct names or scopes")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// Two instances (or scopes) at one level of the declaration have the same name.
    #[error(
        "two instances are named `{name}` at one level of the declaration: give them distinct \
         names"
    )]
    DuplicateInstance {
        /// The full name.
        name: String,
    },
    /// A scope, instance or variable name that cannot name anything.
    #[error("the name `{name}` is not allowed: {reason}")]
    InvalidName {
        /// The name as given.
        name: String,
        /// What a name may be.
        reason: String,
    },
    /// A part reads or writes what it did not declare (found by the build's probe).
    #[error("part `{part}`: {reason}")]
    UndeclaredAccess {
        /// The part.
        part: String,
        /// What it did, and what to change.
        reason: String,
    },
    /// A part's role contradicts what it does (found by the build's probe).
    #[error("part `{part}` is declared `{role}` but {reason}")]
    RoleContradiction {
        /// The part.
        part: String,
        /// Its declared role.
        role: &'static str,
        /// What it does, and what to change.
        reason: String,
    },
    /// A state whose derivative no part writes.
    #[error("no part writes the derivative of the state `{state}`: {hint}")]
    StateWithoutRate {
        /// The state.
        state: String,
        /// What is missing.
        hint: String,
    },
    /// A state whose derivative two parts write.
    #[error("the derivative of the state `{state}` is written by {}: one part owns a state", .parts.join(" and "))]
    StateRateTwice {
        /// The state.
        state: String,
        /// The parts that write it.
        parts: Vec<String>,
    },
    /// Efforts applied at a node that no body integrates.
    #[error(
        "part `{part}` applies an effort at the node of `{state}`, but no body reads the sum of \
         the efforts there: the node needs a body that owns it (a mass or a rotor)"
    )]
    EffortsUnread {
        /// The part.
        part: String,
        /// The node's velocity (or speed) state.
        state: String,
    },
    /// A name the model does not have.
    #[error("the model has no quantity `{name}`{}", suggestion_text(.suggestion))]
    UnknownName {
        /// The name asked for.
        name: String,
        /// The nearest name the model has.
        suggestion: Option<String>,
    },
    /// A signal has no writer, or two.
    #[error("signal `{signal}` is {reason}")]
    SignalWriters {
        /// The signal.
        signal: String,
        /// What is wrong.
        reason: String,
    },
    /// A component that cannot be declared as asked: its settings contradict each other, or
    /// something it was given to hold belongs elsewhere in the model.
    #[error("cannot declare {what}: {reason}")]
    InvalidDeclaration {
        /// What was to be declared (the component, or the item of it that is refused).
        what: String,
        /// Why not, and what to change.
        reason: String,
    },
    /// Elements that read each other's signals with no state in between.
    #[error(
        "algebraic loop: no evaluation order puts every signal before its readers among {}",
        .parts.join(", ")
    )]
    AlgebraicLoop {
        /// The elements that could not be ordered.
        parts: Vec<String>,
    },
    /// A vector of the wrong length.
    #[error("{what} has {given} entries but the model has {expected}")]
    DimensionMismatch {
        /// Which vector.
        what: &'static str,
        /// The model's count.
        expected: usize,
        /// The given length.
        given: usize,
    },
    /// The operating point sits where the model has no derivative.
    #[error("cannot linearise at this operating point: part `{part}`: {reason}")]
    NotDifferentiable {
        /// The part.
        part: String,
        /// Why.
        reason: String,
    },
    /// More states, signals or inputs than an evaluation's workspace holds.
    #[error(
        "the model declares {count} {what}; a model holds at most {capacity} (split it into \
         models coupled through inputs)"
    )]
    TooLarge {
        /// Which vector.
        what: &'static str,
        /// How many the declaration has.
        count: usize,
        /// How many fit.
        capacity: usize,
    },
    /// A compiled part list that does not name the model's parts.
    #[error(
        "the part list names {list_parts} parts and the model has {model_parts}; at position \
         {position} (part `{part}`) it expects `{expected}`"
    )]
    PartListMismatch {
        /// Position in the evaluation order.
        position: usize,
        /// The model's part there.
        part: String,
        /// The type the list names there.
        expected: String,
        /// Parts in the model.
        model_parts: usize,
        /// Parts in the list.
        list_parts: usize,
    },
    /// A model that a statically dispatched evaluation cannot hold.
    #[error("the model cannot be compiled: {reason}")]
    NotCompilable {
        /// Why.
        reason: String,
    },
    /// A model whose parts read an observer's signal, which an evaluation with constant
    /// indices does not write ([`super::PinnedSlots`] evaluates the derivatives only).
    #[error(
        "the model cannot be pinned: a part reads another part's observer signal, which only \
         the evaluation with every signal writes"
    )]
    ObserverSignalsRead,
    /// A table of handle indices ([`super::SlotTable`]) that is not the model's.
    #[error(
        "the slot table `{table}` does not match the model: {reason} (regenerate it from the \
         declaration)"
    )]
    SlotTableMismatch {
        /// The table's type.
        table: &'static str,
        /// Where it departs from the model's handles.
        reason: String,
    },
    /// A key no part of the model reads as a [`super::Parameter`]: nothing can be
    /// differentiated by it.
    #[error(
        "no part of the model reads `{key}` as a parameter it can be differentiated by; the \
         keys it reads so: {}", if .keys.is_empty() { "none".to_owned() } else { .keys.join(", ") }
    )]
    NotAParameter {
        /// The key asked for.
        key: String,
        /// The keys the parts read as parameters.
        keys: Vec<String>,
    },
    /// The linear analysis failed.
    #[error(transparent)]
    Linear(#[from] LinearError),
}

fn suggestion_text(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

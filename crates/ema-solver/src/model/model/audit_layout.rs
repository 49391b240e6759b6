//! The energy audit's layout: which quadrature state each part's power term is added to.

use crate::model::part::PowerTerm;

/// The energy audit of a model: a quadrature state for every power term of every part.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Audit {
    pub(super) parts: Vec<AuditedPart>,
    pub(super) terms: Vec<AuditTerm>,
}

/// A part's power terms and the quadrature state each is added to.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct AuditedPart {
    /// Index in evaluation order.
    pub(super) part: usize,
    /// One per term, in the part's order.
    pub(super) states: Vec<usize>,
}

/// One power term of a model's energy audit: the term of that name of every part that states
/// it, summed, and integrated in one state.
#[derive(Debug, Clone, PartialEq)]
pub struct AuditTerm {
    /// The term (its name and which way it flows).
    pub term: PowerTerm,
    /// Its quadrature state `energy_{name}` (J).
    pub state: usize,
    /// The parts that state it, by their full names.
    pub parts: Vec<String>,
}

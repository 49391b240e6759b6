//! A built model: its vectors' names, its parts in causal order, and what follows from the
//! declaration — evaluation in `f64` or dual numbers, exact Jacobians, energy terms, the
//! structural states, the simplified and cut variants, and the linear model.
//!
//! `f(x, u)` is one pass over the parts: elements (in the order their signals require) apply
//! efforts to nodes and write signals, then bodies turn the summed efforts into derivatives.
//! A dual-number pass with the seed `eⱼ` on state (or input) `j` gives column `j` of the exact
//! Jacobians `∂f/∂x`, `∂f/∂u` and of every signal, `∂y/∂x`, `∂y/∂u`.

mod audit_layout;
mod built;
mod energy;
mod evaluate;
mod jacobian;
mod linearise;
mod modal;
mod parameters;
mod variants;

pub use audit_layout::AuditTerm;
pub use built::Model;
pub(crate) use built::{Declared, STACK_INPUTS};
pub use energy::PartPowerBalance;
pub use jacobian::Jacobians;
pub use linearise::Linearisation;

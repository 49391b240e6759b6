//! # ema-actuator — electro-mechanical actuator dynamics with a planetary roller screw
//!
//! This crate re-exports the workspace's crates under one name, so that a user can depend on
//! `ema-actuator` alone (imported as `ema_actuator`); each crate is also usable on its own.
#![warn(missing_docs)]

pub use ema_control as control;
pub use ema_motor as motor;
pub use ema_prsm as prsm;
pub use ema_solver as solver;
pub use ema_structure as structure;
pub use ema_system as system;

/// The README's Rust snippet, compiled and run as a doctest.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;

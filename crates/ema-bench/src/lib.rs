//! # ema-bench — how fast is one EMA simulation, and where does the time go
//!
//! * [`monolithic::MonolithicEma`]: the spec's equations as one hand-written flat right-hand
//!   side, the floor that the block-assembled [`ema_system::Actuator`] is measured against;
//! * [`drive`]: the solver set-up of [`ema_system::run_scenario`] reproduced for any
//!   [`ema_solver::system::OdeSystem`], so both systems can be solved by the same
//!   Dormand–Prince with the same options, breakpoints and sampling;
//! * `benches/ema.rs` (criterion), `tests/` (cross-check, allocation-free hot path) and
//!   `examples/` (one profile run for a profiler, the step-size analysis);
//! * `PROFILE_NOTES.md`: the measurements and what they say.
#![warn(missing_docs)]

pub mod calibration;
pub mod designs;
pub mod drive;
pub mod monolithic;

pub use monolithic::MonolithicEma;

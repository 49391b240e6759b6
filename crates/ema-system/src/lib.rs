//! # ema-system — the reference EMA: its declaration, parameters, scenarios and studies
//!
//! This crate wires the component crates (`ema-motor`, `ema-control`, `ema-prsm`,
//! `ema-structure`) into the reference actuator of the model spec, and runs it: its parameter
//! file, its 14 named states, its scenarios and their metrics, and the studies, sweeps and
//! fault runs built on them. The actuator is a declaration
//! ([`reference_model`]): one [`DriveChain`] owning its surface, and the aerodynamic load;
//! [`ema_solver::model`] derives its state layout, names, Jacobians and energy terms.
//!
//! ## What is where
//! - the reference: [`chain`] (the drive-chain composite), [`actuator`] (the declaration and
//!   the [`Actuator`] that drives it), [`parameters`], [`command`];
//! - runs: [`scenario`] (the spec's `step` and `profile` and their metrics), [`solver_choice`]
//!   (the method and solver options by the names the front ends take), [`sweep`] (one or
//!   two parameters over values, typed results), [`monte_carlo`] (parameters drawn from their
//!   tolerances), [`variant`] (the standard figures of any declared variant), [`linear`]
//!   (modes, frequency responses, margins);
//! - fault and mission runs, beyond the spec's 14 states: [`faults`] (what fails, from when),
//!   [`mission`] (a scenario with faults, the winding's heating and the energy audit),
//!   [`energy`] (the audit's power terms);
//! - the report's data: [`studies`] (the article's studies and claims), [`fault_studies`];
//! - bad input and meaningless results kept out: [`input`] (regular files only, bounded
//!   reads), [`sanity`] (checks before, during and after a run), [`output`] (CSV and whole
//!   files), [`error`].
//!
//! ## The model
//! Topology: voltage → motor (R, L, Ke, Kt, Jm, Bm) → gear (N, η) → roller screw (lead l,
//! friction) → contact through the clearance (kc, cc, gap b) → nut (mn) → nut–rod connection
//! (knr, cnr) → rod (mr) → transmission (Kts, Cts) → control surface (ms = J/arm²) against the
//! aerodynamic load `k_aero·xs + F_ext`; the housing (mh) sits on the airframe through the
//! anchorage (Ka, Ca) and carries the screw's thrust bearing.
//!
//! ```text
//! L di/dt  = V − R i − Ke ωm                 Jm dωm/dt = Kt i − Bm ωm − Tin
//! δ  = xh + r θm − xn,  r = l/(2π N)          Fc = dead-zone contact(δ, δ'), never pulls
//! TL = (l/2π) Fc,  Tf = friction(ωm, TL),     Tin = gear(TL + Tf, ωm)
//! mh vh' = −Ka xh − Ca vh − Fc                mn vn' = Fc − Fnr
//! mr vr' = Fnr − Ft                           ms vs' = Ft − k_aero xs − F_ext
//! ```
//! with the cascade controller (position → speed → current, clamping anti-windup, optional
//! velocity feed-forward and filtered force feedback) computing V. Positive displacement is rod
//! extension; all quantities are SI (the TOML comments give the article's units).
//!
//! ## Example
//! ```
//! use ema_system::{EmaParameters, Scenario, SimulationOptions, NoTrace, Metrics, run_scenario};
//!
//! let mut parameters = EmaParameters::default();
//! parameters.apply_setting("prsm.clearance=1e-5")?;
//! let run = run_scenario(&parameters, Scenario::Step, None, &SimulationOptions::default(),
//!     &mut NoTrace)?;
//! let Metrics::Step(step) = run.metrics else { unreachable!() };
//! assert!(step.rise_time_s.is_some());
//! # Ok::<(), ema_system::EmaError>(())
//! ```
#![warn(missing_docs)]

pub mod actuator;
pub mod analysis;
pub mod calibration;
pub mod chain;
mod chain_slots;
pub mod command;
pub mod design;
pub mod design_studies;
pub mod documents;
pub mod energy;
pub mod error;
pub mod evaluation;
pub mod fault_studies;
pub mod faults;
pub mod gust;
pub mod input;
pub mod linear;
pub mod mission;
pub mod model_file;
pub mod monte_carlo;
mod number_format;
pub mod output;
mod parameter_layout;
pub mod parameter_sets;
pub mod parameters;
mod reference_slots;
pub mod sanity;
pub mod scenario;
mod series_formula;
pub mod solver_choice;
pub mod stimulus;
pub mod studies;
pub mod sweep;
mod switching;
pub mod variant;

pub use actuator::{Actuator, reference_model};
pub use chain::{ChainConnections, ChainHandle, DriveChain};
pub use command::{Command, ProfileTable};
pub use design::{BuildOptions, ChainKind, DeclaredModel, Design, ParameterSets};
pub use error::EmaError;
pub use parameters::EmaParameters;
pub use scenario::{
    Method, MetricNames, Metrics, NoTrace, ProfileMetrics, RunReport, Scenario, SimulationOptions,
    StepMetrics, TraceSink, run_scenario,
};
pub use solver_choice::{MethodChoice, SolverRequest};

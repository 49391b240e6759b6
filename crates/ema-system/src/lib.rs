//! # ema-system — the reference EMA wired into one state-space system
//!
//! This crate is the thin wiring of the component crates (`ema-motor`, `ema-control`,
//! `ema-prsm`, `ema-structure`) into the reference actuator of the model spec: its parameter
//! file, its 14 named states, its scenarios and their metrics. The actuator is a declaration
//! ([`reference_model`]): one [`DriveChain`] owning its surface, and the aerodynamic load;
//! [`ema_solver::model`] derives its state layout, names, Jacobians and energy terms.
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
pub mod chain;
pub mod command;
pub mod energy;
pub mod error;
pub mod fault_studies;
pub mod faults;
pub mod gust;
pub mod input;
pub mod linear;
pub mod mission;
pub mod monte_carlo;
pub mod output;
pub mod parameters;
pub mod sanity;
pub mod scenario;
pub mod studies;
pub mod sweep;
pub mod variant;

pub use actuator::{Actuator, reference_model};
pub use chain::{ChainConnections, ChainHandle, DriveChain};
pub use command::{Command, ProfileTable};
pub use error::EmaError;
pub use parameters::EmaParameters;
pub use scenario::{
    Method, MetricNames, Metrics, NoTrace, ProfileMetrics, RunReport, Scenario, SimulationOptions,
    StepMetrics, TraceSink, run_model_scenario, run_scenario,
};

//! # ema-solver — the contracts every EMA block depends on, and the numerics
//!
//! This crate holds what is shared by every physical part of an electro-mechanical actuator
//! model and nothing about any particular actuator:
//!
//! * [`ports`] — typed ports. Kinematics (`RotationalMotion { angle [rad], speed [rad/s] }`,
//!   `TranslationalMotion { position [m], velocity [m/s] }`, `Current [A]`) flow out of parts
//!   with inertia; efforts (`Torque [N·m]`, `Force [N]`, `Voltage [V]`) flow into them. A
//!   rotational port cannot meet a translational one without a screw: that is a type error.
//! * [`quantity`] — what a signal, an input or a state carries, with its SI unit stated once.
//! * [`scalar`] — the scalar every block equation is generic over: `f64` for simulation,
//!   [`scalar::Dual64`] for exact derivatives.
//! * [`model`] — the modelling layer: parts declared under instance names and connected at
//!   typed nodes; the layer allocates and names the states, sums efforts at nodes, fixes the
//!   causal order (elements, then bodies), and derives exact Jacobians, energy terms, the
//!   structural states and linear models from the declaration.
//! * [`system`] — [`system::OdeSystem`], `dx/dt = f(t, x)` over a flat state vector with named
//!   states, and [`system::InputOutputSystem`], `dx/dt = f(x, u)`, `y = g(x, u)`.
//! * [`integrate`] — adaptive Dormand–Prince 5(4), the L-stable TR-BDF2 and ROS34PW2, the
//!   automatic choice between explicit and stiff, fixed-step RK4 and ROS2, all with dense
//!   output; failures are typed errors naming the time, the step and the state.
//! * [`linear`] — linearisation, eigen-analysis and frequency response (with faer).
//! * [`params`] — the parameter error every block returns from validation.
//! * [`names`] and [`markup`] — the text of what the library writes: the nearest name for a
//!   "did you mean", and text escaped for HTML and XML.
//!
//! Sign conventions used by every crate: positive translation is rod extension, positive
//! rotation is the motor direction that extends the rod, and an effort is positive when it
//! drives its flange in the positive direction. Everything is SI.
//!
//! ## Example: the decay `dx/dt = −x`, integrated and sampled
//!
//! ```
//! use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
//! use ema_solver::system::OdeSystem;
//!
//! struct Decay;
//! impl OdeSystem for Decay {
//!     fn dimension(&self) -> usize { 1 }
//!     fn state_names(&self) -> &[&'static str] { &["x"] }
//!     fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) { dx[0] = -x[0]; }
//! }
//!
//! let solver = DormandPrince::new(AdaptiveOptions { relative_tolerance: 1e-9,
//!     absolute_tolerance: 1e-12, ..AdaptiveOptions::default() })?;
//! let problem = Problem { start_time: 0.0, end_time: 1.0, initial_state: &[1.0], breakpoints: &[] };
//! let mut last = 0.0;
//! let solution = solver.solve(&Decay, &problem, &Sampling::Uniform { interval: 0.5 },
//!     &mut |_t: f64, x: &[f64]| last = x[0])?;
//! assert!((last - (-1.0f64).exp()).abs() < 1e-8);
//! assert!(solution.statistics.accepted_steps > 0);
//! # Ok::<(), ema_solver::integrate::SolverError>(())
//! ```
#![warn(missing_docs)]

pub mod integrate;
pub mod linear;
pub mod markup;
pub mod model;
pub mod names;
pub mod params;
pub mod ports;
pub mod quantity;
pub mod scalar;
pub mod system;

/// faer's types that appear in public fields (`StateSpace::a`, `Mode::eigenvalue`), so that a
/// user needs no faer dependency of their own to read them.
pub use faer::{Mat, c64};

pub use params::ParameterError;

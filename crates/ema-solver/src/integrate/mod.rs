//! Time integration of an [`OdeSystem`](crate::system::OdeSystem): the problem, the sampling, the
//! observer, the errors, and the methods.
//!
//! Problems are kept apart from solvers: a [`Problem`] says what to integrate (time span,
//! initial state, breakpoints where the right-hand side is discontinuous); an [`Integrator`]
//! says how; a [`Sampling`] says when the [`Observer`] is shown the state. Samples come from the
//! method's interpolant, so they cost no extra steps and their accuracy matches the method.
//!
//! Each method is a struct of parts driven by one shared stepper: the adaptive ones
//! ([`DormandPrince`], [`TrBdf2`]) implement the `driver` module's `StepMethod` (tableau and
//! work buffers, one attempted step, its acceptance, its dense output; the implicit ones add
//! their Jacobian and factorisation policy) and the `driver` module's stepper owns the rest of
//! a step (the error-per-step controller, the switching functions, budgets, the wall clock,
//! the typed errors); the fixed-step ones ([`Rk4`], [`LinearlyImplicit`]) implement the
//! `fixed` module's `FixedStepMethod` and step in its stepper. Both steppers are
//! [`Resumable`]: [`Integrator::start`] gives one, and [`Integrator::solve`] is the one loop
//! over it (breakpoints, restarts, sampling). [`Rosenbrock`] adds its step spreading,
//! factorisation hold and step ceiling through the shared stepper's hooks. The
//! `dense` module holds the Jacobian (exact from
//! [`OdeSystem::jacobian`](crate::system::OdeSystem::jacobian) or by forward
//! differences) and the iteration matrix `I − γhJ`, inverted in place by Gauss–Jordan
//! elimination or, for a large model whose states couple to few others, factorised by faer's
//! sparse LU (the `sparse` module; [`LinearSolver`] chooses, the statistics say which ran);
//! [`Observer::observe_attempt`] shows every attempted step and what limited it.
//!
//! | method | kind | order | use |
//! |---|---|---|---|
//! | [`Automatic`] | DOPRI5 or TR-BDF2, chosen from the Jacobian at the start and the span | – | the default |
//! | [`DormandPrince`] | explicit, adaptive | 5(4) | non-stiff runs |
//! | [`TrBdf2`] | L-stable ESDIRK, simplified Newton, adaptive | 2(3) | stiff runs |
//! | [`Rosenbrock`] | L-stable Rosenbrock–W (ROS34PW2), adaptive | 3(2) | stiff runs |
//! | [`Rk4`] / [`Rk4Stepper`] | explicit, fixed step | 4 | hardware in the loop, small steps |
//! | [`LinearlyImplicit`] / [`Ros2Stepper`] | L-stable Rosenbrock–W (ROS2), fixed step, frozen Jacobian | 2 | hardware in the loop, stiff plant at a large step |
//!
//! The parts every method shares, one file each: `problem`, `sampling`, `observer`,
//! `solution` (the result and its statistics), `error`, `breakpoints`, `finite` (non-finite
//! values inside a step), `budgets` (steps, wall clock, interruption) and `step_size` (the
//! error norm and the initial step).

mod automatic;
mod dense;
mod dopri5;
mod driver;
mod fixed;
mod resume;
mod rk4;
mod rosenbrock;
mod sensitivity;
mod sparse;
mod trbdf2;
mod trbdf2_tableau;

pub use automatic::{Automatic, AutomaticStepper, Choice, STIFF_STEP_THRESHOLD};
pub use dense::{LinearSolver, SPARSE_MAX_DENSITY, SPARSE_MIN_STATES};
pub use dopri5::{DormandPrince, DormandPrinceStepper};
pub use driver::AdaptiveOptions;
pub use fixed::{LinearlyImplicit, LinearlyImplicitOptions, LinearlyImplicitStepper, Ros2Stepper};
pub use resume::{Integrator, Resumable, Start, Stop};
pub use rk4::{FixedStepOptions, Rk4, Rk4Resumable, Rk4Stepper};
pub use rosenbrock::{Rosenbrock, RosenbrockOptions, RosenbrockStepper};
pub use trbdf2::{MAX_NEWTON_ITERATIONS, TrBdf2, TrBdf2Options, TrBdf2Stepper};

mod breakpoints;
mod budgets;
mod error;
mod finite;
pub mod interrupt;
mod observer;
mod problem;
mod sampling;
mod solution;
mod step_size;

pub use error::SolverError;
pub use observer::{Observer, StepOutcome};
pub use problem::Problem;
pub use sampling::Sampling;
pub use solution::{Solution, Statistics};

use breakpoints::{Breakpoints, just_after, just_before};
use budgets::{WallClock, check_budgets, check_positive};
use finite::{NonFinite, ensure_finite, first_non_finite};
use problem::{check_problem, start_evaluation_time};
use sampling::SampleCursor;
use step_size::hairer_initial_step;

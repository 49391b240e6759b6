//! The options of an implicit method: the macros that declare its options struct (the shared
//! options, the finite-difference scales, its own fields) and its constructor and integrator,
//! and the checks they call.

use crate::integrate::{AdaptiveOptions, SolverError};

/// Declares the options struct of an implicit method: the options it shares with
/// [`AdaptiveOptions`] and the finite-difference scales, then its own fields with their
/// defaults; with `Default`, `from_adaptive` (the shared options taken from an
/// [`AdaptiveOptions`], the others at their defaults), `shared` and `validate`.
macro_rules! implicit_options {
    (
        $(#[$meta:meta])*
        pub struct $name:ident;
        $(#[$from_meta:meta])*
        fn from_adaptive;
        $( $(#[$field_meta:meta])* pub $field:ident: $type:ty = $default:expr, )*
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name {
            /// Relative tolerance (finite, > 0).
            pub relative_tolerance: f64,
            /// Absolute tolerance, in the units of each state (finite, > 0).
            pub absolute_tolerance: f64,
            /// Largest step, s (> 0; may be infinite). A step that lands on a breakpoint or
            /// on the end time may exceed it by up to 1 %, rather than leave a sliver of a step
            /// behind.
            pub max_step: f64,
            /// First step, s (finite, > 0); `None` estimates it from the problem.
            pub initial_step: Option<f64>,
            /// Most steps, accepted plus rejected (≥ 1).
            pub max_steps: usize,
            /// Wall-clock budget, s (> 0); `None` for none.
            pub wall_clock_limit_s: Option<f64>,
            /// Typical size of each state (finite, > 0; one per state), setting the
            /// finite-difference step of the Jacobian's column `j` to `√ε · max(|xⱼ|, scaleⱼ)`;
            /// `None` for 1 each.
            pub state_scales: Option<Vec<f64>>,
            /// How `W = I − γhJ` is solved with: dense or sparse, or chosen from the size
            /// and the first Jacobian's structure
            /// ([`LinearSolver::Automatic`](crate::integrate::LinearSolver::Automatic)).
            pub linear_solver: $crate::integrate::LinearSolver,
            $( $(#[$field_meta])* pub $field: $type, )*
        }

        impl Default for $name {
            fn default() -> Self {
                Self::from_adaptive(&$crate::integrate::AdaptiveOptions::default())
            }
        }

        impl $name {
            $(#[$from_meta])*
            pub fn from_adaptive(options: &$crate::integrate::AdaptiveOptions) -> Self {
                Self {
                    relative_tolerance: options.relative_tolerance,
                    absolute_tolerance: options.absolute_tolerance,
                    max_step: options.max_step,
                    initial_step: options.initial_step,
                    max_steps: options.max_steps,
                    wall_clock_limit_s: options.wall_clock_limit_s,
                    state_scales: None,
                    linear_solver: $crate::integrate::LinearSolver::Automatic,
                    $( $field: $default, )*
                }
            }

            /// The options shared with
            /// [`AdaptiveOptions`](crate::integrate::AdaptiveOptions).
            fn shared(&self) -> $crate::integrate::AdaptiveOptions {
                $crate::integrate::AdaptiveOptions {
                    relative_tolerance: self.relative_tolerance,
                    absolute_tolerance: self.absolute_tolerance,
                    max_step: self.max_step,
                    initial_step: self.initial_step,
                    max_steps: self.max_steps,
                    wall_clock_limit_s: self.wall_clock_limit_s,
                }
            }

            fn validate(&self) -> Result<(), $crate::integrate::SolverError> {
                $crate::integrate::dense::options::validate_implicit_options(
                    &self.shared(),
                    self.state_scales.as_deref(),
                    self.jacobian_max_age,
                    self.refactor_ratio,
                )
            }
        }
    };
}
pub(crate) use implicit_options;

/// Declares an implicit method over its options type: the struct, `new` (which checks the
/// options), `options`, and the [`Integrator`](crate::integrate::Integrator) that runs the
/// calling module's `Method` (built by `Method::new(n, &options)`) on the shared loop.
macro_rules! implicit_method {
    ($(#[$meta:meta])* pub struct $name:ident($options:ty) -> $stepper:ident;) => {
        $(#[$meta])*
        #[derive(Debug, Clone)]
        pub struct $name {
            options: $options,
        }

        impl $name {
            /// Checks `options` and builds the method.
            ///
            /// # Errors
            /// [`SolverError::InvalidOption`](crate::integrate::SolverError::InvalidOption)
            /// naming the first option out of range.
            pub fn new(options: $options) -> Result<Self, $crate::integrate::SolverError> {
                options.validate()?;
                Ok(Self { options })
            }

            /// The options the method was built with.
            pub fn options(&self) -> &$options {
                &self.options
            }
        }

        $crate::integrate::resume::resumable_wrapper! {
            /// The method started (see [`Resumable`](crate::integrate::Resumable)).
            pub struct $stepper($crate::integrate::driver::AdaptiveStepper<Method>);
        }

        impl $crate::integrate::Integrator for $name {
            type Stepper = $stepper;

            fn start<S: $crate::system::OdeSystem + ?Sized>(
                &self,
                system: &S,
                start: $crate::integrate::Start<'_>,
            ) -> Result<$stepper, $crate::integrate::SolverError> {
                let options = &self.options;
                let n = start.state.len();
                $crate::integrate::dense::options::check_scale_count(options.state_scales.as_deref(), n)?;
                $crate::integrate::driver::AdaptiveStepper::start(
                    Method::new(n, options),
                    $crate::integrate::driver::Limits::of(&options.shared()),
                    system,
                    start,
                )
                .map($stepper)
            }
        }
    };
}
pub(crate) use implicit_method;

/// Checks the options every implicit method has: those shared with [`AdaptiveOptions`], the
/// finite-difference scales, the Jacobian's largest age and the factorisation's reuse ratio.
pub(crate) fn validate_implicit_options(
    shared: &AdaptiveOptions,
    state_scales: Option<&[f64]>,
    jacobian_max_age: usize,
    refactor_ratio: f64,
) -> Result<(), SolverError> {
    shared.validate()?;
    if let Some(&bad) = state_scales
        .unwrap_or_default()
        .iter()
        .find(|s| !(s.is_finite() && **s > 0.0))
    {
        return Err(SolverError::InvalidOption {
            name: "state_scales",
            value: bad,
            allowed: "finite and > 0, one per state",
        });
    }
    if jacobian_max_age == 0 {
        return Err(SolverError::InvalidOption {
            name: "jacobian_max_age",
            value: 0.0,
            allowed: ">= 1",
        });
    }
    if !(refactor_ratio.is_finite() && refactor_ratio >= 1.0) {
        return Err(SolverError::InvalidOption {
            name: "refactor_ratio",
            value: refactor_ratio,
            allowed: "finite and >= 1",
        });
    }
    Ok(())
}

/// Checks that the finite-difference scales, if given, number one per state of a problem with
/// `states` states (the options alone cannot know it).
pub(crate) fn check_scale_count(
    state_scales: Option<&[f64]>,
    states: usize,
) -> Result<(), SolverError> {
    match state_scales {
        Some(scales) if scales.len() != states => Err(SolverError::InvalidOption {
            name: "state_scales",
            value: scales.len() as f64,
            allowed: "one scale per state",
        }),
        _ => Ok(()),
    }
}

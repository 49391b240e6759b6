//! The automatic choice of method: Dormand–Prince for a problem that is not stiff over its
//! span, TR-BDF2 for one that is.
//!
//! The choice is made once, at the start, from the Jacobian there (exact from
//! [`OdeSystem::jacobian`] or by forward differences) and the length of the run: an explicit
//! method's step is bounded by its stability region, about `3.3/ρ` for DOPRI5 along the
//! negative real axis (ρ the largest modulus of the Jacobian's eigenvalues), so it needs at
//! least `ρ·(end − start)/3.3` steps whatever the tolerance. When that bound exceeds
//! [`STIFF_STEP_THRESHOLD`] steps the run is stiff and the L-stable method, whose step is set
//! by accuracy alone, is chosen. A system that changes character during the run (a contact
//! open at rest that closes under load) says so through [`OdeSystem::stiffest_jacobian`]:
//! ρ is the larger of that Jacobian's and the start's, both taken at the initial state.

use super::dense::{JacobianWork, LinearSolver};
use super::{
    AdaptiveOptions, DormandPrince, DormandPrinceStepper, Integrator, Observer, Problem, Resumable,
    SolverError, Start, Statistics, Stop, TrBdf2, TrBdf2Options, TrBdf2Stepper, check_problem,
};
use crate::system::OdeSystem;
use faer::Mat;

/// Below this many stability-bound explicit steps over the span, the explicit method is
/// chosen. An explicit step costs six evaluations and no linear algebra; a TR-BDF2 step about
/// nine evaluations with its share of Jacobians and factorisations, and its steps are fewer
/// only by the margin between the stability bound and the accuracy the run needs. Measured on
/// the EMA with the clearance closed (docs/performance.md): the 2 s step (bound 5 400
/// steps) is faster explicit, the 40 s profile (bound 109 000) several times faster with
/// TR-BDF2.
pub const STIFF_STEP_THRESHOLD: f64 = 10_000.0;
/// The extent of DOPRI5's stability region along the negative real axis.
const DOPRI5_STABILITY_BOUNDARY: f64 = 3.3;

/// The method [`Automatic`] chose, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// Whether the stiff method was chosen.
    pub stiff: bool,
    /// Largest modulus of the eigenvalues of the Jacobian at the start or of the system's
    /// stiffest regime ([`OdeSystem::stiffest_jacobian`]), whichever is larger, 1/s.
    pub spectral_radius: f64,
    /// The explicit steps the stability bound alone would need over the span.
    pub explicit_steps: f64,
}

/// Chooses DOPRI5 or TR-BDF2 per problem (see the module documentation), with the same
/// tolerances, step limit and budgets for either.
#[derive(Debug, Clone)]
pub struct Automatic {
    explicit: DormandPrince,
    stiff: TrBdf2,
}

impl Automatic {
    /// Checks `options` and builds both methods.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] naming the first option out of range.
    pub fn new(options: AdaptiveOptions) -> Result<Self, SolverError> {
        Self::with_linear_solver(options, LinearSolver::Automatic)
    }

    /// As [`Self::new`], with the stiff method solving its iteration matrix as
    /// `linear_solver` says.
    ///
    /// # Errors
    /// [`SolverError::InvalidOption`] naming the first option out of range.
    pub fn with_linear_solver(
        options: AdaptiveOptions,
        linear_solver: LinearSolver,
    ) -> Result<Self, SolverError> {
        Ok(Self {
            stiff: TrBdf2::new(TrBdf2Options {
                linear_solver,
                ..TrBdf2Options::from_adaptive(&options)
            })?,
            explicit: DormandPrince::new(options)?,
        })
    }

    /// The choice for `problem`: the Jacobians at its start (as it is, and in the system's
    /// stiffest regime) and the stability bound over its span.
    ///
    /// # Errors
    /// As [`Integrator::solve`] for a bad problem; [`SolverError::NonFiniteState`] for a
    /// non-finite derivative or Jacobian at the start.
    pub fn choose<S: OdeSystem + ?Sized>(
        system: &S,
        problem: &Problem<'_>,
    ) -> Result<Choice, SolverError> {
        check_problem(system, problem)?;
        let n = problem.initial_state.len();
        let time = super::start_evaluation_time(problem);
        let mut f0 = vec![0.0; n];
        system.rhs(time, problem.initial_state, &mut f0);
        super::ensure_finite(&f0, time).map_err(|bad| bad.into_error(system, 0.0))?;
        let mut jacobian = JacobianWork::new(n, None);
        let mut evaluations = 0;
        jacobian
            .evaluate(
                system,
                time,
                problem.initial_state,
                Some(&f0),
                &mut evaluations,
            )
            .map_err(|bad| bad.into_error(system, 0.0))?;
        let mut radius = spectral_radius(&jacobian.matrix, n);
        let mut stiffest = vec![0.0; n * n];
        if system.stiffest_jacobian(time, problem.initial_state, &mut stiffest) {
            // Row-major, as the system writes it: the transpose has the same eigenvalues.
            let stiffest_radius = spectral_radius(&stiffest, n);
            // A NaN on either side is kept, and chooses the stiff method below.
            if stiffest_radius.is_nan() || stiffest_radius > radius {
                radius = stiffest_radius;
            }
        }
        let spectral_radius = radius;
        let explicit_steps =
            spectral_radius * (problem.end_time - problem.start_time) / DOPRI5_STABILITY_BOUNDARY;
        Ok(Choice {
            // A NaN count (a non-finite Jacobian entry) counts as stiff: the safe choice.
            stiff: explicit_steps >= STIFF_STEP_THRESHOLD || explicit_steps.is_nan(),
            spectral_radius,
            explicit_steps,
        })
    }
}

/// Largest modulus of the eigenvalues of the column-major `n×n` matrix; infinite when the
/// decomposition fails (treated as stiff: the implicit method is the safe one).
fn spectral_radius(matrix: &[f64], n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let a = Mat::<f64>::from_fn(n, n, |i, j| matrix[j * n + i]);
    match a.eigenvalues() {
        Ok(values) => values.iter().map(|v| v.norm()).fold(0.0, f64::max),
        Err(_) => f64::INFINITY,
    }
}

/// [`Automatic`] started: the method it chose, started.
// Held inline: a stepper is made once per run, and stepping it should follow no pointer.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum AutomaticStepper {
    /// Dormand–Prince, for a run that is not stiff over its span.
    Explicit(DormandPrinceStepper),
    /// TR-BDF2, for a stiff one.
    Stiff(TrBdf2Stepper),
}

/// Forwards a call to the chosen method.
macro_rules! chosen {
    ($self:expr, $stepper:ident => $call:expr) => {
        match $self {
            AutomaticStepper::Explicit($stepper) => $call,
            AutomaticStepper::Stiff($stepper) => $call,
        }
    };
}

impl Resumable for AutomaticStepper {
    fn time(&self) -> f64 {
        chosen!(self, s => s.time())
    }
    fn state(&self) -> &[f64] {
        chosen!(self, s => s.state())
    }
    fn statistics(&self) -> Statistics {
        chosen!(self, s => s.statistics())
    }
    fn step_size(&self) -> Option<f64> {
        chosen!(self, s => s.step_size())
    }
    fn step<S: OdeSystem + ?Sized, O: Observer + ?Sized>(
        &mut self,
        system: &S,
        stop: Stop,
        observer: &mut O,
    ) -> Result<f64, SolverError> {
        chosen!(self, s => s.step(system, stop, observer))
    }
    fn interpolate(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        chosen!(self, s => s.interpolate(time, out))
    }
    fn sensitivities(&self) -> Option<&[f64]> {
        chosen!(self, s => s.sensitivities())
    }
    fn interpolate_sensitivities(&self, time: f64, out: &mut [f64]) -> Result<(), SolverError> {
        chosen!(self, s => s.interpolate_sensitivities(time, out))
    }
    fn set_state<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        state: &[f64],
    ) -> Result<(), SolverError> {
        chosen!(self, s => s.set_state(system, state))
    }
    fn restart<S: OdeSystem + ?Sized>(&mut self, system: &S) -> Result<(), SolverError> {
        chosen!(self, s => s.restart(system))
    }
}

impl Integrator for Automatic {
    type Stepper = AutomaticStepper;

    /// Chooses the method for the span from `start.time` to `start.end_time` (see
    /// [`Automatic::choose`]; an open-ended run is stiff whenever its Jacobian has a nonzero
    /// eigenvalue), then starts it.
    fn start<S: OdeSystem + ?Sized>(
        &self,
        system: &S,
        start: Start<'_>,
    ) -> Result<AutomaticStepper, SolverError> {
        let breakpoints = if start.jump {
            vec![start.time]
        } else {
            Vec::new()
        };
        let problem = Problem {
            start_time: start.time,
            end_time: start.end_time,
            initial_state: start.state,
            breakpoints: &breakpoints,
        };
        let stiff = if start.end_time.is_finite() {
            Self::choose(system, &problem)?.stiff
        } else {
            Self::choose(
                system,
                &Problem {
                    end_time: start.time + 1.0,
                    ..problem
                },
            )?
            .spectral_radius
                > 0.0
        };
        Ok(if stiff {
            AutomaticStepper::Stiff(self.stiff.start(system, start)?)
        } else {
            AutomaticStepper::Explicit(self.explicit.start(system, start)?)
        })
    }
}

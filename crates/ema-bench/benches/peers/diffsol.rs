//! diffsol's TR-BDF2, ESDIRK34 and BDF on the monolithic EMA right-hand side, with the metrics
//! of `run_scenario` accumulated from their dense output on the same grid, so that they are
//! measured like for like against our solvers (shared by the `ema` bench and the `peers`
//! example).
//!
//! diffsol needs the product of the Jacobian with a vector; it gets the monolithic model's
//! hand-written analytic one ([`MonolithicEma::jacobian_vector`], about the cost of one
//! evaluation), the strongest setup its closure interface allows, and assembles its dense
//! Jacobian from `n` of them. The step scenario is solved in two pieces, to the step time and from it, as our
//! solvers restart at that breakpoint.

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
use ema_bench::MonolithicEma;
use ema_bench::monolithic::STATE_COUNT;
use ema_solver::system::OdeSystem;
use ema_system::scenario::{MetricAccumulator, Scenario, scenario_setup};
use ema_system::{Command, EmaParameters, Metrics};
use std::cell::Cell;

type M = NalgebraMat<f64>;
type LS = NalgebraLU<f64>;

/// One of diffsol's methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Peer {
    TrBdf2,
    Esdirk34,
    Bdf,
}

impl Peer {
    pub const ALL: [Peer; 3] = [Peer::TrBdf2, Peer::Esdirk34, Peer::Bdf];

    pub fn name(self) -> &'static str {
        match self {
            Peer::TrBdf2 => "diffsol_trbdf2",
            Peer::Esdirk34 => "diffsol_esdirk34",
            Peer::Bdf => "diffsol_bdf",
        }
    }
}

/// The tolerances `(rtol, atol)` at which `peer` meets the accuracy rule, the loosest of the
/// decades tried (1e-3/1e-6 and 1e-4/1e-7 with the `peers` example): ESDIRK34 and BDF miss
/// the step overshoot by 0.17 % and 0.18 % at 1e-3.
pub fn tolerances(peer: Peer) -> (f64, f64) {
    match peer {
        Peer::TrBdf2 => (1e-3, 1e-6),
        Peer::Esdirk34 | Peer::Bdf => (1e-4, 1e-7),
    }
}

/// What a peer run cost and gave.
#[derive(Debug, Clone)]
pub struct PeerRun {
    pub metrics: Metrics,
    pub steps: usize,
    pub error_test_failures: usize,
    pub newton_iterations: usize,
    pub linear_solver_setups: usize,
    pub rhs_evaluations: usize,
    pub jacobian_vector_products: usize,
}

/// Runs `peer` on `scenario` with tolerances `rtol`, `atol`.
pub fn run(peer: Peer, scenario: Scenario, rtol: f64, atol: f64) -> PeerRun {
    let setup = scenario_setup(scenario, None).unwrap();
    let parameters = EmaParameters::default();
    let model = MonolithicEma::new(&parameters, setup.command.clone()).unwrap();
    let n = model.dimension();
    let rhs_count = Cell::new(0usize);
    let jvp_count = Cell::new(0usize);
    let mut problem = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol([atol])
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
                rhs_count.set(rhs_count.get() + 1);
                model.rhs(t, x, y);
            },
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                jvp_count.set(jvp_count.get() + 1);
                match (
                    <&[f64; STATE_COUNT]>::try_from(x),
                    <&[f64; STATE_COUNT]>::try_from(v),
                    <&mut [f64; STATE_COUNT]>::try_from(&mut *y),
                ) {
                    (Ok(x), Ok(v), Ok(y)) => model.jacobian_vector(t, x, v, y),
                    _ => y.fill(f64::NAN),
                }
            },
        )
        .init(|_p: &[f64], _t: f64, y: &mut [f64]| y.fill(0.0), n)
        .build()
        .unwrap();
    // diffsol's default budget (5000 steps) is below what the 40 s profile needs.
    problem.ode_options.max_number_timesteps = 50_000_000;
    let stops: Vec<f64> = match &setup.command {
        Command::Step { time, .. } => vec![*time, setup.end_time],
        Command::Profile(_) => vec![setup.end_time],
    };
    let states = ema_system::MetricNames::default()
        .resolve_system(&model)
        .unwrap();
    let mut accumulator = MetricAccumulator::new(scenario, &setup.command, states);
    let interval = setup.sample_interval;
    let last = ((setup.end_time / interval) + 1e-9).floor() as u64;
    let mut next = 0u64;
    // Shows the accumulator every grid time up to `reached` from the solver's interpolant.
    let mut sample = |reached: f64, interpolate: &dyn Fn(f64) -> Vec<f64>| {
        while next <= last {
            let time = (next as f64 * interval).min(setup.end_time);
            if time > reached {
                break;
            }
            let state = interpolate(time);
            let (command, _) = setup.command.value_and_rate(time);
            accumulator.add(time, &state, command);
            next += 1;
        }
    };
    macro_rules! drive {
        ($solver:expr) => {{
            let mut solver = $solver;
            for &stop in &stops {
                solver.set_stop_time(stop).unwrap();
                loop {
                    let reason = solver.step().unwrap();
                    let reached = solver.state().t;
                    sample(reached, &|time: f64| {
                        to_vec(&solver.interpolate(time).unwrap())
                    });
                    if matches!(reason, OdeSolverStopReason::TstopReached) {
                        break;
                    }
                }
            }
            solver.get_statistics().clone()
        }};
    }
    let statistics = match peer {
        Peer::TrBdf2 => drive!(problem.tr_bdf2::<LS>().unwrap()),
        Peer::Esdirk34 => drive!(problem.esdirk34::<LS>().unwrap()),
        Peer::Bdf => drive!(problem.bdf::<LS>().unwrap()),
    };
    PeerRun {
        metrics: accumulator.finish(),
        steps: statistics.number_of_steps,
        error_test_failures: statistics.number_of_error_test_failures,
        newton_iterations: statistics.number_of_nonlinear_solver_iterations,
        linear_solver_setups: statistics.number_of_linear_solver_setups,
        rhs_evaluations: rhs_count.get(),
        jacobian_vector_products: jvp_count.get(),
    }
}

/// The entries of one of diffsol's vectors.
fn to_vec(vector: &diffsol::NalgebraVec<f64>) -> Vec<f64> {
    diffsol::Vector::clone_as_vec(vector)
}

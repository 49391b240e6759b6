//! An interruption request stops every integration, on any thread, at its next check, and
//! once withdrawn the same run completes. A test binary of its own: the request is
//! process-wide and would stop the runs of any other test running beside it.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::integrate::{
    AdaptiveOptions, DormandPrince, FixedStepOptions, Integrator, Problem, Rk4, Sampling,
    SolverError, interrupt,
};
use ema_solver::system::OdeSystem;

/// ẋ = −x: trivial, so that only the request can stop it.
struct Decay;

impl OdeSystem for Decay {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0];
    }
}

fn solve(method: &impl Integrator) -> Result<f64, SolverError> {
    let problem = Problem {
        start_time: 0.0,
        end_time: 1.0,
        initial_state: &[1.0],
        breakpoints: &[],
    };
    method
        .solve(
            &Decay,
            &problem,
            &Sampling::Times(vec![1.0]),
            &mut |_: f64, _: &[f64]| {},
        )
        .map(|solution| solution.final_state[0])
}

#[test]
fn a_request_stops_every_run_until_it_is_withdrawn() {
    let adaptive = DormandPrince::new(AdaptiveOptions {
        max_step: 1e-4,
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let fixed = Rk4::new(FixedStepOptions {
        step: 1e-4,
        ..FixedStepOptions::default()
    })
    .unwrap();
    assert!(!interrupt::requested());
    let request = interrupt::request();
    assert!(interrupt::requested());
    // On this thread and on another (as rayon's workers are), before the first step.
    let elsewhere = std::thread::spawn(move || solve(&fixed).unwrap_err());
    for error in [solve(&adaptive).unwrap_err(), elsewhere.join().unwrap()] {
        assert!(
            matches!(error, SolverError::Interrupted { time, .. } if time == 0.0),
            "{error:?}"
        );
        assert!(error.to_string().starts_with("interrupted at t = 0 s"));
    }
    // Two requests at once: each withdraws only its own.
    let second = interrupt::request();
    drop(request);
    assert!(interrupt::requested());
    drop(second);
    assert!(!interrupt::requested());
    let x = solve(&adaptive).unwrap();
    assert!((x - (-1.0f64).exp()).abs() < 1e-6, "{x}");
}

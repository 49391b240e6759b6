//! Integration tests of the Rosenbrock–W method (ROS34PW2): accuracy against closed forms,
//! measured orders (also with a wrong Jacobian: a W-method keeps its order), stiff problems
//! against Dormand–Prince, L-stability, Jacobian reuse across a regime switch, breakpoints,
//! sampling, typed failures and cost accounting.

use ema_solver::integrate::{
    AdaptiveOptions, Integrator, Problem, Rosenbrock, RosenbrockOptions, Sampling, Solution,
    SolverError,
};
use ema_solver::system::OdeSystem;

// The systems and helpers this module shares with the parent suite.
use super::{
    Decay, ExpSin, ORDER_STEPS, Ramp, assert_invalid, dopri, exp_sin, max_error, orders,
    ramp_exact, run, span,
};
use std::cell::Cell;
use std::f64::consts::PI;

/// `system` without its Jacobian: the integrators fall back to finite differences.
struct WithoutJacobian<'a, S>(&'a S);

impl<S: OdeSystem> OdeSystem for WithoutJacobian<'_, S> {
    fn dimension(&self) -> usize {
        self.0.dimension()
    }
    fn state_names(&self) -> &[&'static str] {
        self.0.state_names()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.rhs(t, x, dx);
    }
}

// ---------------------------------------------------------------------------------------------
// Systems
// ---------------------------------------------------------------------------------------------

/// x'' + ω² x = 0.
struct Oscillator {
    omega: f64,
}

impl OdeSystem for Oscillator {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["position", "velocity"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

/// Supplies a deliberately wrong Jacobian: `factor` times the true one, 0 for an explicit
/// method. A W-method keeps its order with any matrix.
struct ExpSinWrongJacobian {
    factor: f64,
}

impl OdeSystem for ExpSinWrongJacobian {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        ExpSin.rhs(t, x, dx);
    }
    fn jacobian(&self, time: f64, _state: &[f64], out: &mut [f64]) -> bool {
        out[0] = self.factor * time.cos();
        true
    }
}

/// Van der Pol in Hairer & Wanner's stiff scaling: y1' = y2, y2' = ((1 − y1²)·y2 − y1)/ε; with
/// ε = 1e-6 this is μ = 1000 in the unscaled equation. With an exact Jacobian.
struct VanDerPol {
    epsilon: f64,
}

impl OdeSystem for VanDerPol {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["y1", "y2"]
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.epsilon;
    }
    fn jacobian(&self, _time: f64, y: &[f64], out: &mut [f64]) -> bool {
        out[0] = 0.0;
        out[1] = 1.0;
        out[2] = (-2.0 * y[0] * y[1] - 1.0) / self.epsilon;
        out[3] = (1.0 - y[0] * y[0]) / self.epsilon;
        true
    }
}

/// A fast and a slow decay: x1' = −10⁶·x1, x2' = −x2.
struct StiffPair;

impl OdeSystem for StiffPair {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["fast", "slow"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -1e6 * x[0];
        dx[1] = -x[1];
    }
}

/// Prothero–Robinson: x' = λ·(x − cos t) − sin t, x = cos t from x(0) = 1; λ = −10⁶.
struct ProtheroRobinson;

impl OdeSystem for ProtheroRobinson {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -1e6 * (x[0] - t.cos()) - t.sin();
    }
}

/// A system that changes regime: x1' = −x1 throughout, and x2 follows x1 through a coupling
/// that is soft (1 1/s) while x1 > 0.5 and stiff (10⁵ 1/s) below — like a contact closing.
/// A Jacobian from before the switch is badly wrong after it.
struct Switching;

impl OdeSystem for Switching {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["leader", "follower"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let coupling = if x[0] > 0.5 { 1.0 } else { 1e5 };
        dx[0] = -x[0];
        dx[1] = -coupling * (x[1] - x[0]);
    }
}

/// Counts the evaluations of its right-hand side and Jacobian; supplies the Jacobian of the
/// inner system when it has one (`exact`), else declines (finite differences).
struct Counted<S> {
    inner: S,
    calls: Cell<usize>,
    jacobian_calls: Cell<usize>,
}

impl<S> Counted<S> {
    fn new(inner: S) -> Self {
        Self {
            inner,
            calls: Cell::new(0),
            jacobian_calls: Cell::new(0),
        }
    }
}

impl<S: OdeSystem> OdeSystem for Counted<S> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn state_names(&self) -> &[&'static str] {
        self.inner.state_names()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.calls.set(self.calls.get() + 1);
        self.inner.rhs(t, x, dx);
    }
    fn jacobian(&self, _time: f64, _state: &[f64], _out: &mut [f64]) -> bool {
        self.jacobian_calls.set(self.jacobian_calls.get() + 1);
        false
    }
}

/// The oscillator with its exact Jacobian.
struct ExactOscillator(Oscillator);

impl OdeSystem for ExactOscillator {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        self.0.state_names()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.0.rhs(t, x, dx);
    }
    fn jacobian(&self, _time: f64, _state: &[f64], out: &mut [f64]) -> bool {
        out.copy_from_slice(&[0.0, 1.0, -self.0.omega * self.0.omega, 0.0]);
        true
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn options(relative: f64, absolute: f64) -> RosenbrockOptions {
    RosenbrockOptions {
        relative_tolerance: relative,
        absolute_tolerance: absolute,
        ..RosenbrockOptions::default()
    }
}

fn rosenbrock(relative: f64, absolute: f64) -> Rosenbrock {
    Rosenbrock::new(options(relative, absolute)).unwrap()
}

/// The method forced to a constant step `h`: tolerances so loose that no step is rejected, and
/// the first and largest step both `h`.
fn fixed_options(h: f64) -> RosenbrockOptions {
    RosenbrockOptions {
        relative_tolerance: 1e6,
        absolute_tolerance: 1e6,
        max_step: h,
        initial_step: Some(h),
        ..RosenbrockOptions::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Accuracy against closed forms
// ---------------------------------------------------------------------------------------------

#[test]
fn decay_matches_the_exponential() {
    let system = Decay { rate: 3.0 };
    let problem = span(0.0, 2.0, &[2.0]);
    let exact = |t: f64| vec![2.0 * (-3.0 * t).exp()];
    let (solution, samples) = run(
        &rosenbrock(1e-8, 1e-11),
        &system,
        &problem,
        &Sampling::Uniform { interval: 0.01 },
    )
    .unwrap();
    assert_eq!(samples.len(), 201);
    let error = max_error(&samples, exact);
    assert!(error < 1e-7, "decay error {error:e}");
    assert!((solution.final_state[0] - exact(2.0)[0]).abs() < 1e-8);
    assert_eq!(solution.final_time, 2.0);
    assert!(solution.statistics.jacobian_evaluations >= 1);
}

#[test]
fn harmonic_oscillator_over_several_periods() {
    let omega = 2.0 * PI * 1.5;
    let system = Oscillator { omega };
    let end = 6.0 * 2.0 * PI / omega;
    let problem = span(0.0, end, &[1.0, 0.0]);
    let exact = |t: f64| vec![(omega * t).cos(), -omega * (omega * t).sin()];
    let (solution, samples) = run(
        &rosenbrock(1e-9, 1e-11),
        &system,
        &problem,
        &Sampling::Uniform { interval: 0.01 },
    )
    .unwrap();
    let error = max_error(&samples, exact);
    // The velocity is ω ≈ 9.4 times the position.
    assert!(error < 1e-5, "oscillator error {error:e}");
    assert!((solution.final_state[0] - 1.0).abs() < 1e-6, "{solution:?}");
    assert!(solution.final_state[1].abs() < 1e-5, "{solution:?}");
}

#[test]
fn global_error_follows_the_tolerance() {
    let omega = 2.0 * PI;
    let system = Oscillator { omega };
    let problem = span(0.0, 5.0, &[1.0, 0.0]);
    let tolerances = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
    let mut errors = Vec::new();
    let mut steps = Vec::new();
    for &tolerance in &tolerances {
        let (solution, _) = run(
            &rosenbrock(tolerance, tolerance),
            &system,
            &problem,
            &Sampling::EveryStep,
        )
        .unwrap();
        let x = &solution.final_state;
        errors.push((x[0] - (omega * 5.0).cos()).hypot(x[1] + omega * (omega * 5.0).sin()));
        steps.push(solution.statistics.accepted_steps);
    }
    eprintln!("tolerances {tolerances:?}\nerrors {errors:?}\nsteps {steps:?}");
    for (pair, tolerance) in errors.windows(2).zip(&tolerances) {
        assert!(pair[1] < pair[0], "no gain below {tolerance:e}: {errors:?}");
    }
    for (error, tolerance) in errors.iter().zip(&tolerances) {
        assert!(*error < 1e3 * tolerance, "error {error:e} at {tolerance:e}");
    }
    assert!(steps.windows(2).all(|pair| pair[1] > pair[0]), "{steps:?}");
}

// ---------------------------------------------------------------------------------------------
// Measured orders
// ---------------------------------------------------------------------------------------------

fn fixed_step_errors<S: OdeSystem>(system: &S, exact_jacobian: bool) -> Vec<f64> {
    ORDER_STEPS
        .iter()
        .map(|&h| {
            let solver = Rosenbrock::new(fixed_options(h)).unwrap();
            let problem = span(0.0, 1.0, &[1.0]);
            let solution = if exact_jacobian {
                solver
                    .solve(
                        system,
                        &problem,
                        &Sampling::EveryStep,
                        &mut |_, _: &[f64]| {},
                    )
                    .unwrap()
            } else {
                solver
                    .solve(
                        &WithoutJacobian(system),
                        &problem,
                        &Sampling::EveryStep,
                        &mut |_, _: &[f64]| {},
                    )
                    .unwrap()
            };
            assert_eq!(solution.statistics.rejected_steps, 0);
            assert_eq!(
                solution.statistics.accepted_steps,
                (1.0 / h).round() as usize
            );
            (solution.final_state[0] - exp_sin(1.0)).abs()
        })
        .collect()
}

#[test]
fn fixed_step_converges_with_order_three() {
    // Through `solve` (finite-difference Jacobian); the system is non-autonomous and no ∂f/∂t
    // is used.
    let errors = fixed_step_errors(&ExpSinWrongJacobian { factor: 1.0 }, false);
    let measured = orders(&errors);
    eprintln!("ROS34PW2 errors {errors:?} orders {measured:.3?}");
    for order in measured {
        assert!((order - 3.0).abs() < 0.3, "order {order}");
    }
}

#[test]
fn a_wrong_jacobian_keeps_the_order_of_the_w_method() {
    for factor in [1.0, 0.5, -2.0, 0.0] {
        let errors = fixed_step_errors(&ExpSinWrongJacobian { factor }, true);
        let measured = orders(&errors);
        eprintln!("T = {factor}·J: errors {errors:?} orders {measured:.3?}");
        // A poor T has a larger error constant and reaches the asymptotic order later.
        for order in &measured {
            assert!(*order > 2.5, "T = {factor}·J: order {order}");
        }
        for order in &measured[measured.len() - 2..] {
            assert!((order - 3.0).abs() < 0.3, "T = {factor}·J: order {order}");
        }
    }
}

#[test]
fn hermite_dense_output_converges_with_order_three() {
    let errors: Vec<f64> = ORDER_STEPS
        .iter()
        .map(|&h| {
            let steps = (2.0 / h).round() as usize;
            let times: Vec<f64> = (0..steps)
                .flat_map(|k| [0.3, 0.5, 0.8].map(|theta| (k as f64 + theta) * h))
                .collect();
            let (_, samples) = run(
                &Rosenbrock::new(fixed_options(h)).unwrap(),
                &ExpSin,
                &span(0.0, 2.0, &[1.0]),
                &Sampling::Times(times),
            )
            .unwrap();
            assert_eq!(samples.len(), 3 * steps);
            max_error(&samples, |t| vec![exp_sin(t)])
        })
        .collect();
    let measured = orders(&errors);
    eprintln!("dense-output errors {errors:?} orders {measured:.3?}");
    for order in measured {
        assert!(order > 2.7, "dense-output order {order}");
    }
}

// ---------------------------------------------------------------------------------------------
// Stiff problems
// ---------------------------------------------------------------------------------------------

#[test]
fn stiff_van_der_pol_takes_few_steps_and_matches_a_tight_dopri5_reference() {
    let system = VanDerPol { epsilon: 1e-6 };
    let initial = [2.0, -0.66];
    let problem = span(0.0, 2.0, &initial);
    let every = Sampling::EveryStep;

    let (reference, _) = run(&dopri(1e-10, 1e-10), &system, &problem, &every).unwrap();
    let (explicit, _) = run(&dopri(1e-6, 1e-6), &system, &problem, &every).unwrap();
    let solver = rosenbrock(1e-6, 1e-6);
    let implicit = solver
        .solve(&system, &problem, &every, &mut |_, _: &[f64]| {})
        .unwrap();
    let finite_differences = solver
        .solve(
            &WithoutJacobian(&system),
            &problem,
            &every,
            &mut |_, _: &[f64]| {},
        )
        .unwrap();
    eprintln!(
        "Van der Pol ε = 1e-6: DOPRI5 {:?}\nROS34PW2 exact J {:?}\nROS34PW2 finite differences \
         {:?}\nreference {:?}, ROS34PW2 {:?}",
        explicit.statistics,
        implicit.statistics,
        finite_differences.statistics,
        reference.final_state,
        implicit.final_state
    );
    let steps = |s: &Solution| s.statistics.accepted_steps + s.statistics.rejected_steps;
    assert!(
        100 * steps(&implicit) < steps(&explicit),
        "{} vs {}",
        steps(&implicit),
        steps(&explicit)
    );
    assert!(steps(&implicit) < 10_000, "{:?}", implicit.statistics);
    for solution in [&implicit, &finite_differences] {
        for (got, want) in solution.final_state.iter().zip(&reference.final_state) {
            assert!(
                (got - want).abs() < 1e-4 * want.abs().max(1.0),
                "{:?} vs {:?}",
                solution.final_state,
                reference.final_state
            );
        }
    }
    // The exact Jacobian spends no evaluation on differences.
    let s = implicit.statistics;
    assert_eq!(
        s.rhs_evaluations,
        4 * s.accepted_steps + 3 * s.rejected_steps + 2
    );
}

#[test]
fn l_stability_damps_the_fast_mode_at_h_lambda_of_minus_ten_thousand() {
    // One step of 1e-2 s: h·λ = −10⁴ for the fast mode. An A-stable but not L-stable method
    // (trapezoidal rule: R(−10⁴) ≈ −0.9996) would keep it; ROS34PW2 has R(−10⁴) ≈ 2.9e-4.
    let solver = Rosenbrock::new(fixed_options(1e-2)).unwrap();
    let (solution, _) = run(
        &solver,
        &StiffPair,
        &span(0.0, 1e-2, &[1.0, 1.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert_eq!(solution.statistics.accepted_steps, 1);
    let [fast, slow] = [solution.final_state[0], solution.final_state[1]];
    assert!(fast.abs() < 1e-3, "fast component {fast}");
    assert!(
        (slow - (-1e-2f64).exp()).abs() < 1e-9,
        "slow component {slow}"
    );

    // Ten such steps: the fast component is gone; adaptively over 10 s, few steps.
    let solver = Rosenbrock::new(fixed_options(1e-2)).unwrap();
    let (solution, _) = run(
        &solver,
        &StiffPair,
        &span(0.0, 0.1, &[1.0, 1.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert!(solution.final_state[0].abs() < 1e-20, "{solution:?}");
    let (solution, _) = run(
        &rosenbrock(1e-6, 1e-9),
        &StiffPair,
        &span(0.0, 10.0, &[1.0, 1.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    // Accuracy-limited (order 3 at rtol 1e-6), not stability-limited: an explicit method
    // needs h < 3e-6, i.e. over 3 million steps.
    assert!(solution.statistics.accepted_steps < 1_000, "{solution:?}");
    assert!((solution.final_state[1] - (-10f64).exp()).abs() < 1e-8);
    assert!(solution.final_state[0].abs() < 1e-12);
}

#[test]
fn stiff_non_autonomous_prothero_robinson_is_solved_with_few_steps() {
    let (solution, samples) = run(
        &rosenbrock(1e-6, 1e-9),
        &ProtheroRobinson,
        &span(0.0, 10.0, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    let error = max_error(&samples, |t| vec![t.cos()]);
    eprintln!(
        "Prothero–Robinson: {:?}, error {error:e}",
        solution.statistics
    );
    assert!(error < 1e-5, "error {error:e}");
    assert!(
        solution.statistics.accepted_steps < 1_000,
        "{:?}",
        solution.statistics
    );
}

#[test]
fn a_regime_switch_is_caught_by_the_rejection_triggered_jacobian_refresh() {
    // The Jacobian would only be renewed every 10 000 steps otherwise.
    let solver = Rosenbrock::new(RosenbrockOptions {
        jacobian_max_age: 10_000,
        ..options(1e-6, 1e-9)
    })
    .unwrap();
    let (solution, samples) = run(
        &solver,
        &Switching,
        &span(0.0, 5.0, &[1.0, 0.0]),
        &Sampling::Uniform { interval: 0.5 },
    )
    .unwrap();
    let s = solution.statistics;
    eprintln!("switching system: {s:?}");
    // Past the switch (x1 = 0.5 at t = ln 2) and its fast transient, x2 sits on x1 = e^−t to
    // within the stiff coupling's lag x1/10⁵.
    for (t, x) in samples.iter().filter(|(t, _)| *t >= 1.0) {
        assert!((x[0] - (-t).exp()).abs() < 1e-6, "x1({t}) = {}", x[0]);
        assert!((x[1] - x[0]).abs() < 2e-5 * x[0], "x({t}) = {x:?}");
    }
    assert!(s.jacobian_evaluations >= 2, "{s:?}");
    assert!(s.accepted_steps < 500, "{s:?}");
    assert!(s.rejected_steps < 50, "{s:?}");
}

#[test]
fn the_jacobian_and_its_factorisations_are_reused_on_a_linear_problem() {
    // A constant Jacobian: no refresh but the periodic one, and a factorisation lasts many
    // steps.
    let system = Oscillator { omega: 2.0 * PI };
    for age in [25, 1_000] {
        let solver = Rosenbrock::new(RosenbrockOptions {
            jacobian_max_age: age,
            ..options(1e-7, 1e-9)
        })
        .unwrap();
        let (solution, samples) = run(
            &solver,
            &system,
            &span(0.0, 20.0, &[1.0, 0.0]),
            &Sampling::Uniform { interval: 0.25 },
        )
        .unwrap();
        let s = solution.statistics;
        eprintln!("oscillator over 20 periods, Jacobian age {age}: {s:?}");
        assert!(s.accepted_steps > 1_000, "{s:?}");
        // The periodic refreshes, and at most one per rejected step.
        assert!(
            s.jacobian_evaluations <= s.accepted_steps / age + 1 + s.rejected_steps,
            "{s:?}"
        );
        assert!(s.factorisations * 3 < s.accepted_steps, "{s:?}");
        let exact = |t: f64| vec![(2.0 * PI * t).cos(), -2.0 * PI * (2.0 * PI * t).sin()];
        assert!(max_error(&samples, exact) < 1e-4);
    }
}

// ---------------------------------------------------------------------------------------------
// The exact-Jacobian hook
// ---------------------------------------------------------------------------------------------

#[test]
fn an_exact_jacobian_gives_the_same_solution_without_difference_evaluations() {
    let omega = 2.0 * PI;
    let problem = span(0.0, 3.0, &[1.0, 0.0]);
    let solver = rosenbrock(1e-8, 1e-10);
    let (differences, _) = run(
        &solver,
        &Oscillator { omega },
        &problem,
        &Sampling::EveryStep,
    )
    .unwrap();
    let exact = solver
        .solve(
            &ExactOscillator(Oscillator { omega }),
            &problem,
            &Sampling::EveryStep,
            &mut |_, _: &[f64]| {},
        )
        .unwrap();
    for (a, b) in differences.final_state.iter().zip(&exact.final_state) {
        assert!((a - b).abs() < 1e-6, "{differences:?} vs {exact:?}");
    }
    let s = exact.statistics;
    assert_eq!(
        s.rhs_evaluations,
        4 * s.accepted_steps + 3 * s.rejected_steps + 2
    );
    let d = differences.statistics;
    assert_eq!(
        d.rhs_evaluations,
        4 * d.accepted_steps + 3 * d.rejected_steps + 2 + 2 * d.jacobian_evaluations
    );
}

#[test]
fn a_system_that_declines_the_hook_falls_back_to_finite_differences() {
    let system = Counted::new(Oscillator { omega: 3.0 });
    let solution = rosenbrock(1e-6, 1e-9)
        .solve(
            &system,
            &span(0.0, 2.0, &[1.0, 0.0]),
            &Sampling::EveryStep,
            &mut |_, _: &[f64]| {},
        )
        .unwrap();
    let s = solution.statistics;
    assert_eq!(system.jacobian_calls.get(), s.jacobian_evaluations);
    assert_eq!(s.rhs_evaluations, system.calls.get());
    assert_eq!(
        s.rhs_evaluations,
        4 * s.accepted_steps + 3 * s.rejected_steps + 2 + 2 * s.jacobian_evaluations
    );
    assert!((solution.final_state[0] - 6f64.cos()).abs() < 1e-4);
}

// ---------------------------------------------------------------------------------------------
// Breakpoints
// ---------------------------------------------------------------------------------------------

#[test]
fn lands_on_a_breakpoint_and_is_exact() {
    for inclusive in [false, true] {
        for refresh in [false, true] {
            let system = Counted::new(Ramp { at: 0.5, inclusive });
            let problem = Problem {
                breakpoints: &[0.5],
                ..span(0.0, 1.0, &[0.0])
            };
            let solver = Rosenbrock::new(RosenbrockOptions {
                refresh_jacobian_at_breakpoints: refresh,
                ..options(1e-6, 1e-9)
            })
            .unwrap();
            let (solution, samples) = run(
                &solver,
                &system,
                &problem,
                &Sampling::Uniform { interval: 0.05 },
            )
            .unwrap();
            assert_eq!(samples.len(), 21);
            for (t, x) in &samples {
                assert!(
                    (x[0] - ramp_exact(*t)).abs() < 1e-12,
                    "x({t}) = {} (inclusive {inclusive})",
                    x[0]
                );
            }
            assert!((solution.final_state[0] - 0.5).abs() < 1e-12);
            let s = solution.statistics;
            assert!(s.accepted_steps < 50, "{s:?}");
            assert_eq!(s.rejected_steps, 0, "{s:?}");
            // The start, the initial-step estimate and one restart at the breakpoint; a
            // Jacobian there when asked for.
            assert_eq!(s.jacobian_evaluations, 1 + usize::from(refresh), "{s:?}");
            assert_eq!(
                s.rhs_evaluations,
                4 * s.accepted_steps + 3 * s.rejected_steps + 3 + s.jacobian_evaluations
            );
            assert_eq!(s.rhs_evaluations, system.calls.get());
        }
    }
}

#[test]
fn a_breakpoint_at_the_start_time_starts_on_its_right_side() {
    let system = Ramp {
        at: 0.0,
        inclusive: true,
    };
    let with = Problem {
        breakpoints: &[0.0],
        ..span(0.0, 1.0, &[0.0])
    };
    let (solution, _) = run(
        &rosenbrock(1e-6, 1e-9),
        &system,
        &with,
        &Sampling::EveryStep,
    )
    .unwrap();
    assert!(
        (solution.final_state[0] - 1.0).abs() < 1e-12,
        "{solution:?}"
    );
}

#[test]
fn breakpoints_outside_the_span_are_ignored_and_samples_at_a_breakpoint_appear_once() {
    let system = Ramp {
        at: 0.5,
        inclusive: false,
    };
    let problem = Problem {
        breakpoints: &[-1.0, 0.0, 0.5, 0.5, 1.0, 3.0],
        ..span(0.0, 1.0, &[0.0])
    };
    let times = vec![0.0, 0.5, 1.0];
    let (_, samples) = run(
        &rosenbrock(1e-6, 1e-9),
        &system,
        &problem,
        &Sampling::Times(times.clone()),
    )
    .unwrap();
    assert_eq!(samples.iter().map(|s| s.0).collect::<Vec<_>>(), times);
    assert!(samples[1].1[0].abs() < 1e-12);
    assert!((samples[2].1[0] - 0.5).abs() < 1e-12);
}

/// x' = the number of breakpoints at or before t: a slope that changes at each of them, as a
/// tabulated command's does; x is piecewise linear.
struct Staircase {
    breakpoints: Vec<f64>,
}

impl OdeSystem for Staircase {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = self.breakpoints.partition_point(|&b| b <= t) as f64;
    }
}

#[test]
fn many_breakpoints_are_each_landed_on() {
    let breakpoints: Vec<f64> = (1..100).map(|k| f64::from(k) * 0.01).collect();
    let system = Staircase {
        breakpoints: breakpoints.clone(),
    };
    let problem = Problem {
        breakpoints: &breakpoints,
        ..span(0.0, 1.0, &[0.0])
    };
    let (solution, samples) = run(
        &rosenbrock(1e-8, 1e-10),
        &system,
        &problem,
        &Sampling::Times(breakpoints.clone()),
    )
    .unwrap();
    assert_eq!(samples.len(), breakpoints.len());
    let mut exact = 0.0;
    let mut previous = 0.0;
    for (k, ((t, x), &b)) in samples.iter().zip(&breakpoints).enumerate() {
        // Slope k on [b_(k−1), b_k].
        exact += k as f64 * (b - previous);
        previous = b;
        assert_eq!(*t, b);
        assert!((x[0] - exact).abs() < 1e-12, "x({t}) = {} vs {exact}", x[0]);
    }
    assert_eq!(solution.statistics.rejected_steps, 0);
    assert!(solution.statistics.accepted_steps >= 100);
}

// ---------------------------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------------------------

#[test]
fn uniform_sampling_gives_the_exact_grid() {
    let (solution, samples) = run(
        &rosenbrock(1e-8, 1e-10),
        &Decay { rate: 1.0 },
        &span(0.0, 1.0, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    assert_eq!(samples.len(), 11);
    for (k, (t, x)) in samples.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.1, "sample {k}");
        assert!((x[0] - (-t).exp()).abs() < 1e-7, "at {t}");
    }
    assert_eq!(samples[10].1, solution.final_state);

    // 0.3 / 0.1 is 2.9999999999999996: the end is still a grid point. 1.05 is not.
    let (solution, samples) = run(
        &rosenbrock(1e-8, 1e-10),
        &Decay { rate: 1.0 },
        &span(0.0, 0.3, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    assert_eq!(samples.len(), 4);
    assert_eq!(samples[3].0, 0.3);
    assert_eq!(samples[3].1, solution.final_state);
    let (_, samples) = run(
        &rosenbrock(1e-8, 1e-10),
        &Decay { rate: 1.0 },
        &span(0.0, 1.05, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    assert_eq!(samples.len(), 11);
    assert_eq!(samples[10].0, 1.0);
}

#[test]
fn every_step_sampling_reports_the_start_and_each_accepted_step() {
    let problem = span(0.5, 4.0, &[1.0, 0.0]);
    let (solution, samples) = run(
        &rosenbrock(1e-7, 1e-9),
        &Oscillator { omega: 3.0 },
        &problem,
        &Sampling::EveryStep,
    )
    .unwrap();
    assert_eq!(samples.len(), solution.statistics.accepted_steps + 1);
    assert!(solution.statistics.accepted_steps > 10);
    assert_eq!(samples[0], (0.5, vec![1.0, 0.0]));
    assert_eq!(samples.last().unwrap().0, 4.0);
    assert_eq!(samples.last().unwrap().1, solution.final_state);
    assert!(samples.windows(2).all(|pair| pair[1].0 > pair[0].0));
}

#[test]
fn sampling_at_given_times_is_honoured() {
    let times = vec![0.0, 0.0123, 0.25, 0.5, 0.77, 0.999, 1.0];
    let (_, samples) = run(
        &rosenbrock(1e-9, 1e-12),
        &Decay { rate: 2.0 },
        &span(0.0, 1.0, &[1.0]),
        &Sampling::Times(times.clone()),
    )
    .unwrap();
    assert_eq!(samples.iter().map(|s| s.0).collect::<Vec<_>>(), times);
    for (t, x) in &samples {
        assert!((x[0] - (-2.0 * t).exp()).abs() < 1e-8, "at {t}: {}", x[0]);
    }
}

// ---------------------------------------------------------------------------------------------
// Failures
// ---------------------------------------------------------------------------------------------

#[test]
fn the_step_and_wall_clock_budgets_are_enforced() {
    let problem = span(0.0, 10.0, &[1.0]);
    let solver = Rosenbrock::new(RosenbrockOptions {
        max_steps: 10,
        ..options(1e-10, 1e-12)
    })
    .unwrap();
    let error = run(
        &solver,
        &Decay { rate: 1.0 },
        &problem,
        &Sampling::EveryStep,
    )
    .unwrap_err();
    let SolverError::StepBudgetExceeded {
        time, max_steps, ..
    } = error
    else {
        panic!("expected StepBudgetExceeded, got {error:?}");
    };
    assert_eq!(max_steps, 10);
    assert!(time > 0.0 && time < 10.0);

    let solver = Rosenbrock::new(RosenbrockOptions {
        max_step: 1e-4,
        wall_clock_limit_s: Some(1e-9),
        ..RosenbrockOptions::default()
    })
    .unwrap();
    let error = run(
        &solver,
        &Decay { rate: 1.0 },
        &span(0.0, 1.0, &[1.0]),
        &Sampling::EveryStep,
    )
    .unwrap_err();
    assert!(
        matches!(error, SolverError::WallClockExceeded { limit_s, time, .. }
            if limit_s == 1e-9 && time < 1.0),
        "{error:?}"
    );
}

#[test]
fn bad_options_are_rejected() {
    let base = RosenbrockOptions::default();
    for (options, name) in [
        (
            RosenbrockOptions {
                relative_tolerance: 0.0,
                ..base.clone()
            },
            "relative_tolerance",
        ),
        (
            RosenbrockOptions {
                absolute_tolerance: f64::INFINITY,
                ..base.clone()
            },
            "absolute_tolerance",
        ),
        (
            RosenbrockOptions {
                max_step: f64::NAN,
                ..base.clone()
            },
            "max_step",
        ),
        (
            RosenbrockOptions {
                initial_step: Some(0.0),
                ..base.clone()
            },
            "initial_step",
        ),
        (
            RosenbrockOptions {
                max_steps: 0,
                ..base.clone()
            },
            "max_steps",
        ),
        (
            RosenbrockOptions {
                wall_clock_limit_s: Some(-1.0),
                ..base.clone()
            },
            "wall_clock_limit_s",
        ),
        (
            RosenbrockOptions {
                state_scales: Some(vec![1.0, 0.0]),
                ..base.clone()
            },
            "state_scales",
        ),
        (
            RosenbrockOptions {
                jacobian_max_age: 0,
                ..base.clone()
            },
            "jacobian_max_age",
        ),
        (
            RosenbrockOptions {
                refactor_ratio: 0.9,
                ..base.clone()
            },
            "refactor_ratio",
        ),
    ] {
        assert_invalid(Rosenbrock::new(options), name);
    }
    let solver = Rosenbrock::new(base.clone()).unwrap();
    assert_eq!(solver.options(), &base);
    // The shared options come from AdaptiveOptions.
    let adaptive = AdaptiveOptions {
        relative_tolerance: 1e-3,
        max_step: 0.5,
        ..AdaptiveOptions::default()
    };
    let from = RosenbrockOptions::from_adaptive(&adaptive);
    assert_eq!(from.relative_tolerance, 1e-3);
    assert_eq!(from.max_step, 0.5);
    assert_eq!(from.absolute_tolerance, adaptive.absolute_tolerance);
}

#[test]
fn bad_problems_and_samplings_are_rejected() {
    let system = Decay { rate: 1.0 };
    let solver = rosenbrock(1e-6, 1e-9);
    let every = Sampling::EveryStep;
    let cases: Vec<(Problem<'_>, Sampling, &str)> = vec![
        (span(0.0, 0.0, &[1.0]), every.clone(), "end_time"),
        (span(f64::NAN, 1.0, &[1.0]), every.clone(), "start_time"),
        (
            Problem {
                breakpoints: &[0.5, 0.2],
                ..span(0.0, 1.0, &[1.0])
            },
            every.clone(),
            "breakpoints",
        ),
        (
            span(0.0, 1.0, &[1.0]),
            Sampling::Uniform { interval: 0.0 },
            "sampling interval",
        ),
        (
            span(0.0, 1.0, &[1.0]),
            Sampling::Times(vec![0.5, 0.2]),
            "sampling times",
        ),
    ];
    for (problem, sampling, name) in &cases {
        assert_invalid(run(&solver, &system, problem, sampling), name);
    }
    // State scales of the wrong length.
    let scaled = Rosenbrock::new(RosenbrockOptions {
        state_scales: Some(vec![1.0, 1.0]),
        ..RosenbrockOptions::default()
    })
    .unwrap();
    assert_invalid(
        run(&scaled, &system, &span(0.0, 1.0, &[1.0]), &every),
        "state_scales",
    );
    let error = run(
        &solver,
        &Oscillator { omega: 1.0 },
        &span(0.0, 1.0, &[1.0, 0.0, 3.0]),
        &every,
    )
    .unwrap_err();
    assert_eq!(
        error,
        SolverError::DimensionMismatch {
            expected: 2,
            given: 3
        }
    );
}

// ---------------------------------------------------------------------------------------------
// Cost accounting
// ---------------------------------------------------------------------------------------------

#[test]
fn every_evaluation_is_counted_including_those_of_the_jacobians() {
    // Without breakpoints and with a given first step: 1 at the start, 4 per accepted step,
    // 3 per rejected one, n per Jacobian by differences.
    let system = Counted::new(VanDerPol { epsilon: 1e-3 });
    let solver = Rosenbrock::new(RosenbrockOptions {
        initial_step: Some(1e-4),
        state_scales: Some(vec![2.0, 1.0]),
        ..options(1e-5, 1e-8)
    })
    .unwrap();
    let (solution, _) = run(
        &solver,
        &system,
        &span(0.0, 2.0, &[2.0, 0.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    let s = solution.statistics;
    eprintln!("Van der Pol ε = 1e-3: {s:?}");
    assert!(s.rejected_steps > 0 && s.jacobian_evaluations > 1, "{s:?}");
    assert!(s.factorisations >= s.jacobian_evaluations, "{s:?}");
    assert_eq!(
        s.rhs_evaluations,
        1 + 4 * s.accepted_steps + 3 * s.rejected_steps + 2 * s.jacobian_evaluations
    );
    assert_eq!(s.rhs_evaluations, system.calls.get());

    // The automatic first step costs one more; each breakpoint one more, and a Jacobian.
    let system = Counted::new(Decay { rate: 1.0 });
    let problem = Problem {
        breakpoints: &[0.25, 0.5, 0.75],
        ..span(0.0, 1.0, &[1.0])
    };
    let (solution, _) = run(
        &rosenbrock(1e-8, 1e-10),
        &system,
        &problem,
        &Sampling::EveryStep,
    )
    .unwrap();
    let s = solution.statistics;
    assert!(s.jacobian_evaluations >= 4, "{s:?}");
    assert_eq!(
        s.rhs_evaluations,
        2 + 3 + 4 * s.accepted_steps + 3 * s.rejected_steps + s.jacobian_evaluations
    );
    assert_eq!(s.rhs_evaluations, system.calls.get());
}

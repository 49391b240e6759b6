//! Integration tests of the time integrators: accuracy against closed-form solutions, measured
//! orders of convergence, breakpoints, sampling, typed failures and cost accounting; the
//! conformance suite that every integrator runs by one call (`conformance`); and, in the
//! `rosenbrock` module, the tests particular to ROS34PW2.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "integrators/rosenbrock.rs"]
mod rosenbrock;

use ema_solver::integrate::{
    AdaptiveOptions, Automatic, DormandPrince, FixedStepOptions, Integrator, LinearSolver,
    LinearlyImplicit, LinearlyImplicitOptions, Observer, Problem, Resumable, Rk4, Rk4Stepper,
    Rosenbrock, RosenbrockOptions, STIFF_STEP_THRESHOLD, Sampling, Solution, SolverError, Start,
    Stop, TrBdf2, TrBdf2Options,
};
use ema_solver::system::OdeSystem;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Systems
// ---------------------------------------------------------------------------------------------

/// dx/dt = −λx.
struct Decay {
    rate: f64,
}

impl OdeSystem for Decay {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -self.rate * x[0];
    }
}

/// x'' + 2ζω x' + ω² x = F cos(Ωt); ζ = F = 0 gives the free harmonic oscillator.
struct Oscillator {
    omega: f64,
    zeta: f64,
    force: f64,
    forcing_frequency: f64,
}

impl Oscillator {
    fn free(omega: f64) -> Self {
        Self {
            omega,
            zeta: 0.0,
            force: 0.0,
            forcing_frequency: 0.0,
        }
    }
}

impl OdeSystem for Oscillator {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["position", "velocity"]
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = self.force * (self.forcing_frequency * t).cos()
            - 2.0 * self.zeta * self.omega * x[1]
            - self.omega * self.omega * x[0];
    }
}

/// dx/dt = x·cos t, x(0) = 1: x = exp(sin t). Non-autonomous, with no special structure that
/// could make an error term vanish.
struct ExpSin;

impl OdeSystem for ExpSin {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * t.cos();
    }
}

fn exp_sin(t: f64) -> f64 {
    t.sin().exp()
}

/// dx/dt = 0 before `at`, 1 after; `inclusive` says on which side `at` itself lies.
struct Ramp {
    at: f64,
    inclusive: bool,
}

impl OdeSystem for Ramp {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, t: f64, _x: &[f64], dx: &mut [f64]) {
        let before = if self.inclusive {
            t <= self.at
        } else {
            t < self.at
        };
        dx[0] = if before { 0.0 } else { 1.0 };
    }
}

/// An oscillator whose acceleration turns NaN after `after`.
struct NanAfter {
    after: f64,
}

impl OdeSystem for NanAfter {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["position", "speed"]
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = if t > self.after { f64::NAN } else { -x[0] };
    }
}

/// dx/dt = x², x(0) = 1: x = 1/(1 − t), singular at t = 1.
struct BlowUp;

impl OdeSystem for BlowUp {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

type Samples = Vec<(f64, Vec<f64>)>;

fn run<I: Integrator, S: OdeSystem>(
    solver: &I,
    system: &S,
    problem: &Problem<'_>,
    sampling: &Sampling,
) -> Result<(Solution, Samples), SolverError> {
    let mut samples = Vec::new();
    let solution = solver.solve(system, problem, sampling, &mut |t: f64, x: &[f64]| {
        samples.push((t, x.to_vec()));
    })?;
    Ok((solution, samples))
}

fn span(start: f64, end: f64, initial: &[f64]) -> Problem<'_> {
    Problem {
        start_time: start,
        end_time: end,
        initial_state: initial,
        breakpoints: &[],
    }
}

fn dopri(relative: f64, absolute: f64) -> DormandPrince {
    DormandPrince::new(AdaptiveOptions {
        relative_tolerance: relative,
        absolute_tolerance: absolute,
        ..AdaptiveOptions::default()
    })
    .unwrap()
}

/// Dormand–Prince forced to a constant step: tolerances so loose that no step is rejected, and
/// the first and largest step both `h`.
fn dopri_fixed(h: f64) -> DormandPrince {
    DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e6,
        absolute_tolerance: 1e6,
        max_step: h,
        initial_step: Some(h),
        ..AdaptiveOptions::default()
    })
    .unwrap()
}

fn rk4(h: f64) -> Rk4 {
    Rk4::new(FixedStepOptions {
        step: h,
        ..FixedStepOptions::default()
    })
    .unwrap()
}

/// Orders measured between successive errors of step sizes halved each time.
fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn max_error(samples: &Samples, exact: impl Fn(f64) -> Vec<f64>) -> f64 {
    samples
        .iter()
        .flat_map(|(t, x)| {
            let reference = exact(*t);
            x.iter()
                .zip(reference)
                .map(|(a, b)| (a - b).abs())
                .collect::<Vec<_>>()
        })
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------------------
// Accuracy against closed forms
// ---------------------------------------------------------------------------------------------

#[test]
fn decay_matches_the_exponential() {
    let system = Decay { rate: 3.0 };
    let problem = span(0.0, 2.0, &[2.0]);
    let exact = |t: f64| vec![2.0 * (-3.0 * t).exp()];
    let sampling = Sampling::Uniform { interval: 0.01 };

    let (solution, samples) = run(&dopri(1e-10, 1e-13), &system, &problem, &sampling).unwrap();
    assert_eq!(samples.len(), 201);
    let error = max_error(&samples, exact);
    assert!(error < 1e-9, "DOPRI5 decay error {error:e}");
    assert!((solution.final_state[0] - exact(2.0)[0]).abs() < 1e-9);
    assert_eq!(solution.final_time, 2.0);

    let (solution, samples) = run(&rk4(1e-3), &system, &problem, &sampling).unwrap();
    let error = max_error(&samples, exact);
    assert!(error < 1e-10, "RK4 decay error {error:e}");
    assert_eq!(solution.final_time, 2.0);
}

#[test]
fn harmonic_oscillator_over_several_periods() {
    let omega = 2.0 * PI * 1.5;
    let system = Oscillator::free(omega);
    let periods = 6.0;
    let end = periods * 2.0 * PI / omega;
    let problem = span(0.0, end, &[1.0, 0.0]);
    let exact = |t: f64| vec![(omega * t).cos(), -omega * (omega * t).sin()];
    let sampling = Sampling::Uniform { interval: 0.01 };

    let (solution, samples) = run(&dopri(1e-10, 1e-12), &system, &problem, &sampling).unwrap();
    let error = max_error(&samples, exact);
    assert!(error < 1e-7, "DOPRI5 oscillator error {error:e}");
    // Back at the start after whole periods.
    assert!((solution.final_state[0] - 1.0).abs() < 1e-8);
    assert!(solution.final_state[1].abs() < 1e-7);

    let (solution, samples) = run(&rk4(1e-3), &system, &problem, &sampling).unwrap();
    let error = max_error(&samples, exact);
    assert!(error < 1e-7, "RK4 oscillator error {error:e}");
    assert!((solution.final_state[0] - 1.0).abs() < 1e-8);
}

/// The closed-form solution of x'' + 2ζω x' + ω² x = F cos(Ωt), underdamped (ζ < 1), from
/// (x0, v0) at t = 0.
///
/// Steady state x_p = A cos Ωt + B sin Ωt: substituting gives
/// (ω² − Ω²) A + 2ζωΩ B = F and −2ζωΩ A + (ω² − Ω²) B = 0, so with
/// D = (ω² − Ω²)² + (2ζωΩ)²: A = F (ω² − Ω²) / D, B = F·2ζωΩ / D.
/// Transient x_h = e^(−ζωt) (C1 cos ω_d t + C2 sin ω_d t), ω_d = ω √(1 − ζ²):
/// x(0) = C1 + A = x0, x'(0) = −ζω C1 + ω_d C2 + Ω B = v0.
fn forced_response(system: &Oscillator, x0: f64, v0: f64, t: f64) -> [f64; 2] {
    let (omega, zeta, force, big_omega) = (
        system.omega,
        system.zeta,
        system.force,
        system.forcing_frequency,
    );
    let detuning = omega * omega - big_omega * big_omega;
    let damping = 2.0 * zeta * omega * big_omega;
    let denominator = detuning * detuning + damping * damping;
    let a = force * detuning / denominator;
    let b = force * damping / denominator;
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let c1 = x0 - a;
    let c2 = (v0 - big_omega * b + zeta * omega * c1) / omega_d;
    let envelope = (-zeta * omega * t).exp();
    let (s, c) = (omega_d * t).sin_cos();
    let (sf, cf) = (big_omega * t).sin_cos();
    let position = envelope * (c1 * c + c2 * s) + a * cf + b * sf;
    let velocity = envelope * (-zeta * omega * (c1 * c + c2 * s) + omega_d * (-c1 * s + c2 * c))
        + big_omega * (-a * sf + b * cf);
    [position, velocity]
}

#[test]
fn forced_damped_oscillator_matches_transient_plus_steady_state() {
    let system = Oscillator {
        omega: 2.0 * PI * 2.0,
        zeta: 0.15,
        force: 30.0,
        forcing_frequency: 2.0 * PI * 3.1,
    };
    let (x0, v0) = (0.2, -1.0);
    let initial = [x0, v0];
    let problem = span(0.0, 3.0, &initial);
    let exact = |t: f64| forced_response(&system, x0, v0, t).to_vec();
    let sampling = Sampling::Uniform { interval: 0.005 };

    // The closed form itself is checked: it starts where it should and satisfies the ODE.
    let start = forced_response(&system, x0, v0, 0.0);
    assert!((start[0] - x0).abs() < 1e-14 && (start[1] - v0).abs() < 1e-13);
    let (t, d) = (1.234, 1e-5);
    let [xm, _] = forced_response(&system, x0, v0, t - d);
    let [x, v] = forced_response(&system, x0, v0, t);
    let [xp, _] = forced_response(&system, x0, v0, t + d);
    let acceleration = (xp - 2.0 * x + xm) / (d * d);
    let mut derivative = [0.0; 2];
    system.rhs(t, &[x, v], &mut derivative);
    assert!((acceleration - derivative[1]).abs() < 1e-3 * derivative[1].abs().max(1.0));

    let (_, samples) = run(&dopri(1e-10, 1e-12), &system, &problem, &sampling).unwrap();
    let error = max_error(&samples, exact);
    assert!(error < 1e-7, "DOPRI5 forced-oscillator error {error:e}");

    let (_, samples) = run(&rk4(5e-4), &system, &problem, &sampling).unwrap();
    let error = max_error(&samples, exact);
    assert!(error < 1e-7, "RK4 forced-oscillator error {error:e}");
}

// ---------------------------------------------------------------------------------------------
// Measured orders of convergence
// ---------------------------------------------------------------------------------------------

const ORDER_STEPS: [f64; 5] = [0.2, 0.1, 0.05, 0.025, 0.0125];

#[test]
fn rk4_converges_with_order_four() {
    let errors: Vec<f64> = ORDER_STEPS
        .iter()
        .map(|&h| {
            let (solution, _) = run(
                &rk4(h),
                &ExpSin,
                &span(0.0, 1.0, &[1.0]),
                &Sampling::EveryStep,
            )
            .unwrap();
            (solution.final_state[0] - exp_sin(1.0)).abs()
        })
        .collect();
    let measured = orders(&errors);
    eprintln!("RK4 errors {errors:?} orders {measured:.3?}");
    for order in measured {
        assert!((order - 4.0).abs() < 0.3, "RK4 order {order}");
    }
}

#[test]
fn dopri5_with_a_fixed_step_converges_with_order_five() {
    let errors: Vec<f64> = ORDER_STEPS
        .iter()
        .map(|&h| {
            let (solution, _) = run(
                &dopri_fixed(h),
                &ExpSin,
                &span(0.0, 1.0, &[1.0]),
                &Sampling::EveryStep,
            )
            .unwrap();
            assert_eq!(solution.statistics.rejected_steps, 0);
            assert_eq!(
                solution.statistics.accepted_steps,
                (1.0 / h).round() as usize
            );
            (solution.final_state[0] - exp_sin(1.0)).abs()
        })
        .collect();
    let measured = orders(&errors);
    eprintln!("DOPRI5 errors {errors:?} orders {measured:.3?}");
    for order in measured {
        assert!((order - 5.0).abs() < 0.3, "DOPRI5 order {order}");
    }
}

#[test]
fn dopri5_dense_output_converges_with_order_four_or_better() {
    let errors: Vec<f64> = ORDER_STEPS
        .iter()
        .map(|&h| {
            let steps = (2.0 / h).round() as usize;
            // Midpoints and other off-grid points of every step, where only the interpolant
            // can answer.
            let times: Vec<f64> = (0..steps)
                .flat_map(|k| [0.3, 0.5, 0.8].map(|theta| (k as f64 + theta) * h))
                .collect();
            let (_, samples) = run(
                &dopri_fixed(h),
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
    eprintln!("DOPRI5 dense errors {errors:?} orders {measured:.3?}");
    // The continuous extension is of order 4, so its local error is O(h⁵) and does not
    // propagate: with the O(h⁵) global error of the grid, the error at off-grid points is O(h⁵).
    // A cubic Hermite interpolant (the extension without its d-term) measures 4 here.
    for order in measured {
        assert!(order > 4.6, "dense-output order {order}");
    }
}

#[test]
fn rk4_hermite_output_converges_with_order_four() {
    let errors: Vec<f64> = ORDER_STEPS
        .iter()
        .map(|&h| {
            let steps = (2.0 / h).round() as usize;
            let times: Vec<f64> = (0..steps).map(|k| (k as f64 + 0.5) * h).collect();
            let (_, samples) = run(
                &rk4(h),
                &ExpSin,
                &span(0.0, 2.0, &[1.0]),
                &Sampling::Times(times),
            )
            .unwrap();
            max_error(&samples, |t| vec![exp_sin(t)])
        })
        .collect();
    let measured = orders(&errors);
    eprintln!("RK4 Hermite errors {errors:?} orders {measured:.3?}");
    for order in measured {
        assert!((order - 4.0).abs() < 0.4, "Hermite order {order}");
    }
}

#[test]
fn global_error_decreases_with_the_tolerance() {
    let omega = 2.0 * PI;
    let system = Oscillator::free(omega);
    let problem = span(0.0, 5.0, &[1.0, 0.0]);
    let tolerances = [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let mut errors = Vec::new();
    let mut steps = Vec::new();
    for &tolerance in &tolerances {
        let (solution, _) = run(
            &dopri(tolerance, tolerance),
            &system,
            &problem,
            &Sampling::EveryStep,
        )
        .unwrap();
        let x = &solution.final_state;
        let error = (x[0] - (omega * 5.0).cos()).hypot(x[1] + omega * (omega * 5.0).sin());
        errors.push(error);
        steps.push(solution.statistics.accepted_steps);
    }
    eprintln!("tolerances {tolerances:?}\nerrors {errors:?}\nsteps {steps:?}");
    for (pair, tolerance) in errors.windows(2).zip(&tolerances) {
        assert!(
            pair[1] < pair[0],
            "error did not decrease below rtol {tolerance:e}: {errors:?}"
        );
    }
    // Tolerance proportionality: the error stays within a moderate multiple of the tolerance.
    for (error, tolerance) in errors.iter().zip(&tolerances) {
        assert!(
            *error < 1e3 * tolerance,
            "error {error:e} for tolerance {tolerance:e}"
        );
    }
    assert!(steps.windows(2).all(|pair| pair[1] > pair[0]));
}

// ---------------------------------------------------------------------------------------------
// Breakpoints
// ---------------------------------------------------------------------------------------------

fn ramp_exact(t: f64) -> f64 {
    (t - 0.5).max(0.0)
}

#[test]
fn dopri5_lands_on_a_breakpoint_and_is_exact() {
    for inclusive in [false, true] {
        let system = Ramp { at: 0.5, inclusive };
        let problem = Problem {
            breakpoints: &[0.5],
            ..span(0.0, 1.0, &[0.0])
        };
        let (solution, samples) = run(
            &dopri(1e-6, 1e-9),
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
        let statistics = solution.statistics;
        assert!(statistics.accepted_steps < 50, "{statistics:?}");
        assert_eq!(statistics.rejected_steps, 0, "{statistics:?}");
    }
}

#[test]
fn dopri5_without_the_breakpoint_still_works_but_rejects_steps() {
    let system = Ramp {
        at: 0.5,
        inclusive: false,
    };
    let (solution, _) = run(
        &dopri(1e-6, 1e-9),
        &system,
        &span(0.0, 1.0, &[0.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    let statistics = solution.statistics;
    eprintln!("ramp without breakpoint: {statistics:?}");
    assert!(statistics.rejected_steps > 0, "{statistics:?}");
    assert!((solution.final_state[0] - 0.5).abs() < 1e-5);
}

/// dx/dt = 1 below x = 1 and 3 above it: the slope jumps with the state, at t = 1, and
/// `x = t` before, `1 + 3(t − 1)` after. With `switching`, `g = x − 1` tells the solver.
struct StateKink {
    switching: bool,
}

impl OdeSystem for StateKink {
    fn dimension(&self) -> usize {
        1
    }
    fn state_names(&self) -> &[&'static str] {
        &["x"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = if x[0] < 1.0 { 1.0 } else { 3.0 };
    }
    fn switching_count(&self) -> usize {
        usize::from(self.switching)
    }
    fn switching(&self, _t: f64, x: &[f64], out: &mut [f64]) {
        out[0] = x[0] - 1.0;
    }
}

#[test]
fn every_adaptive_implicit_method_steps_onto_a_switching_function_instead_of_across_it() {
    let options = AdaptiveOptions {
        relative_tolerance: 1e-6,
        absolute_tolerance: 1e-9,
        ..AdaptiveOptions::default()
    };
    type Solve<'a> = &'a dyn Fn(&StateKink) -> Solution;
    let methods: [(&str, Solve); 2] = [
        ("TR-BDF2", &|system| {
            let solver = TrBdf2::new(TrBdf2Options::from_adaptive(&options)).unwrap();
            run(
                &solver,
                system,
                &span(0.0, 2.0, &[0.0]),
                &Sampling::EveryStep,
            )
            .unwrap()
            .0
        }),
        ("ROS34PW2", &|system| {
            let solver = Rosenbrock::new(RosenbrockOptions::from_adaptive(&options)).unwrap();
            run(
                &solver,
                system,
                &span(0.0, 2.0, &[0.0]),
                &Sampling::EveryStep,
            )
            .unwrap()
            .0
        }),
    ];
    // Dormand–Prince steps across: told or not, it runs the same steps.
    let explicit = DormandPrince::new(options.clone()).unwrap();
    let (told, _) = run(
        &explicit,
        &StateKink { switching: true },
        &span(0.0, 2.0, &[0.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    let (blind, _) = run(
        &explicit,
        &StateKink { switching: false },
        &span(0.0, 2.0, &[0.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert_eq!(told, blind);
    for (name, solve) in methods {
        let told = solve(&StateKink { switching: true });
        let blind = solve(&StateKink { switching: false });
        eprintln!("{name}: told {told:?}, blind {blind:?}");
        // Each side is linear in time, which every method integrates exactly: the error is
        // made at the crossing, which a told solver meets in a short step of its own.
        let (error_told, error_blind) = (
            (told.final_state[0] - 4.0).abs(),
            (blind.final_state[0] - 4.0).abs(),
        );
        assert!(error_told < 1e-5, "{name}: {told:?}");
        assert!(error_told < error_blind, "{name}: {told:?} {blind:?}");
        assert!(
            told.statistics.rejected_steps <= 2,
            "{name}: {:?}",
            told.statistics
        );
        assert!(
            blind.statistics.rejected_steps > told.statistics.rejected_steps,
            "{name}: told {:?}, blind {:?}",
            told.statistics,
            blind.statistics
        );
    }
}

#[test]
fn rk4_lands_on_a_breakpoint_off_its_grid() {
    let system = Ramp {
        at: 0.5,
        inclusive: false,
    };
    // 0.5 is not a multiple of 0.03: without the breakpoint a step straddles the jump.
    let with = Problem {
        breakpoints: &[0.5],
        ..span(0.0, 1.0, &[0.0])
    };
    let (solution, samples) = run(
        &rk4(0.03),
        &system,
        &with,
        &Sampling::Times(vec![0.25, 0.5, 0.51, 0.75, 1.0]),
    )
    .unwrap();
    for (t, x) in &samples {
        assert!((x[0] - ramp_exact(*t)).abs() < 1e-12, "x({t}) = {}", x[0]);
    }
    assert!((solution.final_state[0] - 0.5).abs() < 1e-12);

    let (solution, _) = run(
        &rk4(0.03),
        &system,
        &span(0.0, 1.0, &[0.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert!((solution.final_state[0] - 0.5).abs() > 1e-4);
}

#[test]
fn a_breakpoint_at_the_start_time_starts_on_its_right_side() {
    // `t <= 0` puts the jump's left side at t = 0 itself: only the breakpoint tells the
    // solvers that the solution leaves t = 0 on the right side.
    let system = Ramp {
        at: 0.0,
        inclusive: true,
    };
    let with = Problem {
        breakpoints: &[0.0],
        ..span(0.0, 1.0, &[0.0])
    };
    let adaptive = dopri(1e-6, 1e-9);
    let fixed = rk4(0.1);
    for solution in [
        run(&adaptive, &system, &with, &Sampling::EveryStep)
            .unwrap()
            .0,
        run(&fixed, &system, &with, &Sampling::EveryStep).unwrap().0,
    ] {
        assert!(
            (solution.final_state[0] - 1.0).abs() < 1e-12,
            "{solution:?}"
        );
    }
    let without = span(0.0, 1.0, &[0.0]);
    let solution = run(&fixed, &system, &without, &Sampling::EveryStep)
        .unwrap()
        .0;
    assert!((solution.final_state[0] - 1.0).abs() > 1e-3);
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
        &dopri(1e-6, 1e-9),
        &system,
        &problem,
        &Sampling::Times(times.clone()),
    )
    .unwrap();
    assert_eq!(samples.iter().map(|s| s.0).collect::<Vec<_>>(), times);
    assert!(samples[1].1[0].abs() < 1e-12);
    assert!((samples[2].1[0] - 0.5).abs() < 1e-12);

    let (_, samples) = run(
        &rk4(0.1),
        &system,
        &problem,
        &Sampling::Times(times.clone()),
    )
    .unwrap();
    assert_eq!(samples.iter().map(|s| s.0).collect::<Vec<_>>(), times);
}

// ---------------------------------------------------------------------------------------------
// Sampling
// ---------------------------------------------------------------------------------------------

#[test]
fn uniform_sampling_gives_the_exact_grid() {
    let system = Decay { rate: 1.0 };
    let problem = span(0.0, 1.0, &[1.0]);
    let sampling = Sampling::Uniform { interval: 0.1 };
    for (name, samples) in [
        (
            "DOPRI5",
            run(&dopri(1e-8, 1e-10), &system, &problem, &sampling)
                .unwrap()
                .1,
        ),
        (
            "RK4",
            run(&rk4(0.013), &system, &problem, &sampling).unwrap().1,
        ),
    ] {
        assert_eq!(samples.len(), 11, "{name}");
        for (k, (t, x)) in samples.iter().enumerate() {
            assert_eq!(*t, k as f64 * 0.1, "{name} sample {k}");
            assert!((x[0] - (-t).exp()).abs() < 1e-7, "{name} at {t}");
        }
    }
}

#[test]
fn uniform_sampling_includes_an_end_on_the_grid_only() {
    let system = Decay { rate: 1.0 };
    // 0.3 / 0.1 = 2.9999999999999996 in floating point: the end is still a grid point.
    let (solution, samples) = run(
        &dopri(1e-8, 1e-10),
        &system,
        &span(0.0, 0.3, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
    assert_eq!(times.len(), 4, "{times:?}");
    assert_eq!(times[3], 0.3);
    assert_eq!(samples[3].1, solution.final_state);

    // 1.05 is not: the last sample is at 1.0.
    let (_, samples) = run(
        &rk4(0.01),
        &system,
        &span(0.0, 1.05, &[1.0]),
        &Sampling::Uniform { interval: 0.1 },
    )
    .unwrap();
    assert_eq!(samples.len(), 11);
    assert_eq!(samples[10].0, 1.0);
}

#[test]
fn every_step_sampling_reports_the_start_and_each_accepted_step() {
    let system = Oscillator::free(3.0);
    let problem = span(0.5, 4.0, &[1.0, 0.0]);
    let (solution, samples) =
        run(&dopri(1e-7, 1e-9), &system, &problem, &Sampling::EveryStep).unwrap();
    assert_eq!(samples.len(), solution.statistics.accepted_steps + 1);
    assert!(solution.statistics.accepted_steps > 10);
    assert_eq!(samples[0].0, 0.5);
    assert_eq!(samples[0].1, vec![1.0, 0.0]);
    assert_eq!(samples.last().unwrap().0, 4.0);
    assert_eq!(samples.last().unwrap().1, solution.final_state);
    assert!(samples.windows(2).all(|pair| pair[1].0 > pair[0].0));

    let (solution, samples) = run(&rk4(0.01), &system, &problem, &Sampling::EveryStep).unwrap();
    assert_eq!(solution.statistics.accepted_steps, 350);
    assert_eq!(samples.len(), 351);
    assert!(samples.windows(2).all(|pair| pair[1].0 > pair[0].0));
}

#[test]
fn sampling_at_given_times_is_honoured() {
    let system = Decay { rate: 2.0 };
    let problem = span(0.0, 1.0, &[1.0]);
    let times = vec![0.0, 0.0123, 0.25, 0.5, 0.77, 0.999, 1.0];
    for (name, samples) in [
        (
            "DOPRI5",
            run(
                &dopri(1e-10, 1e-12),
                &system,
                &problem,
                &Sampling::Times(times.clone()),
            )
            .unwrap()
            .1,
        ),
        (
            "RK4",
            run(
                &rk4(1e-3),
                &system,
                &problem,
                &Sampling::Times(times.clone()),
            )
            .unwrap()
            .1,
        ),
    ] {
        assert_eq!(
            samples.iter().map(|s| s.0).collect::<Vec<_>>(),
            times,
            "{name}"
        );
        for (t, x) in &samples {
            assert!((x[0] - (-2.0 * t).exp()).abs() < 1e-9, "{name} at {t}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Failures
// ---------------------------------------------------------------------------------------------

#[test]
fn a_finite_time_blow_up_underflows_the_step_size() {
    // The numerical solution blows up where its own error puts the singularity: at t = 1 to
    // within a multiple of the tolerance that grows as the method's order falls.
    fn check<I: Integrator>(name: &str, make: impl Fn(f64) -> I, lowest: f64, slack: f64) {
        for tolerance in [1e-6, 1e-10] {
            let error = run(
                &make(tolerance),
                &BlowUp,
                &span(0.0, 2.0, &[1.0]),
                &Sampling::EveryStep,
            )
            .unwrap_err();
            eprintln!("{name}: blow-up at rtol {tolerance:e}: {error}");
            let SolverError::StepSizeUnderflow { time, step, state } = error.clone() else {
                panic!("{name}: expected StepSizeUnderflow, got {error:?}");
            };
            assert_eq!(state, "x", "{name}");
            assert!(
                time > lowest && time < 1.0 + slack * tolerance,
                "{name}: time {time}"
            );
            assert!(
                step < 16.0 * f64::EPSILON * time.abs(),
                "{name}: step {step}"
            );
            let message = error.to_string();
            assert!(message.contains("`x`"), "{name}: {message}");
            assert!(message.contains(&format!("{time}")), "{name}: {message}");
        }
    }
    let tolerances = |t: f64| AdaptiveOptions {
        relative_tolerance: t,
        absolute_tolerance: t,
        ..AdaptiveOptions::default()
    };
    check("DOPRI5", |t| dopri(t, t), 0.999, 10.0);
    check(
        "ROS34PW2",
        |t| Rosenbrock::new(RosenbrockOptions::from_adaptive(&tolerances(t))).unwrap(),
        0.99,
        1e3,
    );
    check(
        "TR-BDF2",
        |t| TrBdf2::new(TrBdf2Options::from_adaptive(&tolerances(t))).unwrap(),
        0.99,
        1e3,
    );
}

#[test]
fn the_step_budget_is_enforced() {
    let system = Decay { rate: 1.0 };
    let problem = span(0.0, 10.0, &[1.0]);
    let adaptive = DormandPrince::new(AdaptiveOptions {
        max_steps: 10,
        relative_tolerance: 1e-10,
        absolute_tolerance: 1e-12,
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let fixed = Rk4::new(FixedStepOptions {
        step: 0.1,
        max_steps: 10,
        ..FixedStepOptions::default()
    })
    .unwrap();
    for error in [
        run(&adaptive, &system, &problem, &Sampling::EveryStep).unwrap_err(),
        run(&fixed, &system, &problem, &Sampling::EveryStep).unwrap_err(),
    ] {
        let SolverError::StepBudgetExceeded {
            time, max_steps, ..
        } = error
        else {
            panic!("expected StepBudgetExceeded, got {error:?}");
        };
        assert_eq!(max_steps, 10);
        assert!(time > 0.0 && time < 10.0);
        assert!(error.to_string().contains("10 steps"));
    }
    // Exactly enough steps is within budget.
    let (solution, _) = run(
        &fixed,
        &system,
        &span(0.0, 1.0, &[1.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert_eq!(solution.statistics.accepted_steps, 10);
}

#[test]
fn the_wall_clock_budget_is_enforced() {
    let system = Decay { rate: 1.0 };
    let problem = span(0.0, 1.0, &[1.0]);
    let adaptive = DormandPrince::new(AdaptiveOptions {
        max_step: 1e-4,
        wall_clock_limit_s: Some(1e-9),
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let fixed = Rk4::new(FixedStepOptions {
        step: 1e-4,
        wall_clock_limit_s: Some(1e-9),
        ..FixedStepOptions::default()
    })
    .unwrap();
    for error in [
        run(&adaptive, &system, &problem, &Sampling::EveryStep).unwrap_err(),
        run(&fixed, &system, &problem, &Sampling::EveryStep).unwrap_err(),
    ] {
        assert!(
            matches!(error, SolverError::WallClockExceeded { limit_s, time, .. }
                if limit_s == 1e-9 && time < 1.0),
            "{error:?}"
        );
    }
}

fn assert_invalid(result: Result<impl std::fmt::Debug, SolverError>, expected: &str) {
    let name = match &result {
        Err(SolverError::InvalidOption { name, .. }) => Some(*name),
        _ => None,
    };
    assert_eq!(
        name,
        Some(expected),
        "expected InvalidOption, got {result:?}"
    );
}

#[test]
fn bad_options_are_rejected() {
    let base = AdaptiveOptions::default();
    for (options, name) in [
        (
            AdaptiveOptions {
                relative_tolerance: 0.0,
                ..base.clone()
            },
            "relative_tolerance",
        ),
        (
            AdaptiveOptions {
                relative_tolerance: f64::NAN,
                ..base.clone()
            },
            "relative_tolerance",
        ),
        (
            AdaptiveOptions {
                absolute_tolerance: -1e-9,
                ..base.clone()
            },
            "absolute_tolerance",
        ),
        (
            AdaptiveOptions {
                absolute_tolerance: f64::INFINITY,
                ..base.clone()
            },
            "absolute_tolerance",
        ),
        (
            AdaptiveOptions {
                max_step: 0.0,
                ..base.clone()
            },
            "max_step",
        ),
        (
            AdaptiveOptions {
                initial_step: Some(-1.0),
                ..base.clone()
            },
            "initial_step",
        ),
        (
            AdaptiveOptions {
                max_steps: 0,
                ..base.clone()
            },
            "max_steps",
        ),
        (
            AdaptiveOptions {
                wall_clock_limit_s: Some(f64::NAN),
                ..base.clone()
            },
            "wall_clock_limit_s",
        ),
    ] {
        assert_invalid(DormandPrince::new(options), name);
    }
    let solver = DormandPrince::new(base.clone()).unwrap();
    assert_eq!(solver.options(), &base);

    let base = FixedStepOptions::default();
    for (options, name) in [
        (
            FixedStepOptions {
                step: 0.0,
                ..base.clone()
            },
            "step",
        ),
        (
            FixedStepOptions {
                step: f64::INFINITY,
                ..base.clone()
            },
            "step",
        ),
        (
            FixedStepOptions {
                max_steps: 0,
                ..base.clone()
            },
            "max_steps",
        ),
        (
            FixedStepOptions {
                wall_clock_limit_s: Some(-1.0),
                ..base.clone()
            },
            "wall_clock_limit_s",
        ),
    ] {
        assert_invalid(Rk4::new(options), name);
    }
}

#[test]
fn bad_problems_and_samplings_are_rejected() {
    let system = Decay { rate: 1.0 };
    let every = Sampling::EveryStep;
    let adaptive = dopri(1e-6, 1e-9);
    let fixed = rk4(0.01);
    let cases: Vec<(Problem<'_>, Sampling, &str)> = vec![
        (span(0.0, 0.0, &[1.0]), every.clone(), "end_time"),
        (span(1.0, 0.5, &[1.0]), every.clone(), "end_time"),
        (span(0.0, f64::NAN, &[1.0]), every.clone(), "end_time"),
        (span(0.0, f64::INFINITY, &[1.0]), every.clone(), "end_time"),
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
            Sampling::Uniform { interval: f64::NAN },
            "sampling interval",
        ),
        (
            span(0.0, 1.0, &[1.0]),
            Sampling::Times(vec![0.5, 0.2]),
            "sampling times",
        ),
        (
            span(0.0, 1.0, &[1.0]),
            Sampling::Times(vec![0.5, 1.5]),
            "sampling times",
        ),
    ];
    for (problem, sampling, name) in &cases {
        assert_invalid(run(&adaptive, &system, problem, sampling), name);
        assert_invalid(run(&fixed, &system, problem, sampling), name);
    }
}

#[test]
fn a_wrong_initial_length_is_a_dimension_mismatch() {
    let system = Oscillator::free(1.0);
    let problem = span(0.0, 1.0, &[1.0, 0.0, 3.0]);
    for error in [
        run(&dopri(1e-6, 1e-9), &system, &problem, &Sampling::EveryStep).unwrap_err(),
        run(&rk4(0.1), &system, &problem, &Sampling::EveryStep).unwrap_err(),
    ] {
        assert_eq!(
            error,
            SolverError::DimensionMismatch {
                expected: 2,
                given: 3
            }
        );
        let message = error.to_string();
        assert!(message.contains('3') && message.contains('2'), "{message}");
    }
}

// ---------------------------------------------------------------------------------------------
// Cost accounting
// ---------------------------------------------------------------------------------------------

/// Counts its own right-hand-side evaluations, to check the solver's count against.
struct Counted<S> {
    inner: S,
    calls: std::cell::Cell<usize>,
}

impl<S> Counted<S> {
    fn new(inner: S) -> Self {
        Self {
            inner,
            calls: std::cell::Cell::new(0),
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
}

#[test]
fn rk4_costs_four_evaluations_per_step_plus_one_and_one_per_breakpoint() {
    let system = Counted::new(Decay { rate: 1.0 });
    let (solution, _) = run(
        &rk4(0.01),
        &system,
        &span(0.0, 1.0, &[1.0]),
        &Sampling::Uniform { interval: 0.05 },
    )
    .unwrap();
    let statistics = solution.statistics;
    assert_eq!(statistics.accepted_steps, 100);
    assert_eq!(statistics.rejected_steps, 0);
    assert_eq!(statistics.rhs_evaluations, 4 * 100 + 1);
    assert_eq!(statistics.rhs_evaluations, system.calls.get());

    // A breakpoint off the grid: 51 steps to reach it (the last one shortened), 50 after it.
    let system = Counted::new(Decay { rate: 1.0 });
    let problem = Problem {
        breakpoints: &[0.505],
        ..span(0.0, 1.0, &[1.0])
    };
    let (solution, _) = run(&rk4(0.01), &system, &problem, &Sampling::EveryStep).unwrap();
    let statistics = solution.statistics;
    assert_eq!(statistics.accepted_steps, 101);
    assert_eq!(statistics.rhs_evaluations, 4 * 101 + 1 + 1);
    assert_eq!(statistics.rhs_evaluations, system.calls.get());
}

#[test]
fn dopri5_costs_six_evaluations_per_attempt() {
    let ramp = || Ramp {
        at: 0.5,
        inclusive: false,
    };
    // Without the breakpoint, so that there are rejections to count; first step given.
    let system = Counted::new(ramp());
    let given = DormandPrince::new(AdaptiveOptions {
        initial_step: Some(1e-3),
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let (solution, _) = run(
        &given,
        &system,
        &span(0.0, 1.0, &[0.0]),
        &Sampling::EveryStep,
    )
    .unwrap();
    let s = solution.statistics;
    assert!(s.rejected_steps > 0);
    assert_eq!(
        s.rhs_evaluations,
        6 * (s.accepted_steps + s.rejected_steps) + 1
    );
    assert_eq!(s.rhs_evaluations, system.calls.get());

    // The automatic initial step costs one more evaluation.
    let system = Counted::new(Oscillator::free(5.0));
    let (solution, _) = run(
        &dopri(1e-8, 1e-10),
        &system,
        &span(0.0, 3.0, &[1.0, 0.0]),
        &Sampling::Uniform { interval: 0.01 },
    )
    .unwrap();
    let s = solution.statistics;
    assert_eq!(
        s.rhs_evaluations,
        6 * (s.accepted_steps + s.rejected_steps) + 2
    );
    assert_eq!(s.rhs_evaluations, system.calls.get());

    // Each breakpoint restart costs one more.
    let system = Counted::new(ramp());
    let problem = Problem {
        breakpoints: &[0.25, 0.5, 0.75],
        ..span(0.0, 1.0, &[0.0])
    };
    let (solution, _) = run(&given, &system, &problem, &Sampling::EveryStep).unwrap();
    let s = solution.statistics;
    assert_eq!(
        s.rhs_evaluations,
        6 * (s.accepted_steps + s.rejected_steps) + 1 + 3
    );
    assert_eq!(s.rhs_evaluations, system.calls.get());
}

// ---------------------------------------------------------------------------------------------
// The single-step engine
// ---------------------------------------------------------------------------------------------

#[test]
fn rk4_stepper_reproduces_the_solver() {
    let system = Oscillator {
        omega: 4.0,
        zeta: 0.1,
        force: 2.0,
        forcing_frequency: 3.0,
    };
    let h = 0.01;
    let mut stepper = Rk4Stepper::new(2);
    assert_eq!(stepper.dimension(), 2);
    let mut state = [0.3, -0.2];
    let mut stepped = vec![(0.0, state.to_vec())];
    for k in 0..100 {
        let t = k as f64 * h;
        stepper.step(&system, t, h, &mut state);
        stepped.push(((k + 1) as f64 * h, state.to_vec()));
    }
    let (_, samples) = run(
        &rk4(h),
        &system,
        &span(0.0, 1.0, &[0.3, -0.2]),
        &Sampling::EveryStep,
    )
    .unwrap();
    assert_eq!(samples.len(), stepped.len());
    for ((t_solver, x_solver), (t_stepper, x_stepper)) in samples.iter().zip(&stepped) {
        assert!((t_solver - t_stepper).abs() < 1e-15);
        // Not bitwise: the solver's steps are differences of grid points `k·h`, which differ
        // from `h` by round-off.
        for (a, b) in x_solver.iter().zip(x_stepper) {
            assert!((a - b).abs() < 1e-12, "at t = {t_solver}: {a} vs {b}");
        }
    }
    // One step of a decay against the RK4 amplification factor 1 − z + z²/2 − z³/6 + z⁴/24.
    let mut x = [1.0];
    Rk4Stepper::new(1).step(&Decay { rate: 2.0 }, 0.0, 0.1, &mut x);
    let z: f64 = 0.2;
    let factor = 1.0 - z + z * z / 2.0 - z.powi(3) / 6.0 + z.powi(4) / 24.0;
    assert!((x[0] - factor).abs() < 1e-15);
}

// ---------------------------------------------------------------------------------------------
// The conformance suite: every integrator runs it by one call
// ---------------------------------------------------------------------------------------------

/// How the suite builds an integrator.
#[derive(Debug, Clone, Copy)]
enum Setting {
    /// A constant step `h` (adaptive methods: tolerances so loose that nothing is rejected, and
    /// the first and largest step both `h`).
    Step(f64),
    /// A step budget of `n`, with the method's usual accuracy.
    Budget(usize),
}

/// One method under test: how to build it, and the orders it must show at a constant step.
struct Subject<I> {
    name: &'static str,
    make: fn(Setting) -> I,
    /// Order of the error at the step ends.
    order: f64,
    /// Order of the dense output between step ends.
    dense_order: f64,
}

/// Errors at `t = 1` and at mid-step samples of `x' = −x` over [0, 1] for steps 1/10 … 1/80.
fn decay_errors<I: Integrator>(make: fn(Setting) -> I) -> (Vec<f64>, Vec<f64>) {
    let (mut ends, mut dense) = (Vec::new(), Vec::new());
    for steps in [10u32, 20, 40, 80] {
        let h = 1.0 / f64::from(steps);
        let mids: Vec<f64> = (0..steps).map(|k| (f64::from(k) + 0.5) * h).collect();
        let (solution, samples) = run(
            &make(Setting::Step(h)),
            &Decay { rate: 1.0 },
            &span(0.0, 1.0, &[1.0]),
            &Sampling::Times(mids),
        )
        .unwrap();
        assert_eq!(solution.statistics.accepted_steps, steps as usize);
        assert_eq!(solution.statistics.rejected_steps, 0);
        ends.push((solution.final_state[0] - (-1.0f64).exp()).abs());
        dense.push(max_error(&samples, |t| vec![(-t).exp()]));
    }
    (ends, dense)
}

/// The interface every method resumes through ([`Resumable`]): started and stepped to the
/// end it gives the solve's result to the bit; stepped through stops, it lands on each, its
/// dense output and its end stay accurate, it refuses a stop behind it and a time outside its
/// last step; a restart or a state set keeps the step size, and the run goes on from the state
/// set.
fn resumes<I: Integrator>(subject: &Subject<I>) {
    let name = subject.name;
    let system = Decay { rate: 1.0 };
    let solver = (subject.make)(Setting::Budget(100_000));
    let start = Start {
        time: 0.0,
        state: &[1.0],
        jump: false,
        end_time: 1.0,
    };
    let mut quiet = |_: f64, _: &[f64]| {};

    // The solve is the loop over the stepper.
    let solved = solver
        .solve(
            &system,
            &span(0.0, 1.0, &[1.0]),
            &Sampling::EveryStep,
            &mut quiet,
        )
        .unwrap();
    let mut stepper = solver.start(&system, start).unwrap();
    stepper
        .advance_to(&system, Stop::at(1.0), &mut quiet)
        .unwrap();
    assert_eq!(stepper.time(), 1.0, "{name}");
    assert_eq!(stepper.state(), solved.final_state.as_slice(), "{name}");
    assert_eq!(stepper.statistics(), solved.statistics, "{name}");

    // Stops every 0.1 s: landed on exactly, the dense output inside each step accurate.
    let mut stepper = solver.start(&system, start).unwrap();
    let mut out = [0.0];
    let mut worst: f64 = 0.0;
    for k in 1..=10 {
        let stop = f64::from(k) / 10.0;
        while stepper.time() < stop {
            let from = stepper.time();
            let reached = stepper.step(&system, Stop::at(stop), &mut quiet).unwrap();
            assert!(
                reached > from && reached <= stop,
                "{name}: {from} → {reached}"
            );
            let middle = 0.5 * (from + reached);
            stepper.interpolate(middle, &mut out).unwrap();
            worst = worst.max((out[0] - (-middle).exp()).abs());
            assert!(
                stepper.interpolate(reached + 1e-3, &mut out).is_err(),
                "{name}"
            );
            assert!(
                stepper.interpolate(from - 1e-3, &mut out).is_err(),
                "{name}"
            );
        }
        assert_eq!(stepper.time(), stop, "{name}");
        assert!(
            (stepper.state()[0] - (-stop).exp()).abs() < 1e-3,
            "{name}: x({stop}) = {:?}",
            stepper.state()
        );
    }
    assert!(worst < 1e-3, "{name}: dense output off by {worst}");
    assert!(
        matches!(
            stepper.step(&system, Stop::at(1.0), &mut quiet),
            Err(SolverError::InvalidOption {
                name: "stop time",
                ..
            })
        ),
        "{name}"
    );

    // A restart keeps the step size; a state set restarts the run from it.
    let step_size = stepper.step_size();
    stepper.restart(&system).unwrap();
    assert_eq!(stepper.step_size(), step_size, "{name}");
    assert!(stepper.interpolate(1.0, &mut out).is_err(), "{name}");
    stepper.set_state(&system, &[2.0]).unwrap();
    assert_eq!(stepper.step_size(), step_size, "{name}");
    assert_eq!(stepper.state(), [2.0], "{name}");
    stepper
        .advance_to(&system, Stop::at(2.0), &mut quiet)
        .unwrap();
    let expected = 2.0 * (-1.0f64).exp();
    assert!(
        (stepper.state()[0] - expected).abs() < 2e-3,
        "{name}: {:?} against {expected}",
        stepper.state()
    );
    assert!(
        matches!(
            stepper.set_state(&system, &[1.0, 2.0]),
            Err(SolverError::DimensionMismatch { .. })
        ),
        "{name}"
    );
    assert!(
        matches!(
            stepper.set_state(&system, &[f64::NAN]),
            Err(SolverError::NonFiniteState { .. })
        ),
        "{name}"
    );
}

/// Order, dense output, breakpoints, sampling, budgets and typed errors of `subject`, and the
/// resumable interface.
fn conformance<I: Integrator>(subject: &Subject<I>) {
    let name = subject.name;
    resumes(subject);

    // Orders at the step ends and of the dense output (the mean of the three measured).
    let (ends, dense) = decay_errors(subject.make);
    let mean = |values: Vec<f64>| values.iter().sum::<f64>() / values.len() as f64;
    let end_order = mean(orders(&ends));
    let dense_order = mean(orders(&dense));
    eprintln!("{name}: order {end_order:.2} ({ends:?}), dense {dense_order:.2} ({dense:?})");
    assert!(
        (end_order - subject.order).abs() < 0.3,
        "{name}: order {end_order} ≠ {}",
        subject.order
    );
    assert!(
        dense_order > subject.dense_order - 0.3,
        "{name}: dense output order {dense_order} < {}",
        subject.dense_order
    );

    // Breakpoints: a ramp that starts at 0.5 is integrated exactly by landing there, whichever
    // side of the jump the system puts 0.5 itself; a sample at the breakpoint appears once.
    for inclusive in [false, true] {
        let problem = Problem {
            breakpoints: &[0.5],
            ..span(0.0, 1.0, &[0.0])
        };
        let (solution, samples) = run(
            &(subject.make)(Setting::Step(0.3)),
            &Ramp { at: 0.5, inclusive },
            &problem,
            &Sampling::Uniform { interval: 0.25 },
        )
        .unwrap();
        let times: Vec<f64> = samples.iter().map(|(t, _)| *t).collect();
        assert_eq!(times, [0.0, 0.25, 0.5, 0.75, 1.0], "{name}");
        for (t, x) in &samples {
            assert!(
                (x[0] - ramp_exact(*t)).abs() < 1e-12,
                "{name}: x({t}) = {x:?}"
            );
        }
        assert!((solution.final_state[0] - 0.5).abs() < 1e-12, "{name}");
    }

    // The grid and every accepted step end, told apart: disjoint, together ascending, the
    // steps those of an every-step run.
    let samples = std::cell::RefCell::new(Vec::new());
    struct Both<'a>(&'a std::cell::RefCell<Vec<(f64, bool)>>);
    impl Observer for Both<'_> {
        fn observe(&mut self, time: f64, _state: &[f64]) {
            self.0.borrow_mut().push((time, true));
        }
        fn observe_step(&mut self, time: f64, _state: &[f64]) {
            self.0.borrow_mut().push((time, false));
        }
    }
    let solver = (subject.make)(Setting::Step(0.033));
    let problem = span(0.0, 1.0, &[1.0]);
    let solution = solver
        .solve(
            &Decay { rate: 1.0 },
            &problem,
            &Sampling::UniformAndSteps { interval: 0.1 },
            &mut Both(&samples),
        )
        .unwrap();
    let samples = samples.into_inner();
    let grid: Vec<f64> = samples.iter().filter(|s| s.1).map(|s| s.0).collect();
    assert_eq!(grid.len(), 11, "{name}: {grid:?}");
    let steps = samples.iter().filter(|s| !s.1).count();
    // Every step end but the last, which is the grid's end point.
    assert_eq!(steps, solution.statistics.accepted_steps - 1, "{name}");
    assert!(samples.windows(2).all(|w| w[1].0 > w[0].0), "{name}");

    // Budgets: the step budget, named with the time reached.
    let result = (subject.make)(Setting::Budget(5)).solve(
        &Oscillator::free(2.0 * PI),
        &span(0.0, 100.0, &[1.0, 0.0]),
        &Sampling::EveryStep,
        &mut |_, _: &[f64]| {},
    );
    match result {
        Err(SolverError::StepBudgetExceeded {
            max_steps, time, ..
        }) => {
            assert_eq!(max_steps, 5, "{name}");
            assert!(time > 0.0 && time < 100.0, "{name}");
        }
        other => panic!("{name}: {other:?}"),
    }

    // Errors: a NaN derivative names the state, a time inside the step and the step, in the
    // message too; a non-finite initial state; a wrong initial length; an empty time span.
    let result = (subject.make)(Setting::Step(0.01)).solve(
        &NanAfter { after: 0.5 },
        &span(0.0, 1.0, &[1.0, 0.0]),
        &Sampling::EveryStep,
        &mut |_, _: &[f64]| {},
    );
    match result {
        Err(error @ SolverError::NonFiniteState { .. }) => {
            let SolverError::NonFiniteState { time, step, state } = error.clone() else {
                unreachable!()
            };
            assert_eq!(state, "speed", "{name}");
            assert!((0.5..=0.52).contains(&time), "{name}: t = {time}");
            assert!(step > 0.0 && step <= 0.0101, "{name}: step {step}");
            let message = error.to_string();
            assert!(message.contains("speed"), "{name}: {message}");
            assert!(message.contains(&format!("{time}")), "{name}: {message}");
        }
        other => panic!("{name}: {other:?}"),
    }
    // A non-finite initial state, named before any step.
    let result = (subject.make)(Setting::Step(0.01)).solve(
        &Oscillator::free(1.0),
        &span(0.0, 1.0, &[0.0, f64::INFINITY]),
        &Sampling::EveryStep,
        &mut |_, _: &[f64]| {},
    );
    assert!(
        matches!(
            result,
            Err(SolverError::NonFiniteState {
                ref state,
                time: 0.0,
                ..
            }) if state == "velocity"
        ),
        "{name}: {result:?}"
    );
    let result = (subject.make)(Setting::Step(0.01)).solve(
        &Decay { rate: 1.0 },
        &span(0.0, 1.0, &[1.0, 2.0]),
        &Sampling::EveryStep,
        &mut |_, _: &[f64]| {},
    );
    assert!(
        matches!(
            result,
            Err(SolverError::DimensionMismatch {
                expected: 1,
                given: 2
            })
        ),
        "{name}: {result:?}"
    );
    let result = (subject.make)(Setting::Step(0.01)).solve(
        &Decay { rate: 1.0 },
        &span(1.0, 1.0, &[1.0]),
        &Sampling::EveryStep,
        &mut |_, _: &[f64]| {},
    );
    assert!(
        matches!(
            result,
            Err(SolverError::InvalidOption {
                name: "end_time",
                ..
            })
        ),
        "{name}: {result:?}"
    );
}

/// The options of an adaptive method for a `setting`, from its own defaults.
fn adaptive_setting(setting: Setting) -> AdaptiveOptions {
    match setting {
        Setting::Step(h) => AdaptiveOptions {
            relative_tolerance: 1e6,
            absolute_tolerance: 1e6,
            max_step: h,
            initial_step: Some(h),
            ..AdaptiveOptions::default()
        },
        Setting::Budget(n) => AdaptiveOptions {
            max_steps: n,
            ..AdaptiveOptions::default()
        },
    }
}

fn fixed_setting(setting: Setting) -> FixedStepOptions {
    match setting {
        Setting::Step(h) => FixedStepOptions {
            step: h,
            ..FixedStepOptions::default()
        },
        Setting::Budget(n) => FixedStepOptions {
            step: 0.01,
            max_steps: n,
            ..FixedStepOptions::default()
        },
    }
}

#[test]
fn dormand_prince_conforms() {
    conformance(&Subject {
        name: "DOPRI5",
        make: |s| DormandPrince::new(adaptive_setting(s)).unwrap(),
        order: 5.0,
        dense_order: 4.0,
    });
}

#[test]
fn rk4_conforms() {
    conformance(&Subject {
        name: "RK4",
        make: |s| Rk4::new(fixed_setting(s)).unwrap(),
        order: 4.0,
        dense_order: 4.0,
    });
}

#[test]
fn rosenbrock_conforms() {
    conformance(&Subject {
        name: "ROS34PW2",
        make: |s| Rosenbrock::new(RosenbrockOptions::from_adaptive(&adaptive_setting(s))).unwrap(),
        order: 3.0,
        dense_order: 3.0,
    });
}

#[test]
fn trbdf2_conforms() {
    conformance(&Subject {
        name: "TR-BDF2",
        make: |s| TrBdf2::new(TrBdf2Options::from_adaptive(&adaptive_setting(s))).unwrap(),
        order: 2.0,
        dense_order: 2.0,
    });
}

/// The same methods with the iteration matrix factorised by the sparse LU: the conformance
/// suite's orders, dense output and error paths hold for either linear solver.
#[test]
fn the_implicit_methods_conform_with_the_sparse_lu() {
    conformance(&Subject {
        name: "ROS34PW2 (sparse LU)",
        make: |s| {
            Rosenbrock::new(RosenbrockOptions {
                linear_solver: LinearSolver::Sparse,
                ..RosenbrockOptions::from_adaptive(&adaptive_setting(s))
            })
            .unwrap()
        },
        order: 3.0,
        dense_order: 3.0,
    });
    conformance(&Subject {
        name: "TR-BDF2 (sparse LU)",
        make: |s| {
            TrBdf2::new(TrBdf2Options {
                linear_solver: LinearSolver::Sparse,
                ..TrBdf2Options::from_adaptive(&adaptive_setting(s))
            })
            .unwrap()
        },
        order: 2.0,
        dense_order: 2.0,
    });
}

#[test]
fn linearly_implicit_ros2_conforms() {
    conformance(&Subject {
        name: "ROS2",
        make: |s| {
            let fixed = fixed_setting(s);
            LinearlyImplicit::new(LinearlyImplicitOptions {
                step: fixed.step,
                max_steps: fixed.max_steps,
                ..LinearlyImplicitOptions::default()
            })
            .unwrap()
        },
        order: 2.0,
        dense_order: 2.0,
    });
}

#[test]
fn automatic_conforms_and_picks_the_explicit_method_for_a_mild_problem() {
    conformance(&Subject {
        name: "automatic",
        make: |s| Automatic::new(adaptive_setting(s)).unwrap(),
        order: 5.0,
        dense_order: 4.0,
    });
    let mild = Automatic::choose(&Decay { rate: 1.0 }, &span(0.0, 1.0, &[1.0])).unwrap();
    assert!(
        !mild.stiff && (mild.spectral_radius - 1.0).abs() < 1e-6,
        "{mild:?}"
    );
    // ρ·T/3.3 = 1e6·1/3.3 explicit steps, far above the threshold: stiff.
    let stiff = Automatic::choose(&Decay { rate: 1e6 }, &span(0.0, 1.0, &[1.0])).unwrap();
    assert!(
        stiff.stiff && stiff.explicit_steps > STIFF_STEP_THRESHOLD,
        "{stiff:?}"
    );
    // The same system over a span short enough for the stability bound: explicit.
    let short = Automatic::choose(&Decay { rate: 1e6 }, &span(0.0, 1e-4, &[1.0])).unwrap();
    assert!(!short.stiff, "{short:?}");
}

/// A mass that rests inside a clearance and meets a stiff one-sided spring beyond it:
/// `x'' = −(k/m)·max(x − gap, 0)`. At rest the Jacobian is that of a free mass (eigenvalues
/// 0); with the contact closed its eigenvalues are `±i·√(k/m)`.
struct ClearanceContact {
    stiffness_over_mass: f64,
    gap: f64,
    closed_jacobian: bool,
}

impl OdeSystem for ClearanceContact {
    fn dimension(&self) -> usize {
        2
    }
    fn state_names(&self) -> &[&'static str] {
        &["position", "velocity"]
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.stiffness_over_mass * (x[0] - self.gap).max(0.0);
    }
    fn stiffest_jacobian(&self, _t: f64, _x: &[f64], out: &mut [f64]) -> bool {
        if self.closed_jacobian {
            out.copy_from_slice(&[0.0, 1.0, -self.stiffness_over_mass, 0.0]);
        }
        self.closed_jacobian
    }
}

#[test]
fn automatic_judges_stiffness_with_the_contact_closed() {
    // ω = √(k/m) = 1e4 1/s: over 10 s the stability bound asks for 1e5/3.3 ≈ 30 000 explicit
    // steps, though at rest, inside the clearance, the Jacobian has no eigenvalue but 0.
    let problem = span(0.0, 10.0, &[0.0, 0.0]);
    let system = |closed_jacobian| ClearanceContact {
        stiffness_over_mass: 1e8,
        gap: 1e-3,
        closed_jacobian,
    };
    let at_rest = Automatic::choose(&system(false), &problem).unwrap();
    assert!(
        !at_rest.stiff && at_rest.spectral_radius < 1e-6,
        "{at_rest:?}"
    );
    let closed = Automatic::choose(&system(true), &problem).unwrap();
    assert!(closed.stiff, "{closed:?}");
    assert!((closed.spectral_radius - 1e4).abs() < 1e-6, "{closed:?}");
    assert!(
        (closed.explicit_steps - 1e5 / 3.3).abs() < 1e-6,
        "{closed:?}"
    );
    // A non-finite stiffest Jacobian counts as stiff: the safe choice.
    struct Broken;
    impl OdeSystem for Broken {
        fn dimension(&self) -> usize {
            1
        }
        fn state_names(&self) -> &[&'static str] {
            &["x"]
        }
        fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
        fn stiffest_jacobian(&self, _t: f64, _x: &[f64], out: &mut [f64]) -> bool {
            out[0] = f64::NAN;
            true
        }
    }
    let broken = Automatic::choose(&Broken, &span(0.0, 1.0, &[1.0])).unwrap();
    assert!(broken.stiff, "{broken:?}");
}

/// TR-BDF2 on a stiff problem: far fewer steps than DOPRI5 at the same tolerance, the same
/// answer, and an L-stable damping of the fast component.
#[test]
fn trbdf2_is_efficient_on_a_stiff_problem() {
    struct StiffPair;
    impl OdeSystem for StiffPair {
        fn dimension(&self) -> usize {
            2
        }
        fn state_names(&self) -> &[&'static str] {
            &["fast", "slow"]
        }
        fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            // The fast state follows cos t closely: x1 ≈ cos t + O(1e-6).
            dx[0] = -1e6 * (x[0] - t.cos());
            dx[1] = -x[1];
        }
    }
    let problem = span(0.0, 2.0, &[0.0, 1.0]);
    let options = AdaptiveOptions {
        relative_tolerance: 1e-6,
        absolute_tolerance: 1e-9,
        ..AdaptiveOptions::default()
    };
    let stiff = TrBdf2::new(TrBdf2Options::from_adaptive(&options)).unwrap();
    let (implicit, _) = run(&stiff, &StiffPair, &problem, &Sampling::EveryStep).unwrap();
    let (explicit, _) = run(
        &DormandPrince::new(options).unwrap(),
        &StiffPair,
        &problem,
        &Sampling::EveryStep,
    )
    .unwrap();
    let s = implicit.statistics;
    eprintln!(
        "stiff pair: TR-BDF2 {s:?}, DOPRI5 {:?}",
        explicit.statistics
    );
    assert!(10 * s.accepted_steps < explicit.statistics.accepted_steps);
    assert!((implicit.final_state[0] - 2f64.cos()).abs() < 1e-5);
    assert!((implicit.final_state[1] - (-2f64).exp()).abs() < 1e-5);
    // A linear system: the finite-difference Jacobian is exact and Newton converges at once,
    // so a new one is taken only after a rejection and every 100 steps (its largest age).
    assert!(
        s.jacobian_evaluations <= 1 + s.rejected_steps + s.accepted_steps / 100,
        "{s:?}"
    );
    assert!(s.factorisations < s.accepted_steps, "{s:?}");
}

//! The EMA's linear model against physics and against the nonlinear simulation.
#![allow(clippy::unwrap_used, clippy::panic)]

mod doc_figures;

use doc_figures::Doc;
use ema_solver::Mat;
use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::linear::{
    LinearisationOptions, dc_gain, frequency_response as response, linearise,
};
use ema_solver::model::{Model, StateKind};
use ema_solver::system::{InputOutputSystem, OdeSystem};
use ema_system::linear::{
    LinearOptions, LoopConfiguration, OUTPUTS, linear_model, linearisation, modes,
    position_loop_margins, series_formula_hz,
};
use ema_system::{Actuator, Command, EmaParameters};

fn with(settings: &[&str]) -> EmaParameters {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    p
}

fn max_relative_difference(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let scale = (0..a.nrows())
        .flat_map(|i| (0..a.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| a[(i, j)].abs())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for i in 0..a.nrows() {
        // Row-wise scale: each equation has its own units.
        let row_scale = (0..a.ncols())
            .map(|j| a[(i, j)].abs())
            .fold(scale * 1e-300, f64::max);
        for j in 0..a.ncols() {
            worst = worst.max((a[(i, j)] - b[(i, j)]).abs() / row_scale);
        }
    }
    worst
}

/// A declared model seen as `dx/dt = f(x, u)`, `y = g(x, u)` by its plain `f64` evaluation, for
/// central differences.
struct Numeric<'a>(&'a Model);

impl InputOutputSystem for Numeric<'_> {
    fn state_count(&self) -> usize {
        self.0.state_count()
    }
    fn input_count(&self) -> usize {
        self.0.input_count()
    }
    fn output_count(&self) -> usize {
        OUTPUTS.len()
    }
    fn state_labels(&self) -> Vec<String> {
        self.0.state_names().to_vec()
    }
    fn input_labels(&self) -> Vec<String> {
        self.0.input_names().to_vec()
    }
    fn output_labels(&self) -> Vec<String> {
        OUTPUTS.iter().map(|s| (*s).to_owned()).collect()
    }
    fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.0.derivatives(x, u, dx);
    }
    fn outputs(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        let mut dx = vec![0.0; x.len()];
        let mut signals = vec![0.0; self.0.signal_count()];
        self.0.evaluate(x, u, &mut dx, &mut signals);
        for (out, name) in y.iter_mut().zip(OUTPUTS) {
            *out = Model::value(self.0.quantity(name).unwrap(), x, u, &signals);
        }
    }
}

#[test]
fn exact_jacobians_match_central_differences_of_the_nonlinear_rhs() {
    for settings in [
        &[][..],
        &["controller.position_sensor=lvdt"][..],
        &["controller.force_feedback=true", "controller.speed_ki=3"][..],
    ] {
        for configuration in [
            LoopConfiguration::Closed,
            LoopConfiguration::OpenAtPositionError,
        ] {
            let p = with(settings);
            let (exact, model) =
                linearisation(&p, &LinearOptions::default(), configuration).unwrap();
            let exact = exact.model;
            // Steps suited to each state's size: µm for positions, mm/s for velocities.
            let scales = model
                .states()
                .iter()
                .map(|s| match s.kind {
                    StateKind::Position => 1e-6,
                    StateKind::Velocity => 1e-3,
                    _ => 1.0,
                })
                .collect();
            let zero_state = vec![0.0; model.state_count()];
            let inputs = vec![0.0; model.input_count()];
            let numeric = linearise(
                &Numeric(&model),
                &zero_state,
                &inputs,
                &LinearisationOptions {
                    state_scales: Some(scales),
                    input_scales: Some(vec![1e-6; model.input_count()]),
                    ..LinearisationOptions::default()
                },
            )
            .unwrap();
            for (name, a, b) in [
                ("A", &exact.a, &numeric.a),
                ("B", &exact.b, &numeric.b),
                ("C", &exact.c, &numeric.c),
                ("D", &exact.d, &numeric.d),
            ] {
                let diff = max_relative_difference(a, b);
                assert!(
                    diff < 1e-7,
                    "{settings:?} {configuration:?} {name}: {diff:e}"
                );
            }
        }
    }
}

/// `dx/dt = A x + B u(t)` for a step of the position command at t = 0.
struct LinearStep {
    a: Mat<f64>,
    b: Mat<f64>,
    amplitude: f64,
    names: Vec<String>,
}

impl OdeSystem for LinearStep {
    fn dimension(&self) -> usize {
        self.a.nrows()
    }
    fn state_name(&self, index: usize) -> &str {
        self.names.get(index).map_or("?", String::as_str)
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        for (i, d) in dx.iter_mut().enumerate() {
            *d = (0..x.len()).map(|j| self.a[(i, j)] * x[j]).sum::<f64>()
                + self.b[(i, 0)] * self.amplitude;
        }
    }
}

#[test]
fn linear_small_step_matches_the_nonlinear_simulation() {
    // Clearance 0, friction off and an ideal gear: the nonlinear model differs from the
    // linear one only by the contact that never pulls and the saturations, which a 10 µm step
    // does not reach.
    let p = with(&[
        "prsm.clearance=0",
        "prsm.coulomb_torque=0",
        "prsm.stribeck_torque=0",
        "prsm.load_friction_d=0",
        "prsm.load_friction_c=0",
        "gear.efficiency=1",
    ]);
    let amplitude = 1e-5;
    let options = LinearOptions {
        remove_inert_states: false,
        ..LinearOptions::default()
    };
    let model = linear_model(&p, &options, LoopConfiguration::Closed).unwrap();
    let linear = LinearStep {
        a: model.a.clone(),
        b: model.b.clone(),
        amplitude,
        names: model.state_names.clone(),
    };
    let nonlinear = Actuator::new(
        &p,
        Command::Step {
            time: 0.0,
            amplitude,
        },
    )
    .unwrap();
    let solver = DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-8,
        absolute_tolerance: 1e-14,
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let problem = Problem {
        start_time: 0.0,
        end_time: 1.0,
        initial_state: &[0.0; 14],
        breakpoints: &[],
    };
    let surface = nonlinear.model().state_index("surface_position").unwrap();
    let mut linear_trace = Vec::new();
    solver
        .solve(
            &linear,
            &problem,
            &Sampling::Uniform { interval: 1e-3 },
            &mut |_t: f64, x: &[f64]| linear_trace.push(x[surface]),
        )
        .unwrap();
    let mut nonlinear_trace = Vec::new();
    solver
        .solve(
            &nonlinear,
            &problem,
            &Sampling::Uniform { interval: 1e-3 },
            &mut |_t: f64, x: &[f64]| nonlinear_trace.push(x[surface]),
        )
        .unwrap();
    let worst = linear_trace
        .iter()
        .zip(&nonlinear_trace)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let peak = linear_trace.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(peak > 0.5 * amplitude);
    assert!(worst < 0.01 * amplitude, "worst {worst:e}");
    // The figures docs/linear-analysis.md quotes of this comparison.
    Doc::read("linear-analysis.md").check(
        "the linear model's 10 µm step against the nonlinear simulation of the same step \
         (clearance 0, friction off, η = 1: worst difference 8.6e-12 m on an 11 µm response)",
        &[amplitude * 1e6, 0.0, 1.0, worst, peak * 1e6],
    );
}

#[test]
fn dc_gain_equals_the_static_force_balance() {
    // At rest every spring carries the aerodynamic force F = k_aero·xs; the speed loop holds
    // the motor torque r·F with a speed error r·F/(Kt·Kv), so the position error is
    // r·F/(Kt·Kv·Kp). Solving the chain for F gives the static rod position.
    let p = EmaParameters::default();
    let s = &p.structure;
    let r = p.travel_per_motor_radian();
    let compliance = 1.0 / s.aero_stiffness
        + 1.0 / s.transmission_stiffness
        + 1.0 / s.nut_rod_stiffness
        + 1.0 / p.prsm.contact_stiffness
        + 1.0 / s.anchorage_stiffness;
    let loop_compliance =
        r / (p.motor.torque_constant * p.controller.speed_kp * p.controller.position_gain);
    let force_per_metre = 1.0 / (compliance + loop_compliance);
    let rod_static = force_per_metre * (1.0 / s.aero_stiffness + 1.0 / s.transmission_stiffness);

    let model = linear_model(&p, &LinearOptions::default(), LoopConfiguration::Closed).unwrap();
    let input = model.input_index("position_command").unwrap();
    let rod = model.output_index("rod_position").unwrap();
    let dc = dc_gain(&model, input, rod).unwrap();
    assert!(
        (dc - rod_static).abs() < 1e-9 * rod_static,
        "{dc} vs {rod_static}"
    );
    let low = response(&model, input, rod, &[1e-6]).unwrap()[0];
    assert!((low.norm() - dc).abs() < 1e-6 * dc);
}

#[test]
fn soft_structure_first_mode_is_near_the_series_formula_and_lives_in_the_surface() {
    let p = with(&[
        "structure.anchorage_stiffness=1e7",
        "structure.transmission_stiffness=1e7",
        "structure.aero_stiffness=0",
    ]);
    let report = modes(&p, &LinearOptions::default()).unwrap();
    let formula = series_formula_hz(&p).unwrap();
    assert!((formula - 7.77).abs() < 0.005, "{formula}");
    let first = &report.structural.modes[0];
    let difference = (first.freq_hz - formula).abs() / formula;
    eprintln!(
        "first mode {:.4} Hz, formula {formula:.4} Hz ({:.2} %)",
        first.freq_hz,
        difference * 100.0
    );
    assert!(difference < 0.03);
    // The eigenvalue holds the contact stiffness too, in series: it must come out lower.
    assert!(first.freq_hz < formula);
    assert!(first.kinetic_share("surface").unwrap() > 0.95);
}

#[test]
fn first_mode_rises_with_either_stiffness() {
    let first = |ka: f64, kt: f64| {
        let p = with(&[
            &format!("structure.anchorage_stiffness={ka:e}"),
            &format!("structure.transmission_stiffness={kt:e}"),
        ]);
        modes(&p, &LinearOptions::default())
            .unwrap()
            .structural
            .modes[0]
            .freq_hz
    };
    let base = first(1e7, 1e7);
    assert!(first(5e7, 1e7) > base);
    assert!(first(1e7, 5e7) > base);
    assert!(first(5e8, 5e8) > first(1e8, 1e8));
}

#[test]
fn lvdt_feedback_destabilises_the_surface_mode_at_the_default_gain() {
    let resolver = modes(&EmaParameters::default(), &LinearOptions::default()).unwrap();
    let lvdt = modes(
        &with(&["controller.position_sensor=lvdt"]),
        &LinearOptions::default(),
    )
    .unwrap();
    let surface_mode = |m: &ema_solver::linear::ModalAnalysis| {
        m.modes
            .iter()
            .max_by(|a, b| {
                a.kinetic_share("surface")
                    .unwrap_or(0.0)
                    .total_cmp(&b.kinetic_share("surface").unwrap_or(0.0))
            })
            .unwrap()
            .clone()
    };
    let with_resolver = surface_mode(&resolver.closed_loop);
    let with_lvdt = surface_mode(&lvdt.closed_loop);
    eprintln!(
        "resolver ζ = {}, LVDT ζ = {}",
        with_resolver.damping_ratio, with_lvdt.damping_ratio
    );
    assert!(with_resolver.damping_ratio > 0.0);
    assert!(with_lvdt.damping_ratio < 0.0);
    assert!((with_lvdt.freq_hz - 8.9).abs() < 0.3);

    // The loop view agrees: with the LVDT the closed loop is unstable, so its margins are
    // refused, naming the growing surface mode (with the resolver they are the figures
    // docs/studies.md prints, pinned with its table in studies_doc.rs).
    let error = position_loop_margins(
        &with(&["controller.position_sensor=lvdt"]),
        &LinearOptions::default(),
    )
    .unwrap_err();
    match &error {
        ema_system::EmaError::UnstableLoop { poles, .. } => {
            assert_eq!(poles.len(), 1, "{error}");
            let (re, im) = poles[0];
            assert!(
                re > 0.0 && (im / std::f64::consts::TAU - with_lvdt.damped_freq_hz).abs() < 1e-6
            );
        }
        other => panic!("{other}"),
    }
    assert!(
        error.to_string().contains("2 poles with Re λ > 0"),
        "{error}"
    );
}

#[test]
fn position_loop_crossover_matches_the_loop_gain() {
    // Below the inner loops' bandwidth the open loop is Kp·r/s = 13.7/s: crossover near
    // 13.7/2π = 2.18 Hz, lowered a little by the speed loop's lag.
    let p = EmaParameters::default();
    let m = position_loop_margins(&p, &LinearOptions::default()).unwrap();
    let ideal = p.controller.position_gain * p.travel_per_motor_radian() / std::f64::consts::TAU;
    let crossover = m.crossover_hz.unwrap();
    assert!(
        crossover < ideal && crossover > 0.7 * ideal,
        "{crossover} vs {ideal}"
    );
}

//! The FMU's instance through its safe API: the variables match the model, Co-Simulation
//! agrees with `run_scenario` on the step, Model Exchange's derivatives are the model's, and
//! bad input is an error naming what is wrong.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::description::FmiVersion;
use ema_fmi::instance::{Instance, Interface, Mode};
use ema_fmi::variables::{Catalogue, Role};
use ema_system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario};

fn vr(fmu: &Instance, name: &str) -> u32 {
    fmu.catalogue().by_name(name).unwrap().value_reference
}

#[test]
fn every_parameter_state_and_signal_is_a_variable_with_a_unit_where_it_has_one() {
    let parameters = EmaParameters::default();
    let catalogue = Catalogue::new(&parameters).unwrap();
    let (model, _) = ema_system::reference_model(&parameters).unwrap();
    for key in EmaParameters::keys() {
        let v = catalogue.by_name(&key).unwrap();
        assert_eq!(v.causality, "parameter", "{key}");
    }
    assert_eq!(catalogue.state_count(), 14);
    for name in model.state_names().iter().chain(model.signal_names()) {
        let v = catalogue.by_name(name).unwrap();
        assert_eq!(v.causality, "output", "{name}");
        assert!(v.unit.is_some(), "{name} has no unit");
    }
    let clearance = catalogue.by_name("prsm.clearance").unwrap();
    assert_eq!(clearance.unit.as_deref(), Some("m"));
    assert_eq!(clearance.min, Some(0.0));
    assert_eq!(catalogue.by_name("gear.efficiency").unwrap().max, Some(1.0));
    let xml = catalogue.model_description(FmiVersion::V3);
    assert_eq!(xml.matches("<ContinuousStateDerivative ").count(), 14);
    let references: Vec<u32> = catalogue
        .variables()
        .iter()
        .map(|v| v.value_reference)
        .collect();
    // Sorted first: `dedup` drops only repeats next to each other.
    let mut unique = references.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(
        unique.len(),
        references.len(),
        "value references are unique"
    );
}

/// The 1 mm step by Co-Simulation steps of 1 ms: the step lands on a communication point,
/// so the held input is the step itself and the overshoot must match `run_scenario`'s at
/// the same TR-BDF2 tolerances to within what the tolerances allow.
#[test]
fn co_simulation_reproduces_the_step() {
    let parameters = EmaParameters::default();
    let mut fmu = Instance::with_parameters(Interface::CoSimulation, parameters).unwrap();
    let rtol = 1e-7;
    fmu.set_float64(vr(&fmu, "solver.relative_tolerance"), rtol)
        .unwrap();
    fmu.set_float64(vr(&fmu, "solver.absolute_tolerance"), 1e-10)
        .unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    assert_eq!(fmu.mode(), Mode::Step);
    let (command, surface) = (vr(&fmu, "position_command"), vr(&fmu, "surface_position"));
    let h = 1e-3;
    let mut peak: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * h;
        let x = if t >= 0.1 - 1e-12 { 1e-3 } else { 0.0 };
        fmu.set_float64(command, x).unwrap();
        fmu.do_step(t, h).unwrap();
        peak = peak.max(fmu.get_float64(surface).unwrap());
    }
    let options = SimulationOptions {
        relative_tolerance: rtol,
        absolute_tolerance: 1e-10,
        ..SimulationOptions::trbdf2()
    };
    let run = run_scenario(&parameters, Scenario::Step, None, &options, &mut NoTrace).unwrap();
    let Metrics::Step(step) = run.metrics else {
        panic!()
    };
    let overshoot = (peak - 1e-3) / 1e-3 * 100.0;
    // The run's maximum is over every accepted step, the FMU's over the 1 ms grid: the
    // grid can only miss some of the peak, by less than a 1 ms sample spacing allows.
    assert!(
        (overshoot - step.overshoot_percent).abs() < 0.02 * step.overshoot_percent.abs().max(0.1),
        "{overshoot} vs {}",
        step.overshoot_percent
    );
}

/// `fmi3DoStep` resumes one integrator over the compiled evaluation: at rest a thousand
/// 1 ms steps cost about one accepted step each (a few more while the first step grows), two
/// evaluations a step, and a Jacobian only every hundred steps (its largest age), not one a
/// call; an input set to the
/// value it had restarts nothing, a changed one restarts the derivative there (one
/// evaluation more) and keeps the Jacobian; a state set by the host starts afresh.
#[test]
fn co_simulation_resumes_its_integrator_and_restarts_only_where_an_input_jumps() {
    let mut fmu =
        Instance::with_parameters(Interface::CoSimulation, EmaParameters::default()).unwrap();
    assert!(fmu.is_compiled());
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    let command = vr(&fmu, "position_command");
    let h = 1e-3;
    for k in 0..1000 {
        fmu.set_float64(command, 0.0).unwrap();
        fmu.do_step(k as f64 * h, h).unwrap();
    }
    let rest = fmu.step_statistics().unwrap();
    eprintln!("at rest: {rest:?}");
    assert!((1000..1010).contains(&rest.accepted_steps), "{rest:?}");
    assert_eq!(rest.rejected_steps, 0, "{rest:?}");
    assert!(
        rest.rhs_evaluations <= 2 * rest.accepted_steps + 20,
        "{rest:?}"
    );
    assert!(
        rest.jacobian_evaluations <= 1 + rest.accepted_steps / 100,
        "{rest:?}"
    );

    // The same input again: nothing restarts, the step costs what a step at rest costs.
    fmu.set_float64(command, 0.0).unwrap();
    fmu.do_step(1.0, h).unwrap();
    let same = fmu.step_statistics().unwrap();
    // A changed input: one evaluation more for the restart, no new Jacobian.
    fmu.set_float64(command, 1e-9).unwrap();
    fmu.do_step(1.0 + h, h).unwrap();
    let changed = fmu.step_statistics().unwrap();
    let cost = |a: ema_solver::integrate::Statistics, b: ema_solver::integrate::Statistics| {
        b.rhs_evaluations - a.rhs_evaluations
    };
    assert!(
        cost(same, changed) > cost(rest, same),
        "{rest:?} {same:?} {changed:?}"
    );
    assert_eq!(
        changed.jacobian_evaluations, same.jacobian_evaluations,
        "{changed:?}"
    );
}

#[test]
fn model_exchange_derivatives_are_the_models() {
    let parameters = EmaParameters::default();
    let mut fmu = Instance::with_parameters(Interface::ModelExchange, parameters).unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    fmu.enter_continuous_time_mode().unwrap();
    let state: Vec<f64> = (0..14).map(|i| 1e-4 * (i as f64 + 1.0).sin()).collect();
    fmu.set_continuous_states(&state).unwrap();
    fmu.set_float64(vr(&fmu, "position_command"), 1e-3).unwrap();
    let (model, _) = ema_system::reference_model(&parameters).unwrap();
    let mut expected = vec![0.0; 14];
    model.derivatives(&state, &[1e-3, 0.0, 0.0], &mut expected);
    assert_eq!(fmu.derivatives().unwrap(), expected.as_slice());
    let der = fmu
        .catalogue()
        .variables()
        .iter()
        .find(|v| v.role == Role::Derivative(7))
        .unwrap();
    let value = fmu.get_float64(der.value_reference).unwrap();
    assert_eq!(value, expected[7]);
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let mut fmu =
        Instance::with_parameters(Interface::CoSimulation, EmaParameters::default()).unwrap();
    let lead = vr(&fmu, "prsm.lead");
    fmu.set_float64(lead, -1.0).unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    let error = fmu.exit_initialization().unwrap_err().to_string();
    assert!(error.contains("prsm.lead"), "{error}");
    let mut fmu =
        Instance::with_parameters(Interface::CoSimulation, EmaParameters::default()).unwrap();
    let error = fmu
        .set_float64(vr(&fmu, "position_command"), f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(error.contains("position_command"), "{error}");
    let error = fmu
        .set_string(vr(&fmu, "controller.position_sensor"), "laser")
        .unwrap_err()
        .to_string();
    assert!(error.contains("position_sensor"), "{error}");
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    // A fixed parameter cannot change during the run; a tunable one can, and is checked.
    assert!(fmu.set_float64(vr(&fmu, "prsm.clearance"), 5e-5).is_err());
    let gain = vr(&fmu, "controller.position_gain");
    assert!(
        fmu.set_float64(gain, -1.0)
            .unwrap_err()
            .to_string()
            .contains("position_gain")
    );
    fmu.set_float64(gain, 1e5).unwrap();
    assert_eq!(
        fmu.parameters().number("controller.position_gain").unwrap(),
        1e5
    );
    assert!(fmu.do_step(0.0, -1.0).is_err());
}

/// Each parameter's unit, bounds and description are its declaration's, and the bounds are
/// where validation draws the line: the bound itself is accepted, a step past it refused.
#[test]
fn every_parameter_s_unit_bounds_and_description_are_its_declaration() {
    let parameters = EmaParameters::default();
    let catalogue = Catalogue::new(&parameters).unwrap();
    let past = |x: f64, direction: f64| x + direction * (x.abs() * 1e-9 + 1e-300);
    // With d = 0 the rule |d| <= c between them leaves c its own range down to 0.
    let mut base = parameters;
    base.prsm.load_friction_d = 0.0;
    let mut bounded = 0;
    for key in EmaParameters::keys() {
        let variable = catalogue.by_name(&key).unwrap();
        let declaration = EmaParameters::declaration(&key).unwrap();
        let range = declaration.range();
        assert_eq!(variable.min, range.and_then(|r| r.min()), "{key}");
        assert_eq!(variable.max, range.and_then(|r| r.max()), "{key}");
        let unit = declaration
            .unit()
            .filter(|unit| !unit.is_dimensionless())
            .map(|unit| unit.name);
        assert_eq!(variable.unit.as_deref(), unit, "{key}");
        assert_eq!(variable.description, declaration.description(), "{key}");
        for (bound, direction) in [(variable.min, -1.0), (variable.max, 1.0)] {
            let Some(bound) = bound else { continue };
            bounded += 1;
            let mut candidate = base;
            assert!(candidate.set_number(&key, bound).is_ok(), "{key} = {bound}");
            let mut candidate = base;
            let beyond = past(bound, direction);
            assert!(
                candidate.set_number(&key, beyond).is_err(),
                "{key} = {beyond}"
            );
        }
    }
    // Both ends of every plausible range, the 0 of every other non-negative number and the
    // efficiency's 1: 7 motor, 4 controller, 1 gear, 11 prsm, 24 structure, 2 thermal.
    assert_eq!(bounded, 49);
    let resistance = catalogue.by_name("motor.resistance").unwrap();
    assert_eq!((resistance.min, resistance.max), (Some(1e-6), Some(1e4)));
    assert_eq!(resistance.unit.as_deref(), Some("Ω"));
    assert_eq!(
        resistance.description,
        "winding resistance R; from 1e-6 to 1e4"
    );
}

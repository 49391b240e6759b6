//! The cascade's loops checked against hand formulas: proportional action, limits, anti-windup,
//! feed-forward, sensor choice and the force filter.

// The shared helpers below are not `#[test]` functions, so clippy's test exemption does not
// reach them; a failed construction there is a test failure like any other.
#![allow(clippy::unwrap_used)]

use approx::assert_relative_eq;
use core::f64::consts::PI;
use ema_control::{
    CascadeController, ControllerCommand, ControllerMeasurements, ControllerParameters,
    PlantScaling, PositionSensor,
};
use ema_solver::ports::{Current, Force};

const ZV: usize = CascadeController::SPEED_INTEGRATOR;
const ZI: usize = CascadeController::CURRENT_INTEGRATOR;
const ZF: usize = CascadeController::FILTERED_FORCE;

fn scaling() -> PlantScaling {
    PlantScaling::from_drivetrain(0.002, 3.33, 0.98, 0.179).unwrap()
}

fn controller(parameters: ControllerParameters) -> CascadeController {
    CascadeController::new(parameters, scaling()).unwrap()
}

/// Runs the inner loops and returns the command and the derivatives.
fn inner(
    c: &CascadeController,
    state: [f64; 3],
    m: &ControllerMeasurements,
    speed_demand: f64,
) -> (ControllerCommand, [f64; 3]) {
    let mut d = [f64::NAN; 3];
    let command = c.inner_loops(&state, m, speed_demand, &mut d);
    (command, d)
}

#[test]
fn state_names_are_the_contract() {
    assert_eq!(
        ema_control::cascade::STATE_NAMES,
        ["speed_integrator", "current_integrator", "filtered_force"]
    );
    assert_eq!(
        ema_control::cascade::STATE_NAMES.len(),
        CascadeController::STATE_COUNT
    );
}

#[test]
fn new_rejects_invalid_parameters_and_scaling() {
    let err = CascadeController::new(
        ControllerParameters {
            current_limit: 0.0,
            ..ControllerParameters::default()
        },
        scaling(),
    )
    .unwrap_err();
    assert_eq!(err.key, "controller.current_limit");
    let err = CascadeController::new(
        ControllerParameters::default(),
        PlantScaling {
            travel_per_radian: f64::NAN,
            force_to_current: 1e-3,
        },
    )
    .unwrap_err();
    assert_eq!(err.key, "plant_scaling.travel_per_radian");
}

#[test]
fn every_loop_acts_proportionally_with_integrators_as_offsets() {
    let p = ControllerParameters {
        speed_ki: 3.0,
        ..ControllerParameters::default()
    };
    let c = controller(p);
    let m = ControllerMeasurements {
        position_command: 2e-5,
        command_rate: 0.01, // ignored: feed-forward off
        motor_position: 5e-6,
        lvdt_position: 1.0, // ignored: resolver feedback
        motor_speed: 0.5,
        current: Current(0.2),
        transmission_force: Force(500.0), // ignored: force feedback off
    };
    let state = [0.3, -2.0, 40.0];

    let speed_demand = p.position_gain * (2e-5 - 5e-6);
    assert_relative_eq!(c.speed_demand(&m), speed_demand, max_relative = 1e-14);
    assert_relative_eq!(speed_demand, 2.145, max_relative = 1e-12);

    let (command, d) = inner(&c, state, &m, speed_demand);
    let current_demand = 0.5 * (speed_demand - 0.5) + 0.3;
    let voltage = 20.0 * (current_demand - 0.2) - 2.0;
    assert_relative_eq!(
        command.current_demand.value(),
        current_demand,
        max_relative = 1e-14
    );
    assert_relative_eq!(command.voltage.value(), voltage, max_relative = 1e-14);
    assert_eq!(command.speed_demand, speed_demand);
    assert_relative_eq!(d[ZV], 3.0 * (speed_demand - 0.5), max_relative = 1e-14);
    assert_relative_eq!(d[ZI], 2000.0 * (current_demand - 0.2), max_relative = 1e-14);
    assert_eq!(d[ZF], 0.0);

    // `evaluate` is the position loop feeding the inner loops.
    let mut d_eval = [f64::NAN; 3];
    let evaluated = c.evaluate(&state, &m, &mut d_eval);
    assert_eq!(evaluated, command);
    assert_eq!(d_eval, d);
}

#[test]
fn each_proportional_gain_acts_alone() {
    // Only the speed loop's P term: current demand = Kv · speed error.
    let c = controller(ControllerParameters {
        speed_kp: 0.7,
        current_kp: 0.0,
        current_ki: 0.0,
        ..ControllerParameters::default()
    });
    let m = ControllerMeasurements {
        motor_speed: -3.0,
        ..ControllerMeasurements::default()
    };
    let (command, _) = inner(&c, [0.0; 3], &m, 2.0);
    assert_relative_eq!(
        command.current_demand.value(),
        0.7 * 5.0,
        max_relative = 1e-15
    );
    assert_eq!(command.voltage.value(), 0.0);

    // Only the current loop's P term: voltage = Kip · (id − i) with id = 0.
    let c = controller(ControllerParameters {
        speed_kp: 0.0,
        current_kp: 12.0,
        current_ki: 0.0,
        ..ControllerParameters::default()
    });
    let m = ControllerMeasurements {
        current: Current(1.5),
        ..ControllerMeasurements::default()
    };
    let (command, d) = inner(&c, [0.0; 3], &m, 100.0);
    assert_eq!(command.current_demand.value(), 0.0);
    assert_relative_eq!(command.voltage.value(), -18.0, max_relative = 1e-15);
    assert_eq!(d, [0.0, 0.0, 0.0]);
}

#[test]
fn limits_clamp_voltage_and_current_exactly() {
    let c = controller(ControllerParameters::default());
    for sign in [1.0, -1.0] {
        let m = ControllerMeasurements {
            position_command: sign * 0.01,
            ..ControllerMeasurements::default()
        };
        let mut d = [0.0; 3];
        let command = c.evaluate(&[0.0; 3], &m, &mut d);
        assert_eq!(command.current_demand.value(), sign * 70.0);
        assert_eq!(command.voltage.value(), sign * 250.0);
        // The speed demand itself is not limited.
        assert_relative_eq!(command.speed_demand, sign * 1430.0, max_relative = 1e-12);
    }
    // Just inside the limits, nothing is clamped.
    let c = controller(ControllerParameters {
        speed_kp: 1.0,
        current_kp: 1.0,
        ..ControllerParameters::default()
    });
    let (command, _) = inner(&c, [0.0; 3], &ControllerMeasurements::default(), 69.5);
    assert_eq!(command.current_demand.value(), 69.5);
    assert_eq!(command.voltage.value(), 69.5);
}

#[test]
fn speed_integrator_freezes_only_in_the_saturating_direction() {
    let c = controller(ControllerParameters {
        speed_ki: 10.0,
        ..ControllerParameters::default()
    });
    let at_rest = ControllerMeasurements::default();

    // Positive speed error drives i_pre above +Imax: frozen.
    let (command, d) = inner(&c, [0.0; 3], &at_rest, 1000.0);
    assert_eq!(command.current_demand.value(), 70.0);
    assert_eq!(d[ZV], 0.0);

    // i_pre above +Imax because of the integrator, but the error has reversed: it unwinds.
    let (command, d) = inner(&c, [100.0, 0.0, 0.0], &at_rest, -10.0);
    assert_eq!(command.current_demand.value(), 70.0); // 0.5·(−10) + 100 = 95 > 70
    assert_relative_eq!(d[ZV], 10.0 * -10.0, max_relative = 1e-15);

    // Mirror image below −Imax.
    let (command, d) = inner(&c, [0.0; 3], &at_rest, -1000.0);
    assert_eq!(command.current_demand.value(), -70.0);
    assert_eq!(d[ZV], 0.0);
    let (_, d) = inner(&c, [-100.0, 0.0, 0.0], &at_rest, 10.0);
    assert_relative_eq!(d[ZV], 100.0, max_relative = 1e-15);

    // Inside the limits the integrator runs normally in both directions.
    let (_, d) = inner(&c, [0.0; 3], &at_rest, 20.0);
    assert_relative_eq!(d[ZV], 200.0, max_relative = 1e-15);
    let (_, d) = inner(&c, [0.0; 3], &at_rest, -20.0);
    assert_relative_eq!(d[ZV], -200.0, max_relative = 1e-15);
}

#[test]
fn current_integrator_freezes_only_in_the_saturating_direction() {
    let c = controller(ControllerParameters::default());
    let demand_50_amps = 100.0; // Kv · 100 rad/s = 50 A, inside the current limit

    // Positive current error, v_pre = 20·50 = 1000 V > 250 V: frozen.
    let m = ControllerMeasurements::default();
    let (command, d) = inner(&c, [0.0; 3], &m, demand_50_amps);
    assert_eq!(command.voltage.value(), 250.0);
    assert_eq!(d[ZI], 0.0);

    // v_pre above the limit from the integrator while the current overshoots: it unwinds.
    let overshoot = ControllerMeasurements {
        current: Current(55.0),
        ..ControllerMeasurements::default()
    };
    let (command, d) = inner(&c, [0.0, 400.0, 0.0], &overshoot, demand_50_amps);
    assert_eq!(command.voltage.value(), 250.0); // 20·(−5) + 400 = 300 > 250
    assert_relative_eq!(d[ZI], 2000.0 * -5.0, max_relative = 1e-15);

    // Mirror image below −Vmax.
    let (command, d) = inner(&c, [0.0; 3], &m, -demand_50_amps);
    assert_eq!(command.voltage.value(), -250.0);
    assert_eq!(d[ZI], 0.0);
    let undershoot = ControllerMeasurements {
        current: Current(-55.0),
        ..ControllerMeasurements::default()
    };
    let (_, d) = inner(&c, [0.0, -400.0, 0.0], &undershoot, -demand_50_amps);
    assert_relative_eq!(d[ZI], 2000.0 * 5.0, max_relative = 1e-15);
}

#[test]
fn velocity_feedforward_adds_the_command_rate_over_r_only_when_enabled() {
    let m = ControllerMeasurements {
        position_command: 1e-5,
        command_rate: 0.02,
        ..ControllerMeasurements::default()
    };
    let off = controller(ControllerParameters::default());
    let on = controller(ControllerParameters {
        velocity_feedforward: true,
        ..ControllerParameters::default()
    });
    let feedback = 1.43e5 * 1e-5;
    let r = scaling().travel_per_radian;
    assert_relative_eq!(off.speed_demand(&m), feedback, max_relative = 1e-14);
    assert_relative_eq!(
        on.speed_demand(&m),
        feedback + 0.02 / r,
        max_relative = 1e-14
    );
    // With no position error, feed-forward alone gives the speed that follows the slope.
    let tracking = ControllerMeasurements {
        position_command: 0.0,
        ..m
    };
    assert_relative_eq!(on.speed_demand(&tracking) * r, 0.02, max_relative = 1e-14);
}

#[test]
fn the_position_sensor_option_selects_the_feedback() {
    let m = ControllerMeasurements {
        position_command: 1e-4,
        motor_position: 2e-5,
        lvdt_position: 7e-5,
        ..ControllerMeasurements::default()
    };
    let resolver = controller(ControllerParameters::default());
    let lvdt = controller(ControllerParameters {
        position_sensor: PositionSensor::Lvdt,
        ..ControllerParameters::default()
    });
    assert_eq!(resolver.measured_position(&m), 2e-5);
    assert_eq!(lvdt.measured_position(&m), 7e-5);
    assert_relative_eq!(
        resolver.speed_demand(&m),
        1.43e5 * 8e-5,
        max_relative = 1e-14
    );
    assert_relative_eq!(lvdt.speed_demand(&m), 1.43e5 * 3e-5, max_relative = 1e-14);
}

#[test]
fn force_filter_step_response_is_first_order_low_pass() {
    let frequency = 5.0;
    let c = controller(ControllerParameters {
        force_feedback: true,
        force_filter_hz: frequency,
        ..ControllerParameters::default()
    });
    let force = 1000.0;
    let m = ControllerMeasurements {
        transmission_force: Force(force),
        ..ControllerMeasurements::default()
    };
    let zf_rate = |zf: f64| {
        let (_, d) = inner(&c, [0.0, 0.0, zf], &m, 0.0);
        d[ZF]
    };
    // Classical RK4 on the filter state alone: 0.1 ms steps over 0.5 s, about 16 time
    // constants of 1/(2π·5 Hz) = 31.8 ms, so both the rise and the settled value are checked.
    let step = 1e-4;
    let mut zf = 0.0;
    let mut time = 0.0;
    let mut largest_error: f64 = 0.0;
    while time < 0.5 {
        let k1 = zf_rate(zf);
        let k2 = zf_rate(zf + 0.5 * step * k1);
        let k3 = zf_rate(zf + 0.5 * step * k2);
        let k4 = zf_rate(zf + step * k3);
        zf += step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        time += step;
        let exact = 1.0 - (-2.0 * PI * frequency * time).exp();
        largest_error = largest_error.max((zf / force - exact).abs());
    }
    assert!(largest_error < 1e-3, "largest error {largest_error}");
    // At one time constant 1/(2π f) the response is 1 − 1/e.
    let tau = 1.0 / (2.0 * PI * frequency);
    let mut zf = 0.0;
    let n = 10_000;
    for _ in 0..n {
        zf += tau / n as f64 * zf_rate(zf);
    }
    assert_relative_eq!(zf / force, 1.0 - (-1.0f64).exp(), max_relative = 1e-3);
}

#[test]
fn force_feedback_adds_the_filtered_force_as_current() {
    let on = controller(ControllerParameters {
        force_feedback: true,
        ..ControllerParameters::default()
    });
    let zf = 2000.0;
    let (command, _) = inner(&on, [0.0, 0.0, zf], &ControllerMeasurements::default(), 0.0);
    assert_relative_eq!(
        command.current_demand.value(),
        zf * scaling().force_to_current,
        max_relative = 1e-14
    );
}

#[test]
fn with_force_feedback_off_zf_neither_moves_nor_acts() {
    let off = controller(ControllerParameters::default());
    let m = ControllerMeasurements {
        position_command: 3e-6,
        transmission_force: Force(5000.0),
        ..ControllerMeasurements::default()
    };
    let (reference, d) = inner(&off, [0.1, 0.2, 0.0], &m, 1.0);
    assert_eq!(d[ZF], 0.0);
    for zf in [-1e4, 1.0, 1e6] {
        let (command, d) = inner(&off, [0.1, 0.2, zf], &m, 1.0);
        assert_eq!(command, reference);
        assert_eq!(d[ZF], 0.0);
    }
}

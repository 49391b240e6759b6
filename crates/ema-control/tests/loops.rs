//! The cascade's loops checked against hand formulas: proportional action, limits, anti-windup,
//! feed-forward, sensor choice, the force filter and the faults' limits. Every check runs the
//! controller's two parts in a model (the bench of `common`), the path the actuator evaluates.

#![allow(clippy::unwrap_used)]

mod common;

use approx::assert_relative_eq;
use common::{Bench, Operating, scaling};
use core::f64::consts::PI;
use ema_control::{
    CascadeController, ControllerFaults, ControllerParameters, LimitFactor, PlantScaling,
    PositionSensor,
};
use ema_solver::model::Smoothness;

const ZV: usize = CascadeController::SPEED_INTEGRATOR;
const ZI: usize = CascadeController::CURRENT_INTEGRATOR;
const ZF: usize = CascadeController::FILTERED_FORCE;

/// The default position gain Kp, rad/(s·m).
const KP: f64 = 1.43e5;

/// The rotor angle whose resolver reading `r·θm` is `position` (m).
fn angle_reading(position: f64) -> f64 {
    position / scaling().travel_per_radian
}

/// At rest with the command that asks for the speed demand `speed_demand` (rad/s) through
/// the default position gain; the model's own speed demand is read back by each test.
fn asking(speed_demand: f64) -> Operating {
    Operating {
        position_command: speed_demand / KP,
        ..Operating::default()
    }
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
    // The declared controller owns exactly these states, in this order, and its signals.
    let bench = Bench::new(ControllerParameters::default());
    let owned: Vec<&str> = bench
        .model
        .state_names()
        .iter()
        .map(String::as_str)
        .filter(|n| ema_control::cascade::STATE_NAMES.contains(n))
        .collect();
    assert_eq!(owned, ema_control::cascade::STATE_NAMES);
    for signal in [
        "motor_position",
        "measured_position",
        "position_error",
        "speed_demand",
        "current_demand",
    ] {
        assert!(
            bench.model.signal_names().iter().any(|n| n == signal),
            "{signal}"
        );
    }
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
    let bench = Bench::new(p);
    let at = Operating {
        position_command: 2e-5,
        command_rate: 0.01, // ignored: feed-forward off
        motor_angle: angle_reading(5e-6),
        rod: (1.0, 0.0), // ignored: resolver feedback
        motor_speed: 0.5,
        current: 0.2,
        transmission_force: 500.0, // ignored: force feedback off
        integrators: [0.3, -2.0, 40.0],
        ..Operating::default()
    };
    let run = bench.evaluate(&at);

    let measured = run.signal("measured_position");
    assert_relative_eq!(measured, 5e-6, max_relative = 1e-14);
    assert_eq!(run.signal("motor_position"), measured);
    assert_eq!(run.signal("position_error"), 2e-5 - measured);
    let speed_demand = run.speed_demand();
    assert_relative_eq!(
        speed_demand,
        p.position_gain * (2e-5 - measured),
        max_relative = 1e-14
    );
    assert_relative_eq!(speed_demand, 2.145, max_relative = 1e-12);

    let current_demand = 0.5 * (speed_demand - 0.5) + 0.3;
    let voltage = 20.0 * (current_demand - 0.2) - 2.0;
    assert_relative_eq!(run.current_demand(), current_demand, max_relative = 1e-14);
    assert_relative_eq!(run.voltage(), voltage, max_relative = 1e-14);
    let d = run.integrator_rates();
    assert_relative_eq!(d[ZV], 3.0 * (speed_demand - 0.5), max_relative = 1e-14);
    assert_relative_eq!(d[ZI], 2000.0 * (current_demand - 0.2), max_relative = 1e-14);
    assert_eq!(d[ZF], 0.0);
}

#[test]
fn each_proportional_gain_acts_alone() {
    // Only the speed loop's P term: current demand = Kv · speed error.
    let bench = Bench::new(ControllerParameters {
        speed_kp: 0.7,
        current_kp: 0.0,
        current_ki: 0.0,
        ..ControllerParameters::default()
    });
    let run = bench.evaluate(&Operating {
        motor_speed: -3.0,
        ..asking(2.0)
    });
    assert_relative_eq!(run.speed_demand(), 2.0, max_relative = 1e-14);
    assert_relative_eq!(
        run.current_demand(),
        0.7 * (run.speed_demand() + 3.0),
        max_relative = 1e-15
    );
    assert_eq!(run.voltage(), 0.0);

    // Only the current loop's P term: voltage = Kip · (id − i) with id = 0.
    let bench = Bench::new(ControllerParameters {
        speed_kp: 0.0,
        current_kp: 12.0,
        current_ki: 0.0,
        ..ControllerParameters::default()
    });
    let run = bench.evaluate(&Operating {
        current: 1.5,
        ..asking(100.0)
    });
    assert_eq!(run.current_demand(), 0.0);
    assert_relative_eq!(run.voltage(), -18.0, max_relative = 1e-15);
    assert_eq!(run.integrator_rates(), [0.0, 0.0, 0.0]);
}

#[test]
fn limits_clamp_voltage_and_current_exactly() {
    let bench = Bench::new(ControllerParameters::default());
    for sign in [1.0, -1.0] {
        let run = bench.evaluate(&Operating {
            position_command: sign * 0.01,
            ..Operating::default()
        });
        assert_eq!(run.current_demand(), sign * 70.0);
        assert_eq!(run.voltage(), sign * 250.0);
        // The speed demand itself is not limited.
        assert_relative_eq!(run.speed_demand(), sign * 1430.0, max_relative = 1e-12);
    }
    // Just inside the limits, nothing is clamped.
    let bench = Bench::new(ControllerParameters {
        speed_kp: 1.0,
        current_kp: 1.0,
        ..ControllerParameters::default()
    });
    let run = bench.evaluate(&asking(69.5));
    assert_relative_eq!(run.speed_demand(), 69.5, max_relative = 1e-14);
    assert_eq!(run.current_demand(), run.speed_demand());
    assert_eq!(run.voltage(), run.speed_demand());
}

#[test]
fn speed_integrator_freezes_only_in_the_saturating_direction() {
    let bench = Bench::new(ControllerParameters {
        speed_ki: 10.0,
        ..ControllerParameters::default()
    });
    let rate = |at: Operating| bench.evaluate(&at).integrator_rates()[ZV];

    // Positive speed error drives i_pre above +Imax: frozen.
    let run = bench.evaluate(&asking(1000.0));
    assert_eq!(run.current_demand(), 70.0);
    assert_eq!(run.integrator_rates()[ZV], 0.0);

    // i_pre above +Imax because of the integrator, but the error has reversed: it unwinds.
    let unwinding = Operating {
        integrators: [100.0, 0.0, 0.0],
        ..asking(-10.0)
    };
    let run = bench.evaluate(&unwinding);
    assert_eq!(run.current_demand(), 70.0); // 0.5·(−10) + 100 = 95 > 70
    assert_relative_eq!(
        run.integrator_rates()[ZV],
        10.0 * run.speed_demand(),
        max_relative = 1e-15
    );
    assert!(run.integrator_rates()[ZV] < 0.0);

    // Mirror image below −Imax.
    let run = bench.evaluate(&asking(-1000.0));
    assert_eq!(run.current_demand(), -70.0);
    assert_eq!(run.integrator_rates()[ZV], 0.0);
    let mirrored = Operating {
        integrators: [-100.0, 0.0, 0.0],
        ..asking(10.0)
    };
    assert_relative_eq!(rate(mirrored), 100.0, max_relative = 1e-14);

    // Inside the limits the integrator runs normally in both directions.
    assert_relative_eq!(rate(asking(20.0)), 200.0, max_relative = 1e-14);
    assert_relative_eq!(rate(asking(-20.0)), -200.0, max_relative = 1e-14);
}

#[test]
fn current_integrator_freezes_only_in_the_saturating_direction() {
    let bench = Bench::new(ControllerParameters::default());
    let demand_50_amps = 100.0; // Kv · 100 rad/s = 50 A, inside the current limit

    // Positive current error, v_pre = 20·50 = 1000 V > 250 V: frozen.
    let run = bench.evaluate(&asking(demand_50_amps));
    assert_eq!(run.voltage(), 250.0);
    assert_eq!(run.integrator_rates()[ZI], 0.0);

    // v_pre above the limit from the integrator while the current overshoots: it unwinds.
    let run = bench.evaluate(&Operating {
        current: 55.0,
        integrators: [0.0, 400.0, 0.0],
        ..asking(demand_50_amps)
    });
    assert_eq!(run.voltage(), 250.0); // 20·(−5) + 400 = 300 > 250
    assert_relative_eq!(
        run.integrator_rates()[ZI],
        2000.0 * (run.current_demand() - 55.0),
        max_relative = 1e-12
    );
    assert_relative_eq!(run.integrator_rates()[ZI], -1e4, max_relative = 1e-9);

    // Mirror image below −Vmax.
    let run = bench.evaluate(&asking(-demand_50_amps));
    assert_eq!(run.voltage(), -250.0);
    assert_eq!(run.integrator_rates()[ZI], 0.0);
    let run = bench.evaluate(&Operating {
        current: -55.0,
        integrators: [0.0, -400.0, 0.0],
        ..asking(-demand_50_amps)
    });
    assert_relative_eq!(run.integrator_rates()[ZI], 1e4, max_relative = 1e-9);
}

#[test]
fn velocity_feedforward_adds_the_command_rate_over_r_only_when_enabled() {
    let at = Operating {
        position_command: 1e-5,
        command_rate: 0.02,
        ..Operating::default()
    };
    let off = Bench::new(ControllerParameters::default());
    let on = Bench::new(ControllerParameters {
        velocity_feedforward: true,
        ..ControllerParameters::default()
    });
    let feedback = KP * 1e-5;
    let r = scaling().travel_per_radian;
    assert_relative_eq!(
        off.evaluate(&at).speed_demand(),
        feedback,
        max_relative = 1e-14
    );
    assert_relative_eq!(
        on.evaluate(&at).speed_demand(),
        feedback + 0.02 / r,
        max_relative = 1e-14
    );
    // With no position error, feed-forward alone gives the speed that follows the slope.
    let tracking = Operating {
        position_command: 0.0,
        ..at
    };
    assert_relative_eq!(
        on.evaluate(&tracking).speed_demand() * r,
        0.02,
        max_relative = 1e-14
    );
}

/// Resolver and LVDT readings that differ: `r·θm` = 2e-5 m, `xr − xh` = 7e-5 m; rates
/// `r·ωm` = 3e-3 m/s, `vr − vh` = 5e-3 m/s.
fn two_readings() -> Operating {
    let r = scaling().travel_per_radian;
    Operating {
        position_command: 1e-4,
        motor_angle: angle_reading(2e-5),
        motor_speed: 3e-3 / r,
        rod: (9e-5, 6e-3),
        housing: (2e-5, 1e-3),
        ..Operating::default()
    }
}

fn sensor(position_sensor: PositionSensor) -> ControllerParameters {
    ControllerParameters {
        position_sensor,
        ..ControllerParameters::default()
    }
}

#[test]
fn the_position_sensor_option_selects_the_feedback() {
    let at = two_readings();
    let resolver = Bench::new(sensor(PositionSensor::Motor)).evaluate(&at);
    let lvdt = Bench::new(sensor(PositionSensor::Lvdt)).evaluate(&at);
    assert_relative_eq!(
        resolver.signal("measured_position"),
        2e-5,
        max_relative = 1e-14
    );
    assert_relative_eq!(lvdt.signal("measured_position"), 7e-5, max_relative = 1e-14);
    // The resolver's own reading is written whichever sensor closes the loop.
    for run in [&resolver, &lvdt] {
        assert_relative_eq!(run.signal("motor_position"), 2e-5, max_relative = 1e-14);
    }
    assert_relative_eq!(resolver.speed_demand(), KP * 8e-5, max_relative = 1e-12);
    assert_relative_eq!(lvdt.speed_demand(), KP * 3e-5, max_relative = 1e-12);
}

/// A bench whose position sensor can freeze, with the activation input `frozen`.
fn freezing(position_sensor: PositionSensor) -> Bench {
    Bench::with_faults(sensor(position_sensor), |m| ControllerFaults {
        position_frozen: Some(m.input("frozen")),
        ..ControllerFaults::default()
    })
}

#[test]
fn a_frozen_sensor_holds_the_selected_sensors_reading_and_follows_its_rate_until_then() {
    for (position_sensor, reading, rate) in [
        (PositionSensor::Motor, 2e-5, 3e-3),
        (PositionSensor::Lvdt, 7e-5, 5e-3),
    ] {
        let bench = freezing(position_sensor);
        let hold = bench.model.state_index("position_sensor_hold").unwrap();
        let mut state = bench.state(&two_readings());
        state[hold] = 4e-5;
        // Before the onset the hold follows the selected sensor's rate, and the loop reads
        // the sensor.
        let healthy = bench.evaluate_at(&state, &bench.inputs(&two_readings(), &[("frozen", 0.0)]));
        assert_relative_eq!(healthy.derivative[hold], rate, max_relative = 1e-12);
        assert_relative_eq!(
            healthy.signal("measured_position"),
            reading,
            max_relative = 1e-14
        );
        // From the onset the loop reads the held value, to the bit, and the hold stays.
        let frozen = bench.evaluate_at(&state, &bench.inputs(&two_readings(), &[("frozen", 1.0)]));
        assert_eq!(frozen.derivative[hold], 0.0);
        assert_eq!(frozen.signal("measured_position"), 4e-5);
        assert_eq!(frozen.signal("position_error"), 1e-4 - 4e-5);
    }
}

#[test]
fn force_filter_step_response_is_first_order_low_pass() {
    let frequency = 5.0;
    let bench = Bench::new(ControllerParameters {
        force_feedback: true,
        force_filter_hz: frequency,
        ..ControllerParameters::default()
    });
    let force = 1000.0;
    let zf_rate = |zf: f64| {
        bench
            .evaluate(&Operating {
                transmission_force: force,
                integrators: [0.0, 0.0, zf],
                ..Operating::default()
            })
            .integrator_rates()[ZF]
    };
    // Classical RK4 on the filter state alone: 1 ms steps over 0.5 s, about 16 time constants
    // of 1/(2π·5 Hz) = 31.8 ms, so both the rise and the settled value are checked.
    let step = 1e-3;
    let mut zf = 0.0;
    let mut largest_error: f64 = 0.0;
    for k in 1..=500 {
        let k1 = zf_rate(zf);
        let k2 = zf_rate(zf + 0.5 * step * k1);
        let k3 = zf_rate(zf + 0.5 * step * k2);
        let k4 = zf_rate(zf + step * k3);
        zf += step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        let exact = 1.0 - (-2.0 * PI * frequency * (k as f64 * step)).exp();
        largest_error = largest_error.max((zf / force - exact).abs());
    }
    // RK4's global error at h/τ = 0.031 is of order (h/τ)⁴/120 ≈ 1e-8.
    assert!(largest_error < 1e-7, "largest error {largest_error}");
    // The rate is the filter's: 2π·f_F·(Ft − zf).
    assert_relative_eq!(
        zf_rate(250.0),
        2.0 * PI * frequency * (force - 250.0),
        max_relative = 1e-14
    );
}

#[test]
fn force_feedback_adds_the_filtered_force_as_current() {
    let on = Bench::new(ControllerParameters {
        force_feedback: true,
        ..ControllerParameters::default()
    });
    let zf = 2000.0;
    let run = on.evaluate(&Operating {
        integrators: [0.0, 0.0, zf],
        ..Operating::default()
    });
    assert_relative_eq!(
        run.current_demand(),
        zf * scaling().force_to_current,
        max_relative = 1e-14
    );
}

#[test]
fn with_force_feedback_off_zf_neither_moves_nor_acts() {
    let off = Bench::new(ControllerParameters::default());
    let at = |zf: f64| Operating {
        position_command: 3e-6,
        transmission_force: 5000.0,
        integrators: [0.1, 0.2, zf],
        ..Operating::default()
    };
    let reference = off.evaluate(&at(0.0));
    assert_eq!(reference.integrator_rates()[ZF], 0.0);
    for zf in [-1e4, 1.0, 1e6] {
        let run = off.evaluate(&at(zf));
        assert_eq!(run.voltage(), reference.voltage());
        assert_eq!(run.current_demand(), reference.current_demand());
        assert_eq!(run.integrator_rates(), reference.integrator_rates());
    }
}

/// A bench whose current and voltage limits a fault scales by the inputs `current_factor` and
/// `voltage_factor`.
fn derated() -> Bench {
    Bench::with_faults(
        ControllerParameters {
            speed_kp: 1.0,
            ..ControllerParameters::default()
        },
        |m| ControllerFaults {
            current_limit_factor: Some(m.input::<LimitFactor>("current_factor")),
            voltage_limit_factor: Some(m.input::<LimitFactor>("voltage_factor")),
            ..ControllerFaults::default()
        },
    )
}

/// What the model's parts say of their smoothness, for the controller's loops part.
fn loop_notes(bench: &Bench, at: &Operating, factors: [f64; 2]) -> Vec<(Smoothness, String)> {
    let inputs = bench.inputs(
        at,
        &[
            ("current_factor", factors[0]),
            ("voltage_factor", factors[1]),
        ],
    );
    bench
        .model
        .smoothness(&bench.state(at), &inputs)
        .unwrap()
        .into_iter()
        .map(|(_, note)| (note.severity, note.reason))
        .collect()
}

#[test]
fn a_derated_drive_clamps_and_reports_saturation_at_the_derated_limits() {
    let bench = derated();
    // i_pre = 1·(ωd − 0) + zv = 50 A: inside the 70 A limit, beyond half of it.
    let at = Operating {
        integrators: [50.0, 0.0, 0.0],
        ..Operating::default()
    };
    let factors = |current: f64| [("current_factor", current), ("voltage_factor", 1.0)];
    let healthy = bench.evaluate_with(&at, &factors(1.0));
    assert_eq!(healthy.current_demand(), 50.0);
    let halved = bench.evaluate_with(&at, &factors(0.5));
    assert_eq!(halved.current_demand(), 35.0);
    // The voltage loop saturates in both (v_pre = 20·50 V): the notes name the current only
    // under the derating.
    let current_notes = |factor: f64| -> Vec<(Smoothness, String)> {
        loop_notes(&bench, &at, [factor, 1.0])
            .into_iter()
            .filter(|(_, reason)| reason.contains("current demand"))
            .collect()
    };
    assert!(current_notes(1.0).is_empty(), "{:?}", current_notes(1.0));
    let notes = current_notes(0.5);
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert_eq!(notes[0].0, Smoothness::Caution);
    assert!(notes[0].1.contains("3.5e1"), "{}", notes[0].1);
    // Exactly on the derated limit (70 · 0.5 = 35 A): a kink, which the healthy limit is not.
    let on_edge = Operating {
        integrators: [35.0, 0.0, 0.0],
        ..Operating::default()
    };
    let severities = |factor: f64| -> Vec<Smoothness> {
        loop_notes(&bench, &on_edge, [factor, 1.0])
            .into_iter()
            .filter(|(_, reason)| reason.contains("current demand"))
            .map(|(severity, _)| severity)
            .collect()
    };
    assert_eq!(severities(0.5), [Smoothness::Kink]);
    assert!(severities(1.0).is_empty());
}

#[test]
fn a_sagging_bus_clamps_and_reports_saturation_at_the_sagged_voltage() {
    let bench = derated();
    // v_pre = 20·(0 − 0) + zi = 200 V: inside 250 V, beyond 60 % of it.
    let at = Operating {
        integrators: [0.0, 200.0, 0.0],
        ..Operating::default()
    };
    let run = bench.evaluate_with(&at, &[("current_factor", 1.0), ("voltage_factor", 0.6)]);
    assert_eq!(run.voltage(), 250.0 * 0.6);
    let voltage_notes = |factor: f64| -> usize {
        loop_notes(&bench, &at, [1.0, factor])
            .iter()
            .filter(|(severity, reason)| {
                *severity == Smoothness::Caution && reason.contains("voltage demand")
            })
            .count()
    };
    assert_eq!(voltage_notes(1.0), 0);
    assert_eq!(voltage_notes(0.6), 1);
}

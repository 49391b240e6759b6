//! Properties of the cascade that hold for any finite state and measurement, checked on the
//! controller's parts in a model (the bench of `common`).

mod common;

use common::{Bench, Operating};
use ema_control::{CascadeController, ControllerParameters, PositionSensor};
use proptest::prelude::*;

fn parameters() -> impl Strategy<Value = ControllerParameters> {
    (
        (1.0..1e6f64, 0.0..10.0f64, 0.0..100.0f64, 0.0..100.0f64),
        (0.0..1e4f64, 1.0..500.0f64, 0.5..200.0f64, 0.1..100.0f64),
        (any::<bool>(), any::<bool>(), any::<bool>()),
    )
        .prop_map(
            |(
                (position_gain, speed_kp, speed_ki, current_kp),
                (current_ki, voltage_limit, current_limit, force_filter_hz),
                (lvdt, velocity_feedforward, force_feedback),
            )| ControllerParameters {
                position_gain,
                speed_kp,
                speed_ki,
                current_kp,
                current_ki,
                voltage_limit,
                current_limit,
                position_sensor: if lvdt {
                    PositionSensor::Lvdt
                } else {
                    PositionSensor::Motor
                },
                velocity_feedforward,
                force_feedback,
                force_filter_hz,
            },
        )
}

/// A finite operating point: command, slope, both sensors' readings and rates, speed,
/// current, transmission force.
fn operating() -> impl Strategy<Value = Operating> {
    (
        (-1.0..1.0f64, -1.0..1.0f64, -1e4..1e4f64, -1e4..1e4f64),
        (-1.0..1.0f64, -1.0..1.0f64, -1e3..1e3f64, -1e6..1e6f64),
    )
        .prop_map(
            |((x_cmd, rate, angle, speed), (rod, housing, current, force))| Operating {
                position_command: x_cmd,
                command_rate: rate,
                motor_angle: angle,
                motor_speed: speed,
                current,
                rod: (rod, 0.0),
                housing: (housing, 0.0),
                transmission_force: force,
                integrators: [0.0; 3],
            },
        )
}

proptest! {
    #[test]
    fn commands_never_exceed_the_limits(
        p in parameters(),
        at in operating(),
        state in proptest::array::uniform3(-1e6..1e6f64),
    ) {
        let bench = Bench::new(p);
        let run = bench.evaluate(&Operating { integrators: state, ..at });
        prop_assert!(run.voltage().abs() <= p.voltage_limit);
        prop_assert!(run.current_demand().abs() <= p.current_limit);
        let d = run.integrator_rates();
        prop_assert!(d.iter().all(|x| x.is_finite()));
        if !p.force_feedback {
            prop_assert_eq!(d[CascadeController::FILTERED_FORCE], 0.0);
        }
    }

    /// Anti-windup never lets an integrator move further into saturation.
    #[test]
    fn integrators_never_wind_further_into_saturation(
        p in parameters(),
        at in operating(),
        state in proptest::array::uniform3(-1e3..1e3f64),
    ) {
        let bench = Bench::new(p);
        let run = bench.evaluate(&Operating { integrators: state, ..at });
        let d = run.integrator_rates();
        let current_at_limit = run.current_demand().abs() == p.current_limit;
        if current_at_limit {
            // Saturated: the rate is zero or points back inside.
            prop_assert!(d[0] * run.current_demand() <= 0.0);
        }
        let voltage_at_limit = run.voltage().abs() == p.voltage_limit;
        if voltage_at_limit {
            prop_assert!(d[1] * run.voltage() <= 0.0);
        }
    }
}

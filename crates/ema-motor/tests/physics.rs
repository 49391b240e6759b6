//! Physics of the motor block checked against closed-form results and power balances.

use approx::assert_relative_eq;
use ema_motor::{Motor, MotorEfforts, MotorParameters};
use ema_solver::ports::{Torque, Voltage};
use proptest::prelude::*;

fn derivatives(motor: &Motor, state: &[f64; 3], voltage: f64, load_torque: f64) -> [f64; 3] {
    motor.derivatives(
        state,
        &MotorEfforts {
            voltage: Voltage(voltage),
            load_torque: Torque(load_torque),
        },
    )
}

/// Locked rotor: the shaft is held, so the holding torque equals Kt·i and ωm stays zero. The
/// current then follows i(t) = V/R·(1 − exp(−t·R/L)); a fine RK4 integration of the block's
/// derivatives must reproduce it.
#[test]
fn locked_rotor_current_step_is_the_rl_exponential() {
    let motor = Motor::new(MotorParameters::default()).unwrap();
    let p = *motor.parameters();
    let voltage = 12.0;
    let time_constant = p.inductance / p.resistance;
    let holding = |state: &[f64; 3]| p.torque_constant * state[Motor::CURRENT];

    let step = 1e-5;
    let mut state = [0.0; 3];
    let mut time = 0.0;
    while time < 5.0 * time_constant {
        let f = |s: &[f64; 3]| derivatives(&motor, s, voltage, holding(s));
        let add = |s: &[f64; 3], k: &[f64; 3], h: f64| {
            [s[0] + h * k[0], s[1] + h * k[1], s[2] + h * k[2]]
        };
        let k1 = f(&state);
        let k2 = f(&add(&state, &k1, step / 2.0));
        let k3 = f(&add(&state, &k2, step / 2.0));
        let k4 = f(&add(&state, &k3, step));
        for j in 0..3 {
            state[j] += step / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        time += step;

        let exact = voltage / p.resistance * (1.0 - (-time / time_constant).exp());
        assert!(
            (state[Motor::CURRENT] - exact).abs() < 1e-9,
            "t = {time}: {} vs {exact}",
            state[Motor::CURRENT]
        );
        assert_eq!(state[Motor::SPEED], 0.0);
        assert_eq!(state[Motor::ANGLE], 0.0);
    }
    // After five time constants the current is within 1 % of V/R.
    assert_relative_eq!(
        state[Motor::CURRENT],
        voltage / p.resistance,
        max_relative = 0.01
    );
}

/// No load, constant voltage: at ω∞ = Kt·V/(R·Bm + Kt·Ke) and i∞ = Bm·ω∞/Kt both the winding
/// and the rotor are in equilibrium.
#[test]
fn no_load_steady_state_speed_makes_all_derivatives_vanish() {
    let motor = Motor::new(MotorParameters::default()).unwrap();
    let p = *motor.parameters();
    let voltage = 100.0;
    let speed = p.torque_constant * voltage
        / (p.resistance * p.viscous_friction + p.torque_constant * p.back_emf_constant);
    let current = p.viscous_friction * speed / p.torque_constant;
    let d = derivatives(&motor, &[current, 1.234, speed], voltage, 0.0);
    assert!(d[Motor::CURRENT].abs() < 1e-9, "di/dt = {}", d[0]);
    assert!(d[Motor::SPEED].abs() < 1e-9, "dω/dt = {}", d[2]);
    assert_eq!(d[Motor::ANGLE], speed);
    // Slightly below the ideal no-friction speed V/Ke, because Bm takes some torque.
    assert!(speed < voltage / p.back_emf_constant);
    // Hand value: 0.179·100 / (1·0.0190986 + 0.179·0.25) = 280.35 rad/s for the defaults.
    assert_relative_eq!(speed, 280.35, max_relative = 1e-4);
}

fn parameters() -> impl Strategy<Value = MotorParameters> {
    (
        0.01..10.0f64,
        1e-4..1.0f64,
        0.01..2.0f64,
        0.01..2.0f64,
        1e-5..1.0f64,
        0.0..0.1f64,
    )
        .prop_map(|(r, l, ke, kt, jm, bm)| MotorParameters {
            resistance: r,
            inductance: l,
            back_emf_constant: ke,
            torque_constant: kt,
            rotor_inertia: jm,
            viscous_friction: bm,
        })
}

proptest! {
    /// Electrical and mechanical power balances hold at any state:
    /// V·i = R·i² + d/dt(½·L·i²) + Kt·i·ω (with Ke = Kt the last term is the back-EMF power) and
    /// Kt·i·ω = Bm·ω² + T_load·ω + d/dt(½·Jm·ω²).
    #[test]
    fn power_balances_hold_at_random_states(
        p in parameters(),
        current in -100.0..100.0f64,
        angle in -100.0..100.0f64,
        speed in -1000.0..1000.0f64,
        voltage in -300.0..300.0f64,
        load_torque in -20.0..20.0f64,
    ) {
        let motor = Motor::new(p).unwrap();
        let d = derivatives(&motor, &[current, angle, speed], voltage, load_torque);

        // Electrical side: the back-EMF power is Ke·i·ω (equal to Kt·i·ω when Ke = Kt in SI).
        let electrical_in = voltage * current;
        let electrical_out = p.resistance * current * current
            + p.inductance * current * d[Motor::CURRENT]
            + p.back_emf_constant * current * speed;
        let scale = electrical_in.abs() + p.resistance * current * current
            + (p.back_emf_constant * current * speed).abs() + 1.0;
        prop_assert!((electrical_in - electrical_out).abs() <= 1e-10 * scale,
            "{electrical_in} vs {electrical_out}");

        // Mechanical side.
        let mechanical_in = p.torque_constant * current * speed;
        let mechanical_out = p.viscous_friction * speed * speed
            + load_torque * speed
            + p.rotor_inertia * speed * d[Motor::SPEED];
        let scale = mechanical_in.abs() + p.viscous_friction * speed * speed
            + (load_torque * speed).abs() + 1.0;
        prop_assert!((mechanical_in - mechanical_out).abs() <= 1e-10 * scale,
            "{mechanical_in} vs {mechanical_out}");

        prop_assert_eq!(d[Motor::ANGLE], speed);
    }

    /// With Ke = Kt (consistent SI constants) the whole motor converts power without loss other
    /// than R·i² and Bm·ω²: V·i = R·i² + Bm·ω² + T_load·ω + dE/dt.
    #[test]
    fn total_energy_balance_with_consistent_constants(
        p in parameters(),
        current in -100.0..100.0f64,
        speed in -1000.0..1000.0f64,
        voltage in -300.0..300.0f64,
        load_torque in -20.0..20.0f64,
    ) {
        let p = MotorParameters { back_emf_constant: p.torque_constant, ..p };
        let motor = Motor::new(p).unwrap();
        let d = derivatives(&motor, &[current, 0.0, speed], voltage, load_torque);
        let stored_rate = p.inductance * current * d[Motor::CURRENT]
            + p.rotor_inertia * speed * d[Motor::SPEED];
        let supplied = voltage * current;
        let dissipated = p.resistance * current * current + p.viscous_friction * speed * speed;
        let delivered = load_torque * speed;
        let scale = supplied.abs() + dissipated + delivered.abs()
            + (p.torque_constant * current * speed).abs() + 1.0;
        prop_assert!((supplied - dissipated - delivered - stored_rate).abs() <= 1e-10 * scale);
    }
}

//! The monolithic right-hand side agrees with the block-assembled `Actuator`'s.
//!
//! * On thousands of random states from a seeded generator, over configurations that switch
//!   every option of the model (both position sensors, force feedback, velocity
//!   feed-forward, speed-loop integrator, clearance from none to wide, step and profile
//!   commands, external load), with states inside and outside the clearance, near zero motor
//!   speed (the regularised signs) and with either limit of the controller active or not:
//!   every derivative agrees to 1e-12 relative.
//! * The actuator's `rhs` (its handles a constant table) gives `evaluate`'s derivatives to
//!   the bit on every one of those states.
//! * One whole `step` scenario solved by the same Dormand–Prince gives the same trajectory.
#![allow(clippy::unwrap_used)]

use ema_bench::monolithic::STATE_COUNT;
use ema_bench::{MonolithicEma, drive};
use ema_control::PositionSensor;
use ema_solver::integrate::Sampling;
use ema_solver::system::OdeSystem;
use ema_system::{Actuator, Command, EmaParameters, Scenario, SimulationOptions};

/// SplitMix64: a small, seeded, reproducible generator.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.unit()
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
    fn coin(&mut self) -> bool {
        self.next_u64() & 1 == 1
    }
}

fn random_configuration(rng: &mut Rng, profile: &Command) -> (EmaParameters, Command) {
    let mut p = EmaParameters::default();
    p.controller.position_sensor = rng.pick(&[PositionSensor::Motor, PositionSensor::Lvdt]);
    p.controller.force_feedback = rng.coin();
    p.controller.velocity_feedforward = rng.coin();
    p.controller.speed_ki = rng.pick(&[0.0, 5.0]);
    p.prsm.clearance = rng.pick(&[0.0, 2e-6, 2e-5, 5e-5]);
    p.load.external_force = rng.pick(&[0.0, 0.0, 750.0, -2000.0]);
    let command = if rng.coin() {
        profile.clone()
    } else {
        Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        }
    };
    (p, command)
}

/// A state around the configuration's operating ranges; `delta_class` places the contact
/// deflection inside the gap (0), beyond +α (1) or beyond −α (2).
/// Half the states sit near the command (small position error, controller within its limits
/// or just at them), half anywhere (mostly saturated).
fn random_state(
    rng: &mut Rng,
    p: &EmaParameters,
    position_command: f64,
    delta_class: u32,
) -> [f64; STATE_COUNT] {
    let r = p.travel_per_motor_radian();
    let alpha = 0.5 * p.prsm.clearance;
    let near = rng.coin();
    let current = if near {
        rng.uniform(-30.0, 30.0)
    } else {
        rng.uniform(-90.0, 90.0)
    };
    let angle = if near {
        (position_command + rng.uniform(-2e-4, 2e-4)) / r
    } else {
        rng.uniform(-900.0, 900.0)
    };
    let speed = if near || rng.coin() {
        rng.uniform(-300.0, 300.0)
    } else {
        // Inside and around the band of the regularised signs (ε = 0.01 rad/s).
        rng.uniform(-0.05, 0.05)
    };
    let xh = rng.uniform(-1e-3, 1e-3);
    let vh = rng.uniform(-0.05, 0.05);
    let excess = rng.uniform(1e-9, 2e-5);
    let delta = match delta_class {
        0 => rng.uniform(-1.0, 1.0) * alpha,
        1 => alpha + excess,
        _ => -alpha - excess,
    };
    let xn = xh + r * angle - delta;
    let vn = vh + r * speed - rng.uniform(-0.1, 0.1);
    let xr = xn - rng.uniform(-1e-5, 1e-5);
    let vr = vn - rng.uniform(-0.05, 0.05);
    let xs = xr - rng.uniform(-1e-3, 1e-3);
    let vs = vr - rng.uniform(-0.05, 0.05);
    let zv = if near {
        rng.uniform(-5.0, 5.0)
    } else {
        rng.uniform(-100.0, 100.0)
    };
    let zi = if near {
        rng.uniform(-50.0, 50.0)
    } else {
        rng.uniform(-350.0, 350.0)
    };
    let zf = rng.uniform(-1.5e4, 1.5e4);
    [
        current, angle, speed, xh, vh, xn, vn, xr, vr, xs, vs, zv, zi, zf,
    ]
}

/// `|a − b| / max(|a|, tiny)` per component; the largest over the vector.
fn max_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&a, &b)| (a - b).abs() / a.abs().max(1e-300))
        .fold(0.0, f64::max)
}

#[test]
fn the_declaration_allocates_the_oracles_layout() {
    let actuator = Actuator::new(
        &EmaParameters::default(),
        Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        },
    )
    .unwrap();
    assert_eq!(
        actuator.model().state_names(),
        ema_bench::monolithic::STATE_NAMES
    );
}

#[test]
fn monolithic_rhs_agrees_with_the_actuator_on_random_states() {
    let profile = drive::scenario_setup(Scenario::Profile).unwrap().0;
    let mut rng = Rng(0x5EED_0E0A_2026);
    let configurations = 400;
    let states_per_configuration = 25;
    let mut worst: f64 = 0.0;
    let mut bitwise_equal = 0usize;
    let mut components = 0usize;
    // Coverage counters: contact inside / beyond +α / beyond −α, current limit active or
    // not, voltage limit active or not, near-zero speed, each option on and off.
    let mut contact = [0usize; 3];
    let (mut current_clamped, mut current_free) = (0usize, 0usize);
    let (mut voltage_clamped, mut voltage_free) = (0usize, 0usize);
    let mut slow = 0usize;
    let mut options_seen = [[0usize; 2]; 4];
    for _ in 0..configurations {
        let (parameters, command) = random_configuration(&mut rng, &profile);
        let actuator = Actuator::new(&parameters, command.clone()).unwrap();
        let monolithic = MonolithicEma::new(&parameters, command.clone()).unwrap();
        // Every configuration has the reference's handles: `rhs` runs with the constant table.
        assert!(actuator.is_compiled(), "{parameters:?}");
        let c = &parameters.controller;
        for (k, on) in [
            c.position_sensor == PositionSensor::Lvdt,
            c.force_feedback,
            c.velocity_feedforward,
            matches!(command, Command::Profile(_)),
        ]
        .into_iter()
        .enumerate()
        {
            options_seen[k][usize::from(on)] += states_per_configuration;
        }
        for n in 0..states_per_configuration {
            let class = (n % 3) as u32;
            let time = match command {
                Command::Step { .. } => rng.uniform(0.0, 0.2),
                Command::Profile(_) => rng.uniform(-1.0, 41.0),
            };
            let position_command = command.value_and_rate(time).0;
            let state = random_state(&mut rng, &parameters, position_command, class);
            let mut expected = [0.0; STATE_COUNT];
            let mut signals = vec![0.0; actuator.model().signal_count()];
            actuator.evaluate(time, &state, &mut expected, &mut signals);
            let signal = |name: &str| {
                let index = actuator
                    .model()
                    .signal_names()
                    .iter()
                    .position(|n| n == name);
                signals[index.unwrap()]
            };
            let mut got = [f64::NAN; STATE_COUNT];
            monolithic.rhs(time, &state, &mut got);
            let mut pinned = [f64::NAN; STATE_COUNT];
            actuator.rhs(time, &state, &mut pinned);
            assert_eq!(
                pinned.map(f64::to_bits),
                expected.map(f64::to_bits),
                "rhs (pinned handles) against evaluate at t = {time}, state {state:?}"
            );

            let difference = max_relative_difference(&expected, &got);
            assert!(
                difference <= 1e-12,
                "relative difference {difference:e} at t = {time}, state {state:?}:\n\
                 actuator   {expected:?}\nmonolithic {got:?}\nparameters {parameters:?}"
            );
            worst = worst.max(difference);
            bitwise_equal += expected
                .iter()
                .zip(&got)
                .filter(|(a, b)| a.to_bits() == b.to_bits())
                .count();
            components += STATE_COUNT;

            let alpha = 0.5 * parameters.prsm.clearance;
            let d = signal("contact_deflection");
            contact[if d > alpha {
                1
            } else if d < -alpha {
                2
            } else {
                0
            }] += 1;
            if signal("current_demand").abs() == c.current_limit {
                current_clamped += 1;
            } else {
                current_free += 1;
            }
            if signal("voltage").abs() == c.voltage_limit {
                voltage_clamped += 1;
            } else {
                voltage_free += 1;
            }
            if state[2].abs() < 0.05 {
                slow += 1;
            }
        }
    }
    let total = configurations * states_per_configuration;
    println!(
        "{total} states: worst relative difference {worst:e}, {bitwise_equal}/{components} \
         components bitwise equal; contact inside/+/−: {contact:?}; current limit \
         on/off {current_clamped}/{current_free}; voltage limit on/off \
         {voltage_clamped}/{voltage_free}; |ωm| < 0.05 rad/s: {slow}; options (lvdt, force \
         feedback, feed-forward, profile) off/on: {options_seen:?}"
    );
    assert!(total >= 10_000);
    // Every class was exercised, each many times.
    for count in contact
        .into_iter()
        .chain([
            current_clamped,
            current_free,
            voltage_clamped,
            voltage_free,
            slow,
        ])
        .chain(options_seen.into_iter().flatten())
    {
        assert!(count >= 100, "a class was barely exercised: {count}");
    }
}

#[test]
fn wrong_length_gives_nan_not_a_panic() {
    let monolithic = MonolithicEma::new(
        &EmaParameters::default(),
        Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        },
    )
    .unwrap();
    let mut derivative = [0.0; 3];
    monolithic.rhs(0.0, &[0.0; 3], &mut derivative);
    assert!(derivative.iter().all(|d| d.is_nan()));
}

/// Samples of a whole step scenario (0.1 ms grid), solved by `run_scenario`'s Dormand–Prince.
fn step_trajectory<S: OdeSystem>(system: &S, command: &Command) -> (Vec<f64>, usize, usize) {
    let (_, end, interval) = drive::scenario_setup(Scenario::Step).unwrap();
    let mut samples = Vec::new();
    let solution = drive::solve(
        system,
        command,
        end,
        &drive::adaptive_options(&SimulationOptions::default()),
        &Sampling::Uniform { interval },
        &mut |_t: f64, x: &[f64]| samples.extend_from_slice(x),
    )
    .unwrap();
    (
        samples,
        solution.statistics.accepted_steps,
        solution.statistics.rhs_evaluations,
    )
}

#[test]
fn whole_step_scenario_gives_the_same_trajectory() {
    let parameters = EmaParameters::default();
    let command = drive::scenario_setup(Scenario::Step).unwrap().0;
    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command.clone()).unwrap();
    let (a, a_steps, a_evaluations) = step_trajectory(&actuator, &command);
    let (m, m_steps, m_evaluations) = step_trajectory(&monolithic, &command);
    assert_eq!(a.len(), m.len());
    assert_eq!(a.len(), 20_001 * STATE_COUNT);
    // Per state, relative to the largest magnitude that state reaches over the run.
    let mut worst: f64 = 0.0;
    for k in 0..STATE_COUNT {
        let scale = a
            .iter()
            .skip(k)
            .step_by(STATE_COUNT)
            .fold(0.0f64, |s, x| s.max(x.abs()));
        let difference = a
            .iter()
            .zip(&m)
            .skip(k)
            .step_by(STATE_COUNT)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f64, f64::max);
        if scale > 0.0 {
            worst = worst.max(difference / scale);
        } else {
            assert_eq!(difference, 0.0, "state {k} is zero in one run only");
        }
    }
    println!(
        "step: {a_steps} vs {m_steps} steps, {a_evaluations} vs {m_evaluations} evaluations, \
         worst relative trajectory difference {worst:e}"
    );
    assert!(worst <= 1e-9, "trajectories differ by {worst:e}");
}

/// The hand-written Jacobian of the monolithic model: on random states of random
/// configurations it agrees with the actuator's exact (dual-number) Jacobian entry by entry to
/// 1e-9 of the column's size, and each column with central differences `(f(x + hv) − f(x −
/// hv))/2h` to 1e-5 of its size (plus what round-off leaves in the difference) wherever the
/// probe does not straddle a kink (the contact's
/// flanks and clamp, the friction's signs, the controller's limits: skipped where the two
/// one-sided differences disagree).
#[test]
fn the_analytic_jacobian_is_the_exact_one_and_central_differences_agree() {
    let profile = Command::Profile(ema_system::ProfileTable::builtin().unwrap());
    let mut rng = Rng(0x5EED_1AC0);
    let n = STATE_COUNT;
    let (mut compared, mut differenced) = (0, 0);
    for _ in 0..200 {
        let (parameters, command) = random_configuration(&mut rng, &profile);
        let monolithic = MonolithicEma::new(&parameters, command.clone()).unwrap();
        let actuator = Actuator::new(&parameters, command.clone()).unwrap();
        let time = rng.uniform(0.0, 40.0);
        let (position_command, _) = command.value_and_rate(time);
        let class = (rng.next_u64() % 3) as u32;
        let x = random_state(&mut rng, &parameters, position_command, class);
        let (mut analytic, mut exact) = (vec![0.0; n * n], vec![0.0; n * n]);
        assert!(monolithic.jacobian(time, &x, &mut analytic));
        assert!(actuator.jacobian(time, &x, &mut exact));
        for j in 0..n {
            let column = |m: &[f64]| (0..n).map(|i| m[i * n + j]).collect::<Vec<f64>>();
            let (a, e) = (column(&analytic), column(&exact));
            let size = e.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
            for (i, (a, e)) in a.iter().zip(&e).enumerate() {
                assert!(
                    (a - e).abs() <= 1e-9 * size,
                    "∂f{i}/∂x{j}: analytic {a:e}, exact {e:e} at {x:?}"
                );
            }
            compared += 1;

            // Central differences along x_j.
            // The cube root of ε balances truncation against round-off in the difference.
            let h = 6e-6 * x[j].abs().max(1e-3);
            let mut probe = x;
            let (mut plus, mut minus, mut centre) = ([0.0; 14], [0.0; 14], [0.0; 14]);
            probe[j] = x[j] + h;
            monolithic.rhs(time, &probe, &mut plus);
            probe[j] = x[j] - h;
            monolithic.rhs(time, &probe, &mut minus);
            monolithic.rhs(time, &x, &mut centre);
            let central: Vec<f64> = (0..n).map(|i| (plus[i] - minus[i]) / (2.0 * h)).collect();
            let forward: Vec<f64> = (0..n).map(|i| (plus[i] - centre[i]) / h).collect();
            let backward: Vec<f64> = (0..n).map(|i| (centre[i] - minus[i]) / h).collect();
            let scale = central.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(size);
            // What round-off alone leaves in a difference of values of this size.
            let values = centre.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let round_off = 1e2 * f64::EPSILON * values / h;
            let smooth = forward
                .iter()
                .zip(&backward)
                .all(|(f, b)| (f - b).abs() <= 1e-3 * scale + round_off);
            if !smooth {
                continue;
            }
            for (i, (a, c)) in a.iter().zip(&central).enumerate() {
                assert!(
                    (a - c).abs() <= 1e-5 * scale + round_off,
                    "∂f{i}/∂x{j}: analytic {a:e}, central {c:e} at {x:?}"
                );
            }
            differenced += 1;
        }
    }
    assert_eq!(compared, 200 * n);
    // Most columns are smooth at the probe: the comparison is not vacuous.
    assert!(differenced > 150 * n, "{differenced} of {compared}");
}

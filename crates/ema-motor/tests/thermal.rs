//! The winding's two-node thermal network against its closed-form solution for a constant
//! current: steady state, time constants and the whole response.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_motor::MotorParameters;
use ema_motor::thermal::{ThermalParameters, WindingCondition, WindingConnections, WindingSignals};
use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::model::{Driven, Frame, Model, ModelBuilder, Part, Role, StateId};
use ema_solver::scalar::{Scalar, constant};

/// Holds a state constant: its derivative is zero.
#[derive(Debug, Clone)]
struct Held(StateId);

impl Part for Held {
    fn role(&self) -> Role {
        Role::Element
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        frame.set_derivative(self.0, constant(0.0));
    }
}

/// A winding carrying a constant current (held by a part whose derivative is 0).
fn network(thermal: &ThermalParameters) -> Model {
    let mut m = ModelBuilder::new();
    let current = m.state::<ema_solver::ports::Current>("motor", "current");
    m.part("motor", Held(current));
    let signals = WindingSignals::declare(&mut m, "winding");
    m.add(
        "winding",
        WindingCondition::new(&MotorParameters::default(), thermal).unwrap(),
        WindingConnections {
            signals,
            current,
            thermal: true,
            phase_loss: None,
        },
    )
    .unwrap();
    m.build().unwrap()
}

/// The linear system θ' = A·θ + b of the rises (K) for the current `i` (A): the copper loss
/// `R20·(1 + α(Ta + θw − 20))·i²` is affine in θw.
fn closed_form(t: &ThermalParameters, i: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let r20 = MotorParameters::default().resistance;
    let loss_at_ambient =
        r20 * (1.0 + t.temperature_coefficient * (t.ambient_temperature - 20.0)) * i * i;
    let loss_slope = r20 * t.temperature_coefficient * i * i;
    let (rwh, rha) = (
        t.winding_to_housing_resistance,
        t.housing_to_ambient_resistance,
    );
    let (cw, ch) = (t.winding_capacitance, t.housing_capacitance);
    (
        [
            [(loss_slope - 1.0 / rwh) / cw, 1.0 / (rwh * cw)],
            [1.0 / (rwh * ch), -(1.0 / rwh + 1.0 / rha) / ch],
        ],
        [loss_at_ambient / cw, 0.0],
    )
}

/// θ(t) from θ(0) = 0: θ∞ + Σ cₖ·vₖ·e^{λₖ t}, with the eigenpairs of the 2×2 matrix.
fn response(a: [[f64; 2]; 2], b: [f64; 2], time: f64) -> [f64; 2] {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let steady = [
        -(a[1][1] * b[0] - a[0][1] * b[1]) / det,
        -(-a[1][0] * b[0] + a[0][0] * b[1]) / det,
    ];
    let trace = a[0][0] + a[1][1];
    let root = (trace * trace / 4.0 - det).sqrt();
    let lambdas = [trace / 2.0 - root, trace / 2.0 + root];
    // Eigenvector (a01, λ − a00); θ(0) = 0 gives c from −θ∞ = c1·v1 + c2·v2.
    let v = lambdas.map(|l| [a[0][1], l - a[0][0]]);
    let vdet = v[0][0] * v[1][1] - v[1][0] * v[0][1];
    let c1 = (-steady[0] * v[1][1] + steady[1] * v[1][0]) / vdet;
    let c2 = (-steady[1] * v[0][0] + steady[0] * v[0][1]) / vdet;
    [
        steady[0]
            + c1 * v[0][0] * (lambdas[0] * time).exp()
            + c2 * v[1][0] * (lambdas[1] * time).exp(),
        steady[1]
            + c1 * v[0][1] * (lambdas[0] * time).exp()
            + c2 * v[1][1] * (lambdas[1] * time).exp(),
    ]
}

#[test]
fn steady_state_is_the_series_resistance_formula() {
    // With α = 0 the loss is R20·i² and the rises are P·(Rwh + Rha) and P·Rha.
    let t = ThermalParameters {
        temperature_coefficient: 0.0,
        ..ThermalParameters::default()
    };
    let (a, b) = closed_form(&t, 8.0);
    let far = response(a, b, 1e6);
    let power = 64.0;
    assert!((far[0] - power * 1.2).abs() < 1e-9);
    assert!((far[1] - power * 0.8).abs() < 1e-9);
    // The two time constants of the classic two-node network: λ1·λ2 = 1/(Rwh·Rha·Cw·Ch) and
    // λ1 + λ2 = −(1/(Rwh·Cw) + (1/Rwh + 1/Rha)/Ch).
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    assert!((det - 1.0 / (0.4 * 0.8 * 200.0 * 2700.0)).abs() < 1e-15);
    let trace = a[0][0] + a[1][1];
    assert!((trace + 1.0 / 80.0 + (2.5 + 1.25) / 2700.0).abs() < 1e-15);
}

/// The simulated network follows the closed form at every time, with the hot resistance; the
/// model's exact Jacobian has the closed form's eigenvalues (its time constants).
#[test]
fn the_network_follows_the_closed_form() {
    let t = ThermalParameters {
        enabled: true,
        ..ThermalParameters::default()
    };
    let current = 8.0;
    let model = network(&t);
    let (a, b) = closed_form(&t, current);
    let system = Driven::new(&model, |_t: f64, _u: &mut [f64]| {});
    let initial = [current, 0.0, 0.0];
    let times = [10.0, 80.0, 300.0, 1000.0, 4000.0, 20000.0];
    let mut seen = Vec::new();
    DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-10,
        absolute_tolerance: 1e-12,
        ..AdaptiveOptions::default()
    })
    .unwrap()
    .solve(
        &system,
        &Problem {
            start_time: 0.0,
            end_time: 20000.0,
            initial_state: &initial,
            breakpoints: &[],
        },
        &Sampling::Times(times.to_vec()),
        &mut |time: f64, x: &[f64]| seen.push((time, x[1], x[2])),
    )
    .unwrap();
    assert_eq!(seen.len(), times.len());
    for (time, winding, housing) in seen {
        let expected = response(a, b, time);
        assert!(
            (winding - expected[0]).abs() < 1e-7 * expected[0].abs().max(1.0),
            "{time}: {winding} vs {}",
            expected[0]
        );
        assert!(
            (housing - expected[1]).abs() < 1e-7 * expected[1].abs().max(1.0),
            "{time}: {housing} vs {}",
            expected[1]
        );
    }
    // The rise at 20 000 s (about 7 housing time constants) is the steady one, with the hot
    // resistance: P0·(Rwh + Rha)/(1 − R20·α·i²·(Rwh + Rha)).
    let hot = 64.0 * 1.2 / (1.0 - 0.00393 * 64.0 * 1.2);
    assert!((response(a, b, 1e7)[0] - hot).abs() < 1e-9);
    let jacobian = model.jacobians(&[current, 3.0, 1.0], &[]).unwrap();
    let j = |r: usize, c: usize| jacobian.state[(r, c)];
    for (r, c) in [(1, 1), (1, 2), (2, 1), (2, 2)] {
        assert!((j(r, c) - a[r - 1][c - 1]).abs() < 1e-15, "∂f{r}/∂x{c}");
    }
}

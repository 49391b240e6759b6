//! Forward sensitivities carried by TR-BDF2, against closed-form derivatives of the solution.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::integrate::{Integrator, Resumable, Start, Stop, TrBdf2, TrBdf2Options};
use ema_solver::system::OdeSystem;

/// `x₀' = −a·x₀`, `x₁' = b·x₀ − c·x₁` with `x(0) = (1, 0)`: a stiff pair when `c ≫ a`, with
/// closed-form sensitivities to `a`, `b` and `c`.
struct Chain {
    a: f64,
    b: f64,
    c: f64,
}

impl OdeSystem for Chain {
    fn dimension(&self) -> usize {
        2
    }
    fn rhs(&self, _time: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -self.a * x[0];
        dx[1] = self.b * x[0] - self.c * x[1];
    }
    fn jacobian(&self, _time: f64, _x: &[f64], out: &mut [f64]) -> bool {
        out.copy_from_slice(&[-self.a, 0.0, self.b, -self.c]);
        true
    }
    fn sensitivity_count(&self) -> usize {
        3
    }
    fn sensitivity_rhs(&self, _t: f64, x: &[f64], s: &[f64], out: &mut [f64]) -> bool {
        for (j, (s, out)) in s.chunks(2).zip(out.chunks_mut(2)).enumerate() {
            // ∂f/∂x·s, then ∂f/∂pⱼ.
            out[0] = -self.a * s[0];
            out[1] = self.b * s[0] - self.c * s[1];
            match j {
                0 => out[0] -= x[0],
                1 => out[1] += x[0],
                _ => out[1] -= x[1],
            }
        }
        true
    }
}

impl Chain {
    /// `x₁(t) = b/(c − a)·(e^{−at} − e^{−ct})`.
    fn x1(&self, t: f64) -> f64 {
        self.b / (self.c - self.a) * ((-self.a * t).exp() - (-self.c * t).exp())
    }

    /// `∂x₁/∂(a, b, c)` by hand.
    fn x1_sensitivities(&self, t: f64) -> [f64; 3] {
        let (a, b, c) = (self.a, self.b, self.c);
        let (ea, ec) = ((-a * t).exp(), (-c * t).exp());
        let k = b / (c - a);
        [
            k / (c - a) * (ea - ec) - k * t * ea,
            (ea - ec) / (c - a),
            -k / (c - a) * (ea - ec) + k * t * ec,
        ]
    }
}

#[test]
fn tr_bdf2_carries_the_sensitivities_of_a_stiff_linear_chain_to_its_tolerance() {
    let system = Chain {
        a: 2.0,
        b: 3.0,
        c: 500.0,
    };
    let options = TrBdf2Options {
        relative_tolerance: 1e-7,
        absolute_tolerance: 1e-10,
        ..TrBdf2Options::default()
    };
    let mut stepper = TrBdf2::new(options)
        .unwrap()
        .start(
            &system,
            Start {
                time: 0.0,
                state: &[1.0, 0.0],
                jump: false,
                end_time: 2.0,
            },
        )
        .unwrap();
    assert_eq!(stepper.sensitivities(), Some(&[0.0; 6][..]));
    let mut worst = [0.0f64; 3];
    let mut out = vec![0.0; 6];
    let mut checked = 0;
    let mut next_sample = 0.05;
    while stepper.time() < 2.0 {
        let reached = stepper
            .step(&system, Stop::at(2.0), &mut |_: f64, _: &[f64]| {})
            .unwrap();
        while next_sample <= reached {
            stepper
                .interpolate_sensitivities(next_sample, &mut out)
                .unwrap();
            let exact = system.x1_sensitivities(next_sample);
            for j in 0..3 {
                // Parameter j's sensitivity of x₁ is entry 2j + 1.
                let scale = exact[j].abs().max(1e-3);
                worst[j] = worst[j].max((out[2 * j + 1] - exact[j]).abs() / scale);
            }
            checked += 1;
            next_sample += 0.05;
        }
    }
    assert!(checked >= 39, "{checked} samples");
    // x₀'s sensitivity to a is −t·e^{−at}, at the end.
    let end = stepper.sensitivities().unwrap();
    assert!(
        (end[0] - (-2.0 * (-4.0f64).exp())).abs() < 1e-5,
        "{}",
        end[0]
    );
    assert!((stepper.state()[1] - system.x1(2.0)).abs() < 1e-7);
    for (j, w) in worst.iter().enumerate() {
        assert!(*w < 1e-4, "parameter {j}: worst relative error {w:e}");
    }
    let statistics = stepper.statistics();
    assert!(statistics.sensitivity_evaluations >= 6 * statistics.accepted_steps);
    assert_eq!(
        statistics.sensitivity_evaluations % 3,
        0,
        "counted per parameter"
    );
}

#[test]
fn the_steps_are_those_of_the_run_without_sensitivities() {
    struct Plain(Chain);
    impl OdeSystem for Plain {
        fn dimension(&self) -> usize {
            2
        }
        fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            self.0.rhs(t, x, dx)
        }
        fn jacobian(&self, t: f64, x: &[f64], out: &mut [f64]) -> bool {
            self.0.jacobian(t, x, out)
        }
    }
    let chain = || Chain {
        a: 1.0,
        b: 1.0,
        c: 1e4,
    };
    let run = |system: &dyn OdeSystem| {
        let mut stepper = TrBdf2::new(TrBdf2Options::default())
            .unwrap()
            .start(
                system,
                Start {
                    time: 0.0,
                    state: &[1.0, 0.0],
                    jump: false,
                    end_time: 1.0,
                },
            )
            .unwrap();
        stepper
            .advance_to(system, Stop::at(1.0), &mut |_: f64, _: &[f64]| {})
            .unwrap();
        (stepper.state().to_vec(), stepper.statistics())
    };
    let (with, with_statistics) = run(&chain());
    let (without, without_statistics) = run(&Plain(chain()));
    assert_eq!(with, without, "the state to the bit");
    assert_eq!(
        with_statistics.accepted_steps,
        without_statistics.accepted_steps
    );
    assert_eq!(without_statistics.sensitivity_evaluations, 0);
    assert!(with_statistics.sensitivity_evaluations > 0);
}

/// `x' = p` below the surface `x = 1`, `x' = c` above it, from `x(0) = 0`: the crossing
/// comes at `τ = 1/p`, so past it `x = 1 + c·(t − 1/p)` and `∂x/∂p = c/p²`, where the
/// sensitivity equation alone (`s' = ∂f/∂p = 0` above the surface) would hold `s = τ = 1/p`.
struct Ramp {
    p: f64,
    c: f64,
}

impl OdeSystem for Ramp {
    fn dimension(&self) -> usize {
        1
    }
    fn rhs(&self, _time: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = if x[0] < 1.0 { self.p } else { self.c };
    }
    fn jacobian(&self, _time: f64, _x: &[f64], out: &mut [f64]) -> bool {
        out[0] = 0.0;
        true
    }
    fn switching_count(&self) -> usize {
        1
    }
    fn switching(&self, _time: f64, x: &[f64], out: &mut [f64]) {
        out[0] = x[0] - 1.0;
    }
    fn switching_gradient(&self, _time: f64, _x: &[f64], _index: usize, out: &mut [f64]) -> bool {
        out[0] = 1.0;
        true
    }
    fn sensitivity_count(&self) -> usize {
        1
    }
    fn sensitivity_rhs(&self, _t: f64, x: &[f64], _s: &[f64], out: &mut [f64]) -> bool {
        out[0] = if x[0] < 1.0 { 1.0 } else { 0.0 };
        true
    }
}

#[test]
fn a_sensitivity_jumps_where_the_right_hand_side_does() {
    let system = Ramp { p: 2.0, c: 0.5 };
    let mut stepper = TrBdf2::new(TrBdf2Options::default())
        .unwrap()
        .start(
            &system,
            Start {
                time: 0.0,
                state: &[0.0],
                jump: false,
                end_time: 2.0,
            },
        )
        .unwrap();
    stepper
        .advance_to(&system, Stop::at(2.0), &mut |_: f64, _: &[f64]| {})
        .unwrap();
    let x = stepper.state()[0];
    let s = stepper.sensitivities().unwrap()[0];
    // The slopes are constant on either side, so the sensitivity is exact but for where the
    // crossing is placed, which the state's own error at the crossing (4e-9 here, from the
    // implicit stage that straddles it) moves: 2e-8 in the sensitivity.
    let exact = 1.0 + 0.5 * (2.0 - 0.5);
    assert!((x - exact).abs() < 1e-8, "{x}");
    assert!(
        (s - 0.5 / 4.0).abs() < 1e-7,
        "{s}; without the jump it would be 0.5"
    );
}

/// A system with switching functions but not their gradients: its sensitivity run is
/// refused, since its sensitivities would be wrong past the first crossing.
#[test]
fn sensitivities_without_the_switching_gradients_are_refused() {
    struct Blind(Ramp);
    impl OdeSystem for Blind {
        fn dimension(&self) -> usize {
            1
        }
        fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
            self.0.rhs(t, x, dx)
        }
        fn switching_count(&self) -> usize {
            1
        }
        fn switching(&self, t: f64, x: &[f64], out: &mut [f64]) {
            self.0.switching(t, x, out)
        }
        fn sensitivity_count(&self) -> usize {
            1
        }
        fn sensitivity_rhs(&self, t: f64, x: &[f64], s: &[f64], out: &mut [f64]) -> bool {
            self.0.sensitivity_rhs(t, x, s, out)
        }
    }
    let error = TrBdf2::new(TrBdf2Options::default())
        .unwrap()
        .start(
            &Blind(Ramp { p: 2.0, c: 0.5 }),
            Start {
                time: 0.0,
                state: &[0.0],
                jump: false,
                end_time: 2.0,
            },
        )
        .unwrap_err();
    assert!(error.to_string().contains("switching_gradient"), "{error}");
}

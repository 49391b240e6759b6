//! A prototype of the recommendation in `PROFILE_NOTES.md`: the `profile` scenario with an
//! L-stable linearly implicit (Rosenbrock-W) method instead of the explicit Dormand–Prince,
//! to see whether ≥ 1000× real time is within reach and at what accuracy.
//!
//! The method is ROS2 of Verwer, Spee, Blom & Hundsdorfer (SIAM J. Sci. Comput. 20, 1999):
//!
//! ```text
//! W = I − γ h J,  γ = 1 + 1/√2
//! W k1 = f(t, y)
//! W k2 = f(t + h, y + h k1) − 2 k1
//! y⁺   = y + h (3/2 k1 + 1/2 k2)
//! ```
//!
//! second order for *any* matrix J (a W-method: J may be an old Jacobian), L-stable when J is
//! the exact Jacobian. The `γ h ∂f/∂t` term of non-autonomous Rosenbrock methods is left out
//! (adding it by a finite difference was tried: it did not make the results converge any
//! better, see `PROFILE_NOTES.md`).
//!
//! **A prototype, not a validated integrator**: its cost numbers are the point; its accuracy
//! does not converge cleanly with the step (see the notes), which a production method with an
//! error estimate would have to sort out. Here J is a finite-difference Jacobian refreshed every `refresh` steps
//! and factorised once per refresh (14×14 LU on the stack: nothing allocates in the loop).
//! The step is fixed and lands on every breakpoint of the profile (10 ms apart) and on every
//! 1 ms metric sample, so no interpolation is needed.
//!
//! It runs on the block-assembled `Actuator` (the production system) and on the
//! `MonolithicEma`, and compares the profile metrics with the Dormand–Prince reference at the
//! default tolerances and with a tight one (rtol 1e-9).
//!
//! Run: `cargo run --release -p ema-bench --example w_method`.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::{AdaptiveOptions, Sampling};
use ema_solver::system::OdeSystem;
use ema_system::{Actuator, Command, EmaParameters, STATE_COUNT, Scenario, SimulationOptions};
use nalgebra::{SMatrix, SVector};
use std::time::Instant;

type Vector = SVector<f64, STATE_COUNT>;
type Matrix = SMatrix<f64, STATE_COUNT, STATE_COUNT>;

fn rhs<S: OdeSystem>(system: &S, t: f64, x: &Vector) -> Vector {
    let mut d = Vector::zeros();
    system.rhs(t, x.as_slice(), d.as_mut_slice());
    d
}

/// Forward-difference Jacobian, reusing f(t, x).
fn jacobian<S: OdeSystem>(system: &S, t: f64, x: &Vector, fx: &Vector) -> Matrix {
    const TYPICAL: [f64; STATE_COUNT] = [
        1.0, 1.0, 1.0, 1e-6, 1e-4, 1e-6, 1e-4, 1e-6, 1e-4, 1e-6, 1e-4, 1.0, 1.0, 1.0,
    ];
    let mut j = Matrix::zeros();
    for k in 0..STATE_COUNT {
        let mut xp = *x;
        let h = 1e-7 * x[k].abs().max(TYPICAL[k]);
        xp[k] += h;
        let step = xp[k] - x[k];
        let column = (rhs(system, t, &xp) - fx) / step;
        j.set_column(k, &column);
    }
    j
}

struct Outcome {
    summary: drive::ProfileSummary,
    steps: usize,
    evaluations: usize,
    factorisations: usize,
}

/// Which piece of the piecewise-smooth right-hand side the state is in: contact open /
/// pushing / pulling side, motor speed inside the friction's tanh band, current demand
/// clamped, voltage clamped. The Jacobian changes a lot (stiff terms appear or vanish) when
/// this changes, and little otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Regime(u8, bool, bool, bool);

fn regime(p: &EmaParameters, command: &Command, t: f64, x: &Vector) -> Regime {
    let r = p.travel_per_motor_radian();
    let alpha = 0.5 * p.prsm.clearance;
    let delta = x[3] + r * x[1] - x[5];
    let contact = if delta > alpha {
        1
    } else if delta < -alpha {
        2
    } else {
        0
    };
    let c = &p.controller;
    let (x_cmd, _) = command.value_and_rate(t);
    // Resolver feedback, no feed-forward, no force feedback: the default configuration.
    let speed_demand = c.position_gain * (x_cmd - r * x[1]);
    let current_pre = c.speed_kp * (speed_demand - x[2]) + x[11];
    let current_demand = current_pre.clamp(-c.current_limit, c.current_limit);
    let voltage_pre = c.current_kp * (current_demand - x[0]) + x[12];
    Regime(
        contact,
        x[2].abs() < 5.0 * p.prsm.sign_regularization_speed,
        current_pre.abs() > c.current_limit,
        voltage_pre.abs() > c.voltage_limit,
    )
}

/// ROS2 with a fixed step `h` (an integer fraction of the 1 ms sample interval), over the
/// profile; the Jacobian is refreshed every `refresh` steps and, with `on_regime_change`,
/// also whenever [`regime`] changes.
fn ros2<S: OdeSystem>(
    system: &S,
    parameters: &EmaParameters,
    command: &Command,
    end: f64,
    h: f64,
    refresh: usize,
    on_regime_change: bool,
) -> Outcome {
    let gamma = 1.0 + 1.0 / 2f64.sqrt();
    let mut summary = drive::ProfileSummary::default();
    let mut x = Vector::zeros();
    summary.add(command, 0.0, x.as_slice());
    let total = (end / h).round() as usize;
    let per_sample = (1e-3 / h).round() as usize;
    let mut lu = None;
    let mut last_regime = None;
    let mut since_refresh = 0;
    let (mut evaluations, mut factorisations) = (0, 0);
    for n in 0..total {
        // Multiplied, not accumulated: every 10 ms breakpoint and 1 ms sample is a step end.
        let t = n as f64 * h;
        let t_next = (n + 1) as f64 * h;
        let step = t_next - t;
        let f0 = rhs(system, t, &x);
        evaluations += 1;
        let current_regime = on_regime_change.then(|| regime(parameters, command, t, &x));
        if lu.is_none() || since_refresh >= refresh || current_regime != last_regime {
            since_refresh = 0;
            last_regime = current_regime;
            let j = jacobian(system, t, &x, &f0);
            evaluations += STATE_COUNT;
            lu = Some((Matrix::identity() - j * (gamma * step)).lu());
            factorisations += 1;
        }
        since_refresh += 1;
        let w = lu.as_ref().expect("factorised at n = 0");
        let k1 = w.solve(&f0).expect("W is regular");
        let f1 = rhs(system, t_next, &(x + k1 * step));
        evaluations += 1;
        let k2 = w.solve(&(f1 - k1 * 2.0)).expect("W is regular");
        x += (k1 * 1.5 + k2 * 0.5) * step;
        if (n + 1) % per_sample == 0 {
            summary.add(command, t_next, x.as_slice());
        }
    }
    Outcome {
        summary,
        steps: total,
        evaluations,
        factorisations,
    }
}

/// Adaptive ROS2: the embedded first-order solution `y + h·k1` (linearly implicit Euler)
/// gives the error estimate, measured as Dormand–Prince measures it (RMS of
/// err/(atol + rtol·max|y|)). The steps are powers-of-two fractions of the 1 ms sample
/// interval, so that every breakpoint and sample is a step end and the few W = I − γhJ
/// matrices in use are factorised once per Jacobian and reused (one LU per level). The
/// Jacobian is refreshed on a regime change, after a rejected step and every `refresh`
/// accepted steps.
fn ros2_adaptive<S: OdeSystem>(
    system: &S,
    parameters: &EmaParameters,
    command: &Command,
    end: f64,
    options: &AdaptiveOptions,
    refresh: usize,
) -> Outcome {
    const LEVELS: usize = 12;
    let gamma = 1.0 + 1.0 / 2f64.sqrt();
    let sample = 1e-3;
    let mut summary = drive::ProfileSummary::default();
    let mut x = Vector::zeros();
    summary.add(command, 0.0, x.as_slice());
    let samples = (end / sample).round() as usize;
    let (mut evaluations, mut factorisations, mut steps) = (0, 0, 0);
    let mut j = Matrix::zeros();
    let mut lus: [Option<
        nalgebra::LU<f64, nalgebra::Const<STATE_COUNT>, nalgebra::Const<STATE_COUNT>>,
    >; LEVELS] = Default::default();
    let mut fresh = false; // the Jacobian was evaluated at the current point
    let mut have_j = false;
    let mut last_regime = None;
    let mut since_refresh = 0;
    let mut level = 0usize; // h = sample / 2^level
    for k in 0..samples {
        let t_start = k as f64 * sample;
        // Position inside the sample interval in units of the finest level.
        let mut tick: u64 = 0;
        let ticks = 1u64 << (LEVELS - 1);
        while tick < ticks {
            // A step of level `level` must start on its own grid and stay inside the interval.
            while level > 0 && tick % (ticks >> level) != 0 {
                level += 1;
            }
            while tick % (ticks >> level) != 0 {
                level += 1;
            }
            let h = sample / (1u64 << level) as f64;
            let t = t_start + tick as f64 / ticks as f64 * sample;
            let f0 = rhs(system, t, &x);
            evaluations += 1;
            let current_regime = regime(parameters, command, t, &x);
            if !have_j || since_refresh >= refresh || Some(current_regime) != last_regime {
                j = jacobian(system, t, &x, &f0);
                evaluations += STATE_COUNT;
                lus = Default::default();
                have_j = true;
                fresh = true;
                since_refresh = 0;
                last_regime = Some(current_regime);
            }
            if lus[level].is_none() {
                lus[level] = Some((Matrix::identity() - j * (gamma * h)).lu());
                factorisations += 1;
            }
            let w = lus[level].as_ref().expect("just factorised");
            let k1 = w.solve(&f0).expect("W is regular");
            let t_end = t + h;
            let f1 = rhs(system, t_end, &(x + k1 * h));
            evaluations += 1;
            let k2 = w.solve(&(f1 - k1 * 2.0)).expect("W is regular");
            let x_new = x + (k1 * 1.5 + k2 * 0.5) * h;
            let estimate = (k1 + k2) * (0.5 * h);
            let mut sum = 0.0;
            for i in 0..STATE_COUNT {
                let scale = options.absolute_tolerance
                    + options.relative_tolerance * x[i].abs().max(x_new[i].abs());
                sum += (estimate[i] / scale).powi(2);
            }
            let error = (sum / STATE_COUNT as f64).sqrt();
            steps += 1;
            if error <= 1.0 || level == LEVELS - 1 {
                x = x_new;
                tick += ticks >> level;
                since_refresh += 1;
                fresh = false;
                // Grow by one level (×2) when the error leaves room for it (order 1
                // estimate: h·2 multiplies it by ~4).
                if error < 0.2 && level > 0 {
                    level -= 1;
                }
            } else {
                if !fresh {
                    // Maybe the Jacobian is stale: refresh before cutting the step.
                    have_j = false;
                } else {
                    level += 1;
                }
                if error > 4.0 && level < LEVELS - 1 {
                    level += 1;
                }
            }
        }
        summary.add(command, t_start + sample, x.as_slice());
    }
    Outcome {
        summary,
        steps,
        evaluations,
        factorisations,
    }
}

fn dopri(parameters: &EmaParameters, options: &AdaptiveOptions) -> (drive::ProfileSummary, f64) {
    let (command, end, interval) = drive::scenario_setup(Scenario::Profile).unwrap();
    let system = MonolithicEma::new(parameters, command.clone()).unwrap();
    let mut summary = drive::ProfileSummary::default();
    let started = Instant::now();
    drive::solve(
        &system,
        &command,
        end,
        options,
        &Sampling::Uniform { interval },
        &mut |t: f64, x: &[f64]| summary.add(&command, t, x),
    )
    .unwrap();
    (summary, started.elapsed().as_secs_f64())
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn report(name: &str, s: &drive::ProfileSummary, reference: &drive::ProfileSummary) {
    println!(
        "{name:<34} max err {:.6e} m ({:+.2e} rel), rms {:.6e} m ({:+.2e}), peak i {:.4} A \
         ({:+.2e}), peak ωm {:.3} rad/s ({:+.2e})",
        s.max_error_m,
        relative(s.max_error_m, reference.max_error_m),
        s.rms_error_m(),
        relative(s.rms_error_m(), reference.rms_error_m()),
        s.peak_current_a,
        relative(s.peak_current_a, reference.peak_current_a),
        s.peak_speed_rad_s,
        relative(s.peak_speed_rad_s, reference.peak_speed_rad_s),
    );
}

fn main() {
    let mut parameters = EmaParameters::default();
    // `W_EPS=0.1` widens the friction regularisation (a diagnostic, for reference and ROS2).
    if let Some(eps) = std::env::var("W_EPS").ok().and_then(|v| v.parse().ok()) {
        parameters.prsm.sign_regularization_speed = eps;
        println!("sign_regularization_speed = {eps} rad/s");
    }
    let (command, end, _) = drive::scenario_setup(Scenario::Profile).unwrap();
    let defaults = drive::adaptive_options(&SimulationOptions::default());
    let tight = AdaptiveOptions {
        relative_tolerance: 1e-9,
        absolute_tolerance: 1e-12,
        ..defaults.clone()
    };
    let (reference, _) = dopri(&parameters, &tight);
    let (default_run, default_wall) = dopri(&parameters, &defaults);
    println!(
        "reference: Dormand–Prince rtol 1e-9, atol 1e-12 (relative differences below are to it)"
    );
    report("Dormand–Prince defaults", &default_run, &reference);
    println!("   (monolithic, wall {:.1} ms)", 1e3 * default_wall);

    let actuator = Actuator::new(&parameters, command.clone()).unwrap();
    let monolithic = MonolithicEma::new(&parameters, command.clone()).unwrap();
    let p = &parameters;
    for (rtol, refresh) in [(1e-3, 100), (1e-4, 100)] {
        let o = AdaptiveOptions {
            relative_tolerance: rtol,
            absolute_tolerance: 1e-3 * rtol,
            ..defaults.clone()
        };
        for (which, run) in [
            (
                "actuator",
                &(|| ros2_adaptive(&actuator, p, &command, end, &o, refresh))
                    as &dyn Fn() -> Outcome,
            ),
            ("monolithic", &|| {
                ros2_adaptive(&monolithic, p, &command, end, &o, refresh)
            }),
        ] {
            let mut best = f64::INFINITY;
            let mut outcome = None;
            for _ in 0..3 {
                let started = Instant::now();
                let o = run();
                best = best.min(started.elapsed().as_secs_f64());
                outcome = Some(o);
            }
            let o = outcome.unwrap();
            report(
                &format!("adaptive ROS2 rtol {rtol:.0e} J/{refresh}+regime {which}"),
                &o.summary,
                &reference,
            );
            println!(
                "   {} steps, {} evaluations, {} LU; wall {:.1} ms = {:.0}x real time",
                o.steps,
                o.evaluations,
                o.factorisations,
                1e3 * best,
                end / best
            );
        }
    }
    for (h, refresh, on_change) in [
        (1e-3, 1, false),
        (1e-3, 10, false),
        (1e-3, 10, true),
        (1e-3, 100, true),
        (1e-3, 1000, true),
        (5e-4, 1, false),
        (2.5e-4, 1, false),
        (5e-4, 20, true),
        (5e-4, 200, true),
        (2.5e-4, 40, true),
    ] {
        for (which, run) in [
            (
                "actuator",
                &(|| ros2(&actuator, p, &command, end, h, refresh, on_change))
                    as &dyn Fn() -> Outcome,
            ),
            ("monolithic", &|| {
                ros2(&monolithic, p, &command, end, h, refresh, on_change)
            }),
        ] {
            // Best of three wall times (the machine is shared).
            let mut best = f64::INFINITY;
            let mut outcome = None;
            for _ in 0..3 {
                let started = Instant::now();
                let o = run();
                best = best.min(started.elapsed().as_secs_f64());
                outcome = Some(o);
            }
            let o = outcome.unwrap();
            report(
                &format!(
                    "ROS2 h {h:.1e} J/{refresh}{} {which}",
                    if on_change { "+regime" } else { "" }
                ),
                &o.summary,
                &reference,
            );
            println!(
                "   {} steps, {} evaluations, {} LU; wall {:.1} ms = {:.0}x real time",
                o.steps,
                o.evaluations,
                o.factorisations,
                1e3 * best,
                end / best
            );
        }
    }
}

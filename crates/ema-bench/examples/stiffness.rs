//! What limits the adaptive solver's step on the `profile` scenario?
//!
//! Prints (for `PROFILE_NOTES.md`):
//! 1. the step-size history of the default run (percentiles, share at `max_step`, share
//!    shortened to land on a breakpoint) and its rejected steps;
//! 2. a tolerance sweep: if the step count hardly moves when the tolerance is loosened a
//!    thousandfold, the step is not accuracy-limited;
//! 3. the eigenvalues of a finite-difference Jacobian at points along the trajectory, the
//!    largest step at which Dormand–Prince 5's stability polynomial
//!    `R(z) = Σ_{k≤5} z^k/k! + z^6/600` keeps every fast mode stable, and the ratio of the step
//!    actually taken to it; with the participation factors of the fastest modes (which states
//!    they live in);
//! 4. model variants that move one suspected stiff part (not proposals to change the model,
//!    only a way to see which part sets the step): softer contact and nut–rod springs, a heavier
//!    nut, a wider friction regularisation, a slower current loop.
//!
//! Run: `cargo run --release -p ema-bench --example stiffness`.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use ema_bench::monolithic::{STATE_COUNT, STATE_NAMES};
use ema_bench::{MonolithicEma, drive};
use ema_solver::integrate::{AdaptiveOptions, Sampling, Statistics};
use ema_solver::system::OdeSystem;
use ema_system::{Actuator, EmaParameters, Scenario, SimulationOptions};

use nalgebra::{Complex, DMatrix, DVector};
use std::time::Instant;

type State = [f64; STATE_COUNT];
/// A named change of the parameters.
type Variant = (&'static str, Box<dyn Fn(&mut EmaParameters)>);

/// Solves the profile with `parameters` and `options`; returns the statistics, the wall time
/// and, with `record`, (time, state) after every accepted step.
fn run(
    parameters: &EmaParameters,
    options: &AdaptiveOptions,
    record: bool,
) -> (Statistics, f64, Vec<(f64, State)>) {
    let (command, end, interval) = drive::scenario_setup(Scenario::Profile).unwrap();
    let system = MonolithicEma::new(parameters, command.clone()).unwrap();
    let mut history = Vec::new();
    let mut summary = drive::ProfileSummary::default();
    let sampling = if record {
        Sampling::EveryStep
    } else {
        Sampling::Uniform { interval }
    };
    let started = Instant::now();
    let solution = drive::solve(
        &system,
        &command,
        end,
        options,
        &sampling,
        &mut |t: f64, x: &[f64]| {
            if record {
                history.push((t, x.try_into().unwrap()));
            } else {
                summary.add(&command, t, x);
            }
        },
    )
    .unwrap();
    (
        solution.statistics,
        started.elapsed().as_secs_f64(),
        history,
    )
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    let index = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[index]
}

/// Central-difference Jacobian of `system` at (t, x).
fn jacobian<S: OdeSystem>(system: &S, t: f64, x: &State) -> DMatrix<f64> {
    // Perturbation scales: a relative 1e-7 of the state or of a typical magnitude.
    let typical = [
        1.0, 1.0, 1.0, 1e-6, 1e-4, 1e-6, 1e-4, 1e-6, 1e-4, 1e-6, 1e-4, 1.0, 1.0, 1.0,
    ];
    let mut j = DMatrix::zeros(STATE_COUNT, STATE_COUNT);
    let (mut plus, mut minus) = ([0.0; STATE_COUNT], [0.0; STATE_COUNT]);
    for k in 0..STATE_COUNT {
        let h = 1e-7 * x[k].abs().max(typical[k]);
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += h;
        xm[k] -= h;
        system.rhs(t, &xp, &mut plus);
        system.rhs(t, &xm, &mut minus);
        for i in 0..STATE_COUNT {
            j[(i, k)] = (plus[i] - minus[i]) / (xp[k] - xm[k]);
        }
    }
    j
}

/// Parlett–Reinsch balancing: a diagonal similarity (powers of two) that evens out row and
/// column norms, so that the unbalanced QR of nalgebra's Schur gets accurate eigenvalues
/// from a matrix whose entries span 15 orders of magnitude.
fn balance(mut a: DMatrix<f64>) -> DMatrix<f64> {
    // Numerical Recipes' `balanc` with radix 2.
    let n = a.nrows();
    loop {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in (0..n).filter(|&j| j != i) {
                c += a[(j, i)].abs();
                r += a[(i, j)].abs();
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > r * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            return a;
        }
    }
}

fn eigenvalues(j: &DMatrix<f64>) -> Vec<Complex<f64>> {
    balance(j.clone())
        .complex_eigenvalues()
        .iter()
        .copied()
        .collect()
}

/// Dormand–Prince 5's stability function.
fn dopri_r(z: Complex<f64>) -> f64 {
    let mut term = Complex::new(1.0, 0.0);
    let mut sum = term;
    for k in 1..=5 {
        term = term * z / k as f64;
        sum += term;
    }
    // z^6/600 (the sixth-order term of the 7-stage FSAL tableau).
    sum += term * z / 6.0 * (720.0 / 600.0);
    sum.norm()
}

/// The largest step for which every eigenvalue with |λ| > `fast` is inside the stability
/// region (scanned in 0.5 % increments from 1e-6 s).
fn stability_limit(eigen: &[Complex<f64>], fast: f64) -> f64 {
    let fast_modes: Vec<_> = eigen.iter().filter(|l| l.norm() > fast).collect();
    let mut h = 1e-6;
    while h < 1.0 {
        let next = h * 1.005;
        if fast_modes.iter().any(|l| dopri_r(**l * next) > 1.0 + 1e-12) {
            return h;
        }
        h = next;
    }
    h
}

/// Participation factors of the mode at `lambda` (|v_i·w_i| normalised; unit-free), from
/// a few steps of complex inverse iteration for the right (v) and left (w) eigenvectors.
fn participation(j: &DMatrix<f64>, lambda: Complex<f64>) -> Vec<f64> {
    let n = j.nrows();
    let shift = lambda * Complex::new(1.0 + 1e-9, 1e-9);
    let a: DMatrix<Complex<f64>> = j.map(|x| Complex::new(x, 0.0));
    let shifted = &a - DMatrix::from_diagonal_element(n, n, shift);
    let shifted_t = a.transpose() - DMatrix::from_diagonal_element(n, n, shift);
    let lu = shifted.lu();
    let lu_t = shifted_t.lu();
    let mut v = DVector::from_fn(n, |i, _| Complex::new(1.0 + i as f64 * 0.1, 0.3));
    let mut w = v.clone();
    for _ in 0..4 {
        v = lu.solve(&v).expect("singular");
        v /= Complex::new(v.norm(), 0.0);
        w = lu_t.solve(&w).expect("singular");
        w /= Complex::new(w.norm(), 0.0);
    }
    let p: Vec<f64> = (0..n).map(|i| (v[i] * w[i]).norm()).collect();
    let total: f64 = p.iter().sum();
    p.iter().map(|x| x / total).collect()
}

fn describe_mode(j: &DMatrix<f64>, lambda: Complex<f64>) -> String {
    let p = participation(j, lambda);
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|a, b| p[*b].total_cmp(&p[*a]));
    order
        .iter()
        .take(3)
        .map(|&i| format!("{} {:.0}%", STATE_NAMES[i], 100.0 * p[i]))
        .collect::<Vec<_>>()
        .join(", ")
}

fn main() {
    let defaults = EmaParameters::default();
    let options = drive::adaptive_options(&SimulationOptions::default());

    // 1. Step-size history.
    let (stats, _, history) = run(&defaults, &options, true);
    let (command, _, _) = drive::scenario_setup(Scenario::Profile).unwrap();
    let breakpoints = command.breakpoints();
    let is_breakpoint = |t: f64| breakpoints.binary_search_by(|b| b.total_cmp(&t)).is_ok();
    let mut steps = Vec::new(); // (t_start, h, state at start) for free (not landing) steps
    let mut landing = 0usize;
    let mut at_max = 0usize;
    for w in history.windows(2) {
        let h = w[1].0 - w[0].0;
        if is_breakpoint(w[1].0) {
            landing += 1;
        } else {
            steps.push((w[0].0, h, w[0].1));
            if h >= options.max_step * (1.0 - 1e-9) {
                at_max += 1;
            }
        }
    }
    let mut sizes: Vec<f64> = steps.iter().map(|s| s.1).collect();
    sizes.sort_by(f64::total_cmp);
    println!("== 1. default profile run: {stats:?}");
    println!(
        "accepted {} = {} free + {} landing on a breakpoint; rejected/accepted = {:.1} %; \
         free steps at max_step: {at_max}",
        history.len() - 1,
        steps.len(),
        landing,
        100.0 * stats.rejected_steps as f64 / stats.accepted_steps as f64
    );
    println!(
        "free step sizes: min {:.3e}  p5 {:.3e}  p25 {:.3e}  median {:.3e}  p75 {:.3e}  p95 {:.3e}  max {:.3e}  mean {:.3e} s",
        sizes[0],
        percentile(&sizes, 0.05),
        percentile(&sizes, 0.25),
        percentile(&sizes, 0.5),
        percentile(&sizes, 0.75),
        percentile(&sizes, 0.95),
        sizes[sizes.len() - 1],
        40.0 / (history.len() - 1) as f64
    );
    // Step size over time, per second of the profile: median of the free steps.
    print!("median free step per 4 s window (µs):");
    for window in 0..10 {
        let mut w: Vec<f64> = steps
            .iter()
            .filter(|s| s.0 >= 4.0 * window as f64 && s.0 < 4.0 * (window + 1) as f64)
            .map(|s| s.1)
            .collect();
        w.sort_by(f64::total_cmp);
        if !w.is_empty() {
            print!(" {:.0}", 1e6 * percentile(&w, 0.5));
        }
    }
    println!();

    // 2. Tolerance sweep.
    println!("\n== 2. tolerance sweep (atol = 1e-3·rtol, as the defaults 1e-6/1e-9)");
    println!("rtol      accepted  rejected  rhs evals   wall ms");
    for rtol in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
        let o = AdaptiveOptions {
            relative_tolerance: rtol,
            absolute_tolerance: 1e-3 * rtol,
            ..options.clone()
        };
        let (s, wall, _) = run(&defaults, &o, false);
        println!(
            "{rtol:<8.0e}  {:>8}  {:>8}  {:>9}  {:>8.1}",
            s.accepted_steps,
            s.rejected_steps,
            s.rhs_evaluations,
            1e3 * wall
        );
    }
    for max_step in [f64::INFINITY, 1e-2] {
        let o = AdaptiveOptions {
            max_step,
            ..options.clone()
        };
        let (s, wall, _) = run(&defaults, &o, false);
        println!(
            "default tolerances, max_step {max_step:e}: {s:?}, {:.1} ms",
            1e3 * wall
        );
    }

    // 3. Eigenvalues along the trajectory vs the step taken.
    println!("\n== 3. eigenvalues along the trajectory (every 100th free step)");
    let actuator = Actuator::new(&defaults, command.clone()).unwrap();
    let mut ratios = Vec::new();
    let mut radii = Vec::new();
    let mut limits = Vec::new();
    for (t, h, x) in steps.iter().step_by(100) {
        let j = jacobian(&actuator, *t, x);
        let eigen = eigenvalues(&j);
        let limit = stability_limit(&eigen, 50.0);
        let radius = eigen.iter().map(|l| l.norm()).fold(0.0, f64::max);
        ratios.push(h / limit);
        radii.push(radius);
        limits.push(limit);
    }
    // The spectrum at chosen moments: moving (5, 10, 15 s), dwelling at +75 mm (7 s) and at 0
    // (39 s), and around the load reversal where the surface passes 0 (13.1 s).
    for target in [1.2, 5.0, 7.0, 10.0, 13.1, 15.0, 39.0] {
        let Some((t, h, x)) = steps.iter().find(|s| s.0 >= target) else {
            continue;
        };
        let j = jacobian(&actuator, *t, x);
        let eigen = eigenvalues(&j);
        let limit = stability_limit(&eigen, 50.0);
        let mut fast: Vec<_> = eigen
            .iter()
            .copied()
            .filter(|l| l.norm() > 50.0 && l.im >= 0.0)
            .collect();
        fast.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        println!(
            "t = {t:.4} s, step taken {h:.3e} s, stability limit {limit:.3e} s, ratio {:.2}; \
             ωm = {:.4} rad/s, δ = {:.3e} m",
            h / limit,
            x[2],
            x[3] + defaults.travel_per_motor_radian() * x[1] - x[5]
        );
        for l in fast.iter().take(4) {
            println!(
                "   λ = {:>9.1} {:+9.1}i  |λ| = {:>7.0}  |R(h*λ)| = {:.3}  [{}]",
                l.re,
                l.im,
                l.norm(),
                dopri_r(*l * limit),
                describe_mode(&j, *l)
            );
        }
    }
    let sort = |v: &mut Vec<f64>| v.sort_by(f64::total_cmp);
    sort(&mut ratios);
    sort(&mut radii);
    sort(&mut limits);
    println!(
        "{} points: spectral radius median {:.0} 1/s (p5 {:.0}, p95 {:.0}); DOPRI5 stability \
         limit median {:.3e} s (p5 {:.3e}, p95 {:.3e}); step taken / limit: p5 {:.2}, p25 \
         {:.2}, median {:.2}, p75 {:.2}, p95 {:.2}",
        ratios.len(),
        percentile(&radii, 0.5),
        percentile(&radii, 0.05),
        percentile(&radii, 0.95),
        percentile(&limits, 0.5),
        percentile(&limits, 0.05),
        percentile(&limits, 0.95),
        percentile(&ratios, 0.05),
        percentile(&ratios, 0.25),
        percentile(&ratios, 0.5),
        percentile(&ratios, 0.75),
        percentile(&ratios, 0.95)
    );

    // 4. Model variants that move one suspected stiff part.
    println!("\n== 4. variants (default tolerances)");
    let variants: Vec<Variant> = vec![
        ("defaults", Box::new(|_p| {})),
        (
            "contact and nut-rod stiffness /100 (nut mode /10)",
            Box::new(|p| {
                p.prsm.contact_stiffness /= 100.0;
                p.structure.nut_rod_stiffness /= 100.0;
                p.prsm.contact_damping /= 10.0;
                p.structure.nut_rod_damping /= 10.0;
            }),
        ),
        (
            "nut mass x100 (nut mode /10)",
            Box::new(|p| p.structure.nut_mass *= 100.0),
        ),
        (
            "sign regularisation speed x10 (0.1 rad/s)",
            Box::new(|p| p.prsm.sign_regularization_speed *= 10.0),
        ),
        (
            "sign regularisation speed /10 (1e-3 rad/s)",
            Box::new(|p| p.prsm.sign_regularization_speed /= 10.0),
        ),
        (
            "current loop gains /4 (pole 2100 -> ~600 1/s)",
            Box::new(|p| {
                p.controller.current_kp /= 4.0;
                p.controller.current_ki /= 4.0;
            }),
        ),
        (
            "all of: nut mode /10, eps x10, current loop /4",
            Box::new(|p| {
                p.structure.nut_mass *= 100.0;
                p.prsm.sign_regularization_speed *= 10.0;
                p.controller.current_kp /= 4.0;
                p.controller.current_ki /= 4.0;
            }),
        ),
    ];
    for (name, apply) in variants {
        let mut p = defaults;
        apply(&mut p);
        let (s, wall, _) = run(&p, &options, false);
        println!(
            "{name:<50} accepted {:>7} rejected {:>6} evals {:>8}  {:>6.1} ms",
            s.accepted_steps,
            s.rejected_steps,
            s.rhs_evaluations,
            1e3 * wall
        );
    }

    // The step scenario, for comparison.
    let (command, end, interval) = drive::scenario_setup(Scenario::Step).unwrap();
    let system = MonolithicEma::new(&defaults, command.clone()).unwrap();
    let solution = drive::solve(
        &system,
        &command,
        end,
        &options,
        &Sampling::Uniform { interval },
        &mut |_t: f64, _x: &[f64]| {},
    )
    .unwrap();
    println!("\n== step scenario: {:?}", solution.statistics);
}

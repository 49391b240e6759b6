//! Tests of `ema_solver::linear` against closed-form results.

// Helpers outside #[test] functions build fixtures that cannot fail for valid literals.
#![allow(clippy::unwrap_used)]

use std::f64::consts::PI;
use std::time::Instant;

use ema_solver::linear::{
    EnergyKind, EnergyTerm, LinearError, LinearisationOptions, SignalKind, StateSpace,
    bandwidth_hz, bode, dc_gain, frequency_response, linearise, log_space, modal_analysis,
    stability_margins, static_gain,
};
use ema_solver::system::InputOutputSystem;
use faer::prelude::*;
use faer::{Mat, c64};

// ---------------------------------------------------------------------------------------------
// helpers

fn rel(x: f64, reference: f64) -> f64 {
    (x - reference).abs() / reference.abs()
}

fn names(prefix: &str, n: usize) -> Vec<String> {
    (0..n).map(|i| format!("{prefix}{i}")).collect()
}

fn mat(rows: &[&[f64]]) -> Mat<f64> {
    let ncols = rows.first().map_or(0, |r| r.len());
    Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j])
}

/// A single-input single-output model from its matrices, with generic names.
fn siso(a: &[&[f64]], b: &[f64], c: &[f64], d: f64) -> StateSpace {
    let n = a.len();
    StateSpace::new(
        mat(a),
        Mat::from_fn(n, 1, |i, _| b[i]),
        Mat::from_fn(1, n, |_, j| c[j]),
        Mat::from_fn(1, 1, |_, _| d),
        names("x", n),
        vec!["u".into()],
        vec!["y".into()],
    )
    .unwrap()
}

/// Deterministic pseudo-random numbers in [-0.5, 0.5) (no rand dependency needed).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }
}

// ---------------------------------------------------------------------------------------------
// the two-mass chain: ground –k1,c1– m1 –k2,c2– m2, force on m2

#[derive(Clone, Copy)]
struct Chain {
    m1: f64,
    m2: f64,
    k1: f64,
    k2: f64,
    c1: f64,
    c2: f64,
}

impl InputOutputSystem for Chain {
    fn state_count(&self) -> usize {
        4
    }
    fn input_count(&self) -> usize {
        1
    }
    fn output_count(&self) -> usize {
        2
    }
    fn state_labels(&self) -> Vec<String> {
        ["x1", "v1", "x2", "v2"].map(String::from).to_vec()
    }
    fn input_labels(&self) -> Vec<String> {
        vec!["force".into()]
    }
    fn output_labels(&self) -> Vec<String> {
        vec!["x1".into(), "x2".into()]
    }
    fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (x1, v1, x2, v2) = (x[0], x[1], x[2], x[3]);
        let f1 = self.k1 * x1 + self.c1 * v1;
        let f2 = self.k2 * (x2 - x1) + self.c2 * (v2 - v1);
        dx[0] = v1;
        dx[1] = (f2 - f1) / self.m1;
        dx[2] = v2;
        dx[3] = (u[0] - f2) / self.m2;
    }
    fn outputs(&self, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
        y[1] = x[2];
    }
}

impl Chain {
    fn undamped(m1: f64, m2: f64, k1: f64, k2: f64) -> Self {
        Self {
            m1,
            m2,
            k1,
            k2,
            c1: 0.0,
            c2: 0.0,
        }
    }

    /// ω² from det(K − ω² M) = (k1 + k2 − m1 ω²)(k2 − m2 ω²) − k2² = 0, i.e.
    /// m1 m2 ω⁴ − (m1 k2 + m2 (k1 + k2)) ω² + k1 k2 = 0, solved without cancellation.
    fn omega_squared(&self) -> (f64, f64) {
        let a = self.m1 * self.m2;
        let b = -(self.m1 * self.k2 + self.m2 * (self.k1 + self.k2));
        let c = self.k1 * self.k2;
        let q = -0.5 * (b - (b * b - 4.0 * a * c).sqrt());
        let (r1, r2) = (c / q, q / a);
        (r1.min(r2), r1.max(r2))
    }

    fn energy_terms() -> Vec<EnergyTerm> {
        vec![
            EnergyTerm::kinetic("nut", 0.0, 1), // coefficient set below
            EnergyTerm::kinetic("surface", 0.0, 3),
            EnergyTerm::strain("anchorage", 0.0, vec![(0, 1.0)]),
            EnergyTerm::strain("link", 0.0, vec![(2, 1.0), (0, -1.0)]),
        ]
    }

    fn energy(&self) -> Vec<EnergyTerm> {
        let mut terms = Self::energy_terms();
        for (term, c) in terms.iter_mut().zip([self.m1, self.m2, self.k1, self.k2]) {
            term.coefficient = c;
        }
        terms
    }
}

#[test]
fn two_mass_chain_undamped_frequencies_match_the_closed_form() {
    let chain = Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4);
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let modal = modal_analysis(&ss, &chain.energy()).unwrap();
    assert!(modal.real_poles.is_empty(), "{:?}", modal.real_poles);
    assert_eq!(modal.modes.len(), 2);
    let (w1, w2) = chain.omega_squared();
    for (mode, w_sq) in modal.modes.iter().zip([w1, w2]) {
        let f = w_sq.sqrt() / (2.0 * PI);
        let error = rel(mode.freq_hz, f);
        println!(
            "undamped chain: {:.9} Hz vs closed form {:.9} Hz, rel {:.1e}",
            mode.freq_hz, f, error
        );
        assert!(error < 1e-9, "{} vs {f}: {error:e}", mode.freq_hz);
        assert!(mode.damping_ratio.abs() < 1e-9);
        assert!(rel(mode.damped_freq_hz, f) < 1e-9);
    }
}

#[test]
fn two_mass_chain_with_light_damping_satisfies_the_characteristic_equation() {
    let chain = Chain {
        c1: 8.0,
        c2: 3.0,
        ..Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4)
    };
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let modal = modal_analysis(&ss, &[]).unwrap();
    assert_eq!(modal.modes.len(), 2);
    let (w1, w2) = chain.omega_squared();
    for (mode, w_sq) in modal.modes.iter().zip([w1, w2]) {
        let l = mode.eigenvalue;
        // det(λ² M + λ C + K) for the chain, each term scaled by its own size.
        let p11 = l * l * chain.m1 + l * (chain.c1 + chain.c2) + (chain.k1 + chain.k2);
        let p22 = l * l * chain.m2 + l * chain.c2 + chain.k2;
        let p12 = l * chain.c2 + chain.k2;
        let det = p11 * p22 - p12 * p12;
        let size = p11.norm() * p22.norm() + p12.norm_sqr();
        let residual = det.norm() / size;
        println!(
            "damped chain: λ = {:.6} {:+.6}j, ζ = {:.5}, residual {residual:.1e}",
            l.re, l.im, mode.damping_ratio
        );
        assert!(residual < 1e-12, "{residual:e}");
        assert!(mode.damping_ratio > 1e-4 && mode.damping_ratio < 0.05);
        // Light damping barely moves the natural frequency.
        assert!(rel(mode.freq_hz, w_sq.sqrt() / (2.0 * PI)) < 1e-3);
        assert!(
            (mode.damped_freq_hz
                - mode.freq_hz * (1.0 - mode.damping_ratio * mode.damping_ratio).sqrt())
            .abs()
                < 1e-9 * mode.freq_hz
        );
    }
}

#[test]
fn participation_of_a_heavy_outer_mass() {
    // m2 ≫ m1: the first mode is the surface bouncing on the two springs in series.
    let chain = Chain::undamped(1.0, 1000.0, 1.0e4, 1.0e4);
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let modal = modal_analysis(&ss, &chain.energy()).unwrap();
    let (w1, _) = chain.omega_squared();
    for mode in &modal.modes {
        for kind in [EnergyKind::Kinetic, EnergyKind::Strain] {
            let sum: f64 = mode
                .participation
                .iter()
                .zip(&mode.participation_kinds)
                .filter(|(_, k)| **k == kind)
                .map(|((_, s), _)| s)
                .sum();
            assert!((sum - 1.0).abs() < 1e-12, "{kind:?} shares sum to {sum}");
        }
    }
    let first = &modal.modes[0];
    let surface = first.kinetic_share("surface").unwrap();
    println!(
        "heavy surface, first mode {:.4} Hz: participation {:?}",
        first.freq_hz, first.participation
    );
    assert!(surface > 0.95, "{surface}");

    // Closed form: from the first row of (K − ω² M) v = 0, x1/x2 = k2 / (k1 + k2 − m1 ω²);
    // velocities are proportional to positions in a mode, so the shares follow.
    let r = chain.k2 / (chain.k1 + chain.k2 - chain.m1 * w1);
    let kinetic_surface = chain.m2 / (chain.m2 + chain.m1 * r * r);
    let strain_anchorage = chain.k1 * r * r / (chain.k1 * r * r + chain.k2 * (1.0 - r) * (1.0 - r));
    assert!(rel(surface, kinetic_surface) < 1e-9);
    let anchorage = first.strain_share("anchorage").unwrap();
    assert!(
        rel(anchorage, strain_anchorage) < 1e-8,
        "{anchorage} vs {strain_anchorage}"
    );
    // The other mode is the light nut rattling between its springs.
    assert!(modal.modes[1].kinetic_share("nut").unwrap() > 0.95);
}

#[test]
fn badly_scaled_coordinates_change_nothing() {
    // The damped chain in coordinates x = T x̃ with T = diag(3e-7, 70, 1.1e-5, 9e3) (units of
    // micrometres next to kilo-units): A' = T⁻¹AT, B' = T⁻¹B, C' = CT. Entries of A' span
    // ~20 decades; eigenvalues, shares and transfer functions must not move.
    let chain = Chain {
        c1: 8.0,
        c2: 3.0,
        ..Chain::undamped(1.0, 1000.0, 1.0e4, 1.0e4)
    };
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let t = [3e-7, 70.0, 1.1e-5, 9e3];
    let scaled = StateSpace {
        a: Mat::from_fn(4, 4, |i, j| ss.a[(i, j)] * t[j] / t[i]),
        b: Mat::from_fn(4, 1, |i, j| ss.b[(i, j)] / t[i]),
        c: Mat::from_fn(2, 4, |i, j| ss.c[(i, j)] * t[j]),
        ..ss.clone()
    };
    let scaled_energy: Vec<EnergyTerm> = chain
        .energy()
        .into_iter()
        .map(|mut term| {
            for (k, w) in &mut term.combination {
                *w *= t[*k];
            }
            term
        })
        .collect();
    let reference = modal_analysis(&ss, &chain.energy()).unwrap();
    let modal = modal_analysis(&scaled, &scaled_energy).unwrap();
    for (m, r) in modal.modes.iter().zip(&reference.modes) {
        assert!((m.eigenvalue - r.eigenvalue).norm() < 1e-10 * r.eigenvalue.norm());
        for ((_, share), (_, share_ref)) in m.participation.iter().zip(&r.participation) {
            assert!((share - share_ref).abs() < 1e-9, "{share} vs {share_ref}");
        }
    }
    let grid = log_space(0.01, 1000.0, 300).unwrap();
    for output in 0..2 {
        let g = frequency_response(&scaled, 0, output, &grid).unwrap();
        let g_ref = frequency_response(&ss, 0, output, &grid).unwrap();
        let worst = g
            .iter()
            .zip(&g_ref)
            .map(|(x, y)| (x - y).norm() / y.norm())
            .fold(0.0, f64::max);
        println!("badly scaled chain, output {output}: worst relative difference {worst:.1e}");
        assert!(worst < 1e-10, "{worst:e}");
    }
}

#[test]
fn clamping_a_mass_leaves_the_other_on_its_spring() {
    let chain = Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4);
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let clamped = ss.restrict_states(&[2, 3]).unwrap();
    assert_eq!(clamped.state_names, vec!["x2", "v2"]);
    assert_eq!(clamped.a[(1, 0)], ss.a[(3, 2)]);
    assert_eq!(clamped.b[(1, 0)], ss.b[(3, 0)]);
    assert_eq!(clamped.c[(1, 0)], ss.c[(1, 2)]);
    let modal = modal_analysis(&clamped, &[]).unwrap();
    let f = (chain.k2 / chain.m2).sqrt() / (2.0 * PI);
    assert!(rel(modal.modes[0].freq_hz, f) < 1e-9);
    // The same by name.
    assert_eq!(ss.clamp_states(&["x1", "v1"]).unwrap(), clamped);
    assert_eq!(
        ss.restrict_states(&[0, 7]).unwrap_err(),
        LinearError::IndexOutOfRange {
            kind: SignalKind::State,
            index: 7,
            count: 4
        }
    );
    assert_eq!(
        ss.restrict_states(&[2, 2]).unwrap_err(),
        LinearError::DuplicateIndex {
            kind: SignalKind::State,
            index: 2
        }
    );
}

#[test]
fn inert_states_are_removed_and_nothing_else_changes() {
    // Chain (x1 v1 x2 v2) + a disabled integrator z (row of A and B zero, but it feeds v1 through
    // a gain that would matter if it moved) + a disabled filter w (reads x2, read by nothing).
    let chain = Chain {
        c1: 8.0,
        c2: 3.0,
        ..Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4)
    };
    let core = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    let n = 6;
    let a = Mat::from_fn(n, n, |i, j| match (i, j) {
        (i, j) if i < 4 && j < 4 => core.a[(i, j)],
        (1, 4) => 7.0,   // v1 depends on the integrator z
        (5, 2) => 40.0,  // the filter w reads x2 …
        (5, 5) => -40.0, // … with a pole at −40
        _ => 0.0,
    });
    let b = Mat::from_fn(n, 1, |i, _| if i < 4 { core.b[(i, 0)] } else { 0.0 });
    let c = Mat::from_fn(2, n, |i, j| if j < 4 { core.c[(i, j)] } else { 0.0 });
    let mut state_names = core.state_names.clone();
    state_names.extend(["z".to_owned(), "w".to_owned()]);
    let full = StateSpace::new(
        a,
        b,
        c,
        core.d.clone(),
        state_names,
        core.input_names.clone(),
        core.output_names.clone(),
    )
    .unwrap();

    let (reduced, kept) = full.remove_inert_states().unwrap();
    assert_eq!(kept, vec![0, 1, 2, 3]);
    assert_eq!(reduced, core);

    // The full model's spectrum is the reduced one plus 0 (z) and −40 (w).
    let modal = modal_analysis(&full, &[]).unwrap();
    let mut real: Vec<f64> = modal.real_poles.iter().map(|p| p.eigenvalue).collect();
    real.sort_by(f64::total_cmp);
    assert_eq!(real.len(), 2);
    assert!(
        (real[0] + 40.0).abs() < 1e-9 && real[1].abs() < 1e-9,
        "{real:?}"
    );

    // Transfer functions are unchanged.
    let grid = log_space(0.1, 1000.0, 50).unwrap();
    let g_full = frequency_response(&full, 0, 1, &grid).unwrap();
    let g_reduced = frequency_response(&reduced, 0, 1, &grid).unwrap();
    for (x, y) in g_full.iter().zip(&g_reduced) {
        assert!((x - y).norm() <= 1e-12 * y.norm(), "{x} vs {y}");
    }
}

#[test]
fn unknown_names_list_the_valid_ones() {
    let chain = Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4);
    let ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    assert_eq!(ss.input_index("force").unwrap(), 0);
    assert_eq!(ss.output_index("x2").unwrap(), 1);
    assert_eq!(ss.state_index("v2").unwrap(), 3);

    let err = ss.input_index("torque").unwrap_err();
    assert_eq!(
        err,
        LinearError::UnknownName {
            kind: SignalKind::Input,
            name: "torque".into(),
            valid: vec!["force".into()]
        }
    );
    assert_eq!(
        err.to_string(),
        "unknown input `torque`; valid inputs are: `force`"
    );
    let err = ss.output_index("x3").unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown output `x3`; valid outputs are: `x1`, `x2`"
    );
    let err = ss.clamp_states(&["theta"]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown state `theta`; valid states are: `x1`, `v1`, `x2`, `v2`"
    );
}

// ---------------------------------------------------------------------------------------------
// linearisation of a nonlinear system

/// A pendulum with a hardening (Duffing) spring, a torque input and a gust input acting
/// through cos θ; outputs: the horizontal bob position and a product output with feedthrough.
struct Pendulum;

const G_OVER_L: f64 = 19.62;
const LENGTH: f64 = 0.5;
const DAMPING: f64 = 0.3;
const BETA: f64 = 2.0;
const INERTIA: f64 = 0.25;

impl InputOutputSystem for Pendulum {
    fn state_count(&self) -> usize {
        2
    }
    fn input_count(&self) -> usize {
        2
    }
    fn output_count(&self) -> usize {
        2
    }
    fn state_labels(&self) -> Vec<String> {
        vec!["angle".into(), "speed".into()]
    }
    fn input_labels(&self) -> Vec<String> {
        vec!["torque".into(), "gust".into()]
    }
    fn output_labels(&self) -> Vec<String> {
        vec!["bob".into(), "power".into()]
    }
    fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (theta, omega) = (x[0], x[1]);
        dx[0] = omega;
        dx[1] = -G_OVER_L * theta.sin() - DAMPING * omega - BETA * theta.powi(3)
            + u[0] / INERTIA
            + u[1] * theta.cos();
    }
    fn outputs(&self, x: &[f64], u: &[f64], y: &mut [f64]) {
        y[0] = LENGTH * x[0].sin();
        y[1] = x[1] * u[0] + u[1] * u[1];
    }
}

impl Pendulum {
    /// The analytic Jacobians: the reference the central differences are checked against.
    fn jacobians(&self, x: &[f64], u: &[f64]) -> Option<StateSpace> {
        let (theta, omega) = (x[0], x[1]);
        Some(StateSpace {
            a: mat(&[
                &[0.0, 1.0],
                &[
                    -G_OVER_L * theta.cos() - 3.0 * BETA * theta * theta - u[1] * theta.sin(),
                    -DAMPING,
                ],
            ]),
            b: mat(&[&[0.0, 0.0], &[1.0 / INERTIA, theta.cos()]]),
            c: mat(&[&[LENGTH * theta.cos(), 0.0], &[0.0, u[0]]]),
            d: mat(&[&[0.0, 0.0], &[omega, 2.0 * u[1]]]),
            state_names: Vec::new(),
            input_names: Vec::new(),
            output_names: Vec::new(),
        })
    }
}

const X0: [f64; 2] = [0.7, 0.3];
const U0: [f64; 2] = [0.5, 0.2];

fn max_relative_error(numeric: &StateSpace, exact: &StateSpace) -> f64 {
    let mut worst: f64 = 0.0;
    for (m_num, m_exact) in [
        (&numeric.a, &exact.a),
        (&numeric.b, &exact.b),
        (&numeric.c, &exact.c),
        (&numeric.d, &exact.d),
    ] {
        for i in 0..m_exact.nrows() {
            for j in 0..m_exact.ncols() {
                let (x, e) = (m_num[(i, j)], m_exact[(i, j)]);
                worst = worst.max((x - e).abs() / e.abs().max(1.0));
            }
        }
    }
    worst
}

#[test]
fn central_differences_match_the_exact_jacobian() {
    let exact = Pendulum.jacobians(&X0, &U0).unwrap();

    let numeric = linearise(&Pendulum, &X0, &U0, &LinearisationOptions::default()).unwrap();
    let error = max_relative_error(&numeric, &exact);
    println!("central differences vs exact Jacobian: worst relative error {error:.2e}");
    assert!(error < 1e-7, "{error:e}");
    assert_eq!(numeric.input_names, vec!["torque", "gust"]);
}

#[test]
fn central_difference_error_scales_as_h_squared() {
    let exact = Pendulum.jacobians(&X0, &U0).unwrap();
    // A[1][0] = ∂(dω/dt)/∂θ, whose third θ-derivative is
    // f''' = (g/L) cos θ − 6β + u_gust sin θ: the leading error is f''' h² / 6.
    let theta = X0[0];
    let third = G_OVER_L * theta.cos() - 6.0 * BETA + U0[1] * theta.sin();
    let mut errors = Vec::new();
    let steps = [1e-2, 5e-3, 2.5e-3, 1.25e-3];
    for &h in &steps {
        // |θ| < 1 and the default scale is 1, so the step is exactly `relative_step`.
        let options = LinearisationOptions {
            relative_step: h,
            ..LinearisationOptions::default()
        };
        let numeric = linearise(&Pendulum, &X0, &U0, &options).unwrap();
        errors.push(numeric.a[(1, 0)] - exact.a[(1, 0)]);
    }
    for (k, pair) in errors.windows(2).enumerate() {
        let order = (pair[0] / pair[1]).log2();
        println!(
            "h = {:.2e}: error {:.3e}, h = {:.2e}: error {:.3e}, observed order {order:.4}",
            steps[k],
            pair[0],
            steps[k + 1],
            pair[1]
        );
        assert!((order - 2.0).abs() < 0.01, "order {order}");
    }
    // And the constant is the Taylor one.
    let constant = errors[3] / (steps[3] * steps[3]);
    assert!(
        rel(constant, third / 6.0) < 1e-3,
        "{constant} vs {}",
        third / 6.0
    );
}

#[test]
fn per_state_scales_give_each_state_its_own_step() {
    /// dx/dt = u·(x/1e-6)² (micrometre state), dF/dt = (F/1e4)³ (kilonewton state).
    struct Mixed;
    impl InputOutputSystem for Mixed {
        fn state_count(&self) -> usize {
            2
        }
        fn input_count(&self) -> usize {
            1
        }
        fn output_count(&self) -> usize {
            1
        }
        fn state_labels(&self) -> Vec<String> {
            vec!["gap".into(), "force".into()]
        }
        fn input_labels(&self) -> Vec<String> {
            vec!["u".into()]
        }
        fn output_labels(&self) -> Vec<String> {
            vec!["y".into()]
        }
        fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
            dx[0] = (1.0 + u[0]) * (x[0] / 1e-6).powi(3);
            dx[1] = (x[1] / 1e4).powi(3);
        }
        fn outputs(&self, x: &[f64], _u: &[f64], y: &mut [f64]) {
            y[0] = x[0];
        }
    }
    // Operating point: gap 2 µm, force 0. Exact: ∂ẋ/∂x = 3 (x/1e-6)² / 1e-6 = 1.2e7,
    // ∂Ḟ/∂F = 0 at F = 0.
    let x0 = [2e-6, 0.0];
    let scaled = LinearisationOptions {
        state_scales: Some(vec![1e-6, 1e4]),
        ..LinearisationOptions::default()
    };
    let good = linearise(&Mixed, &x0, &[0.0], &scaled).unwrap();
    assert!(rel(good.a[(0, 0)], 1.2e7) < 1e-9, "{}", good.a[(0, 0)]);
    assert!(good.a[(1, 1)].abs() < 1e-12);
    // Without scales the gap's step is 6e-6 m ≫ 2 µm: badly wrong, which is why scales exist.
    let unscaled = linearise(&Mixed, &x0, &[0.0], &LinearisationOptions::default()).unwrap();
    assert!(rel(unscaled.a[(0, 0)], 1.2e7) > 1.0);
    // Wrong-length scales are an error naming the problem.
    let bad = LinearisationOptions {
        state_scales: Some(vec![1.0]),
        ..LinearisationOptions::default()
    };
    let err = linearise(&Mixed, &x0, &[0.0], &bad).unwrap_err();
    assert!(matches!(err, LinearError::InvalidOptions { .. }), "{err}");
    let err = linearise(&Mixed, &[0.0], &[0.0], &scaled).unwrap_err();
    assert!(matches!(
        err,
        LinearError::DimensionMismatch {
            expected: 2,
            found: 1,
            ..
        }
    ));
    let err = linearise(&Mixed, &[f64::NAN, 0.0], &[0.0], &scaled).unwrap_err();
    assert!(err.to_string().contains("`gap`"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// frequency response

#[test]
fn first_order_lag_magnitude_phase_and_bandwidth() {
    let tau = 0.05;
    let ss = siso(&[&[-1.0 / tau]], &[1.0 / tau], &[1.0], 0.0);
    let grid = log_space(0.01, 1.0e4, 500).unwrap();
    let points = bode(&ss, 0, 0, &grid).unwrap();
    let (mut worst_mag, mut worst_phase): (f64, f64) = (0.0, 0.0);
    for p in &points {
        let wt = 2.0 * PI * p.freq_hz * tau;
        let magnitude = 1.0 / (1.0 + wt * wt).sqrt();
        let phase = -wt.atan().to_degrees();
        worst_mag = worst_mag.max(rel(p.magnitude, magnitude));
        worst_phase = worst_phase.max((p.phase_deg - phase).abs());
        assert!((p.magnitude_db - 20.0 * magnitude.log10()).abs() < 1e-8);
    }
    println!("first order: worst magnitude rel {worst_mag:.1e}, phase {worst_phase:.1e} deg");
    assert!(worst_mag < 1e-10, "{worst_mag:e}");
    assert!(worst_phase < 1e-9, "{worst_phase:e}");

    let bandwidth = bandwidth_hz(&ss, 0, 0, 0.01, 1.0e4).unwrap().unwrap();
    let expected = 1.0 / (2.0 * PI * tau);
    println!(
        "first order: bandwidth {bandwidth:.12} Hz vs {expected:.12} Hz, rel {:.1e}",
        rel(bandwidth, expected)
    );
    assert!(rel(bandwidth, expected) < 1e-6);
    // Out of range: None.
    assert_eq!(bandwidth_hz(&ss, 0, 0, 0.01, 1.0).unwrap(), None);
    assert_eq!(bandwidth_hz(&ss, 0, 0, 100.0, 1000.0).unwrap(), None);
}

#[test]
fn bandwidth_of_an_integrator_is_relative_to_the_lowest_frequency() {
    // 1/s: A is singular, so the reference is |G(f_min)| and |G| halves in power at √2·f_min.
    let ss = siso(&[&[0.0]], &[1.0], &[1.0], 0.0);
    let bandwidth = bandwidth_hz(&ss, 0, 0, 0.1, 10.0).unwrap().unwrap();
    assert!(rel(bandwidth, 0.1 * 2f64.sqrt()) < 1e-9, "{bandwidth}");
    assert!(matches!(
        dc_gain(&ss, 0, 0),
        Err(LinearError::SingularMatrix { .. })
    ));
    assert!(matches!(
        frequency_response(&ss, 0, 0, &[1.0, 0.0]),
        Err(LinearError::SingularMatrix { .. })
    ));
}

#[test]
fn second_order_response_and_resonant_peak() {
    let (fn_hz, zeta) = (10.0, 0.2);
    let w = 2.0 * PI * fn_hz;
    let ss = siso(
        &[&[0.0, 1.0], &[-w * w, -2.0 * zeta * w]],
        &[0.0, w * w],
        &[1.0, 0.0],
        0.0,
    );
    let grid = log_space(0.01, 1.0e4, 600).unwrap();
    let points = bode(&ss, 0, 0, &grid).unwrap();
    let (mut worst_mag, mut worst_phase): (f64, f64) = (0.0, 0.0);
    for p in &points {
        let r = p.freq_hz / fn_hz;
        let magnitude = 1.0 / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
        let phase = -(2.0 * zeta * r).atan2(1.0 - r * r).to_degrees();
        worst_mag = worst_mag.max(rel(p.magnitude, magnitude));
        worst_phase = worst_phase.max((p.phase_deg - phase).abs());
    }
    println!("second order: worst magnitude rel {worst_mag:.1e}, phase {worst_phase:.1e} deg");
    assert!(worst_mag < 1e-10 && worst_phase < 1e-9);

    // Peak at fn √(1 − 2ζ²) with height 1 / (2ζ √(1 − ζ²)).
    let f_peak = fn_hz * (1.0 - 2.0 * zeta * zeta).sqrt();
    let around = frequency_response(&ss, 0, 0, &[f_peak * 0.999, f_peak, f_peak * 1.001]).unwrap();
    let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    assert!(rel(around[1].norm(), peak) < 1e-10);
    assert!(around[0].norm() < around[1].norm() && around[2].norm() < around[1].norm());
    // Golden-section search for the maximum agrees with the formula.
    let magnitude = |f: f64| frequency_response(&ss, 0, 0, &[f]).unwrap()[0].norm();
    let (mut lo, mut hi) = (5.0, 15.0);
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let (m1, m2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        if magnitude(m1) > magnitude(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let found = 0.5 * (lo + hi);
    println!("second order: peak at {found:.8} Hz, formula {f_peak:.8} Hz");
    assert!(rel(found, f_peak) < 1e-6);
}

#[test]
fn third_order_lag_phase_unwraps_through_minus_180() {
    // 1/(τs + 1)³ as a cascade of three lags: the phase −3·atan(ωτ) runs from 0 to −270°.
    let a = 1.0 / 0.01;
    let ss = siso(
        &[&[-a, 0.0, 0.0], &[a, -a, 0.0], &[0.0, a, -a]],
        &[a, 0.0, 0.0],
        &[0.0, 0.0, 1.0],
        0.0,
    );
    let grid = log_space(0.01, 1.0e5, 400).unwrap();
    let points = bode(&ss, 0, 0, &grid).unwrap();
    for pair in points.windows(2) {
        assert!(pair[1].phase_deg < pair[0].phase_deg, "{pair:?}");
    }
    let mut worst: f64 = 0.0;
    for p in &points {
        let expected = -3.0 * (2.0 * PI * p.freq_hz / a).atan().to_degrees();
        worst = worst.max((p.phase_deg - expected).abs());
    }
    let last = points.last().unwrap().phase_deg;
    println!("third order: last phase {last:.6} deg, worst phase error {worst:.1e} deg");
    assert!(worst < 1e-9);
    assert!(last < -269.0 && last > -270.0, "{last}");
    assert!(points.iter().any(|p| p.phase_deg < -180.0));
}

#[test]
fn dc_gain_matches_the_static_gain() {
    // A damped chain with feedthrough, both outputs.
    let chain = Chain {
        c1: 8.0,
        c2: 3.0,
        ..Chain::undamped(2.0, 5.0, 3.0e4, 1.0e4)
    };
    let mut ss = linearise(&chain, &[0.0; 4], &[0.0], &LinearisationOptions::default()).unwrap();
    ss.d[(1, 0)] = 2.5e-5;
    let gain = static_gain(&ss).unwrap();
    // −C A⁻¹ B + D directly with faer's real LU.
    let x = ss.a.partial_piv_lu().solve(&ss.b);
    let direct = &ss.d - &ss.c * &x;
    for output in 0..2 {
        let g = frequency_response(&ss, 0, output, &[1e-6]).unwrap()[0];
        let g0 = dc_gain(&ss, 0, output).unwrap();
        println!(
            "output {output}: G(j2π·1e-6) = {:.12e} {:+.3e}j, static {:.12e}",
            g.re, g.im, g0
        );
        assert_eq!(g0, gain[(output, 0)]);
        assert!(rel(g0, direct[(output, 0)]) < 1e-12);
        assert!(rel(g.re, g0) < 1e-9);
        assert!(g.im.abs() < 1e-6 * g0.abs());
    }
    // Static compliance of the springs in series, as a sanity check of the model itself.
    assert!(rel(gain[(0, 0)], 1.0 / chain.k1) < 1e-9);
}

#[test]
fn hessenberg_path_agrees_with_direct_complex_lu() {
    // 14 states: seven lightly damped oscillators (1 … 100 rad/s, ζ = 0.02) mixed by a random
    // well-conditioned similarity, with random B (2 inputs), C (3 outputs) and D.
    let n = 14;
    let mut rng = Lcg(20240611);
    let mut j = Mat::<f64>::zeros(n, n);
    for k in 0..7 {
        let w = 10f64.powf(2.0 * k as f64 / 6.0);
        let zeta = 0.02;
        let (r, c) = (2 * k, 2 * k + 1);
        j[(r, c)] = 1.0;
        j[(c, r)] = -w * w;
        j[(c, c)] = -2.0 * zeta * w;
    }
    let t = Mat::from_fn(n, n, |r, c| {
        let identity = if r == c { 1.0 } else { 0.0 };
        identity + 0.4 * rng.next()
    });
    let a = t.partial_piv_lu().solve(&(&j * &t));
    let b = Mat::from_fn(n, 2, |_, _| rng.next());
    let c = Mat::from_fn(3, n, |_, _| rng.next());
    let d = Mat::from_fn(3, 2, |_, _| rng.next());
    let ss = StateSpace::new(
        a.clone(),
        b.clone(),
        c.clone(),
        d.clone(),
        names("x", n),
        names("u", 2),
        names("y", 3),
    )
    .unwrap();
    let modal = modal_analysis(&ss, &[]).unwrap();
    assert_eq!(modal.modes.len(), 7);
    assert!(modal.modes.iter().all(|m| m.damping_ratio > 0.0));

    let grid = log_space(0.01, 100.0, 1000).unwrap();
    let mut worst: f64 = 0.0;
    let mut hessenberg_time = 0.0;
    let mut lu_time = 0.0;
    for input in 0..2 {
        for output in 0..3 {
            let start = Instant::now();
            let fast = frequency_response(&ss, input, output, &grid).unwrap();
            hessenberg_time += start.elapsed().as_secs_f64();
            let start = Instant::now();
            for (f, g_fast) in grid.iter().zip(&fast) {
                let s = c64::new(0.0, 2.0 * PI * f);
                let m = Mat::from_fn(n, n, |r, k| {
                    let entry = c64::new(-a[(r, k)], 0.0);
                    if r == k { entry + s } else { entry }
                });
                let rhs = Col::from_fn(n, |r| c64::new(b[(r, input)], 0.0));
                let x: Col<c64> = m.partial_piv_lu().solve(&rhs);
                let mut g = c64::new(d[(output, input)], 0.0);
                for r in 0..n {
                    g += x[r] * c[(output, r)];
                }
                worst = worst.max((g_fast - g).norm() / g.norm());
            }
            lu_time += start.elapsed().as_secs_f64();
        }
    }
    println!(
        "14 states, 6 channels × 1000 frequencies: worst relative difference {worst:.1e}; \
         Hessenberg {:.2} ms, complex LU per frequency {:.2} ms",
        hessenberg_time * 1e3,
        lu_time * 1e3
    );
    assert!(worst < 1e-10, "{worst:e}");
}

// ---------------------------------------------------------------------------------------------
// stability margins

/// L(s) = K / (s (s + 1) (s + 2)) in controllable canonical form.
fn type_one_loop(k: f64) -> StateSpace {
    siso(
        &[&[0.0, 1.0, 0.0], &[0.0, 0.0, 1.0], &[0.0, -2.0, -3.0]],
        &[0.0, 0.0, 1.0],
        &[k, 0.0, 0.0],
        0.0,
    )
}

/// Gain crossover of K / (s (s+1) (s+2)) by bisection on ω²(ω²+1)(ω²+4) = K².
fn gain_crossover_rad_s(k: f64) -> f64 {
    let h = |w: f64| w * w * (w * w + 1.0) * (w * w + 4.0) - k * k;
    let (mut lo, mut hi) = (1e-6, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if h(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn margins_of_k_over_s_s_plus_1_s_plus_2() {
    for k in [2.0, 10.0] {
        let margins = stability_margins(&type_one_loop(k), 0, 0, 1e-3, 100.0).unwrap();
        // Phase crossover: atan ω + atan(ω/2) = 90° ⇒ ω² = 2; there |L| = K/6.
        let f_pc = 2f64.sqrt() / (2.0 * PI);
        let gm = 20.0 * (6.0 / k).log10();
        let w_gc = gain_crossover_rad_s(k);
        let pm = 90.0 - w_gc.atan().to_degrees() - (w_gc / 2.0).atan().to_degrees();
        println!("K = {k}: {margins:?}; expected GM {gm:.9} dB at {f_pc:.9} Hz, PM {pm:.9}°");
        assert!(rel(margins.phase_crossover_hz.unwrap(), f_pc) < 1e-9);
        assert!((margins.gain_margin_db.unwrap() - gm).abs() < 1e-9);
        assert!(rel(margins.crossover_hz.unwrap(), w_gc / (2.0 * PI)) < 1e-9);
        assert!((margins.phase_margin_deg.unwrap() - pm).abs() < 1e-8);
    }
}

#[test]
fn several_crossings_report_the_smallest_margins() {
    // L(s) = K/s · w0²/(s² + 2ζ w0 s + w0²), K = 1 rad/s, w0 = 10 rad/s, ζ = 0.002: |L| crosses
    // 1 near 1 rad/s (PM ≈ 84°) and twice more on the resonance peak (|L(j w0)| = 25), where
    // the phase sweeps through −180° within one grid step.
    let (k, w0, zeta) = (1.0, 10.0, 0.002);
    let ss = siso(
        &[
            &[0.0, 0.0, 0.0],
            &[0.0, 0.0, 1.0],
            &[k * w0 * w0, -w0 * w0, -2.0 * zeta * w0],
        ],
        &[1.0, 0.0, 0.0],
        &[0.0, 1.0, 0.0],
        0.0,
    );
    let margins = stability_margins(&ss, 0, 0, 1e-3, 1e3).unwrap();

    // Independent reference from the formula: |L| and the continuous phase
    // −90° − atan2(2ζ w0 ω, w0² − ω²), crossings found on a fine grid and bisected.
    let log_mag = |w: f64| {
        (k / w).ln() + 2.0 * w0.ln()
            - 0.5 * ((w0 * w0 - w * w).powi(2) + (2.0 * zeta * w0 * w).powi(2)).ln()
    };
    let phase = |w: f64| -90.0 - (2.0 * zeta * w0 * w).atan2(w0 * w0 - w * w).to_degrees();
    let mut crossings = Vec::new();
    let grid: Vec<f64> = (0..=200_000)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 200_000.0))
        .collect();
    for pair in grid.windows(2) {
        if (log_mag(pair[0]) > 0.0) != (log_mag(pair[1]) > 0.0) {
            let (mut lo, mut hi) = (pair[0], pair[1]);
            let up = log_mag(lo) > 0.0;
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (log_mag(mid) > 0.0) == up {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            crossings.push(0.5 * (lo + hi));
        }
    }
    assert_eq!(crossings.len(), 3, "{crossings:?}");
    let pms: Vec<f64> = crossings.iter().map(|&w| 180.0 + phase(w)).collect();
    let (w_best, pm_best) = crossings
        .iter()
        .zip(&pms)
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(w, pm)| (*w, *pm))
        .unwrap();
    println!("three gain crossovers at {crossings:?} rad/s with PM {pms:?}°; got {margins:?}");
    assert!((margins.phase_margin_deg.unwrap() - pm_best).abs() < 1e-6);
    assert!(rel(margins.crossover_hz.unwrap(), w_best / (2.0 * PI)) < 1e-9);
    // One phase crossover, at w0, where |L| = K / (2 ζ w0).
    assert!(rel(margins.phase_crossover_hz.unwrap(), w0 / (2.0 * PI)) < 1e-9);
    let gm = -20.0 * (k / (2.0 * zeta * w0)).log10();
    assert!((margins.gain_margin_db.unwrap() - gm).abs() < 1e-8);
}

#[test]
fn a_double_resonance_within_one_grid_step_is_resolved() {
    // L(s) = K/s · (w0²/(s² + 2ζ w0 s + w0²))², ζ = 0.0005: the phase falls by 360° within about
    // 0.2 % of w0, less than one 1.2 % step of the search grid, so the grid alone cannot
    // unwrap it. The phase −90° − 2·atan2(2ζ w0 ω, w0² − ω²) reaches −180° once, where
    // atan2 = 45°, i.e. w0² − ω² = 2ζ w0 ω.
    let (k, w0, zeta) = (1.0, 10.0, 0.0005);
    let a = [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [k * w0 * w0, -w0 * w0, -2.0 * zeta * w0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, w0 * w0, 0.0, -w0 * w0, -2.0 * zeta * w0],
    ];
    let rows: Vec<&[f64]> = a.iter().map(|r| r.as_slice()).collect();
    let ss = siso(
        &rows,
        &[1.0, 0.0, 0.0, 0.0, 0.0],
        &[0.0, 0.0, 0.0, 1.0, 0.0],
        0.0,
    );
    let margins = stability_margins(&ss, 0, 0, 1e-2, 1e2).unwrap();
    let w_pc = -zeta * w0 + ((zeta * w0).powi(2) + w0 * w0).sqrt();
    let magnitude = |w: f64| {
        k / w
            * (w0 * w0 / ((w0 * w0 - w * w).powi(2) + (2.0 * zeta * w0 * w).powi(2)).sqrt()).powi(2)
    };
    let gm = -20.0 * magnitude(w_pc).log10();
    println!("double resonance: {margins:?}; expected GM {gm:.6} dB at {w_pc:.9} rad/s");
    assert!(rel(margins.phase_crossover_hz.unwrap(), w_pc / (2.0 * PI)) < 1e-9);
    assert!((margins.gain_margin_db.unwrap() - gm).abs() < 1e-6);
}

#[test]
fn a_loop_without_phase_crossover_has_no_gain_margin() {
    // L(s) = 4 / (s (s + 1)): the phase tends to −180° but never reaches it.
    let ss = siso(&[&[0.0, 1.0], &[0.0, -1.0]], &[0.0, 1.0], &[4.0, 0.0], 0.0);
    let margins = stability_margins(&ss, 0, 0, 1e-3, 1e3).unwrap();
    assert_eq!(margins.gain_margin_db, None);
    assert_eq!(margins.phase_crossover_hz, None);
    // |L| = 1 at ω² = (−1 + √65)/2; PM = 180 − 90 − atan ω.
    let w = ((-1.0 + 65f64.sqrt()) / 2.0).sqrt();
    let pm = 90.0 - w.atan().to_degrees();
    assert!((margins.phase_margin_deg.unwrap() - pm).abs() < 1e-8);
    // And a gain always below 1 has no gain crossover either.
    let small = siso(&[&[-1.0]], &[1.0], &[0.5], 0.0);
    assert_eq!(
        stability_margins(&small, 0, 0, 1e-3, 1e3).unwrap(),
        ema_solver::linear::StabilityMargins {
            gain_margin_db: None,
            phase_margin_deg: None,
            crossover_hz: None,
            phase_crossover_hz: None
        }
    );
}

#[test]
fn invalid_ranges_and_indices_are_errors() {
    let ss = type_one_loop(2.0);
    assert_eq!(
        stability_margins(&ss, 0, 0, 10.0, 1.0).unwrap_err(),
        LinearError::InvalidFrequencyRange {
            f_min: 10.0,
            f_max: 1.0
        }
    );
    assert_eq!(
        frequency_response(&ss, 1, 0, &[1.0]).unwrap_err(),
        LinearError::IndexOutOfRange {
            kind: SignalKind::Input,
            index: 1,
            count: 1
        }
    );
    assert!(matches!(
        bode(&ss, 0, 0, &[-1.0]),
        Err(LinearError::InvalidFrequency { .. })
    ));
    let mut broken = ss.clone();
    broken.a[(1, 1)] = f64::NAN;
    assert!(matches!(
        modal_analysis(&broken, &[]),
        Err(LinearError::NonFiniteMatrix {
            row: 1,
            column: 1,
            ..
        })
    ));
}

//! The structural blocks declared into small models: a single oscillator and the passive
//! chain of the spec (housing–anchorage to ground, nut, rod, surface, with the clearance
//! contact replaced by a linear spring and the motor clamped), integrated with a hand-written
//! RK4 (the solver crate's integrators are not used here). The chain's energy is computed from
//! the energy stores the model derives from its declaration.

// The helpers below are test code outside `#[test]` functions; a failed construction there is
// a test failure, so unwrap is what we want.
#![allow(clippy::unwrap_used)]

use approx::assert_relative_eq;
use ema_solver::model::{EnergyStore, Model, ModelBuilder, TranslationalNode};
use ema_solver::ports::TranslationalMotion;
use ema_structure::{
    AerodynamicConnections, AerodynamicLoad, Mass, SpringDamper, StructureParameters,
};
use proptest::prelude::*;

/// One classical fourth-order Runge–Kutta step of `dx/dt = f(x)`.
fn rk4_step(f: &dyn Fn(&[f64], &mut [f64]), x: &mut [f64], h: f64) {
    let n = x.len();
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut stage = vec![0.0; n];
    f(x, &mut k1);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * h * k1[i];
    }
    f(&stage, &mut k2);
    for i in 0..n {
        stage[i] = x[i] + 0.5 * h * k2[i];
    }
    f(&stage, &mut k3);
    for i in 0..n {
        stage[i] = x[i] + h * k3[i];
    }
    f(&stage, &mut k4);
    for i in 0..n {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// A mass on an undamped spring to ground.
struct Oscillator {
    model: Model,
}

impl Oscillator {
    fn new(mass: f64, stiffness: f64) -> Self {
        let mut m = ModelBuilder::new();
        let node = m.add("mass", Mass::new(mass, "m").unwrap(), ()).unwrap();
        let spring = SpringDamper::new(stiffness, 0.0, "k").unwrap();
        m.add("spring", spring, (node, TranslationalNode::GROUND))
            .unwrap();
        Self {
            model: m.build().unwrap(),
        }
    }

    fn rhs(&self, x: &[f64], dx: &mut [f64]) {
        self.model.derivatives(x, &[], dx);
    }
}

#[test]
fn oscillator_derivative_is_exact() {
    let (m, k) = (2.0, 800.0);
    let osc = Oscillator::new(m, k);
    for (x, v) in [(1e-3, 0.0), (-2e-3, 0.3), (0.0, -1.0)] {
        let mut dx = [0.0; 2];
        osc.rhs(&[x, v], &mut dx);
        assert_eq!(dx[0], v);
        assert_relative_eq!(dx[1], -k / m * x, max_relative = 1e-15);
    }
}

#[test]
fn oscillator_follows_the_cosine_over_one_period() {
    let (m, k, x0) = (2.0, 800.0, 1e-3);
    let osc = Oscillator::new(m, k);
    let omega = (k / m).sqrt(); // 20 rad/s
    let period = std::f64::consts::TAU / omega;
    let steps = 2000;
    let h = period / f64::from(steps);
    let mut state = [x0, 0.0];
    for step in 1..=steps {
        rk4_step(&|x, dx| osc.rhs(x, dx), &mut state, h);
        let t = f64::from(step) * h;
        assert!(
            (state[0] - x0 * (omega * t).cos()).abs() < 1e-9 * x0,
            "x at t = {t}"
        );
        assert!((state[1] + x0 * omega * (omega * t).sin()).abs() < 1e-9 * x0 * omega);
    }
    // Back to the start after one period.
    assert!((state[0] - x0).abs() < 1e-10 * x0);
}

/// The passive chain, state `[xh, vh, xn, vn, xr, vr, xs, vs]`.
struct Chain {
    model: Model,
    /// The dampers, for the dissipation: (damping, upstream and downstream velocity indices,
    /// `None` for the ground).
    dampers: Vec<(f64, Option<usize>, Option<usize>)>,
}

impl Chain {
    fn new(p: &StructureParameters) -> Self {
        Self::with_contact_damping(p, 8944.0)
    }

    fn with_contact_damping(p: &StructureParameters, contact_damping: f64) -> Self {
        let mut m = ModelBuilder::new();
        let mass = |kg: f64, key: &str| Mass::new(kg, key).unwrap();
        let housing = m.add("housing", mass(p.housing_mass, "h"), ()).unwrap();
        let nut = m.add("nut", mass(p.nut_mass, "n"), ()).unwrap();
        let rod = m.add("rod", mass(p.rod_mass, "r"), ()).unwrap();
        let surface = m.add("surface", mass(p.surface_mass(), "s"), ()).unwrap();
        let springs = [
            (
                "anchorage",
                p.anchorage_stiffness,
                p.anchorage_damping,
                housing,
                TranslationalNode::GROUND,
            ),
            ("contact", 1e8, contact_damping, housing, nut),
            ("nut_rod", p.nut_rod_stiffness, p.nut_rod_damping, nut, rod),
            (
                "transmission",
                p.transmission_stiffness,
                p.transmission_damping,
                rod,
                surface,
            ),
        ];
        let mut dampers = Vec::new();
        for (name, k, c, up, down) in springs {
            m.add(name, SpringDamper::new(k, c, name).unwrap(), (up, down))
                .unwrap();
            let index = |node: TranslationalNode| node.velocity_state().map(|s| s.index());
            dampers.push((c, index(up), index(down)));
        }
        let external_force = m.input("external_force");
        let aero = AerodynamicLoad::new(p.aero_stiffness).unwrap();
        m.add(
            "aero",
            aero,
            AerodynamicConnections {
                surface,
                external_force,
                constant_external_force: 0.0,
            },
        )
        .unwrap();
        Self {
            model: m.build().unwrap(),
            dampers,
        }
    }

    fn rhs(&self, x: &[f64], dx: &mut [f64]) {
        self.model.derivatives(x, &[0.0], dx);
    }

    /// Kinetic plus strain energy from the model's energy stores, J.
    fn energy(&self, x: &[f64]) -> f64 {
        self.model
            .energy_stores()
            .iter()
            .map(|(_, store)| match store {
                EnergyStore::Kinetic { inertia, velocity } => {
                    0.5 * inertia * x[velocity.index()].powi(2)
                }
                EnergyStore::Strain {
                    stiffness,
                    deflection,
                } => {
                    let d: f64 = deflection.iter().map(|(s, w)| w * x[s.index()]).sum();
                    0.5 * stiffness * d * d
                }
            })
            .sum()
    }

    /// dE/dt from the model's derivatives (chain rule over the energy's terms), and the sum of
    /// the magnitudes of those terms (the scale for rounding).
    fn energy_rate(&self, x: &[f64]) -> (f64, f64) {
        let mut dx = [0.0; 8];
        self.rhs(x, &mut dx);
        let terms: Vec<f64> = self
            .model
            .energy_stores()
            .iter()
            .map(|(_, store)| match store {
                EnergyStore::Kinetic { inertia, velocity } => {
                    inertia * x[velocity.index()] * dx[velocity.index()]
                }
                EnergyStore::Strain {
                    stiffness,
                    deflection,
                } => {
                    let d: f64 = deflection.iter().map(|(s, w)| w * x[s.index()]).sum();
                    let rate: f64 = deflection.iter().map(|(s, w)| w * dx[s.index()]).sum();
                    stiffness * d * rate
                }
            })
            .collect();
        (terms.iter().sum(), terms.iter().map(|t| t.abs()).sum())
    }

    /// Σ c·Δv² over the four dampers, W.
    fn dissipation(&self, x: &[f64]) -> f64 {
        self.dampers
            .iter()
            .map(|&(c, up, down)| {
                let relative = up.map_or(0.0, |u| x[u]) - down.map_or(0.0, |d| x[d]);
                c * relative * relative
            })
            .sum()
    }
}

#[test]
fn the_chain_declares_every_mass_and_spring_as_an_energy_store() {
    let chain = Chain::new(&StructureParameters::default());
    let names: Vec<String> = chain
        .model
        .energy_stores()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(
        names,
        [
            "housing",
            "nut",
            "rod",
            "surface",
            "anchorage",
            "contact",
            "nut_rod",
            "transmission",
            "aero"
        ]
    );
    assert_eq!(chain.model.structural_states(), (0..8).collect::<Vec<_>>());
}

proptest! {
    /// For any state, dE/dt computed from the blocks equals −Σ c·Δv² ≤ 0: the springs and
    /// masses only exchange energy, the dampers only take it.
    #[test]
    fn chain_energy_rate_is_minus_the_damper_dissipation(
        positions in proptest::array::uniform4(-1e-3f64..1e-3),
        velocities in proptest::array::uniform4(-1.0f64..1.0),
    ) {
        let chain = Chain::new(&StructureParameters::default());
        let mut x = [0.0; 8];
        for i in 0..4 {
            x[2 * i] = positions[i];
            x[2 * i + 1] = velocities[i];
        }
        let (rate, scale) = chain.energy_rate(&x);
        let dissipation = chain.dissipation(&x);
        prop_assert!(dissipation >= 0.0);
        prop_assert!((rate + dissipation).abs() <= 1e-10 * scale, "dE/dt {} vs −{}", rate, dissipation);
        prop_assert!(rate <= 1e-10 * scale);
    }
}

#[test]
fn chain_energy_never_increases_along_a_free_response() {
    let chain = Chain::new(&StructureParameters::default());
    // Released from a deflected, moving state; no input.
    let mut x = [2e-4, 0.0, -1e-4, 0.05, 3e-4, -0.02, 1e-3, 0.1];
    let rhs = |state: &[f64], dx: &mut [f64]| chain.rhs(state, dx);
    let h = 2e-6; // well inside RK4's stability for the ~1e4 rad/s nut mode
    let steps_per_sample = 10;
    let samples = 15_000; // 0.3 s, more than two periods of the ~8 Hz surface mode
    let initial = chain.energy(&x);
    let mut previous = initial;
    for sample in 0..samples {
        for _ in 0..steps_per_sample {
            rk4_step(&rhs, &mut x, h);
        }
        let energy = chain.energy(&x);
        assert!(
            energy <= previous + 1e-12 * initial,
            "energy rose from {previous} to {energy} J at sample {sample}"
        );
        previous = energy;
    }
    // And it does decay: the dampers take a good share in 0.3 s.
    assert!(previous < 0.9 * initial, "{previous} of {initial} J left");
    assert!(previous > 0.0);
}

#[test]
fn lossless_chain_conserves_energy_to_integration_accuracy() {
    // With every damper removed the same wiring must conserve energy: a sign error in any
    // flange force would show up as growth or decay here.
    let p = StructureParameters {
        nut_rod_damping: 0.0,
        anchorage_damping: 0.0,
        transmission_damping: 0.0,
        ..StructureParameters::default()
    };
    let chain = Chain::with_contact_damping(&p, 0.0);
    let mut x = [2e-4, 0.0, -1e-4, 0.05, 3e-4, -0.02, 1e-3, 0.1];
    let initial = chain.energy(&x);
    let rhs = |state: &[f64], dx: &mut [f64]| chain.rhs(state, dx);
    for _ in 0..20_000 {
        rk4_step(&rhs, &mut x, 2e-6);
    }
    let drift = (chain.energy(&x) - initial).abs() / initial;
    assert!(drift < 1e-6, "relative energy drift {drift}");
    // A wrong-signed contact force would also break the static check: pushing the housing
    // ahead of the nut must push the nut forward and the housing back.
    let mut dx = [0.0; 8];
    chain.rhs(&[1e-6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], &mut dx);
    assert!(dx[3] > 0.0 && dx[1] < 0.0);
    let contact_force = SpringDamper::new(1e8, 0.0, "c")
        .unwrap()
        .effort(TranslationalMotion {
            position: 1e-6,
            velocity: 0.0,
        });
    assert_relative_eq!(
        dx[3],
        contact_force.value() / p.nut_mass,
        max_relative = 1e-12
    );
}

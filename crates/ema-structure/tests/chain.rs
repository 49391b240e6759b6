//! The structural blocks wired into small systems: a single oscillator and the passive chain
//! of the spec (housing–anchorage to ground, nut, rod, surface, with the clearance contact
//! replaced by a linear spring and the motor clamped), integrated with a hand-written RK4
//! (the solver crate's integrators are not used here, so these tests check the blocks alone).

// The helpers below are test code outside `#[test]` functions; a failed construction there is
// a test failure, so unwrap is what we want.
#![allow(clippy::unwrap_used)]

use approx::assert_relative_eq;
use ema_solver::block::{Compliant, Inertial};
use ema_solver::ports::{Force, TranslationalMotion};
use ema_structure::{AerodynamicLoad, Mass, SpringDamper, StructureParameters};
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
    mass: Mass,
    spring: SpringDamper,
}

impl Oscillator {
    fn new(mass: f64, stiffness: f64) -> Self {
        Self {
            mass: Mass::new(mass, "m", &["x", "v"]).unwrap(),
            spring: SpringDamper::new(stiffness, 0.0, "k").unwrap(),
        }
    }

    fn rhs(&self, x: &[f64], dx: &mut [f64]) {
        let motion = self.mass.ports(x);
        let force = self
            .spring
            .flange_forces(motion, TranslationalMotion::GROUND)
            .upstream;
        self.mass.derivatives(x, &force, dx);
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
    housing: Mass,
    nut: Mass,
    rod: Mass,
    surface: Mass,
    anchorage: SpringDamper,
    /// The clearance contact with its gap closed and its clamp removed: a linear spring–damper
    /// from the housing (screw clamped, r·θm = 0) to the nut.
    contact: SpringDamper,
    nut_rod: SpringDamper,
    transmission: SpringDamper,
    aero: AerodynamicLoad,
}

impl Chain {
    fn new(p: &StructureParameters) -> Self {
        Self {
            housing: Mass::new(p.housing_mass, "structure.housing_mass", &["xh", "vh"]).unwrap(),
            nut: Mass::new(p.nut_mass, "structure.nut_mass", &["xn", "vn"]).unwrap(),
            rod: Mass::new(p.rod_mass, "structure.rod_mass", &["xr", "vr"]).unwrap(),
            surface: Mass::new(p.surface_mass(), "structure.surface_inertia", &["xs", "vs"])
                .unwrap(),
            anchorage: SpringDamper::new(
                p.anchorage_stiffness,
                p.anchorage_damping,
                "structure.anchorage",
            )
            .unwrap(),
            contact: SpringDamper::new(1e8, 8944.0, "prsm.contact").unwrap(),
            nut_rod: SpringDamper::new(p.nut_rod_stiffness, p.nut_rod_damping, "structure.nut_rod")
                .unwrap(),
            transmission: SpringDamper::new(
                p.transmission_stiffness,
                p.transmission_damping,
                "structure.transmission",
            )
            .unwrap(),
            aero: AerodynamicLoad::new(p.aero_stiffness).unwrap(),
        }
    }

    fn motions(&self, x: &[f64]) -> [TranslationalMotion; 4] {
        [
            self.housing.ports(&x[0..2]),
            self.nut.ports(&x[2..4]),
            self.rod.ports(&x[4..6]),
            self.surface.ports(&x[6..8]),
        ]
    }

    /// Each block sees only its slice; the chain sums the flange forces per mass.
    fn rhs(&self, x: &[f64], dx: &mut [f64]) {
        let [housing, nut, rod, surface] = self.motions(x);
        let anchorage = self
            .anchorage
            .flange_forces(housing, TranslationalMotion::GROUND);
        let contact = self.contact.flange_forces(housing, nut);
        let nut_rod = self.nut_rod.flange_forces(nut, rod);
        let transmission = self.transmission.flange_forces(rod, surface);
        let aero = self.aero.force(surface, Force::ZERO);
        self.housing.derivatives(
            &x[0..2],
            &(anchorage.upstream + contact.upstream),
            &mut dx[0..2],
        );
        self.nut.derivatives(
            &x[2..4],
            &(contact.downstream + nut_rod.upstream),
            &mut dx[2..4],
        );
        self.rod.derivatives(
            &x[4..6],
            &(nut_rod.downstream + transmission.upstream),
            &mut dx[4..6],
        );
        self.surface
            .derivatives(&x[6..8], &(transmission.downstream - aero), &mut dx[6..8]);
    }

    /// Kinetic plus strain energy, J.
    fn energy(&self, x: &[f64]) -> f64 {
        let [h, n, r, s] = self.motions(x);
        self.housing.kinetic_energy(h.velocity)
            + self.nut.kinetic_energy(n.velocity)
            + self.rod.kinetic_energy(r.velocity)
            + self.surface.kinetic_energy(s.velocity)
            + self.anchorage.strain_energy(h.position)
            + self.contact.strain_energy(h.position - n.position)
            + self.nut_rod.strain_energy(n.position - r.position)
            + self.transmission.strain_energy(r.position - s.position)
            + self.aero.strain_energy(s.position)
    }

    /// dE/dt from the blocks' derivatives (chain rule over the energy's terms), and the sum of
    /// the magnitudes of those terms (the scale for rounding).
    fn energy_rate(&self, x: &[f64]) -> (f64, f64) {
        let mut dx = [0.0; 8];
        self.rhs(x, &mut dx);
        let [h, n, r, s] = self.motions(x);
        let terms = [
            self.housing.mass() * h.velocity * dx[1],
            self.nut.mass() * n.velocity * dx[3],
            self.rod.mass() * r.velocity * dx[5],
            self.surface.mass() * s.velocity * dx[7],
            self.anchorage.stiffness() * h.position * dx[0],
            self.contact.stiffness() * (h.position - n.position) * (dx[0] - dx[2]),
            self.nut_rod.stiffness() * (n.position - r.position) * (dx[2] - dx[4]),
            self.transmission.stiffness() * (r.position - s.position) * (dx[4] - dx[6]),
            self.aero.stiffness() * s.position * dx[6],
        ];
        (terms.iter().sum(), terms.iter().map(|t| t.abs()).sum())
    }

    /// Σ c·Δv² over the four dampers, W.
    fn dissipation(&self, x: &[f64]) -> f64 {
        let [h, n, r, s] = self.motions(x);
        self.anchorage.dissipated_power(h.velocity)
            + self.contact.dissipated_power(h.velocity - n.velocity)
            + self.nut_rod.dissipated_power(n.velocity - r.velocity)
            + self.transmission.dissipated_power(r.velocity - s.velocity)
    }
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
    let mut chain = Chain::new(&p);
    chain.contact = SpringDamper::new(1e8, 0.0, "prsm.contact").unwrap();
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
    let contact_force = chain.contact.effort(&TranslationalMotion {
        position: 1e-6,
        velocity: 0.0,
    });
    assert_relative_eq!(
        dx[3],
        contact_force.value() / p.nut_mass,
        max_relative = 1e-12
    );
}

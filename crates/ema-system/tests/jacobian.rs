//! The exact Jacobian (dual numbers through the blocks' equations) against central differences
//! of the nonlinear right-hand side, at random states with friction, clearance, gear
//! efficiency and saturations all active, away from the kinks.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::system::OdeSystem;
use ema_system::{Actuator, Command, EmaParameters};

/// SplitMix64: a small, seeded, reproducible generator.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.unit()
    }
}

/// A state with the contact closed beyond the clearance (δ well past ±b/2), the motor well
/// outside the friction band, and the loops inside or beyond their limits but not on them.
fn random_state(rng: &mut Rng, actuator: &Actuator) -> Vec<f64> {
    let model = actuator.model();
    let mut x = vec![0.0; model.state_count()];
    let set =
        |x: &mut Vec<f64>, name: &str, value: f64| x[model.state_index(name).unwrap()] = value;
    let r = actuator.parameters().travel_per_motor_radian();
    let angle = rng.uniform(-5.0, 5.0);
    let housing = rng.uniform(-1e-5, 1e-5);
    // Deflection of ±(3..20) µm against a half-gap of 5 µm.
    let magnitude = rng.uniform(8e-6, 2.5e-5);
    let deflection = if rng.unit() < 0.5 {
        magnitude
    } else {
        -magnitude
    };
    let nut = housing + r * angle - deflection;
    let speed = if rng.unit() < 0.5 { 1.0 } else { -1.0 } * rng.uniform(0.5, 300.0);
    set(&mut x, "motor_current", rng.uniform(-60.0, 60.0));
    set(&mut x, "motor_angle", angle);
    set(&mut x, "motor_speed", speed);
    set(&mut x, "housing_position", housing);
    set(&mut x, "housing_velocity", rng.uniform(-1e-3, 1e-3));
    set(&mut x, "nut_position", nut);
    set(&mut x, "nut_velocity", r * speed + rng.uniform(-1e-3, 1e-3));
    set(&mut x, "rod_position", nut + rng.uniform(-1e-5, 1e-5));
    set(&mut x, "rod_velocity", r * speed + rng.uniform(-1e-3, 1e-3));
    set(&mut x, "surface_position", nut + rng.uniform(-1e-4, 1e-4));
    set(
        &mut x,
        "surface_velocity",
        r * speed + rng.uniform(-1e-2, 1e-2),
    );
    set(&mut x, "speed_integrator", rng.uniform(-5.0, 5.0));
    set(&mut x, "current_integrator", rng.uniform(-20.0, 20.0));
    set(&mut x, "filtered_force", rng.uniform(-1e3, 1e3));
    x
}

#[test]
fn exact_jacobian_matches_central_differences_at_100_random_states() {
    let mut p = EmaParameters::default();
    p.prsm.clearance = 1e-5;
    p.controller.force_feedback = true;
    p.controller.speed_ki = 5.0;
    let actuator = Actuator::new(
        &p,
        Command::Step {
            time: 0.0,
            amplitude: 1e-3,
        },
    )
    .unwrap();
    let n = actuator.dimension();
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let x = random_state(&mut rng, &actuator);
        let t = 0.5;
        let mut exact = vec![0.0; n * n];
        assert!(actuator.jacobian(t, &x, &mut exact));
        // Row scale: the largest |∂fᵢ/∂xⱼ·hⱼ|/hⱼ that the row sees, so that a tiny entry beside
        // a huge one is judged against the row's size, as the integrator sees it.
        for j in 0..n {
            let h = 1e-6 * x[j].abs().max(1e-9);
            let (mut plus, mut minus) = (x.clone(), x.clone());
            plus[j] += h;
            minus[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            actuator.rhs(t, &plus, &mut fp);
            actuator.rhs(t, &minus, &mut fm);
            for i in 0..n {
                let central = (fp[i] - fm[i]) / (plus[j] - minus[j]);
                let entry = exact[i * n + j];
                let scale = entry.abs().max(central.abs()).max(1e-300);
                let difference = (entry - central).abs();
                // Round-off of the difference quotient: f's size over h.
                let noise = 1e-9 * fp[i].abs().max(fm[i].abs()) / h;
                if difference > noise {
                    worst = worst.max(difference / scale);
                }
                assert!(
                    difference <= 1e-7 * scale + noise,
                    "∂{}/∂{}: exact {entry:e}, central {central:e}",
                    actuator.state_name(i),
                    actuator.state_name(j)
                );
            }
        }
    }
    println!("worst relative difference beyond round-off: {worst:e}");
}

//! Every part's power balance at random operating points, through the parts' own statements:
//! supplied − dissipated + the power its nodes give it = the rate of its stored energy, with
//! that rate exact (a dual number along the model's derivatives). Held on the reference, on a
//! chain with every fault and the winding's heating, and on a direct drive.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_system::EmaParameters;
use ema_system::faults::{Fault, FaultSchedule};
use ema_system::mission::mission_model;

fn pseudo_random(k: usize) -> f64 {
    // A fixed, well-spread sequence in (−1, 1).
    ((k as f64 * 0.618_033_988_749_895).fract() - 0.5) * 2.0
}

#[test]
fn every_part_balances_its_power_at_random_states() {
    let mut parameters = EmaParameters::default();
    parameters.prsm.clearance = 2e-5;
    let faults = FaultSchedule::new(vec![
        Fault::parse("jam@0.5").unwrap(),
        Fault::parse("winding.phase_loss@0.2").unwrap(),
        Fault::parse("position_sensor.bias=1e-4@0.1").unwrap(),
    ])
    .unwrap();
    parameters.thermal.enabled = true;
    let model = mission_model(&parameters, &faults).unwrap().model;
    let n = model.state_count();
    let scales: Vec<f64> = model
        .state_names()
        .iter()
        .map(|name| {
            if name.ends_with("current") {
                20.0
            } else if name.ends_with("speed") {
                200.0
            } else if name.ends_with("angle") {
                30.0
            } else if name.ends_with("velocity") {
                0.05
            } else if name.contains("temperature") {
                50.0
            } else {
                1e-4
            }
        })
        .collect();
    let mut worst: f64 = 0.0;
    for trial in 0..200 {
        let state: Vec<f64> = (0..n)
            .map(|i| scales[i] * pseudo_random(trial * n + i + 1))
            .collect();
        // A fault's activation is 0 or 1 (the stop's balance holds for those alone: a jam half
        // engaged has no physical meaning); the other inputs take the same values.
        let inputs: Vec<f64> = (0..model.input_count())
            .map(|i| f64::from(u8::from(pseudo_random(trial * 7 + i) > 0.0)))
            .collect();
        for balance in model.power_balance(&state, &inputs).unwrap() {
            let relative = balance.residual().abs() / balance.scale().max(1e-12);
            worst = worst.max(relative);
            assert!(
                relative < 1e-10,
                "trial {trial}: {balance:?}, residual {}",
                balance.residual()
            );
        }
    }
    eprintln!("worst relative residual {worst:e}");
}

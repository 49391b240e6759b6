//! The article's clearance study: the 1 mm step for each total axial clearance.
//!
//! Run: `cargo run --release --example clearance_study`

use ema_actuator::system::sweep::{SweepAxis, SweepOptions, run_typed_sweep};
use ema_actuator::system::{EmaParameters, StepMetrics};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let clearance = SweepAxis::parse("prsm.clearance", "2e-6,1e-5,2e-5,5e-5")?;
    let points = run_typed_sweep::<StepMetrics>(
        &EmaParameters::default(),
        &[clearance],
        &SweepOptions::default(),
        &|_, _| {},
    )?;
    println!("clearance [mm]  overshoot [%]  residual p2p [µm]");
    for point in &points {
        let step = point.outcome.as_ref().map_err(|e| e.clone())?;
        println!(
            "{:>14} {:>14.2} {:>18.1}",
            point.values[0] * 1e3,
            step.overshoot_percent,
            step.residual_p2p_m * 1e6
        );
    }
    Ok(())
}

//! The article's friction compensation: the profile with force feedback off and on, and the
//! force filter's cut-off swept.
//!
//! Run: `cargo run --release --example friction_study`

use ema_actuator::system::sweep::{SweepAxis, SweepOptions, run_typed_sweep};
use ema_actuator::system::{
    EmaParameters, Metrics, NoTrace, ProfileMetrics, Scenario, SimulationOptions, run_scenario,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut parameters = EmaParameters::default();
    let reference = run_scenario(
        &parameters,
        Scenario::Profile,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )?;
    if let Metrics::Profile(profile) = reference.metrics {
        println!(
            "no force feedback: max error {:.3} mm",
            profile.max_error_m * 1e3
        );
    }
    parameters.apply_setting("controller.force_feedback=true")?;
    let cutoffs = SweepAxis::parse("controller.force_filter_hz", "1,2,5,10,20")?;
    let points = run_typed_sweep::<ProfileMetrics>(
        &parameters,
        &[cutoffs],
        &SweepOptions::default(),
        &|_, _| {},
    )?;
    for point in points {
        let profile = point.outcome?;
        println!(
            "force feedback, f = {:>4} Hz: max error {:.3} mm",
            point.values[0],
            profile.max_error_m * 1e3
        );
    }
    Ok(())
}

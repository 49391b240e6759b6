//! The article's friction compensation: the profile with force feedback off and on, and the
//! force filter's cut-off swept.
//!
//! Run: `cargo run --release --example friction_study`

use ema::system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario};

fn max_error_mm(parameters: &EmaParameters) -> Result<f64, ema::system::EmaError> {
    let run = run_scenario(
        parameters,
        Scenario::Profile,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )?;
    Ok(match run.metrics {
        Metrics::Profile(m) => m.max_error_m * 1e3,
        Metrics::Step(_) => f64::NAN,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut parameters = EmaParameters::default();
    println!(
        "no force feedback: max error {:.3} mm",
        max_error_mm(&parameters)?
    );
    parameters.apply_setting("controller.force_feedback=true")?;
    for cutoff in [1.0, 2.0, 5.0, 10.0, 20.0] {
        parameters.set_number("controller.force_filter_hz", cutoff)?;
        println!(
            "force feedback, f = {cutoff:>4} Hz: max error {:.3} mm",
            max_error_mm(&parameters)?
        );
    }
    Ok(())
}

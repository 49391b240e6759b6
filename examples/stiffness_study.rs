//! The article's stiffness study: anchorage × transmission stiffness, first closed-loop mode.
//!
//! Run: `cargo run --release --example stiffness_study`

use ema_actuator::system::EmaParameters;
use ema_actuator::system::sweep::{ModeMetrics, SweepAxis, SweepOptions, run_typed_sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let values = "1e7,5e7,1e8,5e8";
    let axes = [
        SweepAxis::parse("structure.anchorage_stiffness", values)?,
        SweepAxis::parse("structure.transmission_stiffness", values)?,
    ];
    let points = run_typed_sweep::<ModeMetrics>(
        &EmaParameters::default(),
        &axes,
        &SweepOptions::default(),
        &|_, _| {},
    )?;
    println!("anchorage  transmission  first mode [Hz]  zeta     series formula [Hz]");
    for point in &points {
        let modes = point.outcome.as_ref().map_err(|e| e.clone())?;
        if let Some(mode) = &modes.closed_loop {
            println!(
                "{:>9.0e} {:>13.0e} {:>16.2} {:>8.4} {:>20.2}",
                point.values[0],
                point.values[1],
                mode.freq_hz,
                mode.damping_ratio,
                modes.series_formula_hz.unwrap_or(f64::NAN)
            );
        }
    }
    Ok(())
}

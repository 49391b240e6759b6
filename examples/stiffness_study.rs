//! The article's stiffness study: anchorage × transmission stiffness, first closed-loop mode.
//!
//! Run: `cargo run --release --example stiffness_study`

use ema::system::EmaParameters;
use ema::system::sweep::{PointResult, SweepAxis, SweepOptions, SweepScenario, run_sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let values = "1e7,5e7,1e8,5e8";
    let axes = [
        SweepAxis::parse("structure.anchorage_stiffness", values)?,
        SweepAxis::parse("structure.transmission_stiffness", values)?,
    ];
    let rows = run_sweep(
        &EmaParameters::default(),
        &axes,
        SweepScenario::Modes,
        &SweepOptions::default(),
        &|_, _| {},
    )?;
    println!("anchorage  transmission  first mode [Hz]  zeta     series formula [Hz]");
    for row in &rows {
        if let Ok(PointResult::Modes(m)) = &row.outcome {
            if let Some(mode) = &m.closed_loop {
                println!(
                    "{:>9.0e} {:>13.0e} {:>16.2} {:>8.4} {:>20.2}",
                    row.values[0],
                    row.values[1],
                    mode.freq_hz,
                    mode.damping_ratio,
                    m.series_formula_hz
                );
            }
        }
    }
    Ok(())
}

//! The article's clearance study: the 1 mm step for each total axial clearance.
//!
//! Run: `cargo run --release --example clearance_study`

use ema::system::EmaParameters;
use ema::system::sweep::{SweepAxis, SweepOptions, SweepScenario, row_metrics, run_sweep};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let clearance = SweepAxis::parse("prsm.clearance", "2e-6,1e-5,2e-5,5e-5")?;
    let rows = run_sweep(
        &EmaParameters::default(),
        &[clearance],
        SweepScenario::Step,
        &SweepOptions::default(),
        &|_, _| {},
    )?;
    println!("clearance [mm]  overshoot [%]  residual p2p [µm]");
    for row in &rows {
        let metrics = row_metrics(row.outcome.as_ref().map_err(|e| e.clone())?);
        let get = |name: &str| {
            metrics
                .iter()
                .find(|(n, _)| *n == name)
                .and_then(|(_, v)| *v)
        };
        println!(
            "{:>14} {:>14.2} {:>18.1}",
            row.values[0] * 1e3,
            get("overshoot_percent").unwrap_or(f64::NAN),
            get("residual_p2p_m").unwrap_or(f64::NAN) * 1e6
        );
    }
    Ok(())
}

//! Profile tracking with the article's controller and with velocity feed-forward; writes the
//! time series of the default run to `target/profile.csv`.
//!
//! Run: `cargo run --release --example profile_tracking`

use ema_actuator::system::output::CsvTrace;
use ema_actuator::system::{
    EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, run_scenario,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let options = SimulationOptions::default();
    let mut parameters = EmaParameters::default();
    std::fs::create_dir_all("target")?;
    let mut trace = CsvTrace::new(std::io::BufWriter::new(std::fs::File::create(
        "target/profile.csv",
    )?))?;
    for (label, run) in [
        (
            "article's controller",
            run_scenario(&parameters, Scenario::Profile, None, &options, &mut trace)?,
        ),
        ("velocity feed-forward", {
            parameters.apply_setting("controller.velocity_feedforward=true")?;
            run_scenario(&parameters, Scenario::Profile, None, &options, &mut NoTrace)?
        }),
    ] {
        if let Metrics::Profile(m) = run.metrics {
            println!(
                "{label:>22}: max error {:.3} mm, relative {:.3} %, RMS {:.3} mm, peak current {:.1} A \
                 ({} steps, {:.3} s)",
                m.max_error_m * 1e3,
                m.relative_error * 100.0,
                m.rms_error_m * 1e3,
                m.peak_current_a,
                run.statistics.accepted_steps,
                run.wall_time_s
            );
        }
    }
    trace.finish()?;
    println!("time series of the default run: target/profile.csv");
    Ok(())
}

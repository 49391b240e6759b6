//! Modes and Bode data of the reference EMA, programmatically.
//!
//! Prints the structural and closed-loop mode tables (with where each mode lives) for the
//! motor-resolver and the LVDT position feedback, and writes the closed-loop Bode data of
//! position command → rod position to `target/modes_and_bode.csv`.
//!
//! Run: `cargo run --release --example modes_and_bode`

use ema_actuator::solver::linear::{EnergyKind, ModalAnalysis, log_space};
use ema_actuator::system::EmaParameters;
use ema_actuator::system::linear::{
    LinearOptions, frequency_response, modes, position_loop_margins,
};
use std::error::Error;
use std::io::Write;

fn print_modes(title: &str, analysis: &ModalAnalysis) {
    println!("{title}");
    println!(
        "  {:>9} {:>9}  largest kinetic / strain share",
        "f [Hz]", "zeta"
    );
    for mode in &analysis.modes {
        // The part holding the most energy of each kind.
        let largest = |kind: EnergyKind| {
            mode.participation
                .iter()
                .zip(&mode.participation_kinds)
                .filter(|(_, k)| **k == kind)
                .map(|(p, _)| p)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(part, share)| format!("{part} {:.0} %", share * 100.0))
                .unwrap_or_default()
        };
        println!(
            "  {:>9.3} {:>9.4}  {} / {}",
            mode.freq_hz,
            mode.damping_ratio,
            largest(EnergyKind::Kinetic),
            largest(EnergyKind::Strain)
        );
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let options = LinearOptions::default();
    for sensor in ["motor", "lvdt"] {
        let mut parameters = EmaParameters::default();
        parameters.apply_setting(&format!("controller.position_sensor={sensor}"))?;
        let report = modes(&parameters, &options)?;
        let margins = position_loop_margins(&parameters, &options)?;
        println!("== position sensor: {sensor}");
        print_modes("structural (motor clamped)", &report.structural);
        print_modes("closed loop", &report.closed_loop);
        println!(
            "series formula {:.3} Hz; gain margin {:?} dB, phase margin {:?} deg\n",
            report.series_formula_hz, margins.gain_margin_db, margins.phase_margin_deg
        );
    }

    let parameters = EmaParameters::default();
    let frequencies = log_space(0.1, 100.0, 200)?;
    let bode = frequency_response(
        &parameters,
        &options,
        "position_command",
        "rod_position",
        &frequencies,
        (0.1, 100.0),
    )?;
    std::fs::create_dir_all("target")?;
    let mut file = std::io::BufWriter::new(std::fs::File::create("target/modes_and_bode.csv")?);
    writeln!(file, "freq_hz,magnitude_db,phase_deg")?;
    for p in &bode.points {
        writeln!(file, "{},{},{}", p.freq_hz, p.magnitude_db, p.phase_deg)?;
    }
    println!(
        "Bode position_command -> rod_position written to target/modes_and_bode.csv \
         (-3 dB bandwidth {:.3} Hz)",
        bode.bandwidth_hz.unwrap_or(f64::NAN)
    );
    Ok(())
}

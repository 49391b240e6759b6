//! Traces the model makes itself, to calibrate against where the truth is known: the
//! command profile's first seconds with a chirp added, the channels the model gives at some
//! parameters, and Gaussian noise of a fraction of each channel's RMS (seeded).

use super::inputs::TraceInputs;
use super::simulation::TraceModel;
use super::trace::Trace;
use crate::command::ProfileTable;
use crate::design::Design;
use crate::error::EmaError;
use crate::scenario::{Method, SimulationOptions};

/// How a synthetic trace is made.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticTrace {
    /// Length from 0, s (the built-in profile's first seconds).
    pub duration_s: f64,
    /// Row spacing, s.
    pub sample_interval_s: f64,
    /// The chirp added to the command: amplitude (m) and its start and end frequencies (Hz),
    /// the frequency rising linearly over the trace.
    pub chirp: (f64, f64, f64),
    /// The channels measured (names of the model's quantities).
    pub channels: Vec<String>,
    /// Each channel's noise σ as a fraction of its RMS.
    pub noise_fraction: f64,
    /// The noise's seed.
    pub seed: u64,
}

impl Default for SyntheticTrace {
    /// The calibration study's: the profile's first 12 s at 1 ms with a 1 mm chirp from 0.5 to
    /// 5 Hz, rod position, motor current and transmission force with 0.5 % noise. Above
    /// about 5 Hz the chirp drives the loaded structure near its resonance, where the
    /// transmission stiffness is determined to a few parts per million and the cost, 40 % from
    /// the optimum, no longer grows with the distance.
    fn default() -> Self {
        Self {
            duration_s: 12.0,
            sample_interval_s: 1e-3,
            chirp: (1e-3, 0.5, 5.0),
            channels: vec![
                "rod_position".into(),
                "motor_current".into(),
                "transmission_force".into(),
            ],
            noise_fraction: 0.005,
            seed: 1,
        }
    }
}

/// A standard normal number from the counter-based generator (Box–Muller).
fn gaussian(seed: u64, counter: u64) -> f64 {
    let uniform = |c: u64| {
        let bits = crate::monte_carlo::mix(crate::monte_carlo::mix(seed) ^ c);
        ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    };
    let (u1, u2) = (uniform(2 * counter), uniform(2 * counter + 1));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The trace `spec` describes, made by `design` at its parameters, its runs integrated by
/// TR-BDF2 at rtol 1e-8, atol 1e-11 (a hundred times tighter than a fit's).
///
/// # Errors
/// A duration beyond the built-in profile, a channel the model lacks, a failed run.
pub fn synthetic_trace(design: &Design, spec: &SyntheticTrace) -> Result<Trace, EmaError> {
    let profile = ProfileTable::builtin()?;
    let rows = (spec.duration_s / spec.sample_interval_s).round() as usize + 1;
    if !(spec.duration_s > 0.0 && spec.duration_s <= profile.end_time()) || rows < 2 {
        return Err(EmaError::InvalidOption {
            name: "synthetic trace duration".into(),
            value: format!("{} s", spec.duration_s),
            allowed: format!("> 0 s and at most the profile's {} s", profile.end_time()),
        });
    }
    let (amplitude, f0, f1) = spec.chirp;
    let duration = spec.duration_s;
    let times: Vec<f64> = (0..rows)
        .map(|k| k as f64 * spec.sample_interval_s)
        .collect();
    let command: Vec<f64> = times
        .iter()
        .map(|&t| {
            let phase = std::f64::consts::TAU * (f0 * t + 0.5 * (f1 - f0) * t * t / duration);
            profile.value_and_rate(t).0 + amplitude * phase.sin()
        })
        .collect();
    let inputs_only = Trace::from_columns(
        times.clone(),
        vec![("position_command".to_owned(), command.clone())],
    )?;
    let model = design.model()?;
    let mut quantities = Vec::new();
    for name in &spec.channels {
        quantities.push(model.quantity(name)?);
    }
    let roles = inputs_only.roles(&model)?;
    let inputs = TraceInputs::new(&model, &inputs_only, &roles)?;
    let truth = TraceModel::new(design, inputs, &quantities, &[])?;
    let options = SimulationOptions {
        method: Method::TrBdf2,
        relative_tolerance: 1e-8,
        absolute_tolerance: 1e-11,
        ..SimulationOptions::default()
    };
    let run = truth.run(&inputs_only, &options)?;
    let mut columns = vec![("position_command".to_owned(), command)];
    for (c, (name, clean)) in spec.channels.iter().zip(run.values).enumerate() {
        let rms = (clean.iter().map(|v| v * v).sum::<f64>() / clean.len() as f64).sqrt();
        let sigma = spec.noise_fraction * rms;
        let noisy = clean
            .iter()
            .enumerate()
            .map(|(k, v)| v + sigma * gaussian(spec.seed, ((c as u64) << 32) | k as u64))
            .collect();
        columns.push((name.clone(), noisy));
    }
    Trace::from_columns(times, columns)
}

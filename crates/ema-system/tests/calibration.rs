//! Calibration against traces the model makes itself, where the truth is known: the exact
//! sensitivities against central differences of whole runs, and the fit of four keys started
//! 30–60 % away, for three seeds of the noise.
#![allow(clippy::unwrap_used)]

mod doc_figures;

use doc_figures::{Doc, Printed, figures_in};
use ema_system::calibration::inputs::TraceInputs;
use ema_system::calibration::simulation::TraceModel;
use ema_system::calibration::study::STUDY_KEYS;
use ema_system::calibration::{SyntheticTrace, run_calibration_study, synthetic_trace};
use ema_system::{Design, EmaParameters, Method, SimulationOptions};

fn tr_bdf2(relative_tolerance: f64) -> SimulationOptions {
    SimulationOptions {
        method: Method::TrBdf2,
        relative_tolerance,
        absolute_tolerance: relative_tolerance * 1e-3,
        ..SimulationOptions::default()
    }
}

/// Each key's sensitivity of each channel, over the first 2 s of the study's trace (the
/// chirp at rest, where the load reverses and the nut crosses its clearance, then the
/// ramp's start), against the central difference of two whole runs at `p·(1 ± 10⁻³)`
/// integrated a hundred times tighter: they agree within 1 % in the norm over the trace for
/// every key and channel. (Without the sensitivities' jumps where the contact's damper
/// engages, the worst disagreement was 5 %, in the transmission force by the stiffness.)
#[test]
fn sensitivities_match_central_differences_of_whole_runs() {
    let design = Design::reference(&EmaParameters::default());
    let trace = synthetic_trace(
        &design,
        &SyntheticTrace {
            duration_s: 2.0,
            noise_fraction: 0.0,
            ..SyntheticTrace::default()
        },
    )
    .unwrap();
    let model = design.model().unwrap();
    let roles = trace.columns_for(&model, &[]).unwrap();
    let inputs = TraceInputs::new(&model, &trace, &roles).unwrap();
    let channels: Vec<_> = roles.channels.iter().map(|&(_, q)| q).collect();
    let scaled: Vec<(String, f64)> = STUDY_KEYS
        .iter()
        .map(|k| (k.to_string(), design.parameters().number(k).unwrap()))
        .collect();
    let exact = TraceModel::new(&design, inputs.clone(), &channels, &scaled)
        .unwrap()
        .run(&trace, &tr_bdf2(1e-8))
        .unwrap();
    let h = 1e-3;
    for (j, key) in STUDY_KEYS.iter().enumerate() {
        let p = design.parameters().number(key).unwrap();
        let at = |factor: f64| {
            let mut sets = design.parameters().clone();
            sets.set_number(key, p * factor).unwrap();
            TraceModel::new(
                &design.with_parameters(sets),
                inputs.clone(),
                &channels,
                &[],
            )
            .unwrap()
            .run(&trace, &tr_bdf2(1e-10))
            .unwrap()
            .values
        };
        let (up, down) = (at(1.0 + h), at(1.0 - h));
        for c in 0..channels.len() {
            // ∂y/∂ln p, as the sensitivities are scaled.
            let difference: Vec<f64> = up[c]
                .iter()
                .zip(&down[c])
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            let sensitivity = &exact.sensitivities[j][c];
            let norm = |v: &mut dyn Iterator<Item = f64>| v.map(|x| x * x).sum::<f64>().sqrt();
            let error = norm(&mut difference.iter().zip(sensitivity).map(|(a, b)| a - b))
                / norm(&mut sensitivity.iter().copied());
            eprintln!("{key:34} {:20} {error:.2e}", roles.channels[c].0);
            assert!(error < 1e-2, "{key}, channel {c}: {error:e}");
        }
    }
}

/// The study: a trace made at the truth with 0.5 % noise, the fit from the defaults. For
/// each of three seeds the fit converges, and the keys the trace determines to better than
/// 1 % (the viscous friction, the load friction, the transmission stiffness) are recovered
/// within 2 %; every key, the Coulomb torque too, is within three standard errors of the
/// truth. The Coulomb torque's own standard error is about 5 %: at this noise its share of
/// the motor current (about 0.06 A of 27 A RMS, against 0.13 A of noise) cannot determine it
/// to 2 %.
#[test]
fn four_keys_started_30_to_60_percent_away_are_recovered_for_three_seeds() {
    let page = Doc::read("studies.md");
    let table = page
        .text()
        .split("| seed | viscous friction |")
        .nth(1)
        .expect("docs/studies.md's table of the calibration study");
    let row = |first: &str| {
        table
            .lines()
            .find(|line| line.starts_with(&format!("| {first} |")))
            .unwrap_or_else(|| panic!("docs/studies.md: no row `{first}` in the study's table"))
    };
    // Each key's relative standard error over the seeds, for the table's last row.
    let mut relative_errors = vec![Vec::new(); STUDY_KEYS.len()];
    for seed in 1..=3 {
        let study = run_calibration_study(&EmaParameters::default(), seed).unwrap();
        let report = &study.report;
        assert!(report.converged, "seed {seed}: {}", report.stop_reason);
        // The page's row: the seed, then each key's error (%) and its z.
        let printed = figures_in(row(&seed.to_string()));
        assert_eq!(
            printed.len(),
            1 + 2 * report.estimates.len(),
            "seed {seed}'s row"
        );
        for (k, (estimate, (key, true_value))) in
            report.estimates.iter().zip(&study.trace.truth).enumerate()
        {
            let error = estimate.value / true_value - 1.0;
            let z = (estimate.value - true_value) / estimate.std_error;
            printed[1 + 2 * k].check(&format!("seed {seed}, {key}: error, %"), 100.0 * error);
            printed[2 + 2 * k].check(&format!("seed {seed}, {key}: z"), z);
            relative_errors[k].push(100.0 * estimate.std_error / estimate.value);
        }
        for (estimate, (key, true_value)) in report.estimates.iter().zip(&study.trace.truth) {
            assert_eq!(&estimate.key, key);
            let error = estimate.value / true_value - 1.0;
            let z = (estimate.value - true_value) / estimate.std_error;
            eprintln!(
                "seed {seed} {key:34} true {true_value:.6e} fitted {:.6e} ({:+.3} %) σ {:.2} % z {z:+.2}",
                estimate.value,
                100.0 * error,
                100.0 * estimate.std_error / estimate.value,
            );
            let start_off = estimate.start / true_value - 1.0;
            assert!((0.3..=0.6).contains(&start_off.abs()), "{start_off}");
            assert!(z.abs() < 3.0, "seed {seed}, {key}: z = {z}");
            if estimate.std_error < 1e-2 * estimate.value {
                assert!(error.abs() < 0.02, "seed {seed}, {key}: {error}");
            } else {
                assert_eq!(key, "prsm.coulomb_torque");
            }
        }
    }
    // The last row: each key's relative standard error over the seeds, `a %` or `a–b %`.
    let cells: Vec<&str> = row("relative standard error").split('|').collect();
    for (k, spread) in relative_errors.iter().enumerate() {
        let cell = cells[2 + k].trim().trim_end_matches('%').trim();
        let (low, high) = cell.split_once('–').unwrap_or((cell, cell));
        let (smallest, largest) = spread
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
        let what = format!("{}'s relative standard error, %", STUDY_KEYS[k]);
        Printed::parse(low).unwrap().check(&what, smallest);
        Printed::parse(high).unwrap().check(&what, largest);
    }
}

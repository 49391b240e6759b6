//! The runner: each sample's draw, scenario and modal analysis, the samples of an index
//! range in parallel.

use super::samples::{MonteCarloSample, SampleMetrics, mode_of_part};
use super::tolerances::ToleranceSet;
use crate::design::{BuildOptions, Design};
use crate::error::EmaError;
use crate::linear::LinearOptions;
use crate::parameters::EmaParameters;
use crate::scenario::{NoTrace, Scenario, SimulationOptions};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Most samples of one Monte Carlo run (a run of more is split into index ranges).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// What each sample runs.
#[derive(Debug, Clone)]
pub struct MonteCarloOptions {
    /// The scenario of every sample (`profile` by default).
    pub scenario: Scenario,
    /// The seed of the draws.
    pub seed: u64,
    /// Integration options of the runs.
    pub simulation: SimulationOptions,
    /// Linearisation options of the modal analysis.
    pub linear: LinearOptions,
    /// Worker threads; `None` = one per core.
    pub threads: Option<usize>,
}

impl Default for MonteCarloOptions {
    fn default() -> Self {
        Self {
            scenario: Scenario::Profile,
            seed: 0,
            simulation: SimulationOptions::default(),
            linear: LinearOptions::default(),
            threads: None,
        }
    }
}

/// Runs sample `index` of the reference on `base`: its draw, its scenario and its modal
/// analysis.
pub fn run_sample(
    base: &EmaParameters,
    tolerances: &ToleranceSet,
    options: &MonteCarloOptions,
    index: u64,
) -> MonteCarloSample {
    run_design_sample(&Design::reference(base), tolerances, options, index)
}

/// Runs sample `index` of `design`: its draw over the design's parameter sets, its scenario
/// and its modal analysis (the surface mode of its first chain's surface).
pub fn run_design_sample(
    design: &Design,
    tolerances: &ToleranceSet,
    options: &MonteCarloOptions,
    index: u64,
) -> MonteCarloSample {
    let drawn = tolerances.draw(options.seed, index);
    let values = match &drawn {
        Ok(values) => values.clone(),
        Err(_) => vec![f64::NAN; tolerances.tolerances().len()],
    };
    let outcome = drawn
        .and_then(|values| {
            let sample =
                design.with_parameters(tolerances.sample_sets(design.parameters(), &values)?);
            let declared = sample.build(&BuildOptions::default())?;
            let setup = crate::scenario::scenario_setup(options.scenario, None)?;
            let run = crate::scenario::run_declared(
                &declared,
                options.scenario,
                &setup,
                &options.simulation,
                &crate::stimulus::InputBindings::standard(),
                &mut NoTrace,
            )?
            .report;
            let report = crate::analysis::modes(&declared.model, &options.linear)?;
            let surface = declared.surface_part(declared.first_chain()?);
            Ok(SampleMetrics {
                run,
                surface_mode: surface
                    .and_then(|part| mode_of_part(&report.closed_loop, &part).cloned()),
            })
        })
        .map_err(|e: EmaError| e.to_string());
    MonteCarloSample {
        index,
        values,
        outcome,
    }
}

/// Runs the samples of `indices` of the reference on `base` in parallel (see
/// [`run_design_monte_carlo`]).
///
/// # Errors
/// As [`run_design_monte_carlo`].
pub fn run_monte_carlo(
    base: &EmaParameters,
    tolerances: &ToleranceSet,
    options: &MonteCarloOptions,
    indices: Range<u64>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<MonteCarloSample>, EmaError> {
    run_design_monte_carlo(
        &Design::reference(base),
        tolerances,
        options,
        indices,
        progress,
    )
}

/// Runs the samples of `indices` of `design` in parallel; `progress(done, total)` is called
/// after each (from worker threads). Samples come back in index order, and each is the same
/// whatever the range or the number of threads it ran in.
///
/// # Errors
/// [`EmaError::InvalidOption`] for more than [`MAX_SAMPLES`], a tolerance on a key no part of
/// the design reads, or a thread pool that cannot start. A failing sample is not an error of
/// the run: it carries its message.
pub fn run_design_monte_carlo(
    design: &Design,
    tolerances: &ToleranceSet,
    options: &MonteCarloOptions,
    indices: Range<u64>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<MonteCarloSample>, EmaError> {
    let count = indices.end.saturating_sub(indices.start);
    if count > MAX_SAMPLES {
        return Err(EmaError::InvalidOption {
            name: "samples".into(),
            value: count.to_string(),
            allowed: format!("at most {MAX_SAMPLES} in one run (split the index range)"),
        });
    }
    for key in tolerances.keys() {
        design.check_key_acts(&key)?;
    }
    let total = count as usize;
    let done = AtomicUsize::new(0);
    let pool = crate::sweep::thread_pool(options.threads)?;
    let indices: Vec<u64> = indices.collect();
    Ok(pool.install(|| {
        indices
            .par_iter()
            .map(|&index| {
                // An interrupted study skips the samples it has not started.
                let sample = if ema_solver::integrate::interrupt::requested() {
                    MonteCarloSample {
                        index,
                        values: vec![f64::NAN; tolerances.tolerances().len()],
                        outcome: Err("interrupted before it started".into()),
                    }
                } else {
                    run_design_sample(design, tolerances, options, index)
                };
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                sample
            })
            .collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monte_carlo::{metric_names, sample_metrics};

    #[test]
    fn samples_do_not_depend_on_the_range_or_the_threads_they_ran_in() {
        let base = EmaParameters::default();
        let tolerances = ToleranceSet::from_toml_str(
            "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\n\
             upper = 2e-5\n[\"structure.transmission_stiffness\"]\ndistribution = \"normal\"\n\
             relative_sigma = 0.1\n",
            &base,
        )
        .unwrap();
        let options = MonteCarloOptions {
            scenario: Scenario::Step,
            seed: 42,
            threads: Some(2),
            ..MonteCarloOptions::default()
        };
        let whole = run_monte_carlo(&base, &tolerances, &options, 0..4, &|_, _| {}).unwrap();
        let one_thread = MonteCarloOptions {
            threads: Some(1),
            ..options.clone()
        };
        let tail = run_monte_carlo(&base, &tolerances, &one_thread, 2..4, &|_, _| {}).unwrap();
        // Everything but the wall-clock time of the runs.
        let timeless = |samples: &[MonteCarloSample]| -> Vec<MonteCarloSample> {
            let mut samples = samples.to_vec();
            for sample in &mut samples {
                if let Ok(metrics) = &mut sample.outcome {
                    metrics.run.wall_time_s = 0.0;
                }
            }
            samples
        };
        assert_eq!(timeless(&whole[2..]), timeless(&tail));
        // Eight threads for four samples leave some idle: the same samples, bit for bit.
        let eight_threads = MonteCarloOptions {
            threads: Some(8),
            ..options.clone()
        };
        let on_eight =
            run_monte_carlo(&base, &tolerances, &eight_threads, 0..4, &|_, _| {}).unwrap();
        assert_eq!(timeless(&whole), timeless(&on_eight));
        assert_eq!(
            whole.iter().map(|s| s.index).collect::<Vec<_>>(),
            [0, 1, 2, 3]
        );
        for sample in &whole {
            let metrics = sample.outcome.as_ref().unwrap();
            let mode = metrics.surface_mode.as_ref().unwrap();
            assert!(mode.damping_ratio > 0.0 && mode.damping_ratio < 1.0);
            assert_eq!(
                sample_metrics(metrics).len(),
                metric_names(Scenario::Step).len()
            );
        }
    }

    #[test]
    fn a_sample_out_of_the_parameter_range_fails_alone_with_the_message() {
        // Half the draws of the nut mass are negative: those samples fail with the
        // validation message, the others run.
        let base = EmaParameters::default();
        let tolerances = ToleranceSet::from_toml_str(
            "[\"structure.nut_mass\"]\ndistribution = \"normal\"\nmean = 0.0\n\
             sigma = 1.0\n",
            &base,
        )
        .unwrap();
        let options = MonteCarloOptions {
            scenario: Scenario::Step,
            ..MonteCarloOptions::default()
        };
        let samples = run_monte_carlo(&base, &tolerances, &options, 0..6, &|_, _| {}).unwrap();
        for sample in &samples {
            match &sample.outcome {
                Err(message) => {
                    assert!(sample.values[0] <= 0.0);
                    assert!(message.contains("structure.nut_mass"), "{message}");
                }
                Ok(_) => assert!(sample.values[0] > 0.0),
            }
        }
        assert!(samples.iter().any(|s| s.outcome.is_err()));
    }
}

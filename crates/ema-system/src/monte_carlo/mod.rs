//! Tolerance Monte Carlo: parameters drawn from their manufacturing tolerances, one scenario
//! run and one modal analysis per sample, in parallel.
//!
//! Each sample's draw is a pure function of `(seed, sample index, key)`: a counter-based hash
//! (SplitMix64's finaliser chained over the three, plus a draw counter) gives its uniform
//! numbers, and there is no generator state. A sample therefore comes out the same whichever
//! thread, process or machine of one build runs it, and in whatever order or batch; the
//! batches of a distributed run (the Python package's Dask path) join into exactly the local
//! run. Rows come back in index order and a failing sample carries its error's message.
//!
//! ```
//! use ema_system::EmaParameters;
//! use ema_system::monte_carlo::{MonteCarloOptions, ToleranceSet, run_monte_carlo};
//!
//! let base = EmaParameters::default();
//! let tolerances = ToleranceSet::from_toml_str(
//!     "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\nupper = 2e-5\n",
//!     &base,
//! )?;
//! let options = MonteCarloOptions { scenario: ema_system::Scenario::Step, ..Default::default() };
//! let samples = run_monte_carlo(&base, &tolerances, &options, 0..2, &|_, _| {})?;
//! assert!(samples.iter().all(|s| (0.0..2e-5).contains(&s.values[0])));
//! # Ok::<(), ema_system::EmaError>(())
//! ```

use crate::design::{BuildOptions, Design, ParameterSets};
use crate::error::{EmaError, format_number};
use crate::linear::LinearOptions;
use crate::parameters::EmaParameters;
use crate::scenario::{Metrics, NoTrace, RunReport, Scenario, SimulationOptions};
use ema_solver::linear::{ModalAnalysis, Mode};
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Draws of one truncated normal tried before the sample fails: a truncation that keeps
/// less than about 0.5 % of the distribution is almost certainly a typing error.
pub const MAX_TRUNCATION_ATTEMPTS: u64 = 1000;

/// Most samples of one Monte Carlo run (a run of more is split into index ranges).
pub const MAX_SAMPLES: u64 = 10_000_000;

/// The part whose kinetic participation names the surface mode.
pub const SURFACE_PART: &str = "surface";

/// How one parameter is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// Normal with `mean` and standard deviation `sigma` (SI), optionally truncated to
    /// `[lower, upper]` (by rejection).
    Normal {
        /// Mean, SI.
        mean: f64,
        /// Standard deviation, SI, > 0.
        sigma: f64,
        /// Truncation bounds, SI, `lower < upper`.
        truncation: Option<(f64, f64)>,
    },
    /// Uniform on `[lower, upper)`, SI.
    Uniform {
        /// Lower bound, SI.
        lower: f64,
        /// Upper bound, SI, > lower.
        upper: f64,
    },
}

/// One tolerance as written in a TOML table or a Python dict: `distribution = "normal"` with
/// `sigma` or `relative_sigma`, an optional `mean` (default: the parameter's nominal value)
/// and an optional `truncate = [lower, upper]`; or `distribution = "uniform"` with `lower` and
/// `upper`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributionSpec {
    /// `normal` or `uniform`.
    pub distribution: String,
    /// Mean of a normal, SI (default: the nominal value).
    pub mean: Option<f64>,
    /// Standard deviation of a normal, SI.
    pub sigma: Option<f64>,
    /// Standard deviation of a normal as a fraction of its mean.
    pub relative_sigma: Option<f64>,
    /// Truncation bounds of a normal, SI.
    pub truncate: Option<[f64; 2]>,
    /// Lower bound of a uniform, SI.
    pub lower: Option<f64>,
    /// Upper bound of a uniform, SI.
    pub upper: Option<f64>,
}

/// One parameter's tolerance: its dotted key and its distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerance {
    /// Dotted parameter key (`prsm.contact_stiffness`).
    pub key: String,
    /// How it is drawn.
    pub distribution: Distribution,
    key_hash: u64,
}

/// The tolerances of a study, in key order (the order of [`MonteCarloSample::values`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceSet {
    tolerances: Vec<Tolerance>,
}

fn invalid(key: &str, what: &str, value: String, allowed: &str) -> EmaError {
    EmaError::InvalidOption {
        name: format!("tolerance of {key}: {what}"),
        value,
        allowed: allowed.to_owned(),
    }
}

fn finite(key: &str, what: &str, value: f64) -> Result<f64, EmaError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(invalid(
            key,
            what,
            format_number(value),
            "a finite number (SI)",
        ))
    }
}

impl DistributionSpec {
    /// The distribution this specification describes for `key`, whose nominal value is
    /// `nominal`; errors name the key, the field, its value and the allowed range.
    pub fn resolve(&self, key: &str, nominal: f64) -> Result<Distribution, EmaError> {
        let refuse = |field: &str, present: bool| -> Result<(), EmaError> {
            if present {
                Err(invalid(
                    key,
                    field,
                    "given".into(),
                    &format!("absent for a {} distribution", self.distribution),
                ))
            } else {
                Ok(())
            }
        };
        match self.distribution.as_str() {
            "normal" => {
                refuse("lower", self.lower.is_some())?;
                refuse("upper", self.upper.is_some())?;
                let mean = finite(key, "mean", self.mean.unwrap_or(nominal))?;
                let sigma = match (self.sigma, self.relative_sigma) {
                    (Some(sigma), None) => sigma,
                    (None, Some(relative)) => {
                        if !(relative > 0.0 && relative.is_finite()) {
                            return Err(invalid(
                                key,
                                "relative_sigma",
                                format_number(relative),
                                "finite and > 0",
                            ));
                        }
                        relative * mean.abs()
                    }
                    (Some(_), Some(_)) => {
                        return Err(invalid(
                            key,
                            "sigma",
                            "given with relative_sigma".into(),
                            "one of sigma and relative_sigma",
                        ));
                    }
                    (None, None) => {
                        return Err(invalid(
                            key,
                            "sigma",
                            "missing".into(),
                            "sigma (SI) or relative_sigma for a normal distribution",
                        ));
                    }
                };
                if !(sigma > 0.0 && sigma.is_finite()) {
                    return Err(invalid(
                        key,
                        "sigma",
                        format_number(sigma),
                        "finite and > 0 (SI)",
                    ));
                }
                let truncation = match self.truncate {
                    Some([lower, upper]) => {
                        finite(key, "truncate lower bound", lower)?;
                        finite(key, "truncate upper bound", upper)?;
                        if lower >= upper {
                            return Err(invalid(
                                key,
                                "truncate",
                                format!("[{}, {}]", format_number(lower), format_number(upper)),
                                "[lower, upper] with lower < upper",
                            ));
                        }
                        Some((lower, upper))
                    }
                    None => None,
                };
                Ok(Distribution::Normal {
                    mean,
                    sigma,
                    truncation,
                })
            }
            "uniform" => {
                for (field, present) in [
                    ("mean", self.mean.is_some()),
                    ("sigma", self.sigma.is_some()),
                    ("relative_sigma", self.relative_sigma.is_some()),
                    ("truncate", self.truncate.is_some()),
                ] {
                    refuse(field, present)?;
                }
                let bound = |field: &str, value: Option<f64>| match value {
                    Some(v) => finite(key, field, v),
                    None => Err(invalid(
                        key,
                        field,
                        "missing".into(),
                        "lower and upper (SI) for a uniform distribution",
                    )),
                };
                let lower = bound("lower", self.lower)?;
                let upper = bound("upper", self.upper)?;
                if lower >= upper {
                    return Err(invalid(
                        key,
                        "upper",
                        format_number(upper),
                        &format!("> lower = {}", format_number(lower)),
                    ));
                }
                Ok(Distribution::Uniform { lower, upper })
            }
            other => Err(invalid(
                key,
                "distribution",
                other.to_owned(),
                "normal | uniform",
            )),
        }
    }
}

impl ToleranceSet {
    /// The tolerances of `entries` (dotted key, specification), each key a numeric parameter
    /// of `base`, whose values are the nominal means. Keys are kept in sorted order.
    pub fn new(
        entries: impl IntoIterator<Item = (String, DistributionSpec)>,
        base: &EmaParameters,
    ) -> Result<Self, EmaError> {
        Self::for_sets(entries, &ParameterSets::single(*base))
    }

    /// As [`ToleranceSet::new`] for the parameter sets of a design: keys are scoped
    /// (`right.prsm.clearance`).
    pub fn for_sets(
        entries: impl IntoIterator<Item = (String, DistributionSpec)>,
        base: &ParameterSets,
    ) -> Result<Self, EmaError> {
        let sorted: BTreeMap<String, DistributionSpec> = entries.into_iter().collect();
        if sorted.is_empty() {
            return Err(EmaError::InvalidOption {
                name: "tolerances".into(),
                value: "none".into(),
                allowed: "at least one parameter with a distribution".into(),
            });
        }
        let mut tolerances = Vec::with_capacity(sorted.len());
        for (key, spec) in sorted {
            let nominal = base.number(&key)?;
            let distribution = spec.resolve(&key, nominal)?;
            tolerances.push(Tolerance {
                key_hash: key_hash(&key),
                key,
                distribution,
            });
        }
        Ok(Self { tolerances })
    }

    /// The tolerances of a TOML document: one table per dotted key, quoted
    /// (`["prsm.clearance"]`), holding a [`DistributionSpec`].
    pub fn from_toml_str(text: &str, base: &EmaParameters) -> Result<Self, EmaError> {
        Self::from_toml_str_for(text, &ParameterSets::single(*base))
    }

    /// As [`ToleranceSet::from_toml_str`] for the parameter sets of a design.
    pub fn from_toml_str_for(text: &str, base: &ParameterSets) -> Result<Self, EmaError> {
        let entries: BTreeMap<String, DistributionSpec> =
            toml::from_str(text).map_err(|e| EmaError::Toml {
                message: e.to_string(),
            })?;
        Self::for_sets(entries, base)
    }

    /// The tolerances of a TOML file (see [`ToleranceSet::from_toml_str`]) of at most
    /// [`crate::parameters::MAX_PARAMETER_FILE_BYTES`]; errors of its content do not name
    /// the file (the caller does).
    pub fn from_path(path: &std::path::Path, base: &EmaParameters) -> Result<Self, EmaError> {
        Self::from_path_for(path, &ParameterSets::single(*base))
    }

    /// As [`ToleranceSet::from_path`] for the parameter sets of a design.
    pub fn from_path_for(path: &std::path::Path, base: &ParameterSets) -> Result<Self, EmaError> {
        let name = path.display().to_string();
        let file = crate::input::open_regular_file(path, "tolerance file")?;
        let mut text = String::new();
        use std::io::Read as _;
        let limit = crate::parameters::MAX_PARAMETER_FILE_BYTES;
        let io = |source| EmaError::Io {
            path: format!("tolerance file {name}"),
            source,
        };
        // One byte past the limit is read, so that a longer file is refused, not cut.
        crate::input::DeadlineReader::new(file)
            .take(limit + 1)
            .read_to_string(&mut text)
            .map_err(io)?;
        if text.len() as u64 > limit {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "larger than {limit} bytes, the limit for a tolerance file (refused, not cut)"
                ),
            )));
        }
        Self::from_toml_str_for(&text, base)
    }

    /// The tolerances, in key order.
    pub fn tolerances(&self) -> &[Tolerance] {
        &self.tolerances
    }

    /// The dotted keys, in the order of the drawn values.
    pub fn keys(&self) -> Vec<String> {
        self.tolerances.iter().map(|t| t.key.clone()).collect()
    }

    /// The values of sample `index` under `seed`, in key order: a pure function of the three.
    ///
    /// # Errors
    /// A truncated normal with no draw inside its bounds in [`MAX_TRUNCATION_ATTEMPTS`].
    pub fn draw(&self, seed: u64, index: u64) -> Result<Vec<f64>, EmaError> {
        self.tolerances
            .iter()
            .map(|t| t.draw(seed, index))
            .collect()
    }

    /// The parameters of a sample: `base` with `values` (in key order), validated as a whole
    /// (two draws that are only valid together are accepted).
    pub fn sample_parameters(
        &self,
        base: &EmaParameters,
        values: &[f64],
    ) -> Result<EmaParameters, EmaError> {
        Ok(*self
            .sample_sets(&ParameterSets::single(*base), values)?
            .get("")?)
    }

    /// The parameter sets of a sample: `base` with `values` (in key order), each set
    /// validated as a whole (two draws that are only valid together are accepted).
    pub fn sample_sets(
        &self,
        base: &ParameterSets,
        values: &[f64],
    ) -> Result<ParameterSets, EmaError> {
        let mut sets = base.clone();
        let scopes: Vec<String> = base.scopes().map(str::to_owned).collect();
        for scope in scopes {
            // Dotted TOML keys; `{:e}` is the shortest text that reads back as the same f64.
            let document: String = self
                .tolerances
                .iter()
                .zip(values)
                .filter_map(|(t, v)| {
                    let (set, local) = base.split_key(&t.key).ok()?;
                    (set == scope).then(|| format!("{local} = {v:e}\n"))
                })
                .collect();
            if document.is_empty() {
                continue;
            }
            sets.get_mut(&scope)?
                .merge_toml_str(&document)
                .map_err(|e| without_location(e).scoped(&scope))?;
        }
        Ok(sets)
    }
}

/// The error itself, without the line and column of the document the draws were written to
/// (which the user never sees).
fn without_location(error: EmaError) -> EmaError {
    match error {
        EmaError::ParameterFile { error, .. } => without_location(*error),
        other => other,
    }
}

impl Tolerance {
    /// The value of sample `index` under `seed`.
    pub fn draw(&self, seed: u64, index: u64) -> Result<f64, EmaError> {
        let uniform = |counter: u64| unit_interval(seed, index, self.key_hash, counter);
        match self.distribution {
            Distribution::Uniform { lower, upper } => {
                Ok(lower + (upper - lower) * (uniform(0) - f64::EPSILON / 4.0).max(0.0))
            }
            Distribution::Normal {
                mean,
                sigma,
                truncation,
            } => {
                for attempt in 0..MAX_TRUNCATION_ATTEMPTS {
                    // Box–Muller on two independent uniforms in (0, 1).
                    let (u1, u2) = (uniform(2 * attempt), uniform(2 * attempt + 1));
                    let standard = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    let value = mean + sigma * standard;
                    match truncation {
                        Some((lower, upper)) if !(lower..=upper).contains(&value) => continue,
                        _ => return Ok(value),
                    }
                }
                let (lower, upper) = truncation.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                Err(invalid(
                    &self.key,
                    "truncate",
                    format!("[{}, {}]", format_number(lower), format_number(upper)),
                    &format!(
                        "bounds that hold a draw of N({}, {}²) within {MAX_TRUNCATION_ATTEMPTS} \
                         attempts",
                        format_number(mean),
                        format_number(sigma)
                    ),
                ))
            }
        }
    }
}

/// SplitMix64's output function: a bijection of u64 with full avalanche.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// FNV-1a of the key: the same number on every platform (unlike `std`'s hasher).
fn key_hash(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A uniform number in the open interval (0, 1) from the four counters.
fn unit_interval(seed: u64, index: u64, key: u64, counter: u64) -> f64 {
    let bits = mix(mix(mix(mix(seed) ^ index) ^ key) ^ counter);
    // The top 53 bits, centred in their cell: never 0 (ln) nor 1.
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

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

/// What one successful sample produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleMetrics {
    /// The scenario run.
    pub run: RunReport,
    /// The closed-loop mode in which the surface holds the largest share of the kinetic
    /// energy (`None` if no mode has any there).
    pub surface_mode: Option<Mode>,
}

/// One sample: its index, drawn values (in key order) and outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloSample {
    /// The sample index.
    pub index: u64,
    /// The drawn values, in the order of [`ToleranceSet::keys`], SI (NaN where no value
    /// could be drawn).
    pub values: Vec<f64>,
    /// The metrics, or the error's message.
    pub outcome: Result<SampleMetrics, String>,
}

/// The closed-loop mode with the largest kinetic participation of [`SURFACE_PART`].
pub fn surface_mode(analysis: &ModalAnalysis) -> Option<&Mode> {
    mode_of_part(analysis, SURFACE_PART)
}

/// The closed-loop mode with the largest kinetic participation of the part `part`.
pub fn mode_of_part<'a>(analysis: &'a ModalAnalysis, part: &str) -> Option<&'a Mode> {
    analysis
        .modes
        .iter()
        .filter_map(|mode| {
            let share = mode
                .participation
                .iter()
                .zip(&mode.participation_kinds)
                .find(|((name, _), kind)| {
                    name == part && matches!(kind, ema_solver::linear::EnergyKind::Kinetic)
                })
                .map(|((_, share), _)| *share)?;
            (share > 0.0).then_some((mode, share))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(mode, _)| mode)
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
        Err(_) => vec![f64::NAN; tolerances.tolerances.len()],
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
                        values: vec![f64::NAN; tolerances.tolerances.len()],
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

/// The metric names of a sample of `scenario`, in the order of [`sample_metrics`].
pub fn metric_names(scenario: Scenario) -> Vec<&'static str> {
    let mut names = match scenario {
        Scenario::Step => vec![
            "overshoot_percent",
            "residual_p2p_m",
            "rise_time_s",
            "settling_time_s",
        ],
        Scenario::Profile => vec![
            "max_error_m",
            "relative_error",
            "rms_error_m",
            "peak_current_a",
            "peak_speed_rad_s",
        ],
    };
    names.extend(["surface_mode_hz", "surface_mode_damping", "steps"]);
    names
}

/// A sample's metrics under the names of [`metric_names`]: NaN where a metric is undefined
/// (a rise never reached, no surface mode).
pub fn sample_metrics(metrics: &SampleMetrics) -> Vec<f64> {
    let or_nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let mut values = match metrics.run.metrics {
        Metrics::Step(m) => vec![
            m.overshoot_percent,
            m.residual_p2p_m,
            or_nan(m.rise_time_s),
            or_nan(m.settling_time_s),
        ],
        Metrics::Profile(m) => vec![
            m.max_error_m,
            m.relative_error,
            m.rms_error_m,
            m.peak_current_a,
            m.peak_speed_rad_s,
        ],
    };
    values.push(or_nan(metrics.surface_mode.as_ref().map(|m| m.freq_hz)));
    values.push(or_nan(
        metrics.surface_mode.as_ref().map(|m| m.damping_ratio),
    ));
    values.push(metrics.run.statistics.accepted_steps as f64);
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(text: &str) -> ToleranceSet {
        ToleranceSet::from_toml_str(text, &EmaParameters::default()).unwrap()
    }

    #[test]
    fn draws_are_a_pure_function_of_seed_index_and_key() {
        let tolerances = set(
            "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\n\
             upper = 1e-5\n[\"structure.nut_mass\"]\ndistribution = \"normal\"\n\
             relative_sigma = 0.05\n",
        );
        let a = tolerances.draw(7, 12).unwrap();
        assert_eq!(a, tolerances.draw(7, 12).unwrap());
        assert_ne!(a, tolerances.draw(7, 13).unwrap());
        assert_ne!(a, tolerances.draw(8, 12).unwrap());
        // The two keys are not drawn from the same uniform numbers.
        let u = a[0] / 1e-5;
        let other = set(
            "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\n\
             upper = 1e-5\n",
        );
        assert_eq!(
            other.draw(7, 12).unwrap()[0],
            a[0],
            "a key's draw ignores other keys"
        );
        assert!(u > 0.0 && u < 1.0);
    }

    #[test]
    fn normal_draws_have_the_requested_moments() {
        // 20000 draws: the sample mean is within 4 standard errors (σ/√n) of the mean and the
        // sample standard deviation within 4 of its standard error (σ/√(2n)).
        let tolerances = set("[\"structure.nut_mass\"]\ndistribution = \"normal\"\n\
             mean = 2.0\nsigma = 0.1\n");
        let n = 20_000u64;
        let draws: Vec<f64> = (0..n).map(|i| tolerances.draw(3, i).unwrap()[0]).collect();
        let mean = draws.iter().sum::<f64>() / n as f64;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let nf = n as f64;
        assert!((mean - 2.0).abs() < 4.0 * 0.1 / nf.sqrt(), "mean {mean}");
        assert!(
            (var.sqrt() - 0.1).abs() < 4.0 * 0.1 / (2.0 * nf).sqrt(),
            "sd {}",
            var.sqrt()
        );
        // Symmetry: as many draws above the mean as below, within 4 binomial sd.
        let above = draws.iter().filter(|x| **x > 2.0).count() as f64;
        assert!((above - nf / 2.0).abs() < 4.0 * (nf / 4.0).sqrt());
    }

    #[test]
    fn uniform_and_truncated_draws_stay_in_their_bounds() {
        let tolerances = set(
            "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 1e-6\n\
             upper = 3e-6\n[\"structure.nut_mass\"]\ndistribution = \"normal\"\nmean = 2.0\n\
             sigma = 1.0\ntruncate = [1.9, 2.3]\n",
        );
        let mut below_mid = 0;
        for i in 0..4000 {
            let v = tolerances.draw(1, i).unwrap();
            assert!((1e-6..3e-6).contains(&v[0]));
            assert!((1.9..=2.3).contains(&v[1]));
            if v[0] < 2e-6 {
                below_mid += 1;
            }
        }
        // Uniform: half below the midpoint, within 4 binomial sd (√(4000/4) ≈ 31.6).
        assert!(
            (below_mid as f64 - 2000.0).abs() < 4.0 * 31.7,
            "{below_mid}"
        );
    }

    #[test]
    fn a_truncation_holding_nothing_fails_the_draw_with_its_bounds() {
        let tolerances = set(
            "[\"structure.nut_mass\"]\ndistribution = \"normal\"\nmean = 2.0\n\
             sigma = 0.01\ntruncate = [5.0, 6.0]\n",
        );
        let message = tolerances.draw(0, 0).unwrap_err().to_string();
        assert!(
            message.contains("structure.nut_mass") && message.contains("[5, 6]"),
            "{message}"
        );
    }

    #[test]
    fn bad_specifications_name_key_field_value_and_range() {
        let base = EmaParameters::default();
        let cases = [
            (
                "[\"prsm.clearance\"]\ndistribution = \"normal\"\nsigma = -1.0\n",
                ["prsm.clearance", "sigma", "-1"],
            ),
            (
                "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 2.0\nupper = 1.0\n",
                ["prsm.clearance", "upper", "> lower = 2"],
            ),
            (
                "[\"prsm.clearance\"]\ndistribution = \"lognormal\"\nsigma = 1.0\n",
                ["prsm.clearance", "distribution", "normal | uniform"],
            ),
            (
                "[\"prsm.clearence\"]\ndistribution = \"normal\"\nsigma = 1.0\n",
                ["prsm.clearence", "prsm.clearance", "unknown"],
            ),
        ];
        for (text, needles) in cases {
            let message = ToleranceSet::from_toml_str(text, &base)
                .unwrap_err()
                .to_string();
            for needle in needles {
                assert!(message.contains(needle), "`{needle}` not in: {message}");
            }
        }
    }

    #[test]
    fn a_normal_defaults_to_the_nominal_mean() {
        let base = EmaParameters::default();
        let tolerances = set("[\"structure.nut_mass\"]\ndistribution = \"normal\"\n\
             relative_sigma = 0.1\n");
        let nominal = base.number("structure.nut_mass").unwrap();
        match tolerances.tolerances()[0].distribution {
            Distribution::Normal { mean, sigma, .. } => {
                assert_eq!(mean, nominal);
                assert!((sigma - 0.1 * nominal).abs() <= 1e-15 * nominal);
            }
            Distribution::Uniform { .. } => panic!("expected a normal"),
        }
    }

    #[test]
    fn samples_do_not_depend_on_the_range_or_the_threads_they_ran_in() {
        let base = EmaParameters::default();
        let tolerances = set(
            "[\"prsm.clearance\"]\ndistribution = \"uniform\"\nlower = 0.0\n\
             upper = 2e-5\n[\"structure.transmission_stiffness\"]\ndistribution = \"normal\"\n\
             relative_sigma = 0.1\n",
        );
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
        let tolerances = set(
            "[\"structure.nut_mass\"]\ndistribution = \"normal\"\nmean = 0.0\n\
             sigma = 1.0\n",
        );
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

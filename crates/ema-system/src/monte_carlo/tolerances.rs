//! A study's tolerances: one distribution per dotted parameter key, read from a tolerance
//! file, and each sample's draw of them over a base parameter set.

use super::distributions::{Distribution, DistributionSpec, MAX_TRUNCATION_ATTEMPTS, invalid};
use super::rng::{key_hash, unit_interval};
use crate::design::ParameterSets;
use crate::error::{EmaError, format_number};
use crate::parameters::EmaParameters;
use std::collections::BTreeMap;

/// One parameter's tolerance: its dotted key and its distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerance {
    /// Dotted parameter key (`prsm.contact_stiffness`).
    pub key: String,
    /// How it is drawn.
    pub distribution: Distribution,
    key_hash: u64,
}

/// The tolerances of a study, in key order (the order of [`MonteCarloSample::values`](super::MonteCarloSample::values)).
#[derive(Debug, Clone, PartialEq)]
pub struct ToleranceSet {
    tolerances: Vec<Tolerance>,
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
}

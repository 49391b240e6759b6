//! The article's quick estimate of the first structural mode: springs in series carrying one
//! mass.
//!
//! ```text
//! 1/Keq = 1/K_Z1 + 1/K_Z2 + 1/K_Z3,      f = √(Keq/m) / 2π
//! ```
//!
//! It treats the anchorage, transmission and nut–rod springs as one spring holding the surface
//! mass against a rigid motor. It slightly over-estimates the first mode of the real chain
//! because it leaves out the screw–nut contact stiffness, which is one more spring in series
//! (making the chain softer), and the housing, nut and rod masses, which add inertia; both
//! lower the true frequency. For K_Z1 = K_Z2 = 1e7 N/m, K_Z3 = 1e8 N/m and m = 2000 kg it
//! gives 7.77 Hz (the article quotes "around 7.75 Hz").

use thiserror::Error;

/// Why a series stiffness cannot be formed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum SeriesStiffnessError {
    /// No spring was given.
    #[error("series stiffness of no springs: give at least one stiffness")]
    Empty,
    /// A stiffness is zero, negative or not finite.
    #[error("stiffness #{index} = {value} is out of range: allowed finite and > 0 N/m")]
    NotPositive {
        /// Position of the bad value in the slice.
        index: usize,
        /// The bad value, N/m.
        value: f64,
    },
}

/// The stiffness of springs in series, `Keq = 1 / Σ(1/K_i)` (N/m).
///
/// Errors, instead of a meaningless number, for an empty slice or any stiffness that is not
/// finite and > 0.
///
/// ```
/// use ema_structure::series_stiffness;
/// let keq = series_stiffness(&[1e7, 1e7, 1e8])?;
/// assert!((keq - 1.0 / 2.1e-7).abs() < 1e-6);
/// assert!(series_stiffness(&[]).is_err());
/// # Ok::<(), ema_structure::SeriesStiffnessError>(())
/// ```
pub fn series_stiffness(stiffnesses: &[f64]) -> Result<f64, SeriesStiffnessError> {
    if stiffnesses.is_empty() {
        return Err(SeriesStiffnessError::Empty);
    }
    let mut compliance = 0.0;
    for (index, &value) in stiffnesses.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(SeriesStiffnessError::NotPositive { index, value });
        }
        compliance += 1.0 / value;
    }
    Ok(1.0 / compliance)
}

/// The natural frequency `√(K/m) / 2π` in Hz of a mass `mass` (kg) on a spring `stiffness`
/// (N/m). Returns NaN unless both are finite and > 0 (no panic).
pub fn resonance_estimate_hz(stiffness: f64, mass: f64) -> f64 {
    let valid = |x: f64| x.is_finite() && x > 0.0;
    if valid(stiffness) && valid(mass) {
        (stiffness / mass).sqrt() / core::f64::consts::TAU
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::StructureParameters;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// The article's number, from the formula: K_Z1 = K_Z2 = 1e7, K_Z3 = 1e8, m = J/arm².
    #[test]
    fn article_resonance_is_7_77_hz() {
        let p = StructureParameters {
            anchorage_stiffness: 1e7,
            transmission_stiffness: 1e7,
            ..StructureParameters::default()
        };
        let keq = series_stiffness(&[
            p.anchorage_stiffness,
            p.transmission_stiffness,
            p.nut_rod_stiffness,
        ])
        .unwrap();
        let f = resonance_estimate_hz(keq, p.surface_mass());
        assert_eq!(format!("{f:.2}"), "7.77");
        let expected =
            (1.0f64 / (2.0 / 1e7 + 1.0 / 1e8) / 2000.0).sqrt() / (2.0 * std::f64::consts::PI);
        assert_relative_eq!(f, expected, max_relative = 1e-12);
    }

    #[test]
    fn bad_input_is_a_typed_error_or_nan() {
        assert_eq!(series_stiffness(&[]), Err(SeriesStiffnessError::Empty));
        assert_eq!(
            series_stiffness(&[1e7, 0.0]),
            Err(SeriesStiffnessError::NotPositive {
                index: 1,
                value: 0.0
            })
        );
        assert!(matches!(
            series_stiffness(&[f64::NAN]),
            Err(SeriesStiffnessError::NotPositive { index: 0, .. })
        ));
        assert!(
            series_stiffness(&[-1.0])
                .unwrap_err()
                .to_string()
                .contains("#0")
        );
        assert!(resonance_estimate_hz(-1.0, 1.0).is_nan());
        assert!(resonance_estimate_hz(1.0, 0.0).is_nan());
        assert_eq!(series_stiffness(&[3.0]), Ok(3.0));
    }

    #[test]
    fn single_spring_frequency() {
        // k/m = (2π)² → 1 Hz.
        let k = 4.0 * std::f64::consts::PI.powi(2);
        assert_relative_eq!(resonance_estimate_hz(k, 1.0), 1.0, max_relative = 1e-15);
    }

    proptest! {
        #[test]
        fn equal_springs_give_k_over_n(k in 1e3f64..1e10, n in 1usize..10) {
            let keq = series_stiffness(&vec![k; n]).unwrap();
            prop_assert!((keq - k / n as f64).abs() <= 1e-12 * k);
        }

        /// The softest spring dominates: min/n ≤ Keq ≤ min.
        #[test]
        fn dominated_by_the_softest(ks in proptest::collection::vec(1e3f64..1e10, 1..8)) {
            let keq = series_stiffness(&ks).unwrap();
            let softest = ks.iter().copied().fold(f64::INFINITY, f64::min);
            prop_assert!(keq <= softest * (1.0 + 1e-12));
            prop_assert!(keq >= softest / ks.len() as f64 * (1.0 - 1e-12));
        }
    }
}

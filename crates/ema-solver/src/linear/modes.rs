//! Eigen-analysis of A: modes (complex-conjugate pairs) with frequency, damping and energy
//! participation, and real poles with time constants.

use std::f64::consts::PI;

use faer::{Mat, c64};

use super::dense::{Dense, balance};
use super::error::LinearError;
use super::state_space::StateSpace;

/// Which energy an [`EnergyTerm`] measures; participation shares are normalised per kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnergyKind {
    /// `½ m v²` of a mass or `½ J ω²` of an inertia (weights on velocity states).
    Kinetic,
    /// `½ k δ²` of a spring (weights on position states forming the deflection δ).
    Strain,
}

/// One energy-storing part of the model, for participation: the energy of the part in a mode
/// with (complex) shape `v` is
///
/// ```text
/// E = ½ · coefficient · |Σ_k w_k v_k|²      for (k, w_k) in combination
/// ```
///
/// For a mass `m` whose velocity is state `i`: `coefficient = m`, `combination = [(i, 1.0)]`.
/// For a spring `k` between positions `i` and `j` (deflection `x_j − x_i`, possibly through
/// a ratio, e.g. `r θ − x` for a screw): `coefficient = k`, `combination = [(j, 1.0), (i, -1.0)]`.
///
/// The modal response is `x(t) = Re(v e^{λt})`; over a period of a lightly damped mode the
/// time average of `(Σ w_k x_k)²` is `½|Σ w_k v_k|²`, so `E` is proportional to the
/// time-averaged energy of the part. The proportionality factor and the arbitrary scale of
/// the eigenvector cancel in the shares.
///
/// Naming: `part` is the caller's name for the physical element (e.g. `"surface"`,
/// `"anchorage"`). Terms with the same `part` *and* the same kind are summed into one share
/// (a part made of several springs); the same `part` under both kinds gives two distinct
/// entries (e.g. `"screw"` for the nut's kinetic energy and the screw's strain energy),
/// told apart by [`Mode::participation_kinds`] or read with [`Mode::kinetic_share`] /
/// [`Mode::strain_share`].
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyTerm {
    /// Name of the physical part, chosen by the caller.
    pub part: String,
    /// Kinetic or strain.
    pub kind: EnergyKind,
    /// Mass, inertia or stiffness; finite and ≥ 0.
    pub coefficient: f64,
    /// `(state index, weight)` pairs whose weighted sum is the velocity or the deflection.
    pub combination: Vec<(usize, f64)>,
}

impl EnergyTerm {
    /// Kinetic energy `½ m v²` of `part`, whose velocity is state `velocity_state`.
    pub fn kinetic(part: impl Into<String>, mass: f64, velocity_state: usize) -> Self {
        Self {
            part: part.into(),
            kind: EnergyKind::Kinetic,
            coefficient: mass,
            combination: vec![(velocity_state, 1.0)],
        }
    }

    /// Strain energy `½ k δ²` of `part`, with deflection `δ = Σ w_k x_k`.
    pub fn strain(part: impl Into<String>, stiffness: f64, deflection: Vec<(usize, f64)>) -> Self {
        Self {
            part: part.into(),
            kind: EnergyKind::Strain,
            coefficient: stiffness,
            combination: deflection,
        }
    }
}

/// One oscillatory mode: a complex-conjugate pair `λ, λ̄` of eigenvalues of A, reported by the
/// member with positive imaginary part. It serialises as its frequencies, damping ratio and
/// participation (`{part: share}`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Natural (undamped) frequency `|λ| / 2π`, Hz.
    pub freq_hz: f64,
    /// Damping ratio `ζ = −Re λ / |λ|`; negative means the mode grows (unstable).
    pub damping_ratio: f64,
    /// Damped frequency `Im λ / 2π`, Hz (the frequency the free response oscillates at).
    pub damped_freq_hz: f64,
    /// The eigenvalue `λ` with `Im λ > 0`, rad/s.
    #[serde(skip)]
    pub eigenvalue: c64,
    /// `(part, share)`: the fraction of the mode's kinetic energy in each kinetic part, then
    /// the fraction of its strain energy in each strain part. Shares of one kind sum to 1
    /// (or are all 0 if the mode has no energy of that kind). Empty if no energy terms were
    /// given.
    #[serde(serialize_with = "share_by_part")]
    pub participation: Vec<(String, f64)>,
    /// The kind of each entry of `participation`, in the same order.
    #[serde(skip)]
    pub participation_kinds: Vec<EnergyKind>,
    /// Eigenvector in the model's state coordinates, scaled so that its largest-magnitude
    /// entry is exactly 1 (entries of different units are compared as plain numbers).
    #[serde(skip)]
    pub shape: Vec<c64>,
}

/// The participation as a map from each part to its share.
fn share_by_part<S: serde::Serializer>(
    participation: &[(String, f64)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    serializer.collect_map(participation.iter().map(|(part, share)| (part, share)))
}

impl Mode {
    /// The share of `kind` energy that lies in `part`, if such a term was given.
    pub fn share(&self, kind: EnergyKind, part: &str) -> Option<f64> {
        self.participation
            .iter()
            .zip(&self.participation_kinds)
            .find(|((name, _), k)| **k == kind && name == part)
            .map(|((_, share), _)| *share)
    }

    /// Shorthand for [`Mode::share`] with [`EnergyKind::Kinetic`].
    pub fn kinetic_share(&self, part: &str) -> Option<f64> {
        self.share(EnergyKind::Kinetic, part)
    }

    /// Shorthand for [`Mode::share`] with [`EnergyKind::Strain`].
    pub fn strain_share(&self, part: &str) -> Option<f64> {
        self.share(EnergyKind::Strain, part)
    }
}

/// A real eigenvalue of A.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RealPole {
    /// The eigenvalue, 1/s.
    pub eigenvalue: f64,
    /// `−1/λ` for a stable pole (`λ < 0`), s. `None` when `λ` is zero within tolerance (an
    /// integrator or rigid-body motion: no decay) or positive (unstable: `1/λ` would be a
    /// growth time, not a time constant).
    pub time_constant_s: Option<f64>,
}

/// The result of [`modal_analysis`].
#[derive(Clone, Debug, PartialEq)]
pub struct ModalAnalysis {
    /// Oscillatory modes, by increasing natural frequency.
    pub modes: Vec<Mode>,
    /// Real poles, by increasing `|λ|` (slowest first).
    pub real_poles: Vec<RealPole>,
}

/// A growth rate is taken as zero up to this fraction of the largest `|λ|`: the real part of a
/// computed eigenvalue carries round-off of about `ε‖A‖`, and a rigid-body or integrator pole
/// at zero must not read as unstable.
const GROWTH_TOLERANCE: f64 = 1e-9;

impl ModalAnalysis {
    /// The eigenvalues with a positive real part (beyond round-off): motions that grow as
    /// `e^{Re λ·t}`. One entry per oscillatory mode (its `Im λ > 0` member) and per real pole,
    /// fastest growth first.
    pub fn unstable_eigenvalues(&self) -> Vec<c64> {
        let largest = self
            .modes
            .iter()
            .map(|m| m.eigenvalue.norm())
            .chain(self.real_poles.iter().map(|p| p.eigenvalue.abs()))
            .fold(0.0_f64, f64::max);
        let tolerance = GROWTH_TOLERANCE * largest;
        let mut unstable: Vec<c64> = self
            .modes
            .iter()
            .map(|m| m.eigenvalue)
            .chain(self.real_poles.iter().map(|p| c64::new(p.eigenvalue, 0.0)))
            .filter(|lambda| lambda.re > tolerance || !lambda.re.is_finite())
            .collect();
        unstable.sort_by(|a, b| b.re.total_cmp(&a.re));
        unstable
    }

    /// Whether no eigenvalue has a positive real part ([`ModalAnalysis::unstable_eigenvalues`]
    /// is empty): only then do damping ratios, time constants and stability margins describe
    /// motions that stay bounded.
    pub fn is_stable(&self) -> bool {
        self.unstable_eigenvalues().is_empty()
    }
}

/// An eigenvalue is taken as real when `|Im λ| ≤ PAIR_TOLERANCE · |λ|`: a damping ratio within
/// 1e-18 of 1 is critical damping, and round-off can split such a pair either way.
const PAIR_TOLERANCE: f64 = 1e-9;

/// An eigenvalue is taken as zero when `|λ| ≤ ZERO_TOLERANCE_FACTOR · n · ε · ‖A‖_F` (A
/// balanced): a simple eigenvalue is computed to about `ε‖A‖`, and a zero of A sits there.
const ZERO_TOLERANCE_FACTOR: f64 = 100.0;

/// Eigenvalues of A sorted into oscillatory modes and real poles, with energy participation.
///
/// A is first balanced (a diagonal similarity by powers of two, exact, which improves the
/// accuracy of the eigenvalues of badly scaled models), then decomposed with faer's
/// non-symmetric eigen-solver (`Mat::eigen`, real Schur form). Eigenvectors are mapped back
/// to the model's coordinates.
///
/// Classification, in order:
/// * `|λ| ≤ 100·n·ε·‖A‖_F` → real pole at zero (eigenvalue reported as `Re λ`);
/// * `|Im λ| ≤ 1e-9·|λ|` → real pole `Re λ`;
/// * otherwise the eigenvalues with `Im λ > 0` become modes, each averaged with its closest
///   conjugate partner from those with `Im λ < 0`, so that the two members of a pair that
///   round-off made slightly asymmetric give one mode.
///
/// A repeated zero eigenvalue with a Jordan block (a free rigid body: position and velocity)
/// is perturbed by round-off to about `√ε‖A‖` and may then appear as two tiny real poles or
/// a mode at a tiny frequency; clamp such states ([`StateSpace::clamp_states`]) or remove
/// inert ones ([`StateSpace::remove_inert_states`]) first.
///
/// Participation: see [`EnergyTerm`]; for each mode, the shares are the term energies
/// divided by the total of their kind.
///
/// Errors on inconsistent sizes, non-finite entries, an energy term with an out-of-range
/// state index or a negative/non-finite coefficient or weight, and solver non-convergence.
pub fn modal_analysis(
    ss: &StateSpace,
    energy: &[EnergyTerm],
) -> Result<ModalAnalysis, LinearError> {
    ss.validate_finite()?;
    let n = ss.state_count();
    check_energy_terms(energy, n)?;
    if n == 0 {
        return Ok(ModalAnalysis {
            modes: Vec::new(),
            real_poles: Vec::new(),
        });
    }

    let mut balanced = Dense::from_mat(&ss.a);
    let scale = balance(&mut balanced);
    let a = Mat::from_fn(n, n, |i, j| balanced.at(i, j));
    let evd = a.eigen().map_err(|e| LinearError::EigenDecomposition {
        size: n,
        reason: format!("{e:?}"),
    })?;
    let values: Vec<c64> = (0..n).map(|i| evd.S()[i]).collect();
    let vectors = evd.U();
    let zero_tolerance = ZERO_TOLERANCE_FACTOR * (n as f64) * f64::EPSILON * balanced.norm();

    let mut real_poles = Vec::new();
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for (i, &lambda) in values.iter().enumerate() {
        let magnitude = lambda.norm();
        if magnitude <= zero_tolerance || lambda.im.abs() <= PAIR_TOLERANCE * magnitude {
            let eigenvalue = lambda.re;
            let time_constant_s =
                (magnitude > zero_tolerance && eigenvalue < 0.0).then(|| -1.0 / eigenvalue);
            real_poles.push(RealPole {
                eigenvalue,
                time_constant_s,
            });
        } else if lambda.im > 0.0 {
            upper.push(i);
        } else {
            lower.push(i);
        }
    }

    let mut used = vec![false; lower.len()];
    let mut modes = Vec::with_capacity(upper.len());
    for &i in &upper {
        let lambda = values[i];
        // Closest unused conjugate partner.
        let partner = lower
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, &j)| (k, (values[j].conj() - lambda).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let eigenvalue = match partner {
            Some((k, _)) => {
                used[k] = true;
                (lambda + values[lower[k]].conj()) * 0.5
            }
            None => lambda,
        };
        let shape = normalised_shape((0..n).map(|r| vectors[(r, i)] * scale[r]).collect());
        let (participation, participation_kinds) = participation(energy, &shape);
        let magnitude = eigenvalue.norm();
        modes.push(Mode {
            freq_hz: magnitude / (2.0 * PI),
            damping_ratio: -eigenvalue.re / magnitude,
            damped_freq_hz: eigenvalue.im / (2.0 * PI),
            eigenvalue,
            participation,
            participation_kinds,
            shape,
        });
    }

    modes.sort_by(|x, y| x.freq_hz.total_cmp(&y.freq_hz));
    real_poles.sort_by(|x, y| x.eigenvalue.abs().total_cmp(&y.eigenvalue.abs()));
    Ok(ModalAnalysis { modes, real_poles })
}

fn check_energy_terms(energy: &[EnergyTerm], n: usize) -> Result<(), LinearError> {
    for term in energy {
        let invalid = |reason: String| LinearError::InvalidEnergyTerm {
            part: term.part.clone(),
            reason,
        };
        if !(term.coefficient.is_finite() && term.coefficient >= 0.0) {
            return Err(invalid(format!(
                "coefficient must be finite and ≥ 0, not {}",
                term.coefficient
            )));
        }
        for &(index, weight) in &term.combination {
            if index >= n {
                return Err(invalid(format!(
                    "state index {index} is out of range (the model has {n} states)"
                )));
            }
            if !weight.is_finite() {
                return Err(invalid(format!(
                    "weight on state {index} is not finite ({weight})"
                )));
            }
        }
    }
    Ok(())
}

/// Divides by the largest-magnitude entry, which makes that entry exactly 1.
fn normalised_shape(mut v: Vec<c64>) -> Vec<c64> {
    let pivot = v
        .iter()
        .copied()
        .max_by(|x, y| x.norm().total_cmp(&y.norm()));
    if let Some(pivot) = pivot.filter(|p| p.norm() > 0.0) {
        for x in &mut v {
            *x /= pivot;
        }
    }
    v
}

/// Shares per (kind, part): kinetic entries first, then strain, in order of first appearance.
fn participation(energy: &[EnergyTerm], shape: &[c64]) -> (Vec<(String, f64)>, Vec<EnergyKind>) {
    let energies: Vec<f64> = energy
        .iter()
        .map(|term| {
            let combined: c64 = term
                .combination
                .iter()
                .map(|&(k, w)| shape[k] * w)
                .fold(c64::new(0.0, 0.0), |acc, x| acc + x);
            0.5 * term.coefficient * combined.norm_sqr()
        })
        .collect();
    let mut entries = Vec::new();
    let mut kinds = Vec::new();
    for kind in [EnergyKind::Kinetic, EnergyKind::Strain] {
        let total: f64 = energy
            .iter()
            .zip(&energies)
            .filter(|(t, _)| t.kind == kind)
            .map(|(_, e)| e)
            .sum();
        let first = entries.len();
        for (term, e) in energy.iter().zip(&energies).filter(|(t, _)| t.kind == kind) {
            // A mode with no energy of this kind gets zero shares rather than 0/0.
            let share = if total > 0.0 { e / total } else { 0.0 };
            let existing: Option<&mut (String, f64)> = entries[first..]
                .iter_mut()
                .find(|(name, _): &&mut (String, f64)| *name == term.part);
            match existing {
                Some(entry) => entry.1 += share,
                None => {
                    entries.push((term.part.clone(), share));
                    kinds.push(kind);
                }
            }
        }
    }
    (entries, kinds)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(a: Mat<f64>) -> StateSpace {
        let n = a.nrows();
        StateSpace::new(
            a,
            Mat::zeros(n, 0),
            Mat::zeros(0, n),
            Mat::zeros(0, 0),
            (0..n).map(|i| format!("x{i}")).collect(),
            Vec::new(),
            Vec::new(),
        )
        .unwrap()
    }

    #[test]
    fn real_poles_and_integrator() {
        // diag(0, -2, 3): an integrator, a stable pole, an unstable pole.
        let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (1, 1) => -2.0,
            (2, 2) => 3.0,
            _ => 0.0,
        });
        let result = modal_analysis(&model(a), &[]).unwrap();
        assert!(result.modes.is_empty());
        let poles = &result.real_poles;
        assert_eq!(poles.len(), 3);
        assert_eq!(poles[0].eigenvalue.abs(), 0.0);
        assert_eq!(poles[0].time_constant_s, None);
        assert!((poles[1].eigenvalue + 2.0).abs() < 1e-14);
        assert!((poles[1].time_constant_s.unwrap() - 0.5).abs() < 1e-14);
        assert!((poles[2].eigenvalue - 3.0).abs() < 1e-14);
        assert_eq!(poles[2].time_constant_s, None);
        // Only the growing pole is unstable; the integrator at zero is not.
        let unstable = result.unstable_eigenvalues();
        assert_eq!(unstable.len(), 1);
        assert!((unstable[0].re - 3.0).abs() < 1e-14);
        assert!(!result.is_stable());
    }

    #[test]
    fn a_growing_oscillation_is_unstable_and_a_decaying_one_is_not() {
        // λ = σ ± i: x' = σx + v, v' = −x + σv.
        for (sigma, stable) in [(-0.1, true), (0.0, true), (0.2, false)] {
            let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
                (0, 0) | (1, 1) => sigma,
                (0, 1) => 1.0,
                _ => -1.0,
            });
            let result = modal_analysis(&model(a), &[]).unwrap();
            assert_eq!(result.is_stable(), stable, "σ = {sigma}");
            if !stable {
                let unstable = result.unstable_eigenvalues();
                assert_eq!(unstable.len(), 1);
                assert!((unstable[0].re - sigma).abs() < 1e-12);
                assert!((unstable[0].im - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn same_part_in_both_kinds_stays_distinct() {
        // Oscillator x' = v, v' = -x: kinetic and strain energy of "spring-mass" are equal.
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => 1.0,
            (1, 0) => -1.0,
            _ => 0.0,
        });
        let terms = [
            EnergyTerm::kinetic("body", 1.0, 1),
            EnergyTerm::strain("body", 1.0, vec![(0, 1.0)]),
        ];
        let result = modal_analysis(&model(a), &terms).unwrap();
        let mode = &result.modes[0];
        assert_eq!(mode.participation.len(), 2);
        assert_eq!(mode.kinetic_share("body"), Some(1.0));
        assert_eq!(mode.strain_share("body"), Some(1.0));
        assert_eq!(
            mode.participation_kinds,
            vec![EnergyKind::Kinetic, EnergyKind::Strain]
        );
    }

    #[test]
    fn bad_energy_terms_are_rejected() {
        let a = Mat::from_fn(1, 1, |_, _| -1.0);
        let err =
            modal_analysis(&model(a.clone()), &[EnergyTerm::kinetic("m", 1.0, 3)]).unwrap_err();
        assert!(matches!(err, LinearError::InvalidEnergyTerm { ref part, .. } if part == "m"));
        let err = modal_analysis(&model(a), &[EnergyTerm::kinetic("m", -1.0, 0)]).unwrap_err();
        assert!(err.to_string().contains("coefficient"), "{err}");
    }
}

//! Linearisation of any [`InputOutputSystem`] about an operating point by central
//! differences. A declared model ([`crate::model::Model::linearise`]) has exact Jacobians
//! instead; this is the tool for systems written by hand, and the cross-check of the exact
//! ones.

use faer::Mat;

use super::error::{LinearError, SignalKind, StateSpaceMatrix};
use super::state_space::StateSpace;
use crate::system::InputOutputSystem;

/// Step control for central-difference linearisation.
///
/// The step for variable `i` (a state or an input) is
///
/// ```text
/// h_i = max( relative_step · max(|v_i|, scale_i),  absolute_step )
/// ```
///
/// where `v_i` is its operating-point value and `scale_i` its typical magnitude: the entry of
/// `state_scales` / `input_scales` when given, `1.0` (in the variable's own SI unit) when not.
/// The scale is what makes one relative step right for variables of very different sizes: a
/// rod position whose interesting range is micrometres (`scale = 1e-6` m), a current of amperes
/// (`1.0`), a force state of `1e4` N — at an operating point of all zeros, `|v_i|` alone would
/// give no step at all, and a common absolute step would be far too coarse for the first and
/// far too fine (rounding-dominated) for the last.
///
/// The default `relative_step` is `ε^(1/3) ≈ 6.06e-6` (ε the f64 machine epsilon), which
/// balances the `O(h²)` truncation error of a central difference against its `O(ε/h)`
/// rounding error, giving about `ε^(2/3) ≈ 4e-11` relative accuracy on smooth functions.
/// The step actually used is `(v + h) − (v − h)`, the exactly representable difference, so
/// the division does not add error of its own.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearisationOptions {
    /// Step relative to `max(|v_i|, scale_i)`; must be positive and finite.
    pub relative_step: f64,
    /// Lower bound on every step, in the variable's own unit; `0.0` (the default) means no
    /// bound, because any single absolute number is wrong for some unit. Must be ≥ 0.
    pub absolute_step: f64,
    /// Typical magnitude of each state (length = number of states), or `None` for all `1.0`.
    /// Entries must be finite and ≥ 0.
    pub state_scales: Option<Vec<f64>>,
    /// Typical magnitude of each input (length = number of inputs), or `None` for all `1.0`.
    /// Entries must be finite and ≥ 0.
    pub input_scales: Option<Vec<f64>>,
}

impl Default for LinearisationOptions {
    fn default() -> Self {
        Self {
            relative_step: f64::EPSILON.cbrt(),
            absolute_step: 0.0,
            state_scales: None,
            input_scales: None,
        }
    }
}

/// Linearises `system` about `(state, input)` by central differences.
///
/// Column `j` of A and C is `(f(x + h_j e_j, u) − f(x − h_j e_j, u)) / (2 h_j)` and likewise
/// for `g`; B and D perturb the inputs. The steps are chosen by `options` (see
/// [`LinearisationOptions`]). Costs `2·(n + m)` evaluations of each of `f` and `g`.
///
/// Errors on a wrong-length operating point or scale vector, a non-finite operating point, a
/// step that is not positive, and a non-finite Jacobian entry (named by matrix, row and
/// column, with the state/input names).
pub fn linearise<S: InputOutputSystem + ?Sized>(
    system: &S,
    state: &[f64],
    input: &[f64],
    options: &LinearisationOptions,
) -> Result<StateSpace, LinearError> {
    let labels = Labels::of(system);
    let (n, m, p) = (
        labels.states.len(),
        labels.inputs.len(),
        labels.outputs.len(),
    );
    check_len("operating-point state vector", n, state.len())?;
    check_len("operating-point input vector", m, input.len())?;
    check_counts(system, &labels)?;
    check_finite_point(SignalKind::State, &labels.states, state)?;
    check_finite_point(SignalKind::Input, &labels.inputs, input)?;
    let state_steps = steps(
        SignalKind::State,
        &labels.states,
        state,
        options.state_scales.as_deref(),
        options,
    )?;
    let input_steps = steps(
        SignalKind::Input,
        &labels.inputs,
        input,
        options.input_scales.as_deref(),
        options,
    )?;

    let mut a = Mat::zeros(n, n);
    let mut b = Mat::zeros(n, m);
    let mut c = Mat::zeros(p, n);
    let mut d = Mat::zeros(p, m);

    let mut x = state.to_vec();
    let mut u = input.to_vec();
    let mut f_plus = vec![0.0; n];
    let mut f_minus = vec![0.0; n];
    let mut g_plus = vec![0.0; p];
    let mut g_minus = vec![0.0; p];

    for (j, &h) in state_steps.iter().enumerate() {
        let centre = state[j];
        let (plus, minus) = (centre + h, centre - h);
        x[j] = plus;
        system.dynamics(&x, &u, &mut f_plus);
        system.outputs(&x, &u, &mut g_plus);
        x[j] = minus;
        system.dynamics(&x, &u, &mut f_minus);
        system.outputs(&x, &u, &mut g_minus);
        x[j] = centre;
        // The representable width, not 2h: x ± h were rounded.
        let width = plus - minus;
        for i in 0..n {
            a[(i, j)] = (f_plus[i] - f_minus[i]) / width;
        }
        for i in 0..p {
            c[(i, j)] = (g_plus[i] - g_minus[i]) / width;
        }
    }
    for (j, &h) in input_steps.iter().enumerate() {
        let centre = input[j];
        let (plus, minus) = (centre + h, centre - h);
        u[j] = plus;
        system.dynamics(&x, &u, &mut f_plus);
        system.outputs(&x, &u, &mut g_plus);
        u[j] = minus;
        system.dynamics(&x, &u, &mut f_minus);
        system.outputs(&x, &u, &mut g_minus);
        u[j] = centre;
        let width = plus - minus;
        for i in 0..n {
            b[(i, j)] = (f_plus[i] - f_minus[i]) / width;
        }
        for i in 0..p {
            d[(i, j)] = (g_plus[i] - g_minus[i]) / width;
        }
    }

    let model = StateSpace {
        a,
        b,
        c,
        d,
        state_names: labels.states,
        input_names: labels.inputs,
        output_names: labels.outputs,
    };
    check_finite_jacobian(&model)?;
    Ok(model)
}

/// The three label lists of a system, fetched once.
struct Labels {
    states: Vec<String>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl Labels {
    fn of<S: InputOutputSystem + ?Sized>(system: &S) -> Self {
        Self {
            states: system.state_labels(),
            inputs: system.input_labels(),
            outputs: system.output_labels(),
        }
    }
}

/// The counts a system reports must agree with its label lists, or the buffers we hand to
/// `dynamics`/`outputs` would have the wrong length.
fn check_counts<S: InputOutputSystem + ?Sized>(
    system: &S,
    labels: &Labels,
) -> Result<(), LinearError> {
    check_len(
        "state labels vs state_count()",
        system.state_count(),
        labels.states.len(),
    )?;
    check_len(
        "input labels vs input_count()",
        system.input_count(),
        labels.inputs.len(),
    )?;
    check_len(
        "output labels vs output_count()",
        system.output_count(),
        labels.outputs.len(),
    )
}

fn check_len(what: &str, expected: usize, found: usize) -> Result<(), LinearError> {
    if expected == found {
        Ok(())
    } else {
        Err(LinearError::DimensionMismatch {
            what: what.to_owned(),
            expected,
            found,
        })
    }
}

fn check_finite_point(
    kind: SignalKind,
    names: &[String],
    values: &[f64],
) -> Result<(), LinearError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(LinearError::NonFiniteOperatingPoint {
            kind,
            name: names[i].clone(),
            value: values[i],
        }),
    }
}

/// The step of every variable of one kind, per [`LinearisationOptions`].
fn steps(
    kind: SignalKind,
    names: &[String],
    values: &[f64],
    scales: Option<&[f64]>,
    options: &LinearisationOptions,
) -> Result<Vec<f64>, LinearError> {
    if !(options.relative_step.is_finite() && options.relative_step > 0.0) {
        return Err(LinearError::InvalidOptions {
            reason: format!(
                "relative_step must be positive and finite, not {}",
                options.relative_step
            ),
        });
    }
    if !(options.absolute_step.is_finite() && options.absolute_step >= 0.0) {
        return Err(LinearError::InvalidOptions {
            reason: format!(
                "absolute_step must be finite and ≥ 0, not {}",
                options.absolute_step
            ),
        });
    }
    if let Some(scales) = scales {
        if scales.len() != values.len() {
            return Err(LinearError::InvalidOptions {
                reason: format!(
                    "{kind} scales have {} entries, the system has {} {kind}s",
                    scales.len(),
                    values.len()
                ),
            });
        }
        if let Some(i) = scales.iter().position(|s| !(s.is_finite() && *s >= 0.0)) {
            return Err(LinearError::InvalidOptions {
                reason: format!(
                    "scale of {kind} `{}` must be finite and ≥ 0, not {}",
                    names[i], scales[i]
                ),
            });
        }
    }
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let scale = scales.map_or(1.0, |s| s[i]);
            let h = (options.relative_step * v.abs().max(scale)).max(options.absolute_step);
            // The perturbed points must differ from the centre, or the quotient is 0/0.
            if h > 0.0 && h.is_finite() && v + h != v - h {
                Ok(h)
            } else {
                Err(LinearError::InvalidStep {
                    kind,
                    name: names[i].clone(),
                    step: h,
                })
            }
        })
        .collect()
}

/// Errors on the first non-finite entry of A, B, C, D, naming it by derivative and variable.
fn check_finite_jacobian(model: &StateSpace) -> Result<(), LinearError> {
    let derivative_names: Vec<String> = model
        .state_names
        .iter()
        .map(|s| format!("d{s}/dt"))
        .collect();
    let blocks = [
        (
            StateSpaceMatrix::A,
            &model.a,
            &derivative_names,
            &model.state_names,
        ),
        (
            StateSpaceMatrix::B,
            &model.b,
            &derivative_names,
            &model.input_names,
        ),
        (
            StateSpaceMatrix::C,
            &model.c,
            &model.output_names,
            &model.state_names,
        ),
        (
            StateSpaceMatrix::D,
            &model.d,
            &model.output_names,
            &model.input_names,
        ),
    ];
    for (matrix, m, rows, columns) in blocks {
        for column in 0..m.ncols() {
            for row in 0..m.nrows() {
                let value = m[(row, column)];
                if !value.is_finite() {
                    return Err(LinearError::NonFiniteJacobian {
                        matrix,
                        row,
                        column,
                        row_name: rows.get(row).cloned().unwrap_or_default(),
                        column_name: columns.get(column).cloned().unwrap_or_default(),
                        value,
                    });
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `dx/dt = sqrt(x)`: the derivative at 0 is infinite, which must be reported by name.
    struct Sqrt;
    impl InputOutputSystem for Sqrt {
        fn state_count(&self) -> usize {
            1
        }
        fn input_count(&self) -> usize {
            1
        }
        fn output_count(&self) -> usize {
            1
        }
        fn state_labels(&self) -> Vec<String> {
            vec!["level".into()]
        }
        fn input_labels(&self) -> Vec<String> {
            vec!["flow".into()]
        }
        fn output_labels(&self) -> Vec<String> {
            vec!["y".into()]
        }
        fn dynamics(&self, x: &[f64], u: &[f64], dx: &mut [f64]) {
            dx[0] = x[0].sqrt() + u[0];
        }
        fn outputs(&self, x: &[f64], _u: &[f64], y: &mut [f64]) {
            y[0] = x[0];
        }
    }

    #[test]
    fn non_finite_entry_is_named() {
        let err = linearise(&Sqrt, &[0.0], &[0.0], &LinearisationOptions::default()).unwrap_err();
        match &err {
            LinearError::NonFiniteJacobian {
                matrix: StateSpaceMatrix::A,
                row: 0,
                column: 0,
                row_name,
                column_name,
                ..
            } => {
                assert_eq!(row_name, "dlevel/dt");
                assert_eq!(column_name, "level");
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(err.to_string().contains("`level`"), "{err}");
    }

    #[test]
    fn zero_scale_at_zero_is_an_invalid_step() {
        let options = LinearisationOptions {
            state_scales: Some(vec![0.0]),
            ..LinearisationOptions::default()
        };
        let err = linearise(&Sqrt, &[0.0], &[0.0], &options).unwrap_err();
        assert!(matches!(
            err,
            LinearError::InvalidStep {
                kind: SignalKind::State,
                ..
            }
        ));
    }

    #[test]
    fn scale_sets_the_step() {
        let options = LinearisationOptions {
            relative_step: 1e-3,
            state_scales: Some(vec![1e-6]),
            ..LinearisationOptions::default()
        };
        let h = steps(
            SignalKind::State,
            &["x".to_owned()],
            &[0.0],
            options.state_scales.as_deref(),
            &options,
        )
        .unwrap();
        assert_eq!(h, vec![1e-9]);
        // Away from zero the value dominates the scale.
        let h = steps(
            SignalKind::State,
            &["x".to_owned()],
            &[-2.0],
            options.state_scales.as_deref(),
            &options,
        )
        .unwrap();
        assert_eq!(h, vec![2e-3]);
    }
}

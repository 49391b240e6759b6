//! The linear model `dx/dt = A x + B u`, `y = C x + D u` with named signals, and the
//! structural edits the analyses need (clamping states, dropping inert ones).

use faer::Mat;

use super::error::{LinearError, SignalKind, StateSpaceMatrix};

/// A linear time-invariant model `dx/dt = A x + B u`, `y = C x + D u` in deviation variables
/// about an operating point, with the names of its states, inputs and outputs.
///
/// The fields are public so that models can be assembled by hand; every analysis calls
/// [`StateSpace::validate`] first, so an inconsistent hand-made model is an error, not a panic.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix, states × states.
    pub a: Mat<f64>,
    /// Input matrix, states × inputs.
    pub b: Mat<f64>,
    /// Output matrix, outputs × states.
    pub c: Mat<f64>,
    /// Feedthrough matrix, outputs × inputs.
    pub d: Mat<f64>,
    /// Name of each state, in state order.
    pub state_names: Vec<String>,
    /// Name of each input, in input order.
    pub input_names: Vec<String>,
    /// Name of each output, in output order.
    pub output_names: Vec<String>,
}

impl StateSpace {
    /// Builds a model and checks that all sizes agree (see [`StateSpace::validate`]).
    pub fn new(
        a: Mat<f64>,
        b: Mat<f64>,
        c: Mat<f64>,
        d: Mat<f64>,
        state_names: Vec<String>,
        input_names: Vec<String>,
        output_names: Vec<String>,
    ) -> Result<Self, LinearError> {
        let model = Self {
            a,
            b,
            c,
            d,
            state_names,
            input_names,
            output_names,
        };
        model.validate()?;
        Ok(model)
    }

    /// Number of states (the length of `state_names`).
    pub fn state_count(&self) -> usize {
        self.state_names.len()
    }

    /// Number of inputs (the length of `input_names`).
    pub fn input_count(&self) -> usize {
        self.input_names.len()
    }

    /// Number of outputs (the length of `output_names`).
    pub fn output_count(&self) -> usize {
        self.output_names.len()
    }

    /// Checks that `A` is n×n, `B` n×m, `C` p×n and `D` p×m, where n, m, p are the numbers of
    /// state, input and output names.
    pub fn validate(&self) -> Result<(), LinearError> {
        let (n, m, p) = (self.state_count(), self.input_count(), self.output_count());
        let checks = [
            ("rows of A", n, self.a.nrows()),
            ("columns of A", n, self.a.ncols()),
            ("rows of B", n, self.b.nrows()),
            ("columns of B", m, self.b.ncols()),
            ("rows of C", p, self.c.nrows()),
            ("columns of C", n, self.c.ncols()),
            ("rows of D", p, self.d.nrows()),
            ("columns of D", m, self.d.ncols()),
        ];
        for (what, expected, found) in checks {
            if expected != found {
                return Err(LinearError::DimensionMismatch {
                    what: format!("{what} (names give the expected size)"),
                    expected,
                    found,
                });
            }
        }
        Ok(())
    }

    /// Checks [`StateSpace::validate`] and that every entry of A, B, C, D is finite.
    pub fn validate_finite(&self) -> Result<(), LinearError> {
        self.validate()?;
        for (matrix, m) in [
            (StateSpaceMatrix::A, &self.a),
            (StateSpaceMatrix::B, &self.b),
            (StateSpaceMatrix::C, &self.c),
            (StateSpaceMatrix::D, &self.d),
        ] {
            for column in 0..m.ncols() {
                for row in 0..m.nrows() {
                    let value = m[(row, column)];
                    if !value.is_finite() {
                        return Err(LinearError::NonFiniteMatrix {
                            matrix,
                            row,
                            column,
                            value,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Index of the input called `name`; the error lists the valid input names.
    pub fn input_index(&self, name: &str) -> Result<usize, LinearError> {
        find_name(SignalKind::Input, &self.input_names, name)
    }

    /// Index of the output called `name`; the error lists the valid output names.
    pub fn output_index(&self, name: &str) -> Result<usize, LinearError> {
        find_name(SignalKind::Output, &self.output_names, name)
    }

    /// Index of the state called `name`; the error lists the valid state names.
    pub fn state_index(&self, name: &str) -> Result<usize, LinearError> {
        find_name(SignalKind::State, &self.state_names, name)
    }

    /// The model with only the states `keep` (in the order given), every other state held
    /// fixed at the operating point.
    ///
    /// Holding a state fixed means its deviation is zero for all time, so its column drops out
    /// of A and C, and its own equation (its row of A and B) is discarded: the result is the
    /// principal submatrix `A[keep, keep]`, with `B[keep, :]`, `C[:, keep]` and D unchanged.
    /// This is how a "motor shaft clamped" structural model is obtained from the full one
    /// (remove the motor angle and speed). Note that it is a constraint, not a model reduction:
    /// the eigenvalues change, as they physically should.
    ///
    /// Errors if an index is out of range or repeated.
    pub fn restrict_states(&self, keep: &[usize]) -> Result<StateSpace, LinearError> {
        self.validate()?;
        let n = self.state_count();
        let mut seen = vec![false; n];
        for &index in keep {
            match seen.get_mut(index) {
                None => {
                    return Err(LinearError::IndexOutOfRange {
                        kind: SignalKind::State,
                        index,
                        count: n,
                    });
                }
                Some(true) => {
                    return Err(LinearError::DuplicateIndex {
                        kind: SignalKind::State,
                        index,
                    });
                }
                Some(flag) => *flag = true,
            }
        }
        Ok(self.restrict_unchecked(keep))
    }

    /// [`StateSpace::restrict_states`] by name, listing the states to *clamp* (hold fixed);
    /// all other states are kept in their original order.
    pub fn clamp_states(&self, clamped: &[&str]) -> Result<StateSpace, LinearError> {
        let mut remove = vec![false; self.state_count()];
        for name in clamped {
            let index = self.state_index(name)?;
            if let Some(flag) = remove.get_mut(index) {
                *flag = true;
            }
        }
        let keep: Vec<usize> = (0..self.state_count()).filter(|&i| !remove[i]).collect();
        self.restrict_states(&keep)
    }

    /// Removes the states that take no part in the input–output dynamics, and returns the
    /// reduced model with the indices (into `self`) of the states kept, in order.
    ///
    /// Two kinds of state are removed, repeatedly until none is left:
    ///
    /// * **constants** — the state's row of A and row of B are identically zero, so its
    ///   deviation never moves from zero (e.g. the integrator of a disabled speed loop, whose
    ///   gain is zero). Such a state contributes an eigenvalue 0 and nothing else.
    /// * **sinks** — the state's column of A (apart from its diagonal entry) and its column of
    ///   C are identically zero, so it influences neither another state nor an output (e.g. a
    ///   disabled force filter that nothing reads). Such a state contributes the eigenvalue
    ///   `A[i, i]` and nothing else.
    ///
    /// In both cases A is block-triangular with respect to the removed state, so the
    /// eigenvalues of the reduced model are exactly those of the original minus the removed
    /// state's, and the transfer functions are unchanged. The test is exact (`== 0.0`): a
    /// coupling that is merely small is physics and is kept. Removing one state can make
    /// another inert (a chain of filters that ends in a sink), hence the repetition.
    pub fn remove_inert_states(&self) -> Result<(StateSpace, Vec<usize>), LinearError> {
        self.validate()?;
        let n = self.state_count();
        let mut alive = vec![true; n];
        loop {
            let kept: Vec<usize> = (0..n).filter(|&i| alive[i]).collect();
            let mut changed = false;
            for &i in &kept {
                let row_zero = kept.iter().all(|&j| self.a[(i, j)] == 0.0)
                    && (0..self.input_count()).all(|j| self.b[(i, j)] == 0.0);
                let column_zero = kept.iter().all(|&j| j == i || self.a[(j, i)] == 0.0)
                    && (0..self.output_count()).all(|j| self.c[(j, i)] == 0.0);
                if row_zero || column_zero {
                    alive[i] = false;
                    changed = true;
                    // One removal per sweep keeps the test of the others on the current model.
                    break;
                }
            }
            if !changed {
                return Ok((self.restrict_unchecked(&kept), kept));
            }
        }
    }

    /// Principal submatrix on `keep`; the indices must be valid (checked by the callers).
    fn restrict_unchecked(&self, keep: &[usize]) -> StateSpace {
        let (m, p) = (self.input_count(), self.output_count());
        let k = keep.len();
        StateSpace {
            a: Mat::from_fn(k, k, |i, j| self.a[(keep[i], keep[j])]),
            b: Mat::from_fn(k, m, |i, j| self.b[(keep[i], j)]),
            c: Mat::from_fn(p, k, |i, j| self.c[(i, keep[j])]),
            d: self.d.clone(),
            state_names: keep.iter().map(|&i| self.state_names[i].clone()).collect(),
            input_names: self.input_names.clone(),
            output_names: self.output_names.clone(),
        }
    }
}

/// Position of `name` in `names`, or the error that lists them all.
fn find_name(kind: SignalKind, names: &[String], name: &str) -> Result<usize, LinearError> {
    names
        .iter()
        .position(|n| n == name)
        .ok_or_else(|| LinearError::UnknownName {
            kind,
            name: name.to_owned(),
            valid: names.to_vec(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(prefix: &str, n: usize) -> Vec<String> {
        (0..n).map(|i| format!("{prefix}{i}")).collect()
    }

    #[test]
    fn validate_reports_the_wrong_matrix() {
        let ss = StateSpace {
            a: Mat::zeros(2, 2),
            b: Mat::zeros(3, 1),
            c: Mat::zeros(1, 2),
            d: Mat::zeros(1, 1),
            state_names: names("x", 2),
            input_names: names("u", 1),
            output_names: names("y", 1),
        };
        match ss.validate() {
            Err(LinearError::DimensionMismatch {
                what,
                expected: 2,
                found: 3,
            }) => assert!(what.contains("rows of B"), "{what}"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn a_chain_of_sinks_is_removed_entirely() {
        // x0 is the plant (read by y); x1 reads x0 and feeds x2, x2 feeds nothing: x2 is a
        // sink, and once it is gone so is x1.
        let a = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) => -1.0,
            (1, 0) => 2.0,
            (1, 1) => -3.0,
            (2, 1) => 4.0,
            (2, 2) => -5.0,
            _ => 0.0,
        });
        let ss = StateSpace::new(
            a,
            Mat::from_fn(3, 1, |i, _| if i == 0 { 1.0 } else { 0.0 }),
            Mat::from_fn(1, 3, |_, j| if j == 0 { 1.0 } else { 0.0 }),
            Mat::zeros(1, 1),
            names("x", 3),
            names("u", 1),
            names("y", 1),
        )
        .unwrap();
        let (reduced, kept) = ss.remove_inert_states().unwrap();
        assert_eq!(kept, vec![0]);
        assert_eq!(reduced.a[(0, 0)], -1.0);
    }
}

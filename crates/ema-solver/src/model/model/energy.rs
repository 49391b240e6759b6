//! The energy audit and the power balance: the audit's quadratures of every part's power
//! terms, the energy each part stores, and each part's pointwise balance of power.

use super::audit_layout::{Audit, AuditTerm, AuditedPart};
use super::built::Model;
use crate::model::error::ModelError;
use crate::model::frame::MAX_STATES;
use crate::model::handles::{StateInfo, StateKind};
use crate::model::part::{DynPart, MAX_POWER_TERMS, ModelScalar, PowerKind, Role};
use crate::quantity::{Energy, PhysicalQuantity};
use crate::scalar::Dual64;

/// A part's power balance at one operating point, W: `supplied + port − dissipated` equals
/// `stored_rate` for a part whose equations conserve energy as they state.
#[derive(Debug, Clone, PartialEq)]
pub struct PartPowerBalance {
    /// The part's full instance name.
    pub part: String,
    /// Sum of its supplied power terms.
    pub supplied: f64,
    /// Sum of its dissipated power terms.
    pub dissipated: f64,
    /// Power its nodes give it: `−Σ effort·velocity` over the efforts an element applies,
    /// `Σ (summed effort)·velocity` over a body's nodes.
    pub port: f64,
    /// `d/dt` of its [`crate::model::Part::stored_energy`] along the model's own derivatives.
    pub stored_rate: f64,
}

impl PartPowerBalance {
    /// `supplied + port − dissipated − stored_rate`: zero up to round-off.
    pub fn residual(&self) -> f64 {
        self.supplied + self.port - self.dissipated - self.stored_rate
    }

    /// The largest of the balance's terms in magnitude: the scale of its round-off.
    pub fn scale(&self) -> f64 {
        [self.supplied, self.dissipated, self.port, self.stored_rate]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

impl Model {
    /// The parts whose energy exchange the audit cannot see: each applies efforts at nodes
    /// (so exchanges power with them) but states no power term
    /// ([`crate::model::Part::power_terms`]) and no energy store
    /// ([`crate::model::Part::energy`]). What they exchange shows in the audit's residual; a
    /// part states its power to be audited.
    pub fn unaudited_parts(&self) -> impl Iterator<Item = &str> {
        self.parts
            .iter()
            .filter(|p| {
                !p.accesses.efforts_applied.is_empty()
                    && p.part.power_terms().is_empty()
                    && p.part.energy().is_empty()
            })
            .map(|p| p.name.as_str())
    }

    /// Whether the model carries the energy audit's quadratures.
    pub fn has_energy_audit(&self) -> bool {
        self.audit.is_some()
    }

    /// The model with its energy audit: for every name of a power term its parts state
    /// ([`crate::model::Part::power_terms`]), a state `energy_{name}` (J) integrating the sum
    /// of that term over the parts. With [`Model::stored_energies`] the balance `Σ supplied =
    /// Σ dissipated + Δ stored` then holds up to the integration error, for whatever parts the
    /// model has, in as many states as there are names (a dozen for any number of chains).
    ///
    /// # Errors
    /// [`ModelError::DuplicateName`] when a quadrature's name is taken, or a name is stated
    /// both supplied and dissipated; [`ModelError::InvalidName`] for a part stating more than
    /// [`MAX_POWER_TERMS`] terms; [`ModelError::TooLarge`] beyond the workspace.
    pub fn with_energy_audit(&self) -> Result<Model, ModelError> {
        if self.audit.is_some() {
            return Ok(self.clone());
        }
        let mut model = self.clone();
        let mut terms: Vec<AuditTerm> = Vec::new();
        let mut parts = Vec::new();
        for (index, declared) in self.parts.iter().enumerate() {
            let stated = declared.part.power_terms();
            if stated.is_empty() {
                continue;
            }
            if stated.len() > MAX_POWER_TERMS {
                return Err(ModelError::InvalidName {
                    name: declared.name.clone(),
                    reason: format!(
                        "a part states at most {MAX_POWER_TERMS} power terms; it states {}",
                        stated.len()
                    ),
                });
            }
            let mut states = Vec::with_capacity(stated.len());
            for term in stated {
                let at = match terms.iter().position(|t| t.term.name == term.name) {
                    Some(at) if terms[at].term.kind != term.kind => {
                        return Err(ModelError::DuplicateName {
                            name: format!(
                                "power term `{}` (stated supplied by one part and dissipated by \
                                 another: give them distinct names)",
                                term.name
                            ),
                        });
                    }
                    Some(at) => at,
                    None => {
                        let name = format!("energy_{}", term.name);
                        if model.names().any(|n| n == name) {
                            return Err(ModelError::DuplicateName { name });
                        }
                        model.state_names.push(name.clone());
                        model.states.push(StateInfo {
                            name,
                            kind: StateKind::Energy,
                            unit: Energy::UNIT,
                        });
                        terms.push(AuditTerm {
                            term,
                            state: model.states.len() - 1,
                            parts: Vec::new(),
                        });
                        terms.len() - 1
                    }
                };
                if !terms[at].parts.contains(&declared.name) {
                    terms[at].parts.push(declared.name.clone());
                }
                states.push(terms[at].state);
            }
            parts.push(AuditedPart {
                part: index,
                states,
            });
        }
        if model.states.len() > MAX_STATES {
            return Err(ModelError::TooLarge {
                what: "states",
                count: model.states.len(),
                capacity: MAX_STATES,
            });
        }
        model.audit = Some(Audit { parts, terms });
        // The power terms read the signals observers read too.
        model.observer_signals_read = true;
        Ok(model)
    }

    /// The energy audit's terms with their quadrature states (empty without the audit).
    pub fn audit_terms(&self) -> Vec<AuditTerm> {
        self.audit
            .as_ref()
            .map(|audit| audit.terms.clone())
            .unwrap_or_default()
    }

    /// The energy each part holds at `(state, inputs)` ([`crate::model::Part::stored_energy`]), J,
    /// with the part's full name, in evaluation order.
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] for vectors of the wrong length.
    pub fn stored_energies(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<(String, f64)>, ModelError> {
        self.check_lengths(state, inputs)?;
        let mut energies = Vec::with_capacity(self.parts.len());
        f64::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, true);
            self.run_parts(&mut frame);
            for declared in &self.parts {
                energies.push((
                    declared.name.clone(),
                    declared.part.stored_energy_real(&frame),
                ));
            }
        });
        Ok(energies)
    }

    /// Every part's power balance at `(state, inputs)` (see [`PartPowerBalance`]): the
    /// pointwise identity behind the energy audit, part by part, with the stored energy's rate
    /// exact (a dual number along the model's own derivatives).
    ///
    /// # Errors
    /// [`ModelError::DimensionMismatch`] for vectors of the wrong length.
    pub fn power_balance(
        &self,
        state: &[f64],
        inputs: &[f64],
    ) -> Result<Vec<PartPowerBalance>, ModelError> {
        self.check_lengths(state, inputs)?;
        let n = self.state_count();
        let mut derivative = vec![0.0; n];
        let mut signals = vec![0.0; self.signal_count()];
        self.evaluate(state, inputs, &mut derivative, &mut signals);
        // The efforts summed at every node once the elements ran.
        let mut efforts = vec![0.0; n];
        let mut powers: Vec<(f64, f64)> = Vec::with_capacity(self.parts.len());
        f64::with_workspace(|work| {
            let mut frame = work.frame(state, inputs, true);
            for declared in self.parts.iter().filter(|d| d.part.role() == Role::Element) {
                declared.part.evaluate_real(&mut frame);
            }
            for (i, e) in efforts.iter_mut().enumerate() {
                *e = frame.derivative_at(i);
            }
            for declared in self.parts.iter().filter(|d| d.part.role() == Role::Body) {
                declared.part.evaluate_real(&mut frame);
            }
            let mut buffer = [0.0; MAX_POWER_TERMS];
            for declared in &self.parts {
                let terms = declared.part.power_terms();
                let count = terms.len().min(MAX_POWER_TERMS);
                buffer[..count].fill(0.0);
                declared.part.powers_real(&frame, &mut buffer[..count]);
                let (mut supplied, mut dissipated) = (0.0, 0.0);
                for (term, value) in terms.iter().zip(&buffer[..count]) {
                    match term.kind {
                        PowerKind::Supplied => supplied += value,
                        PowerKind::Dissipated => dissipated += value,
                    }
                }
                powers.push((supplied, dissipated));
            }
        });
        let mut balances = Vec::with_capacity(self.parts.len());
        for (declared, (supplied, dissipated)) in self.parts.iter().zip(powers) {
            let accesses = &declared.accesses;
            let port = match declared.part.role() {
                Role::Body => accesses
                    .net_efforts_read
                    .iter()
                    .map(|&slot| efforts[slot] * state[slot])
                    .sum(),
                Role::Element => {
                    let mut port = 0.0;
                    f64::with_workspace(|work| {
                        let mut frame = work.frame_with_signals(state, inputs, &signals);
                        declared.part.evaluate_real(&mut frame);
                        port = -accesses
                            .efforts_applied
                            .iter()
                            .map(|&slot| frame.derivative_at(slot) * state[slot])
                            .sum::<f64>();
                    });
                    port
                }
            };
            let stored_rate = self.stored_rate(declared.part.as_ref(), state, inputs, &derivative);
            balances.push(PartPowerBalance {
                part: declared.name.clone(),
                supplied,
                dissipated,
                port,
                stored_rate,
            });
        }
        Ok(balances)
    }

    /// `dE/dt = ∇E·f` of `part`'s stored energy: one dual-number evaluation seeded with the
    /// derivatives `derivative`.
    fn stored_rate(
        &self,
        part: &dyn DynPart,
        state: &[f64],
        inputs: &[f64],
        derivative: &[f64],
    ) -> f64 {
        let x: Vec<Dual64> = state
            .iter()
            .zip(derivative)
            .map(|(&v, &d)| Dual64::new(v, d))
            .collect();
        let u: Vec<Dual64> = inputs.iter().map(|&v| Dual64::from_re(v)).collect();
        let mut rate = f64::NAN;
        Dual64::with_workspace(|work| {
            let mut frame = work.frame(&x, &u, true);
            for declared in &self.parts {
                declared.part.evaluate_dual(&mut frame);
            }
            rate = part.stored_energy_dual(&frame).eps;
        });
        rate
    }
}

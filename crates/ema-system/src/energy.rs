//! The energy audit of a mission run, from the parts of whatever model runs, and each chain's
//! meter of current and power.
//!
//! Contract: every part states the power it takes in at its inputs (supplied), the power it
//! turns into heat (dissipated) and the energy it holds ([`ema_solver::model::Part`]); the
//! model integrates every term as a state ([`Model::with_energy_audit`]), so the integrator's
//! error control covers them. Since the powers the parts exchange at their nodes cancel, the
//! balance over the run is
//!
//! ```text
//! Σ supplied = Σ dissipated + Σ (stored at the end − stored at the start)
//! ```
//!
//! for any composition; what remains is integration error. The figures the report shows are
//! sums of the parts' terms by name: `drawn` and `regenerated` (the motors' terminals),
//! `copper`, `conversion`, `viscous` (the motors), `gear`, `friction`, `contact` (the drives),
//! `damping` (the spring–dampers), `stop` (a jam's), `external_force` (the work of the
//! external loads). A part's *absorbed* energy — what the rest of the model gave it — is
//! `Δstored + dissipated − supplied`: for an aerodynamic load `∫ Faero·vs`, for a jam's stop
//! the work pushed into it.

use crate::chain::ChainHandle;
use crate::error::EmaError;
use ema_solver::model::{
    Component, Frame, ModelBuilder, ModelError, Part, PowerKind, Role, Signal, StateId,
    TranslationalNode,
};
use ema_solver::model::{Model, StateKind};
use ema_solver::ports::{Force, Voltage};
pub use ema_solver::quantity::Power;
use ema_solver::scalar::{Scalar, value_of};
use serde::Serialize;

/// A chain's meter: the integral of its motor current squared (for the RMS current) and the
/// powers at its motor's terminals (`V·i`), at the DC bus (`V·i/η_d` while drawing, `V·i·η_d`
/// while regenerating, η_d the drive's efficiency) and delivered to its surface (`Ft·vs`).
/// It observes: it applies no effort.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainMeter {
    current: StateId,
    voltage: Signal<Voltage>,
    transmission_force: Signal<Force>,
    surface: TranslationalNode,
    drive_efficiency: f64,
}

impl ChainMeter {
    /// The meter of the chain `chain`, with the drive's efficiency `drive_efficiency`.
    ///
    /// # Errors
    /// An efficiency outside (0, 1].
    pub fn new(chain: &ChainHandle, drive_efficiency: f64) -> Result<Self, ModelError> {
        if !(drive_efficiency > 0.0 && drive_efficiency <= 1.0) {
            return Err(ModelError::Parameter(ema_solver::ParameterError::new(
                "drive_efficiency",
                drive_efficiency,
                "in (0, 1]",
            )));
        }
        Ok(Self {
            current: chain.motor.current,
            voltage: chain.voltage,
            transmission_force: chain.transmission_force,
            surface: chain.surface,
            drive_efficiency,
        })
    }
}

/// What a meter gives back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeterHandle {
    /// `∫ i² dt`, A²·s.
    pub current_squared: StateId,
    /// The terminal power, W.
    pub terminal_power: Signal<Power>,
    /// The DC bus power, W.
    pub bus_power: Signal<Power>,
    /// The power delivered to the surface, W.
    pub surface_power: Signal<Power>,
}

/// A [`ChainMeter`] in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct MeterPart {
    meter: ChainMeter,
    handle: MeterHandle,
}

impl Part for MeterPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_read(&self) -> Vec<usize> {
        vec![
            self.meter.voltage.index(),
            self.meter.transmission_force.index(),
        ]
    }

    fn signals_written(&self) -> Vec<usize> {
        let h = &self.handle;
        vec![
            h.terminal_power.index(),
            h.bus_power.index(),
            h.surface_power.index(),
        ]
    }

    fn observer_signals(&self) -> Vec<usize> {
        self.signals_written()
    }

    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let m = &self.meter;
        let current = frame.state(m.current);
        frame.set_derivative(self.handle.current_squared, current * current);
        let terminal = frame.signal(m.voltage) * current;
        let bus = if value_of(terminal) > 0.0 {
            terminal * (1.0 / m.drive_efficiency)
        } else {
            terminal * m.drive_efficiency
        };
        let surface = frame.signal(m.transmission_force) * frame.motion(m.surface).velocity;
        frame.set_observer_signal(self.handle.terminal_power, terminal);
        frame.set_observer_signal(self.handle.bus_power, bus);
        frame.set_observer_signal(self.handle.surface_power, surface);
    }
}

/// Declared with an empty name in the chain's scope: the state `motor_current_squared` and the
/// signals `terminal_power`, `bus_power`, `surface_power`.
impl Component for ChainMeter {
    type Connections = ();
    type Handle = MeterHandle;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        _connections: (),
    ) -> Result<MeterHandle, ModelError> {
        let handle = MeterHandle {
            current_squared: model
                .state::<ema_solver::quantity::CurrentSquaredTime>(name, "motor_current_squared"),
            terminal_power: model.signal(name, "terminal_power"),
            bus_power: model.signal(name, "bus_power"),
            surface_power: model.signal(name, "surface_power"),
        };
        model.part(
            name,
            MeterPart {
                meter: self,
                handle,
            },
        );
        Ok(handle)
    }
}

/// One part's stored energy over a run, J.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartEnergy {
    /// The part's instance name (`left.motor`).
    pub part: String,
    /// Its stored energy at the end less at the start.
    pub stored_change_j: f64,
    /// The names of the power terms it states.
    pub terms: Vec<String>,
}

/// One power term of a run, summed over the parts that state it, J.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TermEnergy {
    /// Its name (`copper`, `damping`).
    pub name: String,
    /// Whether it is supplied (else dissipated).
    pub supplied: bool,
    /// The energy it carried over the run.
    pub joules: f64,
}

/// The balance of a run's energy, from the audit's quadratures and the parts' stores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyBalance {
    /// Every power term, summed over the parts.
    pub terms: Vec<TermEnergy>,
    /// Every part that stores energy or states a term.
    pub parts: Vec<PartEnergy>,
    /// Σ supplied, J.
    pub supplied_j: f64,
    /// Σ dissipated, J.
    pub dissipated_j: f64,
    /// Σ Δstored, J.
    pub stored_change_j: f64,
    /// `supplied − dissipated − stored_change`, J: the integration's error.
    pub residual_j: f64,
}

impl EnergyBalance {
    /// The balance of the run of `model` (with its audit) from `(initial, initial_inputs)` to
    /// `(final_state, final_inputs)`.
    ///
    /// # Errors
    /// A model without its energy audit; vectors of the wrong length.
    pub fn of_run(
        model: &Model,
        (initial, initial_inputs): (&[f64], &[f64]),
        (final_state, final_inputs): (&[f64], &[f64]),
    ) -> Result<Self, EmaError> {
        if !model.has_energy_audit() {
            return Err(EmaError::InvalidOption {
                name: "energy audit".into(),
                value: "absent".into(),
                allowed: "a model built with its audit (`Model::with_energy_audit`)".into(),
            });
        }
        let audit = model.audit_terms();
        let start = model.stored_energies(initial, initial_inputs)?;
        let end = model.stored_energies(final_state, final_inputs)?;
        let mut parts: Vec<PartEnergy> = Vec::new();
        for ((name, before), (_, after)) in start.iter().zip(&end) {
            let terms: Vec<String> = audit
                .iter()
                .filter(|t| t.parts.contains(name))
                .map(|t| t.term.name.to_owned())
                .collect();
            if *before == 0.0 && *after == 0.0 && terms.is_empty() {
                continue;
            }
            match parts.iter_mut().find(|p| &p.part == name) {
                // Parts of one instance (a drive and a controller named by their scope).
                Some(part) => {
                    part.stored_change_j += after - before;
                    for term in terms {
                        if !part.terms.contains(&term) {
                            part.terms.push(term);
                        }
                    }
                }
                None => parts.push(PartEnergy {
                    part: name.clone(),
                    stored_change_j: after - before,
                    terms,
                }),
            }
        }
        let terms: Vec<TermEnergy> = audit
            .iter()
            .map(|t| TermEnergy {
                name: t.term.name.to_owned(),
                supplied: t.term.kind == PowerKind::Supplied,
                joules: final_state.get(t.state).copied().unwrap_or(f64::NAN)
                    - initial.get(t.state).copied().unwrap_or(f64::NAN),
            })
            .collect();
        let supplied_j: f64 = terms.iter().filter(|t| t.supplied).map(|t| t.joules).sum();
        let dissipated_j: f64 = terms.iter().filter(|t| !t.supplied).map(|t| t.joules).sum();
        let stored_change_j: f64 = parts.iter().map(|p| p.stored_change_j).sum();
        Ok(Self {
            residual_j: supplied_j - dissipated_j - stored_change_j,
            terms,
            parts,
            supplied_j,
            dissipated_j,
            stored_change_j,
        })
    }

    /// The term named `name`, summed over the parts, J (0 when no part states it).
    pub fn term(&self, name: &str) -> f64 {
        self.terms
            .iter()
            .filter(|t| t.name == name)
            .map(|t| t.joules)
            .sum::<f64>()
            + 0.0
    }

    /// The energy the parts that state the term `name` absorbed from the rest of the model,
    /// `Σ Δstored + Σ dissipated − Σ supplied` over them (the loads that state
    /// `external_force`: `∫ Faero·vs`; the stops that state `stop`: the work pushed into
    /// them), J. NaN when another part states one of their terms too (the sums would mix
    /// parts), 0 when no part states `name`.
    pub fn absorbed_by_parts_with(&self, name: &str) -> f64 {
        let owners: Vec<&PartEnergy> = self
            .parts
            .iter()
            .filter(|p| p.terms.iter().any(|t| t == name))
            .collect();
        let names: Vec<&String> = owners.iter().flat_map(|p| &p.terms).collect();
        let shared = self.parts.iter().any(|p| {
            !owners.iter().any(|o| o.part == p.part) && p.terms.iter().any(|t| names.contains(&t))
        });
        if shared {
            return f64::NAN;
        }
        let stored: f64 = owners.iter().map(|p| p.stored_change_j).sum();
        let mut counted: Vec<&String> = Vec::new();
        let mut flows = 0.0;
        for term_name in names {
            if counted.contains(&term_name) {
                continue;
            }
            counted.push(term_name);
            for t in self.terms.iter().filter(|t| &t.name == term_name) {
                flows += if t.supplied { -t.joules } else { t.joules };
            }
        }
        stored + flows + 0.0
    }
}

/// Whether a state is one of the audit's quadratures (they grow without bound and say
/// nothing of divergence).
pub fn is_quadrature(model: &Model, state: usize) -> bool {
    model
        .states()
        .get(state)
        .is_some_and(|s| s.kind == StateKind::Energy)
}

//! Declaring a model: parts under instance names, connected at typed nodes.
//!
//! The builder allocates the state vector (each node's states where its owner is added), the
//! signal and input vectors, and the hierarchical names: a variable of instance `motor` in
//! scope `left` is `left.motor_current`. [`ModelBuilder::build`] checks the declaration (one
//! writer per signal, no name twice, no algebraic loop) and fixes the causal order.

use super::error::ModelError;
use super::frame::{MAX_INPUTS, MAX_SIGNALS, MAX_STATES};
use super::handles::{
    Input, Quantity, RotationalNode, Signal, Slot, StateId, TranslationalNode, slot,
};
use super::handles::{StateInfo, StateKind};
use super::model::{Declared, Model};
use super::part::{Part, Role};
use crate::ParameterError;
use crate::params::Unit;
use crate::quantity::{Angle, AngularSpeed, Length, PhysicalQuantity, Velocity};

/// A reusable piece of a model: a block with its connections, or a composite of several.
pub trait Component {
    /// What it attaches to (nodes, signals, inputs of the model).
    type Connections;
    /// What it gives back (its nodes and signals, for others to connect to).
    type Handle;

    /// Adds itself to `model` under the instance name `name`.
    ///
    /// # Errors
    /// A parameter out of range (its key prefixed with the scope), or a name already taken.
    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: Self::Connections,
    ) -> Result<Self::Handle, ModelError>;
}

/// The declaration of a model (see the module documentation).
#[derive(Debug, Default)]
pub struct ModelBuilder {
    scope: Vec<String>,
    states: Vec<StateInfo>,
    signals: Vec<String>,
    /// Each signal's unit, from the quantity it was declared with.
    signal_units: Vec<Unit>,
    inputs: Vec<String>,
    /// Each input's unit, from the quantity it was declared with.
    input_units: Vec<Unit>,
    parts: Vec<Declared>,
    aliases: Vec<(String, String)>,
    /// Full names of the instances and scopes declared so far.
    instances: Vec<String>,
    /// Full names of the components being declared, innermost last: their own parts and
    /// sub-components under the same name belong to the same instance.
    declaring: Vec<String>,
    /// The first error found while declaring, reported by [`ModelBuilder::build`].
    error: Option<ModelError>,
    /// The parameter set the parts declared now read (`""`: the shared one).
    parameter_set: String,
}

/// What a name of a declaration may be: letters, digits and `_`, not starting with a digit
/// (it becomes part of every variable's name, and `.` separates scopes).
fn check_name(name: &str, what: &str) -> Result<(), ModelError> {
    let reason = if name.is_empty() {
        Some(format!("{what} must not be empty"))
    } else if name.starts_with(|c: char| c.is_ascii_digit()) {
        Some(format!("{what} must not start with a digit"))
    } else {
        name.chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
            .map(|c| format!("{what} may hold letters, digits and `_` only, not `{c}`"))
    };
    match reason {
        Some(reason) => Err(ModelError::InvalidName {
            name: name.to_owned(),
            reason,
        }),
        None => Ok(()),
    }
}

impl ModelBuilder {
    /// An empty declaration.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `component` under the instance name `name` (in the current scope).
    ///
    /// # Errors
    /// As [`Component::declare`].
    pub fn add<C: Component>(
        &mut self,
        name: &str,
        component: C,
        connections: C::Connections,
    ) -> Result<C::Handle, ModelError> {
        // The empty name declares a component's variables at the scope's level.
        if !name.is_empty() {
            check_name(name, "an instance name")?;
        }
        let full = self.full_name(name, "");
        if !name.is_empty() && self.declaring.last() != Some(&full) {
            self.register_instance(&full)?;
        }
        self.declaring.push(full);
        let handle = component.declare(self, name, connections);
        self.declaring.pop();
        handle
    }

    /// Records the instance or scope `full`; a second one of that name is refused.
    fn register_instance(&mut self, full: &str) -> Result<(), ModelError> {
        if self.instances.iter().any(|n| n == full) {
            return Err(ModelError::DuplicateInstance {
                name: full.to_owned(),
            });
        }
        self.instances.push(full.to_owned());
        Ok(())
    }

    /// Keeps the first error found while declaring, for [`ModelBuilder::build`].
    fn defer(&mut self, result: Result<(), ModelError>) {
        if let Err(error) = result
            && self.error.is_none()
        {
            self.error = Some(error);
        }
    }

    /// Runs `declare` with every name inside the scope `scope` (`left` makes `motor_current`
    /// into `left.motor_current`; parameter errors become `left.prsm.lead`).
    ///
    /// # Errors
    /// What `declare` returns, with parameter keys prefixed by the scope.
    pub fn scoped<R>(
        &mut self,
        scope: &str,
        declare: impl FnOnce(&mut Self) -> Result<R, ModelError>,
    ) -> Result<R, ModelError> {
        check_name(scope, "a scope name")?;
        let full = self.full_name(scope, "");
        self.register_instance(&full)?;
        self.scope.push(scope.to_owned());
        let result = declare(self).map_err(|error| match error {
            ModelError::Parameter(p) => ModelError::Parameter(ParameterError {
                key: format!("{scope}.{}", p.key),
                ..p
            }),
            other => other,
        });
        self.scope.pop();
        result
    }

    /// Runs `declare` inside the scope `path` (`left`, `wing.left`) declared before, to add
    /// to it: unlike [`ModelBuilder::scoped`], it declares no new scope.
    ///
    /// # Errors
    /// What `declare` returns.
    pub fn within<R>(
        &mut self,
        path: &str,
        declare: impl FnOnce(&mut Self) -> Result<R, ModelError>,
    ) -> Result<R, ModelError> {
        let depth = self.scope.len();
        self.scope
            .extend(path.split('.').filter(|s| !s.is_empty()).map(str::to_owned));
        let result = declare(self);
        self.scope.truncate(depth);
        result
    }

    /// Runs `declare` with every part it adds reading its parameters from the parameter set
    /// `set` (`""`, the default: the shared set), so that a key of its
    /// [`Part::visit_parameters`] is that set's (`right.prsm.coulomb_torque`).
    pub fn reading_set<R>(&mut self, set: &str, declare: impl FnOnce(&mut Self) -> R) -> R {
        let outer = std::mem::replace(&mut self.parameter_set, set.to_owned());
        let result = declare(self);
        self.parameter_set = outer;
        result
    }

    /// How many parts have been added so far: the declaration index of the next part
    /// ([`Model::evaluation_positions`] finds a component's parts from two counts).
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// How many states have been declared so far (a model holds at most
    /// [`super::MAX_STATES`]).
    pub fn state_count(&self) -> usize {
        self.states.len()
    }

    /// The current scope's path (`left`, `wing.left`; empty at the top level).
    pub fn current_scope(&self) -> String {
        self.scope.join(".")
    }

    /// The full name of variable `local` of instance `instance` in the current scope
    /// (`instance` empty: the variable is named at the scope's level).
    pub fn full_name(&self, instance: &str, local: &str) -> String {
        let leaf = match (instance.is_empty(), local.is_empty()) {
            (true, _) => local.to_owned(),
            (false, true) => instance.to_owned(),
            (false, false) => format!("{instance}_{local}"),
        };
        let mut name = String::new();
        for part in &self.scope {
            name.push_str(part);
            name.push('.');
        }
        name.push_str(&leaf);
        name
    }

    /// Checks a variable's instance and local names (deferred to the build).
    fn check_variable(&mut self, instance: &str, local: &str) {
        let mut checked = check_name(local, "a variable's local name");
        if checked.is_ok() && !instance.is_empty() {
            checked = check_name(instance, "an instance name");
        }
        self.defer(checked);
    }

    fn claim(&mut self, name: &str) {
        let taken = self.states.iter().any(|s| s.name == name)
            || self.signals.iter().any(|s| s == name)
            || self.inputs.iter().any(|s| s == name);
        if taken {
            self.defer(Err(ModelError::DuplicateName {
                name: name.to_owned(),
            }));
        }
    }

    fn add_state(&mut self, instance: &str, local: &str, kind: StateKind, unit: Unit) -> Slot {
        self.check_variable(instance, local);
        let name = self.full_name(instance, local);
        self.claim(&name);
        self.states.push(StateInfo { name, kind, unit });
        slot(self.states.len() - 1)
    }

    /// A translational node owned by `instance`: states `{instance}_position` (m) and
    /// `{instance}_velocity` (m/s).
    pub fn translational_node(&mut self, instance: &str) -> TranslationalNode {
        let position = self.add_state(instance, "position", StateKind::Position, Length::UNIT);
        let velocity = self.add_state(instance, "velocity", StateKind::Velocity, Velocity::UNIT);
        TranslationalNode { position, velocity }
    }

    /// A rotational node owned by `instance`: states `{instance}_angle` (rad) and
    /// `{instance}_speed` (rad/s).
    pub fn rotational_node(&mut self, instance: &str) -> RotationalNode {
        let angle = self.add_state(instance, "angle", StateKind::Angle, Angle::UNIT);
        let speed = self.add_state(
            instance,
            "speed",
            StateKind::AngularSpeed,
            AngularSpeed::UNIT,
        );
        RotationalNode { angle, speed }
    }

    /// Any other state of `instance` (a current, an integrator, a filter), of quantity `Q`
    /// (`model.state::<Current>("motor", "current")`).
    pub fn state<Q: PhysicalQuantity>(&mut self, instance: &str, local: &str) -> StateId {
        StateId(self.add_state(instance, local, StateKind::Other, Q::UNIT))
    }

    /// A signal `{instance}_{local}` of quantity `Q` that one part will write.
    pub fn signal<Q: PhysicalQuantity>(&mut self, instance: &str, local: &str) -> Signal<Q> {
        self.check_variable(instance, local);
        let name = self.full_name(instance, local);
        self.claim(&name);
        self.signals.push(name);
        self.signal_units.push(Q::UNIT);
        Signal::new(slot(self.signals.len() - 1))
    }

    /// An external input of quantity `Q`, named in the current scope.
    pub fn input<Q: PhysicalQuantity>(&mut self, name: &str) -> Input<Q> {
        let checked = check_name(name, "an input name");
        self.defer(checked);
        let name = self.full_name("", name);
        self.claim(&name);
        self.inputs.push(name);
        self.input_units.push(Q::UNIT);
        Input::new(slot(self.inputs.len() - 1))
    }

    /// Adds the part `part` of instance `instance`.
    pub fn part<P: Part>(&mut self, instance: &str, part: P) {
        if !instance.is_empty() {
            let checked = check_name(instance, "an instance name");
            self.defer(checked);
        }
        let name = self.full_name(instance, "");
        // A part added outside any component is an instance of its own.
        if self.declaring.is_empty() && !instance.is_empty() {
            let registered = self.register_instance(&name);
            self.defer(registered);
        }
        let declared_at = self.parts.len();
        self.parts.push(Declared {
            name,
            part: Box::new(part),
            declared_at,
            accesses: Default::default(),
            parameter_set: self.parameter_set.clone(),
        });
    }

    /// A second name `alias` for the quantity named `target` (resolved at build).
    pub fn alias(&mut self, alias: &str, target: &str) {
        let alias = self.full_name("", alias);
        let target = self.full_name("", target);
        self.aliases.push((alias, target));
    }

    /// Checks the declaration and fixes the evaluation order.
    ///
    /// # Errors
    /// [`ModelError::DuplicateName`], [`ModelError::DuplicateInstance`],
    /// [`ModelError::InvalidName`], [`ModelError::SignalWriters`] (a signal written by no
    /// part, or by two), [`ModelError::AlgebraicLoop`], [`ModelError::UnknownName`] (an alias
    /// to nothing), and what the probe of every part finds
    /// ([`ModelError::UndeclaredAccess`], [`ModelError::RoleContradiction`],
    /// [`ModelError::StateWithoutRate`], [`ModelError::StateRateTwice`],
    /// [`ModelError::EffortsUnread`]).
    pub fn build(self) -> Result<Model, ModelError> {
        if let Some(error) = self.error {
            return Err(error);
        }
        for (what, count, capacity) in [
            ("states", self.states.len(), MAX_STATES),
            ("signals", self.signals.len(), MAX_SIGNALS),
            ("inputs", self.inputs.len(), MAX_INPUTS),
        ] {
            if count > capacity {
                return Err(ModelError::TooLarge {
                    what,
                    count,
                    capacity,
                });
            }
        }
        let mut writer: Vec<Option<usize>> = vec![None; self.signals.len()];
        for (p, declared) in self.parts.iter().enumerate() {
            let written = declared.part.signals_written();
            if declared.part.role() == Role::Body && !written.is_empty() {
                return Err(ModelError::SignalWriters {
                    signal: self.signals.get(written[0]).cloned().unwrap_or_default(),
                    reason: format!(
                        "written by the body `{}`: bodies run last, so only elements write signals",
                        declared.name
                    ),
                });
            }
            for s in written {
                match writer.get_mut(s) {
                    Some(slot @ None) => *slot = Some(p),
                    Some(Some(first)) => {
                        return Err(ModelError::SignalWriters {
                            signal: self.signals[s].clone(),
                            reason: format!(
                                "written by both `{}` and `{}`",
                                self.parts[*first].name, declared.name
                            ),
                        });
                    }
                    None => {
                        return Err(ModelError::SignalWriters {
                            signal: format!("#{s}"),
                            reason: format!("written by `{}` but never declared", declared.name),
                        });
                    }
                }
            }
        }
        if let Some(s) = writer.iter().position(Option::is_none) {
            return Err(ModelError::SignalWriters {
                signal: self.signals[s].clone(),
                reason: "declared but written by no part".into(),
            });
        }
        let order = causal_order(&self.parts, &writer)?;
        let mut aliases = Vec::with_capacity(self.aliases.len());
        let mut parts = Vec::with_capacity(self.parts.len());
        let mut slots: Vec<Option<Declared>> = self.parts.into_iter().map(Some).collect();
        for p in order {
            if let Some(declared) = slots[p].take() {
                parts.push(declared);
            }
        }
        let mut model = Model::assemble(
            self.states,
            (self.signals, self.signal_units),
            (self.inputs, self.input_units),
            parts,
            Vec::new(),
        );
        model.probe()?;
        for (alias, target) in self.aliases {
            let quantity: Quantity = model.quantity(&target)?;
            aliases.push((alias, quantity));
        }
        Ok(model.with_aliases(aliases))
    }
}

/// Elements first, each after the writers of the signals it reads (declaration order where
/// free), then bodies in declaration order.
fn causal_order(parts: &[Declared], writer: &[Option<usize>]) -> Result<Vec<usize>, ModelError> {
    let count = parts.len();
    let mut placed = vec![false; count];
    let mut order = Vec::with_capacity(count);
    let is_body = |p: usize| parts[p].part.role() == Role::Body;
    let ready = |p: usize, placed: &[bool]| {
        parts[p].part.signals_read().iter().all(|&s| {
            writer
                .get(s)
                .copied()
                .flatten()
                .is_some_and(|w| w == p || placed[w])
        })
    };
    let elements = (0..count).filter(|&p| !is_body(p)).count();
    while order.len() < elements {
        let next = (0..count).find(|&p| !placed[p] && !is_body(p) && ready(p, &placed));
        match next {
            Some(p) => {
                placed[p] = true;
                order.push(p);
            }
            None => {
                let stuck: Vec<String> = (0..count)
                    .filter(|&p| !placed[p] && !is_body(p))
                    .map(|p| parts[p].name.clone())
                    .collect();
                return Err(ModelError::AlgebraicLoop { parts: stuck });
            }
        }
    }
    // A body reads only signals of elements (all placed by now) and its own node's efforts.
    order.extend((0..count).filter(|&p| is_body(p)));
    Ok(order)
}

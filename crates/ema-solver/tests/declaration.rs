//! Every error path of the declaration: what the builder refuses, and why, with the part and
//! the change named; and the energy audit of a model declared from parts that state their
//! powers.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::model::{
    Component, Driven, Energy, EnergyStore, Frame, Input, ModelBuilder, ModelError, Part,
    PowerTerm, Role, Signal, TranslationalNode,
};
use ema_solver::ports::Force;
use ema_solver::scalar::Scalar;

/// A mass on its node: turns the summed force into its acceleration.
#[derive(Debug, Clone)]
struct Mass {
    node: TranslationalNode,
    mass: f64,
    /// The role it claims (a body, unless a test says otherwise).
    role: Role,
    /// Whether it reads the summed force (a body that does not loses the efforts).
    reads_force: bool,
}

impl Part for Mass {
    fn role(&self) -> Role {
        self.role
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let motion = frame.motion(self.node);
        let force = if self.reads_force {
            frame.net_force(self.node).value()
        } else {
            S::from(0.0)
        };
        frame.set_translational_rates(self.node, motion.velocity, force / self.mass);
    }
    fn energy(&self) -> Vec<Energy> {
        vec![Energy {
            name: "",
            store: EnergyStore::Kinetic {
                inertia: self.mass,
                velocity: self.node.velocity_state().unwrap(),
            },
        }]
    }
}

fn mass(node: TranslationalNode) -> Mass {
    Mass {
        node,
        mass: 2.0,
        role: Role::Body,
        reads_force: true,
    }
}

/// A spring–damper from a node to the ground, writing its force.
#[derive(Debug, Clone)]
struct Damper {
    node: TranslationalNode,
    stiffness: f64,
    damping: f64,
    force: Signal<Force>,
    role: Role,
}

impl Part for Damper {
    fn role(&self) -> Role {
        self.role
    }
    fn signals_written(&self) -> Vec<usize> {
        vec![self.force.index()]
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let m = frame.motion(self.node);
        let f = m.position * self.stiffness + m.velocity * self.damping;
        frame.apply_force(self.node, Force(-f));
        frame.set_signal(self.force, f);
    }
    fn energy(&self) -> Vec<Energy> {
        vec![Energy {
            name: "",
            store: EnergyStore::Strain {
                stiffness: self.stiffness,
                deflection: vec![(self.node.position_state().unwrap(), 1.0)],
            },
        }]
    }
    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![PowerTerm::dissipated("damping")]
    }
    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let v = frame.motion(self.node).velocity;
        powers[0] = v * v * self.damping;
    }
}

/// An external force on a node, from an input.
#[derive(Debug, Clone)]
struct Push {
    node: TranslationalNode,
    force: Input<Force>,
}

impl Part for Push {
    fn role(&self) -> Role {
        Role::Element
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let f = frame.input(self.force);
        frame.apply_force(self.node, Force(f));
    }
    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![PowerTerm::supplied("work")]
    }
    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        powers[0] = frame.input(self.force) * frame.motion(self.node).velocity;
    }
}

/// Copies one signal into another, declaring (or not) what it reads.
#[derive(Debug, Clone)]
struct Relay {
    from: Signal<Force>,
    to: Signal<Force>,
    declares_read: bool,
    declares_write: bool,
    writes: bool,
}

impl Part for Relay {
    fn role(&self) -> Role {
        Role::Element
    }
    fn signals_read(&self) -> Vec<usize> {
        if self.declares_read {
            vec![self.from.index()]
        } else {
            Vec::new()
        }
    }
    fn signals_written(&self) -> Vec<usize> {
        if self.declares_write {
            vec![self.to.index()]
        } else {
            Vec::new()
        }
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let value = frame.signal(self.from);
        if self.writes {
            frame.set_signal(self.to, value);
        }
    }
}

/// A one-mass oscillator: the mass, a damper to the ground, and a push.
fn oscillator(m: &mut ModelBuilder) -> (TranslationalNode, Signal<Force>) {
    let node = m.translational_node("mass");
    m.part("mass", mass(node));
    let force = m.signal("damper", "force");
    m.part(
        "damper",
        Damper {
            node,
            stiffness: 8.0,
            damping: 0.4,
            force,
            role: Role::Element,
        },
    );
    let input = m.input("push");
    m.part("push", Push { node, force: input });
    (node, force)
}

#[test]
fn the_oscillator_builds() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let model = m.build().unwrap();
    assert_eq!(model.state_names(), ["mass_position", "mass_velocity"]);
}

/// Each variable's unit is that of the quantity it was declared with: a node's states are a
/// length and a velocity, the damper's signal a force (its field's type), the push a force;
/// an analysis point's input stands for the signal it cuts, so it has that signal's unit.
#[test]
fn every_variable_has_the_unit_of_its_declared_quantity() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let model = m.build().unwrap();
    let names = |units: &[ema_solver::params::Unit]| -> Vec<&str> {
        units.iter().map(|u| u.name).collect()
    };
    let states: Vec<_> = model.states().iter().map(|s| s.unit).collect();
    assert_eq!(names(&states), ["m", "m/s"]);
    assert_eq!(names(model.signal_units()), ["N"]);
    assert_eq!(names(model.input_units()), ["N"]);
    let cut = model.with_cut("damper_force", "damper_force_in").unwrap();
    assert_eq!(cut.input_names(), ["push", "damper_force_in"]);
    assert_eq!(names(cut.input_units()), ["N", "N"]);
    // The velocity's dimensions are the position's per second.
    let (position, velocity) = (states[0].dimension, states[1].dimension);
    assert_eq!((velocity.m, velocity.s), (position.m, position.s - 1));
}

#[test]
fn two_variables_of_one_name_are_refused() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let _again: Signal<Force> = m.signal("damper", "force");
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::DuplicateName {
            name: "damper_force".into()
        }
    );
}

#[test]
fn two_instances_of_one_name_at_one_level_are_refused() {
    // Two parts under one name whose variables differ: the names alone would not collide.
    let mut m = ModelBuilder::new();
    let (node, _) = oscillator(&mut m);
    let other = m.signal("damper2", "force");
    m.part(
        "damper",
        Damper {
            node,
            stiffness: 1.0,
            damping: 0.0,
            force: other,
            role: Role::Element,
        },
    );
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::DuplicateInstance {
            name: "damper".into()
        }
    );
    assert!(error.to_string().contains("distinct names"), "{error}");

    // Two scopes of one name.
    let mut m = ModelBuilder::new();
    m.scoped("left", |m| {
        oscillator(m);
        Ok(())
    })
    .unwrap();
    let error = m
        .scoped("left", |m| {
            oscillator(m);
            Ok(())
        })
        .unwrap_err();
    assert_eq!(
        error,
        ModelError::DuplicateInstance {
            name: "left".into()
        }
    );

    // The same instance name in two scopes is two instances.
    let mut m = ModelBuilder::new();
    for side in ["left", "right"] {
        m.scoped(side, |m| {
            oscillator(m);
            Ok(())
        })
        .unwrap();
    }
    let model = m.build().unwrap();
    assert!(model.quantity("right.mass_velocity").is_ok());
}

/// A component whose own parts and sub-components share its instance name.
struct Pair;

impl Component for Pair {
    type Connections = ();
    type Handle = ();
    fn declare(self, m: &mut ModelBuilder, name: &str, _: ()) -> Result<(), ModelError> {
        let node = m.translational_node(name);
        m.part(name, mass(node));
        let force = m.signal(name, "force");
        m.part(
            name,
            Damper {
                node,
                stiffness: 1.0,
                damping: 0.1,
                force,
                role: Role::Element,
            },
        );
        Ok(())
    }
}

#[test]
fn a_components_own_parts_share_its_name_and_a_second_component_does_not() {
    let mut m = ModelBuilder::new();
    m.add("cart", Pair, ()).unwrap();
    let error = m.add("cart", Pair, ()).unwrap_err();
    assert_eq!(
        error,
        ModelError::DuplicateInstance {
            name: "cart".into()
        }
    );
}

#[test]
fn names_that_cannot_name_anything_are_refused() {
    let mut m = ModelBuilder::new();
    let error = m.scoped("", |_| Ok(())).unwrap_err();
    assert!(
        matches!(&error, ModelError::InvalidName { reason, .. } if reason.contains("empty")),
        "{error}"
    );
    for bad in ["left.inner", "2nd", "with space"] {
        let error = m.scoped(bad, |_| Ok(())).unwrap_err();
        assert!(
            matches!(&error, ModelError::InvalidName { name, .. } if name == bad),
            "{bad}: {error}"
        );
        let error = m.add(bad, Pair, ()).unwrap_err();
        assert!(matches!(error, ModelError::InvalidName { .. }), "{bad}");
    }
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let _: Input<Force> = m.input("");
    assert!(matches!(
        m.build().unwrap_err(),
        ModelError::InvalidName { .. }
    ));
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let _ = m.state::<ema_solver::ports::Force>("filter", "");
    assert!(matches!(
        m.build().unwrap_err(),
        ModelError::InvalidName { .. }
    ));
}

#[test]
fn signals_need_exactly_one_writer_and_bodies_write_none() {
    // Declared, written by no part.
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let _orphan: Signal<Force> = m.signal("nobody", "force");
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::SignalWriters { signal, reason }
            if signal == "nobody_force" && reason.contains("no part")),
        "{error}"
    );
    // Written by two.
    let mut m = ModelBuilder::new();
    let (node, force) = oscillator(&mut m);
    m.part(
        "second",
        Damper {
            node,
            stiffness: 1.0,
            damping: 0.0,
            force,
            role: Role::Element,
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::SignalWriters { reason, .. } if reason.contains("both")),
        "{error}"
    );
}

#[test]
fn elements_reading_each_other_without_a_state_between_are_an_algebraic_loop() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let a = m.signal("a", "value");
    let b = m.signal("b", "value");
    let relay = |from, to| Relay {
        from,
        to,
        declares_read: true,
        declares_write: true,
        writes: true,
    };
    m.part("a", relay(b, a));
    m.part("b", relay(a, b));
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::AlgebraicLoop {
            parts: vec!["a".into(), "b".into()]
        }
    );
}

#[test]
fn an_alias_to_nothing_is_refused_with_the_nearest_name() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    m.alias("x", "mass_positon");
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::UnknownName {
            name: "mass_positon".into(),
            suggestion: Some("mass_position".into())
        }
    );
}

#[test]
fn a_signal_read_but_not_declared_is_found_by_the_probe() {
    let mut m = ModelBuilder::new();
    let (_, force) = oscillator(&mut m);
    let copy = m.signal("relay", "copy");
    m.part(
        "relay",
        Relay {
            from: force,
            to: copy,
            declares_read: false,
            declares_write: true,
            writes: true,
        },
    );
    let error = m.build().unwrap_err();
    let text = error.to_string();
    assert!(
        matches!(&error, ModelError::UndeclaredAccess { part, .. } if part == "relay")
            && text.contains("damper_force")
            && text.contains("signals_read"),
        "{text}"
    );
}

#[test]
fn a_signal_written_but_not_declared_or_declared_but_not_written_is_refused() {
    let mut m = ModelBuilder::new();
    let (_, force) = oscillator(&mut m);
    let copy: Signal<Force> = m.signal("relay", "copy");
    let other = m.signal("other", "value");
    m.part(
        "other",
        Relay {
            from: force,
            to: other,
            declares_read: true,
            declares_write: true,
            writes: true,
        },
    );
    // Writes `copy` without declaring it; `copy` then has no declared writer.
    m.part(
        "relay",
        Relay {
            from: force,
            to: copy,
            declares_read: true,
            declares_write: false,
            writes: true,
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::SignalWriters { signal, .. } if signal == "relay_copy"),
        "{error}"
    );

    let mut m = ModelBuilder::new();
    let (_, force) = oscillator(&mut m);
    let copy: Signal<Force> = m.signal("relay", "copy");
    m.part(
        "relay",
        Relay {
            from: force,
            to: copy,
            declares_read: true,
            declares_write: true,
            writes: false,
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::UndeclaredAccess { part, reason }
            if part == "relay" && reason.contains("did not write")),
        "{error}"
    );
}

#[test]
fn a_damper_marked_as_a_body_is_refused() {
    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part("mass", mass(node));
    let force = m.signal("damper", "force");
    m.part(
        "damper",
        Damper {
            node,
            stiffness: 8.0,
            damping: 0.4,
            force,
            role: Role::Body,
        },
    );
    // A body may not write a signal either: with the signal gone, the probe names the effort.
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::SignalWriters { reason, .. } if reason.contains("body")),
        "{error}"
    );

    /// A damper with no signal.
    #[derive(Debug, Clone)]
    struct Silent(TranslationalNode);
    impl Part for Silent {
        fn role(&self) -> Role {
            Role::Body
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let v = frame.motion(self.0).velocity;
            frame.apply_force(self.0, Force(-v * 0.4));
        }
    }
    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part("mass", mass(node));
    m.part("damper", Silent(node));
    let error = m.build().unwrap_err();
    let text = error.to_string();
    assert!(
        matches!(&error, ModelError::RoleContradiction { part, role: "Role::Body", .. }
            if part == "damper")
            && text.contains("Role::Element"),
        "{text}"
    );
}

#[test]
fn an_element_that_reads_a_nodes_sum_or_writes_its_velocity_is_refused() {
    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part(
        "mass",
        Mass {
            role: Role::Element,
            ..mass(node)
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::RoleContradiction { role: "Role::Element", reason, .. }
            if reason.contains("summed efforts")),
        "{error}"
    );

    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part(
        "mass",
        Mass {
            role: Role::Element,
            reads_force: false,
            ..mass(node)
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::RoleContradiction { reason, .. }
            if reason.contains("mass_velocity")),
        "{error}"
    );
}

#[test]
fn a_node_without_a_body_or_with_two_is_refused() {
    let mut m = ModelBuilder::new();
    let node = m.translational_node("floating");
    let force = m.signal("damper", "force");
    m.part(
        "damper",
        Damper {
            node,
            stiffness: 1.0,
            damping: 0.0,
            force,
            role: Role::Element,
        },
    );
    let error = m.build().unwrap_err();
    assert!(
        matches!(&error, ModelError::StateWithoutRate { state, hint }
            if state == "floating_position" && hint.contains("mass")),
        "{error}"
    );

    let mut m = ModelBuilder::new();
    let (node, _) = oscillator(&mut m);
    m.part("twin", mass(node));
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::StateRateTwice {
            state: "mass_position".into(),
            parts: vec!["mass".into(), "twin".into()]
        }
    );
}

#[test]
fn efforts_at_a_node_whose_body_ignores_them_are_refused() {
    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part(
        "mass",
        Mass {
            reads_force: false,
            ..mass(node)
        },
    );
    let input = m.input("push");
    m.part("push", Push { node, force: input });
    let error = m.build().unwrap_err();
    assert_eq!(
        error,
        ModelError::EffortsUnread {
            part: "push".into(),
            state: "mass_velocity".into()
        }
    );
}

/// The oscillator pushed by a constant force from rest: the work of the push is the damper's
/// heat plus the mass's and the spring's energy at the end, to the integration's tolerance; and
/// the balance of every part holds pointwise to round-off.
#[test]
fn the_energy_audit_closes_on_a_pushed_oscillator() {
    let mut m = ModelBuilder::new();
    oscillator(&mut m);
    let model = m.build().unwrap();
    let audited = model.with_energy_audit().unwrap();
    let terms = audited.audit_terms();
    let names: Vec<&str> = terms.iter().map(|t| t.term.name).collect();
    assert_eq!(names, ["damping", "work"]);
    assert_eq!(
        audited.state_names()[2..],
        ["energy_damping", "energy_work"]
    );
    assert_eq!(terms[0].parts, ["damper"]);
    for x in [[0.3, -1.2], [-2.0, 0.7]] {
        for b in model.power_balance(&x, &[1.5]).unwrap() {
            assert!(b.residual().abs() <= 1e-14 * b.scale().max(1.0), "{b:?}");
        }
    }
    let system = Driven::new(&audited, |_t: f64, u: &mut [f64]| u[0] = 1.5);
    let initial = vec![0.0; audited.state_count()];
    let mut last = initial.clone();
    DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-10,
        absolute_tolerance: 1e-12,
        ..AdaptiveOptions::default()
    })
    .unwrap()
    .solve(
        &system,
        &Problem {
            start_time: 0.0,
            end_time: 20.0,
            initial_state: &initial,
            breakpoints: &[],
        },
        &Sampling::Uniform { interval: 20.0 },
        &mut |_t: f64, x: &[f64]| last.copy_from_slice(x),
    )
    .unwrap();
    let stored: f64 = audited
        .stored_energies(&last, &[1.5])
        .unwrap()
        .iter()
        .map(|(_, e)| e)
        .sum();
    let (dissipated, supplied) = (last[2], last[3]);
    // ½·k·x² + ½·m·v²: the stores the parts stated.
    let by_hand = 0.5 * 8.0 * last[0] * last[0] + 0.5 * 2.0 * last[1] * last[1];
    assert!((stored - by_hand).abs() < 1e-14);
    assert!(supplied > 0.1 && dissipated > 0.0);
    let residual = supplied - dissipated - stored;
    assert!(
        residual.abs() < 1e-8 * supplied,
        "supplied {supplied}, dissipated {dissipated}, stored {stored}"
    );
    // The audit's quadratures leave the model's own states alone.
    let mut d = vec![0.0; audited.state_count()];
    let mut plain = vec![0.0; 2];
    audited.derivatives(&last, &[1.5], &mut d);
    model.derivatives(&last[..2], &[1.5], &mut plain);
    assert_eq!(d[..2], plain[..]);
}

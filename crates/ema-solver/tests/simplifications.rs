//! Simplifications are names the parts declare and honour; the modelling layer applies a set
//! of them part by part and gives the names no meaning of its own.
#![allow(clippy::unwrap_used)]

use ema_solver::model::{
    Frame, Model, ModelBuilder, Part, Role, Signal, Simplification, Simplifications,
    TranslationalNode,
};
use ema_solver::ports::Force;
use ema_solver::scalar::Scalar;

/// A simplification the spring below honours.
const LINEAR_SPRING: Simplification = Simplification::new("linear_spring");
/// One the damper below honours.
const NO_DAMPING: Simplification = Simplification::new("no_damping");

/// A unit mass on its node.
#[derive(Debug, Clone)]
struct Mass {
    node: TranslationalNode,
}

impl Part for Mass {
    fn role(&self) -> Role {
        Role::Body
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let v = frame.motion(self.node).velocity;
        let f = frame.net_force(self.node).value();
        frame.set_translational_rates(self.node, v, f);
    }
}

/// A hardening spring `k·x + k3·x³` to the ground; linear under [`LINEAR_SPRING`].
#[derive(Debug, Clone)]
struct Spring {
    node: TranslationalNode,
    cubic: f64,
    force: Signal<Force>,
}

impl Part for Spring {
    fn role(&self) -> Role {
        Role::Element
    }
    fn signals_written(&self) -> Vec<usize> {
        vec![self.force.index()]
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let x = frame.motion(self.node).position;
        let f = x * 4.0 + x * x * x * self.cubic;
        frame.apply_force(self.node, Force(-f));
        frame.set_signal(self.force, f);
    }
    fn simplifications(&self) -> Vec<Simplification> {
        vec![LINEAR_SPRING]
    }
    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        simplifications.contains(LINEAR_SPRING).then(|| Self {
            cubic: 0.0,
            ..self.clone()
        })
    }
}

/// A damper `c·v` to the ground; removed under [`NO_DAMPING`].
#[derive(Debug, Clone)]
struct Damper {
    node: TranslationalNode,
    damping: f64,
}

impl Part for Damper {
    fn role(&self) -> Role {
        Role::Element
    }
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let v = frame.motion(self.node).velocity;
        frame.apply_force(self.node, Force(-(v * self.damping)));
    }
    fn simplifications(&self) -> Vec<Simplification> {
        vec![NO_DAMPING]
    }
    fn simplified(&self, simplifications: &Simplifications) -> Option<Self> {
        simplifications.contains(NO_DAMPING).then(|| Self {
            damping: 0.0,
            ..self.clone()
        })
    }
}

fn oscillator() -> Model {
    let mut m = ModelBuilder::new();
    let node = m.translational_node("mass");
    m.part("mass", Mass { node });
    let force = m.signal("spring", "force");
    m.part(
        "spring",
        Spring {
            node,
            cubic: 100.0,
            force,
        },
    );
    m.part("damper", Damper { node, damping: 0.5 });
    m.build().unwrap()
}

/// The acceleration at x = 0.5 m, v = 2 m/s.
fn acceleration(model: &Model) -> f64 {
    let mut derivative = [f64::NAN; 2];
    model.derivatives(&[0.5, 2.0], &[], &mut derivative);
    derivative[1]
}

#[test]
fn a_model_lists_the_simplifications_its_parts_honour() {
    assert_eq!(oscillator().simplifications(), [LINEAR_SPRING, NO_DAMPING]);
    assert_eq!(LINEAR_SPRING.name(), "linear_spring");
    assert_eq!(NO_DAMPING.to_string(), "no_damping");
}

#[test]
fn each_part_applies_the_simplifications_it_honours_and_no_other() {
    let model = oscillator();
    let (spring, cubic, damper) = (4.0 * 0.5, 100.0 * 0.125, 0.5 * 2.0);
    assert_eq!(acceleration(&model), -(spring + cubic) - damper);
    let asked = |s: Simplifications| acceleration(&model.simplified(&s));
    assert_eq!(asked(Simplifications::NONE), -(spring + cubic) - damper);
    assert_eq!(
        asked(Simplifications::only(LINEAR_SPRING)),
        -spring - damper
    );
    assert_eq!(asked(Simplifications::only(NO_DAMPING)), -(spring + cubic));
    assert_eq!(
        asked(Simplifications::only(LINEAR_SPRING).with(NO_DAMPING)),
        -spring
    );
    assert_eq!(asked(Simplifications::ALL), -spring);
    // A name no part honours changes nothing.
    let unknown = Simplification::new("clearance_closed");
    assert_eq!(
        asked(Simplifications::only(unknown)),
        -(spring + cubic) - damper
    );
}

#[test]
fn a_set_is_the_union_of_its_names() {
    let set: Simplifications = [NO_DAMPING, LINEAR_SPRING, NO_DAMPING]
        .into_iter()
        .collect();
    assert_eq!(set, Simplifications::only(NO_DAMPING).with(LINEAR_SPRING));
    assert!(set.contains(LINEAR_SPRING) && set.contains(NO_DAMPING));
    assert!(!set.contains(Simplification::new("other")));
    assert!(Simplifications::ALL.contains(Simplification::new("other")));
    assert!(!Simplifications::NONE.contains(LINEAR_SPRING));
}

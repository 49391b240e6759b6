//! The motor block: winding and rotor dynamics; declared in a model, the owner of a rotor
//! node and of the winding current.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Energy, EnergyStore, Frame, ModelBuilder, ModelError, Parameter, ParameterVisitor,
    Part, PowerTerm, Role, RotationalNode, Signal, StateId,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::ports::{Current, RotationalMotion, Torque, Voltage};
use ema_solver::scalar::{Scalar, constant, value_of};

use crate::parameters::MotorParameters;
use crate::thermal::WindingSignals;

/// The kinematics the motor shows to its neighbours, read from its states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorPorts<S = f64> {
    /// The rotor shaft: angle θm (rad) and speed ωm (rad/s), positive in the direction that
    /// extends the rod.
    pub shaft: RotationalMotion<S>,
    /// The winding current i, A (positive produces positive torque).
    pub current: Current<S>,
}

/// The efforts the motor takes to compute its derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorEfforts<S = f64> {
    /// The terminal voltage V applied by the drive, V.
    pub voltage: Voltage<S>,
    /// The torque the gear demands from the shaft (Tin), N·m. It acts *against* positive
    /// rotation: a positive value brakes a rotor that turns in the positive direction.
    pub load_torque: Torque<S>,
}

/// What a motor turns into heat, W.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorLosses<S = f64> {
    /// Copper loss `R·i²`.
    pub copper: S,
    /// The conversion term `f·(Ke − Kt)·i·ωm`: the spec's `Ke` and `Kt` differ, so the winding
    /// gives up `Ke·ωm·i` to make `Kt·i·ωm` at the shaft (negative where `Kt > Ke`).
    pub conversion: S,
    /// Viscous loss `Bm·ωm²`.
    pub viscous: S,
}

/// A permanent-magnet DC motor with validated parameters.
///
/// States, in order: the current i (A), the rotor angle θm (rad), the rotor speed ωm (rad/s).
#[derive(Debug, Clone, PartialEq)]
pub struct Motor {
    parameters: MotorParameters,
    /// The same numbers as the equations read them (see [`Parameter`]).
    coefficients: MotorCoefficients,
    winding: Option<WindingSignals>,
}

/// The motor's parameters as its equations read them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MotorCoefficients {
    resistance: Parameter,
    inductance: Parameter,
    back_emf_constant: Parameter,
    torque_constant: Parameter,
    rotor_inertia: Parameter,
    viscous_friction: Parameter,
}

impl MotorCoefficients {
    fn of(p: &MotorParameters) -> Self {
        Self {
            resistance: p.resistance.into(),
            inductance: p.inductance.into(),
            back_emf_constant: p.back_emf_constant.into(),
            torque_constant: p.torque_constant.into(),
            rotor_inertia: p.rotor_inertia.into(),
            viscous_friction: p.viscous_friction.into(),
        }
    }
}

impl Motor {
    /// The number of states (current, angle, speed).
    pub const STATE_COUNT: usize = 3;
    /// Index of the current i (A) in the motor's state slice.
    pub const CURRENT: usize = 0;
    /// Index of the rotor angle θm (rad) in the motor's state slice.
    pub const ANGLE: usize = 1;
    /// Index of the rotor speed ωm (rad/s) in the motor's state slice.
    pub const SPEED: usize = 2;

    /// A motor with `parameters`, after checking them with [`MotorParameters::validate`].
    pub fn new(parameters: MotorParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            parameters,
            coefficients: MotorCoefficients::of(&parameters),
            winding: None,
        })
    }

    /// Shows `visit` the parameters its equations read, under their keys (see
    /// [`ema_solver::model::Part::visit_parameters`]).
    pub fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        let c = &mut self.coefficients;
        visit("motor.resistance", &mut c.resistance);
        visit("motor.inductance", &mut c.inductance);
        visit("motor.back_emf_constant", &mut c.back_emf_constant);
        visit("motor.torque_constant", &mut c.torque_constant);
        visit("motor.rotor_inertia", &mut c.rotor_inertia);
        visit("motor.viscous_friction", &mut c.viscous_friction);
    }

    /// The same motor reading its resistance and the factor on `Kt` and `Ke` from `winding`
    /// (a [`crate::WindingCondition`]: hot resistance, phase loss) instead of its parameters.
    pub fn with_winding_signals(mut self, winding: WindingSignals) -> Self {
        self.winding = Some(winding);
        self
    }

    /// The motor's parameters.
    pub fn parameters(&self) -> &MotorParameters {
        &self.parameters
    }

    /// The electromagnetic torque Tm = Kt·i, N·m.
    #[inline]
    pub fn torque<S: Scalar>(&self, current: Current<S>) -> Torque<S> {
        Torque(current.value() * self.coefficients.torque_constant.at::<S>())
    }

    /// The back-EMF Ke·ωm, V, at the rotor speed `speed` (rad/s).
    #[inline]
    pub fn back_emf<S: Scalar>(&self, speed: S) -> Voltage<S> {
        Voltage(speed * self.coefficients.back_emf_constant.at::<S>())
    }

    /// The losses at current `current` (A) and speed `speed` (rad/s), with the winding
    /// resistance `resistance` (Ω) and `factor` on `Kt` and `Ke` (1 and the parameters'
    /// resistance for a healthy winding at its reference temperature).
    #[inline]
    pub fn losses<S: Scalar>(
        &self,
        current: S,
        speed: S,
        resistance: S,
        factor: S,
    ) -> MotorLosses<S> {
        let c = &self.coefficients;
        MotorLosses {
            copper: resistance * current * current,
            conversion: factor
                * current
                * speed
                * (c.back_emf_constant.at::<S>() - c.torque_constant.at::<S>()),
            viscous: speed * speed * c.viscous_friction.at::<S>(),
        }
    }

    /// The energy it holds, `½·L·i² + ½·Jm·ωm²`, J.
    #[inline]
    pub fn stored_energy<S: Scalar>(&self, current: S, speed: S) -> S {
        let c = &self.coefficients;
        current * current * (c.inductance.at::<S>() * 0.5)
            + speed * speed * (c.rotor_inertia.at::<S>() * 0.5)
    }
}

impl Motor {
    /// The kinematics it shows, from its states `[i, θm, ωm]`.
    #[inline(always)]
    pub fn ports<S: Scalar>(&self, state: &[S; Self::STATE_COUNT]) -> MotorPorts<S> {
        MotorPorts {
            shaft: RotationalMotion {
                angle: state[Self::ANGLE],
                speed: state[Self::SPEED],
            },
            current: Current(state[Self::CURRENT]),
        }
    }

    /// The derivatives of `[i, θm, ωm]` with the parameters' winding (resistance R, factor 1
    /// on `Kt` and `Ke`): [`Motor::derivatives_in_condition`] at a healthy winding at its
    /// reference temperature.
    #[inline(always)]
    pub fn derivatives<S: Scalar>(
        &self,
        state: &[S; Self::STATE_COUNT],
        efforts: &MotorEfforts<S>,
    ) -> [S; Self::STATE_COUNT] {
        self.derivatives_in_condition(
            state,
            efforts,
            self.coefficients.resistance.at::<S>(),
            constant(1.0),
        )
    }

    /// The derivatives of `[i, θm, ωm]` with the winding resistance `resistance` (Ω) and
    /// `factor` on `Kt` and `Ke` (a hot or faulty winding):
    ///
    /// ```text
    /// L·di/dt = V − R·i − f·Ke·ωm,   dθm/dt = ωm,   Jm·dωm/dt = f·Kt·i − Bm·ωm − Tin
    /// ```
    #[inline(always)]
    pub fn derivatives_in_condition<S: Scalar>(
        &self,
        state: &[S; Self::STATE_COUNT],
        efforts: &MotorEfforts<S>,
        resistance: S,
        factor: S,
    ) -> [S; Self::STATE_COUNT] {
        let c = &self.coefficients;
        let current = state[Self::CURRENT];
        let speed = state[Self::SPEED];
        let winding_voltage =
            efforts.voltage.value() - current * resistance - self.back_emf(speed * factor).value();
        let net_torque = self.torque(Current(current * factor)).value()
            - speed * c.viscous_friction.at::<S>()
            - efforts.load_torque.value();
        let mut derivative = *state;
        derivative[Self::CURRENT] = c.inductance.divide(winding_voltage);
        derivative[Self::ANGLE] = speed;
        derivative[Self::SPEED] = c.rotor_inertia.divide(net_torque);
        derivative
    }
}

/// What a motor gives a model: its rotor node and its winding current.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MotorHandle {
    /// The rotor: states `{name}_angle`, `{name}_speed`.
    pub rotor: RotationalNode,
    /// The winding current, state `{name}_current`.
    pub current: StateId,
}

/// A [`Motor`] in a model, fed by a voltage signal.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorPart {
    motor: Motor,
    handle: MotorHandle,
    voltage: Signal<Voltage>,
}

impl Handles for MotorPart {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self.handle, visitor; rotor, current);
        ema_solver::visit_fields!(self.motor, visitor; winding);
        ema_solver::visit_fields!(self, visitor; voltage);
    }
}

impl MotorPart {
    /// The winding's resistance (Ω) and factor on `Kt` and `Ke`: the parameters' and 1, or
    /// the signals of a [`crate::WindingCondition`].
    #[inline(always)]
    fn winding<S: Scalar>(&self, frame: &Frame<'_, S>) -> (S, S) {
        match self.motor.winding {
            None => (self.motor.coefficients.resistance.at::<S>(), constant(1.0)),
            Some(w) => (frame.signal(w.resistance), frame.signal(w.constant_factor)),
        }
    }
}

impl Part for MotorPart {
    fn role(&self) -> Role {
        Role::Body
    }

    fn signals_read(&self) -> Vec<usize> {
        let mut read = vec![self.voltage.index()];
        if let Some(w) = self.motor.winding {
            read.extend([w.resistance.index(), w.constant_factor.index()]);
        }
        read
    }

    // Always: a compiled model's evaluation is one function only if every part inlines.
    #[inline(always)]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let rotor = self.handle.rotor;
        let state = [
            frame.state(self.handle.current),
            frame.state(rotor.angle_state()),
            frame.state(rotor.speed_state()),
        ];
        // The elements applied their torques to the rotor; the gear's demand Tin is their
        // negative sum.
        let efforts = MotorEfforts {
            voltage: Voltage(frame.signal(self.voltage)),
            load_torque: -frame.net_torque(rotor),
        };
        let (resistance, factor) = self.winding(frame);
        let derivative = self
            .motor
            .derivatives_in_condition(&state, &efforts, resistance, factor);
        frame.set_derivative(self.handle.current, derivative[Motor::CURRENT]);
        frame.set_derivative(rotor.angle_state(), derivative[Motor::ANGLE]);
        frame.set_derivative(rotor.speed_state(), derivative[Motor::SPEED]);
    }

    fn energy(&self) -> Vec<Energy> {
        vec![Energy {
            name: "",
            store: EnergyStore::Kinetic {
                inertia: self.motor.parameters.rotor_inertia,
                velocity: self.handle.rotor.speed_state(),
            },
        }]
    }

    // The winding's magnetic energy is not a mechanical store of the modal participation.
    fn stored_energy<S: Scalar>(&self, frame: &Frame<'_, S>) -> S {
        self.motor.stored_energy(
            frame.state(self.handle.current),
            frame.rotation(self.handle.rotor).speed,
        )
    }

    /// The electrical power at the terminals, split by its sign (drawn from the drive,
    /// regenerated into it), and the motor's losses.
    fn power_terms(&self) -> Vec<PowerTerm> {
        vec![
            PowerTerm::supplied("drawn"),
            PowerTerm::supplied("regenerated"),
            PowerTerm::dissipated("copper"),
            PowerTerm::dissipated("conversion"),
            PowerTerm::dissipated("viscous"),
        ]
    }

    fn visit_parameters(&mut self, visit: &mut ParameterVisitor<'_>) {
        self.motor.visit_parameters(visit);
    }

    fn powers<S: Scalar>(&self, frame: &Frame<'_, S>, powers: &mut [S]) {
        let current = frame.state(self.handle.current);
        let speed = frame.rotation(self.handle.rotor).speed;
        let (resistance, factor) = self.winding(frame);
        let electrical = frame.signal(self.voltage) * current;
        let zero = constant::<S>(0.0);
        let (drawn, regenerated) = if value_of(electrical) > 0.0 {
            (electrical, zero)
        } else {
            (zero, electrical)
        };
        let losses = self.motor.losses(current, speed, resistance, factor);
        let values = [
            drawn,
            regenerated,
            losses.copper,
            losses.conversion,
            losses.viscous,
        ];
        for (slot, value) in powers.iter_mut().zip(values) {
            *slot = value;
        }
    }
}

/// Declared fed by the voltage signal `connections`; owns the states `{name}_current`,
/// `{name}_angle`, `{name}_speed`, in that order.
impl Component for Motor {
    type Connections = Signal<Voltage>;
    type Handle = MotorHandle;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        voltage: Signal<Voltage>,
    ) -> Result<MotorHandle, ModelError> {
        let current = model.state::<Current>(name, "current");
        let rotor = model.rotational_node(name);
        let handle = MotorHandle { rotor, current };
        model.part(
            name,
            MotorPart {
                motor: self,
                handle,
                voltage,
            },
        );
        Ok(handle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use ema_solver::model::Input;

    fn motor() -> Motor {
        Motor::new(MotorParameters::default()).unwrap()
    }

    #[test]
    fn new_rejects_invalid_parameters() {
        let err = Motor::new(MotorParameters {
            inductance: 0.0,
            ..MotorParameters::default()
        })
        .unwrap_err();
        assert_eq!(err.key, "motor.inductance");
    }

    #[test]
    fn declared_names_and_order() {
        let mut model = ModelBuilder::new();
        let voltage = model.signal::<Voltage>("", "voltage");
        let handle = model.add("motor", motor(), voltage).unwrap();
        assert_eq!(handle.current.index(), Motor::CURRENT);
        assert_eq!(handle.rotor.angle_state().index(), Motor::ANGLE);
        assert_eq!(handle.rotor.speed_state().index(), Motor::SPEED);
        // The voltage has no writer yet: the declaration is refused, naming it.
        let err = model.build().unwrap_err().to_string();
        assert!(err.contains("voltage"), "{err}");
    }

    #[test]
    fn ports_read_the_states() {
        let ports = motor().ports(&[3.0, -2.0, 7.5]);
        assert_eq!(ports.current, Current(3.0));
        assert_eq!(ports.shaft.angle, -2.0);
        assert_eq!(ports.shaft.speed, 7.5);
    }

    #[test]
    fn torque_and_back_emf_are_linear() {
        let m = motor();
        assert_relative_eq!(m.torque(Current(10.0)).value(), 1.79, max_relative = 1e-15);
        assert_relative_eq!(m.back_emf(100.0).value(), 25.0, max_relative = 1e-15);
    }

    #[test]
    fn derivatives_match_hand_formulas() {
        let m = motor();
        let p = *m.parameters();
        let (i, theta, omega, v, tl) = (4.0, 0.3, 120.0, 48.0, 0.2);
        let d = m.derivatives(
            &[i, theta, omega],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque(tl),
            },
        );
        assert_relative_eq!(
            d[0],
            (v - p.resistance * i - p.back_emf_constant * omega) / p.inductance,
            max_relative = 1e-14
        );
        assert_eq!(d[1], omega);
        assert_relative_eq!(
            d[2],
            (p.torque_constant * i - p.viscous_friction * omega - tl) / p.rotor_inertia,
            max_relative = 1e-14
        );
    }

    #[test]
    fn a_healthy_winding_is_the_condition_at_the_parameters_resistance_and_factor_one() {
        let m = motor();
        let p = *m.parameters();
        let efforts = MotorEfforts {
            voltage: Voltage(48.0),
            load_torque: Torque(0.2),
        };
        for state in [[4.0, 0.3, 120.0], [-7.5, -2.0, -310.0], [0.0, 0.0, 0.0]] {
            assert_eq!(
                m.derivatives(&state, &efforts),
                m.derivatives_in_condition(&state, &efforts, p.resistance, 1.0)
            );
        }
    }

    #[test]
    fn a_hot_or_faulty_winding_scales_resistance_and_both_constants() {
        let m = motor();
        let p = *m.parameters();
        let (i, omega, v, tl) = (4.0, 120.0, 48.0, 0.2);
        let (resistance, factor) = (1.3 * p.resistance, 2.0 / 3.0);
        let d = m.derivatives_in_condition(
            &[i, 0.3, omega],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque(tl),
            },
            resistance,
            factor,
        );
        assert_relative_eq!(
            d[Motor::CURRENT],
            (v - resistance * i - factor * p.back_emf_constant * omega) / p.inductance,
            max_relative = 1e-14
        );
        assert_eq!(d[Motor::ANGLE], omega);
        assert_relative_eq!(
            d[Motor::SPEED],
            (factor * p.torque_constant * i - p.viscous_friction * omega - tl) / p.rotor_inertia,
            max_relative = 1e-14
        );
    }

    /// The voltage and the winding's condition, written from inputs.
    #[derive(Debug, Clone)]
    struct Supply {
        voltage: (Input<Voltage>, Signal<Voltage>),
        resistance: Input<crate::thermal::Resistance>,
        factor: Input<crate::thermal::Ratio>,
        winding: WindingSignals,
    }

    impl Part for Supply {
        fn role(&self) -> Role {
            Role::Element
        }
        fn signals_written(&self) -> Vec<usize> {
            let w = &self.winding;
            vec![
                self.voltage.1.index(),
                w.resistance.index(),
                w.constant_factor.index(),
                w.temperature.index(),
            ]
        }
        fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
            let w = &self.winding;
            let voltage = frame.input(self.voltage.0);
            let resistance = frame.input(self.resistance);
            let factor = frame.input(self.factor);
            frame.set_signal(self.voltage.1, voltage);
            frame.set_signal(w.resistance, resistance);
            frame.set_signal(w.constant_factor, factor);
            frame.set_signal(w.temperature, constant(20.0));
        }
    }

    #[test]
    fn a_declared_motor_reads_its_winding_condition_from_the_signals() {
        let mut model = ModelBuilder::new();
        let inputs = (
            model.input("voltage_input"),
            model.input("resistance_input"),
            model.input("factor_input"),
        );
        let voltage = model.signal::<Voltage>("", "voltage");
        let winding = WindingSignals::declare(&mut model, "winding");
        model.part(
            "supply",
            Supply {
                voltage: (inputs.0, voltage),
                resistance: inputs.1,
                factor: inputs.2,
                winding,
            },
        );
        model
            .add("motor", motor().with_winding_signals(winding), voltage)
            .unwrap();
        let model = model.build().unwrap();
        let state = [4.0, 0.3, 120.0];
        let (v, resistance, factor) = (48.0, 0.45, 2.0 / 3.0);
        let mut derivative = [f64::NAN; 3];
        model.derivatives(&state, &[v, resistance, factor], &mut derivative);
        // No element loads the rotor: Tin = 0.
        let expected = motor().derivatives_in_condition(
            &state,
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque::ZERO,
            },
            resistance,
            factor,
        );
        assert_eq!(derivative, expected);
        assert_ne!(
            expected,
            motor().derivatives(
                &state,
                &MotorEfforts {
                    voltage: Voltage(v),
                    load_torque: Torque::ZERO,
                }
            )
        );
    }

    #[test]
    fn locked_rotor_current_settles_at_v_over_r() {
        let m = motor();
        let p = *m.parameters();
        let v = 24.0;
        let mut d;
        // At standstill with i = V/R, the winding is in equilibrium.
        d = m.derivatives(
            &[v / p.resistance, 0.0, 0.0],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque(p.torque_constant * v / p.resistance),
            },
        );
        assert_eq!(d, [0.0, 0.0, 0.0]);
        // At i = 0 the slope is V/L, the start of the exponential V/R·(1 − exp(−t R/L)).
        d = m.derivatives(
            &[0.0, 0.0, 0.0],
            &MotorEfforts {
                voltage: Voltage(v),
                load_torque: Torque::ZERO,
            },
        );
        assert_relative_eq!(d[0], v / p.inductance, max_relative = 1e-15);
    }
}

//! The winding's condition and its heating: the hot resistance `R(T) = R₂₀·(1 + α(T − 20 °C))`,
//! the loss of one of three phases, and a two-node thermal network winding → housing → ambient.
//!
//! ```text
//! Cw·dθw/dt = R(T)·i² − (θw − θh)/Rwh        θ = T − T_ambient (rise above ambient, K)
//! Ch·dθh/dt = (θw − θh)/Rwh − θh/Rha
//! ```
//!
//! The temperatures are states as rises above the ambient, so that every state starts at zero
//! as the model's others do; the signals `winding_temperature` and `housing_temperature` give
//! them in °C.
//!
//! **Loss of one of three phases.** The motor is the DC equivalent of a three-phase machine
//! whose three phase windings each contribute a third of the back-EMF, of the torque per amp
//! and of the resistance the drive sees. With one phase open and the drive commutating on the
//! two healthy ones, averaged over a revolution, `Kt`, `Ke` and `R` each scale by 2/3: the
//! torque at the current limit drops by a third, and `Kt/Ke` and the motor's passivity are
//! kept. A phase-resolved model (torque ripple at six times the electrical frequency) would
//! need states that the spec's DC-equivalent motor does not have.

use ema_solver::ParameterError;
use ema_solver::model::{
    Component, Frame, Input, ModelBuilder, ModelError, Part, Role, Signal, StateId,
};
use ema_solver::model::{Handles, SlotVisitor};
use ema_solver::params::{Field, Range, Rule, Section};
use ema_solver::scalar::{Scalar, constant};
use ema_solver::{number_parameter, switch_parameter};
use serde::{Deserialize, Serialize};

use crate::parameters::MotorParameters;

/// Temperature coefficient of copper's resistance at 20 °C, 1/K (IEC 60028, annealed copper).
pub const COPPER_TEMPERATURE_COEFFICIENT: f64 = 0.00393;
/// Temperature at which `motor.resistance` is given, °C.
pub const RESISTANCE_REFERENCE_TEMPERATURE: f64 = 20.0;
/// Factor on `Kt`, `Ke` and `R` with one of three phases lost (see the module documentation).
pub const PHASE_LOSS_FACTOR: f64 = 2.0 / 3.0;

use ema_solver::quantity::TemperatureDifference;
pub use ema_solver::quantity::{Power, Ratio, Resistance, Temperature};

/// The `[thermal]` section: the winding's two-node thermal network. Each field's unit, range
/// and meaning are declared once, in [`Section::FIELDS`].
///
/// Defaults (decided; the spec gives no thermal data): the copper of a ~1 kW servo motor of
/// this torque constant, about 0.52 kg at 385 J/(kg·K), gives `Cw = 200 J/K`; an aluminium
/// housing of 3 kg at 900 J/(kg·K) gives `Ch = 2700 J/K`; `Rwh = 0.4 K/W` and `Rha = 0.8 K/W`
/// are in the range servo-motor data sheets give for the winding-to-housing and (natural
/// convection, flange-mounted) housing-to-ambient resistances of this size. The insulation
/// limit is class F, 155 °C (IEC 60085).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalParameters {
    /// Whether the thermal network is part of the model (it adds two states).
    pub enabled: bool,
    /// Ambient temperature (every temperature starts there).
    pub ambient_temperature: f64,
    /// Thermal capacitance of the winding Cw.
    pub winding_capacitance: f64,
    /// Thermal capacitance of the housing Ch.
    pub housing_capacitance: f64,
    /// Thermal resistance winding → housing Rwh.
    pub winding_to_housing_resistance: f64,
    /// Thermal resistance housing → ambient Rha.
    pub housing_to_ambient_resistance: f64,
    /// Temperature coefficient α of the winding resistance.
    pub temperature_coefficient: f64,
    /// The insulation class's limit.
    pub insulation_limit: f64,
}

impl Default for ThermalParameters {
    fn default() -> Self {
        Self {
            enabled: false,
            ambient_temperature: 20.0,
            winding_capacitance: 200.0,
            housing_capacitance: 2700.0,
            winding_to_housing_resistance: 0.4,
            housing_to_ambient_resistance: 0.8,
            temperature_coefficient: COPPER_TEMPERATURE_COEFFICIENT,
            insulation_limit: 155.0,
        }
    }
}

impl Section for ThermalParameters {
    const NAME: &'static str = "thermal";
    const FIELDS: &'static [Field<Self>] = &[
        switch_parameter!(
            enabled,
            "winding thermal network in the model (adds two states; on in fault and mission runs)"
        ),
        number_parameter!(
            ambient_temperature,
            "°C",
            Range::FINITE,
            "ambient, and every temperature's start"
        ),
        number_parameter!(
            winding_capacitance,
            "J/K",
            Range::POSITIVE,
            "winding heat capacity Cw"
        ),
        number_parameter!(
            housing_capacitance,
            "J/K",
            Range::POSITIVE,
            "housing heat capacity Ch"
        ),
        number_parameter!(
            winding_to_housing_resistance,
            "K/W",
            Range::POSITIVE,
            "thermal resistance winding → housing Rwh"
        ),
        number_parameter!(
            housing_to_ambient_resistance,
            "K/W",
            Range::POSITIVE,
            "thermal resistance housing → ambient Rha"
        ),
        // Winding conductors: copper and aluminium about +0.004, resistance alloys near 0;
        // beyond this the resistance would change by more than a factor of 2 per 100 K.
        number_parameter!(
            temperature_coefficient,
            "1/K",
            Range::FINITE.plausible(-1e-3, 1e-2),
            "α of R(T) = R20·(1 + α(T − 20 °C)), copper 0.00393"
        ),
        number_parameter!(
            insulation_limit,
            "°C",
            Range::of(Rule::Relative(
                "finite and above thermal.ambient_temperature",
            )),
            "insulation class limit (class F: 155)"
        ),
    ];
}

impl ThermalParameters {
    /// Checks every value against its declaration ([`Section::FIELDS`]), then the rules
    /// between them: the insulation limit above the ambient, and a winding resistance that
    /// stays positive from the ambient to the limit.
    ///
    /// # Errors
    /// The first value out of range, named by its key.
    pub fn validate(&self) -> Result<(), ParameterError> {
        self.check_fields()?;
        if !(self.insulation_limit > self.ambient_temperature && self.insulation_limit.is_finite())
        {
            return Err(ParameterError::new(
                "thermal.insulation_limit",
                self.insulation_limit,
                format!(
                    "finite and above thermal.ambient_temperature = {} °C",
                    self.ambient_temperature
                ),
            ));
        }
        // R(T) must stay positive up to the limit, or the continuous rating is not a number.
        let factor = |t: f64| 1.0 + self.temperature_coefficient * (t - 20.0);
        if factor(self.insulation_limit) <= 0.0 || factor(self.ambient_temperature) <= 0.0 {
            return Err(ParameterError::new(
                "thermal.temperature_coefficient",
                self.temperature_coefficient,
                "a value for which the winding resistance stays positive from the ambient \
                 temperature to the insulation limit",
            ));
        }
        Ok(())
    }

    /// The winding resistance at `temperature` (°C) of a winding of `resistance_20` Ω at 20 °C.
    pub fn hot_resistance(&self, resistance_20: f64, temperature: f64) -> f64 {
        resistance_20
            * (1.0
                + self.temperature_coefficient * (temperature - RESISTANCE_REFERENCE_TEMPERATURE))
    }

    /// The RMS current the winding carries continuously with its temperature at the
    /// insulation limit: `√((T_lim − T_a)/((Rwh + Rha)·R(T_lim)))`, A.
    pub fn continuous_current(&self, resistance_20: f64) -> f64 {
        let rise = self.insulation_limit - self.ambient_temperature;
        let total = self.winding_to_housing_resistance + self.housing_to_ambient_resistance;
        (rise / (total * self.hot_resistance(resistance_20, self.insulation_limit))).sqrt()
    }
}

/// The signals through which the motor sees its winding's condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindingSignals {
    /// The resistance the winding has now, Ω.
    pub resistance: Signal<Resistance>,
    /// The factor on `Kt` and `Ke` (1 when healthy).
    pub constant_factor: Signal<Ratio>,
    /// The winding temperature, °C.
    pub temperature: Signal<Temperature>,
}

impl Handles for WindingSignals {
    #[inline(always)]
    fn visit_handles<V: SlotVisitor>(&mut self, visitor: &mut V) {
        ema_solver::visit_fields!(self, visitor; resistance, constant_factor, temperature);
    }
}

impl WindingSignals {
    /// Declares the signals `{name}_resistance`, `{name}_constant_factor` and
    /// `{name}_temperature`, before the motor that reads them (the [`WindingCondition`]
    /// declared later writes them).
    pub fn declare(model: &mut ModelBuilder, name: &str) -> Self {
        Self {
            resistance: model.signal(name, "resistance"),
            constant_factor: model.signal(name, "constant_factor"),
            temperature: model.signal(name, "temperature"),
        }
    }
}

/// The winding's condition as an element: hot resistance from the thermal state (when the
/// network is declared), and the phase loss from its activation input (when the fault is).
#[derive(Debug, Clone, PartialEq)]
pub struct WindingCondition {
    resistance_20: f64,
    thermal: ThermalParameters,
}

impl WindingCondition {
    /// The condition of a winding of `motor` with the thermal data `thermal`.
    ///
    /// # Errors
    /// A parameter out of range.
    pub fn new(
        motor: &MotorParameters,
        thermal: &ThermalParameters,
    ) -> Result<Self, ParameterError> {
        motor.validate()?;
        thermal.validate()?;
        Ok(Self {
            resistance_20: motor.resistance,
            thermal: *thermal,
        })
    }

    /// The resistance (Ω) and the factor on the constants at `temperature` (°C) and phase-loss
    /// activation `phase_loss` (0 healthy, 1 one phase lost).
    pub fn resistance_and_factor<S: Scalar>(&self, temperature: S, phase_loss: S) -> (S, S) {
        let hot = (temperature - RESISTANCE_REFERENCE_TEMPERATURE)
            * (self.resistance_20 * self.thermal.temperature_coefficient)
            + self.resistance_20;
        let factor = phase_loss * (PHASE_LOSS_FACTOR - 1.0) + 1.0;
        (hot * factor, factor)
    }
}

/// What a winding condition reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindingConnections {
    /// The signals it writes (declared with [`WindingSignals::declare`]).
    pub signals: WindingSignals,
    /// The winding current state, A.
    pub current: StateId,
    /// Declare the thermal network (two states) or keep the winding at the ambient.
    pub thermal: bool,
    /// The phase-loss activation (0 before the fault's onset, 1 after), when the run has it.
    pub phase_loss: Option<Input<Ratio>>,
}

/// What a winding condition gives back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindingHandle {
    /// The signals the motor reads.
    pub signals: WindingSignals,
    /// The temperature rises of the winding and the housing above the ambient, K.
    pub temperature_rises: Option<(StateId, StateId)>,
    /// The housing temperature, °C, when the network is declared.
    pub housing_temperature: Option<Signal<Temperature>>,
    /// The copper loss R(T)·i², W.
    pub copper_loss: Signal<Power>,
}

/// The part of a [`WindingCondition`].
#[derive(Debug, Clone, PartialEq)]
pub struct WindingConditionPart {
    condition: WindingCondition,
    connections: WindingConnections,
    handle: WindingHandle,
}

impl Part for WindingConditionPart {
    fn role(&self) -> Role {
        Role::Element
    }

    fn signals_written(&self) -> Vec<usize> {
        let s = &self.handle.signals;
        let mut written = vec![
            s.resistance.index(),
            s.constant_factor.index(),
            s.temperature.index(),
            self.handle.copper_loss.index(),
        ];
        written.extend(self.handle.housing_temperature.map(|h| h.index()));
        written
    }

    #[inline]
    fn evaluate<S: Scalar>(&self, frame: &mut Frame<'_, S>) {
        let t = &self.condition.thermal;
        let ambient = t.ambient_temperature;
        let (winding_rise, housing_rise) = match self.handle.temperature_rises {
            Some((w, h)) => (frame.state(w), frame.state(h)),
            None => (constant(0.0), constant(0.0)),
        };
        let phase_loss = match self.connections.phase_loss {
            Some(input) => frame.input(input),
            None => constant(0.0),
        };
        let winding_temperature = winding_rise + ambient;
        let (resistance, factor) = self
            .condition
            .resistance_and_factor(winding_temperature, phase_loss);
        let current = frame.state(self.connections.current);
        let copper_loss = resistance * current * current;
        if let Some((w, h)) = self.handle.temperature_rises {
            let to_housing =
                (winding_rise - housing_rise) * (1.0 / t.winding_to_housing_resistance);
            let to_ambient = housing_rise * (1.0 / t.housing_to_ambient_resistance);
            frame.set_derivative(
                w,
                (copper_loss - to_housing) * (1.0 / t.winding_capacitance),
            );
            frame.set_derivative(h, (to_housing - to_ambient) * (1.0 / t.housing_capacitance));
        }
        let s = &self.handle.signals;
        frame.set_signal(s.resistance, resistance);
        frame.set_signal(s.constant_factor, factor);
        frame.set_signal(s.temperature, winding_temperature);
        frame.set_signal(self.handle.copper_loss, copper_loss);
        if let Some(signal) = self.handle.housing_temperature {
            frame.set_signal(signal, housing_rise + ambient);
        }
    }
}

/// Declared as the signal `{name}_copper_loss` (and, with the network, the states `{name}_temperature_rise`,
/// `housing_temperature_rise` and the signal `housing_temperature`).
impl Component for WindingCondition {
    type Connections = WindingConnections;
    type Handle = WindingHandle;

    fn declare(
        self,
        model: &mut ModelBuilder,
        name: &str,
        connections: WindingConnections,
    ) -> Result<WindingHandle, ModelError> {
        let temperature_rises = connections.thermal.then(|| {
            (
                model.state::<TemperatureDifference>(name, "temperature_rise"),
                model.state::<TemperatureDifference>("housing", "temperature_rise"),
            )
        });
        let housing_temperature = connections
            .thermal
            .then(|| model.signal("housing", "temperature"));
        let handle = WindingHandle {
            signals: connections.signals,
            temperature_rises,
            housing_temperature,
            copper_loss: model.signal(name, "copper_loss"),
        };
        model.part(
            name,
            WindingConditionPart {
                condition: self,
                connections,
                handle,
            },
        );
        Ok(handle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_declared_range_is_enforced() {
        let failures = ema_solver::params::declaration::unenforced(ThermalParameters::validate);
        assert!(failures.is_empty(), "{failures:#?}");
        let keys: Vec<&str> = ThermalParameters::declarations().map(|d| d.key).collect();
        assert_eq!(keys.len(), 8);
        assert_eq!(keys[0], "enabled");
    }

    #[test]
    fn hot_resistance_follows_copper() {
        let t = ThermalParameters::default();
        assert!((t.hot_resistance(1.0, 20.0) - 1.0).abs() < 1e-15);
        assert!((t.hot_resistance(1.0, 120.0) - 1.393).abs() < 1e-12);
        // 155 °C class F with Rwh + Rha = 1.2 K/W: 135 K / (1.2 · 1.53055) → 8.58 A.
        let rated = t.continuous_current(1.0);
        let loss = rated * rated * t.hot_resistance(1.0, 155.0);
        assert!((loss * 1.2 - 135.0).abs() < 1e-9);
    }

    #[test]
    fn phase_loss_scales_resistance_and_constants_by_two_thirds() {
        let c = WindingCondition::new(&MotorParameters::default(), &ThermalParameters::default())
            .unwrap();
        let (r, k) = c.resistance_and_factor(20.0, 1.0);
        assert!((r - 2.0 / 3.0).abs() < 1e-15 && (k - 2.0 / 3.0).abs() < 1e-15);
        let (r, k) = c.resistance_and_factor(20.0, 0.0);
        assert!((r - 1.0).abs() < 1e-15 && (k - 1.0).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_key() {
        let bad = ThermalParameters {
            winding_capacitance: 0.0,
            ..ThermalParameters::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().key,
            "thermal.winding_capacitance"
        );
        let bad = ThermalParameters {
            insulation_limit: 10.0,
            ..ThermalParameters::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "thermal.insulation_limit");
    }
}

//! # ema-motor — the permanent-magnet DC motor of an electro-mechanical actuator
//!
//! The motor is one block with three states: the winding current, the rotor angle and the rotor
//! speed. Declared in a model ([`ema_solver::model`]) it owns a rotor node, is fed by a voltage
//! signal and turns the torques applied to its rotor into its acceleration. Its physics (model spec, section 3,
//! the article's equations for the electrical part Ge and the motor torque Tm):
//!
//! ```text
//! L · di/dt  = V − R·i − Ke·ωm          (winding: applied voltage, resistive drop, back-EMF)
//!     dθm/dt = ωm
//! Jm · dωm/dt = Kt·i − Bm·ωm − T_load    (rotor: motor torque, viscous friction, gear load)
//! ```
//!
//! | symbol | meaning | unit | parameter key |
//! |---|---|---|---|
//! | i | winding current | A | state `{name}_current` |
//! | θm | rotor angle | rad | state `{name}_angle` |
//! | ωm | rotor speed | rad/s | state `{name}_speed` |
//! | V | terminal voltage (from the controller) | V | effort |
//! | T_load | torque the gear demands from the shaft (Tin) | N·m | effort |
//! | R | winding resistance | Ω | `motor.resistance` |
//! | L | winding inductance | H | `motor.inductance` |
//! | Ke | back-EMF constant | V·s/rad | `motor.back_emf_constant` |
//! | Kt | torque constant | N·m/A | `motor.torque_constant` |
//! | Jm | rotor inertia | kg·m² | `motor.rotor_inertia` |
//! | Bm | viscous friction | N·m·s/rad | `motor.viscous_friction` |
//!
//! Sign conventions: positive rotation is the direction that extends the rod; a positive current
//! produces positive torque; a positive voltage drives positive current. The load torque is
//! counted *against* positive rotation (it is what the gear takes from the shaft), so the
//! mechanical power delivered to the gear is `T_load·ωm`.
//!
//! Units: everything is SI. The article gives the viscous friction as 0.002 N·m/rpm; the default
//! is that value converted with [`viscous_friction_from_nm_per_rpm`] (× 60/(2π)), i.e.
//! 0.0190986 N·m·s/rad.
//!
//! Power balance (what the tests check): `V·i = R·i² + d/dt(½·L·i²) + Kt·i·ωm` for the winding and
//! `Kt·i·ωm = Bm·ωm² + T_load·ωm + d/dt(½·Jm·ωm²)` for the rotor. With no load and a constant
//! voltage, the rotor settles at `ω∞ = Kt·V / (R·Bm + Kt·Ke)`.
//!
//! ## The winding's condition and heating
//!
//! [`thermal`] holds what a fault or mission run adds to the motor: the resistance at the
//! winding's temperature, the loss of one of three phases, and a two-node thermal network
//! (winding → housing → ambient, two more states) with its `[thermal]` parameter section
//! ([`ThermalParameters`]). The spec's model has none of it: it is declared only in those runs.
//!
//! ## Example
//!
//! ```
//! use ema_motor::{Motor, MotorEfforts, MotorParameters};
//! use ema_solver::ports::{Torque, Voltage};
//!
//! let motor = Motor::new(MotorParameters::default())?;
//!
//! // At rest, 10 V applied, no load: the current starts rising at V/L = 1000 A/s.
//! let state = [0.0, 0.0, 0.0];
//! let efforts = MotorEfforts { voltage: Voltage(10.0), load_torque: Torque::ZERO };
//! let derivative = motor.derivatives(&state, &efforts);
//! assert!((derivative[Motor::CURRENT] - 1000.0).abs() < 1e-9);
//! assert_eq!(derivative[Motor::ANGLE], 0.0);
//! assert_eq!(derivative[Motor::SPEED], 0.0);
//!
//! // The shaft and current the motor shows to the gear and the controller.
//! let ports = motor.ports(&[2.0, 0.5, 30.0]);
//! assert_eq!(ports.shaft.speed, 30.0);
//! assert!((motor.torque(ports.current).value() - 0.358).abs() < 1e-12);
//! # Ok::<(), ema_solver::ParameterError>(())
//! ```
#![warn(missing_docs)]

pub mod motor;
pub mod parameters;
pub mod thermal;

pub use motor::{Motor, MotorEfforts, MotorHandle, MotorPart, MotorPorts};
pub use parameters::{
    ARTICLE_VISCOUS_FRICTION_NM_PER_RPM, MotorParameters, viscous_friction_from_nm_per_rpm,
    viscous_friction_to_nm_per_rpm,
};
pub use thermal::{
    ThermalParameters, WindingCondition, WindingConditionPart, WindingConnections, WindingHandle,
    WindingSignals,
};

//! The reference actuator's parameter set: every key of the spec with its default, its
//! checks as a whole, its keys, and its TOML table and commented file.

use crate::error::{EmaError, format_number};
use crate::parameter_layout::sections;
use ema_control::ControllerParameters;
use ema_motor::{MotorParameters, ThermalParameters};
use ema_prsm::{GearParameters, PrsmParameters};
use ema_solver::ParameterError;
use ema_solver::params::Declaration;
use ema_structure::{LoadParameters, StructureParameters};
use serde::{Deserialize, Serialize};

/// Every parameter of the reference EMA, grouped as the TOML file groups them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmaParameters {
    /// `motor.*`: winding and rotor.
    pub motor: MotorParameters,
    /// `controller.*`: the cascade controller.
    pub controller: ControllerParameters,
    /// `gear.*`: the reducer between motor and screw.
    pub gear: GearParameters,
    /// `prsm.*`: the roller screw (kinematics, friction, clearance contact).
    pub prsm: PrsmParameters,
    /// `structure.*`: masses and compliances from airframe to control surface.
    pub structure: StructureParameters,
    /// `load.*`: the external hinge load.
    pub load: LoadParameters,
    /// `thermal.*`: the winding's thermal network (off unless a run turns it on).
    pub thermal: ThermalParameters,
}

impl EmaParameters {
    /// Checks every value against its allowed range, and the cross-part constraints: the
    /// screw travel per motor radian `r = lead/(2π·ratio)`, the force-to-current scaling
    /// `r/(η·Kt)` and the surface mass `J/arm²` must come out finite and non-zero.
    pub fn validate(&self) -> Result<(), EmaError> {
        self.motor.validate()?;
        self.controller.validate()?;
        self.gear.validate()?;
        self.prsm.validate()?;
        self.structure.validate()?;
        self.load.validate()?;
        self.thermal.validate()?;
        let r = self.travel_per_motor_radian();
        if !(r.is_finite() && r > 0.0) {
            return Err(ParameterError::new(
                "prsm.lead",
                self.prsm.lead,
                format!(
                    "a value giving a finite, non-zero travel per motor radian \
                     r = lead/(2π·gear.ratio) (with gear.ratio = {} it is {} m/rad)",
                    format_number(self.gear.ratio),
                    format_number(r)
                ),
            )
            .into());
        }
        let force_to_current = r / (self.gear.efficiency * self.motor.torque_constant);
        if !(force_to_current.is_finite() && force_to_current > 0.0) {
            return Err(ParameterError::new(
                "motor.torque_constant",
                self.motor.torque_constant,
                format!(
                    "a value giving a finite force-to-current scaling r/(η·Kt) \
                     (it is {} A/N)",
                    format_number(force_to_current)
                ),
            )
            .into());
        }
        let surface_mass = self.structure.surface_mass();
        if !(surface_mass.is_finite() && surface_mass > 0.0) {
            return Err(ParameterError::new(
                "structure.surface_arm",
                self.structure.surface_arm,
                format!(
                    "a value giving a finite, non-zero surface mass J/arm² (with \
                     structure.surface_inertia = {} kg·m² it is {} kg)",
                    format_number(self.structure.surface_inertia),
                    format_number(surface_mass)
                ),
            )
            .into());
        }
        Ok(())
    }

    /// Nut travel per radian of motor angle, `r = lead / (2π · ratio)`, m/rad.
    pub fn travel_per_motor_radian(&self) -> f64 {
        ema_prsm::travel_per_motor_radian(self.prsm.lead, self.gear.ratio)
    }

    /// Every dotted key of the parameter set, in file order.
    pub fn keys() -> Vec<String> {
        sections()
            .iter()
            .flat_map(|(section, fields)| {
                fields
                    .iter()
                    .map(move |declaration| format!("{section}.{}", declaration.key))
            })
            .collect()
    }

    /// The declaration (unit, range, meaning) of the parameter at dotted `key`
    /// (`prsm.clearance`), if there is one.
    pub fn declaration(key: &str) -> Option<&'static Declaration> {
        crate::parameter_layout::declaration(key)
    }

    /// The whole parameter set as TOML, with a comment giving each key's unit, meaning and
    /// allowed values, from its declaration.
    pub fn to_commented_toml(&self) -> Result<String, EmaError> {
        let table = self.to_table()?;
        let mut text = String::from(
            "# Reference EMA parameters (SI units). Every key is optional in a --config file;\n\
             # missing keys keep these defaults.\n",
        );
        for (section, fields) in sections() {
            text.push_str(&format!("\n[{section}]\n"));
            let Some(values) = table.get(section).and_then(|v| v.as_table()) else {
                continue;
            };
            for declaration in fields {
                if let Some(value) = values.get(declaration.key) {
                    text.push_str(&format!(
                        "{} = {value}  # {}\n",
                        declaration.key,
                        declaration.comment()
                    ));
                }
            }
        }
        Ok(text)
    }

    pub(super) fn to_table(self) -> Result<toml::Table, EmaError> {
        toml::Table::try_from(self).map_err(|e| EmaError::Toml {
            message: e.to_string(),
        })
    }

    /// The parameters a table describes, or the deserialiser's message.
    pub(super) fn from_table(table: toml::Table) -> Result<Self, String> {
        Self::deserialize(table).map_err(|e| e.message().trim_end().to_owned())
    }
}

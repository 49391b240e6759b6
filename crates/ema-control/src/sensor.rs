//! Which sensor closes the position loop.

use core::fmt;

use serde::{Deserialize, Serialize};

/// The position feedback of the outer loop (`controller.position_sensor`).
///
/// The choice matters for stability: the resolver measures the kinematic nut travel upstream of
/// every structural compliance, whereas the LVDT measures the rod relative to the housing and so
/// places the structural modes inside the loop (the 8.9 Hz surface mode is unstable with the
/// LVDT at the article's gain).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PositionSensor {
    /// The motor resolver: `xm = r·θm`, m (`"motor"`, the default).
    #[default]
    Motor,
    /// The LVDT between housing and rod: `xm = xr − xh`, m (`"lvdt"`).
    Lvdt,
}

impl PositionSensor {
    /// The name used in the parameter file (`"motor"` or `"lvdt"`).
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Motor => "motor",
            Self::Lvdt => "lvdt",
        }
    }
}

impl fmt::Display for PositionSensor {
    /// Writes the parameter-file name, so that what is printed can be read back.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_resolver_and_display_is_the_file_name() {
        assert_eq!(PositionSensor::default(), PositionSensor::Motor);
        assert_eq!(PositionSensor::Motor.to_string(), "motor");
        assert_eq!(PositionSensor::Lvdt.to_string(), "lvdt");
    }
}

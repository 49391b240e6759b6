//! The FMI version an FMU is written in, and what differs by it outside the description: the
//! `fmiVersion` attribute and the binary's platform folder.

use crate::error::FmuError;

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `fmi2*` functions, binary under `binaries/linux64/`.
    V2,
    /// FMI 3.0: `fmi3*` functions, binary under `binaries/x86_64-linux/`.
    V3,
}

impl FmiVersion {
    /// The values [`FmiVersion::parse`] takes.
    pub const ALLOWED: &'static str = "2 (FMI 2.0) or 3 (FMI 3.0)";

    /// The version `value` names (`2`, `3`, `2.0`, `3.0`); `option` is what the caller calls
    /// the setting, for the error.
    ///
    /// # Errors
    /// [`FmuError::InvalidOption`] naming `option`, `value` and the allowed values.
    pub fn parse(option: &str, value: &str) -> Result<Self, FmuError> {
        match value.trim() {
            "2" | "2.0" => Ok(FmiVersion::V2),
            "3" | "3.0" => Ok(FmiVersion::V3),
            _ => Err(FmuError::InvalidOption {
                name: option.to_owned(),
                value: value.to_owned(),
                allowed: Self::ALLOWED,
            }),
        }
    }

    /// The `fmiVersion` attribute.
    pub fn attribute(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }

    /// The platform folder of the binary under `binaries/`.
    pub fn platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => "linux64",
            FmiVersion::V3 => "x86_64-linux",
        }
    }
}

//! How a fault or mission run is set up beyond its scenario: its options, its model's build
//! options, its method and its repeated profile.

use crate::command::ProfileTable;
use crate::design::{BuildOptions, DeclaredModel, Design};
use crate::error::EmaError;
use crate::faults::FaultSchedule;
use crate::parameters::EmaParameters;
use crate::scenario::Method;

/// Default detection threshold on the tracking error |x_cmd − xr|, m (1 mm).
pub const DEFAULT_DETECTION_THRESHOLD: f64 = 1e-3;
/// Default efficiency of the drive between the DC bus and the motor terminals (decided: a
/// typical figure for a MOSFET H-bridge or three-phase inverter of this power).
pub const DEFAULT_DRIVE_EFFICIENCY: f64 = 0.95;
/// Largest step of a mission run, s. The thermal and audit states change slowly and grow
/// large, which misleads the starting-step estimate after a breakpoint into trial steps of a
/// large fraction of a second across the nut mode; 1 ms is the largest step of the spec's
/// converged Dormand–Prince options as well.
pub const MISSION_MAX_STEP: f64 = 1e-3;
/// Largest relative tolerance of a mission run: with Dormand–Prince and the 1 ms step the
/// energy audit closes to 1e-7 of the energy drawn there (a test checks 1e-6 on every
/// example design, with and without faults), for about 10 % more steps than at 1e-3.
pub const MISSION_RELATIVE_TOLERANCE: f64 = 1e-5;
/// Largest absolute tolerance of a mission run (see [`MISSION_RELATIVE_TOLERANCE`]).
pub const MISSION_ABSOLUTE_TOLERANCE: f64 = 1e-8;
/// Most repeats of the profile in one run.
pub const MAX_REPEAT: usize = 1000;

/// How a fault or mission run is set up, beyond the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// The tracking error that counts as a detection, m (> 0).
    pub detection_threshold: f64,
    /// How many times the profile runs back to back (1 for the step).
    pub repeat: usize,
    /// Efficiency of the drive, DC bus → terminals, in (0, 1].
    pub drive_efficiency: f64,
    /// Whether the winding's thermal network is modelled (on by default in these runs).
    pub thermal: bool,
}

impl Default for MissionOptions {
    fn default() -> Self {
        Self {
            detection_threshold: DEFAULT_DETECTION_THRESHOLD,
            repeat: 1,
            drive_efficiency: DEFAULT_DRIVE_EFFICIENCY,
            thermal: true,
        }
    }
}

impl MissionOptions {
    pub(super) fn validate(&self) -> Result<(), EmaError> {
        let bad = |name: &str, value: f64, allowed: &str| EmaError::InvalidOption {
            name: name.into(),
            value: crate::error::format_number(value),
            allowed: allowed.into(),
        };
        if !(self.detection_threshold.is_finite() && self.detection_threshold > 0.0) {
            return Err(bad(
                "detection threshold",
                self.detection_threshold,
                "> 0 m",
            ));
        }
        if !(1..=MAX_REPEAT).contains(&self.repeat) {
            return Err(bad(
                "--repeat",
                self.repeat as f64,
                &format!("1 to {MAX_REPEAT}"),
            ));
        }
        if !(self.drive_efficiency > 0.0 && self.drive_efficiency <= 1.0) {
            return Err(bad("drive efficiency", self.drive_efficiency, "in (0, 1]"));
        }
        Ok(())
    }
}

/// The build options of a mission run: `faults`, the heating when `mission.thermal`, the
/// audit, and each chain's meter.
pub fn mission_build_options(faults: &FaultSchedule, mission: &MissionOptions) -> BuildOptions {
    BuildOptions {
        faults: faults.clone(),
        thermal: mission.thermal,
        energy_audit: true,
        meters: Some(mission.drive_efficiency),
    }
}

/// The model of a fault or mission run of the reference on `parameters`: the reference chain
/// with `faults`, the thermal network when `parameters.thermal.enabled`, the aerodynamic
/// load, the energy audit and the chain's meter.
///
/// # Errors
/// A parameter out of range; a declaration error.
pub fn mission_model(
    parameters: &EmaParameters,
    faults: &FaultSchedule,
) -> Result<DeclaredModel, EmaError> {
    Design::reference(parameters).build(&mission_build_options(
        faults,
        &MissionOptions {
            thermal: false,
            ..MissionOptions::default()
        },
    ))
}

/// The profile `table` run `repeat` times back to back.
///
/// # Errors
/// A table that cannot be repeated (from [`ProfileTable::new`]).
pub fn repeated_profile(table: &ProfileTable, repeat: usize) -> Result<ProfileTable, EmaError> {
    let times = table.times();
    let positions = table.positions();
    let (start, end) = (times.first().copied(), times.last().copied());
    let (Some(start), Some(end)) = (start, end) else {
        return ProfileTable::new(times.to_vec(), positions.to_vec());
    };
    let period = end - start;
    let mut all_times = times.to_vec();
    let mut all_positions = positions.to_vec();
    for k in 1..repeat {
        // Each repeat starts where the last ended: its first row is the last one's end.
        let offset = period * k as f64;
        for (t, x) in times.iter().zip(positions).skip(1) {
            all_times.push(t + offset);
            all_positions.push(*x);
        }
    }
    ProfileTable::new(all_times, all_positions)
}

/// The method a mission runs with: the automatic choice is Dormand–Prince, whose fifth order
/// closes the energy audit at the mission's tolerances (5e-8 of the energy drawn on the
/// step, 3e-10 on the profile), where TR-BDF2's second order leaves 1e-6 and more (a named
/// method is kept).
pub fn mission_method(method: Method) -> Method {
    match method {
        Method::Auto => Method::Adaptive,
        other => other,
    }
}

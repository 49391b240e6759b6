//! Fault and mission runs of any design: a scenario (repeated `repeat` times for a profile)
//! with faults on its chains, every winding's thermal network and the energy audit; their
//! metrics, for the whole model and for each chain.
//!
//! These runs are not the spec's 14-state model: the thermal network (two states a chain),
//! the audit (a quadrature state for every power term of every part, [`crate::energy`]), each
//! chain's meter and each fault's parts are declared on top of the design's own. The plain
//! scenarios ([`crate::run_scenario`]) stay the spec's.

mod report;
mod run;
mod setup;
mod tally;

pub use report::{ChainMission, EnergyMetrics, FaultMetrics, MissionReport, ThermalMetrics};
pub use run::{run_design_mission, run_mission};
pub use setup::{
    DEFAULT_DETECTION_THRESHOLD, DEFAULT_DRIVE_EFFICIENCY, MAX_REPEAT, MISSION_ABSOLUTE_TOLERANCE,
    MISSION_MAX_STEP, MISSION_RELATIVE_TOLERANCE, MissionOptions, mission_build_options,
    mission_method, mission_model, repeated_profile,
};

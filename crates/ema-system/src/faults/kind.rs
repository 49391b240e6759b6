//! What fails: the kinds of fault, with the names of the parameter file and of `--fault`.

use crate::gust::Gust;

/// The faults a run may hold, with the names of the parameter file and of `--fault`.
pub const FAULT_KINDS: &str = "jam | winding.phase_loss | position_sensor.bias | \
                               position_sensor.drift | position_sensor.frozen | \
                               force_sensor.bias | force_sensor.frozen | \
                               current_limit.derating | bus_voltage.sag | gust=FILE";

/// Every kind's name, for parsing a target off the front of a fault.
pub(super) const KIND_NAMES: [&str; 10] = [
    "jam",
    "winding.phase_loss",
    "position_sensor.bias",
    "position_sensor.drift",
    "position_sensor.frozen",
    "force_sensor.bias",
    "force_sensor.frozen",
    "current_limit.derating",
    "bus_voltage.sag",
    "gust",
];

/// What fails.
#[derive(Debug, Clone, PartialEq)]
pub enum FaultKind {
    /// The screw jams: the nut is held where it was by a stiff stop (`ema_prsm::jam`);
    /// `None` takes the thread contact's stiffness (N/m) and damping (N·s/m).
    Jam {
        /// Stop stiffness, N/m.
        stiffness: Option<f64>,
        /// Stop damping, N·s/m.
        damping: Option<f64>,
    },
    /// One of the motor's three phases is lost (`ema_motor::thermal`: Kt, Ke, R × 2/3).
    PhaseLoss,
    /// The position sensor reads `bias` (m) too much.
    PositionBias {
        /// m.
        bias: f64,
    },
    /// The position sensor's reading drifts at `rate` (m/s) from the onset.
    PositionDrift {
        /// m/s.
        rate: f64,
    },
    /// The position sensor freezes at its last value.
    PositionFrozen,
    /// The force sensor (force feedback) reads `bias` (N) too much.
    ForceBias {
        /// N.
        bias: f64,
    },
    /// The force sensor freezes at its reading at the onset.
    ForceFrozen,
    /// A gust: a force profile on the target's external-force input.
    Gust(Gust),
    /// The drive's current limit drops to `factor` (in (0, 1]) of `controller.current_limit`.
    CurrentDerating {
        /// Fraction of the limit.
        factor: f64,
    },
    /// The DC bus sags: the voltage limit drops to `factor` (in (0, 1]) of
    /// `controller.voltage_limit`.
    VoltageSag {
        /// Fraction of the limit.
        factor: f64,
    },
}

impl FaultKind {
    /// The name of the parameter file and of `--fault`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Jam { .. } => "jam",
            Self::PhaseLoss => "winding.phase_loss",
            Self::PositionBias { .. } => "position_sensor.bias",
            Self::PositionDrift { .. } => "position_sensor.drift",
            Self::PositionFrozen => "position_sensor.frozen",
            Self::ForceBias { .. } => "force_sensor.bias",
            Self::ForceFrozen => "force_sensor.frozen",
            Self::Gust(_) => "gust",
            Self::CurrentDerating { .. } => "current_limit.derating",
            Self::VoltageSag { .. } => "bus_voltage.sag",
        }
    }

    /// Whether it acts on a drive chain (every kind but the gust, which loads a surface).
    pub fn acts_on_a_chain(&self) -> bool {
        !matches!(self, Self::Gust(_))
    }
}

pub(super) fn kind_from(kind: &str, value: Option<f64>) -> Option<FaultKind> {
    Some(match (kind, value) {
        ("jam", None) => FaultKind::Jam {
            stiffness: None,
            damping: None,
        },
        ("winding.phase_loss", None) => FaultKind::PhaseLoss,
        ("position_sensor.bias", Some(bias)) => FaultKind::PositionBias { bias },
        ("position_sensor.drift", Some(rate)) => FaultKind::PositionDrift { rate },
        ("position_sensor.frozen", None) => FaultKind::PositionFrozen,
        ("force_sensor.bias", Some(bias)) => FaultKind::ForceBias { bias },
        ("force_sensor.frozen", None) => FaultKind::ForceFrozen,
        ("current_limit.derating", Some(factor)) => FaultKind::CurrentDerating { factor },
        ("bus_voltage.sag", Some(factor)) => FaultKind::VoltageSag { factor },
        _ => return None,
    })
}

//! What a fault or mission run reports: the faults' effects, the windings' heating, the energy
//! audit, for the whole model and for each chain.

use crate::energy::{PartEnergy, TermEnergy};
use crate::evaluation::EvaluationPath;
use crate::scenario::Metrics;
use ema_solver::integrate::Statistics;
use serde::Serialize;

/// What the faults did, from the first onset on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultMetrics {
    /// The first onset, s.
    pub onset_s: f64,
    /// Peak |Fc| after it, N.
    pub peak_contact_force_n: f64,
    /// Peak anchorage force, N.
    pub peak_anchorage_force_n: f64,
    /// Peak transmission force, N.
    pub peak_transmission_force_n: f64,
    /// Peak force on the jam's stop, N (with a jam).
    pub peak_jam_force_n: Option<f64>,
    /// Peak |i| after the onset, A.
    pub peak_current_a: f64,
    /// Largest |xs − x_cmd| after the onset, m: how far the surface runs from its command.
    pub surface_excursion_m: f64,
    /// Time from the onset until |x_cmd − xr| first exceeds the threshold, s (None: never).
    pub detection_time_s: Option<f64>,
}

/// The winding's heating over the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ThermalMetrics {
    /// Peak winding temperature, °C.
    pub peak_winding_temperature_c: f64,
    /// Winding temperature at the end, °C.
    pub final_winding_temperature_c: f64,
    /// Peak housing temperature, °C.
    pub peak_housing_temperature_c: f64,
    /// The insulation class's limit, °C.
    pub insulation_limit_c: f64,
    /// Limit − peak winding temperature, K (negative: exceeded).
    pub margin_k: f64,
}

/// Energy and power over the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyMetrics {
    /// ∫ max(V·i, 0) at the motors' terminals, J.
    pub drawn_j: f64,
    /// ∫ max(−V·i, 0) at the motors' terminals, J.
    pub regenerated_j: f64,
    /// Drawn from the DC bus, drawn / drive efficiency, J.
    pub bus_drawn_j: f64,
    /// Returned to the DC bus, regenerated × drive efficiency, J.
    pub bus_returned_j: f64,
    /// Copper loss, J.
    pub copper_j: f64,
    /// (Ke − Kt)·i·ωm, J.
    pub conversion_j: f64,
    /// Rotor viscous loss, J.
    pub viscous_j: f64,
    /// Gear loss, J.
    pub gear_j: f64,
    /// Screw friction loss, J.
    pub friction_j: f64,
    /// Contact loss, J.
    pub contact_j: f64,
    /// The spring–dampers' damping (anchorages, nut–rods, transmissions, struts), J.
    pub structural_damping_j: f64,
    /// Work done on the aerodynamic loads, `∫ Faero·vs`, J: what the loads absorbed.
    pub aerodynamic_work_j: f64,
    /// Work pushed into the jams' stops, J.
    pub jam_work_j: f64,
    /// Work of the external forces on the model (`−∫ F_ext·vs`), J.
    pub external_work_j: f64,
    /// Σ of every part's supplied terms, J.
    pub supplied_j: f64,
    /// Σ of every part's dissipated terms, J.
    pub dissipated_j: f64,
    /// Σ of every part's stored energy at the end less at the start, J.
    pub stored_change_j: f64,
    /// supplied − dissipated − stored change, J: the integration's error.
    pub residual_j: f64,
    /// |residual| / drawn (over the whole supplied energy when nothing is drawn).
    pub relative_residual: f64,
    /// The relative tolerance the run was integrated at (the residual's scale).
    pub relative_tolerance: f64,
    /// The method it was integrated with (`adaptive`, `trbdf2`, …).
    pub method: String,
    /// Peak |i| of the chain with the highest, A.
    pub peak_current_a: f64,
    /// RMS current over the run of the chain with the highest, A (exact quadrature).
    pub rms_current_a: f64,
    /// The RMS current that chain's winding carries continuously at its insulation limit, A.
    pub continuous_current_a: f64,
    /// Peak of the chains' summed electrical power at the terminals, W (negative peaks:
    /// regenerating).
    pub peak_terminal_power_w: f64,
    /// Peak of the chains' summed power at the DC bus, W: the terminal power over the drive
    /// efficiency while a motor draws, times it while it regenerates.
    pub peak_bus_power_w: f64,
    /// Peak |Σ Ft·vs|, mechanical power the chains deliver to their surfaces, W.
    pub peak_surface_power_w: f64,
    /// Every power term, summed over the parts that state it.
    pub terms: Vec<TermEnergy>,
    /// Every part's stored energy.
    pub parts: Vec<PartEnergy>,
    /// The parts that apply efforts but state no power and no energy store
    /// ([`ema_solver::model::Model::unaudited_parts`]): what they exchange is in the
    /// residual, which is then no longer the integration's error alone.
    pub unaudited_parts: Vec<String>,
}

/// One chain's figures of a mission run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChainMission {
    /// The chain's scope (`left`; empty for the top level's).
    pub chain: String,
    /// The scenario's metrics on the chain's quantities.
    pub metrics: Metrics,
    /// The faults' effects on it, from the first onset of any fault of the model.
    pub faults: Option<FaultMetrics>,
    /// Its winding's heating, when modelled.
    pub thermal: Option<ThermalMetrics>,
    /// Peak |i|, A.
    pub peak_current_a: f64,
    /// RMS current, A.
    pub rms_current_a: f64,
    /// The RMS current its winding carries continuously at its insulation limit, A.
    pub continuous_current_a: f64,
}

/// A fault or mission run.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionReport {
    /// The scenario's metrics on the first chain (over the whole, repeated, run).
    pub metrics: Metrics,
    /// With faults: the largest peaks over the chains, the earliest detection.
    pub faults: Option<FaultMetrics>,
    /// With the thermal network: the hottest chain's.
    pub thermal: Option<ThermalMetrics>,
    /// Always.
    pub energy: EnergyMetrics,
    /// Every chain's figures.
    pub chains: Vec<ChainMission>,
    /// How many states the run's model has.
    pub state_count: usize,
    /// The end of the run, s.
    pub end_time_s: f64,
    /// Steps and evaluations.
    pub statistics: Statistics,
    /// Wall-clock time of the solve, s.
    pub wall_time_s: f64,
    /// How the right-hand side was evaluated.
    pub path: EvaluationPath,
}

impl MissionReport {
    /// The report as one JSON object: `scenario` (the first chain's metrics), `faults`,
    /// `thermal`, `energy` (with every part's energies under `parts`), `chains`, and the
    /// run's counts (`state_count`, `end_time_s`, `steps`, `rejected_steps`,
    /// `wall_time_s`, `evaluation_path`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "scenario": self.metrics,
            "faults": self.faults,
            "thermal": self.thermal,
            "energy": self.energy,
            "chains": self.chains,
            "state_count": self.state_count,
            "end_time_s": self.end_time_s,
            "steps": self.statistics.accepted_steps,
            "rejected_steps": self.statistics.rejected_steps,
            "rhs_evaluations": self.statistics.rhs_evaluations,
            "wall_time_s": self.wall_time_s,
            "evaluation_path": self.path.to_string(),
        })
    }
}

/// The faults' effects over the chains: each peak the largest of any chain, the earliest
/// detection.
pub(super) fn merged_faults(chains: &[ChainMission]) -> Option<FaultMetrics> {
    let mut faulty = chains.iter().filter_map(|c| c.faults);
    let first = faulty.next()?;
    Some(faulty.fold(first, |a, b| FaultMetrics {
        onset_s: a.onset_s.min(b.onset_s),
        peak_contact_force_n: a.peak_contact_force_n.max(b.peak_contact_force_n),
        peak_anchorage_force_n: a.peak_anchorage_force_n.max(b.peak_anchorage_force_n),
        peak_transmission_force_n: a.peak_transmission_force_n.max(b.peak_transmission_force_n),
        peak_jam_force_n: match (a.peak_jam_force_n, b.peak_jam_force_n) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        },
        peak_current_a: a.peak_current_a.max(b.peak_current_a),
        surface_excursion_m: a.surface_excursion_m.max(b.surface_excursion_m),
        detection_time_s: match (a.detection_time_s, b.detection_time_s) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        },
    }))
}

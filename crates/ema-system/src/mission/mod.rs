//! Fault and mission runs of any design: a scenario (repeated `repeat` times for a profile)
//! with faults on its chains, every winding's thermal network and the energy audit; their
//! metrics, for the whole model and for each chain.
//!
//! These runs are not the spec's 14-state model: the thermal network (two states a chain),
//! the audit (a quadrature state for every power term of every part, [`crate::energy`]), each
//! chain's meter and each fault's parts are declared on top of the design's own. The plain
//! scenarios ([`crate::run_scenario`]) stay the spec's.

use crate::command::{Command, ProfileTable};
use crate::design::{BuildOptions, DeclaredChain, DeclaredModel, Design};
use crate::energy::{EnergyBalance, PartEnergy, TermEnergy};
use crate::error::EmaError;
use crate::evaluation::{DrivenModel, EvaluationPath};
use crate::faults::FaultSchedule;
use crate::parameters::EmaParameters;
use crate::scenario::{
    Method, MetricAccumulator, Metrics, Scenario, ScenarioSetup, SimulationOptions, TraceSink,
    scenario_setup, solve_scenario_span,
};
use crate::stimulus::{InputBindings, ModelInputs};
use ema_solver::integrate::{Observer, Statistics};
use ema_solver::model::{InputSignal, Model, Quantity};
use serde::Serialize;
use std::time::Instant;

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
    fn validate(&self) -> Result<(), EmaError> {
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

/// The quantities of one chain a mission watches, by its handles.
struct ChainWatch {
    contact: Quantity,
    anchorage: Quantity,
    transmission: Quantity,
    jam: Option<Quantity>,
    current: Quantity,
    surface_position: Option<Quantity>,
    rod_position: Option<Quantity>,
    winding_temperature: Option<Quantity>,
    housing_temperature: Option<Quantity>,
    terminal_power: Option<Quantity>,
    bus_power: Option<Quantity>,
    surface_power: Option<Quantity>,
    current_squared: Option<usize>,
}

impl ChainWatch {
    fn of(chain: &DeclaredChain, model: &Model) -> Self {
        let h = &chain.handle;
        let signal = |index: usize| Quantity::Signal(index);
        let named = |local: &str| model.quantity(&chain.name(local)).ok();
        Self {
            contact: signal(h.drive.contact_force.index()),
            anchorage: signal(h.anchorage_force.index()),
            transmission: signal(h.transmission_force.index()),
            jam: h.jam.map(|j| signal(j.force.index())),
            current: Quantity::State(h.motor.current.index()),
            surface_position: h
                .surface
                .position_state()
                .map(|s| Quantity::State(s.index())),
            rod_position: h.rod.position_state().map(|s| Quantity::State(s.index())),
            winding_temperature: (chain.parameters.thermal.enabled)
                .then(|| h.winding.map(|w| signal(w.signals.temperature.index())))
                .flatten(),
            housing_temperature: h
                .winding
                .and_then(|w| w.housing_temperature)
                .map(|s| signal(s.index())),
            terminal_power: named("terminal_power"),
            bus_power: named("bus_power"),
            surface_power: named("surface_power"),
            current_squared: match named("motor_current_squared") {
                Some(Quantity::State(i)) => Some(i),
                _ => None,
            },
        }
    }
}

/// One chain's tally over the run.
struct ChainTally {
    watch: ChainWatch,
    accumulator: MetricAccumulator,
    faults: Option<FaultMetrics>,
    previous_error: Option<(f64, f64)>,
    peak_winding: f64,
    peak_housing: f64,
    final_winding: f64,
    peak_current: f64,
}

fn read(quantity: Quantity, state: &[f64], signals: &[f64]) -> f64 {
    match quantity {
        Quantity::State(i) => state.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Signal(i) => signals.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Input(_) => f64::NAN,
    }
}

struct MissionObserver<'a> {
    system: DrivenModel<ModelInputs>,
    /// From this time on the samples are the next segment's (its inputs differ).
    hidden_from: f64,
    chains: Vec<ChainTally>,
    trace: &'a mut dyn TraceSink,
    onset: Option<f64>,
    threshold: f64,
    peak_power: f64,
    peak_bus_power: f64,
    peak_surface_power: f64,
    inputs: Vec<f64>,
    derivative: Vec<f64>,
    signals: Vec<f64>,
}

impl MissionObserver<'_> {
    fn sample(&mut self, time: f64, state: &[f64], on_grid: bool) {
        if time >= self.hidden_from {
            return;
        }
        self.system.inputs().inputs_at(time, &mut self.inputs);
        self.system.evaluator().evaluate(
            state,
            &self.inputs,
            &mut self.derivative,
            &mut self.signals,
        );
        let (s, g) = (state, &self.signals[..]);
        let command = self.system.inputs().command().value_and_rate(time).0;
        if on_grid {
            self.trace.record(time, state, &self.inputs, &self.signals);
        }
        let (mut power, mut bus_power, mut surface_power) = (0.0, 0.0, 0.0);
        for tally in &mut self.chains {
            let w = &tally.watch;
            if on_grid {
                tally.accumulator.add(time, state, command);
            } else {
                tally.accumulator.add_peaks(time, state, command);
            }
            let current = read(w.current, s, g);
            tally.peak_current = tally.peak_current.max(current.abs());
            power += w.terminal_power.map_or(f64::NAN, |q| read(q, s, g));
            bus_power += w.bus_power.map_or(f64::NAN, |q| read(q, s, g));
            surface_power += w.surface_power.map_or(f64::NAN, |q| read(q, s, g));
            if let Some(q) = w.winding_temperature {
                let t = read(q, s, g);
                tally.peak_winding = tally.peak_winding.max(t);
                tally.final_winding = t;
            }
            if let Some(q) = w.housing_temperature {
                tally.peak_housing = tally.peak_housing.max(read(q, s, g));
            }
            let Some(onset) = self.onset.filter(|&onset| time >= onset) else {
                continue;
            };
            let position = |q: Option<Quantity>| q.map_or(f64::NAN, |q| read(q, s, g));
            let error = command - position(w.rod_position);
            let f = tally.faults.get_or_insert(FaultMetrics {
                onset_s: onset,
                peak_contact_force_n: 0.0,
                peak_anchorage_force_n: 0.0,
                peak_transmission_force_n: 0.0,
                peak_jam_force_n: w.jam.map(|_| 0.0),
                peak_current_a: 0.0,
                surface_excursion_m: 0.0,
                detection_time_s: None,
            });
            f.peak_contact_force_n = f.peak_contact_force_n.max(read(w.contact, s, g).abs());
            f.peak_anchorage_force_n = f.peak_anchorage_force_n.max(read(w.anchorage, s, g).abs());
            f.peak_transmission_force_n = f
                .peak_transmission_force_n
                .max(read(w.transmission, s, g).abs());
            if let (Some(q), Some(peak)) = (w.jam, f.peak_jam_force_n.as_mut()) {
                *peak = peak.max(read(q, s, g).abs());
            }
            f.peak_current_a = f.peak_current_a.max(current.abs());
            f.surface_excursion_m = f
                .surface_excursion_m
                .max((position(w.surface_position) - command).abs());
            if on_grid && f.detection_time_s.is_none() {
                if error.abs() > self.threshold {
                    // The crossing, interpolated between this sample and the one before.
                    let crossed = match tally.previous_error {
                        Some((t0, e0)) if e0.abs() < self.threshold => {
                            t0 + (self.threshold - e0.abs()) / (error.abs() - e0.abs())
                                * (time - t0)
                        }
                        _ => time,
                    };
                    f.detection_time_s = Some((crossed - onset).max(0.0));
                }
                tally.previous_error = Some((time, error));
            }
        }
        if power.abs() > self.peak_power.abs() {
            self.peak_power = power;
        }
        if bus_power.abs() > self.peak_bus_power.abs() {
            self.peak_bus_power = bus_power;
        }
        self.peak_surface_power = self.peak_surface_power.max(surface_power.abs());
    }
}

/// The tally as the solver's observer: borrowed, so that it outlives the divergence watch
/// that takes the observer by value.
struct TallyObserver<'o, 'a>(&'o mut MissionObserver<'a>);

impl Observer for TallyObserver<'_, '_> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, true);
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, false);
    }
}

/// Runs `scenario` of the reference on `parameters` with `faults` (see
/// [`run_design_mission`]).
///
/// # Errors
/// As [`run_design_mission`].
pub fn run_mission(
    parameters: &EmaParameters,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
    faults: &FaultSchedule,
    options: &SimulationOptions,
    mission: &MissionOptions,
    trace: &mut dyn TraceSink,
) -> Result<MissionReport, EmaError> {
    run_design_mission(
        &Design::reference(parameters),
        scenario,
        profile,
        faults,
        options,
        mission,
        trace,
    )
}

/// Runs `scenario` of `design` (its profile `profile`, repeated `mission.repeat` times) with
/// `faults` on their chains, every winding's thermal network when `mission.thermal`, and the
/// energy audit. Every metric sample goes to `trace`.
///
/// # Errors
/// Bad options or parameters; a fault whose target is not a chain; a solver failure; a
/// diverged run.
pub fn run_design_mission(
    design: &Design,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
    faults: &FaultSchedule,
    options: &SimulationOptions,
    mission: &MissionOptions,
    trace: &mut dyn TraceSink,
) -> Result<MissionReport, EmaError> {
    mission.validate()?;
    let setup = scenario_setup(scenario, profile)?;
    let setup = match (&setup.command, mission.repeat) {
        (Command::Profile(table), repeat) if repeat > 1 => {
            let table = repeated_profile(table, repeat)?;
            ScenarioSetup {
                end_time: table.end_time(),
                command: Command::Profile(table),
                ..setup
            }
        }
        _ => setup,
    };
    faults.check_onsets(setup.end_time)?;
    let declared = design.build(&mission_build_options(faults, mission))?;
    let model = &declared.model;
    crate::sanity::check_before_model_run(model, &setup, options)?;
    let mut inputs =
        ModelInputs::new(&declared, setup.command.clone(), &InputBindings::standard())?;
    let driven = DrivenModel::for_declared(&declared, inputs.clone());
    let path = driven.evaluator().path();
    let mut chains = Vec::with_capacity(declared.chains.len());
    for chain in &declared.chains {
        chains.push(ChainTally {
            watch: ChainWatch::of(chain, model),
            accumulator: MetricAccumulator::new(
                scenario,
                &setup.command,
                chain.metric_names(model)?.resolve(model)?,
            ),
            faults: None,
            previous_error: None,
            peak_winding: f64::NEG_INFINITY,
            peak_housing: f64::NEG_INFINITY,
            final_winding: f64::NAN,
            peak_current: 0.0,
        });
    }
    declared.first_chain()?;
    trace.begin(model);
    let mut tally = MissionObserver {
        system: driven,
        hidden_from: f64::INFINITY,
        chains,
        trace,
        onset: declared.faults.first_onset(),
        threshold: mission.detection_threshold,
        peak_power: 0.0,
        peak_bus_power: 0.0,
        peak_surface_power: 0.0,
        inputs: vec![0.0; model.input_count()],
        derivative: vec![0.0; model.state_count()],
        signals: vec![0.0; model.signal_count()],
    };
    let options = SimulationOptions {
        command_rate_used: declared
            .chains
            .iter()
            .any(|c| c.parameters.controller.velocity_feedforward),
        max_step: options.max_step.min(MISSION_MAX_STEP),
        relative_tolerance: options.relative_tolerance.min(MISSION_RELATIVE_TOLERANCE),
        absolute_tolerance: options.absolute_tolerance.min(MISSION_ABSOLUTE_TOLERANCE),
        method: mission_method(options.method),
        ..*options
    };
    // A frozen force sensor splits the run at its onset, where the driver samples the reading
    // the sensor then holds (see `crate::faults`); the solver restarts there, as it does after
    // any breakpoint.
    let freezes: Vec<(usize, f64)> = declared
        .chains
        .iter()
        .enumerate()
        .filter_map(|(c, chain)| {
            chain
                .faults
                .find("force_sensor.frozen")
                .map(|f| (c, f.onset))
        })
        .filter(|&(_, onset)| onset < setup.end_time)
        .collect();
    let mut boundaries = vec![0.0];
    boundaries.extend(freezes.iter().map(|&(_, onset)| onset).filter(|&t| t > 0.0));
    boundaries.push(setup.end_time);
    boundaries.sort_by(f64::total_cmp);
    boundaries.dedup();
    let onsets = declared.faults.onsets();
    let mut state = vec![0.0; model.state_count()];
    let initial = state.clone();
    let mut initial_inputs = vec![0.0; model.input_count()];
    let mut statistics = Statistics::default();
    let started = Instant::now();
    for (segment, span) in boundaries.windows(2).enumerate() {
        let [start, end] = [span[0], span[1]];
        for &(chain, onset) in &freezes {
            if onset == start {
                let reading =
                    force_reading(&tally.system, &inputs, chain, &declared, start, &state)?;
                inputs = inputs.with_held_force(chain, reading);
            }
        }
        if segment == 0 {
            inputs.inputs_at(0.0, &mut initial_inputs);
        }
        tally.system = tally.system.with_inputs(inputs.clone());
        // The segment's end is shown by the next one, which starts with the sample held.
        tally.hidden_from = if end < setup.end_time {
            end
        } else {
            f64::INFINITY
        };
        let system = tally.system.clone();
        let bounds = crate::sanity::model_state_bounds(&declared, &setup.command);
        let mut observer = crate::sanity::DivergenceWatch::new(bounds, TallyObserver(&mut tally));
        let solved = solve_scenario_span(
            &system,
            &setup,
            (start, end),
            &state,
            &onsets,
            &options,
            &mut observer,
        );
        let solution = observer.verdict(solved)?;
        let s = solution.statistics;
        statistics = Statistics {
            accepted_steps: statistics.accepted_steps + s.accepted_steps,
            rejected_steps: statistics.rejected_steps + s.rejected_steps,
            rhs_evaluations: statistics.rhs_evaluations + s.rhs_evaluations,
            jacobian_evaluations: statistics.jacobian_evaluations + s.jacobian_evaluations,
            factorisations: statistics.factorisations + s.factorisations,
            sparse_factorisations: statistics.sparse_factorisations + s.sparse_factorisations,
            sensitivity_evaluations: statistics.sensitivity_evaluations + s.sensitivity_evaluations,
            sensitivity_factorisations: statistics.sensitivity_factorisations
                + s.sensitivity_factorisations,
        };
        state = solution.final_state;
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let end_time = setup.end_time;
    let mut final_inputs = vec![0.0; model.input_count()];
    inputs.inputs_at(end_time, &mut final_inputs);
    let balance =
        EnergyBalance::of_run(model, (&initial, &initial_inputs), (&state, &final_inputs))?;
    let observer = tally;
    let mut chain_reports = Vec::with_capacity(declared.chains.len());
    for (chain, tally) in declared.chains.iter().zip(observer.chains) {
        let p = &chain.parameters;
        let squared = tally
            .watch
            .current_squared
            .and_then(|i| state.get(i).copied())
            .unwrap_or(f64::NAN);
        chain_reports.push(ChainMission {
            chain: chain.scope.clone(),
            metrics: tally.accumulator.finish(),
            faults: tally.faults,
            thermal: p.thermal.enabled.then_some(ThermalMetrics {
                peak_winding_temperature_c: tally.peak_winding,
                final_winding_temperature_c: tally.final_winding,
                peak_housing_temperature_c: tally.peak_housing,
                insulation_limit_c: p.thermal.insulation_limit,
                margin_k: p.thermal.insulation_limit - tally.peak_winding,
            }),
            peak_current_a: tally.peak_current,
            rms_current_a: (squared / end_time).sqrt(),
            continuous_current_a: p.thermal.continuous_current(p.motor.resistance),
        });
    }
    let drawn = balance.term("drawn");
    let regenerated = -balance.term("regenerated");
    let worst = chain_reports
        .iter()
        .max_by(|a, b| a.rms_current_a.total_cmp(&b.rms_current_a));
    let energy = EnergyMetrics {
        drawn_j: drawn,
        regenerated_j: regenerated,
        bus_drawn_j: drawn / mission.drive_efficiency,
        bus_returned_j: regenerated * mission.drive_efficiency,
        copper_j: balance.term("copper"),
        conversion_j: balance.term("conversion"),
        viscous_j: balance.term("viscous"),
        gear_j: balance.term("gear"),
        friction_j: balance.term("friction"),
        contact_j: balance.term("contact"),
        structural_damping_j: balance.term("damping"),
        aerodynamic_work_j: balance.absorbed_by_parts_with("external_force"),
        jam_work_j: balance.absorbed_by_parts_with("stop"),
        external_work_j: balance.term("external_force"),
        supplied_j: balance.supplied_j,
        dissipated_j: balance.dissipated_j,
        stored_change_j: balance.stored_change_j,
        residual_j: balance.residual_j,
        relative_residual: if drawn > 0.0 {
            balance.residual_j.abs() / drawn
        } else {
            balance.residual_j.abs()
                / balance
                    .terms
                    .iter()
                    .filter(|t| t.supplied)
                    .map(|t| t.joules.abs())
                    .sum::<f64>()
                    .max(f64::MIN_POSITIVE)
        },
        relative_tolerance: options.relative_tolerance,
        method: options.method.to_string(),
        peak_current_a: chain_reports
            .iter()
            .map(|c| c.peak_current_a)
            .fold(0.0, f64::max),
        rms_current_a: worst.map_or(f64::NAN, |c| c.rms_current_a),
        continuous_current_a: worst.map_or(f64::NAN, |c| c.continuous_current_a),
        peak_terminal_power_w: observer.peak_power,
        peak_bus_power_w: observer.peak_bus_power,
        peak_surface_power_w: observer.peak_surface_power,
        terms: balance.terms,
        parts: balance.parts,
        unaudited_parts: model.unaudited_parts().map(str::to_owned).collect(),
    };
    let faults = merged_faults(&chain_reports);
    let thermal = chain_reports
        .iter()
        .filter_map(|c| c.thermal)
        .max_by(|a, b| {
            a.peak_winding_temperature_c
                .total_cmp(&b.peak_winding_temperature_c)
        });
    Ok(MissionReport {
        metrics: chain_reports.first().map(|c| c.metrics).ok_or_else(|| {
            EmaError::InvalidOption {
                name: "model".into(),
                value: "no drive chain".into(),
                allowed: "a model with a drive chain".into(),
            }
        })?,
        faults,
        thermal,
        energy,
        chains: chain_reports,
        state_count: model.state_count(),
        end_time_s: end_time,
        statistics,
        wall_time_s,
        path,
    })
}

/// The faults' effects over the chains: each peak the largest of any chain, the earliest
/// detection.
fn merged_faults(chains: &[ChainMission]) -> Option<FaultMetrics> {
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

/// Chain `chain`'s force sensor reading at `time` and `state` as if it were not frozen, N:
/// what a frozen sensor holds from its onset.
fn force_reading(
    system: &DrivenModel<ModelInputs>,
    inputs: &ModelInputs,
    chain: usize,
    declared: &DeclaredModel,
    time: f64,
    state: &[f64],
) -> Result<f64, EmaError> {
    let model = &declared.model;
    let mut u = vec![0.0; model.input_count()];
    inputs.inputs_unfrozen(chain, time, &mut u);
    let mut derivative = vec![0.0; model.state_count()];
    let mut signals = vec![0.0; model.signal_count()];
    system
        .evaluator()
        .evaluate(state, &u, &mut derivative, &mut signals);
    let name = declared.chains[chain].name("measured_force");
    Ok(read(model.quantity(&name)?, state, &signals))
}

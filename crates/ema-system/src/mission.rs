//! Fault and mission runs: a scenario (repeated `repeat` times for a profile) with the run's
//! faults, the winding's thermal network and the energy audit; their metrics.
//!
//! These runs are not the spec's 14-state model: the thermal network (two states), the audit
//! (its quadrature states, [`crate::energy`]) and each fault's parts are declared on top of
//! the reference chain. The plain scenarios ([`crate::run_scenario`]) stay the spec's.

use crate::actuator::declare_reference;
use crate::chain::{ChainHandle, DriveChain};
use crate::command::{Command, ProfileTable};
use crate::energy::{AUDIT_TERMS, EnergyAudit, EnergyAuditPart};
use crate::error::EmaError;
use crate::faults::FaultSchedule;
use crate::parameters::EmaParameters;
use crate::scenario::{
    MetricAccumulator, MetricNames, Metrics, Scenario, ScenarioSetup, SimulationOptions, TraceSink,
    scenario_setup, solve_scenario_span,
};
use ema_solver::integrate::{Observer, Statistics};
use ema_solver::model::{Driven, InputSignal, Model, ModelBuilder, Quantity};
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
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyMetrics {
    /// ∫ max(V·i, 0) at the motor terminals, J.
    pub drawn_j: f64,
    /// ∫ max(−V·i, 0) at the motor terminals, J.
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
    /// Contact damping loss, J.
    pub contact_j: f64,
    /// Anchorage, nut–rod and transmission damping, J.
    pub structural_damping_j: f64,
    /// Work on the aerodynamic load, J.
    pub aerodynamic_work_j: f64,
    /// Work into the jam's stop, J.
    pub jam_work_j: f64,
    /// Stored energy at the end less at the start, J.
    pub stored_change_j: f64,
    /// drawn − regenerated − every other term, J.
    pub residual_j: f64,
    /// |residual| / drawn.
    pub relative_residual: f64,
    /// Peak |i|, A.
    pub peak_current_a: f64,
    /// RMS current over the run, A (exact quadrature).
    pub rms_current_a: f64,
    /// The RMS current the winding carries continuously at its insulation limit, A.
    pub continuous_current_a: f64,
    /// Peak electrical power at the terminals, W (negative peaks: regenerating).
    pub peak_terminal_power_w: f64,
    /// Peak power at the DC bus, W: the terminal power over the drive efficiency while the
    /// motor draws, times it while it regenerates (negative peaks: regenerating).
    pub peak_bus_power_w: f64,
    /// Peak |Ft·vs|, mechanical power delivered to the surface, W.
    pub peak_surface_power_w: f64,
}

/// A fault or mission run.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionReport {
    /// The scenario's own metrics (over the whole, repeated, run).
    pub metrics: Metrics,
    /// With faults.
    pub faults: Option<FaultMetrics>,
    /// With the thermal network.
    pub thermal: Option<ThermalMetrics>,
    /// Always.
    pub energy: EnergyMetrics,
    /// How many states the run's model has.
    pub state_count: usize,
    /// The end of the run, s.
    pub end_time_s: f64,
    /// Steps and evaluations.
    pub statistics: Statistics,
    /// Wall-clock time of the solve, s.
    pub wall_time_s: f64,
}

/// The model of a fault or mission run: the reference chain with `faults`, the thermal network
/// when `parameters.thermal.enabled`, the aerodynamic load and the energy audit.
///
/// # Errors
/// A parameter out of range; a declaration error.
pub fn mission_model(
    parameters: &EmaParameters,
    faults: &FaultSchedule,
) -> Result<(Model, ChainHandle, EnergyAuditPart), EmaError> {
    mission_model_with_drive(parameters, faults, DEFAULT_DRIVE_EFFICIENCY)
}

/// [`mission_model`] with the drive efficiency `drive_efficiency` for the bus power.
///
/// # Errors
/// As [`mission_model`].
pub fn mission_model_with_drive(
    parameters: &EmaParameters,
    faults: &FaultSchedule,
    drive_efficiency: f64,
) -> Result<(Model, ChainHandle, EnergyAuditPart), EmaError> {
    parameters.validate()?;
    let mut m = ModelBuilder::new();
    let (chain, aero_force) = declare_reference(
        &mut m,
        parameters,
        DriveChain::new(parameters).with_faults(faults.clone()),
    )?;
    let (_, audit) = m.add(
        "energy",
        EnergyAudit::new(parameters, chain, aero_force).with_drive_efficiency(drive_efficiency),
        (),
    )?;
    m.alias("current", "motor_current");
    Ok((m.build()?, chain, audit))
}

/// Which quantity an input of a mission model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InputRole {
    PositionCommand,
    CommandRate,
    Zero,
    PositionOffset,
    Frozen,
    Jam,
    PhaseLoss,
    ForceOffset,
    ForceFrozen,
    ForceHeld,
    ExternalForce,
    CurrentLimitFactor,
    VoltageLimitFactor,
}

/// The inputs of a mission model: the command, the gust's force on `external_force`, each
/// fault's activation, from time; and the force reading a frozen sensor holds.
#[derive(Debug, Clone)]
pub struct MissionInputs {
    command: Command,
    faults: FaultSchedule,
    roles: Vec<InputRole>,
    held_force: Option<f64>,
}

impl MissionInputs {
    /// The inputs of `model` (by name) for `command` and `faults`.
    pub fn new(model: &Model, command: Command, faults: FaultSchedule) -> Self {
        let roles = model
            .input_names()
            .iter()
            .map(|name| match name.as_str() {
                "position_command" => InputRole::PositionCommand,
                "command_rate" => InputRole::CommandRate,
                "position_sensor_offset" => InputRole::PositionOffset,
                "position_sensor_frozen" => InputRole::Frozen,
                "jam_activation" => InputRole::Jam,
                "winding_phase_loss" => InputRole::PhaseLoss,
                "force_sensor_offset" => InputRole::ForceOffset,
                "force_sensor_frozen" => InputRole::ForceFrozen,
                "force_sensor_held" => InputRole::ForceHeld,
                "external_force" => InputRole::ExternalForce,
                "current_limit_factor" => InputRole::CurrentLimitFactor,
                "voltage_limit_factor" => InputRole::VoltageLimitFactor,
                _ => InputRole::Zero,
            })
            .collect();
        Self {
            command,
            faults,
            roles,
            held_force: None,
        }
    }

    /// The same inputs with the frozen force sensor holding `reading` (N), the reading sampled
    /// at its onset. Until a reading is held the freeze stays inactive, whatever the time.
    pub fn with_held_force(mut self, reading: f64) -> Self {
        self.held_force = Some(reading);
        self
    }
}

impl InputSignal for MissionInputs {
    fn inputs_at(&self, time: f64, inputs: &mut [f64]) {
        let (position, rate) = self.command.value_and_rate(time);
        for (slot, role) in inputs.iter_mut().zip(&self.roles) {
            *slot = match role {
                InputRole::PositionCommand => position,
                InputRole::CommandRate => rate,
                InputRole::Zero => 0.0,
                InputRole::PositionOffset => self.faults.position_offset(time),
                InputRole::Frozen => self.faults.activation("position_sensor.frozen", time),
                InputRole::Jam => self.faults.activation("jam", time),
                InputRole::PhaseLoss => self.faults.activation("winding.phase_loss", time),
                InputRole::ForceOffset => self.faults.force_offset(time),
                InputRole::ForceFrozen => match self.held_force {
                    Some(_) => self.faults.activation("force_sensor.frozen", time),
                    None => 0.0,
                },
                InputRole::ForceHeld => self.held_force.unwrap_or(0.0),
                InputRole::ExternalForce => self.faults.gust_force(time),
                InputRole::CurrentLimitFactor => self.faults.current_limit_factor(time),
                InputRole::VoltageLimitFactor => self.faults.voltage_limit_factor(time),
            };
        }
    }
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

/// The force sensor's reading at `time` and `state` as if it were not frozen, N: what a frozen
/// sensor holds from its onset.
fn force_reading(
    model: &Model,
    inputs: &MissionInputs,
    time: f64,
    state: &[f64],
) -> Result<f64, EmaError> {
    let mut u = vec![0.0; model.input_count()];
    inputs.inputs_at(time, &mut u);
    if let Some(Quantity::Input(frozen)) = model.quantity("force_sensor_frozen").ok()
        && let Some(activation) = u.get_mut(frozen)
    {
        *activation = 0.0;
    }
    let mut derivative = vec![0.0; model.state_count()];
    let mut signals = vec![0.0; model.signal_count()];
    model.evaluate(state, &u, &mut derivative, &mut signals);
    Ok(read(model.quantity("measured_force")?, state, &signals))
}

fn signal_or_state(model: &Model, name: &str) -> Result<Quantity, EmaError> {
    Ok(model.quantity(name)?)
}

fn read(quantity: Quantity, state: &[f64], signals: &[f64]) -> f64 {
    match quantity {
        Quantity::State(i) => state.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Signal(i) => signals.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Input(_) => f64::NAN,
    }
}

struct Watched {
    contact: Quantity,
    anchorage: Quantity,
    transmission: Quantity,
    jam: Option<Quantity>,
    current: Quantity,
    surface_position: Quantity,
    surface_velocity: Quantity,
    rod_position: Quantity,
    voltage: Quantity,
    winding_temperature: Option<Quantity>,
    housing_temperature: Option<Quantity>,
}

struct MissionObserver<'a> {
    model: &'a Model,
    signal_inputs: MissionInputs,
    /// From this time on the samples are the next segment's (its inputs differ).
    hidden_from: f64,
    watched: Watched,
    accumulator: MetricAccumulator,
    trace: &'a mut dyn TraceSink,
    onset: Option<f64>,
    threshold: f64,
    faults: Option<FaultMetrics>,
    previous_error: Option<(f64, f64)>,
    peak_winding: f64,
    peak_housing: f64,
    final_winding: f64,
    peak_current: f64,
    peak_power: f64,
    peak_bus_power: f64,
    drive_efficiency: f64,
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
        self.signal_inputs.inputs_at(time, &mut self.inputs);
        self.model
            .evaluate(state, &self.inputs, &mut self.derivative, &mut self.signals);
        let w = &self.watched;
        let (s, g) = (state, &self.signals[..]);
        let command = self.inputs.first().copied().unwrap_or(f64::NAN);
        if on_grid {
            self.accumulator.add(time, state, command);
            self.trace.record(time, state, &self.inputs, &self.signals);
        } else {
            self.accumulator.add_peaks(time, state, command);
        }
        let current = read(w.current, s, g);
        self.peak_current = self.peak_current.max(current.abs());
        let power = read(w.voltage, s, g) * current;
        if power.abs() > self.peak_power.abs() {
            self.peak_power = power;
        }
        let bus_power = if power > 0.0 {
            power / self.drive_efficiency
        } else {
            power * self.drive_efficiency
        };
        if bus_power.abs() > self.peak_bus_power.abs() {
            self.peak_bus_power = bus_power;
        }
        let surface_power = (read(w.transmission, s, g) * read(w.surface_velocity, s, g)).abs();
        self.peak_surface_power = self.peak_surface_power.max(surface_power);
        if let Some(q) = w.winding_temperature {
            let t = read(q, s, g);
            self.peak_winding = self.peak_winding.max(t);
            self.final_winding = t;
        }
        if let Some(q) = w.housing_temperature {
            self.peak_housing = self.peak_housing.max(read(q, s, g));
        }
        let Some(onset) = self.onset.filter(|&onset| time >= onset) else {
            return;
        };
        let error = command - read(w.rod_position, s, g);
        let f = self.faults.get_or_insert(FaultMetrics {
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
            .max((read(w.surface_position, s, g) - command).abs());
        if on_grid && f.detection_time_s.is_none() {
            if error.abs() > self.threshold {
                // The crossing, interpolated between this sample and the one before.
                let crossed = match self.previous_error {
                    Some((t0, e0)) if e0.abs() < self.threshold => {
                        t0 + (self.threshold - e0.abs()) / (error.abs() - e0.abs()) * (time - t0)
                    }
                    _ => time,
                };
                f.detection_time_s = Some((crossed - onset).max(0.0));
            }
            self.previous_error = Some((time, error));
        }
    }
}

/// The observer the solver sees, lending the tally so that it outlives the divergence watch.
struct Lent<'o, 'a>(&'o mut MissionObserver<'a>);

impl Observer for Lent<'_, '_> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, true);
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, false);
    }
}

/// Runs `scenario` (its profile `profile`, repeated `mission.repeat` times) with `faults`, the
/// thermal network when `mission.thermal`, and the energy audit. Every metric sample goes to
/// `trace`.
///
/// # Errors
/// Bad options or parameters; a solver failure; a diverged run.
pub fn run_mission(
    parameters: &EmaParameters,
    scenario: Scenario,
    profile: Option<&ProfileTable>,
    faults: &FaultSchedule,
    options: &SimulationOptions,
    mission: &MissionOptions,
    trace: &mut dyn TraceSink,
) -> Result<MissionReport, EmaError> {
    mission.validate()?;
    let mut parameters = *parameters;
    parameters.thermal.enabled = mission.thermal || parameters.thermal.enabled;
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
    crate::sanity::check_before_run(&parameters, &setup, options)?;
    let (model, _, audit) =
        mission_model_with_drive(&parameters, faults, mission.drive_efficiency)?;
    let mut inputs = MissionInputs::new(&model, setup.command.clone(), faults.clone());
    let names = MetricNames::default();
    let watched = Watched {
        contact: signal_or_state(&model, "contact_force")?,
        anchorage: signal_or_state(&model, "anchorage_force")?,
        transmission: signal_or_state(&model, "transmission_force")?,
        jam: model.quantity("jam_force").ok(),
        current: signal_or_state(&model, "motor_current")?,
        surface_position: signal_or_state(&model, "surface_position")?,
        surface_velocity: signal_or_state(&model, "surface_velocity")?,
        rod_position: signal_or_state(&model, "rod_position")?,
        voltage: signal_or_state(&model, "voltage")?,
        winding_temperature: parameters
            .thermal
            .enabled
            .then(|| model.quantity("winding_temperature").ok())
            .flatten(),
        housing_temperature: model.quantity("housing_temperature").ok(),
    };
    trace.begin(&model);
    let mut tally = MissionObserver {
        model: &model,
        signal_inputs: inputs.clone(),
        hidden_from: f64::INFINITY,
        watched,
        accumulator: MetricAccumulator::new(scenario, &setup.command, names.resolve(&model)?),
        trace,
        onset: faults.first_onset(),
        threshold: mission.detection_threshold,
        faults: None,
        previous_error: None,
        peak_winding: f64::NEG_INFINITY,
        peak_housing: f64::NEG_INFINITY,
        final_winding: f64::NAN,
        peak_current: 0.0,
        peak_power: 0.0,
        peak_bus_power: 0.0,
        drive_efficiency: mission.drive_efficiency,
        peak_surface_power: 0.0,
        inputs: vec![0.0; model.input_count()],
        derivative: vec![0.0; model.state_count()],
        signals: vec![0.0; model.signal_count()],
    };
    let options = SimulationOptions {
        command_rate_used: parameters.controller.velocity_feedforward,
        max_step: options.max_step.min(MISSION_MAX_STEP),
        ..*options
    };
    // A frozen force sensor splits the run at its onset, where the driver samples the reading
    // the sensor then holds (see `crate::faults`); the solver restarts there, as it does after
    // any breakpoint.
    let freeze = faults
        .find("force_sensor.frozen")
        .map(|f| f.onset)
        .filter(|&onset| onset < setup.end_time);
    let mut boundaries = vec![0.0];
    boundaries.extend(freeze.filter(|&onset| onset > 0.0));
    boundaries.push(setup.end_time);
    let onsets = faults.onsets();
    let mut state = vec![0.0; model.state_count()];
    let mut statistics = Statistics::default();
    let started = Instant::now();
    for span in boundaries.windows(2) {
        let [start, end] = [span[0], span[1]];
        if freeze == Some(start) {
            let reading = force_reading(&model, &inputs, start, &state)?;
            inputs = inputs.with_held_force(reading);
            tally.signal_inputs = inputs.clone();
        }
        // The segment's end is shown by the next one, which starts with the sample held.
        tally.hidden_from = if end < setup.end_time {
            end
        } else {
            f64::INFINITY
        };
        let system = Driven::new(&model, inputs.clone());
        let bounds = crate::sanity::state_bounds(&system, &parameters, &setup.command);
        let mut observer = crate::sanity::DivergenceWatch::new(bounds, Lent(&mut tally));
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
        };
        state = solution.final_state;
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let observer = tally;
    let final_state = &state;
    let term = |name: &str| -> Result<f64, EmaError> {
        let index = model.state_index(&format!("energy_{name}"))?;
        Ok(final_state.get(index).copied().unwrap_or(f64::NAN))
    };
    let mut terms = [0.0; AUDIT_TERMS.len()];
    for (slot, name) in terms.iter_mut().zip(AUDIT_TERMS) {
        *slot = term(name)?;
    }
    let [
        drawn,
        regenerated,
        copper,
        conversion,
        viscous,
        gear,
        friction,
        contact,
        structural,
        aerodynamic,
        jam,
        current_squared,
    ] = terms;
    let stored_change =
        audit.stored_energy(final_state) - audit.stored_energy(&vec![0.0; model.state_count()]);
    let residual = drawn
        - regenerated
        - (copper + conversion + viscous + gear + friction + contact + structural)
        - aerodynamic
        - jam
        - stored_change;
    let end_time = setup.end_time;
    let energy = EnergyMetrics {
        drawn_j: drawn,
        regenerated_j: regenerated,
        bus_drawn_j: drawn / mission.drive_efficiency,
        bus_returned_j: regenerated * mission.drive_efficiency,
        copper_j: copper,
        conversion_j: conversion,
        viscous_j: viscous,
        gear_j: gear,
        friction_j: friction,
        contact_j: contact,
        structural_damping_j: structural,
        aerodynamic_work_j: aerodynamic,
        jam_work_j: jam,
        stored_change_j: stored_change,
        residual_j: residual,
        relative_residual: residual.abs() / drawn,
        peak_current_a: observer.peak_current,
        rms_current_a: (current_squared / end_time).sqrt(),
        continuous_current_a: parameters
            .thermal
            .continuous_current(parameters.motor.resistance),
        peak_terminal_power_w: observer.peak_power,
        peak_bus_power_w: observer.peak_bus_power,
        peak_surface_power_w: observer.peak_surface_power,
    };
    let thermal = parameters.thermal.enabled.then_some(ThermalMetrics {
        peak_winding_temperature_c: observer.peak_winding,
        final_winding_temperature_c: observer.final_winding,
        peak_housing_temperature_c: observer.peak_housing,
        insulation_limit_c: parameters.thermal.insulation_limit,
        margin_k: parameters.thermal.insulation_limit - observer.peak_winding,
    });
    Ok(MissionReport {
        metrics: observer.accumulator.finish(),
        faults: observer.faults,
        thermal,
        energy,
        state_count: model.state_count(),
        end_time_s: end_time,
        statistics,
        wall_time_s,
    })
}

//! A fault or mission run: its model built and checked, solved segment by segment (a frozen
//! force sensor splits it at its onset), its tally and energy audit turned into the report.

use super::report::{ChainMission, EnergyMetrics, MissionReport, ThermalMetrics, merged_faults};
use super::setup::{
    MISSION_ABSOLUTE_TOLERANCE, MISSION_MAX_STEP, MISSION_RELATIVE_TOLERANCE, MissionOptions,
    mission_build_options, mission_method, repeated_profile,
};
use super::tally::{ChainTally, ChainWatch, MissionObserver, TallyObserver, read};
use crate::command::{Command, ProfileTable};
use crate::design::{DeclaredModel, Design};
use crate::energy::EnergyBalance;
use crate::error::EmaError;
use crate::evaluation::DrivenModel;
use crate::faults::FaultSchedule;
use crate::parameters::EmaParameters;
use crate::scenario::{
    MetricAccumulator, Scenario, ScenarioSetup, SimulationOptions, TraceSink, scenario_setup,
    solve_scenario_span,
};
use crate::stimulus::{InputBindings, ModelInputs};
use ema_solver::integrate::Statistics;
use ema_solver::model::InputSignal;
use std::time::Instant;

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

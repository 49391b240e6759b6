//! The studies of the article that apply to any design: its modes, each chain's Bode, the
//! step and the profile with every chain's traces, the clearance and stiffness sweeps on every
//! chain, and a jam on each chain — what `ema report --model` shows.
//!
//! Contract: [`run_design_studies`] runs them all on a [`Design`] and gives [`DesignStudies`],
//! every figure under the design's own names (`right.rod_position`); a study that cannot run on
//! the design (no drive chain) is an error, never left out silently.

use crate::analysis::{self, BodeReport, LinearOptions, ModelModes};
use crate::design::{BuildOptions, DeclaredChain, Design};
use crate::error::EmaError;
use crate::faults::FaultSchedule;
use crate::mission::{MissionOptions, MissionReport, run_design_mission};
use crate::scenario::{
    Metrics, ModelRun, Scenario, SimulationOptions, TraceSink, run_design_scenario,
};
use crate::studies::{CLEARANCES, STIFFNESSES, Trace};
use ema_solver::linear::log_space;
use ema_solver::model::{Model, Quantity};

/// When each chain's jam starts in the fault study, s into the step (after the command's step
/// at 0.1 s, during the motion).
pub const DESIGN_JAM_ONSET: f64 = 0.15;

/// A run with the traces of named quantities.
#[derive(Debug, Clone)]
pub struct NamedRun {
    /// Metrics of every chain, statistics.
    pub run: ModelRun,
    /// `(name, trace)` of each quantity asked for, in order.
    pub traces: Vec<(String, Trace)>,
}

/// One point of a sweep on one chain: the value and that chain's step metrics and the first
/// structural mode.
#[derive(Debug, Clone)]
pub struct ChainSweepPoint {
    /// The swept value, SI.
    pub value: f64,
    /// The swept chain's step metrics.
    pub metrics: Metrics,
    /// The model's first structural mode, Hz.
    pub first_mode_hz: Option<f64>,
}

/// A sweep of one chain's key.
#[derive(Debug, Clone)]
pub struct ChainSweep {
    /// The chain's scope.
    pub chain: String,
    /// The swept key (`right.prsm.clearance`).
    pub key: String,
    /// Its points, in order of the values.
    pub points: Vec<ChainSweepPoint>,
}

/// A jam of one chain.
#[derive(Debug, Clone)]
pub struct ChainJam {
    /// The jammed chain's scope.
    pub chain: String,
    /// The mission's report (every chain's fault figures, the energy balance).
    pub report: MissionReport,
}

/// Every study of a design.
#[derive(Debug, Clone)]
pub struct DesignStudies {
    /// The design's name.
    pub name: String,
    /// Its chains' scopes, in declaration order (`""` for one at the top level).
    pub chains: Vec<String>,
    /// State, input and signal counts.
    pub sizes: (usize, usize, usize),
    /// Every mode, with participation.
    pub modes: ModelModes,
    /// The command to each chain's rod position, per chain.
    pub bode: Vec<(String, BodeReport)>,
    /// The 1 mm step, with each chain's rod and the surfaces they drive.
    pub step: NamedRun,
    /// The command profile, with each chain's rod.
    pub profile: NamedRun,
    /// The clearance sweep of each chain.
    pub clearance: Vec<ChainSweep>,
    /// The transmission-stiffness sweep of each chain.
    pub stiffness: Vec<ChainSweep>,
    /// A jam of each chain during the step.
    pub jams: Vec<ChainJam>,
}

/// Keeps every `stride`-th sample of the named quantities.
struct NamedTraces {
    names: Vec<String>,
    quantities: Vec<Option<Quantity>>,
    stride: usize,
    count: usize,
    traces: Vec<Trace>,
}

impl TraceSink for NamedTraces {
    fn begin(&mut self, model: &Model) {
        self.quantities = self.names.iter().map(|n| model.quantity(n).ok()).collect();
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        if self.count.is_multiple_of(self.stride) {
            for (trace, quantity) in self.traces.iter_mut().zip(&self.quantities) {
                let value = quantity.map_or(f64::NAN, |q| Model::value(q, state, inputs, signals));
                trace.push((time, value));
            }
        }
        self.count += 1;
    }

    fn wants_signals(&self) -> bool {
        self.quantities
            .iter()
            .any(|q| matches!(q, Some(Quantity::Signal(_))))
    }
}

/// Runs `scenario` on `design`, keeping every `stride`-th sample of `names`.
///
/// # Errors
/// A name the model does not have (the nearest offered); as [`run_design_scenario`].
pub fn named_run(
    design: &Design,
    scenario: Scenario,
    options: &SimulationOptions,
    names: &[String],
    stride: usize,
) -> Result<NamedRun, EmaError> {
    let model = design.model()?;
    for name in names {
        model.quantity(name)?;
    }
    let mut sink = NamedTraces {
        names: names.to_vec(),
        quantities: Vec::new(),
        stride: stride.max(1),
        count: 0,
        traces: vec![Vec::new(); names.len()],
    };
    let run = run_design_scenario(design, scenario, None, options, &mut sink)?;
    Ok(NamedRun {
        run,
        traces: names.iter().cloned().zip(sink.traces).collect(),
    })
}

/// A sweep of `local` in the parameter set of `chain` over `values`.
fn chain_sweep(
    design: &Design,
    chain: &DeclaredChain,
    local: &str,
    values: &[f64],
    options: &SimulationOptions,
) -> Result<ChainSweep, EmaError> {
    // The chain's own set's key: its scope names the chain, its set the numbers it reads.
    let key = if chain.set.is_empty() {
        local.to_owned()
    } else {
        format!("{}.{local}", chain.set)
    };
    design.check_key_acts(&key)?;
    let mut points = Vec::with_capacity(values.len());
    for &value in values {
        let mut sets = design.parameters().clone();
        sets.set_number(&key, value)?;
        let changed = design.with_parameters(sets);
        let run =
            run_design_scenario(&changed, Scenario::Step, None, options, &mut crate::NoTrace)?;
        let metrics = run
            .chains
            .iter()
            .find(|c| c.chain == chain.scope)
            .map_or(run.report.metrics, |c| c.metrics);
        let modes = analysis::modes(&changed.model()?, &LinearOptions::default())?;
        points.push(ChainSweepPoint {
            value,
            metrics,
            first_mode_hz: modes.structural.modes.first().map(|m| m.freq_hz),
        });
    }
    Ok(ChainSweep {
        chain: chain.scope.clone(),
        key,
        points,
    })
}

/// Every study of `design` with `options` for its nonlinear runs.
///
/// # Errors
/// A design without a drive chain; any study's failure (it says which).
pub fn run_design_studies(
    design: &Design,
    options: &SimulationOptions,
) -> Result<DesignStudies, EmaError> {
    let declared = design.build(&BuildOptions::default())?;
    declared.first_chain()?;
    let model = &declared.model;
    let chains = &declared.chains;
    let linear = LinearOptions::default();
    let modes = analysis::modes(model, &linear)?;
    let frequencies = log_space(0.1, 100.0, 200)?;
    let bode = chains
        .iter()
        .map(|chain| {
            let output = chain.name("rod_position");
            analysis::frequency_response(
                model,
                &linear,
                "position_command",
                &output,
                &frequencies,
                (0.1, 100.0),
            )
            .map(|report| (chain.scope.clone(), report))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut step_names = vec!["position_command".to_owned()];
    for chain in &declared.chains {
        step_names.push(chain.name("rod_position"));
        let surface = model
            .state_names()
            .get(
                chain
                    .handle
                    .surface
                    .position_state()
                    .map_or(usize::MAX, |s| s.index()),
            )
            .cloned();
        if let Some(surface) = surface
            && !step_names.contains(&surface)
        {
            step_names.push(surface);
        }
    }
    let step = named_run(design, Scenario::Step, options, &step_names, 10)?;
    let profile_names: Vec<String> = std::iter::once("position_command".to_owned())
        .chain(chains.iter().map(|c| c.name("rod_position")))
        .collect();
    let profile = named_run(design, Scenario::Profile, options, &profile_names, 10)?;
    let clearance = chains
        .iter()
        .map(|c| chain_sweep(design, c, "prsm.clearance", &CLEARANCES, options))
        .collect::<Result<Vec<_>, _>>()?;
    let stiffness = chains
        .iter()
        .map(|c| {
            chain_sweep(
                design,
                c,
                "structure.transmission_stiffness",
                &STIFFNESSES,
                options,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    let jams = chains
        .iter()
        .map(|chain| {
            let spec = format!("{}@{DESIGN_JAM_ONSET}", chain.name("jam"));
            let faults = FaultSchedule::none().with_options(&[spec])?;
            let report = run_design_mission(
                design,
                Scenario::Step,
                None,
                &faults,
                options,
                &MissionOptions::default(),
                &mut crate::NoTrace,
            )?;
            Ok(ChainJam {
                chain: chain.scope.clone(),
                report,
            })
        })
        .collect::<Result<Vec<_>, EmaError>>()?;
    Ok(DesignStudies {
        name: design.name().to_owned(),
        chains: chains.iter().map(|c| c.scope.clone()).collect(),
        sizes: (
            model.state_count(),
            model.input_count(),
            model.signal_count(),
        ),
        modes,
        bode,
        step,
        profile,
        clearance,
        stiffness,
        jams,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every name is traced at every tenth sample of the 0.1 ms grid over the 2 s step; the
    /// traced command is the step, the rod settles on it, and a signal (read through the
    /// evaluation) is the transmission force, which carries the aerodynamic load at rest.
    #[test]
    fn a_named_run_traces_states_inputs_and_signals() {
        let p = crate::EmaParameters::default();
        let design = Design::reference(&p);
        let names: Vec<String> = ["position_command", "rod_position", "transmission_force"]
            .map(str::to_owned)
            .to_vec();
        let run = named_run(
            &design,
            Scenario::Step,
            &SimulationOptions::default(),
            &names,
            10,
        )
        .unwrap();
        let [(_, command), (_, rod), (_, force)] = &run.traces[..] else {
            panic!("three traces");
        };
        assert_eq!(command.len(), 2001);
        assert!(
            command
                .iter()
                .all(|&(t, x)| x == if t < 0.1 { 0.0 } else { 1e-3 })
        );
        let (_, last) = rod.last().copied().unwrap();
        assert!((last / 1e-3 - 1.0).abs() < 0.06, "{last}");
        // Over the last half second the surface rings about rest at the rod's travel: on
        // average the transmission holds the aerodynamic spring's force (a signal, read
        // through the evaluation).
        let mean = |trace: &Trace| {
            let tail: Vec<f64> = trace
                .iter()
                .filter(|(t, _)| *t >= 1.5)
                .map(|p| p.1)
                .collect();
            tail.iter().sum::<f64>() / tail.len() as f64
        };
        let aero = p.structure.aero_stiffness * mean(rod);
        assert!(
            (mean(force).abs() / aero - 1.0).abs() < 0.1,
            "{} vs {aero}",
            mean(force)
        );
        let missing = named_run(
            &design,
            Scenario::Step,
            &SimulationOptions::default(),
            &["rod_positon".to_owned()],
            10,
        )
        .unwrap_err();
        assert!(missing.to_string().contains("rod_position"), "{missing}");
    }
}

//! The article's studies as data: each study runs its scenarios (in parallel), keeps the
//! traces worth plotting and the metrics, and [`claims`] compares every numbered claim of the
//! article with our figure. The report document is built from these results by
//! `ema_report::studies::study_report`; `ema report` writes it.

use crate::error::EmaError;
use crate::linear::{BodeReport, LinearOptions, ModesReport, frequency_response, modes};
use crate::parameters::EmaParameters;
use crate::scenario::{
    Metrics, ProfileMetrics, RunReport, Scenario, SimulationOptions, StepMetrics, TraceSink,
    run_scenario,
};
use ema_solver::linear::{StabilityMargins, log_space};
use ema_solver::model::Model;
use rayon::prelude::*;

/// Clearances of the article's sweep (total axial gap), m: 0.002, 0.01, 0.02, 0.05 mm.
pub const CLEARANCES: [f64; 4] = [2e-6, 1e-5, 2e-5, 5e-5];
/// Stiffnesses of the anchorage × transmission grid, N/m.
pub const STIFFNESSES: [f64; 4] = [1e7, 5e7, 1e8, 5e8];
/// Force-filter cut-offs of the friction study, Hz.
pub const FORCE_FILTER_CUTOFFS: [f64; 5] = [1.0, 2.0, 5.0, 10.0, 20.0];

/// A sampled signal for plotting: (time s, value SI).
pub type Trace = Vec<(f64, f64)>;

/// What one run gives a study: its metrics and its decimated traces.
#[derive(Debug, Clone)]
pub struct TracedRun {
    /// Metrics and solver statistics.
    pub report: RunReport,
    /// Surface position xs, m.
    pub surface: Trace,
    /// Rod position xr, m.
    pub rod: Trace,
    /// The command, m.
    pub command: Trace,
    /// Tracking error x_cmd − xr, m.
    pub error: Trace,
}

impl TracedRun {
    /// The step metrics (None for a profile run).
    pub fn step(&self) -> Option<StepMetrics> {
        match self.report.metrics {
            Metrics::Step(m) => Some(m),
            Metrics::Profile(_) => None,
        }
    }

    /// The profile metrics (None for a step run).
    pub fn profile(&self) -> Option<ProfileMetrics> {
        match self.report.metrics {
            Metrics::Profile(m) => Some(m),
            Metrics::Step(_) => None,
        }
    }
}

/// Keeps every `stride`-th sample.
struct Decimator {
    stride: usize,
    count: usize,
    /// The rod's and the surface's state indices, from the model's names.
    rod_index: usize,
    surface_index: usize,
    surface: Trace,
    rod: Trace,
    command: Trace,
    error: Trace,
}

impl TraceSink for Decimator {
    fn begin(&mut self, model: &Model) {
        self.rod_index = model.state_index("rod_position").unwrap_or(usize::MAX);
        self.surface_index = model.state_index("surface_position").unwrap_or(usize::MAX);
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], _signals: &[f64]) {
        if self.count.is_multiple_of(self.stride) {
            let read = |i: usize| state.get(i).copied().unwrap_or(f64::NAN);
            let rod = read(self.rod_index);
            let command = inputs
                .get(crate::actuator::inputs::POSITION_COMMAND)
                .copied()
                .unwrap_or(f64::NAN);
            self.surface.push((time, read(self.surface_index)));
            self.rod.push((time, rod));
            self.command.push((time, command));
            self.error.push((time, command - rod));
        }
        self.count += 1;
    }
}

/// Runs `scenario` on `parameters`, keeping every `stride`-th metric sample.
pub fn traced_run(
    parameters: &EmaParameters,
    scenario: Scenario,
    options: &SimulationOptions,
    stride: usize,
) -> Result<TracedRun, EmaError> {
    let mut sink = Decimator {
        stride: stride.max(1),
        count: 0,
        rod_index: usize::MAX,
        surface_index: usize::MAX,
        surface: Vec::new(),
        rod: Vec::new(),
        command: Vec::new(),
        error: Vec::new(),
    };
    let report = run_scenario(parameters, scenario, None, options, &mut sink)?;
    Ok(TracedRun {
        report,
        surface: sink.surface,
        rod: sink.rod,
        command: sink.command,
        error: sink.error,
    })
}

/// One nonlinear run of the studies.
struct Job {
    parameters: EmaParameters,
    scenario: Scenario,
    stride: usize,
}

/// Step samples are 0.1 ms apart: plot every 1 ms.
const STEP_STRIDE: usize = 10;
/// Profile samples are 1 ms apart: plot every 10 ms.
const PROFILE_STRIDE: usize = 10;

/// The clearance study: the step for each clearance.
#[derive(Debug, Clone)]
pub struct ClearanceStudy {
    /// (clearance m, run), in [`CLEARANCES`] order.
    pub runs: Vec<(f64, TracedRun)>,
}

/// One point of the stiffness grid.
#[derive(Debug, Clone)]
pub struct StiffnessPoint {
    /// Anchorage stiffness, N/m.
    pub anchorage: f64,
    /// Transmission stiffness, N/m.
    pub transmission: f64,
    /// The step run.
    pub step: TracedRun,
    /// Lowest closed-loop mode.
    pub first_mode: ModeEstimate,
    /// Lowest structural mode (motor shaft clamped).
    pub structural_mode: ModeEstimate,
    /// The series-formula estimate, Hz.
    pub series_formula_hz: f64,
}

/// Natural frequency and damping of one mode (NaN for both if the analysis found none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeEstimate {
    /// Natural frequency, Hz.
    pub freq_hz: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

/// The stiffness study: anchorage × transmission.
#[derive(Debug, Clone)]
pub struct StiffnessStudy {
    /// Row-major over [`STIFFNESSES`] (anchorage slowest).
    pub points: Vec<StiffnessPoint>,
}

impl StiffnessStudy {
    /// The point with these stiffnesses.
    pub fn at(&self, anchorage: f64, transmission: f64) -> Option<&StiffnessPoint> {
        self.points
            .iter()
            .find(|p| p.anchorage == anchorage && p.transmission == transmission)
    }
}

/// The friction-compensation study.
#[derive(Debug, Clone)]
pub struct FrictionStudy {
    /// The profile without force feedback.
    pub without: TracedRun,
    /// With force feedback at the default cut-off.
    pub with_default_filter: TracedRun,
    /// (cut-off Hz, profile metrics) with force feedback.
    pub cutoff_sweep: Vec<(f64, ProfileMetrics)>,
}

/// The profile-tracking study.
#[derive(Debug, Clone)]
pub struct ProfileStudy {
    /// The default controller.
    pub default_controller: TracedRun,
    /// With velocity feed-forward.
    pub feedforward: TracedRun,
}

/// Modes, Bode and margins for one position sensor.
#[derive(Debug, Clone)]
pub struct SensorAnalysis {
    /// `motor` or `lvdt`.
    pub sensor: &'static str,
    /// Structural and closed-loop modes.
    pub modes: ModesReport,
    /// Position command → rod position.
    pub command_to_rod: BodeReport,
    /// External force → surface position (the dynamic compliance).
    pub force_to_surface: BodeReport,
    /// The position loop's crossings: its margins where the closed loop is stable (the
    /// resolver), the open loop's crossings where it is not (the LVDT).
    pub margins: StabilityMargins,
}

/// Every study of the article.
#[derive(Debug, Clone)]
pub struct Studies {
    /// The parameters every study starts from.
    pub base: EmaParameters,
    /// Clearance → oscillation.
    pub clearance: ClearanceStudy,
    /// Stiffness → smoothness, and the modes.
    pub stiffness: StiffnessStudy,
    /// Friction compensation.
    pub friction: FrictionStudy,
    /// Profile tracking.
    pub profile: ProfileStudy,
    /// Modes, Bode and margins with the motor resolver and with the LVDT.
    pub sensors: Vec<SensorAnalysis>,
    /// The soft structure of the article (1e7 N/m both, no aerodynamic stiffness): modes.
    pub soft_structure: ModesReport,
}

/// What a study run can be asked to do.
#[derive(Debug, Clone, Default)]
pub struct StudyOptions {
    /// Integration options of every run.
    pub simulation: SimulationOptions,
    /// Linearisation options of every analysis.
    pub linear: LinearOptions,
}

fn first_mode(analysis: &ema_solver::linear::ModalAnalysis) -> ModeEstimate {
    analysis.modes.first().map_or(
        ModeEstimate {
            freq_hz: f64::NAN,
            damping_ratio: f64::NAN,
        },
        |m| ModeEstimate {
            freq_hz: m.freq_hz,
            damping_ratio: m.damping_ratio,
        },
    )
}

/// Runs every study on `base`, in parallel; `progress(done, total)` after each run.
pub fn run_studies(
    base: &EmaParameters,
    options: &StudyOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Studies, EmaError> {
    let sim = &options.simulation;
    let with = |edit: &dyn Fn(&mut EmaParameters) -> Result<(), EmaError>| -> Result<EmaParameters, EmaError> {
        let mut p = *base;
        edit(&mut p)?;
        p.validate()?;
        Ok(p)
    };
    let mut jobs: Vec<Job> = Vec::new();
    for b in CLEARANCES {
        jobs.push(Job {
            parameters: with(&|p| p.set_number("prsm.clearance", b))?,
            scenario: Scenario::Step,
            stride: STEP_STRIDE,
        });
    }
    for ka in STIFFNESSES {
        for kt in STIFFNESSES {
            jobs.push(Job {
                parameters: with(&|p| {
                    p.set_number("structure.anchorage_stiffness", ka)?;
                    p.set_number("structure.transmission_stiffness", kt)
                })?,
                scenario: Scenario::Step,
                stride: STEP_STRIDE,
            });
        }
    }
    let profile = |edit: &dyn Fn(&mut EmaParameters)| -> Result<Job, EmaError> {
        Ok(Job {
            parameters: with(&|p| {
                edit(p);
                Ok(())
            })?,
            scenario: Scenario::Profile,
            stride: PROFILE_STRIDE,
        })
    };
    jobs.push(profile(&|_| {})?);
    jobs.push(profile(&|p| p.controller.velocity_feedforward = true)?);
    for f in FORCE_FILTER_CUTOFFS {
        jobs.push(profile(&|p| {
            p.controller.force_feedback = true;
            p.controller.force_filter_hz = f;
        })?);
    }
    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let runs: Vec<Result<TracedRun, EmaError>> = jobs
        .par_iter()
        .map(|job| {
            let run = traced_run(&job.parameters, job.scenario, sim, job.stride);
            let finished = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(finished, total);
            run
        })
        .collect();
    let mut runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?.into_iter();

    let clearance = ClearanceStudy {
        runs: CLEARANCES
            .iter()
            .map(|b| (*b, runs.next()))
            .filter_map(|(b, r)| r.map(|r| (b, r)))
            .collect(),
    };
    let mut points = Vec::new();
    for ka in STIFFNESSES {
        for kt in STIFFNESSES {
            let Some(step) = runs.next() else { break };
            let mut p = *base;
            p.set_number("structure.anchorage_stiffness", ka)?;
            p.set_number("structure.transmission_stiffness", kt)?;
            let report = modes(&p, &options.linear)?;
            points.push(StiffnessPoint {
                anchorage: ka,
                transmission: kt,
                step,
                first_mode: first_mode(&report.closed_loop),
                structural_mode: first_mode(&report.structural),
                series_formula_hz: report.series_formula_hz,
            });
        }
    }
    let missing = || EmaError::InvalidOption {
        name: "studies".into(),
        value: "missing run".into(),
        allowed: "every job to produce a run".into(),
    };
    let default_profile = runs.next().ok_or_else(missing)?;
    let feedforward = runs.next().ok_or_else(missing)?;
    let mut cutoff_runs: Vec<(f64, TracedRun)> = Vec::new();
    for f in FORCE_FILTER_CUTOFFS {
        cutoff_runs.push((f, runs.next().ok_or_else(missing)?));
    }
    let default_cutoff = base.controller.force_filter_hz;
    let with_default_filter = match cutoff_runs.iter().find(|(f, _)| *f == default_cutoff) {
        Some((_, run)) => run.clone(),
        None => traced_run(
            &with(&|p| {
                p.controller.force_feedback = true;
                Ok(())
            })?,
            Scenario::Profile,
            sim,
            PROFILE_STRIDE,
        )?,
    };
    let friction = FrictionStudy {
        without: default_profile.clone(),
        with_default_filter,
        cutoff_sweep: cutoff_runs
            .iter()
            .filter_map(|(f, r)| r.profile().map(|m| (*f, m)))
            .collect(),
    };
    let profile = ProfileStudy {
        default_controller: default_profile,
        feedforward,
    };

    let frequencies = log_space(0.1, 100.0, 400)?;
    let mut sensors = Vec::new();
    for sensor in ["motor", "lvdt"] {
        let mut p = *base;
        p.apply_setting(&format!("controller.position_sensor={sensor}"))?;
        sensors.push(SensorAnalysis {
            sensor,
            modes: modes(&p, &options.linear)?,
            command_to_rod: frequency_response(
                &p,
                &options.linear,
                "position_command",
                "rod_position",
                &frequencies,
                (0.1, 100.0),
            )?,
            force_to_surface: frequency_response(
                &p,
                &options.linear,
                "external_force",
                "surface_position",
                &frequencies,
                (0.1, 100.0),
            )?,
            // The LVDT's closed loop is unstable: its crossings are shown as such.
            margins: crate::analysis::open_loop_crossings(
                &crate::reference_model(&p)?.0,
                &options.linear,
                &crate::analysis::LoopPoint::position_loop(""),
            )?,
        });
    }
    let mut soft = *base;
    soft.set_number("structure.anchorage_stiffness", 1e7)?;
    soft.set_number("structure.transmission_stiffness", 1e7)?;
    soft.set_number("structure.aero_stiffness", 0.0)?;
    Ok(Studies {
        base: *base,
        clearance,
        stiffness: StiffnessStudy { points },
        friction,
        profile,
        sensors,
        soft_structure: modes(&soft, &options.linear)?,
    })
}

/// One claim of the article against our figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, in the article's words (shortened).
    pub claim: String,
    /// What the article gives as its figure, if any.
    pub article: String,
    /// Our figure.
    pub ours: String,
    /// Whether our figure supports the claim.
    pub holds: bool,
}

/// Every numbered claim of the article, with our figure and verdict.
pub fn claims(studies: &Studies) -> Vec<Claim> {
    let mut list = Vec::new();
    let steps: Vec<StepMetrics> = studies
        .clearance
        .runs
        .iter()
        .filter_map(|(_, r)| r.step())
        .collect();
    if let (Some(first), Some(last)) = (steps.first(), steps.last()) {
        let monotone = steps.windows(2).all(|w| {
            w[1].overshoot_percent > w[0].overshoot_percent
                && w[1].residual_p2p_m > w[0].residual_p2p_m
        });
        list.push(Claim {
            claim: "Larger clearance gives larger oscillation (0.002 mm smooth, 0.05 mm significant fluctuations)".into(),
            article: "qualitative".into(),
            ours: format!(
                "overshoot {:.2} % → {:.2} %, residual p2p {:.0} µm → {:.0} µm (0.002 → 0.05 mm), monotone over the sweep: {}",
                first.overshoot_percent,
                last.overshoot_percent,
                first.residual_p2p_m * 1e6,
                last.residual_p2p_m * 1e6,
                if monotone { "yes" } else { "no" }
            ),
            holds: monotone,
        });
    }
    let st = &studies.stiffness;
    if let (Some(soft), Some(stiff)) = (st.at(1e7, 1e7), st.at(5e8, 5e8))
        && let (Some(a), Some(b)) = (soft.step.step(), stiff.step.step())
    {
        list.push(Claim {
            claim: "Raising both stiffnesses from 1e7 to 5e8 N/m gives a smoother step response"
                .into(),
            article: "qualitative".into(),
            ours: format!(
                "overshoot {:.2} % → {:.2} %, residual p2p {:.0} µm → {:.1} µm",
                a.overshoot_percent,
                b.overshoot_percent,
                a.residual_p2p_m * 1e6,
                b.residual_p2p_m * 1e6
            ),
            holds: b.overshoot_percent < a.overshoot_percent
                && b.residual_p2p_m < 0.5 * a.residual_p2p_m,
        });
    }
    if let (Some(anchorage), Some(transmission)) = (st.at(5e8, 1e7), st.at(1e7, 5e8))
        && let (Some(a), Some(t)) = (anchorage.step.step(), transmission.step.step())
    {
        list.push(Claim {
                claim: "Stiffening the anchorage improves the transient more than stiffening the transmission".into(),
                article: "qualitative".into(),
                ours: format!(
                    "anchorage 5e8/transmission 1e7: overshoot {:.2} %, residual {:.0} µm, ζ₁ = {:.4}; \
                     anchorage 1e7/transmission 5e8: overshoot {:.2} %, residual {:.0} µm, ζ₁ = {:.4}",
                    a.overshoot_percent,
                    a.residual_p2p_m * 1e6,
                    anchorage.first_mode.damping_ratio,
                    t.overshoot_percent,
                    t.residual_p2p_m * 1e6,
                    transmission.first_mode.damping_ratio
                ),
                holds: a.overshoot_percent < t.overshoot_percent && a.residual_p2p_m < t.residual_p2p_m,
            });
    }
    if let (Some(off), Some(on)) = (
        studies.friction.without.profile(),
        studies.friction.with_default_filter.profile(),
    ) {
        list.push(Claim {
            claim: "Force feedback through a low-pass filter (friction compensation) reduces the tracking error".into(),
            article: "qualitative".into(),
            ours: format!(
                "max error {:.3} mm → {:.3} mm, RMS {:.3} mm → {:.3} mm (f = {} Hz)",
                off.max_error_m * 1e3,
                on.max_error_m * 1e3,
                off.rms_error_m * 1e3,
                on.rms_error_m * 1e3,
                studies.base.controller.force_filter_hz
            ),
            holds: on.max_error_m < off.max_error_m,
        });
    }
    let soft_formula = studies.soft_structure.series_formula_hz;
    if let Some(mode) = studies.soft_structure.structural.modes.first() {
        list.push(Claim {
            claim: "Resonance around 7.75 Hz with both stiffnesses at 1e7 N/m (series formula √(Keq/m)/2π)".into(),
            article: "7.75 Hz".into(),
            ours: format!(
                "formula {:.2} Hz; eigenvalue {:.2} Hz ({:+.1} %), ζ = {:.4}, {:.0} % surface motion",
                soft_formula,
                mode.freq_hz,
                (mode.freq_hz / soft_formula - 1.0) * 100.0,
                mode.damping_ratio,
                mode.kinetic_share("surface").unwrap_or(0.0) * 100.0
            ),
            holds: (soft_formula - 7.75).abs() < 0.1 && (mode.freq_hz / 7.75 - 1.0).abs() < 0.03,
        });
    }
    if let Some(m) = studies.profile.default_controller.profile() {
        list.push(Claim {
            claim: "Profile tracking: maximum displacement error".into(),
            article: "1.8 mm".into(),
            ours: format!("{:.2} mm", m.max_error_m * 1e3),
            holds: (m.max_error_m - 1.8e-3).abs() <= 0.25 * 1.8e-3,
        });
        list.push(Claim {
            claim: "Profile tracking: relative error (max error / command range)".into(),
            article: "1.2 %".into(),
            ours: format!("{:.2} %", m.relative_error * 100.0),
            holds: (m.relative_error - 0.012).abs() <= 0.25 * 0.012,
        });
        if let Some(ff) = studies.profile.feedforward.profile() {
            list.push(Claim {
                claim: "Beyond the article: velocity feed-forward brings the relative error below 1.2 %".into(),
                article: "—".into(),
                ours: format!(
                    "{:.3} % (max error {:.3} mm) vs {:.2} % with the default controller",
                    ff.relative_error * 100.0,
                    ff.max_error_m * 1e3,
                    m.relative_error * 100.0
                ),
                holds: ff.relative_error < 0.012,
            });
        }
    }
    list
}

//! A run of a design over a trace, with or without the exact forward sensitivities of the
//! measured channels to the fitted parameters.
//!
//! The model is the design built at the parameters being tried, driven by the trace's inputs
//! from rest at the trace's first time, integrated by TR-BDF2 (the method that carries
//! sensitivities, [`ema_solver::integrate`]); for every [`TANGENT_LANES`] fitted keys a copy of
//! the model is seeded with their tangents, each in its lane
//! ([`Model::with_parameter_tangents`]), and one pass of it in [`DualLanes`] with the state's
//! tangents `sⱼ` gives their sensitivity equations' right-hand sides `∂f/∂x·sⱼ + ∂f/∂pⱼ`
//! exactly. At every row of the trace the channels are read from the dense output: a state's
//! value and sensitivity directly, a signal's from one evaluation (in `f64`, and in
//! [`DualLanes`] for `∂g/∂x·sⱼ + ∂g/∂pⱼ`). The sensitivities are to
//! the keys scaled by their values (`∂y/∂ln p`, or `∂y/∂p` for a key at zero), so that they
//! share the state's tolerances.

use super::inputs::TraceInputs;
use super::trace::Trace;
use crate::design::{BuildOptions, DeclaredModel, Design};
use crate::error::EmaError;
use crate::evaluation::{DrivenModel, Evaluator};
use crate::scenario::SimulationOptions;
use ema_solver::integrate::{
    Integrator, Resumable, Start, Statistics, Stop, TrBdf2, TrBdf2Options,
};
use ema_solver::model::{Model, Quantity};
use ema_solver::scalar::{DualLanes, TANGENT_LANES, lanes, tangents_of};
use ema_solver::system::OdeSystem;
use std::cell::RefCell;

/// A design at one point of the parameters, ready to run over a trace.
#[derive(Debug, Clone)]
pub struct TraceModel {
    driven: DrivenModel<TraceInputs>,
    /// One evaluator per [`TANGENT_LANES`] fitted keys, its model seeded with their scales as
    /// tangents, each in its lane.
    seeded: Vec<Evaluator>,
    /// How many keys.
    keys: usize,
    /// The quantity of each channel.
    channels: Vec<Quantity>,
    breakpoints: Vec<f64>,
    /// The dual-number vectors of a sensitivity evaluation: state, inputs, derivatives.
    dual: RefCell<(Vec<DualLanes>, Vec<DualLanes>, Vec<DualLanes>)>,
}

/// What a run gives at the trace's rows.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRun {
    /// Every channel's value at every row, channel by channel (`channels × rows`).
    pub values: Vec<Vec<f64>>,
    /// With sensitivities: per key, per channel, per row, `∂y/∂p · scale` (see the module
    /// documentation); empty without.
    pub sensitivities: Vec<Vec<Vec<f64>>>,
    /// What the integration cost.
    pub statistics: Statistics,
    /// The states at the rows asked for: (time, state).
    pub captured: Vec<(f64, Vec<f64>)>,
}

impl TraceModel {
    /// `design` built for a plain run, driven by `inputs`, reading `channels`; with a seeded
    /// copy per `(key, scale)` of `parameters` for the sensitivities.
    ///
    /// # Errors
    /// A design that does not build; a key no part reads as a parameter.
    pub fn new(
        design: &Design,
        inputs: TraceInputs,
        channels: &[Quantity],
        parameters: &[(String, f64)],
    ) -> Result<Self, EmaError> {
        let declared = design.build(&BuildOptions::default())?;
        Self::of_declared(&declared, inputs, channels, parameters)
    }

    /// As [`TraceModel::new`] for a built design.
    ///
    /// # Errors
    /// A key no part reads as a parameter.
    pub fn of_declared(
        declared: &DeclaredModel,
        inputs: TraceInputs,
        channels: &[Quantity],
        parameters: &[(String, f64)],
    ) -> Result<Self, EmaError> {
        let breakpoints = inputs.breakpoints().to_vec();
        let driven = DrivenModel::for_declared(declared, inputs);
        let seeded = parameters
            .chunks(TANGENT_LANES)
            .map(|chunk| {
                let model = declared.model.with_parameter_tangents(chunk)?;
                let seeded = DeclaredModel {
                    model,
                    ..declared.clone()
                };
                Ok(Evaluator::for_declared(&seeded))
            })
            .collect::<Result<Vec<_>, EmaError>>()?;
        let zero = DualLanes::from_re(0.0);
        let (n, m) = (declared.model.state_count(), declared.model.input_count());
        Ok(Self {
            driven,
            seeded,
            keys: parameters.len(),
            channels: channels.to_vec(),
            breakpoints,
            dual: RefCell::new((vec![zero; n], vec![zero; m], vec![zero; n])),
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.driven.model()
    }

    /// The evaluation path the run takes.
    pub fn evaluator(&self) -> &Evaluator {
        self.driven.evaluator()
    }

    /// The same model without sensitivities (a plain run).
    pub fn plain(&self) -> Self {
        Self {
            seeded: Vec::new(),
            keys: 0,
            ..self.clone()
        }
    }

    /// Runs over the rows of `trace` from rest at its first time by TR-BDF2 with the
    /// tolerances, step limits and budgets of `options`.
    ///
    /// # Errors
    /// The solver's failure (a budget, a step-size underflow, a non-finite state), naming
    /// when and where.
    pub fn run(&self, trace: &Trace, options: &SimulationOptions) -> Result<TraceRun, EmaError> {
        self.run_capturing(trace, options, &[])
    }

    /// As [`TraceModel::run`], keeping the states at the rows `capture` (ascending).
    ///
    /// # Errors
    /// As [`TraceModel::run`].
    pub fn run_capturing(
        &self,
        trace: &Trace,
        options: &SimulationOptions,
        capture: &[usize],
    ) -> Result<TraceRun, EmaError> {
        let times = trace.times();
        let (start, end) = trace.span();
        let n = self.dimension();
        let p = self.keys;
        let method = TrBdf2::new(TrBdf2Options {
            linear_solver: options.linear_solver,
            ..TrBdf2Options::from_adaptive(&options.adaptive_options())
        })?;
        let initial = vec![0.0; n];
        let mut stepper = method.start(
            self,
            Start {
                time: start,
                state: &initial,
                jump: false,
                end_time: end,
            },
        )?;
        let mut run = TraceRun {
            values: vec![Vec::with_capacity(times.len()); self.channels.len()],
            sensitivities: vec![vec![Vec::with_capacity(times.len()); self.channels.len()]; p],
            statistics: Statistics::default(),
            captured: Vec::new(),
        };
        let mut state = vec![0.0; n];
        let mut sensitivities = vec![0.0; p * n];
        let mut scratch = Scratch::new(self.model());
        self.sample(start, &state, &sensitivities, &mut scratch, &mut run);
        let mut row = 1;
        let mut breakpoints = self.breakpoints.iter().copied().peekable();
        let mut ignore = |_: f64, _: &[f64]| {};
        while stepper.time() < end {
            let (stop, jump) = match breakpoints.peek() {
                Some(&b) if b > stepper.time() => (b, true),
                _ => (end, false),
            };
            let reached = stepper.step(self, Stop { time: stop, jump }, &mut ignore)?;
            while row < times.len() && times[row] <= reached {
                stepper.interpolate(times[row], &mut state)?;
                if p > 0 {
                    stepper.interpolate_sensitivities(times[row], &mut sensitivities)?;
                }
                self.sample(times[row], &state, &sensitivities, &mut scratch, &mut run);
                if capture.contains(&row) {
                    run.captured.push((times[row], state.clone()));
                }
                row += 1;
            }
            if reached >= stop && jump {
                breakpoints.next();
                stepper.restart(self)?;
            }
        }
        run.statistics = stepper.statistics();
        Ok(run)
    }

    /// Appends every channel's value (and sensitivities) at `(time, state)` to `run`.
    fn sample(
        &self,
        time: f64,
        state: &[f64],
        sensitivities: &[f64],
        scratch: &mut Scratch,
        run: &mut TraceRun,
    ) {
        let n = state.len();
        let reads_signals = self
            .channels
            .iter()
            .any(|q| matches!(q, Quantity::Signal(_)));
        if reads_signals {
            self.driven
                .evaluate(time, state, &mut scratch.derivative, &mut scratch.signals);
        }
        for (values, &quantity) in run.values.iter_mut().zip(&self.channels) {
            let value = match quantity {
                Quantity::State(i) => state.get(i).copied().unwrap_or(f64::NAN),
                Quantity::Signal(i) => scratch.signals.get(i).copied().unwrap_or(f64::NAN),
                Quantity::Input(_) => f64::NAN,
            };
            values.push(value);
        }
        for (chunk, evaluator) in self.seeded.iter().enumerate() {
            let first = chunk * TANGENT_LANES;
            let count = (self.keys - first).min(TANGENT_LANES);
            if reads_signals {
                self.driven.at_time(time, |inputs| {
                    for (i, d) in scratch.dual_state.iter_mut().enumerate() {
                        let mut tangents = [0.0; TANGENT_LANES];
                        for (lane, t) in tangents.iter_mut().enumerate().take(count) {
                            *t = sensitivities[(first + lane) * n + i];
                        }
                        *d = lanes(state[i], tangents);
                    }
                    for (d, &u) in scratch.dual_inputs.iter_mut().zip(inputs) {
                        *d = DualLanes::from_re(u);
                    }
                    evaluator.evaluate_in(
                        &scratch.dual_state,
                        &scratch.dual_inputs,
                        &mut scratch.dual_derivative,
                        &mut scratch.dual_signals,
                    );
                });
            }
            for lane in 0..count {
                let j = first + lane;
                let s = &sensitivities[j * n..(j + 1) * n];
                for (values, &quantity) in run.sensitivities[j].iter_mut().zip(&self.channels) {
                    let value = match quantity {
                        Quantity::State(i) => s.get(i).copied().unwrap_or(f64::NAN),
                        Quantity::Signal(i) => scratch
                            .dual_signals
                            .get(i)
                            .map_or(f64::NAN, |d| tangents_of(d)[lane]),
                        Quantity::Input(_) => f64::NAN,
                    };
                    values.push(value);
                }
            }
        }
    }
}

/// The buffers of the samples' evaluations.
struct Scratch {
    derivative: Vec<f64>,
    signals: Vec<f64>,
    dual_state: Vec<DualLanes>,
    dual_inputs: Vec<DualLanes>,
    dual_derivative: Vec<DualLanes>,
    dual_signals: Vec<DualLanes>,
}

impl Scratch {
    fn new(model: &Model) -> Self {
        let zero = DualLanes::from_re(0.0);
        Self {
            derivative: vec![0.0; model.state_count()],
            signals: vec![0.0; model.signal_count()],
            dual_state: vec![zero; model.state_count()],
            dual_inputs: vec![zero; model.input_count()],
            dual_derivative: vec![zero; model.state_count()],
            dual_signals: vec![zero; model.signal_count()],
        }
    }
}

impl OdeSystem for TraceModel {
    fn dimension(&self) -> usize {
        self.driven.dimension()
    }

    fn state_name(&self, index: usize) -> &str {
        self.driven.state_name(index)
    }

    #[inline]
    fn rhs(&self, time: f64, state: &[f64], derivative: &mut [f64]) {
        self.driven.rhs(time, state, derivative)
    }

    fn jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.driven.jacobian(time, state, out)
    }

    fn stiffest_jacobian(&self, time: f64, state: &[f64], out: &mut [f64]) -> bool {
        self.driven.stiffest_jacobian(time, state, out)
    }

    fn switching_count(&self) -> usize {
        self.driven.switching_count()
    }

    fn switching(&self, time: f64, state: &[f64], out: &mut [f64]) {
        self.driven.switching(time, state, out)
    }

    fn switching_gradient(&self, time: f64, state: &[f64], index: usize, out: &mut [f64]) -> bool {
        self.driven.switching_gradient(time, state, index, out)
    }

    fn sensitivity_count(&self) -> usize {
        self.keys
    }

    fn sensitivity_rhs(
        &self,
        time: f64,
        state: &[f64],
        directions: &[f64],
        out: &mut [f64],
    ) -> bool {
        let n = state.len();
        if directions.len() != self.keys * n || out.len() != self.keys * n {
            return false;
        }
        let Ok(mut dual) = self.dual.try_borrow_mut() else {
            return false;
        };
        let (x, u, dx) = &mut *dual;
        if x.len() != n {
            return false;
        }
        // The inputs once for every parameter: they do not depend on the state.
        self.driven.at_time(time, |inputs| {
            for (d, &value) in u.iter_mut().zip(inputs) {
                *d = DualLanes::from_re(value);
            }
        });
        for (chunk, evaluator) in self.seeded.iter().enumerate() {
            let first = chunk * TANGENT_LANES;
            let count = (self.keys - first).min(TANGENT_LANES);
            for (i, d) in x.iter_mut().enumerate() {
                let mut tangents = [0.0; TANGENT_LANES];
                for (lane, t) in tangents.iter_mut().enumerate().take(count) {
                    *t = directions[(first + lane) * n + i];
                }
                *d = lanes(state[i], tangents);
            }
            evaluator.derivatives_in(x, u, dx);
            for (i, d) in dx.iter().enumerate() {
                let tangents = tangents_of(d);
                for (lane, &t) in tangents.iter().enumerate().take(count) {
                    out[(first + lane) * n + i] = t;
                }
            }
        }
        true
    }
}

//! What a mission watches while it runs: each chain's quantities, tallied sample by sample
//! into its metrics, its peaks and the faults' detection.

use super::report::FaultMetrics;
use crate::design::DeclaredChain;
use crate::evaluation::DrivenModel;
use crate::scenario::{MetricAccumulator, TraceSink};
use crate::stimulus::ModelInputs;
use ema_solver::integrate::Observer;
use ema_solver::model::{InputSignal, Model, Quantity};

/// The quantities of one chain a mission watches, by its handles.
pub(super) struct ChainWatch {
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
    pub(super) current_squared: Option<usize>,
}

impl ChainWatch {
    pub(super) fn of(chain: &DeclaredChain, model: &Model) -> Self {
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
pub(super) struct ChainTally {
    pub(super) watch: ChainWatch,
    pub(super) accumulator: MetricAccumulator,
    pub(super) faults: Option<FaultMetrics>,
    pub(super) previous_error: Option<(f64, f64)>,
    pub(super) peak_winding: f64,
    pub(super) peak_housing: f64,
    pub(super) final_winding: f64,
    pub(super) peak_current: f64,
}

pub(super) fn read(quantity: Quantity, state: &[f64], signals: &[f64]) -> f64 {
    match quantity {
        Quantity::State(i) => state.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Signal(i) => signals.get(i).copied().unwrap_or(f64::NAN),
        Quantity::Input(_) => f64::NAN,
    }
}

pub(super) struct MissionObserver<'a> {
    pub(super) system: DrivenModel<ModelInputs>,
    /// From this time on the samples are the next segment's (its inputs differ).
    pub(super) hidden_from: f64,
    pub(super) chains: Vec<ChainTally>,
    pub(super) trace: &'a mut dyn TraceSink,
    pub(super) onset: Option<f64>,
    pub(super) threshold: f64,
    pub(super) peak_power: f64,
    pub(super) peak_bus_power: f64,
    pub(super) peak_surface_power: f64,
    pub(super) inputs: Vec<f64>,
    pub(super) derivative: Vec<f64>,
    pub(super) signals: Vec<f64>,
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
pub(super) struct TallyObserver<'o, 'a>(pub(super) &'o mut MissionObserver<'a>);

impl Observer for TallyObserver<'_, '_> {
    fn observe(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, true);
    }

    fn observe_step(&mut self, time: f64, state: &[f64]) {
        self.0.sample(time, state, false);
    }
}

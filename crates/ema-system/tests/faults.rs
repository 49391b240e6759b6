//! Faults, heating and energy: the energy balance over a whole profile, the
//! jam's static force against the hand formula, and every fault at its exact onset.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::model::{Driven, Model};
use ema_system::command::Command;
use ema_system::faults::{Fault, FaultSchedule};
use ema_system::mission::{MissionOptions, mission_model, run_mission};
use ema_system::stimulus::{InputBindings, ModelInputs};
use ema_system::{
    BuildOptions, DeclaredModel, Design, EmaParameters, Metrics, Scenario, SimulationOptions,
    TraceSink,
};

fn schedule(faults: &[&str]) -> FaultSchedule {
    FaultSchedule::new(faults.iter().map(|f| Fault::parse(f).unwrap()).collect()).unwrap()
}

/// Over the whole 40 s profile, the electrical energy drawn equals every loss, the
/// aerodynamic work and the change of stored energy to 1e-6 of the energy drawn: each loss
/// comes from its part's own efforts, so a wrong or missing term would leave a residual of
/// the order of that term. The residual is then the integration error of the audit's
/// quadratures: at the default tolerance (1e-3) it sits near 1e-6 and moves with the stepping,
/// so the balance is checked at 1e-6.
/// A mission run of `scenario` with `faults` on the defaults, at the tolerances where the
/// audit's integration error is below the 1e-6 the balance is checked to.
fn audited_run(scenario: Scenario, faults: &FaultSchedule) -> ema_system::mission::MissionReport {
    run_mission(
        &EmaParameters::default(),
        scenario,
        None,
        faults,
        &SimulationOptions {
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            ..SimulationOptions::default()
        },
        &MissionOptions::default(),
        &mut ema_system::NoTrace,
    )
    .unwrap()
}

#[test]
fn energy_balances_over_the_profile() {
    let run = audited_run(Scenario::Profile, &FaultSchedule::none());
    let e = run.energy;
    assert!(e.drawn_j > 1e3, "{e:?}");
    assert!(
        e.relative_residual < 1e-6,
        "residual {:e} of {:e} J",
        e.residual_j,
        e.drawn_j
    );
    // Every term is dissipative or at least present: none is silently zero.
    for (name, value) in [
        ("copper", e.copper_j),
        ("viscous", e.viscous_j),
        ("gear", e.gear_j),
        ("friction", e.friction_j),
        ("contact", e.contact_j),
        ("structural", e.structural_damping_j),
    ] {
        assert!(value > 0.0, "{name} = {value}");
    }
    // Leaving out any term would break the balance: even the gear's is far above 1e-6.
    assert!(
        e.gear_j > 1e-4 * e.drawn_j && e.friction_j > 1e-4 * e.drawn_j,
        "{e:?}"
    );
    // The bus figures follow from the drive efficiency.
    assert!((e.bus_drawn_j * 0.95 - e.drawn_j).abs() < 1e-9 * e.drawn_j);
    assert!(run.thermal.unwrap().peak_winding_temperature_c > 20.0);
}

/// The balance also holds through a jam (the stop's work enters it) and a phase loss, at
/// tight tolerances (at the default ones the stiff stop's ringing leaves 1.5e-6).
#[test]
fn energy_balances_through_faults() {
    let run = audited_run(
        Scenario::Step,
        &schedule(&["jam@0.15", "winding.phase_loss@0.5"]),
    );
    let e = run.energy;
    assert!(e.jam_work_j > 0.0, "{e:?}");
    assert!(
        e.relative_residual < 1e-6,
        "residual {:e} of {:e} J",
        e.residual_j,
        e.drawn_j
    );
}

/// The reference model with `faults` and no audit (the equilibrium has no quadrature state).
fn faulted_declaration(parameters: &EmaParameters, faults: &FaultSchedule) -> DeclaredModel {
    Design::reference(parameters)
        .build(&BuildOptions {
            faults: faults.clone(),
            ..BuildOptions::default()
        })
        .unwrap()
}

/// The model of [`faulted_declaration`].
fn faulted_reference(parameters: &EmaParameters, faults: &FaultSchedule) -> Model {
    faulted_declaration(parameters, faults).model
}

/// Newton on the `free` states of `model` from `x` (the others held) for `iterations` steps
/// with the exact Jacobian; asserts the free derivatives vanish there and returns `f(x, u)`.
fn equilibrium(
    model: &Model,
    x: &mut [f64],
    u: &[f64],
    free: &[usize],
    iterations: usize,
) -> Vec<f64> {
    let n = x.len();
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * n];
    for _ in 0..iterations {
        model.derivatives(x, u, &mut f);
        assert!(model.state_jacobian_into(x, u, &mut jac));
        let a: Vec<Vec<f64>> = free
            .iter()
            .map(|&r| free.iter().map(|&c| jac[r * n + c]).collect())
            .collect();
        let b: Vec<f64> = free.iter().map(|&r| -f[r]).collect();
        for (&i, d) in free.iter().zip(solve(a, b)) {
            x[i] += d;
        }
    }
    model.derivatives(x, u, &mut f);
    let worst = free.iter().map(|&i| f[i].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "not at equilibrium: |f| = {worst:e}");
    f
}

/// Solves `A·x = b` by Gaussian elimination with partial pivoting.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            let (upper, lower) = a.split_at_mut(row);
            for (target, source) in lower[0][col..].iter_mut().zip(&upper[col][col..]) {
                *target -= f * source;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x
}

/// A 20 mm step commanded into a jam at 0.05 s saturates the current at I_max; at the
/// equilibrium (found by Newton from the simulated state, on the exact Jacobian) the contact
/// and anchorage carry the stall thrust (2π/l)·N·Kt·I_max through the gear's standstill
/// factor: the hand formula η·N·(2π/l)·Kt·I_max times 2/(1 + η²).
#[test]
fn jam_static_force_is_the_hand_formula() {
    let p = EmaParameters::default();
    let faults = schedule(&["jam@0.05"]);
    let declared = faulted_declaration(&p, &faults);
    let model = declared.model.clone();
    let command = Command::Step {
        time: 0.1,
        amplitude: 0.02,
    };
    let inputs = ModelInputs::new(&declared, command, &InputBindings::standard()).unwrap();
    let system = Driven::new(&model, inputs);
    let n = model.state_count();
    let initial = vec![0.0; n];
    let mut last = initial.clone();
    let solution = DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-7,
        absolute_tolerance: 1e-10,
        max_step: 1e-3,
        ..AdaptiveOptions::default()
    })
    .unwrap()
    .solve(
        &system,
        &Problem {
            start_time: 0.0,
            end_time: 0.5,
            initial_state: &initial,
            breakpoints: &[0.05, 0.1],
        },
        &Sampling::Uniform { interval: 0.5 },
        &mut |_t: f64, x: &[f64]| last.copy_from_slice(x),
    )
    .unwrap();
    let mut x = solution.final_state.clone();
    let index = |name: &str| model.state_index(name).unwrap();
    let current = index("motor_current");
    assert!(
        (x[current] - p.controller.current_limit).abs() < 1.0,
        "i = {}",
        x[current]
    );

    // States whose derivative is identically zero once the jam holds (the hold, the unused
    // speed integrator and force filter) stay where the run left them.
    let fixed = [
        index("jam_hold_position"),
        index("speed_integrator"),
        index("filtered_force"),
    ];
    let free: Vec<usize> = (0..n).filter(|i| !fixed.contains(i)).collect();
    let u = {
        let mut u = vec![0.0; model.input_count()];
        system.inputs_at(1.0, &mut u);
        u
    };
    let mut f = equilibrium(&model, &mut x, &u, &free, 60);
    assert!((x[current] - p.controller.current_limit).abs() < 1e-9);
    assert!(x[index("motor_speed")].abs() < 1e-9);

    let mut signals = vec![0.0; model.signal_count()];
    model.evaluate(&x, &u, &mut f, &mut signals);
    let signal = |name: &str| match model.quantity(name).unwrap() {
        ema_solver::model::Quantity::Signal(i) => signals[i],
        other => panic!("{name}: {other:?}"),
    };
    let eta = p.gear.efficiency;
    let stall = std::f64::consts::TAU / p.prsm.lead
        * p.gear.ratio
        * p.motor.torque_constant
        * p.controller.current_limit;
    let exact = stall * 2.0 * eta / (1.0 + eta * eta);
    let hand = eta * stall;
    let contact = signal("contact_force");
    assert!(
        (contact - exact).abs() < 1e-9 * exact,
        "{contact} vs {exact}"
    );
    // At exact standstill the regularised gear's factor is the mean (1/η + η)/2 of its two
    // directions, so the force stands 2/(1 + η²) − 1 = 2.0 % above the hand formula, which
    // takes the driving efficiency η (the lower edge of the band [η, 1/η]·stall in which a
    // real gear holds at standstill).
    assert!(
        (contact / hand - 2.0 / (1.0 + eta * eta)).abs() < 1e-9,
        "{contact} vs {hand}"
    );
    assert!(contact > hand && contact < stall / eta);
    // The reaction goes to the airframe through the housing and the anchorage; the jam's stop
    // holds the nut against it (less what the surface's air load pulls on the rod).
    assert!((signal("anchorage_force").abs() - exact).abs() < 1e-6 * exact);
    let jam = signal("jam_force");
    let transmission = signal("transmission_force");
    assert!(
        (jam + transmission - contact).abs() < 1e-6 * exact,
        "{jam} {transmission}"
    );
}

/// A sample: its time and every signal.
type Sample = (f64, Vec<f64>);

/// Records every sample's time, inputs and signals.
struct Recorder {
    names: Vec<String>,
    rows: Vec<Sample>,
}

impl TraceSink for Recorder {
    fn begin(&mut self, model: &Model) {
        self.names = model.signal_names().to_vec();
    }
    fn record(&mut self, time: f64, _state: &[f64], _inputs: &[f64], signals: &[f64]) {
        self.rows.push((time, signals.to_vec()));
    }
}

impl Recorder {
    fn column(&self, name: &str) -> usize {
        self.names.iter().position(|n| n == name).unwrap()
    }
    /// The samples just before and at `onset`.
    fn around(&self, onset: f64) -> (&Sample, &Sample) {
        let k = self
            .rows
            .iter()
            .position(|(t, _)| *t >= onset - 1e-12)
            .unwrap();
        assert!(
            (self.rows[k].0 - onset).abs() < 1e-9,
            "no sample at the onset"
        );
        (&self.rows[k - 1], &self.rows[k])
    }
}

fn record(faults: &[&str]) -> Recorder {
    let mut recorder = Recorder {
        names: Vec::new(),
        rows: Vec::new(),
    };
    run_mission(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &schedule(faults),
        &SimulationOptions::default(),
        &MissionOptions::default(),
        &mut recorder,
    )
    .unwrap();
    recorder
}

/// The first sample at the onset already shows each fault; the one before does not.
#[test]
fn every_fault_acts_from_its_exact_onset() {
    let bias = 2e-4;
    let r = record(&[&format!("position_sensor.bias={bias}@0.6")]);
    let (m, x) = (r.column("measured_position"), r.column("motor_position"));
    let (before, at) = r.around(0.6);
    assert_eq!(before.1[m], before.1[x]);
    assert!((at.1[m] - at.1[x] - bias).abs() < 1e-15);

    let r = record(&["position_sensor.drift=0.01@0.6"]);
    let (m, x) = (r.column("measured_position"), r.column("motor_position"));
    let (before, at) = r.around(0.6);
    assert_eq!(before.1[m], before.1[x]);
    // At the onset the drift has not yet moved; a millisecond on it has moved 10 µm.
    assert!((at.1[m] - at.1[x]).abs() < 1e-15);
    let later = r.rows.iter().find(|(t, _)| *t >= 0.601 - 1e-12).unwrap();
    assert!((later.1[m] - later.1[x] - 0.01 * (later.0 - 0.6)).abs() < 1e-12);

    let r = record(&["position_sensor.frozen@1.2"]);
    let (m, x) = (r.column("measured_position"), r.column("motor_position"));
    let (before, at) = r.around(1.2);
    assert_eq!(before.1[m], before.1[x]);
    // From the onset the reading holds: every later sample equals the one at the onset to the
    // bit, while the motor moves on.
    let held = at.1[m];
    let after: Vec<_> = r.rows.iter().filter(|(t, _)| *t >= 1.2).collect();
    assert!(after.iter().all(|(_, s)| s[m] == held));
    assert!(after.iter().any(|(_, s)| (s[x] - held).abs() > 1e-9));

    let r = record(&["winding.phase_loss@0.3"]);
    let k = r.column("winding_constant_factor");
    let (before, at) = r.around(0.3);
    assert_eq!(before.1[k], 1.0);
    assert!((at.1[k] - 2.0 / 3.0).abs() < 1e-15);
}

/// A frozen sensor opens the loop: the surface runs from its command, and the tracking error
/// grows until it is detected at a threshold reached before the run ends.
#[test]
fn a_frozen_sensor_is_detected_by_the_tracking_error() {
    let run = run_mission(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &schedule(&["position_sensor.frozen@0.12"]),
        &SimulationOptions::default(),
        &MissionOptions {
            detection_threshold: 2e-4,
            ..MissionOptions::default()
        },
        &mut ema_system::NoTrace,
    )
    .unwrap();
    let f = run.faults.unwrap();
    let detected = f.detection_time_s.unwrap();
    assert!(detected > 0.0 && detected < 1.88, "{detected}");
    assert!(f.surface_excursion_m > 2e-4, "{f:?}");
    assert!(matches!(run.metrics, Metrics::Step(_)));
}

/// The faultless mission model is the spec's 14 states plus the thermal network's two and the
/// audit's; a model with no fault and thermal off adds nothing to the chain.
#[test]
fn faults_add_parts_only_when_declared() {
    let p = EmaParameters::default();
    let plain = faulted_reference(&p, &FaultSchedule::none());
    let reference = ema_system::reference_model(&p).unwrap().0;
    assert_eq!(plain.state_names(), reference.state_names());
    assert_eq!(plain.signal_names(), reference.signal_names());
    let model = mission_model(&p, &schedule(&["jam@1"])).unwrap().model;
    assert!(model.quantity("jam_hold_position").is_ok());
    assert!(model.quantity("winding_temperature").is_err());
}

/// A derated drive clamps the current demand at the reduced limit from the onset, a sagging
/// bus the voltage; before it, the step's demand goes beyond both.
#[test]
fn derating_and_sag_clamp_from_their_onset() {
    let r = record(&["current_limit.derating=0.25@0.1", "bus_voltage.sag=0.1@0.3"]);
    let (demand, voltage) = (r.column("current_demand"), r.column("voltage"));
    let peak = |from: f64, to: f64, column: usize| {
        r.rows
            .iter()
            .filter(|(t, _)| *t >= from - 1e-12 && *t < to)
            .map(|(_, s)| s[column].abs())
            .fold(0.0, f64::max)
    };
    assert!(peak(0.1, 2.0, demand) <= 0.25 * 70.0 + 1e-12);
    assert!(
        peak(0.1, 0.3, demand) > 0.2 * 70.0,
        "the derated limit is reached"
    );
    assert!(peak(0.3, 2.0, voltage) <= 0.1 * 250.0 + 1e-12);
    assert!(
        peak(0.1, 0.3, voltage) > 0.1 * 250.0,
        "the voltage goes beyond the sag before it"
    );
    let (_, at) = r.around(0.1);
    assert!(at.1[demand].abs() <= 17.5 + 1e-12);
}

/// Records every sample's time and state, and the signals of `names`.
struct StateRecorder {
    names: Vec<String>,
    signal_names: Vec<String>,
    rows: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl TraceSink for StateRecorder {
    fn begin(&mut self, model: &Model) {
        self.names = model.state_names().to_vec();
        self.signal_names = model.signal_names().to_vec();
    }
    fn record(&mut self, time: f64, state: &[f64], _inputs: &[f64], signals: &[f64]) {
        self.rows.push((time, state.to_vec(), signals.to_vec()));
    }
}

impl StateRecorder {
    fn new() -> Self {
        Self {
            names: Vec::new(),
            signal_names: Vec::new(),
            rows: Vec::new(),
        }
    }
    fn state(&self, name: &str) -> usize {
        self.names.iter().position(|n| n == name).unwrap()
    }
    fn signal(&self, name: &str) -> usize {
        self.signal_names.iter().position(|n| n == name).unwrap()
    }
    fn at(&self, time: f64) -> &(f64, Vec<f64>, Vec<f64>) {
        self.rows
            .iter()
            .find(|(t, _, _)| (*t - time).abs() < 1e-9)
            .unwrap()
    }
}

fn tight() -> SimulationOptions {
    SimulationOptions {
        method: ema_system::Method::Adaptive,
        relative_tolerance: 1e-9,
        absolute_tolerance: 1e-12,
        ..SimulationOptions::default()
    }
}

fn no_heating() -> MissionOptions {
    MissionOptions {
        thermal: false,
        ..MissionOptions::default()
    }
}

/// A gust of constant force F from its onset is a step of the external force: the same run as
/// one whose `load.external_force` is 0 up to the onset and F from it on (two solves, the
/// second from the first's end state, with the parameter instead of the gust), to the solver's
/// tolerance. A gust applied with the wrong sign, size or time would differ by the whole
/// deflection it causes.
#[test]
fn a_constant_gust_is_a_step_of_the_external_force() {
    let (onset, force) = (0.6, 3000.0);
    let p = EmaParameters::default();
    let gust = ema_system::gust::Gust::new(vec![0.0, 1.0], vec![force, force]).unwrap();
    let faults = FaultSchedule::none().with_gust(gust, onset).unwrap();
    assert_eq!(faults.onsets(), [onset], "the force jumps at the onset");
    let mut recorder = StateRecorder::new();
    run_mission(
        &p,
        Scenario::Step,
        None,
        &faults,
        &tight(),
        &no_heating(),
        &mut recorder,
    )
    .unwrap();

    // The same physics with the parameter: rest to the onset, then F from it on.
    let command = Command::Step {
        time: 0.1,
        amplitude: 1e-3,
    };
    let solver = DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-9,
        absolute_tolerance: 1e-12,
        max_step: 1e-3,
        ..AdaptiveOptions::default()
    })
    .unwrap();
    let mut loaded = p;
    loaded.load.external_force = force;
    let mut state = vec![0.0; 0];
    let mut samples: Vec<(f64, Vec<f64>)> = Vec::new();
    for (parameters, start, end) in [(p, 0.0, onset), (loaded, onset, 2.0)] {
        let declared = mission_model(&parameters, &FaultSchedule::none()).unwrap();
        let model = &declared.model;
        let inputs =
            ModelInputs::new(&declared, command.clone(), &InputBindings::standard()).unwrap();
        let system = Driven::new(model, inputs);
        if state.is_empty() {
            state = vec![0.0; model.state_count()];
        }
        let times: Vec<f64> = [0.3, 0.65, 1.0, 2.0]
            .into_iter()
            .filter(|t| *t > start && *t <= end)
            .collect();
        let solution = solver
            .solve(
                &system,
                &Problem {
                    start_time: start,
                    end_time: end,
                    initial_state: &state,
                    breakpoints: &[0.1],
                },
                &Sampling::Times(times),
                &mut |t: f64, x: &[f64]| samples.push((t, x.to_vec())),
            )
            .unwrap();
        state = solution.final_state;
    }
    let surface = recorder.state("surface_position");
    let rod = recorder.state("rod_position");
    let (_, before, _) = recorder.at(0.3);
    let (_, after, _) = recorder.at(2.0);
    // The gust moves the surface by far more than the tolerance below.
    let moved = (after[surface] - 1e-3).abs();
    assert!(moved > 1e-5, "{moved}");
    for (time, expected) in &samples {
        let (_, x, _) = recorder.at(*time);
        for index in [surface, rod] {
            assert!(
                (x[index] - expected[index]).abs() < 1e-6 * moved.max(1e-3),
                "t = {time}: {} vs {}",
                x[index],
                expected[index]
            );
        }
    }
    assert!(before[surface] < 1.2e-3);
}

/// A gust ramped to F and held: at the static equilibrium (Newton on the exact Jacobian from
/// the simulated state) the surface carries F through the transmission besides its air load,
/// `Ft = k_aero·xs + F`, and the rod sits back from the screw's kinematic position by the
/// series compliance of the anchorage, the thread contact and the nut–rod connection plus half
/// the clearance: `xr − r·θm = −Ft·(1/Ka + 1/kc + 1/Knr) − b/2`, and the surface by the
/// transmission's too: `xs − xr = −Ft/Kt`.
#[test]
fn a_ramp_gust_deflects_the_rod_by_the_chain_compliance() {
    let p = EmaParameters::default();
    let force = 5000.0;
    let gust = ema_system::gust::Gust::new(vec![0.0, 0.5], vec![0.0, force]).unwrap();
    let faults = FaultSchedule::none().with_gust(gust, 0.2).unwrap();
    assert!(faults.onsets().is_empty(), "a ramp from zero has no jump");
    let declared = faulted_declaration(&p, &faults);
    let model = declared.model.clone();
    let command = Command::Step {
        time: 0.1,
        amplitude: 1e-3,
    };
    let inputs = ModelInputs::new(&declared, command, &InputBindings::standard()).unwrap();
    let system = Driven::new(&model, inputs);
    let n = model.state_count();
    let initial = vec![0.0; n];
    let solution = DormandPrince::new(AdaptiveOptions {
        relative_tolerance: 1e-7,
        absolute_tolerance: 1e-10,
        max_step: 1e-3,
        ..AdaptiveOptions::default()
    })
    .unwrap()
    .solve(
        &system,
        &Problem {
            start_time: 0.0,
            end_time: 1.5,
            initial_state: &initial,
            breakpoints: &[0.1],
        },
        &Sampling::Uniform { interval: 1.5 },
        &mut |_t: f64, _x: &[f64]| {},
    )
    .unwrap();
    let mut x = solution.final_state.clone();
    let index = |name: &str| model.state_index(name).unwrap();
    let fixed = [index("speed_integrator"), index("filtered_force")];
    let free: Vec<usize> = (0..n).filter(|i| !fixed.contains(i)).collect();
    let mut u = vec![0.0; model.input_count()];
    system.inputs_at(1.5, &mut u);
    let mut f = equilibrium(&model, &mut x, &u, &free, 40);

    let mut signals = vec![0.0; model.signal_count()];
    model.evaluate(&x, &u, &mut f, &mut signals);
    let ft = match model.quantity("transmission_force").unwrap() {
        ema_solver::model::Quantity::Signal(i) => signals[i],
        other => panic!("{other:?}"),
    };
    let s = &p.structure;
    let (xs, xr) = (x[index("surface_position")], x[index("rod_position")]);
    let screw = x[index("motor_angle")] * p.travel_per_motor_radian();
    assert!(
        (ft - (s.aero_stiffness * xs + force)).abs() < 1e-9 * force,
        "{ft} vs {}",
        s.aero_stiffness * xs + force
    );
    let compliance =
        1.0 / s.anchorage_stiffness + 1.0 / p.prsm.contact_stiffness + 1.0 / s.nut_rod_stiffness;
    let rod_deflection = -ft * compliance - 0.5 * p.prsm.clearance;
    assert!(
        ((xr - screw) - rod_deflection).abs() < 1e-9 * rod_deflection.abs(),
        "{} vs {rod_deflection}",
        xr - screw
    );
    assert!(((xs - xr) + ft / s.transmission_stiffness).abs() < 1e-12);
    // The deflection is the load's, not the clearance's.
    assert!(ft * compliance > 10.0 * p.prsm.clearance);
}

fn force_feedback() -> EmaParameters {
    let mut p = EmaParameters::default();
    p.controller.force_feedback = true;
    p
}

/// A force sensor frozen at 0.6 s: before the onset the reading is the transmission force; at
/// the onset sample it is that sample's transmission force to the bit (the driver samples it
/// there), and from then on it stays that value to the bit while the force moves on. The
/// force loop holds what it last read: the filter `zf' = ωf·(held − zf)` relaxes to the held
/// reading as `held + (zf(t0) − held)·exp(−ωf·(t − t0))`.
#[test]
fn a_frozen_force_sensor_holds_its_reading_from_the_exact_onset() {
    let p = force_feedback();
    let onset = 0.6;
    let mut r = StateRecorder::new();
    run_mission(
        &p,
        Scenario::Step,
        None,
        &schedule(&["force_sensor.frozen@0.6"]),
        &tight(),
        &no_heating(),
        &mut r,
    )
    .unwrap();
    let (measured, true_force) = (r.signal("measured_force"), r.signal("transmission_force"));
    let filtered = r.state("filtered_force");
    let k = r.rows.iter().position(|(t, _, _)| *t >= onset).unwrap();
    assert_eq!(r.rows[k].0, onset);
    assert!(
        r.rows[..k]
            .iter()
            .all(|(_, _, s)| s[measured] == s[true_force])
    );
    let (_, at_state, at) = &r.rows[k];
    let held = at[measured];
    assert_eq!(held, at[true_force], "sampled at the onset itself");
    assert_ne!(held, r.rows[k - 1].2[true_force]);
    assert!(r.rows[k..].iter().all(|(_, _, s)| s[measured] == held));
    let spread = r.rows[k..]
        .iter()
        .map(|(_, _, s)| (s[true_force] - held).abs())
        .fold(0.0, f64::max);
    assert!(spread > 10.0, "the true force moves on: {spread} N");
    let omega = p.controller.force_filter_angular_frequency();
    let z0 = at_state[filtered];
    assert!((z0 - held).abs() > 1.0, "the filter lags the reading");
    for (t, x, _) in &r.rows[k..] {
        let expected = held + (z0 - held) * (-omega * (t - onset)).exp();
        assert!(
            (x[filtered] - expected).abs() < 1e-6 * (z0 - held).abs(),
            "t = {t}: {} vs {expected}",
            x[filtered]
        );
    }
}

/// A frozen force sensor at the start holds the reading at rest (zero), and the run with it
/// equals the run without force feedback: the loop then adds a constant zero.
#[test]
fn a_force_sensor_frozen_from_the_start_is_no_force_feedback() {
    let run = |p: &EmaParameters, faults: &[&str]| {
        let mut r = StateRecorder::new();
        run_mission(
            p,
            Scenario::Step,
            None,
            &schedule(faults),
            &tight(),
            &no_heating(),
            &mut r,
        )
        .unwrap();
        r
    };
    let frozen = run(&force_feedback(), &["force_sensor.frozen@0"]);
    let healthy = run(&EmaParameters::default(), &[]);
    let rod = frozen.state("rod_position");
    let (_, a, _) = frozen.at(1.0);
    let (_, b, _) = healthy.at(1.0);
    assert!((a[rod] - b[rod]).abs() < 1e-9, "{} vs {}", a[rod], b[rod]);
    let feedback = run(&force_feedback(), &[]);
    let (_, c, _) = feedback.at(1.0);
    assert!(
        (c[rod] - b[rod]).abs() > 1e-7,
        "force feedback changes the run"
    );
}

/// The jam, the force sensor's bias and a gust that starts with a jump also act from the first
/// sample at their onset, and not at the one before: the stop's force is `c_j·vn` at the
/// onset itself (the hold has just taken the nut's position), the force reading is off by
/// the bias, and the surface carries the gust's first value besides its air load.
#[test]
fn jam_force_bias_and_gust_act_from_their_exact_onset() {
    let p = force_feedback();
    let run = |faults: &FaultSchedule| {
        let mut r = StateRecorder::new();
        run_mission(
            &p,
            Scenario::Step,
            None,
            faults,
            &SimulationOptions::default(),
            &no_heating(),
            &mut r,
        )
        .unwrap();
        r
    };
    let split = |r: &StateRecorder, onset: f64| {
        let k = r.rows.iter().position(|(t, _, _)| *t >= onset).unwrap();
        // The grid's time k·Δt may sit an ulp after the onset.
        assert!((r.rows[k].0 - onset).abs() < 1e-12, "a sample at the onset");
        k
    };

    let r = run(&schedule(&["jam@0.15"]));
    let (jam, nut) = (r.signal("jam_force"), r.state("nut_velocity"));
    let k = split(&r, 0.15);
    assert!(r.rows[..k].iter().all(|(_, _, s)| s[jam] == 0.0));
    let (_, x, s) = &r.rows[k];
    let expected = p.prsm.contact_damping * x[nut];
    assert!(
        expected.abs() > 1.0,
        "the nut moves at the onset: {expected} N"
    );
    assert!(
        (s[jam] - expected).abs() < 1e-9 * expected.abs(),
        "{} vs {expected}",
        s[jam]
    );

    let bias = 250.0;
    let r = run(&schedule(&[&format!("force_sensor.bias={bias}@0.4")]));
    let (measured, force) = (r.signal("measured_force"), r.signal("transmission_force"));
    let k = split(&r, 0.4);
    assert!(r.rows[..k].iter().all(|(_, _, s)| s[measured] == s[force]));
    assert!(
        r.rows[k..]
            .iter()
            .all(|(_, _, s)| (s[measured] - s[force] - bias).abs() < 1e-9)
    );

    let gust = ema_system::gust::Gust::new(vec![0.0, 0.1], vec![500.0, 0.0]).unwrap();
    let r = run(&FaultSchedule::none().with_gust(gust, 0.7).unwrap());
    let (aero, surface) = (r.signal("aero_force"), r.state("surface_position"));
    let k = split(&r, 0.7);
    let external =
        |(_, x, s): &(f64, Vec<f64>, Vec<f64>)| s[aero] - p.structure.aero_stiffness * x[surface];
    assert!(r.rows[..k].iter().all(|row| external(row).abs() < 1e-9));
    assert!((external(&r.rows[k]) - 500.0).abs() < 1e-9);
    let later = r.rows.iter().find(|(t, _, _)| *t >= 0.75 - 1e-12).unwrap();
    assert!(
        (external(later) - 250.0).abs() < 1e-6,
        "{}",
        external(later)
    );
}

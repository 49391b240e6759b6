//! Faults, heating and energy (issue 13, item 5): the energy balance over a whole profile, the
//! jam's static force against the hand formula, and every fault at its exact onset.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_solver::integrate::{AdaptiveOptions, DormandPrince, Integrator, Problem, Sampling};
use ema_solver::model::{Driven, Model, ModelBuilder};
use ema_structure::{AerodynamicConnections, AerodynamicLoad};
use ema_system::command::Command;
use ema_system::faults::{Fault, FaultSchedule};
use ema_system::mission::{MissionInputs, MissionOptions, mission_model, run_mission};
use ema_system::{
    ChainConnections, DriveChain, EmaParameters, Metrics, Scenario, SimulationOptions, TraceSink,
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
#[test]
fn energy_balances_over_the_profile() {
    let run = run_mission(
        &EmaParameters::default(),
        Scenario::Profile,
        None,
        &FaultSchedule::none(),
        &SimulationOptions {
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            ..SimulationOptions::default()
        },
        &MissionOptions::default(),
        &mut ema_system::NoTrace,
    )
    .unwrap();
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
    let run = run_mission(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &schedule(&["jam@0.15", "winding.phase_loss@0.5"]),
        &SimulationOptions {
            relative_tolerance: 1e-6,
            absolute_tolerance: 1e-9,
            ..SimulationOptions::default()
        },
        &MissionOptions::default(),
        &mut ema_system::NoTrace,
    )
    .unwrap();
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
fn faulted_reference(parameters: &EmaParameters, faults: &FaultSchedule) -> Model {
    let mut m = ModelBuilder::new();
    let position_command = m.input("position_command");
    let command_rate = m.input("command_rate");
    let external_force = m.input("external_force");
    let chain = m
        .add(
            "",
            DriveChain::new(parameters).with_faults(faults.clone()),
            ChainConnections {
                position_command,
                command_rate,
                surface: None,
            },
        )
        .unwrap();
    m.add(
        "aero",
        AerodynamicLoad::new(parameters.structure.aero_stiffness).unwrap(),
        AerodynamicConnections {
            surface: chain.surface,
            external_force,
            constant_external_force: 0.0,
        },
    )
    .unwrap();
    m.build().unwrap()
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
    let model = faulted_reference(&p, &faults);
    let command = Command::Step {
        time: 0.1,
        amplitude: 0.02,
    };
    let inputs = MissionInputs::new(&model, command, faults.clone());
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
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * n];
    for _ in 0..60 {
        model.derivatives(&x, &u, &mut f);
        assert!(model.state_jacobian_into(&x, &u, &mut jac));
        let a: Vec<Vec<f64>> = free
            .iter()
            .map(|&r| free.iter().map(|&c| jac[r * n + c]).collect())
            .collect();
        let b: Vec<f64> = free.iter().map(|&r| -f[r]).collect();
        let dx = solve(a, b);
        for (&i, d) in free.iter().zip(&dx) {
            x[i] += d;
        }
    }
    model.derivatives(&x, &u, &mut f);
    let worst = free.iter().map(|&i| f[i].abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "not at equilibrium: |f| = {worst:e}");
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
    // From the onset the reading holds: every later sample equals the one at the onset, while
    // the motor moves on.
    let held = at.1[m];
    let after: Vec<_> = r.rows.iter().filter(|(t, _)| *t >= 1.2).collect();
    assert!(
        after
            .iter()
            .all(|(_, s)| (s[m] - held).abs() < 1e-12 * held.abs())
    );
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
    let (model, _, _) = mission_model(&p, &schedule(&["jam@1"])).unwrap();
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

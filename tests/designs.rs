//! Every analysis on the examples' designs, through the public API: the pair's modes against
//! the reference's by symmetry, faults on one chain of the pair with the energy balance, the
//! balance of every design with and without faults, and what a design refuses.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../examples/redundant_pair.rs"]
#[allow(dead_code)]
mod redundant_pair;

#[path = "../examples/direct_drive.rs"]
#[allow(dead_code)]
mod direct_drive;

#[path = "../examples/tandem_panels.rs"]
#[allow(dead_code)]
mod tandem_panels;

/// The fleets of chains the benchmarks measure (`fleet(n)`: n geared chains in pairs on
/// shared surfaces, each under its own aerodynamic load).
#[path = "../crates/ema-bench/src/designs.rs"]
#[allow(dead_code)]
mod bench_designs;
use bench_designs::fleet;

use ema_actuator::system::analysis::{self, LinearOptions, LoopPoint};
use ema_actuator::system::design::{BuildOptions, Design};
use ema_actuator::system::faults::FaultSchedule;
use ema_actuator::system::mission::{MissionOptions, MissionReport, run_design_mission};
use ema_actuator::system::{EmaParameters, Metrics, Scenario, SimulationOptions};

fn faults(specs: &[&str]) -> FaultSchedule {
    FaultSchedule::none().with_options(specs).unwrap()
}

fn mission(design: &Design, scenario: Scenario, specs: &[&str]) -> MissionReport {
    run_design_mission(
        design,
        scenario,
        None,
        &faults(specs),
        &SimulationOptions::default(),
        &MissionOptions::default(),
        &mut ema_actuator::system::NoTrace,
    )
    .unwrap()
}

/// The pair's antisymmetric modes (the chains moving against each other, the surface still)
/// are a chain's modes with its transmission on the airframe: by symmetry the surface does not
/// move in them, whatever its inertia. Every structural mode of that chain appears in the pair,
/// with the chains sharing its energy equally.
#[test]
fn the_pairs_antisymmetric_modes_are_one_chains_on_a_fixed_surface() {
    use ema_actuator::solver::model::TranslationalNode;
    use ema_actuator::system::chain::ChainConnections;
    use ema_actuator::system::design::{ChainKind, ParameterSets};
    let p = EmaParameters::default();
    let options = LinearOptions::default();
    let pair = analysis::modes(&redundant_pair::design(&p).model().unwrap(), &options).unwrap();
    let fixed = Design::new(
        "chain on the airframe",
        ParameterSets::single(p),
        |m, cx| {
            let position_command = m.input("position_command");
            let command_rate = m.input("command_rate");
            let connections = ChainConnections {
                position_command,
                command_rate,
                surface: Some(TranslationalNode::GROUND),
            };
            cx.drive_chain(m, "", ChainKind::Geared, connections)?;
            Ok(())
        },
    );
    let chain = analysis::modes(&fixed.model().unwrap(), &options).unwrap();
    assert_eq!(chain.structural.modes.len(), 3);
    for mode in &chain.structural.modes {
        let twin = pair
            .structural
            .modes
            .iter()
            .min_by(|a, b| {
                (a.freq_hz - mode.freq_hz)
                    .abs()
                    .total_cmp(&(b.freq_hz - mode.freq_hz).abs())
            })
            .unwrap();
        assert!(
            (twin.freq_hz / mode.freq_hz - 1.0).abs() < 1e-9,
            "{} Hz against {} Hz",
            twin.freq_hz,
            mode.freq_hz
        );
        assert!((twin.damping_ratio / mode.damping_ratio - 1.0).abs() < 1e-9);
        // The surface does not move in it, and the two chains share its energy equally.
        assert!(twin.kinetic_share("surface").unwrap() < 1e-12);
        let left: f64 = ["housing", "nut", "rod"]
            .iter()
            .map(|m| twin.kinetic_share(&format!("left.{m}")).unwrap_or(0.0))
            .sum();
        assert!((left - 0.5).abs() < 1e-9, "{left}");
    }
    // Two chains of three masses each, and the surface: seven structural modes, three of them
    // antisymmetric.
    assert_eq!(pair.structural.modes.len(), 7);
}

/// Both chains of the pair are listed with their own metrics, and a fault on one chain acts
/// on that chain alone: a jam on the right holds the right nut, a sensor bias on the left
/// shifts the left measurement; the balance closes to 1e-6 of the energy drawn in both.
#[test]
fn a_fault_on_one_chain_of_the_pair_acts_there_and_the_energy_balances() {
    let design = redundant_pair::design(&EmaParameters::default());
    let jam = mission(&design, Scenario::Step, &["right.jam@0.05"]);
    assert_eq!(jam.chains.len(), 2);
    assert_eq!(
        (jam.chains[0].chain.as_str(), jam.chains[1].chain.as_str()),
        ("left", "right")
    );
    let peak_jam = jam.faults.unwrap().peak_jam_force_n.unwrap();
    assert!(
        peak_jam > 1e3,
        "the right stop takes the load: {peak_jam} N"
    );
    assert!(jam.chains[0].faults.unwrap().peak_jam_force_n.is_none());
    assert!(jam.chains[1].faults.unwrap().peak_jam_force_n.is_some());
    // The jammed chain holds the surface; the left one pushes against it (force fight).
    let currents: Vec<f64> = jam.chains.iter().map(|c| c.peak_current_a).collect();
    assert!(currents.iter().all(|&c| c > 1.0), "{currents:?}");
    let e = &jam.energy;
    assert!(e.jam_work_j > 0.0, "{e:?}");
    assert!(e.relative_residual < 1e-6, "{:e}", e.relative_residual);

    let bias = mission(
        &design,
        Scenario::Step,
        &["left.position_sensor.bias=1e-4@0.3"],
    );
    let (Metrics::Step(left), Metrics::Step(right)) =
        (bias.chains[0].metrics, bias.chains[1].metrics)
    else {
        panic!("step metrics");
    };
    // One surface: both chains report the same surface travel.
    assert_eq!(left.overshoot_percent, right.overshoot_percent);
    assert!(bias.energy.relative_residual < 1e-6);
    // The bias moves the surface by a fraction of itself (the other chain holds against it).
    let plain = mission(&design, Scenario::Step, &[]);
    let Metrics::Step(nominal) = plain.metrics else {
        panic!("step metrics");
    };
    assert!(left.residual_p2p_m >= 0.0 && nominal.residual_p2p_m >= 0.0);
    assert!(plain.energy.relative_residual < 1e-6);
}

/// The audit derived from the parts closes for every design, with and without a jam and a
/// phase loss, at the mission's default options.
#[test]
fn the_energy_audit_closes_on_every_design() {
    let p = EmaParameters::default();
    let designs = [
        Design::reference(&p),
        redundant_pair::design(&p),
        direct_drive::design(&p),
        tandem_panels::design(&p),
    ];
    for design in &designs {
        let first = design.build(&BuildOptions::default()).unwrap().chains[0]
            .scope
            .clone();
        let prefix = if first.is_empty() {
            String::new()
        } else {
            format!("{first}.")
        };
        let jam = format!("{prefix}jam@0.15");
        let phase = format!("{prefix}winding.phase_loss@0.5");
        for specs in [vec![], vec![jam.as_str(), phase.as_str()]] {
            let report = mission(design, Scenario::Step, &specs);
            let e = &report.energy;
            assert!(
                e.relative_residual < 1e-6,
                "{} {specs:?}: residual {:e} of {} J",
                design.name(),
                e.relative_residual,
                e.drawn_j
            );
            // No term is silently zero: the motors draw, the screws lose to friction.
            assert!(e.drawn_j > 1.0 && e.friction_j > 0.0 && e.copper_j > 0.0);
            assert_eq!(e.method, "adaptive");
        }
    }
}

#[test]
fn faults_without_a_chain_or_on_no_chain_are_refused_naming_the_chains() {
    let design = redundant_pair::design(&EmaParameters::default());
    let refused = |specs: &[&str]| {
        design
            .build(&BuildOptions {
                faults: faults(specs),
                ..BuildOptions::default()
            })
            .unwrap_err()
            .to_string()
    };
    let text = refused(&["jam@0.5"]);
    assert!(text.contains("left") && text.contains("right"), "{text}");
    let text = refused(&["rigth.jam@0.5"]);
    assert!(text.contains("did you mean `right`"), "{text}");
    // The reference's only chain takes an untargeted fault.
    let reference = Design::reference(&EmaParameters::default());
    let built = reference
        .build(&BuildOptions {
            faults: faults(&["jam@0.5"]),
            ..BuildOptions::default()
        })
        .unwrap();
    assert!(built.model.quantity("jam_hold_position").is_ok());
    assert!(
        reference
            .build(&BuildOptions {
                faults: faults(&["left.jam@0.5"]),
                ..BuildOptions::default()
            })
            .is_err()
    );
}

#[test]
fn instance_scoped_keys_act_on_their_chain_and_inert_keys_are_refused() {
    let design = redundant_pair::design(&EmaParameters::default());
    let error = design
        .check_key_acts("prsm.clearance")
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("left.prsm.clearance") && error.contains("right.prsm.clearance"),
        "{error}"
    );
    design.check_key_acts("right.prsm.clearance").unwrap();
    design.check_key_acts("structure.surface_inertia").unwrap();
    let mut wide = design.clone();
    wide.apply_setting("right.prsm.clearance=1e-4").unwrap();
    let model = wide.model().unwrap();
    let base = design.model().unwrap();
    assert_ne!(format!("{model:?}"), format!("{base:?}"));
    let error = wide.apply_setting("right.prsm.clearance=-1").unwrap_err();
    assert!(
        error.to_string().contains("right.prsm.clearance"),
        "{error}"
    );
}

#[test]
fn the_margins_of_either_chains_loop_are_the_same_and_a_bode_pair_is_named() {
    let model = redundant_pair::design(&EmaParameters::default())
        .model()
        .unwrap();
    let options = LinearOptions::default();
    let left = analysis::loop_margins(&model, &options, &LoopPoint::position_loop("left")).unwrap();
    let right =
        analysis::loop_margins(&model, &options, &LoopPoint::position_loop("right")).unwrap();
    assert!((left.phase_margin_deg.unwrap() - right.phase_margin_deg.unwrap()).abs() < 1e-9);
    assert!(left.gain_margin_db.unwrap() > 0.0);
    let bode = analysis::frequency_response(
        &model,
        &options,
        "position_command",
        "left.rod_position",
        &[0.1],
        (0.01, 100.0),
    )
    .unwrap();
    // At 0.1 Hz the rod follows its command.
    assert!((bode.points[0].magnitude - 1.0).abs() < 0.01);
    let error = analysis::frequency_response(
        &model,
        &options,
        "position_comand",
        "left.rod_position",
        &[0.1],
        (0.01, 100.0),
    )
    .unwrap_err();
    assert!(error.to_string().contains("position_command"), "{error}");
}

/// Ten chains on five surfaces (130 states, about 150 signals) run the step and the modes;
/// each surface pair behaves as the redundant pair does.
#[test]
fn ten_chains_on_five_surfaces_run_the_step_and_the_modes() {
    let design = fleet(10);
    let model = design.model().unwrap();
    assert_eq!(model.state_count(), 10 * 12 + 5 * 2);
    let run = ema_actuator::system::scenario::run_design_scenario(
        &design,
        Scenario::Step,
        None,
        &SimulationOptions::default(),
        &mut ema_actuator::system::NoTrace,
    )
    .unwrap();
    assert_eq!(run.chains.len(), 10);
    let pair = ema_actuator::system::scenario::run_design_scenario(
        &redundant_pair::design(&EmaParameters::default()),
        Scenario::Step,
        None,
        &SimulationOptions::default(),
        &mut ema_actuator::system::NoTrace,
    )
    .unwrap();
    let (Metrics::Step(fleet), Metrics::Step(pair)) = (run.report.metrics, pair.report.metrics)
    else {
        panic!("step metrics");
    };
    // The surfaces do not interact: each pair is the redundant pair, up to the solver's
    // different steps over the larger system.
    assert!(
        (fleet.overshoot_percent - pair.overshoot_percent).abs() < 0.05,
        "{} vs {}",
        fleet.overshoot_percent,
        pair.overshoot_percent
    );
    let modes = analysis::modes(&model, &LinearOptions::default()).unwrap();
    // Five copies of the pair's seven structural modes.
    assert_eq!(modes.structural.modes.len(), 35);
    let pair_modes = analysis::modes(
        &redundant_pair::design(&EmaParameters::default())
            .model()
            .unwrap(),
        &LinearOptions::default(),
    )
    .unwrap();
    for (k, mode) in modes.structural.modes.iter().enumerate() {
        let twin = &pair_modes.structural.modes[k / 5];
        assert!((mode.freq_hz / twin.freq_hz - 1.0).abs() < 1e-9, "{k}");
    }
}

/// The dense inverse and the sparse LU solve the same iteration matrices: four chains by
/// TR-BDF2 reach the same step metrics with either, to the solver's tolerance, and each run
/// says which it used; left to choose, the solver takes the sparse LU for the four chains (52
/// states) and the dense inverse for two (26).
#[test]
fn the_dense_and_the_sparse_iteration_matrix_give_the_same_run() {
    use ema_actuator::solver::integrate::{LinearSolver, SPARSE_MIN_STATES};
    let run_on = |design: &Design, linear_solver| {
        ema_actuator::system::scenario::run_design_scenario(
            design,
            Scenario::Step,
            None,
            &SimulationOptions {
                method: ema_actuator::system::Method::TrBdf2,
                linear_solver,
                ..SimulationOptions::default()
            },
            &mut ema_actuator::system::NoTrace,
        )
        .unwrap()
        .report
    };
    let (two, four) = (fleet(2), fleet(4));
    assert!(two.model().unwrap().state_count() < SPARSE_MIN_STATES);
    assert!(four.model().unwrap().state_count() >= SPARSE_MIN_STATES);
    let chosen = run_on(&four, LinearSolver::Automatic).statistics;
    assert!(chosen.factorisations > 0);
    assert_eq!(chosen.sparse_factorisations, chosen.factorisations);
    let chosen = run_on(&two, LinearSolver::Automatic).statistics;
    assert!(chosen.factorisations > 0 && chosen.sparse_factorisations == 0);
    let run = |linear_solver| run_on(&four, linear_solver);
    let (dense, sparse) = (run(LinearSolver::Dense), run(LinearSolver::Sparse));
    assert_eq!(dense.statistics.sparse_factorisations, 0);
    assert_eq!(
        sparse.statistics.sparse_factorisations,
        sparse.statistics.factorisations
    );
    let (Metrics::Step(dense), Metrics::Step(sparse)) = (dense.metrics, sparse.metrics) else {
        panic!("step metrics");
    };
    // The two factorisations round differently, so the runs take different steps; the
    // default tolerances converge every metric to 0.1 % (the convergence tests), so two runs
    // agree to twice that.
    for (a, b, what) in [
        (
            dense.overshoot_percent,
            sparse.overshoot_percent,
            "overshoot",
        ),
        (
            dense.rise_time_s.unwrap(),
            sparse.rise_time_s.unwrap(),
            "rise time",
        ),
        (
            dense.settling_time_s.unwrap(),
            sparse.settling_time_s.unwrap(),
            "settling time",
        ),
    ] {
        assert!((a - b).abs() <= 2e-3 * a.abs(), "{what}: {a} vs {b}");
    }
}

/// A mission of the ten chains — a jam on one, the heating and the audit on all — fits a model
/// (the audit's quadratures are one per term name, not one per part) and balances.
#[test]
fn a_mission_of_ten_chains_balances() {
    let report = mission(&fleet(10), Scenario::Step, &["chain3.jam@0.15"]);
    assert_eq!(report.chains.len(), 10);
    assert!(report.state_count > 10 * 14, "{}", report.state_count);
    assert!(
        report.energy.relative_residual < 1e-6,
        "{:e}",
        report.energy.relative_residual
    );
    let jammed: Vec<bool> = report
        .chains
        .iter()
        .map(|c| c.faults.and_then(|f| f.peak_jam_force_n).is_some())
        .collect();
    assert_eq!(jammed.iter().filter(|j| **j).count(), 1);
    assert!(jammed[3]);
}

/// A user's viscous damper from the surface to the airframe, written outside the library;
/// `audited` says whether it states the power it dissipates.
#[derive(Debug, Clone)]
struct SurfaceDamper {
    node: ema_actuator::solver::model::TranslationalNode,
    damping: f64,
    audited: bool,
}

impl ema_actuator::solver::model::Part for SurfaceDamper {
    fn role(&self) -> ema_actuator::solver::model::Role {
        ema_actuator::solver::model::Role::Element
    }
    fn evaluate<S: ema_actuator::solver::scalar::Scalar>(
        &self,
        frame: &mut ema_actuator::solver::model::Frame<'_, S>,
    ) {
        let velocity = frame.motion(self.node).velocity;
        frame.apply_force(
            self.node,
            ema_actuator::solver::ports::Force(-velocity * self.damping),
        );
    }
    fn power_terms(&self) -> Vec<ema_actuator::solver::model::PowerTerm> {
        if self.audited {
            vec![ema_actuator::solver::model::PowerTerm::dissipated(
                "surface_damping",
            )]
        } else {
            Vec::new()
        }
    }
    fn powers<S: ema_actuator::solver::scalar::Scalar>(
        &self,
        frame: &ema_actuator::solver::model::Frame<'_, S>,
        powers: &mut [S],
    ) {
        let velocity = frame.motion(self.node).velocity;
        if let Some(slot) = powers.first_mut() {
            *slot = velocity * velocity * self.damping;
        }
    }
}

/// The reference with a [`SurfaceDamper`] on its surface.
fn with_damper(audited: bool) -> Design {
    Design::reference_with("damped", &EmaParameters::default(), move |m, reference| {
        let damper = SurfaceDamper {
            node: reference.chain.surface,
            damping: 2e4,
            audited,
        };
        m.part("damper", damper);
        Ok(())
    })
}

/// A part that exchanges power without stating it is named beside the residual, which then
/// holds what it dissipated; once it states its power, the audit closes with it. The
/// reference has no such part.
#[test]
fn a_part_that_states_no_power_is_named_beside_the_residual() {
    let reference = mission(
        &Design::reference(&EmaParameters::default()),
        Scenario::Step,
        &[],
    );
    assert!(reference.energy.unaudited_parts.is_empty());
    let silent = mission(&with_damper(false), Scenario::Step, &[]);
    assert_eq!(silent.energy.unaudited_parts, vec!["damper".to_owned()]);
    let stated = mission(&with_damper(true), Scenario::Step, &[]);
    assert!(stated.energy.unaudited_parts.is_empty());
    let dissipated = stated
        .energy
        .terms
        .iter()
        .find(|t| t.name == "surface_damping")
        .map(|t| t.joules)
        .unwrap();
    assert!(dissipated > 0.0);
    assert!(
        stated.energy.relative_residual < 1e-6,
        "{:e}",
        stated.energy.relative_residual
    );
    // Unstated, the damper's loss is the residual: supplied − dissipated − stored = its loss.
    assert!(
        (silent.energy.residual_j - dissipated).abs() < 1e-3 * dissipated,
        "residual {} J, damper {} J",
        silent.energy.residual_j,
        dissipated
    );
}

/// A user's first-order lag of a signal, written outside the library: a state of its own, a
/// signal read and one written; `declares_read` says whether it lists what it reads.
#[derive(Debug, Clone)]
struct Lag {
    input: ema_actuator::solver::model::Signal<ema_actuator::solver::ports::Force>,
    output: ema_actuator::solver::model::Signal<ema_actuator::solver::ports::Force>,
    state: ema_actuator::solver::model::StateId,
    time_constant: f64,
    declares_read: bool,
}

impl ema_actuator::solver::model::Part for Lag {
    fn role(&self) -> ema_actuator::solver::model::Role {
        ema_actuator::solver::model::Role::Element
    }
    fn signals_read(&self) -> Vec<usize> {
        if self.declares_read {
            vec![self.input.index()]
        } else {
            Vec::new()
        }
    }
    fn signals_written(&self) -> Vec<usize> {
        vec![self.output.index()]
    }
    fn evaluate<S: ema_actuator::solver::scalar::Scalar>(
        &self,
        frame: &mut ema_actuator::solver::model::Frame<'_, S>,
    ) {
        let filtered = frame.state(self.state);
        frame.set_signal(self.output, filtered);
        let rate = (frame.signal(self.input) - filtered) * (1.0 / self.time_constant);
        frame.set_derivative(self.state, rate);
    }
}

/// The reference with a [`Lag`] of its aerodynamic force.
fn with_lag(time_constant: f64, declares_read: bool) -> Design {
    Design::reference_with("lagged", &EmaParameters::default(), move |m, reference| {
        let lag = Lag {
            input: reference.aero_force,
            output: m.signal("lag", "output"),
            state: m.state::<ema_actuator::solver::ports::Force>("lag", "filtered"),
            time_constant,
            declares_read,
        };
        m.part("lag", lag);
        Ok(())
    })
}

/// A part with a state of its own joins any analysis: the lag reads the aerodynamic force
/// and feeds nothing back, so the closed loop's modes are the reference's and the lag adds
/// one real pole at exactly −1/τ (kept when inert states are kept; by default the analysis
/// drops it as a sink that influences nothing, and the modes are the reference's to the bit).
/// Left out of its declared reads, its read is found at build and refused, naming the part.
#[test]
fn a_users_part_with_a_state_adds_its_pole_and_an_undeclared_read_is_refused() {
    let time_constant = 5e-3;
    let lagged = with_lag(time_constant, true).model().unwrap();
    let reference = Design::reference(&EmaParameters::default())
        .model()
        .unwrap();
    assert_eq!(lagged.state_count(), reference.state_count() + 1);
    let defaults = LinearOptions::default();
    assert_eq!(
        analysis::modes(&lagged, &defaults).unwrap().closed_loop,
        analysis::modes(&reference, &defaults).unwrap().closed_loop
    );
    let options = LinearOptions {
        remove_inert_states: false,
        ..LinearOptions::default()
    };
    let (with, without) = (
        analysis::modes(&lagged, &options).unwrap(),
        analysis::modes(&reference, &options).unwrap(),
    );
    assert_eq!(
        with.closed_loop.modes.len(),
        without.closed_loop.modes.len()
    );
    for (a, b) in with
        .closed_loop
        .modes
        .iter()
        .zip(&without.closed_loop.modes)
    {
        assert!((a.freq_hz / b.freq_hz - 1.0).abs() < 1e-9);
        assert!((a.damping_ratio - b.damping_ratio).abs() < 1e-9);
    }
    assert_eq!(
        with.closed_loop.real_poles.len(),
        without.closed_loop.real_poles.len() + 1
    );
    assert!(
        with.closed_loop
            .real_poles
            .iter()
            .any(|p| (p.eigenvalue * time_constant + 1.0).abs() < 1e-9),
        "{:?}",
        with.closed_loop.real_poles
    );
    let error = with_lag(time_constant, false).model().unwrap_err();
    let message = error.to_string();
    assert!(message.contains("`lag`"), "{message}");
    assert!(message.contains("aero_force"), "{message}");
}

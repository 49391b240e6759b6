//! The redundant pair of `examples/redundant_pair.rs`, built through the public API only (as an
//! outside crate would), checked against hand formulas and symmetry.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../examples/redundant_pair.rs"]
#[allow(dead_code)]
mod redundant_pair;

use ema_actuator::solver::integrate::{DormandPrince, Integrator, Problem, Sampling};
use ema_actuator::solver::linear::modal_analysis;
use ema_actuator::solver::model::{Driven, Simplifications};
use ema_actuator::system::linear::{LinearOptions, modes};
use ema_actuator::system::{EmaParameters, SimulationOptions};

/// The chain's static stiffness from its command to the surface: the position loop's
/// compliance r/(Kt·Kv·Kp) in series with the anchorage, contact, nut–rod and transmission.
fn chain_stiffness(p: &EmaParameters) -> f64 {
    let s = &p.structure;
    let r = p.travel_per_motor_radian();
    let loop_compliance =
        r / (p.motor.torque_constant * p.controller.speed_kp * p.controller.position_gain);
    let structure = 1.0 / s.anchorage_stiffness
        + 1.0 / p.prsm.contact_stiffness
        + 1.0 / s.nut_rod_stiffness
        + 1.0 / s.transmission_stiffness;
    1.0 / (loop_compliance + structure)
}

#[test]
fn names_layout_and_a_misspelt_name() {
    let pair = redundant_pair::design(&EmaParameters::default())
        .model()
        .unwrap();
    assert_eq!(pair.state_count(), 2 + 2 * 12);
    assert_eq!(
        &pair.state_names()[..2],
        ["surface_position", "surface_velocity"]
    );
    assert_eq!(pair.state_names()[2], "left.motor_current");
    assert_eq!(pair.state_names()[14], "right.motor_current");
    let err = pair.quantity("left.rod_positon").unwrap_err().to_string();
    assert!(err.contains("left.rod_position"), "{err}");
}

#[test]
fn a_bad_parameter_names_the_chain() {
    let mut p = EmaParameters::default();
    p.prsm.lead = -2e-3;
    let err = redundant_pair::design(&p).model().unwrap_err().to_string();
    assert!(err.contains("left.prsm.lead"), "{err}");
}

#[test]
fn the_surface_mode_stiffens_as_two_chains_in_parallel() {
    let p = EmaParameters::default();
    let single = modes(&p, &LinearOptions::default())
        .unwrap()
        .structural
        .modes[0]
        .freq_hz;
    let pair = redundant_pair::design(&p).model().unwrap();
    let linear = pair
        .simplified(&Simplifications::ALL)
        .linearise(
            &vec![0.0; pair.state_count()],
            &[0.0; 3],
            &["surface_position"],
        )
        .unwrap()
        .model;
    let structural = linear.restrict_states(&pair.structural_states()).unwrap();
    let analysis = modal_analysis(&structural, &pair.energy_terms(&structural)).unwrap();
    // On the 2000 kg surface the chains' own masses barely count: the surface rides on the
    // aerodynamic spring plus one (single) or two (pair) structural chains in parallel.
    let s = &p.structure;
    let chain = 1.0
        / (1.0 / s.anchorage_stiffness
            + 1.0 / p.prsm.contact_stiffness
            + 1.0 / s.nut_rod_stiffness
            + 1.0 / s.transmission_stiffness);
    let expected = ((2.0 * chain + s.aero_stiffness) / (chain + s.aero_stiffness)).sqrt();
    let ratio = analysis.modes[0].freq_hz / single;
    assert!(
        (ratio / expected - 1.0).abs() < 0.01,
        "{ratio} vs {expected}"
    );
    assert!(analysis.modes[0].kinetic_share("surface").unwrap() > 0.99);
}

#[test]
fn the_steady_force_fight_is_half_the_chain_stiffness_times_the_offset() {
    let p = EmaParameters::default();
    let figures = redundant_pair::figures(&p).unwrap();
    // Each chain holds its target through stiffness K; the surface sits between them, and
    // half the difference of the two forces is K·b/2 whatever the aerodynamic stiffness.
    let expected = 0.5 * chain_stiffness(&p) * redundant_pair::SENSOR_OFFSET;
    assert!(
        (figures.force_fight_n / expected - 1.0).abs() < 1e-6,
        "{} vs {expected}",
        figures.force_fight_n
    );
    // The nonlinear chains push against each other through their clearances: each contact
    // takes up its half-gap before it carries force, so the two lose b_clearance of the offset
    // between them and the fight is K·(b − b_clearance)/2. Friction (8 % of the load torque
    // through c, plus Coulomb and Stribeck) holds the motors back as they creep towards it
    // through the regularisation band, so with it the hold sits a little below.
    let nonlinear = 0.5 * chain_stiffness(&p) * (redundant_pair::SENSOR_OFFSET - p.prsm.clearance);
    assert!(figures.force_fight_simulated_n < nonlinear);
    assert!(figures.force_fight_simulated_n > 0.9 * nonlinear);

    // Without friction and with an ideal gear the hold is that formula, but for what the
    // lightly damped ringing leaves in the one-second average.
    let mut ideal = p;
    for setting in [
        "prsm.coulomb_torque=0",
        "prsm.stribeck_torque=0",
        "prsm.load_friction_d=0",
        "prsm.load_friction_c=0",
        "gear.efficiency=1",
    ] {
        ideal.apply_setting(setting).unwrap();
    }
    let ideal_figures = redundant_pair::figures(&ideal).unwrap();
    assert!(
        (ideal_figures.force_fight_simulated_n / nonlinear - 1.0).abs() < 0.02,
        "{} vs {nonlinear}",
        ideal_figures.force_fight_simulated_n
    );
    // The nominal pair's step: one surface, two chains, the same overshoot class as one chain.
    assert!(figures.summary.step_overshoot_percent > 0.0);
}

#[test]
fn identical_chains_move_identically_to_the_bit() {
    let pair = redundant_pair::design(&EmaParameters::default())
        .model()
        .unwrap();
    let system = Driven::new(&pair, |t: f64, u: &mut [f64]| {
        u.copy_from_slice(&[if t >= 0.1 { 1e-3 } else { 0.0 }, 0.0, 0.0]);
    });
    let left = pair.state_index("left.rod_position").unwrap();
    let right = pair.state_index("right.rod_position").unwrap();
    let initial = vec![0.0; pair.state_count()];
    let problem = Problem {
        start_time: 0.0,
        end_time: 0.5,
        initial_state: &initial,
        breakpoints: &[0.1],
    };
    let solver = DormandPrince::new(SimulationOptions::default().adaptive_options()).unwrap();
    let mut samples = 0;
    solver
        .solve(
            &system,
            &problem,
            &Sampling::Uniform { interval: 1e-3 },
            &mut |_t: f64, x: &[f64]| {
                assert_eq!(x[left].to_bits(), x[right].to_bits());
                samples += 1;
            },
        )
        .unwrap();
    assert_eq!(samples, 501);
}

#[path = "../examples/tandem_panels.rs"]
#[allow(dead_code)]
mod tandem_panels;

#[test]
fn split_panels_share_the_pairs_symmetric_mode() {
    // Two panels of half the surface each, half the aerodynamic stiffness each, one chain
    // each: in the symmetric mode the strut between them is not strained, so its frequency
    // and damping are the pair's on the whole surface.
    let p = EmaParameters::default();
    let first_mode = |model: &ema_actuator::solver::model::Model, output: &str| {
        let linear = model
            .simplified(&Simplifications::ALL)
            .linearise(&vec![0.0; model.state_count()], &[0.0; 3], &[output])
            .unwrap()
            .model;
        let structural = linear.restrict_states(&model.structural_states()).unwrap();
        let analysis = modal_analysis(&structural, &model.energy_terms(&structural)).unwrap();
        (analysis.modes[0].freq_hz, analysis.modes[0].damping_ratio)
    };
    let pair = first_mode(
        &redundant_pair::design(&p).model().unwrap(),
        "surface_position",
    );
    let tandem = first_mode(
        &tandem_panels::design(&p).model().unwrap(),
        "inboard_panel_position",
    );
    assert!(
        (tandem.0 / pair.0 - 1.0).abs() < 1e-9,
        "{tandem:?} vs {pair:?}"
    );
    assert!(
        (tandem.1 / pair.1 - 1.0).abs() < 1e-9,
        "{tandem:?} vs {pair:?}"
    );
}

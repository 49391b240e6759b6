//! Every figure docs/linear-analysis.md states of the model: the friction slope the
//! simplifications remove, the series formula against the eigenvalue, the `ema modes` block,
//! the margins and the bandwidth, the LVDT's unstable surface mode, and what its Tests section
//! quotes. Each is read from the page and checked at its printed precision (see
//! `doc_figures`); the linear step's figures are `linear_model.rs`'s.
#![allow(clippy::unwrap_used, clippy::panic)]

mod doc_figures;

use doc_figures::{Doc, Printed, figures_in};
use ema_solver::linear::{Mode, log_space};
use ema_system::EmaParameters;
use ema_system::linear::{
    LinearOptions, ModesReport, frequency_response, modes, position_loop_margins,
};
use std::sync::OnceLock;

fn doc() -> &'static Doc {
    static DOC: OnceLock<Doc> = OnceLock::new();
    DOC.get_or_init(|| Doc::read("linear-analysis.md"))
}

fn with(settings: &[&str]) -> EmaParameters {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    p
}

fn report(parameters: &EmaParameters) -> ModesReport {
    modes(parameters, &LinearOptions::default()).unwrap()
}

/// `√(Keq/m)/2π` of springs in series carrying the mass `mass`.
fn series_hz(stiffnesses: &[f64], mass: f64) -> f64 {
    let keq = 1.0 / stiffnesses.iter().map(|k| 1.0 / k).sum::<f64>();
    (keq / mass).sqrt() / std::f64::consts::TAU
}

#[test]
fn the_friction_slope_the_linear_model_removes() {
    let p = EmaParameters::default().prsm;
    doc().check(
        "their slope at rest is `(Tc + Ts)/ε` = 8 N·m·s/rad",
        &[(p.coulomb_torque + p.stribeck_torque) / p.sign_regularization_speed],
    );
}

#[test]
fn the_series_formula_and_the_eigenvalue() {
    let soft = with(&[
        "structure.anchorage_stiffness=1e7",
        "structure.transmission_stiffness=1e7",
        "structure.aero_stiffness=0",
    ]);
    let s = soft.structure;
    let soft_report = report(&soft);
    let formula = soft_report.series_formula_hz;
    let eigenvalue = soft_report.structural.modes[0].freq_hz;
    let with_contact = series_hz(
        &[
            s.anchorage_stiffness,
            s.transmission_stiffness,
            s.nut_rod_stiffness,
            soft.prsm.contact_stiffness,
        ],
        s.surface_mass(),
    );
    let d = doc();
    d.check(
        "With K_Z1 = K_Z2 = 1e7 N/m, K_Z3 = 1e8 N/m and ms = 2000 kg this is **7.77 Hz**.",
        &[
            s.anchorage_stiffness,
            s.nut_rod_stiffness,
            s.surface_mass(),
            formula,
        ],
    );
    assert_eq!(s.anchorage_stiffness, s.transmission_stiffness);
    d.check(
        "(and `structure.aero_stiffness = 0`) is **7.58 Hz**, 2.45 % lower",
        &[
            s.aero_stiffness,
            eigenvalue,
            (1.0 - eigenvalue / formula) * 100.0,
        ],
    );
    d.check(
        "the contact stiffness kc = 1e8 N/m in series (which alone brings the formula to 7.59 Hz)",
        &[soft.prsm.contact_stiffness, with_contact],
    );
    let p = EmaParameters::default();
    let default = report(&p);
    assert_eq!(
        p.structure.anchorage_stiffness,
        p.structure.transmission_stiffness
    );
    d.check(
        "With the default stiffnesses (1.4e7 N/m) the formula gives 9.10 Hz and the eigenvalue \
         8.88 Hz; the aerodynamic stiffness (1e5 N/m) adds a little in parallel.",
        &[
            p.structure.anchorage_stiffness,
            default.series_formula_hz,
            default.structural.modes[0].freq_hz,
            p.structure.aero_stiffness,
        ],
    );
}

/// The lines of the `ema modes` block under `heading`, up to the next line that is not a mode.
fn block_lines(heading: &str) -> Vec<String> {
    doc()
        .text()
        .lines()
        .skip_while(|l| l.trim() != heading)
        .skip(1)
        .filter(|l| !l.trim_start().starts_with("f_n"))
        .take_while(|l| l.contains("motion:"))
        .map(str::to_owned)
        .collect()
}

/// A line of the block against `mode`: f_n, ζ, f_d, and every share it names.
fn check_mode_line(line: &str, mode: &Mode) {
    let (numbers, lives) = line.split_once("motion:").unwrap();
    let numbers = figures_in(numbers);
    numbers[0].check(line, mode.freq_hz);
    numbers[1].check(line, mode.damping_ratio);
    numbers[2].check(line, mode.damped_freq_hz);
    let (motion, springs) = lives.split_once("| springs:").unwrap();
    for part in motion.split(',').chain(springs.split(',')) {
        let part = part.trim();
        if part == "..." {
            continue;
        }
        let (name, share) = part.rsplit_once(' ').unwrap();
        let share = Printed::parse(share.trim_end_matches('%')).unwrap();
        let value = mode
            .participation
            .iter()
            .find(|(p, _)| p == name)
            .map(|(_, v)| *v)
            .unwrap_or_else(|| panic!("no part `{name}` in the mode"));
        share.check(&format!("{line}: {name}"), value * 100.0);
    }
}

#[test]
fn the_modes_block_is_what_the_defaults_give() {
    let r = report(&EmaParameters::default());
    let structural = block_lines("structural modes (motor shaft clamped)");
    assert_eq!(structural.len(), 4, "{structural:?}");
    for (line, mode) in structural.iter().zip(&r.structural.modes) {
        check_mode_line(line, mode);
    }
    let closed = block_lines("closed-loop modes");
    assert_eq!(closed.len(), 1, "{closed:?}");
    check_mode_line(&closed[0], &r.closed_loop.modes[0]);
    let first = &r.structural.modes[0];
    let p = EmaParameters::default();
    let rr = p.travel_per_motor_radian().powi(2);
    let d = doc();
    d.check(
        "The ~8.9 Hz mode is the surface swinging on the anchorage and transmission springs (43 % \
         + 43 % of the strain energy) — the article's resonance. Its structural damping is only \
         ζ = 0.0034; with motor-resolver feedback the controller adds almost nothing (ζ = 0.0077), \
         because the motor reflects `Jm/r² ≈ 1.1e5 kg` through the screw and behaves as a nearly \
         fixed base for the 2000 kg surface.",
        &[
            first.freq_hz,
            first.strain_share("anchorage").unwrap() * 100.0,
            first.strain_share("transmission").unwrap() * 100.0,
            first.damping_ratio,
            r.closed_loop.modes[0].damping_ratio,
            p.motor.rotor_inertia / rr,
            p.structure.surface_mass(),
        ],
    );
}

#[test]
fn the_margins_and_the_bandwidth_with_the_resolver() {
    let p = EmaParameters::default();
    let m = position_loop_margins(&p, &LinearOptions::default()).unwrap();
    let bode = frequency_response(
        &p,
        &LinearOptions::default(),
        "position_command",
        "rod_position",
        &log_space(0.1, 100.0, 50).unwrap(),
        (0.1, 100.0),
    )
    .unwrap();
    let ideal = p.controller.position_gain * p.travel_per_motor_radian() / std::f64::consts::TAU;
    doc().check(
        "Position loop with the motor resolver: gain margin 45.2 dB (at 74.9 Hz), phase margin \
         83.9° at a 1.78 Hz crossover (the ideal `Kp·r/2π` = 2.18 Hz, lowered by the speed loop's \
         lag); closed-loop −3 dB bandwidth of position command → rod position: 2.15 Hz.",
        &[
            m.gain_margin_db.unwrap(),
            m.phase_crossover_hz.unwrap(),
            m.phase_margin_deg.unwrap(),
            m.crossover_hz.unwrap(),
            ideal,
            -3.0,
            bode.bandwidth_hz.unwrap(),
        ],
    );
}

#[test]
fn with_the_lvdt_the_surface_mode_is_unstable() {
    let lvdt = with(&["controller.position_sensor=lvdt"]);
    let r = report(&lvdt);
    let surface = &r.closed_loop.modes[0];
    let crossings = ema_system::analysis::open_loop_crossings(
        &ema_system::reference_model(&lvdt).unwrap().0,
        &LinearOptions::default(),
        &ema_system::analysis::LoopPoint::position_loop(""),
    )
    .unwrap();
    let gain_margin = crossings.gain_margin_db.unwrap();
    let d = doc();
    d.check(
        "negative: ζ = **−0.0035** at 8.86 Hz, gain margin **−3.1 dB** at 8.86 Hz (`ema margins`).",
        &[
            surface.damping_ratio,
            surface.freq_hz,
            gain_margin,
            crossings.phase_crossover_hz.unwrap(),
        ],
    );
    // The structural mode clamps the motor: the sensor does not enter it.
    let resolver = report(&EmaParameters::default());
    assert_eq!(
        r.structural.modes[0].freq_hz,
        resolver.structural.modes[0].freq_hz
    );
    d.check(
        "at Kp = 1.43e5 rad/(s·m) is unstable; the nonlinear simulation would show a growing 8.9 \
         Hz oscillation",
        &[lvdt.controller.position_gain, surface.freq_hz],
    );
    d.check(
        "to lower the position gain by more than 3 dB",
        &[-gain_margin],
    );
    assert!(-gain_margin > 3.0);
}

#[test]
fn the_tests_section_quotes_the_soft_structure_and_the_bandwidth() {
    let soft = with(&[
        "structure.anchorage_stiffness=1e7",
        "structure.transmission_stiffness=1e7",
        "structure.aero_stiffness=0",
    ]);
    let r = report(&soft);
    let first = &r.structural.modes[0];
    let difference = (1.0 - first.freq_hz / r.series_formula_hz) * 100.0;
    doc().check(
        "the soft structure's first mode within 3 % of the series formula (2.45 %) and 100 % \
         surface motion",
        &[
            3.0,
            difference,
            first.kinetic_share("surface").unwrap() * 100.0,
        ],
    );
    assert!(difference < 3.0);
}

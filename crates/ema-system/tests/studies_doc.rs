//! Every figure of docs/studies.md's studies, as the page prints it: the pinned table, the
//! claims, the clearance, stiffness, friction and profile tables, the modes and margins, and
//! the figures the prose quotes. Each test reads its phrase or table from the page and checks
//! each printed figure at its printed precision (see `doc_figures`), so a change of the
//! physics, or of the page, fails here.
//!
//! The studies run once, as `ema report` runs them (`run_studies` at the default options);
//! the figures over a run's time series come from runs of the same options with a trace.
#![allow(clippy::unwrap_used, clippy::panic)]

mod doc_figures;

use doc_figures::{Doc, Printed, Recorded, cell, figures_in, largest_after};
use ema_system::linear::{LinearOptions, modes, position_loop_margins};
use ema_system::studies::{Studies, StudyOptions, claims, run_studies};
use ema_system::{
    EmaParameters, Metrics, NoTrace, ProfileMetrics, Scenario, SimulationOptions, StepMetrics,
    run_scenario,
};
use std::sync::OnceLock;

fn doc() -> &'static Doc {
    static DOC: OnceLock<Doc> = OnceLock::new();
    DOC.get_or_init(|| Doc::read("studies.md"))
}

/// The studies of `ema report` on the defaults, run once for every test of this file.
fn studies() -> &'static Studies {
    static STUDIES: OnceLock<Studies> = OnceLock::new();
    STUDIES.get_or_init(|| {
        run_studies(
            &EmaParameters::default(),
            &StudyOptions::default(),
            &|_, _| {},
        )
        .unwrap()
    })
}

fn with(settings: &[&str]) -> EmaParameters {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    p
}

/// A run of `scenario` on `parameters` at the report's options, with every sample.
fn recorded(parameters: &EmaParameters, scenario: Scenario) -> (Metrics, Recorded) {
    let mut trace = Recorded::default();
    let run = run_scenario(
        parameters,
        scenario,
        None,
        &SimulationOptions::default(),
        &mut trace,
    )
    .unwrap();
    (run.metrics, trace)
}

fn profile_metrics(parameters: &EmaParameters) -> ProfileMetrics {
    let run = run_scenario(
        parameters,
        Scenario::Profile,
        None,
        &SimulationOptions::default(),
        &mut NoTrace,
    )
    .unwrap();
    match run.metrics {
        Metrics::Profile(m) => m,
        Metrics::Step(_) => unreachable!("the profile gives profile metrics"),
    }
}

fn step(studies: &Studies, clearance: f64) -> StepMetrics {
    studies
        .clearance
        .runs
        .iter()
        .find(|(b, _)| *b == clearance)
        .and_then(|(_, r)| r.step())
        .unwrap()
}

/// A cell's figure with the unit (or `mm`, `%`) after it.
fn cell_figure(text: &str) -> Printed {
    cell(text)
}

#[test]
fn the_pinned_results_table_holds_as_printed_and_to_its_tolerance() {
    // Its figures are at the converged Dormand–Prince options (headline.rs pins them too).
    let converged = SimulationOptions::dormand_prince();
    let run = |scenario| {
        run_scenario(
            &EmaParameters::default(),
            scenario,
            None,
            &converged,
            &mut NoTrace,
        )
        .unwrap()
        .metrics
    };
    let (Metrics::Step(step), Metrics::Profile(profile)) =
        (run(Scenario::Step), run(Scenario::Profile))
    else {
        panic!("step and profile metrics")
    };
    let report = modes(&EmaParameters::default(), &LinearOptions::default()).unwrap();
    let rows = doc().table("| result | as printed here | reference (full precision) | tolerance |");
    assert_eq!(rows.len(), 5, "{rows:?}");
    for row in rows {
        let value = match row[0].as_str() {
            "step overshoot" => step.overshoot_percent,
            "profile max error" => profile.max_error_m * 1e3,
            "profile peak current" => profile.peak_current_a,
            "first structural mode" => report.structural.modes[0].freq_hz,
            "first closed-loop mode" => report.closed_loop.modes[0].freq_hz,
            other => panic!("a pinned result the test does not know: {other}"),
        };
        // "28.6 A (28.58 A in docs/model.md)": every figure printed is the value's.
        for printed in figures_in(&row[1]) {
            printed.check(&row[0], value);
        }
        let reference = figures_in(&row[2])[0].value;
        let tolerance = figures_in(&row[3])[0].value;
        let relative = (value - reference).abs() / reference;
        assert!(
            relative <= tolerance,
            "{}: {value} is {relative:e} from the printed reference {reference}",
            row[0]
        );
        // The reference itself rounds to the figure printed beside it.
        figures_in(&row[1])[0].check(&row[0], reference);
    }
}

#[test]
fn the_report_runs_what_the_page_says() {
    let s = studies();
    let steps = s.clearance.runs.len() + s.stiffness.points.len();
    let profiles = 2 + s.friction.cutoff_sweep.len();
    // One `modes` per grid point, per sensor, and the soft structure's.
    let modal = s.stiffness.points.len() + s.sensors.len() + 1;
    let responses = 2 * s.sensors.len();
    doc().check(
        "20 step runs, 7 profile runs,\n19 modal analyses and 4 frequency responses",
        &[
            steps as f64,
            profiles as f64,
            modal as f64,
            responses as f64,
        ],
    );
}

#[test]
fn the_claims_table_is_the_claims_and_their_figures() {
    let s = studies();
    let list = claims(s);
    let rows = doc().table("| Claim of the article | Article | Our figure | Verdict |");
    assert_eq!(rows.len(), list.len(), "one row per claim");
    for (row, claim) in rows.iter().zip(&list) {
        let verdict = if claim.holds {
            "holds"
        } else {
            "does not hold"
        };
        assert!(
            row[3] == verdict || row[3].starts_with(&format!("{verdict} (")),
            "`{}`: the page says {} but the claim {}",
            row[0],
            row[3],
            verdict
        );
        if !matches!(claim.article.as_str(), "qualitative" | "—") {
            assert_eq!(row[1], claim.article, "{}", row[0]);
            // A numeric claim holds when our figure is within 25 % of the article's.
            let article = figures_in(&row[1])[0].value;
            let ours = figures_in(&row[2])[0].value;
            assert_eq!(
                claim.holds,
                (ours / article - 1.0).abs() <= 0.25,
                "{}",
                row[0]
            );
        }
    }
    let (soft, stiff) = (
        s.stiffness.at(1e7, 1e7).unwrap(),
        s.stiffness.at(5e8, 5e8).unwrap(),
    );
    let (anchorage, transmission) = (
        s.stiffness.at(5e8, 1e7).unwrap(),
        s.stiffness.at(1e7, 5e8).unwrap(),
    );
    let [first, last] = [step(s, 2e-6), step(s, 5e-5)];
    let off = s.friction.without.profile().unwrap();
    let on = s.friction.with_default_filter.profile().unwrap();
    let ff = s.profile.feedforward.profile().unwrap();
    let soft_mode = &s.soft_structure.structural.modes[0];
    let soft_formula = s.soft_structure.series_formula_hz;
    let d = doc();
    d.check(
        "overshoot 13.45 % → 15.93 %, residual p2p 225 µm → 283 µm (0.002 → 0.05 mm)",
        &[
            first.overshoot_percent,
            last.overshoot_percent,
            first.residual_p2p_m * 1e6,
            last.residual_p2p_m * 1e6,
            2e-6 * 1e3,
            5e-5 * 1e3,
        ],
    );
    let (a, b) = (soft.step.step().unwrap(), stiff.step.step().unwrap());
    d.check(
        "overshoot 16.16 % → 1.62 %, residual 283 µm → 17.6 µm",
        &[
            a.overshoot_percent,
            b.overshoot_percent,
            a.residual_p2p_m * 1e6,
            b.residual_p2p_m * 1e6,
        ],
    );
    let (a, t) = (
        anchorage.step.step().unwrap(),
        transmission.step.step().unwrap(),
    );
    d.check(
        "5e8/1e7: overshoot 9.10 %, residual 106 µm, ζ₁ 0.0138; 1e7/5e8: 11.62 %, 205 µm, ζ₁ 0.0059",
        &[
            5e8,
            1e7,
            a.overshoot_percent,
            a.residual_p2p_m * 1e6,
            anchorage.first_mode.damping_ratio,
            1e7,
            5e8,
            t.overshoot_percent,
            t.residual_p2p_m * 1e6,
            transmission.first_mode.damping_ratio,
        ],
    );
    d.check(
        "max error 2.487 → 2.457 mm, RMS 1.240 → 1.229 mm | holds (barely: −1.2 %)",
        &[
            off.max_error_m * 1e3,
            on.max_error_m * 1e3,
            off.rms_error_m * 1e3,
            on.rms_error_m * 1e3,
            (on.max_error_m / off.max_error_m - 1.0) * 100.0,
        ],
    );
    d.check(
        "formula 7.77 Hz; eigenvalue 7.58 Hz (−2.5 %), ζ = 0.0042, 100 % surface motion",
        &[
            soft_formula,
            soft_mode.freq_hz,
            (soft_mode.freq_hz / soft_formula - 1.0) * 100.0,
            soft_mode.damping_ratio,
            soft_mode.kinetic_share("surface").unwrap() * 100.0,
        ],
    );
    let default = s.profile.default_controller.profile().unwrap();
    d.check(
        "| Profile: maximum tracking error | 1.8 mm | 2.49 mm |",
        &[1.8, default.max_error_m * 1e3],
    );
    d.check(
        "| Profile: relative error | 1.2 % | 1.66 % |",
        &[1.2, default.relative_error * 100.0],
    );
    d.check(
        "velocity feed-forward below 1.2 % | — | 0.594 % (0.891 mm) |",
        &[1.2, ff.relative_error * 100.0, ff.max_error_m * 1e3],
    );
    d.check("our figure is within 25 % of the article's", &[25.0]);
}

#[test]
fn the_clearance_table_and_its_prose() {
    let s = studies();
    let rows = doc().table(
        "| clearance (mm) | overshoot (%) | residual p2p 1.5–2 s (µm) | rise 10–90 % (ms) | settling ±5 % (ms) |",
    );
    assert_eq!(rows.len(), s.clearance.runs.len());
    for row in &rows {
        let clearance = ema_system::studies::CLEARANCES
            .into_iter()
            .find(|b| cell(&row[0]).holds(b * 1e3))
            .unwrap_or_else(|| panic!("a clearance the report does not run: {}", row[0]));
        let m = step(s, clearance);
        cell(&row[1]).check("overshoot", m.overshoot_percent);
        cell(&row[2]).check("residual p2p", m.residual_p2p_m * 1e6);
        cell(&row[3]).check("rise time", m.rise_time_s.unwrap() * 1e3);
        match m.settling_time_s {
            None => assert_eq!(row[4], "not settled", "{row:?}"),
            Some(t) => cell(&row[4]).check("settling", t * 1e3),
        }
    }
    // The ring in the residual window, 1.5–2 s: its frequency from the zero crossings of the
    // surface's motion about its mean, and the share of that time the contact is open.
    let ring = |clearance: f64| {
        let (_, trace) = recorded(
            &with(&[&format!("prsm.clearance={clearance}")]),
            Scenario::Step,
        );
        let window = |name| -> Vec<(f64, f64)> {
            trace
                .series(name)
                .into_iter()
                .filter(|(t, _)| *t >= 1.5)
                .collect()
        };
        let surface = window("surface_position");
        let mean = surface.iter().map(|(_, x)| x).sum::<f64>() / surface.len() as f64;
        let crossings: Vec<f64> = surface
            .windows(2)
            .filter(|w| (w[0].1 - mean) * (w[1].1 - mean) < 0.0)
            .map(|w| w[1].0)
            .collect();
        let span = crossings[crossings.len() - 1] - crossings[0];
        let frequency = (crossings.len() - 1) as f64 / (2.0 * span);
        let contact = window("contact_force");
        let open = contact.iter().filter(|(_, f)| *f == 0.0).count() as f64 / contact.len() as f64;
        let amplitude = surface
            .iter()
            .map(|(_, x)| (x - 1e-3).abs())
            .fold(0.0, f64::max);
        (frequency, open * 100.0, amplitude * 1e3)
    };
    let (tight, tight_open, tight_ring) = ring(2e-6);
    let (loose, loose_open, _) = ring(5e-5);
    let d = doc();
    d.check(
        "(8.8 → 7.8 Hz in the 1.5–2 s window at 0.05 mm, from the zero crossings of the \
         surface's motion, where the contact carries no force 14 % of that time against 2 % at \
         the default)",
        &[tight, loose, 1.5, 2.0, 0.05, loose_open, tight_open],
    );
    let p = EmaParameters::default();
    let surface_mode = s.sensors[0].modes.closed_loop.modes[0].freq_hz;
    d.check(
        "leaves a ±0.1 mm ring of the surface at 8.9 Hz",
        &[tight_ring, surface_mode],
    );
    let structural = &s.sensors[0].modes.structural.modes[0];
    d.check(
        "its structural damping is ζ = 0.0034 (anchorage damping\n334 N·s/m, and only part of the motion crosses the 3347 N·s/m transmission damper)",
        &[
            structural.damping_ratio,
            p.structure.anchorage_damping,
            p.structure.transmission_damping,
        ],
    );
    let r = p.travel_per_motor_radian();
    d.check("`Jm/r² ≈ 1.1e5 kg`", &[p.motor.rotor_inertia / (r * r)]);
    let (first, last) = (step(s, 2e-6), step(s, 5e-5));
    d.check(
        "modest (+26 % residual)",
        &[(last.residual_p2p_m / first.residual_p2p_m - 1.0) * 100.0],
    );
    assert!(step(s, 2e-5).settling_time_s.is_some_and(|t| t <= 2.0));
}

#[test]
fn the_stiffness_table_and_its_prose() {
    let s = studies();
    let rows = doc().table(
        "| K_a (N/m) | K_t (N/m) | first mode (Hz) | ζ | series formula (Hz) | overshoot (%) | residual p2p (µm) |",
    );
    assert_eq!(rows.len(), 5);
    for row in &rows {
        let (ka, kt) = (cell(&row[0]).value, cell(&row[1]).value);
        let point = s.stiffness.at(ka, kt).unwrap();
        let m = point.step.step().unwrap();
        let what = format!("K_a {ka:e}, K_t {kt:e}");
        cell(&row[2]).check(&what, point.first_mode.freq_hz);
        cell(&row[3]).check(&what, point.first_mode.damping_ratio);
        cell(&row[4]).check(&what, point.series_formula_hz);
        cell(&row[5]).check(&what, m.overshoot_percent);
        cell(&row[6]).check(&what, m.residual_p2p_m * 1e6);
    }
    let d = doc();
    d.check("(the full 4 × 4 grid is in the report)", &[4.0, 4.0]);
    assert_eq!(s.stiffness.points.len(), 16);
    // "cuts the overshoot tenfold and the residual sixteenfold"
    let (soft, stiff) = (
        s.stiffness.at(1e7, 1e7).unwrap().step.step().unwrap(),
        s.stiffness.at(5e8, 5e8).unwrap().step.step().unwrap(),
    );
    d.check(
        "Raising both stiffnesses from 1e7 to 5e8 N/m cuts the\novershoot tenfold and the residual sixteenfold",
        &[1e7, 5e8],
    );
    assert_eq!(
        (soft.overshoot_percent / stiff.overshoot_percent).round(),
        10.0
    );
    assert_eq!((soft.residual_p2p_m / stiff.residual_p2p_m).round(), 16.0);
    let recommended = s.stiffness.at(1e8, 1e8).unwrap();
    let m = recommended.step.step().unwrap();
    d.check(
        "~1e8 N/m support stiffness is where most of the gain is had (3.8 %, 47 µm)",
        &[1e8, m.overshoot_percent, m.residual_p2p_m * 1e6],
    );
    let (anchorage, transmission) = (
        s.stiffness.at(5e8, 1e7).unwrap(),
        s.stiffness.at(1e7, 5e8).unwrap(),
    );
    d.check(
        "With one spring at 5e8 and the\nother at 1e7 the first mode is at almost the same frequency either way (10.27 vs 10.22 Hz",
        &[
            5e8,
            1e7,
            anchorage.first_mode.freq_hz,
            transmission.first_mode.freq_hz,
        ],
    );
    let p = EmaParameters::default().structure;
    d.check(
        "the\nanchorage's damper is ten times weaker (334 vs 3347 N·s/m)",
        &[p.anchorage_damping, p.transmission_damping],
    );
    assert_eq!((p.transmission_damping / p.anchorage_damping).round(), 10.0);
    d.check(
        "whose damper then dissipates it (ζ₁ = 0.0138)",
        &[anchorage.first_mode.damping_ratio],
    );
    d.check(
        "into the poorly damped anchorage (ζ₁ = 0.0059)",
        &[transmission.first_mode.damping_ratio],
    );
}

#[test]
fn the_friction_table_and_the_error_at_its_worst_instant() {
    let s = studies();
    let rows = doc().table("| controller | max error (mm) | relative error (%) | RMS error (mm) |");
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let m = if row[0] == "no force feedback" {
            s.friction.without.profile().unwrap()
        } else {
            let cutoff = figures_in(&row[0])[0].value;
            s.friction
                .cutoff_sweep
                .iter()
                .find(|(f, _)| *f == cutoff)
                .map(|(_, m)| *m)
                .unwrap()
        };
        cell_figure(&row[1]).check(&row[0], m.max_error_m * 1e3);
        cell_figure(&row[2]).check(&row[0], m.relative_error * 100.0);
        cell_figure(&row[3]).check(&row[0], m.rms_error_m * 1e3);
    }
    let p = EmaParameters::default();
    assert!(
        rows[2][0].contains("(default)")
            && figures_in(&rows[2][0])[0].holds(p.controller.force_filter_hz)
    );
    // The default profile at its worst instant: the error split into the position loop's
    // velocity lag, the speed loop's droop and the structure's compression.
    let (_, trace) = recorded(&p, Scenario::Profile);
    let error: Vec<(f64, f64)> = trace
        .series("position_command")
        .into_iter()
        .zip(trace.series("rod_position"))
        .map(|((t, x), (_, xr))| (t, x - xr))
        .collect();
    let (worst, largest) = largest_after(&error, 0.0);
    let at = |name: &str| trace.at(name, worst);
    let kp = p.controller.position_gain;
    let r = p.travel_per_motor_radian();
    let lag = at("command_rate") / (kp * r);
    let droop = (at("speed_demand") - at("motor_speed")) / kp;
    let compression = at("measured_position") - at("rod_position");
    let viscous_current = p.motor.viscous_friction * at("motor_speed") / p.motor.torque_constant;
    let load_current = at("transmission_force") * r / (p.gear.efficiency * p.motor.torque_constant);
    // The three parts add up to the error the loop leaves (the resolver's reading is the
    // kinematic nut travel; the rod lags it by the compression).
    assert!(
        ((lag + droop + compression) / largest - 1.0).abs() < 0.01,
        "{lag} + {droop} + {compression} against {largest}"
    );
    let d = doc();
    d.check(
        "At the worst instant (t ≈ 3.9 s) it is the position loop's velocity lag 1.68 mm (the \
         command's slope there over `Kp·r`), the proportional speed loop's droop ≈ 0.40 mm (≈ \
         26 A of the current goes into the motor's viscous friction `Bm·ωm` and needs a speed \
         error to be produced), and the structure's compression under the aerodynamic load ≈ \
         0.39 mm (the resolver's `r·θm` less the rod's position). The force feedback only \
         supplies the ≈ 2.3 A of load current",
        &[
            worst,
            lag * 1e3,
            droop * 1e3,
            viscous_current,
            compression * 1e3,
            load_current,
        ],
    );
    d.check(
        "(the spec decides Tc = 0.05 N·m, Ts = 0.03 N·m, f = 5 Hz)",
        &[
            p.prsm.coulomb_torque,
            p.prsm.stribeck_torque,
            p.controller.force_filter_hz,
        ],
    );
    d.check(
        "the improvement is small (−1.2 %)",
        &[(s.friction
            .with_default_filter
            .profile()
            .unwrap()
            .max_error_m
            / s.friction.without.profile().unwrap().max_error_m
            - 1.0)
            * 100.0],
    );
}

#[test]
fn the_profile_tables_and_the_velocity_lag() {
    let s = studies();
    let rows = doc().table("| controller | max error (mm) | relative error (%) | RMS error (mm) | peak current (A) | peak speed (rad/s) |");
    assert_eq!(rows.len(), 2);
    for (row, run) in rows
        .iter()
        .zip([&s.profile.default_controller, &s.profile.feedforward])
    {
        let m = run.profile().unwrap();
        cell(&row[1]).check(&row[0], m.max_error_m * 1e3);
        cell(&row[2]).check(&row[0], m.relative_error * 100.0);
        cell(&row[3]).check(&row[0], m.rms_error_m * 1e3);
        cell(&row[4]).check(&row[0], m.peak_current_a);
        cell(&row[5]).check(&row[0], m.peak_speed_rad_s);
    }
    let p = EmaParameters::default();
    let m = s.profile.default_controller.profile().unwrap();
    let (_, trace) = recorded(&p, Scenario::Profile);
    let slope = largest_after(&trace.series("command_rate"), 0.0).1;
    let extreme = largest_after(&trace.series("position_command"), 0.0).1;
    let loop_gain = p.controller.position_gain * p.travel_per_motor_radian();
    let d = doc();
    d.check(
        "**Does not hold: 2.49 mm / 1.66 % against the article's 1.8 mm / 1.2 %.**",
        &[m.max_error_m * 1e3, m.relative_error * 100.0, 1.8, 1.2],
    );
    d.check(
        "`v_max / (Kp·r)` = 23.56 mm/s ÷\n13.67 1/s = 1.72 mm",
        &[slope * 1e3, loop_gain, 1.0, slope / loop_gain * 1e3],
    );
    d.check(
        "(`controller.speed_ki = 0`) and the aerodynamic stiffness\n1e5 N/m (7.5 kN of hinge load at the ±75 mm extremes)",
        &[
            p.controller.speed_ki,
            p.structure.aero_stiffness,
            p.structure.aero_stiffness * extreme / 1e3,
            extreme * 1e3,
        ],
    );
    let variants = doc().table("| variant | max error | relative error |");
    assert_eq!(variants.len(), 4);
    for row in &variants {
        let parameters = match row[0].as_str() {
            "defaults" => EmaParameters::default(),
            "both" => with(&["controller.speed_ki=5", "structure.aero_stiffness=0"]),
            setting => with(&[setting.trim_matches('`').trim_start_matches("--set ")]),
        };
        let m = profile_metrics(&parameters);
        cell(&row[1]).check(&row[0], m.max_error_m * 1e3);
        cell(&row[2]).check(&row[0], m.relative_error * 100.0);
    }
    let ff = s.profile.feedforward.profile().unwrap();
    d.check(
        "brings the relative error to 0.594 %, well\nbelow the article's 1.2 %, at the cost of a higher peak current (67 A, still inside the 70 A\nlimit)",
        &[
            ff.relative_error * 100.0,
            1.2,
            ff.peak_current_a,
            p.controller.current_limit,
        ],
    );
}

/// The shares a cell names (`surface 99 % / anchorage 43 %, nut–rod 30 %`): (part, printed
/// share in %), the part named as the model spells it (`nut_rod`).
fn shares(cell: &str) -> Vec<(String, Printed)> {
    cell.split(['/', ','])
        .map(|part| {
            let part = part.trim().trim_end_matches('%').trim();
            let (name, share) = part
                .rsplit_once(' ')
                .unwrap_or_else(|| panic!("a share in `{cell}`"));
            (
                name.replace('–', "_"),
                Printed::parse(share).unwrap_or_else(|| panic!("a share in `{cell}`")),
            )
        })
        .collect()
}

#[test]
fn the_modes_and_margins_tables() {
    let s = studies();
    let resolver = &s.sensors[0];
    assert_eq!(resolver.sensor, "motor");
    let rows = doc().table("| f_n (Hz) | ζ | where it lives (kinetic / strain energy) |");
    assert_eq!(rows.len(), 4);
    for (row, mode) in rows.iter().zip(&resolver.modes.closed_loop.modes) {
        cell(&row[0]).check("f_n", mode.freq_hz);
        cell(&row[1]).check("ζ", mode.damping_ratio);
        for (name, share) in shares(&row[2]) {
            let value = mode
                .participation
                .iter()
                .find(|(part, _)| *part == name)
                .map(|(_, v)| *v)
                .unwrap_or_else(|| panic!("no part `{name}` in the mode"));
            share.check(&format!("{} Hz: {name}", row[0]), value * 100.0);
        }
    }
    let rows = doc()
        .table("| position sensor | gain margin | phase margin | crossover | −3 dB bandwidth |");
    assert_eq!(rows.len(), 2);
    for (row, analysis) in rows.iter().zip(&s.sensors) {
        let m = &analysis.margins;
        let gain = figures_in(&row[1]);
        gain[0].check(&row[0], m.gain_margin_db.unwrap());
        gain[1].check(&row[0], m.phase_crossover_hz.unwrap());
        cell(&row[2]).check(&row[0], m.phase_margin_deg.unwrap());
        cell(&row[3]).check(&row[0], m.crossover_hz.unwrap());
        match analysis.sensor {
            "motor" => cell(&row[4]).check(&row[0], analysis.command_to_rod.bandwidth_hz.unwrap()),
            _ => assert_eq!(row[4], "(unstable loop)"),
        }
    }
    // The library's own margins of the stable loop are the report's.
    let margins =
        position_loop_margins(&EmaParameters::default(), &LinearOptions::default()).unwrap();
    assert_eq!(margins, resolver.margins);
    let lvdt = &s.sensors[1].modes.closed_loop.modes[0];
    let soft = &s.soft_structure;
    doc().check(
        "the series formula gives 9.10 Hz\nwith the default stiffnesses and 7.77 Hz at 1e7 N/m (the article's 7.75 Hz); the eigenvalues\nare 8.88 Hz and 7.58 Hz",
        &[
            resolver.modes.series_formula_hz,
            soft.series_formula_hz,
            1e7,
            7.75,
            resolver.modes.structural.modes[0].freq_hz,
            soft.structural.modes[0].freq_hz,
        ],
    );
    doc().check(
        "unstable at the article's gain (ζ = −0.0035)",
        &[lvdt.damping_ratio],
    );
}

//! Every figure of docs/studies.md's "Faults, heating and energy": the table's rows, the
//! example text table and the prose after them, each read from the page and checked at its
//! printed precision (see `doc_figures`). Each mission runs once, as `ema simulate` runs it
//! (`run_mission` at the default options, which a mission tightens to Dormand–Prince at
//! rtol ≤ 1e-5, atol ≤ 1e-8, step ≤ 1 ms), and every figure of that run is checked from it;
//! a figure over the run's time series comes from its trace.
#![allow(clippy::unwrap_used, clippy::panic)]

mod doc_figures;

use doc_figures::{Doc, Recorded, largest_after, rms_after};
use ema_system::faults::FaultSchedule;
use ema_system::mission::{
    MISSION_ABSOLUTE_TOLERANCE, MISSION_MAX_STEP, MISSION_RELATIVE_TOLERANCE, MissionOptions,
    MissionReport, run_mission,
};
use ema_system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions, TraceSink};
use std::sync::OnceLock;

fn doc() -> &'static Doc {
    static DOC: OnceLock<Doc> = OnceLock::new();
    DOC.get_or_init(|| Doc::read("studies.md"))
}

/// `examples/gust.csv`, from wherever the test runs.
const GUST: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/gust.csv");

/// A mission of `scenario` on the defaults with `settings`, the faults `faults` (`--fault`'s
/// syntax) and `repeat` profiles, at the CLI's options.
fn mission(
    scenario: Scenario,
    settings: &[&str],
    faults: &[&str],
    repeat: usize,
    trace: &mut dyn TraceSink,
) -> MissionReport {
    let mut p = EmaParameters::default();
    for s in settings {
        p.apply_setting(s).unwrap();
    }
    let faults = FaultSchedule::none().with_options(faults).unwrap();
    run_mission(
        &p,
        scenario,
        None,
        &faults,
        &SimulationOptions::default(),
        &MissionOptions {
            repeat,
            ..MissionOptions::default()
        },
        trace,
    )
    .unwrap()
}

/// The tracking error `x_cmd − xr` of a recorded run.
fn tracking_error(trace: &Recorded) -> Vec<(f64, f64)> {
    trace
        .series("position_command")
        .into_iter()
        .zip(trace.series("rod_position"))
        .map(|((t, x), (_, xr))| (t, x - xr))
        .collect()
}

#[test]
fn missions_run_at_the_tolerances_the_page_states() {
    doc().check(
        "A mission runs Dormand–Prince at rtol ≤ 1e-5, atol ≤ 1e-8 and a step ≤ 1 ms",
        &[
            MISSION_RELATIVE_TOLERANCE,
            MISSION_ABSOLUTE_TOLERANCE,
            MISSION_MAX_STEP * 1e3,
        ],
    );
}

#[test]
fn a_jam_during_the_profile() {
    let mut trace = Recorded::default();
    let run = mission(Scenario::Profile, &[], &["jam@0.5"], 1, &mut trace);
    let f = run.faults.unwrap();
    let t = run.thermal.unwrap();
    let p = EmaParameters::default();
    let d = doc();
    d.check(
        "peak contact force 116.9 kN, anchorage 116.9 kN, stop 116.8 kN, transmission 137 N; \
         peak current 70.1 A; tracking error beyond 1 mm 0.881 s after the onset",
        &[
            f.peak_contact_force_n / 1e3,
            f.peak_anchorage_force_n / 1e3,
            f.peak_jam_force_n.unwrap() / 1e3,
            f.peak_transmission_force_n,
            f.peak_current_a,
            MissionOptions::default().detection_threshold * 1e3,
            f.detection_time_s.unwrap(),
        ],
    );
    d.check(
        "at or near its limit for most of the 39.5 s after the onset (RMS 53.3 A over the run)",
        &[run.end_time_s - f.onset_s, run.energy.rms_current_a],
    );
    d.check(
        "the winding runs away to 1546 °C",
        &[t.peak_winding_temperature_c],
    );
    // The last time the current is within 1 % of its limit.
    let limit = p.controller.current_limit;
    let falls_from = trace
        .series("motor_current")
        .into_iter()
        .filter(|(_, i)| i.abs() >= 0.99 * limit)
        .map(|(time, _)| time)
        .fold(f64::NAN, f64::max);
    d.check(
        "the current falls from 17 s on as the hot resistance saturates the voltage",
        &[falls_from],
    );
    d.check(
        "the jam's profile: 1.4 µJ, 3.8e-12",
        &[run.energy.residual_j * 1e6, run.energy.relative_residual],
    );
}

#[test]
fn a_frozen_position_sensor_during_the_step() {
    let run = mission(
        Scenario::Step,
        &[],
        &["position_sensor.frozen@1.2"],
        1,
        &mut NoTrace,
    );
    let f = run.faults.unwrap();
    assert_eq!(f.detection_time_s, None, "not detected before the run ends");
    let d = doc();
    d.check(
        "surface excursion 0.140 mm by the end of the 2 s run; not detected at 1 mm before the run \
         ends (`detection_time_s: null`)",
        &[
            f.surface_excursion_m * 1e3,
            run.end_time_s,
            MissionOptions::default().detection_threshold * 1e3,
        ],
    );
    // The healthy step's own ring, from the fault's onset on.
    let mut trace = Recorded::default();
    mission(Scenario::Step, &[], &[], 1, &mut trace);
    let excursion: Vec<(f64, f64)> = trace
        .series("surface_position")
        .into_iter()
        .zip(trace.series("position_command"))
        .map(|((t, xs), (_, x))| (t, xs - x))
        .collect();
    d.check(
        "the largest `|xs − x_cmd|` from 1.2 s of the healthy step (`--energy --out run.csv`), \
         is 0.141 mm",
        &[f.onset_s, largest_after(&excursion, f.onset_s).1 * 1e3],
    );
    d.check(
        "so in the 0.8 s left the loop sees almost no error",
        &[run.end_time_s - f.onset_s],
    );
}

#[test]
fn the_winding_over_ten_profiles() {
    let run = mission(Scenario::Profile, &[], &[], 10, &mut NoTrace);
    let t = run.thermal.unwrap();
    let e = &run.energy;
    let d = doc();
    d.check(
        "`ema simulate --scenario profile --repeat 10 --json` | peak winding temperature 189.8 °C, \
         34.8 K above the insulation class F limit of 155 °C; final 178.2 °C; housing 52.8 °C; RMS \
         current 14.94 A against a continuous rating of 8.57 A",
        &[
            10.0,
            t.peak_winding_temperature_c,
            -t.margin_k,
            t.insulation_limit_c,
            t.final_winding_temperature_c,
            t.peak_housing_temperature_c,
            e.rms_current_a,
            e.continuous_current_a,
        ],
    );
    d.check(
        "(ten profiles: 124 µJ, 3.8e-10;",
        &[e.residual_j * 1e6, e.relative_residual],
    );
}

#[test]
fn the_energy_of_one_profile_and_the_heating_it_leaves() {
    let run = mission(Scenario::Profile, &[], &[], 1, &mut NoTrace);
    let e = &run.energy;
    let p = EmaParameters::default();
    let d = doc();
    d.check(
        "drawn 29.69 kJ at the terminals (31.25 kJ from the bus at η_d = 0.95), regenerated \
         1.34 J (1.27 J to the bus); copper 9.65 kJ, viscous 14.13 kJ, conversion (Ke ≠ Kt) \
         5.69 kJ, screw friction 182 J, gear 30 J; peak power 2.59 kW at the terminals, 2.73 kW \
         at the bus, 111 W to the surface",
        &[
            e.drawn_j / 1e3,
            e.bus_drawn_j / 1e3,
            MissionOptions::default().drive_efficiency,
            e.regenerated_j.abs(),
            e.bus_returned_j.abs(),
            e.copper_j / 1e3,
            e.viscous_j / 1e3,
            e.conversion_j / 1e3,
            e.friction_j,
            e.gear_j,
            e.peak_terminal_power_w / 1e3,
            e.peak_bus_power_w / 1e3,
            e.peak_surface_power_w,
        ],
    );
    d.check(
        "| energy-balance residual | the same | 9.1 µJ, 3.1e-10 of the energy drawn",
        &[e.residual_j * 1e6, e.relative_residual],
    );
    let t = run.thermal.unwrap();
    d.check(
        "Over one profile the winding reaches 57.7 °C.",
        &[t.peak_winding_temperature_c],
    );
    // The steady state of the winding exists while R20·α·i²·(Rwh + Rha) < 1.
    let th = &p.thermal;
    let runaway = p.motor.resistance
        * th.temperature_coefficient
        * e.rms_current_a.powi(2)
        * (th.winding_to_housing_resistance + th.housing_to_ambient_resistance);
    d.check(
        "at 14.9 A RMS, `R20·α·i²·(Rwh + Rha)` = 1.05 > 1",
        &[e.rms_current_a, runaway, 1.0],
    );
    let Metrics::Profile(m) = run.metrics else {
        panic!("profile metrics")
    };
    let bm_per_rpm = p.motor.viscous_friction * std::f64::consts::TAU / 60.0;
    d.check(
        "Bm = 0.002 N·m/rpm needs 26 A at\nthe profile's 246 rad/s",
        &[
            bm_per_rpm,
            p.motor.viscous_friction * m.peak_speed_rad_s / p.motor.torque_constant,
            m.peak_speed_rad_s,
        ],
    );
}

#[test]
fn a_gust_during_the_step_in_the_table_and_the_text() {
    let run = mission(
        Scenario::Step,
        &[],
        &[&format!("gust={GUST}@0.5")],
        1,
        &mut NoTrace,
    );
    let alone = mission(Scenario::Step, &[], &[], 1, &mut NoTrace);
    let f = run.faults.unwrap();
    let e = &run.energy;
    let t = run.thermal.unwrap();
    // The gust file: its peak force and its length.
    let gust: Vec<(f64, f64)> = std::fs::read_to_string(GUST)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let (t, f) = l.split_once(',').unwrap();
            (t.trim().parse().unwrap(), f.trim().parse().unwrap())
        })
        .collect();
    let peak = gust.iter().map(|(_, f)| *f).fold(0.0, f64::max);
    let length = gust.last().unwrap().0;
    let d = doc();
    d.check(
        "gust, `examples/gust.csv` (1 − cos, 10 kN peak, 0.25 s) at 0.5 s",
        &[1.0, peak / 1e3, length, f.onset_s],
    );
    d.check(
        "peak contact force 12.14 kN, anchorage 12.15 kN, transmission 12.14 kN (1.22 × the \
         gust's largest sample, 9.96 kN); surface excursion 2.01 mm; tracking error beyond 1 mm 0.093 s after the \
         onset; peak current after the onset 5.5 A; the aerodynamic work turns from +0.058 J \
         (the step alone, `--energy`) to −0.80 J",
        &[
            f.peak_contact_force_n / 1e3,
            f.peak_anchorage_force_n / 1e3,
            f.peak_transmission_force_n / 1e3,
            f.peak_contact_force_n / peak,
            peak / 1e3,
            f.surface_excursion_m * 1e3,
            MissionOptions::default().detection_threshold * 1e3,
            f.detection_time_s.unwrap(),
            f.peak_current_a,
            alone.energy.aerodynamic_work_j,
            e.aerodynamic_work_j,
        ],
    );
    // The text table of the same run.
    for (phrase, values) in [
        ("faults from 0.5 s", vec![f.onset_s]),
        (
            "peak contact force 12.14 kN",
            vec![f.peak_contact_force_n / 1e3],
        ),
        (
            "peak anchorage force 12.15 kN",
            vec![f.peak_anchorage_force_n / 1e3],
        ),
        (
            "peak transmission force 12.14 kN",
            vec![f.peak_transmission_force_n / 1e3],
        ),
        ("peak current 5.46 A", vec![f.peak_current_a]),
        (
            "surface excursion 2.0070 mm (largest |xs − x_cmd|)",
            vec![f.surface_excursion_m * 1e3],
        ),
        (
            "detection at 1 mm 0.0934 s after the onset",
            vec![1.0, f.detection_time_s.unwrap()],
        ),
        (
            "peak winding temperature 20.2 °C (134.8 K below the insulation limit 155 °C)",
            vec![
                t.peak_winding_temperature_c,
                t.margin_k,
                t.insulation_limit_c,
            ],
        ),
        (
            "energy-balance residual 1.091 µJ (2.3e-8 of the energy drawn)",
            vec![e.residual_j * 1e6, e.relative_residual],
        ),
        (
            "current peak 58.90 A, RMS 3.94 A, within the continuous rating 8.57 A",
            vec![e.peak_current_a, e.rms_current_a, e.continuous_current_a],
        ),
        (
            "peak power 13.28 kW at the terminals, 13.98 kW at the bus, 308.7 W to the surface",
            vec![
                e.peak_terminal_power_w / 1e3,
                e.peak_bus_power_w / 1e3,
                e.peak_surface_power_w,
            ],
        ),
    ] {
        d.check(phrase, &values);
    }
}

#[test]
fn a_frozen_force_sensor_during_the_profile() {
    let force_feedback = ["controller.force_feedback=true"];
    let mut faulty = Recorded::default();
    let run = mission(
        Scenario::Profile,
        &force_feedback,
        &["force_sensor.frozen@5"],
        1,
        &mut faulty,
    );
    let mut healthy = Recorded::default();
    mission(Scenario::Profile, &force_feedback, &[], 1, &mut healthy);
    let f = run.faults.unwrap();
    let onset = f.onset_s;
    let held: Vec<f64> = faulty
        .series("measured_force")
        .into_iter()
        .filter(|(t, _)| *t >= onset)
        .map(|(_, v)| v)
        .collect();
    // The transmission force at the onset, to the bit, for the rest of the run.
    let at_onset = faulty.at("transmission_force", onset);
    assert!(held.iter().all(|v| *v == at_onset), "one distinct value");
    let force: Vec<f64> = faulty
        .series("transmission_force")
        .into_iter()
        .filter(|(t, _)| *t >= onset)
        .map(|(_, v)| v)
        .collect();
    let lowest = force.iter().copied().fold(f64::INFINITY, f64::min);
    let highest = force.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (faulty_error, healthy_error) = (tracking_error(&faulty), tracking_error(&healthy));
    let d = doc();
    d.check(
        "the reading holds 6521.81 N, the transmission force at 5 s to the bit, for the remaining \
         35 s (one distinct value in the trace) while the true force runs from −7372 to +7382 N",
        &[held[0], onset, run.end_time_s - onset, lowest, highest],
    );
    d.check(
        "The loop then feeds a constant 6.5 kN worth of current forward: after the onset the \
         largest tracking error is 2.264 mm against 2.200 mm with a healthy sensor (same command \
         with `--energy`), the RMS error 1.171 against 1.148 mm. The profile's own error exceeds \
         1 mm at the onset, so the detection time is 0",
        &[
            held[0] / 1e3,
            largest_after(&faulty_error, onset).1 * 1e3,
            largest_after(&healthy_error, onset).1 * 1e3,
            rms_after(&faulty_error, onset) * 1e3,
            rms_after(&healthy_error, onset) * 1e3,
            MissionOptions::default().detection_threshold * 1e3,
            f.detection_time_s.unwrap(),
        ],
    );
}

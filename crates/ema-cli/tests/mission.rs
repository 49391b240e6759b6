//! `ema simulate`'s mission runs (faults, gusts, heating, energy): the text and JSON figures
//! and the errors of a bad gust file.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_system::faults::FaultSchedule;
use ema_system::mission::{MissionOptions, run_mission};
use ema_system::{EmaParameters, NoTrace, Scenario, SolverRequest};
use serde_json::Value;
use std::path::PathBuf;

mod common;
use common::{ema, json};

/// A directory of its own under the system's temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-mission-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `--json` prints the library's report as it serialises it, under the names of its structs'
/// fields: the same run in the library gives the same object, to the bit, but for the wall
/// time.
#[test]
fn mission_json_is_the_library_report() {
    let mut printed = json(&[
        "simulate",
        "--scenario",
        "step",
        "--fault",
        "jam@0.12",
        "--json",
    ]);
    let faults = FaultSchedule::none().with_options(&["jam@0.12"]).unwrap();
    let report = run_mission(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &faults,
        &SolverRequest::default().options().unwrap(),
        &MissionOptions::default(),
        &mut NoTrace,
    )
    .unwrap();
    // Through the text as the printed one came: serde_json's reading of a float may be an
    // ulp off, the same for the same text.
    let mut library: Value = serde_json::from_str(&report.to_json().to_string()).unwrap();
    for object in [&mut printed, &mut library] {
        assert!(object["wall_time_s"].is_number());
        object["wall_time_s"] = Value::Null;
    }
    assert!(printed["energy"]["parts"].is_array(), "{printed}");
    assert_eq!(printed, library);
}

/// Without `--json` a mission run prints every figure by name, and the figures are the JSON's.
#[test]
fn mission_text_names_every_figure_with_the_json_values() {
    // Jammed during the step's rise, with the motor driving into the stop.
    let args = ["simulate", "--scenario", "step", "--fault", "jam@0.12"];
    let (code, text, err) = ema(&args);
    assert_eq!(code, 0, "{err}");
    for name in [
        "overshoot",
        "faults from",
        "peak contact force",
        "peak anchorage force",
        "peak transmission force",
        "peak jam-stop force",
        "peak current",
        "surface excursion",
        "detection at 1 mm",
        "peak winding temperature",
        "insulation limit 155 °C",
        "peak housing temperature",
        "energy drawn",
        "from the bus",
        "energy regenerated",
        "copper",
        "work into the jam's stop",
        "energy-balance residual",
        "continuous rating",
        "peak power",
    ] {
        assert!(text.contains(name), "`{name}` missing:\n{text}");
    }
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json(&with_json);
    let line = |name: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("{name}:\n{text}"))
            .to_owned()
    };
    let kn = v["faults"]["peak_contact_force_n"].as_f64().unwrap() / 1e3;
    assert!(kn > 5.0, "{v}");
    // Four significant figures.
    let decimals = 3 - kn.log10().floor() as usize;
    let shown = format!("{kn:.decimals$} kN");
    assert!(
        line("peak contact force").contains(&shown),
        "{shown}\n{text}"
    );
    let winding = v["thermal"]["peak_winding_temperature_c"].as_f64().unwrap();
    assert!(
        line("peak winding temperature").contains(&format!("{winding:.1} °C")),
        "{text}"
    );
    let rms = v["energy"]["rms_current_a"].as_f64().unwrap();
    assert!(
        line("current").contains(&format!("RMS {rms:.2} A")),
        "{text}"
    );
}

/// The same gust from `--fault gust=FILE@ONSET` and from a `[[fault]]` table whose `file` is
/// relative to the parameter file gives the same run; the gust loads the surface (its
/// contact force after the onset is the gust's order), and `--thermal` alone is a mission run.
#[test]
fn a_gust_from_the_option_or_a_table_is_the_same_run() {
    let dir = scratch("gust");
    let gust = dir.join("gust.csv");
    std::fs::write(&gust, "time_s,force_n\n0,0\n0.1,4000\n0.2,0\n").unwrap();
    let option = format!("gust={}@0.5", gust.display());
    let from_option = json(&[
        "simulate",
        "--scenario",
        "step",
        "--fault",
        &option,
        "--json",
    ]);
    let config = dir.join("faults.toml");
    std::fs::write(
        &config,
        "[[fault]]\nkind = \"gust\"\nfile = \"gust.csv\"\nonset = 0.5\n",
    )
    .unwrap();
    let config = config.display().to_string();
    let from_table = json(&[
        "simulate",
        "--scenario",
        "step",
        "--config",
        &config,
        "--json",
    ]);
    assert_eq!(from_option["faults"], from_table["faults"]);
    let contact = from_option["faults"]["peak_contact_force_n"]
        .as_f64()
        .unwrap();
    assert!(contact > 2000.0 && contact < 12000.0, "{from_option}");
    assert_eq!(from_option["faults"]["onset_s"].as_f64(), Some(0.5));

    let thermal = json(&["simulate", "--scenario", "step", "--thermal", "--json"]);
    assert!(
        thermal["thermal"]["peak_winding_temperature_c"]
            .as_f64()
            .unwrap()
            > 20.0
    );
    assert!(thermal["faults"].is_null());
    std::fs::remove_dir_all(&dir).ok();
}

/// A bad gust file is one line naming the file, the line, the column and the value.
#[test]
fn a_bad_gust_file_names_its_line_column_and_value() {
    let dir = scratch("bad");
    for (text, expected) in [
        (
            "time_s,force_n\n0,0\n0.1,abc\n",
            ["line 3", "force_n", "`abc`"],
        ),
        (
            "time_s,force_n\n0,0\n0.1,1\n0.1,2\n",
            ["line 4", "time_s", "0.1 s does not increase"],
        ),
        (
            "time_s,force_n\n0,0\nnan,2\n",
            ["line 3", "time_s", "not finite"],
        ),
        ("time_s\n0\n1\n", ["line 1", "header", "time_s"]),
        (
            "time_s,force_n\n0,0\n1\n",
            ["line 3", "2 columns", "found 1"],
        ),
        ("", ["empty", "time_s,force_n", "gust file"]),
    ] {
        let path = dir.join("gust.csv");
        std::fs::write(&path, text).unwrap();
        let option = format!("gust={}@0.5", path.display());
        let (code, out, err) = ema(&["simulate", "--scenario", "step", "--fault", &option]);
        assert_ne!(code, 0, "{text:?}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("gust.csv"), "{err}");
        for word in expected {
            assert!(err.contains(word), "{text:?}: `{word}` not in {err}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `--out` of a mission run has the temperatures and the powers: at every row the bus power is
/// the terminal power `V·i` over the drive efficiency while drawing and times it while
/// regenerating, and the surface power is `Ft·vs`.
#[test]
fn a_mission_trace_has_the_temperatures_and_the_powers() {
    let dir = scratch("trace");
    let out = dir.join("run.csv");
    let out_text = out.display().to_string();
    let (code, _, err) = ema(&[
        "simulate",
        "--scenario",
        "step",
        "--energy",
        "--drive-efficiency",
        "0.9",
        "--out",
        &out_text,
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{name} not in {header:?}"))
    };
    let [v, i, terminal, bus, surface, force, velocity, winding] = [
        "voltage",
        "motor_current",
        "terminal_power",
        "bus_power",
        "surface_power",
        "transmission_force",
        "surface_velocity",
        "winding_temperature",
    ]
    .map(column);
    let (mut drawing, mut regenerating) = (0, 0);
    for line in lines {
        let row: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        let p = row[v] * row[i];
        assert!(
            (row[terminal] - p).abs() <= 1e-9 * p.abs().max(1.0),
            "{line}"
        );
        let expected = if p > 0.0 { p / 0.9 } else { p * 0.9 };
        assert!(
            (row[bus] - expected).abs() <= 1e-9 * p.abs().max(1.0),
            "{line}"
        );
        let mechanical = row[force] * row[velocity];
        assert!((row[surface] - mechanical).abs() <= 1e-9 * mechanical.abs().max(1.0));
        assert!(row[winding] >= 20.0 - 1e-9);
        drawing += usize::from(p > 1.0);
        regenerating += usize::from(p < 0.0);
    }
    assert!(drawing > 0 && regenerating > 0, "{drawing} {regenerating}");
    std::fs::remove_dir_all(&dir).ok();
}

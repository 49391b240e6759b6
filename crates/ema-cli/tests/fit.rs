//! `ema fit`: a trace the model made at shifted parameters, fitted from the command line with
//! its JSON and its parameter file; every kind of bad trace and request refused with the
//! reason, and nothing written.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use common::{ema, json};
use ema_system::calibration::{SyntheticTrace, synthetic_trace};
use ema_system::{Design, EmaParameters};
use std::path::{Path, PathBuf};

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-fit-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn a_fit_recovers_two_keys_and_writes_the_fitted_parameter_file() {
    let dir = scratch("recovers");
    let mut truth = EmaParameters::default();
    truth.motor.viscous_friction *= 1.5;
    truth.prsm.load_friction_c *= 1.6;
    let trace = synthetic_trace(
        &Design::reference(&truth),
        &SyntheticTrace {
            duration_s: 6.0,
            ..SyntheticTrace::default()
        },
    )
    .unwrap();
    let trace_path = dir.join("trace.csv");
    std::fs::write(&trace_path, trace.to_csv()).unwrap();
    let params = dir.join("fitted.toml");
    let plot = dir.join("plot");
    let report = json(&[
        "fit",
        "--trace",
        text(&trace_path),
        "--fit",
        "motor.viscous_friction",
        "--fit",
        "prsm.load_friction_c=0.05:1",
        "--json",
        "--out-params",
        text(&params),
        "--plot",
        text(&plot),
    ]);
    assert_eq!(report["converged"], true, "{report}");
    for (key, true_value) in [
        ("motor.viscous_friction", truth.motor.viscous_friction),
        ("prsm.load_friction_c", truth.prsm.load_friction_c),
    ] {
        let estimate = &report["estimates"][key];
        let value = estimate["value"].as_f64().unwrap();
        assert!((value / true_value - 1.0).abs() < 0.02, "{key}: {estimate}");
        let (low, high) = (
            estimate["ci95_low"].as_f64().unwrap(),
            estimate["ci95_high"].as_f64().unwrap(),
        );
        assert!(low < value && value < high, "{estimate}");
        assert!(estimate["std_error"].as_f64().unwrap() > 0.0);
        assert!(estimate["start"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(report["correlation"]["keys"].as_array().unwrap().len(), 2);
    assert_eq!(report["correlation"]["matrix"][0][0], 1.0);
    for channel in ["rod_position", "motor_current", "transmission_force"] {
        assert!(report["residual_rms"][channel].as_f64().unwrap() > 0.0);
    }
    for field in ["iterations", "simulations", "wall_time_s"] {
        assert!(report[field].as_f64().unwrap() > 0.0, "{field}");
    }
    // The parameter file is one `--config` reads, with the estimates in it.
    let (code, toml, err) = ema(&["params", "--config", text(&params)]);
    assert_eq!(code, 0, "{err}");
    let value = report["estimates"]["motor.viscous_friction"]["value"]
        .as_f64()
        .unwrap();
    assert!(
        toml.contains(&format!("viscous_friction = {value}")),
        "{toml}"
    );
    assert!(plot.join("index.html").is_file());
    assert!(plot.join("figures/fit_residuals.svg").is_file());
    assert!(plot.join("figures/fit_motor_current.png").is_file());
}

/// What `ema simulate --out` writes is a trace `ema fit` reads as it is (its `time` column,
/// every input and state): the key that made it comes back. The profile, because its
/// command is linear between rows 10 ms apart, so the trace's 1 ms rows carry it exactly; a
/// step's jump would reach the fit as a 1 ms ramp.
#[test]
fn a_simulated_run_written_by_simulate_out_is_a_trace_the_fit_reads() {
    let dir = scratch("simulated");
    let trace_path = dir.join("run.csv");
    let truth = 1.5 * EmaParameters::default().motor.viscous_friction;
    let (code, _, err) = ema(&[
        "simulate",
        "--scenario",
        "profile",
        "--method",
        "trbdf2",
        "--rtol",
        "1e-8",
        "--atol",
        "1e-11",
        "--set",
        &format!("motor.viscous_friction={truth}"),
        "--out",
        text(&trace_path),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&trace_path)
            .unwrap()
            .starts_with("time,")
    );
    let report = json(&[
        "fit",
        "--trace",
        text(&trace_path),
        "--fit",
        "motor.viscous_friction",
        "--channel",
        "rod_position",
        "--channel",
        "motor_current",
        "--json",
    ]);
    assert_eq!(report["converged"], true, "{report}");
    let value = report["estimates"]["motor.viscous_friction"]["value"]
        .as_f64()
        .unwrap();
    assert!(
        (value / truth - 1.0).abs() < 1e-3,
        "{value} against {truth}"
    );
}

/// Each bad trace and each bad request: refused, naming what, with nothing written.
#[test]
fn every_bad_trace_and_request_is_refused_and_nothing_is_written() {
    let dir = scratch("refused");
    let write = |name: &str, contents: &str| {
        let path = dir.join(name);
        std::fs::write(&path, contents).unwrap();
        path
    };
    let good = write(
        "good.csv",
        "time_s,position_command,rod_position\n0,0,0\n0.001,0,0\n0.002,0,0\n",
    );
    let cases: Vec<(PathBuf, Vec<&str>, &str)> = vec![
        (
            write(
                "backwards.csv",
                "time_s,position_command,rod_position\n0,0,0\n0.002,0,0\n0.001,0,0\n",
            ),
            vec!["prsm.coulomb_torque"],
            "line 4, column `time_s`: time 0.001 s does not increase",
        ),
        (
            write(
                "nan.csv",
                "time_s,position_command,rod_position\n0,0,0\n0.001,0,NaN\n0.002,0,0\n",
            ),
            vec!["prsm.coulomb_torque"],
            "line 3, column `rod_position`: value NaN is not finite",
        ),
        (
            write(
                "inf.csv",
                "time_s,position_command,rod_position\n0,0,0\n0.001,0,-inf\n0.002,0,0\n",
            ),
            vec!["prsm.coulomb_torque"],
            "value -inf is not finite",
        ),
        (
            write(
                "misspelt.csv",
                "time_s,position_command,rod_positon\n0,0,0\n0.001,0,0\n0.002,0,0\n",
            ),
            vec!["prsm.coulomb_torque"],
            "column `rod_positon`: the model has no input or quantity of this name (did you \
             mean `rod_position`?)",
        ),
        (
            write("no_input.csv", "time_s,rod_position\n0,0\n0.001,0\n"),
            vec!["prsm.coulomb_torque"],
            "the model's input `position_command` has no column in the trace",
        ),
        (
            write("header_only.csv", "time_s,position_command,rod_position\n"),
            vec!["prsm.coulomb_torque"],
            "0 data rows",
        ),
        (
            write("empty.csv", ""),
            vec!["prsm.coulomb_torque"],
            "the trace is empty",
        ),
        (
            good.clone(),
            vec!["prsm.coulomb_torqe"],
            "unknown parameter `prsm.coulomb_torqe` (did you mean `prsm.coulomb_torque`?)",
        ),
        (
            good.clone(),
            vec!["prsm"],
            "`prsm` is a section, not a parameter",
        ),
        (
            good.clone(),
            vec!["prsm.coulomb_torque=abc:1"],
            "bounds LO:HI that are two finite numbers",
        ),
        (
            good.clone(),
            vec!["prsm.coulomb_torque=0.1:0.2"],
            "bounds that hold the start prsm.coulomb_torque = 0.05",
        ),
        (
            good.clone(),
            vec!["prsm.coulomb_torque=0.2:0.1"],
            "0.2 ≥ 0.1 is inverted",
        ),
        (
            good.clone(),
            vec!["prsm.lead"],
            "no part of the model reads `prsm.lead` as a parameter",
        ),
    ];
    let params = dir.join("out.toml");
    let plot = dir.join("plot");
    for (trace, keys, expected) in cases {
        let mut args = vec!["fit", "--trace", text(&trace)];
        for key in &keys {
            args.extend(["--fit", key]);
        }
        args.extend(["--out-params", text(&params), "--plot", text(&plot)]);
        let (code, out, err) = ema(&args);
        assert_ne!(code, 0, "{args:?}: {out}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!params.exists() && !plot.exists(), "{args:?} wrote");
    }
    // A channel the trace lacks, and an output over an input.
    let (code, _, err) = ema(&[
        "fit",
        "--trace",
        text(&good),
        "--fit",
        "prsm.coulomb_torque",
        "--channel",
        "motor_current",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("`motor_current`: asked for as a channel, but the trace has no measured"),
        "{err}"
    );
    let (code, _, err) = ema(&[
        "fit",
        "--trace",
        text(&good),
        "--fit",
        "prsm.coulomb_torque",
        "--out-params",
        text(&good),
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("refusing to overwrite an input"), "{err}");
    assert!(
        std::fs::read_to_string(&good)
            .unwrap()
            .starts_with("time_s")
    );
}

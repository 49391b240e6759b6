//! The `ema` binary's contract: names other tools read, files it writes, errors it reports.
#![allow(clippy::unwrap_used, clippy::panic)]

use std::process::Command;

mod common;
use common::{ema, json};

#[test]
fn params_prints_every_key_with_a_unit_comment_and_parses_back() {
    let (code, out, _) = ema(&["params"]);
    assert_eq!(code, 0);
    for key in ema_system::EmaParameters::keys() {
        let field = key.rsplit('.').next().unwrap();
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("{field} = ")))
            .unwrap_or_else(|| panic!("{key} not printed"));
        assert!(line.contains('#'), "{line}");
    }
    let parsed = ema_system::EmaParameters::from_toml_str(&out).unwrap();
    assert_eq!(parsed, ema_system::EmaParameters::default());
    // --set is reflected.
    let (_, out, _) = ema(&["params", "--set", "prsm.clearance=5e-5"]);
    assert!(
        out.contains("clearance = 5e-5") || out.contains("clearance = 0.00005"),
        "{out}"
    );
}

#[test]
fn simulate_step_json_has_the_contract_names() {
    let j = json(&[
        "simulate",
        "--scenario",
        "step",
        "--json",
        "--set",
        "prsm.clearance=1e-5",
    ]);
    for key in [
        "overshoot_percent",
        "residual_p2p_m",
        "rise_time_s",
        "settling_time_s",
        "steps",
        "rhs_evaluations",
        "wall_time_s",
    ] {
        assert!(j.get(key).is_some(), "{key}");
    }
    assert!(j["overshoot_percent"].as_f64().unwrap() > 0.0);
    assert!(j["rhs_evaluations"].as_u64().unwrap() > j["steps"].as_u64().unwrap());
}

/// `--verbose` says on stderr how the run was evaluated: the reference's pinned path, and
/// which linear solver the implicit method factorised with (none for explicit steps); a
/// fault's part takes the model off the pinned path, and that is said too. Stdout is
/// unchanged.
#[test]
fn verbose_says_which_evaluation_path_and_linear_solver_ran() {
    let (code, quiet, quiet_err) = ema(&["simulate", "--scenario", "step", "--method", "trbdf2"]);
    assert_eq!(code, 0);
    assert!(!quiet_err.contains("evaluation:"), "{quiet_err}");
    let (code, out, err) = ema(&[
        "--verbose",
        "simulate",
        "--scenario",
        "step",
        "--method",
        "trbdf2",
    ]);
    assert_eq!(code, 0);
    assert!(err.contains("evaluation: pinned reference"), "{err}");
    assert!(err.contains("by the dense inverse"), "{err}");
    let strip = |text: &str| {
        text.lines()
            .filter(|l| !l.contains("wall"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&out), strip(&quiet));
    let (code, _, err) = ema(&[
        "simulate",
        "--scenario",
        "step",
        "--method",
        "adaptive",
        "--fault",
        "jam@0.5",
        "--verbose",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("evaluation: declared"), "{err}");
    assert!(err.contains("explicit steps"), "{err}");
}

#[test]
fn simulate_writes_a_complete_csv_and_config_files_apply() {
    let dir = std::env::temp_dir().join(format!("ema-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("soft.toml");
    std::fs::write(
        &config,
        "[structure]\nanchorage_stiffness = 1e7\ntransmission_stiffness = 1e7\n",
    )
    .unwrap();
    let csv = dir.join("step.csv");
    let (code, _, err) = ema(&[
        "simulate",
        "--scenario",
        "step",
        "--config",
        config.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in [
        "time",
        "motor_current",
        "rod_position",
        "surface_position",
        "position_command",
        "current_demand",
        "voltage",
        "contact_force",
        "transmission_force",
    ] {
        assert!(header.contains(&column), "{column}");
    }
    // 2 s on the 0.1 ms grid: 20 001 rows, each with every column.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 20_001);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    // No temporary file left behind.
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn modes_bode_margins_have_the_contract_names() {
    let j = json(&["modes", "--json"]);
    for part in ["structural", "closed_loop"] {
        let first = &j[part][0];
        for key in [
            "freq_hz",
            "damping_ratio",
            "damped_freq_hz",
            "participation",
        ] {
            assert!(first.get(key).is_some(), "{part}.{key}");
        }
        assert!(first["participation"]["surface"].as_f64().unwrap() > 0.9);
    }
    assert!(j.get("real_poles").is_some());
    assert!((j["series_formula_hz"].as_f64().unwrap() - 9.10).abs() < 0.01);

    let j = json(&[
        "bode",
        "--input",
        "external_force",
        "--output",
        "surface_position",
        "--frequencies",
        "0.5,1,8.9",
        "--json",
    ]);
    assert_eq!(j["points"].as_array().unwrap().len(), 3);
    assert_eq!(j["points"][2]["freq_hz"].as_f64().unwrap(), 8.9);
    let j = json(&[
        "bode",
        "--input",
        "position_command",
        "--output",
        "rod_position",
        "--json",
        "--points",
        "20",
    ]);
    assert_eq!(j["points"].as_array().unwrap().len(), 20);
    assert!(j["bandwidth_hz"].as_f64().unwrap() > 1.0);

    let j = json(&["margins", "--json"]);
    assert!(j["gain_margin_db"].as_f64().unwrap() > 0.0);
    assert!(j["phase_margin_deg"].as_f64().unwrap() > 0.0);
    assert!(j["crossover_hz"].as_f64().unwrap() > 0.0);
}

#[test]
fn sweep_json_has_rows_with_values_and_metrics() {
    let j = json(&[
        "sweep",
        "--param",
        "prsm.clearance",
        "--values",
        "2e-6,5e-5",
        "--scenario",
        "step",
        "--json",
        "--quiet",
    ]);
    assert_eq!(j["param"], "prsm.clearance");
    let rows = j["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(
        rows[1]["overshoot_percent"].as_f64().unwrap()
            > rows[0]["overshoot_percent"].as_f64().unwrap()
    );
}

#[test]
fn bad_input_exits_non_zero_with_one_line_naming_the_problem() {
    for (args, expected) in [
        (&["simulate", "--scenario", "ramp"][..], "step | profile"),
        (
            &[
                "simulate",
                "--scenario",
                "step",
                "--set",
                "structure.nut_mass=-3",
            ][..],
            "structure.nut_mass",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "step",
                "--set",
                "prsm.clearence=1e-5",
            ][..],
            "prsm.clearance",
        ),
        (
            &[
                "simulate",
                "--scenario",
                "profile",
                "--profile",
                "/nonexistent/profile.csv",
            ][..],
            "/nonexistent/profile.csv",
        ),
        (
            &["modes", "--config", "/nonexistent/params.toml"][..],
            "/nonexistent/params.toml",
        ),
    ] {
        let (code, out, err) = ema(args);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
}

#[test]
fn report_writes_html_markdown_and_every_figure_with_a_verdict_per_claim() {
    let dir = std::env::temp_dir().join(format!("ema-report-test-{}", std::process::id()));
    let (code, _, err) = ema(&["report", "--out-dir", dir.to_str().unwrap(), "--quiet"]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    let figures: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for name in [
        "clearance_step",
        "stiffness_step",
        "stiffness_mode_frequency",
        "stiffness_mode_damping",
        "friction_error",
        "friction_cutoff",
        "profile_tracking",
        "profile_error",
        "bode_command_to_rod",
        "bode_force_to_surface",
        "fault_jam_forces",
        "fault_jam_current",
        "fault_frozen_sensor",
        "fault_winding_temperature",
        "fit_rod_position",
        "fit_motor_current",
        "fit_transmission_force",
        "fit_residuals",
    ] {
        for ext in ["svg", "png"] {
            assert!(figures.contains(&format!("{name}.{ext}")), "{name}.{ext}");
        }
        assert!(
            summary.contains(&format!("figures/{name}.png")),
            "{name} not linked"
        );
    }
    // Self-contained: every figure inlined, none referenced as a file.
    assert_eq!(html.matches("<svg").count(), 18);
    // Eight claims, each with a verdict.
    let verdicts = summary
        .lines()
        .filter(|l| l.ends_with("| holds |") || l.ends_with("| does not hold |"))
        .count();
    assert_eq!(verdicts, 8, "{summary}");
    assert!(!html.contains("NaN") && !summary.contains("NaN"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    // `ema bode … | head -1`: the reader goes away after one line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args([
            "bode",
            "--input",
            "position_command",
            "--output",
            "rod_position",
            "--points",
            "100000",
            "--csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("freq_hz"));
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "{:?}", output.status);
    assert!(
        output.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// `ema fmu --fmi-version`: 3 by default, 2 for an FMI 2.0 FMU of the same model, and any
/// other value refused naming the option, the value and the allowed ones.
#[test]
fn the_fmi_version_picks_the_description_and_platform_folder_and_a_bad_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("ema-cli-fmu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("libema_fmi.so");
    std::fs::write(&library, b"stand-in").unwrap();
    let out = dir.join("ema.fmu");
    let fmu = |extra: &[&str]| {
        let mut args = vec![
            "fmu",
            "--library",
            library.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ema(&args)
    };
    for (extra, version, platform) in [
        (&[][..], "3.0", "binaries/x86_64-linux/ema.so"),
        (
            &["--fmi-version", "3"][..],
            "3.0",
            "binaries/x86_64-linux/ema.so",
        ),
        (
            &["--fmi-version", "2"][..],
            "2.0",
            "binaries/linux64/ema.so",
        ),
    ] {
        let (code, stdout, err) = fmu(extra);
        assert_eq!(code, 0, "{extra:?}: {err}");
        assert!(stdout.contains(&format!("(FMI {version},")), "{stdout}");
        // The archive's entries are stored, so their names and the description are text.
        let archive = String::from_utf8_lossy(&std::fs::read(&out).unwrap()).into_owned();
        assert!(
            archive.contains(&format!("fmiVersion=\"{version}\"")),
            "{extra:?}"
        );
        assert!(archive.contains(platform), "{extra:?}");
        std::fs::remove_file(&out).unwrap();
    }
    let (code, _, err) = fmu(&["--fmi-version", "4"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--fmi-version = 4: allowed 2 (FMI 2.0) or 3 (FMI 3.0)"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

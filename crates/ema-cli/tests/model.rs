//! `--model FILE` on every command: the reference's file gives the reference's figures, the
//! pair's chains mirror each other, faults and keys act on the chain they name, and the
//! three-chain file written from docs/models.md alone runs every command.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
use common::{ema, json};
use serde_json::Value;

/// A model file of the repository, by name.
fn model(name: &str) -> String {
    format!("{}/../../models/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// `value` without its wall times (they differ between two runs).
fn without_wall_time(mut value: Value) -> Value {
    if let Value::Object(map) = &mut value {
        map.remove("wall_time_s");
        for (_, v) in map.iter_mut() {
            *v = without_wall_time(v.take());
        }
    }
    value
}

#[test]
fn the_reference_file_gives_the_reference_figures() {
    let reference = model("reference.toml");
    for args in [
        vec!["simulate", "--scenario", "step", "--json"],
        vec!["modes", "--json"],
        vec!["margins", "--json"],
        vec![
            "bode",
            "--input",
            "position_command",
            "--output",
            "rod_position",
            "--points",
            "20",
            "--json",
        ],
    ] {
        let mut with_model = args.clone();
        with_model.extend(["--model", reference.as_str()]);
        assert_eq!(
            without_wall_time(json(&args)),
            without_wall_time(json(&with_model)),
            "{args:?}"
        );
    }
}

#[test]
fn the_pairs_chains_mirror_each_other_and_its_modes_have_participation() {
    let pair = model("redundant_pair.toml");
    let modes = json(&["modes", "--model", &pair, "--json"]);
    let structural = modes["structural"].as_array().unwrap();
    // The reference's four structural modes, each split into the chains' in- and
    // anti-phase pair but the surface's, which both chains share.
    assert_eq!(structural.len(), 7);
    for mode in structural {
        let shares = mode["participation"].as_object().unwrap();
        let total: f64 = shares.values().map(|v| v.as_f64().unwrap()).sum();
        // Kinetic and strain shares each sum to one.
        assert!((total - 2.0).abs() < 1e-6, "{total}");
    }
    assert!(modes["series_formula_hz"].is_null());

    let step = json(&["simulate", "--model", &pair, "--scenario", "step", "--json"]);
    let (left, right) = (&step["chains"]["left"], &step["chains"]["right"]);
    for key in ["overshoot_percent", "residual_p2p_m", "rise_time_s"] {
        let (l, r) = (left[key].as_f64().unwrap(), right[key].as_f64().unwrap());
        assert!((l - r).abs() <= 1e-9 * l.abs(), "{key}: {l} vs {r}");
    }

    // The right chain's loop; without --loop the pair's two loops are named.
    let margins = json(&["margins", "--model", &pair, "--loop", "right", "--json"]);
    assert!(margins["phase_margin_deg"].as_f64().unwrap() > 0.0);
    let (code, _, err) = ema(&["margins", "--model", &pair]);
    assert_eq!(code, 1);
    assert!(err.contains("left, right"), "{err}");
    // At a hundredth of a hertz each rod follows the command within its static error, the
    // two rods alike.
    let gain = |output: &str| {
        let bode = json(&[
            "bode",
            "--model",
            &pair,
            "--input",
            "position_command",
            "--output",
            output,
            "--frequencies",
            "0.01",
            "--json",
        ]);
        bode["points"][0]["magnitude"].as_f64().unwrap()
    };
    let (left, right) = (gain("left.rod_position"), gain("right.rod_position"));
    assert!((left - 1.0).abs() < 0.01, "{left}");
    assert!((left - right).abs() < 1e-12, "{left} vs {right}");
}

#[test]
fn a_right_chain_jam_and_a_right_chain_key_act_on_the_right_chain() {
    let pair = model("redundant_pair.toml");
    let jam = json(&[
        "simulate",
        "--model",
        &pair,
        "--scenario",
        "step",
        "--fault",
        "right.jam@0.15",
        "--json",
    ]);
    let chains = jam["chains"].as_array().unwrap();
    let by_scope = |scope: &str| {
        chains
            .iter()
            .find(|c| c["chain"] == scope)
            .unwrap_or_else(|| panic!("{scope}"))
    };
    assert!(
        by_scope("right")["faults"]["peak_jam_force_n"]
            .as_f64()
            .unwrap()
            > 1e3
    );
    assert!(by_scope("left")["faults"]["peak_jam_force_n"].is_null());
    assert!(jam["energy"]["relative_residual"].as_f64().unwrap() < 1e-6);
    let (code, _, err) = ema(&[
        "simulate",
        "--model",
        &pair,
        "--scenario",
        "step",
        "--fault",
        "jam@0.15",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("the model has the chains left, right"),
        "{err}"
    );

    // A wider right clearance changes the right chain's residual oscillation more than the
    // left's; the shared set's clearance is no part's key.
    let sweep = json(&[
        "sweep",
        "--model",
        &pair,
        "--param",
        "right.prsm.clearance",
        "--values",
        "2e-6,5e-5",
        "--scenario",
        "step",
        "--json",
        "--quiet",
    ]);
    assert_eq!(sweep["rows"].as_array().unwrap().len(), 2);
    let (code, _, err) = ema(&[
        "sweep",
        "--model",
        &pair,
        "--param",
        "prsm.clearance",
        "--values",
        "2e-6",
        "--scenario",
        "step",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("left.prsm.clearance, right.prsm.clearance"),
        "{err}"
    );
    let run = |settings: &[&str]| {
        let mut args = vec!["simulate", "--model", &pair, "--scenario", "step", "--json"];
        for setting in settings {
            args.extend(["--set", setting]);
        }
        json(&args)
    };
    let (narrow, wide) = (run(&[]), run(&["right.prsm.clearance=5e-5"]));
    let residual = |v: &Value| v["chains"]["right"]["residual_p2p_m"].as_f64().unwrap();
    assert!(residual(&wide) > residual(&narrow));
}

#[test]
fn params_prints_every_set_scoped_and_reads_back_as_a_config() {
    let pair = model("redundant_pair.toml");
    let (code, printed, err) = ema(&[
        "params",
        "--model",
        &pair,
        "--set",
        "right.prsm.clearance=5e-5",
    ]);
    assert_eq!(code, 0, "{err}");
    for header in ["[prsm]", "[left.prsm]", "[right.prsm]", "[right.structure]"] {
        assert!(printed.contains(header), "{header}");
    }
    let dir = std::env::temp_dir().join(format!("ema-model-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("pair-params.toml");
    std::fs::write(&config, &printed).unwrap();
    let config = config.to_str().unwrap();
    let (code, reread, err) = ema(&["params", "--model", &pair, "--config", config]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(reread, printed);
    // A table that is neither a section nor a set is refused with its line.
    std::fs::write(dir.join("bad.toml"), "[middle.prsm]\nclearance = 1e-5\n").unwrap();
    let bad = dir.join("bad.toml");
    let (code, _, err) = ema(&[
        "params",
        "--model",
        &pair,
        "--config",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("line 1") && err.contains("middle"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_three_chain_file_from_the_docs_runs_every_command() {
    let spoiler = model("spoiler_three_chains.toml");
    let modes = json(&["modes", "--model", &spoiler, "--json"]);
    // The surface's mode, and each chain's three: the inner and outer chains' in pairs, the
    // middle chain's (stiffer transmission) apart.
    assert_eq!(modes["structural"].as_array().unwrap().len(), 10);
    let dir = std::env::temp_dir().join(format!("ema-spoiler-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("step.csv");
    let step = json(&[
        "simulate",
        "--model",
        &spoiler,
        "--scenario",
        "step",
        "--json",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(step["chains"].as_object().unwrap().len(), 3);
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap();
    for column in [
        "middle.rod_position",
        "spoiler_position",
        "outer.transmission_force",
    ] {
        assert!(header.split(',').any(|c| c == column), "{column}: {header}");
    }
    let profile = json(&[
        "simulate",
        "--model",
        &spoiler,
        "--scenario",
        "profile",
        "--json",
    ]);
    assert!(profile["max_error_m"].as_f64().unwrap() < 5e-3);
    let report = dir.join("report");
    let (code, _, err) = ema(&[
        "report",
        "--model",
        &spoiler,
        "--out-dir",
        report.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    for text in [
        "spoiler, three chains",
        "middle.prsm.clearance",
        "A jam on each chain",
    ] {
        assert!(index.contains(text), "{text}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_model_file_is_refused_with_its_line_before_anything_runs() {
    let dir = std::env::temp_dir().join(format!("ema-bad-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(model("redundant_pair.toml"))
        .unwrap()
        .replacen("type = \"drive_chain\"", "type = \"drive_chian\"", 1);
    let path = dir.join("bad.toml");
    std::fs::write(&path, &text).unwrap();
    let out = dir.join("never.csv");
    let (code, _, err) = ema(&[
        "simulate",
        "--model",
        path.to_str().unwrap(),
        "--scenario",
        "step",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    let line = text
        .lines()
        .position(|l| l.contains("drive_chian"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("line {line}")), "{err}");
    assert!(err.contains("did you mean `drive_chain`"), "{err}");
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `ema fmu --model`: --config and --set give an instance's start values under its scoped
/// keys; an unknown key or the winding's heating is refused naming the key, and nothing is
/// written.
#[test]
fn fmu_takes_a_model_s_scoped_start_values_and_refuses_what_it_cannot_run() {
    let dir = std::env::temp_dir().join(format!("ema-model-fmu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("libema_fmi.so");
    std::fs::write(&library, b"stand-in").unwrap();
    let config = dir.join("right.toml");
    std::fs::write(&config, "[right.prsm]\nclearance = 5e-5\n").unwrap();
    let pair = model("redundant_pair.toml");
    let out = dir.join("pair.fmu");
    let fmu = |extra: &[&str]| {
        let mut args = vec![
            "fmu",
            "--model",
            &pair,
            "--library",
            library.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        ema(&args)
    };
    let (code, stdout, err) = fmu(&["--config", config.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("of the model `redundant pair`"), "{stdout}");
    // The archive's entries are stored, so its model description is there as text.
    let archive = String::from_utf8_lossy(&std::fs::read(&out).unwrap()).into_owned();
    let start_of = |key: &str| {
        archive
            .lines()
            .find(|l| l.contains(&format!("name=\"{key}\"")))
            .unwrap_or_else(|| panic!("no variable {key}"))
            .to_owned()
    };
    assert!(start_of("right.prsm.clearance").contains("start=\"5e-5\""));
    assert!(start_of("left.prsm.clearance").contains("start=\"2e-6\""));
    assert!(start_of("left.rod_position").contains("causality=\"output\""));
    std::fs::remove_file(&out).unwrap();

    for (setting, expected) in [
        (
            "right.prsm.clearence=5e-5",
            "unknown parameter `right.prsm.clearence` (did you mean `right.prsm.clearance`?)",
        ),
        ("left.thermal.enabled=true", "left.thermal.enabled = true"),
    ] {
        let (code, _, err) = fmu(&["--set", setting]);
        assert_eq!(code, 1, "{setting}");
        assert!(err.contains(expected), "{setting}: {err}");
        assert!(!out.exists(), "{setting}");
    }
    std::fs::write(&config, "[right.prsm]\nclearence = 5e-5\n").unwrap();
    let (code, _, err) = fmu(&["--config", config.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("line 2") && err.contains("right.prsm.clearence"),
        "{err}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A chain whose parameter set has a name of its own: the report sweeps that set's keys
/// (`starboard.prsm.clearance`), not a key named after the chain, which no part reads.
#[test]
fn the_report_sweeps_a_chain_s_own_set_whatever_its_name() {
    let dir = std::env::temp_dir().join(format!("ema-starboard-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(model("redundant_pair.toml"))
        .unwrap()
        .replace(
            "name = \"right\"\ntype = \"drive_chain\"",
            "name = \"right\"\ntype = \"drive_chain\"\nparameters = \"starboard\"",
        )
        + "\n[sets.starboard]\n";
    let file = dir.join("pair.toml");
    std::fs::write(&file, text).unwrap();
    let report = dir.join("report");
    let (code, _, stderr) = ema(&[
        "report",
        "--model",
        file.to_str().unwrap(),
        "--out-dir",
        report.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let summary = std::fs::read_to_string(report.join("summary.md")).unwrap();
    assert!(summary.contains("starboard.prsm.clearance"), "{summary}");
    assert!(!summary.contains("right.prsm.clearance"), "{summary}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The reference and the pair declared block by block print the whole chains' figures: the
/// modes, and a step (the pair's with a right-chain jam and a left-chain key).
#[test]
fn chains_declared_block_by_block_give_the_whole_chains_figures() {
    for (apart, whole, extra) in [
        ("reference_blocks_apart.toml", "reference.toml", vec![]),
        (
            "redundant_pair_blocks_apart.toml",
            "redundant_pair.toml",
            vec![
                "--fault",
                "right.jam@0.15",
                "--set",
                "left.prsm.clearance=3e-5",
            ],
        ),
    ] {
        let (apart, whole) = (model(apart), model(whole));
        let mut step = vec!["simulate", "--scenario", "step", "--json"];
        step.extend(extra.iter().copied());
        for args in [vec!["modes", "--json"], step] {
            let run = |file: &str| {
                let mut with_model = args.clone();
                with_model.extend(["--model", file]);
                without_wall_time(json(&with_model))
            };
            let (a, w) = (run(&apart), run(&whole));
            assert_eq!(a, w, "{args:?} {apart}");
            assert!(a.as_object().is_some_and(|m| m.len() > 2), "{a}");
        }
    }
    // The keys are the whole pair's: `ema params` prints the same sets.
    let params = |file: &str| {
        let (code, printed, err) = ema(&["params", "--model", &model(file)]);
        assert_eq!(code, 0, "{err}");
        printed
    };
    assert_eq!(
        params("redundant_pair_blocks_apart.toml"),
        params("redundant_pair.toml")
    );
}

/// A block naming a chain the file does not have stops the command with the file's line, the
/// key and what is allowed, and prints nothing.
#[test]
fn a_block_of_no_chain_is_refused_at_its_key_before_anything_runs() {
    let text = std::fs::read_to_string(model("reference_blocks_apart.toml"))
        .unwrap()
        .replacen(
            "name = \"screw\"\ntype = \"screw_drive\"\nchain = \"\"",
            "name = \"screw\"\ntype = \"screw_drive\"\nchain = \"left\"",
            1,
        );
    let dir = std::env::temp_dir().join(format!("ema-blocks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("blocks.toml");
    std::fs::write(&path, &text).unwrap();
    let (code, out, err) = ema(&["modes", "--model", path.to_str().unwrap(), "--json"]);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(code, 1, "{out}");
    let line = text.lines().position(|l| l == "chain = \"left\"").unwrap() + 1;
    assert!(
        err.contains(&format!("line {line}, column 1, `part[4].chain`")),
        "{err}"
    );
    assert!(err.contains("a chain declared from its blocks"), "{err}");
    assert!(out.is_empty(), "{out}");
}

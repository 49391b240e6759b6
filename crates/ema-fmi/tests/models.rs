//! The FMU of any model through its safe API: the reference's model description is today's to
//! the byte and its model file gives the same FMU (variables and numbers); a model's FMU has
//! the model's names and every key of its parameter sets, Model Exchange's derivatives are
//! the design's, Co-Simulation reproduces ema's own step of the model file, start values are
//! per instance, and what the FMU cannot run is refused naming it.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::FmuError;
use ema_fmi::archive::write_fmu;
use ema_fmi::description::FmiVersion;
use ema_fmi::instance::{Instance, Interface, MODEL_FILE, PARAMETER_FILE};
use ema_fmi::model::FmuModel;
use ema_fmi::variables::{Catalogue, Layout, Role, Variability};
use ema_system::evaluation::EvaluationPath;
use ema_system::model_file::ModelFile;
use ema_system::{EmaParameters, Metrics, NoTrace, Scenario, SimulationOptions};
use std::io::Read;
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

fn file(name: &str) -> ModelFile {
    ModelFile::load(&models().join(name)).unwrap()
}

fn fmu_model(name: &str) -> FmuModel {
    let file = file(name);
    FmuModel::from_file(&file, file.parameters()).unwrap()
}

fn vr(fmu: &Instance, name: &str) -> u32 {
    fmu.catalogue()
        .by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// No two variables of `catalogue` share a value reference.
fn assert_unique_references(catalogue: &Catalogue) {
    let mut references: Vec<u32> = catalogue
        .variables()
        .iter()
        .map(|v| v.value_reference)
        .collect();
    let count = references.len();
    references.sort_unstable();
    references.dedup();
    assert_eq!(references.len(), count, "value references are unique");
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ema-fmi-models-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The reference's FMU is today's: its model description (every variable, value reference,
/// unit, start, bound and nominal, and the token) is the one the FMU had before any model
/// could be exported, kept in `tests/data`. `EMA_WRITE_GOLDEN=1` rewrites it, for a change
/// meant to reach every host.
#[test]
fn the_reference_model_description_is_today_s() {
    let golden =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/reference-model-description.xml");
    let version = env!("CARGO_PKG_VERSION");
    let written = Catalogue::new(&EmaParameters::default())
        .unwrap()
        .model_description(FmiVersion::V3)
        .replace(
            &format!("generationTool=\"ema-fmi {version}\" version=\"{version}\""),
            "generationTool=\"ema-fmi VERSION\" version=\"VERSION\"",
        );
    if std::env::var_os("EMA_WRITE_GOLDEN").is_some() {
        std::fs::write(&golden, &written).unwrap();
    }
    let expected = std::fs::read_to_string(&golden).unwrap();
    for (line, (a, b)) in written.lines().zip(expected.lines()).enumerate() {
        assert_eq!(a, b, "line {}", line + 1);
    }
    assert_eq!(written, expected);
}

/// `models/reference.toml` declares the reference to the bit, and its FMU is the reference's
/// through the same code: the same variables under the same value references (only the
/// inputs' descriptions, the names and the token say where it came from), the same
/// evaluation, and the same numbers to the bit in Co-Simulation and Model Exchange.
#[test]
fn the_reference_s_model_file_gives_the_reference_s_fmu() {
    let from_file = Catalogue::of(&fmu_model("reference.toml")).unwrap();
    let reference = Catalogue::new(&EmaParameters::default()).unwrap();
    assert_eq!(from_file.variables().len(), reference.variables().len());
    assert_eq!(from_file.layout(), Layout::REFERENCE);
    for (a, b) in from_file.variables().iter().zip(reference.variables()) {
        let mut a = a.clone();
        if matches!(a.role, Role::Input(_)) {
            a.description.clone_from(&b.description);
        }
        assert_eq!(&a, b);
    }
    assert_ne!(
        from_file.instantiation_token(),
        reference.instantiation_token()
    );

    let run = |source: FmuModel| {
        let mut fmu = Instance::of(Interface::CoSimulation, source).unwrap();
        assert_eq!(fmu.evaluation_path(), EvaluationPath::PinnedReference);
        fmu.enter_initialization(None, 0.0).unwrap();
        fmu.exit_initialization().unwrap();
        let command = vr(&fmu, "position_command");
        let mut states = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            fmu.set_float64(command, if k >= 100 { 1e-3 } else { 0.0 })
                .unwrap();
            fmu.do_step(t, 1e-3).unwrap();
            states.extend(fmu.continuous_states().iter().map(|x| x.to_bits()));
        }
        states
    };
    assert_eq!(
        run(fmu_model("reference.toml")),
        run(FmuModel::reference(&EmaParameters::default()))
    );

    let derivatives = |source: FmuModel| {
        let mut fmu = Instance::of(Interface::ModelExchange, source).unwrap();
        fmu.enter_initialization(None, 0.0).unwrap();
        fmu.exit_initialization().unwrap();
        fmu.enter_continuous_time_mode().unwrap();
        let x: Vec<f64> = (0..14).map(|i| 1e-4 * (i as f64 + 1.0)).collect();
        fmu.set_continuous_states(&x).unwrap();
        fmu.set_float64(vr(&fmu, "position_command"), 1e-3).unwrap();
        let d: Vec<u64> = fmu
            .derivatives()
            .unwrap()
            .iter()
            .map(|d| d.to_bits())
            .collect();
        d
    };
    assert_eq!(
        derivatives(fmu_model("reference.toml")),
        derivatives(FmuModel::reference(&EmaParameters::default()))
    );
}

/// The reference and the pair with their chains declared block by block give the whole
/// chains' FMUs: the same variables under the same value references, the same evaluation
/// path, and the same states to the bit over a Co-Simulation step response.
#[test]
fn chains_declared_block_by_block_give_the_whole_chains_fmus() {
    for (apart, whole, rod) in [
        (
            "reference_blocks_apart.toml",
            "reference.toml",
            "rod_position",
        ),
        (
            "redundant_pair_blocks_apart.toml",
            "redundant_pair.toml",
            "right.rod_position",
        ),
    ] {
        let (a, w) = (
            Catalogue::of(&fmu_model(apart)).unwrap(),
            Catalogue::of(&fmu_model(whole)).unwrap(),
        );
        assert_eq!(a.variables(), w.variables(), "{apart}");
        let run = |source: FmuModel| {
            let mut fmu = Instance::of(Interface::CoSimulation, source).unwrap();
            let path = fmu.evaluation_path();
            fmu.enter_initialization(None, 0.0).unwrap();
            fmu.exit_initialization().unwrap();
            let command = vr(&fmu, "position_command");
            let rod = vr(&fmu, rod);
            let mut states = Vec::new();
            for k in 0..200 {
                fmu.set_float64(command, if k >= 50 { 1e-3 } else { 0.0 })
                    .unwrap();
                fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap();
                states.extend(fmu.continuous_states().iter().map(|x| x.to_bits()));
            }
            (path, states, fmu.get_float64(rod).unwrap())
        };
        let (a, w) = (run(fmu_model(apart)), run(fmu_model(whole)));
        assert_eq!(a, w, "{apart}");
        assert!(a.2 > 1e-4, "{apart}: the rod moved {}", a.2);
    }
}

/// A model's variables are its names: every state (with its derivative), input and signal,
/// and every key of every parameter set, in the order of `ParameterSets::keys`, tunable
/// where the reference's key is.
#[test]
fn a_model_s_variables_are_its_names_and_every_key_of_its_sets() {
    for (name, states) in [("redundant_pair.toml", 26), ("direct_drive.toml", 14)] {
        let source = fmu_model(name);
        let catalogue = Catalogue::of(&source).unwrap();
        let model = source.design().model().unwrap();
        assert_eq!(catalogue.state_count(), states, "{name}");
        assert_eq!(model.state_count(), states, "{name}");
        let layout = catalogue.layout();
        for (i, state) in model.state_names().iter().enumerate() {
            let v = catalogue.by_name(state).unwrap();
            assert_eq!(v.value_reference, layout.states + i as u32);
            assert_eq!(v.causality, "output");
            let d = catalogue.by_name(&format!("der({state})")).unwrap();
            assert_eq!(d.value_reference, layout.derivatives + i as u32);
        }
        for signal in model.signal_names() {
            assert_eq!(catalogue.by_name(signal).unwrap().causality, "output");
        }
        for input in model.input_names() {
            let v = catalogue.by_name(input).unwrap();
            assert_eq!(v.causality, "input");
            assert!(v.unit.is_some(), "{input}");
        }
        let keys = source.parameters().keys();
        assert_eq!(catalogue.keys(), keys.as_slice(), "{name}");
        for (i, key) in keys.iter().enumerate() {
            let v = catalogue.by_name(key).unwrap();
            assert_eq!(v.value_reference, layout.parameters + i as u32, "{key}");
            assert_eq!(v.causality, "parameter");
            let local = catalogue.parameter_keys()[i].local.as_str();
            let reference = Catalogue::new(&EmaParameters::default()).unwrap();
            let twin = reference.by_name(local).unwrap();
            assert_eq!(v.variability, twin.variability, "{key}");
            assert_eq!(v.unit, twin.unit, "{key}");
        }
        let xml = catalogue.model_description(FmiVersion::V3);
        assert_eq!(
            xml.matches("<ContinuousStateDerivative ").count(),
            states,
            "{name}"
        );
        assert_unique_references(&catalogue);
    }
    let pair = Catalogue::of(&fmu_model("redundant_pair.toml")).unwrap();
    for name in [
        "left.rod_position",
        "right.rod_position",
        "surface_position",
        "left.transmission_force",
        "right.motor_current",
    ] {
        assert_eq!(pair.by_name(name).unwrap().causality, "output", "{name}");
    }
    let clearance = pair.by_name("right.prsm.clearance").unwrap();
    assert_eq!(clearance.unit.as_deref(), Some("m"));
    assert_eq!(clearance.min, Some(0.0));
    assert_eq!(clearance.variability, Variability::Fixed);
    let gain = pair.by_name("left.controller.position_gain").unwrap();
    assert_eq!(gain.variability, Variability::Tunable);
    // Each rotor's nominal is 1 mm of its own chain's travel: the direct drive's has no gear.
    let direct = Catalogue::of(&fmu_model("direct_drive.toml")).unwrap();
    let angle = |catalogue: &Catalogue, name: &str| catalogue.by_name(name).unwrap().nominal;
    let p = EmaParameters::default();
    assert_eq!(
        angle(&pair, "left.motor_angle"),
        Some(1e-3 / p.travel_per_motor_radian())
    );
    assert_eq!(
        angle(&direct, "motor_angle"),
        Some(1e-3 / direct_travel_per_radian(p.prsm.lead))
    );
}

/// Nut travel per motor radian with the motor on the screw.
fn direct_travel_per_radian(lead: f64) -> f64 {
    lead / std::f64::consts::TAU
}

/// Model Exchange hands the host the design's own derivatives, to the bit.
#[test]
fn model_exchange_derivatives_are_the_design_s() {
    for name in ["redundant_pair.toml", "direct_drive.toml"] {
        let source = fmu_model(name);
        let model = source.design().model().unwrap();
        let mut fmu = Instance::of(Interface::ModelExchange, source).unwrap();
        fmu.enter_initialization(None, 0.0).unwrap();
        fmu.exit_initialization().unwrap();
        fmu.enter_continuous_time_mode().unwrap();
        let n = model.state_count();
        let x: Vec<f64> = (0..n).map(|i| 1e-5 * (i as f64 + 1.0)).collect();
        fmu.set_continuous_states(&x).unwrap();
        fmu.set_float64(vr(&fmu, "position_command"), 1e-3).unwrap();
        fmu.set_float64(vr(&fmu, "external_force"), 250.0).unwrap();
        let mut u = vec![0.0; model.input_count()];
        for (slot, input) in u.iter_mut().zip(model.input_names()) {
            *slot = match input.as_str() {
                "position_command" => 1e-3,
                "external_force" => 250.0,
                _ => 0.0,
            };
        }
        let mut d = vec![0.0; n];
        let mut signals = vec![0.0; model.signal_count()];
        model.evaluate(&x, &u, &mut d, &mut signals);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(fmu.derivatives().unwrap()), bits(&d), "{name}");
        let last = model.signal_names().len() - 1;
        let signal = vr(&fmu, &model.signal_names()[last]);
        assert_eq!(fmu.get_float64(signal).unwrap(), signals[last], "{name}");
    }
}

/// The 1 mm step by Co-Simulation steps of 1 ms against ema's own run of the same model file
/// (the scenario runner `ema simulate` uses) at the same TR-BDF2 tolerances: the step lands
/// on a communication point, so only the tolerances and the 1 ms grid (the run also takes
/// its maximum at every accepted step) separate them.
#[test]
fn co_simulation_reproduces_ema_s_step_of_the_model_file() {
    for (name, rod) in [
        ("redundant_pair.toml", "left.rod_position"),
        ("direct_drive.toml", "rod_position"),
    ] {
        let source = fmu_model(name);
        let design = source.design().clone();
        let mut fmu = Instance::of(Interface::CoSimulation, source).unwrap();
        assert!(fmu.is_compiled(), "{name}: {:?}", fmu.evaluation_path());
        let rtol = 1e-7;
        fmu.set_float64(vr(&fmu, "solver.relative_tolerance"), rtol)
            .unwrap();
        fmu.set_float64(vr(&fmu, "solver.absolute_tolerance"), 1e-10)
            .unwrap();
        fmu.enter_initialization(None, 0.0).unwrap();
        fmu.exit_initialization().unwrap();
        let (command, surface, rod) = (
            vr(&fmu, "position_command"),
            vr(&fmu, "surface_position"),
            vr(&fmu, rod),
        );
        let h = 1e-3;
        let (mut peak, mut rod_peak): (f64, f64) = (0.0, 0.0);
        for k in 0..2000 {
            let t = k as f64 * h;
            fmu.set_float64(command, if k >= 100 { 1e-3 } else { 0.0 })
                .unwrap();
            fmu.do_step(t, h).unwrap();
            peak = peak.max(fmu.get_float64(surface).unwrap());
            rod_peak = rod_peak.max(fmu.get_float64(rod).unwrap());
        }
        let options = SimulationOptions {
            relative_tolerance: rtol,
            absolute_tolerance: 1e-10,
            ..SimulationOptions::trbdf2()
        };
        let run = ema_system::scenario::run_design_scenario(
            &design,
            Scenario::Step,
            None,
            &options,
            &mut NoTrace,
        )
        .unwrap();
        let Metrics::Step(step) = run.report.metrics else {
            panic!()
        };
        let overshoot = (peak - 1e-3) / 1e-3 * 100.0;
        eprintln!(
            "{name}: FMU overshoot {overshoot} %, ema {} %; rod peak {rod_peak} m",
            step.overshoot_percent
        );
        assert!(
            (overshoot - step.overshoot_percent).abs() < 1e-3 * step.overshoot_percent.abs(),
            "{name}: {overshoot} vs {}",
            step.overshoot_percent
        );
        assert!(rod_peak > 1e-3, "{name}: the rod follows the step");
    }
}

/// Start values are per instance: `right.prsm.clearance` reaches the shipped model file, the
/// model description and the instance, `left`'s stays; the FMU's resources hold the model
/// file alone and its token is the description's.
#[test]
fn start_values_are_per_instance_and_travel_in_the_model_file() {
    let pair = file("redundant_pair.toml");
    let sets = pair
        .parameters()
        .with_settings(&["right.prsm.clearance=5e-5"])
        .unwrap();
    let source = FmuModel::from_file(&pair, &sets).unwrap();
    let dir = scratch("start");
    let library = dir.join("libema_fmi.so");
    std::fs::write(&library, b"stand-in").unwrap();
    let out = dir.join("pair.fmu");
    write_fmu(
        &out,
        &source,
        &library,
        &ema_system::output::RunInputs::new(),
        FmiVersion::V3,
    )
    .unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let names: Vec<String> = zip.file_names().map(str::to_owned).collect();
    assert!(
        names.contains(&format!("resources/{MODEL_FILE}")),
        "{names:?}"
    );
    assert!(
        !names.contains(&format!("resources/{PARAMETER_FILE}")),
        "{names:?}"
    );
    let mut read = |name: &str| {
        let mut text = String::new();
        zip.by_name(name)
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        text
    };
    let description = read("modelDescription.xml");
    let shipped = read(&format!("resources/{MODEL_FILE}"));
    let start_of = |key: &str| {
        description
            .lines()
            .find(|l| l.contains(&format!("name=\"{key}\"")))
            .unwrap()
            .to_owned()
    };
    assert!(start_of("right.prsm.clearance").contains("start=\"5e-5\""));
    assert!(start_of("left.prsm.clearance").contains("start=\"2e-6\""));
    assert!(description.contains(&format!(
        "instantiationToken=\"{}\"",
        source.instantiation_token()
    )));

    let resources = dir.join("resources");
    std::fs::create_dir_all(&resources).unwrap();
    std::fs::write(resources.join(MODEL_FILE), &shipped).unwrap();
    let mut fmu = Instance::new(Interface::CoSimulation, Some(&resources)).unwrap();
    fmu.check_token(&source.instantiation_token()).unwrap();
    let other = fmu_model("redundant_pair.toml").instantiation_token();
    let error = fmu.check_token(&other).unwrap_err();
    assert!(matches!(error, FmuError::TokenMismatch { .. }), "{error}");
    assert_eq!(
        fmu.parameters().number("right.prsm.clearance").unwrap(),
        5e-5
    );
    assert_eq!(
        fmu.parameters().number("left.prsm.clearance").unwrap(),
        2e-6
    );
    // Set through FMI: the instance's sets change, the shared one's key stays its own.
    fmu.set_float64(vr(&fmu, "left.prsm.clearance"), 1e-5)
        .unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    assert_eq!(
        fmu.parameters().number("left.prsm.clearance").unwrap(),
        1e-5
    );
    assert_eq!(fmu.parameters().number("prsm.clearance").unwrap(), 2e-6);

    // Both kinds of resources at once: refused, not one of them taken.
    std::fs::write(resources.join(PARAMETER_FILE), "[prsm]\n").unwrap();
    let error = Instance::new(Interface::CoSimulation, Some(&resources)).unwrap_err();
    assert!(
        matches!(error, FmuError::AmbiguousResources { .. }),
        "{error}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What a model's FMU cannot take is refused naming the instance's key, its value and what
/// is allowed.
#[test]
fn a_model_s_bad_start_values_and_inputs_are_refused_naming_them() {
    let pair = file("redundant_pair.toml");
    let error = pair
        .parameters()
        .with_settings(&["right.prsm.clearance=-1"])
        .unwrap_err()
        .to_string();
    assert!(error.contains("right.prsm.clearance"), "{error}");
    assert!(error.contains("-1"), "{error}");
    let error = pair
        .parameters()
        .with_settings(&["right.prsm.clearence=1e-5"])
        .unwrap_err()
        .to_string();
    assert!(error.contains("right.prsm.clearance"), "{error}");

    // The winding's heating in any set: its states are not in the model description.
    let heated = pair
        .parameters()
        .with_settings(&["left.thermal.enabled=true"])
        .unwrap();
    let source = FmuModel::from_file(&pair, &heated).unwrap();
    let error = Instance::of(Interface::CoSimulation, source)
        .unwrap_err()
        .to_string();
    assert!(error.contains("left.thermal.enabled"), "{error}");
    let mut fmu = Instance::of(Interface::CoSimulation, fmu_model("redundant_pair.toml")).unwrap();
    let error = fmu
        .set_boolean(vr(&fmu, "right.thermal.enabled"), true)
        .unwrap_err()
        .to_string();
    assert!(error.contains("right.thermal.enabled = true"), "{error}");

    // A parameter out of range set through FMI: refused at initialisation, named.
    fmu.set_float64(vr(&fmu, "right.prsm.lead"), -1.0).unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    let error = fmu.exit_initialization().unwrap_err().to_string();
    assert!(error.contains("right.prsm.lead"), "{error}");

    // Inputs by their quantity.
    let mut fmu = Instance::of(Interface::CoSimulation, fmu_model("redundant_pair.toml")).unwrap();
    let error = fmu
        .set_float64(vr(&fmu, "position_command"), 11.0)
        .unwrap_err()
        .to_string();
    assert!(error.contains("position_command = 11"), "{error}");
    let error = fmu
        .set_float64(vr(&fmu, "external_force"), 1e12)
        .unwrap_err()
        .to_string();
    assert!(error.contains("external_force = 1e12"), "{error}");
}

/// A model too large for blocks of 100 value references (ten chains on one surface: 122
/// states) takes blocks of 1000, every reference unique, and steps.
#[test]
fn a_large_model_takes_larger_blocks_and_runs() {
    let mut text = String::from(
        "name = \"ten\"\n[[part]]\nname = \"surface\"\ntype = \"mass\"\nmass = \"structure.surface_mass\"\n",
    );
    for i in 0..10 {
        text.push_str(&format!(
            "[[part]]\nname = \"c{i}\"\ntype = \"drive_chain\"\nsurface = \"surface\"\n"
        ));
    }
    text.push_str("[[part]]\nname = \"aero\"\ntype = \"aerodynamic_load\"\nnode = \"surface\"\n");
    let ten = ModelFile::parse(&text, None).unwrap();
    let source = FmuModel::from_file(&ten, ten.parameters()).unwrap();
    let catalogue = Catalogue::of(&source).unwrap();
    assert_eq!(catalogue.state_count(), 122);
    let layout = catalogue.layout();
    assert_eq!(
        (layout.states, layout.parameters, layout.solver),
        (1000, 10_000, 11_000)
    );
    assert_unique_references(&catalogue);
    let mut fmu = Instance::of(Interface::CoSimulation, source).unwrap();
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    fmu.set_float64(vr(&fmu, "position_command"), 1e-4).unwrap();
    fmu.do_step(0.0, 0.01).unwrap();
    assert!(fmu.get_float64(vr(&fmu, "c9.rod_position")).unwrap() > 0.0);
}

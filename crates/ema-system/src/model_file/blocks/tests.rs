use crate::analysis::{LinearOptions, modes};
use crate::design::{BuildOptions, Design};
use crate::error::EmaError;
use crate::faults::{Fault, FaultSchedule};
use crate::model_file::{Block, ChainBlocks, ModelFile, PartKind};
use crate::parameters::EmaParameters;
use crate::scenario::{NoTrace, Scenario, SimulationOptions, run_design_scenario};
use std::path::Path;

fn shipped(name: &str) -> ModelFile {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(name);
    ModelFile::load(&path).unwrap()
}

fn model_text(design: &Design, options: &BuildOptions) -> String {
    format!("{:?}", design.build(options).unwrap().model)
}

/// Every build a run asks for: plain, with a fault on each chain, the winding's heating, the
/// energy audit and the meters.
fn every_build(chains: &[&str]) -> Vec<BuildOptions> {
    let faults: Vec<Fault> = chains
        .iter()
        .flat_map(|chain| {
            let prefix = if chain.is_empty() {
                String::new()
            } else {
                format!("{chain}.")
            };
            [
                format!("{prefix}jam@0.1"),
                format!("{prefix}position_sensor.frozen@0.2"),
                format!("{prefix}winding.phase_loss@0.3"),
            ]
        })
        .map(|f| Fault::parse(&f).unwrap())
        .collect();
    vec![
        BuildOptions::default(),
        BuildOptions {
            faults: FaultSchedule::new(faults).unwrap(),
            ..BuildOptions::default()
        },
        BuildOptions {
            thermal: true,
            energy_audit: true,
            meters: Some(0.95),
            ..BuildOptions::default()
        },
    ]
}

/// The reference with its blocks apart is the reference: the model of every build, and a
/// step's and the profile's metrics and the modes, equal to the bit.
#[test]
fn the_reference_with_its_blocks_apart_is_the_reference_to_the_bit() {
    let apart = shipped("reference_blocks_apart.toml");
    let whole = shipped("reference.toml");
    assert_eq!(apart.parameters(), whole.parameters());
    let reference = Design::reference(&EmaParameters::default());
    for options in every_build(&[""]) {
        let text = model_text(&apart.design(), &options);
        assert_eq!(text, model_text(&whole.design(), &options), "{options:?}");
        assert_eq!(text, model_text(&reference, &options), "{options:?}");
    }
    let declared = apart.design().build(&BuildOptions::default()).unwrap();
    assert_eq!(declared.chains.len(), 1);
    assert_eq!(declared.chains[0].scope, "");
    assert_eq!(
        declared.model.state_names(),
        crate::reference_model(&EmaParameters::default())
            .unwrap()
            .0
            .state_names()
    );

    let options = SimulationOptions::default();
    for scenario in [Scenario::Step, Scenario::Profile] {
        let run = |design: &Design| {
            run_design_scenario(design, scenario, None, &options, &mut NoTrace).unwrap()
        };
        let (a, r) = (run(&apart.design()), run(&reference));
        assert_eq!(a.report.metrics, r.report.metrics, "{scenario:?}");
        assert_eq!(a.report.statistics, r.report.statistics, "{scenario:?}");
        assert_eq!(a.chains, r.chains, "{scenario:?}");
        assert_eq!(a.path, r.path, "{scenario:?}");
    }
    let modes_of = |design: &Design| {
        format!(
            "{:?}",
            modes(&design.model().unwrap(), &LinearOptions::default()).unwrap()
        )
    };
    assert_eq!(modes_of(&apart.design()), modes_of(&reference));
}

#[test]
fn the_pair_with_its_blocks_apart_is_the_pair_to_the_bit() {
    let apart = shipped("redundant_pair_blocks_apart.toml");
    let whole = shipped("redundant_pair.toml");
    assert_eq!(apart.parameters(), whole.parameters());
    for options in every_build(&["left", "right"]) {
        assert_eq!(
            model_text(&apart.design(), &options),
            model_text(&whole.design(), &options),
            "{options:?}"
        );
    }
    let right = apart.parts().iter().find(|p| p.name == "right").unwrap();
    assert_eq!(
        right.kind,
        PartKind::DriveChain {
            kind: crate::ChainKind::Geared,
            blocks: Some(ChainBlocks {
                motor: "right_motor".into(),
                controller: "right_controller".into(),
                screw_drive: "right_screw".into(),
            }),
            set: "right".into(),
            surface: Some("surface".into()),
            command: "position_command".into(),
            command_rate: "command_rate".into(),
        }
    );
    // A fault on a chain that is not there is refused by the same mechanism as for whole
    // chains, naming the chains.
    let options = BuildOptions {
        faults: FaultSchedule::new(vec![Fault::parse("rigth.jam@0.1").unwrap()]).unwrap(),
        ..BuildOptions::default()
    };
    let error = apart.design().build(&options).unwrap_err().to_string();
    assert!(error.contains("did you mean `right`"), "{error}");
}

/// One chain on its own surface, blocks apart, as the error tests' starting point.
const CHAIN: &str = r#"name = "blocks"
[[part]]
name = "left"
type = "chain"

[[part]]
name = "left_motor"
type = "motor"
chain = "left"

[[part]]
name = "left_controller"
type = "controller"
chain = "left"
drives = "left_motor"

[[part]]
name = "left_screw"
type = "screw_drive"
chain = "left"
driven_by = "left_motor"

[[part]]
name = "aero"
type = "aerodynamic_load"
node = "left.surface"
"#;

/// The same chain declared whole.
const WHOLE: &str = r#"name = "blocks"
[[part]]
name = "left"
type = "drive_chain"

[[part]]
name = "aero"
type = "aerodynamic_load"
node = "left.surface"
"#;

fn edited(from: &str, to: &str) -> String {
    assert!(CHAIN.contains(from), "{from}");
    CHAIN.replacen(from, to, 1)
}

/// The error of `text`: its message, line and key.
fn refusal(text: &str) -> (String, Option<usize>, String) {
    let error = ModelFile::parse(text, Some(Path::new("m.toml"))).unwrap_err();
    match &error {
        EmaError::ModelFile { line, key, .. } => (error.to_string(), *line, key.clone()),
        other => panic!("not located: {other}"),
    }
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn a_chain_of_blocks_is_its_whole_chain_and_a_direct_drive_its_direct_chain() {
    let model = |text: &str| {
        format!(
            "{:?}",
            ModelFile::parse(text, None)
                .unwrap()
                .design()
                .model()
                .unwrap()
        )
    };
    assert_eq!(model(CHAIN), model(WHOLE));
    let direct = edited(
        "driven_by = \"left_motor\"\n\n[[part]]\nname = \"aero\"",
        "driven_by = \"left_motor\"\nkind = \"direct\"\n\n[[part]]\nname = \"aero\"",
    );
    let whole_direct = WHOLE.replacen(
        "type = \"drive_chain\"",
        "type = \"drive_chain\"\nkind = \"direct\"",
        1,
    );
    assert_eq!(model(&direct), model(&whole_direct));
    assert_ne!(model(&direct), model(CHAIN));
    // Blocks in the chain's scope, named `left.…`, and without the optional `motor` keys.
    let scoped = CHAIN
        .replace("name = \"left_", "name = \"left.")
        .replace("drives = \"left_motor\"\n", "")
        .replace("driven_by = \"left_motor\"\n", "");
    let file = ModelFile::parse(&scoped, None).unwrap();
    assert_eq!(
        format!("{:?}", file.design().model().unwrap()),
        model(WHOLE)
    );
    let motor = file
        .parts()
        .iter()
        .find(|p| p.name == "left.motor")
        .unwrap();
    assert_eq!(
        motor.kind,
        PartKind::Block {
            block: Block::Motor,
            chain: "left".into(),
            motor: None
        }
    );
}

#[test]
fn a_blocks_sections_override_its_chains_set() {
    let with_blocks = edited(
        "driven_by = \"left_motor\"\n\n[[part]]\nname = \"aero\"",
        "driven_by = \"left_motor\"\nprsm = { clearance = 5e-5 }\n\n[[part]]\nname = \"aero\"",
    )
    .replacen(
        "chain = \"left\"\ndrives = \"left_motor\"\n",
        "chain = \"left\"\ndrives = \"left_motor\"\n[part.controller]\nposition_sensor = \"lvdt\"\n",
        1,
    )
    .replacen(
        "type = \"motor\"\nchain = \"left\"\n",
        "type = \"motor\"\nchain = \"left\"\nmotor.torque_constant = 0.5\n",
        1,
    );
    let whole = WHOLE.replacen(
        "[[part]]",
        "[sets.left.prsm]\nclearance = 5e-5\n[sets.left.controller]\nposition_sensor = \
         \"lvdt\"\n[sets.left.motor]\ntorque_constant = 0.5\n\n[[part]]",
        1,
    );
    let (apart, whole) = (
        ModelFile::parse(&with_blocks, None).unwrap(),
        ModelFile::parse(&whole, None).unwrap(),
    );
    assert_eq!(apart.parameters(), whole.parameters());
    let sets = apart.parameters();
    assert_eq!(sets.number("left.prsm.clearance").unwrap(), 5e-5);
    assert_eq!(sets.number("left.motor.torque_constant").unwrap(), 0.5);
    assert_eq!(
        sets.get("left").unwrap().controller.position_sensor,
        ema_control::PositionSensor::Lvdt
    );
    assert_eq!(
        sets.number("prsm.clearance").unwrap(),
        EmaParameters::default().prsm.clearance
    );
    assert_eq!(
        format!("{:?}", apart.design().model().unwrap()),
        format!("{:?}", whole.design().model().unwrap())
    );
    // The chain's keys act as a whole chain's.
    apart
        .design()
        .check_key_acts("left.prsm.clearance")
        .unwrap();
    // Written out alone, the sets in full, it reads back to the same model.
    let mut changed = sets.clone();
    changed.apply_setting("left.prsm.clearance=7e-5").unwrap();
    let alone = apart.self_contained(&changed).unwrap();
    assert_eq!(alone.parameters(), &changed);
    assert_eq!(
        format!("{:?}", alone.design().model().unwrap()),
        format!(
            "{:?}",
            apart.design().with_parameters(changed).model().unwrap()
        )
    );

    // Out of range, or no key of the section: at the block's field, the key scoped.
    let bad = with_blocks.replacen("clearance = 5e-5", "clearance = -1.0", 1);
    let (message, line, key) = refusal(&bad);
    assert_eq!(line, Some(line_of(&bad, "clearance = -1.0")), "{message}");
    assert_eq!(key, "part[4].prsm.clearance");
    assert!(message.contains("left.prsm.clearance"), "{message}");
    let bad = with_blocks.replacen("clearance = 5e-5", "clearence = 5e-5", 1);
    let (message, _, _) = refusal(&bad);
    assert!(message.contains("clearance"), "{message}");
}

#[test]
fn a_block_reads_its_own_sections_only() {
    let text = edited(
        "type = \"motor\"\nchain = \"left\"\n",
        "type = \"motor\"\nchain = \"left\"\n[part.prsm]\nclearance = 1e-5\n",
    );
    let (message, line, key) = refusal(&text);
    assert_eq!(key, "part[2].prsm");
    assert_eq!(line, Some(line_of(&text, "[part.prsm]")), "{message}");
    assert!(message.contains("chain, motor, thermal"), "{message}");

    let text = edited(
        "type = \"screw_drive\"\n",
        "type = \"screw_drive\"\nkind = \"direct\"\ngear = { ratio = 3.0 }\n",
    );
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[4].gear");
    assert!(message.contains("direct drive"), "{message}");

    let text = edited("type = \"screw_drive\"\n", "type = \"screw_driv\"\n");
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[4].type");
    assert!(message.contains("did you mean `screw_drive`"), "{message}");

    let text = edited(
        "type = \"screw_drive\"\n",
        "type = \"screw_drive\"\nkidn = \"direct\"\n",
    );
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[4].kidn");
    assert!(message.contains("did you mean `kind`"), "{message}");

    // A chain of blocks takes its kind from its screw drive.
    let text = edited(
        "type = \"chain\"\n",
        "type = \"chain\"\nkind = \"direct\"\n",
    );
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[1].kind");
    assert!(message.contains("a `chain` part"), "{message}");
}

#[test]
fn blocks_outside_a_chain_twice_in_one_or_wired_across_chains_are_refused() {
    // Not connected: no `chain`, or one that is not a chain of blocks.
    let text = edited(
        "type = \"controller\"\nchain = \"left\"\n",
        "type = \"controller\"\n",
    );
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[3]");
    assert!(message.contains("`chain`"), "{message}");
    let text = edited(
        "type = \"controller\"\nchain = \"left\"",
        "type = \"controller\"\nchain = \"lfet\"",
    );
    let (message, line, key) = refusal(&text);
    assert_eq!(key, "part[3].chain");
    assert_eq!(line, Some(line_of(&text, "lfet")), "{message}");
    assert!(message.contains("did you mean `left`"), "{message}");
    let text = CHAIN.replacen("type = \"chain\"", "type = \"drive_chain\"", 1);
    let (message, _, key) = refusal(&text);
    assert_eq!(key, "part[2].chain");
    assert!(message.contains("declared whole"), "{message}");

    // Two motors in one chain.
    let text = edited(
        "[[part]]\nname = \"aero\"",
        "[[part]]\nname = \"spare_motor\"\ntype = \"motor\"\nchain = \"left\"\n\n[[part]]\nname = \"aero\"",
    );
    let (message, line, key) = refusal(&text);
    assert_eq!(key, "part[5].chain");
    assert_eq!(line, Some(line_of(&text, "spare_motor") + 2), "{message}");
    assert!(
        message.contains("line 6 declares the motor `left_motor`"),
        "{message}"
    );

    // A chain missing a block.
    let text = edited(
        "[[part]]\nname = \"left_screw\"\ntype = \"screw_drive\"\nchain = \"left\"\ndriven_by = \"left_motor\"\n\n",
        "",
    );
    let (message, line, key) = refusal(&text);
    assert_eq!(key, "part[1].name");
    assert_eq!(line, Some(3), "{message}");
    assert!(message.contains("has no screw_drive"), "{message}");

    // A block wired to the motor of another chain.
    let (left, aero) = CHAIN.split_at(CHAIN.find("[[part]]\nname = \"aero\"").unwrap());
    let right = left
        .replacen("name = \"blocks\"\n", "", 1)
        .replace("left", "right")
        .replacen(
            "driven_by = \"right_motor\"",
            "driven_by = \"left_motor\"",
            1,
        );
    let pair = format!("{left}{right}{aero}");
    let (message, _, key) = refusal(&pair);
    assert_eq!(key, "part[8].driven_by");
    assert!(
        message.contains("`left_motor` is the motor of the chain `left`"),
        "{message}"
    );

    // What the modelling layer refuses is not a block's, whose name names no quantity (the
    // motor block `motor` is not the alias target `motor_curent`).
    let text = shipped("reference_blocks_apart.toml").text().replacen(
        "\"motor_current\"",
        "\"motor_curent\"",
        1,
    );
    let error = ModelFile::parse(&text, None).unwrap_err();
    assert!(
        matches!(error, EmaError::ModelFile { line: None, .. }),
        "{error}"
    );
    assert!(
        error.to_string().contains("did you mean `motor_current`"),
        "{error}"
    );

    // A chain declared below its blocks.
    let text = CHAIN.replacen("[[part]]\nname = \"left\"\ntype = \"chain\"\n\n", "", 1)
        + "\n[[part]]\nname = \"left\"\ntype = \"chain\"\n";
    let (message, _, _) = refusal(&text);
    assert!(message.contains("further down"), "{message}");
}

#[test]
fn a_block_overrides_no_set_another_chain_reads() {
    let pair = shipped("redundant_pair_blocks_apart.toml");
    let text = pair
        .text()
        .replacen(
            "name = \"right\"\ntype = \"chain\"\n",
            "name = \"right\"\ntype = \"chain\"\nparameters = \"left\"\n",
            1,
        )
        .replacen(
            "chain = \"right\"\ndriven_by = \"right_motor\"\n\n[[part]]\nname = \"aero\"",
            "chain = \"right\"\ndriven_by = \"right_motor\"\nprsm = { clearance = 5e-5 }\n\n[[part]]\nname = \"aero\"",
            1,
        );
    let (message, _, key) = refusal(&text);
    assert!(key.ends_with(".prsm.clearance"), "{key}");
    assert!(
        message.contains("the chain `left` reads it too"),
        "{message}"
    );
}

fn models_doc() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/models.md"))
        .unwrap()
}

/// docs/models.md names every part type and key, and its chain of blocks reads as it says.
#[test]
fn the_documentation_names_every_type_and_key_and_its_example_reads() {
    let doc = models_doc();
    for (kind, keys) in crate::model_file::PART_TYPES {
        assert!(doc.contains(&format!("`{kind}`")), "{kind}");
        for key in keys {
            assert!(doc.contains(&format!("`{key}`")), "{kind}: {key}");
        }
    }
    let start = doc
        .find("The right chain of a pair, block by block")
        .unwrap();
    let block = &doc[start..];
    let block = &block[block.find("```toml\n").unwrap() + 8..];
    let block = &block[..block.find("```").unwrap()];
    let text = format!(
        "[[part]]\nname = \"surface\"\ntype = \"mass\"\nmass = \"structure.surface_mass\"\n\n\
         [[part]]\nname = \"left\"\ntype = \"drive_chain\"\nsurface = \"surface\"\n\n{block}\n\
         [[part]]\nname = \"aero\"\ntype = \"aerodynamic_load\"\nnode = \"surface\"\n"
    );
    let file = ModelFile::parse(&text, None).unwrap();
    let sets = file.parameters();
    assert_eq!(sets.number("right.prsm.clearance").unwrap(), 5e-5);
    assert_eq!(
        sets.get("right").unwrap().controller.position_sensor,
        ema_control::PositionSensor::Lvdt
    );
    assert_eq!(sets.get("left").unwrap(), &EmaParameters::default());
    let model = file.design().model().unwrap();
    assert!(model.quantity("right.transmission_force").is_ok());
    assert_eq!(model.state_count(), 2 + 2 * 12);
}

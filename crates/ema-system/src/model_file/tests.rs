use super::*;
use crate::error::EmaError;
use crate::parameters::EmaParameters;
use std::path::Path;

/// The pair, as the tests' starting point.
const PAIR: &str = r#"name = "pair"
[sets.left.prsm]
clearance = 2e-5

[[part]]
name = "surface"
type = "mass"
mass = "structure.surface_mass"

[[part]]
name = "left"
type = "drive_chain"
surface = "surface"

[[part]]
name = "right"
type = "drive_chain"
surface = "surface"

[[part]]
name = "aero"
type = "aerodynamic_load"
node = "surface"
"#;

/// The error of `text`, its message, and where it says it is.
fn refusal(text: &str) -> (String, Option<usize>, Option<usize>, String) {
    let error = ModelFile::parse(text, Some(Path::new("m.toml"))).unwrap_err();
    let message = error.to_string();
    match error {
        EmaError::ModelFile {
            line, column, key, ..
        } => (message, line, column, key),
        other => panic!("not located: {other}"),
    }
}

fn edited(from: &str, to: &str) -> String {
    assert!(PAIR.contains(from), "{from}");
    PAIR.replacen(from, to, 1)
}

/// The line of the first occurrence of `needle` in `text`, 1-based.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn the_pair_reads_with_a_set_per_chain() {
    let file = ModelFile::parse(PAIR, None).unwrap();
    let sets = file.parameters();
    assert_eq!(sets.scopes().collect::<Vec<_>>(), ["", "left", "right"]);
    assert_eq!(sets.number("left.prsm.clearance").unwrap(), 2e-5);
    assert_eq!(
        sets.number("right.prsm.clearance").unwrap(),
        EmaParameters::default().prsm.clearance
    );
    let design = file.design();
    design.check_key_acts("left.prsm.clearance").unwrap();
    design.check_key_acts("structure.surface_inertia").unwrap();
    assert!(design.check_key_acts("prsm.clearance").is_err());
    let model = design.model().unwrap();
    assert_eq!(
        model.input_names(),
        ["position_command", "command_rate", "external_force"]
    );
}

#[test]
fn syntax_errors_and_unknown_keys_are_located_with_the_nearest_name() {
    let (message, line, column, _) = refusal("name = \"x\"\n[[part]]\nname = \n");
    assert_eq!(line, Some(3), "{message}");
    assert!(column.is_some(), "{message}");
    assert!(
        message.starts_with("model file m.toml, line 3"),
        "{message}"
    );

    let text = edited("type = \"drive_chain\"", "type = \"drive_chian\"");
    let (message, line, _, key) = refusal(&text);
    assert_eq!(line, Some(line_of(&text, "drive_chian")), "{message}");
    assert_eq!(key, "part[2].type");
    assert!(message.contains("did you mean `drive_chain`"), "{message}");

    let text = edited("surface = \"surface\"", "surfce = \"surface\"");
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[2].surfce");
    assert!(message.contains("did you mean `surface`"), "{message}");

    let (message, _, _, _) = refusal(&format!("nmae = \"x\"\n{PAIR}"));
    assert!(message.contains("did you mean `name`"), "{message}");

    let text = edited(
        "mass = \"structure.surface_mass\"",
        "mass = \"structure.surface_mas\"",
    );
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[1].mass");
    assert!(
        message.contains("did you mean `structure.surface_mass`"),
        "{message}"
    );
}

#[test]
fn connections_to_missing_or_later_nodes_are_refused() {
    let text = edited("node = \"surface\"", "node = \"surfac\"");
    let (message, line, _, key) = refusal(&text);
    assert_eq!(key, "part[4].node");
    assert_eq!(line, Some(line_of(&text, "surfac\"")));
    assert!(message.contains("did you mean `surface`"), "{message}");

    // The surface declared after the chains that drive it.
    let text = PAIR.replacen(
        "[[part]]\nname = \"surface\"\ntype = \"mass\"\nmass = \"structure.surface_mass\"\n\n",
        "",
        1,
    ) + "\n[[part]]\nname = \"surface\"\ntype = \"mass\"\nmass = 22.0\n";
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[1].surface");
    assert!(message.contains("further down"), "{message}");

    let text = format!(
        "{PAIR}\n[[part]]\nname = \"strut\"\ntype = \"spring_damper\"\nfrom = \"surface\"\n\
         to = \"surface\"\nstiffness = 1e6\n"
    );
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[5].to");
    assert!(message.contains("itself"), "{message}");
}

#[test]
fn duplicate_names_bad_sets_and_misplaced_scopes_are_refused() {
    let text = edited("name = \"right\"", "name = \"left\"");
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[3].name");
    assert!(message.contains("declares `left` already"), "{message}");

    let text = edited(
        "name = \"right\"\ntype = \"drive_chain\"",
        "name = \"prsm\"\ntype = \"drive_chain\"",
    );
    let (message, _, _, _) = refusal(&text);
    assert!(message.contains("parameter section"), "{message}");

    let text = edited(
        "name = \"right\"\ntype = \"drive_chain\"",
        "name = \"right\"\ntype = \"drive_chain\"\nparameters = \"lef\"",
    );
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[3].parameters");
    assert!(message.contains("`left`"), "{message}");

    // A part in a chain's scope must follow its chain.
    let text = edited("name = \"aero\"", "name = \"left.aero\"");
    let (message, _, _, key) = refusal(&text);
    assert_eq!(key, "part[4].name");
    assert!(message.contains("follows its chain `left`"), "{message}");
}

#[test]
fn parameter_values_out_of_range_are_located_and_scoped() {
    let text = edited("clearance = 2e-5", "clearance = -1.0");
    let (message, line, _, key) = refusal(&text);
    assert_eq!(line, Some(line_of(&text, "clearance = -1.0")));
    assert_eq!(key, "sets.left.prsm.clearance");
    assert!(message.contains("left.prsm.clearance"), "{message}");

    let text = edited("clearance = 2e-5", "clearence = 2e-5");
    let (message, _, _, _) = refusal(&text);
    assert!(message.contains("clearance"), "{message}");

    let text = edited("mass = \"structure.surface_mass\"", "mass = -3.0");
    let (message, line, _, key) = refusal(&text);
    assert_eq!(key, "part[1].mass");
    assert_eq!(line, Some(line_of(&text, "mass = -3.0")));
    assert!(message.contains("`surface.mass` = -3"), "{message}");
}

#[test]
fn what_the_modelling_layer_refuses_is_located_at_its_part() {
    // A top-level chain declares its own `surface`: a mass of that name clashes with it.
    let text = "[[part]]\nname = \"surface\"\ntype = \"mass\"\nmass = 10.0\n\n\
                [[part]]\nname = \"\"\ntype = \"drive_chain\"\n";
    let (message, line, _, _) = refusal(text);
    assert!(message.contains("surface"), "{message}");
    assert_eq!(line, Some(2), "{message}");
}

#[test]
fn a_set_reads_a_parameter_file_relative_to_the_model_file() {
    let dir = std::env::temp_dir().join(format!("ema-model-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("stiff.toml"),
        "[structure]\ntransmission_stiffness = 3e8\n",
    )
    .unwrap();
    let model = dir.join("pair.toml");
    std::fs::write(
        &model,
        PAIR.replacen(
            "[sets.left.prsm]",
            "[sets.left]\nfile = \"stiff.toml\"\n[sets.left.prsm]",
            1,
        ),
    )
    .unwrap();
    let file = ModelFile::load(&model).unwrap();
    assert_eq!(
        file.parameters()
            .number("left.structure.transmission_stiffness")
            .unwrap(),
        3e8
    );
    assert_eq!(
        file.parameters().number("left.prsm.clearance").unwrap(),
        2e-5
    );
    std::fs::write(
        &model,
        PAIR.replacen(
            "[sets.left.prsm]",
            "[sets.left]\nfile = \"missing.toml\"\n[sets.left.prsm]",
            1,
        ),
    )
    .unwrap();
    let message = ModelFile::load(&model).unwrap_err().to_string();
    assert!(message.contains("missing.toml"), "{message}");
    assert!(message.contains("sets.left.file"), "{message}");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The units of both model descriptions: every variable's unit (and display unit) is one the
//! description defines, from the one table, with the base-unit exponents its quantity has;
//! and FMI 2.0 and 3.0 describe the same variables with the same units, starts and bounds.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::description::FmiVersion;
use ema_fmi::model::FmuModel;
use ema_fmi::units;
use ema_fmi::variables::{Catalogue, format_f64};
use ema_system::EmaParameters;
use ema_system::model_file::ModelFile;
use std::collections::BTreeMap;
use std::path::Path;

fn catalogues() -> Vec<(&'static str, Catalogue)> {
    let file = ModelFile::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/redundant_pair.toml"),
    )
    .unwrap();
    let pair = FmuModel::from_file(&file, file.parameters()).unwrap();
    vec![
        (
            "reference",
            Catalogue::new(&EmaParameters::default()).unwrap(),
        ),
        ("redundant pair", Catalogue::of(&pair).unwrap()),
    ]
}

/// The value of `attribute` in an XML start tag.
fn attribute(tag: &str, attribute: &str) -> Option<String> {
    let tag = format!(" {tag}");
    let start = tag.find(&format!(" {attribute}=\""))? + attribute.len() + 3;
    tag[start..].split('"').next().map(str::to_owned)
}

/// Every `key="value"` of a piece of XML, in order (later ones win).
fn attributes(xml: &str) -> BTreeMap<String, String> {
    let mut found = BTreeMap::new();
    for (i, _) in xml.match_indices("=\"") {
        let key = xml[..i]
            .rsplit(|c: char| c.is_whitespace() || c == '<')
            .next()
            .unwrap_or_default();
        let value = xml[i + 2..].split('"').next().unwrap_or_default();
        found.insert(key.to_owned(), value.to_owned());
    }
    found
}

/// The description's units: name → (base-unit exponents as written, display unit names).
fn defined_units(xml: &str) -> BTreeMap<String, (String, Vec<String>)> {
    let section = xml
        .split("<UnitDefinitions>")
        .nth(1)
        .and_then(|rest| rest.split("</UnitDefinitions>").next())
        .unwrap();
    let mut units = BTreeMap::new();
    for unit in section.split("<Unit ").skip(1) {
        let name = attribute(unit, "name").unwrap();
        let base = unit
            .split("<BaseUnit")
            .nth(1)
            .and_then(|b| b.split("/>").next())
            .unwrap()
            .trim()
            .to_owned();
        let display = unit
            .split("<DisplayUnit ")
            .skip(1)
            .map(|d| attribute(d, "name").unwrap())
            .collect();
        units.insert(name, (base, display));
    }
    units
}

#[test]
fn every_variable_s_unit_is_defined_in_both_descriptions() {
    for (model, catalogue) in catalogues() {
        for version in [FmiVersion::V2, FmiVersion::V3] {
            let xml = catalogue.model_description(version);
            let defined = defined_units(&xml);
            let mut seen = 0;
            for line in xml.lines().filter(|l| l.contains(" unit=\"")) {
                let unit = attribute(line, "unit").unwrap();
                let (_, display) = defined
                    .get(&unit)
                    .unwrap_or_else(|| panic!("{model} {version:?}: `{unit}` not defined"));
                if let Some(shown) = attribute(line, "displayUnit") {
                    assert!(display.contains(&shown), "{model}: {line}");
                }
                seen += 1;
            }
            let with_units = catalogue
                .variables()
                .iter()
                .filter(|v| v.unit.is_some())
                .count();
            assert_eq!(seen, with_units, "{model} {version:?}");
            // Only the units used, each once, and none spelt with an ASCII exponent.
            for name in defined.keys() {
                assert!(
                    catalogue
                        .variables()
                        .iter()
                        .any(|v| v.unit.as_deref() == Some(name.as_str())),
                    "{name}"
                );
                assert!(!name.ends_with("s2"), "{name}");
            }
        }
    }
}

#[test]
fn known_quantities_have_their_base_unit_exponents_in_both_descriptions() {
    let (_, catalogue) = catalogues().remove(0);
    // Variable, its unit, and the BaseUnit element its quantity has in SI.
    let known = [
        ("external_force", "N", "kg=\"1\" m=\"1\" s=\"-2\""),
        (
            "motor.torque_constant",
            "N·m/A",
            "kg=\"1\" m=\"2\" s=\"-2\" A=\"-1\"",
        ),
        (
            "motor.resistance",
            "Ω",
            "kg=\"1\" m=\"2\" s=\"-3\" A=\"-2\"",
        ),
        (
            "motor.inductance",
            "H",
            "kg=\"1\" m=\"2\" s=\"-2\" A=\"-2\"",
        ),
        ("prsm.contact_stiffness", "N/m", "kg=\"1\" s=\"-2\""),
        ("der(rod_velocity)", "m/s²", "m=\"1\" s=\"-2\""),
        ("der(motor_speed)", "rad/s²", "s=\"-2\" rad=\"1\""),
        ("voltage", "V", "kg=\"1\" m=\"2\" s=\"-3\" A=\"-1\""),
        (
            "thermal.ambient_temperature",
            "°C",
            "K=\"1\" offset=\"273.15\"",
        ),
    ];
    for version in [FmiVersion::V2, FmiVersion::V3] {
        let defined = defined_units(&catalogue.model_description(version));
        for (variable, unit, base) in known {
            assert_eq!(
                catalogue.by_name(variable).unwrap().unit.as_deref(),
                Some(unit),
                "{variable}"
            );
            assert_eq!(defined[unit].0, base, "{variable} in {version:?}");
        }
        // Display units engineers read: positions in mm, speeds in rpm, forces in kN.
        assert!(defined["m"].1.contains(&"mm".to_owned()));
        assert!(defined["m/s"].1.contains(&"mm/s".to_owned()));
        assert!(defined["rad/s"].1.contains(&"rpm".to_owned()));
        assert!(defined["rad"].1.contains(&"deg".to_owned()));
        assert!(defined["N"].1.contains(&"kN".to_owned()));
    }
    assert_eq!(units::display_unit("m"), Some("mm"));
}

/// Every variable of a description by name, with its attributes (those of FMI 2.0's type
/// element and FMI 3.0's `Start` element merged in), without `derivative` (an index in 2.0,
/// a value reference in 3.0).
fn described(xml: &str, version: FmiVersion) -> BTreeMap<String, BTreeMap<String, String>> {
    let section = xml
        .split("<ModelVariables>")
        .nth(1)
        .and_then(|rest| rest.split("</ModelVariables>").next())
        .unwrap();
    let pieces: Vec<&str> = match version {
        FmiVersion::V2 => section.split("<ScalarVariable ").skip(1).collect(),
        FmiVersion::V3 => section
            .split("\n    <")
            .skip(1)
            .filter(|piece| !piece.starts_with('/'))
            .collect(),
    };
    pieces
        .into_iter()
        .map(|piece| {
            let mut found = attributes(piece);
            if let Some(value) = found.remove("value") {
                found.insert("start".into(), value);
            }
            found.remove("derivative");
            (found["name"].clone(), found)
        })
        .collect()
}

#[test]
fn fmi_2_and_3_describe_the_same_variables() {
    for (model, catalogue) in catalogues() {
        let two = described(&catalogue.model_description(FmiVersion::V2), FmiVersion::V2);
        let three = described(&catalogue.model_description(FmiVersion::V3), FmiVersion::V3);
        assert_eq!(two.len(), catalogue.variables().len(), "{model}");
        assert_eq!(two, three, "{model}");
        let clearance = two.get("prsm.clearance").or(two.get("left.prsm.clearance"));
        let clearance = clearance.unwrap();
        assert_eq!(clearance["unit"], "m");
        assert_eq!(clearance["displayUnit"], "mm");
        assert_eq!(clearance["min"], "0.0");
    }
}

/// Every state's and signal's unit is that of the quantity the model declared it with (not
/// one guessed from its name), and a derivative's base-unit exponents are its state's less
/// one in seconds. The controller's integrators hold the terms their loops add to their
/// outputs (`i_pre = Kv·(ωd − ωm) + zv`, `v_pre = Kip·(id − i) + zi`), so they carry the
/// current demand's and the voltage's units.
#[test]
fn states_and_signals_carry_their_declared_quantities_units() {
    let (_, catalogue) = catalogues().remove(0);
    let model = ema_system::Design::reference(&EmaParameters::default())
        .model()
        .unwrap();
    let described =
        |unit: &ema_solver::params::Unit| (!unit.is_dimensionless()).then(|| unit.name.to_owned());
    for (state, info) in model.states().iter().enumerate() {
        let variable = catalogue.by_name(&info.name).unwrap();
        assert_eq!(variable.unit, described(&info.unit), "{}", info.name);
        let derivative = catalogue.by_name(&format!("der({})", info.name)).unwrap();
        let of = |unit: &Option<String>| units::find(unit.as_deref().unwrap()).unwrap().dimension;
        let (mut expected, found) = (of(&variable.unit), of(&derivative.unit));
        expected.s -= 1;
        assert_eq!(found, expected, "der of state {state} `{}`", info.name);
    }
    for (name, unit) in model.signal_names().iter().zip(model.signal_units()) {
        assert_eq!(
            catalogue.by_name(name).unwrap().unit,
            described(unit),
            "{name}"
        );
    }
    let unit_of = |name: &str| catalogue.by_name(name).unwrap().unit.clone();
    assert_eq!(unit_of("speed_integrator"), unit_of("current_demand"));
    assert_eq!(unit_of("current_integrator"), unit_of("voltage"));
    assert_eq!(unit_of("filtered_force"), unit_of("transmission_force"));
    assert_eq!(unit_of("speed_integrator").as_deref(), Some("A"));
    assert_eq!(unit_of("current_integrator").as_deref(), Some("V"));
}

/// docs/fmi.md's table of the reference FMU's variables is the catalogue's: every variable
/// with its value reference, causality, variability, type, unit, start, bounds and
/// description. `EMA_WRITE_DOCS=1` writes it.
#[test]
fn the_documented_variables_are_the_fmu_s() {
    let (_, catalogue) = catalogues().remove(0);
    let mut table = String::from(
        "| value reference | name | causality | variability | type | unit | start | description |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for v in catalogue.variables() {
        let bounds: Vec<String> = [("min", v.min), ("max", v.max)]
            .into_iter()
            .filter_map(|(what, bound)| bound.map(|b| format!("{what} {}", format_f64(b))))
            .collect();
        let mut start = v.start.clone().unwrap_or_default();
        if !bounds.is_empty() {
            start = format!("{start} ({})", bounds.join(", "));
        }
        table.push_str(&format!(
            "| {} | `{}` | {} | {} | {} | {} | {} | {} |\n",
            v.value_reference,
            v.name,
            v.causality,
            v.variability.name(),
            v.value_type.name(),
            v.unit.as_deref().unwrap_or(""),
            start,
            v.description.replace('|', "\\|"),
        ));
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/fmi.md");
    let page = std::fs::read_to_string(&path).unwrap();
    let at = page.find("| value reference |").unwrap();
    if std::env::var_os("EMA_WRITE_DOCS").is_some() {
        std::fs::write(&path, format!("{}{table}", &page[..at])).unwrap();
    }
    let page = std::fs::read_to_string(&path).unwrap();
    let documented = &page[page.find("| value reference |").unwrap()..];
    for (line, (a, b)) in documented.lines().zip(table.lines()).enumerate() {
        assert_eq!(a, b, "docs/fmi.md's variables table, row {line}");
    }
    assert_eq!(documented, table);
}

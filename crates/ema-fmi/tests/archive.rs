//! The FMU archive: its entries, the start values `ema fmu --set` gives, and the error for a
//! missing library.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::archive::{find_library, write_fmu};
use ema_fmi::description::FmiVersion;
use ema_fmi::model::FmuModel;
use ema_system::EmaParameters;
use std::io::Read;

#[test]
fn the_archive_holds_the_description_the_binary_and_the_start_values() {
    let dir = std::env::temp_dir().join(format!("ema-fmi-archive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("libema_fmi.so");
    let binary = b"\x7fELF stand-in for the shared library".to_vec();
    std::fs::write(&library, &binary).unwrap();
    let mut parameters = EmaParameters::default();
    parameters.apply_setting("prsm.clearance=5e-5").unwrap();
    let out = dir.join("ema.fmu");
    write_fmu(
        &out,
        &FmuModel::reference(&parameters),
        &library,
        &ema_system::output::RunInputs::new(),
        FmiVersion::V3,
    )
    .unwrap();

    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut read = |name: &str| {
        let mut bytes = Vec::new();
        zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
        bytes
    };
    assert_eq!(read("binaries/x86_64-linux/ema.so"), binary);
    let description = String::from_utf8(read("modelDescription.xml")).unwrap();
    assert!(description.contains("fmiVersion=\"3.0\""));
    assert!(description.contains("<ModelExchange modelIdentifier=\"ema\""));
    assert!(description.contains("<CoSimulation modelIdentifier=\"ema\""));
    let clearance = description
        .lines()
        .find(|l| l.contains("name=\"prsm.clearance\""))
        .unwrap();
    assert!(clearance.contains("start=\"5e-5\""), "{clearance}");
    let file = String::from_utf8(read("resources/parameters.toml")).unwrap();
    assert_eq!(EmaParameters::from_toml_str(&file).unwrap(), parameters);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_fmi_2_archive_has_the_2_0_description_and_platform_folder() {
    let dir = std::env::temp_dir().join(format!("ema-fmi-archive2-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("libema_fmi.so");
    let binary = b"\x7fELF stand-in for the shared library".to_vec();
    std::fs::write(&library, &binary).unwrap();
    let out = dir.join("ema2.fmu");
    let model = FmuModel::reference(&EmaParameters::default());
    write_fmu(
        &out,
        &model,
        &library,
        &ema_system::output::RunInputs::new(),
        FmiVersion::V2,
    )
    .unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let names: Vec<String> = zip.file_names().map(str::to_owned).collect();
    assert!(
        !names.iter().any(|n| n.contains("x86_64-linux")),
        "{names:?}"
    );
    let mut read = |name: &str| {
        let mut bytes = Vec::new();
        zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
        bytes
    };
    assert_eq!(read("binaries/linux64/ema.so"), binary);
    let description = String::from_utf8(read("modelDescription.xml")).unwrap();
    assert!(description.contains("fmiVersion=\"2.0\""));
    assert!(description.contains(&format!("guid=\"{}\"", model.instantiation_token())));
    // Every variable a ScalarVariable, the 14 derivatives listed by index.
    assert!(!description.contains("<Float64"));
    let derivatives = description
        .split("<Derivatives>")
        .nth(1)
        .and_then(|rest| rest.split("</Derivatives>").next())
        .unwrap();
    assert_eq!(derivatives.matches("<Unknown index=").count(), 14);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_library_says_how_to_build_it() {
    let missing = std::env::temp_dir().join("ema-fmi-no-such-dir/libema_fmi.so");
    let error = find_library(std::slice::from_ref(&missing))
        .unwrap_err()
        .to_string();
    assert!(error.contains(&missing.display().to_string()), "{error}");
    assert!(
        error.contains("cargo build --release -p ema-fmi"),
        "{error}"
    );
}

#[test]
fn the_fmu_is_never_written_over_an_input_a_device_or_a_dangling_link() {
    let dir = std::env::temp_dir().join(format!("ema-fmi-guards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let library = dir.join("libema_fmi.so");
    std::fs::write(&library, b"library").unwrap();
    let config = dir.join("p.toml");
    std::fs::write(&config, "[prsm]\n").unwrap();
    let mut inputs = ema_system::output::RunInputs::new();
    inputs.add("parameter file", &config);
    let parameters = FmuModel::reference(&EmaParameters::default());
    let refused = |out: &std::path::Path| {
        write_fmu(out, &parameters, &library, &inputs, FmiVersion::V3)
            .unwrap_err()
            .to_string()
    };
    let error = refused(&config);
    assert!(error.contains("is the parameter file"), "{error}");
    let error = refused(&library);
    assert!(error.contains("is the shared library"), "{error}");
    std::os::unix::fs::symlink("p.toml", dir.join("link.fmu")).unwrap();
    let error = refused(&dir.join("link.fmu"));
    assert!(error.contains("is the parameter file"), "{error}");
    std::os::unix::fs::symlink("nowhere.fmu", dir.join("dangling.fmu")).unwrap();
    assert!(refused(&dir.join("dangling.fmu")).contains("dangling link"));
    assert!(refused(std::path::Path::new("/dev/null")).contains("not a regular file"));
    // An unrelated file named as the old temporary was is left alone.
    std::fs::write(dir.join("ema.fmu.part"), "unrelated").unwrap();
    write_fmu(
        &dir.join("ema.fmu"),
        &parameters,
        &library,
        &inputs,
        FmiVersion::V3,
    )
    .unwrap();
    assert_eq!(
        std::fs::read_to_string(dir.join("ema.fmu.part")).unwrap(),
        "unrelated"
    );
    assert_eq!(std::fs::read_to_string(&config).unwrap(), "[prsm]\n");
    assert_eq!(std::fs::read(&library).unwrap(), b"library");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

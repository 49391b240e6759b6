//! The FMU archive: its entries, the start values `ema fmu --set` gives, and the error for a
//! missing library.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::archive::{find_library, write_fmu};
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
    write_fmu(&out, &parameters, &library).unwrap();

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

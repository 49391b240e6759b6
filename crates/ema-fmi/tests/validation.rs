//! The FMU validates what it is given and what it computes: inputs and tolerances outside
//! their physical range are refused at the set call, the thermal switch the 14-state model
//! cannot honour is refused, the parameter file is required, and a non-finite derivative or
//! output is an error naming it and the state that gave it.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_fmi::FmuError;
use ema_fmi::instance::{Instance, Interface, PARAMETER_FILE};
use ema_fmi::ranges::{
    ABSOLUTE_TOLERANCE_RANGE, MAX_EXTERNAL_FORCE_N, MAX_POSITION_COMMAND_M,
    RELATIVE_TOLERANCE_RANGE,
};
use ema_system::EmaParameters;
use std::path::PathBuf;

fn vr(fmu: &Instance, name: &str) -> u32 {
    fmu.catalogue().by_name(name).unwrap().value_reference
}

fn fresh(interface: Interface) -> Instance {
    Instance::with_parameters(interface, EmaParameters::default()).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("ema-fmi-validation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn inputs_beyond_their_physical_range_are_refused_at_the_set_call() {
    let mut fmu = fresh(Interface::CoSimulation);
    let force = vr(&fmu, "external_force");
    let error = fmu.set_float64(force, 1e12).unwrap_err().to_string();
    assert_eq!(
        error,
        "external_force = 1e12 is out of range: allowed from -1e7 to 1e7 N"
    );
    let command = vr(&fmu, "position_command");
    let error = fmu.set_float64(command, -20.0).unwrap_err().to_string();
    assert!(
        error.contains("position_command = -20") && error.contains(" m"),
        "{error}"
    );
    // The limits themselves are accepted, and the refused values left nothing behind.
    fmu.set_float64(force, -MAX_EXTERNAL_FORCE_N).unwrap();
    fmu.set_float64(command, MAX_POSITION_COMMAND_M).unwrap();
    assert_eq!(fmu.get_float64(force).unwrap(), -MAX_EXTERNAL_FORCE_N);
}

#[test]
fn tolerances_outside_what_the_integrator_honours_are_refused() {
    let mut fmu = fresh(Interface::CoSimulation);
    let rtol = vr(&fmu, "solver.relative_tolerance");
    let atol = vr(&fmu, "solver.absolute_tolerance");
    let before = fmu.get_float64(rtol).unwrap();
    for bad in [1e300, 0.5, 1e-20, 0.0, -1e-3] {
        let error = fmu.set_float64(rtol, bad).unwrap_err();
        assert!(
            matches!(error, FmuError::OutOfRange { .. }),
            "{bad}: {error}"
        );
        assert!(error.to_string().contains("from 1e-12 to 0.1"), "{error}");
    }
    assert_eq!(fmu.get_float64(rtol).unwrap(), before);
    assert!(fmu.set_float64(atol, 1.0).is_err());
    fmu.set_float64(rtol, RELATIVE_TOLERANCE_RANGE.1).unwrap();
    fmu.set_float64(atol, ABSOLUTE_TOLERANCE_RANGE.0).unwrap();
    // The host's tolerance at fmi3EnterInitializationMode has the same range.
    let mut fmu = fresh(Interface::CoSimulation);
    let error = fmu
        .enter_initialization(Some(0.5), 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with("tolerance = 0.5 is out of range"),
        "{error}"
    );
}

#[test]
fn the_thermal_switch_is_refused_by_the_fourteen_state_fmu() {
    let mut fmu = fresh(Interface::ModelExchange);
    let error = fmu
        .set_boolean(vr(&fmu, "thermal.enabled"), true)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("thermal.enabled = true") && error.contains("14-state model"),
        "{error}"
    );
    fmu.set_boolean(vr(&fmu, "thermal.enabled"), false).unwrap();
    let mut thermal = EmaParameters::default();
    thermal.thermal.enabled = true;
    let error = Instance::with_parameters(Interface::CoSimulation, thermal)
        .unwrap_err()
        .to_string();
    assert!(error.contains("thermal.enabled"), "{error}");
    // From the packed parameter file too.
    let dir = scratch("thermal");
    std::fs::write(dir.join(PARAMETER_FILE), "[thermal]\nenabled = true\n").unwrap();
    let error = Instance::new(Interface::CoSimulation, Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(error.contains("thermal.enabled"), "{error}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_missing_or_unreadable_parameter_file_is_an_instantiation_error() {
    let dir = scratch("resources");
    let error = Instance::new(Interface::CoSimulation, Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(error.contains(PARAMETER_FILE), "{error}");
    let status = std::process::Command::new("mkfifo")
        .arg(dir.join(PARAMETER_FILE))
        .status()
        .unwrap();
    assert!(status.success());
    let error = Instance::new(Interface::CoSimulation, Some(&dir))
        .unwrap_err()
        .to_string();
    assert!(error.contains("not a regular file"), "{error}");
    let error = Instance::new(Interface::CoSimulation, None).unwrap_err();
    assert!(matches!(error, FmuError::MissingResources), "{error}");
    std::fs::remove_file(dir.join(PARAMETER_FILE)).unwrap();
    std::fs::write(dir.join(PARAMETER_FILE), "[prsm]\nclearance = 5e-5\n").unwrap();
    let fmu = Instance::new(Interface::CoSimulation, Some(&dir)).unwrap();
    assert_eq!(fmu.parameters().number("prsm.clearance").unwrap(), 5e-5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_non_finite_derivative_is_an_error_naming_it_and_the_state() {
    let mut fmu = fresh(Interface::ModelExchange);
    fmu.enter_initialization(None, 0.0).unwrap();
    fmu.exit_initialization().unwrap();
    fmu.enter_continuous_time_mode().unwrap();
    // Finite states so large that the forces they give overflow.
    fmu.set_continuous_states(&[1e308; 14]).unwrap();
    let error = fmu.derivatives().unwrap_err();
    let FmuError::NonFinite {
        what, value, state, ..
    } = &error
    else {
        panic!("{error}");
    };
    assert!(!value.is_finite());
    assert!(
        what.starts_with("the derivative of ") || what.starts_with("output "),
        "{what}"
    );
    assert!(state.contains("rod_position = 1e308"), "{state}");
    assert!(state.contains("inputs position_command = 0"), "{state}");
    // An output read through fmi3GetFloat64 is refused the same way.
    let current = vr(&fmu, "contact_force");
    assert!(matches!(
        fmu.get_float64(current),
        Err(FmuError::NonFinite { .. })
    ));
    // Back at a sane state the instance answers again.
    fmu.set_continuous_states(&[0.0; 14]).unwrap();
    assert!(fmu.derivatives().unwrap().iter().all(|d| d.is_finite()));
}

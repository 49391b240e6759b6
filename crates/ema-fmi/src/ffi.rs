//! The FMI 3.0 C API: every function of the standard, exported unmangled. Each looks its
//! handle up in the registry of live instances, converts its pointers, calls [`Instance`]
//! inside `catch_unwind`, and turns an error into `fmi3Error` with a message through the
//! host's logger. Functions for what this FMU does not provide
//! (Scheduled Execution, clocks, FMU state, directional derivatives, variables of other types)
//! log why and return `fmi3Error`.
//!
//! The only `unsafe` code of the workspace outside the counting allocators of two tests lives
//! here: dereferencing the pointers the host passes, each block with the reason it is sound.
//!
//! This file holds the instances' life cycle, the modes and the state and step functions;
//! beside them are `registry` (the live instances, a call on one), `host` (the host's pointers),
//! `values` (every type's get and set), `unsupported`, and `fmi2`: the FMI 2.0 C API, a thin
//! layer over the same instances and registry (the fmi2 and fmi3 names differ, so the library
//! exports both).

mod fmi2;
mod host;
mod registry;
mod unsupported;
mod values;

use crate::error::FmuError;
use crate::instance::{Instance, Interface};
use host::{copy_out, host_str, null_argument, slice, write};
use registry::{
    Component, ERROR, Experiment, FATAL, HostLogger, Instance3, LogMessage, OK, Status,
    ValueReference, free, register, with_component,
};
use std::ffi::{c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

#[unsafe(no_mangle)]
/// `fmi3GetVersion`.
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[unsafe(no_mangle)]
/// `fmi3SetDebugLogging`.
pub extern "C" fn fmi3SetDebugLogging(
    instance: Instance3,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> Status {
    with_component(instance, "fmi3SetDebugLogging", |c| {
        c.logging_on = logging_on;
        Ok(OK)
    })
}

/// Makes an instance for the host and registers it, or logs why not and returns null.
/// `resources` turns the host's resource argument (a path in FMI 3.0, a URI in 2.0) into the
/// directory.
#[allow(clippy::too_many_arguments)]
fn instantiate(
    interface: Interface,
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    logging_on: bool,
    logger: HostLogger,
    resources: fn(&str) -> Result<PathBuf, String>,
) -> Instance3 {
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, String> {
        // SAFETY: the standard passes NUL-terminated strings (or null) that outlive the call.
        let (name, token, given) =
            unsafe { (host_str(name), host_str(token), host_str(resource_path)) };
        let label = name.unwrap_or("ema");
        let directory = given
            .map(resources)
            .transpose()
            .map_err(|error| format!("{label}: {error}"))?;
        // The resources say which FMU this is (the reference's or a model's); the token the
        // host read from the model description must be that FMU's.
        let instance = Instance::new(interface, directory.as_deref())
            .map_err(|error| format!("{label}: {error}"))?;
        if let Some(token) = token {
            instance
                .check_token(token)
                .map_err(|error| format!("{label}: {error}"))?;
        }
        Ok(instance)
    }));
    match made {
        Ok(Ok(instance)) => register(Component {
            instance,
            logger,
            logging_on,
            strings: Vec::new(),
            experiment: Experiment::default(),
        }),
        Ok(Err(message)) => {
            logger.log(ERROR, &message);
            std::ptr::null_mut()
        }
        Err(_) => {
            logger.log(FATAL, "instantiation: internal error (panic caught)");
            std::ptr::null_mut()
        }
    }
}

/// FMI 3.0's resource path: a directory (a `file://` prefix some hosts add is taken off).
fn resource_directory(path: &str) -> Result<PathBuf, String> {
    Ok(PathBuf::from(path.strip_prefix("file://").unwrap_or(path)))
}

fn logger3(callback: LogMessage, environment: *mut c_void) -> HostLogger {
    HostLogger::Fmi3 {
        callback,
        environment,
    }
}

#[unsafe(no_mangle)]
/// `fmi3InstantiateModelExchange`.
pub extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    instance_environment: *mut c_void,
    log_message: LogMessage,
) -> Instance3 {
    instantiate(
        Interface::ModelExchange,
        instance_name,
        instantiation_token,
        resource_path,
        logging_on,
        logger3(log_message, instance_environment),
        resource_directory,
    )
}

#[unsafe(no_mangle)]
/// `fmi3InstantiateCoSimulation` (no Event Mode, no early return, no intermediate update).
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _intermediate_update: *const c_void,
) -> Instance3 {
    if event_mode_used {
        logger3(log_message, instance_environment).log(
            ERROR,
            "fmi3InstantiateCoSimulation: this FMU has no Event Mode in Co-Simulation \
             (hasEventMode=\"false\"); instantiate with eventModeUsed = false",
        );
        return std::ptr::null_mut();
    }
    instantiate(
        Interface::CoSimulation,
        instance_name,
        instantiation_token,
        resource_path,
        logging_on,
        logger3(log_message, instance_environment),
        resource_directory,
    )
}

#[unsafe(no_mangle)]
/// `fmi3InstantiateScheduledExecution`: not provided.
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Instance3 {
    logger3(log_message, instance_environment).log(
        ERROR,
        "fmi3InstantiateScheduledExecution: this FMU provides Model Exchange and \
         Co-Simulation only",
    );
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
/// `fmi3FreeInstance`: a handle that is not live (freed already, null, foreign) is logged and
/// left alone. An instance still in a call on another thread is freed when that call returns.
pub extern "C" fn fmi3FreeInstance(instance: Instance3) {
    let handle = instance.addr();
    let _ = catch_unwind(|| free(handle, "fmi3FreeInstance"));
}

#[unsafe(no_mangle)]
/// `fmi3EnterInitializationMode`.
pub extern "C" fn fmi3EnterInitializationMode(
    instance: Instance3,
    tolerance_defined: bool,
    tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Status {
    with_component(instance, "fmi3EnterInitializationMode", |c| {
        c.instance
            .enter_initialization(tolerance_defined.then_some(tolerance), start_time)?;
        Ok(OK)
    })
}

macro_rules! simple {
    ($(#[$doc:meta])* $name:ident => $method:ident) => {
        #[unsafe(no_mangle)]
        $(#[$doc])*
        pub extern "C" fn $name(instance: Instance3) -> Status {
            with_component(instance, stringify!($name), |c| {
                c.instance.$method()?;
                Ok(OK)
            })
        }
    };
}

simple!(
    /// `fmi3ExitInitializationMode`: the parameters are validated together here.
    fmi3ExitInitializationMode => exit_initialization
);
simple!(
    /// `fmi3EnterEventMode`.
    fmi3EnterEventMode => enter_event_mode
);
simple!(
    /// `fmi3Terminate`.
    fmi3Terminate => terminate
);
simple!(
    /// `fmi3Reset`.
    fmi3Reset => reset
);
simple!(
    /// `fmi3EnterContinuousTimeMode`.
    fmi3EnterContinuousTimeMode => enter_continuous_time_mode
);
simple!(
    /// `fmi3EnterStepMode`.
    fmi3EnterStepMode => enter_step_mode
);

#[unsafe(no_mangle)]
/// `fmi3UpdateDiscreteStates`: nothing to update, no time event.
pub extern "C" fn fmi3UpdateDiscreteStates(
    instance: Instance3,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Status {
    with_component(instance, "fmi3UpdateDiscreteStates", |c| {
        c.instance.update_discrete_states()?;
        // SAFETY: each pointer is the host's output argument, or null (then skipped).
        unsafe {
            write(discrete_states_need_update, false);
            write(terminate_simulation, false);
            write(nominals_changed, false);
            write(values_changed, false);
            write(next_event_time_defined, false);
            write(next_event_time, 0.0);
        }
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3CompletedIntegratorStep`: never asks for an event.
pub extern "C" fn fmi3CompletedIntegratorStep(
    instance: Instance3,
    _no_set_fmu_state_prior: bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> Status {
    with_component(instance, "fmi3CompletedIntegratorStep", |_| {
        // SAFETY: each pointer is the host's output argument, or null (then skipped).
        unsafe {
            write(enter_event_mode, false);
            write(terminate_simulation, false);
        }
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3SetTime`.
pub extern "C" fn fmi3SetTime(instance: Instance3, time: f64) -> Status {
    with_component(instance, "fmi3SetTime", |c| {
        c.instance.set_time(time)?;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3SetContinuousStates`.
pub extern "C" fn fmi3SetContinuousStates(
    instance: Instance3,
    continuous_states: *const f64,
    n_continuous_states: usize,
) -> Status {
    with_component(instance, "fmi3SetContinuousStates", |c| {
        // SAFETY: the host passes an array of `n_continuous_states` values.
        let states = unsafe { slice(continuous_states, n_continuous_states) }
            .ok_or_else(|| null_argument("fmi3SetContinuousStates", "continuousStates"))?;
        c.instance.set_continuous_states(states)?;
        Ok(OK)
    })
}

/// Functions that copy an array of the instance into the host's, named `what` in errors.
macro_rules! copied_out {
    ($($(#[$doc:meta])* $name:ident($what:literal) => $values:expr;)*) => {$(
        #[unsafe(no_mangle)]
        $(#[$doc])*
        pub extern "C" fn $name(instance: Instance3, out: *mut f64, n: usize) -> Status {
            with_component(instance, stringify!($name), |c| {
                let values: &[f64] = $values(&mut c.instance)?;
                // SAFETY: the host passes a writable array of the length it gives.
                unsafe { copy_out(stringify!($name), $what, values, out, n) }
            })
        }
    )*};
}

/// The model has no event indicators.
fn no_event_indicators(_: &mut Instance) -> Result<&'static [f64], FmuError> {
    Ok(&[])
}

fn continuous_states(instance: &mut Instance) -> Result<&[f64], FmuError> {
    Ok(instance.continuous_states())
}

fn nominals(instance: &mut Instance) -> Result<&[f64], FmuError> {
    Ok(instance.nominals())
}

copied_out! {
    /// `fmi3GetContinuousStateDerivatives`: a non-finite derivative or output is refused.
    fmi3GetContinuousStateDerivatives("derivatives") => Instance::derivatives;
    /// `fmi3GetContinuousStates`.
    fmi3GetContinuousStates("continuousStates") => continuous_states;
    /// `fmi3GetNominalsOfContinuousStates`.
    fmi3GetNominalsOfContinuousStates("nominals") => nominals;
    /// `fmi3GetEventIndicators`: the model has none.
    fmi3GetEventIndicators("eventIndicators") => no_event_indicators;
}

#[unsafe(no_mangle)]
/// `fmi3GetNumberOfEventIndicators`: 0.
pub extern "C" fn fmi3GetNumberOfEventIndicators(
    instance: Instance3,
    n_event_indicators: *mut usize,
) -> Status {
    with_component(instance, "fmi3GetNumberOfEventIndicators", |_| {
        // SAFETY: the host's output argument, or null (then skipped).
        unsafe { write(n_event_indicators, 0) };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3GetNumberOfContinuousStates`.
pub extern "C" fn fmi3GetNumberOfContinuousStates(
    instance: Instance3,
    n_continuous_states: *mut usize,
) -> Status {
    with_component(instance, "fmi3GetNumberOfContinuousStates", |c| {
        // SAFETY: the host's output argument, or null (then skipped).
        unsafe { write(n_continuous_states, c.instance.continuous_states().len()) };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3DoStep`: ema's TR-BDF2 over the communication step, inputs held.
#[allow(clippy::too_many_arguments)]
pub extern "C" fn fmi3DoStep(
    instance: Instance3,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    with_component(instance, "fmi3DoStep", |c| {
        let result = c
            .instance
            .do_step(current_communication_point, communication_step_size);
        // SAFETY: each pointer is the host's output argument, or null (then skipped).
        unsafe {
            write(event_handling_needed, false);
            write(terminate_simulation, false);
            write(early_return, false);
            write(last_successful_time, c.instance.time());
        }
        result?;
        Ok(OK)
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::ffi::{CStr, CString};
    use std::sync::Mutex as StdMutex;

    static LINES: StdMutex<Vec<String>> = StdMutex::new(Vec::new());

    unsafe extern "C" fn keep(
        _environment: *mut c_void,
        _status: Status,
        _category: *const c_char,
        message: *const c_char,
    ) {
        // SAFETY: the library passes a NUL-terminated string that outlives the call.
        let text = unsafe { CStr::from_ptr(message) }
            .to_string_lossy()
            .into_owned();
        LINES.lock().unwrap().push(text);
    }

    fn last_line() -> String {
        LINES.lock().unwrap().last().cloned().unwrap_or_default()
    }

    #[test]
    fn a_freed_null_or_foreign_handle_is_an_error_and_a_line() {
        let dir = std::env::temp_dir().join(format!("ema-ffi-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let toml = ema_system::EmaParameters::default()
            .to_commented_toml()
            .unwrap();
        std::fs::write(dir.join(crate::instance::PARAMETER_FILE), toml).unwrap();
        let resources = CString::new(format!("{}/", dir.display())).unwrap();
        let handle = fmi3InstantiateModelExchange(
            c"t".as_ptr(),
            std::ptr::null(),
            resources.as_ptr(),
            false,
            true,
            std::ptr::null_mut(),
            Some(keep),
        );
        assert!(!handle.is_null(), "{}", last_line());
        let mut n = 0usize;
        assert_eq!(fmi3GetNumberOfContinuousStates(handle, &mut n), OK);
        assert_eq!(n, 14);
        fmi3FreeInstance(handle);
        fmi3FreeInstance(handle);
        assert!(last_line().contains("was freed by fmi3FreeInstance"));
        assert_eq!(fmi3GetNumberOfContinuousStates(handle, &mut n), ERROR);
        assert!(last_line().starts_with("fmi3GetNumberOfContinuousStates: refused: instance"));
        assert_eq!(fmi3Terminate(std::ptr::null_mut()), ERROR);
        assert!(last_line().contains("the instance is null"));
        let mut foreign = [0u8; 64];
        assert_eq!(fmi3Reset(foreign.as_mut_ptr().cast()), ERROR);
        assert!(last_line().contains("is not an instance of this FMU"));
        assert_eq!(foreign, [0u8; 64]);
        // Without a resource directory the instance is refused, not built on the defaults.
        let refused = fmi3InstantiateModelExchange(
            c"t".as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            false,
            true,
            std::ptr::null_mut(),
            Some(keep),
        );
        assert!(refused.is_null());
        assert!(
            last_line().contains("no resource path given"),
            "{}",
            last_line()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

//! The FMI 2.0 C API (`fmi2Functions.h`), exported from the same library as FMI 3.0: its
//! names all start with `fmi2`, so the two sets never collide, and a host loads the one its
//! model description's `fmiVersion` names. Each function is a thin layer over the same
//! [`Instance`] as its FMI 3.0 counterpart, through the same registry of live instances: the
//! same modes, checks, errors and stepping, reported through the host's `fmi2CallbackLogger`
//! under the FMI 2.0 function's name. What FMI 2.0 does differently is done here:
//! `fmi2SetupExperiment` keeps the tolerance and start time until
//! `fmi2EnterInitializationMode`, the resource location is a `file:` URI, and booleans are
//! `int`s.
//!
//! Header types (FMI 2.0.4 `fmi2TypesPlatform.h`): `fmi2Real` = `double`, `fmi2Integer` =
//! `int`, `fmi2Boolean` = `int` (`fmi2True` 1, `fmi2False` 0), `fmi2String` = `const char*`,
//! `fmi2ValueReference` = `unsigned int`, `fmi2Component` = `void*`; `fmi2Status` is `fmi2OK`
//! 0, `fmi2Warning` 1, `fmi2Discard` 2, `fmi2Error` 3, `fmi2Fatal` 4, `fmi2Pending` 5, the
//! values of `fmi3Status`.

use super::host::{copy_out, get_arrays, host_str, null_argument, set_arrays, slice, write};
use super::registry::{
    Component, ERROR, Experiment, HostLogger, Instance3, Logger2, OK, Status, ValueReference,
    c_string, free, with_component,
};
use super::values::{first_unknown, read_strings, write_strings};
use super::{continuous_states, instantiate, no_event_indicators, nominals};
use crate::error::FmuError;
use crate::instance::{Instance, Interface, Mode};
use std::ffi::{c_char, c_int, c_void};
use std::panic::catch_unwind;
use std::path::PathBuf;
use std::sync::Arc;

/// `fmi2Boolean`.
type Boolean = c_int;

/// `fmi2CallbackFunctions`. The library allocates with Rust's allocator and finishes every
/// step before `fmi2DoStep` returns, so only the logger and the environment are used.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Logger2,
    _allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    _free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    _step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: Boolean,
    terminate_simulation: Boolean,
    nominals_of_continuous_states_changed: Boolean,
    values_of_continuous_states_changed: Boolean,
    next_event_time_defined: Boolean,
    next_event_time: f64,
}

/// The FMI 2.0 name of the FMI 3.0 function `name` that the instance's errors name.
fn fmi2_name(name: &'static str) -> &'static str {
    match name {
        "fmi3EnterInitializationMode" => "fmi2EnterInitializationMode",
        "fmi3ExitInitializationMode" => "fmi2ExitInitializationMode",
        "fmi3EnterEventMode" => "fmi2EnterEventMode",
        "fmi3UpdateDiscreteStates" => "fmi2NewDiscreteStates",
        "fmi3EnterContinuousTimeMode" => "fmi2EnterContinuousTimeMode",
        "fmi3Terminate" => "fmi2Terminate",
        "fmi3SetTime" => "fmi2SetTime",
        "fmi3SetContinuousStates" => "fmi2SetContinuousStates",
        "fmi3GetContinuousStateDerivatives" => "fmi2GetDerivatives",
        "fmi3GetContinuousStates" => "fmi2GetContinuousStates",
        "fmi3GetNominalsOfContinuousStates" => "fmi2GetNominalsOfContinuousStates",
        "fmi3GetEventIndicators" => "fmi2GetEventIndicators",
        "fmi3DoStep" => "fmi2DoStep",
        "Float64" => "Real",
        other => other,
    }
}

/// The instance's error as FMI 2.0 names its functions and types.
fn in_fmi2(error: FmuError) -> FmuError {
    match error {
        FmuError::WrongMode { function, mode } => FmuError::WrongMode {
            function: fmi2_name(function),
            mode,
        },
        FmuError::WrongLength {
            function,
            what,
            given,
            expected,
        } => FmuError::WrongLength {
            function: fmi2_name(function),
            what,
            given,
            expected,
        },
        FmuError::Unsupported { function, reason } => FmuError::Unsupported {
            function: fmi2_name(function),
            reason,
        },
        FmuError::WrongType {
            name,
            actual,
            requested,
        } => FmuError::WrongType {
            name,
            actual: fmi2_name(actual),
            requested: fmi2_name(requested),
        },
        other => other,
    }
}

/// [`with_component`] for an FMI 2.0 function: the instance's errors under FMI 2.0's names.
fn with_component2(
    instance: Instance3,
    function: &'static str,
    body: impl FnOnce(&mut Component) -> Result<Status, FmuError>,
) -> Status {
    with_component(instance, function, |c| body(c).map_err(in_fmi2))
}

/// FMI 2.0's resource location: a `file:` URI (`file:///dir`, `file:/dir`,
/// `file://localhost/dir`), percent-escapes decoded.
fn resource_directory(uri: &str) -> Result<PathBuf, String> {
    let path = uri
        .strip_prefix("file://localhost/")
        .or_else(|| uri.strip_prefix("file:///"))
        .or_else(|| uri.strip_prefix("file:/"))
        .map(|rest| format!("/{rest}"))
        .ok_or_else(|| {
            format!(
                "fmuResourceLocation = {uri}: allowed a file: URI of the FMU's resources \
                 directory (file:///path/to/resources)"
            )
        })?;
    let bytes = path.as_bytes();
    let mut decoded = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = (bytes[i] == b'%')
            .then(|| path.get(i + 1..i + 3))
            .flatten()
            .and_then(|hex| u8::from_str_radix(hex, 16).ok());
        match escaped {
            Some(byte) => {
                decoded.push(byte);
                i += 3;
            }
            None => {
                decoded.push(bytes[i]);
                i += 1;
            }
        }
    }
    String::from_utf8(decoded)
        .map(PathBuf::from)
        .map_err(|_| format!("fmuResourceLocation = {uri}: allowed a UTF-8 path"))
}

#[unsafe(no_mangle)]
/// `fmi2GetTypesPlatform`.
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
/// `fmi2GetVersion`.
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
/// `fmi2Instantiate`: Model Exchange (`fmuType` 0) or Co-Simulation (1); null, with a log
/// line, for anything it cannot make.
pub extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Instance3 {
    // SAFETY: the host passes its callback functions (or null, then nothing can be logged
    // and no instance is made).
    let Some(functions) = (unsafe { functions.as_ref() }) else {
        return std::ptr::null_mut();
    };
    // SAFETY: the standard passes a NUL-terminated name (or null) that outlives the call.
    let name = unsafe { host_str(instance_name) }.unwrap_or("ema");
    let logger = HostLogger::Fmi2 {
        callback: functions.logger,
        environment: functions.component_environment,
        instance_name: Arc::new(c_string(name)),
    };
    let interface = match fmu_type {
        0 => Interface::ModelExchange,
        1 => Interface::CoSimulation,
        other => {
            logger.log(
                ERROR,
                &format!(
                    "fmi2Instantiate: fmuType = {other}: allowed 0 (fmi2ModelExchange) or 1 \
                     (fmi2CoSimulation)"
                ),
            );
            return std::ptr::null_mut();
        }
    };
    instantiate(
        interface,
        instance_name,
        fmu_guid,
        fmu_resource_location,
        logging_on != 0,
        logger,
        resource_directory,
    )
}

#[unsafe(no_mangle)]
/// `fmi2FreeInstance`: a handle that is not live is logged and left alone.
pub extern "C" fn fmi2FreeInstance(instance: Instance3) {
    let handle = instance.addr();
    let _ = catch_unwind(|| free(handle, "fmi2FreeInstance"));
}

#[unsafe(no_mangle)]
/// `fmi2SetDebugLogging`.
pub extern "C" fn fmi2SetDebugLogging(
    instance: Instance3,
    logging_on: Boolean,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> Status {
    with_component2(instance, "fmi2SetDebugLogging", |c| {
        c.logging_on = logging_on != 0;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetupExperiment`: checked now, given to the instance at
/// `fmi2EnterInitializationMode`; the stop time is not used.
pub extern "C" fn fmi2SetupExperiment(
    instance: Instance3,
    tolerance_defined: Boolean,
    tolerance: f64,
    start_time: f64,
    _stop_time_defined: Boolean,
    _stop_time: f64,
) -> Status {
    with_component2(instance, "fmi2SetupExperiment", |c| {
        if c.instance.mode() != Mode::Instantiated {
            return Err(FmuError::WrongMode {
                function: "fmi2SetupExperiment",
                mode: c.instance.mode().name(),
            });
        }
        let tolerance = (tolerance_defined != 0).then_some(tolerance);
        Instance::check_experiment(tolerance, start_time)?;
        c.experiment = Experiment {
            tolerance,
            start_time,
        };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2EnterInitializationMode`, with what `fmi2SetupExperiment` set.
pub extern "C" fn fmi2EnterInitializationMode(instance: Instance3) -> Status {
    with_component2(instance, "fmi2EnterInitializationMode", |c| {
        let Experiment {
            tolerance,
            start_time,
        } = c.experiment;
        c.instance.enter_initialization(tolerance, start_time)?;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2Reset`: back to the start values and to no experiment, as after instantiation.
pub extern "C" fn fmi2Reset(instance: Instance3) -> Status {
    with_component2(instance, "fmi2Reset", |c| {
        c.instance.reset()?;
        c.experiment = Experiment::default();
        Ok(OK)
    })
}

macro_rules! simple2 {
    ($(#[$doc:meta])* $name:ident => $method:ident) => {
        #[unsafe(no_mangle)]
        $(#[$doc])*
        pub extern "C" fn $name(instance: Instance3) -> Status {
            with_component2(instance, stringify!($name), |c| {
                c.instance.$method()?;
                Ok(OK)
            })
        }
    };
}

simple2!(
    /// `fmi2ExitInitializationMode`: the parameters are validated together here.
    fmi2ExitInitializationMode => exit_initialization
);
simple2!(
    /// `fmi2Terminate`.
    fmi2Terminate => terminate
);
simple2!(
    /// `fmi2EnterEventMode`.
    fmi2EnterEventMode => enter_event_mode
);
simple2!(
    /// `fmi2EnterContinuousTimeMode`.
    fmi2EnterContinuousTimeMode => enter_continuous_time_mode
);

#[unsafe(no_mangle)]
/// `fmi2NewDiscreteStates`: nothing to update, no time event.
pub extern "C" fn fmi2NewDiscreteStates(instance: Instance3, event_info: *mut EventInfo) -> Status {
    with_component2(instance, "fmi2NewDiscreteStates", |c| {
        c.instance.update_discrete_states()?;
        let info = EventInfo {
            new_discrete_states_needed: 0,
            terminate_simulation: 0,
            nominals_of_continuous_states_changed: 0,
            values_of_continuous_states_changed: 0,
            next_event_time_defined: 0,
            next_event_time: 0.0,
        };
        // SAFETY: the host's output argument, or null (then skipped).
        unsafe { write(event_info, info) };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2CompletedIntegratorStep`: never asks for an event.
pub extern "C" fn fmi2CompletedIntegratorStep(
    instance: Instance3,
    _no_set_fmu_state_prior: Boolean,
    enter_event_mode: *mut Boolean,
    terminate_simulation: *mut Boolean,
) -> Status {
    with_component2(instance, "fmi2CompletedIntegratorStep", |_| {
        // SAFETY: each pointer is the host's output argument, or null (then skipped).
        unsafe {
            write(enter_event_mode, 0);
            write(terminate_simulation, 0);
        }
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetTime`.
pub extern "C" fn fmi2SetTime(instance: Instance3, time: f64) -> Status {
    with_component2(instance, "fmi2SetTime", |c| {
        c.instance.set_time(time)?;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetContinuousStates`.
pub extern "C" fn fmi2SetContinuousStates(instance: Instance3, x: *const f64, nx: usize) -> Status {
    with_component2(instance, "fmi2SetContinuousStates", |c| {
        // SAFETY: the host passes an array of `nx` values.
        let states =
            unsafe { slice(x, nx) }.ok_or_else(|| null_argument("fmi2SetContinuousStates", "x"))?;
        c.instance.set_continuous_states(states)?;
        Ok(OK)
    })
}

/// Functions that copy an array of the instance into the host's, named `what` in errors.
macro_rules! copied_out2 {
    ($($(#[$doc:meta])* $name:ident($what:literal) => $values:expr;)*) => {$(
        #[unsafe(no_mangle)]
        $(#[$doc])*
        pub extern "C" fn $name(instance: Instance3, out: *mut f64, n: usize) -> Status {
            with_component2(instance, stringify!($name), |c| {
                let values: &[f64] = $values(&mut c.instance)?;
                // SAFETY: the host passes a writable array of the length it gives.
                unsafe { copy_out(stringify!($name), $what, values, out, n) }
            })
        }
    )*};
}

copied_out2! {
    /// `fmi2GetDerivatives`: a non-finite derivative or output is refused.
    fmi2GetDerivatives("derivatives") => Instance::derivatives;
    /// `fmi2GetContinuousStates`.
    fmi2GetContinuousStates("x") => continuous_states;
    /// `fmi2GetNominalsOfContinuousStates`.
    fmi2GetNominalsOfContinuousStates("x_nominal") => nominals;
    /// `fmi2GetEventIndicators`: the model has none.
    fmi2GetEventIndicators("eventIndicators") => no_event_indicators;
}

#[unsafe(no_mangle)]
/// `fmi2DoStep`: ema's TR-BDF2 over the communication step, inputs held.
pub extern "C" fn fmi2DoStep(
    instance: Instance3,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: Boolean,
) -> Status {
    with_component2(instance, "fmi2DoStep", |c| {
        c.instance
            .do_step(current_communication_point, communication_step_size)?;
        Ok(OK)
    })
}

/// The get and set functions of a type: FMI 2.0 passes one length for the references and
/// the values, and the values as the C type `$t`, converted to and from the instance's by
/// `$to_c` and `$from_c`.
macro_rules! values2 {
    ($(
        $(#[$get_doc:meta])* $get:ident => $get_method:ident,
        $(#[$set_doc:meta])* $set:ident => $set_method:ident,
        $t:ty, $to_c:expr, $from_c:expr;
    )*) => {$(
        #[unsafe(no_mangle)]
        $(#[$get_doc])*
        pub extern "C" fn $get(
            instance: Instance3,
            vr: *const ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> Status {
            with_component2(instance, stringify!($get), |c| {
                // SAFETY: the host passes arrays of `nvr` references and writable values.
                let (refs, out) = unsafe { get_arrays(stringify!($get), vr, nvr, value, nvr) }?;
                for (slot, &vr) in out.iter_mut().zip(refs) {
                    *slot = $to_c(c.instance.$get_method(vr)?);
                }
                Ok(OK)
            })
        }

        #[unsafe(no_mangle)]
        $(#[$set_doc])*
        pub extern "C" fn $set(
            instance: Instance3,
            vr: *const ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> Status {
            with_component2(instance, stringify!($set), |c| {
                // SAFETY: the host passes arrays of `nvr` references and values.
                let (refs, given) = unsafe { set_arrays(stringify!($set), vr, nvr, value, nvr) }?;
                for (&vr, &value) in refs.iter().zip(given) {
                    c.instance.$set_method(vr, $from_c(value))?;
                }
                Ok(OK)
            })
        }
    )*};
}

values2! {
    /// `fmi2GetReal`.
    fmi2GetReal => get_float64,
    /// `fmi2SetReal`: a non-finite value, or a parameter of the wrong mode, is refused.
    fmi2SetReal => set_float64,
    f64, std::convert::identity, std::convert::identity;
    /// `fmi2GetBoolean`: `fmi2True` (1) or `fmi2False` (0).
    fmi2GetBoolean => get_boolean,
    /// `fmi2SetBoolean`: any non-zero value is `fmi2True`.
    fmi2SetBoolean => set_boolean,
    Boolean, Boolean::from, |value: Boolean| value != 0;
}

#[unsafe(no_mangle)]
/// `fmi2GetString`: the strings stay valid until the next `fmi2GetString` on the instance.
pub extern "C" fn fmi2GetString(
    instance: Instance3,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut *const c_char,
) -> Status {
    with_component2(instance, "fmi2GetString", |c| {
        // SAFETY: the host passes arrays of `nvr` references and writable values.
        let (refs, out) = unsafe { get_arrays("fmi2GetString", vr, nvr, value, nvr) }?;
        read_strings(c, refs, out)
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetString`.
pub extern "C" fn fmi2SetString(
    instance: Instance3,
    vr: *const ValueReference,
    nvr: usize,
    value: *const *const c_char,
) -> Status {
    with_component2(instance, "fmi2SetString", |c| {
        // SAFETY: the host passes arrays of `nvr` references and values.
        let (refs, given) = unsafe { set_arrays("fmi2SetString", vr, nvr, value, nvr) }?;
        // SAFETY: each entry is a NUL-terminated string of the host, or null.
        unsafe { write_strings(c, "fmi2SetString", refs, given) }
    })
}

#[unsafe(no_mangle)]
/// `fmi2GetInteger`: the FMU has no Integer variables, so any reference is unknown.
pub extern "C" fn fmi2GetInteger(
    instance: Instance3,
    vr: *const ValueReference,
    nvr: usize,
    _value: *mut c_int,
) -> Status {
    // SAFETY: the host passes an array of `nvr` references.
    with_component2(instance, "fmi2GetInteger", |_| unsafe {
        first_unknown(vr, nvr)
    })
}

#[unsafe(no_mangle)]
/// `fmi2SetInteger`: the FMU has no Integer variables, so any reference is unknown.
pub extern "C" fn fmi2SetInteger(
    instance: Instance3,
    vr: *const ValueReference,
    nvr: usize,
    _value: *const c_int,
) -> Status {
    // SAFETY: the host passes an array of `nvr` references.
    with_component2(instance, "fmi2SetInteger", |_| unsafe {
        first_unknown(vr, nvr)
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn resource_uris_are_decoded_and_other_schemes_refused() {
        assert_eq!(
            resource_directory("file:///tmp/my%20fmu/resources").unwrap(),
            PathBuf::from("/tmp/my fmu/resources")
        );
        assert_eq!(
            resource_directory("file:/tmp/a").unwrap(),
            PathBuf::from("/tmp/a")
        );
        assert_eq!(
            resource_directory("file://localhost/tmp/a").unwrap(),
            PathBuf::from("/tmp/a")
        );
        let refused = resource_directory("http://example.org/r").unwrap_err();
        assert!(refused.contains("fmuResourceLocation"), "{refused}");
    }

    #[test]
    fn the_instance_s_errors_name_the_fmi_2_functions() {
        let error = in_fmi2(FmuError::WrongMode {
            function: "fmi3UpdateDiscreteStates",
            mode: "Continuous-Time Mode",
        });
        assert_eq!(
            error.to_string(),
            "fmi2NewDiscreteStates is not allowed in Continuous-Time Mode"
        );
    }
}

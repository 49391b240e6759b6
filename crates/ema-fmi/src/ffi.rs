//! The FMI 3.0 C API: every function of the standard, exported unmangled. Each looks its
//! handle up in the registry of live instances, converts its pointers, calls [`Instance`]
//! inside `catch_unwind`, and turns an error into `fmi3Error` with a message through the
//! host's logger. Functions for what this FMU does not provide
//! (Scheduled Execution, clocks, FMU state, directional derivatives, variables of other types)
//! log why and return `fmi3Error`.
//!
//! The only `unsafe` code of the workspace outside the counting allocators of two tests lives
//! here: dereferencing the pointers the host passes, each block with the reason it is sound.

use crate::error::FmuError;
use crate::instance::{Instance, Interface};
use std::collections::{BTreeMap, VecDeque};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};

type Status = c_int;
const OK: Status = 0;
const WARNING: Status = 1;
const ERROR: Status = 3;
const FATAL: Status = 4;

type ValueReference = u32;
type Instance3 = *mut c_void;
type LogMessage = Option<
    unsafe extern "C" fn(
        environment: *mut c_void,
        status: Status,
        category: *const c_char,
        message: *const c_char,
    ),
>;

/// What an `fmi3Instance` stands for: the instance and the host's logger.
struct Component {
    instance: Instance,
    logger: HostLogger,
    logging_on: bool,
    /// Keeps the strings of the last `fmi3GetString` alive for the host.
    strings: Vec<CString>,
}

/// The host's logger and the environment it is called with.
#[derive(Clone, Copy)]
struct HostLogger {
    callback: LogMessage,
    environment: *mut c_void,
}

// SAFETY: the environment is an opaque value of the host that this library never
// dereferences: it only hands it back to the host's own callback, which the standard lets the
// host call from whichever thread calls the FMU.
unsafe impl Send for HostLogger {}

/// A C string for a message: interior NULs become spaces.
fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).unwrap_or_default()
}

impl HostLogger {
    fn log(self, status: Status, message: &str) {
        let Some(logger) = self.callback else { return };
        let category = c_string(match status {
            OK => "logEvents",
            WARNING => "logStatusWarning",
            _ => "logStatusError",
        });
        let message = c_string(message);
        // SAFETY: `logger` is the host's non-null fmi3LogMessageCallback given at
        // instantiation, called with the environment it gave and two NUL-terminated strings
        // that outlive the call.
        unsafe {
            logger(
                self.environment,
                status,
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

impl Component {
    fn log(&self, status: Status, message: &str) {
        if status == OK && !self.logging_on {
            return;
        }
        self.logger.log(status, message);
    }
}

/// The instances this library made and has not freed, by handle.
///
/// An `fmi3Instance` handed to the host is a number, not an address: `HANDLE_TAG` with a
/// serial number that is never reused. A call with a handle that is not live (freed already,
/// null, or never made here) finds nothing in the map and is refused with `fmi3Error`; no
/// memory is reached through the host's pointer, so a second `fmi3FreeInstance` or a call
/// after free cannot touch freed memory. The tag sets bits no user-space address on x86-64
/// or AArch64 Linux has, so a real pointer of the host is never taken for a handle.
struct Registry {
    next: usize,
    live: BTreeMap<usize, Live>,
    /// The loggers of the most recently freed instances, to say why a call on one is refused.
    freed: VecDeque<(usize, HostLogger)>,
    /// The logger of the last instantiation: the only way to tell the host about a call with
    /// a handle that was never an instance (null or foreign).
    last_logger: Option<HostLogger>,
}

/// A live instance: its logger is kept beside it, so that freeing it never waits for a call
/// in progress.
struct Live {
    logger: HostLogger,
    component: Arc<Mutex<Component>>,
}

/// Bits of every handle: `0x0e3a` ("ema") in the top 16 bits.
const HANDLE_TAG: usize = 0x0e3a_usize << 48;
/// The bits of a handle that hold its serial number.
const SERIAL_MASK: usize = usize::MAX >> 16;
/// Freed instances whose logger is kept to report a call on them.
const FREED_REMEMBERED: usize = 1024;

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    next: 1,
    live: BTreeMap::new(),
    freed: VecDeque::new(),
    last_logger: None,
});

fn registry() -> MutexGuard<'static, Registry> {
    // The registry is changed by single inserts and removes, never left half-updated: a
    // panic elsewhere while it was held leaves it usable.
    REGISTRY.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Registers a new instance and returns its handle, or null (logged) once the serial
/// numbers are used up (2^48 instantiations in one process).
fn register(component: Component) -> Instance3 {
    let mut registry = registry();
    let serial = registry.next;
    if serial > SERIAL_MASK {
        drop(registry);
        component.logger.log(
            ERROR,
            "instantiation: every instance handle of this process is used up",
        );
        return std::ptr::null_mut();
    }
    registry.next += 1;
    registry.last_logger = Some(component.logger);
    let handle = HANDLE_TAG | serial;
    let logger = component.logger;
    registry.live.insert(
        handle,
        Live {
            logger,
            component: Arc::new(Mutex::new(component)),
        },
    );
    // A handle is an opaque value to the host; it is never dereferenced.
    std::ptr::without_provenance_mut(handle)
}

/// Why a handle is not a live instance, and the logger to say it through.
fn not_live(registry: &Registry, handle: usize) -> (String, Option<HostLogger>) {
    if handle == 0 {
        return ("the instance is null".into(), registry.last_logger);
    }
    if handle & !SERIAL_MASK == HANDLE_TAG && (handle & SERIAL_MASK) < registry.next {
        let logger = registry
            .freed
            .iter()
            .find(|(h, _)| *h == handle)
            .map(|(_, logger)| *logger)
            .or(registry.last_logger);
        return (
            format!("instance {handle:#x} was freed by fmi3FreeInstance"),
            logger,
        );
    }
    (
        format!("{handle:#x} is not an instance of this FMU (not returned by fmi3Instantiate*)"),
        registry.last_logger,
    )
}

/// Runs `body` on the component behind `instance`, catching panics and turning errors into
/// `fmi3Error` with a log message. A handle that is not live, or an instance already in a
/// call (re-entered from the host's logger, or called from two threads at once, which the
/// standard does not allow), is refused with `fmi3Error`.
fn with_component(
    instance: Instance3,
    function: &'static str,
    body: impl FnOnce(&mut Component) -> Result<Status, FmuError>,
) -> Status {
    let handle = instance.addr();
    let found = {
        let registry = registry();
        match registry.live.get(&handle) {
            Some(live) => Ok((Arc::clone(&live.component), live.logger)),
            None => Err(not_live(&registry, handle)),
        }
    };
    let (component, logger) = match found {
        Ok(found) => found,
        Err((why, logger)) => {
            if let Some(logger) = logger {
                logger.log(ERROR, &format!("{function}: refused: {why}"));
            }
            return ERROR;
        }
    };
    let mut guard = match component.try_lock() {
        Ok(guard) => guard,
        // A panic inside an earlier call was caught and reported as fmi3Fatal; the state it
        // left is refused below like any other after a fatal error.
        Err(TryLockError::Poisoned(poisoned)) => poisoned.into_inner(),
        Err(TryLockError::WouldBlock) => {
            logger.log(
                ERROR,
                &format!(
                    "{function}: refused: another call on this instance is in progress (a call \
                     from the logger, or from a second thread)"
                ),
            );
            return ERROR;
        }
    };
    let component = &mut *guard;
    match catch_unwind(AssertUnwindSafe(|| body(component))) {
        Ok(Ok(status)) => status,
        Ok(Err(error)) => {
            component.log(ERROR, &format!("{function}: {error}"));
            ERROR
        }
        Err(_) => {
            component.log(FATAL, &format!("{function}: internal error (panic caught)"));
            FATAL
        }
    }
}

/// A slice from a host pointer and length; `None` for a null pointer with a non-zero length.
///
/// # Safety
/// A non-null `pointer` must point to `length` initialised values that stay valid and
/// unaliased for `'a`.
unsafe fn slice<'a, T>(pointer: *const T, length: usize) -> Option<&'a [T]> {
    if length == 0 {
        return Some(&[]);
    }
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees `length` valid values behind a non-null pointer.
    Some(unsafe { std::slice::from_raw_parts(pointer, length) })
}

/// A mutable slice from a host pointer and length; `None` for a null pointer with a
/// non-zero length.
///
/// # Safety
/// A non-null `pointer` must point to `length` writable values, valid and unaliased for `'a`.
unsafe fn slice_mut<'a, T>(pointer: *mut T, length: usize) -> Option<&'a mut [T]> {
    if length == 0 {
        return Some(&mut []);
    }
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees `length` writable values behind a non-null pointer.
    Some(unsafe { std::slice::from_raw_parts_mut(pointer, length) })
}

fn null_argument(function: &'static str, what: &'static str) -> FmuError {
    FmuError::WrongLength {
        function,
        what,
        given: 0,
        expected: 1,
    }
}

/// Writes `value` through an optional host pointer.
///
/// # Safety
/// A non-null `pointer` must be valid for a write of `T`.
unsafe fn write<T>(pointer: *mut T, value: T) {
    if !pointer.is_null() {
        // SAFETY: the caller guarantees a non-null pointer is valid for writes.
        unsafe { pointer.write(value) };
    }
}

/// A host string, or `None` for a null pointer.
///
/// # Safety
/// A non-null `pointer` must point to a NUL-terminated string valid for `'a`.
unsafe fn host_str<'a>(pointer: *const c_char) -> Option<&'a str> {
    if pointer.is_null() {
        return None;
    }
    // SAFETY: the caller guarantees a NUL-terminated string.
    unsafe { CStr::from_ptr(pointer) }.to_str().ok()
}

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

fn instantiate(
    interface: Interface,
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    logging_on: bool,
    environment: *mut c_void,
    logger: LogMessage,
) -> Instance3 {
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Instance, String> {
        // SAFETY: the standard passes NUL-terminated strings (or null) that outlive the call.
        let (name, token, resources) =
            unsafe { (host_str(name), host_str(token), host_str(resource_path)) };
        let label = name.unwrap_or("ema");
        let resources = resources.map(|r| PathBuf::from(r.strip_prefix("file://").unwrap_or(r)));
        // The resources say which FMU this is (the reference's or a model's); the token the
        // host read from the model description must be that FMU's.
        let instance = Instance::new(interface, resources.as_deref())
            .map_err(|error| format!("{label}: {error}"))?;
        if let Some(token) = token {
            instance
                .check_token(token)
                .map_err(|error| format!("{label}: {error}"))?;
        }
        Ok(instance)
    }));
    let logger = HostLogger {
        callback: logger,
        environment,
    };
    match made {
        Ok(Ok(instance)) => register(Component {
            instance,
            logger,
            logging_on,
            strings: Vec::new(),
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
        instance_environment,
        log_message,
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
        HostLogger {
            callback: log_message,
            environment: instance_environment,
        }
        .log(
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
        instance_environment,
        log_message,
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
    HostLogger {
        callback: log_message,
        environment: instance_environment,
    }
    .log(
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
    let _ = catch_unwind(|| {
        let mut registry = registry();
        match registry.live.remove(&handle) {
            Some(live) => {
                if registry.freed.len() == FREED_REMEMBERED {
                    registry.freed.pop_front();
                }
                registry.freed.push_back((handle, live.logger));
                drop(registry);
                // The instance is dropped here, or by the call that still holds it.
                drop(live);
            }
            None => {
                let (why, logger) = not_live(&registry, handle);
                drop(registry);
                if let Some(logger) = logger {
                    logger.log(ERROR, &format!("fmi3FreeInstance: refused: {why}"));
                }
            }
        }
    });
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

/// The value references and values of a get or set call, checked for null and length.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements.
unsafe fn references<'a>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    n_values: usize,
) -> Result<&'a [ValueReference], FmuError> {
    if n_values != n_value_references {
        return Err(FmuError::WrongLength {
            function,
            what: "values",
            given: n_values,
            expected: n_value_references,
        });
    }
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    unsafe { slice(value_references, n_value_references) }
        .ok_or_else(|| null_argument(function, "valueReferences"))
}

/// The value references of a get call and the host's array their values go to, checked
/// for null and for equal lengths.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements, the values writable, all
/// valid and unaliased for `'a`.
unsafe fn get_arrays<'a, T>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut T,
    n_values: usize,
) -> Result<(&'a [ValueReference], &'a mut [T]), FmuError> {
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    let refs = unsafe { references(function, value_references, n_value_references, n_values) }?;
    // SAFETY: the caller passes the host's writable array of `n_values` values.
    let out =
        unsafe { slice_mut(values, n_values) }.ok_or_else(|| null_argument(function, "values"))?;
    Ok((refs, out))
}

/// The value references of a set call and the host's array of their values, checked for
/// null and for equal lengths.
///
/// # Safety
/// Non-null pointers must point to the given numbers of elements, valid for `'a`.
unsafe fn set_arrays<'a, T>(
    function: &'static str,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const T,
    n_values: usize,
) -> Result<(&'a [ValueReference], &'a [T]), FmuError> {
    // SAFETY: the caller passes the host's array of `n_value_references` references.
    let refs = unsafe { references(function, value_references, n_value_references, n_values) }?;
    // SAFETY: the caller passes the host's array of `n_values` values.
    let given =
        unsafe { slice(values, n_values) }.ok_or_else(|| null_argument(function, "values"))?;
    Ok((refs, given))
}

/// The get and set functions of a type whose values cross the C API as they are.
macro_rules! values_of_type {
    ($(
        $(#[$get_doc:meta])* $get:ident => $get_method:ident,
        $(#[$set_doc:meta])* $set:ident => $set_method:ident,
        $t:ty;
    )*) => {$(
        #[unsafe(no_mangle)]
        $(#[$get_doc])*
        pub extern "C" fn $get(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            values: *mut $t,
            n_values: usize,
        ) -> Status {
            with_component(instance, stringify!($get), |c| {
                // SAFETY: the host passes arrays of the lengths it gives (FMI 3.0, 2.2.6.2),
                // the values writable.
                let (refs, out) = unsafe {
                    get_arrays(stringify!($get), value_references, n_value_references, values, n_values)
                }?;
                for (slot, &vr) in out.iter_mut().zip(refs) {
                    *slot = c.instance.$get_method(vr)?;
                }
                Ok(OK)
            })
        }

        #[unsafe(no_mangle)]
        $(#[$set_doc])*
        pub extern "C" fn $set(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            values: *const $t,
            n_values: usize,
        ) -> Status {
            with_component(instance, stringify!($set), |c| {
                // SAFETY: the host passes arrays of the lengths it gives (FMI 3.0, 2.2.6.2).
                let (refs, given) = unsafe {
                    set_arrays(stringify!($set), value_references, n_value_references, values, n_values)
                }?;
                for (&vr, &value) in refs.iter().zip(given) {
                    c.instance.$set_method(vr, value)?;
                }
                Ok(OK)
            })
        }
    )*};
}

values_of_type! {
    /// `fmi3GetFloat64`.
    fmi3GetFloat64 => get_float64,
    /// `fmi3SetFloat64`: a non-finite value, or a parameter of the wrong mode, is refused.
    fmi3SetFloat64 => set_float64,
    f64;
    /// `fmi3GetBoolean`.
    fmi3GetBoolean => get_boolean,
    /// `fmi3SetBoolean`.
    fmi3SetBoolean => set_boolean,
    bool;
}

#[unsafe(no_mangle)]
/// `fmi3GetString`: the strings stay valid until the next `fmi3GetString` on the instance.
pub extern "C" fn fmi3GetString(
    instance: Instance3,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> Status {
    with_component(instance, "fmi3GetString", |c| {
        // SAFETY: the host passes arrays of the lengths it gives, the values writable.
        let (refs, out) = unsafe {
            get_arrays(
                "fmi3GetString",
                value_references,
                n_value_references,
                values,
                n_values,
            )
        }?;
        let mut strings = Vec::with_capacity(refs.len());
        for &vr in refs {
            strings.push(c_string(&c.instance.get_string(vr)?));
        }
        for (slot, string) in out.iter_mut().zip(&strings) {
            *slot = string.as_ptr();
        }
        c.strings = strings;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
/// `fmi3SetString`.
pub extern "C" fn fmi3SetString(
    instance: Instance3,
    value_references: *const ValueReference,
    n_value_references: usize,
    values: *const *const c_char,
    n_values: usize,
) -> Status {
    with_component(instance, "fmi3SetString", |c| {
        // SAFETY: the host passes arrays of the lengths it gives.
        let (refs, given) = unsafe {
            set_arrays(
                "fmi3SetString",
                value_references,
                n_value_references,
                values,
                n_values,
            )
        }?;
        for (&vr, &pointer) in refs.iter().zip(given) {
            // SAFETY: each entry is a NUL-terminated string of the host, or null.
            let text = unsafe { host_str(pointer) }
                .ok_or_else(|| null_argument("fmi3SetString", "values (a UTF-8 string)"))?;
            c.instance.set_string(vr, text)?;
        }
        Ok(OK)
    })
}

/// Get and set functions of variables the FMU has none of: an empty call succeeds, any
/// reference is unknown. Each takes the instance and the value references, then the
/// arguments listed.
macro_rules! no_variables_of_type {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[unsafe(no_mangle)]
        /// No variable of this type: any reference is refused.
        pub extern "C" fn $name(
            instance: Instance3,
            value_references: *const ValueReference,
            n_value_references: usize,
            $($arg: $t),*
        ) -> Status {
            with_component(instance, stringify!($name), |_| {
                // SAFETY: the host passes an array of `n_value_references` references.
                unsafe { first_unknown(value_references, n_value_references) }
            })
        }
    )*};
}

/// `Ok` for no references, else the first as unknown.
///
/// # Safety
/// A non-null `value_references` must point to `n_value_references` references.
unsafe fn first_unknown(
    value_references: *const ValueReference,
    n_value_references: usize,
) -> Result<Status, FmuError> {
    if n_value_references == 0 {
        return Ok(OK);
    }
    // SAFETY: the host passes an array of `n_value_references` references.
    let refs = unsafe { slice(value_references, n_value_references) };
    Err(FmuError::UnknownReference {
        value_reference: refs.and_then(|r| r.first().copied()).unwrap_or(0),
    })
}

no_variables_of_type! {
    fmi3GetFloat32(_values: *mut f32, _n_values: usize);
    fmi3SetFloat32(_values: *const f32, _n_values: usize);
    fmi3GetInt8(_values: *mut i8, _n_values: usize);
    fmi3SetInt8(_values: *const i8, _n_values: usize);
    fmi3GetUInt8(_values: *mut u8, _n_values: usize);
    fmi3SetUInt8(_values: *const u8, _n_values: usize);
    fmi3GetInt16(_values: *mut i16, _n_values: usize);
    fmi3SetInt16(_values: *const i16, _n_values: usize);
    fmi3GetUInt16(_values: *mut u16, _n_values: usize);
    fmi3SetUInt16(_values: *const u16, _n_values: usize);
    fmi3GetInt32(_values: *mut i32, _n_values: usize);
    fmi3SetInt32(_values: *const i32, _n_values: usize);
    fmi3GetUInt32(_values: *mut u32, _n_values: usize);
    fmi3SetUInt32(_values: *const u32, _n_values: usize);
    fmi3GetInt64(_values: *mut i64, _n_values: usize);
    fmi3SetInt64(_values: *const i64, _n_values: usize);
    fmi3GetUInt64(_values: *mut u64, _n_values: usize);
    fmi3SetUInt64(_values: *const u64, _n_values: usize);
    fmi3GetBinary(_value_sizes: *mut usize, _values: *mut *const u8, _n_values: usize);
    fmi3SetBinary(_value_sizes: *const usize, _values: *const *const u8, _n_values: usize);
    fmi3GetClock(_values: *mut bool);
    fmi3SetClock(_values: *const bool);
}

/// Functions the FMU does not provide: they log why and return `fmi3Error`.
macro_rules! unsupported {
    ($($name:ident($($arg:ident: $t:ty),*) => $reason:expr;)*) => {$(
        #[unsafe(no_mangle)]
        /// Not provided by this FMU: logs why and returns `fmi3Error`.
        pub extern "C" fn $name(instance: Instance3, $($arg: $t),*) -> Status {
            $(let _ = $arg;)*
            with_component(instance, stringify!($name), |_| {
                Err(FmuError::Unsupported { function: stringify!($name), reason: $reason })
            })
        }
    )*};
}

const NO_FMU_STATE: &str = "canGetAndSetFMUState=\"false\": restart the instance instead";
const NO_CLOCKS: &str = "the model has no clocks";
const NO_DEPENDENCIES: &str = "the model description lists no dependencies: every output \
                               depends on every state and input";

unsupported! {
    fmi3GetNumberOfVariableDependencies(_vr: ValueReference, _n: *mut usize)
        => NO_DEPENDENCIES;
    fmi3GetVariableDependencies(_dependent: ValueReference, _element_indices: *mut usize,
        _independents: *mut ValueReference, _independent_indices: *mut usize,
        _kinds: *mut c_int, _n: usize) => NO_DEPENDENCIES;
    fmi3GetFMUState(_state: *mut *mut c_void) => NO_FMU_STATE;
    fmi3SetFMUState(_state: *mut c_void) => NO_FMU_STATE;
    fmi3FreeFMUState(_state: *mut *mut c_void) => NO_FMU_STATE;
    fmi3SerializedFMUStateSize(_state: *mut c_void, _size: *mut usize) => NO_FMU_STATE;
    fmi3SerializeFMUState(_state: *mut c_void, _bytes: *mut u8, _size: usize) => NO_FMU_STATE;
    fmi3DeserializeFMUState(_bytes: *const u8, _size: usize, _state: *mut *mut c_void)
        => NO_FMU_STATE;
    fmi3GetDirectionalDerivative(_unknowns: *const ValueReference, _n_unknowns: usize,
        _knowns: *const ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize)
        => "providesDirectionalDerivatives=\"false\"";
    fmi3GetAdjointDerivative(_unknowns: *const ValueReference, _n_unknowns: usize,
        _knowns: *const ValueReference, _n_knowns: usize, _seed: *const f64, _n_seed: usize,
        _sensitivity: *mut f64, _n_sensitivity: usize)
        => "providesAdjointDerivatives=\"false\"";
    fmi3EnterConfigurationMode() => "the model has no structural parameters";
    fmi3ExitConfigurationMode() => "the model has no structural parameters";
    fmi3GetIntervalDecimal(_vrs: *const ValueReference, _n: usize, _intervals: *mut f64,
        _qualifiers: *mut c_int) => NO_CLOCKS;
    fmi3GetIntervalFraction(_vrs: *const ValueReference, _n: usize, _counters: *mut u64,
        _resolutions: *mut u64, _qualifiers: *mut c_int) => NO_CLOCKS;
    fmi3GetShiftDecimal(_vrs: *const ValueReference, _n: usize, _shifts: *mut f64)
        => NO_CLOCKS;
    fmi3GetShiftFraction(_vrs: *const ValueReference, _n: usize, _counters: *mut u64,
        _resolutions: *mut u64) => NO_CLOCKS;
    fmi3SetIntervalDecimal(_vrs: *const ValueReference, _n: usize, _intervals: *const f64)
        => NO_CLOCKS;
    fmi3SetIntervalFraction(_vrs: *const ValueReference, _n: usize, _counters: *const u64,
        _resolutions: *const u64) => NO_CLOCKS;
    fmi3SetShiftDecimal(_vrs: *const ValueReference, _n: usize, _shifts: *const f64)
        => NO_CLOCKS;
    fmi3SetShiftFraction(_vrs: *const ValueReference, _n: usize, _counters: *const u64,
        _resolutions: *const u64) => NO_CLOCKS;
    fmi3EvaluateDiscreteStates() => "the model has no discrete states";
    fmi3GetOutputDerivatives(_vrs: *const ValueReference, _n: usize, _orders: *const i32,
        _values: *mut f64, _n_values: usize) => "maxOutputDerivativeOrder is 0";
    fmi3ActivateModelPartition(_clock: ValueReference, _time: f64)
        => "this FMU provides Model Exchange and Co-Simulation only";
}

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

/// Copies `values` into the host's array of `n` entries, which must match.
///
/// # Safety
/// A non-null `out` must point to `n` writable values.
unsafe fn copy_out(
    function: &'static str,
    what: &'static str,
    values: &[f64],
    out: *mut f64,
    n: usize,
) -> Result<Status, FmuError> {
    if n != values.len() {
        return Err(FmuError::WrongLength {
            function,
            what,
            given: n,
            expected: values.len(),
        });
    }
    // SAFETY: the host passes a writable array of `n` values.
    let out = unsafe { slice_mut(out, n) }.ok_or_else(|| null_argument(function, what))?;
    out.copy_from_slice(values);
    Ok(OK)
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

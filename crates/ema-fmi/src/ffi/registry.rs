//! The instances this library made, by handle, each with the host's logger; and how a call
//! runs on one: looked up, locked, its panics caught and its errors logged.

use crate::error::FmuError;
use crate::instance::Instance;
use std::collections::{BTreeMap, VecDeque};
use std::ffi::{CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};

pub(super) type Status = c_int;
pub(super) const OK: Status = 0;
const WARNING: Status = 1;
pub(super) const ERROR: Status = 3;
pub(super) const FATAL: Status = 4;

pub(super) type ValueReference = u32;
pub(super) type Instance3 = *mut c_void;
pub(super) type LogMessage = Option<
    unsafe extern "C" fn(
        environment: *mut c_void,
        status: Status,
        category: *const c_char,
        message: *const c_char,
    ),
>;

/// The FMI 2.0 logger (`fmi2CallbackLogger`): the message is a printf format, so the text
/// goes through `"%s"`.
pub(super) type Logger2 = Option<
    unsafe extern "C" fn(
        environment: *mut c_void,
        instance_name: *const c_char,
        status: Status,
        category: *const c_char,
        message: *const c_char,
        ...
    ),
>;

/// What an `fmi3Instance` or `fmi2Component` stands for: the instance and the host's logger.
pub(super) struct Component {
    pub(super) instance: Instance,
    pub(super) logger: HostLogger,
    pub(super) logging_on: bool,
    /// Keeps the strings of the last `fmi3GetString` or `fmi2GetString` alive for the host.
    pub(super) strings: Vec<CString>,
    /// The tolerance and start time of `fmi2SetupExperiment`, given to the instance at
    /// `fmi2EnterInitializationMode` (FMI 3.0 passes them to its own).
    pub(super) experiment: Experiment,
}

/// What `fmi2SetupExperiment` set: the host's tolerance (if it defined one) and start time.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Experiment {
    pub(super) tolerance: Option<f64>,
    pub(super) start_time: f64,
}

/// The host's logger, of the version it instantiated through, and the environment it is
/// called with.
#[derive(Clone)]
pub(super) enum HostLogger {
    /// `fmi3LogMessageCallback`.
    Fmi3 {
        callback: LogMessage,
        environment: *mut c_void,
    },
    /// `fmi2CallbackLogger`, which also takes the instance's name.
    Fmi2 {
        callback: Logger2,
        environment: *mut c_void,
        instance_name: Arc<CString>,
    },
}

// SAFETY: the environment is an opaque value of the host that this library never
// dereferences: it only hands it back to the host's own callback, which the standard lets the
// host call from whichever thread calls the FMU.
unsafe impl Send for HostLogger {}

/// A C string for a message: interior NULs become spaces.
pub(super) fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', " ")).unwrap_or_default()
}

impl HostLogger {
    /// Logs `message` with `status` through the host's callback, if it gave one.
    pub(super) fn log(&self, status: Status, message: &str) {
        let category = c_string(match status {
            OK => "logEvents",
            WARNING => "logStatusWarning",
            _ => "logStatusError",
        });
        let message = c_string(message);
        match self {
            HostLogger::Fmi3 {
                callback: Some(logger),
                environment,
            } => {
                // SAFETY: `logger` is the host's non-null fmi3LogMessageCallback given at
                // instantiation, called with the environment it gave and two NUL-terminated
                // strings that outlive the call.
                unsafe { logger(*environment, status, category.as_ptr(), message.as_ptr()) };
            }
            HostLogger::Fmi2 {
                callback: Some(logger),
                environment,
                instance_name,
            } => {
                // SAFETY: `logger` is the host's non-null fmi2CallbackLogger given at
                // instantiation, called with its environment, NUL-terminated strings that
                // outlive the call, and the format "%s" with the one string it reads.
                unsafe {
                    logger(
                        *environment,
                        instance_name.as_ptr(),
                        status,
                        category.as_ptr(),
                        c"%s".as_ptr(),
                        message.as_ptr(),
                    )
                };
            }
            HostLogger::Fmi3 { callback: None, .. } | HostLogger::Fmi2 { callback: None, .. } => {}
        }
    }

    /// The function that frees an instance of this logger's version.
    fn free_function(&self) -> &'static str {
        match self {
            HostLogger::Fmi3 { .. } => "fmi3FreeInstance",
            HostLogger::Fmi2 { .. } => "fmi2FreeInstance",
        }
    }
}

impl Component {
    /// Logs `message` with `status`; an `OK` message only with debug logging on.
    pub(super) fn log(&self, status: Status, message: &str) {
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
pub(super) fn register(component: Component) -> Instance3 {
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
    registry.last_logger = Some(component.logger.clone());
    let handle = HANDLE_TAG | serial;
    let logger = component.logger.clone();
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
        return ("the instance is null".into(), registry.last_logger.clone());
    }
    if handle & !SERIAL_MASK == HANDLE_TAG && (handle & SERIAL_MASK) < registry.next {
        let logger = registry
            .freed
            .iter()
            .find(|(h, _)| *h == handle)
            .map(|(_, logger)| logger.clone())
            .or_else(|| registry.last_logger.clone());
        let by = logger
            .as_ref()
            .map_or("its FreeInstance", HostLogger::free_function);
        return (format!("instance {handle:#x} was freed by {by}"), logger);
    }
    (
        format!(
            "{handle:#x} is not an instance of this FMU (not returned by fmi3Instantiate* or \
             fmi2Instantiate)"
        ),
        registry.last_logger.clone(),
    )
}

/// Runs `body` on the component behind `instance`, catching panics and turning errors into
/// `fmi3Error` (`fmi2Error`, the same value) with a log message. A handle that is not live, or
/// an instance already in a call (re-entered from the host's logger, or called from two
/// threads at once, which the standard does not allow), is refused with that error.
pub(super) fn with_component(
    instance: Instance3,
    function: &'static str,
    body: impl FnOnce(&mut Component) -> Result<Status, FmuError>,
) -> Status {
    let handle = instance.addr();
    let found = {
        let registry = registry();
        match registry.live.get(&handle) {
            Some(live) => Ok((Arc::clone(&live.component), live.logger.clone())),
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

/// Frees the instance behind `handle`: it is dropped here, or by the call that still holds
/// it. A handle that is not live (freed already, null, foreign) is logged and left alone.
pub(super) fn free(handle: usize, function: &'static str) {
    let mut registry = registry();
    match registry.live.remove(&handle) {
        Some(live) => {
            if registry.freed.len() == FREED_REMEMBERED {
                registry.freed.pop_front();
            }
            registry.freed.push_back((handle, live.logger.clone()));
            drop(registry);
            drop(live);
        }
        None => {
            let (why, logger) = not_live(&registry, handle);
            drop(registry);
            if let Some(logger) = logger {
                logger.log(ERROR, &format!("{function}: refused: {why}"));
            }
        }
    }
}

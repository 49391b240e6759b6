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

/// What an `fmi3Instance` stands for: the instance and the host's logger.
pub(super) struct Component {
    pub(super) instance: Instance,
    pub(super) logger: HostLogger,
    pub(super) logging_on: bool,
    /// Keeps the strings of the last `fmi3GetString` alive for the host.
    pub(super) strings: Vec<CString>,
}

/// The host's logger and the environment it is called with.
#[derive(Clone, Copy)]
pub(super) struct HostLogger {
    pub(super) callback: LogMessage,
    pub(super) environment: *mut c_void,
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
    pub(super) fn log(self, status: Status, message: &str) {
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
pub(super) fn with_component(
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

/// Frees the instance behind `handle`: it is dropped here, or by the call that still holds
/// it. A handle that is not live (freed already, null, foreign) is logged and left alone.
pub(super) fn free(handle: usize) {
    let mut registry = registry();
    match registry.live.remove(&handle) {
        Some(live) => {
            if registry.freed.len() == FREED_REMEMBERED {
                registry.freed.pop_front();
            }
            registry.freed.push_back((handle, live.logger));
            drop(registry);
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
}

//! Stopping every run of the process from outside: a caller that must honour Ctrl-C (the Python
//! bindings) or a signal requests it, every integration in progress then fails with
//! [`SolverError::Interrupted`](super::SolverError::Interrupted) within 256 steps, and so does
//! every one started until the request is withdrawn.
//!
//! It is process-wide because the runs to stop are on threads the requester does not know
//! (rayon's workers of a sweep or a Monte Carlo study); a request is an event for the whole
//! process, as the signal that causes it is.

use std::sync::atomic::{AtomicUsize, Ordering};

/// Requests outstanding: a count, so that two callers interrupting at once each withdraw
/// only their own.
static REQUESTS: AtomicUsize = AtomicUsize::new(0);

/// Requests that every run stop, until the returned guard is dropped.
#[must_use = "the request is withdrawn when the guard is dropped"]
pub fn request() -> Request {
    REQUESTS.fetch_add(1, Ordering::SeqCst);
    Request { _private: () }
}

/// Whether a stop is requested. Cheap (one atomic load): a loop over samples may call it
/// before each.
pub fn requested() -> bool {
    REQUESTS.load(Ordering::Relaxed) > 0
}

/// An outstanding request; dropping it withdraws it.
#[derive(Debug)]
pub struct Request {
    _private: (),
}

impl Drop for Request {
    fn drop(&mut self) {
        REQUESTS.fetch_sub(1, Ordering::SeqCst);
    }
}

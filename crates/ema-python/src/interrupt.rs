//! Long computations with the interpreter released, interrupted by a signal (Ctrl-C).

use pyo3::prelude::*;

/// How often a long computation looks for a signal (Ctrl-C), s: well inside the 0.5 s in
/// which a `KeyboardInterrupt` must arrive, and rare enough to cost nothing.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// Runs `work` with the interpreter released, on a thread of its own, while this thread looks
/// for signals every [`SIGNAL_POLL`]. When a signal handler raises (Ctrl-C gives
/// `KeyboardInterrupt`), every run in progress is interrupted
/// ([`ema_solver::integrate::interrupt`]: the integrations of all rayon workers stop within a
/// few hundred steps, and the samples not yet started are skipped), the work is waited for,
/// and the handler's exception is raised. A panic of the work arrives as a `RuntimeError`
/// with its message, never as a Rust panic across the boundary.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let (sender, receiver) = std::sync::mpsc::channel();
        let worker = scope.spawn(move || {
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            // The receiver lives until the scope ends; a failed send has nobody to tell.
            let _ = sender.send(());
            result
        });
        let mut receiver = receiver;
        loop {
            // The receiver is moved in and back: it may be used from one thread at a time.
            let (finished, back) = py.detach(move || {
                let finished = !matches!(
                    receiver.recv_timeout(SIGNAL_POLL),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout)
                );
                (finished, receiver)
            });
            receiver = back;
            if finished {
                break;
            }
            if let Err(raised) = py.check_signals() {
                let _stop = ema_solver::integrate::interrupt::request();
                // Waited for with the interpreter released, so that the handler's thread and
                // any other can run meanwhile; its result is dropped.
                let _ = py.detach(|| worker.join());
                return Err(raised);
            }
        }
        let outcome = py.detach(|| worker.join());
        // A signal that arrived as the work finished is raised now, before any result is
        // turned into Python objects.
        py.check_signals()?;
        match outcome {
            Ok(Ok(value)) => Ok(value),
            Ok(Err(panic)) | Err(panic) => Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "internal error in ema (please report it): {}",
                panic_text(&panic)
            ))),
        }
    })
}

/// The message of a panic's payload.
fn panic_text(payload: &Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_owned())
}

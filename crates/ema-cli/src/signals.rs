//! SIGINT, SIGTERM and SIGHUP: remove the temporary output files, say on stderr which
//! signal stopped the run and which outputs were not written, then exit with the
//! conventional code `128 + signal` (130, 143, 129).
//!
//! No destructor runs when a signal ends the process, so without this an interrupted
//! `ema simulate --out` would leave its multi-megabyte `.NAME.PID.N.tmp` behind. The handler
//! is `signal-hook`'s iterator: a plain thread woken by the signal, so the clean-up is
//! ordinary code, not code restricted to what is async-signal-safe.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Starts the thread that waits for the signals. If they cannot be registered the defaults
/// stay in force: the process still ends on them, only its temporary file may stay behind.
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let spawned = std::thread::Builder::new()
        .name("ema-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let unwritten = ema_system::output::remove_pending_temporaries();
                crate::stderr::report(&stopped_message(signal, &unwritten));
                std::process::exit(128 + signal);
            }
        });
    // Without the thread the default actions stay, as above.
    drop(spawned);
}

/// The one line printed when `signal` stops the program, naming the outputs left unwritten.
fn stopped_message(signal: i32, unwritten: &[std::path::PathBuf]) -> String {
    let name = match signal {
        SIGINT => "SIGINT (Ctrl-C)",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    };
    if unwritten.is_empty() {
        format!("error: stopped by {name} before the command finished")
    } else {
        let files: Vec<String> = unwritten
            .iter()
            .map(|p| ema_system::error::shown(&p.display().to_string()))
            .collect();
        format!(
            "error: stopped by {name} before the command finished: {} not written (an \
             existing file there is left as it was, the partial output removed)",
            files.join(", ")
        )
    }
}

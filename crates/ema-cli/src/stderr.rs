//! The one line a command writes to stderr: an error, a cause, what `--verbose` adds, why a
//! signal stopped the run.

/// Writes one line to stderr, with every control character escaped (a path or a value
/// quoted in a message cannot break the line or send an escape sequence to the terminal).
/// A stderr that cannot be written (`2>/dev/full`, a closed descriptor) is ignored: the exit
/// code still says what happened.
pub(crate) fn report(line: &str) {
    use std::io::Write as _;
    let mut text = String::with_capacity(line.len() + 1);
    for c in line.chars() {
        if c.is_control() {
            text.extend(c.escape_default());
        } else {
            text.push(c);
        }
    }
    text.push('\n');
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

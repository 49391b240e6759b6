//! What the CLI test crates share: running the `ema` binary and reading its JSON.

use std::process::Command;

/// Runs `ema` with `args`: the exit code, stdout and stderr.
pub fn ema(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ema"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The JSON `ema` prints for `args`, which must succeed.
pub fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = ema(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

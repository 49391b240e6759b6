#!/usr/bin/env bash
# Builds the FMU's library and the native host, and times fmi3DoStep (see harness.c).
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
cd "$root"
cargo build --release -p ema-fmi >&2
out="${TMPDIR:-/tmp}/ema-fmi-harness"
gcc -O2 -std=c11 -Wall -Wextra -Werror -o "$out" crates/ema-bench/fmi/harness.c -ldl
"$out" target/release/libema_fmi.so crates/ema-system/data/command-profile.csv "$@"

//! What `ema margins` and `ema modes` print is what the docs print: the position loop's
//! margins and the first modes, each figure read from the page and checked at its printed
//! precision (the library's figures are pinned in ema-system's tests; these are the CLI's).
#![allow(clippy::unwrap_used)]

mod common;
#[path = "../../ema-system/tests/doc_figures/mod.rs"]
mod doc_figures;

use common::json;
use doc_figures::Doc;

#[test]
fn the_margins_the_cli_prints_are_the_documented_ones() {
    let m = json(&["margins", "--json"]);
    let value = |key: &str| m[key].as_f64().unwrap();
    Doc::read("studies.md").check(
        "| motor resolver | 45.25 dB at 74.9 Hz | 83.9° | 1.78 Hz |",
        &[
            value("gain_margin_db"),
            value("phase_crossover_hz"),
            value("phase_margin_deg"),
            value("crossover_hz"),
        ],
    );
}

#[test]
fn the_first_modes_the_cli_prints_are_the_documented_ones() {
    let m = json(&["modes", "--json"]);
    let first = |group: &str, key: &str| m[group][0][key].as_f64().unwrap();
    Doc::read("linear-analysis.md").check(
        "Its structural damping is only ζ = 0.0034; with motor-resolver feedback the controller \
         adds almost nothing (ζ = 0.0077)",
        &[
            first("structural", "damping_ratio"),
            first("closed_loop", "damping_ratio"),
        ],
    );
    Doc::read("studies.md").check(
        "| first structural mode | 8.877 Hz |",
        &[first("structural", "freq_hz")],
    );
    Doc::read("studies.md").check(
        "| first closed-loop mode | 8.888 Hz |",
        &[first("closed_loop", "freq_hz")],
    );
}

//! The headline results the docs state (README, docs/model.md, docs/studies.md), pinned: a
//! model change that moves any of them fails here, not silently in the prose.
//!
//! Each pin is checked twice:
//! - against the figure **as the docs print it**, to half a unit of its last printed digit
//!   (13.45 % means 13.445 ..= 13.455 %), so the printed number stays true;
//! - against the **reference value** at full precision, to [`NONLINEAR_TOLERANCE`] or
//!   [`LINEAR_TOLERANCE`], so a change far below the printing precision is caught too.
//!
//! The references and tolerances live only in [`PINS`] and the two constants: re-baselining
//! a metric (e.g. maxima taken over every accepted step instead of the metric grid) is an edit
//! of its reference there, with the measurement that justifies it.
#![allow(clippy::unwrap_used)]

use ema_system::linear::{LinearOptions, modes};
use ema_system::{
    EmaParameters, Metrics, NoTrace, ProfileMetrics, Scenario, SimulationOptions, StepMetrics,
    run_scenario,
};

/// Relative tolerance of the nonlinear pins (overshoot, max error, peak current) against their
/// reference values at DOPRI5's converged tolerances (rtol 1e-6, atol 1e-9,
/// `SimulationOptions::dormand_prince()`): the pins fix the model; the automatic default's
/// agreement with them within 0.1 % is `convergence.rs`'s.
///
/// Measured with `crates/ema-system/tests/convergence.rs`'s method (tolerances divided by 10,
/// then by 100), DOPRI5:
/// - step overshoot: 13.450043239 → 13.450047652 → 13.450047646 %, a tenfold change of
///   3.3e-7 relative, after which it is settled to 5e-10;
/// - profile max error: 2.486765544 mm at all three (change below 1e-12: the 1 ms metric grid
///   and max_step, not the tolerances, set it);
/// - profile peak current: 28.576859297 → 28.576859298 A (3.5e-11).
///
/// The largest tenfold change, 3.3e-7, bounds the integration error at the defaults; ten
/// times it, 3.3e-6, rounded up to 4e-6, is the margin for floating-point differences across
/// platforms (libm, FMA) that can change the adaptive step sequence. A result further off is
/// a model change. (For scale: the docs print these figures to about 4e-4 relative.)
const NONLINEAR_TOLERANCE: f64 = 4e-6;

/// Relative tolerance of the modal frequencies: they are eigenvalues of the exact Jacobian
/// (no integration), so only the eigen-solver's rounding on the balanced 14-state matrix
/// moves them (about 1e-14 for these well-separated modes); 1e-9 leaves five orders of
/// magnitude for platform differences and still catches any parameter or model change.
const LINEAR_TOLERANCE: f64 = 1e-9;

/// One pinned result.
struct Pin {
    /// What it is, and where the docs state it.
    what: &'static str,
    /// The figure as the docs print it, in the printed unit.
    printed: f64,
    /// Decimals the docs print it with.
    printed_decimals: i32,
    /// The reference value, full precision, in the printed unit (measured at the defaults).
    reference: f64,
    /// Relative tolerance against `reference`.
    tolerance: f64,
}

/// Every pinned headline result.
const PINS: [Pin; 5] = [
    Pin {
        what: "step overshoot, % (docs/model.md, docs/studies.md: 13.45 %)",
        printed: 13.45,
        printed_decimals: 2,
        reference: 13.450043239,
        tolerance: NONLINEAR_TOLERANCE,
    },
    Pin {
        what: "profile max error, mm (docs/model.md, docs/studies.md: 2.487 mm)",
        printed: 2.487,
        printed_decimals: 3,
        reference: 2.486765544,
        tolerance: NONLINEAR_TOLERANCE,
    },
    Pin {
        what: "profile peak current, A (docs/model.md: 28.58 A; docs/studies.md: 28.6 A)",
        printed: 28.58,
        printed_decimals: 2,
        reference: 28.576859297,
        tolerance: NONLINEAR_TOLERANCE,
    },
    Pin {
        what: "first structural mode, Hz (docs/model.md: 8.877 Hz)",
        printed: 8.877,
        printed_decimals: 3,
        reference: 8.876570310,
        tolerance: LINEAR_TOLERANCE,
    },
    Pin {
        what: "first closed-loop mode, Hz (docs/model.md: 8.888 Hz)",
        printed: 8.888,
        printed_decimals: 3,
        reference: 8.887500993,
        tolerance: LINEAR_TOLERANCE,
    },
];

fn pin(what: &str) -> &'static Pin {
    PINS.iter().find(|p| p.what.starts_with(what)).unwrap()
}

fn check(pin: &Pin, value: f64) {
    let half_unit = 0.5 * 10f64.powi(-pin.printed_decimals);
    // The printed figure was rounded from the reference: check the table itself first.
    assert!(
        (pin.reference - pin.printed).abs() <= half_unit,
        "{}: the reference {} does not round to the printed {}",
        pin.what,
        pin.reference,
        pin.printed
    );
    assert!(
        (value - pin.printed).abs() <= half_unit * (1.0 + 1e-12),
        "{}: {value} no longer rounds to the documented {}",
        pin.what,
        pin.printed
    );
    let relative = (value - pin.reference).abs() / pin.reference.abs();
    assert!(
        relative <= pin.tolerance,
        "{}: {value} is {relative:.2e} from the reference {} (tolerance {:.0e})",
        pin.what,
        pin.reference,
        pin.tolerance
    );
}

fn step() -> StepMetrics {
    let run = run_scenario(
        &EmaParameters::default(),
        Scenario::Step,
        None,
        &SimulationOptions::dormand_prince(),
        &mut NoTrace,
    )
    .unwrap();
    match run.metrics {
        Metrics::Step(m) => m,
        Metrics::Profile(_) => unreachable!("the step scenario gives step metrics"),
    }
}

fn profile() -> ProfileMetrics {
    let run = run_scenario(
        &EmaParameters::default(),
        Scenario::Profile,
        None,
        &SimulationOptions::dormand_prince(),
        &mut NoTrace,
    )
    .unwrap();
    match run.metrics {
        Metrics::Profile(m) => m,
        Metrics::Step(_) => unreachable!("the profile scenario gives profile metrics"),
    }
}

#[test]
fn the_step_overshoot_is_the_documented_one() {
    check(pin("step overshoot"), step().overshoot_percent);
}

#[test]
fn the_profile_max_error_and_peak_current_are_the_documented_ones() {
    let m = profile();
    check(pin("profile max error"), m.max_error_m * 1e3);
    check(pin("profile peak current"), m.peak_current_a);
}

#[test]
fn the_surface_modes_are_the_documented_ones() {
    let report = modes(&EmaParameters::default(), &LinearOptions::default()).unwrap();
    check(
        pin("first structural mode"),
        report.structural.modes[0].freq_hz,
    );
    check(
        pin("first closed-loop mode"),
        report.closed_loop.modes[0].freq_hz,
    );
}

#[test]
fn the_tolerances_would_catch_a_change_below_the_printing_precision() {
    // A pin is only useful if it is tighter than the docs' own rounding: otherwise the
    // reference check adds nothing to the printed one.
    for p in &PINS {
        let half_unit_relative = 0.5 * 10f64.powi(-p.printed_decimals) / p.printed;
        assert!(
            p.tolerance * 10.0 < half_unit_relative,
            "{}: tolerance {:.0e} vs printing {half_unit_relative:.0e}",
            p.what,
            p.tolerance
        );
    }
}

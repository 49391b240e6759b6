//! Sweeps: value parsing, grid order, determinism across thread counts, failing points.
#![allow(clippy::unwrap_used)]

use ema_system::sweep::{
    ModeMetrics, PointResult, SweepAxis, SweepOptions, SweepRow, SweepScenario, row_metrics,
    run_sweep, run_typed_sweep,
};
use ema_system::{EmaParameters, StepMetrics};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The modes sweep over `axes` from the default parameters, with the default options.
fn modes_from_defaults(axes: &[SweepAxis]) -> Vec<SweepRow> {
    run_sweep(
        &EmaParameters::default(),
        axes,
        SweepScenario::Modes,
        &SweepOptions::default(),
        &|_, _| {},
    )
    .unwrap()
}

#[test]
fn value_specifications_parse() {
    let list = SweepAxis::parse("prsm.clearance", "2e-6, 1e-5,5e-5").unwrap();
    assert_eq!(list.values, vec![2e-6, 1e-5, 5e-5]);
    let lin = SweepAxis::parse("structure.nut_mass", "lin:1:3:5").unwrap();
    assert_eq!(lin.values, vec![1.0, 1.5, 2.0, 2.5, 3.0]);
    let log = SweepAxis::parse("structure.anchorage_stiffness", "log:1e7:1e9:3").unwrap();
    assert!((log.values[1] - 1e8).abs() < 1e-3);
    for (key, spec) in [
        ("prsm.clearance", "1e-5,abc"),
        ("prsm.clearance", "log:0:1:3"),
        ("prsm.clearance", "lin:1:2"),
        ("prsm.clearance", "lin:1:2:1"),
        ("prsm.clearance", "1e-5,inf"),
        ("prsm.clearence", "1e-5"),
        ("controller.position_sensor", "1"),
    ] {
        assert!(SweepAxis::parse(key, spec).is_err(), "{key} {spec}");
    }
}

#[test]
fn grid_rows_come_in_order_and_count_progress() {
    let axes = [
        SweepAxis::parse("structure.anchorage_stiffness", "1e7,1e8").unwrap(),
        SweepAxis::parse("structure.transmission_stiffness", "1e7,5e7,1e8").unwrap(),
    ];
    let calls = AtomicUsize::new(0);
    let rows = run_sweep(
        &EmaParameters::default(),
        &axes,
        SweepScenario::Modes,
        &SweepOptions::default(),
        &|_, total| {
            assert_eq!(total, 6);
            calls.fetch_add(1, Ordering::Relaxed);
        },
    )
    .unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 6);
    let values: Vec<Vec<f64>> = rows.iter().map(|r| r.values.clone()).collect();
    assert_eq!(values[0], vec![1e7, 1e7]);
    assert_eq!(values[2], vec![1e7, 1e8]);
    assert_eq!(values[3], vec![1e8, 1e7]);
    // The first mode rises along each axis.
    let first = |i: usize| {
        let result: &PointResult = rows[i].outcome.as_ref().unwrap();
        result.modes().unwrap().structural.as_ref().unwrap().freq_hz
    };
    assert!(first(1) > first(0) && first(2) > first(1) && first(3) > first(0));
}

/// Every field of a step point as bits, so that equality means bit-identical.
fn step_bits(m: &StepMetrics) -> [Option<u64>; 4] {
    [
        Some(m.overshoot_percent.to_bits()),
        Some(m.residual_p2p_m.to_bits()),
        m.rise_time_s.map(f64::to_bits),
        m.settling_time_s.map(f64::to_bits),
    ]
}

#[test]
fn results_are_bit_identical_whatever_the_thread_count() {
    // Six points, so that 8 threads leave some idle and 2 threads each take several: any
    // dependence on scheduling or on shared state between points would show.
    let axes = [SweepAxis::parse("prsm.clearance", "2e-6,5e-6,1e-5,2e-5,3e-5,5e-5").unwrap()];
    let run = |threads| {
        run_typed_sweep::<StepMetrics>(
            &EmaParameters::default(),
            &axes,
            &SweepOptions {
                threads: Some(threads),
                ..SweepOptions::default()
            },
            &|_, _| {},
        )
        .unwrap()
        .iter()
        .map(|p| {
            (
                p.values[0].to_bits(),
                step_bits(p.outcome.as_ref().unwrap()),
            )
        })
        .collect::<Vec<_>>()
    };
    let one = run(1);
    assert_eq!(one.len(), 6);
    assert_eq!(one, run(2), "1 vs 2 threads");
    assert_eq!(one, run(8), "1 vs 8 threads");
    // The untyped rows carry the same numbers as the typed points.
    let rows = run_sweep(
        &EmaParameters::default(),
        &axes,
        SweepScenario::Step,
        &SweepOptions {
            threads: Some(8),
            ..SweepOptions::default()
        },
        &|_, _| {},
    )
    .unwrap();
    let untyped: Vec<_> = rows
        .iter()
        .map(|r| {
            let result = r.outcome.as_ref().unwrap();
            assert_eq!(
                row_metrics(result)[0].1.map(f64::to_bits),
                Some(result.step().unwrap().overshoot_percent.to_bits())
            );
            (r.values[0].to_bits(), step_bits(result.step().unwrap()))
        })
        .collect();
    assert_eq!(one, untyped);
}

#[test]
fn typed_sweeps_return_the_metrics_of_their_scenario() {
    let axes = [SweepAxis::parse("structure.anchorage_stiffness", "1e7,5e8").unwrap()];
    let points = run_typed_sweep::<ModeMetrics>(
        &EmaParameters::default(),
        &axes,
        &SweepOptions::default(),
        &|_, _| {},
    )
    .unwrap();
    let structural = |i: usize| {
        points[i]
            .outcome
            .as_ref()
            .unwrap()
            .structural
            .as_ref()
            .unwrap()
            .freq_hz
    };
    // A stiffer anchorage raises the first structural mode.
    assert!(structural(1) > structural(0));
    // The accessors of another scenario give nothing.
    let rows = modes_from_defaults(&axes);
    let result = rows[0].outcome.as_ref().unwrap();
    assert!(result.step().is_none() && result.profile().is_none());
    assert!(result.statistics().is_none());
    assert_eq!(result.modes(), points[0].outcome.as_ref().ok());
}

#[test]
fn a_failing_point_carries_its_error_and_the_others_run() {
    // A negative clearance is refused by validation: that row fails, the others succeed.
    let axes = [SweepAxis::parse("prsm.clearance", "2e-6,-1e-5").unwrap()];
    let rows = modes_from_defaults(&axes);
    assert!(rows[0].outcome.is_ok());
    let message = rows[1].outcome.as_ref().unwrap_err();
    assert!(message.contains("prsm.clearance"), "{message}");
}

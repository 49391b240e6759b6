//! Sweeps: value parsing, grid order, determinism across thread counts, failing points.
#![allow(clippy::unwrap_used, clippy::panic)]

use ema_system::EmaParameters;
use ema_system::sweep::{
    PointResult, SweepAxis, SweepOptions, SweepScenario, row_metrics, run_sweep,
};
use std::sync::atomic::{AtomicUsize, Ordering};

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
    let first = |i: usize| match rows[i].outcome.as_ref().unwrap() {
        PointResult::Modes(m) => m.structural.as_ref().unwrap().freq_hz,
        other => panic!("{other:?}"),
    };
    assert!(first(1) > first(0) && first(2) > first(1) && first(3) > first(0));
}

#[test]
fn results_are_bit_identical_whatever_the_thread_count() {
    let axes = [SweepAxis::parse("prsm.clearance", "2e-6,1e-5,2e-5,5e-5").unwrap()];
    let run = |threads| {
        run_sweep(
            &EmaParameters::default(),
            &axes,
            SweepScenario::Step,
            &SweepOptions {
                threads: Some(threads),
                ..SweepOptions::default()
            },
            &|_, _| {},
        )
        .unwrap()
        .iter()
        .map(|r| {
            row_metrics(r.outcome.as_ref().unwrap())
                .into_iter()
                .map(|(_, v)| v.map(f64::to_bits))
                .collect::<Vec<_>>()
        })
        .collect::<Vec<_>>()
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_failing_point_carries_its_error_and_the_others_run() {
    // A negative clearance is refused by validation: that row fails, the others succeed.
    let axes = [SweepAxis::parse("prsm.clearance", "2e-6,-1e-5").unwrap()];
    let rows = run_sweep(
        &EmaParameters::default(),
        &axes,
        SweepScenario::Modes,
        &SweepOptions::default(),
        &|_, _| {},
    )
    .unwrap();
    assert!(rows[0].outcome.is_ok());
    let message = rows[1].outcome.as_ref().unwrap_err();
    assert!(message.contains("prsm.clearance"), "{message}");
}

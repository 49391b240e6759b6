//! Criterion benchmarks of the calibration (`ema fit`).
//!
//! * `calibration/fit`: the calibration study's fit of four keys (seed 1) from the defaults,
//!   30–60 % away, over the study's 12 s trace;
//! * `calibration/run/*`: one run over that trace at the defaults, plain and with the exact
//!   sensitivities of the four keys, in one group so that their ratio is measured in one run.
//!
//! `sensitivity_cost` (an example) times the two runs in alternation and counts their
//! instructions under callgrind.
#![allow(clippy::unwrap_used, missing_docs)]

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use ema_bench::calibration::StudyRuns;
use ema_system::calibration::fit;
use ema_system::calibration::study::{study_request, study_trace};
use std::hint::black_box;
use std::time::Duration;

fn bench_calibration(c: &mut Criterion) {
    let study = study_trace(1).unwrap();
    let request = study_request().unwrap();
    let runs = StudyRuns::new(&study).unwrap();
    let mut group = c.benchmark_group("calibration");
    group
        .sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    group.bench_function("run/plain", |b| {
        b.iter(|| black_box(runs.plain(&study.trace).unwrap()));
    });
    group.bench_function("run/sensitivities", |b| {
        b.iter(|| black_box(runs.with_sensitivities(&study.trace).unwrap()));
    });
    group.measurement_time(Duration::from_secs(40));
    group.bench_function("fit", |b| {
        b.iter(|| black_box(fit(&study.defaults, &study.trace, &request).unwrap()));
    });
    group.finish();
}

criterion_group!(benches, bench_calibration);
criterion_main!(benches);

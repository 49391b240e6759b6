//! `profile` with a CSV trace streams: the peak heap does not grow with the length of the run.
//!
//! A global allocator tracks the live and the peak heap bytes of the process. The same
//! profile shape is run at 40 s and at 160 s, each writing every 1 ms sample as CSV into a
//! sink; the peak must stay under 50 MB and must not grow with the length beyond the size of
//! the command table itself.
// Implementing `GlobalAlloc` requires `unsafe impl` and calls to the `unsafe` methods of
// `System`; this test file (only) is allowed it for that purpose.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used)]

use ema_system::output::CsvTrace;
use ema_system::{EmaParameters, ProfileTable, Scenario, SimulationOptions, run_scenario};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct PeakTracking;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grow(bytes: usize) {
    let live = LIVE.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK.fetch_max(live, Ordering::Relaxed);
}

// SAFETY: every method forwards to `System` with the caller's layout and pointer unchanged,
// so `System`'s guarantees carry over; the bookkeeping touches only atomics and never
// allocates.
unsafe impl GlobalAlloc for PeakTracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grow(layout.size());
        // SAFETY: same layout as given to us, forwarded to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: `ptr` was allocated by `System` with this layout (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            grow(new_size - layout.size());
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        // SAFETY: `ptr` and `layout` come from a previous allocation by `System`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: PeakTracking = PeakTracking;

/// A sine command of `seconds` at 10 ms nodes.
fn profile(seconds: usize) -> ProfileTable {
    let n = seconds * 100 + 1;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let positions = times
        .iter()
        .map(|t| 0.05 * (std::f64::consts::TAU * t / 20.0).sin())
        .collect();
    ProfileTable::new(times, positions).unwrap()
}

/// Peak heap growth during one traced run, bytes.
fn peak_during_run(seconds: usize) -> (usize, usize) {
    let table = profile(seconds);
    let mut trace = CsvTrace::new(std::io::sink()).unwrap();
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    run_scenario(
        &EmaParameters::default(),
        Scenario::Profile,
        Some(&table),
        &SimulationOptions::default(),
        &mut trace,
    )
    .unwrap();
    trace.finish().unwrap();
    let table_bytes = 2 * table.times().len() * std::mem::size_of::<f64>();
    (PEAK.load(Ordering::Relaxed) - before, table_bytes)
}

#[test]
fn peak_heap_does_not_grow_with_the_length_of_a_traced_run() {
    let (short, short_table) = peak_during_run(40);
    let (long, long_table) = peak_during_run(160);
    eprintln!("peak heap growth: 40 s run {short} B, 160 s run {long} B");
    assert!(long < 50 << 20);
    // Whatever grows is the command table (copied once into the actuator and its
    // breakpoints), not the trace: 4x the length may add at most 3x that table again.
    let table_growth = 3 * (long_table - short_table) / 2;
    assert!(
        long <= short + 2 * table_growth + (64 << 10),
        "{short} -> {long}"
    );
}

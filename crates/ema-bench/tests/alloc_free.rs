//! The hot path allocates nothing: after construction, `Rk4Stepper::step` and
//! `Ros2Stepper::step` on the `Actuator` and a single `Actuator::rhs` call make no heap
//! allocation, and a Rosenbrock or TR-BDF2 solve allocates its buffers at set-up only (the
//! iteration matrix is inverted in place), however long the run and however many
//! factorisations it makes.
//!
//! A counting global allocator wraps the system allocator. It counts per thread (a
//! `const`-initialised thread-local `Cell`, which needs no allocation and no destructor), so
//! that allocations made meanwhile by the test harness or by other tests running on other
//! threads cannot be mistaken for the code under test's; a process-wide `AtomicUsize` total is
//! kept as well. Each test first checks that the counter does see an allocation (a positive
//! control), so a zero is not just a counter that never moves.
// Implementing `GlobalAlloc` requires `unsafe impl` and calls to the `unsafe` methods of
// `System`; the workspace denies `unsafe_code`, and this test file (only) is allowed it for
// that purpose. The library code of every crate stays free of `unsafe`.
#![allow(unsafe_code)]
#![allow(clippy::unwrap_used)]

use ema_bench::monolithic::STATE_COUNT;
use ema_solver::integrate::{Rk4Stepper, Ros2Stepper};
use ema_solver::system::OdeSystem;
use ema_system::{Actuator, Command, EmaParameters, ProfileTable};

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting every allocation (alloc, alloc_zeroed and realloc).
struct CountingAllocator;

/// Allocations made by the whole process.
static TOTAL_ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Allocations made by this thread. `const`-initialised and without destructor, so
    /// reading it never allocates and it is usable at any point of the thread's life.
    static THREAD_ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    TOTAL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    // `try_with` cannot fail for a destructor-less const thread-local, but it never panics.
    let _ = THREAD_ALLOCATIONS.try_with(|count| count.set(count.get() + 1));
}

fn thread_allocations() -> usize {
    THREAD_ALLOCATIONS.with(Cell::get)
}

// SAFETY: every method forwards its arguments unchanged to `System`, which implements
// `GlobalAlloc` correctly, so this allocator upholds exactly the contract `System` upholds
// (the returned pointers, their layouts and alignment are `System`'s). The only extra work is
// incrementing an atomic and a thread-local `Cell<usize>`, neither of which allocates,
// unwinds or touches the memory being managed, so it cannot re-enter the allocator.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's guarantees on `layout` are passed on unchanged.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: `ptr` was allocated by this allocator, i.e. by `System`, with `layout`; the
        // caller's guarantees on `new_size` are passed on unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by this allocator, i.e. by `System`, with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// The profile actuator (the command whose evaluation does the most: a table look-up).
fn profile_actuator() -> Actuator {
    let parameters = EmaParameters::default();
    Actuator::new(
        &parameters,
        Command::Profile(ProfileTable::builtin().unwrap()),
    )
    .unwrap()
}

/// The counter sees an allocation on this thread.
fn positive_control() {
    let before = thread_allocations();
    let total_before = TOTAL_ALLOCATIONS.load(Ordering::Relaxed);
    let v: Vec<f64> = black_box(Vec::with_capacity(16));
    drop(black_box(v));
    assert_eq!(
        thread_allocations(),
        before + 1,
        "the counter is not installed"
    );
    assert!(TOTAL_ALLOCATIONS.load(Ordering::Relaxed) > total_before);
}

#[test]
fn rk4_stepper_step_does_not_allocate() {
    positive_control();
    let actuator = profile_actuator();
    let mut stepper = Rk4Stepper::new(actuator.dimension());
    let mut state = actuator.initial_state();
    let h = 1e-4;
    // From rest at 1.5 s, where the profile (which starts moving at 1 s) is at 2.5 mm.
    let start = 1.5;
    // The first step after construction, then 10 000 more, all counted.
    let before = thread_allocations();
    for k in 0..10_000u32 {
        stepper.step(
            &actuator,
            start + f64::from(k) * h,
            h,
            black_box(&mut state),
        );
    }
    let allocations = thread_allocations() - before;
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 10 000 RK4 steps"
    );
    // The run did something (1 s of the profile, from 1.5 s): the rod moved and nothing blew up.
    assert!(state.iter().all(|x| x.is_finite()));
    assert!(state[7].abs() > 1e-4, "rod at {} m", state[7]);
}

#[test]
fn actuator_rhs_does_not_allocate() {
    positive_control();
    let actuator = profile_actuator();
    let mut state = [0.0; STATE_COUNT];
    state[1] = 0.02 / actuator.parameters().travel_per_motor_radian();
    state[2] = 150.0;
    state[0] = 12.0;
    let mut derivative = [0.0; STATE_COUNT];
    let before = thread_allocations();
    actuator.rhs(
        black_box(20.0),
        black_box(&state),
        black_box(&mut derivative),
    );
    let allocations = thread_allocations() - before;
    assert_eq!(allocations, 0, "{allocations} allocations in one rhs call");
    assert!(derivative.iter().all(|d| d.is_finite()));
}

/// Allocations of one solve of the profile over `[0, end]` with `options`, set-up included,
/// with an observer that allocates nothing; and the solve's statistics.
fn allocations_of_a_solve(
    end: f64,
    options: &ema_system::SimulationOptions,
) -> (usize, ema_solver::integrate::Statistics) {
    use ema_system::scenario::{Scenario, scenario_setup, solve_scenario};
    let mut setup = scenario_setup(Scenario::Profile, None).unwrap();
    setup.end_time = end;
    let actuator = profile_actuator();
    let mut peak = 0.0f64;
    let before = thread_allocations();
    let solution = solve_scenario(&actuator, &setup, options, &mut |_t: f64, x: &[f64]| {
        peak = peak.max(x[0].abs());
    })
    .unwrap();
    let allocations = thread_allocations() - before;
    assert!(peak > 0.0);
    (allocations, solution.statistics)
}

/// A longer run allocates nothing more: not per step, not per factorisation.
fn assert_allocations_at_set_up_only(options: &ema_system::SimulationOptions) {
    positive_control();
    let (short, short_statistics) = allocations_of_a_solve(2.0, options);
    let (long, long_statistics) = allocations_of_a_solve(8.0, options);
    eprintln!(
        "{:?}: allocations {short} over 2 s ({short_statistics:?}), {long} over 8 s \
         ({long_statistics:?})",
        options.method
    );
    // The longer run does more of everything the step loop does...
    assert!(long_statistics.accepted_steps > 2 * short_statistics.accepted_steps);
    assert!(long_statistics.jacobian_evaluations > short_statistics.jacobian_evaluations);
    assert!(long_statistics.factorisations > short_statistics.factorisations);
    // ...with the same small number of allocations: the buffers of the set-up.
    assert_eq!(short, long);
    assert!(short < 60, "{short} allocations at set-up");
}

#[test]
fn rosenbrock_allocates_only_at_set_up() {
    assert_allocations_at_set_up_only(&ema_system::SimulationOptions::rosenbrock());
}

#[test]
fn trbdf2_allocates_only_at_set_up() {
    assert_allocations_at_set_up_only(&ema_system::SimulationOptions::trbdf2());
}

#[test]
fn ros2_stepper_step_does_not_allocate() {
    positive_control();
    let actuator = profile_actuator();
    let mut state = actuator.initial_state();
    let h = 1e-3;
    let start = 1.5;
    let mut stepper = Ros2Stepper::new(&actuator, start, &state, h).unwrap();
    let before = thread_allocations();
    for k in 0..2_000u32 {
        stepper.step(&actuator, start + f64::from(k) * h, black_box(&mut state));
    }
    let allocations = thread_allocations() - before;
    assert_eq!(
        allocations, 0,
        "{allocations} allocations in 2000 ROS2 steps"
    );
    // 2 s of the profile at 1 ms, ten times RK4's stable step: nothing blew up, the rod moved.
    assert!(state.iter().all(|x| x.is_finite()));
    assert!(state[7].abs() > 1e-4, "rod at {} m", state[7]);
}

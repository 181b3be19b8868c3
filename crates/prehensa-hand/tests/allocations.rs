//! A step allocates nothing once warmed up: every benchmark scene is stepped past its warm-up
//! under a counting allocator, and the heap allocations made inside the timed steps (controllers,
//! the engine step, the report written into a reused `StepReport`) must be zero.
//!
//! A behaviour test, not a timed one: it counts allocations, whatever the machine's speed.

use prehensa_hand::anatomy::Side;
use prehensa_hand::benchmarks::{run_scene, ALLOCATION_COUNTER, SCENES};
use prehensa_hand::hand::Hand;
use prehensa_sim::alloc_count::{allocations_on_this_thread, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_counter_sees_an_allocation() {
    // The test below could not fail if the counter counted nothing.
    let before = allocations_on_this_thread();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations_on_this_thread() > before);
    drop(v);
}

#[test]
fn every_bench_scene_steps_without_allocating_after_warm_up() {
    ALLOCATION_COUNTER.set(allocations_on_this_thread).expect("installed once");
    let hand = Hand::default_hand(Side::Right);
    for scene in SCENES {
        for bench in run_scene(scene, &hand, 300).unwrap() {
            assert!(bench.steps >= 300, "{}: {} steps timed", bench.name, bench.steps);
            assert_eq!(bench.allocations_per_step, Some(0.0), "{}: heap allocations per step after warm-up", bench.name);
        }
    }
}

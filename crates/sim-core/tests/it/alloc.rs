//! `World::step` allocates nothing after construction.

use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

use sim_core::scenes;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The allocator counts every thread, so the measurement runs in a child process of this test
/// binary with a single test thread.
#[test]
fn step_allocates_nothing() {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(exe)
        .args([
            "alloc::measure_step_allocations",
            "--exact",
            "--test-threads=1",
            "--nocapture",
        ])
        .env(CHILD, "1")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    assert!(
        out.status.success() && text.contains("1 passed"),
        "child failed: {text}"
    );
}

const CHILD: &str = "SIM_CORE_ALLOC_CHILD";

#[test]
fn measure_step_allocations() {
    if std::env::var_os(CHILD).is_none() {
        return; // Only meaningful alone in a child process (see above).
    }
    let scene = scenes::sparring().unwrap();
    let mut world = scene.world();
    let pelvis = world.model().body_by_name("a_pelvis").unwrap();
    let n = world.model().nv();
    for _ in 0..5 {
        world.step(1e-3);
    }
    // A saved and restored state, or a cloned world, must not make the step allocate either
    // (after the clone's first step has restored its buffers' capacity).
    let saved = world.state().clone();
    world.set_state(saved).unwrap();
    let mut world = world.clone();
    world.step(1e-3);
    // Three rounds of 100 steps; the fewest allocations of a round is reported. A step that
    // allocates does so in every round, while a stray allocation by the test harness's own
    // threads lands in one round at most.
    let mut fewest = u64::MAX;
    for _ in 0..3 {
        let region = Region::new(GLOBAL);
        for i in 0..100 {
            world.tau_mut()[n - 1] = 0.1;
            world
                .apply_force(pelvis, glam::DVec3::new(0.0, 1.0, 0.0), glam::DVec3::X)
                .unwrap();
            if i % 2 == 0 {
                world.set_kinematic(pelvis, &[0.0; 6]).unwrap();
            }
            world.step(1e-3);
        }
        let stats = region.change();
        println!("allocations during 100 steps: {stats:?}");
        fewest = fewest.min((stats.allocations + stats.reallocations) as u64);
    }
    assert!(world.contacts().len() > 4, "the scene should be in contact");
    assert_eq!(fewest, 0, "World::step allocates");
}

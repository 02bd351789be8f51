//! `TrackRun::step` with the full controller stack allocates nothing after warm-up.

use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

use control::crowd::{default_animation, full_stack_options};
use control::track::TrackRun;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// The allocator counts every thread, so the measurement runs in a child process of this test
/// binary with a single test thread.
#[test]
fn track_step_allocates_nothing() {
    run_child("alloc::measure_track_step_allocations");
}

#[test]
fn track_step_with_a_state_machine_allocates_nothing() {
    run_child("alloc::measure_machine_step_allocations");
}

#[test]
fn track_step_with_capture_steps_allocates_nothing() {
    run_child("alloc::measure_stepping_allocations");
}

fn run_child(test: &str) {
    let exe = std::env::current_exe().unwrap_or_else(|e| panic!("{e}"));
    let out = std::process::Command::new(exe)
        .args([test, "--exact", "--test-threads=1", "--nocapture"])
        .env(CHILD, "1")
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    assert!(
        out.status.success() && text.contains("1 passed"),
        "child failed: {text}"
    );
}

const CHILD: &str = "CONTROL_ALLOC_CHILD";

/// Allocations and reallocations in each of `rounds` rounds of `steps` steps of `run`.
fn allocations_per_round(run: &mut TrackRun, rounds: usize, steps: usize) -> Vec<u64> {
    (0..rounds)
        .map(|_| {
            let region = Region::new(GLOBAL);
            for _ in 0..steps {
                run.step();
            }
            let stats = region.change();
            println!("allocations during {steps} steps: {stats:?}");
            (stats.allocations + stats.reallocations) as u64
        })
        .collect()
}

#[test]
fn measure_track_step_allocations() {
    if std::env::var_os(CHILD).is_none() {
        return; // Only meaningful alone in a child process (see above).
    }
    let anim = default_animation();
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, full_stack_options(1e-3))
        .unwrap_or_else(|e| panic!("{e}"));
    // Warm-up: the feet touch down and the balance term sees its support polygon.
    for _ in 0..200 {
        run.step();
    }
    // A cloned run (as a crowd makes) gets its buffers' capacity back in its first step.
    let mut run = run.clone();
    run.step();
    // Three rounds of 200 steps; the fewest allocations of a round is reported (a stray
    // allocation by the harness's own threads lands in one round at most).
    let fewest = allocations_per_round(&mut run, 3, 200)
        .into_iter()
        .min()
        .unwrap_or(u64::MAX);
    let m = run.metrics();
    assert!(!m.fell && !m.non_finite, "{m:?}");
    assert!(
        run.world.contacts().len() >= 4,
        "standing on the ground: {} contacts",
        run.world.contacts().len()
    );
    let balance = run.balance.as_ref().map(|b| b.support.hull().len());
    assert!(
        balance.is_some_and(|n| n >= 3),
        "a support polygon: {balance:?}"
    );
    assert_eq!(fewest, 0, "TrackRun::step allocates");
}

#[test]
fn measure_machine_step_allocations() {
    use control::state_machine::{MachineBuilder, Play, Trigger};
    if std::env::var_os(CHILD).is_none() {
        return; // Only meaningful alone in a child process (see above).
    }
    let anim = default_animation();
    let mut run = TrackRun::new(&anim.skeleton, &anim.clip, full_stack_options(1e-3))
        .unwrap_or_else(|e| panic!("{e}"));
    let curve = run.fit_clip(&anim.clip).unwrap_or_else(|e| panic!("{e}"));
    let mut b = MachineBuilder::new();
    let a = b.state("a", curve.clone(), Play::Loop);
    let c = b.state("c", curve, Play::Once);
    b.transition(a, c, Trigger::Command("go".into()), 0.1);
    b.transition(c, a, Trigger::Timer(0.05), 0.1);
    run.play(b.build(a).unwrap_or_else(|e| panic!("{e}")))
        .unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..200 {
        run.step();
    }
    // Rounds of 200 steps, each with a command, two transitions and their blends.
    let mut fewest = u64::MAX;
    for _ in 0..3 {
        let region = Region::new(GLOBAL);
        let machine = run
            .reference
            .machine_mut()
            .unwrap_or_else(|| panic!("a machine"));
        assert!(machine.command("go"));
        for _ in 0..200 {
            run.step();
        }
        let stats = region.change();
        println!("allocations during 200 steps: {stats:?}");
        fewest = fewest.min((stats.allocations + stats.reallocations) as u64);
    }
    let fired = run.reference.machine().map(|m| m.transitions_fired());
    assert_eq!(fired, Some(6));
    assert_eq!(fewest, 0, "TrackRun::step with a state machine allocates");
}

/// The level-of-detail crowd's steps, through sleeping, waking on a ball, simulating and
/// settling back to sleep, allocate nothing either (run in a child process as above).
#[test]
fn lod_crowd_steps_allocate_nothing() {
    run_child("alloc::measure_lod_crowd_allocations");
}

#[test]
fn measure_lod_crowd_allocations() {
    use control::lod::{LodCrowd, LodParams};
    if std::env::var_os(CHILD).is_none() {
        return; // Only meaningful alone in a child process (see above).
    }
    let anim = default_animation();
    let params = LodParams {
        touch_rate_per_s: 1.0,
        seed: 5,
        ..LodParams::default()
    };
    let mut crowd = LodCrowd::new(
        &anim.skeleton,
        &anim.clip,
        full_stack_options(1e-3),
        params,
        2,
        1,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // Warm-up: the pool's threads start, and each character wakes and steps once.
    crowd.advance(1);
    for c in &mut crowd.characters {
        c.run.wake();
        c.run.step();
        c.run.sleep();
    }
    // Rounds of 3 s; the clean ones must include a wake and a sleep.
    let mut clean_with_both = 0;
    for _ in 0..4 {
        let before: Vec<_> = crowd.characters.iter().map(|c| c.stats).collect();
        let region = Region::new(GLOBAL);
        crowd.advance(3000);
        let stats = region.change();
        let (wakes, sleeps) = crowd
            .characters
            .iter()
            .zip(&before)
            .fold((0, 0), |(w, s), (c, b)| {
                (w + c.stats.wakes - b.wakes, s + c.stats.sleeps - b.sleeps)
            });
        let allocations = stats.allocations + stats.reallocations;
        println!(
            "3 s of 2 characters: {wakes} wake(s), {sleeps} sleep(s), {allocations} allocations"
        );
        if allocations == 0 && wakes > 0 && sleeps > 0 {
            clean_with_both += 1;
        }
    }
    assert!(clean_with_both >= 1, "the level-of-detail crowd allocates");
}

#[test]
fn measure_stepping_allocations() {
    use control::reactions::Push;
    use control::scenario::{Setup, facing, idle_run};
    if std::env::var_os(CHILD).is_none() {
        return; // Only meaningful alone in a child process (see above).
    }
    // The push scenario's character (capture steps on) pushed 200 N from behind: it steps.
    let mut run = idle_run(&Setup::default(), Vec::new()).unwrap_or_else(|e| panic!("{e}"));
    while run.time() < 1.8 {
        run.step();
    }
    // A cloned run gets its buffers' capacity back in its first step.
    let mut run = run.clone();
    run.step();
    let chest = run.character.chest();
    let point = run.world.model().body(run.character.body_id(chest)).com;
    let (forward, _) = facing(&run);
    let push = Push {
        body: chest,
        point,
        force: 200.0 * forward,
        start_s: run.time(),
        duration_s: 0.2,
    };
    run.push(push).unwrap_or_else(|e| panic!("{e:?}"));
    // Every round counts here: the steps come in the last one (from 2.4 s), and a first
    // step that grows a buffer would allocate only once.
    let total: u64 = allocations_per_round(&mut run, 3, 250).into_iter().sum();
    let steps = run.stepper().map_or(0, |s| s.steps());
    assert!(
        steps >= 1,
        "the push made it step by {:.2} s: {steps}",
        run.time()
    );
    assert!(!run.metrics().fell, "{:?}", run.metrics());
    assert_eq!(total, 0, "TrackRun::step allocates while stepping");
}

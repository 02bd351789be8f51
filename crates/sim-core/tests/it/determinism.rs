//! Same inputs, same bits.

use sim_core::scenes;

/// Pinned FNV-1a state hash after 500 steps of the dropped ragdoll.
const GOLDEN_HASH: u64 = 0x326e_d598_6875_1b55;

fn run() -> u64 {
    let scene = scenes::ragdoll(0.3).unwrap();
    let mut world = scene.world();
    for _ in 0..500 {
        world.step(1e-3);
    }
    world.state_hash()
}

#[test]
fn state_hash_is_reproducible_and_pinned() {
    let h = run();
    assert_eq!(h, run(), "two identical runs differ");
    assert_eq!(
        h, GOLDEN_HASH,
        "state hash changed: {h:#018x}. If the change in dynamics is intended, set GOLDEN_HASH in \
         crates/sim-core/tests/it/determinism.rs to {h:#018x} and say why in the commit message."
    );
}

#[test]
fn restoring_a_saved_state_replays_bit_for_bit() {
    // The state carries the contact anchors, so scrubbing back reproduces friction exactly.
    let scene = scenes::ragdoll(0.3).unwrap();
    let mut world = scene.world();
    for _ in 0..1200 {
        world.step(1e-3);
    }
    assert!(
        !world.state().anchors.as_slice().is_empty(),
        "should be in contact"
    );
    let saved = world.state().clone();
    for _ in 0..300 {
        world.step(1e-3);
    }
    let first = world.state_hash();
    world.set_state(saved).unwrap();
    world.update_kinematics();
    for _ in 0..300 {
        world.step(1e-3);
    }
    assert_eq!(world.state_hash(), first);
}

//! Steps per second of the 40-DoF humanoid at 1 kHz, single thread.

use criterion::{Criterion, criterion_group, criterion_main};
use sim_core::scenes;

fn step(c: &mut Criterion) {
    // Ragdoll lying on the ground after a 1 m drop: ~17 contact points.
    let scene = scenes::ragdoll(1.0).expect("scene builds");
    let mut world = scene.world();
    for _ in 0..3000 {
        world.step(1e-3);
    }
    let contacts = world.contacts().len();
    c.bench_function(
        &format!("humanoid40_ground_contact_1khz ({contacts} contacts)"),
        |b| b.iter(|| world.step(1e-3)),
    );
    // The same humanoid in free fall (no contact): the cost of the dynamics alone.
    let scene = scenes::ragdoll(1000.0).expect("scene builds");
    let mut world = scene.world();
    c.bench_function("humanoid40_no_contact_1khz", |b| {
        b.iter(|| world.step(1e-3))
    });
}

criterion_group!(benches, step);
criterion_main!(benches);

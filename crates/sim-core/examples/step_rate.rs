//! Measures steps per second of the 40-DoF humanoid resting on the ground at 1 kHz.
//! `cargo run --release -p sim-core --example step_rate [steps]`

use std::time::Instant;

use sim_core::scenes;

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200_000);
    let scene = scenes::ragdoll(1.0).expect("scene builds");
    let mut world = scene.world();
    for _ in 0..3000 {
        world.step(1e-3);
    }
    let contacts = world.contacts().len();
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        for _ in 0..steps / 5 {
            world.step(1e-3);
        }
        best = best.min(start.elapsed().as_secs_f64() / (steps / 5) as f64);
    }
    println!(
        "humanoid40 with {contacts} ground contacts, dt = 1 ms: {:.0} steps/s (best of 5 rounds)",
        1.0 / best
    );
}

//! A passive ragdoll dropped from 1 m comes to rest without jitter.

use sim_core::{BodyId, scenes};

/// Speed under which a body counts as at rest, m/s.
const REST_SPEED: f64 = 0.01;

#[test]
fn dropped_ragdoll_comes_to_rest() {
    let scene = scenes::ragdoll(1.0).unwrap();
    let mut world = scene.world();
    let dt = 1e-3;
    let mut max_speed = 0.0f64;
    for step in 0..3000 {
        world.step(dt);
        if step >= 2900 {
            for i in 1..world.model().body_count() {
                let b = BodyId(i as u32);
                let c = world
                    .world_from_body(b)
                    .transform_point(world.model().body(b).com);
                max_speed = max_speed.max(world.point_velocity(b, c).length());
            }
        }
    }
    let lowest = (1..world.model().body_count())
        .map(|i| world.world_from_body(BodyId(i as u32)).translation.y)
        .fold(f64::INFINITY, f64::min);
    println!(
        "ragdoll after 3 s: max body speed over the last 0.1 s {max_speed:e} m/s, {} contacts, lowest origin {lowest} m",
        world.contacts().len()
    );
    assert!(max_speed < REST_SPEED, "max speed {max_speed}");
    assert!(lowest > -0.05, "fell through the ground");
}

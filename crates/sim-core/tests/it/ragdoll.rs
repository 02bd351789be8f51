//! A passive ragdoll dropped from 1 m comes to rest without jitter.

use glam::DQuat;
use sim_core::{BodyId, World, scenes};

/// Speed under which a body counts as at rest, m/s.
const REST_SPEED: f64 = 0.01;

/// Largest speed of any body's centre of mass, m/s.
fn max_speed(world: &World) -> f64 {
    (1..world.model().body_count())
        .map(|i| {
            let b = BodyId(i as u32);
            let c = world
                .world_from_body(b)
                .transform_point(world.model().body(b).com);
            world.point_velocity(b, c).length()
        })
        .fold(0.0, f64::max)
}

/// Drops the ragdoll (passive damping `scenes::RAGDOLL_DAMPING` = 0.5 N·m·s/rad at every joint
/// but the free root) with its pelvis at `height` and orientation `tilt`, at dt = 1 ms;
/// returns the largest body speed over t ∈ [2.9, 3.0] s and over t ∈ [3.9, 4.0] s.
fn drop(tilt: DQuat, height: f64, momentum_projection: bool) -> (f64, f64) {
    let scene = scenes::ragdoll(1.0).unwrap();
    let mut q = scene.q0.clone();
    q[1] = height;
    q[3..7].copy_from_slice(&[tilt.w, tilt.x, tilt.y, tilt.z]);
    let mut world = scene.world();
    world.set_q(&q).unwrap();
    world.set_momentum_projection(momentum_projection);
    let (mut at3, mut at4) = (0.0f64, 0.0f64);
    for step in 0..4000 {
        world.step(1e-3);
        if (2900..3000).contains(&step) {
            at3 = at3.max(max_speed(&world));
        }
        if step >= 3900 {
            at4 = at4.max(max_speed(&world));
        }
    }
    let lowest = (1..world.model().body_count())
        .map(|i| world.world_from_body(BodyId(i as u32)).translation.y)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest > -0.05, "fell through the ground");
    (at3, at4)
}

#[test]
fn dropped_ragdoll_comes_to_rest() {
    // Feet first upright, feet first leaning 0.2 rad forward, and flat on its back, each with
    // its lowest point 1 m above the ground.
    // The third case repeats the first with the discrete momentum balance on.
    let lean = DQuat::from_rotation_x(0.2);
    let back = DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2);
    let standing = scenes::HUMANOID_PELVIS_HEIGHT + 1.0;
    let cases = [
        ("upright", DQuat::IDENTITY, standing, false),
        ("leaning", lean, standing, false),
        ("on its back", back, 1.15, false),
        ("leaning, momentum projection", lean, standing, true),
    ];
    for (name, tilt, height, projection) in cases {
        let (at3, at4) = drop(tilt, height, projection);
        println!(
            "ragdoll {name}: max body speed {at3:.1e} m/s at 2.9–3 s, {at4:.1e} m/s at 3.9–4 s"
        );
        assert!(at3 < REST_SPEED, "{name}: {at3} m/s after 3 s");
        // No jitter: it keeps settling instead of buzzing at some floor.
        assert!(at4 < 0.1 * at3, "{name}: {at4} m/s after 4 s");
    }
}

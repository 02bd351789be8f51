//! Analytic checks: pendulum period, resting penetration, friction on a slope.

use sim_core::{BodyId, scenes};

/// Relative tolerance on the small-oscillation period.
const PERIOD_TOLERANCE: f64 = 1e-3;

#[test]
fn pendulum_small_oscillation_period() {
    let (length, mass) = (1.0, 1.0);
    let scene = scenes::pendulum(length, mass).unwrap();
    let mut world = scene.world();
    let body = world.model().body(BodyId(1)).clone();
    let i_pivot = body.inertia.y_axis.y + mass * length * length;
    let expected = 2.0 * std::f64::consts::PI * (i_pivot / (mass * 9.81 * length)).sqrt();
    world.set_q(&[0.01]).unwrap();
    let dt = 1e-3;
    let mut crossings = Vec::new();
    let mut prev = world.state().q[0];
    while crossings.len() < 6 {
        world.step(dt);
        let th = world.state().q[0];
        if prev > 0.0 && th <= 0.0 {
            crossings.push(world.state().t - dt * th / (th - prev));
        }
        prev = th;
    }
    let period = (crossings[5] - crossings[0]) / 5.0;
    let err = (period - expected).abs() / expected;
    println!("pendulum period {period} s, expected {expected} s, relative error {err:e}");
    assert!(err < PERIOD_TOLERANCE, "{err:e}");
}

#[test]
fn ball_rests_at_spring_penetration() {
    let (mass, radius) = (2.0, 0.1);
    let scene = scenes::ball_on_ground(mass, radius, radius + 0.05).unwrap();
    let mut world = scene.world();
    for _ in 0..3000 {
        world.step(1e-3);
    }
    let k = world.model().contact.stiffness;
    let expected = mass * 9.81 / k;
    let depth = radius - world.state().q[1];
    let contacts = world.contacts();
    assert_eq!(contacts.len(), 1);
    let err = (depth - expected).abs() / expected;
    println!("resting penetration {depth:e} m, mg/k = {expected:e} m, relative error {err:e}");
    assert!(err < 1e-6, "{err:e}");
    assert!((contacts[0].force.y - mass * 9.81).abs() < 1e-6 * mass * 9.81);
}

/// Puts the box on a slope of `deg` degrees for 2 s; returns the distance moved over the
/// whole run, over the second second, and the mean acceleration along the slope over the
/// second second (m/s², downhill positive).
fn slide(deg: f64, friction: f64) -> (f64, f64, f64) {
    let scene = scenes::box_on_slope(deg.to_radians(), friction).unwrap();
    let mut world = scene.world();
    let box_id = BodyId(1);
    let start = world.world_from_body(box_id).translation;
    let (mut middle, mut v_middle) = (start, 0.0);
    for step in 0..2000 {
        if step == 1000 {
            middle = world.world_from_body(box_id).translation;
            v_middle = world.body_velocity(box_id).linear.length();
        }
        world.step(1e-3);
    }
    let end = world.world_from_body(box_id).translation;
    let v_end = world.body_velocity(box_id).linear.length();
    (
        (end - start).length(),
        (end - middle).length(),
        v_end - v_middle,
    )
}

#[test]
fn box_sticks_below_friction_angle_and_slides_above() {
    let mu: f64 = 0.5;
    let angle = mu.atan().to_degrees(); // 26.57°
    // Below: the friction springs take up the load (a fraction of a millimetre), then hold.
    let (total, late, _) = slide(angle - 4.0, mu);
    println!(
        "{:.1}°: moved {total:e} m in 2 s, {late:e} m in the second second",
        angle - 4.0
    );
    assert!(total < 2e-3, "box slid {total} m below the friction angle");
    assert!(late < 1e-6, "box crept {late} m in the second second");
    // Above: it slides with Coulomb's acceleration g·(sin θ − μ cos θ) once the friction
    // springs have saturated (the first ~15 ms, before which it accelerates freely).
    let deg: f64 = angle + 4.0;
    let (moved, _, accel) = slide(deg, mu);
    let expected = 9.81 * (deg.to_radians().sin() - mu * deg.to_radians().cos());
    let err = (accel - expected).abs() / expected;
    println!(
        "{deg:.1}°: moved {moved} m in 2 s; acceleration {accel} m/s², Coulomb {expected} m/s² (relative error {err:e})"
    );
    assert!(moved > 1.0, "moved only {moved} m");
    assert!(err < 1e-3, "acceleration {accel}, expected {expected}");
}

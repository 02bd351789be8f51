//! Stable PD and hybrid (kinematic root) behaviour.

use sim_core::{BodyId, scenes};

#[test]
fn stable_pd_survives_high_gains_at_240_hz() {
    // A humanoid hanging from a kinematic pelvis (no ground: penalty contact has its own,
    // explicit, step limit), every other joint servoed to the neutral pose.
    let mut b = sim_core::ModelBuilder::new();
    scenes::add_humanoid(
        &mut b,
        "",
        sim_core::Transform::from_translation(glam::DVec3::Y),
        0.0,
    )
    .unwrap();
    let model = b.build().unwrap();
    let mut world = sim_core::World::new(model.clone());
    let kp = 2.0e4; // N·m/rad: far beyond the explicit limit for the hands at 1/240 s.
    for (i, b) in model.bodies().iter().enumerate().skip(2) {
        let target = model.neutral_q()[b.q_offset..b.q_offset + b.nq()].to_vec();
        world
            .set_pd(
                BodyId(i as u32),
                &target,
                &vec![0.0; b.nv()],
                kp,
                0.1 * kp.sqrt(),
            )
            .unwrap();
    }
    let dt = 1.0 / 240.0;
    let report = world.stability_report(dt);
    assert!(
        report.iter().any(|d| d.flagged),
        "high gains should be flagged for explicit PD"
    );
    // Gentle gains are not flagged.
    let gentle = vec![1.0; model.nv()];
    assert!(
        world
            .stability_report_for(&gentle, dt)
            .iter()
            .all(|d| !d.flagged)
    );
    let worst = report.iter().map(|d| d.omega_dt).fold(0.0, f64::max);
    println!("worst ω·dt = {worst:.2} at dt = 1/240 s");
    let mut rng = crate::Rng::new(5);
    let q = crate::random_q(&model, &mut rng);
    let mut q_start = world.state().q.clone();
    q_start[7..].copy_from_slice(&q[7..]);
    world.set_q(&q_start).unwrap();
    for _ in 0..480 {
        world.set_kinematic(BodyId(1), &[0.0; 6]).unwrap();
        world.step(dt);
    }
    assert!(world.state().v.iter().all(|x| x.is_finite()));
    // The servos pull every joint back to the neutral pose.
    let mut e = [0.0; 6];
    let mut worst_err: f64 = 0.0;
    for b in &model.bodies()[2..] {
        sim_core::pd::position_error(
            &b.joint,
            &world.state().q[b.q_offset..b.q_offset + b.nq()],
            &model.neutral_q()[b.q_offset..b.q_offset + b.nq()],
            &mut e,
        );
        worst_err = worst_err.max(e[..b.nv()].iter().fold(0.0, |m, x| m.max(x.abs())));
    }
    println!("largest joint error after 2 s: {worst_err} rad");
    assert!(worst_err < 0.05, "{worst_err}");
}

#[test]
fn kinematic_root_follows_prescribed_motion_exactly() {
    let scene = scenes::ragdoll(2.0).unwrap();
    let mut world = scene.world();
    let pelvis = BodyId(1);
    // The root moves at a constant body-frame twist; the limbs swing under gravity.
    let twist = [0.0, 0.5, 0.0, 0.3, 0.0, 0.2];
    let mut v = world.state().v.clone();
    v[..6].copy_from_slice(&twist);
    world.set_v(&v).unwrap();
    let mut expected = world.state().q.clone();
    let mut root_v = vec![0.0; world.model().nv()];
    root_v[..6].copy_from_slice(&twist);
    for _ in 0..500 {
        world.set_kinematic(pelvis, &[0.0; 6]).unwrap();
        world.step(1e-3);
        sim_core::kinematics::integrate_positions(world.model(), &mut expected, &root_v, 1e-3);
    }
    assert_eq!(
        &world.state().q[..7],
        &expected[..7],
        "root pose must follow the prescribed twist"
    );
    assert_eq!(
        &world.state().v[..6],
        &twist,
        "root velocity must be exactly as prescribed"
    );
    // Limbs moved.
    assert!(world.state().v[6..].iter().any(|x| x.abs() > 1e-3));
    // The force that held the root is reported.
    assert!(
        world.workspace().kinematic_force[..6]
            .iter()
            .any(|f| f.abs() > 1.0)
    );
}

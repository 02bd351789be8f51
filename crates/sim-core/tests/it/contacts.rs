//! Contact between trees, pair filtering, external forces.

use glam::{DQuat, DVec3};
use sim_core::{
    BodyDef, BodyId, ContactParams, ModelBuilder, ShapeDef, ShapeKind, Transform, World, scenes,
};

fn free_body(b: &mut ModelBuilder, name: &str, at: DVec3, shape: ShapeKind) -> BodyId {
    let id = b
        .add_body(BodyDef {
            name: name.into(),
            parent_from_joint: Transform::from_translation(at),
            mass: 1.0,
            inertia: scenes::sphere_inertia(1.0, 0.1),
            ..Default::default()
        })
        .unwrap();
    b.add_shape(ShapeDef::new(id, shape)).unwrap();
    id
}

/// Two free bodies of `a` and `b` shapes approach head-on without gravity; returns the world
/// after 0.3 s and the largest number of contacts seen.
fn collide(a: ShapeKind, b: ShapeKind) -> (World, usize) {
    let mut mb = ModelBuilder::new();
    mb.gravity(DVec3::ZERO);
    let ia = free_body(&mut mb, "a", DVec3::new(-0.5, 0.0, 0.0), a);
    let ib = free_body(&mut mb, "b", DVec3::new(0.5, 0.0, 0.0), b);
    let model = mb.build().unwrap();
    assert_eq!(model.pairs().len(), 1, "different trees pair up");
    let mut world = World::new(model);
    // Without the discrete momentum balance, the rotation that an off-centre hit starts makes
    // semi-implicit Euler drift the momentum by O(dt); with it, equal and opposite contact
    // impulses keep the total exactly.
    world.set_momentum_projection(true);
    let mut v = world.state().v.clone();
    let (oa, ob) = (world.model().v_offset(ia), world.model().v_offset(ib));
    v[oa + 3] = 2.0;
    v[ob + 3] = -2.0;
    world.set_v(&v).unwrap();
    let mut most = 0;
    for _ in 0..300 {
        world.step(1e-3);
        most = most.max(world.contacts().len());
    }
    (world, most)
}

#[test]
fn shapes_of_different_trees_bounce_apart_with_momentum_conserved() {
    let sphere = ShapeKind::Sphere { radius: 0.1 };
    let capsule = ShapeKind::Capsule {
        radius: 0.08,
        half_length: 0.1,
    };
    let cube = ShapeKind::Box {
        half_extents: DVec3::splat(0.1),
    };
    for (a, b) in [
        (sphere, sphere),
        (sphere, capsule),
        (capsule, capsule),
        (sphere, cube),
        (capsule, cube),
        (cube, cube),
    ] {
        let (world, most) = collide(a, b);
        let h = world.momentum();
        let va = world.body_velocity(BodyId(1)).linear;
        println!(
            "{a:?} vs {b:?}: up to {most} contacts, body a now at {va} m/s, momentum {:e}",
            h.linear.length()
        );
        assert!(most >= 1, "{a:?} vs {b:?}: no contact");
        assert!(va.x < 0.0, "{a:?} vs {b:?}: did not bounce back");
        // Equal and opposite contact forces: the total linear momentum stays zero.
        assert!(
            h.linear.length() < 1e-9,
            "{a:?} vs {b:?}: momentum {}",
            h.linear
        );
    }
}

#[test]
fn adjacent_bodies_never_pair_and_self_collision_is_opt_in() {
    let count = |self_collision: bool| {
        let mut b = ModelBuilder::new();
        b.contact(ContactParams {
            self_collision,
            ..Default::default()
        });
        scenes::add_humanoid(&mut b, "", Transform::IDENTITY, 0.0).unwrap();
        let m = b.build().unwrap();
        for p in m.pairs() {
            let (sa, sb) = (&m.shapes()[p.a as usize], &m.shapes()[p.b as usize]);
            assert!(!m.adjacent(sa.body, sb.body), "adjacent pair {p:?}");
        }
        m.pairs().len()
    };
    assert_eq!(count(false), 0);
    let n = count(true);
    // 15 bodies, 14 joints: C(15, 2) − 14 = 91 non-adjacent pairs.
    assert_eq!(n, 91);
}

#[test]
fn applied_force_at_a_point_gives_linear_and_angular_acceleration() {
    let mut mb = ModelBuilder::new();
    mb.gravity(DVec3::ZERO);
    let inertia = glam::DMat3::from_diagonal(DVec3::new(0.2, 0.3, 0.4));
    let body = mb
        .add_body(BodyDef {
            mass: 2.0,
            inertia,
            parent_from_joint: Transform::new(
                DQuat::from_rotation_y(0.7),
                DVec3::new(1.0, 2.0, 3.0),
            ),
            ..Default::default()
        })
        .unwrap();
    let mut world = World::new(mb.build().unwrap());
    let pose = world.world_from_body(body);
    let lever = pose.rotation * DVec3::new(0.0, 0.5, 0.0);
    let force = DVec3::new(3.0, 0.0, 0.0);
    world
        .apply_force(body, pose.translation + lever, force)
        .unwrap();
    world.apply_torque(body, DVec3::new(0.0, 0.0, 0.1)).unwrap();
    world.step(1e-3);
    let a = world.qacc();
    // Body axes: linear acceleration F/m, angular I⁻¹ (r × F + τ), both rotated into the body.
    let inv = pose.rotation.inverse();
    let lin = inv * (force / 2.0);
    let ang = inertia.inverse() * (inv * (lever.cross(force) + DVec3::new(0.0, 0.0, 0.1)));
    for k in 0..3 {
        assert!(
            (a[k] - ang[k]).abs() < 1e-12,
            "angular {k}: {} vs {}",
            a[k],
            ang[k]
        );
        assert!(
            (a[3 + k] - lin[k]).abs() < 1e-12,
            "linear {k}: {} vs {}",
            a[3 + k],
            lin[k]
        );
    }
    // One step only: the next step has no applied force, so the body just tumbles:
    // I ω̇ = −ω × Iω and v̇ = −ω × v in body axes.
    let w = world.body_velocity(body);
    world.step(1e-3);
    let a = world.qacc();
    let ang = inertia.inverse() * -w.angular.cross(inertia * w.angular);
    let lin = -w.angular.cross(w.linear);
    for k in 0..3 {
        assert!((a[k] - ang[k]).abs() < 1e-12 && (a[3 + k] - lin[k]).abs() < 1e-12);
    }
}

#[test]
fn contacts_beyond_capacity_are_dropped_and_counted() {
    let mut b = ModelBuilder::new();
    b.contact(ContactParams {
        capacity: 2,
        ..Default::default()
    });
    b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))
        .unwrap();
    let h = DVec3::new(0.1, 0.1, 0.1);
    let id = b
        .add_body(BodyDef {
            inertia: scenes::box_inertia(1.0, h),
            ..Default::default()
        })
        .unwrap();
    b.add_shape(ShapeDef::new(id, ShapeKind::Box { half_extents: h }))
        .unwrap();
    let mut world = World::new(b.build().unwrap());
    let mut q = world.state().q.clone();
    q[1] = 0.099; // four bottom corners 1 mm deep
    world.set_q(&q).unwrap();
    world.step(1e-3);
    assert_eq!(world.contacts().len(), 2);
    assert_eq!(world.workspace().contacts_dropped, 2);
    assert_eq!(world.state().anchors.as_slice().len(), 2);
    // A state set by hand forgets the last step's contacts; the next step finds them again.
    world.set_q(&q).unwrap();
    assert!(world.contacts().is_empty());
    world.step(1e-3);
    assert_eq!(world.contacts().len(), 2);
    world.set_state(world.state().clone()).unwrap();
    assert!(world.contacts().is_empty());
}

/// Drops a sphere of `mass` kg with `material` from `drop_m` above a box (a static shape on
/// the world body) at `dt`; returns the ratio of the rebound's apex height above the box to
/// the drop height, squared-rooted: the measured speed ratio of the bounce.
fn bounce_ratio(mass: f64, material: sim_core::ContactMaterial, drop_m: f64, dt: f64) -> f64 {
    let r = 0.02;
    let top = 0.76;
    let mut mb = ModelBuilder::new();
    mb.add_shape(
        ShapeDef::new(
            BodyId::WORLD,
            ShapeKind::Box {
                half_extents: DVec3::new(0.5, 0.5 * top, 0.5),
            },
        )
        .at(Transform::from_translation(DVec3::new(0.0, 0.5 * top, 0.0))),
    )
    .unwrap();
    let ball = mb
        .add_body(BodyDef {
            name: "ball".into(),
            parent_from_joint: Transform::from_translation(DVec3::new(0.0, top + r + drop_m, 0.0)),
            mass,
            inertia: scenes::sphere_inertia(mass, r),
            ..Default::default()
        })
        .unwrap();
    mb.add_shape(ShapeDef::new(ball, ShapeKind::Sphere { radius: r }).with_material(material))
        .unwrap();
    let mut world = World::new(mb.build().unwrap());
    let mut bounced = false;
    let mut apex: f64 = 0.0;
    for _ in 0..((2.0 / dt) as usize) {
        world.step(dt);
        let y = world.world_from_body(ball).translation.y - top - r;
        let vy = world.body_velocity(ball).linear.y;
        if !world.contacts().is_empty() {
            bounced = true;
        } else if bounced {
            apex = apex.max(y);
            if vy < 0.0 {
                break;
            }
        }
    }
    (apex / drop_m).sqrt()
}

#[test]
fn a_light_ball_bounces_off_a_static_box_with_its_materials_restitution() {
    // A table-tennis ball (2.7 g) on the model's default contact (50 kN/m, 200 N·s/m) would
    // blow up at 1 ms; its own material keeps it stable and sets the bounce.
    const TOLERANCE: f64 = 0.05; // on the speed ratio, at √(k/m)·dt ≈ 0.6
    let mass = 0.0027;
    for e in [0.6, 0.9] {
        let material = sim_core::ContactMaterial::bouncy(mass, 1000.0, e, 0.2).unwrap();
        let measured = bounce_ratio(mass, material, 0.3, 1e-3);
        assert!(
            (measured - e).abs() < TOLERANCE,
            "restitution {e}: measured {measured}"
        );
    }
}

//! Test scenes in code, shared by tests, benchmarks and the viewer.
//!
//! Every scene is a [`Scene`]: a model and the configuration to start from.

use glam::{DMat3, DQuat, DVec3};

use crate::builder::ModelBuilder;
use crate::model::{BodyDef, BodyId, ContactParams, JointKind, Model, ModelError};
use crate::shape::{ShapeDef, ShapeKind};
use crate::spatial::Transform;
use crate::world::World;

/// A model and its starting configuration.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The model.
    pub model: Model,
    /// Starting configuration, `nq`.
    pub q0: Vec<f64>,
}

impl Scene {
    /// A world at `q0`, at rest.
    pub fn world(&self) -> World {
        let mut w = World::new(self.model.clone());
        w.state_mut().q.copy_from_slice(&self.q0);
        w.update_kinematics();
        w
    }
}

/// Rotational inertia (kg·m², about the centre) of a solid sphere.
pub fn sphere_inertia(mass: f64, radius: f64) -> DMat3 {
    DMat3::from_diagonal(DVec3::splat(0.4 * mass * radius * radius))
}

/// Rotational inertia (kg·m², about the centre) of a solid box with half extents `h`.
pub fn box_inertia(mass: f64, h: DVec3) -> DMat3 {
    let (x, y, z) = (
        (2.0 * h.x).powi(2),
        (2.0 * h.y).powi(2),
        (2.0 * h.z).powi(2),
    );
    DMat3::from_diagonal(DVec3::new(y + z, x + z, x + y) * (mass / 12.0))
}

/// Rotational inertia (kg·m², about the centre, axis along local Y) of a capsule, with the
/// mass split between the cylinder and the two hemispheres in proportion to their volumes.
pub fn capsule_inertia(mass: f64, radius: f64, half_length: f64) -> DMat3 {
    let (r, h) = (radius, half_length);
    let v_cyl = std::f64::consts::PI * r * r * 2.0 * h;
    let v_sph = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let m_cyl = mass * v_cyl / (v_cyl + v_sph);
    let m_sph = mass - m_cyl;
    let axial = m_cyl * r * r / 2.0 + m_sph * 0.4 * r * r;
    // Hemispheres: inertia about their own centre plus the shift to the capsule centre
    // (the hemisphere centroid sits 3r/8 beyond the segment end).
    let transverse =
        m_cyl * (3.0 * r * r + 4.0 * h * h) / 12.0 + m_sph * (0.4 * r * r + h * h + 0.75 * h * r);
    DMat3::from_diagonal(DVec3::new(transverse, axial, transverse))
}

fn rotated(inertia: DMat3, r: DQuat) -> DMat3 {
    let m = DMat3::from_quat(r);
    m * inertia * m.transpose()
}

/// A simple pendulum: a small sphere of `mass` (kg) at `length` (m) below a hinge about Z at
/// (0, 2, 0). No contact.
pub fn pendulum(length: f64, mass: f64) -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    let radius = 0.02;
    let body = b.add_body(BodyDef {
        name: "bob".into(),
        joint: JointKind::Hinge { axis: DVec3::Z },
        parent_from_joint: Transform::from_translation(DVec3::new(0.0, 2.0, 0.0)),
        mass,
        com: DVec3::new(0.0, -length, 0.0),
        inertia: sphere_inertia(mass, radius),
        ..Default::default()
    })?;
    b.add_shape(
        ShapeDef::new(body, ShapeKind::Sphere { radius })
            .at(Transform::from_translation(DVec3::new(0.0, -length, 0.0))),
    )?;
    let model = b.build()?;
    let q0 = model.neutral_q();
    Ok(Scene { model, q0 })
}

/// A chain of `links` capsules (1 kg, 0.3 m each) hanging from (0, 3, 0), every joint of
/// `joint` kind (hinge axes must be unit). Starts at the neutral pose (hanging straight down).
pub fn chain(links: usize, joint: JointKind) -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    let (len, radius, mass) = (0.3, 0.03, 1.0);
    let half = 0.5 * len - radius;
    let mut parent = BodyId::WORLD;
    for i in 0..links {
        let placement = if i == 0 {
            DVec3::new(0.0, 3.0, 0.0)
        } else {
            DVec3::new(0.0, -len, 0.0)
        };
        let body = b.add_body(BodyDef {
            name: format!("link{i}"),
            parent,
            joint,
            parent_from_joint: Transform::from_translation(placement),
            mass,
            com: DVec3::new(0.0, -0.5 * len, 0.0),
            inertia: capsule_inertia(mass, radius, half),
            ..Default::default()
        })?;
        b.add_shape(
            ShapeDef::new(
                body,
                ShapeKind::Capsule {
                    radius,
                    half_length: half,
                },
            )
            .at(Transform::from_translation(DVec3::new(
                0.0,
                -0.5 * len,
                0.0,
            ))),
        )?;
        parent = body;
    }
    let model = b.build()?;
    let q0 = model.neutral_q();
    Ok(Scene { model, q0 })
}

/// A 10 kg box (0.4 × 0.2 × 0.4 m) resting on a plane tilted by `slope` (rad) about Z, with
/// Coulomb coefficient `friction`. (A much lighter box rocks unstably on its corner dampers at
/// the default contact damping and 1 ms steps; see [`ContactParams`].)
pub fn box_on_slope(slope: f64, friction: f64) -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    b.contact(ContactParams {
        friction,
        ..Default::default()
    });
    let tilt = DQuat::from_rotation_z(slope);
    b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane).at(Transform::from_rotation(tilt)))?;
    let h = DVec3::new(0.2, 0.1, 0.2);
    let mass = 10.0;
    let body = b.add_body(BodyDef {
        name: "box".into(),
        mass,
        inertia: box_inertia(mass, h),
        ..Default::default()
    })?;
    b.add_shape(ShapeDef::new(body, ShapeKind::Box { half_extents: h }))?;
    let model = b.build()?;
    let mut q0 = model.neutral_q();
    // Resting at the penetration the four corner springs need: mg·cos(slope) / (4k).
    let sink = mass * 9.81 * slope.cos() / (4.0 * model.contact.stiffness);
    let p = tilt * DVec3::new(0.0, h.y - sink, 0.0);
    q0[..3].copy_from_slice(&p.to_array());
    q0[3..7].copy_from_slice(&[tilt.w, tilt.x, tilt.y, tilt.z]);
    Ok(Scene { model, q0 })
}

/// A ball of `mass` (kg) and `radius` (m) above a ground plane at `height` (m, centre).
pub fn ball_on_ground(mass: f64, radius: f64, height: f64) -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))?;
    let body = b.add_body(BodyDef {
        name: "ball".into(),
        mass,
        inertia: sphere_inertia(mass, radius),
        ..Default::default()
    })?;
    b.add_shape(ShapeDef::new(body, ShapeKind::Sphere { radius }))?;
    let model = b.build()?;
    let mut q0 = model.neutral_q();
    q0[1] = height;
    Ok(Scene { model, q0 })
}

/// Total mass of [`add_humanoid`], kg.
pub const HUMANOID_MASS: f64 = 70.0;

/// Height of the pelvis origin when the humanoid stands on flat ground at y = 0, m.
pub const HUMANOID_PELVIS_HEIGHT: f64 = 0.98;

/// Adds a 40-DoF, 70 kg humanoid ragdoll whose pelvis joint frame is `placement`, facing +Z.
/// Returns the pelvis.
///
/// Layout (15 bodies, parents-first; degrees of freedom after each joint):
///
/// | body | parent | joint | DoF |
/// |---|---|---|---|
/// | pelvis | world | free | 6 |
/// | torso | pelvis | spine ball | 3 |
/// | head | torso | neck ball | 3 |
/// | l/r upper arm | torso | shoulder ball | 3 + 3 |
/// | l/r forearm | upper arm | elbow ball | 3 + 3 |
/// | l/r hand | forearm | wrist hinge about X | 1 + 1 |
/// | l/r thigh | pelvis | hip ball | 3 + 3 |
/// | l/r shin | thigh | knee hinge about X | 1 + 1 |
/// | l/r foot | shin | ankle ball | 3 + 3 |
///
/// 6 + 3 + 3 + 2·(3 + 3 + 1) + 2·(3 + 1 + 3) = 40. Capsules for limbs and trunk, a sphere head
/// and hands, box feet; masses sum to [`HUMANOID_MASS`]. Every joint but the free root has
/// `damping` (N·m·s/rad) of passive damping.
pub fn add_humanoid(
    b: &mut ModelBuilder,
    prefix: &str,
    placement: Transform,
    damping: f64,
) -> Result<BodyId, ModelError> {
    struct Part {
        name: &'static str,
        parent: usize, // index into the parts added so far; usize::MAX = placement's parent (world)
        joint: JointKind,
        at: DVec3,
        mass: f64,
        shape: ShapeKind,
        shape_at: DVec3,
        shape_rot: DQuat,
    }
    let x = DVec3::X;
    let capsule = |r: f64, h: f64| ShapeKind::Capsule {
        radius: r,
        half_length: h,
    };
    let along_x = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
    let id = DQuat::IDENTITY;
    let hinge = JointKind::Hinge { axis: x };
    let v = DVec3::new;
    let mut parts = vec![
        Part {
            name: "pelvis",
            parent: usize::MAX,
            joint: JointKind::Free,
            at: DVec3::ZERO,
            mass: 10.0,
            shape: capsule(0.1, 0.07),
            shape_at: DVec3::ZERO,
            shape_rot: along_x,
        },
        Part {
            name: "torso",
            parent: 0,
            joint: JointKind::Ball,
            at: v(0.0, 0.1, 0.0),
            mass: 21.3,
            shape: capsule(0.12, 0.12),
            shape_at: v(0.0, 0.22, 0.0),
            shape_rot: id,
        },
        Part {
            name: "head",
            parent: 1,
            joint: JointKind::Ball,
            at: v(0.0, 0.45, 0.0),
            mass: 5.5,
            shape: ShapeKind::Sphere { radius: 0.1 },
            shape_at: v(0.0, 0.15, 0.0),
            shape_rot: id,
        },
    ];
    for (side, sx) in [("l", 1.0), ("r", -1.0)] {
        let base = parts.len();
        let _ = side;
        parts.push(Part {
            name: if sx > 0.0 {
                "l_upper_arm"
            } else {
                "r_upper_arm"
            },
            parent: 1,
            joint: JointKind::Ball,
            at: v(0.2 * sx, 0.38, 0.0),
            mass: 2.0,
            shape: capsule(0.045, 0.11),
            shape_at: v(0.0, -0.15, 0.0),
            shape_rot: id,
        });
        parts.push(Part {
            name: if sx > 0.0 { "l_forearm" } else { "r_forearm" },
            parent: base,
            joint: JointKind::Ball,
            at: v(0.0, -0.30, 0.0),
            mass: 1.3,
            shape: capsule(0.04, 0.09),
            shape_at: v(0.0, -0.13, 0.0),
            shape_rot: id,
        });
        parts.push(Part {
            name: if sx > 0.0 { "l_hand" } else { "r_hand" },
            parent: base + 1,
            joint: hinge,
            at: v(0.0, -0.26, 0.0),
            mass: 0.5,
            shape: ShapeKind::Sphere { radius: 0.045 },
            shape_at: v(0.0, -0.06, 0.0),
            shape_rot: id,
        });
    }
    for sx in [1.0, -1.0] {
        let base = parts.len();
        parts.push(Part {
            name: if sx > 0.0 { "l_thigh" } else { "r_thigh" },
            parent: 0,
            joint: JointKind::Ball,
            at: v(0.1 * sx, -0.05, 0.0),
            mass: 8.0,
            shape: capsule(0.07, 0.14),
            shape_at: v(0.0, -0.21, 0.0),
            shape_rot: id,
        });
        parts.push(Part {
            name: if sx > 0.0 { "l_shin" } else { "r_shin" },
            parent: base,
            joint: hinge,
            at: v(0.0, -0.43, 0.0),
            mass: 3.6,
            shape: capsule(0.05, 0.15),
            shape_at: v(0.0, -0.2, 0.0),
            shape_rot: id,
        });
        parts.push(Part {
            name: if sx > 0.0 { "l_foot" } else { "r_foot" },
            parent: base + 1,
            joint: JointKind::Ball,
            at: v(0.0, -0.42, 0.0),
            mass: 1.2,
            shape: ShapeKind::Box {
                half_extents: v(0.05, 0.03, 0.11),
            },
            shape_at: v(0.0, -0.05, 0.05),
            shape_rot: id,
        });
    }
    let mut ids: Vec<BodyId> = Vec::with_capacity(parts.len());
    for p in &parts {
        let local = match p.shape {
            ShapeKind::Sphere { radius } => sphere_inertia(p.mass, radius),
            ShapeKind::Capsule {
                radius,
                half_length,
            } => capsule_inertia(p.mass, radius, half_length),
            ShapeKind::Box { half_extents } => box_inertia(p.mass, half_extents),
            ShapeKind::Plane => DMat3::IDENTITY,
        };
        let (parent, parent_from_joint) = if p.parent == usize::MAX {
            (BodyId::WORLD, placement)
        } else {
            (ids[p.parent], Transform::from_translation(p.at))
        };
        let body = b.add_body(BodyDef {
            name: format!("{prefix}{}", p.name),
            parent,
            joint: p.joint,
            parent_from_joint,
            mass: p.mass,
            com: p.shape_at,
            inertia: rotated(local, p.shape_rot),
            // The free root gets none: damping it would be drag against the world.
            damping: if p.joint == JointKind::Free {
                0.0
            } else {
                damping
            },
        })?;
        b.add_shape(ShapeDef::new(body, p.shape).at(Transform::new(p.shape_rot, p.shape_at)))?;
        ids.push(body);
    }
    Ok(ids[0])
}

/// Passive joint damping of the ragdoll scene, N·m·s/rad (small, to let it come to rest).
pub const RAGDOLL_DAMPING: f64 = 0.5;

/// The 40-DoF humanoid ragdoll above a ground plane, pelvis at `HUMANOID_PELVIS_HEIGHT +
/// drop` (m), standing pose, with [`RAGDOLL_DAMPING`].
pub fn ragdoll(drop: f64) -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))?;
    add_humanoid(&mut b, "", Transform::IDENTITY, RAGDOLL_DAMPING)?;
    let model = b.build()?;
    let mut q0 = model.neutral_q();
    q0[1] = HUMANOID_PELVIS_HEIGHT + drop;
    Ok(Scene { model, q0 })
}

/// Two humanoids facing each other 1.2 m apart, a ball and a paddle (box) between them, on a
/// ground plane: several free-floating trees in one model.
pub fn sparring() -> Result<Scene, ModelError> {
    let mut b = ModelBuilder::new();
    b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))?;
    let a = add_humanoid(
        &mut b,
        "a_",
        Transform::from_translation(DVec3::new(0.0, 0.0, -0.6)),
        RAGDOLL_DAMPING,
    )?;
    let turn = DQuat::from_rotation_y(std::f64::consts::PI);
    let c = add_humanoid(
        &mut b,
        "b_",
        Transform::new(turn, DVec3::new(0.0, 0.0, 0.6)),
        RAGDOLL_DAMPING,
    )?;
    let ball = b.add_body(BodyDef {
        name: "ball".into(),
        mass: 0.45,
        inertia: sphere_inertia(0.45, 0.11),
        parent_from_joint: Transform::from_translation(DVec3::new(0.0, 1.5, 0.0)),
        ..Default::default()
    })?;
    b.add_shape(ShapeDef::new(ball, ShapeKind::Sphere { radius: 0.11 }))?;
    let h = DVec3::new(0.15, 0.01, 0.1);
    let paddle = b.add_body(BodyDef {
        name: "paddle".into(),
        mass: 0.3,
        inertia: box_inertia(0.3, h),
        parent_from_joint: Transform::from_translation(DVec3::new(0.5, 0.8, 0.0)),
        ..Default::default()
    })?;
    b.add_shape(ShapeDef::new(paddle, ShapeKind::Box { half_extents: h }))?;
    let model = b.build()?;
    let mut q0 = model.neutral_q();
    for root in [a, c] {
        q0[model.q_offset(root) + 1] = HUMANOID_PELVIS_HEIGHT;
    }
    Ok(Scene { model, q0 })
}

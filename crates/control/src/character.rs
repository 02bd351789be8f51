//! A simulated character built from any mocap skeleton: labels, body plan, sim-core bodies and
//! shapes, and the joint map between mocap frames and the model's coordinates.
//!
//! Body `b` of the plan is sim-core body `first_body + b`. Its frame is the rest frame of the
//! skeleton joint it starts at; joints are placed at their rest offsets, so the model's joint
//! coordinates are the mocap rotations (composed over merged bones, see [`crate::joint_map`]).

use glam::{DQuat, DVec3};
use mocap::Skeleton;
use sim_core::{
    BodyDef, BodyId, CollisionFilter, JointKind, Model, ModelBuilder, ModelError, ShapeDef,
    ShapeKind, Transform, World,
};

use crate::anatomy::{Overrides, Part, label_joints};
use crate::body_plan::{BodyPlan, PlanError, PlanParams, PlannedJoint, PlannedShape, plan_bodies};
use crate::joint_map::{BodyPose, JointMap};

/// Parameters of [`Character::add_to`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CharacterParams {
    /// Body plan: total mass, merge threshold, shape radii, hinge options.
    pub plan: PlanParams,
    /// Labels forced by joint name.
    pub overrides: Overrides,
    /// Passive joint damping, N·m·s/rad (treated implicitly by sim-core).
    pub joint_damping: f64,
    /// Collision filter of every shape of this character.
    pub filter: CollisionFilter,
}

/// Why a character could not be built.
#[derive(Debug, thiserror::Error)]
pub enum CharacterError {
    /// The skeleton cannot be turned into bodies.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// sim-core rejected a body or shape (a bug in the plan, or absurd parameters).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// A character in a sim-core model: what it was built from and where its bodies are.
#[derive(Clone, Debug, PartialEq)]
pub struct Character {
    /// The source skeleton.
    pub skeleton: Skeleton,
    /// Body part of every skeleton joint.
    pub parts: Vec<Part>,
    /// The bodies and how joints map to them.
    pub plan: BodyPlan,
    /// Mocap frame ↔ body pose.
    pub map: JointMap,
    /// The sim-core id of plan body 0 (the root); body `b` is `first_body + b`.
    pub first_body: BodyId,
}

/// A contiguous range of sim-core bodies: one character's. Its centre of mass, velocity and
/// mass leave out everything else in the world (props, other characters); for a world that
/// holds only the character they are the world's own (cached) figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodySet {
    /// First body.
    pub first: BodyId,
    /// Number of bodies.
    pub count: usize,
}

impl BodySet {
    fn whole_world(&self, world: &World) -> bool {
        self.first.index() == 1 && self.count + 1 == world.model().body_count()
    }

    fn bodies<'a>(&self, world: &'a World) -> impl Iterator<Item = (BodyId, &'a sim_core::Body)> {
        let first = self.first.index();
        world.model().bodies()[first..first + self.count]
            .iter()
            .enumerate()
            .map(move |(i, b)| (BodyId((first + i) as u32), b))
    }

    /// Mass of the set, kg.
    pub fn mass(&self, world: &World) -> f64 {
        if self.whole_world(world) {
            return world.model().total_mass();
        }
        self.bodies(world).map(|(_, b)| b.mass).sum()
    }

    /// Centre of mass of the set, world frame, m.
    pub fn com(&self, world: &World) -> DVec3 {
        if self.whole_world(world) {
            return world.com();
        }
        let (mut m, mut sum) = (0.0, DVec3::ZERO);
        for (id, b) in self.bodies(world) {
            m += b.mass;
            sum += b.mass * world.world_from_body(id).transform_point(b.com);
        }
        if m > 0.0 { sum / m } else { DVec3::ZERO }
    }

    /// Velocity of the set's centre of mass, world frame, m/s.
    pub fn com_velocity(&self, world: &World) -> DVec3 {
        if self.whole_world(world) {
            return world.com_velocity();
        }
        let (mut m, mut sum) = (0.0, DVec3::ZERO);
        for (id, b) in self.bodies(world) {
            let c = world.world_from_body(id).transform_point(b.com);
            m += b.mass;
            sum += b.mass * world.point_velocity(id, c);
        }
        if m > 0.0 { sum / m } else { DVec3::ZERO }
    }
}

fn shape_kind(shape: &PlannedShape) -> (ShapeKind, Transform) {
    match *shape {
        PlannedShape::Capsule { a, b, radius } => {
            let axis = b - a;
            let half_length = 0.5 * axis.length();
            let rotation = DQuat::from_rotation_arc(DVec3::Y, axis.normalize_or(DVec3::Y));
            if half_length < 1e-6 {
                return (
                    ShapeKind::Sphere { radius },
                    Transform::from_translation((a + b) * 0.5),
                );
            }
            (
                ShapeKind::Capsule {
                    radius,
                    half_length,
                },
                Transform::new(rotation, (a + b) * 0.5),
            )
        }
        PlannedShape::Box {
            center,
            rotation,
            half_extents,
        } => (
            ShapeKind::Box { half_extents },
            Transform::new(rotation.normalize(), center),
        ),
        PlannedShape::Sphere { center, radius } => (
            ShapeKind::Sphere { radius },
            Transform::from_translation(center),
        ),
    }
}

impl Character {
    /// Plans a character for `skeleton` and adds its bodies and shapes to `builder`, as a new
    /// free-floating tree.
    pub fn add_to(
        builder: &mut ModelBuilder,
        skeleton: &Skeleton,
        params: &CharacterParams,
    ) -> Result<Character, CharacterError> {
        let parts = label_joints(skeleton, &params.overrides);
        let plan = plan_bodies(skeleton, &parts, &params.plan)?;
        let map = JointMap::new(skeleton, &plan);
        let mut ids: Vec<BodyId> = Vec::with_capacity(plan.bodies.len());
        for body in &plan.bodies {
            let (parent, joint, placement) = match (body.parent, body.joint_kind) {
                (None, _) => (BodyId::WORLD, JointKind::Free, Transform::IDENTITY),
                (Some(p), PlannedJoint::Hinge(axis)) => (
                    ids[p],
                    JointKind::Hinge { axis },
                    Transform::from_translation(body.joint_in_parent),
                ),
                (Some(p), _) => (
                    ids[p],
                    JointKind::Ball,
                    Transform::from_translation(body.joint_in_parent),
                ),
            };
            let id = builder.add_body(BodyDef {
                name: body.name.clone(),
                parent,
                joint,
                parent_from_joint: placement,
                mass: body.mass,
                com: body.com,
                inertia: body.inertia,
                damping: params.joint_damping,
            })?;
            ids.push(id);
            let (kind, at) = shape_kind(&body.shape);
            let mut shape = ShapeDef::new(id, kind).at(at);
            shape.filter = params.filter;
            builder.add_shape(shape)?;
        }
        let first_body = ids.first().copied().unwrap_or(BodyId::WORLD);
        Ok(Character {
            skeleton: skeleton.clone(),
            parts,
            plan,
            map,
            first_body,
        })
    }

    /// Builds a model holding this one character on a ground plane (y = 0).
    pub fn standalone(
        skeleton: &Skeleton,
        params: &CharacterParams,
    ) -> Result<(Model, Character), CharacterError> {
        let mut builder = ModelBuilder::new();
        builder.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))?;
        let character = Character::add_to(&mut builder, skeleton, params)?;
        Ok((builder.build()?, character))
    }

    /// The character's bodies, for its own centre of mass in a world shared with props.
    pub fn bodies(&self) -> BodySet {
        BodySet {
            first: self.first_body,
            count: self.body_count(),
        }
    }

    /// Per leg (left, right): the plan bodies from the foot up to, not including, the root
    /// (foot, shin, thigh for a usual plan); empty for a missing foot.
    pub fn leg_chains(&self) -> [Vec<usize>; 2] {
        crate::support::foot_bodies(self).map(|foot| {
            let mut chain = Vec::new();
            let mut b = foot;
            while let Some(i) = b.filter(|&i| i != 0) {
                chain.push(i);
                b = self.plan.bodies[i].parent;
            }
            chain
        })
    }

    /// Whether plan body `b` is `root` or below it.
    pub fn in_subtree(&self, b: usize, root: usize) -> bool {
        let mut p = Some(b);
        while let Some(i) = p.filter(|&i| i != root) {
            p = self.plan.bodies[i].parent;
        }
        p == Some(root)
    }

    /// The chest body (the spine's when there is no chest, the root when neither), plan index.
    pub fn chest(&self) -> usize {
        self.body_with_part(crate::anatomy::Part::Chest)
            .or_else(|| self.body_with_part(crate::anatomy::Part::Spine))
            .unwrap_or(0)
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.plan.bodies.len()
    }

    /// The sim-core id of plan body `b`.
    pub fn body_id(&self, b: usize) -> BodyId {
        BodyId(self.first_body.0 + b as u32)
    }

    /// Plan index of a sim-core body of this character, `None` for other bodies.
    pub fn plan_index(&self, body: BodyId) -> Option<usize> {
        let i = body.0.checked_sub(self.first_body.0)? as usize;
        (i < self.body_count()).then_some(i)
    }

    /// Plan index of the first body with this part.
    pub fn body_with_part(&self, part: Part) -> Option<usize> {
        self.plan.bodies.iter().position(|b| b.part == part)
    }

    /// Writes `pose` into the joint coordinates `q` of `model` (this character's entries only).
    pub fn write_q(&self, model: &Model, pose: &BodyPose, q: &mut [f64]) {
        for b in 0..self.body_count() {
            let body = model.body(self.body_id(b));
            let o = body.q_offset;
            match body.joint {
                JointKind::Free => {
                    let r = pose.root_rotation.normalize();
                    q[o..o + 3].copy_from_slice(&pose.root_position.to_array());
                    q[o + 3..o + 7].copy_from_slice(&[r.w, r.x, r.y, r.z]);
                }
                JointKind::Ball => {
                    let r = pose.rotations[b].normalize();
                    q[o..o + 4].copy_from_slice(&[r.w, r.x, r.y, r.z]);
                }
                JointKind::Hinge { axis } => {
                    q[o] = crate::joint_map::twist_angle(pose.rotations[b], axis);
                }
                JointKind::Fixed => {}
            }
        }
    }

    /// Reads this character's body pose from the joint coordinates `q` of `model`.
    pub fn read_q(&self, model: &Model, q: &[f64], pose: &mut BodyPose) {
        pose.rotations.resize(self.body_count(), DQuat::IDENTITY);
        let quat = |o: usize| DQuat::from_xyzw(q[o + 1], q[o + 2], q[o + 3], q[o]).normalize();
        for b in 0..self.body_count() {
            let body = model.body(self.body_id(b));
            let o = body.q_offset;
            match body.joint {
                JointKind::Free => {
                    pose.root_position = DVec3::new(q[o], q[o + 1], q[o + 2]);
                    pose.root_rotation = quat(o + 3);
                }
                JointKind::Ball => pose.rotations[b] = quat(o),
                JointKind::Hinge { axis } => {
                    pose.rotations[b] = DQuat::from_axis_angle(axis, q[o]);
                }
                JointKind::Fixed => pose.rotations[b] = DQuat::IDENTITY,
            }
        }
    }

    /// Poses the character in `world` at a mocap frame (local rotations and translations per
    /// skeleton joint), without stepping; velocities are left unchanged.
    pub fn set_frame(&self, world: &mut World, rotations: &[DQuat], translations: &[DVec3]) {
        let mut pose = BodyPose::identity(self.body_count());
        self.map.to_bodies(rotations, translations, &mut pose);
        let mut q = world.state().q.clone();
        self.write_q(world.model(), &pose, &mut q);
        // `q` has the model's length and unit quaternions, so this cannot fail.
        if world.set_q(&q).is_err() {
            debug_assert!(false, "set_q rejected a q of the model's own length");
        }
    }

    /// Lowest point of the character's collision shapes in `world` (its current pose), m.
    pub fn lowest_point(&self, world: &World) -> f64 {
        lowest_shape_point(world, |body| self.plan_index(body).is_some())
    }
}

/// Lowest world y of the shapes of the bodies for which `on_body` is true (`+∞` for none), m.
pub fn lowest_shape_point(world: &World, on_body: impl Fn(BodyId) -> bool) -> f64 {
    world
        .model()
        .shapes()
        .iter()
        .filter(|s| on_body(s.body))
        .map(|s| {
            lowest_y(
                &s.kind,
                &(world.world_from_body(s.body) * s.body_from_shape),
            )
        })
        .fold(f64::INFINITY, f64::min)
}

/// Lowest world y of a shape placed at `world_from_shape`.
pub fn lowest_y(kind: &ShapeKind, world_from_shape: &Transform) -> f64 {
    let c = world_from_shape.translation;
    match *kind {
        ShapeKind::Sphere { radius } => c.y - radius,
        ShapeKind::Capsule {
            radius,
            half_length,
        } => {
            let axis = world_from_shape.rotation * DVec3::Y * half_length;
            c.y - axis.y.abs() - radius
        }
        ShapeKind::Box { half_extents: h } => {
            let r = world_from_shape.rotation;
            let down = (r * DVec3::X).y.abs() * h.x
                + (r * DVec3::Y).y.abs() * h.y
                + (r * DVec3::Z).y.abs() * h.z;
            c.y - down
        }
        ShapeKind::Plane => f64::NEG_INFINITY,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use mocap::Clip;

    pub(crate) fn test_skeleton() -> Skeleton {
        let rows: &[(&str, &str, [f64; 3])] = &[
            ("Hips", "", [0.0, 0.95, 0.0]),
            ("LeftUpLeg", "Hips", [0.1, -0.05, 0.0]),
            ("LeftLeg", "LeftUpLeg", [0.0, -0.42, 0.0]),
            ("LeftFoot", "LeftLeg", [0.0, -0.4, 0.0]),
            ("LeftToe", "LeftFoot", [0.0, -0.04, 0.12]),
            ("RightUpLeg", "Hips", [-0.1, -0.05, 0.0]),
            ("RightLeg", "RightUpLeg", [0.0, -0.42, 0.0]),
            ("RightFoot", "RightLeg", [0.0, -0.4, 0.0]),
            ("RightToe", "RightFoot", [0.0, -0.04, 0.12]),
            ("Spine", "Hips", [0.0, 0.15, 0.0]),
            ("Chest", "Spine", [0.0, 0.2, 0.0]),
            ("Neck", "Chest", [0.0, 0.2, 0.0]),
            ("Head", "Neck", [0.0, 0.1, 0.0]),
            ("LeftArm", "Chest", [0.18, 0.15, 0.0]),
            ("LeftForeArm", "LeftArm", [0.28, 0.0, 0.0]),
            ("LeftHand", "LeftForeArm", [0.25, 0.0, 0.0]),
            ("RightArm", "Chest", [-0.18, 0.15, 0.0]),
            ("RightForeArm", "RightArm", [-0.28, 0.0, 0.0]),
            ("RightHand", "RightForeArm", [-0.25, 0.0, 0.0]),
        ];
        let s = crate::test_skeletons::from_rows(rows, 1);
        crate::test_skeletons::with_end_site(s, "Head", [0.0, 0.2, 0.0])
    }

    #[test]
    fn built_model_has_the_plans_bodies_mass_and_joint_positions() {
        let s = test_skeleton();
        let (model, ch) = Character::standalone(&s, &CharacterParams::default()).expect("builds");
        assert_eq!(model.body_count(), ch.body_count() + 1, "plus the world");
        assert!((model.total_mass() - 70.0).abs() < 1e-9);
        let mut world = World::new(model);
        let mut clip = Clip::rest(&s, 1, 0.1);
        clip.rotations[s.find("LeftUpLeg").expect("thigh")] = DQuat::from_rotation_x(0.5);
        clip.translations[0] = DVec3::new(0.3, 1.0, -0.2);
        ch.set_frame(&mut world, &clip.rotations, &clip.translations);
        // Every body origin sits where mocap forward kinematics puts its joint.
        let fk = clip.world_positions(&s, 0);
        for (b, body) in ch.plan.bodies.iter().enumerate() {
            let p = world.world_from_body(ch.body_id(b)).translation;
            assert!(
                (p - fk[body.joint]).length() < 1e-9,
                "{}: {p} vs {}",
                body.name,
                fk[body.joint]
            );
        }
        // Reading q back gives the same pose.
        let mut pose = BodyPose::identity(ch.body_count());
        ch.read_q(world.model(), &world.state().q, &mut pose);
        let mut back = Clip::rest(&s, 1, 0.1);
        ch.map
            .to_mocap(&pose, &mut back.rotations, &mut back.translations);
        let fk2 = back.world_positions(&s, 0);
        for j in 0..s.len() {
            assert!((fk[j] - fk2[j]).length() < 1e-9);
        }
        assert!(ch.lowest_point(&world) < 0.1 && ch.lowest_point(&world) > -0.1);
    }
}

//! Mocap local rotations ↔ the character's joint coordinates.
//!
//! A body's joint rotation is the product of the local rotations of the skeleton joints in its
//! chain ([`PlannedBody::chain`](crate::body_plan::PlannedBody::chain)): the joints merged into the parent body, then its own. The
//! root's world pose is the forward kinematics of the root chain (placeholder roots, then the
//! pelvis). Joints merged at the leaves (fingers, toes) have no effect on the bodies.
//!
//! Merged joints are placed at their rest offsets, so a merged joint that rotates in the data
//! (rare: CMU's hip bones have no degrees of freedom) moves its children slightly off the mocap.
//! Hinges keep the twist of the joint rotation about the hinge axis (swing–twist split).

use glam::{DQuat, DVec3};
use mocap::Skeleton;

use crate::body_plan::{BodyPlan, PlannedJoint};

/// Pose of a character in joint terms: the root's world pose and every body's joint rotation.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPose {
    /// World position of the root body's joint (the pelvis joint), m.
    pub root_position: DVec3,
    /// World orientation of the root body.
    pub root_rotation: DQuat,
    /// Rotation of each body relative to its parent body (index 0, the root, is unused and kept
    /// at identity). Hinge bodies hold a rotation about their axis only.
    pub rotations: Vec<DQuat>,
}

impl BodyPose {
    /// The identity pose for `bodies` bodies.
    pub fn identity(bodies: usize) -> BodyPose {
        BodyPose {
            root_position: DVec3::ZERO,
            root_rotation: DQuat::IDENTITY,
            rotations: vec![DQuat::IDENTITY; bodies],
        }
    }
}

/// Converts between mocap frames and [`BodyPose`]s for one [`BodyPlan`].
#[derive(Clone, Debug, PartialEq)]
pub struct JointMap {
    chains: Vec<Vec<usize>>,
    kinds: Vec<PlannedJoint>,
    /// Joints with position channels along the root chain: the last one receives the root
    /// translation when writing back.
    root_translated: Option<usize>,
}

/// Angle of the twist of `q` about the unit `axis`, rad, in (−π, π].
pub fn twist_angle(q: DQuat, axis: DVec3) -> f64 {
    let d = DVec3::new(q.x, q.y, q.z).dot(axis);
    let a = 2.0 * d.atan2(q.w);
    // Wrap into (−π, π].
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else if a <= -std::f64::consts::PI {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

impl JointMap {
    /// The map for `plan` on `skeleton`.
    pub fn new(skeleton: &Skeleton, plan: &BodyPlan) -> JointMap {
        let chains: Vec<Vec<usize>> = plan.bodies.iter().map(|b| b.chain.clone()).collect();
        let root_translated = chains
            .first()
            .and_then(|c| {
                c.iter()
                    .rev()
                    .find(|&&j| skeleton.joints[j].channels.iter().any(|c| c.is_position()))
            })
            .copied();
        JointMap {
            chains,
            kinds: plan.bodies.iter().map(|b| b.joint_kind).collect(),
            root_translated,
        }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.chains.len()
    }

    /// True for a map with no bodies.
    pub fn is_empty(&self) -> bool {
        self.chains.is_empty()
    }

    /// The body pose of one mocap frame (`rotations`, `translations`: local, per skeleton joint,
    /// as in [`mocap::Clip`]), written into `out` (allocation-free).
    pub fn to_bodies(&self, rotations: &[DQuat], translations: &[DVec3], out: &mut BodyPose) {
        let mut p = DVec3::ZERO;
        let mut q = DQuat::IDENTITY;
        for &j in &self.chains[0] {
            p += q * translations[j];
            q = (q * rotations[j]).normalize();
        }
        out.root_position = p;
        out.root_rotation = q;
        out.rotations.resize(self.chains.len(), DQuat::IDENTITY);
        out.rotations[0] = DQuat::IDENTITY;
        for b in 1..self.chains.len() {
            // One joint (most bodies): its rotation, without the identity's (exact) product.
            let r = match self.chains[b][..] {
                [j] => rotations[j],
                _ => self.chains[b]
                    .iter()
                    .fold(DQuat::IDENTITY, |r, &j| r * rotations[j]),
            };
            let r = r.normalize();
            out.rotations[b] = match self.kinds[b] {
                PlannedJoint::Hinge(axis) => DQuat::from_axis_angle(axis, twist_angle(r, axis)),
                _ => r,
            };
        }
    }

    /// Writes a body pose back onto a mocap frame: `rotations` and `translations` hold the
    /// reference frame on entry (merged joints keep their reference values) and the frame of the
    /// simulated pose on return.
    pub fn to_mocap(&self, pose: &BodyPose, rotations: &mut [DQuat], translations: &mut [DVec3]) {
        // Root rotation goes on the pelvis (the last joint of the root chain).
        let root = &self.chains[0];
        if let Some((&pelvis, above)) = root.split_last() {
            let q_above = above.iter().fold(DQuat::IDENTITY, |q, &j| q * rotations[j]);
            rotations[pelvis] = (q_above.inverse() * pose.root_rotation).normalize();
            if let Some(k) = self.root_translated {
                // FK is affine in t_k with coefficient q_before(k): solve for t_k.
                let before = root
                    .iter()
                    .take_while(|&&j| j != k)
                    .fold((DVec3::ZERO, DQuat::IDENTITY), |(p, q), &j| {
                        (p + q * translations[j], q * rotations[j])
                    });
                translations[k] = DVec3::ZERO;
                let (p0, _) = root
                    .iter()
                    .fold((DVec3::ZERO, DQuat::IDENTITY), |(p, q), &j| {
                        (p + q * translations[j], q * rotations[j])
                    });
                translations[k] = before.1.inverse() * (pose.root_position - p0);
            }
        }
        for b in 1..self.chains.len() {
            let chain = &self.chains[b];
            if let Some((&own, merged)) = chain.split_last() {
                let q_merged = merged
                    .iter()
                    .fold(DQuat::IDENTITY, |q, &j| q * rotations[j]);
                rotations[own] = (q_merged.inverse() * pose.rotations[b]).normalize();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::{Overrides, label_joints};
    use crate::body_plan::{PlanParams, plan_bodies};
    use mocap::Clip;

    fn skeleton() -> Skeleton {
        // A placeholder root with position channels, a pelvis with position channels, two legs
        // with a merged hip bone, a spine, a chest with a neck and two arms with fingers.
        let rows: &[(&str, &str, [f64; 3])] = &[
            ("joint_Root", "", [0.0, 0.0, 0.0]),
            ("Hips", "joint_Root", [0.0, 0.95, 0.0]),
            ("LHipJoint", "Hips", [0.1, -0.05, 0.0]),
            ("LeftUpLeg", "LHipJoint", [0.0, -0.05, 0.0]),
            ("LeftLeg", "LeftUpLeg", [0.0, -0.42, 0.0]),
            ("LeftFoot", "LeftLeg", [0.0, -0.4, 0.0]),
            ("LeftToe", "LeftFoot", [0.0, -0.04, 0.12]),
            ("RHipJoint", "Hips", [-0.1, -0.05, 0.0]),
            ("RightUpLeg", "RHipJoint", [0.0, -0.05, 0.0]),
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
            ("LeftFinger", "LeftHand", [0.05, 0.0, 0.0]),
            ("RightArm", "Chest", [-0.18, 0.15, 0.0]),
            ("RightForeArm", "RightArm", [-0.28, 0.0, 0.0]),
            ("RightHand", "RightForeArm", [-0.25, 0.0, 0.0]),
        ];
        crate::test_skeletons::from_rows(rows, 2)
    }

    /// A frame with random rotations on every joint and a moved root.
    fn random_frame(s: &Skeleton, seed: u64) -> Clip {
        let mut c = Clip::rest(s, 1, 1.0 / 30.0);
        let mut x = seed;
        let mut rnd = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for j in 0..s.len() {
            let axis = DVec3::new(rnd(), rnd(), rnd()).normalize_or(DVec3::X);
            c.rotations[j] = DQuat::from_axis_angle(axis, 1.2 * rnd());
        }
        c.translations[0] = DVec3::new(rnd(), 0.1 * rnd(), rnd());
        c.translations[1] += DVec3::new(0.1 * rnd(), 0.05 * rnd(), 0.1 * rnd());
        c
    }

    #[test]
    fn round_trip_reproduces_the_kept_joints_world_poses() {
        let s = skeleton();
        let parts = label_joints(&s, &Overrides::default());
        let plan = plan_bodies(&s, &parts, &PlanParams::default()).expect("plans");
        let map = JointMap::new(&s, &plan);
        for seed in 1..20 {
            let clip = random_frame(&s, seed);
            let mut pose = BodyPose::identity(map.len());
            map.to_bodies(&clip.rotations, &clip.translations, &mut pose);
            // Back onto the rest frame: merged joints take reference values from `clip`.
            let mut back = clip.clone();
            let other = random_frame(&s, seed + 100);
            // Non-merged joints start from garbage and must be restored from the pose.
            for b in &plan.bodies {
                if let Some(&own) = b.chain.last() {
                    back.rotations[own] = other.rotations[own];
                }
            }
            back.translations[1] = other.translations[1];
            map.to_mocap(&pose, &mut back.rotations, &mut back.translations);
            let a = clip.world_positions(&s, 0);
            let b = back.world_positions(&s, 0);
            for j in 0..s.len() {
                assert!(
                    (a[j] - b[j]).length() < 1e-9,
                    "seed {seed} joint {}: {} vs {}",
                    s.joints[j].name,
                    a[j],
                    b[j]
                );
            }
        }
    }

    #[test]
    fn merged_hip_bone_rotation_composes_into_the_thigh() {
        let s = skeleton();
        let parts = label_joints(&s, &Overrides::default());
        let plan = plan_bodies(&s, &parts, &PlanParams::default()).expect("plans");
        let map = JointMap::new(&s, &plan);
        let mut clip = Clip::rest(&s, 1, 0.1);
        let hip = s.find("LHipJoint").expect("hip bone");
        let thigh = s.find("LeftUpLeg").expect("thigh");
        clip.rotations[hip] = DQuat::from_rotation_x(0.3);
        clip.rotations[thigh] = DQuat::from_rotation_z(0.2);
        let mut pose = BodyPose::identity(map.len());
        map.to_bodies(&clip.rotations, &clip.translations, &mut pose);
        let b = plan.body_of_joint[thigh];
        let want = DQuat::from_rotation_x(0.3) * DQuat::from_rotation_z(0.2);
        assert!(pose.rotations[b].angle_between(want) < 1e-12);
    }

    #[test]
    fn hinge_keeps_only_the_twist_about_its_axis() {
        let q = DQuat::from_rotation_x(0.7) * DQuat::from_rotation_y(0.2);
        let a = twist_angle(q, DVec3::X);
        assert!((a - 0.7).abs() < 0.05, "{a}");
        assert!((twist_angle(DQuat::from_rotation_x(-3.0), DVec3::X) + 3.0).abs() < 1e-12);
    }
}

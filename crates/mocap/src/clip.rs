//! Sampled motion on a [`Skeleton`]: per-frame local rotations and translations.

use glam::{DQuat, DVec3};

use crate::Skeleton;

/// Motion sampled at a fixed rate, one local transform per joint per frame.
///
/// Frame `f`, joint `j` lives at index `f * num_joints + j` of both arrays. A joint's world
/// transform is `world_from_joint = world_from_parent · T(translation) · R(rotation)`; for a root
/// `world_from_parent` is the identity, so the root translation is its world position.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    /// Seconds between frames (`1 / frame rate`).
    pub frame_time_s: f64,
    /// Joints per frame; equals the skeleton's joint count.
    pub num_joints: usize,
    /// Local rotation of each joint relative to its parent's frame, unit quaternions.
    pub rotations: Vec<DQuat>,
    /// Local translation of each joint in its parent's frame, metres. Joints without position
    /// channels carry their rest offset; joints with position channels carry the channel values
    /// (BVH position channels replace the offset, as every exporter in the corpus writes them).
    pub translations: Vec<DVec3>,
}

impl Clip {
    /// A clip of `frames` frames holding the rest pose of `skeleton`.
    pub fn rest(skeleton: &Skeleton, frames: usize, frame_time_s: f64) -> Clip {
        let n = skeleton.len();
        let mut translations = Vec::with_capacity(frames * n);
        for _ in 0..frames {
            translations.extend(skeleton.joints.iter().map(|j| j.offset));
        }
        Clip {
            frame_time_s,
            num_joints: n,
            rotations: vec![DQuat::IDENTITY; frames * n],
            translations,
        }
    }

    /// Number of frames.
    pub fn num_frames(&self) -> usize {
        self.rotations
            .len()
            .checked_div(self.num_joints)
            .unwrap_or(0)
    }

    /// Frames per second.
    pub fn frame_rate(&self) -> f64 {
        1.0 / self.frame_time_s
    }

    /// Duration in seconds from the first to the last frame.
    pub fn duration_s(&self) -> f64 {
        self.num_frames().saturating_sub(1) as f64 * self.frame_time_s
    }

    /// The frames `frames` (clamped to the clip) as a clip of their own, starting at time 0.
    pub fn sub_clip(&self, frames: std::ops::Range<usize>) -> Clip {
        let end = frames.end.min(self.num_frames());
        let start = frames.start.min(end);
        let (a, b) = (start * self.num_joints, end * self.num_joints);
        Clip {
            frame_time_s: self.frame_time_s,
            num_joints: self.num_joints,
            rotations: self.rotations[a..b].to_vec(),
            translations: self.translations[a..b].to_vec(),
        }
    }

    /// Local rotations of every joint at `frame`.
    pub fn frame_rotations(&self, frame: usize) -> &[DQuat] {
        &self.rotations[frame * self.num_joints..(frame + 1) * self.num_joints]
    }

    /// Local translations of every joint at `frame`, metres.
    pub fn frame_translations(&self, frame: usize) -> &[DVec3] {
        &self.translations[frame * self.num_joints..(frame + 1) * self.num_joints]
    }

    /// Local rotation of `joint` at `frame`.
    pub fn rotation(&self, frame: usize, joint: usize) -> DQuat {
        self.rotations[frame * self.num_joints + joint]
    }

    /// Local translation of `joint` at `frame`, metres.
    pub fn translation(&self, frame: usize, joint: usize) -> DVec3 {
        self.translations[frame * self.num_joints + joint]
    }

    /// Forward kinematics at `frame`: world position and orientation of every joint, written into
    /// `positions` and `orientations` (resized to the joint count).
    pub fn world_pose_into(
        &self,
        skeleton: &Skeleton,
        frame: usize,
        positions: &mut Vec<DVec3>,
        orientations: &mut Vec<DQuat>,
    ) {
        debug_assert_eq!(skeleton.len(), self.num_joints);
        positions.clear();
        orientations.clear();
        let rot = self.frame_rotations(frame);
        let tr = self.frame_translations(frame);
        for (j, joint) in skeleton.joints.iter().enumerate() {
            let (p, o) = match joint.parent {
                Some(parent) => {
                    let po = orientations[parent];
                    (positions[parent] + po * tr[j], po * rot[j])
                }
                None => (tr[j], rot[j]),
            };
            positions.push(p);
            orientations.push(o);
        }
    }

    /// Forward kinematics at `frame` as `f32` matrices for drawing and skinning: each joint's
    /// `world_from_joint = T(position) · R(orientation)` (metres), written into `out` (resized to
    /// the joint count). With a glTF [`SkinnedMesh`](crate::gltf::SkinnedMesh), these are the
    /// `joint_world` of [`SkinnedMesh::skin`](crate::gltf::SkinnedMesh::skin).
    pub fn world_matrices_into(
        &self,
        skeleton: &Skeleton,
        frame: usize,
        out: &mut Vec<glam::Mat4>,
    ) {
        let mut positions = Vec::with_capacity(skeleton.len());
        let mut orientations = Vec::with_capacity(skeleton.len());
        self.world_pose_into(skeleton, frame, &mut positions, &mut orientations);
        out.clear();
        out.extend(
            positions
                .iter()
                .zip(&orientations)
                .map(|(p, o)| glam::DMat4::from_rotation_translation(*o, *p).as_mat4()),
        );
    }

    /// World positions of every joint at `frame`, metres.
    pub fn world_positions(&self, skeleton: &Skeleton, frame: usize) -> Vec<DVec3> {
        let mut p = Vec::new();
        let mut o = Vec::new();
        self.world_pose_into(skeleton, frame, &mut p, &mut o);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Channel, Joint};

    fn two_bone() -> Skeleton {
        let joint = |name: &str, parent, offset| Joint {
            name: name.into(),
            parent,
            offset,
            channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
            end_site: None,
        };
        Skeleton {
            joints: vec![
                joint("root", None, DVec3::new(0.0, 1.0, 0.0)),
                joint("arm", Some(0), DVec3::new(0.5, 0.0, 0.0)),
            ],
            source_unit_m: 1.0,
        }
    }

    #[test]
    fn forward_kinematics_rotates_children_about_the_parent_joint() {
        let s = two_bone();
        let mut c = Clip::rest(&s, 2, 0.1);
        c.rotations[2] = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
        let rest = c.world_positions(&s, 0);
        assert!((rest[1] - DVec3::new(0.5, 1.0, 0.0)).length() < 1e-12);
        let bent = c.world_positions(&s, 1);
        assert!(
            (bent[1] - DVec3::new(0.0, 1.5, 0.0)).length() < 1e-12,
            "{bent:?}"
        );
        assert_eq!(c.num_frames(), 2);
        assert!((c.duration_s() - 0.1).abs() < 1e-15);
    }

    #[test]
    fn a_sub_clip_keeps_its_frames_and_clamps_its_range() {
        let s = two_bone();
        let mut c = Clip::rest(&s, 5, 0.1);
        for f in 0..5 {
            c.translations[f * 2].x = f as f64;
        }
        let sub = c.sub_clip(1..3);
        assert_eq!((sub.num_frames(), sub.num_joints), (2, 2));
        assert_eq!(sub.translation(0, 0).x, 1.0);
        assert_eq!(sub.translation(1, 0).x, 2.0);
        assert_eq!(c.sub_clip(3..99).num_frames(), 2);
        assert_eq!(c.sub_clip(7..9).num_frames(), 0);
    }
}

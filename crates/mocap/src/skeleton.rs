//! The joint tree every reader produces and every writer consumes.

use glam::DVec3;

/// One degree of freedom stored per frame in a BVH-style channel list.
///
/// Readers record the channels in the order the source file gives them so that a writer can
/// reproduce the file's layout; the order of the rotation channels is the Euler order of that
/// joint (`Zrotation Xrotation Yrotation` means `R = Rz · Rx · Ry`, intrinsic).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Translation along the parent's X axis.
    Xposition,
    /// Translation along the parent's Y axis.
    Yposition,
    /// Translation along the parent's Z axis.
    Zposition,
    /// Rotation about X.
    Xrotation,
    /// Rotation about Y.
    Yrotation,
    /// Rotation about Z.
    Zrotation,
}

impl Channel {
    /// The BVH keyword for this channel.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// Parses a BVH channel keyword (case-sensitive, as every exporter writes it).
    pub fn from_name(name: &str) -> Option<Channel> {
        Some(match name {
            "Xposition" => Channel::Xposition,
            "Yposition" => Channel::Yposition,
            "Zposition" => Channel::Zposition,
            "Xrotation" => Channel::Xrotation,
            "Yrotation" => Channel::Yrotation,
            "Zrotation" => Channel::Zrotation,
            _ => return None,
        })
    }

    /// True for the three position channels.
    pub fn is_position(self) -> bool {
        matches!(
            self,
            Channel::Xposition | Channel::Yposition | Channel::Zposition
        )
    }
}

/// One joint of a [`Skeleton`].
///
/// The rest pose has every joint frame aligned with the world axes (the BVH convention; ASF
/// readers fold each bone's `axis` into the rotations so the same holds), so `offset` is both in
/// the parent's frame and in world axes at rest.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Name as written in the source file (may contain spaces or colons: `mixamorig:Hips`).
    pub name: String,
    /// Index of the parent joint; `None` for a root. Parents come before children.
    pub parent: Option<usize>,
    /// Rest position of this joint relative to its parent joint, metres, in the parent's frame.
    pub offset: DVec3,
    /// Channels stored per frame for this joint, in file order (empty for a joint with no motion).
    pub channels: Vec<Channel>,
    /// Tip of a leaf bone (BVH `End Site`, ASF leaf bone end), metres, in this joint's frame.
    pub end_site: Option<DVec3>,
}

/// A joint tree with names and rest offsets: the common skeleton of BVH, ASF and glTF input.
///
/// Invariant (checked by [`Skeleton::validate`]): `joints[i].parent < i`, so iterating in index
/// order visits parents before children. Several roots are allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    /// Joints, parents first.
    pub joints: Vec<Joint>,
    /// Metres per unit of the source file (0.01 for a BVH in centimetres, 1.0 for metres), so a
    /// writer can give values back in the file's own units.
    pub source_unit_m: f64,
}

/// A structural problem in a [`Skeleton`] built by hand or by a reader.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SkeletonError {
    /// A joint's parent index does not come before it.
    #[error("joint {joint} ({name}) has parent {parent}, which does not come before it")]
    ParentOrder {
        /// Index of the joint.
        joint: usize,
        /// Its name.
        name: String,
        /// The offending parent index.
        parent: usize,
    },
    /// A rest offset or end site is not finite.
    #[error("joint {joint} ({name}) has a non-finite offset")]
    NonFinite {
        /// Index of the joint.
        joint: usize,
        /// Its name.
        name: String,
    },
}

impl Skeleton {
    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when the skeleton has no joints.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Index of the joint with exactly this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Indices of the children of `joint`, in index order.
    pub fn children(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(joint))
            .map(|(i, _)| i)
    }

    /// Total number of channels per frame (the width of a BVH motion line).
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// Checks the parents-first order and that every offset is finite.
    pub fn validate(&self) -> Result<(), SkeletonError> {
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(p) = j.parent
                && p >= i
            {
                return Err(SkeletonError::ParentOrder {
                    joint: i,
                    name: j.name.clone(),
                    parent: p,
                });
            }
            let finite = j.offset.is_finite() && j.end_site.is_none_or(|e| e.is_finite());
            if !finite {
                return Err(SkeletonError::NonFinite {
                    joint: i,
                    name: j.name.clone(),
                });
            }
        }
        Ok(())
    }

    /// World positions of every joint in the rest pose, metres (roots at their offsets).
    pub fn rest_positions(&self) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let base = j.parent.map_or(DVec3::ZERO, |p| out[p]);
            out.push(base + j.offset);
        }
        out
    }
}

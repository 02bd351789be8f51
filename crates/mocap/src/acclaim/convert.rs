//! ASF/AMC to the common skeleton and clip.
//!
//! Acclaim gives each bone `b` a local frame `C_b` (its `axis`, in world axes at rest) and
//! expresses the motion `M_b` (from the AMC dofs, applied in dof order) in that frame, so the
//! bone's world rotation is `R_b = R_parent · C_b · M_b · C_b⁻¹` and its end lies at
//! `end_parent + R_b · direction_b · length_b` (Acclaim ASF/AMC specification; the CMU viewer
//! code applies the same transforms). With world-aligned rest frames the local rotation of the
//! joint at the start of bone `b` is therefore `C_b · M_b · C_b⁻¹`, and its offset from its
//! parent joint is the parent bone's `direction × length`. Joints are numbered depth first
//! (root, then each subtree in hierarchy order), which is also the order a BVH file lists them.

use glam::{DQuat, DVec3};

use super::{AcclaimOptions, Amc, AngleUnit, Asf, Dof};
use crate::euler::{Axis, EulerOrder};
use crate::{Animation, Channel, Clip, Joint, Skeleton};

/// Rotation by angles about X, Y, Z (radians, indexed by axis) applied in fixed axes in the
/// written order: `XYZ` gives `Rz · Ry · Rx`.
fn fixed_axes_rotation(angles_rad: DVec3, written: EulerOrder) -> DQuat {
    let [a, b, c] = written.axes();
    c.rotation(angles_rad[c.index()])
        * b.rotation(angles_rad[b.index()])
        * a.rotation(angles_rad[a.index()])
}

fn radians(v: DVec3, unit: AngleUnit) -> DVec3 {
    DVec3::new(
        unit.to_radians(v.x),
        unit.to_radians(v.y),
        unit.to_radians(v.z),
    )
}

/// Per joint: the bone it starts (`None` for the root), and `C`, `C⁻¹`.
struct Layout {
    bone_of_joint: Vec<Option<usize>>,
    c: Vec<DQuat>,
    c_inv: Vec<DQuat>,
}

impl Asf {
    /// Metres per file length unit: `options.length_base_m / units.length`.
    pub fn unit_m(&self, options: &AcclaimOptions) -> f64 {
        options.length_base_m / self.units.length
    }

    fn layout(&self) -> Layout {
        let mut bone_of_joint = vec![None];
        let mut stack: Vec<usize> = self.root_children.iter().rev().copied().collect();
        while let Some(b) = stack.pop() {
            bone_of_joint.push(Some(b));
            if let Some(ch) = self.children.get(b) {
                stack.extend(ch.iter().rev());
            }
        }
        let angle = self.units.angle;
        let c: Vec<DQuat> = bone_of_joint
            .iter()
            .map(|b| match b {
                None => fixed_axes_rotation(radians(self.root.orientation, angle), self.root.axis),
                Some(b) => {
                    let bone = &self.bones[*b];
                    fixed_axes_rotation(radians(bone.axis, angle), bone.axis_order)
                }
            })
            .collect();
        let c_inv = c.iter().map(|q| q.inverse()).collect();
        Layout {
            bone_of_joint,
            c,
            c_inv,
        }
    }

    /// The skeleton: the root joint (named `root`, with position channels and rotation channels
    /// in its `axis` order) and one joint per bone at the bone's start, with three rotation
    /// channels; leaf bones get an end site at their tip. Metres.
    pub fn skeleton(&self, options: &AcclaimOptions) -> Skeleton {
        self.skeleton_with(&self.layout(), options)
    }

    fn skeleton_with(&self, layout: &Layout, options: &AcclaimOptions) -> Skeleton {
        let unit = self.unit_m(options);
        let mut joint_of_bone = vec![0; self.bones.len()];
        for (j, b) in layout.bone_of_joint.iter().enumerate() {
            if let Some(b) = b {
                joint_of_bone[*b] = j;
            }
        }
        let tip = |b: usize| self.bones[b].direction * self.bones[b].length * unit;
        let [a, b, c] = self.root.axis.axes();
        let rot = |axis: Axis| match axis {
            Axis::X => Channel::Xrotation,
            Axis::Y => Channel::Yrotation,
            Axis::Z => Channel::Zrotation,
        };
        let root_channels = vec![
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            rot(c),
            rot(b),
            rot(a),
        ];
        let joints = layout
            .bone_of_joint
            .iter()
            .map(|&bone| match bone {
                None => Joint {
                    name: "root".into(),
                    parent: None,
                    offset: self.root.position * unit,
                    channels: root_channels.clone(),
                    end_site: None,
                },
                Some(b) => {
                    let bone = &self.bones[b];
                    let (parent, offset) = match bone.parent {
                        None => (0, DVec3::ZERO),
                        Some(p) => (joint_of_bone[p], tip(p)),
                    };
                    let leaf = self.children.get(b).is_none_or(|c| c.is_empty());
                    Joint {
                        name: bone.name.clone(),
                        parent: Some(parent),
                        offset,
                        channels: vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation],
                        end_site: leaf.then(|| tip(b)),
                    }
                }
            })
            .collect();
        Skeleton {
            joints,
            source_unit_m: unit,
        }
    }

    /// The skeleton and a clip of no frames at `options.frame_time_s`.
    pub fn to_rest_clip(&self, options: &AcclaimOptions) -> (Skeleton, Clip) {
        let skeleton = self.skeleton(options);
        let clip = Clip::rest(&skeleton, 0, options.frame_time_s);
        (skeleton, clip)
    }

    /// The skeleton and the motion of `amc` (parsed for this ASF) as a clip.
    pub fn to_animation(&self, amc: &Amc, options: &AcclaimOptions) -> Animation {
        let layout = self.layout();
        let skeleton = self.skeleton_with(&layout, options);
        let unit = skeleton.source_unit_m;
        let n = skeleton.len();
        let mut start = Vec::with_capacity(self.bones.len());
        let mut col = self.root.order.len();
        for b in &self.bones {
            start.push(col);
            col += b.dof.len();
        }
        debug_assert_eq!(col, amc.width);
        let frames = amc.num_frames;
        let mut clip = Clip::rest(&skeleton, frames, options.frame_time_s);
        for f in 0..frames {
            let v = &amc.values[f * amc.width..(f + 1) * amc.width];
            for (j, bone) in layout.bone_of_joint.iter().enumerate() {
                let m = match *bone {
                    None => {
                        let mut t = self.root.position;
                        let mut r = DVec3::ZERO;
                        for (k, dof) in self.root.order.iter().enumerate() {
                            if dof.is_rotation() {
                                r[dof.axis_index()] = amc.angle.to_radians(v[k]);
                            } else {
                                t[dof.axis_index()] = v[k];
                            }
                        }
                        clip.translations[f * n] = t * unit;
                        fixed_axes_rotation(r, self.root.axis)
                    }
                    Some(b) => {
                        let mut m = DQuat::IDENTITY;
                        for (k, dof) in self.bones[b].dof.iter().enumerate() {
                            let axis = match dof {
                                Dof::Rx | Dof::Tx => Axis::X,
                                Dof::Ry | Dof::Ty => Axis::Y,
                                Dof::Rz | Dof::Tz => Axis::Z,
                            };
                            // Later dofs are applied after earlier ones, in fixed axes.
                            m = axis.rotation(amc.angle.to_radians(v[start[b] + k])) * m;
                        }
                        m
                    }
                };
                clip.rotations[f * n + j] = layout.c[j] * m * layout.c_inv[j];
            }
        }
        Animation {
            skeleton,
            clip,
            warnings: Vec::new(),
        }
    }
}

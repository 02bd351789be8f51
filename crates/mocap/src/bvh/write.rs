//! BVH writer: the skeleton's own channel lists and rotation orders, in its source units.

use std::fmt::Write as _;

use glam::DVec3;

use crate::euler::{Axis, EulerOrder};
use crate::{Channel, Clip, Skeleton};

/// How numbers are printed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BvhWriteOptions {
    /// Digits after the decimal point; `None` (the default) prints the shortest text that reads
    /// back to the same `f64`, so a round trip loses nothing beyond the Euler conversion.
    pub decimals: Option<u8>,
}

/// Why a skeleton and clip cannot be written.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WriteError {
    /// The clip has a different number of joints from the skeleton.
    #[error("the clip has {clip} joints per frame but the skeleton has {skeleton}")]
    JointCount {
        /// Joints in the skeleton.
        skeleton: usize,
        /// Joints per frame in the clip.
        clip: usize,
    },
    /// The skeleton breaks the parents-first rule or has no joints.
    #[error("the skeleton cannot be written: {0}")]
    Skeleton(String),
}

/// Writes `clip` on `skeleton` as BVH text.
///
/// Joints are written depth first with children in index order; a skeleton whose index order is
/// already depth first (every reader here produces one) reads back with the same indices. Offsets
/// and position channels are divided by `skeleton.source_unit_m`, rotations are decomposed into
/// each joint's rotation channel order, in degrees. A rotation on a joint without rotation
/// channels, or a translation on a joint without position channels, cannot be stored and is lost.
pub fn write_bvh(
    skeleton: &Skeleton,
    clip: &Clip,
    options: &BvhWriteOptions,
) -> Result<String, WriteError> {
    if clip.num_joints != skeleton.len() {
        return Err(WriteError::JointCount {
            skeleton: skeleton.len(),
            clip: clip.num_joints,
        });
    }
    if skeleton.is_empty() {
        return Err(WriteError::Skeleton("it has no joints".into()));
    }
    skeleton
        .validate()
        .map_err(|e| WriteError::Skeleton(e.to_string()))?;
    let unit = skeleton.source_unit_m;
    let num = |out: &mut String, v: f64| match options.decimals {
        Some(d) => {
            let _ = write!(out, "{v:.*}", usize::from(d));
        }
        None => {
            let _ = write!(out, "{v}");
        }
    };
    let vec3 = |out: &mut String, v: DVec3| {
        for (k, x) in (v / unit).to_array().into_iter().enumerate() {
            if k > 0 {
                out.push(' ');
            }
            num(out, x);
        }
    };

    let mut children: Vec<Vec<usize>> = vec![Vec::new(); skeleton.len()];
    for (i, j) in skeleton.joints.iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }
    let mut out = String::new();
    out.push_str("HIERARCHY\n");
    // Depth-first order of the joints as written (the MOTION column order).
    let mut order = Vec::with_capacity(skeleton.len());
    // (joint, depth, closing) on an explicit stack.
    let mut stack: Vec<(usize, usize, bool)> = Vec::new();
    for root in (0..skeleton.len())
        .rev()
        .filter(|&i| skeleton.joints[i].parent.is_none())
    {
        stack.push((root, 0, false));
    }
    while let Some((j, depth, closing)) = stack.pop() {
        let indent = "\t".repeat(depth);
        if closing {
            out.push_str(&indent);
            out.push_str("}\n");
            continue;
        }
        order.push(j);
        let joint = &skeleton.joints[j];
        let keyword = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        let _ = writeln!(out, "{indent}{keyword} {}\n{indent}{{", joint.name);
        let _ = write!(out, "{indent}\tOFFSET ");
        vec3(&mut out, joint.offset);
        out.push('\n');
        let _ = write!(out, "{indent}\tCHANNELS {}", joint.channels.len());
        for ch in &joint.channels {
            out.push(' ');
            out.push_str(ch.name());
        }
        out.push('\n');
        if let Some(e) = joint.end_site {
            let _ = write!(out, "{indent}\tEnd Site\n{indent}\t{{\n{indent}\t\tOFFSET ");
            vec3(&mut out, e);
            let _ = writeln!(out, "\n{indent}\t}}");
        }
        stack.push((j, depth, true));
        for &c in children[j].iter().rev() {
            stack.push((c, depth + 1, false));
        }
    }

    let frames = clip.num_frames();
    let _ = write!(out, "MOTION\nFrames: {frames}\nFrame Time: ");
    num(&mut out, clip.frame_time_s);
    out.push('\n');
    // Per joint: the Euler order its rotation is decomposed in.
    let decomposition: Vec<EulerOrder> = skeleton
        .joints
        .iter()
        .map(|j| rotation_layout(&j.channels))
        .collect();
    let width = skeleton.channel_count();
    out.reserve(frames * width * 12);
    for f in 0..frames {
        let mut first = true;
        for &j in &order {
            let joint = &skeleton.joints[j];
            let euler = decomposition[j];
            let angles = euler.from_quat(clip.rotation(f, j));
            let t = clip.translation(f, j) / unit;
            let mut r = 0;
            for &ch in &joint.channels {
                let v = match ch {
                    Channel::Xposition => t.x,
                    Channel::Yposition => t.y,
                    Channel::Zposition => t.z,
                    _ => {
                        let a = angles[r.min(2)].to_degrees();
                        r += 1;
                        a
                    }
                };
                if !first {
                    out.push(' ');
                }
                first = false;
                num(&mut out, v);
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// The Euler order to decompose a joint's rotation in: its rotation channels in file order,
/// completed with the missing axes (whose angles are dropped).
fn rotation_layout(channels: &[Channel]) -> EulerOrder {
    let mut axes: Vec<Axis> = channels
        .iter()
        .filter(|c| !c.is_position())
        .map(|c| match c {
            Channel::Xrotation => Axis::X,
            Channel::Yrotation => Axis::Y,
            _ => Axis::Z,
        })
        .collect();
    for a in [Axis::X, Axis::Y, Axis::Z] {
        if !axes.contains(&a) {
            axes.push(a);
        }
    }
    EulerOrder::from_axes([axes[0], axes[1], axes[2]]).unwrap_or(EulerOrder::ZXY)
}

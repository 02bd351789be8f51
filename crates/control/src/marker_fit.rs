//! A skeleton that fits a subject's markers, for marker data without a skeleton of its own.
//!
//! The template is a plain humanoid (pelvis, chest, head, clavicles, arms, legs, feet; 1.75 m
//! at scale 1, T-pose, facing +Z with its left on +X, the frame the marker-set files use). Five
//! scale factors, one each for the trunk (with the head) and the four limbs, are fitted by least
//! squares: with the poses solved on calibration frames, each group's factor is the one that
//! best maps its landmarks, measured from the joint where the group starts, onto the markers,
//! `s = Σ (m − h)·(x − h) / Σ |x − h|²`; four rounds of solve-and-rescale.

use glam::DVec3;
use mocap::{Channel, Joint, MarkerData, Skeleton};

use crate::anatomy::Part;
use crate::character::CharacterParams;
use crate::marker_set::MarkerSet;
use crate::marker_solve::{MarkerSolver, SolveError, SolveOptions};

/// Scale groups of the template: trunk and head, left arm, right arm, left leg, right leg.
pub const GROUPS: usize = 5;

/// The scale group of a body part.
pub fn group_of(part: Part) -> usize {
    use crate::anatomy::Side::{Left, Right};
    match part {
        Part::Clavicle(Left) | Part::UpperArm(Left) | Part::Forearm(Left) | Part::Hand(Left) => 1,
        Part::Clavicle(Right)
        | Part::UpperArm(Right)
        | Part::Forearm(Right)
        | Part::Hand(Right) => 2,
        Part::Thigh(Left) | Part::Shin(Left) | Part::Foot(Left) => 3,
        Part::Thigh(Right) | Part::Shin(Right) | Part::Foot(Right) => 4,
        _ => 0,
    }
}

/// The template humanoid with each group's bone offsets multiplied by its factor
/// (`scales[group]`, see [`GROUPS`]).
pub fn template_skeleton(scales: [f64; GROUPS]) -> Skeleton {
    let [trunk, arm_l, arm_r, leg_l, leg_r] = scales;
    // (name, parent, offset at scale 1, group of the offset)
    let mut rows: Vec<(String, &str, [f64; 3], f64)> = vec![
        ("Hips".into(), "", [0.0, 0.95, 0.0], trunk),
        ("Spine".into(), "Hips", [0.0, 0.12, 0.0], trunk),
        ("Chest".into(), "Spine", [0.0, 0.12, 0.0], trunk),
        ("Neck".into(), "Chest", [0.0, 0.25, 0.0], trunk),
        ("Head".into(), "Neck", [0.0, 0.10, 0.0], trunk),
    ];
    for (side, sx, arm, leg) in [("Left", 1.0, arm_l, leg_l), ("Right", -1.0, arm_r, leg_r)] {
        let n = |s: &str| format!("{side}{s}");
        rows.push((n("UpLeg"), "Hips", [0.09 * sx, -0.07, 0.0], trunk));
        rows.push((n("Leg"), "", [0.0, -0.42, 0.0], leg));
        rows.push((n("Foot"), "", [0.0, -0.41, 0.0], leg));
        rows.push((n("Toe"), "", [0.0, -0.05, 0.13], leg));
        rows.push((n("Shoulder"), "Chest", [0.02 * sx, 0.19, 0.0], trunk));
        rows.push((n("Arm"), "", [0.15 * sx, 0.0, 0.0], arm));
        rows.push((n("ForeArm"), "", [0.28 * sx, 0.0, 0.0], arm));
        rows.push((n("Hand"), "", [0.25 * sx, 0.0, 0.0], arm));
    }
    let mut joints: Vec<Joint> = Vec::new();
    for (i, (name, parent, o, s)) in rows.iter().enumerate() {
        // Empty parent after the root: the previous row (limb chains are listed in order).
        let parent = if i == 0 {
            None
        } else if parent.is_empty() {
            Some(i - 1)
        } else {
            joints.iter().position(|j| j.name == *parent)
        };
        let mut channels = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
        if i == 0 {
            channels.splice(
                0..0,
                [Channel::Xposition, Channel::Yposition, Channel::Zposition],
            );
        }
        let end_site = match name.as_str() {
            "Head" => Some(DVec3::new(0.0, 0.18 * trunk, 0.0)),
            "LeftToe" => Some(DVec3::new(0.0, 0.0, 0.05 * leg_l)),
            "RightToe" => Some(DVec3::new(0.0, 0.0, 0.05 * leg_r)),
            "LeftHand" => Some(DVec3::new(0.08 * arm_l, 0.0, 0.0)),
            "RightHand" => Some(DVec3::new(-0.08 * arm_r, 0.0, 0.0)),
            _ => None,
        };
        joints.push(Joint {
            name: name.clone(),
            parent,
            offset: DVec3::from_array(*o) * *s,
            channels,
            end_site,
        });
    }
    Skeleton {
        joints,
        source_unit_m: 0.01,
    }
}

/// `count` frames spread evenly over the data (the first included).
pub fn spread_frames(data: &MarkerData, count: usize) -> Vec<usize> {
    let n = data.num_frames();
    let count = count.clamp(1, n.max(1));
    (0..count)
        .map(|i| i * n / count)
        .filter(|&f| f < n)
        .collect()
}

/// Fits the template's five group scales to `data` (see the module docs) and returns the
/// scaled skeleton and the marker set with its offsets scaled to match.
pub fn fit_template_skeleton(
    data: &MarkerData,
    set: &MarkerSet,
    params: &CharacterParams,
    frames: &[usize],
) -> Result<(Skeleton, MarkerSet, [f64; GROUPS]), SolveError> {
    let mut scales = [1.0; GROUPS];
    let h = 1.0 / data.frame_rate_hz;
    for _ in 0..4 {
        let skeleton = template_skeleton(scales);
        let scaled = scaled_set(set, scales);
        let mut solver =
            MarkerSolver::new(&skeleton, params, &scaled, data, SolveOptions::default())?;
        let mut num = [0.0; GROUPS];
        let mut den = [0.0; GROUPS];
        for &f in frames {
            let Some(frame) = data.frames.get(f) else {
                continue;
            };
            solver.initialise(frame);
            solver.solve_frame(frame, &[], h, 40);
            for l in 0..solver.landmarks.len() {
                let lm = &solver.landmarks[l];
                let Some(m) = frame[lm.marker] else {
                    continue;
                };
                let g = group_of(solver.character.plan.bodies[lm.body].part);
                let base = group_base(&solver, g);
                let x = solver.landmark_position(l);
                num[g] += (m - base).dot(x - base);
                den[g] += (x - base).length_squared();
            }
        }
        for g in 0..GROUPS {
            if den[g] > 0.0 {
                scales[g] = (scales[g] * num[g] / den[g]).clamp(0.5, 2.0);
            }
        }
    }
    Ok((template_skeleton(scales), scaled_set(set, scales), scales))
}

/// World position of the joint where group `g` starts (pelvis origin for the trunk, the
/// clavicle's joint for an arm, the hip for a leg).
fn group_base(solver: &MarkerSolver, g: usize) -> DVec3 {
    let ch = &solver.character;
    let first = (0..ch.body_count()).find(|&b| g != 0 && group_of(ch.plan.bodies[b].part) == g);
    let b = first.unwrap_or(0);
    solver.world().world_from_body(ch.body_id(b)).translation
}

/// The marker set with each offset multiplied by its body group's scale (see [`group_of`]).
pub fn scaled_set(set: &MarkerSet, scales: [f64; GROUPS]) -> MarkerSet {
    let mut out = set.clone();
    for m in &mut out.markers {
        m.offset *= scales[group_of(m.part)];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::{Overrides, Side, label_joints};

    #[test]
    fn template_is_labelled_as_a_humanoid() {
        let s = template_skeleton([1.0; GROUPS]);
        s.validate().expect("valid");
        let parts = label_joints(&s, &Overrides::default());
        let part = |n: &str| parts[s.find(n).expect(n)];
        assert_eq!(part("Hips"), Part::Pelvis);
        assert_eq!(part("Chest"), Part::Chest);
        assert_eq!(part("Head"), Part::Head);
        assert_eq!(part("LeftShoulder"), Part::Clavicle(Side::Left));
        assert_eq!(part("LeftArm"), Part::UpperArm(Side::Left));
        assert_eq!(part("RightForeArm"), Part::Forearm(Side::Right));
        assert_eq!(part("RightHand"), Part::Hand(Side::Right));
        assert_eq!(part("LeftUpLeg"), Part::Thigh(Side::Left));
        assert_eq!(part("RightFoot"), Part::Foot(Side::Right));
        // Height at scale 1: from the sole (toe joint level) to the top of the head.
        let rest = s.rest_positions();
        let top = rest[s.find("Head").expect("head")].y + 0.18;
        let sole = rest[s.find("LeftToe").expect("toe")].y;
        assert!((top - sole - 1.75).abs() < 0.1, "{}", top - sole);
    }
}

//! Skeletons for the unit tests of this crate, written as (name, parent name, offset) rows.

use glam::DVec3;
use mocap::{Channel, Joint, Skeleton};

/// A skeleton from rows in parents-first order (`""` names no parent), offsets in metres. Every
/// joint rotates (`Z X Y`); the first `translated` joints also have position channels.
pub fn from_rows(rows: &[(&str, &str, [f64; 3])], translated: usize) -> Skeleton {
    let mut joints: Vec<Joint> = Vec::new();
    for (i, &(name, parent, o)) in rows.iter().enumerate() {
        let parent = joints.iter().position(|j| j.name == parent);
        let mut channels = vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation];
        if i < translated {
            channels.splice(
                0..0,
                [Channel::Xposition, Channel::Yposition, Channel::Zposition],
            );
        }
        joints.push(Joint {
            name: name.into(),
            parent,
            offset: DVec3::from_array(o),
            channels,
            end_site: None,
        });
    }
    Skeleton {
        joints,
        source_unit_m: 1.0,
    }
}

/// Sets the end site of the joint called `name`.
pub fn with_end_site(mut s: Skeleton, name: &str, end: [f64; 3]) -> Skeleton {
    if let Some(j) = s.joints.iter_mut().find(|j| j.name == name) {
        j.end_site = Some(DVec3::from_array(end));
    }
    s
}

/// The project's idle clip (`assets/idle.bvh`).
pub fn idle_clip() -> mocap::Clip {
    let text = include_str!("../../../assets/idle.bvh");
    mocap::parse_bvh(text, &mocap::BvhOptions::default())
        .expect("idle.bvh parses")
        .clip
}

/// A tracking run of the shipped idle clip (`assets/idle.bvh`).
pub fn idle_run(options: crate::track::TrackOptions) -> crate::track::TrackRun {
    let text = include_str!("../../../assets/idle.bvh");
    let anim = mocap::parse_bvh(text, &mocap::BvhOptions::default()).expect("idle.bvh parses");
    crate::track::TrackRun::new(&anim.skeleton, &anim.clip, options).expect("idle builds")
}

/// The project's idle clip with the left thigh turned 20° forward and the knee bent 40° over
/// the frames `frames` (clamped to the clip), as a swing leg is.
pub fn idle_with_left_leg_bent(frames: std::ops::Range<usize>) -> mocap::Animation {
    let text = include_str!("../../../assets/idle.bvh");
    let mut anim = mocap::parse_bvh(text, &mocap::BvhOptions::default()).expect("parses");
    let (thigh, knee) = (
        anim.skeleton.find("LeftUpLeg").expect("a left thigh"),
        anim.skeleton.find("LeftLeg").expect("a left knee"),
    );
    let clip = &mut anim.clip;
    let n = clip.num_joints;
    for f in frames.start..frames.end.min(clip.num_frames()) {
        clip.rotations[f * n + thigh] *= glam::DQuat::from_rotation_x(-20f64.to_radians());
        clip.rotations[f * n + knee] *= glam::DQuat::from_rotation_x(40f64.to_radians());
    }
    anim
}

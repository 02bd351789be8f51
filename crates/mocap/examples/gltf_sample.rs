//! Writes a small synthetic skeleton and clip as `sample.gltf` and `sample.glb` into the folder
//! given as the first argument (default: the current folder), for checking with external tools
//! such as the Khronos glTF-Validator, three.js or Blender, and prints the FK position of the last
//! joint at t = 1 s to compare with what those tools show.
//!
//! `cargo run --release -p mocap --example gltf_sample -- target/gltf-sample`

use glam::{DQuat, DVec3};
use mocap::{Channel, Clip, Joint, Skeleton};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let joint = |name: &str, parent, offset| Joint {
        name: String::from(name),
        parent,
        offset,
        channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
        end_site: None,
    };
    let skeleton = Skeleton {
        joints: vec![
            joint("Hips", None, DVec3::new(0.0, 0.95, 0.0)),
            joint("Spine", Some(0), DVec3::new(0.0, 0.3, 0.0)),
            joint("Head", Some(1), DVec3::new(0.0, 0.35, 0.0)),
            joint("LeftArm", Some(1), DVec3::new(0.2, 0.25, 0.0)),
            joint("LeftHand", Some(3), DVec3::new(0.5, 0.0, 0.0)),
            joint("RightLeg", Some(0), DVec3::new(-0.1, -0.45, 0.0)),
            joint("RightFoot", Some(5), DVec3::new(0.0, -0.45, 0.05)),
        ],
        source_unit_m: 1.0,
    };
    let mut clip = Clip::rest(&skeleton, 121, 1.0 / 60.0);
    for f in 0..clip.num_frames() {
        let t = f as f64 / 60.0;
        let n = skeleton.len();
        clip.translations[f * n] = DVec3::new(t, 0.95 + 0.02 * (8.0 * t).sin(), 0.0);
        for j in 0..n {
            let axis = DVec3::new(0.3, 1.0 - 0.2 * j as f64, 0.5).normalize();
            clip.rotations[f * n + j] =
                DQuat::from_axis_angle(axis, 0.8 * (3.0 * t + j as f64).sin());
        }
    }
    mocap::gltf::save(dir.join("sample.gltf"), &skeleton, &clip)?;
    mocap::gltf::save(dir.join("sample.glb"), &skeleton, &clip)?;
    let p = clip.world_positions(&skeleton, 60);
    let last = skeleton.len() - 1;
    println!(
        "wrote {}/sample.gltf and sample.glb; {} at t = 1 s: {:.6} {:.6} {:.6}",
        dir.display(),
        skeleton.joints[last].name,
        p[last].x,
        p[last].y,
        p[last].z
    );
    Ok(())
}

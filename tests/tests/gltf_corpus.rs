//! glTF over the corpus: Khronos' SimpleSkin (2 joints, 12 LINEAR rotation keys, 0–5.5 s).

use glam::{DQuat, DVec3};
use mocap::gltf::{ReadOptions, load, load_with, to_glb};

#[test]
fn simple_skin_loads_with_its_keys_and_forward_kinematics() {
    let Some(corpus) = puppetry_tests::corpus_or_skip("simple_skin_loads") else {
        return;
    };
    let path = corpus.join("gltf/SimpleSkin.gltf");
    let anim = load_with(&path, &ReadOptions::default()).expect("SimpleSkin.gltf loads");

    assert_eq!(anim.skeleton.len(), 2);
    assert_eq!(
        anim.nodes,
        [1, 2],
        "skin joints are nodes 1 and 2, parent first"
    );
    assert_eq!(anim.skeleton.joints[1].parent, Some(0));
    let keys: Vec<f64> = (0..12).map(|k| 0.5 * k as f64).collect();
    assert_eq!(anim.key_times_s, keys);
    // Uniform keys: the clip is sampled at the key rate, one frame per key.
    assert_eq!(anim.clip.frame_time_s, 0.5);
    assert_eq!(anim.clip.num_frames(), 12);
    assert_eq!(anim.clip.duration_s(), 5.5);

    // Hand-computed: node 1 sits at (0, 1, 0) and node 2 at its parent's origin; at t = 1 s
    // (key 2, rotation (0, 0, 0.707, 0.707)) node 2 is turned 90° about Z, so its +Y axis points
    // along world −X, and a point 1 m along it is at (−1, 1, 0).
    let mut positions = Vec::new();
    let mut orientations = Vec::new();
    for (frame, degrees) in [
        (0, 0.0),
        (1, 45.0),
        (2, 90.0),
        (5, 0.0),
        (8, -90.0),
        (11, 0.0),
    ] {
        anim.clip
            .world_pose_into(&anim.skeleton, frame, &mut positions, &mut orientations);
        assert!((positions[0] - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-9);
        assert!((positions[1] - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-9);
        let expected = DQuat::from_rotation_z(f64::to_radians(degrees));
        assert!(
            orientations[1].angle_between(expected) < 1e-3,
            "frame {frame}"
        );
    }
    anim.clip
        .world_pose_into(&anim.skeleton, 2, &mut positions, &mut orientations);
    let tip = positions[1] + orientations[1] * DVec3::Y;
    assert!((tip - DVec3::new(-1.0, 1.0, 0.0)).length() < 1e-6, "{tip}");

    // `load` gives the same skeleton and clip, and a write → read cycle keeps the motion.
    let (skeleton, clip) = load(&path).expect("loads");
    assert_eq!(skeleton, anim.skeleton);
    let glb = to_glb(&skeleton, &clip).expect("writes");
    let back = mocap::gltf::read(&glb, &ReadOptions::default()).expect("reads back");
    for f in 0..clip.num_frames() {
        let (a, b) = (
            clip.world_positions(&skeleton, f),
            back.clip.world_positions(&back.skeleton, f),
        );
        for (p, q) in a.iter().zip(&b) {
            assert!((*p - *q).length() < 1e-6);
        }
    }
}

#[test]
fn simple_skin_resamples_at_a_chosen_rate() {
    let Some(corpus) = puppetry_tests::corpus_or_skip("simple_skin_resamples") else {
        return;
    };
    let options = ReadOptions {
        frame_rate_hz: Some(30.0),
        ..ReadOptions::default()
    };
    let anim = load_with(corpus.join("gltf/SimpleSkin.gltf"), &options).expect("loads");
    assert_eq!(anim.clip.num_frames(), 166); // 5.5 s at 30 Hz, both ends included
    // Frame 24 is t = 0.8 s, 60 % of the way from key 1 (45°) to key 2 (90°): LINEAR slerp
    // gives 72° about Z.
    let mut p = Vec::new();
    let mut o = Vec::new();
    anim.clip
        .world_pose_into(&anim.skeleton, 24, &mut p, &mut o);
    let angle = o[1].angle_between(DQuat::from_rotation_z(72f64.to_radians()));
    assert!(angle < 1e-3, "{angle}");
}

#[test]
fn a_missing_file_is_named_in_the_error() {
    let err = load("/nonexistent/dir/walk.glb").unwrap_err();
    assert!(err.to_string().contains("walk.glb"), "{err}");
}

//! glTF skinned meshes: Khronos' SimpleSkin from the corpus skinned on the CPU against hand
//! computations, and the writer's bone mesh (LINES) reported as skipped.

use glam::{Mat4, Vec3};
use mocap::gltf::{ReadOptions, load_with, read, to_glb};
use mocap::{Channel, Clip, Joint, Skeleton};

/// Skinned positions against hand values, metres (the file's rotations are f32 and rounded).
const SKIN_M: f32 = 1e-5;

/// The corpus folder from `PUPPETRY_CORPUS`, or `None` with a message saying `test` is skipped.
fn corpus_or_skip(test: &str) -> Option<std::path::PathBuf> {
    let dir = std::env::var_os("PUPPETRY_CORPUS").map(std::path::PathBuf::from);
    if dir.is_none() {
        eprintln!("{test}: PUPPETRY_CORPUS is not set; skipping");
    }
    dir
}

fn skinned_at(anim: &mocap::gltf::GltfAnimation, frame: usize) -> Vec<[f32; 3]> {
    let mut world: Vec<Mat4> = Vec::new();
    anim.clip
        .world_matrices_into(&anim.skeleton, frame, &mut world);
    let mut out = Vec::new();
    if let Some(mesh) = &anim.mesh {
        mesh.skin(&world, &mut out);
    }
    out
}

#[test]
fn simple_skin_mesh_bends_about_the_second_joint() {
    let Some(corpus) = corpus_or_skip("simple_skin_mesh_bends_about_the_second_joint") else {
        return;
    };
    let anim = load_with(corpus.join("gltf/SimpleSkin.gltf"), &ReadOptions::default())
        .expect("SimpleSkin.gltf loads");
    let mesh = anim.mesh.as_ref().expect("SimpleSkin has a skinned mesh");
    assert_eq!(mesh.vertex_count(), 10);
    assert_eq!(mesh.triangle_count(), 8);
    assert_eq!(mesh.inverse_bind.len(), 2);
    assert_eq!(mesh.normals.len(), 10);
    assert!(anim.skipped_primitives.is_empty());
    // A strip of five rows, x = ±0.5, y = 0, 0.5, … 2, weighted 1, ¾, ½, ¼, 0 to joint 0.
    for (v, (p, (j, w))) in mesh
        .positions
        .iter()
        .zip(mesh.joints.iter().zip(&mesh.weights))
        .enumerate()
    {
        let row = (v / 2) as f32;
        let x = if v % 2 == 0 { -0.5 } else { 0.5 };
        assert_eq!(*p, [x, 0.5 * row, 0.0], "vertex {v}");
        assert_eq!(j[..2], [0, 1], "vertex {v}");
        assert_eq!(*w, [1.0 - 0.25 * row, 0.25 * row, 0.0, 0.0], "vertex {v}");
    }
    // No NORMAL attribute: computed, and the strip faces +Z.
    for n in &mesh.normals {
        assert_eq!(*n, [0.0, 0.0, 1.0]);
    }

    // Frame 0 (t = 0, no rotation) is the bind pose: both joints stand at (0, 1, 0), where
    // their inverse bind matrices T(0, −1, 0) put them, so skinning gives the bind positions.
    let rest = skinned_at(&anim, 0);
    assert_eq!(rest.len(), 10);
    for (v, (s, p)) in rest.iter().zip(&mesh.positions).enumerate() {
        assert!(
            (Vec3::from(*s) - Vec3::from(*p)).length() < SKIN_M,
            "vertex {v}: {s:?}"
        );
    }

    // Frame 2 (t = 1 s): joint 1 is turned 90° about Z about its position (0, 1, 0), taking
    // (x, y) to (1 − y, 1 + x); joint 0 has not moved. So the top row (−0.5, 2) and (0.5, 2),
    // weighted to joint 1 alone, goes to (−1, 0.5) and (−1, 1.5), and a vertex with weights
    // (w0, w1) goes to w0 (x, y) + w1 (1 − y, 1 + x).
    let bent = skinned_at(&anim, 2);
    assert!((Vec3::from(bent[8]) - Vec3::new(-1.0, 0.5, 0.0)).length() < SKIN_M);
    assert!((Vec3::from(bent[9]) - Vec3::new(-1.0, 1.5, 0.0)).length() < SKIN_M);
    for (v, (s, p)) in bent.iter().zip(&mesh.positions).enumerate() {
        let [w0, w1, ..] = mesh.weights[v];
        let [x, y, _] = *p;
        let expected = w0 * Vec3::new(x, y, 0.0) + w1 * Vec3::new(1.0 - y, 1.0 + x, 0.0);
        assert!(
            (Vec3::from(*s) - expected).length() < SKIN_M,
            "vertex {v}: {s:?} vs {expected}"
        );
    }
}

#[test]
fn the_writers_bone_mesh_is_lines_and_is_skipped() {
    let joint = |name: &str, parent, offset| Joint {
        name: name.into(),
        parent,
        offset,
        channels: vec![Channel::Zrotation, Channel::Xrotation, Channel::Yrotation],
        end_site: None,
    };
    let skeleton = Skeleton {
        joints: vec![
            joint("root", None, glam::DVec3::ZERO),
            joint("tip", Some(0), glam::DVec3::Y),
        ],
        source_unit_m: 1.0,
    };
    let clip = Clip::rest(&skeleton, 2, 0.5);
    let glb = to_glb(&skeleton, &clip).expect("writes");
    let anim = read(&glb, &ReadOptions::default()).expect("reads back");
    assert_eq!(anim.mesh, None);
    assert_eq!(
        anim.skipped_primitives,
        ["meshes[0].primitives[0]: mode 1 (LINES) is not TRIANGLES (4); skipped"]
    );
}

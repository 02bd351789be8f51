//! The 3D view rendered offscreen with wgpu (lavapipe in CI) against a committed reference
//! image (issue 8): the default character standing at t = 0, and a translucent copy of it
//! 0.6 m to its side as the ghost layer.
//!
//! Tolerance: lavapipe's rasterisation and filtering may change in their last bits between
//! Mesa releases, and shadow-map edges move by a texel, so the picture may differ by a few
//! levels everywhere and more on a few edge pixels: the mean absolute difference per channel
//! must stay under [`MEAN_TOLERANCE`] levels, and at most [`OUTLIER_SHARE`] of the pixels may
//! differ by more than [`OUTLIER_LEVELS`] in some channel. A changed renderer, camera or
//! character fails it; to accept a deliberate change, run the test with
//! `PUPPETRY_BLESS=1` and commit the new `tests/it/reference/view.png`.

use puppetry_viewer::Camera;
use puppetry_viewer::render::{Scene3d, headless_device, render_offscreen};

/// Mean absolute difference per channel allowed, levels of 255.
const MEAN_TOLERANCE: f64 = 2.0;
/// A pixel differing by more than this in a channel is an outlier, levels.
const OUTLIER_LEVELS: u8 = 48;
/// Share of outlier pixels allowed.
const OUTLIER_SHARE: f64 = 0.01;
/// Size of the rendered view, pixels.
const SIZE: [u32; 2] = [240, 160];

fn reference_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/reference/view.png")
}

/// The frame: the default scene at t = 0 seen by the default camera aimed at its centre of
/// mass, and the ghost beside it.
fn scene() -> (Scene3d, Camera) {
    let run = puppetry_viewer::default_scene().expect("the idle clip loads");
    let camera = Camera {
        target: run.character.bodies().com(&run.world) * glam::DVec3::new(1.0, 0.0, 1.0)
            + glam::DVec3::Y * 0.9,
        ..Camera::default()
    };
    let mut scene = Scene3d::new(&camera, SIZE[0] as f32 / SIZE[1] as f32);
    scene.add_world(&run.world, None);
    let mut ghost = run.world.clone();
    let root = run.world.model().body(run.character.body_id(0)).q_offset;
    ghost.state_mut().q[root] += 0.6;
    ghost.update_kinematics();
    let first = run.character.first_body.0 as usize;
    scene.add_ghost(&ghost, first..first + run.character.body_count());
    (scene, camera)
}

#[test]
fn the_offscreen_view_matches_the_reference_image() {
    let Some((device, queue)) = headless_device() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI installs lavapipe: a wgpu adapter must be there"
        );
        eprintln!("skipped: no wgpu adapter on this machine");
        return;
    };
    let (scene, camera) = scene();
    let pixels = render_offscreen(&device, &queue, &scene, SIZE).expect("rendered");
    let [w, h] = SIZE;
    let image = image::RgbaImage::from_raw(w, h, pixels).expect("the size");

    // The character is drawn where its projected bounding box is: bright, warm pixels.
    let rect = eframe::egui::Rect::from_min_size(
        eframe::egui::pos2(0.0, 0.0),
        eframe::egui::vec2(w as f32, h as f32),
    );
    let run = puppetry_viewer::default_scene().expect("loads");
    let (mut lo, mut hi) = (
        eframe::egui::pos2(f32::MAX, f32::MAX),
        eframe::egui::pos2(0.0, 0.0),
    );
    for b in 0..run.character.body_count() {
        let p = run
            .world
            .world_from_body(run.character.body_id(b))
            .translation;
        let (s, _) = camera.project(p, rect).expect("in front");
        lo = lo.min(s);
        hi = hi.max(s);
    }
    let (mut inside, mut outside) = (0, 0);
    for (x, y, p) in image.enumerate_pixels() {
        let [r, g, b, _] = p.0;
        if r > 110 && r > g + 20 && g > b + 10 {
            let at = eframe::egui::pos2(x as f32, y as f32);
            if eframe::egui::Rect::from_min_max(lo, hi)
                .expand(12.0)
                .contains(at)
            {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(inside > 300, "character pixels in its box: {inside}");
    assert!(
        outside < inside / 20,
        "character-coloured pixels elsewhere: {outside}"
    );

    let path = reference_path();
    if std::env::var_os("PUPPETRY_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("folder");
        image.save(&path).expect("written");
        eprintln!("wrote {}", path.display());
        return;
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (run with PUPPETRY_BLESS=1 to write it)",
                path.display()
            )
        })
        .to_rgba8();
    assert_eq!(reference.dimensions(), image.dimensions());
    let (mut sum, mut outliers) = (0u64, 0u64);
    for (a, b) in image.pixels().zip(reference.pixels()) {
        let d: Vec<u8> = (0..3).map(|c| a.0[c].abs_diff(b.0[c])).collect();
        sum += d.iter().map(|&x| u64::from(x)).sum::<u64>();
        if d.iter().any(|&x| x > OUTLIER_LEVELS) {
            outliers += 1;
        }
    }
    let n = f64::from(w * h);
    let mean = sum as f64 / (3.0 * n);
    let share = outliers as f64 / n;
    assert!(
        mean <= MEAN_TOLERANCE && share <= OUTLIER_SHARE,
        "differs from {}: mean {mean:.2} levels, {:.2} % outliers (rerun with PUPPETRY_BLESS=1 \
         to accept a deliberate change)",
        path.display(),
        100.0 * share
    );
}

/// Whether `p` lies in the screen triangle `t` (either winding).
fn in_triangle(p: glam::Vec2, t: [glam::Vec2; 3]) -> bool {
    let side = |a: glam::Vec2, b: glam::Vec2| (b - a).perp_dot(p - a);
    let s = [side(t[0], t[1]), side(t[1], t[2]), side(t[2], t[0])];
    s.iter().all(|&x| x >= 0.0) || s.iter().all(|&x| x <= 0.0)
}

#[test]
fn the_gpu_skins_the_gltf_mesh_where_the_cpu_reference_puts_it() {
    // SimpleSkin bent by its animation at t = 1 s (frame 2: the second joint turned 90°):
    // the GPU's linear blend skinning must cover the triangles that mocap's CPU reference
    // (`SkinnedMesh::skin`) computes, and nothing else.
    let Some(corpus) = puppetry_tests::corpus_or_skip("gpu skinning") else {
        return;
    };
    let Some((device, queue)) = headless_device() else {
        assert!(std::env::var_os("CI").is_none(), "CI installs lavapipe");
        eprintln!("skipped: no wgpu adapter on this machine");
        return;
    };
    let path = corpus.join("gltf/SimpleSkin.gltf");
    let anim = mocap::gltf::load_with(&path, &mocap::gltf::ReadOptions::default())
        .expect("SimpleSkin loads");
    let mesh = anim.mesh.expect("a skinned mesh");
    let mut joint_world = Vec::new();
    anim.clip
        .world_matrices_into(&anim.skeleton, 2, &mut joint_world);
    let mut matrices = Vec::new();
    mesh.skin_matrices(&joint_world, &mut matrices);
    let mut skinned = Vec::new();
    mesh.skin(&joint_world, &mut skinned);
    let camera = Camera {
        target: glam::DVec3::new(-0.3, 1.0, 0.0),
        yaw: 0.0,
        pitch: 0.0,
        distance: 4.0,
        ..Camera::default()
    };
    let mut scene = Scene3d::new(&camera, SIZE[0] as f32 / SIZE[1] as f32);
    scene.skin = Some(puppetry_viewer::render::SkinDraw {
        mesh: std::sync::Arc::new(mesh.clone()),
        matrices,
        color: glam::Vec4::new(0.9, 0.1, 0.1, 1.0),
    });
    let pixels = render_offscreen(&device, &queue, &scene, SIZE).expect("rendered");
    let [w, h] = SIZE;
    let rect = eframe::egui::Rect::from_min_size(
        eframe::egui::pos2(0.0, 0.0),
        eframe::egui::vec2(w as f32, h as f32),
    );
    let screen: Vec<glam::Vec2> = skinned
        .iter()
        .map(|p| {
            let (s, _) = camera
                .project(glam::Vec3::from(*p).as_dvec3(), rect)
                .expect("in front");
            glam::Vec2::new(s.x, s.y)
        })
        .collect();
    let triangles: Vec<[glam::Vec2; 3]> = mesh
        .indices
        .chunks(3)
        .map(|t| [0, 1, 2].map(|k| screen[t[k] as usize]))
        .collect();
    let (mut red_in, mut red_out, mut covered) = (0u32, 0u32, 0u32);
    for y in 0..h {
        for x in 0..w {
            let i = 4 * (y * w + x) as usize;
            let [r, g, b] = [pixels[i], pixels[i + 1], pixels[i + 2]];
            let red = r > 80 && r > 2 * g.max(b);
            let centre = glam::Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let inside = triangles.iter().any(|&t| in_triangle(centre, t));
            match (red, inside) {
                (true, true) => red_in += 1,
                (true, false) => red_out += 1,
                _ => {}
            }
            covered += u32::from(inside);
        }
    }
    assert!(covered > 500, "the bent strip covers {covered} pixels");
    assert!(
        f64::from(red_in) > 0.9 * f64::from(covered),
        "{red_in} of {covered} pixels of the CPU-skinned triangles drawn"
    );
    // Anti-aliased edges may spill a pixel out.
    assert!(
        f64::from(red_out) < 0.1 * f64::from(covered),
        "{red_out} mesh pixels outside the CPU-skinned triangles"
    );
}

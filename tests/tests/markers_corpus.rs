//! Optical markers to skeletal motion (issue 11): the corpus C3D files load, a synthetic round
//! trip solves back to its source, the C3D files solve, and retargeting keeps the feet planted.

use std::path::Path;

use control::anatomy::Overrides;
use control::marker_fit::{fit_template_skeleton, spread_frames};
use control::marker_set::MarkerSet;
use control::marker_solve::{MarkerSolver, Solution, SolveOptions, solver_character_params};
use control::{Character, CharacterParams};
use glam::DVec3;
use mocap::MarkerData;
use sim_core::World;

/// Synthetic round trip bounds (issue 11 acceptance).
const ROUND_TRIP_RMS_DEG: f64 = 3.0;
const ROUND_TRIP_MEAN_M: f64 = 0.01;
/// Corpus C3D solve bound on the mean marker error, m (issue 11 acceptance).
const CORPUS_MEAN_M: f64 = 0.02;
/// A joint flip shows as a jump of a large fraction of a turn between two frames; real motion
/// at 120-175 Hz turns a joint by a few degrees a frame (a 720°/s twist is 6° at 120 Hz).
const MAX_STEP_DEG: f64 = 30.0;

/// Deterministic xorshift64* with Box-Muller normals, so the test data is the same every run.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

fn cmu_params() -> CharacterParams {
    let text =
        std::fs::read_to_string(puppetry_tests::assets_dir().join("markersets/cmu-asf.parts"))
            .expect("assets/markersets/cmu-asf.parts");
    let mut p = solver_character_params();
    p.overrides = Overrides::parse(&text).expect("parts file parses");
    p
}

/// RMS over frames and bodies (root orientation included) of the angle between solved and
/// source body rotations, degrees.
fn rotation_rms_deg(ch: &Character, clip: &mocap::Clip, solution: &Solution) -> f64 {
    let mut pose = control::joint_map::BodyPose::identity(ch.body_count());
    let (mut sum, mut n) = (0.0, 0usize);
    for (f, solved) in solution.poses.iter().enumerate() {
        ch.map.to_bodies(
            clip.frame_rotations(f),
            clip.frame_translations(f),
            &mut pose,
        );
        let mut add = |a: f64| {
            sum += a * a;
            n += 1;
        };
        add(pose.root_rotation.angle_between(solved.root_rotation));
        for b in 1..ch.body_count() {
            add(pose.rotations[b].angle_between(solved.rotations[b]));
        }
    }
    if std::env::var_os("MARKERS_DEBUG").is_some() {
        for b in 1..ch.body_count() {
            let mut s2 = 0.0;
            for (f, solved) in solution.poses.iter().enumerate() {
                ch.map.to_bodies(
                    clip.frame_rotations(f),
                    clip.frame_translations(f),
                    &mut pose,
                );
                s2 += pose.rotations[b].angle_between(solved.rotations[b]).powi(2);
            }
            eprintln!(
                "  {} {:.2}°",
                ch.plan.bodies[b].name,
                (s2 / solution.poses.len() as f64).sqrt().to_degrees()
            );
        }
        let mut line = String::new();
        for (f, solved) in solution.poses.iter().enumerate().step_by(20) {
            ch.map.to_bodies(
                clip.frame_rotations(f),
                clip.frame_translations(f),
                &mut pose,
            );
            let (w, wb) = (1..ch.body_count())
                .map(|b| (pose.rotations[b].angle_between(solved.rotations[b]), b))
                .fold((0.0, 0), |a, x| if x.0 > a.0 { x } else { a });
            line.push_str(&format!(
                "{:.0}{} ",
                w.to_degrees(),
                if w.to_degrees() > 10.0 {
                    ch.plan.bodies[wb].name.clone()
                } else {
                    String::new()
                }
            ));
        }
        eprintln!("worst per 20 frames: {line}");
    }
    (sum / n as f64).sqrt().to_degrees()
}

#[test]
fn corpus_c3d_files_load_with_their_readme_counts() {
    let Some(dir) =
        puppetry_tests::corpus_or_skip("corpus_c3d_files_load_with_their_readme_counts")
    else {
        return;
    };
    // (file, markers, frames, rate) from shared/mocap/README.md.
    for (name, markers, frames, rate) in [
        ("85_02.c3d", 41, 810, 120.0),
        ("03_rolling.c3d", 68, 2305, 175.0),
    ] {
        let d = mocap::load_markers(&dir.join("c3d").join(name)).expect(name);
        assert_eq!(
            (d.num_markers(), d.num_frames(), d.frame_rate_hz),
            (markers, frames, rate),
            "{name}"
        );
        // Metres, Y up: the markers span a standing or lying person above the floor.
        let ys: Vec<f64> = d.frames.iter().flatten().flatten().map(|p| p.y).collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{name}: {markers} markers, {frames} frames, {rate} Hz, {} gaps, y {lo:.3}..{hi:.3} m",
            d.gap_count()
        );
        assert!(
            lo > -0.05 && hi < 2.5 && hi - lo > 0.4,
            "{name}: y {lo}..{hi}"
        );
    }
}

#[test]
fn truncated_corpus_c3d_is_an_error_never_a_panic() {
    let Some(dir) =
        puppetry_tests::corpus_or_skip("truncated_corpus_c3d_is_an_error_never_a_panic")
    else {
        return;
    };
    let bytes = std::fs::read(dir.join("c3d/85_02.c3d")).expect("85_02.c3d");
    // Every byte of the header and parameter section, then every 997th byte of the data.
    let cuts = (0..9216).chain((9216..bytes.len()).step_by(997));
    for len in cuts {
        let r = mocap::markers::parse_c3d(&bytes[..len]);
        assert!(r.is_err(), "a file cut at {len} bytes parsed");
    }
}

/// Virtual CMU markers on a character posed by FK of `clip` (frames `range`), with Gaussian
/// noise of `noise_m` per axis and a fraction `drop` of samples missing.
fn virtual_markers(
    skeleton: &mocap::Skeleton,
    clip: &mocap::Clip,
    params: &CharacterParams,
    set: &MarkerSet,
    frames: usize,
    noise_m: f64,
    drop: f64,
    rng: &mut Rng,
) -> MarkerData {
    let (model, ch) = Character::standalone(skeleton, params).expect("character");
    let mut world = World::new(model);
    let bodies: Vec<usize> = set
        .markers
        .iter()
        .map(|m| ch.body_with_part(m.part).expect("every part has a body"))
        .collect();
    let mut out = Vec::with_capacity(frames);
    for f in 0..frames {
        ch.set_frame(
            &mut world,
            clip.frame_rotations(f),
            clip.frame_translations(f),
        );
        let row = set
            .markers
            .iter()
            .zip(&bodies)
            .map(|(m, &b)| {
                let x = world.world_from_body(ch.body_id(b)) * m.offset;
                let noisy = x + DVec3::new(rng.normal(), rng.normal(), rng.normal()) * noise_m;
                (rng.uniform() >= drop).then_some(noisy)
            })
            .collect();
        out.push(row);
    }
    MarkerData {
        names: set.markers.iter().map(|m| m.name.clone()).collect(),
        frame_rate_hz: 1.0 / clip.frame_time_s,
        source_unit_m: 1.0,
        frames: out,
    }
}

#[test]
fn synthetic_markers_of_a_cmu_clip_solve_back_to_its_joint_angles() {
    let Some(anim) = puppetry_tests::corpus_clip(
        "synthetic_markers_of_a_cmu_clip_solve_back",
        "cmu-asf-amc/05_02.amc",
    ) else {
        return;
    };
    let params = cmu_params();
    let set = MarkerSet::cmu();
    let frames = anim.clip.num_frames().min(1200);
    let mut rng = Rng(0x5eed_0011);
    let data = virtual_markers(
        &anim.skeleton,
        &anim.clip,
        &params,
        &set,
        frames,
        0.002,
        0.05,
        &mut rng,
    );
    let gaps = data.gap_count();
    let o = SolveOptions::default();
    let mut solver = MarkerSolver::new(&anim.skeleton, &params, &set, &data, o).expect("solver");
    let t = std::time::Instant::now();
    let solution = solver.solve(&data).expect("solves");
    let secs = t.elapsed().as_secs_f64();
    let rms = rotation_rms_deg(&solver.character, &anim.clip, &solution);
    let r = &solution.report;
    eprintln!(
        "synthetic 05_02 ({} frames, {} markers, 2 mm noise, {gaps} gaps = {:.1} %): joint RMS {rms:.2}°, mean marker error {:.2} mm, max {:.2} mm, max joint step {:.1}°, {:.0} frames/s",
        r.frames,
        r.markers,
        100.0 * gaps as f64 / (frames * set.markers.len()) as f64,
        1000.0 * r.mean_marker_error_m,
        1000.0 * r.max_marker_error_m,
        r.max_joint_step_deg,
        r.frames as f64 / secs
    );
    assert_eq!(r.gaps_filled, gaps);
    // The output clip, written as BVH and read back, carries the solved poses.
    let text = mocap::write_bvh(
        &anim.skeleton,
        &solution.clip,
        &mocap::BvhWriteOptions::default(),
    )
    .expect("writes");
    let back = mocap::parse_bvh(&text, &mocap::BvhOptions::default()).expect("reads back");
    let ch = &solver.character;
    let mut pose = control::joint_map::BodyPose::identity(ch.body_count());
    let mut worst = 0.0f64;
    for (f, solved) in solution.poses.iter().enumerate() {
        ch.map.to_bodies(
            back.clip.frame_rotations(f),
            back.clip.frame_translations(f),
            &mut pose,
        );
        worst = worst.max(pose.root_rotation.angle_between(solved.root_rotation));
        worst = worst.max((pose.root_position - solved.root_position).length());
        for b in 1..ch.body_count() {
            worst = worst.max(pose.rotations[b].angle_between(solved.rotations[b]));
        }
    }
    assert!(
        worst < 1e-6,
        "BVH out differs from the solve by {worst} (rad or m)"
    );
    assert!(rms <= ROUND_TRIP_RMS_DEG, "joint RMS {rms}°");
    assert!(r.mean_marker_error_m <= ROUND_TRIP_MEAN_M, "{r:?}");
}

/// Fits the template skeleton to a corpus C3D file, calibrates, solves.
fn solve_corpus(path: &Path, set: &MarkerSet, options: SolveOptions) -> (MarkerSolver, Solution) {
    let data = mocap::load_markers(path).expect("loads");
    let params = solver_character_params();
    let frames = spread_frames(&data, 8);
    let (skeleton, scaled, scales) =
        fit_template_skeleton(&data, set, &params, &frames).expect("fits");
    let mut solver =
        MarkerSolver::new(&skeleton, &params, &scaled, &data, options).expect("solver");
    solver.calibrate(&data, &frames);
    let t = std::time::Instant::now();
    let solution = solver.solve(&data).expect("solves");
    let r = &solution.report;
    eprintln!(
        "{}: scales {scales:.3?}; {} frames, {} markers, {} gaps filled: mean marker error {:.2} mm, max {:.1} mm, max joint step {:.1}°, {:.0} frames/s",
        path.file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default(),
        r.frames,
        r.markers,
        r.gaps_filled,
        1000.0 * r.mean_marker_error_m,
        1000.0 * r.max_marker_error_m,
        r.max_joint_step_deg,
        r.frames as f64 / t.elapsed().as_secs_f64()
    );
    if std::env::var_os("MARKERS_DEBUG").is_some() {
        let mut worst = (0.0, 0, 0);
        for (f, row) in solution.landmarks.iter().enumerate() {
            for (l, x) in row.iter().enumerate() {
                if let Some(m) = data.frames[f][solver.landmarks[l].marker] {
                    let e = (m - *x).length();
                    if e > worst.0 {
                        worst = (e, f, l);
                    }
                }
            }
        }
        let big = solution
            .landmarks
            .iter()
            .enumerate()
            .flat_map(|(f, row)| row.iter().enumerate().map(move |(l, x)| (f, l, *x)))
            .filter(|&(f, l, x)| {
                data.frames[f][solver.landmarks[l].marker].is_some_and(|m| (m - x).length() > 0.05)
            })
            .count();
        eprintln!(
            "worst marker error {:.1} mm: {} at frame {}; {big} samples over 5 cm",
            1000.0 * worst.0,
            solver.landmarks[worst.2].name,
            worst.1
        );
        let name = &solver.landmarks[worst.2].name;
        let m = data.find(name).expect("marker");
        for f in worst.1.saturating_sub(6)..(worst.1 + 6).min(data.num_frames()) {
            let near: Vec<String> = solver
                .landmarks
                .iter()
                .filter(|o| o.body == solver.landmarks[worst.2].body && &o.name != name)
                .map(|o| match (data.frames[f][m], data.frames[f][o.marker]) {
                    (Some(a), Some(b)) => format!("{}:{:.0}mm", o.name, 1000.0 * (a - b).length()),
                    _ => format!("{}:gap", o.name),
                })
                .collect();
            eprintln!("  f{f} {name} to {near:?}");
        }
        let (at, body) = solution.report.max_joint_step_at;
        let ch = &solver.character;
        eprintln!(
            "worst step at frame {at}, body {}",
            ch.plan.bodies[body].name
        );
        for f in at.saturating_sub(4)..(at + 3).min(solution.poses.len()) {
            let mut line = format!("f{f}:");
            for b in 0..ch.body_count() {
                let present = solver
                    .landmarks
                    .iter()
                    .filter(|l| l.body == b && data.frames[f][l.marker].is_some())
                    .count();
                let total = solver.landmarks.iter().filter(|l| l.body == b).count();
                let step = if f > 0 {
                    solution.poses[f - 1].rotations[b]
                        .angle_between(solution.poses[f].rotations[b])
                        .to_degrees()
                } else {
                    0.0
                };
                line.push_str(&format!(
                    " {}:{present}/{total}:{step:.0}",
                    ch.plan.bodies[b].name
                ));
            }
            eprintln!("{line}");
        }
    }
    (solver, solution)
}

#[test]
fn cmu_c3d_solves_within_two_centimetres_without_flips() {
    let Some(dir) = puppetry_tests::corpus_or_skip("cmu_c3d_solves") else {
        return;
    };
    let (_, s) = solve_corpus(
        &dir.join("c3d/85_02.c3d"),
        &MarkerSet::cmu(),
        SolveOptions::default(),
    );
    assert!(
        s.report.mean_marker_error_m <= CORPUS_MEAN_M,
        "{:?}",
        s.report
    );
    assert!(s.report.max_joint_step_deg < MAX_STEP_DEG, "{:?}", s.report);
}

#[test]
fn numediart_c3d_solves_within_two_centimetres_without_flips() {
    let Some(dir) = puppetry_tests::corpus_or_skip("numediart_c3d_solves") else {
        return;
    };
    let text =
        std::fs::read_to_string(puppetry_tests::assets_dir().join("markersets/numediart.txt"))
            .expect("assets/markersets/numediart.txt");
    let set = MarkerSet::parse(&text).expect("numediart set parses");
    let o = SolveOptions::default();
    let (_, s) = solve_corpus(&dir.join("c3d/03_rolling.c3d"), &set, o);
    assert!(
        s.report.mean_marker_error_m <= CORPUS_MEAN_M,
        "{:?}",
        s.report
    );
    assert!(s.report.max_joint_step_deg < MAX_STEP_DEG, "{:?}", s.report);
}

/// Mean over planted samples of the height of the lowest point of that foot's collision shape
/// above the ground, and of the landmark's horizontal slide from where the plant began, m.
fn plant_figures(solver: &MarkerSolver, s: &Solution) -> (f64, f64, usize) {
    let params = solver_character_params();
    let (model, ch) =
        Character::standalone(&solver.character.skeleton, &params).expect("character");
    let mut world = World::new(model);
    let mut q = world.state().q.clone();
    let (mut sole, mut slide, mut n) = (0.0, 0.0, 0usize);
    let mut start: Vec<Option<DVec3>> = vec![None; solver.landmarks.len()];
    for (f, pose) in s.poses.iter().enumerate() {
        ch.write_q(world.model(), pose, &mut q);
        world.set_q(&q).expect("q");
        for (l, lm) in solver.landmarks.iter().enumerate() {
            if !s.planted[f][l] {
                start[l] = None;
                continue;
            }
            let foot = ch.body_id(lm.body);
            sole += control::character::lowest_shape_point(&world, |b| b == foot);
            let x = s.landmarks[f][l];
            let x0 = *start[l].get_or_insert(x);
            if std::env::var_os("MARKERS_DEBUG").is_some() && n % 200 == 0 {
                eprintln!(
                    "  f{f} {} y {:.3} sole {:.3}",
                    lm.name,
                    x.y,
                    control::character::lowest_shape_point(&world, |b| b == foot)
                );
            }
            slide += DVec3::new(x.x - x0.x, 0.0, x.z - x0.z).length();
            n += 1;
        }
    }
    (sole / n.max(1) as f64, slide / n.max(1) as f64, n)
}

#[test]
fn retargeting_onto_scaled_skeletons_keeps_the_feet_planted() {
    let Some(dir) = puppetry_tests::corpus_or_skip("retargeting_keeps_feet_planted") else {
        return;
    };
    /// Planted feet stand on the ground: the sole within this of y = 0 on average, m.
    const SOLE_M: f64 = 0.02;
    /// … and do not skate: mean horizontal slide of a planted landmark, m.
    const SLIDE_M: f64 = 0.01;
    let data = mocap::load_markers(&dir.join("c3d/85_02.c3d")).expect("loads");
    let params = solver_character_params();
    let frames = spread_frames(&data, 8);
    // The actor: the template fitted to the markers, its landmarks calibrated. A character of
    // other proportions carries the actor's landmarks scaled with it: calibrating on the
    // character itself would move its landmarks to wherever the actor's markers are.
    let (actor, set, scales) =
        fit_template_skeleton(&data, &MarkerSet::cmu(), &params, &frames).expect("fits");
    let mut solver =
        MarkerSolver::new(&actor, &params, &set, &data, SolveOptions::default()).expect("solver");
    solver.calibrate(&data, &frames);
    let calibrated = solver.marker_set();
    for factor in [1.0, 0.8, 1.2] {
        let skeleton = control::marker_fit::template_skeleton(scales.map(|s| s * factor));
        let set =
            control::marker_fit::scaled_set(&calibrated, [factor; control::marker_fit::GROUPS]);
        for plants in [false, true] {
            let options = SolveOptions {
                foot_plants: true,
                plant_stiffness: if plants {
                    SolveOptions::default().plant_stiffness
                } else {
                    0.0
                },
                marker_scale: factor,
                ..SolveOptions::default()
            };
            let mut solver =
                MarkerSolver::new(&skeleton, &params, &set, &data, options).expect("solver");
            let s = solver.solve(&data).expect("solves");
            let (sole, slide, n) = plant_figures(&solver, &s);
            let r = &s.report;
            eprintln!(
                "85_02 onto the fitted skeleton x{factor}, plants {}: mean marker error {:.1} mm, max {:.1} mm; {n} planted samples: sole {:+.1} mm, slide {:.1} mm, max joint step {:.1}°",
                if plants { "on" } else { "off" },
                1000.0 * r.mean_marker_error_m,
                1000.0 * r.max_marker_error_m,
                1000.0 * sole,
                1000.0 * slide,
                r.max_joint_step_deg
            );
            if plants {
                assert!(
                    n > 100,
                    "the actor stands still on the ground for a while: {n}"
                );
                assert!(sole.abs() < SOLE_M, "x{factor}: sole {sole} m");
                assert!(slide < SLIDE_M, "x{factor}: slide {slide} m");
                assert!(r.max_joint_step_deg < MAX_STEP_DEG, "{r:?}");
            }
        }
    }
}

#[test]
fn calibration_recovers_landmarks_from_a_rough_marker_set() {
    let Some(dir) = puppetry_tests::corpus_or_skip("calibration_recovers_landmarks") else {
        return;
    };
    /// Each offset of the rough set is off by up to this per axis, m.
    const OFF_M: f64 = 0.02;
    let amc = dir.join("cmu-asf-amc/05_02.amc");
    let anim = mocap::load_any(&amc, None).expect("05_02").animation;
    let params = cmu_params();
    let truth = MarkerSet::cmu();
    let frames = anim.clip.num_frames().min(1200);
    let mut rng = Rng(0x5eed_0012);
    let data = virtual_markers(
        &anim.skeleton,
        &anim.clip,
        &params,
        &truth,
        frames,
        0.002,
        0.05,
        &mut rng,
    );
    let mut rough = truth.clone();
    for m in &mut rough.markers {
        m.offset += DVec3::new(
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
            rng.uniform() - 0.5,
        ) * (2.0 * OFF_M);
    }
    let offset_error = |set: &MarkerSet| {
        let sum: f64 = set
            .markers
            .iter()
            .map(|m| {
                let t = truth
                    .markers
                    .iter()
                    .find(|t| t.name == m.name)
                    .expect("same names");
                (m.offset - t.offset).length()
            })
            .sum();
        sum / set.markers.len() as f64
    };
    // Frames of unknown pose: the landmarks move toward the truth, and the markers are fitted,
    // but a body's rotation and its landmarks can trade off, so angles keep a bias.
    let mut solver = MarkerSolver::new(
        &anim.skeleton,
        &params,
        &rough,
        &data,
        SolveOptions::default(),
    )
    .expect("solver");
    let before = offset_error(&solver.marker_set());
    solver.calibrate(&data, &spread_frames(&data, 8));
    let after = offset_error(&solver.marker_set());
    let solution = solver.solve(&data).expect("solves");
    let rms = rotation_rms_deg(&solver.character, &anim.clip, &solution);
    let r = &solution.report;
    eprintln!(
        "calibration on 8 frames of unknown pose, set off by up to {:.0} mm per axis: mean landmark error {:.1} -> {:.1} mm; joint RMS {rms:.2}°, mean marker error {:.2} mm",
        1000.0 * OFF_M,
        1000.0 * before,
        1000.0 * after,
        1000.0 * r.mean_marker_error_m
    );
    assert!(after < 0.6 * before, "landmark error {before} -> {after}");
    assert!(r.mean_marker_error_m <= ROUND_TRIP_MEAN_M, "{r:?}");

    // Frames of known pose (as a static trial; here the source poses of the first half
    // second): the landmarks come back to the noise level and the angles to the round-trip
    // bound.
    let mut solver = MarkerSolver::new(
        &anim.skeleton,
        &params,
        &rough,
        &data,
        SolveOptions::default(),
    )
    .expect("solver");
    let known: Vec<(usize, control::joint_map::BodyPose)> = (0..60)
        .map(|f| {
            let mut pose = control::joint_map::BodyPose::identity(solver.character.body_count());
            solver.character.map.to_bodies(
                anim.clip.frame_rotations(f),
                anim.clip.frame_translations(f),
                &mut pose,
            );
            (f, pose)
        })
        .collect();
    solver.calibrate_at_poses(&data, &known);
    let after = offset_error(&solver.marker_set());
    let solution = solver.solve(&data).expect("solves");
    let rms = rotation_rms_deg(&solver.character, &anim.clip, &solution);
    let r = &solution.report;
    eprintln!(
        "calibration on 60 frames of known pose: mean landmark error {:.1} -> {:.1} mm; joint RMS {rms:.2}°, mean marker error {:.2} mm",
        1000.0 * before,
        1000.0 * after,
        1000.0 * r.mean_marker_error_m
    );
    /// Landmarks from 60 frames with 2 mm noise: under the 3.5 mm noise of one sample (what is
    /// left is mostly the root fit's share of the rough set's error), m.
    const CALIBRATED_M: f64 = 0.003;
    assert!(after < CALIBRATED_M, "landmark error {after} m");
    assert!(rms <= ROUND_TRIP_RMS_DEG, "joint RMS {rms}°");
    assert!(r.mean_marker_error_m <= ROUND_TRIP_MEAN_M, "{r:?}");
}

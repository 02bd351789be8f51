//! The `puppetry` binary, run on small files in a temporary folder.

mod bad_input;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SMALL_BVH: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0 90 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Chest
\t{
\t\tOFFSET 0 -85 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 170 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 4 5 6 7 8 9
1 2 3 4 5 6 7 8 9
";

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("puppetry-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap_or_else(|e| panic!("{e}"));
    p
}

fn puppetry(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_puppetry"))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("runs: {e}"))
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `puppetry` with `args` (`&str`s or `&OsStr`s), asserts it succeeded and returns its
/// stdout.
fn succeeds(args: &[impl AsRef<std::ffi::OsStr>]) -> String {
    let args: Vec<&std::ffi::OsStr> = args.iter().map(AsRef::as_ref).collect();
    let o = puppetry(&args);
    assert!(o.status.success(), "{args:?}: {}: {}", o.status, stderr(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// [`succeeds`], its stdout read as one JSON value.
fn succeeds_json(args: &[impl AsRef<std::ffi::OsStr>]) -> serde_json::Value {
    json(&succeeds(args))
}

/// [`succeeds`], its stdout one line holding one JSON value.
fn succeeds_one_json(args: &[impl AsRef<std::ffi::OsStr>]) -> serde_json::Value {
    let out = succeeds(args);
    assert_eq!(out.trim().lines().count(), 1, "one line of JSON: {out}");
    json(&out)
}

/// Runs `puppetry` with `args`, asserts it exited 2 with one line on stderr, and returns it.
fn refused(args: &[impl AsRef<std::ffi::OsStr>]) -> String {
    let args: Vec<&std::ffi::OsStr> = args.iter().map(AsRef::as_ref).collect();
    let o = puppetry(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    err
}

/// The keys of JSON object `v`, sorted (none when it is not an object).
fn sorted_keys(v: &serde_json::Value) -> Vec<String> {
    let mut keys: Vec<String> = v
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    keys.sort_unstable();
    keys
}

/// `text` read as one JSON value.
fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

#[test]
fn inspect_json_prints_one_object_with_the_documented_keys() {
    let dir = temp_dir("json");
    let file = write(&dir, "small.bvh", SMALL_BVH);
    let v = succeeds_one_json(&[os("inspect"), file.as_os_str(), os("--json")]);
    assert_eq!(
        sorted_keys(&v),
        [
            "channels",
            "duration_s",
            "format",
            "frame_time_s",
            "frames",
            "height_m",
            "joints"
        ]
    );
    assert_eq!(v["format"], "bvh");
    assert_eq!(
        (
            v["joints"].as_u64(),
            v["channels"].as_u64(),
            v["frames"].as_u64()
        ),
        (Some(2), Some(9), Some(2))
    );
    assert_eq!(v["frame_time_s"].as_f64(), Some(0.0333333));
    assert_eq!(v["duration_s"].as_f64(), Some(0.0333333));
    // Rest pose: chest at 0.05 m, head end site at 1.75 m.
    let h = v["height_m"].as_f64().unwrap_or(0.0);
    assert!((h - 1.7).abs() < 1e-12, "{h}");

    let text = succeeds(&[os("inspect"), file.as_os_str()]);
    assert!(
        text.contains("frames:      2") && text.contains("unit:        cm"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_malformed_file_gives_one_line_with_its_position_and_exit_code_2() {
    let dir = temp_dir("bad");
    let bad = write(
        &dir,
        "bad.bvh",
        &SMALL_BVH.replace("7 8 9\n1 2", "7 8 oops\n1 2"),
    );
    for args in [
        vec![os("inspect"), bad.as_os_str()],
        vec![
            os("convert"),
            bad.as_os_str(),
            os("-o"),
            dir.join("out.bvh").as_os_str(),
        ],
    ] {
        let o = puppetry(&args);
        assert_eq!(o.status.code(), Some(2));
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{err}");
        let want = format!(
            "error: {}:19:17: expected a number, found 'oops'",
            bad.display()
        );
        assert_eq!(err.trim_end(), want);
    }
    assert!(
        !dir.join("out.bvh").exists(),
        "nothing is written on failure"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn convert_refuses_to_overwrite_its_input() {
    let dir = temp_dir("overwrite");
    let file = write(&dir, "clip.bvh", SMALL_BVH);
    let same_file_other_spelling = dir.join(".").join("clip.bvh");
    for out in [file.clone(), same_file_other_spelling] {
        let o = puppetry(&[os("convert"), file.as_os_str(), os("-o"), out.as_os_str()]);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            stderr(&o).contains("refusing to overwrite the input"),
            "{}",
            stderr(&o)
        );
    }
    #[cfg(unix)]
    {
        let link = dir.join("link.bvh");
        std::fs::hard_link(&file, &link).unwrap_or_else(|e| panic!("{e}"));
        let o = puppetry(&[os("convert"), file.as_os_str(), os("-o"), link.as_os_str()]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "a hard link to the input is the input"
        );
    }
    assert_eq!(
        std::fs::read_to_string(&file).unwrap_or_default(),
        SMALL_BVH
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn convert_writes_bvh_and_gltf_that_read_back() {
    let dir = temp_dir("convert");
    let file = write(&dir, "clip.bvh", SMALL_BVH);
    let out = dir.join("copy.bvh");
    succeeds(&[os("convert"), file.as_os_str(), os("-o"), out.as_os_str()]);
    let a = mocap::load_bvh(&file, &mocap::BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let b = mocap::load_bvh(&out, &mocap::BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.skeleton, b.skeleton);
    for (p, q) in a.clip.rotations.iter().zip(&b.clip.rotations) {
        assert!(mocap::rotation_angle_between(*p, *q) < 1e-12);
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert_eq!(
        leftovers.len(),
        2,
        "no temporary file is left behind: {leftovers:?}"
    );

    // glTF out: both containers read back with the same forward kinematics.
    for name in ["clip.glb", "clip.gltf"] {
        let target = dir.join(name);
        succeeds(&[
            os("convert"),
            file.as_os_str(),
            os("-o"),
            target.as_os_str(),
        ]);
        let (skeleton, clip) = mocap::gltf::load(&target).unwrap_or_else(|e| panic!("{e}"));
        for f in 0..a.clip.num_frames() {
            let want = a.clip.world_positions(&a.skeleton, f);
            let got = clip.world_positions(&skeleton, f);
            for (w, g) in want.iter().zip(&got) {
                assert!((*w - *g).length() < 1e-5, "{name} frame {f}: {w} vs {g}");
            }
        }
    }
    let o = puppetry(&[
        os("convert"),
        file.as_os_str(),
        os("-o"),
        dir.join("clip.xyz").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown output format 'xyz'"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stderr(&o).lines().count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The project's idle clip (authored in assets/).
fn idle_clip() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/idle.bvh")
}

/// The JSON of `puppetry track CLIP ARGS… --json`, which must succeed.
fn track_json(clip: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec![os("track"), clip.as_os_str()];
    all.extend(args.iter().map(|a| os(a)));
    all.push(os("--json"));
    succeeds_json(&all)
}

#[test]
fn track_json_has_the_documented_keys_and_out_reads_back() {
    let dir = temp_dir("track");
    let out = dir.join("sim.bvh");
    let v = succeeds_one_json(&[
        os("track"),
        idle_clip().as_os_str(),
        os("--seconds"),
        os("1"),
        os("--json"),
        os("--out"),
        out.as_os_str(),
    ]);
    let keys = [
        "clip",
        "mode",
        "sim_seconds",
        "dt",
        "dof",
        "bodies",
        "fell",
        "fall_time_s",
        "joint_rms_deg",
        "upper_joint_rms_deg",
        "com_rms_m",
        "root_rms_m",
        "steps_per_s",
        "health_resets",
    ];
    let obj = v.as_object().unwrap_or_else(|| panic!("an object: {v}"));
    for k in keys {
        assert!(obj.contains_key(k), "key {k} in {v}");
    }
    assert_eq!(obj.len(), keys.len(), "no other keys: {v}");
    assert_eq!(v["mode"], "upper-body");
    assert_eq!(v["fell"], false);
    assert!(v["fall_time_s"].is_null());
    assert!(
        (v["sim_seconds"].as_f64().unwrap_or(0.0) - 1.0).abs() < 1e-6,
        "{v}"
    );
    assert!(
        v["upper_joint_rms_deg"].as_f64().unwrap_or(99.0) < 3.0,
        "{v}"
    );

    // The simulated motion loads back in the reader and in `inspect`, on the source skeleton.
    let sim =
        mocap::load_bvh(&out, &mocap::BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let src = mocap::load_bvh(idle_clip(), &mocap::BvhOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sim.skeleton.len(), src.skeleton.len());
    assert_eq!(sim.clip.frame_time_s, src.clip.frame_time_s);
    assert_eq!(sim.clip.num_frames(), 60, "one second at the clip's 60 fps");
    succeeds(&[os("inspect"), out.as_os_str(), os("--json")]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn track_bad_input_is_one_line_and_exit_2() {
    let dir = temp_dir("track-bad");
    let bad = write(&dir, "bad.bvh", "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n");
    let o = puppetry(&[os("track"), bad.as_os_str()]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("bad.bvh:5:1: expected a number, found end of file"),
        "{err}"
    );
    let o = puppetry(&[os("track"), idle_clip().as_os_str(), os("--dt=-1")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--dt"), "{}", stderr(&o));
    // A part-label file with a bad label names its file, line and column.
    let parts = write(&dir, "parts.txt", "Hips = pelvis\nHead = wing\n");
    let o = puppetry(&[
        os("track"),
        idle_clip().as_os_str(),
        os("--parts"),
        parts.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("parts.txt:2:8: expected a body-part label"),
        "{}",
        stderr(&o)
    );
    // Never overwrite the input.
    let copy = write(
        &dir,
        "idle.bvh",
        &std::fs::read_to_string(idle_clip()).unwrap_or_default(),
    );
    let before = std::fs::read(&copy).unwrap_or_default();
    let o = puppetry(&[
        os("track"),
        copy.as_os_str(),
        os("--seconds"),
        os("0.1"),
        os("--out"),
        copy.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&copy).unwrap_or_default(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn track_full_with_virtual_balance_keeps_the_idle_character_up() {
    let run = |balance: &str, stance_gains: &str| {
        let v = succeeds_json(&[
            os("track"),
            idle_clip().as_os_str(),
            os("--mode"),
            os("full"),
            os("--balance"),
            os(balance),
            os("--stance-gains"),
            os(stance_gains),
            os("--seconds"),
            os("4"),
            os("--json"),
        ]);
        v["fell"].as_bool().unwrap_or(true)
    };
    assert!(
        run("none", "off"),
        "with swing gains on the stance legs and no balance the full-body character falls"
    );
    assert!(!run("none", "on"), "stance gains alone keep it up");
    assert!(!run("virtual", "on"), "and with balance it stands");
}

#[test]
fn track_assist_both_keeps_idle_standing_and_reports_the_assist_force() {
    // The idle clip for 2 s in full mode with both assists, gated (`--assist-gate on`, the
    // default) or not.
    let both = |gate: &str| -> serde_json::Value {
        track_json(
            &idle_clip(),
            &[
                "--mode",
                "full",
                "--balance",
                "none",
                "--assist",
                "both",
                "--assist-gate",
                gate,
                "--seconds",
                "2",
            ],
        )
    };
    let v = both("on");
    assert_eq!(v["fell"], false, "{v}");
    let mean = v["assist_mean_n"].as_f64().unwrap_or(-1.0);
    let max = v["assist_max_n"].as_f64().unwrap_or(-1.0);
    let weight = v["body_weight_n"].as_f64().unwrap_or(-1.0);
    assert!(weight > 300.0, "{v}");
    assert!(mean > 0.0 && mean < 0.1 * weight && max >= mean, "{v}");
    // Each assist reports its own share of the mean.
    let hog = v["hand_of_god_mean_n"].as_f64().unwrap_or(-1.0);
    let glue = v["glue_mean_n"].as_f64().unwrap_or(-1.0);
    assert!(hog > 0.0 && glue > 0.0, "{v}");
    assert!((hog + glue - mean).abs() <= 1e-9 * mean, "{v}");
    // The assists act only while needed: the idle character stands balanced, so they do far
    // less than with the gate off.
    let always = both("off");
    let always_mean = always["assist_mean_n"].as_f64().unwrap_or(-1.0);
    assert_eq!(always["fell"], false, "{always}");
    assert!(
        always_mean > 5.0 * mean,
        "{always_mean} N ungated vs {mean} N: {always}"
    );

    // A bad cap is refused.
    let o = puppetry(&[
        os("track"),
        idle_clip().as_os_str(),
        os("--assist"),
        os("hand-of-god"),
        os("--hog-cap=-5"),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--hog-cap"), "{}", stderr(&o));
}

#[test]
fn track_stands_the_idle_clip_a_minute_on_balance_alone_and_traces_every_step() {
    let dir = temp_dir("track_trace");
    let trace = dir.join("trace.csv");
    let v = succeeds_json(&[
        os("track"),
        idle_clip().as_os_str(),
        os("--mode"),
        os("full"),
        os("--balance"),
        os("virtual"),
        os("--assist"),
        os("none"),
        os("--seconds"),
        os("60"),
        os("--trace"),
        trace.as_os_str(),
        os("--json"),
    ]);
    eprintln!("{v}");
    assert_eq!(v["fell"], false, "{v}");
    let slide = v["foot_slide_m"].as_f64().unwrap_or(1.0);
    assert!(slide < 0.02, "the feet slide less than 2 cm: {v}");
    // The idle mocap stands on both feet throughout.
    assert_eq!(v["reference_unsupported_s"].as_f64(), Some(0.0), "{v}");
    // ... on flat feet.
    assert_eq!(v["reference_on_ball_s"].as_f64(), Some(0.0), "{v}");
    assert!(v["balance_mean_nm"].as_f64().unwrap_or(0.0) > 0.0, "{v}");
    assert_eq!(v["assist_mean_n"].as_f64(), Some(0.0), "{v}");

    let csv = std::fs::read_to_string(&trace).unwrap_or_default();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    assert_eq!(
        header,
        [
            "t_s",
            "com_s_mocap",
            "com_p_mocap",
            "com_s_sim",
            "com_p_sim",
            "support_margin_m",
            "assist_n",
            "balance_nm",
            "joint_rms_deg"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 60_000, "one row per 1 ms step");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    // Late in the run both feet are down: every value is there, the COM estimate and the
    // simulation between 0 and 1 (between the feet), the margin positive.
    let late = &rows[59_000];
    let num = |i: usize| late[i].parse::<f64>().unwrap_or(f64::NAN);
    assert!(
        (0.0..=1.0).contains(&num(1)) && (0.0..=1.0).contains(&num(3)),
        "{late:?}"
    );
    assert!(num(5) > 0.0, "{late:?}");

    // The trace never replaces an input, nor the --out file.
    let clip = dir.join("idle.bvh");
    std::fs::copy(idle_clip(), &clip).unwrap_or_default();
    for (out, tr) in [(None, &clip), (Some(&trace), &trace)] {
        let mut args = vec![
            os("track"),
            clip.as_os_str(),
            os("--seconds"),
            os("0.01"),
            os("--trace"),
            tr.as_os_str(),
        ];
        if let Some(out) = out {
            args.extend([os("--out"), out.as_os_str()]);
        }
        let o = puppetry(&args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(&clip).unwrap_or_default(),
        std::fs::read(idle_clip()).unwrap_or_default()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn track_markers_alone_follow_the_idle_clip_and_report_the_marker_force() {
    let clip = idle_clip();
    let run = |extra: &[&str]| -> serde_json::Value {
        let seconds = if extra.contains(&"--markers") {
            "2"
        } else {
            "1"
        };
        let mut args = vec![
            os("track"),
            clip.as_os_str(),
            os("--mode"),
            os("full"),
            os("--seconds"),
            os(seconds),
            os("--json"),
        ];
        args.extend(extra.iter().map(|a| os(a)));
        succeeds_json(&args)
    };
    let v = run(&["--markers", "--joint-tracking", "off"]);
    assert_eq!(v["fell"], false, "{v}");
    let root = v["root_rms_m"].as_f64().unwrap_or(1.0);
    assert!(root < 0.05, "{v}");
    let markers = v["marker_mean_n"].as_f64().unwrap_or(-1.0);
    let assist = v["assist_mean_n"].as_f64().unwrap_or(-1.0);
    assert!(markers > 0.0 && (assist - markers).abs() < 1e-9, "{v}");
    // Without the springs the key is absent, and with neither springs nor servos it falls.
    // (One second: a limp ragdoll with no damping at all, lying on the ground, later spins
    // its hands up on the explicit contact damping.)
    let limp = run(&["--joint-tracking", "off"]);
    assert!(limp.get("marker_mean_n").is_none(), "{limp}");
    assert_eq!(limp["fell"], true, "{limp}");
    // A bad switch value is one error line, exit 2.
    let o = puppetry(&[
        os("track"),
        idle_clip().as_os_str(),
        os("--joint-tracking"),
        os("maybe"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--joint-tracking"), "{}", stderr(&o));
}

/// A TRC take of virtual CMU markers on Puppetry's template humanoid: standing, walking 20 cm
/// forward and raising the left arm over 30 frames at 60 Hz.
fn virtual_trc(dir: &Path) -> PathBuf {
    use control::marker_set::MarkerSet;
    let skeleton = control::marker_fit::template_skeleton([1.0; control::marker_fit::GROUPS]);
    let params = control::marker_solve::solver_character_params();
    let (model, ch) = control::Character::standalone(&skeleton, &params).expect("character");
    let mut world = sim_core::World::new(model);
    let set = MarkerSet::cmu();
    let frames = 30;
    let mut clip = mocap::Clip::rest(&skeleton, frames, 1.0 / 60.0);
    let n = skeleton.len();
    let arm = skeleton.find("LeftArm").expect("arm");
    let mut rows = Vec::new();
    for f in 0..frames {
        let t = f as f64 / frames as f64;
        clip.translations[f * n] += glam::DVec3::new(0.0, 0.0, 0.2 * t);
        clip.rotations[f * n + arm] = glam::DQuat::from_rotation_z(0.8 * t);
        ch.set_frame(
            &mut world,
            clip.frame_rotations(f),
            clip.frame_translations(f),
        );
        rows.push(
            set.markers
                .iter()
                .map(|m| {
                    let b = ch.body_with_part(m.part).expect("part");
                    Some(world.world_from_body(ch.body_id(b)) * m.offset)
                })
                .collect(),
        );
    }
    let data = mocap::MarkerData {
        names: set.markers.iter().map(|m| m.name.clone()).collect(),
        frame_rate_hz: 60.0,
        source_unit_m: 0.001,
        frames: rows,
    };
    write(
        dir,
        "take.trc",
        &mocap::markers::write_trc(&data, "take.trc"),
    )
}

#[test]
fn solve_markers_json_has_the_documented_keys_and_the_bvh_reads_back() {
    let dir = temp_dir("solve-markers");
    let trc = virtual_trc(&dir);
    let out = dir.join("take.bvh");
    let v = succeeds_json(&[
        os("solve-markers"),
        trc.as_os_str(),
        os("-o"),
        out.as_os_str(),
        os("--json"),
    ]);
    for key in [
        "frames",
        "markers",
        "mean_marker_error_m",
        "max_marker_error_m",
        "gaps_filled",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["frames"], 30);
    assert_eq!(v["markers"], 41);
    assert_eq!(v["gaps_filled"], 0);
    // Exact virtual markers on a skeleton of the same family: the fit is close.
    let mean = v["mean_marker_error_m"].as_f64().expect("number");
    assert!(mean < 0.01, "{v}");
    let back = mocap::load_any(&out, None).expect("the BVH reads back");
    assert_eq!(back.animation.clip.num_frames(), 30);
}

#[test]
fn solve_markers_bad_input_is_one_line_with_its_position_and_exit_2() {
    let dir = temp_dir("solve-markers-bad");
    let trc = virtual_trc(&dir);
    let set = write(&dir, "set.txt", "LFHD head 0 0 0\nRFHD elbow 0 0 0\n");
    let out = dir.join("out.bvh");
    let o = puppetry(&[
        os("solve-markers"),
        trc.as_os_str(),
        os("--markerset"),
        set.as_os_str(),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with(&format!(
            "error: {}:2:6: expected a body-part label",
            set.display()
        )),
        "{e}"
    );
    assert!(e.trim_end().ends_with("found 'elbow'"), "{e}");

    // A malformed TRC: line and column of the bad value.
    let text = std::fs::read_to_string(&trc).expect("trc");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut row: Vec<String> = lines[6].split('\t').map(str::to_string).collect();
    row[3] = "1.2.3".into();
    let col = row[0].len() + row[1].len() + row[2].len() + 4;
    lines[6] = row.join("\t");
    let bad = write(&dir, "bad.trc", &lines.join("\n"));
    let o = puppetry(&[
        os("solve-markers"),
        bad.as_os_str(),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        format!(
            "error: {}:7:{col}: expected a number, found '1.2.3'",
            bad.display()
        )
    );

    // Never over an input.
    let skel = write(&dir, "skel.bvh", SMALL_BVH);
    let o = puppetry(&[
        os("solve-markers"),
        trc.as_os_str(),
        os("--skeleton"),
        skel.as_os_str(),
        os("-o"),
        skel.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("refusing to overwrite the input"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&skel).expect("kept"), SMALL_BVH);
    assert!(!out.exists(), "nothing written after an error");
}

#[test]
fn solve_markers_on_its_own_skeleton_calibrated_on_a_tpose_frame_fits_exactly() {
    let dir = temp_dir("solve-markers-tpose");
    let trc = virtual_trc(&dir);
    // The take's skeleton, as a BVH; frame 0 of the take is its rest pose.
    let skeleton = control::marker_fit::template_skeleton([1.0; control::marker_fit::GROUPS]);
    let rest = mocap::Clip::rest(&skeleton, 1, 1.0 / 60.0);
    let text = mocap::write_bvh(&skeleton, &rest, &mocap::BvhWriteOptions::default()).expect("bvh");
    let skel = write(&dir, "template.bvh", &text);
    // A rough marker set: every landmark 2 cm off along a diagonal.
    let mut rough = control::marker_set::MarkerSet::cmu();
    for (i, m) in rough.markers.iter_mut().enumerate() {
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        m.offset += glam::DVec3::new(0.0115 * s, -0.0115, 0.0115);
    }
    let set = write(&dir, "rough.txt", &rough.to_text());
    let out = dir.join("take.bvh");
    let run = |calibration: &[&str]| -> f64 {
        let mut args = vec![
            os("solve-markers"),
            trc.as_os_str(),
            os("--skeleton"),
            skel.as_os_str(),
            os("--markerset"),
            set.as_os_str(),
            os("-o"),
            out.as_os_str(),
            os("--json"),
        ];
        args.extend(calibration.iter().map(|a| os(a)));
        succeeds_json(&args)["mean_marker_error_m"]
            .as_f64()
            .expect("number")
    };
    let uncalibrated = run(&["--no-calibrate"]);
    let calibrated = run(&["--tpose-frames", "0"]);
    eprintln!(
        "rough set: mean marker error {uncalibrated} m uncalibrated, {calibrated} m calibrated on the T-pose frame"
    );
    // Landmarks from the frame of known pose are exact: what is left is the 10 Hz marker
    // low-pass on a 30-frame take.
    assert!(uncalibrated > 0.005, "the rough set misses: {uncalibrated}");
    assert!(calibrated < 0.002, "{calibrated}");
    let o = puppetry(&[
        os("solve-markers"),
        trc.as_os_str(),
        os("--tpose-frames"),
        os("30"),
        os("-o"),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: --tpose-frames: frame 30 is past the last frame (29)"
    );
}

/// A small bench for the JSON tests: three characters on two threads.
const SMALL_BENCH_JSON: [&str; 5] = ["--characters", "3", "--threads", "2", "--json"];

#[test]
fn bench_json_has_the_documented_keys_and_sane_figures() {
    let v = succeeds_one_json(&[&["bench", "--seconds", "0.05"][..], &SMALL_BENCH_JSON].concat());
    assert_eq!(
        sorted_keys(&v),
        [
            "bodies",
            "characters",
            "dof",
            "dt",
            "peak_rss_mb",
            "real_time_characters",
            "steps_per_s",
            "threads",
            "us_per_step"
        ]
    );
    let num = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} is a number: {v}"))
    };
    // The idle character: 20 bodies, a free root and ball joints.
    assert_eq!((num("bodies"), num("dof")), (20.0, 63.0), "{v}");
    assert_eq!(
        (num("characters"), num("threads"), num("dt")),
        (3.0, 2.0, 0.001)
    );
    let (rate, us) = (num("steps_per_s"), num("us_per_step"));
    assert!(rate > 0.0 && rate.is_finite(), "{v}");
    assert!(
        (rate * us - 1e6).abs() < 1e-3 * 1e6,
        "µs per step is 1/rate: {v}"
    );
    let real_time = num("real_time_characters");
    assert!((real_time - rate * 3.0 * 0.001).abs() < 1e-9 * rate, "{v}");
    #[cfg(target_os = "linux")]
    {
        let rss = num("peak_rss_mb");
        assert!(rss > 1.0 && rss < 10_000.0, "{v}");
    }

    // The text form says the same in words.
    let text = succeeds(&["bench", "--seconds", "0.01"]);
    assert!(text.contains("steps/s per character"), "{text}");
}

#[test]
fn bench_lod_json_adds_the_level_of_detail_figures_to_the_documented_keys() {
    let lod = [
        "bench",
        "--lod",
        "--touch-rate",
        "4",
        "--seed",
        "3",
        "--seconds",
        "0.3",
        "--baseline-seconds",
        "0.05",
    ];
    let v = succeeds_one_json(&[&lod[..], &SMALL_BENCH_JSON].concat());
    assert_eq!(
        sorted_keys(&v),
        [
            "baseline_seconds",
            "bodies",
            "characters",
            "dof",
            "dt",
            "fell",
            "full_real_time_characters",
            "full_steps_per_s",
            "full_us_per_step",
            "lod",
            "peak_rss_mb",
            "real_time_characters",
            "seed",
            "simulated_fraction",
            "sleeps",
            "speedup_over_full",
            "steps_per_s",
            "threads",
            "throws",
            "touch_rate",
            "us_per_step",
            "wakes"
        ]
    );
    let num = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} is a number: {v}"))
    };
    assert_eq!(v["lod"], serde_json::Value::Bool(true), "{v}");
    // The character's own degrees of freedom, not the ball's.
    assert_eq!((num("bodies"), num("dof")), (20.0, 63.0), "{v}");
    assert_eq!(
        (num("touch_rate"), num("seed"), num("baseline_seconds")),
        (4.0, 3.0, 0.05)
    );
    let fraction = num("simulated_fraction");
    assert!((0.0..=1.0).contains(&fraction), "{v}");
    let (rate, full) = (num("steps_per_s"), num("full_steps_per_s"));
    assert!(rate > 0.0 && full > 0.0, "{v}");
    assert!(
        (num("speedup_over_full") - rate / full).abs() < 1e-9 * rate / full,
        "{v}"
    );
    assert!((num("real_time_characters") - rate * 3.0 * 0.001).abs() < 1e-9 * rate);
    assert!((num("full_real_time_characters") - full * 3.0 * 0.001).abs() < 1e-9 * full);
    assert!(num("wakes") <= num("throws"), "{v}");

    let text = succeeds(&["bench", "--lod", "--seconds", "0.02"]);
    assert!(text.contains("speed-up over simulating everyone"), "{text}");
}

#[test]
fn bench_bad_arguments_are_one_line_and_exit_2() {
    let dir = temp_dir("bench-bad");
    let bad = write(&dir, "bad.bvh", "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n");
    for (args, what) in [
        (vec![os("--threads"), os("0")], "--threads"),
        (vec![os("--characters"), os("0")], "--characters"),
        (vec![os("--dt"), os("0")], "--dt"),
        (vec![os("--seconds=-1")], "--seconds"),
        (vec![os("--seconds"), os("NaN")], "--seconds"),
        (
            vec![os("--touch-rate"), os("1")],
            "--touch-rate needs --lod",
        ),
        (vec![os("--seed"), os("1")], "--seed needs --lod"),
        (
            vec![os("--baseline-seconds"), os("1")],
            "--baseline-seconds needs --lod",
        ),
        (vec![os("--lod"), os("--touch-rate=-1")], "--touch-rate"),
        (
            vec![os("--lod"), os("--touch-rate"), os("NaN")],
            "--touch-rate",
        ),
        (
            vec![os("--lod"), os("--touch-rate"), os("inf")],
            "--touch-rate",
        ),
        (
            vec![os("--lod"), os("--baseline-seconds=-1")],
            "--baseline-seconds",
        ),
        (vec![os("--clip"), bad.as_os_str()], "bad.bvh:5:1"),
        (
            vec![os("--clip"), dir.join("missing.bvh").as_os_str()],
            "missing.bvh",
        ),
    ] {
        let mut all = vec![os("bench")];
        all.extend(args);
        let o = puppetry(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        let err = stderr(&o);
        assert_eq!(err.lines().count(), 1, "{all:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(what),
            "{all:?}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Checks that `xml` is a sequence of balanced elements (a rough well-formedness check: tags
/// open and close in order; attribute values hold no `<` or `>`) and returns the count of each
/// element name.
fn element_counts(xml: &str) -> std::collections::BTreeMap<String, usize> {
    let mut open: Vec<String> = Vec::new();
    let mut counts = std::collections::BTreeMap::new();
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        let end = rest[start..]
            .find('>')
            .unwrap_or_else(|| panic!("unclosed tag at {start}"));
        let tag = &rest[start + 1..start + end];
        rest = &rest[start + end + 1..];
        if tag.starts_with("!--") {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(open.pop().as_deref(), Some(name), "closing {name}");
            continue;
        }
        assert_eq!(tag.matches('"').count() % 2, 0, "quotes of <{tag}>");
        let name: String = tag.split_whitespace().next().unwrap_or("").into();
        *counts
            .entry(name.trim_end_matches('/').to_string())
            .or_insert(0) += 1;
        if !tag.ends_with('/') {
            open.push(name);
        }
    }
    assert!(open.is_empty(), "unclosed elements {open:?}");
    counts
}

#[test]
fn export_mjcf_writes_well_formed_mjcf_atomically_and_never_over_its_input() {
    let dir = temp_dir("mjcf");
    let out = dir.join("idle.xml");
    succeeds(&[
        os("export-mjcf"),
        os("-o"),
        out.as_os_str(),
        os("--dt"),
        os("0.0041666"),
    ]);
    let xml = std::fs::read_to_string(&out).unwrap_or_default();
    let counts = element_counts(&xml);
    let n = |name: &str| counts.get(name).copied().unwrap_or(0);
    assert_eq!((n("mujoco"), n("worldbody"), n("freejoint")), (1, 1, 1));
    // The idle character: 20 bodies, 63 DoF = a free root and 57 joint DoF, each with a servo.
    assert_eq!(
        (n("body"), n("joint"), n("position")),
        (20, 57, 57),
        "{counts:?}"
    );
    assert!(xml.contains("type=\"plane\"") && xml.contains("timestep=\"0.0041666\""));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert_eq!(leftovers.len(), 1, "no temporary file left: {leftovers:?}");

    // From a clip: the same skeleton gives the same structure; the input is never the output.
    let clip = write(
        &dir,
        "idle.bvh",
        &std::fs::read_to_string(idle_clip()).unwrap_or_default(),
    );
    succeeds(&[
        os("export-mjcf"),
        clip.as_os_str(),
        os("-o"),
        dir.join("from_clip.xml").as_os_str(),
    ]);
    let from_clip = std::fs::read_to_string(dir.join("from_clip.xml")).unwrap_or_default();
    assert_eq!(element_counts(&from_clip), counts);
    let before = std::fs::read(&clip).unwrap_or_default();
    let o = puppetry(&[
        os("export-mjcf"),
        clip.as_os_str(),
        os("-o"),
        clip.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("refusing to overwrite the input"), "{err}");
    assert_eq!(std::fs::read(&clip).unwrap_or_default(), before);

    // Bad arguments: one line, exit 2, nothing written.
    let missing = dir.join("missing.bvh");
    for args in [
        vec![os("--dt"), os("0")],
        vec![os("--stiffness=-1")],
        vec![missing.as_os_str()],
    ] {
        let target = dir.join("bad.xml");
        let mut all = vec![os("export-mjcf"), os("-o"), target.as_os_str()];
        all.extend(args);
        let o = puppetry(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(!target.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn scenario_push_and_impact_print_the_documented_keys() {
    for args in [
        vec![
            "scenario",
            "push",
            "--force",
            "60",
            "--direction",
            "left",
            "--json",
        ],
        vec![
            "scenario", "impact", "--mass", "1", "--speed", "8", "--json",
        ],
    ] {
        let v = succeeds_json(&args);
        assert_eq!(
            sorted_keys(&v),
            [
                "closing_steps",
                "events",
                "fell",
                "health_resets",
                "impacts",
                "max_deflection_deg",
                "recovery_s",
                "rest_s",
                "return_steps",
                "sim_seconds",
                "steps",
                "turn_deg",
                "upper_recovery_s"
            ],
            "{v}"
        );
        assert_eq!(v["fell"], false, "{v}");
        assert!(v["impacts"].as_u64().unwrap_or(0) >= 1, "{v}");
        assert_eq!(v["events"][0]["event"], "impact", "{v}");
    }
    refused(&[os("scenario"), os("impact"), os("--mass=0")]);
}

#[test]
fn the_stabilizer_switch_decides_a_push_from_behind_and_the_dance_phrase() {
    // Whether the character fell, from a CLI run with `args` and the stabilizer on or off.
    let fell = |args: &[&str], stabilizer: &str| -> bool {
        let all = [args, &["--stabilizer", stabilizer, "--json"]].concat();
        succeeds_json(&all)["fell"].as_bool().expect("fell")
    };
    // 140 N from behind topples the statue; the stabilizer holds it (the control crate's test
    // shows why).
    let push = [
        "scenario",
        "push",
        "--force",
        "140",
        "--direction",
        "back",
        "--scheduler",
        "off",
        "--stepping",
        "off",
    ];
    assert!(!fell(&push, "on"));
    assert!(fell(&push, "off"));
    // track: the project's dance phrase stands on balance alone with it and falls without.
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/dance.bvh");
    let clip = clip.to_str().expect("a UTF-8 path");
    let dance = ["track", clip, "--mode", "full", "--balance", "virtual"];
    assert!(!fell(&dance, "on"));
    assert!(fell(&dance, "off"));
    refused(&[os("scenario"), os("push"), os("--stabilizer"), os("maybe")]);
}

/// Issue 6's 200 N × 0.2 s push from the left, as JSON.
const PUSH_200_LEFT: [&str; 7] = [
    "scenario",
    "push",
    "--force",
    "200",
    "--direction",
    "left",
    "--json",
];

#[test]
fn the_stepping_switch_decides_issue_6s_push_from_the_side() {
    // 200 N × 0.2 s from the left on balance alone: the feet in place fall; with capture
    // steps (the default) the character steps and stands, two steps leaving the feet where
    // the mocap has them from each other.
    let run = |stepping: Option<&str>| -> serde_json::Value {
        let mut all = PUSH_200_LEFT.to_vec();
        if let Some(s) = stepping {
            all.extend(["--stepping", s]);
        }
        succeeds_json(&all)
    };
    for v in [run(None), run(Some("on"))] {
        assert_eq!(v["fell"], false, "{v}");
        assert_eq!(v["health_resets"], 0, "{v}");
        assert!(v["steps"].as_u64().is_some_and(|n| n >= 1), "{v}");
        // The joints are back 2.00 s after the push (when measured), past issue 6's second;
        // the upper body earlier.
        assert!(v["recovery_s"].as_f64().is_some_and(|s| s > 1.0), "{v}");
        assert!(v["upper_recovery_s"].as_f64().is_some(), "{v}");
    }
    let off = run(Some("off"));
    assert_eq!(off["fell"], true, "{off}");
    assert_eq!(off["steps"], 0, "{off}");
    refused(&[os("scenario"), os("push"), os("--stepping"), os("maybe")]);
}

#[test]
fn closing_steps_close_up_a_step_forward_and_switch_off() {
    // 200 N from behind: a capture step forward and a closing step beside it; the joints come
    // back within issue 6's second. With closing steps off a second capture step and a return
    // step put the feet back, and the joints come back later.
    let push = ["scenario", "push", "--force", "200", "--direction", "back"];
    let push_json = |extra: &[&str]| succeeds_json(&[&push[..], extra, &["--json"]].concat());
    for on in [push_json(&[]), push_json(&["--close-steps", "on"])] {
        assert_eq!(on["fell"], false, "{on}");
        assert_eq!(
            (on["steps"].as_u64(), on["closing_steps"].as_u64()),
            (Some(2), Some(1)),
            "{on}"
        );
        assert!(on["recovery_s"].as_f64().is_some_and(|s| s <= 1.0), "{on}");
    }
    let off = push_json(&["--close-steps", "off"]);
    assert_eq!(off["fell"], false, "{off}");
    assert_eq!(
        (off["closing_steps"].as_u64(), off["return_steps"].as_u64()),
        (Some(0), Some(1)),
        "{off}"
    );
    assert!(off["recovery_s"].as_f64().is_some_and(|s| s > 2.0), "{off}");
    // The text report counts them, and the sweep's JSON has them per cell.
    let text = succeeds(&push);
    assert!(
        text.lines().any(|l| l == "capture steps 2 (1 closing)"),
        "{text}"
    );
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "200",
        "--directions",
        "back",
        "--close-steps",
        "off",
        "--json",
    ]);
    assert_eq!(v["cells"][0]["closing_steps"], 0, "{v}");
    refused(&[os("scenario"), os("push"), os("--close-steps"), os("maybe")]);
}

#[test]
fn at_moves_the_push_and_the_ball_to_a_later_instant() {
    let impact_at = |v: &serde_json::Value| {
        v["events"]
            .as_array()
            .and_then(|e| e.iter().find(|e| e["event"] == "impact"))
            .and_then(|e| e["t"].as_f64())
    };
    let push = ["scenario", "push", "--force", "60", "--direction", "back"];
    for (extra, at) in [(&[][..], 2.0), (&["--at", "2.5"][..], 2.5)] {
        let v = succeeds_json(&[&push[..], extra, &["--json"]].concat());
        let t = impact_at(&v).expect("the push is an impact");
        // Told once the impulse over a short window passes the threshold.
        assert!(
            (at..at + 0.1).contains(&t),
            "pushed at {t} s, not {at} s: {v}"
        );
        assert!(v["recovery_s"].as_f64().is_some_and(|s| s < 1.0), "{v}");
    }
    let ball = succeeds_json(&[
        "scenario", "impact", "--target", "chest", "--at", "3", "--json",
    ]);
    let t = impact_at(&ball).expect("the ball hits");
    // Aimed at the chest's centre, it touches the front of it a little before.
    assert!((2.95..3.1).contains(&t), "hit at {t} s: {ball}");
    // Before 2 s, or too late for the bar's second inside the run: one clear line.
    let early = refused(&["scenario", "push", "--at", "1.5"]);
    assert!(early.contains("2 s or later, got 1.5 s"), "{early}");
    let late = refused(&["scenario", "sweep", "--forces", "100", "--at", "5.5"]);
    assert!(late.contains("from 6.5 s (the act at 5.5 s"), "{late}");
}

#[test]
fn return_steps_bring_the_joints_back_after_a_capture_step_and_switch_off() {
    // 150 N from the left: one capture step, then a foot steps back beside the other and the
    // joints come back to the mocap; with return steps off the feet stay apart.
    let push = ["scenario", "push", "--force", "150", "--direction", "left"];
    let push_json = |extra: &[&str]| succeeds_json(&[&push[..], extra, &["--json"]].concat());
    for on in [push_json(&[]), push_json(&["--return-steps", "on"])] {
        assert_eq!(on["fell"], false, "{on}");
        assert!(on["return_steps"].as_u64().is_some_and(|n| n >= 1), "{on}");
        assert!(on["recovery_s"].as_f64().is_some(), "{on}");
    }
    let off = push_json(&["--return-steps", "off"]);
    assert_eq!(off["fell"], false, "{off}");
    assert_eq!(off["return_steps"], 0, "{off}");
    assert!(off["recovery_s"].is_null(), "{off}");
    assert_eq!(off["steps"], push_json(&[])["steps"], "{off}");
    // The text report counts them, and the sweep's JSON has them per cell.
    let text = succeeds(&push);
    assert!(text.lines().any(|l| l == "return steps 1"), "{text}");
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "150",
        "--directions",
        "left",
        "--json",
    ]);
    assert_eq!(v["cells"][0]["return_steps"], 1, "{v}");
    assert_eq!(v["cells"][0]["mark"], "r", "{v}");
    refused(&[
        os("scenario"),
        os("push"),
        os("--return-steps"),
        os("maybe"),
    ]);
}

#[test]
fn scenario_boxing_and_dance_print_the_documented_keys() {
    let keys_of = |args: &[&str]| {
        let v = succeeds_one_json(args);
        (sorted_keys(&v), v)
    };
    let (keys, v) = keys_of(&[
        "scenario",
        "boxing",
        "--seconds",
        "6",
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(
        keys,
        [
            "blocked",
            "falls",
            "head_hits",
            "hits",
            "max_pose_recovery_s",
            "max_recovery_s",
            "mean_pose_recovery_s",
            "mean_recovery_s",
            "pending",
            "punches",
            "seconds",
            "seed",
            "unrecovered"
        ],
        "{v}"
    );
    assert!(v["punches"].as_u64().unwrap_or(0) >= 2, "{v}");
    assert_eq!(v["falls"], 0, "{v}");
    assert_eq!(v["seed"], 3, "{v}");
    let (keys, v) = keys_of(&[
        "scenario",
        "dance",
        "--seconds",
        "1",
        "--assist",
        "glue",
        "--json",
    ]);
    assert_eq!(
        keys,
        [
            "assist_max_n",
            "assist_mean_n",
            "balance_mean_nm",
            "clip",
            "com_rms_m",
            "fall_time_s",
            "fell",
            "foot_slide_m",
            "health_resets",
            "joint_rms_deg",
            "min_support_margin_m",
            "root_rms_m",
            "sim_seconds",
            "upper_joint_rms_deg"
        ],
        "{v}"
    );
    assert_eq!(v["fell"], false, "{v}");
    assert_eq!(v["clip"], "dance phrase", "{v}");
}

#[test]
fn scenario_dance_glue_defaults_to_the_weld_and_takes_the_springs_on_request() {
    let glue = |style: Option<&str>| {
        let mut args = vec!["scenario", "dance", "--seconds", "1", "--assist", "glue"];
        if let Some(s) = style {
            args.extend(["--glue", s]);
        }
        args.push("--json");
        let v = succeeds_json(&args);
        assert_eq!(v["fell"], false, "{v}");
        v["assist_mean_n"].as_f64().unwrap_or(f64::NAN)
    };
    let (default, weld, springs) = (glue(None), glue(Some("weld")), glue(Some("springs")));
    assert_eq!(default, weld);
    assert!(
        weld > 0.0 && springs > 0.0 && weld != springs,
        "{weld} {springs}"
    );
}

#[test]
fn scenario_dance_writes_the_normalised_com_trace() {
    let dir = temp_dir("dance-trace");
    let trace = dir.join("com.csv");
    succeeds(&[
        os("scenario"),
        os("dance"),
        os("--seconds"),
        os("0.5"),
        os("--trace"),
        trace.as_os_str(),
    ]);
    let csv = std::fs::read_to_string(&trace).unwrap_or_else(|e| panic!("{e}"));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("t_s,com_s_mocap,com_p_mocap,com_s_sim,com_p_sim,support_margin_m")
    );
    // 20 rows a second.
    assert_eq!(lines.count(), 10, "{csv}");
}

#[test]
fn scenario_boxing_and_dance_bad_input_is_one_error_line_and_exit_2() {
    let dir = temp_dir("scenario-bad");
    let missing = dir.join("missing.bvh");
    let empty = write(&dir, "empty.bvh", "");
    for args in [
        vec![os("scenario"), os("boxing"), os("--seconds"), os("nan")],
        vec![os("scenario"), os("boxing"), os("--seconds=-1")],
        vec![os("scenario"), os("boxing"), os("--distance"), os("0")],
        vec![os("scenario"), os("boxing"), os("--seed"), os("x")],
        vec![
            os("scenario"),
            os("dance"),
            os("--clip"),
            missing.as_os_str(),
        ],
        vec![os("scenario"), os("dance"), os("--clip"), empty.as_os_str()],
        vec![os("scenario"), os("dance"), os("--seconds"), os("inf")],
        vec![os("scenario"), os("dance"), os("--assist"), os("wings")],
        vec![os("scenario"), os("dance"), os("--glue"), os("sticky")],
    ] {
        let o = puppetry(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn stress_json_has_the_documented_keys_and_is_the_same_on_two_threads() {
    let clip = idle_clip();
    let run = |threads: &str| {
        succeeds_one_json(&[
            os("stress"),
            clip.as_os_str(),
            os("--episodes"),
            os("4"),
            os("--seconds"),
            os("0.3"),
            os("--seed"),
            os("5"),
            os("--threads"),
            os(threads),
            os("--json"),
        ])
    };
    let one = run("1");
    let obj = one
        .as_object()
        .unwrap_or_else(|| panic!("an object: {one}"));
    for key in [
        "episodes",
        "steps",
        "non_finite",
        "unrecovered",
        "episodes_with_resets",
        "reset_rate",
        "health_resets",
        "falls",
        "max_speed_m_s",
        "max_kinetic_energy_j_per_kg",
        "wall_s",
        "notable",
        "hash",
        "props_parked",
        "max_prop_speed_m_s",
    ] {
        assert!(obj.contains_key(key), "{key} in {one}");
    }
    assert_eq!(one["episodes"], 4);
    assert_eq!(one["steps"], 4 * 300);
    assert_eq!(one["unrecovered"], 0);
    let two = run("2");
    for key in [
        "steps",
        "health_resets",
        "falls",
        "max_speed_m_s",
        "notable",
    ] {
        assert_eq!(one[key], two[key], "{key}");
    }
}

#[test]
fn stress_bad_input_is_one_line_and_exit_2() {
    let dir = temp_dir("stress_bad");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).expect("folder");
    let missing = dir.join("missing.bvh");
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str)> = vec![
        (vec![os("stress"), os("--episodes"), os("0")], "--episodes"),
        (vec![os("stress"), os("--threads"), os("0")], "--threads"),
        (vec![os("stress"), os("--seconds=-1")], "--seconds"),
        (
            vec![os("stress"), os("--seconds"), os("-1")],
            "unexpected argument '-1'",
        ),
        (vec![os("stress"), os("--no-such-flag")], "--no-such-flag"),
        (vec![os("stress"), os("--seconds"), os("nan")], "--seconds"),
        (vec![os("stress"), missing.as_os_str()], "missing.bvh"),
        (vec![os("stress"), empty.as_os_str()], "no .bvh or .amc"),
    ];
    for (args, needle) in cases {
        let o = puppetry(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(needle),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn scenario_table_tennis_prints_the_documented_keys() {
    // 5 s: two serves (from 1 s, every 2 s).
    let v = succeeds_one_json(&[
        "scenario",
        "table-tennis",
        "--seconds",
        "5",
        "--aim",
        "right",
        "--json",
    ]);
    assert_eq!(
        sorted_keys(&v),
        [
            "aim",
            "aimed_share",
            "health_resets",
            "hits",
            "in_aimed_third",
            "landed",
            "mean_hit_timing_s",
            "mean_paddle_miss_m",
            "net_touches",
            "returns",
            "seconds",
            "seed",
            "serves",
            "swings"
        ],
        "{v}"
    );
    assert_eq!(v["serves"], 2, "{v}");
    assert_eq!(v["aim"], "right", "{v}");
    assert!(v["hits"].as_u64().is_some_and(|h| h >= 1), "{v}");
    for third in ["left", "centre", "right"] {
        assert!(v["landed"][third].is_u64(), "{v}");
    }
    // Two players: the volley's keys.
    let v = succeeds_json(&[
        "scenario",
        "table-tennis",
        "--players",
        "2",
        "--seconds",
        "4",
        "--json",
    ]);
    for key in ["rallies", "hits", "returns", "longest_rally", "mean_rally"] {
        assert!(v.get(key).is_some(), "{key}: {v}");
    }
    assert_eq!(v["hits"].as_array().map(Vec::len), Some(2), "{v}");
}

#[test]
fn scenario_table_tennis_bad_input_is_one_error_line_and_exit_2() {
    let dir = temp_dir("table-tennis-bad");
    let missing = dir.join("missing.bvh");
    let no_keys = write(&dir, "no_keys.bvh", SMALL_BVH);
    // Keys for a clip on another skeleton (and past its 1-frame end).
    let other = write(&dir, "other.bvh", SMALL_BVH);
    write(
        &dir,
        "other.keys",
        "effector paddle.r\nstart 0\nhit 0.01\nend 0.02\ntip -0.2 0 0\n",
    );
    for args in [
        vec![
            os("scenario"),
            os("table-tennis"),
            os("--seconds"),
            os("nan"),
        ],
        vec![os("scenario"), os("table-tennis"), os("--aim"), os("up")],
        vec![os("scenario"), os("table-tennis"), os("--players"), os("3")],
        vec![
            os("scenario"),
            os("table-tennis"),
            os("--players"),
            os("2"),
            os("--aim"),
            os("left"),
        ],
        vec![
            os("scenario"),
            os("table-tennis"),
            os("--clip"),
            missing.as_os_str(),
        ],
        vec![
            os("scenario"),
            os("table-tennis"),
            os("--clip"),
            no_keys.as_os_str(),
        ],
        vec![
            os("scenario"),
            os("table-tennis"),
            os("--seconds"),
            os("2"),
            os("--clip"),
            other.as_os_str(),
        ],
    ] {
        let o = puppetry(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_clearance_flag_leaves_planted_feet_alone_and_refuses_a_bad_height() {
    // The idle clip never lifts a foot: with the clearance (default 3 cm), without it, or
    // higher, the run is the same to the last digit.
    let run = |clip: &Path, clearance: &str| -> serde_json::Value {
        let mut v = track_json(
            clip,
            &[
                "--mode",
                "full",
                "--balance",
                "virtual",
                "--seconds",
                "1",
                "--clearance",
                clearance,
            ],
        );
        // Wall-clock speed differs from run to run.
        v["steps_per_s"] = serde_json::Value::Null;
        v
    };
    let clip = idle_clip();
    let default = run(&clip, "0.03");
    assert_eq!(default, run(&clip, "0"));
    assert_eq!(default, run(&clip, "0.1"));
    // The get-up clip draws the feet in off the floor: there the flag reaches the run.
    let get_up = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/get_up.bvh");
    assert_ne!(
        run(&get_up, "0")["joint_rms_deg"],
        run(&get_up, "0.03")["joint_rms_deg"]
    );
    for bad in ["0.5", "nan", "--clearance=-0.01"] {
        let args = if bad.starts_with("--") {
            vec![os("track"), clip.as_os_str(), os(bad)]
        } else {
            vec![os("track"), clip.as_os_str(), os("--clearance"), os(bad)]
        };
        let o = puppetry(&args);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        let err = stderr(&o);
        assert!(
            err.contains("--clearance") && err.trim().lines().count() == 1,
            "{err}"
        );
    }
}

#[test]
fn scenario_sweep_prints_a_grid_of_pushes_and_refuses_bad_forces() {
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "60,200",
        "--directions",
        "back,left",
        "--threads",
        "2",
        "--json",
    ]);
    assert_eq!(v["pushes"], 4, "{v}");
    let cells = v["cells"].as_array().expect("cells");
    let order: Vec<(&str, f64)> = cells
        .iter()
        .map(|c| {
            (
                c["direction"].as_str().unwrap_or(""),
                c["force_n"].as_f64().unwrap_or(-1.0),
            )
        })
        .collect();
    assert_eq!(
        order,
        [
            ("back", 60.0),
            ("back", 200.0),
            ("left", 60.0),
            ("left", 200.0)
        ]
    );
    // The light pushes recover whole within issue 6's second; the 200 N ones step: from
    // behind the step is closed up and the joints are back within the second too, from the
    // left they are back after a return step, later.
    let marks: Vec<&str> = cells
        .iter()
        .map(|c| c["mark"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(marks, ["R", "R", "R", "r"], "{v}");
    assert_eq!(v["stood"], 4, "{v}");
    assert_eq!(v["recovered"], 4, "{v}");
    assert_eq!(v["within_bar"], 3, "{v}");
    assert_eq!(v["upper_recovered"], 0, "{v}");
    // From behind every push met it: 200 N is only the hardest tried. From the left the
    // 200 N push missed it: 60 N is a limit.
    assert_eq!(v["bar_holds_up_to_n"]["back"], 200.0, "{v}");
    assert_eq!(v["bar_all_met"]["back"], true, "{v}");
    assert_eq!(v["bar_holds_up_to_n"]["left"], 60.0, "{v}");
    assert_eq!(v["bar_all_met"]["left"], false, "{v}");
    // A cell is the single push's report.
    let single = succeeds_json(&PUSH_200_LEFT);
    for k in [
        "fell",
        "max_deflection_deg",
        "recovery_s",
        "upper_recovery_s",
        "steps",
        "return_steps",
        "closing_steps",
        "turn_deg",
    ] {
        assert_eq!(cells[3][k], single[k], "{k}");
    }
    // The text grid: a header of forces, a row per direction, a summary.
    let text = succeeds(&[
        "scenario",
        "sweep",
        "--forces",
        "60:70:10",
        "--directions",
        "right",
    ]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(lines[0].contains("60") && lines[0].contains("70"), "{text}");
    assert!(lines[1].starts_with("right"), "{text}");
    assert!(lines[2].starts_with("stood 2 of 2"), "{text}");
    // 60 N from the right is back within a second, 70 N later.
    assert!(lines[1].ends_with("R    r"), "{text}");
    assert!(lines[3].ends_with("up to: right 60 N"), "{text}");
    // Both ends, and no force past the end from rounding (0.1 + 2 × 0.1 > 0.3 in floats).
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "0.1:0.3:0.1",
        "--directions",
        "front",
        "--json",
    ]);
    let forces: Vec<f64> = v["cells"]
        .as_array()
        .map(|c| c.iter().filter_map(|c| c["force_n"].as_f64()).collect())
        .unwrap_or_default();
    assert_eq!(forces.len(), 3, "{v}");
    assert!(
        (forces[0] - 0.1).abs() < 1e-12 && forces[2] <= 0.3,
        "{forces:?}"
    );
    // 1000 forces at most: 0 to 1000 N every 1 N is 1001.
    for bad in [
        "300:100:10",
        "100:300:0",
        "a,b",
        "1:2",
        "0:1e9:1",
        "0:1000:1",
        "inf",
        "",
    ] {
        let o = puppetry(&[os("scenario"), os("sweep"), os("--forces"), os(bad)]);
        assert!(!o.status.success(), "{bad}");
        assert_eq!(stderr(&o).lines().count(), 1, "{bad}: {}", stderr(&o));
    }
    let o = puppetry(&[os("scenario"), os("sweep"), os("--threads"), os("0")]);
    assert!(!o.status.success());
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn scenarios_run_for_seconds_and_refuse_a_length_too_short_for_the_bar() {
    for (kind, seconds) in [("push", "3.5"), ("impact", "3"), ("push", "7")] {
        let v = succeeds_json(&["scenario", kind, "--seconds", seconds, "--json"]);
        let want: f64 = seconds.parse().unwrap_or(f64::NAN);
        let got = v["sim_seconds"].as_f64().unwrap_or(f64::NAN);
        assert!((got - want).abs() < 1e-6, "{kind} {seconds}: {v}");
    }
    // Short sweeps: 60 N from behind meets the bar; 300 N does not (it steps, or is still off
    // the mocap at 3 s).
    let tail = |forces: &str| -> String {
        let out = succeeds(&[
            "scenario",
            "sweep",
            "--forces",
            forces,
            "--directions",
            "back",
            "--seconds",
            "3",
        ]);
        out.lines().last().unwrap_or("").to_string()
    };
    let (some, all) = (tail("60,300"), tail("60"));
    assert!(some.ends_with("up to: back 60 N"), "{some}");
    assert!(all.ends_with("up to: back 60 N (all met it)"), "{all}");
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "300",
        "--directions",
        "front",
        "--seconds",
        "3",
        "--json",
    ]);
    assert!(v["bar_holds_up_to_n"]["front"].is_null(), "{v}");
    assert_eq!(v["bar_all_met"]["front"], false, "{v}");
    // Every push met it: the figure is only the hardest tried, as the text's "(all met it)".
    let v = succeeds_json(&[
        "scenario",
        "sweep",
        "--forces",
        "60",
        "--directions",
        "back",
        "--seconds",
        "3",
        "--json",
    ]);
    assert_eq!(v["bar_holds_up_to_n"]["back"], 60.0, "{v}");
    assert_eq!(v["bar_all_met"]["back"], true, "{v}");
    let o = puppetry(&[
        os("scenario"),
        os("sweep"),
        os("--directions"),
        os("left,back,left"),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim(),
        "error: --directions: left is given twice",
        "{}",
        stderr(&o)
    );
    for kind in ["push", "impact", "sweep"] {
        for bad in ["2.999", "2", "0", "-1", "nan", "inf", "601"] {
            let flag = format!("--seconds={bad}");
            let o = puppetry(&[os("scenario"), os(kind), os(&flag)]);
            assert_eq!(o.status.code(), Some(2), "{kind} {bad}");
            let err = stderr(&o);
            assert!(
                err.trim().lines().count() == 1 && err.contains("from 3 s (the act at 2 s"),
                "{kind} {bad}: {err}"
            );
        }
    }
}

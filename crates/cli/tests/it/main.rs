//! The `puppetry` binary, run on small files in a temporary folder.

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

#[test]
fn inspect_json_prints_one_object_with_the_documented_keys() {
    let dir = temp_dir("json");
    let file = write(&dir, "small.bvh", SMALL_BVH);
    let o = puppetry(&[os("inspect"), file.as_os_str(), os("--json")]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.trim().lines().count(), 1, "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
    let obj = v
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {v}"));
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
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

    let o = puppetry(&[os("inspect"), file.as_os_str()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("frames:      2") && text.contains("unit:        cm"),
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
fn convert_writes_bvh_that_reads_back_and_declines_gltf() {
    let dir = temp_dir("convert");
    let file = write(&dir, "clip.bvh", SMALL_BVH);
    let out = dir.join("copy.bvh");
    let o = puppetry(&[os("convert"), file.as_os_str(), os("-o"), out.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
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

    let o = puppetry(&[
        os("convert"),
        file.as_os_str(),
        os("-o"),
        dir.join("clip.glb").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("glTF output is not supported yet"),
        "{}",
        stderr(&o)
    );
    assert_eq!(stderr(&o).lines().count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

//! The viewer renders each scene headless and saves a screenshot that shows the
//! characters of each scene where the viewer says it drew them (issue 8: `--scene S
//! --screenshot out.png --frames N` under xvfb-run with lavapipe).

use std::path::PathBuf;
use std::process::Command;

/// Runs the viewer binary under `xvfb-run` (or straight on an existing display); `None` when
/// neither is available, said on stderr.
fn viewer(args: &[&str]) -> Option<std::process::Output> {
    let bin = env!("CARGO_BIN_EXE_puppetry-viewer");
    let xvfb = Command::new("xvfb-run").arg("--help").output().is_ok();
    let mut cmd = if xvfb {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24", bin]);
        c
    } else if std::env::var_os("DISPLAY").is_some() || std::env::var_os("WAYLAND_DISPLAY").is_some()
    {
        Command::new(bin)
    } else {
        eprintln!("skipped: no xvfb-run and no display (CI installs xvfb)");
        return None;
    };
    Some(cmd.args(args).output().expect("the viewer runs"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("puppetry-viewer-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Whether a pixel has the characters' warm skin tone (lit or in shade): red over green over
/// blue. The grid is grey, the ghost blue, the background near black.
fn is_skin([r, g, b, _]: [u8; 4]) -> bool {
    r > 90 && r > g.saturating_add(15) && g > b.saturating_add(10)
}

/// Renders `scene` for `frames` frames with `--screenshot` and checks the picture: not blank,
/// and the characters' pixels where the viewer says (on stdout) it drew each character.
fn check_scene_screenshot(scene: &str, frames: u32) {
    let dir = scratch(scene);
    let png = dir.join(format!("{scene}.png"));
    let frames = frames.to_string();
    let Some(o) = viewer(&[
        "--scene",
        scene,
        "--screenshot",
        png.to_str().expect("utf-8"),
        "--frames",
        &frames,
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("one JSON line on stdout");
    let rect = |v: &serde_json::Value| -> [f64; 4] {
        let a: Vec<f64> = v
            .as_array()
            .expect("a box")
            .iter()
            .map(|x| x.as_f64().expect("a number"))
            .collect();
        [a[0], a[1], a[2], a[3]]
    };
    let boxes: Vec<[f64; 4]> = summary["characters"]
        .as_array()
        .expect("characters")
        .iter()
        .map(rect)
        .collect();
    let img = image::open(&png).expect("a PNG").to_rgba8();
    let (w, h) = img.dimensions();
    assert!(w >= 600 && h >= 400, "{w}×{h}");
    let inside = |b: &[f64; 4], x: u32, y: u32| {
        let (x, y) = (f64::from(x), f64::from(y));
        // A few pixels of slack for the edges' anti-aliasing and the box's rounding.
        x >= b[0] - 4.0 && x <= b[2] + 4.0 && y >= b[1] - 4.0 && y <= b[3] + 4.0
    };
    let mut colours = std::collections::HashSet::new();
    let mut in_box = vec![0u64; boxes.len()];
    let (mut skin, mut stray) = (0u64, 0u64);
    for (x, y, p) in img.enumerate_pixels() {
        let [r, g, b, _] = p.0;
        colours.insert([r >> 4, g >> 4, b >> 4]);
        if !is_skin(p.0) {
            continue;
        }
        skin += 1;
        let mut any = false;
        for (k, bx) in boxes.iter().enumerate() {
            if inside(bx, x, y) {
                in_box[k] += 1;
                any = true;
            }
        }
        if !any {
            stray += 1;
        }
    }
    assert!(colours.len() > 20, "{scene}: {} colours", colours.len());
    for (k, &n) in in_box.iter().enumerate() {
        // Each character covers a good part of its box.
        let b = boxes[k];
        let area = (b[2] - b[0]) * (b[3] - b[1]);
        assert!(
            n as f64 > 0.15 * area,
            "{scene}: character {k} has {n} skin pixels in its box {b:?}"
        );
    }
    assert!(
        (stray as f64) < 0.02 * skin as f64,
        "{scene}: {stray} of {skin} skin-coloured pixels outside the characters' boxes"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_default_scene_screenshot_shows_the_character_where_it_stands() {
    check_scene_screenshot("default", 30);
}

#[test]
fn the_push_scene_screenshot_shows_the_pushed_character() {
    // 3 s: a second after the push, the character on its feet after its steps back. (At
    // 2.5 s a step lands, and the landing's contact-force arrows, drawn in an orange this
    // check takes for skin, reach far past the character's box.)
    check_scene_screenshot("push", 180);
}

#[test]
fn the_boxing_screenshot_shows_both_boxers() {
    check_scene_screenshot("boxing", 90);
}

#[test]
fn a_bad_screenshot_path_or_clip_is_one_error_line_and_exit_2() {
    let dir = scratch("bad");
    let missing = dir.join("no/such/folder/x.png");
    let not_png = dir.join("x.jpg");
    for args in [
        vec!["--screenshot", missing.to_str().expect("utf-8")],
        vec!["--screenshot", not_png.to_str().expect("utf-8")],
        vec!["--clip", "/nonexistent/clip.bvh"],
    ] {
        // These fail before any window opens: run the binary directly.
        let o = Command::new(env!("CARGO_BIN_EXE_puppetry-viewer"))
            .args(&args)
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_table_tennis_screenshot_shows_the_player() {
    // 1.75 s: the first serve in flight, the swing begun.
    check_scene_screenshot("table-tennis", 105);
}

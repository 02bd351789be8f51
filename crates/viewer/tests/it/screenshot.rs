//! The viewer renders the default scene headless and saves a screenshot that shows the
//! character (issue 8: `--screenshot out.png --frames N` under xvfb-run with lavapipe).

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

#[test]
fn the_default_scene_screenshot_shows_the_character() {
    let dir = scratch("shot");
    let png = dir.join("default.png");
    let Some(o) = viewer(&[
        "--screenshot",
        png.to_str().expect("utf-8"),
        "--frames",
        "30",
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).expect("a PNG").to_rgba8();
    let (w, h) = img.dimensions();
    assert!(w >= 600 && h >= 400, "{w}×{h}");
    // Not blank: the background, the grid, the panel and the character's colours.
    let mut colours = std::collections::HashSet::new();
    // The character's skin-toned pixels (capsules lit from above: red > green > blue, bright)
    // sit in the 3D view, left of the panel, around the middle.
    let (mut skin, mut skin_x, mut skin_y) = (0u64, 0u64, 0u64);
    for (x, y, p) in img.enumerate_pixels() {
        let [r, g, b, _] = p.0;
        colours.insert([r >> 4, g >> 4, b >> 4]);
        if r > 120 && r > g + 15 && g > b + 15 && x < w * 4 / 5 {
            skin += 1;
            skin_x += u64::from(x);
            skin_y += u64::from(y);
        }
    }
    assert!(colours.len() > 20, "{} colours", colours.len());
    assert!(skin > 2000, "{skin} character pixels");
    let (cx, cy) = (skin_x / skin, skin_y / skin);
    assert!(
        cx > u64::from(w) / 5
            && cx < u64::from(w) * 3 / 5
            && cy > u64::from(h) / 5
            && cy < u64::from(h) * 4 / 5,
        "character centred in the view: ({cx}, {cy}) of {w}×{h}"
    );
    let _ = std::fs::remove_dir_all(&dir);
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

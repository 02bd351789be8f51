//! BVH reading and writing on hand-made files that cover the dialects of the corpus and more.

use glam::{DMat3, DQuat, DVec3};
use mocap::units::{CMU_UNIT_M, INCH_M};
use mocap::{
    BvhOptions, BvhWriteOptions, Channel, EulerOrder, Format, LoadError, ParseErrorKind, load_any,
    load_bvh, parse_bvh, parse_bvh_bytes, parse_bvh_channels, rotation_angle_between, write_bvh,
};

use crate::SMALL_BVH;

/// Two roots; all six rotation orders, 3- and 6-channel joints away from the root, names with
/// spaces and colons, an end site with a name, `.0083333`, tabs after the colons, values
/// separated by tabs and runs of spaces. Offsets in centimetres.
const DIALECTS: &str = "HIERARCHY
ROOT mixamorig:Hips
{
  OFFSET 0 95 0
  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
  JOINT Left Up Leg
  {
    OFFSET 10 -5 0
    CHANNELS 3 Xrotation Zrotation Yrotation
    JOINT Left Leg {
      OFFSET 0 -45 0
      CHANNELS 6 Zposition Yrotation Xposition Xrotation Yposition Zrotation
      End Site tip
      {
        OFFSET 0 -45 0
      }
    }
  }
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Zrotation Xrotation
    JOINT Head
    {
      OFFSET 0 60 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 20 0
      }
    }
  }
}
ROOT Prop
{
  OFFSET 50 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  End Site
  {
    OFFSET 0 10 0
  }
}
MOTION
Frames:\t2
Frame Time:\t.0083333
1 2 3 10 20 30\t40 50 60  1 2 3 4 5 6   70 80 90 100 -110 120 7 8 9 15 25 35
-1 -2 -3 -10 -20 -30 -40 -50 -60 -1 -2 -3 -4 -5 -6 -70 -80 -90 -100 110 -120 -7 -8 -9 -15 -25 -35
";

fn deg_rotation(axis: char, deg: f64) -> DMat3 {
    let r = deg.to_radians();
    match axis {
        'X' => DMat3::from_rotation_x(r),
        'Y' => DMat3::from_rotation_y(r),
        _ => DMat3::from_rotation_z(r),
    }
}

/// `R = R_a · R_b · R_c` for the rotation channels in file order, built from matrices.
fn expected(axes: &str, deg: [f64; 3]) -> DQuat {
    let a: Vec<char> = axes.chars().collect();
    DQuat::from_mat3(
        &(deg_rotation(a[0], deg[0]) * deg_rotation(a[1], deg[1]) * deg_rotation(a[2], deg[2])),
    )
}

fn check_dialects(text: &[u8]) {
    let a = parse_bvh_bytes(text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = a.skeleton.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "mixamorig:Hips",
            "Left Up Leg",
            "Left Leg",
            "Spine",
            "Head",
            "Prop"
        ]
    );
    let parents: Vec<Option<usize>> = a.skeleton.joints.iter().map(|j| j.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(1), Some(0), Some(3), None]);
    assert_eq!(a.skeleton.source_unit_m, 0.01);
    assert_eq!(a.clip.frame_time_s, 0.0083333);
    assert_eq!(a.clip.num_frames(), 2);
    assert_eq!(a.skeleton.channel_count(), 27);
    assert_eq!(
        a.skeleton.joints[2].end_site,
        Some(DVec3::new(0.0, -0.45, 0.0))
    );

    for (f, sign) in [(0, 1.0), (1, -1.0)] {
        let s = |v: f64| sign * v;
        // (joint, rotation order in file, its three angles)
        let rotations = [
            (0, "XYZ", [10.0, 20.0, 30.0]),
            (1, "XZY", [40.0, 50.0, 60.0]),
            (2, "YXZ", [2.0, 4.0, 6.0]),
            (3, "YZX", [70.0, 80.0, 90.0]),
            (4, "ZXY", [100.0, -110.0, 120.0]),
            (5, "ZYX", [15.0, 25.0, 35.0]),
        ];
        for (j, axes, deg) in rotations {
            let want = expected(axes, deg.map(s));
            let err = rotation_angle_between(a.clip.rotation(f, j), want);
            assert!(err < 1e-12, "frame {f} joint {j} ({axes}): {err}");
        }
        // Position channels replace the offset, in any order among the rotations.
        let t = |x: f64, y: f64, z: f64| DVec3::new(s(x), s(y), s(z)) * 0.01;
        assert!((a.clip.translation(f, 0) - t(1.0, 2.0, 3.0)).length() < 1e-15);
        assert!((a.clip.translation(f, 2) - t(3.0, 5.0, 1.0)).length() < 1e-15);
        assert!((a.clip.translation(f, 5) - t(7.0, 8.0, 9.0)).length() < 1e-15);
        // Joints without position channels keep their offset.
        assert!((a.clip.translation(f, 1) - DVec3::new(0.1, -0.05, 0.0)).length() < 1e-15);
    }
}

#[test]
fn dialects_parse_with_every_line_ending() {
    check_dialects(DIALECTS.as_bytes());
    check_dialects(DIALECTS.replace('\n', "\r\n").as_bytes());
    check_dialects(DIALECTS.replace('\n', "\r").as_bytes());
    // Mixed: CRLF, CR and LF in turn.
    let mut mixed = String::new();
    for (i, line) in DIALECTS.lines().enumerate() {
        mixed.push_str(line);
        mixed.push_str(["\r\n", "\r", "\n"][i % 3]);
    }
    check_dialects(mixed.as_bytes());
}

#[test]
fn zxy_channels_mean_rz_rx_ry() {
    let q = EulerOrder::ZXY.to_quat([0.3, 0.2, 0.1]);
    let m = DMat3::from_rotation_z(0.3) * DMat3::from_rotation_x(0.2) * DMat3::from_rotation_y(0.1);
    assert!(rotation_angle_between(q, DQuat::from_mat3(&m)) < 1e-15);
}

#[test]
fn writer_round_trips_every_rotation_and_translation_in_the_source_units() {
    let a = parse_bvh(DIALECTS, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let text = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    // Offsets are written back in centimetres, channel orders as read.
    assert!(text.contains("OFFSET 10 -5 0"), "{text}");
    assert!(
        text.contains("CHANNELS 6 Zposition Yrotation Xposition Xrotation Yposition Zrotation")
    );
    assert!(text.contains("ROOT Prop") && text.contains("JOINT Left Up Leg"));
    let b = parse_bvh(&text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.skeleton, b.skeleton);
    for (p, q) in a.clip.rotations.iter().zip(&b.clip.rotations) {
        assert!(rotation_angle_between(*p, *q) < 1e-12);
    }
    for (p, q) in a.clip.translations.iter().zip(&b.clip.translations) {
        assert!((*p - *q).length() / 0.01 < 1e-12);
    }
    // Fixed decimals are honoured.
    let short = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions { decimals: Some(3) })
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(short.contains("OFFSET 10.000 -5.000 0.000"), "{short}");
}

#[test]
fn units_are_detected_from_the_rest_size_and_can_be_overridden() {
    // SMALL_BVH spans 170 units; scaled copies must come out at 1.7 m each time.
    for (scale, unit) in [
        (0.01, 1.0),
        (1.0, 0.01),
        (10.0, 0.001),
        (0.4, INCH_M),
        (0.18, CMU_UNIT_M),
    ] {
        let text = SMALL_BVH
            .replace("OFFSET 0 90 0", &format!("OFFSET 0 {} 0", 90.0 * scale))
            .replace("OFFSET 0 -85 0", &format!("OFFSET 0 {} 0", -85.0 * scale))
            .replace("OFFSET 0 170 0", &format!("OFFSET 0 {} 0", 170.0 * scale));
        let a = parse_bvh(&text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.skeleton.source_unit_m, unit, "scale {scale}");
    }
    let forced = BvhOptions {
        unit_m: Some(0.001),
        ..BvhOptions::default()
    };
    let a = parse_bvh(SMALL_BVH, &forced).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.skeleton.source_unit_m, 0.001);
    assert!((a.skeleton.joints[0].offset - DVec3::new(0.0, 0.09, 0.0)).length() < 1e-15);
}

#[test]
fn lenient_reading_keeps_the_frames_and_warns() {
    let short = SMALL_BVH.replace("Frames: 2", "Frames: 3");
    let lenient = BvhOptions {
        lenient: true,
        ..BvhOptions::default()
    };
    let a = parse_bvh(&short, &lenient).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.clip.num_frames(), 2);
    assert_eq!(a.warnings.len(), 1);
    assert_eq!(
        a.warnings[0].kind,
        ParseErrorKind::FrameCount {
            declared: 3,
            found: 2
        }
    );
    let long = format!("{SMALL_BVH}9 9 9 9 9 9 9 9 9\n");
    let a = parse_bvh(&long, &lenient).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((a.clip.num_frames(), a.warnings[0].line), (2, 21));
}

#[test]
fn channels_are_kept_in_file_order() {
    let a = parse_bvh(DIALECTS, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        a.skeleton.joints[1].channels,
        [Channel::Xrotation, Channel::Zrotation, Channel::Yrotation]
    );
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mocap-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

#[test]
fn load_names_the_file_and_load_any_dispatches_on_the_extension() {
    let dir = temp_dir("load");
    let good = dir.join("small.bvh");
    std::fs::write(&good, SMALL_BVH).unwrap_or_else(|e| panic!("{e}"));
    let loaded = load_any(&good, None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(loaded.format, Format::Bvh);
    assert_eq!(loaded.animation.clip.num_frames(), 2);

    let bad = dir.join("bad.bvh");
    std::fs::write(
        &bad,
        SMALL_BVH.replace(
            "Xrotation Yrotation\n\tJOINT",
            "Wrotation Yrotation\n\tJOINT",
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let err = load_bvh(&bad, &BvhOptions::default()).err();
    let Some(LoadError::Parse { path, source }) = err else {
        panic!("{err:?}")
    };
    assert_eq!((path, source.line, source.column), (bad.clone(), 5, 53));
    let message = load_any(&bad, None)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        message.starts_with(&format!("{}:5:53: expected 6 channel names", bad.display())),
        "{message}"
    );

    let missing = load_any(&dir.join("missing.bvh"), None).err();
    assert!(matches!(missing, Some(LoadError::Io { .. })), "{missing:?}");
    let unknown = load_any(&dir.join("clip.xyz"), None).err();
    assert!(
        matches!(unknown, Some(LoadError::Format { .. })),
        "{unknown:?}"
    );

    // AMC without --skeleton: the CMU naming convention finds the ASF.
    std::fs::write(dir.join("07.asf"), crate::SMALL_ASF).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(dir.join("07_01.amc"), crate::SMALL_AMC).unwrap_or_else(|e| panic!("{e}"));
    let amc = load_any(&dir.join("07_01.amc"), None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (amc.format, amc.animation.clip.num_frames()),
        (Format::AsfAmc, 2)
    );
    let asf = load_any(&dir.join("07.asf"), None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((asf.format, asf.animation.skeleton.len()), (Format::Asf, 3));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn header_values_may_follow_the_colon_without_space() {
    let glued = SMALL_BVH
        .replace("Frames: 2", "Frames:2")
        .replace("Frame Time: ", "Frame Time:");
    let a = parse_bvh(&glued, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((a.clip.num_frames(), a.clip.frame_time_s), (2, 0.0333333));
}

#[test]
fn channel_values_are_the_file_numbers_and_convert_to_the_same_clip() {
    for text in [DIALECTS, SMALL_BVH] {
        let a = parse_bvh(text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let ch = parse_bvh_channels(text.as_bytes(), &BvhOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(ch.skeleton, a.skeleton);
        assert_eq!(ch.frame_time_s, a.clip.frame_time_s);
        assert_eq!(ch.num_frames(), a.clip.num_frames());
        // Every token after `Frame Time:`, as std reads it, bit for bit.
        let motion = &text[text.find("Frame Time:").unwrap_or(0)..];
        let expected: Vec<u64> = motion
            .split_whitespace()
            .skip(3)
            .map(|t| t.parse::<f64>().map_or(u64::MAX, f64::to_bits))
            .collect();
        let got: Vec<u64> = ch.values.iter().map(|v| v.to_bits()).collect();
        assert_eq!(got, expected);
        assert_eq!(ch.frame(1).len(), ch.num_channels());
        // The blocked conversion inside `parse_bvh` and the whole-matrix one agree exactly.
        assert_eq!(ch.to_clip(), a.clip);
    }
}

/// Many frames of random six-decimal angles, so that the reader's blocks of frames end mid-file
/// and every quadrant of the sine reduction is hit.
#[test]
fn long_random_motion_matches_std_and_the_axis_rotation_product() {
    let header = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 90 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Chest\n  {\n    OFFSET 0 10 0\n    CHANNELS 2 Yrotation Xrotation\n    End Site\n    {\n      OFFSET 0 50 0\n    }\n  }\n}\nMOTION\n";
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let frames = 3000;
    let mut text = format!("{header}Frames: {frames}\nFrame Time: 0.0083333\n");
    for _ in 0..frames {
        for c in 0..8 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let decimals = (x % 7) as usize + 1;
            let v = (u - 0.5) * 720.0;
            text.push_str(&format!(
                "{v:.decimals$}{}",
                if c == 7 { "\n" } else { " " }
            ));
        }
    }
    check_long_motion(&text, frames);
    // Frames are read two lines at a time when they have the usual shape: every line end, and
    // errors on either line of a pair (or between them), give what reading one at a time gives.
    for ending in ["\r\n", "\r"] {
        let other = text.replace('\n', ending);
        let a = parse_bvh(&text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let b = parse_bvh(&other, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.clip, b.clip, "{ending:?}");
    }
    let header_lines = text[..text.find("Frame Time:").unwrap_or(0)]
        .lines()
        .count()
        + 1;
    for (frame, value, bad, kind) in [
        (1000, 3, "1.5x", "number"),
        (1001, 7, "-2..5", "number"),
        (1002, 0, "nan", "bad"),
        (1003, 5, "1e9", "bad"),
    ] {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let line = header_lines + frame;
        let mut fields: Vec<&str> = lines[line].split(' ').collect();
        fields[value] = bad;
        let column = 1 + fields[..value].iter().map(|f| f.len() + 1).sum::<usize>();
        lines[line] = fields.join(" ");
        let broken = lines.join("\n") + "\n";
        let Err(e) = parse_bvh(&broken, &BvhOptions::default()) else {
            panic!("accepted {bad}")
        };
        assert_eq!((e.line, e.column), (line + 1, column), "{bad}: {e}");
        match kind {
            "bad" => assert!(matches!(e.kind, ParseErrorKind::BadNumber { .. }), "{e}"),
            _ => assert!(matches!(e.kind, ParseErrorKind::Unexpected { .. }), "{e}"),
        }
        let again = parse_bvh_channels(broken.as_bytes(), &BvhOptions::default());
        assert_eq!(again.err(), Some(e));
    }
    // A short line, a long line and a blank line between frames.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let line = header_lines + 2001;
    let cut = lines[line].rfind(' ').unwrap_or(0);
    lines[line].truncate(cut);
    let short = lines.join("\n");
    let e = parse_bvh(&short, &BvhOptions::default()).err();
    assert_eq!(e.map(|e| (e.line, e.column)), Some((line + 1, cut + 1)));
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[line].push_str(" 7");
    let long = lines.join("\n");
    let e = parse_bvh(&long, &BvhOptions::default()).err();
    assert_eq!(
        e.map(|e| (e.line, e.column)),
        Some((line + 1, lines[line].len()))
    );
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines.insert(line, "  \t".into());
    let blank = lines.join("\n");
    let a = parse_bvh(&text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let b = parse_bvh(&blank, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.clip, b.clip);
}

fn check_long_motion(text: &str, frames: usize) {
    let ch = parse_bvh_channels(text.as_bytes(), &BvhOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let a = parse_bvh(text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let motion = &text[text.find("Frame Time:").unwrap_or(0)..];
    for (v, t) in ch.values.iter().zip(motion.split_whitespace().skip(3)) {
        assert_eq!(Ok(v.to_bits()), t.parse::<f64>().map(f64::to_bits), "{t}");
    }
    assert_eq!(ch.values.len(), frames * 8);
    for f in 0..frames {
        let v = ch.frame(f);
        let root =
            EulerOrder::ZXY.to_quat([v[3].to_radians(), v[4].to_radians(), v[5].to_radians()]);
        let chest =
            DQuat::from_rotation_y(v[6].to_radians()) * DQuat::from_rotation_x(v[7].to_radians());
        assert!(rotation_angle_between(a.clip.rotation(f, 0), root) < 1e-14);
        assert!(rotation_angle_between(a.clip.rotation(f, 1), chest) < 1e-14);
        let t = DVec3::new(v[0], v[1], v[2]) * a.skeleton.source_unit_m;
        assert_eq!(a.clip.translation(f, 0), t);
    }
    assert_eq!(ch.to_clip(), a.clip);
}

//! Every BVH and ASF/AMC file of the corpus (../shared/mocap) parses with the joint count, frame
//! count and frame time its README states, round-trips through the BVH writer, and ASF/AMC
//! converted to BVH has the same forward kinematics.

use std::path::Path;

use mocap::units::{CMU_UNIT_M, INCH_M, rest_height_m, unit_name};
use mocap::{
    AcclaimOptions, Animation, BvhOptions, BvhWriteOptions, load_asf_amc, load_bvh,
    rotation_angle_between, write_bvh,
};

/// Geodesic angle between a rotation and its round-tripped copy, radians.
const ROUND_TRIP_ROTATION_RAD: f64 = 1e-6;
/// Translation difference after a round trip, in units of the file.
const ROUND_TRIP_TRANSLATION_UNITS: f64 = 1e-6;
/// World position difference between ASF/AMC and its BVH conversion, metres.
const FK_AGREEMENT_M: f64 = 1e-6;

/// (file, joints incl. root, frames, frame time s, metres per unit), from
/// ../shared/mocap/README.md; the unit is what detection must find. The README gives no unit
/// for the SFU files: inches make their hip height 0.84 m and their shins 0.40 m.
const BVH: &[(&str, usize, usize, f64, f64)] = &[
    ("bvh-cmu-cgspeed/131_01.bvh", 31, 994, 0.0083333, CMU_UNIT_M),
    (
        "bvh-cmu-cgspeed/131_02.bvh",
        31,
        1247,
        0.0083333,
        CMU_UNIT_M,
    ),
    ("bvh-cmu-cgspeed/scaled_131_01.bvh", 31, 995, 0.008333, 1.0),
    ("bvh-sfu/0005_Jogging001.bvh", 25, 1377, 0.008333, INCH_M),
    ("bvh-sfu/0005_JumpRope001.bvh", 25, 953, 0.008333, INCH_M),
    ("bvh-sfu/0007_Cartwheel001.bvh", 25, 2111, 0.008333, INCH_M),
    ("bvh-sfu/rotate_hip.bvh", 25, 15, 1.8333, INCH_M),
    (
        "bvh-bandai-namco/dataset-1_kick_normal_001.bvh",
        22,
        358,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_punch_normal_001.bvh",
        22,
        224,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_slash_normal_001.bvh",
        22,
        402,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_walk_normal_001.bvh",
        22,
        195,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_run_normal_001.bvh",
        22,
        24,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_walk_old_001.bvh",
        22,
        285,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-1_dance-short_normal_001.bvh",
        22,
        1901,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-2_walk-turn-left_normal_001.bvh",
        22,
        102,
        0.0333333,
        0.01,
    ),
    (
        "bvh-bandai-namco/dataset-2_raise-up-both-hands_normal_001.bvh",
        22,
        51,
        0.0333333,
        0.01,
    ),
    ("bvh-games105/walk60.bvh", 20, 182, 0.016667, 1.0),
    ("bvh-games105/idle.bvh", 20, 200, 0.016667, 1.0),
    ("bvh-games105/run_forward.bvh", 20, 45, 0.016667, 1.0),
    ("bvh-games105/walk_and_turn_left.bvh", 20, 420, 0.01, 1.0),
    ("bvh-games105/walk_forward.bvh", 20, 100, 0.01, 1.0),
    ("bvh-mixamo/motion.bvh", 65, 250, 0.016667, 0.01),
    ("bvh-mixamo/test_freebvh.bvh", 55, 69, 0.0333333, 0.01),
    ("bvh-mocapbank/test_mocapbank.bvh", 19, 455, 0.033333, 0.01),
];

/// (skeleton, motion, frames), from the README: 30 bones + root = 31 joints, 120 Hz.
const ASF_AMC: &[(&str, &str, usize)] = &[
    ("cmu-asf-amc/05.asf", "cmu-asf-amc/05_02.amc", 1123),
    ("cmu-asf-amc/05.asf", "cmu-asf-amc/05_05.amc", 915),
    ("cmu-asf-amc/05.asf", "cmu-asf-amc/05_10.amc", 817),
    ("cmu-asf-amc/05.asf", "cmu-asf-amc/05_13.amc", 1095),
    ("cmu-asf-amc/05.asf", "cmu-asf-amc/05_18.amc", 1829),
    ("cmu-asf-amc/60.asf", "cmu-asf-amc/60_01.amc", 2242),
    ("cmu-asf-amc/60.asf", "cmu-asf-amc/60_05.amc", 1678),
    ("cmu-asf-amc/60.asf", "cmu-asf-amc/60_12.amc", 1690),
    ("cmu-asf-amc/61.asf", "cmu-asf-amc/61_05.amc", 1678),
    ("cmu-asf-amc/61.asf", "cmu-asf-amc/61_12.amc", 1690),
    ("cmu-asf-amc/17.asf", "cmu-asf-amc/17_10.amc", 2783),
    ("cmu-asf-amc/18.asf", "cmu-asf-amc/18_15.amc", 1536),
];
const ASF_JOINTS: usize = 31;

/// Writes `a` as BVH and reads it back in the same units; returns the copy and the largest
/// rotation (rad) and translation (file units) differences.
fn round_trip(a: &Animation) -> (Animation, f64, f64) {
    let text = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions::default()).expect("writes");
    let options = BvhOptions {
        unit_m: Some(a.skeleton.source_unit_m),
        lenient: false,
    };
    let b = mocap::parse_bvh(&text, &options).expect("written BVH parses");
    assert_eq!(b.skeleton.len(), a.skeleton.len());
    for (x, y) in a.skeleton.joints.iter().zip(&b.skeleton.joints) {
        assert_eq!(
            (&x.name, x.parent, &x.channels),
            (&y.name, y.parent, &y.channels)
        );
    }
    assert_eq!(b.clip.num_frames(), a.clip.num_frames());
    assert_eq!(b.clip.frame_time_s, a.clip.frame_time_s);
    let rot = a
        .clip
        .rotations
        .iter()
        .zip(&b.clip.rotations)
        .map(|(p, q)| rotation_angle_between(*p, *q))
        .fold(0.0, f64::max);
    let unit = a.skeleton.source_unit_m;
    let tr = a
        .clip
        .translations
        .iter()
        .zip(&b.clip.translations)
        .map(|(p, q)| (*p - *q).length() / unit)
        .fold(0.0, f64::max);
    (b, rot, tr)
}

fn list(dir: &Path, ext: &str) -> Vec<String> {
    let mut out = Vec::new();
    for sub in std::fs::read_dir(dir).expect("corpus readable").flatten() {
        let Ok(files) = std::fs::read_dir(sub.path()) else {
            continue;
        };
        for f in files.flatten() {
            let p = f.path();
            if p.extension().is_some_and(|e| e.eq_ignore_ascii_case(ext)) {
                let rel = p.strip_prefix(dir).expect("inside corpus");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    out
}

#[test]
fn every_bvh_file_parses_matches_the_readme_and_round_trips() {
    let Some(dir) = puppetry_tests::corpus_or_skip("corpus bvh") else {
        return;
    };
    for f in list(&dir, "bvh") {
        assert!(
            BVH.iter().any(|e| e.0 == f),
            "{f} is in the corpus but not in the table"
        );
    }
    println!(
        "{:<58} {:>6} {:>6} {:>10} {:>16} {:>8} {:>10} {:>10}",
        "file", "joints", "frames", "frame s", "unit", "height", "rot err", "tr err"
    );
    for &(file, joints, frames, frame_time, unit) in BVH {
        let a = load_bvh(dir.join(file), &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert!(a.warnings.is_empty(), "{file}: {:?}", a.warnings);
        assert_eq!(a.skeleton.len(), joints, "{file}: joints");
        assert_eq!(a.clip.num_frames(), frames, "{file}: frames");
        assert_eq!(a.clip.frame_time_s, frame_time, "{file}: frame time");
        assert_eq!(a.skeleton.source_unit_m, unit, "{file}: detected unit");
        let (_, rot, tr) = round_trip(&a);
        println!(
            "{file:<58} {joints:>6} {frames:>6} {frame_time:>10} {:>16} {:>8.3} {rot:>10.2e} {tr:>10.2e}",
            unit_name(unit),
            rest_height_m(&a.skeleton),
        );
        assert!(
            rot < ROUND_TRIP_ROTATION_RAD,
            "{file}: rotation error {rot} rad"
        );
        assert!(
            tr < ROUND_TRIP_TRANSLATION_UNITS,
            "{file}: translation error {tr} units"
        );
    }
}

#[test]
fn every_asf_amc_pair_parses_and_converts_to_bvh_with_identical_kinematics() {
    let Some(dir) = puppetry_tests::corpus_or_skip("corpus asf/amc") else {
        return;
    };
    for f in list(&dir, "amc") {
        assert!(
            ASF_AMC.iter().any(|e| e.1 == f),
            "{f} is in the corpus but not in the table"
        );
    }
    println!(
        "{:<24} {:>6} {:>6} {:>9} {:>8} {:>10} {:>10} {:>10}",
        "motion", "joints", "frames", "frame s", "height", "rot err", "tr err", "fk err m"
    );
    let options = AcclaimOptions::default();
    for &(asf, amc, frames) in ASF_AMC {
        let a =
            load_asf_amc(dir.join(asf), dir.join(amc), &options).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.skeleton.len(), ASF_JOINTS, "{amc}: joints");
        assert_eq!(a.clip.num_frames(), frames, "{amc}: frames");
        assert_eq!(a.clip.frame_time_s, 1.0 / 120.0);
        assert_eq!(a.skeleton.source_unit_m, CMU_UNIT_M);
        let height = rest_height_m(&a.skeleton);
        assert!(
            (1.3..2.1).contains(&height),
            "{amc}: rest height {height} m"
        );
        let (b, rot, tr) = round_trip(&a);
        let mut fk = 0.0f64;
        for f in 0..frames {
            let p = a.clip.world_positions(&a.skeleton, f);
            let q = b.clip.world_positions(&b.skeleton, f);
            for (x, y) in p.iter().zip(&q) {
                fk = fk.max((*x - *y).length());
            }
        }
        println!(
            "{amc:<24} {:>6} {frames:>6} {:>9.6} {height:>8.3} {rot:>10.2e} {tr:>10.2e} {fk:>10.2e}",
            a.skeleton.len(),
            a.clip.frame_time_s
        );
        assert!(
            rot < ROUND_TRIP_ROTATION_RAD,
            "{amc}: rotation error {rot} rad"
        );
        assert!(
            tr < ROUND_TRIP_TRANSLATION_UNITS,
            "{amc}: translation error {tr} units"
        );
        assert!(
            fk < FK_AGREEMENT_M,
            "{amc}: forward kinematics differ by {fk} m"
        );
    }
}

//! The shipped clips (`assets/clips/`, written by `scripts/author_clips.py`): they load as a
//! library with their keys, and the fist paths look like punches.

use std::path::Path;

use control::anatomy::Side;
use control::clip_keys::Effector;
use control::clip_library::ClipLibrary;
use control::ik::TwoBoneChain;
use glam::DVec3;

fn library() -> ClipLibrary {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/clips");
    ClipLibrary::load_dir(&dir).expect("the shipped clips load")
}

/// World position of the fist point (middle of the hand) of `side` at `frame`.
fn fist(lib: &ClipLibrary, clip: &mocap::Clip, side: Side, frame: usize) -> DVec3 {
    let chain = TwoBoneChain::arm(&lib.skeleton, side).expect("an arm");
    crate::effector_at(
        &lib.skeleton,
        &chain,
        clip.frame_rotations(frame),
        clip.frame_translations(frame),
    )
}

#[test]
fn the_library_holds_guard_jab_and_cross_with_their_keys() {
    let lib = library();
    let names: Vec<&str> = lib.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "cross",
            "cross_body",
            "cross_short",
            "guard",
            "jab",
            "jab_body",
            "jab_short",
            "tt_backhand_high",
            "tt_backhand_low",
            "tt_forehand_high",
            "tt_forehand_low",
            "tt_ready"
        ]
    );
    assert_eq!(lib.examples(Effector::Hand(Side::Left)).count(), 3);
    assert_eq!(lib.examples(Effector::Hand(Side::Right)).count(), 3);
    // The table-tennis swings hold the paddle in the right hand, its face centre as the tip
    // (the scenario's paddle shape: crates/control/src/table_tennis/paddle.rs).
    assert_eq!(lib.examples(Effector::Paddle(Side::Right)).count(), 4);
    for c in lib.examples(Effector::Paddle(Side::Right)) {
        let tip = c.keys.and_then(|k| k.tip).expect("a paddle tip");
        assert!(
            (tip - control::table_tennis::paddle::TIP).length() < 1e-9,
            "{}",
            c.name
        );
    }
    assert!(lib.get("guard").expect("guard").keys.is_none());
    let jab = lib.get("jab").and_then(|c| c.keys).expect("jab keys");
    assert_eq!(jab.effector, Effector::Hand(Side::Left));
    let cross = lib.get("cross").and_then(|c| c.keys).expect("cross keys");
    assert_eq!(cross.effector, Effector::Hand(Side::Right));
    // The idle clip's skeleton: the punches can follow idle on one character.
    let idle = mocap::parse_bvh(
        include_str!("../../../../assets/idle.bvh"),
        &mocap::BvhOptions::default(),
    )
    .expect("idle parses");
    assert_eq!(idle.skeleton, lib.skeleton);
}

#[test]
fn punches_send_the_fist_forward_at_the_hit_and_back_to_the_guard() {
    let lib = library();
    for name in ["jab", "cross", "jab_body", "cross_body"] {
        let c = lib.get(name).expect("clip");
        let keys = c.keys.expect("keys");
        let side = keys.effector.side();
        let frame =
            |t: f64| ((t / c.clip.frame_time_s).round() as usize).min(c.clip.num_frames() - 1);
        let start = fist(&lib, &c.clip, side, frame(keys.start_s));
        let hit = fist(&lib, &c.clip, side, frame(keys.hit_s));
        let end = fist(&lib, &c.clip, side, frame(keys.end_s));
        let forward = hit.z - start.z;
        eprintln!("{name}: the fist moves {forward:.3} m forward from start to hit");
        // The character faces +Z: a straight punch moves the fist 0.4–0.6 m forward.
        assert!(
            (0.4..0.6).contains(&forward),
            "{name}: forward {forward:.3} m"
        );
        // To the head the fist stays level; to the body it drops about 0.25 m.
        let drop = start.y - hit.y;
        if name.ends_with("_body") {
            assert!((0.15..0.35).contains(&drop), "{name}: drops {drop:.3} m");
        } else {
            assert!(
                drop.abs() < 0.1,
                "{name}: a straight punch stays level ({drop:.3} m)"
            );
        }
        assert!(
            (end - start).length() < 0.02,
            "{name}: back in guard, {:.3} m off",
            (end - start).length()
        );
        // The hit is the fist's farthest point (within a frame or two of the hold).
        let (far, _) = (0..c.clip.num_frames())
            .map(|f| (f, fist(&lib, &c.clip, side, f).z))
            .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        let far_s = far as f64 * c.clip.frame_time_s;
        assert!(
            (keys.hit_s - 0.02..keys.hit_s + 0.08).contains(&far_s),
            "{name}: farthest at {far_s} s"
        );
        // The other fist stays up in guard.
        let other = if side == Side::Left {
            Side::Right
        } else {
            Side::Left
        };
        let o0 = fist(&lib, &c.clip, other, 0);
        let oh = fist(&lib, &c.clip, other, frame(keys.hit_s));
        assert!(
            oh.y > 1.35 && (oh - o0).length() < 0.15,
            "{name}: guard hand {oh}"
        );
    }
}

#[test]
fn the_feet_stay_planted_and_the_clips_loop_without_a_seam() {
    let lib = library();
    let foot = |n: &str| lib.skeleton.find(n).expect("foot");
    let (lf, rf) = (foot("LeftFoot"), foot("RightFoot"));
    for c in &lib.clips {
        let f0 = c.clip.world_positions(&lib.skeleton, 0);
        for f in 0..c.clip.num_frames() {
            let p = c.clip.world_positions(&lib.skeleton, f);
            for j in [lf, rf] {
                let slide = DVec3::new(p[j].x - f0[j].x, 0.0, p[j].z - f0[j].z).length();
                assert!(
                    slide < 0.02,
                    "{}: foot moves {slide:.3} m at frame {f}",
                    c.name
                );
            }
        }
        // Periodic: the last frame leads into the first as any frame into the next.
        let n = c.clip.num_frames();
        let step = |a: usize, b: usize| {
            (0..lib.skeleton.len())
                .map(|j| c.clip.rotation(a, j).angle_between(c.clip.rotation(b, j)))
                .fold(0.0, f64::max)
        };
        let seam = step(n - 1, 0);
        let largest = (1..n).map(|f| step(f - 1, f)).fold(0.0, f64::max);
        assert!(
            seam <= largest + 1e-6,
            "{}: seam {seam} vs {largest}",
            c.name
        );
    }
}

#[test]
fn gamma_between_head_and_body_examples_aims_in_between() {
    use control::action::{Action, ActionParams, Example};
    let lib = library();
    let options = mocap::CurveOptions::default();
    for (head, body) in [("jab", "jab_body"), ("cross", "cross_body")] {
        let ex = |name: &str| {
            let c = lib.get(name).expect("clip");
            Example::fit(&c.clip, c.keys.expect("keys"), &options).expect("fits")
        };
        let (h, b) = (ex(head), ex(body));
        let side = h.keys.effector.side();
        let fist_at = |a: &mut Action, u: f64| {
            let mut p = mocap::Pose::new(lib.skeleton.len());
            a.pose_into(u, &mut p);
            let chain = TwoBoneChain::arm(&lib.skeleton, side).expect("arm");
            crate::effector_at(&lib.skeleton, &chain, &p.rotations, &p.translations)
        };
        let mut heights = Vec::new();
        for gamma in [0.0, 0.5, 1.0] {
            let params = ActionParams {
                gamma,
                ..ActionParams::default()
            };
            let mut a =
                Action::new(&lib.skeleton, vec![h.clone(), b.clone()], params).expect("builds");
            let hit = a.keys()[1];
            heights.push(fist_at(&mut a, hit).y);
        }
        eprintln!("{head}/{body}: fist height at the hit for γ 0, ½, 1: {heights:.3?}");
        assert!(
            heights[0] - heights[2] > 0.2,
            "{head} is higher than {body}"
        );
        let mid = 0.5 * (heights[0] + heights[2]);
        assert!(
            (heights[1] - mid).abs() < 0.03,
            "γ = ½ aims between: {heights:?}"
        );
    }
}
